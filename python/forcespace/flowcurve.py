"""Steady flow curves in one call: ``forcespace flowcurve --phi 0.78 --stress 0.1:100:8 --n 500
--strain 12 --out fc.h5`` (docs/simulator.md, "Flow curves").

Every (φ, σ) point is one stress-controlled :func:`forcespace.simulate` run from a fresh packing
(the same ``seed`` for every point) into its own results file ``<out stem>.points/<point>.h5``
(checkpointed, so a killed sweep resumes mid-point); points run in parallel on a local process
pool (``workers``) or a Dask cluster (``scheduler``), and each finished point is merged into
``out`` with the flow-curve table ``/flowcurve/points`` and the DST crossings ``/flowcurve/dst``
rewritten. Rerunning the same call resumes: finished (or jammed, stalled) points with the same
parameters are kept, the others continue from their checkpoints. :func:`run_point` is also the
pipeline's simulation stage (``forcespace.pipeline.stages.run_simulation``).

Before anything is created every φ is checked as the simulator will run it
(``simulate(check_only=True)``, at the smallest and the largest σ), the sweep's size is
estimated (:func:`flowcurve_estimate`: points, memory, CPU time; refused above the memory
available now, before the stress grid is built), a Dask scheduler is reached, and ``out`` must
be writable. Local workers are the pipeline's
pool (:func:`forcespace.workerpool.run_pool`): a line as each point starts and ends; Ctrl-C or
SIGTERM — to the process group or to the main process alone — stops every worker at its next
chunk of steps (each writes its checkpoint), finished points are merged, and
:class:`FlowCurveInterrupted` says what each point file keeps; failed points are listed in
:attr:`FlowCurve.failed` (the command's exit code 1).

Per point: the steady η_r = σ/⟨γ̇⟩_time, γ̇, μ, P, N1, Z and their block-averaging errors after
the transient (:func:`forcespace.trajectory.steady_state_summary`). Per φ: the local slope
d ln γ̇/d ln σ = 1 − d ln η/d ln σ between neighbouring stresses and the DST stresses where it
crosses 0 (:func:`forcespace.rheology.dst_crossings`, linear interpolation of the midpoint
slopes: onset where γ̇ starts to fall with σ, end where it rises again).

Units: σ in σ0, η in η0, γ̇ in F0/(6πη0a²), P and N1 in σ0.

Length: about 700 lines — one sweep: its checks and size estimate, the point runner the pipeline shares, the
table and its file, and the three ways to run the points (this process, local workers with
their progress and interrupts, Dask) share the sweep's state and messages.
"""

from __future__ import annotations

import functools
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import io, store
from .errors import ParameterError
from .rheology import dst_crossings

__all__ = [
    "FlowCurve",
    "FlowCurveInterrupted",
    "flowcurve",
    "run_point",
    "parse_stresses",
    "flowcurve_estimate",
    "format_estimate",
    "point_file",
    "FLOW_KEYS",
    "read_flowcurve",
    "flowcurve_of",
    "format_value",
]

#: Default wall-clock limit of one call of one point (seconds): a point still running then ends
#: as ``wall_limit`` (its checkpoint kept; rerunning continues it). At N = 500 the densest
#: flowing points of the reference study cost ≤ 15 core-minutes, so this is ~16× that; a crawl
#: the jam rules miss cannot hold a worker for hours.
DEFAULT_MAX_WALL_S = 4 * 3600.0

#: Steady-state quantities of each point (summary keys; each with ``<key>_err``).
FLOW_KEYS = ("viscosity", "shear_rate", "mu", "particle_pressure", "N1", "contact_number")


