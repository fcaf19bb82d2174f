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

Length: about 690 lines, one run of the engine — its input checks (the engine's table,
:mod:`forcespace.params`; ``check_only``), any starting state, the stepping loop with snapshots
and checkpoints, resume (with its record grid) and :func:`continue_from` share the run's state. The objects are in
:mod:`forcespace.trajectory`, the records in :mod:`forcespace.store.simulation`.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np

from . import _core
from . import params as _params
from . import protocols as _protocols
from .averages import block_average
from .errors import ParameterError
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
    "block_average",
    "steady_state_summary",
    "engine_options",
]

#: Largest area fraction of the random packing generator (the engine's, ``forcespace.params``).
PHI_MAX = _params.PHI_MAX

#: How far a ``phi`` given with ``positions`` may be from their area fraction (absolute).
PHI_MATCH_ATOL = 1e-6

#: Engine keywords that cannot change the results (bitwise identical for any value): passed to
#: the engine but not recorded in ``params``.
NOT_RECORDED = ("threads",)


def _check_number(name, value, ok, allowed):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number ({allowed}), got {value!r}") from None
    if not math.isfinite(v) or not ok(v):
        raise ParameterError(f"{name} = {value!r} is out of range: {allowed}")
    return v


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


def _validated_positions(positions, radii, box, shear_offset=0.0, start_strain=None):
    for name, value in (("positions", positions), ("radii", radii)):
        if value is not None and np.iscomplexobj(value):
            raise ParameterError(f"{name} must be real numbers (a), got complex values")
    pos = np.ascontiguousarray(np.asarray(positions, dtype=np.float64))
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ParameterError(f"positions must have shape (n, 2), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ParameterError("positions must be finite")
    if radii is None:
        raise ParameterError("radii must be given with positions")
    rad = np.ascontiguousarray(np.asarray(radii, dtype=np.float64))
    if rad.shape != (pos.shape[0],):
        raise ParameterError(f"radii must have shape ({pos.shape[0]},), got {rad.shape}")
    if not np.all(np.isfinite(rad)) or not np.all(rad > 0):
        raise ParameterError("radii must be finite and > 0")
    if box is None:
        raise ParameterError("box = (Lx, Ly) must be given with positions")
    try:
        lx, ly = (_check_number("box", b, lambda v: v > 0, "Lx, Ly > 0") for b in box)
    except (TypeError, ValueError) as e:
        raise ParameterError(f"box must be (Lx, Ly) with Lx, Ly > 0: {e}") from None
    offset = _check_number("shear_offset", shear_offset, lambda v: True, "a finite length (a)")
    strain0 = (offset % lx) / ly
    if start_strain is not None:
        g = _check_number("start_strain", start_strain, lambda v: v >= 0, "start_strain >= 0")
        mismatch = abs(((g * ly - offset + 0.5 * lx) % lx) - 0.5 * lx)
        if mismatch > 1e-6 * lx:
            raise ParameterError(
                f"start_strain = {g!r} does not match shear_offset = {offset!r}: the Lees-Edwards "
                f"offset of strain {g} is {(g * ly) % lx:.6g} (mod Lx = {lx:g})"
            )
        strain0 = g
    cell = _core.Cell.lees_edwards(lx, ly, strain0)
    cut = min(2.0 * rad.max(), cell.max_cutoff)
    i, j, _d, r, _o = cell.pairs_within(pos, cut)
    gap = (2.0 * r / (rad[i] + rad[j]) - 2.0) if r.size else np.zeros(0)
    if gap.size and gap.min() <= -1.0:
        k = int(np.argmin(gap))
        raise ParameterError(
            f"positions: particles {int(i[k])} and {int(j[k])} overlap by a reduced gap {gap[k]:.3f} "
            "(allowed: > -1, i.e. the centres outside each other's mean radius)"
        )
    wrapped, _ = cell.wrap(pos, True)
    return wrapped, rad, lx, ly, strain0


def _packing_radii_and_box(n: int, phi: float) -> tuple[np.ndarray, float]:
    """The radii and the square box's side of the engine's packing of ``n`` particles at ``phi``
    (``bidisperse_radii`` and ``box_side`` in rust/suspension/src/packing.rs: radii 1 and 1.4,
    equal area per species), without packing them (``simulate(check_only=True)``)."""
    n_small = math.floor(n * 1.96 / 2.96 + 0.5)
    radii = np.where(np.arange(n) < n_small, 1.0, 1.4)
    return radii, math.sqrt(float(np.sum(np.pi * radii**2)) / phi)


def _check_packing_box(stress: float, n: int, phi: float, opts: dict) -> None:
    """The engine's checks of a run from the packing of ``n`` particles at ``phi`` (its
    parameters together, and the box against the interaction range) on a placeholder state of
    the packing's radii and box. A box too small for the interaction range raises a
    :class:`~forcespace.errors.ParameterError` that names the smallest ``n`` at this φ (the box
    side grows as √n)."""

    def check(k: int) -> None:
        rad, side = _packing_radii_and_box(k, phi)
        _core.Suspension(stress, np.zeros((k, 2)), rad, side, side, strain=0.0, **opts)

    try:
        check(n)
    except ParameterError as e:
        if not str(e).startswith(f"n = {n}: the box"):
            raise
        smallest = None
        for k in range(n + 1, n + 100_000):
            try:
                check(k)
            except ParameterError:
                continue
            smallest = k
            break
        hint = f": at phi = {phi:g} the smallest is n = {smallest}" if smallest is not None else ""
        raise ParameterError(f"{e}{hint}") from None


def _snapshot_from(d: dict, stress: float, mu_f: float, repulsion: bool) -> Snapshot:
    forces = {"contact_normal": d["contact_normal"], "lubrication": d["lubrication"]}
    if mu_f > 0:
        forces["contact_tangential"] = d["contact_tangential"]
    if repulsion:
        forces["repulsion"] = d["repulsion"]
    return Snapshot.from_arrays(
        d["positions"],
        d["radii"],
        d["cell"],
        d["pairs"],
        forces,
        d["contact_state"],
        velocities=d["velocities"],
        angular_velocities=d["angular_velocities"],
        contact_dashpot=d["dashpot"],
        strain=d["strain"],
        shear_rate=d["shear_rate"],
        stress=stress,
        meta={"source": "forcespace.simulate"},
    )


class _RecordGrid:
    """The engine's record rule (``Simulation::advance`` in rust/suspension/src/sim.rs): a row is
    the state at the start of the first step whose strain is at or past the next multiple, which
    then moves past that strain by whole ``every``. The engine starts its grid at the strain it
    is constructed at; a resumed run must go on with the grid of its stored rows instead (else it
    records the resumed state, off the grid, next to the last row, and every row after it is
    shifted): :meth:`after` replays the rule over the stored rows, and the engine is constructed
    with the next multiple (``next_record``)."""

    def __init__(self, next_record: float, every: float):
        self.next = float(next_record)
        self.every = float(every)

    def _take(self, s0: float) -> bool:
        if s0 < self.next - 1e-12:
            return False
        if self.next <= s0 + 1e-12:
            self.next += (math.floor((s0 + 1e-12 - self.next) / self.every) + 1.0) * self.every
        return True

    @classmethod
    def after(cls, strains, every: float) -> _RecordGrid:
        """The grid after the stored rows ``strains`` (the first row is the run's start)."""
        grid = cls(strains[0], every)
        for s0 in strains:
            grid._take(float(s0))
        return grid


def _concat(a: dict, b: dict) -> dict:
    if not a:
        return {k: np.asarray(v) for k, v in b.items()}
    return {k: np.concatenate([np.asarray(a[k]), np.asarray(b[k])]) for k in a}


def simulate(
    phi=None,
    stress=10.0,
    n=2000,
    strain=20.0,
    seed=0,
    *,
    positions=None,
    radii=None,
    box=None,
    snapshot_strains=(),
    results=None,
    resume=False,
    checkpoint_every=1.0,
    transient=None,
    record_every=None,
    integrator=None,
    disp_max=None,
    mu_f=None,
    repulsion=None,
    lambda_=None,
    delta=None,
    h_max=None,
    kt_ratio=None,
    kn=None,
    kn_initial=None,
    max_overlap=None,
    dt_max=None,
    skin=None,
    jam_eta=None,
    jam_steps=None,
    progress=True,
    chunk_steps=200,
    dashpot=None,
    contact_relaxation_time=None,
    dt_rule=None,
    rotation_stresslet=None,
    threads=None,
    min_shear_rate=None,
    max_wall_s=None,
    shear_offset=0.0,
    start_strain=None,
    contacts=None,
    contact_forces=None,
    check_only=False,
    protocol=None,
    **engine,
) -> SimulationResult | None:
    """Run a stress-controlled simulation up to ``strain`` and return a :class:`SimulationResult`.

    Configuration: a seeded random non-overlapping bidisperse packing of ``n`` particles (radii
    1 and 1.4, equal area per species) at area fraction ``phi`` (0 < φ ≤ 0.83), or any state:
    the user's ``positions`` (n, 2, real), ``radii`` and ``box = (Lx, Ly)`` (φ computed; a ``phi``
    given as well must agree within :data:`PHI_MATCH_ATOL`), with the
    Lees–Edwards ``shear_offset`` Δ (a; the +y image is shifted by Δ along x; the run starts at
    strain ``start_strain``, which must agree with Δ modulo Lx/Ly, default Δ/Ly) and overlapping
    pairs allowed (reduced gap > −1): they start as contacts whose
    tangential springs are unstretched, unless ``contacts = (pairs (m, 2), stretch (m, 2))``
    gives their stretch (a checkpoint's ``contact_pairs``/``contact_stretch``), or
    ``contact_forces = (velocities (n, 3), shear_rate, pairs (m, 2), tangential (m, 2))`` recovers
    it from a snapshot's tangential contact forces (of i on j, F0) at its non-affine velocities
    (``Ux − γ̇y, Uy, ω + γ̇/2``): the dashpot's part is recomputed and the rest is the spring
    (:func:`continue_from` does this for a snapshot with velocities).

    Every engine parameter defaults to the engine's value (None: ``Params::new`` in
    ``rust/suspension``; the table with ranges and units is :data:`forcespace.params.PARAMETERS`)
    and is checked against the engine's range before anything runs. Parameters the engine has
    beyond those named here are accepted as keywords (``**engine``).

    Physics parameters (defaults of the supplement): ``stress`` σ_xy in σ0 (> 0); ``delta``
    lubrication regularization; ``h_max`` lubrication range (reduced gap); ``repulsion`` on/off,
    ``lambda_`` its Debye length; ``mu_f`` friction (0: frictionless, no tangential springs);
    ``kt_ratio`` = k_t/k_n; stiffness: fixed ``kn`` (F0/a) or automatic (start ``kn_initial``,
    default the engine's at this stress, raised to keep the overlap ≤ ``max_overlap`` of the
    mean radius).
    Contact dashpot: ``dashpot="relaxation"`` (default; LF_DEM's contact relaxation time
    ``contact_relaxation_time`` t_r, 6πη0a²/F0: normal coefficient 4·k_n·t_r in place of
    1/(h + δ), tangential ln(1/δ), following the adapted k_n) or ``"lubrication"`` (the
    lubrication frozen at h = 0; 25× LF_DEM's normal damping at k_n = 1e4). Rotation term of the
    lubrication stresslet: ``rotation_stresslet="yh"`` (reciprocal theorem, default) or ``"ym"``
    (LF_DEM's).
    Numerics: ``integrator`` "pc" (predictor–corrector) or "euler"; ``disp_max`` (largest
    non-affine displacement and strain per step), ``dt_rule`` "lfdem" (default: non-affine
    translational and contact sliding speeds, LF_DEM's) or "rim" (rim speeds a|ω| too),
    ``dt_max``, ``skin`` (pattern skin, a); ``threads`` for the per-pair work (results are
    bitwise identical for any thread count).
    End conditions besides ``strain``: ``min_shear_rate`` (F0/(6πη0a²); 0 = off) ends a crawl
    as ``"stalled"``; ``max_wall_s`` (seconds of this call) ends it as ``"wall_limit"``.
    Shear jamming: the run ends with ``outcome = "jammed"`` after ``jam_steps`` consecutive steps
    with η_r = σ/γ̇ > ``jam_eta`` (or γ̇ ≤ 0).

    Output: time series every ``record_every`` strain; snapshots at ``snapshot_strains`` (first
    step at or past each); steady-state summary after ``transient`` (default: a third of the run,
    at least 1 strain unit when the run is longer than 2). With ``results`` (a path), everything
    is written under ``points/<φ, σ>/simulation/`` of the results file (docs/results-file.md),
    with a checkpoint every ``checkpoint_every`` strain; ``resume=True`` continues from the
    checkpoint stored there (the parameters of :data:`RESUME_FIXED` must equal the checkpoint's,
    else ``ValueError`` naming them; the numerics may change). Progress bar (tqdm) when ``progress``; Ctrl-C stops cleanly
    (``outcome = "interrupted"``), keeping and writing what was computed.

    Shear protocol (``protocol``, :mod:`forcespace.protocols`; default: steady shear at the
    imposed ``stress``, bitwise the path of a run without one): :class:`~forcespace.protocols.RateControl`
    (imposed γ̇; ``stress`` is then nominal: the point's name and the k_n default),
    :class:`~forcespace.protocols.Reversal`, :class:`~forcespace.protocols.Oscillation`,
    :class:`~forcespace.protocols.Ramp`. Under a protocol ``strain``, ``snapshot_strains``,
    ``checkpoint_every``, ``record_every`` and ``transient`` count the protocol's clock — the
    protocol strain Γ (strain along the imposed direction, which keeps growing through a
    reversal while the cell's strain goes back), or cycles of an oscillation — and the end is
    the protocol's (an oscillation's ``cycles``, a ramp's last step); the time series gains
    ``protocol_strain``, ``imposed_stress`` or ``imposed_shear_rate`` (and ``cycle``), the
    summary ``shear_stress``, and :attr:`SimulationResult.protocol` holds the protocol's own
    results (moduli, reversal transients, ramp steps), also stored under
    ``simulation/protocol/``. The protocol is stored with the run (``params["protocol"]``);
    ``resume=True`` refuses another one.

    Raises :class:`~forcespace.errors.ParameterError` (a ``ValueError``) naming the parameter
    for bad input; ``check_only=True`` does every check (the engine's own included: its
    parameters together and the box against the interaction range, on a placeholder state of
    the engine's radii and box, without the packing) and returns None without running.
    """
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
    stress = _check_number("stress", stress, table["stress"].contains, table["stress"].range_text)
    strain = _check_number("strain", strain, lambda v: v > 0, "strain > 0")
    checkpoint_every = _check_number("checkpoint_every", checkpoint_every, lambda v: v > 0, "checkpoint_every > 0")
    if max_wall_s is not None:
        max_wall_s = _check_number("max_wall_s", max_wall_s, lambda v: v > 0, "max_wall_s > 0 (seconds)")
    snap_at = sorted(_check_number("snapshot_strains", s, lambda v: v >= 0, "each >= 0") for s in snapshot_strains)
    if snap_at and snap_at[-1] > strain:
        raise ParameterError(
            f"snapshot_strains: {snap_at[-1]:g} is beyond the end of the run (strain = {strain:g}); "
            "the snapshots are taken at strains up to it"
        )
    if transient is not None:
        transient = _check_number("transient", transient, lambda v: v >= 0, "transient >= 0")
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
            stacklevel=2,
        )
    if isinstance(chunk_steps, bool) or not isinstance(chunk_steps, (int, np.integer)) or chunk_steps < 1:
        raise ParameterError(f"chunk_steps must be an integer >= 1 (steps between checks), got {chunk_steps!r}")
    if kn is not None and engine.get("kn_fixed") is not None:
        raise ParameterError(
            f"kn = {kn!r} and kn_fixed = {engine['kn_fixed']!r}: give one of them (the same parameter)"
        )
    opts = engine_options(
        dict(
            engine,
            delta=delta,
            h_max=h_max,
            repulsion=repulsion,
            lambda_=lambda_,
            mu_f=mu_f,
            kt_ratio=kt_ratio,
            kn_fixed=kn,
            kn_initial=kn_initial,
            max_overlap=max_overlap,
            integrator=integrator,
            disp_max=disp_max,
            dt_max=dt_max,
            skin=skin,
            jam_eta=jam_eta,
            jam_steps=jam_steps,
            record_every=record_every,
            dashpot=dashpot,
            contact_relaxation_time=contact_relaxation_time,
            dt_rule=dt_rule,
            rotation_stresslet=rotation_stresslet,
            threads=threads,
            min_shear_rate=min_shear_rate,
        )
    )
    record_every = opts["record_every"]
    if positions is None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise ParameterError(f"n must be an integer ({table['n'].range_text}), got {n!r}")
        if not table["n"].contains(n):
            raise ParameterError(f"n = {n} is out of range: {table['n'].range_text}")
        check_size(int(n), announce=bool(progress) and not check_only)
        if phi is None:
            raise ParameterError(f"phi must be given ({table['phi'].range_text}) unless positions are")
        phi = _check_number("phi", phi, table["phi"].contains, table["phi"].range_text)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
            raise ParameterError(f"seed must be an integer in [0, 2^64), got {seed!r}")
    else:
        pos, rad, lx, ly, strain0 = _validated_positions(positions, radii, box, shear_offset, start_strain)
        if pos.shape[0] < 2:
            raise ParameterError(f"n = {pos.shape[0]} is out of range: {table['n'].range_text}")
        phi_given = phi
        phi = float(np.pi * np.sum(rad**2) / (lx * ly))
        if not 0 < phi < 1:
            raise ParameterError(f"phi = {phi} (from positions, radii, box) is out of range: 0 < phi < 1")
        if phi_given is not None:
            given = _check_number("phi", phi_given, lambda v: True, "an area fraction")
            if abs(given - phi) > PHI_MATCH_ATOL:
                raise ParameterError(
                    f"phi = {given:g} disagrees with the positions, radii and box given (their area fraction "
                    f"is {phi:.6g}): with positions phi is computed, give phi = None (or their value)"
                )
        n = pos.shape[0]
        check_size(int(n), announce=bool(progress) and not check_only)
        if strain <= strain0:
            raise ParameterError(f"strain = {strain:g} must be beyond the start of the run (strain {strain0:g})")
        if snap_at and snap_at[0] < strain0 - 1e-12:
            raise ParameterError(
                f"snapshot_strains: {snap_at[0]:g} is before the start of the run (strain {strain0:g})"
            )
    if (
        default_path
        and opts["kn_fixed"] is None
        and opts["min_overlap"] > 0
        and opts["stiffness_freeze_strain"] is None
    ):
        # The stiffness rule adapts during the transient and keeps k_n fixed over the averaging
        # window (docs/simulator.md, "Stiffness").
        opts["stiffness_freeze_strain"] = float(transient) if transient is not None else default_transient(strain)
    params = dict(
        phi=phi,
        stress=stress,
        n=int(n),
        strain=strain,
        seed=int(seed),
        **{k: v for k, v in opts.items() if k not in NOT_RECORDED},
    )
    stored_protocol = None
    cpairs, cstretch = None, None
    if contacts is not None:
        if positions is None:
            raise ParameterError("contacts (pairs, stretch) can only be given with positions")
        try:
            cpairs = np.ascontiguousarray(np.asarray(contacts[0], dtype=np.int64).reshape(-1, 2))
            cstretch = np.ascontiguousarray(np.asarray(contacts[1], dtype=np.float64).reshape(-1, 2))
        except (TypeError, ValueError, IndexError) as e:
            raise ParameterError(f"contacts must be (pairs (m, 2) int, stretch (m, 2) float): {e}") from None

    if positions is None:  # the engine's checks on the packing's box, before packing (cheap)
        _check_packing_box(stress, int(n), phi, opts)
    if check_only:
        if positions is not None:
            _core.Suspension(stress, pos, rad, lx, ly, strain=strain0, **opts)  # the engine's checks
        return None
    if results is not None:
        from . import io

        io.check_writable(results)  # before the run, not after it
    timeseries: dict = {}
    state = None
    snapshots: list = []
    stored_strain = None  # the strain the stored run was asked for
    if resume:
        if results is None:
            raise ParameterError("resume=True needs results (the path of the results file holding the checkpoint)")
        timeseries, state, snapshots = _read_checkpoint(results, phi, stress)
        if state is not None:
            stored = state.pop("params", None)
            stored_strain = (stored or {}).get("strain")
            _check_resume_params(stored, params, results)
            stored_protocol = _resume_protocol(stored, proto, results)
    replace = state is None  # a new run replaces whatever the point held (one run per group)
    # A resumed steady run keeps the record grid of the rows already stored (see _RecordGrid); a
    # protocol's engine adds its own rows (ramp steps, reversal), so its grid restarts there.
    grid = (
        None
        if state is None or not timeseries or not default_path
        else _RecordGrid.after(timeseries["strain"], record_every)
    )
    if state is None:
        if positions is None:
            pk = _packing(int(n), phi, int(seed), progress)
            pos, rad, lx, ly = pk["positions"], pk["radii"], pk["l"], pk["l"]
        state = dict(
            positions=pos,
            radii=rad,
            lx=lx,
            ly=ly,
            strain=0.0 if positions is None else strain0,
            time=0.0,
            step=0,
            kn=None,
            contact_pairs=cpairs,
            contact_stretch=cstretch,
        )
    proto = stored_protocol or proto.resolved(float(state["time"]), float(state["strain"]))
    proto_kw = {}
    if not default_path:
        params["protocol"] = proto.describe()
        proto_kw = dict(protocol=proto.engine(stress=stress), protocol_strain=state.get("protocol_strain"))
    end = proto.end(strain)
    sim = _core.Suspension(
        stress,
        state["positions"],
        state["radii"],
        state["lx"],
        state["ly"],
        strain=state["strain"],
        time=state["time"],
        step=int(state["step"]),
        kn=state["kn"],
        contact_pairs=state["contact_pairs"],
        contact_stretch=state["contact_stretch"],
        carry=state.get("carry"),
        pattern_pairs=state.get("pattern_pairs"),
        pattern_disp=state.get("pattern_disp"),
        pattern_strain=state.get("pattern_strain"),
        next_record=None if grid is None else grid.next,
        **proto_kw,
        **opts,
    )
    if contact_forces is not None and int(state["step"]) == 0 and state["contact_stretch"] is None:
        try:
            v_na, g_snap, fpairs, ftan = contact_forces
            sim.set_stretch_from_forces(
                np.ascontiguousarray(np.asarray(v_na, dtype=np.float64).reshape(-1, 3)),
                float(g_snap),
                np.ascontiguousarray(np.asarray(fpairs, dtype=np.int64).reshape(-1, 2)),
                np.ascontiguousarray(np.asarray(ftan, dtype=np.float64).reshape(-1, 2)),
            )
        except (TypeError, ValueError) as e:
            raise ParameterError(
                f"contact_forces must be (velocities (n, 3), shear_rate, pairs (m, 2), tangential (m, 2)): {e}"
            ) from None
    clock0 = sim.clock  # = the strain of a steady run
    # Asked for less than the stored run was (its last step always passes its own end a little:
    # a rerun with the same strain goes on as before, recomputing the summary).
    stored_end = proto.end(float(stored_strain)) if stored_strain is not None else end
    tol = 1e-9 * max(1.0, abs(end))
    if not replace and clock0 > end + tol and end < stored_end - tol:
        return _beyond_the_end(results, phi, stress, clock0, end, proto)
    snap_at = [
        s
        for s in snap_at
        if s >= clock0 - 1e-12 and not any(abs(_snapshot_clock(x) - s) < record_every for x in snapshots)
    ]

    bar = None
    if progress:
        try:
            from tqdm.auto import tqdm

            bar = tqdm(
                total=round(end, 6),
                initial=round(min(clock0, end), 6),
                desc=f"phi={phi:.3f} sigma={stress:g}",
                bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                + ("cycle" if proto.clock_column() == "cycle" else "strain")
                + " {n:.3f}/{total:.3f} [{elapsed}<{remaining}{postfix}]",
                leave=True,
            )
        except ImportError:  # pragma: no cover
            bar = None
    outcome = "finished"
    t0 = _time.perf_counter()
    step0 = int(state["step"])
    next_ckpt = clock0 + checkpoint_every
    try:
        while True:
            cur = sim.clock
            if cur >= end:
                break
            target = min([end, next_ckpt] + [s for s in snap_at if s > cur - 1e-15])
            out = sim.advance(target, int(chunk_steps))
            timeseries = _concat(timeseries, sim.take_records())
            while snap_at and sim.clock >= snap_at[0]:
                snap = _snapshot_from(sim.snapshot(), stress, opts["mu_f"], opts["repulsion"])
                if not default_path:
                    snap.meta["clock"] = float(sim.clock)
                snapshots.append(snap)
                snap_at.pop(0)
            if bar is not None:  # the clock shown never passes the end (tqdm would warn)
                el = _time.perf_counter() - t0
                # the postfix first, without a refresh: one display per update (a bar written to a
                # file showed every update twice); at the end the bar's close shows it, once
                bar.set_postfix(steps_per_s=f"{(sim.state()['step'] - step0) / max(el, 1e-9):.0f}", refresh=False)
                if sim.clock >= end:
                    bar.n = round(end, 6)
                else:
                    bar.update(max(0.0, min(sim.clock, end) - bar.n))
            if out in ("jammed", "stalled"):
                outcome = out
                break
            if max_wall_s is not None and _time.perf_counter() - t0 >= max_wall_s:
                outcome = "wall_limit"
                break
            if sim.clock >= next_ckpt:  # a checkpoint is due (written only with a results file)
                if results is not None:
                    _write(
                        results,
                        phi,
                        stress,
                        params,
                        timeseries,
                        _state(sim, default_path),
                        snapshots,
                        None,
                        "running",
                        replace=replace,
                    )
                    replace = False  # the group is this run's from now on
                next_ckpt = sim.clock + checkpoint_every
    except KeyboardInterrupt:
        outcome = "interrupted"
        timeseries = _concat(timeseries, sim.take_records())
    finally:
        if bar is not None:
            bar.close()
    wall = _time.perf_counter() - t0
    ckpt = _state(sim, default_path)
    if transient is None:
        transient = default_transient(end) if default_path else proto.default_transient(end)
    if default_path:
        summary = (
            steady_state_summary(timeseries, float(transient))
            if timeseries
            else {"transient": float(transient), "n_rows": 0}
        )
    else:
        summary, proto_results = _protocol_summary(proto, timeseries, float(transient), opts["integrator"])
    summary["outcome"] = outcome
    summary["final_strain"] = float(ckpt["strain"])
    summary["steps"] = int(ckpt["step"])
    summary["max_overlap"] = float(np.max(timeseries["max_overlap"])) if timeseries else float("nan")
    summary["kn_final"] = float(ckpt["kn"])
    summary.update(
        _stiffness_summary(timeseries, float(transient), proto.clock_column() if not default_path else "strain")
    )
    sps = (int(ckpt["step"]) - step0) / wall if wall > 0 else float("nan")
    summary["steps_per_second"] = sps
    if not default_path:
        summary["final_protocol_strain"] = float(sim.protocol_strain)
        summary["final_clock"] = float(sim.clock)
    res = SimulationResult(
        timeseries,
        summary,
        snapshots,
        outcome,
        ckpt,
        params,
        sps,
        wall,
        meta={"timings_s": dict(zip(TIMING_PARTS, sim.timings()[0])), "symbolic_analyses": sim.timings()[1]},
    )
    if not default_path:
        res.protocol = {"description": proto.describe(), **proto_results}
    if results is not None:
        _write(
            results,
            phi,
            stress,
            params,
            timeseries,
            ckpt,
            snapshots,
            summary,
            outcome,
            replace=replace,
            protocol=None if default_path else res.protocol,
        )
    return res


