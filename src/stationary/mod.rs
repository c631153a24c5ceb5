//! Stationary initial states: where a linear closed loop driven by a road would be at t = 0
//! had it been driving that road forever, so that statistics from t = 0 on are those of the
//! stationary response instead of a start-up transient.
//!
//! # Method
//!
//! A road made of spectral lines (an ISO 8608 [`RoadLines`] comb, or one sine) drives the loop
//! `dx = A x + B w` through the four corner heights and their rates. For a line
//! `Re(Z exp(2 pi i n x))` the front wheels see `Re(Z exp(i w t))`, `w = 2 pi n v`, the rear
//! wheels the same delayed by `L / v`, i.e. times `exp(-2 pi i n L)`. The stationary response
//! of an asymptotically stable loop to it is `Re((i w I - A)^-1 B u(w) exp(i w t))`, so at t = 0
//!
//! ```text
//! x(0) = Re sum_lines (i w I - A)^-1 B u(w),
//! u(w) = g(n) (Z_L, Z_R, Z_L e, Z_R e, i w Z_L, i w Z_R, i w Z_L e, i w Z_R e),
//! ```
//!
//! `e = exp(-2 pi i n L)` and `g(n)` the amplitude factor of the road grid's linear interpolant
//! (`sqrt` of [`crate::road::iso8608::interpolation_gain`]; 1 for a road evaluated exactly, such as a sine). The
//! resolvent is applied through the eigen-decomposition `A = V diag(lambda) V^-1`:
//! `(i w I - A)^-1 B = V diag(1 / (i w - lambda)) V^-1 B`, which costs a few operations per
//! line and mode (a comb has ~2800 lines). The decomposition is checked against direct complex
//! solves at every mode's frequency; where the eigenvectors are too ill-conditioned for that
//! (e.g. the clustered poles of a Pade delay), every line is solved directly, in the
//! Hessenberg form `A = Q H Q^T` computed once: `(i w I - H) y = Q^T B u(w)` is one O(n^2)
//! elimination per line instead of an O(n^3) LU, and the sum over lines is mapped back by `Q`
//! once (slower than the modal sum, same result to rounding).
//!
//! The engine integrates the loop with RK4 and drives it with the interpolated road, whose
//! discrete steady state differs from this one by RK4's phase error (~(w h)^4 / 120 relative)
//! and the interpolant's images (each line's copies at `n + m / dx`, `m != 0`, of gain
//! `sinc^2(n dx + m)`, which the sum leaves out: they would multiply its cost for a part of
//! the state far below the ensemble's Monte-Carlo error). Tested road by road in
//! `tests/stationary.rs`: the loop driven from rest along the road's own line sum from far
//! back, integrated exactly, arrives at x = 0 in this state plus the images; ensemble means
//! against `random_response` in the Python suite.
//!
//! Only the road-driven part is made stationary: sensor noise and demands start from rest.
//!
//! Files: `lines` (a road's lines as the start reads them), `modal_sum` (the sum over them in
//! the eigenbasis, in SIMD lanes), `hessenberg` (the direct path); this file is the start.
//!
//! The `start_for_*` forms also drive a [`FilterPlan`] (the comfort filters) with each line's
//! body accelerations (`i w` times the heave, pitch and roll rates' amplitudes) in the same
//! pass over the lines, so that the filters start stationary too
//! ([`crate::comfort::stationary`], [`crate::march::metrics::FilterStart`]).

use nalgebra::DMatrix;
use rustfft::num_complex::Complex;

use crate::actuator::Actuator;
use crate::comfort::stationary::{FilterPlan, FilterStates, PlanLanes, BLOCK};
use crate::controller::Controller;
use crate::error::{Error, Result};
use crate::linear::{active_states, eigenvalues_of, eigenvector, state_space_with, N_INPUT};
use crate::march::dynamics::{ACT, CTRL, N_STATE};
use crate::road::iso8608::RoadLines;
use crate::road::SineRoad;
use crate::vehicle::{Vehicle, N_PLANT};

type C = Complex<f64>;

