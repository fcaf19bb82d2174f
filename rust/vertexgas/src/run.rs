//! The Monte Carlo run: sweeps of single-vertex moves, a box move every `box_every` sweeps (NPT)
//! or none (NVT at fixed μ), an incrementally updated energy, and the observables of a run.

use crate::error::{Result, VertexGasError, check_open, check_positive};
use crate::geometry::ForceBox;
use crate::moves::{Resize, Translate, metropolis};
use crate::potential::Potential;
use crate::rng::{Purpose, stream};
use crate::state::{State, check_images, check_range, total_energy};
use crate::sweep::{SweepMode, sweep};
use forcespace_cell::Vec2;
use rand::RngExt;

/// Parameters of a run (units: heights in mean edge forces, energies in k_B T).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// σ = Γyy = −Γxx (supplement: 15).
    pub sigma: f64,
    /// f_p* of Eq. 24 (a pressure: energy per vertex per area), by default 1/A_obs.
    pub pressure: f64,
    /// Coupling λ ∈ [0, 1]: the Boltzmann weight is `e^{−λ U}` (1 for the physical gas).
    pub lambda: f64,
    /// Standard deviation of each component of a vertex displacement (supplement: 0.01).
    pub step: f64,
    /// Half-width of the box move in μ.
    pub box_step: f64,
    /// A box move after every `box_every`-th sweep (supplement: 10); 0 = fixed box (NVT).
    pub box_every: u64,
    /// Sequential or checkerboard sweeps.
    pub mode: SweepMode,
    /// Seed of all random streams.
    pub seed: u64,
    /// Sum every periodic image within the range where the range exceeds half the smallest
    /// width of the box (the supplement's literal box: σ = 15, h_CO = 10 at μ > 0.5), instead of
    /// refusing such a box (and walling box moves at it). Where the range fits, the run is the
    /// same bit for bit either way. Default `false`.
    pub images: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            sigma: 15.0,
            pressure: 1.0 / crate::geometry::area(0.3, 15.0),
            lambda: 1.0,
            step: 0.01,
            box_step: 0.005,
            box_every: 10,
            mode: SweepMode::Checkerboard,
            seed: 0,
            images: false,
        }
    }
}

impl Settings {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        check_positive("sigma", self.sigma)?;
        check_positive("pressure", self.pressure)?;
        if !(self.lambda >= 0.0 && self.lambda <= 1.0) {
            return Err(VertexGasError::OutOfRange {
                name: "lambda",
                value: self.lambda,
                allowed: "0 <= lambda <= 1".into(),
            });
        }
        check_positive("step", self.step)?;
        check_open("box_step", self.box_step, 0.0, 0.5 + 1e-12)?;
        Ok(())
    }
}

/// Observables of a run, one entry per sample (every `sample_every` sweeps).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Sweep index (since the start of the simulation) of each sample.
    pub sweep: Vec<u64>,
    /// Pair energy U (k_B T).
    pub energy: Vec<f64>,
    /// μ of the box.
    pub mu: Vec<f64>,
    /// Area A(μ).
    pub area: Vec<f64>,
    /// Vertex trials made / accepted over the whole run.
    pub translate_attempted: u64,
    /// See `translate_attempted`.
    pub translate_accepted: u64,
    /// Pair evaluations of V in the vertex trials (two per neighbour within reach).
    pub pairs: u64,
    /// Box trials made / accepted over the whole run.
    pub box_attempted: u64,
    /// See `box_attempted`.
    pub box_accepted: u64,
    /// Whether the run stopped early (the progress callback asked for it).
    pub interrupted: bool,
}

/// A Monte Carlo simulation of the vertex gas.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The configuration.
    pub state: State,
    potential: Potential,
    settings: Settings,
    translate: Translate,
    resize: Resize,
    energy: f64,
    sweeps_done: u64,
}

impl Simulation {
    /// A simulation from scaled coordinates `s` in the box Γ(μ).
    pub fn new(potential: Potential, settings: Settings, mu: f64, s: &[Vec2]) -> Result<Simulation> {
        settings.validate()?;
        let bx = ForceBox::new(mu, settings.sigma)?;
        if settings.images {
            check_images(&bx, &potential)?
        } else {
            check_range(&bx, &potential)?
        }
        let state = State::from_scaled(bx, s)?;
        let energy = total_energy(&state.bx, &potential, &state.t);
        let translate = Translate::new(settings.step);
        let mut resize = Resize::new(settings.box_step);
        resize.images = settings.images;
        Ok(Simulation { state, potential, settings, translate, resize, energy, sweeps_done: 0 })
    }

