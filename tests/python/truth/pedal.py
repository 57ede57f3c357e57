"""A second implementation of the MR-damper pedal simulator, written from
docs/model.md without calling the crate, with its own choices where the
physics leaves room (docs/model.md §2-§6 and the shared specification allow
any of them):

- B(I): a generalised logistic saturation B = c*I / (1 + (c*I/B_s)^p)^(1/p),
  its two shape numbers fitted here, at import, to the same targets the
  crate's tanh curve was fitted to (552 N at 1.1 A on the rising branch,
  smallest largest deviation from the inverse of Eq. 14 over 0.2-1.1 A);
- friction: elastic-plastic pre-sliding (a linear bristle up to the Coulomb
  force) instead of Dahl's exponential; optionally velocity-weakening
  (Stribeck), which the crate's catalogue does not have;
- pre-yield of the fluid: linear build-up over 1 mm instead of exponential;
- clutch: engaged while the pedal moves forward or is held within a dead
  band of 0.1 mm/s, instead of any non-negative increment;
- inertia: a rigid foot-pedal contact, m times the drive's own acceleration,
  instead of the crate's compliant contact;
- hysteresis: the Duhem law integrated with explicit sub-steps instead of
  its exact solution; thermal drift by explicit Euler.

Parameters use the FMU's variable names (docs/model.md gives the defaults),
so a case sets them the same way on either truth. It runs at a fixed step
(0.5 ms by default); control updates fall on multiples of the PWM period.
"""

import math

import numpy as np

# docs/model.md defaults, FMU names.
DEFAULTS = {
    'pedal_arm': 0.150, 'gear_ratio': 4.0, 'stop_travel': 0.05e-3,
    'damper_inner_radius': 0.020, 'damper_outer_radius': 0.0553, 'damper_gap': 1.0e-3,
    'viscosity': 0.24, 'flux_eq4_limit': 1.0,
    'supply_voltage': 24.0, 'coil_resistance': 10.0, 'coil_inductance': 0.9,
    'spring_stiffness': 100.0, 'spring_preload': 8.0,
    'friction_force': 6.5, 'friction_presliding_displacement': 0.2e-3,
    'hysteresis_weight': 0.06, 'hysteresis_rate': 8.0,
    'temperature_coefficient': 0.00393, 'thermal_resistance': 5.0, 'heat_capacity': 60.0,
    'initial_temperature_rise': 0.0,
    'pedal_mass': 0.22, 'rotor_mass': 0.33,
    'pwm_period': 0.020, 'tracking_time': 0.020, 'rtz_deadband': 0.0,
    'pid_kp': 1.0, 'pid_ki': 10.0, 'pid_kd': 0.0,
    'encoder_counts_per_rev': 10000.0,
    'sensor_force_offset': 0.0, 'sensor_force_gain': 1.0,
    'sensor_displacement_offset': 0.0, 'sensor_current_offset': 0.0,
    # Not in the crate: velocity-weakening friction (static force, Stribeck speed).
    'stribeck_static_force': 0.0, 'stribeck_velocity': 0.01,
}
EFFECTS = ('spring', 'friction', 'viscous', 'coil_lag', 'hysteresis', 'thermal', 'inertia')
DEFAULT_EFFECTS = ('spring', 'friction', 'viscous', 'coil_lag', 'hysteresis', 'inertia')
MODES = ('open-loop', 'rtzrc', 'pid', 'rtz-only', 'tracking-only')

BPCC_MM = (0, 10, 20, 40, 60, 70, 80, 90, 100, 110, 120)
BPCC_N = (10, 20, 30, 55, 90, 120, 170, 235, 310, 400, 500)

PRE_YIELD = 1.0e-3          # linear build-up of the fluid's yield, m
CLUTCH_BAND = 1.0e-4        # m/s: slower than this backwards still counts as held
B_SATURATION = 1.3          # T, of this implementation's B(I)


def eq14(force):
    """Eq. 14: the current the paper's prototype needs for a static force, A."""
    return -0.0469 + force * (0.00343 + force * (-5.13951e-6 + force * 4.89031e-9))


def eq14_inverse(current):
    lo, hi = 0.0, 2000.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if eq14(mid) < current else (lo, mid)
    return 0.5 * (lo + hi)


def yield_stress(b):
    """Eq. 4, Pa, clamped at 0 and at the end of its fit."""
    b = min(b, 1.0)
    kpa = -0.84034 + b * (57.88768 + b * (126.059485 + b * (-216.76608 + b * 85.27012)))
    return max(kpa, 0.0) * 1e3


class Geometry:
    """Forces of the disk damper at the pedal (Eq. 1-3) for a parameter set."""

    def __init__(self, p):
        ratio = p['gear_ratio'] / p['pedal_arm']
        r1, r2 = p['damper_inner_radius'], p['damper_outer_radius']
        self.yield_factor = ratio * 4.0 / 3.0 * math.pi * (r2 ** 3 - r1 ** 3)
        self.viscous_factor = ratio ** 2 * math.pi * (r2 ** 4 - r1 ** 4) / p['damper_gap']


