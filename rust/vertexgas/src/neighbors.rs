//! Neighbour bins: vertices binned in the reduced fractional coordinates `t` of the box, with
//! strips at least `search/2` wide (perpendicular distance), so that every vertex within
//! `search` of a point lies in the 5×5 block of bins around the point's bin (or in all bins of a
//! direction that has fewer than five).

use crate::geometry::ForceBox;
use forcespace_cell::Vec2;

/// How many strips of the stencil on each side of the centre bin.
const REACH: usize = 2;

/// Vertices sorted into bins (compressed rows), built from positions at one instant.
#[derive(Debug, Clone)]
pub struct Bins {
    n: [usize; 2],
    start: Vec<u32>,
    items: Vec<u32>,
    bin_of: Vec<u32>,
}

impl Bins {
    /// Bins of the reduced coordinates `t` (each in `[0, 1)²`) for neighbours within `search`.
    pub fn build(bx: &ForceBox, t: &[Vec2], search: f64) -> Bins {
        let w = bx.widths();
        let n = [0, 1]
            .map(|k| if search > 0.0 { ((w[k] * REACH as f64 / search).floor() as usize).clamp(1, 4096) } else { 1 });
        let nbins = n[0] * n[1];
        let bin_of: Vec<u32> = t.iter().map(|p| Self::index(n, *p) as u32).collect();
        let mut start = vec![0u32; nbins + 1];
        for &b in &bin_of {
            start[b as usize + 1] += 1;
        }
        for b in 0..nbins {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; t.len()];
        for (i, &b) in bin_of.iter().enumerate() {
            items[fill[b as usize] as usize] = i as u32;
            fill[b as usize] += 1;
        }
        Bins { n, start, items, bin_of }
    }

    #[inline]
    fn index(n: [usize; 2], p: Vec2) -> usize {
        let a = ((p.x * n[0] as f64) as usize).min(n[0] - 1);
        let b = ((p.y * n[1] as f64) as usize).min(n[1] - 1);
        a * n[1] + b
    }

    /// The bin of vertex `i` (at build time).
    #[inline]
    pub fn bin_of(&self, i: usize) -> usize {
        self.bin_of[i] as usize
    }

    /// Calls `f(j)` for every vertex `j` in the stencil around `bin` (including the bin's own
    /// vertices; callers skip `i` itself). Each vertex is visited once.
    #[inline]
    pub fn for_each_near<F: FnMut(usize)>(&self, bin: usize, mut f: F) {
        let (b0, b1) = (bin / self.n[1], bin % self.n[1]);
        let span = |n: usize, b: usize| -> (usize, usize, usize) {
            if 2 * REACH + 1 >= n { (0, n, 0) } else { (b + n - REACH, 2 * REACH + 1, n) }
        };
        let (s0, c0, m0) = span(self.n[0], b0);
        let (s1, c1, m1) = span(self.n[1], b1);
        for u in 0..c0 {
            let a = if m0 == 0 { s0 + u } else { (s0 + u) % m0 };
            for v in 0..c1 {
                let b = if m1 == 0 { s1 + v } else { (s1 + v) % m1 };
                let k = a * self.n[1] + b;
                for &j in &self.items[self.start[k] as usize..self.start[k + 1] as usize] {
                    f(j as usize);
                }
            }
        }
    }
}
