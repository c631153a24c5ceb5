//! Special functions the road model needs: `ln Gamma`, the exponentially scaled modified Bessel
//! function `exp(z) K_nu(z)` (for the isotropic coherency), `sinc` (for the grid's
//! interpolation gain) and [`Phases`], `exp(i a x)` along evenly spaced `x` (a comb's lines, a
//! grid's points). Written here because each is a few lines and the crate has no
//! special-function dependency; accuracy is stated per function and tested.

use std::f64::consts::PI;

use num_complex::Complex64;

/// `exp(i theta)`, from one `sin_cos`.
#[inline]
pub(crate) fn exp_i(theta: f64) -> Complex64 {
    let (s, c) = theta.sin_cos();
    Complex64::new(c, s)
}

/// Points between two exact evaluations of [`Phases`].
pub(crate) const EXACT_EVERY: i64 = 64;

/// `exp(i a x_j)` for evenly spaced `x_j` (`x_{j+1} - x_j` the spacing), `j` taken in turn:
/// each phase is the last one turned by `exp(i a spacing)`, and evaluated exactly wherever
/// `j` is a multiple of [`EXACT_EVERY`], so the recurrence's rounding (~1e-16 a turn) never
/// accumulates past ~1e-14, and a phase depends only on its `j`, never on where the walk
/// began (it must begin at such a multiple). One complex product instead of a `sin_cos` per
/// point.
pub(crate) struct Phases {
    a: f64,
    turn: Complex64,
    at: Complex64,
}

impl Phases {
    pub(crate) fn new(a: f64, spacing: f64) -> Self {
        Phases {
            a,
            turn: exp_i(a * spacing),
            at: Complex64::new(1.0, 0.0),
        }
    }

    /// The phase at point `j`, abscissa `x`; called for successive `j`.
    #[inline]
    pub(crate) fn next(&mut self, j: i64, x: f64) -> Complex64 {
        self.at = if j.rem_euclid(EXACT_EVERY) == 0 {
            exp_i(self.a * x)
        } else {
            self.at * self.turn
        };
        self.at
    }
}

/// `exp(z) K_nu(z)` for z > 0 from `K_nu(z) = integral_0^inf exp(-z cosh t) cosh(nu t) dt`,
/// by the trapezoidal rule (step 0.05), which converges geometrically fast for this smooth,
/// doubly exponentially decaying integrand.
pub(crate) fn scaled_bessel_k(nu: f64, z: f64) -> f64 {
    const H: f64 = 0.05;
    let mut sum = 0.5; // f(0) / 2, f(t) = exp(-z (cosh t - 1)) cosh(nu t)
    let mut j = 1u32;
    loop {
        let t = H * f64::from(j);
        let e = z * (t.cosh() - 1.0);
        if e > nu * t + 50.0 {
            break;
        }
        sum += (-e).exp() * (nu * t).cosh();
        j += 1;
    }
    sum * H
}

/// ln Gamma(x) for x >= 0.5 (Lanczos approximation, g = 7, nine terms, ~1e-15 relative).
pub(crate) fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut a = C[0];
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// `sin(pi x) / (pi x)`, 1 at 0.
pub fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0
    } else {
        let px = PI * x;
        px.sin() / px
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_known_values() {
        // Gamma: Gamma(1/2) = sqrt(pi), Gamma(5) = 24.
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
    }

    #[test]
    fn scaled_bessel_k_matches_tables() {
        // exp(z) K_nu(z) against tabulated values (Abramowitz & Stegun Table 9.8 /
        // DLMF): K0(1) = 0.42102443824070834, K1(1) = 0.6019072301972346,
        // K0(0.1) = 2.4270690247020166, K1(2) = 0.13986588181652243; and the closed form
        // K_{1/2}(z) = sqrt(pi / (2 z)) exp(-z). Tolerance 1e-12 relative.
        for (nu, z, k) in [
            (0.0, 1.0, 0.421_024_438_240_708_34),
            (1.0, 1.0, 0.601_907_230_197_234_6),
            (0.0, 0.1, 2.427_069_024_702_017),
            (1.0, 2.0, 0.139_865_881_816_522_43),
        ] {
            let got = scaled_bessel_k(nu, z);
            let want = k * f64::exp(z);
            assert!(
                (got / want - 1.0).abs() < 1e-12,
                "K_{nu}({z}): {got} vs {want}"
            );
        }
        for z in [0.05, 0.7, 3.0, 25.0] {
            let want = (PI / (2.0 * z)).sqrt();
            assert!(
                (scaled_bessel_k(0.5, z) / want - 1.0).abs() < 1e-12,
                "z={z}"
            );
        }
        // sinc: 1 at 0, zeros at the integers, 2/pi at 1/2.
        assert_eq!(sinc(0.0), 1.0);
        assert!(sinc(1.0).abs() < 1e-15 && sinc(-3.0).abs() < 1e-15);
        assert!((sinc(0.5) - 2.0 / PI).abs() < 1e-15);
    }
}
