//! The simulation's concepts pinned bitwise across its split into state, integrators,
//! updaters and writers (issue 33 item 2): for each integrator, the stiffness rule (k_n raised;
//! softened to its floor; a freeze strain), jam and stall detection, factorization reuse, rate control and a
//! reversal, a checksum of every time-series row, the final state (the pattern and carry
//! included), the snapshot's force split, the stretch inversion and an evaluation — through
//! resumes from the checkpoint between `advance` calls. Recorded from commit 98d4ff2, before
//! the split.
mod common;

use common::{Fnv, pinned_start};
use forcespace_cell::Vec2;
use forcespace_suspension::protocol::reversal::Reversal;
use forcespace_suspension::*;

fn hash_sim(h: &mut Fnv, s: &mut Simulation) {
    for r in s.take_records() {
        h.record(&r);
        h.f(r.protocol_strain);
        h.f(r.clock);
        h.f(r.imposed);
    }
    let st = s.state();
    h.end_state(&st);
    h.f(st.step as f64);
    let c = st.carry;
    for x in [c.dt_next, c.prev_max_slip, c.window_overlap, c.soften_overlap] {
        h.f(x);
    }
    h.f(c.soften_windows as f64);
    h.f(c.jam_count as f64);
    h.f(c.stall_count as f64);
    if let Some(p) = st.pairs.pattern() {
        for &(i, j) in &p.pairs {
            h.f(i as f64);
            h.f(j as f64);
        }
        h.f(p.strain_at_build);
        h.v(&p.disp);
    }
    h.f(s.rebuilds as f64);
    let sc = s.solve_counts();
    h.f(sc.factorizations as f64);
    h.f(sc.pcg_iterations as f64);
}

fn run(f: impl Fn(&mut Params), proto: Option<Protocol>, strain: f64, chunks: usize) -> (u64, u64, Vec<String>) {
    let (params, st) = pinned_start(|params| {
        params.jam_steps = 200;
        f(params);
    });
    let mut s = Simulation::new(params.clone(), st, 0.005).unwrap();
    if let Some(pr) = proto {
        s.set_protocol(pr, None).unwrap();
    }
    let mut h = Fnv::new();
    let mut outs = Vec::new();
    for c in 1..=chunks {
        let o = s.advance(strain * c as f64 / chunks as f64, 20000).unwrap();
        outs.push(format!("{o:?}"));
        hash_sim(&mut h, &mut s);
        // resume through the checkpoint
        let st = s.state();
        let proto = s.protocol().clone();
        let g = s.protocol_strain();
        let mut s2 = Simulation::new(params.clone(), st, 0.005).unwrap();
        s2.set_protocol(proto, Some(g)).unwrap();
        s = s2;
    }
    let snap = s.snapshot().unwrap();
    h.f(snap.gdot);
    h.v(&snap.velocities);
    for x in &snap.omegas {
        h.f(*x);
    }
    h.v(&snap.contact_normal);
    h.v(&snap.contact_tangential);
    h.v(&snap.repulsion);
    h.v(&snap.lubrication);
    h.v(&snap.dashpot);
    h.v(&snap.drag);
    for x in &snap.contact_state {
        h.f(*x as f64);
    }
    // stretch from forces
    let v: Vec<[f64; 3]> = snap
        .velocities
        .iter()
        .zip(&snap.positions)
        .zip(&snap.omegas)
        .map(|((u, p), w)| [u.x - snap.gdot * p.y, u.y, w + 0.5 * snap.gdot])
        .collect();
    let forces: Vec<(usize, usize, Vec2)> =
        snap.pairs.iter().zip(&snap.contact_tangential).map(|(&(i, j), f)| (j, i, -*f)).collect();
    let n = s.set_stretch_from_forces(&v, snap.gdot, &forces).unwrap();
    h.f(n as f64);
    h.contacts(&s.state());
    let e = s.evaluate_now().unwrap();
    h.f(e.gdot);
    h.f(e.sigma_total[1]);
    (h.0, s.state().step, outs)
}

#[test]
fn euler_auto_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(|_| {}, None, 0.2, 3);
    assert_eq!(steps, 1165);
    assert_eq!(outs, ["Reached", "Reached", "Reached"]);
    assert_eq!(h, 0xb4d62158244e0bcf, "checksum {h:#018x}");
}

