//! Per-road metrics streamed while simulating: no trace is kept. Accumulators run on a whole
//! lane of roads at once (`T: Real`), so they vectorise with the dynamics.
//!
//! Every statistic covers the samples from the end of the warm-up (`warmup_steps`) to the end
//! of the run; the ISO 2631 weighting filters run from t = 0, from rest (their start-up
//! transient passes in the warm-up) or, for a run that starts stationary, from their own
//! stationary state under the same road lines ([`FilterStart`]), so that no warm-up is needed.
//!
//! Physical-limit columns (after the saturation ones, so earlier indices never move):
//! `liftoff_fraction_*` is the share of measured samples in which a corner's total tyre force
//! `W_i + dynamic` is <= 0 (a unilateral tyre: the wheel in the air; a linear one: the tyre
//! pulling, i.e. outside the model's validity); `liftoff_events_*` counts contact -> airborne
//! transitions between consecutive samples whose airborne sample is measured (a flight begun
//! in the warm-up is not counted); `bump_stop_fraction_*` is the share of measured samples
//! with `|d_i|` past the travel limit (0 for a car without one).
//!
//! Damper columns (after those): `damper_power_*` is the mean power the corner's dampers
//! dissipate, W, `F(v_i) v_i` of its passive curve plus, with a semi-active damper, its
//! `-f_i v_i` (both >= 0 at every sample); `clip_fraction_*` is the share of measured samples
//! whose force demand lay outside what the semi-active damper could produce at that instant,
//! the band between `-c_min v_i` and `-c_max v_i` (0 without one; a force actuator's limit is
//! `saturation_fraction_*`).

use crate::comfort::stationary::{FilterPlan, FilterStates};
use crate::comfort::{
    ComfortMetrics, LaneFilter, LaneVibrationStats, Weighting, WeightingFilter, COMFORT_BAND_EDGES,
    K_PITCH, K_ROLL,
};
use crate::error::{check_finite, Result};
use crate::march::observe::{Observer, Sample};
use crate::simd::Real;

/// Corner names in the engine's order (front left, front right, rear left, rear right): every
/// per-corner array and column suffix follows it.
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];
const BODY: [&str; 6] = [
    "heave",
    "pitch",
    "roll",
    "heave_accel",
    "pitch_accel",
    "roll_accel",
];

/// A group of metric columns streamed together: a batch streams only the groups its columns
/// need ([`MetricGroups::of_columns`]). Each column's group is [`column_group`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MetricGroup {
    /// RMS and peak of heave, pitch, roll and their accelerations.
    Body,
    /// RMS and peak of each corner's travel, dynamic tyre load and actuator force, the
    /// tyre-load ratios and the largest force.
    Corners,
    /// The actuators' mean and peak power, per corner and in total.
    Power,
    /// The ISO 2631-1 columns: the weighting filters and the seat's running statistics.
    Comfort,
    /// Time at the actuator's force limit: fractions, the longest run, events.
    Saturation,
    /// Lift-off and bump stops.
    Limits,
    /// The dampers' dissipated power and a semi-active damper's clipped share.
    Dampers,
}

impl MetricGroup {
    /// Every group, in row order of their first column.
    pub const ALL: [MetricGroup; 7] = [
        MetricGroup::Body,
        MetricGroup::Corners,
        MetricGroup::Power,
        MetricGroup::Comfort,
        MetricGroup::Saturation,
        MetricGroup::Limits,
        MetricGroup::Dampers,
    ];

    /// The group's name, as errors and `build_info` spell it.
    pub fn name(self) -> &'static str {
        match self {
            MetricGroup::Body => "body",
            MetricGroup::Corners => "corners",
            MetricGroup::Power => "power",
            MetricGroup::Comfort => "comfort",
            MetricGroup::Saturation => "saturation",
            MetricGroup::Limits => "limits",
            MetricGroup::Dampers => "dampers",
        }
    }
}

/// A set of [`MetricGroup`]s. [`MetricGroup::Limits`] is in every set: its lift-off fraction
/// is how a batch knows its linear tyres pulled (the model left its validity), whatever
/// columns it shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MetricGroups(u8);

