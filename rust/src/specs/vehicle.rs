//! The vehicle spec (the fields of `damperx.Vehicle`, SI units) and its native handle.

use damperx::{
    damper::Damper,
    vehicle::{PerAxle, TyreModel, G},
    Vehicle,
};
use pyo3::prelude::*;

use crate::errors::RaiseEngineError;

/// A per-axle field: one value for both axles, or a (front, rear) pair.
#[derive(FromPyObject)]
enum AxleSpec {
    Both(f64),
    Pair((f64, f64)),
}

impl From<AxleSpec> for PerAxle {
    fn from(a: AxleSpec) -> Self {
        match a {
            AxleSpec::Both(v) => PerAxle::both(v),
            AxleSpec::Pair((front, rear)) => PerAxle { front, rear },
        }
    }
}

/// `damperx.Damper` as `dataclasses.asdict` gives it: the table, m/s and N.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct DamperSpec {
    velocity: Vec<f64>,
    force: Vec<f64>,
}

impl DamperSpec {
    pub fn build(&self) -> PyResult<Damper> {
        Damper::new(&self.velocity, &self.force).py_err()
    }
}

/// `damperx.Vehicle` as `dataclasses.asdict` gives it.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct VehicleSpec {
    ms: f64,
    mu: AxleSpec,
    ksf: f64,
    ksr: f64,
    kt: AxleSpec,
    ixx: f64,
    iyy: f64,
    a: f64,
    b: f64,
    track: f64,
    csf: f64,
    csr: f64,
    ct: AxleSpec,
    tyre: String,
    travel_limit: Option<f64>,
    bump_stop_stiffness: f64,
    arb_front: f64,
    arb_rear: f64,
    tyre_footprint: f64,
    #[pyo3(default)]
    damper_front: Option<DamperSpec>,
    #[pyo3(default)]
    damper_rear: Option<DamperSpec>,
}

impl VehicleSpec {
    fn build(self) -> PyResult<Vehicle> {
        let v = Vehicle {
            ms: self.ms,
            mu: self.mu.into(),
            ksf: self.ksf,
            ksr: self.ksr,
            kt: self.kt.into(),
            ixx: self.ixx,
            iyy: self.iyy,
            a: self.a,
            b: self.b,
            track: self.track,
            csf: self.csf,
            csr: self.csr,
            ct: self.ct.into(),
            tyre: TyreModel::from_name(&self.tyre).py_err()?,
            travel_limit: self.travel_limit,
            bump_stop_stiffness: self.bump_stop_stiffness,
            arb_front: self.arb_front,
            arb_rear: self.arb_rear,
            tyre_footprint: self.tyre_footprint,
            damper_front: self
                .damper_front
                .as_ref()
                .map(DamperSpec::build)
                .transpose()?,
            damper_rear: self
                .damper_rear
                .as_ref()
                .map(DamperSpec::build)
                .transpose()?,
        };
        v.validate().py_err()?;
        Ok(v)
    }
}

/// A validated vehicle: built once per `damperx.Vehicle`, passed to every call that needs it.
#[pyclass(frozen, module = "damperx._native", name = "Vehicle")]
pub struct NativeVehicle(pub Vehicle);

#[pymethods]
impl NativeVehicle {
    #[new]
    fn new(spec: VehicleSpec) -> PyResult<Self> {
        spec.build().map(NativeVehicle)
    }

    /// Static wheel load per corner (fl, fr, rl, rr), N, at the engine's gravity: the load a
    /// tyre carries at rest, which the total tyre force must keep positive.
    fn static_wheel_load(&self) -> [f64; 4] {
        self.0.static_wheel_load(G)
    }
}
