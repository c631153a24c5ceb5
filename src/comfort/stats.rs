//! Streamed statistics of a weighted record after ISO 2631-1: r.m.s., VDV, MTVV, peak, crest
//! factor and MSDV, for one record or a SIMD lane of records, plus the offline path for a
//! measured record.
//!
//! Concept: the weighting filter makes the signal; these accumulators reduce it to the
//! numbers ISO 2631-1 judges by. Units: accelerations in m/s^2 (what the filter gives), `dt`
//! and durations in s, VDV in m/s^1.75, MSDV in m/s^1.5.
//!
//! Contracts: O(1) work per sample; every sum compensated (`crate::simd::LaneCompSum`); the
//! scalar [`VibrationStats`] is a lane of one of [`LaneVibrationStats`], so a batch's comfort
//! columns equal [`metrics_of_signal`] on the same weighted samples bit for bit; a NaN sample
//! makes the sums NaN (it is not skipped); `dt` must be finite, > 0 and >= 1e-7 s (error naming
//! `dt`).

use super::filter::WeightingFilter;
use super::weighting::Weighting;
use crate::error::{check_positive, Error, Result};
use crate::simd::{LaneCompSum, Real};

/// The ISO 2631-1 metrics of one weighted record (see [`VibrationStats`] for the definitions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComfortMetrics {
    /// Weighted r.m.s. acceleration `a_w = sqrt(sum a^2 / n)` over the whole record (m/s^2).
    pub aw_rms: f64,
    /// Vibration dose value `(sum a^4 dt)^(1/4)`, not divided by the duration (m/s^1.75).
    pub vdv: f64,
    /// Maximum transient vibration value: the largest 1 s running r.m.s. (m/s^2).
    pub mtvv: f64,
    /// `peak / aw_rms` of the weighted signal; 0 for an all-zero (or empty) record.
    pub crest_factor: f64,
    /// `max |a|` of the weighted signal (m/s^2).
    pub peak: f64,
    /// Record length `n dt` (s).
    pub duration: f64,
    /// Motion sickness dose value `(sum a^2 dt)^(1/2)` (m/s^1.5). Computed for every record, but
    /// only meaningful (ISO 2631-1 Annex D) when the input was `Wf`-weighted vertical
    /// acceleration.
    pub msdv: f64,
}

/// Streaming accumulator of [`ComfortMetrics`] over a weighted signal `a_w` sampled at `dt`.
///
/// Definitions (samples `a_i`, `i = 0..n`, rectangle rule for the integrals):
///
/// * `aw_rms = sqrt(sum a_i^2 / n)`;
/// * `vdv = (sum a_i^4 dt)^(1/4)`, no division by `T`;
/// * `msdv = (sum a_i^2 dt)^(1/2)`;
/// * `mtvv`: linear (rectangular) moving window of `N = round(1/dt)` samples (that is
///   `N dt` ~ 1 s): the maximum over `k >= N-1` of `sqrt(sum_{i=k-N+1..=k} a_i^2 / N)`,
///   evaluated only once a full window exists. A record shorter than `N` samples has no full
///   window; its `mtvv` is then defined as its `aw_rms`.
/// * `peak = max |a_i|`, `crest_factor = peak / aw_rms` (0 when `aw_rms = 0`);
/// * `duration = n dt`.
///
/// Cost: O(1) per sample (amortised) and `N` floats of memory. All sums are compensated
/// (Neumaier), the window sum is updated by compensated add/subtract and recomputed from the
/// ring buffer of squares every `N` samples, so a large burst that leaves the window cannot
/// leave rounding residue for long; over a 10^6-sample record the metrics agree with an exact
/// offline computation to about 1e-15 relative (tested to 1e-12).
///
/// Samples are expected finite: a NaN makes the sums NaN (it is not skipped).
#[derive(Debug, Clone)]
pub struct VibrationStats {
    // One road is a lane of one: a single implementation serves measured signals and
    // ensembles, so their numbers agree bit for bit by construction.
    lane: LaneVibrationStats<f64>,
}

