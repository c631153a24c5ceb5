//! Criterion benches of the single-run path: one RK4 step of the closed loop and a whole 10 s
//! run at dt = 1 ms on the paper's sinusoidal road. `cargo bench --bench engine` for the full
//! measurement; `cargo test --profile ci --benches` runs each once (CI's short variant).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use damperx::dynamics::{Coeffs, Inputs, N_STATE};
use damperx::integrator::rk4_step;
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

criterion_group!(benches, bench_step, bench_run);
criterion_main!(benches);
