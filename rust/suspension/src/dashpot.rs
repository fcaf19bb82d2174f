//! The contact dashpot of LF_DEM's default contact model (spec §4 "Contact dashpot";
//! [`crate::params::Dashpot::Relaxation`]).
//!
//! While a pair is in contact (reduced gap `h ≤ 0`) its lubrication is replaced by a dashpot
//! with the pattern of the lubrication's leading terms and constant coefficients:
//! - normal: `XA` (prefactor `g1 = 2β²/(1+β)³`, no logarithmic term) with the singular factor
//!   `1/(h + δ)` replaced by `4 k_n t_r`; for equal spheres `XA11 = k_n t_r a`, so that the
//!   normal relaxation time of an isolated contact, `(a + 2 XA11)/(k_n ρ)`, tends to `t_r` when
//!   the dashpot dominates the one-body drag;
//! - tangential: `YA`, `YB`, `YC` with `ln(1/δ)`, the tangential lubrication at contact;
//! - no strain-driven terms (`XG`, `YG`, `YH`, `XM`, `YM` are zero): the dashpot resists the
//!   **total** relative motion of the pair, affine flow included. At γ̇ = 1 that adds the
//!   forcing `−K·q∞` to the rate-proportional right-hand side, with the affine velocities
//!   `q∞_i = (0, 0, Ω∞)`, `q∞_j = (d_y, 0, Ω∞)`, `Ω∞ = −1/2` (only relative motion matters:
//!   `XA12 = −XA11`, and likewise for YA and YB, so a uniform translation exerts no force).
//!
//! The dashpot's stress is the virial of its force (`−r_ij ⊗ F_ij`, F_ij the force of i on j),
//! its forces on i and j being equal and opposite. Units: resistances in 6πη0 (times powers of
//! `a`), `k_n` in F0/a, `t_r` in 6πη0a²/F0, so `4 k_n t_r` is dimensionless like `1/(h + δ)`.

use crate::pair::PairBlocks;
use crate::resistance::{PairResistance, Singular};
use forcespace_cell::Vec2;

/// Normal dashpot factor `4 k_n t_r` that takes the place of `1/(h + δ)` (dimensionless).
pub fn normal_factor(kn: f64, relaxation_time: f64) -> f64 {
    4.0 * kn * relaxation_time
}

/// The dashpot's resistance functions for radii `ai`, `aj` (in `a`), stiffness `kn` (F0/a),
/// relaxation time `relaxation_time` and lubrication regularisation `delta`. Arrays
/// `[11, 12, 21, 22]` as in [`PairResistance`]; the strain functions are zero.
pub fn relaxation_resistance(ai: f64, aj: f64, kn: f64, relaxation_time: f64, delta: f64) -> PairResistance {
    let log_l = if delta < 1.0 { (1.0 / delta).ln() } else { 0.0 };
    let full = PairResistance::new(ai, aj, Singular { l: normal_factor(kn, relaxation_time), log_l });
    PairResistance { xa: full.xa, ya: full.ya, yb: full.yb, yc: full.yc, ..Default::default() }
}

/// Force and torque `(Fx, Fy, T)` on i and on j of the dashpot `blocks` driven by the affine
/// flow at γ̇ = 1, for the pair separation `d = x_j − x_i` (minimum image, i → j): `−K·q∞`.
pub fn affine_forcing(blocks: &PairBlocks, d: Vec2) -> ([f64; 3], [f64; 3]) {
    let omega_inf = -0.5;
    let (fi, fj) = blocks.apply([0.0, 0.0, omega_inf], [d.y, 0.0, omega_inf]);
    (fi.map(|v| -v), fj.map(|v| -v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_spheres_normal_coefficient_is_kn_tr() {
        let r = relaxation_resistance(1.0, 1.0, 1e4, 1e-3, 1e-3);
        assert!((r.xa[0] - 10.0).abs() < 1e-12, "XA11 = {}", r.xa[0]);
        assert!((r.xa[1] + 10.0).abs() < 1e-12);
        assert!((r.ya[0] - (4.0 / 15.0) * 5.0 / 8.0 * (1e3f64).ln()).abs() < 1e-12);
        assert_eq!(r.xg, [0.0; 4]);
        assert_eq!(r.xm, [0.0; 4]);
    }

    #[test]
    fn uniform_translation_exerts_no_force() {
        let r = relaxation_resistance(1.0, 1.4, 2e3, 1e-3, 1e-3);
        let n = Vec2::new(0.6, 0.8);
        let b = PairBlocks::new(&r, n);
        let (fi, fj) = b.apply([0.3, -0.2, 0.0], [0.3, -0.2, 0.0]);
        for c in 0..3 {
            assert!(fi[c].abs() < 1e-12 && fj[c].abs() < 1e-12, "{fi:?} {fj:?}");
        }
    }

    #[test]
    fn affine_forcing_is_a_pair_force_resisting_the_strain() {
        // Pair along the compressional axis of the shear (n ∝ (1, −1)): the flow pushes the
        // spheres together, the dashpot pushes them apart (force on j along +n).
        let r = relaxation_resistance(1.0, 1.0, 1e4, 1e-3, 1e-3);
        let n = Vec2::new(1.0, -1.0) / 2f64.sqrt();
        let d = 2.0 * n;
        let (fi, fj) = affine_forcing(&PairBlocks::new(&r, n), d);
        assert!((fi[0] + fj[0]).abs() < 1e-12 && (fi[1] + fj[1]).abs() < 1e-12);
        let fjn = fj[0] * n.x + fj[1] * n.y;
        // −XA·(relative affine normal velocity) = −10·(n·(d_y, 0)) = −10·(−√2·(1/√2)) = 10.
        assert!((fjn - 10.0).abs() < 1e-9, "normal force on j {fjn}");
    }
}
