"""The cost model printed before a sweep (docs/pipeline.md, "Cost estimate"): a model, not a
measurement; good to a factor of a few because the simulator's steps per strain depend strongly
on σ and φ."""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..forcebox import box_area

__all__ = ["COST_MODEL", "estimate_cost", "format_cost"]

#: Constants of :func:`estimate_cost` (rough, stated in docs/pipeline.md): simulator steps per unit
#: strain (measured with the quick preset, N = 48–64: 8 000 at σ = 1σ0 to 70 000–100 000 at
#: σ = 100σ0; 3e4 as a grid average) and seconds per step per particle (measured ≈ 1 000
#: steps/s at N = 64 on one core, assumed linear in N); Monte Carlo seconds per pair evaluation
#: of a vertex move (measured: 0.25 s for 300 sweeps of 64 vertices).
COST_MODEL = {
    "steps_per_strain": 3.0e4,
    "step_seconds_per_particle": 1.0 / (1000.0 * 64.0),
    "mc_seconds_per_move": 2.0e-7,
    "tiling_seconds_per_particle": 2.0e-5,
}

#: μ at which the Monte Carlo box's area sets the neighbour count of the model.
_MU_COST = 0.3


def estimate_cost(cfg: Config) -> dict:
    """Rough CPU-time estimate (seconds) per stage and in total, from :data:`COST_MODEL`.

    Simulation: points × strain × steps_per_strain × N × step_seconds_per_particle. Tiling and
    g2: points × snapshots × N × tiling_seconds_per_particle. Monte Carlo (the NPT run: 1.5 ×
    sweeps): points × 1.5 sweeps × N_v moves × neighbours within h_co (at A(μ = 0.3), Eq. 16) ×
    mc_seconds_per_move (per pair evaluation). Divide by the number of workers for wall time.
    """
    c = COST_MODEL
    n_pts = len(cfg.points)
    sim, mc = cfg.simulation, cfg.montecarlo
    t_sim = n_pts * sim.strain * c["steps_per_strain"] * sim.n_particles * c["step_seconds_per_particle"]
    if cfg.input.file:
        t_sim = 0.0
    t_tile = n_pts * sim.snapshots * sim.n_particles * c["tiling_seconds_per_particle"]
    nv = mc.n_vertices
    area = float(box_area(_MU_COST, mc.sigma_box))
    neighbours = min(nv, nv * np.pi * cfg.potential.h_co**2 / area)
    t_mc = n_pts * 1.5 * mc.sweeps * nv * neighbours * c["mc_seconds_per_move"] / max(mc.threads, 1)
    total = t_sim + t_tile + t_mc
    workers = cfg.execution.workers
    return {
        "points": n_pts,
        "simulation_s": t_sim,
        "tiling_g2_s": t_tile,
        "montecarlo_s": t_mc,
        "total_cpu_s": total,
        "wall_s_local": total / max(workers, 1),
        "workers": workers,
    }


def format_cost(est: dict) -> str:
    """One paragraph for the terminal."""

    def hms(s):
        h, r = divmod(int(s), 3600)
        return f"{h}h{r // 60:02d}m" if h else f"{r // 60}m{r % 60:02d}s"

    return (
        f"estimated cost for {est['points']} points: simulation {hms(est['simulation_s'])}, "
        f"tiling+g2 {hms(est['tiling_g2_s'])}, Monte Carlo {hms(est['montecarlo_s'])}; "
        f"total {hms(est['total_cpu_s'])} CPU, about {hms(est['wall_s_local'])} wall on "
        f"{est['workers']} local worker(s) (rough model, see docs/pipeline.md)"
    )
