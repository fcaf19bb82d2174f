//! One simulation step at N = 500 and N = 2000, φ = 0.78, σ = 10σ0 (disp_max = 1e-3, k_n = 1e4
//! fixed, the LF_DEM reference settings), explicit Euler and the implicit springs
//! (`FORCESPACE_BENCH_INTEGRATORS=euler,implicit`, the default), after 200 warm-up steps. Prints, besides
//! criterion's step time, the split of the step into pair search + symbolic analysis,
//! assembly, numeric factorization, solves, and the rest (residual check, stresses), and the
//! steps per second and strain units per wall-minute that this engine time per step gives
//! (criterion's own time per step is within a few % of it; its warm-up and analysis between
//! samples are not counted).
//! One thread and two (`FORCESPACE_BENCH_THREADS=1,2`, the default): per-pair work on a pool,
//! results bitwise identical.
//! Each iteration is one step of `advance` (as a run steps: the solve residual is checked on
//! the recorded steps only, every 0.01 strain).
//! Run: `cargo bench -p forcespace-benches --bench suspension_step`.

use criterion::{Criterion, criterion_group, criterion_main};
use forcespace_suspension::{Integrator, Params, Simulation, Stiffness, initial_state, random_packing};

fn make(n: usize, threads: usize, integrator: Integrator) -> Simulation {
    let p = random_packing(n, 0.78, 1, 5e-3).expect("packing");
    let mut params = Params::new(10.0);
    params.integrator = integrator;
    params.stiffness = Stiffness::Fixed(1e4);
    params.threads = threads;
    let mut s = Simulation::new(params, initial_state(&p, 1e4), 0.01).expect("sim");
    s.advance(f64::INFINITY, 200).expect("warm-up");
    s
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("suspension_step");
    g.sample_size(20);
    let threads: Vec<usize> = std::env::var("FORCESPACE_BENCH_THREADS")
        .map(|v| {
            v.split(',').map(|t| t.trim().parse().expect("FORCESPACE_BENCH_THREADS: comma-separated counts")).collect()
        })
        .unwrap_or_else(|_| vec![1, 2]);
    let integrators: Vec<(String, Integrator)> = std::env::var("FORCESPACE_BENCH_INTEGRATORS")
        .unwrap_or_else(|_| "euler,implicit".into())
        .split(',')
        .map(|t| {
            let t = t.trim().to_string();
            let i = match t.as_str() {
                "euler" => Integrator::Euler,
                "implicit" => Integrator::Implicit,
                "pc" => Integrator::PredictorCorrector,
                _ => panic!("FORCESPACE_BENCH_INTEGRATORS: euler, implicit or pc, got {t:?}"),
            };
            (t, i)
        })
        .collect();
    for &n in &[500usize, 2000] {
        for (iname, integ) in &integrators {
            for &th in &threads {
                let mut s = make(n, th, *integ);
                let t0 = s.timings.as_array();
                let st0 = s.state();
                let (steps0, strain0) = (st0.step, st0.strain);
                g.bench_function(format!("step_n{n}_phi0.78_sigma10_{iname}_threads{th}"), |b| {
                    b.iter(|| s.advance(f64::INFINITY, 1).expect("step"))
                });
                let t = s.timings.as_array();
                let steps = (s.state().step - steps0) as f64;
                let strain_per_step = (s.state().strain - strain0) / steps;
                let parts: Vec<f64> = (0..5).map(|k| (t[k] - t0[k]) / steps * 1e3).collect();
                let total: f64 = parts.iter().sum();
                let (nnz, lnnz) = s.matrix_sizes();
                println!(
                    "N={n}, {iname}, threads {th}: per step {total:.3} ms = search+symbolic {:.3} | assembly {:.3} | factorization {:.3} ({:.0}%) | solves {:.3} ({:.0}%) | rest {:.3}; \
             {:.0} steps/s, {:.3} strain units per wall-minute over the {steps} steps run \
             (mean strain per step {strain_per_step:.3e}); \
             matrix nnz {nnz}, factor nnz {lnnz}, symbolic analyses {} over {} steps",
                    parts[0],
                    parts[1],
                    parts[2],
                    100.0 * parts[2] / total,
                    parts[3],
                    100.0 * parts[3] / total,
                    parts[4],
                    1e3 / total,
                    6e4 / total * strain_per_step,
                    s.rebuilds,
                    s.state().step
                );
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
