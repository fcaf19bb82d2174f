//! The compiled pair potential: the exact `V(h)` sampled once on nested uniform Cartesian grids
//! and evaluated by bilinear interpolation — the hot loop's table (no `exp`, no `sqrt`, no
//! branches on the potential's kind).
//!
//! **Layout.** Each level is a row-major `f64` array of node values (`v[i·ny + j]` at
//! `(x0 + i·dx, y0 + j·dy)`), so the four corners of a cell are two pairs of adjacent doubles:
//! two 16-byte loads, and the interpolation along `y` of both pairs is one 2-wide SIMD operation
//! (SSE2, the x86-64 baseline). Levels are nested discs `|h| < e_k` with spacings growing
//! outwards (fine where the potential varies fast, near `h = 0`; coarse far out where most pairs
//! are), each small enough for the L2 cache; a separation is looked up in the first level whose
//! disc holds it (one comparison of `|h|²` per level).
//!
//! **Exactness.** Nodes are aligned with a tabulated V2's own nodes (`align`), so a bilinear
//! table without analytic factors is reproduced exactly (up to rounding). Analytic parts (the
//! hard core, the Fermi factor) are smooth outside `inner`, where the bilinear error is
//! `≤ (dx²/8) max|∂²V|`; inside `inner` the caller evaluates the exact potential.

use forcespace_cell::Vec2;

/// One nested grid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Level {
    /// `e²`: the level serves separations with `|h|² < e2`.
    e2: f64,
    x0: f64,
    y0: f64,
    inv_dx: f64,
    inv_dy: f64,
    ny: usize,
    v: Vec<f64>,
}

/// The compiled table (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Compiled {
    /// Below this `|h|²` the caller uses the exact potential.
    pub(crate) inner2: f64,
    levels: Vec<Level>,
    /// `(extent, dx, dy)` of each level, for reports.
    spec: Vec<(f64, f64, f64)>,
}

/// The first node `x0 ≤ lo` of a grid of spacing `d` that contains the node `a0`.
fn aligned_origin(a0: f64, d: f64, lo: f64) -> f64 {
    a0 + d * ((lo - a0) / d).floor()
}

impl Compiled {
    /// Samples `f` on levels `(extent e_k, target spacing)` (increasing extents; the last one
    /// must cover the potential's range). With `align = Some((ax0, adx, ay0, ady))` the spacing
    /// of each level is `adx / ceil(adx / target)` (and the same in y), its nodes on the grid of
    /// `(ax0, adx)`: every node of the aligned table is a node of every level.
    pub(crate) fn build(
        f: &dyn Fn(Vec2) -> f64,
        levels: &[(f64, f64)],
        align: Option<(f64, f64, f64, f64)>,
        inner: f64,
    ) -> Compiled {
        let mut out = Vec::with_capacity(levels.len());
        let mut spec = Vec::with_capacity(levels.len());
        for &(e, target) in levels {
            let (dx, dy, ax, ay) = match align {
                Some((ax0, adx, ay0, ady)) => (adx / (adx / target).ceil(), ady / (ady / target).ceil(), ax0, ay0),
                None => (target, target, 0.0, 0.0),
            };
            // One spare cell on each side: the cell of any |h| < e lies wholly inside the grid.
            let x0 = aligned_origin(ax, dx, -e - dx);
            let y0 = aligned_origin(ay, dy, -e - dy);
            let nx = ((e + dx - x0) / dx).ceil() as usize + 2;
            let ny = ((e + dy - y0) / dy).ceil() as usize + 2;
            assert!(ny < u32::MAX as usize, "compiled level too large");
            let mut v = vec![0.0; nx * ny];
            for i in 0..nx {
                let x = x0 + i as f64 * dx;
                for j in 0..ny {
                    v[i * ny + j] = f(Vec2::new(x, y0 + j as f64 * dy));
                }
            }
            out.push(Level { e2: e * e, x0, y0, inv_dx: 1.0 / dx, inv_dy: 1.0 / dy, ny, v });
            spec.push((e, dx, dy));
        }
        Compiled { inner2: inner * inner, levels: out, spec }
    }

    /// `(extent, dx, dy)` of every level.
    pub fn levels(&self) -> &[(f64, f64, f64)] {
        &self.spec
    }

    /// Radius below which the exact potential is used.
    pub fn inner(&self) -> f64 {
        self.inner2.sqrt()
    }

