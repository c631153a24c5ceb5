//! MODEL.md's closed loop written out as matrices, shared by the tests that compare the
//! engine with it (`closed_loop.rs`, `rk4_order.rs`). Built entry by entry from MODEL.md's
//! plant equations and composed with its controller law by matrix algebra; nothing here calls
//! engine code (the allocation is `M^T (M M^T)^-1` from nalgebra, the gains are the inputs and
//! MODEL.md's design relations).
//!
//! State order (MODEL.md): `[z, dz, theta, dtheta, phi, dphi, zu_i, dzu_i (fl fr rl rr)]`, then
//! the three LMFC reference-model states. Inputs `w = [zr (4), dzr (4), r (3), dr (3)]`.

// Each test binary uses part of this module.
#![allow(dead_code)]

use damperx::linear::N_INPUT;
use damperx::Vehicle;
use nalgebra::DMatrix;

/// The plant of MODEL.md with the actuator forces as an input:
/// `dx = A0 x + Bf f + Bw w` (14 states; Bw only on the road columns of `w`).
pub struct Plant {
    pub a0: DMatrix<f64>,
    pub bf: DMatrix<f64>,
    pub bw: DMatrix<f64>,
}

pub fn plant(v: &Vehicle) -> Plant {
    let l = [-v.a, -v.a, v.b, v.b];
    let s = [v.track / 2.0, -v.track / 2.0, v.track / 2.0, -v.track / 2.0];
    let k = [v.ksf, v.ksf, v.ksr, v.ksr];
    let c = [v.csf, v.csf, v.csr, v.csr];
    // Wheels and tyres per axle; the anti-roll bar of each corner's axle, K / w^2.
    let axle = |f: f64, r: f64| [f, f, r, r];
    let mu = axle(v.mu.front, v.mu.rear);
    let kt = axle(v.kt.front, v.kt.rear);
    let ct = axle(v.ct.front, v.ct.rear);
    let w2 = v.track * v.track;
    let bar = axle(v.arb_front / w2, v.arb_rear / w2);
    let mut a0 = DMatrix::<f64>::zeros(14, 14);
    let mut bf = DMatrix::<f64>::zeros(14, 4);
    let mut bw = DMatrix::<f64>::zeros(14, N_INPUT);
    // Kinematic rows: d(position) = rate.
    for p in [0, 2, 4, 6, 8, 10, 12] {
        a0[(p, p + 1)] = 1.0;
    }
    // F_i = -k_i (zb_i - zu_i) - c_i (dzb_i - dzu_i) - (K_arb / w^2) (d_i - d_j) + f_i,
    // zb_i = z + l_i theta + s_i phi, d_i = zb_i - zu_i, j the other corner of i's axle.
    // As a row over the state: coefficients of F_i (without f_i).
    let travel = |i: usize| -> [f64; 14] {
        let mut d = [0.0; 14];
        d[0] = 1.0;
        d[2] = l[i];
        d[4] = s[i];
        d[6 + 2 * i] = -1.0;
        d
    };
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
        let (di, dj) = (travel(i), travel(i ^ 1));
        for q in 0..14 {
            r[q] -= bar[i] * (di[q] - dj[q]);
        }
        r
    };
    for i in 0..4 {
        let fr = force_row(i);
        for j in 0..14 {
            a0[(1, j)] += fr[j] / v.ms;
            a0[(3, j)] += l[i] * fr[j] / v.iyy;
            a0[(5, j)] += s[i] * fr[j] / v.ixx;
            // mu ddzu_i = -F_i - Ku (zu_i - zr_i) - ct (dzu_i - dzr_i)
            a0[(7 + 2 * i, j)] -= fr[j] / mu[i];
        }
        a0[(7 + 2 * i, 6 + 2 * i)] -= kt[i] / mu[i];
        a0[(7 + 2 * i, 7 + 2 * i)] -= ct[i] / mu[i];
        bw[(7 + 2 * i, i)] = kt[i] / mu[i];
        bw[(7 + 2 * i, 4 + i)] = ct[i] / mu[i];
        bf[(1, i)] = 1.0 / v.ms;
        bf[(3, i)] = l[i] / v.iyy;
        bf[(5, i)] = s[i] / v.ixx;
        bf[(7 + 2 * i, i)] = -1.0 / mu[i];
    }
    Plant { a0, bf, bw }
}

/// Per-mode gains of MODEL.md's controller law (PD: ku = km = kpm = 0, no reference model).
pub struct Law {
    pub kp: [f64; 3],
    pub kd: [f64; 3],
    pub am: [f64; 3],
    pub bm: [f64; 3],
    pub km: [f64; 3],
    pub lmfc: bool,
}

impl Law {
    /// ku and kpm from MODEL.md's design relations: b1 = kp/kd, a1 = -b1, ku = bm/b1,
    /// kpm = -km + (am - a1)/b1.
    pub fn ku_kpm(&self, j: usize) -> (f64, f64) {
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
pub fn model_matrices(v: &Vehicle, law: &Law) -> (DMatrix<f64>, DMatrix<f64>) {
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

/// Table 2's gains on every mode (kp 20, kd 5, am -80, bm 80, km -17.1).
pub fn table2() -> Law {
    Law {
        kp: [20.0; 3],
        kd: [5.0; 3],
        am: [-80.0; 3],
        bm: [80.0; 3],
        km: [-17.1; 3],
        lmfc: true,
    }
}
