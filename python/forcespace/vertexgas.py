"""Vertex-gas Monte Carlo in the force-space box (spec force-space §4, supplement Eqs. 24–25).

The box at 𝒩1 = 0 (docs/conventions.md): ``Γ(μ) = [[−σ, −σ/μ], [σ/μ, σ]]`` with **columns**
``Γx = (−σ, σ/μ)``, ``Γy = (−σ/μ, σ)``, ``σ = Γyy = 15`` by default, area
``A = σ²(1/μ² − 1)`` (Eq. 16); vertices at ``h = Γ s``, ``s ∈ [0, 1)²`` (Eq. 25); heights in
the tilings' height unit (the mean edge force ⟨|f|⟩ by default; :mod:`forcespace.forcebox`).

Energy (Eq. 24) ``E = Σ_{i<j} V(h_j − h_i) + N_v f_p* A`` (each pair once **[choice]**, β = 1),
``f_p* = 1/A_obs`` by default. Moves: single-vertex Gaussian displacements (standard deviation
``step`` = 0.01 per component, variance 1e-4; adaptive during ``tune`` runs), and every
``box_every`` (10) sweeps a box move in μ with affine vertex motion, accepted with
``min(1, exp(−λΔU − N_v f_p* ΔA + N_v ln(A'/A) + ln(|dA/dμ|'/|dA/dμ|)))`` (measure dA).
With ``images=True`` a box narrower than twice the potential's range is simulated with the sum
over every periodic image within the range (``E`` then includes each vertex with its own images).
Sweeps are checkerboard-parallel (rayon; cells ≥ the potential's range wide along the box's
reduced directions, grid shifted at random every sweep, one random stream per cell and sweep:
identical results for a seed whatever ``threads``) or sequential.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._progress import show_progress
from .deprecation import renamed_keyword
from .errors import ParameterError
from .forcebox import box_area, gamma_box, mu_of_area
from .potential import PairPotential

__all__ = ["gamma_box", "box_area", "mu_of_area", "VertexGas", "Trace"]


@dataclass
class Trace:
    """Observables of a run, one entry per sample: ``sweep`` index, pair ``energy`` U (k_B T),
    box ``mu`` (dimensionless) and ``area`` (height units²); acceptance ratios; ``snapshots``
    (heights, (n, N_v, 2)) if asked.

    ``translate_acceptance``: accepted / attempted vertex moves over the run (NaN if none);
    ``box_acceptance``: the same for the box moves (NaN if none, e.g. ``box_every = 0``);
    ``interrupted``: True when the run stopped early (Ctrl-C or an error of the progress
    callback), the samples up to then kept."""

    sweep: np.ndarray
    energy: np.ndarray
    mu: np.ndarray
    area: np.ndarray
    translate_acceptance: float
    box_acceptance: float
    interrupted: bool = False
    snapshots: list = field(default_factory=list)
    #: pair evaluations of V in the vertex trials (two per neighbour within reach)
    pairs: int = 0

    @property
    def mean_mu(self) -> float:
        """⟨μ⟩ over the samples."""
        return float(np.mean(self.mu))

    def mu_histogram(self, bins=50, range=None):
        """Normalised histogram of μ: ``(density, edges)`` (``numpy.histogram`` with
        ``density=True``): ``bins`` a number of bins or their edges, ``range`` (μ_min, μ_max) or
        None (the samples' min and max)."""
        return np.histogram(self.mu, bins=bins, range=range, density=True)


def _merge(parts):
    def cat(k):
        return np.concatenate([np.asarray(p[k]) for p in parts]) if parts else np.zeros(0)

    ta = sum(p["translate_attempted"] for p in parts)
    tacc = sum(p["translate_accepted"] for p in parts)
    ba = sum(p["box_attempted"] for p in parts)
    bacc = sum(p["box_accepted"] for p in parts)
    return (
        cat("sweep").astype(np.int64),
        cat("energy"),
        cat("mu"),
        cat("area"),
        tacc / ta if ta else float("nan"),
        bacc / ba if ba else float("nan"),
        sum(int(p.get("pairs", 0)) for p in parts),
    )


class VertexGas:
    """A vertex-gas Monte Carlo simulation (module docstring for the physics).

    Units: heights h, the box side ``sigma_box`` and the move size ``step`` in the tilings'
    height unit (the mean edge force ⟨|f|⟩, or the supplement's unit when the potential is
    in it); areas in height units²; μ, ``box_step``, ``lam`` dimensionless; energies in k_B T
    (β = 1); the pressure f_p* in k_B T per height unit².

    Parameters
    ----------
    potential : forcespace.potential.PairPotential
        The pair potential V(h) (k_B T, of h in height units).
    mu : float
        The starting box shape μ ∈ (0, 1) (dimensionless).
    n_vertices : int, optional
        N_v ≥ 2 vertices at uniform random scaled coordinates (from ``seed``); or give ``s``.
    s : array of shape (N_v, 2), optional
        Scaled coordinates s ∈ [0, 1)² of the vertices (h = Γ(μ) s).
    sigma_box : float
        σ = Γ_yy = −Γ_xx of the box Γ(μ), in height units (15, the supplement's); the same
        name as ``[montecarlo] sigma_box`` and the stored ``sigma_box`` attribute. Not the
        shear stress ``stress`` of :func:`forcespace.simulate` (σ0). The old keyword ``sigma``
        is accepted for one release with a ``DeprecationWarning``.
    pressure : float, optional
        f_p* (k_B T per height unit²); default ``1/a_obs``.
    a_obs : float, optional
        The observed box area (height units²) for the default pressure; default A(μ).
    lam : float
        λ ∈ [0, 1], the weight e^{−λU} (dimensionless).
    step : float
        Standard deviation of a vertex move, per component, in height units (0.01; adapted
        during ``run(tune=True)``).
    box_step : float
        Half-width of a box move in μ (dimensionless, 0.005).
    box_every : int
        Sweeps between box moves (10; 0 = fixed box, NVT).
    mode : {"checkerboard", "sequential"}
        Parallel checkerboard sweeps or sequential ones.
    seed : int
        The random generator's seed (identical results whatever ``threads``).
    threads : int
        Rayon threads of this simulation (≥ 1).
    images : bool
        False (default): a box narrower than twice the potential's range is refused
        (``ParameterError``) and box moves are walled at it. True: where the potential's range
        exceeds half the smallest width of Γ(μ) (the supplement's literal box, σ = 15 and
        h_CO = 10, at μ > 0.5), sum every periodic image within the range, each vertex's own
        images included (``(N_v/2) Σ_{L≠0} V(L)``, which depends on the box shape); where the
        range fits, the run is the same bit for bit. Refused (``ParameterError``, with the
        numbers) only where the image sum would need more than 1024 lattice images.

    Notes
    -----
    A size whose memory (about :data:`forcespace.run.size.BYTES_PER_VERTEX` per vertex)
    exceeds the memory available now is refused (``ParameterError``) before anything is
    allocated.
    """

    @renamed_keyword("sigma", "sigma_box")
    def __init__(
        self,
        potential: PairPotential,
        mu: float,
        n_vertices: int | None = None,
        s=None,
        *,
        sigma_box: float = 15.0,
        pressure: float | None = None,
        a_obs: float | None = None,
        lam: float = 1.0,
        step: float = 0.01,
        box_step: float = 0.005,
        box_every: int = 10,
        mode: str = "checkerboard",
        seed: int = 0,
        threads: int = 1,
        images: bool = False,
    ):
        if not (0.0 < mu < 1.0):
            raise ParameterError(f"mu must satisfy 0 < mu < 1, got {mu}")
        if s is None:
            if n_vertices is None or int(n_vertices) < 2:
                raise ParameterError(f"n_vertices must be >= 2, got {n_vertices}")
            from .run.size import check_vertex_gas

            check_vertex_gas(n_vertices)  # before anything is allocated (docs/reliability.md, "Size")
            rng = np.random.default_rng(seed)
            s = rng.random((int(n_vertices), 2))
        s = np.ascontiguousarray(s, dtype=float)
        if s.ndim != 2 or s.shape[1] != 2 or len(s) < 2:
            raise ParameterError(f"s must have shape (n_vertices >= 2, 2), got {s.shape}")
        if pressure is None:
            a = box_area(mu, sigma_box) if a_obs is None else a_obs
            if not (a > 0):
                raise ParameterError(f"a_obs must be > 0, got {a}")
            pressure = 1.0 / a
        if int(threads) < 1:
            raise ParameterError(f"threads must be >= 1, got {threads}")
        self.potential = potential
        #: σ = Γ_yy of the box (height units).
        self.sigma_box = float(sigma_box)
        self.pressure = float(pressure)
        self._sim = _core.VertexGasSimulation(
            potential._core,
            float(mu),
            s,
            float(sigma_box),
            float(pressure),
            float(lam),
            float(step),
            float(box_step),
            int(box_every),
            mode,
            int(seed),
            int(threads),
            bool(images),
        )
        self._n = len(s)
        self.images = bool(images)
        self.trace: Trace | None = None

    @property
    def sigma(self) -> float:
        """Deprecated name of :attr:`sigma_box` (one release)."""
        warnings.warn("VertexGas.sigma is deprecated, use VertexGas.sigma_box", DeprecationWarning, stacklevel=2)
        return self.sigma_box

    @property
    def mu(self) -> float:
        """Current μ of the box."""
        return self._sim.mu

    @property
    def gamma(self) -> np.ndarray:
        """Current Γ(μ) (columns Γx, Γy)."""
        return gamma_box(self.mu, self.sigma_box)

    @property
    def area(self) -> float:
        """The current box area A(μ) = |det Γ(μ)| (⟨|f|⟩²)."""
        return float(box_area(self.mu, self.sigma_box))

    @property
    def energy(self) -> float:
        """The incrementally updated pair energy U (k_B T)."""
        return self._sim.energy

    @property
    def step(self) -> float:
        """The current vertex move size (⟨|f|⟩), adapted while ``tune``."""
        return self._sim.step

    def full_energy(self) -> float:
        """U recomputed from scratch."""
        return self._sim.full_energy()

    def energy_at(self, mu: float) -> float:
        """U of the current configuration (same scaled coordinates) in the box Γ(mu): the
        affine deformation of a box move, without making it (k_B T)."""
        return self._sim.energy_at(float(mu))

    @property
    def heights(self) -> np.ndarray:
        """Vertex heights h = Γ s, (N_v, 2)."""
        return np.asarray(self._sim.heights())

    @property
    def scaled(self) -> np.ndarray:
        """Scaled coordinates s ∈ [0, 1)², (N_v, 2)."""
        return np.asarray(self._sim.scaled())

    def run(
        self,
        n_sweeps: int,
        sample_every: int = 1,
        tune: bool = False,
        snapshot_every: int = 0,
        progress: bool | None = None,
    ) -> Trace:
        """Runs ``n_sweeps`` sweeps (GIL released), sampling every ``sample_every`` sweeps and
        keeping the heights every ``snapshot_every`` sweeps (0: none). ``tune`` adapts the steps
        (equilibration only); ``progress`` shows a bar (None, the default: only when stderr is a
        terminal). Ctrl-C stops cleanly: the samples so far are kept in ``self.trace``
        (``interrupted=True``) and ``KeyboardInterrupt`` is re-raised."""
        n_sweeps, sample_every = int(n_sweeps), int(sample_every)
        if n_sweeps < 0 or sample_every < 1 or snapshot_every < 0:
            raise ParameterError("need n_sweeps >= 0, sample_every >= 1, snapshot_every >= 0")
        bar = None
        if show_progress(progress):
            from tqdm.auto import tqdm

            bar = tqdm(total=n_sweeps, desc="vertex gas", unit="sweep", leave=False)
        # Chunks of about 0.1-1 s: Ctrl-C is polled and the bar updated between them.
        per_chunk = max(1, int(2e5 // max(self._n, 1)))
        chunk = snapshot_every if snapshot_every > 0 else per_chunk
        inner = min(chunk, per_chunk)
        parts, snaps, done, err = [], [], 0, None
        last = [0]

        def cb(k):
            if bar is not None:
                bar.update(k - last[0])
                last[0] = k

        try:
            while done < n_sweeps:
                n = min(chunk, n_sweeps - done) if snapshot_every > 0 else n_sweeps - done
                last[0] = 0
                d = self._sim.run(n, sample_every, bool(tune), inner, cb)
                parts.append(d)
                done += n
                if "error" in d:
                    err = d["error"]
                    break
                if snapshot_every > 0:
                    snaps.append(self.heights)
        finally:
            if bar is not None:
                bar.close()
        sweep, energy, mu, area, ta, ba, pairs = _merge(parts)
        self.trace = Trace(sweep, energy, mu, area, ta, ba, err is not None, snaps, pairs)
        if err is not None:
            raise err
        return self.trace
