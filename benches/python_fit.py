#!/usr/bin/env python3
"""The same fit as `mrpedal fit DATA --add spring`, done the way a Python user
would: a NumPy/Python re-implementation of the pedal plant and the RTZRC
controller (docs/model.md; same semantics as src/system.rs) and
scipy.optimize.least_squares with a finite-difference Jacobian.

    mrpedal synth --scenario long-intermittent --hidden spring \
        --effect-param spring_stiffness=150 --out /tmp/long.csv
    python3 benches/python_fit.py /tmp/long.csv
    time mrpedal fit /tmp/long.csv --effects friction,viscous,coil_lag,hysteresis,inertia \
        --add spring --json

Prints the start and final force MAE (the start must equal `mrpedal compare`'s
figure for the same model, which checks the port), the fitted parameters and
the wall time.
"""
import math
import sys
import time

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import least_squares

# Defaults of src/params.rs
ARM, GEAR = 0.150, 4.0
R1, R2, GAP = 0.0200, 0.0553, 0.0010
BSAT, BLIN, BQUAD, BLIM = 1.6, 0.334717, 0.045129, 1.0
S_PRE = 0.5e-3
U, R, L = 24.0, 10.0, 0.9
PRESLIDE = 0.2e-3
PERIOD, TRACK = 0.020, 0.020
COUNTS = 10000.0
BPCC = PchipInterpolator(
    np.array([0, 10, 20, 40, 60, 70, 80, 90, 100, 110, 120]) * 1e-3,
    [10, 20, 30, 55, 90, 120, 170, 235, 310, 400, 500],
)
FPT = GEAR / ARM
YTF = 4.0 / 3.0 * math.pi * (R2**3 - R1**3)
VTF = math.pi * (R2**4 - R1**4) / GAP
ENC = 2 * math.pi * ARM / COUNTS
TAU_NOM = L / R
TRACK_GAIN = 1.0 / (1.0 - math.exp(-TRACK / TAU_NOM))


def yield_force(i):
    i = max(i, 0.0)
    b = BSAT * math.tanh((BLIN * i + BQUAD * i * i) / BSAT)
    b = min(max(b, 0.0), BLIM)
    kpa = -0.84034 + b * (57.88768 + b * (126.059485 + b * (-216.76608 + b * 85.27012)))
    return FPT * YTF * max(kpa, 0.0) * 1000.0


def eq14(f):
    return -0.0469 + f * (0.00343 + f * (-5.13951e-6 + f * 4.89031e-9))


def approach(x, target, amount):
    return target - (target - x) * math.exp(-amount)


def simulate(p, t, s):
    """Closed loop (RTZRC on the measured displacement): pedal force per sample."""
    k_spring, f_fric, eta, ind, w, kappa, m_pedal, m_rotor = p
    n = len(t)
    force = np.empty(n)
    current = np.empty(n)
    bpcc_cache = {}
    disp, vel, acc, engaged, phi, psi, cur, z = s[0], 0.0, 0.0, True, 0.0, 0.0, 0.0, 0.0
    time_now, input_time, next_ctrl, duty, prev_enc = t[0], t[0], 0, 0.0, None
    for k in range(n):
        dt = time_now - input_time
        sk = s[k]
        if dt > 0.0:
            ds = sk - disp
            v = ds / dt
            acc = (v - vel) / dt
            vel = v
            disp = sk
            if ds > 0.0:
                engaged = True
                phi = approach(phi, 1.0, ds / S_PRE)
            elif ds < 0.0:
                engaged = False
                phi = 0.0
            else:
                engaged = True
            if ds != 0.0:
                psi = approach(psi, math.copysign(1.0, ds), abs(ds) / PRESLIDE)
        else:
            disp = sk
        input_time = time_now
        if next_ctrl * PERIOD <= time_now + 1e-9 * PERIOD:
            enc = round(disp / ENC) * ENC
            v_est = 0.0 if prev_enc is None else (enc - prev_enc) / PERIOD
            prev_enc = enc
            f_ref = bpcc_cache.get(enc)
            if f_ref is None:
                f_ref = float(BPCC(min(max(enc, 0.0), 0.120)))
                bpcc_cache[enc] = f_ref
            target = max(eq14(f_ref) if v_est >= 0.0 else 0.0, 0.0)
            cmd = (target - cur) * TRACK_GAIN + cur
            duty = min(max(cmd * R / U, 0.0), 1.0)
            next_ctrl += 1
        i_eff = cur * (1.0 - w * z)
        f = yield_force(i_eff) * phi
        if engaged and vel > 0.0:
            f += FPT * eta * (FPT * vel) * VTF
        f += f_fric * psi + k_spring * disp
        f += (m_pedal + (m_rotor if engaged else 0.0)) * acc
        force[k] = f
        current[k] = cur
        if k + 1 < n:
            step = t[k + 1] - t[k]
            steady = U * duty / R
            new = approach(cur, steady, step * R / ind)
            change = new - cur
            if change != 0.0:
                z = approach(z, math.copysign(1.0, change), kappa * abs(change))
            cur = new
            time_now += step
    return force, current


def main():
    path = sys.argv[1]
    with open(path) as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    header = lines[0].strip().split(",")
    table = np.loadtxt(lines[1:], delimiter=",")
    col = {name: table[:, k] for k, name in enumerate(header)}
    t, s, f, i = col["time"], col["pedal_displacement"], col["pedal_force"], col["coil_current"]

    def noise(y):  # white sensor noise from second differences, as mrpedal estimates it
        return np.median(np.abs(np.diff(y, 2))) / 0.67449 / math.sqrt(6.0)

    sigma_f, sigma_i = noise(f), noise(i)

    def residual(p):  # force and coil current, each over its noise (closed loop)
        pf, pi = simulate(p, t, s)
        return np.concatenate([(pf - f) / sigma_f, (pi - i) / sigma_i])

    # Start as mrpedal does: defaults, spring switched on at 100 N/m.
    p0 = np.array([100.0, 15.0, 0.24, 0.9, 0.06, 8.0, 0.22, 0.33])
    scale = np.array([100.0, 15.0, 0.24, 0.9, 0.06, 8.0, 0.22, 0.33])
    lower = [-5000.0, 0.0, 0.0, 0.005, 0.0, 0.2, -10.0, -10.0]
    upper = [20000.0, 500.0, 50.0, 20.0, 0.5, 500.0, 100.0, 100.0]
    t0 = time.perf_counter()
    start, _ = simulate(p0, t, s)
    one = time.perf_counter() - t0
    print(f"{len(t)} samples; one simulation {one:.3f} s; start force MAE {np.mean(np.abs(start - f)):.4f} N")
    t0 = time.perf_counter()
    res = least_squares(
        residual,
        p0,
        x_scale=scale,
        bounds=(lower, upper),
        diff_step=1e-3,
        xtol=1e-6,
        ftol=1e-5,
    )
    wall = time.perf_counter() - t0
    final, _ = simulate(res.x, t, s)
    print(f"fit: {wall:.2f} s, {res.nfev} residual evaluations and {res.njev} Jacobians, status {res.status}")
    print(f"final force MAE {np.mean(np.abs(final - f)):.4f} N")
    names = ["spring_stiffness", "friction_force", "viscosity", "coil_inductance",
             "hysteresis_weight", "hysteresis_rate", "pedal_mass", "rotor_mass"]
    for n_, v in zip(names, res.x):
        print(f"  {n_} = {v:.6g}")


if __name__ == "__main__":
    main()
