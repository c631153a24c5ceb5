//! Controllers of the paper's section 3, all expressed as one linear per-mode law so a single
//! kernel runs every type (and lanes of an ensemble may mix types).
//!
//! For each body mode j (heave, pitch, roll) with input gain `g_j = (ms, Iyy, Ixx)`:
//! ```text
//! dxm_j   = am_j xm_j + bm_j r_j                          (LMFC reference model, eq. 26)
//! yref_j  = ku_j r_j + km_j xm_j + kpm_j y_j               (outer loop, eq. 27)
//! dyref_j = ku_j dr_j + km_j dxm_j + kpm_j dy_j
//! u_j     = g_j (kp_j (yref_j - y_j) + kd_j (dyref_j - dy_j))   (PD inner loop, eq. 20-22)
//! ```
//! PD is the law with `ku = km = kpm = 0`; Passive has every gain 0. The modal demands `u` reach
//! the corners through the pseudo-inverse allocation of eq. 29.
//!
//! A user's own linear output feedback ([`lti::Lti`]) runs beside this law in the same kernel,
//! with its own states.

pub mod lti;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::vehicle::Vehicle;
pub use lti::{Lti, LtiOutputs, Measurement};

/// Body modes in controller order.
pub const MODES: [&str; 3] = ["heave", "pitch", "roll"];

/// The gains of the unified law for one mode. Units follow the mode: kp in 1/s^2, kd in 1/s,
/// am in 1/s, bm in 1/s, ku, km, kpm dimensionless.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ModeLaw {
    pub kp: f64,
    pub kd: f64,
    pub ku: f64,
    pub km: f64,
    pub kpm: f64,
    pub am: f64,
    pub bm: f64,
}

/// PD regulation of each body mode about zero (eq. 20-22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd {
    pub kp: [f64; 3],
    pub kd: [f64; 3],
}

impl Pd {
    /// The same gains on heave, pitch and roll, as in the paper.
    pub fn new(kp: f64, kd: f64) -> Result<Self> {
        Self::per_mode([kp; 3], [kd; 3])
    }

    pub fn per_mode(kp: [f64; 3], kd: [f64; 3]) -> Result<Self> {
        for j in 0..3 {
            check_non_negative_mode("kp", j, kp[j])?;
            check_non_negative_mode("kd", j, kd[j])?;
        }
        Ok(Pd { kp, kd })
    }
}

/// The parameter keeps its plain name (what the user typed); the mode goes into the message.
fn invalid_mode(name: &str, j: usize, v: f64, allowed: &str) -> Error {
    Error::invalid(name, v, format!("{allowed} (on the {} mode)", MODES[j]))
}

fn check_non_negative_mode(name: &str, j: usize, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid_mode(name, j, v, "a finite number >= 0"))
    }
}

/// LMFC outer loop on top of the PD inner loop, designed by the relations of MODEL.md.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lmfc {
    pub law: [ModeLaw; 3],
}

impl Lmfc {
    /// Designs the same law on every mode from (kp, kd, am, bm, km): the PD loop is taken as
    /// `dy = a1 y + b1 u` with `b1 = kp/kd`, `a1 = -b1`, then `ku = bm/b1`,
    /// `kpm = -km + (am - a1)/b1`; refused unless `am - b1 km < 0`.
    pub fn design(kp: f64, kd: f64, am: f64, bm: f64, km: f64) -> Result<Self> {
        let one = ModeLaw::design(kp, kd, am, bm, km, 0)?;
        let mut law = [one; 3];
        for (j, l) in law.iter_mut().enumerate().skip(1) {
            *l = ModeLaw::design(kp, kd, am, bm, km, j)?;
        }
        Ok(Lmfc { law })
    }

    /// Designs each mode separately (arrays in heave, pitch, roll order).
    pub fn design_per_mode(
        kp: [f64; 3],
        kd: [f64; 3],
        am: [f64; 3],
        bm: [f64; 3],
        km: [f64; 3],
    ) -> Result<Self> {
        let mut law = [ModeLaw::default(); 3];
        for j in 0..3 {
            law[j] = ModeLaw::design(kp[j], kd[j], am[j], bm[j], km[j], j)?;
        }
        Ok(Lmfc { law })
    }
}

