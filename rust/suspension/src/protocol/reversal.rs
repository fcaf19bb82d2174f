//! Shear reversal: steady shear (imposed σ or γ̇) whose direction flips at given protocol
//! strains Γ_1 < Γ_2 < … (Γ counts along the imposed direction, so it keeps growing through a
//! reversal while the cell's strain goes back; module docs of [`crate::protocol`]). The
//! transient after each reversal — the viscosity drop and its recovery over a strain of order 1
//! (Gadala-Maria & Acrivos, J. Rheol. 24, 799 (1980)) — is recorded densely: every
//! `dense_every` of Γ for `dense_window` after each reversal.

use super::{Control, Drive, check_nonzero};
use crate::error::{SimError, check_range};

/// Reversals of a steady shear.
#[derive(Debug, Clone, PartialEq)]
pub struct Reversal {
    /// The imposed stress or rate before the first reversal (nonzero).
    pub control: Control,
    /// Protocol strains Γ of the reversals, increasing.
    pub at: Vec<f64>,
    /// Record spacing in Γ right after a reversal (> 0).
    pub dense_every: f64,
    /// Strain after each reversal recorded densely (≥ 0).
    pub dense_window: f64,
}

impl Reversal {
    /// Reversals done at protocol strain Γ (those with Γ_k ≤ Γ).
    pub fn done(&self, gamma: f64) -> usize {
        self.at.iter().take_while(|&&g| g <= gamma).count()
    }
}

impl Drive for Reversal {
    fn control(&self, _time: f64, gamma: f64) -> Control {
        let d = if self.done(gamma) % 2 == 0 { 1.0 } else { -1.0 };
        match self.control {
            Control::Stress(s) => Control::Stress(d * s),
            Control::Rate(g) => Control::Rate(d * g),
        }
    }

    fn next_record(&self, c: f64, regular: f64) -> f64 {
        let k = self.done(c);
        let mut next = regular;
        if k > 0 {
            let g0 = self.at[k - 1];
            let m = ((c - g0) / self.dense_every + 1e-9).floor() + 1.0;
            let dense = g0 + m * self.dense_every;
            if dense <= g0 + self.dense_window + 1e-12 {
                next = next.min(dense);
            }
        }
        if k < self.at.len() {
            next = next.min(self.at[k]); // the reversal itself is a record
        }
        next
    }

    fn validate(&self) -> Result<(), SimError> {
        match self.control {
            Control::Stress(s) => check_nonzero("stress", s, "a finite nonzero stress (sigma0)")?,
            Control::Rate(g) => check_nonzero("shear_rate", g, "a finite nonzero shear rate (F0/(6*pi*eta0*a^2))")?,
        }
        for w in self.at.windows(2) {
            check_range("reversal_strains", w[1], w[1] > w[0], "increasing protocol strains")?;
        }
        for &g in &self.at {
            check_range("reversal_strains", g, g.is_finite(), "finite protocol strains")?;
        }
        check_range(
            "dense_every",
            self.dense_every,
            self.dense_every > 0.0 && self.dense_every.is_finite(),
            "dense_every > 0",
        )?;
        check_range(
            "dense_window",
            self.dense_window,
            self.dense_window >= 0.0 && self.dense_window.is_finite(),
            "dense_window >= 0",
        )
    }
}