def flux(current, shape):
    """This implementation's B(I), T: (c1, c2, p) of a generalised logistic."""
    c1, c2, power = shape
    i = max(current, 0.0)
    x = (c1 * i + c2 * i * i) / B_SATURATION
    return B_SATURATION * x / (1.0 + x ** power) ** (1.0 / power)


def _rising_force(current, shape, p=DEFAULTS):
    """Static pressing force on the rising branch at `current` (z from 0)."""
    z = 1.0 - math.exp(-p['hysteresis_rate'] * current)
    effective = current * (1.0 - p['hysteresis_weight'] * z)
    damper = Geometry(p).yield_factor * yield_stress(flux(effective, shape))
    return damper + p['spring_preload'] + p['friction_force'] + p['spring_stiffness'] * 0.015


def _fit_flux():
    """B(I)'s shape: for each quadratic share and power, the linear slope that
    gives 552 N at 1.1 A; kept, the one with the smallest largest deviation
    from the inverse of Eq. 14 over 0.2-1.1 A (docs/model.md §2)."""
    grid = np.arange(0.2, 1.1001, 0.05)
    target = [eq14_inverse(i) for i in grid]
    best = None
    for c2 in np.arange(0.0, 0.301, 0.01):
        for power in (1.5, 2.0, 3.0, 4.0, 6.0):
            lo, hi = 0.0, 3.0
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _rising_force(1.1, (mid, c2, power)) < 552.0 else (lo, mid)
            shape = (0.5 * (lo + hi), c2, power)
            worst = max(abs(_rising_force(i, shape) / f - 1.0) for i, f in zip(grid, target))
            if best is None or worst < best[0]:
                best = (worst, shape)
    return best


FLUX_DEVIATION, FLUX_SHAPE = _fit_flux()


