"""What ``forcespace info`` prints: by default a summary (:func:`summarize`: the file, its runs,
the pipeline's status per stage, one line per point), with ``--all`` a walk over the whole file
(:func:`describe`: provenance, schema, per point what each stage holds: counts, shapes, key
scalars with units)."""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..io import (
    POINT_STAGES,
    STUDY_STAGES,
    list_points,
    point_group,
    read_attrs,
    read_provenance,
)
from .potential import read_spinodal
from .simulation import read_summary
from .snapshot import list_snapshots
from .status import read_status
from .theory import read_mu_theory

__all__ = ["describe", "summarize"]

#: Points listed one per line by :func:`summarize` (the rest are counted).
SUMMARY_POINTS = 60

_ROOT_KEYS = (
    "file_kind",
    "schema_version",
    "package_version",
    "created_utc",
    "hostname",
    "platform",
    "python_version",
    "numpy_version",
    "h5py_version",
    "hdf5_version",
)
_INTERNAL_ATTRS = {"record", "columns", "n_rows", "scalar_units", "units", "stress_units", "meta"}


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=4, threshold=6) if value.size <= 6 else f"array{value.shape}"
    text = str(value)
    return text if len(text) <= 100 else text[:97] + "..."


def _scalar_units(g) -> dict:
    units = {}
    if "scalar_units" in g.attrs:
        units.update(io.read_attr(g, "scalar_units"))
    for k in g.attrs:
        if k.endswith("_units"):
            units[k[: -len("_units")]] = str(io.read_attr(g, k))
    return units


def _describe_attrs(g, indent: str) -> list[str]:
    units = _scalar_units(g)
    out = []
    for k, v in read_attrs(g).items():
        if k in _INTERNAL_ATTRS or k.endswith("_units"):
            continue
        u = f" [{units[k]}]" if k in units else ""
        out.append(f"{indent}{k} = {_fmt(v)}{u}")
    return out


def _describe_dataset(name: str, ds: h5py.Dataset, indent: str) -> str:
    units = io.read_attr(ds, "units", "?")
    if ds.size == 1:
        return f"{indent}{name} = {_fmt(ds[()].item() if ds.shape else ds[()])} [{units}]"
    return f"{indent}{name}: {ds.dtype} {ds.shape} [{units}]"


def _describe_table(name: str, g: h5py.Group, indent: str) -> list[str]:
    cols = io.read_attr(g, "columns")
    n = int(g.attrs.get("n_rows", 0))
    out = [f"{indent}{name}: table, {n} rows x {len(cols)} columns"]
    for c in cols:
        ds = g[c]
        line = f"{indent}  {c} [{io.read_attr(ds, 'units', '?')}]"
        if n and ds.dtype.kind in "biuf":
            col = ds[()]
            line += f": {_fmt(float(np.min(col)))} .. {_fmt(float(np.max(col)))}"
            if n > 1:
                line += f" (mean {_fmt(float(np.mean(col)))}, last {_fmt(float(col[-1]))})"
        out.append(line)
    return out


def _describe_snapshots(name: str, g: h5py.Group, names: list[str], indent: str) -> list[str]:
    shots = [g[k] for k in names]
    n = sorted({s["positions"].shape[0] for s in shots})
    m = [s["pairs"].shape[0] for s in shots]
    strain = [float(s.attrs.get("strain", np.nan)) for s in shots]
    kinds = sorted({k for s in shots if "forces" in s for k in s["forces"]})
    contacts = [int(np.count_nonzero(s["contact_state"][()])) for s in shots]
    return [
        f"{indent}{name}: {len(shots)} snapshots, N = {', '.join(map(str, n))} particles, "
        f"{min(m)}..{max(m)} pairs, {min(contacts)}..{max(contacts)} contacts, strain {_fmt(min(strain))}..{_fmt(max(strain))} [1]",
        f"{indent}  force kinds (force of i on j) [F0]: {', '.join(kinds) or 'none'}",
    ]


def _describe_group(g: h5py.Group, indent: str, max_items: int, depth: int) -> list[str]:
    out = _describe_attrs(g, indent)
    snap_names = list_snapshots(g)
    if snap_names:
        out += _describe_snapshots("snapshots", g, snap_names, indent)
    children = [(k, v) for k, v in g.items() if k not in snap_names]
    for k, v in children[:max_items]:
        if isinstance(v, h5py.Dataset):
            out.append(_describe_dataset(k, v, indent))
        elif io.record_kind(v) == "table":
            out += _describe_table(k, v, indent)
        elif io.record_kind(v) == "snapshot":
            out += _describe_snapshots(k, g, [k], indent)
        elif list_snapshots(v) and len(list_snapshots(v)) == len(v):
            out += _describe_snapshots(k + "/", v, list_snapshots(v), indent)
        elif depth <= 0:
            out.append(f"{indent}{k}/: {len(v)} entries")
        else:
            out.append(f"{indent}{k}/")
            out += _describe_group(v, indent + "  ", max_items, depth - 1)
    if len(children) > max_items:
        out.append(f"{indent}... and {len(children) - max_items} more")
    return out


