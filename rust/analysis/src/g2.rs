//! Pair correlation g2(h) of points in a periodic parallelogram (the force-space box).
//!
//! The kernel counts, for every **ordered** pair `(i, j)`, `i ≠ j`, the minimum image
//! `d = h_j − h_i` in the cell (exact for every cell shape, [`forcespace_cell::Cell`]) into the
//! bins of a [`BinGrid`]; each unordered pair is counted twice, at `+d` and `−d`. The pair search
//! uses [`forcespace_cell::CellList`] with the grid's cut-off and runs over `i` in parallel
//! (rayon; counts are integers, so the result does not depend on the thread count).
//!
//! Normalisation (spec force-space §2, supplement Eq. 17): with `N` points in a cell of area `A`,
//! `g2(bin) = A / (N (N − 1)) · counts(bin) / area(bin)`, which tends to 1 for an ideal gas
//! (uniform independent points). For vertices of a force tiling the points are the heights
//! (units of the mean edge force) and the cell is spanned by the columns Γx, Γy of Γ.
//!
//! Use from Rust (e.g. on Monte Carlo configurations):
//! ```
//! use forcespace_cell::{Cell, Vec2};
//! use forcespace_analysis::g2::{pair_histogram, BinGrid};
//! let cell = Cell::from_gamma(Vec2::new(-15.0, -50.0), Vec2::new(50.0, 15.0)).unwrap();
//! let pts: Vec<Vec2> = (0..100).map(|k| cell.to_cartesian(Vec2::new(0.37 * k as f64 % 1.0, 0.61 * k as f64 % 1.0))).collect();
//! let grid = BinGrid::polar(10.0, 20, 1).unwrap();
//! let hist = pair_histogram(&cell, &pts, &grid).unwrap();
//! assert_eq!(hist.counts.len(), 20);
//! let g2 = hist.g2(); // → 1 for uniform points
//! # assert_eq!(g2.len(), 20);
//! ```

use crate::error::{AnalysisError, Result};
use forcespace_cell::{Cell, CellError, CellList, Vec2};
use rayon::prelude::*;
use std::f64::consts::PI;

/// The bins of a pair histogram, in the points' length unit (heights: mean edge force).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BinGrid {
    /// A square grid of `n × n` equal bins covering `[−half_width, half_width)²` in Cartesian
    /// `d = (d_x, d_y)`. Flattened index `ix · n + iy` (first axis d_x, as numpy's
    /// `histogram2d`); bin `ix` covers `d_x ∈ [−w + ix·Δ, −w + (ix+1)·Δ)`, `Δ = 2w/n`.
    Cartesian {
        /// Half the side of the square (> 0).
        half_width: f64,
        /// Bins per side (≥ 1).
        n: usize,
    },
    /// Polar bins: `n_r` rings of equal width on `r = |d| ∈ [0, r_max)` times `n_theta` equal
    /// sectors of `θ = atan2(d_y, d_x) ∈ [−π, π)`. Flattened index `ir · n_theta + it`.
    /// With `n_theta = 1` this is the radial histogram of Eq. 17.
    Polar {
        /// Outer radius (> 0).
        r_max: f64,
        /// Number of rings (≥ 1).
        n_r: usize,
        /// Number of angular sectors (≥ 1).
        n_theta: usize,
    },
}

fn bad(name: &'static str, value: impl ToString, allowed: &str) -> AnalysisError {
    AnalysisError::BadParameter { name, value: value.to_string(), allowed: allowed.to_string() }
}

impl BinGrid {
    /// A Cartesian grid; `half_width` finite and > 0, `n ≥ 1`.
    pub fn cartesian(half_width: f64, n: usize) -> Result<BinGrid> {
        if !(half_width.is_finite() && half_width > 0.0) {
            return Err(bad("half_width", half_width, "finite and > 0"));
        }
        if n == 0 {
            return Err(bad("n", n, "n >= 1 bins per side"));
        }
        Ok(BinGrid::Cartesian { half_width, n })
    }

