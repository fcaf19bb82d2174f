//! Shear protocols (issue 15): what is imposed at each step — a shear stress or a shear rate —
//! and how the run's progress is counted. The integrator, the solve and the stresses are shared
//! ([`crate::sim`], [`crate::eval`]); a protocol only decides the [`Control`] of each step, the
//! clock its schedule and records run on, an optional bound on the time step, and whether a
//! sustained γ̇ ≈ 0 (stress control) or a diverging stress (rate control) ends the run.
//!
//! One module per protocol: [`steady`] (imposed σ — the default — or imposed γ̇), [`reversal`]
//! (the direction flips at given strains), [`oscillation`] (strain- or stress-controlled
//! sinusoid), [`ramp`] (a staircase of stresses, each held for a given strain).
//!
//! **What "strain" means.** The Lees–Edwards cell's strain γ (`State::strain`, the records'
//! `strain`) is the signed deformation: it goes back after a reversal and oscillates under
//! oscillatory shear. Schedules, records and end conditions run on the **protocol strain**
//! Γ = ∫ d(t) γ̇ dt, the strain along the imposed direction d = sign of the imposed σ or γ̇
//! (+1 before the first reversal, −1 after it, …): Γ grows through a reversal while γ goes
//! back, and a momentary backward flow under a forward stress lowers Γ exactly as it lowers γ.
//! For a steady run d = +1 and Γ equals γ bit for bit. Oscillatory protocols run on time
//! instead: their clock is the number of cycles ω(t − t0)/2π (Γ is still accumulated and
//! recorded).

pub mod oscillation;
pub mod ramp;
pub mod reversal;
pub mod steady;

pub use oscillation::{Oscillation, Wave};
pub use ramp::Ramp;
pub use reversal::Reversal;
pub use steady::Steady;

use crate::error::SimError;

/// What is imposed during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// Imposed shear stress σ_xy (σ0, any sign): γ̇ = (σ − Σ0_xy)/Σ1_xy (spec §3).
    Stress(f64),
    /// Imposed shear rate γ̇ (F0/(6πη0a²), any sign): the stress is measured.
    Rate(f64),
}

impl Control {
    /// The imposed value (σ0 or F0/(6πη0a²)).
    pub fn value(&self) -> f64 {
        match *self {
            Control::Stress(s) => s,
            Control::Rate(g) => g,
        }
    }

    /// The imposed direction d = ±1 (+1 for a zero value).
    pub fn direction(&self) -> f64 {
        if self.value() < 0.0 { -1.0 } else { 1.0 }
    }

    /// Whether the stress is imposed.
    pub fn is_stress(&self) -> bool {
        matches!(self, Control::Stress(_))
    }
}

/// The interface every protocol implements.
pub trait Drive {
    /// What is imposed during a step that starts at time `time` (6πη0a²/F0) and protocol
    /// strain `gamma` (Γ, see the module docs).
    fn control(&self, time: f64, gamma: f64) -> Control;

    /// The protocol's clock at `(time, gamma)`: what `Simulation::advance`'s target, the record
    /// grid and the end conditions count. Γ unless the protocol runs on time.
    fn clock(&self, _time: f64, gamma: f64) -> f64 {
        gamma
    }

    /// Largest time step the protocol allows (∞: none beyond the dt rule's).
    fn dt_limit(&self) -> f64 {
        f64::INFINITY
    }

    /// Whether shear jamming (stress control: γ̇ ≤ |σ|/jam_eta; rate control: the stress above
    /// jam_eta·|γ̇|) and stalls end the run. Off where γ̇ or σ passes through zero by design.
    fn detects_jamming(&self) -> bool {
        true
    }

    /// The clock of the record after one at clock `c`, given that the regular grid
    /// (every `record_every`) would put it at `regular` (> c): a protocol may record more densely.
    fn next_record(&self, _c: f64, regular: f64) -> f64 {
        regular
    }

    /// Checks the protocol's parameters; the error names the parameter.
    fn validate(&self) -> Result<(), SimError>;
}

/// One of the protocols.
#[derive(Debug, Clone, PartialEq)]
pub enum Protocol {
    /// Steady shear at imposed σ (the default) or imposed γ̇.
    Steady(Steady),
    /// Shear reversals at given protocol strains.
    Reversal(Reversal),
    /// Oscillatory shear.
    Oscillation(Oscillation),
    /// A staircase of imposed stresses.
    Ramp(Ramp),
}

impl Protocol {
    /// The default: steady shear at imposed stress `stress` (σ0).
    pub fn stress(stress: f64) -> Protocol {
        Protocol::Steady(Steady { control: Control::Stress(stress) })
    }

    /// Steady shear at imposed rate `rate` (F0/(6πη0a²)).
    pub fn rate(rate: f64) -> Protocol {
        Protocol::Steady(Steady { control: Control::Rate(rate) })
    }

    fn inner(&self) -> &dyn Drive {
        match self {
            Protocol::Steady(p) => p,
            Protocol::Reversal(p) => p,
            Protocol::Oscillation(p) => p,
            Protocol::Ramp(p) => p,
        }
    }

    /// Whether this protocol imposes the stress (else the rate).
    pub fn imposes_stress(&self) -> bool {
        self.control(0.0, 0.0).is_stress()
    }
}

impl Drive for Protocol {
    fn control(&self, time: f64, gamma: f64) -> Control {
        self.inner().control(time, gamma)
    }
    fn clock(&self, time: f64, gamma: f64) -> f64 {
        self.inner().clock(time, gamma)
    }
    fn dt_limit(&self) -> f64 {
        self.inner().dt_limit()
    }
    fn detects_jamming(&self) -> bool {
        self.inner().detects_jamming()
    }
    fn next_record(&self, c: f64, regular: f64) -> f64 {
        self.inner().next_record(c, regular)
    }
    fn validate(&self) -> Result<(), SimError> {
        self.inner().validate()
    }
}

/// `value` finite and nonzero, else an out-of-range error naming `name`.
pub(crate) fn check_nonzero(name: &'static str, value: f64, allowed: &str) -> Result<(), SimError> {
    crate::error::check_range(name, value, value.is_finite() && value != 0.0, allowed)
}
