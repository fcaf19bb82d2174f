"""Local worker processes, one (φ, σ) point each at a time, that stop within seconds on Ctrl-C or
SIGTERM and die with the main process however it dies: the pool of ``forcespace pipeline``
(:mod:`forcespace.pipeline.pool`) and ``forcespace flowcurve`` (:mod:`forcespace.flowcurve`).

Why not :class:`concurrent.futures.ProcessPoolExecutor`: it queues ``max_workers + 1`` calls at
the workers, so a point queued at the moment of Ctrl-C still starts and runs; a worker that
catches the interrupt goes on with the next call; a Ctrl-C while the workers start prints their
tracebacks; a SIGINT to the main process alone is not passed on; and nothing ends the workers
(nor its resource tracker) when the main process is killed. Here:

* a worker holds at most one point; the main process hands it the next one when it is done;
* the workers start with SIGINT and SIGTERM blocked, unblocked once their handler is installed:
  a stop that comes while they start ends them quietly (and a worker that a stop reached tells
  the main process, which stops as if it had received it);
* the first Ctrl-C or SIGTERM (to the process group or to the main process alone): nothing more
  is handed out, every worker gets SIGINT (its job rolls back; the simulator writes its
  checkpoint first) and exits; the main process waits at most ``grace_s`` seconds, then kills
  what is left; a second Ctrl-C kills them at once;
* parent-death watch: a thread of each worker waits on the main process's sentinel
  (``multiprocessing.parent_process().sentinel``, a pipe the kernel closes when the main
  process dies, SIGKILL included) and ends the worker at once (``os._exit``);
* a worker that dies on its own (an engine crash, a kill by someone else) is reported
  (``on_death``, :attr:`PoolOutcome.died`), and a new worker takes the next point.

Messages from a worker to the main process (a pipe per worker): ``("signal", None, name)``
(a Ctrl-C or SIGTERM reached the worker: the main process, which may have dropped one that came
while it spawned a worker, stops as if it had received it), ``("stage", point, stage,
status)`` (``status`` ``"started"`` before a stage runs, then its outcome), ``("done", point,
status)``, ``("interrupted", point)``, ``("error", point, message)`` (the job itself failed:
the sweep goes on), ``("fatal", point, message)`` (a results file could not be written: the
sweep stops).
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing import resource_tracker

from . import interrupts, io

__all__ = ["PoolOutcome", "run_pool", "PARENT_DIED_EXIT"]

#: Exit status of a worker that ended because its main process died.
PARENT_DIED_EXIT = 75
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


# ----------------------------------------------------------------------------- the worker
def _watch_parent() -> None:
    """End this worker at once when the main process dies (module docstring)."""
    parent = multiprocessing.parent_process()
    sentinel = getattr(parent, "sentinel", None)
    if sentinel is None:
        return

    def watch():
        multiprocessing.connection.wait([sentinel])
        os._exit(PARENT_DIED_EXIT)

    threading.Thread(target=watch, name="forcespace-parent-watch", daemon=True).start()


def _send(conn, msg) -> None:
    """Send one message whole: a Ctrl-C is held until it is out (a half-sent message would
    leave the main process waiting for the rest)."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        conn.send(msg)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _worker_main(conn, job, setup) -> None:
    _watch_parent()
    held = setup() if setup is not None else None  # noqa: F841 - held until the process ends (a lock)
    stop = threading.Event()
    got = []  # the stop signals that reached this worker, first first

    def on_signal(signum, frame):
        got.append(signal.Signals(signum).name)
        if stop.is_set() and not interrupts.redelivered(signum):  # the clean-up of the first one goes on
            return
        stop.set()
        interrupts.raising(signum)
        raise KeyboardInterrupt

    def tell_signal():
        # The main process may have missed it: a stop to the process group while it spawned a
        # worker comes while its disposition is SIG_IGN, and another thread of it (OpenBLAS's,
        # rayon's: their masks are not ours to set) takes it and drops it. This worker, blocked
        # meanwhile, has it; the main process stops on its word (run_pool, "signal").
        if got:
            try:
                _send(conn, ("signal", None, got[0]))
            except (OSError, ValueError):
                pass

    interrupts.install()

    for sig in _SIGNALS:
        signal.signal(sig, on_signal)
    try:
        # Blocked while the main process spawned us: a stop that came meanwhile is delivered
        # here, at the unblock, and ends the worker quietly like one that comes later.
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
        while not stop.is_set():
            msg = conn.recv()
            if msg is None:
                return
            phi, sigma = msg

            def report(stage, status, phi=phi, sigma=sigma):
                _send(conn, ("stage", (phi, sigma), stage, status))

            try:
                status = job(phi, sigma, report, stop.is_set)
            except KeyboardInterrupt:
                tell_signal()
                _send(conn, ("interrupted", (phi, sigma)))
                return
            except io.ResultsWriteError as e:
                _send(conn, ("fatal", (phi, sigma), str(e)))
                return
            except Exception as e:  # the job itself failed (not a stage): the sweep goes on
                _send(conn, ("error", (phi, sigma), f"{type(e).__name__}: {e}"))
                continue
            _send(conn, ("done", (phi, sigma), status))
    except KeyboardInterrupt:
        tell_signal()
        return
    except (EOFError, OSError):
        return


