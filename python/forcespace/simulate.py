"""Stress-controlled simulation of a dense 2D bidisperse frictional suspension.

:func:`simulate` runs the Rust engine (``forcespace._core.Suspension``; physics in
``docs/simulator.md`` and ``shared/spec/suspension-dynamics.md``): lubrication (singular
Jeffrey–Onishi terms, δ = 1e-3), exponential repulsion (λ = 0.02a), frictional spring–dashpot
contacts (k_t = 0.5 k_n, μ_f = 1, stiffness adapted for ≤ 3% overlap), imposed shear stress σ_xy
with a time-dependent γ̇, Lees–Edwards boundaries.

Units (docs/conventions.md): lengths in the small radius ``a``, forces in F0, stresses in
σ0 = F0/(6πa²), rates in F0/(6πη0a²), viscosities relative to η0. Stresses are tension-positive:
``shear_stress`` = σ_xy = imposed σ, ``particle_pressure`` = −(σ_xx + σ_yy)/2 > 0,
``mu`` = σ_xy/P, ``N1`` = σ_xx − σ_yy. Snapshot pair forces are the **force of i on j**.

This module is the user's page: :func:`simulate` builds the run's description
(:func:`forcespace.run.describe`: typed, frozen, checked) and executes it
(:class:`forcespace.run.Run`); :func:`continue_from` does the same from a snapshot. The parts
are in :mod:`forcespace.run`, the objects in :mod:`forcespace.trajectory`, the records in
:mod:`forcespace.store.simulation`.
"""

from __future__ import annotations

import os

from . import params as _params
from .averages import block_average
from .errors import ParameterError
from .run import RESUME_FIXED, Run, continuation, describe, engine_options
from .run.description import NOT_RECORDED
from .run.size import BYTES_PER_PARTICLE, STEP_SECONDS_PER_PARTICLE, check_size, size_estimate
from .run.start import PHI_MATCH_ATOL
from .snapshot import Snapshot
from .trajectory import (
    SUMMARY_KEYS,
    TIMESERIES_UNITS,
    TIMING_PARTS,
    SimulationResult,
    default_transient,
    steady_state_summary,
)

__all__ = [
    "simulate",
    "continue_from",
    "SimulationResult",
    "TIMESERIES_UNITS",
    "SUMMARY_KEYS",
    "TIMING_PARTS",
    "RESUME_FIXED",
    "PHI_MAX",
    "PHI_MATCH_ATOL",
    "NOT_RECORDED",
    "BYTES_PER_PARTICLE",
    "STEP_SECONDS_PER_PARTICLE",
    "block_average",
    "steady_state_summary",
    "default_transient",
    "engine_options",
    "size_estimate",
    "check_size",
]

#: Largest area fraction of the random packing generator (the engine's, ``forcespace.params``).
PHI_MAX = _params.PHI_MAX


def simulate(
    phi=None, stress=10.0, n=2000, strain=20.0, seed=0, *,
    positions=None, radii=None, box=None, snapshot_strains=(), results=None, resume=False, fresh=False, checkpoint_every=1.0,
    transient=None, record_every=None, integrator=None, disp_max=None, mu_f=None, repulsion=None, lambda_=None,
    delta=None, h_max=None, kt_ratio=None, kn=None, kn_initial=None, max_overlap=None, dt_max=None, skin=None,
    jam_eta=None, jam_steps=None, progress=None, chunk_steps=200, dashpot=None, contact_relaxation_time=None,
    dt_rule=None, rotation_stresslet=None, threads=None, min_shear_rate=None, max_wall_s=None, shear_offset=0.0,
    start_strain=None, contacts=None, contact_forces=None, check_only=False, protocol=None,
    **engine,
) -> SimulationResult | None:  # fmt: skip
    """Run a stress-controlled simulation up to ``strain`` and return a :class:`SimulationResult`.

    Start state (:mod:`forcespace.run.start`): the engine's seeded random bidisperse packing of
    ``n`` particles (radii 1 and 1.4) at area fraction ``phi`` (0 < φ ≤ 0.83), or a given state:
    ``positions`` (n, 2), ``radii``, ``box = (Lx, Ly)`` (φ computed; a ``phi`` given must agree
    within :data:`PHI_MATCH_ATOL`), the Lees–Edwards ``shear_offset`` Δ and ``start_strain``
    (which must agree modulo Lx/Ly; default Δ/Ly), overlaps allowed (reduced gap > −1), the
    tangential springs from ``contacts = (pairs, stretch)`` (a checkpoint's) or recovered from
    ``contact_forces = (velocities, shear_rate, pairs, tangential)`` (a snapshot's;
    :func:`continue_from`), else unstretched.

    Engine parameters (None: the engine's default; table, ranges and units:
    :data:`forcespace.params.PARAMETERS`; more as ``**engine``), checked before anything runs.
    Physics (:class:`forcespace.run.Physics`): ``stress`` σ_xy (σ0), ``delta``, ``h_max``,
    ``repulsion``, ``lambda_``, ``mu_f``, ``kt_ratio``, fixed ``kn`` (the engine's ``kn_fixed``:
    the normal contact stiffness held for the whole run, F0/a; None: adapted from ``kn_initial`` to keep the
    overlaps below ``max_overlap``; not the same as ``_core.Suspension.kn``, the engine's
    *current* stiffness, which changes during an adapted run: the run's stiffness over time
    is the time series' ``kn`` column), ``dashpot`` ("relaxation" with ``contact_relaxation_time``, or
    "lubrication"), ``rotation_stresslet`` ("yh" or "ym"). Numerics
    (:class:`forcespace.run.Numerics`): ``integrator``, ``disp_max``, ``dt_rule``, ``dt_max``,
    ``skin``, ``threads`` (the per-pair work and the factorization; results bitwise identical
    for any count), ``chunk_steps``, the factorization reuse ``factor_reuse_tol`` (0, the
    default: off; results then differ from the direct solve's at the tolerance; every
    ``advance`` chunk starts from a fresh factorization) with
    ``factor_reuse_max_iter``/``factor_reuse_refactor_iter``; ends
    besides ``strain``: ``min_shear_rate`` ("stalled"), ``max_wall_s`` ("wall_limit"),
    ``jam_eta``/``jam_steps`` ("jammed").

    Recording (:class:`forcespace.run.Recording`): rows every ``record_every``, snapshots at
    ``snapshot_strains``, the steady-state summary after ``transient`` (on the series' strain;
    default: the first third of the run, from its start: 0.1 for ``strain=0.3`` from a packing,
    12.017 for a continuation from strain 12 to 12.05); with ``results`` (a path) everything is written under
    ``points/<φ, σ>/simulation/`` (docs/results-file.md) with a checkpoint every
    ``checkpoint_every``; a point that already holds a run there is not replaced without asking:
    ``resume=True`` continues it, ``fresh=True`` replaces it (else a ParameterError says so);
    ``resume=True`` continues from it (:data:`RESUME_FIXED` must equal the
    checkpoint's; the numerics may change; bitwise the uninterrupted run). Progress bar when
    ``progress`` (None, the default: only when stderr is a terminal; ``forcespace simulate``
    shows it unless ``--quiet``); Ctrl-C stops cleanly (``outcome = "interrupted"``), writing what was computed.

    Shear protocol (``protocol``, :mod:`forcespace.protocols`; default steady shear at
    ``stress``): :class:`~forcespace.protocols.RateControl`, :class:`~forcespace.protocols.Reversal`,
    :class:`~forcespace.protocols.Oscillation`, :class:`~forcespace.protocols.Ramp`; ``strain``,
    snapshots, checkpoints, rows and ``transient`` then count the protocol's clock (protocol
    strain Γ, or cycles); an oscillation or a ramp ends the run itself (``strain`` is then
    refused); :attr:`SimulationResult.protocol` holds its own results; a resume keeps it.

    Raises :class:`~forcespace.errors.ParameterError` (a ``ValueError``) naming the parameter
    for bad input and for an option the run would not use (a given state's without
    ``positions``, ``n`` or ``seed`` with them); ``check_only=True`` does every check (the
    engine's own included) and returns None without running. docs/simulator.md has the rest.
    """
    kw = dict(locals())  # the parameters, exactly as given
    extra, check_only = kw.pop("engine"), kw.pop("check_only")
    desc = describe(**kw, **extra)
    if check_only:
        if positions is not None:
            desc.check_engine()
        return None
    return Run(desc).execute()


