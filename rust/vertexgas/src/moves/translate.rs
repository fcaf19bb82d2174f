//! Single-vertex Gaussian displacement (supplement: variance 1e-4 per component of h).

use super::tuned;
use crate::geometry::{ForceBox, wrap_unit};
use crate::neighbors::Bins;
use crate::potential::Potential;
use forcespace_cell::Vec2;
use rand::RngExt;
use rand_distr::StandardNormal;
use std::sync::atomic::{AtomicU64, Ordering};

/// The positions of one sweep in the bins' slot order (structure of arrays), shared by the
/// domains that run in parallel. A domain writes only its own vertices; it may read a vertex of
/// another domain of the same colour only when that vertex is farther than the range from both
/// the old and the new position of the trial vertex (same-colour checkerboard cells are at least
/// one cell, ≥ range, apart), where the pair contributes exactly 0 whichever value it reads — so
/// the results are the same for any schedule. Relaxed atomics make those reads defined; on
/// x86-64 they are plain loads and stores.
pub struct Shared {
    x: Vec<AtomicU64>,
    y: Vec<AtomicU64>,
}

impl Shared {
    /// From the bins' positions (slot order).
    pub fn new(bins: &Bins) -> Shared {
        let (xs, ys) = bins.positions();
        Shared {
            x: xs.iter().map(|v| AtomicU64::new(v.to_bits())).collect(),
            y: ys.iter().map(|v| AtomicU64::new(v.to_bits())).collect(),
        }
    }
    /// Position in `slot`.
    #[inline(always)]
    pub fn get(&self, slot: usize) -> Vec2 {
        Vec2::new(
            f64::from_bits(self.x[slot].load(Ordering::Relaxed)),
            f64::from_bits(self.y[slot].load(Ordering::Relaxed)),
        )
    }
    #[inline(always)]
    fn set(&self, slot: usize, p: Vec2) {
        self.x[slot].store(p.x.to_bits(), Ordering::Relaxed);
        self.y[slot].store(p.y.to_bits(), Ordering::Relaxed);
    }
    /// Number of slots.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// What one translate pass may read and write: the vertices of one domain (a checkerboard cell,
/// or the whole system in a sequential sweep); vertices are addressed by their slot in `bins`.
pub struct Domain<'a> {
    /// The box.
    pub bx: &'a ForceBox,
    /// The potential.
    pub pot: &'a Potential,
    /// Neighbour bins built at the start of the sweep with search radius `range + 2·cap`.
    pub bins: &'a Bins,
    /// Current positions of all vertices, by slot.
    pub pos: &'a Shared,
    /// This domain's id (its checkerboard cell).
    pub id: u32,
    /// The checkerboard cell of a reduced position (`None`: no restriction).
    pub cell_of: Option<&'a (dyn Fn(Vec2) -> u32 + Sync)>,
    /// Coupling λ: trials are accepted with `e^{−λ ΔU}`.
    pub lambda: f64,
    /// Pair evaluations of V made so far (two per neighbour within reach: old and new; times
    /// the number of lattice images in the image sum).
    pub pairs: u64,
    /// The lattice images of the range ([`ForceBox::lattice_images`]) where the range exceeds
    /// half the smallest width of the box (the image sum); empty otherwise (minimum image).
    pub images: &'a [Vec2],
}

/// The Gaussian single-vertex move: `δh ~ N(0, step² I)` in height units, truncated at
/// `|δh| ≤ cap = 6·step` (symmetric, so detailed balance holds; it bounds how far a vertex moves
/// in a sweep, which the neighbour bins rely on).
#[derive(Debug, Clone)]
pub struct Translate {
    /// Standard deviation of each component of δh (supplement: 0.01, variance 1e-4).
    pub step: f64,
    /// Target acceptance of [`Translate::tune`].
    pub target: f64,
    /// The trial: slot, new reduced position, displacement δh (height units).
    trial: Option<(usize, Vec2, Vec2)>,
    delta: f64,
    /// Scratch: separations of the stencil vertices within reach (structure of arrays).
    hx: Vec<f64>,
    hy: Vec<f64>,
}