    /// Bytes of node values (all levels).
    pub fn bytes(&self) -> usize {
        self.levels.iter().map(|l| l.v.len() * 8).sum()
    }

    /// Bilinear value at `h` with `r2 = |h|²` below the last level's extent².
    #[inline(always)]
    pub(crate) fn eval(&self, h: Vec2, r2: f64) -> f64 {
        assert!(r2 < self.levels[self.levels.len() - 1].e2, "|h|² = {r2} beyond the compiled table");
        let hot = self.hot();
        // SAFETY: r2 < the last extent² (asserted); a level is chosen only by r2 < its e2 or as
        // the last one (`inner_level`, `hot.split` = the last inner level's e2).
        unsafe { if r2 >= hot.split { hot.outer.eval(h) } else { self.inner_level(r2).eval(h) } }
    }

    /// The hot-loop view: the outermost level's grid by value and the `|h|²` from which on it
    /// is the level of a separation.
    #[inline(always)]
    pub(crate) fn hot(&self) -> Hot<'_> {
        let n = self.levels.len();
        let split = if n > 1 { self.levels[n - 2].e2 } else { f64::NEG_INFINITY };
        Hot { outer: self.levels[n - 1].grid(), split }
    }

    /// The grid of the first level whose disc holds `|h|² = r2` (the last one when none does).
    #[inline]
    pub(crate) fn inner_level(&self, r2: f64) -> Grid<'_> {
        let n = self.levels.len();
        self.levels[..n - 1].iter().find(|l| r2 < l.e2).unwrap_or(&self.levels[n - 1]).grid()
    }
}

/// See [`Compiled::hot`].
#[derive(Clone, Copy)]
pub(crate) struct Hot<'a> {
    /// The outermost level.
    pub(crate) outer: Grid<'a>,
    /// Separations with `|h|² ≥ split` are served by `outer` (the extents increase, so no inner
    /// disc holds them).
    pub(crate) split: f64,
}

/// One level's grid by value (so that a hot loop keeps it in registers).
#[derive(Clone, Copy)]
pub(crate) struct Grid<'a> {
    x0: f64,
    y0: f64,
    inv_dx: f64,
    inv_dy: f64,
    ny: u32,
    v: &'a [f64],
}

impl Level {
    #[inline(always)]
    fn grid(&self) -> Grid<'_> {
        Grid { x0: self.x0, y0: self.y0, inv_dx: self.inv_dx, inv_dy: self.inv_dy, ny: self.ny as u32, v: &self.v }
    }
}

