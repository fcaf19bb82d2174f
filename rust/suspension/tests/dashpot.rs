//! The contact dashpots on exact two-sphere cases, and the engine options that came with them
//! (time-step rule, rotation stresslet, threads, starting states, stalls).
//!
//! Two equal spheres (a = 1) alone in a large box, normal along x: each feels the drag `a U`
//! and the pair's normal resistance `X` (XA11 = −XA12). A normal pair force F (of i on j)
//! separates them at `u_j − u_i = 2F/(a + 2X)`.

use forcespace_cell::Vec2;
use forcespace_suspension::*;

const KN: f64 = 1e4;
const TR: f64 = 1e-3;
const DELTA: f64 = 1e-3;

fn params(stress: f64, dashpot: Dashpot) -> Params {
    let mut p = Params::new(stress);
    p.dashpot = dashpot;
    p.stiffness = Stiffness::Fixed(KN);
    p.repulsion = false;
    p.integrator = Integrator::Euler;
    p
}

fn pair_state(xi: Vec2, xj: Vec2) -> State {
    State {
        lx: 24.0,
        ly: 24.0,
        strain: 0.0,
        time: 0.0,
        step: 0,
        positions: vec![xi, xj],
        radii: vec![1.0, 1.0],
        kn: KN,
        pairs: Pairs::Contacts(Vec::new()),
        carry: Carry::default(),
    }
}

/// Rate of the exponential relaxation of the overlap of an isolated contact: `2 k_n/(a + 2X)`.
fn relaxation_rate(x: f64) -> f64 {
    2.0 * KN / (1.0 + 2.0 * x)
}

/// Fits the decay rate of the overlap −h(t) over the records with overlap in (lo, hi).
fn fitted_rate(recs: &[Record], lo: f64, hi: f64) -> f64 {
    let pts: Vec<(f64, f64)> =
        recs.iter().filter(|r| -r.min_gap > lo && -r.min_gap < hi).map(|r| (r.time, (-r.min_gap).ln())).collect();
    assert!(pts.len() > 50, "{} points", pts.len());
    let m = pts.len() as f64;
    let (st, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mt, my) = (st / m, sy / m);
    let (num, den) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + (p.0 - mt) * (p.1 - my), a.1 + (p.0 - mt).powi(2)));
    -num / den
}

#[test]
fn an_isolated_overlap_relaxes_at_the_dashpot_rate() {
    // Overlap 1% of the radius, released under a negligible imposed stress.
    for (dashpot, x) in [(Dashpot::Relaxation { time: TR }, KN * TR), (Dashpot::Lubrication, 0.25 / DELTA)] {
        let mut p = params(1e-6, dashpot);
        p.disp_max = 2e-6;
        let st = pair_state(Vec2::new(10.0, 12.0), Vec2::new(11.99, 12.0));
        let mut s = Simulation::new(p, st, 1e-12).unwrap();
        s.advance(f64::INFINITY, 20_000).unwrap();
        let recs = s.take_records();
        let rate = fitted_rate(&recs, 2e-3, 9e-3);
        let want = relaxation_rate(x);
        assert!((rate / want - 1.0).abs() < 5e-3, "{dashpot:?}: rate {rate}, formula {want}");
    }
}

#[test]
fn relaxation_dashpot_keeps_its_relaxation_time_when_kn_changes() {
    // Normal coefficient 4 k_n t_r g1: for equal spheres XA11 = k_n t_r, so the relaxation
    // time (1 + 2 k_n t_r)/(2 k_n) → t_r when the dashpot dominates the drag.
    for kn in [1e3, 1e4, 1e5] {
        let r = dashpot::relaxation_resistance(1.0, 1.0, kn, TR, DELTA);
        assert!((r.xa[0] - kn * TR).abs() < 1e-9 * kn);
        let t = (1.0 + 2.0 * r.xa[0]) / (2.0 * kn);
        assert!((t - TR).abs() < 0.51 / kn, "kn {kn}: relaxation time {t}");
    }
}

