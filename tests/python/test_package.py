"""The Python package mrpedal (crates/mrpedal-py, issue 23): native runs,
the batch engine from Python, Dask and the FMU route.

Serial, rayon and a Dask LocalCluster of two worker processes give the
same rows bit for bit; a Case pickles; bad names are refused with the
command line's messages; an FMU instance reset between cases runs a case
as a fresh instance does."""

import os
import pickle
import subprocess

import numpy as np
import pytest

from conftest import MRPEDAL, fmu_path

mrpedal = pytest.importorskip('mrpedal', reason='the wheel is installed by tests/run_all.sh')


def cases():
    """A small study: scenarios (braking ones too) x controllers x a plant change."""
    out = []
    for k, scenario in enumerate(['ramp-high', 'intermittent', 'emergency', 'static']):
        for controller, params in [('pid', {'pid_kp': 2.0, 'pid_ki': 40.0}),
                                   ('rtzrc', {'friction_force': 9.75}),
                                   ('rtzrc-learned-map', {}),
                                   ('open-loop', {'enable_thermal': True,
                                                  'initial_temperature_rise': 40.0})]:
            out.append({'scenario': scenario, 'controller': controller, 'params': params,
                        'seed': k})
    out.append(mrpedal.Case('normal', 'pid', {'pid_kd': 0.002}, effects=['spring', 'friction'],
                            step=0.002, seed=5, vehicle='quarter-car'))
    return out


def exact(rows):
    """Rows as the bits of their floats (None stays None)."""
    return [{k: (v.hex() if isinstance(v, float) else v) for k, v in r.items()} for r in rows]


@pytest.fixture(scope='module')
def client():
    distributed = pytest.importorskip('distributed')
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_simulate_returns_the_columns_and_figures_of_a_run():
    r = mrpedal.simulate('ramp-medium')
    assert 400 < r['pedal_force'].max() < 600
    assert r['time'].dtype == np.float64 and len(r['time']) == len(r['phase']) == 5881
    assert 'vehicle_speed' not in r     # no vehicle on a ramp
    assert r['figures'] == mrpedal.evaluate([{'scenario': 'ramp-medium'}])[0]
    braking = mrpedal.simulate('emergency', controller='pid', seed=1)
    assert braking['figures']['braking_time'] > 4.0 and braking['vehicle_speed'][-1] == 0.0
    # The force is scored against bpcc_force over the pressing phase.
    pressing = r['phase'] == 1
    mae = np.cumsum(np.abs(r['pedal_force'] - r['bpcc_force'])[pressing])[-1] / pressing.sum()
    assert mae == r['figures']['mae_force']


def test_the_columns_are_those_mrpedal_simulate_writes(tmp_path):
    subprocess.run([MRPEDAL, 'simulate', '--scenario', 'emergency', '--out', 'run.csv'],
                   cwd=tmp_path, check=True, capture_output=True)
    with open(tmp_path / 'run.csv') as f:
        header = next(line for line in f if not line.startswith('#')).strip().split(',')
    names = [h.split(' ')[0].split('[')[0] for h in header]
    r = mrpedal.simulate('emergency')
    assert [n for n in r if n not in ('bpcc_force', 'control_update', 'figures')] == names


def test_serial_rayon_and_dask_rows_are_bit_identical(client):
    study = cases()
    serial = [mrpedal.evaluate([c], workers=1)[0] for c in study]
    assert exact(mrpedal.evaluate(study)) == exact(serial)
    assert exact(mrpedal.evaluate(study, workers=2)) == exact(serial)
    assert exact(mrpedal.dask.evaluate(client, study, chunk=3)) == exact(serial)
    assert len({r['mae_force'] for r in serial}) > 10     # the cases differ
    assert serial[8]['braking_time'] is not None and serial[0]['braking_time'] is None  # emergency, ramp


def test_a_case_pickles_and_travels_as_its_dict():
    case = mrpedal.Case('ramp-low', 'pid', {'pid_kp': 3.0}, effects=('spring',), seed=2)
    again = pickle.loads(pickle.dumps(case))
    assert again == case and again.as_dict() == case.as_dict()
    assert mrpedal.evaluate([again]) == mrpedal.evaluate([case.as_dict()])
    assert mrpedal.Case(**case.as_dict()) == case
    assert case.replace(seed=3).seed == 3


def sweep_error(tmp_path, header, row):
    """What `mrpedal sweep` says about a design of one case."""
    (tmp_path / 'd.csv').write_text(f'{header}\n{row}\n')
    run = subprocess.run([MRPEDAL, 'sweep', 'd.csv', '--out', 'r.csv'], cwd=tmp_path,
                         capture_output=True, text=True)
    assert run.returncode != 0
    return run.stderr.strip().split('line 2: ', 1)[1]


