//! 2D pair blocks of the lubrication (and contact dashpot) resistance, the strain-driven forces
//! `R_FE : E` and the pair stresslets (spec §1).
//!
//! Degrees of freedom per particle: `q = (Ux, Uy, ω)` (ω = z component of the angular
//! velocity). Velocities here are **non-affine**: `U − U∞(x)`, `ω − Ω∞` with `U∞ = γ̇ y x̂`,
//! `Ω∞ = −γ̇/2`. `n` is the unit vector from i to j and `t = ẑ × n = (−n_y, n_x)`.
//! The hydrodynamic force and torque on the pair members are
//! `(F_i, T_i, F_j, T_j) = −K · (q_i, q_j) + γ̇ (F^E_i, T^E_i, F^E_j, T^E_j)` with the symmetric
//! 6×6 matrix `K` of [`PairBlocks`]. Stresses are returned as `[xx, xy, yy]` in the tensile-
//! positive convention (`σ = 2η0E + …`), in units of F0·a (divide by the area and multiply by 6π
//! for σ0); the stresslets are the 3D traceless ones (the `−I/3` of Jeffrey–Onishi included in
//! `xx` and `yy`).

use crate::params::RotationStresslet;
use crate::resistance::PairResistance;
use forcespace_cell::Vec2;

/// `E` at γ̇ = 1: `E = (x̂ŷ + ŷx̂)/2`.
fn e_dot(v: Vec2) -> Vec2 {
    Vec2::new(0.5 * v.y, 0.5 * v.x)
}

/// The 3×3 blocks of one pair: `kii`, `kij` (= `kji`ᵀ), `kjj`, row-major on `(Ux, Uy, ω)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairBlocks {
    /// Block of i with itself.
    pub kii: [[f64; 3]; 3],
    /// Block coupling the force/torque on i to the velocity of j.
    pub kij: [[f64; 3]; 3],
    /// Block of j with itself.
    pub kjj: [[f64; 3]; 3],
}

fn block(xa: f64, ya: f64, yb_f_wcol: f64, yb_t_urow: f64, yc: f64, n: Vec2) -> [[f64; 3]; 3] {
    let t = Vec2::new(-n.y, n.x);
    let m = |p: usize, q: usize| {
        let (np, nq) = (n[p], n[q]);
        let (tp, tq) = (t[p], t[q]);
        xa * np * nq + ya * tp * tq
    };
    [
        [m(0, 0), m(0, 1), -yb_f_wcol * t.x],
        [m(1, 0), m(1, 1), -yb_f_wcol * t.y],
        [-yb_t_urow * t.x, -yb_t_urow * t.y, yc],
    ]
}

impl PairBlocks {
    /// Blocks of the resistance `r` along the unit vector `n` (i → j):
    /// `R_UiUi = XA11 nn + YA11 tt`, `R_FiΩj = −YB21 t`, `R_ΩiUj = −YB12 tᵀ`, `R_ΩΩ = YC`.
    pub fn new(r: &PairResistance, n: Vec2) -> PairBlocks {
        PairBlocks {
            kii: block(r.xa[0], r.ya[0], r.yb[0], r.yb[0], r.yc[0], n),
            kij: block(r.xa[1], r.ya[1], r.yb[2], r.yb[1], r.yc[1], n),
            kjj: block(r.xa[3], r.ya[3], r.yb[3], r.yb[3], r.yc[3], n),
        }
    }

    /// `K · (qi, qj)`: the resistive force/torque on i and on j (minus the hydrodynamic ones).
    pub fn apply(&self, qi: [f64; 3], qj: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let mut fi = [0.0; 3];
        let mut fj = [0.0; 3];
        for p in 0..3 {
            for q in 0..3 {
                fi[p] += self.kii[p][q] * qi[q] + self.kij[p][q] * qj[q];
                fj[p] += self.kij[q][p] * qi[q] + self.kjj[p][q] * qj[q];
            }
        }
        (fi, fj)
    }
}

/// The sums of the strain coefficients that act on each member: force on i uses `11 + 21`,
/// on j `12 + 22` (`F^α = Σ_β G̃^{αβ} : E`).
fn on_i(c: &[f64; 4]) -> f64 {
    c[0] + c[2]
}
fn on_j(c: &[f64; 4]) -> f64 {
    c[1] + c[3]
}

