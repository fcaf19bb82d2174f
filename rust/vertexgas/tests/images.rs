//! The image sum: boxes narrower than twice the potential's range (the supplement's literal box,
//! σ = 15 and h_CO = 10, at μ > 0.5), checked against a brute-force sum over a generous block of
//! images `a Γx + b Γy`; incremental energies and Metropolis costs consistent with it; the
//! minimum-image path unchanged where the range fits.

use forcespace_vertexgas::moves::{Domain, Resize, Shared, Translate};
use forcespace_vertexgas::neighbors::Bins;
use forcespace_vertexgas::rng::{Purpose, stream};
use forcespace_vertexgas::run::uniform_scaled;
use forcespace_vertexgas::state::{State, total_energy, total_energy_brute_images, total_energy_images};
use forcespace_vertexgas::{ForceBox, Potential, Settings, Shape, Simulation, SweepMode, VertexGasError, area};

/// Lobes a few height units wide, truncated at the supplement's h_CO = 10.
fn lobes(range: f64) -> Potential {
    Potential::new(
        Shape::AnisotropicGaussian { amplitude: 1.2, w1: 4.0, w2: 1.5, theta: 0.7 },
        Some(0.05),
        Some((range - 1.0, 3.0)),
        range,
    )
    .unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

/// Γx − Γy = σ(1 − 1/μ)(1, 1) is short near μ = 1: |a|, |b| ≤ 14 covers every image within
/// 10 + ρ at μ ≤ 0.9 (the shortest lattice vector there is ≈ 2.36 long, so |a| ≤ 6 suffices).
const BRUTE: i64 = 14;

#[test]
fn image_sum_equals_the_brute_force_sum_over_images() {
    let pot = lobes(10.0);
    for (k, mu) in [0.55, 0.7, 0.8, 0.9].into_iter().enumerate() {
        let bx = ForceBox::new(mu, 15.0).unwrap();
        assert!(bx.needs_images(10.0), "mu {mu}: max_range {}", bx.max_range());
        let st = State::from_scaled(bx.clone(), &uniform_scaled(40, k as u64 + 3, 0)).unwrap();
        let e = total_energy(&st.bx, &pot, &st.t);
        let e_serial = total_energy_images(&st.bx, &pot, &st.t, false);
        let brute = total_energy_brute_images(&st, &pot, BRUTE);
        // The brute force is converged in its block: a larger one adds nothing.
        assert_eq!(brute, total_energy_brute_images(&st, &pot, BRUTE + 4), "mu {mu}");
        assert!(close(e, brute, 1e-11), "mu {mu}: image sum {e} vs brute {brute}");
        assert_eq!(e.to_bits(), e_serial.to_bits(), "mu {mu}: threads change the sum");
        // The images matter here: the minimum image alone is different.
        let minimum = forcespace_vertexgas::state::total_energy_all_pairs(&st, &pot).unwrap();
        assert!((minimum - brute).abs() > 1e-3, "mu {mu}: test not sensitive to the images");
    }
}

#[test]
fn image_sum_equals_the_minimum_image_where_the_range_fits() {
    // Where the range fits (at most one image in reach) the image sum is the minimum image
    // up to rounding, and `total_energy` keeps the minimum-image path.
    let pot = lobes(4.5);
    for (k, mu) in [0.2, 0.35, 0.5].into_iter().enumerate() {
        let bx = ForceBox::new(mu, 15.0).unwrap();
        assert!(!bx.needs_images(4.5));
        let st = State::from_scaled(bx, &uniform_scaled(200, k as u64 + 11, 0)).unwrap();
        let e = total_energy(&st.bx, &pot, &st.t);
        let ei = total_energy_images(&st.bx, &pot, &st.t, true);
        let all = forcespace_vertexgas::state::total_energy_all_pairs(&st, &pot).unwrap();
        assert!(close(e, ei, 1e-11) && close(e, all, 1e-11), "mu {mu}: {e} {ei} {all}");
    }
}

/// A random box with the range below half its smallest width: with `images = true` the run is
/// bit for bit the minimum-image run (same energies, μ, acceptances), NVT and NPT, both sweeps.
#[test]
fn images_option_changes_no_bit_where_the_range_fits() {
    let mut s = stream(77, 0, Purpose::Chain, 0);
    use rand::RngExt;
    for k in 0..6u64 {
        let mu = 0.15 + 0.4 * s.random::<f64>();
        let bx = ForceBox::new(mu, 15.0).unwrap();
        let range = bx.max_range() * (0.3 + 0.5 * s.random::<f64>());
        let pot = lobes(range.max(1.5));
        let mode = if k % 2 == 0 { SweepMode::Checkerboard } else { SweepMode::Sequential };
        let base = Settings {
            mode,
            seed: k,
            step: 0.05,
            box_step: 0.002,
            box_every: if k < 3 { 0 } else { 2 },
            pressure: 1.0 / area(mu, 15.0),
            ..Settings::default()
        };
        let run = |images: bool| {
            let mut sim = Simulation::uniform(pot.clone(), Settings { images, ..base.clone() }, mu, 120).unwrap();
            let tr = sim.run(40, 1, false, u64::MAX, &mut |_| true);
            (tr, sim.state.t.clone())
        };
        let (a, ta) = run(false);
        let (b, tb) = run(true);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.energy), bits(&b.energy), "k {k}");
        assert_eq!(bits(&a.mu), bits(&b.mu), "k {k}");
        assert_eq!((a.translate_accepted, a.box_accepted), (b.translate_accepted, b.box_accepted));
        assert!(ta.iter().zip(&tb).all(|(p, q)| p.x.to_bits() == q.x.to_bits() && p.y.to_bits() == q.y.to_bits()));
        // no box of the run needed images (the comparison is about the fitting range)
        assert!(a.mu.iter().all(|m| !ForceBox::new(*m, 15.0).unwrap().needs_images(pot.range())));
    }
}