impl MetricGroups {
    /// Every group: the full row.
    pub const ALL: MetricGroups = MetricGroups(0x7f);
    /// The groups streamed whatever is asked for.
    pub const ALWAYS: MetricGroups = MetricGroups(1 << MetricGroup::Limits as u8);

    /// Whether `g` is streamed.
    #[inline(always)]
    pub fn has(self, g: MetricGroup) -> bool {
        self.0 & (1 << g as u8) != 0
    }

    /// This set and `g`.
    pub fn with(self, g: MetricGroup) -> Self {
        MetricGroups(self.0 | 1 << g as u8)
    }

    /// The groups that the columns `names` (names of [`metric_names`]) need, and
    /// [`Self::ALWAYS`]. An error naming `metrics` for a name that is no column.
    pub fn of_columns<S: AsRef<str>>(names: &[S]) -> Result<Self> {
        let mut g = MetricGroups::ALWAYS;
        for i in column_indices(names)? {
            g = g.with(column_group(i));
        }
        Ok(g)
    }

    /// The groups' names, in [`MetricGroup::ALL`]'s order.
    pub fn names(self) -> Vec<&'static str> {
        MetricGroup::ALL
            .iter()
            .filter(|&&g| self.has(g))
            .map(|g| g.name())
            .collect()
    }
}

/// The group of each column of a metrics row, in row order: runs of (group, columns).
const COLUMN_SPANS: [(MetricGroup, usize); 9] = [
    (MetricGroup::Body, 12),
    (MetricGroup::Corners, 28),
    (MetricGroup::Power, 8),
    (MetricGroup::Corners, 1),
    (MetricGroup::Power, 2),
    (MetricGroup::Comfort, 10),
    (MetricGroup::Saturation, 12),
    (MetricGroup::Limits, 12),
    (MetricGroup::Dampers, 8),
];

const COLUMN_GROUPS: [MetricGroup; N_METRICS] = {
    let mut out = [MetricGroup::Body; N_METRICS];
    let (mut span, mut i) = (0, 0);
    while span < COLUMN_SPANS.len() {
        let (g, n) = COLUMN_SPANS[span];
        let mut j = 0;
        while j < n {
            out[i] = g;
            i += 1;
            j += 1;
        }
        span += 1;
    }
    assert!(i == N_METRICS, "the spans cover the row");
    out
};

/// Where each of `names` is in a metrics row; an error naming `metrics` for a name that is no
/// column.
fn column_indices<S: AsRef<str>>(names: &[S]) -> Result<Vec<usize>> {
    let all = metric_names();
    names
        .iter()
        .map(|n| {
            let n = n.as_ref();
            all.iter().position(|m| m == n).ok_or_else(|| {
                crate::error::Error::invalid(
                    "metrics",
                    format!("{n:?}"),
                    "names of metric columns (damperx.metric_names())",
                )
            })
        })
        .collect()
}

/// The columns `names` (names of [`metric_names`]) of every row, row by row, and how many
/// there are per row. An error naming `metrics` for a name that is no column.
pub fn select_columns<S: AsRef<str>>(
    rows: &[[f64; N_METRICS]],
    names: &[S],
) -> Result<(Vec<f64>, usize)> {
    let idx = column_indices(names)?;
    let flat = rows
        .iter()
        .flat_map(|r| idx.iter().map(move |&i| r[i]))
        .collect();
    Ok((flat, idx.len()))
}

/// The group of column `i` of a metrics row (`i < N_METRICS`).
pub fn column_group(i: usize) -> MetricGroup {
    COLUMN_GROUPS[i]
}

/// Where comfort is read, from when, and which groups of columns are streamed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSettings {
    /// Seat position ahead of the CG, m.
    pub seat_x: f64,
    /// Seat position to the left of the CG, m.
    pub seat_y: f64,
    /// First sample included in the statistics.
    pub warmup_steps: usize,
    /// Sample interval, s.
    pub dt: f64,
    /// The groups streamed; the columns of the others are NaN.
    pub groups: MetricGroups,
}

