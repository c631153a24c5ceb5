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
