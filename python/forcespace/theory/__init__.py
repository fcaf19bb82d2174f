"""The force-space theory's routes as analysis objects (freud's compute-object style: construct
with the settings, ``.compute(data)`` returns the object, the results are read-only attributes
that raise ``AttributeError`` before ``compute`` has run). Pure analysis: no file I/O; the
pipeline's theory and verdict stages (:mod:`forcespace.pipeline.stages`,
:mod:`forcespace.pipeline.study`) and the studies read their inputs, call these objects and
write the results themselves. docs/theory-validation.md says what each route is worth.

Units: heights (the potential's argument, σ_F, box widths) in the tilings' height unit (the mean
edge force ⟨|f|⟩ in the pipeline), areas in its square, energies and ε in k_B T (β = 1), the
pressure f_p* in k_B T per height unit², μ dimensionless; the box is Γ(μ) of
:func:`forcespace.forcebox.gamma_box` at σ = σ_F.

* :class:`PaperRoute` — the paper's route, **uncontrolled**: ε(μ, N_v) by Eq. 28 on a μ grid,
  F(μ) (spec §5) at one pressure, its minimum and mean, and the diagnostics its verdict needs
  (the s.d. of U, the Eq. 28 gap, the grid edge); :func:`mu_within_range` is the grid's filter.
* :class:`DataEnergy` — U of the data's own vertex configurations under a potential, and
  whether all are finite (below :data:`forcespace.potential.ENERGY_FINITE`): criterion (p2) of
  the paper's route and (iii) of the controlled one.
* :class:`ControlledFit` and :class:`ControlledPrediction` — the controlled route
  (:mod:`forcespace.controlled`): per point the inversion and Π_obs; per study the μ of every
  fitted point at the leave-one-out pressure, with criteria (i)–(iii).
* :class:`NullModel` — the ideal gas at the leave-one-out vertex density.
* :class:`PointTheory` — the pipeline's theory at one point: the paper's route on the
  configured grid with its verdict (:func:`forcespace.verdict.paper_verdict`), the spinodal
  diagnosis it quotes and, when asked, the controlled route's per-point fit.
"""

from .controlled import ControlledFit, ControlledPrediction, NullModel
from .paper import DataEnergy, PaperRoute, mu_within_range
from .point import METHOD_AT_POINT, PointTheory

__all__ = [
    "mu_within_range",
    "PaperRoute",
    "DataEnergy",
    "ControlledFit",
    "ControlledPrediction",
    "NullModel",
    "PointTheory",
    "METHOD_AT_POINT",
]
