"""Boyer–Guazzelli–Pouliquen μ(I_v) rheology of dense suspensions (viscous number I_v = η0 γ̇/P)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BoyerGuazzelliPouliquen:
    """μ(I_v) rheology of Boyer, Guazzelli, Pouliquen, PRL 107, 188301 (2011).

    μ(I) = μ1 + (μ2 − μ1)/(1 + I0/I) + I + (5/2) φ_m I^(1/2) and φ(I) = φ_m/(1 + I^(1/2)),
    I = I_v = η_f γ̇/P the viscous number. Shear and normal viscosities relative to the fluid:
    η_s = μ/I, η_n = 1/I. Small-I limit: μ − μ1 ≈ (5/2) φ_m I^(1/2), i.e. Eq. 1 with μ_c = μ1 and
    K = ((5/2) φ_m)² (:meth:`eq1_limit`).

    Parameters (dimensionless): ``mu1`` μ1 (the quasi-static friction, μ(I → 0)), ``mu2`` μ2 (the
    limit of the first two terms at large I), ``I0`` (the crossover viscous number) and
    ``phi_m`` φ_m (the jamming fraction, φ(I → 0)). In the package's units I_v = γ̇/P with γ̇ in
    F0/(6πη0a²) and P in σ0 (η0 γ̇/P exactly, since σ0 = F0/(6πa²)).
    """

    mu1: float = 0.32
    mu2: float = 0.7
    I0: float = 0.005
    phi_m: float = 0.585

    def viscous_number(self, phi) -> np.ndarray:
        """I_v(φ) = (φ_m/φ − 1)² at area fractions ``phi``, for 0 < φ < φ_m (NaN otherwise)."""
        phi = np.asarray(phi, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            i = (self.phi_m / phi - 1) ** 2
        return np.where((phi > 0) & (phi < self.phi_m), i, np.nan)

    def mu(self, I) -> np.ndarray:
        """μ(I_v) at viscous numbers ``I`` (> 0, dimensionless)."""
        I = np.asarray(I, dtype=np.float64)
        return self.mu1 + (self.mu2 - self.mu1) / (1 + self.I0 / I) + I + 2.5 * self.phi_m * np.sqrt(I)

    def phi(self, I) -> np.ndarray:
        """φ(I_v) = φ_m/(1 + √I_v) at viscous numbers ``I`` (≥ 0)."""
        return self.phi_m / (1 + np.sqrt(np.asarray(I, dtype=np.float64)))

    def shear_viscosity(self, phi) -> np.ndarray:
        """η_s(φ) = μ(I_v(φ))/I_v(φ) (relative to the fluid, η0) at area fractions ``phi``."""
        I = self.viscous_number(phi)
        return self.mu(I) / I

    def normal_viscosity(self, phi) -> np.ndarray:
        """η_n(φ) = P/(η_f γ̇) = 1/I_v(φ) (η0) at area fractions ``phi``."""
        return 1.0 / self.viscous_number(phi)

    def eq1_limit(self) -> tuple[float, float]:
        """(μ_c, K) of Eq. 1 reached as I_v → 0: (μ1, (2.5 φ_m)²)."""
        return self.mu1, (2.5 * self.phi_m) ** 2