/// Where the comfort filters start: each filter's `(s1, s2)` per section at sample 0. The
/// seat's filters take `heave - seat_x pitch + seat_y roll`; being linear, their states are
/// kept per body acceleration (driving the filter alone) and combined for any seat.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FilterStart {
    /// `Wk` under the heave, the pitch and the roll acceleration alone.
    pub wk: [Vec<[f64; 2]>; 3],
    /// `Wf` likewise.
    pub wf: [Vec<[f64; 2]>; 3],
    /// `We` on the pitch and on the roll acceleration.
    pub we_pitch: Vec<[f64; 2]>,
    pub we_roll: Vec<[f64; 2]>,
}

impl FilterStart {
    /// The filters to start for runs sampled every `dt` (s), in the channel order
    /// [`Self::from_states`] reads: `Wk` under each of the heave, pitch and roll accelerations,
    /// `Wf` likewise, `We` under the pitch and the roll acceleration.
    pub fn plan(dt: f64) -> Result<FilterPlan> {
        let design = |w| WeightingFilter::new(w, dt);
        let (wk, we, wf) = (
            design(Weighting::Wk)?,
            design(Weighting::We)?,
            design(Weighting::Wf)?,
        );
        let axis = |j: usize| std::array::from_fn(|i| if i == j { 1.0 } else { 0.0 });
        let mut channels: Vec<(usize, [f64; 3])> = Vec::with_capacity(8);
        for filter in [0, 2] {
            channels.extend((0..3).map(|j| (filter, axis(j))));
        }
        channels.extend([(1, axis(1)), (1, axis(2))]);
        Ok(FilterPlan::new(&[&wk, &we, &wf], channels))
    }

    /// The start from the states of [`Self::plan`]'s channels (per channel, per section).
    pub fn from_states(states: FilterStates) -> Self {
        let mut it = states.into_iter();
        let mut next = || it.next().expect("the plan's eight channels");
        FilterStart {
            wk: [next(), next(), next()],
            wf: [next(), next(), next()],
            we_pitch: next(),
            we_roll: next(),
        }
    }

    /// Values in [`Self::to_flat`]'s order.
    pub const FLAT_LEN: usize = 2 * (3 * 4 + 3 * 4 + 3 + 3);

    /// Every state in one list: `wk` (heave, pitch, roll; section by section, s1 then s2),
    /// `wf` likewise, `we_pitch`, `we_roll`.
    pub fn to_flat(&self) -> Vec<f64> {
        let parts = self.wk.iter().chain(&self.wf);
        let parts = parts.chain([&self.we_pitch, &self.we_roll]);
        parts.flat_map(|p| p.iter().flatten().copied()).collect()
    }

    /// The inverse of [`Self::to_flat`]; an error naming `filter_start` unless `v` has
    /// [`Self::FLAT_LEN`] finite values.
    pub fn from_flat(v: &[f64]) -> Result<Self> {
        if v.len() != Self::FLAT_LEN || v.iter().any(|x| !x.is_finite()) {
            return Err(crate::error::Error::invalid(
                "filter_start",
                format!("{} values", v.len()),
                format!("{} finite values (FilterStart::to_flat)", Self::FLAT_LEN),
            ));
        }
        let mut it = v.chunks_exact(2).map(|c| [c[0], c[1]]);
        let mut take = |n: usize| -> Vec<[f64; 2]> { it.by_ref().take(n).collect() };
        let wk = [take(4), take(4), take(4)];
        let wf = [take(4), take(4), take(4)];
        Ok(FilterStart {
            wk,
            wf,
            we_pitch: take(3),
            we_roll: take(3),
        })
    }

    /// A seat filter's states (`which`: [`Self::wk`] or [`Self::wf`]) for the seat at
    /// (`seat_x`, `seat_y`) m.
    fn seat(which: &[Vec<[f64; 2]>; 3], seat_x: f64, seat_y: f64) -> Vec<[f64; 2]> {
        let [h, p, r] = which;
        h.iter()
            .zip(p)
            .zip(r)
            .map(|((h, p), r)| [0, 1].map(|j| h[j] - seat_x * p[j] + seat_y * r[j]))
            .collect()
    }
}

/// The driver's seat of a left-hand-drive saloon: 0.2 m ahead of the CG, 0.37 m to the left.
pub const DEFAULT_SEAT: (f64, f64) = (0.2, 0.37);

