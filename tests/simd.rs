//! Runtime SIMD dispatch (issue 12): every instruction-set path this machine has gives the
//! bits of the plain `f64` kernel.
//!
//! What each test compares with: the one-road kernel in plain scalar `f64` arithmetic (lanes =
//! 1, the same on every path) — an AVX or AVX-512 lane that rounded, fused or selected
//! differently from scalar IEEE arithmetic would change a metric's bits; and the CPU's own
//! feature detection for which paths exist.

mod common;

use std::sync::atomic::{AtomicBool, AtomicUsize};

use damperx::actuator::{Actuator, Hardware, SensorNoise};
use damperx::ensemble::{Batch, BatchOutput, BatchRoad};
use damperx::road::iso8608::{RoadClass, DEFAULT_ROAD_LENGTH};
use damperx::simd::{with_simd, Simd};
use damperx::stationary::Start;
use damperx::vehicle::TyreModel;
use damperx::Vehicle;

fn road(class: RoadClass) -> BatchRoad {
    common::iso8608(class, DEFAULT_ROAD_LENGTH)
}

/// The canonical case of BENCHMARKS.md, shortened: 12 roads (a full lane group of 8 and a
/// padded one), stationary start.
fn canonical() -> Batch {
    Batch {
        seed: 11,
        n_roads: 12,
        duration: 1.5,
        ..common::paper_lmfc(road(RoadClass::C))
    }
}

/// Every optional term of the kernel at once, so every lane operation runs: a different car
/// per road (unilateral tyres that fly on a class E road, bump stops, passive dampers), an
/// actuator with lag, rate limit and saturation, sensor noise, started at rest.
fn everything() -> Batch {
    let paper = Vehicle::default();
    let cars = [
        paper,
        Vehicle {
            tyre: TyreModel::Unilateral,
            ..paper
        },
        Vehicle {
            travel_limit: Some(0.02),
            ..paper
        },
        Vehicle {
            csf: 1500.0,
            csr: 1400.0,
            ct: 80.0.into(),
            tyre: TyreModel::Unilateral,
            travel_limit: Some(0.03),
            ..paper
        },
    ];
    let n = 12;
    Batch {
        vehicles: (0..n).map(|i| cars[i % cars.len()]).collect(),
        speeds: (0..n).map(|i| 15.0 + i as f64).collect(),
        road: road(RoadClass::E),
        start: Start::Rest,
        record: vec![damperx::ensemble::Quantity::SuspensionTravel],
        decimate: 50,
        hardware: Hardware {
            actuator: Actuator {
                saturation: 2500.0,
                bandwidth: Some(20.0),
                rate_limit: 2.0e5,
                semi_active: None,
            },
            noise: SensorNoise {
                std: [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3],
                ..Default::default()
            },
            noise_seed: 5,
        },
        ..canonical()
    }
}

fn run(b: &Batch) -> BatchOutput {
    b.run(&AtomicUsize::new(0), &AtomicBool::new(false))
        .unwrap()
}

fn bits(out: &BatchOutput) -> Vec<u64> {
    out.metrics
        .iter()
        .flat_map(|r| r.iter().map(|v| v.to_bits()))
        .chain(out.traces.iter().flatten().map(|v| v.to_bits()))
        .collect()
}

#[test]
fn every_supported_path_gives_the_scalar_bits() {
    // compares with: the plain-f64 kernel (lanes = 1) on the baseline path
    for case in [canonical(), everything()] {
        let scalar = with_simd(Simd::Sse2, || {
            run(&Batch {
                lanes: 1,
                ..case.clone()
            })
        })
        .unwrap();
        let reference = bits(&scalar);
        assert!(scalar.metrics.iter().flatten().all(|v| v.is_finite()));
        for simd in Simd::all_supported() {
            for lanes in [2, 4, 8] {
                let b = Batch {
                    lanes,
                    ..case.clone()
                };
                let out = with_simd(simd, || run(&b)).unwrap();
                assert_eq!(out.divergence, scalar.divergence);
                assert!(
                    bits(&out) == reference,
                    "{} lanes {lanes} differs from scalar f64",
                    simd.name()
                );
            }
        }
    }
}

#[test]
fn the_case_with_everything_exercises_the_selects() {
    // compares with: the physics that must happen for the selects to matter (flights, stops
    // and saturation are counted, so the kernel took both sides of its comparisons)
    let out = with_simd(Simd::best(), || run(&everything())).unwrap();
    let names = damperx::march::metrics::metric_names();
    let total = |prefix: &str| -> f64 {
        names
            .iter()
            .enumerate()
            .filter(|(_, n)| n.starts_with(prefix))
            .map(|(i, _)| out.metrics.iter().map(|r| r[i]).sum::<f64>())
            .sum()
    };
    assert!(total("liftoff_fraction") > 0.0, "no flight");
    assert!(total("bump_stop_fraction") > 0.0, "no stop");
    assert!(total("saturation_fraction") > 0.0, "no saturation");
}

#[test]
fn paths_are_detected_and_named() {
    // compares with: the CPU's feature flags as std reports them
    assert!(Simd::Sse2.supported());
    assert_eq!(
        Simd::Avx2.supported(),
        cfg!(target_arch = "x86_64") && std::is_x86_feature_detected!("avx2")
    );
    assert_eq!(
        Simd::Avx512.supported(),
        cfg!(target_arch = "x86_64") && std::is_x86_feature_detected!("avx512f")
    );
    assert!(Simd::best().supported());
    for s in Simd::ALL {
        assert_eq!(Simd::from_name("DAMPERX_SIMD", s.name()).unwrap(), s);
    }
    assert_eq!(
        Simd::from_name("DAMPERX_SIMD", " AVX2 ").unwrap(),
        Simd::Avx2
    );
    let e = Simd::from_name("DAMPERX_SIMD", "neon").unwrap_err();
    assert!(e.to_string().contains("DAMPERX_SIMD"), "{e}");
    assert!(e.to_string().contains("sse2, avx2 or avx512"), "{e}");
    // a forced path the CPU lacks is refused, not run
    for s in Simd::ALL {
        assert_eq!(with_simd(s, || ()).is_ok(), s.supported());
    }
    // the override is scoped to the closure
    let before = damperx::simd::active().unwrap();
    with_simd(Simd::Sse2, || {
        assert_eq!(damperx::simd::active().unwrap(), Simd::Sse2)
    })
    .unwrap();
    assert_eq!(damperx::simd::active().unwrap(), before);
}
