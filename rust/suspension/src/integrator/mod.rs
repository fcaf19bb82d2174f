//! The integrators, one module each: [`euler`] (explicit Euler, and the explicit evaluation
//! and dt every explicit step starts from), [`predictor_corrector`] (Heun's predictor–corrector)
//! and [`implicit`] (backward Euler in the contact springs). Each takes one step from a
//! [`Start`] through an [`Evaluator`] (the simulation's velocity evaluations) and returns the
//! step's [`Increment`]; [`crate::sim::Simulation`] applies it to its state.

use crate::error::SimError;
use crate::eval::{Configuration, Eval};
use crate::params::{Integrator, Params};
use crate::protocol::{Control, Protocol};
use forcespace_cell::Vec2;

pub mod euler;
pub mod implicit;
pub mod predictor_corrector;

/// What an integrator evaluates through: the velocity evaluations of the running simulation
/// (on its pattern, with its matrix and solve state) and what the time-step rules read.
pub trait Evaluator {
    /// One velocity evaluation, as `r` asks for it.
    fn evaluate(&mut self, r: &Request) -> Result<Eval, SimError>;
    /// Hands a finished evaluation's allocations back for reuse.
    fn recycle(&mut self, e: Eval);
    /// The parameters.
    fn params(&self) -> &Params;
    /// The radii (a).
    fn radii(&self) -> &[f64];
    /// The shear protocol.
    fn protocol(&self) -> &Protocol;
}

/// One velocity evaluation an integrator asks for.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The configuration: positions (a), cell strain γ, tangential spring stretches (a, by
    /// pattern pair).
    pub at: Configuration<'a>,
    /// What is imposed.
    pub control: Control,
    /// Whether the solve's residual is checked.
    pub check_residual: bool,
    /// The implicit spring step (6πη0a²/F0; 0: explicit).
    pub dt_implicit: f64,
}

/// Where a step starts.
#[derive(Debug, Clone, Copy)]
pub struct Start<'a> {
    /// Positions (a).
    pub x0: &'a [Vec2],
    /// Tangential spring stretch of each pattern pair (a).
    pub stretch0: &'a [Option<Vec2>],
    /// Cell strain γ.
    pub strain: f64,
    /// Time (6πη0a²/F0).
    pub time: f64,
    /// Protocol strain Γ.
    pub protocol_strain: f64,
    /// What is imposed at the start of the step.
    pub control0: Control,
    /// Whether the start evaluation's solve residual is checked.
    pub check_residual: bool,
    /// The carried largest slip speed of the previous step ([`crate::params::DtRule::LfdemLagged`]).
    pub prev_max_slip: f64,
    /// The carried dt of the next implicit step (0: none yet).
    pub dt_next: f64,
}

impl<'a> Start<'a> {
    /// The evaluation at the start of the step under what is imposed there, its residual
    /// checked if `check_residual`, with implicit spring step `dt_implicit` (0: explicit).
    pub fn request(&self, check_residual: bool, dt_implicit: f64) -> Request<'a> {
        let at = Configuration { x: self.x0, strain: self.strain, stretch: self.stretch0 };
        Request { at, control: self.control0, check_residual, dt_implicit }
    }
}

/// What one step does to the state.
#[derive(Debug, Clone)]
pub struct Increment {
    /// Positions at the end of the step, unwrapped (a).
    pub x1: Vec<Vec2>,
    /// Strain increment dγ.
    pub dstrain: f64,
    /// Tangential spring stretches at the end of the step (a, by pattern pair).
    pub stretch1: Vec<Option<Vec2>>,
    /// The step's mean non-affine translational velocity of each particle (a per time unit).
    pub vbar: Vec<Vec2>,
}

/// A step taken: the evaluation at its start, its dt, its increment, and (implicit) the dt the
/// next step is solved with.
pub struct Stepped {
    /// The evaluation at the start of the step.
    pub e0: Eval,
    /// The dt taken (6πη0a²/F0).
    pub dt: f64,
    /// The increment.
    pub increment: Increment,
    /// The next implicit step's dt (None: explicit integrators carry none).
    pub dt_next: Option<f64>,
}

/// One step of `integrator` from `s`.
pub fn step<E: Evaluator>(integrator: Integrator, ev: &mut E, s: &Start) -> Result<Stepped, SimError> {
    match integrator {
        Integrator::Euler => euler::step(ev, s),
        Integrator::PredictorCorrector => predictor_corrector::step(ev, s),
        Integrator::Implicit => implicit::step(ev, s),
    }
}

/// Moves `x` by `(V + γ̇ y x̂) dt` (no wrapping) and returns the moved copy.
pub fn displaced(x: &[Vec2], v: &[[f64; 3]], gdot: f64, dt: f64) -> Vec<Vec2> {
    x.iter().zip(v).map(|(p, q)| Vec2::new(p.x + (q[0] + gdot * p.y) * dt, p.y + q[1] * dt)).collect()
}

/// The stretches after a step of `scale_dt` at the slip velocities of `e`: `ξ + v_s dt` for the
/// pairs in contact (zero without friction, `mu_f` = 0), None for the others.
pub fn new_stretch(e: &Eval, mu_f: f64, scale_dt: f64) -> Vec<Option<Vec2>> {
    e.pairs
        .iter()
        .map(|b| {
            if b.in_contact() && mu_f > 0.0 {
                Some(b.xi + b.slip * scale_dt)
            } else if b.in_contact() {
                Some(Vec2::zeros())
            } else {
                None
            }
        })
        .collect()
}
