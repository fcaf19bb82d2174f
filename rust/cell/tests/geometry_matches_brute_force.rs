//! Property tests: the exact minimum image and the cell-list pair search agree with a brute-force
//! search over many images, on Lees–Edwards boxes with tilt up to ±0.5 Lx and on the strongly
//! skewed force-space box Γ(μ) for μ from 0.25 to 0.95 (docs/conventions.md).

use forcespace_cell::{Cell, CellList, Vec2, pairs_within_brute_force};
use proptest::prelude::*;

/// The force-space box at N1 = 0: columns Γx = (−σ, −σ/μ), Γy = (σ/μ, σ).
fn force_box(mu: f64, sigma: f64) -> Cell {
    Cell::from_gamma(Vec2::new(-sigma, -sigma / mu), Vec2::new(sigma / mu, sigma)).unwrap()
}

fn sheared_box(lx: f64, ly: f64, tilt: f64) -> Cell {
    Cell::new(Vec2::new(lx, 0.0), Vec2::new(tilt * lx, ly)).unwrap()
}

fn points_in(cell: &Cell, fr: &[(f64, f64)]) -> Vec<Vec2> {
    fr.iter().map(|&(s, t)| cell.to_cartesian(Vec2::new(s, t))).collect()
}

fn any_cell() -> impl Strategy<Value = Cell> {
    prop_oneof![
        (5.0f64..60.0, 5.0f64..60.0, -0.5f64..0.5).prop_map(|(lx, ly, t)| sheared_box(lx, ly, t)),
        (0.25f64..0.95).prop_map(|mu| force_box(mu, 15.0)),
    ]
}

