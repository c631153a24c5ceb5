//! A user's linear controller (issue 11) against the built-in laws it can be written as.
//!
//! The LTI matrices below are written in the test from MODEL.md's equations (PD eq. 20-22,
//! LMFC eq. 26-27, skyhook `f_i = -c dzb_i`), not taken from the engine, and each run is
//! compared with the built-in controller's run of the same car and road: traces to 1e-12
//! relative, batch metrics to 1e-12. The engine's own conversion (`Controller::to_lti`) must
//! give those matrices, and its laws the built-in batch metrics too. A mixed lane group (LTI
//! and built-in lanes together) must give each lane the row it gets alone, and the linear
//! analysis must carry the controller states. (The kernel's cost of an LTI law is timed by
//! the `eval_8_lanes` bench in `benches/engine.rs`.)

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
        seat: damperx::march::metrics::DEFAULT_SEAT,
        record: vec![],
        decimate: 1,
        lanes: 4,
        hardware: Default::default(),
        metric_groups: damperx::march::metrics::MetricGroups::ALL,
    }
}

/// Metrics that are small differences of large signals (signed mean powers) or integrals of a
/// low-frequency weighting of them (MSDV): rounding differences of 1e-16 in the law's sums
/// reach them amplified by their condition number (measured ~1e3), so they are held to 1e-9.
fn ill_conditioned(name: &str) -> bool {
    name.starts_with("power_mean") || name == "msdv"
}

/// A law's matrices with the measurement columns spread over every measurement name, so two
/// laws that name their signals differently (skyhook: three rates here, the engine's
/// conversion the fourteen states it reads) compare entry by entry: B and D are
/// `order x 39` and `nu x 39` in [`Measurement::all`] order.
struct Spread {
    order: usize,
    outputs: &'static str,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

fn spread(law: &Lti) -> Spread {
    let all = damperx::controller::Measurement::all();
    let (n, ny, nu) = (law.order, law.n_measurements(), law.outputs.len());
    let col = |m| all.iter().position(|a| *a == m).unwrap();
    let (mut b, mut d) = (vec![0.0; n * all.len()], vec![0.0; nu * all.len()]);
    for (k, &m) in law.measurements.iter().enumerate() {
        for r in 0..n {
            b[r * all.len() + col(m)] = law.b[r * ny + k];
        }
        for r in 0..nu {
            d[r * all.len() + col(m)] = law.d[r * ny + k];
        }
    }
    Spread {
        order: n,
        outputs: law.outputs.name(),
        a: law.a.clone(),
        b,
        c: law.c.clone(),
        d,
    }
}

#[test]
fn to_lti_is_the_model_md_law() {
    // compares with: the matrices of PD, LMFC and skyhook written above from MODEL.md
    // (pd_lti, lmfc_lti, skyhook_lti), entry by entry after aligning the measurements by
    // name: 1e-14 of each matrix's largest entry (the same products in another order at
    // most). State feedback's conversion is f = -K x over the fourteen states.
    let car = damped();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let cases = [
        (
            "pd",
            Controller::Pd(Pd::new(20.0, 5.0).unwrap()),
            pd_lti(&car, 20.0, 5.0),
        ),
        ("lmfc", lmfc, lmfc_lti(&car, 20.0, 5.0, -80.0, 80.0, -17.1)),
        (
            "skyhook",
            Controller::Skyhook { c_sky: 2500.0 },
            skyhook_lti(&car, 2500.0),
        ),
    ];
    for (what, builtin, written) in cases {
        let g = spread(&builtin.to_lti(&car).unwrap());
        let w = spread(written.lti().unwrap());
        assert_eq!(
            (g.order, g.outputs),
            (w.order, w.outputs),
            "{what}: order, outputs"
        );
        for (m, g, w) in [
            ("A", &g.a, &w.a),
            ("B", &g.b, &w.b),
            ("C", &g.c, &w.c),
            ("D", &g.d, &w.d),
        ] {
            assert_eq!(g.len(), w.len(), "{what} {m}: shape");
            if !w.is_empty() {
                close(&format!("{what} {m}"), g, w, 1e-14);
            }
        }
    }
    // State feedback: D = -K over (body, rates, wheels), written here from MODEL.md's state.
    let mut k = [[0.0; 14]; 4];
    for (i, row) in k.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (1 + i * 14 + j) as f64 * if j % 3 == 0 { -1.0 } else { 1.0 };
        }
    }
    let sf = Controller::StateFeedback(damperx::controller::StateFeedback::new(k).unwrap());
    let got = sf.to_lti(&car).unwrap();
    let state = |j: usize| -> String {
        // MODEL.md's state order: z dz theta dtheta phi dphi, then zu_i dzu_i per corner
        let corners = ["fl", "fr", "rl", "rr"];
        match j {
            0..=5 => BODY[j].to_string(),
            _ if j.is_multiple_of(2) => format!("wheel_{}", corners[(j - 6) / 2]),
            _ => format!("wheel_{}_rate", corners[(j - 7) / 2]),
        }
    };
    assert_eq!((got.order, got.outputs.name()), (0, "forces"));
    for (i, row) in k.iter().enumerate() {
        for (j, kij) in row.iter().enumerate() {
            let m = damperx::controller::Measurement::from_name(&state(j)).unwrap();
            let col = got.measurements.iter().position(|x| *x == m).unwrap();
            assert_eq!(
                got.d[i * 14 + col],
                -kij,
                "state feedback D[{i}, {}]",
                state(j)
            );
        }
    }
}

