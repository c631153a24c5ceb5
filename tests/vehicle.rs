//! The car of `src/vehicle.rs`: the allocation against the defining properties of MODEL.md's
//! minimum-norm pseudo-inverse (`M P = I`, no force on the warp pattern, M's null space), the
//! geometry against MODEL.md's conventions, and validation naming the field.

// Matrix entries indexed by row and column read better than zipped iterators.
#![allow(clippy::needless_range_loop)]

use damperx::vehicle::{TyreModel, Vehicle, N_PLANT, STATE_NAMES};
use damperx::Error;

#[test]
fn allocation_is_the_minimum_norm_inverse_of_m() {
    // Against the two properties that define pinv(M) for a full-row-rank M: M P = I (the modal
    // demands are met exactly) and P's columns lie in M's row space, i.e. are orthogonal to
    // its null space: the warp pattern w = (1, -1, -1, 1) (sum 0 gives heave; with it,
    // pitch needs w_fl + w_fr = 0 = w_rl + w_rr, and roll w_fl = -w_rl).
    for v in [
        Vehicle::default(),
        Vehicle {
            a: 1.1,
            b: 1.9,
            track: 1.7,
            ..Vehicle::default()
        },
    ] {
        let p = v.allocation();
        let l = [-v.a, -v.a, v.b, v.b];
        let s = [v.track / 2.0, -v.track / 2.0, v.track / 2.0, -v.track / 2.0];
        let m = [[1.0; 4], l, s];
        for r in 0..3 {
            for c in 0..3 {
                let mp: f64 = (0..4).map(|i| m[r][i] * p[i][c]).sum();
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((mp - want).abs() < 1e-12, "(M P)[{r}][{c}] = {mp}");
            }
        }
        let warp = [1.0, -1.0, -1.0, 1.0];
        for row in &m {
            let mw: f64 = (0..4).map(|i| row[i] * warp[i]).sum();
            assert!(mw.abs() < 1e-12, "warp is not in M's null space: {mw}");
        }
        for c in 0..3 {
            let dot: f64 = (0..4).map(|i| p[i][c] * warp[i]).sum();
            assert!(dot.abs() < 1e-12, "column {c} of P carries warp: {dot}");
        }
    }
}

#[test]
fn geometry_follows_model_md() {
    // MODEL.md: levers l = (-a, -a, +b, +b), sides s = (+w/2, -w/2, +w/2, -w/2), L = a + b
    // (3.1 m for the paper's car); the state order of MODEL.md names 14 states.
    let v = Vehicle::default();
    assert_eq!(v.levers(), [-1.4, -1.4, 1.7, 1.7]);
    assert_eq!(v.sides(), [0.795, -0.795, 0.795, -0.795]);
    assert!((v.wheelbase() - 3.1).abs() < 1e-15);
    assert_eq!(STATE_NAMES.len(), N_PLANT);
    assert_eq!(
        (STATE_NAMES[0], STATE_NAMES[6], STATE_NAMES[13]),
        ("heave", "wheel_fl", "wheel_rr_rate")
    );
    // Table 1.
    assert_eq!(
        (v.ms, v.mu.front, v.ksf, v.ksr, v.kt.front),
        (1500.0, 59.0, 16000.0, 17000.0, 190000.0)
    );
    assert_eq!(
        (v.ixx, v.iyy, v.a, v.b, v.track),
        (460.0, 2160.0, 1.4, 1.7, 1.59)
    );
    // On its bump stops the springs stiffen by k_bs; linearised drops the limits.
    let limited = Vehicle {
        travel_limit: Some(0.08),
        tyre: TyreModel::Unilateral,
        ..v
    };
    let stops = limited.on_bump_stops().unwrap();
    assert_eq!(stops.ksf, v.ksf + v.bump_stop_stiffness);
    assert_eq!((stops.tyre, stops.travel_limit), (TyreModel::Linear, None));
    assert_eq!(limited.linearised(), v);
    assert!(v.on_bump_stops().is_none());
}

