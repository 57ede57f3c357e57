"""mrpedal: the MR-damper brake pedal simulator's native core, from Python.

A run is named by a *case*: a scenario, a controller mode, parameters by
the names the FMU gives them (``pid_kp``, ``friction_force``, ...; see
:func:`parameters`), the effects switched on, the sample step and the
driver's seed. The same case means the same run here, in
``mrpedal sweep DESIGN.csv`` and in the FMU.

- :func:`simulate` runs one case and returns its samples as NumPy arrays
  (the columns ``mrpedal simulate`` writes) and its figures;
- :func:`evaluate` returns the figures of many cases, computed on all
  cores with the GIL released, in input order, bit-identical to
  evaluating them one by one;
- :mod:`mrpedal.dask` spreads cases over a Dask cluster, natively or
  through the FMU with fmpy.

The figures of a run (:data:`FIGURES`): ``mae_force`` (force-tracking MAE
against the BPCC over the pressing phase, N), ``current_difference_max``
and ``current_difference_mae`` (``|I1 - I|`` at the control updates of the
pressing phase, A), ``braking_time`` (s; None unless the scenario brakes a
vehicle) and ``peak_force`` (N).

A five-line study::

    import mrpedal
    cases = [{"scenario": s, "controller": "pid", "params": {"pid_kp": kp}}
             for s in ("ramp-low", "ramp-high") for kp in (1.0, 2.0, 4.0)]
    for case, row in zip(cases, mrpedal.evaluate(cases)):
        print(case["scenario"], case["params"], round(row["mae_force"], 2))
"""

from __future__ import annotations

import dataclasses
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import _native

__all__ = [
    "Case",
    "FIGURES",
    "controllers",
    "effects",
    "evaluate",
    "parameters",
    "robustness_cases",
    "scenarios",
    "simulate",
    "tuned_pid",
]

__version__: str = _native.__version__

#: The names of a run's figures, in the order of a ``mrpedal sweep`` row.
FIGURES: tuple[str, ...] = tuple(_native.FIGURES)

_SCENARIOS, _CONTROLLERS, _EFFECTS, _VEHICLES = _native.catalogues()


def scenarios() -> list[str]:
    """The scenario names (``mrpedal simulate --help`` describes them)."""
    return list(_SCENARIOS)


def controllers() -> list[str]:
    """The controller mode names (``rtzrc``, ``pid``, ...)."""
    return list(_CONTROLLERS)


def effects() -> list[str]:
    """The switchable effects (``spring``, ``friction``, ...)."""
    return list(_EFFECTS)


@dataclasses.dataclass(frozen=True)
class Case:
    """One run of a study, checked when it is made.

    The fields are the keys of a case dict: ``Case(**d)`` and
    ``case.as_dict()`` convert between the two. A Case pickles (it is plain
    data), so it travels to Dask workers and subprocesses.

    - ``scenario``: a name of :func:`scenarios`;
    - ``controller``: a name of :func:`controllers` (default ``rtzrc``);
    - ``params``: parameter name to value (float, bool, or a mode's name),
      applied last, so ``controller_mode`` or ``enable_friction`` here win;
    - ``effects``: the effects switched on (None: all but thermal);
    - ``step``: sample step, s (default 1 ms, at most the PWM period);
    - ``seed``: the driver's run-to-run variation (0: the nominal driver);
      the rig noise has its own seed, the parameter ``noise_seed``;
    - ``vehicle``: ``bench`` or ``quarter-car``, for the braking scenarios.

    Raises ValueError with the command line's message for an unknown name
    or a value outside its range.
    """

    scenario: str
    controller: str = "rtzrc"
    params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    effects: Sequence[str] | None = None
    step: float = 1e-3
    seed: int = 0
    vehicle: str = "bench"

    def __post_init__(self) -> None:
        # A copy: a caller's dict changed later does not change the case.
        object.__setattr__(self, "params", dict(self.params))
        if self.effects is not None:
            object.__setattr__(self, "effects", tuple(self.effects))
        _native.check(self.as_dict())

    def as_dict(self) -> dict[str, Any]:
        """The case as a dict, the form :func:`evaluate` also takes."""
        d = {
            "scenario": self.scenario,
            "controller": self.controller,
            "params": dict(self.params),
            "step": self.step,
            "seed": self.seed,
            "vehicle": self.vehicle,
        }
        if self.effects is not None:
            d["effects"] = list(self.effects)
        return d

    def replace(self, **changes: Any) -> "Case":
        """A copy with some fields changed (``params`` replaced whole)."""
        return dataclasses.replace(self, **changes)


