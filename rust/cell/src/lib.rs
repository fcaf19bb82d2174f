//! Periodic parallelogram cells shared by both engines of forcespace.
//!
//! * The **Lees–Edwards box** of the suspension simulator: lattice vectors
//!   `a = (Lx, 0)` and `b = (Δ, Ly)` with `Δ = γ Ly mod Lx` (γ the accumulated strain);
//!   crossing the cell once in +y (image offset `n_b = +1`) shifts x by Δ and the x velocity
//!   by `γ̇ Ly`.
//! * The **force-space box** of the tiling and of the vertex gas: the parallelogram spanned by
//!   the columns `Γx`, `Γy` of Γ (strongly skewed: for μ = 0.3 they are far from orthogonal).
//!
//! Conventions used throughout:
//! * Points are Cartesian [`Vec2`]; a *difference* `d = x_j − x_i` points from i to j.
//! * An **image offset** `[n_a, n_b]` (integers) refers to the cell's own lattice vectors as given
//!   by the user, `a` first: the minimum image of `d` is `d + n_a a + n_b b`.
//! * Lengths are in whatever unit the caller's points are in (particle radius `a` for the
//!   simulator, mean edge force for the force box); nothing here rescales.
//!
//! The minimum image is **exact** for every cell shape: the lattice basis is Lagrange–Gauss
//! reduced once, and the nearest image is chosen among the corners of the reduced fundamental
//! parallelogram that contains the point (rounding the fractional coordinates of a skewed basis is
//! not enough). Cell lists ([`CellList`]) bin points along the reduced basis with bins at least
//! the cut-off wide in both perpendicular directions.
#![warn(missing_docs)]

mod cell;
mod error;
mod list;

pub use cell::{Cell, Vec2};
pub use error::CellError;
pub use list::{CellList, Pair};

/// All pairs `i < j` whose minimum-image distance is `< cutoff`, by brute force over the
/// `(2k+1)²` images around the rounded fractional coordinates in the user basis. O(N² k²): the
/// reference implementation of the tests.
pub fn pairs_within_brute_force(cell: &Cell, points: &[Vec2], cutoff: f64, k: i32) -> Vec<Pair> {
    let mut out = Vec::new();
    for i in 0..points.len() {
        for j in (i + 1)..points.len() {
            let d = points[j] - points[i];
            if let Some((dm, off)) = cell.minimum_image_brute_force(d, k) {
                let r = dm.norm();
                if r < cutoff {
                    out.push(Pair { i, j, d: dm, r, offset: off });
                }
            }
        }
    }
    out
}
