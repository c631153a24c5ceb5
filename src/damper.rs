//! Damper curves: a passive damper's force as a piecewise-linear function of its velocity.
//!
//! A [`Damper`] is a table of points `(v_k, F_k)`, `v` in m/s and `F` in N, joined by straight
//! segments and extrapolated past its ends along its first and last segments; at most
//! [`MAX_SEGMENTS`] segments. `v` is the extension rate of the travel `d_i = zb_i - zu_i`
//! (MODEL.md), positive in rebound; `F(v)` is the damper's resisting force, of the sign of `v`,
//! so in MODEL.md's suspension force it enters as `F_i = -k_i d_i - F(v_i) + ...` where the
//! paper's linear damper has `c_i v_i`.
//!
//! # Contract
//! A table is accepted only when it can never put energy into the car: velocities strictly
//! increasing, forces non-decreasing (so every slope, the extrapolated ones included, is >= 0)
//! and the curve through `(0, 0)`. Then `F(v) v >= 0` for every `v`.
//!
//! # The form the kernel evaluates
//! Every such curve is, exactly, a sum of hinges about zero (no branch, one `max` or `min` per
//! knee, so it vectorises across lanes whose curves differ):
//!
//! ```text
//! F(v) = c_r max(v, 0) + c_c min(v, 0) + sum_{b_j > 0} D_j max(v - b_j, 0)
//!                                      + sum_{b_j < 0} D_j min(v - b_j, 0)
//! ```
//!
//! `c_r` and `c_c` the slopes just above and below `v = 0`, `b_j` the other table points inside
//! the table and `D_j` the change of slope met there going outwards from zero ([`Hinges`]). A
//! linear damper `c` is `c_r = c_c = c` with no knee, and its `F(v)` is `c v` to the bit (one of
//! the two products is an exact `c * 0`).
//!
//! # Linearisation
//! [`Damper::small_signal_rate`] is the slope at `v = 0` (the mean of the two sides where the
//! curve has a kink there, which is also the limit of the Gaussian rate below as the velocity's
//! spread vanishes). [`Damper::gaussian_rate`] is the statistical linearisation
//! `c_eq = E[F'(v)]` for `v ~ N(0, sigma^2)`: for a Gaussian `v` it is also the rate that
//! minimises `E[(F(v) - F_mean - c v)^2]` (Stein's lemma), and [`Damper::gaussian_mean_force`]
//! is the mean `E[F(v)]` that an asymmetric curve adds (it shifts the car's mean position, not
//! its vibration).

use crate::error::{Error, Result};

/// Most segments a table may have.
pub const MAX_SEGMENTS: usize = 16;
/// Most points a table may have.
pub const MAX_POINTS: usize = MAX_SEGMENTS + 1;
/// Most knees (table points other than a kink at zero) on either side of zero.
pub const MAX_KNEES: usize = MAX_SEGMENTS - 1;

/// A piecewise-linear force-velocity table (see the module docs for its contract).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damper {
    n: usize,
    velocity: [f64; MAX_POINTS],
    force: [f64; MAX_POINTS],
}

/// The curve as hinges about zero (module docs): the kernel's form.
#[derive(Debug, Clone, PartialEq)]
pub struct Hinges {
    /// Slope just above zero (rebound), N s/m.
    pub rebound: f64,
    /// Slope just below zero (compression), N s/m.
    pub compression: f64,
    /// Knees above zero: `(b_j, D_j)`, m/s and N s/m.
    pub above: Vec<(f64, f64)>,
    /// Knees below zero: `(b_j, D_j)`.
    pub below: Vec<(f64, f64)>,
}

