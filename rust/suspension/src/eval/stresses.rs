//! The stresses of the solved columns, γ̇ and the final velocities ([`stresses`]); the total
//! stress recomputed from them by mechanism, contact statistics and slip velocities
//! ([`diagnostics`]).

use super::{CONTACT, Context, RATE, REPULSION, Rhs, SIX_PI, StressParts};
use crate::error::SimError;
use crate::interaction::PairEval;
use crate::protocol::Control;
use crate::stress::{Sym2, add_scaled};
use forcespace_cell::Vec2;

/// The stresses of the three solved columns, γ̇ from the imposed stress (or the imposed γ̇
/// under rate control, `ctx.control`), and the final
/// non-affine velocities `v = γ̇ q_rate + q_contact + q_repulsion`.
pub fn stresses(ctx: &Context, pairs: &[PairEval], q: &Rhs, strain: f64) -> Result<ColumnStresses, SimError> {
    let p = ctx.params;
    let rot = p.rotation_stresslet;
    let per_pair = ctx.map_pairs(|k| {
        let pe = &pairs[k];
        if !pe.active() {
            return None;
        }
        let (i, j) = ctx.pattern[k];
        let h = [
            pe.hydro_stress(q.get(RATE, i), q.get(RATE, j), 1.0, rot),
            pe.hydro_stress(q.get(CONTACT, i), q.get(CONTACT, j), 0.0, rot),
            pe.hydro_stress(q.get(REPULSION, i), q.get(REPULSION, j), 0.0, rot),
        ];
        let inc = if pe.implicit {
            Some([
                pe.spring_increment_stress(q.get(RATE, i), q.get(RATE, j), 1.0),
                pe.spring_increment_stress(q.get(CONTACT, i), q.get(CONTACT, j), 0.0),
                pe.spring_increment_stress(q.get(REPULSION, i), q.get(REPULSION, j), 0.0),
            ])
        } else {
            None
        };
        Some((h, pe.spring_stress(), pe.repulsion_stress(), pe.in_contact(), inc))
    });
    let mut cols: [Sym2; 3] = [[0.0; 3]; 3];
    let mut dash: [Sym2; 3] = [[0.0; 3]; 3];
    let mut imp: [Sym2; 3] = [[0.0; 3]; 3];
    for (h, spring, rep, contact, inc) in per_pair.iter().flatten() {
        for c in 0..3 {
            add_scaled(&mut cols[c], &h[c], 1.0);
            if *contact {
                add_scaled(&mut dash[c], &h[c], 1.0);
            }
            if let Some(inc) = inc {
                add_scaled(&mut cols[c], &inc[c], 1.0);
                add_scaled(&mut imp[c], &inc[c], 1.0);
            }
        }
        add_scaled(&mut cols[CONTACT], spring, 1.0);
        add_scaled(&mut cols[REPULSION], rep, 1.0);
    }
    let scale = SIX_PI / (ctx.lx * ctx.ly);
    let mut sigma_rate = [0.0, 1.0, 0.0];
    add_scaled(&mut sigma_rate, &cols[RATE], scale);
    let sigma_contact = cols[CONTACT].map(|v| v * scale);
    let sigma_rep = cols[REPULSION].map(|v| v * scale);
    let dash = dash.map(|d| d.map(|v| v * scale));
    let imp = imp.map(|d| d.map(|v| v * scale));
    let gdot = match ctx.control {
        Control::Stress(stress) => (stress - sigma_contact[1] - sigma_rep[1]) / sigma_rate[1],
        Control::Rate(rate) => rate,
    };
    if !gdot.is_finite() {
        return Err(SimError::NonFinite { what: "shear rate", step: ctx.step, strain });
    }
    let v: Vec<[f64; 3]> = (0..ctx.radii.len())
        .map(|k| {
            let (a, b, c) = (q.get(RATE, k), q.get(CONTACT, k), q.get(REPULSION, k));
            [gdot * a[0] + b[0] + c[0], gdot * a[1] + b[1] + c[1], gdot * a[2] + b[2] + c[2]]
        })
        .collect();
    Ok(ColumnStresses { gdot, v, columns: [sigma_rate, sigma_contact, sigma_rep], dashpot: dash, implicit: imp })
}

