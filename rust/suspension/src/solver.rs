//! The sparse symmetric positive definite resistance system `R_FU q = b` (spec §2), in a fixed
//! 3×3-block pattern, factorized `LLᵀ` by the block sparse Cholesky of
//! [`crate::block_cholesky`] below [`SUPERNODAL_FROM_N`] particles and by faer's supernodal
//! Cholesky ([`crate::supernodal`]) from there on ([`Backend`]; both in the same block AMD
//! order).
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
//!
//! Factorization reuse (issue 20 item 2): the factor stays valid for its own values after the
//! values change ([`BlockSystem::has_factor`]), and [`BlockSystem::pcg_solve`] solves the
//! current values by conjugate gradients preconditioned with that (possibly stale) factor;
//! [`BlockSystem::apply`] is the block matrix product it needs.

use crate::block_cholesky::{Block, BlockCholesky, DenseTail};
use crate::pcg::{PcgFailure, pcg};
pub use crate::supernodal::SUPERNODAL_FROM_N;
use crate::supernodal::Supernodal;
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

/// Which sparse Cholesky factorizes a [`BlockSystem`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// The 3×3-block up-looking Cholesky ([`crate::block_cholesky`]) with its dense tail.
    Block(DenseTail),
    /// faer's supernodal Cholesky ([`crate::supernodal`]).
    Supernodal,
}

impl Backend {
    /// The faster one for `n` particles (measured; [`crate::supernodal`]): the block Cholesky
    /// below [`SUPERNODAL_FROM_N`], the supernodal one from there on.
    pub fn for_size(n: usize) -> Backend {
        if n >= SUPERNODAL_FROM_N { Backend::Supernodal } else { Backend::Block(DenseTail::Auto) }
    }
}

enum Factor {
    Block(BlockCholesky),
    Supernodal(Supernodal),
}

/// The pattern, the values and the reusable factorization.
pub struct BlockSystem {
    n: usize,
    /// Diagonal blocks (symmetric, both triangles stored).
    diag: Vec<Block>,
    /// Per pattern pair `(i, j)`: the block with rows of i, columns of j.
    off: Vec<Block>,
    /// The pattern pairs `(i, j)` of `off`.
    pairs: Vec<(usize, usize)>,
    chol: Factor,
    /// The elimination order, `perm[new] = old` (particles).
    order: Vec<usize>,
    max_rhs: usize,
    /// Whether `chol` holds a successful factorization (of earlier or current values).
    factored: bool,
}

impl BlockSystem {
    /// Pattern for `n` particles and the pattern pairs `(i, j)`, `i < j` (each once, any order);
    /// `max_rhs` right-hand sides per solve at most; factorized by the backend measured
    /// faster at this size ([`Backend::for_size`]).
    pub fn new(n: usize, pairs: &[(usize, usize)], max_rhs: usize) -> Result<BlockSystem, SolverError> {
        Self::with_backend(n, pairs, max_rhs, Backend::for_size(n))
    }

    /// [`BlockSystem::new`] with a choice of the factorization.
    pub fn with_backend(
        n: usize,
        pairs: &[(usize, usize)],
        max_rhs: usize,
        backend: Backend,
    ) -> Result<BlockSystem, SolverError> {
        match backend {
            Backend::Block(tail) => Self::with_dense_tail(n, pairs, max_rhs, tail),
            Backend::Supernodal => {
                let order = BlockCholesky::amd_order(n, pairs).map_err(SolverError::Symbolic)?;
                let f = Supernodal::new(n, pairs, &order, max_rhs).map_err(SolverError::Symbolic)?;
                Ok(Self::from_factor(n, pairs, max_rhs, Factor::Supernodal(f), order))
            }
        }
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
        let order = chol.permutation().to_vec();
        Ok(Self::from_factor(n, pairs, max_rhs, Factor::Block(chol), order))
    }

    fn from_factor(n: usize, pairs: &[(usize, usize)], max_rhs: usize, chol: Factor, order: Vec<usize>) -> BlockSystem {
        BlockSystem {
            n,
            diag: vec![[[0.0; 3]; 3]; n],
            off: vec![[[0.0; 3]; 3]; pairs.len()],
            pairs: pairs.to_vec(),
            chol,
            order,
            max_rhs,
            factored: false,
        }
    }

