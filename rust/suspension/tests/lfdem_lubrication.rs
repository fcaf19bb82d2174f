//! Our lubrication, contact forces and stress against LF_DEM's, pair by pair, on LF_DEM's own configurations and velocities
//! (the sample run in tests/data/lfdem: N = 500, φ = 0.78, σ = 10σ0, δ = 1e-3, snapshots at
//! strain 0.9 and 1.0). For every interacting pair that is not in contact, the hydrodynamic
//! force on i from our resistance functions at LF_DEM's velocities,
//! `F_i = γ̇ F^E_i − (K·(q_i, q_j))_i`, must equal the lubrication force LF_DEM printed,
//! `−F_lub,n n + F_lub,t` (the sample README's convention). Axes: LF_DEM's (x, z) are our
//! (x, y); its ω_y is our −ω_z.

use forcespace_cell::{Cell, Vec2};
use forcespace_suspension::pair::{PairBlocks, strain_forces};
use forcespace_suspension::resistance::{PairResistance, Singular};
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

#[test]
fn lubrication_forces_equal_lfdem_on_its_configurations() {
    let (par_text, int_text) = (data("par"), data("int"));
    let (lx, lz) = (header(&par_text, "Lx"), header(&par_text, "Lz"));
    let pars = snapshots(&par_text);
    let ints = snapshots(&int_text);
    assert_eq!(pars.len(), 2);
    assert_eq!(ints.len(), 2);
    let mut all_rel = Vec::new();
    for (par, int) in pars.iter().zip(&ints) {
        assert!((par.strain - int.strain).abs() < 1e-9);
        let cell = Cell::lees_edwards(lx, lz, par.shear_disp / lz).unwrap();
        let g = par.gdot;
        let radii: Vec<f64> = par.rows.iter().map(|r| r[1]).collect();
        let x: Vec<Vec2> = par.rows.iter().map(|r| Vec2::new(r[2], r[4])).collect();
        // Non-affine velocities (U − γ̇ z x̂, ω − Ω∞) with Ω∞ = −γ̇/2 about our +z.
        let q: Vec<[f64; 3]> = par.rows.iter().map(|r| [r[5] - g * r[4], r[7], -r[9] + 0.5 * g]).collect();
        let mut rel = Vec::new();
        let mut scale = 0.0f64;
        for r in &int.rows {
            let (i, j, state) = (r[0] as usize, r[1] as usize, r[2]);
            if state != 0.0 {
                continue;
            }
            // The pair (minimum image through the Lees–Edwards boundary) is LF_DEM's: the gap
            // from the printed positions matches the printed gap to within one step's relative
            // displacement (2·disp_max; the two files are not written at exactly the same
            // positions, differences up to 1e-4 occur) ...
            let (d, _) = cell.minimum_image(x[j] - x[i]);
            let dist = d.norm();
            let h_pos = 2.0 * dist / (radii[i] + radii[j]) - 2.0;
            assert!((d.x / dist - r[3]).abs() < 2e-3 && (d.y / dist - r[5]).abs() < 2e-3, "pair ({i}, {j}) normal");
            assert!((h_pos - r[6]).abs() < 2e-3, "pair ({i}, {j}) gap {h_pos} vs {}", r[6]);
            // ... but near contact 1e-4 is 10% of h + δ: the model comparison uses the printed
            // gap and normal (six significant digits), which are those LF_DEM's forces used.
            let n = Vec2::new(r[3], r[5]) / (r[3] * r[3] + r[5] * r[5]).sqrt();
            let h = r[6];
            let res = PairResistance::new(radii[i], radii[j], Singular::at(h, DELTA));
            let (ki, _) = PairBlocks::new(&res, n).apply(q[i], q[j]);
            let (fe_i, _) = strain_forces(&res, n);
            let ours = Vec2::new(g * fe_i[0] - ki[0], g * fe_i[1] - ki[1]);
            let theirs = -r[7] * n + Vec2::new(r[8], r[10]);
            scale = scale.max(theirs.norm());
            rel.push((ours - theirs).norm() / theirs.norm().max(1e-12));
            all_rel.push(((ours - theirs).norm(), theirs.norm(), h));
        }
        rel.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let med = rel[rel.len() / 2];
        let p99 = rel[(rel.len() * 99) / 100];
        println!(
            "strain {}: {} lubricated pairs, median relative difference {med:.2e}, 99th percentile {p99:.2e}, max {:.2e}; largest force {scale:.3}",
            par.strain,
            rel.len(),
            rel[rel.len() - 1]
        );
        assert!(rel.len() > 500);
        assert!(med < 1e-3, "median relative difference {med}");
        assert!(p99 < 1e-2, "99th percentile of the relative difference {p99}");
    }
    // Worst pairs by absolute difference, with their gaps (printed for the docs).
    all_rel.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    for (diff, f, h) in all_rel.iter().take(5) {
        println!("  |ΔF| = {diff:.3e} of |F| = {f:.3e} at gap {h:.4}");
    }
}

