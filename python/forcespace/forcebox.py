"""The force-space box of the vertex gas at 𝒩1 = 0 (spec force-space §4, supplement Eqs. 16, 25).

``Γ(μ) = [[−σ, −σ/μ], [σ/μ, σ]]``: **columns** ``Γx = (−σ, σ/μ)``, ``Γy = (−σ/μ, σ)``
(docs/conventions.md), ``σ = Γyy`` (15 by default, the supplement's value at N = 2000), area
``A(μ) = σ²(1/μ² − 1)`` (Eq. 16) for ``0 < μ < 1``, vertices at ``h = Γ s``, ``s ∈ [0, 1)²``
(Eq. 25). Heights (σ, h, A) in the tilings' height unit: ⟨|f|⟩, the mean edge force, by
default, or the supplement's σ_xy·L_2000/15 (:func:`forcespace.tiling.resolve_force_unit`); the
default σ = 15 is the supplement's Γyy at N = 2000, in its unit. μ is dimensionless.

The one place for A(μ), its inverse and its Jacobian on the Python side (the engine's are in
``rust/vertexgas/src/geometry.rs``); the Monte Carlo, the free energy and the cost model use
these.
"""

from __future__ import annotations

import numpy as np

from . import _core

__all__ = ["SIGMA", "gamma_box", "box_area", "mu_of_area", "darea_dmu", "PAPER_MU_RANGE", "paper_mu_grid"]

#: The μ range of the paper's route (supplement Fig. 15: μ from 0.15 to 0.85).
PAPER_MU_RANGE = (0.15, 0.85)

#: Default σ = Γyy of the box (height units): the supplement's σ = 15 at N = 2000 (its unit,
#: :data:`forcespace.tiling.SUPPLEMENT_GAMMA_YY`).
SIGMA = 15.0


def gamma_box(mu: float, sigma: float = SIGMA) -> np.ndarray:
    """Γ(μ) as a 2×2 array, columns Γx = (−σ, σ/μ), Γy = (−σ/μ, σ); ``0 < mu < 1``.

    ``sigma`` is σ_F (heights in ⟨|f|⟩, default 15: the paper's N = 2000 box); ``mu``
    dimensionless. Columns are the lattice vectors (docs/conventions.md, "Force space")."""
    return np.asarray(_core.vg_gamma_box(float(mu), float(sigma)))


def box_area(mu, sigma: float = SIGMA):
    """A(μ) = σ²(1/μ² − 1) (Eq. 16), height units², at ``mu`` (array-like, dimensionless,
    0 < μ < 1 for A > 0) for the box of ``sigma`` = σ = Γyy (height units, default
    :data:`SIGMA`)."""
    mu = np.asarray(mu, dtype=float)
    return sigma**2 * (1.0 / mu**2 - 1.0)


def mu_of_area(a, sigma: float = SIGMA):
    """Inverse of :func:`box_area`: μ = 1/√(1 + A/σ²) (dimensionless) at the areas ``a``
    (array-like, height units², ≥ 0) for the box of ``sigma`` = σ = Γyy (height units, default
    :data:`SIGMA`)."""
    return 1.0 / np.sqrt(1.0 + np.asarray(a, dtype=float) / sigma**2)


def darea_dmu(mu, sigma: float = SIGMA):
    """|dA/dμ| = 2σ²/μ³ (height units²), the Jacobian of μ → A (the NPT ensemble's measure is
    dA), at ``mu`` (array-like, dimensionless, > 0) for the box of ``sigma`` = σ = Γyy (height
    units, default :data:`SIGMA`)."""
    mu = np.asarray(mu, dtype=float)
    return 2 * sigma**2 / mu**3


def paper_mu_grid(range_h: float, sigma: float = SIGMA, n_mu: int = 15, mu_range=PAPER_MU_RANGE):
    """The paper's μ grid, not clipped: ``n_mu`` values evenly on ``mu_range`` (default
    [0.15, 0.85]), and the smallest σ ≥ ``sigma`` at which **every** box Γ(μ) of the grid is at
    least twice the potential's range ``range_h`` wide (the vertex gas needs
    ``range ≤`` half the smallest width; widths grow ∝ σ, the narrowest box is the largest μ).
    Returns ``(mus, sigma_box)``; height units. Where ``sigma_box > sigma`` the caller keeps the
    data's density by scaling N_v with the box area (A ∝ σ²)."""
    from .cell import Cell

    lo, hi = float(mu_range[0]), float(mu_range[1])
    if not (0 < lo < hi < 1) or int(n_mu) < 3 or not (range_h > 0 and np.isfinite(range_h)):
        raise ValueError(
            f"paper_mu_grid needs 0 < mu_min < mu_max < 1, n_mu >= 3, range > 0; got {mu_range}, {n_mu}, {range_h}"
        )
    mus = np.linspace(lo, hi, int(n_mu))
    need = max(range_h / Cell.from_gamma(gamma_box(m, 1.0)).max_cutoff for m in mus)
    return mus, float(max(sigma, need * (1 + 1e-9)))
