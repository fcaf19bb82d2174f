//! The default, stress-controlled path is pinned bitwise: a checksum of every time-series row
//! and of the final state, recorded from the code before the shear protocols (issue 15) were
//! added (commit e0ed0e8). Any change to the trajectory of a stress-controlled run shows here.

use forcespace_suspension::*;

/// FNV-1a over the bits of every f64 fed to it.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn f(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn checksum(integrator: Integrator, strain: f64) -> (u64, u64, usize) {
    let p = random_packing(40, 0.78, 3, 5e-3).unwrap();
    let mut params = Params::new(10.0);
    params.integrator = integrator;
    // The pinned path: the stiffness control of commit e0ed0e8 (raised only, never softened;
    // the default since 2026-12-21 softens it into the supplement's band).
    params.min_overlap = 0.0;
    let st = initial_state(&p, initial_kn(&params));
    let mut s = Simulation::new(params, st, 0.005).unwrap();
    assert_eq!(s.advance(strain, u64::MAX).unwrap(), Outcome::Reached);
    let recs = s.take_records();
    let mut h = Fnv::new();
    for r in &recs {
        for x in [
            r.strain,
            r.time,
            r.gdot,
            r.eta,
            r.eta_hydro,
            r.eta_contact,
            r.eta_rep,
            r.eta_dashpot,
            r.sigma[0],
            r.sigma[1],
            r.sigma[2],
            r.pressure,
            r.mu,
            r.n1,
            r.z,
            r.frictional_fraction,
            r.max_overlap,
            r.min_gap,
            r.dt,
            r.kn,
            r.residual,
            r.stress_error,
            r.coulomb,
        ] {
            h.f(x);
        }
    }
    let st = s.state();
    for q in &st.positions {
        h.f(q.x);
        h.f(q.y);
    }
    for &(i, j, xi) in &st.pairs.contacts() {
        h.f(i as f64);
        h.f(j as f64);
        h.f(xi.x);
        h.f(xi.y);
    }
    h.f(st.strain);
    h.f(st.time);
    h.f(st.kn);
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
