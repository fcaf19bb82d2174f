//! The vertex gas of the force tiling: tabulated anisotropic pair potential, checkerboard
//! rayon-parallel Metropolis with affine box moves (NPT), ε(μ, N_v) estimators. (The g2 pair
//! histogram of configurations, which also serves the tilings, is `forcespace-analysis`.)
//!
//! Layers (no module imports upward): [`geometry`] (the box Γ(μ), Eq. 16, 25) and [`potential`]
//! (Eqs. 22–23) at the bottom; [`neighbors`] and [`state`] (configurations, Eq. 24 energy) above;
//! [`moves`] (propose / cost / apply / restore / tune), [`sweep`] and [`run`] on top;
//! [`estimators`] of ε(μ, N_v) (Eqs. 26–28 and a λ-staged estimator) last.
#![warn(missing_docs)]

pub mod error;
pub mod estimators;
pub mod geometry;
pub mod moves;
pub mod neighbors;
pub mod potential;
pub mod rng;
pub mod run;
pub mod state;
pub mod sweep;

pub use error::{Result, VertexGasError};
pub use geometry::{ForceBox, area, darea_dmu_abs, gamma_box, mu_of_area};
pub use potential::{Compiled, Potential, Shape, Table, default_levels};
pub use run::{Settings, Simulation, Trace};
pub use state::State;
pub use sweep::SweepMode;
