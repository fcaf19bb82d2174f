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

    /// [`Bins::for_each_range`] without the bins of each stencil row that lie wholly farther than
    /// `radius` from the point `t` (reduced coordinates; `g = [u·u, u·v, v·v]` the metric of the
    /// reduced basis, so `|h|² = dtᵀ G dt`): per row, the part of the disc over the row's strip
    /// gives the first and last bin to visit. The remaining ranges come in the same order as
    /// there (a subset of the same slots, each kept range the same or a part of one), so a loop
    /// that ignores vertices farther than `radius − (how far a vertex moved since the build)`
    /// sees the same vertices in the same order. Falls back to the full stencil when a direction
    /// has fewer than 9 bins.
    #[inline]
    pub fn for_each_range_near<F: FnMut(usize, usize)>(&self, bin: usize, t: Vec2, g: [f64; 3], radius: f64, mut f: F) {
        let (n0, n1) = (self.n[0], self.n[1]);
        let [g00, g01, g11] = g;
        let det = g00 * g11 - g01 * g01;
        if SPAN >= n0 || SPAN >= n1 || !(det > 0.0 && g00 > 0.0 && g11 > 0.0 && radius.is_finite()) {
            return self.for_each_range(bin, f);
        }
        let (b0, b1) = (bin / n1, bin % n1);
        let (f0, f1) = (n0 as f64, n1 as f64);
        // Margin for rounding (relative 1e-9): the trim only ever keeps more bins.
        let r = radius * (1.0 + 1e-9) + 1e-12;
        let r2 = r * r;
        // The point unwrapped next to the centre bin (it may have crossed the periodic edge).
        let near = |x: f64, c: f64| c + (x - c - (((x - c) + 4.5) as i64 - 4) as f64);
        let tx = near(t.x, (b0 as f64 + 0.5) / f0);
        let ty = near(t.y, (b1 as f64 + 0.5) / f1);
        // The disc in reduced coordinates is the ellipse dtᵀ G dt < r²: |dt0| ≤ e0, and its
        // largest dt1 (= top) is at dt0 = s0.
        let e0 = (r2 * g11 / det).sqrt();
        let top = (r2 * g00 / det).sqrt();
        let s0 = -g01 / g00 * top;
        let up = |x: f64| (-g01 * x + (g11 * r2 - det * x * x).max(0.0).sqrt()) / g11;
        // Largest dt1 of the ellipse over dt0 ∈ [p, q] ⊂ [−e0, e0] (the upper arc is concave).
        let upper = |p: f64, q: f64| if s0 >= p && s0 <= q { top } else { up(p).max(up(q)) };
        let st = &self.start;
        let reach = REACH as f64;
        // floor() of values above −2·n1 by truncation (no libm call on the x86-64 baseline).
        let floor = |x: f64| ((x + 2.0 * f1) as i64) as f64 - 2.0 * f1;
        for u in 0..SPAN {
            let o = u as f64 - reach;
            let p = ((b0 as f64 + o) / f0 - tx).max(-e0);
            let q = ((b0 as f64 + o + 1.0) / f0 - tx).min(e0);
            if !(p <= q) {
                continue;
            }
            let hi = upper(p, q);
            let lo = -upper(-q, -p);
            let off_lo = (floor((ty + lo) * f1) - b1 as f64).max(-reach);
            let off_hi = (floor((ty + hi) * f1) - b1 as f64).min(reach);
            if !(off_lo <= off_hi) {
                continue;
            }
            let (off_lo, off_hi) = (off_lo as isize, off_hi as isize);
            let a = (b0 + n0 - REACH + u) % n0;
            let row = a * n1;
            let s = ((b1 + n1) as isize + off_lo) as usize % n1;
            let c = (off_hi - off_lo + 1) as usize;
            if s + c <= n1 {
                f(st[row + s] as usize, st[row + s + c] as usize);
            } else {
                f(st[row + s] as usize, st[row + n1] as usize);
                f(st[row] as usize, st[row + s + c - n1] as usize);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::wrap_unit;

    fn uniform(n: usize, seed: u64) -> Vec<Vec2> {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut u = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| Vec2::new(u(), u())).collect()
    }

    /// The trimmed stencil visits a subsequence of the full stencil's slots, in the same order,
    /// and every slot within the radius of the point (exact minimum image) — also for points
    /// that moved out of their bin or across the periodic edge.
    #[test]
    fn trimmed_stencil_keeps_every_vertex_within_the_radius_in_order() {
        for (k, mu) in [0.3, 0.2, 0.45, 0.12].into_iter().enumerate() {
            let bx = ForceBox::new(mu, 15.0).unwrap();
            let search = (10.0f64).min(bx.max_range());
            let t = uniform(3000, k as u64 + 1);
            let bins = Bins::build(&bx, &t, search);
            let (u, v) = bx.reduced_basis();
            let g = [u.dot(&u), u.dot(&v), v.dot(&v)];
            let (xs, ys) = bins.positions();
            for (q, p) in uniform(300, k as u64 + 100).into_iter().enumerate() {
                let slot = q * 7 % t.len();
                // The point: near the slot's vertex, possibly across the edge.
                let p = wrap_unit(Vec2::new(xs[slot], ys[slot]) + (p - Vec2::new(0.5, 0.5)) * 0.01);
                let radius = search * (0.5 + 0.5 * (q % 3) as f64 / 2.0);
                let mut full = Vec::new();
                bins.for_each_range(bins.bin_of_slot(slot), |lo, hi| full.extend(lo..hi));
                let mut near = Vec::new();
                bins.for_each_range_near(bins.bin_of_slot(slot), p, g, radius, |lo, hi| near.extend(lo..hi));
                let mut it = full.iter();
                for s in &near {
                    assert!(it.any(|f| f == s), "slot {s} out of order or not in the stencil");
                }
                for &s in &full {
                    let h = bx.image(Vec2::new(xs[s], ys[s]) - p);
                    if h.norm() < radius {
                        assert!(near.contains(&s), "mu {mu}: slot {s} at {} < {radius} left out", h.norm());
                    }
                }
            }
        }
    }
}
