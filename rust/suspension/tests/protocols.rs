//! The shear protocols (issue 15) on small systems: what each imposes, how its clock and
//! records run, and the physics checks that need no long runs.

use forcespace_suspension::protocol::{Oscillation, Ramp, Reversal, Wave};
use forcespace_suspension::*;

fn sim(n: usize, phi: f64, stress: f64, seed: u64, record_every: f64) -> Simulation {
    let p = random_packing(n, phi, seed, 5e-3).unwrap();
    let params = Params::new(stress);
    let st = initial_state(&p, initial_kn(&params));
    Simulation::new(params, st, record_every).unwrap()
}

#[test]
fn rate_control_at_the_stress_controlled_rate_gives_back_the_imposed_stress() {
    // The velocities are linear in γ̇: an evaluation under rate control at the γ̇ that stress
    // control finds in the same state has σ_xy equal to the imposed σ, and the same velocities.
    let mut s = sim(40, 0.78, 10.0, 1, 1.0);
    s.advance(f64::INFINITY, 300).unwrap();
    let e_stress = s.evaluate_now().unwrap();
    let g = s.protocol_strain();
    s.set_protocol(Protocol::rate(e_stress.gdot), Some(g)).unwrap();
    let e_rate = s.evaluate_now().unwrap();
    assert_eq!(e_rate.gdot, e_stress.gdot);
    assert!((e_rate.sigma_total[1] - 10.0).abs() < 1e-9, "sigma_xy = {}", e_rate.sigma_total[1]);
    for (a, b) in e_rate.v.iter().zip(&e_stress.v) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-9 * (1.0 + b[c].abs()));
        }
    }
}

#[test]
fn rate_control_imposes_the_rate_and_measures_a_balanced_stress() {
    let mut s = sim(40, 0.78, 10.0, 2, 1e-12);
    s.set_protocol(Protocol::rate(0.02), None).unwrap();
    s.advance(f64::INFINITY, 300).unwrap();
    let recs = s.take_records();
    assert_eq!(recs.len(), 300);
    for r in &recs {
        assert_eq!(r.gdot, 0.02);
        assert_eq!(r.imposed, 0.02);
        assert!(r.stress_error <= 1e-8, "stress error {}", r.stress_error);
        assert!(r.residual <= 1e-8);
        assert!((r.eta - r.sigma[1] / 0.02).abs() <= 1e-12 * r.eta.abs());
        assert_eq!(r.protocol_strain, r.strain, "steady: protocol strain = cell strain");
    }
    // Strain advances by γ̇ dt exactly.
    let w = &recs[recs.len() - 2..];
    assert!((w[1].strain - w[0].strain - 0.02 * w[0].dt).abs() < 1e-15);
}

#[test]
fn rate_control_reports_jamming_as_a_diverging_stress() {
    // A dense frictional packing sheared at a fixed rate: the stress per unit rate exceeds a
    // (low) jam_eta for jam_steps steps and the run ends as jammed; under stress control at the
    // stress it reached the same state flows.
    let p = random_packing(40, 0.80, 3, 5e-3).unwrap();
    let mut params = Params::new(10.0);
    params.jam_eta = 50.0;
    params.jam_steps = 50;
    let st = initial_state(&p, initial_kn(&params));
    let mut s = Simulation::new(params, st, 1e-12).unwrap();
    s.set_protocol(Protocol::rate(1e-3), None).unwrap();
    let out = s.advance(f64::INFINITY, 20_000).unwrap();
    assert_eq!(out, Outcome::Jammed);
    let recs = s.take_records();
    let last = recs.last().unwrap();
    assert!(last.eta > 50.0 && last.sigma[1] > 50.0 * 1e-3);
}

