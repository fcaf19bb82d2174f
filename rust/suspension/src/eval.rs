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
use crate::interaction::{PairEval, evaluate_pair, with_implicit_springs};
use crate::params::Params;
use crate::pcg::PcgFailure;
use crate::protocol::Control;
use crate::solver::BlockSystem;
use crate::stress::{Sym2, add_scaled};
use forcespace_cell::{Cell, Vec2};
use rayon::prelude::*;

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

/// What [`assemble`] returns: every pattern pair, the right-hand sides at γ̇ = 1, and the worst
/// (smallest-gap) pair `(i, j, h)` for error messages.
pub type Assembled = (Vec<PairEval>, Rhs, (usize, usize, f64));

/// Evaluates every pattern pair at configuration `at` (stiffness `ctx.kn`) and assembles R_FU
/// into `sys` and the right-hand sides at γ̇ = 1. Returns the pairs (in `buf`'s allocation,
/// cleared first), the right-hand sides and the worst (smallest-gap) pair `(i, j, h)`.
pub fn assemble(
    ctx: &Context,
    sys: &mut BlockSystem,
    at: &Configuration,
    buf: Vec<PairEval>,
) -> Result<Assembled, SimError> {
    let cell = Cell::lees_edwards(ctx.lx, ctx.ly, at.strain)?;
    let radii = ctx.radii;
    let (x, stretch, kn) = (at.x, at.stretch, ctx.kn);
    let pairs = ctx.map_pairs_into(buf, |k| {
        let (i, j) = ctx.pattern[k];
        let mut pe = evaluate_pair(i, j, x, radii, &cell, ctx.params, kn, stretch[k]);
        with_implicit_springs(&mut pe, radii[i], radii[j], ctx.params, kn, ctx.dt_implicit);
        pe
    });
    sys.clear();
    let mut rhs = Rhs::new(x.len());
    for (k, &a) in radii.iter().enumerate() {
        let dg = drag(a);
        sys.add_diag(k, &[[dg[0], 0.0, 0.0], [0.0, dg[1], 0.0], [0.0, 0.0, dg[2]]]);
    }
    let mut worst = (0usize, 0usize, f64::INFINITY);
    for (k, pe) in pairs.iter().enumerate() {
        if !pe.active() {
            continue;
        }
        let (i, j) = ctx.pattern[k];
        if pe.h < worst.2 {
            worst = (i, j, pe.h);
        }
        add_pair_blocks(sys, &mut rhs, k, (i, j), pe);
        add_pair_forces(&mut rhs, (i, j), (radii[i], radii[j]), pe);
    }
    Ok((pairs, rhs, worst))
}

/// Pair `k = (i, j)`'s resistance blocks (and, in an implicit evaluation, its springs'
/// stiffness blocks) into `sys`, its rate-proportional forces into the [`RATE`] column.
fn add_pair_blocks(sys: &mut BlockSystem, rhs: &mut Rhs, k: usize, (i, j): (usize, usize), pe: &PairEval) {
    sys.add_diag(i, &pe.blocks.kii);
    sys.add_diag(j, &pe.blocks.kjj);
    sys.add_pair(k, &pe.blocks.kij);
    rhs.add(RATE, i, pe.fe.0);
    rhs.add(RATE, j, pe.fe.1);
    if pe.implicit {
        sys.add_diag(i, &pe.ks.kii);
        sys.add_diag(j, &pe.ks.kjj);
        sys.add_pair(k, &pe.ks.kij);
        rhs.add(RATE, i, pe.fes.0);
        rhs.add(RATE, j, pe.fes.1);
    }
}

