//! Factorization reuse (issue 20 item 2) against a factorization every step, measured in one
//! process from one state: `cargo run --release -p forcespace-suspension --example
//! factor_reuse_speed -- [N] [PHI] [SIGMA] [STEPS] [WARMUP_STRAIN] [TOLS] [ROUNDS] [key=value ...]`
//! (defaults 500 0.76 10 3000 0.05 1e-8,1e-10,1e-12 2). A packing of N particles at PHI is
//! sheared at SIGMA (σ0; explicit Euler, disp_max = 1e-3, k_n = 1e4 fixed, the relaxation
//! dashpot: the reference code's case) for WARMUP_STRAIN without reuse; from that state every
//! setting (`off`, then `factor_reuse_tol` = each of TOLS) runs STEPS steps, in `advance` calls
//! of `chunk` steps (default 200, as the Python run loop), ROUNDS times with the settings
//! alternated (the machine's load drifts). Keys: `chunk=C`, `max_iter=M`, `refactor_iter=R`,
//! `integrator=euler|implicit|pc`, `seed=S`.
//!
//! Prints per setting and round: steps per second and its ratio to the `off` run of the same
//! round, the split [search+symbolic, assembly, factorization, solves (conjugate gradients
//! included), rest] in ms per step, the conjugate gradients' share of the solves, factorizations
//! per step, conjugate-gradient iterations per attempt (failed ones included), failures, and the solve residual of the recorded
//! rows (every 0.01 strain: the direct solve's own, or the conjugate gradients' true one).
use forcespace_suspension::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let pos: Vec<&String> = args.iter().skip(1).filter(|a| !a.contains('=')).collect();
    let get = |k: usize, d: &str| pos.get(k).map(|s| s.to_string()).unwrap_or_else(|| d.to_string());
    let kv = |key: &str| args.iter().find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_string));
    let n: usize = get(0, "500").parse().unwrap();
    let phi: f64 = get(1, "0.76").parse().unwrap();
    let stress: f64 = get(2, "10").parse().unwrap();
    let steps: u64 = get(3, "3000").parse().unwrap();
    let warm: f64 = get(4, "0.05").parse().unwrap();
    let tols: Vec<f64> = get(5, "1e-8,1e-10,1e-12").split(',').map(|t| t.parse().unwrap()).collect();
    let rounds: usize = get(6, "2").parse().unwrap();
    let chunk: u64 = kv("chunk").map(|v| v.parse().unwrap()).unwrap_or(200);
    let seed: u64 = kv("seed").map(|v| v.parse().unwrap()).unwrap_or(1);
    let kn = 1e4;
    let mut params = Params::new(stress);
    params.stiffness = Stiffness::Fixed(kn);
    params.integrator = match kv("integrator").as_deref() {
        Some("implicit") => Integrator::Implicit,
        Some("pc") => Integrator::PredictorCorrector,
        _ => Integrator::Euler,
    };
    if let Some(m) = kv("max_iter") {
        params.factor_reuse_max_iter = m.parse().unwrap();
    }
    if let Some(r) = kv("refactor_iter") {
        params.factor_reuse_refactor_iter = r.parse().unwrap();
    }
    let p = random_packing(n, phi, seed, 5e-3).unwrap();
    let mut w = Simulation::new(params.clone(), initial_state(&p, kn), 0.01).unwrap();
    let t = std::time::Instant::now();
    w.advance(warm, u64::MAX).unwrap();
    let start = w.state();
    println!(
        "N={n} phi={phi} sigma={stress} {:?} disp_max={} kn={kn}: warm-up to strain {:.4} ({} steps, {:.1} s); \
         then {steps} steps per setting in advance calls of {chunk}, max_iter {}, refactor_iter {}",
        params.integrator,
        params.disp_max,
        start.strain,
        start.step,
        t.elapsed().as_secs_f64(),
        params.factor_reuse_max_iter,
        params.factor_reuse_refactor_iter
    );
    let settings: Vec<f64> = std::iter::once(0.0).chain(tols.iter().copied()).collect();
    for round in 0..rounds {
        let mut off_sps = f64::NAN;
        for &tol in &settings {
            let mut q = params.clone();
            q.factor_reuse_tol = tol;
            let mut s = Simulation::new(q, start.clone(), 0.01).unwrap();
            s.set_next_record(start.strain).unwrap();
            let t = std::time::Instant::now();
            let mut done = 0;
            while done < steps {
                let c = chunk.min(steps - done);
                s.advance(f64::INFINITY, c).unwrap();
                done += c;
            }
            let el = t.elapsed().as_secs_f64();
            let sps = steps as f64 / el;
            if tol == 0.0 {
                off_sps = sps;
            }
            let tm = s.timings.as_array();
            let c = s.solve_counts();
            let recs = s.take_records();
            let res: Vec<f64> = recs.iter().map(|r| r.residual).collect();
            let res_mean = res.iter().sum::<f64>() / res.len().max(1) as f64;
            let res_max = res.iter().cloned().fold(0.0, f64::max);
            let ms = |x: f64| 1e3 * x / steps as f64;
            println!(
                "round {round} {:>9}: {sps:7.1} steps/s ({:.3}x off) | ms/step search+symbolic {:.3} assembly {:.3} factorization {:.3} \
                 solves {:.3} (cg {:.3}) rest {:.3} | factorizations/step {:.3}, cg solves {} ({:.2} iterations per attempt), failures {}, \
                 symbolic {} | residual of {} rows: mean {res_mean:.2e} max {res_max:.2e} | strain {:.4}",
                if tol == 0.0 { "off".to_string() } else { format!("tol {tol:.0e}") },
                sps / off_sps,
                ms(tm[0]),
                ms(tm[1]),
                ms(tm[2]),
                ms(tm[3]),
                ms(c.pcg_seconds),
                ms(tm[4]),
                c.factorizations as f64 / c.solves.max(1) as f64,
                c.pcg_solves,
                c.pcg_iterations as f64 / (c.pcg_solves + c.pcg_failures).max(1) as f64,
                c.pcg_failures,
                s.rebuilds,
                res.len(),
                s.state().strain
            );
        }
    }
}