/// How a run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// Every state at rest (static equilibrium); a random road fades in over the warm-up.
    Rest,
    /// The stationary state of the loop's linear part on the run's road (random or sine
    /// roads; flat roads: rest).
    Stationary,
    /// Stationary on a random road whose loop is asymptotically stable, at rest otherwise.
    Auto,
}

impl Start {
    /// Parses "rest", "stationary" or "auto".
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "rest" => Ok(Start::Rest),
            "stationary" => Ok(Start::Stationary),
            "auto" => Ok(Start::Auto),
            other => Err(Error::invalid(
                "start",
                format!("{other:?}"),
                "\"stationary\", \"rest\" or None (stationary on random roads where the loop \
                 is asymptotically stable)",
            )),
        }
    }

    /// The name [`Start::from_name`] parses.
    pub fn name(self) -> &'static str {
        match self {
            Start::Rest => "rest",
            Start::Stationary => "stationary",
            Start::Auto => "auto",
        }
    }
}

/// Road inputs of the state-space model: heights (fl fr rl rr) then their rates.
const N_ROAD: usize = 8;

/// A real part below `-STABILITY_MARGIN * max(1, |lambda|)` counts as decaying: a loop with a
/// mode closer to the imaginary axis than that has no stationary response worth the name.
pub const STABILITY_MARGIN: f64 = 1e-9;

/// How a closed loop responds to road lines (see the module docs).
#[derive(Debug, Clone)]
pub struct StationaryResponse {
    /// Engine state index of each state of the model.
    idx: Vec<usize>,
    a: DMatrix<C>,
    /// n x 8: the road columns of B.
    b: DMatrix<C>,
    /// `Some` when the modal form is accurate: eigenvalues, eigenvectors (columns) and, per
    /// mode, the height and rate coefficients of `V^-1 B`.
    modal: Option<Modal>,
    /// The direct path's Hessenberg form, `Some` exactly when `modal` is `None`.
    hess: Option<HessenbergForm>,
}

mod hessenberg;
mod lines;
mod modal_sum;

use hessenberg::HessenbergForm;
pub use lines::LineInputs;
use lines::{line_inputs, sine_line};
use modal_sum::ModalSum;

#[derive(Debug, Clone)]
struct Modal {
    lambda: Vec<C>,
    v: DMatrix<C>,
    height: Vec<[C; 4]>,
    rate: Vec<[C; 4]>,
}

/// The slowest-decaying mode of a closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowestMode {
    /// Eigenvalue, rad/s (real part <= 0 for a stable loop).
    pub re: f64,
    pub im: f64,
}

impl SlowestMode {
    /// Time constant of its amplitude, s (infinite for an undamped mode).
    pub fn time_constant(&self) -> f64 {
        if self.re < 0.0 {
            -1.0 / self.re
        } else {
            f64::INFINITY
        }
    }

    /// Damped frequency, Hz.
    pub fn frequency(&self) -> f64 {
        self.im.abs() / (2.0 * std::f64::consts::PI)
    }

    /// Share of a window's mean square that a start-up transient of the stationary amplitude
    /// could still make up when the statistics start `warmup` s after the start and last
    /// `duration` s: `tau / (2 T) exp(-2 w / tau) (1 - exp(-2 T / tau))` (the mean over the
    /// window of a squared amplitude decaying as `exp(-t / tau)`, relative to a stationary
    /// mean square of 1). 1 for an undamped mode.
    pub fn transient_share(&self, warmup: f64, duration: f64) -> f64 {
        let tau = self.time_constant();
        if !tau.is_finite() {
            return 1.0;
        }
        let r = 2.0 * duration / tau;
        let window = if r < 1e-8 {
            1.0
        } else {
            (1.0 - (-r).exp()) / r
        };
        ((-2.0 * warmup / tau).exp() * window).min(1.0)
    }
}

/// The mode of `eigenvalues` with the largest real part.
pub fn slowest_mode(eigenvalues: &[(f64, f64)]) -> Option<SlowestMode> {
    eigenvalues
        .iter()
        .max_by(|p, q| p.0.total_cmp(&q.0).then(q.1.abs().total_cmp(&p.1.abs())))
        .map(|&(re, im)| SlowestMode { re, im: im.abs() })
}

