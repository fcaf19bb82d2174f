//! Preconditioned conjugate gradients for `k` symmetric positive definite systems `A x = b`
//! solved together (issue 20 item 2, "Factorization reuse"): each column runs its own CG (its
//! own step lengths α and β), but every matrix product and every preconditioner application
//! takes all columns in one call, so that a preconditioner which is a block triangular solve
//! pair ([`crate::block_cholesky::BlockCholesky::solve_in_place`]) processes them together.
//!
//! Conventions: vectors are column-major, `k` columns of length `dim` (`x[c·dim + r]`); the
//! tolerance is relative, per column: a column has converged when `|A x − b| ≤ rel_tol |b|`
//! (Euclidean norms; a column with `b = 0` is solved by `x = 0` at once). The units of `A`, `x`
//! and `b` are the caller's (for the resistance system: R_FU in the resistance units of
//! [`crate::eval`], `b` forces, `x` velocities): nothing here depends on them. Everything is
//! sequential and in a fixed order: the result and the iteration count are bitwise
//! reproducible.

/// Why [`pcg`] returned without convergence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PcgFailure {
    /// `max_iter` iterations without every column below the tolerance; `residual` is the
    /// largest relative residual `|A x − b|/|b|` of the iterate left in `x`.
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Largest relative residual of the columns at the end.
        residual: f64,
    },
    /// A curvature `pᵀ A p` or `rᵀ M⁻¹ r` that was not positive and finite: `A` or the
    /// preconditioner is not positive definite (or the iterate is not finite).
    Breakdown {
        /// Iterations done before it.
        iterations: usize,
    },
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves `A x = b` for the `k` columns of `b` (column-major, length `dim·k`) by preconditioned
/// conjugate gradients, from the initial guess in `x` (same layout), to the relative tolerance
/// `rel_tol` per column (see the module), in at most `max_iter` iterations.
///
/// `apply_a(v, out, k)` must write `out = A v` for `k` columns; `apply_m(v, k)` must replace `v`
/// by `M⁻¹ v` (the preconditioner, symmetric positive definite) in place. A column whose initial
/// residual is larger than `|b|` starts from zero instead. An iteration is one application of
/// the preconditioner to all columns and one matrix product; a converged column stays fixed
/// while the others iterate. The recursively updated residual decides convergence; it is then
/// confirmed on the true residual `b − A x` (one more product), and a column that fails the
/// confirmation restarts from its true residual.
///
/// Returns the number of iterations (0: the initial guess already met the tolerance; the
/// solution is in `x`), or why not (the last iterate is in `x`).
pub fn pcg(
    apply_a: impl Fn(&[f64], &mut [f64], usize),
    apply_m: impl Fn(&mut [f64], usize),
    b: &[f64],
    x: &mut [f64],
    k: usize,
    rel_tol: f64,
    max_iter: usize,
) -> Result<usize, PcgFailure> {
    let len = b.len();
    assert!(k > 0 && len % k == 0 && x.len() == len, "pcg: b and x must hold k columns of one length");
    let dim = len / k;
    let col = |c: usize| c * dim..(c + 1) * dim;
    let bnorm: Vec<f64> = (0..k).map(|c| dot(&b[col(c)], &b[col(c)]).sqrt()).collect();
    let mut r = vec![0.0; len];
    let mut q = vec![0.0; len];
    // r = b − A x, a column whose guess is worse than zero (or not finite) restarts from zero.
    let true_residual = |x: &[f64], r: &mut [f64], q: &mut [f64]| {
        apply_a(x, q, k);
        for i in 0..len {
            r[i] = b[i] - q[i];
        }
    };
    true_residual(x, &mut r, &mut q);
    for c in 0..k {
        let rn = dot(&r[col(c)], &r[col(c)]).sqrt();
        if bnorm[c] == 0.0 || !(rn <= bnorm[c]) {
            x[col(c)].iter_mut().for_each(|v| *v = 0.0);
            r[col(c)].copy_from_slice(&b[col(c)]);
        }
    }
    let rel = |r: &[f64], c: usize| {
        if bnorm[c] == 0.0 { 0.0 } else { dot(&r[col(c)], &r[col(c)]).sqrt() / bnorm[c] }
    };
    let mut done: Vec<bool> = (0..k).map(|c| rel(&r, c) <= rel_tol).collect();
    if done.iter().all(|&d| d) {
        return Ok(0);
    }
    let mut z = r.clone();
    apply_m(&mut z, k);
    let mut p = z.clone();
    let mut rz: Vec<f64> = (0..k).map(|c| dot(&r[col(c)], &z[col(c)])).collect();
    for it in 1..=max_iter {
        apply_a(&p, &mut q, k);
        for c in (0..k).filter(|&c| !done[c]) {
            let pq = dot(&p[col(c)], &q[col(c)]);
            if !(pq > 0.0 && pq.is_finite() && rz[c] > 0.0 && rz[c].is_finite()) {
                return Err(PcgFailure::Breakdown { iterations: it - 1 });
            }
            let alpha = rz[c] / pq;
            for i in col(c) {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
            }
        }
        let mut converged = true;
        for c in (0..k).filter(|&c| !done[c]) {
            if rel(&r, c) > rel_tol {
                converged = false;
            }
        }
        if converged {
            // Confirm on the true residual; a column that fails restarts from it.
            true_residual(x, &mut r, &mut q);
            let mut all = true;
            for c in 0..k {
                done[c] = rel(&r, c) <= rel_tol;
                all &= done[c];
            }
            if all {
                return Ok(it);
            }
            if it == max_iter {
                break;
            }
            z.copy_from_slice(&r);
            apply_m(&mut z, k);
            for c in (0..k).filter(|&c| !done[c]) {
                rz[c] = dot(&r[col(c)], &z[col(c)]);
                p[col(c)].copy_from_slice(&z[col(c)]);
            }
            continue;
        }
        if it == max_iter {
            break;
        }
        for c in 0..k {
            done[c] = done[c] || rel(&r, c) <= rel_tol;
        }
        z.copy_from_slice(&r);
        apply_m(&mut z, k);
        for c in (0..k).filter(|&c| !done[c]) {
            let rz_new = dot(&r[col(c)], &z[col(c)]);
            let beta = rz_new / rz[c];
            rz[c] = rz_new;
            for i in col(c) {
                p[i] = z[i] + beta * p[i];
            }
        }
    }
    true_residual(x, &mut r, &mut q);
    let residual = (0..k).map(|c| rel(&r, c)).fold(0.0, f64::max);
    Err(PcgFailure::NotConverged { iterations: max_iter, residual })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dense SPD matrix with a diagonal (Jacobi) preconditioner.
    fn dense(n: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = 1.0 / (1.0 + (i as f64 - j as f64).abs());
            }
            a[i * n + i] += n as f64 * (1.0 + i as f64);
        }
        a
    }

    #[test]
    fn jacobi_pcg_solves_a_dense_spd_system_and_reports_too_few_iterations() {
        let n = 20;
        let a = dense(n);
        let mv = |v: &[f64], out: &mut [f64], k: usize| {
            for c in 0..k {
                for i in 0..n {
                    out[c * n + i] = (0..n).map(|j| a[i * n + j] * v[c * n + j]).sum();
                }
            }
        };
        let jac = |v: &mut [f64], k: usize| {
            for c in 0..k {
                for i in 0..n {
                    v[c * n + i] /= a[i * n + i];
                }
            }
        };
        // Column 1 is zero: solved by zero.
        let b: Vec<f64> = (0..2 * n).map(|i| if i < n { (i as f64).sin() + 1.0 } else { 0.0 }).collect();
        let mut x = vec![1.0; 2 * n];
        let it = pcg(mv, jac, &b, &mut x, 2, 1e-12, 100).unwrap();
        assert!(it > 1 && it < 100, "{it} iterations");
        let mut ax = vec![0.0; 2 * n];
        mv(&x, &mut ax, 2);
        let r: f64 = (0..n).map(|i| (ax[i] - b[i]).powi(2)).sum::<f64>().sqrt();
        assert!(r <= 1e-12 * dot(&b[..n], &b[..n]).sqrt());
        assert!(x[n..].iter().all(|&v| v == 0.0));
        let mut y = vec![0.0; 2 * n];
        assert!(matches!(
            pcg(mv, jac, &b, &mut y, 2, 1e-14, 1),
            Err(PcgFailure::NotConverged { iterations: 1, residual }) if residual > 1e-14
        ));
    }
}
