//! Sparse Cholesky `A = L Lᵀ` on the particle graph with dense 3×3 blocks: the kernel behind
//! [`crate::solver::BlockSystem`].
//!
//! Symbolic part ([`BlockCholesky::new`], once per pattern): an approximate-minimum-degree
//! ordering of the `n`-node block graph (faer's AMD), the elimination tree of the permuted
//! graph, and for every block row `k` of `L` its pattern (the etree reach of the entries of
//! column `k` of `A`) with the storage slot of each block. Numeric part
//! ([`BlockCholesky::factor`]): up-looking, row by row; every operation is a dense 3×3 block
//! kernel (27 multiply-adds per index look-up instead of one for a scalar kernel). Solves
//! ([`BlockCholesky::solve_in_place`]) take all right-hand sides at once. Everything is
//! sequential and in a fixed order: results are bitwise reproducible.
//!
//! Dense trailing block: the last block columns of the ordering (the top separators of the
//! particle graph) fill in almost completely. With [`DenseTail::Auto`] the largest trailing set
//! of `m ≥ 16` block columns whose strictly lower part is at least 85% filled is factorized as
//! one dense `3m × 3m` matrix: the up-looking rows of that set only run over the sparse front
//! columns, which leaves their Schur complement `S = A_TT − L_TF L_TFᵀ` in the accumulators;
//! `S` is factorized by faer's dense (SIMD, cache-blocked) Cholesky and the solves use dense
//! triangular solves there. On a sheared state at φ = 0.78 (`--example solver_compare`) this is
//! the last 162 of 2000 block columns, and factorization + three solves run 1.28–1.31× faster
//! than all-sparse (68 of 500 columns: 1.06–1.10×) (docs/simulator.md, Speed).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltRegularization, cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::{Mat, Par, Side};

/// A dense 3×3 block, `m[row][col]`.
pub type Block = [[f64; 3]; 3];

const ZERO: Block = [[0.0; 3]; 3];

/// Whether the trailing block columns are factorized as one dense matrix (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DenseTail {
    /// Dense when the trailing set is large and filled enough (the default).
    Auto,
    /// Always sparse (the reference of the tests).
    Off,
    /// Exactly this many trailing block columns dense (clamped to n).
    Columns(usize),
}

/// Smallest dense trailing block (block columns) worth a dense kernel.
const DENSE_MIN: usize = 16;
/// Fill of the strictly lower trailing block above which it is factorized densely.
const DENSE_FILL: f64 = 0.85;

/// Symbolic structure, factor storage and workspace.
pub struct BlockCholesky {
    n: usize,
    /// First block column (elimination order) of the dense trailing block; `n` if none.
    front: usize,
    /// The dense trailing block `S = L_TT L_TTᵀ` (lower triangle), `3(n − front)` square.
    dense: Mat<f64>,
    dense_scratch: MemBuffer,
    /// Blocks of L the sparse pattern would store in the dense part (for statistics).
    dense_pattern_blocks: usize,
    /// `perm[new] = old` (block indices).
    perm: Vec<usize>,
    /// Column `k` (new numbering) of the strict upper block triangle of `A`: rows `i < k`, each
    /// with the index of its block in the caller's off-diagonal value array and whether the
    /// stored block must be transposed.
    a_ptr: Vec<usize>,
    a_src: Vec<(usize, usize, bool)>,
    /// Row `k` of `L` (strictly lower part): columns `i < k`, ascending, with the slot of `L_ki`.
    r_ptr: Vec<usize>,
    r_col: Vec<(usize, usize)>,
    /// Columns of the strictly lower part of `L`: rows (ascending) and blocks `L_pi`.
    l_ptr: Vec<usize>,
    l_row: Vec<usize>,
    l_val: Vec<Block>,
    /// Inverses of the diagonal blocks `L_kk⁻¹` (lower triangular).
    l_dinv: Vec<Block>,
    work: Vec<Block>,
}

