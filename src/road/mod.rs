//! Two-track road inputs. A road gives the height of its left and right track, and their slopes,
//! at a distance `x` (m) along the path. At speed `v` the front wheels are at `x = v t` and the
//! rear wheels at `x - L`: the rear axle sees the same tracks delayed by `L / v`.
//!
//! Resolution: RK4 samples the road only at its stages (t, t + dt/2, t + dt), so a road whose
//! shortest wavelength the car crosses in a few steps is integrated silently wrong (a 3 cm
//! sine at 20 m/s and dt = 1 ms, 1.5 steps per wavelength, gives the paper car's front-left
//! wheel RMS 21 % high against the converged dt = 1e-5 s value). [`check_resolved`]
//! refuses such a run: the shortest wavelength `lambda` a fixed road carries must take at least
//! [`MIN_STEPS_PER_PERIOD`] steps, `dt <= lambda / (MIN_STEPS_PER_PERIOD v)`. The shortest
//! wavelength is the sine's own; for a bump `2 ramp` (a linear ramp is half a period of its
//! shortest component; a zero-length ramp, a step, is refused by [`BumpRoad::new`]); for a
//! measured profile `2 dx_min`, the Nyquist wavelength of its linear interpolant at its
//! smallest sample spacing ([`ProfileRoad::resample`] coarsens a profile that is too fine).
//!
//! # Files
//!
//! This file holds what every road shares: the [`Road`] trait with its [`TrackSample`], the
//! resolution rule ([`check_resolved`]) and the rear delay ([`corner_input`]). The roads
//! themselves: [`fixed`] (flat, sine, bump: closed forms), [`measured`] (a measured profile,
//! [`ProfileRoad`]), [`iso8608`] (random roads after ISO 8608: spec, coherency, generator,
//! random numbers, grid). [`footprint`] is the road as a tyre with a contact length sees it
//! (averaged over the footprint; the resolution rule then applies to that road). [`any`] is the closed set of fixed roads a run accepts ([`AnyRoad`]),
//! and [`lane`] what one lane of an ensemble drives (a generated grid or a fixed road) with the
//! rule a random road's grid puts on speed and step.

use crate::error::{significant, Error, Result};

pub mod any;
pub mod fixed;
pub mod footprint;
pub mod iso8608;
pub mod lane;
pub mod measured;

pub use any::AnyRoad;
pub use fixed::{BumpRoad, FlatRoad, SineRoad};
pub use footprint::SeenRoad;
pub(crate) use lane::LaneRoad;
pub use lane::{check_band_resolved, LaneGrid};
pub use measured::ProfileRoad;

/// Fewest RK4 steps per period of the shortest wavelength of a fixed road (at the car's speed)
/// and of the sensor-noise bandwidth. At 8 steps per wavelength the wheels' steady-state
/// response to a sine is within 0.1 % of the exact one (0.04 % on the damped car under PD;
/// tested), falling as dt^4; at 2 steps per wavelength the road is not resolved at all.
pub const MIN_STEPS_PER_PERIOD: f64 = 8.0;

/// What sets a fixed road's shortest wavelength.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feature {
    /// A sine's wavelength.
    Wavelength,
    /// A bump's ramp, half a period: wavelength `2 ramp`.
    Ramp,
    /// A profile's smallest sample spacing: wavelength `2 dx_min`.
    Spacing,
    /// A bump's ramps averaged over a tyre footprint of this length (m): twice their rise
    /// ([`footprint::box_rise`]).
    AveragedRamp { footprint: f64 },
    /// A profile's smallest spacing averaged over a tyre footprint of this length (m): twice
    /// the rise of its hat.
    AveragedSpacing { footprint: f64 },
}

/// The shortest wavelength a road carries (m) and what sets it, for the resolution check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShortestWavelength {
    pub wavelength: f64,
    pub feature: Feature,
}

/// Heights (m) and slopes (m/m) of both tracks at one distance.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackSample {
    pub left: f64,
    pub right: f64,
    pub left_slope: f64,
    pub right_slope: f64,
}

/// Anything that can be driven over.
pub trait Road: Sync {
    /// Both tracks at distance `x` (m). Defined for every real `x`, negative included.
    fn sample(&self, x: f64) -> TrackSample;

