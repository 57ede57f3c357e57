"""What a rig's logger makes of a truth: sensor effects applied to the truth's
signals at its own step, then sampling at the logging rate and writing a CSV.

Everything here happens outside the pedal: offsets and gains of the force
sensor, its delay and low-pass, drift, spikes, clipping, an encoder's steps,
white noise, and the time column's faults (an epoch offset, a unit, a clock
that does not start on the controller's grid)."""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Logger:
    rate: float = 1000.0            # Hz
    force_noise: float = 1.0        # N, white
    current_noise: float = 0.002    # A, white (added by the logger, outside the loop)
    quantum: float = 0.0            # m, encoder step of the logged displacement (0: none)
    displacement_offset: float = 0.0
    force_offset: float = 0.0
    force_gain: float = 1.0
    drift: float = 0.0              # N reached at the end of the record (linear from 0)
    delay: float = 0.0              # s, of the force channel
    lowpass: float = 0.0            # Hz, first-order cut-off of the force channel (0: none)
    spikes: float = 0.0             # fraction of force samples hit by a spike
    spike_size: tuple = (30.0, 150.0)
    clip: float = 0.0               # N: force readings above are clipped (0: none)
    phase: float = 0.0              # s of truth time before the first logged sample
    time_offset: float = 0.0        # s added to the written time (an epoch clock)
    time_unit: str = 's'            # unit the time column is written in
    seed: int = 0
    extra: dict = field(default_factory=dict)

    def record(self, truth):
        """The logged record (dict of arrays at the logging rate) of a truth run."""
        rng = np.random.default_rng(self.seed)
        t = truth['time']
        step = t[1] - t[0]
        force = self.force_gain * truth['pedal_force'] + self.force_offset
        if self.lowpass > 0:
            force = _first_order(force, step, 1.0 / (2 * np.pi * self.lowpass))
        if self.delay > 0:
            force = np.interp(t - self.delay, t, force)
        force = force + self.drift * (t - t[0]) / max(t[-1] - t[0], 1e-9)
        every = int(round(1.0 / (self.rate * step)))
        start = int(round(self.phase / step))
        k = np.arange(start, len(t), every)
        out = {
            'time': t[k] - t[start],
            'pedal_displacement': truth['pedal_displacement'][k] + self.displacement_offset,
            'pedal_force': force[k] + self.force_noise * rng.standard_normal(len(k)),
            'coil_current': truth['coil_current'][k] + self.current_noise * rng.standard_normal(len(k)),
        }
        if self.quantum > 0:
            out['pedal_displacement'] = np.round(out['pedal_displacement'] / self.quantum) * self.quantum
        if self.spikes > 0:
            hit = rng.random(len(k)) < self.spikes
            size = rng.uniform(*self.spike_size, hit.sum()) * rng.choice([-1.0, 1.0], hit.sum())
            out['pedal_force'][hit] += size
            out['spike_count'] = int(hit.sum())
        if self.clip > 0:
            out['clipped'] = int((out['pedal_force'] >= self.clip).sum())
            out['pedal_force'] = np.minimum(out['pedal_force'], self.clip)
        return out

    def write(self, record, path, comments=()):
        """The record as a CSV the tool reads; the time column in `time_unit`."""
        scale = {'s': 1.0, 'ms': 1e3}[self.time_unit]
        time = (record['time'] + self.time_offset) * scale
        columns = [time, record['pedal_displacement'], record['pedal_force'], record['coil_current']]
        with open(path, 'w') as f:
            for line in comments:
                f.write(f'# {line}\n')
            f.write('time,pedal_displacement,pedal_force,coil_current\n')
            for row in zip(*columns):
                f.write('%.15g,%.9g,%.7g,%.7g\n' % row)


def _first_order(x, step, tau):
    """A first-order low-pass (exact for a signal held over each step)."""
    a = np.exp(-step / tau)
    y = np.empty_like(x)
    y[0] = x[0]
    for k in range(1, len(x)):
        y[k] = x[k - 1] + (y[k - 1] - x[k - 1]) * a
    return y
