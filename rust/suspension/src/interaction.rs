//! One pair of the matrix pattern at one evaluation: geometry, the hydrodynamic model that acts
//! on it (lubrication, or the contact dashpot while it is in contact), its 3×3 resistance
//! blocks, the rate-proportional forcing at γ̇ = 1, the contact springs (Coulomb applied) and the
//! repulsion. A pure function of the positions, the pair's tangential stretch and the
//! parameters ([`evaluate_pair`]), so that pairs can be evaluated in any order or in parallel.
//!
//! Conventions: `d = x_j − x_i` (minimum image), `n = d/|d|` from i to j, `h = 2|d|/ρ − 2`.
//! Forces are `(Fx, Fy, T)` triples; "of i on j" means acting on j. The hydrodynamic force on
//! j of a pair at non-affine velocities `q` and shear rate γ̇ is `γ̇ fe_j − (K q)_j` for every
//! model ([`PairEval::hydro_on_j`]).

use crate::contact::{self, Springs};
use crate::dashpot;
use crate::pair::{self, PairBlocks};
use crate::params::{Dashpot, Params, RotationStresslet};
use crate::repulsion;
use crate::resistance::{PairResistance, Singular};
use crate::stress::{Sym2, virial};
use forcespace_cell::{Cell, Vec2};

/// Which hydrodynamic model acts on a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PairModel {
    /// Not interacting (beyond the lubrication range): carries no data.
    #[default]
    Inactive,
    /// Lubrication, `h > 0`.
    Lubrication,
    /// In contact, [`Dashpot::Lubrication`]: the lubrication frozen at `h = 0`.
    FrozenLubrication,
    /// In contact, [`Dashpot::Relaxation`].
    RelaxationDashpot,
}

/// Everything one evaluation needs of one pattern pair.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairEval {
    /// Model (Inactive: the rest is not set).
    pub model: PairModel,
    /// `x_j − x_i`, minimum image (a).
    pub d: Vec2,
    /// Unit vector i → j.
    pub n: Vec2,
    /// Reduced gap.
    pub h: f64,
    /// Resistance functions of the model.
    pub res: PairResistance,
    /// Blocks of R_FU.
    pub blocks: PairBlocks,
    /// Rate-proportional forcing at γ̇ = 1 on i and j: `R_FE:E` (lubrication models) or
    /// `−K q∞` (relaxation dashpot).
    pub fe: ([f64; 3], [f64; 3]),
    /// Strain stresslet at γ̇ = 1 (F0·a; lubrication models only).
    pub se: Sym2,
    /// Spring normal force magnitude (F0, ≥ 0; the force of i on j is `fn_spring n`).
    pub fn_spring: f64,
    /// Spring tangential force on i (F0; of i on j: `−ft_spring`).
    pub ft_spring: Vec2,
    /// Repulsion magnitude (F0; of i on j: `f_rep n`).
    pub f_rep: f64,
    /// Contact state code ([`contact::state`]).
    pub state: i8,
    /// Tangential stretch after Coulomb (contacts).
    pub xi: Vec2,
    /// Slip velocity of j relative to i (contacts; set after the solve).
    pub slip: Vec2,
    /// Whether the implicit spring step acts on the pair ([`with_implicit_springs`]): then
    /// `ks` and `fes` are set.
    pub implicit: bool,
    /// `dt K`: the contact springs' linearised stiffness times the implicit step length
    /// ([`crate::contact_stiffness`]), in the resistance's units.
    pub ks: PairBlocks,
    /// `−dt K q∞` on i and j at γ̇ = 1: the springs' response to the affine flow over the step.
    pub fes: ([f64; 3], [f64; 3]),
}

impl PairEval {
    /// Whether the pair interacts (within the lubrication range or in contact).
    pub fn active(&self) -> bool {
        self.model != PairModel::Inactive
    }

    /// Whether the pair is in contact (`h ≤ 0`).
    pub fn in_contact(&self) -> bool {
        matches!(self.model, PairModel::FrozenLubrication | PairModel::RelaxationDashpot)
    }

    /// Hydrodynamic (lubrication or dashpot) force and torque on j, `γ̇ fe_j − (K q)_j`, at
    /// non-affine velocities `qi`, `qj` and shear rate `gdot`.
    pub fn hydro_on_j(&self, qi: [f64; 3], qj: [f64; 3], gdot: f64) -> [f64; 3] {
        let (_, kj) = self.blocks.apply(qi, qj);
        [gdot * self.fe.1[0] - kj[0], gdot * self.fe.1[1] - kj[1], gdot * self.fe.1[2] - kj[2]]
    }

    /// Hydrodynamic stress of the pair (F0·a, tensile positive, `[xx, xy, yy]`) at non-affine
    /// velocities `qi`, `qj` and shear rate `gdot`: the stresslets `γ̇ R_SE:E − R_SU q` of the
    /// lubrication models (rotation term by `rot`), or the virial `−d ⊗ F_ij` of the relaxation
    /// dashpot's force.
    pub fn hydro_stress(&self, qi: [f64; 3], qj: [f64; 3], gdot: f64, rot: RotationStresslet) -> Sym2 {
        match self.model {
            PairModel::Inactive => [0.0; 3],
            PairModel::RelaxationDashpot => {
                let f = self.hydro_on_j(qi, qj, gdot);
                virial(self.d, Vec2::new(f[0], f[1])).map(|v| -v)
            }
            _ => {
                let mut s = pair::velocity_stresslet(&self.res, self.n, qi, qj, rot);
                for c in 0..3 {
                    s[c] += gdot * self.se[c];
                }
                s
            }
        }
    }

