"""The spinodal diagnosis of a vertex-gas potential: the second-virial coefficient ``B`` and
``ρ_v·B`` at the data's vertex density (issue 22, item 1).

Convention (**sign: an attraction makes B positive**)::

    B = ∫_{|h| < range} (e^{−V(h)} − 1) d²h          [height units², i.e. <|f|>²]

over the disk of the potential's range, with ``V`` the potential exactly as the Monte Carlo
evaluates it (:class:`forcespace.potential.PairPotential`: the V2 table, the hard core of Eq. 22,
the Fermi factor of Eq. 23, a wall). ``B`` is the integral of the Mayer function, i.e.
``−2 B2`` of the usual virial expansion ``βΠ/ρ = 1 + B2 ρ + …``. Hard disks of diameter d
(``V = ∞`` inside d, 0 outside): ``B = −π d²``, so ``ρ_v·B = −π d² ρ_v < 0``; a square well
(``∞`` inside d, ``−ε`` on ``d < |h| < λd``): ``B = −π d² + (e^{ε} − 1) π d² (λ² − 1)``. For
``V = −ln g2`` alone, ``B = ∫ (g2 − 1) d²h``.

Why it decides the free-energy route. In the second-virial (mean-field) approximation of Eq. 26,
``ε(A) = −M ln(1 + B/A)`` with ``M = N_v(N_v − 1)/2`` pairs, and the free energy of spec §5 as a
function of the box area is

    F(A) = ε(A) − N_v ln A + N_v f_p* A,    d²F/dA² = (N_v/A²)(1 − ρ_v B) + O(B²/A²),

``ρ_v = N_v/A``. Where ``ρ_v·B > 1`` F is concave in A: **no pressure f_p* puts a minimum of
F(A) at that density** (the mean-field gas is past its spinodal; the Jacobian ``−ln|dA/dμ|`` of
the μ-parametrisation is O(1), not O(N_v), and does not change this). :func:`diagnose` gives
``ρ_v·B`` at the data's ρ_v with its statistical error; :meth:`Spinodal.reason` is the one-line
reason a route quotes when F(μ) has no minimum.

What is shown and what is heuristic. Shown: B and ρ_v·B of the potential the Monte Carlo
samples, with their errors. Heuristic: that ρ_v·B > 1 rules out an F minimum — it is the
second-virial (mean-field) reading; a potential that reproduces a homogeneous g2 can be stable
with S(0) > 2, so it is a diagnosis, not a proof (docs/theory-validation.md).

**The disc's fraction of the cell** (issue 31, item 5). With ``V = −ln g2`` alone, g2's
normalisation (``A/(N_v(N_v − 1))`` over the whole periodic cell) makes ``∫(g2 − 1) d²h = 0``
over the whole cell to O(1/N_v): a disc that covers a large part of the cell has its B pulled
towards 0 by construction (at N = 500 the main job's range 9.3 covers ≈ 46 % of the cell; its
"before the spinodal" points read ≫ 1 at N = 2000). :func:`diagnose` therefore records
``disc_fraction = π range² / A_cell`` (``A_cell`` the data's mean |det Γ|) and
:attr:`Spinodal.disc_flagged` where it exceeds :data:`DISC_FRACTION_LIMIT` = 25 %; the reason
line then says so: such a reading is not a diagnosis either way.

Errors: the bootstrap over snapshots of the Cartesian g2 (each resample's mean g2 becomes a
potential by the same rule, :func:`forcespace.potential.v2_from_g2`, and its B is computed on the
same quadrature) combined in quadrature with the relative standard error of ρ_v over the
tilings (the two are treated as independent).

Units: heights in the mean edge force <|f|>, energies in k_B T (β = 1), B in <|f|>², ρ_v in
<|f|>⁻², ρ_v·B dimensionless. Analysis only: no file I/O (the record is
:mod:`forcespace.store.potential`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .averages import format_pm
from .errors import ParameterError
from .potential import PairPotential, v2_from_g2

__all__ = [
    "CONVENTION",
    "DISC_FRACTION_LIMIT",
    "Spinodal",
    "quadrature",
    "second_virial_b",
    "bootstrap_b",
    "diagnose",
    "mean_field_curvature",
    "range_reason",
]

#: The sign convention, as stored with every record.
CONVENTION = "B = integral of (exp(-V) - 1) d^2h over |h| < range (attraction: B > 0); spinodal at rho_v*B = 1"

#: Largest fraction π range²/A_cell of the data's cell that the disc of B may cover before the
#: diagnosis is flagged (:attr:`Spinodal.disc_flagged`): beyond it g2's normalisation over the
#: cell pulls B towards 0.
DISC_FRACTION_LIMIT = 0.25

# Radial pieces of the quadrature: (outer radius, ring width); fine near 0 for the hard core
# (h_HC = 0.02) and the small-|h| peak of g2, coarser where the table's bins are.
_RINGS = ((0.1, 0.002), (0.5, 0.005), (3.0, 0.05), (np.inf, 0.1))


def quadrature(r_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes ``(n, 2)`` [height units] and weights ``(n,)`` [height units²] of a polar midpoint
    rule on the disk ``|h| < r_max``: rings of width 0.002 below |h| = 0.1 (the hard core), 0.005
    to 0.5, 0.05 to 3, 0.1 beyond (ring edges on multiples of the width in each piece, a last
    narrower ring up to ``r_max``), and on each ring ``max(32, 2π r / width)`` equally spaced
    angles (fixed offset of half a step). The weights sum to π r_max² to round-off. Ring edges at
    round radii make a step of V at such a radius (a hard wall of diameter 0.5, 1, …) integrate
    exactly; elsewhere a step at radius d costs at most 2π d × the local ring width. On the
    pipeline's potentials of the shipped study (range 4–12, bilinear tables of 0.35-wide bins)
    B agrees with a grid 4–10× finer in every piece to 0.3 % (the bootstrap errors are 15–50 %),
    at ~75 000 nodes for range 9.6."""
    r_max = float(r_max)
    if not (np.isfinite(r_max) and r_max > 0):
        raise ParameterError(f"r_max must be finite and > 0, got {r_max}")
    edges = [0.0]
    for outer, width in _RINGS:
        stop = min(outer, r_max)
        n = int(np.floor((stop - edges[-1]) / width + 1e-9))
        start = edges[-1]
        edges.extend((start + width * np.arange(1, n + 1)).tolist())
        if stop - edges[-1] > 1e-12 * max(1.0, stop):
            edges.append(stop)  # a last, narrower ring up to r_max
        if stop >= r_max:
            break
    e = np.asarray(edges)
    nodes, weights = [], []
    for r0, r1 in zip(e[:-1], e[1:]):
        rm, w = 0.5 * (r0 + r1), r1 - r0
        n_t = max(32, int(np.ceil(2 * np.pi * rm / w)))
        t = (np.arange(n_t) + 0.5) * (2 * np.pi / n_t)
        nodes.append(np.column_stack([rm * np.cos(t), rm * np.sin(t)]))
        weights.append(np.full(n_t, np.pi * (r1 * r1 - r0 * r0) / n_t))
    return np.vstack(nodes), np.concatenate(weights)


