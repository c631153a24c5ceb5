//! A user's linear controller (issue 11) against the built-in laws it can be written as.
//!
//! The LTI matrices below are written in the test from MODEL.md's equations (PD eq. 20-22,
//! LMFC eq. 26-27, skyhook `f_i = -c dzb_i`), not taken from the engine, and each run is
//! compared with the built-in controller's run of the same car and road: traces to 1e-12
//! relative. A mixed lane group (LTI and built-in lanes together) must give each lane the
//! row it gets alone, and the linear analysis must carry the controller states.

use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Arc;

use damperx::actuator::Hardware;
use damperx::controller::lti::{Lti, Matrix};
use damperx::ensemble::{Batch, BatchRoad};
use damperx::linear;
use damperx::road::iso8608::{Coherence, Iso8608, RandomRoad, RoadClass, DEFAULT_ROAD_LENGTH};
use damperx::stationary::Start;
use damperx::{simulate, AnyRoad, Controller, Lmfc, Pd, Reference, SineRoad, Timing, Vehicle};

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn mat(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> Matrix {
    let mut d = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for j in 0..cols {
            d.push(f(i, j));
        }
    }
    Matrix::new(rows, cols, d)
}

const BODY: [&str; 6] = [
    "heave",
    "heave_rate",
    "pitch",
    "pitch_rate",
    "roll",
    "roll_rate",
];

/// PD (MODEL.md): u_j = g_j (kp (0 - y_j) + kd (0 - dy_j)), g = (ms, Iyy, Ixx); order 0.
fn pd_lti(car: &Vehicle, kp: f64, kd: f64) -> Controller {
    let g = [car.ms, car.iyy, car.ixx];
    let d = mat(3, 6, |j, k| {
        if k == 2 * j {
            -g[j] * kp
        } else if k == 2 * j + 1 {
            -g[j] * kd
        } else {
            0.0
        }
    });
    let lti = Lti::new(
        mat(0, 0, |_, _| 0.0),
        mat(0, 6, |_, _| 0.0),
        mat(3, 0, |_, _| 0.0),
        d,
        &names(&BODY),
        "modes",
    )
    .unwrap();
    Controller::Lti(Arc::new(lti))
}

/// LMFC (MODEL.md eq. 26-27) per mode j with xc_j = xm_j:
/// dxm = am xm + bm r; yref = ku r + km xm + kpm y; dyref = ku dr + km dxm + kpm dy;
/// u = g (kp (yref - y) + kd (dyref - dy)).
fn lmfc_lti(car: &Vehicle, kp: f64, kd: f64, am: f64, bm: f64, km: f64) -> Controller {
    let b1 = kp / kd;
    let ku = bm / b1;
    let kpm = -km + (am + b1) / b1;
    let g = [car.ms, car.iyy, car.ixx];
    // Measurements: 6 body signals, then r_j (6 + j), r_j rate (9 + j).
    let mut meas = names(&BODY);
    meas.extend(names(&["r_heave", "r_pitch", "r_roll"]));
    meas.extend(names(&["r_heave_rate", "r_pitch_rate", "r_roll_rate"]));
    let a = mat(3, 3, |i, j| if i == j { am } else { 0.0 });
    let b = mat(3, 12, |i, k| if k == 6 + i { bm } else { 0.0 });
    let c = mat(3, 3, |j, k| {
        if j == k {
            g[j] * (kp * km + kd * km * am)
        } else {
            0.0
        }
    });
    let d = mat(3, 12, |j, k| {
        if k == 2 * j {
            g[j] * kp * (kpm - 1.0)
        } else if k == 2 * j + 1 {
            g[j] * kd * (kpm - 1.0)
        } else if k == 6 + j {
            g[j] * (kp * ku + kd * km * bm)
        } else if k == 9 + j {
            g[j] * kd * ku
        } else {
            0.0
        }
    });
    Controller::Lti(Arc::new(Lti::new(a, b, c, d, &meas, "modes").unwrap()))
}

