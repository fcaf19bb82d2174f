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

import h5py
import numpy as np

from .. import io
from ..freeenergy import TheoryResult

__all__ = ["write_theory", "read_theory", "read_mu_theory", "write_free_energy", "write_controlled", "read_controlled"]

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
