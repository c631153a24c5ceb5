//! The stationary state of a [`WeightingFilter`] driven by a sum of sinusoids: where its
//! sections' states would be at sample 0 had the filter been fed the signal forever, so that a
//! run started in the car's stationary state ([`crate::stationary`]) needs no warm-up for its
//! comfort filters either.
//!
//! # Method
//!
//! The input is `x[k] = Re sum_m X_m z_m^k`, `z_m = exp(i theta_m)`, `theta_m = omega_m dt`
//! (rad per sample). A direct-form-II-transposed biquad `y = b0 x + s1`, `s1' = b1 x - a1 y +
//! s2`, `s2' = b2 x - a2 y` driven by one line has, in its steady state, `y[k] = Re Y z^k` with
//! `Y = X N(w) / D(w)`, `w = 1 / z`, `N(w) = b0 + b1 w + b2 w^2`, `D(w) = 1 + a1 w + a2 w^2`,
//! and the states `S2 = (b2 X - a2 Y) w` and `S1 = (b1 X - a1 Y + S2) w` (the recursions with
//! every signal proportional to `z^k`). A cascade feeds each section's `Y` to the next. The
//! state at sample 0 is `Re sum_m S`, exact for an asymptotically stable filter (every
//! section's poles are inside the unit circle by design).
//!
//! Units: the states are in the unit of the input record (m/s^2, rad/s^2); `theta` in rad per
//! sample.
//!
//! Contracts: the result is the same bits on every SIMD path ([`crate::simd`]): the lines run
//! in lanes, but each lane's partial sum is one of eight fixed "virtual lanes" (line `m` in
//! virtual lane `m mod 8`), and the eight are added in one fixed order. Tested against a
//! scalar complex-number loop and against the filter run over a long stretch of the sinusoids.

use num_complex::Complex64;

use super::filter::WeightingFilter;
use crate::lanes::Real;
use crate::simd::{LaneTask, Simd};

/// Lines every lane width shares: the widest lane width, the number of virtual lanes.
const VIRTUAL: usize = 8;

/// The lines of a set of signals sampled every `dt`: per line its digital frequency and each
/// signal's complex amplitude. Held column by column, padded with silent lines to a multiple
/// of eight, so every lane width reads whole vectors.
#[derive(Debug, Clone, Default)]
pub struct LineSignals {
    n: usize,
    /// rad per sample
    theta: Vec<f64>,
    /// Per signal, the real and imaginary parts of its amplitude per line.
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
}

impl LineSignals {
    /// No lines yet, of `n_signals` signals.
    pub fn new(n_signals: usize) -> Self {
        LineSignals {
            re: vec![Vec::new(); n_signals],
            im: vec![Vec::new(); n_signals],
            ..LineSignals::default()
        }
    }

    /// Lines held (padding excluded).
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether no line is held.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Room for `n` more lines.
    pub fn reserve(&mut self, n: usize) {
        self.theta.reserve(n + VIRTUAL);
        for v in self.re.iter_mut().chain(self.im.iter_mut()) {
            v.reserve(n + VIRTUAL);
        }
    }

    /// Adds the line at `theta` rad per sample with the amplitudes `x` (one per signal).
    #[inline]
    pub fn push(&mut self, theta: f64, x: &[Complex64]) {
        assert_eq!(x.len(), self.re.len(), "one amplitude per signal");
        self.unpad();
        self.theta.push(theta);
        for (j, v) in x.iter().enumerate() {
            self.re[j].push(v.re);
            self.im[j].push(v.im);
        }
        self.n += 1;
    }

    /// Drops the padding (before a push), when there is any.
    fn unpad(&mut self) {
        let n = self.n;
        if self.theta.len() == n {
            return;
        }
        self.theta.truncate(n);
        for v in self.re.iter_mut().chain(self.im.iter_mut()) {
            v.truncate(n);
        }
    }

