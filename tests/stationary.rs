//! The stationary start, road by road (issue 24).
//!
//! A random road is its comb of lines, `z(x) = Re sum_k Z_k exp(2 pi i n_k x)`, for every x,
//! x < 0 included, and the car drives the linear interpolant of that road on its grid. Had
//! the car always driven it, its state at x = 0 would be what the loop reaches when driven
//! from rest from far back. Each case here computes that state in the time domain, with
//! nothing from `damperx::stationary`:
//!
//! - the heights are the grid the engine synthesises and the march reads, checked here
//!   against the line sum (`TestRoad`);
//! - the loop `dx = A x + B w` (`damperx::linear::state_space_with`, itself tested against
//!   MODEL.md in `closed_loop.rs`) is driven by that interpolant from rest at x = -X and
//!   integrated exactly: between two consecutive kinks of the four corner inputs (front grid
//!   points and rear grid points, L behind) every input is linear in time, so one matrix
//!   exponential of the loop augmented with the inputs and their slopes is the exact step
//!   (`Drive`). No step size, no RK4 error.
//! - X (the distance of 12 s) is long enough that the start-up transient has decayed below
//!   1e-9 of every state: asserted through the exact propagator over X, not assumed.
//!
//! That state must equal the engine's stationary start for the same road (`StationaryResponse`,
//! and the t = 0 sample of the batch's own run of that road, bit for bit) to `REL` = 1e-6 of
//! each state's scale, once the part the start leaves out by design is added: the grid
//! interpolant's images at `n + m / dx` (m != 0; see `damperx::stationary`), summed here in
//! closed form and by one complex LU per line and image (`images_sum`). The start itself
//! must equal the sum of the lines' fundamentals written here from `state_space`, one
//! complex LU per line (`lu_sum`), to 1e-9. Measured (2 roads per case): the residual is
//! 2e-10 to 1e-8 of the scale (3e-7 with the preview, whose filter states converge more
//! slowly in m); the images alone are 3e-5 to 6e-4 of the scale (wheel rates the most), and
//! up to 1.7 % in the preview's filter states that read the road rate directly.
//!
//! Cases: damped cars (with tyre damping) under PD at 10, 20 and 30 m/s; isotropic,
//! independent and identical tracks; the built-in LMFC (its reference model at rest); a
//! user's LTI law with a state the road reaches and an integrator of the demand it cannot
//! (dropped from the start, else the start would not exist: the loop has an eigenvalue at 0);
//! the rear-axle preview; an actuator lag; and non-linear runs (saturation, a rate limit,
//! unilateral tyres, bump stops), which start from their linear part's stationary state, bit
//! for bit. The default 1 km ISO road (2822 lines) is compared with the LU sum alone. About
//! 4.5 s of CPU in the `ci` profile, 2.2 s of it the preview's 34-state LU solves.

use std::sync::Arc;

use damperx::actuator::{Actuator, Hardware};
use damperx::controller::lti::{Lti, Matrix};
use damperx::ensemble::{Batch, BatchRoad};
use damperx::linear::{active_states, state_space_with, StateSpace, N_INPUT};
use damperx::march::dynamics::{ACT, CTRL, N_STATE};
use damperx::road::iso8608::{
    Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass, RoadLines, TwoTrackProfile,
    DEFAULT_ROAD_LENGTH,
};
use damperx::stationary::{Start, StationaryResponse};
use damperx::vehicle::{TyreModel, N_PLANT};
use damperx::{Controller, Lmfc, Pd, Vehicle};
use nalgebra::{Complex, DMatrix, DVector};

type C = Complex<f64>;

const SEED: u64 = 24;
/// Roads compared per case.
const ROADS: u64 = 2;
/// Largest |got - want| per state, relative to that state's scale (its largest |value| over
/// the roads of the case), for the start against the time-domain state.
const REL: f64 = 1e-6;
/// Image orders summed by LU, |m| <= IMAGES ([`images_sum`]: the terms left fall as 1/m^4).
const IMAGES: i32 = 8;

/// `sin(pi y) / (pi y)`, written here.
fn sinc(y: f64) -> f64 {
    if y == 0.0 {
        1.0
    } else {
        let p = std::f64::consts::PI * y;
        p.sin() / p
    }
}

/// A class C road whose band starts at 0.02 cycle/m (ISO: 0.011), so its comb has ~560 lines
/// instead of 2822 and the per-line reference stays cheap; the stationary start reads any
/// road's lines the same way.
fn road(coherence: Coherence) -> RandomRoad {
    let spec = Iso8608::new(RoadClass::C, 2.0, 0.02, 2.83, coherence).unwrap();
    RandomRoad::new(spec, 200.0).unwrap()
}

fn isotropic() -> Coherence {
    Coherence::Isotropic { track_width: 1.59 }
}

fn damped() -> Vehicle {
    Vehicle {
        csf: 1500.0,
        csr: 1400.0,
        ct: 50.0.into(),
        ..Vehicle::default()
    }
}

