//! A user's own controller: continuous-time linear output feedback
//!
//! ```text
//! dxc = A xc + B y        (xc: the controller's states, order n <= MAX_ORDER)
//! u   = C xc + D y        (four corner forces fl fr rl rr, N, or three modal demands:
//!                          heave force N, pitch and roll moments N m, allocated by eq. 29)
//! ```
//! `y` is the list of [`Measurement`]s the user names. The states start at zero (or at the
//! loop's stationary state, see [`crate::stationary`]) and are integrated by the same RK4 step
//! as the plant, inside the same lane kernel ([`crate::march::dynamics`]).
//!
//! The measurements are signals of the plant and its inputs at the same instant, in SI units:
//! body heave (m), pitch and roll (rad) and their rates, which carry the sensor noise as for
//! every controller; suspension travel `zb_i - zu_i` (m, positive extending) and its rate;
//! wheel displacement (m) and velocity; tyre deflection `zr_i - zu_i` (m, positive
//! compressed); the demand r (m, rad) and its rate; the road height (m) and vertical velocity
//! (m/s) under the two front wheels, which the rear wheels meet `L/v` later (the wheelbase
//! preview); and the body accelerations (m/s^2, rad/s^2). An acceleration depends on the
//! force the law is computing, so it is accepted only where `D` has a zero column for it (no
//! algebraic loop): it then drives the controller states only.

use crate::error::{Error, Result};

/// Highest controller order the kernel integrates.
pub const MAX_ORDER: usize = 24;

const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];
const MODES: [&str; 3] = ["heave", "pitch", "roll"];
const SIDES: [&str; 2] = ["left", "right"];

/// One signal the controller sees (corner index fl fr rl rr, mode index heave pitch roll,
/// side index left right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Measurement {
    Body(usize),
    BodyRate(usize),
    BodyAccel(usize),
    Travel(usize),
    TravelRate(usize),
    Wheel(usize),
    WheelRate(usize),
    TyreDeflection(usize),
    Demand(usize),
    DemandRate(usize),
    RoadFront(usize),
    RoadFrontRate(usize),
}

impl Measurement {
    /// Every measurement, in the documented order.
    pub fn all() -> Vec<Measurement> {
        use Measurement::*;
        let mut v = Vec::new();
        v.extend((0..3).map(Body));
        v.extend((0..3).map(BodyRate));
        v.extend((0..3).map(BodyAccel));
        v.extend((0..4).map(Travel));
        v.extend((0..4).map(TravelRate));
        v.extend((0..4).map(Wheel));
        v.extend((0..4).map(WheelRate));
        v.extend((0..4).map(TyreDeflection));
        v.extend((0..3).map(Demand));
        v.extend((0..3).map(DemandRate));
        v.extend((0..2).map(RoadFront));
        v.extend((0..2).map(RoadFrontRate));
        v
    }

    /// The measurement's name (`heave_rate`, `travel_fl`, `road_front_left`, ...).
    pub fn name(&self) -> String {
        use Measurement::*;
        match *self {
            Body(j) => MODES[j].to_string(),
            BodyRate(j) => format!("{}_rate", MODES[j]),
            BodyAccel(j) => format!("{}_accel", MODES[j]),
            Travel(i) => format!("travel_{}", CORNERS[i]),
            TravelRate(i) => format!("travel_rate_{}", CORNERS[i]),
            // The same names as the wheel states (vehicle::STATE_NAMES).
            Wheel(i) => format!("wheel_{}", CORNERS[i]),
            WheelRate(i) => format!("wheel_{}_rate", CORNERS[i]),
            TyreDeflection(i) => format!("tyre_deflection_{}", CORNERS[i]),
            Demand(j) => format!("r_{}", MODES[j]),
            DemandRate(j) => format!("r_{}_rate", MODES[j]),
            RoadFront(s) => format!("road_front_{}", SIDES[s]),
            RoadFrontRate(s) => format!("road_front_{}_rate", SIDES[s]),
        }
    }

