//! Physical limits in the kernel (issue 9, section 2), at the crate level.
//!
//! What each test compares with: MODEL.md's forces written out here (the unilateral tyre's
//! flight acceleration and the bump stop's equal and opposite forces on body and wheel), the
//! one-lane kernel of each car alone (a lane of eight different cars must give each car's own
//! bits), the scalar comparisons behind the lane selects, and the linear loop of the paper car.

use damperx::linear::state_space;
use damperx::march::dynamics::{Coeffs, Inputs, N_STATE};
use damperx::simd::{f64x2, f64x4, f64x8, Real};
use damperx::vehicle::TyreModel;
use damperx::vehicle::G;
use damperx::{Controller, Lmfc, Vehicle};

/// A small deterministic generator (xorshift64*) of values in [-1, 1).
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        u as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn cars() -> [Vehicle; 8] {
    let paper = Vehicle::default();
    let uni = Vehicle {
        tyre: TyreModel::Unilateral,
        ..paper
    };
    let limited = Vehicle {
        travel_limit: Some(0.02),
        ..paper
    };
    let damped = Vehicle {
        csf: 1500.0,
        csr: 1400.0,
        ct: 80.0.into(),
        ..paper
    };
    [
        paper,
        uni,
        limited,
        Vehicle {
            travel_limit: Some(0.035),
            bump_stop_stiffness: 6.0e4,
            ..uni
        },
        damped,
        Vehicle {
            tyre: TyreModel::Unilateral,
            travel_limit: Some(0.01),
            ..damped
        },
        Vehicle { ms: 1650.0, ..uni },
        Vehicle {
            kt: 2.2e5.into(),
            travel_limit: Some(0.05),
            ..paper
        },
    ]
}

/// States of a few centimetres and inputs such that wheels lift and stops engage.
fn sample(d: &mut Draw) -> ([f64; N_STATE], Inputs<f64>) {
    let mut x = [0.0; N_STATE];
    for (i, v) in x.iter_mut().enumerate().take(17) {
        // positions up to 6 cm (rad for the angles), rates up to 1 m/s
        *v = if i % 2 == 0 { 0.06 } else { 1.0 } * d.next();
    }
    let mut w = Inputs::<f64>::zero();
    for i in 0..4 {
        w.zr[i] = 0.04 * d.next();
        w.dzr[i] = 0.8 * d.next();
    }
    (x, w)
}

/// Each lane of a T-wide kernel over `cars` equals the one-lane kernel of that car, bit for bit.
fn lanes_equal_single<T: Real>(cars: &[Vehicle], ctrl: &Controller) {
    let wide: Coeffs<T> = Coeffs::from_lanes(|l| (&cars[l], ctrl));
    let single: Vec<Coeffs<f64>> = (0..T::LANES)
        .map(|l| Coeffs::from_lanes(|_| (&cars[l], ctrl)))
        .collect();
    let mut d = Draw(0x9e37_79b9_7f4a_7c15);
    let (mut flights, mut stops) = (0, 0);
    for _ in 0..400 {
        let samples: Vec<_> = (0..T::LANES).map(|_| sample(&mut d)).collect();
        let x: [T; N_STATE] = std::array::from_fn(|j| T::from_fn(|l| samples[l].0[j]));
        let w = Inputs::<T> {
            zr: std::array::from_fn(|i| T::from_fn(|l| samples[l].1.zr[i])),
            dzr: std::array::from_fn(|i| T::from_fn(|l| samples[l].1.dzr[i])),
            ..Inputs::zero()
        };
        let (dx, f) = wide.eval(&x, &w);
        let load = wide.tyre_load(&x, &w);
        for l in 0..T::LANES {
            let (dx1, f1) = single[l].eval(&samples[l].0, &samples[l].1);
            let load1 = single[l].tyre_load(&samples[l].0, &samples[l].1);
            for j in 0..N_STATE {
                assert_eq!(
                    dx[j].lane(l).to_bits(),
                    dx1[j].to_bits(),
                    "lane {l} dx[{j}]"
                );
            }
            for i in 0..4 {
                assert_eq!(f[i].lane(l).to_bits(), f1[i].to_bits(), "lane {l} f[{i}]");
                assert_eq!(
                    load[i].lane(l).to_bits(),
                    load1[i].to_bits(),
                    "lane {l} load"
                );
                let w_i = cars[l].static_wheel_load(G)[i];
                flights += usize::from(load1[i] <= -w_i);
            }
            let travel = single[l].suspension_travel(&samples[l].0);
            if let Some(limit) = cars[l].travel_limit {
                stops += travel.iter().filter(|d| d.abs() > limit).count();
            }
        }
    }
    assert!(
        flights > 100 && stops > 100,
        "{flights} flights, {stops} stops"
    );
}

#[test]
fn a_lane_of_different_cars_is_each_car_alone() {
    let cars = cars();
    for ctrl in [
        Controller::Passive,
        Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap()),
    ] {
        // One lane type (each is another copy of the derivative in this binary): eight cars
        // as two lanes of four; every engine lane type is checked against f64 in tests/simd.rs.
        lanes_equal_single::<f64x4>(&cars[..4], &ctrl);
        lanes_equal_single::<f64x4>(&cars[4..], &ctrl);
    }
}