/// What [`stresses`] returns (σ0).
pub struct ColumnStresses {
    /// Shear rate.
    pub gdot: f64,
    /// Final non-affine velocities.
    pub v: Vec<[f64; 3]>,
    /// `[σ_rate per unit γ̇ (solvent included), σ_contact, σ_rep]`: the stress of each column.
    pub columns: [Sym2; 3],
    /// The dashpots' share of each column.
    pub dashpot: [Sym2; 3],
    /// The implicit spring increments' share of each column.
    pub implicit: [Sym2; 3],
}

/// Contact statistics, slip velocities (stored in `pairs`) and the total stress recomputed
/// from the final velocities `v` at shear rate `gdot`, by mechanism (σ0).
pub struct Diagnostics {
    /// Total stress, σ0.
    pub sigma_total: Sym2,
    /// The total by mechanism, σ0.
    pub parts: StressParts,
    /// Contacts.
    pub n_contacts: usize,
    /// Frictional contacts.
    pub n_frictional: usize,
    /// Interacting pairs.
    pub n_interactions: usize,
    /// Largest overlap.
    pub max_overlap: f64,
    /// Smallest reduced gap.
    pub min_gap: f64,
    /// Largest slip speed.
    pub max_slip: f64,
    /// Largest Coulomb ratio.
    pub max_coulomb: f64,
}

/// See [`Diagnostics`].
pub fn diagnostics(ctx: &Context, pairs: &mut [PairEval], v: &[[f64; 3]], gdot: f64) -> Diagnostics {
    let p = ctx.params;
    let rot = p.rotation_stresslet;
    let radii = ctx.radii;
    let per_pair = ctx.map_pairs(|k| {
        let pe = &pairs[k];
        if !pe.active() {
            return None;
        }
        let (i, j) = ctx.pattern[k];
        let hydro = pe.hydro_stress(v[i], v[j], gdot, rot);
        let slip = if pe.in_contact() && p.mu_f > 0.0 {
            // Total relative velocity of j's image and i, total rotations.
            let du = Vec2::new(v[j][0] - v[i][0] + gdot * pe.d.y, v[j][1] - v[i][1]);
            crate::contact::slip_velocity(du, v[i][2] - 0.5 * gdot, v[j][2] - 0.5 * gdot, radii[i], radii[j], pe.n)
        } else {
            Vec2::zeros()
        };
        let mut spring = pe.spring_stress();
        if pe.implicit {
            add_scaled(&mut spring, &pe.spring_increment_stress(v[i], v[j], gdot), 1.0);
        }
        Some((hydro, spring, pe.repulsion_stress(), slip))
    });
    let mut parts = StressParts { hydro: [0.0, gdot, 0.0], ..Default::default() };
    let mut sums = StressParts::default();
    let (mut n_contacts, mut n_fric, mut n_int) = (0, 0, 0);
    let (mut max_ov, mut min_gap, mut max_slip, mut max_coul) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
    for (k, item) in per_pair.into_iter().enumerate() {
        let Some((hydro, spring, rep, slip)) = item else { continue };
        let pe = &mut pairs[k];
        n_int += 1;
        min_gap = min_gap.min(pe.h);
        if pe.in_contact() {
            add_scaled(&mut sums.dashpot, &hydro, 1.0);
            n_contacts += 1;
            max_ov = max_ov.max(-pe.h);
            if pe.ft_spring.norm() > 0.0 {
                n_fric += 1;
            }
            if p.mu_f > 0.0 && pe.fn_spring > 0.0 {
                max_coul = max_coul.max(pe.ft_spring.norm() / (p.mu_f * pe.fn_spring));
            }
            pe.slip = slip;
            max_slip = max_slip.max(slip.norm());
        } else {
            add_scaled(&mut sums.hydro, &hydro, 1.0);
        }
        add_scaled(&mut sums.contact, &spring, 1.0);
        add_scaled(&mut sums.repulsion, &rep, 1.0);
    }
    let scale = SIX_PI / (ctx.lx * ctx.ly);
    add_scaled(&mut parts.hydro, &sums.hydro, scale);
    parts.dashpot = sums.dashpot.map(|x| x * scale);
    parts.contact = sums.contact.map(|x| x * scale);
    parts.repulsion = sums.repulsion.map(|x| x * scale);
    let mut sigma_total = [0.0; 3];
    for s in [&parts.hydro, &parts.dashpot, &parts.contact, &parts.repulsion] {
        add_scaled(&mut sigma_total, s, 1.0);
    }
    Diagnostics {
        sigma_total,
        parts,
        n_contacts,
        n_frictional: n_fric,
        n_interactions: n_int,
        max_overlap: max_ov,
        min_gap,
        max_slip,
        max_coulomb: max_coul,
    }
}
