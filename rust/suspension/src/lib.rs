//! Stress-controlled 2D bidisperse suspension dynamics: lubrication (Jeffrey–Onishi singular
//! terms), exponential repulsion, frictional spring–dashpot contacts, Lees–Edwards boundaries,
//! faer sparse Cholesky. Physics and units: `shared/spec/suspension-dynamics.md`.
#![warn(missing_docs)]
