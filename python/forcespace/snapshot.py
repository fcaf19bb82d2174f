"""One configuration of a suspension: the record every stage exchanges.

A :class:`Snapshot` holds what the force-space analysis needs from a simulation (ours, LF_DEM's,
or a user's own contact network):

* ``positions`` (N, 2), in units of the small radius ``a``; any periodic image.
* ``radii`` (N,), in ``a``.
* ``cell_matrix`` (2, 2): columns are the lattice vectors ``a = (Lx, 0)`` and ``b = (Δ, Ly)``
  of the Lees–Edwards box (Δ the shear displacement of the +y image along x), or any periodic
  parallelogram.
* ``pairs`` (M, 2) int64: the interacting pairs ``(i, j)``, 0-based, each unordered pair once.
* ``forces``: a dict kind → (M, 2) array, the **force of i on j** (acting on j; j exerts the
  opposite on i) in units of F0, for the kinds in :data:`FORCE_KINDS`. Missing kinds are absent.
* ``contact_state`` (M,) int8: 0 no contact, 1 frictionless contact, 2 sticking, 3 sliding
  (LF_DEM's code).
* optional ``contact_dashpot`` (M, 2): the contact dashpot's part of ``contact_normal +
  contact_tangential`` (force of i on j, F0; zero for pairs not in contact): the springs' part
  is the difference. Not a force kind of its own (it is already in the contact kinds).
* optional ``velocities`` (N, 2) and ``angular_velocities`` (N,), in F0/(6πη0a) and
  F0/(6πη0a²); ``strain`` (γ), ``shear_rate`` (γ̇, in F0/(6πη0a²)), ``stress`` (σ_xy target, σ0).

The pair vector of ``(i, j)`` is the minimum image of ``x_j − x_i`` in the cell (see
:class:`forcespace.Cell`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .cell import Cell
from .errors import ParameterError

__all__ = ["Snapshot", "FORCE_KINDS"]

#: Force kinds of a pair, with their meaning. Each is the force of i on j, in F0.
FORCE_KINDS = {
    "contact_normal": "normal spring + dashpot of a contact",
    "contact_tangential": "tangential (frictional) spring + dashpot of a contact",
    "repulsion": "exponential (electrostatic) repulsion",
    "lubrication": "pairwise lubrication (normal + tangential)",
}


def _float_array(x, name: str, shape_tail: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.ascontiguousarray(np.asarray(x, dtype=np.float64))
    except (TypeError, ValueError) as e:
        raise ParameterError(f"{name} must be a numeric array: {e}") from None
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        want = "(n" + "".join(f", {s}" for s in shape_tail) + ")"
        raise ParameterError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad_rows = (~np.isfinite(arr.reshape(arr.shape[0], -1))).any(axis=1)  # a non-finite entry (not: no finite)
        k = int(np.flatnonzero(bad_rows)[0])
        raise ParameterError(f"{name}[{k}] is not finite")
    return arr


@dataclass
class Snapshot:
    """A configuration with its pair forces by kind (see the module docstring for units).

    Build it with :meth:`from_arrays`, which validates every field.

    Attributes
    ----------
    positions : (N, 2) float64
        Particle centres, in the small radius ``a``; any periodic image.
    radii : (N,) float64
        In ``a``.
    cell_matrix : (2, 2) float64
        Columns are the lattice vectors ``a = (Lx, 0)``, ``b = (Δ, Ly)`` (in ``a``).
    pairs : (M, 2) int64
        The interacting pairs ``(i, j)``, 0-based, each unordered pair once.
    forces : dict
        Kind of :data:`FORCE_KINDS` → (M, 2) force of i on j, in F0.
    contact_state : (M,) int8
        0 no contact, 1 frictionless, 2 sticking, 3 sliding.
    velocities, angular_velocities : (N, 2) and (N,), optional
        In F0/(6πη0a) and F0/(6πη0a²).
    strain : float
        The accumulated shear strain γ.
    shear_rate : float
        γ̇, in F0/(6πη0a²) (NaN if unknown).
    stress : float
        The imposed σ_xy, in σ0 (NaN if unknown).
    meta : dict
        Provenance and the run's physics (``meta["physics"]``).
    contact_dashpot : (M, 2), optional
        The dashpot's part of the contact force (F0).
    """

    positions: np.ndarray
    radii: np.ndarray
    cell_matrix: np.ndarray
    pairs: np.ndarray
    forces: dict[str, np.ndarray]
    contact_state: np.ndarray
    velocities: np.ndarray | None = None
    angular_velocities: np.ndarray | None = None
    strain: float = 0.0
    shear_rate: float = float("nan")
    stress: float = float("nan")
    meta: dict = field(default_factory=dict)
    contact_dashpot: np.ndarray | None = None

    @classmethod
    def from_arrays(
        cls,
        positions,
        radii,
        cell,
        pairs,
        forces_by_kind: dict,
        contact_state=None,
        *,
        velocities=None,
        angular_velocities=None,
        contact_dashpot=None,
        strain: float = 0.0,
        shear_rate: float = float("nan"),
        stress: float = float("nan"),
        meta: dict | None = None,
    ) -> Snapshot:
        """Build and validate a snapshot from plain arrays.

        ``positions``, ``radii``, ``pairs``, ``velocities``, ``angular_velocities``,
        ``contact_dashpot``, ``strain``, ``shear_rate``, ``stress`` and ``meta``: as the fields
        of the same name (class docstring: shapes and units). ``cell`` is a
        :class:`forcespace.Cell`, a (2, 2) matrix whose columns are the lattice
        vectors, or ``(Lx, Ly)`` / ``(Lx, Ly, Δ)`` for a (sheared) Lees–Edwards box.
        ``forces_by_kind`` maps kinds of :data:`FORCE_KINDS` to (M, 2) arrays of the force of
        i on j (F0). ``contact_state`` defaults to 0 (no contact) for every pair.
        Raises ``ValueError`` naming the offending argument.
        """
        pos = _float_array(positions, "positions", (2,))
        n = pos.shape[0]
        rad = _float_array(radii, "radii", ())
        if rad.shape[0] != n:
            raise ParameterError(f"radii must have length {n} (one per particle), got {rad.shape[0]}")
        if n and not np.all(rad > 0):
            raise ParameterError("radii must be > 0")
        if isinstance(cell, Cell):
            mat = cell.matrix
        else:
            c = np.asarray(cell, dtype=np.float64)
            if c.shape == (2, 2):
                mat = c
            elif c.shape == (2,):
                mat = np.array([[c[0], 0.0], [0.0, c[1]]])
            elif c.shape == (3,):
                mat = np.array([[c[0], c[2]], [0.0, c[1]]])
            else:
                raise ParameterError(
                    f"cell must be a Cell, a (2, 2) lattice matrix, (Lx, Ly) or (Lx, Ly, delta); got shape {c.shape}"
                )
        Cell(mat[:, 0], mat[:, 1])  # validates (finite, non-zero area)
        try:
            pr = np.ascontiguousarray(np.asarray(pairs, dtype=np.int64))
        except (TypeError, ValueError) as e:
            raise ParameterError(f"pairs must be an integer array of shape (m, 2): {e}") from None
        if pr.size == 0:
            pr = pr.reshape(0, 2)
        if pr.ndim != 2 or pr.shape[1] != 2:
            raise ParameterError(f"pairs must have shape (m, 2), got {pr.shape}")
        m = pr.shape[0]
        if m and (pr.min() < 0 or pr.max() >= n):
            bad = int(np.flatnonzero((pr < 0).any(axis=1) | (pr >= n).any(axis=1))[0])
            raise ParameterError(f"pairs[{bad}] = {tuple(pr[bad])} has an index out of range 0..{n - 1}")
        if m and np.any(pr[:, 0] == pr[:, 1]):
            bad = int(np.flatnonzero(pr[:, 0] == pr[:, 1])[0])
            raise ParameterError(f"pairs[{bad}] pairs particle {pr[bad, 0]} with itself")
        if not isinstance(forces_by_kind, dict) or not forces_by_kind:
            raise ParameterError(f"forces_by_kind must be a non-empty dict with keys among {sorted(FORCE_KINDS)}")
        forces = {}
        for kind, f in forces_by_kind.items():
            if kind not in FORCE_KINDS:
                raise ParameterError(f"unknown force kind {kind!r}; allowed: {sorted(FORCE_KINDS)}")
            arr = _float_array(f, f"forces_by_kind[{kind!r}]", (2,))
            if arr.shape[0] != m:
                raise ParameterError(f"forces_by_kind[{kind!r}] must have {m} rows (one per pair), got {arr.shape[0]}")
            forces[kind] = arr
        if contact_state is None:
            cs = np.zeros(m, dtype=np.int8)
        else:
            cs = np.asarray(contact_state)
            if cs.shape != (m,):
                raise ParameterError(f"contact_state must have shape ({m},), got {cs.shape}")
            if cs.size and (cs.min() < 0 or cs.max() > 3):
                raise ParameterError(
                    "contact_state values must be 0 (none), 1 (frictionless), 2 (sticking) or 3 (sliding)"
                )
            cs = cs.astype(np.int8)
        vel = None if velocities is None else _float_array(velocities, "velocities", (2,))
        if vel is not None and vel.shape[0] != n:
            raise ParameterError(f"velocities must have {n} rows, got {vel.shape[0]}")
        om = None if angular_velocities is None else _float_array(angular_velocities, "angular_velocities", ())
        if om is not None and om.shape[0] != n:
            raise ParameterError(f"angular_velocities must have length {n}, got {om.shape[0]}")
        dash = None if contact_dashpot is None else _float_array(contact_dashpot, "contact_dashpot", (2,))
        if dash is not None and dash.shape[0] != pr.shape[0]:
            raise ParameterError(f"contact_dashpot must have {pr.shape[0]} rows (one per pair), got {dash.shape[0]}")
        return cls(
            pos,
            rad,
            np.array(mat, dtype=np.float64),
            pr,
            forces,
            cs,
            vel,
            om,
            float(strain),
            float(shear_rate),
            float(stress),
            dict(meta or {}),
            dash,
        )

    def __repr__(self) -> str:
        """One line: sizes, kinds and scalars (not the arrays)."""
        kinds = ", ".join(self.forces) or "none"
        contacts = int(np.count_nonzero(self.contact_state))
        extra = "".join(
            f", {name}"
            for name in ("velocities", "angular_velocities", "contact_dashpot")
            if getattr(self, name) is not None
        )
        return (
            f"Snapshot({self.n_particles} particles, {self.n_pairs} pairs ({contacts} in contact), "
            f"forces: {kinds}{extra}; strain {self.strain:.6g}, shear_rate {self.shear_rate:.6g}, "
            f"stress {self.stress:.6g}; cell {np.array2string(np.asarray(self.cell_matrix), precision=4, separator=', ')})"
        ).replace("\n", "")

    @property
    def n_particles(self) -> int:
        """Number N of particles."""
        return self.positions.shape[0]

    @property
    def n_pairs(self) -> int:
        """Number M of interacting pairs."""
        return self.pairs.shape[0]

    @property
    def cell(self) -> Cell:
        """The periodic cell (a :class:`forcespace.Cell`)."""
        return Cell(self.cell_matrix[:, 0], self.cell_matrix[:, 1])

    def pair_vectors(self) -> np.ndarray:
        """Minimum images of ``x_j − x_i`` for every pair, (M, 2), in ``a``."""
        d = self.positions[self.pairs[:, 1]] - self.positions[self.pairs[:, 0]]
        return self.cell.minimum_image(d)[0] if len(d) else d.reshape(0, 2)

    def total_force(self, kinds=None) -> np.ndarray:
        """Sum over ``kinds`` (default: all present) of the force of i on j, (M, 2), in F0."""
        kinds = list(self.forces) if kinds is None else list(kinds)
        for k in kinds:
            if k not in FORCE_KINDS:
                raise ParameterError(f"unknown force kind {k!r}; allowed: {sorted(FORCE_KINDS)}")
        out = np.zeros((self.n_pairs, 2))
        for k in kinds:
            if k in self.forces:
                out += self.forces[k]
        return out

    def virial(self, kinds=None) -> np.ndarray:
        """Pair virial ``Σ_ab = Σ_pairs r_a f_b`` (2, 2), in F0·a, with ``r`` the minimum image of
        ``x_j − x_i`` and ``f`` the force of i on j summed over ``kinds`` (default: all present),
        as in docs/conventions.md: positive diagonal for repulsion. Under shear with ``γ̇ > 0``
        the off-diagonal ``Σ_xy`` is negative; the usual (tension-positive) shear stress in
        σ0 = F0/(6πa²) is ``−6π Σ_xy / (Lx Ly)``."""
        return np.einsum("ma,mb->ab", self.pair_vectors(), self.total_force(kinds))