impl Grid<'_> {
    /// Bilinear value at `h`. The arithmetic, and so every bit of the result, is that of the
    /// plain formula: `i = ⌊fx⌋`, `u = fx − i`, the interpolation along `y` of both node pairs,
    /// then along `x`.
    ///
    /// # Safety
    /// `h` must lie inside the level's disc: `|h|² < e²` with `|h|²` computed as
    /// `h.x² + h.y²` (callers check this, or `|h|² <` range² `≤` the last extent², before they
    /// choose the level). Then `h` is finite, `1 − 1e-15 < fx < nx − 3` and the same in `y` (one
    /// spare cell on each side plus the two extra rows of [`Compiled::build`], far more than
    /// rounding can take), so the truncations are exact floors in the range of `i32` (equal, bit
    /// for bit, to the saturating `as i32`) and the four corners `k`, `k + 1`, `k + ny`,
    /// `k + ny + 1` lie inside `v`. That lets the hot loop skip the saturating float→int
    /// conversions (4 extra instructions each) and the bounds checks (5); test builds check it.
    #[inline(always)]
    pub(crate) unsafe fn eval(self, h: Vec2) -> f64 {
        let fx = (h.x - self.x0) * self.inv_dx;
        let fy = (h.y - self.y0) * self.inv_dy;
        let ny = self.ny as usize;
        debug_assert!(
            fx >= 0.0 && fy >= 0.0 && (fy as usize) + 2 < ny && (fx as usize + 1) * ny + fy as usize + 1 < self.v.len(),
            "separation {h:?} outside the compiled level (fx {fx}, fy {fy})"
        );
        // SAFETY: fx, fy finite and in [0, 2³¹) by the caller's contract (above).
        let (i, j) = unsafe { (fx.to_int_unchecked::<i32>(), fy.to_int_unchecked::<i32>()) };
        let u = fx - f64::from(i);
        let w = fy - f64::from(j);
        let k = i as usize * ny + j as usize;
        // SAFETY: k + ny + 1 < v.len() by the caller's contract (above).
        let (a0, a1, b0, b1) = unsafe {
            (
                *self.v.get_unchecked(k),
                *self.v.get_unchecked(k + 1),
                *self.v.get_unchecked(k + ny),
                *self.v.get_unchecked(k + ny + 1),
            )
        };
        // Interpolate both pairs along y, then along x.
        let a = a0 + w * (a1 - a0);
        let b = b0 + w * (b1 - b0);
        a + u * (b - a)
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
impl Grid<'_> {
    /// [`Grid::eval`] of the two separations `(x[l], y[l])`, `l = 0, 1`, in the lanes of the
    /// result: both lookups at once in SSE2 registers (the x86-64 baseline), the same IEEE
    /// operations in the same order per lane as [`Grid::eval`], so the same bits (tested through
    /// `Potential::sum_delta`).
    ///
    /// # Safety
    /// Both separations inside the level's disc, as for [`Grid::eval`].
    #[inline(always)]
    pub(crate) unsafe fn eval_lanes(
        self,
        x: std::arch::x86_64::__m128d,
        y: std::arch::x86_64::__m128d,
    ) -> std::arch::x86_64::__m128d {
        use std::arch::x86_64::{
            _mm_add_pd, _mm_cvtepi32_pd, _mm_cvtsi128_si32, _mm_cvttpd_epi32, _mm_loadu_pd, _mm_mul_pd, _mm_set1_pd,
            _mm_shuffle_epi32, _mm_sub_pd, _mm_unpackhi_pd, _mm_unpacklo_pd,
        };
        let ny = self.ny as usize;
        debug_assert!(self.v.len() >= 2 * ny + 2);
        // SAFETY: SSE2 is enabled (cfg); the four loads read v[k .. k + 2] and
        // v[k + ny .. k + ny + 2] of each lane, inside `v` by the caller's contract (the same
        // facts as in `eval`: fx, fy in [0, 2³¹), corners inside).
        unsafe {
            let fx = _mm_mul_pd(_mm_sub_pd(x, _mm_set1_pd(self.x0)), _mm_set1_pd(self.inv_dx));
            let fy = _mm_mul_pd(_mm_sub_pd(y, _mm_set1_pd(self.y0)), _mm_set1_pd(self.inv_dy));
            let (i, j) = (_mm_cvttpd_epi32(fx), _mm_cvttpd_epi32(fy));
            let u = _mm_sub_pd(fx, _mm_cvtepi32_pd(i));
            let w = _mm_sub_pd(fy, _mm_cvtepi32_pd(j));
            let lane = |v, one: bool| {
                (if one { _mm_cvtsi128_si32(_mm_shuffle_epi32::<1>(v)) } else { _mm_cvtsi128_si32(v) }) as u32 as usize
            };
            let kp = lane(i, false) * ny + lane(j, false);
            let kq = lane(i, true) * ny + lane(j, true);
            debug_assert!(kp + ny + 1 < self.v.len() && kq + ny + 1 < self.v.len());
            let base = self.v.as_ptr();
            let (ap, bp) = (_mm_loadu_pd(base.add(kp)), _mm_loadu_pd(base.add(kp + ny)));
            let (aq, bq) = (_mm_loadu_pd(base.add(kq)), _mm_loadu_pd(base.add(kq + ny)));
            // Lane 0 is p, lane 1 is q: (a0, a1) = v[k], v[k + 1]; (b0, b1) = v[k + ny], v[k + ny + 1].
            let (a0, a1) = (_mm_unpacklo_pd(ap, aq), _mm_unpackhi_pd(ap, aq));
            let (b0, b1) = (_mm_unpacklo_pd(bp, bq), _mm_unpackhi_pd(bp, bq));
            let a = _mm_add_pd(a0, _mm_mul_pd(w, _mm_sub_pd(a1, a0)));
            let b = _mm_add_pd(b0, _mm_mul_pd(w, _mm_sub_pd(b1, b0)));
            _mm_add_pd(a, _mm_mul_pd(u, _mm_sub_pd(b, a)))
        }
    }
}