/// Truncation of the Gaussian in units of `step`.
pub const CAP_FACTOR: f64 = 6.0;

/// `x − round(x)` for `x ∈ (−1.5, 1.5)` without branches (equal to the geometry's `fold`
/// there, up to the sign of a zero).
#[inline(always)]
fn fold_fast(x: f64) -> f64 {
    x - ((x > 0.5) as i32 as f64) + ((x < -0.5) as i32 as f64)
}

/// Images the positions `(px, py)` (reduced coordinates) relative to `t = (tx, ty)` with the
/// reduced basis `[r00, r01, r10, r11]` and appends, without branches, those closer than
/// `√reach2` to `(ox, oy)` from index `m` on; returns the new count. `ox`, `oy` must hold at least
/// `m + px.len() + 1` entries (a rejected separation is written at `m` and overwritten next).
///
/// Every separation is `x = r00·a + r01·b`, `y = r10·a + r11·b` of the folded differences
/// `a = fold(px − tx)`, `b = fold(py − ty)`, kept when `x² + y² < reach2`: on x86-64 two vertices
/// at a time in SSE2 registers (the same IEEE operations in the same order per lane, so the same
/// bits as [`image_within_scalar`], tested), four at a time in AVX2 registers where the CPU has
/// AVX2 (detected at run time; no FMA, so again the same bits), elsewhere one at a time.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn image_within(
    px: &[AtomicU64],
    py: &[AtomicU64],
    t: (f64, f64),
    basis: [f64; 4],
    reach2: f64,
    ox: &mut [f64],
    oy: &mut [f64],
    m: usize,
) -> usize {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (detected at run time, cached by std).
            unsafe { image_within_avx2(px, py, t, basis, reach2, ox, oy, m) }
        } else {
            image_within_sse2(px, py, t, basis, reach2, ox, oy, m)
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        image_within_scalar(px, py, t, basis, reach2, ox, oy, m)
    }
}

/// [`image_within`], one vertex at a time (the reference; the only form off x86-64).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn image_within_scalar(
    px: &[AtomicU64],
    py: &[AtomicU64],
    (tx, ty): (f64, f64),
    [r00, r01, r10, r11]: [f64; 4],
    reach2: f64,
    ox: &mut [f64],
    oy: &mut [f64],
    mut m: usize,
) -> usize {
    let n = px.len().min(py.len());
    let last = ox.len().min(oy.len()) - 1;
    for q in 0..n {
        let a = fold_fast(f64::from_bits(px[q].load(Ordering::Relaxed)) - tx);
        let b = fold_fast(f64::from_bits(py[q].load(Ordering::Relaxed)) - ty);
        let x = r00 * a + r01 * b;
        let y = r10 * a + r11 * b;
        // m ≤ m₀ + q < len, so the min never binds; it only spares the bounds checks.
        let at = m.min(last);
        ox[at] = x;
        oy[at] = y;
        m += (x * x + y * y < reach2) as usize;
    }
    m
}

