"""``<point>/theory/``: the theory's μ at a point and the free energy it comes from
(docs/results-file.md, "theory/"): datasets ``mu_grid`` [1], ``epsilon``, ``epsilon_err``
(Eq. 28) and ``free_energy`` [kT], ``convergence_n_mc`` [1] and ``convergence_epsilon`` [kT]
(Fig. 15b) — where computed — and the summary as attributes (``mu_theory``, ``mu_theory_err``,
``method``, …). Read back as a :class:`forcespace.freeenergy.TheoryResult`.

``<point>/theory/controlled`` (optional, ``[theory] controlled``): the controlled route's
per-point fit (:func:`forcespace.controlled.fit_point`): dataset ``coef`` [kT] (the polar
basis's coefficients), attributes ``wall``, ``sigma_F`` [<|f|>], ``mu_obs``, ``n_vertices``,
``chi2_ii`` [1], ``data_energy_nb`` [kT] (per tiling), ``pressure_obs`` (JSON: ``pressure``,
``pressure_err``, ``ideal`` [kT/<|f|>^2], ``dUdA``, ``n``), ``imc_history`` (JSON),
``imc_seconds``, ``mc_energy`` [kT].
"""

from __future__ import annotations

from dataclasses import dataclass

import h5py
import numpy as np

from .. import io
from ..freeenergy import TheoryResult
from ..potential import STEEPNESS, PairPotential
from ..spinodal import Spinodal
from ..verdict import PointVerdict
from .fit import read_fit_summary
from .montecarlo import read_npt
from .potential import read_potential, read_spinodal
from .tiling import read_tilings

__all__ = [
    "write_theory",
    "read_theory",
    "read_mu_theory",
    "write_free_energy",
    "write_controlled",
    "read_controlled",
    "TheoryInputs",
    "read_theory_inputs",
    "write_theory_verdicts",
]

_ARRAYS = (("mu_grid", "1"), ("epsilon", "kT"), ("epsilon_err", "kT"), ("free_energy", "kT"))


def write_theory(stage: h5py.Group, theory: TheoryResult) -> None:
    """Write a :class:`~forcespace.freeenergy.TheoryResult` into the ``theory/`` stage group."""
    for name, units in _ARRAYS:
        value = getattr(theory, name)
        if value is not None:
            io.write_array(stage, name, np.asarray(value), units)
    if theory.convergence is not None:
        ch, conv = theory.convergence
        io.write_array(stage, "convergence_n_mc", np.asarray(ch, dtype=float), "1")
        io.write_array(stage, "convergence_epsilon", np.asarray(conv), "kT")
    io.write_attrs(stage, theory.summary)


def read_theory(stage: h5py.Group) -> TheoryResult:
    """The record :func:`write_theory` wrote in ``stage`` (the point's ``theory/`` group), as a
    :class:`~forcespace.freeenergy.TheoryResult` (arrays absent from the record are None)."""
    arrays = {name: io.read_array(stage, name)[0] if name in stage else None for name, _ in _ARRAYS}
    conv = None
    if "convergence_n_mc" in stage:
        conv = (io.read_array(stage, "convergence_n_mc")[0], io.read_array(stage, "convergence_epsilon")[0])
    return TheoryResult(summary=io.read_attrs(stage), convergence=conv, **arrays)


def read_mu_theory(point: h5py.Group) -> float | None:
    """``mu_theory`` of a point group (None when the point has no finite one)."""
    if "theory" not in point:
        return None
    v = io.read_attr(point["theory"], "mu_theory")
    if v is None:
        return None
    v = float(v)
    return v if np.isfinite(v) else None


def write_free_energy(stage: h5py.Group, mus, F, result, n_vertices: int, pressure: float) -> None:
    """F(μ) on a grid (``mus`` [1] and ``F`` [kT], same length) and the minimum of
    :func:`forcespace.freeenergy.mu_from_free_energy` (``result``: its
    :class:`~forcespace.freeenergy.FreeEnergyMinimum`, or the dict of the old ``mu_theory``) with ``n_vertices`` and ``pressure``
    as a theory record in ``stage``, the point's ``theory/`` group (the former
    ``forcespace.freeenergy.write_theory``; same layout as :func:`write_theory`)."""
    write_theory(
        stage,
        TheoryResult(
            summary=dict(_as_dict(result), n_vertices=int(n_vertices), pressure=float(pressure)),
            mu_grid=np.asarray(mus),
            free_energy=np.asarray(F),
        ),
    )


def _as_dict(result) -> dict:
    return result.as_dict() if hasattr(result, "as_dict") else dict(result)


def write_controlled(stage: h5py.Group, fit: dict) -> None:
    """The controlled route's per-point ``fit`` (a :func:`forcespace.controlled.fit_point`
    result) as ``theory/controlled`` under ``stage``, the point's ``theory/`` group (replacing
    it); ``coef`` [kT], the final configuration ``s_last`` is not kept."""
    if "controlled" in stage:
        del stage["controlled"]
    g = stage.create_group("controlled")
    io.write_array(g, "coef", np.asarray(fit["coef"], dtype=float), "kT")
    io.write_attrs(g, {k: v for k, v in fit.items() if k not in ("coef", "s_last")})


