//! The canonical ensemble of BENCHMARKS.md, for profiling: paper car, LMFC, class C, 20 m/s,
//! dt = 1 ms, 10 s roads (+1 s warm-up). `cargo run --release --example canonical_batch --
//! [n_roads] [lanes] [threads]`; `FLAT=1` on a flat road, `SMALL=<calls>` that many one-road
//! 0.1 s calls instead (the small-call case of `benches/bench_small.py`), `ARB=1` the paper car
//! with anti-roll bars (20 kN m/rad front, 12 kN m/rad rear), `FOOTPRINT=<m>` with a tyre
//! footprint.

use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::time::Instant;

use damperx::ensemble::{Batch, BatchRoad};
use damperx::road::iso8608::{Coherence, Iso8608, RandomRoad, RoadClass, DEFAULT_ROAD_LENGTH};
use damperx::stationary::Start;
use damperx::{Controller, Lmfc, Vehicle};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let n_roads = args.first().copied().unwrap_or(2000);
    let lanes = args.get(1).copied().unwrap_or(4);
    let threads = args.get(2).copied().unwrap_or(0);
    let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap();
    let batch = Batch {
        vehicles: vec![Vehicle {
            arb_front: if std::env::var("ARB").is_ok() {
                20e3
            } else {
                0.0
            },
            arb_rear: if std::env::var("ARB").is_ok() {
                12e3
            } else {
                0.0
            },
            tyre_footprint: std::env::var("FOOTPRINT").map_or(0.0, |l| l.parse().unwrap()),
            ..Vehicle::default()
        }],
        controllers: vec![Controller::Lmfc(
            Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap(),
        )],
        speeds: vec![20.0],
        road: if std::env::var("FLAT").is_ok() {
            BatchRoad::Fixed(damperx::AnyRoad::Flat)
        } else {
            BatchRoad::Iso8608(RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap())
        },
        seed: 1,
        n_roads,
        first_road: 0,
        duration: 10.0,
        dt: 1e-3,
        warmup: 1.0,
        start: Start::Auto,
        seat: damperx::march::metrics::DEFAULT_SEAT,
        record: vec![],
        decimate: 1,
        lanes,
        hardware: Default::default(),
        metric_groups: damperx::march::metrics::MetricGroups::ALL,
    };
    if let Ok(calls) = std::env::var("SMALL") {
        // The small-call case of bench_small.py: `calls` one-road 0.1 s batches, as
        // damperx.batch runs them (run_on_threads, default threads, no warm-up under the
        // stationary start).
        let small = Batch {
            n_roads: 1,
            duration: 0.1,
            warmup: 0.0,
            ..batch
        };
        let calls: usize = calls.parse().unwrap_or(1000);
        let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
        let t0 = Instant::now();
        for _ in 0..calls {
            damperx::ensemble::run_on_threads(&small, None, &done, &cancel).unwrap();
        }
        let s = t0.elapsed().as_secs_f64();
        println!(
            "{calls} one-road 0.1 s calls: {:.1} us per call",
            s / calls as f64 * 1e6
        );
        return;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let t0 = Instant::now();
    let out = pool
        .install(|| batch.run(&AtomicUsize::new(0), &AtomicBool::new(false)))
        .unwrap();
    let s = t0.elapsed().as_secs_f64();
    let mean_aw: f64 = out.metrics.iter().map(|r| r[51]).sum::<f64>() / n_roads as f64;
    println!(
        "{n_roads} roads, lanes {lanes}, threads {}: {s:.3} s, {:.0} road-s/s (10 s measured), \
         {:.1} ns per road-step (11 s simulated, per core), mean seat a_w {mean_aw:.4}",
        pool.current_num_threads(),
        n_roads as f64 * 10.0 / s,
        s * pool.current_num_threads() as f64 / (n_roads as f64 * 11000.0) * 1e9
    );
}
