//! The force-space box of the vertex gas at 𝒩1 = 0 (spec force-space.md §4, docs/conventions.md).
//!
//! `Γ(μ) = [[−σ, −σ/μ], [σ/μ, σ]]` is a 2×2 matrix whose **columns** are the height-space
//! lattice vectors `Γx = (−σ, σ/μ)` and `Γy = (−σ/μ, σ)`; a vertex at scaled coordinates `s ∈ [0, 1)²` sits at
//! `h = Γ s` (supplement Eq. 25); the area is `A = σ²(1/μ² − 1)` (Eq. 16), defined for
//! `0 < μ < 1`. Heights are in units of the mean edge force of the tilings.
//!
//! Internally a vertex is stored by its fractional coordinates `t` in the Lagrange–Gauss reduced
//! basis `R` of the lattice (`h = R t`): rounding `t_j − t_i` gives the exact minimum image of any
//! pair closer than half the smallest width of the box, which is all the energy needs.

use crate::error::{Result, VertexGasError, check_open, check_positive};
use forcespace_cell::{Cell, Vec2};
use nalgebra::Matrix2;

/// The box matrix `Γ(μ) = [[−σ, −σ/μ], [σ/μ, σ]]` (columns `Γx = (−σ, σ/μ)`,
/// `Γy = (−σ/μ, σ)`; docs/conventions.md), supplement Eq. 25 at 𝒩1 = 0.
pub fn gamma_box(mu: f64, sigma: f64) -> Result<Matrix2<f64>> {
    check_open("mu", mu, 0.0, 1.0)?;
    check_positive("sigma", sigma)?;
    Ok(Matrix2::new(-sigma, -sigma / mu, sigma / mu, sigma))
}

/// The area `A(μ) = σ²(1/μ² − 1)` of the box (Eq. 16).
pub fn area(mu: f64, sigma: f64) -> f64 {
    sigma * sigma * (1.0 / (mu * mu) - 1.0)
}

/// `|dA/dμ| = 2σ²/μ³`, the Jacobian of the map μ → A (the ensemble measure is dA).
pub fn darea_dmu_abs(mu: f64, sigma: f64) -> f64 {
    2.0 * sigma * sigma / (mu * mu * mu)
}

/// The inverse of [`area`]: `μ(A) = 1/√(1 + A/σ²)`.
pub fn mu_of_area(a: f64, sigma: f64) -> f64 {
    1.0 / (1.0 + a / (sigma * sigma)).sqrt()
}

/// The box `Γ(μ)` with its reduced basis, ready for minimum images and cell grids.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceBox {
    mu: f64,
    sigma: f64,
    gamma: Matrix2<f64>,
    gamma_inv: Matrix2<f64>,
    /// Reduced basis (columns) and its inverse.
    red: Matrix2<f64>,
    red_inv: Matrix2<f64>,
    area: f64,
    widths: [f64; 2],
}

/// Lagrange–Gauss reduction of the basis `(a, b)`: returns `(u, v)` with `|u| ≤ |v|` and
/// `|u·v| ≤ |u|²/2`, spanning the same lattice. Stops at ties (the box Γ(μ) is symmetric, so
/// `u·v = ±|u|²/2` exactly occurs; a reduction that rounds ties both ways would cycle).
///
/// Why not `forcespace_cell::Cell::reduced_basis`: both reduce the same lattice, but they part
/// at exactly those ties, and Γ(μ) sits on one for every μ above 2 − √3 (after `v ← v − u`,
/// `u·v = −|u|²/2` up to rounding). This rule applies the rounded step and stops when `v` is no
/// shorter than `u`; the cell's stops before a step that does not shorten `v`. The reduced
/// basis fixes the checkerboard of the sweeps, so switching would change every Monte Carlo
/// trajectory (checked: the two differ for about half of μ ∈ (0, 1)). One reduction for the
/// workspace needs this tie rule as an option of the cell crate.
pub fn lagrange_gauss(a: Vec2, b: Vec2) -> (Vec2, Vec2) {
    let (mut u, mut v) = if a.norm_squared() <= b.norm_squared() { (a, b) } else { (b, a) };
    for _ in 0..200 {
        let m = (u.dot(&v) / u.norm_squared()).round();
        v -= m * u;
        if v.norm_squared() >= u.norm_squared() {
            break;
        }
        std::mem::swap(&mut u, &mut v);
    }
    (u, v)
}

impl ForceBox {
    /// The box at shape parameter `mu ∈ (0, 1)` and `sigma > 0`.
    pub fn new(mu: f64, sigma: f64) -> Result<ForceBox> {
        let gamma = gamma_box(mu, sigma)?;
        let (u, v) = lagrange_gauss(gamma.column(0).into(), gamma.column(1).into());
        let red = Matrix2::from_columns(&[u, v]);
        let area = red.determinant().abs();
        if !(area > 0.0) {
            return Err(VertexGasError::OutOfRange {
                name: "mu",
                value: mu,
                allowed: "0 < mu < 1 (the box has zero area)".into(),
            });
        }
        let widths = [area / v.norm(), area / u.norm()];
        let gamma_inv = gamma.try_inverse().ok_or(VertexGasError::OutOfRange {
            name: "mu",
            value: mu,
            allowed: "0 < mu < 1 (the box has zero area)".into(),
        })?;
        let red_inv = red.try_inverse().ok_or(VertexGasError::OutOfRange {
            name: "mu",
            value: mu,
            allowed: "0 < mu < 1 (the box has zero area)".into(),
        })?;
        Ok(ForceBox { mu, sigma, gamma, gamma_inv, red, red_inv, area, widths })
    }

