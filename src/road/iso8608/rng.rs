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

/// Candidate pairs drawn per pass of [`PolarNormals`].
const PASS: usize = 256;

/// The successive [`normal_pair`]s of a generator: the same draws, so the same numbers bit for
/// bit, but each stage run over a pass of candidates at once. One pair at a time is a chain of
/// dependent latencies (the division and square root wait on the log, the next pair on the
/// accept branch, which mispredicts on ~21 % of candidates); over a pass they overlap, and the
/// accept test is a branch-free compaction. Up to a pass of candidates beyond the last pair
/// taken is drawn from the stream and dropped, so use it where nothing else draws from the
/// stream afterwards (a road's lines).
pub(crate) struct PolarNormals<'a> {
    rng: &'a mut ChaCha8Rng,
    /// A pass's draws, its candidates inside the unit disc (u, v, s) and their logs: kept
    /// here so that a pass does not zero them again.
    raw: [u64; 2 * PASS],
    kept: [(f64, f64, f64); PASS],
    logs: [f64; PASS],
    pairs: [(f64, f64); PASS],
    len: usize,
    next: usize,
}

impl<'a> PolarNormals<'a> {
    pub(crate) fn new(rng: &'a mut ChaCha8Rng) -> Self {
        PolarNormals {
            rng,
            raw: [0; 2 * PASS],
            kept: [(0.0, 0.0, 0.0); PASS],
            logs: [0.0; PASS],
            pairs: [(0.0, 0.0); PASS],
            len: 0,
            next: 0,
        }
    }

    /// The next pair, as [`normal_pair`] would return it.
    #[inline]
    pub(crate) fn pair(&mut self) -> (f64, f64) {
        while self.next == self.len {
            self.refill();
        }
        self.next += 1;
        self.pairs[self.next - 1]
    }

    #[inline(always)]
    fn refill(&mut self) {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        let (raw, kept, logs) = (&mut self.raw, &mut self.kept, &mut self.logs);
        for r in raw.iter_mut() {
            *r = self.rng.next_u64();
        }
        let mut n = 0;
        for c in raw.chunks_exact(2) {
            // normal_pair's arithmetic, operation for operation.
            let u = (c[0] >> 11) as f64 * SCALE * 2.0 - 1.0;
            let v = (c[1] >> 11) as f64 * SCALE * 2.0 - 1.0;
            let s = u * u + v * v;
            kept[n] = (u, v, s);
            n += usize::from(s > 0.0 && s < 1.0);
        }
        for (l, k) in logs[..n].iter_mut().zip(&kept[..n]) {
            *l = k.2.ln();
        }
        for ((p, l), &(u, v, s)) in self.pairs.iter_mut().zip(&logs[..n]).zip(&kept[..n]) {
            let f = (-2.0 * l / s).sqrt();
            *p = (u * f, v * f);
        }
        (self.len, self.next) = (n, 0);
    }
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
    fn pass_normals_are_the_polar_methods_pairs() {
        // compares with: normal_pair called once per pair on a generator of the same stream,
        // bit for bit, over several passes (after an offset draw, as lines_into makes).
        let mut bulk = road_rng(99, 4);
        let mut one = road_rng(99, 4);
        assert_eq!(bulk.next_u64(), one.next_u64());
        let mut normals = PolarNormals::new(&mut bulk);
        for i in 0..3 * PASS + 5 {
            let (a, b) = normals.pair();
            let (x, y) = normal_pair(&mut one);
            assert_eq!(
                (a.to_bits(), b.to_bits()),
                (x.to_bits(), y.to_bits()),
                "pair {i}"
            );
        }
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
}
