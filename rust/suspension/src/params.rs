//! Simulation parameters, with validation that names the parameter and its allowed range.

use crate::error::SimError;

/// Time integrator (spec §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit Euler.
    Euler,
    /// Predictor–corrector (Heun): predict with Euler, correct with the mean of both velocities.
    PredictorCorrector,
    /// Backward Euler for the contact springs, explicit Euler for the rest: the springs'
    /// linearised stiffness times the step enters the solve, `(R + dt K) U = F`
    /// ([`crate::contact_stiffness`]), so the step is limited by `disp_max` (accuracy), not by
    /// the stiff contact modes. The dt of a step is the time-step rule's on the previous step's
    /// velocities, at most [`IMPLICIT_DT_GROWTH`] times the previous dt, and shorter (the solve
    /// redone) when the solved velocities would move something by more than 2·disp_max
    /// (`Simulation`'s implicit evaluation). Without a previous step (a fresh start, a state
    /// without its history) the explicit evaluation proposes the first dt.
    Implicit,
}

/// Largest ratio of a step's dt to the previous one under [`Integrator::Implicit`].
pub const IMPLICIT_DT_GROWTH: f64 = 1.25;

/// The dashpot of a pair in contact (reduced gap `h ≤ 0`), which replaces its lubrication
/// (spec §4 "Contact dashpot").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dashpot {
    /// LF_DEM's default contact model: a contact relaxation time `t_r` (time units
    /// 6πη0a²/F0). Normal: the leading XA term (prefactor g1, no logarithmic term) with the
    /// singular factor `1/(h + δ)` replaced by `4 k_n t_r`, so that a contact relaxes in a time
    /// of order `t_r` whatever `k_n` (the coefficient follows the adapted stiffness);
    /// tangential: the leading YA/YB/YC terms with `ln(1/δ)`. No strain-driven lubrication
    /// terms (XG, YG, YH, XM, YM): the dashpot acts on the total relative velocity, affine
    /// flow included, and its stress is the virial of its force.
    Relaxation {
        /// Contact relaxation time `t_r` > 0 (LF_DEM's default 1e-3).
        time: f64,
    },
    /// The lubrication resistance frozen at `h = 0` (`1/δ` and `ln(1/δ)`), strain terms and
    /// stresslets included: continuous across contact (the first sessions' model; with
    /// `δ = 1e-3` and `k_n = 1e4` its normal damping is 25× LF_DEM's).
    Lubrication,
}

/// The rule that sets the adaptive time step (spec §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DtRule {
    /// LF_DEM's: `dt = disp_max / max(largest non-affine translational speed, largest sliding
    /// speed at a contact)`, and `|γ̇| dt ≤ disp_max`.
    Lfdem,
    /// As `Lfdem`, the rim speed `a_i |ω_i − Ω∞|` of every particle counted too (the first
    /// sessions' rule; smaller steps when particles spin).
    RimSpeed,
    /// LF_DEM's rule as LF_DEM's code applies it: the largest sliding speed is the one of the
    /// **previous** step (LF_DEM measures it while it updates the tangential springs, after the
    /// move), the non-affine speed the current one. Lets the step outrun the tangential
    /// contact modes (for comparisons with LF_DEM; docs/simulator.md).
    LfdemLagged,
}

/// Which resistance function couples a pair's rotation to its stresslet (`R_SU`'s rotation
/// part). The reciprocal theorem requires YH (`R_SU = R_FEᵀ`); LF_DEM uses YM there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotationStresslet {
    /// YH (reciprocal theorem; default).
    Yh,
    /// YM (LF_DEM's choice, for side-by-side comparisons).
    Ym,
}

/// Contact stiffness control (spec §4 "Stiffness").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness {
    /// Fixed `k_n` (F0/a) for the whole run.
    Fixed(f64),
    /// Start at `kn` and multiply it whenever the largest overlap (reduced, `−h`) seen over
    /// `window` steps exceeds `0.9 · max_overlap`, by `clamp(overlap/(0.6·max_overlap), 1.25, 4)`;
    /// and, when [`Params::min_overlap`] > 0, divide it when the largest overlap over
    /// [`SOFTEN_WINDOWS`] windows stays below `min_overlap` (contacts present), by the factor
    /// that brings it to the middle of `[min_overlap, max_overlap]` (overlaps scale as 1/k_n;
    /// at most 10 per decrease: too soft is corrected at once by the increase).
    /// No change once the strain reaches [`Params::stiffness_freeze_strain`].
    Auto {
        /// Initial k_n.
        kn: f64,
        /// Target largest overlap as a fraction of the mean radius of the pair (0.03: 3%).
        max_overlap: f64,
        /// Steps between checks.
        window: u64,
    },
}

/// Default floor of the automatic stiffness, [`Params::kn_min`] (F0/a).
pub const KN_MIN_DEFAULT: f64 = 0.0;

