//! Simulation parameters, with validation that names the parameter and its allowed range.

use crate::error::{check_range, SimError};

/// Time integrator (spec §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit Euler.
    Euler,
    /// Predictor–corrector (Heun): predict with Euler, correct with the mean of both velocities.
    PredictorCorrector,
}

/// Contact stiffness control (spec §4 "Stiffness").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness {
    /// Fixed `k_n` (F0/a) for the whole run.
    Fixed(f64),
    /// Start at `kn` and multiply it (never decrease) whenever the largest overlap (reduced,
    /// `−h`) seen over `window` steps exceeds `0.9 · max_overlap`, by
    /// `clamp(overlap/(0.6·max_overlap), 1.25, 4)`.
    Auto {
        /// Initial k_n.
        kn: f64,
        /// Target largest overlap as a fraction of the mean radius of the pair (0.03: 3%).
        max_overlap: f64,
        /// Steps between checks.
        window: u64,
    },
}

/// Every parameter of a run. Units: spec §0 (lengths in a, forces in F0, stresses in σ0).
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Imposed shear stress σ_xy (σ0), > 0.
    pub stress: f64,
    /// Lubrication regularization δ (supplement: 1e-3).
    pub delta: f64,
    /// Lubrication range: reduced gap `h ≤ h_max` (default 0.5).
    pub h_max: f64,
    /// Repulsion on/off.
    pub repulsion: bool,
    /// Debye length λ (a), default 0.02.
    pub lambda: f64,
    /// Friction coefficient μ_f (default 1; 0: frictionless, no tangential springs).
    pub mu_f: f64,
    /// `k_t / k_n` (default 0.5).
    pub kt_ratio: f64,
    /// Stiffness control.
    pub stiffness: Stiffness,
    /// Integrator.
    pub integrator: Integrator,
    /// Largest non-affine displacement (and strain) per step, in a (default 1e-3).
    pub disp_max: f64,
    /// Largest time step (time units 6πη0a²/F0).
    pub dt_max: f64,
    /// Verlet skin of the matrix pattern, in a: pairs within `h_max` range + skin are kept in
    /// the pattern so that the symbolic factorization is reused over many steps.
    pub skin: f64,
    /// Shear jamming: the run ends as jammed after `jam_steps` consecutive steps with
    /// `γ̇ ≤ stress / jam_eta` (η_r above `jam_eta`, or γ̇ ≤ 0).
    pub jam_eta: f64,
    /// See `jam_eta`.
    pub jam_steps: u64,
}

impl Params {
    /// The supplement's parameters at imposed stress `stress` (σ0): δ = 1e-3, λ = 0.02,
    /// μ_f = 1, k_t = 0.5 k_n with automatic stiffness (start 1000·max(σ, 1), ≤ 3% overlap),
    /// predictor–corrector, disp_max = 1e-3.
    pub fn new(stress: f64) -> Params {
        Params {
            stress,
            delta: 1e-3,
            h_max: 0.5,
            repulsion: true,
            lambda: 0.02,
            mu_f: 1.0,
            kt_ratio: 0.5,
            stiffness: Stiffness::Auto { kn: 1000.0 * stress.max(1.0), max_overlap: 0.03, window: 200 },
            integrator: Integrator::PredictorCorrector,
            disp_max: 1e-3,
            dt_max: 0.05,
            skin: 0.15,
            jam_eta: 1e7,
            jam_steps: 5000,
        }
    }

    /// Checks every range; the error names the parameter.
    pub fn validate(&self) -> Result<(), SimError> {
        check_range("stress", self.stress, self.stress > 0.0, "stress > 0 (units of sigma0)")?;
        check_range("delta", self.delta, self.delta > 0.0 && self.delta < 1.0, "0 < delta < 1")?;
        check_range("h_max", self.h_max, self.h_max > 0.0 && self.h_max <= 2.0, "0 < h_max <= 2")?;
        check_range("lambda", self.lambda, self.lambda > 0.0, "lambda > 0")?;
        check_range("mu_f", self.mu_f, self.mu_f >= 0.0, "mu_f >= 0")?;
        check_range("kt_ratio", self.kt_ratio, self.kt_ratio >= 0.0, "kt_ratio >= 0")?;
        match self.stiffness {
            Stiffness::Fixed(kn) => check_range("kn", kn, kn > 0.0, "kn > 0")?,
            Stiffness::Auto { kn, max_overlap, window } => {
                check_range("kn", kn, kn > 0.0, "kn > 0")?;
                check_range("max_overlap", max_overlap, max_overlap > 0.0 && max_overlap < 1.0, "0 < max_overlap < 1")?;
                check_range("stiffness_window", window as f64, window > 0, "stiffness_window >= 1")?;
            }
        }
        check_range("disp_max", self.disp_max, self.disp_max > 0.0 && self.disp_max <= 0.1, "0 < disp_max <= 0.1")?;
        check_range("dt_max", self.dt_max, self.dt_max > 0.0, "dt_max > 0")?;
        check_range("skin", self.skin, self.skin >= 0.0 && self.skin <= 1.0, "0 <= skin <= 1")?;
        check_range("jam_eta", self.jam_eta, self.jam_eta > 1.0, "jam_eta > 1")?;
        check_range("jam_steps", self.jam_steps as f64, self.jam_steps > 0, "jam_steps >= 1")?;
        Ok(())
    }
}
