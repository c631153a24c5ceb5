//! The hardware terms of a lane group: damper curves in hinge form ([`crate::damper`]) and a
//! semi-active damper's range and lag ([`crate::actuator::SemiActive`]).

use crate::damper::MAX_KNEES;
use crate::simd::Real;
use crate::vehicle::Vehicle;

/// One knee of every corner's damper curve, per lane: `D max(v - b, 0)` above zero, or
/// `D min(v - b, 0)` below (a lane or corner with fewer knees pads with `D = 0`, `b = 0`,
/// adding an exact 0).
#[derive(Debug, Clone)]
pub(super) struct Knee<T> {
    pub(super) at: [T; 4],
    pub(super) change: [T; 4],
}

/// The damper curves of a lane group in hinge form ([`crate::damper`]).
#[derive(Debug, Clone)]
pub(super) struct CurveLanes<T> {
    pub(super) rebound: [T; 4],
    pub(super) compression: [T; 4],
    pub(super) above: Vec<Knee<T>>,
    pub(super) below: Vec<Knee<T>>,
}

impl<T: Real> CurveLanes<T> {
    pub(super) fn new(cars: &[&Vehicle]) -> Self {
        let hinges: Vec<[crate::damper::Hinges; 4]> = cars
            .iter()
            .map(|v| {
                let [f, r] = v.damper_curves().map(|d| d.hinges());
                [f.clone(), f, r.clone(), r]
            })
            .collect();
        let corner = |g: &dyn Fn(&crate::damper::Hinges) -> f64| -> [T; 4] {
            std::array::from_fn(|i| T::from_fn(|l| g(&hinges[l][i])))
        };
        let knees = |side: &dyn Fn(&crate::damper::Hinges) -> &Vec<(f64, f64)>| {
            let n = hinges
                .iter()
                .flat_map(|h| h.iter().map(|c| side(c).len()))
                .max()
                .unwrap_or(0);
            debug_assert!(n <= MAX_KNEES);
            (0..n)
                .map(|k| {
                    let part =
                        |j: usize| corner(&|h| side(h).get(k).map_or(0.0, |p| [p.0, p.1][j]));
                    Knee {
                        at: part(0),
                        change: part(1),
                    }
                })
                .collect::<Vec<_>>()
        };
        CurveLanes {
            rebound: corner(&|h| h.rebound),
            compression: corner(&|h| h.compression),
            above: knees(&|h| &h.above),
            below: knees(&|h| &h.below),
        }
    }

    /// `F(v)` of corner `i`'s curve, N.
    #[inline(always)]
    pub(super) fn force(&self, i: usize, v: T) -> T {
        let zero = T::splat(0.0);
        let mut f = self.rebound[i] * v.max(zero) + self.compression[i] * v.min(zero);
        for k in &self.above {
            f = f + k.change[i] * (v - k.at[i]).max(zero);
        }
        for k in &self.below {
            f = f + k.change[i] * (v - k.at[i]).min(zero);
        }
        f
    }
}

/// A semi-active damper's range and lag ([`crate::actuator::SemiActive`]), per lane.
#[derive(Debug, Clone)]
pub(super) struct SemiLanes<T> {
    pub(super) c_min: T,
    pub(super) c_max: T,
    /// `1 / response_time`, 1/s (unused without a lag).
    pub(super) inv_tau: T,
    pub(super) lag: bool,
}

impl<T: Real> SemiLanes<T> {
    /// The achievable force nearest the demand `u` at extension rate `v`, N: `u` clipped to
    /// the band between `-c_min v` and `-c_max v`.
    #[inline(always)]
    pub(super) fn nearest(&self, u: T, v: T) -> T {
        let zero = T::splat(0.0);
        let (soft, hard) = (zero - self.c_min * v, zero - self.c_max * v);
        u.max(soft.min(hard)).min(soft.max(hard))
    }
}
