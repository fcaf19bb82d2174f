//! The simulator's parameter table as data (`forcespace._core.simulator_parameters`) and the
//! keywords of `Suspension` read into a `Params`. The table is the engine's
//! (`forcespace_suspension::param_table::PARAMETERS`: name, type, default, range, units, doc,
//! kind, resume rule); this file only converts it. A new parameter is one entry there.

use forcespace_suspension::Params;
use forcespace_suspension::param_table::{self, Bound as End, Home, Limit, PARAMETERS, ParamType, Value};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::{Error, Result};

/// A parameter value as Python sees it (None for [`Value::Unset`]).
fn value_py<'py>(py: Python<'py>, v: Value<'_>) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Float(x) => x.into_pyobject(py)?.into_any(),
        Value::Int(x) => x.into_pyobject(py)?.into_any(),
        Value::Bool(x) => x.into_pyobject(py)?.to_owned().into_any(),
        Value::Text(x) => x.into_pyobject(py)?.into_any(),
        Value::Unset => py.None().into_bound(py),
    })
}

/// `{side}` (the constant end, None if there is none or it is relational), `{side}_inclusive`,
/// and for a relational end `{side}_of` (the other parameter) and `{side}_factor` (the multiple).
fn end_items(d: &Bound<'_, PyDict>, side: &str, end: Option<End>) -> PyResult<()> {
    let (value, of, factor) = match end.map(|e| e.limit) {
        Some(Limit::Value(x)) => (Some(x), None, None),
        Some(Limit::Times { factor, of }) => (None, Some(of), Some(factor)),
        None => (None, None, None),
    };
    d.set_item(side, value)?;
    d.set_item(format!("{side}_inclusive"), end.is_some_and(|e| e.inclusive))?;
    d.set_item(format!("{side}_of"), of)?;
    d.set_item(format!("{side}_factor"), factor)?;
    Ok(())
}

/// The simulator's parameters at imposed stress `stress` (σ0), in the engine table's order:
/// keyword → dict with `default` (from `Params::new(stress)`; None where the engine chooses or
/// the parameter is required), `type` and `choices`, `allowed` (the range in words, None for
/// none), `min`/`max` (constant ends, None: unbounded or relational) with
/// `min_inclusive`/`max_inclusive`, `min_of`/`max_of` and `min_factor`/`max_factor` (a
/// relational end: `factor` times parameter `of`, e.g. `min_overlap < 0.9 max_overlap`),
/// `units`, `doc`, `kind` (`physics`, `numerics`, `recording`), `resume` (`fixed`: a resumed
/// run must give the checkpoint's value; `free`) and `home` (`params`: a keyword of
/// `Suspension` read into `Params`; `simulation`: a keyword of `Suspension` beside them;
/// `stress`: its first argument; `packing`: an argument of `random_packing`).
#[pyfunction]
#[pyo3(signature = (stress = 1.0))]
pub fn simulator_parameters<'py>(py: Python<'py>, stress: f64) -> PyResult<Bound<'py, PyDict>> {
    let base = Params::new(stress);
    let out = PyDict::new(py);
    for p in PARAMETERS {
        let d = PyDict::new(py);
        d.set_item("default", value_py(py, p.default_at(&base))?)?;
        d.set_item("units", p.units)?;
        d.set_item("doc", p.doc)?;
        d.set_item("type", p.ty.name())?;
        if let ParamType::Choice(c) = p.ty {
            d.set_item("choices", PyList::new(py, c.iter())?)?;
        }
        d.set_item("allowed", p.allowed())?;
        end_items(&d, "min", p.range.and_then(|r| r.lo))?;
        end_items(&d, "max", p.range.and_then(|r| r.hi))?;
        d.set_item("kind", p.kind.name())?;
        d.set_item("resume", p.resume.name())?;
        d.set_item("home", p.home.name())?;
        out.set_item(p.name, d)?;
    }
    Ok(out)
}

/// The table's keywords of `Suspension` (the fields of `Params`), in the order they are applied.
fn keywords() -> impl Iterator<Item = (&'static param_table::Param, param_table::Setter)> {
    PARAMETERS.iter().filter_map(|p| match p.home {
        Home::Field { set, .. } => Some((p, set)),
        _ => None,
    })
}

/// `Params::new(stress)` with the given keywords applied (None or absent: the default). Unknown
/// keywords and wrong types are a `ParameterError` naming them, and so is a word that is not
/// one of a choice's (the engine's setter says so); ranges are checked by `Params::validate()`
/// when the simulation is built.
pub fn params_from(stress: f64, kwargs: Option<&Bound<'_, PyDict>>) -> Result<Params> {
    let mut p = Params::new(stress);
    let Some(kw) = kwargs else { return Ok(p) };
    for key in kw.keys() {
        let k: String = key.extract()?;
        if !keywords().any(|(r, _)| r.name == k) {
            let names: Vec<&str> = keywords().map(|(r, _)| r.name).collect();
            return Err(Error::parameter(format!("unknown simulator parameter {k:?}; allowed: {}", names.join(", "))));
        }
    }
    for (row, set) in keywords() {
        let Some(v) = kw.get_item(row.name)? else { continue };
        if v.is_none() {
            if row.ty == ParamType::OptionalFloat {
                continue;
            }
            return Err(Error::parameter(format!("{} must be a {}, got None", row.name, row.ty.name())));
        }
        let bad = || {
            Error::parameter(format!(
                "{} must be a {}, got {}",
                row.name,
                row.ty.name(),
                v.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        };
        let word: String;
        let value = match row.ty {
            ParamType::Float | ParamType::OptionalFloat => Value::Float(v.extract::<f64>().map_err(|_| bad())?),
            ParamType::Int => Value::Int(v.extract::<u64>().map_err(|_| bad())?),
            ParamType::Bool => Value::Bool(v.extract::<bool>().map_err(|_| bad())?),
            // a word that is not one of the choices: the engine's error naming them
            ParamType::Choice(_) => {
                word = v.extract().map_err(|_| bad())?;
                Value::Text(&word)
            }
        };
        set(&mut p, value)?;
    }
    Ok(p)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulator_parameters, m)?)?;
    Ok(())
}
