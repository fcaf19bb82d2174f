//! The pair potential of the vertex gas, supplement Eqs. 22–23:
//! `V(h) = F(|h|) [V2(h) + V_HC(|h|)]` with the hard core `V_HC = exp((h_HC/|h|)²) − 1` (Eq. 22)
//! and the Fermi cut-off `F = 1/(1 + exp(k(|h| − h_CO)))` (Eq. 23, `k = 3`), truncated to exactly
//! zero at `|h| ≥ range`.
//!
//! `V2` is a [`Shape`]: a bilinear [`Table`] (from `V2 = −ln g2`, built by
//! `forcespace.potential`), or an analytic form for tests. The hard core and the cut-off are
//! evaluated analytically (a table cannot resolve the core's `exp(1/h²)` growth).
//! Values are capped at [`V_CAP`] so that energies and their differences stay finite.
//! `V` is the energy of one unordered pair in units of k_B T (β = 1), with `h = h_j − h_i`.

mod compiled;
mod table;

pub use compiled::Compiled;
pub use table::Table;

use crate::error::{Result, check_positive};
use forcespace_cell::Vec2;

/// The largest pair energy: larger values (deep inside the hard core) are capped here.
pub const V_CAP: f64 = 1e12;

/// Below this argument `exp` underflows to exactly `0.0` in f64 (the true threshold is
/// ≈ −745.13, where `e^x` is half the smallest subnormal): skipping the call there changes no bit.
const EXP_UNDERFLOW: f64 = -746.0;

/// The anisotropic part `V2(h)` of the potential.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `V2 = 0` (ideal gas, or the hard core alone).
    Zero,
    /// `V2 = amplitude · exp(−|h|²/(2 width²))` (isotropic; negative amplitude = attraction).
    Gaussian {
        /// Height at h = 0 (k_B T).
        amplitude: f64,
        /// Width (height units).
        width: f64,
    },
    /// `V2 = amplitude · exp(−(h·e1)²/(2 w1²) − (h·e2)²/(2 w2²))`, `e1 = (cos θ, sin θ)`:
    /// anisotropic Gaussian, for tests of orientation.
    AnisotropicGaussian {
        /// Height at h = 0.
        amplitude: f64,
        /// Width along e1.
        w1: f64,
        /// Width along e2 ⟂ e1.
        w2: f64,
        /// Angle of e1 from the h_x axis (radians).
        theta: f64,
    },
    /// Bilinear table.
    Table(Table),
}

/// `Shape` with its constants precomputed for the hot loop.
#[derive(Debug, Clone, PartialEq)]
enum Kernel {
    Zero,
    Gaussian {
        amplitude: f64,
        k: f64,
    },
    /// `kmin = min(k1, k2)`: the exponent is at most `−kmin·|h|²`.
    Anisotropic {
        amplitude: f64,
        c: f64,
        s: f64,
        k1: f64,
        k2: f64,
        kmin: f64,
    },
    Table(Table),
}

impl Kernel {
    fn of(shape: &Shape) -> Kernel {
        match shape {
            Shape::Zero => Kernel::Zero,
            Shape::Gaussian { amplitude, width } => {
                Kernel::Gaussian { amplitude: *amplitude, k: 0.5 / (width * width) }
            }
            Shape::AnisotropicGaussian { amplitude, w1, w2, theta } => {
                let (s, c) = theta.sin_cos();
                let (k1, k2) = (0.5 / (w1 * w1), 0.5 / (w2 * w2));
                Kernel::Anisotropic { amplitude: *amplitude, c, s, k1, k2, kmin: k1.min(k2) }
            }
            Shape::Table(t) => Kernel::Table(t.clone()),
        }
    }

    /// `V2(h)`; the Gaussians skip `exp` where it underflows to exactly zero (bit-identical).
    #[inline]
    fn eval(&self, h: Vec2, r2: f64) -> f64 {
        match self {
            Kernel::Zero => 0.0,
            Kernel::Gaussian { amplitude, k } => {
                let x = -k * r2;
                if x < EXP_UNDERFLOW { 0.0 } else { amplitude * x.exp() }
            }
            Kernel::Anisotropic { amplitude, c, s, k1, k2, kmin } => {
                // k1 a² + k2 b² ≥ kmin (a² + b²) = kmin r2 up to round-off (margin 0.87 in the
                // exponent), so beyond this the exponential below is exactly 0.
                if -kmin * r2 < EXP_UNDERFLOW - 1.0 {
                    return 0.0;
                }
                let a = h.x * c + h.y * s;
                let b = -h.x * s + h.y * c;
                let x = -k1 * a * a - k2 * b * b;
                if x < EXP_UNDERFLOW { 0.0 } else { amplitude * x.exp() }
            }
            Kernel::Table(t) => t.eval(h),
        }
    }
}

