//! The periodic parallelogram [`Cell`]: wrapping and the exact minimum image.

use crate::error::CellError;
use nalgebra::{Matrix2, Vector2};

/// A Cartesian 2D vector (length units of the caller).
pub type Vec2 = Vector2<f64>;

/// A periodic parallelogram spanned by the lattice vectors `a` and `b`.
///
/// Image offsets `[n_a, n_b]` always refer to `a` and `b` as given (not to the internally reduced
/// basis): the image of a point `x` with offset `n` is `x + n_a a + n_b b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    a: Vec2,
    b: Vec2,
    /// Columns a, b.
    basis: Matrix2<f64>,
    basis_inv: Matrix2<f64>,
    /// Lagrange–Gauss reduced basis (columns), `reduced = basis · unimodular`.
    reduced: Matrix2<f64>,
    reduced_inv: Matrix2<f64>,
    /// Integer change of basis: reduced offsets m map to user offsets `unimodular · m`.
    unimodular: [[i64; 2]; 2],
    area: f64,
}

fn check_finite(name: &'static str, v: f64) -> Result<(), CellError> {
    if v.is_finite() { Ok(()) } else { Err(CellError::NonFinite { name, value: v }) }
}

fn cross(u: &Vec2, v: &Vec2) -> f64 {
    u.x * v.y - u.y * v.x
}

impl Cell {
    /// A cell from its two lattice vectors (any orientation; the area is `|a × b|`).
    ///
    /// Errors: non-finite components, or `|a × b| ≤ 1e-12 |a| |b|` (zero area).
    pub fn new(a: Vec2, b: Vec2) -> Result<Cell, CellError> {
        check_finite("a.x", a.x)?;
        check_finite("a.y", a.y)?;
        check_finite("b.x", b.x)?;
        check_finite("b.y", b.y)?;
        let signed = cross(&a, &b);
        if !(signed.abs() > 1e-12 * a.norm() * b.norm()) || signed == 0.0 {
            return Err(CellError::ZeroArea { area: signed });
        }
        let basis = Matrix2::from_columns(&[a, b]);
        let basis_inv = basis.try_inverse().ok_or(CellError::ZeroArea { area: signed })?;
        // Lagrange–Gauss reduction with integer bookkeeping.
        let (mut u, mut v) = (a, b);
        let (mut cu, mut cv) = ([1i64, 0], [0i64, 1]);
        for _ in 0..10_000 {
            if u.norm_squared() > v.norm_squared() {
                std::mem::swap(&mut u, &mut v);
                std::mem::swap(&mut cu, &mut cv);
            }
            let m = (u.dot(&v) / u.norm_squared()).round();
            if m == 0.0 {
                break;
            }
            let w = v - m * u;
            // At a tie (|u·v| = |u|²/2) the step does not shorten v: the basis is reduced.
            if w.norm_squared() >= v.norm_squared() {
                break;
            }
            v = w;
            let mi = m as i64;
            cv = [cv[0] - mi * cu[0], cv[1] - mi * cu[1]];
        }
        let reduced = Matrix2::from_columns(&[u, v]);
        let reduced_inv = reduced.try_inverse().ok_or(CellError::ZeroArea { area: signed })?;
        Ok(Cell {
            a,
            b,
            basis,
            basis_inv,
            reduced,
            reduced_inv,
            unimodular: [[cu[0], cv[0]], [cu[1], cv[1]]],
            area: signed.abs(),
        })
    }

    /// The Lees–Edwards box: `a = (Lx, 0)`, `b = (Δ, Ly)` with `Δ = strain · Ly mod Lx`, in
    /// `[0, Lx)`. `strain` is the accumulated shear strain γ (dimensionless).
    pub fn lees_edwards(lx: f64, ly: f64, strain: f64) -> Result<Cell, CellError> {
        check_finite("lx", lx)?;
        check_finite("ly", ly)?;
        check_finite("strain", strain)?;
        if !(lx > 0.0) {
            return Err(CellError::NotPositive { name: "lx", value: lx });
        }
        if !(ly > 0.0) {
            return Err(CellError::NotPositive { name: "ly", value: ly });
        }
        let delta = (strain * ly).rem_euclid(lx);
        let delta = if delta >= lx { 0.0 } else { delta };
        Cell::new(Vec2::new(lx, 0.0), Vec2::new(delta, ly))
    }

    /// The force-space box spanned by the columns `Γx = (Γxx, Γyx)` and `Γy = (Γxy, Γyy)` of Γ
    /// (heights in units of the mean edge force).
    pub fn from_gamma(gamma_x: Vec2, gamma_y: Vec2) -> Result<Cell, CellError> {
        Cell::new(gamma_x, gamma_y)
    }

    /// The first lattice vector as given.
    pub fn a(&self) -> Vec2 {
        self.a
    }
    /// The second lattice vector as given.
    pub fn b(&self) -> Vec2 {
        self.b
    }
    /// The Lagrange–Gauss reduced basis (shortest, then next shortest lattice vector).
    pub fn reduced_basis(&self) -> (Vec2, Vec2) {
        (self.reduced.column(0).into(), self.reduced.column(1).into())
    }
    /// The area `|a × b|`.
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Perpendicular widths of the cell (distance between opposite sides) in the reduced
    /// basis: `[area/|b_r|, area/|a_r|]`.
    pub fn widths(&self) -> [f64; 2] {
        let (u, v) = self.reduced_basis();
        [self.area / v.norm(), self.area / u.norm()]
    }