/// Which states of `ss` the road inputs reach: those with a road column in B, and every state
/// coupled (a non-zero entry of A) to a reached one.
fn reachable_from_road(ss: &crate::linear::StateSpace) -> Vec<bool> {
    let n = ss.n;
    let mut reached: Vec<bool> = (0..n)
        .map(|i| (0..N_ROAD).any(|j| ss.b[i * N_INPUT + j] != 0.0))
        .collect();
    let mut stack: Vec<usize> = (0..n).filter(|&i| reached[i]).collect();
    while let Some(j) = stack.pop() {
        for i in 0..n {
            if !reached[i] && ss.a[i * n + j] != 0.0 {
                reached[i] = true;
                stack.push(i);
            }
        }
    }
    reached
}

fn lu_solve(m: DMatrix<C>, rhs: &DMatrix<C>) -> Option<DMatrix<C>> {
    m.lu().solve(rhs)
}

fn norm(m: &DMatrix<C>) -> f64 {
    m.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

impl Modal {
    /// `V diag(1 / (i w - lambda)) V^-1 B` (n x 8).
    fn resolvent(&self, omega: f64) -> DMatrix<C> {
        let n = self.lambda.len();
        let jw = C::new(0.0, omega);
        let d = DMatrix::from_fn(n, N_ROAD, |m, c| {
            let w = if c < 4 {
                self.height[m][c]
            } else {
                self.rate[m][c - 4]
            };
            w / (jw - self.lambda[m])
        });
        &self.v * d
    }
}

impl StationaryResponse {
    /// The response model of (vehicle, controller) with the linear part of `actuator`
    /// (saturation and rate limit left out). Errors, naming `start`, when the loop is not
    /// asymptotically stable: it then has no stationary response.
    pub fn new(vehicle: &Vehicle, controller: &Controller, actuator: &Actuator) -> Result<Self> {
        let (vehicle, controller, actuator) =
            crate::linear::linear_part(vehicle, controller, actuator);
        let (vehicle, controller, actuator) = (&vehicle, &controller, &actuator);
        let ss = state_space_with(vehicle, controller, actuator)?;
        // The LMFC reference model is driven by the demand alone, which a road run does not
        // have: it stays at rest, so its states (and their repeated eigenvalue am) are left
        // out and the plant is modelled with xm = 0.
        let all = active_states(controller, actuator);
        // Likewise a user's controller state that the road cannot reach (through any chain of
        // couplings) stays exactly at rest, e.g. a reference model driven by the demand only.
        let reach = reachable_from_road(&ss);
        let keep: Vec<usize> = (0..ss.n)
            .filter(|&k| !(N_PLANT..ACT).contains(&all[k]))
            .filter(|&k| all[k] < CTRL || reach[k])
            .collect();
        let n = keep.len();
        let a_re = DMatrix::from_fn(n, n, |i, j| ss.a[keep[i] * ss.n + keep[j]]);
        let ev = eigenvalues_of(a_re.clone())?;
        if let Some(&(re, im)) = ev
            .iter()
            .find(|&&(re, im)| re >= -STABILITY_MARGIN * re.hypot(im).max(1.0))
        {
            return Err(Error::invalid(
                "start",
                "\"stationary\"",
                format!(
                    "a closed loop whose every mode decays; the mode at {re:.4e} {im:+.4e}i \
                     rad/s does not, so it has no stationary response: add damping \
                     (csf, csr, ct) or control, or use start=\"rest\""
                ),
            ));
        }
        let a = a_re.map(|v| C::new(v, 0.0));
        let b_re = DMatrix::from_fn(n, N_ROAD, |i, j| ss.b[keep[i] * N_INPUT + j]);
        let mut out = StationaryResponse {
            idx: keep.iter().map(|&k| all[k]).collect(),
            a,
            b: b_re.map(|v| C::new(v, 0.0)),
            modal: None,
            hess: None,
        };
        out.modal = out.modal_form(&a_re, &ev);
        if out.modal.is_none() {
            out.hess = Some(HessenbergForm::new(&a_re, &b_re));
        }
        Ok(out)
    }

    /// Eigenvectors of `a` (the real form of `self.a`) by the engine's inverse iteration
    /// ([`eigenvector`]), `V^-1 B` by LU; `None` unless the modal resolvent matches direct
    /// solves to 1e-9 at every mode's own frequency (where it is most sensitive) and at a few
    /// others.
    fn modal_form(&self, a: &DMatrix<f64>, ev: &[(f64, f64)]) -> Option<Modal> {
        let n = self.a.nrows();
        let mut lambda: Vec<C> = Vec::with_capacity(n);
        let mut cols: Vec<nalgebra::DVector<C>> = Vec::with_capacity(n);
        for &(re, im) in ev {
            if im < 0.0 {
                continue; // the conjugate of a mode with im > 0, added with it
            }
            let l = C::new(re, im);
            let v = nalgebra::DVector::from_vec(eigenvector(a, (re, im))?);
            if im > 0.0 {
                lambda.push(l.conj());
                cols.push(v.map(|z| z.conj()));
            }
            lambda.push(l);
            cols.push(v);
        }
        if lambda.len() != n {
            return None;
        }
        let v = DMatrix::from_columns(&cols);
        let w = lu_solve(v.clone(), &self.b)?;
        let modal = Modal {
            height: (0..n).map(|m| std::array::from_fn(|c| w[(m, c)])).collect(),
            rate: (0..n)
                .map(|m| std::array::from_fn(|c| w[(m, 4 + c)]))
                .collect(),
            lambda,
            v,
        };
        let mut probes: Vec<f64> = modal.lambda.iter().map(|l| l.im.abs()).collect();
        probes.extend([0.0, 1.0, 60.0, 400.0]);
        for omega in probes {
            let direct = self.resolvent_direct(omega)?;
            let via = modal.resolvent(omega);
            if norm(&(&via - &direct)) > 1e-9 * norm(&direct) {
                return None;
            }
        }
        Some(modal)
    }

    /// `(i w I - A)^-1 B` (n x 8) by one complex LU.
    fn resolvent_direct(&self, omega: f64) -> Option<DMatrix<C>> {
        let n = self.a.nrows();
        let m = DMatrix::from_diagonal_element(n, n, C::new(0.0, omega)) - &self.a;
        lu_solve(m, &self.b)
    }

    /// The same model with its modal form dropped: every line solved directly (the modal
    /// path's reference in tests).
    #[cfg(test)]
    fn direct_only(&self) -> Self {
        let re = |m: &DMatrix<C>| m.map(|z| z.re);
        StationaryResponse {
            modal: None,
            hess: Some(HessenbergForm::new(&re(&self.a), &re(&self.b))),
            ..self.clone()
        }
    }

    /// Whether the fast modal path is in use (false: every line is solved directly).
    pub fn is_modal(&self) -> bool {
        self.modal.is_some()
    }

    /// The stationary state at t = 0 for a car at `speed` (m/s) with `wheelbase` (m) whose
    /// front axle is at x = 0, driven by `lines` on a grid of spacing `grid_dx` (m; `None`
    /// for a road evaluated exactly).
    pub fn state_for_lines(
        &self,
        lines: &RoadLines,
        grid_dx: Option<f64>,
        speed: f64,
        wheelbase: f64,
    ) -> [f64; N_STATE] {
        self.state_for(line_inputs(lines, grid_dx, wheelbase), speed)
    }

    /// [`Self::state_for_lines`] from the lines' [`LineInputs`], computed once for a road
    /// that several runs start on: the same bits.
    pub fn state_for_inputs(&self, inputs: &LineInputs, speed: f64) -> [f64; N_STATE] {
        self.state_for(inputs.inputs.iter().copied(), speed)
    }

    /// The steady state at t = 0 on a sine road (the road is evaluated exactly).
    pub fn state_for_sine(&self, road: &SineRoad, speed: f64, wheelbase: f64) -> [f64; N_STATE] {
        self.state_for(std::iter::once(sine_line(road, wheelbase)), speed)
    }

    /// [`Self::state_for_inputs`], and the stationary states of `plan`'s filters driven by
    /// the body accelerations at the CG (heave m/s^2, pitch and roll rad/s^2, the plan's three
    /// signals): [`crate::march::metrics::FilterStart`] starts the comfort filters from them. Per
    /// channel, per section `(s1, s2)`; without a plan, none (the state is the same bits
    /// either way).
    pub fn start_for_inputs(
        &self,
        inputs: &LineInputs,
        speed: f64,
        plan: Option<&FilterPlan>,
    ) -> ([f64; N_STATE], Option<FilterStates>) {
        self.state_and_filters(inputs.inputs.iter().copied(), speed, plan)
    }

    /// [`Self::start_for_inputs`] straight from the lines.
    pub fn start_for_lines(
        &self,
        lines: &RoadLines,
        grid_dx: Option<f64>,
        speed: f64,
        wheelbase: f64,
        plan: Option<&FilterPlan>,
    ) -> ([f64; N_STATE], Option<FilterStates>) {
        self.state_and_filters(line_inputs(lines, grid_dx, wheelbase), speed, plan)
    }

    /// [`Self::state_for_sine`] with the filters' states, as [`Self::start_for_inputs`].
    pub fn start_for_sine(
        &self,
        road: &SineRoad,
        speed: f64,
        wheelbase: f64,
        plan: Option<&FilterPlan>,
    ) -> ([f64; N_STATE], Option<FilterStates>) {
        self.state_and_filters(std::iter::once(sine_line(road, wheelbase)), speed, plan)
    }

    /// `Re sum (i w I - A)^-1 B u(w)` over lines `(n, corner inputs)` (see the module docs).
    fn state_for(&self, lines: impl Iterator<Item = (f64, [C; 4])>, speed: f64) -> [f64; N_STATE] {
        self.state_and_filters(lines, speed, None).0
    }

    /// Where the model keeps engine state `i` (None when it is not modelled: at rest).
    fn position(&self, i: usize) -> Option<usize> {
        self.idx.iter().position(|&k| k == i)
    }

    /// [`Self::state_for`], and with `plan` its filters' states under each line's body
    /// accelerations (`i w` times the heave, pitch and roll rates' amplitudes).
    fn state_and_filters(
        &self,
        lines: impl Iterator<Item = (f64, [C; 4])>,
        speed: f64,
        plan: Option<&FilterPlan>,
    ) -> ([f64; N_STATE], Option<FilterStates>) {
        let n_states = self.a.nrows();
        let two_pi = 2.0 * std::f64::consts::PI;
        let zero = C::new(0.0, 0.0);
        let mut x = vec![zero; n_states];
        let rates = BODY_RATES.map(|i| self.position(i));
        let filters = match &self.modal {
            Some(m) => {
                let rows = plan.is_some().then(|| {
                    rates.map(|p| {
                        (0..n_states)
                            .map(|k| p.map_or(zero, |p| m.v[(p, k)]))
                            .collect::<Vec<C>>()
                    })
                });
                let (q, filters) = ModalSum {
                    modal: m,
                    lines,
                    speed,
                    rows: rows.as_ref(),
                    plan,
                }
                .run_on_best();
                for (i, xi) in x.iter_mut().enumerate() {
                    for k in 0..n_states {
                        *xi += m.v[(i, k)] * q[k];
                    }
                }
                filters
            }
            None => {
                // In Q's coordinates, summed over the lines, then mapped back once.
                let hess = self
                    .hess
                    .as_ref()
                    .expect("the direct path has its Hessenberg form");
                let mut sum = vec![zero; n_states];
                let (mut m, mut y) = (Vec::new(), Vec::new());
                // The filters take the lines eight at a time, as on the modal path.
                let mut filters = plan.map(PlanLanes::<f64>::new);
                let mut block = [(0.0, [(0.0, 0.0); 3]); BLOCK];
                let mut count = 0;
                let mut flush = |block: &[(f64, [(f64, f64); 3]); BLOCK], count: usize| {
                    if let Some(f) = filters.as_mut() {
                        let omega = std::array::from_fn(|j| block[j].0);
                        f.start_block(&omega);
                        for (j, (w, a)) in block.iter().enumerate().take(count) {
                            f.add(j, *w, a);
                        }
                    }
                };
                for (n, h) in lines {
                    // a line at an eigenvalue cannot occur in a loop checked asymptotically
                    // stable; if rounding made it singular, the line is left out
                    let omega = two_pi * n * speed;
                    if hess.add_line(omega, &h, &mut m, &mut y, &mut sum) && plan.is_some() {
                        let jw = C::new(0.0, omega);
                        let accel = rates.map(|p| {
                            let r: C = p.map_or(zero, |p| {
                                (0..n_states).map(|k| hess.q[(p, k)] * y[k]).sum()
                            });
                            let a = jw * r;
                            (a.re, a.im)
                        });
                        block[count] = (omega, accel);
                        count += 1;
                        if count == BLOCK {
                            flush(&block, count);
                            count = 0;
                        }
                    }
                }
                if count > 0 {
                    block[count..].fill((0.0, [(0.0, 0.0); 3]));
                    flush(&block, count);
                }
                for (i, xi) in x.iter_mut().enumerate() {
                    for (k, sk) in sum.iter().enumerate() {
                        *xi += hess.q[(i, k)] * sk;
                    }
                }
                filters.map(|f| f.finish())
            }
        };
        let mut out = [0.0; N_STATE];
        for (k, &i) in self.idx.iter().enumerate() {
            out[i] = x[k].re;
        }
        (out, filters)
    }
}

/// Engine states whose derivatives the comfort filters take: the heave, pitch and roll rates.
const BODY_RATES: [usize; 3] = [
    crate::vehicle::idx::HEAVE_RATE,
    crate::vehicle::idx::PITCH_RATE,
    crate::vehicle::idx::ROLL_RATE,
];

#[cfg(test)]
mod tests {
    use super::modal_sum::modal_sum_complex;
    use super::*;
    use crate::controller::{Lmfc, Pd};
    use crate::road::iso8608::sinc;
    use crate::road::iso8608::{Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass};

    fn damped() -> Vehicle {
        Vehicle {
            csf: 1500.0,
            csr: 1400.0,
            ..Vehicle::default()
        }
    }

    /// Lines of road `index` as `state_for_lines` feeds them to the modal sum.
    fn comb(index: u64) -> (RoadLines, f64) {
        let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap();
        let road = RandomRoad::new(spec, 1000.0).unwrap();
        let gen = Iso8608Generator::new(road).unwrap();
        let mut lines = RoadLines::default();
        gen.lines_into(4, index, &mut lines);
        (lines, road.grid_dx())
    }

    #[test]
    fn vectorised_modal_sum_is_the_complex_loop_bit_for_bit() {
        // compares with: the num_complex loop it replaced (modal_sum_complex), on every SIMD
        // path this CPU has, for an LMFC loop (14 modes: one chunk of 8 and a padded one) and
        // one with an actuator lag (more modes)
        let lag = Actuator {
            bandwidth: Some(15.0),
            ..Actuator::IDEAL
        };
        let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
        for act in [Actuator::IDEAL, lag] {
            let resp = StationaryResponse::new(&Vehicle::default(), &lmfc, &act).unwrap();
            let m = resp.modal.as_ref().expect("modal");
            let (lines, dx) = comb(3);
            let it = || {
                (0..lines.left.len()).map(|i| {
                    let g = sinc(lines.wavenumber(i) * dx);
                    (lines.wavenumber(i), lines.left[i] * g, lines.right[i] * g)
                })
            };
            let corners = |n: f64, zl: C, zr: C| {
                let e = C::from_polar(1.0, -2.0 * std::f64::consts::PI * n * 3.1);
                [zl, zr, zl * e, zr * e]
            };
            let want = modal_sum_complex(m, it(), corners, 20.0);
            for s in crate::simd::Simd::all_supported() {
                let got = ModalSum {
                    modal: m,
                    lines: it().map(|(n, zl, zr)| (n, corners(n, zl, zr))),
                    speed: 20.0,
                    rows: None,
                    plan: None,
                }
                .run_on(s)
                .0;
                assert_eq!(got.len(), want.len());
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!(g.re.to_bits(), w.re.to_bits(), "{}", s.name());
                    assert_eq!(g.im.to_bits(), w.im.to_bits(), "{}", s.name());
                }
            }
        }
    }

    #[test]
    fn modal_sum_equals_direct_solves() {
        // compares with: this module's direct path (one Hessenberg solve per line, itself
        // tested against an LU per line below), on a whole ISO comb: 1e-9 relative. This is the modal path
        // against the module's own fallback; the reference written independently from
        // `state_space` (and the time-domain drive from far back) is tests/stationary.rs.
        for (car, ctrl) in [
            (damped(), Controller::Pd(Pd::new(20.0, 5.0).unwrap())),
            (
                Vehicle::default(),
                Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap()),
            ),
        ] {
            let resp = StationaryResponse::new(&car, &ctrl, &Actuator::IDEAL).unwrap();
            assert!(resp.is_modal());
            let spec =
                Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap();
            let road = RandomRoad::new(spec, 1000.0).unwrap();
            let gen = Iso8608Generator::new(road).unwrap();
            let mut lines = RoadLines::default();
            gen.lines_into(4, 2, &mut lines);
            let got = resp.state_for_lines(&lines, Some(road.grid_dx()), 20.0, car.wheelbase());
            let direct = resp.direct_only();
            let want = direct.state_for_lines(&lines, Some(road.grid_dx()), 20.0, car.wheelbase());
            let scale = want.iter().map(|v| v * v).sum::<f64>().sqrt();
            for i in 0..N_STATE {
                assert!((got[i] - want[i]).abs() <= 1e-9 * scale, "state {i}");
            }
            // The comfort filters' starts: the body accelerations from the modes (V's rows)
            // against those from each line's direct solve (Q's rows), 1e-9 of each channel.
            let plan = crate::march::metrics::FilterStart::plan(1e-3).unwrap();
            let dx = Some(road.grid_dx());
            let (x, got) = resp.start_for_lines(&lines, dx, 20.0, car.wheelbase(), Some(&plan));
            let got = got.expect("a plan gives states");
            assert_eq!(x, resp.state_for_lines(&lines, dx, 20.0, car.wheelbase()));
            let (_, want) = direct.start_for_lines(&lines, dx, 20.0, car.wheelbase(), Some(&plan));
            let want = want.expect("a plan gives states");
            for (g, w) in got.iter().zip(&want) {
                let scale = w.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
                assert!(scale > 0.0);
                for (a, b) in g.iter().flatten().zip(w.iter().flatten()) {
                    assert!((a - b).abs() <= 1e-9 * scale, "{g:?} vs {w:?}");
                }
            }
        }
    }

    #[test]
    fn hessenberg_solve_is_the_lu_solve() {
        // compares with: one complex LU of (i w I - A) per frequency (nalgebra's, on the
        // model's own A and B), at each mode's frequency and off them: 1e-11 relative.
        let car = damped();
        let ctrl = Controller::Pd(Pd::new(20.0, 5.0).unwrap());
        let resp = StationaryResponse::new(&car, &ctrl, &Actuator::IDEAL)
            .unwrap()
            .direct_only();
        let hess = resp.hess.as_ref().unwrap();
        let n = resp.a.nrows();
        let h = [
            C::new(0.3, -0.1),
            C::new(-0.2, 0.5),
            C::new(0.1, 0.1),
            C::new(0.7, 0.0),
        ];
        for omega in [0.0, 0.5, 6.3, 9.4 * 2.0 * std::f64::consts::PI, 60.0, 900.0] {
            let mut sum = vec![C::new(0.0, 0.0); n];
            assert!(hess.add_line(omega, &h, &mut Vec::new(), &mut Vec::new(), &mut sum));
            let got = &hess.q.map(|v| C::new(v, 0.0)) * nalgebra::DVector::from_vec(sum);
            let mut u = nalgebra::DVector::from_element(N_ROAD, C::new(0.0, 0.0));
            for c in 0..4 {
                u[c] = h[c];
                u[4 + c] = C::new(0.0, omega) * h[c];
            }
            let want = resp.resolvent_direct(omega).unwrap() * u;
            let scale = want.norm();
            assert!((got - &want).norm() <= 1e-11 * scale, "omega {omega}");
        }
    }

    #[test]
    fn undamped_loop_has_no_stationary_state() {
        // The paper's car with no control has purely imaginary eigenvalues.
        match StationaryResponse::new(&Vehicle::default(), &Controller::Passive, &Actuator::IDEAL) {
            Err(Error::InvalidParameter { name, allowed, .. }) => {
                assert_eq!(name, "start");
                assert!(allowed.contains("rest"), "{allowed}");
            }
            other => panic!("expected an error, got {other:?}"),
        }
    }

    #[test]
    fn transient_share_closed_form() {
        // Against the window mean of exp(-2 t / tau) integrated numerically (midpoint rule).
        let m = SlowestMode { re: -0.5, im: 3.0 };
        let (w, t) = (1.0, 10.0);
        let steps = 200_000;
        let h = t / steps as f64;
        let num: f64 = (0..steps)
            .map(|i| (-2.0 * (w + (i as f64 + 0.5) * h) * 0.5).exp() * h)
            .sum::<f64>()
            / t;
        assert!((m.transient_share(w, t) - num).abs() < 1e-9);
        assert_eq!(
            SlowestMode { re: 0.0, im: 1.0 }.transient_share(5.0, 5.0),
            1.0
        );
        let slow = slowest_mode(&[(-3.0, 1.0), (-0.01, 59.0), (-0.01, -59.0), (-80.0, 0.0)]);
        assert_eq!(
            slow,
            Some(SlowestMode {
                re: -0.01,
                im: 59.0
            })
        );
    }
}