/// `c -= a · b`.
#[inline(always)]
fn sub_mul(c: &mut Block, a: &Block, b: &Block) {
    for r in 0..3 {
        for s in 0..3 {
            c[r][s] -= a[r][0] * b[0][s] + a[r][1] * b[1][s] + a[r][2] * b[2][s];
        }
    }
}

/// `c -= aᵀ · b`.
#[inline(always)]
fn sub_tmul(c: &mut Block, a: &Block, b: &Block) {
    for r in 0..3 {
        for s in 0..3 {
            c[r][s] -= a[0][r] * b[0][s] + a[1][r] * b[1][s] + a[2][r] * b[2][s];
        }
    }
}

fn transpose(a: &Block) -> Block {
    let mut t = ZERO;
    for r in 0..3 {
        for s in 0..3 {
            t[r][s] = a[s][r];
        }
    }
    t
}

/// Solves `l · z = y` in place (`l` lower triangular) for the 3 columns of `y`.
#[inline(always)]
fn lower_solve(l: &Block, y: &mut Block) {
    for s in 0..3 {
        y[0][s] /= l[0][0];
        y[1][s] = (y[1][s] - l[1][0] * y[0][s]) / l[1][1];
        y[2][s] = (y[2][s] - l[2][0] * y[0][s] - l[2][1] * y[1][s]) / l[2][2];
    }
}

/// `c = a · b`.
#[inline(always)]
fn mul(a: &Block, b: &Block) -> Block {
    let mut c = ZERO;
    for r in 0..3 {
        for s in 0..3 {
            c[r][s] = a[r][0] * b[0][s] + a[r][1] * b[1][s] + a[r][2] * b[2][s];
        }
    }
    c
}

/// Inverse of the lower triangular block `l` (lower triangular).
fn lower_inverse(l: &Block) -> Block {
    let mut e = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    lower_solve(l, &mut e);
    e
}

/// Dense Cholesky of the symmetric block `d` (lower triangle used); `None` if not positive.
fn chol3(d: &Block) -> Option<Block> {
    let mut l = ZERO;
    for j in 0..3 {
        let mut s = d[j][j];
        for q in 0..j {
            s -= l[j][q] * l[j][q];
        }
        if !(s > 0.0) {
            return None;
        }
        l[j][j] = s.sqrt();
        for i in j + 1..3 {
            let mut t = d[i][j];
            for q in 0..j {
                t -= l[i][q] * l[j][q];
            }
            l[i][j] = t / l[j][j];
        }
    }
    Some(l)
}

impl BlockCholesky {
    /// Symbolic analysis for `n` blocks and the off-diagonal block pairs `(i, j)`, `i < j` (each
    /// once; pair `p` refers to value `p` of [`BlockCholesky::factor`]'s `off`).
    pub fn new(n: usize, pairs: &[(usize, usize)]) -> Result<BlockCholesky, String> {
        Self::with_dense_tail(n, pairs, DenseTail::Auto)
    }

    /// [`BlockCholesky::new`] with a choice of the dense trailing block.
    pub fn with_dense_tail(n: usize, pairs: &[(usize, usize)], tail: DenseTail) -> Result<BlockCholesky, String> {
        Self::with_ordering(n, pairs, tail, None)
    }

    /// [`BlockCholesky::with_dense_tail`] with a given elimination order `perm` (`perm[new] =
    /// old`, e.g. [`crate::ordering::nested_dissection`]); `None`: faer's AMD.
    pub fn with_ordering(
        n: usize,
        pairs: &[(usize, usize)],
        tail: DenseTail,
        perm: Option<&[usize]>,
    ) -> Result<BlockCholesky, String> {
        let (perm, inv) = match perm {
            Some(p) => {
                if p.len() != n {
                    return Err(format!("ordering has {} entries for {n} blocks", p.len()));
                }
                let mut inv = vec![usize::MAX; n];
                for (new, &old) in p.iter().enumerate() {
                    if old >= n || inv[old] != usize::MAX {
                        return Err(format!("ordering is not a permutation of 0..{n}"));
                    }
                    inv[old] = new;
                }
                (p.to_vec(), inv)
            }
            None => Self::amd(n, pairs)?,
        };
        Self::with_permutation(n, pairs, tail, perm, inv)
    }

