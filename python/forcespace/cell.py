"""Periodic parallelogram cells: the Lees–Edwards box and the force-space box.

Conventions (shared with the Rust crate ``forcespace-cell``):

* Points are Cartesian ``(n, 2)`` float arrays in the caller's length unit (particle radius ``a``
  for the simulator, mean edge force for the force box).
* A difference ``d = x_j - x_i`` points from i to j.
* An image offset ``(n_a, n_b)`` refers to the lattice vectors as given: the minimum image of
  ``d`` is ``d + n_a a + n_b b``. For the Lees–Edwards box ``n_b`` counts crossings of the sheared
  boundary: the x velocity of j's image is ``U_j,x + n_b γ̇ Ly``.

:class:`Cell` wraps the Rust cell (its Lagrange–Gauss reduction gives the exact minimum image).
:func:`reduced_basis` is the one numpy lattice reduction of the package: the brute-force twin
used by ``correlation.pair_counts_numpy`` and, through :func:`smallest_width`, by the pipeline
to fit the g2 histogram into a tiling's box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .errors import ParameterError

__all__ = ["Cell", "Pairs", "reduced_basis", "smallest_width"]


@dataclass(frozen=True)
class Pairs:
    """Pairs ``i < j`` within a cut-off: indices ``i``, ``j``, minimum-image ``d = x_j - x_i``
    ((m, 2), pointing from i to j, in the cell's length unit), ``r = |d|``, and ``offset``
    ((m, 2) integers ``(n_a, n_b)``): ``d = x_j - x_i + n_a a + n_b b`` with ``a``, ``b`` the
    cell's lattice vectors."""

    i: np.ndarray
    j: np.ndarray
    d: np.ndarray
    r: np.ndarray
    offset: np.ndarray

    def __len__(self) -> int:
        return len(self.i)


def reduced_basis(basis) -> np.ndarray:
    """Lagrange–Gauss reduction of the columns of ``basis`` (2×2; numpy): columns ``u``, ``v``
    with ``|u| ≤ |v|`` and ``|u·v| ≤ |u|²/2``, spanning the same lattice."""
    b = np.asarray(basis, dtype=float)
    u, v = b[:, 0].copy(), b[:, 1].copy()
    if u @ u > v @ v:
        u, v = v, u
    while True:
        m = np.round((u @ v) / (u @ u))
        v = v - m * u
        if v @ v >= u @ u:
            return np.stack([u, v], axis=1)
        u, v = v, u


def smallest_width(basis) -> float:
    """Smallest perpendicular width of the periodic parallelogram spanned by the columns of
    ``basis``: the area over the longer reduced basis vector (:func:`reduced_basis`)."""
    r = reduced_basis(basis)
    u, v = r[:, 0], r[:, 1]
    area = abs(u[0] * v[1] - u[1] * v[0])
    return float(area / max(np.linalg.norm(u), np.linalg.norm(v)))


def _points(x, name: str) -> np.ndarray:
    arr = np.ascontiguousarray(np.asarray(x, dtype=np.float64))
    if arr.ndim == 1 and arr.shape == (2,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f"{name} must have shape (n, 2), got {arr.shape}")
    return arr


class Cell:
    """A periodic parallelogram spanned by lattice vectors ``a`` and ``b``.

    Build it with :meth:`lees_edwards` (simulation box) or :meth:`from_gamma` (force-space box),
    or directly from two vectors. The minimum image is exact for every shape (the basis is
    Lagrange–Gauss reduced; rounding fractional coordinates is not enough for skewed cells).
    """

    def __init__(self, a, b, *, _kind: str = "vectors"):
        a = np.asarray(a, dtype=np.float64).reshape(2)
        b = np.asarray(b, dtype=np.float64).reshape(2)
        self._core = _core.Cell(float(a[0]), float(a[1]), float(b[0]), float(b[1]))
        self._kind = _kind

    @classmethod
    def lees_edwards(cls, lx: float, ly: float, strain: float = 0.0) -> Cell:
        """Lees–Edwards box ``a = (Lx, 0)``, ``b = (Δ, Ly)``, ``Δ = strain·Ly mod Lx``.

        ``lx``, ``ly`` in units of the small radius ``a``; ``strain`` (γ) dimensionless.
        """
        self = cls.__new__(cls)
        self._core = _core.Cell.lees_edwards(float(lx), float(ly), float(strain))
        self._kind = "lees-edwards"
        return self

    @classmethod
    def from_gamma(cls, gamma) -> Cell:
        """Force-space box from Γ (2×2): columns ``Γx = (Γxx, Γyx)`` and ``Γy = (Γxy, Γyy)``,
        i.e. ``gamma[:, 0]`` and ``gamma[:, 1]``; heights in units of the mean edge force."""
        g = np.asarray(gamma, dtype=np.float64)
        if g.shape != (2, 2):
            raise ParameterError(f"gamma must have shape (2, 2), got {g.shape}")
        return cls(g[:, 0], g[:, 1], _kind="force-box")

    @property
    def matrix(self) -> np.ndarray:
        """2×2 array whose columns are ``a`` and ``b``."""
        return self._core.matrix()

    @property
    def a(self) -> np.ndarray:
        """The first lattice vector (column 0 of ``matrix``), in the cell's length unit."""
        return self.matrix[:, 0]

    @property
    def b(self) -> np.ndarray:
        """The second lattice vector (column 1 of ``matrix``), in the cell's length unit."""
        return self.matrix[:, 1]

    @property
    def area(self) -> float:
        """``|a × b|`` (length²)."""
        return self._core.area

    @property
    def widths(self) -> tuple[float, float]:
        """Perpendicular widths of the cell along its two reduced directions (length)."""
        return tuple(self._core.widths)

    @property
    def max_cutoff(self) -> float:
        """Half the smallest perpendicular width: the largest allowed pair cut-off."""
        return self._core.max_cutoff

    def wrap(self, points, domain: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Wrap points into the cell. ``domain="parallelogram"``: fractional coordinates in
        [0, 1)²; ``domain="box"``: the box aligned with ``a`` (for Lees–Edwards the rectangle
        [0, Lx) × [0, Ly)). Default: ``"box"`` for Lees–Edwards cells, else ``"parallelogram"``.
        Returns ``(wrapped, offsets)`` with ``wrapped = r + n_a a + n_b b``."""
        if domain is None:
            domain = "box" if self._kind == "lees-edwards" else "parallelogram"
        if domain not in ("box", "parallelogram"):
            raise ParameterError(f"domain must be 'box' or 'parallelogram', got {domain!r}")
        return self._core.wrap(_points(points, "points"), domain == "box")

    def minimum_image(self, d) -> tuple[np.ndarray, np.ndarray]:
        """Exact minimum image of differences ``d`` ((n, 2) or (2,)): ``(images, offsets)``."""
        return self._core.minimum_image(_points(d, "d"))

    def pairs_within(self, points, cutoff: float) -> Pairs:
        """All pairs ``i < j`` of ``points`` ((n, 2), the cell's length unit) with minimum-image
        distance ``< cutoff`` (cell lists), sorted by
        ``(i, j)``. ``cutoff`` must lie in ``(0, max_cutoff]``."""
        return Pairs(*self._core.pairs_within(_points(points, "points"), float(cutoff)))

    def __repr__(self) -> str:
        a, b = self.a, self.b
        return f"Cell(a=({a[0]:.6g}, {a[1]:.6g}), b=({b[0]:.6g}, {b[1]:.6g}), kind={self._kind})"
