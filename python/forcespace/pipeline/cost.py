"""The cost model printed before a sweep (docs/pipeline.md, "Cost estimate"): a model, not a
measurement; good to a factor of a few because the simulator's steps per strain depend strongly
on σ and φ."""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..forcebox import box_area
from ..run import size as _size

__all__ = ["COST_MODEL", "estimate_cost", "format_cost", "wall_seconds", "point_steps_per_strain", "point_seconds"]

#: Constants of :func:`estimate_cost` (rough, stated in docs/pipeline.md). The simulation's are
#: per point the N = 500 study's steps per strain (:func:`point_steps_per_strain`, here: it reads
#: the shipped study) and :mod:`forcespace.run.size`'s measured step times × the steps ratio of N over 500 × the
#: measured seconds per step at N (:data:`~forcespace.run.size.STEPS_PER_SECOND`); two runs at a
#: time are :data:`~forcespace.run.size.TWO_AT_A_TIME` slower each. Monte Carlo seconds per pair evaluation
#: of a vertex move (measured: 0.25 s for 300 sweeps of 64 vertices; 0.9 s for 300 sweeps of 128
#: in the quick preset, so 7e-7 with its overhead); seconds per particle of a snapshot for
#: tiling + g2 + fit + potential (measured with the quick preset, N = 500, 10 snapshots: 2.3 s
#: per point on the shared 2-core machine); seconds per pair evaluation of the Eq. 28 scan's
#: uniform configurations (quick preset: 1.2 s for 9 × 500 configurations of 128 vertices).
COST_MODEL = {  # the simulator's: forcespace.run.size, which forcespace flowcurve's estimate uses too
    "steps_per_second": _size.STEPS_PER_SECOND,
    "steps_ratio_n2000": _size.STEPS_RATIO_N2000,
    "two_at_a_time": _size.TWO_AT_A_TIME,
    "mc_seconds_per_move": 7.0e-7,
    "tiling_seconds_per_particle": 4.0e-4,
    "eq28_seconds_per_pair": 1.2e-7,
}

#: μ at which the Monte Carlo box's area sets the neighbour count of the model.
_MU_COST = 0.3


_STUDY_STEPS = None


def _study_steps():
    """The shipped N = 500 study's finished points as (φ, ln σ, ln steps per strain), cached."""
    global _STUDY_STEPS
    if _STUDY_STEPS is None:
        import math

        from ..reference import reference_study

        rows = []
        for r in reference_study().table():
            if r.get("outcome") == "finished" and r.get("final_strain", 0) > 0 and r.get("steps", 0) > 0:
                rows.append((float(r["phi"]), math.log(r["sigma"]), math.log(r["steps"] / r["final_strain"])))
        _STUDY_STEPS = rows
    return _STUDY_STEPS


def point_steps_per_strain(phi: float, sigma: float) -> float:
    """Simulator steps per unit strain at (φ, σ/σ0) and N = 500, the defaults: the shipped N = 500
    study's own count where it ran the point to the end, else interpolated — in ln σ along each
    of its φ (clamped at the ends), then linearly in φ between the two nearest (clamped). A point
    that jammed there is interpolated from its flowing neighbours (a run that jams stops early).
    The N = 500 study spans 1.3e4–4e4 steps per strain at φ ≥ 0.76 (3.9e3 at (0.70, 1σ0))."""
    rows = _study_steps()
    if not rows:
        return _size.STEPS_PER_STRAIN
    by_phi = {}
    for p, ls, lk in rows:
        by_phi.setdefault(p, []).append((ls, lk))
    phis = sorted(by_phi)
    along = []
    for p in phis:
        pts = sorted(by_phi[p])
        along.append(float(np.interp(np.log(sigma), [a for a, _ in pts], [b for _, b in pts])))
    return float(np.exp(np.interp(phi, phis, along)))


def point_seconds(phi: float, sigma: float, n: int, strain: float) -> float:
    """One core's seconds a stress-controlled run of ``n`` particles at (φ, σ/σ0) over ``strain``
    takes with the defaults: :func:`point_steps_per_strain` × :func:`forcespace.run.size.steps_ratio` ×
    :func:`forcespace.run.size.step_seconds` (issue 35, item 4; good to about a factor of 2: the N = 2000 study's
    first points took 0.8–1.3× it)."""
    return float(strain) * point_steps_per_strain(phi, sigma) * _size.steps_ratio(n) * _size.step_seconds(n)