#[test]
fn reversal_flips_the_direction_cell_strain_goes_back_protocol_strain_grows() {
    let mut s = sim(40, 0.74, 10.0, 3, 0.01);
    let rev = Reversal { control: Control::Rate(0.05), at: vec![0.05, 0.08], dense_every: 0.001, dense_window: 0.01 };
    s.set_protocol(Protocol::Reversal(rev), None).unwrap();
    assert_eq!(s.advance(0.1, u64::MAX).unwrap(), Outcome::Reached);
    let recs = s.take_records();
    // The reversals happen at the first step at or past Γ_k (each is a row).
    let r1 = recs.iter().find(|r| r.protocol_strain >= 0.05).unwrap().protocol_strain;
    let r2 = recs.iter().find(|r| r.protocol_strain >= 0.08).unwrap().protocol_strain;
    assert!(r1 - 0.05 < 1e-3 && r2 - 0.08 < 1e-3, "reversal rows at {r1}, {r2}");
    for r in &recs {
        let expect = if r.protocol_strain < 0.05 || r.protocol_strain >= 0.08 { 0.05 } else { -0.05 };
        assert_eq!(r.imposed, expect, "at Γ = {}", r.protocol_strain);
        assert_eq!(r.gdot, expect);
        // γ = Γ before, 2Γ_1 − Γ between, Γ − 2(Γ_2 − Γ_1) after (to rounding).
        let gamma = if r.protocol_strain < r1 {
            r.protocol_strain
        } else if r.protocol_strain < r2 {
            2.0 * r1 - r.protocol_strain
        } else {
            r.protocol_strain - 2.0 * (r2 - r1)
        };
        assert!((r.strain - gamma).abs() < 1e-12, "γ {} vs {gamma}", r.strain);
    }
    let st = s.state();
    assert!((st.strain - (s.protocol_strain() - 2.0 * (r2 - r1))).abs() < 1e-12);
    // Dense after each reversal: rows every 0.001 within 0.01 of Γ_1, every 0.01 elsewhere.
    let dense = recs.iter().filter(|r| r.protocol_strain >= 0.05 && r.protocol_strain < 0.06).count();
    let sparse = recs.iter().filter(|r| r.protocol_strain >= 0.02 && r.protocol_strain < 0.05).count();
    assert!((9..=11).contains(&dense), "{dense} rows in the dense window");
    assert!((3..=4).contains(&sparse), "{sparse} rows before");
    assert!(recs.iter().any(|r| (r.protocol_strain - 0.05).abs() < 1e-3), "a row at the reversal");
}

#[test]
fn stress_controlled_reversal_reverses_the_flow() {
    let mut s = sim(40, 0.70, 1.0, 4, 0.005);
    let rev = Reversal { control: Control::Stress(1.0), at: vec![0.1], dense_every: 0.002, dense_window: 0.05 };
    s.set_protocol(Protocol::Reversal(rev), None).unwrap();
    s.advance(0.2, u64::MAX).unwrap();
    let recs = s.take_records();
    for r in &recs {
        assert!(r.stress_error <= 1e-8);
        if r.protocol_strain >= 0.1 {
            assert_eq!(r.imposed, -1.0);
            assert!((r.sigma[1] + 1.0).abs() < 1e-8);
        }
    }
    let after: Vec<_> = recs.iter().filter(|r| r.protocol_strain > 0.12).collect();
    assert!(after.iter().all(|r| r.gdot < 0.0 && r.eta > 0.0), "backward flow, positive viscosity");
    assert!(s.state().strain < 0.1 - 0.05, "the cell strain went back");
}

