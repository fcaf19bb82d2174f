//! Writers: what a run records, one module each: [`records`] (the time series and its record
//! grid) and [`snapshot`] (per-pair forces by kind, and the stretch inversion of a recorded
//! contact force).

pub mod records;
pub mod snapshot;