def describe(f: h5py.File, max_items: int = 8) -> list[str]:
    """Lines describing the open results file ``f`` (what ``forcespace info --all`` prints):
    provenance, schema, the recorded runs, and per point what each stage holds (counts, shapes,
    key scalars with units). ``max_items``: at most this many of the latest runs, and of the
    members of each group, are listed (the rest as "... and N more")."""
    attrs = read_attrs(f)
    out = [f"file: {f.filename}"]
    for k in _ROOT_KEYS:
        if k in attrs:
            out.append(f"  {k}: {attrs[k]}")
    runs = read_provenance(f)
    out.append(f"runs: {len(runs)}")
    for r in runs[-max_items:]:
        stage = f" {r['stage']}" if r.get("stage") else ""
        out.append(
            f"  {r.get('time_utc', '?')}{stage}: params {_fmt(io.to_json(r['params']))}; seeds {_fmt(io.to_json(r['seeds']))}"
        )
    points = list_points(f)
    out.append(f"points: {len(points)}")
    for phi, stress in points:
        g = point_group(f, phi, stress)
        out.append(f"  phi = {phi:.4f}, sigma = {stress:.6g} [sigma0]")
        stages = [s for s in POINT_STAGES if s in g]
        others = [k for k in g if k not in POINT_STAGES]
        if not stages and not others:
            out.append("    (empty)")
        for s in stages + others:
            out.append(f"    {s}/")
            out += _describe_group(g[s], "      ", max_items, depth=2)
    for s in STUDY_STAGES:
        if s in f:
            out.append(f"{s}/")
            out += _describe_group(f[s], "  ", max_items, depth=2)
    return out


def _stopped_on_a_failed_write(process, stopped) -> str | None:
    """The phrase for a run whose process recorded, beside the file, that a write to it failed
    (``stopped``: :func:`forcespace.writesession.failed_write`, for this point and process)."""
    if not (isinstance(process, dict) and isinstance(stopped, dict)):
        return None
    if int(stopped.get("pid", -1)) != int(process.get("pid", -2)) or stopped.get("host") != process.get("host"):
        return None  # the record of another run (an earlier one, or another point's)
    import errno

    at = f" at strain {float(stopped['strain']):.4g}" if isinstance(stopped.get("strain"), (int, float)) else ""
    fix = {
        errno.ENOSPC: "free space",
        errno.EDQUOT: "free space within the quota",
        errno.EFBIG: "raise the file size limit (ulimit -f)",
    }
    return (
        f"stopped by a failed write, not killed (its commit{at} could not be written: "
        f"{stopped.get('reason', '?')}, {stopped.get('time_utc', '?')}; "
        f"{fix.get(stopped.get('errno'), 'make the file writable')}, then rerun the command to resume)"
    )


def _running_phrase(process, stopped=None) -> str:
    """A run whose last commit is a mid-run checkpoint (outcome ``running``): still running,
    stopped by a failed write (a full disk, a quota, a file size limit: ``stopped``, the record
    its process left beside the file), or killed (SIGKILL, a crash, a power cut: it never wrote
    its outcome). Told apart by the process that wrote it (``running_process = {pid, host}``)
    where it ran on this host."""
    import os
    import socket

    if not isinstance(process, dict) or "pid" not in process:
        return "running or killed (no process recorded; if killed, rerun the command to resume)"
    failed = _stopped_on_a_failed_write(process, stopped)
    if failed is not None:  # before the PID: a pipeline's worker lives on after the point stopped
        return failed
    pid, host = int(process["pid"]), str(process.get("host", ""))
    if host != socket.gethostname():
        return f"running on {host} (PID {pid}) or killed there"
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return f"killed (its process {pid} is gone; rerun the command to resume)"
    except PermissionError:
        pass  # alive, another user's
    return f"running (PID {pid})"


def _failed_write_of(g) -> dict | None:
    """The record of a failed write beside the file of point group ``g``, when it is this
    point's (:func:`forcespace.writesession.failed_write`)."""
    import math

    from ..writesession import failed_write

    rec = failed_write(g.file.filename)
    if rec is None:
        return None
    try:
        phi, stress = float(g.attrs["phi"]), float(g.attrs["stress"])
        same = math.isclose(float(rec["phi"]), phi, rel_tol=1e-9)
        same = same and math.isclose(float(rec["stress"]), stress, rel_tol=1e-9)
    except (KeyError, TypeError, ValueError):
        return None
    return rec if same else None


