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
