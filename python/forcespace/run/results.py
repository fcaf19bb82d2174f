"""The run's results file (HOOMD-blue's *writers*): the simulation section of a point written
through the store (``points/<φ, σ>/simulation/``, docs/results-file.md) as checkpoints while the
run goes and whole at its end (:class:`ResultsWriter`), and what a resumed run reads back from it
— the checkpoint, the stored rows and snapshots — with the checks that it is the same run
(:data:`RESUME_FIXED`, the protocol; :func:`read_resume`).
"""

from __future__ import annotations

import math

import numpy as np

from .. import params as _params
from .. import protocols as _protocols
from ..errors import ParameterError
from ..trajectory import SimulationResult
from .description import PHYSICS_KEYWORDS

__all__ = ["RESUME_FIXED", "ResultsWriter", "read_resume", "beyond_the_end", "stored_run"]


def beyond_the_end(path, phi, stress, clock, end, proto) -> SimulationResult:
    """A resumed run whose checkpoint is already past the ``end`` asked for (a finished run
    rerun with a shorter ``strain``): nothing is run and the file is left as it is (its
    summary, over its own transient, is not recomputed); a warning says so. Returns the stored
    records (``meta["unchanged"] = True``)."""
    import warnings

    from .. import io, store

    with io.open_results(path, "r") as f:
        res = store.read_simulation(io.point_group(f, phi, stress))
    res.meta["unchanged"] = True
    res.summary.setdefault("final_strain", float(res.checkpoint.get("strain", float("nan"))))
    res.summary.setdefault("steps", int(res.checkpoint.get("step", 0)))
    what = "cycle" if proto.clock_column() == "cycle" else "strain"
    warnings.warn(
        f"{path}: point {io.point_name(phi, stress)} already holds a run to {what} {clock:.4g} "
        f"({res.outcome or 'no outcome'}), beyond the {what} {end:g} asked for: nothing was run and the file "
        f"is left unchanged (its summary is the stored one); ask for {what} >= {clock:.4g} to continue it, "
        "or start afresh (resume=False, forcespace simulate --fresh)",
        stacklevel=5,  # simulate()'s caller (simulate → Run.execute → Run._start → here)
    )
    return res


def stored_run(path, phi, stress) -> SimulationResult | None:
    """The stored records of point (``phi``, ``stress``; σ in σ0) of results file ``path`` when
    its run has ended (it has a summary), else None."""
    from .. import io, store

    with io.open_results(path, "r") as f:
        try:
            point = io.point_group(f, phi, stress)
        except KeyError:
            return None
        return store.read_simulation(point) if store.read_summary(point) else None


def _resume_protocol(stored_params, proto, path):
    """The stored protocol when ``proto`` is the same one (its start filled in from the stored
    one), else ParameterError: a resumed run keeps its protocol."""
    stored = _protocols.from_description((stored_params or {}).get("protocol"))
    mine = proto
    if type(mine) is type(stored):
        fill = {k: getattr(stored, k) for k in ("start", "start_time") if getattr(mine, k, 0) is None}
        if fill:
            from dataclasses import replace

            mine = replace(mine, **fill)
    a, b = mine.describe(), stored.describe()
    same = a.keys() == b.keys() and all(
        a[k] == b[k]
        or (
            isinstance(a[k], (int, float))
            and isinstance(b[k], (int, float))
            and math.isclose(a[k], b[k], rel_tol=1e-12)
        )
        or (isinstance(a[k], list) and isinstance(b[k], list) and np.allclose(a[k], b[k], rtol=1e-12, atol=0))
        for k in a
    )
    if not same:
        raise ParameterError(
            f"resume: the checkpoint in {path} was run with protocol {b}, not {a}; pass the same protocol, "
            "or start afresh (resume=False, or forcespace simulate --fresh)"
        )
    return stored


def _this_process() -> dict:
    """``{"pid", "host"}`` of this process (the ``running_process`` attribute of a checkpoint
    written mid-run)."""
    import os
    import socket

    return {"pid": os.getpid(), "host": socket.gethostname()}


