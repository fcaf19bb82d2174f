//! Steps per second and strain per wall-minute of one run, one thread, as LF_DEM is measured:
//! `cargo run --release -p forcespace-suspension --example steps_per_second -- N PHI SIGMA STRAIN [euler|pc|implicit] [KN] [SKIN] [key=value ...]`
//! (defaults 500 0.76 10 0.2 euler 1e4 0.15: the LF_DEM reference case); keys: `dashpot=relaxation|lubrication`,
//! `dt=lfdem|rim`, `disp_max=D`, `threads=T`, `stresslet=yh|ym`, `seed=S` (defaults: the engine's, seed 1).
use forcespace_suspension::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: usize, d: &str| args.get(k).cloned().unwrap_or_else(|| d.to_string());
    let n: usize = get(1, "500").parse().unwrap();
    let phi: f64 = get(2, "0.76").parse().unwrap();
    let stress: f64 = get(3, "10").parse().unwrap();
    let strain: f64 = get(4, "0.2").parse().unwrap();
    let integ = get(5, "euler");
    let kn: f64 = get(6, "1e4").parse().unwrap();
    let skin: f64 = get(7, "0.15").parse().unwrap();
    let kv = |key: &str| args.iter().skip(8).find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_string));
    let seed: u64 = kv("seed").map(|v| v.parse().unwrap()).unwrap_or(1);
    let p = random_packing(n, phi, seed, 5e-3).unwrap();
    let mut params = Params::new(stress);
    if let Some(d) = kv("dashpot") {
        params.dashpot = if d == "lubrication" { Dashpot::Lubrication } else { Dashpot::Relaxation { time: 1e-3 } };
    }
    if let Some(d) = kv("dt") {
        params.dt_rule = if d == "rim" { DtRule::RimSpeed } else { DtRule::Lfdem };
    }
    if let Some(t) = kv("threads") {
        params.threads = t.parse().unwrap();
    }
    if let Some(r) = kv("stresslet") {
        params.rotation_stresslet = if r == "ym" { RotationStresslet::Ym } else { RotationStresslet::Yh };
    }
    params.integrator = match integ.as_str() {
        "pc" => Integrator::PredictorCorrector,
        "implicit" => Integrator::Implicit,
        _ => Integrator::Euler,
    };
    if let Some(d) = kv("disp_max") {
        params.disp_max = d.parse().unwrap();
    }
    params.stiffness = Stiffness::Fixed(kn);
    params.skin = skin;
    let mut sim = Simulation::new(params, initial_state(&p, kn), 0.01).unwrap();
    let t = std::time::Instant::now();
    let out = sim.advance(strain, u64::MAX).unwrap();
    let el = t.elapsed().as_secs_f64();
    let st = sim.state();
    let recs = sim.take_records();
    let late: Vec<&Record> = recs.iter().filter(|r| r.strain >= 0.5 * strain).collect();
    let m = late.len().max(1) as f64;
    eprintln!(
        "[{integ} {}] second half: sigma/<gdot>_time {:.2}, <mu> {:.4}, <P> {:.3}, <Z> {:.3}, <max overlap> {:.4}, <dt> {:.3e}, rows {}",
        sim.params().disp_max,
        late.iter().map(|r| r.dt).sum::<f64>() * stress / late.iter().map(|r| r.gdot * r.dt).sum::<f64>(),
        late.iter().map(|r| r.mu).sum::<f64>() / m,
        late.iter().map(|r| r.pressure).sum::<f64>() / m,
        late.iter().map(|r| r.z).sum::<f64>() / m,
        late.iter().map(|r| r.max_overlap).sum::<f64>() / m,
        late.iter().map(|r| r.dt).sum::<f64>() / m,
        late.len()
    );
    eprintln!("checksum {:.17e}", st.positions.iter().map(|p| p.x + 2.0 * p.y).sum::<f64>());
    let tm = sim.timings.as_array();
    let tot: f64 = tm.iter().sum();
    println!(
        "N={n} phi={phi} sigma={stress} {integ} disp_max={} kn={kn} {:?} {:?} threads={}: {out:?} strain {:.3} in {} steps, {el:.2} s -> {:.1} steps/s, {:.3} strain/wall-minute; \
         split: search+symbolic {:.0}%, assembly {:.0}%, factorization {:.0}%, solves {:.0}%, rest {:.0}%; symbolic analyses {}, matrix sizes {:?}",
        sim.params().disp_max,
        sim.params().dashpot,
        sim.params().dt_rule,
        sim.params().threads,
        st.strain,
        st.step,
        st.step as f64 / el,
        st.strain / el * 60.0,
        100.0 * tm[0] / tot,
        100.0 * tm[1] / tot,
        100.0 * tm[2] / tot,
        100.0 * tm[3] / tot,
        100.0 * tm[4] / tot,
        sim.rebuilds,
        sim.matrix_sizes()
    );
}
