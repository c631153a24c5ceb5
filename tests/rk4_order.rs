//! The integrator's order: `simulate` (fixed-step RK4 through `integrator::LaneRun`) against
//! the exact solution `x(t) = exp(A t) x0` of the linear closed loop, with `A` written from
//! MODEL.md in the test (the paper car under Table 2's LMFC: 14 plant states plus the three
//! reference-model states, on a flat road with no demand) and the matrix exponential taken by
//! scaling and squaring of a Taylor series in the test (cross-checked against nalgebra's
//! Pade `DMatrix::exp`). RK4's global error must fall as dt^4: halving dt divides it by ~16.

use damperx::actuator::Hardware;
use damperx::{simulate, AnyRoad, Controller, Lmfc, Timing, Vehicle};
use nalgebra::{DMatrix, DVector};

/// MODEL.md's closed loop for equal per-mode LMFC gains, written out for heave, pitch and roll
/// (the paper's car has no passive dampers; MODEL.md's plant eq. 1 general form with c = ct = 0).
fn lmfc_matrix(v: &Vehicle, kp: f64, kd: f64, am: f64, bm: f64, km: f64) -> DMatrix<f64> {
    let _ = bm; // bm multiplies the demand r only, which is 0 here.
    let b1 = kp / kd;
    let kpm = -km + (am + b1) / b1;
    let l = [-v.a, -v.a, v.b, v.b];
    let s = [v.track / 2.0, -v.track / 2.0, v.track / 2.0, -v.track / 2.0];
    let k = [v.ksf, v.ksf, v.ksr, v.ksr];
    let n = 17;
    let mut a = DMatrix::<f64>::zeros(n, n);
    for p in [0, 2, 4, 6, 8, 10, 12] {
        a[(p, p + 1)] = 1.0;
    }
    // Modal demands u_j = g_j (kp (yref - y) + kd (dyref - dy)) as rows over the state:
    // yref - y = km xm + (kpm - 1) y, dyref - dy = km am xm + (kpm - 1) dy.
    let g = [v.ms, v.iyy, v.ixx];
    let mut u = [[0.0; 17]; 3];
    for j in 0..3 {
        u[j][2 * j] = g[j] * kp * (kpm - 1.0);
        u[j][2 * j + 1] = g[j] * kd * (kpm - 1.0);
        u[j][14 + j] = g[j] * (kp * km + kd * km * am);
        // Reference model: dxm = am xm.
        a[(14 + j, 14 + j)] = am;
    }
    // Minimum-norm allocation f = M^T (M M^T)^-1 u.
    let m = DMatrix::from_row_slice(
        3,
        4,
        &[
            1.0, 1.0, 1.0, 1.0, l[0], l[1], l[2], l[3], s[0], s[1], s[2], s[3],
        ],
    );
    let pinv = m.transpose() * (&m * m.transpose()).try_inverse().unwrap();
    for i in 0..4 {
        // F_i = -k_i (z + l_i theta + s_i phi - zu_i) + f_i.
        let mut f = [0.0; 17];
        f[0] = -k[i];
        f[2] = -k[i] * l[i];
        f[4] = -k[i] * s[i];
        f[6 + 2 * i] = k[i];
        for c in 0..17 {
            for j in 0..3 {
                f[c] += pinv[(i, j)] * u[j][c];
            }
        }
        for c in 0..17 {
            a[(1, c)] += f[c] / v.ms;
            a[(3, c)] += l[i] * f[c] / v.iyy;
            a[(5, c)] += s[i] * f[c] / v.ixx;
            a[(7 + 2 * i, c)] -= f[c] / v.mu;
        }
        a[(7 + 2 * i, 6 + 2 * i)] -= v.kt / v.mu;
    }
    a
}

/// exp(A): scale by 2^-s so that ||A 2^-s|| < 1/2, 30 Taylor terms, square s times.
fn expm_taylor(a: &DMatrix<f64>) -> DMatrix<f64> {
    let norm = a.abs().row_sum().max();
    let s = (norm / 0.5).log2().ceil().max(0.0) as i32;
    let scaled = a / 2f64.powi(s);
    let n = a.nrows();
    let mut term = DMatrix::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..30 {
        term = &term * &scaled / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[test]
fn rk4_converges_at_fourth_order_to_the_matrix_exponential() {
    let v = Vehicle::default();
    let c = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let a = lmfc_matrix(&v, 20.0, 5.0, -80.0, 80.0, -17.1);
    // An initial state that excites heave, pitch, roll and the wheels (m, rad, m/s, rad/s).
    let mut x0 = [0.0; 14];
    x0[0] = 0.02;
    x0[1] = -0.1;
    x0[2] = 0.01;
    x0[5] = 0.05;
    x0[6] = 0.005;
    x0[9] = -0.2;
    x0[12] = -0.004;
    let t_end = 0.5;
    let mut full = DVector::<f64>::zeros(17);
    for i in 0..14 {
        full[i] = x0[i];
    }
    let at = &a * t_end;
    let exact = expm_taylor(&at) * &full;
    // The two exponentials agree (Pade of nalgebra vs Taylor here) far below the RK4 errors
    // measured (> 1e-8): ||A t|| ~ 3e3 costs both a few digits in the squarings.
    let pade = at.exp() * &full;
    assert!(
        (&exact - &pade).amax() < 1e-10 * exact.amax(),
        "Taylor vs Pade: {:e}",
        (&exact - &pade).amax()
    );
    let mut errors = Vec::new();
    for dt in [2e-3, 1e-3, 5e-4] {
        let timing = Timing::new(1.0, t_end, dt).unwrap();
        let tr = simulate(
            &v,
            &c,
            &AnyRoad::Flat,
            timing,
            None,
            Some(x0),
            &Hardware::default(),
        )
        .unwrap();
        let last = tr.n_samples - 1;
        assert!((tr.t[last] - t_end).abs() < 1e-12);
        let state = &tr.states[last * 14..(last + 1) * 14];
        // Each state against its exact value, relative to that state's scale over the run.
        let err = (0..14)
            .map(|i| (state[i] - exact[i]).abs())
            .fold(0.0, f64::max);
        errors.push(err / exact.amax());
        eprintln!("dt = {dt:e}: relative error {:e}", err / exact.amax());
    }
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} for dt halved (expected ~16): {errors:?}"
        );
    }
    assert!(errors[2] < 1e-6, "{errors:?}");
}
