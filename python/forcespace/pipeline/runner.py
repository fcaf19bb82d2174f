"""One point of the sweep: run (or resume) its stages in order, each committed atomically to the
point's own file with its status; seeds and configuration hashes; merging a finished point into
the study file.

Idempotence (docs/pipeline.md): each stage of a point is committed atomically to the point's file
(:func:`forcespace.io.open_results`, mode ``"a"``) together with its status, the point group's
``pipeline_status`` (:mod:`forcespace.store.status`): ``{stage: {"status", "hash", "seconds",
"reason", "run", "finished_utc", "results"}}``. ``status`` is ``done``, ``imported``,
``unavailable`` (the engine cannot be used: nothing is invented), ``blocked`` (an upstream
stage did not finish), ``not_applicable`` (nothing to do at this point: shear jammed before the
first snapshot), ``started`` (below) or ``failed`` (the exception message). ``hash`` covers the configuration
tables the stage and its upstream stages read: a rerun skips every stage that is ``done`` with
the same hash — and, for a stage derived from the simulation, the same data — and redoes the
others.

Records also carry the digest of the simulation data (:func:`forcespace.store.simulation_digest`):
``input_digest`` those a derived stage read, ``data_digest`` those the simulation stage left. A
derived stage whose data changed since is redone; a simulation whose data were replaced outside
the pipeline (``forcespace simulate --fresh``, ``import-lfdem --fresh`` into the point file:
writers that also delete the derived stages, :mod:`forcespace.store.lineage`) is kept as the
point's, recorded ``imported``, never simulated over. Records written before digests are trusted.

A stage that writes the point file itself (the simulation, which checkpoints into it) is
recorded ``started`` (with its hash) before it runs, in the same commit that — when its
configuration changed since the run its records come from — deletes its group: the simulation
then starts over (a changed ``[simulation]`` table: ``n_particles``, ``strain``, ``transient``,
``snapshots``, ``extra``, or the study seed), while an interrupted run of the same configuration
resumes from its checkpoint. A point whose simulation has no status record (written by something
else than the pipeline) is resumed if it can be, never deleted.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import math
import time
import traceback
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import io, store
from ..config import Config
from ..store import lineage
from .stages import NotApplicable, Stage, default_stages

__all__ = ["FINISHED", "point_seed", "point_path", "stage_hashes", "run_point", "merge_point"]

#: Statuses of a stage that its dependents may build on.
FINISHED = ("done", "imported")


def _utc() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def point_seed(base: int, phi: float, sigma: float) -> int:
    """This point's seed: a hash of the study seed ``base`` and the name of the point (``phi``,
    ``sigma`` in σ0) (stable across runs, independent of the grid and of the order the points
    run in); a non-negative int below 2⁶³."""
    h = hashlib.sha256(f"{int(base)}:{io.point_name(phi, sigma)}".encode()).digest()
    return int.from_bytes(h[:8], "little") >> 1


def point_path(out_dir, phi: float, sigma: float) -> Path:
    """``OUT/points/<point name>.h5``: the point file of (``phi``, ``sigma`` in σ0) under the
    study directory ``out_dir``."""
    return Path(out_dir) / "points" / f"{io.point_name(phi, sigma)}.h5"


def stage_hashes(cfg: Config, stages: list[Stage]) -> dict[str, str]:
    """Stage name → hash of the tables of the configuration ``cfg`` that it and its upstream
    stages (``requires``, among ``stages``) read."""
    by = {s.name: s for s in stages}
    out = {}

    def tables(name, seen=()):
        s = by.get(name)
        if s is None or name in seen:
            return set()
        t = set(s.tables)
        for r in s.requires:
            t |= tables(r, seen + (name,))
        return t

    for s in stages:
        out[s.name] = cfg.stage_hash(*sorted(tables(s.name)))
    return out


def _jsonable(d: dict) -> dict:
    out = {}
    for k, v in (d or {}).items():
        if k.startswith("_"):
            continue
        if isinstance(v, (np.generic,)):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = repr(v)
        if isinstance(v, (str, int, float, bool)) or v is None:
            out[k] = v
    return out


def _commit_status(path, phi, sigma, status: dict) -> None:
    with io.open_results(path, "a") as f:
        store.write_status(io.point_group(f, phi, sigma), status)


def run_point(
    config_data: dict,
    phi: float,
    sigma: float,
    out_dir,
    *,
    stages: list[Stage] | None = None,
    run_id: str = "",
    reporter: Callable | None = None,
    stop: Callable[[], bool] | None = None,
) -> dict:
    """Run (or resume) every stage of the point (``phi``, ``sigma`` in σ0) into its point file
    under the study directory ``out_dir`` (:func:`point_path`); returns its final status dict.
    ``stages``: the stages to run (None: the default ones, without the simulation for an
    ``[input] file``); ``run_id``: the sweep's identifier, recorded with each stage it runs.

    ``config_data`` is :attr:`Config.data` (plain, picklable). Stages already ``done`` with the
    current configuration hash are skipped. Each stage commits atomically; a failing stage is
    recorded as ``failed`` with its message and blocks its dependents (the sweep goes on); one
    with nothing to do here (:class:`~forcespace.pipeline.stages.NotApplicable`: shear jammed
    before its first snapshot) as ``not_applicable``. ``reporter(point_name, stage, status)`` is
    called with ``"started"`` before a stage runs and with its status after (progress bars).
    ``stop()`` (a Ctrl-C seen by the caller) is checked before each stage: True raises
    ``KeyboardInterrupt``, as does any failure while it is True. A results file that cannot be
    written (:class:`forcespace.io.ResultsWriteError`) is raised, not recorded.
    """
    cfg = Config(config_data, "task")
    imported = bool(cfg.input.file)
    stages = stages if stages is not None else default_stages(imported=imported)
    hashes = stage_hashes(cfg, stages)
    path = point_path(out_dir, phi, sigma)
    path.parent.mkdir(parents=True, exist_ok=True)
    name = io.point_name(phi, sigma)
    if not path.exists():
        with io.open_results(path, "w") as f:
            io.point_group(f, phi, sigma, create=True)
            io.write_provenance(f, cfg.data, {"study": cfg.study.seed}, stage="pipeline: point created")
    with io.open_results(path, "r") as f:
        point = io.point_group(f, phi, sigma)
        status = store.read_status(point)
        data = store.simulation_digest(point)  # the simulation data every other stage derives from
    ctx = {
        "phi": float(phi),
        "sigma": float(sigma),
        "seed": point_seed(cfg.study.seed, phi, sigma),
        "input_file": cfg.input_file or None,
        "run": run_id,
    }
    for st in stages:
        if stop is not None and stop():
            raise KeyboardInterrupt
        prev = status.get(st.name, {})
        up_ok = all(status.get(r, {}).get("status") in FINISHED for r in st.requires)
        if prev.get("status") in FINISHED and prev.get("hash") == hashes[st.name] and up_ok:
            if not _data_changed(st, prev, data):
                if reporter:
                    reporter(name, st.name, "skipped")
                continue
            if not st.requires and data is not None:  # replaced outside the pipeline: kept, not redone
                status[st.name] = _kept_as_imported(prev, data, run_id)
                _commit_status(path, phi, sigma, status)
                if reporter:
                    reporter(name, st.name, "imported")
                continue
        rec = {"hash": hashes[st.name], "run": run_id, "finished_utc": _utc()}
        if st.requires:
            rec["input_digest"] = data
        reason = (
            None
            if up_ok
            else "needs " + ", ".join(r for r in st.requires if status.get(r, {}).get("status") not in FINISHED)
        )
        if reason:
            rec.update(status="blocked", reason=reason, seconds=0.0)
        else:
            why = st.available()
            if why:
                rec.update(status="unavailable", reason=why, seconds=0.0)
        if "status" in rec:
            status[st.name] = rec
            _commit_status(path, phi, sigma, status)
            if reporter:
                reporter(name, st.name, rec["status"])
            continue
        if reporter:
            reporter(name, st.name, "started")
        if st.writes_file:
            _start_over_if_changed(path, phi, sigma, status, st.name, prev, rec)
        t0 = time.perf_counter()
        try:
            pre = st.run(cfg, path, ctx) or {} if st.writes_file else None
            with io.open_results(path, "a") as f:
                g = io.point_group(f, phi, sigma)
                result = pre if pre is not None else (st.run(cfg, g, ctx) or {})
                rec.update(
                    status=result.get("_status", "done"),
                    seconds=round(time.perf_counter() - t0, 3),
                    results=_jsonable(result),
                    finished_utc=_utc(),
                )
                if not st.requires:  # the data the others derive from, as this stage left them
                    rec["data_digest"] = data = store.simulation_digest(g)
                if st.writes_file:  # its writes invalidated the stages derived from it (store.lineage)
                    status = store.read_status(g)
                status[st.name] = rec
                store.write_status(g, status)
                io.write_provenance(
                    f, {k: cfg.data[k] for k in st.tables if k in cfg.data}, {"point": ctx["seed"]}, stage=st.name
                )
        except (KeyboardInterrupt, io.ResultsWriteError):
            raise
        except NotApplicable as e:
            rec.update(status="not_applicable", reason=str(e), seconds=round(time.perf_counter() - t0, 3))
            status[st.name] = rec
            _commit_status(path, phi, sigma, status)
        except Exception as e:  # recorded, the sweep goes on
            if stop is not None and stop():  # a Ctrl-C that surfaced as another error
                raise KeyboardInterrupt from e
            rec.update(
                status="failed",
                reason=f"{type(e).__name__}: {e}",
                seconds=round(time.perf_counter() - t0, 3),
                traceback=traceback.format_exc(limit=6)[-2000:],
            )
            status[st.name] = rec
            _commit_status(path, phi, sigma, status)
        if reporter:
            reporter(name, st.name, status[st.name]["status"])
    return status


def _data_changed(st: Stage, prev: dict, data: str | None) -> bool:
    """Whether the simulation data are no longer those of a finished stage's record: the digest
    it derived from (``input_digest``), or for the stage that writes them (no ``requires``) the
    digest it left (``data_digest``). Records written before digests are trusted."""
    key = "input_digest" if st.requires else "data_digest"
    return key in prev and prev[key] != data


def _kept_as_imported(prev: dict, data: str, run_id: str) -> dict:
    """The record of a simulation whose data were replaced outside the pipeline since it ran
    (``forcespace simulate --fresh``, ``import-lfdem --fresh`` into the point file): the data
    are kept as this point's (``imported``, never simulated over: the one rule), and the stages
    derived from them are redone."""
    return {
        **{k: v for k, v in prev.items() if k != "results"},
        "status": "imported",
        "reason": "the simulation data were replaced outside the pipeline since it ran; kept as this point's",
        "data_digest": data,
        "run": run_id,
        "finished_utc": _utc(),
        "seconds": 0.0,
    }


def _start_over_if_changed(path, phi, sigma, status: dict, name: str, prev: dict, rec: dict) -> None:
    """Record a file-writing stage ``started`` before it runs; if the records in its group come
    from another configuration (a status record with another hash), delete the group — and the
    stages derived from it, with their records (:func:`forcespace.store.lineage.discard`) — in
    the same commit, so that the stage starts over and a later resume never continues them (a
    changed configuration is the pipeline's ``--fresh``)."""
    with io.open_results(path, "a") as f:
        g = io.point_group(f, phi, sigma)
        if prev and prev.get("hash") != rec["hash"] and name in g:
            for dropped in lineage.discard(g, name):
                status.pop(dropped, None)
        status[name] = {**rec, "status": "started", "seconds": 0.0}
        store.write_status(g, status)


def merge_point(study_path, point_file) -> None:
    """Copy the point group of ``point_file`` into the study file ``study_path`` (created if
    absent; replacing the point), atomically.
    The study file is the merge of the point files: its point is always replaced by the point
    file's (``fresh=True`` of :func:`forcespace.store.merge_points`)."""
    study_path = Path(study_path)
    mode = "a" if study_path.exists() else "w"
    with io.open_results(point_file, "r") as src, io.open_results(study_path, mode) as dst:
        store.merge_points(src, dst, fresh=True)
