"""The controlled route (:mod:`forcespace.controlled`) as compute objects: per point the
inversion and Π_obs (:class:`ControlledFit`); per study each fitted point's μ at the
leave-one-out pressure with criteria (i)–(iii) (:class:`ControlledPrediction`); and the
ideal-gas null model at the leave-one-out density (:class:`NullModel`). Units:
:mod:`forcespace.theory`."""

from __future__ import annotations

import numpy as np

from .. import controlled as C
from ..errors import ParameterError
from ._compute import Compute
from ._compute import result as _result

__all__ = ["ControlledFit", "ControlledPrediction", "NullModel"]


class ControlledFit(Compute):
    """The controlled route's per-point part (:func:`forcespace.controlled.fit_point`): the
    non-bonded structure, the wall, the inverse Monte Carlo at the data's box and N_v,
    criterion (ii)'s χ²/dof, the data's non-bonded energies and Π_obs.

    Parameters
    ----------
    n_iter : int
        Newton steps of the inversion (≥ 0).
    n_sweeps : int
        NVT production sweeps per inversion step (≥ 10).
    seed : int
        Seed of the inversion's NVT runs (≥ 0).
    progress : callable, optional
        ``progress(iteration, history_entry)`` after each NVT run (None: silent).
    images : bool
        The inversion's NVT runs and Π_obs sum every periodic image within the range
        (:func:`forcespace.controlled.fit_point`'s ``images``).
    """

    def __init__(self, *, n_iter: int = 8, n_sweeps: int = 1000, seed: int = 0, progress=None, images: bool = False):
        if int(n_iter) < 0:
            raise ParameterError(f"n_iter must be ≥ 0, got {n_iter}")
        if int(n_sweeps) < 10:
            raise ParameterError(f"n_sweeps must be ≥ 10, got {n_sweeps}")
        self.n_iter, self.n_sweeps, self.seed, self.progress = int(n_iter), int(n_sweeps), int(seed), progress
        self.images = bool(images)

    def compute(self, tilings, xi: float) -> ControlledFit:
        """Fit one point.

        Parameters
        ----------
        tilings : sequence of forcespace.tiling.Tiling
            The point's tilings (heights in ⟨|f|⟩).
        xi : float
            ξ of Eq. 20 [⟨|f|⟩]: criterion (ii) starts at 2ξ.

        Returns
        -------
        ControlledFit
            ``self``.
        """
        self._results = {
            "fit": C.fit_point(
                tilings,
                xi,
                n_iter=self.n_iter,
                n_sweeps=self.n_sweeps,
                seed=self.seed,
                progress=self.progress,
                images=self.images,
            )
        }
        return self

    @property
    def fit(self) -> dict:
        """The fit as :func:`forcespace.controlled.fit_point` returns it (JSON-able: ``wall``
        [⟨|f|⟩], ``coef`` [k_BT], ``chi2_ii`` [1], ``data_energy_nb`` [k_BT], ``pressure_obs``
        [k_BT/⟨|f|⟩²], ``mu_obs``, ``sigma_F``, ``n_vertices``, …)."""
        return self._get("fit")

    @property
    def chi2_ii(self) -> float:
        """Criterion (ii)'s χ²/dof of the polar g2 [1]."""
        return float(self.fit["chi2_ii"])

    @property
    def pressure_obs(self) -> float:
        """Π_obs [k_BT/⟨|f|⟩²]: the pressure at which the point's NPT mode sits at its μ_obs."""
        return float(self.fit["pressure_obs"]["pressure"])


class ControlledPrediction(Compute):
    """The controlled route's study-level part: each fitted point's μ at the leave-one-out
    pressure Π* (the mean of the other fits' Π_obs, :func:`forcespace.controlled.loo_means`),
    by :func:`forcespace.controlled.predict_point` (three NPT chains, criteria (i)–(iii)).

    Parameters
    ----------
    n_equil : int
        Tuning sweeps of each NPT chain (≥ 0).
    n_sweeps : int
        Production sweeps of each NPT chain (≥ 10).
    seed : int
        Point ``k`` (its key in ``fits``) uses the seed ``seed + k`` (≥ 0).
    """

    def __init__(self, *, n_equil: int = 1500, n_sweeps: int = 3000, seed: int = 0):
        if int(n_equil) < 0:
            raise ParameterError(f"n_equil must be ≥ 0, got {n_equil}")
        if int(n_sweeps) < 10:
            raise ParameterError(f"n_sweeps must be ≥ 10, got {n_sweeps}")
        self.n_equil, self.n_sweeps, self.seed = int(n_equil), int(n_sweeps), int(seed)

    def compute(self, fits: dict, mu_start: dict | None = None) -> ControlledPrediction:
        """Predict every fitted point.

        Parameters
        ----------
        fits : dict
            Point key (int) → its :attr:`ControlledFit.fit`.
        mu_start : dict, optional
            Point key → the μ [1] the chains start around (default each fit's ``mu_obs``).

        Returns
        -------
        ControlledPrediction
            ``self``.
        """
        keys = sorted(fits)
        pobs = np.array([float(fits[k]["pressure_obs"]["pressure"]) for k in keys])
        ploo = C.loo_means(pobs) if len(keys) > 1 else np.full(len(keys), np.nan)
        preds = {}
        for j, k in enumerate(keys):
            preds[k] = C.predict_point(
                fits[k],
                float(ploo[j]),
                mu_start=None if mu_start is None else mu_start[k],
                n_equil=self.n_equil,
                n_sweeps=self.n_sweeps,
                seed=self.seed + k,
            )
        self._results = {"pressure_loo": dict(zip(keys, map(float, ploo))), "predictions": preds}
        return self

    pressure_loo = _result("pressure_loo", "Point key → its leave-one-out pressure Π* [k_BT/⟨|f|⟩²] (NaN alone).")
    predictions = _result(
        "predictions",
        "Point key → :func:`forcespace.controlled.predict_point`'s result (``mu`` [1] or None, "
        "``mu_err``, ``failed``, ``criteria``, ``starts``).",
    )


class NullModel(Compute):
    """The ideal-gas null model of a study (:func:`forcespace.controlled.null_model`):
    μ = [1 + N_v/(ρ* σ_F²)]^(−1/2) with ρ* the mean ρ_v of the *other* points. No settings."""

    def compute(self, rho_v, n_vertices, sigma_f) -> NullModel:
        """Evaluate the null model, one value per point in each argument.

        Parameters
        ----------
        rho_v : array_like
            ρ_v [⟨|f|⟩⁻²].
        n_vertices : array_like
            N_v.
        sigma_f : array_like
            σ_F [⟨|f|⟩].

        Returns
        -------
        NullModel
            ``self``.
        """
        self._results = C.null_model(rho_v, n_vertices, sigma_f)
        return self

    rho_star = _result("rho_star", "Per point, ρ* [⟨|f|⟩⁻²]: the mean ρ_v of the others.")
    mu_null = _result("mu_null", "Per point, μ_null [1] at ρ*.")
    mu_null_err = _result(
        "mu_null_err", "Per point, its change when ρ* moves by a standard error [1] (NaN < 3 points)."
    )
