"""Maxwell–Cremona force tilings on the torus (spec force-space §1, supplement Eqs. 4–16).

A force-balanced contact network in a periodic (Lees–Edwards) cell has a reciprocal figure, the
*force tiling*: every particle becomes a polygon (its *tile*) whose edges are the forces it exerts
on its neighbours, and every face of the network (a void between particles) becomes a *vertex*
of the tiling with a 2D *height* ``h``. On the torus the heights are quasi-periodic: going once
around the cell along the real-space lattice vector ``a = (Lx, 0)`` (``b = (Δ, Ly)``) changes
them by ``Γx`` (``Γy``).

Conventions (docs/conventions.md, followed exactly):

* Edge ``c = (i → j)``: ``r_c`` = minimum image of ``x_j − x_i``; ``f_c`` = the **force of i on
  j** (sum of the selected kinds of :class:`forcespace.Snapshot`), repulsion along ``+r_c``.
* Heights: crossing ``c`` from its left face to its right face ("left" seen looking along
  ``r_c`` from i to j) raises the height by ``f_c``: ``h_R − h_L = f_c``
  (``convention="force"``; the 90°-rotated reading ``h_R − h_L = R₊₉₀ f_c`` is
  ``convention="rotated"``). The tile of a particle then has as edges the forces its
  neighbours exert on it, counter-clockwise.
* **Γ is a 2×2 array whose columns are the height-space lattice vectors**:
  ``gamma[:, 0] = Γx`` (along ``a``), ``gamma[:, 1] = Γy`` (along ``b``); ``Γ_{αβ}`` is
  component α of lattice vector β. In general ``Γ = [Δh(a), Δh(b)]`` with
  ``Δh(R) = [R_x (Σ_yx, Σ_yy) − R_y (Σ_xx, Σ_xy)] / (Lx Ly)``, ``Σ = Σ_c r_c ⊗ f_c`` (the
  compression-positive force moment); with the tension-positive stress ``σ = −Σ/(Lx Ly)``, for a
  square box of side L: ``Γxx = −Lσ_xy``, ``Γyy = +Lσ_xy``, ``Γxy = Lσ_xx``, ``Γyx = −Lσ_yy``.
* Derived (verbatim from the supplement, our indices): ``σ_F = (Γyy − Γxx)/2`` (Eq. 4, > 0 for
  γ̇ > 0), ``𝒩1 = Γyx + Γxy`` (Eq. 5), ``𝒫 = Γyx − Γxy`` (Eq. 6, = 2 L P > 0),
  ``A = |det Γ|`` (Eq. 16), ``ρ_v = N_v/A``, ``μ = √(𝒩1² + 4σ_F²)/𝒫`` (Eq. 14),
  ``μ ≈ 2σ_F/𝒫`` (Eq. 15). The Monte Carlo box ``Γ(μ) = [[−σ_F, −σ_F/μ], [σ_F/μ, σ_F]]``
  equals a measured box with 𝒩1 = 0.
* Heights, Γ and tiles are in units of ``force_unit`` (named in :attr:`Tiling.unit_name`), one
  of :data:`FORCE_UNITS`, all defined in :func:`resolve_force_unit` (the one home of the unit):

  - ``"mean"`` (the default of :func:`tile` and of the pipeline) — the mean edge-force magnitude
    ``⟨|f|⟩`` of the tiled edges **[spec choice]**. The spec expected ``σ = Γyy ≈ 15`` at
    N = 2000 in it; measured, the all-pair tilings of ``data/n2000`` have Γyy = 20–27 ⟨|f|⟩.
  - ``"supplement"`` — the supplement's own unit (issue 31), a stress-based unit: heights in
    ``σ_xy·ℓ`` with ``ℓ = L_2000/15``, ``L_2000 = L·√(2000/N)`` the side of an N = 2000 box at
    the same φ (same size distribution), ``L = √(Lx Ly)``, ``σ_xy = Γyy[F0]/L`` the tiled edges'
    shear stress of this snapshot. So **every tiling has Γyy = 15·√(N/2000)**: exactly the
    supplement's σ = 15 "as observed from the data" at N = 2000, 7.5 at N = 500 (half the box
    side). Used by every comparison with the supplement (docs/force-tiling.md, docs/validation.md).
  - ``"F0"`` (1) or a float (that many F0).

Algorithm: select edges, remove rattlers (fewer than 2 edges, repeatedly), keep the largest
connected component, check that no two edges cross, sort each particle's edges by angle (rotation
system), trace faces through half-edges (after ``u → v`` comes ``v → w``, ``w`` the neighbour of
``v`` clockwise after ``u``: the face lies on the left), check Euler's relation on the torus
``N_v = N_edges − N_particles``, and solve for all heights and Γ together by sparse linear least
squares (exact for a balanced network; otherwise the misfit of every edge is reported with the
per-particle force imbalance).

Length: about 580 lines, one algorithm — its steps (edge selection, pruning, the crossing check,
face tracing, the height solve, the tiles) share private arrays and are tested together. The
results record is :mod:`forcespace.store.tiling`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from .cell import Cell
from .deprecation import moved
from .errors import ParameterError
from .snapshot import FORCE_KINDS, Snapshot

__all__ = [
    "Tiling",
    "tile",
    "tile_all",
    "gamma_from_virial",
    "find_crossings",
    "EDGE_SETS",
    "edge_set_label",
    "FORCE_UNITS",
    "SUPPLEMENT_N",
    "SUPPLEMENT_GAMMA_YY",
    "supplement_gamma_yy",
    "supplement_length",
    "resolve_force_unit",
]

#: The named edge sets of :func:`tile` (``edges=``), besides ``{"threshold": F}``:
#: ``"all"`` every interacting pair with its total pair force (spec §1 default);
#: ``"contact+repulsion"`` the contact (normal + tangential) and repulsion force of the pairs
#: whose contact + repulsion force exceeds 1 % of its mean over all pairs (spec §1 units: σ_F ≈
#: 7.2 at N = 500, the supplement's σ = 15 at N = 2000); lubrication is not tiled. **[choice]**
#: The spec's "1 % of the mean contact force" is undefined where no pair is in contact (the
#: study's 0.1σ0 points), so the mean is over the contact + repulsion force of every pair.
EDGE_SETS = ("all", "contact+repulsion")
_CONTACT_REPULSION = ("contact_normal", "contact_tangential", "repulsion")
#: threshold of "contact+repulsion": this fraction of the mean contact + repulsion |f| (all pairs).
CONTACT_REPULSION_THRESHOLD = 0.01

_ROT90 = np.array([[0.0, -1.0], [1.0, 0.0]])

#: The named height units of :func:`tile` (``force_unit=``), besides a float (that many F0):
#: ``"mean"`` the mean edge force ⟨|f|⟩ of the tiled edges (default), ``"supplement"`` the
#: supplement's stress-based unit σ_xy·L_2000/15 (Γyy = 15 at N = 2000), ``"F0"`` the force
#: unit F0 itself. Defined in :func:`resolve_force_unit`.
FORCE_UNITS = ("mean", "supplement", "F0")
#: The supplement's system size: its N = 2000 tilings have Γyy = σ = :data:`SUPPLEMENT_GAMMA_YY`.
SUPPLEMENT_N = 2000
#: The supplement's σ = Γyy = −Γxx "as observed from the data" at N = :data:`SUPPLEMENT_N`
#: (height units of the supplement, ``force_unit="supplement"``).
SUPPLEMENT_GAMMA_YY = 15.0


def supplement_gamma_yy(n_particles: int) -> float:
    """Γyy [supplement height units] of every tiling of ``n_particles`` particles in the
    supplement's unit: ``15·√(N/2000)`` (15 at N = 2000, 7.5 at N = 500), i.e. 15 × L/L_2000,
    the box side over the N = 2000 box side at the same φ.

    Parameters
    ----------
    n_particles : int
        N, the snapshot's number of particles (rattlers included: they set the box side); >= 1.
    """
    n = int(n_particles)
    if n != n_particles or n < 1:
        raise ParameterError(f"n_particles must be an integer >= 1, got {n_particles!r}")
    return SUPPLEMENT_GAMMA_YY * float(np.sqrt(n / SUPPLEMENT_N))


def supplement_length(n_particles: int, box_area: float) -> float:
    """ℓ = L_2000/15 [a], the length of the supplement's height unit σ_xy·ℓ
    (``force_unit="supplement"``, :func:`resolve_force_unit`): ``L_2000 = L·√(2000/N)`` the side
    of an N = 2000 box at the same φ, ``L = √(Lx Ly)``.

    Parameters
    ----------
    n_particles : int
        N, the snapshot's number of particles (rattlers included); >= 1.
    box_area : float
        Lx·Ly of the snapshot's box [a²] (``|det cell_matrix|``); > 0.
    """
    if not (np.isfinite(box_area) and box_area > 0):
        raise ParameterError(f"box_area must be a finite number > 0 (a^2), got {box_area!r}")
    # L·√(2000/N)/15 = L / (15·√(N/2000)): σ_xy·ℓ = Γyy[F0] / supplement_gamma_yy(N)
    return float(np.sqrt(box_area)) / supplement_gamma_yy(n_particles)


def _square(gamma, convention: str, cell_matrix) -> np.ndarray:
    """Γ of the unsheared square cell of the same area, in the "force" convention (the matrix of
    :attr:`Tiling.gamma_square`)."""
    g = gamma if convention == "force" else _ROT90.T @ gamma
    c = np.asarray(cell_matrix, dtype=float)
    return g @ np.linalg.inv(c) * np.sqrt(abs(np.linalg.det(c)))


def resolve_force_unit(force_unit, *, mean_force: float, gamma_yy: float, n_particles: int) -> tuple[float, str]:
    """The height unit, in F0, and its name: the one definition of every unit of :data:`FORCE_UNITS`.

    Parameters
    ----------
    force_unit : "mean", "supplement", "F0" or float > 0
        ``"mean"``: ``mean_force`` (⟨|f|⟩ of the tiled edges); ``"supplement"``: σ_xy·L_2000/15 =
        ``gamma_yy / supplement_gamma_yy(n_particles)`` (module docstring); ``"F0"``: 1; a float:
        that many F0 (named ``"custom"``).
    mean_force : float
        ⟨|f_c|⟩ of the tiled edges [F0].
    gamma_yy : float
        Γyy of the square cell (:attr:`Tiling.gamma_square`) [F0]: L σ_xy of the tiled edges; must
        be > 0 (positive shear stress) for ``"supplement"``.
    n_particles : int
        N of the snapshot (for ``"supplement"``: L_2000 = L·√(2000/N)).

    Returns
    -------
    (unit, name) : (float, str)
        F0 per height unit, and ``"mean"``, ``"supplement"``, ``"F0"`` or ``"custom"``.
    """
    if isinstance(force_unit, str):
        if force_unit == "mean":
            unit, name = float(mean_force), "mean"
        elif force_unit == "supplement":
            if not (np.isfinite(gamma_yy) and gamma_yy > 0):
                raise ParameterError(
                    f"force_unit='supplement' needs a positive shear stress (Γyy > 0 in F0), got Γyy = {gamma_yy}: "
                    "the unit is σ_xy·L_2000/15; use force_unit='mean' for an unsheared network"
                )
            unit, name = float(gamma_yy) / supplement_gamma_yy(n_particles), "supplement"
        elif force_unit == "F0":
            unit, name = 1.0, "F0"
        else:
            raise ParameterError(f"force_unit must be one of {list(FORCE_UNITS)} or a float > 0, got {force_unit!r}")
    else:
        try:
            unit, name = float(force_unit), "custom"
        except (TypeError, ValueError):
            raise ParameterError(
                f"force_unit must be one of {list(FORCE_UNITS)} or a float > 0, got {force_unit!r}"
            ) from None
    if not (np.isfinite(unit) and unit > 0):
        raise ParameterError(f"force_unit must be > 0 F0 (the mean edge force is {mean_force} F0), got {unit}")
    return unit, name


def gamma_from_virial(virial, cell_matrix) -> np.ndarray:
    """Γ (2×2, columns Γx, Γy) that a balanced network with virial ``Σ = Σ_c r_c ⊗ f_c``
    (``Σ_ab = Σ r_a f_b``) in the cell with columns ``a``, ``b`` must have (docs/conventions.md):
    ``Δh(R) = [R_x (Σ_yx, Σ_yy) − R_y (Σ_xx, Σ_xy)] / (Lx Ly)`` for ``R = a, b``, with
    ``Lx Ly = |a × b|``. Units: those of Σ divided by a length.

    ``virial``: the (2, 2) Σ (compression-positive, e.g. :attr:`Tiling.virial` in F0·a);
    ``cell_matrix``: the (2, 2) real-space cell, columns the lattice vectors ``a = (Lx, 0)`` and
    ``b = (Δ, Ly)`` (:attr:`Tiling.cell_matrix`, in a). Σ in F0·a gives Γ in F0, in the
    "force" convention (``h_R − h_L = f_c``)."""
    s = np.asarray(virial, dtype=float)
    m = np.asarray(cell_matrix, dtype=float)
    area = abs(m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0])
    out = np.empty((2, 2))
    for col in range(2):
        rx, ry = m[:, col]
        out[:, col] = (rx * s[1, :] - ry * s[0, :]) / area
    return out


def _segments_cross(p1, d1, p2, d2, eps=1e-12):
    """Proper crossing of segments ``p1 + t d1`` and ``p2 + u d2``, t, u in (0, 1) (vectorised)."""
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    q = p2 - p1
    ok = np.abs(cross) > eps * np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (q[:, 0] * d2[:, 1] - q[:, 1] * d2[:, 0]) / cross
        u = (q[:, 0] * d1[:, 1] - q[:, 1] * d1[:, 0]) / cross
    tol = 1e-9
    return ok & (t > tol) & (t < 1 - tol) & (u > tol) & (u < 1 - tol)


def find_crossings(cell: Cell, positions, edges, vectors) -> np.ndarray:
    """Pairs of edges (indices into ``edges``, shape (k, 2)) whose straight segments cross in
    the periodic cell ``cell``. ``positions`` (N, 2) the particle positions (the snapshot's
    length unit, a), ``edges`` (E, 2) particle indices (rows of ``positions``), ``vectors``
    (E, 2) the edge vectors ``r_c`` (minimum images, from ``edges[:, 0]`` to ``edges[:, 1]``,
    same unit); each segment runs from its first particle's position. Edges sharing a particle
    are not tested. Candidates come from a cell list on the midpoints (cut-off = longest edge)."""
    pos = np.asarray(positions, dtype=float)
    edges = np.asarray(edges)
    vec = np.asarray(vectors, dtype=float)
    if len(edges) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    mid = pos[edges[:, 0]] + 0.5 * vec
    lmax = float(np.max(np.linalg.norm(vec, axis=1)))
    cutoff = lmax * (1 + 1e-9) + 1e-12
    if cutoff <= cell.max_cutoff:
        pr = cell.pairs_within(mid, cutoff)
        a, b, dm = pr.i, pr.j, pr.d
    else:  # tiny cell: every pair of edges
        a, b = np.triu_indices(len(edges), 1)
        dm = cell.minimum_image(mid[b] - mid[a])[0]
    share = (
        (edges[a, 0] == edges[b, 0])
        | (edges[a, 0] == edges[b, 1])
        | (edges[a, 1] == edges[b, 0])
        | (edges[a, 1] == edges[b, 1])
    )
    a, b, dm = a[~share], b[~share], dm[~share]
    p1 = -0.5 * vec[a]
    p2 = dm - 0.5 * vec[b]
    hit = _segments_cross(p1, vec[a], p2, vec[b])
    return np.stack([a[hit], b[hit]], axis=1).astype(np.int64)


@dataclass(frozen=True)
class Tiling:
    """A force tiling (see the module docstring for every convention). Built by :func:`tile`.

    Lengths in height space (``heights``, ``gamma``, ``tiles``, ``residual``) are in units of
    ``force_unit`` F0; ``imbalance`` is in F0. Particle indices are those of the snapshot.
    """

    #: (N_v, 2) vertex heights, one per face, each for one fixed copy of its face (unwrapped);
    #: defined up to a common translation (fixed so that their mean is 0).
    heights: np.ndarray
    #: (2, 2) Γ, columns Γx (along a = (Lx, 0)) and Γy (along b = (Δ, Ly)).
    gamma: np.ndarray
    #: F0 per height unit (the mean edge force ⟨|f|⟩ by default).
    force_unit: float
    #: "force" (h_R − h_L = f_c) or "rotated" (h_R − h_L = R₊₉₀ f_c).
    convention: str
    #: (E, 2) tiled edges (i, j) (snapshot indices), and their index into ``snapshot.pairs``.
    edges: np.ndarray
    #: (E,) each tiled edge's row in ``snapshot.pairs``.
    edge_index: np.ndarray
    #: (E, 2) edge vectors r_c (minimum image of x_j − x_i), in the snapshot's length unit.
    edge_vectors: np.ndarray
    #: (E, 2) force of i on j per edge, in height units.
    edge_forces: np.ndarray
    #: (E, 2) faces left and right of each edge (looking along r_c).
    edge_faces: np.ndarray
    #: (E, 2) integer winding m_c: h_R − h_L + Γ m_c = f_c holds for the stored face copies.
    edge_winding: np.ndarray
    #: (E, 2) least-squares misfit (h_R − h_L + Γ m_c) − f_c per edge, height units.
    residual: np.ndarray
    #: faces as lists of particle indices around them (each face's boundary walk).
    faces: list = field(repr=False)
    #: (N, 2) net force on each particle from the tiled edges (F0); NaN for removed particles.
    imbalance: np.ndarray = field(repr=False)
    #: (N,) |imbalance| / ⟨|f|⟩ of the tiled edges; NaN for removed particles.
    imbalance_relative: np.ndarray = field(repr=False)
    #: per particle, its tile polygon (k, 2) (vertices CCW, height units), None if removed.
    tiles: list = field(repr=False)
    #: (N,) signed tile areas (height units², > 0 for a compressive CCW tile), 0 if removed.
    tile_areas: np.ndarray = field(repr=False)
    #: indices of the particles not tiled (rattlers, small components, no edges).
    removed: np.ndarray = field(repr=False)
    #: Σ = Σ_c r_c ⊗ f_c of the tiled edges (F0 · length), Σ_ab = Σ r_a f_b.
    virial: np.ndarray = field(repr=False)
    #: the real-space cell (columns a, b).
    cell_matrix: np.ndarray = field(repr=False)
    #: number of particles of the snapshot.
    n_total: int = 0
    #: the edge set tiled (:func:`edge_set_label`): "all", "contact+repulsion", "threshold=F"
    #: or "kinds=[...],min_force=F" for an explicit selection.
    edge_set: str = "all"
    #: the height unit's name (:data:`FORCE_UNITS`, or "custom" for a float): "mean" (⟨|f|⟩),
    #: "supplement" (σ_xy·L_2000/15: Γyy = 15·√(N/2000)), "F0"; :attr:`force_unit` is its value in F0.
    unit_name: str = "mean"

    def with_force_unit(self, force_unit) -> Tiling:
        """This tiling in another height unit: heights, Γ, edge forces, residuals and tiles
        multiplied by ``self.force_unit / new_unit`` (tile areas by its square); the network,
        imbalances (F0) and virial (F0·a) unchanged.

        Parameters
        ----------
        force_unit : "mean", "supplement", "F0" or float > 0
            As in :func:`tile` (:func:`resolve_force_unit`); computed from this tiling (⟨|f|⟩ of
            its edges, its Γyy), so ``tile(s).with_force_unit(u)`` equals ``tile(s, force_unit=u)``
            to round-off.
        """
        u0 = float(self.force_unit)
        unit, name = resolve_force_unit(
            force_unit,
            mean_force=float(np.mean(np.linalg.norm(self.edge_forces, axis=1))) * u0,
            gamma_yy=self.gamma_yy * u0,
            n_particles=self.n_total,
        )
        k = u0 / unit
        return replace(
            self,
            heights=self.heights * k,
            gamma=self.gamma * k,
            force_unit=unit,
            unit_name=name,
            edge_forces=self.edge_forces * k,
            residual=self.residual * k,
            tiles=[None if t is None else t * k for t in self.tiles],
            tile_areas=self.tile_areas * k * k,
        )

    # ----- sizes -----
    @property
    def n_vertices(self) -> int:
        """N_v: number of faces = tiling vertices."""
        return self.heights.shape[0]

    @property
    def n_edges(self) -> int:
        """Number E of tiled edges."""
        return self.edges.shape[0]

    @property
    def n_particles(self) -> int:
        """Number of tiled particles (N minus the removed ones)."""
        return self.n_total - len(self.removed)

    @property
    def euler_ok(self) -> bool:
        """Euler's relation on the torus: N_v = N_edges − N_particles."""
        return self.n_vertices == self.n_edges - self.n_particles

    # ----- derived quantities, our index order (docs/conventions.md) -----
    @property
    def gamma_force(self) -> np.ndarray:
        """Γ in the ``"force"`` convention (equal to :attr:`gamma` unless rotated); all the
        derived quantities below use it."""
        return self.gamma if self.convention == "force" else _ROT90.T @ self.gamma

    @property
    def gamma_square(self) -> np.ndarray:
        """Γ of the unsheared square cell of the same area, ``Γ C⁻¹ √(Lx Ly)`` with ``C`` the
        real-space cell (columns a, b), in the ``"force"`` convention: the height change across
        that square cell along x (column 0) and y (column 1). Equal to :attr:`gamma_force` for a
        square box at zero shear offset Δ. **[choice]** The supplement's Eqs. 4–16 assume a
        square unsheared box (L = √(Lx Ly)); in a sheared Lees–Edwards cell Γy also contains
        −(Δ/Lx) Γx, so the derived quantities σ, 𝒩1, 𝒫, μ use this matrix (det is unchanged)."""
        return _square(self.gamma, self.convention, self.cell_matrix)

    @property
    def gamma_yy(self) -> float:
        """Γyy of :attr:`gamma_square` (the supplement's σ = Γyy of Eq. 4)."""
        return float(self.gamma_square[1, 1])

    @property
    def sigma(self) -> float:
        """σ_F = (Γyy − Γxx)/2 of :attr:`gamma_square` (Eq. 4; = L σ_xy of the tension-positive
        stress, > 0 for γ̇ > 0), height units."""
        g = self.gamma_square
        return 0.5 * float(g[1, 1] - g[0, 0])

    @property
    def n1(self) -> float:
        """𝒩1 = Γyx + Γxy of :attr:`gamma_square` (Eq. 5; = L N1, N1 = σ_xx − σ_yy)."""
        g = self.gamma_square
        return float(g[0, 1] + g[1, 0])

    @property
    def p(self) -> float:
        """𝒫 = Γyx − Γxy of :attr:`gamma_square` (Eq. 6; = 2 L P > 0 under compression)."""
        g = self.gamma_square
        return float(g[1, 0] - g[0, 1])

    @property
    def area(self) -> float:
        """A = |Γx × Γy| = |det Γ| (Eq. 16), height units²."""
        return float(abs(np.linalg.det(self.gamma)))

    @property
    def rho_v(self) -> float:
        """ρ_v = N_v / A (Fig. 5)."""
        return self.n_vertices / self.area

    @property
    def mu(self) -> float:
        """Stress anisotropy μ = √(𝒩1² + 4σ²)/𝒫 (Eq. 14)."""
        return float(np.hypot(self.n1, 2 * self.sigma) / self.p)

    @property
    def mu_approx(self) -> float:
        """μ ≈ 2σ_F/𝒫 (Eq. 15)."""
        return 2 * self.sigma / self.p

    @property
    def stress(self) -> np.ndarray:
        """Tension-positive stress of the tiled edges, ``σ = −Σ/(Lx Ly)`` (docs/conventions.md),
        in F0/a² (times 6π for σ0)."""
        m = self.cell_matrix
        return -self.virial / abs(m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0])

    @property
    def mu_stress(self) -> float:
        """τ/(2P) of the symmetrised edge stress, ``P = −(σxx + σyy)/2``:
        ``√((σxx − σyy)² + (σxy + σyx)²)/(−(σxx + σyy))``."""
        s = self.stress
        return float(np.hypot(s[0, 0] - s[1, 1], s[0, 1] + s[1, 0]) / -(s[0, 0] + s[1, 1]))

    @property
    def gamma_virial(self) -> np.ndarray:
        """Γ predicted from the virial of the tiled edges (:func:`gamma_from_virial`), in height
        units and the ``"force"`` convention; equals :attr:`gamma_force` for a balanced network."""
        return gamma_from_virial(self.virial, self.cell_matrix) / self.force_unit

    @property
    def box(self) -> Cell:
        """The periodic force box spanned by Γx, Γy (:meth:`forcespace.Cell.from_gamma`)."""
        return Cell.from_gamma(self.gamma)

    def wrapped_heights(self) -> np.ndarray:
        """Heights wrapped into the parallelogram ``h = Γ s``, ``s ∈ [0, 1)²`` (Eq. 25)."""
        return self.box.wrap(self.heights, domain="parallelogram")[0]

    def summary(self) -> dict:
        """The scalar results as a dict (for reports and the results file)."""
        rel = self.imbalance_relative[np.isfinite(self.imbalance_relative)]
        return {
            "n_particles": self.n_particles,
            "n_removed": int(len(self.removed)),
            "n_edges": self.n_edges,
            "n_vertices": self.n_vertices,
            "edge_set": self.edge_set,
            "euler_ok": self.euler_ok,
            "force_unit": self.force_unit,
            "unit_name": self.unit_name,
            "gamma_xx": float(self.gamma[0, 0]),
            "gamma_yx": float(self.gamma[1, 0]),
            "gamma_xy": float(self.gamma[0, 1]),
            "gamma_yy": float(self.gamma[1, 1]),
            "gamma_square_yy": self.gamma_yy,
            "sigma": self.sigma,
            "n1": self.n1,
            "p": self.p,
            "area": self.area,
            "rho_v": self.rho_v,
            "mu": self.mu,
            "mu_approx": self.mu_approx,
            "mu_stress": self.mu_stress,
            "imbalance_median": float(np.median(rel)) if rel.size else float("nan"),
            "imbalance_max": float(np.max(rel)) if rel.size else float("nan"),
            "residual_rms": float(np.sqrt(np.mean(np.sum(self.residual**2, axis=1)))),
        }


