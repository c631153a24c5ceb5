//! The stationary state of [`WeightingFilter`]s driven by a sum of sinusoids: where their
//! sections' states would be at sample 0 had the filters been fed the signal forever, so that a
//! run started in the car's stationary state ([`crate::stationary`]) needs no warm-up for its
//! comfort filters either.
//!
//! # Method
//!
//! The input is `x[k] = Re sum_m X_m z_m^k`, `z_m = exp(i theta_m)`, `theta_m = omega_m dt`
//! (rad per sample). A direct-form-II-transposed biquad `y = b0 x + s1`, `s1' = b1 x - a1 y +
//! s2`, `s2' = b2 x - a2 y` driven by one line has, in its steady state, `y[k] = Re Y z^k` with
//! `Y = H X`, `H = N(w) / D(w)`, `w = 1 / z`, `N(w) = b0 + b1 w + b2 w^2`, `D(w) = 1 + a1 w +
//! a2 w^2`, and the states `S2 = (b2 X - a2 Y) w` and `S1 = (b1 X - a1 Y + S2) w` (the
//! recursions with every signal proportional to `z^k`). A cascade feeds each section's `Y` to
//! the next. The state at sample 0 is `Re sum_m S`, exact for an asymptotically stable filter
//! (every section's poles are inside the unit circle by design).
//!
//! A [`FilterPlan`] names the filters and their channels: each channel is one filter driven by
//! a weighted sum of three signals (the body's heave, pitch and roll accelerations; the seat's
//! signal is one such sum). [`PlanLanes`] adds lines a lane vector at a time; the stationary
//! start ([`crate::stationary`]) feeds it each line's accelerations inside its own sum over the
//! lines, so that the road's lines are read once.
//!
//! Units: the states are in the unit of the input record (m/s^2, rad/s^2); `theta` in rad per
//! sample.
//!
//! Contracts: the result is the same bits on every SIMD path ([`crate::simd`]) and lane width:
//! lines come in blocks of eight, line `j` of a block adds to "virtual lane" `j` whatever the
//! width, and the eight virtual lanes are added in one fixed order at the end; the angle's
//! cosine and sine come from add, sub and mul alone (`cos_sin`). Tested against the
//! recursions written with complex numbers and against a filter run for 200 s from rest.

use super::filter::WeightingFilter;
use crate::simd::Real;

/// Lines per block: the widest lane width, the number of virtual lanes.
pub const BLOCK: usize = 8;

/// Signals a channel's input is a weighted sum of (the body's heave, pitch and roll
/// accelerations for the comfort filters).
pub const SIGNALS: usize = 3;

/// A plan's stationary states: per channel, per section `(s1, s2)`.
pub type FilterStates = Vec<Vec<[f64; 2]>>;

/// Most filters and sections per filter a [`FilterPlan`] holds (the comfort filters: three,
/// of at most four sections).
pub const MAX_FILTERS: usize = 4;
pub const MAX_SECTIONS: usize = 4;

/// Filters and channels to start stationary: channel `c` is filter `channels[c].0` driven by
/// `sum_j channels[c].1[j] signal_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterPlan {
    /// Per filter, each section's `([b0, b1, b2], [a1, a2])`.
    filters: Vec<Vec<([f64; 3], [f64; 2])>>,
    channels: Vec<(usize, [f64; SIGNALS])>,
    /// Sample interval, s.
    pub dt: f64,
}

impl FilterPlan {
    /// The plan of `filters`, all sampled every `dt` (s), and their `channels`.
    ///
    /// Panics if a channel names a filter that is not there, or past [`MAX_FILTERS`] filters
    /// or [`MAX_SECTIONS`] sections.
    pub fn new(filters: &[&WeightingFilter], channels: Vec<(usize, [f64; SIGNALS])>) -> Self {
        assert!(
            channels.iter().all(|c| c.0 < filters.len()),
            "a channel's filter"
        );
        assert!(
            filters.len() <= MAX_FILTERS,
            "at most {MAX_FILTERS} filters"
        );
        assert!(
            filters.iter().all(|f| f.n_sections() <= MAX_SECTIONS),
            "sections"
        );
        FilterPlan {
            dt: filters.first().map_or(1.0, |f| f.dt()),
            filters: filters.iter().map(|f| f.coefficients().collect()).collect(),
            channels,
        }
    }

    /// Channels of the plan.
    pub fn n_channels(&self) -> usize {
        self.channels.len()
    }