#[test]
fn batch_metrics_match_and_lanes_may_mix() {
    // compares with: the built-in PD, LMFC and skyhook in batch, against each written as an
    // LTI law twice, from MODEL.md (above) and by the engine's Controller::to_lti, on the same
    // four class C roads, started at rest and automatically: every metric to 1e-12 relative
    // (the ill-conditioned ones to 1e-9).
    let car = Vehicle::default();
    let lmfc = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let as_lti = lmfc_lti(&car, 20.0, 5.0, -80.0, 80.0, -17.1);
    let run = |b: &Batch| {
        b.run(&AtomicUsize::new(0), &AtomicBool::new(false))
            .unwrap()
    };
    let names = damperx::march::metrics::metric_names();
    let converted = |c: &Controller| Controller::Lti(Arc::new(c.to_lti(&car).unwrap()));
    let pd = Controller::Pd(Pd::new(20.0, 5.0).unwrap());
    let sky = Controller::Skyhook { c_sky: 2500.0 };
    let laws = [
        (
            "pd",
            pd.clone(),
            vec![pd_lti(&car, 20.0, 5.0), converted(&pd)],
        ),
        ("lmfc", lmfc.clone(), vec![as_lti.clone(), converted(&lmfc)]),
        (
            "skyhook",
            sky.clone(),
            vec![skyhook_lti(&car, 2500.0), converted(&sky)],
        ),
    ];
    for start in [Start::Rest, Start::Auto] {
        let mut lmfc_rows = None;
        for (what, builtin, ltis) in &laws {
            let mut b = batch(vec![builtin.clone()], 4);
            b.start = start;
            let want = run(&b);
            for (k, lti) in ltis.iter().enumerate() {
                b.controllers = vec![lti.clone()];
                let got = run(&b);
                for (g, w) in got.metrics.iter().zip(&want.metrics) {
                    for m in 0..names.len() {
                        let rel = if ill_conditioned(&names[m]) {
                            1e-9
                        } else {
                            1e-12
                        };
                        let tag = format!("{what} lti {k} {start:?}: {}", names[m]);
                        close_each(&tag, &g[m..m + 1], &w[m..m + 1], rel);
                    }
                }
                if *what == "lmfc" && k == 0 {
                    lmfc_rows = Some((want.clone(), got));
                }
            }
        }
        let (want, got) = lmfc_rows.expect("the LMFC case ran");
        // A mixed group (lanes alternate LTI, built-in): every lane's row is bit-identical to
        // the one it gets in a group of its own kind (the LTI terms of a lane without a law
        // are exact zeros, and the LTI lane's padded matrices are its own).
        let mut b = batch(
            vec![as_lti.clone(), lmfc.clone(), as_lti.clone(), lmfc.clone()],
            4,
        );
        b.start = start;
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
