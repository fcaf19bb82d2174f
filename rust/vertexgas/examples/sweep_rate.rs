//! Trial moves and pair evaluations per second of the vertex gas, without criterion: for
//! measuring thread scaling and what the hardware allows on a shared machine (it reports both
//! wall time and the process's CPU time, so a loaded machine still gives a per-core rate).
//!
//!     cargo run --release -p forcespace-vertexgas --example sweep_rate -- THREADS MODE SWEEPS [POT] [NV] [MU]
//!
//! MODE: `checkerboard` or `sequential`. POT: `analytic` (default: the benchmark case of
//! `benches/benches/vertexgas.rs` — anisotropic well, hard core h_HC = 0.02, Fermi cut-off at
//! 8, range 10, σ = 15) or `compiled` (the same potential on the compiled table,
//! `Potential::compile(default_levels(range))`). NV (3000) vertices at μ = MU (0.3). Prints
//! trials/s and pair evaluations/s over the timed sweeps (after 3 warm-up sweeps), per wall
//! second and per CPU second, and the final energy to full precision (a reproducibility check).

use forcespace_vertexgas::{Potential, Settings, Shape, Simulation, SweepMode, default_levels};
use std::time::Instant;

/// User + system CPU seconds of this process (all threads), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = 100.0; // CLK_TCK on Linux
    let ut: f64 = f.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    let st: f64 = f.get(12).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    (ut + st) / tick
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let threads: usize = a.get(1).map_or(1, |s| s.parse().expect("THREADS"));
    let mode = match a.get(2).map_or("checkerboard", |s| s.as_str()) {
        "sequential" => SweepMode::Sequential,
        _ => SweepMode::Checkerboard,
    };
    let sweeps: u64 = a.get(3).map_or(20, |s| s.parse().expect("SWEEPS"));
    let kind = a.get(4).map_or("analytic", |s| s.as_str()).to_string();
    let nv: usize = a.get(5).map_or(3000, |s| s.parse().expect("NV"));
    let mu: f64 = a.get(6).map_or(0.3, |s| s.parse().expect("MU"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut pot = Potential::new(
        Shape::AnisotropicGaussian { amplitude: -2.0, w1: 0.15, w2: 0.06, theta: 0.6 },
        Some(0.02),
        Some((8.0, 3.0)),
        10.0,
    )
    .unwrap();
    if kind == "compiled" {
        // LEVELS="e:dx,e:dx,..." overrides the default levels (for measuring cache effects).
        let levels = match std::env::var("LEVELS") {
            Ok(v) => v
                .split(',')
                .map(|p| {
                    let (e, d) = p.split_once(':').expect("LEVELS e:dx,...");
                    (e.parse().expect("extent"), d.parse().expect("dx"))
                })
                .collect(),
            Err(_) => default_levels(pot.range()),
        };
        pot = pot.compile(&levels).unwrap();
    }
    let s = Settings { box_every: 0, mode, seed: 1, ..Settings::default() };
    pool.install(|| {
        let mut sim = Simulation::uniform(pot, s, mu, nv).unwrap();
        sim.run(3, 3, false, u64::MAX, &mut |_| true);
        let (t, c) = (Instant::now(), cpu_seconds());
        let tr = sim.run(sweeps, sweeps, false, u64::MAX, &mut |_| true);
        let (dt, dc) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let n = tr.translate_attempted as f64;
        let p = tr.pairs as f64;
        println!(
            "threads {threads} mode {mode:?} pot {kind} nv {nv} mu {mu}: {:.0} trials/s, {:.3e} pair evals/s wall \
             ({:.0} trials/s, {:.3e} pairs/s per CPU second; {:.1} neighbours within reach per trial); \
             {} trials and {} pair evaluations in {dt:.2} s wall, {dc:.2} s CPU; acceptance {:.3}; U = {:.17e}",
            n / dt,
            p / dt,
            n / dc.max(1e-9),
            p / dc.max(1e-9),
            p / n / 2.0,
            tr.translate_attempted,
            tr.pairs,
            tr.translate_accepted as f64 / n,
            sim.energy()
        );
    });
}