def read_controlled(stage: h5py.Group) -> dict | None:
    """The fit :func:`write_controlled` wrote under ``stage`` (the point's ``theory/`` group;
    ``coef`` [kT] as a list), or None without one."""
    if "controlled" not in stage:
        return None
    g = stage["controlled"]
    out = io.read_attrs(g)
    out["coef"] = io.read_array(g, "coef")[0].tolist()
    return out


@dataclass(frozen=True)
class TheoryInputs:
    """What the theory at a point reads from the point's records (:func:`read_theory_inputs`;
    the arguments of :meth:`forcespace.theory.PointTheory.compute`).

    ``potential``: the point's V2 (:class:`~forcespace.potential.PairPotential`, k_BT, heights
    in ⟨|f|⟩); ``tilings``: its tilings (list of :class:`~forcespace.tiling.Tiling`), or None
    when they cannot be read, ``why`` then saying why (else None); ``npt``: the NPT run's summary
    (``montecarlo/`` attributes); ``sigma_box``: the Monte Carlo box's σ = Γyy [height units]
    the NPT run used; ``spinodal``: ``potential/spinodal`` (None: not recorded); ``xi``: ξ of the
    g2 peak fit [height units] where read, else 0."""

    potential: PairPotential
    tilings: list | None
    why: str | None
    npt: dict
    sigma_box: float
    spinodal: Spinodal | None
    xi: float


def read_theory_inputs(
    point: h5py.Group, *, steepness: float = STEEPNESS, default_sigma_box: float, with_xi: bool = False
) -> TheoryInputs:
    """The inputs of the theory at one point (the pipeline's theory stage) from the open point
    group ``point``: the ``montecarlo/`` summary, the tilings (a ``KeyError`` or ``ValueError``
    reading them is kept as ``why``, not raised), ξ from the ``fit/`` summary, the spinodal
    record and the potential.

    Parameters
    ----------
    point : h5py.Group
        The point group (its ``montecarlo/`` and ``potential/`` records must exist).
    steepness : float
        The Fermi cut-off's steepness [1/⟨|f|⟩] for a potential record that has none (files
        written before it was stored; the pipeline passes ``[potential] fermi_steepness``).
    default_sigma_box : float
        σ of the Monte Carlo box [height units] where the NPT record has no ``sigma_box``
        (runs before it was recorded; the pipeline passes ``[montecarlo] sigma_box``).
    with_xi : bool
        Read ξ (the controlled route's criterion (ii) starts at 2ξ, Eq. 20) from the ``fit/``
        summary where the point has one; otherwise, and without a fit, ξ = 0.

    Returns
    -------
    TheoryInputs
    """
    _, npt = read_npt(io.stage_group(point, "montecarlo"))
    try:
        tilings, why = read_tilings(io.stage_group(point, "tiling")), None
    except (KeyError, ValueError) as e:
        tilings, why = None, str(e)
    xi = 0.0
    if with_xi and "fit" in point:
        xi = float(read_fit_summary(point["fit"]).get("xi", 0.0))
    stage = io.stage_group(point, "potential")
    spinodal = read_spinodal(stage)
    sigma_box = float(npt.get("sigma_box", default_sigma_box))
    return TheoryInputs(read_potential(stage, steepness=steepness), tilings, why, npt, sigma_box, spinodal, xi)


def write_theory_verdicts(f: h5py.File, points: list[PointVerdict]) -> None:
    """The study stage's verdict of each point of ``points`` (a list of
    :class:`~forcespace.verdict.PointVerdict`) into that point's ``theory/`` group of the open
    study file ``f``: attributes ``mu_null``,
    ``mu_null_err`` [1], ``rho_star_loo`` [<|f|>^-2] (the leave-one-out null model) and
    ``controlled_verdict``; where the controlled μ is defined also ``mu_theory``,
    ``mu_theory_err`` [1] (NaN: no error) and ``method`` (that μ then drives Eq. 1)."""
    for p in points:
        th = io.stage_group(io.point_group(f, p.phi, p.sigma), "theory")
        io.write_attrs(
            th,
            {
                "mu_null": p.mu_null,
                "mu_null_err": p.mu_null_err,
                "rho_star_loo": p.rho_star,
                "controlled_verdict": p.controlled,
            },
        )
        if p.mu_controlled is None:
            continue
        err = p.mu_controlled_err
        io.write_attrs(
            th,
            {
                "mu_theory": p.mu_controlled,
                "mu_theory_err": float("nan") if err is None else float(err),
                "method": "controlled route at the leave-one-out pressure (study stage): " + p.controlled,
            },
        )