def second_virial_b(potential: PairPotential, *, r_max: float | None = None, nodes=None) -> float:
    """``B = ∫_{|h| < r_max} (e^{−V(h)} − 1) d²h`` [height units²] of ``potential`` (module
    docstring; attraction: B > 0), by :func:`quadrature` (``r_max`` default: the potential's
    range; ``nodes``: a ``(nodes, weights)`` pair to reuse). V is evaluated by the engine
    itself, so B is that of the potential the Monte Carlo samples."""
    if nodes is None:
        r = float(potential.range) if r_max is None else float(r_max)
        if not r > 0:
            return 0.0  # the ideal gas (range 0): V = 0 everywhere
        nodes = quadrature(r)
    h, w = nodes
    v = np.asarray(potential(h), dtype=float)
    return float(np.sum(np.expm1(-v) * w))


def _rebuild(potential: PairPotential, g2_mean, g2_record, counts, v2_options):
    x, y, v2 = v2_from_g2(g2_record.edges[0], g2_record.edges[1], g2_mean, counts, **v2_options)
    d = potential.description
    return PairPotential.from_table(
        x,
        y,
        v2,
        h_hc=d.get("h_hc"),
        h_co=d.get("h_co"),
        steepness=d.get("steepness", 3.0),
        range=d.get("range"),
        wall=d.get("wall"),
    )


