"""Where the points run: in this process, on a local process pool (spawn) or on a Dask cluster;
progress bars; Ctrl-C (signals forwarded to the workers, merges deferred past the interrupt).

Finished points are merged into ``OUT/results.h5`` as they complete; then the study-level
rheology stage runs and the figures are written (docs/pipeline.md, "Execution").
"""

from __future__ import annotations

import multiprocessing
import os
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from .. import io
from ..config import Config
from .runner import merge_point, point_path, run_point
from .stages import PipelineError, Stage, default_stages, stage_availability
from .study import run_study_stage

__all__ = ["SweepReport", "run_pipeline"]


class _DeferSigint:
    """Hold Ctrl-C (SIGINT) during a short critical section (a merge into the study file:
    an interrupt inside h5py's callbacks surfaces as SystemError) and re-raise it after."""

    def __enter__(self):
        import signal
        import threading

        self.got = False
        self.old = None
        if threading.current_thread() is threading.main_thread():
            self.old = signal.getsignal(signal.SIGINT)

            def handler(signum, frame):
                self.got = True

            signal.signal(signal.SIGINT, handler)
        return self

    def __exit__(self, *exc):
        import signal

        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        if self.got and exc[0] is None:
            raise KeyboardInterrupt
        return False


@dataclass
class SweepReport:
    """What a sweep did: ``statuses`` point name → stage → status record, ``study_file``,
    ``interrupted`` (Ctrl-C), ``unavailable`` stage → reason, ``rheology`` (the study-level
    summary or the reason it could not run), ``figures`` (PNG paths)."""

    study_file: Path
    statuses: dict = field(default_factory=dict)
    interrupted: bool = False
    unavailable: dict = field(default_factory=dict)
    rheology: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)

    def counts(self) -> dict:
        """stage → {status: number of points}."""
        out: dict = {}
        for st in self.statuses.values():
            for stage, rec in st.items():
                d = out.setdefault(stage, {})
                d[rec["status"]] = d.get(rec["status"], 0) + 1
        return out


class _QueueReporter:
    """Picklable progress reporter: puts (point, stage, status) on a queue."""

    def __init__(self, q):
        self.q = q

    def __call__(self, point, stage, status):
        try:
            self.q.put((point, stage, status))
        except Exception:  # progress is best effort; never fail a task for it
            pass


class _Bars:
    def __init__(self, stage_names, n_points, enabled):
        self.enabled = enabled
        self.bars = {}
        if not enabled:
            return
        from tqdm.auto import tqdm

        self.overall = tqdm(total=n_points, desc="points", position=0, unit="pt")
        for k, s in enumerate(stage_names):
            self.bars[s] = tqdm(total=n_points, desc=f"  {s}", position=k + 1, unit="pt", leave=True)

    def stage(self, stage, status):
        if self.enabled and stage in self.bars:
            b = self.bars[stage]
            b.update(1)
            if status not in ("done", "skipped", "imported"):
                b.set_postfix_str(status)

    def point(self):
        if self.enabled:
            self.overall.update(1)

    def close(self):
        if self.enabled:
            for b in self.bars.values():
                b.close()
            self.overall.close()


def _points_for(cfg: Config) -> list[tuple[float, float]]:
    inp = cfg.input.file
    if not inp:
        return cfg.points
    try:
        with io.open_results(inp, "r") as f:
            pts = io.list_points(f)
    except io.ResultsFileError as e:
        raise PipelineError(f"input file: {e}") from None
    want_phi, want_sig = cfg.phi, cfg.sigma
    sel = [
        (p, s)
        for p, s in pts
        if (not want_phi or any(abs(p - q) < 1e-9 for q in want_phi))
        and (not want_sig or any(abs(s - q) < 1e-9 * max(1, q) for q in want_sig))
    ]
    if not sel:
        raise PipelineError(f"input file {inp} has no points matching the configured φ/σ (it holds {pts})")
    return sel


