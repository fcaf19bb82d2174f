//! The sparse symmetric positive definite resistance system `R_FU q = b` (spec §2), in a fixed
//! 3×3-block pattern, factorized by faer's sparse Cholesky (LLᵀ).
//!
//! The block pattern is built once per pair set ([`BlockSystem::new`]): the upper triangle in
//! compressed columns, one diagonal block per particle and one full 3×3 block per pattern pair
//! `i < j` (rows of i, columns of j). The symbolic analysis (AMD ordering, elimination tree) is
//! computed there and reused by every numeric factorization ([`BlockSystem::factor_solve`])
//! until the pattern changes. Pairs of the pattern that do not interact at a given step simply
//! carry zero blocks. Sequential (`Par::Seq`): results are bitwise reproducible.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// The pattern, the values and the reusable factorization workspace.
pub struct BlockSystem {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Per pattern pair: slot of row `3i` in columns `3j, 3j+1, 3j+2` (rows 3i+1, 3i+2 follow).
    pair_pos: Vec<[usize; 3]>,
    /// Per particle: start of its diagonal block in its three columns.
    diag_pos: Vec<[usize; 3]>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    buffer: MemBuffer,
    max_rhs: usize,
}

impl BlockSystem {
    /// Pattern for `n` particles and the pattern pairs `(i, j)`, `i < j` (each once, any order);
    /// `max_rhs` right-hand sides per solve at most.
    pub fn new(n: usize, pairs: &[(usize, usize)], max_rhs: usize) -> Result<BlockSystem, String> {
        let mut lower: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
        for (p, &(i, j)) in pairs.iter().enumerate() {
            debug_assert!(i < j && j < n);
            lower[j].push((i, p));
        }
        for l in &mut lower {
            l.sort_unstable();
        }
        let dim = 3 * n;
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        let mut pair_pos = vec![[0usize; 3]; pairs.len()];
        let mut diag_pos = vec![[0usize; 3]; n];
        col_ptr.push(0);
        for j in 0..n {
            for b in 0..3 {
                for &(i, p) in &lower[j] {
                    pair_pos[p][b] = row_idx.len();
                    row_idx.extend_from_slice(&[3 * i, 3 * i + 1, 3 * i + 2]);
                }
                diag_pos[j][b] = row_idx.len();
                for a in 0..=b {
                    row_idx.push(3 * j + a);
                }
                col_ptr.push(row_idx.len());
            }
        }
        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(
            sym,
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                // The factor of a 2D contact network is very sparse: the simplicial kernel is
                // several times faster than the supernodal one here (benches/suspension_step).
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            },
        )
        .map_err(|e| format!("symbolic Cholesky failed: {e:?}"))?;
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(max_rhs, Par::Seq));
        let l_values = vec![0.0; symbolic.len_val()];
        let nnz = row_idx.len();
        Ok(BlockSystem {
            n,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            pair_pos,
            diag_pos,
            symbolic,
            l_values,
            buffer: MemBuffer::new(req),
            max_rhs,
        })
    }

    /// Number of particles.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries of the upper triangle.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Entries of the Cholesky factor.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Sets every value to zero.
    pub fn clear(&mut self) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Adds the 3×3 block `m` (rows of i, columns of j) of pattern pair `p = (i, j)`.
    pub fn add_pair(&mut self, p: usize, m: &[[f64; 3]; 3]) {
        let pos = self.pair_pos[p];
        for b in 0..3 {
            for a in 0..3 {
                self.values[pos[b] + a] += m[a][b];
            }
        }
    }

    /// Adds the upper triangle of the symmetric 3×3 block `m` to the diagonal block of `i`.
    pub fn add_diag(&mut self, i: usize, m: &[[f64; 3]; 3]) {
        let pos = self.diag_pos[i];
        for b in 0..3 {
            for a in 0..=b {
                self.values[pos[b] + a] += m[a][b];
            }
        }
    }

    /// Numeric factorization of the current values, then solves in place the `k` right-hand
    /// sides stored column-major in `rhs` (length `3n·k`, `k ≤ max_rhs`).
    pub fn factor_solve(&mut self, rhs: &mut [f64], k: usize) -> Result<(), String> {
        assert!(k <= self.max_rhs && rhs.len() == 3 * self.n * k);
        let dim = 3 * self.n;
        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(sym, &self.values);
        let stack = MemStack::new(&mut self.buffer);
        let llt = self
            .symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Upper,
                Default::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
        let x = MatMut::from_column_major_slice_mut(rhs, dim, k);
        llt.solve_in_place_with_conj(Conj::No, x, Par::Seq, MemStack::new(&mut self.buffer));
        Ok(())
    }
}
