//! The road as a tyre with a contact length sees it ([`SeenRoad`]): each wheel's input is the
//! road averaged over its footprint, `zr_l(x) = (1/l) int_{x-l/2}^{x+l/2} zr(s) ds` (MODEL.md,
//! "Real suspension hardware"), and its slope the exact derivative of that average,
//! `(zr(x + l/2) - zr(x - l/2)) / l`. Lengths in m, wavenumbers in cycle/m.
//!
//! # Exact on every road
//!
//! - A spectral line of wavenumber `n` is multiplied by [`footprint_gain`] `sinc(n l)` (the
//!   average of `exp(2 pi i n s)` over the window): an ISO 8608 road's lines are scaled before
//!   synthesis ([`filter_lines`]), so the grid the car drives, its stationary start and
//!   `damperx.linear.random_response` (which multiplies the PSD by `sinc^2`) all describe the
//!   same averaged road; a sine is a sine of amplitude `A sinc(l / lambda)`.
//! - A bump (a trapezoid) and a measured profile (a linear interpolant, zero outside) are
//!   averaged exactly, through the closed-form integral of the height.
//!
//! # Resolution
//!
//! The resolution rule ([`super::check_resolved`]) applies to the averaged road. The rule's
//! wavelengths for point contact count a rise from 0 to full height as half a wavelength: a
//! bump's ramp `r` (wavelength `2 r`), a profile's hat of spacing `dx` (wavelength `2 dx`).
//! Both shapes are convolutions of boxes: the trapezoid of ramp `r` and top `t` is one of
//! widths `r` and `r + t` (scaled), the hat one of two widths `dx`; the footprint convolves
//! one box of width `l` more. A convolution of boxes of widths `w_k` (sum `S`, largest `W`)
//! rises monotonically to its maximum over `min(S - W, S / 2)` ([`box_rise`]; `r` and `dx`
//! for point contact, so the rule is unchanged there), and the averaged road's shortest
//! wavelength is twice that: a footprint only lengthens it, so it never makes a road harder
//! to resolve (a tyre footprint therefore has no bound from the step: any finite `l >= 0`).
//! A sine keeps its wavelength.

use super::fixed::BumpRoad;
use super::iso8608::{sinc, RoadLines};
use super::measured::ProfileRoad;
use super::{AnyRoad, Feature, Road, ShortestWavelength, SineRoad, TrackSample};
use crate::error::{check_non_negative, Result};

/// Amplitude factor of a tyre footprint of length `l` (m) on a spectral line of wavenumber
/// `n` (cycle/m): `sinc(n l) = sin(pi n l) / (pi n l)`; the PSD's factor is its square.
pub fn footprint_gain(n: f64, l: f64) -> f64 {
    sinc(n * l)
}

/// Scales every line of `lines` by [`footprint_gain`] at its wavenumber: the lines of the road
/// averaged over a footprint of length `l` (m). Nothing changes for `l = 0`.
pub fn filter_lines(lines: &mut RoadLines, l: f64) {
    if l == 0.0 {
        return;
    }
    for i in 0..lines.left.len() {
        let g = footprint_gain(lines.wavenumber(i), l);
        lines.left[i] *= g;
        lines.right[i] *= g;
    }
}

/// How far a convolution of boxes of widths `widths` (m) rises from 0 to its maximum, m:
/// `min(S - W, S / 2)` with `S` their sum and `W` the largest (see the module docs).
pub fn box_rise(widths: &[f64]) -> f64 {
    let s: f64 = widths.iter().sum();
    let w = widths.iter().copied().fold(0.0, f64::max);
    (s - w).min(0.5 * s)
}

/// A bump averaged over a footprint of length `l`, exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AveragedBump {
    bump: BumpRoad,
    l: f64,
}

impl Road for AveragedBump {
    // Out of line: [`SeenRoad::sample`] is inlined into the march, and only its point-contact
    // arm should be (see there).
    #[inline(never)]
    fn sample(&self, x: f64) -> TrackSample {
        let (a, b) = (x - 0.5 * self.l, x + 0.5 * self.l);
        let h = (self.bump.integral(b) - self.bump.integral(a)) / self.l;
        let s = (self.bump.profile(b).0 - self.bump.profile(a).0) / self.l;
        let (left, right) = self.bump.tracks;
        TrackSample {
            left: if left { h } else { 0.0 },
            right: if right { h } else { 0.0 },
            left_slope: if left { s } else { 0.0 },
            right_slope: if right { s } else { 0.0 },
        }
    }

    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        let b = &self.bump;
        b.shortest_wavelength().map(|_| ShortestWavelength {
            wavelength: 2.0 * box_rise(&[b.ramp, b.ramp + b.top, self.l]),
            feature: Feature::AveragedRamp { footprint: self.l },
        })
    }
}

