"""Local worker processes for the sweep: each runs one point at a time; Ctrl-C and SIGTERM stop
every worker within seconds; the workers die with the main process, however it dies. The pool
itself is :func:`forcespace.workerpool.run_pool` (``forcespace flowcurve`` uses it too); this
module gives it the pipeline's job (:func:`pipeline_job`: every stage of a point), the
workers' lock and the record of a stage whose worker died.

Why not :class:`concurrent.futures.ProcessPoolExecutor`: it queues ``max_workers + 1`` calls at
the workers, so a point queued at the moment of Ctrl-C still starts and runs all its stages; a
worker that catches the interrupt goes on with the next call; and nothing ends the workers (nor
its resource tracker) when the main process is killed, so an orphan may write its point file
while a rerun computes the same point. Here:

* a worker holds at most one point; the main process hands it the next one when it is done;
* the first Ctrl-C or SIGTERM: nothing more is handed out, every worker gets SIGINT (its stage
  rolls back; the simulator writes its checkpoint first) and exits; the main process waits at
  most ``grace_s`` seconds, then kills what is left; a second Ctrl-C kills them at once;
* parent-death watch: a thread of each worker waits on the main process's sentinel
  (``multiprocessing.parent_process().sentinel``, a pipe the kernel closes when the main
  process dies, SIGKILL included) and ends the worker at once (``os._exit``). Every write is
  atomic (:func:`forcespace.io.open_results`), so a killed worker leaves its file as it was
  at its last commit (a temporary file at most, removed by the next run);
* each worker holds the workers' lock shared for its whole life (:mod:`~forcespace.pipeline.locks`):
  a new pipeline on the same directory waits until none is left;
* a worker that dies on its own (an engine crash, a kill by someone else) is recorded: its
  stage is marked ``failed`` with the reason, and a new worker takes the next point.

Messages from a worker to the main process (a pipe per worker): ``("stage", point, stage,
status)`` (``status`` ``"started"`` before a stage runs, then its outcome), ``("done", point,
status)``, ``("interrupted", point)``, ``("error", point, message)`` (run_point itself failed:
the sweep goes on), ``("fatal", point, message)`` (a results file could not be written: the
sweep stops).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from .. import io, store
from ..workerpool import PARENT_DIED_EXIT, PoolOutcome, run_pool
from .locks import hold_workers_lock
from .runner import point_path, run_point

__all__ = ["PoolOutcome", "run_local_pool", "run_pool", "pipeline_job", "PARENT_DIED_EXIT"]


def pipeline_job(data, out_dir, stages, run_id, phi, sigma, report, stop) -> dict:
    """The pipeline's job of a worker: every stage of point (φ, σ) (:func:`runner.run_point`);
    ``report(stage, status)``, ``stop()`` as :func:`run_pool` passes them."""
    return run_point(
        data,
        phi,
        sigma,
        out_dir,
        stages=stages,
        run_id=run_id,
        reporter=lambda _name, stage, status: report(stage, status),
        stop=stop,
    )


def _record_death(out_dir, point, stage, reason) -> None:
    """Mark the stage a dead worker was running as failed in the point's file."""
    if stage is None:
        return
    path = point_path(out_dir, *point)
    try:
        with io.open_results(path, "a") as f:
            g = io.point_group(f, *point)
            status = store.read_status(g)
            rec = dict(status.get(stage, {}))
            rec.update(status="failed", reason=reason, seconds=rec.get("seconds", 0.0))
            status[stage] = rec
            store.write_status(g, status)
    except (OSError, ValueError, KeyError):  # best effort: the stage is redone on a rerun anyway
        pass


def run_local_pool(
    points: list,
    n_workers: int,
    out_dir,
    data: dict,
    stages,
    run_id: str,
    *,
    on_stage: Callable[[tuple, str, str], None],
    on_done: Callable[[tuple, dict], None],
    log: Callable[[str], None],
    grace_s: float = 30.0,
) -> PoolOutcome:
    """Run the pipeline's ``points`` on ``n_workers`` spawned worker processes (module docstring):
    :func:`run_pool` with :func:`pipeline_job`, the workers' lock in ``out_dir``, and the stage
    of a worker that died recorded ``failed`` in its point file.

    ``data``: the configuration (:attr:`Config.data`, picklable); ``stages``: the per-point
    stages; ``run_id``: this sweep's identifier, recorded with every stage it runs;
    ``on_stage(point, stage, status)`` and ``on_done(point, status)``: called in this process
    for each stage message and each finished point (:func:`run_pool`); ``log``: called with
    each line of the pool's report; ``grace_s``: seconds the workers get to stop after a
    Ctrl-C or SIGTERM before they are killed."""
    return run_pool(
        points,
        n_workers,
        functools.partial(pipeline_job, data, str(out_dir), stages, run_id),
        setup=functools.partial(hold_workers_lock, str(out_dir)),
        on_stage=on_stage,
        on_done=on_done,
        on_death=lambda point, stage, reason: _record_death(out_dir, point, stage, reason),
        log=log,
        grace_s=grace_s,
    )
