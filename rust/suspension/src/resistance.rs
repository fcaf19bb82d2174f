//! Pairwise near-field (lubrication) resistance functions: the singular Jeffrey–Onishi terms
//! (spec `suspension-dynamics.md` §1, the table of scalar functions), in units of 6πη0 and of the
//! small radius `a`.
//!
//! Conventions: a pair `(i, j)`, `β = a_j/a_i`, `ρ = a_i + a_j`, `n` the unit vector from i to j,
//! reduced gap `h = 2r/ρ − 2`. Index order of every coefficient array is `[11, 12, 21, 22]`
//! (1 = particle i, 2 = particle j). The regularized singular factors are `L = 1/(h + δ)` and
//! `ℓ = ln L` (0 when `L ≤ 1`). For `h ≤ 0` (contact) the factors are frozen at their `h = 0`
//! values `L = 1/δ`, `ℓ = ln(1/δ)`: this is the contact dashpot, continuous across contact.

/// Regularization `δ` and the gap at which the factors are evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singular {
    /// `1/(h + δ)` (`h` clamped to ≥ 0).
    pub l: f64,
    /// `ln(1/(h + δ))`, 0 if that is negative.
    pub log_l: f64,
}

impl Singular {
    /// Singular factors at reduced gap `h` (clamped at 0: contact dashpot) with regularization
    /// `delta > 0`.
    pub fn at(h: f64, delta: f64) -> Singular {
        let l = 1.0 / (h.max(0.0) + delta);
        let log_l = if l > 1.0 { l.ln() } else { 0.0 };
        Singular { l, log_l }
    }
}

/// Every scalar resistance function of one pair, the singular factor included, in units of
/// 6πη0 (times the appropriate power of `a`). Arrays are `[11, 12, 21, 22]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairResistance {
    /// Squeeze (normal translation), `∝ L`.
    pub xa: [f64; 4],
    /// Tangential translation, `∝ ℓ`.
    pub ya: [f64; 4],
    /// Translation–rotation coupling, `∝ ℓ`.
    pub yb: [f64; 4],
    /// Rotation, `∝ ℓ`.
    pub yc: [f64; 4],
    /// Normal force from strain, `∝ L`.
    pub xg: [f64; 4],
    /// Tangential force from strain, `∝ ℓ`.
    pub yg: [f64; 4],
    /// Torque from strain, `∝ ℓ`.
    pub yh: [f64; 4],
    /// Normal stresslet from strain, `∝ L`.
    pub xm: [f64; 4],
    /// Tangential stresslet from strain, `∝ ℓ`.
    pub ym: [f64; 4],
}

fn pow2(x: f64) -> f64 {
    x * x
}
fn pow3(x: f64) -> f64 {
    x * x * x
}

/// The g functions of the table, as functions of β (spec §1). Each returns the leading
/// coefficient(s) of the singular term.
pub mod g {
    use super::{pow2, pow3};
    /// XA: `g1 = 2β²/(1+β)³`.
    pub fn xa(b: f64) -> f64 {
        2.0 * b * b / pow3(1.0 + b)
    }
    /// YA: `g2 = (4/15)β(2+β+2β²)/(1+β)³`.
    pub fn ya(b: f64) -> f64 {
        (4.0 / 15.0) * b * (2.0 + b + 2.0 * b * b) / pow3(1.0 + b)
    }
    /// YB: `g2 = −(1/5)β(4+β)/(1+β)²`.
    pub fn yb(b: f64) -> f64 {
        -0.2 * b * (4.0 + b) / pow2(1.0 + b)
    }
    /// YC: `g2 = (2/5)β/(1+β)`.
    pub fn yc2(b: f64) -> f64 {
        0.4 * b / (1.0 + b)
    }
    /// YC: `g4 = (4/5)β²/(1+β)⁴`.
    pub fn yc4(b: f64) -> f64 {
        0.8 * b * b / pow2(pow2(1.0 + b))
    }
    /// XG: `g1 = 3β²/(1+β)³`.
    pub fn xg(b: f64) -> f64 {
        3.0 * b * b / pow3(1.0 + b)
    }
    /// YG: `g2 = (1/10)β(4−β+7β²)/(1+β)³`.
    pub fn yg(b: f64) -> f64 {
        0.1 * b * (4.0 - b + 7.0 * b * b) / pow3(1.0 + b)
    }
    /// YH: `g2 = (1/10)β(2−β)/(1+β)²`.
    pub fn yh2(b: f64) -> f64 {
        0.1 * b * (2.0 - b) / pow2(1.0 + b)
    }
    /// YH: `g5 = (1/20)β²(1+7β)/(1+β)²`.
    pub fn yh5(b: f64) -> f64 {
        0.05 * b * b * (1.0 + 7.0 * b) / pow2(1.0 + b)
    }
    /// XM: `g1 = (6/5)β²/(1+β)³`.
    pub fn xm1(b: f64) -> f64 {
        1.2 * b * b / pow3(1.0 + b)
    }
    /// XM: `g4 = (6/5)β³/(1+β)³`.
    pub fn xm4(b: f64) -> f64 {
        1.2 * b * b * b / pow3(1.0 + b)
    }
    /// YM: `g2 = (6/25)β(1−β+4β²)/(1+β)³`.
    pub fn ym2(b: f64) -> f64 {
        0.24 * b * (1.0 - b + 4.0 * b * b) / pow3(1.0 + b)
    }
    /// YM: `g5 = (3/50)β²(7−10β+7β²)/(1+β)³`.
    pub fn ym5(b: f64) -> f64 {
        0.06 * b * b * (7.0 - 10.0 * b + 7.0 * b * b) / pow3(1.0 + b)
    }
}

