//! Real actuators and sensors (the paper's future work), all optional and off by default:
//! force saturation, a first-order force lag with an optional rate limit, a semi-active damper
//! in place of the force actuator, and seeded band-limited noise on the measured body states.
//!
//! # Semi-active dampers
//! A continuously variable damper (a CDC valve, MR fluid) at each corner, [`SemiActive`]: it
//! can only resist the motion, `f_i = -c_i v_i` with `c_min <= c_i <= c_max` and `v_i` the
//! extension rate of `d_i = zb_i - zu_i` (MODEL.md), so its force lies in the band between
//! `-c_min v_i` and `-c_max v_i`. Every controller's force demand `u_i` is met by the achievable
//! force nearest to it (the "clipped" law):
//!
//! ```text
//! f_i = clamp(u_i, min(-c_min v_i, -c_max v_i), max(-c_min v_i, -c_max v_i))
//! ```
//!
//! With a `response_time` tau > 0 the coefficient is a state that follows its command through
//! a first-order lag, `dc_i/dt = (c*_i - c_i) / tau`, the command `c*_i = clamp(-u_i / v_i,
//! c_min, c_max)` the coefficient whose force is nearest the demand (`c_min` at `v_i = 0`,
//! where every coefficient gives the same zero force: MODEL.md), and `f_i = -c_i v_i`.
//! A run starts with every coefficient at `c_min` (the valve's rest setting), which the lag
//! forgets within a few `tau` (10-20 ms for real valves).

use crate::error::{check_non_negative, check_positive, Error, Result};
use crate::road::MIN_STEPS_PER_PERIOD;
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};

/// A semi-active damper at each corner (module docs): coefficients in N s/m, `response_time`
/// in s (0: the coefficient follows its command instantly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SemiActive {
    pub c_min: f64,
    pub c_max: f64,
    pub response_time: f64,
}

impl SemiActive {
    /// Errors name `c_min`, `c_max` or `response_time`.
    pub fn new(c_min: f64, c_max: f64, response_time: f64) -> Result<Self> {
        check_non_negative("c_min", c_min)?;
        check_positive("c_max", c_max)?;
        if c_max < c_min {
            return Err(Error::invalid(
                "c_max",
                c_max,
                format!("c_max >= c_min = {c_min}"),
            ));
        }
        check_non_negative("response_time", response_time)?;
        Ok(SemiActive {
            c_min,
            c_max,
            response_time,
        })
    }

    /// Whether the coefficient lags its command (it is then a state of the run).
    pub fn has_lag(&self) -> bool {
        self.response_time > 0.0
    }
}

/// Actuator limits, the same at the four corners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Largest |force| each actuator delivers, N (`f64::INFINITY`: none).
    pub saturation: f64,
    /// -3 dB bandwidth of the first-order force lag, Hz (`None`: the force follows the command
    /// instantly).
    pub bandwidth: Option<f64>,
    /// Largest |dF/dt|, N/s (`f64::INFINITY`: none); acts on the lagged force, so it needs a
    /// bandwidth.
    pub rate_limit: f64,
    /// A semi-active damper in place of the force actuator (`None`: the force actuator above).
    /// The other fields are then unlimited and lag-free ([`Actuator::semi_active`]).
    pub semi_active: Option<SemiActive>,
}

impl Default for Actuator {
    fn default() -> Self {
        Actuator::IDEAL
    }
}

impl Actuator {
    /// The paper's actuator: any force, instantly.
    pub const IDEAL: Actuator = Actuator {
        saturation: f64::INFINITY,
        bandwidth: None,
        rate_limit: f64::INFINITY,
        semi_active: None,
    };

    /// Semi-active dampers at the four corners in place of force actuators.
    pub fn semi_active(device: SemiActive) -> Self {
        Actuator {
            semi_active: Some(device),
            ..Actuator::IDEAL
        }
    }

