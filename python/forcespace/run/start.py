"""The start state of a run (HOOMD-blue's *state*): a seeded random packing the engine makes
(:class:`Packing`) or a state given by the user (:class:`GivenState`: positions, radii, box,
Lees–Edwards offset and strain, and the contacts' springs), each checked as it is built, and
:func:`continuation`, the given state of a snapshot (:func:`forcespace.continue_from`), with the
physics of the run that took it (``Snapshot.meta["physics"]``, :mod:`forcespace.run.physics`;
:func:`continued_physics`: a continuation keeps the stored k_n and contact model).

Units (docs/conventions.md): lengths in the small radius ``a``, forces in F0, strains reduced.
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import NumericalError, ParameterError
from ..params import PARAMETERS, check_number, packing_shortfall
from ..protocols import ends_itself
from ..snapshot import Snapshot

__all__ = [
    "Packing",
    "GivenState",
    "PHI_MATCH_ATOL",
    "continuation",
    "continued_physics",
    "packing_radii_and_box",
]

#: How far a ``phi`` given with ``positions`` may be from their area fraction (absolute).
PHI_MATCH_ATOL = 1e-6


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a`` (a description's arrays cannot change under it)."""
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def packing_radii_and_box(n: int, phi: float) -> tuple[np.ndarray, float]:
    """The radii and the square box's side of the engine's packing of ``n`` particles at ``phi``
    (``bidisperse_radii`` and ``box_side`` in rust/suspension/src/packing.rs: radii 1 and 1.4,
    equal area per species), without packing them (``simulate(check_only=True)``)."""
    n_small = math.floor(n * 1.96 / 2.96 + 0.5)
    radii = np.where(np.arange(n) < n_small, 1.0, 1.4)
    return radii, math.sqrt(float(np.sum(np.pi * radii**2)) / phi)


@dataclass(frozen=True)
class Packing:
    """The engine's seeded random non-overlapping bidisperse packing of ``n`` particles (radii 1
    and 1.4, equal area per species) at area fraction ``phi`` (0 < φ ≤ 0.83), from strain 0,
    drawn from the engine's random generator seeded with ``seed`` (an integer in [0, 2⁶⁴); the
    same ``n``, ``phi`` and ``seed`` give the same packing)."""

    n: int
    phi: float
    seed: int

    @classmethod
    def checked(cls, n, phi, seed) -> Packing:
        """The packing of ``n``, ``phi``, ``seed``, each checked (ParameterError naming it)."""
        table = PARAMETERS
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise ParameterError(f"n must be an integer ({table['n'].range_text}), got {n!r}")
        if not table["n"].contains(n):
            raise ParameterError(f"n = {n} is out of range: {table['n'].range_text}")
        from .size import check_size

        check_size(int(n), announce=False)
        if phi is None:
            raise ParameterError(f"phi must be given ({table['phi'].range_text}) unless positions are")
        phi = check_number("phi", phi, table["phi"].contains, table["phi"].range_text)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
            raise ParameterError(f"seed must be an integer in [0, 2^64), got {seed!r}")
        return cls(int(n), phi, int(seed))

    @property
    def strain(self) -> float:
        """The strain at the start: 0 (a packing is unsheared)."""
        return 0.0

    def check_engine(self, stress: float, opts: dict) -> None:
        """The engine's checks of a run from this packing at the imposed shear stress ``stress``
        (σ0) with the engine keywords ``opts`` (every one, as
        :meth:`RunDescription.engine_options <forcespace.run.RunDescription.engine_options>`
        gives them: its parameters together, and the box against the interaction range) on a
        placeholder state of the packing's radii and box, without packing. A box too small for
        the interaction range raises a :class:`~forcespace.errors.ParameterError` that names the
        smallest ``n`` at this φ (the box side grows as √n)."""
        n, phi = self.n, self.phi

        def check(k: int) -> None:
            rad, side = packing_radii_and_box(k, phi)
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

    def state(self, progress: bool) -> dict:
        """The engine's state at the start: the packing (with a progress bar of its growth
        stages when ``progress``; a Ctrl-C or SIGTERM stops it at once: the engine delivers
        signals while it packs)."""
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
                        bar = tqdm(
                            total=stages, desc=f"packing N = {self.n} at φ = {self.phi:g}", unit="stage", leave=False
                        )
                    bar.n = stage
                    bar.refresh()

        try:
            pk = _core.random_packing(self.n, self.phi, self.seed, progress=cb)
        except NumericalError as e:  # stopped short of phi: how far it got at this n and seed
            short = packing_shortfall(e, self.n, self.phi, self.seed)
            if short is None:
                raise
            raise short from None
        finally:
            if bar is not None:
                bar.close()
        return _fresh(pk["positions"], pk["radii"], pk["l"], pk["l"], 0.0, None, None)


