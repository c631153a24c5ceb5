//! A measured two-track profile ([`ProfileRoad`]): heights (m) at strictly increasing
//! distances (m), linearly interpolated, holding its end values before its first and past its
//! last point; and its smoothing resample, which makes a profile finer than a run's step
//! resolves drivable.
//!
//! Holding the ends (rather than dropping to zero) is what keeps a measured road from growing a
//! step it does not have: a profile of surveyed elevations, or one whose first height is not
//! zero, would otherwise put the rear axle (at x = -L when the run starts) on a road of height
//! 0 and the front one on the profile. Python's `ProfileRoad(datum=...)` references the heights
//! before they get here; what is driven beyond the data is flat at the end heights.

use super::{Feature, Road, ShortestWavelength, TrackSample};
use crate::error::{check_finite, check_positive, Error, Result};

/// A measured two-track profile: heights at strictly increasing distances, linearly
/// interpolated, `(left[0], right[0])` before `x[0]` and `(left[n-1], right[n-1])` past
/// `x[n-1]` (slope 0 there).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileRoad {
    x: Vec<f64>,
    left: Vec<f64>,
    right: Vec<f64>,
    /// Set when `x` is a uniform grid, so lookup is O(1) instead of a bisection.
    uniform: Option<(f64, f64)>,
    /// Smallest sample spacing, m, and whether either track has a non-zero height.
    dx_min: f64,
    any_height: bool,
}