    /// Sections of channel `c`'s filter.
    pub fn n_sections(&self, c: usize) -> usize {
        self.filters[self.channels[c].0].len()
    }

    /// The states of lines given one by one: `(omega rad/s, amplitudes of the signals)`, on
    /// SIMD path `s` ([`PlanLanes`] in blocks of eight). Per channel, per section `(s1, s2)`.
    pub fn states_of(
        &self,
        s: crate::simd::Simd,
        lines: &[(f64, [num_complex::Complex64; SIGNALS])],
    ) -> FilterStates {
        crate::simd::on_lanes(s, StatesTask { plan: self, lines })
    }
}

struct StatesTask<'a> {
    plan: &'a FilterPlan,
    lines: &'a [(f64, [num_complex::Complex64; SIGNALS])],
}

impl crate::simd::LaneTask for StatesTask<'_> {
    type Output = FilterStates;
    #[inline(always)]
    fn run<T: Real>(self) -> Self::Output {
        let mut lanes = PlanLanes::<T>::new(self.plan);
        for block in self.lines.chunks(BLOCK) {
            let at = |j: usize| block.get(j);
            let omega: [f64; BLOCK] = std::array::from_fn(|j| at(j).map_or(0.0, |l| l.0));
            lanes.start_block(&omega);
            for sub in 0..BLOCK / T::LANES {
                let lane = |l: usize| at(sub * T::LANES + l);
                let w = T::from_fn(|l| lane(l).map_or(0.0, |v| v.0));
                // a loop, not `array::from_fn` (see `stationary::modal_sum`)
                let mut x = [(T::splat(0.0), T::splat(0.0)); SIGNALS];
                for (j, xj) in x.iter_mut().enumerate() {
                    *xj = (
                        T::from_fn(|l| lane(l).map_or(0.0, |v| v.1[j].re)),
                        T::from_fn(|l| lane(l).map_or(0.0, |v| v.1[j].im)),
                    );
                }
                lanes.add(sub, w, &x);
            }
        }
        lanes.finish()
    }
}

/// [`FilterPlan`]'s sums on lanes `T`: per channel, section and slot (`BLOCK / T::LANES`
/// vectors make a block), the sums of `Re S1` and `Re S2`.
pub struct PlanLanes<T> {
    coef: Vec<Vec<([T; 3], [T; 2])>>,
    channels: Vec<(usize, [T; SIGNALS])>,
    dt: T,
    /// `acc[offset[c] + section * slots + slot]`
    acc: Vec<(T, T)>,
    offset: Vec<usize>,
    /// Per filter, its channels.
    by_filter: Vec<Vec<usize>>,
    /// The current block's halvings ([`cos_sin`]).
    halvings: u32,
}

impl<T: Real> PlanLanes<T> {
    /// Empty sums for `plan`.
    #[inline(always)]
    pub fn new(plan: &FilterPlan) -> Self {
        let slots = BLOCK / T::LANES;
        let mut offset = Vec::with_capacity(plan.channels.len());
        let mut len = 0;
        for c in 0..plan.channels.len() {
            offset.push(len);
            len += plan.n_sections(c) * slots;
        }
        let zero = T::splat(0.0);
        PlanLanes {
            coef: plan
                .filters
                .iter()
                .map(|f| {
                    f.iter()
                        .map(|(b, a)| (b.map(T::splat), a.map(T::splat)))
                        .collect()
                })
                .collect(),
            channels: plan
                .channels
                .iter()
                .map(|&(f, w)| (f, w.map(T::splat)))
                .collect(),
            dt: T::splat(plan.dt),
            acc: vec![(zero, zero); len],
            offset,
            by_filter: (0..plan.filters.len())
                .map(|f| {
                    (0..plan.channels.len())
                        .filter(|&c| plan.channels[c].0 == f)
                        .collect()
                })
                .collect(),
            halvings: 0,
        }
    }

    /// Starts a block of eight lines of angular frequencies `omega` (rad/s; a missing line's
    /// is 0): fixes the block's halvings, the same for every lane width.
    #[inline(always)]
    pub fn start_block(&mut self, omega: &[f64; BLOCK]) {
        let dt = self.dt.lane(0);
        let top = omega.iter().fold(0.0f64, |m, w| m.max((w * dt).abs()));
        self.halvings = halvings(top);
    }

