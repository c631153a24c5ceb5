//! [`AnyRoad`]: the closed set of fixed roads a single run (and a batch on a fixed road)
//! accepts, dispatched by `match` rather than through a trait object, so the kernel's road
//! lookup inlines.

use super::{BumpRoad, FlatRoad, ProfileRoad, Road, ShortestWavelength, SineRoad, TrackSample};

/// The road kinds a single run accepts, dispatched without dynamic calls.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyRoad {
    Flat,
    Sine(SineRoad),
    Bump(BumpRoad),
    Profile(ProfileRoad),
}

impl Road for AnyRoad {
    #[inline]
    fn sample(&self, x: f64) -> TrackSample {
        match self {
            AnyRoad::Flat => FlatRoad.sample(x),
            AnyRoad::Sine(r) => r.sample(x),
            AnyRoad::Bump(r) => r.sample(x),
            AnyRoad::Profile(r) => r.sample(x),
        }
    }

    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        match self {
            AnyRoad::Flat => None,
            AnyRoad::Sine(r) => r.shortest_wavelength(),
            AnyRoad::Bump(r) => r.shortest_wavelength(),
            AnyRoad::Profile(r) => r.shortest_wavelength(),
        }
    }
}
