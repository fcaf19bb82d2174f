//! One velocity evaluation under stress control (spec §2–§3), in four parts:
//! [`assemble`] (every pattern pair evaluated, R_FU and the three right-hand sides at γ̇ = 1
//! built), [`solve`] (one factorization and three back-solves, or conjugate gradients
//! preconditioned with an earlier factorization under [`Params::factor_reuse_tol`]; the residual
//! of each), [`stresses`]
//! (the stress of each right-hand side, γ̇ from the imposed stress, the final velocities) and
//! [`diagnostics`] (the total stress recomputed from the final velocities, its split by
//! mechanism, contact statistics, slip velocities).
//!
//! Right-hand-side columns ([`Rhs`]): [`RATE`] (everything proportional to γ̇: strain forcing of
//! lubrication, the dashpot's resistance to the affine flow), [`CONTACT`] (springs),
//! [`REPULSION`]. Velocities are non-affine: `q = (Ux − γ̇y, Uy, ω − Ω∞)`, `Ω∞ = −γ̇/2`.
//!
//! Units: stresses in σ0 (a per-area sum in F0/a times 6π, spec §0), tensile positive; the
//! solvent contributes `σ_xy = γ̇`. Per-pair work runs on the given thread pool when there is
//! one; every sum is taken serially in pattern order, so results are bitwise identical for
//! every thread count.

use crate::error::SimError;
use crate::interaction::PairEval;
use crate::params::Params;
use crate::protocol::Control;
use crate::solver::BlockSystem;
use crate::stress::Sym2;
use forcespace_cell::Vec2;
use rayon::prelude::*;

mod assemble;
mod solve;
mod stresses;

pub use assemble::{Assembled, assemble};
pub use solve::solve;
pub use stresses::{ColumnStresses, Diagnostics, diagnostics, stresses};

const SIX_PI: f64 = 6.0 * std::f64::consts::PI;

/// Column of the rate-proportional right-hand side (at γ̇ = 1).
pub const RATE: usize = 0;
/// Column of the contact springs.
pub const CONTACT: usize = 1;
/// Column of the repulsion.
pub const REPULSION: usize = 2;

/// Wall seconds spent in each part of the evaluations of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Pair search and symbolic analysis (pattern rebuilds).
    pub search_symbolic: f64,
    /// Pair evaluation and assembly of R_FU and the right-hand sides.
    pub assembly: f64,
    /// Numeric factorization.
    pub factorization: f64,
    /// The three back-solves, and the conjugate-gradient solves of a reused factorization
    /// (their share: [`SolveCounts::pcg_seconds`]).
    pub solves: f64,
    /// Residual check, stresses, γ̇, diagnostics.
    pub rest: f64,
}

impl Timings {
    /// `[search_symbolic, assembly, factorization, solves, rest]`.
    pub fn as_array(&self) -> [f64; 5] {
        [self.search_symbolic, self.assembly, self.factorization, self.solves, self.rest]
    }
}

/// What the linear solves of a run did (factorization reuse, issue 20 item 2).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveCounts {
    /// Evaluations solved (each: three columns).
    pub solves: u64,
    /// Numeric factorizations.
    pub factorizations: u64,
    /// Evaluations solved by conjugate gradients with a reused factorization (converged).
    pub pcg_solves: u64,
    /// Conjugate-gradient iterations, over every attempt (the failed ones included).
    pub pcg_iterations: u64,
    /// Attempts that did not converge within `factor_reuse_max_iter` (or broke down): each
    /// was followed by a factorization and a direct solve.
    pub pcg_failures: u64,
    /// Wall seconds of the conjugate-gradient attempts (part of [`Timings::solves`]).
    pub pcg_seconds: f64,
}

/// What the solves carry from one evaluation to the next under factorization reuse: the
/// previous solution (the initial guess of conjugate gradients) and whether the next
/// evaluation must refactorize; the counters. The held factorization itself is the
/// [`BlockSystem`]'s ([`BlockSystem::has_factor`]).
#[derive(Debug, Clone, Default)]
pub struct Reuse {
    prev: Option<Vec<f64>>,
    refactor_next: bool,
    /// Counters of the run.
    pub counts: SolveCounts,
}

impl Reuse {
    /// Forgets the previous solution and any pending refactorization request (the counters
    /// stay): the state of a fresh start.
    pub fn reset(&mut self) {
        self.prev = None;
        self.refactor_next = false;
    }

    /// The next evaluation refactorizes (e.g. after a change of k_n, which scales the
    /// relaxation dashpot's blocks).
    pub fn request_refactor(&mut self) {
        self.refactor_next = true;
    }
}

