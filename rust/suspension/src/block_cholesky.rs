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
    /// Per front column `i`: the first slot of column `i` whose row lies in the dense trailing
    /// block (`l_ptr[i + 1]` if none; rows ascend within a column).
    tail_start: Vec<usize>,
    /// Elimination tree: parent of each block column (`usize::MAX` for a root).
    parent: Vec<usize>,
    /// Work of each row of the numeric factorization (3×3 block updates, for the schedule).
    row_cost: Vec<u64>,
    /// The parallel schedule of [`BlockCholesky::factor_on`] for its number of tasks (built on
    /// first use).
    schedule: Option<Schedule>,
    /// Dense workspace rows, one per task (the first one serves the sequential path).
    work: Vec<Vec<Block>>,
}

/// How [`BlockCholesky::factor_on`] splits the rows of one numeric factorization over `tasks`
/// workers. Each row is computed by the same operations in the same order whichever worker
/// runs it, so the factor is bitwise the sequential one.
#[derive(Debug, Clone, PartialEq)]
struct Schedule {
    tasks: usize,
    /// Front rows (`k < front`) of disjoint subtrees of the elimination tree, one list per task,
    /// each ascending. A front row reads only rows and columns of its own subtree, so the lists
    /// run concurrently.
    subtrees: Vec<Vec<usize>>,
    /// The other front rows (ancestors of those subtrees), ascending: run after them, in order.
    top: Vec<usize>,
    /// Boundaries of the contiguous ranges of dense-tail rows per task (`tasks + 1` entries,
    /// from `front` to `n`): the tail rows read only the front columns and their own row, in
    /// each of their two passes.
    tail_ranges: Vec<usize>,
}

/// Where the rows write `L`: raw pointers into `l_val` and `l_dinv`, shared by the workers of
/// one factorization. Every row writes only its own slots and pivot, and reads only slots and
/// pivots that the schedule orders before it (see [`Schedule`]).
#[derive(Clone, Copy)]
struct FactorOut {
    val: *mut Block,
    dinv: *mut Block,
}