impl Damper {
    /// The table `(velocity[k], force[k])`; errors name `velocity` or `force` and the offending
    /// point.
    pub fn new(velocity: &[f64], force: &[f64]) -> Result<Self> {
        if velocity.len() != force.len() {
            return Err(Error::invalid(
                "force",
                format!("{} values", force.len()),
                format!("one force per velocity ({} velocities)", velocity.len()),
            ));
        }
        let n = velocity.len();
        if !(2..=MAX_POINTS).contains(&n) {
            return Err(Error::invalid(
                "velocity",
                format!("{n} points"),
                format!("2 to {MAX_POINTS} points (1 to {MAX_SEGMENTS} segments)"),
            ));
        }
        for k in 0..n {
            for (name, v) in [("velocity", velocity[k]), ("force", force[k])] {
                if !v.is_finite() {
                    return Err(Error::invalid(
                        name,
                        format!("{v} at point {k}"),
                        "finite values",
                    ));
                }
            }
        }
        for k in 1..n {
            if velocity[k] <= velocity[k - 1] {
                return Err(Error::invalid(
                    "velocity",
                    format!(
                        "{} at point {k} after {} at point {}",
                        velocity[k],
                        velocity[k - 1],
                        k - 1
                    ),
                    "strictly increasing velocities",
                ));
            }
            if force[k] < force[k - 1] {
                return Err(Error::invalid(
                    "force",
                    format!(
                        "{} N at point {k} ({} m/s) after {} N at point {} ({} m/s)",
                        force[k],
                        velocity[k],
                        force[k - 1],
                        k - 1,
                        velocity[k - 1]
                    ),
                    "forces non-decreasing with velocity: a falling curve would put energy into \
                     the car",
                ));
            }
        }
        let mut d = Damper {
            n,
            velocity: [0.0; MAX_POINTS],
            force: [0.0; MAX_POINTS],
        };
        d.velocity[..n].copy_from_slice(velocity);
        d.force[..n].copy_from_slice(force);
        let f0 = d.force_at(0.0);
        let scale = force.iter().fold(0.0_f64, |m, f| m.max(f.abs()));
        if f0.abs() > 1e-12 * scale {
            return Err(Error::invalid(
                "force",
                format!("{f0} N at 0 m/s"),
                "a curve through (0, 0): a force at rest would act as a spring preload",
            ));
        }
        Ok(d)
    }

    /// A linear damper of rate `c` (N s/m, >= 0).
    pub fn linear(c: f64) -> Result<Self> {
        crate::error::check_non_negative("c", c)?;
        Damper::new(&[0.0, 1.0], &[0.0, c])
    }

    /// [`Damper::linear`] unchecked, for a rate already validated (a car's `csf`, `csr`).
    pub(crate) fn line(c: f64) -> Self {
        let mut d = Damper {
            n: 2,
            velocity: [0.0; MAX_POINTS],
            force: [0.0; MAX_POINTS],
        };
        (d.velocity[1], d.force[1]) = (1.0, c);
        d
    }

    /// The usual asymmetric damper: rate `c_compression` below zero and `c_rebound` above, and
    /// optionally, past `|v| = knee_velocity`, the rates `c_compression_high` and
    /// `c_rebound_high` (a blow-off valve; each defaults to its low-speed rate).
    pub fn bilinear(
        c_compression: f64,
        c_rebound: f64,
        knee_velocity: Option<f64>,
        c_compression_high: Option<f64>,
        c_rebound_high: Option<f64>,
    ) -> Result<Self> {
        use crate::error::{check_non_negative, check_positive};
        check_non_negative("c_compression", c_compression)?;
        check_non_negative("c_rebound", c_rebound)?;
        let Some(vk) = knee_velocity else {
            for (name, v) in [
                ("c_compression_high", c_compression_high),
                ("c_rebound_high", c_rebound_high),
            ] {
                if let Some(v) = v {
                    return Err(Error::invalid(
                        name,
                        v,
                        "a knee_velocity as well: the high-speed rate starts at the knee",
                    ));
                }
            }
            return Damper::new(&[-1.0, 0.0, 1.0], &[-c_compression, 0.0, c_rebound]);
        };
        check_positive("knee_velocity", vk)?;
        let cch = c_compression_high.unwrap_or(c_compression);
        let crh = c_rebound_high.unwrap_or(c_rebound);
        check_non_negative("c_compression_high", cch)?;
        check_non_negative("c_rebound_high", crh)?;
        let (fc, fr) = (c_compression * vk, c_rebound * vk);
        Damper::new(
            &[-2.0 * vk, -vk, 0.0, vk, 2.0 * vk],
            &[-fc - cch * vk, -fc, 0.0, fr, fr + crh * vk],
        )
    }

    /// The table's velocities, m/s.
    pub fn velocity(&self) -> &[f64] {
        &self.velocity[..self.n]
    }

    /// The table's forces, N.
    pub fn force(&self) -> &[f64] {
        &self.force[..self.n]
    }

