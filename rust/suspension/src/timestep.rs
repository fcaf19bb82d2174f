//! The adaptive time step (spec §6): the largest step that moves nothing by more than
//! `disp_max` (in `a`) relative to the affine flow, and shears the cell by at most `disp_max`.

use crate::params::{DtRule, Params};

/// The time step (6πη0a²/F0) after an evaluation with non-affine velocities `v` (`(Ux, Uy,
/// ω − Ω∞)` per particle), radii `radii`, largest contact slip speed `max_slip` and shear rate
/// `gdot`, by `params.dt_rule`, bounded by `params.dt_max`.
pub fn time_step(params: &Params, v: &[[f64; 3]], radii: &[f64], max_slip: f64, gdot: f64) -> f64 {
    let mut vmax = max_slip;
    for (k, q) in v.iter().enumerate() {
        vmax = vmax.max((q[0] * q[0] + q[1] * q[1]).sqrt());
        if params.dt_rule == DtRule::RimSpeed {
            vmax = vmax.max(radii[k] * q[2].abs());
        }
    }
    let mut dt = params.dt_max;
    if vmax > 0.0 {
        dt = dt.min(params.disp_max / vmax);
    }
    if gdot.abs() > 0.0 {
        dt = dt.min(params.disp_max / gdot.abs());
    }
    dt
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rim_rule_counts_spin_and_lfdem_rule_does_not() {
        let mut p = Params::new(1.0);
        p.disp_max = 1e-3;
        let v = [[0.1, 0.0, 2.0], [0.0, 0.05, 0.0]];
        let radii = [1.4, 1.0];
        p.dt_rule = DtRule::Lfdem;
        assert!((time_step(&p, &v, &radii, 0.2, 0.01) - 1e-3 / 0.2).abs() < 1e-15);
        p.dt_rule = DtRule::RimSpeed;
        assert!((time_step(&p, &v, &radii, 0.2, 0.01) - 1e-3 / 2.8).abs() < 1e-15);
        // The strain bound and dt_max.
        p.dt_rule = DtRule::Lfdem;
        assert!((time_step(&p, &[[0.0; 3]], &[1.0], 0.0, 1.0) - 1e-3).abs() < 1e-15);
        assert_eq!(time_step(&p, &[[0.0; 3]], &[1.0], 0.0, 0.0), p.dt_max);
    }
}