#[test]
fn bad_cars_name_the_field() {
    let name = |v: Vehicle| match v.validate() {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    let d = Vehicle::default();
    assert_eq!(name(Vehicle { ms: 0.0, ..d }), "ms");
    assert_eq!(name(Vehicle { iyy: f64::NAN, ..d }), "iyy");
    assert_eq!(name(Vehicle { track: -1.0, ..d }), "track");
    assert_eq!(
        name(Vehicle {
            ct: (-1.0).into(),
            ..d
        }),
        "ct"
    );
    assert_eq!(
        name(Vehicle {
            travel_limit: Some(0.0),
            ..d
        }),
        "travel_limit"
    );
    assert_eq!(
        name(Vehicle {
            bump_stop_stiffness: f64::INFINITY,
            ..d
        }),
        "bump_stop_stiffness"
    );
    for (field, car) in [
        (
            "arb_front",
            Vehicle {
                arb_front: -1.0,
                ..d
            },
        ),
        (
            "arb_rear",
            Vehicle {
                arb_rear: f64::NAN,
                ..d
            },
        ),
        (
            "tyre_footprint",
            Vehicle {
                tyre_footprint: -0.1,
                ..d
            },
        ),
        (
            "tyre_footprint",
            Vehicle {
                tyre_footprint: f64::INFINITY,
                ..d
            },
        ),
        (
            "mu",
            Vehicle {
                mu: damperx::vehicle::PerAxle {
                    front: 40.0,
                    rear: 0.0,
                },
                ..d
            },
        ),
        (
            "kt",
            Vehicle {
                kt: damperx::vehicle::PerAxle {
                    front: -1.0,
                    rear: 2e5,
                },
                ..d
            },
        ),
    ] {
        assert_eq!(name(car), field);
    }
    assert!(d.validate().is_ok());
    assert_eq!(
        TyreModel::from_name("unilateral").unwrap(),
        TyreModel::Unilateral
    );
    for n in TyreModel::NAMES {
        assert_eq!(TyreModel::from_name(n).unwrap().name(), n);
    }
    match TyreModel::from_name("tubeless") {
        Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "tyre"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn static_rest_is_the_car_placed_on_the_road() {
    // Against MODEL.md's statics written out here. On heights with each track's front and
    // rear corner equal (a plane under the car), the rigid placement of the whole car: heave
    // the mean, roll (left - right) / w (left side up positive), no pitch, the wheels on the
    // road, nothing deflected. On a warped set of heights, the seven force balances of
    // MODEL.md's plant (body heave, pitch, roll; each wheel) with every velocity 0.
    use damperx::linear::static_rest;
    let v = Vehicle {
        a: 1.2,
        b: 1.5,
        track: 1.6,
        ..Vehicle::default()
    };
    assert_eq!(static_rest(&v, [0.0; 4]).unwrap(), [0.0; N_PLANT]);
    let (zl, zr) = (2.13, 2.07);
    let x = static_rest(&v, [zl, zr, zl, zr]).unwrap();
    let want = [
        0.5 * (zl + zr),
        0.0,
        0.0,
        0.0,
        (zl - zr) / v.track,
        0.0,
        zl,
        0.0,
        zr,
        0.0,
        zl,
        0.0,
        zr,
        0.0,
    ];
    for i in 0..N_PLANT {
        assert!(
            (x[i] - want[i]).abs() < 1e-13,
            "state {i}: {} vs {}",
            x[i],
            want[i]
        );
    }
    let w = [0.01, -0.02, 0.03, 0.005];
    let x = static_rest(&v, w).unwrap();
    let l = [-v.a, -v.a, v.b, v.b];
    let s = [v.track / 2.0, -v.track / 2.0, v.track / 2.0, -v.track / 2.0];
    let k = [v.ksf, v.ksf, v.ksr, v.ksr];
    let f: Vec<f64> = (0..4)
        .map(|i| -k[i] * (x[0] + l[i] * x[2] + s[i] * x[4] - x[6 + 2 * i]))
        .collect();
    let scale = v.kt.front * 0.03;
    assert!(f.iter().sum::<f64>().abs() < 1e-9 * scale);
    assert!((0..4).map(|i| l[i] * f[i]).sum::<f64>().abs() < 1e-9 * scale);
    assert!((0..4).map(|i| s[i] * f[i]).sum::<f64>().abs() < 1e-9 * scale);
    for i in 0..4 {
        let wheel = -f[i] - v.kt.corners()[i] * (x[6 + 2 * i] - w[i]);
        assert!(wheel.abs() < 1e-9 * scale, "wheel {i}: {wheel}");
        assert_eq!(x[7 + 2 * i], 0.0);
    }
    assert!(static_rest(&v, [f64::NAN, 0.0, 0.0, 0.0]).is_err());
}
