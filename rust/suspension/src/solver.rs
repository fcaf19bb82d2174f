//! The sparse symmetric positive definite resistance system `R_FU q = b` (spec §2), in a fixed
//! 3×3-block pattern, factorized `LLᵀ` by the block sparse Cholesky of
//! [`crate::block_cholesky`].
//!
//! The block pattern is built once per pair set ([`BlockSystem::new`]): one diagonal block per
//! particle and one full 3×3 block per pattern pair `i < j` (rows of i, columns of j). The
//! symbolic analysis (AMD ordering of the particle graph, elimination tree, factor pattern) is
//! computed there and reused by every numeric factorization ([`BlockSystem::factor_solve`])
//! until the pattern changes. Pairs of the pattern that do not interact at a given step simply
//! carry zero blocks. Sequential: results are bitwise reproducible. faer's scalar sparse
//! Cholesky, used before, is kept as the reference of the tests (factorization + solves were
//! 2.7–3.6× slower with it at N = 500–2000:
//! docs/simulator.md, Speed).

use crate::block_cholesky::{Block, BlockCholesky, DenseTail};
use thiserror::Error;

/// Why the block system could not be analysed or factorized.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SolverError {
    /// The symbolic analysis (ordering, elimination tree) failed.
    #[error("symbolic analysis failed: {0}")]
    Symbolic(String),
    /// A pivot block is not numerically positive definite.
    #[error("matrix not positive definite (pivot block of particle {particle})")]
    NotPositiveDefinite {
        /// The particle whose pivot block failed.
        particle: usize,
    },
}

/// The pattern, the values and the reusable factorization.
pub struct BlockSystem {
    n: usize,
    /// Diagonal blocks (symmetric, both triangles stored).
    diag: Vec<Block>,
    /// Per pattern pair `(i, j)`: the block with rows of i, columns of j.
    off: Vec<Block>,
    chol: BlockCholesky,
    max_rhs: usize,
}

impl BlockSystem {
    /// Pattern for `n` particles and the pattern pairs `(i, j)`, `i < j` (each once, any order);
    /// `max_rhs` right-hand sides per solve at most.
    pub fn new(n: usize, pairs: &[(usize, usize)], max_rhs: usize) -> Result<BlockSystem, SolverError> {
        Self::with_dense_tail(n, pairs, max_rhs, DenseTail::Auto)
    }

    /// [`BlockSystem::new`] with a choice of the dense trailing block of the factor.
    pub fn with_dense_tail(
        n: usize,
        pairs: &[(usize, usize)],
        max_rhs: usize,
        tail: DenseTail,
    ) -> Result<BlockSystem, SolverError> {
        Self::with_ordering(n, pairs, max_rhs, tail, None)
    }

    /// [`BlockSystem::with_dense_tail`] with a given elimination order (`perm[new] = old`;
    /// `None`: AMD).
    pub fn with_ordering(
        n: usize,
        pairs: &[(usize, usize)],
        max_rhs: usize,
        tail: DenseTail,
        perm: Option<&[usize]>,
    ) -> Result<BlockSystem, SolverError> {
        let chol = BlockCholesky::with_ordering(n, pairs, tail, perm).map_err(SolverError::Symbolic)?;
        Ok(BlockSystem { n, diag: vec![[[0.0; 3]; 3]; n], off: vec![[[0.0; 3]; 3]; pairs.len()], chol, max_rhs })
    }

    /// Number of particles.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries of the upper triangle (9 per pair block, 6 per diagonal block).
    pub fn nnz(&self) -> usize {
        9 * self.off.len() + 6 * self.n
    }

    /// Entries of the Cholesky factor (lower triangle: 9 per off-diagonal block, 6 per
    /// diagonal block).
    pub fn factor_nnz(&self) -> usize {
        9 * self.chol.factor_blocks() - 3 * self.n
    }

    /// Block columns of the dense trailing block of the factor (0: none).
    pub fn dense_tail(&self) -> usize {
        self.chol.dense_tail().0
    }

    /// Sets every value to zero.
    pub fn clear(&mut self) {
        self.diag.iter_mut().for_each(|b| *b = [[0.0; 3]; 3]);
        self.off.iter_mut().for_each(|b| *b = [[0.0; 3]; 3]);
    }

