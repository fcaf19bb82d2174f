//! Oscillatory shear, strain- or stress-controlled: γ(t) − γ(t0) = γ0 sin ω(t − t0), imposed
//! through the rate γ̇(t) = γ0 ω cos ω(t − t0), or σ(t) = σ_a sin ω(t − t0). The clock is the
//! number of cycles ω(t − t0)/2π; every cycle is resolved by at least `steps_per_cycle` steps.
//! Shear jamming is not detected (γ̇ and σ pass through zero twice per cycle by design).
//! G′, G″ and the higher harmonics are computed from the records (`forcespace.protocols`).

use super::{Control, Drive};
use crate::error::{SimError, check_range};

/// Which quantity oscillates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wave {
    /// The strain: amplitude γ0 (1), imposed as the rate γ0 ω cos ω(t − t0).
    Strain,
    /// The stress: amplitude σ_a (σ0).
    Stress,
}

/// Oscillatory shear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Strain- or stress-controlled.
    pub wave: Wave,
    /// Amplitude γ0 (1) or σ_a (σ0), > 0.
    pub amplitude: f64,
    /// Angular frequency ω (F0/(6πη0a²)), > 0.
    pub omega: f64,
    /// Time of phase zero t0 (6πη0a²/F0).
    pub start_time: f64,
    /// Least number of steps per cycle (dt ≤ 2π/(ω · steps_per_cycle)).
    pub steps_per_cycle: f64,
}

impl Oscillation {
    /// The phase ω(t − t0).
    pub fn phase(&self, time: f64) -> f64 {
        self.omega * (time - self.start_time)
    }
}

impl Drive for Oscillation {
    fn control(&self, time: f64, _gamma: f64) -> Control {
        let ph = self.phase(time);
        match self.wave {
            Wave::Strain => Control::Rate(self.amplitude * self.omega * ph.cos()),
            Wave::Stress => Control::Stress(self.amplitude * ph.sin()),
        }
    }

    fn clock(&self, time: f64, _gamma: f64) -> f64 {
        self.phase(time) / (2.0 * std::f64::consts::PI)
    }

    fn dt_limit(&self) -> f64 {
        2.0 * std::f64::consts::PI / (self.omega * self.steps_per_cycle)
    }

    fn detects_jamming(&self) -> bool {
        false
    }

    fn validate(&self) -> Result<(), SimError> {
        check_range("amplitude", self.amplitude, self.amplitude > 0.0 && self.amplitude.is_finite(), "amplitude > 0")?;
        check_range("omega", self.omega, self.omega > 0.0 && self.omega.is_finite(), "omega > 0 (F0/(6*pi*eta0*a^2))")?;
        check_range("start_time", self.start_time, self.start_time.is_finite(), "finite")?;
        check_range(
            "steps_per_cycle",
            self.steps_per_cycle,
            self.steps_per_cycle >= 4.0 && self.steps_per_cycle.is_finite(),
            "steps_per_cycle >= 4",
        )
    }
}
