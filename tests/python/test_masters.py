"""The FMU in two other co-simulation masters beside fmpy: libcosimpy (Open
Simulation Platform's libcosim) and ecospy (Ecos).

Each master runs the same cases with 1 ms steps and the same driver profile
(press 0 -> 100 mm at 60 mm/s, hold, release to 50 mm, re-press to 90 mm,
hold), the displacement set as the input before every step (the FMU has
direct feedthrough: a master that passes the input after reading the outputs
is one sample late). After each step the three signals below are read; their
traces must match fmpy's FMU2Slave loop to TOLERANCE.

The cases set what a master must be able to set: the Integer parameter
`controller_mode` (fixed, so before initialization: 1 open-loop, 3 pid, the
default 2 rtzrc) and the tunable Real parameter `friction_force` mid-run. A
master that dropped a setting would leave the default trace, which is far
from fmpy's trace of the case (checked: every case moves fmpy's trace by more
than CHANGED_BY). Each master also reads back the values it set.

A master whose Python package cannot be imported is skipped with the reason.
"""

import numpy as np
import pytest

from conftest import Driver, Pedal, import_master

H = 0.001
SIGNALS = ['pedal_force', 'coil_current', 'brake_demand']
# The same FMU binary stepped the same way, absolute per signal. Measured:
# ecospy is bit-identical to fmpy (both pass h = 0.001 and a float clock);
# libcosim differs by up to 2e-11 N and 3e-14 A because it keeps time in
# integer nanoseconds and passes h = (t + 1 ms)/1e9 - t/1e9, which differs
# from 0.001 by round-off (fmpy fed those step sizes matches it exactly).
TOLERANCE = {'pedal_force': 1e-9, 'coil_current': 1e-12, 'brake_demand': 1e-12}
# How far a case must move fmpy's trace from the default for the comparison
# to prove the master applied the setting. Friction adds to the force the
# pedal feels; the coil current does not see it.
CHANGED_BY = {
    'open-loop': {'pedal_force': 1.0, 'coil_current': 0.01},
    'pid': {'pedal_force': 1.0, 'coil_current': 0.01},
    'friction-mid-run': {'pedal_force': 1.0},
}

DRIVER = Driver().hold(0.05).move_to(0.100, 0.060).hold(0.3) \
    .move_to(0.050, 0.060).hold(0.2).move_to(0.090, 0.060).hold(0.2)
STEPS = int(round(DRIVER.t / H))
INPUTS = [DRIVER(k * H) for k in range(STEPS)]

FRICTION_STEP = 1000            # t = 1.0 s: mid-press
FRICTION = 30.0                 # N (default 6.5 N)

# case -> (start values set before initialization ends, mid-run Real changes {step: {name: value}})
CASES = {
    'rtzrc-default': ({}, {}),
    'open-loop': ({'controller_mode': 1}, {}),
    'pid': ({'controller_mode': 3}, {}),
    'friction-mid-run': ({}, {FRICTION_STEP: {'friction_force': FRICTION}}),
}


def run_fmpy(model, unzipped, start, changes):
    p = Pedal(model, unzipped, name='fmpy', start_values=start)
    out = np.empty((STEPS, len(SIGNALS)))
    for k in range(STEPS):
        for name, value in changes.get(k, {}).items():
            p.set(name, value)
        p.set('pedal_displacement', INPUTS[k])
        p.step(H)
        out[k] = p.get(*SIGNALS)
    read_back = {name: (p.slave.getInteger if p.types[name] == 'Integer' else p.slave.getReal)(
        [p.vr[name]])[0] for name in _set_names(start, changes)}
    errors = [m for m in p.messages if m[0] >= 1]   # fmi2Warning and worse
    p.free()
    assert not errors, errors
    return out, read_back