#[test]
fn euler_fixed_lagged_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.stiffness = Stiffness::Fixed(5000.0);
            p.dt_rule = DtRule::LfdemLagged;
        },
        None,
        0.1,
        2,
    );
    assert_eq!(steps, 275);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0x0171a1c238057b78, "checksum {h:#018x}");
}

#[test]
fn pc_auto_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(|p| p.integrator = Integrator::PredictorCorrector, None, 0.08, 2);
    assert_eq!(steps, 268);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0xe872e06dd55cf3c8, "checksum {h:#018x}");
}

#[test]
fn implicit_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.integrator = Integrator::Implicit;
        },
        None,
        0.3,
        3,
    );
    assert_eq!(steps, 1082);
    assert_eq!(outs, ["Reached", "Reached", "Reached"]);
    assert_eq!(h, 0xf70f54e29a8858d4, "checksum {h:#018x}");
}

#[test]
fn implicit_reuse_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.integrator = Integrator::Implicit;
            p.factor_reuse_tol = 1e-10;
            p.dashpot = Dashpot::Lubrication;
        },
        None,
        0.2,
        2,
    );
    assert_eq!(steps, 556);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0x68f5529904ad67cc, "checksum {h:#018x}");
}

#[test]
fn euler_reuse_freeze_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.factor_reuse_tol = 1e-10;
            p.stiffness_freeze_strain = Some(0.05);
            p.kn_min = 100.0;
        },
        None,
        0.15,
        2,
    );
    assert_eq!(steps, 730);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0xb82aaba62fa02480, "checksum {h:#018x}");
}

#[test]
fn rate_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.rotation_stresslet = RotationStresslet::Ym;
        },
        Some(Protocol::rate(0.5)),
        0.1,
        2,
    );
    assert_eq!(steps, 264);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0xcef6cc388799d49b, "checksum {h:#018x}");
}

#[test]
fn reversal_pc_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| p.integrator = Integrator::PredictorCorrector,
        Some(Protocol::Reversal(Reversal {
            control: Control::Stress(10.0),
            at: vec![0.03],
            dense_every: 0.001,
            dense_window: 0.01,
        })),
        0.06,
        2,
    );
    assert_eq!(steps, 399);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0xb4efd0464d7173a0, "checksum {h:#018x}");
}

#[test]
fn jam_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.mu_f = 1.0;
            p.jam_eta = 1.5;
            p.jam_steps = 20;
        },
        None,
        0.1,
        1,
    );
    assert_eq!(steps, 20);
    assert_eq!(outs, ["Jammed"]);
    assert_eq!(h, 0x4f89b31a2c1bbe5a, "checksum {h:#018x}");
}

#[test]
fn stall_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.min_shear_rate = 1e6;
            p.jam_steps = 30;
        },
        None,
        0.1,
        1,
    );
    assert_eq!(steps, 30);
    assert_eq!(outs, ["Stalled"]);
    assert_eq!(h, 0x604b26dbd67f8fc1, "checksum {h:#018x}");
}

#[test]
fn soft_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.stress = 1.0;
            p.stiffness = Stiffness::Auto { kn: 1e5, max_overlap: 0.03, window: 20 };
            p.min_overlap = 0.02;
            p.threads = 2;
        },
        None,
        0.1,
        2,
    );
    assert_eq!(steps, 277);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0x445899b8b807ecc7, "checksum {h:#018x}");
}

#[test]
fn stiffened_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) =
        run(|p| p.stiffness = Stiffness::Auto { kn: 30.0, max_overlap: 0.03, window: 20 }, None, 0.1, 2);
    assert_eq!(steps, 263);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0x9396f3e1dd729413, "checksum {h:#018x}");
}

#[test]
fn softened_is_bitwise_that_of_before_the_split() {
    let (h, steps, outs) = run(
        |p| {
            p.stiffness = Stiffness::Auto { kn: 3e5, max_overlap: 0.03, window: 10 };
            p.kn_min = 1e5;
        },
        None,
        0.1,
        2,
    );
    assert_eq!(steps, 470);
    assert_eq!(outs, ["Reached", "Reached"]);
    assert_eq!(h, 0x2dbb557c42f0f723, "checksum {h:#018x}");
}
