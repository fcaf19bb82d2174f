"""Every research script of ``studies/`` runs: each one's ``--smoke`` mode (tiny data, a few
seconds: studies/_smoke.py) in a fresh interpreter from the repository root, so that a study
that no longer matches the package fails here instead of rotting unnoticed (issue 33, item 5).
Helpers (``studies/_*.py``) are imported by the studies, not run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import forcespace

ROOT = Path(__file__).resolve().parent.parent
STUDIES = sorted(p for p in (ROOT / "studies").glob("*.py") if not p.name.startswith("_"))


def test_every_study_is_collected():
    assert len(STUDIES) >= 20, [p.name for p in STUDIES]


@pytest.mark.parametrize("script", STUDIES, ids=[p.stem for p in STUDIES])
def test_study_runs_in_smoke_mode(script, tmp_path):
    env = dict(os.environ)
    package_root = str(Path(forcespace.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join([package_root, *filter(None, [env.get("PYTHONPATH")])])
    env["MPLBACKEND"] = "Agg"
    env["TMPDIR"] = str(tmp_path)  # the smoke's working directory, removed by pytest
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    r = subprocess.run(
        [sys.executable, str(script), "--smoke"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, (
        f"{script.name} --smoke exited with {r.returncode}:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    )
