//! The compiled potential table and the hard wall: the table reproduces a bilinear V2 exactly,
//! interpolates the analytic hard core and Fermi factor within the stated bound, and the engine
//! keeps its guarantees with it (incremental = all-pairs energy, identical runs for any thread
//! count, the wall excludes pairs and keeps energies finite).

use forcespace_cell::Vec2;
use forcespace_vertexgas::potential::V_CAP;
use forcespace_vertexgas::state::total_energy_all_pairs;
use forcespace_vertexgas::{Potential, Settings, Shape, Simulation, SweepMode, Table, area, default_levels};

/// Away from the edge of the V2 table's support (|h_x|, |h_y| = 2.4), where the exact V2 jumps to
/// 0 and the compiled table ramps over one cell of its level (documented).
fn off_edge(h: Vec2) -> bool {
    let m = h.x.abs().max(h.y.abs());
    !(m > 2.4 - 0.1 && m < 2.4 + 0.1)
}

fn points(n: usize, r: f64, seed: u64) -> Vec<Vec2> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| Vec2::new((2.0 * u() - 1.0) * r, (2.0 * u() - 1.0) * r)).collect()
}

/// A symmetric anisotropic V2 table on nodes −2.4 … 2.4 (spacing 0.24, as the pipeline's g2).
fn v2_table() -> Table {
    let n = 21;
    let d = 0.24;
    let x0 = -d * (n - 1) as f64 / 2.0;
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (x0 + i as f64 * d, x0 + j as f64 * d);
            v[i * n + j] = -2.0 * (-(x * x + 3.0 * y * y + x * y)).exp() + 0.3 * (x * y).sin().powi(2);
        }
    }
    Table::new(x0, d, n, x0, d, n, v).unwrap()
}

#[test]
fn compiled_bilinear_table_reproduces_the_table_exactly() {
    let pot = Potential::new(Shape::Table(v2_table()), None, None, 3.0).unwrap();
    let fast = pot.compile(&default_levels(3.0)).unwrap();
    let mut worst: f64 = 0.0;
    for h in points(200_000, 3.2, 1).into_iter().filter(|h| off_edge(*h)) {
        worst = worst.max((fast.eval(h) - pot.eval(h)).abs());
    }
    assert!(worst <= 1e-12, "max |compiled - exact| = {worst}");
}

#[test]
fn compiled_hard_core_and_cutoff_stay_within_the_interpolation_bound() {
    // The paper's form: V2 table + hard core h_HC = 0.02 (Eq. 22) + Fermi cut-off (Eq. 23).
    let pot = Potential::new(Shape::Table(v2_table()), Some(0.02), Some((2.5, 3.0)), 3.0).unwrap();
    let fast = pot.compile(&default_levels(3.0)).unwrap();
    let inner = fast.compiled().unwrap().inner();
    assert!((inner - (0.2 + std::f64::consts::SQRT_2 * 0.01)).abs() < 1e-12);
    let mut worst: f64 = 0.0;
    for h in points(200_000, 3.2, 2).into_iter().filter(|h| off_edge(*h)) {
        let (a, b) = (fast.eval(h), pot.eval(h));
        if h.norm() < inner {
            assert_eq!(a, b, "the exact form is used inside the inner radius");
        }
        worst = worst.max((a - b).abs());
    }
    // Bound: (dx²/8)·max|∂²(F·(V2 + V_HC))| over the cells of each level; the Fermi factor's
    // curvature k²/4 = 2.25 on |V| ≲ 2.3 at dx = 0.025 gives 4e-4, the core's 6 h_HC²/r⁴ at
    // r = 0.21 on dx = 0.01 gives 1e-4.
    assert!(worst <= 1e-3, "max |compiled - exact| = {worst}");
}

#[test]
fn the_wall_excludes_pairs_inside_it_and_nothing_else() {
    let pot = Potential::new(Shape::Gaussian { amplitude: -1.0, width: 0.5 }, None, None, 2.0).unwrap();
    let walled = pot.clone().with_wall(0.1).unwrap().compile(&default_levels(2.0)).unwrap();
    for h in points(50_000, 2.2, 3) {
        let r = h.norm();
        let w = walled.eval(h);
        if r < 0.1 {
            assert_eq!(w, V_CAP);
        } else {
            // (dx²/8)·max|∂²V| = (0.025²/8)·(1/w²)·|V| ≤ 3.2e-4 on the second level.
            assert!((w - pot.eval(h)).abs() < 3.2e-4, "r = {r}: {w} vs {}", pot.eval(h));
        }
    }
    assert!(pot.clone().with_wall(2.5).is_err(), "a wall beyond the range is refused");
}

