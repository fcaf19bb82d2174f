"""A run's summary from its records: the steady state over the window after ``transient``
(:func:`forcespace.trajectory.steady_state_summary`; under a protocol, over its clock, with the
mean shear stress and the protocol's own results), the stiffness over that window, and the run's
end (outcome, steps, final strain, speed). Computes; opens no file."""

from __future__ import annotations

import numpy as np

from ..averages import block_average
from ..trajectory import default_transient, steady_state_summary

__all__ = ["run_summary", "CONTACT_RESOLUTION_MIN", "contact_resolution", "contacts_unresolved"]

#: Smallest ratio of the steady window's largest overlap to ``disp_max`` at which an explicit step
#: (Euler, predictor–corrector) that overshoots the contact relaxation still resolves the
#: contacts. A contact relaxes towards its equilibrium overlap in τ_c = t_r + 1/(2 k_n) (the
#: relaxation dashpot: ``(a + 2 XA11)/(2 k_n)`` with XA11 = k_n t_r; time in 6πη0a²/F0, k_n in
#: F0/a); an Euler step multiplies the departure from equilibrium by 1 − dt/τ_c, which is
#: negative for dt > τ_c (the overlap overshoots, and oscillates) and below −1 for dt > 2 τ_c
#: (unstable, bounded only by the step's displacement ≈ disp_max). LF_DEM's time step,
#: dt = disp_max/max|U|, is large at low shear rates, and stiff springs shorten τ_c towards t_r:
#: where dt > τ_c and the overlaps are not much larger than a step's displacement, contacts
#: chatter open and shut, and η_r, Z and the sliding fraction are wrong. Measured at N = 500
#: (docs/simulator.md, "The rigid limit where friction sets in"): at 10× the rule's k_n
#: (overlap 3.1–5.1 × disp_max) Z reads 12–45% low against the implicit springs at the same
#: k_n; at 100× (0.25–0.5 ×) the sliding fraction is 0.8–0.9 against 0.1; the rule's own springs
#: (overlap 15–45 × disp_max at every shipped point with contacts, dt/τ_c 0.6–2.0) agree with them.
CONTACT_RESOLUTION_MIN = 10.0
#: Contacts per particle below which a window has no contacts to resolve (the reference study's
#: points at σ ≤ 0.3σ0 have Z ≈ 1e-5: an occasional contact that carries no measurable stress).
CONTACTS_Z_MIN = 0.01


def contact_resolution(params: dict, summary: dict, timeseries: dict | None = None) -> dict:
    """The explicit step's resolution of the contacts over the steady window (strain ≥ the
    summary's ``transient``), for an explicit integrator (Euler, pc) with contacts in the window
    (Z ≥ :data:`CONTACTS_Z_MIN`);
    {} otherwise (the implicit springs are stable at any step).

    ``contact_resolution``: the window's largest overlap (a) over ``disp_max`` (a per step).
    ``contact_step_ratio``: the window's median time step over τ_c, τ_c = t_r + 1/(2 k_n) the
    contact relaxation time of the relaxation dashpot (6πη0a²/F0; k_n the window's median, F0/a);
    > 1: the explicit step overshoots the contact relaxation (> 2: unstable on it; only with
    ``timeseries`` and the relaxation dashpot). Both ratios are dimensionless. The contacts are
    not resolved where the step overshoots and the resolution is below
    :data:`CONTACT_RESOLUTION_MIN`."""
    integ, dm = params.get("integrator"), params.get("disp_max")
    ov, z = summary.get("max_overlap_steady"), summary.get("contact_number")
    if integ not in ("euler", "pc") or not dm or ov is None or not np.isfinite(ov) or ov <= 0:
        return {}
    if z is None or not z >= CONTACTS_Z_MIN:  # too few contacts to carry a measurable stress
        return {}
    out = {"contact_resolution": float(ov) / float(dm)}
    if timeseries and params.get("dashpot", "relaxation") == "relaxation" and "dt" in timeseries:
        w = np.asarray(timeseries["strain"]) >= float(summary.get("transient", 0.0))
        dt, kn = np.asarray(timeseries["dt"])[w], np.asarray(timeseries["kn"])[w]
        tr = float(params.get("contact_relaxation_time", 1e-3))
        if dt.size and np.all(np.isfinite(dt)) and np.median(kn) > 0:
            out["contact_step_ratio"] = float(np.median(dt) / (tr + 0.5 / float(np.median(kn))))
    return out


