//! The paper's estimator (supplement Eq. 28): `ε = −ln( (1/N_MC) Σ_n e^{−U_n} )` over `N_MC`
//! configurations of `N_v` vertices uniform in the unit square of scaled coordinates, `U_n` their
//! pair energy in the box Γ(μ).

use super::stats::{block_bootstrap, log_mean_exp};
use crate::error::{Result, VertexGasError};
use crate::geometry::ForceBox;
use crate::potential::Potential;
use crate::rng::{Purpose, stream};
use crate::state::{check_images, check_range, total_energy_serial};
use forcespace_cell::Vec2;
use rand::RngExt;
use rayon::prelude::*;

/// Pair energies `U_n` of `n_mc` uniform configurations (configuration n from the stream
/// `(seed, n)`, so the result does not depend on the threads). Configurations are computed in
/// parallel in chunks of `chunk`; `progress(done)` after each chunk, `false` stops (the energies
/// so far are returned).
pub fn uniform_energies(
    pot: &Potential,
    mu: f64,
    sigma: f64,
    nv: usize,
    n_mc: usize,
    seed: u64,
    chunk: usize,
    progress: &mut dyn FnMut(usize) -> bool,
) -> Result<Vec<f64>> {
    uniform_energies_with(pot, mu, sigma, nv, n_mc, seed, chunk, false, progress)
}

/// [`uniform_energies`], and with `images` a box narrower than twice the range is allowed: the
/// energies are then the image sum ([`crate::state::total_energy_images`]; refused only where
/// it needs more than [`crate::state::MAX_IMAGES`] lattice images). Where the range fits, the
/// same energies bit for bit.
#[allow(clippy::too_many_arguments)]
pub fn uniform_energies_with(
    pot: &Potential,
    mu: f64,
    sigma: f64,
    nv: usize,
    n_mc: usize,
    seed: u64,
    chunk: usize,
    images: bool,
    progress: &mut dyn FnMut(usize) -> bool,
) -> Result<Vec<f64>> {
    if nv < 2 {
        return Err(VertexGasError::CountOutOfRange {
            name: "n_vertices",
            value: nv,
            allowed: "n_vertices >= 2".into(),
        });
    }
    if n_mc < 1 {
        return Err(VertexGasError::CountOutOfRange { name: "n_mc", value: n_mc, allowed: "n_mc >= 1".into() });
    }
    let bx = ForceBox::new(mu, sigma)?;
    if images {
        check_images(&bx, pot)?
    } else {
        check_range(&bx, pot)?
    }
    let chunk = chunk.max(1);
    let mut out = Vec::with_capacity(n_mc);
    while out.len() < n_mc {
        let lo = out.len();
        let hi = (lo + chunk).min(n_mc);
        let part: Vec<f64> = (lo..hi)
            .into_par_iter()
            .map(|n| {
                let mut rng = stream(seed, n as u64, Purpose::Uniform, 0);
                let t: Vec<Vec2> =
                    (0..nv).map(|_| bx.t_of_s(Vec2::new(rng.random::<f64>(), rng.random::<f64>()))).collect();
                total_energy_serial(&bx, pot, &t)
            })
            .collect();
        out.extend(part);
        if !progress(out.len()) {
            break;
        }
    }
    Ok(out)
}

/// Eq. 28 from the energies: `−ln mean e^{−U}`.
pub fn eps_eq28(u: &[f64]) -> f64 {
    let neg: Vec<f64> = u.iter().map(|v| -v).collect();
    -log_mean_exp(&neg)
}

/// Bootstrap standard error of [`eps_eq28`] (independent configurations: blocks of 1).
pub fn eps_eq28_error(u: &[f64], n_boot: usize, seed: u64) -> f64 {
    block_bootstrap(u, 1, n_boot, seed, eps_eq28)
}

/// Eq. 28 on the first `n` energies for each `n` of `checkpoints` (Fig. 15b).
pub fn eps_eq28_convergence(u: &[f64], checkpoints: &[usize]) -> Vec<f64> {
    checkpoints.iter().map(|&n| eps_eq28(&u[..n.clamp(1, u.len())])).collect()
}

/// [`uniform_energies`] for every μ of `mus`, in parallel over μ and configurations; the same
/// configurations (seed) at every μ, so differences between μ values are correlated, as in a
/// single scan.
pub fn uniform_energies_grid(
    pot: &Potential,
    mus: &[f64],
    sigma: f64,
    nv: usize,
    n_mc: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>> {
    uniform_energies_grid_with(pot, mus, sigma, nv, n_mc, seed, false)
}

/// [`uniform_energies_grid`] with the image sum allowed (`images`; [`uniform_energies_with`]).
pub fn uniform_energies_grid_with(
    pot: &Potential,
    mus: &[f64],
    sigma: f64,
    nv: usize,
    n_mc: usize,
    seed: u64,
    images: bool,
) -> Result<Vec<Vec<f64>>> {
    mus.par_iter()
        .map(|&mu| uniform_energies_with(pot, mu, sigma, nv, n_mc, seed, n_mc, images, &mut |_| true))
        .collect()
}
