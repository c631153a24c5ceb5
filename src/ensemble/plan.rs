//! Planning a batch: every check before work starts, the start each run resolves to, and
//! whether (and why) its statistics may hold a start-up transient.

use super::scratch::*;
use super::*;

/// The warm-up of a batch on a random road whose runs may hold a start-up transient, s
/// ([`Batch::default_warmup`]).
pub const DEFAULT_WARMUP: f64 = 1.0;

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

/// A transient share above this is reported (see [`Batch::stationarity`]).
pub const NONSTATIONARY_SHARE: f64 = 0.01;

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

    pub(super) fn warmup_steps(&self) -> usize {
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
    pub(super) fn start_given(&self, stable: impl FnOnce() -> bool) -> Start {
        match self.start {
            Start::Auto if matches!(self.road, BatchRoad::Iso8608(_)) && stable() => {
                Start::Stationary
            }
            Start::Auto => Start::Rest,
            s => s,
        }
    }

    /// The warm-up a batch gets when none is given, s: none where every run starts in its
    /// exact stationary state, that is, a stationary start (the loop, and the comfort filters
    /// with it) of a linear loop without sensor noise, and on fixed roads (a flat, bump or
    /// profile road has no stationary response to wait for; a sine road starts in its steady
    /// state); [`DEFAULT_WARMUP`] elsewhere on a random road, for the start-up transient of a
    /// run from rest or of a non-linear loop started from its linear part's state. The rest
    /// of the batch (its `warmup` among it) is not read.
    pub fn default_warmup(&self) -> f64 {
        if !matches!(self.road, BatchRoad::Iso8608(_)) {
            return 0.0;
        }
        let act = &self.hardware.actuator;
        let exact = !self.hardware.noise.is_active()
            && self.pairs().iter().all(|&(v, c)| {
                nonlinear_parts(v, act).is_none() && self.start_of(v, c) == Start::Stationary
            });
        if exact {
            0.0
        } else {
            DEFAULT_WARMUP
        }
    }

    /// The distinct neighbouring (vehicle, controller) pairs of the batch, in order.
    pub(super) fn pairs(&self) -> Vec<(&Vehicle, &Controller)> {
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
    pub(super) fn keeps_roads(&self) -> bool {
        self.n_roads <= kept::KEEP
    }
}