def edge_set_label(edges) -> str:
    """The canonical name of an edge set (``edges=`` of :func:`tile`): ``"all"``,
    ``"contact+repulsion"`` or ``"threshold=F"`` (F as ``repr(float)``); raises
    :class:`~forcespace.errors.ParameterError` for anything else."""
    if isinstance(edges, str):
        if edges in EDGE_SETS:
            return edges
        if edges.startswith("threshold="):
            return edge_set_label({"threshold": edges.split("=", 1)[1]})
    elif isinstance(edges, dict) and set(edges) == {"threshold"}:
        try:
            f = float(edges["threshold"])
        except (TypeError, ValueError):
            f = float("nan")
        if np.isfinite(f) and f >= 0:
            return f"threshold={f!r}"
        raise ParameterError(
            f"edges threshold must be a number >= 0 (fraction of the mean |f|), got {edges['threshold']!r}"
        )
    raise ParameterError(
        f"edges must be one of {list(EDGE_SETS)} or {{'threshold': F}} (F >= 0, fraction of the mean |f| of "
        f"all pairs), got {edges!r}"
    )


def _resolve_edges(snapshot: Snapshot, edges, kinds, min_force):
    """(kinds, min_force, label) of an edge set; ``min_force`` is relative to the mean |f| of
    the selected kinds over all pairs. ``edges=None``: the explicit ``kinds``/``min_force``."""
    if edges is None:
        label = "all" if kinds is None and min_force == 0 else f"kinds={kinds!r},min_force={float(min_force)!r}"
        return kinds, float(min_force), label
    if kinds is not None or min_force != 0:
        raise ParameterError("pass either edges= or kinds=/min_force=, not both")
    label = edge_set_label(edges)
    if label == "all":
        return None, 0.0, label
    if label == "contact+repulsion":
        present = [k for k in _CONTACT_REPULSION if k in snapshot.forces]
        if not present:
            raise ParameterError(
                f"edges='contact+repulsion' needs contact or repulsion forces; the snapshot has {sorted(snapshot.forces)}"
            )
        return present, CONTACT_REPULSION_THRESHOLD, label
    return None, float(label.split("=", 1)[1]), label


