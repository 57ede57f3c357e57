"""Throughput of studies (issue 23): evaluations per second per core
natively, the Python overhead per case, Dask's overhead and its scaling
from 1 to 2 workers, and the fmpy route for comparison.

    .venv/bin/python benches/throughput.py [--cases 10000] [--fmu-cases 4]

The cases alternate the braking scenarios `normal` (9.8 s) and `stepped`
(11.9 s): about ten seconds each, 10 850 steps of 1 ms on average, with
the PID gains and the driver's seed varied. Run it on a quiet machine:
another build on the same cores shows as a lower rate.
"""

import argparse
import os
import time

import mrpedal

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FMU = os.path.join(ROOT, "target", "fmu", "MRBrakePedal.fmu")


def study(n, scenarios=("normal", "stepped")):
    return [{"scenario": scenarios[k % len(scenarios)], "controller": "pid",
             "params": {"pid_kp": 1.0 + (k % 7) * 0.5}, "seed": k % 5} for k in range(n)]


def timed(f, *args, **kwargs):
    """The result, the wall time; the CPU time of this process (all its
    threads) goes to CPU[0], which tells the work from the waiting on a
    machine that others share."""
    start, cpu = time.perf_counter(), time.process_time()
    out = f(*args, **kwargs)
    CPU[0] = time.process_time() - cpu
    return out, time.perf_counter() - start


CPU = [0.0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--fmu-cases", type=int, default=4)
    parser.add_argument("--no-dask", action="store_true")
    args = parser.parse_args()
    cores = os.cpu_count()
    print(f"{cores} cores, load average {os.getloadavg()[0]:.1f}")
    cases = study(args.cases)

    one = study(max(args.cases // 10, 20))
    _, t1 = timed(mrpedal.evaluate, one, workers=1)
    print(f"native, 1 thread:    {len(one) / t1:8.1f} evaluations/s ({t1 / len(one) * 1e3:.2f} ms a case, "
          f"{CPU[0] / len(one) * 1e3:.2f} ms of CPU)")
    rows, tn = timed(mrpedal.evaluate, cases)
    print(f"native, all cores:   {len(cases) / tn:8.1f} evaluations/s, {len(cases)} cases in {tn:.2f} s "
          f"({len(cases) / tn / cores:.1f} per core; {CPU[0] / len(cases) * 1e3:.2f} ms of CPU a case)")

    # The Python side of a case: its dict read and checked (what evaluate
    # does before the runs; the row's dict out is of the same order).
    tiny = [{"scenario": "static", "step": 0.02, "params": {"pid_kp": 2.0}}] * 20_000
    _, _ = timed(lambda: [mrpedal._native.check(c) for c in tiny])
    print(f"Python per case:     {CPU[0] / len(tiny) * 1e6:8.1f} us of CPU (dict in, checked)")
    # An upper bound: a case of 107 samples end to end, most of it the run.
    _, tt = timed(mrpedal.evaluate, tiny, workers=1)
    print(f"a 107-step case:     {CPU[0] / len(tiny) * 1e6:8.1f} us of CPU end to end")

    if not args.no_dask:
        dask_scaling(cases, rows, tn)
    fmpy_route(args.fmu_cases, t1 / len(one))


def dask_scaling(cases, rows, in_process):
    from distributed import Client, LocalCluster
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=40) as cluster, Client(cluster) as client:
            mrpedal.dask.evaluate(client, cases[:50], chunk=25)       # workers warm
            # In-process again just before: the load of a shared machine
            # changes from minute to minute, the ratio of neighbours less.
            _, near = timed(mrpedal.evaluate, cases)
            out, t = timed(mrpedal.dask.evaluate, client, cases, chunk=250)
            same = "bit-identical" if out == rows else "DIFFERENT"
            print(f"Dask, {workers} worker process(es): {len(cases) / t:8.1f} evaluations/s, "
                  f"{t:.2f} s = {t / near:.2f} x in-process ({near:.2f} s just before), {same}")


def fmpy_route(n, native_per_case):
    if n == 0 or not os.path.exists(FMU):
        print("fmpy route: skipped (no target/fmu/MRBrakePedal.fmu or --fmu-cases 0)")
        return
    from mrpedal.fmu import FmuRunner
    runner = FmuRunner(FMU)
    try:
        _, t = timed(lambda: [runner.evaluate(c) for c in study(n)])
    finally:
        runner.close()
    print(f"fmpy route, 1 thread: {n / t:8.2f} evaluations/s ({t / n:.2f} s a case, "
          f"{t / n / native_per_case:.0f} x the native case)")


if __name__ == "__main__":
    main()
