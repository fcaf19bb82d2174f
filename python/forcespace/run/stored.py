"""The snapshots of a point stored in a results file, each with the physics of the run that
took it in ``Snapshot.meta["physics"]`` (:func:`forcespace.run.physics.snapshot_physics`: the
run's recorded physics keywords and the k_n at the snapshot), so that a continuation
(:func:`forcespace.continue_from`, ``forcespace simulate --from``) keeps the stored k_n and
contact model (:func:`forcespace.run.start.continued_physics`). ``"reference"`` names the study
shipped with the package, as in a pipeline's ``[input] file``. Reads; writes nothing."""

from __future__ import annotations

import os

import numpy as np

from ..errors import ParameterError
from ..snapshot import Snapshot
from .physics import with_physics

__all__ = ["REFERENCE", "resolve_source", "stored_snapshot"]

#: The name of the study shipped with the package (:func:`forcespace.reference_study`).
REFERENCE = "reference"


def resolve_source(source) -> str:
    """The path of a results file named ``source`` (a path; :data:`REFERENCE`: the shipped study)."""
    if isinstance(source, (bytes, bytearray)):
        source = os.fsdecode(source)
    if not isinstance(source, (str, os.PathLike)):
        raise ParameterError(f"a results file's path (or {REFERENCE!r}) expected, got {source!r}")
    if os.fspath(source) == REFERENCE:
        from ..reference import reference_study_path

        try:
            return str(reference_study_path())
        except FileNotFoundError as e:
            raise ParameterError(str(e)) from None
    return os.fspath(source)


def stored_snapshot(source, point=None, index=-1, *, names=("point=(phi, sigma)", "index"), prefix=None) -> Snapshot:
    """Snapshot ``index`` (in strain order; -1: the last) of the simulation of ``point`` = (φ, σ)
    (needed when the file holds several) in the results file ``source`` (:func:`resolve_source`),
    with its run's physics (:func:`forcespace.run.physics.with_physics`). A :class:`~forcespace.errors.ParameterError`
    says what is missing, naming the options as ``names`` (the command line's: ``--from-point
    PHI SIGMA``, ``--from-snapshot``) and starting with ``prefix`` (default: the path)."""
    from .. import io, store

    path = resolve_source(source)
    prefix = path if prefix is None else prefix
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise ParameterError(f"{names[1]} must be an integer (the snapshot's place in strain order), got {index!r}")
    with io.open_results(path, "r") as f:
        points = io.list_points(f)
        if point is None:
            if len(points) != 1:
                raise ParameterError(f"{prefix}: it holds {len(points)} points {points}; choose one with {names[0]}")
            point = points[0]
        try:
            phi, sigma = (float(v) for v in point)
        except (TypeError, ValueError):
            raise ParameterError(f"{names[0].split('=')[0]} must be (phi, sigma), got {point!r}") from None
        try:
            pt = io.point_group(f, phi, sigma)
            g = io.stage_group(pt, "simulation")
            group = g["snapshots"]
        except KeyError:
            raise ParameterError(
                f"{prefix}: no simulation snapshots at point ({phi:g}, {sigma:g}); its points: {points}"
            ) from None
        shots = store.list_snapshots(group)
        if not shots:
            raise ParameterError(f"{prefix}: point ({phi:g}, {sigma:g}) has no snapshots")
        if not -len(shots) <= index < len(shots):
            raise ParameterError(
                f"{names[1]} = {index} is out of range: {-len(shots)} <= {names[1]} < {len(shots)} ({path})"
            )
        return with_physics(pt, [store.read_snapshot(group[shots[index]])])[0]
