//! The stress-controlled simulation: the pattern of pairs and its symbolic analysis, Euler /
//! predictor–corrector steps with adaptive dt, stiffness adaptation, shear-jamming and stall
//! detection, the time series and snapshots (spec §2, §3, §6). One velocity evaluation is
//! [`crate::eval`]; one pair of it [`crate::interaction`].
//!
//! Stress convention of every reported tensor: tensile positive (σ = 2η0E + stresslets −
//! virial/area), so that `σ_xy` equals the imposed stress, `P = −(σ_xx + σ_yy)/2 > 0`,
//! `μ = σ_xy/P`, `N1 = σ_xx − σ_yy`. Units σ0: a per-area sum in F0/a is multiplied by 6π
//! (spec §0); the solvent contributes `σ_xy = γ̇`. The virial of a pair force `f` of i on j is
//! `r_ij ⊗ f` (docs/conventions.md); it enters σ with a minus sign (repulsion → P > 0).

use crate::error::SimError;
use crate::eval::{self, Configuration, Context, Eval, Reuse, SolveCounts, Timings, Workspace};
use crate::integrator::{self, Evaluator, Increment, Request, Start, Stepped};
use crate::interaction::PairEval;
use crate::params::Params;
use crate::protocol::{Control, Drive, Protocol};
use crate::solver::BlockSystem;

use crate::updater::{jamming, stiffness};
use crate::writer::records::{self, Moment, RecordGrid};
use crate::writer::snapshot;
use forcespace_cell::{Cell, Vec2};
use std::collections::HashMap;

pub use crate::state::{Carry, Pairs, Pattern, State};
pub use crate::writer::records::Record;
pub use crate::writer::snapshot::Snapshot;

mod pattern;

/// How many finished evaluations' per-pair allocations a simulation keeps for reuse (a
/// predictor–corrector step holds two evaluations at once, an implicit step's redone solve
/// one more).
const SPARE_PAIR_BUFFERS: usize = 3;

/// How an `advance` call ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The target strain was reached.
    Reached,
    /// The step budget of the call was used up.
    Steps,
    /// Shear jammed (γ̇ ≈ 0 or negative for `jam_steps` steps).
    Jammed,
    /// Stalled: γ̇ below `min_shear_rate` for `jam_steps` steps (a crawl near jamming).
    Stalled,
}

/// A running simulation: its [`State`] (the one copy of everything a step changes), and what
/// it derives from it and keeps for speed (the symbolic analysis of the state's pattern, the
/// solves' carried state, spare allocations), its records and its protocol.
pub struct Simulation {
    params: Params,
    st: State,
    /// The matrix of the state's pattern and its symbolic analysis (None: not built yet, the
    /// first evaluation builds it).
    system: Option<BlockSystem>,
    /// Pairs within this distance (a) at a build are in the pattern: twice the largest radius
    /// times (1 + h_max/2), plus the skin.
    pattern_range: f64,
    pool: Option<rayon::ThreadPool>,
    /// Number of symbolic factorizations (pattern rebuilds).
    pub rebuilds: u64,
    /// Wall seconds by part of the evaluations.
    pub timings: Timings,
    /// The solves' carried state under factorization reuse, and their counters.
    reuse: Reuse,
    /// Allocations of finished evaluations' per-pair arrays, reused by the next evaluations
    /// (at most [`SPARE_PAIR_BUFFERS`]).
    spare_pairs: Vec<Vec<PairEval>>,
    records: Vec<Record>,
    /// Which steps are recorded.
    grid: RecordGrid,
    /// The shear protocol (default: steady shear at `params.stress`).
    protocol: Protocol,
    /// Protocol strain Γ (crate::protocol).
    protocol_strain: f64,
}

