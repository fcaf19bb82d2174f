//! Assembly: every pattern pair evaluated, R_FU and the three right-hand sides at γ̇ = 1 built.

use super::{CONTACT, Configuration, Context, RATE, REPULSION, Rhs, drag};
use crate::error::SimError;
use crate::interaction::{PairEval, evaluate_pair, with_implicit_springs};
use crate::solver::BlockSystem;
use forcespace_cell::{Cell, Vec2};

/// What [`assemble`] returns: every pattern pair, the right-hand sides at γ̇ = 1, and the worst
/// (smallest-gap) pair `(i, j, h)` for error messages.
pub type Assembled = (Vec<PairEval>, Rhs, (usize, usize, f64));

/// Evaluates every pattern pair at configuration `at` (stiffness `ctx.kn`) and assembles R_FU
/// into `sys` and the right-hand sides at γ̇ = 1. Returns the pairs (in `buf`'s allocation,
/// cleared first), the right-hand sides and the worst (smallest-gap) pair `(i, j, h)`.
pub fn assemble(
    ctx: &Context,
    sys: &mut BlockSystem,
    at: &Configuration,
    buf: Vec<PairEval>,
) -> Result<Assembled, SimError> {
    let cell = Cell::lees_edwards(ctx.lx, ctx.ly, at.strain)?;
    let radii = ctx.radii;
    let (x, stretch, kn) = (at.x, at.stretch, ctx.kn);
    let pairs = ctx.map_pairs_into(buf, |k| {
        let (i, j) = ctx.pattern[k];
        let mut pe = evaluate_pair(i, j, x, radii, &cell, ctx.params, kn, stretch[k]);
        with_implicit_springs(&mut pe, radii[i], radii[j], ctx.params, kn, ctx.dt_implicit);
        pe
    });
    sys.clear();
    let mut rhs = Rhs::new(x.len());
    for (k, &a) in radii.iter().enumerate() {
        let dg = drag(a);
        sys.add_diag(k, &[[dg[0], 0.0, 0.0], [0.0, dg[1], 0.0], [0.0, 0.0, dg[2]]]);
    }
    let mut worst = (0usize, 0usize, f64::INFINITY);
    for (k, pe) in pairs.iter().enumerate() {
        if !pe.active() {
            continue;
        }
        let (i, j) = ctx.pattern[k];
        if pe.h < worst.2 {
            worst = (i, j, pe.h);
        }
        add_pair_blocks(sys, &mut rhs, k, (i, j), pe);
        add_pair_forces(&mut rhs, (i, j), (radii[i], radii[j]), pe);
    }
    Ok((pairs, rhs, worst))
}

/// Pair `k = (i, j)`'s resistance blocks (and, in an implicit evaluation, its springs'
/// stiffness blocks) into `sys`, its rate-proportional forces into the [`RATE`] column.
fn add_pair_blocks(sys: &mut BlockSystem, rhs: &mut Rhs, k: usize, (i, j): (usize, usize), pe: &PairEval) {
    sys.add_diag(i, &pe.blocks.kii);
    sys.add_diag(j, &pe.blocks.kjj);
    sys.add_pair(k, &pe.blocks.kij);
    rhs.add(RATE, i, pe.fe.0);
    rhs.add(RATE, j, pe.fe.1);
    if pe.implicit {
        sys.add_diag(i, &pe.ks.kii);
        sys.add_diag(j, &pe.ks.kjj);
        sys.add_pair(k, &pe.ks.kij);
        rhs.add(RATE, i, pe.fes.0);
        rhs.add(RATE, j, pe.fes.1);
    }
}

/// Pair `(i, j)`'s spring forces into the [`CONTACT`] column and its repulsion into the
/// [`REPULSION`] column (radii `(ai, aj)`, a).
fn add_pair_forces(rhs: &mut Rhs, (i, j): (usize, usize), (ai, aj): (f64, f64), pe: &PairEval) {
    if pe.in_contact() {
        let fi = pe.spring_on_i(ai);
        rhs.add(CONTACT, i, fi);
        let t = Vec2::new(-pe.n.y, pe.n.x);
        rhs.add(CONTACT, j, [-fi[0], -fi[1], aj * pe.ft_spring.dot(&t)]);
    }
    if pe.f_rep > 0.0 {
        let f = pe.f_rep * pe.n;
        rhs.sub(REPULSION, i, [f.x, f.y, 0.0]);
        rhs.add(REPULSION, j, [f.x, f.y, 0.0]);
    }
}
