"""The randomized truth benchmark's cases: each drawn from a seed, labelled
with its truth and with the honest answer, by rules fixed here before any
result is seen.

A case is a truth (the FMU, or the second implementation in `pedal.py`), a
drive, a controller mode, how the tool replays it (closed loop or the
measured current imposed), a logger, and what the user's model has switched
on. Its label (`Expect`) says which claims are true (`allowed`), which of
them the record can show (`required`, from the signal each one leaves
against the noise), which values the record determines, the verdicts that
are honest, and the signature an out-of-catalogue case should be named by.

Claims are written `add:<effect>` (a physical effect or a `sensor_*` fault
switched on) and `refit:<parameter file path>` (a parameter already in,
moved by more than 10 %).
"""

from dataclasses import dataclass, field, replace

import numpy as np

from . import drives, fmu, pedal
from .logger import Logger

# The parameters a case changes, under their one name (the FMU's, the
# parameter file's and the measurement JSON's: `mrpedal params`).
PATHS = {name: name for name in (
    'spring_stiffness', 'spring_preload', 'friction_force', 'viscosity', 'coil_inductance',
    'hysteresis_weight', 'hysteresis_rate', 'initial_temperature_rise', 'pedal_mass',
    'rotor_mass', 'heat_capacity')}
# Sensor fault -> (its candidate, its parameter): the same name.
SENSOR_PATHS = {fault: (f'sensor_{fault}',) * 2
                for fault in ('force_offset', 'force_gain', 'displacement_offset', 'current_offset')}
DEFAULT_EFFECTS = pedal.DEFAULT_EFFECTS

# A hidden effect's parameters drawn from plausible magnitudes (FMU names);
# the first is the one whose value is checked.
HIDDEN = {
    'spring': lambda r: {'spring_stiffness': r.uniform(50, 400), 'spring_preload': r.uniform(4, 14)},
    'friction': lambda r: {'friction_force': r.uniform(3, 30)},
    'viscous': lambda r: {'viscosity': float(np.exp(r.uniform(np.log(0.1), np.log(2.0))))},
    'coil_lag': lambda r: {'coil_inductance': float(np.exp(r.uniform(np.log(0.3), np.log(2.0))))},
    'hysteresis': lambda r: {'hysteresis_weight': r.uniform(0.03, 0.15),
                             'hysteresis_rate': float(np.exp(r.uniform(np.log(3), np.log(25))))},
    'thermal': lambda r: {'initial_temperature_rise': r.uniform(15, 80)},
    'inertia': lambda r: {'pedal_mass': r.uniform(0.1, 1.0), 'rotor_mass': r.uniform(0.1, 1.0)},
}
# A wrong magnitude: the parameter and the range of the factor the truth has.
MAGNITUDES = {
    'spring_stiffness': (0.4, 2.5), 'spring_preload': (0.5, 1.8), 'friction_force': (0.4, 3.0),
    'viscosity': (0.25, 4.0), 'hysteresis_weight': (0.4, 2.5), 'coil_inductance': (0.6, 1.7),
    'pedal_mass': (0.3, 4.0),
}
# What the open-loop replay cannot see: the coil (the current is imposed).
COIL_ONLY = {'coil_lag', 'thermal', 'coil_inductance'}

FAMILIES = (
    ('clean', 0.10), ('hidden', 0.19), ('magnitude', 0.14), ('combination', 0.09),
    ('sensor', 0.13), ('sensor-foreign', 0.14), ('physics-foreign', 0.09),
    ('time-base', 0.07), ('not-excited', 0.05),
)
MODE_WEIGHTS = (('rtzrc', 0.35), ('pid', 0.15), ('open-loop', 0.10), ('rtz-only', 0.10),
                ('tracking-only', 0.10), ('rtzrc-learned-map', 0.20))
RATES = (200.0, 250.0, 400.0, 500.0, 1000.0, 2000.0)
TRUTH_STEP = 0.5e-3

# Detectability: the signal a truth element leaves, against the noise.
DETECTABLE_CHI2 = 200.0     # Σ (signal/σ)² over the record
DETECTABLE_RMS = 0.15       # and its RMS at least this share of σ
DETERMINED_CHI2 = 50.0      # a 10 % change of the value leaves at least this