/// The full pair potential (Eq. 23) with its truncation range, an optional hard wall
/// (`V = V_CAP` for `|h| < wall`: a core taken from the data's smallest separations) and an
/// optional compiled table for the hot loop ([`Potential::compile`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Potential {
    shape: Shape,
    kernel: Kernel,
    hard_core: Option<f64>,
    fermi: Option<(f64, f64)>,
    range: f64,
    range2: f64,
    wall: Option<f64>,
    wall2: f64,
    compiled: Option<Compiled>,
}

/// Default levels of [`Potential::compile`]: `(extent, spacing)` = (0.4, 0.01), (2, 0.025),
/// (range, 0.1), clipped to the range (the finest level that reaches the range is the last).
pub fn default_levels(range: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (e, d) in [(0.4, 0.01), (2.0, 0.025)] {
        if e < range {
            out.push((e, d));
        } else {
            out.push((range, d));
            return out;
        }
    }
    out.push((range, 0.1));
    out
}

/// Largest number of table nodes of a compiled potential (all levels): 2^23 (64 MiB).
pub const MAX_COMPILED_NODES: usize = 1 << 23;

impl Potential {
    /// `shape` plus an optional hard core `h_HC` (Eq. 22), an optional Fermi cut-off
    /// `(h_CO, steepness)` (Eq. 23), truncated at `range` (`V = 0` for `|h| ≥ range`; `range = 0`
    /// only for the ideal gas, no core and `Shape::Zero`).
    pub fn new(shape: Shape, hard_core: Option<f64>, fermi: Option<(f64, f64)>, range: f64) -> Result<Potential> {
        if let Some(h) = hard_core {
            check_positive("h_hc", h)?;
        }
        if let Some((h, k)) = fermi {
            check_positive("h_co", h)?;
            check_positive("steepness", k)?;
        }
        match &shape {
            Shape::Gaussian { amplitude, width } => {
                crate::error::check_open("amplitude", *amplitude, -1e6, 1e6)?;
                check_positive("width", *width)?;
            }
            Shape::AnisotropicGaussian { amplitude, w1, w2, theta } => {
                crate::error::check_open("amplitude", *amplitude, -1e6, 1e6)?;
                check_positive("w1", *w1)?;
                check_positive("w2", *w2)?;
                crate::error::check_open("theta", *theta, -1e6, 1e6)?;
            }
            _ => {}
        }
        let ideal = matches!(shape, Shape::Zero) && hard_core.is_none();
        if !(range.is_finite() && (range > 0.0 || (ideal && range == 0.0))) {
            return Err(crate::error::VertexGasError::OutOfRange {
                name: "range",
                value: range,
                allowed: "0 < range < inf (range = 0 only for the ideal gas)".into(),
            });
        }
        Ok(Potential {
            kernel: Kernel::of(&shape),
            shape,
            hard_core,
            fermi,
            range,
            range2: range * range,
            wall: None,
            wall2: 0.0,
            compiled: None,
        })
    }

    /// The ideal gas `V = 0` (range 0).
    pub fn zero() -> Potential {
        Potential {
            shape: Shape::Zero,
            kernel: Kernel::Zero,
            hard_core: None,
            fermi: None,
            range: 0.0,
            range2: 0.0,
            wall: None,
            wall2: 0.0,
            compiled: None,
        }
    }

    /// The same potential with a hard wall: `V = V_CAP` (an excluded pair) for `|h| < wall`,
    /// `0 < wall < range`. (A core consistent with the data: below the smallest separation the
    /// data's configurations show, so that they keep a finite energy.) Drops a compiled table.
    pub fn with_wall(mut self, wall: f64) -> Result<Potential> {
        crate::error::check_open("wall", wall, 0.0, self.range.max(0.0))?;
        self.wall = Some(wall);
        self.wall2 = wall * wall;
        self.compiled = None;
        Ok(self)
    }

    /// The hard-wall radius, if any.
    pub fn wall(&self) -> Option<f64> {
        self.wall
    }

    /// The compiled table, if any.
    pub fn compiled(&self) -> Option<&Compiled> {
        self.compiled.as_ref()
    }