impl MetricSettings {
    pub fn new(seat_x: f64, seat_y: f64, warmup_steps: usize, dt: f64) -> Result<Self> {
        check_finite("seat_x", seat_x)?;
        check_finite("seat_y", seat_y)?;
        Ok(MetricSettings {
            seat_x,
            seat_y,
            warmup_steps,
            dt,
            groups: MetricGroups::ALL,
        })
    }

    /// These settings streaming only `groups` (and [`MetricGroups::ALWAYS`]).
    pub fn with_groups(self, groups: MetricGroups) -> Self {
        MetricSettings {
            groups: MetricGroups(groups.0 | MetricGroups::ALWAYS.0),
            ..self
        }
    }
}

/// Column names of a metrics row, in order. Units: m, rad, m/s^2, rad/s^2, N, W; `*_ratio` is
/// RMS dynamic tyre load over static wheel load; comfort values are ISO 2631-1 (m/s^2, VDV in
/// m/s^1.75, MSDV in m/s^1.5); `*_fraction` are shares of the measured samples (1),
/// `*_events` counts.
pub fn metric_names() -> Vec<String> {
    let mut v = Vec::with_capacity(N_METRICS);
    for b in BODY {
        v.push(format!("{b}_rms"));
        v.push(format!("{b}_peak"));
    }
    for q in ["travel", "tyre_load", "force"] {
        for c in CORNERS {
            v.push(format!("{q}_rms_{c}"));
            v.push(format!("{q}_peak_{c}"));
        }
    }
    for c in CORNERS {
        v.push(format!("tyre_load_ratio_{c}"));
    }
    for c in CORNERS {
        v.push(format!("power_mean_{c}"));
        v.push(format!("power_peak_{c}"));
    }
    for s in ["force_peak", "power_mean", "power_peak"]
        .iter()
        .chain(COMFORT_COLUMNS.iter())
    {
        v.push(s.to_string());
    }
    for q in [
        "saturation_fraction",
        "saturation_longest",
        "saturation_events",
    ] {
        for c in CORNERS {
            v.push(format!("{q}_{c}"));
        }
    }
    for q in LIMIT_COLUMNS.iter().chain(DAMPER_COLUMNS.iter()) {
        for c in CORNERS {
            v.push(format!("{q}_{c}"));
        }
    }
    debug_assert_eq!(v.len(), N_METRICS);
    v
}

/// Per-corner physical-limit columns, in row order (see the module docs).
pub const LIMIT_COLUMNS: [&str; 3] = ["liftoff_fraction", "liftoff_events", "bump_stop_fraction"];

/// Per-corner damper columns, in row order (see the module docs).
pub const DAMPER_COLUMNS: [&str; 2] = ["damper_power", "clip_fraction"];

/// Unit of each metric column stem (a per-corner column is its stem plus `_fl` .. `_rr`), SI,
/// `"1"` for dimensionless quantities (ratios, fractions, counts, the comfort band index).
/// pitch_aw and roll_aw are We-weighted angular accelerations; vibration_total carries
/// K_PITCH and K_ROLL (m/rad) and so is m/s^2.
const METRIC_UNITS: &[(&str, &str)] = &[
    ("heave_rms", "m"),
    ("heave_peak", "m"),
    ("pitch_rms", "rad"),
    ("pitch_peak", "rad"),
    ("roll_rms", "rad"),
    ("roll_peak", "rad"),
    ("heave_accel_rms", "m/s^2"),
    ("heave_accel_peak", "m/s^2"),
    ("pitch_accel_rms", "rad/s^2"),
    ("pitch_accel_peak", "rad/s^2"),
    ("roll_accel_rms", "rad/s^2"),
    ("roll_accel_peak", "rad/s^2"),
    ("travel_rms", "m"),
    ("travel_peak", "m"),
    ("tyre_load_rms", "N"),
    ("tyre_load_peak", "N"),
    ("tyre_load_ratio", "1"),
    ("force_rms", "N"),
    ("force_peak", "N"),
    ("power_mean", "W"),
    ("power_peak", "W"),
    ("seat_aw", "m/s^2"),
    ("seat_vdv", "m/s^1.75"),
    ("seat_mtvv", "m/s^2"),
    ("seat_crest_factor", "1"),
    ("seat_peak", "m/s^2"),
    ("pitch_aw", "rad/s^2"),
    ("roll_aw", "rad/s^2"),
    ("vibration_total", "m/s^2"),
    ("msdv", "m/s^1.5"),
    ("comfort_level", "1"),
    ("saturation_fraction", "1"),
    ("saturation_longest", "s"),
    ("saturation_events", "1"),
    ("liftoff_fraction", "1"),
    ("liftoff_events", "1"),
    ("bump_stop_fraction", "1"),
    ("damper_power", "W"),
    ("clip_fraction", "1"),
];