def run_libcosim(fmu, start, changes):
    import_master('libcosimpy')
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)   # the default (INFO) logs every call
    execution = CosimExecution.from_step_size(step_size=round(H * 1e9))   # nanoseconds
    slave = CosimLocalSlave(fmu_path=fmu, instance_name='pedal')
    index = execution.add_local_slave(local_slave=slave)
    assert index >= 0
    variables = {v.name.decode(): (v.reference, CosimVariableType(v.type))
                 for v in execution.slave_variables(index)}
    assert variables['controller_mode'][1] == CosimVariableType.INTEGER
    vr = {name: ref for name, (ref, _) in variables.items()}
    for name, value in start.items():
        if variables[name][1] == CosimVariableType.INTEGER:
            assert execution.integer_initial_value(index, vr[name], int(value))
        else:
            assert execution.real_initial_value(index, vr[name], float(value))
    # Inputs and tunable parameters through an override manipulator (applied
    # at the start of the next step), outputs through a last-value observer.
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    assert execution.add_manipulator(manipulator=manipulator)
    assert execution.add_observer(observer=observer)
    refs = [vr[s] for s in SIGNALS]
    out = np.empty((STEPS, len(SIGNALS)))
    for k in range(STEPS):
        for name, value in changes.get(k, {}).items():
            assert manipulator.slave_real_values(index, [vr[name]], [value])
        assert manipulator.slave_real_values(index, [vr['pedal_displacement']], [INPUTS[k]])
        assert execution.step(), f'libcosim step {k} failed'
        out[k] = observer.last_real_values(index, refs)
    status = execution.status()
    assert status.current_time == STEPS * round(H * 1e9)
    assert status.error_code == 0
    read_back = {}
    for name in _set_names(start, changes):
        if variables[name][1] == CosimVariableType.INTEGER:
            read_back[name] = observer.last_integer_values(index, [vr[name]])[0]
        else:
            read_back[name] = observer.last_real_values(index, [vr[name]])[0]
    return out, read_back


def run_ecos(fmu, start, changes):
    import_master('ecospy')
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level('warn')
    with EcosSimulationStructure() as structure:
        structure.add_model('pedal', fmu)
        # Start values as a parameter set applied by init(), before the FMU
        # leaves initialization mode (controller_mode is fixed).
        if start:
            structure.add_parameter_set('start', {f'pedal::{n}': v for n, v in start.items()})
        with EcosSimulation(structure=structure, step_size=H) as sim:
            assert sim.init(parameter_set='start' if start else None)
            out = np.empty((STEPS, len(SIGNALS)))
            ids = [f'pedal::{s}' for s in SIGNALS]
            for k in range(STEPS):
                # Values set between steps are written before the next fmi2DoStep.
                for name, value in changes.get(k, {}).items():
                    sim.set_real(f'pedal::{name}', value)
                sim.set_real('pedal::pedal_displacement', INPUTS[k])
                sim.step()
                out[k] = [sim.get_real(i) for i in ids]
            # Ecos adds the step to a float clock (1.0000000000000007 after
            # 1000 steps); it does not stop on an fmi2Error from the FMU, so
            # the time only shows that the loop ran, the traces that it worked.
            assert sim.get_time() == pytest.approx(STEPS * H, abs=1e-9)
            read_back = {name: (sim.get_integer if name == 'controller_mode' else sim.get_real)(
                f'pedal::{name}') for name in _set_names(start, changes)}
            sim.terminate()
    return out, read_back


def _set_names(start, changes):
    return sorted(set(start) | {n for step in changes.values() for n in step})


def _expected_read_back(start, changes):
    expected = dict(start)
    for step in sorted(changes):
        expected.update(changes[step])
    return expected


@pytest.fixture(scope='module')
def fmpy_traces(model, unzipped):
    return {case: run_fmpy(model, unzipped, *spec) for case, spec in CASES.items()}


def test_the_cases_change_fmpy_s_trace(fmpy_traces):
    """Each case moves the trace well beyond TOLERANCE, so matching fmpy's
    trace of a case proves the master applied its setting."""
    default, _ = fmpy_traces['rtzrc-default']
    for case, (trace, read_back) in fmpy_traces.items():
        assert read_back == _expected_read_back(*CASES[case])
        if case == 'rtzrc-default':
            continue
        moved = {s: np.max(np.abs(trace[:, i] - default[:, i])) for i, s in enumerate(SIGNALS)}
        for signal, least in CHANGED_BY[case].items():
            assert moved[signal] > least, (case, moved)
        if case == 'friction-mid-run':
            # Nothing changes before the new friction is set.
            assert np.array_equal(trace[:FRICTION_STEP], default[:FRICTION_STEP])
    # brake_demand follows the displacement only: the same in every case.
    for trace, _ in fmpy_traces.values():
        assert np.max(np.abs(trace[:, 2] - default[:, 2])) <= TOLERANCE['brake_demand']
    assert default[-1, 2] > 0.5   # the profile ends pressed


