"""The theory's verdict per point (issue 22, item 4): the paper's route with the criteria it must
pass, the controlled route's μ or why it is undefined, the null model and the spinodal
diagnosis, gathered into one :class:`PointVerdict` per point and one line for the study.

Units: μ dimensionless, ρ in <|f|>⁻², B in <|f|>² (heights in mean edge forces), energies in
k_B T. Pure analysis (no file I/O): the pipeline's theory stage calls :func:`paper_verdict` per
point and its study stage (:mod:`forcespace.pipeline.study`) :func:`study_verdict`; the records
are :mod:`forcespace.store.verdict` and ``<point>/theory``.

**The paper's route** (uncontrolled: docs/theory-validation.md) gives a number only when
(p1) F(μ) has its lowest value inside its μ grid (an interior minimum), (p2) the data's own
vertex configurations have finite energy under the potential (U below
:data:`forcespace.potential.ENERGY_FINITE`, re-exported here: no pair inside the hard core),
and (p3) Eq. 28 is an average, not its single lowest sample: at every μ of the grid at least :data:`MIN_EFFECTIVE` configurations contribute: ``n_eff = exp(gap)`` with the stage's
``gap = |ε − (min U + ln N_MC)| = ln Σ_n e^{−(U_n − min U)}`` (``n_eff`` = 1 when one
configuration carries the whole average, N_MC when all weigh alike). A failed (p1) quotes the
spinodal diagnosis (:mod:`forcespace.spinodal`): at the route's own gas (N_v, box) and at the
data's density.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .potential import ENERGY_FINITE
from .spinodal import Spinodal, range_reason

__all__ = ["MIN_EFFECTIVE", "ENERGY_FINITE", "paper_verdict", "PointVerdict", "study_verdict", "summary_line"]

#: (p3): the fewest uniform configurations Eq. 28's average may rest on.
MIN_EFFECTIVE = 10.0


def paper_verdict(summary: dict, mu_grid=None, areas=None, *, n_vertices: int | None = None, spinodal=None) -> dict:
    """The paper route's verdict at one point from the theory stage's ``summary`` (keys
    ``free_energy_route``, ``mu_F_min``, ``mu_F_at_grid_edge``, ``data_energy_max``, ``eq28_gap``
    (per μ), ``n_mc``), its ``mu_grid`` [1] and box ``areas`` [<|f|>²] and ``n_vertices`` (the
    route's gas) and the point's ``spinodal`` (a :class:`~forcespace.spinodal.Spinodal`, or
    None: no spinodal record, and (p1)'s reason then omits it).

    Returns ``{"mu": μ or None, "failed": [criterion with why, ...], "verdict": one line}``:
    ``"μ = 0.452 (uncontrolled; passes p1–p3)"`` or ``"undefined: (p1) …; (p2) …"``."""
    failed = []
    route = summary.get("free_energy_route", "not run")
    if route != "done":
        failed.append(f"(p0) no free energy: {route}")
    else:
        if bool(summary.get("mu_F_at_grid_edge")):
            why = "(p1) F(μ) has no minimum inside its μ grid"
            if mu_grid is not None and len(mu_grid):
                why += f" [{mu_grid[0]:.2f}, {mu_grid[-1]:.2f}] (lowest at its edge)"
            parts = [why]
            if spinodal is not None and areas is not None and n_vertices:
                parts.append(range_reason(spinodal.B, n_vertices, areas))
            if spinodal is not None:
                parts.append("at the data's ρ_v " + spinodal.reason())
            failed.append("; ".join(parts))
        u = summary.get("data_energy_max", float("nan"))
        if not (np.isfinite(u) and u < ENERGY_FINITE):
            failed.append(f"(p2) the data's configurations have U up to {u:.2g} k_BT (a pair inside the hard core)")
        gap = np.asarray(summary.get("eq28_gap", []), dtype=float)
        if gap.size:
            n_eff = np.exp(gap)
            k = int(np.argmin(n_eff))
            if n_eff[k] < MIN_EFFECTIVE:
                at = f" at μ = {mu_grid[k]:.2f}" if mu_grid is not None and len(mu_grid) == gap.size else ""
                n_mc = summary.get("n_mc")
                of = f" of {int(n_mc)}" if n_mc else ""
                failed.append(f"(p3) Eq. 28 rests on {n_eff[k]:.3g}{of} configurations{at} (needs ≥ {MIN_EFFECTIVE:g})")
    mu = summary.get("mu_F_min")
    if failed:
        return {"mu": None, "failed": failed, "verdict": "undefined: " + "; ".join(failed)}
    return {"mu": float(mu), "failed": [], "verdict": f"μ = {float(mu):.3f} (uncontrolled; passes p1–p3)"}


@dataclass
class PointVerdict:
    """One point's verdict: ``phi``, ``sigma`` [σ0], ``mu_sim`` (± ``mu_sim_err``, the
    simulation's steady state), ``mu_tiling`` (± ``mu_tiling_err``, the mean over the point's
    tilings) [1], ``rho_v`` [<|f|>⁻²], ``n_vertices``,
    ``sigma_F`` [<|f|>]; ``rho_star``, ``mu_null``, ``mu_null_err`` (the leave-one-out null
    model); ``mu_paper`` (the paper route's F-minimum, whatever its verdict), ``paper`` (its
    one-line verdict), ``paper_defined``; ``mu_controlled`` (± ``mu_controlled_err``, None when
    undefined), ``controlled`` (its one-line verdict); ``spinodal`` (:class:`Spinodal` or None);
    ``extra``: free-form further entries (empty by default; not written to ``/verdict/``)."""

    phi: float
    sigma: float
    mu_sim: float = float("nan")
    mu_sim_err: float = float("nan")
    mu_tiling: float = float("nan")
    mu_tiling_err: float = float("nan")
    rho_v: float = float("nan")
    n_vertices: float = float("nan")
    sigma_F: float = float("nan")
    rho_star: float = float("nan")
    mu_null: float = float("nan")
    mu_null_err: float = float("nan")
    mu_paper: float = float("nan")
    paper: str = "not run"
    paper_defined: bool = False
    mu_controlled: float | None = None
    mu_controlled_err: float | None = None
    controlled: str = "not run"
    spinodal: Spinodal | None = None
    extra: dict = field(default_factory=dict)


def study_verdict(points: list[PointVerdict], predictions: dict | None = None) -> list[PointVerdict]:
    """Fill in the study-level parts: the leave-one-out null model over ``points``
    (:func:`forcespace.controlled.null_model`) and, from ``predictions`` (point index →
    :func:`forcespace.controlled.predict_point`'s result), the controlled μ or "undefined: "
    with its failed criteria. Points are modified in place and returned."""
    from .controlled import null_model

    if points:
        null = null_model([p.rho_v for p in points], [p.n_vertices for p in points], [p.sigma_F for p in points])
        for k, p in enumerate(points):
            p.rho_star = float(null["rho_star"][k])
            p.mu_null = float(null["mu_null"][k])
            p.mu_null_err = float(null["mu_null_err"][k])
    for k, pred in (predictions or {}).items():
        p = points[k]
        if pred.get("mu") is not None:
            p.mu_controlled, p.mu_controlled_err = float(pred["mu"]), pred.get("mu_err")
            p.controlled = f"μ = {p.mu_controlled:.3f} (controlled; passes (i)–(iii))"
        else:
            p.mu_controlled = None
            p.controlled = "undefined: " + "; ".join(pred.get("failed", ["no prediction"]))
    return points


def summary_line(points: list[PointVerdict]) -> str:
    """One line for the study: at how many points each route gives a μ and, where none does,
    why (e.g. "theory gives no μ at any point: past its spinodal at 7 of 8 (ρ_v·B 2.2–10);
    controlled route off ([theory] controlled = false)")."""
    n = len(points)
    if not n:
        return "no point has a theory record"
    ctrl = [p for p in points if p.mu_controlled is not None]
    past = [p for p in points if p.spinodal is not None and p.spinodal.past]
    parts = []
    if ctrl:
        parts.append(f"controlled μ at {len(ctrl)} of {n} points")
    else:
        lead = "theory gives no μ at any point"
        if past:
            x = [p.spinodal.rho_v_B for p in past]
            span = f"{min(x):.2g}" if f"{min(x):.2g}" == f"{max(x):.2g}" else f"{min(x):.2g}–{max(x):.2g}"
            lead += f": past its spinodal at {len(past)} of {n} (ρ_v·B {span})"
        parts.append(lead)
        if all(p.controlled.startswith("off") for p in points):
            parts.append("controlled route off ([theory] controlled = false)")
        else:
            parts.append("controlled route undefined at every point")
    n_paper = sum(p.paper_defined for p in points)
    parts.append(f"paper's route (uncontrolled) passes its criteria at {n_paper} of {n}")
    return "; ".join(parts)
