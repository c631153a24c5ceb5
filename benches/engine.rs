//! Criterion benches of the single-run path: one RK4 step of the closed loop, a whole 10 s
//! run at dt = 1 ms on the paper's sinusoidal road, and one derivative evaluation of eight
//! lanes under the built-in LMFC and under a user's 8-state LTI law (what the LTI terms cost
//! in the kernel). `cargo bench --bench engine` for the full measurement; `cargo test
//! --profile ci --benches` runs each once (CI's short variant).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::Arc;

use damperx::controller::lti::{Lti, Matrix};
use damperx::march::dynamics::{Coeffs, Inputs, N_STATE};
use damperx::march::integrator::rk4_step;
use damperx::simd::f64x8;
use damperx::{simulate, AnyRoad, Controller, Lmfc, SineRoad, Timing, Vehicle};

fn bench_step(c: &mut Criterion) {
    let car = Vehicle::default();
    let ctrl = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let p: Coeffs<f64> = Coeffs::from_lanes(|_| (&car, &ctrl));
    let mut w = Inputs::<f64>::zero();
    w.zr = [0.01, 0.02, -0.01, 0.0];
    // A fresh state every iteration: stepping one state millions of times would decay it
    // into subnormal numbers and time those instead.
    let x0 = [1e-3; N_STATE];
    c.bench_function("rk4_step_lmfc", |b| {
        b.iter(|| {
            let x = black_box(x0);
            let (k1, _) = p.eval(&x, &w);
            black_box(rk4_step(&x, &k1, 1e-3, |xs, _| p.eval(xs, &w).0))
        })
    });
}

fn bench_run(c: &mut Criterion) {
    let car = Vehicle::default();
    let ctrl = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let road = AnyRoad::Sine(SineRoad::new(0.05, 20.0, 90.0).unwrap());
    let timing = Timing::new(20.0, 10.0, 1e-3).unwrap();
    let mut g = c.benchmark_group("simulate");
    g.sample_size(20);
    g.bench_function("lmfc_sine_10s_dt1ms", |b| {
        b.iter(|| simulate(&car, &ctrl, &road, timing, None, None, &Default::default()).unwrap())
    });
    g.finish();
}

/// An 8-state law on ten measurements (body signals and travels), every entry non-zero, so
/// none of the kernel's LTI terms is skipped.
fn lti8() -> Controller {
    let n = 8;
    let meas: Vec<String> = [
        "heave",
        "heave_rate",
        "pitch",
        "pitch_rate",
        "roll",
        "roll_rate",
        "travel_fl",
        "travel_fr",
        "travel_rl",
        "travel_rr",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mat = |rows: usize, cols: usize, f: &dyn Fn(usize, usize) -> f64| {
        let d = (0..rows * cols).map(|k| f(k / cols, k % cols)).collect();
        Matrix::new(rows, cols, d)
    };
    let lti = Lti::new(
        mat(n, n, &|i, j| if i == j { -30.0 } else { 0.1 }),
        mat(n, 10, &|_, _| 0.1),
        mat(4, n, &|_, _| 1.0),
        mat(4, 10, &|_, _| 1.0),
        &meas,
        "forces",
    )
    .unwrap();
    Controller::Lti(Arc::new(lti))
}

fn bench_eval_lanes(c: &mut Criterion) {
    let car = Vehicle::default();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let mut g = c.benchmark_group("eval_8_lanes");
    for (what, ctrl) in [("lmfc", lmfc), ("lti_order_8", lti8())] {
        let p: Coeffs<f64x8> = Coeffs::from_lanes(|_| (&car, &ctrl));
        let w = Inputs::zero();
        let x0 = [f64x8::splat(1e-3); N_STATE];
        g.bench_function(what, |b| {
            b.iter(|| {
                let x = black_box(x0);
                let (mut dx, mut f) = (
                    [f64x8::splat(0.0); N_STATE],
                    damperx::march::dynamics::CornerForces::zero(),
                );
                p.eval_into(&x, &w, &mut dx, &mut f);
                black_box((dx, f))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_step, bench_run, bench_eval_lanes);
criterion_main!(benches);