#[test]
fn contact_forces_equal_lfdem_on_its_configurations() {
    // Every contact: the normal contact force LF_DEM printed (spring + dashpot, positive =
    // compression) against ours at its printed gap and velocities, k_n = 1e4, t_r = 1e-3: the
    // spring `k_n (ρ/2)(−h)(ρ/2)` (k_n times the overlap length times ρ/2) plus the relaxation
    // dashpot's normal force. Sliding contacts (state 3) also pin the tangential dashpot: LF_DEM's
    // tangential contact force minus our dashpot's is the spring on the Coulomb cone,
    // |F_t,spring| = μ_f F_n,spring (μ_f = 1).
    use forcespace_suspension::dashpot::{affine_forcing, relaxation_resistance};
    let (par_text, int_text) = (data("par"), data("int"));
    let (lx, lz) = (header(&par_text, "Lx"), header(&par_text, "Lz"));
    let (kn, tr, mu_f) = (1e4, 1e-3, 1.0);
    for (par, int) in snapshots(&par_text).iter().zip(&snapshots(&int_text)) {
        let cell = Cell::lees_edwards(lx, lz, par.shear_disp / lz).unwrap();
        let g = par.gdot;
        let radii: Vec<f64> = par.rows.iter().map(|r| r[1]).collect();
        let x: Vec<Vec2> = par.rows.iter().map(|r| Vec2::new(r[2], r[4])).collect();
        let q: Vec<[f64; 3]> = par.rows.iter().map(|r| [r[5] - g * r[4], r[7], -r[9] + 0.5 * g]).collect();
        let (mut normal, mut cone, mut big) = (Vec::new(), Vec::new(), 0);
        for r in &int.rows {
            let (i, j, state) = (r[0] as usize, r[1] as usize, r[2]);
            if state == 0.0 {
                continue;
            }
            let (d, _) = cell.minimum_image(x[j] - x[i]);
            let n = Vec2::new(r[3], r[5]) / (r[3] * r[3] + r[5] * r[5]).sqrt();
            let h = r[6];
            let half = 0.5 * (radii[i] + radii[j]);
            let contact = forcespace_suspension::contact::forces(
                &forcespace_suspension::contact::Springs { kn, kt: 0.5 * kn, mu: mu_f },
                2.0 * half,
                h,
                Vec2::zeros(),
            );
            let spring_n = contact.0.fn_mag;
            let b = PairBlocks::new(&relaxation_resistance(radii[i], radii[j], kn, tr, DELTA), n);
            let (ki, _) = b.apply(q[i], q[j]);
            let (fe_i, _) = affine_forcing(&b, d);
            let dash_i = Vec2::new(g * fe_i[0] - ki[0], g * fe_i[1] - ki[1]);
            let dash_n = dash_i - dash_i.dot(&n) * n;
            // Force on i: −F_n n + F_t (the sample README's convention).
            normal.push(((spring_n - dash_i.dot(&n)) - r[11]).abs() / r[11].abs());
            if half > 1.3 {
                big += 1;
            }
            if state == 3.0 {
                let ft_lf = Vec2::new(r[12], r[14]);
                let spring_t = ft_lf - dash_n;
                cone.push((spring_t.norm() - mu_f * spring_n).abs() / (mu_f * spring_n));
            }
        }
        for v in [&mut normal, &mut cone] {
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        }
        let q = |v: &Vec<f64>, p: usize| v[(v.len() - 1) * p / 100];
        println!(
            "strain {}: {} contacts ({big} between large spheres): normal force relative difference median {:.1e}, \
                  max {:.1e}; {} sliding: Coulomb cone relative difference median {:.1e}, max {:.1e}",
            par.strain,
            normal.len(),
            q(&normal, 50),
            q(&normal, 100),
            cone.len(),
            q(&cone, 50),
            q(&cone, 100)
        );
        assert!(normal.len() > 100 && big > 5 && cone.len() >= 3);
        assert!(q(&normal, 100) < 1e-3, "normal contact force: worst relative difference {}", q(&normal, 100));
        assert!(
            q(&cone, 50) < 1e-3 && q(&cone, 99) < 1e-2,
            "sliding contacts off the cone: median {}, 99th percentile {}",
            q(&cone, 50),
            q(&cone, 99)
        );
    }
}

