//! The closed-loop derivative (`dynamics::Coeffs::eval`, and `linear::state_space` built from
//! it) against matrices written here from /work/shared/MODEL.md's equations, entry by entry
//! from the plant equations and composed with the controller law by matrix algebra. Nothing
//! below calls engine code to build the reference: the allocation is `M^T (M M^T)^-1` from
//! nalgebra, the gains are the user's inputs and MODEL.md's design relations.
//!
//! State order (MODEL.md): `[z, dz, theta, dtheta, phi, dphi, zu_i, dzu_i (fl fr rl rr)]`, then
//! the three LMFC reference-model states. Inputs `w = [zr (4), dzr (4), r (3), dr (3)]`.

use damperx::controller::{Controller, Lmfc, Pd};
use damperx::dynamics::{Coeffs, Inputs, N_STATE};
use damperx::linear::{state_space, N_INPUT};
use damperx::Vehicle;
use nalgebra::DMatrix;

/// The plant of MODEL.md with the actuator forces as an input:
/// `dx = A0 x + Bf f + Bw w` (14 states; Bw only on the road columns of `w`).
struct Plant {
    a0: DMatrix<f64>,
    bf: DMatrix<f64>,
    bw: DMatrix<f64>,
}

fn plant(v: &Vehicle) -> Plant {
    let l = [-v.a, -v.a, v.b, v.b];
    let s = [v.track / 2.0, -v.track / 2.0, v.track / 2.0, -v.track / 2.0];
    let k = [v.ksf, v.ksf, v.ksr, v.ksr];
    let c = [v.csf, v.csf, v.csr, v.csr];
    let mut a0 = DMatrix::<f64>::zeros(14, 14);
    let mut bf = DMatrix::<f64>::zeros(14, 4);
    let mut bw = DMatrix::<f64>::zeros(14, N_INPUT);
    // Kinematic rows: d(position) = rate.
    for p in [0, 2, 4, 6, 8, 10, 12] {
        a0[(p, p + 1)] = 1.0;
    }
    // F_i = -k_i (zb_i - zu_i) - c_i (dzb_i - dzu_i) + f_i, zb_i = z + l_i theta + s_i phi.
    // As a row over the state: coefficients of F_i (without f_i).
    let force_row = |i: usize| -> [f64; 14] {
        let mut r = [0.0; 14];
        r[0] = -k[i];
        r[2] = -k[i] * l[i];
        r[4] = -k[i] * s[i];
        r[1] = -c[i];
        r[3] = -c[i] * l[i];
        r[5] = -c[i] * s[i];
        r[6 + 2 * i] = k[i];
        r[7 + 2 * i] = c[i];
        r
    };
    for i in 0..4 {
        let fr = force_row(i);
        for j in 0..14 {
            a0[(1, j)] += fr[j] / v.ms;
            a0[(3, j)] += l[i] * fr[j] / v.iyy;
            a0[(5, j)] += s[i] * fr[j] / v.ixx;
            // mu ddzu_i = -F_i - Ku (zu_i - zr_i) - ct (dzu_i - dzr_i)
            a0[(7 + 2 * i, j)] -= fr[j] / v.mu;
        }
        a0[(7 + 2 * i, 6 + 2 * i)] -= v.kt / v.mu;
        a0[(7 + 2 * i, 7 + 2 * i)] -= v.ct / v.mu;
        bw[(7 + 2 * i, i)] = v.kt / v.mu;
        bw[(7 + 2 * i, 4 + i)] = v.ct / v.mu;
        bf[(1, i)] = 1.0 / v.ms;
        bf[(3, i)] = l[i] / v.iyy;
        bf[(5, i)] = s[i] / v.ixx;
        bf[(7 + 2 * i, i)] = -1.0 / v.mu;
    }
    Plant { a0, bf, bw }
}

/// Per-mode gains of MODEL.md's controller law (PD: ku = km = kpm = 0, no reference model).
struct Law {
    kp: [f64; 3],
    kd: [f64; 3],
    am: [f64; 3],
    bm: [f64; 3],
    km: [f64; 3],
    lmfc: bool,
}

impl Law {
    /// ku and kpm from MODEL.md's design relations: b1 = kp/kd, a1 = -b1, ku = bm/b1,
    /// kpm = -km + (am - a1)/b1.
    fn ku_kpm(&self, j: usize) -> (f64, f64) {
        if !self.lmfc {
            return (0.0, 0.0);
        }
        let b1 = self.kp[j] / self.kd[j];
        let a1 = -b1;
        (self.bm[j] / b1, -self.km[j] + (self.am[j] - a1) / b1)
    }
}

