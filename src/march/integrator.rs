//! Classical fixed-step RK4, written once for any lane width, and the driver that marches the
//! closed loop over a road, evaluating the road exactly at t, t + h/2 and t + h.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::actuator::NoiseProcess;
use crate::controller::Reference;
use crate::march::dynamics::{Coeffs, CornerForces, Inputs, ACT, CTRL, N_BOUNDED, N_CTRL, N_STATE};
use crate::march::metrics::LaneMetrics;
use crate::march::observe::{Observer, Sample};
use crate::road::{corner_input, LaneGrid, LaneRoad, Road};
use crate::simd::Real;
use crate::vehicle::N_PLANT;
use crate::vehicle::STATE_NAMES;

/// One RK4 step from `x` with step `h`, given `k1 = f(x, t)`. `f(x, end)` evaluates the
/// derivative at t + h/2 (`end = false`) or at t + h (`end = true`).
#[inline(always)]
pub fn rk4_step<T: Real, const S: usize>(
    x: &[T; S],
    k1: &[T; S],
    h: f64,
    mut f: impl FnMut(&[T; S], bool) -> [T; S],
) -> [T; S] {
    let mut out = *x;
    rk4_step_in_place(&mut out, k1, h, |xs, end, k| *k = f(xs, end));
    out
}

/// A derivative for [`rk4_step_with`]: `eval(x, end, k)` writes f(x) at t + h/2
/// (`end = false`) or t + h (`end = true`) into `k`.
///
/// A trait rather than a closure so the hot path can implement it with `#[inline(always)]`:
/// a closure cannot carry that attribute, and one left out of line would be compiled without
/// the instruction set [`Real::enter`] enables (see [`crate::simd`]).
pub trait Derivative<T, const S: usize> {
    fn eval(&mut self, x: &[T; S], end: bool, k: &mut [T; S]);
}

struct FnDerivative<F>(F);

impl<T, const S: usize, F: FnMut(&[T; S], bool, &mut [T; S])> Derivative<T, S> for FnDerivative<F> {
    #[inline(always)]
    fn eval(&mut self, x: &[T; S], end: bool, k: &mut [T; S]) {
        (self.0)(x, end, k)
    }
}

/// [`rk4_step`] updating `x` in place, the derivative written into a buffer by
/// `f(x, end, k)` (no array moves).
#[inline(always)]
pub fn rk4_step_in_place<T: Real, const S: usize>(
    x: &mut [T; S],
    k1: &[T; S],
    h: f64,
    f: impl FnMut(&[T; S], bool, &mut [T; S]),
) {
    rk4_step_with(x, k1, h, &mut FnDerivative(f))
}

/// [`rk4_step_in_place`] with the derivative given as a [`Derivative`] (the hot path).
#[inline(always)]
pub fn rk4_step_with<T: Real, const S: usize>(
    x: &mut [T; S],
    k1: &[T; S],
    h: f64,
    f: &mut impl Derivative<T, S>,
) {
    let hh = T::splat(0.5 * h);
    let hf = T::splat(h);
    let h6 = T::splat(h / 6.0);
    let two = T::splat(2.0);
    let zero = T::splat(0.0);
    let mut xs = [zero; S];
    let mut k = [zero; S];
    let mut acc = [zero; S];
    for i in 0..S {
        xs[i] = x[i] + hh * k1[i];
    }
    f.eval(&xs, false, &mut k);
    for i in 0..S {
        acc[i] = k[i];
        xs[i] = x[i] + hh * k[i];
    }
    f.eval(&xs, false, &mut k);
    for i in 0..S {
        acc[i] = acc[i] + k[i];
        xs[i] = x[i] + hf * k[i];
    }
    f.eval(&xs, true, &mut k);
    for i in 0..S {
        x[i] = x[i] + h6 * (k1[i] + two * acc[i] + k[i]);
    }
}

/// The entries of the lane kernel's state a run integrates: the plant always, the reference
/// model and the actuator lags only when they move, and the first `NC` controller states
/// (the kernel's padded order). The others have a derivative of exactly 0 in such a run, so
/// RK4 would leave them at their start values anyway: skipping them gives the same bits.
#[derive(Debug, Clone, Copy)]
pub struct Active<const NC: usize> {
    pub reference: bool,
    pub lag: bool,
}