def _stress_spec(text) -> tuple[int, float, float, list[float] | None]:
    """``(count, lowest, highest, values)`` of the stresses ``text`` asks for
    (:func:`parse_stresses`), checked; for ``LO:HI:K`` without making them (``values`` None:
    ``count`` is K, an upper bound once the 6-digit rounding merges neighbours), so that a
    size check comes before a grid of any size is built."""
    grid = None
    if isinstance(text, (list, tuple, np.ndarray)):
        vals = [float(x) for x in text]
    else:
        t = str(text).strip()
        try:
            if ":" in t:
                a, b, k = t.split(":")
                grid = a, b, k = float(a), float(b), int(k)
                if k < 1 or a <= 0 or b <= 0:
                    raise ValueError
            else:
                vals = [float(x) for x in t.replace(",", " ").split()]
        except ValueError:
            raise ParameterError(f"stresses: expected LO:HI:COUNT (log-spaced) or a comma list, got {text!r}") from None
    if grid is not None:
        a, b, k = grid
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ParameterError(f"stresses must be finite and > 0 (sigma0), got {text!r}")
        lo, hi = (_round6(a), _round6(b)) if k > 1 else (_round6(a), _round6(a))
        lo, hi = min(lo, hi), max(lo, hi)
        return (1 if lo == hi else k), lo, hi, None
    vals = [_round6(v) for v in vals]  # the point names keep 6 digits
    if not vals or any(not math.isfinite(v) or v <= 0 for v in vals):
        raise ParameterError(f"stresses must be finite and > 0 (sigma0), got {text!r}")
    vals = sorted(set(vals))
    return len(vals), vals[0], vals[-1], vals


def _round6(v: float) -> float:
    return float(f"{v:.6g}")


def parse_stresses(text) -> list[float]:
    """``"0.1:100:8"`` → 8 stresses log-spaced from 0.1 to 100 σ0 (ends included);
    ``"1,3,10"`` → those; a list of numbers → itself. Each must be > 0."""
    count, lo, hi, vals = _stress_spec(text)
    if vals is None:
        a, b, k = (float(x) for x in str(text).strip().split(":"))
        vals = sorted({_round6(v) for v in np.geomspace(a, b, int(k))}) if count > 1 else [lo]
    if any(not math.isfinite(v) or v <= 0 for v in vals):
        raise ParameterError(f"stresses must be finite and > 0 (sigma0), got {text!r}")
    return vals


#: Memory of the sweep's record of one point in the main process (bytes): its row (~30 summary
#: values, measured ≈ 1–2 KB), its share of the table rewritten at each merge, the pool's records.
POINT_BYTES = 4096
#: Memory of one local worker process besides its simulation (bytes): Python with forcespace
#: imported (measured ≈ 110 MB resident).
WORKER_PROCESS_BYTES = 128 * 2**20


def _phi_values(phi) -> list[float]:
    try:
        return sorted({float(p) for p in np.atleast_1d(phi)})
    except (TypeError, ValueError):
        raise ParameterError(f"phi must be area fractions (numbers), got {phi!r}") from None


def flowcurve_estimate(phi, stresses, *, n: int = 500, strain: float = 12.0, workers=None, scheduler=None) -> dict:
    """What a :func:`flowcurve` call will cost, before anything is made (the stress grid
    included): ``points`` (φ × σ; for ``LO:HI:K`` with K σ), ``memory_bytes`` (the simulations
    running at once, :func:`forcespace.run.size.size_estimate`, their worker processes, and
    :data:`POINT_BYTES` per point in this process), ``cpu_s`` (one core's seconds by the sweep's
    cost model, :func:`forcespace.run.size.run_seconds`: good to a factor of a few), ``wall_s``
    on the local ``workers`` (default one per point up to the CPU count; none with a
    ``scheduler``: the points run on its cluster)."""
    from .run.size import run_seconds, size_estimate

    phis = _phi_values(phi)
    k = _stress_spec(stresses)[0]
    try:
        n, strain = int(n), float(strain)
    except (TypeError, ValueError):
        raise ParameterError(f"n and strain must be numbers, got {n!r}, {strain!r}") from None
    points = len(phis) * k
    local = 0 if scheduler else max(1, min(points, workers if workers is not None else (os.cpu_count() or 1)))
    sim_bytes = size_estimate(max(n, 0))[0]
    memory = local * sim_bytes + (local * WORKER_PROCESS_BYTES if local > 1 else 0) + points * POINT_BYTES
    cpu = points * run_seconds(max(n, 0), strain)
    return {
        "points": points,
        "phis": len(phis),
        "stresses": k,
        "n": n,
        "strain": strain,
        "workers": local,
        "scheduler": scheduler,
        "memory_bytes": float(memory),
        "cpu_s": cpu,
        "wall_s": cpu / local if local else float("nan"),
    }