def _select_edges(snapshot: Snapshot, kinds, min_force: float):
    if not isinstance(snapshot, Snapshot):
        raise ParameterError(f"snapshot must be a forcespace.Snapshot, got {type(snapshot).__name__}")
    n = snapshot.n_particles
    pairs = np.asarray(snapshot.pairs)
    if pairs.ndim != 2 or pairs.shape[1] != 2:
        raise ParameterError(f"snapshot.pairs must have shape (m, 2), got {pairs.shape}")
    if pairs.shape[0] == 0:
        raise ParameterError("the snapshot has no contacts (no pairs): nothing to tile")
    if pairs.min() < 0 or pairs.max() >= n:
        bad = int(np.flatnonzero((pairs < 0).any(axis=1) | (pairs >= n).any(axis=1))[0])
        raise ParameterError(
            f"snapshot.pairs[{bad}] = {tuple(map(int, pairs[bad]))} has an index out of range 0..{n - 1}"
        )
    if np.any(pairs[:, 0] == pairs[:, 1]):
        bad = int(np.flatnonzero(pairs[:, 0] == pairs[:, 1])[0])
        raise ParameterError(f"snapshot.pairs[{bad}] pairs particle {pairs[bad, 0]} with itself")
    key = np.sort(pairs, axis=1)
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 1):
        bad = int(first[np.flatnonzero(counts > 1)[0]])
        raise ParameterError(f"snapshot.pairs lists the pair {tuple(map(int, pairs[bad]))} more than once")
    if kinds is not None:
        kinds = [kinds] if isinstance(kinds, str) else list(kinds)
        if not kinds:
            raise ParameterError(f"kinds must be None (all) or a non-empty list among {sorted(FORCE_KINDS)}")
        missing = [k for k in kinds if k in FORCE_KINDS and k not in snapshot.forces]
        if missing and len(missing) == len(kinds):
            raise ParameterError(f"the snapshot has none of the kinds {kinds}; it has {sorted(snapshot.forces)}")
    f = snapshot.total_force(kinds)
    if not np.all(np.isfinite(f)):
        bad = int(np.flatnonzero((~np.isfinite(f)).any(axis=1))[0])
        raise ParameterError(f"the force of pair {bad} {tuple(map(int, pairs[bad]))} is not finite: {f[bad]}")
    pos = np.asarray(snapshot.positions, dtype=float)
    if not np.all(np.isfinite(pos)):
        raise ParameterError("snapshot.positions must be finite")
    mag = np.linalg.norm(f, axis=1)
    if not (min_force >= 0 and np.isfinite(min_force)):
        raise ParameterError(f"min_force must be finite and >= 0 (fraction of the mean |f|), got {min_force}")
    keep = np.ones(len(f), dtype=bool)
    if min_force > 0:
        keep = mag > min_force * mag.mean()
    idx = np.flatnonzero(keep)
    if idx.size == 0:
        raise ParameterError("no pair carries a force above min_force: nothing to tile")
    return idx, pairs[idx], f[idx]