/// Strain-driven force and torque at γ̇ = 1 on i and on j, `(Fx, Fy, T)`:
/// `F = (XG − 2YG)(n·E·n) n + 2YG E·n`, `T = −2YH ((E·n) × n)_z = 2YH t·(E·n)`.
pub fn strain_forces(r: &PairResistance, n: Vec2) -> ([f64; 3], [f64; 3]) {
    let en = e_dot(n);
    let nen = n.dot(&en);
    let t = Vec2::new(-n.y, n.x);
    let one = |xg: f64, yg: f64, yh: f64| {
        let f = (xg - 2.0 * yg) * nen * n + 2.0 * yg * en;
        [f.x, f.y, 2.0 * yh * t.dot(&en)]
    };
    (one(on_i(&r.xg), on_i(&r.yg), on_i(&r.yh)), one(on_j(&r.xg), on_j(&r.yg), on_j(&r.yh)))
}

/// `nn − I/3` (2D part) scaled by `c`, added to `s = [xx, xy, yy]`.
fn add_nn_traceless(s: &mut [f64; 3], n: Vec2, c: f64) {
    s[0] += c * (n.x * n.x - 1.0 / 3.0);
    s[1] += c * n.x * n.y;
    s[2] += c * (n.y * n.y - 1.0 / 3.0);
}

/// `u v + v u` scaled by `c`, added to `s`.
fn add_sym(s: &mut [f64; 3], u: Vec2, v: Vec2, c: f64) {
    s[0] += c * 2.0 * u.x * v.x;
    s[1] += c * (u.x * v.y + u.y * v.x);
    s[2] += c * 2.0 * u.y * v.y;
}

/// Pair stresslet from the imposed strain at γ̇ = 1 (`R_SE : E`), both members summed:
/// `S = Σ_α (3/2) XM_α (n·E·n)(nn − I/3) + YM_α [n(E·n) + (E·n)n − 2(n·E·n) nn]` with
/// `XM_i = XM11 + XM12`, `XM_j = XM21 + XM22`. Returns `[xx, xy, yy]` in F0·a.
pub fn strain_stresslet(r: &PairResistance, n: Vec2) -> [f64; 3] {
    let en = e_dot(n);
    let nen = n.dot(&en);
    let xm = r.xm.iter().sum::<f64>();
    let ym = r.ym.iter().sum::<f64>();
    let mut s = [0.0; 3];
    add_nn_traceless(&mut s, n, 1.5 * xm * nen);
    add_sym(&mut s, n, en, ym);
    add_sym(&mut s, n, n, -ym * nen);
    s
}

/// Pair stresslet produced by the non-affine velocities `qi`, `qj` (`−R_SU · q`), with
/// `R_SU = R_FEᵀ` (reciprocal theorem) when `rot` is [`RotationStresslet::Yh`]:
/// `S = −Σ_k [XG_k (n·U_k)(nn − I/3) + YG_k (nU_k + U_k n − 2(n·U_k) nn) + YH_k ω_k (tn + nt)]`;
/// with [`RotationStresslet::Ym`] the rotation term takes the YM functions instead (LF_DEM).
pub fn velocity_stresslet(r: &PairResistance, n: Vec2, qi: [f64; 3], qj: [f64; 3], rot: RotationStresslet) -> [f64; 3] {
    let t = Vec2::new(-n.y, n.x);
    let mut s = [0.0; 3];
    let rc = match rot {
        RotationStresslet::Yh => &r.yh,
        RotationStresslet::Ym => &r.ym,
    };
    for (q, xg, yg, yh) in [(qi, on_i(&r.xg), on_i(&r.yg), on_i(rc)), (qj, on_j(&r.xg), on_j(&r.yg), on_j(rc))] {
        let u = Vec2::new(q[0], q[1]);
        let nu = n.dot(&u);
        add_nn_traceless(&mut s, n, -xg * nu);
        add_sym(&mut s, n, u, -yg);
        add_sym(&mut s, n, n, yg * nu);
        add_sym(&mut s, t, n, -yh * q[2]);
    }
    s
}
