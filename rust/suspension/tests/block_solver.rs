//! The block sparse Cholesky of the resistance system (`solver::BlockSystem`) against a dense
//! Cholesky (nalgebra) of the same matrix, on real simulator configurations: sheared dense
//! states with contacts (gaps down to the regularisation δ), the pattern including pairs within
//! a skin that carry zero blocks, three right-hand sides at once. (Random SPD block systems
//! against faer's sparse Cholesky: unit tests in src/solver.rs.)

use forcespace_cell::{Cell, CellList};
use forcespace_suspension::pair::PairBlocks;
use forcespace_suspension::resistance::{PairResistance, Singular};
use forcespace_suspension::solver::BlockSystem;
use forcespace_suspension::*;
use nalgebra::{DMatrix, DVector};

#[test]
fn block_cholesky_equals_dense_cholesky_on_simulator_matrices() {
    for (seed, phi) in [(3u64, 0.78), (4, 0.80)] {
        let p = random_packing(120, phi, seed, 5e-3).unwrap();
        let params = Params::new(10.0);
        let mut s = Simulation::new(params.clone(), initial_state(&p, initial_kn(&params)), 0.01).unwrap();
        s.advance(f64::INFINITY, 300).unwrap();
        let st = s.state();
        let n = st.positions.len();
        let cell = Cell::lees_edwards(st.lx, st.ly, st.strain).unwrap();
        let list = CellList::new(&cell, 3.5, &st.positions).unwrap();
        let r = &st.radii;
        // Pattern: h < h_max + skin; blocks only for h ≤ h_max (as in the simulator).
        let pat: Vec<_> = list.pairs().into_iter().filter(|q| 2.0 * q.r / (r[q.i] + r[q.j]) - 2.0 < 0.9).collect();
        let pairs: Vec<(usize, usize)> = pat.iter().map(|q| (q.i.min(q.j), q.i.max(q.j))).collect();
        let mut sys = BlockSystem::new(n, &pairs, 3).unwrap();
        let mut m = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for (k, &a) in r.iter().enumerate() {
            let dg = [a, a, 4.0 / 3.0 * a * a * a];
            sys.add_diag(k, &[[dg[0], 0.0, 0.0], [0.0, dg[1], 0.0], [0.0, 0.0, dg[2]]]);
            for c in 0..3 {
                m[(3 * k + c, 3 * k + c)] += dg[c];
            }
        }
        let (mut active, mut hmin) = (0, f64::INFINITY);
        for (k, q) in pat.iter().enumerate() {
            let (i, j) = pairs[k];
            let d = if q.i == i { q.d } else { -q.d };
            let h = 2.0 * q.r / (r[i] + r[j]) - 2.0;
            if h > 0.5 {
                continue;
            }
            active += 1;
            hmin = hmin.min(h);
            let b = PairBlocks::new(&PairResistance::new(r[i], r[j], Singular::at(h, 1e-3)), d / q.r);
            sys.add_diag(i, &b.kii);
            sys.add_diag(j, &b.kjj);
            sys.add_pair(k, &b.kij);
            for a in 0..3 {
                for c in 0..3 {
                    m[(3 * i + a, 3 * i + c)] += b.kii[a][c];
                    m[(3 * j + a, 3 * j + c)] += b.kjj[a][c];
                    m[(3 * i + a, 3 * j + c)] += b.kij[a][c];
                    m[(3 * j + c, 3 * i + a)] += b.kij[a][c];
                }
            }
        }
        assert!(active > n && active < pairs.len(), "{active} active of {} pattern pairs", pairs.len());
        assert!(hmin < 0.0, "contacts present (smallest gap {hmin})");
        let chol = m.clone().cholesky().expect("dense Cholesky");
        let dim = 3 * n;
        let mut rhs: Vec<f64> = (0..3 * dim).map(|t| ((t * 7919) % 1000) as f64 / 500.0 - 1.0).collect();
        let b = rhs.clone();
        sys.factor_solve(&mut rhs, 3).unwrap();
        for col in 0..3 {
            let x = DVector::from_column_slice(&rhs[col * dim..(col + 1) * dim]);
            let bc = DVector::from_column_slice(&b[col * dim..(col + 1) * dim]);
            let xr = chol.solve(&bc);
            let diff = (&x - &xr).norm() / xr.norm();
            let res = (&m * &x - &bc).norm() / bc.norm();
            assert!(diff < 1e-12, "phi={phi} column {col}: relative difference {diff:e}");
            assert!(res < 1e-12, "phi={phi} column {col}: relative residual {res:e}");
        }
    }
}
