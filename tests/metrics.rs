//! The streamed metrics of `src/march/metrics.rs` against their definitions evaluated here on the
//! full traces of the same run (`Batch::replay`): the window (samples from `warmup_steps` on),
//! r.m.s. and peaks of the body states and accelerations, the suspension travel and dynamic
//! tyre load recomputed from the states by MODEL.md's formulas
//! (`d_i = z + l_i theta + s_i phi - zu_i`, `kt (zr_i - zu_i)`), the tyre-load ratio against
//! MODEL.md's static wheel load, the
//! seat signal `heave - x theta'' + y phi''` weighted from t = 0, and the vibration total value
//! with ISO 2631-1's factors 0.4 (pitch) and 0.63 (roll).

use damperx::actuator::{Actuator, Hardware, SemiActive};
use damperx::comfort::{Weighting, WeightingFilter};
use damperx::ensemble::{Batch, BatchRoad};
use damperx::march::metrics::{
    column_group, metric_names, select_columns, MetricGroup, MetricGroups, COMFORT_COLUMNS,
    N_METRICS,
};
use damperx::road::iso8608::{RoadClass, DEFAULT_ROAD_LENGTH};
use damperx::stationary::Start;
use damperx::vehicle::G;
use damperx::{AnyRoad, BumpRoad, Controller, Lmfc, Vehicle};

mod common;

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

#[test]
fn streamed_metrics_are_their_definitions_on_the_traces() {
    let car = Vehicle::default();
    let seat = (0.3, 0.4);
    let batch = Batch {
        vehicles: vec![car],
        controllers: vec![Controller::Lmfc(
            Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap(),
        )],
        speeds: vec![15.0],
        // A bump on the left track only: heave, pitch and roll all move.
        road: BatchRoad::Fixed(AnyRoad::Bump(
            BumpRoad::new(0.04, 0.6, 0.3, 2.0)
                .unwrap()
                .on_track(true, false),
        )),
        seed: 1,
        n_roads: 1,
        first_road: 0,
        duration: 2.0,
        dt: 1e-3,
        warmup: 0.3,
        start: Start::Rest,
        seat,
        record: vec![],
        decimate: 1,
        lanes: 1,
        hardware: Default::default(),
        metric_groups: MetricGroups::ALL,
    };
    let (tr, row, div) = batch.replay(0).unwrap();
    assert!(div.is_none());
    let names = metric_names();
    let col = |name: &str| row[names.iter().position(|n| n == name).unwrap()];
    let warm = 300;
    let n = tr.n_samples;
    assert_eq!(n, 2301);
    let state = |k: usize, i: usize| tr.states[14 * k + i];
    let measured = |f: &dyn Fn(usize) -> f64| (warm..n).map(f).collect::<Vec<f64>>();
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1e-300),
            "{what}: streamed {got} vs traces {want}"
        );
    };
    for (b, name) in ["heave", "pitch", "roll"].iter().enumerate() {
        let y = measured(&|k| state(k, 2 * b));
        close(col(&format!("{name}_rms")), rms(&y), name);
        close(col(&format!("{name}_peak")), peak(&y), name);
        let acc = measured(&|k| tr.body_accel[3 * k + b]);
        close(col(&format!("{name}_accel_rms")), rms(&acc), name);
        close(col(&format!("{name}_accel_peak")), peak(&acc), name);
    }
    let l = [-car.a, -car.a, car.b, car.b];
    let s = [
        car.track / 2.0,
        -car.track / 2.0,
        car.track / 2.0,
        -car.track / 2.0,
    ];
    let static_load = |c: usize| {
        let (a, b, len) = (car.a, car.b, car.a + car.b);
        let body = if c < 2 { b } else { a };
        car.ms * G * body / (2.0 * len) + car.mu.front * G
    };
    for (c, corner) in ["fl", "fr", "rl", "rr"].iter().enumerate() {
        let travel = measured(&|k| {
            state(k, 0) + l[c] * state(k, 2) + s[c] * state(k, 4) - state(k, 6 + 2 * c)
        });
        close(col(&format!("travel_rms_{corner}")), rms(&travel), "travel");
        close(
            col(&format!("travel_peak_{corner}")),
            peak(&travel),
            "travel",
        );
        let tyre = measured(&|k| car.kt.front * (tr.road[4 * k + c] - state(k, 6 + 2 * c)));
        let tyre_rms = rms(&tyre);
        close(
            col(&format!("tyre_load_rms_{corner}")),
            tyre_rms,
            "tyre load",
        );
        close(
            col(&format!("tyre_load_ratio_{corner}")),
            tyre_rms / static_load(c),
            "tyre load ratio",
        );
        let force = measured(&|k| tr.forces[4 * k + c]);
        close(col(&format!("force_rms_{corner}")), rms(&force), "force");
    }
    // Comfort: the seat signal and the rotations weighted from t = 0, statistics over the
    // measured window only.
    let weigh = |w: Weighting, signal: &dyn Fn(usize) -> f64| -> Vec<f64> {
        let mut f = WeightingFilter::new(w, batch.dt).unwrap();
        let all: Vec<f64> = (0..n).map(|k| f.step(signal(k))).collect();
        all[warm..].to_vec()
    };
    let acc = |k: usize, j: usize| tr.body_accel[3 * k + j];
    let seat_signal = |k: usize| acc(k, 0) - seat.0 * acc(k, 1) + seat.1 * acc(k, 2);
    let seat_w = weigh(Weighting::Wk, &seat_signal);
    let pitch_w = weigh(Weighting::We, &|k| acc(k, 1));
    let roll_w = weigh(Weighting::We, &|k| acc(k, 2));
    let seat_f = weigh(Weighting::Wf, &seat_signal);
    close(col("seat_aw"), rms(&seat_w), "seat_aw");
    close(col("seat_peak"), peak(&seat_w), "seat_peak");
    close(
        col("seat_vdv"),
        (seat_w.iter().map(|x| x.powi(4)).sum::<f64>() * batch.dt).powf(0.25),
        "seat_vdv",
    );
    close(col("pitch_aw"), rms(&pitch_w), "pitch_aw");
    close(col("roll_aw"), rms(&roll_w), "roll_aw");
    let a_v =
        (rms(&seat_w).powi(2) + (0.4 * rms(&pitch_w)).powi(2) + (0.63 * rms(&roll_w)).powi(2))
            .sqrt();
    close(col("vibration_total"), a_v, "vibration_total");
    close(
        col("msdv"),
        (seat_f.iter().map(|x| x * x).sum::<f64>() * batch.dt).sqrt(),
        "msdv",
    );
    // The bump moved everything measurably (a test on zeros would prove nothing).
    assert!(col("roll_rms") > 1e-4 && col("seat_aw") > 0.05, "{row:?}");
}

