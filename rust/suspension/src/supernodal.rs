//! faer's supernodal sparse Cholesky `A = L Lᵀ` of the 3×3-block system (issue 35): the
//! factorization [`crate::solver::BlockSystem`] uses from [`SUPERNODAL_FROM_N`] particles on.
//!
//! The block Cholesky of [`crate::block_cholesky`] (up-looking rows of 3×3 block kernels, the
//! dense trailing block on faer's dense Cholesky) is the faster one up to a few thousand
//! particles; faer's supernodal factorization (dense BLAS-3 kernels on the supernodes' fronts)
//! overtakes it as the fronts grow. Measured with `--example solver_compare` on a sheared
//! state at φ = 0.78, σ = 10σ0 (factorization + three solves, one core, other jobs stopped;
//! docs/simulator.md, "Speed"): block / supernodal 0.58 / 1.06 ms at N = 500, 4.9 / 6.0 ms at
//! N = 2000, 14.3 / 15.2 ms at N = 4000, 46.9 / 41.1 ms at N = 8000. In a simulation step the
//! supernodal factor's solves cost more (its supernodes store 27% more entries: 2.07M against
//! 1.63M at N = 8000), so the whole step gains less: `--example steps_per_second -- N 0.76 10
//! S implicit 1e4` ran 18.9 / 19.3 and 17.8 / 18.2 steps/s at N = 8000 (block / supernodal,
//! alternated) and 6.3 / 7.4 at N = 16000.
//!
//! Both factorizations eliminate in the same order: the block AMD order of the particle graph
//! ([`crate::block_cholesky::BlockCholesky::amd_order`]), each particle's three unknowns in a
//! row. faer permutes and factorizes the scalar upper triangle in compressed columns, whose
//! pattern (and the slot of every block entry in it) is fixed here once per pattern.
//! Sequential (`Par::Seq`): the factor is bitwise reproducible and the same for any thread
//! count of the simulation. Its rounding differs from the block factor's (the sums run in
//! another order): a run that crosses [`SUPERNODAL_FROM_N`] changes at rounding level.

use crate::block_cholesky::Block;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::perm::PermRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Mutex;

/// Particles from which [`crate::solver::BlockSystem::new`] factorizes with faer's supernodal
/// Cholesky instead of the block Cholesky: where a whole simulation step is measured no
/// slower with it (+2% at N = 8000, +17% at 16 000; module docs).
pub const SUPERNODAL_FROM_N: usize = 8000;

/// The scalar pattern, the slots of the blocks in it, and faer's symbolic and numeric factor.
pub struct Supernodal {
    dim: usize,
    /// Upper triangle of A in compressed columns (rows ascending per column).
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Per particle `i`: the slots of its diagonal block's upper entries `(a, b)`, `a ≤ b`, in
    /// the order (0,0), (0,1), (0,2), (1,1), (1,2), (2,2).
    diag_slot: Vec<[usize; 6]>,
    /// Per pattern pair `p = (i, j)`, `i < j`: the slot of entry `(3i + a, 3j + b)` at `3a + b`.
    off_slot: Vec<[usize; 9]>,
    /// `perm[new] = old`, scalar unknowns.
    fwd: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    scratch: MemBuffer,
    /// The solves' workspace (behind a lock so that a solve takes `&self`, as the block
    /// factor's does; never contended: the solves are sequential).
    solve_scratch: Mutex<MemBuffer>,
    max_rhs: usize,
}