impl Simulation {
    /// A simulation from a state (fresh, a checkpoint, or any configuration: overlapping pairs
    /// start as contacts with unstretched tangential springs unless `st.contacts` gives their
    /// stretch). Validates parameters and positions.
    pub fn new(params: Params, st: State, record_every: f64) -> Result<Simulation, SimError> {
        params.validate()?;
        st.validate_particles()?;
        let n = st.positions.len();
        crate::param_table::known("record_every").check_value(record_every)?;
        st.validate_contacts()?;
        let cell = Cell::lees_edwards(st.lx, st.ly, st.strain)?;
        let amax = st.radii.iter().cloned().fold(0.0, f64::max);
        let range = 2.0 * amax * (1.0 + 0.5 * params.h_max) + params.skin;
        if range > cell.max_cutoff() {
            return Err(SimError::BoxTooSmall { n, range, half_width: cell.max_cutoff() });
        }
        let pool = if params.threads > 1 {
            Some(rayon::ThreadPoolBuilder::new().num_threads(params.threads).build().map_err(|e| {
                SimError::OutOfRange {
                    name: "threads",
                    value: params.threads as f64,
                    allowed: format!("a thread pool could not be built: {e}"),
                }
            })?)
        } else {
            None
        };
        st.validate_pattern()?;
        let next_record = st.strain;
        let protocol = Protocol::stress(params.stress);
        let protocol_strain = st.strain;
        Ok(Simulation {
            params,
            st,
            system: None,
            pattern_range: range,
            pool,
            rebuilds: 0,
            timings: Timings::default(),
            reuse: Reuse::default(),
            spare_pairs: Vec::new(),
            records: Vec::new(),
            grid: RecordGrid::new(record_every, next_record),
            protocol,
            protocol_strain,
        })
    }

    /// Drives the run by `protocol` instead of steady shear at `params.stress` (issue 15), from
    /// protocol strain `protocol_strain` (Γ; `None`: the cell's strain, as a fresh run starts).
    /// The record grid restarts at the protocol's clock. `params.stress` then only sets the
    /// defaults derived from it (the initial k_n).
    pub fn set_protocol(&mut self, protocol: Protocol, protocol_strain: Option<f64>) -> Result<(), SimError> {
        protocol.validate()?;
        let g = protocol_strain.unwrap_or(self.st.strain);
        crate::error::check_range("protocol_strain", g, g.is_finite(), "finite")?;
        self.protocol = protocol;
        self.protocol_strain = g;
        self.grid.restart(self.clock());
        Ok(())
    }

    /// The shear protocol.
    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// Protocol strain Γ: the strain along the imposed direction (crate::protocol).
    pub fn protocol_strain(&self) -> f64 {
        self.protocol_strain
    }

    /// The protocol's clock now (Γ, or cycles of an oscillation): what [`Simulation::advance`]
    /// counts to.
    pub fn clock(&self) -> f64 {
        self.protocol.clock(self.st.time, self.protocol_strain)
    }

    /// Continues the record grid of an earlier run: the next time-series row is recorded at the
    /// first step at or past strain `next_record` (then every `record_every`), instead of at the
    /// strain this simulation was constructed at — so a resumed run records the rows an
    /// uninterrupted one would. `next_record` must be finite.
    pub fn set_next_record(&mut self, next_record: f64) -> Result<(), SimError> {
        crate::error::check_range("next_record", next_record, next_record.is_finite(), "finite")?;
        self.grid.restart(next_record);
        Ok(())
    }

    /// Parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Time-series rows recorded since the last call.
    pub fn take_records(&mut self) -> Vec<Record> {
        std::mem::take(&mut self.records)
    }

    fn cell(&self, strain: f64) -> Result<Cell, SimError> {
        Ok(Cell::lees_edwards(self.st.lx, self.st.ly, strain)?)
    }

    /// The velocity evaluation `r` asks for; `factor_reuse`: whether it may solve with the
    /// held factorization ([`Params::factor_reuse_tol`]).
    fn evaluate_with(&mut self, r: &Request, factor_reuse: bool) -> Result<Eval, SimError> {
        let ctx = Context {
            control: r.control,
            params: &self.params,
            radii: &self.st.radii,
            pattern: &self.st.pairs.built().pairs,
            pool: self.pool.as_ref(),
            lx: self.st.lx,
            ly: self.st.ly,
            step: self.st.step,
            check_residual: r.check_residual,
            dt_implicit: r.dt_implicit,
            factor_reuse,
            kn: self.st.kn,
        };
        let mut ws = Workspace {
            sys: self.system.as_mut().expect("pattern built"),
            timings: &mut self.timings,
            reuse: &mut self.reuse,
        };
        let buf = self.spare_pairs.pop().unwrap_or_default();
        eval::evaluate(&ctx, &r.at, &mut ws, buf)
    }

    /// What the linear solves did so far: factorizations, conjugate-gradient solves of a
    /// reused factorization, their iterations and failures ([`Params::factor_reuse_tol`]).
    pub fn solve_counts(&self) -> SolveCounts {
        self.reuse.counts
    }

    /// One step; returns the evaluation at the start of the step (its solve residual checked)
    /// and the dt taken.
    pub fn step(&mut self) -> Result<(Eval, f64), SimError> {
        self.step_checked(true)
    }