/// Each column's group follows its name: compares with the names' stems (the ISO 2631 columns
/// are `COMFORT_COLUMNS`, the per-corner stems their groups' own).
#[test]
fn each_column_is_in_the_group_its_name_says() {
    let names = metric_names();
    for (i, name) in names.iter().enumerate() {
        let stem = |s: &str| name.starts_with(s);
        let want = if COMFORT_COLUMNS.contains(&name.as_str()) {
            MetricGroup::Comfort
        } else if stem("saturation_") {
            MetricGroup::Saturation
        } else if stem("liftoff_") || stem("bump_stop_") {
            MetricGroup::Limits
        } else if stem("damper_power_") || stem("clip_fraction_") {
            MetricGroup::Dampers
        } else if stem("power_") {
            MetricGroup::Power
        } else if stem("travel_") || stem("tyre_load_") || stem("force_") {
            MetricGroup::Corners
        } else {
            MetricGroup::Body
        };
        assert_eq!(column_group(i), want, "{name}");
    }
    assert_eq!(names.len(), N_METRICS);
}

/// A batch streaming only some groups: every column of a streamed group is the same bits as
/// in the full row of the same batch (the full row is checked against its definitions on the
/// traces above), every other column is NaN, and `Limits` (the validity check's lift-off) is
/// always streamed. Two cars between them move every group: a saturated LMFC (saturation
/// columns) and a semi-active damper (damper columns).
#[test]
fn a_batch_streams_only_the_groups_asked_for() {
    let base = Batch {
        n_roads: 5,
        lanes: 4,
        ..common::paper_lmfc(common::iso8608(RoadClass::C, DEFAULT_ROAD_LENGTH))
    };
    let saturated = Batch {
        hardware: Hardware {
            actuator: Actuator {
                saturation: 400.0,
                ..Actuator::IDEAL
            },
            ..Default::default()
        },
        ..base.clone()
    };
    let semi = Batch {
        hardware: Hardware {
            actuator: Actuator::semi_active(SemiActive::new(300.0, 4000.0, 0.0).unwrap()),
            ..Default::default()
        },
        ..base
    };
    let run = |b: &Batch| b.run(&Default::default(), &Default::default()).unwrap();
    for b in [saturated, semi] {
        let full = run(&b).metrics;
        for g in MetricGroup::ALL {
            let groups = MetricGroups::ALWAYS.with(g);
            let part = run(&Batch {
                metric_groups: groups,
                ..b.clone()
            })
            .metrics;
            for (road, (f, p)) in full.iter().zip(&part).enumerate() {
                for i in 0..N_METRICS {
                    let name = &metric_names()[i];
                    if groups.has(column_group(i)) {
                        assert_eq!(f[i].to_bits(), p[i].to_bits(), "{name}, road {road}, {g:?}");
                    } else {
                        assert!(p[i].is_nan(), "{name} streamed with only {g:?}");
                    }
                }
            }
        }
        let moved = |g: MetricGroup| {
            (0..N_METRICS).any(|i| column_group(i) == g && full.iter().any(|r| r[i] != 0.0))
        };
        assert!(MetricGroup::ALL.iter().filter(|&&g| moved(g)).count() >= 6);
    }
    assert!(MetricGroups::ALWAYS.has(MetricGroup::Limits));
}

/// The columns asked for come out in the order asked, from the rows; an unknown name is an
/// error naming `metrics`. Compares with: indexing the rows by name.
#[test]
fn selected_columns_are_the_rows_in_the_order_asked() {
    let names = metric_names();
    let rows: Vec<[f64; N_METRICS]> = (0..3)
        .map(|r| std::array::from_fn(|i| (r * 1000 + i) as f64))
        .collect();
    let want = ["seat_aw", "heave_rms", "tyre_load_rms_rl"];
    let (flat, k) = select_columns(&rows, &want).unwrap();
    assert_eq!(k, 3);
    for (r, row) in rows.iter().enumerate() {
        for (j, w) in want.iter().enumerate() {
            let i = names.iter().position(|n| n == w).unwrap();
            assert_eq!(flat[r * k + j], row[i]);
        }
    }
    let err = select_columns(&rows, &["seat_aw", "comfort"]).unwrap_err();
    assert!(err.to_string().contains("metrics"), "{err}");
    assert!(MetricGroups::of_columns(&["nope"]).is_err());
    let g = MetricGroups::of_columns(&["seat_aw", "tyre_load_rms_fl"]).unwrap();
    assert_eq!(g.names(), ["corners", "comfort", "limits"]);
}
