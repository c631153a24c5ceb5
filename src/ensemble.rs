//! Monte-Carlo ensembles: many roads (and optionally many cars and controllers, one per road)
//! simulated in SIMD lanes across rayon threads, with metrics streamed per road.
//!
//! Determinism: road i's random profile depends only on (seed, first_road + i) through its own
//! ChaCha8 stream (see `road::iso8608`), every lane operation is element-wise IEEE arithmetic, and
//! rows are gathered in road order, so the result is bit-identical for any thread count, lane
//! width or chunking, and `replay(i)` reproduces row i exactly.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use crate::actuator::{Actuator, Hardware};
use crate::controller::Controller;
use crate::dynamics::{Coeffs, N_STATE};
use crate::error::{check_non_negative, check_positive, Error, Result};
use crate::integrator::{Divergence, LaneRun, NoiseSpec, Observer, Sample};
use crate::lanes::{f64x2, Real};
use crate::linear::{check_bump_stop_step, check_step};
use crate::memo::memo;
use crate::metrics::{LaneMetrics, MetricSettings, G, N_METRICS};
use crate::road::iso8608::{kept, Iso8608Generator, RandomRoad, RoadLines, TwoTrackProfile};
use crate::road::{AnyRoad, LaneGrid, LaneRoad, SeenRoad};
use crate::run::Traces;
use crate::stationary::{slowest_mode, LineInputs, SlowestMode, Start, StationaryResponse};
use crate::vehicle::{Vehicle, N_PLANT};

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
    /// smooth; started stationary, it lets the ISO 2631 weighting filters (which start from
    /// rest at t = 0) settle.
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

/// Per-thread scratch: the planned FFT, line and profile buffers, and the stationary-response
/// model of the last (vehicle, controller) pair, reused from road to road.
struct Scratch {
    generator: Option<Iso8608Generator>,
    lines: RoadLines,
    profiles: Vec<TwoTrackProfile>,
    /// The group's profiles interleaved, when they share their grid.
    grid: LaneGrid,
    response: Option<((Vehicle, Controller, Actuator), Result<StationaryResponse>)>,
}

impl Scratch {
    /// Heap bytes held by the buffers that grow with the road.
    fn bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let profiles: usize = self
            .profiles
            .iter()
            .map(|p| p.left.capacity() + p.right.capacity())
            .sum();
        let fft = self.generator.as_ref().map_or(0, |g| g.buffer_bytes());
        (profiles + self.grid.capacity()) * f + fft
    }
}

/// Scratch handed back by finished calls, for the next call on the same road model: a small
/// batch would otherwise allocate (and the kernel zero-fill, page by page) its FFT, profile
/// and grid buffers anew on every call. Buffers are overwritten before they are read, so a
/// reused scratch gives the same bits as a new one.
static SPARE: Mutex<Vec<Scratch>> = Mutex::new(Vec::new());
/// At most this many spare scratches of at most `SPARE_BYTES` each are kept (32 MB at most).
const SPARE_COUNT: usize = 8;
const SPARE_BYTES: usize = 4 << 20;

/// Frees the buffers finished calls keep for the next call (at most `SPARE_COUNT` x
/// `SPARE_BYTES`), the roads small batches kept ([`kept`]) and their stationary-start inputs;
/// the next call allocates and computes them anew. Results are the same either way.
pub fn release_buffers() {
    SPARE.lock().unwrap_or_else(|e| e.into_inner()).clear();
    kept::forget();
    KEPT_INPUTS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clear();
}

/// Calls that took a spare scratch instead of allocating one, and stationary starts that
/// read a kept road's line inputs instead of computing them (see [`reuse_counts`]).
static SCRATCH_HITS: AtomicU64 = AtomicU64::new(0);
static INPUT_HITS: AtomicU64 = AtomicU64::new(0);

/// How often what finished calls keep served a later request, counted since the process
/// started. Results are the same bits either way, so only these counts show that a reuse
/// happened (tests, diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Reuse {
    /// Scratches (FFT plan and buffers, profile and grid buffers) taken from the spare ones
    /// finished calls left, instead of allocated.
    pub scratches: u64,
    /// Roads copied from the [`kept`] roads instead of generated ([`kept::hit_count`]).
    pub roads: u64,
    /// Stationary starts that read a kept road's [`LineInputs`] instead of computing them.
    pub line_inputs: u64,
}

/// The [`Reuse`] counts now.
pub fn reuse_counts() -> Reuse {
    Reuse {
        scratches: SCRATCH_HITS.load(Ordering::Relaxed),
        roads: kept::hit_count(),
        line_inputs: INPUT_HITS.load(Ordering::Relaxed),
    }
}

/// A scratch that goes back to [`SPARE`] when dropped (if small enough to keep).
struct Pooled(Option<Scratch>);

impl Drop for Pooled {
    fn drop(&mut self) {
        if let Some(s) = self.0.take().filter(|s| s.bytes() <= SPARE_BYTES) {
            let mut spare = SPARE.lock().unwrap_or_else(|e| e.into_inner());
            // The newest is kept: a loop of calls reuses the road model it ran last.
            if spare.len() == SPARE_COUNT {
                spare.remove(0);
            }
            spare.push(s);
        }
    }
}

