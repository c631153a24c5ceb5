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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatch_is_the_inner_road() {
        // Each variant against the road it wraps, bit for bit, and the flat road against 0.
        let sine = SineRoad::new(0.02, 3.0, 45.0).unwrap();
        let bump = BumpRoad::new(0.05, 0.3, 0.1, 1.0).unwrap();
        let prof =
            ProfileRoad::new(vec![0.0, 1.0, 3.0], vec![0.0, 0.1, 0.0], vec![0.0; 3]).unwrap();
        for x in [-1.0, 0.0, 0.7, 1.15, 2.2, 9.0] {
            assert_eq!(AnyRoad::Sine(sine).sample(x), sine.sample(x));
            assert_eq!(AnyRoad::Bump(bump).sample(x), bump.sample(x));
            assert_eq!(AnyRoad::Profile(prof.clone()).sample(x), prof.sample(x));
            assert_eq!(AnyRoad::Flat.sample(x), TrackSample::default());
        }
        assert_eq!(
            AnyRoad::Sine(sine).shortest_wavelength(),
            sine.shortest_wavelength()
        );
        assert_eq!(
            AnyRoad::Bump(bump).shortest_wavelength(),
            bump.shortest_wavelength()
        );
        assert_eq!(
            AnyRoad::Profile(prof.clone()).shortest_wavelength(),
            prof.shortest_wavelength()
        );
        assert_eq!(AnyRoad::Flat.shortest_wavelength(), None);
    }
}