    /// Silent lines (amplitude 0 at theta = 0) up to a multiple of eight, so that every lane
    /// width reads whole vectors: each adds exactly zero, `D(1) = 1 + a1 + a2` being nonzero
    /// for a stable section. Done once the lines are in ([`WeightingFilter::stationary_states`]
    /// needs it).
    pub fn pad(&mut self) {
        let len = self.n.next_multiple_of(VIRTUAL);
        self.theta.resize(len, 0.0);
        for v in self.re.iter_mut().chain(self.im.iter_mut()) {
            v.resize(len, 0.0);
        }
    }
}

impl WeightingFilter {
    /// For each of `signals` (indices into `lines`, at most [`MAX_SIGNALS`]), the `(s1, s2)`
    /// state of each section at sample 0 with that signal as the input since forever (see the
    /// module docs), on the active SIMD path. `lines` must be padded ([`LineSignals::pad`]).
    pub fn stationary_states(&self, lines: &LineSignals, signals: &[usize]) -> Vec<Vec<[f64; 2]>> {
        self.stationary_states_on(crate::simd::active_or_baseline(), lines, signals)
    }

    /// [`Self::stationary_states`] on path `s` (one this CPU has).
    pub fn stationary_states_on(
        &self,
        s: Simd,
        lines: &LineSignals,
        signals: &[usize],
    ) -> Vec<Vec<[f64; 2]>> {
        assert!(
            signals.len() <= MAX_SIGNALS,
            "at most {MAX_SIGNALS} signals a pass"
        );
        assert_eq!(lines.theta.len() % VIRTUAL, 0, "LineSignals::pad first");
        let sections: Vec<([f64; 3], [f64; 2])> = self.coefficients().collect();
        crate::simd::on_lanes(
            s,
            StatesTask {
                sections: &sections,
                lines,
                signals,
            },
        )
    }
}

/// Signals one pass of [`WeightingFilter::stationary_states`] takes: the sections' responses
/// at a line are computed once for all of them.
pub const MAX_SIGNALS: usize = 3;

struct StatesTask<'a> {
    sections: &'a [([f64; 3], [f64; 2])],
    lines: &'a LineSignals,
    signals: &'a [usize],
}

impl LaneTask for StatesTask<'_> {
    type Output = Vec<Vec<[f64; 2]>>;
    #[inline(always)]
    fn run<T: Real>(self) -> Vec<Vec<[f64; 2]>> {
        let StatesTask {
            sections,
            lines,
            signals,
        } = self;
        let w = T::LANES;
        let slots = VIRTUAL / w;
        let (ns, nsig) = (sections.len(), signals.len());
        let zero = T::splat(0.0);
        let one = T::splat(1.0);
        let two = T::splat(2.0);
        // acc[(sig * ns + section) * slots + slot] = (sum Re S1, sum Re S2) of the slot's lines
        let mut acc = vec![(zero, zero); nsig * ns * slots];
        let coef: Vec<([T; 3], [T; 2])> = sections
            .iter()
            .map(|(b, a)| (b.map(T::splat), a.map(T::splat)))
            .collect();
        let mut x = [(zero, zero); MAX_SIGNALS];
        let halvings = halvings(&lines.theta);
        for (b, i) in (0..lines.theta.len()).step_by(w).enumerate() {
            let slot = b % slots;
            let (c, s) = cos_sin(T::from_slice(&lines.theta[i..]), halvings);
            // w = exp(-i theta) = (c, -s), w^2 = (c2, -s2)
            let c2 = c * c - s * s;
            let s2 = two * c * s;
            for (j, &sig) in signals.iter().enumerate() {
                x[j] = (
                    T::from_slice(&lines.re[sig][i..]),
                    T::from_slice(&lines.im[sig][i..]),
                );
            }
            for (k, &([b0, b1, b2], [a1, a2])) in coef.iter().enumerate() {
                // H = N(w) / D(w), once for every signal
                let (nr, ni) = (b0 + b1 * c + b2 * c2, zero - (b1 * s + b2 * s2));
                let (dr, di) = (one + a1 * c + a2 * c2, zero - (a1 * s + a2 * s2));
                let inv = one / (dr * dr + di * di);
                let hr = (nr * dr + ni * di) * inv;
                let hi = (ni * dr - nr * di) * inv;
                for (j, xj) in x.iter_mut().take(nsig).enumerate() {
                    let (xr, xi) = *xj;
                    let (yr, yi) = (xr * hr - xi * hi, xr * hi + xi * hr);
                    // S2 = (b2 X - a2 Y) w, S1 = (b1 X - a1 Y + S2) w; w = (c, -s)
                    let (qr, qi) = (b2 * xr - a2 * yr, b2 * xi - a2 * yi);
                    let (s2r, s2i) = (qr * c + qi * s, qi * c - qr * s);
                    let (rr, ri) = (b1 * xr - a1 * yr + s2r, b1 * xi - a1 * yi + s2i);
                    let s1r = rr * c + ri * s;
                    let a = &mut acc[(j * ns + k) * slots + slot];
                    *a = (a.0 + s1r, a.1 + s2r);
                    *xj = (yr, yi);
                }
            }
        }
        (0..nsig)
            .map(|j| {
                (0..ns)
                    .map(|k| {
                        let mut out = [0.0; 2];
                        for v in 0..VIRTUAL {
                            let (s1, s2) = acc[(j * ns + k) * slots + v / w];
                            out[0] += s1.lane(v % w);
                            out[1] += s2.lane(v % w);
                        }
                        out
                    })
                    .collect()
            })
            .collect()
    }
}