def _simulation_line(g) -> str:
    """One phrase for a point's ``simulation/`` group: the simulator's run or an import."""
    if "simulation" not in g:
        return "no simulation"
    sim = g["simulation"]
    n_snap = len(list_snapshots(sim["snapshots"])) if "snapshots" in sim else 0
    rows = int(sim["timeseries"].attrs.get("n_rows", 0)) if "timeseries" in sim else 0
    source = io.read_attr(sim, "source")
    if source:
        program = source.get("program", "?") if isinstance(source, dict) else str(source)
        return f"{program} import ({n_snap} snapshots, {rows} rows)"
    summ = read_summary(g)
    outcome = summ.get("outcome") or io.read_attr(sim, "outcome", "?")
    if outcome == "running":
        outcome = _running_phrase(io.read_attr(sim, "running_process"), _failed_write_of(g))
    strain = summ.get("final_strain")
    if strain is None and "checkpoint" in sim:
        strain = io.read_attr(sim["checkpoint"], "strain")
    text = f"{outcome}" + (f" at strain {float(strain):.4g}" if strain is not None else "")
    text += f" ({rows} rows, {n_snap} snapshots)"
    if "viscosity" in summ and np.isfinite(summ["viscosity"]):
        err = float(summ.get("viscosity_err", np.nan))
        text += f", eta_r = {summ['viscosity']:.4g}" + (f" ± {err:.2g}" if np.isfinite(err) else "")
    if "mu" in summ and np.isfinite(summ["mu"]):
        text += f", mu = {summ['mu']:.3g}"
    return text


def _status_phrase(status: dict) -> str:
    """The pipeline's stages of a point in a few words: what is not done, and why."""
    done = [k for k, r in status.items() if r.get("status") in ("done", "imported")]
    rest = [(k, r) for k, r in status.items() if r.get("status") not in ("done", "imported")]
    parts = [f"{len(done)}/{len(status)} stages done"]
    for k, r in rest:
        why = str(r.get("reason") or "")
        why = why if len(why) <= 60 else why[:57] + "..."
        parts.append(f"{k} {r.get('status')}" + (f" ({why})" if why else ""))
    return "; ".join(parts)


class _Lines(list):
    """The lines of :func:`summarize`, each also handed to ``emit`` as it is added (``forcespace
    info`` prints them as they come, not all at the end)."""

    def __init__(self, emit):
        super().__init__()
        self.emit = emit

    def append(self, line) -> None:
        super().append(line)
        if self.emit is not None:
            self.emit(line)


def summarize(f: h5py.File, emit=None) -> list[str]:
    """A short summary of the open results file ``f`` (what ``forcespace info`` prints by
    default): the file
    and its runs, the pipeline's status (points per stage and status), then one line per point
    (the simulation's outcome and steady η_r, μ; the stages not done and why; μ_theory; ρ_v·B of
    the spinodal diagnosis), the theory's verdict (``/verdict``) and the study-level rheology. ``forcespace info --all`` prints everything (:func:`describe`).
    ``emit``: called with each line as soon as it is made."""
    attrs = read_attrs(f)
    out = _Lines(emit)
    out.append(
        f"file: {f.filename} (schema version {attrs.get('schema_version', '?')}, forcespace "
        f"{attrs.get('package_version', '?')}, created {attrs.get('created_utc', '?')} on {attrs.get('hostname', '?')})"
    )
    runs = read_provenance(f)
    if runs:
        last = runs[-1]
        out.append(f"runs: {len(runs)} recorded, the last {last.get('time_utc', '?')} ({last.get('stage') or '?'})")
    points = list_points(f)
    if points:
        phis = sorted({p for p, _ in points})
        sigs = sorted({s for _, s in points})

        def span(v, unit=""):
            return f"{_fmt(v[0])}{unit}" if len(v) == 1 else f"{_fmt(v[0])}..{_fmt(v[-1])}{unit} ({len(v)} values)"

        out.append(f"points: {len(points)} (phi {span(phis)}; sigma {span(sigs, ' sigma0')})")
    else:
        out.append("points: none")
    statuses = {pt: read_status(point_group(f, *pt)) for pt in points}
    counts: dict = {}
    for st in statuses.values():
        for stage, rec in st.items():
            c = counts.setdefault(stage, {})
            c[rec.get("status")] = c.get(rec.get("status"), 0) + 1
    if counts:
        out.append("pipeline (points per stage):")
        for stage, c in counts.items():
            out.append(f"  {stage:<10} " + ", ".join(f"{n} {k}" for k, n in sorted(c.items())))
    for k, pt in enumerate(points):
        if k == SUMMARY_POINTS:
            out.append(f"  ... and {len(points) - SUMMARY_POINTS} more points (--all lists them)")
            break
        g = point_group(f, *pt)
        line = f"  phi = {pt[0]:.4f}, sigma = {pt[1]:.6g}: {_simulation_line(g)}"
        if statuses[pt]:
            line += f"; {_status_phrase(statuses[pt])}"
        mu = read_mu_theory(g)
        if mu is not None:
            line += f"; mu_theory = {mu:.4g}"
        sp = read_spinodal(g["potential"]) if "potential" in g else None
        if sp is not None:
            line += f"; rho_v*B = {sp.rho_v_B:.3g} ± {sp.rho_v_B_err:.2g}"
        out.append(line)
    if "verdict" in f:
        out.append("theory verdict: " + str(io.read_attr(f["verdict"], "summary") or "?"))
    if "rheology" in f:
        status = io.read_attr(f["rheology"], "status") or {}
        parts = [f"{k}: {_fmt(v)}" for k, v in status.items() if k != "skipped_points"]
        out.append("rheology: " + ("; ".join(parts) if parts else ", ".join(f["rheology"])))
    out.append(f"(forcespace info --all {f.filename}: everything, group by group)")
    return list(out)
