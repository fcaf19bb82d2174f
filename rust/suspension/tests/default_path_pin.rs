//! The default, stress-controlled path is pinned bitwise: a checksum of every time-series row
//! and of the final state, recorded from the code before the shear protocols (issue 15) were
//! added (commit e0ed0e8). Any change to the trajectory of a stress-controlled run shows here.

mod common;

use common::{Fnv, pinned_start};
use forcespace_suspension::*;

fn checksum(integrator: Integrator, strain: f64) -> (u64, u64, usize) {
    let (params, st) = pinned_start(|params| {
        params.integrator = integrator;
        // The pinned path: the stiffness control of commit e0ed0e8 (raised only, never
        // softened; the default since 2026-12-21 softens it into the supplement's band).
        params.min_overlap = 0.0;
    });
    let mut s = Simulation::new(params, st, 0.005).unwrap();
    assert_eq!(s.advance(strain, u64::MAX).unwrap(), Outcome::Reached);
    let recs = s.take_records();
    let mut h = Fnv::new();
    for r in &recs {
        h.record(r);
    }
    let st = s.state();
    h.end_state(&st);
    (h.0, st.step, recs.len())
}

#[test]
fn stress_controlled_euler_trajectory_is_bitwise_that_of_before_the_protocols() {
    let (h, steps, rows) = checksum(Integrator::Euler, 0.35);
    println!("euler: {h:#018x} {steps} {rows}");
    assert_eq!((steps, rows), (EULER.1, EULER.2));
    assert_eq!(h, EULER.0, "checksum {h:#018x}");
}

#[test]
fn stress_controlled_pc_trajectory_is_bitwise_that_of_before_the_protocols() {
    let (h, steps, rows) = checksum(Integrator::PredictorCorrector, 0.1);
    println!("pc: {h:#018x} {steps} {rows}");
    assert_eq!((steps, rows), (PC.1, PC.2));
    assert_eq!(h, PC.0, "checksum {h:#018x}");
}

/// (checksum, steps, rows), recorded at commit e0ed0e8.
const EULER: (u64, u64, usize) = (0xc96c9dd10771c857, 7161, 70);
const PC: (u64, u64, usize) = (0x065158be5efdf0cf, 385, 20);
