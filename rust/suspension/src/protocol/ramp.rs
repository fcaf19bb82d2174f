//! A stress ramp: a staircase of imposed stresses σ_1, σ_2, …, each held for `hold` of protocol
//! strain Γ from `start` — up and down gives the flow curve with its hysteresis, the way DST is
//! measured in a stress-controlled rheometer. Step k covers Γ ∈ [start + k·hold,
//! start + (k+1)·hold); after the last step the last stress stays imposed.

use super::{Control, Drive};
use crate::error::{SimError, check_range};

/// A staircase of imposed stresses.
#[derive(Debug, Clone, PartialEq)]
pub struct Ramp {
    /// The stresses of the steps (σ0, > 0), in order.
    pub stresses: Vec<f64>,
    /// Protocol strain each step is held for (> 0).
    pub hold: f64,
    /// Protocol strain Γ at which the first step starts.
    pub start: f64,
}

impl Ramp {
    /// The step running at protocol strain Γ (clamped to the first and last).
    pub fn step_at(&self, gamma: f64) -> usize {
        let k = ((gamma - self.start) / self.hold).floor();
        if k <= 0.0 { 0 } else { (k as usize).min(self.stresses.len() - 1) }
    }

    /// Protocol strain at the end of the last step.
    pub fn end(&self) -> f64 {
        self.start + self.hold * self.stresses.len() as f64
    }
}

impl Drive for Ramp {
    fn control(&self, _time: f64, gamma: f64) -> Control {
        Control::Stress(self.stresses[self.step_at(gamma)])
    }

    fn next_record(&self, c: f64, regular: f64) -> f64 {
        // Every step boundary is a record (the first row of each step).
        let b = self.start + (((c - self.start) / self.hold + 1e-9).floor() + 1.0) * self.hold;
        if b > c && b <= self.end() + 1e-12 { regular.min(b) } else { regular }
    }

    fn validate(&self) -> Result<(), SimError> {
        check_range("stresses", self.stresses.len() as f64, !self.stresses.is_empty(), "at least one stress")?;
        for &s in &self.stresses {
            check_range("stresses", s, s > 0.0 && s.is_finite(), "each stress > 0 (sigma0)")?;
        }
        check_range("hold", self.hold, self.hold > 0.0 && self.hold.is_finite(), "hold > 0 (strain)")?;
        check_range("start", self.start, self.start.is_finite(), "finite")
    }
}