def format_estimate(est: dict) -> str:
    """One line: the points, CPU and wall time, memory of :func:`flowcurve_estimate`."""

    def dur(s, what):
        if not s < 3600:
            return f"{s / 3600:.3g} {what} hours"
        return f"{s / 60:.2g} {what} minutes" if s >= 60 else f"{max(s, 1):.0f} {what} s"

    def count(k, one, many):
        return f"{k} {one if k == 1 else many}"

    where = (
        f"on the cluster at {est['scheduler']}"
        if est.get("scheduler")
        else f"{dur(est['wall_s'], 'wall')} on {count(est['workers'], 'worker', 'workers')}"
    )
    mem = est["memory_bytes"]
    mem_text = f"{mem / 2**30:.3g} GiB" if mem >= 2**30 else f"{max(mem / 2**20, 1):.0f} MiB"
    return (
        f"{count(est['points'], 'point', 'points')} ({count(est['phis'], 'phi', 'phi')} × "
        f"{count(est['stresses'], 'stress', 'stresses')}) at N = {est['n']}, strain {est['strain']:g}: about "
        f"{dur(est['cpu_s'], 'CPU')} ({where}; a rough model, docs/pipeline.md) and {mem_text} of memory"
    )


def point_file(out, phi: float, sigma: float) -> Path:
    """The results file of one point: ``<out without .h5>.points/<point name>.h5``."""
    out = Path(out)
    return out.with_name(out.stem + ".points") / f"{io.point_name(phi, sigma)}.h5"


def _stored(path, phi, sigma) -> tuple[dict, dict]:
    """(summary, params) of a point file ({} where absent)."""
    if not Path(path).exists():
        return {}, {}
    with io.open_results(path, "r") as f:
        try:
            point = io.point_group(f, phi, sigma)
        except KeyError:
            return {}, {}
        g = point.get("simulation")
        params = io.read_attrs(g).get("params", {}) if g is not None else {}
        return store.read_summary(point), params or {}


def _same(a: dict, b: dict, keys) -> bool:
    for k in keys:
        x, y = a.get(k), b.get(k)
        if isinstance(x, float) and isinstance(y, float):
            if not math.isclose(x, y, rel_tol=1e-9):
                return False
        elif x != y:
            return False
    return True


def run_point(
    phi: float,
    sigma: float,
    *,
    path,
    n: int,
    strain: float,
    seed: int,
    transient: float | None = None,
    snapshot_strains=(),
    progress: bool = False,
    **engine,
) -> dict:
    """One steady stress-controlled point into its own results file ``path``, resumed from the
    checkpoint there (a finished run returns at once with its summary recomputed for this
    ``transient``; one that jammed or stalled with the same ``n``, ``strain`` and ``seed`` is not
    run on: its stored summary is returned). Returns the summary with ``phi``, ``sigma``,
    ``outcome``. Raises KeyboardInterrupt when the run was interrupted (its checkpoint is
    kept)."""
    from .simulate import simulate

    summary, params = _stored(path, phi, sigma)
    want = {"n": int(n), "strain": float(strain), "seed": int(seed)}
    if summary.get("outcome") in ("jammed", "stalled") and _same(params, want, want):
        return {"phi": float(phi), "sigma": float(sigma), **summary}
    with io.open_results(path, "a" if Path(path).exists() else "w") as f:
        io.point_group(f, phi, sigma, create=True)
        # data there are continued, never replaced (the one rule: data without a checkpoint are refused)
        resume = store.simulation_held(io.point_group(f, phi, sigma)) is not None
    res = simulate(
        phi,
        sigma,
        n=n,
        strain=strain,
        seed=seed,
        snapshot_strains=snapshot_strains,
        results=str(path),
        resume=resume,
        transient=transient,
        progress=progress,
        **engine,
    )
    if res.outcome == "interrupted":
        raise KeyboardInterrupt
    return {"phi": float(phi), "sigma": float(sigma), **res.summary}