/// Both tracks' heights at `x`: the road's definition, `Re sum Z_k exp(2 pi i n_k x)`.
fn line_sum(lines: &RoadLines, x: f64) -> (f64, f64) {
    let (mut l, mut r) = (0.0, 0.0);
    for i in 0..lines.left.len() {
        let n = ((lines.k_first + i) as f64 + lines.offset) * lines.spacing;
        let e = C::from_polar(1.0, 2.0 * std::f64::consts::PI * n * x);
        l += (lines.left[i] * e).re;
        r += (lines.right[i] * e).re;
    }
    (l, r)
}

/// One road: its lines, and its heights on the grid points `j dx`, `j_lo..=1`.
struct TestRoad {
    lines: RoadLines,
    j_lo: i64,
    left: Vec<f64>,
    right: Vec<f64>,
}

impl TestRoad {
    /// Road `index` of [`SEED`] back to `x_lo` (m, < 0): the grid the engine synthesises (by
    /// FFT) and the march reads, checked against the line sum (the road's definition) at every
    /// 16th point and the last 64, to 1e-12 of the road's RMS.
    fn new(road: RandomRoad, index: u64, x_lo: f64) -> TestRoad {
        let mut gen = Iso8608Generator::new(road).unwrap();
        let dx = gen.dx();
        let mut lines = RoadLines::default();
        gen.lines_into(SEED, index, &mut lines);
        let mut grid = TwoTrackProfile::default();
        gen.synthesize_into(&lines, x_lo, 0.0, &mut grid).unwrap();
        let j_lo = (grid.x0 / dx).round() as i64;
        let last = grid.left.len() - 1;
        assert_eq!(j_lo + last as i64, 1, "the grid ends one point past x = 0");
        let rms = (grid.left.iter().map(|v| v * v).sum::<f64>() / grid.len() as f64).sqrt();
        for k in (0..=last).filter(|&k| k % 16 == 0 || k + 64 > last) {
            let x = (j_lo + k as i64) as f64 * dx;
            let (l, r) = line_sum(&lines, x);
            assert!(
                (grid.left[k] - l).abs() < 1e-12 * rms && (grid.right[k] - r).abs() < 1e-12 * rms,
                "the engine's grid at x = {x} m is not the line sum"
            );
        }
        TestRoad {
            lines,
            j_lo,
            left: grid.left,
            right: grid.right,
        }
    }

    /// (left, right) height at grid point j.
    fn at(&self, j: i64) -> (f64, f64) {
        let k = (j - self.j_lo) as usize;
        (self.left[k], self.right[k])
    }
}

/// The loop driven by a road's grid interpolant, integrated exactly (module docs).
struct Drive {
    n: usize,
    /// Propagators over the two kinds of stretch between kinks, n x (n + 8): the top rows of
    /// `exp(M h)` for `M = [[A, B_height, B_rate], [0, 0, I], [0, 0, 0]]`, which act on
    /// `(x, heights at the stretch's start, rates)`.
    first: DMatrix<f64>,
    second: DMatrix<f64>,
    /// Where the rear axle is on its grid: `wheelbase = q dx + phi`, `0 <= phi < dx`.
    q: i64,
    phi: f64,
    speed: f64,
    dx: f64,
}

impl Drive {
    fn new(ss: &StateSpace, dx: f64, speed: f64, wheelbase: f64) -> Drive {
        let n = ss.n;
        let mut m = DMatrix::<f64>::zeros(n + 8, n + 8);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = ss.a[i * n + j];
            }
            for j in 0..8 {
                m[(i, n + j)] = ss.b[i * N_INPUT + j];
            }
        }
        for c in 0..4 {
            m[(n + c, n + 4 + c)] = 1.0;
        }
        let q = (wheelbase / dx).floor() as i64;
        let phi = wheelbase - q as f64 * dx;
        let top = |h: f64| (&m * h).exp().rows(0, n).into_owned();
        Drive {
            n,
            first: top(phi / speed),
            second: top((dx - phi) / speed),
            q,
            phi,
            speed,
            dx,
        }
    }

    /// The inputs at the start of a stretch: heights (fl fr rl rr) and rates, for the front
    /// axle at `front` (grid segment `jf`, fraction `uf`) and the rear at segment `jr`,
    /// fraction `ur`.
    fn inputs(&self, road: &TestRoad, (jf, uf): (i64, f64), (jr, ur): (i64, f64)) -> [f64; 8] {
        let seg = |j: i64, u: f64| {
            let (a, b) = (road.at(j), road.at(j + 1));
            let h = (a.0 + u * (b.0 - a.0), a.1 + u * (b.1 - a.1));
            let s = ((b.0 - a.0) / self.dx, (b.1 - a.1) / self.dx);
            (h, s)
        };
        let (hf, sf) = seg(jf, uf);
        let (hr, sr) = seg(jr, ur);
        let v = self.speed;
        [
            hf.0,
            hf.1,
            hr.0,
            hr.1,
            v * sf.0,
            v * sf.1,
            v * sr.0,
            v * sr.1,
        ]
    }

    fn step(&self, e: &DMatrix<f64>, x: &DVector<f64>, w: [f64; 8]) -> DVector<f64> {
        let mut z = DVector::zeros(self.n + 8);
        z.rows_mut(0, self.n).copy_from(x);
        for (k, v) in w.iter().enumerate() {
            z[self.n + k] = *v;
        }
        e * z
    }

    /// The state at x = 0, driven from rest with the front axle at grid point `-cells`.
    fn driven_from_rest(&self, road: &TestRoad, cells: i64) -> DVector<f64> {
        let mut x = DVector::zeros(self.n);
        let u = self.phi / self.dx;
        for j in -cells..0 {
            // Front axle on segment j throughout; the rear reaches a grid point after phi.
            if self.phi > 0.0 {
                let w = self.inputs(road, (j, 0.0), (j - self.q - 1, 1.0 - u));
                x = self.step(&self.first, &x, w);
            }
            let w = self.inputs(road, (j, u), (j - self.q, 0.0));
            x = self.step(&self.second, &x, w);
        }
        x
    }

    /// The state propagator over `cells` grid cells (how much of the state at x = -X is
    /// left at x = 0), by repeated squaring.
    fn decay(&self, cells: i64) -> DMatrix<f64> {
        let n = self.n;
        let cell = self.second.columns(0, n) * self.first.columns(0, n);
        let (mut p, mut base, mut k) = (DMatrix::identity(n, n), cell, cells);
        while k > 0 {
            if k & 1 == 1 {
                p = &base * &p;
            }
            base = &base * &base;
            k >>= 1;
        }
        p
    }
}

