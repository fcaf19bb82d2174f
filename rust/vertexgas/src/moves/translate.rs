//! Single-vertex Gaussian displacement (supplement: variance 1e-4 per component of h).

use super::tuned;
use crate::geometry::{ForceBox, wrap_unit};
use crate::neighbors::Bins;
use crate::potential::Potential;
use forcespace_cell::Vec2;
use rand::RngExt;
use rand_distr::StandardNormal;

/// What one translate pass may read and write: the vertices of one domain (a checkerboard cell,
/// or the whole system in a sequential sweep) with private current positions, everything else
/// frozen.
pub struct Domain<'a> {
    /// The box.
    pub bx: &'a ForceBox,
    /// The potential.
    pub pot: &'a Potential,
    /// Neighbour bins built at the start of the sweep with search radius `range + 2·cap`.
    pub bins: &'a Bins,
    /// Positions (reduced coordinates) of all vertices at the start of this pass.
    pub frozen: &'a [Vec2],
    /// `domain_of[j]`: the domain of vertex j.
    pub domain_of: &'a [u32],
    /// `slot[j]`: index of j inside its domain's `local`.
    pub slot: &'a [u32],
    /// This domain's id.
    pub id: u32,
    /// Current positions of this domain's vertices (by slot).
    pub local: Vec<Vec2>,
    /// The checkerboard cell of a reduced position (`None`: no restriction).
    pub cell_of: Option<&'a (dyn Fn(Vec2) -> u32 + Sync)>,
    /// Coupling λ: trials are accepted with `e^{−λ ΔU}`.
    pub lambda: f64,
}

impl Domain<'_> {
    /// Current position of vertex `j`.
    #[inline]
    pub fn position(&self, j: usize) -> Vec2 {
        if self.domain_of[j] == self.id { self.local[self.slot[j] as usize] } else { self.frozen[j] }
    }
}

/// The Gaussian single-vertex move: `δh ~ N(0, step² I)` in height units, truncated at
/// `|δh| ≤ cap = 6·step` (symmetric, so detailed balance holds; it bounds how far a vertex moves
/// in a sweep, which the neighbour bins rely on).
#[derive(Debug, Clone)]
pub struct Translate {
    /// Standard deviation of each component of δh (supplement: 0.01, variance 1e-4).
    pub step: f64,
    /// Target acceptance of [`Translate::tune`].
    pub target: f64,
    /// The trial: vertex, new reduced position, displacement δh (height units).
    trial: Option<(usize, Vec2, Vec2)>,
    delta: f64,
}

/// Truncation of the Gaussian in units of `step`.
pub const CAP_FACTOR: f64 = 6.0;

impl Translate {
    /// A move with standard deviation `step` per component.
    pub fn new(step: f64) -> Translate {
        Translate { step, target: 0.5, trial: None, delta: 0.0 }
    }

    /// Largest displacement of one trial.
    pub fn cap(&self) -> f64 {
        CAP_FACTOR * self.step
    }

    /// Draws a trial position for vertex `i`; `false` when it is rejected outright (beyond the
    /// cap, or leaving the domain's checkerboard cell).
    pub fn propose<R: rand::Rng>(&mut self, dom: &Domain<'_>, i: usize, rng: &mut R) -> bool {
        let d = Vec2::new(rng.sample::<f64, _>(StandardNormal), rng.sample::<f64, _>(StandardNormal)) * self.step;
        self.trial = None;
        if d.norm() > self.cap() {
            return false;
        }
        let t_new = wrap_unit(dom.position(i) + dom.bx.t_of_h(d));
        if let Some(cell_of) = dom.cell_of {
            if cell_of(t_new) != dom.id {
                return false;
            }
        }
        self.trial = Some((i, t_new, d));
        true
    }

    /// `λ ΔU` of the proposed trial (ΔU summed over the neighbours of the vertex).
    ///
    /// When `range + cap ≤ max_range` (half the smallest box width) the old separation
    /// `h_old = h_j − h_i` is imaged once and the new one is `h_old − δh`: this is then the
    /// minimum image whenever it is within the range, and pairs with `|h_old| ≥ range + cap`
    /// contribute nothing before or after (triangle inequality), so they are skipped. Otherwise
    /// both separations are imaged independently.
    pub fn cost(&mut self, dom: &Domain<'_>) -> f64 {
        let (i, t_new, d) = self.trial.expect("cost() after a successful propose()");
        let t_old = dom.position(i);
        let range = dom.pot.range();
        let reach = range + d.norm();
        let mut du = 0.0;
        if range + self.cap() <= dom.bx.max_range() {
            let reach2 = reach * reach;
            dom.bins.for_each_near(dom.bins.bin_of(i), |j| {
                if j != i {
                    let h_old = dom.bx.image(dom.position(j) - t_old);
                    if h_old.norm_squared() < reach2 {
                        du += dom.pot.eval(h_old - d) - dom.pot.eval(h_old);
                    }
                }
            });
        } else {
            dom.bins.for_each_near(dom.bins.bin_of(i), |j| {
                if j != i {
                    let p = dom.position(j);
                    du += dom.pot.eval(dom.bx.image(p - t_new)) - dom.pot.eval(dom.bx.image(p - t_old));
                }
            });
        }
        self.delta = du;
        dom.lambda * du
    }

    /// Commits the trial; returns ΔU.
    pub fn apply(&mut self, dom: &mut Domain<'_>) -> f64 {
        let (i, t_new, _) = self.trial.take().expect("apply() after propose()");
        let k = dom.slot[i] as usize;
        dom.local[k] = t_new;
        self.delta
    }

    /// Forgets the trial (nothing was changed by `propose`).
    pub fn restore(&mut self) {
        self.trial = None;
    }

    /// Adapts the step towards the target acceptance (bounded factor per call), keeping it
    /// within `[1e-6, max_step]`.
    pub fn tune(&mut self, acceptance: f64, max_step: f64) {
        self.step = tuned(self.step, acceptance, self.target).clamp(1e-6, max_step.max(1e-6));
    }
}
