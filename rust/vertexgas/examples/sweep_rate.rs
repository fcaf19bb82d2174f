//! Trial moves per second of the vertex gas at N_v = 3000, range 10, σ = 15, μ = 0.3 (the
//! benchmark case of `benches/benches/vertexgas.rs`), without criterion: for measuring thread
//! scaling and what the hardware allows (run two single-thread copies at once).
//!
//!     cargo run --release -p forcespace-vertexgas --example sweep_rate -- THREADS MODE SWEEPS
//!
//! MODE: `checkerboard` or `sequential`. Prints trials/s over the timed sweeps (after 3 warm-up
//! sweeps).

use forcespace_vertexgas::{Potential, Settings, Shape, Simulation, SweepMode};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let threads: usize = a.get(1).map_or(1, |s| s.parse().expect("THREADS"));
    let mode = match a.get(2).map_or("checkerboard", |s| s.as_str()) {
        "sequential" => SweepMode::Sequential,
        _ => SweepMode::Checkerboard,
    };
    let sweeps: u64 = a.get(3).map_or(20, |s| s.parse().expect("SWEEPS"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let pot = Potential::new(
        Shape::AnisotropicGaussian { amplitude: -2.0, w1: 0.15, w2: 0.06, theta: 0.6 },
        Some(0.02),
        Some((8.0, 3.0)),
        10.0,
    )
    .unwrap();
    let s = Settings { box_every: 0, mode, seed: 1, ..Settings::default() };
    let nv = 3000;
    pool.install(|| {
        let mut sim = Simulation::uniform(pot, s, 0.3, nv).unwrap();
        sim.run(3, 3, false, u64::MAX, &mut |_| true);
        let t = Instant::now();
        let tr = sim.run(sweeps, sweeps, false, u64::MAX, &mut |_| true);
        let dt = t.elapsed().as_secs_f64();
        println!(
            "threads {threads} mode {mode:?}: {:.0} trials/s ({} trials in {dt:.2} s, acceptance {:.3}, U = {:.6e})",
            tr.translate_attempted as f64 / dt,
            tr.translate_attempted,
            tr.translate_accepted as f64 / tr.translate_attempted as f64,
            sim.energy()
        );
    });
}
