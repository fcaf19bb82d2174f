//! Vertex-gas trial moves per second at N_v = 3000, range (cut-off) 10, σ = 15, μ = 0.3:
//! checkerboard sweeps with 1 and 2 threads, sequential sweeps, and an all-pairs implementation
//! of the same Gaussian move (every trial sums over all other vertices). One sweep = 3000 trials.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use forcespace_cell::Vec2;
use forcespace_vertexgas::moves::metropolis;
use forcespace_vertexgas::rng::{Purpose, stream};
use forcespace_vertexgas::{Potential, Settings, Shape, Simulation, SweepMode, default_levels};
use rand::RngExt;
use rand_distr::StandardNormal;

const NV: usize = 3000;

fn potential() -> Potential {
    // A g2-like well (Eq. 18 shape scale ~0.1), hard core and Fermi cut-off as in the paper,
    // truncated at 10.
    Potential::new(
        Shape::AnisotropicGaussian { amplitude: -2.0, w1: 0.15, w2: 0.06, theta: 0.6 },
        Some(0.02),
        Some((8.0, 3.0)),
        10.0,
    )
    .unwrap()
}

fn sim(mode: SweepMode) -> Simulation {
    sim_with(mode, potential())
}

fn sim_with(mode: SweepMode, pot: Potential) -> Simulation {
    let s = Settings { box_every: 0, mode, seed: 1, ..Settings::default() };
    let mut sim = Simulation::uniform(pot, s, 0.3, NV).unwrap();
    sim.run(5, 5, false, u64::MAX, &mut |_| true);
    sim
}

/// The all-pairs reference sweep: each trial's ΔU over all N_v − 1 others (exact minimum image
/// by rounding in the reduced frame, valid since range ≤ half the box width).
fn all_pairs_sweep(sim: &mut Simulation, index: u64) {
    let pot = sim.potential().clone();
    let st = &mut sim.state;
    let mut rng = stream(7, index, Purpose::Sweep, 0);
    for i in 0..st.t.len() {
        let d = Vec2::new(rng.sample::<f64, _>(StandardNormal), rng.sample::<f64, _>(StandardNormal)) * 0.01;
        let old = st.t[i];
        let new = forcespace_vertexgas::geometry::wrap_unit(old + st.bx.t_of_h(d));
        let mut du = 0.0;
        for (j, p) in st.t.iter().enumerate() {
            if j != i {
                du += pot.eval(st.bx.image(p - new)) - pot.eval(st.bx.image(p - old));
            }
        }
        if metropolis(du, &mut rng) {
            st.t[i] = new;
        }
        let _ = rng.random::<f64>();
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("vertexgas_sweep_nv3000_mu0.3_range10");
    g.sample_size(10);
    g.throughput(Throughput::Elements(NV as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut s = sim(SweepMode::Checkerboard);
        g.bench_function(format!("checkerboard_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| s.run(1, 1, false, u64::MAX, &mut |_| true)))
        });
    }
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let pot = potential().compile(&default_levels(10.0)).unwrap();
        let mut s = sim_with(SweepMode::Checkerboard, pot);
        g.bench_function(format!("checkerboard_compiled_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| s.run(1, 1, false, u64::MAX, &mut |_| true)))
        });
    }
    let mut s = sim(SweepMode::Sequential);
    g.bench_function("sequential_1_thread", |b| b.iter(|| s.run(1, 1, false, u64::MAX, &mut |_| true)));
    let mut s = sim(SweepMode::Sequential);
    let mut k = 0;
    g.bench_function("all_pairs_1_thread", |b| {
        b.iter(|| {
            k += 1;
            all_pairs_sweep(&mut s, k)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
