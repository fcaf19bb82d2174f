//! Numeric factorization + 3 solves of the simulator's resistance matrix: our 3×3-block
//! up-looking Cholesky against faer's scalar sparse Cholesky (simplicial and supernodal), on a
//! sheared state at φ = 0.78, σ = 10σ0 (faer with its scalar AMD, and supernodal with our block
//! AMD order expanded to the three unknowns of each particle).
//! `cargo run --release -p forcespace-suspension --example solver_compare -- N`
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use forcespace_cell::{Cell, CellList};
use forcespace_suspension::pair::PairBlocks;
use forcespace_suspension::resistance::{PairResistance, Singular};
use forcespace_suspension::solver::BlockSystem;
use forcespace_suspension::*;

fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(2000);
    let p = random_packing(n, 0.78, 1, 5e-3).unwrap();
    let mut params = Params::new(10.0);
    params.integrator = Integrator::Euler;
    params.stiffness = Stiffness::Fixed(1e4);
    let mut s = Simulation::new(params, initial_state(&p, 1e4), 0.01).unwrap();
    s.advance(f64::INFINITY, 200).unwrap();
    let st = s.state();
    let cell = Cell::lees_edwards(st.lx, st.ly, st.strain).unwrap();
    let r = &st.radii;
    let list = CellList::new(&cell, 2.0 * 1.4 * 1.25 + 0.15, &st.positions).unwrap();
    let pat: Vec<_> = list.pairs().into_iter().filter(|q| q.r < (r[q.i] + r[q.j]) * 1.25 + 0.15).collect();
    let pairs: Vec<(usize, usize)> = pat.iter().map(|q| (q.i.min(q.j), q.i.max(q.j))).collect();
    let tail = match std::env::var("DENSE_COLUMNS") {
        Ok(v) => forcespace_suspension::block_cholesky::DenseTail::Columns(v.parse().unwrap()),
        Err(_) => forcespace_suspension::block_cholesky::DenseTail::Auto,
    };
    let nd = std::env::var("ORDERING").map(|v| v == "nd").unwrap_or(false);
    let perm = nd.then(|| forcespace_suspension::ordering::nested_dissection(n, &pairs, &st.positions, 8));
    let t_sym = std::time::Instant::now();
    let mut sys = BlockSystem::with_ordering(n, &pairs, 3, tail, perm.as_deref()).unwrap();
    println!(
        "ordering {}: symbolic {:.2} ms, factor entries {}, dense tail {} block columns",
        if nd { "nested dissection" } else { "AMD" },
        t_sym.elapsed().as_secs_f64() * 1e3,
        sys.factor_nnz(),
        sys.dense_tail()
    );
    let mut sys_off =
        BlockSystem::with_dense_tail(n, &pairs, 3, forcespace_suspension::block_cholesky::DenseTail::Off).unwrap();
    let mut diag = vec![[[0.0; 3]; 3]; n];
    let mut off = vec![[[0.0; 3]; 3]; pairs.len()];
    for (k, &a) in r.iter().enumerate() {
        diag[k] = [[a, 0.0, 0.0], [0.0, a, 0.0], [0.0, 0.0, 4.0 / 3.0 * a * a * a]];
    }
    for (k, q) in pat.iter().enumerate() {
        let (i, j) = pairs[k];
        let d = if q.i == i { q.d } else { -q.d };
        let h = 2.0 * q.r / (r[i] + r[j]) - 2.0;
        if h > 0.5 {
            continue;
        }
        let b = PairBlocks::new(&PairResistance::new(r[i], r[j], Singular::at(h, 1e-3)), d / q.r);
        for a in 0..3 {
            for c in 0..3 {
                diag[i][a][c] += b.kii[a][c];
                diag[j][a][c] += b.kjj[a][c];
            }
        }
        off[k] = b.kij;
    }
    for sy in [&mut sys, &mut sys_off] {
        for (i, d) in diag.iter().enumerate() {
            sy.add_diag(i, &[[d[0][0], d[0][1], d[0][2]], [0.0, d[1][1], d[1][2]], [0.0, 0.0, d[2][2]]]);
        }
        for (k, b) in off.iter().enumerate() {
            sy.add_pair(k, b);
        }
    }
    let b: Vec<f64> = (0..9 * n).map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.5).collect();
    let reps = 50;
    let t = std::time::Instant::now();
    let mut x = b.clone();
    for _ in 0..reps {
        x.copy_from_slice(&b);
        sys.factor_solve(&mut x, 3).unwrap();
    }
    let t_block = t.elapsed().as_secs_f64() / reps as f64;
    let t = std::time::Instant::now();
    let mut x_off = b.clone();
    for _ in 0..reps {
        x_off.copy_from_slice(&b);
        sys_off.factor_solve(&mut x_off, 3).unwrap();
    }
    let t_off = t.elapsed().as_secs_f64() / reps as f64;
    let d_off: f64 = x.iter().zip(&x_off).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    println!(
        "N={n}: block with dense tail ({} block columns) {:.3} ms, all sparse {:.3} ms (ratio {:.2}); max |dx| {d_off:.1e}",
        sys.dense_tail(),
        t_block * 1e3,
        t_off * 1e3,
        t_off / t_block
    );
    // faer: upper triangle in CSC.
    let dim = 3 * n;
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); dim];
    for (p, &(i, j)) in pairs.iter().enumerate() {
        for a in 0..3 {
            for c in 0..3 {
                cols[3 * j + c].push((3 * i + a, off[p][a][c]));
            }
        }
    }
    for i in 0..n {
        for c in 0..3 {
            for a in 0..=c {
                cols[3 * i + c].push((3 * i + a, diag[i][a][c]));
            }
        }
    }
    let (mut cp, mut ri, mut v) = (vec![0usize], Vec::new(), Vec::new());
    for c in &mut cols {
        c.sort_by_key(|x| x.0);
        for &(rr, xx) in c.iter() {
            ri.push(rr);
            v.push(xx);
        }
        cp.push(ri.len());
    }
    let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &cp, None, &ri);
    // Our block ordering expanded to the scalar unknowns (3 per particle, in order).
    let bperm = sys.permutation();
    let fwd: Vec<usize> = bperm.iter().flat_map(|&o| [3 * o, 3 * o + 1, 3 * o + 2]).collect();
    let mut inv = vec![0usize; dim];
    for (new, &old) in fwd.iter().enumerate() {
        inv[old] = new;
    }
    let block_order = faer::perm::PermRef::new_checked(&fwd, &inv, dim);
    for (name, thr, ordering) in [
        ("simplicial", SupernodalThreshold::FORCE_SIMPLICIAL, SymmetricOrdering::Amd),
        ("supernodal", SupernodalThreshold::FORCE_SUPERNODAL, SymmetricOrdering::Amd),
        ("auto", SupernodalThreshold::AUTO, SymmetricOrdering::Amd),
        ("supernodal, block order", SupernodalThreshold::FORCE_SUPERNODAL, SymmetricOrdering::Custom(block_order)),
    ] {
        let sy = factorize_symbolic_cholesky(
            sym,
            Side::Upper,
            ordering,
            CholeskySymbolicParams { supernodal_flop_ratio_threshold: thr, ..Default::default() },
        )
        .unwrap();
        let req = sy
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(sy.solve_in_place_scratch::<f64>(3, Par::Seq));
        let mut buf = MemBuffer::new(req);
        let mut lv = vec![0.0; sy.len_val()];
        let a = SparseColMatRef::new(sym, &v);
        let t = std::time::Instant::now();
        let mut xr = b.clone();
        for _ in 0..reps {
            xr.copy_from_slice(&b);
            let llt = sy
                .factorize_numeric_llt(
                    &mut lv,
                    a,
                    Side::Upper,
                    Default::default(),
                    Par::Seq,
                    MemStack::new(&mut buf),
                    Default::default(),
                )
                .unwrap();
            llt.solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(&mut xr, dim, 3),
                Par::Seq,
                MemStack::new(&mut buf),
            );
        }
        let tf = t.elapsed().as_secs_f64() / reps as f64;
        let diff: f64 = x.iter().zip(&xr).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        println!(
            "N={n}: block {:.3} ms; faer {name} {:.3} ms (ratio {:.2}); max |dx| {diff:.1e}",
            t_block * 1e3,
            tf * 1e3,
            tf / t_block
        );
    }
}
