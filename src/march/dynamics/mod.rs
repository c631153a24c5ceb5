//! The closed loop: the full-car plant of MODEL.md driven by the unified controller law, as
//! one derivative function generic over lanes of roads.
//!
//! State (21 + 24): the 14 plant states of MODEL.md, the LMFC reference-model states
//! `xm = (xm_heave, xm_pitch, xm_roll)` (constant zero for controllers without one), the
//! four lagged actuator forces (constant zero without an actuator lag), and room for the
//! states `xc` of a user's linear controller ([`crate::controller::Lti`]), of which only the
//! first [`Coeffs::order`] are integrated ([`Coeffs::n_active`]). The reference model and the
//! lags are integrated only when they move ([`crate::march::integrator::Active`]).
//!
//! Two non-linearities of MODEL.md ("Where the linear model stops being true") are optional
//! and cost nothing when no lane uses them: a unilateral tyre (the dynamic tyre force is
//! `max(-W_i, kt (zr_i - zu_i) + ct (dzr_i - dzu_i))`, W_i the static wheel load, so the total
//! force never pulls and the wheel flies while it would) and bump stops (`-k_bs (d_i - d_max)`
//! past `d_i > d_max`, `-k_bs (d_i + d_max)` past `d_i < -d_max`, on the suspension force
//! F_i, with `d_i = zb_i - zu_i`). Both forces are continuous in the state, so fixed-step RK4
//! stays convergent across contact changes, at second order at the step holding the change.
//!
//! Damper curves ([`crate::damper`]) are evaluated in their hinge form, one `max` or `min`
//! per knee and no branch, only when some lane's curve is not a straight line; a lane with a
//! linear damper among them gets `c max(v, 0) + c min(v, 0)`, which is `c v`. A semi-active
//! damper ([`crate::actuator::SemiActive`]) turns each corner's force demand into the nearest
//! force it can produce; its coefficient is a state in the lagged-force slots when it has a
//! response time.
//!
//! Files: the user's linear laws padded to one shape are in `lti_lanes`, the damper curves'
//! hinge form and the semi-active damper's range in `hardware`; this file is the loop itself.
//!
//! Anti-roll bars (linear: `-(K / w^2) (d_i - d_j)` on F_i, j the other corner of the axle,
//! [`crate::vehicle`]) are evaluated only when some lane has one; a lane without adds an
//! exact `- 0`. A tyre footprint needs nothing here: it is in the road the wheel is given
//! ([`crate::road::footprint`]).

use crate::actuator::Actuator;
use crate::controller::lti::{Lti, Measurement, MAX_ORDER};
use crate::controller::{Controller, ModeLaw};
use crate::simd::Real;
use crate::vehicle::{TyreModel, Vehicle, G, N_PLANT};

/// Reference-model states carried after the plant.
pub const N_REF: usize = 3;
/// Lagged actuator forces carried after the reference model.
pub const N_ACT: usize = 4;
/// Index of the first actuator state.
pub const ACT: usize = N_PLANT + N_REF;
/// Index of the first controller state of a user's linear law.
pub const CTRL: usize = ACT + N_ACT;
/// Controller states carried after the actuators (the highest order the kernel takes).
pub const N_CTRL: usize = MAX_ORDER;
/// Length of the state array; a run integrates at most its first [`Coeffs::n_active`] entries.
pub const N_STATE: usize = CTRL + N_CTRL;
/// States that must stay bounded (plant and reference model; forces may be large).
pub const N_BOUNDED: usize = N_PLANT + N_REF;

/// Exogenous inputs at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<T> {
    /// Road height under fl, fr, rl, rr, m.
    pub zr: [T; 4],
    /// Road vertical velocity under each corner, m/s.
    pub dzr: [T; 4],
    /// Heave (m), pitch, roll (rad) demand.
    pub r: [T; 3],
    /// Rate of the demand.
    pub dr: [T; 3],
    /// Measurement noise on heave, heave rate, pitch, pitch rate, roll, roll rate.
    pub noise: [T; 6],
}