/// Pair `(i, j)`'s spring forces into the [`CONTACT`] column and its repulsion into the
/// [`REPULSION`] column (radii `(ai, aj)`, a).
fn add_pair_forces(rhs: &mut Rhs, (i, j): (usize, usize), (ai, aj): (f64, f64), pe: &PairEval) {
    if pe.in_contact() {
        let fi = pe.spring_on_i(ai);
        rhs.add(CONTACT, i, fi);
        let t = Vec2::new(-pe.n.y, pe.n.x);
        rhs.add(CONTACT, j, [-fi[0], -fi[1], aj * pe.ft_spring.dot(&t)]);
    }
    if pe.f_rep > 0.0 {
        let f = pe.f_rep * pe.n;
        rhs.sub(REPULSION, i, [f.x, f.y, 0.0]);
        rhs.add(REPULSION, j, [f.x, f.y, 0.0]);
    }
}

/// Factorizes R_FU and solves the three columns in place; returns the largest relative
/// residual `|R q − b|/|b|`, recomputed from the pair blocks (independent of the factor), when
/// `ctx.check_residual` (else None; non-finite velocities are an error either way).
/// Times the factorization and the solves into `ws.timings`.
///
/// Factorization reuse ([`Params::factor_reuse_tol`] > 0 and `ctx.factor_reuse`): when `sys`
/// holds a factorization (of an earlier evaluation on the same pattern: a new pattern has
/// none) and no refactorization is pending, the columns are solved by conjugate gradients
/// preconditioned with it ([`BlockSystem::pcg_solve`]), from the previous evaluation's solution
/// of each column (zero at the first, or where it is worse than zero), to `factor_reuse_tol`;
/// a solve that took more than `factor_reuse_refactor_iter` iterations makes the next
/// evaluation refactorize; one that did not converge in `factor_reuse_max_iter` is redone by
/// a factorization and a direct solve. Every decision depends on the evaluations' values
/// only: bitwise reproducible.
pub fn solve(
    ctx: &Context,
    ws: &mut Workspace,
    pairs: &[PairEval],
    rhs: &mut Rhs,
    worst: (usize, usize, f64),
    strain: f64,
) -> Result<Option<f64>, SimError> {
    let b = if ctx.check_residual { Some(rhs.clone()) } else { None };
    let p = ctx.params;
    let reuse_on = ctx.factor_reuse && p.factor_reuse_tol > 0.0;
    ws.reuse.counts.solves += 1;
    let mut solved = false;
    let t_start = std::time::Instant::now();
    let mut t1 = t_start;
    if reuse_on && ws.sys.has_factor() && !ws.reuse.refactor_next {
        solved = solve_reused(p, ws, rhs);
        t1 = std::time::Instant::now();
        let dt = (t1 - t_start).as_secs_f64();
        ws.reuse.counts.pcg_seconds += dt;
        ws.timings.solves += dt;
    }
    if !solved {
        solve_direct(ctx, ws, rhs, worst, strain, t1)?;
    }
    let t2 = std::time::Instant::now();
    if reuse_on {
        ws.reuse.prev = Some(rhs.data.clone());
    }
    if rhs.data.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite { what: "velocity", step: ctx.step, strain });
    }
    let Some(b) = b else {
        return Ok(None);
    };
    let r = applied_resistance(ctx, pairs, rhs);
    let mut residual: f64 = 0.0;
    let t3 = std::time::Instant::now();
    for col in 0..3 {
        let bn: f64 = b.column(col).iter().map(|v| v * v).sum::<f64>().sqrt();
        if bn > 0.0 {
            let rn: f64 = r.column(col).iter().zip(b.column(col)).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
            residual = residual.max(rn / bn);
        }
    }
    ws.timings.rest += t3.elapsed().as_secs_f64() + (t3 - t2).as_secs_f64();
    Ok(Some(residual))
}

