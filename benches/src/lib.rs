//! Shared set-up code of the criterion benchmarks: seeded random configurations.

use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// `n` points uniformly distributed in the parallelogram spanned by `a` and `b`
/// (fractional coordinates uniform in [0, 1)²), seeded.
pub fn uniform_points(n: usize, a: Vector2<f64>, b: Vector2<f64>, seed: u64) -> Vec<Vector2<f64>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let s: f64 = rng.random();
            let t: f64 = rng.random();
            a * s + b * t
        })
        .collect()
}
