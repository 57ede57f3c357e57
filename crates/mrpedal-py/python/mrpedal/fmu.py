"""The FMU route: a case run through ``MRBrakePedal.fmu`` with fmpy, for
studies that must go through the FMU itself (the native route,
:func:`mrpedal.evaluate`, is about 200 times faster).

One :class:`FmuRunner` holds one FMU instance and resets it between cases
(``fmi2Reset``): instantiating an FMU again for every case is what leaks
and crashes in long fmpy studies. The driver's input (the scenario's
displacement) and the BPCC the force is scored against come from the
native core, so both routes score the same samples in the same way.
"""

from __future__ import annotations

import tempfile
import threading
from typing import Any, Mapping

import numpy as np

from . import _as_dict, _native, effects as _effect_names

_INPUT = "pedal_displacement"
_OUTPUTS = ("pedal_force", "coil_current", "target_current")


class FmuRunner:
    """One instance of the pedal FMU at ``path``, reused for every case."""

    def __init__(self, path: str) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.path = path
        self.model = read_model_description(path)
        self._unzipped = tempfile.TemporaryDirectory(prefix="mrpedal-fmu-")
        extract(path, unzipdir=self._unzipped.name)
        self.variables = {v.name: v for v in self.model.modelVariables}
        self.slave = FMU2Slave(guid=self.model.guid, unzipDirectory=self._unzipped.name,
                               modelIdentifier=self.model.coSimulation.modelIdentifier,
                               instanceName="mrpedal-study")
        self.slave.instantiate()
        self._fresh = True

    def _set(self, name: str, value: Any) -> None:
        v = self.variables.get(name)
        if v is None:
            raise ValueError(f"the FMU has no variable `{name}`")
        if v.type == "Real":
            self.slave.setReal([v.valueReference], [float(value)])
        elif v.type == "Boolean":
            self.slave.setBoolean([v.valueReference], [bool(value)])
        elif v.type == "Integer" and name == "controller_mode":
            code = value if isinstance(value, int) else _native.catalogues()[1].index(value) + 1
            self.slave.setInteger([v.valueReference], [code])
        else:
            self.slave.setInteger([v.valueReference], [int(value)])

    def outputs(self, case: Mapping[str, Any] | Any) -> dict[str, np.ndarray]:
        """Runs one case (a dict or an mrpedal.Case) from a reset instance:
        ``time`` and the outputs ``pedal_force``, ``coil_current``,
        ``target_current`` at every sample, as the native run samples them."""
        d = _as_dict(case)
        columns, _ = _native.simulate(d)
        time = np.frombuffer(columns["time"], dtype="<f8")
        displacement = np.frombuffer(columns[_INPUT], dtype="<f8")
        if not self._fresh:
            self.slave.reset()
        self._fresh = False
        step = float(d.get("step", 1e-3))
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self._set("controller_mode", d.get("controller", "rtzrc"))
        if d.get("effects") is not None:
            on = set(d["effects"])
            for name in _effect_names():
                self._set(f"enable_{name}", name in on)
        for name, value in (d.get("params") or {}).items():
            self._set(name, value)
        self.slave.exitInitializationMode()
        vr_in = [self.variables[_INPUT].valueReference]
        vr_out = [self.variables[n].valueReference for n in _OUTPUTS]
        values = np.empty((len(time), len(_OUTPUTS)))
        for k, x in enumerate(displacement):
            self.slave.setReal(vr_in, [float(x)])
            values[k] = self.slave.getReal(vr_out)
            if k + 1 < len(time):
                # The master's own time k·h, as the native run keeps it.
                self.slave.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
        out = {"time": time}
        out.update({name: values[:, j].copy() for j, name in enumerate(_OUTPUTS)})
        out["bpcc_force"] = np.frombuffer(columns["bpcc_force"], dtype="<f8")
        out["pressing"] = np.frombuffer(columns["phase"], dtype="<f8") == 1.0
        out["control_update"] = np.frombuffer(columns["control_update"], dtype="<f8") == 1.0
        return out

    def evaluate(self, case: Mapping[str, Any] | Any) -> dict[str, float | None]:
        """The case's figures from the FMU's outputs, summed in sample order
        as the native core sums them; no braking time (no vehicle here)."""
        o = self.outputs(case)
        tracking = np.abs(o["pedal_force"] - o["bpcc_force"])[o["pressing"]]
        at_updates = o["pressing"] & o["control_update"]
        current = np.abs(o["target_current"] - o["coil_current"])[at_updates]
        return {
            "mae_force": _sequential_mean(tracking),
            "current_difference_max": float(current.max(initial=0.0)),
            "current_difference_mae": _sequential_mean(current),
            "braking_time": None,
            "peak_force": float(o["pedal_force"].max()),
        }

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
        self._unzipped.cleanup()


def _sequential_mean(x: np.ndarray) -> float:
    # cumsum adds in order, as the core does (np.sum adds pairwise).
    return float(np.cumsum(x)[-1] / len(x)) if len(x) else float("nan")


_RUNNERS = threading.local()


def runner(path: str) -> FmuRunner:
    """This thread's FmuRunner for ``path``: one FMU instance per worker
    thread, made on first use and kept for every later case."""
    cache = getattr(_RUNNERS, "by_path", None)
    if cache is None:
        cache = _RUNNERS.by_path = {}
    if path not in cache:
        cache[path] = FmuRunner(path)
    return cache[path]


def evaluate(cases, path: str) -> list[dict[str, float | None]]:
    """The figures of every case through the FMU at ``path``, one after the
    other on this thread's instance."""
    r = runner(path)
    return [r.evaluate(c) for c in cases]
