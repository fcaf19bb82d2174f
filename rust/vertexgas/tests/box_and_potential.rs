//! The box Γ(μ) follows docs/conventions.md; the potential table interpolates bilinearly and
//! rejects bad input; the binned energy equals the all-pairs energy.

use forcespace_cell::Vec2;
use forcespace_vertexgas::state::{State, total_energy, total_energy_all_pairs};
use forcespace_vertexgas::{
    ForceBox, Potential, Shape, Table, VertexGasError, area, darea_dmu_abs, gamma_box, mu_of_area,
};
use proptest::prelude::*;

/// The tiling's box of a square real-space cell of side L from a tension-positive stress tensor
/// (docs/conventions.md): Γxx = −Lσxy, Γyy = Lσxy, Γxy = Lσxx, Γyx = −Lσyy.
fn tiling_box(l: f64, sxx: f64, syy: f64, sxy: f64) -> [[f64; 2]; 2] {
    [[-l * sxy, l * sxx], [-l * syy, l * sxy]]
}

#[test]
fn monte_carlo_box_equals_the_tiling_box_at_mu_obs() {
    // N1 = 0: σxx = σyy = −P (tension-positive, P > 0); 𝒫 = Γyx − Γxy = 2LP; μ_obs = 2σ_F/𝒫.
    let (l, p, sxy) = (2.3, 0.9, 0.3);
    let t = tiling_box(l, -p, -p, sxy);
    let sigma = (t[1][1] - t[0][0]) / 2.0;
    let n1 = t[0][1] + t[1][0];
    assert!(n1.abs() < 1e-14);
    let pp = t[1][0] - t[0][1];
    assert!(pp > 0.0);
    let mu_obs = 2.0 * sigma / pp;
    let g = gamma_box(mu_obs, sigma).unwrap();
    for a in 0..2 {
        for b in 0..2 {
            assert!((g[(a, b)] - t[a][b]).abs() < 1e-12, "Γ[{a},{b}] = {} vs tiling {}", g[(a, b)], t[a][b]);
        }
    }
    // Columns are the lattice vectors Γx = (−σ, σ/μ), Γy = (−σ/μ, σ).
    assert_eq!(g.column(0).into_owned(), Vec2::new(-sigma, sigma / mu_obs));
    assert_eq!(g.column(1).into_owned(), Vec2::new(-sigma / mu_obs, sigma));
}

#[test]
fn area_is_eq16_and_its_jacobian_matches_finite_differences() {
    for &mu in &[0.1, 0.3, 0.5, 0.9] {
        let g = gamma_box(mu, 15.0).unwrap();
        assert!((g.determinant().abs() - area(mu, 15.0)).abs() < 1e-9 * area(mu, 15.0));
        let h = 1e-6;
        let fd = (area(mu - h, 15.0) - area(mu + h, 15.0)) / (2.0 * h);
        assert!((fd - darea_dmu_abs(mu, 15.0)).abs() < 1e-5 * fd);
        assert!((mu_of_area(area(mu, 15.0), 15.0) - mu).abs() < 1e-12);
    }
    assert!((area(0.3, 15.0) - 2275.0).abs() < 1e-9);
}

#[test]
fn bad_mu_and_sigma_are_rejected_with_the_parameter_named() {
    for mu in [0.0, 1.0, -0.2, 1.5, f64::NAN] {
        let e = ForceBox::new(mu, 15.0).unwrap_err();
        assert!(e.to_string().contains("mu"), "{e}");
    }
    assert!(ForceBox::new(0.3, -1.0).unwrap_err().to_string().contains("sigma"));
}

fn grid_table(n: usize, half: f64, f: impl Fn(f64, f64) -> f64) -> Table {
    let d = 2.0 * half / (n - 1) as f64;
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            v.push(f(-half + i as f64 * d, -half + j as f64 * d));
        }
    }
    Table::new(-half, d, n, -half, d, n, v).unwrap()
}

#[test]
fn table_is_exact_for_symmetric_bilinear_functions_and_zero_outside() {
    // f = 1 + 0.5 x y is bilinear and symmetric under h -> -h.
    let t = grid_table(9, 2.0, |x, y| 1.0 + 0.5 * x * y);
    for &(x, y) in &[(0.1, 0.2), (-1.3, 0.77), (1.99, -1.99), (0.0, 0.0)] {
        assert!((t.eval(Vec2::new(x, y)) - (1.0 + 0.5 * x * y)).abs() < 1e-12);
    }
    assert_eq!(t.eval(Vec2::new(2.01, 0.0)), 0.0);
    assert_eq!(t.eval(Vec2::new(0.0, -2.5)), 0.0);
}

#[test]
fn bad_tables_are_rejected() {
    let ok = vec![0.0; 9];
    assert!(matches!(Table::new(-1.0, 1.0, 3, -1.0, 1.0, 3, vec![0.0; 8]), Err(VertexGasError::Shape { .. })));
    let mut nan = ok.clone();
    nan[4] = f64::NAN;
    assert!(matches!(Table::new(-1.0, 1.0, 3, -1.0, 1.0, 3, nan), Err(VertexGasError::NonFinite { index: 4, .. })));
    assert!(matches!(Table::new(-1.0, 1.0, 1, -1.0, 1.0, 9, ok.clone()), Err(VertexGasError::CountOutOfRange { .. })));
    assert!(matches!(Table::new(0.0, 1.0, 3, -1.0, 1.0, 3, ok.clone()), Err(VertexGasError::Asymmetric { .. })));
    let mut asym = ok.clone();
    asym[0] = 1.0;
    assert!(matches!(Table::new(-1.0, 1.0, 3, -1.0, 1.0, 3, asym), Err(VertexGasError::Asymmetric { .. })));
    assert!(Table::new(-1.0, -1.0, 3, -1.0, 1.0, 3, ok).unwrap_err().to_string().contains("dx"));
}

