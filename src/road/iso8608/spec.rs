//! The ISO 8608 specification of a road: the classes' `Gd(n0)`, the power-law displacement PSD
//! over a band, and its integrals.
//!
//! Units: spatial frequency `n` in cycle/m, `Gd` in m^3 (m^2 per cycle/m, one-sided), variance
//! in m^2. Contracts: every constructor validates (errors name `class_gd_n0`, `waviness`,
//! `n_min`, `n_max`, `track_width`); the fields are public, so whatever consumes a spec calls
//! [`Iso8608::validate`] again.

use super::coherency::Coherence;
use crate::error::{check_positive, check_range, Error, Result};

/// Reference spatial frequency of ISO 8608, cycle/m.
pub const N0: f64 = 0.1;
/// Lower end of the ISO band, cycle/m.
pub const DEFAULT_N_MIN: f64 = 0.011;
/// Upper end of the ISO band, cycle/m.
pub const DEFAULT_N_MAX: f64 = 2.83;
/// ISO default waviness.
pub const DEFAULT_WAVINESS: f64 = 2.0;

/// ISO 8608 road class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RoadClass {
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
}

impl RoadClass {
    /// All classes, smoothest first.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Parses "A".."H", case-insensitive, surrounding blanks ignored.
    pub fn from_name(name: &str) -> Result<RoadClass> {
        let t = name.trim();
        let mut chars = t.chars();
        if let (Some(c), None) = (chars.next(), chars.next()) {
            let idx = match c.to_ascii_uppercase() {
                'A' => Some(0),
                'B' => Some(1),
                'C' => Some(2),
                'D' => Some(3),
                'E' => Some(4),
                'F' => Some(5),
                'G' => Some(6),
                'H' => Some(7),
                _ => None,
            };
            if let Some(i) = idx {
                return Ok(RoadClass::ALL[i]);
            }
        }
        Err(Error::invalid(
            "road_class",
            format!("{name:?}"),
            "one of A, B, C, D, E, F, G, H (case-insensitive)",
        ))
    }

    /// Upper-case letter of the class.
    pub fn name(self) -> &'static str {
        ["A", "B", "C", "D", "E", "F", "G", "H"][self.index()]
    }

    fn index(self) -> usize {
        self as usize
    }

    /// Geometric-mean displacement PSD `Gd(n0)` of the class, m^3 (n-domain, one-sided):
    /// `16e-6 * 4^i` for class index i (A = 0 .. H = 7). Class bounds are half and twice this.
    pub fn gd_n0(self) -> f64 {
        16e-6 * 4f64.powi(self.index() as i32)
    }
}

/// An ISO 8608 two-track road specification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso8608 {
    /// `Gd(n0)`, m^3 (see [`RoadClass::gd_n0`]).
    pub class_gd_n0: f64,
    /// Waviness `w`, in [1, 4].
    pub waviness: f64,
    /// Lower end of the band, cycle/m.
    pub n_min: f64,
    /// Upper end of the band, cycle/m.
    pub n_max: f64,
    /// Left/right relation.
    pub coherence: Coherence,
}

impl Iso8608 {
    /// Specification for a class, with explicit waviness and band.
    pub fn new(
        class: RoadClass,
        waviness: f64,
        n_min: f64,
        n_max: f64,
        coherence: Coherence,
    ) -> Result<Self> {
        Self::with_gd_n0(class.gd_n0(), waviness, n_min, n_max, coherence)
    }

    /// Specification with the ISO defaults: w = 2, band [0.011, 2.83] cycle/m.
    pub fn iso(class: RoadClass, coherence: Coherence) -> Result<Self> {
        Self::new(
            class,
            DEFAULT_WAVINESS,
            DEFAULT_N_MIN,
            DEFAULT_N_MAX,
            coherence,
        )
    }

