"""A point's simulation data and what derives from it: the one rule every writer of a results
file follows (docs/reliability.md, "One rule for every writer").

A point's ``simulation/`` group holds one run, whole: the simulator's (``forcespace simulate``,
a flow curve's or the pipeline's point), an import (``forcespace import-lfdem``) or a copy of
either (a merge, the pipeline's input file). Every writer of that group calls
:func:`replace_simulation` (or, for a merge that copies whole points, :func:`check_replace`)
before it writes, and so:

* **nothing is replaced without asking**: data of another run is replaced only with ``fresh``
  (``--fresh``, ``fresh=True``; ``resume=False`` for :func:`forcespace.simulate`), else a
  one-line :class:`~forcespace.errors.ParameterError` names the point, what it holds and the
  option; a writer that continues the run stored there (a resumed run, a merge of a later state
  of the same run, recognised by the group's ``run_id`` attribute) replaces nothing;
* **nothing stale is called done**: a write of the simulation data deletes every stage group
  derived from it (:data:`DERIVED_STAGES`) and their records in the pipeline's status, and the
  pipeline's stage records carry the :func:`simulation_digest` of the data they derived from
  (:mod:`forcespace.pipeline.runner`), so a change by any other means is seen too.
"""

from __future__ import annotations

import hashlib
import uuid

import h5py
import numpy as np

from .. import io
from ..errors import ParameterError
from .status import read_status, write_status

__all__ = [
    "DERIVED_STAGES",
    "FRESH",
    "RUN_ID_ATTR",
    "simulation_held",
    "simulation_digest",
    "run_id",
    "check_replace",
    "replace_simulation",
    "discard",
    "merge_points",
]

#: Stage groups of a point derived from its simulation data (all of them but ``simulation``).
DERIVED_STAGES = tuple(s for s in io.POINT_STAGES if s != "simulation")

#: What a writer's refusal says to do by default (the ``how`` of :func:`check_replace`).
FRESH = "pass --fresh (fresh=True) to replace it, or write to another results file"

#: Attribute of ``simulation/``: an identifier of the run it holds (a new one for every new run
#: or import; kept by a resume and by copies). Absent in files written before issue 32.
RUN_ID_ATTR = "run_id"


def simulation_held(point: h5py.Group) -> str | None:
    """What the point's ``simulation/`` group holds, in a few words (``"a forcespace simulate
    run (finished at strain 0.3)"``, ``"an import of an LF_DEM run (par_X.dat)"``), or None when
    it holds no data."""
    sim = point.get("simulation")
    if sim is None or not isinstance(sim, h5py.Group) or not len(sim):
        return None
    source = io.read_attr(sim, "source")
    if source:
        program = source.get("program", "?") if isinstance(source, dict) else str(source)
        par = (source.get("files") or {}).get("par") if isinstance(source, dict) else None
        name = f" ({str(par).replace(chr(92), '/').rsplit('/', 1)[-1]})" if par else ""
        return f"an import of a{'n' if program[:1] in 'AEFHILMNORSX' else ''} {program} run{name}"
    outcome = io.read_attr(sim["summary"], "outcome") if "summary" in sim else None
    outcome = outcome or io.read_attr(sim, "outcome")
    strain = io.read_attr(sim["checkpoint"], "strain") if "checkpoint" in sim else None
    where = f" at strain {float(strain):.4g}" if strain is not None else ""
    return f"a forcespace simulate run ({outcome or 'no outcome'}{where})" if outcome or where else "simulation data"


def run_id(point: h5py.Group) -> str | None:
    """The ``run_id`` of the point's simulation data (None: no data, or written before run ids)."""
    sim = point.get("simulation")
    return None if sim is None else io.read_attr(sim, RUN_ID_ATTR)


def _update(h, name: str, obj) -> None:
    h.update(name.encode() + b"\0")
    h.update(io.to_json(io.read_attrs(obj)).encode())
    if isinstance(obj, h5py.Dataset):
        arr = np.ascontiguousarray(obj[()])
        h.update(f"{arr.dtype.str}{arr.shape}".encode())
        h.update(arr.tobytes())


