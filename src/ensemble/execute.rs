//! Running a batch: lane groups on the rayon threads (on the calling thread for one group or
//! one thread), each march on its lane type's instruction set, the observers it feeds, and a
//! road's replay.

use super::scratch::*;
use super::*;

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

/// Observes nothing: the second observer of a metrics-only march.
struct Nothing;

impl<T> Observer<T> for Nothing {
    #[inline(always)]
    fn observe(&mut self, _: &Sample<'_, T>) {}
}

/// Where one lane group writes its roads' results: its rows of the batch's output, so a
/// batch of a million roads holds each row once (no per-group vectors gathered afterwards).
struct GroupOut<'a> {
    metrics: &'a mut [[f64; N_METRICS]],
    divergence: &'a mut [Option<Divergence>],
    traces: &'a mut [Vec<f64>],
}

impl Batch {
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
        // A stationary start's comfort filters start stationary too (crate::march::metrics).
        let mut filters: Vec<Option<FilterStart>> = vec![None; T::LANES];
        // Only a batch that streams comfort, or a replay (its Run.comfort()), starts the
        // filters: the car's start is the same bits with or without them.
        let wants_filters = traces.is_some() || self.metric_groups.has(MetricGroup::Comfort);
        let plan = wants_filters
            .then(|| FilterStart::plan(self.dt))
            .transpose()?;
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
                    filters[l] = filters[ids.len() - 1].clone();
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
                            let (x, body) = if kept_road {
                                let index = self.first_road + road as u64;
                                let l = v.tyre_footprint.to_bits();
                                let key = ((*gen.road(), self.seed, index, l), wheelbase.to_bits());
                                let inputs = kept_line_inputs(key, || {
                                    LineInputs::new(&lines, Some(dx), wheelbase)
                                });
                                let set_up = (*v, c.clone(), self.hardware.actuator);
                                let step = plan.as_ref().map(|_| self.dt.to_bits());
                                let start_key = (key, set_up, speed.to_bits(), step);
                                let kept = kept_start(start_key, || {
                                    resp.start_for_inputs(&inputs, speed, plan.as_ref())
                                });
                                (*kept).clone()
                            } else {
                                resp.start_for_lines(
                                    &lines,
                                    Some(dx),
                                    speed,
                                    wheelbase,
                                    plan.as_ref(),
                                )
                            };
                            x0[l] = x;
                            filters[l] = body.map(FilterStart::from_states);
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
                let (x, body) = resp.start_for_sine(sine, speed, v.wheelbase(), plan.as_ref());
                x0[l] = x;
                filters[l] = body.map(FilterStart::from_states);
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
        let settings = MetricSettings::new(self.seat.0, self.seat.1, self.warmup_steps(), self.dt)?
            .with_groups(self.metric_groups);
        let mut traces = traces;
        if let Some(tr) = traces.as_mut() {
            tr.filter_start = filters[0].clone();
        }
        let filters: Vec<Option<&FilterStart>> = filters.iter().map(Option::as_ref).collect();
        let mut metrics = LaneMetrics::<T>::new(settings, &loads, &filters)?;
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
        // The one march of lane type T (LaneRun::march_observed): the metrics inlined into
        // it, whatever else observes (the recorded quantities, a replay's traces, nothing) one
        // dynamic call per step.
        let mut nothing = Nothing;
        let extra: &mut dyn Observer<T> = match (traces, self.record.is_empty()) {
            (Some(tr), _) => tr,
            (None, true) => &mut nothing,
            (None, false) => &mut rec,
        };
        let diverged = run.march_observed(Some(&mut metrics), extra, cancel)?;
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
        // `lanes` is the widest vector a path may use: each path has one kernel (the SSE2
        // baseline one road at a time, AVX2 four, AVX-512 eight), because every lane type is
        // one more full copy of the kernel to compile, and a vector of several registers
        // (AVX2 x8, SSE2 x4 or x8) measured no faster than one register (BENCHMARKS.md). The
        // SSE2 baseline runs the one-road kernel every path has for a single road: a kernel of
        // SSE2 pairs would be a fourth copy for CPUs without AVX2 (none made since 2015).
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
            #[cfg(target_arch = "x86_64")]
            (4, Simd::Avx2 | Simd::Avx512) | (8, Simd::Avx2) => {
                self.run_lanes::<Avx2x4>(o, progress, cancel, here)?
            }
            #[cfg(target_arch = "x86_64")]
            (8, Simd::Avx512) => self.run_lanes::<Avx512x8>(o, progress, cancel, here)?,
            #[cfg(not(target_arch = "x86_64"))]
            (4 | 8, _) => self.run_lanes::<crate::simd::f64x4>(o, progress, cancel, here)?,
            _ => self.run_lanes::<f64>(o, progress, cancel, here)?,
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
