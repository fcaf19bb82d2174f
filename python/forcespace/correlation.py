"""Pair correlation g2(h) of tiling vertices in the periodic force box (spec force-space §2,
supplement Eq. 17, Figs. 2, 7, 11, 12).

Definition (spec §2): for ``N_v`` vertices (heights, in the tiling's height unit: the mean edge
force ⟨|f|⟩ by default, or the supplement's σ_xy·L_2000/15, see
:func:`forcespace.tiling.resolve_force_unit`; every h, ``h_max`` and Γ below is in that unit) in
the parallelogram spanned by the columns Γx, Γy of Γ (area ``A = |det Γ|``),

    g2(h) = A / (N_v (N_v − 1)) · ⟨Σ_{i≠j} δ(h − (h_j − h_i))⟩,

with ``h_j − h_i`` the exact minimum image in the skewed box. Every ordered pair counts, so
``g2(h) = g2(−h)``; an ideal gas (independent uniform points) gives 1. Histogram estimate: counts
per bin divided by the bin area. ``grid="cartesian"``: an ``n × n`` square grid on
``[−h_max, h_max)²`` (axis 0 = h_x, as ``numpy.histogram2d``; requires ``√2·h_max`` ≤ half the
box's smallest width); ``grid="polar"``: rings of ``|h| < h_max`` times ``n_theta`` sectors of
``θ = atan2(h_y, h_x) ∈ [−π, π)``; with ``n_theta = 1`` the radial average of Eq. 17.

Averages over snapshots (each with its own Γ and N_v) are plain means of the per-snapshot g2,
with the standard error of the mean; for one snapshot the error is the Poisson error of the counts
(``√(m/c)·g2``, m = 2 when ±h fall in the same bin, i.e. radial bins, else 1).

The pair loop runs in Rust (``forcespace._core.pair_histogram`` → ``forcespace_analysis::g2``:
rayon over i; ``forcespace_cell::CellList`` when the box is many cut-offs wide, else every
unordered pair with the reduced-basis minimum image; each pair binned at ±h);
:func:`pair_counts_numpy` is the brute-force numpy twin used by the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .cell import Cell, reduced_basis
from .deprecation import moved
from .errors import ParameterError

__all__ = [
    "G2",
    "g2",
    "radial_g2",
    "pair_counts",
    "pair_counts_numpy",
    "bonded_pair_counts",
    "lobe_angles",
    "LobeAngles",
    "PAIRS",
]


def _as_points(points) -> np.ndarray:
    p = np.ascontiguousarray(np.asarray(points, dtype=np.float64))
    if p.ndim != 2 or p.shape[1] != 2:
        raise ParameterError(f"heights must have shape (n, 2), got {p.shape}")
    if p.shape[0] < 2:
        raise ParameterError(f"heights must hold at least 2 vertices, got {p.shape[0]}")
    if not np.all(np.isfinite(p)):
        raise ParameterError("heights must be finite")
    return p


def _as_gamma(gamma) -> np.ndarray:
    g = np.ascontiguousarray(np.asarray(gamma, dtype=np.float64))
    if g.shape != (2, 2) or not np.all(np.isfinite(g)):
        raise ParameterError(f"gamma must be a finite (2, 2) array (columns Γx, Γy), got shape {g.shape}")
    if abs(np.linalg.det(g)) == 0:
        raise ParameterError("gamma has zero area (|det Γ| = 0)")
    return g


def _check_grid(grid, h_max, bins, n_theta):
    if grid not in ("cartesian", "polar"):
        raise ParameterError(f"grid must be 'cartesian' or 'polar', got {grid!r}")
    if not (np.isfinite(h_max) and h_max > 0):
        raise ParameterError(f"h_max must be finite and > 0, got {h_max}")
    if int(bins) != bins or bins < 1:
        raise ParameterError(f"bins must be an integer >= 1, got {bins}")
    if int(n_theta) != n_theta or n_theta < 1:
        raise ParameterError(f"n_theta must be an integer >= 1, got {n_theta}")


def pair_counts(heights, gamma, grid="cartesian", h_max=10.0, bins=100, n_theta=1):
    """Ordered-pair counts of minimum images ``h_j − h_i`` (Rust kernel).

    ``heights``: (N_v, 2) vertex heights (N_v ≥ 2); ``gamma``: the (2, 2) Γ of the box, columns
    Γx, Γy (docs/conventions.md), in the same height unit (the tiling's: ⟨|f|⟩ by default);
    ``grid``: ``"cartesian"`` (``bins`` × ``bins`` squares on [−h_max, h_max)², axis 0 = h_x) or
    ``"polar"`` (``bins`` rings of |h| on [0, h_max) × ``n_theta`` sectors of
    θ = atan2(h_y, h_x) ∈ [−π, π)); ``h_max`` (> 0) in height units.

    Returns ``(counts (int64, (bins, bins) or (bins, n_theta)), bin_areas, A)``: each bin's area
    (height units², the grid's shape) and A = |det Γ| (height units²). Raises ``ValueError``
    if the grid does not fit in the box (see module docstring)."""
    _check_grid(grid, h_max, bins, n_theta)
    g = _as_gamma(gamma)
    _check_fits(g, grid, h_max)
    return _core.pair_histogram(g, _as_points(heights), grid, float(h_max), int(bins), int(n_theta))


def _check_fits(g: np.ndarray, grid: str, h_max: float) -> None:
    max_cut = Cell.from_gamma(g).max_cutoff
    lim = max_cut / np.sqrt(2) if grid == "cartesian" else max_cut
    if h_max > lim * (1 + 1e-12):
        raise ParameterError(
            f"h_max = {h_max} is out of range for this box; allowed: 0 < h_max <= {lim:.6g} "
            f"({'√2·' if grid == 'cartesian' else ''}h_max must not exceed half the box's smallest width)"
        )


def _minimum_image_numpy(d: np.ndarray, red: np.ndarray, red_inv: np.ndarray) -> np.ndarray:
    """Exact minimum image: the shortest of the 3×3 reduced-basis images around the rounded
    reduced fractional coordinates (component arithmetic, no Rust)."""
    dx, dy = d[:, 0], d[:, 1]
    b0 = -np.round(red_inv[0, 0] * dx + red_inv[0, 1] * dy)
    b1 = -np.round(red_inv[1, 0] * dx + red_inv[1, 1] * dy)
    best_x, best_y, best_n2 = dx, dy, np.full(dx.shape, np.inf)
    for da in (-1.0, 0.0, 1.0):
        for db in (-1.0, 0.0, 1.0):
            m0, m1 = b0 - da, b1 - db
            cx = dx + red[0, 0] * m0 + red[0, 1] * m1
            cy = dy + red[1, 0] * m0 + red[1, 1] * m1
            n2 = cx * cx + cy * cy
            better = n2 < best_n2
            best_x = np.where(better, cx, best_x)
            best_y = np.where(better, cy, best_y)
            best_n2 = np.where(better, n2, best_n2)
    return np.stack([best_x, best_y], axis=1)


def _bin_separations(d, grid, h_max, bins, n_theta) -> np.ndarray:
    """Flat counts (row-major over the grid) of the separations ``d`` (k, 2), the kernel's bin
    rules: Cartesian ``floor((h + h_max)·bins/(2 h_max))`` per axis; polar rings of ``|h|`` on
    ``[0, h_max)`` × sectors of θ ∈ [−π, π)."""
    size = bins * bins if grid == "cartesian" else bins * n_theta
    if grid == "cartesian":
        scale = bins / (2.0 * h_max)
        fx = np.floor((d[:, 0] + h_max) * scale)
        fy = np.floor((d[:, 1] + h_max) * scale)
        ok = (fx >= 0) & (fy >= 0) & (fx < bins) & (fy < bins)
        k = fx[ok].astype(np.int64) * bins + fy[ok].astype(np.int64)
    else:
        r = np.hypot(d[:, 0], d[:, 1])
        ok = r < h_max
        ir = np.minimum((r[ok] / h_max * bins).astype(np.int64), bins - 1)
        th = np.arctan2(d[ok, 1], d[ok, 0])
        it = np.minimum(((th + np.pi) / (2 * np.pi) * n_theta).astype(np.int64), n_theta - 1)
        k = ir * n_theta + it
    return np.bincount(k, minlength=size)


def bonded_pair_counts(tiling, grid="cartesian", h_max=10.0, bins=100, n_theta=1) -> np.ndarray:
    """Ordered-pair counts of the **bonded** vertex pairs of a tiling on the grid of
    :func:`pair_counts`: the faces left and right of an edge (``tiling.edge_faces``), each
    unordered pair once (two faces sharing several edges are one pair), both orders (±h), with
    the exact minimum image of ``h_j − h_i`` in the box Γ (height units). Subtracted from the
    all-pair counts they give the non-bonded counts (``g2(..., pairs="non-bonded")``).

    ``tiling``: a :class:`forcespace.tiling.Tiling` (its heights, Γ and edge_faces); ``grid``,
    ``h_max`` (height units of the tiling, ⟨|f|⟩ by default), ``bins`` and ``n_theta`` as in
    :func:`pair_counts`. Returns the int64 counts, shape (bins, bins) or (bins, n_theta)."""
    _check_grid(grid, h_max, bins, n_theta)
    g = _as_gamma(tiling.gamma)
    red = reduced_basis(g)
    ef = np.sort(np.asarray(tiling.edge_faces, dtype=np.int64), axis=1)
    ef = np.unique(ef[ef[:, 0] != ef[:, 1]], axis=0)
    h = _as_points(tiling.heights)
    d = _minimum_image_numpy(h[ef[:, 1]] - h[ef[:, 0]], red, np.linalg.inv(red))
    c = _bin_separations(np.vstack([d, -d]), grid, h_max, bins, n_theta)
    shape = (bins, bins) if grid == "cartesian" else (bins, n_theta)
    return c.reshape(shape)


def pair_counts_numpy(heights, gamma, grid="cartesian", h_max=10.0, bins=100, n_theta=1, chunk=512):
    """Brute-force numpy twin of :func:`pair_counts`: all ``N (N − 1)`` ordered pairs, minimum
    image by Lagrange–Gauss reduction and the 3×3 nearest reduced images, same bin rules.

    ``heights``, ``gamma``, ``grid``, ``h_max``, ``bins``, ``n_theta``: as in :func:`pair_counts`
    (height units); ``chunk``: how many vertices i are paired with every j per numpy batch
    (memory ∝ chunk·N; the result does not depend on it). Returns what :func:`pair_counts`
    returns."""
    _check_grid(grid, h_max, bins, n_theta)
    p = _as_points(heights)
    g = _as_gamma(gamma)
    area = abs(float(np.linalg.det(g)))
    red = reduced_basis(g)
    red_inv = np.linalg.inv(red)
    _check_fits(g, grid, h_max)
    cutoff = h_max * np.sqrt(2) if grid == "cartesian" else h_max
    n = len(p)
    shape = (bins, bins) if grid == "cartesian" else (bins, n_theta)
    counts = np.zeros(shape[0] * shape[1], dtype=np.int64)
    for s in range(0, n, chunk):
        i = np.arange(s, min(n, s + chunk))
        d = (p[None, :, :] - p[i, None, :]).reshape(-1, 2)
        not_self = (np.arange(n)[None, :] != i[:, None]).ravel()
        d = _minimum_image_numpy(d[not_self], red, red_inv)
        r = np.hypot(d[:, 0], d[:, 1])
        d = d[r < cutoff]
        counts += _bin_separations(d, grid, h_max, bins, n_theta)
    if grid == "cartesian":
        dx = 2.0 * h_max / bins
        areas = np.full(shape, dx * dx)
    else:
        edges = np.linspace(0, h_max, bins + 1)
        ring = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2) / n_theta
        areas = np.repeat(ring[:, None], n_theta, axis=1)
    return counts.reshape(shape), areas, area


@dataclass(frozen=True)
class G2:
    """A g2 histogram averaged over snapshots (see the module docstring).

    ``g2``, ``err`` have the grid's shape; ``edges`` = ``(h_x edges, h_y edges)`` for the
    Cartesian grid or ``(|h| edges, θ edges)`` for the polar grid (height units, radians).
    ``per_snapshot`` holds every snapshot's g2, ``counts`` the summed ordered-pair counts.
    ``n_vertices``: (n_snapshots,) N_v of each snapshot; ``areas``: the area of each bin (the
    grid's shape, height units², the same for every snapshot), the divisor of the counts.
    ``pairs``: which vertex pairs were counted, ``"all"`` or ``"non-bonded"`` (:func:`g2`).
    Height units: those of the tilings (⟨|f|⟩ by default, or the supplement's unit)."""

    grid: str
    edges: tuple
    g2: np.ndarray
    err: np.ndarray
    counts: np.ndarray
    per_snapshot: np.ndarray
    n_vertices: np.ndarray
    areas: np.ndarray
    pairs: str = "all"

    @property
    def n_snapshots(self) -> int:
        """The number of snapshots averaged (rows of ``per_snapshot``)."""
        return self.per_snapshot.shape[0]

    @property
    def centers(self) -> tuple:
        """Bin centres along both axes."""
        return tuple(0.5 * (e[1:] + e[:-1]) for e in self.edges)


def _snapshots(data):
    """(heights, gamma) pairs from a Tiling, a list of Tilings, or (heights, gamma) pairs."""
    if hasattr(data, "heights") and hasattr(data, "gamma"):
        return [(data.heights, data.gamma)]
    if isinstance(data, tuple) and len(data) == 2 and np.asarray(data[1]).shape == (2, 2) and np.ndim(data[0]) == 2:
        return [data]
    out = []
    for item in data:
        if hasattr(item, "heights") and hasattr(item, "gamma"):
            out.append((item.heights, item.gamma))
        else:
            h, g = item
            out.append((h, g))
    if not out:
        raise ParameterError("no snapshots given")
    return out


#: The vertex-pair sets of :func:`g2` (``pairs=``): ``"all"`` every ordered pair (Eq. 17),
#: ``"non-bonded"`` without the pairs of faces that share an edge (:func:`bonded_pair_counts`).
PAIRS = ("all", "non-bonded")


def g2(data, grid="cartesian", h_max=10.0, bins=100, n_theta=1, method="rust", pairs="all") -> G2:
    """g2(h) of tiling vertices, averaged over snapshots (spec §2, Figs. 2 and 11).

    ``data``: a :class:`forcespace.tiling.Tiling`, a list of them, or ``(heights, gamma)``
    pairs (heights (N_v, 2) and Γ (2, 2), columns Γx, Γy, same height unit). ``h_max`` and the
    bins in height units. ``grid``: ``"cartesian"`` (``bins`` × ``bins`` squares on
    [−h_max, h_max]²) or ``"polar"`` (``bins`` rings × ``n_theta`` sectors of θ).
    ``method="numpy"`` uses the brute-force twin (slow, for checks); ``"rust"`` the engine.

    ``pairs``: ``"all"`` (default, Eq. 17: every ordered pair i ≠ j) or ``"non-bonded"``
    (issue 22, reading (b)): the pairs of faces that share an edge — whose separation is that
    edge's force, 60–65 % of the pairs at |h| < 0.066 — are left out
    (:func:`bonded_pair_counts`; needs Tilings). The normalisation stays ``A/(N_v(N_v − 1))``,
    so ``g2_nb = g2 − g2_bonded`` is the non-bonded part of g2 and → 1 where no bonded pair
    reaches (|h| beyond the largest edge force)."""
    if method not in ("rust", "numpy"):
        raise ParameterError(f"method must be 'rust' or 'numpy', got {method!r}")
    if pairs not in PAIRS:
        raise ParameterError(f"pairs must be one of {list(PAIRS)}, got {pairs!r}")
    count = pair_counts if method == "rust" else pair_counts_numpy
    snaps = _snapshots(data)
    tilings = None
    if pairs == "non-bonded":
        tilings = [data] if hasattr(data, "edge_faces") else list(data)
        if not all(hasattr(t, "edge_faces") for t in tilings):
            raise ParameterError("pairs='non-bonded' needs Tilings (their edge_faces name the bonded pairs)")
    per, total, nv = [], None, []
    areas = None
    for k, (h, gm) in enumerate(snaps):
        c, a, area = count(h, gm, grid, h_max, bins, n_theta)
        if tilings is not None:
            c = c - bonded_pair_counts(tilings[k], grid, h_max, bins, n_theta)
            if np.any(c < 0):
                raise ParameterError("bonded pair counts exceed the all-pair counts: inconsistent minimum images")
        n = len(h)
        per.append(area / (n * (n - 1.0)) * c / a)
        total = c if total is None else total + c
        areas = a
        nv.append(n)
    per = np.array(per)
    mean = per.mean(axis=0)
    if len(per) > 1:
        err = per.std(axis=0, ddof=1) / np.sqrt(len(per))
    else:
        m = 2.0 if (grid == "polar" and n_theta == 1) else 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            err = np.where(total > 0, mean * np.sqrt(m / np.maximum(total, 1)), np.nan)
    if grid == "cartesian":
        e = np.linspace(-h_max, h_max, bins + 1)
        edges = (e, e.copy())
    else:
        edges = (np.linspace(0, h_max, bins + 1), np.linspace(-np.pi, np.pi, n_theta + 1))
    return G2(grid, edges, mean, err, total, per, np.array(nv), areas, pairs)


def radial_g2(data, h_max=10.0, bins=200, method="rust", pairs="all") -> G2:
    """The radial g2(|h|) of Eq. 17 (rings of equal width on ``[0, h_max)``): a polar
    :func:`g2` with one sector. ``result.g2`` and ``result.err`` have shape (bins, 1).

    ``data``, ``method`` and ``pairs`` as in :func:`g2`; ``h_max`` in height units (the
    tilings': ⟨|f|⟩ by default); ``bins`` the number of rings."""
    return g2(data, grid="polar", h_max=h_max, bins=bins, n_theta=1, method=method, pairs=pairs)


@dataclass(frozen=True)
class LobeAngles:
    """Lobe angles of the butterfly pattern (Fig. 11), degrees in [0, 180), θ1 < θ2, with
    jackknife errors over snapshots (NaN for one snapshot); the angular profile used.

    ``theta1``, ``theta2``: θ1 < θ2 (degrees, counter-clockwise from +h_x, in [0, 180));
    ``err1``, ``err2``: their jackknife errors (degrees; NaN for one snapshot); ``theta``:
    (n_theta,) the sector centres of the folded profile (degrees, on [0, 180)); ``profile``:
    (n_theta,) the snapshot-mean g2 − 1 in the shell per sector, smoothed as used."""

    theta1: float
    theta2: float
    err1: float
    err2: float
    theta: np.ndarray
    profile: np.ndarray


def _two_maxima(profile: np.ndarray, smooth: int):
    """Angles (degrees, [0, 180)) of the two highest local maxima of a π-periodic profile on
    n equal sectors of [0, π), after a circular moving average over ``smooth`` sectors, each
    refined by a parabola through the maximum and its neighbours."""
    n = len(profile)
    if smooth > 1:
        k = np.ones(smooth) / smooth
        ext = np.concatenate([profile[-smooth:], profile, profile[:smooth]])
        profile = np.convolve(ext, k, mode="same")[smooth:-smooth]
    left, right = np.roll(profile, 1), np.roll(profile, -1)
    peaks = np.flatnonzero((profile > left) & (profile >= right))
    if len(peaks) < 2:
        raise ParameterError("the angular profile of g2 − 1 has fewer than two maxima in the shell: no butterfly lobes")
    top = peaks[np.argsort(profile[peaks])[::-1][:2]]
    out = []
    for p in top:
        y0, y1, y2 = profile[(p - 1) % n], profile[p], profile[(p + 1) % n]
        den = y0 - 2 * y1 + y2
        delta = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        out.append(((p + 0.5 + delta) * 180.0 / n) % 180.0)
    return sorted(out), profile


def lobe_angles(data, h_shell=(0.25, 2.0), n_theta=72, smooth=3) -> LobeAngles:
    """Lobe angles θ1, θ2 of g2(h) (supplement Fig. 11–12), in degrees, of ``data`` (tilings
    as in :func:`g2`).

    **Definition [choice]**: take the ordered-pair counts in the shell
    ``h_shell[0] ≤ |h| < h_shell[1]`` (height units) on ``2·n_theta`` equal sectors of θ,
    fold θ and θ + π together (g2(h) = g2(−h), so the four lobes are two opposite pairs),
    normalise to g2 − 1 per sector, smooth circularly over ``smooth`` sectors, and take the
    two highest local maxima of the profile on [0°, 180°), refined by a parabola. θ is measured
    counter-clockwise from the +h_x axis; θ1 < θ2. Errors: jackknife over snapshots, each
    leave-one-out replicate's two maxima matched to θ1, θ2 by the smaller sum of axial
    distances (they were matched by order, so a lobe near 180° that a replicate put near 0°
    swapped columns: 58° where the matched error is 2.4°, issue 21). The two highest maxima
    are taken however weak the second is: a large error says it is not identified."""
    h0, h1 = float(h_shell[0]), float(h_shell[1])
    if not (0 <= h0 < h1 and np.isfinite(h1)):
        raise ParameterError(f"h_shell must be (h_in, h_out) with 0 <= h_in < h_out, got {h_shell}")
    if int(n_theta) != n_theta or n_theta < 4:
        raise ParameterError(f"n_theta must be an integer >= 4, got {n_theta}")
    if int(smooth) != smooth or smooth < 1:
        raise ParameterError(f"smooth must be an integer >= 1, got {smooth}")
    snaps = _snapshots(data)
    # Rings of width h0 .. h1: one ring [0, h1) minus [0, h0) by a two-ring grid when h0 > 0.
    profs = []
    for h, gm in snaps:
        nb = 2 * int(n_theta)
        if h0 > 0:
            # ring bins of width (h1 − h0) starting at 0 only align if h1 = 2 h0: use two grids
            c1, _, area = pair_counts(h, gm, "polar", h1, 1, nb)
            c0, _, _ = pair_counts(h, gm, "polar", h0, 1, nb)
            c = (c1 - c0)[0]
        else:
            c, _, area = pair_counts(h, gm, "polar", h1, 1, nb)
            c = c[0]
        n = len(h)
        sector = np.pi * (h1**2 - h0**2) / nb
        g = area / (n * (n - 1.0)) * c / sector
        profs.append(0.5 * (g[:n_theta] + g[n_theta:]) - 1.0)
    profs = np.array(profs)
    # sectors of the folded profile start at θ = −π, i.e. sector k covers [k, k+1)·π/n_theta − π;
    # shift by π (a multiple of the π period) so that sector k covers [k, k + 1)·180°/n_theta.
    (t1, t2), prof = _two_maxima(profs.mean(axis=0), int(smooth))
    e1 = e2 = float("nan")
    k = len(profs)
    if k > 1:

        def circ(x, y):  # distance of two axial angles (degrees, period 180)
            return abs((x - y + 90.0) % 180.0 - 90.0)

        jk = []
        for drop in range(k):
            m = np.delete(profs, drop, axis=0).mean(axis=0)
            (a, b), _ = _two_maxima(m, int(smooth))
            # each replicate's lobes matched to the full sample's, not by their order on [0, 180):
            # a lobe near 180° that wraps to near 0° in a replicate would otherwise swap columns
            if circ(a, t1) + circ(b, t2) > circ(a, t2) + circ(b, t1):
                a, b = b, a
            jk.append((a, b))
        jk = np.array(jk)

        def jerr(col, ref):
            dev = (jk[:, col] - ref + 90.0) % 180.0 - 90.0
            return float(np.sqrt((k - 1) / k * np.sum((dev - dev.mean()) ** 2)))

        e1, e2 = jerr(0, t1), jerr(1, t2)
    theta = (np.arange(n_theta) + 0.5) * 180.0 / n_theta
    return LobeAngles(float(t1), float(t2), e1, e2, theta, prof)


# The results-file record (g2/<name>) is forcespace.store.g2; the old names here:
__getattr__ = moved(__name__, {"write_g2": "forcespace.store.g2", "read_g2": "forcespace.store.g2"})