fn walled_settings(seed: u64) -> Settings {
    Settings { seed, step: 0.05, box_step: 0.01, pressure: 1.0 / area(0.45, 15.0), ..Settings::default() }
}

fn walled_potential() -> Potential {
    Potential::new(Shape::Table(v2_table()), None, Some((2.5, 3.0)), 3.0)
        .unwrap()
        .with_wall(0.05)
        .unwrap()
        .compile(&default_levels(3.0))
        .unwrap()
}

#[test]
fn incremental_energy_equals_all_pairs_with_the_compiled_walled_potential() {
    for mode in [SweepMode::Checkerboard, SweepMode::Sequential] {
        let mut sim = Simulation::uniform(walled_potential(), walled_settings(4), 0.45, 500).unwrap();
        sim.run(20, 20, false, u64::MAX, &mut |_| true);
        let mut sim = Simulation::new(
            walled_potential(),
            Settings { mode, ..walled_settings(5) },
            sim.state.bx.mu(),
            &sim.state.scaled(),
        )
        .unwrap();
        let e0 = sim.energy();
        assert!(e0 < 1e6, "20 sweeps remove the overlaps of the random start: U = {e0}");
        let tr = sim.run(200, 50, false, u64::MAX, &mut |_| true);
        assert!(tr.box_accepted > 0 && tr.pairs > 0);
        let brute = total_energy_all_pairs(&sim.state, sim.potential()).unwrap();
        assert!((sim.energy() - brute).abs() <= 1e-9 * brute.abs().max(1.0), "{mode:?}: {} vs {brute}", sim.energy());
        assert!(sim.energy() < 1e6, "no pair enters the wall: U = {}", sim.energy());
    }
}

#[test]
fn compiled_runs_are_identical_for_any_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = Simulation::uniform(walled_potential(), walled_settings(9), 0.3, 1500).unwrap();
            let tr = sim.run(30, 5, false, u64::MAX, &mut |_| true);
            (tr, sim.state.scaled())
        })
    };
    let (a, sa) = run(1);
    let (b, sb) = run(2);
    let (c, sc) = run(3);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert_eq!(a, c);
    assert_eq!(sa, sc);
}

/// `Potential::sum_delta` (the hot loop's form) is bit for bit the loop over `Potential::eval`:
/// exact, compiled (every level, the inner exact disc, beyond the range) and walled potentials.
#[test]
fn sum_delta_is_bit_identical_to_the_loop_over_eval() {
    let analytic = Potential::new(
        Shape::AnisotropicGaussian { amplitude: -2.0, w1: 0.15, w2: 0.06, theta: 0.6 },
        Some(0.02),
        Some((8.0, 3.0)),
        10.0,
    )
    .unwrap();
    let table = Potential::new(Shape::Table(v2_table()), Some(0.02), Some((2.5, 3.0)), 3.0).unwrap();
    let pots = [
        analytic.compile(&default_levels(10.0)).unwrap(),
        table.compile(&default_levels(3.0)).unwrap(),
        table.compile(&[(3.0, 0.05)]).unwrap(),
        table.clone().with_wall(0.05).unwrap(),
        table.compile(&default_levels(3.0)).unwrap().with_wall(0.05).unwrap(),
        analytic,
        table,
    ];
    for (k, pot) in pots.iter().enumerate() {
        let r = pot.range() * 1.05;
        for (s, scale) in [(1u64, 1.0), (2, 0.1), (3, 0.02)] {
            let h: Vec<Vec2> = points(4000, r * scale, 10 * k as u64 + s);
            let (hx, hy): (Vec<f64>, Vec<f64>) = h.iter().map(|p| (p.x, p.y)).unzip();
            for d in [Vec2::new(0.013, -0.007), Vec2::new(-0.05, 0.03), Vec2::new(0.0, 0.0)] {
                let mut want = 0.0;
                for p in &h {
                    want += pot.eval(*p - d) - pot.eval(*p);
                }
                let got = pot.sum_delta(&hx, &hy, d);
                assert_eq!(got.to_bits(), want.to_bits(), "potential {k}, scale {scale}, d {d:?}: {got} vs {want}");
            }
        }
    }
}