def bootstrap_b(
    potential: PairPotential, g2_record, *, n_boot: int = 200, seed: int = 0, v2_options: dict | None = None
) -> np.ndarray:
    """B [height units²] of ``n_boot`` bootstrap resamples over the snapshots of ``g2_record``
    (a Cartesian :class:`forcespace.correlation.G2` — the one ``potential`` was built from):
    each resample's mean g2 → V2 by :func:`~forcespace.potential.v2_from_g2` (``v2_options``:
    its ``min_count``, ``smooth``, ``empty_value``; the summed pair counts of the record stand
    in for each resample's) with ``potential``'s core, cut-off, range and wall → B on the same
    quadrature. The snapshots are drawn with ``numpy.random.default_rng(seed)`` (``seed``: an
    int; the same seed gives the same resamples). Returns the resampled B values (empty with
    fewer than 2 snapshots)."""
    if getattr(g2_record, "grid", "cartesian") != "cartesian":
        raise ParameterError("the bootstrap needs the Cartesian g2 the potential was built from")
    per = np.asarray(g2_record.per_snapshot, dtype=float)
    if per.ndim != 3 or per.shape[0] < 2:
        return np.array([])
    if int(n_boot) < 2:
        raise ParameterError(f"n_boot must be >= 2, got {n_boot}")
    opts = dict(v2_options or {})
    rng = np.random.default_rng(seed)
    nodes = quadrature(float(potential.range))
    out = np.empty(int(n_boot))
    for k in range(int(n_boot)):
        idx = rng.integers(0, per.shape[0], per.shape[0])
        pot = _rebuild(potential, per[idx].mean(axis=0), g2_record, g2_record.counts, opts)
        out[k] = second_virial_b(pot, nodes=nodes)
    return out


@dataclass(frozen=True)
class Spinodal:
    """The spinodal diagnosis at one point (module docstring). ``B``, ``B_err`` [<|f|>²]
    (``B_err``: the bootstrap standard deviation over snapshots, NaN without a bootstrap),
    ``rho_v``, ``rho_v_err`` [<|f|>⁻²] (the data's N_v/A and its standard error over tilings),
    ``rho_v_B``, ``rho_v_B_err`` [1], ``n_boot`` (resamples used), ``range`` [<|f|>] (the disk of
    the integral), ``convention`` (:data:`CONVENTION`), ``cell_area`` [<|f|>²] (the data's mean
    cell area |det Γ|; None if not given) and ``disc_fraction`` [1] (π range²/cell_area, the
    disc's fraction of the cell; None if not given)."""

    B: float
    B_err: float
    rho_v: float
    rho_v_err: float
    rho_v_B: float
    rho_v_B_err: float
    n_boot: int
    range: float
    convention: str = CONVENTION
    cell_area: float | None = None
    disc_fraction: float | None = None

    @property
    def past(self) -> bool:
        """True when ``ρ_v·B > 1`` (the mean-field F(A) is concave at the data's density)."""
        return bool(self.rho_v_B > 1.0)

    @property
    def disc_flagged(self) -> bool:
        """True when the disc of B covers more than :data:`DISC_FRACTION_LIMIT` of the data's
        cell: B is then pulled towards 0 by g2's normalisation (module docstring)."""
        return bool(self.disc_fraction is not None and self.disc_fraction > DISC_FRACTION_LIMIT)

    def reason(self) -> str:
        """One line for a route's verdict, e.g. "past its spinodal: ρ_v·B = 3.1 ± 0.4 > 1, F(A)
        has no minimum" (or "before its spinodal: … < 1, the mean-field F(A) has a minimum"); where
        :attr:`disc_flagged`, followed by "; not a diagnosis: the disc |h| < range covers 46% of
        the cell (> 25%), g2's normalisation pulls B towards 0"."""
        val = format_pm(self.rho_v_B, self.rho_v_B_err)
        if self.past:
            out = f"past its spinodal: ρ_v·B = {val} > 1, F(A) has no minimum"
        else:
            out = f"before its spinodal: ρ_v·B = {val} < 1, the mean-field F(A) has a minimum"
        if self.disc_flagged:
            out += (
                f"; not a diagnosis: the disc |h| < range covers {self.disc_fraction:.0%} of the cell "
                f"(> {DISC_FRACTION_LIMIT:.0%}), g2's normalisation pulls B towards 0"
            )
        return out

    def as_dict(self) -> dict:
        """The record's attributes (``past`` and ``reason`` included)."""
        return dict(asdict(self), past=self.past, disc_flagged=self.disc_flagged, reason=self.reason())

    @classmethod
    def from_dict(cls, d: dict) -> Spinodal:
        """Back from :meth:`as_dict`: ``d`` a dict (or a record's attributes) with the fields'
        keys; ``convention``, ``cell_area`` and ``disc_fraction`` optional, extra keys (``past``,
        ``disc_flagged``, ``reason``) ignored."""
        keys = ("B", "B_err", "rho_v", "rho_v_err", "rho_v_B", "rho_v_B_err", "n_boot", "range")
        opt = {k: None if d.get(k) is None else float(d[k]) for k in ("cell_area", "disc_fraction")}
        return cls(**{k: d[k] for k in keys}, convention=str(d.get("convention", CONVENTION)), **opt)


