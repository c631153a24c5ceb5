//! Ensemble engine proofs (issue 3), at the crate level: the same batch on 1 and 2 rayon
//! threads and in lanes of 1, 2, 4 and 8 gives bit-identical rows; a chunk of a batch
//! (`first_road`) equals the matching rows of the whole; a cancel flag set before the start
//! stops the run with `Error::Cancelled`; `replay(i)` reproduces row i and the recorded traces;
//! a diverging run is flagged without disturbing its lane-mates.

mod common;

use std::sync::atomic::{AtomicBool, AtomicUsize};

use damperx::ensemble::{run_on_threads, Batch, BatchOutput, BatchRoad, Quantity};
use damperx::march::metrics::{metric_names, N_METRICS};
use damperx::road::iso8608::{RoadClass, DEFAULT_ROAD_LENGTH};
use damperx::{AnyRoad, Error, ProfileRoad};

/// 11 roads: lanes of 8 leave the second group partly filled.
fn small_batch() -> Batch {
    Batch {
        seed: 7,
        n_roads: 11,
        duration: 0.5,
        ..common::paper_lmfc(common::iso8608(RoadClass::C, DEFAULT_ROAD_LENGTH))
    }
}

fn run(b: &Batch, threads: usize) -> BatchOutput {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| b.run(&AtomicUsize::new(0), &AtomicBool::new(false)))
        .unwrap()
}

fn bits(rows: &[[f64; N_METRICS]]) -> Vec<u64> {
    rows.iter().flatten().map(|v| v.to_bits()).collect()
}

fn assert_rows_identical(a: &[[f64; N_METRICS]], b: &[[f64; N_METRICS]], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: row count");
    if bits(a) != bits(b) {
        let names = metric_names();
        for (i, (ra, rb)) in a.iter().zip(b).enumerate() {
            for c in 0..N_METRICS {
                assert_eq!(
                    ra[c].to_bits(),
                    rb[c].to_bits(),
                    "{what}: row {i} {}: {} vs {}",
                    names[c],
                    ra[c],
                    rb[c]
                );
            }
        }
    }
}

#[test]
fn rows_are_sane() {
    let out = run(&small_batch(), 1);
    assert_eq!(out.metrics.len(), 11);
    assert!(out.divergence.iter().all(Option::is_none));
    assert!(out.metrics.iter().flatten().all(|v| v.is_finite()));
    // heave RMS (column 0) is positive and differs from road to road
    let heave: Vec<f64> = out.metrics.iter().map(|r| r[0]).collect();
    assert!(heave.iter().all(|&h| h > 0.0));
    assert!(heave.windows(2).all(|w| w[0] != w[1]));
    assert_eq!(metric_names()[0], "heave_rms");
}

#[test]
fn one_and_two_threads_bit_identical() {
    let b = small_batch();
    let one = run(&b, 1);
    let two = run(&b, 2);
    assert_rows_identical(&one.metrics, &two.metrics, "1 vs 2 threads");
    // and through the binding's entry point with an explicit thread count
    let via = run_on_threads(&b, Some(2), &AtomicUsize::new(0), &AtomicBool::new(false)).unwrap();
    assert_rows_identical(&one.metrics, &via.metrics, "run_on_threads(2)");
}

#[test]
fn one_thread_runs_on_the_calling_thread_with_the_pools_bits() {
    // Compared with: the run on a two-thread pool. One thread asks for no pool (the lane
    // groups in order on the calling thread: nothing a forked child could wait on), the
    // default count for this process's own pool; neither may move a bit.
    let b = small_batch(); // 11 roads: more than one lane group on every path
    let two = run(&b, 2);
    for threads in [Some(1), None] {
        let out = run_on_threads(&b, threads, &AtomicUsize::new(0), &AtomicBool::new(false));
        assert_rows_identical(&two.metrics, &out.unwrap().metrics, &format!("{threads:?}"));
    }
    let progress = AtomicUsize::new(0);
    let r = run_on_threads(&b, Some(1), &progress, &AtomicBool::new(true));
    assert_eq!(r, Err(Error::Cancelled));
    assert_eq!(progress.load(std::sync::atomic::Ordering::Relaxed), 0);
}

#[test]
fn lane_widths_bit_identical() {
    let mut b = small_batch();
    let eight = run(&b, 2);
    for lanes in [1, 2, 4] {
        b.lanes = lanes;
        let other = run(&b, 2);
        assert_rows_identical(
            &eight.metrics,
            &other.metrics,
            &format!("lanes {lanes} vs 8"),
        );
    }
}

