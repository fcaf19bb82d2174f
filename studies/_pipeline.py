"""The main job (``forcespace pipeline --preset quick``) run by the studies on a configuration
file of their own: one home for the command, its exit codes and the results file it leaves."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def toml_text(sections: dict) -> str:
    """A configuration file's text from ``{section: {key: value}}`` (values as JSON, which TOML
    reads for numbers, booleans, strings and lists)."""
    import json

    out = []
    for name, keys in sections.items():
        out.append(f"[{name}]")
        out += [f"{k} = {json.dumps(v)}" for k, v in keys.items()]
        out.append("")
    return "\n".join(out)


def run_quick(config: Path, out: Path, *, plots: bool = False) -> Path:
    """``forcespace pipeline --preset quick --config CONFIG --out OUT`` (``--no-plots`` unless
    ``plots``; ``--yes``: no cost question). Exit code 1 (a stage failed at some point, e.g. a
    Monte Carlo box refused) leaves the other stages' results and is accepted; any other failure,
    or no ``OUT/results.h5``, ends the study with the exit code. Returns the results file."""
    exe = str(Path(sys.executable).with_name("forcespace"))
    cmd = [exe, "pipeline", "--preset", "quick", "--config", str(config), "--out", str(out), "--yes"]
    rc = subprocess.run(cmd + ([] if plots else ["--no-plots"])).returncode
    res = Path(out) / "results.h5"
    if rc not in (0, 1) or not res.exists():
        raise SystemExit(f"forcespace pipeline exited with {rc}{'' if res.exists() else f', no {res}'}")
    return res