#[test]
fn stress_from_lfdem_state_equals_its_imposed_stress() {
    // Our stress formulas on LF_DEM's state: solvent γ̇ + lubrication stresslets (R_SE:E and
    // −R_SU·q at LF_DEM's velocities, printed gaps and normals, YM rotation term) + the virials
    // of LF_DEM's printed contact and repulsive forces, per area, ×6π → must give σ_xy = 10σ0.
    use forcespace_suspension::RotationStresslet;
    use forcespace_suspension::interaction::{PairEval, PairModel};
    use forcespace_suspension::pair::strain_stresslet;
    use forcespace_suspension::stress::virial;
    let (par_text, int_text) = (data("par"), data("int"));
    let (lx, lz) = (header(&par_text, "Lx"), header(&par_text, "Lz"));
    for (par, int) in snapshots(&par_text).iter().zip(&snapshots(&int_text)) {
        let cell = Cell::lees_edwards(lx, lz, par.shear_disp / lz).unwrap();
        let g = par.gdot;
        let radii: Vec<f64> = par.rows.iter().map(|r| r[1]).collect();
        let x: Vec<Vec2> = par.rows.iter().map(|r| Vec2::new(r[2], r[4])).collect();
        let q: Vec<[f64; 3]> = par.rows.iter().map(|r| [r[5] - g * r[4], r[7], -r[9] + 0.5 * g]).collect();
        let (mut hydro, mut contact, mut rep) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for r in &int.rows {
            let (i, j, state) = (r[0] as usize, r[1] as usize, r[2]);
            let (d, _) = cell.minimum_image(x[j] - x[i]);
            let n = Vec2::new(r[3], r[5]) / (r[3] * r[3] + r[5] * r[5]).sqrt();
            let add = |acc: &mut [f64; 3], s: [f64; 3]| (0..3).for_each(|c| acc[c] += s[c]);
            if state == 0.0 {
                let res = PairResistance::new(radii[i], radii[j], Singular::at(r[6], DELTA));
                let pe = PairEval {
                    model: PairModel::Lubrication,
                    d,
                    n,
                    h: r[6],
                    res,
                    se: strain_stresslet(&res, n),
                    ..Default::default()
                };
                add(&mut hydro, pe.hydro_stress(q[i], q[j], g, RotationStresslet::Ym));
            } else {
                let f_ij = r[11] * n - Vec2::new(r[12], r[14]);
                add(&mut contact, virial(d, f_ij).map(|v| -v));
            }
            add(&mut rep, virial(d, r[15] * n).map(|v| -v));
        }
        let s = 6.0 * std::f64::consts::PI / (lx * lz);
        let tot: Vec<f64> =
            (0..3).map(|c| s * (hydro[c] + contact[c] + rep[c]) + if c == 1 { g } else { 0.0 }).collect();
        println!(
            "strain {}: sigma_xy = {:.5} (hydro {:.4}, contact {:.4}, repulsion {:.4}, solvent {:.4}); P = {:.4}",
            par.strain,
            tot[1],
            s * hydro[1],
            s * contact[1],
            s * rep[1],
            g,
            -(tot[0] + tot[2]) / 2.0
        );
        assert!((tot[1] - 10.0).abs() < 1e-3, "sigma_xy from LF_DEM's state: {}", tot[1]);
    }
}

