"""The controlled route of the force-space theory (issue 17): a pair potential fitted by structure
inversion at the data's own density, criteria (i)–(iii) that decide whether it may predict μ, the
NPT mode of μ at one study-wide pressure chosen by leave-one-out, and the ideal-gas null model.

Conventions: heights in units of the mean edge force ⟨|f|⟩ of the tilings, energies in k_B T
(β = 1), boxes ``Γ(μ) = [[−σ_F, −σ_F/μ], [σ_F/μ, σ_F]]`` at the tilings' own ``σ_F`` and
``N_v`` (docs/vertex-gas.md), ``A(μ) = σ_F²(1/μ² − 1)``.

* **Bonded pairs are handled explicitly** (:func:`pair_structure`): two faces of a tiling that
  share an edge are *bonded*; their separation is that edge's force, so the ``h → 0`` peak of
  g2 is the distribution of weak edge forces, not a pair correlation. The gas models the
  **non-bonded** pairs only: the target of the inversion, criterion (ii) and the data's
  energy (criterion iii) use non-bonded pairs. The bonded pairs (≈ N_edges/N_v ≈ 1.7 per
  vertex) are not part of the gas, and their contribution to F(μ) is not modelled.
* **Basis** (:class:`PolarBasis`): ``V(h) = Σ_{i,m} c_{im} φ_i(|h|) a_m(θ)`` with hat functions
  ``φ_i`` on radial knots that are fine where g2 varies fast (0.02 apart below |h| = 0.1, 0.1
  around 0.5, 0.5 at 3) and even harmonics ``a_m ∈ {1, cos 2θ, sin 2θ, cos 4θ, sin 4θ}``
  (g2(h) = g2(−h)); V = 0 at and beyond the last knot (the range). The features of a
  configuration are ``s_k = (A/M) Σ_pairs B_k(h)``, ``M = N_v(N_v − 1)/2``: for the ideal gas
  ``s_k = ∫ B_k d²h`` exactly.
* **Core** (:func:`data_core`): a hard wall at 0.9 × the smallest non-bonded separation of all
  the data's tilings: every data configuration has finite energy by construction.
* **Inversion** (:func:`inverse_monte_carlo`): Lyubartsev–Laaksonen inverse Monte Carlo, a
  Newton iteration with the measured response ``∂⟨s_k⟩/∂c_l = −(M/A) Cov(s_k, s_l)`` from NVT
  runs at the data's box (Tikhonov-regularised, damped), started from the potential of mean
  force ``−ln g2_nb`` projected on the basis.
* **Criteria** (:func:`criteria`): (i) NPT chains started at ``μ_obs − 0.1, μ_obs, μ_obs + 0.1``
  agree on ⟨μ⟩ within 0.01 and each one's ⟨U⟩ plateaus (first and second halves of the
  production agree within 3 combined standard errors or 1 %); (ii) the Monte Carlo's non-bonded
  g2 on a polar grid (|h| from 2ξ to the range, radial bins 0.1, 12 sectors of θ mod π)
  matches the data's: ``χ²/dof ≤ 2`` with both errors; (iii) the data's configurations have
  finite energy (no pair inside the wall, U below
  :data:`forcespace.potential.ENERGY_FINITE`). Otherwise the controlled μ is
  ``undefined`` with the failed criteria — never a number.
* **Pressure** (:func:`pressure_at_data`): the one study-wide parameter is the pressure
  ``Π = N_v f_p*`` of Eq. 24 (k_BT per height unit²; the paper's f_p* per vertex at each
  point's N_v). The Π at which a point's NPT mode sits at its own μ_obs is
  ``Π_obs = N_v/A − ⟨dU/dA⟩ + d ln|dA/dμ|/dA`` (F'(μ_obs) = 0, ⟨dU/dA⟩ from an NVT run by a
  central difference along the box family). Leave-one-out: point k is predicted at
  ``Π*_{−k}`` = the mean of the other points' ``Π_obs`` — its own μ is never used.
* **Null model** (:func:`mu_null`): the ideal gas at one study-wide vertex density ρ*,
  ``μ = [1 + N_v/(ρ* σ_F²)]^(−1/2)``, with ρ* the mean ρ_v of the *other* points.

Analysis only: no file I/O. The compute objects of :mod:`forcespace.theory` are its interface
(:class:`~forcespace.theory.ControlledFit`, :class:`~forcespace.theory.ControlledPrediction`,
:class:`~forcespace.theory.NullModel`), used by the pipeline (the theory stage and the
study-level verdict) and the theory-validation study (docs/theory-validation.md); they call the
three steps here: :func:`fit_point` (per point: the inversion, criterion (ii)'s χ², the data's
energies, Π_obs), :func:`predict_point` (per point at the leave-one-out pressure: the NPT starts
and the criteria) and :func:`null_model` (the leave-one-out null model of a study).

Length: about 600 lines, one route — the basis, the inversion, the pressure, the NPT starts, the
criteria and the null model share the route's conventions (heights in mean edge forces, the
bonded/non-bonded split, the box family at fixed σ_F) and are only meaningful together.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .cell import Cell
from .errors import ParameterError
from .forcebox import box_area, darea_dmu
from .potential import ENERGY_FINITE, PairPotential

__all__ = [
    "KNOTS",
    "PolarBasis",
    "PairStructure",
    "pair_structure",
    "data_core",
    "inverse_monte_carlo",
    "pressure_at_data",
    "npt_starts",
    "criteria",
    "mu_null",
    "loo_means",
    "null_model",
    "fit_point",
    "predict_point",
    "R_EDGES",
]

#: Radial bin edges of the polar g2 of criterion (ii) (height units): 0.1 wide up to 3.
R_EDGES = np.arange(0.0, 3.0001, 0.1)

#: Radial knots of the basis (height units): fine below 0.1 where the non-bonded g2 varies fast.
KNOTS = np.array(
    [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.2, 1.4, 1.7, 2.0, 2.5, 3.0]
)
#: Harmonics of the basis: 1, cos 2θ, sin 2θ, cos 4θ, sin 4θ.
N_HARMONICS = 5


class PolarBasis:
    """Hat functions on ``knots`` (the last knot is the range, where V = 0) times the even
    harmonics (module docstring). ``n_features = (len(knots) − 1) · 5``."""

    def __init__(self, knots=KNOTS):
        k = np.asarray(knots, dtype=float)
        if k.ndim != 1 or len(k) < 3 or k[0] != 0.0 or np.any(np.diff(k) <= 0):
            raise ParameterError(f"knots must start at 0 and increase, got {k}")
        self.knots = k
        self.n_radial = len(k) - 1
        self.n_features = self.n_radial * N_HARMONICS

    @property
    def range(self) -> float:
        """The range of the potential (height units, ⟨|f|⟩): the last knot, where V = 0."""
        return float(self.knots[-1])

    def _parts(self, h):
        h = np.atleast_2d(np.asarray(h, dtype=float))
        r = np.hypot(h[:, 0], h[:, 1])
        inside = r < self.range
        h, r = h[inside], r[inside]
        i = np.clip(np.searchsorted(self.knots, r, side="right") - 1, 0, self.n_radial - 1)
        t = (r - self.knots[i]) / (self.knots[i + 1] - self.knots[i])
        with np.errstate(invalid="ignore", divide="ignore"):
            c2 = np.where(r > 0, (h[:, 0] ** 2 - h[:, 1] ** 2) / r**2, 1.0)
            s2 = np.where(r > 0, 2 * h[:, 0] * h[:, 1] / r**2, 0.0)
        ang = np.column_stack([np.ones_like(r), c2, s2, c2 * c2 - s2 * s2, 2 * c2 * s2])
        return inside, i, t, ang

    def features(self, h) -> np.ndarray:
        """``Σ_pairs B_k(h)`` over the separations ``h`` (n, 2): shape (n_features,)."""
        _, i, t, ang = self._parts(h)
        out = np.zeros((self.n_radial + 1, N_HARMONICS))
        for m in range(N_HARMONICS):
            out[:, m] += np.bincount(i, weights=(1 - t) * ang[:, m], minlength=self.n_radial + 1)
            out[:, m] += np.bincount(i + 1, weights=t * ang[:, m], minlength=self.n_radial + 1)
        return out[: self.n_radial].ravel()

    def value(self, coef, h) -> np.ndarray:
        """``V(h) = Σ c_k B_k(h)`` (k_BT; 0 beyond the range) at the separations ``h`` ((n, 2),
        ⟨|f|⟩) for the coefficients ``coef`` (``n_features`` values, k_BT, radial index major,
        harmonic minor)."""
        c = np.asarray(coef, dtype=float).reshape(self.n_radial, N_HARMONICS)
        c = np.vstack([c, np.zeros((1, N_HARMONICS))])
        h = np.atleast_2d(np.asarray(h, dtype=float))
        out = np.zeros(len(h))
        inside, i, t, ang = self._parts(h)
        out[inside] = np.sum(((1 - t)[:, None] * c[i] + t[:, None] * c[i + 1]) * ang, axis=1)
        return out

    def ideal(self, n_grid: int = 801) -> np.ndarray:
        """``∫ B_k d²h`` (the features of the ideal gas, ⟨|f|⟩²), by a midpoint rule on
        ``n_grid`` × ``n_grid`` points over [−range, range]²."""
        x = (np.arange(n_grid) + 0.5) / n_grid * 2 * self.range - self.range
        hx, hy = np.meshgrid(x, x, indexing="ij")
        return self.features(np.column_stack([hx.ravel(), hy.ravel()])) * (2 * self.range / n_grid) ** 2

    def potential(self, coef, wall: float, dx: float = 0.02) -> PairPotential:
        """The potential ``V = Σ c_k B_k`` (coefficients ``coef``, k_BT) tabulated on a Cartesian
        grid of spacing ``dx`` (⟨|f|⟩) over the range, symmetrised (V(h) = V(−h)), with the hard
        wall of radius ``wall`` (⟨|f|⟩), no hard core and no Fermi factor (V = 0 at the range)."""
        n = int(np.ceil(self.range / dx))
        x = np.arange(-n, n + 1) * dx
        hx, hy = np.meshgrid(x, x, indexing="ij")
        v = self.value(coef, np.column_stack([hx.ravel(), hy.ravel()])).reshape(hx.shape)
        v = 0.5 * (v + v[::-1, ::-1])
        return PairPotential.from_table(x, x, v, h_hc=None, h_co=None, range=self.range, wall=float(wall))


@dataclass
class PairStructure:
    """Pair features and the polar g2 of a set of configurations (one row per configuration).

    ``features`` (n, n_features) normalised as ``(A/M) Σ_pairs B_k``; ``g2`` (n, n_r, n_θ) on the
    polar grid ``r_edges`` × 12 sectors of θ mod π; ``min_sep`` the smallest non-bonded
    separation (⟨|f|⟩); ``n_vertices`` and ``area`` (⟨|f|⟩²) per configuration;
    ``bonded_fraction_small``: the fraction of the pairs closer than 0.066 ⟨|f|⟩ that are
    bonded (NaN when no bonded pairs were given or no pair is that close); ``extra``: free-form
    further entries (empty by default)."""

    features: np.ndarray
    g2: np.ndarray
    r_edges: np.ndarray
    n_vertices: np.ndarray
    area: np.ndarray
    min_sep: float
    bonded_fraction_small: float = float("nan")
    extra: dict = field(default_factory=dict)

    @property
    def mean(self):
        """The features averaged over the configurations, (n_features,): the target ⟨s⟩ of the
        inversion."""
        return self.features.mean(axis=0)


N_SECTORS = 12


def _polar_counts(h, r_edges):
    r = np.hypot(h[:, 0], h[:, 1])
    th = np.mod(np.arctan2(h[:, 1], h[:, 0]), np.pi)
    ir = np.searchsorted(r_edges, r, side="right") - 1
    it = np.minimum((th / np.pi * N_SECTORS).astype(int), N_SECTORS - 1)
    ok = (ir >= 0) & (ir < len(r_edges) - 1)
    c = np.bincount(ir[ok] * N_SECTORS + it[ok], minlength=(len(r_edges) - 1) * N_SECTORS)
    return c.reshape(len(r_edges) - 1, N_SECTORS)


def configuration_structure(basis: PolarBasis, configs, r_edges, *, bonded=None) -> PairStructure:
    """:class:`PairStructure` of configurations ``[(heights (N, 2), gamma (2, 2)), ...]``;
    ``bonded``: per configuration a set of vertex pairs ``(i, j)``, i < j, excluded (the
    tiling's faces sharing an edge), or None."""
    r_edges = np.asarray(r_edges, dtype=float)
    feats, gs, nvs, areas = [], [], [], []
    min_sep, small_b, small_all = np.inf, 0, 0
    for k, (h, gamma) in enumerate(configs):
        h = np.asarray(h, dtype=float)
        cell = Cell.from_gamma(gamma)
        cut = min(max(basis.range, r_edges[-1]), 0.999 * cell.max_cutoff)
        pr = cell.pairs_within(h, cut)
        d = np.asarray(pr.d)
        if bonded is not None and len(bonded[k]):
            b = bonded[k]
            isb = np.fromiter(((int(i), int(j)) in b for i, j in zip(pr.i, pr.j)), bool, len(pr.i))
            small = np.asarray(pr.r) < 0.066
            small_b += int(np.sum(isb & small))
            small_all += int(np.sum(small))
            d = d[~isb]
        n, a = len(h), abs(float(np.linalg.det(gamma)))
        m = n * (n - 1) / 2
        feats.append(basis.features(d) * a / m)
        areas_bins = np.pi * np.diff(r_edges**2)[:, None] / N_SECTORS
        gs.append(_polar_counts(d, r_edges) * a / (m * areas_bins))
        nvs.append(n)
        areas.append(a)
        if len(d):
            min_sep = min(min_sep, float(np.min(np.hypot(d[:, 0], d[:, 1]))))
    return PairStructure(
        np.array(feats),
        np.array(gs),
        r_edges,
        np.array(nvs),
        np.array(areas),
        min_sep,
        small_b / small_all if small_all else float("nan"),
    )


def bonded_pairs(tiling) -> set:
    """Vertex pairs (i < j) of a tiling whose faces share an edge (``edge_faces``)."""
    ef = np.sort(np.asarray(tiling.edge_faces, dtype=int), axis=1)
    return set(map(tuple, ef.tolist()))


def pair_structure(basis: PolarBasis, tilings, r_edges) -> PairStructure:
    """The data's non-bonded structure (module docstring) from the ``tilings`` of one point, in
    the features of ``basis`` (a :class:`PolarBasis`) and on the polar g2 grid with radial
    edges ``r_edges`` (⟨|f|⟩, e.g. :data:`R_EDGES`) × 12 sectors of θ mod π."""
    configs = [(t.heights, t.gamma) for t in tilings]
    return configuration_structure(basis, configs, r_edges, bonded=[bonded_pairs(t) for t in tilings])


def data_core(structure: PairStructure, factor: float = 0.9) -> float:
    """The wall radius (⟨|f|⟩): ``factor`` × the smallest non-bonded separation of the data's
    ``structure`` (its :class:`PairStructure`, :func:`pair_structure`)."""
    if not np.isfinite(structure.min_sep) or structure.min_sep <= 0:
        raise ParameterError("the data have no non-bonded pair within the range")
    return factor * structure.min_sep


def _pmf_start(basis, target, wall):
    """Projection of ``−ln g2_nb`` (from the target features over the ideal ones, capped at
    +5) on the basis: the inversion's starting point."""
    ideal = basis.ideal().reshape(basis.n_radial, N_HARMONICS)
    t = target.reshape(basis.n_radial, N_HARMONICS)
    g = np.where(ideal[:, 0] > 0, t[:, 0] / ideal[:, 0], 1.0)
    v0 = np.where(g > 0, -np.log(np.maximum(g, 1e-300)), 5.0)
    c = np.zeros((basis.n_radial, N_HARMONICS))
    c[:, 0] = np.clip(v0, -5.0, 5.0)
    return c.ravel()


def _nvt_samples(pot, mu, sigma, n_vertices, n_sweeps, every, seed, s0=None, images=False):
    from .vertexgas import VertexGas

    vg = VertexGas(
        pot, mu, n_vertices, s=s0, sigma_box=sigma, box_every=0, step=0.05, seed=seed, threads=1, images=images
    )
    vg.run(max(n_sweeps // 4, 100), sample_every=50, tune=True, progress=False)
    tr = vg.run(n_sweeps, sample_every=every, snapshot_every=every, progress=False)
    return vg, tr


def inverse_monte_carlo(
    basis: PolarBasis,
    target: PairStructure,
    mu: float,
    sigma: float,
    *,
    wall: float,
    n_iter: int = 8,
    n_sweeps: int = 1500,
    every: int = 10,
    damping: float = 0.5,
    ridge: float = 0.05,
    max_step: float = 0.3,
    start: str = "ideal",
    seed: int = 0,
    progress=None,
    images: bool = False,
):
    """Newton-type inverse Monte Carlo at the data's box ``Γ(mu)`` (σ_F = ``sigma``) and
    ``N_v`` = the data's mean (module docstring). Returns ``(coef, history, last)``: history per
    iteration ``{"rms", "chi2"}`` (rms of (⟨s⟩ − s*)/σ over the features with data, and the
    criterion-(ii) χ²/dof of the polar g2), ``last`` the final NVT run's ``(vg, trace,
    PairStructure)`` with the returned coefficients.

    ``basis``: the :class:`PolarBasis`; ``target``: the data's :class:`PairStructure`
    (:func:`pair_structure`), whose mean features are matched; ``mu``, ``sigma`` (⟨|f|⟩): the
    box; ``wall``: the hard-wall radius (⟨|f|⟩, :func:`data_core`); ``n_iter``: Newton steps
    (``n_iter`` + 1 NVT runs); ``n_sweeps``: production sweeps of each NVT run (after
    ``n_sweeps``/4, at least 100, tuning sweeps), a configuration stored ``every`` sweeps;
    ``damping``: the factor on each Newton step; ``ridge``: the Tikhonov term, relative to the
    mean diagonal of the response; ``max_step``: the largest change of a coefficient per step
    (k_BT; the step is scaled as a whole, and the cap halved when a step makes χ² worse than
    1.5 × the best); ``start``: ``"ideal"`` (V = 0) or ``"pmf"`` (−ln g2_nb projected on the
    basis); ``seed``: of the NVT runs (iteration k uses ``seed + 7919 k``); ``progress``: None
    or a callable ``progress(iteration, history_entry)`` called after each run; ``images``: the
    NVT runs sum every periodic image within the range (:class:`~forcespace.vertexgas.VertexGas`
    ``images=True``: a data box narrower than twice the range runs instead of being refused).
    The best iterate (lowest χ²) is returned."""
    n = int(round(float(np.mean(target.n_vertices))))
    s_star = target.mean
    s_err = target.features.std(axis=0, ddof=1) / np.sqrt(len(target.features)) if len(target.features) > 1 else None
    coef = _pmf_start(basis, s_star, wall) if start == "pmf" else np.zeros(basis.n_features)
    a = float(box_area(mu, sigma))
    m = n * (n - 1) / 2
    history = []
    s0 = None
    best = None
    step_cap = max_step
    for it in range(n_iter + 1):
        pot = basis.potential(coef, wall)
        vg, tr = _nvt_samples(pot, mu, sigma, n, n_sweeps, every, seed + 7919 * it, s0, images)
        st = configuration_structure(basis, [(h, vg.gamma) for h in tr.snapshots], target.r_edges)
        mean = st.mean
        err = np.sqrt(
            st.features.var(axis=0, ddof=1) / max(len(st.features) / 5, 1) + (s_err**2 if s_err is not None else 0)
        )
        ok = err > 0
        rms = float(np.sqrt(np.mean(((mean - s_star)[ok] / err[ok]) ** 2)))
        chi2 = g2_chi2(st, target, 0.0)
        history.append({"rms": rms, "chi2": chi2, "energy": float(np.mean(tr.energy)), "step_cap": step_cap})
        if progress is not None:
            progress(it, history[-1])
        if best is None or chi2 < best[0]:
            best = (chi2, coef.copy(), (vg, tr, st), mean, st.features)
            s0 = vg.scaled
        elif chi2 > 1.5 * best[0]:
            # Backtrack: the step made it worse (often: the gas began to condense); halve the cap.
            step_cap *= 0.5
        if it == n_iter:
            break
        coef_b, mean_b, feats_b = best[1], best[3], best[4]
        cov = np.cov(feats_b.T) * (m / a)
        reg = cov + ridge * np.mean(np.diag(cov)) * np.eye(len(cov))
        step = np.linalg.solve(reg, (mean_b - s_star))
        step = damping * step
        big = float(np.max(np.abs(step)))
        if big > step_cap:  # scale the Newton step as a whole (clipping would change its direction)
            step *= step_cap / big
        coef = coef_b + step
    vg, tr, st = best[2]
    return best[1], history, (vg, tr, st, best[1])


def g2_chi2(model: PairStructure, data: PairStructure, r_min: float, block: int = 5) -> float:
    """Criterion (ii): χ²/dof of the polar g2 of ``model`` against ``data`` over the bins with
    ``r ≥ r_min`` (means over configurations; errors: the data's standard error over its
    configurations, the model's over blocks of ``block`` configurations)."""
    sel = data.r_edges[:-1] >= r_min - 1e-12
    gm, gd = model.g2.mean(axis=0)[sel], data.g2.mean(axis=0)[sel]
    nb = max(len(model.g2) // block, 2)
    blocks = np.array([b.mean(axis=0) for b in np.array_split(model.g2, nb)])[:, sel]
    em = blocks.std(axis=0, ddof=1) / np.sqrt(nb)
    ed = data.g2.std(axis=0, ddof=1)[sel] / np.sqrt(len(data.g2)) if len(data.g2) > 1 else np.zeros_like(gd)
    var = em**2 + ed**2
    ok = var > 0
    return float(np.sum((gm - gd)[ok] ** 2 / var[ok]) / max(int(np.sum(ok)), 1))


def pressure_at_data(vg, trace, mu: float, sigma: float, dmu: float = 2e-5) -> dict:
    """``Π_obs = N_v/A − ⟨dU/dA⟩ + d ln|dA/dμ|/dA`` at ``mu`` (module docstring): ``⟨dU/dA⟩`` by
    a central difference of each stored configuration's energy along the box family (the
    configurations are re-imposed on the run's engine one by one). ``vg``: the NVT
    :class:`~forcespace.vertexgas.VertexGas` that ran at the data's box (its potential and
    box), ``trace``: that run's trace (its stored configurations ``snapshots``, heights in
    ⟨|f|⟩), ``mu`` and ``sigma`` (σ_F, ⟨|f|⟩): the box, ``dmu``: the half-step in μ of the
    central difference; the probes sum the periodic images as ``vg`` does (``vg.images``).
    Returns ``{"pressure", "pressure_err", "dUdA", "n", "ideal"}``
    (pressures and dU/dA in k_BT/⟨|f|⟩², ``ideal`` = N_v/A, ``n`` the configurations used)."""
    from .vertexgas import VertexGas

    n = len(vg.scaled)
    a0 = float(box_area(mu, sigma))
    da = float(box_area(mu - dmu, sigma) - box_area(mu + dmu, sigma))
    vals = []
    gam = vg.gamma
    for h in trace.snapshots:
        s = np.mod(np.linalg.solve(gam, np.asarray(h).T).T, 1.0)
        probe = VertexGas(vg.potential, mu, s=s, sigma_box=sigma, box_every=0, threads=1, images=vg.images)
        up, dn = probe.energy_at(mu - dmu), probe.energy_at(mu + dmu)  # μ − dμ has the larger area
        d = (up - dn) / da
        if np.isfinite(d) and abs(up - dn) < ENERGY_FINITE:
            vals.append(d)
    vals = np.array(vals)
    if len(vals) < 2:
        raise ParameterError("no configuration gave a finite dU/dA")
    du, du_err = float(vals.mean()), float(vals.std(ddof=1) / np.sqrt(max(len(vals) / 5, 1)))
    jac = 3 * mu**2 / (2 * sigma**2)  # d ln|dA/dμ| / dA
    return {"pressure": n / a0 - du + jac, "pressure_err": du_err, "dUdA": du, "n": len(vals), "ideal": n / a0}


def npt_starts(
    pot,
    mu_obs,
    sigma,
    n_vertices,
    pressure,
    *,
    offsets=(-0.1, 0.0, 0.1),
    n_equil=1500,
    n_sweeps=4000,
    seed=0,
    s0=None,
    images=False,
):
    """NPT chains (Π = ``pressure``: f_p* = Π/N_v) from ``mu_obs + offset``, run in parallel
    threads (the engine releases the GIL). Returns per start ``{"mu0", "mu", "mu_err", "u1",
    "u2", "u_err", "trace"}`` (production halves' ⟨U⟩ for the plateau test). A start the gas
    cannot take (without ``images``: its box at ``mu0`` narrower than twice the potential's
    range, large μ, small σ_F; with them: more than 1024 images) is returned with ``mu`` NaN and
    ``error`` saying why; :func:`criteria` fails (i) on it.

    ``pot``: the fitted :class:`~forcespace.potential.PairPotential`; ``sigma``: σ_F (⟨|f|⟩);
    ``n_vertices``: N_v; ``pressure``: Π (k_BT/⟨|f|⟩²); ``offsets``: the μ offsets of the
    starts from ``mu_obs`` (each start clipped to [0.05, 0.95]); ``n_equil``: tuning sweeps,
    ``n_sweeps``: production sweeps (sampled every 10); ``seed``: start k uses
    ``seed + 104729 k``; ``s0``: the starting scaled coordinates ((N_v, 2) in [0, 1)²; None: a
    uniform random start); ``images``: sum every periodic image within the range
    (:class:`~forcespace.vertexgas.VertexGas` ``images=True``; the box moves of the NPT chains
    then reach boxes narrower than twice the range)."""
    from .averages import block_mean
    from .vertexgas import VertexGas

    def one(k):
        mu0 = float(np.clip(mu_obs + offsets[k], 0.05, 0.95))
        try:
            vg = VertexGas(
                pot,
                mu0,
                n_vertices,
                s=s0,
                sigma_box=sigma,
                pressure=float(pressure) / n_vertices,
                step=0.05,
                box_step=0.01,
                seed=seed + 104729 * k,
                threads=1,
                images=images,
            )
        except ParameterError as e:  # the box at mu0 cannot hold the potential's range
            nan = float("nan")
            return {
                "mu0": mu0,
                "mu": nan,
                "mu_err": nan,
                "u1": nan,
                "u2": nan,
                "u_err": nan,
                "trace": None,
                "error": str(e),
            }
        vg.run(n_equil, sample_every=10, tune=True, progress=False)
        tr = vg.run(n_sweeps, sample_every=10, progress=False)
        m, e = block_mean(tr.mu)
        half = len(tr.energy) // 2
        u1, u2 = float(np.mean(tr.energy[:half])), float(np.mean(tr.energy[half:]))
        _, ue = block_mean(tr.energy[half:])
        return {"mu0": mu0, "mu": float(m), "mu_err": float(e), "u1": u1, "u2": u2, "u_err": float(ue), "trace": tr}

    with ThreadPoolExecutor(max_workers=len(offsets)) as ex:
        return list(ex.map(one, range(len(offsets))))


def mode_of(mus, bins: int = 40) -> float:
    """The mode of pooled μ samples: the vertex of a parabola through the log-histogram's three
    highest neighbouring bins (the histogram's maximum if that fails)."""
    mus = np.asarray(mus, dtype=float)
    d, e = np.histogram(mus, bins=bins)
    c = 0.5 * (e[1:] + e[:-1])
    k = int(np.clip(np.argmax(d), 1, len(d) - 2))
    y = np.log(np.maximum(d[k - 1 : k + 2], 0.5))
    p = np.polyfit(c[k - 1 : k + 2], y, 2)
    return float(-p[1] / (2 * p[0])) if p[0] < 0 else float(c[np.argmax(d)])


def criteria(starts, chi2: float, data_energies, *, chi2_max: float = 2.0) -> dict:
    """Criteria (i)–(iii) (module docstring) → ``{"i", "ii", "iii", "failed", "mu", "mu_err"}``;
    ``mu`` is the mode of the pooled chains when all pass, else None. ``starts``: the NPT
    chains of :func:`npt_starts`; ``chi2``: criterion (ii)'s χ²/dof of the polar g2
    (:func:`g2_chi2`), passing when ≤ ``chi2_max``; ``data_energies``: the data's non-bonded
    energy per tiling (k_BT, :func:`data_energy`), passing when all are finite and below
    :data:`~forcespace.potential.ENERGY_FINITE`."""
    ran = [s for s in starts if s.get("trace") is not None or np.isfinite(s["mu"])]
    unrun = [s for s in starts if s not in ran]
    mus = [s["mu"] for s in ran]
    spread = float(max(mus) - min(mus)) if mus else float("nan")
    plateau = all(abs(s["u2"] - s["u1"]) <= max(3 * np.sqrt(2) * s["u_err"], 0.01 * abs(s["u2"])) for s in ran)
    i_ok = bool(not unrun and spread <= 0.01 and plateau)
    why_i = f"starts spread {spread:.3f} in <mu>" + ("" if plateau else ", <U> not on a plateau")
    if unrun:
        why_i += "; " + "; ".join(f"the start from mu = {s['mu0']:.3f} cannot run ({s['error']})" for s in unrun)
    ii_ok = bool(np.isfinite(chi2) and chi2 <= chi2_max)
    u = np.asarray(data_energies, dtype=float)
    iii_ok = bool(len(u) and np.all(np.isfinite(u)) and np.all(u < ENERGY_FINITE))
    failed = [
        name
        for name, ok, why in (
            ("i", i_ok, why_i),
            ("ii", ii_ok, f"g2 chi2/dof = {chi2:.2f} > {chi2_max}"),
            ("iii", iii_ok, f"data energy max {np.max(u) if len(u) else float('nan'):.3g}"),
        )
        if not ok
        for name in [f"({name}) {why}"]
    ]
    out = {"i": i_ok, "ii": ii_ok, "iii": iii_ok, "spread": spread, "plateau": plateau, "failed": failed}
    if i_ok and ii_ok and iii_ok:
        pooled = np.concatenate([np.asarray(s["trace"].mu) for s in starts])
        out["mu"] = mode_of(pooled)
        out["mu_err"] = float(np.std(mus, ddof=1) / np.sqrt(len(mus))) if len(mus) > 1 else float("nan")
    else:
        out["mu"] = None
    return out


def data_energy(pot: PairPotential, tilings, *, nonbonded: bool = True) -> np.ndarray:
    """U of each tiling's vertex configuration under ``pot`` (pairs within its range, minimum
    image in the tiling's box; ``nonbonded``: bonded pairs excluded, as the gas models them)."""
    out = []
    for t in tilings:
        cell = Cell.from_gamma(t.gamma)
        pr = cell.pairs_within(t.heights, min(float(pot.range), 0.999 * cell.max_cutoff))
        d = np.asarray(pr.d)
        if nonbonded:
            b = bonded_pairs(t)
            keep = np.fromiter(((int(i), int(j)) not in b for i, j in zip(pr.i, pr.j)), bool, len(pr.i))
            d = d[keep]
        out.append(float(np.sum(pot(d))) if len(d) else 0.0)
    return np.array(out)


def mu_null(n_vertices, sigma_f, rho_star):
    """The ideal-gas null model ``μ = [1 + N_v/(ρ* σ_F²)]^(−1/2)`` of ``n_vertices`` N_v,
    ``sigma_f`` σ_F (⟨|f|⟩) and ``rho_star`` ρ* (⟨|f|⟩⁻²); array-likes, broadcast."""
    return 1.0 / np.sqrt(
        1.0
        + np.asarray(n_vertices, dtype=float)
        / (np.asarray(rho_star, dtype=float) * np.asarray(sigma_f, dtype=float) ** 2)
    )


def loo_means(values) -> np.ndarray:
    """Leave-one-out means: entry k is the mean of all values but the k-th (NaN-aware)."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    s, n = np.sum(v[ok]), int(np.sum(ok))
    return np.array(
        [(s - (x if np.isfinite(x) else 0.0)) / (n - (1 if np.isfinite(x) else 0)) if n > 1 else np.nan for x in v]
    )


def darea(mu, sigma):
    """|dA/dμ| (re-exported for the driver)."""
    return darea_dmu(mu, sigma)


def null_model(rho_v, n_vertices, sigma_f) -> dict:
    """The null model of a study (module docstring), per point: ``rho_star`` (the mean ρ_v
    [<|f|>⁻²] of the *other* points, :func:`loo_means`), ``mu_null`` [1] at it and
    ``mu_null_err`` (the change of μ_null when ρ* moves by the standard error of the others'
    mean; NaN with fewer than 3 points). Inputs: one value per point: ``rho_v`` (ρ_v,
    <|f|>⁻²), ``n_vertices`` (N_v), ``sigma_f`` (σ_F, <|f|>)."""
    rho = np.asarray(rho_v, dtype=float)
    nv = np.asarray(n_vertices, dtype=float)
    sf = np.asarray(sigma_f, dtype=float)
    if not (rho.shape == nv.shape == sf.shape and rho.ndim == 1):
        raise ParameterError("rho_v, n_vertices and sigma_f need one value per point")
    star = loo_means(rho)
    mu = np.where(np.isfinite(star), mu_null(nv, sf, np.where(np.isfinite(star), star, 1.0)), np.nan)
    err = np.full(len(rho), np.nan)
    for k in range(len(rho)):
        others = np.delete(rho, k)
        others = others[np.isfinite(others)]
        if len(others) > 1 and np.isfinite(star[k]):
            se = others.std(ddof=1) / np.sqrt(len(others))
            err[k] = abs(float(mu_null(nv[k], sf[k], star[k] + se)) - mu[k])
    return {"rho_star": star, "mu_null": mu, "mu_null_err": err}


def fit_point(
    tilings,
    xi: float,
    *,
    n_iter: int = 8,
    n_sweeps: int = 1000,
    seed: int = 0,
    progress=None,
    basis=None,
    images: bool = False,
) -> dict:
    """The per-point part of the controlled route on one point's ``tilings`` (heights in
    <|f|>): the non-bonded structure, the wall (:func:`data_core`), the inversion at the data's
    box and N_v (:func:`inverse_monte_carlo`, ``n_iter`` × ``n_sweeps``), criterion (ii)'s χ²/dof
    for |h| ≥ 2``xi`` (ξ of Eq. 20, <|f|>), the data's non-bonded energies (criterion iii,
    k_BT) and Π_obs (:func:`pressure_at_data`, k_BT/<|f|>²). Returns a JSON-able dict: ``wall``,
    ``coef`` (the basis coefficients, k_BT), ``chi2_ii``, ``data_energy_nb``, ``pressure_obs``
    (dict), ``imc_history``, ``imc_seconds``, ``mu_obs``, ``sigma_F``, ``n_vertices``,
    ``bonded_fraction_below_0.066``, ``mc_energy``, ``s_last``. ``seed``: of the inversion's
    NVT runs; ``progress``: None or ``progress(iteration, history_entry)``, called after each
    of them; ``basis``: the :class:`PolarBasis` (None: the default knots); ``images``: every
    run sums the periodic images within the range (:func:`inverse_monte_carlo`; a data box
    narrower than twice the range runs instead of raising), recorded as ``images`` so that
    :func:`predict_point` runs its chains the same way."""
    import time

    basis = basis or PolarBasis()
    sig = float(np.mean([t.sigma for t in tilings]))
    mu_obs = float(np.mean([t.mu for t in tilings]))
    data = pair_structure(basis, tilings, R_EDGES)
    wall = data_core(data)
    t0 = time.time()
    coef, hist, (vg, tr, st, _) = inverse_monte_carlo(
        basis,
        data,
        mu_obs,
        sig,
        wall=wall,
        n_iter=n_iter,
        n_sweeps=n_sweeps,
        seed=seed,
        progress=progress,
        images=images,
    )
    pot = basis.potential(coef, wall)
    return {
        "wall": wall,
        "bonded_fraction_below_0.066": data.bonded_fraction_small,
        "coef": coef.tolist(),
        "imc_history": hist,
        "imc_seconds": time.time() - t0,
        "chi2_ii": g2_chi2(st, data, 2 * xi),
        "data_energy_nb": data_energy(pot, tilings, nonbonded=True).tolist(),
        "mc_energy": float(np.mean(tr.energy)),
        "pressure_obs": pressure_at_data(vg, tr, mu_obs, sig),
        "s_last": vg.scaled.tolist(),
        "mu_obs": mu_obs,
        "sigma_F": sig,
        "n_vertices": int(round(float(np.mean(data.n_vertices)))),
        "images": bool(images),
    }


def predict_point(
    fit: dict, pressure: float, *, mu_start: float | None = None, n_equil: int = 1500, n_sweeps: int = 3000, seed=0
) -> dict:
    """The controlled μ of one point at the study-wide ``pressure`` Π (k_BT/<|f|>²; the
    leave-one-out Π* of the other points' Π_obs): NPT chains from ``mu_start`` (default the
    fit's μ_obs) − 0.1, +0, + 0.1 (:func:`npt_starts`, ``n_equil`` + ``n_sweeps`` sweeps), then
    :func:`criteria` with the fit's χ² and data energies. Returns ``{"mu", "mu_err"}`` (None when
    undefined), ``"failed"`` (the failed criteria, each with why), ``"criteria"`` (i, ii, iii,
    spread, plateau) and ``"starts"`` (per start mu0, mu, mu_err, u1, u2, u_err). ``pressure``
    not finite: undefined, "(loo) fewer than two points: no leave-one-out pressure". ``seed``:
    of the NPT chains (:func:`npt_starts`), which sum the periodic images where the fit did
    (``fit["images"]``; absent in fits of older versions: the minimum image)."""
    if not np.isfinite(pressure):
        return {"mu": None, "mu_err": None, "failed": ["(loo) fewer than two points: no leave-one-out pressure"]}
    basis = PolarBasis()
    pot = basis.potential(np.asarray(fit["coef"], dtype=float), fit["wall"])
    mu0 = float(fit["mu_obs"] if mu_start is None else mu_start)
    starts = npt_starts(
        pot,
        mu0,
        fit["sigma_F"],
        int(fit["n_vertices"]),
        pressure,
        n_equil=n_equil,
        n_sweeps=n_sweeps,
        seed=seed,
        images=bool(fit.get("images", False)),
    )
    crit = criteria(starts, fit["chi2_ii"], fit["data_energy_nb"])
    return {
        "mu": crit["mu"],
        "mu_err": crit.get("mu_err"),
        "failed": crit["failed"],
        "criteria": {k: crit[k] for k in ("i", "ii", "iii", "spread", "plateau")},
        "starts": [{k: st[k] for k in ("mu0", "mu", "mu_err", "u1", "u2", "u_err")} for st in starts],
    }
