//! The frequency weightings of ISO 2631-1 Annex A, as parameterised in ISO 8041, as exact analog
//! transfer functions `H(s)` (one second-order section per factor).
//!
//! Concept: a [`Weighting`] says how much a sinusoidal acceleration at frequency `f` (Hz) counts
//! for comfort, health or motion sickness; `|H(j 2 pi f)|` (dimensionless) is that factor. The
//! analog sections are exact, so the digital filter of [`super::filter`] is designed from, and
//! judged against, them.
//!
//! Contracts: [`Weighting::from_name`] accepts the four names case-insensitively and names
//! `weighting` in its error; [`Weighting::analog_response`] and [`Weighting::magnitude`] are
//! defined for every finite `f >= 0` Hz.
//!
//! Complex arithmetic is `num_complex::Complex64`. Its `*`, `/`, `norm_sqr` and `norm` are the
//! same IEEE operations in the same order as the private complex type they replaced
//! (`re = a.re b.re - a.im b.im`, `im = a.re b.im + a.im b.re`; a quotient divides both products
//! by `c.re^2 + c.im^2`; `norm` is `re.hypot(im)`, read in num-complex 0.4.6), so the responses
//! and the filter designs built on them are bit-identical to before (checked by the canonical
//! batch's fingerprint).

use num_complex::Complex64;
use std::f64::consts::PI;
use std::fmt;

use crate::error::{Error, Result};

/// Quality factor of the band-limiting high- and low-pass (Butterworth), `Q1 = Q2 = 1/sqrt 2`.
const Q_BAND: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// The ISO 8041 parameters of one weighting (frequencies in Hz).
#[derive(Debug, Clone, Copy)]
pub(super) struct Params {
    /// High-pass band limit.
    pub(super) f1: f64,
    /// Low-pass band limit.
    pub(super) f2: f64,
    /// Zero of the acceleration-velocity transition (`inf`: no zero, numerator 1).
    f3: f64,
    /// Pole frequency of the transition.
    f4: f64,
    q4: f64,
    /// Upward step (`f5, q5, f6, q6`), `None` where `Hs = 1`.
    step: Option<(f64, f64, f64, f64)>,
}

/// One analog second-order section `(n0 + n1 s + n2 s^2) / (d0 + d1 s + d2 s^2)`.
#[derive(Debug, Clone, Copy)]
pub(super) struct AnalogSection {
    pub(super) num: [f64; 3],
    pub(super) den: [f64; 3],
}

impl AnalogSection {
    pub(super) fn response(&self, w: f64) -> Complex64 {
        let [n0, n1, n2] = self.num;
        let [d0, d1, d2] = self.den;
        Complex64::new(n0 - n2 * w * w, n1 * w) / Complex64::new(d0 - d2 * w * w, d1 * w)
    }

    pub(super) fn magnitude_sq(&self, w: f64) -> f64 {
        self.response(w).norm_sqr()
    }

    /// Undamped natural angular frequency and damping ratio of the denominator.
    pub(super) fn pole_data(&self) -> (f64, f64) {
        let [d0, d1, d2] = self.den;
        let w0 = (d0 / d2).sqrt();
        let zeta = d1 / (2.0 * (d0 * d2).sqrt());
        (w0, zeta)
    }

    /// True for a pure double differentiator numerator `s^2` (the band-limiting high-pass).
    pub(super) fn is_high_pass(&self) -> bool {
        self.num[0] == 0.0 && self.num[1] == 0.0
    }
}