impl Supernodal {
    /// Pattern of `n` particles with the pattern pairs `(i, j)`, `i < j`, eliminated in the
    /// block order `order` (`order[new] = old`, particle indices; a permutation of `0..n`),
    /// for up to `max_rhs` right-hand sides per solve.
    pub fn new(n: usize, pairs: &[(usize, usize)], order: &[usize], max_rhs: usize) -> Result<Supernodal, String> {
        if order.len() != n {
            return Err(format!("order: {} entries for {n} particles", order.len()));
        }
        let dim = 3 * n;
        // (row, source) per column: source 0..6 a diagonal entry, 6 + 9p + 3a + b a pair entry.
        let mut cols: Vec<Vec<(usize, usize)>> = vec![Vec::new(); dim];
        for i in 0..n {
            let mut k = 0;
            for a in 0..3 {
                for b in a..3 {
                    cols[3 * i + b].push((3 * i + a, 6 * i + k));
                    k += 1;
                }
            }
        }
        let diag_sources = 6 * n;
        for (p, &(i, j)) in pairs.iter().enumerate() {
            if !(i < j && j < n) {
                return Err(format!("pair {p} = ({i}, {j}): need i < j < n = {n}"));
            }
            for a in 0..3 {
                for b in 0..3 {
                    cols[3 * j + b].push((3 * i + a, diag_sources + 9 * p + 3 * a + b));
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::with_capacity(diag_sources + 9 * pairs.len());
        let mut diag_slot = vec![[0usize; 6]; n];
        let mut off_slot = vec![[0usize; 9]; pairs.len()];
        col_ptr.push(0);
        for c in &mut cols {
            c.sort_unstable();
            for &(row, src) in c.iter() {
                let slot = row_idx.len();
                if src < diag_sources {
                    diag_slot[src / 6][src % 6] = slot;
                } else {
                    off_slot[(src - diag_sources) / 9][(src - diag_sources) % 9] = slot;
                }
                row_idx.push(row);
            }
            col_ptr.push(row_idx.len());
        }
        let fwd: Vec<usize> = order.iter().flat_map(|&o| [3 * o, 3 * o + 1, 3 * o + 2]).collect();
        let mut inv = vec![usize::MAX; dim];
        for (new, &old) in fwd.iter().enumerate() {
            if old >= dim || inv[old] != usize::MAX {
                return Err("order: not a permutation of the particles".into());
            }
            inv[old] = new;
        }
        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(
            sym,
            Side::Upper,
            SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, dim)),
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| format!("symbolic analysis failed: {e:?}"))?;
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let solve_req = symbolic.solve_in_place_scratch::<f64>(max_rhs.max(1), Par::Seq);
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(Supernodal {
            dim,
            values: vec![0.0; row_idx.len()],
            col_ptr,
            row_idx,
            diag_slot,
            off_slot,
            fwd,
            symbolic,
            l_values,
            scratch: MemBuffer::new(req),
            solve_scratch: Mutex::new(MemBuffer::new(solve_req)),
            max_rhs: max_rhs.max(1),
        })
    }

    /// Entries of the factor `L` (lower triangle, diagonal included).
    pub fn factor_nnz(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Numeric factorization of the block values: `diag[i]` the diagonal block of particle `i`
    /// (symmetric; its upper triangle is read), `off[p]` the block of pattern pair `p = (i, j)`
    /// with rows of i and columns of j. A pivot that is not positive is an error naming its
    /// particle (`Err(particle)`).
    pub fn factor(&mut self, diag: &[Block], off: &[Block]) -> Result<(), usize> {
        for (d, s) in diag.iter().zip(&self.diag_slot) {
            let mut k = 0;
            for a in 0..3 {
                for b in a..3 {
                    self.values[s[k]] = d[a][b];
                    k += 1;
                }
            }
        }
        for (o, s) in off.iter().zip(&self.off_slot) {
            for a in 0..3 {
                for b in 0..3 {
                    self.values[s[3 * a + b]] = o[a][b];
                }
            }
        }
        let sym = SymbolicSparseColMatRef::new_checked(self.dim, self.dim, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(sym, &self.values);
        match self.symbolic.factorize_numeric_llt(
            &mut self.l_values,
            a,
            Side::Upper,
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut self.scratch),
            Default::default(),
        ) {
            Ok(_) => Ok(()),
            // faer factorizes the permuted matrix: its pivot index is in the elimination order.
            Err(LltError::NonPositivePivot { index }) => Err(self.fwd[index.min(self.dim - 1)] / 3),
        }
    }

    /// Solves in place, with the last factorization, the `k` right-hand sides stored
    /// column-major in `rhs` (length `3n·k`, component `c` of particle `i` of column `r` at
    /// `r·3n + 3i + c`; `k` at most the `max_rhs` of [`Supernodal::new`]).
    pub fn solve_in_place(&self, rhs: &mut [f64], k: usize) {
        assert!(k <= self.max_rhs && rhs.len() == self.dim * k, "solve_in_place: k columns of 3n, k <= max_rhs");
        let llt = LltRef::<usize, f64>::new(&self.symbolic, &self.l_values);
        let mut buf = self.solve_scratch.lock().unwrap_or_else(|e| e.into_inner());
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, self.dim, k),
            Par::Seq,
            MemStack::new(&mut buf),
        );
    }
}