/// The three right-hand sides (then solutions), column-major, `3n` each.
#[derive(Debug, Clone)]
pub struct Rhs {
    dim: usize,
    data: Vec<f64>,
}

impl Rhs {
    fn new(n: usize) -> Rhs {
        Rhs { dim: 3 * n, data: vec![0.0; 9 * n] }
    }
    fn add(&mut self, col: usize, k: usize, f: [f64; 3]) {
        let o = col * self.dim + 3 * k;
        for c in 0..3 {
            self.data[o + c] += f[c];
        }
    }
    fn sub(&mut self, col: usize, k: usize, f: [f64; 3]) {
        self.add(col, k, f.map(|v| -v));
    }
    /// Entry `(Fx, Fy, T)` or `(Ux, Uy, ω)` of particle `k` in column `col`.
    pub fn get(&self, col: usize, k: usize) -> [f64; 3] {
        let o = col * self.dim + 3 * k;
        [self.data[o], self.data[o + 1], self.data[o + 2]]
    }
    fn column(&self, col: usize) -> &[f64] {
        &self.data[col * self.dim..(col + 1) * self.dim]
    }
}

/// The stress split by mechanism at the final velocities (σ0); the four parts sum to the total.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StressParts {
    /// Solvent (`σ_xy = γ̇`) and lubrication of the pairs not in contact.
    pub hydro: Sym2,
    /// Contact dashpots (their virial, or the frozen-lubrication stresslets).
    pub dashpot: Sym2,
    /// Contact springs (virial; with the implicit step, of the springs' forces over the step,
    /// `F(x) − dt K U`).
    pub contact: Sym2,
    /// Repulsion (virial).
    pub repulsion: Sym2,
}

/// Everything one velocity evaluation produces.
#[derive(Debug, Clone)]
pub struct Eval {
    /// What was imposed (the stress, or the shear rate).
    pub control: Control,
    /// Shear rate: from the stress condition, or the imposed one.
    pub gdot: f64,
    /// Non-affine velocities `(Ux − γ̇y, Uy, ω + γ̇/2)`.
    pub v: Vec<[f64; 3]>,
    /// Stress per unit γ̇ of the rate-proportional column (solvent and dashpots included), σ0.
    pub sigma_rate: Sym2,
    /// Stress of the contact-spring column (spring virial + the hydrodynamic stress the
    /// springs' velocities induce), σ0.
    pub sigma_contact: Sym2,
    /// Stress of the repulsion column, σ0.
    pub sigma_rep: Sym2,
    /// Of the three columns, the dashpots' share (rate column per unit γ̇), σ0.
    pub dashpot_columns: [Sym2; 3],
    /// Of the three columns, the implicit spring increments' share (rate column per unit γ̇;
    /// zero for an explicit evaluation), σ0: part of the contact stress.
    pub implicit_columns: [Sym2; 3],
    /// Total stress recomputed from the final velocities (independent check), σ0.
    pub sigma_total: Sym2,
    /// The total by mechanism, σ0.
    pub parts: StressParts,
    /// Largest relative residual `|R q − b|/|b|` of the solves (None when not checked:
    /// [`Context::check_residual`]).
    pub residual: Option<f64>,
    /// Number of contacts.
    pub n_contacts: usize,
    /// Frictional contacts (tangential spring force > 0).
    pub n_frictional: usize,
    /// Interacting pairs (h ≤ h_max).
    pub n_interactions: usize,
    /// Largest overlap `−h` (0 if none).
    pub max_overlap: f64,
    /// Smallest reduced gap.
    pub min_gap: f64,
    /// Largest slip speed.
    pub max_slip: f64,
    /// Largest Coulomb ratio |F_t|/(μ F_n) over contacts (≤ 1 + 1e-12).
    pub max_coulomb: f64,
    /// Per pattern pair (inactive pairs carry no data).
    pub pairs: Vec<PairEval>,
}

