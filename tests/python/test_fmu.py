"""The FMU through fmpy: validation, simulate_fmu, FMU state, reset,
tunable parameters, several instances, bad calls."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import Pedal, ramp


def test_validate_fmu_finds_no_problems(fmu):
    assert validate_fmu(fmu) == []


def test_model_description(model):
    assert model.fmiVersion == '2.0'
    cs = model.coSimulation
    assert cs.modelIdentifier == 'MRBrakePedal'
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.needsExecutionTool
    assert model.modelExchange is None
    names = {v.name: v for v in model.modelVariables}
    for name in ['pedal_displacement', 'pedal_force', 'coil_current', 'pwm_duty',
                 'reference_force', 'pedal_velocity_estimate', 'rtz_active', 'brake_demand',
                 'controller_mode', 'pwm_period', 'tracking_time', 'pid_kp', 'pid_ki',
                 'pid_kd', 'bpcc_force_10', 'noise_seed', 'parameter_file'] + \
            ['enable_' + e for e in ['spring', 'friction', 'viscous', 'coil_lag',
                                     'hysteresis', 'thermal', 'inertia']]:
        assert name in names, name
    assert names['pedal_displacement'].causality == 'input'
    assert names['pedal_displacement'].unit == 'm'
    assert names['pedal_displacement'].displayUnit == 'mm'
    assert names['rtz_active'].type == 'Boolean'
    # An Integer with the codes in its description: libcosim and ecos skip
    # FMI 2.0 Enumeration variables, so an Enumeration could not be set there.
    mode = names['controller_mode']
    assert mode.type == 'Integer'
    assert (mode.min, mode.max, mode.start) == ('1', '6', '2')
    for code, name in enumerate(['open-loop', 'rtzrc', 'pid', 'rtz-only', 'tracking-only',
                                 'rtzrc-learned-map'], 1):
        assert f'{code} {name}' in mode.description
    assert names['pid_kp'].variability == 'tunable'
    assert names['pwm_period'].variability == 'fixed'
    assert len(model.outputs) == sum(v.causality == 'output' for v in model.modelVariables)


def test_simulate_fmu_with_an_input_table(fmu):
    t = np.array([0.0, 0.2, 1.2, 2.5])
    s = np.array([0.0, 0.0, 0.100, 0.100])
    signals = np.array(list(zip(t, s)), dtype=[('time', float), ('pedal_displacement', float)])
    result = simulate_fmu(fmu, stop_time=2.4, output_interval=0.001, input=signals,
                          output=['pedal_force', 'reference_force', 'coil_current',
                                  'brake_demand', 'rtz_active'])
    assert len(result) == 2401
    end = result[-1]
    # Held at 100 mm: the BPCC gives 310 N; the controller holds the force near it.
    assert end['reference_force'] == pytest.approx(310.0, abs=1.0)
    assert abs(end['pedal_force'] - 310.0) < 0.1 * 310.0
    assert end['brake_demand'] == pytest.approx(0.8, abs=0.01)
    assert end['rtz_active']
    assert result['pedal_force'][0] == pytest.approx(0.0, abs=1e-9)


def drive(p, driver, until):
    out = []
    while p.time < until - 1e-9:
        p.set('pedal_displacement', driver(p.time))
        out.append(p.get('pedal_force', 'coil_current', 'brake_demand'))
        p.step()
    return np.array(out)


def test_save_restore_rewinds_bit_identically(new_pedal):
    p = new_pedal()
    d = ramp(50)
    drive(p, d, 1.0)
    state = p.slave.getFMUstate()
    t = p.time
    first = drive(p, d, 2.0)
    p.slave.setFMUstate(state)
    p.time = t
    again = drive(p, d, 2.0)
    assert np.array_equal(first, again)
    p.slave.freeFMUstate(state)


def test_serialized_state_moves_to_another_instance(new_pedal):
    a, b = new_pedal(name='a'), new_pedal(name='b')
    d = ramp(80)
    drive(a, d, 1.3)
    state = a.slave.getFMUstate()
    data = a.slave.serializeFMUstate(state)
    assert bytes(data[:7]) == b'MRPEDAL'
    t = a.time
    expected = drive(a, d, 2.5)
    restored = b.slave.deSerializeFMUstate(data)
    b.slave.setFMUstate(restored)
    b.time = t
    assert np.array_equal(drive(b, d, 2.5), expected)
    # Foreign or damaged bytes are refused with a message.
    damaged = bytearray(data)
    damaged[-1] ^= 0xff
    c = new_pedal(name='c')
    with pytest.raises(FMICallException):
        c.slave.deSerializeFMUstate(bytes(damaged))
    assert 'checksum' in c.messages[-1][2]


def test_reset_starts_over(new_pedal):
    p = new_pedal()
    d = ramp(50)
    first = drive(p, d, 1.5)
    p.set('friction_force', 30.0)
    drive(p, d, 2.0)
    p.slave.reset()
    p.slave.setupExperiment(startTime=0.0)
    p.slave.enterInitializationMode()
    p.slave.exitInitializationMode()
    p.time = 0.0
    assert p.get('friction_force') == 6.5
    assert np.array_equal(drive(p, d, 1.5), first)


def test_tunable_parameter_changes_mid_run(new_pedal):
    base, tuned = new_pedal(name='base'), new_pedal(name='tuned')
    d = ramp(50)
    drive(base, d, 1.3)
    drive(tuned, d, 1.3)
    tuned.set('bpcc_force_6', 250.0)   # 80 mm: 170 N -> 250 N
    tuned.set('friction_force', 25.0)  # 6.5 N -> 25 N
    drive(base, d, 1.9)
    drive(tuned, d, 1.9)
    assert tuned.get('reference_force') > base.get('reference_force') + 30.0
    assert tuned.get('pedal_force') > base.get('pedal_force') + 30.0
    assert tuned.get('friction_force') == 25.0
    # A fixed parameter cannot change mid-run.
    with pytest.raises(FMICallException):
        tuned.set('pwm_period', 0.01)
    assert 'is fixed after initialization' in tuned.messages[-1][2]


def test_two_instances_side_by_side(new_pedal):
    a = new_pedal(name='a', start_values={'controller_mode': 1})
    b = new_pedal(name='b', start_values={'controller_mode': 2})
    c = new_pedal(name='c', start_values={'controller_mode': 1})
    d = ramp(80)
    ra, rb = drive(a, d, 1.0), drive(b, d, 1.0)
    rc = drive(c, d, 1.0)
    assert np.array_equal(ra, rc)
    assert not np.array_equal(ra, rb)


def test_bad_calls_are_refused_and_logged(new_pedal):
    p = new_pedal()
    cases = [
        (lambda: p.slave.setReal([10_000], [1.0]), 'unknown value reference'),
        (lambda: p.slave.setReal([p.vr['pedal_displacement']], [float('nan')]), 'not a finite'),
        (lambda: p.slave.getReal([p.vr['rtz_active']]), 'is of type'),
        (lambda: p.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=-0.001),
         'must be finite and > 0'),
        (lambda: p.slave.doStep(currentCommunicationPoint=5.0, communicationStepSize=0.001),
         'does not match'),
        (lambda: p.slave.setInteger([p.vr['controller_mode']], [3]), 'is fixed after initialization'),
        (lambda: p.slave.setReal([p.vr['pid_kp']], [1e12]), 'outside its range'),
        (lambda: p.slave.enterInitializationMode(), 'not allowed'),
    ]
    for call, expected in cases:
        with pytest.raises(FMICallException) as e:
            call()
        assert 'status 3' in str(e.value)
        assert expected in p.messages[-1][2], p.messages[-1]
        assert p.messages[-1][0] == 3
        p.slave.reset()
        p.slave.setupExperiment(startTime=0.0)
        p.slave.enterInitializationMode()
        p.slave.exitInitializationMode()
        p.time = 0.0


def test_wrong_guid_is_refused(model, unzipped):
    from fmpy.fmi2 import FMU2Slave
    slave = FMU2Slave(guid='{wrong}', unzipDirectory=unzipped,
                      modelIdentifier='MRBrakePedal', instanceName='x')
    with pytest.raises(Exception, match='instantiate'):
        slave.instantiate()


def test_parameter_file(new_pedal, tmp_path):
    path = tmp_path / 'calibrated.json'
    path.write_text('{"format": "mrpedal-parameters", "version": 1, '
                    '"parameters": {"plant": {"friction": {"force": 11.0}}}}')
    p = new_pedal(start_values={'parameter_file': str(path)})
    assert p.get('friction_force') == 11.0


def test_start_values_win_over_the_parameter_file_in_either_order(fmu, tmp_path):
    """fmpy applies `start_values` in dict order: an explicit value beats the
    parameter file whichever comes first, and the file gives the rest."""
    path = tmp_path / 'cal.json'
    path.write_text('{"format": "mrpedal-parameters", "version": 2,'
                    ' "parameters": {"friction_force": 6.639, "pid_kp": 2.5}}')
    for start in ({'friction_force': 20.0, 'parameter_file': str(path)},
                  {'parameter_file': str(path), 'friction_force': 20.0}):
        r = simulate_fmu(fmu, stop_time=0.02, step_size=0.01, start_values=start,
                         output=['friction_force', 'pid_kp'])
        assert r['friction_force'][-1] == 20.0, list(start)
        assert r['pid_kp'][-1] == 2.5, list(start)
