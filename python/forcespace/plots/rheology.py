"""Rheology figures: Eq. 1 (Fig. 1), the DST phase diagram (Fig. 2), μ(φ, σ) (Fig. 6), the
theory's viscosity (Fig. 13) and simulated flow curves η(σ), γ̇(σ).

Units on the axes: σ in σ0, η in η0, γ̇ in γ̇0 = σ0/η0; μ = σ_xy/P. Each function draws into
``ax`` (a new figure when None) and returns the Axes (or the Figure for multi-panel plots).
"""

from __future__ import annotations

import numpy as np

from .. import rheology as rh

__all__ = [
    "plot_eq1",
    "plot_phase_diagram",
    "plot_mu",
    "plot_theory_viscosity",
    "plot_flow_curves",
    "phi_colors",
]


def _axes(ax, figsize=(5.2, 4.0)):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    return ax


def phi_colors(phis) -> dict:
    """A colour per packing fraction (viridis, low φ dark)."""
    import matplotlib

    phis = sorted(set(float(p) for p in np.atleast_1d(phis)))
    cmap = matplotlib.colormaps["viridis"]
    n = max(len(phis) - 1, 1)
    return {p: cmap(0.9 * k / n) for k, p in enumerate(phis)}


def plot_eq1(
    phi, mu, eta, fit: rh.ViscosityFromMuFit | None = None, *, eta_err=None, ax=None, fits=None, z=None, z_min=None
):
    """Fig. 1: η vs μ per φ (symbols) and the fitted Eq. 1, η = K μ (μ − μ_c)⁻² (lines).

    ``phi``, ``mu``, ``eta`` (η0), optional ``eta_err``: state points (flowing ones are drawn).
    ``fit`` and/or ``fits`` (a list of :class:`~forcespace.rheology.ViscosityFromMuFit`): each is drawn only
    when :attr:`~forcespace.rheology.ViscosityFromMuFit.drawn` (solid for μ_c = lowest μ, dashed for μ_c
    fitted; the label carries μ_c, K and χ²_red); a fit that is not drawn is listed in the
    corner with why. With ``z`` and ``z_min``, points off the frictional branch (Z < z_min) are
    drawn open.
    """
    ax = _axes(ax)
    phi, mu, eta = (np.asarray(a, dtype=float) for a in (phi, mu, eta))
    err = None if eta_err is None else np.asarray(eta_err, dtype=float)
    cols = phi_colors(phi)
    ok = np.isfinite(eta) & np.isfinite(mu)
    on = np.ones(phi.shape, bool) if z is None or z_min is None else np.asarray(z, dtype=float) >= z_min
    for p, c in cols.items():
        labelled = False
        for branch, face in ((True, c), (False, "none")):
            s = ok & (phi == p) & (on == branch)
            if s.any():
                ax.errorbar(
                    mu[s],
                    eta[s],
                    yerr=None if err is None else err[s],
                    fmt="o",
                    color=c,
                    mfc=face,
                    ms=5,
                    capsize=2,
                    label=None if labelled else f"φ = {p:.3f}",
                )
                labelled = True
    all_fits = ([fit] if fit is not None else []) + [f for f in (fits or []) if f is not None]
    notes = []
    for f in all_fits:
        name = "μ_c fitted" if f.mu_c_mode == "fit" else "μ_c = lowest μ"
        if not f.drawn:
            notes.append(f"Eq. 1 ({name}) not drawn: {f.why_not_drawn()}")
            continue
        if not ok.any():
            continue
        m = np.linspace(f.mu_c + 1e-3 * max(np.ptp(mu[ok]), 1e-3), max(mu[ok].max(), f.mu_c + 0.05), 300)
        ls = "--" if f.mu_c_mode == "fit" else "-"
        c_txt = f"{f.mu_c:.3f}" + (f" ± {f.mu_c_err:.2g}" if f.mu_c_mode == "fit" else "")
        ax.plot(
            m,
            f.viscosity(m),
            "k" + ls,
            lw=1.2,
            label=f"Eq. 1: μ_c = {c_txt}, K = {f.K:.3g} ± {f.K_err:.2g}, χ²_red = {f.chi2_red:.2g}",
        )
        ax.axvline(f.mu_c, color="k", ls=":", lw=0.8)
    if notes:
        ax.text(0.02, 0.02, "\n".join(notes), transform=ax.transAxes, fontsize=6, va="bottom", wrap=True)
    ax.set_yscale("log")
    ax.set_xlabel("μ = σ_xy / P")
    ax.set_ylabel("η / η0")
    title = "Fig. 1: viscosity vs stress anisotropy"
    if z is not None and z_min is not None:
        title += f" (open: Z < {z_min:g}, off the frictional branch)"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6)
    return ax


