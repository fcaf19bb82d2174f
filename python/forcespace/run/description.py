"""What a run is, as a typed, frozen, self-validating object: :class:`RunDescription` — its
:class:`Physics` (σ and the contact model, from the engine's parameter table), :class:`Numerics`
(integrator, time step, end conditions), protocol (:mod:`forcespace.protocols`), end ``strain``,
:class:`Recording` (rows, snapshots, summary window, results file, checkpoints) and start state
(:class:`~forcespace.run.start.Packing` or :class:`~forcespace.run.start.GivenState`).

:func:`describe` builds one from the keywords of :func:`forcespace.simulate` (the command line
builds it the same way) and checks everything before anything runs: each value against the
engine's range (:mod:`forcespace.params`), the size bound (:mod:`forcespace.run.size`), the
engine's own checks of the box, and that every option given is one this run uses — a protocol's
options without it, a given state's without positions, the packing's with positions, ``strain``
under a protocol that ends itself: a :class:`~forcespace.errors.ParameterError` (a
``ValueError``) naming the parameter, not silence. Like HOOMD-blue's split of a simulation into
state, operations and writers, the description holds no engine and opens no file;
:class:`forcespace.run.Run` executes it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .. import params as _params
from .. import protocols as _protocols
from .._progress import show_progress
from ..errors import ParameterError
from ..params import check_number
from ..protocols import ends_itself
from ..trajectory import default_transient
from .start import GivenState, Packing

__all__ = [
    "RunDescription",
    "Physics",
    "Numerics",
    "Recording",
    "describe",
    "engine_options",
    "PHYSICS_KEYWORDS",
    "NUMERICS_KEYWORDS",
    "NOT_RECORDED",
    "DEFAULTS",
]

#: Engine keywords of the suspension and its contact model (:class:`Physics`): the engine
#: table's physics parameters (:func:`forcespace.params.keywords_of`), in the engine's order.
PHYSICS_KEYWORDS = _params.keywords_of("physics")

#: Engine keywords of the integrator and the end conditions (:class:`Numerics`): the engine
#: table's numerics parameters.
NUMERICS_KEYWORDS = _params.keywords_of("numerics")

#: Engine keywords that cannot change the results (bitwise identical for any value): passed to
#: the engine but not recorded in ``params``.
NOT_RECORDED = ("threads",)

#: The defaults of :func:`forcespace.simulate`'s keywords that are not engine parameters: a
#: value other than these counts as given (and is refused where the run does not use it).
DEFAULTS = dict(n=2000, strain=20.0, seed=0, shear_offset=0.0, checkpoint_every=1.0, chunk_steps=200)


def engine_options(given: dict) -> dict:
    """The engine's keywords (:data:`forcespace.params.ENGINE_KEYWORDS`, in the engine's order)
    with the values in ``given`` (None or absent: the engine's default; None stays None where
    the engine chooses, e.g. ``kn_fixed``, ``kn_initial``), each checked against the engine's
    range. Unknown keywords raise :class:`~forcespace.errors.ParameterError` naming them."""
    unknown = sorted(set(given) - set(_params.ENGINE_KEYWORDS))
    if unknown:
        raise ParameterError(
            f"unknown simulator parameter(s) {', '.join(unknown)}; allowed: {', '.join(_params.ENGINE_KEYWORDS)}"
        )
    out = {}
    for k in _params.ENGINE_KEYWORDS:
        p = _params.PARAMETERS[k]
        v = given.get(k)
        if v is None:
            v = None if p.type == "float or None" else p.default
        out[k] = _params.check(k, v)
    return out


@dataclass(frozen=True)
class Physics:
    """The imposed shear stress ``stress`` σ_xy (σ0; nominal under rate control: the point's
    name and the k_n default) and the engine's physics keywords (:data:`PHYSICS_KEYWORDS`,
    checked, defaults filled in): lubrication ``delta``, ``h_max``; repulsion, ``lambda_``;
    friction ``mu_f``, ``kt_ratio``; stiffness fixed (``kn_fixed``) or adapted (``kn_initial``,
    ``max_overlap``, ``min_overlap``, ``stiffness_window``, ``stiffness_freeze_strain``); the
    contact ``dashpot`` and its ``contact_relaxation_time``; ``rotation_stresslet``
    (docs/simulator.md, "Physics")."""

    stress: float
    engine: Mapping[str, object]


@dataclass(frozen=True)
class Numerics:
    """How the engine integrates (every engine keyword not physics nor recording: ``integrator``,
    ``disp_max``, ``dt_rule``, ``dt_max``, ``skin``, ``threads``, the jamming criterion
    ``jam_eta``/``jam_steps``, ``min_shear_rate``), ``chunk_steps`` (steps between the checks of
    interrupts and the clock) and ``max_wall_s`` (seconds of the call, then ``"wall_limit"``)."""

    engine: Mapping[str, object]
    chunk_steps: int = 200
    max_wall_s: float | None = None


@dataclass(frozen=True)
class Recording:
    """What the run keeps: a row every ``record_every`` of the protocol's clock; snapshots at
    ``snapshot_strains`` (sorted); the summary after ``transient`` (None: the protocol's
    default); with ``results`` (a path) everything written there, a checkpoint every
    ``checkpoint_every``, ``resume`` from the checkpoint stored there (``fresh``: a new run may
    replace a run stored at the point; without it, and without ``resume``, that is refused); a
    progress bar when ``progress``."""

    record_every: float
    snapshot_strains: tuple[float, ...] = ()
    transient: float | None = None
    checkpoint_every: float = 1.0
    results: str | None = None
    resume: bool = False
    progress: bool = True
    fresh: bool = False


@dataclass(frozen=True, eq=False)
class RunDescription:
    """One run, whole and checked (build it with :func:`describe`): ``physics``, ``numerics``,
    ``protocol`` (a :mod:`forcespace.protocols` object; :class:`~forcespace.protocols.StressControl`
    is the default path), ``strain`` (the end on the protocol's clock; a self-ending protocol's
    end is its own), ``recording`` and ``start`` (the packing or the given state), and ``seed``
    (the packing's seed, recorded in ``params``; 0 with a given state)."""

    physics: Physics
    numerics: Numerics
    protocol: object
    strain: float
    recording: Recording
    start: Packing | GivenState
    seed: int = 0

    @property
    def stress(self) -> float:
        """The imposed shear stress σ_xy (σ0; nominal under rate control), the physics'."""
        return self.physics.stress

    @property
    def phi(self) -> float:
        """The area fraction φ of the start state (the packing's; a given state's, computed)."""
        return self.start.phi

    @property
    def n(self) -> int:
        """The number of particles of the start state."""
        return self.start.n

    @property
    def default_path(self) -> bool:
        """Steady shear at the imposed stress: bitwise the path of a run without a protocol."""
        return isinstance(self.protocol, _protocols.StressControl)

    def engine_options(self) -> dict:
        """Every engine keyword with its value, in the engine's order."""
        merged = {**self.physics.engine, **self.numerics.engine, "record_every": self.recording.record_every}
        return {k: merged[k] for k in _params.ENGINE_KEYWORDS}

    def params(self) -> dict:
        """The parameters recorded with the run (``params`` of the results file)."""
        opts = self.engine_options()
        return dict(
            phi=self.phi,
            stress=self.stress,
            n=self.n,
            strain=self.strain,
            seed=self.seed,
            **{k: v for k, v in opts.items() if k not in NOT_RECORDED},
        )

    def check_engine(self) -> None:
        """The engine's own checks of this run (its parameters together and the box against the
        interaction range) on the start state (a placeholder of the packing's radii and box for
        a packing), without running."""
        self.start.check_engine(self.stress, self.engine_options())


def _strains(values) -> list:
    """``snapshot_strains`` as a list of its items: a sequence (list, tuple, array) of strains;
    a single number is one strain; None none. A string is refused as a whole (iterated,
    ``"0.005"`` was the strains ``'0'``, ``'.'``, …), as is anything else that is not a sequence."""
    if values is None:
        return []
    if isinstance(values, (str, bytes)):
        raise ParameterError(
            f"snapshot_strains must be a list of strains (numbers >= 0), got the string {values!r}; "
            f"e.g. snapshot_strains=[{values.strip() if isinstance(values, str) else '0.5'}]"
        )
    if isinstance(values, np.ndarray):
        return values.ravel().tolist()
    if isinstance(values, (int, float, np.integer, np.floating)) and not isinstance(values, bool):
        return [values]  # one strain
    try:
        return list(values)
    except TypeError:
        raise ParameterError(f"snapshot_strains must be a list of strains (numbers >= 0), got {values!r}") from None


def _check_results(results) -> None:
    """``results``: None (no file) or the path of a results file, a ``str`` or ``os.PathLike``;
    anything else, or an empty path, is a ParameterError (an int reached ``os.fspath`` as a raw
    TypeError when the run began; ``""`` is not the current directory)."""
    import os

    if results is None:
        return
    if not isinstance(results, (str, os.PathLike)):
        raise ParameterError(
            "results must be None or the path of a results file (a str or os.PathLike, e.g. 'run.h5'), "
            f"got {results!r} ({type(results).__name__})"
        )
    path = os.fspath(results)
    if not isinstance(path, str):
        raise ParameterError(f"results must be a str or os.PathLike path (e.g. 'run.h5'), got the bytes {path!r}")
    if not path:
        raise ParameterError("results = '': the path of the results file is empty (name a file, e.g. run.h5)")


def _refuse_unused(protocol, positions, strain: float, n, seed, start_options: dict) -> None:
    """ParameterError naming an option given that this run does not use: ``strain`` under a
    protocol that ends itself, a given state's ``start_options`` without ``positions``, the
    packing's ``n`` and ``seed`` with them."""
    if ends_itself(protocol):
        if strain != DEFAULTS["strain"]:  # a number by now
            raise ParameterError(
                f"strain = {strain:g} is not used by protocol {protocol.kind!r}, which ends the run itself "
                f"(at {protocol.end(strain):g} on its clock): leave strain out"
            )
    if positions is None:
        for name, value in start_options.items():
            if value is not None and not (name == "shear_offset" and value == DEFAULTS["shear_offset"]):
                raise ParameterError(
                    f"{name} is an option of a given start state (positions=...), not of a run from the engine's "
                    "packing (phi, n, seed), which would ignore it"
                )
        return
    given_n = np.shape(positions)[0] if np.ndim(positions) else None
    if n != DEFAULTS["n"] and not (isinstance(n, (int, np.integer)) and n == given_n):
        raise ParameterError(
            f"n = {n!r} is the size of the engine's packing, not used with positions ({given_n} given): leave n out"
        )
    if seed != DEFAULTS["seed"]:
        raise ParameterError(
            f"seed = {seed!r} is the seed of the engine's packing, not used with positions: leave it out"
        )


def describe(
    phi=None,
    stress=10.0,
    n=2000,
    strain=20.0,
    seed=0,
    *,
    positions=None,
    radii=None,
    box=None,
    shear_offset=0.0,
    start_strain=None,
    contacts=None,
    contact_forces=None,
    snapshot_strains=(),
    results=None,
    resume=False,
    fresh=False,
    checkpoint_every=1.0,
    transient=None,
    record_every=None,
    progress=None,
    chunk_steps=200,
    max_wall_s=None,
    protocol=None,
    kn=None,
    **engine,
) -> RunDescription:
    """The :class:`RunDescription` of ``simulate(...)`` with these keywords (the same names,
    meanings and defaults; ``kn`` is ``kn_fixed``; the rest are the engine's keywords), checked:
    ParameterError naming the first parameter that is wrong or that the run would not use.

    Start state: the engine's packing of ``n`` particles (2 ≤ n ≤ 10⁶ and the size bound,
    :func:`~forcespace.run.size.check_size`) at area fraction ``phi`` (0 < φ ≤ 0.83; required)
    from the packing's ``seed`` (an integer in [0, 2⁶⁴)); or, with ``positions`` (n, 2) (a), a
    given state (:meth:`~forcespace.run.start.GivenState.checked`): ``radii`` (n,) (a), ``box``
    = (Lx, Ly) (a), the Lees–Edwards offset ``shear_offset`` Δ (a) and ``start_strain`` (default
    (Δ mod Lx)/Ly; must agree with Δ modulo Lx/Ly), ``phi`` then optional (computed; a value
    given must agree within :data:`~forcespace.run.start.PHI_MATCH_ATOL`), the tangential
    springs from ``contacts`` = (pairs (m, 2), stretch (m, 2) in a; a checkpoint's) or recovered
    from ``contact_forces`` = (non-affine velocities (n, 3): v_x − γ̇y, v_y in F0/(6πη0a) and
    ω + γ̇/2 in F0/(6πη0a²); the shear rate γ̇ in F0/(6πη0a²); pairs (m, 2); tangential
    contact forces (m, 2) in F0; a snapshot's, :func:`~forcespace.run.start.continuation`).
    ``n`` (unless it equals the positions' count) and ``seed`` are refused with ``positions``;
    the given state's options without them.

    Physics and numerics: ``stress`` σ_xy (σ0, > 0; nominal under rate control), ``kn`` the
    fixed normal stiffness k_n (F0/a; None: the engine's rule; not together with ``kn_fixed``),
    ``**engine`` the other engine keywords (:data:`forcespace.params.PARAMETERS`: ranges and
    units; None or absent: the engine's default). On the default path with k_n adapted
    (``min_overlap`` > 0) and no ``stiffness_freeze_strain`` given, k_n freezes at the end of
    the transient. ``chunk_steps`` (an integer ≥ 1): engine steps between the checks of
    interrupts and the clock; ``max_wall_s`` (seconds, > 0; None: no limit): the run then ends
    with ``"wall_limit"``.

    The run and its recording, on the protocol's clock (strain for steady shear): ``protocol``
    (a :mod:`forcespace.protocols` object; None: :class:`~forcespace.protocols.StressControl`,
    steady shear at ``stress``), the end ``strain`` (> 0, beyond the start state's strain; the
    absolute value, not an increment; refused unless left at its default under a protocol that
    ends itself), rows every ``record_every`` (> 0; None: the engine's 0.01, or the protocol's
    ``default_record_every()``), snapshots at ``snapshot_strains`` (a sequence of values ≥ 0
    between the start and ``strain``, or a single number; sorted), the summary after
    ``transient`` (≥ 0 and < ``strain``; None: the first third of the run from its start,
    :func:`forcespace.trajectory.default_transient`), the results file ``results`` (a str or
    ``os.PathLike`` path; None: none) with a checkpoint every ``checkpoint_every`` (> 0),
    ``resume`` (continue the run stored there), ``fresh`` (replace it), and a progress bar when
    ``progress`` (None: only when stderr is a terminal, :func:`forcespace._progress.show_progress`).

    Length: about 130 lines, the checks in the order :func:`forcespace.simulate` has always made
    them (the first error named is the same), each a line or two."""
    proto = _protocols.StressControl() if protocol is None else protocol
    if not isinstance(proto, _protocols._Protocol):
        raise ParameterError(
            f"protocol must be one of forcespace.protocols' StressControl, RateControl, Reversal, Oscillation, "
            f"Ramp, got {protocol!r}"
        )
    default_path = isinstance(proto, _protocols.StressControl)
    if record_every is None and not default_path:
        record_every = proto.default_record_every()
    table = _params.PARAMETERS
    stress = check_number("stress", stress, table["stress"].contains, table["stress"].range_text)
    strain = check_number("strain", strain, lambda v: v > 0, "strain > 0")
    given = dict(radii=radii, box=box, shear_offset=shear_offset, start_strain=start_strain)
    _refuse_unused(proto, positions, strain, n, seed, dict(given, contact_forces=contact_forces))
    checkpoint_every = check_number("checkpoint_every", checkpoint_every, lambda v: v > 0, "checkpoint_every > 0")
    _check_results(results)
    if max_wall_s is not None:
        max_wall_s = check_number("max_wall_s", max_wall_s, lambda v: v > 0, "max_wall_s > 0 (seconds)")
    snap_at = sorted(
        check_number("snapshot_strains", s, lambda v: v >= 0, "each >= 0") for s in _strains(snapshot_strains)
    )
    if snap_at and snap_at[-1] > strain:
        raise ParameterError(
            f"snapshot_strains: {snap_at[-1]:g} is beyond the end of the run (strain = {strain:g}); "
            "the snapshots are taken at strains up to it"
        )
    if transient is not None:
        transient = check_number("transient", transient, lambda v: v >= 0, "transient >= 0")
        if transient >= strain:
            raise ParameterError(
                f"transient = {transient:g} must be below the end of the run (strain = {strain:g}): "
                "the steady state is the strain after it"
            )
    if isinstance(proto, _protocols.Reversal) and proto.at[-1] >= proto.end(strain):
        import warnings

        late = ", ".join(f"{x:g}" for x in proto.at if x >= proto.end(strain))
        warnings.warn(
            f"reversal strains {late} are not before the end of this run (strain = {strain:g}): they happen "
            "only if the run is resumed to a larger strain",
            stacklevel=3,
        )
    if isinstance(chunk_steps, bool) or not isinstance(chunk_steps, (int, np.integer)) or chunk_steps < 1:
        raise ParameterError(f"chunk_steps must be an integer >= 1 (steps between checks), got {chunk_steps!r}")
    if kn is not None and engine.get("kn_fixed") is not None:
        raise ParameterError(
            f"kn = {kn!r} and kn_fixed = {engine['kn_fixed']!r}: give one of them (the same parameter)"
        )
    # ``kn`` is the public name of ``kn_fixed``: either may be given (not both, above), and an
    # error names the one given (``kn`` for ``kn=``, ``--kn``, a TOML ``kn``)
    kn_fixed = _params.check("kn_fixed", kn, label="kn") if kn is not None else engine.get("kn_fixed")
    opts = engine_options(dict(engine, kn_fixed=kn_fixed, record_every=record_every))
    if positions is None:
        start = Packing.checked(n, phi, seed)
    else:
        start = GivenState.checked(
            positions,
            radii,
            box,
            shear_offset=shear_offset,
            start_strain=start_strain,
            phi=phi,
            contacts=contacts,
            contact_forces=contact_forces,
        )
        if strain <= start.strain and not ends_itself(proto):
            raise ParameterError(f"strain = {strain:g} must be beyond the start of the run (strain {start.strain:g})")
        if snap_at and snap_at[0] < start.strain - 1e-12:
            raise ParameterError(
                f"snapshot_strains: {snap_at[0]:g} is before the start of the run (strain {start.strain:g})"
            )
    if (
        default_path
        and opts["kn_fixed"] is None
        and opts["min_overlap"] > 0
        and opts["stiffness_freeze_strain"] is None
    ):
        # The stiffness rule adapts during the transient and keeps k_n fixed over the averaging
        # window (docs/simulator.md, "Stiffness").
        opts["stiffness_freeze_strain"] = (
            float(transient) if transient is not None else default_transient(strain, float(start.strain))
        )
    if contacts is not None and positions is None:
        raise ParameterError("contacts (pairs, stretch) can only be given with positions")
    desc = RunDescription(
        physics=Physics(stress, MappingProxyType({k: opts[k] for k in opts if k in PHYSICS_KEYWORDS})),
        numerics=Numerics(
            MappingProxyType({k: opts[k] for k in opts if k in NUMERICS_KEYWORDS}),
            int(chunk_steps),
            max_wall_s,
        ),
        protocol=proto,
        strain=strain,
        recording=Recording(
            opts["record_every"],
            tuple(snap_at),
            transient,
            checkpoint_every,
            results,
            bool(resume),
            show_progress(progress),
            bool(fresh),
        ),
        start=start,
        seed=int(seed),
    )
    if positions is None:  # the engine's checks on the packing's box, before packing (cheap)
        desc.check_engine()
    return desc
