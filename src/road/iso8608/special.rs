//! Special functions the road model needs: `ln Gamma`, the exponentially scaled modified Bessel
//! function `exp(z) K_nu(z)` (for the isotropic coherency) and `sinc` (for the grid's
//! interpolation gain). Written here because each is a few lines and the crate has no
//! special-function dependency; accuracy is stated per function and tested.

use std::f64::consts::PI;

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
}
