"""Stand-in stages for the pipeline's signal, kill and lock tests: real processes and signals,
stages that take as long as the test wants. Behaviour from the environment:

* ``FS_TEST_LOG_DIR`` — ``calls.log`` gets ``start|end <stage> <phi> <sigma> <pid> <time>``;
* ``FS_TEST_SLEEP`` — seconds the simulation stand-in sleeps (in 20 ms steps);
* ``FS_TEST_STUBBORN=1`` — the stand-in ignores Ctrl-C (keeps sleeping 60 s);
* ``FS_TEST_FAIL_AT`` — a σ at which the simulation stand-in raises;
* ``FS_TEST_DIE_AT`` — a σ at which the worker process kills itself (SIGKILL) mid-stage.

``python pipeline_standins.py ARGS`` runs ``forcespace ARGS`` with these stages in place of the
engines' (``forcespace pipeline`` and everything under it).
"""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from forcespace import io as fio
from forcespace import pipeline as pl


def _log(event, stage, ctx):
    d = os.environ.get("FS_TEST_LOG_DIR")
    if d:
        with open(Path(d) / "calls.log", "a") as fh:
            fh.write(f"{event} {stage} {ctx['phi']:.4f} {ctx['sigma']:g} {os.getpid()} {time.time():.3f}\n")


def _at(var, ctx) -> bool:
    v = os.environ.get(var)
    return bool(v) and abs(float(v) - ctx["sigma"]) < 1e-12


def simulation(cfg, point, ctx):
    """A stress-controlled time series (mean γ̇ = σ/η with η growing with φ), after a sleep."""
    _log("start", "simulation", ctx)
    if _at("FS_TEST_FAIL_AT", ctx):
        raise RuntimeError("stand-in failure")
    if _at("FS_TEST_DIE_AT", ctx):
        os.kill(os.getpid(), signal.SIGKILL)
    t_end = time.time() + float(os.environ.get("FS_TEST_SLEEP", "0"))
    while time.time() < t_end:
        if os.environ.get("FS_TEST_STUBBORN"):
            try:
                time.sleep(60)
            except KeyboardInterrupt:
                continue
        time.sleep(0.02)
    n = 40
    strain = np.linspace(0, cfg["simulation"]["strain"], n)
    eta = 10.0 / (0.84 - ctx["phi"]) * (1 + 0.1 * np.log1p(ctx["sigma"]))
    gd = np.full(n, ctx["sigma"] / eta)
    sim = point.require_group("simulation")
    fio.write_table(
        sim,
        "timeseries",
        {
            "time": strain / gd,
            "strain": strain,
            "shear_rate": gd,
            "sigma_xy": np.full(n, ctx["sigma"]),
            "particle_pressure": np.full(n, 2 * ctx["sigma"]),
        },
        {
            "time": "6*pi*eta0*a^2/F0",
            "strain": "1",
            "shear_rate": "F0/(6*pi*eta0*a^2)",
            "sigma_xy": "sigma0",
            "particle_pressure": "sigma0",
        },
    )
    fio.write_attrs(sim.require_group("summary"), {"jammed": False})
    _log("end", "simulation", ctx)
    return {"eta": eta}


def theory(cfg, point, ctx):
    _log("start", "theory", ctx)
    mu = 0.3 + 0.01 * ctx["sigma"] / (1 + ctx["sigma"])
    fio.write_attrs(point.require_group("theory"), {"mu_theory": mu})
    return {"mu_theory": mu}


def _avail():
    return None


def stages(imported=False):
    return [
        pl.Stage("simulation", simulation, _avail, ("simulation",)),
        pl.Stage("theory", theory, _avail, ("rheology",), ("simulation",)),
    ]


def calls(log_dir) -> list[list[str]]:
    p = Path(log_dir) / "calls.log"
    return [line.split() for line in p.read_text().splitlines()] if p.exists() else []


def config_toml(path, *, phi=(0.74, 0.77, 0.80), sigma=(0.3, 3.0, 100.0), workers=2) -> Path:
    Path(path).write_text(
        f"[study]\nphi = {list(phi)}\nsigma = {list(sigma)}\n"
        f"[simulation]\nstrain = 2.0\ntransient = 0.5\n"
        f"[execution]\nworkers = {workers}\nplots = false\n",
        encoding="utf-8",
    )
    return Path(path)


def main(argv) -> int:
    from forcespace import cli
    from forcespace.pipeline import executors

    pl.default_stages = stages
    executors.default_stages = stages
    return cli.main(argv)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import pipeline_standins  # the stages must be pickled by this module's name, not __main__'s

    sys.exit(pipeline_standins.main(sys.argv[1:]))