    /// A polar grid; `r_max` finite and > 0, `n_r ≥ 1`, `n_theta ≥ 1`.
    pub fn polar(r_max: f64, n_r: usize, n_theta: usize) -> Result<BinGrid> {
        if !(r_max.is_finite() && r_max > 0.0) {
            return Err(bad("r_max", r_max, "finite and > 0"));
        }
        if n_r == 0 {
            return Err(bad("n_r", n_r, "n_r >= 1 rings"));
        }
        if n_theta == 0 {
            return Err(bad("n_theta", n_theta, "n_theta >= 1 sectors"));
        }
        Ok(BinGrid::Polar { r_max, n_r, n_theta })
    }

    /// The pair distance the search must reach: `√2 · half_width` or `r_max`.
    pub fn cutoff(&self) -> f64 {
        match *self {
            BinGrid::Cartesian { half_width, .. } => half_width * std::f64::consts::SQRT_2,
            BinGrid::Polar { r_max, .. } => r_max,
        }
    }

    /// The histogram's shape: `[n, n]` or `[n_r, n_theta]`.
    pub fn shape(&self) -> [usize; 2] {
        match *self {
            BinGrid::Cartesian { n, .. } => [n, n],
            BinGrid::Polar { n_r, n_theta, .. } => [n_r, n_theta],
        }
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        let s = self.shape();
        s[0] * s[1]
    }

    /// Whether the grid has no bins (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The flattened bin of a difference `d`, or `None` outside the grid.
    #[inline]
    pub fn bin_of(&self, d: Vec2) -> Option<usize> {
        match *self {
            BinGrid::Cartesian { half_width, n } => {
                let scale = n as f64 / (2.0 * half_width);
                let fx = (d.x + half_width) * scale;
                let fy = (d.y + half_width) * scale;
                // In range, truncation is the floor (no libm call); NaN fails the test.
                if !(fx >= 0.0 && fy >= 0.0 && fx < n as f64 && fy < n as f64) {
                    return None;
                }
                Some(fx as usize * n + fy as usize)
            }
            BinGrid::Polar { r_max, n_r, n_theta } => {
                let r2 = d.norm_squared();
                if r2 >= r_max * r_max {
                    return None;
                }
                let r = r2.sqrt();
                if r >= r_max {
                    return None;
                }
                let ir = ((r / r_max * n_r as f64) as usize).min(n_r - 1);
                if n_theta == 1 {
                    return Some(ir);
                }
                let th = d.y.atan2(d.x); // [−π, π]
                let it = (((th + PI) / (2.0 * PI) * n_theta as f64) as usize).min(n_theta - 1);
                Some(ir * n_theta + it)
            }
        }
    }

    /// The area of every bin (flattened, same order as the counts).
    pub fn bin_areas(&self) -> Vec<f64> {
        match *self {
            BinGrid::Cartesian { half_width, n } => {
                let dx = 2.0 * half_width / n as f64;
                vec![dx * dx; n * n]
            }
            BinGrid::Polar { r_max, n_r, n_theta } => {
                let dr = r_max / n_r as f64;
                let mut out = Vec::with_capacity(n_r * n_theta);
                for ir in 0..n_r {
                    let (r0, r1) = (ir as f64 * dr, (ir + 1) as f64 * dr);
                    let a = PI * (r1 * r1 - r0 * r0) / n_theta as f64;
                    out.extend(std::iter::repeat_n(a, n_theta));
                }
                out
            }
        }
    }
}

/// Counts of ordered pairs per bin, with what is needed to normalise them.
#[derive(Debug, Clone, PartialEq)]
pub struct PairHistogram {
    /// The bins.
    pub grid: BinGrid,
    /// Ordered-pair counts per bin (flattened, [`BinGrid::bin_of`] order).
    pub counts: Vec<u64>,
    /// Number of points `N`.
    pub n_points: usize,
    /// Cell area `A` (points' length unit squared).
    pub area: f64,
}