    /// Adds the 3×3 block `m` (rows of i, columns of j) of pattern pair `p = (i, j)`.
    pub fn add_pair(&mut self, p: usize, m: &[[f64; 3]; 3]) {
        let o = &mut self.off[p];
        for a in 0..3 {
            for b in 0..3 {
                o[a][b] += m[a][b];
            }
        }
    }

    /// Adds the upper triangle of the symmetric 3×3 block `m` to the diagonal block of `i`
    /// (mirrored into the lower triangle).
    pub fn add_diag(&mut self, i: usize, m: &[[f64; 3]; 3]) {
        let d = &mut self.diag[i];
        for b in 0..3 {
            for a in 0..=b {
                d[a][b] += m[a][b];
                if a != b {
                    d[b][a] += m[a][b];
                }
            }
        }
    }

    /// Numeric factorization of the current values (reused by [`BlockSystem::solve`] until the
    /// values change). A pivot block that is not positive definite is an error naming the
    /// particle.
    pub fn factor(&mut self) -> Result<(), SolverError> {
        self.chol.factor(&self.diag, &self.off).map_err(|particle| SolverError::NotPositiveDefinite { particle })
    }

    /// Solves in place, with the last factorization, the `k` right-hand sides stored
    /// column-major in `rhs` (length `3n·k`, `k ≤ max_rhs`).
    pub fn solve(&self, rhs: &mut [f64], k: usize) {
        assert!(k <= self.max_rhs && rhs.len() == 3 * self.n * k);
        self.chol.solve_in_place(rhs, k);
    }

