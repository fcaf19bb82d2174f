"""Pictures of the vertex-gas Monte Carlo (supplement Figs. 14–15): the N_v³ scaling collapse of
ε(μ, N_v), the convergence of Eq. 28 with N_MC, the free energy F(μ) with μ_theory, and the μ
histogram of an NPT run. Inputs are the objects of ``forcespace.freeenergy`` and
``forcespace.vertexgas``; energies in k_B T."""

from __future__ import annotations


import numpy as np

__all__ = ["plot_collapse", "plot_convergence", "plot_free_energy", "save_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_collapse(scans, ax=None):
    """Fig. 14: ``ε/N_v³`` against μ for each scan (error bars: bootstrap)."""
    plt = _plt()
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5, 4))
    for s in sorted(scans, key=lambda s: s.n_vertices):
        n3 = float(s.n_vertices) ** 3
        ax.errorbar(s.mus, s.eps / n3, yerr=s.err / n3, marker="o", ms=3, capsize=2, label=f"$N_v$ = {s.n_vertices}")
    ax.set_xlabel(r"$\mu$")
    ax.set_ylabel(r"$\epsilon(\mu, N_v)/N_v^3$")
    ax.legend()
    return fig


def plot_convergence(scan, ax=None):
    """Fig. 15b: the μ-average of ε from Eq. 28 against N_MC (needs ``scan.convergence``)."""
    if scan.convergence is None:
        raise ValueError("the scan has no convergence data (only Eq. 28 scans do)")
    plt = _plt()
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5, 4))
    n_mc, eps = scan.convergence
    ax.semilogx(n_mc, np.mean(eps, axis=0), marker="o")
    ax.set_xlabel(r"$N_{MC}$")
    ax.set_ylabel(r"$\int \epsilon\, d\mu / \int d\mu$")
    return fig


def plot_free_energy(mus, F, result=None, trace=None, ax=None):
    """F(μ) − min F, the theory's μ (``result`` of ``freeenergy.mu_theory``), and the normalised
    μ histogram of an NPT ``trace`` on a twin axis beside e^{−F}."""
    plt = _plt()
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5, 4))
    F = np.asarray(F, dtype=float)
    ax.plot(mus, F - F.min(), "k-", label=r"$\mathcal{F}(\mu)$")
    if result is not None:
        ax.axvline(result["mu_min"], color="C1", ls="--", label=r"$\mu_{theory}$")
    ax.set_xlabel(r"$\mu$")
    ax.set_ylabel(r"$\mathcal{F} - \mathcal{F}_{min}$ ($k_BT$)")
    if trace is not None:
        tw = ax.twinx()
        p = np.exp(-(F - F.min()))
        tw.plot(mus, p / np.trapezoid(p, mus), "C0-", label=r"$e^{-\mathcal{F}}$")
        d, e = np.histogram(trace.mu, bins=40, density=True)
        tw.step(0.5 * (e[1:] + e[:-1]), d, where="mid", color="C2", label="NPT")
        tw.set_ylabel("density of μ")
        tw.legend(loc="upper right")
    ax.legend(loc="upper left")
    return fig


def save_figure(fig, path, dpi=150):
    """Save ``fig`` as PNG at ``path`` atomically and close it (:func:`forcespace.plots.save_png`)."""
    from . import save_png

    return save_png(fig, path, dpi)