fn assert_same_pairs(cell: &Cell, pts: &[Vec2], cutoff: f64) -> Result<(), TestCaseError> {
    let fast = CellList::new(cell, cutoff, pts).unwrap().pairs();
    let slow = pairs_within_brute_force(cell, pts, cutoff, 40);
    // Pairs exactly at the cut-off may round either way; exclude a 1e-9 band from the comparison.
    let near = |r: f64| (r - cutoff).abs() < 1e-9 * cutoff.max(1.0);
    let fast_set: Vec<_> = fast.iter().filter(|p| !near(p.r)).map(|p| (p.i, p.j)).collect();
    let slow_set: Vec<_> = slow.iter().filter(|p| !near(p.r)).map(|p| (p.i, p.j)).collect();
    prop_assert_eq!(&fast_set, &slow_set);
    for (p, q) in fast.iter().filter(|p| !near(p.r)).zip(slow.iter().filter(|p| !near(p.r))) {
        prop_assert!((p.r - q.r).abs() <= 1e-12 * q.r.max(1.0), "r {} vs {}", p.r, q.r);
        prop_assert!((p.d - q.d).norm() <= 1e-12 * q.r.max(1.0));
        // The offset reproduces the image: d = x_j − x_i + n_a a + n_b b.
        let d = pts[p.j] - pts[p.i] + p.offset[0] as f64 * cell.a() + p.offset[1] as f64 * cell.b();
        prop_assert!((d - p.d).norm() <= 1e-9 * cell.a().norm().max(cell.b().norm()));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn minimum_image_is_the_shortest_image(cell in any_cell(), s in -3.0f64..3.0, t in -3.0f64..3.0) {
        let d = cell.to_cartesian(Vec2::new(s, t));
        let (fast, off) = cell.minimum_image(d);
        let (slow, _) = cell.minimum_image_brute_force(d, 40).unwrap();
        prop_assert!((fast.norm() - slow.norm()).abs() <= 1e-12 * slow.norm().max(1.0),
            "fast {} slow {}", fast.norm(), slow.norm());
        let back = d + off[0] as f64 * cell.a() + off[1] as f64 * cell.b();
        prop_assert!((back - fast).norm() <= 1e-9 * (1.0 + d.norm()));
    }

    #[test]
    fn minimum_image_is_odd_even_at_ties(cell in any_cell(), s in -3.0f64..3.0, t in -3.0f64..3.0, half in 0usize..4) {
        // Random differences and differences exactly half a lattice vector away (ties).
        let f = match half { 0 => Vec2::new(s, t), 1 => Vec2::new(0.5, t), 2 => Vec2::new(s, 0.5), _ => Vec2::new(0.5, 0.5) };
        let d = cell.to_cartesian(f);
        let (a, _) = cell.minimum_image(d);
        let (b, _) = cell.minimum_image(-d);
        prop_assert!((a + b).norm() <= 1e-12 * (1.0 + a.norm()), "m(d) = {a:?}, m(-d) = {b:?}");
    }

    #[test]
    fn cell_list_pairs_equal_brute_force(
        cell in any_cell(),
        fr in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 2..60),
        frac_cut in 0.05f64..1.0,
    ) {
        let pts = points_in(&cell, &fr);
        assert_same_pairs(&cell, &pts, frac_cut * cell.max_cutoff())?;
    }

    #[test]
    fn unwrapped_points_give_the_same_pairs(
        cell in any_cell(),
        fr in prop::collection::vec((-2.0f64..3.0, -2.0f64..3.0), 2..40),
        frac_cut in 0.05f64..1.0,
    ) {
        let pts = points_in(&cell, &fr);
        assert_same_pairs(&cell, &pts, frac_cut * cell.max_cutoff())?;
    }

    #[test]
    fn wrap_lands_in_the_cell_by_a_lattice_shift(cell in any_cell(), s in -5.0f64..5.0, t in -5.0f64..5.0) {
        let r = cell.to_cartesian(Vec2::new(s, t));
        let (w, off) = cell.wrap(r);
        let f = cell.to_fractional(w);
        prop_assert!((0.0..1.0).contains(&f.x) && (0.0..1.0).contains(&f.y), "{:?}", f);
        let back = r + off[0] as f64 * cell.a() + off[1] as f64 * cell.b();
        prop_assert!((back - w).norm() <= 1e-9 * (1.0 + r.norm()));
        let (wb, offb) = cell.wrap_box(r);
        let fb = cell.to_fractional(wb);
        prop_assert!((0.0..1.0).contains(&fb.y));
        let along = wb.dot(&cell.a()) / cell.a().norm();
        prop_assert!(along >= 0.0 && along < cell.a().norm());
        let backb = r + offb[0] as f64 * cell.a() + offb[1] as f64 * cell.b();
        prop_assert!((backb - wb).norm() <= 1e-9 * (1.0 + r.norm()));
    }

    #[test]
    fn incremental_moves_keep_neighbours_exact(
        cell in any_cell(),
        fr in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 3..40),
        moves in prop::collection::vec((0usize..1000, -1.5f64..2.5, -1.5f64..2.5), 1..30),
        frac_cut in 0.1f64..1.0,
    ) {
        let mut pts = points_in(&cell, &fr);
        let cutoff = frac_cut * cell.max_cutoff();
        let mut list = CellList::new(&cell, cutoff, &pts).unwrap();
        for &(k, s, t) in &moves {
            let i = k % pts.len();
            let p = cell.to_cartesian(Vec2::new(s, t));
            pts[i] = p;
            list.move_point(i, p).unwrap();
            let got: Vec<usize> = list.neighbors(i).unwrap().iter()
                .filter(|q| (q.r - cutoff).abs() > 1e-9).map(|q| q.j).collect();
            let want: Vec<usize> = (0..pts.len())
                .filter(|&j| j != i)
                .filter(|&j| {
                    let r = cell.minimum_image_brute_force(pts[j] - p, 40).unwrap().0.norm();
                    r < cutoff && (r - cutoff).abs() > 1e-9
                })
                .collect();
            prop_assert_eq!(got, want);
        }
        let fresh = CellList::new(&cell, cutoff, &pts).unwrap().pairs();
        prop_assert_eq!(fresh.len(), list.pairs().len());
    }
}

#[test]
fn lees_edwards_offset_counts_boundary_crossings() {
    // Lx = Ly = 10, strain 0.3: Δ = 3. A particle just below y = Ly and one just above y = 0.
    let cell = Cell::lees_edwards(10.0, 10.0, 0.3).unwrap();
    assert!((cell.b().x - 3.0).abs() < 1e-12);
    let xi = Vec2::new(5.0, 9.5);
    let xj = Vec2::new(8.2, 0.5);
    let (d, off) = cell.minimum_image(xj - xi);
    // The image of j above the top is at (8.2 + 3, 10.5): d = (6.2, 1.0) wraps in x to (−3.8, 1.0).
    assert!((d - Vec2::new(-3.8, 1.0)).norm() < 1e-12, "{d:?}");
    assert_eq!(off[1], 1, "one crossing of the sheared boundary in +y");
    // Wrapping a particle that leaves through the top: re-enters at y − Ly, x − Δ.
    let (w, o) = cell.wrap_box(Vec2::new(2.0, 10.5));
    assert!((w - Vec2::new(9.0, 0.5)).norm() < 1e-12, "{w:?}");
    assert_eq!(o, [1, -1]);
}

