//! Fill-reducing orderings of the particle graph for the block Cholesky
//! ([`crate::block_cholesky`]): faer's approximate minimum degree, or a geometric nested
//! dissection.
//!
//! Nested dissection ([`nested_dissection`]): split the particles at the median of one
//! coordinate (alternating x and y); the separator is the smaller of the two sets of particles
//! that have a neighbour on the other side — every edge between the sides, the ones through the
//! periodic (Lees–Edwards) boundaries included, so the rule needs no special case for the torus;
//! order the two remaining halves recursively, then the separator last. Sets of at most `leaf`
//! particles keep their order. The separators of the top levels become the dense trailing block
//! of the factor.

use forcespace_cell::Vec2;

/// Which fill-reducing ordering the symbolic analysis uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ordering {
    /// faer's approximate minimum degree (the default).
    Amd,
    /// Geometric nested dissection on the particle positions ([`nested_dissection`]).
    NestedDissection,
}

/// Nested-dissection order of `n` particles at `coords` with graph edges `pairs` (`i < j`):
/// `perm[new] = old`.
pub fn nested_dissection(n: usize, pairs: &[(usize, usize)], coords: &[Vec2], leaf: usize) -> Vec<usize> {
    assert_eq!(coords.len(), n);
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(i, j) in pairs {
        adj[i].push(j);
        adj[j].push(i);
    }
    let mut side = vec![0u32; n];
    let mut out = Vec::with_capacity(n);
    let mut tag = 0u32;
    dissect((0..n).collect(), 0, &adj, coords, leaf.max(1), &mut side, &mut tag, &mut out);
    out
}

#[allow(clippy::too_many_arguments)]
fn dissect(
    set: Vec<usize>,
    depth: usize,
    adj: &[Vec<usize>],
    coords: &[Vec2],
    leaf: usize,
    side: &mut [u32],
    tag: &mut u32,
    out: &mut Vec<usize>,
) {
    if set.len() <= leaf {
        out.extend_from_slice(&set);
        return;
    }
    let key = |v: usize| if depth % 2 == 0 { coords[v].x } else { coords[v].y };
    let mut sorted = set;
    sorted.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
    let half = sorted.len() / 2;
    // Tags: a = this call's A side, a + 1 its B side (unique per call, so sets never mix).
    *tag += 2;
    let (ta, tb) = (*tag, *tag + 1);
    for (k, &v) in sorted.iter().enumerate() {
        side[v] = if k < half { ta } else { tb };
    }
    let touching = |v: usize, other: u32, side: &[u32]| adj[v].iter().any(|&u| side[u] == other);
    let sep_a: Vec<usize> = sorted[..half].iter().copied().filter(|&v| touching(v, tb, side)).collect();
    let sep_b: Vec<usize> = sorted[half..].iter().copied().filter(|&v| touching(v, ta, side)).collect();
    let (sep, sep_tag) = if sep_a.len() <= sep_b.len() { (sep_a, ta) } else { (sep_b, tb) };
    for &v in &sep {
        side[v] = 0;
    }
    let a: Vec<usize> = sorted[..half].iter().copied().filter(|&v| side[v] == ta).collect();
    let b: Vec<usize> = sorted[half..].iter().copied().filter(|&v| side[v] == tb).collect();
    let _ = sep_tag;
    dissect(a, depth + 1, adj, coords, leaf, side, tag, out);
    dissect(b, depth + 1, adj, coords, leaf, side, tag, out);
    out.extend_from_slice(&sep);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A periodic m × m grid graph (a torus): neighbours right and up, wrapping.
    fn torus(m: usize) -> (Vec<(usize, usize)>, Vec<Vec2>) {
        let id = |x: usize, y: usize| (y % m) * m + (x % m);
        let mut pairs = Vec::new();
        for y in 0..m {
            for x in 0..m {
                for (u, v) in [(id(x, y), id(x + 1, y)), (id(x, y), id(x, y + 1))] {
                    pairs.push((u.min(v), u.max(v)));
                }
            }
        }
        (pairs, (0..m * m).map(|k| Vec2::new((k % m) as f64, (k / m) as f64)).collect())
    }

    #[test]
    fn a_permutation_whose_top_separator_separates() {
        let m = 16;
        let (pairs, coords) = torus(m);
        let n = m * m;
        let perm = nested_dissection(n, &pairs, &coords, 4);
        let mut pos = vec![usize::MAX; n];
        for (k, &v) in perm.iter().enumerate() {
            assert_eq!(pos[v], usize::MAX, "particle {v} twice");
            pos[v] = k;
        }
        assert!(pos.iter().all(|&p| p < n));
        // The top-level split puts the x < median half first and its separator last: no edge
        // may join the two halves among the particles ordered before the separator.
        // (The top separator is two columns of m, at the cut and at the periodic boundary.)
        let x_left = |v: usize| coords[v].x < (m / 2) as f64;
        for &(a, b) in &pairs {
            if pos[a] < n - 2 * m && pos[b] < n - 2 * m {
                assert_eq!(x_left(a), x_left(b), "edge ({a}, {b}) crosses the top separator");
            }
        }
    }
}