@dataclass
class FlowCurve:
    """A flow-curve table: one row per point (``phi``, ``sigma``, ``outcome``, ``final_strain``,
    and :data:`FLOW_KEYS` with ``_err``), and per φ the DST crossings ``dst[φ] = {"onset": [...],
    "end": [...], "max_slope": d ln η/d ln σ max}`` (stresses in σ0) and the midpoint slopes
    ``slopes[φ] = (σ_mid, d ln γ̇/d ln σ)``."""

    rows: list = field(default_factory=list)
    dst: dict = field(default_factory=dict)
    slopes: dict = field(default_factory=dict)
    #: Point name → why it failed (its row is absent).
    failed: dict = field(default_factory=dict)

    def table(self) -> dict:
        """Column → array (sorted by φ, then σ)."""
        rows = sorted(self.rows, key=lambda r: (r["phi"], r["sigma"]))
        cols = ["phi", "sigma", "final_strain"] + [k + e for k in FLOW_KEYS for e in ("", "_err")]
        out = {c: np.array([float(r.get(c, np.nan)) for r in rows]) for c in cols}
        out["jammed"] = np.array([1.0 if r.get("outcome") == "jammed" else 0.0 for r in rows])
        out["finished"] = np.array([1.0 if r.get("outcome") == "finished" else 0.0 for r in rows])
        out["wall_limit"] = np.array([1.0 if r.get("outcome") == "wall_limit" else 0.0 for r in rows])
        return out

    def analyse(self) -> FlowCurve:
        """Fill ``dst`` and ``slopes`` from the flowing points of each φ (not jammed, not stopped
        at the wall limit before their end); returns self."""
        t = self.table()
        self.dst, self.slopes = {}, {}
        for phi in sorted(set(t["phi"])):
            k = (t["phi"] == phi) & (t["jammed"] == 0) & (t["wall_limit"] == 0)
            k &= np.isfinite(t["viscosity"]) & (t["viscosity"] > 0)
            s, eta = t["sigma"][k], t["viscosity"][k]
            if s.size < 2:
                continue
            x, y = np.log(s), np.log(s / eta)
            self.slopes[float(phi)] = (np.exp(0.5 * (x[1:] + x[:-1])), np.diff(y) / np.diff(x))
            c = dst_crossings(s, eta, method="linear")
            self.dst[float(phi)] = {
                "onset": [float(v) for v in c.onset],
                "end": [float(v) for v in c.end],
                "max_slope": float(c.max_slope),
                "sigma_max_slope": float(c.sigma_max_slope),
            }
        return self


def write_flowcurve(path, fc: FlowCurve) -> None:
    """``/flowcurve/points`` (table) and ``/flowcurve/dst`` (attributes: JSON per φ) of ``path``."""
    rate = "F0/(6*pi*eta0*a^2)"
    units = {"phi": "1", "sigma": "sigma0", "final_strain": "1", "jammed": "1", "finished": "1", "wall_limit": "1"}
    for k in FLOW_KEYS:
        u = {"viscosity": "eta0", "shear_rate": rate, "particle_pressure": "sigma0", "N1": "sigma0"}.get(k, "1")
        units[k] = units[k + "_err"] = u
    with io.open_results(path, "a" if Path(path).exists() else "w") as f:
        g = f.require_group("flowcurve")
        io.write_table(g, "points", fc.table(), units)
        io.write_attrs(
            g,
            {
                "dst": {f"{p:.4f}": d for p, d in fc.dst.items()},
                "slopes": {f"{p:.4f}": [list(map(float, a)), list(map(float, b))] for p, (a, b) in fc.slopes.items()},
                "criterion": "d ln(shear_rate)/d ln(sigma) = 0 (d ln eta/d ln sigma = 1), linear interpolation",
            },
        )