/// A frequency weighting of ISO 2631-1 Annex A.
///
/// `H(s) = Hh(s) Hl(s) Ht(s) Hs(s)` with `w_k = 2 pi f_k`:
///
/// * `Hh = s^2 / (s^2 + w1 s / Q1 + w1^2)` (band-limiting high-pass),
/// * `Hl = w2^2 / (s^2 + w2 s / Q2 + w2^2)` (band-limiting low-pass), `Q1 = Q2 = 1/sqrt 2`,
/// * `Ht = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)` (acceleration-velocity transition; the
///   numerator is 1 where `f3 = inf`),
/// * `Hs = (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) (w5/w6)^2` (upward step;
///   1 where the table has no entry).
///
/// | W  | f1   | f2   | f3   | f4   | Q4   | f5     | Q5   | f6   | Q6   |
/// |----|------|------|------|------|------|--------|------|------|------|
/// | Wk | 0.4  | 100  | 12.5 | 12.5 | 0.63 | 2.37   | 0.91 | 3.35 | 0.91 |
/// | Wd | 0.4  | 100  | 2.0  | 2.0  | 0.63 | -      | -    | -    | -    |
/// | We | 0.4  | 100  | 1.0  | 1.0  | 0.63 | -      | -    | -    | -    |
/// | Wf | 0.08 | 0.63 | inf  | 0.25 | 0.86 | 0.0625 | 0.80 | 0.1  | 0.80 |
///
/// Use: `Wk` vertical (z) seat acceleration for health and comfort, `Wd` horizontal (x, y)
/// seat acceleration, `We` rotational seat acceleration (roll, pitch, yaw, in rad/s^2; scale by
/// [`K_ROLL`](super::K_ROLL), [`K_PITCH`](super::K_PITCH), [`K_YAW`](super::K_YAW) before combining), `Wf` vertical acceleration for motion
/// sickness (then use [`ComfortMetrics::msdv`](super::ComfortMetrics::msdv)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weighting {
    Wk,
    Wd,
    We,
    Wf,
}

impl fmt::Display for Weighting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Weighting {
    /// Every weighting, in table order.
    pub const ALL: [Weighting; 4] = [Weighting::Wk, Weighting::Wd, Weighting::We, Weighting::Wf];

    /// Parse `"Wk"`, `"Wd"`, `"We"` or `"Wf"` (case-insensitive, surrounding blanks ignored).
    ///
    /// Anything else is [`Error::InvalidParameter`] naming `weighting` and listing the names.
    pub fn from_name(name: &str) -> Result<Weighting> {
        let trimmed = name.trim();
        Weighting::ALL
            .into_iter()
            .find(|w| w.name().eq_ignore_ascii_case(trimmed))
            .ok_or_else(|| Error::invalid("weighting", name, "one of Wk, Wd, We, Wf"))
    }

