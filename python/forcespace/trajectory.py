"""A simulation's output as objects: the time-series columns and their units, the steady-state
summary, the checkpoint state and :class:`SimulationResult` (what :func:`forcespace.simulate`
returns and :func:`forcespace.store.read_simulation` reads back).

Units (docs/conventions.md): lengths in ``a``, time in ``6πη0a²/F0``, rates in ``F0/(6πη0a²)``,
stresses in ``σ0`` (tension-positive: ``shear_stress`` = σ_xy, ``particle_pressure`` =
−(σ_xx + σ_yy)/2 > 0), viscosities in ``η0``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .averages import block_average, ratio_block_average

__all__ = [
    "TIMESERIES_UNITS",
    "SUMMARY_KEYS",
    "TIMING_PARTS",
    "SimulationResult",
    "steady_state_summary",
    "default_transient",
]

#: Units of every time-series column.
TIMESERIES_UNITS = {
    "strain": "1",
    "time": "6*pi*eta0*a^2/F0",
    "shear_rate": "F0/(6*pi*eta0*a^2)",
    "viscosity": "eta0",
    "viscosity_hydro": "eta0",
    "viscosity_contact": "eta0",
    "viscosity_repulsion": "eta0",
    "viscosity_dashpot": "eta0",
    "sigma_xx": "sigma0",
    "shear_stress": "sigma0",
    "sigma_yy": "sigma0",
    "particle_pressure": "sigma0",
    "mu": "1",
    "N1": "sigma0",
    "contact_number": "1",
    "frictional_fraction": "1",
    "max_overlap": "1",
    "min_gap": "1",
    "dt": "6*pi*eta0*a^2/F0",
    "kn": "F0/a",
    "solve_residual": "1",
    "stress_error": "1",
    "coulomb_ratio": "1",
    # under a shear protocol (forcespace.protocols)
    "protocol_strain": "1",
    "imposed_stress": "sigma0",
    "imposed_shear_rate": "F0/(6*pi*eta0*a^2)",
    "cycle": "1",
}

#: Quantities averaged in the steady-state summary.
SUMMARY_KEYS = (
    "viscosity",
    "viscosity_hydro",
    "viscosity_contact",
    "viscosity_repulsion",
    "viscosity_dashpot",
    "shear_rate",
    "mu",
    "particle_pressure",
    "N1",
    "contact_number",
    "frictional_fraction",
)

#: Parts of a step timed by the engine (``SimulationResult.meta["timings_s"]``, wall seconds of
#: this call's process): pair search + symbolic analysis, assembly of forces and blocks, numeric
#: factorization, the three back-solves, the rest (residual check, stresses, γ̇).
TIMING_PARTS = ("search_symbolic", "assembly", "factorization", "solves", "rest")


@dataclass
class SimulationResult:
    """What :func:`forcespace.simulate` returns.

    ``timeseries``: dict column → 1D array (one row every ``record_every`` strain; columns and
    units in :data:`TIMESERIES_UNITS`). ``summary``: steady-state means and errors
    (``<key>`` and ``<key>_err`` for :data:`SUMMARY_KEYS`), ``transient`` (strain discarded),
    ``n_rows``. ``snapshots``: :class:`forcespace.Snapshot` list at the requested strains.
    ``outcome``: ``"finished"``, ``"jammed"`` (γ̇ ≈ 0 under the imposed stress: shear jammed),
    ``"stalled"`` (γ̇ below ``min_shear_rate`` for ``jam_steps`` steps: a crawl near jamming),
    ``"wall_limit"`` (``max_wall_s`` reached; resumable) or ``"interrupted"`` (Ctrl-C; everything
    computed so far is kept). ``checkpoint``: the state
    to resume from. ``params``: the parameters recorded with the run (``phi``, ``stress`` in σ0,
    ``n``, ``strain``, ``seed`` and the engine's options; the ``params`` attribute of the results
    file). ``steps_per_second``, ``wall_time`` (s). ``meta``: ``timings_s`` (wall seconds
    by :data:`TIMING_PARTS`), ``symbolic_analyses`` (pattern rebuilds) and ``solve_counts`` (the linear
    solves: ``solves``, ``factorizations``, ``pcg_solves``, ``pcg_iterations``, ``pcg_failures``,
    ``pcg_seconds``; conjugate gradients of a reused factorization, ``factor_reuse_tol``). ``protocol``: under a
    shear protocol (:mod:`forcespace.protocols`) its ``description`` and its own results
    (moduli, reversal transients or ramp steps); empty for the default steady shear.
    """

    timeseries: dict
    summary: dict
    snapshots: list
    outcome: str
    checkpoint: dict
    params: dict
    steps_per_second: float = float("nan")
    wall_time: float = 0.0
    meta: dict = field(default_factory=dict)
    protocol: dict = field(default_factory=dict)


def default_transient(strain: float, start: float = 0.0) -> float:
    """The strain excluded from the summary when none is given: the first third of the run, from
    its ``start`` to its end ``strain`` (``start + (strain - start) / 3``: 0.1 for a run to 0.3
    from a packing; a continuation from strain 12 for 0.05 excludes up to 12.017, counted from
    its own start)."""
    return start + (strain - start) / 3.0


def steady_state_summary(timeseries: dict, transient: float) -> dict:
    """Means ± block-averaging errors (:func:`forcespace.averages.block_average`) of
    :data:`SUMMARY_KEYS` in ``timeseries`` (dict column → 1D array, one row per record, with
    a ``strain`` column; units of :data:`TIMESERIES_UNITS`, which the means keep) over rows
    with strain ≥ ``transient`` (NaN for a column the series
    lacks) — except, for a steady
    stress-controlled run (a series with ``time`` and no ``protocol_strain``), η, γ̇ and μ, which
    are the study's one estimator (:func:`forcespace.rheology.steady_state`, issue 21):
    η = ⟨σ_xy⟩ Δt/Δγ over the window (σ/⟨γ̇⟩ in time, exact from the cumulative strain and time,
    not the row mean of the instantaneous σ/γ̇, which samples 1/γ̇ and is noisy near jamming),
    γ̇ = Δγ/Δt, μ = Σσ_xy/ΣP, errors by Flyvbjerg–Petersen blocking of the ratios
    (:func:`forcespace.averages.ratio_block_average`). η is ∞ (error NaN) when the window did
    not flow (Δγ ≤ 0). The viscosity's parts (``viscosity_hydro`` …) stay row means of the
    instantaneous parts: their sum is the row mean of σ/γ̇, an estimate of the same η."""
    s = np.asarray(timeseries.get("strain", []))
    keep = s >= transient
    out = {"transient": float(transient), "n_rows": int(keep.sum())}
    for k in SUMMARY_KEYS:
        ok = keep.any() and k in timeseries
        m, e = block_average(np.asarray(timeseries[k])[keep]) if ok else (float("nan"), float("nan"))
        out[k] = m
        out[k + "_err"] = e
    need = ("time", "shear_stress", "particle_pressure")
    steady = all(k in timeseries for k in need) and "protocol_strain" not in timeseries
    if steady and keep.sum() >= 2:
        idx = np.flatnonzero(keep)
        dg = np.diff(s[idx])
        dt = np.diff(np.asarray(timeseries["time"], dtype=float)[idx])
        sxy = np.asarray(timeseries["shear_stress"], dtype=float)[idx]
        sig = float(np.mean(sxy))
        if np.sum(dg) > 0 and np.sum(dt) > 0:
            inv, inv_err = ratio_block_average(dt, dg)
            out["viscosity"], out["viscosity_err"] = sig * inv, abs(sig) * inv_err
            rate, rate_err = ratio_block_average(dg, dt)
            out["shear_rate"], out["shear_rate_err"] = rate, rate_err
        else:
            out["viscosity"], out["viscosity_err"] = float("inf"), float("nan")
            out["shear_rate"] = float(np.sum(dg) / np.sum(dt)) if np.sum(dt) > 0 else float("nan")
        p = np.asarray(timeseries["particle_pressure"], dtype=float)[idx]
        out["mu"], out["mu_err"] = ratio_block_average(sxy, p)
    return out