/// Largest MTVV window accepted (samples), i.e. `dt >= 1e-7 s`.
const MAX_WINDOW: usize = 10_000_000;

impl VibrationStats {
    /// A fresh accumulator for samples `dt` (s) apart.
    ///
    /// Errors: `dt` not finite and > 0, or so small that the 1 s window would exceed
    /// 10^7 samples (`dt < 1e-7 s`), both [`Error::InvalidParameter`] naming `dt`.
    pub fn new(dt: f64) -> Result<Self> {
        Ok(VibrationStats {
            lane: LaneVibrationStats::new(dt)?,
        })
    }

    /// Number of samples in the MTVV window, `round(1/dt)` (at least 1).
    pub fn window_len(&self) -> usize {
        self.lane.ring.len()
    }

    /// Number of samples pushed so far.
    pub fn len(&self) -> u64 {
        self.lane.n
    }

    /// True before the first [`push`](Self::push).
    pub fn is_empty(&self) -> bool {
        self.lane.n == 0
    }

    /// Add one weighted sample (m/s^2).
    pub fn push(&mut self, aw: f64) {
        self.lane.push(aw);
    }

    /// The metrics of everything pushed so far (all zero for an empty record).
    pub fn finish(&self) -> ComfortMetrics {
        self.lane.finish(0)
    }
}

/// The 1 s MTVV window of samples `dt` apart, `round(1/dt)` samples (at least 1).
fn window_samples(dt: f64) -> Result<usize> {
    check_positive("dt", dt)?;
    let n_win = (1.0 / dt).round();
    if n_win > MAX_WINDOW as f64 {
        return Err(Error::invalid("dt", dt, "a finite number >= 1e-7 s"));
    }
    Ok((n_win as usize).max(1))
}

/// The state [`VibrationStats::finish`] needs, as plain numbers (shared with the lane form).
struct RawSums {
    n: u64,
    sum2: f64,
    sum4: f64,
    peak: f64,
    max_win: f64,
    n_win: usize,
    dt: f64,
}

fn metrics_from_sums(r: RawSums) -> ComfortMetrics {
    let n = r.n as f64;
    // Rounding can leave a compensated sum of squares a hair below 0; f64::max would also turn
    // a NaN (from a NaN sample) into 0, so clamp by comparison and let NaN through.
    let non_negative = |v: f64| if v < 0.0 { 0.0 } else { v };
    let s2 = non_negative(r.sum2);
    let s4 = non_negative(r.sum4);
    let aw_rms = if r.n == 0 { 0.0 } else { (s2 / n).sqrt() };
    let mtvv = if r.n >= r.n_win as u64 {
        (non_negative(r.max_win) / r.n_win as f64).sqrt()
    } else {
        aw_rms
    };
    let crest_factor = if aw_rms > 0.0 { r.peak / aw_rms } else { 0.0 };
    ComfortMetrics {
        aw_rms,
        vdv: (s4 * r.dt).sqrt().sqrt(),
        mtvv,
        crest_factor,
        peak: r.peak,
        duration: n * r.dt,
        msdv: (s2 * r.dt).sqrt(),
    }
}

/// [`VibrationStats`] for a lane of roads pushed in step: per lane, bit for bit the scalar
/// accumulator's operations (so a batch's comfort columns equal [`metrics_of_signal`] on the
/// same weighted samples), without unpacking the lanes every sample.
#[derive(Debug, Clone)]
pub struct LaneVibrationStats<T> {
    dt: f64,
    n: u64,
    sum2: LaneCompSum<T>,
    sum4: LaneCompSum<T>,
    peak: T,
    ring: Vec<T>,
    pos: usize,
    win: LaneCompSum<T>,
    max_win: T,
}

