//! Exact linear analysis of the closed loop, taken from the same derivative the integrator
//! runs (so analysis and simulation cannot drift apart): state matrices, eigenvalues, the
//! stability check every run passes first, and the RK4 step limit they imply.
//!
//! The matrices are those of the linear model: every wheel on the road and every suspension
//! within its travel limit (a unilateral tyre and the bump stops are inactive there, see
//! [`Vehicle::linearised`]). What lies beyond is for the simulation, not for this module. The
//! car's anti-roll bars and per-axle wheels and tyres are linear, so they are in the matrices
//! as the kernel has them; a tyre footprint acts on the road inputs (the road under each wheel
//! is the averaged one), not on the matrices.

use nalgebra::{Complex, DMatrix};

use crate::actuator::Actuator;
use crate::controller::Controller;
use crate::error::{Error, Result};
use crate::march::dynamics::{Coeffs, Inputs, ACT, CTRL, N_ACT, N_STATE};
use crate::vehicle::{Vehicle, N_PLANT};

/// Number of exogenous inputs of [`StateSpace`]: road heights (4), road velocities (4),
/// demands (3) and demand rates (3).
pub const N_INPUT: usize = 14;

/// Names of the inputs `w`, in order: road heights and vertical velocities (fl fr rl rr), m
/// and m/s, then the demands and their rates (heave m, pitch and roll rad, per s).
pub const INPUT_NAMES: [&str; N_INPUT] = [
    "zr_fl", "zr_fr", "zr_rl", "zr_rr", "dzr_fl", "dzr_fr", "dzr_rl", "dzr_rr", "r_heave",
    "r_pitch", "r_roll", "dr_heave", "dr_pitch", "dr_roll",
];

/// `dx = A x + B w`, with `w = [zr(fl fr rl rr), dzr(fl fr rl rr), r(heave pitch roll),
/// dr(heave pitch roll)]`. The state is the 14 plant states, then the LMFC reference-model
/// states (3, LMFC only), then the lagged actuator forces (4, with an actuator lag only),
/// then the states of a user's linear controller (its order, LTI only).
/// Saturation and rate limits are not linear: the matrices describe the unsaturated loop, in
/// contact and within the travel limits (the vehicle's tyre model and travel limit are
/// ignored).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    pub n: usize,
    /// n x n, row-major.
    pub a: Vec<f64>,
    /// n x 14, row-major.
    pub b: Vec<f64>,
    /// 4 x n: actuator forces from the state (the feed-through from w is in `d_force`).
    pub c_force: Vec<f64>,
    /// 4 x 14.
    pub d_force: Vec<f64>,
}

fn inputs_from(w: &[f64; N_INPUT]) -> Inputs<f64> {
    Inputs {
        zr: [w[0], w[1], w[2], w[3]],
        dzr: [w[4], w[5], w[6], w[7]],
        r: [w[8], w[9], w[10]],
        dr: [w[11], w[12], w[13]],
        noise: [0.0; 6],
    }
}

/// Indices into the engine's state of the states a (controller, actuator) pair uses.
pub fn active_states(controller: &Controller, actuator: &Actuator) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..N_PLANT).collect();
    if controller.has_reference_model() {
        idx.extend(N_PLANT..ACT);
    }
    if actuator.has_lag() {
        idx.extend(ACT..ACT + N_ACT);
    }
    idx.extend(CTRL..CTRL + controller.order());
    idx
}

/// The closed-loop matrices of the paper's ideal actuator.
pub fn state_space(vehicle: &Vehicle, controller: &Controller) -> Result<StateSpace> {
    state_space_with(vehicle, controller, &Actuator::IDEAL)
}

