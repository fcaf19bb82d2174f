//! All pairs within a cut-off: cell lists against the O(N²) brute force (exact minimum image).
//!
//! * N = 2000 bidisperse disks at φ = 0.78 in the Lees–Edwards box at γ = 0.3, range 3.0;
//! * 3000 points in the force-space box Γ(μ = 0.3), σ = 15 (docs/conventions.md), cut-off 10.
//!
//! Run: `cargo bench -p forcespace-benches --bench cell_pairs`.

use criterion::{Criterion, criterion_group, criterion_main};
use forcespace_benches::uniform_points;
use forcespace_cell::{Cell, CellList, Vec2};
use std::hint::black_box;

fn brute_force_pairs(cell: &Cell, pts: &[Vec2], cutoff: f64) -> usize {
    let mut n = 0;
    for i in 0..pts.len() {
        for j in (i + 1)..pts.len() {
            if cell.minimum_image(pts[j] - pts[i]).0.norm() < cutoff {
                n += 1;
            }
        }
    }
    n
}

fn lees_edwards_disks() -> (Cell, Vec<Vec2>) {
    // 1:1 area bidisperse, radii 1 and 1.4: n_small = 1.96 n_large.
    let n = 2000usize;
    let n_large = (n as f64 / 2.96).round() as usize;
    let n_small = n - n_large;
    let area = std::f64::consts::PI * (n_small as f64 + 1.96 * n_large as f64) / 0.78;
    let l = area.sqrt();
    let cell = Cell::lees_edwards(l, l, 0.3).unwrap();
    let pts = uniform_points(n, cell.a(), cell.b(), 1);
    (cell, pts)
}

fn force_box_points() -> (Cell, Vec<Vec2>) {
    let (mu, sigma) = (0.3, 15.0);
    let cell = Cell::from_gamma(Vec2::new(-sigma, -sigma / mu), Vec2::new(sigma / mu, sigma)).unwrap();
    let pts = uniform_points(3000, cell.a(), cell.b(), 2);
    (cell, pts)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("pairs_within");
    g.sample_size(10);
    let (cell, pts) = lees_edwards_disks();
    g.bench_function("lees_edwards_N2000_phi0.78_r3/cell_list", |b| {
        b.iter(|| black_box(CellList::new(&cell, 3.0, &pts).unwrap().pairs().len()))
    });
    g.bench_function("lees_edwards_N2000_phi0.78_r3/brute_force", |b| {
        b.iter(|| black_box(brute_force_pairs(&cell, &pts, 3.0)))
    });
    let (fcell, fpts) = force_box_points();
    g.bench_function("force_box_N3000_mu0.3_r10/cell_list", |b| {
        b.iter(|| black_box(CellList::new(&fcell, 10.0, &fpts).unwrap().pairs().len()))
    });
    g.bench_function("force_box_N3000_mu0.3_r10/brute_force", |b| {
        b.iter(|| black_box(brute_force_pairs(&fcell, &fpts, 10.0)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
