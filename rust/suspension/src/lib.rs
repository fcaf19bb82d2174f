//! Stress-controlled 2D bidisperse suspension dynamics: lubrication (Jeffrey–Onishi singular
//! terms), exponential repulsion, frictional spring–dashpot contacts, Lees–Edwards boundaries,
//! 3×3-block sparse Cholesky. Physics and units: `shared/spec/suspension-dynamics.md`; user docs:
//! `docs/simulator.md`.
//!
//! Modules, one per piece of physics or numerics: [`resistance`] (scalar resistance functions),
//! [`pair`] (2D pair blocks, strain forces, stresslets), [`repulsion`], [`contact`] (springs,
//! Coulomb), [`contact_stiffness`] (their linearised stiffness, for the implicit step), [`solver`] (block-sparse pattern with reused symbolic analysis), [`pcg`] (conjugate gradients preconditioned with a held factorization), [`block_cholesky`] (its
//! 3×3-block sparse Cholesky kernel),
//! [`packing`] (initial configurations), [`params`], [`dashpot`] (the contact relaxation
//! dashpot), [`interaction`] (one pair at one evaluation), [`eval`] (one velocity evaluation:
//! assemble, solve, stresses, diagnostics), [`timestep`] (the dt rules), [`stress`] (tensors,
//! virial), [`protocol`] (the shear protocols: steady stress or rate, reversal, oscillation,
//! ramps; one module each).
//!
//! The simulation, split as HOOMD-blue splits one: [`state`] (the state, also the checkpoint),
//! [`sim`] (the `Simulation` object and its pattern lifecycle), [`integrator`] (Euler,
//! predictor–corrector, implicit: one module each), [`updater`] (stiffness control, jam
//! detection) and [`writer`] (time series, snapshots).
//!
//! Stresslet from rotations: by default this crate uses the YH functions (`R_SU = R_FEᵀ`,
//! required by the reciprocal theorem); LF_DEM uses YM in that place
//! ([`RotationStresslet::Ym`] reproduces it).
#![warn(missing_docs)]

pub mod block_cholesky;
pub mod contact;
pub mod contact_stiffness;
pub mod dashpot;
pub mod error;
pub mod eval;
pub mod integrator;
pub mod interaction;
pub mod ordering;
pub mod packing;
pub mod pair;
pub mod param_table;
pub mod params;
pub mod pcg;
pub mod protocol;
pub mod repulsion;
pub mod resistance;
pub mod sim;
pub mod solver;
pub mod state;
pub mod stress;
pub mod supernodal;
pub mod timestep;
pub mod updater;
pub mod writer;

pub use error::SimError;
pub use eval::{Eval, SolveCounts, StressParts, Timings};
pub use packing::{Packing, random_packing};
pub use params::{
    Dashpot, DtRule, IMPLICIT_DT_GROWTH, Integrator, KN_MIN_DEFAULT, Params, RotationStresslet, Stiffness,
};
pub use protocol::{Control, Drive, Protocol};
pub use sim::{Carry, Outcome, Pairs, Pattern, Record, Simulation, Snapshot, State};
pub use solver::SolverError;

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
        pairs: Pairs::Contacts(Vec::new()),
        carry: Carry::default(),
    }
}

/// Initial `k_n` of a parameter set.
pub fn initial_kn(params: &Params) -> f64 {
    match params.stiffness {
        Stiffness::Fixed(kn) => kn,
        Stiffness::Auto { kn, .. } => kn,
    }
}
