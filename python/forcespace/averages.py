"""Means and their errors from correlated samples: the block averages of every stage.

One place for the estimators that were spread over the simulator, the pipeline and the
rheology (they differ on purpose, each documented where it is used):

* :func:`mean_error` — mean and standard error of independent samples (``ddof = 1``), e.g. the
  means over the tilings of a point.
* :func:`block_mean` — mean and standard error over ``n_blocks`` consecutive blocks of
  (almost) equal size (``numpy.array_split``), e.g. ⟨μ⟩ of a Monte Carlo trace.
* :func:`block_ranges` — the same blocks as index arrays, for ratio estimators that need more
  than one column per block (η = σ Δt/Δγ and μ = ⟨σ_xy⟩/⟨P⟩ of ``rheology.steady_state``).
* :func:`block_average` — Flyvbjerg–Petersen: the largest standard error over block sizes
  1, 2, 4, … that leave at least ``min_blocks`` blocks (the simulator's steady-state summary).
* :func:`ratio_block_average` — the same for a ratio of sums Σa/Σb (η = σ Σdt/Σdγ,
  μ = Σσ_xy/ΣP): **the study's one estimator of a steady state** (issue 21), used by the
  simulator's summary and by ``rheology.steady_state`` alike, so that a point has one η_r and
  one error wherever it is reported.

All return Python floats; errors are NaN when too few samples are given.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["mean_error", "block_mean", "block_ranges", "block_average", "ratio_block_average", "format_pm"]


def mean_error(x) -> tuple[float, float]:
    """``(mean, standard error)`` of independent samples ``x`` (a 1D array-like, any units; both
    results in the units of ``x``); the error is NaN for fewer than 2."""
    x = np.asarray(x, dtype=float)
    return float(np.mean(x)), (float(np.std(x, ddof=1) / np.sqrt(x.size)) if x.size > 1 else float("nan"))


def block_ranges(indices, n_blocks: int) -> list[np.ndarray]:
    """``indices`` cut into ``n_blocks`` consecutive blocks of (almost) equal size."""
    return np.array_split(np.asarray(indices), int(n_blocks))


def block_mean(x, n_blocks: int = 8) -> tuple[float, float]:
    """``(mean, error)`` of the samples ``x`` (a 1D array-like in time order, any units; both
    results in the units of ``x``) from ``n_blocks`` consecutive blocks: the standard error of
    the block means. The error is NaN when there are fewer than ``2 n_blocks`` samples."""
    x = np.asarray(x, dtype=float)
    if x.size < 2 * n_blocks:
        return float(np.mean(x)), float("nan")
    b = np.array([c.mean() for c in block_ranges(x, n_blocks)])
    return float(x.mean()), float(b.std(ddof=1) / np.sqrt(n_blocks))


def _blocked_error(block_values, n: int, min_blocks: int) -> float:
    """The Flyvbjerg–Petersen error of ``n`` consecutive samples: over block sizes 1, 2, 4, …
    that leave at least ``min_blocks`` blocks, the standard error of the mean of
    ``block_values(size, n_blocks)`` (one value per block; a size whose values are not all
    finite is skipped); the largest of them (0 when none is finite)."""
    best, size = 0.0, 1
    while n // size >= min_blocks:
        nb = n // size
        v = block_values(size, nb)
        if np.all(np.isfinite(v)):
            best = max(best, float(v.std(ddof=1) / math.sqrt(nb)))
        size *= 2
    return best


def block_average(x, min_blocks: int = 8) -> tuple[float, float]:
    """Mean and its standard error of the samples ``x`` (a 1D array-like in time order, any
    units; both results in the units of ``x``) by block averaging (Flyvbjerg–Petersen): the
    largest error estimate over block sizes 1, 2, 4, … that leave at least ``min_blocks``
    blocks. Non-finite samples are dropped. Returns ``(mean, error)``; the error is NaN with fewer than
    ``min_blocks`` samples."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    mean = float(x.mean())
    if x.size < min_blocks:
        return mean, float("nan")
    return mean, _blocked_error(lambda size, nb: x[: nb * size].reshape(nb, size).mean(axis=1), x.size, min_blocks)


def ratio_block_average(a, b, min_blocks: int = 8) -> tuple[float, float]:
    """``(Σa/Σb, error)`` of a ratio of sums over consecutive samples (a_i, b_i), the error by
    Flyvbjerg–Petersen blocking: for block sizes 1, 2, 4, … that leave at least ``min_blocks``
    blocks, the standard error of the mean of the blocks' ratios Σ_block a/Σ_block b; the largest
    of them. With b_i equal (rows at equal strain increments, η = σ Σdt/Σdγ) the mean of the
    block ratios is the ratio itself. Pairs with a non-finite member are dropped; the error is
    NaN with fewer than ``min_blocks`` pairs, the ratio NaN when Σb = 0."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    sb = float(b.sum())
    ratio = float(a.sum() / sb) if a.size and sb != 0 else float("nan")
    if a.size < min_blocks:
        return ratio, float("nan")

    def block_ratios(size, nb):
        ab = a[: nb * size].reshape(nb, size).sum(axis=1)
        bb = b[: nb * size].reshape(nb, size).sum(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return ab / bb

    return ratio, _blocked_error(block_ratios, a.size, min_blocks)


def format_pm(x: float, e: float) -> str:
    """``"x ± e"`` with one significant digit of the error ``e`` (two when it starts with 1) and
    the value ``x`` to the same decimal (e.g. ``1.234, 0.056`` → ``"1.23 ± 0.06"``); without a
    positive finite error the value alone, to 2 significant digits below 10 and 3 above. Units:
    those of ``x`` and ``e`` (the same)."""
    if not np.isfinite(e) or e <= 0:
        return f"{x:.2g}" if abs(x) < 10 else f"{x:.3g}"
    d = -int(np.floor(np.log10(e)))
    if f"{e:e}"[0] == "1":
        d += 1
    d = max(d, 0)
    return f"{x:.{d}f} ± {e:.{d}f}"