impl PairHistogram {
    /// `g2 = A / (N (N − 1)) · counts / bin_area` per bin (→ 1 for an ideal gas).
    pub fn g2(&self) -> Vec<f64> {
        let n = self.n_points as f64;
        let norm = self.area / (n * (n - 1.0));
        self.counts.iter().zip(self.grid.bin_areas()).map(|(&c, a)| norm * c as f64 / a).collect()
    }
}

fn check(cell: &Cell, points: &[Vec2], grid: &BinGrid) -> Result<()> {
    if points.len() < 2 {
        return Err(bad("points", format!("{} points", points.len()), "at least 2 points"));
    }
    let max = cell.max_cutoff();
    if grid.cutoff() > max * (1.0 + 1e-12) {
        let (name, value, lim) = match *grid {
            BinGrid::Cartesian { half_width, .. } => ("half_width", half_width, max / std::f64::consts::SQRT_2),
            BinGrid::Polar { r_max, .. } => ("r_max", r_max, max),
        };
        return Err(bad(
            name,
            value,
            &format!(
                "0 < {name} <= {lim} (half the cell's smallest width{})",
                if name == "half_width" { " over √2" } else { "" }
            ),
        ));
    }
    Ok(())
}

/// How [`pair_histogram_with`] finds the pairs within the grid's cut-off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairSearch {
    /// [`CellList`] when its 3×3 stencil covers less than a quarter of the cell, else
    /// [`PairSearch::AllPairs`] (the force box is often only a few cut-offs wide).
    Auto,
    /// `forcespace_cell::CellList` with the grid's cut-off: O(N · neighbours).
    CellList,
    /// Every unordered pair, minimum image by rounding in the reduced basis (exact for
    /// cut-offs up to [`Cell::max_cutoff`]): O(N²) with a branch-free inner loop.
    AllPairs,
}

#[inline]
fn add_pair(grid: &BinGrid, d: Vec2, h: &mut [u64]) {
    if let BinGrid::Polar { n_theta: 1, .. } = grid {
        if let Some(k) = grid.bin_of(d) {
            h[k] += 2; // d and −d share the ring
        }
        return;
    }
    if let Some(k) = grid.bin_of(d) {
        h[k] += 1;
    }
    // 0 − x (not −x) keeps +0.0 for zero components, as x_i − x_j computed directly would.
    if let Some(k) = grid.bin_of(Vec2::new(0.0 - d.x, 0.0 - d.y)) {
        h[k] += 1;
    }
}

/// Round to the nearest integer, ties to even, by the 1.5·2⁵² trick (exact for |x| < 2⁵¹, which
/// fractional differences of wrapped-or-not points always are); no libm call on baseline x86-64.
#[inline(always)]
fn round_even(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    (x + MAGIC) - MAGIC
}

fn merge(mut a: Vec<u64>, b: Vec<u64>) -> Vec<u64> {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
    a
}

/// The pair histogram of `points` (Cartesian, any image) in `cell`, counting every ordered pair
/// `i ≠ j` by the minimum image of `x_j − x_i` (each unordered pair once, binned at `±d`).
/// Parallel over `i` (rayon). The grid's cut-off must not exceed [`Cell::max_cutoff`].
/// Same as [`pair_histogram_with`] with [`PairSearch::Auto`].
pub fn pair_histogram(cell: &Cell, points: &[Vec2], grid: &BinGrid) -> Result<PairHistogram> {
    pair_histogram_with(cell, points, grid, PairSearch::Auto)
}

