//! Whole-engine checks at small N: balance, imposed stress, Coulomb, Lees–Edwards images,
//! reproducibility, hard cases, dilute limit, SPD resistance.

use forcespace_cell::{Cell, CellList, Vec2};
use forcespace_suspension::pair::PairBlocks;
use forcespace_suspension::resistance::{PairResistance, Singular};
use forcespace_suspension::*;
use nalgebra::DMatrix;

fn sim(n: usize, phi: f64, stress: f64, seed: u64, f: impl FnOnce(&mut Params)) -> Simulation {
    let p = random_packing(n, phi, seed, 5e-3).unwrap();
    let mut params = Params::new(stress);
    f(&mut params);
    let st = initial_state(&p, initial_kn(&params));
    // record_every tiny: one record per step.
    Simulation::new(params, st, 1e-12).unwrap()
}

fn check_records(recs: &[Record], what: &str) {
    assert!(!recs.is_empty());
    for r in recs {
        assert!(r.residual <= 1e-8, "{what}: residual {} at strain {}", r.residual, r.strain);
        assert!(r.stress_error <= 1e-8, "{what}: stress error {} at strain {}", r.stress_error, r.strain);
        assert!(r.coulomb <= 1.0 + 1e-12, "{what}: Coulomb violated {}", r.coulomb);
        assert!(r.eta.is_finite() && r.pressure.is_finite() && r.gdot.is_finite());
    }
}

#[test]
fn balance_stress_and_coulomb_every_step_dense() {
    for integ in [Integrator::Euler, Integrator::PredictorCorrector] {
        let mut s = sim(40, 0.78, 10.0, 1, |p| p.integrator = integ);
        s.advance(f64::INFINITY, 400).unwrap();
        let recs = s.take_records();
        assert_eq!(recs.len(), 400);
        check_records(&recs, "phi=0.78");
        assert!(recs.iter().any(|r| r.z > 0.0), "contacts formed");
    }
}

#[test]
fn snapshot_forces_balance_drag_on_every_particle() {
    let mut s = sim(40, 0.78, 10.0, 2, |_| {});
    s.advance(f64::INFINITY, 300).unwrap();
    let sn = s.snapshot().unwrap();
    let mut net = sn.drag.clone();
    for (k, &(i, j)) in sn.pairs.iter().enumerate() {
        let f = sn.contact_normal[k] + sn.contact_tangential[k] + sn.repulsion[k] + sn.lubrication[k];
        net[j] += f; // force of i on j acts on j
        net[i] -= f;
    }
    let scale = sn.contact_normal.iter().chain(&sn.lubrication).map(|v| v.norm()).fold(0.0, f64::max);
    for v in &net {
        assert!(v.norm() <= 1e-8 * scale, "net force {} (scale {scale})", v.norm());
    }
    assert!(sn.contact_state.iter().any(|&c| c >= 2));
}

#[test]
fn dilute_suspension_has_the_solvent_viscosity() {
    // Isolated spheres carry no stresslet: η_r − 1 comes from close pairs only, is ≥ 0
    // (dissipation) and vanishes as φ → 0.
    let excess = |phi: f64| {
        let mut s = sim(40, phi, 1.0, 3, |_| {});
        s.advance(f64::INFINITY, 30).unwrap();
        s.take_records().iter().map(|r| r.eta - 1.0).fold(0.0, f64::max)
    };
    let (a, b) = (excess(0.02), excess(0.002));
    assert!((0.0..0.02).contains(&a), "phi=0.02: eta-1 = {a}");
    assert!((0.0..1e-6).contains(&b), "phi=0.002: eta-1 = {b}");
}

