"""Times a 10 s fmpy co-simulation of the FMU at 1 ms (10 000 steps) and the
share of the loop spent inside the FMU.

    cargo build --release && .venv/bin/python benches/fmpy_cosim.py

The master loop is the usual one: set the pedal displacement, read two
outputs, doStep. "Inside the FMU" is the time of the same call sequence
through ctypes on a live instance minus the same calls on a component that
is not an instance (which the FMU refuses at its first check): the ctypes binding's own cost is
counted as the master's, as it is the master's code.
"""

import os
import sys
import time
from ctypes import CDLL, POINTER, byref, c_double, c_int, c_size_t, c_uint, c_void_p

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FMU = os.path.join(ROOT, 'target', 'fmu', 'MRBrakePedal.fmu')


def displacement(t):
    # Press and release at 50 mm/s between 0 and 120 mm, over and over.
    phase = (t % 4.8) / 2.4
    return 0.120 * (phase if phase < 1.0 else 2.0 - phase)


def fmpy_loop(md, unzipped, steps, h):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier='MRBrakePedal', instanceName='bench')
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    inp = [vr['pedal_displacement']]
    out = [vr['pedal_force'], vr['brake_demand']]
    t = 0.0
    start = time.perf_counter()
    for k in range(steps):
        slave.setReal(inp, [displacement(t)])
        slave.getReal(out)
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t = (k + 1) * h
    elapsed = time.perf_counter() - start
    slave.terminate()
    slave.freeInstance()
    return elapsed


BOGUS = 8


def native_share(md, unzipped, steps, h):
    """The FMU's own time for the same calls: the calls through ctypes on a
    live instance minus the same calls on a component that is not one."""
    lib = CDLL(os.path.join(unzipped, 'binaries', 'linux64', 'MRBrakePedal.so'))
    from fmpy.fmi2 import fmi2CallbackFunctions
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [c_void_p, c_int, c_void_p, c_void_p, c_void_p, c_int, c_int]
    callbacks = fmi2CallbackFunctions()
    c = lib.fmi2Instantiate(b'native', 1, md.guid.encode(), None, byref(callbacks), 0, 0)
    for f in ('fmi2SetupExperiment', 'fmi2EnterInitializationMode', 'fmi2ExitInitializationMode',
              'fmi2DoStep', 'fmi2SetReal', 'fmi2GetReal', 'fmi2FreeInstance'):
        getattr(lib, f).argtypes = None
    lib.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
    lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
    lib.fmi2EnterInitializationMode.argtypes = [c_void_p]
    lib.fmi2EnterInitializationMode(c)
    lib.fmi2ExitInitializationMode.argtypes = [c_void_p]
    lib.fmi2ExitInitializationMode(c)
    lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
    lib.fmi2SetReal.argtypes = [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]
    lib.fmi2GetReal.argtypes = [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inp = (c_uint * 1)(vr['pedal_displacement'])
    out = (c_uint * 2)(vr['pedal_force'], vr['brake_demand'])
    values = [(c_double * 1)(displacement(k * h)) for k in range(steps)]
    result = (c_double * 2)()
    def timed(component, base):
        status = 0
        start = time.perf_counter()
        for k in range(steps):
            status |= lib.fmi2SetReal(component, inp, 1, values[k])
            status |= lib.fmi2GetReal(component, out, 2, result)
            status |= lib.fmi2DoStep(component, base + k * h, h, 1)
        elapsed = time.perf_counter() - start
        assert (status == 0) == (component != BOGUS), status
        return elapsed

    # The same calls with the same argument conversions on a component that
    # is not an instance (the integer 8): the FMU refuses them at its first
    # check (one registry look-up), so that is the ctypes cost alone. Interleaved trials; the FMU's time is the median of the paired differences.
    with_fmu, calls_only = [], []
    for trial in range(21):
        with_fmu.append(timed(c, trial * steps * h))
        calls_only.append(timed(BOGUS, 0.0))
    differences = sorted(a - b for a, b in zip(with_fmu, calls_only))
    median = differences[len(differences) // 2]
    with_fmu, calls_only = min(with_fmu), min(calls_only)
    lib.fmi2FreeInstance.argtypes = [c_void_p]
    lib.fmi2FreeInstance(c)
    return max(median, 0.0), with_fmu, calls_only


def main():
    if not os.path.isfile(FMU):
        sys.exit(f'{FMU} missing: cargo build --release first')
    md = read_model_description(FMU)
    unzipped = extract(FMU)
    h, steps = 0.001, 10_000
    loops = [fmpy_loop(md, unzipped, steps, h) for _ in range(3)]
    loop = min(loops)
    inside, with_fmu, calls_only = native_share(md, unzipped, steps, h)
    print(f'fmpy co-simulation, 10 s at 1 ms ({steps} x setReal + getReal(2) + doStep): '
          f'{loop:.3f} s total, {1e6 * loop / steps:.1f} us per step')
    print(f'inside the FMU: {inside:.4f} s, {1e6 * inside / steps:.2f} us per step, '
          f'{100 * inside / loop:.1f} % of the loop '
          f'(ctypes loop {1e6 * with_fmu / steps:.2f} us/step on the instance, '
          f'{1e6 * calls_only / steps:.2f} us/step refused)')


if __name__ == '__main__':
    main()
