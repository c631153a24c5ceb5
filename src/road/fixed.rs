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
        (self.amplitude > 0.0).then_some(ShortestWavelength {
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

    #[inline]
    fn profile(&self, x: f64) -> (f64, f64) {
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