    /// The force actuator that the linear part of the loop has: saturation, rate limit and
    /// a semi-active damper's range all inactive (the demand is met), the lag kept.
    pub fn unlimited(&self) -> Self {
        Actuator {
            saturation: f64::INFINITY,
            rate_limit: f64::INFINITY,
            semi_active: None,
            ..*self
        }
    }

    /// Whether the force is not simply the (lagged) demand somewhere: saturation, a rate limit
    /// or a semi-active damper.
    pub fn is_limited(&self) -> bool {
        self.saturation.is_finite() || self.rate_limit.is_finite() || self.semi_active.is_some()
    }

    pub fn new(
        saturation: Option<f64>,
        bandwidth: Option<f64>,
        rate_limit: Option<f64>,
    ) -> Result<Self> {
        if let Some(s) = saturation {
            check_positive("saturation", s)?;
        }
        if let Some(b) = bandwidth {
            check_positive("bandwidth", b)?;
        }
        if let Some(r) = rate_limit {
            check_positive("rate_limit", r)?;
            if bandwidth.is_none() {
                return Err(Error::invalid(
                    "rate_limit",
                    r,
                    "a bandwidth as well: the rate limit acts on the lagged force",
                ));
            }
        }
        Ok(Actuator {
            saturation: saturation.unwrap_or(f64::INFINITY),
            bandwidth,
            rate_limit: rate_limit.unwrap_or(f64::INFINITY),
            semi_active: None,
        })
    }

    /// Lag pole, rad/s (0 without a lag).
    pub fn omega(&self) -> f64 {
        self.bandwidth
            .map_or(0.0, |b| 2.0 * std::f64::consts::PI * b)
    }

    pub fn has_lag(&self) -> bool {
        self.bandwidth.is_some()
    }
}

/// Band-limited measurement noise on the body states the controller reads: heave (m), heave
/// rate (m/s), pitch, roll (rad), their rates (rad/s); wheel states are measured without noise.
///
/// Each channel j is an independent, stationary Gaussian process n_j(t) with RMS `std[j]` and
/// the one-sided PSD of white noise through a second-order Butterworth low-pass of cut-off
/// `bandwidth` = f_b (Hz):
///
/// ```text
/// G_j(f) = G0_j / (1 + (f / f_b)^4),   G0_j = 2 sqrt(2) std_j^2 / (pi f_b)   (unit^2 / Hz)
/// ```
///
/// i.e. flat (white) up to f_b, falling at 40 dB/decade beyond, its variance `std_j^2` spread
/// over the equivalent noise bandwidth `pi f_b / (2 sqrt 2)` = 1.11 f_b. Its autocorrelation is
/// `std_j^2 exp(-w|tau|/sqrt2) (cos(w tau/sqrt2) + sin(w|tau|/sqrt2))`, w = 2 pi f_b.
/// Nothing depends on the step: the process is sampled exactly at every step (the exact
/// discretisation, [`NoiseProcess`]) and its value at t + dt/2, which RK4's middle stages
/// read, is the mean of the two samples, so results converge as dt shrinks. That needs the
/// step to resolve the band: `dt <= 1 / (MIN_STEPS_PER_PERIOD f_b)` ([`SensorNoise::check_step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// RMS of each channel, in state order: heave, heave rate, pitch, pitch rate, roll, roll rate.
    pub std: [f64; 6],
    /// Butterworth cut-off f_b of every channel, Hz.
    pub bandwidth: f64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        SensorNoise {
            std: [0.0; 6],
            bandwidth: SensorNoise::DEFAULT_BANDWIDTH,
        }
    }
}

impl SensorNoise {
    pub const NAMES: [&'static str; 6] = [
        "heave",
        "heave_rate",
        "pitch",
        "pitch_rate",
        "roll",
        "roll_rate",
    ];

    /// Default cut-off, Hz: above the wheel hop (~9.4 Hz) and every body mode, so the noise is
    /// white over the model's band, and resolved by steps up to 2.5 ms.
    pub const DEFAULT_BANDWIDTH: f64 = 50.0;

