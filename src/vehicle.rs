//! The 7-DOF full car of MODEL.md: parameters, validation and geometry.
//!
//! States are deviations from static equilibrium (gravity drops out). Heave `z` is up positive,
//! pitch `theta` is nose down positive, roll `phi` is left side up positive. Corners are ordered
//! fl, fr, rl, rr.
//!
//! Two physical limits of the linear model (MODEL.md, "Where the linear model stops being
//! true") are options of the car: a unilateral tyre ([`TyreModel::Unilateral`]: the total tyre
//! force, static share of the weight plus dynamic, cannot pull, so the wheel may leave the
//! road) and a suspension travel limit with a bump stop (`travel_limit`,
//! `bump_stop_stiffness`). The default car is the paper's: linear tyre, unlimited travel.
//!
//! Real-suspension hardware that stays linear (MODEL.md, "Real suspension hardware") is part
//! of the car too: anti-roll bars (`arb_front`, `arb_rear`, N m/rad), wheels and tyres that
//! differ front to rear ([`PerAxle`] `mu`, `kt`, `ct`), and a tyre footprint
//! (`tyre_footprint`, m: the wheel sees the road averaged over that contact length, see
//! [`crate::road::footprint`]). All are absent in the paper's car (bars 0, one value for both
//! axles, point contact).
//!
//! # Anti-roll bars
//!
//! A bar of roll stiffness `K` (N m/rad) on an axle whose corners are `l` (left) and `r`
//! (right) adds, in MODEL.md's form of the suspension force on the body,
//!
//! ```text
//! F_l = -k_l d_l - c_l v_l - (K / w^2) (d_l - d_r) + f_l
//! F_r = -k_r d_r - c_r v_r - (K / w^2) (d_r - d_l) + f_r
//! ```
//!
//! with `d_i = zb_i - zu_i` the travel and `w` the track: for pure body roll `phi` with the
//! wheels held, `d_l - d_r = w phi`, the two forces `-+ (K / w) phi` act at `+- w/2` and give
//! the roll moment `-K phi`, so `K` is the bar's roll stiffness. The bar acts between the two
//! wheels of its axle too (the wheel forces are `-F_i`), is linear, and so is part of every
//! linear analysis (`crate::linear`) and of the stationary start.

use crate::damper::Damper;
use crate::error::{check_non_negative, check_positive, Error, Result};

/// Number of plant states: heave, pitch, roll and four wheels, each with its rate.
pub const N_PLANT: usize = 14;

/// Gravity used for static wheel loads, m/s^2.
pub const G: f64 = 9.80665;

/// Indices into the 14-state plant vector, in MODEL.md's order.
pub mod idx {
    pub const HEAVE: usize = 0;
    pub const HEAVE_RATE: usize = 1;
    pub const PITCH: usize = 2;
    pub const PITCH_RATE: usize = 3;
    pub const ROLL: usize = 4;
    pub const ROLL_RATE: usize = 5;
    /// Wheel `i` (fl, fr, rl, rr) vertical displacement is at `WHEEL + 2*i`, its rate one after.
    pub const WHEEL: usize = 6;
}

/// Names of the 14 plant states, for error messages and Python column labels.
pub const STATE_NAMES: [&str; N_PLANT] = [
    "heave",
    "heave_rate",
    "pitch",
    "pitch_rate",
    "roll",
    "roll_rate",
    "wheel_fl",
    "wheel_fl_rate",
    "wheel_fr",
    "wheel_fr_rate",
    "wheel_rl",
    "wheel_rl_rate",
    "wheel_rr",
    "wheel_rr_rate",
];

/// SI unit of each plant state, in [`STATE_NAMES`]' order.
pub const STATE_UNITS: [&str; N_PLANT] = [
    "m", "m/s", "rad", "rad/s", "rad", "rad/s", "m", "m/s", "m", "m/s", "m", "m/s", "m", "m/s",
];