def _prune(n: int, edges: np.ndarray, remove_rattlers: bool, largest_component: bool) -> np.ndarray:
    """Mask of the edges kept after rattler removal and the largest-component selection."""
    keep = np.ones(len(edges), dtype=bool)
    if remove_rattlers:
        while True:
            deg = np.bincount(edges[keep].ravel(), minlength=n)
            bad = deg < 2
            drop = keep & (bad[edges[:, 0]] | bad[edges[:, 1]])
            if not drop.any():
                break
            keep &= ~drop
    if not keep.any():
        raise ParameterError("every particle is a rattler (fewer than 2 edges, removed repeatedly): nothing to tile")
    if largest_component:
        e = edges[keep]
        g = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        _, lab = connected_components(g, directed=False)
        used = np.zeros(n, dtype=bool)
        used[e.ravel()] = True
        sizes = np.bincount(lab[used])
        big = int(np.argmax(sizes))
        keep[keep] = lab[e[:, 0]] == big
    return keep


def _trace_faces(n: int, edges: np.ndarray, vec: np.ndarray, steps: np.ndarray):
    """Rotation system and faces. Half-edge 2c is i→j, 2c+1 is j→i. Returns (face of each
    half-edge, tail offset of each half-edge in its face's copy, list of faces as particle
    walks, CCW order of half-edges per particle as (tail-sorted array, start index per particle))."""
    ne = len(edges)
    tail = np.empty(2 * ne, dtype=np.int64)
    tail[0::2], tail[1::2] = edges[:, 0], edges[:, 1]
    hv = np.empty((2 * ne, 2))
    hv[0::2], hv[1::2] = vec, -vec
    hstep = np.empty((2 * ne, 2), dtype=np.int64)
    hstep[0::2], hstep[1::2] = steps, -steps
    ang = np.arctan2(hv[:, 1], hv[:, 0])
    order = np.lexsort((ang, tail))  # by particle, then CCW
    start = np.searchsorted(tail[order], np.arange(n + 1))
    cw = np.empty(2 * ne, dtype=np.int64)  # the outgoing half-edge before h in CCW order
    pos_sorted = np.arange(2 * ne)
    first = start[tail[order]]
    count = start[tail[order] + 1] - first
    prev_pos = first + (pos_sorted - first - 1) % count
    cw[order] = order[prev_pos]
    twin = np.arange(2 * ne) ^ 1
    nxt = cw[twin]
    face = np.full(2 * ne, -1, dtype=np.int64)
    off = np.zeros((2 * ne, 2), dtype=np.int64)
    faces, windings = [], []
    nf = 0
    for h0 in range(2 * ne):
        if face[h0] >= 0:
            continue
        walk = []
        o = np.zeros(2, dtype=np.int64)
        h = h0
        while face[h] < 0:
            face[h] = nf
            off[h] = o
            walk.append(int(tail[h]))
            o = o + hstep[h]
            h = nxt[h]
        windings.append(o.copy())
        faces.append(walk)
        nf += 1
    return face, off, faces, np.array(windings), order, start