    /// Which factorization this system uses.
    pub fn backend(&self) -> &'static str {
        match self.chol {
            Factor::Block(_) => "block",
            Factor::Supernodal(_) => "supernodal",
        }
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
        match &self.chol {
            Factor::Block(c) => 9 * c.factor_blocks() - 3 * self.n,
            Factor::Supernodal(s) => s.factor_nnz(),
        }
    }

    /// Block columns of the dense trailing block of the block factor (0: none, and for the
    /// supernodal backend).
    pub fn dense_tail(&self) -> usize {
        match &self.chol {
            Factor::Block(c) => c.dense_tail().0,
            Factor::Supernodal(_) => 0,
        }
    }

    /// The factor's elimination order, `perm[new] = old` (particle indices).
    pub fn permutation(&self) -> &[usize] {
        &self.order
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
        self.factor_on(None)
    }

    /// [`BlockSystem::factor`] on a thread pool (`None`: sequential); bitwise the same factor
    /// for any number of threads ([`BlockCholesky::factor_on`]; the supernodal backend is
    /// sequential).
    pub fn factor_on(&mut self, pool: Option<&rayon::ThreadPool>) -> Result<(), SolverError> {
        self.factored = false;
        match &mut self.chol {
            Factor::Block(c) => c.factor_on(&self.diag, &self.off, pool),
            Factor::Supernodal(s) => s.factor(&self.diag, &self.off),
        }
        .map_err(|particle| SolverError::NotPositiveDefinite { particle })?;
        self.factored = true;
        Ok(())
    }

    /// Whether a factorization (of the current values or of earlier ones, since
    /// [`BlockSystem::clear`] and the `add_*` calls do not touch it) is held: what
    /// [`BlockSystem::pcg_solve`] preconditions with. False for a new pattern, after a failed
    /// factorization and after [`BlockSystem::discard_factor`].
    pub fn has_factor(&self) -> bool {
        self.factored
    }

    /// Forgets the held factorization (the next solve must factorize).
    pub fn discard_factor(&mut self) {
        self.factored = false;
    }

    /// `y = R x` with the current values, for the `k` column-major vectors of `x` (length
    /// `3n·k`, component `c` of particle `i` of column `r` at `r·3n + 3i + c`); `y` has the same
    /// layout and is overwritten. Units: those of the values (for R_FU: forces from
    /// velocities). Sequential, in pattern order: bitwise reproducible.
    pub fn apply(&self, x: &[f64], y: &mut [f64], k: usize) {
        let dim = 3 * self.n;
        assert!(x.len() == dim * k && y.len() == dim * k, "apply: x and y must hold k columns of 3n");
        for r in 0..k {
            let (xc, yc) = (&x[r * dim..(r + 1) * dim], &mut y[r * dim..(r + 1) * dim]);
            for (i, d) in self.diag.iter().enumerate() {
                let xi = [xc[3 * i], xc[3 * i + 1], xc[3 * i + 2]];
                for a in 0..3 {
                    yc[3 * i + a] = d[a][0] * xi[0] + d[a][1] * xi[1] + d[a][2] * xi[2];
                }
            }
        }
        // One pass over the pair blocks for all columns.
        for (o, &(i, j)) in self.off.iter().zip(&self.pairs) {
            for r in 0..k {
                let (bi, bj) = (r * dim + 3 * i, r * dim + 3 * j);
                let xi = [x[bi], x[bi + 1], x[bi + 2]];
                let xj = [x[bj], x[bj + 1], x[bj + 2]];
                // y_i += O x_j, y_j += Oᵀ x_i.
                for a in 0..3 {
                    y[bi + a] += o[a][0] * xj[0] + o[a][1] * xj[1] + o[a][2] * xj[2];
                    y[bj + a] += o[0][a] * xi[0] + o[1][a] * xi[1] + o[2][a] * xi[2];
                }
            }
        }
    }

    /// Solves the current values `R x = b` for the `k ≤ max_rhs` column-major right-hand sides
    /// `b` (layout of [`BlockSystem::apply`]) by conjugate gradients preconditioned with the
    /// held factorization ([`BlockSystem::has_factor`]; possibly of earlier values), all
    /// columns together ([`crate::pcg::pcg`]): from the initial guess in `x` (a column whose
    /// guess is worse than zero starts from zero), until every column has `|R x − b| ≤ rel_tol
    /// |b|` (relative, dimensionless; `b = 0`: `x = 0`), at most `max_iter` iterations (one
    /// triangular solve pair for all columns and one product each). Returns the iterations
    /// (0: the guess was good enough), or why it did not converge (the last iterate in `x`).
    /// Panics if no factorization is held (a programming error). Sequential: bitwise
    /// reproducible.
    pub fn pcg_solve(
        &self,
        b: &[f64],
        x: &mut [f64],
        k: usize,
        rel_tol: f64,
        max_iter: usize,
    ) -> Result<usize, PcgFailure> {
        assert!(self.factored, "pcg_solve needs a factorization");
        assert!(k <= self.max_rhs && b.len() == 3 * self.n * k);
        pcg(|v, out, k| self.apply(v, out, k), |v, k| self.triangular_solves(v, k), b, x, k, rel_tol, max_iter)
    }

    /// Solves in place, with the last factorization, the `k` right-hand sides stored
    /// column-major in `rhs` (length `3n·k`, `k ≤ max_rhs`).
    pub fn solve(&self, rhs: &mut [f64], k: usize) {
        assert!(k <= self.max_rhs && rhs.len() == 3 * self.n * k);
        self.triangular_solves(rhs, k);
    }

    fn triangular_solves(&self, rhs: &mut [f64], k: usize) {
        match &self.chol {
            Factor::Block(c) => c.solve_in_place(rhs, k),
            Factor::Supernodal(s) => s.solve_in_place(rhs, k),
        }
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

    fn filled(n: usize, pairs: &[(usize, usize)], diag: &[Block], off: &[Block], k: usize) -> BlockSystem {
        filled_with(Backend::for_size(n), n, pairs, diag, off, k)
    }

    fn filled_with(
        backend: Backend,
        n: usize,
        pairs: &[(usize, usize)],
        diag: &[Block],
        off: &[Block],
        k: usize,
    ) -> BlockSystem {
        let mut sys = BlockSystem::with_backend(n, pairs, k, backend).unwrap();
        for (i, d) in diag.iter().enumerate() {
            sys.add_diag(i, d);
        }
        for (p, b) in off.iter().enumerate() {
            sys.add_pair(p, b);
        }
        sys
    }

    /// Largest relative residual `|R x − b|/|b|` over the columns.
    fn residual(sys: &BlockSystem, x: &[f64], b: &[f64], k: usize) -> f64 {
        let mut y = vec![0.0; b.len()];
        sys.apply(x, &mut y, k);
        let dim = b.len() / k;
        (0..k)
            .map(|c| {
                let r = c * dim..(c + 1) * dim;
                let rn: f64 = r.clone().map(|i| (y[i] - b[i]).powi(2)).sum::<f64>().sqrt();
                rn / r.map(|i| b[i] * b[i]).sum::<f64>().sqrt()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn apply_is_the_matrix_the_factorization_inverts() {
        let (pairs, diag, off) = random_system(120, 400, 31);
        let mut sys = filled(120, &pairs, &diag, &off, 3);
        let mut rng = Pcg64::seed_from_u64(3);
        let b: Vec<f64> = (0..9 * 120).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut x = b.clone();
        sys.factor_solve(&mut x, 3).unwrap();
        assert!(residual(&sys, &x, &b, 3) < 1e-13);
    }

    #[test]
    fn pcg_with_the_exact_factor_converges_in_one_iteration() {
        let (pairs, diag, off) = random_system(300, 900, 11);
        let mut sys = filled(300, &pairs, &diag, &off, 3);
        sys.factor().unwrap();
        let mut rng = Pcg64::seed_from_u64(5);
        let mut b: Vec<f64> = (0..9 * 300).map(|_| rng.random_range(-1.0..1.0)).collect();
        // A zero column is solved by zero.
        b[900..1800].iter_mut().for_each(|v| *v = 0.0);
        let mut x = vec![0.0; b.len()];
        assert_eq!(sys.pcg_solve(&b, &mut x, 3, 1e-12, 10), Ok(1));
        assert!(residual(&sys, &x[..900], &b[..900], 1) <= 1e-12);
        assert!(x[900..1800].iter().all(|&v| v == 0.0));
        // From the solution itself: nothing to do.
        let mut y = x.clone();
        assert_eq!(sys.pcg_solve(&b, &mut y, 3, 1e-12, 10), Ok(0));
        assert_eq!(x, y);
    }

    #[test]
    fn pcg_with_a_perturbed_matrix_factor_converges_to_the_direct_solution() {
        let n = 400;
        let (pairs, diag, off) = random_system(n, 3000, 21);
        let mut rng = Pcg64::seed_from_u64(8);
        // The factor of a matrix perturbed by up to 3% per entry (symmetric, still SPD).
        let pert = |m: &Block, rng: &mut Pcg64, sym: bool| {
            let mut o = *m;
            for a in 0..3 {
                for c in 0..3 {
                    if !sym || c >= a {
                        o[a][c] *= 1.0 + rng.random_range(-0.03..0.03);
                    }
                }
            }
            if sym {
                for a in 0..3 {
                    for c in 0..a {
                        o[a][c] = o[c][a];
                    }
                }
            }
            o
        };
        let diag_p: Vec<Block> = diag.iter().map(|d| pert(d, &mut rng, true)).collect();
        let off_p: Vec<Block> = off.iter().map(|o| pert(o, &mut rng, false)).collect();
        let mut sys = filled(n, &pairs, &diag_p, &off_p, 3);
        sys.factor().unwrap();
        // The current values: the unperturbed matrix (the factor stays the perturbed one's).
        sys.clear();
        for (i, d) in diag.iter().enumerate() {
            sys.add_diag(i, d);
        }
        for (p, b) in off.iter().enumerate() {
            sys.add_pair(p, b);
        }
        assert!(sys.has_factor());
        let b: Vec<f64> = (0..9 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let tol = 1e-10;
        let mut x = vec![0.0; b.len()];
        let it = sys.pcg_solve(&b, &mut x, 3, tol, 50).unwrap();
        assert!((2..=10).contains(&it), "{it} iterations");
        assert!(residual(&sys, &x, &b, 3) <= tol);
        let mut xd = b.clone();
        faer_solve(n, &pairs, &diag, &off, &mut xd, 3);
        let e = rel_diff(&x, &xd);
        assert!(e < 100.0 * tol, "relative difference to the direct solve {e:e}");
        // Reproducible bit for bit.
        let mut x2 = vec![0.0; b.len()];
        assert_eq!(sys.pcg_solve(&b, &mut x2, 3, tol, 50), Ok(it));
        assert_eq!(x, x2);
        // Too few iterations: reported, not hidden.
        let mut x3 = vec![0.0; b.len()];
        match sys.pcg_solve(&b, &mut x3, 3, 1e-14, 1) {
            Err(PcgFailure::NotConverged { iterations: 1, residual }) => assert!(residual > 1e-14),
            other => panic!("expected NotConverged, got {other:?}"),
        }
        // A new factorization of the current values: one iteration again.
        sys.factor().unwrap();
        let mut x4 = vec![0.0; b.len()];
        assert_eq!(sys.pcg_solve(&b, &mut x4, 3, tol, 50), Ok(1));
        sys.discard_factor();
        assert!(!sys.has_factor());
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
    fn the_supernodal_backend_solves_what_the_block_one_solves() {
        for (seed, &(n, m)) in [(12usize, 40usize), (200, 700), (400, 3000)].iter().enumerate() {
            let (pairs, diag, off) = random_system(n, m, 90 + seed as u64);
            let mut rng = Pcg64::seed_from_u64(17 + seed as u64);
            let b: Vec<f64> = (0..3 * n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut xr = b.clone();
            faer_solve(n, &pairs, &diag, &off, &mut xr, 3);
            let mut sn = filled_with(Backend::Supernodal, n, &pairs, &diag, &off, 3);
            let bl = filled_with(Backend::Block(DenseTail::Auto), n, &pairs, &diag, &off, 3);
            assert_eq!(sn.backend(), "supernodal");
            // The same elimination order as the block factor.
            assert_eq!(sn.permutation(), bl.permutation());
            let mut x = b.clone();
            sn.factor_solve(&mut x, 3).unwrap();
            let e = rel_diff(&x, &xr);
            assert!(e < 1e-12, "n={n}: relative difference to faer's simplicial solve {e:e}");
            assert!(residual(&sn, &x, &b, 3) < 1e-12);
            // Bitwise reproducible: a second factorization of the same values.
            let mut x2 = b.clone();
            sn.factor_solve(&mut x2, 3).unwrap();
            assert_eq!(x, x2);
            // Its factor preconditions conjugate gradients exactly: one iteration.
            let mut y = vec![0.0; b.len()];
            assert_eq!(sn.pcg_solve(&b, &mut y, 3, 1e-11, 10), Ok(1));
        }
    }

    #[test]
    fn the_backend_by_size_is_the_block_one_below_the_crossover() {
        assert_eq!(Backend::for_size(2000), Backend::Block(DenseTail::Auto));
        assert_eq!(Backend::for_size(SUPERNODAL_FROM_N - 1), Backend::Block(DenseTail::Auto));
        assert_eq!(Backend::for_size(SUPERNODAL_FROM_N), Backend::Supernodal);
        let (pairs, _, _) = random_system(50, 100, 3);
        assert_eq!(BlockSystem::new(50, &pairs, 1).unwrap().backend(), "block");
    }

    #[test]
    fn a_negative_pivot_names_its_particle_in_either_backend() {
        // Particles 0-1-3 coupled and positive definite; particle 2 alone with a negative pivot:
        // whatever the order, the only pivot that fails is particle 2's.
        let pairs = [(0, 1), (1, 3)];
        let eye = [[4.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 4.0]];
        let coupling = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for backend in [Backend::Supernodal, Backend::Block(DenseTail::Off), Backend::Block(DenseTail::Columns(4))] {
            let mut sys = BlockSystem::with_backend(4, &pairs, 1, backend).unwrap();
            for i in [0, 1, 3] {
                sys.add_diag(i, &eye);
            }
            sys.add_diag(2, &[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
            sys.add_pair(0, &coupling);
            sys.add_pair(1, &coupling);
            let mut b = vec![1.0; 12];
            assert_eq!(
                sys.factor_solve(&mut b, 1),
                Err(SolverError::NotPositiveDefinite { particle: 2 }),
                "{backend:?}"
            );
        }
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
