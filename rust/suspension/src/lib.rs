//! Stress-controlled 2D bidisperse suspension dynamics: lubrication (Jeffrey–Onishi singular
//! terms), exponential repulsion, frictional spring–dashpot contacts, Lees–Edwards boundaries,
//! 3×3-block sparse Cholesky. Physics and units: `shared/spec/suspension-dynamics.md`; user docs:
//! `docs/simulator.md`.
//!
//! Modules, one per piece of physics or numerics: [`resistance`] (scalar resistance functions),
//! [`pair`] (2D pair blocks, strain forces, stresslets), [`repulsion`], [`contact`] (springs,
//! Coulomb), [`solver`] (block-sparse pattern with reused symbolic analysis), [`block_cholesky`] (its
//! 3×3-block sparse Cholesky kernel),
//! [`packing`] (initial configurations), [`params`], [`sim`] (stress control, time stepping,
//! observables, snapshots).
//!
//! Stresslet from rotations: this crate uses the YH functions (`R_SU = R_FEᵀ`, required by the
//! reciprocal theorem); LF_DEM uses YM in that place, a long-standing slip, so stresses of
//! rotating pairs differ slightly from LF_DEM's.
#![warn(missing_docs)]

pub mod block_cholesky;
pub mod contact;
pub mod error;
pub mod packing;
pub mod pair;
pub mod params;
pub mod repulsion;
pub mod resistance;
pub mod sim;
pub mod solver;

pub use error::SimError;
pub use packing::{random_packing, Packing};
pub use params::{Integrator, Params, Stiffness};
pub use sim::{Eval, Outcome, Record, Simulation, Snapshot, State};

/// A fresh state from a packing at stiffness `kn`.
pub fn initial_state(p: &Packing, kn: f64) -> State {
    State {
        lx: p.l,
        ly: p.l,
        strain: 0.0,
        time: 0.0,
        step: 0,
        positions: p.positions.clone(),
        radii: p.radii.clone(),
        kn,
        contacts: Vec::new(),
    }
}

/// Initial `k_n` of a parameter set.
pub fn initial_kn(params: &Params) -> f64 {
    match params.stiffness {
        Stiffness::Fixed(kn) => kn,
        Stiffness::Auto { kn, .. } => kn,
    }
}