    /// The same potential with a compiled table ([`Compiled`]) on `levels` = `(extent, spacing)`
    /// (extents increasing, the last ≥ the range; [`default_levels`]): the hot loop then reads
    /// the table instead of evaluating `exp` and `sqrt`. Nodes are aligned with a tabulated V2's
    /// nodes, so a table without hard core and cut-off is reproduced exactly (to rounding); with
    /// the hard core (Eq. 22) the exact form is kept below `10 h_HC + √2·dx₀` (dx₀ the finest
    /// spacing), where its curvature is too large for the finest grid; the Fermi factor (Eq. 23)
    /// is interpolated (error ≤ (dx²/8)·k²/4·|V2 + V_HC|, `k` the steepness).
    pub fn compile(&self, levels: &[(f64, f64)]) -> Result<Potential> {
        if self.range == 0.0 {
            return Ok(self.clone());
        }
        if levels.is_empty() {
            return Err(crate::error::VertexGasError::Shape {
                name: "levels",
                detail: "need at least one (extent, spacing) level".into(),
            });
        }
        let mut last = 0.0;
        for &(e, d) in levels {
            check_positive("level spacing", d)?;
            if !(e > last && e.is_finite()) {
                return Err(crate::error::VertexGasError::Shape {
                    name: "levels",
                    detail: format!("extents must increase: {levels:?}"),
                });
            }
            last = e;
        }
        if last < self.range {
            return Err(crate::error::VertexGasError::Shape {
                name: "levels",
                detail: format!("the last extent {last} must reach the range {}", self.range),
            });
        }
        let nodes: f64 = levels.iter().map(|&(e, d)| ((2.0 * e) / d + 4.0).powi(2)).sum();
        if nodes > MAX_COMPILED_NODES as f64 {
            return Err(crate::error::VertexGasError::CountOutOfRange {
                name: "compiled table nodes",
                value: nodes as usize,
                allowed: format!("<= {MAX_COMPILED_NODES} (coarser levels)"),
            });
        }
        let align = match &self.shape {
            Shape::Table(t) => Some(t.grid()),
            _ => None,
        };
        let finest = levels.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
        let inner = self.hard_core.map_or(0.0, |hc| 10.0 * hc + std::f64::consts::SQRT_2 * finest);
        let plain = Potential { wall: None, wall2: 0.0, compiled: None, ..self.clone() };
        let f = |h: Vec2| plain.eval_exact(h, h.norm_squared());
        let c = Compiled::build(&f, levels, align, inner);
        Ok(Potential { compiled: Some(c), ..self.clone() })
    }

    /// The anisotropic part V2.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }
    /// The hard-core length h_HC (Eq. 22), if any.
    pub fn hard_core(&self) -> Option<f64> {
        self.hard_core
    }
    /// The Fermi cut-off (h_CO, steepness) (Eq. 23), if any.
    pub fn fermi(&self) -> Option<(f64, f64)> {
        self.fermi
    }

    /// The truncation range: `V(h) = 0` for `|h| ≥ range`.
    pub fn range(&self) -> f64 {
        self.range
    }

    /// The pair energy `V(h)` (k_B T) of a pair at separation `h = h_j − h_i` (minimum image):
    /// 0 beyond the range, `V_CAP` inside the wall, the compiled table where there is one (and
    /// `|h|` is beyond its inner radius), else the exact form.
    #[inline(always)]
    pub fn eval(&self, h: Vec2) -> f64 {
        let r2 = h.norm_squared();
        if r2 >= self.range2 {
            return 0.0;
        }
        if r2 < self.wall2 {
            return V_CAP;
        }
        if let Some(c) = &self.compiled {
            if r2 >= c.inner2 {
                return c.eval(h, r2);
            }
        }
        self.eval_exact(h, r2)
    }

