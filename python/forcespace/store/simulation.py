"""``<point>/simulation/``: the simulator's (or an import's) output (docs/results-file.md).

* ``timeseries`` — table, one row per output step (units: :data:`forcespace.trajectory.TIMESERIES_UNITS`
  for the simulator, the importer's own for LF_DEM);
* ``summary`` — group whose attributes are the steady-state summary (``outcome``, means and
  block errors, …);
* ``snapshots/NNNN`` — snapshot records (:mod:`forcespace.store.snapshot`);
* ``checkpoint`` — the state a run resumes from: datasets ``positions`` [a], ``radii`` [a],
  ``contact_pairs`` [1], ``contact_stretch`` [a]; attributes ``lx``, ``ly``, ``strain``,
  ``time``, ``step``, ``kn``, ``params``, and the step history the next step reads
  (``carry_dt_next``, ``carry_prev_max_slip``, ``carry_window_overlap``, ``carry_soften_windows``,
  ``carry_soften_overlap``, ``carry_jam_count``, ``carry_stall_count``) and the matrix pattern
  in use (datasets ``pattern_pairs`` [1], ``pattern_disp`` [a], attribute ``pattern_strain``):
  with them a resumed run is bitwise the uninterrupted one; absent in files written before
  2026-12-21 (a resume then rebuilds them and continues statistically, not bitwise);
* attributes ``outcome``, ``params`` (the simulator) or ``source`` (an import).
"""

from __future__ import annotations

from collections.abc import Iterable

import h5py
import numpy as np

from .. import io
from ..trajectory import TIMESERIES_UNITS, SimulationResult
from .lineage import FRESH, check_replace, discard, replace_simulation, run_id
from .protocol import read_protocol
from .snapshot import list_snapshots, read_snapshot, read_snapshots, write_snapshot

__all__ = [
    "write_simulation",
    "read_simulation",
    "read_checkpoint",
    "read_timeseries",
    "read_summary",
    "read_outcome",
    "write_import",
    "copy_simulation",
    "has_checkpoint",
    "steady_snapshots",
]


def _stage(point: h5py.Group, create: bool = False) -> h5py.Group:
    return io.stage_group(point, "simulation", create=create)


def write_simulation(
    point: h5py.Group,
    *,
    params: dict,
    timeseries: dict,
    checkpoint: dict,
    snapshots: list,
    summary: dict | None,
    outcome: str,
    replace: bool = False,
) -> h5py.Group:
    """Write (or update) the simulator's records of ``point``: the time series ``timeseries``
    (column → 1D array, written as the table ``simulation/timeseries``; units of
    :data:`~forcespace.trajectory.TIMESERIES_UNITS`), the snapshots not yet stored (numbered in
    order), the checkpoint (replaced), the attributes ``outcome`` and ``params`` and, when
    ``summary`` is given (the run ended), the ``summary`` group and a provenance record.
    ``replace``: delete the whole ``simulation/`` group first (a new run: no record of an
    earlier run or an import is kept beside it); else the run continues the one stored there.
    Either way the stages derived from the simulation are invalidated (the one rule of every
    writer: :func:`forcespace.store.lineage.replace_simulation`, called with ``fresh=replace``)."""
    g = replace_simulation(point, fresh=replace, continues=not replace)
    if timeseries:
        io.append_table(g, "timeseries", timeseries, {k: TIMESERIES_UNITS[k] for k in timeseries})
    sg = g.require_group("snapshots")
    for k, s in enumerate(snapshots):
        name = f"{k:04d}"
        if name not in sg:
            write_snapshot(sg, s, name)
    if "checkpoint" in g:
        del g["checkpoint"]
    c = g.create_group("checkpoint")
    io.write_array(c, "positions", checkpoint["positions"], "a")
    io.write_array(c, "radii", checkpoint["radii"], "a")
    io.write_array(c, "contact_pairs", np.asarray(checkpoint["contact_pairs"], dtype=np.int64).reshape(-1, 2), "1")
    io.write_array(c, "contact_stretch", np.asarray(checkpoint["contact_stretch"]).reshape(-1, 2), "a")
    io.write_attrs(
        c,
        {
            "lx": float(checkpoint["lx"]),
            "ly": float(checkpoint["ly"]),
            "strain": float(checkpoint["strain"]),
            "time": float(checkpoint["time"]),
            "step": int(checkpoint["step"]),
            "kn": float(checkpoint["kn"]),
            "params": dict(params),
        },
    )
    if checkpoint.get("carry"):
        io.write_attrs(c, {f"carry_{k}": v for k, v in checkpoint["carry"].items()})
    if checkpoint.get("pattern_pairs") is not None:
        io.write_array(c, "pattern_pairs", np.asarray(checkpoint["pattern_pairs"], dtype=np.int64).reshape(-1, 2), "1")
        io.write_array(c, "pattern_disp", np.asarray(checkpoint["pattern_disp"], dtype=np.float64).reshape(-1, 2), "a")
        io.write_attrs(c, {"pattern_strain": float(checkpoint["pattern_strain"])})
    if "protocol_strain" in checkpoint:  # under a shear protocol (forcespace.protocols)
        io.write_attrs(c, {"protocol_strain": float(checkpoint["protocol_strain"])})
    io.write_attrs(g, {"outcome": outcome, "params": dict(params)})
    if summary is not None:
        if "summary" in g:
            del g["summary"]
        io.write_attrs(g.create_group("summary"), summary)
        io.write_provenance(point.file, params, {"packing": int(params["seed"])}, stage="simulation")
    return g


