//! The λ-staged estimator of ε(μ, N_v): chains at couplings `0 = λ_0 < λ_1 < … < λ_K = 1` in the
//! fixed box Γ(μ) (weight `e^{−λ U}` over the unit square of scaled coordinates, so that
//! `ε(λ) = −ln ∫ ds e^{−λ U}`, `ε(0) = 0`, `ε(1) = ε`), joined stage by stage:
//! * BAR (Bennett's acceptance ratio, the default): `Δε_k` between neighbouring stages from the
//!   energies sampled at both, minimum-variance and exact for any overlap;
//! * TI: `ε = ∫_0^1 ⟨U⟩_λ dλ` by the trapezoid rule over the λ grid (biased by the grid; invalid
//!   when ⟨U⟩_0 diverges, as with a hard core).
//!
//! Stage 0 samples uniform configurations exactly; the others run NVT Metropolis chains.
//! Errors: block bootstrap over the samples of every stage at once.

use super::stats::{block_bootstrap_groups, log_mean_exp};
use super::uniform::uniform_energies;
use crate::error::{Result, VertexGasError};
use crate::potential::Potential;
use crate::run::{Settings, Simulation};
use crate::sweep::SweepMode;
use rayon::prelude::*;

/// Parameters of the staged sampling.
#[derive(Debug, Clone, PartialEq)]
pub struct StageSettings {
    /// The couplings, increasing from 0 to 1.
    pub lambdas: Vec<f64>,
    /// Equilibration sweeps per chain (step tuned during these).
    pub n_equil: u64,
    /// Samples per stage.
    pub n_samples: usize,
    /// Sweeps between samples.
    pub thin: u64,
    /// Initial displacement step (tuned during equilibration).
    pub step: f64,
    /// Sweep mode of the chains.
    pub mode: SweepMode,
    /// Seed.
    pub seed: u64,
}

impl StageSettings {
    /// Checks the λ grid and the counts.
    pub fn validate(&self) -> Result<()> {
        let l = &self.lambdas;
        if l.len() < 2 || l[0] != 0.0 || *l.last().unwrap() != 1.0 || l.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(VertexGasError::Shape {
                name: "lambdas",
                detail: format!("need a strictly increasing grid from 0 to 1 with at least 2 values, got {l:?}"),
            });
        }
        if self.n_samples < 2 {
            return Err(VertexGasError::CountOutOfRange {
                name: "n_samples",
                value: self.n_samples,
                allowed: "n_samples >= 2".into(),
            });
        }
        if self.thin < 1 {
            return Err(VertexGasError::CountOutOfRange {
                name: "thin",
                value: self.thin as usize,
                allowed: "thin >= 1".into(),
            });
        }
        Ok(())
    }
}

/// Energies U sampled at each λ (one vector per stage, in λ order), stages run in parallel.
pub fn sample_stages(pot: &Potential, mu: f64, sigma: f64, nv: usize, st: &StageSettings) -> Result<Vec<Vec<f64>>> {
    st.validate()?;
    (0..st.lambdas.len())
        .into_par_iter()
        .map(|k| {
            let lam = st.lambdas[k];
            let seed = st.seed.wrapping_add(0x1000_0000 * k as u64);
            if lam == 0.0 {
                return uniform_energies(pot, mu, sigma, nv, st.n_samples, seed, 1 << 30, &mut |_| true);
            }
            let settings = Settings {
                sigma,
                lambda: lam,
                step: st.step,
                box_every: 0,
                mode: st.mode,
                seed,
                ..Settings::default()
            };
            let mut sim = Simulation::uniform(pot.clone(), settings, mu, nv)?;
            sim.run(st.n_equil, st.n_equil.max(1), true, u64::MAX, &mut |_| true);
            let tr = sim.run(st.n_samples as u64 * st.thin, st.thin, false, u64::MAX, &mut |_| true);
            Ok(tr.energy)
        })
        .collect()
}