impl<T: Real> Inputs<T> {
    pub fn zero() -> Self {
        let z = T::splat(0.0);
        Inputs {
            zr: [z; 4],
            dzr: [z; 4],
            r: [z; 3],
            dr: [z; 3],
            noise: [z; 6],
        }
    }
}

mod hardware;
mod lti_lanes;

use hardware::{CurveLanes, SemiLanes};
use lti_lanes::{LtiLanes, MAX_MEAS};

/// The forces at the four corners at one instant, N: what the actuator or semi-active damper
/// delivers (`realised`, in the force statistics) and what the controller asked for (`demand`,
/// written only for a semi-active damper, whose clip statistics compare the two).
#[derive(Debug, Clone, Copy)]
pub struct CornerForces<T> {
    pub realised: [T; 4],
    pub demand: [T; 4],
}

impl<T: Real> CornerForces<T> {
    pub fn zero() -> Self {
        let z = T::splat(0.0);
        CornerForces {
            realised: [z; 4],
            demand: [z; 4],
        }
    }
}

/// Every coefficient of the closed loop, one value per lane, so lanes may differ in vehicle
/// and controller (a sweep) while sharing one instruction stream.
#[derive(Debug, Clone)]
pub struct Coeffs<T> {
    inv_ms: T,
    inv_iyy: T,
    inv_ixx: T,
    inv_mu: [T; 4],
    lever: [T; 4],
    side: [T; 4],
    k: [T; 4],
    c: [T; 4],
    kt: [T; 4],
    ct: [T; 4],
    /// Anti-roll bar rate `K / w^2` of the front and rear axle, N/m.
    roll_bar: [T; 2],
    /// Lowest dynamic tyre force per corner, N: `-W_i` on a unilateral tyre, `-inf` on a
    /// linear one (so lanes of either kind share one instruction stream).
    tyre_floor: [T; 4],
    /// Travel limit each way, m (`inf` for a lane without one), and bump-stop stiffness, N/m.
    travel_limit: T,
    bump_stop: T,
    alloc: [[T; 3]; 4],
    gain: [T; 3],
    kp: [T; 3],
    kd: [T; 3],
    ku: [T; 3],
    km: [T; 3],
    kpm: [T; 3],
    am: [T; 3],
    bm: [T; 3],
    /// `f = -K x` gains; used only when some lane has a state-feedback law.
    state_gain: [[T; N_PLANT]; 4],
    has_state_gain: bool,
    /// Actuator lag pole (rad/s), rate limit (N/s) and saturation (N).
    act_omega: T,
    act_rate: T,
    act_sat: T,
    has_lag: bool,
    has_saturation: bool,
    /// Terms that are identically zero in a run are skipped: every flag below only removes an
    /// exact `+ 0` or `* 0`, so results are bit-identical with or without it.
    has_dampers: bool,
    has_tyre_damping: bool,
    has_roll_bars: bool,
    has_reference: bool,
    has_noise: bool,
    /// Some lane has a unilateral tyre / a travel limit; without, the clip and the stop are
    /// not evaluated at all.
    has_unilateral: bool,
    has_travel_limit: bool,
    /// Some lane runs a user's linear law (`None`: the LTI terms are not evaluated at all).
    lti: Option<Box<LtiLanes<T>>>,
    /// Some lane's damper curve is not a straight line (`None`: the rates `c` serve).
    curves: Option<Box<CurveLanes<T>>>,
    /// Semi-active dampers in place of the force actuators.
    semi: Option<SemiLanes<T>>,
}

