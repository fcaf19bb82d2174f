"""The exceptions of forcespace: one hierarchy, created once in the compiled core.

::

    ForcespaceError(Exception)                        every error a forcespace engine raises
    ├── ParameterError(ForcespaceError, ValueError)   an input outside its allowed range, shape or kind
    │   ├── ConfigError          (forcespace.config)  a configuration that cannot run
    │   ├── ResultsFileError     (forcespace.io)      a results file that cannot be used
    │   └── LFDEMFormatError     (forcespace.lfdem)   an LF_DEM file that cannot be read
    ├── NumericalError(ForcespaceError, RuntimeError) a computation that could not go on
    │   └── PipelineError        (forcespace.pipeline) a sweep that cannot run
    │       └── NotApplicable    (forcespace.pipeline) a stage with nothing to do at a point
    └── ResultsWriteError(ForcespaceError, OSError)   (forcespace.io) a results file that could
                                                      not be written (full disk, read-only)

``ForcespaceError``, ``ParameterError`` and ``NumericalError`` are made by the Rust bindings
(``rust/python/src/errors.rs``), which raise them for every engine error; the Python modules
raise the same classes (or the subclasses above) for their own checks. Because they are also
``ValueError``/``RuntimeError``, code written against the built-in exceptions keeps working.
Every message names the parameter (or file, key, line) and the allowed values.
"""

from __future__ import annotations

from ._core import ForcespaceError, NumericalError, ParameterError

__all__ = ["ForcespaceError", "ParameterError", "NumericalError"]