#[test]
fn torques_balance_on_lfdem_state() {
    // Torque balance on every particle of LF_DEM's state with our rotational resistances:
    // lubrication (pairs not in contact) and dashpot (contacts) torques from our blocks at
    // LF_DEM's velocities, + the springs' torques a_i (n × F_t,spring) with F_t,spring =
    // LF_DEM's tangential contact force − our tangential dashpot, + the one-body drag torque
    // −(4/3)a³(ω − Ω∞) = 0. LF_DEM prints no torques: this pins YC and the torque rows (YBᵀ).
    use forcespace_suspension::dashpot::{affine_forcing, relaxation_resistance};
    let (par_text, int_text) = (data("par"), data("int"));
    let (lx, lz) = (header(&par_text, "Lx"), header(&par_text, "Lz"));
    let (kn, tr) = (1e4, 1e-3);
    for (par, int) in snapshots(&par_text).iter().zip(&snapshots(&int_text)) {
        let cell = Cell::lees_edwards(lx, lz, par.shear_disp / lz).unwrap();
        let g = par.gdot;
        let radii: Vec<f64> = par.rows.iter().map(|r| r[1]).collect();
        let x: Vec<Vec2> = par.rows.iter().map(|r| Vec2::new(r[2], r[4])).collect();
        let q: Vec<[f64; 3]> = par.rows.iter().map(|r| [r[5] - g * r[4], r[7], -r[9] + 0.5 * g]).collect();
        let n = radii.len();
        let mut torque: Vec<f64> = (0..n).map(|k| -(4.0 / 3.0) * radii[k].powi(3) * q[k][2]).collect();
        let mut scale = vec![(4.0 / 3.0) * q.iter().map(|v| v[2].abs()).fold(0.0, f64::max); n];
        for r in &int.rows {
            let (i, j, state) = (r[0] as usize, r[1] as usize, r[2]);
            let (d, _) = cell.minimum_image(x[j] - x[i]);
            let nv = Vec2::new(r[3], r[5]) / (r[3] * r[3] + r[5] * r[5]).sqrt();
            let t = Vec2::new(-nv.y, nv.x);
            let (ti, tj, fi) = if state == 0.0 {
                let res = PairResistance::new(radii[i], radii[j], Singular::at(r[6], DELTA));
                let b = PairBlocks::new(&res, nv);
                let (ki, kj) = b.apply(q[i], q[j]);
                let (fe_i, fe_j) = strain_forces(&res, nv);
                (g * fe_i[2] - ki[2], g * fe_j[2] - kj[2], Vec2::zeros())
            } else {
                let b = PairBlocks::new(&relaxation_resistance(radii[i], radii[j], kn, tr, DELTA), nv);
                let (ki, kj) = b.apply(q[i], q[j]);
                let (fe_i, fe_j) = affine_forcing(&b, d);
                let dash_i = Vec2::new(g * fe_i[0] - ki[0], g * fe_i[1] - ki[1]);
                let spring_t = Vec2::new(r[12], r[14]) - (dash_i - dash_i.dot(&nv) * nv);
                (g * fe_i[2] - ki[2], g * fe_j[2] - kj[2], spring_t)
            };
            // Spring torques: T_i = a_i F_t·t, T_j = a_j F_t·t (F_t the tangential spring force on i).
            torque[i] += ti + radii[i] * fi.dot(&t);
            torque[j] += tj + radii[j] * fi.dot(&t);
            for (k, v) in [(i, ti.abs()), (j, tj.abs())] {
                scale[k] = scale[k].max(v).max(radii[k] * fi.norm());
            }
        }
        let mut rel: Vec<f64> = torque.iter().zip(&scale).map(|(t, s)| t.abs() / s.max(1e-12)).collect();
        rel.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "strain {}: torque imbalance / largest torque on the particle: median {:.1e}, 90% {:.1e}, max {:.1e}",
            par.strain,
            rel[n / 2],
            rel[n * 9 / 10],
            rel[n - 1]
        );
        // Limited by the printed digits of the velocities (as the force comparisons above).
        assert!(rel[n / 2] < 1e-3 && rel[n * 9 / 10] < 1e-2 && rel[n - 1] < 5e-2, "torques do not balance");
    }
}
