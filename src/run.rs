//! One run: a car, a controller and a road at constant speed, every sample kept.

use crate::actuator::{Actuator, Hardware};
use crate::controller::{Controller, Reference};
use crate::error::{check_positive, Error, Result};
use crate::linear::{check_bump_stop_step, check_step, static_rest};
use crate::march::dynamics::{Coeffs, ACT, CTRL, N_STATE};
use crate::march::integrator::{LaneRun, NoiseSpec};
use crate::march::observe::{Observer, Sample};
use crate::road::{check_resolved, AnyRoad, LaneRoad, Road, SeenRoad};
use crate::simd::Real;
use crate::stationary::StationaryResponse;
use crate::vehicle::{Vehicle, N_PLANT};

/// Speed, length and step of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Forward speed, m/s.
    pub speed: f64,
    /// Simulated time, s; the run covers whole steps, at least this long.
    pub duration: f64,
    /// Fixed RK4 step, s.
    pub dt: f64,
}

impl Timing {
    pub fn new(speed: f64, duration: f64, dt: f64) -> Result<Self> {
        check_positive("speed", speed)?;
        check_positive("duration", duration)?;
        check_positive("dt", dt)?;
        if dt > duration {
            return Err(Error::invalid(
                "dt",
                dt,
                format!("a step no longer than duration = {duration} s"),
            ));
        }
        Ok(Timing {
            speed,
            duration,
            dt,
        })
    }

    /// Number of steps: duration / dt rounded up, with a tolerance so that 5.0 / 1e-3 is 5000.
    pub fn n_steps(&self) -> Result<usize> {
        let n = (self.duration / self.dt * (1.0 - 1e-12)).ceil();
        if n.is_nan() || n > u32::MAX as f64 {
            // The step counter is 32-bit in the kernels; past it even a metrics-only run
            // would take days, so it is reported as too large rather than wrapped.
            return Err(Error::TooLarge {
                what: format!("a run of {n:.3e} steps (duration/dt)"),
                bytes: (n * (TRACE_VALUES_PER_SAMPLE * 8) as f64) as u64,
                limit: available_memory(),
                parameter: "duration".into(),
                advice: format!(
                    "shorten duration or raise dt (at most {} steps per run)",
                    u32::MAX
                ),
            });
        }
        Ok(n as usize)
    }
}

/// Requests this small are not checked against the OS: a machine that runs damperx has them,
/// and asking (reading `/proc/meminfo`) costs ~20 us, a tenth of a one-road batch.
const ALWAYS_AVAILABLE: u64 = 64 << 20;

/// The limit ([`available_memory`]) that `bytes` would exceed, if it would.
pub fn over_available(bytes: u64) -> Option<u64> {
    if bytes <= ALWAYS_AVAILABLE {
        return None;
    }
    let limit = available_memory();
    (bytes > limit).then_some(limit)
}

/// Memory the traces of a run may take: what the OS reports available, less a margin.
pub fn available_memory() -> u64 {
    let from_proc = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
            .map(|kib| kib * 1024)
    });
    // Without /proc, assume a modest machine rather than refusing everything.
    from_proc.unwrap_or(8 << 30) / 2
}

/// Bytes of traces per sample: t, 14 states, 3 reference-model states, and four-wide road,
/// forces, travel and tyre load, plus three body accelerations.
pub const TRACE_VALUES_PER_SAMPLE: usize = 1 + N_PLANT + 3 + 4 + 4 + 4 + 4 + 3;

/// Every sample of a run, row-major `(n + 1, width)` buffers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Traces {
    pub n_samples: usize,
    /// s
    pub t: Vec<f64>,
    /// (n+1, 14), MODEL.md's state order.
    pub states: Vec<f64>,
    /// (n+1, 3) LMFC reference-model states (zeros for other controllers).
    pub reference_model: Vec<f64>,
    /// (n+1, 4) actuator force fl fr rl rr, N.
    pub forces: Vec<f64>,
    /// (n+1, 4) road height under each corner, m.
    pub road: Vec<f64>,
    /// (n+1, 3) heave (m/s^2), pitch and roll (rad/s^2) accelerations.
    pub body_accel: Vec<f64>,
    /// (n+1, 4) suspension deflection, m (positive extension).
    pub suspension_travel: Vec<f64>,
    /// (n+1, 4) dynamic tyre load, N (positive compression): the force the tyre exerts, so
    /// never below -W_i on a unilateral tyre (the wheel in the air).
    pub tyre_load: Vec<f64>,
    /// Order of a user's linear controller (0 for the built-in ones).
    pub controller_order: usize,
    /// (n+1, controller_order) the LTI controller's states, in its own units.
    pub controller_states: Vec<f64>,
    /// Where a batch road's comfort filters started (`None`: at rest), so that its
    /// `body_accel` gives its streamed comfort columns again
    /// ([`crate::march::metrics::comfort_of_accels`]).
    pub filter_start: Option<crate::march::metrics::FilterStart>,
}

