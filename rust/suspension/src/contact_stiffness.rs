//! The linearised stiffness of a contact's springs, for the implicit (backward-Euler) spring
//! step ([`crate::params::Integrator::Implicit`]).
//!
//! Over a step of length `dt` the spring forces of a contact change by `−dt K w` to first order
//! in the pair's generalized velocities `w = (U_i, ω_i, U_j, ω_j)` (total velocities: affine
//! flow and rotation included). Putting that change into the solve makes the step
//! backward-Euler for the springs: `(R + dt K) q = F`. With `n` the unit vector i → j and
//! `t = ẑ × n`:
//! - normal spring, `F_n = k_n (ρ/2) δ` with the overlap length `δ = ρ − r` (of i on j: `F_n n`):
//!   `dF_n = −k_n (ρ/2) n·(dx_j − dx_i)`, so `K_n = k_n (ρ/2) g_n g_nᵀ` with
//!   `g_n = (−n, 0, n, 0)`;
//! - tangential spring, `F_t = k_t (ρ/2) ξ` on i, the stretch advanced by the slip
//!   `s = t·(U_j − U_i) − a_i ω_i − a_j ω_j` ([`crate::contact::slip_velocity`]): `K_t = k_t (ρ/2)
//!   g_t g_tᵀ` with `g_t = (−t, −a_i, t, −a_j)`; the generalized force increment on the pair is
//!   `−K w dt` (on i: `(F_t, a_i F_t·t)`, on j: `(−F_t, a_j F_t·t)`, as the springs act).
//!
//! Both are rank one and positive semi-definite, so `R + dt K` stays symmetric positive
//! definite in the pair-block pattern the resistance already has. **Dropped** (stated, each
//! small or not symmetric): the geometric terms from the rotation of `n` (`F_n/r (I − nn)`, a
//! negative stiffness of relative size `F_n/(k_n ρ/2 · r) ≈ overlap/2 ≤ 1.5%`, and the rotation
//! of the stretch with the pair); for a **sliding** contact (on the Coulomb cone) no tangential
//! stiffness at all (in 2D the tangent is one line, so "along the cone" is the whole tangential
//! direction: the force is `μ_f F_n` whatever the slip) and no coupling `μ_f dF_n` of the cone to
//! the normal spring (not symmetric); the repulsion's stiffness (`F_R/λ ≤ 25–35 F0/a` at
//! contact, below the springs' `k_n ρ/2 ≥ 10²` and against lubrication resistances `∝ 1/h`: not
//! a stiff mode). Coulomb's cone is applied to the spring forces at the next evaluation as
//! always ([`crate::contact::forces`]), so it holds whatever the step.
//!
//! Units: `k_n`, `k_t` in F0/a, radii in a; the blocks are in F0/a (force per length) and, once
//! scaled by `dt` (6πη0a²/F0), in the resistance's units.

use crate::pair::PairBlocks;
use forcespace_cell::Vec2;

/// `k (g_a g_bᵀ)` with `g_a = (u_a, θ_a)`, `g_b = (u_b, θ_b)`: one 3×3 block of a rank-one
/// stiffness, row-major on `(Ux, Uy, ω)`.
fn outer(k: f64, ua: Vec2, ta: f64, ub: Vec2, tb: f64) -> [[f64; 3]; 3] {
    let a = [ua.x, ua.y, ta];
    let b = [ub.x, ub.y, tb];
    let mut m = [[0.0; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            m[p][q] = k * a[p] * b[q];
        }
    }
    m
}

fn add(a: &mut [[f64; 3]; 3], b: &[[f64; 3]; 3]) {
    for p in 0..3 {
        for q in 0..3 {
            a[p][q] += b[p][q];
        }
    }
}

/// The stiffness blocks `K` of a contact between i (radius `ai`) and j (radius `aj`) along the
/// unit vector `n` (i → j), with normal stiffness `kn_eff = k_n ρ/2` and tangential stiffness
/// `kt_eff = k_t ρ/2` (F0/a; 0 for a sliding or frictionless contact), in [`PairBlocks`]'
/// convention (`kii`, `kij`, `kjj`; the generalized force on the pair is `−K w`).
pub fn blocks(ai: f64, aj: f64, n: Vec2, kn_eff: f64, kt_eff: f64) -> PairBlocks {
    let t = Vec2::new(-n.y, n.x);
    let mut b = PairBlocks {
        kii: outer(kn_eff, -n, 0.0, -n, 0.0),
        kij: outer(kn_eff, -n, 0.0, n, 0.0),
        kjj: outer(kn_eff, n, 0.0, n, 0.0),
    };
    if kt_eff > 0.0 {
        add(&mut b.kii, &outer(kt_eff, -t, -ai, -t, -ai));
        add(&mut b.kij, &outer(kt_eff, -t, -ai, t, -aj));
        add(&mut b.kjj, &outer(kt_eff, t, -aj, t, -aj));
    }
    b
}