#[test]
fn oscillation_runs_on_cycles_and_resolves_the_period() {
    let mut s = sim(30, 0.4, 1.0, 5, 0.01);
    let osc = Oscillation { wave: Wave::Strain, amplitude: 0.05, omega: 2.0, start_time: 0.0, steps_per_cycle: 400.0 };
    s.set_protocol(Protocol::Oscillation(osc), None).unwrap();
    assert_eq!(s.advance(1.0, u64::MAX).unwrap(), Outcome::Reached);
    let recs = s.take_records();
    assert!((99..=101).contains(&recs.len()), "{} rows for one cycle every 0.01", recs.len());
    let period = std::f64::consts::PI;
    for r in &recs {
        assert!(r.dt <= period / 400.0 * (1.0 + 1e-12));
        assert!((r.clock - r.time / period).abs() < 1e-12);
        assert!((r.gdot - 0.1 * (2.0 * r.time).cos()).abs() < 1e-14);
        // Euler integral of the imposed rate: γ = γ0 sin ωt to O(ω dt)·γ0.
        assert!((r.strain - 0.05 * (2.0 * r.time).sin()).abs() < 0.05 * 2.0 * period / 400.0);
    }
    assert!(s.state().strain.abs() < 1e-3, "back to zero strain after a whole cycle");
}

#[test]
fn stress_oscillation_imposes_the_sinusoid() {
    let mut s = sim(30, 0.5, 1.0, 6, 0.02);
    let osc = Oscillation { wave: Wave::Stress, amplitude: 2.0, omega: 1.0, start_time: 0.0, steps_per_cycle: 200.0 };
    s.set_protocol(Protocol::Oscillation(osc), None).unwrap();
    s.advance(0.5, u64::MAX).unwrap();
    for r in s.take_records() {
        assert_eq!(r.imposed, 2.0 * r.time.sin());
        assert!((r.sigma[1] - r.imposed).abs() < 1e-8 * 2.0);
    }
}

#[test]
fn ramp_holds_each_stress_for_its_strain() {
    let mut s = sim(30, 0.6, 1.0, 7, 0.01);
    let ramp = Ramp { stresses: vec![1.0, 3.0, 1.0], hold: 0.05, start: 0.0 };
    s.set_protocol(Protocol::Ramp(ramp), None).unwrap();
    assert_eq!(s.advance(0.15, u64::MAX).unwrap(), Outcome::Reached);
    let recs = s.take_records();
    for r in &recs {
        let want = if r.protocol_strain < 0.05 {
            1.0
        } else if r.protocol_strain < 0.1 {
            3.0
        } else {
            1.0
        };
        assert_eq!(r.imposed, want);
        assert!((r.sigma[1] - want).abs() < 1e-8 * want);
    }
    // Each step begins with a row.
    for b in [0.05, 0.1] {
        let first = recs.iter().find(|r| r.protocol_strain >= b).unwrap();
        assert!(first.protocol_strain - b < 2e-3, "first row of the step at {b}: Γ = {}", first.protocol_strain);
    }
}

#[test]
fn protocols_are_validated_by_name() {
    let mut s = sim(20, 0.5, 1.0, 8, 0.01);
    let bad = |s: &mut Simulation, p: Protocol, name: &str| match s.set_protocol(p, None) {
        Err(SimError::OutOfRange { name: n, .. }) => assert_eq!(n, name),
        other => panic!("{name}: {other:?}"),
    };
    bad(&mut s, Protocol::rate(0.0), "shear_rate");
    bad(&mut s, Protocol::stress(f64::NAN), "stress");
    bad(
        &mut s,
        Protocol::Reversal(Reversal {
            control: Control::Rate(1.0),
            at: vec![2.0, 1.0],
            dense_every: 0.1,
            dense_window: 1.0,
        }),
        "reversal_strains",
    );
    bad(
        &mut s,
        Protocol::Oscillation(Oscillation {
            wave: Wave::Strain,
            amplitude: 0.1,
            omega: 0.0,
            start_time: 0.0,
            steps_per_cycle: 100.0,
        }),
        "omega",
    );
    bad(&mut s, Protocol::Ramp(Ramp { stresses: vec![], hold: 1.0, start: 0.0 }), "stresses");
    bad(&mut s, Protocol::Ramp(Ramp { stresses: vec![1.0], hold: 0.0, start: 0.0 }), "hold");
}
