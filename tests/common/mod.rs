//! Fixtures shared by the engine's test binaries: the canonical batch of BENCHMARKS.md (the
//! paper car under the paper's LMFC, Table 2, at 20 m/s and dt = 1 ms, lanes of 8) on a road
//! of the caller's choice. Each test sets the fields it is about with struct-update syntax.

#![allow(dead_code)] // each test binary uses its own part

use damperx::ensemble::{Batch, BatchRoad};
use damperx::road::iso8608::{Coherence, Iso8608, RandomRoad, RoadClass};
use damperx::stationary::Start;
use damperx::{Controller, Lmfc, Vehicle};

/// An ISO 8608 road of `class` and `length` (m), tracks 1.59 m apart, isotropic coherence.
pub fn iso8608(class: RoadClass, length: f64) -> BatchRoad {
    let spec = Iso8608::iso(class, Coherence::Isotropic { track_width: 1.59 }).unwrap();
    BatchRoad::Iso8608(RandomRoad::new(spec, length).unwrap())
}

/// The canonical batch on `road`: 8 roads of 1 s after a 0.5 s warm-up, seed 1, automatic
/// start, metrics only.
pub fn paper_lmfc(road: BatchRoad) -> Batch {
    Batch {
        vehicles: vec![Vehicle::default()],
        controllers: vec![Controller::Lmfc(
            Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap(),
        )],
        speeds: vec![20.0],
        road,
        seed: 1,
        n_roads: 8,
        first_road: 0,
        duration: 1.0,
        dt: 1e-3,
        warmup: 0.5,
        start: Start::Auto,
        seat: damperx::march::metrics::DEFAULT_SEAT,
        record: vec![],
        decimate: 1,
        lanes: 8,
        hardware: Default::default(),
        metric_groups: damperx::march::metrics::MetricGroups::ALL,
    }
}
