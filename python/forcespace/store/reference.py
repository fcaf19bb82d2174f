"""The shipped reference study (``forcespace/data/reference-n500.h5``, docs/reference-study.md):
a results file in the package's own layout, compacted for shipping.

Per point ``points/<name>/simulation/``:

* ``timeseries`` — every ``stride``-th row of the run (0.05 strain apart for rows 0.01 apart),
  float32 except ``strain`` and ``time`` (float64), units of
  :data:`forcespace.trajectory.TIMESERIES_UNITS`;
* ``summary`` — attributes: the steady-state means and block-averaging errors over strain ≥
  ``transient`` computed from the **full-resolution** series before thinning, ``transient``,
  ``outcome`` (``finished``, ``jammed``, ``stalled``, ``wall_limit``), ``final_strain``,
  ``steps``, ``cost_s`` (wall seconds of one core, all calls), ``kn_steady``, ``kn_changes_steady``
  and ``max_overlap_steady`` (the stiffness over the window and its largest overlap), ``jam_strain``/``jam_stress``
  for a shear-jammed point;
* ``snapshots/NNNN`` — the steady-state snapshots (strain ≥ transient) with positions, forces,
  velocities and the dashpot share in float32, pairs as uint16 (N < 65536): the same records as
  :mod:`forcespace.store.snapshot` reads (it converts to float64);
* attributes ``outcome`` and ``params`` (every simulator parameter of the run).

File attributes: ``study`` (the preset's grid, seed, simulation settings, the command that
regenerates it), and one provenance record per packed point (package version, seeds, host).
Writers: :func:`pack_point` (one finished point of a pipeline study directory into a shipped
point file), :func:`assemble` (the point files into one study file); reader: the ordinary store
readers, and :func:`study_info`.
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..trajectory import TIMESERIES_UNITS, steady_state_summary
from .simulation import read_checkpoint, read_timeseries, steady_snapshots

__all__ = ["pack_point", "assemble", "study_info", "FLOAT64_COLUMNS"]

#: Time-series columns kept in float64 (the clock); the others are stored in float32.
FLOAT64_COLUMNS = ("strain", "time")


def _summary(ts: dict, transient: float) -> dict:
    """The simulator's own summary (one estimator: :func:`forcespace.trajectory.steady_state_summary`)."""
    return steady_state_summary(ts, transient)


def _write_snapshot32(group: h5py.Group, snap, name: str) -> None:
    g = group.create_group(name)
    f32 = np.float32
    io.write_array(g, "positions", snap.positions.astype(f32), "a")
    io.write_array(g, "radii", snap.radii.astype(f32), "a")
    io.write_array(g, "cell_matrix", snap.cell_matrix, "a")
    io.write_array(g, "pairs", snap.pairs.astype(np.uint16), "1")
    fg = g.create_group("forces")
    for kind, arr in snap.forces.items():
        io.write_array(fg, kind, arr.astype(f32), "F0")
    io.write_array(g, "contact_state", snap.contact_state, "1")
    if snap.contact_dashpot is not None:
        io.write_array(g, "contact_dashpot", snap.contact_dashpot.astype(f32), "F0")
    if snap.velocities is not None:
        io.write_array(g, "velocities", snap.velocities.astype(f32), "F0/(6*pi*eta0*a)")
    if snap.angular_velocities is not None:
        io.write_array(g, "angular_velocities", snap.angular_velocities.astype(f32), "F0/(6*pi*eta0*a^2)")
    g.attrs["strain"] = float(snap.strain)
    g.attrs["shear_rate"] = float(snap.shear_rate)
    g.attrs["stress"] = float(snap.stress)
    io.write_attrs(
        g,
        {
            "scalar_units": {"strain": "1", "shear_rate": "F0/(6*pi*eta0*a^2)", "stress": "sigma0"},
            "meta": dict(snap.meta, precision="float32 (forcespace reference study)"),
            "record": "snapshot",
        },
    )