/// Unit of the metric column `name` (exactly a name of [`metric_names`]), or None for a name
/// that is not a column, or a column added without a unit (a test walks every column).
pub fn metric_unit(name: &str) -> Option<&'static str> {
    if !metric_names().iter().any(|n| n == name) {
        return None;
    }
    let unit = |key: &str| {
        METRIC_UNITS
            .iter()
            .find(|(s, _)| *s == key)
            .map(|(_, u)| *u)
    };
    unit(name).or_else(|| {
        CORNERS
            .iter()
            .find_map(|c| name.strip_suffix(&format!("_{c}")[..]))
            .and_then(unit)
    })
}

/// Number of metric columns.
pub const N_METRICS: usize = 12 + 24 + 4 + 8 + 13 + 12 + 12 + 8;

/// Comfort reaction labels of ISO 2631-1 Annex C, indexed by the `comfort_level` column.
pub use crate::comfort::COMFORT_LABELS;

/// Index into [`COMFORT_LABELS`] for a vibration total value (NaN for a non-finite one).
pub fn comfort_level(a_v: f64) -> f64 {
    crate::comfort::comfort_band(a_v).map_or(f64::NAN, |i| i as f64)
}

/// Band edges (m/s^2) between consecutive comfort levels.
pub const COMFORT_EDGES: [f64; 5] = COMFORT_BAND_EDGES;

/// Streaming accumulators for a lane of roads.
pub struct LaneMetrics<T: Real> {
    settings: MetricSettings,
    seat_x: T,
    seat_y: T,
    inv_static: [T; 4],
    /// `-W_i`: a wheel is airborne (or its linear tyre pulls) where its dynamic tyre load is
    /// at or below this.
    neg_static: [T; 4],
    n: usize,
    body_sq: [T; 6],
    body_peak: [T; 6],
    corner_sq: [[T; 4]; 3],
    corner_peak: [[T; 4]; 3],
    power_sum: [T; 4],
    power_peak: [T; 4],
    total_power_sum: T,
    total_power_peak: T,
    wk: LaneFilter<T, 4>,
    we_pitch: LaneFilter<T, 3>,
    we_roll: LaneFilter<T, 3>,
    wf: LaneFilter<T, 4>,
    pitch_w_sq: T,
    roll_w_sq: T,
    wf_sq: T,
    seat: LaneVibrationStats<T>,
    /// Saturation bookkeeping per corner: samples at the limit, the current and the longest run
    /// of consecutive such samples, and the number of runs (events).
    sat_count: [T; 4],
    sat_run: [T; 4],
    sat_longest: [T; 4],
    sat_events: [T; 4],
    /// Lift-off bookkeeping per corner: measured airborne samples, transitions into the air,
    /// and whether the previous sample (measured or not) was airborne (1) or not (0).
    air_count: [T; 4],
    air_events: [T; 4],
    air_prev: [T; 4],
    /// Measured samples past the travel limit, per corner.
    stop_count: [T; 4],
    /// Sum of the dampers' dissipated power per corner, W, and the measured samples whose
    /// demand a semi-active damper could not meet.
    damper_power_sum: [T; 4],
    clip_count: [T; 4],
}

