//! The closed-loop derivative (`dynamics::Coeffs::eval`, and `linear::state_space` built from
//! it) against the matrices of MODEL.md's equations written out in `model_md/` (entry by entry
//! from the plant equations, composed with the controller law by matrix algebra; no engine
//! code builds the reference).

mod model_md;
use model_md::{model_matrices, table2, Law};

use damperx::controller::{Controller, Lmfc, Pd};
use damperx::linear::{state_space, N_INPUT};
use damperx::march::dynamics::{Coeffs, Inputs, N_STATE};
use damperx::vehicle::PerAxle;
use damperx::Vehicle;
use nalgebra::DMatrix;

/// A car with passive and tyre dampers and unequal axles, so every term of MODEL.md's plant
/// (c_i, ct, the pitch and roll levers) shows up in the matrices.
fn damped_car() -> Vehicle {
    Vehicle {
        csf: 900.0,
        csr: 1100.0,
        ct: 150.0.into(),
        a: 1.25,
        b: 1.55,
        track: 1.52,
        ..Vehicle::default()
    }
}

/// The damped car with MODEL.md's linear hardware: anti-roll bars of different stiffness and
/// wheels and tyres that differ front to rear, so each term reaches its own rows.
fn hardware_car() -> Vehicle {
    Vehicle {
        mu: PerAxle {
            front: 62.0,
            rear: 51.0,
        },
        kt: PerAxle {
            front: 2.1e5,
            rear: 1.75e5,
        },
        ct: PerAxle {
            front: 120.0,
            rear: 90.0,
        },
        arb_front: 21_000.0,
        arb_rear: 9_000.0,
        ..damped_car()
    }
}

/// Per-mode LMFC gains that differ between modes, so a mode mix-up cannot hide.
fn lmfc_law() -> Law {
    Law {
        kp: [20.0, 14.0, 9.0],
        kd: [5.0, 4.0, 3.5],
        am: [-80.0, -40.0, -25.0],
        bm: [80.0, 35.0, 20.0],
        km: [-17.1, -8.0, -5.5],
        lmfc: true,
    }
}

/// Worst |engine - model| over all entries, relative to the largest |model| entry of its row
/// (the rows mix units: 1 for kinematics, kt/mu ~ 3e3 for the wheels).
fn worst_row_error(engine: &DMatrix<f64>, model: &DMatrix<f64>) -> f64 {
    assert_eq!(engine.shape(), model.shape());
    let mut worst: f64 = 0.0;
    for i in 0..model.nrows() {
        let scale = model.row(i).amax().max(1e-300);
        for j in 0..model.ncols() {
            worst = worst.max((engine[(i, j)] - model[(i, j)]).abs() / scale);
        }
    }
    worst
}

fn check_state_space(v: &Vehicle, c: &Controller, law: &Law, what: &str) {
    let (a_ref, b_ref) = model_matrices(v, law);
    let ss = state_space(v, c).unwrap();
    assert_eq!(ss.n, a_ref.nrows(), "{what}: state count");
    let a = DMatrix::from_row_slice(ss.n, ss.n, &ss.a);
    let b = DMatrix::from_row_slice(ss.n, N_INPUT, &ss.b);
    let (ea, eb) = (worst_row_error(&a, &a_ref), worst_row_error(&b, &b_ref));
    assert!(
        ea < 1e-12,
        "{what}: A differs from MODEL.md by {ea:e} (row-relative)"
    );
    assert!(
        eb < 1e-12,
        "{what}: B differs from MODEL.md by {eb:e} (row-relative)"
    );
}

#[test]
fn lmfc_state_space_is_model_md() {
    // Compared with the matrices composed above from MODEL.md (plant eq. 1 general form,
    // controller eq. 20-27, allocation eq. 28-29), per-mode gains, damped car.
    let law = lmfc_law();
    let c =
        Controller::Lmfc(Lmfc::design_per_mode(law.kp, law.kd, law.am, law.bm, law.km).unwrap());
    check_state_space(&damped_car(), &c, &law, "LMFC, damped car");
    check_state_space(
        &hardware_car(),
        &c,
        &law,
        "LMFC, anti-roll bars, per-axle tyres",
    );
    // And the paper's car with Table 2's gains.
    let table2 = table2();
    let c = Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap());
    check_state_space(&Vehicle::default(), &c, &table2, "LMFC Table 2, paper car");
}