def _left_running(path, phi, stress) -> bool:
    """Whether the last commit of point (``phi``, ``stress``) in ``path`` is a mid-run checkpoint
    of this process (outcome ``running``, ``running_process`` this PID): the file a commit that
    failed leaves, which alone reads like a killed run."""
    import os

    from .. import io

    try:
        with io.open_results(path, "r") as f:
            sim = io.point_group(f, phi, stress)["simulation"]
            proc = io.read_attr(sim, "running_process") or {}
            mine = isinstance(proc, dict) and proc.get("pid") == os.getpid()
            return io.read_attr(sim, "outcome") == "running" and mine
    except (KeyError, OSError, ValueError):
        return False


def _write(path, phi, stress, params, timeseries, ckpt, snapshots, summary, outcome, replace=False, protocol=None):
    """Write the simulation section through the store (atomic: forcespace.io.open_results);
    ``replace``: the point's ``simulation/`` group is replaced as a whole (a new run);
    ``protocol``: a protocol's results (``simulation/protocol/``)."""
    from .. import io, store
    from ..writesession import clear_failed_write, note_failed_write

    try:
        with io.open_results(path, "a") as f:
            point = io.point_group(f, phi, stress, create=True)
            store.write_simulation(
                point,
                params=params,
                timeseries=timeseries,
                checkpoint=ckpt,
                snapshots=snapshots,
                summary=summary,
                outcome=outcome,
                replace=replace,
            )
            if outcome == "running":  # who runs it: forcespace info tells a killed run from a running one
                io.write_attrs(point["simulation"], {"running_process": _this_process()})
            if protocol is not None and summary is not None:
                store.write_protocol(point, protocol)
    except io.ResultsWriteError as e:
        err = io.ResultsWriteError(f"{e} (the run stopped at strain {float(ckpt['strain']):.4g})")
        err.errno = e.errno
        if _left_running(path, phi, stress):  # as a kill leaves it: forcespace info tells them apart
            note_failed_write(path, e, phi=float(phi), stress=float(stress), strain=float(ckpt["strain"]))
        raise err from None
    clear_failed_write(path)


#: Physics parameters (:data:`~forcespace.run.description.PHYSICS_KEYWORDS`) a resumed run may
#: give differently: those the engine's table marks ``resume = "free"`` — the starting stiffness
#: (the checkpoint carries the current k_n, so ``kn_initial`` has no effect once a run has
#: started) and the stiffness rule's freeze strain, whose default is the run's transient — a
#: resume to a longer strain with the default transient (a third of the strain) moves both the
#: statistics window and the freeze, as that run's own; pass ``transient=`` (``--transient``) to
#: keep both where they were.
RESUME_FREE_PHYSICS = tuple(k for k in PHYSICS_KEYWORDS if _params.PARAMETERS[k].resume == "free")

#: Parameters a resumed run must share with its checkpoint: the system (``n``, ``seed``) and
#: every physics parameter the engine's table marks ``resume = "fixed"`` (the stiffness rule's
#: ``stiffness_window`` included: it changes a trajectory that resumes before the freeze); the
#: numerics and the recording (integrator, disp_max, dt_max, skin, record_every, jamming
#: criterion) may change.
RESUME_FIXED = ("n", "seed", *(k for k in PHYSICS_KEYWORDS if _params.PARAMETERS[k].resume == "fixed"))

#: Values of parameters that results files written before they existed were run with.
_RESUME_LEGACY = {"dashpot": "lubrication", "rotation_stresslet": "yh", "min_overlap": 0.0, "kn_min": 0.0}