CaseLike = Case | Mapping[str, Any]


def _as_dict(case: CaseLike) -> dict[str, Any]:
    if isinstance(case, Case):
        return case.as_dict()
    if isinstance(case, dict):
        return case
    if isinstance(case, Mapping):
        return dict(case)
    raise TypeError(f"a case is a dict or an mrpedal.Case, not {type(case).__name__}")


def evaluate(cases: Iterable[CaseLike], workers: int | None = None) -> list[dict[str, float | None]]:
    """The figures of every case, one dict per case, in input order.

    Runs on ``workers`` threads (None: one per core) with the GIL released;
    the rows do not depend on ``workers``: they equal those of evaluating
    each case alone, bit for bit. Every case is checked before any runs:
    ValueError names the first bad one (``case 3: unknown parameter ...``).
    """
    return _native.evaluate([_as_dict(c) for c in cases], workers)


def simulate(
    scenario: str | Case,
    controller: str = "rtzrc",
    params: Mapping[str, Any] | None = None,
    effects: Sequence[str] | None = None,
    step: float = 1e-3,
    seed: int = 0,
    vehicle: str = "bench",
) -> dict[str, Any]:
    """One run: a dict of NumPy arrays and the run's figures.

    The arrays are ``time`` and the columns ``mrpedal simulate`` writes
    (``pedal_displacement``, ``pedal_force``, ``coil_current``, ...,
    ``phase`` with 1 pressing, 0 holding, -1 releasing; ``brake_torque``
    and ``vehicle_speed`` for the braking scenarios), plus ``bpcc_force``
    (the BPCC at each sample's displacement, what ``mae_force`` scores the
    force against) and ``control_update`` (1 at a controller update).
    ``result["figures"]`` holds the figures, as :func:`evaluate` gives
    them. The arguments are a case's fields (see :class:`Case`), or a Case.
    """
    if isinstance(scenario, Case):
        case = scenario.as_dict()
    else:
        case = Case(scenario, controller, params or {}, effects, step, seed, vehicle).as_dict()
    columns, figures = _native.simulate(case)
    out: dict[str, Any] = {name: np.frombuffer(data, dtype="<f8") for name, data in columns.items()}
    out["figures"] = figures
    return out


def parameters() -> list[dict[str, Any]]:
    """Every parameter: ``name``, ``unit``, ``default``, ``range`` (None
    for a switch, the mode and the seed), ``tunable``, ``description``; as
    ``mrpedal params`` lists them."""
    return _native.parameters()


def robustness_cases() -> list[tuple[str, dict[str, Any]]]:
    """The paper's robustness cases (``mrpedal paper``): ``(name, params)``,
    each the parameters its change of the plant moves from the defaults
    (the controller is not told). Put them in a case's ``params``."""
    return [(name, dict(params)) for name, params in _native.robustness_cases()]


def tuned_pid() -> tuple[float, float, float]:
    """``(kp, ki, kd)`` of the paper's PID grid search: the lowest summed
    ``mae_force`` over ramp-low, ramp-medium, ramp-high and intermittent."""
    return _native.tuned_pid()


# The submodules, so `mrpedal.dask.evaluate` works after `import mrpedal`;
# neither imports Dask or fmpy until it is used.
from . import dask, fmu  # noqa: E402