/// Normal component (along n, i → j) of the hydrodynamic force of i on j from a snapshot of a
/// two-sphere run, its model (true: in contact), the pair's n and the affine normal approach
/// velocity u_n∞ = γ̇ d_y n_x.
fn pair_normal_force(s: &mut Simulation) -> Option<(f64, bool, f64, f64)> {
    let sn = s.snapshot().unwrap();
    if sn.pairs.is_empty() {
        return None;
    }
    let d = {
        let cell = forcespace_cell::Cell::lees_edwards(sn.cell[0], sn.cell[1], sn.strain).unwrap();
        cell.minimum_image(sn.positions[1] - sn.positions[0]).0
    };
    let r = d.norm();
    let n = d / r;
    let h = r - 2.0;
    let contact = sn.contact_state[0] != 0;
    let f = if contact { sn.dashpot[0] } else { sn.lubrication[0] };
    Some((f.dot(&n), contact, h, sn.gdot * d.y * n.x))
}

#[test]
fn the_pair_force_entering_contact_follows_each_dashpot() {
    // j above-left of i on the compressional axis of the shear, a gap of 3e-4 away: it is
    // carried onto i and touches.
    // On both sides of h = 0 the normal force of i on j is −X u_n∞/(a + 2X) (inertialess
    // two-body balance), X the normal coefficient of the model acting: lubrication
    // 1/(4(h + δ)), then the dashpot. With the frozen-lubrication dashpot the force is
    // continuous across contact; with the relaxation dashpot it drops by the ratio of the two
    // coefficients' formula — nothing else changes.
    for dashpot in [Dashpot::Lubrication, Dashpot::Relaxation { time: TR }] {
        let mut p = params(1.0, dashpot);
        p.disp_max = 1e-5;
        let r0 = 2.0003 / 2f64.sqrt();
        let st = pair_state(Vec2::new(12.0, 12.0), Vec2::new(12.0 - r0, 12.0 + r0));
        let mut s = Simulation::new(p, st, 1.0).unwrap();
        let mut before = None;
        let mut after = None;
        for _ in 0..400_000 {
            s.advance(f64::INFINITY, 1).unwrap();
            let Some((f, contact, h, un)) = pair_normal_force(&mut s) else { continue };
            if !contact && h > 0.0 && h < 1e-4 && un < 0.0 {
                before = Some((f, h, un));
            }
            if contact {
                after = Some((f, h, un));
                break;
            }
        }
        let (fb, hb, ub) = before.expect("approach recorded");
        let (fa, ha, ua) = after.expect("contact reached");
        let xl = 0.25 / (hb / 1.0 + DELTA); // reduced gap = surface gap for a = 1 (ρ/2 = 1)
        let want_b = -xl * ub / (1.0 + 2.0 * xl);
        assert!((fb / want_b - 1.0).abs() < 2e-2, "{dashpot:?} before: {fb} vs {want_b} (h {hb})");
        let xd = match dashpot {
            Dashpot::Lubrication => 0.25 / DELTA,
            Dashpot::Relaxation { time } => KN * time,
        };
        let want_a = -xd * ua / (1.0 + 2.0 * xd);
        eprintln!(
            "{dashpot:?}: before h = {hb:.2e} F = {fb:.6} (formula {want_b:.6}); in contact h = {ha:.2e} F = {fa:.6} (formula {want_a:.6})"
        );
        assert!((fa / want_a - 1.0).abs() < 2e-2, "{dashpot:?} after: {fa} vs {want_a} (h {ha})");
        if dashpot == Dashpot::Lubrication {
            assert!((fa / fb - 1.0).abs() < 3e-2, "frozen lubrication is continuous: {fb} → {fa}");
        }
    }
}

fn dense(n: usize, threads: usize, f: impl FnOnce(&mut Params)) -> Simulation {
    let pk = random_packing(n, 0.78, 11, 5e-3).unwrap();
    let mut p = Params::new(10.0);
    p.threads = threads;
    f(&mut p);
    let kn = initial_kn(&p);
    Simulation::new(p, initial_state(&pk, kn), 1e-12).unwrap()
}