def _check_resume_params(stored, params, path) -> None:
    """ValueError naming every parameter of :data:`RESUME_FIXED` that differs from the checkpoint's."""
    if not stored:
        return
    bad = []
    stored = {**_RESUME_LEGACY, **stored}
    if stored.get("dashpot") != "relaxation":
        stored.pop("contact_relaxation_time", None)  # not used by the other dashpot
    for k in RESUME_FIXED:
        if k == "contact_relaxation_time" and params.get("dashpot") != "relaxation":
            continue
        if k in stored and k in params:
            a, b = stored[k], params[k]
            if not (a == b or (isinstance(a, float) and isinstance(b, float) and math.isclose(a, b, rel_tol=1e-12))):
                bad.append(f"{k} = {b!r} (checkpoint: {a!r})")
    if bad:
        raise ParameterError(
            f"resume: the checkpoint in {path} was run with other parameters: {'; '.join(bad)}; "
            "pass the checkpoint's values, or start afresh (resume=False, or forcespace simulate --fresh)"
        )


#: What a resume of a point holding data without a checkpoint (an import) is told to do.
_NOTHING_TO_RESUME = (
    "nothing to resume: replace it with a new run (resume=False, or forcespace simulate --fresh) "
    "or write to another results file"
)


def _read_checkpoint(path, phi, stress):
    """(timeseries, state, snapshots) from a results file's checkpoint, or ({}, None, []) when
    the point has no simulation. A simulation without a checkpoint (an import) is refused: a
    point's ``simulation/`` group holds one run, whole, so it cannot be continued by another."""
    import os

    from .. import io, store

    if not os.path.exists(path):
        return {}, None, []
    with io.open_results(path, "r") as f:
        try:
            point = io.point_group(f, phi, stress)
        except KeyError:
            return {}, None, []
        state = store.read_checkpoint(point)
        if state is None:  # nothing to resume: a new run, which would replace any data there (the one rule)
            store.check_replace(point, fresh=False, how=_NOTHING_TO_RESUME)
            return {}, None, []
        ts = store.read_timeseries(point)
        g = point["simulation"]
        snaps = [s for _, s in store.read_snapshots(g["snapshots"])] if "snapshots" in g else []
    return ts, state, snaps


def read_resume(path, phi, stress, params, proto):
    """What a resumed run continues from in results file ``path``: ``(timeseries, state,
    snapshots, stored_strain, stored_protocol)`` — the stored rows, the checkpoint state (None
    and nothing else when the point has no run yet), its snapshots, the strain the stored run
    was asked for and its protocol; ParameterError when the checkpoint's parameters of
    :data:`RESUME_FIXED` or its protocol differ from the run's (``params``, ``proto``)."""
    timeseries, state, snapshots = _read_checkpoint(path, phi, stress)
    if state is None:
        return timeseries, None, snapshots, None, None
    stored = state.pop("params", None)
    _check_resume_params(stored, params, path)
    return timeseries, state, snapshots, (stored or {}).get("strain"), _resume_protocol(stored, proto, path)


class ResultsWriter:
    """Writes one run's simulation section of point (``phi``, ``stress``) in results file
    ``path``: :meth:`checkpoint` while it runs (outcome ``"running"``), :meth:`final` at its
    end. ``replace``: the run is a new one (no checkpoint resumed): its first write replaces
    whatever the point's ``simulation/`` group held (one run per group)."""

    def __init__(self, path, phi: float, stress: float, params: dict, *, replace: bool):
        self.path, self.phi, self.stress, self.params, self.replace = path, phi, stress, params, replace

    def checkpoint(self, timeseries: dict, state: dict, snapshots: list) -> None:
        """A checkpoint: the rows and snapshots so far and the state the next step reads."""
        args = (self.path, self.phi, self.stress, self.params, timeseries, state, snapshots)
        _write(*args, None, "running", replace=self.replace)
        self.replace = False  # the group is this run's from now on

    def final(self, timeseries: dict, state: dict, snapshots: list, summary: dict, outcome: str, protocol=None):
        """The run's end: everything, with its summary, outcome and a protocol's results."""
        args = (self.path, self.phi, self.stress, self.params, timeseries, state, snapshots)
        _write(*args, summary, outcome, replace=self.replace, protocol=protocol)
