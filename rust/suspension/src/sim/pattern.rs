//! The pattern lifecycle of a running simulation: the pairs within the lubrication range +
//! skin and their symbolic factorization, rebuilt when the particles or the shear have moved
//! by the skin; a state's stored pattern (a checkpoint's) analysed as it is.

use super::Simulation;
use crate::error::SimError;
use crate::solver::BlockSystem;
use crate::state::{Pairs, Pattern, State};
use forcespace_cell::{CellList, Vec2};
use std::collections::HashMap;
use std::time::Instant;

impl Simulation {
    /// The current state (the checkpoint), the matrix pattern in use included.
    pub fn state(&self) -> State {
        self.st.clone()
    }

    /// Makes the pattern ready for an evaluation: a new one when the state has none, or once
    /// the particles or the shear have moved by the skin since its build; the symbolic
    /// analysis of the state's own pattern (a checkpoint's) when none is held yet.
    pub(super) fn prepare_pattern(&mut self) -> Result<(), SimError> {
        let rebuild = match &self.st.pairs {
            Pairs::Contacts(_) => true,
            Pairs::Pattern(p) => self.system.is_some() && self.moved_by_skin(p),
        };
        if rebuild {
            self.rebuild()
        } else if self.system.is_none() {
            self.analyse(Instant::now())
        } else {
            Ok(())
        }
    }

    /// Builds a new pattern (pairs within the lubrication range + skin, displacements zero)
    /// and its symbolic factorization, carrying the contact stretches over.
    fn rebuild(&mut self) -> Result<(), SimError> {
        let t0 = Instant::now();
        let cell = self.cell(self.st.strain)?;
        let list = CellList::new(&cell, self.pattern_range, &self.st.positions)?;
        let old: HashMap<(usize, usize), Vec2> = match &self.st.pairs {
            Pairs::Contacts(contacts) => {
                let mut old = HashMap::new();
                for &(i, j, xi) in contacts {
                    old.entry((i, j)).or_insert(xi);
                }
                old
            }
            Pairs::Pattern(p) => p.contacts().into_iter().map(|(i, j, xi)| ((i, j), xi)).collect(),
        };
        let r = &self.st.radii;
        let hm = 0.5 * self.params.h_max;
        let skin = self.params.skin;
        let pairs: Vec<(usize, usize)> = list
            .pairs()
            .into_iter()
            .filter(|p| p.r < (r[p.i] + r[p.j]) * (1.0 + hm) + skin)
            .map(|p| (p.i.min(p.j), p.i.max(p.j)))
            .collect();
        let stretch = pairs.iter().map(|p| old.get(p).copied()).collect();
        let disp = vec![Vec2::zeros(); self.st.positions.len()];
        self.st.pairs = Pairs::Pattern(Pattern { pairs, stretch, strain_at_build: self.st.strain, disp });
        self.analyse(t0)
    }

    /// The symbolic analysis of the state's pattern as it is (a new one, or a checkpoint's:
    /// its pairs in order), counted as a rebuild and timed from `t0`.
    fn analyse(&mut self, t0: Instant) -> Result<(), SimError> {
        let sys = BlockSystem::new(self.st.positions.len(), &self.st.pairs.built().pairs, 3)
            .map_err(|e| SimError::SymbolicAnalysis { step: self.st.step, detail: e.to_string() })?;
        self.system = Some(sys);
        self.rebuilds += 1;
        self.timings.search_symbolic += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Whether twice the largest displacement since the build of `p` plus the shear of the
    /// pattern's range since then reaches the skin.
    fn moved_by_skin(&self, p: &Pattern) -> bool {
        let dmax = p.disp.iter().map(|d| d.norm()).fold(0.0, f64::max);
        let shear = (self.st.strain - p.strain_at_build).abs() * self.pattern_range;
        2.0 * dmax + shear >= self.params.skin
    }
}