#[test]
fn pd_and_passive_state_space_is_model_md() {
    // Compared with the same MODEL.md composition with ku = km = kpm = 0 (PD), and with every
    // gain 0 (passive: the plant alone, entry by entry from eq. 1).
    let pd = Law {
        kp: [20.0, 12.0, 7.0],
        kd: [5.0, 3.0, 2.0],
        am: [0.0; 3],
        bm: [0.0; 3],
        km: [0.0; 3],
        lmfc: false,
    };
    let c = Controller::Pd(Pd::per_mode(pd.kp, pd.kd).unwrap());
    check_state_space(&damped_car(), &c, &pd, "PD, damped car");
    let passive = Law {
        kp: [0.0; 3],
        kd: [0.0; 3],
        ..pd
    };
    check_state_space(&damped_car(), &Controller::Passive, &passive, "passive");
    let car = hardware_car();
    check_state_space(
        &car,
        &Controller::Passive,
        &passive,
        "passive, anti-roll bars",
    );
}

/// Small deterministic numbers in [-1, 1) (xorshift64*), for states and inputs.
struct Draw(u64);
impl Draw {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[test]
fn derivative_at_random_points_is_model_md() {
    // Coeffs::eval itself (not only the unit-vector columns state_space reads) against
    // A X + B w of MODEL.md at random states and inputs: the law is linear without offset.
    let v = damped_car();
    let law = lmfc_law();
    let c =
        Controller::Lmfc(Lmfc::design_per_mode(law.kp, law.kd, law.am, law.bm, law.km).unwrap());
    let (a, b) = model_matrices(&v, &law);
    let mut coeffs = Coeffs::<f64>::from_lanes(|_| (&v, &c));
    coeffs.set_inputs(true, false);
    let mut d = Draw(0x1234_5678_9abc_def1);
    for _ in 0..50 {
        let mut x = [0.0; N_STATE];
        for xi in x.iter_mut().take(17) {
            *xi = 0.05 * d.next();
        }
        let mut w = [0.0; N_INPUT];
        for wi in w.iter_mut() {
            *wi = 0.05 * d.next();
        }
        let inputs = Inputs {
            zr: [w[0], w[1], w[2], w[3]],
            dzr: [w[4], w[5], w[6], w[7]],
            r: [w[8], w[9], w[10]],
            dr: [w[11], w[12], w[13]],
            noise: [0.0; 6],
        };
        let (dx, _) = coeffs.eval(&x, &inputs);
        let xv = nalgebra::DVector::from_row_slice(&x[..17]);
        let wv = nalgebra::DVector::from_row_slice(&w);
        let expected = &a * xv + &b * wv;
        for i in 0..17 {
            // Each row's terms are of size |A_ij x_j|: scale the tolerance by them.
            let scale: f64 = (0..17).map(|j| (a[(i, j)] * x[j]).abs()).sum::<f64>()
                + (0..N_INPUT).map(|j| (b[(i, j)] * w[j]).abs()).sum::<f64>();
            assert!(
                (dx[i] - expected[i]).abs() <= 1e-13 * scale.max(1e-300),
                "state {i}: engine {} vs MODEL.md {}",
                dx[i],
                expected[i]
            );
        }
        // Without an actuator lag the force states stay at rest.
        assert!(dx[17..].iter().all(|&v| v == 0.0));
    }
}

#[test]
fn static_wheel_loads_are_model_md() {
    // MODEL.md: W_f = ms g b / (2 L) + mu g, W_r = ms g a / (2 L) + mu g; the paper's car at
    // g = 9.81: 4,614 N front and 3,902 N rear per wheel (rounded to 1 N there).
    let w = Vehicle::default().static_wheel_load(9.81);
    assert!((w[0] - 4614.0).abs() < 0.5 && w[0] == w[1], "{w:?}");
    assert!((w[2] - 3902.0).abs() < 0.5 && w[2] == w[3], "{w:?}");
    // The four carry the whole weight.
    let total: f64 = w.iter().sum();
    let v = Vehicle::default();
    assert!((total - (v.ms + 4.0 * v.mu.front) * 9.81).abs() < 1e-9 * total);
}
