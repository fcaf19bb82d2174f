//! Explicit Euler: the velocities of the start evaluation move the particles and stretch the
//! springs for one dt of the time-step rule.

use super::{Evaluator, Increment, Start, Stepped, displaced, new_stretch};
use crate::error::SimError;
use crate::eval::Eval;
use crate::params::DtRule;
use crate::protocol::Drive;
use crate::timestep;
use forcespace_cell::Vec2;

/// The explicit evaluation at the start of a step and the dt of the time-step rule on it
/// (the previous step's slip speed under [`DtRule::LfdemLagged`]), at most the protocol's limit.
pub fn explicit_start<E: Evaluator>(ev: &mut E, s: &Start) -> Result<(Eval, f64), SimError> {
    let e0 = ev.evaluate(&s.request(s.check_residual, 0.0))?;
    let slip_for_dt = if ev.params().dt_rule == DtRule::LfdemLagged { s.prev_max_slip } else { e0.max_slip };
    let dt = timestep::time_step(ev.params(), &e0.v, ev.radii(), slip_for_dt, e0.gdot).min(ev.protocol().dt_limit());
    Ok((e0, dt))
}

/// The Euler increment of evaluation `e0` over `dt` (friction coefficient `mu_f`).
pub fn increment(s: &Start, e0: &Eval, mu_f: f64, dt: f64) -> Increment {
    let x1 = displaced(s.x0, &e0.v, e0.gdot, dt);
    let stretch1 = new_stretch(e0, mu_f, dt);
    let vbar: Vec<Vec2> = e0.v.iter().map(|q| Vec2::new(q[0], q[1])).collect();
    Increment { x1, dstrain: e0.gdot * dt, stretch1, vbar }
}

/// One explicit Euler step from `s`.
pub fn step<E: Evaluator>(ev: &mut E, s: &Start) -> Result<Stepped, SimError> {
    let (e0, dt) = explicit_start(ev, s)?;
    let increment = increment(s, &e0, ev.params().mu_f, dt);
    Ok(Stepped { e0, dt, increment, dt_next: None })
}