    /// One step, checking the start evaluation's solve residual only if `check_residual` (the
    /// steps that are recorded; the check costs ~10% of a step): the integrator's increment
    /// ([`crate::integrator`]) applied to the state, then the stiffness update.
    fn step_checked(&mut self, check_residual: bool) -> Result<(Eval, f64), SimError> {
        self.prepare_pattern()?;
        let x0 = self.st.positions.clone();
        let stretch0 = self.st.pairs.built().stretch.clone();
        let control0 = self.protocol.control(self.st.time, self.protocol_strain);
        let start = Start {
            x0: &x0,
            stretch0: &stretch0,
            strain: self.st.strain,
            time: self.st.time,
            protocol_strain: self.protocol_strain,
            control0,
            check_residual,
            prev_max_slip: self.st.carry.prev_max_slip,
            dt_next: self.st.carry.dt_next,
        };
        let Stepped { e0, dt, increment, dt_next } = integrator::step(self.params.integrator, self, &start)?;
        if let Some(dt_next) = dt_next {
            self.st.carry.dt_next = dt_next;
        }
        self.st.carry.prev_max_slip = e0.max_slip;
        self.apply(increment, control0, dt)?;
        if stiffness::update(&self.params, &mut self.st, e0.max_overlap) {
            self.reuse.request_refactor();
        }
        Ok((e0, dt))
    }