impl ModeLaw {
    fn design(kp: f64, kd: f64, am: f64, bm: f64, km: f64, j: usize) -> Result<Self> {
        for (name, v) in [("kp", kp), ("kd", kd)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid_mode(name, j, v, "a finite number > 0"));
            }
        }
        for (name, v) in [("bm", bm), ("km", km)] {
            if !v.is_finite() {
                return Err(invalid_mode(name, j, v, "a finite number"));
            }
        }
        if !(am.is_finite() && am < 0.0) {
            return Err(invalid_mode(
                "am",
                j,
                am,
                "a finite number < 0 (a stable reference model)",
            ));
        }
        let b1 = kp / kd;
        let a1 = -b1;
        let pole = am - b1 * km;
        if pole >= 0.0 {
            return Err(Error::UnstableDesign {
                mode: MODES[j].into(),
                pole,
                km_min: am / b1,
            });
        }
        Ok(ModeLaw {
            kp,
            kd,
            ku: bm / b1,
            km,
            kpm: -km + (am - a1) / b1,
            am,
            bm,
        })
    }
}

/// Full-state feedback on the 14 plant states: `f = -K x` (K is 4 x 14, N per state unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateFeedback {
    pub k: [[f64; 14]; 4],
}

impl StateFeedback {
    pub fn new(k: [[f64; 14]; 4]) -> Result<Self> {
        for (i, row) in k.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(Error::invalid(format!("K[{i}][{j}]"), v, "finite gains"));
                }
            }
        }
        Ok(StateFeedback { k })
    }
}

/// The controllers damperx runs.
// Controllers are built once per run or lane group, never in a hot loop, so carrying the
// 4 x 14 state-feedback gains inline costs nothing that matters; a user's LTI law is shared
// (`Arc`) so the per-run controller lists of a sweep stay cheap to clone.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Controller {
    /// No actuator force.
    #[default]
    Passive,
    Pd(Pd),
    Lmfc(Lmfc),
    /// Skyhook damping: each actuator pushes against the absolute vertical velocity of the
    /// body point above its corner, `f_i = -c_sky dzb_i` (c_sky in N s/m).
    Skyhook {
        c_sky: f64,
    },
    /// Groundhook damping: each actuator pushes against the absolute vertical velocity of its
    /// wheel, so the force on the wheel is `-c_ground dzu_i` and on the body `f_i = c_ground
    /// dzu_i` (c_ground in N s/m): road holding rather than comfort.
    Groundhook {
        c_ground: f64,
    },
    /// The hybrid of the two, `f_i = -alpha c_sky dzb_i + (1 - alpha) c_ground dzu_i`, with
    /// `0 <= alpha <= 1`: alpha = 1 is [`Controller::Skyhook`], 0 [`Controller::Groundhook`].
    Hybrid {
        c_sky: f64,
        c_ground: f64,
        alpha: f64,
    },
    StateFeedback(StateFeedback),
    /// A user's linear output feedback with its own states.
    Lti(Arc<Lti>),
}

impl Controller {
    /// The unified per-mode law this controller is.
    pub fn laws(&self) -> [ModeLaw; 3] {
        match self {
            Controller::Passive => [ModeLaw::default(); 3],
            Controller::Pd(pd) => {
                let mut l = [ModeLaw::default(); 3];
                for (j, m) in l.iter_mut().enumerate() {
                    m.kp = pd.kp[j];
                    m.kd = pd.kd[j];
                }
                l
            }
            Controller::Lmfc(lmfc) => lmfc.law,
            Controller::Skyhook { .. }
            | Controller::Groundhook { .. }
            | Controller::Hybrid { .. }
            | Controller::StateFeedback(_)
            | Controller::Lti(_) => [ModeLaw::default(); 3],
        }
    }

    /// The full-state gain `K` of `f = -K x` for the state-feedback laws (skyhook is one, its
    /// rows built from the vehicle's geometry); `None` for the modal laws.
    pub fn state_gain(&self, v: &Vehicle) -> Option<[[f64; 14]; 4]> {
        match self {
            Controller::Skyhook { c_sky } => Some(hook_gain(v, *c_sky, 0.0)),
            Controller::Groundhook { c_ground } => Some(hook_gain(v, 0.0, *c_ground)),
            Controller::Hybrid {
                c_sky,
                c_ground,
                alpha,
            } => Some(hook_gain(v, alpha * c_sky, (1.0 - alpha) * c_ground)),
            Controller::StateFeedback(sf) => Some(sf.k),
            _ => None,
        }
    }