/// The closed loop `dX = A X + B w` of MODEL.md, X = 14 plant states (+ 3 reference-model
/// states for the LMFC), composed by matrix algebra:
/// `dxm = Am xm + Bm r`, `yref = Ku r + Km xm + Kpm y`, `dyref = Ku dr + Km dxm + Kpm dy`,
/// `u = G (Kp (yref - y) + Kd (dyref - dy))`, `G = diag(ms, Iyy, Ixx)` (= 1 / b_mode),
/// `f = pinv(M) u`.
fn model_matrices(v: &Vehicle, law: &Law) -> (DMatrix<f64>, DMatrix<f64>) {
    let p = plant(v);
    let n = if law.lmfc { 17 } else { 14 };
    let diag = |d: [f64; 3]| DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&d));
    // y = Y X, dy = dY X; xm = Xm X; r = R w, dr = dR w.
    let mut y = DMatrix::<f64>::zeros(3, n);
    let mut dy = DMatrix::<f64>::zeros(3, n);
    let mut xm = DMatrix::<f64>::zeros(3, n);
    let mut r = DMatrix::<f64>::zeros(3, N_INPUT);
    let mut dr = DMatrix::<f64>::zeros(3, N_INPUT);
    for j in 0..3 {
        y[(j, 2 * j)] = 1.0;
        dy[(j, 2 * j + 1)] = 1.0;
        if law.lmfc {
            xm[(j, 14 + j)] = 1.0;
        }
        r[(j, 8 + j)] = 1.0;
        dr[(j, 11 + j)] = 1.0;
    }
    let (mut ku, mut kpm) = ([0.0; 3], [0.0; 3]);
    for j in 0..3 {
        (ku[j], kpm[j]) = law.ku_kpm(j);
    }
    let km = if law.lmfc { law.km } else { [0.0; 3] };
    let (am, bm) = (diag(law.am), diag(law.bm));
    let (ku, km, kpm) = (diag(ku), diag(km), diag(kpm));
    // dxm as maps of X and w.
    let dxm_x = &am * &xm;
    let dxm_w = &bm * &r;
    // yref - y and dyref - dy as maps of X and w.
    let e_x = &km * &xm + &kpm * &y - &y;
    let e_w = &ku * &r;
    let de_x = &km * &dxm_x + &kpm * &dy - &dy;
    let de_w = &ku * &dr + &km * &dxm_w;
    let g = diag([v.ms, v.iyy, v.ixx]);
    let (kp, kd) = (diag(law.kp), diag(law.kd));
    let u_x = &g * (&kp * e_x + &kd * de_x);
    let u_w = &g * (&kp * e_w + &kd * de_w);
    // Allocation (eq. 28-29).
    let m = DMatrix::from_row_slice(
        3,
        4,
        &[
            1.0,
            1.0,
            1.0,
            1.0,
            -v.a,
            -v.a,
            v.b,
            v.b,
            v.track / 2.0,
            -v.track / 2.0,
            v.track / 2.0,
            -v.track / 2.0,
        ],
    );
    let pinv = m.transpose() * (&m * m.transpose()).try_inverse().unwrap();
    let f_x = &pinv * u_x;
    let f_w = &pinv * u_w;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, N_INPUT);
    let plant_x = &p.bf * &f_x;
    let plant_w = &p.bf * &f_w + &p.bw;
    for i in 0..14 {
        for j in 0..14 {
            a[(i, j)] = p.a0[(i, j)];
        }
        for j in 0..n {
            a[(i, j)] += plant_x[(i, j)];
        }
        for j in 0..N_INPUT {
            b[(i, j)] = plant_w[(i, j)];
        }
    }
    if law.lmfc {
        for j in 0..3 {
            for c in 0..n {
                a[(14 + j, c)] = dxm_x[(j, c)];
            }
            for c in 0..N_INPUT {
                b[(14 + j, c)] = dxm_w[(j, c)];
            }
        }
    }
    (a, b)
}

/// A car with passive and tyre dampers and unequal axles, so every term of MODEL.md's plant
/// (c_i, ct, the pitch and roll levers) shows up in the matrices.
fn damped_car() -> Vehicle {
    Vehicle {
        csf: 900.0,
        csr: 1100.0,
        ct: 150.0,
        a: 1.25,
        b: 1.55,
        track: 1.52,
        ..Vehicle::default()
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
    // And the paper's car with Table 2's gains.
    let table2 = Law {
        kp: [20.0; 3],
        kd: [5.0; 3],
        am: [-80.0; 3],
        bm: [80.0; 3],
        km: [-17.1; 3],
        lmfc: true,
    };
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
    assert!((total - (v.ms + 4.0 * v.mu) * 9.81).abs() < 1e-9 * total);
}
