//! Buffers kept between calls (issue 12): a finished batch hands its scratch (FFT, profile and
//! grid buffers, the stationary model of its last car) to the next call on the same road
//! model, and small batches keep their roads and stationary-start inputs. This file is its own
//! test binary, and its tests take turns (`SERIAL`), so no other test shares the spare
//! scratches, the kept roads or the reuse counts: each call below is sure to reuse what the
//! call before left, and the counts ([`reuse_counts`]) show that it did, which the bits alone
//! cannot (a reuse that silently stopped would give the same bits).

mod common;

use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Mutex;

use damperx::actuator::Actuator;
use damperx::ensemble::{release_buffers, reuse_counts, Batch, Reuse};
use damperx::march::metrics::N_METRICS;
use damperx::road::iso8608::RoadClass;
use damperx::stationary::Start;

fn batch() -> Batch {
    Batch {
        seed: 7,
        n_roads: 3,
        duration: 0.5,
        // A road model no other call in this binary uses, so the first call's buffers are new.
        ..common::paper_lmfc(common::iso8608(RoadClass::D, 1234.5))
    }
}

static SERIAL: Mutex<()> = Mutex::new(());

/// [`bits`] and what the call reused (the change of [`reuse_counts`]).
fn bits_reusing(b: &Batch, threads: usize) -> (Vec<u64>, Reuse) {
    let before = reuse_counts();
    let out = bits(b, threads);
    let after = reuse_counts();
    let reused = Reuse {
        scratches: after.scratches - before.scratches,
        roads: after.roads - before.roads,
        line_inputs: after.line_inputs - before.line_inputs,
        starts: after.starts - before.starts,
    };
    (out, reused)
}

fn bits(b: &Batch, threads: usize) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let out = pool
        .install(|| b.run(&AtomicUsize::new(0), &AtomicBool::new(false)))
        .unwrap();
    assert_eq!(out.metrics[0].len(), N_METRICS);
    out.metrics.iter().flatten().map(|v| v.to_bits()).collect()
}

#[test]
fn a_reused_scratch_gives_the_bits_of_a_fresh_one() {
    // Compared with calls that start from new buffers (`release_buffers` first: they reuse no
    // scratch). Each later call reuses the scratch the one before left (one per call: each
    // runs as one lane group on one thread), which left something it must not read: the
    // stationary model of another loop of the same car and controller (an actuator lag adds
    // its states), longer and wider profiles with other roads in them.
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let b = batch();
    let mut lagged = b.clone();
    lagged.hardware.actuator = Actuator::new(None, Some(5.0), None).unwrap();
    let scratches = |(bits, reused): (Vec<u64>, Reuse)| (bits, reused.scratches);
    release_buffers();
    let (fresh, n) = scratches(bits_reusing(&b, 1));
    assert_eq!(n, 0, "a call after release_buffers allocates its scratch");
    release_buffers();
    let (fresh_lagged, n) = scratches(bits_reusing(&lagged, 1));
    assert_eq!(n, 0);
    assert!(fresh_lagged != fresh, "the lag changes the rows");
    assert_eq!(
        scratches(bits_reusing(&b, 1)),
        (fresh.clone(), 1),
        "after a call with an actuator lag"
    );
    assert_eq!(
        scratches(bits_reusing(&lagged, 1)),
        (fresh_lagged, 1),
        "after a call without one"
    );
    let mut longer = b.clone();
    (longer.n_roads, longer.duration, longer.seed, longer.start) = (19, 2.0, 99, Start::Rest);
    let (_, n) = scratches(bits_reusing(&longer, 2));
    assert!(n >= 1, "the wider call reuses the spare scratch too");
    assert_eq!(
        scratches(bits_reusing(&b, 1)),
        (fresh.clone(), 1),
        "after a longer, wider call"
    );
    let (on_two, n) = scratches(bits_reusing(&b, 2));
    assert_eq!((on_two, n), (fresh, 1), "on 2 threads");
}

