"""Validation of the rheology inputs: float arrays and the DST interpolation methods. The
messages name the argument and what is allowed."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError

#: DST interpolation methods (``forcespace.rheology.flow``).
METHODS = ("spline", "pchip", "linear")
_METHODS = METHODS


def _array(x, name: str, *, positive: bool = False, allow_nonfinite: bool = False) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ParameterError(f"{name} must be numeric: {e}") from None
    a = np.atleast_1d(a)
    if not allow_nonfinite and not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be finite")
    if positive and np.any(a[np.isfinite(a)] <= 0):
        raise ParameterError(f"{name} must be > 0")
    return a


def _check_method(method: str) -> None:
    if method not in _METHODS:
        raise ParameterError(f"method must be one of {_METHODS}, got {method!r}")
