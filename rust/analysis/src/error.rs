//! The error type of the analysis crate: every message names the parameter and its allowed range.

use forcespace_cell::CellError;
use thiserror::Error;

/// Why an analysis could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// The cell or the cell list rejected its input (non-finite points, bad cut-off).
    #[error(transparent)]
    Cell(#[from] CellError),
    /// A parameter is outside its allowed range.
    #[error("{name} = {value} is out of range; allowed: {allowed}")]
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, formatted.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, AnalysisError>;