def tile(
    snapshot: Snapshot,
    kinds=None,
    force_unit="mean",
    remove_rattlers: bool = True,
    *,
    largest_component: bool = True,
    min_force: float = 0.0,
    convention: str = "force",
    check_planarity: bool = True,
    check_euler: bool = True,
    edges=None,
) -> Tiling:
    """The force tiling of a snapshot (spec force-space §1; conventions in the module docstring).

    Parameters
    ----------
    snapshot : forcespace.Snapshot
        Positions, cell, pairs (i, j) and the force of i on j by kind (F0).
    edges : None, "all", "contact+repulsion" or {"threshold": F}
        The edge set (recorded as :attr:`Tiling.edge_set`): ``"all"`` every interacting pair with
        its total force; ``"contact+repulsion"`` contact + repulsion forces of the pairs where
        they exceed 1 % of their mean over all pairs (:data:`EDGE_SETS`); ``{"threshold": F}``
        every pair with its total force when ``|f| > F·⟨|f|⟩`` (mean over all pairs). In each
        case Γ is the Γ of the stress of exactly the tiled forces (Σ_c r_c ⊗ f_c of the edges
        kept), not of the snapshot's total stress. ``None`` (default): ``kinds`` and
        ``min_force`` below (both left at their defaults = ``"all"``).
    kinds : None or list of str
        Force kinds summed into the edge force; ``None`` (default, spec choice): every kind
        present, i.e. every interacting pair with its total pair force.
    force_unit : "mean", "supplement", "F0" or float > 0
        Height unit (:func:`resolve_force_unit`, recorded as :attr:`Tiling.force_unit` [F0] and
        :attr:`Tiling.unit_name`): ``"mean"`` (default) = the mean ``|f_c|`` of the tiled edges;
        ``"supplement"`` = σ_xy·L_2000/15, so that Γyy = 15·√(N/2000) (15 at the supplement's
        N = 2000; needs Γyy > 0); ``"F0"`` = 1; a float = that many F0.
    remove_rattlers : bool
        Remove particles with fewer than 2 edges, repeatedly (default True).
    largest_component : bool
        Keep only the largest connected component of the network (default True).
    min_force : float ≥ 0
        Drop pairs with ``|f_c| ≤ min_force · ⟨|f|⟩`` (all pairs) before tiling (default 0: keep all).
    convention : "force" or "rotated"
        ``h_R − h_L = f_c`` (docs/conventions.md) or ``h_R − h_L = R₊₉₀ f_c``.
    check_planarity, check_euler : bool
        Raise ``ValueError`` when two edges cross, or when ``N_v ≠ N_edges − N_particles`` (the
        network does not embed cellularly on the torus, and Γ is not determined).

    Returns
    -------
    Tiling

    Length: about 170 lines, 45 of them this documentation of the parameters; the body is one
    pass (edges, rattlers, component, the heights around each face, the checks) over arrays it
    shares step to step, each step already a helper where it stands alone.
    """
    if convention not in ("force", "rotated"):
        raise ParameterError(f"convention must be 'force' or 'rotated', got {convention!r}")
    kinds, min_force, edge_set = _resolve_edges(snapshot, edges, kinds, min_force)
    idx, edges, f = _select_edges(snapshot, kinds, float(min_force))
    n = snapshot.n_particles
    keep = _prune(n, edges, remove_rattlers, largest_component)
    idx, edges, f = idx[keep], edges[keep], f[keep]
    cell = snapshot.cell
    pos = np.asarray(snapshot.positions, dtype=float)
    vec, steps = cell.minimum_image(pos[edges[:, 1]] - pos[edges[:, 0]])
    steps = steps.astype(np.int64)
    if np.any(np.linalg.norm(vec, axis=1) == 0):
        bad = int(np.flatnonzero(np.linalg.norm(vec, axis=1) == 0)[0])
        raise ParameterError(f"pair {tuple(map(int, edges[bad]))} joins two particles at the same position")
    if check_planarity:
        cr = find_crossings(cell, pos, edges, vec)
        if len(cr):
            shown = ", ".join(f"{tuple(map(int, edges[a]))}×{tuple(map(int, edges[b]))}" for a, b in cr[:5])
            raise ParameterError(
                f"the network is not planar: {len(cr)} pairs of edges cross (e.g. {shown}); "
                "select fewer pairs (kinds, min_force) or pass check_planarity=False"
            )

    mean_f = float(np.mean(np.linalg.norm(f, axis=1)))
    if isinstance(force_unit, str) and force_unit not in FORCE_UNITS:
        resolve_force_unit(force_unit, mean_force=mean_f, gamma_yy=1.0, n_particles=1)  # raises
    # Solved in F0 (rhs = −f), then divided by the unit: "supplement" needs Γ in F0 first.
    # The system below is written as h_L − h_R − Γ m_c = rhs, so rhs = −f̃ for h_R − h_L = f̃.
    rhs = -(f if convention == "force" else f @ _ROT90.T)

    face, off, faces, windings, order, start = _trace_faces(n, edges, vec, steps)
    nv = len(faces)
    used = np.zeros(n, dtype=bool)
    used[edges.ravel()] = True
    removed = np.flatnonzero(~used)
    n_part = int(used.sum())
    ne = len(edges)
    if check_euler and nv != ne - n_part:
        wrapped = int(np.sum(np.any(windings != 0, axis=1)))
        raise ParameterError(
            f"Euler check failed: N_v = {nv} faces but N_edges − N_particles = {ne} − {n_part} = "
            f"{ne - n_part} ({wrapped} faces wind around the torus): the network does not span the "
            "periodic cell as a cellular embedding, so Γ is not determined"
        )

    fl, fr = face[0::2], face[1::2]
    wind = off[0::2] + steps - off[1::2]
    # Unknowns: H_1..H_{nv-1} (H_0 = 0 fixes the translation), Γ_{α,a}, Γ_{α,b}.
    rows = np.concatenate([np.arange(ne)] * 4)
    cols = np.concatenate([fl, fr, np.full(ne, nv), np.full(ne, nv + 1)])
    vals = np.concatenate([np.ones(ne), -np.ones(ne), -wind[:, 0].astype(float), -wind[:, 1].astype(float)])
    a_full = sp.csr_matrix((vals, (rows, cols)), shape=(ne, nv + 2))
    a = a_full[:, 1:].tocsc()
    ata = (a.T @ a).tocsc()
    try:
        lu = splu(ata)
    except RuntimeError as e:
        raise ParameterError(f"the height equations are singular ({e}): the network does not determine Γ") from None
    x = lu.solve(a.T @ rhs)
    for _ in range(2):  # iterative refinement: least squares to round-off
        r = rhs - a @ x
        x = x + lu.solve(a.T @ r)
    if not np.all(np.isfinite(x)):
        raise ParameterError("the height equations are singular: the network does not determine Γ")
    heights = np.vstack([np.zeros((1, 2)), x[: nv - 1]])
    gamma = x[nv - 1 :].T.copy()  # rows of x: Γ_{α,a}, Γ_{α,b} → columns
    shift = heights.mean(axis=0)
    heights = heights - shift
    residual = rhs - (heights[fl] - heights[fr] - wind @ gamma.T)  # = (h_R − h_L + Γ m) − f̃
    unit, unit_name = resolve_force_unit(
        force_unit,
        mean_force=mean_f,
        gamma_yy=float(_square(gamma, convention, snapshot.cell_matrix)[1, 1]),
        n_particles=n,
    )
    heights, gamma, residual, fh = heights / unit, gamma / unit, residual / unit, f / unit

    # Per-particle imbalance (F0) from the tiled edges: f acts on j, −f on i.
    net = np.zeros((n, 2))
    np.add.at(net, edges[:, 1], f)
    np.add.at(net, edges[:, 0], -f)
    net[~used] = np.nan
    rel = np.linalg.norm(net, axis=1) / mean_f

    # Tile of each particle: faces left of its outgoing half-edges, in CCW order, in the copy
    # adjacent to the particle's home image.
    tiles = [None] * n
    areas = np.zeros(n)
    hface = heights[face] - off @ gamma.T
    for i in np.flatnonzero(used):
        hs = order[start[i] : start[i + 1]]
        poly = hface[hs]
        tiles[i] = poly
        xs, ys = poly[:, 0], poly[:, 1]
        areas[i] = 0.5 * float(np.sum(xs * np.roll(ys, -1) - np.roll(xs, -1) * ys))

    virial = vec.T @ f
    return Tiling(
        heights=heights,
        gamma=gamma,
        force_unit=unit,
        convention=convention,
        edges=edges,
        edge_index=idx,
        edge_vectors=vec,
        edge_forces=fh,
        edge_faces=np.stack([fl, fr], axis=1),
        edge_winding=wind,
        residual=residual,
        faces=faces,
        imbalance=net,
        imbalance_relative=rel,
        tiles=tiles,
        tile_areas=areas,
        removed=removed,
        virial=virial,
        cell_matrix=np.array(snapshot.cell_matrix, dtype=float),
        n_total=n,
        edge_set=edge_set,
        unit_name=unit_name,
    )


