//! The Metropolis engine: incremental energy, reproducibility, serial vs checkerboard, the ideal-gas
//! Gamma law of the isobaric box moves, the exact two-vertex NPT, and hard cases.

use forcespace_vertexgas::run::uniform_scaled;
use forcespace_vertexgas::state::{State, total_energy_all_pairs};
use forcespace_vertexgas::{Potential, Settings, Shape, Simulation, SweepMode, area};

fn soft(range: f64) -> Potential {
    Potential::new(
        Shape::AnisotropicGaussian { amplitude: 2.0, w1: 0.9, w2: 0.35, theta: 0.4 },
        Some(0.02),
        Some((range - 1.0, 3.0)),
        range,
    )
    .unwrap()
}

fn settings(mode: SweepMode, seed: u64) -> Settings {
    Settings { mode, seed, step: 0.05, box_step: 0.01, pressure: 1.0 / area(0.5, 15.0), ..Settings::default() }
}

/// Batch means: (mean, standard error) with `nb` batches.
fn batch_mean(x: &[f64], nb: usize) -> (f64, f64) {
    let m = x.len() / nb;
    let means: Vec<f64> = (0..nb).map(|b| x[b * m..(b + 1) * m].iter().sum::<f64>() / m as f64).collect();
    let mean = means.iter().sum::<f64>() / nb as f64;
    let var = means.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nb - 1) as f64;
    (mean, (var / nb as f64).sqrt())
}

#[test]
fn incremental_energy_equals_full_recomputation_after_1e5_moves() {
    for mode in [SweepMode::Checkerboard, SweepMode::Sequential] {
        let mut sim = Simulation::uniform(soft(4.0), settings(mode, 11), 0.5, 400).unwrap();
        // Relax the random start (overlaps in the core give energies ~ 1e12) before the check.
        sim.run(20, 20, false, u64::MAX, &mut |_| true);
        let e0 = sim.full_energy();
        let mut sim = Simulation::new(soft(4.0), settings(mode, 12), sim.state.bx.mu(), &sim.state.scaled()).unwrap();
        assert!((sim.energy() - e0).abs() <= 1e-6 * e0.abs().max(1.0), "{} vs {e0}", sim.energy());
        let tr = sim.run(250, 50, false, u64::MAX, &mut |_| true);
        assert_eq!(tr.translate_attempted, 100_000);
        assert!(tr.box_attempted == 25 && tr.box_accepted > 0, "{tr:?}");
        let full = sim.full_energy();
        let brute = total_energy_all_pairs(&sim.state, sim.potential()).unwrap();
        assert!(
            (sim.energy() - full).abs() <= 1e-9 * full.abs(),
            "{mode:?}: incremental {} vs full {full}",
            sim.energy()
        );
        assert!((brute - full).abs() <= 1e-9 * full.abs());
    }
}

#[test]
fn same_seed_gives_the_identical_run_for_any_thread_count() {
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = Simulation::uniform(soft(4.0), settings(SweepMode::Checkerboard, seed), 0.4, 600).unwrap();
            let tr = sim.run(40, 5, false, u64::MAX, &mut |_| true);
            (tr, sim.state.scaled())
        })
    };
    let (a, sa) = run(2, 5);
    let (b, sb) = run(2, 5);
    let (c, sc) = run(1, 5);
    let (d, _) = run(2, 6);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert_eq!(a, c, "checkerboard results do not depend on the thread count");
    assert_eq!(sa, sc);
    assert_ne!(a.energy, d.energy);
}

#[test]
fn serial_and_checkerboard_sweeps_sample_the_same_energy() {
    // NVT at μ = 0.3, 600 vertices, soft repulsion: ⟨U⟩ must agree within the errors.
    let stats = |mode: SweepMode| {
        let s = Settings { box_every: 0, step: 0.3, ..settings(mode, 21) };
        let pot = Potential::new(Shape::Gaussian { amplitude: 3.0, width: 0.7 }, None, None, 3.0).unwrap();
        let mut sim = Simulation::uniform(pot, s, 0.3, 600).unwrap();
        sim.run(200, 200, false, u64::MAX, &mut |_| true);
        let tr = sim.run(2000, 2, false, u64::MAX, &mut |_| true);
        batch_mean(&tr.energy, 20)
    };
    let (a, ea) = stats(SweepMode::Sequential);
    let (b, eb) = stats(SweepMode::Checkerboard);
    let z = (a - b) / (ea * ea + eb * eb).sqrt();
    assert!(z.abs() < 4.0, "sequential {a} ± {ea}, checkerboard {b} ± {eb}, z = {z}");
    assert!(ea / a.abs() < 0.01 && eb / b.abs() < 0.01, "errors too large to mean anything: {ea} {eb}");
}

