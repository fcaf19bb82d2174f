"""The pipeline's theory at one point (:class:`PointTheory`): the paper's route on the configured
grid with its verdict, the spinodal diagnosis it quotes and, when asked, the controlled route's
per-point fit. Units: :mod:`forcespace.theory`."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..forcebox import box_area, paper_mu_grid
from ..freeenergy import TheoryResult
from ._compute import Compute
from ._compute import result as _result
from .controlled import ControlledFit
from .paper import DataEnergy, PaperRoute, mu_within_range

__all__ = ["PointTheory", "METHOD_AT_POINT"]


#: The theory record's ``method`` at the point stage: the controlled μ is study-level.
METHOD_AT_POINT = (
    "undefined: the controlled route is study-level (leave-one-out pressure), "
    "see docs/theory-validation.md; the paper's route below is uncontrolled"
)


class _Unreadable(Exception):
    """The point's tilings could not be read (the message says why)."""


class PointTheory(Compute):
    """The pipeline's theory at one point (docs/theory-validation.md): the paper's route on the
    configured grid, labelled uncontrolled, with its diagnostics and verdict
    (:func:`forcespace.verdict.paper_verdict`), the spinodal diagnosis it quotes and, when
    ``controlled``, the controlled route's per-point fit (:class:`ControlledFit`). ``mu_theory``
    is NaN here: the controlled μ is study-level (:class:`ControlledPrediction`).

    Parameters
    ----------
    n_vertices : int
        N_v of the Monte Carlo gas (``[montecarlo] n_vertices``).
    mu_min, mu_max : float
        The μ range [1] of the grid ``mu_grid = "config"``.
    n_mu : int
        Points of the μ grid.
    n_mc : int
        Eq. 28's uniform configurations per μ.
    mu_grid : str
        ``"paper"``: [0.15, 0.85], the box grown until every μ holds the range and N_v scaled
        with its area (:func:`forcespace.forcebox.paper_mu_grid`); ``"config"``: ``n_mu`` μ
        evenly on [mu_min, mu_max] without the μ whose box is too narrow (:func:`mu_within_range`).
    threads : int
        Worker threads of Eq. 28.
    controlled : bool
        Fit the controlled route too (minutes per point).
    imc_iter, imc_sweeps : int
        Its inversion's Newton steps and NVT sweeps per step.
    seed : int
        The point's seed: Eq. 28 and the draws (:class:`PaperRoute`), the inversion
        ``seed % 2**31``.
    images : bool
        ``[montecarlo] images``: Eq. 28 and the controlled fit sum every periodic image within
        the range, so no μ of the grid is dropped for a box narrower than twice the range
        (recorded as ``images``).
    """

    def __init__(
        self,
        n_vertices: int,
        *,
        mu_min: float,
        mu_max: float,
        n_mu: int,
        n_mc: int,
        mu_grid: str = "config",
        threads: int = 1,
        controlled: bool = False,
        imc_iter: int = 8,
        imc_sweeps: int = 1000,
        seed: int = 0,
        images: bool = False,
    ):
        if mu_grid not in ("config", "paper"):
            raise ParameterError(f"mu_grid must be 'config' or 'paper', got {mu_grid!r}")
        if not 0 < mu_min < mu_max < 1:
            raise ParameterError(f"mu_min and mu_max must satisfy 0 < mu_min < mu_max < 1, got {mu_min}, {mu_max}")
        # the range as given (the stage's message quotes it verbatim)
        self.n_vertices, self.mu_min, self.mu_max, self.n_mu = int(n_vertices), mu_min, mu_max, int(n_mu)
        self.n_mc, self.mu_grid, self.threads, self.controlled = int(n_mc), mu_grid, int(threads), bool(controlled)
        self.imc_iter, self.imc_sweeps, self.seed = int(imc_iter), int(imc_sweeps), int(seed)
        self.images = bool(images)

    @classmethod
    def from_config(cls, cfg, seed: int) -> PointTheory:
        """The settings of a :class:`forcespace.config.Config` (``cfg``: its ``[montecarlo]`` and
        ``[theory]`` tables) for the point whose seed is ``seed``."""
        mc, th = cfg.montecarlo, cfg.theory
        return cls(
            mc.n_vertices,
            mu_min=mc.mu_min,
            mu_max=mc.mu_max,
            n_mu=mc.n_mu,
            n_mc=mc.n_mc,
            mu_grid=mc.mu_grid,
            threads=mc.threads,
            controlled=th.controlled,
            imc_iter=th.imc_iter,
            imc_sweeps=th.imc_sweeps,
            seed=seed,
            images=bool(getattr(mc, "images", False)),
        )

    def compute(self, potential, tilings, npt: dict, sigma: float, *, spinodal=None, xi: float = 0.0, why=None):
        """The theory at one point.

        Parameters
        ----------
        potential : forcespace.potential.PairPotential
            The point's V2 [k_BT].
        tilings : sequence of forcespace.tiling.Tiling, or None
            The point's tilings (None: not readable, ``why`` says why).
        npt : dict
            The NPT run's summary: ``mean_mu``, ``mean_mu_err`` [1], ``pressure`` (f_p*,
            k_BT/height unit²), ``collapsing`` (optional).
        sigma : float
            σ of the NPT run's box [height units] (:func:`forcespace.pipeline.stages.box_sigma`).
        spinodal : forcespace.spinodal.Spinodal, optional
            The potential's spinodal diagnosis (None: not recorded).
        xi : float
            ξ of Eq. 20 [height units] (criterion (ii) of the controlled route starts at 2ξ).
        why : str, optional
            Why ``tilings`` is None.

        Returns
        -------
        PointTheory
            ``self``: ``summary`` (the stage's attributes), ``result`` (a
            :class:`~forcespace.freeenergy.TheoryResult`), ``controlled_fit`` (dict or None).
        """
        out = {
            "mu_npt": float(npt["mean_mu"]),
            "mu_npt_err": float(npt["mean_mu_err"]),
            "npt_collapsing": bool(npt.get("collapsing", False)),
            "mu_theory": float("nan"),
            "mu_theory_err": float("nan"),
            "method": METHOD_AT_POINT,
            "route_paper": "uncontrolled",
            "images": self.images,
        }
        try:
            if tilings is None:
                raise _Unreadable(why)
            de = DataEnergy().compute(potential, tilings)
            out["data_energy_max"], out["data_energy_finite"] = de.max, de.finite
        except (_Unreadable, ValueError) as e:
            out["data_energy_max"] = float("nan")
            out["data_energy_note"] = f"not computed: {e}"
        out["sigma_box"] = sigma0 = float(sigma)
        n_vertices = self.n_vertices
        rng_h = float(potential.range() if callable(potential.range) else potential.range)
        if self.mu_grid == "paper":
            mus, sigma = paper_mu_grid(rng_h, sigma0, self.n_mu)
            n_vertices = int(round(self.n_vertices * (sigma / sigma0) ** 2))
            out.update(mu_grid="paper", sigma_box=sigma, n_vertices_eq28=n_vertices)
        else:
            mus = np.linspace(self.mu_min, self.mu_max, self.n_mu)
            if not self.images:  # without images the range must fit within half the box width
                mus = mu_within_range(mus, sigma, rng_h)
        result = TheoryResult(summary=out)
        if len(mus) < 3:
            out["free_energy_route"] = (
                f"not computed: fewer than 3 μ in [{self.mu_min}, {self.mu_max}] "
                f"have a box wider than twice the potential range {rng_h:.3g}"
            )
        else:
            pr = PaperRoute(n_vertices, n_mc=self.n_mc, seed=self.seed, threads=self.threads, images=self.images)
            pr.compute(potential, mus, sigma, float(npt["pressure"]))
            out.update(
                {
                    "free_energy_route": "done",
                    "mu_paper": pr.mu_min,
                    "mu_paper_err": pr.mu_min_err,
                    "mu_F_at_grid_edge": pr.at_grid_edge,
                    "mu_F_min": pr.mu_min,
                    "mu_F_min_err": pr.mu_min_err,
                    "mu_F_mean": pr.mu_mean,
                    "mu_F_mean_err": pr.mu_mean_err,
                    "free_energy_estimator": f"Eq. 28, N_MC = {self.n_mc} (uncontrolled)",
                    "n_mc": int(pr.energies.shape[1]),
                    "sd_U": pr.sd_energy.tolist(),
                    "eq28_gap": pr.eq28_gap.tolist(),
                }
            )
            result = TheoryResult(
                summary=out,
                mu_grid=mus,
                epsilon=pr.epsilon,
                epsilon_err=pr.epsilon_err,
                free_energy=pr.free_energy,
                convergence=pr.convergence,
            )
        fit = self._verdicts(out, mus, n_vertices, sigma, spinodal, tilings, xi, why)
        self._results = {"summary": out, "result": result, "controlled_fit": fit}
        return self

    def _verdicts(self, out, mus, n_vertices, sigma, spinodal, tilings, xi, why):
        """The paper route's verdict, the spinodal diagnosis and the controlled fit (or None)."""
        from ..verdict import paper_verdict

        if spinodal is not None:
            out.update(rho_v_B=spinodal.rho_v_B, rho_v_B_err=spinodal.rho_v_B_err, spinodal=spinodal.reason())
        else:
            out["spinodal"] = "not recorded (potential stage of an older version)"
        areas = box_area(np.asarray(mus, dtype=float), sigma) if len(mus) else None
        pv = paper_verdict(out, np.asarray(mus), areas, n_vertices=n_vertices, spinodal=spinodal)
        out.update(paper_verdict=pv["verdict"], paper_failed=pv["failed"], paper_defined=pv["mu"] is not None)
        if not self.controlled:
            out["controlled"] = "off: [theory] controlled = false (minutes per point; docs/theory-validation.md)"
            return None
        try:
            if tilings is None:
                raise ValueError(f"the point's tilings cannot be read: {why}")
            cf = ControlledFit(
                n_iter=self.imc_iter, n_sweeps=self.imc_sweeps, seed=self.seed % 2**31, images=self.images
            )
            fit = cf.compute(tilings, xi if np.isfinite(xi) else 0.0).fit
        except (ValueError, RuntimeError) as e:  # no non-bonded pair, no finite dU/dA, …
            out["controlled"] = f"undefined: the per-point fit failed: {e}"
            return None
        out["controlled"] = (
            f"fitted: χ²/dof (ii) = {fit['chi2_ii']:.2f}, Π_obs = {fit['pressure_obs']['pressure']:.3f}; "
            "μ at the study's leave-one-out pressure (study stage)"
        )
        return fit

    summary = _result("summary", "The theory record's attributes (dict; keys in docs/pipeline.md).")
    result = _result("result", "The :class:`~forcespace.freeenergy.TheoryResult` to store.")
    controlled_fit = _result("controlled_fit", "The controlled route's fit (dict), or None (off or failed).")