/// How the tyre carries load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TyreModel {
    /// The paper's linear spring: it pulls the wheel down as readily as it pushes it up, so a
    /// run in which the total tyre force turns negative is outside the model's validity.
    #[default]
    Linear,
    /// The total tyre force `W_i + kt (zr_i - zu_i) + ct (dzr_i - dzu_i)` is clipped at 0: the
    /// wheel leaves the road where it would be negative and flies until it lands again.
    Unilateral,
}

impl TyreModel {
    /// Every model's name, as `from_name` reads them.
    pub const NAMES: [&'static str; 2] = ["linear", "unilateral"];

    /// The model called `name`; the error names the parameter `tyre`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "linear" => Ok(TyreModel::Linear),
            "unilateral" => Ok(TyreModel::Unilateral),
            other => Err(Error::invalid(
                "tyre",
                format!("{other:?}"),
                "\"linear\" or \"unilateral\"",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            TyreModel::Linear => "linear",
            TyreModel::Unilateral => "unilateral",
        }
    }
}

/// Default bump-stop stiffness, N/m: ten times the paper's rear spring (17 kN/m). Far stiffer
/// than the spring, so travel past the limit stays small (the whole static corner load of
/// ~4 kN takes 2.4 cm), yet below the tyre (190 kN/m), so the wheel on its stop (~12.7 Hz)
/// stays well inside RK4's stability region at the default 1 ms step.
pub const DEFAULT_BUMP_STOP_STIFFNESS: f64 = 170_000.0;

/// A quantity given per axle: the front corners (fl, fr) take `front`, the rear (rl, rr)
/// `rear`. One value for both axles is [`PerAxle::both`] (or `x.into()`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerAxle {
    pub front: f64,
    pub rear: f64,
}

impl PerAxle {
    /// The same value on both axles.
    pub const fn both(value: f64) -> Self {
        PerAxle {
            front: value,
            rear: value,
        }
    }

    /// The value at each corner, fl fr rl rr.
    pub fn corners(self) -> [f64; 4] {
        [self.front, self.front, self.rear, self.rear]
    }
}

impl From<f64> for PerAxle {
    fn from(value: f64) -> Self {
        PerAxle::both(value)
    }
}

/// Full-car parameters (SI units). Defaults are the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Sprung (body) mass, kg.
    pub ms: f64,
    /// Unsprung mass per corner, kg, per axle.
    pub mu: PerAxle,
    /// Front suspension spring stiffness per corner, N/m.
    pub ksf: f64,
    /// Rear suspension spring stiffness per corner, N/m.
    pub ksr: f64,
    /// Tyre vertical stiffness, N/m, per axle.
    pub kt: PerAxle,
    /// Roll moment of inertia, kg m^2.
    pub ixx: f64,
    /// Pitch moment of inertia, kg m^2.
    pub iyy: f64,
    /// CG to front axle, m.
    pub a: f64,
    /// CG to rear axle, m.
    pub b: f64,
    /// Track width, m.
    pub track: f64,
    /// Optional passive damper, front, N s/m (0 in the paper).
    pub csf: f64,
    /// Optional passive damper, rear, N s/m (0 in the paper).
    pub csr: f64,
    /// Optional tyre damping, N s/m, per axle (0 in the paper).
    pub ct: PerAxle,
    /// Tyre model: linear (the paper) or unilateral (the wheel may leave the road).
    pub tyre: TyreModel,
    /// Suspension travel allowed each way from static, m (`None`: unlimited, the paper). Past
    /// it, at `|d_i| > travel_limit` with `d_i = zb_i - zu_i`, a bump stop pushes back.
    pub travel_limit: Option<f64>,
    /// Bump-stop stiffness, N/m: the stop's force is `-k_bs (d_i -+ travel_limit)` past the
    /// limit and exactly zero within it. Unused without a travel limit.
    pub bump_stop_stiffness: f64,
    /// Roll stiffness of the front anti-roll bar, N m/rad (0: none, the paper; see the module
    /// docs for the force it adds).
    pub arb_front: f64,
    /// Roll stiffness of the rear anti-roll bar, N m/rad (0: none).
    pub arb_rear: f64,
    /// Length of the tyre's contact with the road, m (0: point contact, the paper): each wheel
    /// sees the road averaged over `[x - l/2, x + l/2]` ([`crate::road::footprint`]).
    pub tyre_footprint: f64,
    /// The front dampers' force-velocity curve, in place of `csf` (`None`: the linear `csf`).
    pub damper_front: Option<Damper>,
    /// The rear dampers' curve, in place of `csr`.
    pub damper_rear: Option<Damper>,
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            ms: 1500.0,
            mu: PerAxle::both(59.0),
            ksf: 16000.0,
            ksr: 17000.0,
            kt: PerAxle::both(190000.0),
            ixx: 460.0,
            iyy: 2160.0,
            a: 1.4,
            b: 1.7,
            track: 1.59,
            csf: 0.0,
            csr: 0.0,
            ct: PerAxle::both(0.0),
            tyre: TyreModel::Linear,
            travel_limit: None,
            bump_stop_stiffness: DEFAULT_BUMP_STOP_STIFFNESS,
            arb_front: 0.0,
            arb_rear: 0.0,
            tyre_footprint: 0.0,
            damper_front: None,
            damper_rear: None,
        }
    }
}

