"""The live check (``[live]``): one short live run of the simulator on an input study, so that a
pipeline that starts from stored snapshots (the ``quick`` preset on the shipped reference study)
still runs the simulator, and checks it against the stored data.

The input point (``[live] phi``, ``sigma``) is continued from its last snapshot
(:func:`forcespace.continue_from`: tangential springs recovered from the snapshot's forces, the
point's own simulator parameters, ``kn_initial`` = the stored series' k_n at the snapshot) for
``[live] strain``. Its means of P (σ0), μ and η_r (η0) over the live run are compared with the
stored steady state: the stored mean (the summary's, from the full-resolution series over strain
≥ its transient) and the spread of the stored series' means over windows of the live run's
length (sliding by one stored row), so that ``z = (live − stored)/window_sd`` is the live mean
in units of the scatter expected from a window that short. Agreement: |z| ≤ :data:`Z_MAX` for
every quantity. The record and the live series go to ``OUT/results.h5`` ``/live_check``
(:mod:`forcespace.store.livecheck`, atomically) and into the pipeline's report.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import io, store
from .. import params as _params
from ..config import Config
from .stages import PipelineError

__all__ = ["run_live_check", "compare_to_series", "format_live_check", "LIVE_QUANTITIES", "Z_MAX"]

#: Compared quantities: time-series column → (label, unit).
LIVE_QUANTITIES = {"particle_pressure": ("P", "σ0"), "mu": ("μ", ""), "viscosity": ("η_r", "η0")}
#: Largest |z| (live mean − stored mean, in window standard deviations) called consistent.
Z_MAX = 3.0
#: Stored parameters of the point that are not passed to the continuation (set by the snapshot or
#: by the check itself).
_NOT_PASSED = ("kn_initial", "kn_fixed", "threads")


def compare_to_series(
    live: dict, stored: dict, summary: dict, transient: float, strain: float, *, z_max: float = Z_MAX
) -> dict:
    """Compare the live run's series ``live`` with the stored point's series ``stored`` and its
    ``summary`` (both column → array / key → value; strains dimensionless, P in σ0, η in η0).

    Per quantity ``q`` of :data:`LIVE_QUANTITIES`: ``q_live`` (mean of the live rows after its
    first), ``q_shipped``/``q_shipped_err`` (the summary's steady-state mean and block error;
    the stored series' mean when the summary lacks it), ``q_window_sd`` (s.d. of the stored
    series' means over windows of ``strain`` at strain ≥ ``transient``, sliding by one row;
    NaN when the steady series is shorter than two windows), ``q_z`` and ``q_consistent``
    (|z| ≤ ``z_max``); ``consistent``: all quantities consistent. Raises ``ValueError`` for a
    ``strain`` ≤ 0."""
    if not strain > 0:
        raise ValueError(f"strain = {strain!r} must be > 0 (the live run's strain)")
    g_live = np.asarray(live["strain"], dtype=float)
    rows = g_live > g_live[0] if g_live.size > 1 else np.ones(g_live.size, bool)
    g = np.asarray(stored["strain"], dtype=float)
    keep = g >= transient
    g = g[keep]
    out = {"z_max": float(z_max)}
    ok = True
    for q in LIVE_QUANTITIES:
        if q not in live or q not in stored:
            continue
        x_live = float(np.mean(np.asarray(live[q], dtype=float)[rows]))
        x = np.asarray(stored[q], dtype=float)[keep]
        mean = float(summary.get(q, np.mean(x) if x.size else math.nan))
        err = float(summary.get(q + "_err", math.nan))
        sd = math.nan
        if g.size:
            starts = g[g <= g[-1] - strain]
            if starts.size >= 2:
                means = [x[(g >= a) & (g < a + strain)].mean() for a in starts]
                sd = float(np.std(means, ddof=1))
        z = (x_live - mean) / sd if sd > 0 else math.nan
        cons = bool(math.isfinite(z) and abs(z) <= z_max)
        ok = ok and cons
        out.update(
            {
                f"{q}_live": x_live,
                f"{q}_shipped": mean,
                f"{q}_shipped_err": err,
                f"{q}_window_sd": sd,
                f"{q}_z": z,
                f"{q}_consistent": cons,
            }
        )
    out["consistent"] = bool(ok)
    return out


def _engine_params(params: dict, threads: int) -> dict:
    keep = {k: v for k, v in params.items() if k in _params.ENGINE_KEYWORDS and k not in _NOT_PASSED}
    keep = {k: v for k, v in keep.items() if v is not None}
    keep["threads"] = int(threads)
    return keep


def run_live_check(cfg: Config, study_path, *, log=None) -> dict:
    """Run the live check of ``cfg`` (``[live]``; see the module docstring) and write it to
    ``study_path`` ``/live_check``; returns the record. A record already there with the same
    configuration hash is returned without running again (a rerun of the pipeline resumes).
    Raises :class:`PipelineError` when the input file lacks the point or its snapshots.
    ``log``: called with each line of progress (None: silent)."""
    from ..simulate import continue_from

    log = log or (lambda s: None)
    lc = cfg.live
    src = cfg.input_file
    digest = cfg.stage_hash("live", "input", "simulation")
    if study_path.exists():
        with io.open_results(study_path, "r") as f:
            old = store.read_live_check(f)
        if old is not None and old[0].get("hash") == digest:
            log(f"live check: kept from an earlier run ({digest})")
            return old[0]
    with io.open_results(src, "r") as f:
        try:
            point = io.point_group(f, lc.phi, lc.sigma)
        except KeyError:
            raise PipelineError(
                f"[live] phi = {lc.phi:g}, sigma = {lc.sigma:g} is not a point of the input file {src} "
                f"(it holds {sorted(io.list_points(f))})"
            ) from None
        snaps = store.steady_snapshots(point, 0.0)
        stored = store.read_timeseries(point)
        summary = store.read_summary(point)
        params = dict(io.read_attrs(point["simulation"]).get("params") or {})
    if not snaps or not stored:
        raise PipelineError(f"{src}: point ({lc.phi:g}, {lc.sigma:g}) has no snapshot or time series to continue")
    snap = snaps[-1][1]
    kw = _engine_params(params, lc.threads)
    if "kn" in stored and len(stored["kn"]):
        kw["kn_initial"] = float(stored["kn"][int(np.argmin(np.abs(stored["strain"] - snap.strain)))])
    log(f"live check: continuing ({lc.phi:g}, {lc.sigma:g}σ0) from strain {snap.strain:.3f} for {lc.strain:g} strain")
    t0 = time.perf_counter()
    res = continue_from(snap, strain=lc.strain, progress=False, transient=0.0, **kw)
    wall = time.perf_counter() - t0
    transient = float(summary.get("transient", cfg.simulation.transient))
    rec = compare_to_series(res.timeseries, stored, summary, transient, lc.strain)
    rec.update(
        phi=float(lc.phi),
        sigma=float(lc.sigma),
        strain=float(lc.strain),
        start_strain=float(snap.strain),
        n_particles=int(snap.positions.shape[0]),
        source=str(src),
        hash=digest,
        wall_s=float(wall),
        steps=int(res.summary.get("steps", 0)),
        outcome=str(res.outcome),
        kn_initial=float(kw.get("kn_initial", math.nan)),
        threads=int(lc.threads),
    )
    with io.open_results(study_path, "a" if study_path.exists() else "w") as f:
        store.write_live_check(f, rec, res.timeseries)
    return rec


def format_live_check(rec: dict) -> list[str]:
    """Lines for the pipeline's report (the numbers of the record ``rec``, as
    :func:`run_live_check` returned it or :func:`forcespace.store.read_live_check` read it:
    φ, σ in σ0, strains, wall seconds, the compared means and their z)."""
    head = (
        f"live check: ({rec['phi']:g}, {rec['sigma']:g}σ0), N = {rec.get('n_particles', '?')}, continued from strain "
        f"{rec['start_strain']:.3f} for {rec['strain']:g} ({rec.get('steps', 0)} steps, {rec['wall_s']:.1f} s): "
        + ("consistent with the stored series" if rec.get("consistent") else "NOT consistent with the stored series")
        + f" (|z| ≤ {rec.get('z_max', Z_MAX):g})"
    )
    lines = [head]
    for q, (label, unit) in LIVE_QUANTITIES.items():
        if f"{q}_live" not in rec:
            continue
        u = f" {unit}" if unit else ""
        lines.append(
            f"  {label:<4} live {rec[q + '_live']:.4g}{u}, stored {rec[q + '_shipped']:.4g} ± {rec[q + '_shipped_err']:.2g}{u}"
            f" (window s.d. {rec[q + '_window_sd']:.2g}), z = {rec[q + '_z']:+.2f}"
        )
    return lines