#[test]
fn flight_and_stop_forces_are_the_model() {
    // MODEL.md: F_i = -k_i d_i - c_i dd_i + f_i - k_bs (d_i -+ d_max) past the limit, on the
    // body; -F_i on the wheel, whose tyre force is max(-W_i, kt (zr - zu) + ct (dzr - dzu)).
    let car = Vehicle {
        tyre: TyreModel::Unilateral,
        travel_limit: Some(0.02),
        csf: 900.0,
        csr: 1100.0,
        ct: 50.0.into(),
        ..Vehicle::default()
    };
    let p: Coeffs<f64> = Coeffs::from_lanes(|_| (&car, &Controller::Passive));
    let w_static = car.static_wheel_load(G);
    let (lever, side, k, c) = (car.levers(), car.sides(), car.spring(), car.damper());
    let mut d = Draw(42);
    let (mut flew, mut stopped) = (0, 0);
    for _ in 0..500 {
        let (x, w) = sample(&mut d);
        let (dx, _) = p.eval(&x, &w);
        let (mut sum, mut sum_l, mut sum_s) = (0.0, 0.0, 0.0);
        for i in 0..4 {
            let zb = x[0] + lever[i] * x[2] + side[i] * x[4];
            let dzb = x[1] + lever[i] * x[3] + side[i] * x[5];
            let (zu, dzu) = (x[6 + 2 * i], x[7 + 2 * i]);
            let travel = zb - zu;
            let stop = if travel > 0.02 {
                -car.bump_stop_stiffness * (travel - 0.02)
            } else if travel < -0.02 {
                -car.bump_stop_stiffness * (travel + 0.02)
            } else {
                0.0
            };
            stopped += usize::from(stop != 0.0);
            let force = -k[i] * travel - c[i] * (dzb - dzu) + stop;
            let tyre = car.kt.front * (w.zr[i] - zu) + car.ct.front * (w.dzr[i] - dzu);
            let tyre = tyre.max(-w_static[i]);
            flew += usize::from(tyre == -w_static[i]);
            let want = (-force + tyre) / car.mu.front;
            let got = dx[7 + 2 * i];
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "wheel {i}: {got} vs {want}"
            );
            sum += force;
            sum_l += lever[i] * force;
            sum_s += side[i] * force;
        }
        for (got, want) in [
            (dx[1], sum / car.ms),
            (dx[3], sum_l / car.iyy),
            (dx[5], sum_s / car.ixx),
        ] {
            assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0));
        }
    }
    assert!(
        flew > 100 && stopped > 100,
        "{flew} flights, {stopped} stops"
    );
}

#[test]
fn lane_selects_follow_the_scalar_comparisons() {
    // compares with: f64's own `>` and `>=`, NaN included (false), in every lane position
    let vals = [
        -1.0,
        0.0,
        -0.0,
        2.5,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e-300,
    ];
    fn check<T: Real>(vals: &[f64]) {
        for shift in 0..vals.len() {
            let a = T::from_fn(|l| vals[(l + shift) % vals.len()]);
            let b = T::from_fn(|l| vals[(2 * l + 1) % vals.len()]);
            let (yes, no) = (T::splat(1.0), T::splat(0.0));
            let gt = a.gt_select(b, yes, no);
            let ge = a.ge_select(b, yes, no);
            for l in 0..T::LANES {
                let (x, y) = (a.lane(l), b.lane(l));
                assert_eq!(gt.lane(l), if x > y { 1.0 } else { 0.0 }, "{x} > {y}");
                assert_eq!(ge.lane(l), if x >= y { 1.0 } else { 0.0 }, "{x} >= {y}");
            }
        }
    }
    check::<f64>(&vals);
    check::<f64x2>(&vals);
    check::<f64x4>(&vals);
    check::<f64x8>(&vals);
}

#[test]
fn linear_analysis_is_the_contact_loop() {
    // the state space of a car with limits is that of the paper car: in contact, within them
    let ctrl = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    let plain = state_space(&Vehicle::default(), &ctrl).unwrap();
    for car in &cars()[..4] {
        assert_eq!(state_space(car, &ctrl).unwrap(), plain);
    }
}

#[test]
fn tyre_names_and_bad_limits() {
    for t in [TyreModel::Linear, TyreModel::Unilateral] {
        assert_eq!(TyreModel::from_name(t.name()).unwrap(), t);
    }
    assert_eq!(TyreModel::default(), TyreModel::Linear);
    let bad = |v: Vehicle, name: &str| match v.validate() {
        Err(damperx::Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("{name}: {other:?}"),
    };
    let paper = Vehicle::default();
    for limit in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        bad(
            Vehicle {
                travel_limit: Some(limit),
                ..paper
            },
            "travel_limit",
        );
    }
    for k in [0.0, -1.0, f64::NAN] {
        bad(
            Vehicle {
                bump_stop_stiffness: k,
                ..paper
            },
            "bump_stop_stiffness",
        );
    }
    match TyreModel::from_name("solid") {
        Err(damperx::Error::InvalidParameter { name, .. }) => assert_eq!(name, "tyre"),
        other => panic!("{other:?}"),
    }
}
