"""The study-level rheology of a (φ, σ) grid: one flow table (steady-state η, μ per point), the
Eq. 1 fit, the Wyart–Cates fit, the phase diagrams (simulation, theory, Wyart–Cates) and the
theory's flow curves (Eq. 1 driven by μ_theory), gathered in one :class:`StudyRheology`.

Pure analysis: the pipeline's study stage reads the points through :mod:`forcespace.store`
(:func:`forcespace.pipeline.study.collect_flow`), calls :func:`analyse_study` and writes the
result with :func:`forcespace.store.write_rheology` (``/rheology``, docs/results-file.md).

Units: σ in σ0, η in η0, γ̇ in F0/(6πη0a²), P in σ0, μ and φ dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..averages import block_average
from .divergence import divergence_by_stress, jamming_fractions
from .eq1 import ViscosityFromMuFit, fit_viscosity_from_mu
from .flow import PhaseDiagram, phase_diagram_from_curves
from .steady import SteadyState, steady_state
from .theory import TheoryFlow, theory_flow
from .wyart_cates import WyartCatesFit, fit_wyart_cates

__all__ = [
    "FLOW_UNITS",
    "Z_FRICTIONAL",
    "PHI_EQ1_LARGER",
    "StudyRheology",
    "flow_row",
    "analyse_study",
    "above_thinning",
    "eq1_variants",
]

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
    "contact_number": "1",
    "contact_number_err": "1",
    "jammed": "1",
}

#: The frictional branch of Eq. 1 (issue 21): points whose mean contact number Z (contacts per
#: particle, the simulator's ``contact_number``) is at least this. Our frictionless,
#: repulsion-dominated states have Z ≤ 0.4 (≤ 1σ0) and the frictional ones Z ≈ 1.9–2.5
#: (≥ 10σ0); Z = 1 (every particle in one contact on average) lies in the gap between the two
#: clusters, so the branch does not depend on its exact value.
Z_FRICTIONAL = 1.0

#: The supplement's subset for Eq. 1 ("describes the larger values of φ"): φ ≥ this.
PHI_EQ1_LARGER = 0.77


@dataclass
class StudyRheology:
    """What :func:`analyse_study` finds: ``flow`` (column → array, :data:`FLOW_UNITS`),
    ``skipped`` (point name → why it has no row), ``eq1`` (the supplement's μ_c: the lowest
    observed μ) and ``eq1_free`` (μ_c fitted), both on the frictional branch, ``wyart_cates``
    (None where not fitted or not drawn: :mod:`~forcespace.rheology.fitquality`), ``diagrams`` (one :class:`~forcespace.rheology.PhaseDiagram` per source),
    ``wyart_cates_rejected`` (a Wyart–Cates fit that was made but not drawn, for its report),
    ``theory`` (Eq. 1 driven by μ_theory, or None), ``theory_grid`` ((φ, σ, μ[φ, σ]) or None)
    and ``status`` (part → "done" or why not; ``skipped_points``)."""

    flow: dict
    skipped: dict = field(default_factory=dict)
    eq1: ViscosityFromMuFit | None = None
    eq1_free: ViscosityFromMuFit | None = None
    wyart_cates: WyartCatesFit | None = None
    diagrams: list = field(default_factory=list)
    theory: TheoryFlow | None = None
    wyart_cates_rejected: WyartCatesFit | None = None
    theory_grid: tuple | None = None
    status: dict = field(default_factory=dict)


def flow_row(phi: float, sigma: float, timeseries: dict, *, transient: float, jammed: bool | None) -> dict | str:
    """One row of the flow table from the time series ``timeseries`` (column → 1D array, units
    of :data:`forcespace.trajectory.TIMESERIES_UNITS`) of the point at area fraction ``phi`` and
    imposed stress ``sigma`` (σ0) (:func:`steady_state` over strain ≥ ``transient``; ``jammed``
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
    z = z_err = float("nan")
    if "contact_number" in timeseries and "strain" in timeseries:
        keep = np.asarray(timeseries["strain"]) >= transient
        if keep.any():
            z, z_err = block_average(np.asarray(timeseries["contact_number"], dtype=float)[keep])
    return {
        "phi": phi,
        "sigma": sigma,
        "eta": ss.eta,
        "eta_err": ss.eta_err,
        "mu": ss.mu,
        "mu_err": ss.mu_err,
        "shear_rate": ss.shear_rate,
        "pressure": ss.pressure,
        "contact_number": z,
        "contact_number_err": z_err,
        "jammed": float(ss.jammed),
    }


def _jamming_fractions(flow: dict, jam, wc, status: dict) -> tuple[float, float, str]:
    """(φ_J^μ, φ_J^0, where from) of the simulated phase diagram: Wyart–Cates' when it is drawn,
    else the divergence of η_r at the highest and the lowest stress whose fit is drawn
    (:mod:`~forcespace.rheology.divergence`); ``status["jamming_divergence"]`` lists φ_J(σ)."""
    fits = divergence_by_stress(flow["phi"], flow["sigma"], flow["eta"], flow["eta_err"], jam)
    status["jamming_divergence"] = "; ".join(
        f"σ = {f.sigma:g}: φ_J = {f.phi_j:.4f} ± {f.err:.2g} (χ²_red {f.chi2_red:.2g}"
        + (")" if f.drawn else f", not used: {f.why})")
        for f in fits
    )
    if wc is not None:
        return wc.model.phi_mu, wc.model.phi_0, "wyart-cates"
    hi, lo = jamming_fractions(fits)
    if hi is None:
        return float("nan"), float("nan"), "none"
    return hi.phi_j, lo.phi_j, f"divergence of eta_r at sigma = {hi.sigma:g} and {lo.sigma:g} sigma0"


def analyse_study(
    flow: dict,
    skipped: dict,
    theory_grid: tuple | None,
    *,
    method: str = "spline",
    mu_c: float | str = "theory",
    K: float | str = "fit",
    theory_reason: str | None = None,
    z_min: float = Z_FRICTIONAL,
) -> StudyRheology:
    """The study-level analysis of a flow table (``flow``: columns of :data:`FLOW_UNITS`) and the
    theory's μ on the grid (``theory_grid`` = (φ, σ, μ[φ, σ]) or None).

    Eq. 1 on the frictional branch (Z ≥ ``z_min``, :data:`Z_FRICTIONAL`) twice: μ_c = the lowest
    observed μ (the supplement's definition) and μ_c free; Wyart–Cates on the flowing points at
    or above each φ's repulsive thinning (:func:`above_thinning`), with ≥ 5 of them at ≥ 2 φ, used
    (drawn, φ_J) only when :attr:`~forcespace.rheology.WyartCatesFit.drawn`; the simulated phase diagram (``method``: DST interpolation); the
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
    eq1, eq1_free = _fit_eq1_branch(flow, z_min, status)
    wc = None
    keep = above_thinning(flow["phi"], flow["sigma"], flow["eta"]) & (flow["jammed"] == 0)
    n_wc = int(keep.sum())
    if n_wc >= 5 and np.unique(flow["phi"][keep]).size >= 2:
        try:
            err = flow["eta_err"][keep]
            use_err = np.all(np.isfinite(err) & (err > 0))
            wc = fit_wyart_cates(flow["phi"][keep], flow["sigma"][keep], flow["eta"][keep], err if use_err else None)
            wc = replace(wc, branch=f"{n_wc} of {n_flow} flowing points: stresses above the repulsive thinning")
            if wc.drawn:
                status["wyart_cates"] = (
                    f"done: φ_0 = {wc.model.phi_0:.4f} ± {wc.errors['phi_0']:.2g}, χ²_red = {wc.chi2_red:.3g}"
                    f" ({wc.branch})"
                )
            else:  # not drawn, not used for φ_J: the data do not determine it or it misses them
                status["wyart_cates"] = f"not drawn: {wc.why_not_drawn()} ({wc.branch})"
                out.wyart_cates_rejected = wc
                wc = None
        except ValueError as e:
            status["wyart_cates"] = f"not fitted: {e}"
    else:
        status["wyart_cates"] = f"not fitted: {n_wc} flowing points above the thinning at ≥ 2 φ, needs ≥ 5"
    diagrams: list[PhaseDiagram] = []
    if flow["phi"].size:
        jam = flow["jammed"] > 0
        phi_j_mu, phi_j_0, phi_j_from = _jamming_fractions(flow, jam, wc, status)
        d = phase_diagram_from_curves(
            flow["phi"],
            flow["sigma"],
            np.where(jam, np.inf, flow["eta"]),
            jam,
            method=method,
            phi_j_mu=phi_j_mu,
            phi_j_0=phi_j_0,
        )
        d.meta["phi_j_from"] = phi_j_from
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
    out.eq1, out.eq1_free, out.wyart_cates, out.diagrams, out.theory = eq1, eq1_free, wc, diagrams, tf
    return out


def above_thinning(phi, sigma, eta) -> np.ndarray:
    """Mask of the points at or above the repulsive thinning of their φ: at each φ, the stresses
    from the one of lowest η up (the low-stress thinning, where the repulsion sets the scale, is
    outside the Wyart–Cates model, which has η rise monotonically with σ). Non-finite η
    (jammed) are kept."""
    phi, sigma, eta = (np.asarray(a, dtype=float) for a in (phi, sigma, eta))
    keep = np.ones(phi.shape, dtype=bool)
    for p in np.unique(phi):
        sel = np.flatnonzero((phi == p) & np.isfinite(eta))
        if sel.size:
            s_min = sigma[sel[np.argmin(eta[sel])]]
            keep[(phi == p) & (sigma < s_min)] = False
    return keep


def _branch(flow: dict, z_min: float, phi_min: float | None = None) -> tuple[np.ndarray, np.ndarray, str]:
    """(flowing mask, branch mask, description) of the frictional branch: flowing points with
    Z ≥ ``z_min`` (every flowing point when the table has no Z), and φ ≥ ``phi_min`` if given."""
    flowing = (flow["jammed"] == 0) & np.isfinite(flow["eta"]) & np.isfinite(flow["mu"])
    z = flow.get("contact_number", np.full(flow["phi"].shape, np.nan))
    sub = flowing if phi_min is None else flowing & (flow["phi"] >= phi_min - 1e-9)
    where = "" if phi_min is None else f", φ ≥ {phi_min:g}"
    if np.any(np.isfinite(z[flowing])):
        mask = sub & (z >= z_min)
        text = f"Z ≥ {z_min:g}{where} ({int(mask.sum())} of {int(flowing.sum())} flowing points)"
    else:
        mask = sub
        text = f"{int(mask.sum())} of {int(flowing.sum())} flowing points{where} (no Z in the flow table)"
    return flowing, mask, text


def _errors(flow: dict, mask) -> tuple:
    """(η errors, μ errors) of the masked points, each None unless finite and > 0 at every one."""
    out = []
    for key in ("eta_err", "mu_err"):
        e = flow.get(key, np.full(flow["phi"].shape, np.nan))[mask]
        out.append(e if e.size and np.all(np.isfinite(e) & (e > 0)) else None)
    return out[0], out[1] if out[0] is not None else None


def _fit_one(flow: dict, mask, mu_c) -> ViscosityFromMuFit:
    """Eq. 1 on the masked points with both axes' errors where every point has them."""
    eta_err, mu_err = _errors(flow, mask)
    return fit_viscosity_from_mu(flow["mu"][mask], flow["eta"][mask], eta_err, mu_c=mu_c, mu_err=mu_err)


def _describe(f: ViscosityFromMuFit, free: bool, branch: str) -> str:
    c = f"μ_c = {f.mu_c:.4f}" + (f" ± {f.mu_c_err:.2g}" if free else "")
    how = "errors on μ and η (orthogonal distance)" if f.errors_in_mu else "errors on η only"
    head = f"{c}, K = {f.K:.4g} ± {f.K_err:.2g}, χ²_red = {f.chi2_red:.3g} ({how}), on {branch}"
    return f"done: {head}" if f.drawn else f"not drawn: {f.why_not_drawn()}; {head}"


def eq1_variants(flow: dict, z_min: float = Z_FRICTIONAL, phi_larger: float = PHI_EQ1_LARGER) -> dict:
    """Eq. 1 four ways (issue 30, item 4), each with the errors on μ and η together: on the whole
    frictional branch (Z ≥ ``z_min``) and on the supplement's subset (φ ≥ ``phi_larger``), with
    μ_c free and μ_c = the lowest μ *of that branch* (whose own point then leaves the fit).
    Returns ``{(subset, mu_c): ViscosityFromMuFit or the reason it was not fitted}`` with subset
    "frictional" or "larger phi" and mu_c "free" or "lowest of branch"."""
    out = {}
    for subset, phi_min in (("frictional", None), ("larger phi", phi_larger)):
        _, mask, branch = _branch(flow, z_min, phi_min)
        for how in ("free", "lowest of branch"):
            try:
                if not mask.any():
                    raise ValueError("no point on the branch")
                mu_c = "fit" if how == "free" else float(np.min(flow["mu"][mask]))
                f = _fit_one(flow, mask, mu_c)
                out[(subset, how)] = replace(f, mu_c_mode="fit" if how == "free" else "lowest", branch=branch)
            except ValueError as e:
                out[(subset, how)] = f"not fitted: {e} (on {branch})"
    return out


def _fit_eq1_branch(flow: dict, z_min: float, status: dict) -> tuple:
    """Eq. 1 on the frictional branch (Z ≥ ``z_min``; every flowing point when the flow table
    has no Z), with the errors on μ and η together where every point has both: with the
    supplement's μ_c, the lowest μ observed over all flowing points, and with μ_c free. Writes
    ``status['eq1']``, ``status['eq1_free']`` and ``status['eq1_variants']`` (:func:`eq1_variants`)."""
    flowing, branch_mask, branch = _branch(flow, z_min)
    fits = []
    for key, mode in (("eq1", "lowest"), ("eq1_free", "fit")):
        try:
            if mode == "lowest":
                if not flowing.any():
                    raise ValueError("no flowing points")
                mu_c = float(np.min(flow["mu"][flowing]))
                f = replace(_fit_one(flow, branch_mask, mu_c), mu_c_mode="lowest", branch=branch)
                status[key] = _describe(f, False, branch).replace(
                    f"μ_c = {f.mu_c:.4f}", f"μ_c = {f.mu_c:.4f} (lowest μ observed)", 1
                )
            else:
                f = replace(_fit_one(flow, branch_mask, "fit"), branch=branch)
                status[key] = _describe(f, True, branch)
            fits.append(f)
        except ValueError as e:
            status[key] = f"not fitted: {e} (on {branch})"
            fits.append(None)
    lines = []
    for (subset, how), f in eq1_variants(flow, z_min).items():
        text = f if isinstance(f, str) else _describe(f, how == "free", f.branch)
        lines.append(f"{subset}, μ_c {how}: {text}")
    status["eq1_variants"] = "; ".join(lines)
    return fits[0], fits[1]