#[test]
fn results_are_bitwise_identical_for_every_thread_count() {
    let run = |threads| {
        let mut s = dense(60, threads, |_| {});
        s.advance(f64::INFINITY, 150).unwrap();
        (s.state(), s.take_records())
    };
    let (a, ra) = run(1);
    for t in [2, 3] {
        let (b, rb) = run(t);
        assert_eq!(a, b, "threads = {t}");
        assert_eq!(ra, rb, "records, threads = {t}");
    }
}

#[test]
fn a_dense_factorization_tail_on_two_threads_is_reproducible_and_matches_one_thread() {
    // N = 500: the factorization has a dense trailing block (serial; the per-pair work runs on
    // the pool's threads).
    let run = |threads| {
        let mut s = dense(500, threads, |_| {});
        s.advance(f64::INFINITY, 40).unwrap();
        (s.state(), s.take_records())
    };
    let (a, ra) = run(2);
    let (b, rb) = run(2);
    assert_eq!(a, b, "two runs on 2 threads");
    assert_eq!(ra, rb, "records of two runs on 2 threads");
    let (c, rc) = run(1);
    assert_eq!(a, c, "2 threads against 1");
    assert_eq!(ra, rc, "records, 2 threads against 1");
}

#[test]
fn viscosity_parts_add_up_and_the_dashpot_part_is_reported() {
    for dashpot in [Dashpot::Relaxation { time: TR }, Dashpot::Lubrication] {
        let mut s = dense(60, 1, |p| p.dashpot = dashpot);
        s.advance(f64::INFINITY, 300).unwrap();
        let recs = s.take_records();
        assert!(recs.iter().any(|r| r.z > 0.0));
        for r in &recs {
            let sum = r.eta_hydro + r.eta_contact + r.eta_rep + r.eta_dashpot;
            assert!((sum / r.eta - 1.0).abs() < 1e-8, "{dashpot:?}: parts {sum} vs eta {}", r.eta);
            if r.z == 0.0 {
                assert_eq!(r.eta_dashpot, 0.0);
            }
        }
        assert!(recs.iter().any(|r| r.eta_dashpot.abs() > 0.0));
    }
}

#[test]
fn snapshot_dashpot_is_the_hydrodynamic_part_of_the_contact_force() {
    let mut s = dense(60, 1, |_| {});
    s.advance(f64::INFINITY, 300).unwrap();
    let sn = s.snapshot().unwrap();
    let mut contacts = 0;
    for k in 0..sn.pairs.len() {
        if sn.contact_state[k] == 0 {
            assert_eq!(sn.dashpot[k], Vec2::zeros());
        } else {
            contacts += 1;
            // Contact force = springs + dashpot; the springs' normal part pushes j away.
            let spring = sn.contact_normal[k] + sn.contact_tangential[k] - sn.dashpot[k];
            assert!(spring.norm() > 0.0);
        }
    }
    assert!(contacts > 0);
}

#[test]
fn rotation_stresslet_choice_changes_only_the_stress_of_rotating_pairs() {
    use forcespace_suspension::pair::velocity_stresslet;
    use forcespace_suspension::resistance::{PairResistance, Singular};
    let r = PairResistance::new(1.0, 1.4, Singular::at(0.01, DELTA));
    let n = Vec2::new(0.8, 0.6);
    let (qi, qj) = ([0.3, -0.1, 0.0], [-0.2, 0.4, 0.0]);
    assert_eq!(
        velocity_stresslet(&r, n, qi, qj, RotationStresslet::Yh),
        velocity_stresslet(&r, n, qi, qj, RotationStresslet::Ym)
    );
    let (qi, qj) = ([0.3, -0.1, 0.7], [-0.2, 0.4, -0.5]);
    let a = velocity_stresslet(&r, n, qi, qj, RotationStresslet::Yh);
    let b = velocity_stresslet(&r, n, qi, qj, RotationStresslet::Ym);
    assert!((a[1] - b[1]).abs() > 1e-6);
    // The difference is the rotation term with (YH − YM) coefficients.
    let t = Vec2::new(-n.y, n.x);
    let dyh = [(r.yh[0] + r.yh[2]) - (r.ym[0] + r.ym[2]), (r.yh[1] + r.yh[3]) - (r.ym[1] + r.ym[3])];
    let w = -(dyh[0] * qi[2] + dyh[1] * qj[2]);
    let want_xy = w * (t.x * n.y + t.y * n.x);
    assert!((a[1] - b[1] - want_xy).abs() < 1e-12 * (1.0 + want_xy.abs()));
}

