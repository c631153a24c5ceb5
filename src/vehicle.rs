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

use crate::error::{check_non_negative, check_positive, Error, Result};

/// Number of plant states: heave, pitch, roll and four wheels, each with its rate.
pub const N_PLANT: usize = 14;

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

/// Full-car parameters (SI units). Defaults are the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Sprung (body) mass, kg.
    pub ms: f64,
    /// Unsprung mass per corner, kg.
    pub mu: f64,
    /// Front suspension spring stiffness per corner, N/m.
    pub ksf: f64,
    /// Rear suspension spring stiffness per corner, N/m.
    pub ksr: f64,
    /// Tyre vertical stiffness, N/m.
    pub kt: f64,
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
    /// Optional tyre damping, N s/m (0 in the paper).
    pub ct: f64,
    /// Tyre model: linear (the paper) or unilateral (the wheel may leave the road).
    pub tyre: TyreModel,
    /// Suspension travel allowed each way from static, m (`None`: unlimited, the paper). Past
    /// it, at `|d_i| > travel_limit` with `d_i = zb_i - zu_i`, a bump stop pushes back.
    pub travel_limit: Option<f64>,
    /// Bump-stop stiffness, N/m: the stop's force is `-k_bs (d_i -+ travel_limit)` past the
    /// limit and exactly zero within it. Unused without a travel limit.
    pub bump_stop_stiffness: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            ms: 1500.0,
            mu: 59.0,
            ksf: 16000.0,
            ksr: 17000.0,
            kt: 190000.0,
            ixx: 460.0,
            iyy: 2160.0,
            a: 1.4,
            b: 1.7,
            track: 1.59,
            csf: 0.0,
            csr: 0.0,
            ct: 0.0,
            tyre: TyreModel::Linear,
            travel_limit: None,
            bump_stop_stiffness: DEFAULT_BUMP_STOP_STIFFNESS,
        }
    }
}

impl Vehicle {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("ms", self.ms),
            ("mu", self.mu),
            ("ksf", self.ksf),
            ("ksr", self.ksr),
            ("kt", self.kt),
            ("ixx", self.ixx),
            ("iyy", self.iyy),
            ("a", self.a),
            ("b", self.b),
            ("track", self.track),
        ] {
            check_positive(name, v)?;
        }
        for (name, v) in [("csf", self.csf), ("csr", self.csr), ("ct", self.ct)] {
            check_non_negative(name, v)?;
        }
        if let Some(limit) = self.travel_limit {
            check_positive("travel_limit", limit)?;
        }
        check_positive("bump_stop_stiffness", self.bump_stop_stiffness)?;
        Ok(())
    }

    /// The same car with a linear tyre and unlimited travel: the model that holds while every
    /// wheel is on the road and every suspension within its limits, which linear analysis
    /// (`crate::linear`) describes.
    pub fn linearised(&self) -> Vehicle {
        Vehicle {
            tyre: TyreModel::Linear,
            travel_limit: None,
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

    /// Passive damper rate per corner.
    pub fn damper(&self) -> [f64; 4] {
        [self.csf, self.csf, self.csr, self.csr]
    }

    /// Static wheel load per corner (N) from the moment balance about the CG; used to normalise
    /// dynamic tyre loads. Unsprung weight is included.
    pub fn static_wheel_load(&self, g: f64) -> [f64; 4] {
        let l = self.wheelbase();
        let front = 0.5 * self.ms * g * self.b / l + self.mu * g;
        let rear = 0.5 * self.ms * g * self.a / l + self.mu * g;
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