impl<T: Real> LaneMetrics<T> {
    /// `static_load[l]` is lane l's static wheel load per corner, N; lane l's comfort filters
    /// start in `start[l]` (at rest for `None` or a lane past its end).
    pub fn new(
        settings: MetricSettings,
        static_load: &[[f64; 4]],
        start: &[Option<&FilterStart>],
    ) -> Result<Self> {
        let dt = settings.dt;
        let design = |w| WeightingFilter::new(w, dt);
        let (wk, we, wf) = (
            design(Weighting::Wk)?,
            design(Weighting::We)?,
            design(Weighting::Wf)?,
        );
        let rest: Vec<[f64; 2]> = vec![[0.0; 2]; 4];
        let (sx, sy) = (settings.seat_x, settings.seat_y);
        let lane_start = |l: usize| start.get(l).copied().flatten();
        let seat_states = |pick: fn(&FilterStart) -> &[Vec<[f64; 2]>; 3]| -> Vec<Vec<[f64; 2]>> {
            (0..T::LANES)
                .map(|l| lane_start(l).map_or(rest.clone(), |f| FilterStart::seat(pick(f), sx, sy)))
                .collect()
        };
        let (seat_wk, seat_wf) = (seat_states(|f| &f.wk), seat_states(|f| &f.wf));
        let states = |pick: fn(&FilterStart) -> &Vec<[f64; 2]>| -> Vec<&[[f64; 2]]> {
            (0..T::LANES)
                .map(|l| lane_start(l).map_or(&rest[..], |f| &pick(f)[..]))
                .collect()
        };
        fn slices(v: &[Vec<[f64; 2]>]) -> Vec<&[[f64; 2]]> {
            v.iter().map(|s| &s[..]).collect()
        }
        let lane4 = |f: &WeightingFilter, s: Vec<&[[f64; 2]]>| {
            LaneFilter::<T, 4>::from_filter(f)
                .expect("Wk and Wf have four sections")
                .with_states(&s)
        };
        let lane3 = |f: &WeightingFilter, s: Vec<&[[f64; 2]]>| {
            LaneFilter::<T, 3>::from_filter(f)
                .expect("We has three sections")
                .with_states(&s)
        };
        let z = T::splat(0.0);
        Ok(LaneMetrics {
            settings,
            seat_x: T::splat(settings.seat_x),
            seat_y: T::splat(settings.seat_y),
            inv_static: std::array::from_fn(|c| T::from_fn(|l| 1.0 / static_load[l][c])),
            neg_static: std::array::from_fn(|c| T::from_fn(|l| -static_load[l][c])),
            n: 0,
            body_sq: [z; 6],
            body_peak: [z; 6],
            corner_sq: [[z; 4]; 3],
            corner_peak: [[z; 4]; 3],
            power_sum: [z; 4],
            power_peak: [z; 4],
            total_power_sum: z,
            total_power_peak: z,
            wk: lane4(&wk, slices(&seat_wk)),
            we_pitch: lane3(&we, states(|f| &f.we_pitch)),
            we_roll: lane3(&we, states(|f| &f.we_roll)),
            wf: lane4(&wf, slices(&seat_wf)),
            pitch_w_sq: z,
            roll_w_sq: z,
            wf_sq: z,
            seat: LaneVibrationStats::new(dt)?,
            sat_count: [z; 4],
            sat_run: [z; 4],
            sat_longest: [z; 4],
            sat_events: [z; 4],
            air_count: [z; 4],
            air_events: [z; 4],
            air_prev: [z; 4],
            stop_count: [z; 4],
            damper_power_sum: [z; 4],
            clip_count: [z; 4],
        })
    }

    /// The comfort part of sample `k`: the weighting filters always step (they run from
    /// t = 0), the accumulators and the sample count only from `warmup_steps` on. Returns
    /// whether the sample counts. `heave`, `pitch`, `roll` are the body accelerations at the
    /// CG (m/s^2, rad/s^2).
    #[inline(always)]
    fn comfort_sample(&mut self, k: usize, heave: T, pitch: T, roll: T) -> bool {
        if !self.settings.groups.has(MetricGroup::Comfort) {
            let measured = k >= self.settings.warmup_steps;
            self.n += measured as usize;
            return measured;
        }
        let seat = heave - self.seat_x * pitch + self.seat_y * roll;
        let seat_w = self.wk.step(seat);
        let pitch_w = self.we_pitch.step(pitch);
        let roll_w = self.we_roll.step(roll);
        let seat_f = self.wf.step(seat);
        if k < self.settings.warmup_steps {
            return false;
        }
        self.n += 1;
        self.pitch_w_sq = self.pitch_w_sq + pitch_w * pitch_w;
        self.roll_w_sq = self.roll_w_sq + roll_w * roll_w;
        self.wf_sq = self.wf_sq + seat_f * seat_f;
        self.seat.push(seat_w);
        true
    }