    /// faer's AMD ordering of the n×n block graph (upper triangle, diagonal included):
    /// `(perm, inverse)`.
    fn amd(n: usize, pairs: &[(usize, usize)]) -> Result<(Vec<usize>, Vec<usize>), String> {
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(i, j) in pairs {
            debug_assert!(i < j && j < n);
            cols[j].push(i);
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(pairs.len() + n);
        col_ptr.push(0);
        for (j, c) in cols.iter_mut().enumerate() {
            c.sort_unstable();
            row_idx.extend_from_slice(c);
            row_idx.push(j);
            col_ptr.push(row_idx.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(
            sym,
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            },
        )
        .map_err(|e| format!("symbolic analysis failed: {e:?}"))?;
        Ok(match symbolic.perm() {
            Some(p) => {
                let (f, i) = p.arrays();
                (f.to_vec(), i.to_vec())
            }
            None => ((0..n).collect(), (0..n).collect()),
        })
    }

    fn with_permutation(
        n: usize,
        pairs: &[(usize, usize)],
        tail: DenseTail,
        perm: Vec<usize>,
        inv: Vec<usize>,
    ) -> Result<BlockCholesky, String> {
        // Upper block columns of the permuted A.
        let mut acols: Vec<Vec<(usize, usize, bool)>> = vec![Vec::new(); n];
        for (p, &(i, j)) in pairs.iter().enumerate() {
            let (a, b) = (inv[i], inv[j]);
            if a < b {
                acols[b].push((a, p, false));
            } else {
                acols[a].push((b, p, true));
            }
        }
        let mut a_ptr = vec![0];
        let mut a_src = Vec::with_capacity(pairs.len());
        for c in &mut acols {
            c.sort_unstable();
            a_src.extend_from_slice(c);
            a_ptr.push(a_src.len());
        }
        // Elimination tree (with path compression).
        let none = usize::MAX;
        let mut parent = vec![none; n];
        let mut ancestor = vec![none; n];
        for k in 0..n {
            for &(i0, _, _) in &a_src[a_ptr[k]..a_ptr[k + 1]] {
                let mut i = i0;
                while i != none && i < k {
                    let next = ancestor[i];
                    ancestor[i] = k;
                    if next == none {
                        parent[i] = k;
                    }
                    i = next;
                }
            }
        }
        // Row patterns by the etree reach.
        let mut mark = vec![none; n];
        let mut r_ptr = vec![0];
        let mut r_cols: Vec<usize> = Vec::new();
        let mut count = vec![0usize; n];
        for k in 0..n {
            mark[k] = k;
            let start = r_cols.len();
            for &(i0, _, _) in &a_src[a_ptr[k]..a_ptr[k + 1]] {
                let mut i = i0;
                while mark[i] != k {
                    mark[i] = k;
                    r_cols.push(i);
                    count[i] += 1;
                    i = parent[i];
                }
            }
            r_cols[start..].sort_unstable();
            r_ptr.push(r_cols.len());
        }
        // Dense trailing block: entry (k, i) lies in the trailing m columns iff m ≥ n − i.
        let front = match tail {
            DenseTail::Off => n,
            DenseTail::Columns(m) => n - m.min(n),
            DenseTail::Auto => {
                let mut hist = vec![0usize; n + 1];
                for &i in &r_cols {
                    hist[n - i] += 1;
                }
                let mut nnz = 0usize;
                let mut best = 0usize;
                for m in 1..=n {
                    nnz += hist[m];
                    if m >= DENSE_MIN && nnz as f64 >= DENSE_FILL * (m * (m - 1) / 2) as f64 {
                        best = m;
                    }
                }
                n - best
            }
        };
        let mut dense_pattern_blocks = 0;
        if front < n {
            // Rows of the dense block keep only their front columns.
            let mut new_ptr = vec![0];
            let mut new_cols = Vec::with_capacity(r_cols.len());
            for k in 0..n {
                for &i in &r_cols[r_ptr[k]..r_ptr[k + 1]] {
                    if k < front || i < front {
                        new_cols.push(i);
                    } else {
                        count[i] -= 1;
                        dense_pattern_blocks += 1;
                    }
                }
                new_ptr.push(new_cols.len());
            }
            r_ptr = new_ptr;
            r_cols = new_cols;
        }
        let m3 = 3 * (n - front);
        let dense_scratch = MemBuffer::new(cholesky_in_place_scratch::<f64>(m3, Par::Seq, Default::default()));
        let mut l_ptr = vec![0usize; n + 1];
        for i in 0..n {
            l_ptr[i + 1] = l_ptr[i] + count[i];
        }
        let mut next = l_ptr.clone();
        let mut l_row = vec![0usize; l_ptr[n]];
        let mut r_col = Vec::with_capacity(r_cols.len());
        for k in 0..n {
            for &i in &r_cols[r_ptr[k]..r_ptr[k + 1]] {
                let s = next[i];
                next[i] += 1;
                l_row[s] = k;
                r_col.push((i, s));
            }
        }
        Ok(BlockCholesky {
            n,
            front,
            dense: Mat::zeros(m3, m3),
            dense_scratch,
            dense_pattern_blocks,
            perm,
            a_ptr,
            a_src,
            r_ptr,
            r_col,
            l_val: vec![ZERO; l_ptr[n]],
            l_ptr,
            l_row,
            l_dinv: vec![ZERO; n],
            work: vec![ZERO; n],
        })
    }

    /// Off-diagonal blocks of each block column of `L`, in elimination order (the dense
    /// trailing columns counted as full).
    pub fn column_counts(&self) -> Vec<usize> {
        (0..self.n)
            .map(|i| self.l_ptr[i + 1] - self.l_ptr[i] + if i >= self.front { self.n - 1 - i } else { 0 })
            .collect()
    }

    /// Blocks of `L` (diagonal included; the dense trailing triangle counted in full): 9
    /// stored values each.
    pub fn factor_blocks(&self) -> usize {
        let m = self.n - self.front;
        self.l_val.len() + self.n + m * (m - 1) / 2
    }

    /// Block columns of the dense trailing block (0: none), and how many of its strictly lower
    /// blocks the sparse pattern has (the rest are zeros the dense kernel carries).
    pub fn dense_tail(&self) -> (usize, usize) {
        (self.n - self.front, self.dense_pattern_blocks)
    }

    /// Numeric factorization of `A` given by its diagonal blocks `diag[i]` (symmetric, old
    /// numbering) and off-diagonal blocks `off[p]` = block (rows i, columns j) of pair `p`.
    /// On failure returns the particle (old numbering) whose pivot block was not positive.
    pub fn factor(&mut self, diag: &[Block], off: &[Block]) -> Result<(), usize> {
        let f = self.front;
        let x = &mut self.work;
        for k in 0..self.n {
            let row = &self.r_col[self.r_ptr[k]..self.r_ptr[k + 1]];
            for &(i, _) in row {
                x[i] = ZERO;
            }
            if k >= f {
                x[f..k].iter_mut().for_each(|b| *b = ZERO);
            }
            for &(i, p, t) in &self.a_src[self.a_ptr[k]..self.a_ptr[k + 1]] {
                x[i] = if t { transpose(&off[p]) } else { off[p] };
            }
            let mut d = diag[self.perm[k]];
            for &(i, slot) in row {
                // z = L_ii⁻¹ x_i = L_kiᵀ.
                let z = mul(&self.l_dinv[i], &x[i]);
                for s in self.l_ptr[i]..slot {
                    sub_mul(&mut x[self.l_row[s]], &self.l_val[s], &z);
                }
                sub_tmul(&mut d, &z, &z);
                self.l_val[slot] = transpose(&z);
            }
            if k < f {
                self.l_dinv[k] = lower_inverse(&chol3(&d).ok_or(self.perm[k])?);
            } else {
                // Row k of the Schur complement: S_kl = x_lᵀ (l < k), S_kk = d.
                let rk = 3 * (k - f);
                for l in f..k {
                    let rl = 3 * (l - f);
                    for a in 0..3 {
                        for b in 0..3 {
                            self.dense[(rk + a, rl + b)] = x[l][b][a];
                        }
                    }
                }
                for a in 0..3 {
                    for b in 0..=a {
                        self.dense[(rk + a, rk + b)] = d[a][b];
                    }
                }
            }
        }
        if f < self.n {
            cholesky_in_place(
                self.dense.as_mut(),
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.dense_scratch),
                Default::default(),
            )
            .map_err(|e| {
                let faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } = e;
                self.perm[f + index / 3]
            })?;
        }
        Ok(())
    }