impl<T: Real> Coeffs<T> {
    /// Coefficients for `T::LANES` (vehicle, controller) pairs; `pairs(i)` gives lane i's.
    /// The vehicles must already be validated.
    pub fn from_lanes<'a>(pairs: impl Fn(usize) -> (&'a Vehicle, &'a Controller)) -> Self {
        let per = |f: &dyn Fn(&Vehicle, &Controller) -> f64| {
            T::from_fn(|i| {
                let (v, c) = pairs(i);
                f(v, c)
            })
        };
        let corner =
            |f: &dyn Fn(&Vehicle) -> [f64; 4]| std::array::from_fn(|j| per(&|v, _| f(v)[j]));
        let mode =
            |f: &dyn Fn(&ModeLaw) -> f64| std::array::from_fn(|j| per(&|_, c| f(&c.laws()[j])));
        Coeffs {
            inv_ms: per(&|v, _| 1.0 / v.ms),
            inv_iyy: per(&|v, _| 1.0 / v.iyy),
            inv_ixx: per(&|v, _| 1.0 / v.ixx),
            inv_mu: corner(&|v| v.mu.corners().map(|m| 1.0 / m)),
            lever: corner(&|v| v.levers()),
            side: corner(&|v| v.sides()),
            k: corner(&|v| v.spring()),
            c: corner(&|v| v.damper()),
            kt: corner(&|v| v.kt.corners()),
            ct: corner(&|v| v.ct.corners()),
            roll_bar: std::array::from_fn(|j| per(&|v, _| v.roll_bar_rate()[j])),
            tyre_floor: corner(&|v| match v.tyre {
                TyreModel::Linear => [f64::NEG_INFINITY; 4],
                TyreModel::Unilateral => v.static_wheel_load(G).map(|w| -w),
            }),
            travel_limit: per(&|v, _| v.travel_limit.unwrap_or(f64::INFINITY)),
            bump_stop: per(&|v, _| v.bump_stop_stiffness),
            alloc: std::array::from_fn(|i| {
                std::array::from_fn(|j| per(&|v, _| v.allocation()[i][j]))
            }),
            gain: [per(&|v, _| v.ms), per(&|v, _| v.iyy), per(&|v, _| v.ixx)],
            kp: mode(&|l| l.kp),
            kd: mode(&|l| l.kd),
            ku: mode(&|l| l.ku),
            km: mode(&|l| l.km),
            kpm: mode(&|l| l.kpm),
            am: mode(&|l| l.am),
            bm: mode(&|l| l.bm),
            state_gain: std::array::from_fn(|i| {
                std::array::from_fn(|j| per(&|v, c| c.state_gain(v).map_or(0.0, |k| k[i][j])))
            }),
            has_state_gain: (0..T::LANES).any(|l| {
                let (v, c) = pairs(l);
                c.state_gain(v).is_some()
            }),
            act_omega: T::splat(0.0),
            act_rate: T::splat(f64::INFINITY),
            act_sat: T::splat(f64::INFINITY),
            has_lag: false,
            has_saturation: false,
            has_dampers: (0..T::LANES).any(|l| pairs(l).0.damper() != [0.0; 4]),
            has_tyre_damping: (0..T::LANES).any(|l| pairs(l).0.ct.corners() != [0.0; 4]),
            has_roll_bars: (0..T::LANES).any(|l| pairs(l).0.has_roll_bars()),
            has_reference: true,
            has_noise: true,
            has_unilateral: (0..T::LANES).any(|l| pairs(l).0.tyre == TyreModel::Unilateral),
            has_travel_limit: (0..T::LANES).any(|l| pairs(l).0.travel_limit.is_some()),
            lti: {
                let laws: Vec<Option<&Lti>> = (0..T::LANES).map(|l| pairs(l).1.lti()).collect();
                laws.iter()
                    .any(|l| l.is_some())
                    .then(|| Box::new(LtiLanes::new(&laws)))
            },
            curves: (0..T::LANES)
                .any(|l| pairs(l).0.has_damper_curves())
                .then(|| {
                    let cars: Vec<&Vehicle> = (0..T::LANES).map(|l| pairs(l).0).collect();
                    Box::new(CurveLanes::new(&cars))
                }),
            semi: None,
        }
    }

    /// Controller states integrated (the largest LTI order among the lanes, 0 without one).
    pub fn order(&self) -> usize {
        self.lti.as_ref().map_or(0, |l| l.order)
    }

    /// Length of the state prefix the integrator advances: everything up to the controller
    /// states, and as many of those as [`Coeffs::order`].
    pub fn n_active(&self) -> usize {
        CTRL + self.order()
    }

    /// [`Coeffs::order`] rounded up to the kernel's padded order (0, 8, 16 or 24 controller
    /// states): integrating the padding costs less than a loop of run-time length, and the
    /// padding states stay exactly 0 (their derivative is never written).
    pub fn padded_order(&self) -> usize {
        self.lti.as_ref().map_or(0, |l| l.stride)
    }

    /// The value of measurement `m` (the body states `y`, `dy` as the controller sees them,
    /// noise included; accelerations are filled in after the forces, here 0).
    #[inline(always)]
    pub fn measure(
        &self,
        m: Measurement,
        x: &[T; N_STATE],
        w: &Inputs<T>,
        y: &[T; 3],
        dy: &[T; 3],
    ) -> T {
        match m {
            Measurement::Body(j) => y[j],
            Measurement::BodyRate(j) => dy[j],
            Measurement::BodyAccel(_) => T::splat(0.0),
            Measurement::Travel(i) => {
                x[0] + self.lever[i] * x[2] + self.side[i] * x[4] - x[6 + 2 * i]
            }
            Measurement::TravelRate(i) => {
                x[1] + self.lever[i] * x[3] + self.side[i] * x[5] - x[7 + 2 * i]
            }
            Measurement::Wheel(i) => x[6 + 2 * i],
            Measurement::WheelRate(i) => x[7 + 2 * i],
            Measurement::TyreDeflection(i) => w.zr[i] - x[6 + 2 * i],
            Measurement::Demand(j) => w.r[j],
            Measurement::DemandRate(j) => w.dr[j],
            Measurement::RoadFront(s) => w.zr[s],
            Measurement::RoadFrontRate(s) => w.dzr[s],
        }
    }

    /// Sets each lane's actuator. Lanes must agree on whether there is a lag (one instruction
    /// stream); `false` is returned, and nothing set, when they do not.
    pub fn set_actuators(&mut self, act: impl Fn(usize) -> Actuator) -> bool {
        // The lagged-force slots hold a force (a lagged actuator) or a damping coefficient
        // (a semi-active damper with a response time): lanes agree on which, or on neither.
        let kind = |a: Actuator| (a.has_lag(), a.semi_active.map(|s| s.has_lag()));
        let first = kind(act(0));
        if (1..T::LANES).any(|l| kind(act(l)) != first) {
            return false;
        }
        self.has_lag = first.0;
        self.act_omega = T::from_fn(|l| act(l).omega());
        self.act_rate = T::from_fn(|l| act(l).rate_limit);
        self.act_sat = T::from_fn(|l| act(l).saturation);
        self.has_saturation = (0..T::LANES).any(|l| act(l).saturation.is_finite());
        self.semi = first.1.map(|lag| {
            let get = |f: &dyn Fn(&crate::actuator::SemiActive) -> f64| {
                T::from_fn(|l| act(l).semi_active.as_ref().map_or(0.0, f))
            };
            SemiLanes {
                c_min: get(&|s| s.c_min),
                c_max: get(&|s| s.c_max),
                inv_tau: get(&|s| {
                    if s.has_lag() {
                        1.0 / s.response_time
                    } else {
                        0.0
                    }
                }),
                lag,
            }
        });
        true
    }

    /// Whether the corners carry semi-active dampers (their clip statistics are then kept).
    pub fn has_semi_active(&self) -> bool {
        self.semi.is_some()
    }

    /// The force the semi-active damper would deliver for demand `u` at extension rate `v`
    /// without a lag (the demand clipped to what it can produce), N; `None` without one.
    #[inline(always)]
    pub fn semi_active_nearest(&self, u: T, v: T) -> Option<T> {
        self.semi.as_ref().map(|s| s.nearest(u, v))
    }

    /// Whether some lane has a passive damper (a curve or a rate).
    pub fn has_dampers(&self) -> bool {
        self.has_dampers
    }

    /// Whether the lagged-force slots hold semi-active damping coefficients, N s/m, which then
    /// start at `c_min` ([`crate::actuator`]).
    pub fn semi_active_lag(&self) -> Option<T> {
        self.semi.as_ref().filter(|s| s.lag).map(|s| s.c_min)
    }

    /// The force of each corner's passive damper curve at extension rate `v`, N (the rate
    /// times `v` for a linear damper).
    #[inline(always)]
    pub fn damper_force(&self, v: &[T; 4]) -> [T; 4] {
        let mut f = [T::splat(0.0); 4];
        for i in 0..4 {
            f[i] = self.damper_force_at(i, v[i]);
        }
        f
    }

    /// [`Coeffs::damper_force`] of corner `i` alone.
    #[inline(always)]
    fn damper_force_at(&self, i: usize, v: T) -> T {
        match &self.curves {
            Some(cv) => cv.force(i, v),
            None => self.c[i] * v,
        }
    }

    /// Whether the integrator advances the lagged-force slots (a lagged actuator, or a
    /// semi-active damper with a response time).
    fn integrates_lag(&self) -> bool {
        self.has_lag || self.semi.as_ref().is_some_and(|s| s.lag)
    }

    /// Whether some lane's actuators saturate (saturation statistics are then kept).
    pub fn has_saturation(&self) -> bool {
        self.has_saturation
    }

    /// Declares whether the run has a demand r(t) and sensor noise; absent ones are skipped. With r = 0 and xm(0) = 0 the reference model stays exactly at rest.
    pub fn set_inputs(&mut self, reference: bool, noise: bool) {
        self.has_reference = reference;
        self.has_noise = noise;
    }

    /// True when the reference model moves (a demand drives it); its states are otherwise
    /// exactly constant.
    pub fn has_reference(&self) -> bool {
        self.has_reference
    }

    /// Whether the lagged-force states are integrated.
    pub fn has_lag(&self) -> bool {
        self.integrates_lag()
    }

    /// Saturation limit of each lane's actuators, N.
    pub fn saturation(&self) -> T {
        self.act_sat
    }

    /// Whether some lane has a travel limit (bump-stop statistics are then kept).
    pub fn has_travel_limit(&self) -> bool {
        self.has_travel_limit
    }

    /// Each lane's travel limit, m (`inf` for a lane without one).
    pub fn travel_limit(&self) -> T {
        self.travel_limit
    }

    /// Body point displacement above each corner minus the wheel's: suspension deflection, m
    /// (positive when the suspension extends).
    #[inline(always)]
    pub fn suspension_travel(&self, x: &[T; N_STATE]) -> [T; 4] {
        // Loops, not closures, in the kernel: see crate::simd.
        let mut d = [x[0]; 4];
        for i in 0..4 {
            d[i] = x[0] + self.lever[i] * x[2] + self.side[i] * x[4] - x[6 + 2 * i];
        }
        d
    }

    /// Rate of suspension deflection at each corner, m/s (positive when extending).
    #[inline(always)]
    pub fn suspension_velocity(&self, x: &[T; N_STATE]) -> [T; 4] {
        let mut v = [x[1]; 4];
        for i in 0..4 {
            v[i] = x[1] + self.lever[i] * x[3] + self.side[i] * x[5] - x[7 + 2 * i];
        }
        v
    }

    /// The linear tyre's dynamic force on wheel i, N: `kt (zr_i - zu_i) + ct (dzr_i - dzu_i)`.
    #[inline(always)]
    fn linear_tyre(&self, i: usize, x: &[T; N_STATE], w: &Inputs<T>) -> T {
        self.kt[i] * (w.zr[i] - x[6 + 2 * i]) + self.ct[i] * (w.dzr[i] - x[7 + 2 * i])
    }

    /// Dynamic tyre load on each wheel, N (positive when the tyre is compressed more than
    /// statically): the force the tyre actually exerts, so on a unilateral tyre never below
    /// `-W_i` (the wheel in the air), on a linear one whatever the spring gives.
    #[inline(always)]
    pub fn tyre_load(&self, x: &[T; N_STATE], w: &Inputs<T>) -> [T; 4] {
        self.tyre_load_as(false, x, w)
    }

    /// [`Coeffs::tyre_load`]; `plain` is the promise that [`Coeffs::is_plain`] holds (no
    /// unilateral tyre), which an inlined caller with a constant `plain` folds away.
    #[inline(always)]
    pub fn tyre_load_as(&self, plain: bool, x: &[T; N_STATE], w: &Inputs<T>) -> [T; 4] {
        let mut load = [x[0]; 4];
        for i in 0..4 {
            let p = self.linear_tyre(i, x, w);
            load[i] = if !plain && self.has_unilateral {
                p.max(self.tyre_floor[i])
            } else {
                p
            };
        }
        load
    }

    /// Closed-loop derivative and the four actuator forces (N) at state `x`, inputs `w`.
    #[inline(always)]
    pub fn eval(&self, x: &[T; N_STATE], w: &Inputs<T>) -> ([T; N_STATE], [T; 4]) {
        let zero = T::splat(0.0);
        let (mut dx, mut f) = ([zero; N_STATE], CornerForces::zero());
        self.eval_into(x, w, &mut dx, &mut f);
        (dx, f.realised)
    }

    /// Whether the group runs the plain loop: no sensor noise, demand, user's linear law, state
    /// feedback, actuator lag or saturation, travel limit or unilateral tyre in any lane (a
    /// linear car under passive, PD, skyhook or LMFC control, the common case). The march is
    /// then compiled with those terms absent ([`Coeffs::eval_into_as`] with `PLAIN`). Damper
    /// curves, anti-roll bars and a lag-free semi-active damper stay in the plain loop behind
    /// their own flags.
    pub fn is_plain(&self) -> bool {
        !(self.has_noise
            || self.has_reference
            || self.lti.is_some()
            || self.has_state_gain
            || self.integrates_lag()
            || self.has_saturation
            || self.has_travel_limit
            || self.has_unilateral)
    }

    /// [`Coeffs::eval`] writing into caller-owned buffers (the hot path: no array moves).
    #[inline(always)]
    pub fn eval_into(
        &self,
        x: &[T; N_STATE],
        w: &Inputs<T>,
        dx: &mut [T; N_STATE],
        f: &mut CornerForces<T>,
    ) {
        self.eval_into_as::<false>(x, w, dx, f)
    }

    /// [`Coeffs::eval_into`], with the terms [`Coeffs::is_plain`] excludes compiled out when
    /// `PLAIN` (the caller's promise that `is_plain()` holds). Each such term is skipped here
    /// only where its flag would skip it at run time, so both forms give the same bits; the
    /// gain is the march's: ~20 % fewer cycles per step without the per-corner branches.
    #[inline(always)]
    pub fn eval_into_as<const PLAIN: bool>(
        &self,
        x: &[T; N_STATE],
        w: &Inputs<T>,
        dx: &mut [T; N_STATE],
        f: &mut CornerForces<T>,
    ) {
        // On the constant PLAIN itself, so the plain form generates one body, not five.
        if PLAIN {
            self.eval_into_at::<PLAIN, 0>(x, w, dx, f)
        } else {
            match self.padded_order() {
                0 => self.eval_into_at::<PLAIN, 0>(x, w, dx, f),
                8 => self.eval_into_at::<PLAIN, 8>(x, w, dx, f),
                16 => self.eval_into_at::<PLAIN, 16>(x, w, dx, f),
                _ => self.eval_into_at::<PLAIN, N_CTRL>(x, w, dx, f),
            }
        }
    }

    /// [`Coeffs::eval_into_as`] for a group whose padded order is `NC`
    /// ([`Coeffs::padded_order`]): the user's law is evaluated at that order only, so a march
    /// compiled per order holds one copy of the law's loops, not one per order.
    #[inline(always)]
    pub fn eval_into_at<const PLAIN: bool, const NC: usize>(
        &self,
        x: &[T; N_STATE],
        w: &Inputs<T>,
        dx: &mut [T; N_STATE],
        f: &mut CornerForces<T>,
    ) {
        debug_assert!(!PLAIN || self.is_plain());
        debug_assert_eq!(self.padded_order(), NC);
        let lti = if PLAIN { None } else { self.lti.as_deref() };
        // What the controller measures: the body states plus sensor noise.
        let (mut y, mut dy) = ([x[0], x[2], x[4]], [x[1], x[3], x[5]]);
        if !PLAIN && self.has_noise {
            for j in 0..3 {
                y[j] = y[j] + w.noise[2 * j];
                dy[j] = dy[j] + w.noise[2 * j + 1];
            }
        }
        let zero = T::splat(0.0);
        let mut u = [zero; 3];
        let mut dxm = [zero; 3];
        for j in 0..3 {
            let (yref, dyref) = if !PLAIN && self.has_reference {
                let xm = x[N_PLANT + j];
                dxm[j] = self.am[j] * xm + self.bm[j] * w.r[j];
                (
                    self.ku[j] * w.r[j] + self.km[j] * xm + self.kpm[j] * y[j],
                    self.ku[j] * w.dr[j] + self.km[j] * dxm[j] + self.kpm[j] * dy[j],
                )
            } else {
                (self.kpm[j] * y[j], self.kpm[j] * dy[j])
            };
            u[j] = self.gain[j] * (self.kp[j] * (yref - y[j]) + self.kd[j] * (dyref - dy[j]));
        }
        // The user's linear law: its measurements, then u = C xc + D y (forces or modal
        // demands); dxc = A xc + B y waits for the accelerations below.
        let mut lti_force = [zero; 4];
        if let Some(l) = lti {
            let mut ym = [zero; MAX_MEAS];
            for (k, m) in l.meas[..l.n_direct].iter().enumerate() {
                ym[k] = self.measure(*m, x, w, &y, &dy);
            }
            let yd = &ym[..l.n_direct];
            let mut um = [zero; 3];
            l.eval::<NC>(x, yd, dx, &mut um, &mut lti_force);
            if l.has_mode {
                for j in 0..3 {
                    u[j] = u[j] + um[j];
                }
            }
        }
        // The anti-roll bars' force on each corner, -(K / w^2) (d_i - d_j) (j the other corner of
        // the axle), from the travels as the loop below computes them.
        let mut bar = [zero; 4];
        if self.has_roll_bars {
            for axle in 0..2 {
                let (l, r) = (2 * axle, 2 * axle + 1);
                let zb_l = x[0] + self.lever[l] * x[2] + self.side[l] * x[4];
                let zb_r = x[0] + self.lever[r] * x[2] + self.side[r] * x[4];
                let m = self.roll_bar[axle] * ((zb_l - x[6 + 2 * l]) - (zb_r - x[6 + 2 * r]));
                (bar[l], bar[r]) = (zero - m, m);
            }
        }
        let (mut sum_f, mut sum_lf, mut sum_sf) = (zero, zero, zero);
        for i in 0..4 {
            let mut cmd =
                self.alloc[i][0] * u[0] + self.alloc[i][1] * u[1] + self.alloc[i][2] * u[2];
            if !PLAIN && self.has_state_gain {
                let k = &self.state_gain[i];
                let mut acc = k[0] * y[0] + k[1] * dy[0] + k[2] * y[1] + k[3] * dy[1];
                acc = acc + k[4] * y[2] + k[5] * dy[2];
                for j in 6..N_PLANT {
                    acc = acc + k[j] * x[j];
                }
                cmd = cmd - acc;
            }
            if lti.is_some_and(|l| l.has_force) {
                cmd = cmd + lti_force[i];
            }
            let zb = x[0] + self.lever[i] * x[2] + self.side[i] * x[4];
            let (zu, dzu) = (x[6 + 2 * i], x[7 + 2 * i]);
            let dzb = x[1] + self.lever[i] * x[3] + self.side[i] * x[5];
            let rate = dzb - dzu;
            f.realised[i] = if let Some(sa) = &self.semi {
                f.demand[i] = cmd;
                if !PLAIN && sa.lag {
                    // The coefficient state follows the one nearest the demand, c_min at v = 0
                    // (MODEL.md; the unselected quotient may be inf or NaN there, harmlessly).
                    let c = x[ACT + i];
                    let nearest = (zero - cmd / rate).max(sa.c_min).min(sa.c_max);
                    let target = rate.abs().gt_select(zero, nearest, sa.c_min);
                    dx[ACT + i] = (target - c) * sa.inv_tau;
                    zero - c * rate
                } else {
                    dx[ACT + i] = zero;
                    sa.nearest(cmd, rate)
                }
            } else {
                let out = if !PLAIN && self.has_lag {
                    let fa = x[ACT + i];
                    dx[ACT + i] = (self.act_omega * (cmd - fa)).clamp_sym(self.act_rate);
                    fa
                } else {
                    dx[ACT + i] = zero;
                    cmd
                };
                if !PLAIN && self.has_saturation {
                    out.clamp_sym(self.act_sat)
                } else {
                    out
                }
            };
            let travel = zb - zu;
            let mut force = f.realised[i] - self.k[i] * travel;
            if self.has_dampers {
                force = force - self.damper_force_at(i, rate);
            }
            if self.has_roll_bars {
                force = force + bar[i];
            }
            if !PLAIN && self.has_travel_limit {
                // The excess past the limit: exactly 0 within it (and for an unlimited lane,
                // limit inf), so the stop adds an exact `- 0` there; NaN stays NaN.
                let excess = travel - travel.clamp_sym(self.travel_limit);
                force = force - self.bump_stop * excess;
            }
            sum_f = sum_f + force;
            sum_lf = sum_lf + self.lever[i] * force;
            sum_sf = sum_sf + self.side[i] * force;
            dx[6 + 2 * i] = dzu;
            let mut tyre = -force - self.kt[i] * (zu - w.zr[i]);
            if self.has_tyre_damping {
                tyre = tyre - self.ct[i] * (dzu - w.dzr[i]);
            }
            if !PLAIN && self.has_unilateral {
                // Airborne where the tyre would pull (dynamic force at or below -W_i): the wheel
                // then carries -F_i and the lost static support -W_i only. In contact, and on
                // linear lanes (floor -inf), the linear sum above is kept bit for bit.
                let floor = self.tyre_floor[i];
                let flying = -force + floor;
                tyre = floor.ge_select(self.linear_tyre(i, x, w), flying, tyre);
            }
            dx[7 + 2 * i] = tyre * self.inv_mu[i];
        }
        dx[0] = x[1];
        dx[1] = sum_f * self.inv_ms;
        dx[2] = x[3];
        dx[3] = sum_lf * self.inv_iyy;
        dx[4] = x[5];
        dx[5] = sum_sf * self.inv_ixx;
        dx[N_PLANT..ACT].copy_from_slice(&dxm);
        // Accelerations are known only now; they drive the controller states alone (D has
        // zero columns for them).
        if let Some(l) = lti.filter(|l| l.n_direct < l.meas.len()) {
            let (n, stride) = (l.order, l.stride);
            for k in l.n_direct..l.meas.len() {
                if let Measurement::BodyAccel(j) = l.meas[k] {
                    let acc = [dx[1 + 2 * j]];
                    let dxc = &mut dx[CTRL..CTRL + n];
                    LtiLanes::add_columns(dxc, &l.b[k * stride..k * stride + n], &acc);
                }
            }
        }
    }
}