impl Traces {
    pub fn with_capacity(n: usize) -> Result<Self> {
        let bytes = (n as u64)
            .saturating_mul(TRACE_VALUES_PER_SAMPLE as u64)
            .saturating_mul(8);
        let limit = available_memory();
        let too_large = || Error::TooLarge {
            what: format!("a run of {n} samples with every trace kept"),
            bytes,
            limit,
            parameter: "duration".into(),
            advice: "shorten duration, raise dt or decimate".into(),
        };
        if bytes > limit {
            return Err(too_large());
        }
        let mut tr = Traces {
            n_samples: 0,
            ..Default::default()
        };
        for (v, w) in [
            (&mut tr.t, 1),
            (&mut tr.states, N_PLANT),
            (&mut tr.reference_model, 3),
            (&mut tr.forces, 4),
            (&mut tr.road, 4),
            (&mut tr.body_accel, 3),
            (&mut tr.suspension_travel, 4),
            (&mut tr.tyre_load, 4),
        ] {
            v.try_reserve_exact(n * w).map_err(|_| too_large())?;
        }
        Ok(tr)
    }
}

/// A single run's traces; in a lane group it keeps lane 0 (used with one-lane groups only).
impl<T: Real> Observer<T> for Traces {
    fn observe(&mut self, s: &Sample<'_, T>) {
        let Sample {
            t,
            x,
            dx,
            forces,
            w,
            p,
            ..
        } = *s;
        let l0 = |v: &T| v.lane(0);
        self.n_samples += 1;
        self.t.push(t);
        self.states.extend(x[..N_PLANT].iter().map(l0));
        self.reference_model.extend(x[N_PLANT..ACT].iter().map(l0));
        self.forces.extend(forces.iter().map(l0));
        self.road.extend(w.zr.iter().map(l0));
        self.body_accel.extend([dx[1], dx[3], dx[5]].iter().map(l0));
        self.suspension_travel
            .extend(p.suspension_travel(x).iter().map(l0));
        self.tyre_load.extend(p.tyre_load(x, w).iter().map(l0));
        self.controller_order = p.order();
        self.controller_states
            .extend(x[CTRL..CTRL + p.order()].iter().map(l0));
    }
}

/// Initial plant state (14 values, deviations from equilibrium); [`rest_state`] when `None`.
pub type InitialState = Option<[f64; N_PLANT]>;

/// Where a run from rest starts: every state 0 (static equilibrium on a flat road), except on
/// a measured profile, where the car starts in static equilibrium ([`static_rest`]) on the
/// heights under its wheels at t = 0 (front axle at x = 0, rear at x = -L; the profile holds
/// its first heights before its start). A profile referenced to its start (Python's default
/// `datum="start"`) has height 0 there, so this is 0 too, bit for bit.
pub fn rest_state(vehicle: &Vehicle, road: &AnyRoad) -> Result<[f64; N_PLANT]> {
    match road {
        AnyRoad::Profile(p) => {
            let (front, rear) = (p.sample(0.0), p.sample(-vehicle.wheelbase()));
            static_rest(vehicle, [front.left, front.right, rear.left, rear.right])
        }
        _ => Ok([0.0; N_PLANT]),
    }
}

/// Simulates one run and keeps every sample. Refuses, before any step, an unstable closed loop,
/// a step RK4 cannot integrate stably, a road or sensor-noise band the step cannot resolve,
/// and reports divergence as an error rather than returning non-finite traces.
pub fn simulate(
    vehicle: &Vehicle,
    controller: &Controller,
    road: &AnyRoad,
    timing: Timing,
    reference: Option<&Reference>,
    initial: InitialState,
    hardware: &Hardware,
) -> Result<Traces> {
    let mut x0 = [0.0; N_STATE];
    if let Some(init) = initial {
        if let Some(i) = init.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("initial_state[{i}]"),
                init[i],
                "finite values",
            ));
        }
        x0[..N_PLANT].copy_from_slice(&init);
    } else {
        x0[..N_PLANT].copy_from_slice(&rest_state(vehicle, road)?);
    }
    simulate_from(vehicle, controller, road, timing, reference, x0, hardware)
}