    pub fn new(std: [f64; 6], bandwidth: f64) -> Result<Self> {
        for (n, v) in Self::NAMES.iter().zip(std) {
            check_non_negative(n, v)?;
        }
        check_positive("bandwidth", bandwidth)?;
        Ok(SensorNoise { std, bandwidth })
    }

    pub fn is_active(&self) -> bool {
        self.std.iter().any(|&s| s > 0.0)
    }

    /// One-sided PSD of channel `j` at `f` Hz (unit^2/Hz).
    pub fn psd(&self, j: usize, f: f64) -> f64 {
        let g0 = 2.0 * SQRT_2 * self.std[j] * self.std[j] / (PI * self.bandwidth);
        g0 / (1.0 + (f / self.bandwidth).powi(4))
    }

    /// Refuses a step that does not resolve the noise band (active noise only), naming `dt`.
    pub fn check_step(&self, dt: f64) -> Result<()> {
        let max_dt = 1.0 / (MIN_STEPS_PER_PERIOD * self.bandwidth);
        if !self.is_active() || dt <= max_dt * (1.0 + 1e-9) {
            return Ok(());
        }
        Err(Error::invalid(
            "dt",
            dt,
            format!(
                "dt <= 1 / ({MIN_STEPS_PER_PERIOD} bandwidth) = {max_dt:.4e} s with sensor noise \
                 of bandwidth {} Hz: the step must resolve the noise band for results to \
                 converge; lower dt or the sensor-noise bandwidth (<= {:.4} Hz at this dt)",
                self.bandwidth,
                1.0 / (MIN_STEPS_PER_PERIOD * dt)
            ),
        ))
    }
}

/// The exact one-step discretisation of one noise channel, scaled to unit variance.
///
/// In the time `theta = w t` (w = 2 pi f_b) the Butterworth process is `z = (u, du/dtheta)`
/// with `dz/dtheta = M z + (0, sqrt(2 sqrt 2)) xi`, `M = [[0, 1], [-1, -sqrt 2]]`, xi unit
/// white noise; its stationary covariance is the identity, so `u` has unit variance. Over a
/// step (`tau = w dt`), `z' = Phi z + L e` with `Phi = exp(M tau)`, `L L^T = Q =
/// I - Phi Phi^T` and e two standard normals: exact in distribution for any dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseProcess {
    pub phi: [[f64; 2]; 2],
    /// Lower-triangular Cholesky factor of the step's innovation covariance.
    pub chol: [[f64; 2]; 2],
}

impl NoiseProcess {
    pub fn new(bandwidth: f64, dt: f64) -> Self {
        let tau = 2.0 * PI * bandwidth * dt;
        // M = -a I + N with a = 1/sqrt 2 and N^2 = -a^2 I, so exp(M t) = exp(-a t) (cos(a t) I
        // + sin(a t)/a N), N = [[a, 1], [-1, -a]].
        let a = FRAC_1_SQRT_2;
        let (sn, cs) = (a * tau).sin_cos();
        let e = (-a * tau).exp();
        let phi = [[e * (cs + sn), e * sn / a], [-e * sn / a, e * (cs - sn)]];
        // Q = 2 sqrt2 int_0^tau g g^T with g(t) = exp(M t) (0, 1) = (p(t), p'(t)),
        // p = exp(-a t) sin(a t) / a. Q01 is exact (sqrt 2 p(tau)^2); the diagonal, which is
        // O(tau^3) and would cancel in I - Phi Phi^T at small tau, is integrated by composite
        // five-point Gauss-Legendre, exact to rounding on panels of at most 0.25.
        let p = |t: f64| (-a * t).exp() * (a * t).sin() / a;
        let dp = |t: f64| (-a * t).exp() * ((a * t).cos() - (a * t).sin());
        let q00 = 2.0 * SQRT_2 * gauss_legendre(|t| p(t) * p(t), tau);
        let q11 = 2.0 * SQRT_2 * gauss_legendre(|t| dp(t) * dp(t), tau);
        let q01 = SQRT_2 * p(tau) * p(tau);
        let l00 = q00.sqrt();
        let l10 = if l00 > 0.0 { q01 / l00 } else { 0.0 };
        let l11 = (q11 - l10 * l10).max(0.0).sqrt();
        NoiseProcess {
            phi,
            chol: [[l00, 0.0], [l10, l11]],
        }
    }

