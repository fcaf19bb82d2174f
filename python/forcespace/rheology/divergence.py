"""Jamming fractions from the divergence of the viscosity at each stress, without a model of
σ (issue 21, Fig. 2): where Wyart–Cates does not describe the flow curves, φ_J(σ) is read off
each stress's own flow points.

**Definition [choice]**: at a stress σ the viscosity diverges as η_r ∝ (φ_J(σ) − φ)^(−2) (the
exponent of Eq. 1 and of Wyart–Cates), so η_r^(−1/2) is linear in φ and vanishes at φ_J(σ).
A weighted straight line through η_r^(−1/2) of the ``n_last`` (3) highest *flowing* φ at that
stress (the ones closest to jamming, where the asymptotic law is meant; errors
δ(η^(−1/2)) = ½ δη η^(−3/2)) gives φ_J(σ) = −c0/c1 with its error by propagation, scaled by
χ²_red and judged by :mod:`forcespace.rheology.fitquality` (three points: one degree of
freedom). φ_J^μ is the value at the highest stress whose fit is drawn (the frictional limit),
φ_J^0 at the lowest (frictionless). Units: φ an area fraction, σ in σ0, η in η0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .fitquality import scale_covariance, why_not_drawn

__all__ = ["DivergenceFit", "divergence_fit", "divergence_by_stress", "jamming_fractions"]


@dataclass
class DivergenceFit:
    """``phi_j`` φ_J (area fraction; NaN when not determined) at one stress ``sigma`` (σ0) from
    the φ used (``phi``), with ``err`` (its 1σ error), ``chi2_red``, ``why`` ('' when drawn)
    and ``scaled`` (errors × √χ²_red)."""

    sigma: float
    phi_j: float
    err: float
    chi2_red: float
    phi: tuple
    scaled: bool = False
    why: str = ""

    @property
    def drawn(self) -> bool:
        """Whether the fit is drawn and used (``why`` is '')."""
        return not self.why


def divergence_fit(sigma: float, phi, eta, eta_err, n_last: int = 3) -> DivergenceFit:
    """The fit of the module docstring at one stress ``sigma`` (σ0) on the flowing points
    given: area fractions ``phi``, relative viscosities ``eta`` (η0) and their 1σ errors
    ``eta_err`` (equal-length arrays; points with a non-finite or non-positive η or error are
    left out), using the ``n_last`` (≥ 2) highest φ; fewer than 2 points: NaN with the reason."""
    if int(n_last) < 2:
        raise ValueError(f"n_last = {n_last!r} is out of range: n_last >= 2")
    phi, eta, err = (np.asarray(x, dtype=np.float64) for x in (phi, eta, eta_err))
    ok = np.isfinite(phi) & np.isfinite(eta) & (eta > 0) & np.isfinite(err) & (err > 0)
    o = np.argsort(phi[ok])[-int(n_last) :]
    phi, eta, err = phi[ok][o], eta[ok][o], err[ok][o]
    if phi.size < 2 or np.unique(phi).size < 2:
        return DivergenceFit(float(sigma), math.nan, math.nan, math.nan, tuple(phi), why=f"{phi.size} flowing φ")
    y = eta**-0.5
    w = 1.0 / (0.5 * err * eta**-1.5) ** 2
    A = np.vstack([np.ones_like(phi), phi]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    c0, c1 = cov @ (A.T @ (w * y))
    dof = phi.size - 2
    chi2 = float(np.sum(w * (y - (c0 + c1 * phi)) ** 2) / dof) if dof > 0 else math.nan
    cov, scaled = scale_covariance(cov, chi2, True)
    if not c1 < 0:  # η does not grow with φ: no divergence ahead
        return DivergenceFit(float(sigma), math.nan, math.nan, chi2, tuple(phi), scaled, "η_r does not grow with φ")
    pj = float(-c0 / c1)
    g = np.array([-1.0 / c1, c0 / c1**2])
    e = float(math.sqrt(g @ cov @ g))
    return DivergenceFit(float(sigma), pj, e, chi2, tuple(float(p) for p in phi), scaled, why_not_drawn(chi2, dof, [e]))


def divergence_by_stress(phi, sigma, eta, eta_err, jammed=None, n_last: int = 3) -> list[DivergenceFit]:
    """:func:`divergence_fit` at every stress of a flow table (flowing points only), by σ.

    ``phi`` (area fractions), ``sigma`` (σ0), ``eta`` (η0), ``eta_err`` (1σ of η): the table's
    equal-length columns, one entry per point; ``jammed``: booleans, True for the points left
    out as shear jammed (None: all flowing); ``n_last``: as for :func:`divergence_fit`."""
    phi, sigma, eta, eta_err = (np.asarray(x, dtype=np.float64) for x in (phi, sigma, eta, eta_err))
    flowing = np.ones(phi.shape, bool) if jammed is None else ~np.asarray(jammed, dtype=bool)
    out = []
    for s in np.unique(sigma):
        k = (sigma == s) & flowing
        out.append(divergence_fit(float(s), phi[k], eta[k], eta_err[k], n_last))
    return out


def jamming_fractions(fits: list[DivergenceFit]) -> tuple[DivergenceFit | None, DivergenceFit | None]:
    """``(φ_J^μ fit, φ_J^0 fit)``: the drawn fits at the highest and the lowest stress (None where
    no fit is drawn)."""
    drawn = sorted((f for f in fits if f.drawn), key=lambda f: f.sigma)
    return (drawn[-1], drawn[0]) if drawn else (None, None)
