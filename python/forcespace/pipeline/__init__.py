"""The whole chain over a (φ, σ) grid: one point = one task, local process pool or Dask.

Per point, in order (spec/architecture.md): ``simulation`` → ``tiling`` → ``g2`` → ``fit`` →
``potential`` → ``montecarlo`` → ``theory``; then, once for the study, the theory's verdict
(``/verdict``: the null model, the controlled prediction, every route's μ or why not; issue 22),
``rheology`` (Eq. 1 fit, Wyart–Cates fit, flow curves, the DST phase diagram) and the figures.

Files (``OUT`` is ``--out``)::

    OUT/points/phi=<φ>_sigma=<σ>.h5   one results file per point: the durable store of a task
    OUT/results.h5                    the study file: every point merged in, plus /rheology
    OUT/config.toml                   the configuration that ran
    OUT/figures/*.png                 the paper's figures (``forcespace plot``)

Idempotence: each stage of a point is committed atomically to the point's file together with
its status (``pipeline_status``, :mod:`forcespace.store.status`); a rerun skips every stage that
is ``done`` with the same configuration hash, so an interrupted sweep loses at most the stage
that was running (:mod:`~forcespace.pipeline.runner`). A finished point file is merged into the
study file atomically (its group replaced as a whole).

Modules: :mod:`~forcespace.pipeline.stages` (the stage adapters: read inputs from the store →
call the engine → write through the store), :mod:`~forcespace.pipeline.runner` (one point:
statuses, seeds, configuration hashes, merging), :mod:`~forcespace.pipeline.executors` (the
checks before the first task, in-process or Dask execution, the report),
:mod:`~forcespace.pipeline.pool` (local worker processes: Ctrl-C, parent-death watch),
:mod:`~forcespace.pipeline.locks` (one pipeline per study directory),
:mod:`~forcespace.pipeline.cost` (the cost model), :mod:`~forcespace.pipeline.study` (the
study-level rheology stage). The command line is ``forcespace pipeline`` (:mod:`forcespace.cli`).

Starting from imported data: ``[input] file = "lfdem.h5"`` (from ``forcespace import-lfdem``, or
any file with ``points/*/simulation/snapshots``; ``"reference"``: the study shipped with the
package) copies each point's ``simulation/`` group and starts at the tiling stage. ``[live]``
adds one short live simulation continuing an input point, checked against its stored series
(:mod:`~forcespace.pipeline.live`; the ``quick`` preset does both).

Execution: local worker processes (``spawn``, ``[execution] workers``; 1 runs in this process)
by default, or a Dask distributed cluster given a scheduler address (``--scheduler
tcp://host:8786``; dask-jobqueue clusters expose one). Workers must see ``OUT`` (a shared file
system) and have forcespace installed. Progress: one tqdm bar per stage and one overall. Ctrl-C
(or SIGTERM) stops every worker within seconds — nothing more starts, every committed stage is
kept, finished points are merged —, a second Ctrl-C kills them; the local workers die with the
main process, however it dies; ``OUT`` is locked by the pipeline running on it.
"""

from __future__ import annotations

from ..config import ConfigError, load_config
from ..store import read_rheology, read_status
from .cost import COST_MODEL, estimate_cost, format_cost, wall_seconds
from .executors import SweepReport, points_for, run_pipeline
from .live import compare_to_series, format_live_check, run_live_check
from .locks import LOCK_NAME, StudyLock
from .pool import PoolOutcome, run_local_pool
from .runner import FINISHED, merge_point, point_path, point_seed, run_point, stage_hashes
from .stages import POINT_STAGES, NotApplicable, PipelineError, Stage, default_stages, stage_availability
from .study import collect_flow, collect_theory, collect_verdict, run_study_stage, run_verdict_stage

__all__ = [
    "PipelineError",
    "NotApplicable",
    "StudyLock",
    "LOCK_NAME",
    "PoolOutcome",
    "run_local_pool",
    "Stage",
    "POINT_STAGES",
    "FINISHED",
    "default_stages",
    "stage_availability",
    "run_point",
    "merge_point",
    "run_pipeline",
    "points_for",
    "run_live_check",
    "compare_to_series",
    "format_live_check",
    "estimate_cost",
    "wall_seconds",
    "format_cost",
    "COST_MODEL",
    "read_status",
    "SweepReport",
    "point_seed",
    "point_path",
    "stage_hashes",
    "ConfigError",
    "load_config",
    "run_study_stage",
    "run_verdict_stage",
    "collect_verdict",
    "read_rheology",
    "collect_flow",
    "collect_theory",
]
