"""The "energy" ε(μ, N_v), the free energy F(μ) and the theory's μ(φ, σ) (spec force-space §5,
supplement Eqs. 26–28, Figs. 14–15).

``ε(μ, N_v) = −ln ∫_{[0,1)^{2N_v}} Π ds_i exp(−Σ_{i<j} V(Γ(μ)(s_j − s_i)))`` (Eq. 26; each pair once).
Two estimators, both over a μ grid in parallel (Rust, rayon):

* :func:`epsilon_uniform` (formerly ``epsilon_eq28``) — the paper's Eq. 28: ``−ln mean_n e^{−U_n}`` over ``N_MC`` uniform
  configurations (log-sum-exp), bootstrap error, convergence with N_MC (Fig. 15b). It is an
  exponential average dominated by the rare lowest-U configurations: it converges only while
  ``var(U)`` is O(1), i.e. for small N_v; for large N_v it returns ``≈ min_n U_n + ln N_MC`` and
  its bootstrap error is a lower bound.
* :func:`epsilon_staged` — Metropolis chains at couplings ``0 = λ_0 < … < λ_K = 1`` joined by
  Bennett's acceptance ratio (default, ``join="bar"``) or the trapezoid ``∫⟨U⟩_λ dλ``
  (``join="ti"``, only for bounded potentials), block-bootstrap errors.

:func:`scaling_collapse` and :func:`extrapolate` implement Eq. 27 (``ε = N_v³ e(μ)``).
**[choice, spec §5]** ``F(μ) = ε(μ, N_v) − N_v ln A(μ) + N_v f_p* A(μ) − ln|dA/dμ|`` — the −ln of
the NPT ensemble's density of μ — and the paper route's μ is its minimum
(:func:`mu_from_free_energy`, formerly ``mu_theory``, which also gives ⟨μ⟩ under e^{−F};
compare with ⟨μ⟩ of a direct NPT run, :class:`forcespace.vertexgas.VertexGas`).

Length: about 520 lines — the two ε estimators share their checks, chunking and progress bar;
F(μ), its stationary pressure, the leave-one-out route and their result types read each
other's conventions; the deprecated names of issue 33 sit at the end.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._progress import show_progress
from .deprecation import DictAccess, alias, moved, renamed_keyword
from .errors import ParameterError
from .forcebox import box_area, darea_dmu
from .potential import PairPotential

__all__ = [
    "EpsilonScan",
    "epsilon_uniform",
    "stationary_pressure",
    "loo_pressure_route",
    "epsilon_staged",
    "default_lambdas",
    "second_virial",
    "scaling_collapse",
    "extrapolate",
    "free_energy",
    "mu_from_free_energy",
    "FreeEnergyMinimum",
    "TheoryResult",
]


@dataclass
class EpsilonScan:
    """ε(μ, N_v) on a μ grid ``mus`` (dimensionless) for ``n_vertices`` = N_v vertices: ``eps``
    and its standard error ``err`` (k_B T, one per μ), the estimator ``method`` (``"eq28"``:
    :func:`epsilon_uniform`; ``"bar"`` or ``"ti"``: :func:`epsilon_staged`'s join) and its
    ``settings`` (the keyword values used; ``sigma`` in height units); ``convergence`` (eq28 only):
    ``(checkpoints, eps at each N_MC (len(mus), len(checkpoints)))``; ``energies``: the raw
    U samples (eq28: (len(mus), N_MC); staged: (len(mus), K, n_samples))."""

    mus: np.ndarray
    n_vertices: int
    eps: np.ndarray
    err: np.ndarray
    method: str
    settings: dict
    convergence: tuple | None = None
    energies: np.ndarray | None = field(default=None, repr=False)


def _check_common(mus, n_vertices, sigma, threads):
    mus = np.atleast_1d(np.asarray(mus, dtype=float))
    if mus.ndim != 1 or len(mus) == 0 or np.any(~(mus > 0)) or np.any(~(mus < 1)):
        raise ParameterError(f"mus must be a non-empty 1D array with 0 < mu < 1, got {mus}")
    if int(n_vertices) < 2:
        raise ParameterError(f"n_vertices must be >= 2, got {n_vertices}")
    if not (sigma > 0):
        raise ParameterError(f"sigma_box must be > 0, got {sigma}")
    if int(threads) < 1:
        raise ParameterError(f"threads must be >= 1, got {threads}")
    from .run.size import check_vertex_gas

    # ``threads`` μ values are sampled at once, each with its own configurations
    check_vertex_gas(n_vertices, min(int(threads), len(mus)), why="one per thread")
    return mus


def _rows(mus, threads, bar, sample):
    """The rows of ``sample(mus[chunk])`` (one per μ), for chunks of ``threads`` μ values run
    together in Rust; advances and finally closes the progress ``bar`` (or None)."""
    try:
        for sl in _chunks(len(mus), max(1, int(threads))):
            yield from np.asarray(sample(mus[sl]))
            if bar is not None:
                bar.update(sl.stop - sl.start)
    finally:
        if bar is not None:
            bar.close()


def _chunks(n, size):
    return [slice(i, min(i + size, n)) for i in range(0, n, size)]


@renamed_keyword("sigma", "sigma_box")
def epsilon_uniform(
    potential: PairPotential,
    mus,
    n_vertices: int,
    n_mc: int = 25000,
    *,
    sigma_box: float = 15.0,
    seed: int = 0,
    threads: int = 1,
    n_boot: int = 200,
    checkpoints=None,
    progress: bool | None = None,
    keep_energies: bool = False,
    images: bool = False,
) -> EpsilonScan:
    """ε(μ, N_v) by uniform sampling, the paper's Eq. 28, at every μ of ``mus`` (the same seeded
    uniform configurations at each μ; formerly ``epsilon_eq28``, kept as a deprecated alias). ``checkpoints``: N_MC values for the convergence curve (default 10 log-spaced).

    ``potential``: the :class:`~forcespace.potential.PairPotential` (heights in ⟨|f|⟩, V in
    k_B T); ``n_vertices`` vertices in the box Γ(μ) of side ``sigma_box`` (σ_F, ⟨|f|⟩);
    ``n_mc`` uniform configurations per μ; ``seed``; ``threads`` (results identical for any
    count); ``n_boot`` bootstrap resamples for the errors; ``progress``: a bar (None: only
    when stderr is a terminal);
    ``keep_energies``: keep every configuration's energy U (k_B T) in the result; ``images``
    (False): allow boxes narrower than twice the potential's range with the sum over every
    periodic image within it (:class:`forcespace.vertexgas.VertexGas`), instead of refusing
    them. ε is in k_B T, μ dimensionless."""
    mus = _check_common(mus, n_vertices, sigma_box, threads)
    if int(n_mc) < 2:
        raise ParameterError(f"n_mc must be >= 2, got {n_mc}")
    if checkpoints is None:
        checkpoints = np.unique(np.geomspace(min(100, n_mc), n_mc, 10).astype(int))
    checkpoints = np.asarray(checkpoints, dtype=int)
    eps, err, conv, us = [], [], [], []

    def sample(m):
        return _core.vg_uniform_energies(
            potential._core, m, float(sigma_box), int(n_vertices), int(n_mc), int(seed), int(threads), bool(images)
        )

    for row in _rows(mus, threads, _bar(progress, len(mus), "eps eq28"), sample):
        e, s = _core.vg_eps_eq28(row, int(n_boot), int(seed))
        eps.append(e)
        err.append(s)
        conv.append([_core.vg_eps_eq28(row[:c], 0, 0)[0] for c in checkpoints])
        if keep_energies:
            us.append(row)
    return EpsilonScan(
        mus,
        int(n_vertices),
        np.array(eps),
        np.array(err),
        "eq28",
        dict(n_mc=int(n_mc), sigma=sigma_box, seed=seed, n_boot=n_boot),
        (checkpoints, np.array(conv)),
        np.array(us) if keep_energies else None,
    )


@renamed_keyword("sigma", "sigma_box")
def second_virial(
    potential: PairPotential, mus, n_vertices: int, *, sigma_box: float = 15.0, n_grid: int = 2001
) -> dict:
    """The dilute-gas limit of Eq. 26 (second virial, every pair independent):
    ``B = ∫ (e^{−V(h)} − 1) d²h`` (height units², over the disk |h| < range, midpoint rule on an
    ``n_grid``² Cartesian grid), ``ε ≈ −M ln(1 + B/A(μ))`` and ``⟨U⟩ ≈ M (∫V e^{−V} d²h / A) /
    (1 + B/A)`` with ``M = N_v(N_v − 1)/2`` pairs (k_B T).

    An analytic reference for the estimators where it holds: the neglected cluster terms are
    O(N_v³ (B/A)²). It fails — and so does every estimator that does not find it — when the
    potential is not H-stable (an attraction with too thin a hard core, e.g. h_HC = 0.02 under a
    −2 k_BT well): there the equilibrium of even a few dozen vertices is one collapsed cluster
    (docs/vertex-gas.md, "Stability"). Returns ``{"B", "UV", "eps", "U"}`` (``eps``, ``U`` per μ).

    ``potential``: the :class:`~forcespace.potential.PairPotential` (V in k_B T; range > 0);
    ``mus``: the μ grid (dimensionless, 0 < μ < 1); ``n_vertices``: N_v (≥ 2); ``sigma_box``: σ_F =
    Γyy of the box Γ(μ), A(μ) = σ²(1/μ² − 1) (height units, those of the potential: ⟨|f|⟩ in the
    pipeline). ``B`` (height units²) and ``UV`` = ∫V e^{−V} d²h (k_B T · height units²) do not
    depend on μ, N_v or σ."""
    mus = _check_common(mus, n_vertices, sigma_box, 1)
    r = float(potential.range)
    if not (r > 0):
        raise ParameterError("second_virial needs a potential with range > 0 (the ideal gas has B = 0)")
    if int(n_grid) < 11:
        raise ParameterError(f"n_grid must be >= 11, got {n_grid}")
    n = int(n_grid)
    x = (np.arange(n) + 0.5) / n * 2 * r - r
    da = (2 * r / n) ** 2
    b = uv = 0.0
    for xi in np.array_split(x, max(1, n // 200)):
        hx, hy = np.meshgrid(xi, x, indexing="ij")
        h = np.column_stack([hx.ravel(), hy.ravel()])
        h = h[np.einsum("ij,ij->i", h, h) < r * r]
        v = potential(h)
        w = np.exp(-v)
        b += float(np.sum(w - 1.0)) * da
        uv += float(np.sum(v * w)) * da
    a = box_area(mus, sigma_box)
    m = int(n_vertices) * (int(n_vertices) - 1) / 2
    return {"B": b, "UV": uv, "eps": -m * np.log1p(b / a), "U": m * (uv / a) / (1.0 + b / a)}


def default_lambdas(k: int = 16, power: float = 3.0) -> np.ndarray:
    """λ_j = (j/k)^power, j = 0..k: dense near λ = 0 where the hard core makes ⟨U⟩_λ steep."""
    if int(k) < 1 or not (power > 0):
        raise ParameterError(f"need k >= 1 and power > 0, got k={k}, power={power}")
    return (np.arange(int(k) + 1) / int(k)) ** power


@renamed_keyword("sigma", "sigma_box")
def epsilon_staged(
    potential: PairPotential,
    mus,
    n_vertices: int,
    *,
    lambdas=None,
    n_equil: int = 500,
    n_samples: int = 2000,
    thin: int = 5,
    step: float = 0.01,
    join: str = "bar",
    block: int | None = None,
    n_boot: int = 100,
    mode: str = "checkerboard",
    sigma_box: float = 15.0,
    seed: int = 0,
    threads: int = 1,
    progress: bool | None = None,
    keep_energies: bool = False,
) -> EpsilonScan:
    """λ-staged ε at every μ: chains of ``n_equil`` (step tuned) then ``n_samples`` samples
    every ``thin`` sweeps at each λ (stage 0: exact uniform samples); ``join`` "bar" | "ti";
    block-bootstrap error with blocks of ``block`` samples (default n_samples/20).

    ``potential`` (V in k_B T, heights in ⟨|f|⟩), ``mus`` (dimensionless), ``n_vertices`` in
    the box Γ(μ) of side ``sigma_box`` (⟨|f|⟩); ``lambdas``: the coupling stages 0 … 1 (default
    :func:`default_lambdas`); ``step``: the initial move size (⟨|f|⟩); ``n_boot`` bootstrap resamples;
    ``mode``: the sweep order, "checkerboard" (parallel) or "sequential"; ``seed``,
    ``threads``, ``progress`` (a bar; None: only when stderr is a terminal); ``keep_energies`` keeps the sampled energies (k_B T)."""
    mus = _check_common(mus, n_vertices, sigma_box, threads)
    if join not in ("bar", "ti"):
        raise ParameterError(f"join must be 'bar' or 'ti', got {join!r}")
    lam = default_lambdas() if lambdas is None else np.asarray(lambdas, dtype=float)
    block = max(1, int(n_samples) // 20) if block is None else int(block)
    eps, err, us = [], [], []

    def sample(m):
        return _core.vg_sample_stages(
            potential._core,
            m,
            float(sigma_box),
            int(n_vertices),
            lam,
            int(n_equil),
            int(n_samples),
            int(thin),
            float(step),
            mode,
            int(seed),
            int(threads),
        )

    for row in _rows(mus, threads, _bar(progress, len(mus), f"eps {join}"), sample):
        e, s = _core.vg_eps_staged(lam, np.ascontiguousarray(row), join, block, int(n_boot), int(seed))
        eps.append(e)
        err.append(s)
        if keep_energies:
            us.append(row)
    return EpsilonScan(
        mus,
        int(n_vertices),
        np.array(eps),
        np.array(err),
        join,
        dict(
            lambdas=lam.tolist(),
            n_equil=n_equil,
            n_samples=n_samples,
            thin=thin,
            step=step,
            block=block,
            n_boot=n_boot,
            mode=mode,
            sigma=sigma_box,
            seed=seed,
        ),
        None,
        np.array(us) if keep_energies else None,
    )


def _bar(progress, total, desc):
    if not show_progress(progress):
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="mu", leave=False)


def scaling_collapse(scans) -> dict:
    """Eq. 27: ``e(μ) = ε(μ, N_v)/N_v³`` for each scan of ``scans`` (an iterable of
    :class:`EpsilonScan`, one per N_v; a later scan of the same N_v replaces an earlier one):
    ``{N_v: (mus, e, e_err)}``, e and its error in k_B T."""
    return {s.n_vertices: (s.mus, s.eps / s.n_vertices**3, s.err / s.n_vertices**3) for s in scans}


def extrapolate(scans, n_target: int = 3000, use=None):
    """ε(μ, n_target) from Eq. 27: ``n_target³ ē(μ)`` with ē the error-weighted mean of
    ``ε/N_v³`` over the scans with N_v in ``use`` (default: the two largest). All scans must share
    the μ grid. Returns ``(eps, err)``; err combines the weighted error with the spread of the
    used N_v (the collapse's own inaccuracy)."""
    scans = sorted(scans, key=lambda s: s.n_vertices)
    if use is None:
        use = [s.n_vertices for s in scans[-2:]]
    sel = [s for s in scans if s.n_vertices in set(use)]
    if not sel:
        raise ParameterError(f"no scan with N_v in {use}")
    mus = sel[0].mus
    if any(len(s.mus) != len(mus) or np.any(s.mus != mus) for s in sel):
        raise ParameterError("the scans must share the same mu grid")
    e = np.array([s.eps / s.n_vertices**3 for s in sel])
    w = np.array([1.0 / np.maximum(s.err / s.n_vertices**3, 1e-300) ** 2 for s in sel])
    mean = np.sum(w * e, axis=0) / np.sum(w, axis=0)
    stat = 1.0 / np.sqrt(np.sum(w, axis=0))
    spread = np.std(e, axis=0, ddof=1) if len(sel) > 1 else np.zeros_like(mean)
    return n_target**3 * mean, n_target**3 * np.hypot(stat, spread)


@renamed_keyword("sigma", "sigma_box")
def free_energy(mus, eps, n_vertices: int, pressure: float, sigma_box: float = 15.0) -> np.ndarray:
    """**[choice, spec §5]** ``F(μ) = ε − N_v ln A(μ) + N_v f_p* A(μ) − ln|dA/dμ|`` (k_B T),
    ``|dA/dμ| = 2σ²/μ³``; e^{−F} is the NPT density of μ.

    ``mus`` (dimensionless) and ``eps`` (ε of Eq. 28 at each, k_B T), ``n_vertices`` N_v,
    ``pressure`` f_p* (k_B T per ⟨|f|⟩², the NPT run's), ``sigma_box`` the box's σ_F (⟨|f|⟩)."""
    mus = np.asarray(mus, dtype=float)
    a = box_area(mus, sigma_box)
    return np.asarray(eps) - n_vertices * np.log(a) + n_vertices * pressure * a - np.log(darea_dmu(mus, sigma_box))


@renamed_keyword("sigma", "sigma_box")
def stationary_pressure(mus, eps, n_vertices: int, sigma_box: float, mu_target: float, half_width: int = 2) -> float:
    """The pressure ``Π = N_v f_p*`` (k_B T per height unit², heights in <|f|>) at which F(μ)
    (:func:`free_energy`) is stationary at ``mu_target``:
    ``dF/dμ = ε′ − N_v A′/A + Π A′ + 3/μ = 0`` (``A = σ²(1/μ² − 1)``, ``A′ = −2σ²/μ³``,
    ``−ln|A′|`` contributes ``+3/μ``), so ``Π = (N_v A′/A − ε′ − 3/μ)/A′``; ε′ from a quadratic
    through the ``2·half_width + 1`` grid points nearest ``mu_target`` (exact for ε quadratic
    in μ). For ε = 0 it is the ideal gas's ``N_v/A + 3μ²/(2σ²)``. NaN when ``mu_target`` is
    outside the grid or ε is not finite there.

    ``mus``: the increasing μ grid (dimensionless, at least 3 points); ``eps``: ε(μ, N_v) on it
    (k_B T, e.g. :attr:`EpsilonScan.eps`); ``n_vertices``: N_v of the scan; ``sigma_box``: σ_F =
    Γyy of the box Γ(μ) (height units, <|f|> in the pipeline); ``mu_target``: the μ
    (dimensionless) at which F is to be stationary; ``half_width`` as above."""
    mus = np.asarray(mus, dtype=float)
    eps = np.asarray(eps, dtype=float)
    m = float(mu_target)
    if not (mus[0] <= m <= mus[-1]) or len(mus) < 3:
        return float("nan")
    k = np.argsort(np.abs(mus - m))[: min(len(mus), 2 * half_width + 1)]
    if not np.all(np.isfinite(eps[k])):
        return float("nan")
    c = np.polyfit(mus[k] - m, eps[k], 2)
    de = float(c[1])
    a = float(box_area(m, sigma_box))
    ap = -2.0 * sigma_box**2 / m**3
    return (n_vertices * ap / a - de - 3.0 / m) / ap


def loo_pressure_route(points) -> dict:
    """The paper's route with **one pressure for the study, by leave-one-out** (issue 22): each
    point ``j`` (a dict with ``mus``, ``eps`` (ε on them, k_B T), ``n_vertices``, ``sigma``
    (the route's box, <|f|>) and ``mu_target`` (its measured μ)) gives the pressure
    ``Π_j`` at which its F is stationary at its own μ (:func:`stationary_pressure`); the
    prediction at point k uses ``Π*_{−k}``, the mean of the other points' Π_j, and
    ``f_p* = Π*_{−k}/N_v,k`` — point k's own μ never enters its prediction. Returns
    ``pressure_obs`` (Π_j), ``pressure_loo`` (Π*_{−k}), ``fp_star_loo`` (f_p*), ``mu`` (the
    minimum of F_k at it, :func:`mu_from_free_energy`), ``at_edge`` (that minimum on the grid's edge:
    no prediction) and ``pressure_study`` (the mean of all Π_j, the study's one value)."""
    pts = list(points)
    if len(pts) < 2:
        raise ParameterError("the leave-one-out pressure needs at least 2 points")
    pobs = np.array([stationary_pressure(p["mus"], p["eps"], p["n_vertices"], p["sigma"], p["mu_target"]) for p in pts])
    ok = np.isfinite(pobs)
    tot, n = float(np.sum(pobs[ok])), int(np.sum(ok))
    loo = np.array(
        [(tot - (x if np.isfinite(x) else 0.0)) / (n - int(np.isfinite(x))) if n > 1 else np.nan for x in pobs]
    )
    mu, edge, fp = [], [], []
    for p, pi in zip(pts, loo):
        nv = int(p["n_vertices"])
        if not np.isfinite(pi):
            mu.append(float("nan"))
            edge.append(True)
            fp.append(float("nan"))
            continue
        F = free_energy(p["mus"], p["eps"], nv, pi / nv, p["sigma"])
        mu.append(float(mu_from_free_energy(p["mus"], F).mu_min))
        edge.append(bool(np.argmin(F) in (0, len(F) - 1)))
        fp.append(float(pi / nv))
    return {
        "pressure_obs": pobs,
        "pressure_loo": loo,
        "fp_star_loo": np.array(fp),
        "mu": np.array(mu),
        "at_edge": np.array(edge),
        "pressure_study": float(np.mean(pobs[ok])) if n else float("nan"),
    }


@dataclass(frozen=True)
class FreeEnergyMinimum(DictAccess):
    """The μ of a free-energy curve (:func:`mu_from_free_energy`), dimensionless: ``mu_min`` (the
    minimum of F), ``mu_mean`` (⟨μ⟩ under e^{−F}) and their errors ``mu_min_err``,
    ``mu_mean_err`` (None without ``F_err``). ``r["mu_min"]`` still works for one release, with a
    ``DeprecationWarning`` (:class:`forcespace.deprecation.DictAccess`; ``as_dict()``)."""

    mu_min: float
    mu_mean: float
    mu_min_err: float | None = None
    mu_mean_err: float | None = None


def mu_from_free_energy(mus, F, F_err=None, n_draws: int = 400, seed: int = 0) -> FreeEnergyMinimum:
    """The μ of a free-energy curve F(μ) on a grid, the paper's route (formerly ``mu_theory``;
    not the controlled μ, :attr:`TheoryResult.mu_controlled`): ``mu_min`` (parabola through the lowest grid point and
    its neighbours) and ``mu_mean`` = ⟨μ⟩ under e^{−F} (trapezoid); with ``F_err`` (independent
    Gaussian errors) their errors by resampling, ``mu_min_err``, ``mu_mean_err``: a
    :class:`FreeEnergyMinimum`.

    ``mus`` the grid (dimensionless), ``F`` on it (k_B T); ``n_draws`` resamples of ``F_err``
    with generator ``seed``."""
    mus = np.asarray(mus, dtype=float)
    F = np.asarray(F, dtype=float)
    if len(mus) < 3 or F.shape != mus.shape or np.any(np.diff(mus) <= 0):
        raise ParameterError("need >= 3 increasing mus and F of the same shape")

    def one(f):
        k = int(np.clip(np.argmin(f), 1, len(f) - 2))
        x, y = mus[k - 1 : k + 2], f[k - 1 : k + 2]
        c = np.polyfit(x, y, 2)
        m = -c[1] / (2 * c[0]) if c[0] > 0 else mus[np.argmin(f)]
        m = float(np.clip(m, mus[0], mus[-1]))
        p = np.exp(-(f - f.min()))
        mean = float(np.trapezoid(mus * p, mus) / np.trapezoid(p, mus))
        return m, mean

    m, mean = one(F)
    if F_err is None:
        return FreeEnergyMinimum(m, mean)
    rng = np.random.default_rng(seed)
    draws = np.array([one(F + rng.normal(0, 1, F.shape) * np.asarray(F_err)) for _ in range(n_draws)])
    return FreeEnergyMinimum(m, mean, float(draws[:, 0].std(ddof=1)), float(draws[:, 1].std(ddof=1)))


@dataclass(frozen=True)
class TheoryResult:
    """μ_theory at one (φ, σ) point and the free-energy curve it comes from (``<point>/theory``,
    :mod:`forcespace.store.theory`).

    ``summary``: the scalars — ``mu_theory`` (the controlled route's μ, the value that drives
    Eq. 1: :attr:`mu_controlled`), ``mu_theory_err``, ``mu_paper`` (the paper's uncontrolled
    route: :attr:`mu_paper_route`),
    ``method``, and the route's ``mu_F_min``, ``mu_F_mean`` (with ``_err``), ``mu_npt``, … (keys in
    docs/pipeline.md, "Stage summaries"). ``mu_grid`` [1], ``epsilon`` and ``epsilon_err``
    (Eq. 28, k_B T), ``free_energy`` (F(μ), k_B T) and ``convergence`` (``(N_MC checkpoints,
    ε at each, shape (len(mu_grid), len(checkpoints)))``): None where not computed."""

    summary: dict
    mu_grid: np.ndarray | None = None
    epsilon: np.ndarray | None = None
    epsilon_err: np.ndarray | None = None
    free_energy: np.ndarray | None = None
    convergence: tuple | None = None

    @property
    def mu_controlled(self) -> float:
        """The controlled route's μ at this point, the value that drives Eq. 1 (the summary's
        ``mu_theory``; NaN if none: at the point stage, where the controlled μ is study-level)."""
        return float(self.summary.get("mu_theory", float("nan")))

    @property
    def mu_paper_route(self) -> float:
        """The paper's (uncontrolled) route's μ: the minimum of F(μ) (the summary's
        ``mu_paper``; NaN where the route was not computed)."""
        return float(self.summary.get("mu_paper", float("nan")))

    @property
    def mu_theory(self) -> float:
        """Deprecated name of :attr:`mu_controlled` (one release)."""
        msg = "TheoryResult.mu_theory is deprecated, use TheoryResult.mu_controlled (or mu_paper_route)"
        warnings.warn(msg, DeprecationWarning, stacklevel=2)
        return self.mu_controlled


# Deprecated (one release): ``epsilon_eq28``, and ``mu_theory``, the paper route's minimum of F.
def _mu_theory(mus, F, F_err=None, n_draws: int = 400, seed: int = 0) -> dict:
    """:func:`mu_from_free_energy` as the dict the old ``mu_theory`` returned."""
    return mu_from_free_energy(mus, F, F_err, n_draws, seed).as_dict()


epsilon_eq28 = alias(epsilon_uniform, "epsilon_eq28")
mu_theory = alias(_mu_theory, "mu_theory", "forcespace.freeenergy.mu_from_free_energy")

# The results-file records are forcespace.store.montecarlo and forcespace.store.theory (one
# layout each); the old writers here, routed there:
__getattr__ = moved(
    __name__,
    {"write_montecarlo": "forcespace.store.montecarlo", "write_theory": "forcespace.store.theory:write_free_energy"},
)