    /// One row of metrics per lane.
    pub fn finish(&self) -> Vec<[f64; N_METRICS]> {
        let n = self.n.max(1) as f64;
        let rms = |s: &T, l: usize| (s.lane(l) / n).sqrt();
        (0..T::LANES)
            .map(|l| {
                let mut row = [0.0; N_METRICS];
                let mut k = 0;
                let mut put = |v: f64| {
                    row[k] = v;
                    k += 1;
                };
                for b in 0..6 {
                    put(rms(&self.body_sq[b], l));
                    put(self.body_peak[b].lane(l));
                }
                for q in 0..3 {
                    for c in 0..4 {
                        put(rms(&self.corner_sq[q][c], l));
                        put(self.corner_peak[q][c].lane(l));
                    }
                }
                for c in 0..4 {
                    put(rms(&self.corner_sq[1][c], l) * self.inv_static[c].lane(l));
                }
                for c in 0..4 {
                    put(self.power_sum[c].lane(l) / n);
                    put(self.power_peak[c].lane(l));
                }
                let force_peak = (0..4)
                    .map(|c| self.corner_peak[2][c].lane(l))
                    .fold(0.0, f64::max);
                put(force_peak);
                put(self.total_power_sum.lane(l) / n);
                put(self.total_power_peak.lane(l));
                let seat: ComfortMetrics = self.seat.finish(l);
                put(seat.aw_rms);
                put(seat.vdv);
                put(seat.mtvv);
                put(seat.crest_factor);
                put(seat.peak);
                let pitch_aw = rms(&self.pitch_w_sq, l);
                let roll_aw = rms(&self.roll_w_sq, l);
                put(pitch_aw);
                put(roll_aw);
                let a_v = crate::comfort::vibration_total_value(&[
                    (1.0, seat.aw_rms),
                    (K_PITCH, pitch_aw),
                    (K_ROLL, roll_aw),
                ]);
                put(a_v);
                put((self.wf_sq.lane(l) * self.settings.dt).sqrt());
                put(comfort_level(a_v));
                for c in 0..4 {
                    put(self.sat_count[c].lane(l) / n);
                }
                for c in 0..4 {
                    put(self.sat_longest[c].lane(l) * self.settings.dt);
                }
                for c in 0..4 {
                    put(self.sat_events[c].lane(l));
                }
                for c in 0..4 {
                    put(self.air_count[c].lane(l) / n);
                }
                for c in 0..4 {
                    put(self.air_events[c].lane(l));
                }
                for c in 0..4 {
                    put(self.stop_count[c].lane(l) / n);
                }
                for c in 0..4 {
                    put(self.damper_power_sum[c].lane(l) / n);
                }
                for c in 0..4 {
                    put(self.clip_count[c].lane(l) / n);
                }
                let groups = self.settings.groups;
                if groups != MetricGroups::ALL {
                    for (v, g) in row.iter_mut().zip(COLUMN_GROUPS) {
                        if !groups.has(g) {
                            *v = f64::NAN;
                        }
                    }
                }
                row
            })
            .collect()
    }
}

