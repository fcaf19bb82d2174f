"""Figures of the shear protocols (forcespace.protocols) and of flow curves (forcespace.flowcurve):
the flow curve with the DST criterion, the transient after a shear reversal, Lissajous curves
with the moduli, and the hysteresis of a stress ramp.

Units on the axes: σ in σ0, η in η0, γ̇ in F0/(6πη0a²), strains dimensionless. Each function
takes arrays or objects (never a file) and writes a PNG at ``path`` (atomically, ``save_png``)
and returns ``path``.
"""

from __future__ import annotations

import numpy as np

from . import save_png
from .rheology import phi_colors

__all__ = ["plot_flowcurve", "plot_reversal", "plot_oscillation", "plot_ramp"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_flowcurve(fc, path):
    """η_r(σ) and γ̇(σ), log–log, error bars, one colour per φ (a :class:`forcespace.flowcurve.
    FlowCurve`); jammed points as crosses at the bottom of the γ̇ panel, points stopped at their
    wall limit as open circles off the curve (none where they have no steady value yet: a panel
    with nothing to draw says so, on a linear axis); the DST criterion
    d ln γ̇/d ln σ = 0 marked by dashed vertical lines at its crossings (onset and end) and
    shaded where the local slope is ≤ 0."""
    plt = _plt()
    t = fc.table()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.2), constrained_layout=True)
    cols = phi_colors(t["phi"])
    eta, rate = t["viscosity"], t["shear_rate"]
    # Only positive finite values can be drawn on the log axes: a point stopped at its wall limit
    # before its transient ended has none (NaN), and a sweep of only such points drew nothing
    # and failed ("Data cannot be log-scaled").
    has = {"eta": np.isfinite(eta) & (eta > 0), "rate": np.isfinite(rate) & (rate > 0)}
    on_curve = (t["jammed"] == 0) & (t["wall_limit"] == 0)  # the points the DST analysis uses
    rate_lo = np.min(rate[has["rate"] & (t["jammed"] == 0)]) if (has["rate"] & (t["jammed"] == 0)).any() else 1e-4
    for phi, c in cols.items():
        at = t["phi"] == phi
        for a, y, key in ((a1, eta, "eta"), (a2, rate, "rate")):
            k = at & on_curve & has[key]
            err = t["viscosity_err" if key == "eta" else "shear_rate_err"]
            a.errorbar(
                t["sigma"][k],
                y[k],
                err[k],
                fmt="o-",
                color=c,
                ms=4,
                capsize=2,
                label=f"φ = {phi:g}" if a is a1 and k.any() else None,
            )
            w = at & (t["wall_limit"] == 1) & has[key]  # unfinished: open markers, off the curve
            if w.any():
                a.plot(
                    t["sigma"][w],
                    y[w],
                    "o",
                    mfc="none",
                    color=c,
                    ms=6,
                    label=f"wall limit (φ = {phi:g})" if a is a1 else None,
                )
        j = at & (t["jammed"] == 1)
        if j.any():
            a2.plot(t["sigma"][j], np.full(j.sum(), rate_lo / 3), "x", color=c, ms=7, label=f"jammed (φ = {phi:g})")
        k = at & on_curve & has["eta"]
        d = fc.dst.get(float(phi), {})
        for s in d.get("onset", []):
            for a in (a1, a2):
                a.axvline(s, color=c, ls="--", lw=1)
        for s in d.get("end", []):
            for a in (a1, a2):
                a.axvline(s, color=c, ls=":", lw=1)
        if float(phi) in fc.slopes:
            sm, sl = fc.slopes[float(phi)]
            sg = t["sigma"][k]
            for i, v in enumerate(sl):
                if v <= 0 and i + 1 < sg.size:
                    a2.axvspan(sg[i], sg[i + 1], color=c, alpha=0.12, lw=0)
    outcomes = ", ".join(f"{o} ×{int(t[o].sum())}" for o in ("finished", "jammed", "wall_limit") if t[o].any())
    for a, drawn in ((a1, has["eta"].any()), (a2, has["rate"].any() or (t["jammed"] == 1).any())):
        if t["sigma"].size:
            a.set_xscale("log")
            a.set_xlim(t["sigma"].min() / 1.5, t["sigma"].max() * 1.5)
        if drawn:
            a.set_yscale("log")
        else:
            a.text(
                0.5,
                0.5,
                f"no steady value to draw\n(points: {outcomes or 'none'})",
                transform=a.transAxes,
                ha="center",
                va="center",
                fontsize=9,
            )
            a.set_yticks([])
        a.set_xlabel("σ / σ0")
    a1.set_ylabel("η_r = σ/⟨γ̇⟩")
    a2.set_ylabel("γ̇ (F0/6πη0a²)")
    if a1.get_legend_handles_labels()[0]:
        a1.legend(fontsize=8)
    a2.set_title("dashed: d ln γ̇/d ln σ = 0 (DST onset); dotted: end; shaded: slope ≤ 0", fontsize=8)
    return save_png(fig, path)


