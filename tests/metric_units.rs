//! Every metrics column has a unit: walks `metric_names()` so a column added without an entry
//! in the unit table fails here (and in the Python suite) instead of reaching users unlabelled.
//! The spot checks compare with the quantities' definitions in MODEL.md.

use damperx::march::metrics::{metric_names, metric_unit};

#[test]
fn every_metric_column_has_a_unit() {
    for name in metric_names() {
        assert!(
            metric_unit(&name).is_some(),
            "metric column {name} has no unit"
        );
    }
}

#[test]
fn units_follow_the_quantities() {
    for (name, unit) in [
        ("heave_rms", "m"),
        ("pitch_peak", "rad"),
        ("pitch_aw", "rad/s^2"),
        ("roll_aw", "rad/s^2"),
        ("roll_accel_rms", "rad/s^2"),
        ("travel_peak_rl", "m"),
        ("force_peak", "N"),
        ("force_peak_fr", "N"),
        ("tyre_load_ratio_rr", "1"),
        ("power_mean_fl", "W"),
        ("seat_vdv", "m/s^1.75"),
        ("msdv", "m/s^1.5"),
        ("saturation_longest_fl", "s"),
    ] {
        assert_eq!(metric_unit(name), Some(unit), "{name}");
    }
    // not a column: no unit, whatever its spelling resembles
    for name in ["pitch", "travel_peak", "heave_rms_fl", "seat_aw_mean", ""] {
        assert_eq!(metric_unit(name), None, "{name}");
    }
}