def pack_point(
    src_path,
    dst_path,
    phi: float,
    sigma: float,
    *,
    transient: float,
    stride: int = 5,
    cost_s: float = float("nan"),
    max_snapshots: int | None = None,
    seeds: dict | None = None,
) -> dict:
    """Pack point ``(phi, sigma)`` of the pipeline point file ``src_path`` into a shipped point
    file ``dst_path`` (written atomically): the series thinned to every ``stride``-th row (and
    the window's first and the run's last row, so that η over the window is the full series'), the
    summary over strain ≥ ``transient`` (from the full series), at most ``max_snapshots``
    steady-state snapshots (evenly spaced; all by default), float32 as the module docstring says.
    Returns the summary."""
    with io.open_results(src_path, "r") as f:
        point = io.point_group(f, phi, sigma)
        g = point["simulation"]
        attrs = io.read_attrs(g)
        ts = read_timeseries(point)
        ckpt = read_checkpoint(point) or {}
        snaps = [s for _, s in steady_snapshots(point, transient)]
    outcome = str(attrs.get("outcome", "?"))
    summary = _summary(ts, transient)
    strain = np.asarray(ts["strain"])
    keep = strain >= transient
    if keep.any() and "kn" in ts and "max_overlap" in ts:  # the stiffness the rule froze (issue 20)
        kn = np.asarray(ts["kn"])[keep]
        summary.update(
            kn_steady=float(kn[0]),
            kn_changes_steady=int(np.count_nonzero(np.diff(kn))),
            max_overlap_steady=float(np.max(np.asarray(ts["max_overlap"])[keep])),
        )
    summary.update(
        outcome=outcome,
        final_strain=float(ckpt.get("strain", strain[-1] if strain.size else 0.0)),
        steps=int(ckpt.get("step", 0)),
        cost_s=float(cost_s),
        n_snapshots_run=len(snaps),
    )
    if seeds and "packing" in seeds:
        summary["seed"] = int(seeds["packing"])
    if outcome == "jammed" and strain.size:
        summary["jam_strain"] = float(strain[-1])
        summary["jam_stress"] = float(sigma)
    if max_snapshots is not None and len(snaps) > max_snapshots:
        idx = np.unique(np.round(np.linspace(0, len(snaps) - 1, max_snapshots)).astype(int))
        snaps = [snaps[k] for k in idx]
    summary["n_snapshots"] = len(snaps)
    # every stride-th row, plus the window's first and the run's last row: the study's estimator
    # (η = σ Δt/Δγ from the cumulative strain and time, kept in float64) then gives the same η on
    # the thinned series as the summary on the full one
    n_rows = strain.size
    extra = [n_rows - 1] if n_rows else []
    if n_rows and np.any(strain >= transient):
        extra.append(int(np.argmax(strain >= transient)))
    sel = np.unique(np.r_[np.arange(0, n_rows, stride), extra]).astype(int)
    thin = {k: np.asarray(v)[sel] for k, v in ts.items()}
    thin = {k: (v if k in FLOAT64_COLUMNS else v.astype(np.float32)) for k, v in thin.items()}
    with io.open_results(dst_path, "w") as f:
        p = io.point_group(f, phi, sigma, create=True)
        sim = io.stage_group(p, "simulation", create=True)
        io.write_table(sim, "timeseries", thin, {k: TIMESERIES_UNITS.get(k, "1") for k in thin})
        s = sim.create_group("summary")
        io.write_attrs(s, summary)
        sg = sim.create_group("snapshots")
        for k, snap in enumerate(snaps):
            _write_snapshot32(sg, snap, f"{k:04d}")
        io.write_attrs(sim, {"outcome": outcome, "params": dict(attrs.get("params") or {})})
        io.write_provenance(f, dict(attrs.get("params") or {}), dict(seeds or {}), stage="reference-study point")
    return summary


def assemble(point_paths, dst_path, study: dict, *, max_snapshots: int | None = None) -> int:
    """Copy the shipped point files ``point_paths`` into one study file ``dst_path`` (written
    atomically) with the attribute ``study`` (JSON: grid, seed, settings, the regenerating
    command) and their provenance records, keeping at most ``max_snapshots`` snapshots per point
    (evenly spaced in strain; the summary, computed before, is kept and records both counts).
    Returns the number of points."""
    n = 0
    with io.open_results(dst_path, "w") as out:
        io.write_attrs(out, {"study": dict(study)})
        for path in point_paths:
            with io.open_results(path, "r") as f:
                for phi, sigma in io.list_points(f):
                    src = io.point_group(f, phi, sigma)["simulation"]
                    dst = io.stage_group(io.point_group(out, phi, sigma, create=True), "simulation", create=True)
                    for key, val in src.attrs.items():
                        dst.attrs[key] = val
                    f.copy(src["timeseries"], dst, name="timeseries")
                    f.copy(src["summary"], dst, name="summary")
                    names = sorted(src["snapshots"]) if "snapshots" in src else []
                    if max_snapshots is not None and len(names) > max_snapshots:
                        idx = np.unique(np.round(np.linspace(0, len(names) - 1, max_snapshots)).astype(int))
                        names = [names[k] for k in idx]
                    shots = dst.create_group("snapshots")
                    for k, name in enumerate(names):
                        f.copy(src["snapshots"][name], shots, name=f"{k:04d}")
                    dst["summary"].attrs["n_snapshots"] = len(names)
                    n += 1
                for rec in io.read_provenance(f):
                    io.write_provenance(out, rec.get("params", {}), rec.get("seeds", {}), stage=rec.get("stage", ""))
    return n


def study_info(f: h5py.File) -> dict:
    """The ``study`` attribute of a shipped study file (grid, seed, settings, command)."""
    return dict(io.read_attrs(f).get("study") or {})