#: Memory a simulation holds per particle (bytes): its pattern pairs' blocks (~4 pairs per
#: particle, ~1 KB each) and the Cholesky factor (~12–20 3×3 blocks per particle), measured
#: at N = 500 and 2000 (docs/reliability.md, "Size").
BYTES_PER_PARTICLE = 10_000
#: Wall seconds of one step per particle on one core at N = 2000 (8.3 ms/step; the
#: factorization's fill grows it slowly with N: a lower bound for larger N).
STEP_SECONDS_PER_PARTICLE = 4.2e-6


def size_estimate(n: int) -> tuple[float, float]:
    """``(bytes, seconds per step)`` a run of ``n`` particles needs, roughly (lower bounds for
    n ≫ 2000)."""
    return BYTES_PER_PARTICLE * n, STEP_SECONDS_PER_PARTICLE * n


def _available_memory() -> float | None:
    """Bytes of memory available now (Linux: MemAvailable), or None where unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def check_size(n: int, *, announce: bool = True) -> None:
    """Refuses (``ParameterError``) a run of ``n`` particles whose estimated memory exceeds the
    memory available now, and for ``n`` ≥ 20000 prints the estimate (memory, seconds per step)
    to stderr first when ``announce``."""
    mem, per_step = size_estimate(n)
    avail = _available_memory()
    if avail is not None and mem > avail:
        raise ParameterError(
            f"n = {n}: a run needs about {mem / 2**30:.1f} GiB of memory and {avail / 2**30:.1f} GiB are available; "
            "use fewer particles"
        )
    if announce and n >= 20_000:
        import sys

        print(
            f"forcespace: n = {n} needs about {mem / 2**30:.2f} GiB and {per_step:.2g} s per step "
            f"(~{per_step * 4e4 / 3600:.2g} h per strain unit at 4·10⁴ steps per strain)",
            file=sys.stderr,
        )


def _packing(n: int, phi: float, seed: int, progress: bool) -> dict:
    """The engine's random packing, with a progress bar of its growth stages when ``progress``
    (a Ctrl-C or SIGTERM stops it at once: the engine delivers signals while it packs)."""
    bar = None
    cb = None
    if progress:
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - tqdm is a dependency
            tqdm = None
        if tqdm is not None:

            def cb(stage, stages):
                nonlocal bar
                if bar is None:
                    bar = tqdm(total=stages, desc=f"packing N = {n} at φ = {phi:g}", unit="stage", leave=False)
                bar.n = stage
                bar.refresh()

    try:
        return _core.random_packing(n, phi, seed, progress=cb)
    finally:
        if bar is not None:
            bar.close()


def _beyond_the_end(path, phi, stress, clock, end, proto) -> SimulationResult:
    """A resumed run whose checkpoint is already past the ``end`` asked for (a finished run
    rerun with a shorter ``strain``): nothing is run and the file is left as it is (its
    summary, over its own transient, is not recomputed); a warning says so. Returns the stored
    records (``meta["unchanged"] = True``)."""
    import warnings

    from . import io, store

    with io.open_results(path, "r") as f:
        res = store.read_simulation(io.point_group(f, phi, stress))
    res.meta["unchanged"] = True
    res.summary.setdefault("final_strain", float(res.checkpoint.get("strain", float("nan"))))
    res.summary.setdefault("steps", int(res.checkpoint.get("step", 0)))
    what = "cycle" if proto.clock_column() == "cycle" else "strain"
    warnings.warn(
        f"{path}: point {io.point_name(phi, stress)} already holds a run to {what} {clock:.4g} "
        f"({res.outcome or 'no outcome'}), beyond the {what} {end:g} asked for: nothing was run and the file "
        f"is left unchanged (its summary is the stored one); ask for {what} >= {clock:.4g} to continue it, "
        "or start afresh (resume=False, forcespace simulate --fresh)",
        stacklevel=3,
    )
    return res


def _stiffness_summary(timeseries: dict, transient: float, clock: str = "strain") -> dict:
    """The stiffness over the averaging window (rows with ``clock`` ≥ ``transient``): ``kn_steady``
    (F0/a, its value at the window's first row), ``kn_changes_steady`` (how many times it changed
    inside the window: 0 when the stiffness rule froze it at the transient, as it does by
    default) and ``max_overlap_steady`` (the largest overlap there, reduced: a fraction of the
    pair's mean radius)."""
    if not timeseries or clock not in timeseries:
        return {}
    keep = np.asarray(timeseries[clock]) >= transient
    if not keep.any():
        return {}
    kn = np.asarray(timeseries["kn"])[keep]
    return {
        "kn_steady": float(kn[0]),
        "kn_changes_steady": int(np.count_nonzero(np.diff(kn))),
        "max_overlap_steady": float(np.max(np.asarray(timeseries["max_overlap"])[keep])),
    }


def _state(sim, default_path: bool) -> dict:
    """The checkpoint state; under a protocol with its protocol strain Γ."""
    st = sim.state()
    if not default_path:
        st["protocol_strain"] = float(sim.protocol_strain)
    return st


def _snapshot_clock(snap) -> float:
    """The protocol clock a snapshot was taken at (its strain for a steady run)."""
    return float(snap.meta.get("clock", snap.strain)) if isinstance(snap.meta, dict) else float(snap.strain)


def _protocol_summary(proto, timeseries: dict, transient: float, integrator: str) -> tuple[dict, dict]:
    """The steady-state summary over rows whose protocol clock is ≥ ``transient`` (and the
    mean shear stress, measured under rate control), and the protocol's own results."""
    if not timeseries:
        return {"transient": transient, "n_rows": 0}, {}
    clocked = dict(timeseries, strain=timeseries[proto.clock_column()])
    summary = steady_state_summary(clocked, transient)
    keep = np.asarray(clocked["strain"]) >= transient
    summary["shear_stress"], summary["shear_stress_err"] = (
        block_average(np.asarray(timeseries["shear_stress"])[keep]) if keep.any() else (float("nan"),) * 2
    )
    return summary, proto.analyse(timeseries, transient, integrator)


def _resume_protocol(stored_params, proto, path):
    """The stored protocol when ``proto`` is the same one (its start filled in from the stored
    one), else ParameterError: a resumed run keeps its protocol."""
    stored = _protocols.from_description((stored_params or {}).get("protocol"))
    mine = proto
    if type(mine) is type(stored):
        fill = {k: getattr(stored, k) for k in ("start", "start_time") if getattr(mine, k, 0) is None}
        if fill:
            from dataclasses import replace

            mine = replace(mine, **fill)
    a, b = mine.describe(), stored.describe()
    same = a.keys() == b.keys() and all(
        a[k] == b[k]
        or (
            isinstance(a[k], (int, float))
            and isinstance(b[k], (int, float))
            and math.isclose(a[k], b[k], rel_tol=1e-12)
        )
        or (isinstance(a[k], list) and isinstance(b[k], list) and np.allclose(a[k], b[k], rtol=1e-12, atol=0))
        for k in a
    )
    if not same:
        raise ParameterError(
            f"resume: the checkpoint in {path} was run with protocol {b}, not {a}; pass the same protocol, "
            "or start afresh (resume=False, or forcespace simulate --fresh)"
        )
    return stored


def continue_from(snapshot: Snapshot, strain: float, *, stress=None, stretch=None, **kwargs) -> SimulationResult:
    """Continue a run from ``snapshot`` (a :class:`forcespace.Snapshot`: ours, an imported
    LF_DEM run's, or a user's) for ``strain`` more strain units: its positions, radii, box,
    Lees–Edwards offset and strain, at its imposed ``stress`` unless given (σ0). Pairs that
    overlap start as contacts. A snapshot does not hold the tangential springs' stretch (a
    checkpoint does): with ``stretch="from_forces"`` (the default when the snapshot has
    velocities, angular velocities, a shear rate and tangential contact forces) it is recovered
    from the tangential contact forces minus the dashpot's part at the snapshot's velocities, as
    exactly as the snapshot's precision allows (LF_DEM prints six digits); with
    ``stretch="zero"`` (or without those data) the springs start **unstretched** and the
    frictional stress rebuilds over a strain of ~1e-2. Use the snapshot's own physics
    (``kn``, dashpot, …) for a faithful continuation. Other keywords go to :func:`simulate` (e.g.
    ``kn``, ``results``, ``snapshot_strains``); the time series starts at the snapshot's strain.
    Raises ``ValueError`` if the snapshot's cell is not a Lees–Edwards box."""
    m = np.asarray(snapshot.cell_matrix, dtype=np.float64)
    if abs(m[1, 0]) > 1e-12 * abs(m[1, 1]) or m[0, 0] <= 0 or m[1, 1] <= 0:
        raise ParameterError(
            "snapshot: its cell must be a Lees-Edwards box with lattice vectors (Lx, 0) and (delta, Ly)"
        )
    lx, delta, ly = float(m[0, 0]), float(m[0, 1]), float(m[1, 1])
    if stress is None:
        stress = snapshot.stress
    if stress is None or not math.isfinite(float(stress)):
        raise ParameterError("stress must be given: the snapshot has no imposed stress")
    strain = _check_number("strain", strain, lambda v: v > 0, "strain > 0 (strain units to add)")
    g0 = float(snapshot.strain) if np.isfinite(snapshot.strain) and snapshot.strain >= 0 else None
    if g0 is not None and abs((((g0 * ly - delta) + 0.5 * lx) % lx) - 0.5 * lx) > 1e-6 * lx:
        g0 = None  # strain and offset disagree (e.g. a file that wraps the offset differently)
    start = g0 if g0 is not None else (delta % lx) / ly
    has = (
        snapshot.velocities is not None
        and snapshot.angular_velocities is not None
        and np.isfinite(snapshot.shear_rate)
        and "contact_tangential" in snapshot.forces
    )
    if stretch is None:
        stretch = "from_forces" if has else "zero"
    if stretch not in ("from_forces", "zero"):
        raise ParameterError(f"stretch must be 'from_forces' or 'zero', got {stretch!r}")
    if stretch == "from_forces":
        if not has:
            raise ParameterError(
                "stretch='from_forces' needs the snapshot's velocities, angular velocities, shear rate and "
                "tangential contact forces"
            )
        g = float(snapshot.shear_rate)
        v = snapshot.velocities
        v_na = np.c_[v[:, 0] - g * snapshot.positions[:, 1], v[:, 1], snapshot.angular_velocities + 0.5 * g]
        c = snapshot.contact_state >= 2
        kwargs["contact_forces"] = (v_na, g, snapshot.pairs[c], snapshot.forces["contact_tangential"][c])
    return simulate(
        stress=float(stress),
        positions=snapshot.positions,
        radii=snapshot.radii,
        box=(lx, ly),
        shear_offset=delta,
        start_strain=start,
        strain=start + strain,
        **kwargs,
    )


def _this_process() -> dict:
    """``{"pid", "host"}`` of this process (the ``running_process`` attribute of a checkpoint
    written mid-run)."""
    import os
    import socket

    return {"pid": os.getpid(), "host": socket.gethostname()}


def _write(path, phi, stress, params, timeseries, ckpt, snapshots, summary, outcome, replace=False, protocol=None):
    """Write the simulation section through the store (atomic: forcespace.io.open_results);
    ``replace``: the point's ``simulation/`` group is replaced as a whole (a new run);
    ``protocol``: a protocol's results (``simulation/protocol/``)."""
    from . import io, store

    try:
        with io.open_results(path, "a") as f:
            point = io.point_group(f, phi, stress, create=True)
            store.write_simulation(
                point,
                params=params,
                timeseries=timeseries,
                checkpoint=ckpt,
                snapshots=snapshots,
                summary=summary,
                outcome=outcome,
                replace=replace,
            )
            if outcome == "running":  # who runs it: forcespace info tells a killed run from a running one
                io.write_attrs(point["simulation"], {"running_process": _this_process()})
            if protocol is not None and summary is not None:
                store.write_protocol(point, protocol)
    except io.ResultsWriteError as e:
        err = io.ResultsWriteError(f"{e} (the run stopped at strain {float(ckpt['strain']):.4g})")
        err.errno = e.errno
        raise err from None


#: Parameters a resumed run must share with its checkpoint (the system and its physics); the
#: numerics (integrator, disp_max, dt_max, skin, record_every, jamming criterion) may change.
RESUME_FIXED = (
    "n",
    "seed",
    "mu_f",
    "repulsion",
    "lambda_",
    "delta",
    "h_max",
    "kt_ratio",
    "kn_fixed",
    "max_overlap",
    "min_overlap",
    "dashpot",
    "contact_relaxation_time",
    "rotation_stresslet",
)

#: Values of parameters that results files written before they existed were run with.
_RESUME_LEGACY = {"dashpot": "lubrication", "rotation_stresslet": "yh", "min_overlap": 0.0}


def _check_resume_params(stored, params, path) -> None:
    """ValueError naming every parameter of :data:`RESUME_FIXED` that differs from the checkpoint's."""
    if not stored:
        return
    bad = []
    stored = {**_RESUME_LEGACY, **stored}
    if stored.get("dashpot") != "relaxation":
        stored.pop("contact_relaxation_time", None)  # not used by the other dashpot
    for k in RESUME_FIXED:
        if k == "contact_relaxation_time" and params.get("dashpot") != "relaxation":
            continue
        if k in stored and k in params:
            a, b = stored[k], params[k]
            if not (a == b or (isinstance(a, float) and isinstance(b, float) and math.isclose(a, b, rel_tol=1e-12))):
                bad.append(f"{k} = {b!r} (checkpoint: {a!r})")
    if bad:
        raise ParameterError(
            f"resume: the checkpoint in {path} was run with other parameters: {'; '.join(bad)}; "
            "pass the checkpoint's values, or start afresh (resume=False, or forcespace simulate --fresh)"
        )


def _read_checkpoint(path, phi, stress):
    """(timeseries, state, snapshots) from a results file's checkpoint, or ({}, None, []) when
    the point has no simulation. A simulation without a checkpoint (an import) is refused: a
    point's ``simulation/`` group holds one run, whole, so it cannot be continued by another."""
    import os

    from . import io, store

    if not os.path.exists(path):
        return {}, None, []
    with io.open_results(path, "r") as f:
        try:
            point = io.point_group(f, phi, stress)
        except KeyError:
            return {}, None, []
        state = store.read_checkpoint(point)
        if state is None:
            if "simulation" in point and len(point["simulation"]):
                source = io.read_attr(point["simulation"], "source") or {}
                what = f"an import of a {source['program']} run" if source.get("program") else "a run"
                raise ParameterError(
                    f"resume: point {io.point_name(phi, stress)} of {path} holds {what} without a checkpoint: "
                    "nothing to resume; replace it with a new run (resume=False, or forcespace simulate --fresh) "
                    "or write to another results file"
                )
            return {}, None, []
        ts = store.read_timeseries(point)
        g = point["simulation"]
        snaps = [s for _, s in store.read_snapshots(g["snapshots"])] if "snapshots" in g else []
    return ts, state, snaps