def _fresh(positions, radii, lx, ly, strain, contact_pairs, contact_stretch) -> dict:
    """A run's state at its step 0 (what the engine is constructed from)."""
    return dict(
        positions=positions,
        radii=radii,
        lx=lx,
        ly=ly,
        strain=strain,
        time=0.0,
        step=0,
        kn=None,
        contact_pairs=contact_pairs,
        contact_stretch=contact_stretch,
    )


@dataclass(frozen=True, eq=False)
class GivenState:
    """A state given by the user: ``positions`` (n, 2) and ``radii`` (a) in the Lees–Edwards box
    ``lx`` × ``ly`` at ``strain`` (wrapped into the box; overlapping pairs allowed, reduced gap
    > −1), ``phi`` their area fraction; the contacts' tangential springs from
    ``contact_pairs``/``contact_stretch`` (a checkpoint's), recovered from ``contact_forces``
    (a snapshot's), or unstretched. Arrays are read-only copies."""

    positions: np.ndarray
    radii: np.ndarray
    lx: float
    ly: float
    strain: float
    phi: float
    contact_pairs: np.ndarray | None = None
    contact_stretch: np.ndarray | None = None
    contact_forces: tuple | None = None

    @property
    def n(self) -> int:
        """The number of particles (rows of ``positions``)."""
        return int(self.positions.shape[0])

    @classmethod
    def checked(
        cls, positions, radii, box, *, shear_offset=0.0, start_strain=None, phi=None, contacts=None, contact_forces=None
    ) -> GivenState:
        """The given state, checked (ParameterError naming what is wrong): shapes, finite and
        real values, overlaps (reduced gap > −1), ``start_strain`` against the offset
        ``shear_offset`` (Δ, a; modulo Lx/Ly; default Δ/Ly), ``phi`` (if given) against the area
        fraction within :data:`PHI_MATCH_ATOL`, the size bound, and ``contacts`` =
        (pairs (m, 2), stretch (m, 2) in a).

        ``positions`` (n, 2) and ``radii`` (shape (n,), each > 0) in a; ``box`` = (Lx, Ly) (a, each
        > 0); the positions are wrapped into the Lees–Edwards box at the start strain.
        ``contact_forces`` = (non-affine velocities (n, 3): v_x − γ̇y, v_y in F0/(6πη0a) and
        ω + γ̇/2 in F0/(6πη0a²); the shear rate γ̇ in F0/(6πη0a²); pairs (m, 2); tangential
        contact forces (m, 2) in F0), kept as given and read when the engine is built
        (:meth:`set_stretch`); None: the springs from ``contacts``, else unstretched."""
        from .size import check_size

        pos, rad, lx, ly, strain0 = _validated_positions(positions, radii, box, shear_offset, start_strain)
        if pos.shape[0] < 2:
            raise ParameterError(f"n = {pos.shape[0]} is out of range: {PARAMETERS['n'].range_text}")
        phi_given = phi
        phi = float(np.pi * np.sum(rad**2) / (lx * ly))
        if not 0 < phi < 1:
            raise ParameterError(f"phi = {phi} (from positions, radii, box) is out of range: 0 < phi < 1")
        if phi_given is not None:
            given = check_number("phi", phi_given, lambda v: True, "an area fraction")
            if abs(given - phi) > PHI_MATCH_ATOL:
                raise ParameterError(
                    f"phi = {given:g} disagrees with the positions, radii and box given (their area fraction "
                    f"is {phi:.6g}): with positions phi is computed, give phi = None (or their value)"
                )
        check_size(int(pos.shape[0]), announce=False)
        cpairs = cstretch = None
        if contacts is not None:
            try:
                cpairs = np.ascontiguousarray(np.asarray(contacts[0], dtype=np.int64).reshape(-1, 2))
                cstretch = np.ascontiguousarray(np.asarray(contacts[1], dtype=np.float64).reshape(-1, 2))
            except (TypeError, ValueError, IndexError) as e:
                raise ParameterError(f"contacts must be (pairs (m, 2) int, stretch (m, 2) float): {e}") from None
            cpairs, cstretch = _frozen(cpairs), _frozen(cstretch)
        return cls(_frozen(pos), _frozen(rad), lx, ly, strain0, phi, cpairs, cstretch, contact_forces)

    def check_engine(self, stress: float, opts: dict) -> None:
        """The engine's own checks of a run from this state at the imposed shear stress
        ``stress`` (σ0) with the engine keywords ``opts`` (every one, as
        :meth:`RunDescription.engine_options <forcespace.run.RunDescription.engine_options>`
        gives them: its parameters together, the box against the interaction range), without
        running."""
        _core.Suspension(stress, self.positions, self.radii, self.lx, self.ly, strain=self.strain, **opts)

    def state(self, progress: bool) -> dict:
        """The engine's state at the start (step 0 at the given strain, with the contacts'
        springs given); ``progress`` is not used (there is nothing to pack: the same signature
        as :meth:`Packing.state`)."""
        return _fresh(
            self.positions, self.radii, self.lx, self.ly, self.strain, self.contact_pairs, self.contact_stretch
        )

    def set_stretch(self, sim) -> None:
        """The tangential springs of the engine ``sim`` recovered from :attr:`contact_forces`
        (the snapshot's non-affine velocities, shear rate, contact pairs and tangential forces:
        the dashpot's part recomputed, the rest is the spring)."""
        try:
            v_na, g_snap, fpairs, ftan = self.contact_forces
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
        lx, ly = (check_number("box", b, lambda v: v > 0, "Lx, Ly > 0") for b in box)
    except (TypeError, ValueError) as e:
        raise ParameterError(f"box must be (Lx, Ly) with Lx, Ly > 0: {e}") from None
    offset = check_number("shear_offset", shear_offset, lambda v: True, "a finite length (a)")
    strain0 = (offset % lx) / ly
    if start_strain is not None:
        g = check_number("start_strain", start_strain, lambda v: v >= 0, "start_strain >= 0")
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


