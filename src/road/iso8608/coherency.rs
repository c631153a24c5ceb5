//! How the right track relates to the left: independent, identical, or two parallel tracks of
//! an isotropic surface (the closed form of [`Coherence::Isotropic`]).
//!
//! Units: `n` in cycle/m, track width in m; the coherency `rho(n)` is dimensionless in [0, 1].
//! Contract: [`Iso8608::coherency`] is real and non-negative for every model, 1 at `n = 0` for
//! the isotropic one and falling towards 0.

use std::f64::consts::PI;

use super::spec::Iso8608;
use super::special::{ln_gamma, scaled_bessel_k};

/// How the right track relates to the left one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coherence {
    /// Left and right are independent (coherence 0).
    Independent,
    /// Right equals left (coherence 1).
    Identical,
    /// Two parallel tracks, `track_width` metres apart, of a homogeneous isotropic Gaussian
    /// surface whose longitudinal PSD is the untruncated power law `Gd(n0) (n/n0)^(-w)`.
    ///
    /// Source: the isotropy hypothesis of Dodds & Robson (1973), "The description of road
    /// surface roughness", J. Sound Vib. 31(2), 175-183: an isotropic surface is fully
    /// described by one longitudinal PSD, and the cross-spectrum of two tracks a distance `B`
    /// apart follows from it (the method by which Kamash & Robson (1978), "The application
    /// of isotropy in road surface modelling", J. Sound Vib. 57, 89-100, derive track
    /// coherences). The closed form here is worked out for the power-law PSD: the 2-D
    /// spectrum is proportional to `|k|^-(w+1)`, and integrating it across the track gives
    /// the real cross-spectrum `G_LR(n) = rho(n) Gd(n)` with the coherency
    ///
    /// ```text
    /// rho(n) = 2^(1 - nu) / Gamma(nu) * z^nu * K_nu(z),   nu = w / 2,   z = 2 pi n B,
    /// ```
    ///
    /// `K_nu` the modified Bessel function of the second kind (for the ISO default w = 2:
    /// `rho = z K_1(z)`; w = 1: `rho = exp(-z)`; w = 3: `rho = (1 + z) exp(-z)`). `rho` falls
    /// from 1 at n -> 0 towards 0. The magnitude-squared coherence is
    /// `gamma^2(n) = |G_LR|^2 / (G_LL G_RR) = rho(n)^2`; the generator mixes with gain
    /// `g = rho` (= sqrt of the magnitude-squared coherence), so the pair has this
    /// cross-spectrum, not only this coherence. Inputs: `track_width = B` in m (> 0) and the
    /// spec's waviness. The formula is applied to the band-limited PSD unchanged.
    Isotropic {
        /// Lateral distance between the two wheel tracks, m.
        track_width: f64,
    },
}

impl Iso8608 {
    /// Coherency `rho(n)` in [0, 1]: the cross-spectrum of left and right divided by `Gd(n)`
    /// (real and non-negative for every model here).
    pub fn coherency(&self, n: f64) -> f64 {
        match self.coherence {
            Coherence::Independent => 0.0,
            Coherence::Identical => 1.0,
            Coherence::Isotropic { track_width } => {
                isotropic_coherency(0.5 * self.waviness, 2.0 * PI * n.abs() * track_width)
            }
        }
    }

    /// Magnitude-squared coherence `gamma^2(n) = rho(n)^2` of left and right.
    pub fn coherence_sq(&self, n: f64) -> f64 {
        let r = self.coherency(n);
        r * r
    }
}

/// `2^(1-nu)/Gamma(nu) z^nu K_nu(z)`: 1 at z = 0, decreasing to 0.
pub(crate) fn isotropic_coherency(nu: f64, z: f64) -> f64 {
    if z < 1e-12 {
        return 1.0;
    }
    if z > 700.0 {
        return 0.0;
    }
    let log_pref = (1.0 - nu) * std::f64::consts::LN_2 - ln_gamma(nu) + nu * z.ln() - z;
    (log_pref.exp() * scaled_bessel_k(nu, z)).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::iso8608::spec::RoadClass;

    #[test]
    fn bessel_coherency_closed_forms() {
        // Compared with closed forms: nu = 1/2 -> exp(-z), nu = 3/2 -> (1+z) exp(-z),
        // and z K1(z) at z = 1 (K1(1) = 0.601907230197235, tables); tolerance 1e-10.
        for &z in &[1e-6, 0.01, 0.3, 1.0, 3.0, 10.0, 40.0] {
            assert!(
                (isotropic_coherency(0.5, z) - (-z).exp()).abs() < 1e-10,
                "z={z}"
            );
            assert!(
                (isotropic_coherency(1.5, z) - (1.0 + z) * (-z).exp()).abs() < 1e-10,
                "z={z}"
            );
        }
        assert!((isotropic_coherency(1.0, 1.0) - 0.601_907_230_197_235).abs() < 1e-10);
        let s = Iso8608::iso(RoadClass::A, Coherence::Isotropic { track_width: 1.5 }).unwrap();
        assert!(s.coherence_sq(0.01) > 0.95 && s.coherence_sq(1.0) < 1e-3);
    }
}