/// The stationary (steady) state at t = 0 of the loop's linear part on a fixed road: the
/// periodic steady state on a sine road (the sine the tyres see, under a footprint), rest on a
/// flat one. Bumps and measured profiles have none (an error naming `start`), nor has a loop
/// that is not asymptotically stable.
pub fn stationary_state(
    vehicle: &Vehicle,
    controller: &Controller,
    road: &AnyRoad,
    speed: f64,
    actuator: &Actuator,
) -> Result<[f64; N_STATE]> {
    vehicle.validate()?;
    controller.validate()?;
    match road {
        AnyRoad::Flat => Ok([0.0; N_STATE]),
        AnyRoad::Sine(_) => {
            let seen = SeenRoad::new(road, vehicle.tyre_footprint)?;
            let sine = seen.sine().expect("a sine road is seen as a sine");
            Ok(
                StationaryResponse::new(vehicle, controller, actuator)?.state_for_sine(
                    sine,
                    speed,
                    vehicle.wheelbase(),
                ),
            )
        }
        AnyRoad::Bump(_) | AnyRoad::Profile(_) => Err(Error::invalid(
            "start",
            "\"stationary\"",
            "start=\"rest\" on a bump or a measured profile: only random, sine and flat roads \
             have a stationary response",
        )),
    }
}