def plot_phase_diagram(
    simulation: rh.PhaseDiagram | None = None,
    theory: rh.PhaseDiagram | None = None,
    wyart_cates: rh.WyartCates | None = None,
    *,
    sigma_range=(1e-2, 1e3),
    phi_range=None,
    points=None,
    ax=None,
):
    """Fig. 2: the (φ, σ) DST phase diagram from simulation, theory and Wyart–Cates on one plot.

    Red: the DST locus (dγ̇/dσ = 0, d ln η/d ln σ = 1): simulation ▲ onset / ▼ end points,
    theory solid line, Wyart–Cates closed form φ_DST(σ) thin dashed. Blue: the shear-jamming
    boundary (no flowing state above it): simulation ■ with the bracketing stresses as error bars,
    theory solid, Wyart–Cates σ_SJ(φ) dashed. Black dashed / dash-dotted verticals: φ_J^μ and
    φ_J^0 (the simulation's diagram's: Wyart–Cates' or the divergence of η_r,
    :mod:`forcespace.rheology.divergence`; else the Wyart–Cates model's), inside the frame;
    red dashed vertical: φ_DST. ``points`` =
    (φ, σ, jammed) of the simulated state points, drawn as grey dots (flowing) and crosses
    (shear jammed).
    """
    ax = _axes(ax, (7.8, 4.4))
    lo_s, hi_s = sigma_range
    phis_all = [d.phi for d in (simulation, theory) if d is not None]
    if phi_range is None:
        pts = np.concatenate(phis_all) if phis_all else np.array([0.70, 0.80])
        extra = [] if wyart_cates is None else [wyart_cates.phi_0 + 0.005]
        extra += [
            v + 0.005
            for d in (simulation, theory)
            if d is not None
            for v in (d.phi_j_mu, d.phi_j_0)
            if np.isfinite(v) and v < 1.0
        ]  # the jamming verticals inside the frame
        phi_range = (min(pts.min(), 0.74) - 0.005, max([pts.max() + 0.005] + extra))
    if points is not None:
        pp, ps, pj = (np.asarray(a) for a in points)
        pj = pj.astype(bool)
        if (~pj).any():
            ax.plot(pp[~pj], ps[~pj], "o", color="0.6", ms=4, label="simulated: flowing")
        if pj.any():
            ax.plot(pp[pj], ps[pj], "x", color="0.3", ms=6, label="simulated: shear jammed")
    if wyart_cates is not None:
        s = np.logspace(np.log10(lo_s), np.log10(hi_s), 400)
        ax.plot(wyart_cates.dst_phi(s), s, "r--", lw=1, label="Wyart–Cates: DST")
        p = np.linspace(wyart_cates.phi_mu + 1e-4, wyart_cates.phi_0 - 1e-4, 300)
        ax.plot(p, wyart_cates.shear_jamming_sigma(p), "b--", lw=1, label="Wyart–Cates: shear jamming")
    if theory is not None:
        d = theory
        for arr, style, lab in (
            (d.sigma_dst_onset, "r-", "theory: DST"),
            (d.sigma_dst_end, "r-", None),
            (d.sigma_sj, "b-", "theory: shear jamming"),
        ):
            ok = np.isfinite(arr)
            if ok.any():
                ax.plot(d.phi[ok], arr[ok], style, lw=2, marker=".", label=lab)
        if np.isfinite(d.phi_j_mu):
            ax.axvline(d.phi_j_mu, color="0.4", ls="--", lw=1, label=f"theory φ_J^μ = {d.phi_j_mu:.3f}")
        if np.isfinite(d.phi_dst):
            ax.axvline(d.phi_dst, color="r", ls=(0, (1, 2)), lw=1.2, label=f"theory φ_DST = {d.phi_dst:.3f}")
    if simulation is not None:
        d = simulation
        ok = np.isfinite(d.sigma_dst_onset)
        if ok.any():
            ax.plot(d.phi[ok], d.sigma_dst_onset[ok], "r^", ms=7, mfc="none", label="simulation: DST onset")
        ok = np.isfinite(d.sigma_dst_end)
        if ok.any():
            ax.plot(d.phi[ok], d.sigma_dst_end[ok], "rv", ms=7, mfc="none", label="simulation: DST end")
        br = d.sigma_sj_bracket
        ok = np.isfinite(d.sigma_sj)
        if ok.any():
            yerr = np.vstack([d.sigma_sj[ok] - br[ok, 0], br[ok, 1] - d.sigma_sj[ok]])
            ax.errorbar(
                d.phi[ok],
                d.sigma_sj[ok],
                yerr=yerr,
                fmt="bs",
                ms=6,
                mfc="none",
                capsize=3,
                label="simulation: shear jamming",
            )
        only_first = ~np.isfinite(br[:, 0]) & np.isfinite(br[:, 1])
        if only_first.any():
            ax.plot(d.phi[only_first], br[only_first, 1], "bs", ms=6, label="simulation: jammed at lowest σ")
        if np.isfinite(d.phi_dst):
            ax.axvline(d.phi_dst, color="r", ls="--", lw=1.2, label=f"simulation: φ_DST = {d.phi_dst:.3f}")
    pj_mu = (
        simulation.phi_j_mu
        if simulation is not None and np.isfinite(simulation.phi_j_mu)
        else (wyart_cates.phi_mu if wyart_cates is not None else np.nan)
    )
    pj_0 = (
        simulation.phi_j_0
        if simulation is not None and np.isfinite(simulation.phi_j_0)
        else (wyart_cates.phi_0 if wyart_cates is not None else np.nan)
    )
    if np.isfinite(pj_mu):
        ax.axvline(pj_mu, color="k", ls="--", lw=1, label=f"φ_J^μ = {pj_mu:.3f}")
    if np.isfinite(pj_0):
        ax.axvline(pj_0, color="k", ls="-.", lw=1, label=f"φ_J^0 = {pj_0:.3f}")
    ax.set_yscale("log")
    ax.set_ylim(lo_s, hi_s)
    ax.set_xlim(*phi_range)
    ax.set_xlabel("φ")
    ax.set_ylabel("σ_xy / σ0")
    # Say only what is drawn: where the interpolated slope d ln η/d ln σ reaches 1 (the DST
    # onset and end), the shear-jammed points and the jamming fractions; not where shear
    # jamming lies relative to φ_J^μ (the N = 500 study jams left of it).
    ax.set_title("Fig. 2: (φ, σ) phase diagram: d ln η/d ln σ = 1 (DST onset, end), shear jamming, φ_J", fontsize=8)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return ax