/// [`rk4_step_in_place`] on the [`Active`] entries only, with caller-owned stage buffers (the
/// other entries are neither read nor written).
#[inline(always)]
pub fn rk4_active_in_place<T: Real, const NC: usize>(
    x: &mut [T; N_STATE],
    k1: &[T; N_STATE],
    h: f64,
    set: Active<NC>,
    buf: &mut [[T; N_STATE]; 3],
    f: &mut impl Derivative<T, N_STATE>,
) {
    // A macro rather than a closure, so every loop is sure to be inlined with constant bounds.
    macro_rules! each {
        ($i:ident => $body:block) => {
            for $i in 0..N_PLANT $body
            if set.reference {
                for $i in N_PLANT..ACT $body
            }
            if set.lag {
                for $i in ACT..CTRL $body
            }
            for $i in CTRL..CTRL + NC $body
        };
    }
    let hh = T::splat(0.5 * h);
    let hf = T::splat(h);
    let h6 = T::splat(h / 6.0);
    let two = T::splat(2.0);
    let [xs, k, acc] = buf;
    each!(i => {
        xs[i] = x[i] + hh * k1[i];
    });
    f.eval(xs, false, k);
    each!(i => {
        acc[i] = k[i];
        xs[i] = x[i] + hh * k[i];
    });
    f.eval(xs, false, k);
    each!(i => {
        acc[i] = acc[i] + k[i];
        xs[i] = x[i] + hf * k[i];
    });
    f.eval(xs, true, k);
    each!(i => {
        x[i] = x[i] + h6 * (k1[i] + two * acc[i] + k[i]);
    });
}

/// A state magnitude past which the linear model has lost all meaning (m, rad, m/s, rad/s):
/// a lane whose state leaves this bound, or turns NaN/inf, has diverged.
pub const DIVERGENCE_BOUND: f64 = 1.0e4;

/// Where and why a lane diverged.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    pub t: f64,
    pub quantity: String,
    pub value: f64,
}

/// Seeded sensor noise of a lane run: RMS of the six measured body states, their bandwidth (Hz,
/// see [`crate::actuator::SensorNoise`]) and, per lane, the (key seed, stream) of its own
/// ChaCha8 generator.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSpec {
    pub std: [f64; 6],
    pub bandwidth: f64,
    pub streams: Vec<(u64, u64)>,
}

impl NoiseSpec {
    /// Domain separation: the noise of road i never shares a stream with its road profile.
    /// Channel j's key seed is `seed ^ KEY ^ (j << 56)`, so every channel has its own
    /// generator: a channel's noise does not depend on which others are active, and inactive
    /// channels cost nothing.
    pub const KEY: u64 = 0x6e6f_6973_655f_7632; // "noise_v2"

    /// Per lane, the generator of each active channel (`None` for a zero RMS).
    fn generators(&self) -> Vec<[Option<rand_chacha::ChaCha8Rng>; 6]> {
        self.streams
            .iter()
            .map(|&(seed, stream)| {
                std::array::from_fn(|j| {
                    (self.std[j] > 0.0).then(|| {
                        crate::road::iso8608::chacha_for(
                            seed ^ Self::KEY ^ ((j as u64) << 56),
                            stream,
                        )
                    })
                })
            })
            .collect()
    }
}

/// The closed loop's derivative at the middle and end stages of one step (`PLAIN`, `NC`: see
/// [`Coeffs::eval_into_at`]).
struct Stages<'a, T, const PLAIN: bool, const NC: usize> {
    coeffs: &'a Coeffs<T>,
    mid: &'a Inputs<T>,
    end: &'a Inputs<T>,
    forces: CornerForces<T>,
}

impl<T: Real, const PLAIN: bool, const NC: usize> Derivative<T, N_STATE>
    for Stages<'_, T, PLAIN, NC>
{
    #[inline(always)]
    fn eval(&mut self, x: &[T; N_STATE], end: bool, k: &mut [T; N_STATE]) {
        let w = if end { self.end } else { self.mid };
        self.coeffs
            .eval_into_at::<PLAIN, NC>(x, w, k, &mut self.forces)
    }
}

/// Everything one lane run needs. Slices hold one entry per lane.
pub struct LaneRun<'a, T, R: ?Sized> {
    pub coeffs: Coeffs<T>,
    pub roads: &'a [&'a R],
    /// The same roads interleaved, when they share their grid and the lanes their speed and
    /// wheelbase ([`LaneGrid`]): read instead of `roads`, to the same bits.
    pub grid: Option<&'a LaneGrid>,
    pub speed: &'a [f64],
    pub wheelbase: &'a [f64],
    pub reference: Option<&'a Reference>,
    pub dt: f64,
    pub n_steps: usize,
    pub x0: [T; N_STATE],
    pub noise: Option<NoiseSpec>,
}