/// Conjugate gradients preconditioned with the held factorization, from the previous solution
/// (or zero), into `rhs` when they converge; counts the attempt. Returns whether it converged.
fn solve_reused(p: &Params, ws: &mut Workspace, rhs: &mut Rhs) -> bool {
    let reuse = &mut *ws.reuse;
    let mut x = reuse.prev.take().unwrap_or_else(|| vec![0.0; rhs.data.len()]);
    let out = ws.sys.pcg_solve(&rhs.data, &mut x, 3, p.factor_reuse_tol, p.factor_reuse_max_iter as usize);
    let its = match out {
        Ok(it) => it,
        Err(PcgFailure::NotConverged { iterations, .. } | PcgFailure::Breakdown { iterations }) => iterations,
    };
    reuse.counts.pcg_iterations += its as u64;
    if out.is_ok() {
        rhs.data.copy_from_slice(&x);
        reuse.counts.pcg_solves += 1;
        reuse.refactor_next = its > p.factor_reuse_refactor_iter as usize;
        true
    } else {
        reuse.counts.pcg_failures += 1;
        false
    }
}

/// A numeric factorization and the three back-solves in place (timed from `t1`); a failed
/// factorization names the worst pair.
fn solve_direct(
    ctx: &Context,
    ws: &mut Workspace,
    rhs: &mut Rhs,
    worst: (usize, usize, f64),
    strain: f64,
    t1: std::time::Instant,
) -> Result<(), SimError> {
    ws.sys.factor_on(ctx.pool).map_err(|e| SimError::Factorization {
        step: ctx.step,
        strain,
        i: worst.0,
        j: worst.1,
        gap: worst.2,
        detail: e.to_string(),
    })?;
    ws.reuse.counts.factorizations += 1;
    ws.reuse.refactor_next = false;
    let t2 = std::time::Instant::now();
    ws.sys.solve(&mut rhs.data, 3);
    let t3 = std::time::Instant::now();
    ws.timings.factorization += (t2 - t1).as_secs_f64();
    ws.timings.solves += (t3 - t2).as_secs_f64();
    Ok(())
}

/// `R q` for the three solved columns `q`, recomputed from the drag and the pair blocks (the
/// implicit springs' included), in one pass over the pairs.
fn applied_resistance(ctx: &Context, pairs: &[PairEval], q: &Rhs) -> Rhs {
    let mut r = Rhs::new(ctx.radii.len());
    for (k, &a) in ctx.radii.iter().enumerate() {
        let dg = drag(a);
        for col in 0..3 {
            let qk = q.get(col, k);
            r.add(col, k, [dg[0] * qk[0], dg[1] * qk[1], dg[2] * qk[2]]);
        }
    }
    let applied = ctx.map_pairs(|k| {
        let pe = &pairs[k];
        if !pe.active() {
            return None;
        }
        let (i, j) = ctx.pattern[k];
        Some([0, 1, 2].map(|col| {
            let (qi, qj) = (q.get(col, i), q.get(col, j));
            let (mut fi, mut fj) = pe.blocks.apply(qi, qj);
            if pe.implicit {
                let (si, sj) = pe.ks.apply(qi, qj);
                for c in 0..3 {
                    fi[c] += si[c];
                    fj[c] += sj[c];
                }
            }
            (fi, fj)
        }))
    });
    for (k, a) in applied.iter().enumerate() {
        if let Some(cols) = a {
            let (i, j) = ctx.pattern[k];
            for (col, (fi, fj)) in cols.iter().enumerate() {
                r.add(col, i, *fi);
                r.add(col, j, *fj);
            }
        }
    }
    r
}