    /// The implicit step's spring force increment on j, `γ̇ fes_j − (dt K q)_j` (the force of
    /// i on j, and the torque on j), at non-affine velocities `qi`, `qj` and shear rate `gdot`;
    /// zero unless [`PairEval::implicit`].
    pub fn spring_increment_on_j(&self, qi: [f64; 3], qj: [f64; 3], gdot: f64) -> [f64; 3] {
        if !self.implicit {
            return [0.0; 3];
        }
        let (_, kj) = self.ks.apply(qi, qj);
        [gdot * self.fes.1[0] - kj[0], gdot * self.fes.1[1] - kj[1], gdot * self.fes.1[2] - kj[2]]
    }

    /// Virial stress (F0·a) of [`PairEval::spring_increment_on_j`]: `−d ⊗ ΔF_ij` (its forces on
    /// i and j are equal and opposite).
    pub fn spring_increment_stress(&self, qi: [f64; 3], qj: [f64; 3], gdot: f64) -> Sym2 {
        if !self.implicit {
            return [0.0; 3];
        }
        let f = self.spring_increment_on_j(qi, qj, gdot);
        virial(self.d, Vec2::new(f[0], f[1])).map(|v| -v)
    }

    /// Virial stress of the springs (F0·a): `−d ⊗ (F_n n − F_t)`.
    pub fn spring_stress(&self) -> Sym2 {
        if !self.in_contact() {
            return [0.0; 3];
        }
        virial(self.d, self.fn_spring * self.n - self.ft_spring).map(|v| -v)
    }

    /// Virial stress of the repulsion (F0·a).
    pub fn repulsion_stress(&self) -> Sym2 {
        if self.f_rep > 0.0 { virial(self.d, self.f_rep * self.n).map(|v| -v) } else { [0.0; 3] }
    }

    /// Spring force and torque on i (contact column of the right-hand side); on j the force
    /// is opposite and the torque `a_j F_t·t`.
    pub fn spring_on_i(&self, ai: f64) -> [f64; 3] {
        let t = Vec2::new(-self.n.y, self.n.x);
        let f = -self.fn_spring * self.n + self.ft_spring;
        [f.x, f.y, ai * self.ft_spring.dot(&t)]
    }
}

/// The contact springs at stiffness `kn`.
pub fn springs(params: &Params, kn: f64) -> Springs {
    Springs { kn, kt: params.kt_ratio * kn, mu: params.mu_f }
}

/// Puts the implicit spring step into a contact pair `pe` (i, j with radii `ai`, `aj`) at
/// stiffness `kn` and step length `dt` (6πη0a²/F0): `pe.ks = dt K`, `pe.fes = −dt K q∞`, with
/// the normal stiffness `k_n ρ/2` and, for a sticking frictional contact, the tangential
/// `k_t ρ/2` ([`crate::contact_stiffness`]: sliding contacts get none). Pairs not in contact,
/// and `dt ≤ 0`, are left explicit.
pub fn with_implicit_springs(pe: &mut PairEval, ai: f64, aj: f64, params: &Params, kn: f64, dt: f64) {
    if !pe.in_contact() || dt <= 0.0 {
        return;
    }
    let half = 0.5 * (ai + aj);
    let kt_eff = if pe.state == contact::state::STICKING { params.kt_ratio * kn * half } else { 0.0 };
    let k = crate::contact_stiffness::blocks(ai, aj, pe.n, kn * half, kt_eff);
    pe.ks = crate::contact_stiffness::scaled(&k, dt);
    pe.fes = dashpot::affine_forcing(&pe.ks, pe.d);
    pe.implicit = true;
}

/// Evaluates pattern pair `(i, j)` at positions `x` in `cell`, with the pair's stretch
/// `stretch` (None: not in contact before), stiffness `kn`.
pub fn evaluate_pair(
    i: usize,
    j: usize,
    x: &[Vec2],
    radii: &[f64],
    cell: &Cell,
    params: &Params,
    kn: f64,
    stretch: Option<Vec2>,
) -> PairEval {
    let (d, _) = cell.minimum_image(x[j] - x[i]);
    let r = d.norm();
    let (ai, aj) = (radii[i], radii[j]);
    let rho = ai + aj;
    let h = 2.0 * r / rho - 2.0;
    if h > params.h_max {
        return PairEval::default();
    }
    let n = d / r;
    let (model, res) = if h > 0.0 {
        (PairModel::Lubrication, PairResistance::new(ai, aj, Singular::at(h, params.delta)))
    } else {
        match params.dashpot {
            Dashpot::Lubrication => {
                (PairModel::FrozenLubrication, PairResistance::new(ai, aj, Singular::at(h, params.delta)))
            }
            Dashpot::Relaxation { time } => {
                (PairModel::RelaxationDashpot, dashpot::relaxation_resistance(ai, aj, kn, time, params.delta))
            }
        }
    };
    let blocks = PairBlocks::new(&res, n);
    let (fe, se) = match model {
        PairModel::RelaxationDashpot => (dashpot::affine_forcing(&blocks, d), [0.0; 3]),
        _ => (pair::strain_forces(&res, n), pair::strain_stresslet(&res, n)),
    };
    let mut pe = PairEval { model, d, n, h, res, blocks, fe, se, ..Default::default() };
    if h <= 0.0 {
        let xi0 = contact::project(stretch.unwrap_or_else(Vec2::zeros), n);
        let (cf, xi, st) = contact::forces(&springs(params, kn), rho, h, xi0);
        pe.fn_spring = cf.fn_mag;
        pe.ft_spring = cf.ft;
        pe.xi = xi;
        pe.state = st;
    }
    if params.repulsion {
        pe.f_rep = repulsion::magnitude(ai, aj, r - rho, params.lambda);
    }
    pe
}