impl<T: Real> LaneVibrationStats<T> {
    /// As [`VibrationStats::new`].
    pub fn new(dt: f64) -> Result<Self> {
        let n_win = window_samples(dt)?;
        Ok(LaneVibrationStats {
            dt,
            n: 0,
            sum2: LaneCompSum::zero(),
            sum4: LaneCompSum::zero(),
            peak: T::splat(0.0),
            ring: vec![T::splat(0.0); n_win],
            pos: 0,
            win: LaneCompSum::zero(),
            max_win: T::splat(0.0),
        })
    }

    /// One weighted sample per lane (m/s^2). Always inlined: it is part of the kernel that
    /// [`Real::enter`] compiles for the lane type's instruction set.
    #[inline(always)]
    pub fn push(&mut self, aw: T) {
        let sq = aw * aw;
        self.sum2.add(sq);
        self.sum4.add(sq * sq);
        // `max` keeps a NaN sample, as the scalar `mag > peak || mag.is_nan()`.
        self.peak = aw.abs().max(self.peak);
        let n_win = self.ring.len();
        if self.n >= n_win as u64 {
            self.win.add(-self.ring[self.pos]);
        }
        self.win.add(sq);
        self.ring[self.pos] = sq;
        self.pos += 1;
        self.n += 1;
        if self.pos == n_win {
            self.resum();
        }
        if self.n >= n_win as u64 {
            self.max_win = self.win.total().max(self.max_win);
        }
    }

    /// Re-sums the window from scratch once per window: bounds any residue of the
    /// add/subtract stream. Inlined like `push`, so its thousand lane additions run on the
    /// lane type's instruction set too.
    #[inline(always)]
    fn resum(&mut self) {
        self.pos = 0;
        let mut fresh = LaneCompSum::zero();
        for &v in &self.ring {
            fresh.add(v);
        }
        self.win = fresh;
    }

    /// Lane `l`'s metrics.
    pub fn finish(&self, l: usize) -> ComfortMetrics {
        metrics_from_sums(RawSums {
            n: self.n,
            sum2: self.sum2.value(l),
            sum4: self.sum4.value(l),
            peak: self.peak.lane(l),
            max_win: self.max_win.lane(l),
            n_win: self.ring.len(),
            dt: self.dt,
        })
    }
}