#[test]
fn interleaved_grid_equals_lane_by_lane_road() {
    // The lanes of a group read one interleaved grid when they share speed and wheelbase, and
    // their own profiles one by one when they do not. Speeds cycling [20, 25] put every group on
    // the lane-by-lane path; its roads at 20 m/s must be the bits of the one-speed batch's,
    // whose groups all take the interleaved path.
    let one = small_batch();
    let mut mixed = small_batch();
    mixed.speeds = (0..mixed.n_roads)
        .map(|i| if i % 2 == 0 { 20.0 } else { 25.0 })
        .collect();
    for lanes in [8, 4, 2] {
        let (mut a, mut b) = (one.clone(), mixed.clone());
        (a.lanes, b.lanes) = (lanes, lanes);
        let (a, b) = (run(&a, 2), run(&b, 2));
        let even = |rows: &[[f64; N_METRICS]]| rows.iter().step_by(2).copied().collect::<Vec<_>>();
        assert_rows_identical(
            &even(&a.metrics),
            &even(&b.metrics),
            &format!("lanes {lanes}: interleaved vs lane by lane"),
        );
    }
}

#[test]
fn plain_march_equals_general_march() {
    // compares with: the general march (every term behind its run-time flag), which a group
    // takes as soon as one lane has a saturation or a travel limit. Limits that never bind
    // (1e300 N, 1e6 m) add only exact zeros there, so every column but the ones they switch on
    // must have the plain march's bits; on the paper car, a damped car and one with tyre
    // damping (flags the plain march still reads at run time).
    let limits = |name: &str| name.starts_with("saturation_") || name.starts_with("bump_stop_");
    let names = metric_names();
    let keep: Vec<usize> = (0..N_METRICS).filter(|&c| !limits(&names[c])).collect();
    let paper = small_batch().vehicles[0];
    let damped = damperx::Vehicle {
        csf: 1500.0,
        csr: 1400.0,
        ..paper
    };
    let tyre_damped = damperx::Vehicle {
        ct: 300.0.into(),
        ..paper
    };
    for car in [paper, damped, tyre_damped] {
        let plain = Batch {
            vehicles: vec![car],
            ..small_batch()
        };
        let mut saturating = plain.clone();
        saturating.hardware.actuator.saturation = 1e300;
        let limited = Batch {
            vehicles: vec![damperx::Vehicle {
                travel_limit: Some(1e6),
                ..car
            }],
            ..plain.clone()
        };
        let want = run(&plain, 2);
        for (what, b) in [
            ("saturation 1e300 N", saturating),
            ("travel limit 1e6 m", limited),
        ] {
            let got = run(&b, 2);
            let cols = |rows: &[[f64; N_METRICS]]| -> Vec<[f64; N_METRICS]> {
                rows.iter()
                    .map(|r| std::array::from_fn(|c| if keep.contains(&c) { r[c] } else { 0.0 }))
                    .collect()
            };
            assert_rows_identical(
                &cols(&want.metrics),
                &cols(&got.metrics),
                &format!("ct {} csf {}: plain vs {what}", car.ct.front, car.csf),
            );
        }
    }
}

#[test]
fn chunk_equals_rows_of_whole() {
    let b = small_batch();
    let whole = run(&b, 2);
    let mut part = small_batch();
    part.first_road = 5;
    part.n_roads = 4;
    part.lanes = 2;
    let chunk = run(&part, 1);
    assert_rows_identical(
        &chunk.metrics,
        &whole.metrics[5..9],
        "first_road 5, 4 roads",
    );
}

#[test]
fn other_seed_differs() {
    let a = run(&small_batch(), 2);
    let mut b = small_batch();
    b.seed = 8;
    let b = run(&b, 2);
    for (ra, rb) in a.metrics.iter().zip(&b.metrics) {
        assert_ne!(ra[0], rb[0]);
    }
}

#[test]
fn cancel_before_start() {
    let b = small_batch();
    let cancel = AtomicBool::new(true);
    let progress = AtomicUsize::new(0);
    let r = run_on_threads(&b, Some(2), &progress, &cancel);
    assert_eq!(r, Err(Error::Cancelled));
    assert_eq!(progress.load(std::sync::atomic::Ordering::Relaxed), 0);
}