def pchip(x, y):
    """Monotone cubic Hermite slopes (Fritsch-Carlson with the harmonic mean)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    h = np.diff(x)
    secant = np.diff(y) / h
    d = np.zeros_like(y)
    for k in range(1, len(x) - 1):
        if secant[k - 1] * secant[k] > 0:
            w1, w2 = 2 * h[k] + h[k - 1], h[k] + 2 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / secant[k - 1] + w2 / secant[k])
    for end, (h0, h1, m0, m1) in ((0, (h[0], h[1], secant[0], secant[1])),
                                   (-1, (h[-1], h[-2], secant[-1], secant[-2]))):
        e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(e) != np.sign(m0):
            e = 0.0
        elif np.sign(m0) != np.sign(m1) and abs(e) > 3 * abs(m0):
            e = 3 * m0
        d[end] = e
    return x, y, d


class Bpcc:
    def __init__(self):
        self.x, self.y, self.d = pchip(np.array(BPCC_MM) * 1e-3, BPCC_N)

    def __call__(self, s):
        x, y, d = self.x, self.y, self.d
        if s <= x[0]:
            return float(y[0])
        if s >= x[-1]:
            return float(y[-1])
        k = int(np.searchsorted(x, s, side='right')) - 1
        h = x[k + 1] - x[k]
        t = (s - x[k]) / h
        return float((2 * t ** 3 - 3 * t ** 2 + 1) * y[k] + (t ** 3 - 2 * t ** 2 + t) * h * d[k]
                     + (-2 * t ** 3 + 3 * t ** 2) * y[k + 1] + (t ** 3 - t ** 2) * h * d[k + 1])


class Controller:
    """docs/model.md §6: one update per PWM period on sampled signals."""

    def __init__(self, p, mode):
        if mode not in MODES:
            raise ValueError(f'mode {mode} is not implemented here (known: {", ".join(MODES)})')
        self.p, self.mode = p, mode
        self.bpcc = Bpcc()
        self.quantum = (2 * math.pi * p['pedal_arm'] / p['encoder_counts_per_rev']
                        if p['encoder_counts_per_rev'] > 0 else 0.0)
        tau = p['coil_inductance'] / p['coil_resistance']   # nominal coil
        self.tracking_gain = 1.0 / (1.0 - math.exp(-p['tracking_time'] / tau))
        self.last = None
        self.integral = 0.0
        self.error_before = 0.0

    def encoder(self, s):
        s = s + self.p['sensor_displacement_offset']
        return round(s / self.quantum) * self.quantum if self.quantum > 0 else s

    def update(self, s_true, measured_current):
        p, period = self.p, self.p['pwm_period']
        s = self.encoder(s_true)
        v_hat = 0.0 if self.last is None else (s - self.last) / period
        self.last = s
        rtz = 1.0 if v_hat >= -p['rtz_deadband'] else 0.0
        if self.mode in ('open-loop', 'tracking-only'):
            rtz = 1.0
        target = max(0.0, rtz * eq14(self.bpcc(s)))
        if self.mode in ('open-loop', 'rtz-only'):
            command = target
        elif self.mode in ('rtzrc', 'tracking-only'):
            command = (target - measured_current) * self.tracking_gain + measured_current
        else:
            command = self._pid(target, measured_current, rtz, period)
        return min(max(command * p['coil_resistance'] / p['supply_voltage'], 0.0), 1.0)

    def _pid(self, target, measured, rtz, period):
        p = self.p
        error = target - measured
        if rtz == 0.0:
            self.integral, self.error_before = 0.0, error
            return 0.0
        derivative = (error - self.error_before) / period
        trial = self.integral + error * period
        u = p['pid_kp'] * error + p['pid_ki'] * trial + p['pid_kd'] * derivative
        limit = p['supply_voltage'] / p['coil_resistance']
        if not ((u > limit and error > 0) or (u < 0 and error < 0)):
            self.integral = trial
        self.error_before = error
        return p['pid_kp'] * error + p['pid_ki'] * self.integral + p['pid_kd'] * derivative


def simulate(drive, duration, params=None, effects=DEFAULT_EFFECTS, mode='rtzrc', step=0.5e-3,
             current_noise=0.0, seed=0, backlash=0.0):
    """Runs the pedal on `drive` (a `drives.Drive`) for `duration` s.

    Returns a dict of numpy arrays at every step: time, pedal_displacement
    (the foot's), pedal_force and coil_current as the sensors read them
    (offsets and gain of the sensor_* parameters, no noise unless
    `current_noise`, which the controller sees: in-loop), true_coil_current.
    `backlash`: free travel (m) between the foot and the damper side."""
    p = dict(DEFAULTS)
    p.update(params or {})
    on = {e: e in effects for e in EFFECTS}
    geometry = Geometry(p)
    controller = Controller(p, mode)
    rng = np.random.default_rng(seed)
    n = int(round(duration / step)) + 1
    t = np.arange(n) * step
    foot, _, foot_acc = drive.evaluate(t)
    out = {k: np.zeros(n) for k in ('pedal_force', 'coil_current', 'true_coil_current')}
    out['time'], out['pedal_displacement'] = t, foot
    per_update = p['pwm_period'] / step
    if abs(per_update - round(per_update)) > 1e-9:
        raise ValueError('the step must divide the PWM period')
    per_update = int(round(per_update))

    s_prev, phi, friction, current, z = 0.0, 0.0, 0.0, 0.0, 0.0
    rise = p['initial_temperature_rise'] if on['thermal'] else 0.0
    duty, damper_side = 0.0, 0.0
    stop, k_friction = p['stop_travel'], p['friction_force'] / p['friction_presliding_displacement']
    for k in range(n):
        damper_side = min(max(damper_side, foot[k] - 0.5 * backlash), foot[k] + 0.5 * backlash)
        s = max(damper_side, 0.0)
        ds = s - s_prev if k > 0 else 0.0
        v = ds / step
        engaged = v > -CLUTCH_BAND
        # Fluid pre-yield: linear build-up while pressing, none while released.
        phi = min(1.0, phi + max(ds, 0.0) / PRE_YIELD) if engaged else 0.0
        # Elastic-plastic friction, velocity-weakening if a static force is set.
        limit = p['friction_force']
        if p['stribeck_static_force'] > limit:
            limit += (p['stribeck_static_force'] - limit) * math.exp(-(v / p['stribeck_velocity']) ** 2)
        friction = min(max(friction + k_friction * ds, -limit), limit) if on['friction'] else 0.0
        effective = current * (1.0 - p['hysteresis_weight'] * z) if on['hysteresis'] else current
        force = (geometry.yield_factor * yield_stress(flux(effective, FLUX_SHAPE)) * phi
                 if engaged else 0.0)
        if on['viscous'] and engaged and v > 0:
            force += geometry.viscous_factor * p['viscosity'] * v
        if on['spring']:
            force += p['spring_preload'] + p['spring_stiffness'] * s
        force += friction
        if on['inertia']:
            mass = p['pedal_mass'] + (p['rotor_mass'] if engaged else 0.0)
            force += mass * foot_acc[k]
        force *= min(max(s / stop, 0.0), 1.0)
        measured = current + p['sensor_current_offset'] + current_noise * rng.standard_normal()
        if k % per_update == 0:
            duty = controller.update(s, measured)
        out['pedal_force'][k] = p['sensor_force_gain'] * force + p['sensor_force_offset']
        out['coil_current'][k] = measured
        out['true_coil_current'][k] = current
        # The coil over the step, under the duty set at its start (Eq. 9).
        resistance = p['coil_resistance'] * (1.0 + p['temperature_coefficient'] * rise)
        steady = p['supply_voltage'] * duty / resistance
        before = current
        if on['coil_lag']:
            current = steady + (current - steady) * math.exp(-step * resistance / p['coil_inductance'])
        else:
            current = steady
        if on['hysteresis']:
            for _ in range(4):
                di = 0.25 * (current - before)
                z += p['hysteresis_rate'] * abs(di) * (math.copysign(1.0, di) - z) if di else 0.0
                z = min(max(z, -1.0), 1.0)
        if on['thermal']:
            heat = 0.5 * (before ** 2 + current ** 2) * resistance
            rise += step * (heat - rise / p['thermal_resistance']) / p['heat_capacity']
        s_prev = s
    return out