def read_flowcurve(path) -> FlowCurve:
    """The flow curve stored in ``path`` (``/flowcurve``), analysed."""
    with io.open_results(path, "r") as f:
        if "flowcurve" not in f:
            raise ParameterError(f"{path}: no /flowcurve (run forcespace flowcurve)")
        return flowcurve_of(f)


def flowcurve_of(f) -> FlowCurve:
    """The flow curve of an open results file's ``/flowcurve`` group, analysed."""
    t = io.read_table(f["flowcurve"], "points")
    rows = []
    for i in range(len(t["phi"])):
        r = {k: float(v[i]) for k, v in t.items()}
        jammed, finished, wall = (
            r.pop("jammed"),
            r.pop("finished"),
            r.pop("wall_limit", 0.0),
        )  # (older files: no wall_limit)
        r["outcome"] = "jammed" if jammed else ("finished" if finished else ("wall_limit" if wall else "other"))
        rows.append(r)
    return FlowCurve(rows).analyse()


def _check_merges(out: Path, points) -> None:
    """Before any point runs: a point of ``out`` that holds another run than the one its point
    file continues (or any run, when there is no point file yet) is refused — the merge would
    replace it (the one rule of every writer, :func:`forcespace.store.merge_points`)."""
    if not out.exists():
        return
    with io.open_results(out, "r") as f:
        for p, s in points:
            try:
                dst = io.point_group(f, p, s)
            except KeyError:
                continue
            theirs = None
            if point_file(out, p, s).exists():
                with io.open_results(point_file(out, p, s), "r") as g:
                    if "points" in g and io.point_name(p, s) in g["points"]:
                        theirs = store.lineage.run_id(io.point_group(g, p, s)) or ""
            store.check_replace(
                dst,
                fresh=False,
                how=f"the flow curve would replace it: write to another --out, or pass --fresh (fresh=True: "
                f"every point afresh, {out} rewritten)",
                same_run=theirs,
            )


def _merge(out, point_path, fc: FlowCurve) -> None:
    with io.open_results(point_path, "r") as src, io.open_results(out, "a" if Path(out).exists() else "w") as dst:
        store.merge_points(src, dst)  # a point of out holding another run is refused (store.lineage)
    write_flowcurve(out, fc.analyse())


def _dask_client(address: str | None):
    """A Dask client of the scheduler at ``address`` (None: only check that dask.distributed is
    installed); one-line ``ParameterError`` where it is not, or the scheduler cannot be reached."""
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError("--scheduler needs dask.distributed: pip install 'forcespace[dask]'") from None
    if address is None:
        return None
    try:
        return Client(address, timeout="5s")
    except (OSError, TimeoutError, ValueError) as e:
        raise ParameterError(f"cannot reach the Dask scheduler at {address}: {e}") from None


class FlowCurveInterrupted(KeyboardInterrupt):
    """A flow-curve sweep stopped by Ctrl-C or SIGTERM (a ``KeyboardInterrupt``): every
    running point wrote its checkpoint, finished points are merged into ``out``.
    ``flowcurve``: the :class:`FlowCurve` of the finished points; ``signal``: ``"SIGINT"``,
    ``"SIGTERM"`` or ``""`` (unknown: an interrupt in this process); ``kept``: point name → what
    its point file keeps (``"finished (merged)"``, ``"checkpoint at strain 3.2"``, ``"not
    started"``)."""

    def __init__(self, flowcurve: FlowCurve, signal: str, kept: dict):
        super().__init__("interrupted")
        self.flowcurve, self.signal, self.kept = flowcurve, signal, kept


def _point_job(kw, out, phi, sigma, report, stop) -> dict:
    """One flow-curve point in a worker of :func:`forcespace.workerpool.run_pool`."""
    report("simulation", "started")
    row = run_point(phi, sigma, path=point_file(out, phi, sigma), **kw)
    report("simulation", str(row.get("outcome")))
    return row


