"""The bench (MRBrakeBench.fmu) and the driver (MRBrakeDriver.fmu) in fmpy,
libcosimpy and ecospy.

fmpy validates each and runs it through `simulate_fmu` and a hand-written
FMU2Slave loop; libcosim and Ecos run the same cases at 1 ms and their
traces must equal fmpy's loop. The cases set the Integer parameters every
master must reach (`vehicle` of the bench, `scenario` and `seed` of the
driver) and `initial_speed`; each case moves fmpy's trace far from the
default's, so a master that dropped a setting fails.

The bench's independent check: on the flywheel bench at full demand the
speed falls at (T_max + drag)/J * r after the brake's 50 ms lag
(Table 1: 240.3 N m, 0.5 N m, 12.77 kg m2, 0.24 m); the driver's: the
scenario as `mrpedal simulate` writes it.
"""

import csv
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import MRPEDAL, import_master, packed

H = 0.001
STEPS = 2500

BENCH_SIGNALS = ['vehicle_speed', 'brake_torque', 'wheel_speed', 'distance']
DRIVER_SIGNALS = ['pedal_displacement']


def bench_demand(k):
    """Brake demand against step: rest, ramp to full in 0.5 s, hold, back to 0.4."""
    t = k * H
    return 0.0 if t < 0.1 else min(1.0, (t - 0.1) / 0.5) if t < 1.5 else 0.4


# model -> case -> start values (set before initialization ends)
CASES = {
    'MRBrakeBench': {
        'default': {},
        'quarter-car': {'vehicle': 2},
        'slower': {'initial_speed': 15.0},
    },
    'MRBrakeDriver': {
        'default': {},
        'normal': {'scenario': 6},
        'ramp-high seed 2': {'scenario': 3, 'seed': 2},
    },
}
SIGNALS = {'MRBrakeBench': BENCH_SIGNALS, 'MRBrakeDriver': DRIVER_SIGNALS}
INPUTS = {'MRBrakeBench': {'brake_demand': bench_demand}, 'MRBrakeDriver': {}}
# How far each case must move fmpy's trace from the default (first signal).
CHANGED_BY = {'MRBrakeBench': 0.5, 'MRBrakeDriver': 0.005}
# ecospy passes h = 0.001 as fmpy does; libcosim passes nanosecond-rounded steps.
TOLERANCE = 1e-9


def md(name):
    return read_model_description(packed(f'{name}.fmu'))


@pytest.mark.parametrize('name', list(CASES))
def test_validate_and_describe(name):
    path = packed(f'{name}.fmu')
    assert validate_fmu(path) == []
    model = md(name)
    assert model.coSimulation.modelIdentifier == name
    assert model.coSimulation.canGetAndSetFMUstate and model.coSimulation.canSerializeFMUstate
    for v in model.modelVariables:
        assert v.description, v.name
        if v.type == 'Real':
            assert v.unit, v.name
        assert v.type != 'Enumeration', v.name   # libcosim and Ecos skip them
    import zipfile
    with zipfile.ZipFile(path) as z:
        assert 'documentation/index.html' in z.namelist()
        assert f'binaries/linux64/{name}.so' in z.namelist()


def fmpy_loop(name, start, steps=STEPS):
    model = md(name)
    vr = {v.name: v.valueReference for v in model.modelVariables}
    types = {v.name: v.type for v in model.modelVariables}
    slave = FMU2Slave(guid=model.guid, unzipDirectory=extract(packed(f'{name}.fmu')),
                      modelIdentifier=name, instanceName='fmpy')
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for key, value in start.items():
        (slave.setInteger if types[key] == 'Integer' else slave.setReal)([vr[key]], [value])
    slave.exitInitializationMode()
    out = np.empty((steps, len(SIGNALS[name])))
    t = 0.0
    for k in range(steps):
        for key, f in INPUTS[name].items():
            slave.setReal([vr[key]], [f(k)])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        t += H
        out[k] = slave.getReal([vr[s] for s in SIGNALS[name]])
    slave.terminate()
    slave.freeInstance()
    return out


def libcosim_loop(name, start):
    import_master('libcosimpy')
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=round(H * 1e9))
    index = execution.add_local_slave(
        local_slave=CosimLocalSlave(fmu_path=packed(f'{name}.fmu'), instance_name='m'))
    variables = {v.name.decode(): (v.reference, CosimVariableType(v.type))
                 for v in execution.slave_variables(index)}
    for key, value in start.items():
        ref, kind = variables[key]
        if kind == CosimVariableType.INTEGER:
            assert execution.integer_initial_value(index, ref, int(value))
        else:
            assert execution.real_initial_value(index, ref, float(value))
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    assert execution.add_manipulator(manipulator=manipulator)
    assert execution.add_observer(observer=observer)
    refs = [variables[s][0] for s in SIGNALS[name]]
    out = np.empty((STEPS, len(refs)))
    for k in range(STEPS):
        for key, f in INPUTS[name].items():
            assert manipulator.slave_real_values(index, [variables[key][0]], [f(k)])
        assert execution.step(), f'libcosim step {k} failed'
        out[k] = observer.last_real_values(index, refs)
    assert execution.status().error_code == 0
    for key, value in start.items():
        ref, kind = variables[key]
        read = (observer.last_integer_values if kind == CosimVariableType.INTEGER
                else observer.last_real_values)(index, [ref])[0]
        assert read == value, (key, read)
    return out