def plot_mu(phi, sigma, mu, mu_err=None, *, theory: rh.TheoryFlow | None = None, ax=None):
    """Fig. 6: the stress anisotropy μ vs σ per φ from the simulation (symbols), with the
    theory's μ(φ, σ) (lines, same colours) when given."""
    ax = _axes(ax)
    phi, sigma, mu = (np.asarray(a, dtype=float) for a in (phi, sigma, mu))
    err = None if mu_err is None else np.asarray(mu_err, dtype=float)
    allphi = np.concatenate([phi, theory.phi]) if theory is not None else phi
    cols = phi_colors(allphi)
    for p in sorted(set(phi.tolist())):
        s = (phi == p) & np.isfinite(mu)
        o = np.argsort(sigma[s])
        ax.errorbar(
            sigma[s][o],
            mu[s][o],
            yerr=None if err is None else err[s][o],
            fmt="o-",
            color=cols[p],
            ms=5,
            lw=0.8,
            capsize=2,
            label=f"φ = {p:.3f}",
        )
    if theory is not None:
        for k, p in enumerate(theory.phi):
            ax.plot(theory.sigma, theory.mu[k], "-", color=cols[float(p)], lw=1.8, alpha=0.6)
        ax.axhline(theory.mu_c, color="k", ls=":", lw=0.8, label=f"theory μ_c = {theory.mu_c:.3f}")
    ax.set_xscale("log")
    ax.set_xlabel("σ_xy / σ0")
    ax.set_ylabel("μ")
    ax.set_title("Fig. 6: stress anisotropy" + (" (symbols: simulation, lines: theory)" if theory else ""))
    ax.legend(fontsize=7)
    return ax


