//! Neighbour bins: vertices binned in the reduced fractional coordinates `t` of the box, with
//! strips at least `search/2` wide (perpendicular distance), so that every vertex within
//! `search` of a point lies in the 5×5 block of bins around the point's bin (or in all bins of a
//! direction that has fewer than five).
//!
//! **Structure of arrays.** The bins keep a copy of the positions in bin order (`xs`, `ys`: the
//! vertices of bin `b` are the slots `start[b] .. start[b + 1]`), so a neighbour loop reads two
//! contiguous `f64` streams; the 5 bins of one stencil row are one contiguous slot range (two
//! where the row wraps around the box), so a stencil is at most ten ranges.

use crate::geometry::ForceBox;
use forcespace_cell::Vec2;

/// How many strips of the stencil on each side of the centre bin.
const REACH: usize = 4;
/// Bins per stencil row.
const SPAN: usize = 2 * REACH + 1;

/// Vertices sorted into bins (compressed rows), built from positions at one instant.
#[derive(Debug, Clone)]
pub struct Bins {
    n: [usize; 2],
    start: Vec<u32>,
    /// `items[slot]`: the vertex in that slot.
    items: Vec<u32>,
    bin_of: Vec<u32>,
    /// `slot_of[i]`: the slot of vertex `i`.
    slot_of: Vec<u32>,
    /// Positions (reduced coordinates) in slot order.
    xs: Vec<f64>,
    ys: Vec<f64>,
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
        let mut slot_of = vec![0u32; t.len()];
        for (i, &b) in bin_of.iter().enumerate() {
            let s = fill[b as usize];
            items[s as usize] = i as u32;
            slot_of[i] = s;
            fill[b as usize] += 1;
        }
        let xs = items.iter().map(|&i| t[i as usize].x).collect();
        let ys = items.iter().map(|&i| t[i as usize].y).collect();
        Bins { n, start, items, bin_of, slot_of, xs, ys }
    }

    #[inline]
    fn index(n: [usize; 2], p: Vec2) -> usize {
        let a = ((p.x * n[0] as f64) as usize).min(n[0] - 1);
        let b = ((p.y * n[1] as f64) as usize).min(n[1] - 1);
        a * n[1] + b
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The bin of vertex `i` (at build time).
    #[inline]
    pub fn bin_of(&self, i: usize) -> usize {
        self.bin_of[i] as usize
    }

    /// The slot of vertex `i`.
    #[inline]
    pub fn slot_of(&self, i: usize) -> usize {
        self.slot_of[i] as usize
    }

    /// The vertex in `slot`.
    #[inline]
    pub fn item(&self, slot: usize) -> usize {
        self.items[slot] as usize
    }

    /// Positions in slot order: `(xs, ys)`.
    pub fn positions(&self) -> (&[f64], &[f64]) {
        (&self.xs, &self.ys)
    }

    /// The bin of a slot (the bin whose range holds it).
    #[inline]
    pub fn bin_of_slot(&self, slot: usize) -> usize {
        self.bin_of[self.items[slot] as usize] as usize
    }

    /// Calls `f(lo, hi)` for the contiguous slot ranges that make up the stencil around `bin`
    /// (at most ten; every slot of the stencil exactly once).
    #[inline]
    pub fn for_each_range<F: FnMut(usize, usize)>(&self, bin: usize, mut f: F) {
        let (n0, n1) = (self.n[0], self.n[1]);
        let (b0, b1) = (bin / n1, bin % n1);
        let st = &self.start;
        let rows = if SPAN >= n0 { n0 } else { SPAN };
        for u in 0..rows {
            let a = if SPAN >= n0 { u } else { (b0 + n0 - REACH + u) % n0 };
            let row = a * n1;
            if SPAN >= n1 {
                f(st[row] as usize, st[row + n1] as usize);
            } else {
                let lo = (b1 + n1 - REACH) % n1;
                if lo + SPAN <= n1 {
                    f(st[row + lo] as usize, st[row + lo + SPAN] as usize);
                } else {
                    f(st[row + lo] as usize, st[row + n1] as usize);
                    f(st[row] as usize, st[row + lo + SPAN - n1] as usize);
                }
            }
        }
    }

    /// Calls `f(j)` for every vertex `j` in the stencil around `bin` (including the bin's own
    /// vertices; callers skip `i` itself). Each vertex is visited once.
    #[inline]
    pub fn for_each_near<F: FnMut(usize)>(&self, bin: usize, mut f: F) {
        self.for_each_range(bin, |lo, hi| {
            for &j in &self.items[lo..hi] {
                f(j as usize);
            }
        });
    }
}