@pytest.mark.parametrize('case,header,row', [
    ({'scenario': 'ramp-medium', 'params': {'pid_kq': 2.0}}, 'scenario,pid_kq', 'ramp-medium,2'),
    ({'scenario': 'ramp-medium', 'params': {'friction_force': -1.0}},
     'scenario,friction_force', 'ramp-medium,-1'),
    ({'scenario': 'ramp-mediun'}, 'scenario', 'ramp-mediun'),
    ({'scenario': 'ramp-medium', 'controller': 'pdi'}, 'scenario,controller', 'ramp-medium,pdi'),
    ({'scenario': 'ramp-medium', 'effects': ['frition']}, 'scenario,effects', 'ramp-medium,frition'),
    ({'scenario': 'ramp-medium', 'params': {'plant.friction.force': 3.0}},
     'scenario,plant.friction.force', 'ramp-medium,3'),
])
def test_bad_names_and_values_are_refused_with_the_command_lines_message(tmp_path, case, header,
                                                                          row):
    cli = sweep_error(tmp_path, header, row)
    with pytest.raises(ValueError) as error:
        mrpedal.evaluate([{'scenario': 'ramp-low'}, case])
    assert str(error.value) == f'case 1: {cli}'
    with pytest.raises(ValueError) as error:
        mrpedal.Case(**case)
    assert str(error.value) == cli


def test_unknown_keys_and_wrong_types_are_refused():
    with pytest.raises(ValueError, match='unknown key `scenaro`'):
        mrpedal.evaluate([{'scenaro': 'ramp-low'}])
    with pytest.raises(ValueError, match='`controller_mode` = 2.5 is not a controller mode'):
        mrpedal.evaluate([{'scenario': 'ramp-low', 'params': {'controller_mode': 2.5}}])
    with pytest.raises(TypeError):
        mrpedal.evaluate([3])


def test_the_robustness_cases_and_the_grid_searched_gains_are_the_papers():
    named = dict(mrpedal.robustness_cases())
    assert named['spring x 2'] == {'spring_stiffness': 200.0}
    assert named['coil 40 K warm'] == {'enable_thermal': True, 'initial_temperature_rise': 40.0}
    kp, ki, kd = mrpedal.tuned_pid()
    # The grid search again, through evaluate: the same winner.
    grid = [(p, i, d) for p in [0.5, 1.0, 2.0, 4.0, 8.0] for i in [10.0, 20.0, 40.0, 80.0, 160.0]
            for d in [0.0, 0.002]]
    scored = ['ramp-low', 'ramp-medium', 'ramp-high', 'intermittent']
    rows = mrpedal.evaluate([{'scenario': s, 'controller': 'pid',
                              'params': {'pid_kp': p, 'pid_ki': i, 'pid_kd': d}}
                             for p, i, d in grid for s in scored])
    sums = [sum(r['mae_force'] for r in rows[4 * k:4 * k + 4]) for k in range(len(grid))]
    assert grid[sums.index(min(sums))] == (kp, ki, kd)


def fmu_cases():
    return [{'scenario': 'static', 'controller': 'pid', 'params': {'pid_kp': 3.0}},
            {'scenario': 'static', 'effects': ['spring'], 'params': {'friction_force': 9.0}}]


def test_a_reset_fmu_instance_runs_a_case_as_a_fresh_one(fmu):
    from mrpedal.fmu import FmuRunner
    first, second = fmu_cases()
    used = FmuRunner(fmu)
    fresh = FmuRunner(fmu)
    try:
        a = used.outputs(first)
        used.outputs(second)
        again = used.outputs(first)       # after fmi2Reset
        other = fresh.outputs(second)
        for name in ('pedal_force', 'coil_current', 'target_current'):
            assert np.array_equal(again[name], a[name]), name
            assert np.array_equal(used.outputs(second)[name], other[name]), name
        # The FMU route scores as the native one does.
        for case in fmu_cases():
            route, native = used.evaluate(case), mrpedal.evaluate([case])[0]
            for key in ('mae_force', 'peak_force', 'current_difference_mae'):
                assert route[key] == pytest.approx(native[key], rel=1e-9, abs=1e-12), key
    finally:
        used.close()
        fresh.close()


def test_the_fmu_route_runs_on_dask_workers(client, fmu):
    study = fmu_cases()
    rows = mrpedal.dask.evaluate(client, study, chunk=1, route='fmu', fmu=os.path.abspath(fmu))
    native = mrpedal.evaluate(study)
    assert [r['mae_force'] for r in rows] == pytest.approx([r['mae_force'] for r in native],
                                                           rel=1e-9)


def test_help_describes_the_package():
    assert 'evaluate' in mrpedal.__doc__ and 'five-line study' in mrpedal.__doc__
    for f in (mrpedal.evaluate, mrpedal.simulate, mrpedal.Case, mrpedal.dask.evaluate):
        assert f.__doc__ and len(f.__doc__) > 100, f