#[test]
fn a_state_with_overlaps_and_a_shear_offset_is_continued() {
    // A sheared, compressed configuration: the packing sheared affinely to strain 0.37
    // (Lees–Edwards offset 0.37 Ly) and scaled into a smaller box (overlaps of ~1%).
    let pk = random_packing(60, 0.76, 3, 5e-3).unwrap();
    let c = 0.99;
    let mut st = initial_state(&pk, 1e4);
    st.lx *= c;
    st.ly *= c;
    st.strain = 0.37;
    for x in &mut st.positions {
        *x = Vec2::new(x.x + 0.37 * x.y, x.y) * c;
    }
    let mut p = Params::new(10.0);
    p.stiffness = Stiffness::Fixed(1e4);
    let mut s = Simulation::new(p, st, 1e-12).unwrap();
    let e = s.evaluate_now().unwrap();
    assert!(e.n_contacts > 0 && e.max_overlap > 0.0, "the start has contacts");
    s.advance(f64::INFINITY, 100).unwrap();
    let recs = s.take_records();
    assert!((recs[0].strain - 0.37).abs() < 1e-12);
    for r in &recs {
        assert!(r.residual < 1e-8 && r.stress_error < 1e-8 && r.eta.is_finite());
    }
}

#[test]
fn a_crawl_below_the_shear_rate_floor_ends_as_stalled() {
    let mut s = dense(40, 1, |p| {
        p.min_shear_rate = 1e9;
        p.jam_steps = 20;
    });
    assert_eq!(s.advance(f64::INFINITY, 1000).unwrap(), Outcome::Stalled);
    assert_eq!(s.state().step, 20);
}

#[test]
fn stretches_recovered_from_a_snapshot_give_back_its_velocities() {
    // A sheared state's snapshot (positions, velocities, tangential contact forces): a new run
    // from its positions without stretches, then the stretches set from the forces, evaluates
    // to the same shear rate and velocities; with unstretched springs it does not.
    for dashpot in [Dashpot::Relaxation { time: TR }, Dashpot::Lubrication] {
        let mut s = dense(60, 1, |p| {
            p.dashpot = dashpot;
            p.stiffness = Stiffness::Fixed(1e4);
        });
        s.advance(f64::INFINITY, 400).unwrap();
        let e = s.evaluate_now().unwrap();
        let sn = s.snapshot().unwrap();
        let forces: Vec<(usize, usize, Vec2)> = sn
            .pairs
            .iter()
            .zip(&sn.contact_tangential)
            .zip(&sn.contact_state)
            .filter(|(_, c)| **c >= 2)
            .map(|((&(i, j), &f), _)| (i, j, f))
            .collect();
        assert!(forces.len() > 10);
        let mut st = s.state();
        if let Pairs::Pattern(p) = &mut st.pairs {
            p.stretch.iter_mut().for_each(|s| *s = None);
        }
        let mut fresh = Simulation::new(s.params().clone(), st.clone(), 1.0).unwrap();
        let bare = fresh.evaluate_now().unwrap();
        let mut r = Simulation::new(s.params().clone(), st, 1.0).unwrap();
        let set = r.set_stretch_from_forces(&e.v, e.gdot, &forces).unwrap();
        assert_eq!(set, forces.len());
        let back = r.evaluate_now().unwrap();
        assert!((back.gdot / e.gdot - 1.0).abs() < 1e-9, "{dashpot:?}: rate {} vs {}", back.gdot, e.gdot);
        let vmax = e.v.iter().map(|q| q[0].abs().max(q[1].abs())).fold(0.0, f64::max);
        for (a, b) in back.v.iter().zip(&e.v) {
            assert!((a[0] - b[0]).abs() < 1e-8 * vmax && (a[1] - b[1]).abs() < 1e-8 * vmax);
        }
        assert!((bare.gdot / e.gdot - 1.0).abs() > 1e-3, "unstretched springs change the state");
    }
}