MASTERS = {'libcosimpy': run_libcosim, 'ecospy': run_ecos}


@pytest.mark.parametrize('case', list(CASES))
@pytest.mark.parametrize('master', list(MASTERS))
def test_master_matches_fmpy(master, case, fmu, fmpy_traces):
    start, changes = CASES[case]
    trace, read_back = MASTERS[master](fmu, start, changes)
    expected, _ = fmpy_traces[case]
    assert trace.shape == expected.shape
    assert np.all(np.isfinite(trace))
    diff = {s: float(np.max(np.abs(trace[:, i] - expected[:, i]))) for i, s in enumerate(SIGNALS)}
    print(f'{master} {case}: max |difference| to fmpy ' +
          ', '.join(f'{s} {d:.3g}' for s, d in diff.items()))
    for signal, d in diff.items():
        assert d <= TOLERANCE[signal], f'{master}, {case}: {signal} differs from fmpy by {d:.3g}'
    # The master reads back what it set (an Integer, not a Real or an Enumeration).
    assert read_back == _expected_read_back(start, changes)
    for name, value in read_back.items():
        assert type(value) is type(_expected_read_back(start, changes)[name]), (name, value)


# ---------------------------------------------------------------- refused sets
#
# A value the FMU refuses is refused in every master with fmi2Error and the
# reason in the master's log; the refused set changes nothing, and a master
# that goes on anyway (Ecos ignores every status) gets the run it would have
# had without the set. The reasons, word for word:

def mode_refusal(model, value):
    """The refusal of `controller_mode` = value, with the codes its description lists."""
    description = next(v.description for v in model.modelVariables if v.name == 'controller_mode')
    codes = description.split('runs: ')[1].split(' (')[0]   # "1 open-loop, 2 rtzrc, ..."
    assert codes.startswith('1 open-loop, 2 rtzrc'), description
    return (f'fmi2SetInteger: `controller_mode` = {value} is not a controller mode; '
            f'the codes are {codes}; nothing was set')


FIXED = ('fmi2SetReal: `pwm_period` is fixed after initialization; set it before '
         'fmi2ExitInitializationMode; nothing was set')
FIXED_STEP = 700          # the mid-run set of the fixed `pwm_period`
BAD_MODES = [7, -1]


@pytest.mark.parametrize('value', BAD_MODES)
def test_fmpy_refuses_a_controller_mode_that_is_no_mode(model, unzipped, value):
    from fmpy.fmi1 import FMICallException
    p = Pedal(model, unzipped, name='fmpy-refused', initialize=False)
    with pytest.raises(FMICallException) as refused:
        p.set('controller_mode', value)
    assert refused.value.status == 3   # fmi2Error
    assert p.messages[-1] == (3, 'logStatusError', mode_refusal(model, value))
    # Nothing was set: the instance initializes and runs with the mode it had.
    p.slave.exitInitializationMode()
    assert p.slave.getInteger([p.vr['controller_mode']]) == [2]
    p.set('pedal_displacement', 0.02)
    p.step(H)
    p.free()


def test_fmpy_refuses_a_fixed_parameter_mid_run_and_the_run_goes_on(model, unzipped, fmpy_traces):
    from fmpy.fmi1 import FMICallException
    p = Pedal(model, unzipped, name='fmpy-fixed')
    out = np.empty((STEPS, len(SIGNALS)))
    for k in range(STEPS):
        if k == FIXED_STEP:
            with pytest.raises(FMICallException):
                p.set('pwm_period', 0.01)
            assert p.messages[-1] == (3, 'logStatusError', FIXED)
        p.set('pedal_displacement', INPUTS[k])
        p.step(H)
        out[k] = p.get(*SIGNALS)
    p.free()
    assert np.array_equal(out, fmpy_traces['rtzrc-default'][0])


LIBCOSIM_BAD_START = '''
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimSlave import CosimLocalSlave
log_output_level(CosimLogLevel.WARNING)
execution = CosimExecution.from_step_size(step_size=1_000_000)
index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=sys.argv[1], instance_name='pedal'))
vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
execution.integer_initial_value(index, vr['controller_mode'], int(sys.argv[2]))
print('stepped' if execution.step() else 'refused', flush=True)
'''