/// `Re sum_lines (i w I - A)^-1 B u`, `u` the line's corner heights `g (Z_L, Z_R, Z_L e, Z_R e)`
/// and their rates `i w` times those, `g = sinc^2(n dx)` the interpolant's gain at the line,
/// `e = exp(-2 pi i n L)` the rear delay, by one complex LU per line: the start as
/// `damperx::stationary` defines it, written here from `state_space`.
fn lu_sum(ss: &StateSpace, lines: &RoadLines, dx: f64, speed: f64, wheelbase: f64) -> DVector<f64> {
    let n = ss.n;
    let a = DMatrix::from_fn(n, n, |i, j| C::new(ss.a[i * n + j], 0.0));
    let b = DMatrix::from_fn(n, 8, |i, j| C::new(ss.b[i * N_INPUT + j], 0.0));
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut x = DVector::from_element(n, C::new(0.0, 0.0));
    for i in 0..lines.left.len() {
        let n0 = ((lines.k_first + i) as f64 + lines.offset) * lines.spacing;
        let g = sinc(n0 * dx).powi(2);
        let jw = C::new(0.0, two_pi * n0 * speed);
        let rear = C::from_polar(1.0, -two_pi * n0 * wheelbase);
        let (zl, zr) = (lines.left[i] * g, lines.right[i] * g);
        let h = [zl, zr, zl * rear, zr * rear];
        let u = DVector::from_fn(8, |k, _| if k < 4 { h[k] } else { jw * h[k - 4] });
        let lhs = DMatrix::from_diagonal_element(n, n, jw) - &a;
        x += lhs.lu().solve(&(&b * u)).expect("jw is no eigenvalue");
    }
    x.map(|z| z.re)
}

