//! Frictional spring contacts (spec §4): normal spring, tangential stretch, Coulomb sliding.
//!
//! A contact exists while the reduced gap `h = 2r/ρ − 2 ≤ 0`. Normal spring: the force on i is
//! `−F_n n` with `F_n = k_n (ρ/2) δ`, δ = `(ρ/2)(−h)` the overlap length (spec §4: "k_n ρ/2 ·
//! overlap"; LF_DEM's `k_n (ρ/2)² (−h)`, checked against its output pair by pair), so the force
//! of i on j is `+F_n n`. (Until 2026-12-17 this was `k_n δ`, softer by ρ/2 = 1.2–1.4 for pairs
//! with a large sphere.) Tangential spring: the force **on i** is `F_t = k_t (ρ/2) ξ`, with the stretch `ξ`
//! (a length, in the tangent plane) advanced by the slip of j relative to i. Torques:
//! `T_i = a_i (n × F_t)_z = a_i F_t·t`, `T_j = a_j F_t·t`. Coulomb's law is applied to the spring
//! forces: if `|F_t| > μ_f F_n`, ξ is rescaled onto the cone and the contact slides.
//! The dashpot of a contact is the lubrication resistance frozen at `h = 0` (see
//! [`crate::resistance`]); it lives in the resistance matrix.

use forcespace_cell::Vec2;

/// Contact state codes (LF_DEM's, as in `forcespace.Snapshot.contact_state`).
pub mod state {
    /// No contact.
    pub const NONE: i8 = 0;
    /// Frictionless contact (μ_f = 0).
    pub const FRICTIONLESS: i8 = 1;
    /// Frictional, sticking.
    pub const STICKING: i8 = 2;
    /// Frictional, sliding (on the Coulomb cone).
    pub const SLIDING: i8 = 3;
}

/// Spring constants and friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Springs {
    /// Normal stiffness k_n (F0/a).
    pub kn: f64,
    /// Tangential stiffness k_t (F0/a).
    pub kt: f64,
    /// Friction coefficient μ_f (0: frictionless, no tangential spring).
    pub mu: f64,
}

/// The spring forces of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// `F_n ≥ 0` (F0): the force of i on j is `F_n n`.
    pub fn_mag: f64,
    /// Tangential force on i (F0); the force of i on j is `−ft`.
    pub ft: Vec2,
}

/// Projects the stretch `xi` onto the tangent plane of `n`, keeping its length (the rotation of
/// the stretch with the pair, done after the stretch is advanced and before n is used).
pub fn project(xi: Vec2, n: Vec2) -> Vec2 {
    let len = xi.norm();
    let p = xi - xi.dot(&n) * n;
    let pl = p.norm();
    if pl > 0.0 { p * (len / pl) } else { Vec2::zeros() }
}

/// Spring forces of a contact at reduced gap `h ≤ 0` with stretch `xi` (already in the tangent
/// plane). Applies Coulomb: returns the forces, the (possibly rescaled) stretch and the state.
pub fn forces(s: &Springs, rho: f64, h: f64, xi: Vec2) -> (ContactForce, Vec2, i8) {
    let half = 0.5 * rho;
    let fn_mag = s.kn * half * half * (-h).max(0.0);
    if s.mu == 0.0 {
        return (ContactForce { fn_mag, ft: Vec2::zeros() }, Vec2::zeros(), state::FRICTIONLESS);
    }
    let mut ft = s.kt * half * xi;
    let lim = s.mu * fn_mag;
    let norm = ft.norm();
    if norm > lim {
        let scale = if norm > 0.0 { lim / norm } else { 0.0 };
        ft *= scale;
        (ContactForce { fn_mag, ft }, xi * scale, state::SLIDING)
    } else {
        (ContactForce { fn_mag, ft }, xi, state::STICKING)
    }
}

/// Tangential slip velocity of j relative to i at the contact point:
/// `v = ΔU − (a_i ω_i + a_j ω_j) t`, minus its normal part; `du` is the relative velocity of
/// the centres (image velocity included), `wi`, `wj` the total angular velocities.
pub fn slip_velocity(du: Vec2, wi: f64, wj: f64, ai: f64, aj: f64, n: Vec2) -> Vec2 {
    let t = Vec2::new(-n.y, n.x);
    let v = du - (ai * wi + aj * wj) * t;
    v - v.dot(&n) * n
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn coulomb_cone_is_respected() {
        let s = Springs { kn: 100.0, kt: 50.0, mu: 1.0 };
        let (f, xi, st) = forces(&s, 2.0, -0.01, Vec2::new(0.0, 1.0));
        assert_eq!(st, state::SLIDING);
        assert!((f.ft.norm() - f.fn_mag).abs() < 1e-12);
        assert!((xi.norm() - 0.02).abs() < 1e-12);
        let (_, _, st) = forces(&s, 2.0, -0.01, Vec2::new(0.0, 0.001));
        assert_eq!(st, state::STICKING);
    }
    #[test]
    fn rolling_without_slipping_has_no_slip() {
        // i at origin, j at +x, both rotating clockwise at the same rate and translating so
        // that their surfaces roll: pure rolling of two gears has opposite rotations.
        let n = Vec2::new(1.0, 0.0);
        let v = slip_velocity(Vec2::zeros(), 1.0, -1.0, 1.0, 1.0, n);
        assert!(v.norm() < 1e-15);
        let v = slip_velocity(Vec2::zeros(), 1.0, 1.0, 1.0, 1.0, n);
        assert!((v - Vec2::new(0.0, -2.0)).norm() < 1e-15);
    }
}