/// Terms of [`cos_sin`]'s series.
const SERIES_TERMS: usize = 9;

/// `(-1)^n / (2n)!` and `(-1)^n / (2n + 1)!`, n < [`SERIES_TERMS`].
const SERIES: ([f64; SERIES_TERMS], [f64; SERIES_TERMS]) = {
    let (mut c, mut s) = ([0.0; SERIES_TERMS], [0.0; SERIES_TERMS]);
    let (mut f, mut n) = (1.0, 0);
    while n < SERIES_TERMS {
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        c[n] = sign / f;
        f *= (2 * n + 1) as f64;
        s[n] = sign / f;
        f *= (2 * n + 2) as f64;
        n += 1;
    }
    (c, s)
};

/// Largest |theta| [`cos_sin`]'s series takes before its doublings, rad.
const SERIES_RANGE: f64 = 0.4;

/// How many times every line's angle is halved before the series, so that the largest is
/// within [`SERIES_RANGE`]: one count for all lines, so every lane width computes the same.
fn halvings(theta: &[f64]) -> u32 {
    let top = theta.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let mut k = 0;
    while top / f64::from(1u32 << k) > SERIES_RANGE && k < 30 {
        k += 1;
    }
    k
}

/// `(cos theta, sin theta)` per lane from add, sub and mul alone (the same IEEE operations on
/// every lane width and SIMD path, and ~10x cheaper than a scalar `sin_cos` per line): Taylor
/// series of `theta / 2^k` to degree 17, within 1e-16 there, then `k` double-angle steps
/// (each multiplies the rounding by about 2; the start needs ~1e-12).
#[inline(always)]
fn cos_sin<T: Real>(theta: T, k: u32) -> (T, T) {
    let x = theta * T::splat(1.0 / f64::from(1u32 << k));
    let x2 = x * x;
    // Horner in x^2: cos = 1 - x^2/2! + x^4/4! ..., sin = x (1 - x^2/3! + ...)
    let (mut c, mut s) = (T::splat(0.0), T::splat(0.0));
    for n in (0..SERIES_TERMS).rev() {
        c = c * x2 + T::splat(SERIES.0[n]);
        s = s * x2 + T::splat(SERIES.1[n]);
    }
    let mut s = s * x;
    for _ in 0..k {
        (c, s) = (c * c - s * s, T::splat(2.0) * s * c);
    }
    (c, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comfort::Weighting;
    use std::f64::consts::PI;

    /// A few lines with amplitudes and frequencies spread over the weighting's band.
    fn lines(dt: f64) -> (LineSignals, Vec<(f64, Complex64)>) {
        let mut out = LineSignals::new(1);
        let mut raw = Vec::new();
        for m in 0..37 {
            let f = 0.05 * 1.23f64.powi(m); // 0.05 Hz .. ~90 Hz
            let x = Complex64::from_polar(0.1 + 0.02 * m as f64, 0.7 * m as f64);
            let theta = 2.0 * PI * f * dt;
            out.push(theta, &[x]);
            raw.push((theta, x));
        }
        out.pad();
        (out, raw)
    }

    #[test]
    fn states_are_the_complex_recursions_on_every_path() {
        // Against the module docs' recursions written with num_complex, line by line.
        let dt = 1e-3;
        for w in [Weighting::Wk, Weighting::We, Weighting::Wf] {
            let f = WeightingFilter::new(w, dt).unwrap();
            let (sig, raw) = lines(dt);
            let mut want = vec![[0.0; 2]; f.n_sections()];
            for &(theta, x0) in &raw {
                let wz = Complex64::from_polar(1.0, -theta);
                let mut x = x0;
                for (k, (b, a)) in f.coefficients().enumerate() {
                    let n = b[0] + b[1] * wz + b[2] * wz * wz;
                    let d = 1.0 + a[0] * wz + a[1] * wz * wz;
                    let y = x * n / d;
                    let s2 = (b[2] * x - a[1] * y) * wz;
                    let s1 = (b[1] * x - a[0] * y + s2) * wz;
                    want[k][0] += s1.re;
                    want[k][1] += s2.re;
                    x = y;
                }
            }
            let paths = Simd::all_supported();
            let first = f.stationary_states_on(paths[0], &sig, &[0]).remove(0);
            for p in paths {
                let got = f.stationary_states_on(p, &sig, &[0]).remove(0);
                assert_eq!(
                    got,
                    first,
                    "{w} on {} differs from {}",
                    p.name(),
                    Simd::Sse2.name()
                );
            }
            // Rounding only (the high-pass sections' numerators cancel near z = 1): 1e-9.
            for (g, e) in first.iter().zip(&want) {
                for j in 0..2 {
                    let scale = e[j].abs().max(1e-3);
                    assert!((g[j] - e[j]).abs() < 1e-9 * scale, "{w}: {g:?} vs {e:?}");
                }
            }
        }
    }

    #[test]
    fn cos_sin_is_std_to_rounding() {
        // Against std's sin_cos, over the angles a line takes (up to pi after halvings).
        for i in 0..=4000 {
            let t = i as f64 * 3.2e-3 - 3.2;
            let k = halvings(&[t]);
            let (c, s) = cos_sin(t, k);
            let (ws, wc) = t.sin_cos();
            assert!(
                (c - wc).abs() < 4e-15 && (s - ws).abs() < 4e-15,
                "{t}: {c} {s}"
            );
        }
    }

    #[test]
    fn a_filter_started_there_has_no_transient() {
        // Against the filter itself: run from rest over 200 s of the sinusoids (the slowest
        // section, Wf's 0.08 Hz high-pass, has decayed by exp(-200 / 2.8)), the output of the
        // next samples is that of the filter started at sample 0 in the stationary state.
        let dt = 2e-3;
        let f0 = WeightingFilter::new(Weighting::Wf, dt).unwrap();
        let (sig, raw) = lines(dt);
        let signal = |k: i64| -> f64 {
            raw.iter()
                .map(|&(th, x)| (x * Complex64::from_polar(1.0, th * k as f64)).re)
                .sum()
        };
        let warm = (200.0 / dt) as i64;
        let mut long = f0.clone();
        for k in -warm..0 {
            long.step(signal(k));
        }
        let mut started = f0.clone();
        started.set_states(&f0.stationary_states(&sig, &[0])[0]);
        for k in 0..2000 {
            let (a, b) = (long.step(signal(k)), started.step(signal(k)));
            assert!((a - b).abs() < 1e-9, "sample {k}: {a} vs {b}");
        }
    }
}
