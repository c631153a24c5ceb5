//! Real suspension hardware in the kernel (issue 25): damper curves, anti-roll bars and
//! semi-active dampers.
//!
//! What each test compares with:
//! - a car whose dampers are `Damper::linear(c)` tables against the same car given `csf`,
//!   `csr` (the paper's linear dampers): bit for bit, in traces and batch metrics;
//! - a knee damper, anti-roll bars and a semi-active skyhook over the paper's bump (on one
//!   track, so roll and the bars move) and a sine: an independent integration written here
//!   from MODEL.md's "Real suspension hardware" equations (its own derivative, the table
//!   interpolated point by point, its own fixed-step RK4 at a twentieth of the engine's step);
//! - the semi-active damper's coefficient law: MODEL.md's first-order lag
//!   `tau dc/dt = c_cmd - c` with `c_cmd = clip(-u / v, c_min, c_max)`, written here.

mod common;

use std::sync::atomic::{AtomicBool, AtomicUsize};

use damperx::actuator::{Actuator, Hardware, SemiActive};
use damperx::damper::Damper;
use damperx::ensemble::Batch;
use damperx::march::dynamics::{Coeffs, Inputs, ACT, N_STATE};
use damperx::road::iso8608::{RoadClass, DEFAULT_ROAD_LENGTH};
use damperx::road::Road;
use damperx::{AnyRoad, BumpRoad, Controller, Pd, SineRoad, Timing, Vehicle};

fn knee_car() -> Vehicle {
    Vehicle {
        damper_front: Some(
            Damper::bilinear(1000.0, 3000.0, Some(0.1), Some(500.0), Some(1200.0)).unwrap(),
        ),
        damper_rear: Some(
            Damper::new(
                &[-0.5, -0.08, 0.0, 0.05, 0.3],
                &[-900.0, -100.0, 0.0, 150.0, 700.0],
            )
            .unwrap(),
        ),
        arb_front: 25_000.0,
        arb_rear: 9_000.0,
        ct: 50.0.into(),
        ..Vehicle::default()
    }
}

#[test]
fn a_linear_table_is_the_linear_damper_to_the_bit() {
    let rate = Vehicle {
        csf: 1500.0,
        csr: 1400.0,
        ..Vehicle::default()
    };
    let table = Vehicle {
        csf: 0.0,
        csr: 0.0,
        damper_front: Some(Damper::linear(1500.0).unwrap()),
        damper_rear: Some(Damper::linear(1400.0).unwrap()),
        ..rate
    };
    let pd = Controller::Pd(Pd::new(20.0, 5.0).unwrap());
    let bump = AnyRoad::Bump(
        BumpRoad::new(0.05, 0.3, 0.5, 2.0)
            .unwrap()
            .on_track(true, false),
    );
    let timing = Timing::new(15.0, 1.5, 1e-3).unwrap();
    let hw = Hardware::default();
    let run = |v: &Vehicle| damperx::simulate(v, &pd, &bump, timing, None, None, &hw).unwrap();
    assert_eq!(run(&rate), run(&table), "simulate traces");
    let batch = |v: Vehicle| Batch {
        vehicles: vec![v],
        n_roads: 9,
        duration: 0.5,
        ..common::paper_lmfc(common::iso8608(RoadClass::C, DEFAULT_ROAD_LENGTH))
    };
    let out = |b: Batch| {
        b.run(&AtomicUsize::new(0), &AtomicBool::new(false))
            .unwrap()
            .metrics
    };
    let bits = |m: Vec<[f64; damperx::march::metrics::N_METRICS]>| -> Vec<u64> {
        m.iter().flatten().map(|v| v.to_bits()).collect()
    };
    assert_eq!(
        bits(out(batch(rate))),
        bits(out(batch(table))),
        "batch metrics"
    );
}

/// MODEL.md's full car with damper curves, bars, tyre damping and an optional semi-active
/// skyhook, written out independently of the engine's kernel.
struct Reference {
    v: Vehicle,
    curves: [(Vec<f64>, Vec<f64>); 2],
    /// `(c_sky, c_min, c_max)` of a lag-free semi-active skyhook, if any.
    skyhook: Option<(f64, f64, f64)>,
}

impl Reference {
    fn new(v: Vehicle, skyhook: Option<(f64, f64, f64)>) -> Self {
        let table = |d: Option<Damper>| {
            let d = d.expect("a curve on each axle");
            (d.velocity().to_vec(), d.force().to_vec())
        };
        Reference {
            curves: [table(v.damper_front), table(v.damper_rear)],
            v,
            skyhook,
        }
    }

    /// The table interpolated, and extrapolated along its end segments.
    fn damper(&self, axle: usize, x: f64) -> f64 {
        let (v, f) = &self.curves[axle];
        let n = v.len();
        let k = (1..n - 1).filter(|&j| v[j] <= x).count();
        f[k] + (f[k + 1] - f[k]) / (v[k + 1] - v[k]) * (x - v[k])
    }