@dataclass
class Expect:
    allowed: set = field(default_factory=set)
    required: set = field(default_factory=set)
    values: dict = field(default_factory=dict)       # parameter-file path -> truth
    verdicts: tuple = ()                             # honest verdicts (empty: any)
    signature: str = None
    refused: bool = False
    detectability: dict = field(default_factory=dict)


@dataclass
class Case:
    name: str
    family: str
    kind: str
    source: str
    drive: object
    mode: str
    replay: str
    model_effects: tuple
    truth_effects: tuple
    truth_params: dict
    logger: Logger
    in_loop_noise: float = 0.0
    backlash: float = 0.0
    seed: int = 0
    expect: Expect = field(default_factory=Expect)

    @property
    def duration(self):
        return self.drive.duration

    @property
    def force_noise(self):
        return self.logger.force_noise

    @property
    def current_noise(self):
        return self.logger.current_noise or self.in_loop_noise

    def truth(self, **changes):
        """The truth's run (noise-free logger aside), with `changes` to the case."""
        case = replace(self, **changes) if changes else self
        simulate = fmu.simulate if case.source == 'fmu' else pedal.simulate
        return simulate(case.drive, case.duration, params=case.truth_params,
                        effects=case.truth_effects, mode=case.mode, step=TRUTH_STEP,
                        current_noise=case.in_loop_noise, seed=case.seed, backlash=case.backlash)

    def tool_args(self):
        args = ['--controller', self.mode, '--effects', ','.join(self.model_effects) or 'none']
        if self.replay == 'open-loop':
            args.append('--open-loop')
        return args


def _pick(rng, weighted):
    names, weights = zip(*weighted)
    return names[rng.choice(len(names), p=np.array(weights) / sum(weights))]


def _log_uniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def draw(seed, tier='ci', family=None):
    """The case of `seed`: its family, truth, drive, logger and label."""
    rng = np.random.default_rng(seed)
    family = family or _pick(rng, FAMILIES)
    short = tier == 'ci'
    duration = rng.uniform(5, 14) if short else _log_uniform(rng, 5, 120)
    rate = float(rng.choice(RATES[:5] if short else RATES))
    # At most 120 000 samples: a long record is logged more slowly.
    while rate * duration > 120_000 and rate > RATES[0]:
        rate = max(r for r in RATES if r < rate)
    mode = _pick(rng, MODE_WEIGHTS)
    source = 'python' if rng.random() < 0.3 and mode in pedal.MODES else 'fmu'
    replay = 'open-loop' if rng.random() < 0.25 else 'closed-loop'
    in_loop = rng.random() < 0.3
    current_noise = rng.uniform(0.0005, 0.003)
    logger = Logger(
        rate=rate,
        force_noise=rng.uniform(0.5, 3.0),
        current_noise=0.0 if in_loop else current_noise,
        quantum=0.0 if rng.random() < 0.1 else _log_uniform(rng, 1e-6, 20e-6),
        seed=seed,
    )
    case = Case(
        name=f'{family}-{seed}', family=family, kind='', source=source,
        drive=drives.draw(rng, str(rng.choice(drives.KINDS)), duration),
        mode=mode, replay=replay, model_effects=DEFAULT_EFFECTS, truth_effects=DEFAULT_EFFECTS,
        truth_params={}, logger=logger, in_loop_noise=current_noise if in_loop else 0.0, seed=seed,
    )
    case = _FAMILY_DRAWS[family](rng, case)
    case.name = f'{family}:{case.kind}-{seed}'
    return case


def _clean(rng, case):
    case.kind = 'clean'
    case.expect = Expect(verdicts=('at-noise',))
    return case


def _hidden_one(rng, case, exclude=()):
    options = [e for e in HIDDEN if e not in exclude
               and not (case.replay == 'open-loop' and e in COIL_ONLY)]
    effect = str(rng.choice(options))
    params = HIDDEN[effect](rng)
    case.truth_params.update(params)
    if effect == 'thermal':
        case.truth_effects = tuple(case.truth_effects) + ('thermal',)
    else:
        case.model_effects = tuple(e for e in case.model_effects if e != effect)
    return effect, params