    /// Applies a step's increment of length `dt` taken under `control0` (the protocol strain
    /// advances by d·dγ with d the imposed direction at the start of the step: d = 1 for a
    /// steady run, Γ = γ bitwise).
    fn apply(&mut self, inc: Increment, control0: Control, dt: f64) -> Result<(), SimError> {
        let Increment { x1, dstrain, stretch1, vbar } = inc;
        let strain1 = self.st.strain + dstrain;
        let cell1 = self.cell(strain1)?;
        let pat = self.st.pairs.built_mut();
        for (k, p) in x1.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(SimError::NonFinite { what: "position", step: self.st.step, strain: self.st.strain });
            }
            self.st.positions[k] = cell1.wrap_box(*p).0;
            pat.disp[k] += vbar[k] * dt;
        }
        pat.stretch = stretch1;
        self.st.strain = strain1;
        self.protocol_strain += control0.direction() * dstrain;
        self.st.time += dt;
        self.st.step += 1;
        Ok(())
    }

    /// Steps until the strain reaches `target` (first step at or past it), at most `max_steps`
    /// steps, shear jamming or a stall. Records a time-series row at every multiple of
    /// `record_every`.
    ///
    /// Factorization reuse ([`Params::factor_reuse_tol`] > 0): every call starts without a
    /// held factorization and without a previous solution, so the first evaluation of a call
    /// factorizes. A run stepped in the same calls (checkpoints are written between calls) is
    /// then bitwise the same whether it was resumed from a checkpoint or not.
    pub fn advance(&mut self, target: f64, max_steps: u64) -> Result<Outcome, SimError> {
        if let Some(sys) = self.system.as_mut() {
            sys.discard_factor();
        }
        self.reuse.reset();
        for _ in 0..max_steps {
            if self.clock() >= target {
                return Ok(Outcome::Reached);
            }
            let (s0, t0, g0) = (self.st.strain, self.st.time, self.protocol_strain);
            let c0 = self.clock();
            let recorded = self.grid.due(c0);
            let (e, dt) = self.step_checked(recorded)?;
            if recorded {
                let at = Moment { strain: s0, time: t0, protocol_strain: g0, clock: c0 };
                self.records.push(records::row(&e, at, dt, self.st.kn, self.st.positions.len()));
                self.grid.advance(c0, &self.protocol);
            }
            let (control, gdot, sxy) = (e.control, e.gdot, e.sigma_total[1]);
            self.recycle(e);
            if !self.protocol.detects_jamming() {
                continue;
            }
            if let Some(end) = jamming::update(&self.params, &mut self.st.carry, control, gdot, sxy) {
                return Ok(end);
            }
        }
        Ok(if self.clock() >= target { Outcome::Reached } else { Outcome::Steps })
    }

    /// Sets the tangential spring stretch of the current contacts from their total tangential
    /// contact force, as a snapshot records it (ours, or LF_DEM's `int_` files): for each
    /// `(i, j, f)` with `f` the tangential contact force **of i on j** (F0, springs + dashpot),
    /// the dashpot's part is recomputed from the non-affine velocities `v` (`(Ux − γ̇y, Uy,
    /// ω − Ω∞)` per particle, the snapshot's) and shear rate `gdot`, and the rest is the spring:
    /// `ξ = F_t,spring/(k_t ρ/2)`, with `F_t,spring` on i. Pairs not in contact at the current
    /// positions are skipped. Returns how many stretches were set. (The stretch is the one state
    /// variable a snapshot does not hold; without this a continued run starts with unstretched
    /// springs and loses its frictional stress for the first ~1e-2 strain.)
    pub fn set_stretch_from_forces(
        &mut self,
        v: &[[f64; 3]],
        gdot: f64,
        forces: &[(usize, usize, Vec2)],
    ) -> Result<usize, SimError> {
        let n = self.st.positions.len();
        if v.len() != n {
            return Err(SimError::BadLength { name: "velocities", got: v.len(), expected: n });
        }
        self.prepare_pattern()?;
        let cell = self.cell(self.st.strain)?;
        let index: HashMap<(usize, usize), usize> =
            self.st.pairs.built().pairs.iter().enumerate().map(|(k, &p)| (p, k)).collect();
        let mut set = 0;
        for &(a, b, f) in forces {
            let (i, j, f) = if a < b { (a, b, f) } else { (b, a, -f) };
            if j >= n {
                return Err(SimError::OutOfRange {
                    name: "pairs",
                    value: j as f64,
                    allowed: format!("particle indices < n = {n}"),
                });
            }
            let Some(&k) = index.get(&(i, j)) else { continue };
            let pe = crate::interaction::evaluate_pair(
                i,
                j,
                &self.st.positions,
                &self.st.radii,
                &cell,
                &self.params,
                self.st.kn,
                None,
            );
            if !pe.in_contact() || self.params.mu_f == 0.0 || self.params.kt_ratio == 0.0 {
                continue;
            }
            let half = 0.5 * (self.st.radii[i] + self.st.radii[j]);
            let xi = snapshot::stretch_from_force(&pe, (v[i], v[j]), gdot, f, self.params.kt_ratio * self.st.kn * half);
            self.st.pairs.built_mut().stretch[k] = Some(xi);
            set += 1;
        }
        Ok(set)
    }

    /// The evaluation at the current state (no step), e.g. for diagnostics: always explicit
    /// (the springs' forces at the current positions, balanced by the velocities it returns),
    /// whatever the integrator.
    pub fn evaluate_now(&mut self) -> Result<Eval, SimError> {
        self.prepare_pattern()?;
        let x = self.st.positions.clone();
        let stretch = self.st.pairs.built().stretch.clone();
        let at = Configuration { x: &x, strain: self.st.strain, stretch: &stretch };
        let control = self.protocol.control(self.st.time, self.protocol_strain);
        // Always a factorization (exact to the direct solve's precision, whatever the reuse).
        self.evaluate_with(&Request { at, control, check_residual: true, dt_implicit: 0.0 }, false)
    }

    /// A snapshot of the current state: every interacting pair (h ≤ h_max) with the force of i
    /// on j by kind, contact states, velocities.
    pub fn snapshot(&mut self) -> Result<Snapshot, SimError> {
        let e = self.evaluate_now()?;
        let cell = self.cell(self.st.strain)?;
        Ok(snapshot::snapshot(&self.st, &e, &cell))
    }

    /// Stored entries of the matrix and of its Cholesky factor (0 before the first step).
    pub fn matrix_sizes(&self) -> (usize, usize) {
        self.system.as_ref().map(|s| (s.nnz(), s.factor_nnz())).unwrap_or((0, 0))
    }

    /// The block pattern: `(i, j)` pairs of the matrix (for fill statistics; empty while the
    /// state has none: before the first step of a fresh start).
    pub fn pattern(&self) -> &[(usize, usize)] {
        self.st.pairs.pattern().map_or(&[], |p| &p.pairs)
    }

    /// Number of particles.
    pub fn n(&self) -> usize {
        self.st.positions.len()
    }
}

impl Evaluator for Simulation {
    /// A step's evaluation ([`Simulation::evaluate_with`], the held factorization reused where
    /// the parameters ask for it).
    fn evaluate(&mut self, r: &Request) -> Result<Eval, SimError> {
        self.evaluate_with(r, true)
    }

    /// Keeps a finished evaluation's per-pair allocation for the next evaluations.
    fn recycle(&mut self, e: Eval) {
        if self.spare_pairs.len() < SPARE_PAIR_BUFFERS {
            self.spare_pairs.push(e.pairs);
        }
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn radii(&self) -> &[f64] {
        &self.st.radii
    }

    fn protocol(&self) -> &Protocol {
        &self.protocol
    }
}