    /// Slope of segment `k` (between points `k` and `k + 1`), N s/m.
    fn slope(&self, k: usize) -> f64 {
        (self.force[k + 1] - self.force[k]) / (self.velocity[k + 1] - self.velocity[k])
    }

    /// The segment whose line gives `F(v)`: the first for `v` below the table, the last above.
    fn segment(&self, v: f64) -> usize {
        let interior = &self.velocity[1..self.n - 1];
        interior.iter().take_while(|&&b| b <= v).count()
    }

    /// `F(v)`, N, by interpolating the table (the reference the hinge form is tested against).
    pub fn force_at(&self, v: f64) -> f64 {
        let k = self.segment(v);
        self.force[k] + self.slope(k) * (v - self.velocity[k])
    }

    /// Whether the curve is a straight line through zero (one rate in both directions).
    pub fn is_linear(&self) -> bool {
        let h = self.hinges();
        h.rebound == h.compression && h.above.is_empty() && h.below.is_empty()
    }

    /// The curve's hinge form (module docs). Knees where the slope does not change are dropped.
    pub fn hinges(&self) -> Hinges {
        let n = self.n;
        // Segment holding v = 0+ and v = 0-.
        let up = self.segment(0.0);
        let down = (1..n - 1)
            .filter(|&j| self.velocity[j] < 0.0)
            .count()
            .min(n - 2);
        let mut h = Hinges {
            rebound: self.slope(up),
            compression: self.slope(down),
            above: Vec::new(),
            below: Vec::new(),
        };
        for j in 1..n - 1 {
            let b = self.velocity[j];
            if b > 0.0 {
                let ds = self.slope(j) - self.slope(j - 1);
                if ds != 0.0 {
                    h.above.push((b, ds));
                }
            } else if b < 0.0 {
                let ds = self.slope(j - 1) - self.slope(j);
                if ds != 0.0 {
                    h.below.push((b, ds));
                }
            }
        }
        h
    }

    /// The steepest slope anywhere on the curve (its extrapolated ends included), N s/m: the
    /// fastest a run can find the damper, which bounds the step RK4 needs
    /// (`crate::linear::check_step`).
    pub fn max_slope(&self) -> f64 {
        (0..self.n - 1).map(|k| self.slope(k)).fold(0.0, f64::max)
    }

    /// Slope at `v = 0`, N s/m: the mean of the two sides' where the curve has a kink there.
    pub fn small_signal_rate(&self) -> f64 {
        let h = self.hinges();
        if h.rebound == h.compression {
            h.rebound
        } else {
            0.5 * (h.rebound + h.compression)
        }
    }

