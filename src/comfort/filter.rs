//! The digital realisation of a [`Weighting`]: a cascade of biquads for one sample interval,
//! and its lane form for ensembles.
//!
//! Concept: [`WeightingFilter`] turns an acceleration record sampled every `dt` (s) into the
//! weighted record, sample by sample; [`LaneFilter`] runs the same sections on a SIMD lane of
//! roads. Units: input and output in the unit of the record (m/s^2, or rad/s^2 for `We`),
//! `dt` in s, frequencies in Hz.
//!
//! Contracts: [`WeightingFilter::new`] refuses a `dt` that is not finite and > 0 (naming `dt`)
//! and a sample rate below [`Weighting::min_sample_rate`] (naming `fs`); a [`LaneFilter`]'s
//! output is, lane by lane, bit-identical to the scalar filter's (same coefficients, same
//! operations in the same order).

use num_complex::Complex64;
use std::f64::consts::PI;

use super::weighting::{AnalogSection, Weighting};
use crate::error::{check_positive, Error, Result};

/// One digital biquad `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)` with its DF2T state.
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    s1: f64,
    s2: f64,
}

impl Biquad {
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.s1;
        self.s1 = self.b[1] * x - self.a[0] * y + self.s2;
        self.s2 = self.b[2] * x - self.a[1] * y;
        y
    }

    fn response(&self, wt: f64) -> Complex64 {
        // z^-1 = e^{-j wt}, z^-2 = e^{-2 j wt}.
        let (c1, s1) = (wt.cos(), -wt.sin());
        let (c2, s2) = ((2.0 * wt).cos(), -(2.0 * wt).sin());
        let num = Complex64::new(
            self.b[0] + self.b[1] * c1 + self.b[2] * c2,
            self.b[1] * s1 + self.b[2] * s2,
        );
        let den = Complex64::new(
            1.0 + self.a[0] * c1 + self.a[1] * c2,
            self.a[0] * s1 + self.a[1] * s2,
        );
        num / den
    }

    /// Magnitude-matched design of one analog section (the matched-pole idea of M. Vicanek,
    /// "Matched second order digital filters", 2016, re-derived and extended here):
    ///
    /// * poles: matched-z, `z = exp(s T)`, so the resonances sit where the analog ones are and
    ///   the filter is stable by construction;
    /// * numerator: with `phi0 = cos^2(wT/2)`, `phi1 = sin^2(wT/2)`, `phi2 = 4 phi0 phi1`, the
    ///   squared magnitude of `c0 + c1 z^-1 + c2 z^-2` on the unit circle is
    ///   `C0 phi0 + C1 phi1 + C2 phi2` with `C0 = (c0+c1+c2)^2`, `C1 = (c0-c1+c2)^2`,
    ///   `C2 = -4 c0 c2`: linear in `(C0, C1, C2)`, and the numerator follows back from them.
    ///   `C0` always matches the analog DC gain exactly. Two candidates are built for
    ///   `(C1, C2)`: (a) exact match at `min(f0, fs/4)` and at Nyquist (Vicanek's choice),
    ///   (b) least squares of the relative error of `|H|^2` on a log grid over the fit band
    ///   `[0.1 min(f0, f_hi), f_hi]`, `f_hi = min(0.175 fs, 2 f2)`; the candidate with the
    ///   smaller worst error on that grid is kept ((b) wins for `Wk`/`Wd`/`We` at the usual
    ///   rates, (a) where the band is far below Nyquist, e.g. `Wf` at 1 kHz);
    /// * the band-limiting high-pass (analog numerator `s^2`) keeps the exact double zero at
    ///   `z = 1` of the matched-z transform (DC blocked exactly, no square root of a near-zero
    ///   discriminant) and its gain matches at Nyquist; its error is ~1e-12 in band.
    fn design(sec: &AnalogSection, w_band: f64, dt: f64) -> Biquad {
        let (w0, zeta) = sec.pole_data();
        debug_assert!(
            zeta > 0.0 && zeta < 1.0,
            "all ISO sections are under-damped"
        );
        let x = zeta * w0 * dt;
        let y = w0 * dt * (1.0 - zeta * zeta).sqrt();
        let r = (-x).exp();
        let a1 = -2.0 * r * y.cos();
        let a2 = r * r;
        // (1 + a1 + a2) written without cancellation: (1 - r)^2 + 4 r sin^2(y/2).
        let sum_plus = (-x).exp_m1().powi(2) + 4.0 * r * (0.5 * y).sin().powi(2);
        let cap_a0 = sum_plus * sum_plus;
        let cap_a1 = (1.0 - a1 + a2).powi(2);
        let cap_a2 = -4.0 * a2;
        let den_sq = |wt: f64| {
            let (p0, p1) = ((0.5 * wt).cos().powi(2), (0.5 * wt).sin().powi(2));
            cap_a0 * p0 + cap_a1 * p1 + cap_a2 * 4.0 * p0 * p1
        };
        if sec.is_high_pass() {
            let h_nyq_sq = sec.magnitude_sq(PI / dt);
            // |g (1 - z^-1)^2|^2 = 16 g^2 phi1^2 = 16 g^2 at Nyquist.
            let g = (h_nyq_sq * cap_a1).sqrt() / 4.0;
            return Biquad {
                b: [g, -2.0 * g, g],
                a: [a1, a2],
                s1: 0.0,
                s2: 0.0,
            };
        }
        let a = [a1, a2];
        let cb0 = sec.magnitude_sq(0.0) * cap_a0;
        let (w_lo, w_hi) = fit_band(w0, w_band, dt);
        let grid = |i: usize| w_lo * (w_hi / w_lo).powf(i as f64 / (FIT_POINTS - 1) as f64);
        let phi1 = |w: f64| (0.5 * w * dt).sin().powi(2);

        // Candidate 1: |H|^2 matched at DC, at min(f0, fs/4) and at Nyquist.
        let wm = w0.min(0.5 * PI / dt);
        let cb1 = sec.magnitude_sq(PI / dt) * cap_a1;
        let (p1m, p0m) = (phi1(wm), (0.5 * wm * dt).cos().powi(2));
        let p2m = 4.0 * p0m * p1m;
        let cb2 = (sec.magnitude_sq(wm) * den_sq(wm * dt) - cb0 * p0m - cb1 * p1m) / p2m;
        let three_point = Biquad::from_power(cb0, cb1, cb2, a);

        // Candidate 2: DC matched, then least squares of the relative error of |H|^2 over the
        // fit band. Written as |N|^2 = C0 + d1 phi1 + d2 phi1^2 (d1 = C1 - C0 + 4 C2,
        // d2 = -4 C2), whose two columns stay independent even when phi1 is tiny (high fs),
        // each column scaled to unit norm before the 2x2 normal equations.
        let rows: Vec<(f64, f64, f64)> = (0..FIT_POINTS)
            .map(|i| {
                let w = grid(i);
                let p1 = phi1(w);
                let target = sec.magnitude_sq(w) * den_sq(w * dt);
                (p1 / target, p1 * p1 / target, (target - cb0) / target)
            })
            .collect();
        let nu = rows.iter().map(|r| r.0 * r.0).sum::<f64>().sqrt();
        let nv = rows.iter().map(|r| r.1 * r.1).sum::<f64>().sqrt();
        let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(u, v, r) in &rows {
            let (u, v) = (u / nu, v / nv);
            s11 += u * u;
            s12 += u * v;
            s22 += v * v;
            r1 += u * r;
            r2 += v * r;
        }
        let det = s11 * s22 - s12 * s12;
        let d1 = (r1 * s22 - s12 * r2) / det / nu;
        let d2 = (s11 * r2 - s12 * r1) / det / nv;
        let least_squares = Biquad::from_power(cb0, d1 + cb0 + d2, -0.25 * d2, a);

        // Keep whichever is closer to the analog magnitude over the fit band.
        let worst = |q: &Biquad| {
            (0..FIT_POINTS)
                .map(|i| {
                    let w = grid(i);
                    let h = q.response(w * dt);
                    let e = (h.norm() / sec.magnitude_sq(w).sqrt() - 1.0).abs();
                    if e.is_finite() {
                        e
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(0.0, f64::max)
        };
        if worst(&least_squares) < worst(&three_point) {
            least_squares
        } else {
            three_point
        }
    }

    /// The biquad with denominator `1 + a1 z^-1 + a2 z^-2` whose numerator has the power
    /// coefficients `C0 = (b0+b1+b2)^2`, `C1 = (b0-b1+b2)^2`, `C2 = -4 b0 b2`, both sums taken
    /// non-negative (positive DC and Nyquist gain). An unrealisable set (`C0`, `C1` < 0 or a
    /// negative discriminant) is clamped to the nearest realisable one.
    fn from_power(c0: f64, c1: f64, c2: f64, a: [f64; 2]) -> Biquad {
        let sw = c0.max(0.0).sqrt();
        let sv = c1.max(0.0).sqrt();
        let half = 0.5 * (sw + sv);
        // b0 + b2 = half and b0 b2 = -C2/4: b0, b2 are the roots of t^2 - half t - C2/4.
        let disc = (half * half + c2).max(0.0);
        let b0 = 0.5 * (half + disc.sqrt());
        Biquad {
            b: [b0, 0.5 * (sw - sv), half - b0],
            a,
            s1: 0.0,
            s2: 0.0,
        }
    }
}

/// Streaming digital realisation of a [`Weighting`] for a fixed sample interval `dt`.
///
/// A cascade of 3 (`Wd`, `We`) or 4 (`Wk`, `Wf`) second-order sections in direct form II
/// transposed, `f64` throughout, one section per analog factor of [`Weighting`]. Each section
/// is designed by magnitude matching: matched-z poles, numerator fitted to the exact analog
/// magnitude (exact at DC, then either exact at two more frequencies or a least-squares fit
/// over the band, whichever is closer; see the private `Biquad::design`). The plain bilinear
/// transform would read about 1.5 % low at 80 Hz for `fs = 1 kHz` because of the 100 Hz band
/// limit (frequency warping); this design does not warp frequency.
///
/// Worst relative error `| |H_d| / |H_a| - 1 |` over 0.5-80 Hz, measured on 400 log-spaced
/// frequencies (asserted, with a small margin, by the test `digital_matches_analog_magnitude`):
///
/// | weighting | dt = 5e-4 s | dt = 1e-3 s | dt = 2e-3 s | dt = 4e-3 s (fs min) |
/// |-----------|-------------|-------------|-------------|----------------------|
/// | Wk        | 0.0014 %    | 0.019 %     | 0.032 %     | 4.0 %                |
/// | Wd        | 0.0023 %    | 0.028 %     | 0.039 %     | 4.2 %                |
/// | We        | 0.0024 %    | 0.029 %     | 0.041 %     | 4.2 %                |
///
/// `Wf` over 0.02-2 Hz: 1e-6 % at `dt` = 1e-3 s, 1e-7 % at 1e-2 s, 0.089 % at 0.1 s.
/// At the lowest accepted rate (250 Hz for `Wk`/`Wd`/`We`) 80 Hz is 0.64 Nyquist and the
/// error there grows to ~4 %; use fs >= 500 Hz when the band above ~50 Hz matters.
///
/// The phase is not fitted. Measured at `dt = 1e-3` for `Wk` and `Wd`, the digital phase minus
/// the analog one is an almost pure time advance of 1.11 samples (0.2 deg at 0.5 Hz, 32 deg at
/// 80 Hz), constant to within 0.01 sample over 0.5-80 Hz (test `phase_is_a_pure_time_shift`).
/// A time shift changes no metric here (r.m.s., VDV, MTVV, peak, crest factor, MSDV): the
/// weighted waveform is the analog one, advanced by about 1.1 ms.
#[derive(Debug, Clone)]
pub struct WeightingFilter {
    weighting: Weighting,
    dt: f64,
    sections: Vec<Biquad>,
}

/// The sections of `w` at `dt` (at rest), designed once per process for each pair: a design
/// fits each section over [`FIT_POINTS`] frequencies (~80 us), which every lane group of every
/// batch call would otherwise pay three times (Wk, We, Wf), most of a one-road call's cost. A
/// short list, most recent first: a process uses a few sample intervals.
fn designed(w: Weighting, dt: f64) -> Vec<Biquad> {
    type Designs = Vec<((Weighting, u64), Vec<Biquad>)>;
    static DESIGNS: std::sync::Mutex<Designs> = std::sync::Mutex::new(Vec::new());
    crate::memo::memo(&DESIGNS, 16, (w, dt.to_bits()), || {
        w.sections()
            .iter()
            .map(|s| Biquad::design(s, 2.0 * PI * w.params().f2, dt))
            .collect()
    })
}

impl WeightingFilter {
    /// Design the filter of `w` for sample interval `dt` (s).
    ///
    /// Errors: `dt` not finite and > 0 ([`Error::InvalidParameter`] naming `dt`); sample rate
    /// `1/dt` below [`Weighting::min_sample_rate`] (naming `fs`, with the allowed range).
    pub fn new(w: Weighting, dt: f64) -> Result<Self> {
        check_positive("dt", dt)?;
        let fs = 1.0 / dt;
        let fs_min = w.min_sample_rate();
        if fs < fs_min {
            return Err(Error::invalid(
                "fs",
                fs,
                format!(
                    "a sample rate >= {fs_min} Hz (dt <= {} s) for {}",
                    1.0 / fs_min,
                    w.name()
                ),
            ));
        }
        Ok(WeightingFilter {
            weighting: w,
            dt,
            sections: designed(w, dt),
        })
    }

    /// The weighting this filter realises.
    pub fn weighting(&self) -> Weighting {
        self.weighting
    }

    /// The sample interval it was designed for (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Filter one sample.
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// Each section's `([b0, b1, b2], [a1, a2])`, in cascade order.
    pub fn coefficients(&self) -> impl Iterator<Item = ([f64; 3], [f64; 2])> + '_ {
        self.sections.iter().map(|s| (s.b, s.a))
    }

    /// Sets each section's `(s1, s2)` state (e.g. from [`crate::comfort::stationary`]).
    ///
    /// Panics unless `states` has one entry per section.
    pub fn set_states(&mut self, states: &[[f64; 2]]) {
        assert_eq!(states.len(), self.sections.len(), "one state per section");
        for (s, v) in self.sections.iter_mut().zip(states) {
            (s.s1, s.s2) = (v[0], v[1]);
        }
    }

    /// Clear the state (as if no sample had been seen).
    pub fn reset(&mut self) {
        for s in &mut self.sections {
            s.s1 = 0.0;
            s.s2 = 0.0;
        }
    }

    /// The digital frequency response `H_d(e^{j 2 pi f dt})` as `(re, im)` at `f_hz` (Hz).
    pub fn digital_response(&self, f_hz: f64) -> (f64, f64) {
        let wt = 2.0 * PI * f_hz * self.dt;
        let h = self
            .sections
            .iter()
            .fold(Complex64::ONE, |acc, s| acc * s.response(wt));
        (h.re, h.im)
    }
}

/// Number of log-spaced frequencies of the per-section least-squares fit.
const FIT_POINTS: usize = 64;
/// Upper edge of the fit band as a fraction of Nyquist (0.175 fs: 175 Hz at 1 kHz, 87.5 Hz at
/// 500 Hz, so 80 Hz lies inside the fit band for every fs >= 460 Hz).
const FIT_EDGE: f64 = 0.35;

/// The band `(w_lo, w_hi)` (rad/s) over which a section with pole frequency `w0` is fitted.
fn fit_band(w0: f64, w_band: f64, dt: f64) -> (f64, f64) {
    let w_hi = (FIT_EDGE * PI / dt).min(2.0 * w_band);
    (0.1 * w0.min(w_hi), w_hi)
}

/// A [`WeightingFilter`] run on a lane of roads at once: the same sections and the same
/// operations in the same order, so each lane's output is bit-identical to the scalar filter's.
#[derive(Debug, Clone, Copy)]
pub struct LaneFilter<T, const S: usize> {
    b: [[f64; 3]; S],
    a: [[f64; 2]; S],
    s1: [T; S],
    s2: [T; S],
}

impl<T: crate::simd::Real, const S: usize> LaneFilter<T, S> {
    /// Copies the sections of `f`; `None` when `f` does not have exactly `S` sections.
    pub fn from_filter(f: &WeightingFilter) -> Option<Self> {
        if f.sections.len() != S {
            return None;
        }
        Some(LaneFilter {
            b: std::array::from_fn(|i| f.sections[i].b),
            a: std::array::from_fn(|i| f.sections[i].a),
            s1: [T::splat(0.0); S],
            s2: [T::splat(0.0); S],
        })
    }

    /// Starts lane `l` in `states[l]` (one `(s1, s2)` per section, e.g.
    /// from [`crate::comfort::stationary`]); lanes beyond `states` stay at rest.
    pub fn with_states(mut self, states: &[&[[f64; 2]]]) -> Self {
        let at = |l: usize, i: usize, j: usize| states.get(l).map_or(0.0, |s| s[i][j]);
        for i in 0..S {
            self.s1[i] = T::from_fn(|l| at(l, i, 0));
            self.s2[i] = T::from_fn(|l| at(l, i, 1));
        }
        self
    }

    /// Filter one sample of every lane.
    #[inline(always)]
    pub fn step(&mut self, x: T) -> T {
        let mut v = x;
        for i in 0..S {
            let (b, a) = (self.b[i], self.a[i]);
            let y = T::splat(b[0]) * v + self.s1[i];
            self.s1[i] = T::splat(b[1]) * v - T::splat(a[0]) * y + self.s2[i];
            self.s2[i] = T::splat(b[2]) * v - T::splat(a[1]) * y;
            v = y;
        }
        v
    }
}

impl WeightingFilter {
    /// Number of second-order sections.
    pub fn n_sections(&self) -> usize {
        self.sections.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::invalid_name;
    use crate::simd::{f64x4, Real};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn remembered_designs_are_the_designs_of_their_own_dt() {
        // compares with: Biquad::design called directly (no cache) for each (weighting, dt),
        // coefficient bits, with designs of other intervals interleaved so a wrong key shows.
        let bits = |sections: &[Biquad]| -> Vec<[u64; 5]> {
            sections
                .iter()
                .map(|b| [b.b[0], b.b[1], b.b[2], b.a[0], b.a[1]].map(f64::to_bits))
                .collect()
        };
        let direct = |w: Weighting, dt: f64| -> Vec<[u64; 5]> {
            let s: Vec<Biquad> = w
                .sections()
                .iter()
                .map(|s| Biquad::design(s, 2.0 * PI * w.params().f2, dt))
                .collect();
            bits(&s)
        };
        for _ in 0..2 {
            for dt in [1e-3, 2e-3, 5e-4, 1e-3 * (1.0 + f64::EPSILON)] {
                for w in [Weighting::Wk, Weighting::Wd, Weighting::We, Weighting::Wf] {
                    let mut f = WeightingFilter::new(w, dt).unwrap();
                    assert_eq!(bits(&f.sections), direct(w, dt), "{w} at dt {dt:e}");
                    // At rest, though the first round's filters were used.
                    assert!(f.sections.iter().all(|b| b.s1 == 0.0 && b.s2 == 0.0));
                    f.step(1.0);
                }
            }
        }
    }

    fn log_grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..n).map(move |i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
    }

    fn worst_digital_error(w: Weighting, dt: f64, lo: f64, hi: f64) -> f64 {
        let f = WeightingFilter::new(w, dt).unwrap();
        log_grid(lo, hi, 400)
            .map(|fr| {
                let (re, im) = f.digital_response(fr);
                let e = rel(re.hypot(im), w.magnitude(fr));
                // A NaN must fail the bound, not vanish in the max.
                if e.is_nan() {
                    f64::INFINITY
                } else {
                    e
                }
            })
            .fold(0.0, f64::max)
    }

    // Reference: the exact analog |H| (itself checked against ISO 2631-1 Table 3 above).
    // Worst relative errors measured over 0.5-80 Hz (400 log-spaced points):
    //   Wk: 1.4e-5 (dt 5e-4), 1.94e-4 (dt 1e-3), 3.21e-4 (dt 2e-3)
    //   Wd: 2.3e-5, 2.79e-4, 3.93e-4;  We: 2.4e-5, 2.94e-4, 4.09e-4
    //   Wf over 0.02-2 Hz: 1.0e-8 (dt 1e-3), 1.0e-9 (dt 1e-2), 8.9e-4 (dt 0.1)
    #[test]
    fn digital_matches_analog_magnitude() {
        let bounds = [
            (Weighting::Wk, [2e-5, 2.5e-4, 4e-4]),
            (Weighting::Wd, [3e-5, 3.5e-4, 5e-4]),
            (Weighting::We, [3e-5, 3.5e-4, 5e-4]),
        ];
        for (w, b) in bounds {
            for (dt, bound) in [5e-4, 1e-3, 2e-3].into_iter().zip(b) {
                let e = worst_digital_error(w, dt, 0.5, 80.0);
                assert!(e < bound, "{w} dt={dt}: worst error {e:.3e} >= {bound:.1e}");
            }
        }
        for (dt, bound) in [(1e-3, 1e-7), (1e-2, 1e-8), (0.1, 1.2e-3)] {
            let e = worst_digital_error(Weighting::Wf, dt, 0.02, 2.0);
            assert!(e < bound, "Wf dt={dt}: worst error {e:.3e} >= {bound:.1e}");
        }
        // At the lowest accepted rate (250 Hz) 80 Hz is 0.64 Nyquist: still within 5 %.
        assert!(worst_digital_error(Weighting::Wk, 4e-3, 0.5, 80.0) < 0.05);
    }

    // Reference: a sinusoid of amplitude A through a linear filter has steady-state r.m.s.
    // A/sqrt(2) |W(f)|; |W| is the analog value, so the tolerance is the magnitude bound above.
    // The 10 s window holds an integer number of periods, for which the discrete mean of
    // sin^2 is exactly 1/2.
    #[test]
    fn filtered_sine_has_weighted_rms() {
        let dt = 1e-3;
        let amp = 1.7;
        for f in [1.0, 6.3, 40.0, 80.0] {
            let mut filt = WeightingFilter::new(Weighting::Wk, dt).unwrap();
            let settle = 20_000;
            let measure = 10_000;
            let mut sum2 = 0.0;
            for k in 0..settle + measure {
                let x = amp * (2.0 * PI * f * k as f64 * dt).sin();
                let y = filt.step(x);
                if k >= settle {
                    sum2 += y * y;
                }
            }
            let rms = (sum2 / measure as f64).sqrt();
            let expected = amp / 2f64.sqrt() * Weighting::Wk.magnitude(f);
            assert!(rel(rms, expected) < 3e-4, "{f} Hz: {rms} vs {expected}");
            // And step() realises exactly the response digital_response() reports.
            let (re, im) = filt.digital_response(f);
            let digital = amp / 2f64.sqrt() * re.hypot(im);
            assert!(rel(rms, digital) < 1e-9, "{f} Hz: {rms} vs {digital}");
        }
    }

    #[test]
    fn reset_restores_initial_state() {
        let mut a = WeightingFilter::new(Weighting::Wd, 1e-3).unwrap();
        for k in 0..500 {
            a.step((k as f64 * 0.37).sin());
        }
        a.reset();
        let mut b = WeightingFilter::new(Weighting::Wd, 1e-3).unwrap();
        for k in 0..100 {
            let x = (k as f64 * 0.11).cos();
            assert_eq!(a.step(x), b.step(x));
        }
    }

    // Reference: the analog phase of Weighting::analog_response; the documented claim is that
    // the difference is a constant time advance of about 1.1 samples.
    #[test]
    fn phase_is_a_pure_time_shift() {
        let dt = 1e-3;
        for w in [Weighting::Wk, Weighting::Wd] {
            let filt = WeightingFilter::new(w, dt).unwrap();
            let shifts: Vec<f64> = log_grid(0.5, 80.0, 50)
                .map(|f| {
                    let (ar, ai) = w.analog_response(f);
                    let (dr, di) = filt.digital_response(f);
                    let mut d = di.atan2(dr) - ai.atan2(ar);
                    while d > PI {
                        d -= 2.0 * PI;
                    }
                    while d < -PI {
                        d += 2.0 * PI;
                    }
                    d / (2.0 * PI * f * dt)
                })
                .collect();
            let lo = shifts.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = shifts.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            assert!(lo > 1.0 && hi < 1.2, "{w}: shift {lo}..{hi} samples");
            assert!(hi - lo < 0.01, "{w}: shift {lo}..{hi} samples");
        }
    }

    #[test]
    fn bad_steps_are_errors() {
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let e = WeightingFilter::new(Weighting::Wk, dt).unwrap_err();
            assert_eq!(invalid_name(&e), "dt");
        }
        // fs = 200 Hz < 250 Hz for Wk; 1 Hz < 1.575 Hz for Wf; the bounds themselves pass.
        let e = WeightingFilter::new(Weighting::Wk, 5e-3).unwrap_err();
        assert_eq!(invalid_name(&e), "fs");
        assert!(e.to_string().contains("250"), "{e}");
        assert!(WeightingFilter::new(Weighting::Wk, 4e-3).is_ok());
        assert_eq!(
            invalid_name(&WeightingFilter::new(Weighting::Wf, 1.0).unwrap_err()),
            "fs"
        );
        assert!(WeightingFilter::new(Weighting::Wf, 0.5).is_ok());
    }

    /// The lane filter against the scalar filter it copies: bit-identical per lane.
    #[test]
    fn lane_filter_equals_scalar_filter() {
        for w in [Weighting::Wk, Weighting::We, Weighting::Wf] {
            let f = WeightingFilter::new(w, 1e-3).unwrap();
            let n = f.n_sections();
            let mut scalar: Vec<WeightingFilter> = (0..4).map(|_| f.clone()).collect();
            macro_rules! check {
                ($s:literal) => {{
                    let mut lane = LaneFilter::<f64x4, $s>::from_filter(&f).unwrap();
                    for k in 0..5000 {
                        let x = f64x4::from_fn(|l| {
                            ((k * (l + 1)) as f64 * 0.013).sin() + l as f64 * 0.1
                        });
                        let y = lane.step(x);
                        for l in 0..4 {
                            assert_eq!(y.lane(l).to_bits(), scalar[l].step(x.lane(l)).to_bits());
                        }
                    }
                }};
            }
            match n {
                2 => check!(2),
                3 => check!(3),
                4 => check!(4),
                5 => check!(5),
                _ => panic!("unexpected section count {n}"),
            }
        }
    }
}