/// The grid interpolant's images: for each line `Z exp(2 pi i n x)`, the interpolant of its
/// samples is `sum_m g_m Z exp(2 pi i n_m x)`, `n_m = n + m / dx`, `g_m = sinc^2(n dx + m)`;
/// the start keeps m = 0. The images' share of the state, `Re sum_{m != 0} (i w_m I - A)^-1
/// (B_h + i w_m B_r) h_m` (`h_m` the corner heights, rear ones `exp(-2 pi i n_m L)` behind),
/// is summed in a form whose terms fall as 1/m^4, by the identity `(i w I - A)^-1 =
/// 1 / (i w) + (i w I - A)^-1 A / (i w)` applied twice:
///
/// ```text
/// (i w I - A)^-1 (B_h + i w B_r) h = B_r h + C1 h / (i w) + (i w I - A)^-1 A C1 h / (i w),
/// C1 = B_h + A B_r.
/// ```
///
/// Summed over every m at once, the first term is `B_r` times the interpolant at the corner
/// (the samples' linear interpolation), the second `C1 / v` times its antiderivative in x,
/// `F(x) = sum_m g_m Z exp(2 pi i n_m x) / (2 pi i n_m)`, which is `F(0) = Z dx cot(pi n dx) /
/// (2 i)` at x = 0 (from `sum_m sinc^2(y + m) / (y + m) = pi cot(pi y)`), `exp(2 pi i n k dx)`
/// times that at grid point k, plus the interpolant's integral from there; less the m = 0
/// terms, both are exact. Only the third is truncated, at |m| <= IMAGES, by one complex LU
/// per line and image. (Summed as they stand, the terms of the states the road rates reach
/// directly, through tyre damping or a law reading `road_front_*_rate`, fall as 1/m^2:
/// ~1e-5 of the state would be left after 6 orders.)
fn images_sum(
    ss: &StateSpace,
    lines: &RoadLines,
    dx: f64,
    speed: f64,
    wheelbase: f64,
) -> DVector<f64> {
    let n = ss.n;
    let a_re = DMatrix::from_row_slice(n, n, &ss.a);
    let b_h = DMatrix::from_fn(n, 4, |i, j| ss.b[i * N_INPUT + j]);
    let b_r = DMatrix::from_fn(n, 4, |i, j| ss.b[i * N_INPUT + 4 + j]);
    let c1 = &b_h + &a_re * &b_r;
    let rhs = (&a_re * &c1).map(|v| C::new(v, 0.0));
    let a = a_re.map(|v| C::new(v, 0.0));
    let two_pi = 2.0 * std::f64::consts::PI;
    let pi = std::f64::consts::PI;
    let mut x = DVector::from_element(n, C::new(0.0, 0.0));
    // Corner heights (interpolant less fundamental) and their antiderivatives over v.
    let (mut e1, mut e2) = ([0.0; 4], [0.0; 4]);
    let (kr, tr) = {
        let p = -wheelbase / dx;
        (p.floor(), p - p.floor())
    };
    for i in 0..lines.left.len() {
        let n0 = ((lines.k_first + i) as f64 + lines.offset) * lines.spacing;
        let y = n0 * dx;
        for m in (-IMAGES..=IMAGES).filter(|&m| m != 0) {
            let nm = n0 + m as f64 / dx;
            let g = sinc(y + m as f64).powi(2);
            let jw = C::new(0.0, two_pi * nm * speed);
            let rear = C::from_polar(1.0, -two_pi * nm * wheelbase);
            let (zl, zr) = (lines.left[i] * g / jw, lines.right[i] * g / jw);
            let h = DVector::from_vec(vec![zl, zr, zl * rear, zr * rear]);
            let lhs = DMatrix::from_diagonal_element(n, n, jw) - &a;
            x += lhs.lu().solve(&(&rhs * h)).expect("jw is no eigenvalue");
        }
        let g0 = sinc(y).powi(2);
        for (track, z) in [lines.left[i], lines.right[i]].into_iter().enumerate() {
            let sample = |k: f64| z * C::from_polar(1.0, two_pi * n0 * k * dx);
            let f0 = z * dx / (C::new(0.0, 2.0) * (pi * y).tan());
            let fundamental = |x: f64| g0 * z * C::from_polar(1.0, two_pi * n0 * x);
            let integral = |x: f64| fundamental(x) / C::new(0.0, two_pi * n0);
            // Front corner at x = 0 (grid point 0), rear at x = -L = (kr + tr) dx.
            let (zk, zk1) = (sample(kr), sample(kr + 1.0));
            let interp_rear = zk + (zk1 - zk) * tr;
            let f_rear = C::from_polar(1.0, two_pi * n0 * kr * dx) * f0
                + (zk * tr + (zk1 - zk) * (tr * tr / 2.0)) * dx;
            e1[track] += (z - fundamental(0.0)).re;
            e1[2 + track] += (interp_rear - fundamental(-wheelbase)).re;
            e2[track] += (f0 - integral(0.0)).re / speed;
            e2[2 + track] += (f_rear - integral(-wheelbase)).re / speed;
        }
    }
    let (e1, e2) = (DVector::from_row_slice(&e1), DVector::from_row_slice(&e2));
    x.map(|z| z.re) + b_r * e1 + c1 * e2
}

/// A car, controller and actuator driven at one speed.
struct Case {
    what: &'static str,
    car: Vehicle,
    controller: Controller,
    actuator: Actuator,
    speed: f64,
    coherence: Coherence,
    /// Time driven from rest, s.
    settle: f64,
    /// What the interpolant's images, which the engine's start leaves out, may amount to,
    /// relative to each state's scale. They depend on the road's draws (0.1-1.1e-3 of the
    /// scale over this file's roads and cases, ~3e-2 with a rear preview), so the bounds hold
    /// room for other roads; the start itself is held to the images exactly (`REL`).
    images_bound: f64,
}

/// Per road: the engine's start and the references, in the engine's state order.
struct Compared {
    engine: [f64; N_STATE],
    time_domain: [f64; N_STATE],
    /// The LU sums of the lines' fundamentals (m = 0) and of their images (m != 0).
    fundamental: [f64; N_STATE],
    images: [f64; N_STATE],
}

fn to_engine(idx: &[usize], v: &DVector<f64>) -> [f64; N_STATE] {
    let mut out = [0.0; N_STATE];
    for (k, &i) in idx.iter().enumerate() {
        out[i] = v[k];
    }
    out
}

/// Per state, the largest |value| over the roads, but at least 1e-3 of the largest in its
/// group (body positions, body rates, wheel positions, wheel rates, reference model,
/// actuator forces, controller states): a state the road does not excite in exact
/// arithmetic (roll on identical tracks) carries rounding only, and is held to its group's
/// scale.
fn scales(rows: &[[f64; N_STATE]]) -> [f64; N_STATE] {
    let mut s = [0.0f64; N_STATE];
    for r in rows {
        for i in 0..N_STATE {
            s[i] = s[i].max(r[i].abs());
        }
    }
    let group = |i: usize| match i {
        0..N_PLANT if i < 6 => i % 2,
        0..N_PLANT => 2 + i % 2,
        _ if i < ACT => 4,
        _ if i < CTRL => 5,
        _ => 6,
    };
    let mut top = [0.0f64; 7];
    for i in 0..N_STATE {
        top[group(i)] = top[group(i)].max(s[i]);
    }
    std::array::from_fn(|i| s[i].max(1e-3 * top[group(i)]))
}