    /// Each segment's slope and the probability that `v ~ N(0, sigma^2)` falls in it.
    fn gaussian_segments(&self, sigma: f64) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        let cdf = move |v: f64| 0.5 * libm::erfc(-v / (sigma * std::f64::consts::SQRT_2));
        (0..self.n - 1).map(move |k| {
            let lo = if k == 0 { 0.0 } else { cdf(self.velocity[k]) };
            let hi = if k == self.n - 2 {
                1.0
            } else {
                cdf(self.velocity[k + 1])
            };
            (k, self.slope(k), hi - lo)
        })
    }

    /// The Gaussian-equivalent rate `E[F'(v)]`, N s/m, for `v ~ N(0, sigma^2)`; the small-signal
    /// rate at `sigma = 0`.
    pub fn gaussian_rate(&self, sigma: f64) -> f64 {
        if sigma <= 0.0 {
            return self.small_signal_rate();
        }
        self.gaussian_segments(sigma).map(|(_, s, p)| s * p).sum()
    }

    /// The mean force `E[F(v)]`, N, for `v ~ N(0, sigma^2)`: zero for a curve odd about zero,
    /// positive (a net pull down on the body) where rebound is the stiffer side.
    pub fn gaussian_mean_force(&self, sigma: f64) -> f64 {
        if sigma <= 0.0 {
            return 0.0;
        }
        // E[F] = sum over segments of E[(F_k + s_k (v - v_k)) 1{v in segment}], with
        // E[v 1{a < v < b}] = sigma^2 (phi(a) - phi(b)) for the normal density phi.
        let pdf = |v: f64| {
            (-0.5 * (v / sigma).powi(2)).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt())
        };
        self.gaussian_segments(sigma)
            .map(|(k, s, p)| {
                let a = if k == 0 { 0.0 } else { pdf(self.velocity[k]) };
                let b = if k == self.n - 2 {
                    0.0
                } else {
                    pdf(self.velocity[k + 1])
                };
                (self.force[k] - s * self.velocity[k]) * p + s * sigma * sigma * (a - b)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Compared with: the table interpolated point by point ([`Damper::force_at`]).
    #[test]
    fn the_hinge_form_is_the_interpolated_table() {
        let d = Damper::new(
            &[-1.0, -0.3, -0.1, 0.0, 0.05, 0.2, 0.8],
            &[-900.0, -500.0, -150.0, 0.0, 120.0, 600.0, 1100.0],
        )
        .unwrap();
        let h = d.hinges();
        for k in -300..=300 {
            let v = k as f64 * 0.005;
            let mut f = h.rebound * v.max(0.0) + h.compression * v.min(0.0);
            for &(b, ds) in &h.above {
                f += ds * (v - b).max(0.0);
            }
            for &(b, ds) in &h.below {
                f += ds * (v - b).min(0.0);
            }
            let want = d.force_at(v);
            assert!(
                (f - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{v}: {f} vs {want}"
            );
        }
    }

    /// Compared with: a Riemann sum of `F'(v)` and `F(v)` against the normal density.
    #[test]
    fn gaussian_rate_and_mean_are_the_normal_expectations() {
        let d = Damper::bilinear(1000.0, 3000.0, Some(0.1), Some(400.0), Some(1200.0)).unwrap();
        for sigma in [0.02, 0.1, 0.3] {
            let (mut rate, mut mean) = (0.0, 0.0);
            let n = 200_000;
            let span = 12.0 * sigma;
            let dv = 2.0 * span / n as f64;
            for k in 0..n {
                let v = -span + (k as f64 + 0.5) * dv;
                let w = (-0.5 * (v / sigma).powi(2)).exp()
                    / (sigma * (2.0 * std::f64::consts::PI).sqrt())
                    * dv;
                let slope = (d.force_at(v + 1e-9) - d.force_at(v - 1e-9)) / 2e-9;
                rate += slope * w;
                mean += d.force_at(v) * w;
            }
            assert!(
                (d.gaussian_rate(sigma) - rate).abs() < 1e-3 * rate,
                "{sigma}"
            );
            let scale = 3000.0 * sigma;
            assert!(
                (d.gaussian_mean_force(sigma) - mean).abs() < 1e-5 * scale,
                "{sigma}"
            );
        }
        // Small spread: the small-signal rate, the mean of the two sides at the kink.
        assert!((d.gaussian_rate(1e-9) - 2000.0).abs() < 1e-6);
        assert_eq!(d.small_signal_rate(), 2000.0);
    }

    #[test]
    fn tables_that_could_put_energy_in_are_refused_by_point() {
        let falling = Damper::new(&[-1.0, 0.0, 0.5, 1.0], &[-1.0, 0.0, 2.0, 1.5]);
        let msg = falling.unwrap_err().to_string();
        assert!(msg.contains("force") && msg.contains("point 3"), "{msg}");
        let preload = Damper::new(&[0.0, 1.0], &[10.0, 20.0])
            .unwrap_err()
            .to_string();
        assert!(preload.contains("(0, 0)"), "{preload}");
        let unordered = Damper::new(&[0.0, 0.0], &[0.0, 1.0])
            .unwrap_err()
            .to_string();
        assert!(unordered.contains("velocity"), "{unordered}");
        assert!(Damper::new(&[0.0; 18], &[0.0; 18]).is_err());
        assert!(Damper::bilinear(1.0, 2.0, None, Some(1.0), None).is_err());
    }

    #[test]
    fn a_linear_table_is_linear_and_a_kink_at_zero_is_not() {
        assert!(Damper::linear(1500.0).unwrap().is_linear());
        assert!(Damper::bilinear(1500.0, 1500.0, None, None, None)
            .unwrap()
            .is_linear());
        assert!(!Damper::bilinear(1000.0, 3000.0, None, None, None)
            .unwrap()
            .is_linear());
        let h = Damper::bilinear(1000.0, 3000.0, Some(0.2), Some(500.0), None)
            .unwrap()
            .hinges();
        assert_eq!((h.rebound, h.compression), (3000.0, 1000.0));
        assert_eq!(h.below, vec![(-0.2, -500.0)]);
        assert!(h.above.is_empty());
    }
}