/// [`image_within`] two vertices per iteration in SSE2 (the x86-64 baseline, so no runtime
/// detection): the fold, the basis and `|h|²` of both lanes at once, then the kept lanes
/// appended in order; an odd last vertex goes through [`image_within_scalar`].
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn image_within_sse2(
    px: &[AtomicU64],
    py: &[AtomicU64],
    (tx, ty): (f64, f64),
    [r00, r01, r10, r11]: [f64; 4],
    reach2: f64,
    ox: &mut [f64],
    oy: &mut [f64],
    mut m: usize,
) -> usize {
    use std::arch::x86_64::{
        _mm_add_pd, _mm_and_pd, _mm_cmpgt_pd, _mm_cmplt_pd, _mm_cvtsd_f64, _mm_movemask_pd, _mm_mul_pd, _mm_set_pd,
        _mm_set1_pd, _mm_sub_pd, _mm_unpackhi_pd,
    };
    let n = px.len().min(py.len());
    // SAFETY: these intrinsics only need SSE2, which this build enables (the cfg above: part of
    // the x86-64 baseline); none of them touches memory.
    unsafe {
        let last = ox.len().min(oy.len()) - 1;
        let (vtx, vty) = (_mm_set1_pd(tx), _mm_set1_pd(ty));
        let (half, mhalf, one) = (_mm_set1_pd(0.5), _mm_set1_pd(-0.5), _mm_set1_pd(1.0));
        let (v00, v01, v10, v11) = (_mm_set1_pd(r00), _mm_set1_pd(r01), _mm_set1_pd(r10), _mm_set1_pd(r11));
        let vr2 = _mm_set1_pd(reach2);
        let ld = |s: &[AtomicU64], q: usize| f64::from_bits(s[q].load(Ordering::Relaxed));
        // fold_fast per lane: (x − [x > 0.5]) + [x < −0.5].
        let fold = |x| {
            _mm_add_pd(_mm_sub_pd(x, _mm_and_pd(_mm_cmpgt_pd(x, half), one)), _mm_and_pd(_mm_cmplt_pd(x, mhalf), one))
        };
        let pairs = n / 2;
        for k in 0..pairs {
            let q = 2 * k;
            let a = fold(_mm_sub_pd(_mm_set_pd(ld(px, q + 1), ld(px, q)), vtx));
            let b = fold(_mm_sub_pd(_mm_set_pd(ld(py, q + 1), ld(py, q)), vty));
            let x = _mm_add_pd(_mm_mul_pd(v00, a), _mm_mul_pd(v01, b));
            let y = _mm_add_pd(_mm_mul_pd(v10, a), _mm_mul_pd(v11, b));
            let keep = _mm_movemask_pd(_mm_cmplt_pd(_mm_add_pd(_mm_mul_pd(x, x), _mm_mul_pd(y, y)), vr2)) as usize;
            // m ≤ m₀ + q < len, so the mins never bind; they only spare the bounds checks.
            let at = m.min(last);
            ox[at] = _mm_cvtsd_f64(x);
            oy[at] = _mm_cvtsd_f64(y);
            m += keep & 1;
            let at = m.min(last);
            ox[at] = _mm_cvtsd_f64(_mm_unpackhi_pd(x, x));
            oy[at] = _mm_cvtsd_f64(_mm_unpackhi_pd(y, y));
            m += keep >> 1;
        }
    }
    if n % 2 == 1 {
        m = image_within_scalar(&px[n - 1..n], &py[n - 1..n], (tx, ty), [r00, r01, r10, r11], reach2, ox, oy, m);
    }
    m
}

impl Translate {
    /// A move with standard deviation `step` per component.
    pub fn new(step: f64) -> Translate {
        Translate { step, target: 0.5, trial: None, delta: 0.0, hx: Vec::new(), hy: Vec::new() }
    }

    /// Largest displacement of one trial.
    pub fn cap(&self) -> f64 {
        CAP_FACTOR * self.step
    }

    /// Draws a trial position for the vertex in `slot`; `false` when it is rejected outright
    /// (beyond the cap, or leaving the domain's checkerboard cell).
    pub fn propose<R: rand::Rng>(&mut self, dom: &Domain<'_>, slot: usize, rng: &mut R) -> bool {
        let d = Vec2::new(rng.sample::<f64, _>(StandardNormal), rng.sample::<f64, _>(StandardNormal)) * self.step;
        self.trial = None;
        if d.norm() > self.cap() {
            return false;
        }
        let t_new = wrap_unit(dom.pos.get(slot) + dom.bx.t_of_h(d));
        if let Some(cell_of) = dom.cell_of {
            if cell_of(t_new) != dom.id {
                return false;
            }
        }
        self.trial = Some((slot, t_new, d));
        true
    }

