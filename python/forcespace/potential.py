"""Effective pair potential of the vertex gas (spec force-space §3, supplement Eqs. 22–23).

``V(h) = F(|h|) · [V2(h) + V_HC(|h|)]`` for a pair of vertices at separation ``h = h_j − h_i``
(heights in the tilings' height unit, the mean edge force ``<|f|>`` by default, or the
supplement's σ_xy·L_2000/15, :func:`forcespace.tiling.resolve_force_unit`; energies in k_B T,
β = 1), with

* ``V2(h) = −ln g2(h)`` on the Cartesian grid of the measured g2 **[choice, spec §3]** (the potential
  of mean force), symmetrised under ``h → −h``, low-count bins smoothed, empty bins a large
  finite value; bilinear interpolation between bin centres, ``V2 = 0`` outside the grid;
* the hard core ``V_HC = exp((h_HC/|h|)²) − 1``, ``h_HC = 0.02`` (Eq. 22);
* the Fermi cut-off ``F = 1/(1 + exp(k(|h| − h_CO)))``, ``h_CO = 10``, ``k = 3`` (Eq. 23);
* truncation: ``V = 0`` exactly for ``|h| ≥ range`` (default ``h_CO + 5`` where the cut-off is
  ``< 3e-7``, capped by the table's reach); the engine needs ``range ≤`` half the box's
  smallest width, or the image sum (``VertexGas(..., images=True)``) where it is wider.

:meth:`PairPotential.from_g2_anisotropy` builds the anisotropy-only ``V2 = −ln[g2/ḡ2(|h|)]``
(ḡ2 the radial mean, :func:`ring_mean`; issue 31, item 4b).

The hard core and the cut-off are evaluated analytically in the Rust engine (a table cannot
resolve the core's ``exp(1/h²)`` growth); values are capped at 1e12.
:func:`forcespace.boltzmann_inversion.iterative_boltzmann_inversion` refines V2 so that the
Monte Carlo's g2 matches a target g2 (spec §3, optional).
"""

from __future__ import annotations

import numpy as np

from . import _core
from .deprecation import moved
from .errors import ParameterError

__all__ = [
    "hard_core",
    "fermi_cutoff",
    "v2_from_g2",
    "v2_anisotropy_from_g2",
    "ring_mean",
    "PairPotential",
    "H_HC",
    "H_CO",
    "STEEPNESS",
    "ENERGY_FINITE",
]

#: Default hard-core height h_HC of Eq. 22 (height units; the supplement's 0.02, which the
#: pipeline's presets read in ⟨|f|⟩).
H_HC = 0.02
#: Default cut-off height h_CO of the Fermi factor, Eq. 23 (height units; the supplement's 10).
H_CO = 10.0
#: Default steepness k of the Fermi factor, Eq. 23 (per height unit; the supplement's 3).
STEEPNESS = 3.0
#: A configuration energy below this (k_B T) is finite: no pair inside the hard core or the wall
#: (an excluded pair costs at least the cap 1e12). The paper route's (p2) and the controlled
#: route's (iii) read it (:mod:`forcespace.verdict`, :mod:`forcespace.controlled`).
ENERGY_FINITE = 1e6


def hard_core(r, h_hc: float = H_HC) -> np.ndarray:
    """Eq. 22: ``exp((h_HC/|h|)²) − 1`` at distances ``r`` = |h| (array-like, height units),
    capped at 1e12 (k_B T, dimensionless with β = 1), with the hard-core height ``h_hc`` = h_HC
    (height units, default :data:`H_HC`)."""
    r = np.asarray(r, dtype=float)
    with np.errstate(divide="ignore", over="ignore"):
        x = (h_hc / r) ** 2
        return np.where(x > 27.7, 1e12, np.expm1(np.minimum(x, 27.7)))


