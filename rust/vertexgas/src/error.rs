//! The error type of the vertex-gas crate: every message names the parameter and its allowed range.

use thiserror::Error;

/// Why a vertex-gas object could not be built or a run could not start.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VertexGasError {
    /// A parameter is outside its allowed range (or NaN).
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A count is outside its allowed range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    CountOutOfRange {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: usize,
        /// The allowed range, in words.
        allowed: String,
    },
    /// An array has the wrong shape.
    #[error("{name} has the wrong shape: {detail}")]
    Shape {
        /// The array's name.
        name: &'static str,
        /// What was expected and what was given.
        detail: String,
    },
    /// An array holds a NaN or an infinity.
    #[error("{name}[{index}] is not finite ({value}); the table must be finite everywhere")]
    NonFinite {
        /// The array's name.
        name: &'static str,
        /// The flat index of the first bad entry.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// The potential table is not symmetric under h → −h (a pair energy must not depend on the
    /// order of the pair).
    #[error("the potential table is not symmetric under h -> -h: {detail}")]
    Asymmetric {
        /// Where and by how much.
        detail: String,
    },
    /// The interaction range does not fit in the box (a pair would see two images).
    #[error(
        "potential range {range} exceeds half the smallest width of the box at mu = {mu} ({max}); use a larger box (smaller mu) or a shorter range"
    )]
    RangeTooLarge {
        /// The potential's range.
        range: f64,
        /// The box's μ.
        mu: f64,
        /// The largest range this box allows.
        max: f64,
    },
    /// The image sum would need more lattice images than the engine affords.
    #[error(
        "the image sum at mu = {mu} needs {images} periodic images within reach of range {range} (box area {area:.4}, half its smallest width {max:.4}); at most {limit} are summed: use a larger box (smaller mu or larger sigma) or a shorter range"
    )]
    TooManyImages {
        /// The potential's range.
        range: f64,
        /// The box's μ.
        mu: f64,
        /// The box's area.
        area: f64,
        /// Half the smallest width of the box.
        max: f64,
        /// Images that would be needed.
        images: usize,
        /// The most the engine sums.
        limit: usize,
    },
    /// A periodic cell could not be built.
    #[error(transparent)]
    Cell(#[from] forcespace_cell::CellError),
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, VertexGasError>;

/// `Ok(())` when `lo < value < hi` (open interval), else an [`VertexGasError::OutOfRange`].
pub(crate) fn check_open(name: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value > lo && value < hi {
        Ok(())
    } else {
        Err(VertexGasError::OutOfRange { name, value, allowed: format!("{lo} < {name} < {hi}") })
    }
}

/// `Ok(())` when `value` is finite and `> 0`.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<()> {
    check_open(name, value, 0.0, f64::INFINITY)
}
