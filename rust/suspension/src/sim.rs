//! The stress-controlled simulation: one velocity evaluation (assembly, factorization, solves,
//! stresses, γ̇ from the imposed stress), Euler / predictor–corrector steps with adaptive dt,
//! stiffness adaptation, shear-jamming detection, observables and snapshots (spec §2, §3, §6).
//!
//! Stress convention of every reported tensor: tensile positive (σ = 2η0E + stresslets −
//! virial/area), so that `σ_xy` equals the imposed stress, `P = −(σ_xx + σ_yy)/2 > 0`,
//! `μ = σ_xy/P`, `N1 = σ_xx − σ_yy`. Units σ0: a per-area sum in F0/a is multiplied by 6π
//! (spec §0); the solvent contributes `σ_xy = γ̇`. The virial of a pair force `f` of i on j is
//! `r_ij ⊗ f` (docs/conventions.md); it enters σ with a minus sign (repulsion → P > 0).

use crate::contact::{self, state, Springs};
use crate::error::SimError;
use crate::pair::{self, PairBlocks};
use crate::params::{Integrator, Params, Stiffness};
use crate::repulsion;
use crate::resistance::{PairResistance, Singular};
use crate::solver::BlockSystem;
use forcespace_cell::{Cell, CellList, Vec2};
use std::collections::HashMap;

const SIX_PI: f64 = 6.0 * std::f64::consts::PI;

/// A 2D symmetric tensor `[xx, xy, yy]`.
pub type Sym2 = [f64; 3];

fn add3(a: &mut Sym2, b: &Sym2, s: f64) {
    for k in 0..3 {
        a[k] += s * b[k];
    }
}

/// The full state needed to continue a run (also the checkpoint).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Box (a).
    pub lx: f64,
    /// Box (a).
    pub ly: f64,
    /// Accumulated strain γ.
    pub strain: f64,
    /// Time (6πη0a²/F0).
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Positions in `[0, Lx) × [0, Ly)`.
    pub positions: Vec<Vec2>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Current normal stiffness.
    pub kn: f64,
    /// Contacts with their tangential stretch: `(i, j, ξ)`, `i < j`.
    pub contacts: Vec<(usize, usize, Vec2)>,
}

/// One pair of the matrix pattern.
#[derive(Debug, Clone, Copy)]
struct PatternPair {
    i: usize,
    j: usize,
}

/// Per-pair geometry and forces of one evaluation (active pairs only carry data).
#[derive(Debug, Clone, Copy, Default)]
struct PairEval {
    active: bool,
    d: Vec2,
    n: Vec2,
    h: f64,
    res: PairResistance,
    /// The pair's blocks of R_FU (assembled once, reused by the residual check and snapshots).
    blocks: PairBlocks,
    /// Strain stresslet at γ̇ = 1 (F0·a).
    se: Sym2,
    /// Spring normal force magnitude and tangential force on i (contacts).
    fn_spring: f64,
    ft_spring: Vec2,
    f_rep: f64,
    state: i8,
    /// Stretch after Coulomb (contacts).
    xi: Vec2,
    /// Slip velocity of j relative to i (contacts).
    slip: Vec2,
}

/// Everything one velocity evaluation produces.
#[derive(Debug, Clone)]
pub struct Eval {
    /// Shear rate from the stress condition.
    pub gdot: f64,
    /// Non-affine velocities `(Ux − γ̇y, Uy, ω + γ̇/2)`.
    pub v: Vec<[f64; 3]>,
    /// Stress per unit γ̇ of the rate-proportional part (solvent included), σ0.
    pub sigma_rate: Sym2,
    /// Contact (spring virial + stresslet it induces), σ0.
    pub sigma_contact: Sym2,
    /// Repulsion (virial + induced stresslet), σ0.
    pub sigma_rep: Sym2,
    /// Total stress recomputed from the final velocities (independent check), σ0.
    pub sigma_total: Sym2,
    /// Largest relative residual `|R q − b|/|b|` of the solves.
    pub residual: f64,
    /// Number of contacts, of frictional (tangential force > 0) contacts, of interactions.
    pub n_contacts: usize,
    /// Frictional contacts.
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
    pairs: Vec<PairEval>,
}

