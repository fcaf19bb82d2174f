//! Setup shared by the pinned-trajectory tests (`default_path_pin.rs`,
//! `simulation_split_pin.rs`): the pinned system and the checksum of what a run produces.

use forcespace_cell::Vec2;
use forcespace_suspension::*;

/// The stiffness rule and integrator of `Params::new` until 2026-12-25, with which the pins
/// were recorded (Python: `forcespace.params.FIRST_STIFFNESS_RULE`): explicit Euler, k_n
/// softened into overlaps of [1.5%, 3%].
pub fn first_rule(p: &mut Params) {
    p.integrator = Integrator::Euler;
    p.min_overlap = 0.015;
    if let Stiffness::Auto { max_overlap, .. } = &mut p.stiffness {
        *max_overlap = 0.03;
    }
}

/// The pinned system: 40 particles at φ = 0.78 (packing seed 3) under 10 σ0, with the
/// parameters `Params::new(10.0)` under the first rule ([`first_rule`]) changed by `f`;
/// returns them and the fresh state at their initial k_n.
pub fn pinned_start(f: impl FnOnce(&mut Params)) -> (Params, State) {
    let p = random_packing(40, 0.78, 3, 5e-3).unwrap();
    let mut params = Params::new(10.0);
    first_rule(&mut params);
    f(&mut params);
    let st = initial_state(&p, initial_kn(&params));
    (params, st)
}

/// FNV-1a over the bits of every f64 fed to it.
pub struct Fnv(pub u64);

impl Fnv {
    /// The FNV-1a offset basis.
    pub fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    /// Feeds the bits of `x`.
    pub fn f(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds each vector's x and y.
    pub fn v(&mut self, v: &[Vec2]) {
        for q in v {
            self.f(q.x);
            self.f(q.y);
        }
    }

    /// Feeds the columns a time-series row had before the shear protocols (issue 15).
    pub fn record(&mut self, r: &Record) {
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
            self.f(x);
        }
    }

    /// Feeds the contacts of `st`: each `(i, j, ξ)` in order.
    pub fn contacts(&mut self, st: &State) {
        for (i, j, xi) in st.pairs.contacts() {
            self.f(i as f64);
            self.f(j as f64);
            self.f(xi.x);
            self.f(xi.y);
        }
    }

    /// Feeds the end state of a pinned run: positions, contacts, strain, time and k_n.
    pub fn end_state(&mut self, st: &State) {
        self.v(&st.positions);
        self.contacts(st);
        self.f(st.strain);
        self.f(st.time);
        self.f(st.kn);
    }
}
