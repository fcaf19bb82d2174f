"""The steady state of one stress-controlled run from its time series: η, μ with
Flyvbjerg–Petersen errors (:func:`forcespace.averages.ratio_block_average`) and the jammed flag.

Units: stresses σ in σ0 = F0/(6πa²); viscosities η relative to the solvent η0; shear rates
γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P dimensionless; φ area fractions (docs/rheology.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..averages import ratio_block_average
from ..errors import ParameterError


@dataclass(frozen=True)
class SteadyState:
    """Steady-state averages of one stress-controlled run (see :func:`steady_state`).

    ``eta`` (η0) and ``eta_err``, ``mu`` (σ_xy/P) and ``mu_err``, ``shear_rate`` (γ̇0),
    ``pressure`` (σ0), ``strain_window`` (start, end), ``n_blocks`` (the intervals the
    error's blocking started from; 0 without an error), ``jammed`` (no flowing steady
    state: the mean γ̇ ≤ 0 over the window, or the run said so) and ``reason`` (why, or "").
    """

    eta: float
    eta_err: float
    mu: float
    mu_err: float
    shear_rate: float
    pressure: float
    strain_window: tuple
    n_blocks: int
    jammed: bool
    reason: str = ""


def steady_state(
    columns: dict, sigma: float, *, transient: float, min_blocks: int = 8, jammed: bool | None = None
) -> SteadyState:
    """Steady-state η and μ of a stress-controlled run from its time series — the study's one
    estimator (the simulator's summary uses the same, :func:`forcespace.averages.ratio_block_average`).

    ``columns``: ``strain`` (1), ``sigma_xy`` (or ``shear_stress``) and ``particle_pressure`` (σ0, positive in
    compression), and ``time`` (6πη0a²/F0) or ``shear_rate`` (γ̇0); ``sigma`` the imposed σ_xy (σ0).
    Rows with strain ≥ ``transient`` form the window. η = σ·Δt/Δγ over the window (= σ/⟨γ̇⟩ in
    time, exact for any sampling of the cumulative strain and time, so a thinned series gives the
    full series' value) when ``time`` is present, else σ/⟨γ̇⟩ of the rows;
    μ = ⟨σ_xy⟩/⟨P⟩ (rows). Errors: Flyvbjerg–Petersen blocking of the ratio of sums over the
    window's intervals (η) or rows (μ), the largest standard error over block sizes that leave
    ≥ ``min_blocks`` blocks (NaN with fewer). ``jammed`` forces the flag (e.g. from the simulator);
    otherwise a window with Δγ ≤ 0 or mean γ̇ ≤ 0 is jammed (η = ∞, γ̇ = 0).
    Raises ``ValueError`` if the run never reached ``transient``.
    """
    strain = np.asarray(columns["strain"], dtype=float)
    key = "sigma_xy" if "sigma_xy" in columns else "shear_stress"
    if key not in columns or "particle_pressure" not in columns:
        raise ParameterError(
            "steady_state needs columns strain, sigma_xy (or shear_stress), particle_pressure and time or shear_rate"
        )
    sxy = np.asarray(columns[key], dtype=float)
    p = np.asarray(columns["particle_pressure"], dtype=float)
    t = np.asarray(columns["time"], dtype=float) if "time" in columns else None
    gd = np.asarray(columns["shear_rate"], dtype=float) if "shear_rate" in columns else None
    if t is None and gd is None:
        raise ParameterError("steady_state needs a time or a shear_rate column")
    w = strain >= transient
    if w.sum() < 2:
        raise ParameterError(
            f"the run never passed the transient strain {transient} (max strain {strain.max() if strain.size else 'n/a'})"
        )
    idx = np.flatnonzero(w)
    window = (float(strain[idx[0]]), float(strain[idx[-1]]))
    sigma = float(sigma)
    if t is not None:  # η = σ Σdt / Σdγ over the window's intervals; γ̇ = Σdγ/Σdt
        dg, dt = np.diff(strain[idx]), np.diff(t[idx])
        inv, inv_err = ratio_block_average(dt, dg, min_blocks)  # 1/γ̇ = Δt/Δγ
        g_all = float(np.sum(dg) / np.sum(dt)) if np.sum(dt) > 0 else float("nan")
        eta, eta_err = sigma * inv, abs(sigma) * inv_err
        n_int = dg.size
    else:
        g_all = float(np.mean(gd[idx]))
        eta, eta_err = ratio_block_average(np.full(idx.size, sigma), gd[idx], min_blocks)
        n_int = idx.size
    mu, mu_err = ratio_block_average(sxy[idx], p[idx], min_blocks)
    p_all = float(np.mean(p[idx]))
    n_blk = n_int if n_int >= min_blocks else 0
    is_jammed = bool(jammed) if jammed is not None else not (np.isfinite(g_all) and g_all > 0)
    if is_jammed:
        return SteadyState(
            float("inf"),
            float("nan"),
            mu,
            mu_err,
            0.0,
            p_all,
            window,
            n_blk,
            True,
            "reported jammed by the run" if jammed else "mean shear rate ≤ 0 over the window",
        )
    return SteadyState(float(eta), float(eta_err), mu, mu_err, float(g_all), p_all, window, n_blk, False)
