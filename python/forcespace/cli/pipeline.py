"""``forcespace pipeline``: the whole chain over a (φ, σ) grid (:mod:`forcespace.pipeline`), with its cost estimate asked about above :data:`CONFIRM_CPU_HOURS`."""

from __future__ import annotations

import sys
from pathlib import Path

from ..config import PRESETS
from .registry import CommandError, arg, command, positive_int

#: ``forcespace pipeline`` asks before sweeps estimated above this many CPU hours (--yes).
CONFIRM_CPU_HOURS_TEXT = "10"


@command(
    "pipeline",
    help="run the whole chain over a (phi, sigma) grid (simulate → tiling → g2/fit → potential → "
    "Monte Carlo → mu_theory → rheology and figures); resumable",
    arguments=[
        arg(
            "--preset",
            choices=list(PRESETS),
            default=None,
            help="shipped configuration: quick (every analysis stage on the shipped N = 500 study, plus one "
            "live run), smoke (the tiny whole chain), reference, paper; default: smoke's values",
        ),
        arg("--config", default=None, metavar="FILE", help="TOML configuration laid over the preset"),
        arg(
            "--scheduler",
            default=None,
            metavar="ADDRESS",
            help="Dask scheduler (tcp://host:8786); default: local processes",
        ),
        arg("--workers", type=positive_int, default=None, metavar="N", help="local worker processes"),
        arg("--out", required=True, metavar="DIR", help="output directory (points/, results.h5, figures/)"),
        arg("--no-plots", action="store_true", help="do not write the figures"),
        arg(
            "--yes",
            action="store_true",
            help=f"start without asking, even when the cost estimate is above {CONFIRM_CPU_HOURS_TEXT} CPU hours",
        ),
    ],
)
def _pipeline(args) -> int:
    """``forcespace pipeline``: bad configuration, an unusable input file, ``OUT`` in use by
    another pipeline or an unreachable scheduler → a one-line message before anything runs
    (exit code 1); a point whose stage failed → the failures listed, exit code 1; Ctrl-C →
    what was kept, exit code 130 (SIGTERM: 143); rerun to resume."""
    from ..config import ConfigError, load_config
    from ..pipeline import (
        PipelineError,
        default_stages,
        estimate_cost,
        format_cost,
        format_live_check,
        points_for,
        run_pipeline,
        stage_availability,
        wall_seconds,
    )
    from ..pipeline.executors import check_out_dir

    try:
        cfg = load_config(args.config, preset=args.preset)
        check_out_dir(args.out)  # before the first line of work (was a raw [Errno 17] after the stage lines)
    except (ConfigError, PipelineError) as e:
        raise CommandError(str(e)) from None
    try:
        points = points_for(cfg)
    except PipelineError as e:
        raise CommandError(str(e)) from None
    est = estimate_cost(cfg)
    if args.workers:
        est["workers"] = args.workers
        est["wall_s_local"] = wall_seconds(est["total_cpu_s"], est.get("live_s", 0.0), args.workers)
    if cfg.input.file:
        phis, sigmas = sorted({p for p, _ in points}), sorted({s for _, s in points})
        print(
            f"forcespace pipeline: {cfg.study.name} ({cfg.source}); {len(points)} points imported from "
            f"{cfg.input_file} (φ = {phis}, σ = {sigmas} σ0) → {args.out}"
        )
    else:
        print(
            f"forcespace pipeline: {cfg.study.name} ({cfg.source}); {len(points)} points "
            f"φ = {cfg.phi}, σ = {cfg.sigma} σ0 → {args.out}"
        )
    print(format_cost(est))
    if not _confirm_cost(args, est):
        print("not started (pass --yes to start without asking)", file=sys.stderr)
        return 1
    for k, v in stage_availability(default_stages(imported=bool(cfg.input.file))).items():
        print(f"  stage {k:<10} {'ready' if v is None else 'UNAVAILABLE: ' + v}")
    sys.stdout.flush()
    try:
        rep = run_pipeline(
            cfg,
            args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            plots=False if args.no_plots else None,
            progress=True,
            log=_log_line,
        )
    except PipelineError as e:
        raise CommandError(str(e)) from None
    print("per-stage results (points):")
    for stage, c in rep.counts().items():
        print(f"  {stage:<10} " + ", ".join(f"{n} {k}" for k, n in sorted(c.items())))
    for name, why in list(rep.failed.items())[:10]:
        print(f"  failed: {name}: {why}")
    if len(rep.failed) > 10:
        print(f"  ... and {len(rep.failed) - 10} more failed points (forcespace info {args.out}/results.h5)")
    if rep.live:
        for line in format_live_check(rep.live):
            print(line)
    if rep.live_error:
        print(f"live check failed: {rep.live_error}")
    if rep.study_file is not None and Path(rep.study_file).exists():
        print(f"study file: {rep.study_file}")
    else:
        print("study file: none yet (no point finished)")
    if rep.figures:
        print(f"figures: {len(rep.figures)} in {Path(rep.figures[0]).parent}")
    if rep.interrupted or rep.fatal:
        if rep.kept:
            print(f"kept in {Path(args.out) / 'points'} (every committed stage):")
            for name, what in list(rep.kept.items())[:20]:
                print(f"  {name}: {what}")
            if len(rep.kept) > 20:
                print(f"  ... and {len(rep.kept) - 20} more points")
        else:
            print("kept: nothing (no stage had been committed)")
    if rep.fatal:
        raise CommandError(f"stopped: {rep.fatal}; rerun the same command to resume once it is fixed")
    if rep.interrupted:
        how = "terminated (SIGTERM)" if rep.signal == "SIGTERM" else "interrupted"
        print(f"{how}: rerun the same command to resume", file=sys.stderr)
        return 143 if rep.signal == "SIGTERM" else 130
    if rep.failed:
        print(
            f"forcespace pipeline: {len(rep.failed)} point(s) failed (see above; their other stages are kept): "
            "exit code 1",
            file=sys.stderr,
        )
        return 1
    if rep.live_error:
        print("forcespace pipeline: the live check failed (see above): exit code 1", file=sys.stderr)
        return 1
    return 0


def _log_line(message: str) -> None:
    """A pipeline message on stderr, above the progress bars."""
    try:
        from tqdm import tqdm

        tqdm.write(f"  {message}", file=sys.stderr)
    except ImportError:  # pragma: no cover
        print(f"  {message}", file=sys.stderr)


#: Estimated CPU hours above which ``forcespace pipeline`` asks before it starts (``--yes``).
CONFIRM_CPU_HOURS = float(CONFIRM_CPU_HOURS_TEXT)


def _confirm_cost(args, est: dict) -> bool:
    """Ask before a sweep of more than :data:`CONFIRM_CPU_HOURS` CPU hours (the ``paper``
    preset: about 860 by the model) unless ``--yes``; without a terminal to ask, refuse."""
    hours = est["total_cpu_s"] / 3600.0
    if args.yes or hours <= CONFIRM_CPU_HOURS:
        return True
    question = f"this sweep is estimated at {hours:.0f} CPU hours; start it? [y/N] "
    if not sys.stdin or not sys.stdin.isatty():
        print(f"{question}(no terminal to answer: pass --yes)", file=sys.stderr)
        return False
    try:
        answer = input(question)
    except EOFError:
        return False
    return answer.strip().lower() in ("y", "yes")