/// |got_i - want_i| <= rel * scale_i for every state (exactly equal where the scale is 0).
fn assert_close(
    what: &str,
    got: &[f64; N_STATE],
    want: &[f64; N_STATE],
    scale: &[f64; N_STATE],
    rel: f64,
) {
    for i in 0..N_STATE {
        let err = (got[i] - want[i]).abs();
        assert!(
            err <= rel * scale[i],
            "{what}: state {i}: {:e} vs {:e} ({:e} of its scale {:e})",
            got[i],
            want[i],
            err / scale[i],
            scale[i]
        );
    }
}

/// Drives each road of `case` from rest and compares (module docs); returns the engine's
/// starts.
fn compare(case: &Case) -> Vec<[f64; N_STATE]> {
    let ss = state_space_with(&case.car, &case.controller, &case.actuator).unwrap();
    let idx = active_states(&case.controller, &case.actuator);
    let road_def = road(case.coherence);
    let wheelbase = case.car.wheelbase();
    let x_back = case.speed * case.settle;
    let resp = StationaryResponse::new(&case.car, &case.controller, &case.actuator).unwrap();
    let dx = road_def.grid_dx();
    let drive = Drive::new(&ss, dx, case.speed, wheelbase);
    let cells = (x_back / dx).ceil() as i64;
    let rows: Vec<Compared> = (0..ROADS)
        .map(|index| {
            let road = TestRoad::new(road_def, index, -x_back - wheelbase - 1.0);
            let fundamental = lu_sum(&ss, &road.lines, dx, case.speed, wheelbase);
            Compared {
                engine: resp.state_for_lines(&road.lines, Some(dx), case.speed, wheelbase),
                time_domain: to_engine(&idx, &drive.driven_from_rest(&road, cells)),
                fundamental: to_engine(&idx, &fundamental),
                images: to_engine(
                    &idx,
                    &images_sum(&ss, &road.lines, dx, case.speed, wheelbase),
                ),
            }
        })
        .collect();
    let scale = scales(&rows.iter().map(|c| c.time_domain).collect::<Vec<_>>());
    // What is left at x = 0 of the start from rest at x = -X: the propagator over X applied to
    // the state the road had there (rest less the stationary state at -X, the engine's start
    // for the lines shifted by X, its images below 1 % of it): below 1e-9 of every state's
    // scale.
    let p = drive.decay(cells);
    let x_far = cells as f64 * dx;
    for index in 0..ROADS {
        let mut lines = TestRoad::new(road_def, index, -1.0).lines;
        for k in 0..lines.left.len() {
            let n = ((lines.k_first + k) as f64 + lines.offset) * lines.spacing;
            let shift = C::from_polar(1.0, -2.0 * std::f64::consts::PI * n * x_far);
            lines.left[k] *= shift;
            lines.right[k] *= shift;
        }
        let far = resp.state_for_lines(&lines, Some(dx), case.speed, wheelbase);
        for (a, &i) in idx.iter().enumerate() {
            let left: f64 = idx
                .iter()
                .enumerate()
                .map(|(b, &j)| p[(a, b)].abs() * far[j].abs() * 1.01)
                .sum();
            assert!(
                left <= 1e-9 * scale[i],
                "{}: state {i}: the transient from x = -{x_far} m is {:e} of its scale",
                case.what,
                left / scale[i]
            );
        }
    }
    for (index, c) in rows.iter().enumerate() {
        let what = format!("{} at {} m/s, road {index}", case.what, case.speed);
        let with_images: [f64; N_STATE] = std::array::from_fn(|i| c.engine[i] + c.images[i]);
        assert_close(
            &format!("{what}: start + images vs driven from rest"),
            &with_images,
            &c.time_domain,
            &scale,
            REL,
        );
        assert_close(
            &format!("{what}: start vs the LU sum of the lines"),
            &c.engine,
            &c.fundamental,
            &scale,
            1e-9,
        );
        assert_close(
            &format!("{what}: start vs driven from rest (the images)"),
            &c.engine,
            &c.time_domain,
            &scale,
            case.images_bound,
        );
        let worst = |v: &[f64; N_STATE]| {
            (0..N_STATE)
                .filter(|&i| scale[i] > 0.0)
                .map(|i| v[i].abs() / scale[i])
                .fold(0.0, f64::max)
        };
        let resid: [f64; N_STATE] =
            std::array::from_fn(|i| c.engine[i] + c.images[i] - c.time_domain[i]);
        eprintln!(
            "{what}: images {:.2e}, residual {:.2e} of the scale",
            worst(&c.images),
            worst(&resid)
        );
    }
    let engine: Vec<[f64; N_STATE]> = rows.iter().map(|c| c.engine).collect();
    assert_batch_starts(case, &case.car, &case.actuator, &engine);
    engine
}

