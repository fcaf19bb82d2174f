//! 2D symmetric tensors and the virial of a pair force (spec §3 "Stress contributions").
//!
//! Convention: `[xx, xy, yy]`, tensile positive. The virial of the force `f` of i on j at
//! separation `r = x_j − x_i` is `r ⊗ f` (symmetrized); it enters the stress with a minus sign,
//! so that repulsion gives a positive pressure `P = −(σ_xx + σ_yy)/2`.

use forcespace_cell::Vec2;

/// A 2D symmetric tensor `[xx, xy, yy]`.
pub type Sym2 = [f64; 3];

/// `a += s·b`.
pub fn add_scaled(a: &mut Sym2, b: &Sym2, s: f64) {
    for k in 0..3 {
        a[k] += s * b[k];
    }
}

/// Virial `r ⊗ f` symmetrized, `[xx, xy, yy]`.
pub fn virial(r: Vec2, f: Vec2) -> Sym2 {
    [r.x * f.x, 0.5 * (r.x * f.y + r.y * f.x), r.y * f.y]
}
