//! The synthesised two-track grid a car drives over: heights on `x_i = x0 + i dx` (m), read as
//! their linear interpolant (slopes in m/m), zero outside the grid.

use crate::road::{Road, TrackSample};

/// Heights of the two tracks on the grid `x_i = x0 + i dx`, m.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TwoTrackProfile {
    /// Position of the first sample, m.
    pub x0: f64,
    /// Sample spacing, m.
    pub dx: f64,
    /// Left-track heights, m.
    pub left: Vec<f64>,
    /// Right-track heights, m.
    pub right: Vec<f64>,
}

impl TwoTrackProfile {
    /// Number of samples per track.
    pub fn len(&self) -> usize {
        self.left.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.left.is_empty()
    }

    /// `(left, right)` height at `x`, linearly interpolated; `(0, 0)` outside
    /// `[x0, x0 + (len - 1) dx]` (and for NaN).
    pub fn height(&self, x: f64) -> (f64, f64) {
        let n = self.left.len().min(self.right.len());
        if n == 0 || self.dx.is_nan() || self.dx <= 0.0 {
            return (0.0, 0.0);
        }
        let t = (x - self.x0) / self.dx;
        let last = (n - 1) as f64;
        if t.is_nan() || t < 0.0 || t > last {
            return (0.0, 0.0);
        }
        let i = (t.floor() as usize).min(n - 1);
        if i == n - 1 {
            return (self.left[i], self.right[i]);
        }
        let f = t - i as f64;
        (
            self.left[i] + f * (self.left[i + 1] - self.left[i]),
            self.right[i] + f * (self.right[i + 1] - self.right[i]),
        )
    }
}

/// The segment of the grid `x_i = x0 + i dx` (`n` points) that holds `x`: its first index `i`
/// and the weight `w` of point `i + 1` (the last point belongs to the last segment); `None`
/// outside the grid, for a NaN `x`, and for fewer than two points. One rule for every reader
/// of a grid (this profile and [`crate::road::LaneGrid`]), so they interpolate alike.
#[inline(always)]
pub(crate) fn segment(x0: f64, dx: f64, n: usize, x: f64) -> Option<(usize, f64)> {
    let u = (x - x0) / dx;
    // `u.is_nan()` catches a NaN x, which every comparison would let through.
    if u.is_nan() || u < 0.0 || n < 2 || u > (n - 1) as f64 {
        return None;
    }
    let i = (u as usize).min(n - 2);
    Some((i, u - i as f64))
}

impl Road for TwoTrackProfile {
    /// Linear interpolation of the grid with the segment's slope; zero outside the grid.
    #[inline(always)]
    fn sample(&self, x: f64) -> TrackSample {
        let Some((i, w)) = segment(self.x0, self.dx, self.left.len(), x) else {
            return TrackSample::default();
        };
        let inv = 1.0 / self.dx;
        let (l0, l1) = (self.left[i], self.left[i + 1]);
        let (r0, r1) = (self.right[i], self.right[i + 1]);
        TrackSample {
            left: l0 + w * (l1 - l0),
            right: r0 + w * (r1 - r0),
            left_slope: (l1 - l0) * inv,
            right_slope: (r1 - r0) * inv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_interpolates() {
        let p = TwoTrackProfile {
            x0: 10.0,
            dx: 0.5,
            left: vec![0.0, 1.0, 3.0],
            right: vec![2.0, 2.0, -2.0],
        };
        assert_eq!(p.height(10.0), (0.0, 2.0));
        assert_eq!(p.height(10.25), (0.5, 2.0));
        assert_eq!(p.height(10.75), (2.0, 0.0));
        assert_eq!(p.height(11.0), (3.0, -2.0));
        assert_eq!(p.height(9.99), (0.0, 0.0));
        assert_eq!(p.height(11.01), (0.0, 0.0));
        assert_eq!(p.height(f64::NAN), (0.0, 0.0));
    }

    #[test]
    fn road_sample_is_the_interpolant_with_segment_slopes() {
        // Hand values: the same grid read through the Road trait, with each segment's slope
        // (m/m); zero outside the grid, and for a grid of fewer than two points.
        let p = TwoTrackProfile {
            x0: 10.0,
            dx: 0.5,
            left: vec![0.0, 1.0, 3.0],
            right: vec![2.0, 2.0, -2.0],
        };
        let s = p.sample(10.25);
        assert_eq!(
            (s.left, s.right, s.left_slope, s.right_slope),
            (0.5, 2.0, 2.0, 0.0)
        );
        let s = p.sample(10.75);
        assert_eq!(
            (s.left, s.right, s.left_slope, s.right_slope),
            (2.0, 0.0, 4.0, -8.0)
        );
        // The last point belongs to the last segment.
        let s = p.sample(11.0);
        assert_eq!((s.left, s.left_slope), (3.0, 4.0));
        for x in [9.99, 11.01, f64::NAN] {
            assert_eq!(p.sample(x), TrackSample::default());
        }
        let one = TwoTrackProfile {
            x0: 0.0,
            dx: 1.0,
            left: vec![1.0],
            right: vec![1.0],
        };
        assert_eq!(one.sample(0.0), TrackSample::default());
    }
}
