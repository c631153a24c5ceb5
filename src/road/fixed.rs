//! Fixed roads given by closed forms: [`FlatRoad`], [`SineRoad`] and the trapezoidal
//! [`BumpRoad`] of the paper. Heights in m, slopes in m/m, distances in m; each constructor
//! validates its parameters (errors name them), and each road reports the shortest wavelength
//! it carries for [`super::check_resolved`].

use super::{Feature, Road, ShortestWavelength, TrackSample};
use crate::error::{check_finite, check_non_negative, check_positive, Error, Result};
use std::f64::consts::PI;

/// A perfectly flat road.
#[derive(Debug, Clone, Copy, Default)]
pub struct FlatRoad;

impl Road for FlatRoad {
    fn sample(&self, _x: f64) -> TrackSample {
        TrackSample::default()
    }
}

/// Sinusoidal two-track road: `left = A sin(2 pi x / lambda)`,
/// `right = A sin(2 pi x / lambda - phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineRoad {
    /// Amplitude A, m.
    pub amplitude: f64,
    /// Wavelength lambda, m.
    pub wavelength: f64,
    /// Phase lag of the right track, degrees (0 symmetric, 180 anti-symmetric).
    pub phase_deg: f64,
}

impl SineRoad {
    pub fn new(amplitude: f64, wavelength: f64, phase_deg: f64) -> Result<Self> {
        check_non_negative("amplitude", amplitude)?;
        check_positive("wavelength", wavelength)?;
        check_finite("phase_deg", phase_deg)?;
        Ok(SineRoad {
            amplitude,
            wavelength,
            phase_deg,
        })
    }
}

impl Road for SineRoad {
    #[inline]
    fn sample(&self, x: f64) -> TrackSample {
        let k = 2.0 * PI / self.wavelength;
        let arg = k * x;
        let argr = arg - self.phase_deg.to_radians();
        let (sl, cl) = arg.sin_cos();
        let (sr, cr) = argr.sin_cos();
        TrackSample {
            left: self.amplitude * sl,
            right: self.amplitude * sr,
            left_slope: self.amplitude * k * cl,
            right_slope: self.amplitude * k * cr,
        }
    }

    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        // A sine under a tyre footprint may have a negative amplitude (sinc < 0).
        (self.amplitude != 0.0).then_some(ShortestWavelength {
            wavelength: self.wavelength,
            feature: Feature::Wavelength,
        })
    }
}

/// Isolated trapezoidal bump on both tracks (paper Fig. 4): rises linearly over `ramp` from
/// `start`, stays at `height` for `top`, falls over `ramp`. Zero elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BumpRoad {
    /// Bump height, m (negative for a pothole).
    pub height: f64,
    /// Length of each ramp, m.
    pub ramp: f64,
    /// Length of the flat top, m.
    pub top: f64,
    /// Distance of the bump's foot from the front axle's start, m.
    pub start: f64,
    /// Which tracks carry the bump: (left, right).
    pub tracks: (bool, bool),
}

impl BumpRoad {
    pub fn new(height: f64, ramp: f64, top: f64, start: f64) -> Result<Self> {
        check_finite("height", height)?;
        if !(ramp.is_finite() && ramp > 0.0) {
            return Err(Error::invalid(
                "ramp",
                ramp,
                "a finite length > 0 m (a zero-length ramp is a step, which no fixed step \
                 resolves: give a ramp of at least 4 speed dt)",
            ));
        }
        check_non_negative("top", top)?;
        check_finite("start", start)?;
        Ok(BumpRoad {
            height,
            ramp,
            top,
            start,
            tracks: (true, true),
        })
    }

    /// The same bump on one track only (`left = true` for the left track).
    pub fn on_track(mut self, left: bool, right: bool) -> Self {
        self.tracks = (left, right);
        self
    }

    /// `int_{-inf}^{x}` of the bump's height on a track that carries it, m^2 (exact: the
    /// integral of the trapezoid, piecewise quadratic), for the average a tyre footprint takes.
    pub(crate) fn integral(&self, x: f64) -> f64 {
        let u = x - self.start;
        let (r, t, h) = (self.ramp, self.top, self.height);
        if u.is_nan() {
            f64::NAN
        } else if u <= 0.0 {
            0.0
        } else if u < r {
            h * u * u / (2.0 * r)
        } else if u <= r + t {
            h * (0.5 * r + (u - r))
        } else if u < 2.0 * r + t {
            let d = 2.0 * r + t - u;
            h * (r + t - d * d / (2.0 * r))
        } else {
            h * (r + t)
        }
    }

    /// Height and slope on a track that carries the bump.
    #[inline]
    pub(crate) fn profile(&self, x: f64) -> (f64, f64) {
        let u = x - self.start;
        let r = self.ramp;
        if u <= 0.0 || u >= 2.0 * r + self.top {
            (0.0, 0.0)
        } else if u < r {
            (self.height * u / r, self.height / r)
        } else if u <= r + self.top {
            (self.height, 0.0)
        } else {
            let d = 2.0 * r + self.top - u;
            (self.height * d / r, -self.height / r)
        }
    }
}

