//! Criterion benches of the ensemble kernel, per road-step, on the one-road lane type every
//! instruction set has (plain `f64`): the bare closed-loop RK4 march over a generated ISO 8608
//! class C road, the same with the streamed metrics, and road generation alone. `cargo bench
//! --bench ensemble`. The dispatched AVX2/AVX-512 kernel is timed through `Batch` by
//! `examples/canonical_batch.rs` and `benches/bench_batch.py` (each further lane type here
//! would be two more copies of the kernel to compile in this binary).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

use damperx::march::dynamics::{Coeffs, N_STATE};
use damperx::march::integrator::LaneRun;
use damperx::march::metrics::{LaneMetrics, MetricSettings, DEFAULT_SEAT};
use damperx::march::observe::{Observer, Sample};
use damperx::road::iso8608::{
    Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass, RoadLines, TwoTrackProfile,
    DEFAULT_ROAD_LENGTH,
};
use damperx::simd::Real;
use damperx::vehicle::G;
use damperx::{Controller, Lmfc, Vehicle};

const STEPS: usize = 2000;
const DT: f64 = 1e-3;
const SPEED: f64 = 20.0;

struct Discard;
impl<T> Observer<T> for Discard {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, T>) {
        let x = s.x;
        black_box(x);
    }
}

fn profiles(n: usize) -> Vec<TwoTrackProfile> {
    let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap();
    let mut g = Iso8608Generator::new(RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap()).unwrap();
    (0..n)
        .map(|i| {
            g.generate(1, i as u64, -3.2, SPEED * STEPS as f64 * DT + 0.1)
                .unwrap()
                .1
        })
        .collect()
}

fn march<T: Real>(roads: &[TwoTrackProfile], metrics: bool) {
    let car = Vehicle::default();
    let ctrl = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let refs: Vec<&TwoTrackProfile> = roads.iter().take(T::LANES).collect();
    let speed = vec![SPEED; T::LANES];
    let wb = vec![car.wheelbase(); T::LANES];
    let mut coeffs = Coeffs::<T>::from_lanes(|_| (&car, &ctrl));
    coeffs.set_inputs(false, false);
    let run = LaneRun {
        coeffs,
        roads: &refs,
        grid: None,
        speed: &speed,
        wheelbase: &wb,
        reference: None,
        dt: DT,
        n_steps: STEPS,
        x0: [T::splat(0.0); N_STATE],
        noise: None,
    };
    if metrics {
        let loads = vec![car.static_wheel_load(G); T::LANES];
        let s = MetricSettings::new(DEFAULT_SEAT.0, DEFAULT_SEAT.1, 0, DT).unwrap();
        let mut m = LaneMetrics::<T>::new(s, &loads, &[]).unwrap();
        black_box(run.run(&mut m, None).unwrap());
        black_box(m.finish());
    } else {
        black_box(run.run(&mut Discard, None).unwrap());
    }
}

fn bench_kernel(c: &mut Criterion) {
    let roads = profiles(8);
    for metrics in [false, true] {
        let name = if metrics {
            "kernel_with_metrics"
        } else {
            "kernel_bare"
        };
        let mut g = c.benchmark_group(name);
        g.sample_size(20);
        macro_rules! lanes {
            ($t:ty, $n:expr) => {
                g.throughput(Throughput::Elements((STEPS * $n) as u64));
                g.bench_with_input(BenchmarkId::new("lanes", $n), &$n, |b, _| {
                    b.iter(|| march::<$t>(&roads, metrics))
                });
            };
        }
        lanes!(f64, 1);
        g.finish();
    }
}

fn bench_generation(c: &mut Criterion) {
    let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.59 }).unwrap();
    let mut g = Iso8608Generator::new(RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap()).unwrap();
    let mut out = TwoTrackProfile::default();
    let mut lines = RoadLines::default();
    let mut grp = c.benchmark_group("road_generation");
    grp.sample_size(20);
    grp.bench_function("class_c_1km_road_223m_stretch", |b| {
        let mut i = 0;
        b.iter(|| {
            i += 1;
            g.generate_into(1, i, -3.2, 220.1, &mut lines, &mut out)
                .unwrap();
            black_box(&out);
        })
    });
    grp.finish();
}

criterion_group!(benches, bench_kernel, bench_generation);
criterion_main!(benches);
