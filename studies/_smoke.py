"""The ``--smoke`` mode every study has (tests/test_studies_smoke.py runs each one): tiny data, a
few seconds, so that no study can rot unnoticed. :func:`requested` says whether ``--smoke`` was
given, :func:`workdir` is a temporary directory removed at exit, :func:`pipeline_results` a
one-point pipeline results file (the shipped N = 500 study's point (0.78, 10σ0) through every
analysis stage at tiny Monte Carlo sizes) for the studies that read one."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path

FLAG = "--smoke"

#: The configuration of :func:`pipeline_results`, laid over the quick preset.
PIPELINE_TOML = """
[study]
name = "smoke-study"
phi = [0.78]
sigma = [10.0]

[tiling]
snapshots = 2

[potential]
n_boot = 2

[montecarlo]
n_vertices = 16
n_mu = 5
n_mc = 20
sweeps = 20

[live]
strain = 0.0

[execution]
workers = 1
"""


def requested(argv) -> bool:
    """True when ``--smoke`` is among ``argv`` (the command line's arguments)."""
    return FLAG in list(argv)


_DIR = None


def workdir() -> Path:
    """A temporary directory for this process, removed when it exits."""
    global _DIR
    if _DIR is None:
        _DIR = Path(tempfile.mkdtemp(prefix="forcespace-smoke-"))
        atexit.register(shutil.rmtree, _DIR, ignore_errors=True)
    return _DIR


def pipeline_results() -> Path:
    """A one-point pipeline results file (``results.h5``) made in :func:`workdir`; a second call
    returns the same file."""
    out = workdir() / "pipeline"
    if not (out / "results.h5").exists():
        from forcespace.cli import main

        cfg = workdir() / "smoke-study.toml"
        cfg.write_text(PIPELINE_TOML)
        rc = main(["pipeline", "--preset", "quick", "--config", str(cfg), "--out", str(out), "--no-plots", "--yes"])
        if rc not in (0, None):
            raise SystemExit(f"the smoke pipeline failed (exit {rc})")
    return out / "results.h5"
