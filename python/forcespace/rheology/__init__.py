"""Rheology: Eq. 1, flow curves, the DST locus, shear jamming, Wyart–Cates and μ(I_v).

Units: stresses σ (shear stress σ_xy) in σ0 = F0/(6πa²); viscosities η relative to the solvent
η0 (η_r = σ_xy/(η0 γ̇)); shear rates γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P (the stress
anisotropy, dimensionless). Packing fractions φ are area fractions. See docs/rheology.md and
``spec/force-space.md`` §6.

Modules (one concept each; every name is importable from ``forcespace.rheology``)
------------------------------------------------------------------------------------
* :mod:`~forcespace.rheology.eq1` — **Eq. 1 of the supplement**, the viscosity from the
  stress anisotropy, η = K μ (μ − μ_c)⁻²: :func:`viscosity_from_mu`, :func:`fit_viscosity_from_mu`
  → :class:`ViscosityFromMuFit` (μ_c = the lowest observed μ by default, K fitted with its error;
  Fig. 1; formerly ``eq1_viscosity``, ``fit_eq1``, ``Eq1Fit``: deprecated aliases for one
  release).
* :mod:`~forcespace.rheology.theory` — :func:`theory_flow` (Eq. 1 driven by a theory μ(φ, σ)
  with μ_c = μ(φ = 0.80, σ = 100σ0); Fig. 13).
* :mod:`~forcespace.rheology.flow` — **flow curves and the DST locus**: :func:`log_slope`
  (d ln η/d ln σ by a documented interpolation), :func:`dst_crossings` (where d ln η/d ln σ = 1,
  i.e. dγ̇/dσ = 0), :func:`shear_jamming_stress`, :func:`phase_diagram_from_curves` (DST locus,
  shear-jamming boundary, φ_DST).
* :mod:`~forcespace.rheology.wyart_cates` — :class:`WyartCates` (f(σ), φ_J(σ), η(φ, σ), the
  closed-form DST line φ_DST(σ) = φ_J²/(φ_J + α σ|dφ_J/dσ|), its minimum, shear jamming
  σ_SJ(φ) = σ* ln[(φ0 − φμ)/(φ − φμ)]) and :func:`fit_wyart_cates` (φ0, φμ, σ*, A with errors).
* :mod:`~forcespace.rheology.divergence` — φ_J(σ) from η_r^(−1/2) linear in φ at each stress
  (:func:`divergence_fit`, :func:`divergence_by_stress`, :func:`jamming_fractions`: φ_J^μ and
  φ_J^0 of the phase diagram where Wyart–Cates is not drawn).
* :mod:`~forcespace.rheology.bgp` — **Boyer–Guazzelli–Pouliquen** μ(I_v) rheology:
  :class:`BoyerGuazzelliPouliquen`.
* :mod:`~forcespace.rheology.steady` — **steady state** of a stress-controlled run (η, μ with
  block errors, jammed flag): :func:`steady_state`.
* :mod:`~forcespace.rheology.study` — the **study-level analysis** of a (φ, σ) grid: the flow
  table, the fits, the phase diagrams and the theory's flow curves in one
  :class:`StudyRheology` (the pipeline's last stage reads its inputs and writes it through
  :mod:`forcespace.store.rheology`).

The DST interpolation (the documented choice) is described in :mod:`forcespace.rheology.flow`.
"""

from __future__ import annotations

from ..deprecation import moved
from .bgp import BoyerGuazzelliPouliquen
from .divergence import DivergenceFit, divergence_by_stress, divergence_fit, jamming_fractions
from .eq1 import ViscosityFromMuFit, fit_viscosity_from_mu, viscosity_from_mu
from .flow import (
    DSTCrossings,
    PhaseDiagram,
    dst_crossings,
    log_slope,
    phase_diagram_from_curves,
    shear_jamming_stress,
    shear_rate,
)
from .steady import SteadyState, steady_state
from .study import FLOW_UNITS, StudyRheology, analyse_study, flow_row
from .theory import MU_C_PHI, MU_C_SIGMA, TheoryFlow, theory_flow
from .wyart_cates import WyartCates, WyartCatesFit, fit_wyart_cates

__all__ = [
    "DivergenceFit",
    "divergence_fit",
    "divergence_by_stress",
    "jamming_fractions",
    "viscosity_from_mu",
    "ViscosityFromMuFit",
    "fit_viscosity_from_mu",
    "TheoryFlow",
    "theory_flow",
    "shear_rate",
    "log_slope",
    "DSTCrossings",
    "dst_crossings",
    "shear_jamming_stress",
    "PhaseDiagram",
    "phase_diagram_from_curves",
    "WyartCates",
    "WyartCatesFit",
    "fit_wyart_cates",
    "BoyerGuazzelliPouliquen",
    "MU_C_PHI",
    "MU_C_SIGMA",
    "SteadyState",
    "steady_state",
    "StudyRheology",
    "analyse_study",
    "flow_row",
    "FLOW_UNITS",
]

# Deprecated (one release): the names that were only the equation number (not in ``__all__``).
from .eq1 import eq1_viscosity, fit_eq1  # noqa: E402, F401

__getattr__ = moved(__name__, {"Eq1Fit": f"{__name__}:ViscosityFromMuFit"})
