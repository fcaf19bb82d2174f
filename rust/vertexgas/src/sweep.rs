//! One sweep of single-vertex moves (every vertex tried once), sequential or checkerboard-parallel.
//!
//! **Checkerboard** (Anderson et al., J. Comput. Phys. 254, 27 (2013); HOOMD-blue's HPMC): the box
//! is cut along its reduced fractional coordinates into `n0 × n1` cells (both even, each at least
//! the potential's range wide, perpendicular distance), the grid shifted by a random offset each
//! sweep. The four colours (parities) are visited in random order; the cells of one colour are
//! at least one cell width (≥ range) apart, so they are updated in parallel (rayon), each with its
//! own random stream `(seed, sweep, cell)`. A trial leaving its cell is rejected, which keeps the
//! partition fixed during the sweep and detailed balance exact. Results do not depend on the
//! number of threads.
//!
//! **Sequential**: the vertices in a random order, one stream per sweep, no cell restriction.

use crate::geometry::ForceBox;
use crate::moves::{Domain, Shared, Translate, metropolis};
use crate::neighbors::Bins;
use crate::potential::Potential;
use crate::rng::{Purpose, stream};
use crate::state::State;
use forcespace_cell::Vec2;
use rand::RngExt;
use rand::seq::SliceRandom;
use rayon::prelude::*;

/// How the vertices of a sweep are visited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepMode {
    /// All vertices in a random order, serially.
    Sequential,
    /// Checkerboard cells in parallel (see the module documentation).
    Checkerboard,
}

/// Counts of one sweep.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SweepStats {
    /// Trials made.
    pub attempted: u64,
    /// Trials accepted.
    pub accepted: u64,
    /// Change of the pair energy U.
    pub delta_energy: f64,
    /// Pair evaluations of V (two per neighbour within reach of a trial: old and new).
    pub pairs: u64,
}

/// Checkerboard cells per reduced direction: the largest even number with cells ≥ `range` wide,
/// at most 64 and at least 2 (2 for the ideal gas, `range = 0`).
pub fn checkerboard_cells(bx: &ForceBox, range: f64) -> [usize; 2] {
    let w = bx.widths();
    [0, 1].map(|k| {
        let n = if range > 0.0 { (w[k] / range).floor() as usize } else { 2 };
        (n.min(64) / 2 * 2).max(2)
    })
}

/// Runs one sweep of `mv` on `state` (energy change returned in the stats).
pub fn sweep(
    state: &mut State,
    pot: &Potential,
    mv: &Translate,
    mode: SweepMode,
    lambda: f64,
    seed: u64,
    index: u64,
) -> SweepStats {
    let search = if pot.range() > 0.0 { pot.range() + 2.0 * mv.cap() } else { 0.0 };
    let bins = Bins::build(&state.bx, &state.t, search);
    let shared = Shared::new(&bins);
    let images = if state.bx.needs_images(pot.range()) { state.bx.lattice_images(pot.range()) } else { Vec::new() };
    let images = &images[..];
    let mut rng = stream(seed, index, Purpose::Sweep, 0);
    let stats = match mode {
        SweepMode::Sequential => {
            let n = state.len();
            // The same visiting order as before the slot layout: a shuffle of the vertex indices.
            let mut order: Vec<usize> = (0..n).collect();
            order.shuffle(&mut rng);
            let slots: Vec<usize> = order.iter().map(|&i| bins.slot_of(i)).collect();
            let mut dom = Domain {
                bx: &state.bx,
                pot,
                bins: &bins,
                pos: &shared,
                id: 0,
                cell_of: None,
                lambda,
                pairs: 0,
                images,
            };
            let mut m = mv.clone();
            let mut st = run_domain(&mut m, &mut dom, &slots, &mut rng);
            st.pairs = dom.pairs;
            st
        }
        SweepMode::Checkerboard => {
            let n = checkerboard_cells(&state.bx, pot.range());
            let shift = Vec2::new(rng.random::<f64>(), rng.random::<f64>());
            let cell_of = move |t: Vec2| -> u32 {
                let a = (((t.x + shift.x).fract() * n[0] as f64) as usize).min(n[0] - 1);
                let b = (((t.y + shift.y).fract() * n[1] as f64) as usize).min(n[1] - 1);
                (a * n[1] + b) as u32
            };
            let ncells = n[0] * n[1];
            // Members of each cell by vertex index (the order the streams shuffle), as slots.
            let mut members: Vec<Vec<u32>> = vec![Vec::new(); ncells];
            for (i, p) in state.t.iter().enumerate() {
                members[cell_of(*p) as usize].push(i as u32);
            }
            let mut colours = [0usize, 1, 2, 3];
            colours.shuffle(&mut rng);
            let mut total = SweepStats::default();
            for colour in colours {
                let cells: Vec<usize> =
                    (0..ncells).filter(|c| ((c / n[1]) % 2) * 2 + (c % n[1]) % 2 == colour).collect();
                let bx = &state.bx;
                let (bins_ref, shared_ref, members_ref) = (&bins, &shared, &members);
                let results: Vec<SweepStats> = cells
                    .par_iter()
                    .map(|&c| {
                        let mut crng = stream(seed, index, Purpose::Cell, c as u64);
                        let mut order: Vec<usize> = members_ref[c].iter().map(|&i| i as usize).collect();
                        order.shuffle(&mut crng);
                        let slots: Vec<usize> = order.iter().map(|&i| bins_ref.slot_of(i)).collect();
                        let mut dom = Domain {
                            bx,
                            pot,
                            bins: bins_ref,
                            pos: shared_ref,
                            id: c as u32,
                            cell_of: Some(&cell_of),
                            lambda,
                            pairs: 0,
                            images,
                        };
                        let mut m = mv.clone();
                        let mut st = run_domain(&mut m, &mut dom, &slots, &mut crng);
                        st.pairs = dom.pairs;
                        st
                    })
                    .collect();
                for st in results {
                    total.attempted += st.attempted;
                    total.accepted += st.accepted;
                    total.delta_energy += st.delta_energy;
                    total.pairs += st.pairs;
                }
            }
            total
        }
    };
    for slot in 0..shared.len() {
        state.t[bins.item(slot)] = shared.get(slot);
    }
    stats
}

fn run_domain<R: rand::Rng>(mv: &mut Translate, dom: &mut Domain<'_>, order: &[usize], rng: &mut R) -> SweepStats {
    let mut st = SweepStats::default();
    for &slot in order {
        st.attempted += 1;
        if !mv.propose(dom, slot, rng) {
            continue;
        }
        let c = mv.cost(dom);
        if metropolis(c, rng) {
            st.delta_energy += mv.apply(dom);
            st.accepted += 1;
        } else {
            mv.restore();
        }
    }
    st
}