#[cfg(test)]
mod timing {
    use super::modal_sum::modal_sum_complex;
    use super::*;
    use crate::controller::Lmfc;
    use crate::road::iso8608::{
        Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass, TwoTrackProfile,
        DEFAULT_ROAD_LENGTH,
    };

    #[test]
    #[ignore = "timing; run with --ignored --nocapture in release"]
    fn time_parts() {
        let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap();
        let road = RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap();
        let mut gen = Iso8608Generator::new(road).unwrap();
        let car = Vehicle::default();
        let ctrl = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
        let t = std::time::Instant::now();
        let resp = StationaryResponse::new(&car, &ctrl, &Actuator::IDEAL).unwrap();
        let t_new = t.elapsed().as_secs_f64();
        let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
        let n = 200;
        let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
        let mut acc = 0.0;
        for r in 0..n {
            let t = std::time::Instant::now();
            gen.lines_into(1, r, &mut lines);
            a += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            gen.synthesize_into(&lines, -3.1, 220.0, &mut p).unwrap();
            b += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            let x = resp.state_for_lines(&lines, Some(gen.dx()), 20.0, 3.1);
            c += t.elapsed().as_secs_f64();
            acc += x[0] + p.left[10];
        }
        // The modal sum alone, vectorised against the complex loop, interleaved.
        let m = resp.modal.as_ref().unwrap();
        let it =
            || (0..lines.left.len()).map(|i| (lines.wavenumber(i), lines.left[i], lines.right[i]));
        let corners = |n: f64, zl: C, zr: C| {
            let e = C::from_polar(1.0, -n);
            [zl, zr, zl * e, zr * e]
        };
        let (mut t_vec, mut t_cx) = (0.0, 0.0);
        for _ in 0..n {
            let t = std::time::Instant::now();
            let a = ModalSum {
                modal: m,
                lines: it().map(|(n, zl, zr)| (n, corners(n, zl, zr))),
                speed: 20.0,
                rows: None,
                plan: None,
            }
            .run_on_best()
            .0;
            t_vec += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            let b = modal_sum_complex(m, it(), corners, 20.0);
            t_cx += t.elapsed().as_secs_f64();
            acc += a[0].re + b[0].re;
        }
        let ms = |v: f64| v / n as f64 * 1e3;
        println!(
            "modal sum per road: vectorised {:.3} ms, complex loop {:.3} ms",
            ms(t_vec),
            ms(t_cx)
        );
        println!(
            "new {:.3} ms (modal {}); per road: lines {:.3} ms, synthesis {:.3} ms, x0 {:.3} ms ({acc:e})",
            t_new * 1e3,
            resp.is_modal(),
            ms(a),
            ms(b),
            ms(c)
        );
    }
}