    /// One step of the unit process from `z` with the standard normals `e`.
    #[inline(always)]
    pub fn advance(&self, z: [f64; 2], e: (f64, f64)) -> [f64; 2] {
        let (p, l) = (&self.phi, &self.chol);
        [
            p[0][0] * z[0] + p[0][1] * z[1] + l[0][0] * e.0,
            p[1][0] * z[0] + p[1][1] * z[1] + l[1][0] * e.0 + l[1][1] * e.1,
        ]
    }
}

/// `int_0^b f`, composite five-point Gauss-Legendre on panels of at most 0.25.
fn gauss_legendre(f: impl Fn(f64) -> f64, b: f64) -> f64 {
    // Nodes and weights of the five-point rule on [-1, 1], in closed form.
    let r = 2.0 * (10.0f64 / 7.0).sqrt();
    let s70 = 13.0 * 70.0f64.sqrt();
    let nodes = [
        0.0,
        (5.0 - r).sqrt() / 3.0,
        -(5.0 - r).sqrt() / 3.0,
        (5.0 + r).sqrt() / 3.0,
        -(5.0 + r).sqrt() / 3.0,
    ];
    let weights = [
        128.0 / 225.0,
        (322.0 + s70) / 900.0,
        (322.0 + s70) / 900.0,
        (322.0 - s70) / 900.0,
        (322.0 - s70) / 900.0,
    ];
    let panels = (b / 0.25).ceil().max(1.0) as usize;
    let h = b / panels as f64;
    let mut sum = 0.0;
    for k in 0..panels {
        let mid = (k as f64 + 0.5) * h;
        for (x, w) in nodes.iter().zip(weights) {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quadrature's innovation against the closed form: the stationary covariance is kept,
    /// Phi Phi^T + L L^T = I (Phi from the matrix exponential's closed form); at a tiny step
    /// Q00 against its leading Taylor term.
    #[test]
    fn noise_step_is_stationary_and_matches_closed_form() {
        for &(fb, dt) in &[(50.0, 1e-3), (50.0, 2.5e-3), (10.0, 1e-3), (1.0, 1e-3)] {
            let np = NoiseProcess::new(fb, dt);
            let (p, l) = (np.phi, np.chol);
            let pp = |i: usize, j: usize| p[i][0] * p[j][0] + p[i][1] * p[j][1];
            let ll = |i: usize, j: usize| l[i][0] * l[j][0] + l[i][1] * l[j][1];
            for (i, j) in [(0, 0), (0, 1), (1, 1)] {
                let want = if i == j { 1.0 } else { 0.0 };
                let got = pp(i, j) + ll(i, j);
                assert!(
                    (got - want).abs() < 1e-13,
                    "fb {fb} dt {dt} ({i},{j}): {got}"
                );
            }
        }
        // a tiny step keeps a positive definite innovation (no cancellation)
        let np = NoiseProcess::new(1.0, 1e-9);
        assert!(np.chol[0][0] > 0.0 && np.chol[1][1] > 0.0, "{np:?}");
        let tau = 2.0 * PI * 1e-9;
        let q00 = np.chol[0][0].powi(2);
        // leading term of Q00 = 2 sqrt2 int_0^tau t^2 = 2 sqrt2 tau^3 / 3
        assert!((q00 / (2.0 * SQRT_2 * tau.powi(3) / 3.0) - 1.0).abs() < 1e-6);
    }
}

/// The actuator and sensors of a run or batch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hardware {
    pub actuator: Actuator,
    pub noise: SensorNoise,
    /// Master seed of the sensor noise (a batch draws road i's noise from stream i of it).
    pub noise_seed: u64,
}
