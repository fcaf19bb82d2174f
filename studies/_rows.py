"""The rows of the resumable benches (studies/implicit_convergence.py, studies/rigid_limit.py,
studies/dst_bistability.py): one JSON file per finished row — a row whose file exists is not run
again, and a file is written whole (a temporary file renamed over it), so a bench killed mid-run
resumes where it was — and the parts of a row every run reports the same way (its cost, its
steady state's means with block errors, its contact-state fractions), with the tables' number
format."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np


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


def read_rows(out: Path) -> list[dict]:
    """Every row in the directory ``out`` (its ``*.json`` files, in name order)."""
    return [json.loads(p.read_text()) for p in sorted(out.glob("*.json"))]


def measured(summary: dict, wall: float, start: float, strain: float) -> dict:
    """The fields of a row that every run reports, in the rows' order: ``wall_s`` (``wall``,
    seconds), ``steps``, ``steps_per_strain`` and ``final_strain`` (a run from strain ``start``
    for ``strain`` strain units that shear-jams ends early: its steps per strain are over what
    it ran, ``final_strain`` − ``start``), then the steady state's means with their block errors
    from the run's ``summary`` (:func:`forcespace.simulate`'s): ``viscosity`` [η0], ``mu`` [1],
    ``pressure`` (the particle pressure) [σ0], ``z`` (contacts per particle) [1], each with
    ``_err``."""
    steps = int(summary["steps"])
    ran = float(summary.get("final_strain", start + strain)) - start
    return dict(
        wall_s=wall,
        steps=steps,
        steps_per_strain=steps / ran if ran > 0 else float("nan"),
        final_strain=start + ran,
        viscosity=summary.get("viscosity"),
        viscosity_err=summary.get("viscosity_err"),
        mu=summary.get("mu"),
        mu_err=summary.get("mu_err"),
        pressure=summary.get("particle_pressure"),
        pressure_err=summary.get("particle_pressure_err"),
        z=summary.get("contact_number"),
        z_err=summary.get("contact_number_err"),
    )


def state_fractions(snapshots, states, *, empty: float | None = None) -> dict[int, list[float]]:
    """Per snapshot of ``snapshots`` (:class:`forcespace.Snapshot`), the fraction of its contacts
    (``contact_state`` ≥ 1) in each contact state of ``states`` (2 sticking, 3 sliding): state →
    one value per snapshot; a snapshot without contacts gives ``empty`` (None: it is left out)."""
    out = {k: [] for k in states}
    for sn in snapshots:
        st = np.asarray(sn.contact_state)
        c = int(np.sum(st >= 1))
        if not c and empty is None:
            continue
        for k in states:
            out[k].append(float(np.sum(st == k)) / c if c else empty)
    return out


def mean_err(values) -> tuple[float, float]:
    """(mean, standard error sd/√n) of ``values`` (the snapshots' fractions); the error is NaN
    below two values, both NaN for none."""
    if not values:
        return float("nan"), float("nan")
    e = float(np.std(values, ddof=1) / math.sqrt(len(values))) if len(values) > 1 else float("nan")
    return float(np.mean(values)), e


def fmt(x, e=None, d=3) -> str:
    """A table's number: ``x`` to ``d`` significant digits from 100 up, else ``d`` decimals;
    ``± e`` (2 significant digits) when ``e`` is finite; "—" for a missing or non-finite ``x``."""
    if x is None or not math.isfinite(x):
        return "—"
    s = f"{x:.{d}g}" if abs(x) >= 100 else f"{x:.{d}f}"
    return s if e is None or not math.isfinite(e) else f"{s} ± {e:.2g}"