/// Weight a measured acceleration record with `w` and compute its [`ComfortMetrics`].
///
/// The filter starts from rest at the first sample and its start-up transient is part of the
/// record (nothing is discarded); pad or trim the record if that matters.
///
/// Errors: `dt` invalid or too coarse for `w` (see [`WeightingFilter::new`]); an empty
/// `signal` ([`Error::Shape`] naming `signal`); a NaN or infinite sample
/// ([`Error::InvalidParameter`] naming `signal`, its value giving the first bad index).
pub fn metrics_of_signal(signal: &[f64], dt: f64, w: Weighting) -> Result<ComfortMetrics> {
    let mut filter = WeightingFilter::new(w, dt)?;
    if signal.is_empty() {
        return Err(Error::Shape {
            name: "signal".into(),
            detail: "is empty: at least one sample is needed".into(),
        });
    }
    if let Some((i, v)) = signal.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::invalid(
            "signal",
            format!("{v} at index {i}"),
            "finite samples",
        ));
    }
    let mut stats = VibrationStats::new(dt)?;
    for &x in signal {
        stats.push(filter.step(x));
    }
    Ok(stats.finish())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::invalid_name;
    use crate::simd::f64x4;
    use std::f64::consts::PI;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn sine(amp: f64, f: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| amp * (2.0 * PI * f * k as f64 * dt).sin())
            .collect()
    }

    fn stats_of(signal: &[f64], dt: f64) -> ComfortMetrics {
        let mut s = VibrationStats::new(dt).unwrap();
        for &x in signal {
            s.push(x);
        }
        s.finish()
    }

    // Reference: closed forms for a sinusoid over an integer number of periods
    // (mean sin^2 = 1/2, mean sin^4 = 3/8, exact for sampled sines with > 4 samples/period).
    #[test]
    fn sine_closed_forms() {
        let (amp, f, dt, t) = (2.0, 2.0, 1e-3, 10.0);
        let n = (t / dt) as usize;
        let m = stats_of(&sine(amp, f, dt, n), dt);
        let vdv = (3.0 / 8.0 * amp.powi(4) * t).powf(0.25);
        assert!(rel(m.vdv, vdv) < 1e-12, "{} vs {vdv}", m.vdv);
        assert!(rel(m.aw_rms, amp / 2f64.sqrt()) < 1e-12);
        // Every 1 s window holds 2 whole periods.
        assert!(rel(m.mtvv, amp / 2f64.sqrt()) < 1e-12);
        assert!(rel(m.msdv, (amp * amp / 2.0 * t).sqrt()) < 1e-12);
        assert!(rel(m.duration, t) < 1e-15);
        // 1 Hz: sample 250 sits on the crest, so peak = A and crest factor = sqrt 2.
        let m1 = stats_of(&sine(amp, 1.0, dt, n), dt);
        assert!(rel(m1.peak, amp) < 1e-15);
        assert!(rel(m1.crest_factor, 2f64.sqrt()) < 1e-12);
    }

    // Reference: a 1 s burst of amplitude B inside an amplitude-A sine (integer periods in each
    // part): the window covering exactly the burst has r.m.s. B/sqrt 2, any other window mixes
    // in A < B; the record r.m.s. is sqrt((7 A^2/2 + B^2/2) / 8) for an 8 s record.
    #[test]
    fn mtvv_of_a_burst() {
        let (a, b, dt) = (0.5, 3.0, 1e-3);
        let n = 8000;
        let sig: Vec<f64> = (0..n)
            .map(|k| {
                let amp = if (3000..4000).contains(&k) { b } else { a };
                amp * (2.0 * PI * 2.0 * k as f64 * dt).sin()
            })
            .collect();
        let m = stats_of(&sig, dt);
        assert!(rel(m.mtvv, b / 2f64.sqrt()) < 1e-12, "{}", m.mtvv);
        let rms = ((7.0 * a * a / 2.0 + b * b / 2.0) / 8.0).sqrt();
        assert!(rel(m.aw_rms, rms) < 1e-12);
    }

    // Reference: closed form; a spike S replacing the zero sample of a sine adds S^2 to the
    // sum of squares: rms = sqrt((n A^2/2 + S^2)/n), crest = S / rms.
    #[test]
    fn crest_factor_with_a_spike() {
        let (amp, s, dt, n) = (1.0, 20.0, 1e-3, 10_000);
        let mut sig = sine(amp, 1.0, dt, n);
        assert_eq!(sig[0], 0.0);
        sig[0] = -s;
        let m = stats_of(&sig, dt);
        let rms = ((n as f64 * amp * amp / 2.0 + s * s) / n as f64).sqrt();
        assert!(rel(m.aw_rms, rms) < 1e-12);
        assert_eq!(m.peak, s);
        assert!(rel(m.crest_factor, s / rms) < 1e-12);
    }

    // Reference: the documented short-record rule (no full 1 s window: MTVV = a_w), and the
    // 0/0 rule for the crest factor.
    #[test]
    fn short_and_empty_records() {
        let dt = 1e-3;
        let sig = sine(1.0, 5.0, dt, 600);
        let m = stats_of(&sig, dt);
        assert!(m.mtvv > 0.0);
        assert_eq!(m.mtvv, m.aw_rms);
        let z = stats_of(&[0.0; 50], dt);
        assert_eq!(z.crest_factor, 0.0);
        let e = VibrationStats::new(dt).unwrap();
        assert!(e.is_empty());
        assert_eq!(e.finish().aw_rms, 0.0);
        assert_eq!(e.window_len(), 1000);
    }

    /// Deterministic xorshift64* generator for test signals.
    struct Rng(u64);
    impl Rng {
        fn next_f64(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    // Reference: exact offline two-pass arithmetic. The samples are multiples of 2^-16 with
    // |k| < 2^20, so every square and fourth power and every (windowed) sum of them is an
    // exact integer (i128); the streamed f64 metrics must agree to 1e-12 relative over 10^6
    // samples, including right after loud bursts leave the window (cancellation stress).
    #[test]
    fn streaming_equals_exact_offline() {
        let dt = 1e-3;
        let n = 1_000_000;
        let scale = 65536.0;
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let ks: Vec<i64> = (0..n)
            .map(|i| {
                // Quiet (1e-3) stretches, loud (10) bursts, ordinary (0.5) elsewhere.
                let amp = match (i / 7919) % 5 {
                    0 => 10.0,
                    1 | 2 => 1e-3,
                    _ => 0.5,
                };
                (amp * rng.next_f64() * scale).round() as i64
            })
            .collect();
        let mut st = VibrationStats::new(dt).unwrap();
        for &k in &ks {
            st.push(k as f64 / scale);
        }
        let m = st.finish();

        let n_win = 1000usize;
        let mut prefix = vec![0i128; n + 1];
        let (mut s4, mut peak) = (0i128, 0i64);
        for (i, &k) in ks.iter().enumerate() {
            let k2 = (k as i128) * (k as i128);
            prefix[i + 1] = prefix[i] + k2;
            s4 += k2 * k2;
            peak = peak.max(k.abs());
        }
        let max_win = (n_win..=n)
            .map(|j| prefix[j] - prefix[j - n_win])
            .max()
            .unwrap();
        let s2 = prefix[n] as f64 / (scale * scale);
        let s4 = s4 as f64 / scale.powi(4);
        let rms = (s2 / n as f64).sqrt();
        assert!(rel(m.aw_rms, rms) < 1e-12);
        assert!(rel(m.vdv, (s4 * dt).powf(0.25)) < 1e-12);
        assert!(rel(m.msdv, (s2 * dt).sqrt()) < 1e-12);
        let mtvv = (max_win as f64 / (scale * scale) / n_win as f64).sqrt();
        assert!(rel(m.mtvv, mtvv) < 1e-12, "{} vs {mtvv}", m.mtvv);
        assert_eq!(m.peak, peak as f64 / scale);
        assert!(rel(m.crest_factor, peak as f64 / scale / rms) < 1e-12);
    }

    // Reference: the window sum recomputed directly from its definition. A loud burst (1e3)
    // ends at sample 1037, off the 100-sample re-summation grid, so the re-sum at 1100 still
    // holds 37 loud squares that the running sum must then subtract; the last window (all
    // quiet, 1e-6) must come out exact. A plain running sum leaves ~1e-10 of residue here, far
    // more than the quiet window's ~3e-11.
    #[test]
    fn quiet_window_after_burst_is_exact() {
        let dt = 1e-2;
        let mut rng = Rng(42);
        let mut sig: Vec<f64> = (0..1037).map(|_| 1e3 * rng.next_f64()).collect();
        sig.extend((0..150).map(|_| 1e-6 * rng.next_f64()));
        let mut st = VibrationStats::new(dt).unwrap();
        for &x in &sig {
            st.push(x);
        }
        assert_eq!(st.window_len(), 100);
        let direct: f64 = sig[sig.len() - 100..].iter().map(|x| x * x).sum();
        let running = st.lane.win.value(0);
        assert!(rel(running, direct) < 1e-9, "{running} vs {direct}");
    }

    #[test]
    fn metrics_of_signal_weights_then_accumulates() {
        // Reference: the same filter and accumulator driven by hand, and A/sqrt2 |Wk(f)| for
        // a long 6.3 Hz sine (start-up transient dilutes to < 1e-3 over 60 s).
        let dt = 1e-3;
        let sig = sine(1.0, 6.3, dt, 60_000);
        let m = metrics_of_signal(&sig, dt, Weighting::Wk).unwrap();
        let expected = Weighting::Wk.magnitude(6.3) / 2f64.sqrt();
        assert!(rel(m.aw_rms, expected) < 1e-3, "{} vs {expected}", m.aw_rms);
        let mut f = WeightingFilter::new(Weighting::Wk, dt).unwrap();
        let mut s = VibrationStats::new(dt).unwrap();
        for &x in &sig {
            s.push(f.step(x));
        }
        assert_eq!(s.finish(), m);
    }

    #[test]
    fn bad_inputs_are_errors() {
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            assert_eq!(invalid_name(&VibrationStats::new(dt).unwrap_err()), "dt");
        }
        assert_eq!(invalid_name(&VibrationStats::new(1e-9).unwrap_err()), "dt");

        match metrics_of_signal(&[], 1e-3, Weighting::Wk).unwrap_err() {
            Error::Shape { name, .. } => assert_eq!(name, "signal"),
            e => panic!("{e:?}"),
        }
        let bad = [0.0, 1.0, 2.0, f64::NAN, f64::INFINITY];
        match metrics_of_signal(&bad, 1e-3, Weighting::Wk).unwrap_err() {
            Error::InvalidParameter { name, value, .. } => {
                assert_eq!(name, "signal");
                assert!(value.contains("index 3"), "{value}");
            }
            e => panic!("{e:?}"),
        }
        let e = metrics_of_signal(&[1.0], 1e-2, Weighting::Wd).unwrap_err();
        assert_eq!(invalid_name(&e), "fs");
    }

    /// Four SIMD lanes (f64x4) against one-road runs (plain f64) of each signal, bit for bit: a
    /// weighted-sine-like signal, a burst that leaves the window, an all-zero lane and a NaN.
    #[test]
    fn lane_stats_equal_scalar_stats() {
        let dt = 1e-3;
        let n = 3500; // 3.5 windows: several ring wraps and re-sums
        let signal = |l: usize, k: usize| -> f64 {
            let t = k as f64 * dt;
            match l {
                0 => 0.7 * (2.0 * PI * 4.3 * t).sin() + 0.1 * (37.0 * t).cos(),
                1 => {
                    if (1200..1230).contains(&k) {
                        1e6
                    } else {
                        1e-3 * (k as f64).sin()
                    }
                }
                2 => 0.0,
                _ => {
                    if k == 2000 {
                        f64::NAN
                    } else {
                        (k % 17) as f64 - 8.0
                    }
                }
            }
        };
        let mut lane = LaneVibrationStats::<f64x4>::new(dt).unwrap();
        let mut scalar: Vec<VibrationStats> =
            (0..4).map(|_| VibrationStats::new(dt).unwrap()).collect();
        for k in 0..n {
            lane.push(f64x4::from_fn(|l| signal(l, k)));
            for (l, s) in scalar.iter_mut().enumerate() {
                s.push(signal(l, k));
            }
        }
        for (l, s) in scalar.iter().enumerate() {
            let (a, b) = (lane.finish(l), s.finish());
            for (x, y) in [
                (a.aw_rms, b.aw_rms),
                (a.vdv, b.vdv),
                (a.mtvv, b.mtvv),
                (a.crest_factor, b.crest_factor),
                (a.peak, b.peak),
                (a.msdv, b.msdv),
                (a.duration, b.duration),
            ] {
                assert_eq!(x.to_bits(), y.to_bits(), "lane {l}: {a:?} vs {b:?}");
            }
        }
        assert!(lane.finish(3).aw_rms.is_nan() && lane.finish(3).peak.is_nan());
    }
}
