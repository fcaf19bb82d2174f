//! Random non-overlapping bidisperse packings (spec §6 "Initial configurations").
//!
//! Radii 1 and 1.4 (in `a`) at equal total area of each species: `n_small = round(N·1.96/2.96)`
//! (331 + 169 for N = 500, as LF_DEM). Square box `L = sqrt(Σπa²/φ)`. Algorithm (seeded,
//! deterministic): random positions, then the radii are grown in stages from a dilute φ to the
//! target (inflated by `1 + margin` so that the final configuration keeps a small positive gap),
//! removing overlaps at each stage by iterated pairwise pushes (each overlapping pair is moved
//! apart along its line of centres by a fraction of the overlap; a cell list finds the pairs).
//! Fails with [`SimError::PackingFailed`] if overlaps cannot be removed within the iteration
//! budget (near random close packing, φ ≈ 0.84 for this mixture).

use crate::error::SimError;
use forcespace_cell::{Cell, CellList, Vec2};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// The largest φ the generator accepts (0.84 and 0.845 fail for N = 500 after ~70 s; 0.83 works).
pub const PHI_MAX: f64 = 0.83;
/// The largest number of particles: a simulation holds ~10 KB per particle (its pairs' blocks
/// and the Cholesky factor), so 10⁶ particles need ~10 GB, and a step at that size takes tens of
/// seconds; the bound keeps a mistyped `n` from exhausting memory.
pub const N_MAX: usize = 1_000_000;
/// The radius of the large species.
pub const LARGE_RADIUS: f64 = 1.4;

/// A packing: square box side, positions in `[0, L)²`, radii.
#[derive(Debug, Clone, PartialEq)]
pub struct Packing {
    /// Box side (Lx = Ly), in `a`.
    pub l: f64,
    /// Positions.
    pub positions: Vec<Vec2>,
    /// Radii (1 or 1.4).
    pub radii: Vec<f64>,
}

/// Radii of the bidisperse 1:1-by-area mixture: the small ones first.
pub fn bidisperse_radii(n: usize) -> Vec<f64> {
    let r2 = LARGE_RADIUS * LARGE_RADIUS;
    let n_small = ((n as f64) * r2 / (1.0 + r2)).round() as usize;
    (0..n).map(|k| if k < n_small { 1.0 } else { LARGE_RADIUS }).collect()
}

/// Box side of a square box holding `radii` at area fraction `phi`.
pub fn box_side(radii: &[f64], phi: f64) -> f64 {
    let area: f64 = radii.iter().map(|a| std::f64::consts::PI * a * a).sum();
    (area / phi).sqrt()
}

/// Pushes overlapping pairs apart (radii scaled by `s`) until the largest overlap
/// `s(a_i + a_j) − r` is ≤ `tol` or `max_iter` sweeps; returns the largest overlap left.
fn relax(
    cell: &Cell,
    pos: &mut [Vec2],
    radii: &[f64],
    s: f64,
    tol: f64,
    max_iter: usize,
    go_on: &mut dyn FnMut() -> bool,
) -> Result<f64, SimError> {
    let cutoff = 2.0 * LARGE_RADIUS * s;
    let mut worst = f64::INFINITY;
    for it in 0..max_iter {
        if it % 20 == 19 && !go_on() {
            return Err(SimError::Interrupted { during: "packing" });
        }
        let list = CellList::new(cell, cutoff, pos)?;
        worst = 0.0;
        let mut shift = vec![Vec2::zeros(); pos.len()];
        for p in list.pairs() {
            let ov = s * (radii[p.i] + radii[p.j]) - p.r;
            if ov > 0.0 {
                worst = f64::max(worst, ov);
                let n = if p.r > 0.0 { p.d / p.r } else { Vec2::new(1.0, 0.0) };
                // Push a bit beyond contact so that the iteration converges quickly.
                let dx = 0.4 * (ov + 0.1 * tol) * n;
                shift[p.i] -= dx;
                shift[p.j] += dx;
            }
        }
        if worst <= tol {
            return Ok(worst);
        }
        for (x, d) in pos.iter_mut().zip(&shift) {
            *x = cell.wrap_box(*x + d).0;
        }
    }
    Ok(worst)
}