    /// The canonical name, e.g. `"Wk"`.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wk => "Wk",
            Weighting::Wd => "Wd",
            Weighting::We => "We",
            Weighting::Wf => "Wf",
        }
    }

    pub(super) fn params(self) -> Params {
        match self {
            Weighting::Wk => Params {
                f1: 0.4,
                f2: 100.0,
                f3: 12.5,
                f4: 12.5,
                q4: 0.63,
                step: Some((2.37, 0.91, 3.35, 0.91)),
            },
            Weighting::Wd => Params {
                f1: 0.4,
                f2: 100.0,
                f3: 2.0,
                f4: 2.0,
                q4: 0.63,
                step: None,
            },
            Weighting::We => Params {
                f1: 0.4,
                f2: 100.0,
                f3: 1.0,
                f4: 1.0,
                q4: 0.63,
                step: None,
            },
            Weighting::Wf => Params {
                f1: 0.08,
                f2: 0.63,
                f3: f64::INFINITY,
                f4: 0.25,
                q4: 0.86,
                step: Some((0.0625, 0.80, 0.1, 0.80)),
            },
        }
    }

    /// The lowest sample rate [`WeightingFilter`](super::WeightingFilter) accepts: `2.5 f2` (250 Hz for `Wk`, `Wd`,
    /// `We`; 1.575 Hz for `Wf`), so that the band-limiting low-pass lies below Nyquist.
    pub fn min_sample_rate(self) -> f64 {
        2.5 * self.params().f2
    }

    /// The factors of `H(s)` as analog second-order sections.
    pub(super) fn sections(self) -> Vec<AnalogSection> {
        let p = self.params();
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2, w4) = (w(p.f1), w(p.f2), w(p.f4));
        // 1/w3 is exactly 0 for f3 = inf.
        let inv_w3 = 1.0 / w(p.f3);
        let mut out = vec![
            AnalogSection {
                num: [0.0, 0.0, 1.0],
                den: [w1 * w1, w1 / Q_BAND, 1.0],
            },
            AnalogSection {
                num: [w2 * w2, 0.0, 0.0],
                den: [w2 * w2, w2 / Q_BAND, 1.0],
            },
            AnalogSection {
                num: [1.0, inv_w3, 0.0],
                den: [1.0, 1.0 / (p.q4 * w4), 1.0 / (w4 * w4)],
            },
        ];
        if let Some((f5, q5, f6, q6)) = p.step {
            let (w5, w6) = (w(f5), w(f6));
            let g = (w5 / w6).powi(2);
            out.push(AnalogSection {
                num: [g, g / (q5 * w5), g / (w5 * w5)],
                den: [1.0, 1.0 / (q6 * w6), 1.0 / (w6 * w6)],
            });
        }
        out
    }

    /// `H(j 2 pi f)` as `(re, im)`, the exact analog weighting at `f_hz` (Hz).
    pub fn analog_response(self, f_hz: f64) -> (f64, f64) {
        let w = 2.0 * PI * f_hz;
        let h = self
            .sections()
            .iter()
            .fold(Complex64::ONE, |acc, s| acc * s.response(w));
        (h.re, h.im)
    }

    /// `|H(j 2 pi f)|`, the weighting factor at `f_hz` (Hz).
    pub fn magnitude(self, f_hz: f64) -> f64 {
        let (re, im) = self.analog_response(f_hz);
        Complex64::new(re, im).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    // Reference: ISO 2631-1:1997 Table 3 (factors x 1000 at the nominal one-third-octave
    // frequencies), plus the spot values of the brief (Wk 0.418 / 0.482 / 1.054, Wd 1.011).
    // The table has 3-4 significant digits; 0.5 % covers its rounding.
    #[test]
    fn analog_magnitude_matches_iso_table() {
        let wk = [
            (0.5, 418.0),
            (0.63, 459.0),
            (0.8, 477.0),
            (1.0, 482.0),
            (1.25, 484.0),
            (1.6, 494.0),
            (2.0, 531.0),
            (2.5, 631.0),
            (3.15, 804.0),
            (4.0, 967.0),
            (5.0, 1039.0),
            (6.3, 1054.0),
            (8.0, 1036.0),
            (10.0, 988.0),
            (12.5, 902.0),
            (16.0, 768.0),
            (20.0, 636.0),
            (25.0, 513.0),
            (31.5, 405.0),
            (40.0, 314.0),
            (50.0, 246.0),
            (63.0, 186.0),
            (80.0, 132.0),
            (100.0, 88.7),
        ];
        let wd = [
            (0.5, 853.0),
            (1.0, 1011.0),
            (2.0, 890.0),
            (4.0, 512.0),
            (8.0, 253.0),
            (16.0, 125.0),
        ];
        let wf = [
            (0.05, 157.0),
            (0.08, 461.0),
            (0.1, 695.0),
            (0.125, 895.0),
            (0.16, 1006.0),
            (0.2, 992.0),
            (0.25, 854.0),
            (0.315, 619.0),
            (0.4, 384.0),
            (0.5, 224.0),
            (0.63, 116.0),
            (1.0, 23.5),
        ];
        for (w, table) in [
            (Weighting::Wk, &wk[..]),
            (Weighting::Wd, &wd[..]),
            (Weighting::Wf, &wf[..]),
        ] {
            for &(f, v) in table {
                let got = 1000.0 * w.magnitude(f);
                assert!(rel(got, v) < 5e-3, "{w} at {f} Hz: {got} vs table {v}");
            }
        }
        // The re/im pair and the magnitude agree.
        let (re, im) = Weighting::Wk.analog_response(6.3);
        assert!(rel(re.hypot(im), 1.054) < 5e-4);
    }

    #[test]
    fn names_parse_and_bad_names_are_errors() {
        assert_eq!(Weighting::from_name("wK").unwrap(), Weighting::Wk);
        assert_eq!(Weighting::from_name(" WF ").unwrap(), Weighting::Wf);
        for w in Weighting::ALL {
            assert_eq!(Weighting::from_name(w.name()).unwrap(), w);
        }
        match Weighting::from_name("Wb").unwrap_err() {
            Error::InvalidParameter { name, allowed, .. } => {
                assert_eq!(name, "weighting");
                for n in ["Wk", "Wd", "We", "Wf"] {
                    assert!(allowed.contains(n), "{allowed}");
                }
            }
            e => panic!("{e:?}"),
        }
    }
}
