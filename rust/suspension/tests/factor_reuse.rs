//! Factorization reuse (issue 20 item 2, `Params::factor_reuse_tol`): conjugate gradients
//! preconditioned with the last factorization give the direct solve's trajectory to the
//! tolerance, bitwise reproducibly, and a resumed run is bitwise the uninterrupted one.

use forcespace_suspension::*;

fn sim(tol: f64, integrator: Integrator, st: Option<State>) -> Simulation {
    let pk = random_packing(50, 0.78, 4, 5e-3).unwrap();
    let mut p = Params::new(10.0);
    p.stiffness = Stiffness::Fixed(1e4);
    p.integrator = integrator;
    p.factor_reuse_tol = tol;
    // record_every tiny: one record (and one residual check) per step.
    Simulation::new(p, st.unwrap_or_else(|| initial_state(&pk, 1e4)), 1e-12).unwrap()
}

/// `advance` in chunks of `chunk` steps, as the Python run loop calls it.
fn run(s: &mut Simulation, steps: u64, chunk: u64) -> Vec<Record> {
    let mut done = 0;
    while done < steps {
        let c = chunk.min(steps - done);
        assert_eq!(s.advance(f64::INFINITY, c).unwrap(), Outcome::Steps);
        done += c;
    }
    s.take_records()
}

#[test]
fn reuse_gives_the_direct_solves_stresses_to_the_tolerance() {
    for integ in [Integrator::Euler, Integrator::Implicit] {
        let mut off = sim(0.0, integ, None);
        let mut on = sim(1e-10, integ, None);
        let ra = run(&mut off, 300, 100);
        let rb = run(&mut on, 300, 100);
        let (ca, cb) = (off.solve_counts(), on.solve_counts());
        assert_eq!(ca.pcg_solves, 0);
        assert_eq!(ca.factorizations, ca.solves);
        assert!(cb.pcg_solves > cb.solves / 2, "{integ:?}: {cb:?}: the factorization was hardly reused");
        assert_eq!(cb.factorizations + cb.pcg_solves, cb.solves);
        assert!(cb.pcg_iterations >= cb.pcg_solves);
        let mut worst: f64 = 0.0;
        for (a, b) in ra.iter().zip(&rb) {
            // The residual column is the true residual of the solve, at the tolerance.
            assert!(b.residual <= 1e-10, "{integ:?}: residual {} at step strain {}", b.residual, b.strain);
            let scale = a.sigma.iter().map(|v| v.abs()).fold(0.0, f64::max);
            for c in 0..3 {
                worst = worst.max((a.sigma[c] - b.sigma[c]).abs() / scale);
            }
            worst = worst.max((a.pressure - b.pressure).abs() / a.pressure.abs());
            worst = worst.max((a.gdot - b.gdot).abs() / a.gdot.abs());
        }
        assert_eq!(ra.len(), rb.len());
        eprintln!("{integ:?}: reuse {cb:?}; largest relative difference of sigma, P, gdot {worst:e}");
        assert!(worst < 1e-6, "{integ:?}: largest relative difference of the stresses {worst:e}");
        assert!(worst > 0.0, "{integ:?}: bitwise equal: the reuse was not exercised");
    }
}

#[test]
fn reuse_is_bitwise_reproducible_and_a_resumed_run_is_the_uninterrupted_one() {
    let mut a = sim(1e-10, Integrator::Euler, None);
    let mut b = sim(1e-10, Integrator::Euler, None);
    let (ra, rb) = (run(&mut a, 250, 100), run(&mut b, 250, 100));
    assert_eq!(ra, rb);
    assert_eq!(a.state(), b.state());
    assert_eq!(a.solve_counts().pcg_iterations, b.solve_counts().pcg_iterations);
    // Resume: a checkpoint between two advance calls.
    let mid = a.state();
    let r0 = a.rebuilds;
    let ra = run(&mut a, 400, 100);
    assert!(a.rebuilds > r0, "no pattern rebuild after the resume point: the test does not test it");
    let mut c = sim(1e-10, Integrator::Euler, Some(mid));
    let rc = run(&mut c, 400, 100);
    assert_eq!(ra, rc, "resumed records");
    assert_eq!(a.state(), c.state(), "resumed state");
}

#[test]
fn reuse_off_is_the_default_and_bad_settings_name_themselves() {
    let p = Params::new(10.0);
    assert_eq!(p.factor_reuse_tol, 0.0);
    for (f, name) in [
        ((|p: &mut Params| p.factor_reuse_tol = -1e-10) as fn(&mut Params), "factor_reuse_tol"),
        (|p: &mut Params| p.factor_reuse_tol = 1e-2, "factor_reuse_tol"),
        (|p: &mut Params| p.factor_reuse_tol = f64::NAN, "factor_reuse_tol"),
        (|p: &mut Params| p.factor_reuse_max_iter = 0, "factor_reuse_max_iter"),
        (|p: &mut Params| p.factor_reuse_refactor_iter = p.factor_reuse_max_iter + 1, "factor_reuse_refactor_iter"),
    ] {
        let mut q = p.clone();
        f(&mut q);
        match q.validate() {
            Err(SimError::OutOfRange { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: expected OutOfRange, got {other:?}"),
        }
    }
}

#[test]
fn a_solve_that_does_not_converge_refactorizes() {
    // One iteration allowed at a tolerance it cannot reach: every reuse attempt fails, is
    // counted, and the evaluation is solved by a factorization.
    let pk = random_packing(50, 0.78, 4, 5e-3).unwrap();
    let mut p = Params::new(10.0);
    p.stiffness = Stiffness::Fixed(1e4);
    p.factor_reuse_tol = 1e-16;
    p.factor_reuse_max_iter = 1;
    p.factor_reuse_refactor_iter = 1;
    let mut s = Simulation::new(p, initial_state(&pk, 1e4), 1e-12).unwrap();
    let rs = run(&mut s, 50, 50);
    let c = s.solve_counts();
    assert!(c.pcg_failures > 0, "{c:?}");
    assert_eq!(c.factorizations + c.pcg_solves, c.solves, "{c:?}");
    let mut off = sim(0.0, Integrator::Euler, None);
    let ro = run(&mut off, 50, 50);
    assert_eq!(rs.len(), ro.len());
    assert!(rs.iter().all(|r| r.residual < 1e-10));
}