    /// Half the smallest perpendicular width: the largest cut-off for which no point sees two
    /// images of another (and cell lists are valid).
    pub fn max_cutoff(&self) -> f64 {
        let w = self.widths();
        0.5 * w[0].min(w[1])
    }

    /// Fractional coordinates `s` with `r = s_a a + s_b b`.
    pub fn to_fractional(&self, r: Vec2) -> Vec2 {
        self.basis_inv * r
    }
    /// Cartesian point of fractional coordinates `s`.
    pub fn to_cartesian(&self, s: Vec2) -> Vec2 {
        self.basis * s
    }

    /// Fractional coordinates in the reduced basis (used by the cell lists).
    pub(crate) fn to_reduced_fractional(&self, r: Vec2) -> Vec2 {
        self.reduced_inv * r
    }
    pub(crate) fn reduced_to_cartesian(&self, m: Vec2) -> Vec2 {
        self.reduced * m
    }
    /// User offsets `[n_a, n_b]` of reduced-basis offsets `m`.
    pub(crate) fn user_offset(&self, m: [i64; 2]) -> [i32; 2] {
        let u = &self.unimodular;
        [(u[0][0] * m[0] + u[0][1] * m[1]) as i32, (u[1][0] * m[0] + u[1][1] * m[1]) as i32]
    }

    /// Wraps `r` into the parallelogram `{s_a a + s_b b : 0 ≤ s < 1}`.
    /// Returns the wrapped point and the offset `n` with `wrapped = r + n_a a + n_b b`.
    pub fn wrap(&self, r: Vec2) -> (Vec2, [i32; 2]) {
        let s = self.to_fractional(r);
        let n = [-s.x.floor(), -s.y.floor()];
        let mut w = r + n[0] * self.a + n[1] * self.b;
        let mut off = [n[0] as i32, n[1] as i32];
        // Round-off can leave s == 1 exactly: fold it back to 0.
        let s2 = self.to_fractional(w);
        if s2.x >= 1.0 {
            w -= self.a;
            off[0] -= 1;
        }
        if s2.y >= 1.0 {
            w -= self.b;
            off[1] -= 1;
        }
        (w, off)
    }

    /// Wraps `r` into the box aligned with `a`: first along `b` so that the coordinate across
    /// `a` lies in `[0, |b⊥|)`, then along `a` into `[0, |a|)`. For the Lees–Edwards cell this is
    /// the rectangle `[0, Lx) × [0, Ly)`: a point crossing `y = Ly` re-enters at `y − Ly`,
    /// `x − Δ` (offset `n_b = −1`, x velocity jump `n_b γ̇ Ly`).
    pub fn wrap_box(&self, r: Vec2) -> (Vec2, [i32; 2]) {
        let s = self.to_fractional(r);
        let nb = -s.y.floor();
        let mut w = r + nb * self.b;
        let ahat = self.a / self.a.norm();
        let na = -(w.dot(&ahat) / self.a.norm()).floor();
        w += na * self.a;
        let mut off = [na as i32, nb as i32];
        if w.dot(&ahat) >= self.a.norm() {
            w -= self.a;
            off[0] -= 1;
        }
        (w, off)
    }

    /// The exact minimum image of a difference `d = x_j − x_i`: the shortest `d + n_a a + n_b b`
    /// over all integers, and the offset `n`. Exact for every cell shape. Ties (images of equal
    /// length to 1e-12 relative, e.g. `d` exactly half a box) go to the image with the shortest
    /// shift `|n_a a + n_b b|`, which makes the map odd: `minimum_image(−d) = −minimum_image(d)`,
    /// so a pair gives opposite vectors seen from either end.
    pub fn minimum_image(&self, d: Vec2) -> (Vec2, [i32; 2]) {
        let t = self.to_reduced_fractional(d);
        let (r0, r1) = (t.x.round(), t.y.round());
        let mut best = d;
        let mut best_m = [0i64, 0];
        let mut best_n2 = f64::INFINITY;
        let mut best_shift = f64::INFINITY;
        for da in -1..=1 {
            for db in -1..=1 {
                let m = Vec2::new(-(r0 + da as f64), -(r1 + db as f64));
                let shift = self.reduced_to_cartesian(m);
                let c = d + shift;
                let n2 = c.norm_squared();
                let tie = (n2 - best_n2).abs() <= 1e-12 * n2.max(best_n2);
                let s2 = shift.norm_squared();
                if (n2 < best_n2 && !tie) || (tie && s2 < best_shift) {
                    best_n2 = n2;
                    best = c;
                    best_m = [m.x as i64, m.y as i64];
                    best_shift = s2;
                }
            }
        }
        (best, self.user_offset(best_m))
    }

    /// Minimum image by brute force in the user basis: all offsets within `±k` of the rounded
    /// fractional coordinates. The test oracle of [`Cell::minimum_image`]; returns `None` when
    /// `k < 0`.
    pub fn minimum_image_brute_force(&self, d: Vec2, k: i32) -> Option<(Vec2, [i32; 2])> {
        if k < 0 {
            return None;
        }
        let s = self.to_fractional(d);
        let (c0, c1) = (-s.x.round() as i32, -s.y.round() as i32);
        let mut best: Option<(Vec2, [i32; 2])> = None;
        for na in (c0 - k)..=(c0 + k) {
            for nb in (c1 - k)..=(c1 + k) {
                let c = d + na as f64 * self.a + nb as f64 * self.b;
                if best.as_ref().is_none_or(|(bc, _)| c.norm_squared() < bc.norm_squared()) {
                    best = Some((c, [na, nb]));
                }
            }
        }
        best
    }
}