/// `blocks` scaled by `s` (the step length dt of the implicit solve).
pub fn scaled(b: &PairBlocks, s: f64) -> PairBlocks {
    let sc = |m: &[[f64; 3]; 3]| m.map(|r| r.map(|v| v * s));
    PairBlocks { kii: sc(&b.kii), kij: sc(&b.kij), kjj: sc(&b.kjj) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{self, Springs};

    /// The blocks are −∂(spring generalized force)/∂(displacement): finite differences of
    /// [`contact::forces`] along every degree of freedom, a sticking contact.
    #[test]
    fn blocks_are_the_jacobian_of_the_spring_forces() {
        let (ai, aj) = (1.0, 1.4);
        let rho = ai + aj;
        let s = Springs { kn: 1e3, kt: 5e2, mu: 1.0 };
        let xi0 = Vec2::new(0.0, 0.0);
        // State: i at the origin, j at r n; stretch ξ (tangent) chosen small (sticking).
        let n0 = Vec2::new(0.6, 0.8);
        let r0 = rho * (1.0 - 0.01);
        let t0 = Vec2::new(-n0.y, n0.x);
        let xi_t = 1e-4;
        // Generalized force (on i: F, T; on j: F, T) at displacement w of the six dofs.
        let gen_force = |w: [f64; 6]| -> [f64; 6] {
            let xj = r0 * n0 + Vec2::new(w[3], w[4]) - Vec2::new(w[0], w[1]);
            let r = xj.norm();
            let n = xj / r;
            // Slip displacement: t·(dx_j − dx_i) − a_i θ_i − a_j θ_j (first order).
            let slip = t0.dot(&(Vec2::new(w[3], w[4]) - Vec2::new(w[0], w[1]))) - ai * w[2] - aj * w[5];
            let t = Vec2::new(-n.y, n.x);
            let xi = contact::project(xi0 + (xi_t + slip) * t0, n);
            let h = 2.0 * r / rho - 2.0;
            let (cf, _, st) = contact::forces(&s, rho, h, xi);
            assert_eq!(st, contact::state::STICKING);
            let fi = -cf.fn_mag * n + cf.ft;
            [fi.x, fi.y, ai * cf.ft.dot(&t), -fi.x, -fi.y, aj * cf.ft.dot(&t)]
        };
        let b = blocks(ai, aj, n0, s.kn * rho / 2.0, s.kt * rho / 2.0);
        let k6 = |p: usize, q: usize| -> f64 {
            match (p < 3, q < 3) {
                (true, true) => b.kii[p][q],
                (true, false) => b.kij[p][q - 3],
                (false, true) => b.kij[q][p - 3],
                (false, false) => b.kjj[p - 3][q - 3],
            }
        };
        let eps = 1e-7;
        for q in 0..6 {
            let mut wp = [0.0; 6];
            let mut wm = [0.0; 6];
            wp[q] = eps;
            wm[q] = -eps;
            let (fp, fm) = (gen_force(wp), gen_force(wm));
            for p in 0..6 {
                let fd = -(fp[p] - fm[p]) / (2.0 * eps);
                // Geometric terms (rotation of n) are dropped: they are of relative size
                // F_n/(k_n ρ/2 r) ~ overlap, here 1%.
                assert!((fd - k6(p, q)).abs() <= 0.02 * (s.kn * rho / 2.0) + 1e-6, "K[{p}][{q}] {} vs fd {fd}", k6(p, q));
            }
        }
    }

    #[test]
    fn blocks_are_positive_semidefinite_and_leave_rigid_motions_free() {
        let n = Vec2::new(0.6, -0.8);
        let (ai, aj) = (1.4, 1.0);
        let b = blocks(ai, aj, n, 3.0, 2.0);
        // Uniform translation: no force.
        let (fi, fj) = b.apply([0.3, -0.7, 0.0], [0.3, -0.7, 0.0]);
        for c in 0..3 {
            assert!(fi[c].abs() < 1e-12 && fj[c].abs() < 1e-12);
        }
        // Rigid rotation of the pair by Ω about its contact point: U_j − U_i = Ω ẑ × (r n),
        // ω_i = ω_j = Ω ... relative slip s = Ω r − a_i Ω − a_j Ω = 0 at contact (r = ρ).
        let rho = ai + aj;
        let t = Vec2::new(-n.y, n.x);
        let uj = rho * t;
        let (fi, fj) = b.apply([0.0, 0.0, 1.0], [uj.x, uj.y, 1.0]);
        for c in 0..3 {
            assert!(fi[c].abs() < 1e-12 && fj[c].abs() < 1e-12, "{fi:?} {fj:?}");
        }
        // wᵀ K w ≥ 0 on random vectors.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for _ in 0..100 {
            let qi = [rnd(), rnd(), rnd()];
            let qj = [rnd(), rnd(), rnd()];
            let (fi, fj) = b.apply(qi, qj);
            let e: f64 = (0..3).map(|c| qi[c] * fi[c] + qj[c] * fj[c]).sum();
            assert!(e >= -1e-12);
        }
    }
}
