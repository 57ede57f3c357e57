"""The robustness cases of rtzrc-learned-map (controller_mode 6) through the
FMU, as `mrpedal paper` runs them natively (docs/model.md §6): in each case
the truth is changed through the FMU's parameters while the controller's
nominal coil keeps its defaults (the controller is not told); the learned map
is trained on presses other than the scored ones (ramp-low, ramp-high and
intermittent braking, twice), its tunable `learned_map_rate` is set to 0
before the scored 50 mm/s ramp, and RTZRC drives the same presses. Scored:
the force-tracking MAE against the BPCC over the pressing phase.

Checked: the learned map is never worse than RTZRC and at least 25 % better
on average, and each MAE is the one `mrpedal paper --json` reports natively."""

import json
import os
import subprocess

import pytest

from conftest import Driver, ROOT, ramp

STEP = 0.001
PERIOD_STEPS = 20          # pwm_period / STEP: each scenario starts on the control grid
RTZRC, LEARNED_MAP = 2, 6


def intermittent():
    v = 0.080
    d = Driver().hold(0.2)
    for first, back, again in [(60, 30, 90), (80, 40, 110), (100, 50, 120)]:
        d.move_to(first * 1e-3, v).hold(0.3).move_to(back * 1e-3, v).hold(0.2) \
            .move_to(again * 1e-3, v).hold(0.3).move_to(0.0, 1.5 * v).hold(0.5)
    return d


TRAINING = [ramp(30), ramp(80), intermittent()] * 2   # experiments::training_for("ramp-medium")
SCORED = ramp(50)


def start(model, name):
    return next(float(v.start) for v in model.modelVariables if v.name == name)


def cases(model):
    """The robustness cases as FMU start values (experiments::ROBUSTNESS)."""
    s = lambda name: start(model, name)   # noqa: E731
    return {
        'coil 40 K warm': {'enable_thermal': True, 'initial_temperature_rise': 40.0},
        'coil inductance +30 %': {'coil_inductance': s('coil_inductance') * 1.3},
        'hysteresis weight x 2': {'hysteresis_weight': s('hysteresis_weight') * 2.0},
        'spring x 2': {'spring_stiffness': s('spring_stiffness') * 2.0},
        'friction x 1.5': {'friction_force': s('friction_force') * 1.5},
        'supply voltage -10 %': {'supply_voltage': s('supply_voltage') * 0.9},
        'typical sensor noise': {'noise_force': 1.0, 'noise_current': 0.003,
                                 'noise_friction_fluctuation': 0.05},
    }


def pchip(xs, ys):
    """The BPCC's interpolation (docs/model.md §7, src/controller/bpcc.rs)."""
    n = len(xs)
    h = [xs[k + 1] - xs[k] for k in range(n - 1)]
    delta = [(ys[k + 1] - ys[k]) / h[k] for k in range(n - 1)]
    d = [0.0] * n
    for k in range(1, n - 1):
        if delta[k - 1] * delta[k] > 0.0:
            w1, w2 = 2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k])

    def end(h0, h1, m0, m1):
        e = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        sign = lambda x: (x > 0) - (x < 0)   # noqa: E731
        if sign(e) != sign(m0):
            return 0.0
        if sign(m0) != sign(m1) and abs(e) > 3.0 * abs(m0):
            return 3.0 * m0
        return e
    d[0] = end(h[0], h[1], delta[0], delta[1])
    d[-1] = end(h[-1], h[-2], delta[-1], delta[-2])

    def force(s):
        if s <= xs[0]:
            return ys[0]
        if s >= xs[-1]:
            return ys[-1]
        k = max(j for j in range(n - 1) if xs[j] <= s)
        t = (s - xs[k]) / h[k]
        t2, t3 = t * t, t * t * t
        return ((2 * t3 - 3 * t2 + 1) * ys[k] + (t3 - 2 * t2 + t) * h[k] * d[k]
                + (-2 * t3 + 3 * t2) * ys[k + 1] + (t3 - t2) * h[k] * d[k + 1])
    return force


class Master:
    """Steps one FMU instance to the communication points k·STEP, as the
    native experiments do (a minute of summed 1 ms steps would drift off the
    control grid)."""

    def __init__(self, pedal):
        self.pedal, self.k = pedal, 0

    def step(self):
        t, self.k = self.k * STEP, self.k + 1
        self.pedal.slave.doStep(currentCommunicationPoint=t,
                                communicationStepSize=self.k * STEP - t)

    def rest_to_grid(self):
        while self.k % PERIOD_STEPS:
            self.pedal.set('pedal_displacement', 0.0)
            self.step()

    def drive(self, driver):
        self.rest_to_grid()
        for j in range(round(driver.t / STEP)):
            self.pedal.set('pedal_displacement', driver(j * STEP))
            self.step()

    def score(self, driver, bpcc):
        self.rest_to_grid()
        errors = []
        steps = round(driver.t / STEP)
        for j in range(steps + 1):
            s = driver(j * STEP)
            self.pedal.set('pedal_displacement', s)
            if driver.phase(j * STEP) == 'pressing':
                errors.append(abs(self.pedal.get('pedal_force') - bpcc(s)))
            if j < steps:
                self.step()
        return sum(errors) / len(errors)


def scored_mae(new_pedal, model, mode, changes):
    pedal = new_pedal(start_values={'controller_mode': mode, **changes})
    bpcc = pchip([start(model, f'bpcc_displacement_{k}') for k in range(11)],
                 [start(model, f'bpcc_force_{k}') for k in range(11)])
    master = Master(pedal)
    for driver in TRAINING:
        master.drive(driver)
    master.rest_to_grid()
    pedal.set('learned_map_rate', 0.0)   # tunable: no learning from the scored press
    return master.score(SCORED, bpcc)


@pytest.fixture(scope='module')
def native():
    """`mrpedal paper --json`'s robustness cases, if the command-line tool is built."""
    exe = os.path.join(ROOT, 'target', 'release', 'mrpedal')
    if not os.path.isfile(exe):
        return None
    out = subprocess.run([exe, 'paper', '--json'], check=True, capture_output=True, text=True)
    return {c['case']: c for c in json.loads(out.stdout)['robustness']['cases']}


def test_the_fmu_offers_the_mode_and_its_tunable_parameters(model):
    names = {v.name: v for v in model.modelVariables}
    assert '6 rtzrc-learned-map' in names['controller_mode'].description
    assert names['controller_mode'].max == '6'
    for name, unit in [('learned_map_rate', '1'), ('learned_map_limit', 'N'),
                       ('learned_map_lead', '1'), ('learned_map_plausible_error', '1')]:
        v = names[name]
        assert (v.causality, v.variability, v.unit) == ('parameter', 'tunable', unit), name
        assert 'rtzrc-learned-map' in v.description


def test_robustness_cases_through_the_fmu(new_pedal, model, native):
    reductions = []
    for case, changes in cases(model).items():
        rtzrc = scored_mae(new_pedal, model, RTZRC, changes)
        learned = scored_mae(new_pedal, model, LEARNED_MAP, changes)
        print(f'{case:<24} RTZRC {rtzrc:5.2f} N, rtzrc-learned-map {learned:5.2f} N')
        assert learned <= rtzrc, case
        reductions.append(1.0 - learned / rtzrc)
        if native is not None:
            row = native[case]
            assert rtzrc == pytest.approx(row['rtzrc']['medium'], abs=1e-6), case
            assert learned == pytest.approx(row['rtzrc-learned-map']['medium'], abs=1e-6), case
    assert len(reductions) == 7
    assert sum(reductions) / len(reductions) >= 0.25