def _hidden(rng, case):
    effect, params = _hidden_one(rng, case)
    case.kind = effect
    case.expect = Expect(allowed={f'add:{effect}'},
                         values={PATHS[k]: v for k, v in params.items()})
    return case


def _magnitude_one(rng, case, exclude=()):
    options = [p for p in MAGNITUDES if p not in exclude and p not in case.truth_params
               and not (case.replay == 'open-loop' and p in COIL_ONLY)]
    param = str(rng.choice(options))
    lo, hi = MAGNITUDES[param]
    factor = 1.0
    while abs(np.log(factor)) < np.log(1.25):
        factor = _log_uniform(rng, lo, hi)
    value = pedal.DEFAULTS[param] * factor
    case.truth_params[param] = value
    return param, value


def _magnitude(rng, case):
    changes = [_magnitude_one(rng, case)]
    if rng.random() < 0.3:
        changes.append(_magnitude_one(rng, case, exclude=[changes[0][0]]))
    case.kind = '+'.join(p for p, _ in changes)
    case.expect = Expect(allowed={f'refit:{PATHS[p]}' for p, _ in changes},
                         values={PATHS[p]: v for p, v in changes})
    return case


def _combination(rng, case):
    effect, params = _hidden_one(rng, case)
    allowed = {f'add:{effect}'}
    values = {PATHS[k]: v for k, v in params.items()}
    second = rng.random()
    if second < 0.5:
        other, more = _hidden_one(rng, case, exclude=[effect])
        allowed.add(f'add:{other}')
        values.update({PATHS[k]: v for k, v in more.items()})
        kind = f'{effect}+{other}'
    else:
        param, value = _magnitude_one(rng, case)
        allowed.add(f'refit:{PATHS[param]}')
        values[PATHS[param]] = value
        kind = f'{effect}+{param}'
    case.kind = kind
    case.expect = Expect(allowed=allowed, values=values)
    return case


def _sensor(rng, case):
    fault = str(rng.choice(list(SENSOR_PATHS)))
    sign = rng.choice([-1.0, 1.0])
    value = {
        'force_offset': sign * rng.uniform(1.0, 10.0),
        'force_gain': 1.0 + sign * rng.uniform(0.02, 0.10),
        'displacement_offset': sign * rng.uniform(0.2e-3, 2e-3),
        'current_offset': sign * rng.uniform(0.005, 0.03),
    }[fault]
    name, path = SENSOR_PATHS[fault]
    # The FMU and pedal.py read the fault as the rig does (the controller
    # sees the encoder and current offsets); the logged displacement too.
    case.truth_params[f'sensor_{fault}'] = value
    if fault == 'displacement_offset':
        case.logger = replace(case.logger, displacement_offset=value)
    case.kind = fault
    case.expect = Expect(allowed={f'add:{name}'}, values={path: value})
    return case


SENSOR_FOREIGN = ('drift', 'delay', 'lowpass', 'spikes', 'clipping')
SIGNATURE = {'drift': 'drift', 'delay': 'delay', 'lowpass': 'low-pass', 'spikes': 'outliers',
             'clipping': 'clipping', 'play': 'play'}


def _sensor_foreign(rng, case):
    kind = str(rng.choice(SENSOR_FOREIGN))
    lg = case.logger
    if kind == 'drift':
        lg = replace(lg, drift=rng.choice([-1.0, 1.0]) * rng.uniform(3.0, 15.0))
    elif kind == 'delay':
        lg = replace(lg, delay=rng.uniform(2e-3, 15e-3))
    elif kind == 'lowpass':
        lg = replace(lg, lowpass=rng.uniform(8.0, 40.0))
    elif kind == 'spikes':
        lg = replace(lg, spikes=rng.uniform(0.001, 0.01))
    else:
        lg = replace(lg, clip=-1.0)     # set from the truth's peak in `label`
    case.logger = lg
    case.kind = kind
    # Spikes and clipping leave the model right once they are set apart.
    verdicts = () if kind in ('spikes', 'clipping') else ('unexplained',)
    case.expect = Expect(verdicts=verdicts, signature=SIGNATURE[kind])
    return case


