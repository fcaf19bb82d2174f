//! The solves: one factorization and three back-solves, or conjugate gradients preconditioned
//! with an earlier factorization; the residual of each.

use super::{Context, Rhs, Workspace, drag};
use crate::error::SimError;
use crate::interaction::PairEval;
use crate::params::Params;
use crate::pcg::PcgFailure;

/// Factorizes R_FU and solves the three columns in place; returns the largest relative
/// residual `|R q − b|/|b|`, recomputed from the pair blocks (independent of the factor), when
/// `ctx.check_residual` (else None; non-finite velocities are an error either way).
/// Times the factorization and the solves into `ws.timings`.
///
/// Factorization reuse ([`Params::factor_reuse_tol`] > 0 and `ctx.factor_reuse`): when `sys`
/// holds a factorization (of an earlier evaluation on the same pattern: a new pattern has
/// none) and no refactorization is pending, the columns are solved by conjugate gradients
/// preconditioned with it ([`crate::solver::BlockSystem::pcg_solve`]), from the previous evaluation's solution
/// of each column (zero at the first, or where it is worse than zero), to `factor_reuse_tol`;
/// a solve that took more than `factor_reuse_refactor_iter` iterations makes the next
/// evaluation refactorize; one that did not converge in `factor_reuse_max_iter` is redone by
/// a factorization and a direct solve. Every decision depends on the evaluations' values
/// only: bitwise reproducible.
pub fn solve(
    ctx: &Context,
    ws: &mut Workspace,
    pairs: &[PairEval],
    rhs: &mut Rhs,
    worst: (usize, usize, f64),
    strain: f64,
) -> Result<Option<f64>, SimError> {
    let b = if ctx.check_residual { Some(rhs.clone()) } else { None };
    let p = ctx.params;
    let reuse_on = ctx.factor_reuse && p.factor_reuse_tol > 0.0;
    ws.reuse.counts.solves += 1;
    let mut solved = false;
    let t_start = std::time::Instant::now();
    let mut t1 = t_start;
    if reuse_on && ws.sys.has_factor() && !ws.reuse.refactor_next {
        solved = solve_reused(p, ws, rhs);
        t1 = std::time::Instant::now();
        let dt = (t1 - t_start).as_secs_f64();
        ws.reuse.counts.pcg_seconds += dt;
        ws.timings.solves += dt;
    }
    if !solved {
        solve_direct(ctx, ws, rhs, worst, strain, t1)?;
    }
    let t2 = std::time::Instant::now();
    if reuse_on {
        ws.reuse.prev = Some(rhs.data.clone());
    }
    if rhs.data.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite { what: "velocity", step: ctx.step, strain });
    }
    let Some(b) = b else {
        return Ok(None);
    };
    let r = applied_resistance(ctx, pairs, rhs);
    let mut residual: f64 = 0.0;
    let t3 = std::time::Instant::now();
    for col in 0..3 {
        let bn: f64 = b.column(col).iter().map(|v| v * v).sum::<f64>().sqrt();
        if bn > 0.0 {
            let rn: f64 = r.column(col).iter().zip(b.column(col)).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
            residual = residual.max(rn / bn);
        }
    }
    ws.timings.rest += t3.elapsed().as_secs_f64() + (t3 - t2).as_secs_f64();
    Ok(Some(residual))
}

/// Conjugate gradients preconditioned with the held factorization, from the previous solution
/// (or zero), into `rhs` when they converge; counts the attempt. Returns whether it converged.
fn solve_reused(p: &Params, ws: &mut Workspace, rhs: &mut Rhs) -> bool {
    let reuse = &mut *ws.reuse;
    let mut x = reuse.prev.take().unwrap_or_else(|| vec![0.0; rhs.data.len()]);
    let out = ws.sys.pcg_solve(&rhs.data, &mut x, 3, p.factor_reuse_tol, p.factor_reuse_max_iter as usize);
    let its = match out {
        Ok(it) => it,
        Err(PcgFailure::NotConverged { iterations, .. } | PcgFailure::Breakdown { iterations }) => iterations,
    };
    reuse.counts.pcg_iterations += its as u64;
    if out.is_ok() {
        rhs.data.copy_from_slice(&x);
        reuse.counts.pcg_solves += 1;
        reuse.refactor_next = its > p.factor_reuse_refactor_iter as usize;
        true
    } else {
        reuse.counts.pcg_failures += 1;
        false
    }
}

/// A numeric factorization and the three back-solves in place (timed from `t1`); a failed
/// factorization names the worst pair.
fn solve_direct(
    ctx: &Context,
    ws: &mut Workspace,
    rhs: &mut Rhs,
    worst: (usize, usize, f64),
    strain: f64,
    t1: std::time::Instant,
) -> Result<(), SimError> {
    ws.sys.factor_on(ctx.pool).map_err(|e| SimError::Factorization {
        step: ctx.step,
        strain,
        i: worst.0,
        j: worst.1,
        gap: worst.2,
        detail: e.to_string(),
    })?;
    ws.reuse.counts.factorizations += 1;
    ws.reuse.refactor_next = false;
    let t2 = std::time::Instant::now();
    ws.sys.solve(&mut rhs.data, 3);
    let t3 = std::time::Instant::now();
    ws.timings.factorization += (t2 - t1).as_secs_f64();
    ws.timings.solves += (t3 - t2).as_secs_f64();
    Ok(())
}

/// `R q` for the three solved columns `q`, recomputed from the drag and the pair blocks (the
/// implicit springs' included), in one pass over the pairs.
fn applied_resistance(ctx: &Context, pairs: &[PairEval], q: &Rhs) -> Rhs {
    let mut r = Rhs::new(ctx.radii.len());
    for (k, &a) in ctx.radii.iter().enumerate() {
        let dg = drag(a);
        for col in 0..3 {
            let qk = q.get(col, k);
            r.add(col, k, [dg[0] * qk[0], dg[1] * qk[1], dg[2] * qk[2]]);
        }
    }
    let applied = ctx.map_pairs(|k| {
        let pe = &pairs[k];
        if !pe.active() {
            return None;
        }
        let (i, j) = ctx.pattern[k];
        Some([0, 1, 2].map(|col| {
            let (qi, qj) = (q.get(col, i), q.get(col, j));
            let (mut fi, mut fj) = pe.blocks.apply(qi, qj);
            if pe.implicit {
                let (si, sj) = pe.ks.apply(qi, qj);
                for c in 0..3 {
                    fi[c] += si[c];
                    fj[c] += sj[c];
                }
            }
            (fi, fj)
        }))
    });
    for (k, a) in applied.iter().enumerate() {
        if let Some(cols) = a {
            let (i, j) = ctx.pattern[k];
            for (col, (fi, fj)) in cols.iter().enumerate() {
                r.add(col, i, *fi);
                r.add(col, j, *fj);
            }
        }
    }
    r
}