# ----------------------------------------------------------------------------- the main process
@dataclass
class PoolOutcome:
    """What the pool did: ``signals`` received (names, in order), points ``interrupted`` (their
    running stage rolled back), ``killed`` (their worker killed after the grace time or a
    second Ctrl-C), ``died`` point → reason (a worker died on its own), ``errors`` point →
    message, ``fatal`` (the message that stopped the sweep, or "")."""

    signals: list = field(default_factory=list)
    interrupted: list = field(default_factory=list)
    killed: list = field(default_factory=list)
    died: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    fatal: str = ""


@dataclass
class _Worker:
    proc: multiprocessing.Process
    conn: object
    point: tuple | None = None
    stage: str | None = None
    alive: bool = True
    exiting: bool = False


def _kill_now_hint(signals: list) -> str:
    """How to kill the workers at once during the stop's grace period, in the terms of what
    stopped the pool: a second signal of any kind kills them (``run_pool``); a Ctrl-C stop says
    Ctrl-C again, a SIGTERM stop (a batch system, ``kill``: often no terminal) another SIGTERM,
    a stop for an error (no signal yet) a Ctrl-C or a SIGTERM."""
    if not signals:
        return f"Ctrl-C or a SIGTERM (kill {os.getpid()}) kills them now"
    if signals[0] == "SIGINT":
        return "Ctrl-C again kills them now"
    return f"a second {signals[0]} (kill {os.getpid()}) kills them now"


