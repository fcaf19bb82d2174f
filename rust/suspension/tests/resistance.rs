//! Resistance functions, pair blocks and stresslets against independent forms.

use forcespace_cell::Vec2;
use forcespace_suspension::pair::{self, PairBlocks};
use forcespace_suspension::resistance::{PairResistance, Singular, g};
use nalgebra::{DMatrix, Matrix3, Vector3};
use proptest::prelude::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Jeffrey–Onishi (1984) leading singular coefficients in their own normalization, for
/// (α, β) = (1,1) and (1,2) as functions of λ = a2/a1, with the relabeling symmetry
/// `X_{3−α,3−β}(λ) = X_{αβ}(1/λ)` (sign −1 for the pseudo-tensor B) and JO's dimensional
/// prefactors (A: 6πμa1 | 3πμ(a1+a2); B, G: 4πμa1² | πμ(a1+a2)²; C, H: 8πμa1³ | πμ(a1+a2)³;
/// M: (20/3)πμa1³ | (5/6)πμ(a1+a2)³), divided by 6πμ.
fn jo(kind: &str, a1: f64, a2: f64) -> [f64; 4] {
    let f11 = |l: f64| -> f64 {
        match kind {
            "XA" => g::xa(l),
            "YA" => g::ya(l),
            "YB" => g::yb(l),
            "YC" => g::yc2(l),
            "XG" => g::xg(l),
            "YG" => g::yg(l),
            "YH" => g::yh2(l),
            "XM" => g::xm1(l),
            "YM" => g::ym2(l),
            _ => unreachable!(),
        }
    };
    let f12 = |l: f64| -> f64 {
        let p = 1.0 + l;
        match kind {
            "XA" => -2.0 / p * g::xa(l),
            "YA" => -2.0 / p * g::ya(l),
            "YB" => -4.0 / (p * p) * g::yb(l),
            "YC" => g::yc4(l),
            "XG" => -4.0 / (p * p) * g::xg(l),
            "YG" => -4.0 / (p * p) * g::yg(l),
            "YH" => 8.0 / (p * p * p) * g::yh5(l),
            "XM" => 8.0 / (p * p * p) * g::xm4(l),
            "YM" => 8.0 / (p * p * p) * g::ym5(l),
            _ => unreachable!(),
        }
    };
    let (a, s) = (a1, a1 + a2);
    let (d11, d12) = match kind {
        "XA" | "YA" => (a, s / 2.0),
        "YB" | "XG" | "YG" => (2.0 / 3.0 * a * a, s * s / 6.0),
        "YC" | "YH" => (4.0 / 3.0 * a * a * a, s * s * s / 6.0),
        "XM" | "YM" => (10.0 / 9.0 * a * a * a, 5.0 / 36.0 * s * s * s),
        _ => unreachable!(),
    };
    let d22 = d11
        * (a2 / a1).powi(match kind {
            "XA" | "YA" => 1,
            "YB" | "XG" | "YG" => 2,
            _ => 3,
        });
    let sign = if matches!(kind, "YB" | "XG" | "YG") { -1.0 } else { 1.0 };
    let l = a2 / a1;
    [d11 * f11(l), d12 * f12(l), sign * d12 * f12(1.0 / l), sign * d22 * f11(1.0 / l)]
}

#[test]
fn every_function_matches_its_jeffrey_onishi_form() {
    let s = Singular { l: 1.0, log_l: 1.0 };
    for &(a1, a2) in &[(1.0, 1.0), (1.0, 1.4), (1.4, 1.0), (1.4, 1.4), (0.7, 2.3)] {
        let r = PairResistance::new(a1, a2, s);
        for (kind, got) in [
            ("XA", r.xa),
            ("YA", r.ya),
            ("YB", r.yb),
            ("YC", r.yc),
            ("XG", r.xg),
            ("YG", r.yg),
            ("YH", r.yh),
            ("XM", r.xm),
            ("YM", r.ym),
        ] {
            let want = jo(kind, a1, a2);
            for k in 0..4 {
                assert!(close(got[k], want[k], 1e-13), "{kind}[{k}] a=({a1},{a2}): {} vs {}", got[k], want[k]);
            }
        }
    }
    // Symmetric functions: 12 = 21.
    let r = PairResistance::new(1.0, 1.4, s);
    for c in [r.xa, r.ya, r.yc, r.xm, r.ym] {
        assert!(close(c[1], c[2], 1e-14));
    }
}