/// The batch's own runs of the case's roads (the automatic start), with `car` and `actuator`
/// (non-linear variants of the case's): the t = 0 sample of each road's replay is `starts`
/// (the case's linear start), bit for bit: plant states, controller states, and an actuator
/// lag's forces (clamped by a saturation).
fn assert_batch_starts(case: &Case, car: &Vehicle, actuator: &Actuator, starts: &[[f64; N_STATE]]) {
    let b = Batch {
        vehicles: vec![*car],
        controllers: vec![case.controller.clone()],
        speeds: vec![case.speed],
        road: BatchRoad::Iso8608(road(case.coherence)),
        seed: SEED,
        n_roads: starts.len(),
        first_road: 0,
        duration: 0.01,
        dt: 1e-3,
        warmup: 0.0,
        start: Start::Auto,
        seat: damperx::march::metrics::DEFAULT_SEAT,
        record: vec![],
        decimate: 1,
        lanes: 8,
        hardware: Hardware {
            actuator: *actuator,
            ..Default::default()
        },
        metric_groups: damperx::march::metrics::MetricGroups::ALL,
    };
    assert_eq!(b.resolved_start(), "stationary", "{}", case.what);
    let order = case.controller.order();
    for (i, want) in starts.iter().enumerate() {
        let (t, _, _) = b.replay(i).unwrap();
        let what = format!("{} at {} m/s, road {i}, batch start", case.what, case.speed);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&t.states[..N_PLANT]),
            bits(&want[..N_PLANT]),
            "{what}: plant"
        );
        assert_eq!(
            bits(&t.controller_states[..order]),
            bits(&want[CTRL..CTRL + order]),
            "{what}: controller states"
        );
        if actuator.has_lag() {
            let s = actuator.saturation;
            let lagged: Vec<f64> = (0..4).map(|c| want[ACT + c].clamp(-s, s)).collect();
            assert_eq!(bits(&t.forces[..4]), bits(&lagged), "{what}: lagged forces");
        }
    }
}

fn pd() -> Controller {
    Controller::Pd(Pd::new(20.0, 5.0).unwrap())
}

fn case(what: &'static str, controller: Controller, speed: f64) -> Case {
    Case {
        what,
        car: damped(),
        controller,
        actuator: Actuator::IDEAL,
        speed,
        coherence: isotropic(),
        settle: 12.0,
        images_bound: 2e-3,
    }
}

#[test]
fn pd_at_three_speeds_and_on_every_track_model() {
    // Also, at 20 m/s: a saturating actuator on the car with unilateral tyres and bump stops
    // starts from this (its linear part's) start, bit for bit.
    for speed in [10.0, 20.0, 30.0] {
        let ideal = case("pd", pd(), speed);
        let starts = compare(&ideal);
        if speed == 20.0 {
            let saturating = Actuator::new(Some(400.0), None, None).unwrap();
            assert_batch_starts(&ideal, &rough(), &saturating, &starts);
        }
    }
    for coherence in [Coherence::Independent, Coherence::Identical] {
        compare(&Case {
            coherence,
            ..case("pd, other tracks", pd(), 20.0)
        });
    }
}

#[test]
fn builtin_lmfc_starts_with_its_reference_model_at_rest() {
    // The paper's LMFC on the damped car: the reference model is driven by the demand only,
    // so it is left at rest (exactly 0 in the start and in the drive from rest).
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    for start in compare(&case("lmfc", lmfc, 20.0)) {
        assert!(start[N_PLANT..ACT].iter().all(|&v| v == 0.0));
    }
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn mat(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> Matrix {
    Matrix::new(
        rows,
        cols,
        (0..rows * cols).map(|k| f(k / cols, k % cols)).collect(),
    )
}

const BODY: [&str; 6] = [
    "heave",
    "heave_rate",
    "pitch",
    "pitch_rate",
    "roll",
    "roll_rate",
];

/// MODEL.md's PD as modal demands from the body signals: `u_j = -g_j (kp y_j + kd dy_j)`,
/// `g = (ms, Iyy, Ixx)`, as a `3 x 6` matrix over [`BODY`].
fn pd_modal(car: &Vehicle, kp: f64, kd: f64) -> DMatrix<f64> {
    let g = [car.ms, car.iyy, car.ixx];
    DMatrix::from_fn(3, 6, |j, k| match k {
        _ if k == 2 * j => -g[j] * kp,
        _ if k == 2 * j + 1 => -g[j] * kd,
        _ => 0.0,
    })
}

#[test]
fn lti_law_keeps_the_states_the_road_reaches_and_drops_the_others() {
    // A user's law (modal demands) on the body signals and the heave demand: MODEL.md's PD,
    // plus a lag on heave rate (xc0' = -3 xc0 + 2 dz, the road reaches it) and an integrator
    // of the heave demand (xc1' = r_heave: no road input reaches it, the road run has no
    // demand), both fed back into the heave force. The integrator puts an eigenvalue at 0
    // into the loop, so the start exists only because that state is dropped (commit
    // 43ba190); it must be exactly 0, and the lag state what the drive from rest gives.
    let car = damped();
    let mut meas = names(&BODY);
    meas.push("r_heave".into());
    let pd = pd_modal(&car, 20.0, 5.0);
    let lti = Lti::new(
        mat(2, 2, |i, j| if (i, j) == (0, 0) { -3.0 } else { 0.0 }),
        mat(2, 7, |i, k| match (i, k) {
            (0, 1) => 2.0,
            (1, 6) => 1.0,
            _ => 0.0,
        }),
        mat(3, 2, |j, k| match (j, k) {
            (0, 0) => -400.0,
            (0, 1) => 50.0,
            _ => 0.0,
        }),
        mat(3, 7, |j, k| if k < 6 { pd[(j, k)] } else { 0.0 }),
        &meas,
        "modes",
    )
    .unwrap();
    let controller = Controller::Lti(Arc::new(lti));
    let ss = state_space_with(&car, &controller, &Actuator::IDEAL).unwrap();
    let a = DMatrix::from_row_slice(ss.n, ss.n, &ss.a);
    let at_zero = a
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(f64::INFINITY, f64::min);
    assert!(at_zero < 1e-9, "the integrator's eigenvalue: {at_zero:e}");
    for start in compare(&case("lti", controller, 20.0)) {
        assert_eq!(start[CTRL + 1], 0.0, "the integrator starts at rest");
        assert!(start[CTRL] != 0.0, "the lag state is driven");
    }
}

/// Product of two polynomials (ascending powers).
fn polymul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// A strictly proper `num(s) / den(s)` (ascending powers) as `(A, B, C)` in controllable
/// canonical form, in the time unit `1 / w0` with `w0 = (den_0 / den_n)^(1/n)` (the poles'
/// geometric mean), which keeps the companion row's entries near 1.
fn realise(num: &[f64], den: &[f64]) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = den.len() - 1;
    let w0 = (den[0] / den[n]).abs().powf(1.0 / n as f64);
    // In s' = s / w0: coefficient k times w0^k, then monic.
    let lead = den[n] * w0.powi(n as i32);
    let a_k = |k: usize| den[k] * w0.powi(k as i32) / lead;
    let b_k = |k: usize| num.get(k).map_or(0.0, |c| c * w0.powi(k as i32) / lead);
    // x_1 = the (n-1)-th derivative of the partial state, ..., x_n = the partial state.
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i == 0 {
            -a_k(n - 1 - j) * w0
        } else if j + 1 == i {
            w0
        } else {
            0.0
        }
    });
    let b = DVector::from_fn(n, |i, _| if i == 0 { w0 } else { 0.0 });
    let c = DVector::from_fn(n, |j, _| b_k(n - 1 - j));
    (a, b, c)
}

