"""The theory's verdict beside the simulation (issue 22): per point μ_sim, the null model, the
paper's route (filled where it passes its criteria, hollow where it is undefined: its F-minimum
drawn all the same) and the controlled route (where defined); below, ρ_v·B with its error and
the spinodal ρ_v·B = 1. Input: :class:`forcespace.verdict.PointVerdict` objects (μ
dimensionless, ρ_v·B dimensionless)."""

from __future__ import annotations

import textwrap

import numpy as np

__all__ = ["plot_verdict"]


def plot_verdict(points, summary: str = ""):
    """Two panels over the points (x: one slot per point, labelled φ and σ in σ0): μ of every
    route against μ_sim, and ρ_v·B ± its error with the spinodal line at 1. Returns the figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    pts = sorted(points, key=lambda p: (p.phi, p.sigma))
    x = np.arange(len(pts))
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(max(6.0, 0.8 * len(pts) + 2), 7), sharex=True)

    def col(name, default=np.nan):
        return np.array([default if getattr(p, name) is None else float(getattr(p, name)) for p in pts])

    ax.errorbar(x, col("mu_sim"), yerr=col("mu_sim_err"), fmt="o", color="k", capsize=3, label="μ_sim (simulation)")
    ax.errorbar(
        x + 0.12, col("mu_null"), yerr=col("mu_null_err"), fmt="s", color="tab:blue", capsize=3, label="μ_null (LOO ρ*)"
    )
    paper = col("mu_paper")
    ok = np.array([p.paper_defined for p in pts], dtype=bool)
    if ok.any():
        ax.plot(x[ok] - 0.12, paper[ok], "D", color="tab:orange", label="paper's route (passes p1–p3)")
    if (~ok).any():
        ax.plot(
            x[~ok] - 0.12, paper[~ok], "D", mfc="none", color="tab:orange", label="paper's route, undefined (F-minimum)"
        )
    ctrl = col("mu_controlled")
    if np.isfinite(ctrl).any():
        ax.errorbar(x + 0.24, ctrl, yerr=col("mu_controlled_err"), fmt="^", color="tab:green", label="controlled μ")
    n_undef = int(np.sum(~np.isfinite(ctrl)))
    if n_undef:
        off = all(p.controlled.startswith("off") for p in pts)
        ax.text(
            0.01,
            0.02,
            "controlled route: off ([theory] controlled = false)"
            if off
            else f"controlled route: undefined at {n_undef} of {len(pts)}",
            transform=ax.transAxes,
            fontsize=8,
            color="tab:green",
        )
    ax.set_ylabel("μ")
    ax.legend(fontsize=8, loc="best")
    ax.set_title("theory verdict per point" + ("\n" + textwrap.fill(summary, 120) if summary else ""), fontsize=8)
    rb = np.array([p.spinodal.rho_v_B if p.spinodal is not None else np.nan for p in pts])
    rbe = np.array([p.spinodal.rho_v_B_err if p.spinodal is not None else np.nan for p in pts])
    bx.errorbar(x, rb, yerr=rbe, fmt="o", color="tab:red", capsize=3, label="ρ_v·B (data's density)")
    bx.axhline(1.0, color="k", ls="--", lw=1, label="spinodal ρ_v·B = 1")
    bx.set_ylabel("ρ_v·B")
    bx.legend(fontsize=8)
    bx.set_xticks(x)
    bx.set_xticklabels([f"{p.phi:.2f}\n{p.sigma:g}σ0" for p in pts], fontsize=8)
    bx.set_xlabel("point (φ, σ)")
    fig.tight_layout()
    return fig
