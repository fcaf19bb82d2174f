"""The study-level stage: read every point of the study file through the store, gather the
theory's verdict per point (:func:`run_verdict_stage`: the leave-one-out null model, the
controlled route's prediction where it was fitted, the paper route's verdict and the spinodal
diagnosis → ``/verdict``), analyse the grid (:func:`forcespace.rheology.analyse_study`: Eq. 1 and
Wyart–Cates fits, phase diagrams, the theory's flow curves) and write ``/rheology``
(:func:`forcespace.store.write_rheology`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import io, store
from ..config import Config
from ..rheology import FLOW_UNITS, analyse_study, flow_row
from ..verdict import PointVerdict, study_verdict, summary_line

__all__ = ["collect_flow", "collect_theory", "collect_verdict", "run_verdict_stage", "run_study_stage"]


def collect_flow(f, transient: float) -> tuple[dict, dict]:
    """Steady-state flow data of every point of the open study file ``f``, averaged over the
    rows with strain ≥ ``transient``.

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
    """The theory's μ(φ, σ) on the study grid of the open study file ``f`` from
    ``<point>/theory`` (attribute ``mu_theory``),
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


def collect_verdict(f) -> tuple[list[PointVerdict], dict]:
    """Per point of the open study file ``f`` with a ``theory/`` record: a
    :class:`~forcespace.verdict.PointVerdict` from its simulation summary (μ_sim), tiling
    summary (μ_tiling, ρ_v, N_v, σ_F), theory summary (the paper route and its verdict, the
    controlled route's state) and ``potential/spinodal``; and the controlled fits (index →
    :func:`forcespace.store.read_controlled`) of the points that have one."""
    points, fits = [], {}
    for phi, sig in io.list_points(f):
        g = io.point_group(f, phi, sig)
        if "theory" not in g:
            continue
        th = store.read_theory(g["theory"]).summary
        ts = store.read_tiling_summary(g["tiling"]) if "tiling" in g else {}
        sim = store.read_summary(g) if "simulation" in g else {}
        nan = float("nan")
        p = PointVerdict(
            phi=float(phi),
            sigma=float(sig),
            mu_sim=float(sim.get("mu", nan)),
            mu_sim_err=float(sim.get("mu_err", nan)),
            mu_tiling=float(ts.get("mu", nan)),
            mu_tiling_err=float(ts.get("mu_err", nan)),
            rho_v=float(ts.get("rho_v", nan)),
            n_vertices=float(ts.get("n_vertices", nan)),
            sigma_F=float(ts.get("sigma", nan)),
            mu_paper=float(th.get("mu_paper", nan)),
            paper=str(th.get("paper_verdict", "not recorded (theory stage of an older version)")),
            paper_defined=bool(th.get("paper_defined", False)),
            controlled=str(th.get("controlled", "off")),
            spinodal=store.read_spinodal(g["potential"]) if "potential" in g else None,
        )
        fit = store.read_controlled(g["theory"])
        if fit is not None:
            fits[len(points)] = fit
        points.append(p)
    return points, fits


def run_verdict_stage(study_path, cfg: Config, *, log: Callable[[str], None] | None = None) -> str:
    """The theory's verdict for the study (:mod:`forcespace.verdict`): the leave-one-out null
    model at every point; where the theory stage fitted the controlled route (``[theory]
    controlled``) and at least 2 points have a fit, each such point's μ at the leave-one-out
    pressure Π* of the others' Π_obs (:class:`forcespace.theory.ControlledPrediction`: three NPT
    chains of ``[theory] npt_equil`` + ``npt_sweeps`` sweeps) with criteria (i)–(iii). Writes
    ``/verdict``; into every point's ``theory/`` in the study file ``mu_null``, ``mu_null_err``,
    ``rho_star_loo`` and ``controlled_verdict``, and where the controlled μ is defined
    ``mu_theory`` (± err, ``method``: it drives Eq. 1). Returns the one-line summary.
    ``study_path``: the study file (``OUT/results.h5``); ``cfg``: the study configuration;
    ``log``: called with each line of progress (None: silent)."""
    from ..theory import ControlledPrediction

    log = log or (lambda s: None)
    with io.open_results(study_path, "r") as f:
        points, fits = collect_verdict(f)
    th = cfg.theory
    pred = ControlledPrediction(n_equil=th.npt_equil, n_sweeps=th.npt_sweeps, seed=int(cfg.study.seed) + 7)
    preds = pred.compute(fits).predictions if fits else {}
    study_verdict(points, preds)
    line = summary_line(points)
    with io.open_results(study_path, "a") as f:
        store.write_verdict(f, points, line)
        store.write_theory_verdicts(f, points)
    for p in points:
        log(
            f"theory ({p.phi:g}, {p.sigma:g}σ0): null μ = {p.mu_null:.3f}; paper: {p.paper}; controlled: {p.controlled}"
        )
    log(f"theory verdict: {line}")
    return line


def run_study_stage(study_path, cfg: Config, *, log: Callable[[str], None] | None = None) -> dict:
    """The study-level stages: the theory's verdict (:func:`run_verdict_stage`, ``/verdict``)
    then the rheology, which reads every point of the study file and writes ``/rheology``.

    ``/rheology/flow`` (table: φ, σ, η, μ with errors, γ̇, P, jammed), ``eq1`` (attrs of the
    Eq. 1 fit, μ_c = lowest observed μ), ``wyart_cates`` (fit attrs and ``covariance``),
    ``phase_diagram/<simulation|theory|wyart-cates>`` (DST onset/end, shear jamming, φ_DST,
    φ_J^μ, φ_J^0), ``theory`` (Eq. 1 driven by μ_theory: fine σ grid, μ and η per φ). A part
    whose data are missing is not written; ``/rheology`` attribute ``status`` (JSON) says which
    parts ran and why the others did not (for the theory: the verdict's line). Returns that
    status. ``study_path``: the study file (``OUT/results.h5``); ``cfg``: the study
    configuration (its ``[rheology]`` table, and what the verdict stage reads); ``log``: called with each line
    of progress (None: silent).
    """
    log = log or (lambda s: None)
    rc = cfg.rheology
    verdict = run_verdict_stage(study_path, cfg, log=log)
    with io.open_results(study_path, "r") as f:
        flow, skipped = collect_flow(f, cfg.simulation.transient)
        theory_grid = collect_theory(f)
    result = analyse_study(
        flow, skipped, theory_grid, method=rc.method, mu_c=rc.mu_c, K=rc.K, theory_reason=verdict or None
    )
    with io.open_results(study_path, "a") as f:
        store.write_rheology(f, result)
    for k, v in result.status.items():
        if k != "skipped_points":
            log(f"rheology {k}: {v}")
    return result.status