/// The closed-loop matrices. The law is linear and has no offset, so evaluating the derivative
/// at unit vectors gives the columns exactly.
pub fn state_space_with(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
) -> Result<StateSpace> {
    vehicle.validate()?;
    controller.validate()?;
    // Unit states are metres of travel: they would lift wheels and hit stops.
    let vehicle = &vehicle.linearised();
    let mut p: Coeffs<f64> = Coeffs::from_lanes(|_| (vehicle, controller));
    // Linearise about rest: saturation and rate limits are inactive there, and a semi-active
    // damper's linear part is the loop whose demand it meets.
    let linear_act = actuator.unlimited();
    p.set_actuators(|_| linear_act);
    let idx = active_states(controller, actuator);
    let n = idx.len();
    let mut a = vec![0.0; n * n];
    let mut c_force = vec![0.0; 4 * n];
    let zero_w = Inputs::<f64>::zero();
    for (j, &sj) in idx.iter().enumerate() {
        let mut x = [0.0; N_STATE];
        x[sj] = 1.0;
        let (dx, f) = p.eval(&x, &zero_w);
        for (i, &si) in idx.iter().enumerate() {
            a[i * n + j] = dx[si];
        }
        for i in 0..4 {
            c_force[i * n + j] = f[i];
        }
    }
    let mut b = vec![0.0; n * N_INPUT];
    let mut d_force = vec![0.0; 4 * N_INPUT];
    for j in 0..N_INPUT {
        let mut w = [0.0; N_INPUT];
        w[j] = 1.0;
        let (dx, f) = p.eval(&[0.0; N_STATE], &inputs_from(&w));
        for (i, &si) in idx.iter().enumerate() {
            b[i * N_INPUT + j] = dx[si];
        }
        for i in 0..4 {
            d_force[i * N_INPUT + j] = f[i];
        }
    }
    Ok(StateSpace {
        n,
        a,
        b,
        c_force,
        d_force,
    })
}

/// The plant's static equilibrium with no actuator force on four constant corner heights
/// `zr` (fl fr rl rr, m): every velocity 0 and the seven positions (heave, pitch, roll, the
/// wheels) that balance the springs, anti-roll bars and tyres of the linear model. Exactly
/// zero when every height is 0. On heights that lie on a plane (each track's front and rear
/// corner at the same height) it is the rigid placement of the whole car on that plane, with
/// no spring, bar or tyre deflected, so it is the equilibrium of the non-linear car too
/// (unilateral tyres, bump stops, damper curves). A controller's states are not part of it:
/// a run started here starts them at rest.
pub fn static_rest(vehicle: &Vehicle, zr: [f64; 4]) -> Result<[f64; N_PLANT]> {
    let mut out = [0.0; N_PLANT];
    if zr.iter().all(|&h| h == 0.0) {
        return Ok(out);
    }
    if let Some(i) = zr.iter().position(|h| !h.is_finite()) {
        return Err(Error::invalid(
            "road",
            zr[i],
            "finite heights under the wheels at the start",
        ));
    }
    let ss = state_space(vehicle, &Controller::Passive)?;
    // Rows: the seven accelerations (odd plant states); columns: the positions (even ones).
    let k = DMatrix::from_fn(7, 7, |i, j| ss.a[(2 * i + 1) * ss.n + 2 * j]);
    let rhs = nalgebra::DVector::from_fn(7, |i, _| {
        -(0..4)
            .map(|c| ss.b[(2 * i + 1) * N_INPUT + c] * zr[c])
            .sum::<f64>()
    });
    let q = k.lu().solve(&rhs).ok_or_else(|| {
        Error::invalid(
            "vehicle",
            "a singular stiffness",
            "springs and tyres that hold the car on the road",
        )
    })?;
    for (j, qj) in q.iter().enumerate() {
        out[2 * j] = *qj;
    }
    Ok(out)
}

/// Force-input matrix of the plant alone (14 x 4, row-major): `dx/df` for each corner's
/// actuator force, for designing state feedback (LQR).
pub fn force_input(vehicle: &Vehicle) -> Result<Vec<f64>> {
    vehicle.validate()?;
    let vehicle = &vehicle.linearised();
    let k = |i: usize| {
        let mut k = [[0.0; 14]; 4];
        k[i][0] = -1.0; // f_i = -K x = x_0 (heave) for a unit heave state
        k
    };
    let mut out = vec![0.0; N_PLANT * 4];
    for i in 0..4 {
        let c = Controller::StateFeedback(crate::controller::StateFeedback { k: k(i) });
        let p: Coeffs<f64> = Coeffs::from_lanes(|_| (vehicle, &c));
        let mut x = [0.0; N_STATE];
        x[0] = 1.0;
        let (with_force, _) = p.eval(&x, &Inputs::zero());
        let p0: Coeffs<f64> = Coeffs::from_lanes(|_| (vehicle, &Controller::Passive));
        let (without, _) = p0.eval(&x, &Inputs::zero());
        for r in 0..N_PLANT {
            out[r * 4 + i] = with_force[r] - without[r];
        }
    }
    Ok(out)
}