    /// Checks the parameters of the state-feedback laws.
    pub fn validate(&self) -> Result<()> {
        let rate = |name: &str, c: f64| {
            if c.is_finite() && c >= 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(name, c, "a finite number >= 0"))
            }
        };
        match *self {
            Controller::Skyhook { c_sky } => rate("c_sky", c_sky),
            Controller::Groundhook { c_ground } => rate("c_ground", c_ground),
            Controller::Hybrid {
                c_sky,
                c_ground,
                alpha,
            } => {
                rate("c_sky", c_sky)?;
                rate("c_ground", c_ground)?;
                if (0.0..=1.0).contains(&alpha) {
                    Ok(())
                } else {
                    Err(Error::invalid("alpha", alpha, "0 <= alpha <= 1"))
                }
            }
            _ => Ok(()),
        }
    }

    /// Whether the controller carries reference-model states.
    pub fn has_reference_model(&self) -> bool {
        matches!(self, Controller::Lmfc(_))
    }

    /// The user's linear law, if this is one.
    pub fn lti(&self) -> Option<&Lti> {
        match self {
            Controller::Lti(l) => Some(l),
            _ => None,
        }
    }

    /// Number of controller states the kernel integrates for this law (the LTI order).
    pub fn order(&self) -> usize {
        self.lti().map_or(0, |l| l.order)
    }

    /// This controller written as a linear output-feedback law on `vehicle`, so a user can
    /// extend it (preview, filters) and run the result as an [`Lti`]. The laws are MODEL.md's:
    /// PD and LMFC give modal demands from the six body signals (LMFC with its reference model
    /// as the three states, fed by the demand and its rate); skyhook and state feedback give
    /// corner forces. Equal to the built-in law up to rounding (tested to 1e-12).
    pub fn to_lti(&self, vehicle: &Vehicle) -> Result<Lti> {
        use lti::Matrix;
        let body: Vec<String> = (0..3)
            .flat_map(|j| [Measurement::Body(j), Measurement::BodyRate(j)])
            .map(|m| m.name())
            .collect();
        let empty = |r: usize, c: usize| Matrix::new(r, c, vec![0.0; r * c]);
        let g = [vehicle.ms, vehicle.iyy, vehicle.ixx];
        let forces = |k: &[[f64; 14]; 4]| {
            // f = -K x with the body states as the controller sees them and the wheel states.
            let names: Vec<String> = (0..3)
                .flat_map(|j| [Measurement::Body(j), Measurement::BodyRate(j)])
                .chain((0..4).flat_map(|i| [Measurement::Wheel(i), Measurement::WheelRate(i)]))
                .map(|m| m.name())
                .collect();
            let d: Vec<f64> = k.iter().flat_map(|row| row.iter().map(|v| -v)).collect();
            Lti::new(
                empty(0, 0),
                empty(0, 14),
                empty(4, 0),
                Matrix::new(4, 14, d),
                &names,
                "forces",
            )
        };
        match self {
            Controller::Lti(l) => Ok((**l).clone()),
            Controller::Skyhook { .. }
            | Controller::Groundhook { .. }
            | Controller::Hybrid { .. }
            | Controller::StateFeedback(_) => {
                let k = self.state_gain(vehicle).expect("a state-feedback law");
                forces(&k)
            }
            Controller::Passive | Controller::Pd(_) | Controller::Lmfc(_) => {
                let laws = self.laws();
                let n = if self.has_reference_model() { 3 } else { 0 };
                let mut names = body;
                if n > 0 {
                    names.extend((0..3).map(|j| Measurement::Demand(j).name()));
                    names.extend((0..3).map(|j| Measurement::DemandRate(j).name()));
                }
                let ny = names.len();
                let (mut a, mut b) = (empty(n, n), empty(n, ny));
                let (mut c, mut d) = (empty(3, n), empty(3, ny));
                for (j, l) in laws.iter().enumerate() {
                    // u = g (kp (yref - y) + kd (dyref - dy)) expanded with eq. 26-27.
                    d.data[j * ny + 2 * j] = g[j] * l.kp * (l.kpm - 1.0);
                    d.data[j * ny + 2 * j + 1] = g[j] * l.kd * (l.kpm - 1.0);
                    if n > 0 {
                        a.data[j * n + j] = l.am;
                        b.data[j * ny + 6 + j] = l.bm;
                        c.data[j * n + j] = g[j] * (l.kp * l.km + l.kd * l.km * l.am);
                        d.data[j * ny + 6 + j] = g[j] * (l.kp * l.ku + l.kd * l.km * l.bm);
                        d.data[j * ny + 9 + j] = g[j] * l.kd * l.ku;
                    }
                }
                Lti::new(a, b, c, d, &names, "modes")
            }
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Controller::Passive => "passive",
            Controller::Pd(_) => "pd",
            Controller::Lmfc(_) => "lmfc",
            Controller::Skyhook { .. } => "skyhook",
            Controller::Groundhook { .. } => "groundhook",
            Controller::Hybrid { .. } => "hybrid",
            Controller::StateFeedback(_) => "state_feedback",
            Controller::Lti(_) => "lti",
        }
    }
}