/// One row of the time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Strain γ.
    pub strain: f64,
    /// Time.
    pub time: f64,
    /// γ̇ (F0/(6πη0a²)).
    pub gdot: f64,
    /// η_r = σ_xy/γ̇ and its parts (hydro incl. solvent and dashpots, contact, repulsion).
    pub eta: f64,
    /// Hydrodynamic part.
    pub eta_hydro: f64,
    /// Contact part.
    pub eta_contact: f64,
    /// Repulsion part.
    pub eta_rep: f64,
    /// Total stress `[xx, xy, yy]` (σ0).
    pub sigma: Sym2,
    /// Pressure `−(σxx+σyy)/2`.
    pub pressure: f64,
    /// μ = σ_xy/P.
    pub mu: f64,
    /// N1 = σ_xx − σ_yy.
    pub n1: f64,
    /// Contact number Z = 2 contacts/N.
    pub z: f64,
    /// Fraction of contacts that are frictional (tangential force > 0).
    pub frictional_fraction: f64,
    /// Largest overlap (reduced).
    pub max_overlap: f64,
    /// Smallest reduced gap.
    pub min_gap: f64,
    /// Time step taken from here.
    pub dt: f64,
    /// k_n.
    pub kn: f64,
    /// Largest solve residual.
    pub residual: f64,
    /// |σ_xy(recomputed) − σ|/σ.
    pub stress_error: f64,
    /// Largest |F_t|/(μ_f F_n).
    pub coulomb: f64,
}

/// How an `advance` call ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The target strain was reached.
    Reached,
    /// The step budget of the call was used up.
    Steps,
    /// Shear jammed (γ̇ ≈ 0 or negative for `jam_steps` steps).
    Jammed,
}

/// A snapshot: every interacting pair with the force of i on j by kind (F0).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Strain.
    pub strain: f64,
    /// Shear rate.
    pub gdot: f64,
    /// `[Lx, Ly, Δ]`.
    pub cell: [f64; 3],
    /// Positions.
    pub positions: Vec<Vec2>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Total velocities (affine included).
    pub velocities: Vec<Vec2>,
    /// Total angular velocities.
    pub omegas: Vec<f64>,
    /// Pairs `(i, j)`.
    pub pairs: Vec<(usize, usize)>,
    /// Normal contact force (spring + dashpot normal part) of i on j.
    pub contact_normal: Vec<Vec2>,
    /// Tangential contact force (spring + dashpot tangential part) of i on j.
    pub contact_tangential: Vec<Vec2>,
    /// Repulsion of i on j.
    pub repulsion: Vec<Vec2>,
    /// Lubrication force of i on j (pairs not in contact).
    pub lubrication: Vec<Vec2>,
    /// Contact state (0..3).
    pub contact_state: Vec<i8>,
    /// One-body drag force on each particle, `−a_i (U_i − U∞)` (for balance checks).
    pub drag: Vec<Vec2>,
}

/// A running simulation.
pub struct Simulation {
    params: Params,
    st: State,
    pattern: Vec<PatternPair>,
    /// Stretch of contacts by pattern pair.
    stretch: Vec<Option<Vec2>>,
    system: Option<BlockSystem>,
    /// Largest non-affine displacement since the pattern was built, and strain since then.
    disp: Vec<Vec2>,
    strain_at_build: f64,
    pattern_range: f64,
    /// Largest overlap in the current stiffness window.
    window_overlap: f64,
    jam_count: u64,
    /// Number of symbolic factorizations (pattern rebuilds).
    pub rebuilds: u64,
    /// Wall seconds spent in: pair search + symbolic analysis, assembly (forces, blocks),
    /// numeric factorization, solves (three right-hand sides), and the rest of the evaluation
    /// (residual check, stresses, γ̇).
    pub timings: [f64; 5],
    records: Vec<Record>,
    record_every: f64,
    next_record: f64,
    last: Option<Eval>,
}

/// Per-particle drag block: `a` on translation, `(4/3)a³` on rotation.
fn drag(a: f64) -> [f64; 3] {
    [a, a, 4.0 / 3.0 * a * a * a]
}