def continue_from(
    snapshot: Snapshot | str | os.PathLike, strain: float, *, stress=None, stretch=None, point=None, index=-1, **kwargs
) -> SimulationResult | None:
    """Continue a run from ``snapshot`` for ``strain`` more strain units: a
    :class:`forcespace.Snapshot` (ours, an imported LF_DEM run's, or a user's), or the path of a
    results file (``"reference"``: the study shipped with the package) and in it snapshot
    ``index`` (strain order, default -1: the last) of ``point`` = (φ, σ) (needed when it holds
    several). Its positions, radii, box, Lees–Edwards offset and strain, at its imposed ``stress``
    unless given (σ0). Pairs that overlap start as contacts. A snapshot does not hold the
    tangential springs' stretch (a checkpoint does): with ``stretch="from_forces"`` (the default
    when the snapshot has velocities, angular velocities, a shear rate and tangential contact
    forces) it is recovered from the tangential contact forces minus the dashpot's part at the
    snapshot's velocities, as exactly as the snapshot's precision allows (LF_DEM prints six
    digits); with ``stretch="zero"`` (or without those data) the springs start unstretched and
    the frictional stress rebuilds over a strain of ~1e-2.

    The physics is the stored run's where the snapshot records it (``meta["physics"]``: snapshots
    of :func:`simulate`, of a results file, of :func:`forcespace.reference_study`;
    :func:`forcespace.run.start.continued_physics`): its contact model, lubrication and
    repulsion, and its k_n — fixed if it was, else the rule's k_n at the snapshot, kept frozen
    if the stored run had frozen it. A keyword given wins (``kn=``, ``kn_initial=``,
    ``mu_f=``, …). Without that record (an LF_DEM import, a user's state) the engine's defaults
    apply: give the snapshot's own physics for a faithful continuation. Other keywords
    (``**kwargs``) go to
    :func:`simulate` (e.g. ``results``, ``snapshot_strains``, ``transient``: on the series'
    strain, which starts at the snapshot's; by default the first third of the strain added).
    Under a protocol that ends itself (an oscillation, a ramp) ``strain`` is not used. Raises
    :class:`~forcespace.errors.ParameterError` (a ``ValueError``) for anything else than a
    snapshot or a results file's path, and if the snapshot's cell is not a Lees–Edwards box."""
    from .run.start import continued_physics
    from .run.stored import stored_snapshot

    if isinstance(snapshot, (str, bytes, os.PathLike)):
        snapshot = stored_snapshot(snapshot, point, index)
    elif point is not None or index != -1:
        raise ParameterError(
            "point and index choose the snapshot of a results file: give its path (or 'reference') as snapshot"
        )
    kw = continuation(snapshot, strain, stress=stress, stretch=stretch, protocol=kwargs.get("protocol"))
    given = {k for k, v in kwargs.items() if v is not None}
    kwargs.update(continued_physics(snapshot, given))
    return simulate(**kw, **kwargs)