    /// `λ ΔU` of the proposed trial (ΔU summed over the neighbours of the vertex).
    ///
    /// When `range + cap ≤ max_range` (half the smallest box width) the old separation
    /// `h_old = h_j − h_i` is imaged once and the new one is `h_old − δh`: this is then the
    /// minimum image whenever it is within the range, and pairs with `|h_old| ≥ range + |δh|`
    /// contribute nothing before or after (triangle inequality), so they are skipped. Otherwise
    /// both separations are imaged independently, and where the range exceeds half the
    /// smallest width (`dom.images` not empty) each is summed over its lattice images.
    pub fn cost(&mut self, dom: &mut Domain<'_>) -> f64 {
        let (ki, t_new, d) = self.trial.expect("cost() after a successful propose()");
        let t_old = dom.pos.get(ki);
        let pot = dom.pot;
        let range = pot.range();
        let reach = range + d.norm();
        let (r00, r01, r10, r11) = {
            let (u, v) = dom.bx.reduced_basis();
            (u.x, v.x, u.y, v.y)
        };
        let mut du = 0.0;
        let mut pairs = 0u64;
        let pos = dom.pos;
        if range + self.cap() <= dom.bx.max_range() {
            // Two passes per slot range: (a) image every stencil vertex and keep, without
            // branches, those within reach (SoA scratch); (b) evaluate V at the kept old and new
            // separations ([`Potential::sum_delta`]). Accumulation order: the stencil's slot
            // order, as a single pass. The vertex itself is left out by splitting its range.
            let reach2 = reach * reach;
            let (tx, ty) = (t_old.x, t_old.y);
            let trim = reach + self.cap();
            let (hx, hy) = (&mut self.hx, &mut self.hy);
            // Bins wholly beyond reach + cap of t_old are not visited: their vertices were there at
            // the build and have moved by ≤ cap since, so none is within reach (same vertices,
            // same order: bit-identical).
            let g = [r00 * r00 + r10 * r10, r00 * r01 + r10 * r11, r01 * r01 + r11 * r11];
            dom.bins.for_each_range_near(dom.bins.bin_of_slot(ki), t_old, g, trim, |lo, hi| {
                let len = hi - lo;
                if hx.len() < len + 1 {
                    hx.resize(len + 1, 0.0);
                    hy.resize(len + 1, 0.0);
                }
                let (ox, oy) = (&mut hx[..len + 1], &mut hy[..len + 1]);
                let basis = [r00, r01, r10, r11];
                let m = if (lo..hi).contains(&ki) {
                    let m = image_within(&pos.x[lo..ki], &pos.y[lo..ki], (tx, ty), basis, reach2, ox, oy, 0);
                    image_within(&pos.x[ki + 1..hi], &pos.y[ki + 1..hi], (tx, ty), basis, reach2, ox, oy, m)
                } else {
                    image_within(&pos.x[lo..hi], &pos.y[lo..hi], (tx, ty), basis, reach2, ox, oy, 0)
                };
                du += pot.sum_delta(&ox[..m], &oy[..m], d);
                pairs += 2 * m as u64;
            });
        } else if dom.images.len() > 1 {
            // The image sum (range above half the smallest width): each separation folded,
            // then V summed over every lattice image within reach ([`ForceBox::lattice_images`]);
            // a vertex's own images do not depend on its position and drop out of ΔU.
            let images = dom.images;
            dom.bins.for_each_range(dom.bins.bin_of_slot(ki), |lo, hi| {
                for k in lo..hi {
                    if k == ki {
                        continue;
                    }
                    let p = pos.get(k);
                    let (hn, ho) = (dom.bx.image(p - t_new), dom.bx.image(p - t_old));
                    for l in images {
                        du += pot.eval(hn + l) - pot.eval(ho + l);
                    }
                    pairs += 2 * images.len() as u64;
                }
            });
        } else {
            dom.bins.for_each_range(dom.bins.bin_of_slot(ki), |lo, hi| {
                for k in lo..hi {
                    if k == ki {
                        continue;
                    }
                    let p = pos.get(k);
                    du += pot.eval(dom.bx.image(p - t_new)) - pot.eval(dom.bx.image(p - t_old));
                    pairs += 2;
                }
            });
        }
        dom.pairs += pairs;
        self.delta = du;
        dom.lambda * du
    }