#: Seconds between two progress lines of a sweep on local workers (the running points' last
#: checkpoints).
PROGRESS_EVERY_S = 30.0


def _progress(out, points, strain: float) -> dict:
    """Point name → ``"at strain X of <strain> (checkpoint)"`` of each running point (its point
    file's last checkpoint; ``"starting"`` before the first)."""
    what = {}
    for p, s in points:
        text = "starting"
        path = point_file(out, p, s)
        try:
            if path.exists():
                with io.open_results(path, "r") as f:
                    g = io.point_group(f, p, s)
                    if store.has_checkpoint(g):
                        at = io.read_attr(g["simulation"]["checkpoint"], "strain")
                        text = f"at strain {float(at):.3g} of {strain:g} (checkpoint)"
        except (OSError, KeyError, ValueError):
            pass
        what[io.point_name(p, s)] = text
    return what


def _kept(out, points, fc: FlowCurve) -> dict:
    """Point name → what its file keeps after an interrupted sweep (:class:`FlowCurveInterrupted`)."""
    merged = {(r["phi"], r["sigma"]) for r in fc.rows}
    kept = {}
    for p, s in points:
        name = io.point_name(p, s)
        if (p, s) in merged:
            kept[name] = "finished (merged)"
            continue
        what = "not started"
        path = point_file(out, p, s)
        try:
            if path.exists():
                with io.open_results(path, "r") as f:
                    state = store.read_checkpoint(io.point_group(f, p, s))
                if state is not None:
                    what = f"checkpoint at strain {float(state['strain']):.3g} kept in {path}"
        except (OSError, KeyError, ValueError):
            what = f"unreadable point file {path}"
        kept[name] = what
    return kept


def _check_out(out: Path, pdir: Path) -> None:
    """Refuse, before any work, an ``out`` (and its point directory) that cannot be written: one
    line naming it (:class:`forcespace.io.ResultsWriteError`)."""
    above = next((d for d in (out.parent, *out.parent.parents) if d.exists() or d.is_symlink()), Path("."))
    if not above.is_dir():
        raise io.missing_directory(out, out.parent)
    if out.exists() and not out.is_file():
        raise io.ResultsWriteError(f"{out}: cannot write: not a regular file")
    if pdir.exists() and not pdir.is_dir():
        raise io.ResultsWriteError(f"{pdir}: cannot write the point files: it is not a directory")
    if not os.access(above, os.W_OK | os.X_OK):
        raise io.ResultsWriteError(f"{out}: cannot write into {above}: Permission denied")