impl<T: Real> Observer<T> for LaneMetrics<T> {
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
        let measured = self.comfort_sample(k, dx[1], dx[3], dx[5]);
        // Contact is followed from t = 0 so that a flight begun in the warm-up is not counted
        // as an event of the measured window.
        let one = T::splat(1.0);
        let zero = T::splat(0.0);
        let tyre = p.tyre_load_as(s.plain, x, w);
        for c in 0..4 {
            let air = self.neg_static[c].ge_select(tyre[c], one, zero);
            if measured {
                self.air_count[c] = self.air_count[c] + air;
                self.air_events[c] = self.air_events[c] + air * (one - self.air_prev[c]);
            }
            self.air_prev[c] = air;
        }
        if !measured {
            return;
        }
        let groups = self.settings.groups;
        if groups.has(MetricGroup::Body) {
            let body = [x[0], x[2], x[4], dx[1], dx[3], dx[5]];
            for b in 0..6 {
                self.body_sq[b] = self.body_sq[b] + body[b] * body[b];
                self.body_peak[b] = self.body_peak[b].max(body[b].abs());
            }
        }
        let travel = p.suspension_travel(x);
        if groups.has(MetricGroup::Corners) {
            let corner = [travel, tyre, *forces];
            for q in 0..3 {
                for c in 0..4 {
                    let v = corner[q][c];
                    self.corner_sq[q][c] = self.corner_sq[q][c] + v * v;
                    self.corner_peak[q][c] = self.corner_peak[q][c].max(v.abs());
                }
            }
        }
        let vel = p.suspension_velocity(x);
        if groups.has(MetricGroup::Power) {
            let mut total = T::splat(0.0);
            for c in 0..4 {
                let pw = forces[c] * vel[c];
                self.power_sum[c] = self.power_sum[c] + pw;
                self.power_peak[c] = self.power_peak[c].max(pw.abs());
                total = total + pw;
            }
            self.total_power_sum = self.total_power_sum + total;
            self.total_power_peak = self.total_power_peak.max(total.abs());
        }
        if groups.has(MetricGroup::Dampers) {
            if p.has_dampers() {
                let passive = p.damper_force(&vel);
                for c in 0..4 {
                    self.damper_power_sum[c] = self.damper_power_sum[c] + passive[c] * vel[c];
                }
            }
            if p.has_semi_active() {
                for c in 0..4 {
                    let u = s.demand[c];
                    let nearest = p.semi_active_nearest(u, vel[c]).unwrap_or(u);
                    let off = (u - nearest).abs().gt_select(zero, one, zero);
                    self.clip_count[c] = self.clip_count[c] + off;
                    self.damper_power_sum[c] = self.damper_power_sum[c] - forces[c] * vel[c];
                }
            }
        }
        if !s.plain && p.has_travel_limit() {
            let limit = p.travel_limit();
            for c in 0..4 {
                self.stop_count[c] =
                    self.stop_count[c] + travel[c].abs().gt_select(limit, one, zero);
            }
        }
        let limit = p.saturation();
        if !s.plain && p.has_saturation() && groups.has(MetricGroup::Saturation) {
            for c in 0..4 {
                let at = forces[c].at_limit(limit);
                // A new event where this sample saturates and the previous did not (run was 0).
                let started = at * (one - self.sat_run[c].at_limit(one));
                self.sat_events[c] = self.sat_events[c] + started;
                self.sat_count[c] = self.sat_count[c] + at;
                self.sat_run[c] = (self.sat_run[c] + one) * at;
                self.sat_longest[c] = self.sat_longest[c].max(self.sat_run[c]);
            }
        }
    }
}

/// Names of the comfort columns of a metrics row, in row order (`seat_aw` .. `comfort_level`).
pub const COMFORT_COLUMNS: [&str; 10] = [
    "seat_aw",
    "seat_vdv",
    "seat_mtvv",
    "seat_crest_factor",
    "seat_peak",
    "pitch_aw",
    "roll_aw",
    "vibration_total",
    "msdv",
    "comfort_level",
];

/// The comfort columns of a metrics row computed from recorded body accelerations at the CG
/// (`body_accel[k] = [heave m/s^2, pitch rad/s^2, roll rad/s^2]` at sample `k`, samples `dt`
/// apart from t = 0), through the same [`LaneMetrics`] code the simulation streams: the filters
/// start at sample 0 (in `start`, or at rest) and the statistics at `settings.warmup_steps`.
/// Fed the `body_accel` trace and the `filter_start` of a run, the result is bit-identical to
/// that run's streamed comfort columns.
///
/// Errors: `dt` invalid or too coarse for the weightings (named `dt` or `fs`).
pub fn comfort_of_accels(
    body_accel: &[[f64; 3]],
    settings: MetricSettings,
    start: Option<&FilterStart>,
) -> Result<Vec<(&'static str, f64)>> {
    // The static loads only scale the tyre-load ratios, which are not returned.
    let mut m = LaneMetrics::<f64>::new(settings, &[[1.0; 4]], &[start])?;
    for (k, a) in body_accel.iter().enumerate() {
        m.comfort_sample(k, a[0], a[1], a[2]);
    }
    let row = m.finish().remove(0);
    let names = metric_names();
    Ok(COMFORT_COLUMNS
        .iter()
        .map(|&c| {
            let i = names.iter().position(|n| n == c).expect("comfort column");
            (c, row[i])
        })
        .collect())
}
