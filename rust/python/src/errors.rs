//! The one place where engine errors become Python exceptions (polars' `error.rs` pattern).
//!
//! Three exception classes are created once, when `forcespace._core` is imported, and exported
//! as `forcespace.errors` (and `forcespace._core`):
//!
//! ```text
//! ForcespaceError(Exception)                      every error raised by an engine
//! ├── ParameterError(ForcespaceError, ValueError) an input outside its allowed range or shape
//! └── NumericalError(ForcespaceError, RuntimeError) a computation that could not go on
//!                                                 (factorization, non-finite state, packing)
//! ```
//!
//! Every binding reports failures as an [`Error`]: engine errors convert with `?` (one `From` per
//! engine crate, classifying each variant), the binding's own argument checks use
//! [`Error::parameter`], and [`Error`] converts into `PyErr` at the boundary. No
//! `PyValueError::new_err` anywhere else in the crate.

use forcespace_analysis::AnalysisError;
use forcespace_cell::CellError;
use forcespace_suspension::SimError;
use forcespace_vertexgas::VertexGasError;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The Python module the exception classes report (`forcespace.errors.ParameterError`).
const MODULE: &str = "forcespace.errors";

static FORCESPACE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static PARAMETER_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static NUMERICAL_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn new_class<'py>(py: Python<'py>, name: &str, bases: Bound<'py, PyTuple>, doc: &str) -> PyResult<Py<PyType>> {
    let ns = PyDict::new(py);
    ns.set_item("__module__", MODULE)?;
    ns.set_item("__doc__", doc)?;
    let ty = py.get_type::<PyType>().call1((name, bases, ns))?;
    Ok(ty.cast_into::<PyType>()?.unbind())
}

fn forcespace_error(py: Python<'_>) -> &Py<PyType> {
    FORCESPACE_ERROR.get_or_init(py, || {
        let bases = PyTuple::new(py, [py.get_type::<PyException>()]).expect("a tuple of one type");
        new_class(py, "ForcespaceError", bases, "Any error raised by a forcespace engine; the message names the cause.")
            .expect("the ForcespaceError class")
    })
}

fn parameter_error(py: Python<'_>) -> &Py<PyType> {
    PARAMETER_ERROR.get_or_init(py, || {
        let bases = PyTuple::new(py, [forcespace_error(py).bind(py).clone(), py.get_type::<PyValueError>()])
            .expect("a tuple of two types");
        new_class(
            py,
            "ParameterError",
            bases,
            "An input outside its allowed range, shape or kind; the message names the parameter and the allowed values. \
             A ValueError.",
        )
        .expect("the ParameterError class")
    })
}

fn numerical_error(py: Python<'_>) -> &Py<PyType> {
    NUMERICAL_ERROR.get_or_init(py, || {
        let bases = PyTuple::new(py, [forcespace_error(py).bind(py).clone(), py.get_type::<PyRuntimeError>()])
            .expect("a tuple of two types");
        new_class(
            py,
            "NumericalError",
            bases,
            "A computation that could not go on (failed factorization, non-finite state, unreachable packing); the \
             message says where. A RuntimeError.",
        )
        .expect("the NumericalError class")
    })
}

/// Adds the three classes to the module (called once by the module initializer).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ForcespaceError", forcespace_error(py).bind(py))?;
    m.add("ParameterError", parameter_error(py).bind(py))?;
    m.add("NumericalError", numerical_error(py).bind(py))?;
    Ok(())
}

/// A failure of a binding, classified for Python.
#[derive(Debug)]
pub enum Error {
    /// An input outside its allowed range: `ParameterError` (a `ValueError`).
    Parameter(String),
    /// A computation that could not go on: `NumericalError` (a `RuntimeError`).
    Numerical(String),
    /// An exception already raised by Python code (a callback, a conversion): passed through.
    Python(PyErr),
}

/// Result alias of the bindings.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A binding's own argument check failed (the message names the argument and the allowed values).
    pub fn parameter(msg: impl Into<String>) -> Error {
        Error::Parameter(msg.into())
    }

    /// A computation failed.
    pub fn numerical(msg: impl Into<String>) -> Error {
        Error::Numerical(msg.into())
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Python(err) => err,
            Error::Parameter(msg) => Python::attach(|py| PyErr::from_type(parameter_error(py).bind(py).clone(), msg)),
            Error::Numerical(msg) => Python::attach(|py| PyErr::from_type(numerical_error(py).bind(py).clone(), msg)),
        }
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Error {
        Error::Python(e)
    }
}

impl From<CellError> for Error {
    fn from(e: CellError) -> Error {
        Error::Parameter(e.to_string())
    }
}

impl From<AnalysisError> for Error {
    fn from(e: AnalysisError) -> Error {
        match e {
            AnalysisError::Cell(_) | AnalysisError::BadParameter { .. } => Error::Parameter(e.to_string()),
        }
    }
}

impl From<VertexGasError> for Error {
    fn from(e: VertexGasError) -> Error {
        match e {
            VertexGasError::OutOfRange { .. }
            | VertexGasError::CountOutOfRange { .. }
            | VertexGasError::Shape { .. }
            | VertexGasError::NonFinite { .. }
            | VertexGasError::Asymmetric { .. }
            | VertexGasError::RangeTooLarge { .. }
            | VertexGasError::TooManyImages { .. }
            | VertexGasError::Cell(_) => Error::Parameter(e.to_string()),
        }
    }
}

impl From<SimError> for Error {
    /// Exhaustive on purpose: a new variant of the simulator's error must be classified here.
    fn from(e: SimError) -> Error {
        match e {
            SimError::OutOfRange { .. }
            | SimError::NotAChoice { .. }
            | SimError::BadLength { .. }
            | SimError::Overlap { .. }
            | SimError::Cell(_)
            | SimError::BoxTooSmall { .. } => Error::Parameter(e.to_string()),
            SimError::PackingFailed { .. }
            | SimError::SymbolicAnalysis { .. }
            | SimError::Factorization { .. }
            | SimError::NonFinite { .. }
            | SimError::Interrupted { .. } => Error::Numerical(e.to_string()),
        }
    }
}

impl From<rayon::ThreadPoolBuildError> for Error {
    fn from(e: rayon::ThreadPoolBuildError) -> Error {
        Error::Numerical(format!("could not start the worker threads: {e}"))
    }
}
