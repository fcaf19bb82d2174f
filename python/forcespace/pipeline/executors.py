"""Where the points run: in this process, on local worker processes
(:mod:`~forcespace.pipeline.pool`) or on a Dask cluster; the study directory's lock
(:mod:`~forcespace.pipeline.locks`); progress bars; Ctrl-C and SIGTERM.

Before the first task: the configuration is valid (:func:`forcespace.config.load_config`), the
input file (``[input] file``) is a readable results file with the points asked for, ``OUT`` can
be written, no other pipeline runs on it (its lock) and no worker of an earlier one is left;
temporary files that a killed run left are removed. Nothing is created under ``OUT`` before
these checks pass.

Finished points are merged into ``OUT/results.h5`` as they complete; then the live check runs
when ``[live] strain`` > 0 (:mod:`~forcespace.pipeline.live`: one short simulation continuing an
input point, written to ``/live_check``), the study-level rheology stage runs and the figures are
written (docs/pipeline.md, "Execution"). Interrupted
(Ctrl-C, SIGTERM): every committed stage is kept, the finished points are merged, and the report
says what was kept (:attr:`SweepReport.kept`); rerun to resume.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .. import interrupts, io, store
from .._progress import show_progress
from ..config import Config, ConfigError
from .locks import StudyLock, remove_temporaries, wait_for_workers
from .pool import run_local_pool
from .runner import merge_point, point_path, run_point
from .stages import PipelineError, Stage, default_stages, stage_availability
from .study import run_study_stage

__all__ = ["SweepReport", "run_pipeline", "check_out_dir"]

#: What the pipeline keeps in ``OUT``: its directories and its files (:func:`check_out_dir`).
OUT_DIRS = ("points", "figures")
OUT_FILES = ("results.h5", "config.toml")


def check_out_dir(out_dir) -> Path:
    """``OUT`` checked before anything is created (the command checks it before its first
    line of work): :class:`PipelineError`, one line naming the path and the problem in words,
    for an empty path (it ran in the current directory), a file in the place of ``OUT``, of a
    directory above it or of ``OUT/points``, a directory that takes no new file (read-only,
    permission) — these were raw ``[Errno 17]``/``[Errno 30]`` (io.check_output_directory)."""
    from ..writesession import check_output_directory

    try:
        return check_output_directory(out_dir, dirs=OUT_DIRS, files=OUT_FILES)
    except io.ResultsWriteError as e:
        raise PipelineError(str(e)) from None


class _DeferSigint:
    """Hold Ctrl-C (SIGINT) during a short critical section of the in-process sweep (a merge
    into the study file) and re-raise it after."""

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
    """What a sweep did: ``statuses`` point name → stage → status record (every point with a
    point file, read back at the end), ``study_file`` (None until a point was merged),
    ``interrupted`` (Ctrl-C or SIGTERM: ``signal`` names it), ``unavailable`` stage → reason,
    ``rheology`` (the study-level summary or the reason it could not run), ``figures`` (PNG
    paths), ``failed`` point name → "stage: reason" of every stage that failed, ``kept`` (after
    an interrupt: point name → the stages kept, in words), ``fatal`` (the error that stopped
    the sweep, e.g. a full disk, or ""), ``live`` (the live check's record,
    :mod:`forcespace.store.livecheck`; empty when none ran) and ``live_error`` (why it failed)."""

    study_file: Path | None
    statuses: dict = field(default_factory=dict)
    interrupted: bool = False
    signal: str = ""
    unavailable: dict = field(default_factory=dict)
    rheology: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)
    kept: dict = field(default_factory=dict)
    fatal: str = ""
    live: dict = field(default_factory=dict)
    live_error: str = ""

    def counts(self) -> dict:
        """stage → {status: number of points}."""
        out: dict = {}
        for st in self.statuses.values():
            for stage, rec in st.items():
                d = out.setdefault(stage, {})
                d[rec["status"]] = d.get(rec["status"], 0) + 1
        return out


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
            if status not in ("done", "skipped", "imported"):
                b.set_postfix_str(status, refresh=False)  # shown by the update: one line per update in a file
            b.update(1)

    def point(self):
        if self.enabled:
            self.overall.update(1)

    def close(self):
        if self.enabled:
            for b in self.bars.values():
                b.close()
            self.overall.close()


def points_for(cfg: Config) -> list[tuple[float, float]]:
    """The points a sweep of ``cfg`` runs: the grid, or the input file's points that ``[study]
    phi``/``sigma`` select (empty lists: all). Raises :class:`PipelineError` for an unreadable
    input file or one without matching points."""
    try:
        inp = cfg.input_file
    except ConfigError as e:
        raise PipelineError(str(e)) from None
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


def _read_point_statuses(out: Path, points) -> dict:
    """Point name → its status dict, for every point of ``points`` with a point file."""
    statuses = {}
    for p, s in points:
        path = point_path(out, p, s)
        if not path.exists():
            continue
        try:
            with io.open_results(path, "r") as f:
                statuses[io.point_name(p, s)] = store.read_status(io.point_group(f, p, s))
        except (io.ResultsFileError, KeyError):
            continue
    return statuses


def _kept_phrase(out: Path, point, status: dict) -> str:
    """The stages of a point that an interrupted sweep kept, in words."""
    parts = []
    for stage, rec in status.items():
        text = f"{stage} {rec.get('status')}"
        if stage == "simulation" and rec.get("status") == "started":
            try:
                with io.open_results(point_path(out, *point), "r") as f:
                    ck = store.read_checkpoint(io.point_group(f, *point))
                text += " (no checkpoint yet)" if ck is None else f" (its checkpoint at strain {ck['strain']:.4g} kept)"
            except (io.ResultsFileError, KeyError):
                pass
        parts.append(text)
    return ", ".join(parts) or "nothing committed"


def _failures(statuses: dict) -> dict:
    """Point name → "stage: reason" of every stage recorded ``failed``."""
    return {
        name: "; ".join(
            f"{stage}: {rec.get('reason', '')}" for stage, rec in st.items() if rec.get("status") == "failed"
        )
        for name, st in statuses.items()
        if any(rec.get("status") == "failed" for rec in st.values())
    }


def run_pipeline(
    cfg: Config,
    out_dir,
    *,
    stages: list[Stage] | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    workers: int | None = None,
    study: bool = True,
    plots: bool | None = None,
    log: Callable[[str], None] | None = None,
    stop_grace_s: float = 30.0,
    worker_wait_s: float = 15.0,
) -> SweepReport:
    """Run the sweep of ``cfg`` into ``out_dir`` (see the module docstring).

    ``stages``: the per-point stages to run (:class:`~forcespace.pipeline.stages.Stage` list;
    None: the default ones, without the simulation for an ``[input] file``); ``progress``: show
    progress bars (None, the default: only when stderr is a terminal; ``forcespace pipeline``
    shows them); ``log``: called with each line of the report (None: silent);
    ``worker_wait_s``: how long (s) to wait for the local workers of an earlier pipeline on
    ``out_dir`` to end before refusing to start (:class:`PipelineError`).

    ``scheduler`` (or ``[execution] scheduler``): a Dask address; otherwise local worker
    processes, ``workers`` of them (or ``[execution] workers``; 1 runs in this process).
    Finished points are merged into ``OUT/results.h5`` as they complete; then the study-level
    rheology stage runs (``study=True``) and the figures are written (``plots``, default
    ``[execution] plots``). Ctrl-C or SIGTERM: the workers stop within seconds (at most
    ``stop_grace_s``, then they are killed; a second Ctrl-C kills them at once), nothing more
    starts, every committed stage is kept. Raises :class:`PipelineError` for a sweep that cannot
    start (a bad input file, ``OUT`` in use by another pipeline or not writable, an unreachable
    scheduler), before anything is created under ``OUT``; a stage failing at one point is
    recorded in that point's status (:attr:`SweepReport.failed`) and the sweep goes on.
    """
    log = log or (lambda s: None)
    out = check_out_dir(out_dir)
    imported = bool(cfg.input.file)
    try:
        inp = cfg.input_file
    except ConfigError as e:
        raise PipelineError(str(e)) from None
    if imported and not Path(inp).exists():
        raise PipelineError(f"input.file {inp} does not exist")
    stages = stages if stages is not None else default_stages(imported=imported)
    points = points_for(cfg)
    scheduler = scheduler if scheduler is not None else (cfg.execution.scheduler or None)
    n_workers = workers if workers is not None else cfg.execution.workers
    client = _dask_client(scheduler) if scheduler else None
    try:
        try:
            out.mkdir(parents=True, exist_ok=True)
            io.check_writable(out / "results.h5")
        except io.ResultsWriteError as e:
            raise PipelineError(f"cannot write the output directory {out}: {e}") from None
        except OSError as e:  # changed since check_out_dir
            raise PipelineError(f"cannot create the output directory {out}: {e.strerror or e}") from None
        with StudyLock(out).acquire(log):
            wait_for_workers(out, worker_wait_s)
            n_tmp = remove_temporaries(out)
            if n_tmp:
                log(f"removed {n_tmp} temporary file(s) that a killed run left in {out}")
            (out / "points").mkdir(exist_ok=True)
            (out / "config.toml").write_text(cfg.to_toml(), encoding="utf-8")
            return _sweep(cfg, out, stages, points, client, n_workers, progress, study, plots, log, stop_grace_s)
    finally:
        if client is not None:
            client.close()


def _sweep(cfg, out, stages, points, client, n_workers, progress, study, plots, log, grace_s) -> SweepReport:
    study_path = out / "results.h5"
    report = SweepReport(study_path if study_path.exists() else None)
    report.unavailable = {k: v for k, v in stage_availability(stages).items() if v}
    for k, v in report.unavailable.items():
        log(f"stage {k} unavailable: {v}")
    run_id = uuid.uuid4().hex[:12]
    bars = _Bars([s.name for s in stages], len(points), show_progress(progress))
    data = cfg.data

    def merge(p, s):
        merge_point(study_path, point_path(out, p, s))
        report.study_file = study_path
        bars.point()

    try:
        if client is not None:
            _run_dask(client, data, points, out, stages, run_id, bars, merge)
        elif n_workers <= 1:
            with interrupts.SigtermAsInterrupt() as term:
                try:
                    for p, s in points:
                        run_point(
                            data,
                            p,
                            s,
                            out,
                            stages=stages,
                            run_id=run_id,
                            reporter=lambda _n, stage, st: st != "started" and bars.stage(stage, st),
                        )
                        with _DeferSigint():
                            merge(p, s)
                except KeyboardInterrupt:
                    report.interrupted = True
                    report.signal = "SIGTERM" if term.received else "SIGINT"
        else:
            res = run_local_pool(
                points,
                n_workers,
                out,
                data,
                stages,
                run_id,
                on_stage=lambda _p, stage, st: bars.stage(stage, st),
                on_done=lambda p, _st: merge(*p),
                log=log,
                grace_s=grace_s,
            )
            if res.signals:
                report.interrupted, report.signal = True, res.signals[0]
            report.fatal = res.fatal
            for name, why in {**res.errors, **res.died}.items():
                report.failed[name] = why
    except KeyboardInterrupt:  # the Dask client's loop
        report.interrupted, report.signal = True, report.signal or "SIGINT"
    except io.ResultsWriteError as e:
        report.fatal = str(e)
    finally:
        bars.close()
    report.statuses = _read_point_statuses(out, points)
    report.failed = {**_failures(report.statuses), **report.failed}
    if report.interrupted or report.fatal:
        report.kept = {
            io.point_name(p, s): _kept_phrase(out, (p, s), report.statuses[io.point_name(p, s)])
            for p, s in points
            if io.point_name(p, s) in report.statuses
        }
        if report.interrupted:
            log(
                "interrupted: every committed stage is kept, finished points are merged; rerun the same command to resume"
            )
        return report
    if cfg.live.strain > 0 and cfg.input.file:
        from .live import run_live_check

        try:
            report.live = run_live_check(cfg, study_path, log=log)
        except io.ResultsWriteError as e:
            report.fatal = str(e)
            return report
        except KeyboardInterrupt:
            report.interrupted, report.signal = True, "SIGINT"
            return report
        except (PipelineError, ValueError, RuntimeError, OSError) as e:
            report.live_error = str(e)
            log(f"live check failed: {e}")
    if study:
        try:
            report.rheology = run_study_stage(study_path, cfg, log=log) if study_path.exists() else {}
        except io.ResultsWriteError as e:
            report.fatal = str(e)
            return report
        if plots if plots is not None else cfg.execution.plots:
            from ..plots.figures import write_figures

            report.figures = [str(p) for p in write_figures(study_path, out / "figures", log=log)]
    return report


def _run_dask(client, data, points, out, stages, run_id, bars, merge) -> None:
    """Each point is one Dask task; Ctrl-C cancels the tasks not finished."""
    from distributed import as_completed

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
    try:
        for fut in as_completed(futs):
            p, s = futs[fut]
            status = fut.result()
            for stage, rec in status.items():
                bars.stage(stage, rec["status"] if rec.get("run") == run_id else "skipped")
            with _DeferSigint():
                merge(p, s)
    except KeyboardInterrupt:
        client.cancel(list(futs))
        raise