/// [`pair_histogram`] with an explicit pair search (results are identical, only the speed
/// differs).
pub fn pair_histogram_with(cell: &Cell, points: &[Vec2], grid: &BinGrid, search: PairSearch) -> Result<PairHistogram> {
    check(cell, points, grid)?;
    let cutoff = grid.cutoff().min(cell.max_cutoff());
    let list = CellList::new(cell, cutoff, points)?; // also validates the points
    let search = match search {
        PairSearch::Auto => {
            let [na, nb] = list.nbins();
            if 4 * 9 < na * nb { PairSearch::CellList } else { PairSearch::AllPairs }
        }
        s => s,
    };
    let nb = grid.len();
    let counts = match search {
        PairSearch::CellList => points
            .par_iter()
            .enumerate()
            .with_min_len(64)
            .fold(
                || vec![0u64; nb],
                |mut h, (i, p)| {
                    list.for_each_neighbor(*p, |j, d, _r, _off| {
                        if j > i {
                            add_pair(grid, d, &mut h);
                        }
                    });
                    h
                },
            )
            .reduce(|| vec![0u64; nb], merge),
        _ => {
            let (u, v) = cell.reduced_basis();
            let m = nalgebra::Matrix2::from_columns(&[u, v]);
            let minv = m.try_inverse().expect("a valid cell has an invertible reduced basis");
            let (tx, ty): (Vec<f64>, Vec<f64>) = points
                .iter()
                .map(|p| {
                    let t = minv * p;
                    (t.x, t.y)
                })
                .unzip();
            let c2 = cutoff * cutoff;
            let (m00, m01, m10, m11) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
            (0..points.len())
                .into_par_iter()
                .with_min_len(64)
                .fold(
                    || vec![0u64; nb],
                    |mut h, i| {
                        let (xi, yi) = (tx[i], ty[i]);
                        for j in (i + 1)..tx.len() {
                            let mut a = tx[j] - xi;
                            let mut b = ty[j] - yi;
                            a -= round_even(a);
                            b -= round_even(b);
                            let dx = m00 * a + m01 * b;
                            let dy = m10 * a + m11 * b;
                            if dx * dx + dy * dy < c2 {
                                add_pair(grid, Vec2::new(dx, dy), &mut h);
                            }
                        }
                        h
                    },
                )
                .reduce(|| vec![0u64; nb], merge)
        }
    };
    Ok(PairHistogram { grid: *grid, counts, n_points: points.len(), area: cell.area() })
}

