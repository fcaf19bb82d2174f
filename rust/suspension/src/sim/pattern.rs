//! The pattern lifecycle of a running simulation: the pairs within the lubrication range +
//! skin and their symbolic factorization, rebuilt when the particles or the shear have moved
//! by the skin, or adopted from a checkpoint; and the checkpoint's view of it.

use super::Simulation;
use crate::error::SimError;
use crate::solver::BlockSystem;
use crate::state::{Pattern, State};
use forcespace_cell::{CellList, Vec2};
use std::collections::HashMap;

impl Simulation {
    /// The current state (checkpoint), the matrix pattern in use included.
    pub fn state(&self) -> State {
        let mut st = self.st.clone();
        if self.system.is_some() {
            st.contacts =
                self.pattern.iter().zip(&self.stretch).filter_map(|(&(i, j), s)| s.map(|xi| (i, j, xi))).collect();
            st.pattern = Some(Pattern {
                pairs: self.pattern.clone(),
                strain_at_build: self.strain_at_build,
                disp: self.disp.clone(),
            });
        }
        st
    }

    /// Rebuilds the pattern (pairs within the lubrication range + skin) and its symbolic
    /// factorization, carrying contact stretches over; or, the first time, adopts the pattern
    /// the state came with (a checkpoint's).
    pub(super) fn rebuild(&mut self) -> Result<(), SimError> {
        if let Some(pat) = self.st.pattern.take() {
            return self.adopt(pat);
        }
        let t0 = std::time::Instant::now();
        let cell = self.cell(self.st.strain)?;
        let list = CellList::new(&cell, self.pattern_range, &self.st.positions)?;
        let mut old: HashMap<(usize, usize), Vec2> = HashMap::new();
        for (&p, s) in self.pattern.iter().zip(&self.stretch) {
            if let Some(xi) = s {
                old.insert(p, *xi);
            }
        }
        for &(i, j, xi) in &self.st.contacts {
            old.entry((i, j)).or_insert(xi);
        }
        self.st.contacts.clear();
        let r = &self.st.radii;
        let hm = 0.5 * self.params.h_max;
        let skin = self.params.skin;
        self.pattern = list
            .pairs()
            .into_iter()
            .filter(|p| p.r < (r[p.i] + r[p.j]) * (1.0 + hm) + skin)
            .map(|p| (p.i.min(p.j), p.i.max(p.j)))
            .collect();
        self.stretch = self.pattern.iter().map(|p| old.get(p).copied()).collect();
        let sys = BlockSystem::new(self.st.positions.len(), &self.pattern, 3)
            .map_err(|e| SimError::SymbolicAnalysis { step: self.st.step, detail: e.to_string() })?;
        self.system = Some(sys);
        self.disp.iter_mut().for_each(|d| *d = Vec2::zeros());
        self.strain_at_build = self.st.strain;
        self.rebuilds += 1;
        self.timings.search_symbolic += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Uses a stored pattern as it was: its pairs in order (the stretches of `st.contacts`
    /// assigned to them), its build strain and displacements.
    fn adopt(&mut self, pat: Pattern) -> Result<(), SimError> {
        let t0 = std::time::Instant::now();
        let old: HashMap<(usize, usize), Vec2> = self.st.contacts.iter().map(|&(i, j, xi)| ((i, j), xi)).collect();
        self.st.contacts.clear();
        self.stretch = pat.pairs.iter().map(|p| old.get(p).copied()).collect();
        let sys = BlockSystem::new(self.st.positions.len(), &pat.pairs, 3)
            .map_err(|e| SimError::SymbolicAnalysis { step: self.st.step, detail: e.to_string() })?;
        self.pattern = pat.pairs;
        self.system = Some(sys);
        self.disp = pat.disp;
        self.strain_at_build = pat.strain_at_build;
        self.rebuilds += 1;
        self.timings.search_symbolic += t0.elapsed().as_secs_f64();
        Ok(())
    }

    pub(super) fn needs_rebuild(&self) -> bool {
        if self.system.is_none() {
            return true;
        }
        let dmax = self.disp.iter().map(|d| d.norm()).fold(0.0, f64::max);
        let shear = (self.st.strain - self.strain_at_build).abs() * self.pattern_range;
        2.0 * dmax + shear >= self.params.skin
    }
}
