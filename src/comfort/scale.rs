//! Combining axes into a vibration total value, and ISO 2631-1 Annex C's verbal comfort scale.
//!
//! Concept: one seat has several weighted r.m.s. values (x, y, z, roll, pitch, yaw); the
//! vibration total value `a_v` (m/s^2) combines them with the standard's multiplying factors,
//! and the scale names the likely reaction to it. Rotational factors are in m/rad, so that a
//! `We`-weighted angular acceleration (rad/s^2) times its factor is in m/s^2.
//!
//! Contracts: [`comfort_band`] and [`comfort_reaction`] refuse a negative, NaN or infinite
//! `a_v` (naming `a_v`); [`vibration_total_value`] does not validate (NaN in, NaN out).

use crate::error::{check_non_negative, Result};
use crate::simd::LaneCompSum;

/// ISO 2631-1 (Table 1 / 8.2.3) multiplying factor for roll (rotation about x) at the seat
/// surface, applied to the `We`-weighted angular acceleration (rad/s^2), giving m/s^2. Unit m/rad.
pub const K_ROLL: f64 = 0.63;
/// Multiplying factor for pitch (rotation about y) at the seat surface, m/rad; see [`K_ROLL`].
pub const K_PITCH: f64 = 0.4;
/// Multiplying factor for yaw (rotation about z) at the seat surface, m/rad; see [`K_ROLL`].
pub const K_YAW: f64 = 0.2;

/// Vibration total value `a_v = sqrt(sum k_i^2 a_wi^2)` of `(k, a_w)` pairs, e.g. the seat's
/// `(1, a_wx), (1, a_wy), (1, a_wz)` (comfort) plus `(K_ROLL, a_w_roll)`, `(K_PITCH, a_w_pitch)`.
///
/// No validation: NaN inputs give NaN; an empty slice gives 0.
pub fn vibration_total_value(components: &[(f64, f64)]) -> f64 {
    let mut s = LaneCompSum::<f64>::zero();
    for &(k, a) in components {
        s.add((k * a) * (k * a));
    }
    s.total().sqrt()
}

/// The edges between the verbal bands of [`comfort_reaction`] (m/s^2).
pub const COMFORT_BAND_EDGES: [f64; 5] = [0.315, 0.63, 1.0, 1.6, 2.5];

/// Likely reaction to a vibration total value `a_v` (m/s^2) on ISO 2631-1 Annex C's scale.
///
/// The Annex's ranges overlap (`< 0.315`, `0.315-0.63`, `0.5-1`, `0.8-1.6`, `1.25-2.5`,
/// `> 2`). The rule used here makes them disjoint by taking each range's stated *upper* limit
/// as the edge to the next one: the edges are [`COMFORT_BAND_EDGES`] = 0.315, 0.63, 1.0, 1.6,
/// 2.5, each band closed below and open above:
///
/// | `a_v` (m/s^2)       | reaction                  |
/// |---------------------|---------------------------|
/// | `[0, 0.315)`        | not uncomfortable         |
/// | `[0.315, 0.63)`     | a little uncomfortable    |
/// | `[0.63, 1.0)`       | fairly uncomfortable      |
/// | `[1.0, 1.6)`        | uncomfortable             |
/// | `[1.6, 2.5)`        | very uncomfortable        |
/// | `[2.5, inf)`        | extremely uncomfortable   |
///
/// Why: these edges are the Annex's own numbers (one R10 preferred-number series, a factor of
/// about 1.6-2 per step), so no invented midpoints appear; in an overlap the value gets the
/// milder label whose range still contains it, which is the reading of the Annex that "a
/// little uncomfortable" reaches up to 0.63, etc.
///
/// Errors: negative, NaN or infinite `a_v` ([`Error::InvalidParameter`](crate::Error::InvalidParameter) naming `a_v`).
pub fn comfort_reaction(a_v: f64) -> Result<&'static str> {
    Ok(COMFORT_LABELS[comfort_band(a_v)?])
}

/// Annex C labels, mildest first; [`comfort_band`] indexes them.
pub const COMFORT_LABELS: [&str; 6] = [
    "not uncomfortable",
    "a little uncomfortable",
    "fairly uncomfortable",
    "uncomfortable",
    "very uncomfortable",
    "extremely uncomfortable",
];

/// Index into [`COMFORT_LABELS`] of a vibration total value `a_v` (m/s^2): the number of band
/// edges at or below it. Errors as [`comfort_reaction`].
pub fn comfort_band(a_v: f64) -> Result<usize> {
    check_non_negative("a_v", a_v)?;
    Ok(COMFORT_BAND_EDGES.iter().filter(|&&e| a_v >= e).count())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::invalid_name;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    // Reference: the band rule documented on comfort_reaction (edges 0.315, 0.63, 1.0, 1.6,
    // 2.5, closed below), probed just below, at and just above each edge.
    #[test]
    fn comfort_band_edges() {
        let labels = [
            "not uncomfortable",
            "a little uncomfortable",
            "fairly uncomfortable",
            "uncomfortable",
            "very uncomfortable",
            "extremely uncomfortable",
        ];
        assert_eq!(comfort_reaction(0.0).unwrap(), labels[0]);
        assert_eq!(comfort_reaction(1e6).unwrap(), labels[5]);
        for (i, &e) in COMFORT_BAND_EDGES.iter().enumerate() {
            let below = e * (1.0 - f64::EPSILON);
            let above = e * (1.0 + f64::EPSILON);
            assert!(below < e && above > e);
            assert_eq!(comfort_reaction(below).unwrap(), labels[i], "below {e}");
            assert_eq!(comfort_reaction(e).unwrap(), labels[i + 1], "at {e}");
            assert_eq!(comfort_reaction(above).unwrap(), labels[i + 1], "above {e}");
        }
        // In the Annex's overlaps the milder label wins.
        assert_eq!(comfort_reaction(0.55).unwrap(), labels[1]);
        assert_eq!(comfort_reaction(0.9).unwrap(), labels[2]);
        assert_eq!(comfort_reaction(2.2).unwrap(), labels[4]);
    }

    // Reference: Pythagoras (3-4-5) and the ISO factors taken as plain numbers.
    #[test]
    fn total_value() {
        assert!(rel(vibration_total_value(&[(1.0, 3.0), (1.0, 4.0)]), 5.0) < 1e-15);
        assert!(rel(vibration_total_value(&[(K_ROLL, 1.0)]), 0.63) < 1e-15);
        let v = vibration_total_value(&[(1.0, 0.3), (K_PITCH, 0.5), (K_ROLL, 0.2)]);
        let expected = (0.09f64 + 0.04 + 0.0158760).sqrt();
        assert!(rel(v, expected) < 1e-6);
        assert_eq!(vibration_total_value(&[]), 0.0);
    }

    #[test]
    fn bad_values_are_errors() {
        for a in [-0.1, f64::NAN, f64::INFINITY] {
            assert_eq!(invalid_name(&comfort_reaction(a).unwrap_err()), "a_v");
        }
    }
}