def fermi_cutoff(r, h_co: float = H_CO, steepness: float = STEEPNESS) -> np.ndarray:
    """The Fermi factor of Eq. 23: ``1/(1 + exp(k(|h| − h_CO)))`` (dimensionless, in (0, 1)) at
    distances ``r`` = |h| (array-like, height units), with the cut-off height ``h_co`` = h_CO
    (height units, default :data:`H_CO`) and the ``steepness`` k (per height unit, default
    :data:`STEEPNESS`)."""
    r = np.asarray(r, dtype=float)
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(steepness * (r - h_co)))


def _uniform_centres(edges, name):
    e = np.asarray(edges, dtype=float)
    if e.ndim != 1 or len(e) < 3 or not np.all(np.isfinite(e)):
        raise ParameterError(f"{name} must be a finite 1D array of at least 3 bin edges, got shape {e.shape}")
    d = np.diff(e)
    if np.any(d <= 0) or np.max(np.abs(d - d.mean())) > 1e-9 * abs(d.mean()):
        raise ParameterError(f"{name} must be uniformly spaced and increasing")
    if abs(e[0] + e[-1]) > 1e-9 * (1 + abs(e[-1])):
        raise ParameterError(f"{name} must be symmetric about 0 (g2(h) = g2(-h)), got [{e[0]}, {e[-1]}]")
    return 0.5 * (e[1:] + e[:-1])


def v2_from_g2(
    edges_x, edges_y, g2, counts=None, min_count: float = 10.0, smooth: float = 1.0, empty_value: float = 20.0
):
    """``V2 = −ln g2`` on the bin centres of a Cartesian g2 histogram.

    ``g2`` has shape ``(len(edges_x) − 1, len(edges_y) − 1)``, axis 0 = h_x (as
    ``forcespace.correlation.g2(..., grid="cartesian")``); edges uniform and symmetric about 0.
    The histogram is first symmetrised, ``(g2(h) + g2(−h))/2``. Where ``counts`` (the pair counts
    behind each bin, same shape) are below ``min_count``, g2 is replaced by its count-weighted
    Gaussian smoothing (width ``smooth`` bins); bins still at 0 get ``V2 = empty_value``.
    Returns ``(x_nodes, y_nodes, v2)``; heights in the units of the edges, V2 in k_B T.
    """
    xc = _uniform_centres(edges_x, "edges_x")
    yc = _uniform_centres(edges_y, "edges_y")
    g = np.asarray(g2, dtype=float)
    if g.shape != (len(xc), len(yc)):
        raise ParameterError(
            f"g2 must have shape (len(edges_x)-1, len(edges_y)-1) = {(len(xc), len(yc))}, got {g.shape}"
        )
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ParameterError("g2 must be finite and >= 0 everywhere (use counts/min_count for empty bins)")
    if not (np.isfinite(empty_value) and empty_value > 0):
        raise ParameterError(f"empty_value must be finite and > 0, got {empty_value}")
    g = 0.5 * (g + g[::-1, ::-1])
    if counts is not None:
        from scipy.ndimage import gaussian_filter

        c = np.asarray(counts, dtype=float)
        if c.shape != g.shape:
            raise ParameterError(f"counts must have the shape of g2 {g.shape}, got {c.shape}")
        c = 0.5 * (c + c[::-1, ::-1])
        if smooth > 0:
            num = gaussian_filter(g * c, smooth, mode="nearest")
            den = gaussian_filter(c, smooth, mode="nearest")
            with np.errstate(invalid="ignore", divide="ignore"):
                gs = np.where(den > 0, num / np.where(den > 0, den, 1), 0.0)
            g = np.where(c < min_count, gs, g)
    with np.errstate(divide="ignore"):
        v2 = np.where(g > 0, -np.log(np.where(g > 0, g, 1.0)), empty_value)
    v2 = np.minimum(v2, empty_value)
    return xc, yc, v2