/// `f = -K x` of the sky- and groundhook family: `f_i = -sky dzb_i + ground dzu_i`, with
/// `dzb_i = dz + l_i dtheta + s_i dphi` the body point above corner i.
fn hook_gain(v: &Vehicle, sky: f64, ground: f64) -> [[f64; 14]; 4] {
    let (l, s) = (v.levers(), v.sides());
    let mut k = [[0.0; 14]; 4];
    for i in 0..4 {
        k[i][1] = sky;
        k[i][3] = sky * l[i];
        k[i][5] = sky * s[i];
        k[i][7 + 2 * i] = -ground;
    }
    k
}

/// Demanded heave (m), pitch and roll (rad) as a function of time: piecewise linear through
/// samples, held constant before the first and after the last. Its rate is the segment slope
/// (a step's Dirac rate is dropped: a step is two samples at the same time).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    t: Vec<f64>,
    r: Vec<[f64; 3]>,
}

impl Reference {
    /// `t` non-decreasing (equal neighbours make a step), `r` one (heave, pitch, roll) per time.
    pub fn new(t: Vec<f64>, r: Vec<[f64; 3]>) -> Result<Self> {
        if t.is_empty() {
            return Err(Error::Shape {
                name: "reference".into(),
                detail: "needs at least one sample".into(),
            });
        }
        if t.len() != r.len() {
            return Err(Error::Shape {
                name: "reference".into(),
                detail: format!("{} times but {} values", t.len(), r.len()),
            });
        }
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("reference t[{i}]"),
                t[i],
                "finite times",
            ));
        }
        if let Some(i) = r.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
            return Err(Error::invalid(
                format!("reference value[{i}]"),
                format!("{:?}", r[i]),
                "finite values",
            ));
        }
        if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::invalid(
                format!("reference t[{}]", i + 1),
                t[i + 1],
                "non-decreasing times",
            ));
        }
        Ok(Reference { t, r })
    }

    /// A step from 0 to `value` at `time`.
    pub fn step(time: f64, value: [f64; 3]) -> Result<Self> {
        Self::new(vec![time, time], vec![[0.0; 3], value])
    }

    /// Demand and its rate at time `t` (the value from `t` on: right-continuous at a step).
    pub fn eval(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        self.eval_side(t, false)
    }

    /// The limit from the left at `t`: what an integration step that ends at `t` must see, so
    /// a step at `t` starts acting only in the steps after `t`.
    pub fn eval_before(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        self.eval_side(t, true)
    }

    fn eval_side(&self, t: f64, left: bool) -> ([f64; 3], [f64; 3]) {
        let n = self.t.len();
        // Index of the first sample after t (at or after t for the left limit).
        let k = if left {
            self.t.partition_point(|&ti| ti < t)
        } else {
            self.t.partition_point(|&ti| ti <= t)
        };
        if k == 0 {
            return (self.r[0], [0.0; 3]);
        }
        if k == n {
            return (self.r[n - 1], [0.0; 3]);
        }
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        let w = (t - t0) / (t1 - t0);
        let mut r = [0.0; 3];
        let mut dr = [0.0; 3];
        for j in 0..3 {
            let (a, b) = (self.r[k - 1][j], self.r[k][j]);
            r[j] = a + w * (b - a);
            dr[j] = (b - a) / (t1 - t0);
        }
        (r, dr)
    }
}