def _dask_client(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise PipelineError("--scheduler needs dask.distributed: pip install 'forcespace[dask]'") from None
    try:
        return Client(address, timeout="5s")
    except (OSError, TimeoutError) as e:
        raise PipelineError(f"cannot reach the Dask scheduler at {address}: {e}") from None
    except ValueError as e:
        raise PipelineError(f"bad Dask scheduler address {address!r}: {e}") from None


def _sigint_once(signum, frame):
    """Worker SIGINT handler: the first Ctrl-C raises KeyboardInterrupt, later ones (the
    terminal's and the forwarded one) are ignored so that the clean-up is not interrupted."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def _worker_init() -> None:
    import signal

    signal.signal(signal.SIGINT, _sigint_once)


def _interrupt_workers(pool) -> None:
    """Forward Ctrl-C to the pool's worker processes (a terminal sends it to the whole process
    group; ``kill -INT`` of the main process alone does not): each stops its stage cleanly
    (the simulator keeps its checkpoint, open results files roll back)."""
    import signal

    for proc in list(getattr(pool, "_processes", {}).values()):
        try:
            os.kill(proc.pid, signal.SIGINT)
        except (OSError, AttributeError):
            pass


def run_pipeline(
    cfg: Config,
    out_dir,
    *,
    stages: list[Stage] | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    workers: int | None = None,
    study: bool = True,
    plots: bool | None = None,
    log: Callable[[str], None] | None = None,
) -> SweepReport:
    """Run the sweep of ``cfg`` into ``out_dir`` (see the module docstring).

    ``scheduler`` (or ``[execution] scheduler``): a Dask address; otherwise a local process pool
    of ``workers`` (or ``[execution] workers``; 1 runs in this process). Finished points are
    merged into ``OUT/results.h5`` as they complete; then the study-level rheology stage runs
    (``study=True``) and the figures are written (``plots``, default ``[execution] plots``).
    Raises :class:`PipelineError` for a sweep that cannot start; a stage failing at one point is
    recorded in that point's status instead.
    """
    log = log or (lambda s: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "points").mkdir(exist_ok=True)
    imported = bool(cfg.input.file)
    if imported and not Path(cfg.input.file).exists():
        raise PipelineError(f"input.file {cfg.input.file} does not exist")
    stages = stages if stages is not None else default_stages(imported=imported)
    points = _points_for(cfg)
    (out / "config.toml").write_text(cfg.to_toml(), encoding="utf-8")
    study_path = out / "results.h5"
    report = SweepReport(study_path)
    report.unavailable = {k: v for k, v in stage_availability(stages).items() if v}
    for k, v in report.unavailable.items():
        log(f"stage {k} unavailable: {v}")
    run_id = uuid.uuid4().hex[:12]
    scheduler = scheduler if scheduler is not None else (cfg.execution.scheduler or None)
    n_workers = workers if workers is not None else cfg.execution.workers
    bars = _Bars([s.name for s in stages], len(points), progress)
    data = cfg.data
    done_points = []

    def finished(p, s, status):
        report.statuses[io.point_name(p, s)] = status
        with _DeferSigint():
            merge_point(study_path, point_path(out, p, s))
        done_points.append((p, s))
        bars.point()

    def drain(q):
        while True:
            try:
                _, stage, st = q.get_nowait()
            except Exception:
                return
            bars.stage(stage, st)

    try:
        if scheduler:
            client = _dask_client(scheduler)
            try:
                from distributed import as_completed

                # per-stage bars advance when a point's task returns its statuses
                futs = {
                    client.submit(
                        run_point,
                        data,
                        p,
                        s,
                        str(out.resolve()),
                        stages=stages,
                        run_id=run_id,
                        key=f"forcespace-{io.point_name(p, s)}-{run_id}",
                        pure=False,
                    ): (p, s)
                    for p, s in points
                }
                for fut in as_completed(futs):
                    p, s = futs[fut]
                    status = fut.result()
                    for stage, rec in status.items():
                        bars.stage(stage, rec["status"] if rec.get("run") == run_id else "skipped")
                    finished(p, s, status)
            finally:
                client.close()
        elif n_workers <= 1:
            for p, s in points:
                status = run_point(
                    data, p, s, out, stages=stages, run_id=run_id, reporter=lambda _n, stage, st: bars.stage(stage, st)
                )
                finished(p, s, status)
        else:
            ctx = multiprocessing.get_context("spawn")
            with ctx.Manager() as mgr:
                q = mgr.Queue()
                rep = _QueueReporter(q)
                with ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx, initializer=_worker_init) as pool:
                    futs = {
                        pool.submit(run_point, data, p, s, out, stages=stages, run_id=run_id, reporter=rep): (p, s)
                        for p, s in points
                    }
                    pending = set(futs)
                    try:
                        while pending:
                            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                            drain(q)
                            for fut in done:
                                p, s = futs[fut]
                                finished(p, s, fut.result())
                    except KeyboardInterrupt:
                        for fut in pending:
                            fut.cancel()
                        _interrupt_workers(pool)
                        raise
                drain(q)
    except KeyboardInterrupt:
        report.interrupted = True
        log("interrupted: finished points are merged; rerun the same command to resume")
    finally:
        bars.close()
    if report.interrupted:
        return report
    if study:
        report.rheology = run_study_stage(study_path, cfg, log=log)
        if plots if plots is not None else cfg.execution.plots:
            from ..plots.figures import write_figures

            report.figures = [str(p) for p in write_figures(study_path, out / "figures", log=log)]
    return report
