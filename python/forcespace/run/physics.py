"""What a snapshot records of the physics of the run that took it, ``Snapshot.meta["physics"]``:
the run's physics keywords (:data:`forcespace.run.PHYSICS_KEYWORDS`: contact model,
lubrication, repulsion, the stiffness rule) and the normal stiffness k_n in force at the
snapshot. :func:`forcespace.run.start.continued_physics` continues a run with them
(:func:`forcespace.continue_from`, ``forcespace simulate --from``): the continuation keeps the
stored k_n instead of restarting the stiffness rule at 1e3·σ. :class:`~forcespace.run.Run` sets
it on the snapshots it takes; :func:`with_physics` on those read from a results file that lack
it (files written before: from the point's ``params`` and its time series' ``kn``)."""

from __future__ import annotations

import math

import numpy as np

from ..snapshot import Snapshot
from .description import PHYSICS_KEYWORDS

__all__ = ["snapshot_physics", "with_physics"]


def snapshot_physics(params: dict, kn) -> dict:
    """``Snapshot.meta["physics"]`` of a snapshot of the run with the recorded ``params`` at k_n =
    ``kn`` (F0/a; None if unknown): ``{"engine": {physics keyword: value}, "kn": kn}``."""
    engine = {k: params[k] for k in PHYSICS_KEYWORDS if k in params}
    kn = None if kn is None or not math.isfinite(float(kn)) else float(kn)
    return {"engine": engine, "kn": kn}


def with_physics(point, snapshots: list[Snapshot]) -> list[Snapshot]:
    """``snapshots`` of the point group ``point`` with ``meta["physics"]`` set where they lack it:
    the point's recorded ``params`` and the k_n of its time series at the last row at or before
    each snapshot's strain (the fixed k_n if it was fixed); unchanged for a point without
    ``params`` (an import)."""
    from .. import io, store

    sim = point.get("simulation")
    params = io.read_attrs(sim).get("params") if sim is not None else None
    if not isinstance(params, dict) or not params:
        return snapshots
    ts = store.read_timeseries(point)
    strains = np.asarray(ts.get("strain", []), dtype=np.float64)
    kns = np.asarray(ts.get("kn", []), dtype=np.float64)
    for snap in snapshots:
        if "physics" in snap.meta:
            continue
        kn = params.get("kn_fixed")
        if kn is None and kns.size and kns.size == strains.size:
            row = int(np.searchsorted(strains, float(snap.strain) + 1e-9, side="right")) - 1
            kn = float(kns[max(row, 0)])
        snap.meta["physics"] = snapshot_physics(params, kn)
    return snapshots