#[test]
fn ideal_gas_area_follows_the_gamma_law() {
    // V = 0: A ~ Gamma(shape N_v + 1, rate N_v f): mean (N_v+1)/(N_v f), variance (N_v+1)/(N_v f)².
    let nv = 5usize;
    let f = 1.0 / 1500.0;
    let s = Settings {
        pressure: f,
        box_every: 1,
        box_step: 0.1,
        seed: 3,
        mode: SweepMode::Sequential,
        ..Settings::default()
    };
    let mut sim = Simulation::uniform(Potential::zero(), s, 0.4, nv).unwrap();
    sim.run(2000, 2000, true, u64::MAX, &mut |_| true);
    let tr = sim.run(200_000, 1, false, u64::MAX, &mut |_| true);
    let (n, rate) = (nv as f64 + 1.0, nv as f64 * f);
    let (m, em) = batch_mean(&tr.area, 40);
    let a2: Vec<f64> = tr.area.iter().map(|a| a * a).collect();
    let (m2, em2) = batch_mean(&a2, 40);
    let lna: Vec<f64> = tr.area.iter().map(|a| a.ln()).collect();
    let (ml, eml) = batch_mean(&lna, 40);
    let exact_m = n / rate;
    let exact_m2 = n * (n + 1.0) / (rate * rate);
    // ⟨ln A⟩ = ψ(k) − ln(rate); ψ(6) = 1 + 1/2 + 1/3 + 1/4 + 1/5 − γ.
    let digamma6 = 1.0 + 0.5 + 1.0 / 3.0 + 0.25 + 0.2 - 0.577_215_664_901_532_9;
    let exact_l = digamma6 - rate.ln();
    for (what, got, err, exact) in [("<A>", m, em, exact_m), ("<A^2>", m2, em2, exact_m2), ("<ln A>", ml, eml, exact_l)]
    {
        assert!((got - exact).abs() < 4.0 * err, "{what}: {got} ± {err} vs exact {exact}");
        assert!(err < 0.02 * exact.abs(), "{what}: error {err} too large");
    }
    assert!(tr.box_accepted > 25_000);
}

#[test]
fn two_vertices_npt_matches_the_exact_area_distribution() {
    // N_v = 2: ε(μ, 2) = −ln(1 + I/A) with I = ∫ (e^{−V} − 1) d²h, so in the measure dA
    // p(A) ∝ A (A + I) e^{−2 f A} on A ≥ A_min, the smallest box that holds the range (the wall).
    let (amp, w, range) = (-5.0, 0.7, 4.0);
    let pot = Potential::new(Shape::Gaussian { amplitude: amp, width: w }, None, None, range).unwrap();
    let nq = 100_000;
    let dr = range / nq as f64;
    let i_int: f64 = (0..nq)
        .map(|k| {
            let r = (k as f64 + 0.5) * dr;
            ((-amp * (-r * r / (2.0 * w * w)).exp()).exp() - 1.0) * 2.0 * std::f64::consts::PI * r * dr
        })
        .sum();
    // μ_max where max_range(μ) = range, by bisection.
    let (mut lo, mut hi) = (0.05, 0.999);
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if forcespace_vertexgas::ForceBox::new(m, 15.0).unwrap().max_range() >= range { lo = m } else { hi = m }
    }
    let a_min = area(lo, 15.0);
    let f = 1.0 / 300.0;
    let c = 2.0 * f;
    let moments = |ii: f64| {
        let (mut z, mut za) = (0.0, 0.0);
        let da = 0.01;
        let mut a = a_min + 0.5 * da;
        while a < a_min + 60.0 / c {
            let p = a * (a + ii) * (-c * a).exp();
            z += p;
            za += p * a;
            a += da;
        }
        za / z
    };
    let exact = moments(i_int);
    let ideal = moments(0.0);
    let s = Settings {
        pressure: f,
        box_every: 1,
        box_step: 0.05,
        step: 1.0,
        seed: 8,
        mode: SweepMode::Sequential,
        ..Settings::default()
    };
    let mut sim = Simulation::uniform(pot, s, 0.5, 2).unwrap();
    sim.run(5000, 5000, true, u64::MAX, &mut |_| true);
    let tr = sim.run(200_000, 1, false, u64::MAX, &mut |_| true);
    let (m, em) = batch_mean(&tr.area, 40);
    assert!((exact - ideal).abs() > 5.0 * em, "test not sensitive to V: exact {exact}, ideal {ideal}, err {em}");
    assert!(
        (m - exact).abs() < 4.0 * em,
        "<A> = {m} ± {em}, exact {exact}, ideal {ideal} (I = {i_int}, A_min = {a_min})"
    );
}

#[test]
fn dense_small_box_and_steep_core_stay_finite() {
    // μ = 0.9 (A = 52.8) with 150 vertices and a steep core h_HC = 0.5: random start full of
    // overlaps (capped energies), no NaN, energy falls and stays consistent.
    let pot =
        Potential::new(Shape::Gaussian { amplitude: -1.0, width: 0.3 }, Some(0.5), Some((0.8, 3.0)), 1.1).unwrap();
    let s = Settings { pressure: 1.0 / 52.8, box_step: 0.005, step: 0.05, seed: 4, ..Settings::default() };
    let mut sim = Simulation::uniform(pot, s, 0.9, 150).unwrap();
    let e0 = sim.energy();
    let tr = sim.run(300, 10, true, u64::MAX, &mut |_| true);
    assert!(tr.energy.iter().all(|e| e.is_finite()));
    assert!(tr.mu.iter().all(|m| *m > 0.0 && *m < 1.0));
    assert!(*tr.energy.last().unwrap() < 1e-6 * e0);
    let full = sim.full_energy();
    assert!((sim.energy() - full).abs() <= 1e-6 * full.abs().max(1.0), "{} vs {full}", sim.energy());
}

