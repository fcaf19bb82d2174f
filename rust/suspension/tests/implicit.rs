//! The implicit (backward-Euler) contact-spring step, `Integrator::Implicit` (issue 20): the
//! exact discrete map on an isolated spring–dashpot pair, stability far beyond the explicit
//! limit on a sheared dense network, Coulomb's cone, the stiffness rule, and resumes.
//!
//! Two equal spheres (a = 1) alone in a large box, normal along x, frictionless: the overlap
//! length δ obeys `(a + 2X) δ̇ = −2 k δ` (k = k_n ρ/2, X the dashpot's XA11), rate
//! `λ = 2k/(a + 2X)`. The implicit step is backward Euler for the springs,
//! `δ' = δ/(1 + λ dt)`: it never overshoots; explicit Euler is `δ' = δ (1 − λ dt)`, unstable
//! for `λ dt > 2`.

use forcespace_cell::Vec2;
use forcespace_suspension::*;

const KN: f64 = 1e4;
const TR: f64 = 1e-3;

fn pair_sim(integrator: Integrator, disp_max: f64) -> Simulation {
    let mut p = Params::new(1e-9);
    p.dashpot = Dashpot::Relaxation { time: TR };
    p.stiffness = Stiffness::Fixed(KN);
    p.repulsion = false;
    p.mu_f = 0.0;
    p.integrator = integrator;
    p.disp_max = disp_max;
    let st = State {
        lx: 24.0,
        ly: 24.0,
        strain: 0.0,
        time: 0.0,
        step: 0,
        positions: vec![Vec2::new(10.0, 12.0), Vec2::new(11.98, 12.0)],
        radii: vec![1.0, 1.0],
        kn: KN,
        pairs: Pairs::Contacts(Vec::new()),
        carry: Carry::default(),
    };
    Simulation::new(p, st, 1e-12).unwrap()
}

/// λ of the isolated pair: k = k_n (ρ/2) = k_n, X = XA11 = k_n t_r (docs of `dashpot`).
fn lambda() -> f64 {
    2.0 * KN / (1.0 + 2.0 * KN * TR)
}

#[test]
fn the_implicit_step_on_an_isolated_contact_is_the_backward_euler_map_of_its_spring_dashpot() {
    // disp_max large enough that dt grows to many times the explicit limit 2/λ ≈ 2.1e-3.
    let lam = lambda();
    let mut s = pair_sim(Integrator::Implicit, 0.05);
    s.advance(f64::INFINITY, 60).unwrap();
    let recs = s.take_records();
    let overlaps: Vec<f64> = recs.iter().map(|r| -r.min_gap).collect();
    let dts: Vec<f64> = recs.iter().map(|r| r.dt).collect();
    let mut beyond = 0;
    assert!(overlaps[1] > 0.0 && overlaps[1] < overlaps[0], "first step: {} -> {}", overlaps[0], overlaps[1]);
    for k in 0..recs.len() - 1 {
        if overlaps[k + 1] <= 0.0 {
            break; // the contact has opened
        }
        let want = 1.0 / (1.0 + lam * dts[k]);
        let got = overlaps[k + 1] / overlaps[k];
        // Round-off: the overlap is read from positions of size ~10 (ulp 2e-15).
        let tol = 1e-9 + 1e-14 / overlaps[k + 1];
        assert!((got - want).abs() < tol, "step {k}: ratio {got}, backward-Euler map {want} (dt {})", dts[k]);
        assert!(got > 0.0 && got < 1.0, "step {k}: the overlap must decay monotonically, ratio {got}");
        if k > 0 {
            assert!(dts[k] <= IMPLICIT_DT_GROWTH * dts[k - 1] * (1.0 + 1e-15), "dt grew by more than the bound");
        }
        if lam * dts[k] > 2.0 {
            beyond += 1;
        }
    }
    assert!(beyond >= 5, "only {beyond} steps beyond the explicit stability limit: the test does not test it");
}

#[test]
fn at_small_steps_the_implicit_contact_follows_the_exact_exponential() {
    let lam = lambda();
    let mut s = pair_sim(Integrator::Implicit, 1e-5);
    s.advance(f64::INFINITY, 2000).unwrap();
    let recs = s.take_records();
    let d0 = -recs[0].min_gap;
    for r in recs.iter().filter(|r| -r.min_gap > 0.1 * d0) {
        let exact = d0 * (-lam * r.time).exp();
        // First order in λ dt (≤ 1e-2 here) accumulated over λ t ≤ ln 10.
        assert!((-r.min_gap / exact - 1.0).abs() < 0.03, "t = {}: overlap {} vs exact {exact}", r.time, -r.min_gap);
    }
}

/// A sheared dense network: N = 100, φ = 0.76, σ = 10σ0, k_n = 1e4 fixed (the explicit
/// steps saturate at the springs' stability limit there, dt ≈ 6.5e-4, whatever disp_max).
fn network(integrator: Integrator, disp_max: f64, state: Option<State>) -> Simulation {
    network_rec(integrator, disp_max, state, 0.01)
}