def plot_theory_viscosity(theory: rh.TheoryFlow, *, ax=None):
    """Fig. 13: η(σ) from Eq. 1 with the theory's μ(φ, σ), per φ; the dashed line η ∝ σ
    (d ln η/d ln σ = 1) and the DST limits (onset ▲, end ▼) where the slope crosses 1."""
    ax = _axes(ax)
    cols = phi_colors(theory.phi)
    d = theory.diagram
    for k, p in enumerate(theory.phi):
        c = cols[float(p)]
        ok = np.isfinite(theory.eta[k])
        ax.plot(theory.sigma[ok], theory.eta[k][ok], "-", color=c, lw=1.5, label=f"φ = {p:.3f}")
        for s_, mk in ((d.sigma_dst_onset[k], "^"), (d.sigma_dst_end[k], "v")):
            if np.isfinite(s_):
                ax.plot(
                    [s_],
                    [np.interp(np.log(s_), np.log(theory.sigma[ok]), theory.eta[k][ok])],
                    mk,
                    color=c,
                    ms=7,
                    mec="k",
                )
    fin = theory.eta[np.isfinite(theory.eta)]
    if fin.size:
        s = theory.sigma
        ref = np.median(fin) * s / np.sqrt(s[0] * s[-1])
        ax.plot(s, ref, "k--", lw=1, label="η ∝ σ")
        top = min(fin.max() * 2, np.percentile(fin, 90) * 1e3)  # divergences at μ_c run off the top
        ax.set_ylim(fin.min() / 2, top)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("σ_xy / σ0")
    ax.set_ylabel(f"η / η0  (Eq. 1, K = {theory.K:.3g}, μ_c = {theory.mu_c:.3f})")
    ax.set_title("Fig. 13: viscosity from the theory's μ(φ, σ)")
    ax.legend(fontsize=7)
    return ax


def plot_flow_curves(phi, sigma, eta, eta_err=None, *, wyart_cates: rh.WyartCates | None = None, fig=None):
    """Simulated flow curves: η(σ) and γ̇(σ) = σ/η per φ (two panels), with the fitted
    Wyart–Cates curves when given. Jammed points (η = ∞) are drawn at γ̇ = 0 as crosses on
    the lower edge of the γ̇ panel."""
    import matplotlib.pyplot as plt

    if fig is None:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 4.0), constrained_layout=True)
    else:
        a1, a2 = fig.subplots(1, 2)
    phi, sigma, eta = (np.asarray(a, dtype=float) for a in (phi, sigma, eta))
    err = None if eta_err is None else np.asarray(eta_err, dtype=float)
    cols = phi_colors(phi)
    flowing_gd = sigma[np.isfinite(eta)] / eta[np.isfinite(eta)] if np.isfinite(eta).any() else np.array([1.0])
    for p, c in cols.items():
        s = phi == p
        o = np.argsort(sigma[s])
        sg, et = sigma[s][o], eta[s][o]
        er = None if err is None else err[s][o]
        ok = np.isfinite(et)
        a1.errorbar(
            sg[ok],
            et[ok],
            yerr=None if er is None else er[ok],
            fmt="o-",
            color=c,
            ms=5,
            lw=0.8,
            capsize=2,
            label=f"φ = {p:.3f}",
        )
        a2.plot(sg[ok] / et[ok], sg[ok], "o-", color=c, ms=5, lw=0.8)
        if (~ok).any():
            a2.plot(np.full((~ok).sum(), flowing_gd.min() / 3), sg[~ok], "x", color=c, ms=8)
        if wyart_cates is not None:
            sf = np.logspace(np.log10(sigma.min()), np.log10(sigma.max()), 300)
            ef = wyart_cates.viscosity(p, sf)
            fo = np.isfinite(ef)
            a1.plot(sf[fo], ef[fo], "--", color=c, lw=1)
            a2.plot(sf[fo] / ef[fo], sf[fo], "--", color=c, lw=1)
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_yscale("log")
    a1.set_xlabel("σ_xy / σ0")
    a1.set_ylabel("η / η0")
    a1.set_title("flow curves" + (" (dashed: Wyart–Cates fit)" if wyart_cates is not None else ""))
    a1.legend(fontsize=7)
    a2.set_xlabel("γ̇ / γ̇0")
    a2.set_ylabel("σ_xy / σ0")
    a2.set_title("σ(γ̇): S-shape = DST; x = jammed")
    return fig
