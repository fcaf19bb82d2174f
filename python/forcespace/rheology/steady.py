"""The steady state of one stress-controlled run from its time series: η, μ with block errors
(:func:`forcespace.averages.block_ranges`) and the jammed flag.

Units: stresses σ in σ0 = F0/(6πa²); viscosities η relative to the solvent η0; shear rates
γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P dimensionless; φ area fractions (docs/rheology.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..averages import block_ranges
from ..errors import ParameterError


@dataclass(frozen=True)
class SteadyState:
    """Steady-state averages of one stress-controlled run (see :func:`steady_state`).

    ``eta`` (η0) and ``eta_err``, ``mu`` (σ_xy/P) and ``mu_err``, ``shear_rate`` (γ̇0),
    ``pressure`` (σ0), ``strain_window`` (start, end), ``n_blocks``, ``jammed`` (no flowing steady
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
    columns: dict, sigma: float, *, transient: float, n_blocks: int = 5, jammed: bool | None = None
) -> SteadyState:
    """Steady-state η and μ of a stress-controlled run from its time series.

    ``columns``: ``strain`` (1), ``sigma_xy`` (or ``shear_stress``) and ``particle_pressure`` (σ0, positive in
    compression), and ``time`` (6πη0a²/F0) or ``shear_rate`` (γ̇0); ``sigma`` the imposed σ_xy (σ0).
    Rows with strain ≥ ``transient`` form the window. η = σ·Δt/Δγ over the window (= σ/⟨γ̇⟩ in
    time, exact for any sampling) when ``time`` is present, else σ/⟨γ̇⟩ of the rows;
    μ = ⟨σ_xy⟩/⟨P⟩. Errors: standard error over ``n_blocks`` consecutive blocks of the window
    (NaN with fewer than 2 blocks). ``jammed`` forces the flag (e.g. from the simulator);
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

    def block_stats(sel):
        if t is not None:
            dg = strain[sel[-1]] - strain[sel[0]]
            dt = t[sel[-1]] - t[sel[0]]
            g = dg / dt if dt > 0 else float("nan")
        else:
            g = float(np.mean(gd[sel]))
        return g, float(np.mean(sxy[sel])), float(np.mean(p[sel]))

    g_all, s_all, p_all = block_stats(idx)
    is_jammed = bool(jammed) if jammed is not None else not (np.isfinite(g_all) and g_all > 0)
    mu = s_all / p_all if p_all != 0 else float("nan")
    nb = int(min(n_blocks, idx.size // 2))
    blocks = [b for b in block_ranges(idx, nb) if b.size >= 2] if nb >= 2 else []
    if len(blocks) >= 2:
        st = np.array([block_stats(b) for b in blocks])
        with np.errstate(divide="ignore", invalid="ignore"):
            eta_b = sigma / st[:, 0]
            mu_b = st[:, 1] / st[:, 2]
        eta_err = float(np.std(eta_b, ddof=1) / np.sqrt(len(blocks)))
        mu_err = float(np.std(mu_b, ddof=1) / np.sqrt(len(blocks)))
    else:
        eta_err = mu_err = float("nan")
    if is_jammed:
        return SteadyState(
            float("inf"),
            float("nan"),
            mu,
            mu_err,
            0.0,
            p_all,
            window,
            len(blocks),
            True,
            "reported jammed by the run" if jammed else "mean shear rate ≤ 0 over the window",
        )
    return SteadyState(float(sigma / g_all), eta_err, mu, mu_err, float(g_all), p_all, window, len(blocks), False)
