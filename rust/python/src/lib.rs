//! `forcespace._core`: thin pyo3 bindings of the forcespace engines. No physics here: numpy in
//! and out, errors mapped to Python exceptions once (`errors`: `ForcespaceError`,
//! `ParameterError`, `NumericalError`), the GIL released around long work. The Python-facing
//! signatures are declared for editors and type checkers in `python/forcespace/_core.pyi`.

use pyo3::prelude::*;

mod cell;
mod checkpoint;
mod errors;
mod g2;
mod packing;
mod params;
mod protocol;
mod suspension;
mod vertexgas;

/// The compiled core of forcespace.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    cell::register(m)?;
    g2::register(m)?;
    packing::register(m)?;
    params::register(m)?;
    suspension::register(m)?;
    vertexgas::register(m)?;
    Ok(())
}