    /// The shape parameter μ.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// σ = Γyy = −Γxx.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
    /// Γ(μ) (columns Γx, Γy).
    pub fn gamma(&self) -> &Matrix2<f64> {
        &self.gamma
    }
    /// The periodic cell spanned by Γx, Γy (`forcespace_cell::Cell::from_gamma`; built on
    /// demand, for exact minimum images outside the hot loops).
    pub fn cell(&self) -> Result<Cell> {
        Ok(Cell::from_gamma(self.gamma.column(0).into(), self.gamma.column(1).into())?)
    }
    /// The reduced basis `(u, v)` (`|u| ≤ |v|`) of the lattice.
    pub fn reduced_basis(&self) -> (Vec2, Vec2) {
        (self.red.column(0).into(), self.red.column(1).into())
    }
    /// The area A(μ).
    pub fn area(&self) -> f64 {
        self.area
    }
    /// Perpendicular widths of the box along the two reduced fractional directions `t0`, `t1`.
    pub fn widths(&self) -> [f64; 2] {
        self.widths
    }
    /// The largest interaction range the box allows (half its smallest width).
    pub fn max_range(&self) -> f64 {
        0.5 * self.widths[0].min(self.widths[1])
    }
    /// Whether a potential of range `range` needs the image sum in this box (`range` above
    /// [`ForceBox::max_range`]: a pair may then interact through more than one image).
    #[inline]
    pub fn needs_images(&self, range: f64) -> bool {
        range > self.max_range()
    }
    /// The lattice vectors `L = a·u + b·v` (reduced basis, `(a, b)` integers, `(0, 0)` first, then
    /// `a` and `b` ascending) of every image within `reach` of a separation folded by
    /// [`ForceBox::image`] (reduced components in `[−½, ½]`): every `L` with
    /// `|L| ≤ reach + ρ`, `ρ = max(|u + v|, |u − v|)/2` the largest folded separation. The sum of
    /// `V(h + L)` over this list is the sum over all images of `h` within `reach`. Its length
    /// grows as `π (reach + ρ)² / A`: [`ForceBox::count_images`] first where that may be large.
    pub fn lattice_images(&self, reach: f64) -> Vec<Vec2> {
        let (u, v) = self.reduced_basis();
        let (na, nb, lim2) = self.image_bounds(reach);
        let mut out = vec![Vec2::zeros()];
        for a in -na..=na {
            for b in -nb..=nb {
                let l = u * a as f64 + v * b as f64;
                if (a, b) != (0, 0) && l.norm_squared() <= lim2 {
                    out.push(l);
                }
            }
        }
        out
    }
    /// The length [`ForceBox::lattice_images`] would have, without building it.
    pub fn count_images(&self, reach: f64) -> usize {
        let (u, v) = self.reduced_basis();
        let (na, nb, lim2) = self.image_bounds(reach);
        if (2 * na + 1).saturating_mul(2 * nb + 1) > 1 << 26 {
            return usize::MAX;
        }
        let mut n = 1;
        for a in -na..=na {
            for b in -nb..=nb {
                n += ((a, b) != (0, 0) && (u * a as f64 + v * b as f64).norm_squared() <= lim2) as usize;
            }
        }
        n
    }
    fn image_bounds(&self, reach: f64) -> (i64, i64, f64) {
        let (u, v) = self.reduced_basis();
        let rho = 0.5 * (u + v).norm().max((u - v).norm());
        let lim = (reach.max(0.0) + rho) * (1.0 + 1e-12);
        // |reduced component k| ≤ |h| / width_k.
        let bound = |w: f64| (lim / w).ceil().min(1e7) as i64;
        (bound(self.widths[0]), bound(self.widths[1]), lim * lim)
    }
    /// Cartesian height of reduced fractional coordinates `t`.
    #[inline]
    pub fn h_of_t(&self, t: Vec2) -> Vec2 {
        self.red * t
    }
    /// Reduced fractional coordinates of a Cartesian vector (not wrapped).
    #[inline]
    pub fn t_of_h(&self, h: Vec2) -> Vec2 {
        self.red_inv * h
    }
    /// Scaled coordinates `s ∈ [0, 1)²` (Eq. 25) of reduced coordinates `t`.
    pub fn s_of_t(&self, t: Vec2) -> Vec2 {
        wrap_unit(self.gamma_inv * (self.red * t))
    }
    /// Reduced coordinates `t ∈ [0, 1)²` of scaled coordinates `s`.
    pub fn t_of_s(&self, s: Vec2) -> Vec2 {
        wrap_unit(self.red_inv * (self.gamma * s))
    }
    /// The minimum image (Cartesian) of a reduced-coordinate difference `dt` of two wrapped
    /// positions (components in `(−1, 1)`), exact whenever the true minimum image is shorter
    /// than [`ForceBox::max_range`].
    #[inline]
    pub fn image(&self, dt: Vec2) -> Vec2 {
        self.red * Vec2::new(fold(dt.x), fold(dt.y))
    }
}

/// `x − round(x)` for `x ∈ (−1, 1)` (falls back to `round` outside).
#[inline]
fn fold(x: f64) -> f64 {
    if x > 0.5 {
        if x < 1.5 { x - 1.0 } else { x - x.round() }
    } else if x < -0.5 {
        if x > -1.5 { x + 1.0 } else { x - x.round() }
    } else {
        x
    }
}

/// Wraps each component into `[0, 1)`.
#[inline]
pub fn wrap_unit(t: Vec2) -> Vec2 {
    Vec2::new(wrap1(t.x), wrap1(t.y))
}

#[inline]
fn wrap1(x: f64) -> f64 {
    let w = x - x.floor();
    if w >= 1.0 { 0.0 } else { w }
}