impl std::ops::Deref for Pooled {
    type Target = Scratch;
    fn deref(&self) -> &Scratch {
        self.0
            .as_ref()
            .expect("a pooled scratch is present until dropped")
    }
}

impl std::ops::DerefMut for Pooled {
    fn deref_mut(&mut self) -> &mut Scratch {
        self.0
            .as_mut()
            .expect("a pooled scratch is present until dropped")
    }
}

/// The stationary start's [`LineInputs`] of the [`kept`] roads, per (road, wheelbase bits): the next call on the same road and car (an
/// optimisation loop's next design) pays no per-line sines. At most [`kept::KEEP`] of them
/// (~200 kB each on the default road).
type InputsKey = (kept::RoadKey, u64);
static KEPT_INPUTS: Mutex<Vec<(InputsKey, Arc<LineInputs>)>> = Mutex::new(Vec::new());

fn kept_line_inputs(key: InputsKey, f: impl FnOnce() -> LineInputs) -> Arc<LineInputs> {
    let mut computed = false;
    let inputs = memo(&KEPT_INPUTS, kept::KEEP, key, || {
        computed = true;
        Arc::new(f())
    });
    if !computed {
        INPUT_HITS.fetch_add(1, Ordering::Relaxed);
    }
    inputs
}

/// How many (car, controller, actuator[, dt]) set-ups are remembered ([`memo`]): the
/// eigenvalue checks and the modal model of the stationary start are then paid once per pair,
/// not again by every call of an optimisation loop or every thread of a batch.
const KEEP_PAIRS: usize = 32;

type PairKey = (Vehicle, Controller, Actuator);

/// [`StationaryResponse::new`], remembered per (vehicle, controller, actuator).
fn stationary_response(v: &Vehicle, c: &Controller, a: &Actuator) -> Result<StationaryResponse> {
    static CACHE: Mutex<Vec<(PairKey, Result<StationaryResponse>)>> = Mutex::new(Vec::new());
    memo(&CACHE, KEEP_PAIRS, (*v, c.clone(), *a), || {
        StationaryResponse::new(v, c, a)
    })
}

/// The step checks of a pair at `dt` (and, for a stationary start, that it has one),
/// remembered.
fn pair_checks(v: &Vehicle, c: &Controller, a: &Actuator, dt: f64, stationary: bool) -> Result<()> {
    type Checks = Vec<((PairKey, u64, bool), Result<()>)>;
    static CACHE: Mutex<Checks> = Mutex::new(Vec::new());
    memo(
        &CACHE,
        KEEP_PAIRS,
        ((*v, c.clone(), *a), dt.to_bits(), stationary),
        || {
            c.validate()?;
            check_step(v, c, a, dt)?;
            if stationary {
                stationary_response(v, c, a)?;
            }
            check_bump_stop_step(v, c, a, dt)
        },
    )
}

impl Scratch {
    /// The stationary-response model of a pair, or why it has none (not asymptotically
    /// stable), cached for the next lane of the same pair.
    fn response(
        &mut self,
        vehicle: &Vehicle,
        controller: &Controller,
        hardware: &Hardware,
    ) -> &Result<StationaryResponse> {
        let a = &hardware.actuator;
        let hit = matches!(&self.response, Some(((v, c, h), _))
            if v == vehicle && c == controller && h == a);
        if !hit {
            let r = stationary_response(vehicle, controller, a);
            self.response = Some(((*vehicle, controller.clone(), *a), r));
        }
        &self.response.as_ref().expect("just set").1
    }
}

/// What makes the loop of `vehicle` on `act` not linear, in words (`None`: it is linear).
fn nonlinear_parts(vehicle: &Vehicle, act: &Actuator) -> Option<String> {
    let parts: Vec<&str> = [
        (act.saturation.is_finite(), "actuator saturation"),
        (act.rate_limit.is_finite(), "a rate limit"),
        (act.semi_active.is_some(), "a semi-active damper"),
        (vehicle.has_damper_curves(), "damper curves"),
        (
            vehicle.tyre == crate::vehicle::TyreModel::Unilateral,
            "tyre lift-off",
        ),
        (vehicle.travel_limit.is_some(), "bump stops"),
    ]
    .into_iter()
    .filter_map(|(on, what)| on.then_some(what))
    .collect();
    (!parts.is_empty()).then(|| parts.join(", "))
}

/// Why a batch's statistics may not be stationary: the slowest mode of its worst
/// (vehicle, controller) pair and the share of the window's mean square its start-up
/// transient may still hold ([`SlowestMode::transient_share`]).
#[derive(Debug, Clone, PartialEq)]
pub struct NonStationary {
    pub mode: SlowestMode,
    /// The mode's name ([`crate::linear::mode_name`]: "wheel hop (warp)", "heave", ...).
    pub name: String,
    pub share: f64,
    /// What keeps the start from being stationary.
    pub reason: String,
}

/// A batch's fixed road as each of its cars' tyres see it: one [`SeenRoad`] per distinct tyre
/// footprint (built once per call: averaging a measured profile precomputes its integrals).
/// Empty on a random road, whose footprint is in its generated lines.
struct SeenRoads<'a>(Vec<(u64, SeenRoad<'a>)>);