impl<T: Real, R: Road + ?Sized> LaneRun<'_, T, R> {
    /// Writes the inputs at `t` into `w` (its noise untouched); `before` takes the reference's
    /// limit from the left (for the last stage of a step ending at `t`), the road being
    /// continuous. In place, because a lane's inputs are a kilobyte at eight lanes.
    #[inline(always)]
    fn fill_inputs(&self, t: f64, before: bool, w: &mut Inputs<T>) {
        if let Some(g) = self.grid {
            // corner_input's arithmetic on every lane at once (speed and wheelbase shared).
            let (v, xf) = (self.speed[0], self.speed[0] * t);
            let speed = T::splat(v);
            for (axle, x) in [xf, xf - self.wheelbase[0]].into_iter().enumerate() {
                let [l, r, dl, dr] = g.sample::<T>(x);
                (w.zr[2 * axle], w.zr[2 * axle + 1]) = (l, r);
                (w.dzr[2 * axle], w.dzr[2 * axle + 1]) = (speed * dl, speed * dr);
            }
        } else {
            self.fill_road(t, w);
        }
        if let Some(rf) = self.reference {
            let (r, dr) = if before {
                rf.eval_before(t)
            } else {
                rf.eval(t)
            };
            w.r = r.map(T::splat);
            w.dr = dr.map(T::splat);
        }
    }

    /// The road part of [`Self::fill_inputs`], read lane by lane.
    #[inline(always)]
    fn fill_road(&self, t: f64, w: &mut Inputs<T>) {
        // Lanes are at most 8 wide; the road is evaluated per lane in scalar code, gathered
        // lane-minor so each corner's lane vector is one contiguous load.
        let mut zr = [[0.0; 8]; 4];
        let mut dzr = [[0.0; 8]; 4];
        for l in 0..T::LANES {
            let c = corner_input(self.roads[l], self.speed[l], self.wheelbase[l], t);
            for i in 0..4 {
                zr[i][l] = c.height[i];
                dzr[i][l] = c.velocity[i];
            }
        }
        for i in 0..4 {
            w.zr[i] = T::from_fn(|l| zr[i][l]);
            w.dzr[i] = T::from_fn(|l| dzr[i][l]);
        }
    }

    /// Marches n steps, calling `obs` at every sample. Returns, per lane, where it diverged (if
    /// it did); stops early once every lane has diverged. `cancel` is polled every 256 steps.
    /// Always inlined, so that inside [`Real::enter`] the whole march is compiled for the
    /// lane type's instruction set.
    #[inline(always)]
    pub fn run<O: Observer<T>>(
        &self,
        obs: &mut O,
        cancel: Option<&AtomicBool>,
    ) -> Result<Vec<Option<Divergence>>, crate::Error> {
        // Two compiled marches: the plain loop's, without the branches of the terms it lacks,
        // and the general one; the same bits either way (see Coeffs::eval_into_as).
        if self.coeffs.is_plain() {
            self.march::<O, true>(obs, cancel)
        } else {
            self.march::<O, false>(obs, cancel)
        }
    }

    /// [`Self::run`] with the derivative compiled as [`Coeffs::eval_into_as`]`::<PLAIN>`.
    #[inline(always)]
    fn march<O: Observer<T>, const PLAIN: bool>(
        &self,
        obs: &mut O,
        cancel: Option<&AtomicBool>,
    ) -> Result<Vec<Option<Divergence>>, crate::Error> {
        assert!(T::LANES <= 8 && self.roads.len() == T::LANES);
        let dt = self.dt;
        let mut x = self.x0;
        // A semi-active damper's coefficient states start at c_min (crate::actuator).
        if let Some(c0) = self.coeffs.semi_active_lag() {
            x[ACT..ACT + 4].fill(c0);
        }
        // Each lane's active noise channels are unit Butterworth processes (u, du/dtheta),
        // started from their stationary law and advanced exactly by one step per step, one
        // normal pair per sample from the channel's own generator; the channel's value is
        // std * u.
        let mut rngs = self.noise.as_ref().map(|n| n.generators());
        let process = self
            .noise
            .as_ref()
            .map(|n| NoiseProcess::new(n.bandwidth, dt));
        let mut z = [[[0.0; 2]; 6]; 8];
        // Scalar per lane; made lanes by `noise_lanes` outside the closure, which (left out of
        // line) would not run on the lane type's instruction set (see crate::simd).
        let mut advance = |first: bool| -> [[f64; 6]; 8] {
            let (Some(spec), Some(g), Some(np)) = (&self.noise, rngs.as_mut(), &process) else {
                return [[0.0; 6]; 8];
            };
            let mut v = [[0.0; 6]; 8];
            for (l, lane) in g.iter_mut().enumerate() {
                for (j, rng) in lane.iter_mut().enumerate() {
                    let Some(rng) = rng else { continue };
                    let e = crate::road::iso8608::normal_pair(rng);
                    z[l][j] = if first {
                        [e.0, e.1]
                    } else {
                        np.advance(z[l][j], e)
                    };
                    v[l][j] = spec.std[j] * z[l][j][0];
                }
            }
            v
        };
        // The noise at the sample that starts the current step, and at the one that ends it.
        let mut noise: [T; 6] = noise_lanes(&advance(true));
        let mut next: [T; 6] = noise_lanes(&advance(false));
        let half = T::splat(0.5);
        let mut w = Inputs::zero();
        self.fill_inputs(0.0, false, &mut w);
        w.noise = noise;
        let (mut w_mid, mut w_end) = (Inputs::zero(), Inputs::zero());
        let zero = T::splat(0.0);
        let (mut dx, mut f) = ([zero; N_STATE], CornerForces::zero());
        self.coeffs.eval_into_as::<PLAIN>(&x, &w, &mut dx, &mut f);
        let n_ctrl = self.coeffs.padded_order();
        let reference = !PLAIN && self.coeffs.has_reference();
        let lag = !PLAIN && self.coeffs.has_lag();
        let mut stages = [[zero; N_STATE]; 3];
        let mut diverged: Vec<Option<Divergence>> = vec![None; T::LANES];
        let mut alive = T::LANES;
        obs.observe(&Sample {
            plain: PLAIN,
            k: 0,
            t: 0.0,
            x: &x,
            dx: &dx,
            forces: &f.realised,
            demand: &f.demand,
            w: &w,
            p: &self.coeffs,
        });
        for k in 0..self.n_steps {
            if k % 256 == 255 {
                if let Some(c) = cancel {
                    if c.load(Ordering::Relaxed) {
                        return Err(crate::Error::Cancelled);
                    }
                }
            }
            let t = (k + 1) as f64 * dt;
            // The noise is linear between its exact samples: the middle stages read their mean.
            self.fill_inputs((k as f64 + 0.5) * dt, false, &mut w_mid);
            self.fill_inputs(t, true, &mut w_end);
            if self.noise.is_some() {
                for j in 0..6 {
                    w_mid.noise[j] = half * (noise[j] + next[j]);
                }
                w_end.noise = next;
            }
            // The controller's padded order is one of a few constants the loops unroll on, and
            // each step is compiled for its one order (the derivative evaluates only that
            // order's law). The plain loop has no user's law (order 0): compiling the other
            // orders into it too would be four more copies of the step, never run. (A branch on
            // the constant PLAIN itself: the code under its untaken arm is not generated at
            // all, which a match on a value derived from it would not skip.)
            macro_rules! step {
                ($nc:expr) => {{
                    let mut stage = Stages::<T, PLAIN, { $nc }> {
                        coeffs: &self.coeffs,
                        mid: &w_mid,
                        end: &w_end,
                        forces: CornerForces::zero(),
                    };
                    let active = Active::<{ $nc }> { reference, lag };
                    rk4_active_in_place(&mut x, &dx, dt, active, &mut stages, &mut stage)
                }};
            }
            if PLAIN {
                step!(0)
            } else {
                match n_ctrl {
                    0 => step!(0),
                    8 => step!(8),
                    16 => step!(16),
                    _ => step!(N_CTRL),
                }
            }
            // The inputs at t: the end stage's, unless the demand's limit from the right or the
            // next noise sample differs from them (read in place, not moved: a kilobyte).
            let w_now = if self.reference.is_some() || self.noise.is_some() {
                self.fill_inputs(t, false, &mut w);
                if self.noise.is_some() {
                    noise = next;
                    w.noise = noise;
                    next = noise_lanes(&advance(false));
                }
                &w
            } else {
                &w_end
            };
            self.coeffs
                .eval_into_as::<PLAIN>(&x, w_now, &mut dx, &mut f);
            // Sum of squares turns NaN/inf for any bad entry, so one compare per lane suffices.
            let mut ss = T::splat(0.0);
            for v in &x[..N_BOUNDED] {
                ss = ss + *v * *v;
            }
            for (l, d) in diverged.iter_mut().enumerate() {
                let s = ss.lane(l);
                let within = s < DIVERGENCE_BOUND * DIVERGENCE_BOUND; // false for NaN
                if d.is_none() && !within {
                    *d = Some(divergence_of(&x, l, t));
                    alive -= 1;
                }
            }
            obs.observe(&Sample {
                plain: PLAIN,
                k: k + 1,
                t,
                x: &x,
                dx: &dx,
                forces: &f.realised,
                demand: &f.demand,
                w: w_now,
                p: &self.coeffs,
            });
            if alive == 0 {
                break;
            }
        }
        Ok(diverged)
    }
}

