//! The controllers of `src/controller.rs`: the LMFC design relations against the paper's
//! Table 2 and against the model-following property they exist for (derived here from
//! MODEL.md's first-order model of the PD loop, not from the engine's formulas), the design's
//! refusals, the unified per-mode law of each controller, and the demand signal `Reference`
//! against values worked out by hand.

use damperx::controller::{Controller, Lmfc, ModeLaw, Pd, Reference, StateFeedback, MODES};
use damperx::{Error, Vehicle};

#[test]
fn table2_design_gives_the_papers_gains() {
    // MODEL.md / paper Table 2: kp 20, kd 5 -> b1 = 4; am -80, bm 80 -> ku 20; km -17.1 ->
    // kpm -1.9. (Table 2's ku equals its kp: bm kd = kp^2 for these numbers.)
    let lmfc = Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap();
    for law in lmfc.law {
        assert_eq!(law.kp, 20.0);
        assert_eq!(law.kd, 5.0);
        assert_eq!(law.ku, 20.0);
        assert_eq!(law.ku, law.kp);
        assert!((law.kpm - (-1.9)).abs() < 1e-12, "kpm {}", law.kpm);
        assert_eq!((law.am, law.bm, law.km), (-80.0, 80.0, -17.1));
    }
}

/// Deterministic numbers in [0, 1) (xorshift64*).
struct Draw(u64);
impl Draw {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn designed_gains_make_the_tracking_error_follow_the_design_pole() {
    // MODEL.md models the PD loop as dy = a1 y + b1 yref with b1 = kp/kd, a1 = -b1. With the
    // outer law yref = ku r + km xm + kpm y and the reference model dxm = am xm + bm r, the
    // tracking error e = y - xm obeys
    //   de = (a1 + b1 kpm) y + (b1 km - am) xm + (b1 ku - bm) r,
    // which is de = p e, p = am - b1 km, for every r exactly when
    //   a1 + b1 kpm = p,   b1 km - am = -p,   b1 ku = bm.
    // Checked on 200 random designs (the second identity holds by the definition of p; the
    // first and third test the engine's kpm and ku).
    let mut d = Draw(77);
    for _ in 0..200 {
        let kp = 1.0 + 99.0 * d.next();
        let kd = 0.5 + 20.0 * d.next();
        let am = -(0.5 + 150.0 * d.next());
        let bm = -200.0 + 400.0 * d.next();
        let b1 = kp / kd;
        // Any km above the stability bound am / b1.
        let km = am / b1 + 0.01 + 30.0 * d.next();
        let law = Lmfc::design(kp, kd, am, bm, km).unwrap().law[0];
        let a1 = -b1;
        let p = am - b1 * km;
        assert!(p < 0.0);
        let scale = p.abs() + b1 * law.kpm.abs() + b1;
        assert!(
            (a1 + b1 * law.kpm - p).abs() < 1e-12 * scale,
            "kp {kp} kd {kd} am {am} km {km}: a1 + b1 kpm = {} vs p = {p}",
            a1 + b1 * law.kpm
        );
        assert!(
            (b1 * law.ku - bm).abs() < 1e-12 * bm.abs().max(1.0),
            "b1 ku = {} vs bm = {bm}",
            b1 * law.ku
        );
    }
}

#[test]
fn an_unstable_design_is_refused_with_its_pole_and_bound() {
    // am - b1 km >= 0 is refused (MODEL.md: stable iff km > am / b1). kp 20, kd 5 -> b1 = 4,
    // am = -80 -> km_min = -20; km = -20 puts the pole at exactly 0, km = -25 at +20.
    for (km, pole) in [(-20.0, 0.0), (-25.0, 20.0)] {
        match Lmfc::design(20.0, 5.0, -80.0, 80.0, km) {
            Err(Error::UnstableDesign {
                mode,
                pole: p,
                km_min,
            }) => {
                assert_eq!(mode, "heave");
                assert_eq!(p, pole);
                assert_eq!(km_min, -20.0);
            }
            other => panic!("km = {km}: expected UnstableDesign, got {other:?}"),
        }
    }
    // Just above the bound it is accepted.
    assert!(Lmfc::design(20.0, 5.0, -80.0, 80.0, -19.999).is_ok());
    // Per mode, the error names the mode that breaks it.
    let e = Lmfc::design_per_mode(
        [20.0; 3],
        [5.0; 3],
        [-80.0; 3],
        [80.0; 3],
        [-17.1, -17.1, -30.0],
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::UnstableDesign { ref mode, .. } if mode == "roll"),
        "{e:?}"
    );
}

