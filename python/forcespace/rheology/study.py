"""The study-level rheology of a (φ, σ) grid: one flow table (steady-state η, μ per point), the
Eq. 1 fit, the Wyart–Cates fit, the phase diagrams (simulation, theory, Wyart–Cates) and the
theory's flow curves (Eq. 1 driven by μ_theory), gathered in one :class:`StudyRheology`.

Pure analysis: the pipeline's study stage reads the points through :mod:`forcespace.store`
(:func:`forcespace.pipeline.study.collect_flow`), calls :func:`analyse_study` and writes the
result with :func:`forcespace.store.write_rheology` (``/rheology``, docs/results-file.md).

Units: σ in σ0, η in η0, γ̇ in F0/(6πη0a²), P in σ0, μ and φ dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .eq1 import Eq1Fit, fit_eq1
from .flow import PhaseDiagram, phase_diagram_from_curves
from .steady import SteadyState, steady_state
from .theory import TheoryFlow, theory_flow
from .wyart_cates import WyartCatesFit, fit_wyart_cates

__all__ = ["FLOW_UNITS", "StudyRheology", "flow_row", "analyse_study"]

#: Columns of the flow table (``/rheology/flow``) and their units.
FLOW_UNITS = {
    "phi": "1",
    "sigma": "sigma0",
    "eta": "eta0",
    "eta_err": "eta0",
    "mu": "1",
    "mu_err": "1",
    "shear_rate": "F0/(6*pi*eta0*a^2)",
    "pressure": "sigma0",
    "jammed": "1",
}


@dataclass
class StudyRheology:
    """What :func:`analyse_study` finds: ``flow`` (column → array, :data:`FLOW_UNITS`),
    ``skipped`` (point name → why it has no row), ``eq1``, ``wyart_cates`` (None where not
    fitted), ``diagrams`` (one :class:`~forcespace.rheology.PhaseDiagram` per source),
    ``theory`` (Eq. 1 driven by μ_theory, or None), ``theory_grid`` ((φ, σ, μ[φ, σ]) or None)
    and ``status`` (part → "done" or why not; ``skipped_points``)."""

    flow: dict
    skipped: dict = field(default_factory=dict)
    eq1: Eq1Fit | None = None
    wyart_cates: WyartCatesFit | None = None
    diagrams: list = field(default_factory=list)
    theory: TheoryFlow | None = None
    theory_grid: tuple | None = None
    status: dict = field(default_factory=dict)


def flow_row(phi: float, sigma: float, timeseries: dict, *, transient: float, jammed: bool | None) -> dict | str:
    """One row of the flow table from a point's time series (:func:`steady_state`; ``jammed``
    the run's own flag, None if it has none), or the reason the point has no row. A run that
    shear jammed before the transient ended is a jammed row without averages."""
    try:
        ss = steady_state(timeseries, sigma, transient=transient, jammed=jammed)
    except (ValueError, KeyError) as e:
        if not jammed:
            return f"no steady state: {e}"
        nan = float("nan")
        ss = SteadyState(
            eta=float("inf"),
            eta_err=nan,
            mu=nan,
            mu_err=nan,
            shear_rate=0.0,
            pressure=nan,
            strain_window=(nan, nan),
            n_blocks=0,
            jammed=True,
            reason=f"jammed before the transient: {e}",
        )
    return {
        "phi": phi,
        "sigma": sigma,
        "eta": ss.eta,
        "eta_err": ss.eta_err,
        "mu": ss.mu,
        "mu_err": ss.mu_err,
        "shear_rate": ss.shear_rate,
        "pressure": ss.pressure,
        "jammed": float(ss.jammed),
    }


def analyse_study(
    flow: dict,
    skipped: dict,
    theory_grid: tuple | None,
    *,
    method: str = "spline",
    mu_c: float | str = "theory",
    K: float | str = "fit",
    theory_reason: str | None = None,
) -> StudyRheology:
    """The study-level analysis of a flow table (``flow``: columns of :data:`FLOW_UNITS`) and the
    theory's μ on the grid (``theory_grid`` = (φ, σ, μ[φ, σ]) or None).

    Eq. 1 fit (μ_c = lowest observed μ) with ≥ 2 flowing points; Wyart–Cates fit with ≥ 5
    flowing points at ≥ 2 φ; the simulated phase diagram (``method``: DST interpolation); the
    theory's flow curves (``mu_c`` "theory" = μ(0.80, 100σ0), falling back to the grid's lowest
    μ_theory when that point has none; ``K`` "fit" = the Eq. 1 fit's, or 1 without one) and their
    phase diagram; the Wyart–Cates phase diagram. A part whose data are missing is skipped and
    ``status`` says why; without a theory grid ``status["theory"]`` is ``theory_reason`` (the
    theory's own account, e.g. the verdict's "theory gives no μ at any point: past its spinodal
    …") when given, else that no point has μ_theory at ≥ 2 stresses.
    """
    out = StudyRheology(flow=flow, skipped=skipped, theory_grid=theory_grid)
    status = out.status
    status["skipped_points"] = skipped
    n_flow = int(np.sum(flow["jammed"] == 0)) if flow["phi"].size else 0
    eq1 = wc = None
    if n_flow >= 2:
        try:
            eq1 = fit_eq1(
                flow["mu"],
                flow["eta"],
                flow["eta_err"] if np.all(np.isfinite(flow["eta_err"][flow["jammed"] == 0])) else None,
            )
            status["eq1"] = "done"
        except ValueError as e:
            status["eq1"] = f"not fitted: {e}"
    else:
        status["eq1"] = f"not fitted: {n_flow} flowing points (needs 2)"
    if n_flow >= 5 and np.unique(flow["phi"][flow["jammed"] == 0]).size >= 2:
        try:
            err = flow["eta_err"]
            use_err = np.all(np.isfinite(err[flow["jammed"] == 0]) & (err[flow["jammed"] == 0] > 0))
            wc = fit_wyart_cates(flow["phi"], flow["sigma"], flow["eta"], err if use_err else None)
            if wc.identified:
                status["wyart_cates"] = "done"
            else:  # not drawn, not used for φ_J: the data do not determine it
                status["wyart_cates"] = f"not identified: {wc.why_not_identified()}"
                wc = None
        except ValueError as e:
            status["wyart_cates"] = f"not fitted: {e}"
    else:
        status["wyart_cates"] = f"not fitted: {n_flow} flowing points at ≥ 2 φ needed ≥ 5"
    diagrams: list[PhaseDiagram] = []
    if flow["phi"].size:
        jam = flow["jammed"] > 0
        d = phase_diagram_from_curves(
            flow["phi"],
            flow["sigma"],
            np.where(jam, np.inf, flow["eta"]),
            jam,
            method=method,
            phi_j_mu=wc.model.phi_mu if wc else float("nan"),
            phi_j_0=wc.model.phi_0 if wc else float("nan"),
        )
        diagrams.append(d)
        status["phase_diagram_simulation"] = "done"
    else:
        status["phase_diagram_simulation"] = "no simulated flow data"
    tf = None
    if theory_grid is not None:
        phis, sigs, mu = theory_grid
        if K == "fit":
            K = eq1.K if eq1 is not None else 1.0
            status["theory_K"] = "from the Eq. 1 fit" if eq1 is not None else "1 (no Eq. 1 fit available)"
        if mu_c == "theory":
            try:
                theory_flow(phis, sigs, mu, mu_c="theory", K=1.0, n_fine=10)
            except ValueError as e:
                mu_c = float(np.nanmin(mu))
                status["theory_mu_c"] = f"lowest μ_theory of the grid, {mu_c:.4g} ({e})"
        try:
            tf = theory_flow(
                phis, sigs, mu, mu_c=mu_c, K=float(K), method=method, phi_j_0=wc.model.phi_0 if wc else float("nan")
            )
            diagrams.append(tf.diagram)
            status["theory"] = "done"
        except ValueError as e:
            status["theory"] = f"not computed: {e}"
    else:
        if not theory_reason:
            status["theory"] = "no μ_theory at ≥ 2 stresses (no point has a theory record with a μ)"
        elif theory_reason.startswith("theory gives no μ"):
            status["theory"] = theory_reason
        else:
            status["theory"] = f"no μ_theory at ≥ 2 stresses: {theory_reason}"
    if wc is not None:
        diagrams.append(wc.model.phase_diagram(np.unique(flow["phi"])))
    out.eq1, out.wyart_cates, out.diagrams, out.theory = eq1, wc, diagrams, tf
    return out