def has_checkpoint(point: h5py.Group) -> bool:
    """Whether the point holds a simulator checkpoint to resume from."""
    return "simulation" in point and "checkpoint" in point["simulation"]


def read_checkpoint(point: h5py.Group) -> dict | None:
    """The checkpoint state of ``point`` (keys ``positions``, ``radii``, ``lx``, ``ly``,
    ``strain``, ``time``, ``step``, ``kn``, ``contact_pairs``, ``contact_stretch``, ``params``,
    and ``carry`` — the step history — and ``pattern_pairs``, ``pattern_disp``,
    ``pattern_strain`` — the matrix pattern — where the file has them), or None when there is
    none."""
    if not has_checkpoint(point):
        return None
    c = point["simulation"]["checkpoint"]
    a = io.read_attrs(c)
    extra = {"protocol_strain": a["protocol_strain"]} if "protocol_strain" in a else {}
    carry = {k[len("carry_") :]: a[k] for k in a if k.startswith("carry_")}
    if carry:
        extra["carry"] = carry
    if "pattern_pairs" in c and "pattern_strain" in a:
        extra["pattern_pairs"] = io.read_array(c, "pattern_pairs")[0].astype(np.int64).reshape(-1, 2)
        extra["pattern_disp"] = io.read_array(c, "pattern_disp")[0].astype(np.float64).reshape(-1, 2)
        extra["pattern_strain"] = float(a["pattern_strain"])
    return dict(
        **extra,
        positions=io.read_array(c, "positions")[0],
        radii=io.read_array(c, "radii")[0],
        lx=a["lx"],
        ly=a["ly"],
        strain=a["strain"],
        time=a["time"],
        step=a["step"],
        kn=a["kn"],
        contact_pairs=io.read_array(c, "contact_pairs")[0].astype(np.int64).reshape(-1, 2),
        contact_stretch=io.read_array(c, "contact_stretch")[0].astype(np.float64).reshape(-1, 2),
        params=a.get("params"),
    )


def read_timeseries(point: h5py.Group) -> dict[str, np.ndarray]:
    """Column → 1D array of ``simulation/timeseries`` of the point group ``point`` (empty dict
    when absent; units of :data:`~forcespace.trajectory.TIMESERIES_UNITS` for the simulator's
    runs, the table's own for an import)."""
    g = point.get("simulation")
    if g is None or "timeseries" not in g:
        return {}
    return {k: np.asarray(v) for k, v in io.read_table(g, "timeseries").items()}


