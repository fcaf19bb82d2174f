//! Steady shear: one imposed stress (the default protocol, spec §3) or one imposed shear rate
//! (LF_DEM's `-r`). Under rate control the stress is measured and shear jamming shows as a
//! diverging stress: the run ends as jammed once η_r = σ_xy/γ̇ stays above `jam_eta` for
//! `jam_steps` steps.

use super::{Control, Drive, check_nonzero};
use crate::error::SimError;

/// Steady shear at a constant [`Control`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    /// The imposed stress or rate (nonzero; its sign is the shear direction).
    pub control: Control,
}

impl Drive for Steady {
    fn control(&self, _time: f64, _gamma: f64) -> Control {
        self.control
    }

    fn validate(&self) -> Result<(), SimError> {
        match self.control {
            Control::Stress(s) => check_nonzero("stress", s, "a finite nonzero stress (sigma0)"),
            Control::Rate(g) => check_nonzero("shear_rate", g, "a finite nonzero shear rate (F0/(6*pi*eta0*a^2))"),
        }
    }
}
