//! The error type of the suspension crate.

use thiserror::Error;

/// Why a simulation could not be set up or could not go on.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A parameter is outside its allowed range (the message names both).
    #[error("{name} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The parameter's name as the user spells it.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range in words.
        allowed: String,
    },
    /// A parameter given a word that is not one of its choices (the message names the
    /// parameter and the allowed words).
    #[error("{name} must be one of {}, got {got:?}", .choices.join(", "))]
    NotAChoice {
        /// The parameter's name as the user spells it.
        name: &'static str,
        /// The word given.
        got: String,
        /// The allowed words.
        choices: &'static [&'static str],
    },
    /// Input arrays have the wrong length.
    #[error("{name} has length {got}, expected {expected}")]
    BadLength {
        /// The parameter's name.
        name: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// Two given particles overlap.
    #[error("positions: particles {i} and {j} overlap (surface gap {gap:.3e} < 0); initial positions must not overlap")]
    Overlap {
        /// First particle.
        i: usize,
        /// Second particle.
        j: usize,
        /// Their surface gap (negative).
        gap: f64,
    },
    /// The random packing could not reach the requested area fraction.
    #[error(
        "phi = {phi} could not be reached by the random packing (reached {reached:.4}); allowed range 0 < phi <= {max} (random bidisperse packing limit of the generator)"
    )]
    PackingFailed {
        /// Requested φ.
        phi: f64,
        /// φ reached.
        reached: f64,
        /// Largest φ the generator supports.
        max: f64,
    },
    /// The periodic cell could not be built (box too small for the interaction range, ...).
    #[error("cell: {0}")]
    Cell(#[from] forcespace_cell::CellError),
    /// The box is too small for the interaction range (at least one periodic image of a
    /// particle would be within range of it).
    #[error(
        "n = {n}: the box (half width {half_width:.3} a) is too small for the interaction range {range:.3} a; use more particles"
    )]
    BoxTooSmall {
        /// Particles.
        n: usize,
        /// Interaction range of the pattern (a).
        range: f64,
        /// Largest cut-off the cell supports (a).
        half_width: f64,
    },
    /// The symbolic analysis of the resistance matrix failed.
    #[error("symbolic analysis of the resistance matrix failed at step {step}: {detail}")]
    SymbolicAnalysis {
        /// Step number.
        step: u64,
        /// The solver's message.
        detail: String,
    },
    /// The resistance matrix could not be factorized (not numerically positive definite).
    #[error(
        "Cholesky factorization failed at step {step}, strain {strain}: worst pair ({i}, {j}) with reduced gap {gap:.3e} ({detail})"
    )]
    Factorization {
        /// Step number.
        step: u64,
        /// Accumulated strain.
        strain: f64,
        /// Worst pair, first index.
        i: usize,
        /// Worst pair, second index.
        j: usize,
        /// Its reduced gap.
        gap: f64,
        /// The solver's message.
        detail: String,
    },
    /// A non-finite value appeared in the state (never continued with).
    #[error("non-finite {what} at step {step}, strain {strain}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Step number.
        step: u64,
        /// Accumulated strain.
        strain: f64,
    },
    /// The caller asked a long computation to stop (its observer answered `false`).
    #[error("interrupted during {during}")]
    Interrupted {
        /// What was running.
        during: &'static str,
    },
}

/// Checks `lo < value < hi` style ranges; `Err` names the parameter.
pub(crate) fn check_range(name: &'static str, value: f64, ok: bool, allowed: &str) -> Result<(), SimError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(SimError::OutOfRange { name, value, allowed: allowed.to_string() })
    }
}