impl Simulation {
    /// A simulation from a state (fresh or a checkpoint). Validates parameters and positions.
    pub fn new(params: Params, st: State, record_every: f64) -> Result<Simulation, SimError> {
        params.validate()?;
        let n = st.positions.len();
        if n < 2 {
            return Err(SimError::OutOfRange { name: "n", value: n as f64, allowed: "n >= 2".into() });
        }
        if st.radii.len() != n {
            return Err(SimError::BadLength { name: "radii", got: st.radii.len(), expected: n });
        }
        for (k, p) in st.positions.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(SimError::OutOfRange { name: "positions", value: if p.x.is_finite() { p.y } else { p.x }, allowed: format!("finite (row {k})") });
            }
        }
        for &a in &st.radii {
            crate::error::check_range("radii", a, a > 0.0, "radii > 0")?;
        }
        crate::error::check_range("kn", st.kn, st.kn > 0.0, "kn > 0")?;
        crate::error::check_range("record_every", record_every, record_every > 0.0, "record_every > 0")?;
        let cell = Cell::lees_edwards(st.lx, st.ly, st.strain)?;
        let amax = st.radii.iter().cloned().fold(0.0, f64::max);
        let range = 2.0 * amax * (1.0 + 0.5 * params.h_max) + params.skin;
        if range > cell.max_cutoff() {
            return Err(SimError::OutOfRange {
                name: "n",
                value: n as f64,
                allowed: format!("a box large enough for the interaction range {range:.3} (half width {:.3}): use more particles", cell.max_cutoff()),
            });
        }
        let next_record = st.strain;
        Ok(Simulation {
            params,
            st,
            pattern: Vec::new(),
            stretch: Vec::new(),
            system: None,
            disp: vec![Vec2::zeros(); n],
            strain_at_build: 0.0,
            pattern_range: range,
            window_overlap: 0.0,
            jam_count: 0,
            rebuilds: 0,
            timings: [0.0; 5],
            records: Vec::new(),
            record_every,
            next_record,
            last: None,
        })
    }

    /// Parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The current state (checkpoint).
    pub fn state(&self) -> State {
        let mut st = self.st.clone();
        st.contacts = self
            .pattern
            .iter()
            .zip(&self.stretch)
            .filter_map(|(p, s)| s.map(|xi| (p.i, p.j, xi)))
            .collect();
        st
    }

    /// Time-series rows recorded since the last call.
    pub fn take_records(&mut self) -> Vec<Record> {
        std::mem::take(&mut self.records)
    }

    fn cell(&self, strain: f64) -> Result<Cell, SimError> {
        Ok(Cell::lees_edwards(self.st.lx, self.st.ly, strain)?)
    }

    /// Rebuilds the pattern (pairs within the lubrication range + skin) and its symbolic
    /// factorization, carrying contact stretches over.
    fn rebuild(&mut self) -> Result<(), SimError> {
        let t0 = std::time::Instant::now();
        let cell = self.cell(self.st.strain)?;
        let list = CellList::new(&cell, self.pattern_range, &self.st.positions)?;
        let mut old: HashMap<(usize, usize), Vec2> = HashMap::new();
        for (p, s) in self.pattern.iter().zip(&self.stretch) {
            if let Some(xi) = s {
                old.insert((p.i, p.j), *xi);
            }
        }
        for &(i, j, xi) in &self.st.contacts {
            old.entry((i, j)).or_insert(xi);
        }
        self.st.contacts.clear();
        let r = &self.st.radii;
        let hm = 0.5 * self.params.h_max;
        let skin = self.params.skin;
        self.pattern = list
            .pairs()
            .into_iter()
            .filter(|p| p.r < (r[p.i] + r[p.j]) * (1.0 + hm) + skin)
            .map(|p| PatternPair { i: p.i.min(p.j), j: p.i.max(p.j) })
            .collect();
        self.stretch = self.pattern.iter().map(|p| old.get(&(p.i, p.j)).copied()).collect();
        let pairs: Vec<(usize, usize)> = self.pattern.iter().map(|p| (p.i, p.j)).collect();
        let sys = BlockSystem::new(self.st.positions.len(), &pairs, 3).map_err(|detail| SimError::Factorization {
            step: self.st.step,
            strain: self.st.strain,
            i: 0,
            j: 0,
            gap: f64::NAN,
            detail,
        })?;
        self.system = Some(sys);
        self.disp.iter_mut().for_each(|d| *d = Vec2::zeros());
        self.strain_at_build = self.st.strain;
        self.rebuilds += 1;
        self.timings[0] += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn needs_rebuild(&self) -> bool {
        if self.system.is_none() {
            return true;
        }
        let dmax = self.disp.iter().map(|d| d.norm()).fold(0.0, f64::max);
        let shear = (self.st.strain - self.strain_at_build).abs() * self.pattern_range;
        2.0 * dmax + shear >= self.params.skin
    }

    fn springs(&self) -> Springs {
        Springs { kn: self.st.kn, kt: self.params.kt_ratio * self.st.kn, mu: self.params.mu_f }
    }

    /// One velocity evaluation at positions `x`, strain `strain`, stretches `stretch`.
    fn evaluate(&mut self, x: &[Vec2], strain: f64, stretch: &[Option<Vec2>]) -> Result<Eval, SimError> {
        let t0 = std::time::Instant::now();
        let cell = self.cell(strain)?;
        let n = x.len();
        let p = &self.params;
        let springs = self.springs();
        let radii = &self.st.radii;
        let mut pairs = vec![PairEval::default(); self.pattern.len()];
        let sys = self.system.as_mut().expect("pattern built");
        sys.clear();
        let dim = 3 * n;
        let mut rhs = vec![0.0; 3 * dim];
        for (k, &a) in radii.iter().enumerate() {
            let dg = drag(a);
            sys.add_diag(k, &[[dg[0], 0.0, 0.0], [0.0, dg[1], 0.0], [0.0, 0.0, dg[2]]]);
        }
        let mut worst = (0usize, 0usize, f64::INFINITY);
        for (k, pp) in self.pattern.iter().enumerate() {
            let (i, j) = (pp.i, pp.j);
            let (d, _) = cell.minimum_image(x[j] - x[i]);
            let r = d.norm();
            let (ai, aj) = (radii[i], radii[j]);
            let rho = ai + aj;
            let h = 2.0 * r / rho - 2.0;
            if h > p.h_max {
                continue;
            }
            if h < worst.2 {
                worst = (i, j, h);
            }
            let nv = d / r;
            let res = PairResistance::new(ai, aj, Singular::at(h, p.delta));
            let b = PairBlocks::new(&res, nv);
            sys.add_diag(i, &b.kii);
            sys.add_diag(j, &b.kjj);
            sys.add_pair(k, &b.kij);
            let (fe_i, fe_j) = pair::strain_forces(&res, nv);
            for c in 0..3 {
                rhs[3 * i + c] += fe_i[c];
                rhs[3 * j + c] += fe_j[c];
            }
            let se = pair::strain_stresslet(&res, nv);
            let mut pe = PairEval { active: true, d, n: nv, h, res, blocks: b, se, ..Default::default() };
            if h <= 0.0 {
                let xi0 = contact::project(stretch[k].unwrap_or_else(Vec2::zeros), nv);
                let (cf, xi, stt) = contact::forces(&springs, rho, h, xi0);
                pe.fn_spring = cf.fn_mag;
                pe.ft_spring = cf.ft;
                pe.xi = xi;
                pe.state = stt;
                let t = Vec2::new(-nv.y, nv.x);
                let fi = -cf.fn_mag * nv + cf.ft;
                let tq = cf.ft.dot(&t);
                rhs[dim + 3 * i] += fi.x;
                rhs[dim + 3 * i + 1] += fi.y;
                rhs[dim + 3 * i + 2] += ai * tq;
                rhs[dim + 3 * j] -= fi.x;
                rhs[dim + 3 * j + 1] -= fi.y;
                rhs[dim + 3 * j + 2] += aj * tq;
            }
            if p.repulsion {
                let fr = repulsion::magnitude(ai, aj, r - rho, p.lambda);
                pe.f_rep = fr;
                rhs[2 * dim + 3 * i] -= fr * nv.x;
                rhs[2 * dim + 3 * i + 1] -= fr * nv.y;
                rhs[2 * dim + 3 * j] += fr * nv.x;
                rhs[2 * dim + 3 * j + 1] += fr * nv.y;
            }
            pairs[k] = pe;
        }
        let b_all = rhs.clone();
        let t1 = std::time::Instant::now();
        sys.factor().map_err(|detail| SimError::Factorization {
            step: self.st.step,
            strain,
            i: worst.0,
            j: worst.1,
            gap: worst.2,
            detail,
        })?;
        let t1s = std::time::Instant::now();
        sys.solve(&mut rhs, 3);
        let t2 = std::time::Instant::now();
        if rhs.iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite { what: "velocity", step: self.st.step, strain });
        }
        // Residuals of the three solves, by the pair blocks (independent of the factor), all
        // three columns in one pass over the pairs.
        let mut res_vec = vec![0.0; 3 * dim];
        for (k, &a) in radii.iter().enumerate() {
            let dg = drag(a);
            for col in 0..3 {
                for c in 0..3 {
                    res_vec[col * dim + 3 * k + c] = dg[c] * rhs[col * dim + 3 * k + c];
                }
            }
        }
        for (k, pp) in self.pattern.iter().enumerate() {
            let pe = &pairs[k];
            if !pe.active {
                continue;
            }
            let (oi, oj) = (3 * pp.i, 3 * pp.j);
            for col in 0..3 {
                let o = col * dim;
                let qi = [rhs[o + oi], rhs[o + oi + 1], rhs[o + oi + 2]];
                let qj = [rhs[o + oj], rhs[o + oj + 1], rhs[o + oj + 2]];
                let (fi, fj) = pe.blocks.apply(qi, qj);
                for c in 0..3 {
                    res_vec[o + oi + c] += fi[c];
                    res_vec[o + oj + c] += fj[c];
                }
            }
        }
        let mut residual: f64 = 0.0;
        for col in 0..3 {
            let bn: f64 = b_all[col * dim..(col + 1) * dim].iter().map(|v| v * v).sum::<f64>().sqrt();
            if bn > 0.0 {
                let rn: f64 = (0..dim).map(|k| (res_vec[col * dim + k] - b_all[col * dim + k]).powi(2)).sum::<f64>().sqrt();
                residual = residual.max(rn / bn);
            }
        }
        // Stresses of each part.
        let area = self.st.lx * self.st.ly;
        let scale = SIX_PI / area;
        let q = |col: usize, k: usize| [rhs[col * dim + 3 * k], rhs[col * dim + 3 * k + 1], rhs[col * dim + 3 * k + 2]];
        let mut s_rate: Sym2 = [0.0; 3];
        let mut s_c: Sym2 = [0.0; 3];
        let mut s_r: Sym2 = [0.0; 3];
        for (k, pp) in self.pattern.iter().enumerate() {
            let pe = &pairs[k];
            if !pe.active {
                continue;
            }
            add3(&mut s_rate, &pe.se, 1.0);
            add3(&mut s_rate, &pair::velocity_stresslet(&pe.res, pe.n, q(0, pp.i), q(0, pp.j)), 1.0);
            add3(&mut s_c, &pair::velocity_stresslet(&pe.res, pe.n, q(1, pp.i), q(1, pp.j)), 1.0);
            add3(&mut s_r, &pair::velocity_stresslet(&pe.res, pe.n, q(2, pp.i), q(2, pp.j)), 1.0);
            if pe.h <= 0.0 {
                let f = pe.fn_spring * pe.n - pe.ft_spring; // of i on j
                add3(&mut s_c, &virial(pe.d, f), -1.0);
            }
            if pe.f_rep > 0.0 {
                add3(&mut s_r, &virial(pe.d, pe.f_rep * pe.n), -1.0);
            }
        }
        let mut sigma_rate = [0.0, 1.0, 0.0];
        add3(&mut sigma_rate, &s_rate, scale);
        let sigma_contact = s_c.map(|v| v * scale);
        let sigma_rep = s_r.map(|v| v * scale);
        let gdot = (p.stress - sigma_contact[1] - sigma_rep[1]) / sigma_rate[1];
        if !gdot.is_finite() {
            return Err(SimError::NonFinite { what: "shear rate", step: self.st.step, strain });
        }
        let v: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let (a, b, c) = (q(0, k), q(1, k), q(2, k));
                [gdot * a[0] + b[0] + c[0], gdot * a[1] + b[1] + c[1], gdot * a[2] + b[2] + c[2]]
            })
            .collect();
        // Independent recomputation of the total stress from the final velocities.
        let mut s_tot: Sym2 = [0.0; 3];
        let (mut n_contacts, mut n_fric, mut n_int) = (0, 0, 0);
        let (mut max_ov, mut min_gap, mut max_slip, mut max_coul) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
        for (k, pp) in self.pattern.iter().enumerate() {
            let pe = &mut pairs[k];
            if !pe.active {
                continue;
            }
            n_int += 1;
            min_gap = min_gap.min(pe.h);
            add3(&mut s_tot, &pe.se, gdot);
            add3(&mut s_tot, &pair::velocity_stresslet(&pe.res, pe.n, v[pp.i], v[pp.j]), 1.0);
            if pe.h <= 0.0 {
                n_contacts += 1;
                max_ov = max_ov.max(-pe.h);
                if pe.ft_spring.norm() > 0.0 {
                    n_fric += 1;
                }
                if p.mu_f > 0.0 && pe.fn_spring > 0.0 {
                    max_coul = max_coul.max(pe.ft_spring.norm() / (p.mu_f * pe.fn_spring));
                }
                add3(&mut s_tot, &virial(pe.d, pe.fn_spring * pe.n - pe.ft_spring), -1.0);
                // Slip: total relative velocity of j's image and i, rotations total.
                let du = Vec2::new(v[pp.j][0] - v[pp.i][0] + gdot * pe.d.y, v[pp.j][1] - v[pp.i][1]);
                let wi = v[pp.i][2] - 0.5 * gdot;
                let wj = v[pp.j][2] - 0.5 * gdot;
                pe.slip = if p.mu_f > 0.0 {
                    contact::slip_velocity(du, wi, wj, radii[pp.i], radii[pp.j], pe.n)
                } else {
                    Vec2::zeros()
                };
                max_slip = max_slip.max(pe.slip.norm());
            }
            if pe.f_rep > 0.0 {
                add3(&mut s_tot, &virial(pe.d, pe.f_rep * pe.n), -1.0);
            }
        }
        let mut sigma_total = [0.0, gdot, 0.0];
        add3(&mut sigma_total, &s_tot, scale);
        let t3 = std::time::Instant::now();
        self.timings[1] += (t1 - t0).as_secs_f64();
        self.timings[2] += (t1s - t1).as_secs_f64();
        self.timings[3] += (t2 - t1s).as_secs_f64();
        self.timings[4] += (t3 - t2).as_secs_f64();
        Ok(Eval {
            gdot,
            v,
            sigma_rate,
            sigma_contact,
            sigma_rep,
            sigma_total,
            residual,
            n_contacts,
            n_frictional: n_fric,
            n_interactions: n_int,
            max_overlap: max_ov,
            min_gap,
            max_slip,
            max_coulomb: max_coul,
            pairs,
        })
    }

    fn time_step(&self, e: &Eval) -> f64 {
        let p = &self.params;
        let mut vmax = e.max_slip;
        for (k, v) in e.v.iter().enumerate() {
            vmax = vmax.max((v[0] * v[0] + v[1] * v[1]).sqrt()).max(self.st.radii[k] * v[2].abs());
        }
        let mut dt = p.dt_max;
        if vmax > 0.0 {
            dt = dt.min(p.disp_max / vmax);
        }
        if e.gdot.abs() > 0.0 {
            dt = dt.min(p.disp_max / e.gdot.abs());
        }
        dt
    }

    fn record(&mut self, e: &Eval, dt: f64, strain: f64, time: f64) {
        let n = self.st.positions.len() as f64;
        let sxy = e.sigma_total[1];
        let pressure = -(e.sigma_total[0] + e.sigma_total[2]) / 2.0;
        self.records.push(Record {
            strain,
            time,
            gdot: e.gdot,
            eta: self.params.stress / e.gdot,
            eta_hydro: e.sigma_rate[1],
            eta_contact: e.sigma_contact[1] / e.gdot,
            eta_rep: e.sigma_rep[1] / e.gdot,
            sigma: e.sigma_total,
            pressure,
            mu: sxy / pressure,
            n1: e.sigma_total[0] - e.sigma_total[2],
            z: 2.0 * e.n_contacts as f64 / n,
            frictional_fraction: if e.n_contacts > 0 { e.n_frictional as f64 / e.n_contacts as f64 } else { 0.0 },
            max_overlap: e.max_overlap,
            min_gap: e.min_gap,
            dt,
            kn: self.st.kn,
            residual: e.residual,
            stress_error: (sxy - self.params.stress).abs() / self.params.stress,
            coulomb: e.max_coulomb,
        });
    }

    /// Moves `x` by `(V + γ̇ y x̂) dt` (no wrapping) and returns the moved copy.
    fn displaced(x: &[Vec2], v: &[[f64; 3]], gdot: f64, dt: f64) -> Vec<Vec2> {
        x.iter().zip(v).map(|(p, q)| Vec2::new(p.x + (q[0] + gdot * p.y) * dt, p.y + q[1] * dt)).collect()
    }

    /// One step; returns the evaluation at the start of the step and the dt taken.
    pub fn step(&mut self) -> Result<(Eval, f64), SimError> {
        if self.needs_rebuild() {
            self.rebuild()?;
        }
        let x0 = self.st.positions.clone();
        let stretch0 = self.stretch.clone();
        let e0 = self.evaluate(&x0, self.st.strain, &stretch0)?;
        let dt = self.time_step(&e0);
        let mu_f = self.params.mu_f;
        let new_stretch = |e: &Eval, scale_dt: f64| -> Vec<Option<Vec2>> {
            e.pairs
                .iter()
                .map(|b| {
                    if b.active && b.h <= 0.0 && mu_f > 0.0 {
                        Some(b.xi + b.slip * scale_dt)
                    } else if b.active && b.h <= 0.0 {
                        Some(Vec2::zeros())
                    } else {
                        None
                    }
                })
                .collect()
        };
        let (x1, strain1, stretch1, vbar) = match self.params.integrator {
            Integrator::Euler => {
                let x1 = Self::displaced(&x0, &e0.v, e0.gdot, dt);
                let s1 = new_stretch(&e0, dt);
                let vb: Vec<Vec2> = e0.v.iter().map(|q| Vec2::new(q[0], q[1])).collect();
                (x1, self.st.strain + e0.gdot * dt, s1, vb)
            }
            Integrator::PredictorCorrector => {
                let xp = Self::displaced(&x0, &e0.v, e0.gdot, dt);
                let sp = new_stretch(&e0, dt);
                let ep = self.evaluate(&xp, self.st.strain + e0.gdot * dt, &sp)?;
                // x1 = x0 + ½(U0(x0) + Up(xp)) dt, with the affine parts at their own positions.
                let x1: Vec<Vec2> = x0
                    .iter()
                    .zip(&xp)
                    .zip(e0.v.iter().zip(&ep.v))
                    .map(|((a, b), (q0, qp))| {
                        let ux = 0.5 * ((q0[0] + e0.gdot * a.y) + (qp[0] + ep.gdot * b.y));
                        let uy = 0.5 * (q0[1] + qp[1]);
                        Vec2::new(a.x + ux * dt, a.y + uy * dt)
                    })
                    .collect();
                // Stretch: ξ_c + ½(v_s + v_s^p) dt for pairs in contact at the start or after.
                let s1: Vec<Option<Vec2>> = e0
                    .pairs
                    .iter()
                    .zip(&ep.pairs)
                    .map(|(a, b)| {
                        let c0 = a.active && a.h <= 0.0;
                        let cp = b.active && b.h <= 0.0;
                        if mu_f == 0.0 {
                            return if c0 || cp { Some(Vec2::zeros()) } else { None };
                        }
                        match (c0, cp) {
                            (false, false) => None,
                            _ => Some(if c0 { a.xi } else { Vec2::zeros() } + 0.5 * (a.slip + b.slip) * dt),
                        }
                    })
                    .collect();
                let vb: Vec<Vec2> = e0.v.iter().zip(&ep.v).map(|(a, b)| 0.5 * Vec2::new(a[0] + b[0], a[1] + b[1])).collect();
                (x1, self.st.strain + 0.5 * (e0.gdot + ep.gdot) * dt, s1, vb)
            }
        };
        let cell1 = self.cell(strain1)?;
        for (k, p) in x1.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(SimError::NonFinite { what: "position", step: self.st.step, strain: self.st.strain });
            }
            self.st.positions[k] = cell1.wrap_box(*p).0;
            self.disp[k] += vbar[k] * dt;
        }
        self.stretch = stretch1;
        self.st.strain = strain1;
        self.st.time += dt;
        self.st.step += 1;
        self.adapt_stiffness(&e0);
        Ok((e0, dt))
    }

    fn adapt_stiffness(&mut self, e: &Eval) {
        if let Stiffness::Auto { max_overlap, window, .. } = self.params.stiffness {
            self.window_overlap = self.window_overlap.max(e.max_overlap);
            if self.st.step % window == 0 {
                if self.window_overlap > 0.9 * max_overlap {
                    let f = (self.window_overlap / (0.6 * max_overlap)).clamp(1.25, 4.0);
                    self.st.kn *= f;
                }
                self.window_overlap = 0.0;
            }
        }
    }

    /// Steps until the strain reaches `target` (first step at or past it), at most `max_steps`
    /// steps, or shear jamming. Records a time-series row at every multiple of `record_every`.
    pub fn advance(&mut self, target: f64, max_steps: u64) -> Result<Outcome, SimError> {
        for _ in 0..max_steps {
            if self.st.strain >= target {
                return Ok(Outcome::Reached);
            }
            let (s0, t0) = (self.st.strain, self.st.time);
            let (e, dt) = self.step()?;
            if s0 >= self.next_record - 1e-12 {
                self.record(&e, dt, s0, t0);
                if self.next_record <= s0 + 1e-12 {
                    let k = ((s0 + 1e-12 - self.next_record) / self.record_every).floor() + 1.0;
                    self.next_record += k * self.record_every;
                }
            }
            let jam = e.gdot <= self.params.stress / self.params.jam_eta;
            self.jam_count = if jam { self.jam_count + 1 } else { 0 };
            self.last = Some(e);
            if self.jam_count >= self.params.jam_steps {
                return Ok(Outcome::Jammed);
            }
        }
        Ok(if self.st.strain >= target { Outcome::Reached } else { Outcome::Steps })
    }

    /// The evaluation at the current state (no step), e.g. for diagnostics.
    pub fn evaluate_now(&mut self) -> Result<Eval, SimError> {
        if self.needs_rebuild() {
            self.rebuild()?;
        }
        let x = self.st.positions.clone();
        let s = self.stretch.clone();
        self.evaluate(&x, self.st.strain, &s)
    }

    /// A snapshot of the current state: every interacting pair (h ≤ h_max) with the force of i
    /// on j by kind, contact states, velocities.
    pub fn snapshot(&mut self) -> Result<Snapshot, SimError> {
        let e = self.evaluate_now()?;
        let cell = self.cell(self.st.strain)?;
        let mut out = Snapshot {
            strain: self.st.strain,
            gdot: e.gdot,
            cell: [self.st.lx, self.st.ly, cell.b().x],
            positions: self.st.positions.clone(),
            radii: self.st.radii.clone(),
            velocities: self.st.positions.iter().zip(&e.v).map(|(p, q)| Vec2::new(q[0] + e.gdot * p.y, q[1])).collect(),
            omegas: e.v.iter().map(|q| q[2] - 0.5 * e.gdot).collect(),
            pairs: Vec::new(),
            contact_normal: Vec::new(),
            contact_tangential: Vec::new(),
            repulsion: Vec::new(),
            lubrication: Vec::new(),
            contact_state: Vec::new(),
            drag: self.st.radii.iter().zip(&e.v).map(|(a, q)| -*a * Vec2::new(q[0], q[1])).collect(),
        };
        for (k, pp) in self.pattern.iter().enumerate() {
            let pe = &e.pairs[k];
            if !pe.active {
                continue;
            }
            let (_, kj) = pe.blocks.apply(e.v[pp.i], e.v[pp.j]);
            let (_, fe_j) = pair::strain_forces(&pe.res, pe.n);
            let hydro_j = Vec2::new(e.gdot * fe_j[0] - kj[0], e.gdot * fe_j[1] - kj[1]);
            out.pairs.push((pp.i, pp.j));
            out.repulsion.push(pe.f_rep * pe.n);
            if pe.h <= 0.0 {
                let hn = hydro_j.dot(&pe.n) * pe.n;
                out.contact_normal.push(pe.fn_spring * pe.n + hn);
                out.contact_tangential.push(-pe.ft_spring + (hydro_j - hn));
                out.lubrication.push(Vec2::zeros());
                out.contact_state.push(pe.state);
            } else {
                out.contact_normal.push(Vec2::zeros());
                out.contact_tangential.push(Vec2::zeros());
                out.lubrication.push(hydro_j);
                out.contact_state.push(state::NONE);
            }
        }
        Ok(out)
    }

    /// The last evaluation made by `advance`.
    pub fn last_eval(&self) -> Option<&Eval> {
        self.last.as_ref()
    }

    /// Stored entries of the matrix and of its Cholesky factor (0 before the first step).
    pub fn matrix_sizes(&self) -> (usize, usize) {
        self.system.as_ref().map(|s| (s.nnz(), s.factor_nnz())).unwrap_or((0, 0))
    }

    /// Number of particles.
    pub fn n(&self) -> usize {
        self.st.positions.len()
    }
}

/// Virial `r ⊗ f` symmetrized, `[xx, xy, yy]`.
fn virial(r: Vec2, f: Vec2) -> Sym2 {
    [r.x * f.x, 0.5 * (r.x * f.y + r.y * f.x), r.y * f.y]
}
