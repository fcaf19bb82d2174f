//! Seeded random streams: one independent PCG64 stream per (seed, sweep, purpose, index), so that
//! a run is reproducible whatever the order in which parallel work is scheduled.

use rand::SeedableRng;
use rand_pcg::Pcg64;

/// The random generator of the crate.
pub type Rng = Pcg64;

/// What a stream is used for (keeps streams of different purposes apart).
#[derive(Debug, Clone, Copy)]
#[repr(u64)]
pub enum Purpose {
    /// Grid shift, colour order and vertex order of a sweep.
    Sweep = 1,
    /// Trial moves inside one checkerboard cell.
    Cell = 2,
    /// Box moves.
    Box = 3,
    /// Uniform configurations of the Eq. 28 estimator.
    Uniform = 4,
    /// Initial configurations and chains.
    Chain = 5,
    /// Bootstrap resampling.
    Bootstrap = 6,
}

#[inline]
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream for `(seed, step, purpose, index)`.
pub fn stream(seed: u64, step: u64, purpose: Purpose, index: u64) -> Rng {
    let a = splitmix(seed ^ splitmix(step ^ splitmix((purpose as u64) ^ splitmix(index))));
    let b = splitmix(a ^ 0xD1B5_4A32_D192_ED03);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&a.to_le_bytes());
    bytes[8..16].copy_from_slice(&b.to_le_bytes());
    bytes[16..24].copy_from_slice(&splitmix(b).to_le_bytes());
    bytes[24..].copy_from_slice(&splitmix(a.rotate_left(17)).to_le_bytes());
    Pcg64::from_seed(bytes)
}