/// The closed loop seen as a plant for a further controller: the loop of
/// [`state_space`] (ideal actuator) with four extra corner forces `u` (N) added to the
/// actuator command, and the signals of `measurements` as outputs,
/// `y = c x + d w + du u` (noise-free), so that a user's design on it can be run as an
/// [`crate::controller::Lti`] that measures the same signals.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlPlant {
    pub ss: StateSpace,
    /// n x 4: dx/du.
    pub bu: Vec<f64>,
    /// ny x n, ny x 14, ny x 4, row-major.
    pub c: Vec<f64>,
    pub d: Vec<f64>,
    pub du: Vec<f64>,
}

/// [`ControlPlant`] of (vehicle, controller) with the measurement signals `measurements`.
/// Every column is the kernel's own derivative or measurement at a unit state or input.
pub fn control_plant(
    vehicle: &Vehicle,
    controller: &Controller,
    measurements: &[crate::controller::Measurement],
) -> Result<ControlPlant> {
    use crate::controller::Measurement;
    let ss = state_space(vehicle, controller)?;
    let fu = force_input(vehicle)?;
    let idx = active_states(controller, &Actuator::IDEAL);
    let n = ss.n;
    let lin = vehicle.linearised();
    let p: Coeffs<f64> = Coeffs::from_lanes(|_| (&lin, controller));
    let signal = |m: Measurement, x: &[f64; N_STATE], w: &Inputs<f64>| -> f64 {
        match m {
            Measurement::BodyAccel(j) => p.eval(x, w).0[1 + 2 * j],
            _ => p.measure(m, x, w, &[x[0], x[2], x[4]], &[x[1], x[3], x[5]]),
        }
    };
    let ny = measurements.len();
    let (mut c, mut d, mut du) = (
        vec![0.0; ny * n],
        vec![0.0; ny * N_INPUT],
        vec![0.0; ny * 4],
    );
    for (k, &m) in measurements.iter().enumerate() {
        for (j, &sj) in idx.iter().enumerate() {
            let mut x = [0.0; N_STATE];
            x[sj] = 1.0;
            c[k * n + j] = signal(m, &x, &Inputs::zero());
        }
        for j in 0..N_INPUT {
            let mut w = [0.0; N_INPUT];
            w[j] = 1.0;
            d[k * N_INPUT + j] = signal(m, &[0.0; N_STATE], &inputs_from(&w));
        }
        if let Measurement::BodyAccel(j) = m {
            for i in 0..4 {
                du[k * 4 + i] = fu[(1 + 2 * j) * 4 + i];
            }
        }
    }
    // dx/du: the plant rows from the force input; a controller state moves with u only
    // through an acceleration it measures.
    let mut bu = vec![0.0; n * 4];
    for r in 0..N_PLANT {
        bu[r * 4..r * 4 + 4].copy_from_slice(&fu[r * 4..r * 4 + 4]);
    }
    if let Some(l) = controller.lti() {
        let first = idx.iter().position(|&s| s == CTRL).unwrap_or(n);
        for r in 0..l.order {
            for (k, m) in l.measurements.iter().enumerate() {
                if let Measurement::BodyAccel(j) = m {
                    for i in 0..4 {
                        bu[(first + r) * 4 + i] +=
                            l.b[r * l.n_measurements() + k] * fu[(1 + 2 * j) * 4 + i];
                    }
                }
            }
        }
    }
    Ok(ControlPlant { ss, bu, c, d, du })
}

/// Closed-loop eigenvalues (re, im), rad/s.
pub fn eigenvalues(vehicle: &Vehicle, controller: &Controller) -> Result<Vec<(f64, f64)>> {
    eigenvalues_with(vehicle, controller, &Actuator::IDEAL)
}

/// Closed-loop eigenvalues (re, im), rad/s, with an actuator lag if `actuator` has one.
pub fn eigenvalues_with(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
) -> Result<Vec<(f64, f64)>> {
    let ss = state_space_with(vehicle, controller, actuator)?;
    let a = DMatrix::from_row_slice(ss.n, ss.n, &ss.a);
    eigenvalues_of(a)
}

/// Iteration budget of one Schur decomposition; nalgebra's default (0) never gives up.
const SCHUR_MAX_ITER: usize = 10_000;