/// What a march feeds its samples to: a lane group's streamed metrics when it has them
/// (inlined into the march), and one more observer (recorded quantities, a run's traces,
/// nothing) by one dynamic call per sample, which costs under 1 % of a step and only reads it.
struct Observed<'a, T: Real> {
    metrics: Option<&'a mut LaneMetrics<T>>,
    extra: &'a mut dyn Observer<T>,
}

impl<T: Real> Observer<T> for Observed<'_, T> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, T>) {
        if let Some(m) = self.metrics.as_deref_mut() {
            m.observe(s);
        }
        self.extra.observe(s);
    }
}

/// [`LaneRun::march_observed`]'s march as a [`crate::simd::Task`], so that it runs on the lane
/// type's instruction set.
struct MarchTask<'a, 'r, T: Real>(
    &'a LaneRun<'r, T, LaneRoad<'r>>,
    Observed<'a, T>,
    Option<&'a AtomicBool>,
);

impl<T: Real> crate::simd::Task for MarchTask<'_, '_, T> {
    type Output = Result<Vec<Option<Divergence>>, crate::Error>;
    #[inline(always)]
    fn run(mut self) -> Self::Output {
        self.0.run(&mut self.1, self.2)
    }
}

impl<'r, T: Real> LaneRun<'r, T, LaneRoad<'r>> {
    /// [`LaneRun::run`] observed by `metrics` (if any) and `extra`, on `T`'s instruction set:
    /// the march every batch lane group, replay and `simulate` of lane type `T` runs, compiled
    /// once per lane type (never inlined: each inlined copy was a full kernel to compile).
    #[inline(never)]
    pub(crate) fn march_observed(
        &self,
        metrics: Option<&mut LaneMetrics<T>>,
        extra: &mut dyn Observer<T>,
        cancel: Option<&AtomicBool>,
    ) -> Result<Vec<Option<Divergence>>, crate::Error> {
        T::enter(MarchTask(self, Observed { metrics, extra }, cancel))
    }
}

/// Per-lane noise values `v[lane][channel]` as one lane vector per channel.
#[inline(always)]
fn noise_lanes<T: Real>(v: &[[f64; 6]; 8]) -> [T; 6] {
    let mut out = [T::splat(0.0); 6];
    for j in 0..6 {
        out[j] = T::from_fn(|l| v[l][j]);
    }
    out
}

fn divergence_of<T: Real>(x: &[T; N_STATE], lane: usize, t: f64) -> Divergence {
    let (i, value) = x
        .iter()
        .map(|v| v.lane(lane))
        .enumerate()
        .take(N_BOUNDED)
        .find(|(_, v)| !v.is_finite())
        .unwrap_or_else(|| {
            x.iter()
                .map(|v| v.lane(lane))
                .enumerate()
                .take(N_BOUNDED)
                .fold(
                    (0, 0.0),
                    |best, (i, v)| {
                        if v.abs() > best.1.abs() {
                            (i, v)
                        } else {
                            best
                        }
                    },
                )
        });
    let quantity = STATE_NAMES
        .get(i)
        .map(|s| s.to_string())
        .unwrap_or_else(|| format!("reference model state {}", i - STATE_NAMES.len()));
    Divergence { t, quantity, value }
}