impl<'a> SeenRoads<'a> {
    fn new(batch: &'a Batch) -> Result<Self> {
        let mut out: Vec<(u64, SeenRoad<'a>)> = Vec::new();
        if let BatchRoad::Fixed(road) = &batch.road {
            for v in &batch.vehicles {
                let key = v.tyre_footprint.to_bits();
                if !out.iter().any(|(k, _)| *k == key) {
                    out.push((key, SeenRoad::new(road, v.tyre_footprint)?));
                }
            }
        }
        Ok(SeenRoads(out))
    }

    /// The road as the tyres of `v` see it (a fixed road only).
    fn of(&self, v: &Vehicle) -> &SeenRoad<'a> {
        let key = v.tyre_footprint.to_bits();
        &self
            .0
            .iter()
            .find(|(k, _)| *k == key)
            .expect("every car's footprint has its road")
            .1
    }
}

/// A transient share above this is reported (see [`Batch::stationarity`]).
pub const NONSTATIONARY_SHARE: f64 = 0.01;

/// Records the requested quantities of each lane every `decimate` samples.
struct Recorder {
    quantities: Vec<Quantity>,
    decimate: usize,
    seat: (f64, f64),
    out: Vec<Vec<f64>>,
}

impl<T: Real> Observer<T> for Recorder {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, T>) {
        let Sample {
            k,
            x,
            dx,
            forces,
            w,
            p,
            ..
        } = *s;
        if k % self.decimate != 0 {
            return;
        }
        for (l, out) in self.out.iter_mut().enumerate() {
            for q in &self.quantities {
                match q {
                    Quantity::States => out.extend(x[..N_PLANT].iter().map(|v| v.lane(l))),
                    Quantity::Forces => out.extend(forces.iter().map(|v| v.lane(l))),
                    Quantity::Road => out.extend(w.zr.iter().map(|v| v.lane(l))),
                    Quantity::BodyAccel => {
                        out.extend([dx[1], dx[3], dx[5]].iter().map(|v| v.lane(l)))
                    }
                    Quantity::SuspensionTravel => {
                        out.extend(p.suspension_travel(x).iter().map(|v| v.lane(l)))
                    }
                    Quantity::TyreLoad => out.extend(p.tyre_load(x, w).iter().map(|v| v.lane(l))),
                    Quantity::SeatAccel => out.push(
                        dx[1].lane(l) - self.seat.0 * dx[3].lane(l) + self.seat.1 * dx[5].lane(l),
                    ),
                }
            }
        }
    }
}

/// Several observers fed the same samples.
struct Both<'a, A, B: ?Sized>(&'a mut A, &'a mut B);

impl<T, A: Observer<T>, B: Observer<T> + ?Sized> Observer<T> for Both<'_, A, B> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, T>) {
        self.0.observe(s);
        self.1.observe(s);
    }
}

/// Observes nothing: the second observer of a metrics-only march.
struct Nothing;

impl<T> Observer<T> for Nothing {
    #[inline(always)]
    fn observe(&mut self, _: &Sample<'_, T>) {}
}

/// One lane group's march as a [`crate::simd::Task`], so it runs on the lane type's
/// instruction set.
struct March<'a, 'r, T, O>(
    &'a LaneRun<'r, T, LaneRoad<'r>>,
    &'a mut O,
    Option<&'a AtomicBool>,
);

impl<T: Real, O: Observer<T>> crate::simd::Task for March<'_, '_, T, O> {
    type Output = Result<Vec<Option<Divergence>>>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.0.run(self.1, self.2)
    }
}

/// Where one lane group writes its roads' results: its rows of the batch's output, so a
/// batch of a million roads holds each row once (no per-group vectors gathered afterwards).
struct GroupOut<'a> {
    metrics: &'a mut [[f64; N_METRICS]],
    divergence: &'a mut [Option<Divergence>],
    traces: &'a mut [Vec<f64>],
}

