//! What one lane of an ensemble drives: the grid generated for its random road, or the batch's
//! fixed road (`LaneRoad`); and the rule the random road's band puts on speed and step
//! ([`check_band_resolved`]), the random-road counterpart of [`super::check_resolved`].
//!
//! [`LaneGrid`] is a lane group's grids stored lane-minor: when every lane drives its own grid
//! on the same points (x0, dx, length) at the same speed and wheelbase, as in any batch of one
//! car at one speed, all lanes read the same grid index at every stage, so the road is one
//! index computation and four vector loads per axle instead of one scalar interpolation per
//! lane and corner. The arithmetic per lane is [`TwoTrackProfile`]'s, operation for operation,
//! so the inputs are the same bits either way.

use super::iso8608::profile::segment;
use super::iso8608::{RandomRoad, TwoTrackProfile};
use super::{Road, SeenRoad, TrackSample};
use crate::error::{Error, Result};
use crate::simd::Real;

/// Roads the batch hands a lane: a generated grid or the fixed road.
pub(crate) enum LaneRoad<'a> {
    Grid(&'a TwoTrackProfile),
    /// The fixed road as the lane's tyres see it (averaged over their footprint).
    Fixed(&'a SeenRoad<'a>),
}

impl Road for LaneRoad<'_> {
    #[inline(always)]
    fn sample(&self, x: f64) -> TrackSample {
        match self {
            LaneRoad::Grid(g) => g.sample(x),
            LaneRoad::Fixed(r) => r.sample(x),
        }
    }
}

/// The grids of one lane group, interleaved: sample `i` of lane `l` is `left[i L + l]` and
/// `right[i L + l]` for `L` lanes, so the lanes of one sample are contiguous.
#[derive(Debug, Default)]
pub struct LaneGrid {
    x0: f64,
    dx: f64,
    n: usize,
    lanes: usize,
    left: Vec<f64>,
    right: Vec<f64>,
}

impl LaneGrid {
    /// Interleaves `grids` (one per lane). False, leaving the grid unusable, when they do not
    /// share their points: the lanes must then be read one by one.
    pub fn fill(&mut self, grids: &[&TwoTrackProfile]) -> bool {
        self.lanes = 0;
        let Some(first) = grids.first() else {
            return false;
        };
        let n = first.len();
        let same = |g: &&TwoTrackProfile| {
            g.x0.to_bits() == first.x0.to_bits()
                && g.dx.to_bits() == first.dx.to_bits()
                && g.left.len() == n
                && g.right.len() == n
        };
        if !grids.iter().all(same) {
            return false;
        }
        let lanes = grids.len();
        self.left.resize(n * lanes, 0.0);
        self.right.resize(n * lanes, 0.0);
        for (l, g) in grids.iter().enumerate() {
            for (i, (zl, zr)) in g.left.iter().zip(&g.right).enumerate() {
                (self.left[i * lanes + l], self.right[i * lanes + l]) = (*zl, *zr);
            }
        }
        (self.x0, self.dx, self.n, self.lanes) = (first.x0, first.dx, n, lanes);
        true
    }

    /// Values the buffers can hold without reallocating.
    pub fn capacity(&self) -> usize {
        self.left.capacity() + self.right.capacity()
    }

    /// Lane `T`'s view of every grid at `x` (m): `[left, right, left slope, right slope]`,
    /// each lane exactly [`TwoTrackProfile::sample`] of its own grid (zero outside the grid).
    #[inline(always)]
    pub fn sample<T: Real>(&self, x: f64) -> [T; 4] {
        assert_eq!(
            self.lanes,
            T::LANES,
            "a lane grid read with its own lane width"
        );
        let Some((i, w)) = segment(self.x0, self.dx, self.n, x) else {
            return [T::splat(0.0); 4];
        };
        let w = T::splat(w);
        let inv = T::splat(1.0 / self.dx);
        let at = |v: &[f64], i: usize| T::from_slice(&v[i * T::LANES..(i + 1) * T::LANES]);
        let (l0, l1) = (at(&self.left, i), at(&self.left, i + 1));
        let (r0, r1) = (at(&self.right, i), at(&self.right, i + 1));
        [
            l0 + w * (l1 - l0),
            r0 + w * (r1 - r0),
            (l1 - l0) * inv,
            (r1 - r0) * inv,
        ]
    }
}