#[test]
fn same_seed_same_trajectory_bitwise() {
    let run = || {
        let mut s = sim(40, 0.78, 10.0, 4, |_| {});
        s.advance(f64::INFINITY, 150).unwrap();
        s.state()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    let mut c = sim(40, 0.78, 10.0, 5, |_| {});
    c.advance(f64::INFINITY, 150).unwrap();
    assert_ne!(a.positions, c.state().positions);
}

#[test]
fn lees_edwards_image_leaves_forces_unchanged() {
    let mut s = sim(40, 0.76, 10.0, 6, |_| {});
    s.advance(f64::INFINITY, 200).unwrap();
    let st = s.state();
    let cell = Cell::lees_edwards(st.lx, st.ly, st.strain).unwrap();
    let e0 = s.evaluate_now().unwrap();
    // Move every particle near the top through the sheared boundary to its image.
    let mut st2 = st.clone();
    let mut moved = 0;
    for p in &mut st2.positions {
        if p.y > st.ly - 4.0 {
            *p -= cell.b();
            moved += 1;
        }
    }
    assert!(moved > 0);
    let mut s2 = Simulation::new(s.params().clone(), st2, 1.0).unwrap();
    let e2 = s2.evaluate_now().unwrap();
    assert!((e0.gdot - e2.gdot).abs() < 1e-9 * e0.gdot.abs());
    for (a, b) in e0.v.iter().zip(&e2.v) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 1e-9 * (1.0 + a[c].abs()), "{a:?} vs {b:?}");
        }
    }
    for c in 0..3 {
        assert!((e0.sigma_total[c] - e2.sigma_total[c]).abs() < 1e-9 * (1.0 + e0.sigma_total[c].abs()));
    }
}

#[test]
fn tiny_gaps_still_solve_to_1e_8() {
    // Two particles squeezed to a gap of 1e-6 (δ = 1e-3) in a dense packing.
    let p = random_packing(40, 0.76, 7, 5e-3).unwrap();
    let cell = Cell::lees_edwards(p.l, p.l, 0.0).unwrap();
    let list = CellList::new(&cell, 3.0, &p.positions).unwrap();
    let mut pos = p.positions.clone();
    let mut used = vec![false; pos.len()];
    let mut count = 0;
    for pr in list.pairs() {
        if used[pr.i] || used[pr.j] {
            continue;
        }
        let rho = p.radii[pr.i] + p.radii[pr.j];
        let gap = pr.r - rho;
        if gap < 0.3 && gap > 0.0 {
            let n = pr.d / pr.r;
            // Move j along n so that h = 1e-6.
            let target = rho * (1.0 + 0.5e-6);
            pos[pr.j] += (target - pr.r) * n;
            used[pr.i] = true;
            used[pr.j] = true;
            count += 1;
        }
    }
    assert!(count > 3);
    let mut st = initial_state(&p, 1e4);
    st.positions = pos;
    let mut s = Simulation::new(Params::new(10.0), st, 1e-12).unwrap();
    let e = s.evaluate_now().unwrap();
    assert!(e.min_gap < 2e-6, "min gap {}", e.min_gap);
    let res = e.residual.expect("evaluate_now checks the solve residual");
    assert!(res <= 1e-8, "residual {res}");
    s.advance(f64::INFINITY, 50).unwrap();
    check_records(&s.take_records(), "tiny gaps");
}

#[test]
fn hard_cases_end_cleanly() {
    // φ = 0.80 at σ = 100: may jam; must end without error or NaN.
    let mut s = sim(40, 0.80, 100.0, 8, |p| p.jam_steps = 200);
    let out = s.advance(f64::INFINITY, 600).unwrap();
    assert!(matches!(out, Outcome::Steps | Outcome::Jammed));
    check_records(&s.take_records(), "phi=0.80 sigma=100");
    // Stiff contacts: ≤ 1% overlap with a fixed large k_n.
    let mut s = sim(40, 0.78, 10.0, 9, |p| p.stiffness = Stiffness::Fixed(1e5));
    s.advance(f64::INFINITY, 400).unwrap();
    let recs = s.take_records();
    check_records(&recs, "kn=1e5");
    assert!(recs.iter().all(|r| r.max_overlap <= 0.01));
}

#[test]
fn frictionless_runs_carry_no_tangential_forces() {
    let mut s = sim(40, 0.78, 10.0, 10, |p| p.mu_f = 0.0);
    s.advance(f64::INFINITY, 300).unwrap();
    let sn = s.snapshot().unwrap();
    assert!(sn.contact_state.iter().all(|&c| c <= 1));
    assert!(sn.contact_state.contains(&1));
    for r in s.take_records() {
        assert_eq!(r.frictional_fraction, 0.0);
    }
}