/// The stresses of the three solved columns, γ̇ from the imposed stress (or the imposed γ̇
/// under rate control, `ctx.control`), and the final
/// non-affine velocities `v = γ̇ q_rate + q_contact + q_repulsion`.
pub fn stresses(ctx: &Context, pairs: &[PairEval], q: &Rhs, strain: f64) -> Result<ColumnStresses, SimError> {
    let p = ctx.params;
    let rot = p.rotation_stresslet;
    let per_pair = ctx.map_pairs(|k| {
        let pe = &pairs[k];
        if !pe.active() {
            return None;
        }
        let (i, j) = ctx.pattern[k];
        let h = [
            pe.hydro_stress(q.get(RATE, i), q.get(RATE, j), 1.0, rot),
            pe.hydro_stress(q.get(CONTACT, i), q.get(CONTACT, j), 0.0, rot),
            pe.hydro_stress(q.get(REPULSION, i), q.get(REPULSION, j), 0.0, rot),
        ];
        let inc = if pe.implicit {
            Some([
                pe.spring_increment_stress(q.get(RATE, i), q.get(RATE, j), 1.0),
                pe.spring_increment_stress(q.get(CONTACT, i), q.get(CONTACT, j), 0.0),
                pe.spring_increment_stress(q.get(REPULSION, i), q.get(REPULSION, j), 0.0),
            ])
        } else {
            None
        };
        Some((h, pe.spring_stress(), pe.repulsion_stress(), pe.in_contact(), inc))
    });
    let mut cols: [Sym2; 3] = [[0.0; 3]; 3];
    let mut dash: [Sym2; 3] = [[0.0; 3]; 3];
    let mut imp: [Sym2; 3] = [[0.0; 3]; 3];
    for (h, spring, rep, contact, inc) in per_pair.iter().flatten() {
        for c in 0..3 {
            add_scaled(&mut cols[c], &h[c], 1.0);
            if *contact {
                add_scaled(&mut dash[c], &h[c], 1.0);
            }
            if let Some(inc) = inc {
                add_scaled(&mut cols[c], &inc[c], 1.0);
                add_scaled(&mut imp[c], &inc[c], 1.0);
            }
        }
        add_scaled(&mut cols[CONTACT], spring, 1.0);
        add_scaled(&mut cols[REPULSION], rep, 1.0);
    }
    let scale = SIX_PI / (ctx.lx * ctx.ly);
    let mut sigma_rate = [0.0, 1.0, 0.0];
    add_scaled(&mut sigma_rate, &cols[RATE], scale);
    let sigma_contact = cols[CONTACT].map(|v| v * scale);
    let sigma_rep = cols[REPULSION].map(|v| v * scale);
    let dash = dash.map(|d| d.map(|v| v * scale));
    let imp = imp.map(|d| d.map(|v| v * scale));
    let gdot = match ctx.control {
        Control::Stress(stress) => (stress - sigma_contact[1] - sigma_rep[1]) / sigma_rate[1],
        Control::Rate(rate) => rate,
    };
    if !gdot.is_finite() {
        return Err(SimError::NonFinite { what: "shear rate", step: ctx.step, strain });
    }
    let v: Vec<[f64; 3]> = (0..ctx.radii.len())
        .map(|k| {
            let (a, b, c) = (q.get(RATE, k), q.get(CONTACT, k), q.get(REPULSION, k));
            [gdot * a[0] + b[0] + c[0], gdot * a[1] + b[1] + c[1], gdot * a[2] + b[2] + c[2]]
        })
        .collect();
    Ok(ColumnStresses { gdot, v, columns: [sigma_rate, sigma_contact, sigma_rep], dashpot: dash, implicit: imp })
}

/// What [`stresses`] returns (σ0).
pub struct ColumnStresses {
    /// Shear rate.
    pub gdot: f64,
    /// Final non-affine velocities.
    pub v: Vec<[f64; 3]>,
    /// `[σ_rate per unit γ̇ (solvent included), σ_contact, σ_rep]`: the stress of each column.
    pub columns: [Sym2; 3],
    /// The dashpots' share of each column.
    pub dashpot: [Sym2; 3],
    /// The implicit spring increments' share of each column.
    pub implicit: [Sym2; 3],
}