#[test]
fn box_moves_towards_mu_one_are_rejected_not_crashing() {
    // A huge pressure pushes the box towards A → 0 (μ → 1): trials with μ' ≥ 1 are rejected.
    let s = Settings { pressure: 100.0, box_every: 1, box_step: 0.05, seed: 9, ..Settings::default() };
    let mut sim = Simulation::uniform(Potential::zero(), s, 0.97, 10).unwrap();
    let tr = sim.run(2000, 1, false, u64::MAX, &mut |_| true);
    assert!(tr.mu.iter().all(|m| *m < 1.0 && *m > 0.9));
    assert!(tr.box_accepted < tr.box_attempted);
    assert!(tr.area.iter().all(|a| *a > 0.0));
    // With a finite range the box cannot shrink below 2·range.
    let pot = Potential::new(Shape::Gaussian { amplitude: 1.0, width: 0.5 }, None, None, 3.0).unwrap();
    let s = Settings { pressure: 100.0, box_every: 1, box_step: 0.05, seed: 9, ..Settings::default() };
    let mut sim = Simulation::uniform(pot.clone(), s, 0.6, 10).unwrap();
    let tr = sim.run(2000, 1, false, u64::MAX, &mut |_| true);
    for m in &tr.mu {
        assert!(forcespace_vertexgas::ForceBox::new(*m, 15.0).unwrap().max_range() >= 3.0);
    }
}

#[test]
fn bad_input_gets_a_clear_error() {
    let s = Settings::default();
    let e = Simulation::uniform(Potential::zero(), s.clone(), 1.2, 10).unwrap_err();
    assert!(e.to_string().contains("mu"), "{e}");
    let e = Simulation::uniform(Potential::zero(), s.clone(), 0.3, 1).unwrap_err();
    assert!(e.to_string().contains("n_vertices"), "{e}");
    let pot = Potential::new(Shape::Zero, Some(0.02), None, 30.0).unwrap();
    let e = Simulation::uniform(pot, s.clone(), 0.3, 10).unwrap_err();
    assert!(e.to_string().contains("range"), "{e}");
    let e = Simulation::uniform(Potential::zero(), Settings { pressure: -1.0, ..s.clone() }, 0.3, 10).unwrap_err();
    assert!(e.to_string().contains("pressure"), "{e}");
    let e = Simulation::uniform(Potential::zero(), Settings { lambda: 2.0, ..s }, 0.3, 10).unwrap_err();
    assert!(e.to_string().contains("lambda"), "{e}");
    let bx = forcespace_vertexgas::ForceBox::new(0.3, 15.0).unwrap();
    let mut sc = uniform_scaled(5, 1, 0);
    sc[2].x = f64::NAN;
    assert!(State::from_scaled(bx, &sc).is_err());
}

#[test]
fn progress_callback_stops_the_run_cleanly() {
    let mut sim = Simulation::uniform(soft(4.0), settings(SweepMode::Checkerboard, 1), 0.5, 100).unwrap();
    let tr = sim.run(1000, 1, false, 10, &mut |done| done < 30);
    assert!(tr.interrupted);
    assert_eq!(tr.energy.len(), 30);
    assert_eq!(sim.sweeps_done(), 30);
}

/// With the range at half the smallest box width (`range + cap > max_range`) a trial's cost
/// images the old and new separations independently (the single-image shortcut needs
/// `range + cap ≤ max_range`); the incremental energy must still equal the all-pairs energy.
#[test]
fn incremental_energy_holds_with_the_range_at_half_the_box_width() {
    let bx = forcespace_vertexgas::geometry::ForceBox::new(0.5, 15.0).unwrap();
    let range = bx.max_range();
    for mode in [SweepMode::Checkerboard, SweepMode::Sequential] {
        let s = Settings { box_every: 0, ..settings(mode, 21) };
        let mut sim = Simulation::uniform(soft(range), s.clone(), 0.5, 80).unwrap();
        sim.run(20, 20, false, u64::MAX, &mut |_| true);
        let mut sim = Simulation::new(soft(range), s, 0.5, &sim.state.scaled()).unwrap();
        let tr = sim.run(300, 300, false, u64::MAX, &mut |_| true);
        assert!(tr.translate_accepted > 1000, "{tr:?}");
        let brute = total_energy_all_pairs(&sim.state, sim.potential()).unwrap();
        assert!(
            (sim.energy() - brute).abs() <= 1e-9 * brute.abs(),
            "{mode:?}: incremental {} vs all pairs {brute}",
            sim.energy()
        );
    }
}