#[test]
fn lees_edwards_strain_is_periodic_in_the_box() {
    let c1 = Cell::lees_edwards(12.0, 8.0, 0.25).unwrap();
    let c2 = Cell::lees_edwards(12.0, 8.0, 0.25 + 12.0 / 8.0).unwrap();
    assert!((c1.b() - c2.b()).norm() < 1e-12);
}

#[test]
fn invalid_cells_and_cutoffs_are_refused() {
    use forcespace_cell::CellError;
    assert!(matches!(Cell::new(Vec2::new(1.0, 0.0), Vec2::new(2.0, 0.0)), Err(CellError::ZeroArea { .. })));
    assert!(matches!(Cell::new(Vec2::new(f64::NAN, 0.0), Vec2::new(0.0, 1.0)), Err(CellError::NonFinite { .. })));
    assert!(matches!(Cell::lees_edwards(0.0, 1.0, 0.0), Err(CellError::NotPositive { .. })));
    assert!(matches!(Cell::lees_edwards(1.0, 1.0, f64::INFINITY), Err(CellError::NonFinite { .. })));
    let cell = Cell::lees_edwards(10.0, 10.0, 0.0).unwrap();
    let err = CellList::new(&cell, 5.1, &[Vec2::new(0.0, 0.0)]).unwrap_err();
    assert!(matches!(err, CellError::CutoffTooLarge { .. }));
    assert!(err.to_string().contains("cutoff"));
    assert!(matches!(CellList::new(&cell, -1.0, &[]), Err(CellError::NotPositive { .. })));
    assert!(matches!(CellList::new(&cell, 1.0, &[Vec2::new(f64::NAN, 0.0)]), Err(CellError::NonFinite { .. })));
}

#[test]
fn skewed_force_box_needs_more_than_rounding() {
    // μ = 0.9: rounding the fractional coordinates of Γx, Γy misses the nearest image for many
    // differences; the exact minimum image never does.
    let cell = force_box(0.9, 15.0);
    let mut naive_misses = 0;
    for a in -10..=10 {
        for b in -10..=10 {
            let d = cell.to_cartesian(Vec2::new(a as f64 / 20.0, b as f64 / 20.0));
            let s = cell.to_fractional(d);
            let naive = d - s.x.round() * cell.a() - s.y.round() * cell.b();
            let (exact, _) = cell.minimum_image(d);
            let (slow, _) = cell.minimum_image_brute_force(d, 40).unwrap();
            assert!((exact.norm() - slow.norm()).abs() < 1e-12);
            if naive.norm() > exact.norm() + 1e-6 {
                naive_misses += 1;
            }
        }
    }
    assert!(naive_misses > 100, "naive rounding missed only {naive_misses} of 441");
}

#[test]
fn reduction_terminates_on_ties() {
    // |u| = |v| and u·v = |u|²/2 (hexagonal lattice) and u·v = −|u|²/2: ties of the rounding.
    for b in [Vec2::new(0.5, 3f64.sqrt() / 2.0), Vec2::new(-0.5, 3f64.sqrt() / 2.0), Vec2::new(1.5, 1.0)] {
        let cell = Cell::new(Vec2::new(1.0, 0.0), b).unwrap();
        let (u, v) = cell.reduced_basis();
        assert!(u.norm() <= v.norm() + 1e-12);
        assert!(u.dot(&v).abs() <= 0.5 * u.norm_squared() + 1e-12);
        let d = Vec2::new(0.37, 0.81);
        let (fast, _) = cell.minimum_image(d);
        let (slow, _) = cell.minimum_image_brute_force(d, 10).unwrap();
        assert!((fast.norm() - slow.norm()).abs() < 1e-12);
    }
}
