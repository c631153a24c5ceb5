//! What one lane of an ensemble drives: the grid generated for its random road, or the batch's
//! fixed road (`LaneRoad`); and the rule the random road's band puts on speed and step
//! ([`check_band_resolved`]), the random-road counterpart of [`super::check_resolved`].

use super::iso8608::{RandomRoad, TwoTrackProfile};
use super::{AnyRoad, Road, TrackSample};
use crate::error::{Error, Result};

/// Roads the batch hands a lane: a generated grid or the fixed road.
pub(crate) enum LaneRoad<'a> {
    Grid(&'a TwoTrackProfile),
    Fixed(&'a AnyRoad),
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
    use crate::road::SineRoad;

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
        for x in [-2.0, -0.8, 0.1, 0.49, 1.0] {
            assert_eq!(LaneRoad::Grid(&grid).sample(x), grid.sample(x));
            assert_eq!(LaneRoad::Fixed(&sine).sample(x), sine.sample(x));
        }
    }
}
