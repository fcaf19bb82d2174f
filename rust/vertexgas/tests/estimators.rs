//! ε(μ, N_v) estimators against exact values: two vertices by quadrature of Eq. 26, and the
//! agreement of Eq. 28 with the λ-staged estimator where both are valid.

use forcespace_vertexgas::estimators::staged::{Join, StageSettings, bar, eps_staged, sample_stages};
use forcespace_vertexgas::estimators::stats::log_mean_exp;
use forcespace_vertexgas::estimators::uniform::{eps_eq28, eps_eq28_convergence, eps_eq28_error, uniform_energies};
use forcespace_vertexgas::{Potential, Shape, SweepMode, area};

/// ε(μ, 2) = −ln(1 + I/A), I = ∫ (e^{−V(h)} − 1) d²h over the disk |h| < range (2D midpoint rule).
fn eps_two_vertices(pot: &Potential, mu: f64) -> f64 {
    let r = pot.range();
    let n = 1200;
    let d = 2.0 * r / n as f64;
    let mut i = 0.0;
    for a in 0..n {
        for b in 0..n {
            let h = forcespace_cell::Vec2::new(-r + (a as f64 + 0.5) * d, -r + (b as f64 + 0.5) * d);
            if h.norm() < r {
                i += ((-pot.eval(h)).exp() - 1.0) * d * d;
            }
        }
    }
    -(1.0 + i / area(mu, 15.0)).ln()
}

fn aniso_attractive() -> Potential {
    Potential::new(
        Shape::AnisotropicGaussian { amplitude: -3.0, w1: 2.0, w2: 0.8, theta: 0.5 },
        Some(0.05),
        Some((4.0, 3.0)),
        5.0,
    )
    .unwrap()
}

#[test]
fn log_mean_exp_is_stable() {
    assert!((log_mean_exp(&[1000.0, 1000.0]) - 1000.0).abs() < 1e-12);
    assert!((log_mean_exp(&[0.0, (3.0f64).ln()]) - 2.0f64.ln()).abs() < 1e-12);
    assert!((log_mean_exp(&[-1e6, 0.0]) - 0.5f64.ln()).abs() < 1e-12);
}

#[test]
fn bar_is_exact_for_gaussian_work() {
    // Gaussian work with variance s² at a, shifted by −s² at b: Δ = mean − s²/2 exactly.
    let (m, s) = (2.0, 0.5);
    let n = 20000;
    let z: Vec<f64> = (0..n)
        .map(|k| {
            // deterministic normal quantiles
            let p = (k as f64 + 0.5) / n as f64;
            inv_norm(p)
        })
        .collect();
    let wf: Vec<f64> = z.iter().map(|x| m + s * x).collect();
    let wr: Vec<f64> = z.iter().map(|x| -(m - s * s) + s * x).collect();
    let d = bar(&wf, &wr);
    assert!((d - (m - 0.5 * s * s)).abs() < 2e-3, "{d}");
}

fn inv_norm(p: f64) -> f64 {
    // Bisection on the normal CDF via erf-free series: use the logistic-like rational approximation
    // of Abramowitz–Stegun 26.2.23 (|error| < 4.5e-4).
    let (q, sign) = if p < 0.5 { (p, -1.0) } else { (1.0 - p, 1.0) };
    let t = (-2.0 * q.ln()).sqrt();
    sign * (t
        - (2.515517 + 0.802853 * t + 0.010328 * t * t) / (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t))
}

#[test]
fn two_vertices_eq28_matches_quadrature_of_eq26() {
    let pot = aniso_attractive();
    let mu = 0.6;
    let exact = eps_two_vertices(&pot, mu);
    let u = uniform_energies(&pot, mu, 15.0, 2, 200_000, 1, 10_000, &mut |_| true).unwrap();
    let (e, err) = (eps_eq28(&u), eps_eq28_error(&u, 200, 2));
    assert!(exact.abs() > 10.0 * err, "insensitive: exact {exact}, err {err}");
    assert!((e - exact).abs() < 4.0 * err, "Eq. 28: {e} ± {err} vs quadrature {exact}");
    let conv = eps_eq28_convergence(&u, &[1000, 10_000, 200_000]);
    assert_eq!(conv[2], e);
}

