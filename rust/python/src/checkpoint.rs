//! The checkpoint's step history read back into `forcespace._core.Suspension` (its `carry`).

use forcespace_suspension::Carry;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{Error, Result};

/// The step history of a checkpoint (`state()["carry"]`): every key of [`Carry`], each
/// optional (absent: zero, a fresh start's); unknown keys are an error.
pub(crate) fn carry_from(d: &Bound<'_, PyDict>) -> Result<Carry> {
    let mut c = Carry::default();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| Error::parameter("carry keys must be strings"))?;
        let f = || -> Result<f64> {
            let x: f64 = v.extract().map_err(|_| Error::parameter(format!("carry[{key:?}] must be a number")))?;
            if !(x.is_finite() && x >= 0.0) {
                return Err(Error::parameter(format!("carry[{key:?}] = {x} must be finite and >= 0")));
            }
            Ok(x)
        };
        let u = || -> Result<u64> {
            v.extract().map_err(|_| Error::parameter(format!("carry[{key:?}] must be an integer >= 0")))
        };
        match key.as_str() {
            "dt_next" => c.dt_next = f()?,
            "prev_max_slip" => c.prev_max_slip = f()?,
            "window_overlap" => c.window_overlap = f()?,
            "soften_windows" => c.soften_windows = u()?,
            "soften_overlap" => c.soften_overlap = f()?,
            "jam_count" => c.jam_count = u()?,
            "stall_count" => c.stall_count = u()?,
            _ => {
                return Err(Error::parameter(format!(
                    "carry: unknown key {key:?} (dt_next, prev_max_slip, window_overlap, soften_windows, \
                     soften_overlap, jam_count, stall_count)"
                )));
            }
        }
    }
    Ok(c)
}