def ecos_loop(name, start):
    import_master('ecospy')
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level('warn')
    with EcosSimulationStructure() as structure:
        structure.add_model('m', packed(f'{name}.fmu'))
        if start:
            structure.add_parameter_set('start', {f'm::{n}': v for n, v in start.items()})
        with EcosSimulation(structure=structure, step_size=H) as sim:
            assert sim.init(parameter_set='start' if start else None)
            out = np.empty((STEPS, len(SIGNALS[name])))
            for k in range(STEPS):
                for key, f in INPUTS[name].items():
                    sim.set_real(f'm::{key}', f(k))
                sim.step()
                out[k] = [sim.get_real(f'm::{s}') for s in SIGNALS[name]]
            for key, value in start.items():
                get = sim.get_integer if isinstance(value, int) else sim.get_real
                assert get(f'm::{key}') == value, key
            sim.terminate()
    return out


@pytest.fixture(scope='module')
def fmpy_traces():
    return {(name, case): fmpy_loop(name, start)
            for name, cases in CASES.items() for case, start in cases.items()}


def test_the_cases_move_fmpy_s_trace(fmpy_traces):
    for name, cases in CASES.items():
        default = fmpy_traces[(name, 'default')]
        for case in cases:
            if case != 'default':
                moved = np.max(np.abs(fmpy_traces[(name, case)][:, 0] - default[:, 0]))
                assert moved > CHANGED_BY[name], (name, case, moved)


@pytest.mark.parametrize('master', ['libcosimpy', 'ecospy'])
@pytest.mark.parametrize('name,case', [(n, c) for n, cases in CASES.items() for c in cases])
def test_master_matches_fmpy(master, name, case, fmpy_traces):
    run = libcosim_loop if master == 'libcosimpy' else ecos_loop
    trace = run(name, CASES[name][case])
    expected = fmpy_traces[(name, case)]
    diff = np.max(np.abs(trace - expected), axis=0)
    print(f'{master} {name} {case}: max |difference| to fmpy {dict(zip(SIGNALS[name], diff))}')
    assert np.all(diff <= TOLERANCE), diff


def test_bench_decelerates_at_table_1_s_rate(fmpy_traces):
    """Independent of the FMU: the flywheel bench's deceleration at full demand."""
    speed = fmpy_traces[('MRBrakeBench', 'default')][:, 0]
    # Full demand from 0.6 s; the 50 ms lag has settled by 1.0 s.
    k0, k1 = int(round(1.0 / H)) - 1, int(round(1.4 / H)) - 1
    rate = (speed[k0] - speed[k1]) / (0.4)
    expected = (240.3 + 0.5) / 12.77 * 0.24
    assert rate == pytest.approx(expected, rel=1e-3)


def test_simulate_fmu_runs_the_driver_s_scenario(tmp_path):
    """fmpy's simulate_fmu with a scenario set, against `mrpedal simulate`'s CSV."""
    result = simulate_fmu(packed('MRBrakeDriver.fmu'), stop_time=2.0, output_interval=H,
                          start_values={'scenario': 6, 'seed': 1})
    out = tmp_path / 'normal.csv'
    subprocess.run([MRPEDAL, 'simulate', '--scenario', 'normal', '--seed', '1',
                    '--out', str(out)], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith('#')))
    native = {round(float(r['time']), 6): float(r['pedal_displacement']) for r in rows}
    worst = max(abs(native[round(t, 6)] - s) for t, s in zip(result['time'], result['pedal_displacement']))
    # The same function at the same times, but for the round-off of the two clocks
    # (the FMU adds h, the native run takes k*h) times a slope of at most 0.1 m/s.
    assert worst <= 1e-12
    assert max(result['pedal_displacement']) > 0.1


def test_simulate_fmu_stops_the_bench_at_standstill():
    """fmpy asks fmi2Terminated after the bench's fmi2Discard and ends the
    run there: 5.353 s from 24 m/s at full demand (Table 1's 4.526 m/s2 and
    the 50 ms coil lag), well before the 8 s asked for. With
    end_at_standstill off it runs to the end at rest."""
    demand = np.array([(0.0, 1.0), (8.0, 1.0)], dtype=[('time', float), ('brake_demand', float)])
    result = simulate_fmu(packed('MRBrakeBench.fmu'), stop_time=8.0, output_interval=H,
                          input=demand, output=['vehicle_speed', 'stopped'])
    expected = 24.0 / ((240.3 + 0.5) / 12.77 * 0.24) + 0.05
    assert result['time'][-1] == pytest.approx(expected, abs=0.01)
    assert result['vehicle_speed'][-1] == 0.0 and result['stopped'][-1]
    at_rest = simulate_fmu(packed('MRBrakeBench.fmu'), stop_time=8.0, output_interval=H,
                           input=demand, start_values={'end_at_standstill': False},
                           output=['vehicle_speed'])
    assert at_rest['time'][-1] == pytest.approx(8.0)
    assert at_rest['vehicle_speed'][-1] == 0.0
