//! The random-number contract of the roads (see the module docs of [`super`]): one ChaCha8
//! stream per road, keyed by SplitMix64 of the master seed, and standard normals by the polar
//! method. Other modules (sensor noise) derive their streams from [`chacha_for`] with a
//! domain-separated seed.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// SplitMix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of one road: key from SplitMix64(seed), stream = road_index.
/// The generator of stream `stream` under master `seed` (the scheme of the module docs); other
/// modules derive their own streams from it with a domain-separated seed.
pub(crate) fn chacha_for(seed: u64, stream: u64) -> ChaCha8Rng {
    road_rng(seed, stream)
}

pub(crate) fn road_rng(seed: u64, road_index: u64) -> ChaCha8Rng {
    let mut state = seed;
    let mut key = [0u8; 32];
    for chunk in key.chunks_exact_mut(8) {
        chunk.copy_from_slice(&splitmix64(&mut state).to_le_bytes());
    }
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(road_index);
    rng
}

/// Two independent standard normals (polar method).
pub(crate) fn normal_pair(rng: &mut ChaCha8Rng) -> (f64, f64) {
    // Marsaglia's polar method: two uniforms in the unit disc give two independent standard
    // normals with one log and one sqrt (no sin/cos, which dominated Box-Muller's cost).
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    loop {
        let u = (rng.next_u64() >> 11) as f64 * SCALE * 2.0 - 1.0;
        let v = (rng.next_u64() >> 11) as f64 * SCALE * 2.0 - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            let f = (-2.0 * s.ln() / s).sqrt();
            return (u * f, v * f);
        }
    }
}