@pytest.mark.parametrize('value', BAD_MODES)
def test_libcosim_logs_the_refused_controller_mode(fmu, model, value):
    """libcosim 0.0.6 applies initial values in worker threads that do not
    catch a model error: it prints the FMU's reason and aborts the process
    (in a process of its own here). Whatever it does, it never steps with
    the refused value."""
    import subprocess
    import sys
    import_master('libcosimpy')
    run = subprocess.run([sys.executable, '-c', LIBCOSIM_BAD_START, fmu, str(value)],
                         capture_output=True, text=True, timeout=120)
    assert mode_refusal(model, value) in run.stdout + run.stderr, (run.stdout, run.stderr)
    assert 'stepped' not in run.stdout, (run.returncode, run.stdout)


def test_libcosim_refuses_a_fixed_parameter_mid_run(fmu, capfd):
    import_master('libcosimpy')
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=round(H * 1e9))
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=fmu, instance_name='pedal'))
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    manipulator = CosimManipulator.create_override()
    assert execution.add_manipulator(manipulator=manipulator)
    for k in range(FIXED_STEP):
        assert manipulator.slave_real_values(index, [vr['pedal_displacement']], [INPUTS[k]])
        assert execution.step()
    assert manipulator.slave_real_values(index, [vr['pwm_period']], [0.01])
    assert not execution.step(), 'libcosim stepped over a refused set'
    assert FIXED in get_last_error_message()
    assert FIXED in ''.join(capfd.readouterr())   # libcosim's log (on stdout)


def ecos_run(fmu, start, changes):
    """Ecos with its log at debug level (where it puts the FMU's messages):
    the signals after each step, controller_mode read back."""
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure
    EcosLib.set_log_level('debug')
    try:
        with EcosSimulationStructure() as structure:
            structure.add_model('pedal', fmu)
            structure.add_parameter_set('start', {f'pedal::{n}': v for n, v in start.items()})
            with EcosSimulation(structure=structure, step_size=H) as sim:
                sim.init(parameter_set='start')
                out = np.empty((STEPS, len(SIGNALS)))
                for k in range(STEPS):
                    for name, value in changes.get(k, {}).items():
                        sim.set_real(f'pedal::{name}', value)
                    sim.set_real('pedal::pedal_displacement', INPUTS[k])
                    sim.step()
                    out[k] = [sim.get_real(f'pedal::{s}') for s in SIGNALS]
                mode = sim.get_integer('pedal::controller_mode')
                sim.terminate()
    finally:
        EcosLib.set_log_level('warn')
    return out, mode


@pytest.mark.parametrize('value', BAD_MODES)
def test_ecos_logs_the_refused_controller_mode_and_runs_as_before(fmu, model, fmpy_traces, value,
                                                                   capfd):
    import_master('ecospy')
    out, mode = ecos_run(fmu, {'controller_mode': value}, {})
    assert mode_refusal(model, value) in capfd.readouterr().out
    # Not accepted, not replaced by the FMU: it runs with the mode it had
    # (RTZRC, the default), as Ecos goes on after the fmi2Error.
    assert mode == 2
    assert np.array_equal(out, fmpy_traces['rtzrc-default'][0])


def test_ecos_logs_a_refused_fixed_parameter_and_the_force_goes_on(fmu, fmpy_traces, capfd):
    """Before, the refused set left the FMU in its error state and Ecos
    froze the force at that step; now the run is the one without the set,
    but for one sample: Ecos passes the values set between two steps in one
    fmi2SetReal, and the refused call sets none of them, so the pedal holds
    the previous displacement over that step. Measured: 0.006 N in force
    until the friction's memory of it fades, current and demand unchanged."""
    import_master('ecospy')
    out, _ = ecos_run(fmu, {}, {FIXED_STEP: {'pwm_period': 0.01}})
    assert FIXED in capfd.readouterr().out
    expected = fmpy_traces['rtzrc-default'][0]
    assert np.array_equal(out[:FIXED_STEP], expected[:FIXED_STEP])
    assert np.array_equal(out[:, 1:], expected[:, 1:])
    assert np.max(np.abs(out[:, 0] - expected[:, 0])) < 0.01