    /// `Σ_q [V(h_q − d) − V(h_q)]` over the separations `h_q = (hx[q], hy[q])`, added in the
    /// order of `q` (as `acc += V(h_q − d) − V(h_q)`): the energy change of a trial move `d` of
    /// one vertex against the neighbours at `h_q`, `2·len` evaluations of V.
    ///
    /// Bit for bit the same as the loop over [`Potential::eval`] (tested): the same
    /// value of every V (same tests in the same order: range, wall, compiled table beyond its
    /// inner radius, exact form), the same order of the sum. It only hoists out of the loop
    /// what `eval` decides per pair: whether there is a table, and the kind of V2.
    #[inline]
    pub fn sum_delta(&self, hx: &[f64], hy: &[f64], d: Vec2) -> f64 {
        let n = hx.len().min(hy.len());
        let (hx, hy) = (&hx[..n], &hy[..n]);
        let mut acc = 0.0;
        match &self.compiled {
            Some(c) => {
                let (inner2, hot) = (c.inner2, c.hot());
                // The common case in one test: `lo ≤ |h|² < range²` is exactly the set where
                // `eval_compiled` takes the outer level (not beyond the range, not inside the
                // wall, `≥ split` and `≥ inner2`).
                let lo = hot.split.max(inner2).max(self.wall2);
                let range2 = self.range2;
                #[inline(always)]
                fn v(
                    p: &Potential,
                    c: &Compiled,
                    hot: compiled::Hot<'_>,
                    (lo, inner2, range2): (f64, f64, f64),
                    h: Vec2,
                ) -> f64 {
                    let r2 = h.norm_squared();
                    if r2 >= lo && r2 < range2 {
                        // SAFETY: r2 < range² ≤ the last extent² (checked by `compile`).
                        unsafe { hot.outer.eval(h) }
                    } else {
                        p.eval_compiled(c, hot, inner2, h)
                    }
                }
                let lims = (lo, inner2, range2);
                #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
                {
                    use std::arch::x86_64::{
                        _mm_and_pd, _mm_cmpge_pd, _mm_cmplt_pd, _mm_cvtsd_f64, _mm_movemask_pd, _mm_set_pd,
                        _mm_set1_pd, _mm_unpackhi_pd,
                    };
                    // Lane 0 the new separation h − d, lane 1 the old one h − 0 = h (exact).
                    // SAFETY: SSE2 is enabled (cfg); the intrinsics touch no memory.
                    let (dx, dy, vlo, vr2) =
                        unsafe { (_mm_set_pd(0.0, d.x), _mm_set_pd(0.0, d.y), _mm_set1_pd(lo), _mm_set1_pd(range2)) };
                    for q in 0..n {
                        // SAFETY: as above; `eval_lanes` is called only when both lanes have
                        // lo ≤ |h|² < range² ≤ the last extent² (checked by `compile`).
                        let fast = unsafe {
                            let x = std::arch::x86_64::_mm_sub_pd(_mm_set1_pd(hx[q]), dx);
                            let y = std::arch::x86_64::_mm_sub_pd(_mm_set1_pd(hy[q]), dy);
                            let r2 = std::arch::x86_64::_mm_add_pd(
                                std::arch::x86_64::_mm_mul_pd(x, x),
                                std::arch::x86_64::_mm_mul_pd(y, y),
                            );
                            if _mm_movemask_pd(_mm_and_pd(_mm_cmpge_pd(r2, vlo), _mm_cmplt_pd(r2, vr2))) == 3 {
                                let v = hot.outer.eval_lanes(x, y);
                                Some(_mm_cvtsd_f64(v) - _mm_cvtsd_f64(_mm_unpackhi_pd(v, v)))
                            } else {
                                None
                            }
                        };
                        acc += match fast {
                            Some(delta) => delta,
                            None => {
                                let h_old = Vec2::new(hx[q], hy[q]);
                                v(self, c, hot, lims, h_old - d) - v(self, c, hot, lims, h_old)
                            }
                        };
                    }
                }
                #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
                for q in 0..n {
                    let h_old = Vec2::new(hx[q], hy[q]);
                    let new = v(self, c, hot, lims, h_old - d);
                    let old = v(self, c, hot, lims, h_old);
                    acc += new - old;
                }
            }
            None => {
                for q in 0..n {
                    let h_old = Vec2::new(hx[q], hy[q]);
                    let new = self.eval_plain(h_old - d);
                    let old = self.eval_plain(h_old);
                    acc += new - old;
                }
            }
        }
        acc
    }

    /// [`Potential::eval`] with the compiled table `c` (its `hot` view and `inner2` hoisted):
    /// range, wall, the table beyond the inner radius (outermost level first, as
    /// `Compiled::eval`), else the exact form.
    #[inline(always)]
    fn eval_compiled(&self, c: &Compiled, hot: compiled::Hot<'_>, inner2: f64, h: Vec2) -> f64 {
        let r2 = h.norm_squared();
        if r2 >= self.range2 {
            0.0
        } else if r2 < self.wall2 {
            V_CAP
        } else if r2 >= hot.split && r2 >= inner2 {
            // SAFETY: r2 < range² ≤ the last extent² (checked by `compile`).
            unsafe { hot.outer.eval(h) }
        } else if r2 >= inner2 {
            // SAFETY: as above; `inner_level` picks a level whose disc holds r2, else the last.
            unsafe { c.inner_level(r2).eval(h) }
        } else {
            self.eval_exact(h, r2)
        }
    }

