//! Cell lists: all pairs within a cut-off, neighbours of a point, incremental updates.

use crate::cell::{Cell, Vec2};
use crate::error::CellError;

/// One pair within the cut-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// First index (`i < j` in [`CellList::pairs`]).
    pub i: usize,
    /// Second index.
    pub j: usize,
    /// Minimum image of `x_j − x_i` (points from i to j), caller's length unit.
    pub d: Vec2,
    /// `|d|`.
    pub r: f64,
    /// Image offset in the user basis: `d = x_j − x_i + n_a a + n_b b`. For the Lees–Edwards
    /// cell, `n_b` is the number of times the pair vector crosses the sheared boundary, and the
    /// velocity of j's image is `U_j + n_b γ̇ Ly x̂`.
    pub offset: [i32; 2],
}

/// A cell list over the reduced basis of a [`Cell`], with bins at least `cutoff/k` wide in both
/// perpendicular directions and a `(2k+1)²` stencil (k = 1, 2 or 3, whichever costs least).
/// Valid for `0 < cutoff ≤ cell.max_cutoff()`: then every pair within
/// the cut-off has exactly one image within it, found by rounding reduced fractional
/// coordinates.
#[derive(Debug, Clone)]
pub struct CellList {
    cell: Cell,
    cutoff: f64,
    nbins: [usize; 2],
    bins: Vec<Vec<usize>>,
    bin_of: Vec<usize>,
    points: Vec<Vec2>,
    /// Neighbour bins of each bin (itself included), deduplicated when a dimension has < 3 bins.
    stencil: Vec<Vec<usize>>,
}