#[test]
fn bad_gains_name_the_parameter_and_mode() {
    let name_of = |e: Error| match e {
        Error::InvalidParameter { name, allowed, .. } => (name, allowed),
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    for (args, name) in [
        ((0.0, 5.0, -80.0, 80.0, -17.1), "kp"),
        ((20.0, f64::NAN, -80.0, 80.0, -17.1), "kd"),
        ((20.0, 5.0, 0.0, 80.0, -17.1), "am"),
        ((20.0, 5.0, -80.0, f64::INFINITY, -17.1), "bm"),
        ((20.0, 5.0, -80.0, 80.0, f64::NAN), "km"),
    ] {
        let (kp, kd, am, bm, km) = args;
        let (n, allowed) = name_of(Lmfc::design(kp, kd, am, bm, km).unwrap_err());
        assert_eq!(n, name);
        assert!(allowed.contains("heave"), "{allowed}");
    }
    let (n, allowed) = name_of(Pd::per_mode([1.0, -1.0, 1.0], [1.0; 3]).unwrap_err());
    assert_eq!((n.as_str(), allowed.contains(MODES[1])), ("kp", true));
    let (n, _) = name_of(Controller::Skyhook { c_sky: -1.0 }.validate().unwrap_err());
    assert_eq!(n, "c_sky");
    let mut k = [[0.0; 14]; 4];
    k[2][7] = f64::NAN;
    assert_eq!(name_of(StateFeedback::new(k).unwrap_err()).0, "K[2][7]");
}

#[test]
fn each_controller_is_the_unified_law_it_claims() {
    // The module's unified law: PD is ku = km = kpm = 0 with its kp, kd; passive has every
    // gain 0; the LMFC carries its design. Skyhook's state gain is MODEL.md's
    // f_i = -c_sky dzb_i, dzb_i = dz + l_i dtheta + s_i dphi.
    let pd = Controller::Pd(Pd::per_mode([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]).unwrap());
    for (j, law) in pd.laws().iter().enumerate() {
        let expected = ModeLaw {
            kp: (j + 1) as f64,
            kd: (j + 4) as f64,
            ..ModeLaw::default()
        };
        assert_eq!(*law, expected);
    }
    assert_eq!(Controller::Passive.laws(), [ModeLaw::default(); 3]);
    assert!(Controller::Passive
        .state_gain(&Vehicle::default())
        .is_none());
    let v = Vehicle::default();
    let k = Controller::Skyhook { c_sky: 1000.0 }
        .state_gain(&v)
        .unwrap();
    let (l, s) = ([-1.4, -1.4, 1.7, 1.7], [0.795, -0.795, 0.795, -0.795]);
    for i in 0..4 {
        for (j, kij) in k[i].iter().enumerate() {
            let expected = match j {
                1 => 1000.0,
                3 => 1000.0 * l[i],
                5 => 1000.0 * s[i],
                _ => 0.0,
            };
            assert!((kij - expected).abs() < 1e-12, "K[{i}][{j}] = {kij}");
        }
    }
    assert!(
        Controller::Lmfc(Lmfc::design(20.0, 5.0, -80.0, 80.0, -17.1).unwrap())
            .has_reference_model()
    );
    assert!(!pd.has_reference_model());
}

#[test]
fn reference_is_piecewise_linear_and_a_step_acts_after_its_time() {
    // Hand values: through (0, 0), (1, 2), (3, 2), (3, 5) in heave: ramp of slope 2, hold,
    // then a step at t = 3 (right-continuous; the left limit for a step ending at 3).
    let r = Reference::new(
        vec![0.0, 1.0, 3.0, 3.0],
        vec![[0.0; 3], [2.0, 0.0, 0.0], [2.0, 0.0, 0.0], [5.0, 1.0, -1.0]],
    )
    .unwrap();
    assert_eq!(r.eval(-1.0), ([0.0; 3], [0.0; 3]));
    assert_eq!(r.eval(0.5), ([1.0, 0.0, 0.0], [2.0, 0.0, 0.0]));
    assert_eq!(r.eval(2.0), ([2.0, 0.0, 0.0], [0.0; 3]));
    assert_eq!(r.eval(3.0), ([5.0, 1.0, -1.0], [0.0; 3]));
    assert_eq!(r.eval_before(3.0), ([2.0, 0.0, 0.0], [0.0; 3]));
    assert_eq!(r.eval(10.0), ([5.0, 1.0, -1.0], [0.0; 3]));
    let s = Reference::step(0.2, [0.01, 0.0, 0.0]).unwrap();
    assert_eq!(s.eval_before(0.2).0, [0.0; 3]);
    assert_eq!(s.eval(0.2).0, [0.01, 0.0, 0.0]);
    // Refusals name what is wrong.
    assert!(matches!(
        Reference::new(vec![], vec![]),
        Err(Error::Shape { .. })
    ));
    assert!(matches!(
        Reference::new(vec![0.0, 1.0], vec![[0.0; 3]]),
        Err(Error::Shape { .. })
    ));
    match Reference::new(vec![1.0, 0.5], vec![[0.0; 3]; 2]) {
        Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "reference t[1]"),
        other => panic!("{other:?}"),
    }
}