def plot_reversal(timeseries: dict, at, path, *, window=(-1.0, 3.0), dpi: int = 150):
    """η_r (total and contact part) and the contact number Z against the strain since each
    reversal Γ − Γ_r (one curve per reversal), from a run's time series."""
    plt = _plt()
    g = np.asarray(timeseries["protocol_strain"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True, constrained_layout=True)
    for k, gr in enumerate(at):
        sel = np.nonzero(g >= gr)[0]
        if not sel.size:
            continue
        g0 = g[sel[0]]
        m = (g - g0 >= window[0]) & (g - g0 <= window[1])
        x = g[m] - g0
        a1.plot(x, np.abs(timeseries["viscosity"][m]), lw=1, label=f"reversal {k + 1} (Γ = {g0:.2f})")
        a1.plot(x, timeseries["viscosity_contact"][m], lw=0.8, ls=":", color=a1.lines[-1].get_color())
        a2.plot(x, timeseries["contact_number"][m], lw=1)
    a1.axvline(0, color="k", lw=0.6)
    a2.axvline(0, color="k", lw=0.6)
    a1.set_ylabel("η_r = σ_xy/γ̇ (solid), contact part (dotted)")
    a2.set_ylabel("Z")
    a2.set_xlabel("strain since reversal Γ − Γ_r")
    a1.legend(fontsize=8)
    return save_png(fig, path, dpi)


def plot_oscillation(timeseries: dict, moduli: dict, path, *, title="", dpi: int = 150):
    """Elastic (σ against γ) and viscous (σ against γ̇) Lissajous curves of the last analysed
    cycle, with G′, G″ and I3/I1 from :func:`forcespace.protocols.oscillation_moduli`."""
    plt = _plt()
    li = moduli["lissajous"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 4.0), constrained_layout=True)
    a1.plot(li["strain"], li["shear_stress"], lw=1.2)
    a2.plot(li["shear_rate"], li["shear_stress"], lw=1.2)
    a2.locator_params(axis="x", nbins=5)
    a1.set_xlabel("γ − ⟨γ⟩")
    a2.set_xlabel("γ̇ (F0/6πη0a²)")
    for a in (a1, a2):
        a.set_ylabel("σ_xy / σ0")
        a.axhline(0, color="k", lw=0.5)
        a.axvline(0, color="k", lw=0.5)
    fig.suptitle(
        f"{title}  G′ = {moduli['G_prime']:.3g} ± {moduli['G_prime_err']:.2g}, G″ = {moduli['G_double_prime']:.3g} ± "
        f"{moduli['G_double_prime_err']:.2g} σ0, I3/I1 = {moduli['I3_I1']:.2g}",
        fontsize=9,
    )
    return save_png(fig, path, dpi)


def plot_ramp(steps: dict, path, *, title="", dpi: int = 150):
    """η_r and γ̇ of each ramp step against its σ, up (filled) and down (open): the hysteresis
    loop of the flow curve."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 4.0), constrained_layout=True)
    br = np.asarray(steps["branch"])
    up = br >= 0
    down = br <= 0
    for m, style, lab in ((up, "o-", "up"), (down, "s--", "down")):
        a1.errorbar(
            steps["stress"][m],
            steps["viscosity"][m],
            steps["viscosity_err"][m],
            fmt=style,
            capsize=2,
            label=lab,
            mfc="none" if lab == "down" else None,
        )
        a2.errorbar(
            steps["stress"][m],
            steps["shear_rate"][m],
            steps["shear_rate_err"][m],
            fmt=style,
            capsize=2,
            mfc="none" if lab == "down" else None,
        )
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("σ / σ0")
    a1.set_ylabel("η_r (step mean)")
    a2.set_ylabel("γ̇ (F0/6πη0a²)")
    a1.legend()
    fig.suptitle(title, fontsize=9)
    return save_png(fig, path, dpi)