/// What an evaluation reads: the parameters, radii, pattern and the optional thread pool.
pub struct Context<'a> {
    /// What is imposed in this evaluation (stress control at `params.stress` by default).
    pub control: Control,
    /// Parameters.
    pub params: &'a Params,
    /// Radii.
    pub radii: &'a [f64],
    /// Pattern pairs `(i, j)`, `i < j`.
    pub pattern: &'a [(usize, usize)],
    /// Thread pool of the per-pair work (None: serial).
    pub pool: Option<&'a rayon::ThreadPool>,
    /// Box side Lx (a).
    pub lx: f64,
    /// Box side Ly (a).
    pub ly: f64,
    /// Step number (for error messages).
    pub step: u64,
    /// Whether [`solve`] checks its residual (a pass over the pairs, ~10% of a step at N = 500):
    /// for evaluations that are recorded or returned, not for every step.
    pub check_residual: bool,
    /// Step length of the implicit spring step (6πη0a²/F0): the contact springs' stiffness
    /// times it enters the matrix ([`crate::interaction::with_implicit_springs`]); 0: an
    /// explicit evaluation.
    pub dt_implicit: f64,
    /// Whether [`solve`] may use the held factorization of an earlier evaluation (only with
    /// [`Params::factor_reuse_tol`] > 0); false: factorize.
    pub factor_reuse: bool,
    /// Normal contact stiffness k_n of the evaluation (F0/a).
    pub kn: f64,
}

/// The configuration an evaluation is taken at.
#[derive(Debug, Clone, Copy)]
pub struct Configuration<'a> {
    /// Positions (a), one per particle.
    pub x: &'a [Vec2],
    /// Strain γ of the Lees–Edwards cell.
    pub strain: f64,
    /// Tangential spring stretch of each pattern pair (a; None: not in contact).
    pub stretch: &'a [Option<Vec2>],
}

/// What an evaluation writes besides its result: the matrix (and its held factorization), the
/// run's timings and the solves' carried state ([`Reuse`]).
pub struct Workspace<'a> {
    /// The block system of the pattern.
    pub sys: &'a mut BlockSystem,
    /// Wall seconds by part, accumulated.
    pub timings: &'a mut Timings,
    /// The solves' carried state and counters.
    pub reuse: &'a mut Reuse,
}

impl Context<'_> {
    /// `f(k)` for every pattern pair `k`, in order (in parallel on the pool).
    fn map_pairs<T: Send>(&self, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
        self.map_pairs_into(Vec::new(), f)
    }

    /// [`Context::map_pairs`] into `out` (cleared first; its allocation is reused: the
    /// per-pair evaluations of a step are megabytes at N ≥ 500, and allocating them afresh
    /// for every evaluation costs page faults when the allocator returns the memory between
    /// evaluations).
    fn map_pairs_into<T: Send>(&self, mut out: Vec<T>, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
        let m = self.pattern.len();
        out.clear();
        match self.pool {
            Some(pool) => pool.install(|| (0..m).into_par_iter().with_min_len(64).map(&f).collect_into_vec(&mut out)),
            None => out.extend((0..m).map(f)),
        }
        out
    }
}

/// Per-particle drag block: `a` on translation, `(4/3)a³` on rotation.
pub fn drag(a: f64) -> [f64; 3] {
    [a, a, 4.0 / 3.0 * a * a * a]
}

/// The whole evaluation at configuration `at`: [`assemble`] (into `buf`'s allocation, e.g. an
/// earlier evaluation's `pairs`), [`solve`] (with the workspace's matrix and carried solve
/// state), [`stresses`], [`diagnostics`].
pub fn evaluate(ctx: &Context, at: &Configuration, ws: &mut Workspace, buf: Vec<PairEval>) -> Result<Eval, SimError> {
    let strain = at.strain;
    let t0 = std::time::Instant::now();
    let (mut pairs, mut rhs, worst) = assemble(ctx, ws.sys, at, buf)?;
    ws.timings.assembly += t0.elapsed().as_secs_f64();
    let residual = solve(ctx, ws, &pairs, &mut rhs, worst, strain)?;
    let t2 = std::time::Instant::now();
    let ColumnStresses { gdot, v, columns: [sigma_rate, sigma_contact, sigma_rep], dashpot: dashpot_columns, implicit } =
        stresses(ctx, &pairs, &rhs, strain)?;
    let d = diagnostics(ctx, &mut pairs, &v, gdot);
    ws.timings.rest += t2.elapsed().as_secs_f64();
    Ok(Eval {
        control: ctx.control,
        gdot,
        v,
        sigma_rate,
        sigma_contact,
        sigma_rep,
        dashpot_columns,
        implicit_columns: implicit,
        sigma_total: d.sigma_total,
        parts: d.parts,
        residual,
        n_contacts: d.n_contacts,
        n_frictional: d.n_frictional,
        n_interactions: d.n_interactions,
        max_overlap: d.max_overlap,
        min_gap: d.min_gap,
        max_slip: d.max_slip,
        max_coulomb: d.max_coulomb,
        pairs,
    })
}