/// The "A pattern": `[a_i g(β), (ρ/2)(−2/(1+β)) g(β), = 12, a_j g(1/β)]`.
fn pattern_a(ai: f64, aj: f64, gf: fn(f64) -> f64) -> [f64; 4] {
    let b = aj / ai;
    let rho = ai + aj;
    let c12 = 0.5 * rho * (-2.0 / (1.0 + b)) * gf(b);
    [ai * gf(b), c12, c12, aj * gf(1.0 / b)]
}

/// The "YB pattern": `[(2/3)a_i² g(β), (ρ²/6)(−4/(1+β)²) g(β), (ρ²/6)(4β²/(1+β)²) g(1/β),
/// −(2/3)a_j² g(1/β)]`.
fn pattern_b(ai: f64, aj: f64, gf: fn(f64) -> f64) -> [f64; 4] {
    let b = aj / ai;
    let r2 = pow2(ai + aj) / 6.0;
    [
        (2.0 / 3.0) * ai * ai * gf(b),
        r2 * (-4.0 / pow2(1.0 + b)) * gf(b),
        r2 * (4.0 * b * b / pow2(1.0 + b)) * gf(1.0 / b),
        -(2.0 / 3.0) * aj * aj * gf(1.0 / b),
    ]
}

fn scaled(c: [f64; 4], f: f64) -> [f64; 4] {
    [c[0] * f, c[1] * f, c[2] * f, c[3] * f]
}

impl PairResistance {
    /// Every function of the table for radii `ai`, `aj` (in `a`) and singular factors `s`.
    pub fn new(ai: f64, aj: f64, s: Singular) -> PairResistance {
        let b = aj / ai;
        let rho = ai + aj;
        let r3 = pow3(rho) / 6.0;
        let (l, lg) = (s.l, s.log_l);
        let yc12 = r3 * g::yc4(b);
        let yc = [(4.0 / 3.0) * pow3(ai) * g::yc2(b), yc12, yc12, (4.0 / 3.0) * pow3(aj) * g::yc2(1.0 / b)];
        let yh = [
            (4.0 / 3.0) * pow3(ai) * g::yh2(b),
            r3 * (8.0 / pow3(1.0 + b)) * g::yh5(b),
            r3 * (8.0 * pow3(b) / pow3(1.0 + b)) * g::yh5(1.0 / b),
            (4.0 / 3.0) * pow3(aj) * g::yh2(1.0 / b),
        ];
        let m3 = 5.0 * pow3(rho) / 36.0 * 8.0 / pow3(1.0 + b);
        let xm12 = m3 * g::xm4(b);
        let xm = [(10.0 / 9.0) * pow3(ai) * g::xm1(b), xm12, xm12, (10.0 / 9.0) * pow3(aj) * g::xm1(1.0 / b)];
        let ym12 = m3 * g::ym5(b);
        let ym = [(10.0 / 9.0) * pow3(ai) * g::ym2(b), ym12, ym12, (10.0 / 9.0) * pow3(aj) * g::ym2(1.0 / b)];
        PairResistance {
            xa: scaled(pattern_a(ai, aj, g::xa), l),
            ya: scaled(pattern_a(ai, aj, g::ya), lg),
            yb: scaled(pattern_b(ai, aj, g::yb), lg),
            yc: scaled(yc, lg),
            xg: scaled(pattern_b(ai, aj, g::xg), l),
            yg: scaled(pattern_b(ai, aj, g::yg), lg),
            yh: scaled(yh, lg),
            xm: scaled(xm, l),
            ym: scaled(ym, lg),
        }
    }
}
