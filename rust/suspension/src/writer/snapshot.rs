//! The snapshot writer: every interacting pair with the force of i on j split by kind
//! (contact springs and dashpots, repulsion, lubrication), and its inverse, the spring stretch
//! of a contact from its recorded tangential force.

use crate::contact::state;
use crate::eval::Eval;
use crate::interaction::PairEval;
use crate::state::State;
use forcespace_cell::{Cell, Vec2};

/// A snapshot: every interacting pair with the force of i on j by kind (F0).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Strain.
    pub strain: f64,
    /// Shear rate.
    pub gdot: f64,
    /// `[Lx, Ly, Δ]`.
    pub cell: [f64; 3],
    /// Positions.
    pub positions: Vec<Vec2>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Total velocities (affine included).
    pub velocities: Vec<Vec2>,
    /// Total angular velocities.
    pub omegas: Vec<f64>,
    /// Pairs `(i, j)`.
    pub pairs: Vec<(usize, usize)>,
    /// Normal contact force (spring + dashpot normal part) of i on j.
    pub contact_normal: Vec<Vec2>,
    /// Tangential contact force (spring + dashpot tangential part) of i on j.
    pub contact_tangential: Vec<Vec2>,
    /// Repulsion of i on j.
    pub repulsion: Vec<Vec2>,
    /// Lubrication force of i on j (pairs not in contact).
    pub lubrication: Vec<Vec2>,
    /// The dashpot's part of `contact_normal + contact_tangential` (pairs in contact; zero
    /// otherwise), of i on j.
    pub dashpot: Vec<Vec2>,
    /// Contact state (0..3).
    pub contact_state: Vec<i8>,
    /// One-body drag force on each particle, `−a_i (U_i − U∞)` (for balance checks).
    pub drag: Vec<Vec2>,
}

/// The snapshot of state `st` (cell `cell`; its matrix pattern built) from the evaluation `e`
/// at it.
pub fn snapshot(st: &State, e: &Eval, cell: &Cell) -> Snapshot {
    let mut out = Snapshot {
        strain: st.strain,
        gdot: e.gdot,
        cell: [st.lx, st.ly, cell.b().x],
        positions: st.positions.clone(),
        radii: st.radii.clone(),
        velocities: st.positions.iter().zip(&e.v).map(|(p, q)| Vec2::new(q[0] + e.gdot * p.y, q[1])).collect(),
        omegas: e.v.iter().map(|q| q[2] - 0.5 * e.gdot).collect(),
        pairs: Vec::new(),
        contact_normal: Vec::new(),
        contact_tangential: Vec::new(),
        repulsion: Vec::new(),
        lubrication: Vec::new(),
        dashpot: Vec::new(),
        contact_state: Vec::new(),
        drag: st.radii.iter().zip(&e.v).map(|(a, q)| -*a * Vec2::new(q[0], q[1])).collect(),
    };
    for (k, &(i, j)) in st.pairs.built().pairs.iter().enumerate() {
        let pe = &e.pairs[k];
        if !pe.active() {
            continue;
        }
        let hj = pe.hydro_on_j(e.v[i], e.v[j], e.gdot);
        let hydro_j = Vec2::new(hj[0], hj[1]);
        out.pairs.push((i, j));
        out.repulsion.push(pe.f_rep * pe.n);
        if pe.in_contact() {
            let hn = hydro_j.dot(&pe.n) * pe.n;
            out.contact_normal.push(pe.fn_spring * pe.n + hn);
            out.contact_tangential.push(-pe.ft_spring + (hydro_j - hn));
            out.lubrication.push(Vec2::zeros());
            out.dashpot.push(hydro_j);
            out.contact_state.push(pe.state);
        } else {
            out.contact_normal.push(Vec2::zeros());
            out.contact_tangential.push(Vec2::zeros());
            out.lubrication.push(hydro_j);
            out.dashpot.push(Vec2::zeros());
            out.contact_state.push(state::NONE);
        }
    }
    out
}

/// The tangential spring stretch (a) of contact `pe` whose total tangential contact force of i
/// on j is `f` (F0, springs + dashpot; its normal part is dropped), at the pair's non-affine
/// velocities `(vi, vj)` and shear rate `gdot`: the dashpot's part recomputed and removed, the
/// spring's force on i divided by the tangential stiffness `kt_half` = k_t ρ/2 (F0/a).
pub fn stretch_from_force(pe: &PairEval, (vi, vj): ([f64; 3], [f64; 3]), gdot: f64, f: Vec2, kt_half: f64) -> Vec2 {
    let h = pe.hydro_on_j(vi, vj, gdot);
    let hj = Vec2::new(h[0], h[1]);
    let ht = hj - hj.dot(&pe.n) * pe.n;
    let ft = f - f.dot(&pe.n) * pe.n;
    let spring_on_i = ht - ft;
    spring_on_i / kt_half
}