    /// Specification with an arbitrary `Gd(n0)` (m^3, > 0).
    pub fn with_gd_n0(
        gd_n0: f64,
        waviness: f64,
        n_min: f64,
        n_max: f64,
        coherence: Coherence,
    ) -> Result<Self> {
        let spec = Iso8608 {
            class_gd_n0: gd_n0,
            waviness,
            n_min,
            n_max,
            coherence,
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Checks every field (the fields are public, so generation checks again).
    pub fn validate(&self) -> Result<()> {
        check_positive("class_gd_n0", self.class_gd_n0)?;
        check_range("waviness", self.waviness, 1.0, 4.0)?;
        check_positive("n_min", self.n_min)?;
        if !(self.n_max.is_finite() && self.n_max > self.n_min) {
            return Err(Error::invalid(
                "n_max",
                self.n_max,
                format!("a finite number > n_min = {}", self.n_min),
            ));
        }
        if let Coherence::Isotropic { track_width } = self.coherence {
            check_positive("track_width", track_width)?;
        }
        Ok(())
    }

    /// One-sided displacement PSD `Gd(n)`, m^3 per cycle/m; 0 outside `[n_min, n_max]`.
    pub fn psd(&self, n: f64) -> f64 {
        if n >= self.n_min && n <= self.n_max {
            self.class_gd_n0 * (n / N0).powf(-self.waviness)
        } else {
            0.0
        }
    }

    /// `sqrt(Gd(n) dn)`, m: the scale of a spectral line of width `dn` (cycle/m) at `n`. At
    /// the ISO waviness 2 it is `sqrt(Gd(n0) dn) n0 / n`, which needs no `powf`: one per line
    /// was a sixth of the cost of drawing a road's lines.
    #[inline]
    pub fn line_amplitude(&self, n: f64, dn: f64) -> f64 {
        if !(n >= self.n_min && n <= self.n_max) {
            0.0
        } else if self.waviness == 2.0 {
            (self.class_gd_n0 * dn).sqrt() * (N0 / n)
        } else {
            (self.psd(n) * dn).sqrt()
        }
    }

    /// `integral_a^b Gd(n) dn` clipped to the band (0 if empty), m^2.
    pub fn band_integral(&self, a: f64, b: f64) -> f64 {
        let lo = a.max(self.n_min);
        let hi = b.min(self.n_max);
        if hi.is_nan() || lo.is_nan() || hi <= lo {
            return 0.0;
        }
        let w = self.waviness;
        let c = self.class_gd_n0 * N0.powf(w);
        if (w - 1.0).abs() < 1e-12 {
            c * (hi / lo).ln()
        } else {
            c * (hi.powf(1.0 - w) - lo.powf(1.0 - w)) / (1.0 - w)
        }
    }

    /// Variance of a track, m^2: the integral of `Gd` over the band.
    pub fn variance(&self) -> f64 {
        self.band_integral(self.n_min, self.n_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_table_and_names() {
        // Compared with the ISO 8608 geometric-mean table, 1e-6 m^3.
        let table = [
            16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0,
        ];
        for (c, t) in RoadClass::ALL.iter().zip(table) {
            assert!((c.gd_n0() - t * 1e-6).abs() < 1e-18);
            assert_eq!(RoadClass::from_name(c.name()).unwrap(), *c);
            assert_eq!(RoadClass::from_name(&c.name().to_lowercase()).unwrap(), *c);
        }
        match RoadClass::from_name("X") {
            Err(Error::InvalidParameter { name, allowed, .. }) => {
                assert_eq!(name, "road_class");
                assert!(allowed.contains('A') && allowed.contains('H'));
            }
            other => panic!("expected road_class error, got {other:?}"),
        }
        assert!(RoadClass::from_name("").is_err());
        assert!(RoadClass::from_name("AB").is_err());
    }

    #[test]
    fn psd_values_and_band() {
        let s = Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap();
        assert_eq!(s.psd(0.1), 256e-6);
        assert!((s.psd(1.0) - 256e-6 * 0.01).abs() < 1e-15);
        assert_eq!(s.psd(0.005), 0.0);
        assert_eq!(s.psd(3.0), 0.0);
        // Analytic variance for w = 2: Gd(n0) n0^2 (1/n_min - 1/n_max).
        let v = 256e-6 * 0.01 * (1.0 / 0.011 - 1.0 / 2.83);
        assert!((s.variance() / v - 1.0).abs() < 1e-12);
        // w = 1 branch: Gd(n0) n0 ln(n_max/n_min).
        let s1 = Iso8608::new(RoadClass::C, 1.0, 0.011, 2.83, Coherence::Independent).unwrap();
        assert!((s1.variance() / (256e-6 * 0.1 * (2.83f64 / 0.011).ln()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn line_amplitude_is_the_root_of_the_psd_times_the_width() {
        // compares with: the ISO table's Gd(n0) (n / n0)^-w written out, at w = 2 (the path
        // without powf) and at w = 2.5 and 1.5, inside, at the edges of and outside the band
        let dn = 1e-3;
        for w in [2.0, 2.5, 1.5] {
            let s = Iso8608::new(RoadClass::C, w, 0.011, 2.83, Coherence::Independent).unwrap();
            for n in [0.011, 0.0137, 0.1, 0.5 + 1e-9, 1.7, 2.83] {
                let exact = (256e-6 * (n / 0.1f64).powf(-w) * dn).sqrt();
                let got = s.line_amplitude(n, dn);
                assert!(
                    (got / exact - 1.0).abs() < 4e-16,
                    "w {w} n {n}: {got} vs {exact}"
                );
            }
            for n in [0.0109, 2.831, 0.0, f64::NAN] {
                assert_eq!(s.line_amplitude(n, dn), 0.0);
            }
        }
    }

    #[test]
    fn bad_specs_are_errors() {
        let name = |r: Result<Iso8608>| match r {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("expected an error, got {other:?}"),
        };
        let ind = Coherence::Independent;
        assert_eq!(
            name(Iso8608::new(RoadClass::A, f64::NAN, 0.011, 2.83, ind)),
            "waviness"
        );
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 0.5, 0.011, 2.83, ind)),
            "waviness"
        );
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 4.5, 0.011, 2.83, ind)),
            "waviness"
        );
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 2.0, 0.0, 2.83, ind)),
            "n_min"
        );
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 2.0, 1.0, 1.0, ind)),
            "n_max"
        );
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 2.0, 2.0, 1.0, ind)),
            "n_max"
        );
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 2.0, 0.011, f64::INFINITY, ind)),
            "n_max"
        );
        let bad_b = Coherence::Isotropic { track_width: -1.0 };
        assert_eq!(
            name(Iso8608::new(RoadClass::A, 2.0, 0.011, 2.83, bad_b)),
            "track_width"
        );
    }
}
