//! The integrator's order: `simulate` (fixed-step RK4 through `integrator::LaneRun`) against
//! exact solutions of the linear closed loop, with `A` and `B` those of MODEL.md written out in
//! `model_md/` (the paper car under Table 2's LMFC: 14 plant states plus the three
//! reference-model states) and the matrix exponential taken by scaling and squaring of a
//! Taylor series here (cross-checked against nalgebra's Pade `DMatrix::exp`): from an initial
//! state on a flat road, `x(t) = exp(A t) x0`; from rest on a sine road, the periodic steady
//! state from `(i w I - A)^-1 B W` plus `exp(A t)` of the start-up difference. RK4's global
//! error must fall as dt^4: halving dt divides it by ~16 (on the sine road only if the road is
//! evaluated at the stage times t, t + h/2, t + h). Also one step against RK4's stability
//! polynomial.

mod model_md;

use damperx::actuator::Hardware;
use damperx::linear::N_INPUT;
use damperx::{simulate, AnyRoad, Controller, Lmfc, SineRoad, Timing, Vehicle};
use nalgebra::{Complex, DMatrix, DVector};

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
    let (a, _) = model_md::model_matrices(&v, &model_md::table2());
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

#[test]
fn rk4_on_a_sine_road_converges_at_fourth_order() {
    // Paper car, Table 2 LMFC, from rest onto a 90-degree two-track sine (A 1 cm, lambda 5 m)
    // at 20 m/s: w = 2 pi v / lambda (4 Hz), road input W = [zr_i, i w zr_i] with
    // zr = A (1, e^{-i phi}, e^{-i k L}, e^{-i (phi + k L)}), k = 2 pi / lambda (the rear
    // trails by L). Steady state X = (i w I - A)^-1 B W, x_s(t) = Im(X e^{i w t}); from rest
    // x(t) = x_s(t) - exp(A t) x_s(0).
    let v = Vehicle::default();
    let c = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let (a, b) = model_md::model_matrices(&v, &model_md::table2());
    let (amp, lambda, phase_deg, speed) = (0.01, 5.0, 90.0, 20.0);
    let k = 2.0 * std::f64::consts::PI / lambda;
    let w = k * speed;
    let phi = f64::to_radians(phase_deg);
    let kl = k * v.wheelbase();
    let e = |theta: f64| Complex::new(theta.cos(), theta.sin());
    let zr = [e(0.0), e(-phi), e(-kl), e(-phi - kl)].map(|z| z * amp);
    let mut wv = DVector::<Complex<f64>>::zeros(N_INPUT);
    for i in 0..4 {
        wv[i] = zr[i];
        wv[4 + i] = zr[i] * Complex::new(0.0, w);
    }
    let n = a.nrows();
    let ac = a.map(|x| Complex::new(x, 0.0));
    let bc = b.map(|x| Complex::new(x, 0.0));
    let m = DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, w) - ac;
    let x_ss = m.lu().solve(&(bc * wv)).unwrap();
    let t_end = 0.6;
    let xs = |t: f64| x_ss.map(|z| (z * e(w * t)).im);
    let exact = xs(t_end) - expm_taylor(&(&a * t_end)) * xs(0.0);
    let road = AnyRoad::Sine(SineRoad::new(amp, lambda, phase_deg).unwrap());
    let mut errors = Vec::new();
    for dt in [2e-3, 1e-3, 5e-4] {
        let timing = Timing::new(speed, t_end, dt).unwrap();
        let tr = simulate(&v, &c, &road, timing, None, None, &Hardware::default()).unwrap();
        let last = tr.n_samples - 1;
        let state = &tr.states[last * 14..(last + 1) * 14];
        let err = (0..14)
            .map(|i| (state[i] - exact[i]).abs())
            .fold(0.0, f64::max);
        errors.push(err / exact.amax());
        eprintln!(
            "sine road, dt = {dt:e}: relative error {:e}",
            err / exact.amax()
        );
    }
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} for dt halved (expected ~16): {errors:?}"
        );
    }
    assert!(errors[2] < 1e-6, "{errors:?}");
}

#[test]
fn one_step_is_the_fourth_order_taylor_polynomial() {
    // Classical RK4 on dx = lambda x advances by exactly R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24,
    // z = lambda h (its stability function, from the Butcher tableau): checked to rounding for
    // real and oscillatory z, the latter as a 2-state rotation dx = [[0, w], [-w, 0]] x.
    use damperx::march::integrator::rk4_step;
    for z in [-2.5, -1.0, -0.1, 0.3, 1.0] {
        let lambda = 7.0;
        let h = z / lambda;
        let x = [1.0];
        let out = rk4_step(&x, &[lambda], h, |xs: &[f64; 1], _| [lambda * xs[0]]);
        let r = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!(
            (out[0] - r).abs() < 1e-15 * r.abs().max(1.0),
            "z={z}: {} vs {r}",
            out[0]
        );
    }
    // Rotation by w h: R(i w h) = (1 - q^2/2 + q^4/24) + i (q - q^3/6), q = w h.
    let (w, h) = (3.0, 0.2);
    let q: f64 = w * h;
    let f = |xs: &[f64; 2], _| [w * xs[1], -w * xs[0]];
    let x = [1.0, 0.0];
    let k1 = f(&x, false);
    let out = rk4_step(&x, &k1, h, f);
    let re = 1.0 - q * q / 2.0 + q.powi(4) / 24.0;
    let im = q - q.powi(3) / 6.0;
    assert!(
        (out[0] - re).abs() < 1e-15 && (out[1] + im).abs() < 1e-15,
        "{out:?}"
    );
    // The flag tells the end stage from the two midpoint stages: dx = t^3 (Simpson's rule,
    // which RK4 reduces to here, is exact for cubics): x(h) = h^4 / 4 from x(0) = 0.
    let h = 0.3;
    let mut stages = Vec::new();
    let out = rk4_step(&[0.0], &[0.0], h, |_: &[f64; 1], end| {
        stages.push(end);
        let t: f64 = if end { h } else { h / 2.0 };
        [t.powi(3)]
    });
    assert_eq!(stages, [false, false, true]);
    assert!((out[0] - h.powi(4) / 4.0).abs() < 1e-17);
}
