//! The error type of the cell crate.

use thiserror::Error;

/// Why a cell or a cell list could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CellError {
    /// A lattice vector or a parameter is NaN or infinite.
    #[error("{name} must be finite, got {value}")]
    NonFinite {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The two lattice vectors are (nearly) parallel or zero: the cell has no area.
    #[error("the cell has zero area (|a × b| = {area:e}); the lattice vectors must be linearly independent")]
    ZeroArea {
        /// The signed area a × b.
        area: f64,
    },
    /// A length that must be positive is not.
    #[error("{name} must be > 0, got {value}")]
    NotPositive {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The cut-off exceeds half the smallest perpendicular width of the cell, where pairs could
    /// see two images of each other.
    #[error(
        "cutoff = {cutoff} is larger than half the smallest perpendicular width of the cell ({max}); allowed range 0 < cutoff <= {max}"
    )]
    CutoffTooLarge {
        /// The requested cut-off.
        cutoff: f64,
        /// The largest allowed cut-off.
        max: f64,
    },
    /// A point index is out of range.
    #[error("point index {index} out of range (0..{len})")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The number of points.
        len: usize,
    },
}