    /// The shortest wavelength the road carries, if it has one to resolve (`None`: flat, or
    /// a generated road that checks its own band).
    fn shortest_wavelength(&self) -> Option<ShortestWavelength> {
        None
    }
}

/// Refuses a step too coarse for the road at `speed` (m/s): the car must take at least
/// [`MIN_STEPS_PER_PERIOD`] steps of `dt` (s) over the road's shortest wavelength. The error
/// names `dt` and states the wavelength, the speed, the largest dt and the remedies.
pub fn check_resolved<R: Road + ?Sized>(road: &R, speed: f64, dt: f64) -> Result<()> {
    let Some(s) = road.shortest_wavelength() else {
        return Ok(());
    };
    let steps = s.wavelength / (speed * dt);
    // A relative slack so that a step set exactly at the limit (e.g. 0.5 m ramps at 20 m/s
    // and dt = lambda / (8 v)) is not refused by rounding.
    if steps >= MIN_STEPS_PER_PERIOD * (1.0 - 1e-9) {
        return Ok(());
    }
    let n = MIN_STEPS_PER_PERIOD;
    let max_dt = s.wavelength / (n * speed);
    // The shortest wavelength this dt resolves at this speed.
    let need = n * speed * dt;
    let sig = |v: f64| significant(v, 6);
    let lambda = sig(s.wavelength);
    let (feature, remedy) = match s.feature {
        Feature::Wavelength => (
            format!("the sine's wavelength {lambda} m"),
            format!("use a wavelength of at least {} m", sig(need)),
        ),
        Feature::Ramp => (
            format!(
                "the bump's {} m ramps (wavelength 2 ramp = {lambda} m)",
                sig(s.wavelength / 2.0)
            ),
            format!("use ramps of at least {} m", sig(need / 2.0)),
        ),
        Feature::Spacing => (
            format!(
                "the profile's smallest sample spacing {} m (wavelength 2 dx = {lambda} m)",
                sig(s.wavelength / 2.0)
            ),
            format!(
                "resample or smooth the profile to a spacing of at least {} m \
                 (ProfileRoad.resample(dx) does both)",
                sig(need / 2.0)
            ),
        ),
        Feature::AveragedRamp { footprint } => (
            format!(
                "the bump's ramps averaged over the {} m tyre footprint (shortest wavelength \
                 {lambda} m, twice their rise)",
                sig(footprint)
            ),
            "use longer ramps".to_string(),
        ),
        Feature::AveragedSpacing { footprint } => (
            format!(
                "the profile's smallest sample spacing averaged over the {} m tyre footprint \
                 (shortest wavelength {lambda} m, twice the rise of its hat)",
                sig(footprint)
            ),
            "resample or smooth the profile to a coarser spacing (ProfileRoad.resample(dx))"
                .to_string(),
        ),
    };
    Err(Error::invalid(
        "dt",
        dt,
        format!(
            "dt <= {max_dt:.4e} s on this road: at {} m/s the car crosses {feature} in \
             {steps:.2} steps, fewer than the {n} per wavelength RK4 needs to resolve it \
             (dt <= wavelength / ({n} speed)); lower dt, or {remedy}",
            sig(speed)
        ),
    ))
}

/// Road heights and vertical velocities under the four corners (fl, fr, rl, rr).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CornerInput {
    /// Height under each corner, m.
    pub height: [f64; 4],
    /// Vertical velocity of the road under each corner, m/s (slope times speed).
    pub velocity: [f64; 4],
}