/// The rear-axle preview of `damperx.preview.rear_feedforward` on MODEL.md's PD, ported from
/// that module's derivation: PD as corner forces through `pinv(M)` (eq. 29), plus per side
/// `f_rear = -LP(s) Pade_N(s (tau - tau_g)) (k_r zr_front + c_r dzr_front)`, LP the
/// second-order Butterworth at `bw` Hz, `tau = L / v`, `tau_g = sqrt(2) / (2 pi bw)`, Pade_N
/// with `c_k = (2N - k)! N! / ((2N)! k! (N - k)!)`. Realised here in controllable canonical
/// form (scipy's `tf2ss` of the Python module, there balanced instead): the same transfer
/// function (checked against the formula below), other states.
fn pd_with_preview(car: &Vehicle, speed: f64, order: usize, bw: f64) -> Controller {
    let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
    let n = order;
    let c: Vec<f64> = (0..=n)
        .map(|k| fact(2 * n - k) * fact(n) / (fact(2 * n) * fact(k) * fact(n - k)))
        .collect();
    let w = 2.0 * std::f64::consts::PI * bw;
    let tau = (car.wheelbase() / speed - 2f64.sqrt() / w).max(0.0);
    let pade_num: Vec<f64> = (0..=n)
        .map(|k| (-1f64).powi(k as i32) * c[k] * tau.powi(k as i32))
        .collect();
    let pade_den: Vec<f64> = (0..=n).map(|k| c[k] * tau.powi(k as i32)).collect();
    let (fa, fb, fc) = realise(
        &polymul(&pade_num, &[w * w]),
        &polymul(&pade_den, &[w * w, 2f64.sqrt() * w, 1.0]),
    );
    let m = fa.nrows();
    let alloc = DMatrix::from_row_slice(
        3,
        4,
        &[
            1.0,
            1.0,
            1.0,
            1.0,
            -car.a,
            -car.a,
            car.b,
            car.b,
            car.track / 2.0,
            -car.track / 2.0,
            car.track / 2.0,
            -car.track / 2.0,
        ],
    );
    let pinv = alloc.transpose() * (&alloc * alloc.transpose()).try_inverse().unwrap();
    let d0 = &pinv * pd_modal(car, 20.0, 5.0);
    let mut meas = names(&BODY);
    meas.extend(names(&[
        "road_front_left",
        "road_front_right",
        "road_front_left_rate",
        "road_front_right_rate",
    ]));
    let ny = meas.len();
    let (mut a, mut b) = (DMatrix::zeros(2 * m, 2 * m), DMatrix::zeros(2 * m, ny));
    let (mut cm, mut d) = (DMatrix::zeros(4, 2 * m), DMatrix::zeros(4, ny));
    d.columns_mut(0, 6).copy_from(&d0);
    for side in 0..2 {
        let rows = side * m;
        a.view_mut((rows, rows), (m, m)).copy_from(&fa);
        for r in 0..m {
            b[(rows + r, 6 + side)] = fb[r] * car.ksr;
            b[(rows + r, 8 + side)] = fb[r] * car.csr;
            cm[(2 + side, rows + r)] = -fc[r];
        }
    }
    let to = |x: &DMatrix<f64>| mat(x.nrows(), x.ncols(), |i, j| x[(i, j)]);
    let lti = Lti::new(to(&a), to(&b), to(&cm), to(&d), &meas, "forces").unwrap();
    Controller::Lti(Arc::new(lti))
}