/// Bennett's acceptance ratio: the free-energy difference `Δ = ε_b − ε_a` from work values
/// `w_f = (λ_b − λ_a) U` sampled at a and `w_r = −(λ_b − λ_a) U` sampled at b. Solves
/// `Σ_f 1/(1 + e^{M + w_f − Δ}) = Σ_r 1/(1 + e^{−M + w_r + Δ})`, `M = ln(n_f/n_r)` (the left side
/// minus the right increases with Δ) by Newton steps safeguarded by bisection, to 1e-10.
pub fn bar(w_f: &[f64], w_r: &[f64]) -> f64 {
    let m = (w_f.len() as f64 / w_r.len() as f64).ln();
    // g(Δ) and g'(Δ).
    let g = |d: f64| -> (f64, f64) {
        let (mut v, mut dv) = (0.0, 0.0);
        for w in w_f {
            let p = 1.0 / (1.0 + (m + w - d).exp());
            v += p;
            dv += p * (1.0 - p);
        }
        for w in w_r {
            let q = 1.0 / (1.0 + (-m + w + d).exp());
            v -= q;
            dv += q * (1.0 - q);
        }
        (v, dv)
    };
    let neg_f: Vec<f64> = w_f.iter().map(|w| -w).collect();
    let neg_r: Vec<f64> = w_r.iter().map(|w| -w).collect();
    let fwd = -log_mean_exp(&neg_f);
    let rev = log_mean_exp(&neg_r);
    let (mut lo, mut hi) = (fwd.min(rev) - 1.0, fwd.max(rev) + 1.0);
    let mut k = 0;
    while g(lo).0 > 0.0 && k < 200 {
        lo -= 10.0 * (1.0 + lo.abs());
        k += 1;
    }
    while g(hi).0 < 0.0 && k < 400 {
        hi += 10.0 * (1.0 + hi.abs());
        k += 1;
    }
    let mut d = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (v, dv) = g(d);
        if v < 0.0 {
            lo = d
        } else {
            hi = d
        }
        let newton = if dv > 0.0 { d - v / dv } else { f64::NAN };
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - d).abs() <= 1e-10 * (1.0 + d.abs()) || hi - lo <= 1e-10 * (1.0 + d.abs()) {
            return next;
        }
        d = next;
    }
    d
}

/// ε by BAR summed over the stages.
pub fn eps_bar(lambdas: &[f64], samples: &[&[f64]]) -> f64 {
    (0..lambdas.len() - 1)
        .map(|k| {
            let dl = lambdas[k + 1] - lambdas[k];
            let wf: Vec<f64> = samples[k].iter().map(|u| dl * u).collect();
            let wr: Vec<f64> = samples[k + 1].iter().map(|u| -dl * u).collect();
            bar(&wf, &wr)
        })
        .sum()
}

/// ε by the trapezoid rule over ⟨U⟩_λ.
pub fn eps_ti(lambdas: &[f64], samples: &[&[f64]]) -> f64 {
    let means: Vec<f64> = samples.iter().map(|s| s.iter().sum::<f64>() / s.len() as f64).collect();
    (0..lambdas.len() - 1).map(|k| 0.5 * (lambdas[k + 1] - lambdas[k]) * (means[k] + means[k + 1])).sum()
}

/// Which way the stages are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Join {
    /// Bennett's acceptance ratio.
    Bar,
    /// Thermodynamic integration (trapezoid).
    Ti,
}

/// ε and its block-bootstrap error from the stage samples.
pub fn eps_staged(
    lambdas: &[f64],
    samples: &[Vec<f64>],
    join: Join,
    block: usize,
    n_boot: usize,
    seed: u64,
) -> (f64, f64) {
    let refs: Vec<&[f64]> = samples.iter().map(|v| v.as_slice()).collect();
    let f = |g: &[&[f64]]| match join {
        Join::Bar => eps_bar(lambdas, g),
        Join::Ti => eps_ti(lambdas, g),
    };
    let e = f(&refs);
    let err = block_bootstrap_groups(&refs, block, n_boot, seed, f);
    (e, err)
}

/// [`sample_stages`] for every μ of `mus`, the μ values in parallel (chain seeds offset by the
/// μ index, so each μ is reproducible on its own).
pub fn sample_stages_grid(
    pot: &Potential,
    mus: &[f64],
    sigma: f64,
    nv: usize,
    st: &StageSettings,
) -> Result<Vec<Vec<Vec<f64>>>> {
    mus.par_iter()
        .enumerate()
        .map(|(k, &mu)| {
            let s = StageSettings { seed: st.seed.wrapping_add(0x9E37_79B9 * k as u64), ..st.clone() };
            sample_stages(pot, mu, sigma, nv, &s)
        })
        .collect()
}
