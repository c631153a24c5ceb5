//! The engine's error type and checks (`src/error.rs`): every check refuses NaN and the
//! infinities and names the parameter; the messages read as documented (compared with the
//! texts written out here).

use damperx::error::{
    check_finite, check_non_negative, check_positive, check_range, significant, Error,
};

fn parts(e: Error) -> (String, String, String) {
    match e {
        Error::InvalidParameter {
            name,
            value,
            allowed,
        } => (name, value, allowed),
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn checks_accept_their_range_and_refuse_the_rest() {
    // Each check against its documented range, boundaries included/excluded as stated.
    assert_eq!(check_positive("dt", 1e-300).unwrap(), 1e-300);
    assert_eq!(check_non_negative("top", 0.0).unwrap(), 0.0);
    assert_eq!(check_finite("start", -1e300).unwrap(), -1e300);
    assert_eq!(check_range("waviness", 1.0, 1.0, 4.0).unwrap(), 1.0);
    assert_eq!(check_range("waviness", 4.0, 1.0, 4.0).unwrap(), 4.0);
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(parts(check_positive("dt", v).unwrap_err()).0, "dt");
    }
    for v in [-1e-300, f64::NAN, f64::INFINITY] {
        assert_eq!(parts(check_non_negative("top", v).unwrap_err()).0, "top");
    }
    for v in [f64::NAN, f64::NEG_INFINITY] {
        assert_eq!(parts(check_finite("start", v).unwrap_err()).0, "start");
    }
    for v in [0.999, 4.001, f64::NAN] {
        let (n, _, allowed) = parts(check_range("waviness", v, 1.0, 4.0).unwrap_err());
        assert_eq!(
            (n.as_str(), allowed.as_str()),
            ("waviness", "a number in [1, 4]")
        );
    }
}

#[test]
fn messages_name_parameter_value_and_range() {
    let e = Error::invalid("speed", 400.5, "<= 353 m/s");
    assert_eq!(
        e.to_string(),
        "speed = 400.5 is invalid: expected <= 353 m/s"
    );
    let e = check_positive("dt", -0.001).unwrap_err();
    assert_eq!(
        e.to_string(),
        "dt = -0.001 is invalid: expected a finite number > 0"
    );
    let e = Error::UnstableDesign {
        mode: "pitch".into(),
        pole: 4.0,
        km_min: -20.0,
    };
    assert_eq!(
        e.to_string(),
        "unstable LMFC design (pitch): am - (kp/kd)*km = 4 must be < 0, i.e. km > am*kd/kp = -20"
    );
    let e = Error::UnstableLoop {
        mode: "heave".into(),
        re: 0.5,
        im: -2.0,
    };
    let text = e.to_string();
    assert!(text.contains("0.500000 - 2.000000i rad/s"), "{text}");
    assert!(text.contains("every 2 s"), "{text}");
}

#[test]
fn significant_rounds_to_the_shortest_form() {
    // Hand values: the documented example and a few others.
    assert_eq!(significant(0.049_999_999_999_997_16, 6), "0.05");
    assert_eq!(significant(123456.789, 3), "123000");
    assert_eq!(significant(6.25e-3, 6), "0.00625");
    assert_eq!(significant(-1.0 / 3.0, 2), "-0.33");
    assert_eq!(significant(7.0, 0), "7");
}