#[test]
fn rear_preview_starts_stationary() {
    // compares with: first, the formula of damperx.preview for the ported law (the path
    // from road_front_left to the rl force, -k_r LP(jw) exp(-jw (tau - tau_g)), to 1e-6 up
    // to 3 Hz, the Pade approximant's accuracy: test_lti.py holds the Python law to the same
    // formula); then the start against the drive from rest, as every case here.
    let car = damped();
    let (speed, bw) = (20.0, 4.0);
    let ctrl = pd_with_preview(&car, speed, 8, bw);
    let lti = ctrl.lti().unwrap();
    let (n, ny) = (lti.order, lti.n_measurements());
    let am = DMatrix::from_fn(n, n, |i, j| C::new(lti.a[i * n + j], 0.0));
    let w = 2.0 * std::f64::consts::PI * bw;
    let tau = car.wheelbase() / speed - 2f64.sqrt() / w;
    for f in [0.1, 0.5, 1.0, 2.0, 3.0] {
        let s = C::new(0.0, 2.0 * std::f64::consts::PI * f);
        let bcol = DVector::from_fn(n, |i, _| C::new(lti.b[i * ny + 6], 0.0));
        let x = (DMatrix::from_diagonal_element(n, n, s) - &am)
            .lu()
            .solve(&bcol)
            .unwrap();
        let h: C = (0..n).map(|j| x[j] * lti.c[2 * n + j]).sum::<C>() + lti.d[2 * ny + 6];
        let want = -car.ksr * w * w / (s * s + s * (2f64.sqrt() * w) + w * w) * (-s * tau).exp();
        assert!(
            (h - want).norm() <= 1e-6 * want.norm(),
            "{f} Hz: {h} vs {want}"
        );
    }
    // The filters' first states read the road rate directly (`c_r dzr_front`), and the
    // interpolant's rate jumps at every grid point: its images reach them at up to ~3 % of
    // their scale (a start error that the filters' poles, 25 rad/s and faster, wipe out
    // within the default 1 s warm-up).
    compare(&Case {
        images_bound: 5e-2,
        ..case("pd + rear preview", ctrl, speed)
    });
}

#[test]
fn lagged_and_non_linear_runs_start_from_their_linear_part() {
    // The lag's four force states against the drive from rest; then non-linear runs (a
    // saturation, a rate limit, unilateral tyres, bump stops) against that same start, bit
    // for bit: their linear part is the lagged (or ideal) loop of the linearised car.
    let lag = Actuator::new(None, Some(15.0), None).unwrap();
    let lagged = Case {
        actuator: lag,
        ..case("pd, actuator lag", pd(), 20.0)
    };
    let starts = compare(&lagged);
    let limited = Actuator::new(Some(400.0), Some(15.0), Some(2e4)).unwrap();
    assert_batch_starts(&lagged, &lagged.car, &limited, &starts);
    assert_batch_starts(&lagged, &rough(), &limited, &starts);
}

/// Unilateral tyres and bump stops on the damped car: the car's non-linear part.
fn rough() -> Vehicle {
    Vehicle {
        tyre: TyreModel::Unilateral,
        travel_limit: Some(0.05),
        ..damped()
    }
}

#[test]
fn start_is_the_lu_sum_on_the_default_iso_road() {
    // compares with: one complex LU solve per line written here from `state_space` (lu_sum)
    // on the default road of the ISO band (1 km, 2822 lines), for PD on the damped car and
    // the paper's LMFC on the paper car, both on the engine's modal path: 1e-9 of each
    // state's scale.
    let spec = Iso8608::iso(RoadClass::C, isotropic()).unwrap();
    let road = RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    for (car, ctrl) in [(damped(), pd()), (Vehicle::default(), lmfc)] {
        let resp = StationaryResponse::new(&car, &ctrl, &Actuator::IDEAL).unwrap();
        assert!(resp.is_modal());
        let ss = state_space_with(&car, &ctrl, &Actuator::IDEAL).unwrap();
        let idx = active_states(&ctrl, &Actuator::IDEAL);
        let gen = Iso8608Generator::new(road).unwrap();
        let (dx, wheelbase) = (gen.dx(), car.wheelbase());
        let mut rows = Vec::new();
        for index in 0..ROADS {
            let mut lines = RoadLines::default();
            gen.lines_into(SEED, index, &mut lines);
            let want = to_engine(&idx, &lu_sum(&ss, &lines, dx, 20.0, wheelbase));
            rows.push((
                resp.state_for_lines(&lines, Some(dx), 20.0, wheelbase),
                want,
            ));
        }
        let scale = scales(&rows.iter().map(|r| r.1).collect::<Vec<_>>());
        for (got, want) in &rows {
            assert_close("the default road", got, want, &scale, 1e-9);
        }
    }
}
