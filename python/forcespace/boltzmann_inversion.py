"""Iterative Boltzmann inversion of the vertex-gas potential (spec force-space §3, optional).

Start from ``V2 = −ln g2_target`` and repeat ``V2 ← V2 + α·ln(g2_MC/g2_target)`` with NVT Monte
Carlo runs (:class:`forcespace.vertexgas.VertexGas`) and the g2 of their configurations
(:func:`forcespace.correlation.g2`). Heights in units of the mean edge force, energies in k_B T.
A layer above the potential, the vertex gas and the correlation it combines.
"""

from __future__ import annotations

import builtins

import numpy as np

from .correlation import g2 as measure_g2
from .potential import H_CO, H_HC, STEEPNESS, PairPotential, v2_from_g2
from .vertexgas import VertexGas

__all__ = ["iterative_boltzmann_inversion"]


def iterative_boltzmann_inversion(
    target,
    mu,
    n_vertices,
    *,
    n_iter=5,
    n_sweeps=2000,
    n_equil=500,
    snapshot_every=20,
    alpha=1.0,
    min_count=20.0,
    sigma=15.0,
    seed=0,
    threads=1,
    h_hc=H_HC,
    h_co=H_CO,
    steepness=STEEPNESS,
    range=None,
    progress=False,
):
    """Iterative Boltzmann inversion (spec §3, optional): start from ``V2 = −ln g2_target`` and
    repeat ``V2 ← V2 + alpha·ln(g2_MC/g2_target)`` (bins where both have ``≥ min_count`` counts)
    with NVT Monte Carlo runs of ``n_vertices`` at box ``Γ(mu)``.

    ``target``: a Cartesian ``forcespace.correlation.G2`` whose edges are
    ``linspace(−h_max, h_max, bins + 1)``. Returns ``(potential, history)``; ``history`` lists,
    per iteration, the count-weighted rms of ``ln(g2_MC/g2_target)`` of the potential used in it.
    """
    ex, ey = (np.asarray(e, dtype=float) for e in target.edges)
    h_max, bins = float(ex[-1]), len(ex) - 1
    tgt = 0.5 * (target.g2 + target.g2[::-1, ::-1])
    x, y, v2 = v2_from_g2(ex, ey, target.g2, target.counts, min_count=min_count)
    history = []
    pot = None
    for it in builtins.range(n_iter + 1):
        pot = PairPotential.from_table(x, y, v2, h_hc=h_hc, h_co=h_co, steepness=steepness, range=range)
        if it == n_iter:
            break
        gas = VertexGas(pot, mu, n_vertices, sigma_box=sigma, box_every=0, seed=seed + it, threads=threads)
        gas.run(n_equil, sample_every=n_equil, tune=True, progress=False)
        snaps = gas.run(
            n_sweeps, sample_every=snapshot_every, snapshot_every=snapshot_every, progress=progress
        ).snapshots
        res = measure_g2([(h, gas.gamma) for h in snaps], grid="cartesian", h_max=h_max, bins=bins)
        g = 0.5 * (res.g2 + res.g2[::-1, ::-1])
        c = 0.5 * (res.counts + res.counts[::-1, ::-1])
        ok = (c >= min_count) & (tgt > 0) & (g > 0) & (target.counts >= min_count)
        d = np.zeros_like(v2)
        d[ok] = np.log(g[ok] / tgt[ok])
        history.append(float(np.sqrt(np.sum(c[ok] * d[ok] ** 2) / max(np.sum(c[ok]), 1.0))))
        v2 = v2 + alpha * d
    return pot, history
