"""Regression results: the outputs of the main scenarios and controller
modes, sampled every 10 ms from a 1 ms master loop, are committed as CSVs in
tests/python/reference/. A test fails when an output moves beyond

    pedal_force, reference_force: 0.01 N     coil_current: 1e-5 A
    pwm_duty, brake_demand: 1e-6             pedal_velocity_estimate: 1e-6 m/s

(the FMU is deterministic; the tolerances only absorb libm differences
between machines). After an intended change of the model, regenerate with

    MRPEDAL_REGENERATE_REFERENCE=1 .venv/bin/python -m pytest tests/python/test_regression.py

and commit the CSVs with the change that explains them.
"""

import csv
import os

import pytest

from conftest import Driver, ramp

HERE = os.path.dirname(os.path.abspath(__file__))
REFERENCE = os.path.join(HERE, 'reference')
COLUMNS = ['pedal_force', 'coil_current', 'pwm_duty', 'reference_force',
           'pedal_velocity_estimate', 'brake_demand']
TOLERANCE = {'pedal_force': 0.01, 'reference_force': 0.01, 'coil_current': 1e-5,
             'pwm_duty': 1e-6, 'brake_demand': 1e-6, 'pedal_velocity_estimate': 1e-6}
MODES = {'open-loop': 1, 'rtzrc': 2, 'pid': 3, 'rtz-only': 4, 'tracking-only': 5}


def intermittent():
    v = 0.080
    d = Driver().hold(0.2)
    for first, back, again in [(60, 30, 90), (80, 40, 110), (100, 50, 120)]:
        d.move_to(first * 1e-3, v).hold(0.3).move_to(back * 1e-3, v).hold(0.2) \
            .move_to(again * 1e-3, v).hold(0.3).move_to(0.0, 1.5 * v).hold(0.5)
    return d


def emergency_pedal():
    return Driver().hold(0.2).move_to(0.120, 0.300).hold(1.5).move_to(0.0, 0.200).hold(0.3)


CASES = [(f'ramp-medium_{mode}', ramp(50), mode) for mode in MODES] + [
    ('ramp-low_rtzrc', ramp(30), 'rtzrc'),
    ('ramp-high_rtzrc', ramp(80), 'rtzrc'),
    ('intermittent_rtzrc', intermittent(), 'rtzrc'),
    ('emergency-pedal_rtzrc', emergency_pedal(), 'rtzrc'),
]


def run(new_pedal, driver, mode):
    pedal = new_pedal(start_values={'controller_mode': MODES[mode]})
    rows = []
    k = 0
    while pedal.time < driver.t - 1e-9:
        pedal.set('pedal_displacement', driver(pedal.time))
        if k % 10 == 0:
            rows.append([round(pedal.time, 6), driver(pedal.time)] + list(pedal.get(*COLUMNS)))
        pedal.step()
        k += 1
    return rows


@pytest.mark.parametrize('name,driver,mode', CASES, ids=[c[0] for c in CASES])
def test_outputs_match_the_reference(new_pedal, name, driver, mode):
    rows = run(new_pedal, driver, mode)
    path = os.path.join(REFERENCE, name + '.csv')
    header = ['time', 'pedal_displacement'] + COLUMNS
    if os.environ.get('MRPEDAL_REGENERATE_REFERENCE'):
        os.makedirs(REFERENCE, exist_ok=True)
        with open(path, 'w', newline='') as f:
            w = csv.writer(f)
            w.writerow(header)
            for row in rows:
                w.writerow([repr(float(x)) for x in row])
    assert os.path.isfile(path), f'{path} missing: regenerate (see module docstring)'
    with open(path) as f:
        reader = csv.reader(f)
        assert next(reader) == header
        reference = [[float(x) for x in row] for row in reader]
    assert len(reference) == len(rows)
    for ref, row in zip(reference, rows):
        assert ref[0] == pytest.approx(row[0], abs=1e-9)
        for j, column in enumerate(COLUMNS):
            a, b = ref[2 + j], row[2 + j]
            assert abs(a - b) <= TOLERANCE[column], \
                f'{name}: {column} at t = {row[0]}: reference {a}, now {b}'