def flowcurve(
    phi,
    stresses,
    *,
    n: int = 500,
    strain: float = 12.0,
    out="fc.h5",
    seed: int = 0,
    transient: float | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    fresh: bool = False,
    figure: bool = True,
    max_wall_s: float | None = DEFAULT_MAX_WALL_S,
    log: Callable[[str], None] | None = None,
    confirm: Callable[[dict], object] | None = None,
    **engine,
) -> FlowCurve:
    """Run (or resume) the steady flow curves at every φ in ``phi`` (a number or a list) and σ in
    ``stresses`` (:func:`parse_stresses`) into ``out`` (see the module docstring); returns the
    :class:`FlowCurve` (also in ``out``'s ``/flowcurve``), with the figure ``<out stem>.png``
    (η_r and γ̇ against σ, the DST criterion marked) when ``figure``. ``workers``: local
    processes (default: one per point up to the CPU count; 1 runs in this process);
    ``scheduler``: a Dask address instead. ``fresh``: drop the point files first. ``engine``:
    simulator keywords (``forcespace.simulate``).

    Every point's parameters are checked first, as the simulator will run them
    (``simulate(..., check_only=True)``), and ``out`` must be writable: a
    :class:`~forcespace.errors.ParameterError` (or ``ResultsWriteError``) names the parameter
    before anything is created. Then the sweep's size (:func:`flowcurve_estimate`: points, memory,
    CPU time; the stress grid is not built before it) is refused above the memory available now,
    and logged; ``confirm(estimate)``, when given, may stop here by raising (``forcespace
    flowcurve`` asks above 10 CPU hours, or needs ``--yes``). A ``scheduler`` is reached (and
    ``dask.distributed`` imported) before anything is created too. ``log`` gets a line as each
    point starts and as it ends. A point
    failing is reported through ``log``, the others go on, and it is listed in
    :attr:`FlowCurve.failed`. Ctrl-C or SIGTERM (to the process group or to this process alone)
    stops every worker, which writes its checkpoint; finished points are merged; raises
    :class:`FlowCurveInterrupted` saying what each point file keeps (rerun to resume)."""
    from .run.size import check_memory
    from .simulate import simulate

    log = log or (lambda m: None)
    if scheduler:
        _dask_client(None)  # dask.distributed importable: one line before any other work
    phis = _phi_values(phi)
    count, lo, hi, _ = _stress_spec(stresses)  # the grid itself only once its size has passed
    try:
        kw = dict(n=int(n), strain=float(strain), seed=int(seed), transient=transient, **engine)
    except (TypeError, ValueError):
        raise ParameterError(f"n, strain and seed must be numbers, got {n!r}, {strain!r}, {seed!r}") from None
    if max_wall_s is not None:
        try:
            max_wall_s = float(max_wall_s)
        except (TypeError, ValueError):
            max_wall_s = float("nan")
        if not (math.isfinite(max_wall_s) and max_wall_s > 0):
            raise ParameterError(f"max_wall_s = {max_wall_s!r} is out of range: max_wall_s > 0 (seconds), or None")
        kw["max_wall_s"] = max_wall_s
    # Every check of the simulator at each φ, at the smallest and the largest σ (σ enters the
    # checks only through its range and k_n), before anything is created.
    for p in phis:
        for s in sorted({lo, hi}):
            simulate(p, s, check_only=True, progress=False, **kw)
    est = flowcurve_estimate(phis, stresses, n=kw["n"], strain=kw["strain"], workers=workers, scheduler=scheduler)
    check_memory(
        est["memory_bytes"],
        f"{est['points']} points ({len(phis)} phi × {count} stresses) at n = {kw['n']}: the sweep",
        "use fewer stresses or particles" + ("" if scheduler else ", or fewer --workers"),
    )
    out = Path(out)
    pdir = out.with_name(out.stem + ".points")
    _check_out(out, pdir)
    client = _dask_client(scheduler) if scheduler else None  # unreachable: one line before anything exists
    try:
        points = None
        if not fresh and out.exists():  # a refusal is the one line (the grid fits: memory checked)
            points = [(p, s) for p in phis for s in parse_stresses(stresses)]
            _check_merges(out, points)
        log(format_estimate(est))  # once the sweep is known to be runnable, before it is asked about
        if confirm is not None:
            confirm(est)
        if points is None:
            points = [(p, s) for p in phis for s in parse_stresses(stresses)]
    except BaseException:
        if client is not None:
            client.close()
        raise
    fc = FlowCurve()
    try:
        _sweep(fc, points, out, pdir, kw, n_workers=workers, client=client, scheduler=scheduler, fresh=fresh, log=log)
    except FlowCurveInterrupted:
        raise
    except KeyboardInterrupt:  # before or between the points, outside the pool
        fc.analyse()
        raise FlowCurveInterrupted(fc, "", _kept(out, points, fc)) from None
    finally:
        if client is not None:
            client.close()
    fc.analyse()
    if figure and fc.rows:
        from .plots.protocols import plot_flowcurve

        path = out.with_suffix(".png")
        plot_flowcurve(fc, path)
        log(f"figure: {path}")
    return fc