#[test]
fn zero_threads_and_bad_lanes_are_refused() {
    let b = small_batch();
    let r = run_on_threads(&b, Some(0), &AtomicUsize::new(0), &AtomicBool::new(false));
    assert!(matches!(r, Err(Error::InvalidParameter { ref name, .. }) if name == "threads"));
    let mut bad = small_batch();
    bad.lanes = 3;
    assert!(
        matches!(bad.validate(), Err(Error::InvalidParameter { ref name, .. }) if name == "lanes")
    );
    let mut bad = small_batch();
    bad.n_roads = 0;
    assert!(
        matches!(bad.validate(), Err(Error::InvalidParameter { ref name, .. }) if name == "n_roads")
    );
    let mut bad = small_batch();
    bad.speeds = vec![20.0, 30.0];
    assert!(matches!(bad.validate(), Err(Error::Shape { ref name, .. }) if name == "speed"));
}

#[test]
fn replay_equals_row_and_recorded_traces() {
    let mut b = small_batch();
    b.record = vec![Quantity::States, Quantity::Forces, Quantity::Road];
    b.decimate = 5;
    let out = run(&b, 2);
    let width = 14 + 4 + 4;
    assert_eq!(out.record_width, width);
    let n = b.n_steps().unwrap();
    assert_eq!(n, 1000);
    assert_eq!(out.n_record, n / 5 + 1);
    // recording does not change the metrics
    let plain = run(&small_batch(), 1);
    assert_rows_identical(&plain.metrics, &out.metrics, "record vs metrics-only");
    for i in [0, 6, 10] {
        let (tr, row, div) = b.replay(i).unwrap();
        assert!(div.is_none());
        assert_rows_identical(&[row], &out.metrics[i..i + 1], &format!("replay({i})"));
        assert_eq!(tr.n_samples, n + 1);
        let rec = &out.traces[i];
        assert_eq!(rec.len(), out.n_record * width);
        for (j, k) in (0..=n).step_by(5).enumerate() {
            let r = &rec[j * width..(j + 1) * width];
            assert_eq!(
                &r[..14],
                &tr.states[k * 14..(k + 1) * 14],
                "road {i} states at {k}"
            );
            assert_eq!(
                &r[14..18],
                &tr.forces[k * 4..(k + 1) * 4],
                "road {i} forces at {k}"
            );
            assert_eq!(
                &r[18..22],
                &tr.road[k * 4..(k + 1) * 4],
                "road {i} road at {k}"
            );
        }
    }
    assert!(b.replay(11).is_err());
}

#[test]
fn divergent_lane_is_flagged_alone() {
    // a spike of 1e300 m at x = 100 m: only the 150 m/s run reaches it within 1 s
    let road = ProfileRoad::new(
        vec![0.0, 5.0, 5.5, 6.0, 99.0, 100.0, 101.0, 200.0],
        vec![0.0, 0.0, 0.05, 0.0, 0.0, 1e300, 0.0, 0.0],
        vec![0.0, 0.0, 0.05, 0.0, 0.0, 1e300, 0.0, 0.0],
    )
    .unwrap();
    let mut b = small_batch();
    b.road = BatchRoad::Fixed(AnyRoad::Profile(road));
    b.warmup = 0.0;
    b.duration = 1.0;
    // The 0.5 m spacing is a 1 m shortest wavelength: 8 steps of it at 150 m/s need dt <= 0.83 ms.
    b.dt = 5e-4;
    b.n_roads = 4;
    b.lanes = 4;
    b.speeds = vec![20.0, 150.0, 25.0, 30.0];
    let out = run(&b, 1);
    let flagged: Vec<usize> = (0..4).filter(|&i| out.divergence[i].is_some()).collect();
    assert_eq!(flagged, vec![1]);
    let d = out.divergence[1].as_ref().unwrap();
    assert!(d.t >= 99.0 / 150.0 - 1e-3 && d.t <= 1.0, "t = {}", d.t);
    for i in [0, 2, 3] {
        assert!(out.metrics[i].iter().all(|v| v.is_finite()), "row {i}");
        let mut alone = b.clone();
        alone.speeds = vec![b.speeds[i]];
        alone.n_roads = 1;
        alone.lanes = 1;
        let one = run(&alone, 1);
        assert_rows_identical(
            &one.metrics,
            &out.metrics[i..i + 1],
            &format!("road {i} alone"),
        );
    }
}
