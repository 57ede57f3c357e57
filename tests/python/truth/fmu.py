"""Truths from the FMU itself (target/fmu/MRBrakePedal.fmu), run by fmpy's
FMU2Slave in a loop of this module's own: the foot's displacement set before
every step, the sensors read after it.

`simulate` has the signature of `pedal.simulate`, so a case runs on either truth.
"""

import os
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
FMU = os.environ.get('MRPEDAL_FMU', os.path.join(ROOT, 'target', 'fmu', 'MRBrakePedal.fmu'))
EFFECTS = ('spring', 'friction', 'viscous', 'coil_lag', 'hysteresis', 'thermal', 'inertia')
MODES = ('open-loop', 'rtzrc', 'pid', 'rtz-only', 'tracking-only', 'rtzrc-learned-map')

_unpacked = {}


def _unzipped():
    """The FMU unpacked once per process."""
    if 'dir' not in _unpacked:
        from fmpy import extract, read_model_description
        if not os.path.isfile(FMU):
            raise FileNotFoundError(f'{FMU} is missing: build it with `cargo build --release`')
        _unpacked['model'] = read_model_description(FMU)
        _unpacked['dir'] = extract(FMU, unzipdir=tempfile.mkdtemp(prefix='mrpedal-truth-'))
    return _unpacked['model'], _unpacked['dir']


def simulate(drive, duration, params=None, effects=None, mode='rtzrc', step=0.5e-3,
             current_noise=0.0, seed=0, backlash=0.0, start_values=None):
    """The FMU on `drive` for `duration` s at a fixed communication step.

    `params` are FMU parameter names (friction_force, ...); `effects` the
    enable_* switches that are on (None: the FMU's defaults); `current_noise`
    the FMU's own current-sensor noise, which its controller sees (in-loop);
    `backlash` free travel between the foot and the damper side, applied to
    the displacement the FMU is given. Returns numpy arrays at every step."""
    from fmpy.fmi2 import FMU2Slave
    model, unzipped = _unzipped()
    vr = {v.name: v.valueReference for v in model.modelVariables}
    kinds = {v.name: v.type for v in model.modelVariables}
    slave = FMU2Slave(guid=model.guid, unzipDirectory=unzipped,
                      modelIdentifier=model.coSimulation.modelIdentifier, instanceName='truth')
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        values = {'controller_mode': MODES.index(mode) + 1, 'noise_current': current_noise,
                  'noise_seed': seed}
        if effects is not None:
            values.update({f'enable_{e}': e in effects for e in EFFECTS})
        values.update(params or {})
        values.update(start_values or {})
        for name, value in values.items():
            if kinds[name] == 'Real':
                slave.setReal([vr[name]], [float(value)])
            elif kinds[name] == 'Boolean':
                slave.setBoolean([vr[name]], [bool(value)])
            else:
                slave.setInteger([vr[name]], [int(value)])
        slave.exitInitializationMode()
        return _run(slave, vr, drive, duration, step, backlash)
    finally:
        slave.terminate()
        slave.freeInstance()


def _run(slave, vr, drive, duration, step, backlash):
    n = int(round(duration / step)) + 1
    t = np.arange(n) * step
    foot, _, _ = drive.evaluate(t)
    inputs = [vr['pedal_displacement']]
    outputs = [vr['pedal_force'], vr['coil_current'], vr['true_coil_current']]
    force, current, true_current = np.zeros(n), np.zeros(n), np.zeros(n)
    damper_side = 0.0
    set_real, get_real, do_step = slave.setReal, slave.getReal, slave.doStep
    for k in range(n):
        damper_side = min(max(damper_side, foot[k] - 0.5 * backlash), foot[k] + 0.5 * backlash)
        set_real(inputs, [min(max(damper_side, 0.0), 0.12)])
        force[k], current[k], true_current[k] = get_real(outputs)
        if k + 1 < n:
            do_step(t[k], step)
    return {'time': t, 'pedal_displacement': foot, 'pedal_force': force,
            'coil_current': current, 'true_coil_current': true_current}
