"""Records made through the FMU (fmpy) with a driver of this test's own,
logged at 500 Hz and post-processed as a rig's logger would (noise, a load
cell's gain, an encoder's steps, 2 mm of play between pedal and damper), then
diagnosed by the `mrpedal` command line: what it says against the truth
(docs/model.md §14)."""

import json
import math
import os
import subprocess

import numpy as np

from conftest import ROOT, Pedal

MRPEDAL = os.environ.get('MRPEDAL_BIN', os.path.join(ROOT, 'target', 'release', 'mrpedal'))

STEP = 0.0005      # the FMU's communication step, s
LOG_STEP = 0.002   # the logger's, s (500 Hz)

# Raised-cosine moves (target mm, duration s) each followed by a hold (s).
PROFILE = [(50.0, 0.8, 0.4), (25.0, 0.5, 0.3), (105.0, 1.1, 0.6), (75.0, 0.4, 0.3),
           (118.0, 0.6, 0.7), (0.0, 1.0, 0.5), (90.0, 0.5, 0.3), (0.0, 0.8, 0.4),
           (65.0, 2.2, 0.8), (0.0, 1.3, 0.5)]


def foot(t):
    at, start = 0.3, 0.0
    if t < at:
        return 0.0
    for target, duration, hold in PROFILE:
        to = target * 1e-3
        if t < at + duration:
            u = (t - at) / duration
            return start + (to - start) * 0.5 * (1.0 - math.cos(math.pi * u))
        at += duration
        if t < at + hold:
            return to
        at += hold
        start = to
    return start


def duration():
    return 0.3 + sum(d + h for _, d, h in PROFILE)


def record(model, unzipped, path, start_values=None, play=0.0, gain=1.0, quantum=0.0, seed=4):
    """Drives the FMU with the foot (through `play` of free travel) and logs it."""
    rng = np.random.default_rng(seed)
    values = {'noise_friction_fluctuation': 0.05, 'noise_seed': 3}
    values.update(start_values or {})
    pedal = Pedal(model, unzipped, start_values=values)
    per_log = round(LOG_STEP / STEP)
    steps = round(duration() / STEP)
    damper = 0.0
    rows = []
    for k in range(steps + 1):
        t = k * STEP
        s = foot(t)
        damper = max(min(damper, s + 0.5 * play), s - 0.5 * play, 0.0)
        pedal.set('pedal_displacement', damper)
        if k % per_log == 0:
            force, current = pedal.get('pedal_force', 'coil_current')
            logged = round(s / quantum) * quantum if quantum > 0 else s
            rows.append((t, logged, gain * force + rng.normal(0.0, 1.0),
                         current + rng.normal(0.0, 0.003)))
        if k < steps:
            pedal.step(STEP)
    pedal.free()
    with open(path, 'w') as fh:
        fh.write('# generator: tests/python/test_diagnosis_fmu.py (the FMU through fmpy)\n')
        fh.write('time,pedal_displacement,pedal_force,coil_current\n')
        for r in rows:
            fh.write('%.4f,%.7f,%.4f,%.5f\n' % r)


def calibrate(path, *args):
    out = subprocess.run([MRPEDAL, 'calibrate', str(path), '--json', *args],
                         check=True, capture_output=True)
    return json.loads(out.stdout)


def physical(v):
    return [a for a in v['added'] if not a.startswith('sensor_')]


def test_a_wrong_spring_through_the_fmu_is_a_refit_round(model, unzipped, tmp_path):
    data = tmp_path / 'spring.csv'
    record(model, unzipped, data, start_values={'spring_stiffness': 250.0})
    v = calibrate(data)
    assert any(r['action'] == 'refit' for r in v['rounds']), v['rounds']
    assert physical(v) == [], v['added']
    k = v['parameters']['spring_stiffness']['value']
    assert 225.0 < k < 275.0, k
    assert v['adequacy']['verdict'] == 'at-noise', v['adequacy']['message']


def test_a_load_cell_gain_through_the_fmu_is_a_sensor_fault(model, unzipped, tmp_path):
    data = tmp_path / 'gain.csv'
    record(model, unzipped, data, gain=1.08)
    v = calibrate(data)
    assert v['added'][0] == 'sensor_force_gain', v['added']
    assert physical(v) == [], v['added']
    gain = v['parameters']['sensor_force_gain']['value']
    assert 1.06 < gain < 1.10, gain
    # The calibrated file carries the gain into the FMU: the fitted error is reproduced there.
    params = tmp_path / 'p.json'
    subprocess.run([MRPEDAL, 'calibrate', str(data), '--out', str(params)], check=True,
                   capture_output=True)
    saved = json.loads(params.read_text())
    assert abs(saved['parameters']['sensor_force_gain'] - gain) < 1e-9


def test_play_through_the_fmu_is_unexplained(model, unzipped, tmp_path):
    data = tmp_path / 'play.csv'
    record(model, unzipped, data, play=0.002, quantum=2 * math.pi * 0.150 / 10000)
    v = calibrate(data)
    a = v['adequacy']
    assert a['verdict'] == 'unexplained', a['message']
    assert a['ratio'] > 5.0, a['ratio']
    assert 'nothing' not in v['summary'], v['summary']
    assert physical(v) == [], v['added']
