"""Cases spread over a Dask cluster: :func:`evaluate` maps chunks of cases
onto the workers, each of which evaluates its chunk in-process.

The same code runs on a ``LocalCluster`` and on a real cluster
(``Client("tcp://scheduler:8786")``) whose workers have this package
installed (and, for the FMU route, can read the FMU at the same path).
The rows come back in input order and equal :func:`mrpedal.evaluate`'s,
bit for bit.
"""

from __future__ import annotations

from typing import Any, Iterable

from . import CaseLike, _as_dict, _native


def _native_chunk(chunk: list[dict[str, Any]]) -> list[dict[str, float | None]]:
    # One thread per task: the worker's threads run tasks side by side
    # (the GIL is released), so a chunk takes one core and Dask balances them.
    return _native.evaluate(chunk, 1)


def _fmu_chunk(chunk: list[dict[str, Any]], path: str) -> list[dict[str, float | None]]:
    from . import fmu
    return fmu.evaluate(chunk, path)


def evaluate(client: Any, cases: Iterable[CaseLike], chunk: int = 250,
             route: str = "native", fmu: str | None = None) -> list[dict[str, float | None]]:
    """The figures of every case, computed on ``client``'s workers.

    ``chunk`` cases go to a worker at a time: a few hundred keep Dask's
    per-task cost (about a millisecond) small against the chunk's work.
    ``route="fmu"`` runs the cases through the FMU at ``fmu`` with fmpy
    instead: one instance per worker thread, reset between cases. Every
    case is checked here first; ValueError names the first bad one.
    """
    dicts = [_as_dict(c) for c in cases]
    for index, d in enumerate(dicts):
        try:
            _native.check(d)
        except ValueError as e:
            raise ValueError(f"case {index}: {e}") from None
    if chunk < 1:
        raise ValueError(f"chunk {chunk}: must be at least 1")
    chunks = [dicts[k:k + chunk] for k in range(0, len(dicts), chunk)]
    if route == "native":
        futures = client.map(_native_chunk, chunks, pure=False)
    elif route == "fmu":
        if fmu is None:
            raise ValueError("route='fmu' needs fmu=PATH of MRBrakePedal.fmu")
        futures = client.map(_fmu_chunk, chunks, path=fmu, pure=False)
    else:
        raise ValueError(f"unknown route `{route}`; use native or fmu")
    rows: list[dict[str, float | None]] = []
    for part in client.gather(futures):
        rows.extend(part)
    return rows