/// Windows of [`Stiffness::Auto`] whose largest overlap must all stay below
/// [`Params::min_overlap`] before k_n is softened (a decrease looks at a longer stretch than an
/// increase, so that the steady state's largest overlap, the extreme of many windows, stays
/// below `max_overlap`).
pub const SOFTEN_WINDOWS: u64 = 10;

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
    /// Lower end of the automatic stiffness's overlap band (reduced, `−h`): k_n is softened
    /// while the largest overlap stays below it ([`Stiffness::Auto`]); 0: never softened.
    pub min_overlap: f64,
    /// Floor of the automatic stiffness (F0/a): softening never takes k_n below it (0: no
    /// floor). The rigid limit where friction sets in (docs/simulator.md, "The rigid limit"):
    /// at σ ≲ 5σ0 the softest springs the overlap band allows (k_n ≈ 60 at 1σ0) hold a contact
    /// at an overlap comparable to the repulsion's Debye length and change η_r, Z and μ.
    pub kn_min: f64,
    /// Strain (the cell's, accumulated) from which the automatic stiffness stops adapting and
    /// k_n stays fixed (the averaging window; None: adapts throughout).
    pub stiffness_freeze_strain: Option<f64>,
    /// Contact dashpot model.
    pub dashpot: Dashpot,
    /// Rotation term of the lubrication stresslet.
    pub rotation_stresslet: RotationStresslet,
    /// Integrator.
    pub integrator: Integrator,
    /// Time-step rule.
    pub dt_rule: DtRule,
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
    /// A stalled run (near jamming, γ̇ crawling): the run ends as stalled after `jam_steps`
    /// consecutive steps with `γ̇ < min_shear_rate` (units F0/(6πη0a²)); 0 disables it.
    pub min_shear_rate: f64,
    /// Threads of the per-pair work of an evaluation (assembly, stresses, residual check) and
    /// of the sparse factorization (subtrees of the elimination tree and the dense tail's rows,
    /// [`crate::block_cholesky::BlockCholesky::factor_on`]); results are bitwise identical for
    /// every thread count (per-pair work in parallel, every sum in a fixed order; every row of
    /// the factor computed by the same operations). 1: no thread pool.
    pub threads: usize,
    /// Factorization reuse (issue 20 item 2; docs/simulator.md, "Factorization reuse"): 0 (the
    /// default) factorizes R_FU at every evaluation; > 0 solves an evaluation by conjugate
    /// gradients preconditioned with the last factorization of the same pattern, to this
    /// relative residual `|R q − b|/|b|` per column, refactorizing when that fails or took more
    /// than `factor_reuse_refactor_iter` iterations ([`crate::sim::Simulation`]'s rule).
    /// Results then differ from the direct solve's at the level of the tolerance.
    pub factor_reuse_tol: f64,
    /// Most conjugate-gradient iterations of a reused factorization before the evaluation is
    /// refactorized and solved directly.
    pub factor_reuse_max_iter: u64,
    /// A solve that took more iterations than this refactorizes at the next evaluation.
    pub factor_reuse_refactor_iter: u64,
}

impl Params {
    /// The supplement's parameters at imposed stress `stress` (σ0): δ = 1e-3, λ = 0.02,
    /// μ_f = 1, k_t = 0.5 k_n, with a stiffness rule in the rigid limit (start 1000·max(σ, 1),
    /// then the softest k_n whose largest overlap stays in [0.5%, 1%]: `min_overlap` = 0.005,
    /// `max_overlap` = 0.01; `forcespace.simulate` freezes it at the transient) — three times
    /// stiffer than the supplement's ceiling of 3% asks, because at φ = 0.78, 3σ0 the springs at
    /// 2–3% overlap read η_r 14% ± 4% below the rigid limit (docs/simulator.md, "The rigid limit
    /// where friction sets in") — integrated implicitly (backward Euler for the contact springs:
    /// an explicit step at these stiffnesses overshoots the contact relaxation time at low shear
    /// rates), LF_DEM's contact relaxation dashpot (t_r = 1e-3), YH rotation stresslet,
    /// LF_DEM's time-step rule, disp_max = 1e-3, one thread.
    pub fn new(stress: f64) -> Params {
        Params {
            stress,
            delta: 1e-3,
            h_max: 0.5,
            repulsion: true,
            lambda: 0.02,
            mu_f: 1.0,
            kt_ratio: 0.5,
            stiffness: Stiffness::Auto { kn: 1000.0 * stress.max(1.0), max_overlap: 0.01, window: 200 },
            min_overlap: 0.005,
            kn_min: KN_MIN_DEFAULT,
            stiffness_freeze_strain: None,
            dashpot: Dashpot::Relaxation { time: 1e-3 },
            rotation_stresslet: RotationStresslet::Yh,
            integrator: Integrator::Implicit,
            dt_rule: DtRule::Lfdem,
            disp_max: 1e-3,
            dt_max: 0.05,
            skin: 0.15,
            jam_eta: 1e7,
            jam_steps: 5000,
            min_shear_rate: 0.0,
            threads: 1,
            factor_reuse_tol: 0.0,
            factor_reuse_max_iter: 8,
            factor_reuse_refactor_iter: 4,
        }
    }

    /// Checks every range of the parameter table ([`crate::param_table::PARAMETERS`]), in its
    /// order; the error names the parameter and its allowed range.
    pub fn validate(&self) -> Result<(), SimError> {
        crate::param_table::validate(self)
    }
}