/// Eigenvalues of a real square matrix, by the Schur decomposition of its balanced form.
///
/// The closed loop mixes wheel-hop rates of ~10^3 rad/s with body modes near 1 rad/s and
/// force gains of 10^5 N/m, and nalgebra's unshifted-deflation QR can cycle forever on such a
/// matrix at some roundings (seen with FMA code generation). Balancing (exact power-of-two
/// scalings) removes most of the spread; the transpose, with the same eigenvalues, is the
/// fallback; a budget makes a failure an error instead of a hang.
pub fn eigenvalues_of(a: DMatrix<f64>) -> Result<Vec<(f64, f64)>> {
    let balanced = balance(a.clone());
    let tries = [balanced.clone(), balanced.transpose(), a.transpose(), a];
    for m in tries {
        if let Some(schur) = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, SCHUR_MAX_ITER) {
            let ev = schur.complex_eigenvalues();
            return Ok(ev.iter().map(|z| (z.re, z.im)).collect());
        }
    }
    Err(Error::NotConverged {
        what: "the closed-loop eigenvalue (Schur) iteration".into(),
        iterations: SCHUR_MAX_ITER,
    })
}

/// D^-1 A D with D diagonal powers of two chosen so each row and column have similar norms
/// (Parlett and Reinsch's balancing); the eigenvalues are those of `a`, exactly.
fn balance(mut a: DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut converged = false;
    let mut sweeps = 0;
    while !converged && sweeps < 100 {
        converged = true;
        sweeps += 1;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if (c + r) < 0.95 * total {
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
    }
    a
}

/// |R(h lambda)| for RK4's stability polynomial R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24.
fn rk4_gain(re: f64, im: f64) -> f64 {
    let z = Complex::new(re, im);
    let r = 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
    r.norm()
}

/// Largest |h lambda| damperx accepts. RK4's stability region reaches 2.79 on the real axis and
/// 2.83 on the imaginary one; 2.5 keeps a margin (it is a stability bound, not an accuracy one).
pub const MAX_H_LAMBDA: f64 = 2.5;

/// A mode grows when `Re(lambda) > STABILITY_TOLERANCE * max |lambda|`. Eigenvalues on the
/// imaginary axis (the paper's undamped passive car) come out of the Schur iteration with real
/// parts of rounding size, ~1e-15 of the spectral radius; a mode below this tolerance would
/// take over 10^6 s to grow by e at the paper car's 60 rad/s.
pub const STABILITY_TOLERANCE: f64 = 1e-8;

/// Refuses a closed loop with a growing mode before any run, naming the mode (from its
/// participation factors, [`mode_name`]) and its eigenvalue.
pub fn check_stable(vehicle: &Vehicle, controller: &Controller, actuator: &Actuator) -> Result<()> {
    let ss = state_space_with(vehicle, controller, actuator)?;
    let ev = eigenvalues_of(DMatrix::from_row_slice(ss.n, ss.n, &ss.a))?;
    stable_or_error(&ss, controller, actuator, &ev)
}

fn stable_or_error(
    ss: &StateSpace,
    controller: &Controller,
    actuator: &Actuator,
    ev: &[(f64, f64)],
) -> Result<()> {
    let radius = ev.iter().map(|p| p.0.hypot(p.1)).fold(0.0, f64::max);
    // The fastest-growing mode; of a conjugate pair, the one with Im >= 0.
    let worst = ev
        .iter()
        .filter(|p| p.1 >= 0.0)
        .max_by(|p, q| p.0.total_cmp(&q.0));
    match worst {
        Some(&(re, im)) if re > STABILITY_TOLERANCE * radius || !re.is_finite() => {
            Err(Error::UnstableLoop {
                mode: mode_name(ss, controller, actuator, (re, im)),
                re,
                im,
            })
        }
        _ => Ok(()),
    }
}

/// Names a closed-loop mode by the states that take part in it, in the vocabulary of
/// `damperx.linear.modes` (label, then detail in parentheses): "heave", "pitch", "roll",
/// "wheel hop (fl)" (one corner dominates), "wheel hop (warp)" (the fl - fr - rl + rr pattern,
/// which the actuators cannot reach), "wheel hop (front axle, in phase)" and the like,
/// "reference model (heave)" (LMFC), "actuator lag", or "controller" (a user's LTI states).
///
/// Participation factors `p_i = |l_i r_i| / sum_k |l_k r_k|` (r, l the right and left
/// eigenvectors) measure each state's share of the mode independently of the states' units;
/// the group with the largest share names it.
pub fn mode_name(
    ss: &StateSpace,
    controller: &Controller,
    actuator: &Actuator,
    lambda: (f64, f64),
) -> String {
    let n = ss.n;
    let a = DMatrix::from_row_slice(n, n, &ss.a);
    let (Some(r), Some(l)) = (eigenvector(&a, lambda), eigenvector(&a.transpose(), lambda)) else {
        return "closed-loop".into();
    };
    let idx = active_states(controller, actuator);
    let p: Vec<f64> = (0..n).map(|i| (l[i] * r[i]).norm()).collect();
    let total: f64 = p.iter().sum();
    if !total.is_finite() || total <= 0.0 {
        return "closed-loop".into();
    }
    // Share and right-eigenvector entry of each engine state (absent states: 0).
    let mut share = [0.0; N_STATE];
    let mut shape = [Complex::new(0.0, 0.0); N_STATE];
    for (k, &si) in idx.iter().enumerate() {
        share[si] = p[k] / total;
        shape[si] = r[k];
    }
    let sum = |range: std::ops::Range<usize>| -> f64 { share[range].iter().sum() };
    const BODY: [&str; 3] = ["heave", "pitch", "roll"];
    let mut groups: Vec<(f64, String)> = (0..3)
        .map(|m| (sum(2 * m..2 * m + 2), BODY[m].to_string()))
        .collect();
    let corner: [f64; 4] = std::array::from_fn(|c| sum(6 + 2 * c..8 + 2 * c));
    let wheels: f64 = corner.iter().sum();
    groups.push((wheels, "wheel hop".into()));
    for m in 0..3 {
        groups.push((share[N_PLANT + m], format!("reference model ({})", BODY[m])));
    }
    groups.push((sum(ACT..ACT + N_ACT), "actuator lag".into()));
    groups.push((sum(CTRL..N_STATE), "controller".into()));
    let (_, top) = groups
        .into_iter()
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .unwrap_or((0.0, "closed-loop".into()));
    if top != "wheel hop" {
        return top;
    }
    const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];
    let (c, &cmax) = corner
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(y.1))
        .unwrap_or((0, &0.0));
    if cmax > 0.6 * wheels {
        return format!("wheel hop ({})", CORNERS[c]);
    }
    // The wheel displacements' pattern: warp, or which axle and whether its wheels move in
    // phase (as `damperx.linear.modes` describes wheel hop).
    let zu: [Complex<f64>; 4] = std::array::from_fn(|c| shape[6 + 2 * c]);
    let energy: f64 = zu.iter().map(|z| z.norm_sqr()).sum();
    let warp = (zu[0] - zu[1] - zu[2] + zu[3]).norm_sqr() / 4.0;
    if energy > 0.0 && warp > 0.6 * energy {
        return "wheel hop (warp)".into();
    }
    let front = corner[0] + corner[1] >= corner[2] + corner[3];
    let (left, right) = if front {
        (zu[0], zu[1])
    } else {
        (zu[2], zu[3])
    };
    let phase = if (left * right.conj()).re >= 0.0 {
        "in phase"
    } else {
        "anti-phase"
    };
    format!(
        "wheel hop ({} axle, {phase})",
        if front { "front" } else { "rear" }
    )
}