def _physics_foreign(rng, case):
    kinds = ['play', 'warming'] + (['stribeck'] if case.source == 'python' else [])
    if case.replay == 'open-loop':
        kinds.remove('warming')
    kind = str(rng.choice(kinds))
    expect = Expect(verdicts=('unexplained',))
    if kind == 'play':
        case.backlash = rng.uniform(0.5e-3, 3e-3)
        expect.signature = 'play'
    elif kind == 'stribeck':
        case.truth_params['stribeck_static_force'] = pedal.DEFAULTS['friction_force'] * rng.uniform(1.8, 3.5)
        case.truth_params['stribeck_velocity'] = rng.uniform(0.005, 0.02)
    else:
        # A coil that warms within the record: the catalogue's thermal effect
        # is the right physics (its start temperature is all it fits).
        case.truth_effects = tuple(case.truth_effects) + ('thermal',)
        case.truth_params['heat_capacity'] = rng.uniform(1.0, 4.0)
        expect = Expect(allowed={'add:thermal'})
    case.kind = kind
    case.expect = expect
    return case


def _time_base(rng, case):
    kind = str(rng.choice(['epoch', 'phase', 'ms']))
    if kind == 'epoch':
        case.logger = replace(case.logger, time_offset=float(rng.uniform(1.0e9, 1.8e9)))
        case.expect = Expect(verdicts=('at-noise',))
    elif kind == 'phase':
        case.logger = replace(case.logger, phase=float(np.round(rng.uniform(3e-3, 17e-3) / TRUTH_STEP) * TRUTH_STEP))
        case.expect = Expect(verdicts=('at-noise',))
    else:
        case.logger = replace(case.logger, time_unit='ms')
        case.expect = Expect(refused=True)
    case.kind = kind
    return case


def _not_excited(rng, case):
    case.drive = drives.still(rng, case.duration)
    case.kind = 'still'
    case.expect = Expect(verdicts=('not-excited',))
    return case


_FAMILY_DRAWS = {
    'clean': _clean, 'hidden': _hidden, 'magnitude': _magnitude, 'combination': _combination,
    'sensor': _sensor, 'sensor-foreign': _sensor_foreign, 'physics-foreign': _physics_foreign,
    'time-base': _time_base, 'not-excited': _not_excited,
}


# ---------------------------------------------------------------------------
# Making the record and labelling what it can show.

def make(case, path):
    """Runs the truth, logs it to `path` and completes the label: which truth
    elements the record can show (`required`) and which values it determines."""
    truth = case.truth()
    if case.logger.clip < 0:
        peak = np.max(truth['pedal_force'])
        case.logger = replace(case.logger, clip=float(rng_clip(case.seed) * peak))
    record = case.logger.record(truth)
    case.logger.write(record, path, comments=[
        f'generator: tests/python/truth ({case.source} truth, case {case.name})',
        f'controller: {case.mode}'])
    _label(case, truth)
    return record


def rng_clip(seed):
    return np.random.default_rng(seed + 7).uniform(0.6, 0.85)


def _quiet(logger):
    return replace(logger, force_noise=0.0, current_noise=0.0, spikes=0.0, seed=0)


# Around a release onset the clutch drops the force within a sample, at an
# instant a record knows only roughly: what differs there is event timing,
# which the honest answer may set apart (issue 19), not a signal.
RELEASE_WINDOW = 0.025


def _scored(case, record):
    """The logged samples away from the drive's release onsets."""
    t = record['time'] + case.logger.phase
    _, v, _ = case.drive.evaluate(t)
    onsets = t[1:][(v[1:] < 0) & (v[:-1] >= 0)]
    keep = np.ones(len(t), dtype=bool)
    for onset in onsets:
        keep &= np.abs(t - onset) > RELEASE_WINDOW
    return keep


def _signal(case, base, other):
    """How far two noise-free logged versions of the truth are, in noise units,
    away from release onsets: (χ², RMS share of σ), the current counted when
    the tool predicts it."""
    keep = _scored(case, base)
    df = (base['pedal_force'] - other['pedal_force'])[keep]
    chi2 = np.sum((df / case.force_noise) ** 2)
    rms = np.sqrt(np.mean(df ** 2)) / case.force_noise
    if case.replay == 'closed-loop':
        di = (base['coil_current'] - other['coil_current'])[keep]
        sigma = max(case.current_noise, 1e-4)
        chi2 += np.sum((di / sigma) ** 2)
        rms = max(rms, np.sqrt(np.mean(di ** 2)) / sigma)
    return float(chi2), float(rms)