/// [`simulate`] from a full engine state `x0` (plant, reference model, lagged forces).
pub fn simulate_from(
    vehicle: &Vehicle,
    controller: &Controller,
    road: &AnyRoad,
    timing: Timing,
    reference: Option<&Reference>,
    x0: [f64; N_STATE],
    hardware: &Hardware,
) -> Result<Traces> {
    vehicle.validate()?;
    controller.validate()?;
    let n = timing.n_steps()?;
    check_step(vehicle, controller, &hardware.actuator, timing.dt)?;
    check_bump_stop_step(vehicle, controller, &hardware.actuator, timing.dt)?;
    // The wheels drive the road as their tyres see it, and the step must resolve that road.
    let seen = SeenRoad::new(road, vehicle.tyre_footprint)?;
    check_resolved(&seen, timing.speed, timing.dt)?;
    hardware.noise.check_step(timing.dt)?;
    let mut traces = Traces::with_capacity(n + 1)?;
    let mut coeffs = Coeffs::<f64>::from_lanes(|_| (vehicle, controller));
    coeffs.set_actuators(|_| hardware.actuator);
    coeffs.set_inputs(reference.is_some(), hardware.noise.is_active());
    // A lane of one road through the batches' march (one compiled copy for both).
    let lane_road = LaneRoad::Fixed(&seen);
    let lane = LaneRun {
        coeffs,
        roads: &[&lane_road],
        grid: None,
        speed: &[timing.speed],
        wheelbase: &[vehicle.wheelbase()],
        reference,
        dt: timing.dt,
        n_steps: n,
        x0,
        noise: hardware.noise.is_active().then(|| NoiseSpec {
            std: hardware.noise.std,
            bandwidth: hardware.noise.bandwidth,
            streams: vec![(hardware.noise_seed, 0)],
        }),
    };
    let diverged = lane.march_observed(None, &mut traces, None)?;
    if let Some(Some(d)) = diverged.into_iter().next() {
        return Err(Error::Diverged {
            t: d.t,
            quantity: d.quantity,
            value: d.value,
        });
    }
    Ok(traces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Lmfc, Pd};
    use crate::error::invalid_name;
    use crate::road::BumpRoad;

    #[test]
    fn timing_counts_whole_steps() {
        // Hand values: 5 s at 1 ms is 5000 steps (not 5001 from rounding 5.0/1e-3 up);
        // 1.5 ms at 1 ms is 2 steps (whole steps, at least the duration).
        assert_eq!(
            Timing::new(20.0, 5.0, 1e-3).unwrap().n_steps().unwrap(),
            5000
        );
        assert_eq!(
            Timing::new(20.0, 1.5e-3, 1e-3).unwrap().n_steps().unwrap(),
            2
        );
        assert_eq!(Timing::new(20.0, 0.1, 0.1).unwrap().n_steps().unwrap(), 1);
        assert_eq!(
            invalid_name(&Timing::new(0.0, 1.0, 1e-3).unwrap_err()),
            "speed"
        );
        assert_eq!(
            invalid_name(&Timing::new(1.0, f64::NAN, 1e-3).unwrap_err()),
            "duration"
        );
        assert_eq!(invalid_name(&Timing::new(1.0, 1.0, 2.0).unwrap_err()), "dt");
        let huge = Timing::new(1.0, 1e12, 1e-3).unwrap().n_steps().unwrap_err();
        assert!(matches!(huge, Error::TooLarge { ref parameter, .. } if parameter == "duration"));
    }

    #[test]
    fn at_rest_on_a_flat_road_nothing_moves() {
        // MODEL.md's states are deviations from static equilibrium: from rest on a flat road
        // every trace is exactly zero, and the traces have n + 1 rows of their widths.
        let car = Vehicle::default();
        let c = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
        let timing = Timing::new(20.0, 0.2, 1e-3).unwrap();
        let tr = simulate(
            &car,
            &c,
            &AnyRoad::Flat,
            timing,
            None,
            None,
            &Hardware::default(),
        )
        .unwrap();
        assert_eq!(tr.n_samples, 201);
        assert_eq!(tr.states.len(), 201 * N_PLANT);
        assert_eq!(tr.forces.len(), 201 * 4);
        assert_eq!(tr.reference_model.len(), 201 * 3);
        for v in [
            &tr.states,
            &tr.forces,
            &tr.road,
            &tr.body_accel,
            &tr.tyre_load,
        ] {
            assert!(v.iter().all(|&x| x == 0.0));
        }
        assert!((tr.t[200] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn the_rear_wheels_meet_the_bump_l_over_v_later() {
        // MODEL.md: the rear axle trails by L = a + b, so it meets the road tau = L / v later:
        // 3.1 m at 20 m/s is 0.155 s, 155 steps of 1 ms. The recorded road heights under the
        // rear corners are the front ones 155 samples earlier; nothing reaches the rear before.
        let car = Vehicle::default();
        let bump = AnyRoad::Bump(BumpRoad::new(0.05, 0.5, 0.2, 1.0).unwrap());
        let c = Controller::Pd(Pd::new(20.0, 5.0).unwrap());
        let timing = Timing::new(20.0, 0.5, 1e-3).unwrap();
        let tr = simulate(&car, &c, &bump, timing, None, None, &Hardware::default()).unwrap();
        let road = |k: usize, corner: usize| tr.road[4 * k + corner];
        let lag = 155;
        let mut front_on = None;
        for k in 0..tr.n_samples {
            if front_on.is_none() && road(k, 0) != 0.0 {
                front_on = Some(k);
            }
            if k >= lag {
                for (rear, front) in [(2, 0), (3, 1)] {
                    assert!(
                        (road(k, rear) - road(k - lag, front)).abs() < 1e-12,
                        "k={k}"
                    );
                }
            } else {
                assert_eq!(road(k, 2), 0.0);
            }
        }
        // The front meets the foot at x = 1 m, t = 0.05 s.
        assert_eq!(front_on, Some(51));
        // And the body responds to the front before the rear has felt anything.
        assert!(tr.states[N_PLANT * 100] != 0.0);
    }

    #[test]
    fn bad_starts_name_the_parameter() {
        let car = Vehicle::default();
        let c = Controller::Pd(Pd::new(20.0, 5.0).unwrap());
        let timing = Timing::new(20.0, 0.1, 1e-3).unwrap();
        let mut init = [0.0; N_PLANT];
        init[3] = f64::NAN;
        let e = simulate(
            &car,
            &c,
            &AnyRoad::Flat,
            timing,
            None,
            Some(init),
            &Hardware::default(),
        )
        .unwrap_err();
        assert_eq!(invalid_name(&e), "initial_state[3]");
        let bump = AnyRoad::Bump(BumpRoad::new(0.05, 0.5, 0.2, 1.0).unwrap());
        let act = Actuator::IDEAL;
        assert_eq!(
            invalid_name(&stationary_state(&car, &c, &bump, 20.0, &act).unwrap_err()),
            "start"
        );
        assert_eq!(
            stationary_state(&car, &c, &AnyRoad::Flat, 20.0, &act).unwrap(),
            [0.0; N_STATE]
        );
    }
}
