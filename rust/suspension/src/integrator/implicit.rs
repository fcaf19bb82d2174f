//! The implicit step: backward Euler in the contact springs (their stiffness times dt in the
//! matrix), the Euler increment of its velocities, and an adaptive dt carried to the next step.

use super::{Evaluator, Start, Stepped, euler};
use crate::error::SimError;
use crate::eval::Eval;
use crate::params::{IMPLICIT_DT_GROWTH, Params};
use crate::protocol::Drive;
use crate::timestep;

/// The implicit step's evaluation and dt: solved with `dt_m` = the carried `dt_next` (a fresh
/// start: the dt the explicit evaluation proposes) and taking exactly that dt, so that the
/// springs' step is backward Euler (θ = 1: the overlap of an isolated contact shrinks by
/// `1/(1 + λ dt)`, never overshoots). If the solved velocities would move something by more
/// than 2·disp_max in that dt, the solve is redone with the rule's dt (at most 3 times). The
/// next step's dt is the rule's on these velocities, at most [`IMPLICIT_DT_GROWTH`] times this
/// one. Returns the evaluation, its dt and the next dt.
pub fn evaluation<E: Evaluator>(ev: &mut E, s: &Start) -> Result<(Eval, f64, f64), SimError> {
    let limit = ev.protocol().dt_limit();
    let rule = |p: &Params, e: &Eval, radii: &[f64]| timestep::time_step(p, &e.v, radii, e.max_slip, e.gdot).min(limit);
    let mut dt_m = s.dt_next.min(limit);
    if dt_m <= 0.0 {
        let e = ev.evaluate(&s.request(false, 0.0))?;
        dt_m = rule(ev.params(), &e, ev.radii());
    }
    let mut e = ev.evaluate(&s.request(s.check_residual, dt_m))?;
    let mut dt_rule = rule(ev.params(), &e, ev.radii());
    for _ in 0..3 {
        if dt_rule >= 0.5 * dt_m {
            break;
        }
        dt_m = dt_rule;
        let redone = ev.evaluate(&s.request(s.check_residual, dt_m))?;
        let old = std::mem::replace(&mut e, redone);
        ev.recycle(old);
        dt_rule = rule(ev.params(), &e, ev.radii());
    }
    Ok((e, dt_m, dt_rule.min(IMPLICIT_DT_GROWTH * dt_m)))
}

/// One implicit step from `s`.
pub fn step<E: Evaluator>(ev: &mut E, s: &Start) -> Result<Stepped, SimError> {
    let (e0, dt, dt_next) = evaluation(ev, s)?;
    let increment = euler::increment(s, &e0, ev.params().mu_f, dt);
    Ok(Stepped { e0, dt, increment, dt_next: Some(dt_next) })
}