impl Vehicle {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("ms", self.ms),
            ("mu", self.mu.front),
            ("mu", self.mu.rear),
            ("ksf", self.ksf),
            ("ksr", self.ksr),
            ("kt", self.kt.front),
            ("kt", self.kt.rear),
            ("ixx", self.ixx),
            ("iyy", self.iyy),
            ("a", self.a),
            ("b", self.b),
            ("track", self.track),
        ] {
            check_positive(name, v)?;
        }
        for (name, v) in [
            ("csf", self.csf),
            ("csr", self.csr),
            ("ct", self.ct.front),
            ("ct", self.ct.rear),
            ("arb_front", self.arb_front),
            ("arb_rear", self.arb_rear),
            ("tyre_footprint", self.tyre_footprint),
        ] {
            check_non_negative(name, v)?;
        }
        if let Some(limit) = self.travel_limit {
            check_positive("travel_limit", limit)?;
        }
        check_positive("bump_stop_stiffness", self.bump_stop_stiffness)?;
        for (curve, name, rate, rate_name) in [
            (&self.damper_front, "damper_front", self.csf, "csf"),
            (&self.damper_rear, "damper_rear", self.csr, "csr"),
        ] {
            if curve.is_some() && rate != 0.0 {
                return Err(Error::invalid(
                    name,
                    format!("a curve with {rate_name} = {rate}"),
                    format!("either {name} or {rate_name} for one axle, not both"),
                ));
            }
        }
        Ok(())
    }

    /// The dampers' curve on each axle (front, rear): the given one, or the linear `csf`/`csr`.
    pub fn damper_curves(&self) -> [Damper; 2] {
        let curve = |c: &Option<Damper>, rate: f64| c.unwrap_or_else(|| Damper::line(rate));
        [
            curve(&self.damper_front, self.csf),
            curve(&self.damper_rear, self.csr),
        ]
    }

    /// Whether some axle's damper curve is not a straight line (the kernel then evaluates the
    /// curves, and linear analysis linearises them).
    pub fn has_damper_curves(&self) -> bool {
        [&self.damper_front, &self.damper_rear]
            .into_iter()
            .flatten()
            .any(|d| !d.is_linear())
    }

    /// The same car with a linear tyre, unlimited travel and each damper curve replaced by its
    /// small-signal rate ([`Damper::small_signal_rate`]): the model that holds while every wheel
    /// is on the road, every suspension within its limits and every damper near rest, which
    /// linear analysis (`crate::linear`) describes.
    pub fn linearised(&self) -> Vehicle {
        let [front, rear] = self.damper_curves();
        Vehicle {
            tyre: TyreModel::Linear,
            travel_limit: None,
            csf: front.small_signal_rate(),
            csr: rear.small_signal_rate(),
            damper_front: None,
            damper_rear: None,
            ..*self
        }
    }

    /// The car with all four bump stops engaged: within the stops' range the suspension is a
    /// linear spring of `k_i + k_bs` (plus a constant force, which moves no eigenvalue), so its
    /// linear loop bounds the fastest mode a run hitting the stops can excite. `None` without a
    /// travel limit.
    pub fn on_bump_stops(&self) -> Option<Vehicle> {
        self.travel_limit.map(|_| Vehicle {
            ksf: self.ksf + self.bump_stop_stiffness,
            ksr: self.ksr + self.bump_stop_stiffness,
            ..self.linearised()
        })
    }

    /// Wheelbase L = a + b, m: the distance by which the rear axle trails the front.
    pub fn wheelbase(&self) -> f64 {
        self.a + self.b
    }

    /// Pitch lever of each corner: the body point above corner i moves by `l_i * theta`.
    pub fn levers(&self) -> [f64; 4] {
        [-self.a, -self.a, self.b, self.b]
    }

    /// Side offset of each corner: the body point above corner i moves by `s_i * phi`.
    pub fn sides(&self) -> [f64; 4] {
        let h = 0.5 * self.track;
        [h, -h, h, -h]
    }

    /// Suspension spring stiffness per corner.
    pub fn spring(&self) -> [f64; 4] {
        [self.ksf, self.ksf, self.ksr, self.ksr]
    }

    /// Passive damper rate per corner: `csf`/`csr`, or a curve's small-signal rate.
    pub fn damper(&self) -> [f64; 4] {
        let rate = |c: &Option<Damper>, r: f64| c.map_or(r, |d| d.small_signal_rate());
        let (f, r) = (
            rate(&self.damper_front, self.csf),
            rate(&self.damper_rear, self.csr),
        );
        [f, f, r, r]
    }

    /// The anti-roll bars' rate on the travel difference of their axle, `K / w^2` (N/m),
    /// front and rear (see the module docs).
    pub fn roll_bar_rate(&self) -> [f64; 2] {
        let w2 = self.track * self.track;
        [self.arb_front / w2, self.arb_rear / w2]
    }

    /// Whether the car has an anti-roll bar on either axle.
    pub fn has_roll_bars(&self) -> bool {
        self.arb_front != 0.0 || self.arb_rear != 0.0
    }

    /// Static wheel load per corner (N) from the moment balance about the CG; used to normalise
    /// dynamic tyre loads. Unsprung weight (each axle's own) is included.
    pub fn static_wheel_load(&self, g: f64) -> [f64; 4] {
        let l = self.wheelbase();
        let front = 0.5 * self.ms * g * self.b / l + self.mu.front * g;
        let rear = 0.5 * self.ms * g * self.a / l + self.mu.rear * g;
        [front, front, rear, rear]
    }

    /// Pseudo-inverse allocation of eq. 29: `f = P u` with `u = (u_z, u_theta, u_phi)` and
    /// `P = M^T (M M^T)^-1` for `M = [[1,1,1,1], l, s]` (minimum-norm corner forces; the warp
    /// pattern, M's null space, gets no force).
    pub fn allocation(&self) -> [[f64; 3]; 4] {
        let l = self.levers();
        let s = self.sides();
        let m = nalgebra::SMatrix::<f64, 3, 4>::from_row_slice(&[
            1.0, 1.0, 1.0, 1.0, l[0], l[1], l[2], l[3], s[0], s[1], s[2], s[3],
        ]);
        let mmt = m * m.transpose();
        // M has full row rank for any positive a, b, track, so M M^T is invertible.
        let inv = mmt
            .try_inverse()
            .expect("M M^T is invertible for positive geometry");
        let p = m.transpose() * inv;
        let mut out = [[0.0; 3]; 4];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = p[(i, j)];
            }
        }
        out
    }
}