/// A measured profile averaged over a footprint of length `l`, exactly (through the cumulative
/// integrals of its interpolants).
#[derive(Debug, Clone, PartialEq)]
pub struct AveragedProfile<'a> {
    road: &'a ProfileRoad,
    l: f64,
    cum: [Vec<f64>; 2],
}

impl Road for AveragedProfile<'_> {
    #[inline(never)]
    fn sample(&self, x: f64) -> TrackSample {
        let p = self.road;
        let [ia, ha] = p.integral_and_height(&self.cum, x - 0.5 * self.l);
        let [ib, hb] = p.integral_and_height(&self.cum, x + 0.5 * self.l);
        let inv = 1.0 / self.l;
        TrackSample {
            left: (ib[0] - ia[0]) * inv,
            right: (ib[1] - ia[1]) * inv,
            left_slope: (hb[0] - ha[0]) * inv,
            right_slope: (hb[1] - ha[1]) * inv,
        }
    }

    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        let dx = self.road.min_spacing();
        self.road.shortest_wavelength().map(|_| ShortestWavelength {
            wavelength: 2.0 * box_rise(&[dx, dx, self.l]),
            feature: Feature::AveragedSpacing { footprint: self.l },
        })
    }
}

/// A fixed road as a tyre of contact length `l` sees it (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub enum SeenRoad<'a> {
    /// Point contact (`l = 0`), or a flat road: the road itself.
    Point(&'a AnyRoad),
    /// A sine under a footprint: the sine of amplitude `A sinc(l / lambda)` (an
    /// [`AnyRoad::Sine`], so it is sampled as the point-contact sine is).
    Sine(AnyRoad),
    Bump(AveragedBump),
    Profile(AveragedProfile<'a>),
}

impl<'a> SeenRoad<'a> {
    /// `road` under a footprint of `footprint` m; the error names `tyre_footprint`.
    pub fn new(road: &'a AnyRoad, footprint: f64) -> Result<Self> {
        let l = check_non_negative("tyre_footprint", footprint)?;
        if l == 0.0 {
            return Ok(SeenRoad::Point(road));
        }
        Ok(match road {
            AnyRoad::Flat => SeenRoad::Point(road),
            AnyRoad::Sine(s) => SeenRoad::Sine(AnyRoad::Sine(SineRoad {
                amplitude: s.amplitude * footprint_gain(1.0 / s.wavelength, l),
                ..*s
            })),
            AnyRoad::Bump(b) => SeenRoad::Bump(AveragedBump { bump: *b, l }),
            AnyRoad::Profile(p) => SeenRoad::Profile(AveragedProfile {
                road: p,
                l,
                cum: p.cumulative_tracks(),
            }),
        })
    }

    /// The sine the wheels see, on a sine road (for its stationary start).
    pub fn sine(&self) -> Option<&SineRoad> {
        match self {
            SeenRoad::Point(AnyRoad::Sine(s)) | SeenRoad::Sine(AnyRoad::Sine(s)) => Some(s),
            _ => None,
        }
    }
}

impl Road for SeenRoad<'_> {
    // Inlined, so point contact (the paper's, and every car without a footprint) costs one
    // discriminant test over the road itself: out of line, this dispatch made a batch on a
    // flat road ~12 % slower (perf: the time in the road's sample grew by 75 %).
    #[inline(always)]
    fn sample(&self, x: f64) -> TrackSample {
        match self {
            SeenRoad::Point(r) => r.sample(x),
            SeenRoad::Sine(r) => r.sample(x),
            SeenRoad::Bump(b) => b.sample(x),
            SeenRoad::Profile(p) => p.sample(x),
        }
    }

    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        match self {
            SeenRoad::Point(r) => r.shortest_wavelength(),
            SeenRoad::Sine(r) => r.shortest_wavelength(),
            SeenRoad::Bump(b) => b.shortest_wavelength(),
            SeenRoad::Profile(p) => p.shortest_wavelength(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::invalid_name;
    use std::f64::consts::PI;

    /// `(1/l) int_{x-l/2}^{x+l/2} f` by composite Gauss-Legendre (5 points on each of `m`
    /// panels, the panels' ends at the breakpoints `kinks` inside the window too, so a
    /// piecewise-polynomial integrand is integrated exactly up to rounding).
    fn mean(f: &dyn Fn(f64) -> f64, x: f64, l: f64, kinks: &[f64], m: usize) -> f64 {
        let (a, b) = (x - 0.5 * l, x + 0.5 * l);
        let mut ends: Vec<f64> = (0..=m).map(|k| a + (b - a) * k as f64 / m as f64).collect();
        ends.extend(kinks.iter().copied().filter(|&k| k > a && k < b));
        ends.sort_by(f64::total_cmp);
        let nodes = [
            (0.0, 128.0 / 225.0),
            (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        ];
        let mut sum = 0.0;
        for w in ends.windows(2) {
            let (c, h) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            for &(t, wt) in &nodes {
                sum += wt * h * f(c + h * t);
                if t != 0.0 {
                    sum += wt * h * f(c - h * t);
                }
            }
        }
        sum / l
    }

    #[test]
    fn a_bump_under_a_footprint_is_its_moving_average() {
        // Against the window mean of the point-contact bump's own height, integrated by
        // Gauss-Legendre with panels ending at the trapezoid's corners (exact for the
        // piecewise-linear height); slopes against a central difference of the averaged
        // height. Footprints shorter and longer than the ramps and the top.
        let bump = BumpRoad::new(0.08, 0.5, 0.3, 2.0).unwrap();
        let kinks = [2.0, 2.5, 2.8, 3.3];
        let road = AnyRoad::Bump(bump.on_track(true, false));
        for l in [0.05, 0.2, 0.7, 2.0] {
            let seen = SeenRoad::new(&road, l).unwrap();
            for i in 0..400 {
                let x = 0.5 + i as f64 * 0.0113;
                let s = seen.sample(x);
                let want = mean(&|u| bump.sample(u).left, x, l, &kinks, 4);
                assert!(
                    (s.left - want).abs() < 1e-14,
                    "l {l} x {x}: {} {want}",
                    s.left
                );
                assert_eq!((s.right, s.right_slope), (0.0, 0.0));
                let h = 1e-6;
                let d = (seen.sample(x + h).left - seen.sample(x - h).left) / (2.0 * h);
                // The average's slope is continuous: the difference is O(h) off near its kinks.
                assert!(
                    (d - s.left_slope).abs() < 1e-5,
                    "l {l} x {x}: {d} {}",
                    s.left_slope
                );
            }
        }
    }

    #[test]
    fn a_profile_under_a_footprint_is_its_moving_average() {
        // Against the window mean of the profile's own interpolant (held at its end heights
        // past the data), by
        // Gauss-Legendre with panels ending at the sample points: a non-uniform grid (the
        // bisection lookup) and windows reaching past both ends.
        let x = vec![0.0, 0.3, 0.35, 1.0, 1.6, 1.75, 2.4];
        let left = vec![0.0, 0.02, -0.01, 0.03, 0.0, 0.015, 0.01];
        let right = vec![0.01, 0.0, 0.02, -0.02, 0.01, 0.0, 0.005];
        let p = ProfileRoad::new(x.clone(), left, right).unwrap();
        let road = AnyRoad::Profile(p.clone());
        for l in [0.04, 0.25, 1.1] {
            let seen = SeenRoad::new(&road, l).unwrap();
            for i in 0..300 {
                let at = -0.8 + i as f64 * 0.0131;
                let s = seen.sample(at);
                let wl = mean(&|u| p.sample(u).left, at, l, &x, 4);
                let wr = mean(&|u| p.sample(u).right, at, l, &x, 4);
                assert!((s.left - wl).abs() < 1e-14, "l {l} x {at}");
                assert!((s.right - wr).abs() < 1e-14, "l {l} x {at}");
                // Slope: the difference of the edge heights over l, by definition.
                let (a, b) = (p.sample(at - 0.5 * l), p.sample(at + 0.5 * l));
                assert!((s.left_slope - (b.left - a.left) / l).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_sine_under_a_footprint_is_a_sine_times_sinc() {
        // The window mean of A sin(2 pi x / lambda), by Gauss-Legendre on many panels, against
        // the sine the footprint gives (amplitude A sinc(l / lambda), negative past l =
        // lambda); the same for the right track's phase.
        let sine = SineRoad::new(0.02, 1.5, 60.0).unwrap();
        let road = AnyRoad::Sine(sine);
        for l in [0.1, 0.75, 2.2] {
            let seen = SeenRoad::new(&road, l).unwrap();
            let want = 0.02 * (PI * l / 1.5).sin() / (PI * l / 1.5);
            assert!((seen.sine().unwrap().amplitude - want).abs() < 1e-16);
            for i in 0..50 {
                let x = -3.0 + i as f64 * 0.173;
                let s = seen.sample(x);
                let ml = mean(&|u| sine.sample(u).left, x, l, &[], 64);
                let mr = mean(&|u| sine.sample(u).right, x, l, &[], 64);
                assert!((s.left - ml).abs() < 1e-14 && (s.right - mr).abs() < 1e-14);
            }
        }
        assert_eq!(SeenRoad::new(&road, 0.0).unwrap(), SeenRoad::Point(&road));
    }

    #[test]
    fn lines_under_a_footprint_are_the_average_of_the_lines() {
        // A comb's heights after filter_lines against the window mean of the unfiltered comb
        // (summed line by line), by Gauss-Legendre.
        use crate::road::iso8608::{Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass};
        let spec = Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap();
        let gen = Iso8608Generator::new(RandomRoad::new(spec, 400.0).unwrap()).unwrap();
        let mut lines = RoadLines::default();
        gen.lines_into(3, 1, &mut lines);
        let raw = lines.clone();
        filter_lines(&mut lines, 0.3);
        for x in [0.0, 7.3, 150.2] {
            let (l, r) = lines.height(x);
            let ml = mean(&|u| raw.height(u).0, x, 0.3, &[], 16);
            let mr = mean(&|u| raw.height(u).1, x, 0.3, &[], 16);
            assert!((l - ml).abs() < 1e-12 && (r - mr).abs() < 1e-12, "{x}");
        }
        let before = lines.clone();
        filter_lines(&mut lines, 0.0);
        assert_eq!(lines, before);
    }

    #[test]
    fn resolution_of_the_averaged_road_is_twice_its_rise() {
        // Hand values of min(S - W, S / 2): the point-contact rules come back for l = 0
        // (ramp r, spacing dx), a short footprint adds to the rise, a long one caps it at the
        // narrower widths' sum.
        assert_eq!(box_rise(&[0.5, 0.8, 0.0]), 0.5);
        assert_eq!(box_rise(&[0.1, 0.1, 0.0]), 0.1);
        assert!((box_rise(&[0.5, 0.8, 0.2]) - 0.7).abs() < 1e-15);
        assert!((box_rise(&[0.5, 0.5, 0.2]) - 0.6).abs() < 1e-15);
        assert!((box_rise(&[0.1, 0.1, 1.0]) - 0.2).abs() < 1e-15);
        let bump = AnyRoad::Bump(BumpRoad::new(0.05, 0.25, 0.0, 1.0).unwrap());
        let seen = SeenRoad::new(&bump, 0.2).unwrap();
        // ramps 0.25, top 0: widths (0.25, 0.25, 0.2), S = 0.7, rise 0.35, wavelength 0.7 m:
        // at 10 m/s, dt <= 0.7 / 80.
        assert!((seen.shortest_wavelength().unwrap().wavelength - 0.7).abs() < 1e-15);
        assert!(super::super::check_resolved(&seen, 10.0, 0.7 / 80.0).is_ok());
        let e = super::super::check_resolved(&seen, 10.0, 0.7 / 79.0).unwrap_err();
        assert_eq!(invalid_name(&e), "dt");
        assert!(e.to_string().contains("footprint"), "{e}");
        // A sine keeps its wavelength; a flat road has none.
        let sine = AnyRoad::Sine(SineRoad::new(0.01, 2.0, 0.0).unwrap());
        let s = SeenRoad::new(&sine, 0.3)
            .unwrap()
            .shortest_wavelength()
            .unwrap();
        assert_eq!(s.wavelength, 2.0);
        assert!(SeenRoad::new(&AnyRoad::Flat, 0.3)
            .unwrap()
            .shortest_wavelength()
            .is_none());
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            let e = SeenRoad::new(&sine, bad).unwrap_err();
            assert_eq!(invalid_name(&e), "tyre_footprint");
        }
    }
}