def _signal_name(code: int | None) -> str:
    if code is None:
        return "unknown"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def run_pool(
    points: list,
    n_workers: int,
    job: Callable,
    *,
    setup: Callable | None = None,
    on_start: Callable[[tuple, str], None] | None = None,
    on_stage: Callable[[tuple, str, str], None],
    on_done: Callable[[tuple, dict], None],
    on_death: Callable[[tuple, str | None, str], None] | None = None,
    on_tick: Callable[[list], None] | None = None,
    log: Callable[[str], None],
    grace_s: float = 30.0,
) -> PoolOutcome:
    """Run ``job(phi, sigma, report, stop)`` for each (φ, σ) of ``points`` on ``n_workers``
    spawned worker processes (module docstring; ``job`` picklable: a module-level function or a
    ``functools.partial`` of one). In the worker ``report(stage, status)`` sends a stage
    message (``"started"`` before a stage, its outcome after) and ``stop()`` is True once a
    Ctrl-C or SIGTERM reached it; ``job`` returns the point's status (a dict). In this process:
    ``on_start(point, stage)`` for every ``"started"``, ``on_stage(point, stage, status)`` for
    every other stage message, ``on_done(point, status)`` when a point is done,
    ``on_death(point, stage, reason)`` when its worker died during a stage (the pipeline marks
    it failed), ``on_tick(points)`` about every 0.2 s with the points being worked on (progress
    lines). ``setup()``: called first in each worker (picklable), what it returns is kept
    for the worker's life (the pipeline's workers' lock).

    Length: about 200 lines: the nested handlers (signals, starting a worker, the stop and its
    grace period, each message) share the pool's state — the queue, the workers, the stop
    deadline — and the signal handlers installed for the pool's life; split into functions they
    would pass all of it around."""
    ctx = multiprocessing.get_context("spawn")
    out = PoolOutcome()
    queue = deque(points)
    workers: list[_Worker] = []
    stop_at = None
    stopped_on_signal = False
    killed_all = False

    def on_signal(signum, frame):
        out.signals.append(signal.Signals(signum).name)

    def start_worker():
        parent_conn, child_conn = ctx.Pipe()
        proc = ctx.Process(
            target=_worker_main,
            args=(child_conn, job, setup),
            name="forcespace-worker",
            daemon=True,
        )
        # The child starts with the stop signals blocked (the mask survives fork and exec; it
        # is unblocked once the worker's handlers are in): a stop that comes meanwhile waits in
        # the child, and in this process it is handled (by another thread's delivery, or here
        # at the unblock). No disposition is changed: with SIG_IGN here, a stop in this window
        # taken by another thread of this process (OpenBLAS's, rayon's) was dropped, and the
        # child, unblocked by the resource tracker's start (below), dropped it too: Ctrl-C lost.
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
        try:
            proc.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        child_conn.close()
        workers.append(_Worker(proc, parent_conn))

    def begin_stop(why: str):
        nonlocal stop_at, stopped_on_signal
        stop_at = time.monotonic()
        stopped_on_signal = bool(out.signals)  # else an error: the first signal kills the workers
        busy = [w for w in workers if w.alive and w.point is not None]
        log(
            f"{why}: stopping {len(busy)} running point(s) (their running stage rolls back; "
            f"at most {grace_s:.0f} s, {_kill_now_hint(out.signals)}); no new point is started"
        )
        for w in workers:
            if not w.alive:
                continue
            if w.point is not None:
                try:
                    os.kill(w.proc.pid, signal.SIGINT)
                except OSError:
                    pass
            elif not w.exiting:
                w.exiting = True
                try:
                    w.conn.send(None)
                except OSError:
                    pass

    def kill_all(why: str):
        nonlocal killed_all
        killed_all = True
        for w in workers:
            if w.alive and w.proc.is_alive():
                if w.point is not None:
                    out.killed.append(w.point)
                try:
                    os.kill(w.proc.pid, signal.SIGKILL)
                except OSError:
                    pass
        if out.killed:
            log(f"{why}: killed the workers of {len(out.killed)} point(s) (their running stage is lost)")

    def handle(w: _Worker, msg):
        kind, point = msg[0], msg[1]
        if kind == "stage":
            stage, status = msg[2], msg[3]
            if status == "started":
                w.stage = stage
                if on_start is not None:
                    on_start(point, stage)
            else:
                w.stage = None
                on_stage(point, stage, status)
        elif kind == "done":
            w.point, w.stage = None, None
            try:
                on_done(point, msg[2])
            except io.ResultsWriteError as e:  # the study file cannot take it: stop the sweep
                out.fatal = out.fatal or str(e)
        elif kind == "interrupted":
            out.interrupted.append(point)
            w.point, w.stage, w.exiting = None, None, True
        elif kind == "error":
            out.errors[io.point_name(*point)] = msg[2]
            w.point, w.stage = None, None
        elif kind == "fatal":
            out.fatal = out.fatal or msg[2]
            w.point, w.stage, w.exiting = None, None, True
        elif kind == "signal":  # a stop signal reached the worker; the main process may have missed it
            if stop_at is None and not out.signals:
                out.signals.append(msg[2])

    # The first spawn starts multiprocessing's resource tracker, and its start *unblocks* SIGINT
    # and SIGTERM in this thread (resource_tracker.ensure_running: SIG_BLOCK, spawn,
    # SIG_UNBLOCK): inside start_worker's window it unblocked them for the first worker too,
    # which then died of (or dropped) a Ctrl-C during its start-up. Started here, before any window.
    resource_tracker.ensure_running()
    old_handlers = {}
    if threading.current_thread() is threading.main_thread():
        for sig in _SIGNALS:
            old_handlers[sig] = signal.signal(sig, on_signal)
    starts_left = 2 * n_workers + len(points)  # replacements for workers that die; not a crash loop
    try:
        while True:
            if out.signals and stop_at is None:
                begin_stop(f"{out.signals[0]} received")
            elif out.fatal and stop_at is None:
                begin_stop(f"cannot go on: {out.fatal}")
            if stop_at is not None and not killed_all:
                if len(out.signals) >= 2 or (out.signals and not stopped_on_signal):
                    kill_all(f"a second {out.signals[1]}" if stopped_on_signal else f"{out.signals[0]} received")
                elif time.monotonic() - stop_at > grace_s:
                    kill_all(f"still running after {grace_s:.0f} s")
            if stop_at is None:
                working = [w for w in workers if w.alive and not w.exiting]
                for _ in range(min(n_workers - len(working), len(queue) - sum(w.point is None for w in working))):
                    if starts_left <= 0:
                        out.fatal = out.fatal or "worker processes keep dying at start (see the messages above)"
                        break
                    starts_left -= 1
                    start_worker()
                for w in workers:
                    if w.alive and w.point is None and not w.exiting:
                        if queue:
                            w.point = queue.popleft()
                        else:
                            w.exiting = True
                        try:
                            w.conn.send(w.point)
                        except OSError:
                            pass
            alive = [w for w in workers if w.alive]
            if not alive:
                if stop_at is None and queue and not out.fatal:
                    continue  # all died: start new ones
                break
            if on_tick is not None and stop_at is None:
                on_tick([w.point for w in alive if w.point is not None])
            ready = multiprocessing.connection.wait(
                [w.conn for w in alive] + [w.proc.sentinel for w in alive], timeout=0.2
            )
            for w in alive:
                if w.conn in ready or w.proc.sentinel in ready:
                    while True:  # the last messages of a worker that ended may still be in the pipe
                        try:
                            if not w.conn.poll():
                                break
                            msg = w.conn.recv()
                        except (EOFError, OSError):
                            break
                        handle(w, msg)
                if w.proc.sentinel not in ready:
                    continue
                w.proc.join()
                w.alive = False
                w.conn.close()
                point, w.point = w.point, None
                if point is None or killed_all or point in out.killed:
                    continue
                if stop_at is not None:
                    out.interrupted.append(point)
                elif w.proc.exitcode == 0:  # ended cleanly before taking it (an early Ctrl-C)
                    queue.appendleft(point)
                else:
                    reason = f"the worker process died ({_signal_name(w.proc.exitcode)}) during this stage"
                    out.died[io.point_name(*point)] = f"{w.stage or 'between stages'}: {reason}"
                    if on_death is not None and w.stage is not None:
                        on_death(point, w.stage, reason)
                    log(f"{io.point_name(*point)}: {w.stage or 'worker'}: {reason}")
    finally:
        for sig, h in old_handlers.items():
            signal.signal(sig, h)
        for w in workers:  # nothing survives this call
            if w.alive and w.proc.is_alive():
                try:
                    os.kill(w.proc.pid, signal.SIGKILL)
                except OSError:
                    pass
                w.proc.join(5)
    return out
