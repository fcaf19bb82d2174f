//! g2 pair histogram of 3000 uniform points in the force box Γ(μ = 0.3), σ = 15
//! (docs/conventions.md), |h| ≤ 10: the rayon + cell-list kernel against the serial O(N²)
//! brute force, radial (200 rings) and Cartesian (200 × 200 bins on [−10, 10)²).
//!
//! Run: `cargo bench -p forcespace-benches --bench g2`. The Python-level comparison with the
//! numpy brute force is `benches/g2.py`.

use criterion::{Criterion, criterion_group, criterion_main};
use forcespace_analysis::g2::{BinGrid, pair_histogram, pair_histogram_brute_force};
use forcespace_benches::uniform_points;
use forcespace_cell::{Cell, Vec2};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let (mu, sigma) = (0.3, 15.0);
    let cell = Cell::from_gamma(Vec2::new(-sigma, -sigma / mu), Vec2::new(sigma / mu, sigma)).unwrap();
    let pts = uniform_points(3000, cell.a(), cell.b(), 3);
    let mut g = c.benchmark_group("g2_N3000_mu0.3_sigma15_h10");
    g.sample_size(10);
    for (name, grid) in [
        ("radial200", BinGrid::polar(10.0, 200, 1).unwrap()),
        ("cartesian200x200", BinGrid::cartesian(10.0, 200).unwrap()),
    ] {
        g.bench_function(format!("{name}/kernel"), |b| {
            b.iter(|| black_box(pair_histogram(&cell, &pts, &grid).unwrap().counts[0]))
        });
        g.bench_function(format!("{name}/brute_force"), |b| {
            b.iter(|| black_box(pair_histogram_brute_force(&cell, &pts, &grid).unwrap().counts[0]))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
