"""The paper's route at one point, uncontrolled (docs/theory-validation.md): ε(μ) by Eq. 28 on a
μ grid, F(μ) at one pressure, its minimum and mean and the diagnostics of its verdict
(:class:`PaperRoute`, the grid's filter :func:`mu_within_range`); and the data's own
configuration energies under a potential (:class:`DataEnergy`: criterion (p2), and (iii) of
the controlled route). Units: :mod:`forcespace.theory`."""

from __future__ import annotations

import numpy as np

from .. import controlled as C
from ..cell import Cell
from ..errors import ParameterError
from ..forcebox import gamma_box
from ..freeenergy import epsilon_uniform, free_energy, mu_from_free_energy
from ..potential import ENERGY_FINITE
from ._compute import Compute
from ._compute import result as _result

__all__ = ["mu_within_range", "PaperRoute", "DataEnergy"]

#: The stage's seeds are reduced into the engines' ranges: Eq. 28's Monte Carlo (63 bits).
_SEED_EQ28 = 2**63
#: … the error draws of :func:`forcespace.freeenergy.mu_from_free_energy` (numpy: 32 bits).
_SEED_DRAWS = 2**32


def mu_within_range(mu_grid, sigma: float, potential_range: float) -> np.ndarray:
    """The μ of ``mu_grid`` whose box Γ(μ) (σ = ``sigma``, height units) is wide enough for the
    potential: its largest minimum-image cut-off at least ``potential_range`` (height units).
    Eq. 28 needs the potential's range within half the box width.

    Parameters
    ----------
    mu_grid : array_like
        Candidate μ [1], in (0, 1).
    sigma : float
        σ = Γyy of the box [height units].
    potential_range : float
        The pair potential's range [height units].

    Returns
    -------
    numpy.ndarray
        The μ that fit, in their order.
    """
    return np.array([m for m in mu_grid if Cell.from_gamma(gamma_box(m, sigma)).max_cutoff >= potential_range])