impl Batch {
    /// Checks everything before any work starts, naming the offending parameter.
    pub fn validate(&self) -> Result<()> {
        if self.n_roads == 0 {
            return Err(Error::invalid("n_roads", 0, "at least 1"));
        }
        per_run("car", &self.vehicles, self.n_roads)?;
        per_run("controller", &self.controllers, self.n_roads)?;
        per_run("speed", &self.speeds, self.n_roads)?;
        check_positive("duration", self.duration)?;
        check_positive("dt", self.dt)?;
        check_non_negative("warmup", self.warmup)?;
        if self.dt > self.duration {
            return Err(Error::invalid(
                "dt",
                self.dt,
                format!("a step no longer than duration = {} s", self.duration),
            ));
        }
        if self.decimate == 0 {
            return Err(Error::invalid("decimate", 0, "an integer >= 1"));
        }
        if ![1, 2, 4, 8].contains(&self.lanes) {
            return Err(Error::invalid("lanes", self.lanes, "1, 2, 4 or 8"));
        }
        for &s in &self.speeds {
            check_positive("speed", s)?;
        }
        for v in &self.vehicles {
            v.validate()?;
        }
        if let BatchRoad::Iso8608(road) = &self.road {
            road.validate()?;
        }
        if self.start == Start::Stationary {
            if let BatchRoad::Fixed(AnyRoad::Bump(_) | AnyRoad::Profile(_)) = &self.road {
                return Err(Error::invalid(
                    "start",
                    "\"stationary\"",
                    "start=\"rest\" on a bump or a measured profile: only random, sine and \
                     flat roads have a stationary response",
                ));
            }
        }
        let n = self.n_steps()?;
        // One step check per distinct neighbouring pair: sweeps list runs of equal cars.
        let mut last: Option<(&Vehicle, &Controller)> = None;
        for i in 0..self.vehicles.len().max(self.controllers.len()) {
            let pair = (pick(&self.vehicles, i), pick(&self.controllers, i));
            if last != Some(pair) {
                let stationary = self.start == Start::Stationary;
                pair_checks(pair.0, pair.1, &self.hardware.actuator, self.dt, stationary)?;
                last = Some(pair);
            }
        }
        self.hardware.noise.check_step(self.dt)?;
        if let BatchRoad::Fixed(road) = &self.road {
            // The rule applies to the road as each car's tyres see it, at that car's speed.
            let mut last = None;
            for i in 0..self.vehicles.len().max(self.speeds.len()) {
                let (l, v) = (
                    pick(&self.vehicles, i).tyre_footprint,
                    *pick(&self.speeds, i),
                );
                if last != Some((l.to_bits(), v.to_bits())) {
                    let seen = SeenRoad::new(road, l)?;
                    crate::road::check_resolved(&seen, v, self.dt)?;
                    last = Some((l.to_bits(), v.to_bits()));
                }
            }
        }
        if let BatchRoad::Iso8608(road) = &self.road {
            for &v in &self.speeds {
                crate::road::check_band_resolved(road, v, self.dt)?;
            }
        }
        // Each row is held once: the engine writes it in place, and the binding's numpy array
        // and the caller's DataFrame take that buffer over (no copy); a road's divergence
        // and traces slots are a few words more.
        let row_bytes = (N_METRICS * 8
            + std::mem::size_of::<Option<Divergence>>()
            + std::mem::size_of::<Vec<f64>>()) as u64;
        let rows = (self.n_roads as u64).saturating_mul(row_bytes);
        if let Some(limit) = crate::run::over_available(rows) {
            return Err(Error::TooLarge {
                what: format!("a batch of {} roads' metrics", self.n_roads),
                bytes: rows,
                limit,
                parameter: "n_roads".into(),
                advice: "lower n_roads and run the rest as further batches (first_road=)".into(),
            });
        }
        let width: usize = self.record.iter().map(|q| q.width()).sum();
        if width > 0 {
            let n_rec = n / self.decimate + 1;
            let bytes = (n_rec as u64)
                .saturating_mul(width as u64)
                .saturating_mul(8)
                .saturating_mul(self.n_roads as u64);
            if let Some(limit) = crate::run::over_available(bytes.saturating_add(rows)) {
                return Err(Error::TooLarge {
                    what: format!(
                        "recording {width} values x {n_rec} samples for each of {} roads",
                        self.n_roads
                    ),
                    bytes,
                    limit,
                    parameter: "record".into(),
                    advice: "record fewer quantities or roads, raise decimate or shorten duration"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// Steps per run: warm-up plus duration, rounded up to whole steps.
    pub fn n_steps(&self) -> Result<usize> {
        crate::run::Timing::new(1.0, self.warmup + self.duration, self.dt)?.n_steps()
    }

    fn warmup_steps(&self) -> usize {
        (self.warmup / self.dt).round() as usize
    }

    /// The start of a run of (vehicle, controller): `Auto` is stationary on a random road when
    /// the pair's loop is asymptotically stable, at rest otherwise (per run, so a run's result
    /// never depends on the other runs of its batch).
    pub fn start_of(&self, vehicle: &Vehicle, controller: &Controller) -> Start {
        self.start_given(|| {
            stationary_response(vehicle, controller, &self.hardware.actuator).is_ok()
        })
    }

    /// [`Batch::start_of`] for a pair whose stability `stable()` tells (asked only for `Auto`
    /// on a random road).
    fn start_given(&self, stable: impl FnOnce() -> bool) -> Start {
        match self.start {
            Start::Auto if matches!(self.road, BatchRoad::Iso8608(_)) && stable() => {
                Start::Stationary
            }
            Start::Auto => Start::Rest,
            s => s,
        }
    }

    /// The distinct neighbouring (vehicle, controller) pairs of the batch, in order.
    fn pairs(&self) -> Vec<(&Vehicle, &Controller)> {
        let mut out: Vec<(&Vehicle, &Controller)> = Vec::new();
        for i in 0..self.vehicles.len().max(self.controllers.len()) {
            let pair = (pick(&self.vehicles, i), pick(&self.controllers, i));
            if out.last() != Some(&pair) {
                out.push(pair);
            }
        }
        out
    }

    /// The name of the start the runs resolve to: "rest", "stationary", or "mixed" when the
    /// runs of a sweep differ.
    pub fn resolved_start(&self) -> &'static str {
        let starts: Vec<Start> = self
            .pairs()
            .iter()
            .map(|p| self.start_of(p.0, p.1))
            .collect();
        if starts.iter().all(|&s| s == starts[0]) {
            starts[0].name()
        } else {
            "mixed"
        }
    }

    /// Whether (and why) the statistics of this batch may hold a start-up transient: on a
    /// random road, when the start is at rest, or the loop is not linear (saturation, rate
    /// limit), or sensor noise drives it (the noise-driven part starts at rest). Reports the
    /// pair with the largest [`SlowestMode::transient_share`] above [`NONSTATIONARY_SHARE`].
    pub fn stationarity(&self) -> Result<Option<NonStationary>> {
        if !matches!(self.road, BatchRoad::Iso8608(_)) {
            return Ok(None);
        }
        let act = &self.hardware.actuator;
        let mut worst: Option<NonStationary> = None;
        for pair in self.pairs() {
            let reason: String = if self.start_of(pair.0, pair.1) == Start::Rest {
                "it starts at rest".into()
            } else if let Some(what) = nonlinear_parts(pair.0, act) {
                format!(
                    "the loop is not linear ({what}): it starts from the stationary state of \
                     its linear part"
                )
            } else if self.hardware.noise.is_active() {
                "its sensor-noise response starts at rest".into()
            } else {
                continue;
            };
            let (car, law, device) = crate::linear::linear_part(pair.0, pair.1, act);
            let ss = crate::linear::state_space_with(&car, &law, &device)?;
            let a = nalgebra::DMatrix::from_row_slice(ss.n, ss.n, &ss.a);
            let ev = crate::linear::eigenvalues_of(a)?;
            if let Some(mode) = slowest_mode(&ev) {
                let share = mode.transient_share(self.warmup, self.duration);
                if share > NONSTATIONARY_SHARE && worst.as_ref().is_none_or(|w| share > w.share) {
                    worst = Some(NonStationary {
                        mode,
                        name: crate::linear::mode_name(&ss, &law, &device, (mode.re, mode.im)),
                        share,
                        reason: reason.to_string(),
                    });
                }
            }
        }
        Ok(worst)
    }

    /// The farthest any run drives on a random road, m: the front axle from x = 0 to
    /// `speed * t_end`, the rear from `-wheelbase` (compare with the road's length).
    pub fn distance_driven(&self) -> Result<f64> {
        let t_end = self.n_steps()? as f64 * self.dt;
        Ok((0..self.vehicles.len().max(self.speeds.len()))
            .map(|i| pick(&self.speeds, i) * t_end + pick(&self.vehicles, i).wheelbase())
            .fold(0.0, f64::max))
    }

    /// Whether this batch keeps its roads for the next call ([`kept`]): a small one does.
    fn keeps_roads(&self) -> bool {
        self.n_roads <= kept::KEEP
    }

    /// Generates road i's grid over the stretch its car drives (and its lines into
    /// `lines`); started from rest, the road fades in from x = 0. Returns whether the road is
    /// one of the [`kept`] roads.
    fn fill_profile(
        &self,
        gen: &mut Iso8608Generator,
        road: usize,
        start: Start,
        lines: &mut RoadLines,
        out: &mut TwoTrackProfile,
    ) -> Result<bool> {
        let speed = *pick(&self.speeds, road);
        let car = pick(&self.vehicles, road);
        let wheelbase = car.wheelbase();
        let t_end = self.n_steps()? as f64 * self.dt;
        // A small batch keeps its roads for the next call that drives them (an optimisation
        // loop, a study with common random numbers), and any batch reuses a kept one. The
        // road is generated as the car's tyres see it (its lines times the footprint's sinc).
        let kept = kept::generate_into(
            gen,
            (self.seed, self.first_road + road as u64, car.tyre_footprint),
            (-wheelbase, speed * t_end),
            self.keeps_roads(),
            lines,
            out,
        )?;
        let fade = 0.5 * speed * self.warmup;
        if start == Start::Rest {
            for (i, (l, r)) in out.left.iter_mut().zip(out.right.iter_mut()).enumerate() {
                let x = out.x0 + i as f64 * out.dx;
                let w = if x <= 0.0 {
                    0.0
                } else if x >= fade {
                    break;
                } else {
                    0.5 * (1.0 - (std::f64::consts::PI * x / fade).cos())
                };
                *l *= w;
                *r *= w;
            }
        }
        Ok(kept)
    }

    /// Runs one lane group: roads `ids` (padded with repeats to the lane width), written to
    /// `out` (one entry per road of `ids`).
    fn run_group<T: Real>(
        &self,
        ids: std::ops::Range<usize>,
        seen: &SeenRoads<'_>,
        scratch: &mut Scratch,
        cancel: Option<&AtomicBool>,
        traces: Option<&mut Traces>,
        out: GroupOut<'_>,
    ) -> Result<()> {
        let lanes: Vec<usize> = (0..T::LANES)
            .map(|l| ids.start + l.min(ids.len() - 1))
            .collect();
        let mut x0 = [[0.0; N_STATE]; 8];
        if let Some(mut gen) = scratch.generator.take() {
            scratch
                .profiles
                .resize_with(T::LANES, TwoTrackProfile::default);
            let dx = gen.dx();
            for (l, &road) in lanes.iter().enumerate() {
                if l >= ids.len() {
                    // A padding lane repeats the group's last road: its lane reads that road's
                    // grid (below) and start, not a second copy generated again.
                    x0[l] = x0[ids.len() - 1];
                    continue;
                }
                let (v, c) = (pick(&self.vehicles, road), pick(&self.controllers, road));
                let start = self.start_given(|| scratch.response(v, c, &self.hardware).is_ok());
                let mut lines = std::mem::take(&mut scratch.lines);
                let filled =
                    self.fill_profile(&mut gen, road, start, &mut lines, &mut scratch.profiles[l]);
                let kept_road = matches!(filled, Ok(true));
                let mut filled = filled.map(|_| ());
                if filled.is_ok() && start == Start::Stationary {
                    let speed = *pick(&self.speeds, road);
                    filled = match scratch.response(v, c, &self.hardware) {
                        Ok(resp) => {
                            let wheelbase = v.wheelbase();
                            x0[l] = if kept_road {
                                let index = self.first_road + road as u64;
                                let l = v.tyre_footprint.to_bits();
                                let key = ((*gen.road(), self.seed, index, l), wheelbase.to_bits());
                                let inputs = kept_line_inputs(key, || {
                                    LineInputs::new(&lines, Some(dx), wheelbase)
                                });
                                resp.state_for_inputs(&inputs, speed)
                            } else {
                                resp.state_for_lines(&lines, Some(dx), speed, wheelbase)
                            };
                            Ok(())
                        }
                        Err(e) => Err(e.clone()),
                    };
                }
                scratch.lines = lines;
                if let Err(e) = filled {
                    scratch.generator = Some(gen);
                    return Err(e);
                }
            }
            scratch.generator = Some(gen);
        } else if let (Start::Stationary, BatchRoad::Fixed(AnyRoad::Sine(_))) =
            (self.start, &self.road)
        {
            for (l, &road) in lanes.iter().enumerate() {
                let (v, c) = (pick(&self.vehicles, road), pick(&self.controllers, road));
                let speed = *pick(&self.speeds, road);
                let resp = scratch
                    .response(v, c, &self.hardware)
                    .as_ref()
                    .map_err(|e| e.clone())?;
                // The sine the tyres see (under a footprint: its amplitude times sinc).
                let sine = seen.of(v).sine().expect("a sine road is seen as a sine");
                x0[l] = resp.state_for_sine(sine, speed, v.wheelbase());
            }
        } else if let BatchRoad::Fixed(road @ AnyRoad::Profile(_)) = &self.road {
            // From rest on a measured profile: on the heights under the wheels (see
            // `run::rest_state`), all zero for a profile referenced to its start.
            for (l, &i) in lanes.iter().enumerate() {
                let rest = crate::run::rest_state(pick(&self.vehicles, i), road)?;
                x0[l][..N_PLANT].copy_from_slice(&rest);
            }
        }
        let lane_roads: Vec<LaneRoad> = lanes
            .iter()
            .enumerate()
            .map(|(l, &road)| match &self.road {
                BatchRoad::Iso8608(_) => LaneRoad::Grid(&scratch.profiles[l.min(ids.len() - 1)]),
                BatchRoad::Fixed(_) => LaneRoad::Fixed(seen.of(pick(&self.vehicles, road))),
            })
            .collect();
        let road_refs: Vec<&LaneRoad> = lane_roads.iter().collect();
        let speed: Vec<f64> = lanes.iter().map(|&i| *pick(&self.speeds, i)).collect();
        let wheelbase: Vec<f64> = lanes
            .iter()
            .map(|&i| pick(&self.vehicles, i).wheelbase())
            .collect();
        // One grid index for every lane when they drive the same points the same way.
        let shared = |v: &[f64]| v.iter().all(|x| x.to_bits() == v[0].to_bits());
        let grid = match &self.road {
            BatchRoad::Iso8608(_) if shared(&speed) && shared(&wheelbase) => {
                let grids: Vec<&TwoTrackProfile> = (0..T::LANES)
                    .map(|l| &scratch.profiles[l.min(ids.len() - 1)])
                    .collect();
                scratch.grid.fill(&grids).then_some(&scratch.grid)
            }
            _ => None,
        };
        let loads: Vec<[f64; 4]> = lanes
            .iter()
            .map(|&i| pick(&self.vehicles, i).static_wheel_load(G))
            .collect();
        let settings = MetricSettings::new(self.seat.0, self.seat.1, self.warmup_steps(), self.dt)?;
        let mut metrics = LaneMetrics::<T>::new(settings, &loads)?;
        let mut coeffs = Coeffs::<T>::from_lanes(|l| {
            (
                pick(&self.vehicles, lanes[l]),
                pick(&self.controllers, lanes[l]),
            )
        });
        coeffs.set_actuators(|_| self.hardware.actuator);
        let noise = &self.hardware.noise;
        coeffs.set_inputs(false, noise.is_active());
        let run = LaneRun {
            coeffs,
            roads: &road_refs,
            grid,
            speed: &speed,
            wheelbase: &wheelbase,
            reference: None,
            dt: self.dt,
            n_steps: self.n_steps()?,
            x0: std::array::from_fn(|i| T::from_fn(|l| x0[l][i])),
            noise: noise.is_active().then(|| NoiseSpec {
                std: noise.std,
                bandwidth: noise.bandwidth,
                streams: lanes
                    .iter()
                    .map(|&i| (self.hardware.noise_seed, self.first_road + i as u64))
                    .collect(),
            }),
        };
        let mut rec = Recorder {
            quantities: self.record.clone(),
            decimate: self.decimate,
            seat: self.seat,
            out: vec![Vec::new(); T::LANES],
        };
        // One march per lane type, run where T's instruction set is enabled (crate::simd):
        // the metrics are inlined into it, and whatever else observes (the recorded
        // quantities, a replay's traces, nothing) is one dynamic call per step. A march per
        // observer type was three full copies of the kernel per lane type to compile; the
        // call costs under 1 % of a lane group's step, and only reads the sample.
        let mut nothing = Nothing;
        let extra: &mut dyn Observer<T> = match (traces, self.record.is_empty()) {
            (Some(tr), _) => tr,
            (None, true) => &mut nothing,
            (None, false) => &mut rec,
        };
        let diverged = T::enter(March(&run, &mut Both(&mut metrics, extra), cancel))?;
        let rows = metrics.finish();
        let results = rows.into_iter().zip(diverged).zip(rec.out);
        let slots = out.metrics.iter_mut().zip(out.divergence.iter_mut());
        for (((m, d), t), ((row, div), tr)) in slots.zip(out.traces.iter_mut()).zip(results) {
            (*m, *d, *t) = (row, div, tr);
        }
        Ok(())
    }

    /// A scratch for this batch's road model: a spare one when a finished call left one.
    fn scratch(&self) -> Result<Pooled> {
        let road = match &self.road {
            BatchRoad::Iso8608(road) => Some(road),
            BatchRoad::Fixed(_) => None,
        };
        let matches = |s: &Scratch| s.generator.as_ref().map(|g| g.road()) == road;
        let spare = {
            let mut spare = SPARE.lock().unwrap_or_else(|e| e.into_inner());
            spare.iter().rposition(matches).map(|i| spare.remove(i))
        };
        if let Some(s) = spare {
            SCRATCH_HITS.fetch_add(1, Ordering::Relaxed);
            return Ok(Pooled(Some(s)));
        }
        Ok(Pooled(Some(Scratch {
            generator: road.map(|r| Iso8608Generator::new(*r)).transpose()?,
            lines: RoadLines::default(),
            profiles: Vec::new(),
            grid: LaneGrid::default(),
            response: None,
        })))
    }

    /// Runs every lane group of `T::LANES` roads into `out`'s preallocated rows, in
    /// parallel on the current pool; the first failing group (in road order) is the error.
    fn run_lanes<T: Real>(
        &self,
        out: &mut BatchOutput,
        progress: &AtomicUsize,
        cancel: &AtomicBool,
        here: bool,
    ) -> Result<()> {
        let seen = SeenRoads::new(self)?;
        let seen = &seen;
        let l = T::LANES;
        let groups = out
            .metrics
            .chunks_mut(l)
            .zip(out.divergence.chunks_mut(l))
            .zip(out.traces.chunks_mut(l));
        let group_out = |((metrics, divergence), traces)| GroupOut {
            metrics,
            divergence,
            traces,
        };
        let n = self.n_roads;
        if here || n <= l {
            // One lane group, or one thread asked for: the groups in road order on this
            // thread, without waking (or waiting for) any pool.
            let mut scratch = self.scratch()?;
            for (g, slots) in groups.enumerate() {
                if cancel.load(Ordering::Relaxed) {
                    return Err(Error::Cancelled);
                }
                let ids = g * l..(g * l + l).min(n);
                let count = ids.len();
                self.run_group::<T>(
                    ids,
                    seen,
                    &mut scratch,
                    Some(cancel),
                    None,
                    group_out(slots),
                )?;
                progress.fetch_add(count, Ordering::Relaxed);
            }
            return Ok(());
        }
        let per_group: Vec<Result<()>> = groups
            .collect::<Vec<_>>()
            .into_par_iter()
            .enumerate()
            .map_init(
                || self.scratch(),
                |scratch, (g, slots)| {
                    if cancel.load(Ordering::Relaxed) {
                        return Err(Error::Cancelled);
                    }
                    let scratch = scratch.as_mut().map_err(|e| e.clone())?;
                    let ids = g * l..(g * l + l).min(n);
                    let count = ids.len();
                    let r = self.run_group::<T>(
                        ids,
                        seen,
                        scratch,
                        Some(cancel),
                        None,
                        group_out(slots),
                    );
                    progress.fetch_add(count, Ordering::Relaxed);
                    r
                },
            )
            .collect();
        per_group.into_iter().collect()
    }

    /// Runs the whole batch on the current rayon pool. `progress` counts finished roads;
    /// setting `cancel` stops it within one lane group's 256 steps.
    pub fn run(&self, progress: &AtomicUsize, cancel: &AtomicBool) -> Result<BatchOutput> {
        self.run_in(progress, cancel, false)
    }

    /// [`Batch::run`] on the calling thread alone (`here`), or on the current rayon pool.
    fn run_in(
        &self,
        progress: &AtomicUsize,
        cancel: &AtomicBool,
        here: bool,
    ) -> Result<BatchOutput> {
        self.validate()?;
        // The lane type of (lanes, SIMD path): results are the same bits on every path.
        use crate::simd::Simd;
        #[cfg(target_arch = "x86_64")]
        use crate::simd::{Avx2x4, Avx512x8};
        let simd = crate::simd::active()?;
        // A batch of fewer roads than a lane group runs on the narrowest lanes that hold
        // them, so a one-road call does not march seven padding copies (the same bits: the
        // lane width never changes a road's result).
        let lanes = self.lanes.min(self.n_roads.next_power_of_two());
        // `lanes` is the widest vector a path may use: each path has one vector type (SSE2
        // two doubles, AVX2 four, AVX-512 eight), because every lane type is one more full
        // copy of the kernel to compile, and a vector of several registers (AVX2 x8, SSE2 x4
        // or x8) measured no faster than one register (BENCHMARKS.md).
        let n = self.n_steps()?;
        let mut out = BatchOutput {
            metrics: vec![[0.0; N_METRICS]; self.n_roads],
            divergence: vec![None; self.n_roads],
            traces: vec![Vec::new(); self.n_roads],
            record_width: self.record.iter().map(|q| q.width()).sum(),
            n_record: if self.record.is_empty() {
                0
            } else {
                n / self.decimate + 1
            },
        };
        let o = &mut out;
        match (lanes, simd) {
            (1, _) => self.run_lanes::<f64>(o, progress, cancel, here)?,
            #[cfg(target_arch = "x86_64")]
            (4, Simd::Avx2 | Simd::Avx512) | (8, Simd::Avx2) => {
                self.run_lanes::<Avx2x4>(o, progress, cancel, here)?
            }
            #[cfg(target_arch = "x86_64")]
            (8, Simd::Avx512) => self.run_lanes::<Avx512x8>(o, progress, cancel, here)?,
            #[cfg(not(target_arch = "x86_64"))]
            (4 | 8, _) => self.run_lanes::<crate::lanes::f64x4>(o, progress, cancel, here)?,
            _ => self.run_lanes::<f64x2>(o, progress, cancel, here)?,
        };
        Ok(out)
    }

    /// Road `i` again with every sample kept; its metrics row is bit-identical to row `i` of
    /// [`Batch::run`]. A diverged road returns its traces up to the divergence.
    pub fn replay(&self, i: usize) -> Result<(Traces, [f64; N_METRICS], Option<Divergence>)> {
        self.validate()?;
        if i >= self.n_roads {
            return Err(Error::invalid(
                "road",
                i,
                format!("a road number in 0..{}", self.n_roads),
            ));
        }
        let n = self.n_steps()?;
        let mut traces = Traces::with_capacity(n + 1)?;
        let mut scratch = self.scratch()?;
        let (mut row, mut div) = ([0.0; N_METRICS], None);
        let slots = GroupOut {
            metrics: std::slice::from_mut(&mut row),
            divergence: std::slice::from_mut(&mut div),
            traces: &mut [Vec::new()],
        };
        let seen = SeenRoads::new(self)?;
        self.run_group::<f64>(
            i..i + 1,
            &seen,
            &mut scratch,
            None,
            Some(&mut traces),
            slots,
        )?;
        Ok((traces, row, div))
    }
}

/// Runs `batch` on a rayon pool of `threads` threads (all cores, or `RAYON_NUM_THREADS`, when
/// `None`); one thread is the calling thread itself.
///
/// Safe in a forked child (a `fork`-started process pool): a child inherits a parent's pools
/// without their threads, and waiting on one would hang, so pools are kept per process id and
/// rayon's global pool is never used. One thread asks for no pool at all. (The engine's memo
/// caches and kept roads are plain data, valid in the child; their locks are held only inside
/// a call, so a fork from a thread not inside a batch finds them free.)
pub fn run_on_threads(
    batch: &Batch,
    threads: Option<usize>,
    progress: &AtomicUsize,
    cancel: &AtomicBool,
) -> Result<BatchOutput> {
    match threads {
        Some(0) => Err(Error::invalid("threads", 0, "None or an integer >= 1")),
        Some(1) => batch.run_in(progress, cancel, true),
        n => pool(n.unwrap_or(0))?.install(|| batch.run_in(progress, cancel, false)),
    }
}

/// This process's rayon pool of `n` threads (0: rayon's default count), built on first use.
/// One pool per (process, thread count): building one costs a thread spawn per worker, which a
/// small batch would pay on every call. A parent's pools stay in the list, never used or
/// dropped, in a forked child (their threads do not exist there).
fn pool(n: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    type Pools = Vec<(u32, usize, std::sync::Arc<rayon::ThreadPool>)>;
    static POOLS: Mutex<Pools> = Mutex::new(Vec::new());
    let pid = std::process::id();
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, _, p)) = pools.iter().find(|(id, k, _)| *id == pid && *k == n) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Error::invalid("threads", n, format!("a pool rayon can build ({e})")))?;
    let p = std::sync::Arc::new(p);
    pools.push((pid, n, p.clone()));
    Ok(p)
}