impl ProfileRoad {
    pub fn new(x: Vec<f64>, left: Vec<f64>, right: Vec<f64>) -> Result<Self> {
        if x.len() < 2 {
            return Err(Error::Shape {
                name: "x".into(),
                detail: format!("needs at least 2 points, got {}", x.len()),
            });
        }
        for (name, v) in [("left", &left), ("right", &right)] {
            if v.len() != x.len() {
                return Err(Error::Shape {
                    name: name.into(),
                    detail: format!("has {} points but x has {}", v.len(), x.len()),
                });
            }
        }
        for (name, v) in [("x", &x), ("left", &left), ("right", &right)] {
            if let Some(i) = v.iter().position(|h| !h.is_finite()) {
                return Err(Error::invalid(
                    format!("{name}[{i}]"),
                    v[i],
                    "finite values",
                ));
            }
        }
        if let Some(i) = x.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                format!("x[{}]", i + 1),
                x[i + 1],
                format!("strictly increasing distances (x[{i}] = {})", x[i]),
            ));
        }
        let n = x.len();
        let dx = (x[n - 1] - x[0]) / (n - 1) as f64;
        let uniform = x
            .iter()
            .enumerate()
            .all(|(i, &xi)| (xi - (x[0] + i as f64 * dx)).abs() <= 1e-9 * dx.max(1.0))
            .then_some((x[0], dx));
        let dx_min = x
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let any_height = left.iter().chain(&right).any(|&h| h != 0.0);
        Ok(ProfileRoad {
            x,
            left,
            right,
            uniform,
            dx_min,
            any_height,
        })
    }

    /// Sample distances, m.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Left and right track heights, m.
    pub fn tracks(&self) -> (&[f64], &[f64]) {
        (&self.left, &self.right)
    }

    /// The profile smoothed by a moving average of length `dx` (m) and resampled on the
    /// uniform grid `x[0] + k dx` up to the first point at or past `x[n-1]`: the new height at
    /// each grid point is the exact mean of this profile (its linear interpolant, holding its
    /// end values outside the extent) over the window of length `dx` centred there. The average's response is
    /// `sinc(n dx)` (n in cycle/m): 0.64 at the new grid's Nyquist wavenumber `1/(2 dx)`, 0 at
    /// `1/dx`, 0.9 at `1/(4 dx)`. This is how a profile finer than a run's step resolves is
    /// made drivable: `dx >= MIN_STEPS_PER_PERIOD speed dt / 2`.
    pub fn resample(&self, dx: f64) -> Result<ProfileRoad> {
        check_positive("dx", dx)?;
        let (x0, x1) = (self.x[0], self.x[self.x.len() - 1]);
        let m = ((x1 - x0) / dx * (1.0 - 1e-12)).ceil().max(1.0);
        if m > 1e8 {
            return Err(Error::invalid(
                "dx",
                dx,
                format!(
                    "a spacing giving at most 1e8 points over the {} m profile",
                    x1 - x0
                ),
            ));
        }
        let m = m as usize;
        let mean = |v: &[f64]| -> Vec<f64> {
            let cum = self.cumulative(v);
            (0..=m)
                .map(|k| {
                    let c = x0 + k as f64 * dx;
                    (self.integral_to(v, &cum, c + 0.5 * dx)
                        - self.integral_to(v, &cum, c - 0.5 * dx))
                        / dx
                })
                .collect()
        };
        ProfileRoad::uniform(x0, dx, mean(&self.left), mean(&self.right))
    }

    /// Both tracks' [`Self::cumulative`] sums.
    pub(crate) fn cumulative_tracks(&self) -> [Vec<f64>; 2] {
        [self.cumulative(&self.left), self.cumulative(&self.right)]
    }

    /// At `x`: the integrals `int_{x[0]}^{x}` (negative before `x[0]`) of both tracks'
    /// interpolants held at their end heights past the data, as [`Road::sample`] holds them
    /// (m^2, from their [`Self::cumulative_tracks`] `cum`), and their heights (m), from one
    /// segment lookup.
    #[inline]
    pub(crate) fn integral_and_height(&self, cum: &[Vec<f64>; 2], x: f64) -> [[f64; 2]; 2] {
        let n = self.x.len();
        let Some(i) = self.segment(x) else {
            let tracks = [&self.left, &self.right];
            let (end, base) = if x < self.x[0] {
                (0, [0.0, 0.0])
            } else if x > self.x[n - 1] {
                (n - 1, [cum[0][n - 1], cum[1][n - 1]])
            } else {
                return [[f64::NAN; 2]; 2];
            };
            let run = x - self.x[end];
            let h = [tracks[0][end], tracks[1][end]];
            return [[base[0] + run * h[0], base[1] + run * h[1]], h];
        };
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        let (u, h) = (x - x0, x1 - x0);
        let w = u / h;
        let mut out = [[0.0; 2]; 2];
        for (k, v) in [&self.left, &self.right].into_iter().enumerate() {
            let dv = v[i + 1] - v[i];
            out[0][k] = cum[k][i] + u * v[i] + u * u / (2.0 * h) * dv;
            out[1][k] = v[i] + w * dv;
        }
        out
    }

    /// Smallest sample spacing, m.
    pub(crate) fn min_spacing(&self) -> f64 {
        self.dx_min
    }

    /// `int_{x[0]}^{x[i]}` of the interpolant of `v`, for every i (exact: trapezoids).
    fn cumulative(&self, v: &[f64]) -> Vec<f64> {
        let mut cum = Vec::with_capacity(v.len());
        let mut acc = 0.0;
        cum.push(0.0);
        for i in 1..v.len() {
            acc += 0.5 * (v[i] + v[i - 1]) * (self.x[i] - self.x[i - 1]);
            cum.push(acc);
        }
        cum
    }

    /// `int_{x[0]}^{x}` (negative for `x < x[0]`) of the interpolant of `v` extended by its end
    /// values, given its [`cumulative`] sums.
    fn integral_to(&self, v: &[f64], cum: &[f64], x: f64) -> f64 {
        let n = self.x.len();
        if x <= self.x[0] {
            return (x - self.x[0]) * v[0];
        }
        if x >= self.x[n - 1] {
            return cum[n - 1] + (x - self.x[n - 1]) * v[n - 1];
        }
        let i = self.segment(x).unwrap_or(n - 2);
        let (xa, h) = (self.x[i], self.x[i + 1] - self.x[i]);
        let u = x - xa;
        cum[i] + u * v[i] + u * u / (2.0 * h) * (v[i + 1] - v[i])
    }

    /// A profile on the uniform grid `x_i = x0 + i dx`.
    pub fn uniform(x0: f64, dx: f64, left: Vec<f64>, right: Vec<f64>) -> Result<Self> {
        check_finite("x0", x0)?;
        check_positive("dx", dx)?;
        let x = (0..left.len()).map(|i| x0 + i as f64 * dx).collect();
        Self::new(x, left, right)
    }

    /// Index of the segment `[x_i, x_{i+1}]` that holds `x`, or None outside the profile (and
    /// for NaN).
    #[inline]
    fn segment(&self, x: f64) -> Option<usize> {
        let n = self.x.len();
        if !(x >= self.x[0] && x <= self.x[n - 1]) {
            return None;
        }
        let i = match self.uniform {
            Some((x0, dx)) => ((x - x0) / dx) as usize,
            None => self.x.partition_point(|&xi| xi <= x).saturating_sub(1),
        };
        Some(i.min(n - 2))
    }
}