/// Refuses a `speed` (m/s) at which one step `dt` (s) travels more than one Nyquist interval
/// of the road's `n_max`, `speed <= 1 / (n_max dt)`: such a step cannot carry the road's band.
/// The error names `speed` and gives the limit and the remedies.
pub fn check_band_resolved(road: &RandomRoad, speed: f64, dt: f64) -> Result<()> {
    let spec = &road.spec;
    let v_max = 1.0 / (spec.n_max * dt);
    if speed > v_max {
        return Err(Error::invalid(
            "speed",
            speed,
            format!(
                "<= 1/(n_max dt) = {v_max:.6} m/s on this random road (n_max = {} \
                 cycle/m, dt = {} s): lower the speed, dt or the road's n_max",
                spec.n_max, dt
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::iso8608::{Coherence, Iso8608, RoadClass};
    use crate::road::{AnyRoad, SineRoad};

    #[test]
    fn band_rule_is_one_nyquist_interval_per_step() {
        // Hand value: n_max = 2.83 cycle/m, dt = 1e-3 s -> v_max = 1 / 2.83e-3 = 353.36 m/s.
        let spec = Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap();
        let road = RandomRoad::new(spec, 1000.0).unwrap();
        assert!(check_band_resolved(&road, 353.0, 1e-3).is_ok());
        match check_band_resolved(&road, 354.0, 1e-3) {
            Err(Error::InvalidParameter { name, allowed, .. }) => {
                assert_eq!(name, "speed");
                assert!(allowed.contains("353.356"), "{allowed}");
            }
            other => panic!("{other:?}"),
        }
    }

    fn grid(x0: f64, dx: f64, n: usize, seed: u64) -> TwoTrackProfile {
        // A small xorshift: heights that differ per lane and sample.
        let mut s = seed | 1;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        TwoTrackProfile {
            x0,
            dx,
            left: (0..n).map(|_| 0.01 * next()).collect(),
            right: (0..n).map(|_| 0.01 * next()).collect(),
        }
    }

    #[test]
    fn the_interleaved_grid_reads_each_lane_as_its_own_profile() {
        // Against TwoTrackProfile::sample of each lane's own grid, bit for bit, inside the grid,
        // on its ends and grid points, outside it and at NaN.
        use crate::simd::f64x4;
        let grids: Vec<TwoTrackProfile> = (0..4).map(|l| grid(-3.1, 0.04, 300, 7 + l)).collect();
        let refs: Vec<&TwoTrackProfile> = grids.iter().collect();
        let mut lg = LaneGrid::default();
        assert!(lg.fill(&refs));
        let end = -3.1 + 299.0 * 0.04;
        let mut xs: Vec<f64> = (0..2000).map(|i| -3.3 + i as f64 * 0.00637).collect();
        xs.extend([
            -3.1,
            end,
            end + 1e-12,
            -3.1 - 1e-12,
            0.0,
            f64::NAN,
            f64::INFINITY,
        ]);
        xs.extend((0..300).map(|i| -3.1 + i as f64 * 0.04));
        for x in xs {
            let v = lg.sample::<f64x4>(x);
            for (l, g) in grids.iter().enumerate() {
                let s = g.sample(x);
                let want = [s.left, s.right, s.left_slope, s.right_slope];
                for q in 0..4 {
                    assert_eq!(
                        v[q].lane(l).to_bits(),
                        want[q].to_bits(),
                        "x {x} lane {l} q {q}"
                    );
                }
            }
        }
    }

    #[test]
    fn grids_on_different_points_are_not_interleaved() {
        let a = grid(0.0, 0.04, 100, 3);
        for b in [
            grid(0.01, 0.04, 100, 5),
            grid(0.0, 0.05, 100, 5),
            grid(0.0, 0.04, 99, 5),
        ] {
            assert!(!LaneGrid::default().fill(&[&a, &b]));
        }
        assert!(!LaneGrid::default().fill(&[]));
        assert!(LaneGrid::default().fill(&[&a, &grid(0.0, 0.04, 100, 5)]));
    }

    #[test]
    fn a_lane_drives_its_grid_or_the_fixed_road() {
        // Against the wrapped roads themselves, bit for bit.
        let grid = TwoTrackProfile {
            x0: -1.0,
            dx: 0.5,
            left: vec![0.0, 0.02, 0.01, 0.0],
            right: vec![0.0, -0.01, 0.0, 0.03],
        };
        let sine = AnyRoad::Sine(SineRoad::new(0.01, 2.0, 0.0).unwrap());
        let seen = SeenRoad::Point(&sine);
        for x in [-2.0, -0.8, 0.1, 0.49, 1.0] {
            assert_eq!(LaneRoad::Grid(&grid).sample(x), grid.sample(x));
            assert_eq!(LaneRoad::Fixed(&seen).sample(x), sine.sample(x));
        }
    }
}
