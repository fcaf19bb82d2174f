use forcespace_suspension::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(500);
    let phi: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.78);
    let stress: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(10.0);
    let strain: f64 = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(0.05);
    let euler = args.get(5).map(|s| s == "euler").unwrap_or(false);
    let t = std::time::Instant::now();
    let p = random_packing(n, phi, 1, 5e-3).unwrap();
    println!("packing {:.2}s", t.elapsed().as_secs_f64());
    let mut params = Params::new(stress);
    if euler { params.integrator = Integrator::Euler; }
    let st = initial_state(&p, initial_kn(&params));
    let mut sim = Simulation::new(params, st, 0.01).unwrap();
    let t = std::time::Instant::now();
    let out = sim.advance(strain, 10_000_000).unwrap();
    let el = t.elapsed().as_secs_f64();
    let steps = sim.state().step;
    for r in sim.take_records() {
        println!("g={:.3} gd={:.4} eta={:.2} h={:.2} c={:.2} r={:.3} P={:.3} mu={:.3} Z={:.2} ov={:.4} dt={:.2e} kn={:.0} res={:.1e} serr={:.1e} coul={:.3}",
            r.strain, r.gdot, r.eta, r.eta_hydro, r.eta_contact, r.eta_rep, r.pressure, r.mu, r.z, r.max_overlap, r.dt, r.kn, r.residual, r.stress_error, r.coulomb);
    }
    println!("{:?} steps={} {:.2}s -> {:.1} steps/s, {:.3} strain/min, rebuilds {} timings {:?} sizes {:?}", out, steps, el, steps as f64 / el, sim.state().strain / el * 60.0, sim.rebuilds, sim.timings, sim.matrix_sizes());
}