// SAFETY: the pointers are only dereferenced inside `BlockCholesky::factor_on` while the two
// vectors they point into are owned by that call; concurrent rows write disjoint elements and
// read only elements finished before the parallel phase that reads them (see `Schedule`).
unsafe impl Send for FactorOut {}
unsafe impl Sync for FactorOut {}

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
    /// The approximate-minimum-degree elimination order of the block graph of `n` particles
    /// with the pairs `(i, j)`, `i < j < n` (faer's AMD): `order[new] = old`. The order
    /// [`BlockCholesky::new`] eliminates in, and [`crate::supernodal::Supernodal`] too.
    pub fn amd_order(n: usize, pairs: &[(usize, usize)]) -> Result<Vec<usize>, String> {
        Self::amd(n, pairs).map(|(perm, _)| perm)
    }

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
        let tail_start: Vec<usize> =
            (0..n).map(|i| (l_ptr[i]..l_ptr[i + 1]).find(|&s| l_row[s] >= front).unwrap_or(l_ptr[i + 1])).collect();
        let row_cost: Vec<u64> = (0..n)
            .map(|k| {
                let row = &r_col[r_ptr[k]..r_ptr[k + 1]];
                let updates: usize = row.iter().map(|&(i, slot)| slot - l_ptr[i] + 1).sum();
                (updates + k.saturating_sub(front) + 1) as u64
            })
            .collect();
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
            tail_start,
            parent,
            row_cost,
            schedule: None,
            work: vec![vec![ZERO; n]],
        })
    }

    /// The elimination order, `perm[new] = old` (block, i.e. particle, indices).
    pub fn permutation(&self) -> &[usize] {
        &self.perm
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
    /// Sequential; [`BlockCholesky::factor_on`] with a pool gives the same bits.
    pub fn factor(&mut self, diag: &[Block], off: &[Block]) -> Result<(), usize> {
        self.factor_on(diag, off, None)
    }

    /// [`BlockCholesky::factor`] on a thread pool (`None`, or a pool of one thread:
    /// sequential). The rows are split by a [`Schedule`]: disjoint subtrees of the elimination
    /// tree run concurrently, then their ancestors in order, then the rows of the dense
    /// trailing block concurrently (first their front part, then their Schur-complement part),
    /// then faer's dense Cholesky of that block (sequential). Every row is computed by the
    /// same operations in the same order as in the sequential factorization, so the factor is
    /// **bitwise the same for any number of threads**. A failed parallel factorization is
    /// redone sequentially, so the reported particle is the sequential one too.
    pub fn factor_on(&mut self, diag: &[Block], off: &[Block], pool: Option<&rayon::ThreadPool>) -> Result<(), usize> {
        let tasks = pool.map_or(1, |p| p.current_num_threads()).max(1);
        let mut l_val = std::mem::take(&mut self.l_val);
        let mut l_dinv = std::mem::take(&mut self.l_dinv);
        let mut work = std::mem::take(&mut self.work);
        let mut dense = std::mem::replace(&mut self.dense, Mat::zeros(0, 0));
        let out = FactorOut { val: l_val.as_mut_ptr(), dinv: l_dinv.as_mut_ptr() };
        let f = self.front;
        let n = self.n;
        let mut result = Ok(());
        match pool {
            Some(pool) if tasks > 1 && n > 1 => {
                if self.schedule.as_ref().is_none_or(|s| s.tasks != tasks) {
                    self.schedule = Some(self.build_schedule(tasks));
                }
                work.resize_with(tasks, || vec![ZERO; n]);
                let me = &*self;
                let sched = me.schedule.as_ref().expect("built above");
                let ok = pool.install(|| {
                    use rayon::prelude::*;
                    let front_ok = sched
                        .subtrees
                        .par_iter()
                        .zip(work.par_iter_mut())
                        .map(|(rows, x)| rows.iter().try_for_each(|&k| unsafe { me.front_row(k, x, out, diag, off) }))
                        .collect::<Result<Vec<()>, usize>>()
                        .is_ok();
                    if !front_ok
                        || sched
                            .top
                            .iter()
                            .try_for_each(|&k| unsafe { me.front_row(k, &mut work[0], out, diag, off) })
                            .is_err()
                    {
                        return false;
                    }
                    let r = &sched.tail_ranges;
                    work.par_iter_mut().enumerate().for_each(|(t, x)| {
                        for k in r[t]..r[t + 1] {
                            unsafe { me.tail_row_front(k, x, out, off) };
                        }
                    });
                    let mut parts = Vec::with_capacity(tasks);
                    let mut rest = dense.as_mut();
                    for t in 0..tasks {
                        let (head, tail) = rest.split_at_row_mut(3 * (r[t + 1] - r[t]));
                        parts.push(head);
                        rest = tail;
                    }
                    work.par_iter_mut().zip(parts.into_par_iter()).enumerate().for_each(|(t, (x, mut d))| {
                        for k in r[t]..r[t + 1] {
                            unsafe { me.tail_row_schur(k, x, out, diag, off, d.as_mut(), 3 * (k - r[t])) };
                        }
                    });
                    true
                });
                if !ok {
                    result = Err(usize::MAX);
                }
            }
            _ => {
                let x = &mut work[0];
                result = (0..f).try_for_each(|k| unsafe { self.front_row(k, x, out, diag, off) });
                if result.is_ok() {
                    for k in f..n {
                        unsafe { self.tail_row_front(k, x, out, off) };
                    }
                    for k in f..n {
                        unsafe { self.tail_row_schur(k, x, out, diag, off, dense.as_mut(), 3 * (k - f)) };
                    }
                }
            }
        }
        self.l_val = l_val;
        self.l_dinv = l_dinv;
        self.work = work;
        self.dense = dense;
        if result == Err(usize::MAX) {
            // A pivot failed in the parallel phase: the sequential run names the particle.
            return self.factor_on(diag, off, None);
        }
        result?;
        if f < n {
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

    /// Row `k < front` of `L` (up-looking): `L_ki` for the columns `i` of its pattern and the
    /// pivot `L_kk⁻¹`; `Err(particle)` if the pivot block is not positive.
    ///
    /// # Safety
    /// `out` points into this factor's `l_val` and `l_dinv`; no other thread writes row `k`'s
    /// slots or pivot, or reads them, or writes the slots and pivots of `k`'s subtree of the
    /// elimination tree (which this row reads) while it runs.
    unsafe fn front_row(
        &self,
        k: usize,
        x: &mut [Block],
        out: FactorOut,
        diag: &[Block],
        off: &[Block],
    ) -> Result<(), usize> {
        let row = &self.r_col[self.r_ptr[k]..self.r_ptr[k + 1]];
        for &(i, _) in row {
            x[i] = ZERO;
        }
        for &(i, p, t) in &self.a_src[self.a_ptr[k]..self.a_ptr[k + 1]] {
            x[i] = if t { transpose(&off[p]) } else { off[p] };
        }
        let mut d = diag[self.perm[k]];
        for &(i, slot) in row {
            // z = L_ii⁻¹ x_i = L_kiᵀ.
            // SAFETY (all dereferences): i and every row of column i below k lie in k's subtree.
            let z = mul(unsafe { &*out.dinv.add(i) }, &x[i]);
            for s in self.l_ptr[i]..slot {
                sub_mul(&mut x[self.l_row[s]], unsafe { &*out.val.add(s) }, &z);
            }
            sub_tmul(&mut d, &z, &z);
            unsafe { *out.val.add(slot) = transpose(&z) };
        }
        let l = chol3(&d).ok_or(self.perm[k])?;
        unsafe { *out.dinv.add(k) = lower_inverse(&l) };
        Ok(())
    }

    /// First pass of a row `k ≥ front` of the dense trailing block: its blocks `L_ki` in the
    /// front columns `i` (they need only the finished front and the row itself).
    ///
    /// # Safety
    /// As [`BlockCholesky::front_row`], with "k's subtree" read as "the front rows": every
    /// front row is finished, and only this call touches row `k`'s slots.
    unsafe fn tail_row_front(&self, k: usize, x: &mut [Block], out: FactorOut, off: &[Block]) {
        let f = self.front;
        let row = &self.r_col[self.r_ptr[k]..self.r_ptr[k + 1]];
        for &(i, _) in row {
            x[i] = ZERO;
        }
        for &(i, p, t) in &self.a_src[self.a_ptr[k]..self.a_ptr[k + 1]] {
            if i < f {
                x[i] = if t { transpose(&off[p]) } else { off[p] };
            }
        }
        for &(i, slot) in row {
            // SAFETY: front pivots and front rows' slots are finished; slot is row k's.
            let z = mul(unsafe { &*out.dinv.add(i) }, &x[i]);
            for s in self.l_ptr[i]..slot.min(self.tail_start[i]) {
                sub_mul(&mut x[self.l_row[s]], unsafe { &*out.val.add(s) }, &z);
            }
            unsafe { *out.val.add(slot) = transpose(&z) };
        }
    }

    /// Second pass of a row `k ≥ front`: row `k` of the Schur complement
    /// `S = A_TT − L_TF L_TFᵀ` (blocks `S_kl`, `front ≤ l ≤ k`, lower triangle) into rows
    /// `r0..r0 + 3` of `dense` (the rows of `S` this worker holds). The updates of each
    /// `S_kl` come in the order of the one-pass up-looking row: the same bits.
    ///
    /// # Safety
    /// Every row's first pass ([`BlockCholesky::tail_row_front`]) is finished and nothing
    /// writes `L` while this runs.
    #[allow(clippy::too_many_arguments)]
    unsafe fn tail_row_schur(
        &self,
        k: usize,
        x: &mut [Block],
        out: FactorOut,
        diag: &[Block],
        off: &[Block],
        mut dense: faer::MatMut<'_, f64>,
        r0: usize,
    ) {
        let f = self.front;
        x[f..k].iter_mut().for_each(|b| *b = ZERO);
        for &(i, p, t) in &self.a_src[self.a_ptr[k]..self.a_ptr[k + 1]] {
            if i >= f {
                x[i] = if t { transpose(&off[p]) } else { off[p] };
            }
        }
        let mut d = diag[self.perm[k]];
        for &(i, slot) in &self.r_col[self.r_ptr[k]..self.r_ptr[k + 1]] {
            // SAFETY: read-only phase.
            let z = transpose(unsafe { &*out.val.add(slot) });
            for s in self.tail_start[i]..slot {
                sub_mul(&mut x[self.l_row[s]], unsafe { &*out.val.add(s) }, &z);
            }
            sub_tmul(&mut d, &z, &z);
        }
        // Row k of the Schur complement: S_kl = x_lᵀ (l < k), S_kk = d.
        for l in f..k {
            let rl = 3 * (l - f);
            for a in 0..3 {
                for b in 0..3 {
                    dense[(r0 + a, rl + b)] = x[l][b][a];
                }
            }
        }
        let rk = 3 * (k - f);
        for a in 0..3 {
            for b in 0..=a {
                dense[(r0 + a, rk + b)] = d[a][b];
            }
        }
    }

    /// How the parallel factorization splits its work for `tasks` workers, in 3×3 block
    /// updates (the schedule's cost model): the work of each worker's subtrees, of the front
    /// rows that run after them in order, and of the dense tail's rows (concurrent, in
    /// `tasks` contiguous ranges); faer's dense Cholesky of the tail is not counted.
    pub fn schedule_split(&self, tasks: usize) -> (Vec<u64>, u64, u64) {
        let s = self.build_schedule(tasks.max(1));
        let w = |rows: &[usize]| rows.iter().map(|&k| self.row_cost[k]).sum::<u64>();
        (s.subtrees.iter().map(|r| w(r)).collect(), w(&s.top), self.row_cost[self.front..].iter().sum())
    }

    /// The [`Schedule`] for `tasks` workers. Front: starting from the roots of the front's
    /// elimination forest, the most expensive subtree is split (its root moves to the
    /// sequential top, its children become candidates) as long as that lowers the estimated
    /// time — the largest worker's share (subtrees dealt largest first to the least loaded
    /// worker) plus the top's work — keeping the best split seen, for at most 512 splits and
    /// until 128 splits in a row brought no improvement.
    /// Tail: contiguous ranges of equal work.
    fn build_schedule(&self, tasks: usize) -> Schedule {
        let (n, f) = (self.n, self.front);
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); f];
        let mut weight: Vec<u64> = self.row_cost[..f].to_vec();
        let mut roots = Vec::new();
        for k in 0..f {
            let p = self.parent[k];
            if p < f {
                children[p].push(k);
                weight[p] += weight[k];
            } else {
                roots.push(k);
            }
        }
        let deal = |cands: &[usize]| -> (u64, Vec<Vec<usize>>) {
            let mut order = cands.to_vec();
            order.sort_by_key(|&c| (std::cmp::Reverse(weight[c]), c));
            let mut load = vec![0u64; tasks];
            let mut bins = vec![Vec::new(); tasks];
            for c in order {
                let t = (0..tasks).min_by_key(|&t| (load[t], t)).expect("tasks >= 1");
                load[t] += weight[c];
                bins[t].push(c);
            }
            (load.into_iter().max().unwrap_or(0), bins)
        };
        let mut cands = roots;
        let mut top: Vec<usize> = Vec::new();
        let mut top_cost = 0u64;
        let (m0, _) = deal(&cands);
        let mut best = (m0 + top_cost, cands.clone(), top.clone());
        let mut stale = 0;
        for _ in 0..512 {
            let Some((pos, &c)) = cands.iter().enumerate().max_by_key(|&(_, &c)| (weight[c], std::cmp::Reverse(c)))
            else {
                break;
            };
            cands.swap_remove(pos);
            top.push(c);
            top_cost += self.row_cost[c];
            cands.extend_from_slice(&children[c]);
            let (m, _) = deal(&cands);
            if m + top_cost < best.0 {
                best = (m + top_cost, cands.clone(), top.clone());
                stale = 0;
            } else {
                stale += 1;
            }
            if top_cost >= best.0 || stale >= 128 {
                break;
            }
        }
        let (_, cands, mut top) = best;
        let (_, bins) = deal(&cands);
        let subtrees = bins
            .into_iter()
            .map(|roots| {
                let mut rows = Vec::new();
                let mut stack = roots;
                while let Some(c) = stack.pop() {
                    rows.push(c);
                    stack.extend_from_slice(&children[c]);
                }
                rows.sort_unstable();
                rows
            })
            .collect();
        top.sort_unstable();
        let total: u64 = self.row_cost[f..n].iter().sum();
        let mut tail_ranges = vec![f];
        let mut acc = 0u64;
        let mut k = f;
        for t in 1..tasks {
            let target = total * t as u64 / tasks as u64;
            while k < n && acc + self.row_cost[k] / 2 < target {
                acc += self.row_cost[k];
                k += 1;
            }
            tail_ranges.push(k);
        }
        tail_ranges.push(n);
        Schedule { tasks, subtrees, top, tail_ranges }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `(n, pairs, diag, off)`.
    type System = (usize, Vec<(usize, usize)>, Vec<Block>, Vec<Block>);

    /// A periodic `w × h` lattice with nearest and next-nearest neighbours (the pair graph of a
    /// dense packing), SPD values from a seed.
    fn lattice(w: usize, h: usize, seed: u64) -> System {
        let n = w * h;
        let mut set = std::collections::BTreeSet::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                for (dx, dy) in [(1, 0), (0, 1), (1, 1), (w - 1, 1)] {
                    let j = ((y + dy) % h) * w + (x + dx) % w;
                    if i != j {
                        set.insert((i.min(j), i.max(j)));
                    }
                }
            }
        }
        let pairs: Vec<(usize, usize)> = set.into_iter().collect();
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut rnd = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut rowsum = vec![0.0f64; 3 * n];
        let off: Vec<Block> = pairs
            .iter()
            .map(|&(i, j)| {
                let mut b = ZERO;
                for a in 0..3 {
                    for c in 0..3 {
                        b[a][c] = rnd();
                        rowsum[3 * i + a] += b[a][c].abs();
                        rowsum[3 * j + c] += b[a][c].abs();
                    }
                }
                b
            })
            .collect();
        let diag: Vec<Block> = (0..n)
            .map(|i| {
                let mut d = ZERO;
                for a in 0..3 {
                    d[a][a] = rowsum[3 * i + a] + 0.6 + rnd();
                }
                d
            })
            .collect();
        (n, pairs, diag, off)
    }

    fn bits(c: &BlockCholesky) -> Vec<u64> {
        let mut v: Vec<u64> = c.l_val.iter().chain(&c.l_dinv).flatten().flatten().map(|x| x.to_bits()).collect();
        let m = c.dense.nrows();
        for j in 0..m {
            for i in j..m {
                v.push(c.dense[(i, j)].to_bits());
            }
        }
        v
    }

    #[test]
    fn the_schedule_covers_every_row_once_with_independent_subtrees() {
        let (n, pairs, _, _) = lattice(40, 30, 1);
        let mut c = BlockCholesky::new(n, &pairs).unwrap();
        for tasks in [2, 3, 4] {
            let s = c.build_schedule(tasks);
            let f = c.front;
            let mut owner = vec![usize::MAX; n];
            for (t, rows) in s.subtrees.iter().enumerate() {
                assert!(rows.windows(2).all(|w| w[0] < w[1]));
                for &k in rows {
                    assert_eq!(owner[k], usize::MAX, "row {k} twice");
                    owner[k] = t;
                }
            }
            for &k in &s.top {
                assert_eq!(owner[k], usize::MAX, "row {k} twice");
                owner[k] = tasks;
            }
            assert!((0..f).all(|k| owner[k] != usize::MAX), "a front row is missing");
            assert!((f..n).all(|k| owner[k] == usize::MAX), "a tail row is in the front schedule");
            // A subtree row reads only rows of its own list.
            for (t, rows) in s.subtrees.iter().enumerate() {
                for &k in rows {
                    for &(i, _) in &c.r_col[c.r_ptr[k]..c.r_ptr[k + 1]] {
                        assert_eq!(owner[i], t, "row {k} of task {t} reads row {i}");
                    }
                }
            }
            assert!(s.subtrees.iter().all(|r| !r.is_empty()), "{tasks} tasks: an idle task");
            let work: Vec<u64> = s.subtrees.iter().map(|r| r.iter().map(|&k| c.row_cost[k]).sum()).collect();
            let top: u64 = s.top.iter().map(|&k| c.row_cost[k]).sum();
            let front: u64 = c.row_cost[..f].iter().sum();
            // The parallel phase takes at most 0.75 of the front's sequential work on 2+ tasks.
            assert!(work.iter().max().unwrap() + top <= front * 3 / 4, "{tasks}: {work:?} + {top} of {front}");
            assert_eq!(s.tail_ranges.len(), tasks + 1);
            assert_eq!((s.tail_ranges[0], s.tail_ranges[tasks]), (f, n));
            assert!(s.tail_ranges.windows(2).all(|w| w[0] <= w[1]));
            c.schedule = Some(s);
        }
    }

    #[test]
    fn the_parallel_factor_is_the_sequential_one_bit_for_bit() {
        for (w, h, tail) in [
            (40, 30, DenseTail::Auto),
            (23, 17, DenseTail::Off),
            (30, 30, DenseTail::Columns(50)),
            (3, 2, DenseTail::Auto),
        ] {
            let (n, pairs, diag, off) = lattice(w, h, 7);
            let mut c = BlockCholesky::with_dense_tail(n, &pairs, tail).unwrap();
            c.factor(&diag, &off).unwrap();
            let want = bits(&c);
            for threads in [2, 3, 4] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                for _ in 0..2 {
                    c.factor_on(&diag, &off, Some(&pool)).unwrap();
                    assert!(bits(&c) == want, "{w}x{h} {tail:?} on {threads} threads");
                }
            }
            c.factor_on(&diag, &off, None).unwrap();
            assert!(bits(&c) == want);
        }
    }

    #[test]
    fn a_failed_parallel_factor_names_the_sequential_particle() {
        let (n, pairs, mut diag, off) = lattice(40, 30, 3);
        // Two non-positive pivots in different places of the ordering.
        for p in [37, 811] {
            diag[p][1][1] = -1.0;
        }
        let mut c = BlockCholesky::new(n, &pairs).unwrap();
        let want = c.factor(&diag, &off).unwrap_err();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        assert_eq!(c.factor_on(&diag, &off, Some(&pool)).unwrap_err(), want);
    }
}
