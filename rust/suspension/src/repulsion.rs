//! Exponential (screened electrostatic) repulsion, spec §4 and the supplement:
//! `|F_R| = F0 · (a_i a_j/(a_i + a_j)) · exp(−g/λ)` with the surface gap `g = r − a_i − a_j`,
//! frozen at its contact value `F0 a_i a_j/(a_i + a_j)` for `g ≤ 0`. The prefactor
//! `a_i a_j/(a_i + a_j)` (1/2 for two small particles) is LF_DEM's: it reproduces the repulsive
//! force magnitudes of the LF_DEM sample (`shared/reference/lfdem-sample`) to 1e-6.
//! The force of i on j is `+|F_R| n` (pushes j away from i).

/// Magnitude of the repulsion (F0) at surface gap `g` (in `a`), screening length `lambda`.
pub fn magnitude(ai: f64, aj: f64, g: f64, lambda: f64) -> f64 {
    let pref = ai * aj / (ai + aj);
    if g <= 0.0 { pref } else { pref * (-g / lambda).exp() }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn contact_value_and_decay() {
        assert_eq!(magnitude(1.0, 1.0, -0.01, 0.02), 0.5);
        let r = magnitude(1.0, 1.4, 0.02, 0.02) / magnitude(1.0, 1.4, 0.0, 0.02);
        assert!((r - (-1.0f64).exp()).abs() < 1e-15);
    }
}