#[test]
fn squeeze_limit_of_two_spheres() {
    // F/(6πη0 a U) → 1/(4h) for a sphere pushed against a fixed equal one.
    let delta = 1e-9;
    for &h in &[1e-2, 1e-3, 1e-4] {
        let r = PairResistance::new(1.0, 1.0, Singular::at(h, delta));
        let b = PairBlocks::new(&r, Vec2::new(1.0, 0.0));
        let (fi, _) = b.apply([1.0, 0.0, 0.0], [0.0; 3]);
        assert!((fi[0] * 4.0 * h - 1.0).abs() < 2.0 * delta / h, "h={h}: {}", fi[0] * 4.0 * h);
    }
    // Regularized: finite at contact, continuous across it.
    let a = PairResistance::new(1.0, 1.0, Singular::at(0.0, 1e-3));
    let b = PairResistance::new(1.0, 1.0, Singular::at(-0.01, 1e-3));
    assert_eq!(a, b);
    assert!(close(a.xa[0], 0.25e3, 1e-12));
}

fn eps(i: usize, j: usize, k: usize) -> f64 {
    match (i, j, k) {
        (0, 1, 2) | (1, 2, 0) | (2, 0, 1) => 1.0,
        (0, 2, 1) | (2, 1, 0) | (1, 0, 2) => -1.0,
        _ => 0.0,
    }
}

/// The full 3D 12×12 resistance of a pair in JO tensor form, on (U1, Ω1, U2, Ω2):
/// A^{αβ} = XA nn + YA(I−nn), B^{αβ}_{ij} = YB ε_ijk n_k, C^{αβ} = XC nn + YC(I−nn) (XC has no
/// singular term), `R = [[A11, B̃11, A12, B̃12], [B11, C11, B12, C12], …]`, `B̃^{αβ} = (B^{βα})ᵀ`.
fn full_3d(r: &PairResistance, n: Vector3<f64>) -> DMatrix<f64> {
    let nn = n * n.transpose();
    let id = Matrix3::identity();
    let a = |k: usize| r.xa[k] * nn + r.ya[k] * (id - nn);
    let c = |k: usize| r.yc[k] * (id - nn);
    let b = |k: usize| Matrix3::from_fn(|i, j| r.yb[k] * (0..3).map(|l| eps(i, j, l) * n[l]).sum::<f64>());
    let idx = |al: usize, be: usize| 2 * al + be; // 11→0, 12→1, 21→2, 22→3
    let mut m = DMatrix::zeros(12, 12);
    for al in 0..2 {
        for be in 0..2 {
            let k = idx(al, be);
            let (ru, rw, cu, cw) = (6 * al, 6 * al + 3, 6 * be, 6 * be + 3);
            m.view_mut((ru, cu), (3, 3)).copy_from(&a(k));
            m.view_mut((rw, cw), (3, 3)).copy_from(&c(k));
            m.view_mut((rw, cu), (3, 3)).copy_from(&b(k));
            m.view_mut((ru, cw), (3, 3)).copy_from(&b(idx(be, al)).transpose());
        }
    }
    m
}