#[test]
fn a_continued_record_grid_records_the_rows_an_uninterrupted_run_does() {
    let mut a = dense(40, 1, |_| {});
    a.advance(0.03, u64::MAX).unwrap();
    let st = a.state();
    let rows_a: Vec<f64> = {
        let mut b = dense(40, 1, |_| {});
        b = Simulation::new(b.params().clone(), b.state(), 0.01).unwrap();
        b.advance(0.06, u64::MAX).unwrap();
        b.take_records().iter().map(|r| r.strain).collect()
    };
    // Resume at strain ~0.03 with the grid continued at the next multiple of 0.01.
    let mut r = Simulation::new(a.params().clone(), st.clone(), 0.01).unwrap();
    r.set_next_record(0.04).unwrap();
    r.advance(0.06, u64::MAX).unwrap();
    let rows_r: Vec<f64> = r.take_records().iter().map(|x| x.strain).collect();
    assert!(rows_r.iter().all(|&s| s >= 0.04 - 1e-12), "no off-grid row at the resume strain {}", st.strain);
    assert_eq!(rows_r.len(), rows_a.iter().filter(|&&s| s >= 0.04 - 1e-12).count());
    // Without it the first row is the resume state itself (off the grid).
    let mut plain = Simulation::new(a.params().clone(), st.clone(), 0.01).unwrap();
    plain.advance(0.05, u64::MAX).unwrap();
    assert!((plain.take_records()[0].strain - st.strain).abs() < 1e-15);
    assert!(r.set_next_record(f64::NAN).is_err());
}

#[test]
fn the_lagged_lfdem_rule_takes_its_sliding_speed_from_the_previous_step() {
    // LF_DEM's code measures the sliding speeds while it updates the springs after the move, so
    // its step uses the previous step's largest sliding speed: on the first step none (a larger
    // step than the current-speed rule whenever a contact slides faster than any particle
    // moves), afterwards the one of the step before.
    // LF_DEM's step is explicit Euler: the state and the steps are those of that integrator.
    let state = {
        let mut s = dense(60, 1, |p| {
            p.stiffness = Stiffness::Fixed(1e4);
            p.integrator = Integrator::Euler;
        });
        s.advance(f64::INFINITY, 300).unwrap();
        // A fresh start from this configuration: no step history (a checkpoint's carry would
        // hand the lagged rule the previous step's sliding speed).
        State { carry: Carry::default(), ..s.state() }
    };
    let first_dt = |rule| {
        let mut p = Params::new(10.0);
        p.stiffness = Stiffness::Fixed(1e4);
        p.integrator = Integrator::Euler;
        p.dt_rule = rule;
        let mut s = Simulation::new(p, state.clone(), 1e-12).unwrap();
        let e = s.evaluate_now().unwrap();
        s.advance(f64::INFINITY, 2).unwrap();
        let recs = s.take_records();
        (e, recs[0].dt, recs[1].dt)
    };
    let (e, lfdem, _) = first_dt(DtRule::Lfdem);
    let (_, lagged0, _) = first_dt(DtRule::LfdemLagged);
    let vmax = e.v.iter().map(|q| (q[0] * q[0] + q[1] * q[1]).sqrt()).fold(0.0, f64::max);
    assert!(e.max_slip > vmax, "a contact slides faster than any particle moves ({} vs {vmax})", e.max_slip);
    let p = Params::new(10.0);
    assert!((lfdem - p.disp_max / e.max_slip).abs() < 1e-12 * lfdem);
    assert!((lagged0 - (p.disp_max / vmax).min(p.disp_max / e.gdot.abs()).min(p.dt_max)).abs() < 1e-12 * lagged0);
    assert!(lagged0 > lfdem);
}