#[test]
fn hard_core_and_fermi_cut_off_follow_eqs_22_23() {
    let p =
        Potential::new(Shape::Gaussian { amplitude: -1.0, width: 0.5 }, Some(0.02), Some((10.0, 3.0)), 14.0).unwrap();
    for &r in &[0.01, 0.05, 0.3, 9.5, 10.0, 12.0] {
        let h = Vec2::new(r * 0.6, r * 0.8);
        let v2 = -(-r * r / 0.5).exp();
        let hc = ((0.02f64 / r).powi(2)).exp() - 1.0;
        let f = 1.0 / (1.0 + (3.0 * (r - 10.0)).exp());
        assert!((p.eval(h) - f * (v2 + hc)).abs() < 1e-12 * (1.0 + (f * (v2 + hc)).abs()), "r = {r}");
    }
    assert_eq!(p.eval(Vec2::new(14.0, 0.0)), 0.0);
    let capped = p.eval(Vec2::new(1e-5, 0.0));
    assert!(
        capped.is_finite()
            && capped > 0.999 * forcespace_vertexgas::potential::V_CAP
            && capped <= forcespace_vertexgas::potential::V_CAP
    );
    assert!(Potential::new(Shape::Zero, None, None, -1.0).unwrap_err().to_string().contains("range"));
    assert!(Potential::new(Shape::Zero, Some(-0.1), None, 1.0).unwrap_err().to_string().contains("h_hc"));
}

fn aniso() -> Potential {
    Potential::new(
        Shape::AnisotropicGaussian { amplitude: 1.5, w1: 1.2, w2: 0.4, theta: 0.7 },
        Some(0.05),
        Some((3.0, 3.0)),
        4.5,
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn binned_energy_equals_all_pairs(mu in 0.15f64..0.75, n in 2usize..120, seed in 0u64..1000) {
        let bx = ForceBox::new(mu, 15.0).unwrap();
        let pot = aniso();
        prop_assume!(pot.range() <= bx.max_range());
        let s = forcespace_vertexgas::run::uniform_scaled(n, seed, 0);
        let st = State::from_scaled(bx, &s).unwrap();
        let a = total_energy(&st.bx, &pot, &st.t);
        let b = total_energy_all_pairs(&st, &pot).unwrap();
        prop_assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "binned {} vs all pairs {}", a, b);
    }
}

#[test]
fn binned_energy_equals_all_pairs_at_the_largest_range_the_box_allows() {
    for &mu in &[0.3, 0.6, 0.85] {
        let bx = ForceBox::new(mu, 15.0).unwrap();
        let r = bx.max_range();
        let pot = Potential::new(Shape::Gaussian { amplitude: 0.7, width: r / 3.0 }, None, None, r).unwrap();
        let s = forcespace_vertexgas::run::uniform_scaled(300, 7, 1);
        let st = State::from_scaled(bx, &s).unwrap();
        let (a, b) = (total_energy(&st.bx, &pot, &st.t), total_energy_all_pairs(&st, &pot).unwrap());
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "mu = {mu}: {a} vs {b}");
    }
}

#[test]
fn scaled_coordinates_round_trip_through_the_reduced_frame() {
    let bx = ForceBox::new(0.3, 15.0).unwrap();
    let s = forcespace_vertexgas::run::uniform_scaled(50, 3, 0);
    let st = State::from_scaled(bx.clone(), &s).unwrap();
    for (a, b) in s.iter().zip(st.scaled()) {
        let d = a - b;
        assert!((d.x - d.x.round()).abs() < 1e-12 && (d.y - d.y.round()).abs() < 1e-12);
    }
    for (h, s0) in st.heights().iter().zip(&s) {
        assert!((h - bx.gamma() * s0).norm() < 1e-9);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn reduced_basis_spans_the_box_lattice_and_is_reduced(mu in 0.02f64..0.98) {
        let bx = ForceBox::new(mu, 15.0).unwrap();
        let (u, v) = bx.reduced_basis();
        prop_assert!(u.norm_squared() <= v.norm_squared() * (1.0 + 1e-12));
        prop_assert!(2.0 * u.dot(&v).abs() <= u.norm_squared() * (1.0 + 1e-9));
        // Same lattice: the coordinates of u and v in (Γx, Γy) are integers with determinant ±1.
        let gi = bx.gamma().try_inverse().unwrap();
        let (cu, cv) = (gi * u, gi * v);
        for c in [cu.x, cu.y, cv.x, cv.y] {
            prop_assert!((c - c.round()).abs() < 1e-6, "{}", c);
        }
        prop_assert!(((cu.x * cv.y - cu.y * cv.x).abs() - 1.0).abs() < 1e-6);
        let cell = bx.cell().unwrap();
        prop_assert!((cell.max_cutoff() - bx.max_range()).abs() <= 1e-9 * bx.max_range());
    }
}