def diagnose(
    potential: PairPotential,
    rho_v: float,
    rho_v_err: float = 0.0,
    *,
    g2=None,
    n_boot: int = 200,
    seed: int = 0,
    v2_options: dict | None = None,
    cell_area: float | None = None,
) -> Spinodal:
    """ρ_v·B of ``potential`` at the vertex density ``rho_v`` [<|f|>⁻²] (± ``rho_v_err``) with
    its error: the bootstrap of :func:`bootstrap_b` over the snapshots of ``g2`` (the Cartesian
    g2 the potential was built from; None: no bootstrap, B_err = NaN) and the error of ρ_v, in
    quadrature. B itself is that of ``potential`` (:func:`second_virial_b`). ``cell_area``
    [<|f|>², > 0]: the data's mean cell area |det Γ|, for the disc's fraction of the cell
    (:attr:`Spinodal.disc_fraction`, flagged above :data:`DISC_FRACTION_LIMIT`); None: not
    recorded (None). ``n_boot`` (≥ 2), ``seed`` and ``v2_options`` (the
    :func:`~forcespace.potential.v2_from_g2` keywords ``min_count``, ``smooth``, ``empty_value``
    the potential was built with; None: their defaults) go to :func:`bootstrap_b`, used only
    with ``g2``; :attr:`Spinodal.n_boot` records the resamples actually drawn (0 without a bootstrap)."""
    rho_v, rho_v_err = float(rho_v), float(rho_v_err)
    if not (np.isfinite(rho_v) and rho_v > 0):
        raise ParameterError(f"rho_v must be finite and > 0, got {rho_v}")
    if cell_area is not None and not (np.isfinite(cell_area) and cell_area > 0):
        raise ParameterError(f"cell_area must be None or finite and > 0 (<|f|>^2), got {cell_area}")
    b = second_virial_b(potential)
    boots = bootstrap_b(potential, g2, n_boot=n_boot, seed=seed, v2_options=v2_options) if g2 is not None else []
    b_err = float(np.std(boots, ddof=1)) if len(boots) >= 2 else float("nan")
    rel_rho = rho_v_err / rho_v if np.isfinite(rho_v_err) else 0.0
    x = rho_v * b
    x_err = float(np.hypot(rho_v * b_err, abs(x) * rel_rho)) if np.isfinite(b_err) else abs(x) * rel_rho or float("nan")
    return Spinodal(
        B=b,
        B_err=b_err,
        rho_v=rho_v,
        rho_v_err=rho_v_err,
        rho_v_B=float(x),
        rho_v_B_err=x_err,
        n_boot=len(boots),
        range=float(potential.range),
        cell_area=None if cell_area is None else float(cell_area),
        disc_fraction=None if cell_area is None else float(np.pi * float(potential.range) ** 2 / cell_area),
    )


def mean_field_curvature(area, n_vertices: int, b: float) -> np.ndarray:
    """``d²F/dA²`` [k_B T per <|f|>⁴] of the second-virial free energy
    ``F(A) = −M ln(1 + B/A) − N_v ln A + N_v f_p* A`` (the f_p* term is linear and drops out),
    exactly: ``N_v/A² − M B (2A + B) / (A² (A + B)²)``, ``M = N_v(N_v − 1)/2``; its sign is that of
    ``1 − (N_v − 1) B / A`` to first order in B/A, i.e. negative past the spinodal ρ_v·B ≈ 1.

    ``area``: the box areas A (array-like, <|f|>², i.e. height units², > 0); ``n_vertices``:
    N_v; ``b``: the second-virial B (<|f|>², :func:`second_virial_b`'s sign: attraction > 0).
    Returns one curvature per area."""
    a = np.asarray(area, dtype=float)
    n = float(n_vertices)
    m = n * (n - 1) / 2
    return n / a**2 - m * b * (2 * a + b) / (a**2 * (a + b) ** 2)


def range_reason(b: float, n_vertices: int, areas) -> str:
    """Where a route's own gas (``n_vertices`` in boxes of ``areas`` [<|f|>²], e.g. the μ grid of
    the pipeline's Eq. 28 scan), with the potential's second-virial ``b`` = B [<|f|>²,
    :func:`second_virial_b`], sits relative to the spinodal ρ·B = N_v B / A = 1: "ρ·B =
    0.41–1.3 at the route's N_v = 128 over its μ grid" with "past its spinodal" / "before its
    spinodal" / "crosses its spinodal" in front."""
    a = np.atleast_1d(np.asarray(areas, dtype=float))
    x = float(n_vertices) * float(b) / a
    lo, hi = float(np.min(x)), float(np.max(x))
    where = "past its spinodal" if lo > 1 else ("before its spinodal" if hi < 1 else "crosses its spinodal")
    return f"{where}: ρ·B = {lo:.2g}–{hi:.2g} at the route's N_v = {int(n_vertices)} over its μ grid"
