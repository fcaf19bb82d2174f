//! The one place where engine errors become Python exceptions.

use pyo3::PyErr;
use pyo3::exceptions::PyValueError;

/// Any engine error (its message names the parameter and the allowed range) as `ValueError`.
pub(crate) fn value_error<E: std::fmt::Display>(e: E) -> PyErr {
    PyValueError::new_err(e.to_string())
}