impl Road for ProfileRoad {
    #[inline]
    fn sample(&self, x: f64) -> TrackSample {
        let Some(i) = self.segment(x) else {
            let n = self.x.len();
            let end = if x < self.x[0] {
                0
            } else if x > self.x[n - 1] {
                n - 1
            } else {
                return TrackSample::default(); // NaN
            };
            return TrackSample {
                left: self.left[end],
                right: self.right[end],
                left_slope: 0.0,
                right_slope: 0.0,
            };
        };
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        let w = (x - x0) / (x1 - x0);
        let inv = 1.0 / (x1 - x0);
        let lerp = |v: &[f64]| (v[i] + w * (v[i + 1] - v[i]), (v[i + 1] - v[i]) * inv);
        let (left, left_slope) = lerp(&self.left);
        let (right, right_slope) = lerp(&self.right);
        TrackSample {
            left,
            right,
            left_slope,
            right_slope,
        }
    }

    /// The Nyquist wavelength of the linear interpolant at the smallest sample spacing.
    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        self.any_height.then_some(ShortestWavelength {
            wavelength: 2.0 * self.dx_min,
            feature: Feature::Spacing,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolant_and_slopes_are_the_segments() {
        // Hand values on a non-uniform grid (bisection lookup) and on a uniform one (O(1)
        // lookup): linear between samples, the segment's slope, the end values (slope 0)
        // outside the extent.
        let p = ProfileRoad::new(
            vec![0.0, 1.0, 1.5, 4.0],
            vec![0.0, 0.02, -0.01, 0.04],
            vec![0.01, 0.01, 0.01, 0.01],
        )
        .unwrap();
        let s = p.sample(1.25);
        assert!((s.left - 0.005).abs() < 1e-15, "{}", s.left);
        assert!((s.left_slope - (-0.06)).abs() < 1e-15);
        assert_eq!((s.right, s.right_slope), (0.01, 0.0));
        let s = p.sample(4.0);
        assert!((s.left - 0.04).abs() < 1e-15 && (s.left_slope - 0.02).abs() < 1e-15);
        let held = |left, right| TrackSample {
            left,
            right,
            left_slope: 0.0,
            right_slope: 0.0,
        };
        assert_eq!(p.sample(-0.1), held(0.0, 0.01));
        assert_eq!(p.sample(-1e9), held(0.0, 0.01));
        assert_eq!(p.sample(4.01), held(0.04, 0.01));
        assert_eq!(p.sample(1e9), held(0.04, 0.01));
        assert_eq!(p.sample(f64::NAN), TrackSample::default());
        let u = ProfileRoad::uniform(-1.0, 0.5, vec![0.0, 1.0, 3.0], vec![0.0; 3]).unwrap();
        assert_eq!(u.x(), &[-1.0, -0.5, 0.0]);
        let s = u.sample(-0.25);
        assert!((s.left - 2.0).abs() < 1e-15 && (s.left_slope - 4.0).abs() < 1e-15);
        assert_eq!(u.sample(-3.0), held(0.0, 0.0));
        assert_eq!(u.sample(0.5), held(3.0, 0.0));
        assert_eq!(p.shortest_wavelength().unwrap().wavelength, 1.0);
    }

    #[test]
    fn resample_is_the_moving_average() {
        // A linear profile's mean over any window inside it is its value at the centre
        // (exact), and the profile holds its end values outside, so a window over an end
        // averages in the held height: at the last point x1 the window [x1 - dx/2, x1 + dx/2]
        // holds half the line and half the constant 0.01 x1.
        let x: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
        let left: Vec<f64> = x.iter().map(|&x| 0.01 * x).collect();
        let p = ProfileRoad::new(x, left, vec![0.0; 101]).unwrap();
        let r = p.resample(0.5).unwrap();
        assert_eq!(r.x().len(), 21);
        let (l, _) = r.tracks();
        for (k, &v) in l.iter().enumerate().skip(1).take(19) {
            let c = k as f64 * 0.5;
            assert!((v - 0.01 * c).abs() < 1e-15, "k={k}: {v}");
        }
        // Last window [9.75, 10.25]: integral of 0.01 x over [9.75, 10] plus 0.25 * 0.1 (the
        // held end), divided by 0.5; the first window [-0.25, 0.25] holds 0 then rises.
        let last = (0.01 * (10.0f64.powi(2) - 9.75f64.powi(2)) / 2.0 + 0.25 * 0.1) / 0.5;
        assert!((l[20] - last).abs() < 1e-15, "{} vs {last}", l[20]);
        let first = 0.01 * 0.25f64.powi(2) / 2.0 / 0.5;
        assert!((l[0] - first).abs() < 1e-17, "{} vs {first}", l[0]);
        // A sine of wavenumber n is attenuated by sinc(n dx) (the documented response),
        // measured at a crest away from the ends.
        let n = 0.4;
        let x: Vec<f64> = (0..=4000).map(|i| i as f64 * 0.01).collect();
        let s: Vec<f64> = x
            .iter()
            .map(|&x| (2.0 * std::f64::consts::PI * n * x).cos())
            .collect();
        let p = ProfileRoad::new(x, s, vec![0.0; 4001]).unwrap();
        let dx = 0.5;
        let r = p.resample(dx).unwrap();
        let crest = r.tracks().0[40]; // x = 20 m, a crest of cos(2 pi 0.4 x)
        let sinc = (std::f64::consts::PI * n * dx).sin() / (std::f64::consts::PI * n * dx);
        // The piecewise-linear input is itself the sine to within (pi n 0.01)^2 / 2 ~ 8e-5.
        assert!((crest - sinc).abs() < 1e-4, "{crest} vs {sinc}");
    }

    #[test]
    fn bad_profiles_name_the_parameter() {
        let shape = |r: Result<ProfileRoad>| match r {
            Err(Error::Shape { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        let invalid = |r: Result<ProfileRoad>| match r {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            shape(ProfileRoad::new(vec![0.0], vec![0.0], vec![0.0])),
            "x"
        );
        assert_eq!(
            shape(ProfileRoad::new(vec![0.0, 1.0], vec![0.0], vec![0.0; 2])),
            "left"
        );
        assert_eq!(
            shape(ProfileRoad::new(vec![0.0, 1.0], vec![0.0; 2], vec![0.0])),
            "right"
        );
        let nan = ProfileRoad::new(vec![0.0, 1.0], vec![0.0, f64::NAN], vec![0.0; 2]);
        assert_eq!(invalid(nan), "left[1]");
        let back = ProfileRoad::new(vec![0.0, 1.0, 1.0], vec![0.0; 3], vec![0.0; 3]);
        assert_eq!(invalid(back), "x[2]");
        let p = ProfileRoad::uniform(0.0, 1.0, vec![0.0; 3], vec![0.0; 3]).unwrap();
        assert_eq!(invalid(p.resample(0.0)), "dx");
        assert_eq!(invalid(p.resample(1e-9)), "dx");
        assert_eq!(
            invalid(ProfileRoad::uniform(0.0, -1.0, vec![0.0; 2], vec![0.0; 2])),
            "dx"
        );
    }
}
