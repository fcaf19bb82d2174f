"""The rules every fitted curve of the rheology follows before it is drawn (issue 21).

* **Errors scaled by χ²**: a weighted fit whose reduced χ² exceeds 1 has its covariance
  multiplied by χ²_red (the data scatter more than their error bars say; the Birge ratio, as
  the Particle Data Group scales discrepant averages); an unweighted fit's covariance is the
  residual variance's already. A fit reports ``chi2_red`` and whether its errors were scaled.
* **Drawn only when the data identify it and the model describes them**: at least one degree of
  freedom, every parameter error finite, no parameter on the bound of its search, and
  χ²_red ≤ :data:`CHI2_RED_MAX`. The threshold is 4, not the p-value of χ² alone: the block
  errors of a steady state are themselves uncertain by ≈ 25% (8 blocks), so χ²_red of 1.5–2
  can come from the error bars; χ²_red > 4 needs them underestimated by more than 2×, i.e. a
  model that misses the points. A fit that fails is reported (``why_not_drawn``), not drawn.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CHI2_RED_MAX", "scale_covariance", "why_not_drawn"]

#: Largest reduced χ² of a fit that is drawn (see the module docstring).
CHI2_RED_MAX = 4.0


def scale_covariance(cov, chi2_red: float, weighted: bool):
    """``(cov', scaled)``: the covariance × χ²_red when a weighted fit has χ²_red > 1."""
    if weighted and math.isfinite(chi2_red) and chi2_red > 1.0:
        return np.asarray(cov) * chi2_red, True
    return np.asarray(cov), False


def why_not_drawn(chi2_red: float, dof: int, errors, at_bounds=(), weighted: bool = True) -> str:
    """Why a fit is not drawn, one line ('' when it is drawn): no degree of freedom, a
    non-finite error, a parameter on its search bound, or — for a fit weighted by error bars —
    χ²_red > :data:`CHI2_RED_MAX` (an unweighted fit's χ²_red is the residual variance in its
    own units, not a test of the model)."""
    why = []
    if dof < 1:
        why.append(f"{dof} degrees of freedom")
    if not all(math.isfinite(float(e)) for e in errors):
        why.append("non-finite errors")
    if at_bounds:
        why.append("on the bound of the search: " + ", ".join(at_bounds))
    if weighted and dof >= 1 and not (math.isfinite(chi2_red) and chi2_red <= CHI2_RED_MAX):
        why.append(f"χ²_red = {chi2_red:.3g} > {CHI2_RED_MAX:g} (the model misses the points)")
    return "; ".join(why)
