"""Pictures of the vertex-gas Monte Carlo (supplement Figs. 14–15): the N_v³ scaling collapse of
ε(μ, N_v), the convergence of Eq. 28 with N_MC, the free energy F(μ) with μ_theory, and the μ
histogram of an NPT run. Inputs are the objects of ``forcespace.freeenergy`` and
``forcespace.vertexgas``; energies in k_B T."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_collapse", "plot_convergence", "plot_free_energy", "save_figure", "figure"]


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
    """F(μ) − min F, the paper route's μ (``result``: a
    :class:`~forcespace.freeenergy.FreeEnergyMinimum` of :func:`~forcespace.freeenergy.mu_from_free_energy`), and the normalised
    μ histogram of an NPT ``trace`` on a twin axis beside e^{−F}."""
    plt = _plt()
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5, 4))
    F = np.asarray(F, dtype=float)
    ax.plot(mus, F - F.min(), "k-", label=r"$\mathcal{F}(\mu)$")
    if result is not None:
        mu = result["mu_min"] if isinstance(result, dict) else result.mu_min  # a dict: the old mu_theory's
        ax.axvline(mu, color="C1", ls="--", label=r"$\mu_{theory}$")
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


def _theory_points(f):
    """Per point with a free-energy route in ``<point>/theory`` of the results file ``f`` (a path
    or an open file): (label, EpsilonScan-like, F, theory summary)."""
    from types import SimpleNamespace

    from .. import io as fio
    from .. import store

    if isinstance(f, (str, bytes)) or hasattr(f, "__fspath__"):
        with fio.open_results(f) as opened:
            return _theory_points(opened)
    out = []
    for phi, sig in fio.list_points(f):
        g = fio.point_group(f, phi, sig)
        if "theory" not in g or "epsilon" not in g["theory"]:
            continue
        th = store.read_theory(g["theory"])
        nv = int(store.read_npt(g["montecarlo"])[1].get("n_vertices", 0)) if "montecarlo" in g else 0
        scan = SimpleNamespace(
            mus=th.mu_grid, eps=th.epsilon, err=th.epsilon_err, n_vertices=nv, convergence=th.convergence
        )
        out.append((f"φ = {phi:g}, σ = {sig:g}σ0", scan, th.free_energy, th.summary))
    return out


def figure(number, results_file):
    """Figs. 14 and 15 of the supplement from a pipeline results file (``forcespace plot``; a path
    or an open file):
    14 — ε/N_v³ against μ at every point (Eq. 27's scaled energy; one N_v per point here);
    15 — (a) F(μ) − min F with μ_theory (dashed) and the NPT ⟨μ⟩ (dotted) per point, (b) the
    convergence of Eq. 28 with N_MC (μ-averaged ε). ``None`` when no point has a free-energy route."""
    pts = _theory_points(results_file)
    if not pts or number not in (14, 15):
        return None
    plt = _plt()
    if number == 14:
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for label, scan, _, _ in pts:
            n3 = float(max(scan.n_vertices, 1)) ** 3
            ax.errorbar(
                scan.mus,
                scan.eps / n3,
                yerr=scan.err / n3,
                marker="o",
                ms=3,
                capsize=2,
                label=f"{label}, $N_v$ = {scan.n_vertices}",
            )
        ax.set_xlabel(r"$\mu$")
        ax.set_ylabel(r"$\epsilon(\mu, N_v)/N_v^3$ (Eq. 28)")
        ax.legend(fontsize=6)
        fig.tight_layout()
        return fig
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for k, (label, scan, F, a) in enumerate(pts):
        c = f"C{k % 10}"
        a1.plot(scan.mus, F - np.min(F), "-", color=c, marker=".", label=label)
        if "mu_theory" in a:
            a1.axvline(float(a["mu_theory"]), color=c, ls="--", lw=0.8)
        if "mu_npt" in a:
            a1.axvline(float(a["mu_npt"]), color=c, ls=":", lw=0.8)
        if scan.convergence is not None:
            n_mc, eps = scan.convergence
            a2.semilogx(n_mc, np.mean(eps, axis=0), marker="o", ms=3, color=c, label=label)
    a1.set_xlabel(r"$\mu$")
    a1.set_ylabel(r"$\mathcal{F} - \mathcal{F}_{min}$ ($k_BT$); -- $\mu_{theory}$, $\cdots$ NPT $\langle\mu\rangle$")
    a1.legend(fontsize=6)
    a2.set_xlabel(r"$N_{MC}$")
    a2.set_ylabel(r"$\langle \epsilon \rangle_\mu$ (Eq. 28, $k_BT$)")
    fig.tight_layout()
    return fig


def save_figure(fig, path, dpi=150):
    """Save ``fig`` as PNG at ``path`` atomically and close it (:func:`forcespace.plots.save_png`)."""
    from . import save_png

    return save_png(fig, path, dpi)
