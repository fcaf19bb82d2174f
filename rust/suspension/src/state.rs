//! The state of a running simulation: everything needed to continue a run (also the
//! checkpoint) — the configuration, the contacts' spring stretches on the matrix pattern in
//! use, and the history a step reads.

use crate::error::SimError;
use forcespace_cell::Vec2;
use std::collections::HashMap;

/// The full state needed to continue a run (also the checkpoint). A running
/// [`crate::Simulation`] holds its state here and nowhere else.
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
    /// The contacts' tangential stretches, listed or on the matrix pattern in use.
    pub pairs: Pairs,
    /// What the next step depends on besides the configuration (zero for a fresh start).
    pub carry: Carry,
}

/// The pairs a state tracks: its contacts with their tangential spring stretch, and once a
/// simulation has stepped the matrix pattern they sit on.
#[derive(Debug, Clone, PartialEq)]
pub enum Pairs {
    /// No pattern yet (a fresh start, a configuration): the contacts `(i, j, ξ)`, `i < j`,
    /// with their stretch ξ (a). The first step builds the pattern and carries them over
    /// (pairs that are not close enough to be in it lose theirs).
    Contacts(Vec<(usize, usize, Vec2)>),
    /// The matrix pattern in use, the stretches on its pairs. A checkpoint holds it so that a
    /// resumed run keeps the uninterrupted run's pattern, and with it its sums' order.
    Pattern(Pattern),
}

/// The matrix pattern of a running simulation: its pairs in order, the tangential spring
/// stretch of each, the strain it was built at, and each particle's non-affine displacement
/// since (which decides the next rebuild).
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    /// Pairs `(i, j)`, `i < j`, in the order of the matrix.
    pub pairs: Vec<(usize, usize)>,
    /// Tangential spring stretch of each pair (a; None: not in contact).
    pub stretch: Vec<Option<Vec2>>,
    /// Strain at the build.
    pub strain_at_build: f64,
    /// Non-affine displacement of each particle since the build (a).
    pub disp: Vec<Vec2>,
}

impl Pattern {
    /// A stored pattern (a checkpoint's: its pairs in order, build strain and displacements)
    /// with the stretches of `contacts` (`(i, j, ξ)`, `i < j`) on its pairs; a contact on no
    /// pair of it is dropped, and of a contact listed twice the last stretch is kept.
    pub fn with_contacts(
        pairs: Vec<(usize, usize)>,
        contacts: &[(usize, usize, Vec2)],
        strain_at_build: f64,
        disp: Vec<Vec2>,
    ) -> Pattern {
        let by_pair: HashMap<(usize, usize), Vec2> = contacts.iter().map(|&(i, j, xi)| ((i, j), xi)).collect();
        let stretch = pairs.iter().map(|p| by_pair.get(p).copied()).collect();
        Pattern { pairs, stretch, strain_at_build, disp }
    }

    /// The contacts `(i, j, ξ)`: the pairs with a stretch, in the pattern's order.
    pub fn contacts(&self) -> Vec<(usize, usize, Vec2)> {
        self.pairs.iter().zip(&self.stretch).filter_map(|(&(i, j), s)| s.map(|xi| (i, j, xi))).collect()
    }
}

impl Pairs {
    /// The contacts `(i, j, ξ)` (a pattern's in its order).
    pub fn contacts(&self) -> Vec<(usize, usize, Vec2)> {
        match self {
            Pairs::Contacts(list) => list.clone(),
            Pairs::Pattern(p) => p.contacts(),
        }
    }

    /// The matrix pattern, None before the first build.
    pub fn pattern(&self) -> Option<&Pattern> {
        match self {
            Pairs::Contacts(_) => None,
            Pairs::Pattern(p) => Some(p),
        }
    }

    /// The pattern of a simulation that has built it (every evaluation does first).
    pub(crate) fn built(&self) -> &Pattern {
        self.pattern().expect("the pattern is built before an evaluation")
    }

    /// [`Pairs::built`], to change.
    pub(crate) fn built_mut(&mut self) -> &mut Pattern {
        match self {
            Pairs::Contacts(_) => panic!("the pattern is built before an evaluation"),
            Pairs::Pattern(p) => p,
        }
    }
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
        let finite = |xi: &Vec2| {
            crate::error::check_range("contact_stretch", xi.norm(), xi.x.is_finite() && xi.y.is_finite(), "finite")
        };
        match &self.pairs {
            Pairs::Contacts(list) => list.iter().try_for_each(|(i, j, xi)| {
                check_pair("contact_pairs", *i, *j, n)?;
                finite(xi)
            })?,
            Pairs::Pattern(p) => p.stretch.iter().flatten().try_for_each(finite)?,
        }
        Ok(())
    }

    /// Checks a carried matrix pattern: one stretch per pair, one displacement per particle,
    /// `i < j < n`, finite displacements and build strain.
    pub(crate) fn validate_pattern(&self) -> Result<(), SimError> {
        let n = self.positions.len();
        if let Some(pat) = self.pairs.pattern() {
            if pat.stretch.len() != pat.pairs.len() {
                return Err(SimError::BadLength {
                    name: "pattern_stretch",
                    got: pat.stretch.len(),
                    expected: pat.pairs.len(),
                });
            }
            if pat.disp.len() != n {
                return Err(SimError::BadLength { name: "pattern_disp", got: pat.disp.len(), expected: n });
            }
            for &(i, j) in &pat.pairs {
                check_pair("pattern_pairs", i, j, n)?;
            }
            for d in &pat.disp {
                crate::error::check_range("pattern_disp", d.norm(), d.x.is_finite() && d.y.is_finite(), "finite")?;
            }
            crate::error::check_range("pattern_strain", pat.strain_at_build, true, "finite")?;
        }
        Ok(())
    }
}

/// `Ok` when `0 <= i < j < n`, else the error naming `name`.
fn check_pair(name: &'static str, i: usize, j: usize, n: usize) -> Result<(), SimError> {
    if i < j && j < n {
        Ok(())
    } else {
        Err(SimError::OutOfRange { name, value: j as f64, allowed: format!("0 <= i < j < n = {n}, got ({i}, {j})") })
    }
}