    /// The measurement's SI unit.
    pub fn unit(&self) -> &'static str {
        use Measurement::*;
        match *self {
            Body(0) | Demand(0) => "m",
            Body(_) | Demand(_) => "rad",
            BodyRate(0) | DemandRate(0) => "m/s",
            BodyRate(_) | DemandRate(_) => "rad/s",
            BodyAccel(0) => "m/s^2",
            BodyAccel(_) => "rad/s^2",
            Travel(_) | Wheel(_) | TyreDeflection(_) | RoadFront(_) => "m",
            TravelRate(_) | WheelRate(_) | RoadFrontRate(_) => "m/s",
        }
    }

    /// The measurement called `name`, or an error listing the names.
    pub fn from_name(name: &str) -> Result<Measurement> {
        Measurement::all()
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let names: Vec<String> = Measurement::all().iter().map(|m| m.name()).collect();
                Error::invalid("measurements", name, format!("one of {}", names.join(", ")))
            })
    }

    /// Whether the signal depends on the forces of the same instant.
    pub fn is_acceleration(&self) -> bool {
        matches!(self, Measurement::BodyAccel(_))
    }
}

/// What the law's output `u` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LtiOutputs {
    /// Four corner forces fl fr rl rr, N, added to the actuator command.
    Forces,
    /// Heave force (N), pitch and roll moments (N m), allocated to the corners by eq. 29.
    Modes,
}

impl LtiOutputs {
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "forces" => Ok(LtiOutputs::Forces),
            "modes" => Ok(LtiOutputs::Modes),
            other => Err(Error::invalid("outputs", other, "\"forces\" or \"modes\"")),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            LtiOutputs::Forces => "forces",
            LtiOutputs::Modes => "modes",
        }
    }

    /// Length of `u`.
    pub fn len(&self) -> usize {
        match self {
            LtiOutputs::Forces => 4,
            LtiOutputs::Modes => 3,
        }
    }

    pub fn is_empty(&self) -> bool {
        false
    }
}

/// A row-major matrix as the user gave it, for shape checks.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
}

impl Matrix {
    pub fn new(rows: usize, cols: usize, data: Vec<f64>) -> Self {
        Matrix { rows, cols, data }
    }
}

/// A validated linear output-feedback law (see the module docs). Matrices row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Lti {
    /// Order n (number of controller states), 0 for a static gain.
    pub order: usize,
    pub measurements: Vec<Measurement>,
    pub outputs: LtiOutputs,
    /// n x n.
    pub a: Vec<f64>,
    /// n x ny.
    pub b: Vec<f64>,
    /// nu x n.
    pub c: Vec<f64>,
    /// nu x ny.
    pub d: Vec<f64>,
}

fn check_shape(name: &str, m: &Matrix, rows: usize, cols: usize, why: &str) -> Result<()> {
    if m.rows != rows || m.cols != cols || m.data.len() != rows * cols {
        return Err(Error::Shape {
            name: name.into(),
            detail: format!(
                "must have shape ({rows}, {cols}) ({why}), got ({}, {})",
                m.rows, m.cols
            ),
        });
    }
    if let Some(k) = m.data.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            format!("{name}[{}, {}]", k / cols.max(1), k % cols.max(1)),
            m.data[k],
            format!("finite entries of {name}"),
        ));
    }
    Ok(())
}

impl Lti {
    /// Validates the law: shapes against the order (A's rows), the measurement list and the
    /// outputs; finite entries; known, distinct measurements; no algebraic loop through an
    /// acceleration. Errors name the argument (`A`, `B`, `C`, `D`, `measurements`,
    /// `outputs`). Closed-loop stability is checked with the car, before every run.
    pub fn new(
        a: Matrix,
        b: Matrix,
        c: Matrix,
        d: Matrix,
        measurements: &[String],
        outputs: &str,
    ) -> Result<Self> {
        let outputs = LtiOutputs::from_name(outputs)?;
        let mut meas = Vec::with_capacity(measurements.len());
        for name in measurements {
            let m = Measurement::from_name(name)?;
            if meas.contains(&m) {
                return Err(Error::invalid(
                    "measurements",
                    name,
                    "each measurement named once",
                ));
            }
            meas.push(m);
        }
        let n = a.rows;
        if n > MAX_ORDER {
            return Err(Error::invalid(
                "A",
                format!("a {n} x {} matrix", a.cols),
                format!("a controller of order (rows of A) at most {MAX_ORDER}"),
            ));
        }
        let (ny, nu) = (meas.len(), outputs.len());
        check_shape("A", &a, n, n, "order x order")?;
        check_shape("B", &b, n, ny, "order x measurements")?;
        let what = format!("{nu} {} x order", outputs.name());
        check_shape("C", &c, nu, n, &what)?;
        let what = format!("{nu} {} x measurements", outputs.name());
        check_shape("D", &d, nu, ny, &what)?;
        for (k, m) in meas.iter().enumerate() {
            if m.is_acceleration() && (0..nu).any(|i| d.data[i * ny + k] != 0.0) {
                return Err(Error::invalid(
                    format!("D[:, {k}]"),
                    m.name(),
                    "a zero column for an acceleration: u may not feed through the \
                     acceleration it causes (an algebraic loop); use it in B only",
                ));
            }
        }
        Ok(Lti {
            order: n,
            measurements: meas,
            outputs,
            a: a.data,
            b: b.data,
            c: c.data,
            d: d.data,
        })
    }

