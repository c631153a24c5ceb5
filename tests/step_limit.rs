//! The RK4 step limit `linear::check_step` enforces, against what RK4 does on MODEL.md's closed
//! loop: at the largest accepted step every eigenvalue of MODEL.md's `A` (eigenvalues from
//! nalgebra's Schur decomposition, `A` from `model_md/`) lies inside RK4's stability region,
//! `|R(h lambda)| <= 1` with `R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24` written here, and
//! stepping `x' = A x` with `integrator::rk4_step` stays bounded; 20 % past the limit's
//! stability boundary the same stepping blows up. What the check refuses would have diverged;
//! what it accepts does not.

mod model_md;

use damperx::actuator::Actuator;
use damperx::linear::check_step;
use damperx::march::integrator::rk4_step;
use damperx::{Controller, Error, Lmfc, Pd, Vehicle};
use nalgebra::{Complex, DMatrix};

fn rk4_gain(z: Complex<f64>) -> f64 {
    let r = Complex::new(1.0, 0.0) + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    r.norm()
}

/// Largest state magnitude after `steps` RK4 steps of `x' = A x` from a state exciting every
/// mode, relative to the start.
fn growth<const S: usize>(a: &DMatrix<f64>, h: f64, steps: usize) -> f64 {
    let f = |x: &[f64; S]| -> [f64; S] {
        let mut d = [0.0; S];
        for i in 0..S {
            d[i] = (0..S).map(|j| a[(i, j)] * x[j]).sum();
        }
        d
    };
    let mut x = [0.0; S];
    for (i, v) in x.iter_mut().enumerate() {
        *v = 1e-3 * (1.0 + (i as f64 * 0.7).sin());
    }
    let start = x.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        let k1 = f(&x);
        x = rk4_step(&x, &k1, h, |xs, _| f(xs));
        worst = worst.max(x.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
    }
    worst / start
}

fn max_dt(v: &Vehicle, c: &Controller) -> f64 {
    match check_step(v, c, &Actuator::IDEAL, 1.0) {
        Err(Error::StepTooLarge { max_dt, .. }) => max_dt,
        other => panic!("expected StepTooLarge at dt = 1 s, got {other:?}"),
    }
}

#[test]
fn accepted_steps_are_stable_and_refused_ones_would_diverge() {
    // A stiff-tyred car (fast, lightly damped wheel hop near the imaginary axis) under PD, and
    // the paper car under Table 2's LMFC (fastest mode the real reference-model pole -80).
    let stiff = Vehicle {
        kt: 900_000.0.into(),
        ..Vehicle::default()
    };
    let pd = model_md::Law {
        kp: [20.0; 3],
        kd: [5.0; 3],
        am: [0.0; 3],
        bm: [0.0; 3],
        km: [0.0; 3],
        lmfc: false,
    };
    let cases = [
        (
            stiff,
            Controller::Pd(Pd::new(20.0, 5.0).unwrap()),
            pd,
            "PD, stiff tyre",
        ),
        (
            Vehicle::default(),
            Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap()),
            model_md::table2(),
            "LMFC Table 2",
        ),
    ];
    for (v, c, law, what) in cases {
        let (a, _) = model_md::model_matrices(&v, &law);
        let h = max_dt(&v, &c);
        assert!(check_step(&v, &c, &Actuator::IDEAL, h).is_ok(), "{what}");
        assert!(
            check_step(&v, &c, &Actuator::IDEAL, h * 1.001).is_err(),
            "{what}"
        );
        let ev = a.complex_eigenvalues();
        for lambda in ev.iter() {
            let g = rk4_gain(lambda * h);
            assert!(
                g <= 1.0 + 1e-12,
                "{what}: |R(h lambda)| = {g} at lambda = {lambda}"
            );
        }
        // The step at which the fastest mode leaves the stability region, found by bisection
        // on |R| here, lies past the accepted one (the check keeps a margin).
        let unstable_at = |h: f64| ev.iter().any(|l| rk4_gain(l * h) > 1.0 + 1e-12);
        let (mut lo, mut hi) = (h, 10.0 * h);
        assert!(unstable_at(hi), "{what}");
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if unstable_at(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        assert!(hi > h * 1.05, "{what}: boundary {hi} vs accepted {h}");
        let (g_ok, g_bad) = if a.nrows() == 17 {
            (growth::<17>(&a, h, 4000), growth::<17>(&a, 1.2 * hi, 4000))
        } else {
            (growth::<14>(&a, h, 4000), growth::<14>(&a, 1.2 * hi, 4000))
        };
        assert!(g_ok < 1e3, "{what}: grew by {g_ok} at the accepted step");
        assert!(
            g_bad > 1e6,
            "{what}: only grew by {g_bad} past the stability boundary"
        );
    }
}