#: The keywords of the k_n rule that a continuation settles from the k_n at the snapshot
#: (:func:`continued_physics`) instead of copying the stored run's values.
_KN_KEYWORDS = ("kn_fixed", "kn_initial", "stiffness_freeze_strain")


def continued_physics(snapshot: Snapshot, given=()) -> dict:
    """The physics keywords of :func:`forcespace.simulate` that continue the run of ``snapshot``
    as it ran (``snapshot.meta["physics"]``, :func:`forcespace.run.physics.snapshot_physics`;
    ``{}`` when the snapshot does not record it: an LF_DEM import, a user's state): its contact
    model, lubrication and repulsion as stored, and its k_n — fixed if it was fixed, else the
    rule's k_n at the snapshot as ``kn_initial``, still frozen (the stored
    ``stiffness_freeze_strain``, at or before the snapshot) if the stored run had frozen it by
    then, else adapting until the continuation's own transient. The keywords named in ``given``
    (the caller's; ``kn`` stands for ``kn_fixed``) are left out: the caller's values win, and a
    ``kn``, ``kn_fixed`` or ``kn_initial`` given replaces the stored k_n and its freeze."""
    phys = snapshot.meta.get("physics") if isinstance(snapshot.meta, dict) else None
    if not isinstance(phys, dict) or not isinstance(phys.get("engine"), dict):
        return {}
    given = set(given) | ({"kn_fixed"} if "kn" in set(given) else set())
    stored = dict(phys["engine"])
    out = {k: v for k, v in stored.items() if k not in _KN_KEYWORDS and k not in given}
    if given & {"kn_fixed", "kn_initial"}:
        return out
    kn = phys.get("kn")
    if stored.get("kn_fixed") is not None:
        out["kn_fixed"] = float(stored["kn_fixed"])
    elif kn is not None and math.isfinite(float(kn)) and float(kn) > 0:
        out["kn_initial"] = float(kn)
        freeze = stored.get("stiffness_freeze_strain")
        frozen = freeze is not None and float(snapshot.strain) >= float(freeze) - 1e-12
        if frozen and "stiffness_freeze_strain" not in given:
            out["stiffness_freeze_strain"] = float(freeze)  # frozen then: it stays so, from the same strain
    return out


def continuation(snapshot: Snapshot, strain: float, *, stress=None, stretch=None, protocol=None) -> dict:
    """The keywords of :func:`forcespace.simulate` that continue a run from ``snapshot`` for
    ``strain`` more strain units (see :func:`forcespace.continue_from`): ``stress``,
    ``positions``, ``radii``, ``box``, ``shear_offset``, ``start_strain``, ``strain`` (not under
    a ``protocol`` that ends itself: an oscillation, a ramp) and, with
    ``stretch="from_forces"``, ``contact_forces``. The stored run's physics is
    :func:`continued_physics`'s."""
    if not isinstance(snapshot, Snapshot):
        raise ParameterError(
            "snapshot must be a forcespace.Snapshot (a SimulationResult's .snapshots[k], "
            "forcespace.reference_study().snapshots(phi, sigma)[k], forcespace.Snapshot.from_arrays(...)) or the "
            f"path of a results file holding one ('reference': the study shipped with the package), got {reprlib.repr(snapshot)}"
        )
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
    strain = check_number("strain", strain, lambda v: v > 0, "strain > 0 (strain units to add)")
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
    out = dict(
        stress=float(stress),
        positions=snapshot.positions,
        radii=snapshot.radii,
        box=(lx, ly),
        shear_offset=delta,
        start_strain=start,
        strain=start + strain,
    )
    if ends_itself(protocol):
        del out["strain"]  # the protocol's end, not a strain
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
        out["contact_forces"] = (v_na, g, snapshot.pairs[c], snapshot.forces["contact_tangential"][c])
    return out
