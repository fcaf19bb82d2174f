//! Monte Carlo moves, designed like lumol's: each move has separate steps
//! `propose` (draw a trial), `cost` (the −ln of the Metropolis ratio, from an incremental energy
//! change), `apply` (commit), `restore` (undo what `propose` changed) and `tune` (adapt its
//! amplitude from the measured acceptance, during equilibration only). Acceptance is decided in
//! one place, [`metropolis`].

mod resize;
mod translate;

pub use resize::Resize;
pub use translate::{Domain, Shared, Translate};

use rand::RngExt;

/// Metropolis acceptance of a trial with cost `c = −ln(ratio)`: accepted when `c ≤ 0` or with
/// probability `e^{−c}`.
#[inline]
pub fn metropolis<R: rand::Rng>(cost: f64, rng: &mut R) -> bool {
    if cost <= 0.0 {
        return true;
    }
    if !cost.is_finite() {
        return false;
    }
    rng.random::<f64>() < (-cost).exp()
}

/// Multiplicative step update towards a target acceptance, bounded to a factor 1.25 per call.
pub(crate) fn tuned(step: f64, acceptance: f64, target: f64) -> f64 {
    step * (acceptance / target).clamp(0.8, 1.25)
}