def simulation_digest(point: h5py.Group) -> str | None:
    """BLAKE2b digest (32 hex digits) of the point's ``simulation/`` group: every dataset's
    dtype, shape and bytes and every attribute, by name; None when it holds no data. The same
    data copied to another file (a merge) has the same digest; any change to it, another."""
    if simulation_held(point) is None:
        return None
    sim = point["simulation"]
    h = hashlib.blake2b(digest_size=16)
    _update(h, ".", sim)
    names: list[str] = []
    sim.visit(names.append)
    for name in sorted(names):
        _update(h, name, sim[name])
    return h.hexdigest()


def check_replace(point: h5py.Group, *, fresh: bool, how: str = FRESH, same_run: str | None = None) -> None:
    """The rule's refusal: :class:`~forcespace.errors.ParameterError` when ``point`` holds
    simulation data and ``fresh`` is false, unless it is the run ``same_run`` (a ``run_id``) or
    its data carry no ``run_id`` while ``same_run`` is given (files written before run ids).
    ``how``: what to do instead, the end of the message (default :data:`FRESH`)."""
    held = simulation_held(point)
    if held is None or fresh:
        return
    if same_run is not None and run_id(point) in (None, same_run):
        return
    name = point.name.rsplit("/", 1)[-1]
    raise ParameterError(f"{point.file.filename}: point {name} holds {held}: not replaced without asking; {how}")


def discard(point: h5py.Group, stage: str = "simulation") -> list[str]:
    """Delete the stage group ``stage`` (default the simulation) and, for the simulation, every
    stage derived from it (:data:`DERIVED_STAGES`) with their records in the pipeline's status
    (:mod:`forcespace.store.status`); returns the names of the records dropped."""
    if stage in point:
        del point[stage]
    return _invalidate_derived(point) if stage == "simulation" else []


def _invalidate_derived(point: h5py.Group) -> list[str]:
    """Delete every stage group derived from the simulation and drop their status records."""
    for name in DERIVED_STAGES:
        if name in point:
            del point[name]
    status = read_status(point)
    dropped = [k for k in DERIVED_STAGES if k in status]
    if dropped:
        write_status(point, {k: v for k, v in status.items() if k not in dropped})
    return dropped


def replace_simulation(
    point: h5py.Group, *, fresh: bool = False, continues: bool = False, how: str = FRESH
) -> h5py.Group:
    """Every writer of the point's simulation data calls this before it writes; returns the
    ``simulation/`` group to write into.

    ``continues``: the writer goes on with the run stored there (a resumed run that read its
    checkpoint): nothing is replaced. Otherwise its data are new: a point holding data is
    refused without ``fresh`` (:func:`check_replace`, ``how`` names the option), else its whole
    ``simulation/`` group is deleted and a new one gets a new ``run_id``. Either way every stage
    group derived from the simulation and its status record are deleted (:func:`discard`): they
    describe data that are no longer there."""
    if continues:
        _invalidate_derived(point)
    else:
        check_replace(point, fresh=fresh, how=how)
        discard(point)
    sim = io.stage_group(point, "simulation", create=True)
    if RUN_ID_ATTR not in sim.attrs:
        sim.attrs[RUN_ID_ATTR] = uuid.uuid4().hex
    return sim


def merge_points(src: h5py.File, dst: h5py.File, *, fresh: bool = False, how: str = FRESH) -> None:
    """Copy every point of ``src`` into ``dst`` (whole point groups, replacing those of the same
    name: :func:`forcespace.io.copy_points`), refusing first — before anything is copied — a
    point of ``dst`` that holds the data of another run than ``src``'s, unless ``fresh``
    (:func:`check_replace`; the same run, a later state of it, is replaced). ``how``: what the
    refusal tells the user to do instead, the end of its message (default :data:`FRESH`)."""
    if "points" in src and "points" in dst:
        for name in src["points"]:
            if name in dst["points"]:
                theirs = run_id(src["points"][name]) or ""
                check_replace(dst["points"][name], fresh=fresh, how=how, same_run=theirs)
    io.copy_points(src, dst)
