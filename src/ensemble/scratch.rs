//! Per-thread scratch (FFT plans, line and profile buffers), the pool of spare scratches
//! between calls, and the remembered per-(car, controller, actuator) models and checks.

use super::*;

/// Per-thread scratch: the planned FFT, line and profile buffers, and the stationary-response
/// model of the last (vehicle, controller) pair, reused from road to road.
pub(super) struct Scratch {
    pub(super) generator: Option<Iso8608Generator>,
    pub(super) lines: RoadLines,
    pub(super) profiles: Vec<TwoTrackProfile>,
    /// The group's profiles interleaved, when they share their grid.
    pub(super) grid: LaneGrid,
    pub(super) response: Option<((Vehicle, Controller, Actuator), Result<StationaryResponse>)>,
}

impl Scratch {
    /// Heap bytes held by the buffers that grow with the road.
    pub(super) fn bytes(&self) -> usize {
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
pub(super) static SPARE: Mutex<Vec<Scratch>> = Mutex::new(Vec::new());
/// At most this many spare scratches of at most `SPARE_BYTES` each are kept (32 MB at most).
pub(super) const SPARE_COUNT: usize = 8;
pub(super) const SPARE_BYTES: usize = 4 << 20;

/// Frees the buffers finished calls keep for the next call (at most `SPARE_COUNT` x
/// `SPARE_BYTES`), the roads small batches kept ([`kept`]), their stationary-start inputs and
/// starts; the next call allocates and computes them anew. Results are the same either way.
pub fn release_buffers() {
    SPARE.lock().unwrap_or_else(|e| e.into_inner()).clear();
    kept::forget();
    KEPT_INPUTS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clear();
    KEPT_STARTS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clear();
}

/// Calls that took a spare scratch instead of allocating one, and stationary starts that
/// read a kept road's line inputs instead of computing them (see [`reuse_counts`]).
pub(super) static SCRATCH_HITS: AtomicU64 = AtomicU64::new(0);
pub(super) static INPUT_HITS: AtomicU64 = AtomicU64::new(0);
pub(super) static START_HITS: AtomicU64 = AtomicU64::new(0);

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
    /// Stationary starts (the car's state and its comfort filters') of a kept road taken
    /// from an earlier call with the same car, controller, actuator, speed and step.
    pub starts: u64,
}

/// The [`Reuse`] counts now.
pub fn reuse_counts() -> Reuse {
    Reuse {
        scratches: SCRATCH_HITS.load(Ordering::Relaxed),
        roads: kept::hit_count(),
        line_inputs: INPUT_HITS.load(Ordering::Relaxed),
        starts: START_HITS.load(Ordering::Relaxed),
    }
}

/// A scratch that goes back to [`SPARE`] when dropped (if small enough to keep).
pub(super) struct Pooled(pub(super) Option<Scratch>);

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

/// The stationary start's [`LineInputs`] of the [`kept`] roads, per (road, wheelbase bits):
/// the next call on the same road and car (an optimisation loop's next design) pays no
/// per-line sines. At most [`kept::KEEP`] of them (~200 kB each on the default road).
pub(super) type InputsKey = (kept::RoadKey, u64);
pub(super) static KEPT_INPUTS: Mutex<Vec<(InputsKey, Arc<LineInputs>)>> = Mutex::new(Vec::new());

pub(super) fn kept_line_inputs(key: InputsKey, f: impl FnOnce() -> LineInputs) -> Arc<LineInputs> {
    counted_memo(&KEPT_INPUTS, &INPUT_HITS, key, f)
}

/// [`memo`] of at most [`kept::KEEP`] results, counting in `hits` the calls it served.
fn counted_memo<K: PartialEq, V>(
    cache: &Mutex<Vec<(K, Arc<V>)>>,
    hits: &AtomicU64,
    key: K,
    f: impl FnOnce() -> V,
) -> Arc<V> {
    let mut computed = false;
    let v = memo(cache, kept::KEEP, key, || {
        computed = true;
        Arc::new(f())
    });
    if !computed {
        hits.fetch_add(1, Ordering::Relaxed);
    }
    v
}

/// A kept road's stationary start for one set-up: the road's [`InputsKey`], the (car,
/// controller, actuator), the speed's bits and, when the comfort filters start too, the
/// step's bits.
pub(super) type StartKey = (InputsKey, PairKey, u64, Option<u64>);
/// The car's start and its filters' (`StationaryResponse::start_for_inputs`).
pub(super) type KeptStart = (
    [f64; N_STATE],
    Option<crate::comfort::stationary::FilterStates>,
);
static KEPT_STARTS: Mutex<Vec<(StartKey, Arc<KeptStart>)>> = Mutex::new(Vec::new());

/// The stationary starts of the [`kept`] roads, at most [`kept::KEEP`] (~1 kB each): a call
/// that repeats an earlier one on the same roads (a one-road check in a loop, a study's point
/// asked for again) pays no sum over the lines, which is most of a short call's time. The same
/// values as `f()` gives, so the same bits.
pub(super) fn kept_start(key: StartKey, f: impl FnOnce() -> KeptStart) -> Arc<KeptStart> {
    counted_memo(&KEPT_STARTS, &START_HITS, key, f)
}

/// How many (car, controller, actuator[, dt]) set-ups are remembered ([`memo`]): the
/// eigenvalue checks and the modal model of the stationary start are then paid once per pair,
/// not again by every call of an optimisation loop or every thread of a batch.
pub(super) const KEEP_PAIRS: usize = 32;

pub(super) type PairKey = (Vehicle, Controller, Actuator);

/// [`StationaryResponse::new`], remembered per (vehicle, controller, actuator).
pub(super) fn stationary_response(
    v: &Vehicle,
    c: &Controller,
    a: &Actuator,
) -> Result<StationaryResponse> {
    static CACHE: Mutex<Vec<(PairKey, Result<StationaryResponse>)>> = Mutex::new(Vec::new());
    memo(&CACHE, KEEP_PAIRS, (*v, c.clone(), *a), || {
        StationaryResponse::new(v, c, a)
    })
}

/// The step checks of a pair at `dt` (and, for a stationary start, that it has one),
/// remembered.
pub(super) fn pair_checks(
    v: &Vehicle,
    c: &Controller,
    a: &Actuator,
    dt: f64,
    stationary: bool,
) -> Result<()> {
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
    pub(super) fn response(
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