impl Road for BumpRoad {
    #[inline]
    fn sample(&self, x: f64) -> TrackSample {
        let (h, s) = self.profile(x);
        let (l, r) = self.tracks;
        TrackSample {
            left: if l { h } else { 0.0 },
            right: if r { h } else { 0.0 },
            left_slope: if l { s } else { 0.0 },
            right_slope: if r { s } else { 0.0 },
        }
    }

    /// A ramp is half a period of its shortest component, so the wavelength is `2 ramp`. The
    /// flat top sets none: however short, it only joins two ramps.
    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        (self.height != 0.0 && (self.tracks.0 || self.tracks.1)).then_some(ShortestWavelength {
            wavelength: 2.0 * self.ramp,
            feature: Feature::Ramp,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_heights_are_the_formula_and_slopes_its_derivative() {
        // Heights against MODEL.md's formula written here; slopes against a central
        // difference of the heights (O(h^2) = 1e-10 relative for h = 1e-5 m).
        let (amp, lambda, phase) = (0.03, 7.5, 90.0);
        let road = SineRoad::new(amp, lambda, phase).unwrap();
        for &x in &[-12.3, -0.4, 0.0, 1.0, 3.75, 18.1] {
            let s = road.sample(x);
            let left = amp * (2.0 * PI * x / lambda).sin();
            let right = amp * (2.0 * PI * x / lambda - PI / 2.0).sin();
            assert!((s.left - left).abs() < 1e-15 && (s.right - right).abs() < 1e-15);
            let h = 1e-5;
            let (a, b) = (road.sample(x + h), road.sample(x - h));
            let scale = amp * 2.0 * PI / lambda;
            assert!(((a.left - b.left) / (2.0 * h) - s.left_slope).abs() < 1e-8 * scale);
            assert!(((a.right - b.right) / (2.0 * h) - s.right_slope).abs() < 1e-8 * scale);
        }
        assert_eq!(
            road.shortest_wavelength(),
            Some(ShortestWavelength {
                wavelength: 7.5,
                feature: Feature::Wavelength
            })
        );
    }

    #[test]
    fn bump_is_the_papers_trapezoid() {
        // Hand values for height 0.1 m, ramps 0.4 m, top 0.2 m, foot at 2 m: up over
        // [2, 2.4], flat over [2.4, 2.6], down over [2.6, 3.0], zero elsewhere.
        let b = BumpRoad::new(0.1, 0.4, 0.2, 2.0).unwrap();
        let cases = [
            (1.0, 0.0, 0.0),
            (2.0, 0.0, 0.0),
            (2.1, 0.025, 0.25),
            (2.5, 0.1, 0.0),
            (2.9, 0.025, -0.25),
            (3.0, 0.0, 0.0),
            (-5.0, 0.0, 0.0),
        ];
        for (x, h, slope) in cases {
            let s = b.sample(x);
            assert!(
                (s.left - h).abs() < 1e-15 && (s.right - h).abs() < 1e-15,
                "x={x}"
            );
            assert!(
                (s.left_slope - slope).abs() < 1e-12,
                "x={x}: {}",
                s.left_slope
            );
        }
        let right_only = b.on_track(false, true).sample(2.5);
        assert_eq!((right_only.left, right_only.right), (0.0, 0.1));
        assert_eq!(b.shortest_wavelength().unwrap().wavelength, 0.8);
        assert_eq!(b.on_track(false, false).shortest_wavelength(), None);
    }

    #[test]
    fn bad_fixed_roads_name_the_parameter() {
        let name = |e: Error| match e {
            Error::InvalidParameter { name, .. } => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            name(SineRoad::new(-0.1, 1.0, 0.0).unwrap_err()),
            "amplitude"
        );
        assert_eq!(
            name(SineRoad::new(0.1, 0.0, 0.0).unwrap_err()),
            "wavelength"
        );
        assert_eq!(
            name(SineRoad::new(0.1, 1.0, f64::NAN).unwrap_err()),
            "phase_deg"
        );
        assert_eq!(
            name(BumpRoad::new(f64::NAN, 1.0, 0.0, 0.0).unwrap_err()),
            "height"
        );
        let step = BumpRoad::new(0.1, 0.0, 0.0, 0.0).unwrap_err();
        assert!(step.to_string().contains("step"), "{step}");
        assert_eq!(name(step), "ramp");
        assert_eq!(name(BumpRoad::new(0.1, 1.0, -1.0, 0.0).unwrap_err()), "top");
        assert_eq!(
            name(BumpRoad::new(0.1, 1.0, 0.0, f64::INFINITY).unwrap_err()),
            "start"
        );
        assert_eq!(FlatRoad.sample(3.0), TrackSample::default());
    }
}
