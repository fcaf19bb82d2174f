//! The automatic stiffness ([`Stiffness::Auto`]), an updater run after every step: stiffer at
//! once when a window's largest overlap passes 0.9·max_overlap, softer when
//! [`SOFTEN_WINDOWS`] windows in a row stay below `min_overlap` with contacts present; nothing
//! from `stiffness_freeze_strain` on.

use crate::params::{Params, SOFTEN_WINDOWS, Stiffness};
use crate::state::State;

/// Updates `st.kn` and the stiffness windows of `st.carry` after a step whose start evaluation
/// had largest overlap `max_overlap` (reduced); returns whether k_n changed (a held
/// factorization is then stale: k_n scales the relaxation dashpot's blocks).
pub fn update(params: &Params, st: &mut State, max_overlap: f64) -> bool {
    let kn0 = st.kn;
    adapt_kn(params, st, max_overlap);
    st.kn != kn0
}

fn adapt_kn(params: &Params, st: &mut State, e_max_overlap: f64) {
    let Stiffness::Auto { max_overlap, window, .. } = params.stiffness else { return };
    if params.stiffness_freeze_strain.is_some_and(|g| st.strain >= g) {
        return;
    }
    let c = &mut st.carry;
    c.window_overlap = c.window_overlap.max(e_max_overlap);
    if st.step % window != 0 {
        return;
    }
    let w = c.window_overlap;
    c.window_overlap = 0.0;
    if w > 0.9 * max_overlap {
        let f = (w / (0.6 * max_overlap)).clamp(1.25, 4.0);
        st.kn *= f;
        c.soften_windows = 0;
        c.soften_overlap = 0.0;
        return;
    }
    let min_overlap = params.min_overlap;
    if min_overlap > 0.0 && w > 0.0 && w < min_overlap {
        c.soften_windows += 1;
        c.soften_overlap = c.soften_overlap.max(w);
        if c.soften_windows >= SOFTEN_WINDOWS {
            // The overlap of a contact at a given force scales as 1/k_n.
            let target = 0.5 * (min_overlap + max_overlap);
            let f = (c.soften_overlap / target).clamp(0.1, 1.0);
            // Never below the floor (and never raised by it: k_n ≥ kn_min already).
            st.kn = (st.kn * f).max(params.kn_min.min(st.kn));
            c.soften_windows = 0;
            c.soften_overlap = 0.0;
        }
    } else {
        c.soften_windows = 0;
        c.soften_overlap = 0.0;
    }
}
