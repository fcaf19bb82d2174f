//! Shear-jamming and stall detection, an updater run after every step of a protocol that
//! detects jamming ([`crate::protocol::Drive::detects_jamming`]).

use crate::params::Params;
use crate::protocol::Control;
use crate::sim::Outcome;
use crate::state::Carry;

/// Counts the step whose start evaluation had shear rate `gdot` and shear stress `sxy` (σ0)
/// under `control` into `carry`'s jam and stall counters; returns [`Outcome::Jammed`] or
/// [`Outcome::Stalled`] once a counter reaches `params.jam_steps`.
///
/// Along the imposed direction d: stress control jams when d·γ̇ ≤ |σ|/jam_eta (γ̇ ≈ 0 or
/// backwards) and stalls when d·γ̇ < min_shear_rate, rate control jams when the stress diverges,
/// d·σ_xy ≥ jam_eta·|γ̇|.
pub fn update(params: &Params, carry: &mut Carry, control: Control, gdot: f64, sxy: f64) -> Option<Outcome> {
    let d = control.direction();
    let (jam, stall) = match control {
        Control::Stress(s) => (d * gdot <= s.abs() / params.jam_eta, d * gdot < params.min_shear_rate),
        Control::Rate(g) => (d * sxy >= params.jam_eta * g.abs(), false),
    };
    let c = carry;
    c.jam_count = if jam { c.jam_count + 1 } else { 0 };
    c.stall_count = if stall { c.stall_count + 1 } else { 0 };
    if c.jam_count >= params.jam_steps {
        return Some(Outcome::Jammed);
    }
    if c.stall_count >= params.jam_steps {
        return Some(Outcome::Stalled);
    }
    None
}
