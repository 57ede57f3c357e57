"""PedalOnBench.ssp as it is, in libcosimpy, ecospy and fmpy.ssp: driver -> pedal ->
bench, 1 ms steps. Emergency braking (the SSP as shipped) and normal
braking (the driver's `scenario` set to 6 through the master's API at load,
the archive untouched) must stop within 2 % of the native runs of
`mrpedal simulate` with the same seed, which are `mrpedal paper`'s
emergency I and normal III (sim::run on the flywheel bench).

fmpy reads the SSD through its SSP 1.0 schema (XSD validation) and simulates
it with its own master, which does not apply an SSD's inline parameter values
by itself: the test hands it the values fmpy parsed from the SSD.

The braking time is what `mrpedal paper` reports (Recording::braking_time):
from the first sample with a brake demand to the first sample at standstill.

At standstill the bench ends the run (`end_at_standstill`, on by default):
its next fmi2DoStep answers fmi2Discard with fmi2Terminated true. libcosim
stops there (its step() returns false: "bench: Step not complete"); Ecos
ignores every status an FMU returns and steps on to the stop time; fmpy.ssp
raises on fmi2Discard, so its run sets `end_at_standstill` false.
"""

import csv
import subprocess

import pytest

from conftest import MRPEDAL, import_master, packed

H = 0.001
STEPS = 8000            # the SSP's DefaultExperiment stopTime, 8 s
SEED = 1                # the SSP's driver seed: the paper's runs emergency I and normal III
SCENARIO = {'emergency': 5, 'normal': 6}
TOLERANCE = 0.02        # relative, on the braking time


def braking_time(samples):
    """(time, brake_demand, vehicle_speed) samples -> the time from the first demand to standstill."""
    start = next((t for t, d, _ in samples if d > 0.0), None)
    if start is None:
        return None
    return next((t - start for t, _, v in samples if t > start and v <= 0.0), None)


@pytest.fixture(scope='module')
def native(tmp_path_factory):
    times = {}
    for name in SCENARIO:
        out = tmp_path_factory.mktemp('native') / f'{name}.csv'
        subprocess.run([MRPEDAL, 'simulate', '--scenario', name, '--seed', str(SEED),
                        '--vehicle', 'bench', '--out', str(out)], check=True, capture_output=True)
        with open(out) as f:
            rows = list(csv.DictReader(line for line in f if not line.startswith('#')))
        times[name] = braking_time([(float(r['time']), float(r['brake_demand']),
                                     float(r['vehicle_speed'])) for r in rows])
    return times


def run_libcosim(scenario):
    import_master('libcosimpy')
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(ssp_path=packed('PedalOnBench.ssp'),
                                             step_size=round(H * 1e9))
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    assert sorted(index) == ['bench', 'driver', 'pedal']
    vr = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
          for name, i in index.items()}
    if scenario is not None:
        # An initial value set through the execution overrides the SSP's parameter binding.
        assert execution.integer_initial_value(index['driver'], vr['driver']['scenario'], scenario)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    samples = []
    for k in range(STEPS):
        if not execution.step():
            break
        demand = observer.last_real_values(index['pedal'], [vr['pedal']['brake_demand']])[0]
        speed = observer.last_real_values(index['bench'], [vr['bench']['vehicle_speed']])[0]
        samples.append(((k + 1) * H, demand, speed))
    # The run ended where the vehicle stopped: the step after the first
    # sample at standstill, refused by the bench alone.
    from libcosimpy._internal import get_last_error_message
    at_rest = [t for t, _, v in samples if v <= 0.0]
    assert at_rest and len(samples) < STEPS, 'libcosim stepped past the standstill'
    assert samples[-1][0] == pytest.approx(at_rest[0]), (samples[-1][0], at_rest[0])
    assert 'bench: Step not complete' in get_last_error_message()
    applied = observer.last_integer_values(index['driver'], [vr['driver']['scenario'],
                                                             vr['driver']['seed']])
    return samples, list(applied)


def run_ecos(scenario):
    import_master('ecospy')
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level('warn')
    with EcosSimulation(ssp_path=packed('PedalOnBench.ssp'), step_size=H) as sim:
        if scenario is None:
            # Ecos applies an SSP's parameter values only as the named parameter set.
            assert sim.init(parameter_set='emergency-I')
        else:
            # Set before init, which exits initialization mode (scenario and seed are fixed).
            sim.set_integer('driver::scenario', scenario)
            sim.set_integer('driver::seed', SEED)
            assert sim.init()
        samples = []
        for k in range(STEPS):
            sim.step()
            samples.append(((k + 1) * H, sim.get_real('pedal::brake_demand'),
                            sim.get_real('bench::vehicle_speed')))
        applied = [sim.get_integer('driver::scenario'), sim.get_integer('driver::seed')]
        sim.terminate()
    return samples, applied


def run_fmpy(scenario):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    path = packed('PedalOnBench.ssp')
    ssd = read_ssd(path, validate=True)  # raises on any departure from the SSP 1.0 XSD
    shipped = ParameterSet(name='emergency-I')
    for component in ssd.system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                shipped.parameters += [Parameter(name=f'{component.name}.{p.name}', type=p.type,
                                                 value=p.value) for p in values.parameters]
    if scenario is not None:
        for p in shipped.parameters:
            if p.name == 'driver.scenario':
                p.value = str(scenario)
    # fmpy.ssp raises on the bench's fmi2Discard at standstill (fmpy sets a
    # Boolean to `value != 0.0`, so False, not the string "false").
    shipped.parameters.append(Parameter(name='bench.end_at_standstill', type='Boolean',
                                        value=False))
    result = simulate_ssp(path, stop_time=STEPS * H, step_size=H, parameter_set=shipped)
    # fmpy records each row with the time at the start of the step it just took.
    samples = [(t + H, d, v) for t, d, v in zip(result['time'], result['pedal.brake_demand'],
                                                result['bench.vehicle_speed'])]
    # fmpy records connectors the FMUs output, not parameters: no read-back; the
    # braking times (normal is over a second longer) show the values took.
    return samples, None


MASTERS = {'libcosimpy': run_libcosim, 'ecospy': run_ecos, 'fmpy': run_fmpy}


@pytest.mark.parametrize('name', list(SCENARIO))
@pytest.mark.parametrize('master', list(MASTERS))
def test_ssp_stops_as_the_native_run(master, name, native):
    samples, applied = MASTERS[master](None if name == 'emergency' else SCENARIO[name])
    assert applied is None or applied == [SCENARIO[name], SEED]
    t = braking_time(samples)
    print(f'{master} {name}: braking time {t} s, native {native[name]} s')
    assert t is not None, f'{master}: the vehicle never stopped'
    assert t == pytest.approx(native[name], rel=TOLERANCE)
    # The pedal released after standstill: the demand falls back to 0 by the
    # end (libcosim stops at standstill, before the release).
    assert samples[-1][1] == 0.0 or name == 'normal' or master == 'libcosimpy'


def test_the_two_scenarios_differ(native):
    """Normal braking takes over a second longer: a master that ignored the override fails."""
    assert native['normal'] - native['emergency'] > 1.0