#[test]
fn two_vertices_staged_estimator_matches_quadrature_of_eq26() {
    let pot = aniso_attractive();
    let mu = 0.6;
    let exact = eps_two_vertices(&pot, mu);
    let st = StageSettings {
        lambdas: vec![0.0, 0.25, 0.5, 0.75, 1.0],
        n_equil: 2000,
        n_samples: 30_000,
        thin: 2,
        step: 0.5,
        mode: SweepMode::Sequential,
        seed: 3,
    };
    let samples = sample_stages(&pot, mu, 15.0, 2, &st).unwrap();
    let (e, err) = eps_staged(&st.lambdas, &samples, Join::Bar, 400, 100, 4);
    assert!(exact.abs() > 10.0 * err, "insensitive: exact {exact}, err {err}");
    assert!((e - exact).abs() < 4.0 * err, "BAR: {e} ± {err} vs quadrature {exact}");
}

#[test]
fn eq28_and_staged_agree_for_a_small_gas_with_bounded_potential() {
    // 12 vertices, soft Gaussian (TI is valid: ⟨U⟩_0 finite): Eq. 28, BAR and TI agree.
    let pot = Potential::new(Shape::Gaussian { amplitude: 1.5, width: 1.5 }, None, None, 6.0).unwrap();
    let (mu, nv) = (0.5, 12);
    let u = uniform_energies(&pot, mu, 15.0, nv, 50_000, 9, 10_000, &mut |_| true).unwrap();
    let (e28, err28) = (eps_eq28(&u), eps_eq28_error(&u, 200, 1));
    let st = StageSettings {
        lambdas: (0..=8).map(|k| k as f64 / 8.0).collect(),
        n_equil: 500,
        n_samples: 10_000,
        thin: 1,
        step: 1.0,
        mode: SweepMode::Sequential,
        seed: 5,
    };
    let samples = sample_stages(&pot, mu, 15.0, nv, &st).unwrap();
    let (eb, errb) = eps_staged(&st.lambdas, &samples, Join::Bar, 200, 100, 6);
    let (et, errt) = eps_staged(&st.lambdas, &samples, Join::Ti, 200, 100, 7);
    assert!(e28 > 10.0 * err28);
    let z = |a: f64, ea: f64, b: f64, eb: f64| (a - b) / (ea * ea + eb * eb).sqrt();
    assert!(z(e28, err28, eb, errb).abs() < 4.0, "Eq.28 {e28} ± {err28} vs BAR {eb} ± {errb}");
    // TI carries a quadrature bias of the 8-interval trapezoid; allow it on top of the noise.
    assert!(
        (et - eb).abs() < 4.0 * (errt * errt + errb * errb).sqrt() + 0.02 * eb.abs(),
        "TI {et} ± {errt} vs BAR {eb}"
    );
}

#[test]
fn estimators_reject_bad_input() {
    let pot = aniso_attractive();
    assert!(
        uniform_energies(&pot, 0.6, 15.0, 1, 10, 0, 10, &mut |_| true).unwrap_err().to_string().contains("n_vertices")
    );
    assert!(uniform_energies(&pot, 1.0, 15.0, 5, 10, 0, 10, &mut |_| true).unwrap_err().to_string().contains("mu"));
    let st = StageSettings {
        lambdas: vec![0.0, 0.5],
        n_equil: 1,
        n_samples: 10,
        thin: 1,
        step: 0.1,
        mode: SweepMode::Sequential,
        seed: 0,
    };
    assert!(sample_stages(&pot, 0.6, 15.0, 5, &st).unwrap_err().to_string().contains("lambdas"));
}