    /// Adds sub-vector `sub` of the block (lines `sub * LANES ..`): angular frequencies `w`
    /// (rad/s) and each signal's amplitude `(re, im)`.
    #[inline(always)]
    pub fn add(&mut self, sub: usize, w: T, x: &[(T, T); SIGNALS]) {
        let slots = BLOCK / T::LANES;
        let zero = T::splat(0.0);
        let one = T::splat(1.0);
        let two = T::splat(2.0);
        let (c, s) = cos_sin(w * self.dt, self.halvings);
        // w = exp(-i theta) = (c, -s), w^2 = (c2, -s2)
        let c2 = c * c - s * s;
        let s2 = two * c * s;
        // Per filter and section, at these lines, once for all its channels: the response
        // H = N / D and the states per unit input, S2 = G2 X and S1 = G1 X (the recursions
        // are linear in X): G2 = (b2 - a2 H) w, G1 = (b1 - a1 H + G2) w, w = (c, -s).
        for (f, coef) in self.coef.iter().enumerate() {
            let mut g = [[(zero, zero); 3]; MAX_SECTIONS];
            for (gk, &([b0, b1, b2], [a1, a2])) in g.iter_mut().zip(coef) {
                let (nr, ni) = (b0 + b1 * c + b2 * c2, zero - (b1 * s + b2 * s2));
                let (dr, di) = (one + a1 * c + a2 * c2, zero - (a1 * s + a2 * s2));
                let inv = one / (dr * dr + di * di);
                let (hr, hi) = ((nr * dr + ni * di) * inv, (ni * dr - nr * di) * inv);
                let (pr, pi) = (b2 - a2 * hr, zero - a2 * hi);
                let (g2r, g2i) = (pr * c + pi * s, pi * c - pr * s);
                let (rr, ri) = (b1 - a1 * hr + g2r, zero - a1 * hi + g2i);
                let (g1r, g1i) = (rr * c + ri * s, ri * c - rr * s);
                *gk = [(hr, hi), (g1r, g1i), (g2r, g2i)];
            }
            let g = &g[..coef.len()];
            for &ch in &self.by_filter[f] {
                let wt = self.channels[ch].1;
                let (mut xr, mut xi) = (zero, zero);
                for j in 0..SIGNALS {
                    xr = xr + wt[j] * x[j].0;
                    xi = xi + wt[j] * x[j].1;
                }
                let acc = &mut self.acc[self.offset[ch]..];
                for (k, &[(hr, hi), (g1r, g1i), (g2r, g2i)]) in g.iter().enumerate() {
                    let s1r = xr * g1r - xi * g1i;
                    let s2r = xr * g2r - xi * g2i;
                    let a = &mut acc[k * slots + sub];
                    *a = (a.0 + s1r, a.1 + s2r);
                    (xr, xi) = (xr * hr - xi * hi, xr * hi + xi * hr);
                }
            }
        }
    }