/// Skyhook: f_i = -c (dz + l_i dtheta + s_i dphi), forces, order 0.
fn skyhook_lti(car: &Vehicle, c_sky: f64) -> Controller {
    let (l, s) = (car.levers(), car.sides());
    let d = mat(4, 3, |i, k| -c_sky * [1.0, l[i], s[i]][k]);
    let lti = Lti::new(
        mat(0, 0, |_, _| 0.0),
        mat(0, 3, |_, _| 0.0),
        mat(4, 0, |_, _| 0.0),
        d,
        &names(&["heave_rate", "pitch_rate", "roll_rate"]),
        "forces",
    )
    .unwrap();
    Controller::Lti(Arc::new(lti))
}

fn close(what: &str, got: &[f64], want: &[f64], rel: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0, "{what}: all zero");
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        err <= rel * scale,
        "{what}: max error {err:e} vs scale {scale:e}"
    );
}

/// Per entry: |got - want| <= rel |want| (+ a floor for entries that are exactly zero).
fn close_each(what: &str, got: &[f64], want: &[f64], rel: f64) {
    for (k, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= rel * b.abs().max(1e-300),
            "{what}[{k}]: {a:e} vs {b:e} ({:e} relative)",
            (a - b).abs() / b.abs()
        );
    }
}

fn damped() -> Vehicle {
    Vehicle {
        csf: 1500.0,
        csr: 1400.0,
        ..Vehicle::default()
    }
}

#[test]
fn builtin_laws_as_lti_reproduce_their_traces() {
    let car = damped();
    let road = AnyRoad::Sine(SineRoad::new(0.02, 8.0, 90.0).unwrap());
    let timing = Timing::new(15.0, 3.0, 1e-3).unwrap();
    let hw = Hardware::default();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let step = Reference::step(0.5, [0.03, 0.01, -0.01]).unwrap();
    let cases = [
        (
            "pd",
            Controller::Pd(Pd::new(20.0, 5.0).unwrap()),
            pd_lti(&car, 20.0, 5.0),
            None,
        ),
        (
            "lmfc",
            lmfc.clone(),
            lmfc_lti(&car, 20.0, 5.0, -80.0, 80.0, -17.1),
            None,
        ),
        (
            "lmfc levelling",
            lmfc,
            lmfc_lti(&car, 20.0, 5.0, -80.0, 80.0, -17.1),
            Some(&step),
        ),
        (
            "skyhook",
            Controller::Skyhook { c_sky: 2500.0 },
            skyhook_lti(&car, 2500.0),
            None,
        ),
    ];
    for (what, builtin, lti, reference) in cases {
        let want = simulate(&car, &builtin, &road, timing, reference, None, &hw).unwrap();
        let got = simulate(&car, &lti, &road, timing, reference, None, &hw).unwrap();
        close(&format!("{what} states"), &got.states, &want.states, 1e-12);
        close(&format!("{what} forces"), &got.forces, &want.forces, 1e-12);
        close(
            &format!("{what} accel"),
            &got.body_accel,
            &want.body_accel,
            1e-12,
        );
        if what.starts_with("lmfc") && reference.is_some() {
            // The controller states are LMFC's reference-model states.
            close("xm", &got.controller_states, &want.reference_model, 1e-12);
        }
    }
}

fn batch(controllers: Vec<Controller>, n_roads: usize) -> Batch {
    Batch {
        vehicles: vec![Vehicle::default()],
        controllers,
        speeds: vec![20.0],
        road: BatchRoad::Iso8608(
            RandomRoad::new(
                Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap(),
                DEFAULT_ROAD_LENGTH,
            )
            .unwrap(),
        ),
        seed: 3,
        n_roads,
        first_road: 0,
        duration: 10.0,
        dt: 1e-3,
        warmup: 0.5,
        start: Start::Rest,
        seat: damperx::metrics::DEFAULT_SEAT,
        record: vec![],
        decimate: 1,
        lanes: 4,
        hardware: Default::default(),
    }
}

/// Metrics that are small differences of large signals (signed mean powers) or integrals of a
/// low-frequency weighting of them (MSDV): rounding differences of 1e-16 in the law's sums
/// reach them amplified by their condition number (measured ~1e3), so they are held to 1e-9.
fn ill_conditioned(name: &str) -> bool {
    name.starts_with("power_mean") || name == "msdv"
}

