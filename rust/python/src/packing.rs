//! Binding of the engine's random packing: `forcespace._core.random_packing` and `PHI_MAX`.

use forcespace_suspension as fs;
use numpy::IntoPyArray;
use numpy::ndarray::Array1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::cell::to_array;
use crate::errors::Error;

/// Seeded random non-overlapping bidisperse packing: `(positions (n,2), radii (n,), L)`.
/// Runs without the GIL; every few sweeps it takes the GIL to deliver signals (a Ctrl-C or a
/// SIGTERM handler's exception stops it at once and is raised here) and, if `progress` is a
/// callable, calls `progress(stage, stages)` (the growth stage, 0..=stages).
#[pyfunction]
#[pyo3(signature = (n, phi, seed, margin = 5e-3, progress = None))]
fn random_packing<'py>(
    py: Python<'py>,
    n: usize,
    phi: f64,
    seed: u64,
    margin: f64,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let progress = progress.map(|p| p.unbind());
    let mut raised: Option<PyErr> = None;
    let mut last_stage = usize::MAX;
    let out = py.detach(|| {
        fs::packing::random_packing_observed(n, phi, seed, margin, &mut |stage, stages| {
            Python::attach(|py| {
                let r = py.check_signals().and_then(|()| match &progress {
                    Some(cb) if stage != last_stage => cb.call1(py, (stage, stages)).map(|_| ()),
                    _ => Ok(()),
                });
                last_stage = stage;
                match r {
                    Ok(()) => true,
                    Err(e) => {
                        raised = Some(e);
                        false
                    }
                }
            })
        })
    });
    let p = match out {
        Ok(p) => p,
        Err(e) => return Err(raised.unwrap_or_else(|| Error::from(e).into())),
    };
    let d = PyDict::new(py);
    d.set_item("positions", to_array(&p.positions).into_pyarray(py))?;
    d.set_item("radii", Array1::from(p.radii.clone()).into_pyarray(py))?;
    d.set_item("l", p.l)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(random_packing, m)?)?;
    m.add("PHI_MAX", fs::packing::PHI_MAX)?;
    Ok(())
}
