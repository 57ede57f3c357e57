"""A driver's foot on the pedal: chains of moves and holds, drawn at random.

A drive is a list of segments evaluated on any time grid with numpy: the
position s (m), its velocity and its acceleration. Moves are either
raised-cosine (velocity continuous, acceleration steps at the ends, like a
relaxed foot) or trapezoidal (constant speed between 30-60 ms ramps, like the
project's scenarios and a test machine). None of this comes from the crate:
the benchmark's drives must not be the scenarios the tool was tuned on.
"""

from dataclasses import dataclass, field

import numpy as np

MM = 1e-3
STROKE = 0.120


@dataclass
class Segment:
    start: float
    duration: float
    a: float            # position at the start, m
    b: float            # position at the end, m
    shape: str          # 'hold', 'cosine', 'trapezoid'
    ramp: float = 0.0   # trapezoid: time to reach the plateau speed, s


@dataclass
class Drive:
    kind: str
    segments: list = field(default_factory=list)

    @property
    def duration(self):
        last = self.segments[-1]
        return last.start + last.duration

    @property
    def end(self):
        return self.segments[-1].b if self.segments else 0.0

    def hold(self, duration):
        self.segments.append(Segment(self._t(), duration, self.end, self.end, 'hold'))
        return self

    def move(self, to, speed, shape='cosine', ramp=0.04):
        """To `to` (m) at a mean (cosine) or plateau (trapezoid) speed (m/s)."""
        to = float(np.clip(to, 0.0, STROKE))
        distance = abs(to - self.end)
        if distance < 1e-6:
            return self.hold(0.05)
        if shape == 'cosine':
            duration = distance / speed
        else:
            accel = speed / ramp
            if distance >= speed * ramp:
                duration = distance / speed + ramp
            else:
                duration = 2.0 * np.sqrt(distance / accel)
        self.segments.append(Segment(self._t(), duration, self.end, to, shape, ramp))
        return self

    def _t(self):
        return self.duration if self.segments else 0.0

    def evaluate(self, t):
        """Position, velocity and acceleration at the times `t` (an array)."""
        t = np.asarray(t, dtype=float)
        s = np.full(t.shape, self.end)
        v = np.zeros(t.shape)
        acc = np.zeros(t.shape)
        for seg in self.segments:
            inside = (t >= seg.start) & (t < seg.start + seg.duration)
            if not inside.any():
                continue
            tau = t[inside] - seg.start
            s[inside], v[inside], acc[inside] = _segment(seg, tau)
        return s, v, acc


def _segment(seg, tau):
    d, sign = abs(seg.b - seg.a), np.sign(seg.b - seg.a)
    if seg.shape == 'hold' or d == 0.0:
        return np.full(tau.shape, seg.a), np.zeros(tau.shape), np.zeros(tau.shape)
    big_d = seg.duration
    if seg.shape == 'cosine':
        u = tau / big_d
        x = d * 0.5 * (1.0 - np.cos(np.pi * u))
        xv = d * np.pi / (2.0 * big_d) * np.sin(np.pi * u)
        xa = d * np.pi ** 2 / (2.0 * big_d ** 2) * np.cos(np.pi * u)
    else:
        # Trapezoid: accelerate for `ramp`, cruise, decelerate for `ramp`.
        ramp = min(seg.ramp, 0.5 * big_d)
        accel = d / (ramp * (big_d - ramp))
        cruise = accel * ramp
        x = np.where(tau < ramp, 0.5 * accel * tau ** 2,
                     np.where(tau > big_d - ramp, d - 0.5 * accel * (big_d - tau) ** 2,
                              0.5 * accel * ramp ** 2 + cruise * (tau - ramp)))
        xv = np.where(tau < ramp, accel * tau,
                      np.where(tau > big_d - ramp, accel * (big_d - tau), cruise))
        xa = np.where(tau < ramp, accel, np.where(tau > big_d - ramp, -accel, 0.0))
    return seg.a + sign * x, sign * xv, sign * xa


KINDS = ('ramps', 'intermittent', 'random', 'pumping', 'slow', 'fast')


def draw(rng, kind, seconds):
    """A drive of `kind` lasting at least `seconds` (it ends at rest on the stop)."""
    drive = Drive(kind).hold(rng.uniform(0.2, 0.6))
    while drive.duration < seconds:
        _BUILDERS[kind](rng, drive)
        # Back to rest between sequences, so every drive also shows the stop.
        drive.move(0.0, rng.uniform(0.04, 0.15), _shape(rng)).hold(rng.uniform(0.3, 0.8))
    return drive


def still(rng, seconds):
    """A pedal that never moves: at rest on its stop, or held somewhere."""
    at = 0.0 if rng.random() < 0.5 else rng.uniform(20, 100) * MM
    drive = Drive('still')
    drive.segments.append(Segment(0.0, seconds, at, at, 'hold'))
    return drive


@dataclass
class Shifted:
    """A drive read by a displacement sensor with an offset: what a model
    that takes the reading for the truth is driven by."""
    drive: Drive
    offset: float

    @property
    def duration(self):
        return self.drive.duration

    def evaluate(self, t):
        s, v, a = self.drive.evaluate(t)
        return s + self.offset, v, a


def _shape(rng):
    return 'cosine' if rng.random() < 0.5 else 'trapezoid'


def _ramps(rng, drive):
    speed = rng.uniform(0.015, 0.12)
    shape = _shape(rng)
    drive.move(rng.uniform(70, 120) * MM, speed, shape, rng.uniform(0.03, 0.06))
    drive.hold(rng.uniform(0.2, 1.0))


def _intermittent(rng, drive):
    speed = rng.uniform(0.03, 0.12)
    shape = _shape(rng)
    first = rng.uniform(40, 100) * MM
    drive.move(first, speed, shape).hold(rng.uniform(0.1, 0.5))
    drive.move(first - rng.uniform(10, 35) * MM, speed, shape).hold(rng.uniform(0.1, 0.4))
    drive.move(min(STROKE, first + rng.uniform(10, 40) * MM), speed, shape)
    drive.hold(rng.uniform(0.1, 0.6))


def _random(rng, drive):
    for _ in range(rng.integers(2, 6)):
        target = rng.uniform(5, 120) * MM
        drive.move(target, rng.uniform(0.02, 0.25), _shape(rng))
        drive.hold(rng.uniform(0.0, 1.5) if rng.random() < 0.8 else 0.02)


def _pumping(rng, drive):
    low, high = rng.uniform(10, 50) * MM, rng.uniform(60, 115) * MM
    rate = rng.uniform(0.8, 3.0)            # pumps per second
    speed = 2.0 * (high - low) * rate
    drive.move(low, speed)
    for _ in range(rng.integers(3, 8)):
        drive.move(high, speed).move(low, speed)


def _slow(rng, drive):
    for _ in range(rng.integers(1, 3)):
        drive.move(rng.uniform(30, 120) * MM, rng.uniform(0.004, 0.02), _shape(rng))
        drive.hold(rng.uniform(0.2, 1.0))


def _fast(rng, drive):
    for _ in range(rng.integers(1, 4)):
        drive.move(rng.uniform(50, 120) * MM, rng.uniform(0.15, 0.4), _shape(rng))
        drive.hold(rng.uniform(0.2, 1.0))


_BUILDERS = {
    'ramps': _ramps,
    'intermittent': _intermittent,
    'random': _random,
    'pumping': _pumping,
    'slow': _slow,
    'fast': _fast,
}
