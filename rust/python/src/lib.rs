//! `forcespace._core`: thin pyo3 bindings of the forcespace engines. No physics here: numpy in
//! and out, errors mapped to Python exceptions once, the GIL released around long work.

use pyo3::prelude::*;

mod cell;
mod errors;
mod g2;
mod suspension;
mod vertexgas;

/// The compiled core of forcespace.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    cell::register(m)?;
    g2::register(m)?;
    suspension::register(m)?;
    vertexgas::register(m)?;
    Ok(())
}