/// Evaluates a road under the four wheels at time `t` for a car at constant `speed` whose front
/// axle is at x = 0 at t = 0.
#[inline(always)]
pub fn corner_input<R: Road + ?Sized>(road: &R, speed: f64, wheelbase: f64, t: f64) -> CornerInput {
    let xf = speed * t;
    let front = road.sample(xf);
    let rear = road.sample(xf - wheelbase);
    CornerInput {
        height: [front.left, front.right, rear.left, rear.right],
        velocity: [
            speed * front.left_slope,
            speed * front.right_slope,
            speed * rear.left_slope,
            speed * rear.right_slope,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::invalid_name;

    #[test]
    fn rear_axle_sees_the_front_track_l_over_v_later() {
        // Compared with MODEL.md's road section: the rear wheels see the track at x - L, so the
        // rear heights and road velocities at t are the front ones at t - L/v (0.155 s for
        // L = 3.1 m at 20 m/s). A bump on the left track only, so left and right stay apart.
        let bump = BumpRoad::new(0.08, 0.5, 0.3, 5.0)
            .unwrap()
            .on_track(true, false);
        let (v, l): (f64, f64) = (20.0, 3.1);
        let tau = l / v;
        assert!((tau - 0.155).abs() < 1e-15);
        let mut seen = 0;
        for k in 0..6000 {
            let t = k as f64 * 1e-4;
            let now = corner_input(&bump, v, l, t);
            let before = corner_input(&bump, v, l, t - tau);
            for (rear, front) in [(2, 0), (3, 1)] {
                assert!(
                    (now.height[rear] - before.height[front]).abs() < 1e-12,
                    "t={t}"
                );
                // Slopes jump at the ramp ends: compare away from them (x within 1e-9 m).
                let x = v * (t - tau) - 5.0;
                let near_kink = [0.0, 0.5, 0.8, 1.3].iter().any(|e| (x - e).abs() < 1e-9);
                if !near_kink {
                    assert_eq!(now.velocity[rear], before.velocity[front], "t={t}");
                }
            }
            assert_eq!(now.height[1], 0.0);
            assert_eq!(now.height[3], 0.0);
            seen += usize::from(now.height[2] != 0.0);
        }
        // The rear-left wheel is on the bump while x - L is in (5, 6.3) m: 65 ms, 650 samples.
        assert!((649..=651).contains(&seen), "{seen}");
        // Hand values: at t = 0.4 s the front-left is 3 m past the bump, the rear-left at
        // x = 8 - 3.1 = 4.9 m, 0.1 m before its foot; at t = 0.42 s the rear-left is 0.3 m up
        // the ramp: height 0.08 * 0.3 / 0.5, road velocity v * 0.08 / 0.5.
        let a = corner_input(&bump, v, l, 0.4);
        assert_eq!(a.height, [0.0; 4]);
        let b = corner_input(&bump, v, l, 0.42);
        assert!((b.height[2] - 0.048).abs() < 1e-12);
        assert!((b.velocity[2] - 3.2).abs() < 1e-12);
    }

    #[test]
    fn resolution_rule_is_eight_steps_per_shortest_wavelength() {
        // The documented rule dt <= lambda / (8 v), worked out by hand per road kind.
        let sine = SineRoad::new(0.01, 1.0, 0.0).unwrap();
        // lambda 1 m at 20 m/s: dt <= 1 / 160 = 6.25e-3 s.
        assert!(check_resolved(&sine, 20.0, 6.25e-3).is_ok());
        let e = check_resolved(&sine, 20.0, 6.3e-3).unwrap_err();
        assert!(e.to_string().contains("6.2500e-3"), "{e}");
        assert_eq!(invalid_name(&e), "dt");
        // A bump's wavelength is 2 ramp: ramp 0.25 m at 10 m/s -> dt <= 0.5 / 80.
        let bump = BumpRoad::new(0.05, 0.25, 0.0, 1.0).unwrap();
        assert!(check_resolved(&bump, 10.0, 0.5 / 80.0).is_ok());
        assert!(check_resolved(&bump, 10.0, 0.5 / 79.0).is_err());
        // A flat road, a zero-amplitude sine and a zero bump have nothing to resolve.
        assert!(check_resolved(&FlatRoad, 1e3, 1.0).is_ok());
        let flat_sine = SineRoad::new(0.0, 0.01, 0.0).unwrap();
        assert!(check_resolved(&flat_sine, 50.0, 0.1).is_ok());
        let no_bump = BumpRoad::new(0.0, 0.01, 0.0, 1.0).unwrap();
        assert!(check_resolved(&no_bump, 50.0, 0.1).is_ok());
        // A profile's smallest spacing 0.1 m -> wavelength 0.2 m: at 5 m/s dt <= 0.2 / 40.
        let p = ProfileRoad::new(
            vec![0.0, 0.5, 0.6, 2.0],
            vec![0.0, 0.01, 0.0, 0.0],
            vec![0.0; 4],
        )
        .unwrap();
        assert!(check_resolved(&p, 5.0, 0.2 / 40.0).is_ok());
        let e = check_resolved(&p, 5.0, 0.2 / 39.0).unwrap_err();
        assert!(e.to_string().contains("resample"), "{e}");
    }
}
