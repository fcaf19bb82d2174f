//! The shear protocol of `forcespace._core.Suspension`: the engine's `Protocol` from the dict
//! `forcespace.protocols` builds.

use forcespace_suspension::protocol::{Oscillation, Ramp, Reversal, Steady, Wave};
use forcespace_suspension::{Control, Protocol};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{Error, Result};

/// The words of a protocol dict's `kind`.
const PROTOCOL_KINDS: &[&str] = &["stress", "rate", "reversal", "oscillation", "ramp"];

fn item<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, kind: &str, key: &str) -> Result<T> {
    let v = d.get_item(key)?.ok_or_else(|| Error::parameter(format!("protocol {kind:?} needs {key:?}")))?;
    v.extract::<T>().map_err(|_| {
        Error::parameter(format!(
            "protocol {kind:?}: {key} has the wrong type ({})",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })
}

fn word<'a>(d: &Bound<'_, PyDict>, kind: &str, key: &str, choices: &[&'a str]) -> Result<&'a str> {
    let t: String = item(d, kind, key)?;
    choices.iter().find(|c| **c == t).copied().ok_or_else(|| {
        Error::parameter(format!("protocol {kind:?}: {key} must be one of {}, got {t:?}", choices.join(", ")))
    })
}

/// The engine's protocol from the dict `forcespace.protocols` builds (`kind` and the fields
/// of the protocol's struct: rust/suspension/src/protocol/). Unknown keys are refused.
pub(crate) fn protocol_from(d: &Bound<'_, PyDict>) -> Result<Protocol> {
    let kind = word(d, "protocol", "kind", PROTOCOL_KINDS)?;
    let allowed: &[&str] = match kind {
        "stress" => &["kind", "stress"],
        "rate" => &["kind", "shear_rate"],
        "reversal" => &["kind", "control", "value", "at", "dense_every", "dense_window"],
        "oscillation" => &["kind", "wave", "amplitude", "omega", "start_time", "steps_per_cycle"],
        _ => &["kind", "stresses", "hold", "start"],
    };
    for key in d.keys() {
        let k: String = key.extract()?;
        if !allowed.contains(&k.as_str()) {
            return Err(Error::parameter(format!(
                "protocol {kind:?}: unknown key {k:?}; allowed: {}",
                allowed.join(", ")
            )));
        }
    }
    Ok(match kind {
        "stress" => Protocol::Steady(Steady { control: Control::Stress(item(d, kind, "stress")?) }),
        "rate" => Protocol::Steady(Steady { control: Control::Rate(item(d, kind, "shear_rate")?) }),
        "reversal" => {
            let value: f64 = item(d, kind, "value")?;
            let control = match word(d, kind, "control", &["stress", "rate"])? {
                "stress" => Control::Stress(value),
                _ => Control::Rate(value),
            };
            Protocol::Reversal(Reversal {
                control,
                at: item(d, kind, "at")?,
                dense_every: item(d, kind, "dense_every")?,
                dense_window: item(d, kind, "dense_window")?,
            })
        }
        "oscillation" => Protocol::Oscillation(Oscillation {
            wave: match word(d, kind, "wave", &["strain", "stress"])? {
                "strain" => Wave::Strain,
                _ => Wave::Stress,
            },
            amplitude: item(d, kind, "amplitude")?,
            omega: item(d, kind, "omega")?,
            start_time: item(d, kind, "start_time")?,
            steps_per_cycle: item(d, kind, "steps_per_cycle")?,
        }),
        _ => Protocol::Ramp(Ramp {
            stresses: item(d, kind, "stresses")?,
            hold: item(d, kind, "hold")?,
            start: item(d, kind, "start")?,
        }),
    })
}