/// A right eigenvector of `a` for the eigenvalue `lambda`, by inverse iteration with a shift
/// just off `lambda` (so the shifted matrix is not exactly singular).
pub(crate) fn eigenvector(a: &DMatrix<f64>, lambda: (f64, f64)) -> Option<Vec<Complex<f64>>> {
    let n = a.nrows();
    let scale = lambda.0.hypot(lambda.1).max(1.0);
    let mu = Complex::new(lambda.0 + 1e-10 * scale, lambda.1 + 1e-10 * scale);
    let shifted = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(a[(i, j)], 0.0) - if i == j { mu } else { Complex::new(0.0, 0.0) }
    });
    let lu = shifted.lu();
    // A start with no special structure, so it is not orthogonal to the eigenvector.
    let mut v = nalgebra::DVector::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..3 {
        let w = lu.solve(&v)?;
        let norm = w.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        v = w / Complex::new(norm, 0.0);
    }
    Some(v.iter().copied().collect())
}

/// Refuses an unstable closed loop ([`check_stable`]) and then a step outside RK4's stability
/// region for some closed-loop mode, naming the mode. Every run and batch passes it first. With
/// a semi-active damper the loop that runs is a passive car (the damper only dissipates), and
/// the check is RK4's at the damper's hardest setting, naming `c_max`.
///
/// A car with damper curves is checked twice: as [`Vehicle::linearised`] (each curve at its
/// small-signal rate, whose loop must be stable) and then, for the step only, with each curve
/// replaced by its steepest slope ([`check_damper_step`]), since a run can be on that segment.
pub fn check_step(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
    dt: f64,
) -> Result<()> {
    let Some(sa) = actuator.semi_active else {
        return check_step_of_loop(vehicle, controller, actuator, dt);
    };
    // A semi-active damper only dissipates, whatever the law demands (a groundhook law would
    // make the loop that meets its demand unstable): the run is the passive car with a damper
    // between c_min and c_max at each corner, whose fastest mode is that of c_max, the stiffest
    // damping. The law's own loop is not what runs, so it is not checked here.
    // (Beside a passive curve, at that curve's steepest slope.)
    let [front, rear] = vehicle.damper_curves().map(|d| d.max_slope());
    let hardest = Vehicle {
        csf: front + sa.c_max,
        csr: rear + sa.c_max,
        ..vehicle.linearised()
    };
    match check_step_of_loop(&hardest, &Controller::Passive, &Actuator::IDEAL, dt) {
        Err(Error::StepTooLarge {
            max_dt, mode, rate, ..
        }) => Err(Error::invalid(
            "c_max",
            sa.c_max,
            format!(
                "a damper RK4 can integrate at dt = {dt} s: at c_max the {mode} mode \
                 ({rate:.1} rad/s) needs dt <= {max_dt:.3e} s; lower c_max or dt"
            ),
        )),
        other => other,
    }
}