    /// Commits the trial; returns ΔU.
    pub fn apply(&mut self, dom: &mut Domain<'_>) -> f64 {
        let (ki, t_new, _) = self.trial.take().expect("apply() after propose()");
        dom.pos.set(ki, t_new);
        self.delta
    }

    /// Forgets the trial (nothing was changed by `propose`).
    pub fn restore(&mut self) {
        self.trial = None;
    }

    /// Adapts the step towards the target acceptance (bounded factor per call), keeping it
    /// within `[1e-6, max_step]`.
    pub fn tune(&mut self, acceptance: f64, max_step: f64) {
        self.step = tuned(self.step, acceptance, self.target).clamp(1e-6, max_step.max(1e-6));
    }
}

/// [`image_within`] four vertices per iteration in AVX2 (called only where the CPU has it): as
/// [`image_within_sse2`], the remaining one to three vertices through it.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn image_within_avx2(
    px: &[AtomicU64],
    py: &[AtomicU64],
    (tx, ty): (f64, f64),
    [r00, r01, r10, r11]: [f64; 4],
    reach2: f64,
    ox: &mut [f64],
    oy: &mut [f64],
    mut m: usize,
) -> usize {
    use std::arch::x86_64::{
        _CMP_GT_OQ, _CMP_LT_OQ, _mm_cvtsd_f64, _mm_unpackhi_pd, _mm256_add_pd, _mm256_and_pd, _mm256_castpd256_pd128,
        _mm256_cmp_pd, _mm256_extractf128_pd, _mm256_movemask_pd, _mm256_mul_pd, _mm256_set_pd, _mm256_set1_pd,
        _mm256_sub_pd,
    };
    let n = px.len().min(py.len());
    let (px, py) = (&px[..n], &py[..n]);
    let len = ox.len().min(oy.len());
    assert!(len > m + n, "image_within: scratch of {len} for {m} + {n}");
    let (ox, oy) = (&mut ox[..len], &mut oy[..len]);
    let last = len - 1;
    let (vtx, vty) = (_mm256_set1_pd(tx), _mm256_set1_pd(ty));
    let (half, mhalf, one) = (_mm256_set1_pd(0.5), _mm256_set1_pd(-0.5), _mm256_set1_pd(1.0));
    let (v00, v01, v10, v11) = (_mm256_set1_pd(r00), _mm256_set1_pd(r01), _mm256_set1_pd(r10), _mm256_set1_pd(r11));
    let vr2 = _mm256_set1_pd(reach2);
    let ld = |s: &[AtomicU64], q: usize| f64::from_bits(s[q].load(Ordering::Relaxed));
    let quads = n / 4;
    for k in 0..quads {
        let q = 4 * k;
        // fold_fast per lane: (x − [x > 0.5]) + [x < −0.5] (ordered comparisons, as `>`/`<`).
        let fold = |x| {
            _mm256_add_pd(
                _mm256_sub_pd(x, _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(x, half), one)),
                _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(x, mhalf), one),
            )
        };
        let a = fold(_mm256_sub_pd(_mm256_set_pd(ld(px, q + 3), ld(px, q + 2), ld(px, q + 1), ld(px, q)), vtx));
        let b = fold(_mm256_sub_pd(_mm256_set_pd(ld(py, q + 3), ld(py, q + 2), ld(py, q + 1), ld(py, q)), vty));
        let x = _mm256_add_pd(_mm256_mul_pd(v00, a), _mm256_mul_pd(v01, b));
        let y = _mm256_add_pd(_mm256_mul_pd(v10, a), _mm256_mul_pd(v11, b));
        let r2 = _mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y));
        let keep = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, vr2)) as usize;
        let (xl, xh) = (_mm256_castpd256_pd128(x), _mm256_extractf128_pd::<1>(x));
        let (yl, yh) = (_mm256_castpd256_pd128(y), _mm256_extractf128_pd::<1>(y));
        let lanes = [
            (_mm_cvtsd_f64(xl), _mm_cvtsd_f64(yl)),
            (_mm_cvtsd_f64(_mm_unpackhi_pd(xl, xl)), _mm_cvtsd_f64(_mm_unpackhi_pd(yl, yl))),
            (_mm_cvtsd_f64(xh), _mm_cvtsd_f64(yh)),
            (_mm_cvtsd_f64(_mm_unpackhi_pd(xh, xh)), _mm_cvtsd_f64(_mm_unpackhi_pd(yh, yh))),
        ];
        for (l, (hx, hy)) in lanes.into_iter().enumerate() {
            // m ≤ m₀ + q + l < len, so the min never binds; it only spares the bounds checks.
            let at = m.min(last);
            ox[at] = hx;
            oy[at] = hy;
            m += (keep >> l) & 1;
        }
    }
    let q = 4 * quads;
    image_within_sse2(&px[q..], &py[q..], (tx, ty), [r00, r01, r10, r11], reach2, ox, oy, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    type ImageFn = fn(&[AtomicU64], &[AtomicU64], (f64, f64), [f64; 4], f64, &mut [f64], &mut [f64], usize) -> usize;

    /// The two- and four-lane imaging is bit for bit the one-vertex form: same kept separations, same
    /// values, same count — for even and odd lengths, a start offset, differences right at the
    /// fold's ±0.5 and across the periodic edge, a sheared basis.
    #[test]
    fn vector_imaging_is_the_scalar_imaging_bit_for_bit() {
        let mut s = 0x2545_F491_4F6C_DD1Du64;
        let mut u = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let t = (0.3, 0.999);
        for n in [0usize, 1, 2, 3, 17, 64, 301] {
            let mut xs: Vec<f64> = (0..n).map(|_| u()).collect();
            let ys: Vec<f64> = (0..n).map(|_| u()).collect();
            if n > 3 {
                xs[0] = t.0 + 0.5;
                xs[1] = t.0 - 0.5;
                xs[2] = 0.0;
            }
            let px: Vec<AtomicU64> = xs.iter().map(|v| AtomicU64::new(v.to_bits())).collect();
            let py: Vec<AtomicU64> = ys.iter().map(|v| AtomicU64::new(v.to_bits())).collect();
            for (basis, reach2) in
                [([10.0, 0.0, 0.0, 10.0], 9.0), ([12.0, 3.7, 0.0, 8.1], 20.0), ([5.0, -1.0, 0.4, 6.0], 1e9)]
            {
                for m0 in [0usize, 3] {
                    let (mut ax, mut ay) = (vec![0.0; m0 + n + 1], vec![0.0; m0 + n + 1]);
                    let (mut bx, mut by) = (ax.clone(), ay.clone());
                    let ma = image_within_scalar(&px, &py, t, basis, reach2, &mut ax, &mut ay, m0);
                    // The dispatched form (AVX2 where the CPU has it), and SSE2 explicitly.
                    #[cfg_attr(not(all(target_arch = "x86_64", target_feature = "sse2")), allow(unused_mut))]
                    let mut forms: Vec<(&str, ImageFn)> = vec![("dispatched", image_within)];
                    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
                    forms.push(("sse2", image_within_sse2));
                    for (name, form) in forms {
                        let mb = form(&px, &py, t, basis, reach2, &mut bx, &mut by, m0);
                        assert_eq!(ma, mb, "{name} n {n}");
                        for k in m0..ma {
                            assert_eq!(ax[k].to_bits(), bx[k].to_bits(), "{name} n {n} k {k}");
                            assert_eq!(ay[k].to_bits(), by[k].to_bits(), "{name} n {n} k {k}");
                        }
                    }
                }
            }
        }
    }
}