    /// Solves `A x = b` in place for the `k` right-hand sides stored column-major in `rhs`
    /// (length `3n·k`, component `c` of block `i` of column `r` at `r·3n + 3i + c`).
    pub fn solve_in_place(&self, rhs: &mut [f64], k: usize) {
        let dim = 3 * self.n;
        let f = self.front;
        assert_eq!(rhs.len(), dim * k);
        for c0 in (0..k).step_by(3) {
            let m = (k - c0).min(3);
            // y[new block][component][column]
            let mut y = vec![ZERO; self.n];
            for (new, &old) in self.perm.iter().enumerate() {
                for r in 0..m {
                    for c in 0..3 {
                        y[new][c][r] = rhs[(c0 + r) * dim + 3 * old + c];
                    }
                }
            }
            for j in 0..f {
                let yj = mul(&self.l_dinv[j], &y[j]);
                y[j] = yj;
                for s in self.l_ptr[j]..self.l_ptr[j + 1] {
                    sub_mul(&mut y[self.l_row[s]], &self.l_val[s], &yj);
                }
            }
            if f < self.n {
                let mut t = Mat::<f64>::zeros(3 * (self.n - f), m);
                for j in f..self.n {
                    for c in 0..3 {
                        for r in 0..m {
                            t[(3 * (j - f) + c, r)] = y[j][c][r];
                        }
                    }
                }
                solve_lower_triangular_in_place(self.dense.as_ref(), t.as_mut(), Par::Seq);
                solve_upper_triangular_in_place(self.dense.as_ref().transpose(), t.as_mut(), Par::Seq);
                for j in f..self.n {
                    for c in 0..3 {
                        for r in 0..m {
                            y[j][c][r] = t[(3 * (j - f) + c, r)];
                        }
                    }
                }
            }
            for j in (0..f).rev() {
                let mut yj = y[j];
                for s in self.l_ptr[j]..self.l_ptr[j + 1] {
                    sub_tmul(&mut yj, &self.l_val[s], &y[self.l_row[s]]);
                }
                // yⱼ = L_jj⁻ᵀ yⱼ.
                let mut t = ZERO;
                sub_tmul(&mut t, &self.l_dinv[j], &yj);
                let yj = t.map(|row| row.map(|v| -v));
                y[j] = yj;
            }
            for (new, &old) in self.perm.iter().enumerate() {
                for r in 0..m {
                    for c in 0..3 {
                        rhs[(c0 + r) * dim + 3 * old + c] = y[new][c][r];
                    }
                }
            }
        }
    }
}