/// The linear loop a run of (vehicle, controller, actuator) starts from and is compared with
/// (the stationary start, the start-up transient's slowest mode): the loop itself, but for a
/// semi-active damper the passive car with the damper held at `c_min` (its softest, beside
/// the car's own dampers, curves at their small-signal rates) and no control. A semi-active
/// loop only ever dissipates more than that car, and the loop that would meet every demand
/// is not one it runs (a groundhook law's would grow). A user's controller states then start
/// at 0.
pub fn linear_part(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
) -> (Vehicle, Controller, Actuator) {
    match actuator.semi_active {
        Some(sa) => {
            let lin = vehicle.linearised();
            let soft = Vehicle {
                csf: lin.csf + sa.c_min,
                csr: lin.csr + sa.c_min,
                ..lin
            };
            (soft, Controller::Passive, Actuator::IDEAL)
        }
        None => (*vehicle, controller.clone(), *actuator),
    }
}

/// [`check_step`] of the loop as [`state_space_with`] linearises it.
fn check_step_of_loop(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
    dt: f64,
) -> Result<()> {
    let ss = state_space_with(vehicle, controller, actuator)?;
    let ev = eigenvalues_of(DMatrix::from_row_slice(ss.n, ss.n, &ss.a))?;
    stable_or_error(&ss, controller, actuator, &ev)?;
    rk4_step_ok(vehicle, controller, actuator, &ev, dt)?;
    check_damper_step(vehicle, controller, actuator, dt)
}

