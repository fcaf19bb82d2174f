//! The state of a running simulation: everything needed to continue a run (also the
//! checkpoint), the matrix pattern in use and the history a step reads.

use crate::error::SimError;
use forcespace_cell::Vec2;

/// The full state needed to continue a run (also the checkpoint).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Box (a).
    pub lx: f64,
    /// Box (a).
    pub ly: f64,
    /// Accumulated strain γ.
    pub strain: f64,
    /// Time (6πη0a²/F0).
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Positions in `[0, Lx) × [0, Ly)`.
    pub positions: Vec<Vec2>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Current normal stiffness.
    pub kn: f64,
    /// Contacts with their tangential stretch: `(i, j, ξ)`, `i < j`.
    pub contacts: Vec<(usize, usize, Vec2)>,
    /// What the next step depends on besides the configuration (zero for a fresh start).
    pub carry: Carry,
    /// The matrix pattern in use (None: built at the first step). A checkpoint holds it so
    /// that a resumed run keeps the uninterrupted run's pattern, and with it its sums' order.
    pub pattern: Option<Pattern>,
}

/// The matrix pattern of a running simulation: its pairs in order, the strain it was built
/// at, and each particle's non-affine displacement since (which decides the next rebuild).
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    /// Pairs `(i, j)`, `i < j`, in the order of the matrix.
    pub pairs: Vec<(usize, usize)>,
    /// Strain at the build.
    pub strain_at_build: f64,
    /// Non-affine displacement of each particle since the build (a).
    pub disp: Vec<Vec2>,
}

/// The history a step reads (part of the checkpoint, so that a resumed run takes the steps an
/// uninterrupted one takes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Carry {
    /// The dt the next implicit step is solved with and takes (0: none yet, a fresh start):
    /// the time-step rule on the last step's velocities, at most
    /// [`crate::params::IMPLICIT_DT_GROWTH`] times the last dt.
    pub dt_next: f64,
    /// Largest contact slip speed of the previous step ([`crate::params::DtRule::LfdemLagged`]).
    pub prev_max_slip: f64,
    /// Largest overlap so far in the current stiffness window.
    pub window_overlap: f64,
    /// Consecutive stiffness windows whose largest overlap stayed below `min_overlap`.
    pub soften_windows: u64,
    /// The largest overlap over those windows.
    pub soften_overlap: f64,
    /// Consecutive steps that met the jamming criterion.
    pub jam_count: u64,
    /// Consecutive steps that met the stall criterion.
    pub stall_count: u64,
}

impl State {
    /// Checks the particles: n ≥ 2, one radius per position, finite positions, positive
    /// radii, k_n > 0.
    pub(crate) fn validate_particles(&self) -> Result<(), SimError> {
        let n = self.positions.len();
        if n < 2 {
            return Err(SimError::OutOfRange { name: "n", value: n as f64, allowed: "n >= 2".into() });
        }
        if self.radii.len() != n {
            return Err(SimError::BadLength { name: "radii", got: self.radii.len(), expected: n });
        }
        for (k, p) in self.positions.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(SimError::OutOfRange {
                    name: "positions",
                    value: if p.x.is_finite() { p.y } else { p.x },
                    allowed: format!("finite (row {k})"),
                });
            }
        }
        for &a in &self.radii {
            crate::error::check_range("radii", a, a > 0.0, "radii > 0")?;
        }
        crate::error::check_range("kn", self.kn, self.kn > 0.0, "kn > 0")?;
        Ok(())
    }

    /// Checks the strain (finite) and the contacts (`i < j < n`, finite stretches).
    pub(crate) fn validate_contacts(&self) -> Result<(), SimError> {
        let n = self.positions.len();
        crate::error::check_range("strain", self.strain, self.strain.is_finite(), "finite")?;
        for &(i, j, xi) in &self.contacts {
            if !(i < j && j < n) {
                return Err(SimError::OutOfRange {
                    name: "contact_pairs",
                    value: j as f64,
                    allowed: format!("0 <= i < j < n = {n}, got ({i}, {j})"),
                });
            }
            crate::error::check_range("contact_stretch", xi.norm(), xi.x.is_finite() && xi.y.is_finite(), "finite")?;
        }
        Ok(())
    }

    /// Checks a carried matrix pattern: one displacement per particle, `i < j < n`, finite
    /// displacements and build strain.
    pub(crate) fn validate_pattern(&self) -> Result<(), SimError> {
        let n = self.positions.len();
        if let Some(pat) = &self.pattern {
            if pat.disp.len() != n {
                return Err(SimError::BadLength { name: "pattern_disp", got: pat.disp.len(), expected: n });
            }
            for &(i, j) in &pat.pairs {
                if !(i < j && j < n) {
                    return Err(SimError::OutOfRange {
                        name: "pattern_pairs",
                        value: j as f64,
                        allowed: format!("0 <= i < j < n = {n}, got ({i}, {j})"),
                    });
                }
            }
            for d in &pat.disp {
                crate::error::check_range("pattern_disp", d.norm(), d.x.is_finite() && d.y.is_finite(), "finite")?;
            }
            crate::error::check_range("pattern_strain", pat.strain_at_build, true, "finite")?;
        }
        Ok(())
    }
}
