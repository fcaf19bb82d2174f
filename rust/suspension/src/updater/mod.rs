//! Updaters: what runs after a step and changes the state or ends the run, one module each:
//! [`stiffness`] (the automatic k_n) and [`jamming`] (shear-jamming and stall detection).

pub mod jamming;
pub mod stiffness;