#[test]
fn resistance_matrix_is_spd_on_random_configurations() {
    for seed in 0..4 {
        let p = random_packing(40, 0.8, seed, 5e-3).unwrap();
        let cell = Cell::lees_edwards(p.l, p.l, 0.1 * seed as f64).unwrap();
        let n = p.positions.len();
        let mut m = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for (k, &a) in p.radii.iter().enumerate() {
            m[(3 * k, 3 * k)] += a;
            m[(3 * k + 1, 3 * k + 1)] += a;
            m[(3 * k + 2, 3 * k + 2)] += 4.0 / 3.0 * a * a * a;
        }
        let list = CellList::new(&cell, 3.5, &p.positions).unwrap();
        let mut npairs = 0;
        for pr in list.pairs() {
            let rho = p.radii[pr.i] + p.radii[pr.j];
            let h = 2.0 * pr.r / rho - 2.0;
            if h > 0.5 {
                continue;
            }
            npairs += 1;
            let b =
                PairBlocks::new(&PairResistance::new(p.radii[pr.i], p.radii[pr.j], Singular::at(h, 1e-3)), pr.d / pr.r);
            for a in 0..3 {
                for c in 0..3 {
                    m[(3 * pr.i + a, 3 * pr.i + c)] += b.kii[a][c];
                    m[(3 * pr.j + a, 3 * pr.j + c)] += b.kjj[a][c];
                    m[(3 * pr.i + a, 3 * pr.j + c)] += b.kij[a][c];
                    m[(3 * pr.j + c, 3 * pr.i + a)] += b.kij[a][c];
                }
            }
        }
        assert!(npairs > n);
        assert!((&m - m.transpose()).abs().max() <= 1e-12 * m.abs().max());
        let ev = m.clone().symmetric_eigen().eigenvalues;
        let min = ev.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(min > 0.0, "smallest eigenvalue {min}");
    }
}

#[test]
fn packing_reaches_0_82_without_overlap_and_refuses_beyond_the_limit() {
    let p = random_packing(60, 0.82, 11, 5e-3).unwrap();
    let area: f64 = p.radii.iter().map(|a| std::f64::consts::PI * a * a).sum();
    assert!((area / (p.l * p.l) - 0.82).abs() < 1e-12);
    let cell = Cell::lees_edwards(p.l, p.l, 0.0).unwrap();
    packing::check_no_overlap(&cell, &p.positions, &p.radii).unwrap();
    assert!(matches!(random_packing(60, 0.9, 1, 5e-3), Err(SimError::OutOfRange { name: "phi", .. })));
    assert!(matches!(random_packing(1, 0.5, 1, 5e-3), Err(SimError::OutOfRange { name: "n", .. })));
    let q = random_packing(60, 0.82, 11, 5e-3).unwrap();
    assert_eq!(p, q);
}

#[test]
fn bad_parameters_name_themselves() {
    let p = random_packing(40, 0.5, 1, 5e-3).unwrap();
    for (f, name) in [
        (Box::new(|p: &mut Params| p.stress = -1.0) as Box<dyn Fn(&mut Params)>, "stress"),
        (Box::new(|p: &mut Params| p.stress = f64::NAN), "stress"),
        (Box::new(|p: &mut Params| p.delta = 0.0), "delta"),
        (Box::new(|p: &mut Params| p.disp_max = 0.0), "disp_max"),
        (Box::new(|p: &mut Params| p.mu_f = -1.0), "mu_f"),
    ] {
        let mut params = Params::new(10.0);
        f(&mut params);
        let e = Simulation::new(params, initial_state(&p, 1e4), 0.01).err().expect("must fail");
        assert!(e.to_string().starts_with(name), "{e}");
    }
    let mut st = initial_state(&p, 1e4);
    st.positions[0] = Vec2::new(f64::INFINITY, 0.0);
    assert!(Simulation::new(Params::new(10.0), st, 0.01).is_err());
}

#[test]
#[ignore = "long: shear thickening and stiffness adaptation (run with --ignored)"]
fn shear_thickening_and_overlap_adaptation() {
    let mut etas = Vec::new();
    for &sigma in &[1.0, 100.0] {
        let mut s = sim(100, 0.76, sigma, 12, |_| {});
        s.advance(1.5, u64::MAX).unwrap();
        let recs = s.take_records();
        let tail: Vec<&Record> = recs.iter().filter(|r| r.strain > 0.75).collect();
        let eta = tail.iter().map(|r| r.eta).sum::<f64>() / tail.len() as f64;
        let ov = tail.iter().map(|r| r.max_overlap).fold(0.0, f64::max);
        println!("sigma={sigma}: eta={eta} max_overlap(after 0.75)={ov} kn={}", s.state().kn);
        if sigma == 100.0 {
            assert!(ov <= 0.03, "overlap {ov}");
        }
        etas.push(eta);
    }
    assert!(etas[1] > 1.5 * etas[0], "{etas:?}");
}
