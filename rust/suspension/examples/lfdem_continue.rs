use forcespace_cell::{Cell, Vec2};
use forcespace_suspension::dashpot::{affine_forcing, relaxation_resistance};
use forcespace_suspension::pair::PairBlocks;
use forcespace_suspension::*;
use std::path::PathBuf;
const NAME: &str = "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear";
const DELTA: f64 = 1e-3;

struct Snap {
    strain: f64,
    shear_disp: f64,
    gdot: f64,
    rows: Vec<Vec<f64>>,
}

fn data(kind: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/lfdem").join(format!("{kind}_{NAME}.dat"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn header(text: &str, key: &str) -> f64 {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("# {key} ")).map(|v| v.trim().parse::<f64>().unwrap()))
        .unwrap_or_else(|| panic!("no header {key}"))
}

/// Snapshots of a par_/int_ file: the four meta lines, then the rows.
fn snapshots(text: &str) -> Vec<Snap> {
    let mut out: Vec<Snap> = Vec::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# cumulated strain :") {
            out.push(Snap { strain: rest.trim().parse().unwrap(), shear_disp: 0.0, gdot: 0.0, rows: Vec::new() });
        } else if let Some(rest) = line.strip_prefix("# shear disp :") {
            out.last_mut().unwrap().shear_disp = rest.trim().parse().unwrap();
        } else if let Some(rest) = line.strip_prefix("# shear rate :") {
            out.last_mut().unwrap().gdot = rest.trim().parse().unwrap();
        } else if !line.starts_with('#') && !line.trim().is_empty() {
            let row: Vec<f64> = line.split_whitespace().map(|w| w.parse().unwrap()).collect();
            out.last_mut().expect("rows before the first snapshot").rows.push(row);
        }
    }
    out
}

fn main() {
    let reconstruct = std::env::args().nth(1).map(|a| a == "stretch").unwrap_or(false);
    let strain_add: f64 = std::env::args().nth(2).map(|a| a.parse().unwrap()).unwrap_or(0.25);
    let (par_text, int_text) = (data("par"), data("int"));
    let (lx, lz) = (header(&par_text, "Lx"), header(&par_text, "Lz"));
    let (kn, tr) = (1e4, 1e-3);
    let pars = snapshots(&par_text);
    let ints = snapshots(&int_text);
    let (par, int) = (&pars[0], &ints[0]);
    let strain = par.shear_disp / lz;
    let cell = Cell::lees_edwards(lx, lz, strain).unwrap();
    let g = par.gdot;
    let radii: Vec<f64> = par.rows.iter().map(|r| r[1]).collect();
    let x: Vec<Vec2> = par.rows.iter().map(|r| Vec2::new(r[2], r[4])).collect();
    let q: Vec<[f64; 3]> = par.rows.iter().map(|r| [r[5] - g * r[4], r[7], -r[9] + 0.5 * g]).collect();
    let mut contacts = Vec::new();
    if reconstruct {
        for r in &int.rows {
            let (i, j, state) = (r[0] as usize, r[1] as usize, r[2]);
            if state == 0.0 {
                continue;
            }
            let (d, _) = cell.minimum_image(x[j] - x[i]);
            let n = Vec2::new(r[3], r[5]) / (r[3] * r[3] + r[5] * r[5]).sqrt();
            let half = 0.5 * (radii[i] + radii[j]);
            let b = PairBlocks::new(&relaxation_resistance(radii[i], radii[j], kn, tr, 1e-3), n);
            let (ki, _) = b.apply(q[i], q[j]);
            let (fe_i, _) = affine_forcing(&b, d);
            let dash_i = Vec2::new(g * fe_i[0] - ki[0], g * fe_i[1] - ki[1]);
            let spring_t = Vec2::new(r[12], r[14]) - (dash_i - dash_i.dot(&n) * n);
            let xi = spring_t / (0.5 * kn * half);
            contacts.push(if i < j { (i, j, xi) } else { (j, i, -xi) });
        }
    }
    let shift = Vec2::new(0.5 * lx, 0.5 * lz);
    let positions: Vec<Vec2> = x.iter().map(|p| cell.wrap_box(*p + shift).0).collect();
    let st = State { lx, ly: lz, strain, time: 0.0, step: 0, positions, radii: radii.clone(), kn, contacts };
    let mut p = Params::new(10.0);
    p.stiffness = Stiffness::Fixed(kn);
    p.rotation_stresslet = RotationStresslet::Ym;
    let mut sim = Simulation::new(p, st, 0.01).unwrap();
    sim.advance(strain + strain_add, u64::MAX).unwrap();
    let recs = sim.take_records();
    let m = recs.len() as f64;
    let eta: f64 = recs.iter().map(|r| r.eta).sum::<f64>() / m;
    let pr: f64 = recs.iter().map(|r| r.pressure).sum::<f64>() / m;
    let z: f64 = recs.iter().map(|r| r.z).sum::<f64>() / m;
    println!(
        "stretch reconstructed: {reconstruct}; rows {m}; first eta {:.1}; mean eta {eta:.1}, P {pr:.2}, Z {z:.3}; steps {}",
        recs[0].eta,
        sim.state().step
    );
    for r in recs.iter().step_by(2) {
        print!("{:.0} ", r.eta);
    }
    println!();
}