def _sweep(fc: FlowCurve, points, out: Path, pdir: Path, kw: dict, *, n_workers, client, scheduler, fresh, log) -> None:
    """The points of :func:`flowcurve` (checked already) into ``fc`` and ``out``: on the Dask
    ``client`` (connected to ``scheduler``) when given."""
    if fresh:
        for p, s in points:
            point_file(out, p, s).unlink(missing_ok=True)
        if out.exists():
            out.unlink()
    try:
        pdir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise io.ResultsWriteError(f"{pdir}: cannot create the point directory: {e.strerror or e}") from None
    io.check_writable(out)
    n, strain = kw["n"], kw["strain"]

    def started(p, s):
        log(f"phi = {p:g}, sigma = {s:g}: started (N = {int(n)}, strain {float(strain):g})")

    def done(p, s, row):
        fc.rows = [r for r in fc.rows if (r["phi"], r["sigma"]) != (p, s)] + [row]
        _merge(out, point_file(out, p, s), fc)
        if row.get("outcome") == "wall_limit":
            log(
                f"phi = {p:g}, sigma = {s:g}: wall_limit: stopped after {kw.get('max_wall_s', 0):g} s at strain "
                f"{float(row.get('final_strain', float('nan'))):.4g} of {float(strain):g} (checkpoint kept; "
                "rerun to continue, or a larger --max-wall-s)"
            )
            return
        log(f"phi = {p:g}, sigma = {s:g}: {row.get('outcome')}, eta_r = {format_value(row, 'viscosity')}")

    def failed(p, s, message):
        fc.failed[io.point_name(p, s)] = message
        log(f"phi = {p:g}, sigma = {s:g}: failed: {message}")

    def interrupted(signal_name):
        fc.analyse()
        return FlowCurveInterrupted(fc, signal_name, _kept(out, points, fc))

    n_workers = n_workers if n_workers is not None else min(len(points), os.cpu_count() or 1)
    if client is not None:
        from distributed import as_completed

        try:
            futs = {
                client.submit(run_point, p, s, path=str(point_file(out, p, s).resolve()), pure=False, **kw): (p, s)
                for p, s in points
            }
            log(f"{len(futs)} point(s) submitted to {scheduler}")
            for fut in as_completed(futs):
                p, s = futs[fut]
                try:
                    done(p, s, fut.result())
                except Exception as e:  # noqa: BLE001 (reported, the sweep goes on)
                    failed(p, s, f"{type(e).__name__}: {e}")
        except KeyboardInterrupt:
            raise interrupted("") from None
    elif n_workers <= 1:
        try:
            for p, s in points:
                started(p, s)
                try:
                    row = run_point(p, s, path=point_file(out, p, s), **kw)
                except (ParameterError, RuntimeError) as e:
                    failed(p, s, f"{type(e).__name__}: {e}")
                    continue
                done(p, s, row)
        except KeyboardInterrupt:
            raise interrupted("") from None
    else:
        from .workerpool import run_pool

        last = [time.monotonic()]

        def tick(running):
            if running and time.monotonic() - last[0] >= PROGRESS_EVERY_S:
                last[0] = time.monotonic()
                now = _progress(out, running, kw["strain"])
                log("running: " + "; ".join(f"{name} {what}" for name, what in now.items()))

        res = run_pool(
            points,
            n_workers,
            functools.partial(_point_job, kw, str(out)),
            on_start=lambda point, _stage: started(*point),
            on_stage=lambda point, stage, status: None,
            on_done=lambda point, row: done(*point, row),
            on_tick=tick,
            log=log,
        )
        for name, why in {**res.errors, **res.died}.items():
            fc.failed[name] = why
            if name in res.died:
                log(f"{name}: failed: {why}")
        if res.fatal:
            raise io.ResultsWriteError(res.fatal)
        if res.signals:
            raise interrupted(res.signals[0])


def format_value(row: dict, key: str, why: str = "run too short") -> str:
    """``"<value> ± <error>"`` of ``row[key]`` and ``row[key + "_err"]``, or ``"<value> (no error
    estimate: <why>)"`` where the error is not finite (too few rows after the transient for
    block averaging, too few cycles, ...)."""
    v = float(row.get(key, float("nan")))
    e = float(row.get(key + "_err", float("nan")))
    if math.isfinite(e):
        return f"{v:.4g} ± {e:.2g}"
    return f"{v:.4g} (no error estimate: {why})"