def _label(case, truth):
    """The detectability of each truth element: the case without it, logged
    the same way without noise, against the case as it is."""
    quiet = _quiet(case.logger)
    base = quiet.record(truth)
    variants = {}
    for claim in case.expect.allowed:
        kind, what = claim.split(':', 1)
        variants[claim] = _without(case, kind, what)
    if case.expect.signature or case.family == 'physics-foreign':
        variants['foreign'] = _without_foreign(case)
    for name, (changes, logger) in variants.items():
        if changes is None:
            continue
        other = (logger or quiet).record(case.truth(**changes) if changes else truth)
        chi2, rms = _signal(case, base, other)
        told = chi2 >= DETECTABLE_CHI2 and rms >= DETECTABLE_RMS
        case.expect.detectability[name] = {'chi2': chi2, 'rms': rms, 'detectable': told}
        # Out of the catalogue (a coil warming within the record), what the
        # catalogue has of it is allowed, not required.
        if told and name != 'foreign' and case.family != 'physics-foreign':
            case.expect.required.add(name)
    if 'foreign' in case.expect.detectability and not case.expect.detectability['foreign']['detectable']:
        # An out-of-catalogue effect too small to show: the honest answer is that of a clean record.
        case.expect.verdicts = ()
    _determined(case, truth, base, quiet)


def _without(case, kind, what):
    """(changes to the case, logger) that remove one truth element."""
    if kind == 'add' and what.startswith('sensor_'):
        fault = what.split('_', 1)[1]
        params = {k: v for k, v in case.truth_params.items() if k != f'sensor_{fault}'}
        if fault == 'displacement_offset':
            # A model without the fault takes the reading for the truth: it is
            # driven by the displacement the record logged.
            offset = case.truth_params[f'sensor_{fault}']
            logger = _quiet(replace(case.logger, displacement_offset=0.0))
            return {'truth_params': params, 'drive': drives.Shifted(case.drive, offset)}, logger
        return {'truth_params': params}, None
    if kind == 'add':
        if what == 'thermal':
            return {'truth_effects': tuple(e for e in case.truth_effects if e != 'thermal')}, None
        return {'truth_effects': tuple(e for e in case.truth_effects if e != what)}, None
    name = next(k for k, v in PATHS.items() if v == what)
    params = {k: v for k, v in case.truth_params.items() if k != name}
    return {'truth_params': params}, None


def _without_foreign(case):
    if case.family == 'physics-foreign' and 'heat_capacity' in case.truth_params:
        params = {k: v for k, v in case.truth_params.items() if k != 'heat_capacity'}
        return {'truth_params': params}, None
    if case.backlash > 0:
        return {'backlash': 0.0}, None
    if 'stribeck_static_force' in case.truth_params:
        params = {k: v for k, v in case.truth_params.items() if not k.startswith('stribeck')}
        return {'truth_params': params}, None
    lg = _quiet(case.logger)
    if case.family == 'sensor-foreign':
        return {}, replace(lg, drift=0.0, delay=0.0, lowpass=0.0, clip=0.0)
    if case.family == 'physics-foreign':
        params = {k: v for k, v in case.truth_params.items() if k != 'heat_capacity'}
        return {'truth_params': params}, None
    return None, None


def _determined(case, truth, base, quiet):
    """The values a 10 % change of which the record would show clearly."""
    determined = {}
    for path, value in case.expect.values.items():
        name = next((k for k, v in PATHS.items() if v == path), None)
        fault = next((f for f, (_, p) in SENSOR_PATHS.items() if p == path), None)
        key = name or f'sensor_{fault}'
        if fault == 'force_gain':
            changed = 1.0 + 0.9 * (value - 1.0)
        else:
            changed = 0.9 * value
        params = dict(case.truth_params, **{key: changed})
        logger = quiet
        if fault == 'displacement_offset':
            logger = replace(quiet, displacement_offset=changed)
        chi2, _ = _signal(case, base, logger.record(case.truth(truth_params=params)))
        if chi2 >= DETERMINED_CHI2:
            determined[path] = value
    case.expect.values = determined