/// A seeded random packing of `n ≥ 2` particles at area fraction `0 < phi ≤` [`PHI_MAX`], with
/// every surface gap `≥ margin·(a_i + a_j)/2·…` approximately: radii are inflated by
/// `1 + margin` during the construction (`margin ≥ 0`, default used by the simulator 1e-3).
pub fn random_packing(n: usize, phi: f64, seed: u64, margin: f64) -> Result<Packing, SimError> {
    random_packing_observed(n, phi, seed, margin, &mut |_, _| true)
}

/// [`random_packing`], calling `observe(stage, stages)` at the start of each of its growth
/// stages and every 20 overlap-removal sweeps within one (`stage` ≤ `stages`): a `false`
/// answer stops it with [`SimError::Interrupted`] (a caller's Ctrl-C, a progress display).
pub fn random_packing_observed(
    n: usize,
    phi: f64,
    seed: u64,
    margin: f64,
    observe: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<Packing, SimError> {
    crate::param_table::known("n").check_value(n as f64)?;
    crate::param_table::known("phi").check_value(phi)?;
    let radii = bidisperse_radii(n);
    let l = box_side(&radii, phi);
    let cell = Cell::lees_edwards(l, l, 0.0)?;
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut pos: Vec<Vec2> = (0..n).map(|_| Vec2::new(rng.random::<f64>() * l, rng.random::<f64>() * l)).collect();
    // Keep the inflated area fraction below random close packing of the mixture.
    let margin = margin.min(((0.835 / phi).sqrt() - 1.0).max(0.0));
    let target = 1.0 + margin;
    // Grow in stages of the area fraction: φ_eff = φ s².
    let phi0 = 0.3f64.min(phi);
    let stages = 20usize;
    for k in 0..=stages {
        if !observe(k, stages) {
            return Err(SimError::Interrupted { during: "packing" });
        }
        let f = phi0 + (phi - phi0) * (k as f64) / (stages as f64);
        let s = (f / phi).sqrt() * target;
        // Final stage: an inflated overlap ≤ margin leaves a real gap ≥ margin·(ρ − 1) > 0.
        let tol = if k == stages { margin.max(1e-9) } else { 1e-3 };
        let budget = if k == stages { 200_000 } else { 2_000 };
        let worst = relax(&cell, &mut pos, &radii, s, tol, budget, &mut || observe(k, stages))?;
        if k == stages && worst > tol {
            let reached = phi * (1.0 - worst / 2.0).powi(2);
            return Err(SimError::PackingFailed { phi, reached, max: PHI_MAX });
        }
    }
    check_no_overlap(&cell, &pos, &radii).map_err(|_| SimError::PackingFailed { phi, reached: phi, max: PHI_MAX })?;
    Ok(Packing { l, positions: pos, radii })
}

/// Checks that no two particles overlap in the Lees–Edwards box `cell`; returns the first
/// overlapping pair as an error.
pub fn check_no_overlap(cell: &Cell, pos: &[Vec2], radii: &[f64]) -> Result<(), SimError> {
    let amax = radii.iter().cloned().fold(0.0, f64::max);
    let list = CellList::new(cell, (2.0 * amax).min(cell.max_cutoff()), pos)?;
    for p in list.pairs() {
        let gap = p.r - radii[p.i] - radii[p.j];
        if gap < 0.0 {
            return Err(SimError::Overlap { i: p.i, j: p.j, gap });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn composition_matches_lfdem() {
        let r = bidisperse_radii(500);
        assert_eq!(r.iter().filter(|&&a| a == 1.0).count(), 331);
    }
}