def contacts_unresolved(resolution: dict) -> bool:
    """True where :func:`contact_resolution`'s ratios say the explicit step does not resolve
    the contacts: the step overshoots their relaxation (step ratio > 1; assumed where unknown) and
    overlaps below :data:`CONTACT_RESOLUTION_MIN` × disp_max."""
    r = resolution.get("contact_resolution")
    return r is not None and r < CONTACT_RESOLUTION_MIN and resolution.get("contact_step_ratio", 2.0) > 1.0


def _stiffness_summary(timeseries: dict, transient: float, clock: str = "strain") -> dict:
    """The stiffness over the averaging window (rows with ``clock`` ≥ ``transient``): ``kn_steady``
    (F0/a, its value at the window's first row), ``kn_changes_steady`` (how many times it changed
    inside the window: 0 when the stiffness rule froze it at the transient, as it does by
    default) and ``max_overlap_steady`` (the largest overlap there, reduced: a fraction of the
    pair's mean radius)."""
    if not timeseries or clock not in timeseries:
        return {}
    keep = np.asarray(timeseries[clock]) >= transient
    if not keep.any():
        return {}
    kn = np.asarray(timeseries["kn"])[keep]
    return {
        "kn_steady": float(kn[0]),
        "kn_changes_steady": int(np.count_nonzero(np.diff(kn))),
        "max_overlap_steady": float(np.max(np.asarray(timeseries["max_overlap"])[keep])),
    }


def _protocol_summary(proto, timeseries: dict, transient: float, integrator: str) -> tuple[dict, dict]:
    """The steady-state summary over rows whose protocol clock is ≥ ``transient`` (and the
    mean shear stress, measured under rate control), and the protocol's own results."""
    if not timeseries:
        return {"transient": transient, "n_rows": 0}, {}
    clocked = dict(timeseries, strain=timeseries[proto.clock_column()])
    summary = steady_state_summary(clocked, transient)
    keep = np.asarray(clocked["strain"]) >= transient
    summary["shear_stress"], summary["shear_stress_err"] = (
        block_average(np.asarray(timeseries["shear_stress"])[keep]) if keep.any() else (float("nan"),) * 2
    )
    return summary, proto.analyse(timeseries, transient, integrator)


def run_summary(desc, proto, timeseries: dict, ckpt: dict, outcome: str, steps_per_second: float, sim):
    """``(summary, protocol results)`` of a run of description ``desc`` under the resolved
    protocol ``proto`` (the protocol results are None on the default path): ``timeseries``
    its rows, ``ckpt`` its final state, ``sim`` the engine (its protocol strain and clock)."""
    end = proto.end(desc.strain)
    transient = desc.recording.transient
    default_path = desc.default_path
    if transient is None:  # the first third of this run, from its own start (a continuation's too)
        start = float(desc.start.strain)
        transient = default_transient(end, start) if default_path else proto.default_transient(end, start)
    proto_results = None
    if default_path:
        summary = (
            steady_state_summary(timeseries, float(transient))
            if timeseries
            else {"transient": float(transient), "n_rows": 0}
        )
    else:
        integrator = desc.numerics.engine["integrator"]
        summary, proto_results = _protocol_summary(proto, timeseries, float(transient), integrator)
    summary["outcome"] = outcome
    summary["final_strain"] = float(ckpt["strain"])
    summary["steps"] = int(ckpt["step"])
    summary["max_overlap"] = float(np.max(timeseries["max_overlap"])) if timeseries else float("nan")
    summary["kn_final"] = float(ckpt["kn"])
    summary.update(
        _stiffness_summary(timeseries, float(transient), proto.clock_column() if not default_path else "strain")
    )
    summary["steps_per_second"] = steps_per_second
    if not default_path:
        summary["final_protocol_strain"] = float(sim.protocol_strain)
        summary["final_clock"] = float(sim.clock)
    return summary, proto_results