impl CellList {
    /// Bins `points` (Cartesian, any image) for pair searches within `cutoff`.
    pub fn new(cell: &Cell, cutoff: f64, points: &[Vec2]) -> Result<CellList, CellError> {
        if !cutoff.is_finite() {
            return Err(CellError::NonFinite { name: "cutoff", value: cutoff });
        }
        if !(cutoff > 0.0) {
            return Err(CellError::NotPositive { name: "cutoff", value: cutoff });
        }
        let max = cell.max_cutoff();
        if cutoff > max * (1.0 + 1e-12) {
            return Err(CellError::CutoffTooLarge { cutoff, max });
        }
        for p in points {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(CellError::NonFinite { name: "points", value: if p.x.is_finite() { p.y } else { p.x } });
            }
        }
        let w = cell.widths();
        // Bins at least cutoff/k wide, searched over a (2k+1)² stencil: k > 1 shrinks the area
        // scanned when the cut-off is a sizeable fraction of the cell (the force box). Pick the k
        // with the smallest scanned fraction; cap the bin count so tiny cut-offs stay cheap.
        let cap = (4 * points.len()).max(16);
        let mut best: Option<(f64, usize, [usize; 2])> = None;
        for k in 1..=3usize {
            let mut na = ((w[0] * k as f64 / cutoff).floor() as usize).max(1);
            let mut nb = ((w[1] * k as f64 / cutoff).floor() as usize).max(1);
            while na * nb > cap {
                if na >= nb { na = (na / 2).max(1) } else { nb = (nb / 2).max(1) }
            }
            let span = |n: usize| ((2 * k + 1).min(n)) as f64 / n as f64;
            // Cost per point: candidate points scanned + a per-bin overhead of ~2 candidates.
            let visited = ((2 * k + 1).min(na) * (2 * k + 1).min(nb)) as f64;
            let scanned = span(na) * span(nb) * points.len() as f64 + 2.0 * visited;
            if best.is_none_or(|b| scanned < b.0) {
                best = Some((scanned, k, [na, nb]));
            }
        }
        let (_, reach, nbins) = best.expect("k = 1 always evaluated");
        let (na, nb) = (nbins[0], nbins[1]);
        let mut stencil = Vec::with_capacity(na * nb);
        let kr = reach as i64;
        for ia in 0..na {
            for ib in 0..nb {
                let mut s = Vec::with_capacity((2 * reach + 1).pow(2));
                for da in -kr..=kr {
                    for db in -kr..=kr {
                        let ja = (ia as i64 + da).rem_euclid(na as i64) as usize;
                        let jb = (ib as i64 + db).rem_euclid(nb as i64) as usize;
                        let k = ja * nb + jb;
                        if !s.contains(&k) {
                            s.push(k);
                        }
                    }
                }
                s.sort_unstable();
                stencil.push(s);
            }
        }
        let mut list = CellList {
            cell: cell.clone(),
            cutoff,
            nbins,
            bins: vec![Vec::new(); na * nb],
            bin_of: Vec::with_capacity(points.len()),
            points: points.to_vec(),
            stencil,
        };
        for (i, p) in points.iter().enumerate() {
            let k = list.bin_index(*p);
            list.bins[k].push(i);
            list.bin_of.push(k);
        }
        Ok(list)
    }

    fn bin_index(&self, p: Vec2) -> usize {
        let t = self.cell.to_reduced_fractional(p);
        let fa = t.x - t.x.floor();
        let fb = t.y - t.y.floor();
        let ia = ((fa * self.nbins[0] as f64) as usize).min(self.nbins[0] - 1);
        let ib = ((fb * self.nbins[1] as f64) as usize).min(self.nbins[1] - 1);
        ia * self.nbins[1] + ib
    }

    /// Minimum image of `x_j − x_i` when it is shorter than `max_cutoff` (rounding in the
    /// reduced basis is then exact), with the user-basis offset.
    #[inline]
    fn short_image(&self, d: Vec2) -> (Vec2, [i32; 2]) {
        let t = self.cell.to_reduced_fractional(d);
        let m = Vec2::new(-t.x.round(), -t.y.round());
        let dm = d + self.cell.reduced_to_cartesian(m);
        (dm, self.cell.user_offset([m.x as i64, m.y as i64]))
    }

    /// The cell.
    pub fn cell(&self) -> &Cell {
        &self.cell
    }
    /// The cut-off (caller's length unit).
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }
    /// Number of bins along the two reduced directions.
    pub fn nbins(&self) -> [usize; 2] {
        self.nbins
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
    /// The points as last given.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// All pairs `i < j` with minimum-image distance `< cutoff`, sorted by `(i, j)`.
    pub fn pairs(&self) -> Vec<Pair> {
        let mut out = Vec::new();
        for i in 0..self.points.len() {
            let start = out.len();
            let xi = self.points[i];
            for &k in &self.stencil[self.bin_of[i]] {
                for &j in &self.bins[k] {
                    if j <= i {
                        continue;
                    }
                    let (d, offset) = self.short_image(self.points[j] - xi);
                    let r = d.norm();
                    if r < self.cutoff {
                        out.push(Pair { i, j, d, r, offset });
                    }
                }
            }
            out[start..].sort_unstable_by_key(|p| p.j);
        }
        out
    }

    /// Calls `f(j, d, r, offset)` for every point `j` with `|d| < cutoff`, `d` the minimum image
    /// of `x_j − p`; points equal to `p` itself are included (r = 0): skip them by index.
    pub fn for_each_neighbor<F: FnMut(usize, Vec2, f64, [i32; 2])>(&self, p: Vec2, mut f: F) {
        let k0 = self.bin_index(p);
        for &k in &self.stencil[k0] {
            for &j in &self.bins[k] {
                let (d, offset) = self.short_image(self.points[j] - p);
                let r = d.norm();
                if r < self.cutoff {
                    f(j, d, r, offset);
                }
            }
        }
    }

    /// The pairs of point `i` with every other point within the cut-off (`pair.i == i`,
    /// `pair.j` any other index), sorted by `j`.
    pub fn neighbors(&self, i: usize) -> Result<Vec<Pair>, CellError> {
        if i >= self.points.len() {
            return Err(CellError::IndexOutOfRange { index: i, len: self.points.len() });
        }
        let mut out = Vec::new();
        self.for_each_neighbor(self.points[i], |j, d, r, offset| {
            if j != i {
                out.push(Pair { i, j, d, r, offset });
            }
        });
        out.sort_unstable_by_key(|p| p.j);
        Ok(out)
    }

    /// Moves point `i` to `p` (any image) and updates its bin: O(bin occupancy).
    pub fn move_point(&mut self, i: usize, p: Vec2) -> Result<(), CellError> {
        if i >= self.points.len() {
            return Err(CellError::IndexOutOfRange { index: i, len: self.points.len() });
        }
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(CellError::NonFinite { name: "p", value: if p.x.is_finite() { p.y } else { p.x } });
        }
        let k_new = self.bin_index(p);
        let k_old = self.bin_of[i];
        if k_new != k_old {
            let bin = &mut self.bins[k_old];
            if let Some(pos) = bin.iter().position(|&j| j == i) {
                bin.swap_remove(pos);
            }
            self.bins[k_new].push(i);
            self.bin_of[i] = k_new;
        }
        self.points[i] = p;
        Ok(())
    }
}