class PaperRoute(Compute):
    """The paper's route at one point, uncontrolled (docs/theory-validation.md): ε(μ) by Eq. 28
    (:func:`forcespace.freeenergy.epsilon_uniform`, ``n_mc`` uniform configurations of
    ``n_vertices`` vertices per μ), F(μ) (:func:`forcespace.freeenergy.free_energy`) at the
    pressure f_p*, and its minimum and mean (:func:`forcespace.freeenergy.mu_from_free_energy`).

    Parameters
    ----------
    n_vertices : int
        N_v of the gas (≥ 2).
    n_mc : int
        Uniform configurations per μ of Eq. 28 (≥ 1).
    seed : int
        Seed: Eq. 28's Monte Carlo uses ``seed % 2**63``, the error draws ``seed % 2**32``.
    threads : int
        Worker threads of Eq. 28 (≥ 1).
    error_draws : int
        Draws of F within ε's standard errors that give ``mu_min_err`` and ``mu_mean_err``
        (0: none, the errors are NaN).
    images : bool
        Sum every periodic image within the potential's range (a box narrower than twice the
        range is then allowed); False: the minimum image, the range within half the box width.
    """

    def __init__(
        self,
        n_vertices: int,
        *,
        n_mc: int = 1000,
        seed: int = 0,
        threads: int = 1,
        error_draws: int = 400,
        images: bool = False,
    ):
        if int(n_vertices) < 2:
            raise ParameterError(f"n_vertices must be ≥ 2, got {n_vertices}")
        if int(n_mc) < 1:
            raise ParameterError(f"n_mc must be ≥ 1, got {n_mc}")
        if int(error_draws) < 0:
            raise ParameterError(f"error_draws must be ≥ 0, got {error_draws}")
        self.n_vertices, self.n_mc, self.seed = int(n_vertices), int(n_mc), int(seed)
        self.threads, self.error_draws, self.images = int(threads), int(error_draws), bool(images)

    def compute(self, potential, mu_grid, sigma: float, pressure: float | None, *, epsilon=None) -> PaperRoute:
        """Run the route.

        Parameters
        ----------
        potential : forcespace.potential.PairPotential
            The pair potential V2 [k_BT] of height separations.
        mu_grid : array_like
            The μ grid [1] (at least 3; each box must hold the range: :func:`mu_within_range`).
        sigma : float
            σ = Γyy of the boxes Γ(μ) [height units].
        pressure : float or None
            f_p* [k_BT / height unit²]. None: ε(μ) and its diagnostics only (the pressure
            chosen later, e.g. by :func:`forcespace.freeenergy.loo_pressure_route`); F and the
            μ results are then None.
        epsilon : array_like, optional
            ε(μ) [k_BT] already estimated on ``mu_grid`` (e.g. Eq. 27's extrapolation): no
            Monte Carlo, and the Eq. 28 diagnostics (``epsilon_err``, ``energies``, ``sd_energy``,
            ``eq28_gap``, ``convergence``) are None.

        Returns
        -------
        PaperRoute
            ``self``.
        """
        mus = np.asarray(mu_grid, dtype=float)
        if mus.ndim != 1 or len(mus) < 3:
            raise ParameterError(f"mu_grid needs at least 3 values, got {mus.tolist()}")
        r = dict.fromkeys(("epsilon_err", "energies", "sd_energy", "eq28_gap", "convergence"))
        if epsilon is None:
            scan = epsilon_uniform(
                potential,
                mus,
                self.n_vertices,
                n_mc=self.n_mc,
                sigma_box=sigma,
                seed=self.seed % _SEED_EQ28,
                threads=self.threads,
                progress=False,
                keep_energies=True,
                images=self.images,
            )
            eps, u = np.asarray(scan.eps), np.asarray(scan.energies)
            r.update(
                epsilon_err=np.asarray(scan.err),
                energies=u,
                sd_energy=u.std(axis=1),
                eq28_gap=np.abs(eps - (u.min(axis=1) + np.log(u.shape[1]))),
                convergence=scan.convergence,
            )
        else:
            eps = np.asarray(epsilon, dtype=float)
            if eps.shape != mus.shape:
                raise ParameterError(f"epsilon must have one value per μ ({len(mus)}), got shape {eps.shape}")
        r.update(mu_grid=mus, epsilon=eps)
        r.update(dict.fromkeys(("free_energy", "mu_min", "mu_min_err", "mu_mean", "mu_mean_err", "at_grid_edge")))
        if pressure is None:
            self._results = r
            return self
        F = free_energy(mus, eps, self.n_vertices, float(pressure), sigma)
        if self.error_draws and r["epsilon_err"] is not None:
            fe = mu_from_free_energy(
                mus, F, F_err=r["epsilon_err"], n_draws=self.error_draws, seed=self.seed % _SEED_DRAWS
            )
        else:
            fe = mu_from_free_energy(mus, F)
        r.update(
            free_energy=F,
            mu_min=fe.mu_min,
            mu_min_err=float("nan") if fe.mu_min_err is None else fe.mu_min_err,
            mu_mean=fe.mu_mean,
            mu_mean_err=float("nan") if fe.mu_mean_err is None else fe.mu_mean_err,
            at_grid_edge=bool(np.argmin(F) in (0, len(F) - 1)),
        )
        self._results = r
        return self

    mu_grid = _result("mu_grid", "The μ grid [1].")
    epsilon = _result("epsilon", "ε(μ) [k_BT] (Eq. 28, or the values given to compute).")
    epsilon_err = _result("epsilon_err", "Standard error of ε(μ) [k_BT] (None without Monte Carlo).")
    energies = _result("energies", "U of every uniform configuration [k_BT], (len(mu_grid), n_mc) (or None).")
    sd_energy = _result("sd_energy", "s.d. of U over the uniform configurations per μ [k_BT] (or None).")
    eq28_gap = _result(
        "eq28_gap",
        "Per μ, abs(ε − (min U + ln N_MC)) [k_BT]: 0 when ε is the lowest sample alone (or None); "
        "exp(gap) configurations carry the average (criterion p3).",
    )
    convergence = _result("convergence", "(N_MC checkpoints, ε at each) of Eq. 28 (Fig. 15b; or None).")
    free_energy = _result("free_energy", "F(μ) [k_BT] on the grid (None without a pressure; so are the μ results).")
    mu_min = _result("mu_min", "μ at the minimum of F [1].")
    mu_min_err = _result("mu_min_err", "Its error from the draws [1] (NaN without).")
    mu_mean = _result("mu_mean", "⟨μ⟩ under e^{−F} [1].")
    mu_mean_err = _result("mu_mean_err", "Its error from the draws [1] (NaN without).")
    at_grid_edge = _result("at_grid_edge", "True when F is lowest at an end of the grid (criterion p1 fails).")


class DataEnergy(Compute):
    """U of each tiling's vertex configuration under a potential (every pair within its range,
    minimum image in the tiling's box: :func:`forcespace.controlled.data_energy`) and whether
    all of them are finite (below :data:`forcespace.potential.ENERGY_FINITE`: no pair inside
    the hard core).

    Parameters
    ----------
    nonbonded : bool
        Leave out the bonded pairs (faces sharing an edge), as the controlled route's gas does;
        False (the paper's route): every pair.
    """

    def __init__(self, *, nonbonded: bool = False):
        self.nonbonded = bool(nonbonded)

    def compute(self, potential, tilings) -> DataEnergy:
        """Evaluate the energies.

        Parameters
        ----------
        potential : forcespace.potential.PairPotential
            The pair potential [k_BT] of height separations.
        tilings : sequence of forcespace.tiling.Tiling
            The data's tilings (heights in their own unit).

        Returns
        -------
        DataEnergy
            ``self``.
        """
        u = C.data_energy(potential, tilings, nonbonded=self.nonbonded)
        self._results = {
            "energies": u,
            "max": float(np.max(u)) if len(u) else float("nan"),
            "finite": bool(len(u) and np.all(u < ENERGY_FINITE)),
        }
        return self

    energies = _result("energies", "U per tiling [k_BT].")
    max = _result("max", "The largest U [k_BT] (NaN without tilings).")
    finite = _result("finite", "True when there are tilings and every U is below ENERGY_FINITE.")
