//! The vertex gas of the force tiling: tabulated anisotropic pair potential, checkerboard
//! rayon-parallel Metropolis with affine box moves (NPT), ε(μ, N_v) estimators, and the pair
//! correlation g2 of vertex configurations (also used on tilings).
#![warn(missing_docs)]

pub mod g2;