    fn deriv(&self, s: &[f64; 14], zr: [f64; 4], dzr: [f64; 4]) -> [f64; 14] {
        let v = &self.v;
        let l = [-v.a, -v.a, v.b, v.b];
        let w = v.track;
        let side = [w / 2.0, -w / 2.0, w / 2.0, -w / 2.0];
        let k = [v.ksf, v.ksf, v.ksr, v.ksr];
        let bar = [v.arb_front, v.arb_front, v.arb_rear, v.arb_rear].map(|b| b / (w * w));
        let mu = v.mu.corners();
        let (kt, ct) = (v.kt.corners(), v.ct.corners());
        let zb = |i: usize| s[0] + l[i] * s[2] + side[i] * s[4];
        let dzb = |i: usize| s[1] + l[i] * s[3] + side[i] * s[5];
        let d: [f64; 4] = std::array::from_fn(|i| zb(i) - s[6 + 2 * i]);
        let mut out = [0.0; 14];
        let (mut fz, mut mt, mut mp) = (0.0, 0.0, 0.0);
        for i in 0..4 {
            let rate = dzb(i) - s[7 + 2 * i];
            let other = i ^ 1;
            let f = match self.skyhook {
                None => 0.0,
                Some((c_sky, c_min, c_max)) => {
                    let u = -c_sky * dzb(i);
                    let (a, b) = (-c_min * rate, -c_max * rate);
                    u.clamp(a.min(b), a.max(b))
                }
            };
            let force = -k[i] * d[i] - self.damper(i / 2, rate) - bar[i] * (d[i] - d[other]) + f;
            fz += force;
            mt += l[i] * force;
            mp += side[i] * force;
            out[6 + 2 * i] = s[7 + 2 * i];
            out[7 + 2 * i] =
                (-force - kt[i] * (s[6 + 2 * i] - zr[i]) - ct[i] * (s[7 + 2 * i] - dzr[i])) / mu[i];
        }
        out[0] = s[1];
        out[1] = fz / v.ms;
        out[2] = s[3];
        out[3] = mt / v.iyy;
        out[4] = s[5];
        out[5] = mp / v.ixx;
        out
    }