def tile_all(snapshots, *, progress: bool | None = None, keep_on_interrupt: bool = True, **kwargs) -> list[Tiling]:
    """:func:`tile` every snapshot of ``snapshots`` (an iterable of :class:`forcespace.Snapshot`),
    each with the same keyword arguments ``**kwargs`` of :func:`tile` (``edges``, ``force_unit``,
    ...), in order, with a tqdm progress bar when ``progress`` (None, the default: only when
    stderr is a terminal; False: none). On Ctrl-C (``KeyboardInterrupt``) with ``keep_on_interrupt`` the tilings finished so far
    are returned (a ``RuntimeWarning`` says how many); otherwise the interrupt propagates."""
    import warnings

    from tqdm.auto import tqdm

    from ._progress import show_progress

    out: list[Tiling] = []
    try:
        for snap in tqdm(snapshots, desc="tiling", unit="snapshot", disable=not show_progress(progress)):
            out.append(tile(snap, **kwargs))
    except KeyboardInterrupt:
        if not keep_on_interrupt:
            raise
        warnings.warn(f"interrupted: returning the {len(out)} tilings finished", RuntimeWarning, stacklevel=2)
    return out


# The results-file record (tiling/NNNN) is forcespace.store.tiling; the old names here:
__getattr__ = moved(__name__, {"write_tiling": "forcespace.store.tiling", "read_tiling": "forcespace.store.tiling"})
