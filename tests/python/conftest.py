"""Shared helpers of the fmpy tests: find the FMU, drive it step by step."""

import os
import shutil
import tempfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FMU = os.environ.get('MRPEDAL_FMU', os.path.join(ROOT, 'target', 'fmu', 'MRBrakePedal.fmu'))
# build.rs packs the bench, the driver and the SSP beside the pedal.
FMU_DIR = os.path.dirname(FMU)
MRPEDAL = os.path.join(ROOT, 'target', 'release', 'mrpedal')


def packed(name):
    """A file build.rs packs into target/fmu (MRBrakeBench.fmu, PedalOnBench.ssp, ...)."""
    path = os.path.join(FMU_DIR, name)
    if not os.path.isfile(path):
        pytest.fail(f'{path} is missing: build it first with `cargo build --release`', pytrace=False)
    return path


def import_master(name):
    """A co-simulation master's Python package, or a skip with the reason."""
    try:
        return __import__(name)
    except (ImportError, OSError) as exc:   # OSError: a shared library missing (libtbb.so.12)
        pytest.skip(f'{name} cannot be imported ({exc.__class__.__name__}: {exc}); '
                    'install it with `.venv/bin/pip install -r tests/python/requirements.txt` '
                    '(ecospy also needs libtbb.so.12: `bash .ci/system-packages.sh`)')


def fmu_path():
    if not os.path.isfile(FMU):
        pytest.fail(f'{FMU} is missing: build it first with `cargo build --release` '
                    '(build.rs packs target/fmu/MRBrakePedal.fmu)', pytrace=False)
    return FMU


@pytest.fixture(scope='session')
def fmu():
    return fmu_path()


@pytest.fixture(scope='session')
def unzipped(fmu):
    from fmpy import extract
    directory = extract(fmu, unzipdir=tempfile.mkdtemp(prefix='mrpedal-fmu-'))
    yield directory
    shutil.rmtree(directory, ignore_errors=True)


@pytest.fixture(scope='session')
def model(fmu):
    from fmpy import read_model_description
    return read_model_description(fmu)


_KEEP_ALIVE = []


class Pedal:
    """One FMU instance driven by a hand-written master loop (fmpy's FMU2Slave)."""

    def __init__(self, model, unzipped, name='pedal', start_values=None, logger=None,
                 initialize=True):
        from fmpy.fmi2 import FMU2Slave
        self.model = model
        self.vr = {v.name: v.valueReference for v in model.modelVariables}
        self.types = {v.name: v.type for v in model.modelVariables}
        self.messages = []
        kwargs = {}
        self.slave = FMU2Slave(guid=model.guid, unzipDirectory=unzipped,
                               modelIdentifier=model.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(loggingOn=True, callbacks=self._callbacks())
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.time = 0.0
        for key, value in (start_values or {}).items():
            self.set(key, value)
        if initialize:   # else the caller sets values and exits initialization mode
            self.slave.exitInitializationMode()

    def _callbacks(self):
        """Callbacks with a logger of our own per instance.

        fmpy's logger proxy keeps one Python logger for the whole process, so
        it cannot tell instances apart. The FMU always calls the logger as
        (env, instance, status, category, "%s", text): a callback with six
        fixed arguments receives the text directly (x86_64/aarch64 Linux
        calling conventions pass the variadic argument like a fixed one)."""
        from ctypes import CFUNCTYPE, c_char_p, c_int, c_void_p, cast
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
            fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy import calloc, free

        def log(env, instance, status, category, fmt, text):
            self.messages.append((status, category.decode(), text.decode()))

        six = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p, c_char_p)(log)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = cast(six, fmi2CallbackLoggerTYPE)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # Keep the thunks alive as long as the process: the FMU may log until freed.
        _KEEP_ALIVE.append((six, callbacks))
        return callbacks

    def set(self, name, value):
        vr = [self.vr[name]]
        kind = self.types[name]
        if kind == 'Real':
            self.slave.setReal(vr, [float(value)])
        elif kind in ('Integer', 'Enumeration'):
            self.slave.setInteger(vr, [int(value)])
        elif kind == 'Boolean':
            self.slave.setBoolean(vr, [bool(value)])
        else:
            self.slave.setString(vr, [value])

    def get(self, *names):
        values = [self.slave.getReal([self.vr[n]])[0] if self.types[n] == 'Real'
                  else self.slave.getBoolean([self.vr[n]])[0] for n in names]
        return values[0] if len(values) == 1 else values

    def step(self, h=0.001):
        self.slave.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


@pytest.fixture
def new_pedal(model, unzipped):
    made = []

    def make(**kwargs):
        p = Pedal(model, unzipped, **kwargs)
        made.append(p)
        return p
    yield make
    for p in made:
        try:
            p.slave.freeInstance()
        except Exception:
            pass


RAMP_TIME = 0.040


class Driver:
    """Pedal displacement against time: moves with a trapezoidal velocity
    profile (RAMP_TIME to reach the plateau speed), holds in between."""

    def __init__(self):
        self.segments = []   # (start, duration, from, to, speed)
        self.t = 0.0
        self.s = 0.0

    def hold(self, duration):
        self.segments.append((self.t, duration, self.s, self.s, 0.0))
        self.t += duration
        return self

    def move_to(self, to, speed):
        distance = abs(to - self.s)
        accel = speed / RAMP_TIME
        if distance >= speed * RAMP_TIME:
            duration = distance / speed + RAMP_TIME
        else:
            duration = 2.0 * (distance / accel) ** 0.5
        self.segments.append((self.t, duration, self.s, to, speed))
        self.t += duration
        self.s = to
        return self

    def __call__(self, t):
        for start, duration, a, b, speed in self.segments:
            if start <= t < start + duration:
                break
        else:
            return self.s
        if a == b:
            return a
        tau = t - start
        distance = abs(b - a)
        accel = speed / RAMP_TIME
        cruise = min(speed, (distance * accel) ** 0.5)
        ramp = cruise / accel
        if tau < ramp:
            d = 0.5 * accel * tau * tau
        elif tau > duration - ramp:
            r = duration - tau
            d = distance - 0.5 * accel * r * r
        else:
            d = 0.5 * accel * ramp * ramp + cruise * (tau - ramp)
        return a + d if b > a else a - d

    def phase(self, t):
        for start, duration, a, b, _ in self.segments:
            if start <= t < start + duration:
                return 'pressing' if b > a else ('releasing' if b < a else 'holding')
        return 'holding'


def ramp(speed_mm_s):
    """The `ramp-*` scenarios: rest 0.2 s, press 0 -> 120 mm, hold 0.5 s, release, rest 0.3 s."""
    v = speed_mm_s * 1e-3
    return Driver().hold(0.2).move_to(0.120, v).hold(0.5).move_to(0.0, v).hold(0.3)
