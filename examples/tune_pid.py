"""Tuning the PID mode's gains for robustness with scipy.optimize, through
mrpedal.evaluate: the objective is the mean force-tracking MAE over the
paper's robustness cases (the plant changed, the controller not told) on
the four scored scenarios, 32 runs per evaluation on all cores.

    .venv/bin/python examples/tune_pid.py [--out DIR]

Prints the tuned gains against the paper's grid-searched ones
(mrpedal.tuned_pid(), tuned on the nominal plant) on the same cases, and
writes the convergence to DIR/tune_pid.csv and DIR/tune_pid.svg (default:
target/examples).
"""

import argparse
import os
import time

import numpy as np
from scipy.optimize import minimize

import mrpedal

SCORED = ["ramp-low", "ramp-medium", "ramp-high", "intermittent"]
# Gains as logarithms: the optimiser's steps are relative, the gains stay positive.
BOUNDS = [(np.log(0.1), np.log(50.0)), (np.log(1.0), np.log(1000.0))]


def study(kp, ki, kd=0.0):
    """One case per robustness change (and the nominal plant) and scored scenario."""
    changes = [("nominal", {})] + mrpedal.robustness_cases()
    gains = {"pid_kp": kp, "pid_ki": ki, "pid_kd": kd}
    return [{"scenario": s, "controller": "pid", "params": {**change, **gains}}
            for _, change in changes for s in SCORED]


def robust_mae(kp, ki, kd=0.0):
    """Mean mae_force over the robustness study, N."""
    return float(np.mean([r["mae_force"] for r in mrpedal.evaluate(study(kp, ki, kd))]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.join("target", "examples"))
    args = parser.parse_args()
    history = []

    def objective(x):
        cost = robust_mae(*np.exp(x))
        history.append((len(history) + 1, *np.exp(x), cost))
        return cost

    grid = mrpedal.tuned_pid()
    start = time.perf_counter()
    # Nelder-Mead: the MAE of a sampled, quantized run is not smooth enough for gradients.
    result = minimize(objective, x0=np.log(grid[:2]), method="Nelder-Mead", bounds=BOUNDS,
                      options={"xatol": 0.01, "fatol": 0.005, "maxfev": 120})
    seconds = time.perf_counter() - start
    kp, ki = np.exp(result.x)
    runs = len(history) * len(study(1.0, 1.0))
    print(f"{len(history)} evaluations, {runs} runs in {seconds:.1f} s")
    print(f"grid-searched (nominal plant): kp={grid[0]:g} ki={grid[1]:g} kd={grid[2]:g}: "
          f"robust MAE {robust_mae(*grid):.3f} N")
    print(f"scipy (robustness cases):      kp={kp:.3g} ki={ki:.3g} kd={grid[2]:g}: "
          f"robust MAE {result.fun:.3f} N")
    write_convergence(args.out, history)


def write_convergence(folder, history):
    """The cost against the evaluation number: a CSV and an SVG chart
    (plain SVG, so the example needs nothing but numpy and scipy)."""
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "tune_pid.csv"), "w") as f:
        f.write("evaluation,pid_kp,pid_ki,robust_mae_force\n")
        for row in history:
            f.write(",".join(f"{v:.6g}" for v in row) + "\n")
    costs = np.array([h[3] for h in history])
    best = np.minimum.accumulate(costs)
    w, h, pad = 640, 360, 50
    lo, hi = best.min(), costs.max()
    x = lambda k: pad + (w - 2 * pad) * k / max(len(costs) - 1, 1)
    y = lambda c: h - pad - (h - 2 * pad) * (c - lo) / max(hi - lo, 1e-12)
    line = lambda v: " ".join(f"{x(k):.1f},{y(c):.1f}" for k, c in enumerate(v))
    svg = f"""<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">
<rect width="{w}" height="{h}" fill="white"/>
<polyline points="{line(costs)}" fill="none" stroke="#bbb"/>
<polyline points="{line(best)}" fill="none" stroke="#c03" stroke-width="2"/>
<text x="{pad}" y="20">robust MAE, N (grey: each evaluation, red: best so far): {hi:.2f} to {lo:.2f}</text>
<text x="{w - pad}" y="{h - 15}" text-anchor="end">evaluation {len(costs)}</text>
</svg>
"""
    with open(os.path.join(folder, "tune_pid.svg"), "w") as f:
        f.write(svg)
    print(f"convergence: {folder}/tune_pid.csv, {folder}/tune_pid.svg")


if __name__ == "__main__":
    main()
