"""The study-level stage: read every point of the study file through the store, analyse the
grid (:func:`forcespace.rheology.analyse_study`: Eq. 1 and Wyart–Cates fits, phase diagrams, the
theory's flow curves) and write ``/rheology`` (:func:`forcespace.store.write_rheology`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import io, store
from ..config import Config
from ..rheology import FLOW_UNITS, analyse_study, flow_row

__all__ = ["collect_flow", "collect_theory", "run_study_stage"]


def collect_flow(f, transient: float) -> tuple[dict, dict]:
    """Steady-state flow data of every point of an open study file.

    Per point with ``simulation/timeseries`` (the simulator's or an import's): η, μ and their
    block errors and the jammed flag (:func:`forcespace.rheology.flow_row`; the flag from
    ``simulation/summary``: ``jammed`` when an importer wrote one, else the simulator's
    ``outcome``). Returns ``(columns, skipped)``: columns as in ``/rheology/flow``; skipped point
    name → reason.
    """
    cols = {k: [] for k in FLOW_UNITS}
    skipped = {}
    for phi, sig in io.list_points(f):
        g = io.point_group(f, phi, sig)
        name = io.point_name(phi, sig)
        table = store.read_timeseries(g)
        if not table:
            skipped[name] = "no simulation/timeseries"
            continue
        row = flow_row(phi, sig, table, transient=transient, jammed=store.read_outcome(g))
        if isinstance(row, str):
            skipped[name] = row
            continue
        for k in FLOW_UNITS:
            cols[k].append(row[k])
    return {k: np.asarray(v, dtype=float) for k, v in cols.items()}, skipped


def collect_theory(f) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The theory's μ(φ, σ) on the study grid from ``<point>/theory`` (attribute ``mu_theory``),
    as (phi, sigma, mu[φ, σ]) with NaN where a point has none (e.g. shear jammed: no snapshot
    to tile); None when no point has it or fewer than 2 stresses."""
    vals = {}
    for phi, sig in io.list_points(f):
        mu = store.read_mu_theory(io.point_group(f, phi, sig))
        if mu is not None:
            vals[(phi, sig)] = mu
    if not vals:
        return None
    phis = np.array(sorted({p for p, _ in vals}))
    sigs = np.array(sorted({s for _, s in vals}))
    if sigs.size < 2:
        return None
    mu = np.array([[vals.get((p, s), np.nan) for s in sigs] for p in phis])
    return phis, sigs, mu


def run_study_stage(study_path, cfg: Config, *, log: Callable[[str], None] | None = None) -> dict:
    """The study-level rheology stage: reads every point of the study file, writes ``/rheology``.

    ``/rheology/flow`` (table: φ, σ, η, μ with errors, γ̇, P, jammed), ``eq1`` (attrs of the
    Eq. 1 fit, μ_c = lowest observed μ), ``wyart_cates`` (fit attrs and ``covariance``),
    ``phase_diagram/<simulation|theory|wyart-cates>`` (DST onset/end, shear jamming, φ_DST,
    φ_J^μ, φ_J^0), ``theory`` (Eq. 1 driven by μ_theory: fine σ grid, μ and η per φ). A part
    whose data are missing is not written; ``/rheology`` attribute ``status`` (JSON) says which
    parts ran and why the others did not. Returns that status.
    """
    log = log or (lambda s: None)
    rc = cfg.rheology
    with io.open_results(study_path, "r") as f:
        flow, skipped = collect_flow(f, cfg.simulation.transient)
        theory_grid = collect_theory(f)
    result = analyse_study(flow, skipped, theory_grid, method=rc.method, mu_c=rc.mu_c, K=rc.K)
    with io.open_results(study_path, "a") as f:
        store.write_rheology(f, result)
    for k, v in result.status.items():
        if k != "skipped_points":
            log(f"rheology {k}: {v}")
    return result.status
