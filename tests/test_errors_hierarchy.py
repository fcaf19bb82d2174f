"""One error hierarchy, created once in the binding: ForcespaceError, ParameterError (a
ValueError) and NumericalError (a RuntimeError); every engine and module error belongs to it."""

from __future__ import annotations

import numpy as np
import pytest

import forcespace as fs
from forcespace import _core, errors
from forcespace.config import ConfigError
from forcespace.io import ResultsFileError
from forcespace.lfdem import LFDEMFormatError
from forcespace.pipeline import PipelineError


def test_the_classes_are_the_bindings_and_keep_the_builtin_bases():
    assert errors.ParameterError is _core.ParameterError is fs.ParameterError
    assert issubclass(errors.ParameterError, (errors.ForcespaceError, ValueError))
    assert issubclass(errors.NumericalError, (errors.ForcespaceError, RuntimeError))
    assert errors.ParameterError.__module__ == "forcespace.errors"
    for cls in (ConfigError, ResultsFileError, LFDEMFormatError):
        assert issubclass(cls, errors.ParameterError)
    assert issubclass(PipelineError, errors.NumericalError)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: _core.random_packing(1, 0.5, 0), "n = 1 is out of range: 2 <= n <= 1000000"),
        (lambda: _core.Cell(1.0, 0.0, 2.0, 0.0), "area"),
        (lambda: _core.pair_histogram(np.eye(2) * 10, np.zeros((3, 2)), "hexagonal", 1.0, 4), "grid must be"),
        (lambda: _core.vg_gamma_box(1.5, 15.0), "mu"),
        (
            lambda: _core.VertexGasSimulation(
                fs.PairPotential.ideal()._core,
                0.3,
                np.zeros((4, 2)),
                15.0,
                0.0,
                1.0,
                0.01,
                0.01,
                10,
                "checkerboard",
                0,
                0,
            ),
            "threads must be >= 1",
        ),
        (
            lambda: _core.Suspension(10.0, np.zeros((2, 2)), np.ones(2), 50.0, 50.0, warp=1.0),
            "unknown simulator parameter",
        ),
        (
            lambda: _core.Suspension(10.0, np.array([[5.0, 5.0], [20.0, 20.0]]), np.ones(2), 50.0, 50.0, delta=2.0),
            "delta = 2 is out of range",
        ),
    ],
)
def test_engine_errors_are_parameter_errors_naming_the_cause(call, match):
    with pytest.raises(errors.ParameterError, match=match):
        call()


def test_module_checks_raise_the_same_classes():
    with pytest.raises(errors.ParameterError, match="phi"):
        fs.simulate(phi=0.95, n=40, strain=0.01, progress=False)
    with pytest.raises(errors.ParameterError, match="grid must be"):
        fs.g2(([[0.0, 0.0], [1.0, 1.0]], np.eye(2) * 10), grid="hex")
