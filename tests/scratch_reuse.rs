//! Buffers kept between calls (issue 12): a finished batch hands its scratch (FFT, profile and
//! grid buffers, the stationary model of its last car) to the next call on the same road
//! model. This file is its own test binary, so no other test shares the spare scratches and
//! each call below is sure to reuse the one the call before left.

mod common;

use std::sync::atomic::{AtomicBool, AtomicUsize};

use damperx::actuator::Actuator;
use damperx::ensemble::{release_buffers, Batch};
use damperx::metrics::N_METRICS;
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
    // Compared with calls that start from new buffers (`release_buffers` first). Each call in
    // between leaves its scratch with something the next must not read: the stationary model
    // of another loop of the same car and controller (an actuator lag adds its states), longer
    // and wider profiles with other roads in them.
    let b = batch();
    let mut lagged = b.clone();
    lagged.hardware.actuator = Actuator::new(None, Some(5.0), None).unwrap();
    release_buffers();
    let fresh = bits(&b, 1);
    release_buffers();
    let fresh_lagged = bits(&lagged, 1);
    assert!(fresh_lagged != fresh, "the lag changes the rows");
    assert!(bits(&b, 1) == fresh, "after a call with an actuator lag");
    assert!(bits(&lagged, 1) == fresh_lagged, "after a call without one");
    let mut longer = b.clone();
    (longer.n_roads, longer.duration, longer.seed, longer.start) = (19, 2.0, 99, Start::Rest);
    bits(&longer, 2);
    assert!(bits(&b, 1) == fresh, "after a longer, wider call");
    assert!(bits(&b, 2) == fresh, "on 2 threads");
}

#[test]
fn a_kept_road_gives_the_bits_of_a_generated_one() {
    // Compared with calls whose roads are generated (synthesised by FFT), not copied from the
    // roads earlier small calls kept (`damperx::road::iso8608::kept`), and whose stationary
    // starts sum their lines' inputs afresh: `release_buffers` drops both first. In between,
    // calls keep the same roads over longer stretches (a longer duration, a start from rest),
    // so the later calls read slices of them, and the inputs of one car at one speed serve the
    // same car at another speed, not a car of another wheelbase.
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
    let generated: Vec<Vec<u64>> = [&short, &slower, &wide, &stretched]
        .iter()
        .map(|b| {
            release_buffers();
            bits(b, 1)
        })
        .collect();
    release_buffers();
    // Asked for twice, the longer call's roads are kept.
    bits(&longer, 1);
    bits(&longer, 1);
    assert!(
        bits(&short, 1) == generated[0],
        "a slice of the longer call's roads"
    );
    assert!(
        bits(&slower, 2) == generated[1],
        "at another speed, on 2 threads"
    );
    assert!(
        bits(&wide, 2) == generated[2],
        "a call wider than the roads kept"
    );
    assert!(
        bits(&stretched, 1) == generated[3],
        "a car of another wheelbase"
    );
    assert!(bits(&short, 1) == generated[0], "the first car again");
    longer.start = Start::Rest;
    bits(&longer, 1);
    assert!(
        bits(&short, 1) == generated[0],
        "after a start from rest (its roads fade in)"
    );
}