/// Contact statistics, slip velocities (stored in `pairs`) and the total stress recomputed
/// from the final velocities `v` at shear rate `gdot`, by mechanism (σ0).
pub struct Diagnostics {
    /// Total stress, σ0.
    pub sigma_total: Sym2,
    /// The total by mechanism, σ0.
    pub parts: StressParts,
    /// Contacts.
    pub n_contacts: usize,
    /// Frictional contacts.
    pub n_frictional: usize,
    /// Interacting pairs.
    pub n_interactions: usize,
    /// Largest overlap.
    pub max_overlap: f64,
    /// Smallest reduced gap.
    pub min_gap: f64,
    /// Largest slip speed.
    pub max_slip: f64,
    /// Largest Coulomb ratio.
    pub max_coulomb: f64,
}

/// See [`Diagnostics`].
pub fn diagnostics(ctx: &Context, pairs: &mut [PairEval], v: &[[f64; 3]], gdot: f64) -> Diagnostics {
    let p = ctx.params;
    let rot = p.rotation_stresslet;
    let radii = ctx.radii;
    let per_pair = ctx.map_pairs(|k| {
        let pe = &pairs[k];
        if !pe.active() {
            return None;
        }
        let (i, j) = ctx.pattern[k];
        let hydro = pe.hydro_stress(v[i], v[j], gdot, rot);
        let slip = if pe.in_contact() && p.mu_f > 0.0 {
            // Total relative velocity of j's image and i, total rotations.
            let du = Vec2::new(v[j][0] - v[i][0] + gdot * pe.d.y, v[j][1] - v[i][1]);
            crate::contact::slip_velocity(du, v[i][2] - 0.5 * gdot, v[j][2] - 0.5 * gdot, radii[i], radii[j], pe.n)
        } else {
            Vec2::zeros()
        };
        let mut spring = pe.spring_stress();
        if pe.implicit {
            add_scaled(&mut spring, &pe.spring_increment_stress(v[i], v[j], gdot), 1.0);
        }
        Some((hydro, spring, pe.repulsion_stress(), slip))
    });
    let mut parts = StressParts { hydro: [0.0, gdot, 0.0], ..Default::default() };
    let mut sums = StressParts::default();
    let (mut n_contacts, mut n_fric, mut n_int) = (0, 0, 0);
    let (mut max_ov, mut min_gap, mut max_slip, mut max_coul) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
    for (k, item) in per_pair.into_iter().enumerate() {
        let Some((hydro, spring, rep, slip)) = item else { continue };
        let pe = &mut pairs[k];
        n_int += 1;
        min_gap = min_gap.min(pe.h);
        if pe.in_contact() {
            add_scaled(&mut sums.dashpot, &hydro, 1.0);
            n_contacts += 1;
            max_ov = max_ov.max(-pe.h);
            if pe.ft_spring.norm() > 0.0 {
                n_fric += 1;
            }
            if p.mu_f > 0.0 && pe.fn_spring > 0.0 {
                max_coul = max_coul.max(pe.ft_spring.norm() / (p.mu_f * pe.fn_spring));
            }
            pe.slip = slip;
            max_slip = max_slip.max(slip.norm());
        } else {
            add_scaled(&mut sums.hydro, &hydro, 1.0);
        }
        add_scaled(&mut sums.contact, &spring, 1.0);
        add_scaled(&mut sums.repulsion, &rep, 1.0);
    }
    let scale = SIX_PI / (ctx.lx * ctx.ly);
    add_scaled(&mut parts.hydro, &sums.hydro, scale);
    parts.dashpot = sums.dashpot.map(|x| x * scale);
    parts.contact = sums.contact.map(|x| x * scale);
    parts.repulsion = sums.repulsion.map(|x| x * scale);
    let mut sigma_total = [0.0; 3];
    for s in [&parts.hydro, &parts.dashpot, &parts.contact, &parts.repulsion] {
        add_scaled(&mut sigma_total, s, 1.0);
    }
    Diagnostics {
        sigma_total,
        parts,
        n_contacts,
        n_frictional: n_fric,
        n_interactions: n_int,
        max_overlap: max_ov,
        min_gap,
        max_slip,
        max_coulomb: max_coul,
    }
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
