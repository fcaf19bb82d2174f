//! A vertex configuration in its box, and its pair energy (supplement Eq. 24 without the `N_v f_p* A`
//! term: `U = Σ_{i<j} V(h_j − h_i)`, each unordered pair once, β = 1).

use crate::error::{Result, VertexGasError};
use crate::geometry::{ForceBox, wrap_unit};
use crate::neighbors::Bins;
use crate::potential::Potential;
use forcespace_cell::Vec2;
use rayon::prelude::*;

/// Vertices of the gas: the box Γ(μ) and the reduced fractional coordinates `t ∈ [0, 1)²` of each
/// vertex (`h = R t`, R the reduced basis of Γ; see [`crate::geometry`]).
#[derive(Debug, Clone)]
pub struct State {
    /// The box.
    pub bx: ForceBox,
    /// Reduced fractional coordinates of the vertices.
    pub t: Vec<Vec2>,
}

impl State {
    /// A state from scaled coordinates `s` (Eq. 25, any real values: wrapped into `[0, 1)²`).
    pub fn from_scaled(bx: ForceBox, s: &[Vec2]) -> Result<State> {
        if s.len() < 2 {
            return Err(VertexGasError::CountOutOfRange {
                name: "n_vertices",
                value: s.len(),
                allowed: "n_vertices >= 2".into(),
            });
        }
        if let Some((k, p)) = s.iter().enumerate().find(|(_, p)| !(p.x.is_finite() && p.y.is_finite())) {
            return Err(VertexGasError::NonFinite {
                name: "s",
                index: 2 * k,
                value: if p.x.is_finite() { p.y } else { p.x },
            });
        }
        let t = s.iter().map(|p| bx.t_of_s(wrap_unit(*p))).collect();
        Ok(State { bx, t })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Never true (a state has at least two vertices).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Scaled coordinates `s ∈ [0, 1)²` of every vertex.
    pub fn scaled(&self) -> Vec<Vec2> {
        self.t.iter().map(|p| self.bx.s_of_t(*p)).collect()
    }
    /// Heights `h = Γ s` of every vertex, `s ∈ [0, 1)²`.
    pub fn heights(&self) -> Vec<Vec2> {
        self.scaled().iter().map(|s| self.bx.gamma() * s).collect()
    }

    /// The same vertices (same `s`) in another box: the affine transformation of a box move.
    pub fn affine_to(&self, bx: ForceBox) -> State {
        let t = self.t.iter().map(|p| bx.t_of_s(self.bx.s_of_t(*p))).collect();
        State { bx, t }
    }
}

/// Checks that the potential's range fits the box (no pair sees two images).
pub fn check_range(bx: &ForceBox, pot: &Potential) -> Result<()> {
    if pot.range() > bx.max_range() {
        return Err(VertexGasError::RangeTooLarge { range: pot.range(), mu: bx.mu(), max: bx.max_range() });
    }
    Ok(())
}

/// The most lattice images ([`ForceBox::lattice_images`] of the range) the image sum affords:
/// every pair evaluation costs that many calls of V, so a sweep costs up to
/// `N_v² · MAX_IMAGES` of them in a box narrower than twice the range.
pub const MAX_IMAGES: usize = 1024;

/// Checks that the image sum in `bx` is affordable (at most [`MAX_IMAGES`] lattice images within
/// reach of the range); any range is accepted otherwise.
pub fn check_images(bx: &ForceBox, pot: &Potential) -> Result<()> {
    if bx.needs_images(pot.range()) {
        let n = bx.count_images(pot.range());
        if n > MAX_IMAGES {
            return Err(VertexGasError::TooManyImages {
                range: pot.range(),
                mu: bx.mu(),
                area: bx.area(),
                max: bx.max_range(),
                images: n,
                limit: MAX_IMAGES,
            });
        }
    }
    Ok(())
}

/// The total pair energy `U = Σ_{i<j} V(h_j − h_i)` with neighbour bins: each pair once (from
/// its lower index), per-vertex sums computed in parallel (rayon) and added in index order, so
/// the result does not depend on the threads.
///
/// Where the range exceeds half the smallest width of the box ([`ForceBox::needs_images`]) this
/// is the **image sum** ([`total_energy_images`]); otherwise the minimum image (unchanged).
pub fn total_energy(bx: &ForceBox, pot: &Potential, t: &[Vec2]) -> f64 {
    if pot.range() == 0.0 {
        return 0.0;
    }
    if bx.needs_images(pot.range()) {
        return total_energy_images(bx, pot, t, true);
    }
    let bins = Bins::build(bx, t, pot.range());
    let per: Vec<f64> =
        (0..t.len()).into_par_iter().with_min_len(64).map(|i| upper_energy(bx, pot, &bins, i, t)).collect();
    per.iter().sum::<f64>()
}

/// The same energy, serially (for use inside an already parallel loop).
pub fn total_energy_serial(bx: &ForceBox, pot: &Potential, t: &[Vec2]) -> f64 {
    if pot.range() == 0.0 {
        return 0.0;
    }
    if bx.needs_images(pot.range()) {
        return total_energy_images(bx, pot, t, false);
    }
    let bins = Bins::build(bx, t, pot.range());
    (0..t.len()).map(|i| upper_energy(bx, pot, &bins, i, t)).sum()
}

/// The energy of the periodic system summed over every image within the range:
/// `U = Σ_{i<j} Σ_L V(h_j − h_i + L) + (N_v/2) Σ_{L≠0} V(L)`, `L` over the lattice of Γ(μ)
/// ([`ForceBox::lattice_images`]). The second term, each vertex with its own images, does not
/// depend on the positions (it drops out of vertex moves) but does on the box's shape, so it
/// enters box moves and ε(μ); it is 0 where the range is below the shortest lattice vector.
/// Equal to the minimum image where the range fits the box (each pair has at most one image in
/// reach), but not bit for bit: [`total_energy`] uses it only where the range does not fit.
/// Per-vertex sums in index order (parallel when `parallel`), so threads do not change it.
pub fn total_energy_images(bx: &ForceBox, pot: &Potential, t: &[Vec2], parallel: bool) -> f64 {
    if pot.range() == 0.0 {
        return 0.0;
    }
    let images = bx.lattice_images(pot.range());
    let bins = Bins::build(bx, t, pot.range());
    let own = 0.5 * images[1..].iter().map(|l| pot.eval(*l)).sum::<f64>();
    let upper = |i: usize| -> f64 {
        let ti = t[i];
        let mut e = own;
        bins.for_each_near(bins.bin_of(i), |j| {
            if j > i {
                let h = bx.image(t[j] - ti);
                e += images.iter().map(|l| pot.eval(h + l)).sum::<f64>();
            }
        });
        e
    };
    if parallel {
        let per: Vec<f64> = (0..t.len()).into_par_iter().with_min_len(16).map(upper).collect();
        per.iter().sum::<f64>()
    } else {
        (0..t.len()).map(upper).sum()
    }
}

/// The reference of the image sum: all pairs `i < j` and every vertex with itself, each over
/// the images `h_j − h_i + a Γx + b Γy` for all integers `|a|, |b| ≤ n_images` (the box's own
/// columns, not the reduced basis), O(N² n²). For tests: `n_images` must be generous enough
/// that every image within the range is among them.
pub fn total_energy_brute_images(state: &State, pot: &Potential, n_images: i64) -> f64 {
    let h = state.heights();
    let g = state.bx.gamma();
    let (gx, gy): (Vec2, Vec2) = (g.column(0).into(), g.column(1).into());
    let mut e = 0.0;
    for i in 0..h.len() {
        for j in i..h.len() {
            for a in -n_images..=n_images {
                for b in -n_images..=n_images {
                    if i == j && (a, b) == (0, 0) {
                        continue;
                    }
                    let v = pot.eval(h[j] - h[i] + gx * a as f64 + gy * b as f64);
                    e += if i == j { 0.5 * v } else { v };
                }
            }
        }
    }
    e
}

/// `Σ_{j>i} V(h_j − h_i)` over the neighbours of `i`.
#[inline]
fn upper_energy(bx: &ForceBox, pot: &Potential, bins: &Bins, i: usize, t: &[Vec2]) -> f64 {
    let ti = t[i];
    let mut e = 0.0;
    bins.for_each_near(bins.bin_of(i), |j| {
        if j > i {
            e += pot.eval(bx.image(t[j] - ti));
        }
    });
    e
}

/// The reference: all pairs `i < j` with the exact minimum image of the periodic cell
/// (`forcespace_cell::Cell::minimum_image`), O(N²). For tests.
pub fn total_energy_all_pairs(state: &State, pot: &Potential) -> Result<f64> {
    let h = state.heights();
    let cell = state.bx.cell()?;
    let mut e = 0.0;
    for i in 0..h.len() {
        for j in (i + 1)..h.len() {
            e += pot.eval(cell.minimum_image(h[j] - h[i]).0);
        }
    }
    Ok(e)
}
