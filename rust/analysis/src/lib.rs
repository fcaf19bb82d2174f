//! Analysis kernels that serve several analyses (freud's rule: one shared kernel where all its
//! users can reach it). [`g2`]: ordered-pair histograms of points in a periodic parallelogram,
//! used for the g2(h) of force-tiling vertices (`forcespace.correlation`, supplement Eq. 17,
//! Figs. 2 and 11) and of vertex-gas configurations (`forcespace.boltzmann_inversion`).
//!
//! Layers: `forcespace-cell` (minimum image, cell lists) below; nothing of the engines above.
//! One error type, [`AnalysisError`].
#![warn(missing_docs)]

pub mod error;
pub mod g2;

pub use error::AnalysisError;