/// The cost of a vertex trial is λ ΔU of the brute-force image sum, so Metropolis accepts with
/// the right ratio; likewise a box trial's energy.
#[test]
fn metropolis_costs_are_the_brute_force_energy_differences() {
    let pot = lobes(10.0);
    let bx = ForceBox::new(0.75, 15.0).unwrap();
    let st = State::from_scaled(bx, &uniform_scaled(30, 5, 0)).unwrap();
    let u0 = total_energy_brute_images(&st, &pot, BRUTE);
    let mv = Translate::new(0.4);
    let images = st.bx.lattice_images(pot.range());
    let lambda = 0.7;
    let mut rng = stream(5, 0, Purpose::Sweep, 0);
    let mut checked = 0;
    for slot in 0..st.len() {
        // fresh bins and positions for each trial (an applied trial changes them)
        let bins = Bins::build(&st.bx, &st.t, pot.range() + 2.0 * mv.cap());
        let shared = Shared::new(&bins);
        let mut dom = Domain {
            bx: &st.bx,
            pot: &pot,
            bins: &bins,
            pos: &shared,
            id: 0,
            cell_of: None,
            lambda,
            pairs: 0,
            images: &images,
        };
        let mut m = mv.clone();
        if !m.propose(&dom, slot, &mut rng) {
            continue;
        }
        let c = m.cost(&mut dom);
        // the trial's new position, by applying it and reading it back
        m.apply(&mut dom);
        let mut moved = st.clone();
        moved.t[bins.item(slot)] = shared.get(slot);
        let du = total_energy_brute_images(&moved, &pot, BRUTE) - u0;
        assert!((c - lambda * du).abs() <= 1e-9 * du.abs().max(1.0), "slot {slot}: cost {c} vs λΔU {}", lambda * du);
        checked += 1;
    }
    assert!(checked > 20);
    // A box trial into another narrow box: its energy is the brute-force one of the affine state.
    let mut r = Resize::new(0.1);
    r.images = true;
    let s = Settings { images: true, ..Settings::default() };
    let mut sim = Simulation::new(pot.clone(), s, 0.75, &st.scaled()).unwrap();
    let mut tried = 0;
    for i in 0..40 {
        let mut rng = stream(9, i, Purpose::Box, 0);
        if r.propose(&sim.state, &pot, &mut rng) {
            let u = r.apply(&mut sim.state);
            assert!(close(u, total_energy_brute_images(&sim.state, &pot, BRUTE), 1e-11));
            tried += 1;
        }
    }
    assert!(tried > 30);
}

#[test]
fn incremental_energy_equals_the_image_sum_in_a_narrow_box() {
    let pot = lobes(10.0);
    for (mode, box_every) in [
        (SweepMode::Sequential, 0),
        (SweepMode::Checkerboard, 0),
        (SweepMode::Sequential, 1),
        (SweepMode::Checkerboard, 2),
    ] {
        let s = Settings {
            mode,
            box_every,
            seed: 3,
            step: 0.3,
            box_step: 0.02,
            pressure: 1.0 / area(0.75, 15.0),
            images: true,
            ..Settings::default()
        };
        let mut sim = Simulation::uniform(pot.clone(), s, 0.75, 50).unwrap();
        let tr = sim.run(60, 10, false, u64::MAX, &mut |_| true);
        let acc = tr.translate_accepted as f64 / tr.translate_attempted as f64;
        assert!(acc > 0.05 && acc < 0.99, "{mode:?}: acceptance {acc}");
        if box_every > 0 {
            assert!(tr.box_accepted > 0, "{mode:?}: no box move accepted");
        }
        assert!(tr.mu.iter().any(|m| ForceBox::new(*m, 15.0).unwrap().needs_images(10.0)));
        let brute = total_energy_brute_images(&sim.state, &pot, BRUTE);
        assert!(close(sim.energy(), brute, 1e-9), "{mode:?}: incremental {} vs brute {brute}", sim.energy());
    }
}

#[test]
fn narrow_boxes_are_refused_clearly_without_images_and_when_unaffordable() {
    let pot = lobes(10.0);
    let e = Simulation::uniform(pot.clone(), Settings::default(), 0.8, 10).unwrap_err();
    assert!(matches!(e, VertexGasError::RangeTooLarge { .. }), "{e}");
    let s = Settings { images: true, ..Settings::default() };
    assert!(Simulation::uniform(pot.clone(), s.clone(), 0.8, 10).is_ok());
    // μ → 1: the area goes to 0 and the images within reach grow without bound.
    let e = Simulation::uniform(pot, s, 0.999, 10).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, VertexGasError::TooManyImages { .. }), "{msg}");
    assert!(msg.contains("images") && msg.contains("mu = 0.999") && msg.contains("1024"), "{msg}");
}
