//! The box move in μ with affine vertex motion and the isobaric acceptance rule
//! (spec force-space.md §4): the ensemble measure is `dA`, so the weight of a box in the μ
//! variable is `|dA/dμ| A^{N_v} e^{−N_v f_p* A − λ U}`.

use super::tuned;
use crate::geometry::{ForceBox, darea_dmu_abs};
use crate::potential::Potential;
use crate::state::{State, total_energy};
use rand::RngExt;

/// Uniform proposal `μ' = μ + step·u`, `u ~ U(−1, 1)`, all vertices moved affinely (their
/// scaled coordinates `s` kept). Trials with `μ' ∉ (0, 1)` (the area would be ≤ 0: `μ → 1`
/// means `A → 0`) or with a box too small for the potential's range are rejected before any
/// energy is computed (a hard wall of the ensemble at `max_range(μ) = range`). With
/// [`Resize::images`] set, boxes narrower than twice the range are allowed (the energy is the
/// image sum, [`crate::state::total_energy`]) and the wall moves to the box where the image sum
/// would need more than [`crate::state::MAX_IMAGES`] lattice images.
#[derive(Debug, Clone)]
pub struct Resize {
    /// Half-width of the uniform proposal in μ.
    pub step: f64,
    /// Target acceptance of [`Resize::tune`].
    pub target: f64,
    /// Whether boxes narrower than twice the range are allowed (image sum); `false` keeps the
    /// wall at `max_range(μ) = range`.
    pub images: bool,
    trial: Option<(State, f64)>,
}

impl Resize {
    /// A box move of half-width `step` in μ.
    pub fn new(step: f64) -> Resize {
        Resize { step, target: 0.4, images: false, trial: None }
    }

    /// Draws a trial box; `false` when rejected outright.
    pub fn propose<R: rand::Rng>(&mut self, state: &State, pot: &Potential, rng: &mut R) -> bool {
        self.trial = None;
        let mu = state.bx.mu() + self.step * (2.0 * rng.random::<f64>() - 1.0);
        if !(mu > 0.0 && mu < 1.0) {
            return false;
        }
        let Ok(bx) = ForceBox::new(mu, state.bx.sigma()) else { return false };
        if !(bx.area() > 0.0) {
            return false;
        }
        if self.images {
            if crate::state::check_images(&bx, pot).is_err() {
                return false;
            }
        } else if pot.range() > bx.max_range() {
            return false;
        }
        let new = state.affine_to(bx);
        let u = total_energy(&new.bx, pot, &new.t);
        self.trial = Some((new, u));
        true
    }

    /// The cost `λ(U' − U) + N_v f_p* (A' − A) − N_v ln(A'/A) − ln(|dA/dμ|'/|dA/dμ|)`.
    pub fn cost(&self, state: &State, energy: f64, lambda: f64, pressure: f64) -> f64 {
        let (new, u) = self.trial.as_ref().expect("cost() after a successful propose()");
        let n = state.len() as f64;
        let (a0, a1) = (state.bx.area(), new.bx.area());
        let (m0, m1) = (state.bx.mu(), new.bx.mu());
        let s = state.bx.sigma();
        lambda * (u - energy) + n * pressure * (a1 - a0)
            - n * (a1 / a0).ln()
            - (darea_dmu_abs(m1, s) / darea_dmu_abs(m0, s)).ln()
    }

    /// Commits the trial into `state`; returns the new pair energy.
    pub fn apply(&mut self, state: &mut State) -> f64 {
        let (new, u) = self.trial.take().expect("apply() after propose()");
        *state = new;
        u
    }

    /// Forgets the trial.
    pub fn restore(&mut self) {
        self.trial = None;
    }

    /// Adapts the half-width towards the target acceptance, within `[1e-6, 0.5]`.
    pub fn tune(&mut self, acceptance: f64) {
        self.step = tuned(self.step, acceptance, self.target).clamp(1e-6, 0.5);
    }
}