    pub fn n_measurements(&self) -> usize {
        self.measurements.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn names_round_trip_and_are_distinct() {
        // Against the vocabulary written out in the module docs / issue: every name parses
        // back to its own measurement and none repeats.
        let all = Measurement::all();
        let mut seen = std::collections::HashSet::new();
        for m in &all {
            assert_eq!(Measurement::from_name(&m.name()).unwrap(), *m);
            assert!(seen.insert(m.name()));
        }
        assert_eq!(all.len(), 39);
        for n in [
            "travel_rate_rr",
            "tyre_deflection_fl",
            "road_front_left",
            "r_pitch",
        ] {
            assert!(Measurement::from_name(n).is_ok(), "{n}");
        }
    }

    #[test]
    fn refuses_bad_matrices_naming_them() {
        let m = |r, c| Matrix::new(r, c, vec![0.0; r * c]);
        let ok = Lti::new(
            m(1, 1),
            m(1, 2),
            m(4, 1),
            m(4, 2),
            &names(&["heave", "pitch"]),
            "forces",
        );
        assert!(ok.is_ok());
        let name_of = |e: Error| match e {
            Error::Shape { name, .. } | Error::InvalidParameter { name, .. } => name,
            other => panic!("{other:?}"),
        };
        let meas = names(&["heave", "pitch"]);
        let e = Lti::new(m(1, 2), m(1, 2), m(4, 1), m(4, 2), &meas, "forces").unwrap_err();
        assert_eq!(name_of(e), "A");
        let e = Lti::new(m(1, 1), m(1, 3), m(4, 1), m(4, 2), &meas, "forces").unwrap_err();
        assert_eq!(name_of(e), "B");
        let e = Lti::new(m(1, 1), m(1, 2), m(4, 1), m(4, 2), &meas, "modes").unwrap_err();
        assert_eq!(name_of(e), "C");
        let e = Lti::new(m(1, 1), m(1, 2), m(3, 1), m(4, 2), &meas, "modes").unwrap_err();
        assert_eq!(name_of(e), "D");
        let mut nan = m(1, 2);
        nan.data[1] = f64::NAN;
        let e = Lti::new(m(1, 1), nan, m(4, 1), m(4, 2), &meas, "forces").unwrap_err();
        assert_eq!(name_of(e), "B[0, 1]");
        let e = Lti::new(
            m(1, 1),
            m(1, 2),
            m(4, 1),
            m(4, 2),
            &names(&["heave", "yaw"]),
            "forces",
        )
        .unwrap_err();
        assert_eq!(name_of(e), "measurements");
        let e = Lti::new(m(1, 1), m(1, 2), m(4, 1), m(4, 2), &meas, "torques").unwrap_err();
        assert_eq!(name_of(e), "outputs");
        let e = Lti::new(m(25, 25), m(25, 2), m(4, 25), m(4, 2), &meas, "forces").unwrap_err();
        assert_eq!(name_of(e), "A");
        let mut d = m(4, 2);
        d.data[1] = 1.0;
        let acc = names(&["heave", "heave_accel"]);
        let e = Lti::new(m(1, 1), m(1, 2), m(4, 1), d, &acc, "forces").unwrap_err();
        assert_eq!(name_of(e), "D[:, 1]");
    }
}