proptest! {
    #[test]
    fn blocks_2d_equal_3d_rotated_into_plane(theta in 0.0..std::f64::consts::TAU, h in 1e-4..0.5f64, big_i in any::<bool>(), big_j in any::<bool>()) {
        let ai = if big_i { 1.4 } else { 1.0 };
        let aj = if big_j { 1.4 } else { 1.0 };
        let r = PairResistance::new(ai, aj, Singular::at(h, 1e-3));
        let n2 = Vec2::new(theta.cos(), theta.sin());
        let m = full_3d(&r, Vector3::new(n2.x, n2.y, 0.0));
        prop_assert!((&m - m.transpose()).abs().max() < 1e-12 * m.abs().max());
        let b = PairBlocks::new(&r, n2);
        // In-plane dofs (Ux, Uy, Ωz) of each particle.
        let dof = [0usize, 1, 5, 6, 7, 11];
        let k2 = |p: usize, q: usize| -> f64 {
            let (bi, bj) = (p / 3, q / 3);
            let (a, c) = (p % 3, q % 3);
            match (bi, bj) {
                (0, 0) => b.kii[a][c],
                (0, 1) => b.kij[a][c],
                (1, 0) => b.kij[c][a],
                _ => b.kjj[a][c],
            }
        };
        for p in 0..6 {
            for q in 0..6 {
                let want = m[(dof[p], dof[q])];
                prop_assert!((k2(p, q) - want).abs() < 1e-12 * (1.0 + want.abs()), "({p},{q}): {} vs {}", k2(p, q), want);
            }
        }
        // Out-of-plane dofs (Uz, Ωx, Ωy) decouple exactly from the in-plane ones.
        let out = [2usize, 3, 4, 8, 9, 10];
        for &p in &dof {
            for &q in &out {
                prop_assert!(m[(p, q)].abs() < 1e-14);
            }
        }
    }

    #[test]
    fn strain_terms_are_the_resistance_to_the_affine_strain(theta in 0.0..std::f64::consts::TAU, h in 1e-4..0.5f64, big_i in any::<bool>(), big_j in any::<bool>()) {
        // Singular terms depend on surface velocities only: particles frozen into the straining
        // flow feel what a quiescent fluid exerts on particles moving with (E·x_k, 0):
        // R_FE:E = −K·(E·x), R_SE:E = −R_SU·(E·x) (origin anywhere: pair forces are
        // translation invariant). Checks the signs of YG, YH (vs YA, YB) and XM, YM (vs XG, YG).
        let ai = if big_i { 1.4 } else { 1.0 };
        let aj = if big_j { 1.4 } else { 1.0 };
        let r = PairResistance::new(ai, aj, Singular::at(h, 1e-3));
        let n = Vec2::new(theta.cos(), theta.sin());
        // The coefficient identity holds at the contact geometry (r = ρ) of the singular terms.
        let dist = ai + aj;
        let xi = Vec2::new(0.3, -0.7);
        let xj = xi + dist * n;
        let ex = |x: Vec2| [0.5 * x.y, 0.5 * x.x, 0.0];
        let b = PairBlocks::new(&r, n);
        let (ki, kj) = b.apply(ex(xi), ex(xj));
        let (fi, fj) = pair::strain_forces(&r, n);
        for c in 0..3 {
            prop_assert!((fi[c] + ki[c]).abs() < 1e-9 * (1.0 + fi[c].abs()), "F_i[{c}] {} vs {}", fi[c], -ki[c]);
            prop_assert!((fj[c] + kj[c]).abs() < 1e-9 * (1.0 + fj[c].abs()), "F_j[{c}] {} vs {}", fj[c], -kj[c]);
        }
        // Momentum: pair forces are equal and opposite.
        prop_assert!((fi[0] + fj[0]).abs() < 1e-9 * (1.0 + fi[0].abs()));
        let se = pair::strain_stresslet(&r, n);
        let su = pair::velocity_stresslet(&r, n, ex(xi), ex(xj), forcespace_suspension::RotationStresslet::Yh);
        for c in 0..3 {
            // velocity_stresslet returns −R_SU·q already.
            prop_assert!((se[c] - su[c]).abs() < 1e-9 * (1.0 + se[c].abs()), "S[{c}] {} vs {}", se[c], su[c]);
        }
    }

    #[test]
    fn velocity_stresslet_is_the_transpose_of_the_strain_force(theta in 0.0..std::f64::consts::TAU, h in 1e-4..0.5f64,
            q in proptest::array::uniform6(-1.0..1.0f64), e in proptest::array::uniform3(-1.0..1.0f64)) {
        // Reciprocity: S(q) : E' = −Σ_k F^E_k(E') · q_k for any symmetric traceless E'.
        // strain_forces is linear in E and uses E = (x̂ŷ + ŷx̂)/2; rotate the pair instead of E:
        // check against E = shear at angle theta by rotating n.
        let _ = e;
        let r = PairResistance::new(1.0, 1.4, Singular::at(h, 1e-3));
        let n = Vec2::new(theta.cos(), theta.sin());
        let qi = [q[0], q[1], q[2]];
        let qj = [q[3], q[4], q[5]];
        let s = pair::velocity_stresslet(&r, n, qi, qj, forcespace_suspension::RotationStresslet::Yh);
        let (fi, fj) = pair::strain_forces(&r, n);
        let lhs = 2.0 * s[1] * 0.5; // S : E with E_xy = E_yx = 1/2
        let rhs = -(0..3).map(|c| fi[c] * qi[c] + fj[c] * qj[c]).sum::<f64>();
        prop_assert!((lhs - rhs).abs() < 1e-9 * (1.0 + lhs.abs()), "{lhs} vs {rhs}");
    }
}
