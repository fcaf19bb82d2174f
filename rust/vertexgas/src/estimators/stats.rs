//! Statistics shared by the estimators: log-mean-exp, block bootstrap.

use crate::rng::{Purpose, stream};
use rand::RngExt;

/// `ln( mean_i e^{x_i} )`, computed stably (log-sum-exp). `−∞` for an empty slice.
pub fn log_mean_exp(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NEG_INFINITY;
    }
    let m = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    let s: f64 = x.iter().map(|v| (v - m).exp()).sum();
    m + (s / x.len() as f64).ln()
}

/// Resamples `samples` by non-overlapping blocks of length `block` (with replacement, keeping the
/// length), `n_boot` times, and returns the standard deviation of `stat` over the resamples.
/// Each resample `r` draws from the stream `(seed, r)`, so the result is reproducible.
pub fn block_bootstrap<F: Fn(&[f64]) -> f64 + Sync>(
    samples: &[f64],
    block: usize,
    n_boot: usize,
    seed: u64,
    stat: F,
) -> f64 {
    let groups = [samples];
    block_bootstrap_groups(&groups, block, n_boot, seed, |g| stat(g[0]))
}

/// Block bootstrap of a statistic of several independent sample groups (each resampled on its
/// own, blocks of `block`): the standard deviation of `stat` over `n_boot` resamples.
pub fn block_bootstrap_groups<F: Fn(&[&[f64]]) -> f64 + Sync>(
    groups: &[&[f64]],
    block: usize,
    n_boot: usize,
    seed: u64,
    stat: F,
) -> f64 {
    use rayon::prelude::*;
    let block = block.max(1);
    let values: Vec<f64> = (0..n_boot)
        .into_par_iter()
        .map(|r| {
            let mut rng = stream(seed, r as u64, Purpose::Bootstrap, 0);
            let res: Vec<Vec<f64>> = groups
                .iter()
                .map(|g| {
                    let n = g.len();
                    let nb = n.div_ceil(block).max(1);
                    let mut out = Vec::with_capacity(n);
                    while out.len() < n {
                        let b = rng.random_range(0..nb);
                        let lo = b * block;
                        let hi = (lo + block).min(n);
                        for &v in &g[lo..hi] {
                            if out.len() < n {
                                out.push(v);
                            }
                        }
                    }
                    out
                })
                .collect();
            let refs: Vec<&[f64]> = res.iter().map(|v| v.as_slice()).collect();
            stat(&refs)
        })
        .collect();
    std_dev(&values)
}

/// Sample standard deviation (n − 1); 0 for fewer than two values, NaN-free for finite input.
pub fn std_dev(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}
