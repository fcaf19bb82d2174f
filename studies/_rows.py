"""One JSON file per finished row of a resumable bench (studies/implicit_convergence.py,
studies/dst_bistability.py): a row whose file exists is not run again, and a file is written
whole (a temporary file renamed over it), so a bench killed mid-run resumes where it was."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path


def run_rows(jobs: Iterable[tuple[Path, Callable[[], dict]]]) -> None:
    """For each ``(path, run)``: skip it if ``path`` exists, else ``row = run()`` written to
    ``path`` (JSON, atomically) and printed on one line."""
    for path, run in jobs:
        if path.exists():
            continue
        row = run()
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(row, indent=1))
        os.replace(tmp, path)
        print(json.dumps(row), flush=True)
