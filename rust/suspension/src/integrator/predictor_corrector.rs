//! Heun's predictor–corrector: an Euler predictor, a second evaluation at the predicted
//! configuration, and the step with the mean of the two velocities (and slip velocities).

use super::euler::explicit_start;
use super::{Evaluator, Increment, Request, Start, Stepped, displaced, new_stretch};
use crate::error::SimError;
use crate::eval::{Configuration, Eval};
use crate::protocol::Drive;
use forcespace_cell::Vec2;

/// One predictor–corrector step from `s`.
pub fn step<E: Evaluator>(ev: &mut E, s: &Start) -> Result<Stepped, SimError> {
    let (e0, dt) = explicit_start(ev, s)?;
    let mu_f = ev.params().mu_f;
    let xp = displaced(s.x0, &e0.v, e0.gdot, dt);
    let sp = new_stretch(&e0, mu_f, dt);
    let controlp = ev.protocol().control(s.time + dt, s.protocol_strain + s.control0.direction() * (e0.gdot * dt));
    let at = Configuration { x: &xp, strain: s.strain + e0.gdot * dt, stretch: &sp };
    let ep = ev.evaluate(&Request { at, control: controlp, check_residual: false, dt_implicit: 0.0 })?;
    let increment = corrected(s, &xp, &e0, &ep, mu_f, dt);
    ev.recycle(ep);
    Ok(Stepped { e0, dt, increment, dt_next: None })
}

/// The corrector: the step with the mean of the start evaluation `e0` and the predicted one
/// `ep` (at positions `xp`).
fn corrected(s: &Start, xp: &[Vec2], e0: &Eval, ep: &Eval, mu_f: f64, dt: f64) -> Increment {
    // x1 = x0 + ½(U0(x0) + Up(xp)) dt, with the affine parts at their own positions.
    let x1: Vec<Vec2> =
        s.x0.iter()
            .zip(xp)
            .zip(e0.v.iter().zip(&ep.v))
            .map(|((a, b), (q0, qp))| {
                let ux = 0.5 * ((q0[0] + e0.gdot * a.y) + (qp[0] + ep.gdot * b.y));
                let uy = 0.5 * (q0[1] + qp[1]);
                Vec2::new(a.x + ux * dt, a.y + uy * dt)
            })
            .collect();
    // Stretch: ξ_c + ½(v_s + v_s^p) dt for pairs in contact at the start or after.
    let stretch1: Vec<Option<Vec2>> = e0
        .pairs
        .iter()
        .zip(&ep.pairs)
        .map(|(a, b)| {
            let c0 = a.in_contact();
            let cp = b.in_contact();
            if mu_f == 0.0 {
                return if c0 || cp { Some(Vec2::zeros()) } else { None };
            }
            match (c0, cp) {
                (false, false) => None,
                _ => Some(if c0 { a.xi } else { Vec2::zeros() } + 0.5 * (a.slip + b.slip) * dt),
            }
        })
        .collect();
    let vbar: Vec<Vec2> = e0.v.iter().zip(&ep.v).map(|(a, b)| 0.5 * Vec2::new(a[0] + b[0], a[1] + b[1])).collect();
    let dstrain = 0.5 * (e0.gdot + ep.gdot) * dt;
    Increment { x1, dstrain, stretch1, vbar }
}
