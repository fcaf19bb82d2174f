"""A run's summary from its records: the steady state over the window after ``transient``
(:func:`forcespace.trajectory.steady_state_summary`; under a protocol, over its clock, with the
mean shear stress and the protocol's own results), the stiffness over that window, and the run's
end (outcome, steps, final strain, speed). Computes; opens no file."""

from __future__ import annotations

import numpy as np

from ..averages import block_average
from ..trajectory import default_transient, steady_state_summary

__all__ = ["run_summary"]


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
