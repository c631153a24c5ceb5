//! The random-number contract of the roads (see the module docs of [`super`]): one ChaCha8
//! stream per road, keyed by SplitMix64 of the master seed; a road's standard normals come
//! from `rand_distr`'s ziggurat ([`road_normal`]). Other modules (sensor noise) derive their
//! streams from [`chacha_for`] with a domain-separated seed, and draw their normals in pairs
//! by the polar method ([`normal_pair`]).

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

/// One standard normal of a road's lines: `rand_distr::StandardNormal`, the 256-layer
/// ziggurat, over the road's stream. Most draws take one 64-bit output and a table look-up
/// (no logarithm, no division): the polar method's log, square root and division per pair
/// were a third of the cost of drawing a road's lines. Its math is `libm`'s, the same on
/// every machine.
#[inline]
pub(crate) fn road_normal(rng: &mut ChaCha8Rng) -> f64 {
    rand::Rng::sample(rng, rand_distr::StandardNormal)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_is_the_reference_generator() {
        // The published test vector of Vigna's splitmix64.c: seed 1234567, first five outputs.
        let mut s = 1234567u64;
        let expected = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for e in expected {
            assert_eq!(splitmix64(&mut s), e);
        }
    }

    #[test]
    fn road_stream_is_keyed_as_documented() {
        // The module contract: key = four SplitMix64 outputs of the seed, little-endian, in
        // order; stream = road index; word position 0. Built here from the reference vector.
        let words = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
        ];
        let mut key = [0u8; 32];
        for (chunk, w) in key.chunks_exact_mut(8).zip(words) {
            chunk.copy_from_slice(&w.to_le_bytes());
        }
        for stream in [0u64, 1, 77, u64::MAX] {
            let mut reference = ChaCha8Rng::from_seed(key);
            reference.set_stream(stream);
            let mut ours = road_rng(1234567, stream);
            for _ in 0..8 {
                assert_eq!(ours.next_u64(), reference.next_u64());
            }
            assert_eq!(chacha_for(1234567, stream).next_u64(), {
                let mut r = ChaCha8Rng::from_seed(key);
                r.set_stream(stream);
                r.next_u64()
            });
        }
        // Neighbouring roads draw different numbers.
        assert_ne!(road_rng(5, 0).next_u64(), road_rng(5, 1).next_u64());
    }

    #[test]
    fn normal_pairs_are_independent_standard_normals() {
        // Against the moments of N(0, 1): 200,000 pairs, mean (SE 0.0016), variance (SE
        // 0.0022), kurtosis 3 (SE 0.008), within-pair correlation 0 (SE 0.0022); tolerances
        // are 5 standard errors. The tails: P(|x| > 3) = 0.0027 (SE 8e-5).
        let mut rng = road_rng(2024, 3);
        let n = 200_000;
        let (mut s1, mut s2, mut s4, mut suv, mut tail) = (0.0, 0.0, 0.0, 0.0, 0usize);
        for _ in 0..n {
            let (u, v) = normal_pair(&mut rng);
            for x in [u, v] {
                s1 += x;
                s2 += x * x;
                s4 += x.powi(4);
                tail += usize::from(x.abs() > 3.0);
            }
            suv += u * v;
        }
        let m = (2 * n) as f64;
        let mean = s1 / m;
        let var = s2 / m - mean * mean;
        assert!(mean.abs() < 5.0 * 0.0016, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 0.0022, "variance {var}");
        assert!((s4 / m / (var * var) - 3.0).abs() < 5.0 * 0.008, "kurtosis");
        assert!((suv / n as f64).abs() < 5.0 * 0.0022, "correlation");
        let p = tail as f64 / m;
        assert!((p - 0.0027).abs() < 5.0 * 8.2e-5, "tail {p}");
    }

    #[test]
    fn road_normals_are_independent_standard_normals() {
        // Against the moments of N(0, 1), as normal_pairs_are_independent_standard_normals:
        // 400,000 draws, mean (SE 0.0016), variance (SE 0.0022), kurtosis 3 (SE 0.016), lag-1
        // correlation 0 (SE 0.0016), P(|x| > 3) = 0.0027 (SE 8.2e-5) and P(|x| > R) = 2.580e-4
        // (SE 2.54e-5), R = 3.6542 the ziggurat's base layer, beyond which it draws the tail
        // apart; 5 standard errors. The distribution itself against scipy:
        // tests/python/test_road_lines.py.
        let mut rng = road_rng(2025, 8);
        let m = 400_000;
        let (mut s1, mut s2, mut s4, mut lag, mut tail, mut base) = (0.0, 0.0, 0.0, 0.0, 0, 0);
        let mut last = 0.0;
        for _ in 0..m {
            let x = road_normal(&mut rng);
            s1 += x;
            s2 += x * x;
            s4 += x.powi(4);
            lag += x * last;
            last = x;
            tail += usize::from(x.abs() > 3.0);
            base += usize::from(x.abs() > 3.654_152_885_361_009);
        }
        let m = m as f64;
        let mean = s1 / m;
        let var = s2 / m - mean * mean;
        assert!(mean.abs() < 5.0 * 0.0016, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 0.0022, "variance {var}");
        assert!((s4 / m / (var * var) - 3.0).abs() < 5.0 * 0.016, "kurtosis");
        assert!((lag / m).abs() < 5.0 * 0.0016, "lag-1 correlation");
        let p = tail as f64 / m;
        assert!((p - 0.0027).abs() < 5.0 * 8.2e-5, "tail {p}");
        let p = base as f64 / m;
        assert!((p - 2.58e-4).abs() < 5.0 * 2.54e-5, "base-layer tail {p}");
    }
}