fn network_rec(integrator: Integrator, disp_max: f64, state: Option<State>, record_every: f64) -> Simulation {
    let pk = random_packing(100, 0.76, 11, 5e-3).unwrap();
    let mut p = Params::new(10.0);
    p.stiffness = Stiffness::Fixed(1e4);
    p.integrator = integrator;
    p.disp_max = disp_max;
    let st = state.unwrap_or_else(|| initial_state(&pk, 1e4));
    Simulation::new(p, st, record_every).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn mean_err(x: &[f64], blocks: usize) -> (f64, f64) {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let size = x.len() / blocks;
    let bm: Vec<f64> = (0..blocks).map(|b| x[b * size..(b + 1) * size].iter().sum::<f64>() / size as f64).collect();
    let v = bm.iter().map(|b| (b - m).powi(2)).sum::<f64>() / (blocks - 1) as f64;
    (m, (v / blocks as f64).sqrt())
}

/// Rows past strain `from`.
fn after(rs: &[Record], from: f64) -> Vec<Record> {
    rs.iter().filter(|r| r.strain >= from).copied().collect()
}

#[test]
fn the_implicit_step_is_stable_ten_times_beyond_the_explicit_limit_and_accurate_below() {
    // A dense sheared state: 0.2 strain of explicit shear from the packing.
    let mut warm = network(Integrator::Euler, 1e-3, None);
    warm.advance(0.2, u64::MAX).unwrap();
    let start = warm.state();
    // Explicit Euler's own steps (its stability limit) and its stress state over strain 0.3–1.2.
    let mut exp = network(Integrator::Euler, 1e-3, Some(start.clone()));
    exp.advance(1.2, u64::MAX).unwrap();
    let er = exp.take_records();
    let dt_exp = median(er.iter().map(|r| r.dt).collect());
    let ov_exp = er.iter().map(|r| r.max_overlap).fold(0.0, f64::max);
    let check_rows = |rs: &[Record]| {
        for r in rs {
            assert!(
                r.max_overlap < 3.0 * ov_exp.max(1e-3),
                "strain {}: overlap {} (explicit ≤ {ov_exp})",
                r.strain,
                r.max_overlap
            );
            assert!(r.pressure.is_finite() && r.gdot.is_finite() && r.gdot > 0.0, "strain {}: {r:?}", r.strain);
            assert!(r.coulomb <= 1.0 + 1e-12, "Coulomb ratio {}", r.coulomb);
            assert!(r.stress_error < 1e-8, "stress condition {}", r.stress_error);
        }
    };
    // Stability: disp_max = 3e-2 puts the median step 10× beyond explicit Euler's; nothing
    // grows (its stress is off by ~20% there: accuracy, not stability, ends the range).
    let mut big = network(Integrator::Implicit, 3e-2, Some(start.clone()));
    assert_eq!(big.advance(0.7, u64::MAX).unwrap(), Outcome::Reached);
    let br = big.take_records();
    let dt_big = median(br.iter().map(|r| r.dt).collect());
    assert!(dt_big > 10.0 * dt_exp, "implicit median dt {dt_big} vs explicit {dt_exp}");
    check_rows(&br);
    // Accuracy: at disp_max = 3e-3 (median dt several times explicit Euler's) the same mean P
    // and μ within 3 combined errors (8 blocks each).
    let mut imp = network(Integrator::Implicit, 3e-3, Some(start));
    assert_eq!(imp.advance(1.2, u64::MAX).unwrap(), Outcome::Reached);
    let ir = imp.take_records();
    check_rows(&ir);
    let dt_imp = median(ir.iter().map(|r| r.dt).collect());
    assert!(dt_imp > 3.0 * dt_exp, "implicit median dt {dt_imp} vs explicit {dt_exp}");
    let (le, li) = (after(&er, 0.3), after(&ir, 0.3));
    for (name, f) in [("P", (|r: &Record| r.pressure) as fn(&Record) -> f64), ("mu", |r: &Record| r.mu)] {
        let (me, se) = mean_err(&le.iter().map(f).collect::<Vec<_>>(), 8);
        let (mi, si) = mean_err(&li.iter().map(f).collect::<Vec<_>>(), 8);
        assert!(
            (me - mi).abs() < 3.0 * (se * se + si * si).sqrt(),
            "{name}: explicit {me} ± {se}, implicit {mi} ± {si}"
        );
    }
}

#[test]
fn a_resumed_run_is_bitwise_the_uninterrupted_one() {
    // The checkpoint holds the step history (the implicit dt, the lagged slip, the stiffness
    // window, jam counts) and the matrix pattern (its pairs in order, build strain and
    // displacements): a run resumed from it takes the uninterrupted run's steps bit for bit,
    // through pattern rebuilds and stiffness changes.
    for integ in [Integrator::Implicit, Integrator::Euler] {
        let mk = |st: Option<State>| {
            let pk = random_packing(100, 0.76, 11, 5e-3).unwrap();
            let mut p = Params::new(10.0);
            p.stiffness = Stiffness::Auto { kn: 1e5, max_overlap: 0.03, window: 50 };
            p.min_overlap = 0.015;
            p.integrator = integ;
            p.disp_max = 3e-3;
            Simulation::new(p, st.unwrap_or_else(|| initial_state(&pk, 1e5)), 1e-12).unwrap()
        };
        let mut a = mk(None);
        a.advance(f64::INFINITY, 700).unwrap();
        let mid = a.state();
        assert!(mid.pairs.pattern().is_some());
        a.take_records();
        let r0 = a.rebuilds;
        a.advance(f64::INFINITY, 1500).unwrap();
        assert!(a.rebuilds > r0, "{integ:?}: no pattern rebuild after the resume point: the test does not test it");
        let ra = a.take_records();
        assert!(ra.windows(2).any(|w| w[0].kn != w[1].kn), "{integ:?}: no stiffness change: the test does not test it");
        let mut b = mk(Some(mid.clone()));
        b.advance(f64::INFINITY, 1500).unwrap();
        assert_eq!(ra, b.take_records(), "{integ:?}: resumed records");
        assert_eq!(a.state(), b.state(), "{integ:?}: resumed state");
        // Without the history and pattern the resumed run is another trajectory.
        let mut c = mk(Some(State { carry: Carry::default(), pairs: Pairs::Contacts(mid.pairs.contacts()), ..mid }));
        c.advance(f64::INFINITY, 1500).unwrap();
        assert_ne!(ra, c.take_records());
    }
}

#[test]
fn the_stiffness_rule_softens_stiff_springs_into_its_band_and_freezes() {
    // Springs 10x too stiff for 3% (k_n = 1e5 at 10σ0): softened until the largest overlap of
    // a window lies in [min_overlap, max_overlap]; no change after the freeze strain.
    let pk = random_packing(100, 0.76, 11, 5e-3).unwrap();
    let mut p = Params::new(10.0);
    p.stiffness = Stiffness::Auto { kn: 1e5, max_overlap: 0.03, window: 100 };
    p.min_overlap = 0.015;
    p.stiffness_freeze_strain = Some(1.0);
    p.integrator = Integrator::Implicit;
    p.disp_max = 3e-3;
    let mut s = Simulation::new(p, initial_state(&pk, 1e5), 0.01).unwrap();
    let out = s.advance(1.3, u64::MAX).unwrap();
    let recs = s.take_records();
    assert_eq!(out, Outcome::Reached, "last row {:?}", recs.last());
    let kn_at = |g: f64| recs.iter().find(|r| r.strain >= g).unwrap().kn;
    assert!(kn_at(1.0) < 0.3e5, "k_n not softened: {}", kn_at(1.0));
    let frozen: Vec<&Record> = recs.iter().filter(|r| r.strain >= 1.0 + 0.02).collect();
    assert!(frozen.iter().all(|r| r.kn == frozen[0].kn), "k_n changed after the freeze strain");
    let ov = recs.iter().filter(|r| r.strain >= 0.7).map(|r| r.max_overlap).fold(0.0, f64::max);
    assert!((0.01..0.035).contains(&ov), "largest overlap {ov} after softening");
    // Never softened without min_overlap (the old rule).
    let mut q = Params::new(10.0);
    q.stiffness = Stiffness::Auto { kn: 1e5, max_overlap: 0.03, window: 100 };
    q.min_overlap = 0.0;
    q.integrator = Integrator::Implicit;
    q.disp_max = 3e-3;
    let mut s = Simulation::new(q, initial_state(&pk, 1e5), 0.01).unwrap();
    s.advance(0.3, u64::MAX).unwrap();
    assert!(s.take_records().iter().all(|r| r.kn == 1e5));
}

#[test]
fn the_stiffness_floor_stops_the_softening_at_kn_min() {
    // The same springs 10x too stiff for 3%: with a floor of 4e4 (above where the band alone
    // takes them) the softening stops at the floor and never goes below it; the floor does not
    // raise a k_n that starts at it, and a floor above the initial k_n is refused by name.
    let pk = random_packing(100, 0.76, 11, 5e-3).unwrap();
    let mk = |kn_min: f64| {
        let mut p = Params::new(10.0);
        p.stiffness = Stiffness::Auto { kn: 1e5, max_overlap: 0.03, window: 100 };
        p.min_overlap = 0.015;
        p.kn_min = kn_min;
        p.integrator = Integrator::Implicit;
        p.disp_max = 3e-3;
        p
    };
    let mut s = Simulation::new(mk(4e4), initial_state(&pk, 1e5), 0.01).unwrap();
    s.advance(1.0, u64::MAX).unwrap();
    let recs = s.take_records();
    assert!(
        recs.iter().all(|r| r.kn >= 4e4),
        "below the floor: {:?}",
        recs.iter().map(|r| r.kn).fold(f64::MAX, f64::min)
    );
    assert!(recs.iter().any(|r| r.kn == 4e4), "the floor was never reached: the test does not test it");
    let err = Simulation::new(mk(2e5), initial_state(&pk, 1e5), 0.01).err().expect("a floor above k_n accepted");
    assert!(format!("{err}").contains("kn_min"), "{err}");
}
