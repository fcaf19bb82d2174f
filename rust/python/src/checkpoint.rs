//! A checkpoint (`forcespace._core.Suspension.state()`) ↔ the engine's [`State`]: written as a
//! dict, and its contacts, matrix pattern and step history (`carry`) read back.

use forcespace_cell::Vec2;
use forcespace_suspension::{Carry, Pairs, Pattern, State};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::cell::{pairs_array, to_array};
use crate::errors::{Error, Result};

/// The checkpoint of state `st`: positions, radii, box, strain, time, step, k_n, the contacts
/// (`contact_pairs`, `contact_stretch`), the step history (`carry`) and, once built, the matrix
/// pattern (`pattern_pairs`, `pattern_disp`, `pattern_strain`).
pub(crate) fn state_dict<'py>(py: Python<'py>, st: &State) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("positions", to_array(&st.positions).into_pyarray(py))?;
    d.set_item("radii", Array1::from(st.radii.clone()).into_pyarray(py))?;
    d.set_item("lx", st.lx)?;
    d.set_item("ly", st.ly)?;
    d.set_item("strain", st.strain)?;
    d.set_item("time", st.time)?;
    d.set_item("step", st.step)?;
    d.set_item("kn", st.kn)?;
    let contacts = st.pairs.contacts();
    let mut cp = Array2::<i64>::zeros((contacts.len(), 2));
    let mut cs = Array2::<f64>::zeros((contacts.len(), 2));
    for (k, &(i, j, xi)) in contacts.iter().enumerate() {
        cp[[k, 0]] = i as i64;
        cp[[k, 1]] = j as i64;
        cs[[k, 0]] = xi.x;
        cs[[k, 1]] = xi.y;
    }
    d.set_item("contact_pairs", cp.into_pyarray(py))?;
    d.set_item("contact_stretch", cs.into_pyarray(py))?;
    let c = PyDict::new(py);
    let k = &st.carry;
    c.set_item("dt_next", k.dt_next)?;
    c.set_item("prev_max_slip", k.prev_max_slip)?;
    c.set_item("window_overlap", k.window_overlap)?;
    c.set_item("soften_windows", k.soften_windows)?;
    c.set_item("soften_overlap", k.soften_overlap)?;
    c.set_item("jam_count", k.jam_count)?;
    c.set_item("stall_count", k.stall_count)?;
    d.set_item("carry", c)?;
    if let Some(pat) = st.pairs.pattern() {
        d.set_item("pattern_pairs", pairs_array(&pat.pairs).into_pyarray(py))?;
        d.set_item("pattern_disp", to_array(&pat.disp).into_pyarray(py))?;
        d.set_item("pattern_strain", pat.strain_at_build)?;
    }
    Ok(d)
}

/// The contacts of a checkpoint: `contact_pairs` (m, 2), `0 <= i < j < n`, with their
/// `contact_stretch` (m, 2; a); none unless both are given.
pub(crate) fn contacts_from(
    pairs: Option<PyReadonlyArray2<'_, i64>>,
    stretch: Option<PyReadonlyArray2<'_, f64>>,
    n: usize,
) -> Result<Vec<(usize, usize, Vec2)>> {
    let mut contacts = Vec::new();
    if let (Some(cp), Some(cs)) = (pairs, stretch) {
        let cp = cp.as_array();
        let cs = cs.as_array();
        if cp.nrows() != cs.nrows() || cp.ncols() != 2 || cs.ncols() != 2 {
            return Err(Error::parameter("contact_pairs and contact_stretch must both have shape (m, 2)"));
        }
        for k in 0..cp.nrows() {
            let (i, j) = (cp[[k, 0]], cp[[k, 1]]);
            if i < 0 || j < 0 || i as usize >= n || j as usize >= n || i >= j {
                return Err(Error::parameter(format!("contact_pairs[{k}] = ({i}, {j}) must satisfy 0 <= i < j < n")));
            }
            contacts.push((i as usize, j as usize, Vec2::new(cs[[k, 0]], cs[[k, 1]])));
        }
    }
    Ok(contacts)
}

/// The pairs of a checkpoint: its matrix pattern (`pattern_pairs` (m, 2), `pattern_disp`
/// (n, 2; a) and `pattern_strain`, all three or none) with `contacts` on it, or the contacts
/// alone.
pub(crate) fn pairs_from(
    contacts: Vec<(usize, usize, Vec2)>,
    pattern_pairs: Option<PyReadonlyArray2<'_, i64>>,
    pattern_disp: Option<PyReadonlyArray2<'_, f64>>,
    pattern_strain: Option<f64>,
) -> Result<Pairs> {
    Ok(match (pattern_pairs, pattern_disp, pattern_strain) {
        (None, None, None) => Pairs::Contacts(contacts),
        (Some(pp), Some(pd), Some(ps)) => {
            let (pp, pd) = (pp.as_array(), pd.as_array());
            if pp.ncols() != 2 || pd.ncols() != 2 {
                return Err(Error::parameter("pattern_pairs and pattern_disp must have shape (m, 2) and (n, 2)"));
            }
            let mut pairs = Vec::with_capacity(pp.nrows());
            for k in 0..pp.nrows() {
                let (i, j) = (pp[[k, 0]], pp[[k, 1]]);
                if i < 0 || j < 0 {
                    return Err(Error::parameter(format!("pattern_pairs[{k}] = ({i}, {j}) must be >= 0")));
                }
                pairs.push((i as usize, j as usize));
            }
            let disp = pd.rows().into_iter().map(|r| Vec2::new(r[0], r[1])).collect();
            Pairs::Pattern(Pattern::with_contacts(pairs, &contacts, ps, disp))
        }
        _ => {
            return Err(Error::parameter(
                "pattern_pairs, pattern_disp and pattern_strain come together (a checkpoint's) or not at all",
            ));
        }
    })
}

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