/// Refuses a damper curve too steep somewhere for RK4 at `dt`, naming `damper_front` or
/// `damper_rear`: the step check on the loop with that axle's curve at its steepest slope
/// ([`Damper::max_slope`](crate::damper::Damper::max_slope)), the other at its small-signal
/// rate, then both steep. A damper's rate moves the eigenvalues far more towards larger
/// `|lambda|` when it grows than when it falls (a flatter segment only takes damping away,
/// leaving `|lambda|` near the undamped frequencies the small-signal check already bounds),
/// so the steepest slope is the case to check. Its stability is not asked here: a
/// piecewise-linear loop is not stable because its pieces are, nor unstable because one is
/// not; the small-signal loop's stability is what [`check_step`] refuses on.
pub fn check_damper_step(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
    dt: f64,
) -> Result<()> {
    if !vehicle.has_damper_curves() {
        return Ok(());
    }
    let lin = vehicle.linearised();
    let [front, rear] = vehicle.damper_curves();
    let (steep_f, steep_r) = (front.max_slope(), rear.max_slope());
    let cases = [
        ("damper_front", steep_f, lin.csr, steep_f, false),
        ("damper_rear", lin.csf, steep_r, steep_r, false),
        ("damper_front", steep_f, steep_r, steep_f, true),
    ];
    for (name, csf, csr, slope, both) in cases {
        let steep = Vehicle { csf, csr, ..lin };
        let ss = state_space_with(&steep, controller, actuator)?;
        let ev = eigenvalues_of(DMatrix::from_row_slice(ss.n, ss.n, &ss.a))?;
        if let Err(Error::StepTooLarge {
            max_dt, mode, rate, ..
        }) = rk4_step_ok(&steep, controller, actuator, &ev, dt)
        {
            let what = if both {
                "damper_front and damper_rear at their steepest slopes".to_string()
            } else {
                format!("{name} at its steepest slope, {slope} N s/m,")
            };
            return Err(Error::invalid(
                name,
                format!("a curve whose steepest slope is {slope} N s/m"),
                format!(
                    "a curve RK4 can integrate at dt = {dt} s: with {what} the {mode} mode \
                     ({rate:.1} rad/s) needs dt <= {max_dt:.3e} s; soften the curve's steepest \
                     segment or lower dt"
                ),
            ));
        }
    }
    Ok(())
}

/// The RK4 step check of a loop whose eigenvalues are `ev` (see [`check_step`]).
fn rk4_step_ok(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
    ev: &[(f64, f64)],
    dt: f64,
) -> Result<()> {
    let Some(&(re, im)) = ev
        .iter()
        .max_by(|p, q| p.0.hypot(p.1).total_cmp(&q.0.hypot(q.1)))
    else {
        return Ok(());
    };
    let rate = re.hypot(im);
    let growth = rk4_gain(re * dt, im * dt);
    let unstable_mode = ev
        .iter()
        .any(|&(r, i)| rk4_gain(r * dt, i * dt) > 1.0 + 1e-12 && r <= 0.0);
    if rate * dt > MAX_H_LAMBDA || unstable_mode || !growth.is_finite() {
        // The faster axle's wheel on its spring and tyre (body held).
        let axle = |k: f64, kt: f64, mu: f64| ((k + kt) / mu).sqrt();
        let (kt, mu) = (vehicle.kt, vehicle.mu);
        let hop = axle(vehicle.ksf, kt.front, mu.front).max(axle(vehicle.ksr, kt.rear, mu.rear));
        let mode = if (rate / hop - 1.0).abs() < 0.5 && im.abs() > 0.0 {
            format!(
                "wheel-hop (~{:.1} Hz)",
                im.abs() / (2.0 * std::f64::consts::PI)
            )
        } else if actuator.has_lag() && (actuator.omega() + re).abs() < 1e-6 * rate {
            "actuator-lag".to_string()
        } else if controller.has_reference_model()
            && controller
                .laws()
                .iter()
                .any(|l| (l.am - re).abs() < 1e-6 * rate)
        {
            "LMFC reference-model".to_string()
        } else {
            "fastest closed-loop".to_string()
        };
        return Err(Error::StepTooLarge {
            dt,
            max_dt: MAX_H_LAMBDA / rate,
            mode,
            rate,
        });
    }
    Ok(())
}

/// Refuses a bump stop too stiff for RK4 at `dt`: [`check_step`] on the loop with all four
/// stops engaged ([`Vehicle::on_bump_stops`]), which a run reaching its travel limits
/// integrates. The error names `bump_stop_stiffness`. Nothing to check without a travel limit.
pub fn check_bump_stop_step(
    vehicle: &Vehicle,
    controller: &Controller,
    actuator: &Actuator,
    dt: f64,
) -> Result<()> {
    let Some(engaged) = vehicle.on_bump_stops() else {
        return Ok(());
    };
    match check_step(&engaged, controller, actuator, dt) {
        Err(Error::StepTooLarge {
            max_dt, mode, rate, ..
        }) => Err(Error::invalid(
            "bump_stop_stiffness",
            vehicle.bump_stop_stiffness,
            format!(
                "a stop RK4 can integrate at dt = {dt} s: on the stops the {mode} mode \
                 ({rate:.1} rad/s) needs dt <= {max_dt:.3e} s; lower bump_stop_stiffness or dt"
            ),
        )),
        other => other,
    }
}
