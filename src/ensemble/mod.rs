//! Monte-Carlo ensembles: many roads (and optionally many cars and controllers, one per road)
//! simulated in SIMD lanes across rayon threads, with metrics streamed per road.
//!
//! Determinism: road i's random profile depends only on (seed, first_road + i) through its own
//! ChaCha8 stream (see `road::iso8608`), every lane operation is element-wise IEEE arithmetic, and
//! rows are gathered in road order, so the result is bit-identical for any thread count, lane
//! width or chunking, and `replay(i)` reproduces row i exactly.
//!
//! The concept is split by what each part does: `plan` checks a batch and decides its starts
//! (and whether its statistics can be stationary), `scratch` keeps the per-thread buffers
//! and the remembered (car, controller) models, `execute` runs the lane groups on the
//! threads and replays a road.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use crate::actuator::{Actuator, Hardware};
use crate::controller::Controller;
use crate::error::{check_non_negative, check_positive, Error, Result};
use crate::linear::{check_bump_stop_step, check_step};
use crate::march::dynamics::{Coeffs, N_STATE};
use crate::march::integrator::{Divergence, LaneRun, NoiseSpec};
use crate::march::metrics::{
    FilterStart, LaneMetrics, MetricGroup, MetricGroups, MetricSettings, N_METRICS,
};
use crate::march::observe::{Observer, Sample};
use crate::memo::memo;
use crate::road::iso8608::{kept, Iso8608Generator, RandomRoad, RoadLines, TwoTrackProfile};
use crate::road::{AnyRoad, LaneGrid, LaneRoad, SeenRoad};
use crate::run::Traces;
use crate::simd::Real;
use crate::stationary::{slowest_mode, LineInputs, SlowestMode, Start, StationaryResponse};
use crate::vehicle::{Vehicle, G, N_PLANT};

mod execute;
mod plan;
mod scratch;

pub use execute::run_on_threads;
pub use plan::{NonStationary, DEFAULT_WARMUP, NONSTATIONARY_SHARE};
pub use scratch::{release_buffers, reuse_counts, Reuse};

/// The road every run of a batch drives: a random ISO 8608 road per run, or one fixed road.
#[derive(Debug, Clone, PartialEq)]
pub enum BatchRoad {
    Iso8608(RandomRoad),
    Fixed(AnyRoad),
}

/// Quantities a batch can record per road (every `decimate`-th sample).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    States,
    Forces,
    Road,
    BodyAccel,
    SuspensionTravel,
    TyreLoad,
    SeatAccel,
}

impl Quantity {
    /// Every recordable quantity, in the order [`Quantity::name`] lists them.
    pub const ALL: [Quantity; 7] = [
        Quantity::States,
        Quantity::Forces,
        Quantity::Road,
        Quantity::BodyAccel,
        Quantity::SuspensionTravel,
        Quantity::TyreLoad,
        Quantity::SeatAccel,
    ];

    /// The name `record=` takes.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::States => "states",
            Quantity::Forces => "forces",
            Quantity::Road => "road",
            Quantity::BodyAccel => "body_accel",
            Quantity::SuspensionTravel => "suspension_travel",
            Quantity::TyreLoad => "tyre_load",
            Quantity::SeatAccel => "seat_accel",
        }
    }

    pub fn from_name(name: &str) -> Result<Self> {
        Ok(match name {
            "states" => Quantity::States,
            "forces" => Quantity::Forces,
            "road" => Quantity::Road,
            "body_accel" => Quantity::BodyAccel,
            "suspension_travel" => Quantity::SuspensionTravel,
            "tyre_load" => Quantity::TyreLoad,
            "seat_accel" => Quantity::SeatAccel,
            other => {
                return Err(Error::invalid(
                    "record",
                    other,
                    "states, forces, road, body_accel, suspension_travel, tyre_load or \
                     seat_accel",
                ))
            }
        })
    }

    pub fn width(self) -> usize {
        match self {
            Quantity::States => N_PLANT,
            Quantity::BodyAccel => 3,
            Quantity::SeatAccel => 1,
            _ => 4,
        }
    }
}

/// A batch: `n_roads` runs of equal duration and step.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// One vehicle for all runs, or one per run.
    pub vehicles: Vec<Vehicle>,
    /// One controller for all runs, or one per run.
    pub controllers: Vec<Controller>,
    /// One speed (m/s) for all runs, or one per run.
    pub speeds: Vec<f64>,
    pub road: BatchRoad,
    pub seed: u64,
    pub n_roads: usize,
    /// Index of the first road in the seeded sequence (a batch may be a slice of a larger one).
    pub first_road: u64,
    /// Measured time after the warm-up, s.
    pub duration: f64,
    pub dt: f64,
    /// Time simulated before the statistics start, s. Started from rest, random roads fade in
    /// (raised cosine over the distance covered in the first half of it) so the start is
    /// smooth, and the start-up transient passes. Started stationary, the ISO 2631 weighting
    /// filters start stationary too, so a linear loop needs none ([`Batch::default_warmup`]).
    pub warmup: f64,
    /// Initial state: at rest, or the stationary state of the loop's linear part on the run's
    /// road (random or sine roads; see [`crate::stationary`]).
    pub start: Start,
    /// Seat position (ahead of CG, left of CG), m.
    pub seat: (f64, f64),
    pub record: Vec<Quantity>,
    pub decimate: usize,
    /// Most roads per SIMD vector: 1, 2, 4 or 8, capped at the active path's width.
    pub lanes: usize,
    /// Actuator limits and sensor noise, shared by every run (noise seeded per road).
    pub hardware: Hardware,
    /// The groups of metric columns streamed ([`MetricGroups::of_columns`]); the others'
    /// columns are NaN. [`MetricGroups::ALL`] gives the full row.
    pub metric_groups: MetricGroups,
}

/// A finished batch: metrics rows in road order.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutput {
    pub metrics: Vec<[f64; N_METRICS]>,
    pub divergence: Vec<Option<Divergence>>,
    /// Per road, `n_record * record_width` values (empty when nothing is recorded).
    pub traces: Vec<Vec<f64>>,
    pub record_width: usize,
    pub n_record: usize,
}

fn per_run<T>(name: &str, v: &[T], n: usize) -> Result<()> {
    if v.len() == 1 || v.len() == n {
        Ok(())
    } else {
        Err(Error::Shape {
            name: name.into(),
            detail: format!("needs 1 or n_roads = {n} entries, got {}", v.len()),
        })
    }
}

fn pick<T>(v: &[T], i: usize) -> &T {
    if v.len() == 1 {
        &v[0]
    } else {
        &v[i]
    }
}