def read_summary(point: h5py.Group) -> dict:
    """The attributes of ``simulation/summary`` of the point group ``point``, decoded (empty
    dict when absent)."""
    g = point.get("simulation")
    return io.read_attrs(g["summary"]) if g is not None and "summary" in g else {}


def read_outcome(point: h5py.Group) -> bool | None:
    """Whether the run of the point group ``point`` shear jammed: the summary's ``jammed`` flag
    when an importer or a stand-in
    wrote one, else ``outcome == "jammed"`` (the simulator); None when neither is recorded."""
    a = read_summary(point)
    if "jammed" in a:
        return bool(a["jammed"])
    if "outcome" in a:  # the simulator: "finished" | "jammed" | "interrupted"
        return a["outcome"] == "jammed"
    return None


def read_simulation(point: h5py.Group) -> SimulationResult:
    """The simulator's records of ``point`` as a :class:`~forcespace.trajectory.SimulationResult`
    (time series, summary, snapshots, outcome, checkpoint state, parameters)."""
    g = _stage(point)
    snaps = [s for _, s in read_snapshots(g["snapshots"])] if "snapshots" in g else []
    attrs = io.read_attrs(g)
    summary = read_summary(point)
    return SimulationResult(
        timeseries=read_timeseries(point),
        summary=summary,
        snapshots=snaps,
        outcome=str(summary.get("outcome", attrs.get("outcome", ""))),
        checkpoint=read_checkpoint(point) or {},
        params=dict(attrs.get("params") or {}),
        steps_per_second=float(summary.get("steps_per_second", float("nan"))),
        protocol=read_protocol(point),
    )


def steady_snapshots(point: h5py.Group, transient: float) -> list[tuple[str, object]]:
    """``(name, Snapshot)`` of every snapshot of the point group ``point`` at strain ≥
    ``transient`` (the strain excluded from the steady state), in order."""
    g = _stage(point)
    if "snapshots" not in g:
        return []
    out = []
    for name in list_snapshots(g["snapshots"]):
        snap = read_snapshot(g["snapshots"][name])
        if snap.strain >= transient:
            out.append((name, snap))
    return out


def write_import(
    point: h5py.Group,
    snapshots: Iterable,
    timeseries: dict,
    units: dict,
    source: dict,
    *,
    on_snapshot=None,
    fresh: bool = False,
) -> int:
    """Write an import as ``point``'s ``simulation/`` group: its snapshots (streamed one at a
    time, numbered from 0000; ``on_snapshot(snapshot)`` is called before each is written), its
    time series ``timeseries`` (column → 1D array, the table ``simulation/timeseries``; written
    only when not empty) with the unit of each column in ``units``, and its ``source`` attribute. A point already holding
    simulation data (a run or another import) is refused unless ``fresh``, which replaces the
    whole group (:func:`forcespace.store.lineage.replace_simulation`; the stages derived from
    it are invalidated). Returns the number of snapshots."""
    sim = replace_simulation(point, fresh=fresh)
    shots = sim.create_group("snapshots")
    n = 0
    for snap in snapshots:
        if on_snapshot is not None:
            on_snapshot(snap)
        write_snapshot(shots, snap, f"{n:04d}")
        n += 1
    if timeseries:
        io.write_table(sim, "timeseries", timeseries, units)
    io.write_attrs(sim, {"source": source})
    return n


def copy_simulation(src_point: h5py.Group, dst_point: h5py.Group, *, fresh: bool = False, how: str = FRESH) -> int:
    """Copy the whole ``simulation/`` group of ``src_point`` (another file) into ``dst_point``,
    replacing it; returns the number of snapshots copied. ``dst_point`` holding the data of
    another run (another ``run_id``) is refused unless ``fresh``; the stages derived from its
    simulation are invalidated (:mod:`forcespace.store.lineage`; ``how``: what the refusal says
    to do instead)."""
    check_replace(dst_point, fresh=fresh, how=how, same_run=run_id(src_point) or "")
    discard(dst_point)
    src_point.file.copy(src_point["simulation"], dst_point, name="simulation")
    return len(dst_point["simulation"].get("snapshots", {}))