def estimate_cost(cfg: Config) -> dict:
    """Rough CPU-time estimate (seconds) per stage and in total of the study configuration
    ``cfg`` (a :class:`~forcespace.config.Config`), from :data:`COST_MODEL`.

    Points: the grid, or the input file's selected points (``[input] file``; no simulation
    then). Simulation: per point strain × :func:`point_seconds` (the N = 500
    study's steps per strain at the point × the steps ratio of N × the measured seconds per step
    at N); the live check (``[live]``): its strain × the stored point's own cost per strain (its
    summary's ``cost_s``/``final_strain``, one core) when recorded, else the model. Tiling and g2: points
    × snapshots tiled (``[tiling] snapshots`` caps ``[simulation] snapshots``) × N ×
    tiling_seconds_per_particle. Monte Carlo (the NPT run: 1.5 ×
    sweeps): points × 1.5 sweeps × N_v moves × neighbours within h_co (at A(μ = 0.3), Eq. 16) ×
    mc_seconds_per_move (per pair evaluation), plus the Eq. 28 scan: points × n_mu × n_mc × N_v
    × neighbours × eq28_seconds_per_pair. Wall time: divided by the workers, × TWO_AT_A_TIME with
    two or more (the live check runs alone).
    """
    c = COST_MODEL
    sim, mc = cfg.simulation, cfg.montecarlo
    t_live = 0.0
    if cfg.input.file:
        from .executors import points_for
        from .stages import PipelineError

        try:
            n_pts = len(points_for(cfg))
        except PipelineError:
            n_pts = len(cfg.points)
        t_sim = 0.0
        if cfg.live.strain > 0:
            model = point_seconds(cfg.live.phi, cfg.live.sigma, sim.n_particles, 1.0)
            t_live = cfg.live.strain * _stored_cost_per_strain(cfg, model)
    else:
        n_pts = len(cfg.points)
        t_sim = sum(point_seconds(p, s, sim.n_particles, sim.strain) for p, s in cfg.points)
    n_snap = min(sim.snapshots, cfg.tiling.snapshots) if cfg.tiling.snapshots else sim.snapshots
    t_tile = n_pts * n_snap * sim.n_particles * c["tiling_seconds_per_particle"]
    nv = mc.n_vertices
    area = float(box_area(_MU_COST, mc.sigma_box))
    neighbours = min(nv, nv * np.pi * cfg.potential.h_co**2 / area)
    t_mc = n_pts * 1.5 * mc.sweeps * nv * neighbours * c["mc_seconds_per_move"] / max(mc.threads, 1)
    t_mc += n_pts * mc.n_mu * mc.n_mc * nv * neighbours * c["eq28_seconds_per_pair"]
    total = t_sim + t_live + t_tile + t_mc
    workers = cfg.execution.workers
    return {
        "points": n_pts,
        "simulation_s": t_sim,
        "live_s": t_live,
        "tiling_g2_s": t_tile,
        "montecarlo_s": t_mc,
        "total_cpu_s": total,
        "wall_s_local": wall_seconds(total, t_live, workers),
        "workers": workers,
    }


def wall_seconds(total_cpu_s: float, live_s: float, workers: int) -> float:
    """Wall seconds of an estimate on ``workers`` local workers: ``total_cpu_s`` (one core's
    seconds of everything, the live check included) less ``live_s`` (the live check's, which runs
    alone after the points) divided among the workers, each
    :data:`~forcespace.run.size.TWO_AT_A_TIME` slower with two or more, plus ``live_s``."""
    w = max(int(workers), 1)
    return (total_cpu_s - live_s) / w * (COST_MODEL["two_at_a_time"] if w > 1 else 1.0) + live_s


def _stored_cost_per_strain(cfg: Config, model_s: float) -> float:
    """One core's seconds per strain of the live check's point as stored (its summary's
    ``cost_s``/``final_strain``); ``model_s`` when the file does not record it."""
    from .. import io, store

    try:
        with io.open_results(cfg.input_file, "r") as f:
            s = store.read_summary(io.point_group(f, cfg.live.phi, cfg.live.sigma))
        cost, strain = float(s.get("cost_s", "nan")), float(s.get("final_strain", "nan"))
    except (KeyError, OSError, ValueError, io.ResultsFileError):
        return model_s
    return cost / strain if np.isfinite(cost) and np.isfinite(strain) and strain > 0 else model_s


def format_cost(est: dict) -> str:
    """One paragraph for the terminal from ``est``, the estimate :func:`estimate_cost` returned
    (seconds, written as hours and minutes)."""

    def hms(s):
        h, r = divmod(int(s), 3600)
        return f"{h}h{r // 60:02d}m" if h else f"{r // 60}m{r % 60:02d}s"

    return (
        f"estimated cost for {est['points']} points: simulation {hms(est['simulation_s'])}, "
        + (f"live check {hms(est['live_s'])}, " if est.get("live_s") else "")
        + f"tiling+g2 {hms(est['tiling_g2_s'])}, Monte Carlo {hms(est['montecarlo_s'])}; "
        f"total {hms(est['total_cpu_s'])} CPU, about {hms(est['wall_s_local'])} wall on "
        f"{est['workers']} local worker(s) (rough model, see docs/pipeline.md)"
    )