    /// [`BlockSystem::factor`], then [`BlockSystem::solve`].
    pub fn factor_solve(&mut self, rhs: &mut [f64], k: usize) -> Result<(), SolverError> {
        self.factor()?;
        self.solve(rhs, k);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::cholesky::{CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky};
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
    use faer::{Conj, MatMut, Par, Side};
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    /// Reference: faer's scalar sparse Cholesky of the same matrix (upper triangle in CSC).
    fn faer_solve(n: usize, pairs: &[(usize, usize)], diag: &[Block], off: &[Block], rhs: &mut [f64], k: usize) {
        let dim = 3 * n;
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); dim];
        for (p, &(i, j)) in pairs.iter().enumerate() {
            for a in 0..3 {
                for b in 0..3 {
                    cols[3 * j + b].push((3 * i + a, off[p][a][b]));
                }
            }
        }
        for i in 0..n {
            for b in 0..3 {
                for a in 0..=b {
                    cols[3 * i + b].push((3 * i + a, diag[i][a][b]));
                }
            }
        }
        let (mut cp, mut ri, mut v) = (vec![0usize], Vec::new(), Vec::new());
        for c in &mut cols {
            c.sort_by_key(|x| x.0);
            for &(r, x) in c.iter() {
                ri.push(r);
                v.push(x);
            }
            cp.push(ri.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &cp, None, &ri);
        let s =
            factorize_symbolic_cholesky(sym, Side::Upper, SymmetricOrdering::Amd, CholeskySymbolicParams::default())
                .unwrap();
        let req = s
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(s.solve_in_place_scratch::<f64>(k, Par::Seq));
        let mut buf = MemBuffer::new(req);
        let mut lv = vec![0.0; s.len_val()];
        let a = SparseColMatRef::new(sym, &v);
        let llt = s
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
            MatMut::from_column_major_slice_mut(rhs, dim, k),
            Par::Seq,
            MemStack::new(&mut buf),
        );
    }

    /// Random SPD block system: random pair blocks on a random graph, diagonal blocks made
    /// dominant.
    fn random_system(n: usize, npairs: usize, seed: u64) -> (Vec<(usize, usize)>, Vec<Block>, Vec<Block>) {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut set = std::collections::BTreeSet::new();
        while set.len() < npairs {
            let i = rng.random_range(0..n);
            let j = rng.random_range(0..n);
            if i != j {
                set.insert((i.min(j), i.max(j)));
            }
        }
        let pairs: Vec<(usize, usize)> = set.into_iter().collect();
        let mut off = Vec::new();
        let mut rowsum = vec![0.0f64; 3 * n];
        for &(i, j) in &pairs {
            let mut b = [[0.0; 3]; 3];
            for a in 0..3 {
                for c in 0..3 {
                    b[a][c] = rng.random_range(-1.0f64..1.0);
                    rowsum[3 * i + a] += b[a][c].abs();
                    rowsum[3 * j + c] += b[a][c].abs();
                }
            }
            off.push(b);
        }
        let mut diag = Vec::new();
        for i in 0..n {
            let mut d = [[0.0; 3]; 3];
            for a in 0..3 {
                for c in a + 1..3 {
                    let x: f64 = rng.random_range(-0.5..0.5);
                    d[a][c] = x;
                    d[c][a] = x;
                    rowsum[3 * i + a] += x.abs();
                    rowsum[3 * i + c] += x.abs();
                }
            }
            for a in 0..3 {
                d[a][a] = rowsum[3 * i + a] + rng.random_range(1e-3..1.0);
            }
            diag.push(d);
        }
        (pairs, diag, off)
    }

    fn rel_diff(x: &[f64], y: &[f64]) -> f64 {
        let d: f64 = x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        d / y.iter().map(|a| a * a).sum::<f64>().sqrt()
    }

    #[test]
    fn block_cholesky_equals_faer_on_random_spd_systems() {
        for (seed, &(n, m)) in
            [(1usize, 0usize), (2, 1), (7, 12), (60, 150), (300, 900), (400, 3000)].iter().enumerate()
        {
            let (pairs, diag, off) = random_system(n, m, seed as u64);
            let mut sys = BlockSystem::new(n, &pairs, 3).unwrap();
            for (i, d) in diag.iter().enumerate() {
                sys.add_diag(i, d);
            }
            for (p, b) in off.iter().enumerate() {
                sys.add_pair(p, b);
            }
            let mut rng = Pcg64::seed_from_u64(100 + seed as u64);
            let b: Vec<f64> = (0..9 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut x = b.clone();
            sys.factor_solve(&mut x, 3).unwrap();
            let mut xr = b.clone();
            faer_solve(n, &pairs, &diag, &off, &mut xr, 3);
            let e = rel_diff(&x, &xr);
            assert!(e < 1e-12, "n={n} pairs={m}: relative difference {e:e}");
        }
    }

    #[test]
    fn dense_trailing_block_gives_the_same_solution() {
        for (seed, &(n, m)) in [(12usize, 40usize), (200, 700), (400, 3000)].iter().enumerate() {
            let (pairs, diag, off) = random_system(n, m, 50 + seed as u64);
            let mut rng = Pcg64::seed_from_u64(7 + seed as u64);
            let b: Vec<f64> = (0..3 * n * 4).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut xr = b.clone();
            faer_solve(n, &pairs, &diag, &off, &mut xr, 4);
            for tail in [
                DenseTail::Off,
                DenseTail::Auto,
                DenseTail::Columns(1),
                DenseTail::Columns(7),
                DenseTail::Columns(n / 2),
                DenseTail::Columns(n),
            ] {
                let mut sys = BlockSystem::with_dense_tail(n, &pairs, 4, tail).unwrap();
                for (i, d) in diag.iter().enumerate() {
                    sys.add_diag(i, d);
                }
                for (p, blk) in off.iter().enumerate() {
                    sys.add_pair(p, blk);
                }
                let mut x = b.clone();
                sys.factor_solve(&mut x, 4).unwrap();
                let e = rel_diff(&x, &xr);
                assert!(e < 1e-12, "n={n} {tail:?} (dense {}): relative difference {e:e}", sys.dense_tail());
            }
        }
    }

    #[test]
    fn not_positive_definite_in_the_dense_block_names_a_particle() {
        let mut sys = BlockSystem::with_dense_tail(2, &[(0, 1)], 1, DenseTail::Columns(2)).unwrap();
        sys.add_diag(0, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        sys.add_diag(1, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        sys.add_pair(0, &[[2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
        let mut b = vec![1.0; 6];
        assert!(
            matches!(sys.factor_solve(&mut b, 1), Err(SolverError::NotPositiveDefinite { particle }) if particle < 2)
        );
    }

    #[test]
    fn not_positive_definite_is_an_error() {
        let mut sys = BlockSystem::new(2, &[(0, 1)], 1).unwrap();
        sys.add_diag(0, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        sys.add_diag(1, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        sys.add_pair(0, &[[2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
        let mut b = vec![1.0; 6];
        assert!(sys.factor_solve(&mut b, 1).is_err());
    }
}