#[test]
fn batch_metrics_match_and_lanes_may_mix() {
    let car = Vehicle::default();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let as_lti = lmfc_lti(&car, 20.0, 5.0, -80.0, 80.0, -17.1);
    let run = |b: &Batch| {
        b.run(&AtomicUsize::new(0), &AtomicBool::new(false))
            .unwrap()
    };
    let names = damperx::metrics::metric_names();
    for start in [Start::Rest, Start::Auto] {
        let mut b = batch(vec![lmfc.clone()], 4);
        b.start = start;
        let want = run(&b);
        b.controllers = vec![as_lti.clone()];
        let got = run(&b);
        for (g, w) in got.metrics.iter().zip(&want.metrics) {
            for k in 0..names.len() {
                let rel = if ill_conditioned(&names[k]) {
                    1e-9
                } else {
                    1e-12
                };
                close_each(&names[k], &g[k..k + 1], &w[k..k + 1], rel);
            }
        }
        // A mixed group (lanes alternate LTI, built-in): every lane's row is bit-identical to
        // the one it gets in a group of its own kind (the LTI terms of a lane without a law
        // are exact zeros, and the LTI lane's padded matrices are its own).
        b.controllers = vec![as_lti.clone(), lmfc.clone(), as_lti.clone(), lmfc.clone()];
        let mixed = run(&b);
        for r in 0..4 {
            let alone = if r % 2 == 0 { &got } else { &want };
            assert_eq!(
                mixed.metrics[r].map(f64::to_bits),
                alone.metrics[r].map(f64::to_bits),
                "lane {r} ({start:?})"
            );
        }
    }
}

#[test]
fn state_space_carries_the_controller_states() {
    // LMFC as an LTI law: its three states are the reference model's, so the closed-loop
    // matrix must equal the built-in LMFC's (plant + xm) with the same state order.
    let car = damped();
    let builtin = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let lti = lmfc_lti(&car, 20.0, 5.0, -80.0, 80.0, -17.1);
    let want = linear::state_space(&car, &builtin).unwrap();
    let got = linear::state_space(&car, &lti).unwrap();
    assert_eq!(got.n, 17);
    close("A", &got.a, &want.a, 1e-12);
    close("B", &got.b, &want.b, 1e-12);
    close("C_force", &got.c_force, &want.c_force, 1e-12);
}

#[test]
#[ignore = "timing; run with --ignored --nocapture in release"]
fn time_kernel() {
    use damperx::dynamics::{Coeffs, CornerForces, Inputs, N_STATE};
    use damperx::lanes::{f64x8, Real};
    let car = Vehicle::default();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let n = 8;
    let meas = names(&[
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
    ]);
    let lti = Controller::Lti(Arc::new(
        Lti::new(
            mat(n, n, |i, j| if i == j { -30.0 } else { 0.1 }),
            mat(n, 10, |_, _| 0.1),
            mat(4, n, |_, _| 1.0),
            mat(4, 10, |_, _| 1.0),
            &meas,
            "forces",
        )
        .unwrap(),
    ));
    for (what, c) in [("lmfc", &lmfc), ("lti8", &lti)] {
        let p: Coeffs<f64x8> = Coeffs::from_lanes(|_| (&car, c));
        let mut x = [f64x8::splat(0.001); N_STATE];
        let w = Inputs::zero();
        let (mut dx, mut f) = ([f64x8::splat(0.0); N_STATE], CornerForces::zero());
        let t = std::time::Instant::now();
        let reps = 2_000_000;
        for k in 0..reps {
            p.eval_into(&x, &w, &mut dx, &mut f);
            x[k % 29] += dx[k % 29] * f64x8::splat(1e-9);
        }
        println!(
            "{what}: {:.1} ns per 8-lane eval ({:e})",
            t.elapsed().as_secs_f64() / reps as f64 * 1e9,
            x[0].lane(0)
        );
    }
}