    /// Per channel, per section `(s1, s2)`: the virtual lanes added in order.
    pub fn finish(&self) -> FilterStates {
        let w = T::LANES;
        let slots = BLOCK / w;
        (0..self.channels.len())
            .map(|ch| {
                let n = self.coef[self.channels[ch].0].len();
                (0..n)
                    .map(|k| {
                        let (mut s1, mut s2) = ([0.0; BLOCK], [0.0; BLOCK]);
                        for slot in 0..slots {
                            let (a, b) = self.acc[self.offset[ch] + k * slots + slot];
                            a.store(&mut s1[slot * w..]);
                            b.store(&mut s2[slot * w..]);
                        }
                        let mut out = [0.0; 2];
                        for v in 0..BLOCK {
                            out[0] += s1[v];
                            out[1] += s2[v];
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

/// How many times an angle up to `top` (rad) is halved before the series, so that it is
/// within [`SERIES_RANGE`].
fn halvings(top: f64) -> u32 {
    let mut k = 0;
    while top / f64::from(1u32 << k) > SERIES_RANGE && k < 30 {
        k += 1;
    }
    k
}

/// `(cos theta, sin theta)` per lane from add, sub and mul alone (the same IEEE operations on
/// every lane width and SIMD path, and several times cheaper than a scalar `sin_cos` per
/// line): Taylor series of `theta / 2^k` to degree 17, within 1e-16 there, then `k`
/// double-angle steps (each about doubles the rounding; the start needs ~1e-12).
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
    use crate::simd::Simd;
    use num_complex::Complex64;
    use std::f64::consts::PI;

    /// 37 lines spread over the weighting's band, three signals each.
    fn lines() -> Vec<(f64, [Complex64; SIGNALS])> {
        (0..37)
            .map(|m| {
                let f = 0.05 * 1.23f64.powi(m); // 0.05 Hz .. ~90 Hz
                let x = |j: usize| {
                    Complex64::from_polar(
                        0.1 + 0.02 * (m as f64 + j as f64),
                        0.7 * m as f64 + j as f64,
                    )
                };
                (2.0 * PI * f, [x(0), x(1), x(2)])
            })
            .collect()
    }

    #[test]
    fn cos_sin_is_std_to_rounding() {
        // Against std's sin_cos, over the angles a line takes (up to pi after halvings).
        for i in 0..=4000 {
            let t = i as f64 * 3.2e-3 - 3.2;
            let (c, s) = cos_sin(t, halvings(t.abs()));
            let (ws, wc) = t.sin_cos();
            assert!(
                (c - wc).abs() < 4e-15 && (s - ws).abs() < 4e-15,
                "{t}: {c} {s}"
            );
        }
    }

    #[test]
    fn states_are_the_complex_recursions_on_every_path() {
        // Against the module docs' recursions written with num_complex, line by line, for a
        // channel of each weighting on a weighted sum of the three signals.
        let dt = 1e-3;
        let f: Vec<WeightingFilter> = [Weighting::Wk, Weighting::We, Weighting::Wf]
            .map(|w| WeightingFilter::new(w, dt).unwrap())
            .into();
        let channels = vec![
            (0, [1.0, -0.2, 0.37]),
            (1, [0.0, 1.0, 0.0]),
            (2, [0.5, 0.0, -2.0]),
        ];
        let plan = FilterPlan::new(&[&f[0], &f[1], &f[2]], channels.clone());
        let raw = lines();
        let paths = Simd::all_supported();
        let first = plan.states_of(paths[0], &raw);
        for p in &paths {
            assert_eq!(plan.states_of(*p, &raw), first, "{} differs", p.name());
        }
        for (ch, &(fi, wt)) in channels.iter().enumerate() {
            let mut want = vec![[0.0; 2]; f[fi].n_sections()];
            for &(omega, xs) in &raw {
                let wz = Complex64::from_polar(1.0, -omega * dt);
                let mut x = xs[0] * wt[0] + xs[1] * wt[1] + xs[2] * wt[2];
                for (k, (b, a)) in f[fi].coefficients().enumerate() {
                    let y = x * (b[0] + b[1] * wz + b[2] * wz * wz)
                        / (1.0 + a[0] * wz + a[1] * wz * wz);
                    let s2 = (b[2] * x - a[1] * y) * wz;
                    let s1 = (b[1] * x - a[0] * y + s2) * wz;
                    want[k][0] += s1.re;
                    want[k][1] += s2.re;
                    x = y;
                }
            }
            // Rounding only (the high-pass sections' numerators cancel near z = 1): 1e-9.
            for (g, e) in first[ch].iter().zip(&want) {
                for j in 0..2 {
                    let scale = e[j].abs().max(1e-3);
                    assert!(
                        (g[j] - e[j]).abs() < 1e-9 * scale,
                        "channel {ch}: {g:?} vs {e:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_filter_started_there_has_no_transient() {
        // Against the filter itself: run from rest over 200 s of the sinusoids (the slowest
        // section, Wf's 0.08 Hz high-pass, has decayed by exp(-200 / 2.8)), the output of the
        // next samples is that of the filter started at sample 0 in the stationary state.
        let dt = 2e-3;
        let f0 = WeightingFilter::new(Weighting::Wf, dt).unwrap();
        let plan = FilterPlan::new(&[&f0], vec![(0, [1.0, 0.0, 0.0])]);
        let raw = lines();
        let signal = |k: i64| -> f64 {
            raw.iter()
                .map(|&(om, x)| (x[0] * Complex64::from_polar(1.0, om * dt * k as f64)).re)
                .sum()
        };
        let warm = (200.0 / dt) as i64;
        let mut long = f0.clone();
        for k in -warm..0 {
            long.step(signal(k));
        }
        let mut started = f0.clone();
        started.set_states(&plan.states_of(crate::simd::active_or_baseline(), &raw)[0]);
        for k in 0..2000 {
            let (a, b) = (long.step(signal(k)), started.step(signal(k)));
            assert!((a - b).abs() < 1e-9, "sample {k}: {a} vs {b}");
        }
    }
}