/// The same histogram by brute force: all `N (N − 1)` ordered pairs with
/// [`Cell::minimum_image`], serially. O(N²): the reference of the tests.
pub fn pair_histogram_brute_force(cell: &Cell, points: &[Vec2], grid: &BinGrid) -> Result<PairHistogram> {
    check(cell, points, grid)?;
    for p in points {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(CellError::NonFinite { name: "points", value: if p.x.is_finite() { p.y } else { p.x } }.into());
        }
    }
    let mut counts = vec![0u64; grid.len()];
    for (i, pi) in points.iter().enumerate() {
        for (j, pj) in points.iter().enumerate() {
            if i == j {
                continue;
            }
            let (d, _) = cell.minimum_image(pj - pi);
            if d.norm() < grid.cutoff() {
                if let Some(k) = grid.bin_of(d) {
                    counts[k] += 1;
                }
            }
        }
    }
    Ok(PairHistogram { grid: *grid, counts, n_points: points.len(), area: cell.area() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    fn mc_box(sigma: f64, mu: f64) -> Cell {
        // docs/conventions.md: Γx = (−σ, −σ/μ), Γy = (σ/μ, σ).
        Cell::from_gamma(Vec2::new(-sigma, -sigma / mu), Vec2::new(sigma / mu, sigma)).unwrap()
    }

    fn uniform(cell: &Cell, n: usize, seed: u64) -> Vec<Vec2> {
        let mut rng = Pcg64::seed_from_u64(seed);
        (0..n).map(|_| cell.to_cartesian(Vec2::new(rng.random::<f64>(), rng.random::<f64>()))).collect()
    }

    #[test]
    fn kernel_equals_brute_force_in_a_skewed_box() {
        let cell = mc_box(15.0, 0.3);
        let pts = uniform(&cell, 400, 7);
        for grid in [
            BinGrid::cartesian(10.0, 37).unwrap(),
            BinGrid::polar(10.0, 23, 8).unwrap(),
            BinGrid::polar(10.0, 23, 1).unwrap(),
            BinGrid::cartesian(3.0, 12).unwrap(),
        ] {
            let b = pair_histogram_brute_force(&cell, &pts, &grid).unwrap();
            for search in [PairSearch::Auto, PairSearch::CellList, PairSearch::AllPairs] {
                let a = pair_histogram_with(&cell, &pts, &grid, search).unwrap();
                assert_eq!(a.counts, b.counts, "{search:?} {grid:?}");
            }
        }
    }

    #[test]
    fn counts_are_symmetric_under_d_to_minus_d() {
        let cell = mc_box(15.0, 0.3);
        let pts = uniform(&cell, 300, 3);
        let n = 20;
        let h = pair_histogram(&cell, &pts, &BinGrid::cartesian(8.0, n).unwrap()).unwrap();
        for ix in 0..n {
            for iy in 0..n {
                assert_eq!(h.counts[ix * n + iy], h.counts[(n - 1 - ix) * n + (n - 1 - iy)]);
            }
        }
    }

    #[test]
    fn uniform_points_give_g2_one_within_poisson_errors() {
        let cell = mc_box(15.0, 0.3);
        let grid = BinGrid::polar(10.0, 10, 1).unwrap();
        let mut total = vec![0u64; grid.len()];
        let (n, reps) = (800, 10);
        for s in 0..reps {
            let h = pair_histogram(&cell, &uniform(&cell, n, 100 + s), &grid).unwrap();
            for (t, c) in total.iter_mut().zip(h.counts) {
                *t += c;
            }
        }
        let areas = grid.bin_areas();
        let norm = cell.area() / (n as f64 * (n as f64 - 1.0)) / reps as f64;
        for (k, (&c, a)) in total.iter().zip(areas).enumerate() {
            let g = norm * c as f64 / a;
            // Each unordered pair is counted twice: the Poisson error of g is √(2/c)·g.
            let err = (2.0 / c as f64).sqrt();
            assert!((g - 1.0).abs() < 4.0 * err, "bin {k}: g2 = {g}, expected 1 ± {err}");
        }
    }

    #[test]
    fn exact_two_point_case() {
        let cell = Cell::from_gamma(Vec2::new(10.0, 0.0), Vec2::new(3.0, 10.0)).unwrap();
        // Two points 1.5 apart along x, across the periodic boundary.
        let pts = vec![Vec2::new(9.5, 5.0), Vec2::new(1.0 + 10.0 * 0.0, 5.0)];
        let grid = BinGrid::polar(4.0, 4, 4).unwrap();
        let h = pair_histogram(&cell, &pts, &grid).unwrap();
        // d = +1.5 x̂ (θ = 0: sector 2 of [−π, π)) and −1.5 x̂ (θ = π: last sector), ring 1.
        let mut want = vec![0u64; 16];
        want[4 + 2] = 1;
        want[4 + 3] = 1;
        assert_eq!(h.counts, want);
    }

    #[test]
    fn bad_input_is_rejected_with_the_parameter_named() {
        let cell = mc_box(15.0, 0.3);
        let pts = uniform(&cell, 10, 1);
        let e = pair_histogram(&cell, &pts, &BinGrid::polar(30.0, 4, 1).unwrap()).unwrap_err();
        assert!(e.to_string().contains("r_max"), "{e}");
        let e = pair_histogram(&cell, &pts, &BinGrid::cartesian(20.0, 4).unwrap()).unwrap_err();
        assert!(e.to_string().contains("half_width"), "{e}");
        assert!(BinGrid::cartesian(f64::NAN, 4).is_err());
        assert!(BinGrid::polar(1.0, 0, 1).is_err());
        let e = pair_histogram(&cell, &pts[..1], &BinGrid::polar(1.0, 1, 1).unwrap()).unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
        let mut bad_pts = pts.clone();
        bad_pts[3].x = f64::NAN;
        assert!(pair_histogram(&cell, &bad_pts, &BinGrid::polar(1.0, 1, 1).unwrap()).is_err());
    }
}