def ring_mean(x_nodes, y_nodes, values, ring_width=None):
    """The radial mean of ``values`` on the nodes ``x_nodes × y_nodes`` (``values[i, j]`` at
    ``(x_i, y_j)``, heights in any unit): the plain mean over the nodes whose ``|h|`` falls in each
    ring ``[k w, (k + 1) w)`` of width ``ring_width`` ``w`` (default: the smaller node spacing),
    each node standing for its equal-area bin. Returns ``(ring_index, mean)``: the ring of every
    node (same shape as ``values``) and the mean of each ring (rings with no node are NaN).
    This is the discretisation of ḡ2(|h|) in :func:`v2_anisotropy_from_g2`; rings beyond the
    grid's inscribed circle are covered only in the grid's corners."""
    x = np.asarray(x_nodes, dtype=float)
    y = np.asarray(y_nodes, dtype=float)
    v = np.asarray(values, dtype=float)
    if v.shape != (len(x), len(y)):
        raise ParameterError(f"values must have shape (len(x_nodes), len(y_nodes)) = {(len(x), len(y))}, got {v.shape}")
    if ring_width is None:
        ring_width = float(min(np.min(np.diff(x)), np.min(np.diff(y))))
    if not (np.isfinite(ring_width) and ring_width > 0):
        raise ParameterError(f"ring_width must be finite and > 0, got {ring_width}")
    r = np.hypot(x[:, None], y[None, :])
    ring = np.floor(r / ring_width * (1 + 1e-12)).astype(np.int64)
    n = int(ring.max()) + 1
    tot = np.bincount(ring.ravel(), weights=v.ravel(), minlength=n)
    cnt = np.bincount(ring.ravel(), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(cnt > 0, tot / np.where(cnt > 0, cnt, 1), np.nan)
    return ring, mean


def v2_anisotropy_from_g2(
    edges_x,
    edges_y,
    g2,
    counts=None,
    min_count: float = 10.0,
    smooth: float = 1.0,
    empty_value: float = 20.0,
    mean: str = "arithmetic",
):
    """The anisotropy-only ``V2 = −ln[g2(h)/ḡ2(|h|)]`` (issue 31, item 4b) on the bin centres of
    a Cartesian g2 histogram: g2 as in :func:`v2_from_g2` (symmetrised, low-count bins smoothed,
    empty bins at ``e^{−empty_value}``; arguments ``edges_x``, ``edges_y``, ``g2``, ``counts``,
    ``min_count``, ``smooth``, ``empty_value`` as there), divided by its radial mean ḡ2 over
    rings one bin wide (:func:`ring_mean`). With ``mean="arithmetic"`` (the issue's ḡ2) the
    ring mean of ``e^{−V2} − 1 = g2/ḡ2 − 1`` is 0 on every ring to round-off, so the second
    virial coefficient of V2 alone is 0 by construction and only the angular structure (the
    lobes) remains; the ring mean of V2 itself is then ≥ 0 (Jensen). With ``mean="geometric"``
    (ḡ2 = exp of the ring mean of ln g2) the ring mean of V2 is 0 instead. Returns
    ``(x_nodes, y_nodes, v2)``; heights in the units of the edges, V2 in k_B T."""
    if mean not in ("arithmetic", "geometric"):
        raise ParameterError(f"mean must be 'arithmetic' or 'geometric', got {mean!r}")
    x, y, v2 = v2_from_g2(edges_x, edges_y, g2, counts, min_count, smooth, empty_value)
    if mean == "arithmetic":
        ring, gbar = ring_mean(x, y, np.exp(-v2))
        return x, y, v2 + np.log(gbar[ring])
    ring, vbar = ring_mean(x, y, v2)
    return x, y, v2 - vbar[ring]


class PairPotential:
    """The vertex-gas pair potential ``V(h) = F(|h|)[V2(h) + V_HC(|h|)]`` (module docstring).

    Build with :meth:`from_table`, :meth:`from_g2`, or an analytic V2 (:meth:`gaussian`,
    :meth:`anisotropic_gaussian`, :meth:`ideal`). ``h_hc=None`` / ``h_co=None`` switch the hard
    core / the cut-off off. Call it on separations ``h`` (shape (n, 2)) to evaluate V.

    The constructor is internal (``core``: the engine's potential, ``description``: the
    parameters it was built with, recorded in the results file, ``table``: the V2 table, if
    any); heights in ⟨|f|⟩, V in k_B T.
    """

    def __init__(self, core, description: dict, table=None):
        self._core = core
        self.description = dict(description)
        self.table = table

    @staticmethod
    def _default_range(h_co, reach):
        r = (h_co + 5.0) if h_co is not None else reach
        return float(min(r, reach)) if reach is not None else float(r)

    @classmethod
    def from_table(
        cls,
        x_nodes,
        y_nodes,
        v2,
        *,
        h_hc=H_HC,
        h_co=H_CO,
        steepness=STEEPNESS,
        range=None,
        wall=None,
        compile=False,
        levels=None,
    ):
        """V2 on the nodes ``x_nodes × y_nodes`` (uniform, symmetric about 0; ``v2[i, j]`` at
        ``(x_i, y_j)``), bilinear in between, 0 outside. ``range`` defaults to
        ``min(h_CO + 5, largest |h| of the table)``. ``h_hc`` (Eq. 22), ``h_co`` and
        ``steepness`` (Eq. 23), in ⟨|f|⟩ and 1/⟨|f|⟩; None switches the term off.

        ``wall``: a hard wall, ``V = 1e12`` (an excluded pair) for ``|h| < wall`` (a core taken
        from the data's smallest separations, instead of or beside Eq. 22). ``compile``: the
        engine evaluates V through its compiled table (nested bilinear grids aligned with these
        nodes, ``levels`` = ``[(extent, spacing), ...]``, default (0.4, 0.01), (2, 0.025),
        (range, 0.1)): exact for a plain table; with Eqs. 22–23 within ~1e-3 k_BT (the exact
        form is kept below ``10 h_HC``); the hot loop then needs no ``exp``."""
        x = np.asarray(x_nodes, dtype=float)
        y = np.asarray(y_nodes, dtype=float)
        v = np.ascontiguousarray(v2, dtype=float)
        if x.ndim != 1 or y.ndim != 1 or len(x) < 2 or len(y) < 2:
            raise ParameterError("x_nodes and y_nodes must be 1D with at least 2 nodes")
        if v.shape != (len(x), len(y)):
            raise ParameterError(f"v2 must have shape (len(x_nodes), len(y_nodes)) = {(len(x), len(y))}, got {v.shape}")
        dx, dy = np.diff(x), np.diff(y)
        for name, d in (("x_nodes", dx), ("y_nodes", dy)):
            if np.any(d <= 0) or np.max(np.abs(d - d.mean())) > 1e-9 * abs(d.mean()):
                raise ParameterError(f"{name} must be uniformly spaced and increasing")
        reach = float(np.hypot(x[-1], y[-1]))
        if range is None:
            range = cls._default_range(h_co, reach)
        core = _core.VertexGasPotential.table(
            float(x[0]),
            float(dx.mean()),
            float(y[0]),
            float(dy.mean()),
            v,
            float(range),
            h_hc,
            h_co,
            float(steepness),
            None if wall is None else float(wall),
            bool(compile),
            None if levels is None else [(float(e), float(d)) for e, d in levels],
        )
        desc = dict(
            kind="table",
            h_hc=h_hc,
            h_co=h_co,
            steepness=steepness,
            range=float(range),
            wall=None if wall is None else float(wall),
            compiled=bool(compile),
        )
        return cls(core, desc, table=(x, y, v))

    @classmethod
    def from_g2(
        cls,
        edges_x,
        edges_y=None,
        g2=None,
        counts=None,
        *,
        min_count=10.0,
        smooth=1.0,
        empty_value=20.0,
        h_hc=H_HC,
        h_co=H_CO,
        steepness=STEEPNESS,
        range=None,
        wall=None,
        compile=False,
        levels=None,
        pairs=None,
    ):
        """``V2 = −ln g2`` (:func:`v2_from_g2`) plus Eqs. 22–23 (``wall``, ``compile``, ``levels``:
        as :meth:`from_table`). ``g2`` may also be a
        ``forcespace.correlation.G2`` (Cartesian grid) given as ``edges_x`` alone; otherwise
        ``edges_x``, ``edges_y`` are its bin edges (⟨|f|⟩) and ``counts`` its pair counts per
        bin. Bins with fewer than ``min_count`` counts are smoothed over ``smooth`` bins; empty
        bins get V2 = ``empty_value`` (k_B T). ``h_hc``, ``h_co``, ``steepness`` and ``range``:
        as :meth:`from_table`.

        ``pairs`` (recorded as ``description["g2_pairs"]``): which vertex pairs entered g2,
        ``"all"`` (Eq. 17, the paper's V2) or ``"non-bonded"`` (issue 22, reading (b): faces
        sharing an edge left out, :func:`forcespace.correlation.g2` ``pairs=``); default: the
        G2's own ``pairs``, else ``"all"``. With a G2 given, a different ``pairs`` is an error."""
        return cls._from_g2(
            lambda ex, ey, g, c: v2_from_g2(ex, ey, g, c, min_count, smooth, empty_value),
            (edges_x, edges_y, g2, counts),
            pairs,
            dict(h_hc=h_hc, h_co=h_co, steepness=steepness, range=range, wall=wall, compile=compile, levels=levels),
        )

    @classmethod
    def from_g2_anisotropy(
        cls,
        edges_x,
        edges_y=None,
        g2=None,
        counts=None,
        *,
        mean="arithmetic",
        min_count=10.0,
        smooth=1.0,
        empty_value=20.0,
        h_hc=H_HC,
        h_co=H_CO,
        steepness=STEEPNESS,
        range=None,
        wall=None,
        compile=False,
        levels=None,
    ):
        """The anisotropy-only potential ``V2 = −ln[g2/ḡ2(|h|)]`` (:func:`v2_anisotropy_from_g2`,
        ``mean`` as there) plus Eqs. 22–23; its V2 has zero second virial coefficient by
        construction, so in the supplement's literal box only the periodic images make the free
        energy depend on μ beyond the area. ``g2`` may be a ``forcespace.correlation.G2``
        (Cartesian grid) given as ``edges_x`` alone; otherwise ``edges_x``, ``edges_y`` are its
        bin edges (⟨|f|⟩) and ``counts`` its pair counts. ``min_count``, ``smooth``,
        ``empty_value``, ``h_hc``, ``h_co``, ``steepness``, ``range``, ``wall``, ``compile``,
        ``levels``: as :meth:`from_g2`. Recorded as ``description["v2"] = "anisotropy-only"``
        with ``description["radial_mean"]`` = ``mean``."""
        return cls._from_g2(
            lambda ex, ey, g, c: v2_anisotropy_from_g2(ex, ey, g, c, min_count, smooth, empty_value, mean),
            (edges_x, edges_y, g2, counts),
            None,
            dict(h_hc=h_hc, h_co=h_co, steepness=steepness, range=range, wall=wall, compile=compile, levels=levels),
            v2="anisotropy-only",
            radial_mean=mean,
        )

    @classmethod
    def _from_g2(cls, v2_of, g2_input, pairs, table: dict, **described):
        """The table of :meth:`from_g2` and :meth:`from_g2_anisotropy`, written once:
        ``g2_input`` = ``(edges_x, edges_y, g2, counts)`` as they were given — a
        ``forcespace.correlation.G2`` as ``edges_x`` is unpacked (Cartesian only; its counts
        unless ``counts`` is given; its ``pairs``, which ``pairs`` must not contradict) —, V2 on
        the bin centres by ``v2_of(edges_x, edges_y, g2, counts)`` → ``(x, y, v2)``, the potential
        by :meth:`from_table` with the keywords ``table``, and ``description`` updated with
        ``g2_pairs`` (the G2's, else ``pairs``, else ``"all"``) and ``described``."""
        edges_x, edges_y, g2, counts = g2_input
        g2_pairs = "all" if pairs is None else pairs
        if hasattr(edges_x, "g2") and hasattr(edges_x, "edges"):
            res = edges_x
            if getattr(res, "grid", "cartesian") != "cartesian":
                raise ParameterError("the potential needs a Cartesian g2 grid, got a polar one")
            edges_x, edges_y, g2 = res.edges[0], res.edges[1], res.g2
            counts = res.counts if counts is None else counts
            g2_pairs = getattr(res, "pairs", "all")
            if pairs is not None and pairs != g2_pairs:
                raise ParameterError(f"pairs={pairs!r} but the g2 given counts {g2_pairs!r} pairs")
        if g2_pairs not in ("all", "non-bonded"):
            raise ParameterError(f"pairs must be 'all' or 'non-bonded', got {g2_pairs!r}")
        pot = cls.from_table(*v2_of(edges_x, edges_y, g2, counts), **table)
        pot.description.update(g2_pairs=g2_pairs, **described)
        return pot

    @classmethod
    def gaussian(cls, amplitude, width, range, *, h_hc=None, h_co=None, steepness=STEEPNESS):
        """Analytic V2 = amplitude·exp(−|h|²/(2 width²)) (tests): ``amplitude`` in k_B T,
        ``width`` and ``range`` in ⟨|f|⟩; ``h_hc``, ``h_co``, ``steepness``: as :meth:`from_table`."""
        core = _core.VertexGasPotential.gaussian(
            float(amplitude), float(width), float(range), h_hc, h_co, float(steepness)
        )
        return cls(core, dict(kind="gaussian", amplitude=amplitude, width=width, range=range, h_hc=h_hc, h_co=h_co))

    @classmethod
    def anisotropic_gaussian(cls, amplitude, w1, w2, theta, range, *, h_hc=None, h_co=None, steepness=STEEPNESS):
        """Analytic V2 = amplitude·exp(−(h·e1)²/(2w1²) − (h·e2)²/(2w2²)), e1 = (cos θ, sin θ):
        ``amplitude`` in k_B T, ``w1``, ``w2`` and ``range`` in ⟨|f|⟩, ``theta`` in radians;
        ``h_hc``, ``h_co``, ``steepness``: as :meth:`from_table`."""
        core = _core.VertexGasPotential.anisotropic_gaussian(
            float(amplitude), float(w1), float(w2), float(theta), float(range), h_hc, h_co, float(steepness)
        )
        return cls(
            core,
            dict(
                kind="anisotropic_gaussian",
                amplitude=amplitude,
                w1=w1,
                w2=w2,
                theta=theta,
                range=range,
                h_hc=h_hc,
                h_co=h_co,
            ),
        )

    @classmethod
    def ideal(cls):
        """V = 0 (range 0): the ideal vertex gas."""
        return cls(_core.VertexGasPotential.zero(0.0, None, None, STEEPNESS), dict(kind="ideal", range=0.0))

    @property
    def range(self) -> float:
        """Truncation range: V = 0 for |h| ≥ range (height units)."""
        return self._core.range

    def __call__(self, h) -> np.ndarray:
        """V at separations ``h`` (n, 2) (k_B T)."""
        h = np.atleast_2d(np.asarray(h, dtype=float))
        return np.asarray(self._core.eval(h))

    def __repr__(self) -> str:
        return f"PairPotential({self.description})"


# The results-file record (potential/) is forcespace.store.potential and the IBI refinement
# forcespace.boltzmann_inversion (it runs the vertex gas, a layer above); the old names here:
__getattr__ = moved(
    __name__,
    {
        "write_potential": "forcespace.store.potential",
        "iterative_boltzmann_inversion": "forcespace.boltzmann_inversion",
    },
)