    /// A simulation of `nv` vertices placed uniformly at random (seeded by `settings.seed`).
    pub fn uniform(potential: Potential, settings: Settings, mu: f64, nv: usize) -> Result<Simulation> {
        let s = uniform_scaled(nv, settings.seed, 0);
        Simulation::new(potential, settings, mu, &s)
    }

    /// The incrementally updated pair energy U.
    pub fn energy(&self) -> f64 {
        self.energy
    }
    /// U recomputed from scratch.
    pub fn full_energy(&self) -> f64 {
        total_energy(&self.state.bx, &self.potential, &self.state.t)
    }
    /// The current displacement step.
    pub fn step(&self) -> f64 {
        self.translate.step
    }
    /// The current box step.
    pub fn box_step(&self) -> f64 {
        self.resize.step
    }
    /// Sweeps done so far.
    pub fn sweeps_done(&self) -> u64 {
        self.sweeps_done
    }
    /// The potential.
    pub fn potential(&self) -> &Potential {
        &self.potential
    }
    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Runs `n_sweeps` sweeps, sampling the observables after every sweep whose count since the
    /// start of the simulation is a multiple of `sample_every` (so chunked runs sample the same
    /// sweeps as one long run). With `tune`,
    /// the vertex step and the box step adapt to their target acceptances after every sweep and
    /// every ten box moves (use for equilibration only: adapting breaks detailed balance); the
    /// vertex step stays ≤ range/6 (the neighbour search grows with the step).
    /// `progress(sweeps_done_in_this_call)` is called every `chunk` sweeps; returning `false`
    /// stops the run cleanly (the trace so far is returned, `interrupted` set).
    pub fn run(
        &mut self,
        n_sweeps: u64,
        sample_every: u64,
        tune: bool,
        chunk: u64,
        progress: &mut dyn FnMut(u64) -> bool,
    ) -> Trace {
        let mut tr = Trace::default();
        let sample_every = sample_every.max(1);
        let chunk = chunk.max(1);
        let (mut box_tries, mut box_acc) = (0u64, 0u64);
        for k in 0..n_sweeps {
            let idx = self.sweeps_done;
            let st = sweep(
                &mut self.state,
                &self.potential,
                &self.translate,
                self.settings.mode,
                self.settings.lambda,
                self.settings.seed,
                idx,
            );
            self.energy += st.delta_energy;
            tr.translate_attempted += st.attempted;
            tr.translate_accepted += st.accepted;
            tr.pairs += st.pairs;
            if tune && st.attempted > 0 {
                let range = self.potential.range();
                let max_step = if range > 0.0 { range / 6.0 } else { 0.5 * self.state.bx.max_range() };
                self.translate.tune(st.accepted as f64 / st.attempted as f64, max_step);
            }
            self.sweeps_done += 1;
            if self.settings.box_every > 0 && self.sweeps_done % self.settings.box_every == 0 {
                let acc = self.box_move(idx);
                tr.box_attempted += 1;
                tr.box_accepted += acc as u64;
                box_tries += 1;
                box_acc += acc as u64;
                if tune && box_tries == 10 {
                    self.resize.tune(box_acc as f64 / 10.0);
                    box_tries = 0;
                    box_acc = 0;
                }
            }
            if self.sweeps_done % sample_every == 0 {
                tr.sweep.push(self.sweeps_done);
                tr.energy.push(self.energy);
                tr.mu.push(self.state.bx.mu());
                tr.area.push(self.state.bx.area());
            }
            if (k + 1) % chunk == 0 && !progress(k + 1) {
                tr.interrupted = true;
                break;
            }
        }
        tr
    }

    /// One box move (propose / cost / apply or restore); returns whether it was accepted.
    pub fn box_move(&mut self, index: u64) -> bool {
        let mut rng = stream(self.settings.seed, index, Purpose::Box, 0);
        if !self.resize.propose(&self.state, &self.potential, &mut rng) {
            return false;
        }
        let c = self.resize.cost(&self.state, self.energy, self.settings.lambda, self.settings.pressure);
        if metropolis(c, &mut rng) {
            self.energy = self.resize.apply(&mut self.state);
            true
        } else {
            self.resize.restore();
            false
        }
    }
}

/// `nv` scaled positions uniform in `[0, 1)²` from the stream `(seed, index)`.
pub fn uniform_scaled(nv: usize, seed: u64, index: u64) -> Vec<Vec2> {
    let mut rng = stream(seed, index, Purpose::Chain, 0);
    (0..nv).map(|_| Vec2::new(rng.random::<f64>(), rng.random::<f64>())).collect()
}