#[test]
fn a_kept_road_gives_the_bits_of_a_generated_one() {
    // Compared with calls whose roads are generated (synthesised by FFT), not copied from the
    // roads earlier small calls kept (`damperx::road::iso8608::kept`), and whose stationary
    // starts sum their lines' inputs afresh: `release_buffers` drops both first, and those
    // calls copy no road and read no kept inputs. In between, calls keep the same roads over
    // longer stretches (a longer duration, a start from rest), so the later calls read slices
    // of them (4 roads copied per call), and the inputs of one car at one speed serve the same
    // car at another speed (4 reads), not a car of another wheelbase (whose rear axle starts
    // behind the kept stretch: its roads are generated again, over the union, and kept).
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let short = Batch {
        seed: 11,
        n_roads: 4,
        duration: 0.5,
        // A road model the other test of this binary does not use.
        ..common::paper_lmfc(common::iso8608(RoadClass::C, 1111.0))
    };
    let mut slower = short.clone();
    slower.speeds = vec![15.0];
    let mut wide = short.clone();
    wide.n_roads = damperx::road::iso8608::kept::KEEP + 3;
    let mut stretched = short.clone();
    let car = damperx::Vehicle::default();
    stretched.vehicles = vec![damperx::Vehicle {
        a: car.a + 0.3,
        ..car
    }];
    let mut longer = short.clone();
    longer.duration = 3.0;
    let kept = |r: Reuse| (r.roads, r.line_inputs);
    let generated: Vec<Vec<u64>> = [&short, &slower, &wide, &stretched]
        .iter()
        .map(|b| {
            release_buffers();
            let (bits, reused) = bits_reusing(b, 1);
            assert_eq!(kept(reused), (0, 0), "a call after release_buffers");
            bits
        })
        .collect();
    release_buffers();
    // Asked for twice, the longer call's roads are kept (generated both times).
    assert_eq!(kept(bits_reusing(&longer, 1).1), (0, 0));
    assert_eq!(kept(bits_reusing(&longer, 1).1), (0, 0));
    let check = |b: &Batch, threads, want: &[u64], reused: (u64, u64), what: &str| {
        let (got, r) = bits_reusing(b, threads);
        assert!(got == want, "{what}: other bits");
        assert_eq!(kept(r), reused, "{what}: (roads copied, inputs read)");
    };
    check(
        &short,
        1,
        &generated[0],
        (4, 4),
        "a slice of the longer call's roads",
    );
    check(
        &slower,
        2,
        &generated[1],
        (4, 4),
        "at another speed, on 2 threads",
    );
    check(
        &wide,
        2,
        &generated[2],
        (4, 4),
        "a call wider than the roads kept",
    );
    check(
        &stretched,
        1,
        &generated[3],
        (0, 0),
        "a car of another wheelbase",
    );
    check(&short, 1, &generated[0], (4, 4), "the first car again");
    longer.start = Start::Rest;
    // From rest: the kept roads, faded in, and no stationary start.
    let (_, r) = bits_reusing(&longer, 1);
    assert_eq!(kept(r), (4, 0), "a start from rest");
    check(
        &short,
        1,
        &generated[0],
        (4, 4),
        "after a start from rest (its roads fade in)",
    );
}

#[test]
fn a_kept_start_gives_the_bits_of_a_computed_one() {
    // Compared with the same calls after `release_buffers`, whose stationary starts are summed
    // over the lines afresh: a call repeated on kept roads takes its starts (the car's and
    // its comfort filters') from the earlier call, with the same bits; one at another speed,
    // under another controller or without the comfort filters computes its own.
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let b = Batch {
        seed: 13,
        n_roads: 4,
        duration: 0.5,
        // A road model the other tests of this binary do not use.
        ..common::paper_lmfc(common::iso8608(RoadClass::C, 1313.0))
    };
    let mut faster = b.clone();
    faster.speeds = vec![25.0];
    let mut other = b.clone();
    other.controllers = vec![damperx::Controller::Pd(
        damperx::Pd::new(15.0, 4.0).unwrap(),
    )];
    let mut bare = b.clone();
    bare.metric_groups = damperx::march::metrics::MetricGroups::ALWAYS
        .with(damperx::march::metrics::MetricGroup::Body);
    let fresh = |b: &Batch| {
        release_buffers();
        let (bits, r) = bits_reusing(b, 1);
        assert_eq!(r.starts, 0, "after release_buffers");
        bits
    };
    let want: Vec<Vec<u64>> = [&b, &faster, &other, &bare]
        .iter()
        .map(|b| fresh(b))
        .collect();
    release_buffers();
    // The first calls generate the roads, then keep them and their starts.
    let mut calls = 0;
    let mut reused = Reuse::default();
    while reused.starts == 0 {
        calls += 1;
        assert!(calls <= 3, "no kept start after {calls} calls");
        let (bits, r) = bits_reusing(&b, 1);
        assert!(bits == want[0], "call {calls}: other bits");
        reused = r;
    }
    assert_eq!(reused.starts, 4, "one start per road");
    for (what, b, want) in [
        ("another speed", &faster, &want[1]),
        ("another controller", &other, &want[2]),
        ("without the comfort filters", &bare, &want[3]),
    ] {
        let (bits, r) = bits_reusing(b, 2);
        assert!(bits == *want, "{what}: other bits");
        assert_eq!(r.starts, 0, "{what}: a start of another set-up");
        let (again, r) = bits_reusing(b, 1);
        assert!(again == *want, "{what} again: other bits");
        assert_eq!(r.starts, 4, "{what} again: its own starts, kept");
    }
}