    /// [`Potential::eval`] without a compiled table.
    #[inline(always)]
    fn eval_plain(&self, h: Vec2) -> f64 {
        let r2 = h.norm_squared();
        if r2 >= self.range2 {
            0.0
        } else if r2 < self.wall2 {
            V_CAP
        } else {
            self.eval_exact(h, r2)
        }
    }

    /// The exact form `F(|h|)[V2(h) + V_HC(|h|)]` capped at `V_CAP` (no range, wall or table).
    #[inline]
    pub fn eval_exact(&self, h: Vec2, r2: f64) -> f64 {
        let mut v = self.kernel.eval(h, r2);
        if let Some(hc) = self.hard_core {
            v += hard_core(hc * hc / r2);
        }
        if let Some((hco, k)) = self.fermi {
            v /= 1.0 + (k * (r2.sqrt() - hco)).exp();
        }
        v.min(V_CAP)
    }
}

/// `V_HC = exp(x) − 1` of Eq. 22 at `x = (h_HC/|h|)²`, capped at [`V_CAP`]. Below
/// [`SERIES_MAX`] a five-term Taylor series replaces `exp_m1` (the remainder `x⁶/720` is below
/// 1.4e-18·x there, far under half an ulp, so the two agree to rounding, ≤ 2 ulp — tested); it is
/// ~10× cheaper and covers all but the closest pairs (|h| > 32 h_HC).
#[inline]
fn hard_core(x: f64) -> f64 {
    if x < SERIES_MAX {
        x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (1.0 / 120.0)))))
    } else if x > 27.7 {
        V_CAP
    } else {
        x.exp_m1()
    }
}

/// Largest `x` of the series branch of [`hard_core`].
const SERIES_MAX: f64 = 1e-3;

#[cfg(test)]
mod tests {
    use super::*;

    /// The series branch of the hard core equals `exp_m1` to 2 ulp over its whole range, and
    /// the two branches meet continuously at the switch.
    #[test]
    fn hard_core_series_equals_exp_m1() {
        let mut x = 1e-300;
        while x < SERIES_MAX {
            let (a, b) = (hard_core(x), x.exp_m1());
            assert!((a - b).abs() <= 2.0 * f64::EPSILON * b, "x = {x}: {a} vs {b}");
            x *= 1.01;
        }
        let below = hard_core(SERIES_MAX * (1.0 - 1e-15));
        let above = hard_core(SERIES_MAX);
        assert!((above - below).abs() <= 1e-14 * above);
        assert_eq!(hard_core(30.0), V_CAP);
    }

    /// The underflow shortcut of the Gaussian kernels changes no value: equal (==) to the same
    /// formula without it at every distance, including the band where `exp` is subnormal.
    #[test]
    fn kernel_shortcut_equals_the_plain_formula() {
        let shapes = [
            Shape::Gaussian { amplitude: -2.0, width: 0.1 },
            Shape::AnisotropicGaussian { amplitude: -2.0, w1: 0.15, w2: 0.06, theta: 0.6 },
        ];
        for shape in shapes {
            let kernel = Kernel::of(&shape);
            for n in 0..20000 {
                let r = n as f64 * 5e-4;
                let phi = n as f64 * 0.7311;
                let h = Vec2::new(r * phi.cos(), r * phi.sin());
                let plain = match &shape {
                    Shape::Gaussian { amplitude, width } => {
                        amplitude * (-(0.5 / (width * width)) * h.norm_squared()).exp()
                    }
                    Shape::AnisotropicGaussian { amplitude, w1, w2, theta } => {
                        let (s, c) = theta.sin_cos();
                        let a = h.x * c + h.y * s;
                        let b = -h.x * s + h.y * c;
                        amplitude * (-(0.5 / (w1 * w1)) * a * a - (0.5 / (w2 * w2)) * b * b).exp()
                    }
                    _ => unreachable!(),
                };
                let fast = kernel.eval(h, h.norm_squared());
                assert_eq!(fast, plain, "r = {r}");
            }
        }
    }
}