    /// Peaks of heave, pitch, roll and the four travels over `duration`, integrated by RK4
    /// at `dt`.
    fn peaks(&self, road: &AnyRoad, speed: f64, duration: f64, dt: f64) -> [f64; 7] {
        let wb = self.v.wheelbase();
        let input = |t: f64| {
            let (f, r) = (road.sample(speed * t), road.sample(speed * t - wb));
            (
                [f.left, f.right, r.left, r.right],
                [f.left_slope, f.right_slope, r.left_slope, r.right_slope].map(|g| g * speed),
            )
        };
        let add = |a: &[f64; 14], b: &[f64; 14], h: f64| -> [f64; 14] {
            std::array::from_fn(|j| a[j] + h * b[j])
        };
        let mut s = [0.0; 14];
        let mut peak = [0.0_f64; 7];
        let n = (duration / dt).round() as usize;
        for step in 0..n {
            let t = step as f64 * dt;
            let (z0, d0) = input(t);
            let (zm, dm) = input(t + 0.5 * dt);
            let (z1, d1) = input(t + dt);
            let k1 = self.deriv(&s, z0, d0);
            let k2 = self.deriv(&add(&s, &k1, 0.5 * dt), zm, dm);
            let k3 = self.deriv(&add(&s, &k2, 0.5 * dt), zm, dm);
            let k4 = self.deriv(&add(&s, &k3, dt), z1, d1);
            for j in 0..14 {
                s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            let v = &self.v;
            let l = [-v.a, -v.a, v.b, v.b];
            let side = [v.track / 2.0, -v.track / 2.0, v.track / 2.0, -v.track / 2.0];
            let mut q = [s[0], s[2], s[4], 0.0, 0.0, 0.0, 0.0];
            for i in 0..4 {
                q[3 + i] = s[0] + l[i] * s[2] + side[i] * s[4] - s[6 + 2 * i];
            }
            for (p, x) in peak.iter_mut().zip(q) {
                *p = p.max(x.abs());
            }
        }
        peak
    }
}

fn engine_peaks(tr: &damperx::Traces) -> [f64; 7] {
    let mut peak = [0.0_f64; 7];
    for k in 0..tr.n_samples {
        let s = &tr.states[14 * k..14 * k + 14];
        let d = &tr.suspension_travel[4 * k..4 * k + 4];
        let q = [s[0], s[2], s[4], d[0], d[1], d[2], d[3]];
        for (p, x) in peak.iter_mut().zip(q) {
            *p = p.max(x.abs());
        }
    }
    peak
}

#[test]
fn knee_dampers_bars_and_a_semi_active_skyhook_follow_model_md() {
    let bump = AnyRoad::Bump(
        BumpRoad::new(0.06, 0.4, 0.6, 1.0)
            .unwrap()
            .on_track(true, false),
    );
    let sine = AnyRoad::Sine(SineRoad::new(0.02, 6.0, 90.0).unwrap());
    let car = knee_car();
    let sky = (2500.0, 200.0, 3500.0);
    let semi = Hardware {
        actuator: Actuator::semi_active(SemiActive::new(sky.1, sky.2, 0.0).unwrap()),
        ..Default::default()
    };
    for (road, what) in [(&bump, "bump"), (&sine, "sine")] {
        for (skyhook, controller, hw) in [
            (None, Controller::Passive, Hardware::default()),
            (Some(sky), Controller::Skyhook { c_sky: sky.0 }, semi),
        ] {
            let (speed, duration, dt) = (12.0, 2.5, 1e-3);
            let timing = Timing::new(speed, duration, dt).unwrap();
            let tr = damperx::simulate(&car, &controller, road, timing, None, None, &hw).unwrap();
            let got = engine_peaks(&tr);
            let want = Reference::new(car, skyhook).peaks(road, speed, duration, dt / 20.0);
            for (j, (g, w)) in got.iter().zip(want).enumerate() {
                assert!(w > 1e-5, "{what}: quantity {j} does not move ({w})");
                assert!(
                    (g - w).abs() <= 1e-3 * w,
                    "{what} {}: peak {j} engine {g} reference {w}",
                    controller.name()
                );
            }
        }
    }
}

#[test]
fn the_semi_active_coefficient_lags_its_command_in_first_order() {
    let car = Vehicle {
        csf: 800.0,
        csr: 800.0,
        ..Vehicle::default()
    };
    let sky = Controller::Skyhook { c_sky: 3000.0 };
    let (c_min, c_max, tau) = (300.0, 2500.0, 0.015);
    let mut p: Coeffs<f64> = Coeffs::from_lanes(|_| (&car, &sky));
    let device = SemiActive::new(c_min, c_max, tau).unwrap();
    assert!(p.set_actuators(|_| Actuator::semi_active(device)));
    assert!(p.has_lag() && !p.is_plain());
    // States with the body rising and the wheels at rest or moving, the coefficients anywhere.
    for (dz, dzu, c) in [
        (0.3, 0.0, 300.0),
        (0.3, 0.5, 1000.0),
        (-0.2, 0.1, 2500.0),
        (0.1, 0.1, 700.0),
    ] {
        let mut x = [0.0; N_STATE];
        x[1] = dz;
        for i in 0..4 {
            x[7 + 2 * i] = dzu;
            x[ACT + i] = c;
        }
        let (dx, f) = p.eval(&x, &Inputs::zero());
        for i in 0..4 {
            let v = dz - dzu; // no pitch or roll: every corner's body point moves with dz
            let u = -3000.0 * dz;
            let cmd = if v == 0.0 {
                c_min
            } else {
                (-u / v).clamp(c_min, c_max)
            };
            let want = (cmd - c) / tau;
            assert!(
                (dx[ACT + i] - want).abs() <= 1e-12 * want.abs().max(1.0),
                "dc/dt {} vs {want}",
                dx[ACT + i]
            );
            assert_eq!(f[i], -c * v, "the force is the lagged coefficient's");
        }
    }
    // The lag integrated by the engine's march: from c_min, a constant command c* is
    // approached as c* + (c_min - c*) exp(-t / tau). The car is held at a constant body
    // velocity by giving it an enormous mass and the wheels no road.
    let heavy = Vehicle {
        ms: 1e12,
        iyy: 1e12,
        ixx: 1e12,
        mu: 1e12.into(),
        ksf: 1e-6,
        ksr: 1e-6,
        kt: 1e-6.into(),
        ..Vehicle::default()
    };
    let mut x0 = [0.0; N_STATE];
    x0[1] = 0.1;
    let hw = Hardware {
        actuator: Actuator::semi_active(device),
        ..Default::default()
    };
    let timing = Timing::new(1.0, 0.1, 1e-4).unwrap();
    let tr = damperx::run::simulate_from(
        &heavy,
        &Controller::Skyhook { c_sky: 1500.0 },
        &AnyRoad::Flat,
        timing,
        None,
        x0,
        &hw,
    )
    .unwrap();
    let target = 1500.0; // -u / v = c_sky for v = dz
    for k in (0..tr.n_samples).step_by(50) {
        let t = tr.t[k];
        let v = tr.states[14 * k + 1] - tr.states[14 * k + 7];
        let c = -tr.forces[4 * k] / v;
        let want = target + (c_min - target) * (-t / tau).exp();
        assert!(
            (c - want).abs() < 1e-6 * target,
            "t = {t}: c = {c}, first order {want}"
        );
    }
}
