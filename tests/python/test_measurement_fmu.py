"""A parameter file calibrated by `mrpedal fit` and loaded into the FMU
(through its `parameter_file` variable) reproduces the CLI's force error on
the same record: on the samples the CLI scores (its JSON lists those it sets
apart, such as release onsets), with the model's controller reading its own
current as the FMU's does (`--feedback own`)."""

import json
import os
import subprocess

import numpy as np

from conftest import ROOT, Pedal

MRPEDAL = os.environ.get('MRPEDAL_BIN', os.path.join(ROOT, 'target', 'release', 'mrpedal'))


def read_record(path):
    with open(path) as fh:
        lines = [ln for ln in fh if not ln.startswith('#')]
    header = lines[0].strip().split(',')
    table = np.loadtxt(lines[1:], delimiter=',')
    return {name: table[:, k] for k, name in enumerate(header)}


def test_calibrated_file_in_the_fmu_reproduces_the_cli_error(model, unzipped, tmp_path):
    data, params = tmp_path / 'd.csv', tmp_path / 'p.json'
    subprocess.run([MRPEDAL, 'synth', '--scenario', 'ramp-high', '--hidden', 'friction',
                    '--effect-param', 'friction_force=20', '--out', str(data)], check=True)
    out = subprocess.run([MRPEDAL, 'fit', str(data), '--effects',
                          'spring,viscous,coil_lag,hysteresis,inertia', '--add', 'friction',
                          '--feedback', 'own', '--out', str(params), '--json'],
                         check=True, capture_output=True)
    cli = json.loads(out.stdout)
    rec = read_record(data)
    t, s, f = rec['time'], rec['pedal_displacement'], rec['pedal_force']
    pedal = Pedal(model, unzipped, start_values={'parameter_file': str(params)})
    force = np.empty(len(t))
    for k in range(len(t)):
        pedal.set('pedal_displacement', s[k])
        force[k] = pedal.get('pedal_force')
        if k + 1 < len(t):
            pedal.step(t[k + 1] - t[k])
    pedal.free()
    scored = np.ones(len(t), dtype=bool)
    for start, end, _ in cli['screening']['set_apart']:
        scored[start:end] = False
    assert cli['screening']['control_phase'] == 0.0
    assert not cli['screening']['feedback_from_record']
    mae = float(np.mean(np.abs(force - f)[scored]))
    assert abs(mae - cli['after']['mae_force']) < 1e-6, (mae, cli['after']['mae_force'])
    assert mae < 0.5 * cli['before']['mae_force']
