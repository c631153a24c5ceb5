//! The batch spec: the cars and controllers as native handles (one, or one per road), the
//! road (a fixed road's handle or an ISO 8608 spec), and the run settings, SI units.

use damperx::{
    ensemble::{Batch, BatchRoad, Quantity},
    march::metrics::MetricGroups,
    stationary::Start,
};
use pyo3::prelude::*;

use super::controller::NativeController;
use super::hardware::HardwareSpec;
use super::road::{Iso8608Spec, NativeRoad};
use super::vehicle::NativeVehicle;
use crate::errors::RaiseEngineError;

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct BatchSpec<'py> {
    vehicles: Vec<Bound<'py, NativeVehicle>>,
    controllers: Vec<Bound<'py, NativeController>>,
    /// m/s
    speeds: Vec<f64>,
    road: Bound<'py, PyAny>,
    seed: u64,
    n_roads: usize,
    first_road: u64,
    /// s
    duration: f64,
    /// s
    dt: f64,
    /// s; `None`: the engine's default for the batch (`Batch::default_warmup`)
    warmup: Option<f64>,
    start: String,
    /// m ahead of, m left of the CG
    seat: (f64, f64),
    record: Vec<String>,
    decimate: usize,
    lanes: usize,
    #[pyo3(default)]
    hardware: Option<HardwareSpec>,
    /// The metric columns to stream and return, in this order (`None`: every column).
    #[pyo3(default)]
    metrics: Option<Vec<String>>,
}

impl BatchSpec<'_> {
    /// The metric columns asked for (`None`: every column).
    pub fn metric_columns(&self) -> Option<Vec<String>> {
        self.metrics.clone()
    }

    /// The engine's batch (not yet validated as a whole: see `Batch::validate`).
    pub fn build(self) -> PyResult<Batch> {
        let road = match self.road.cast::<NativeRoad>() {
            Ok(fixed) => BatchRoad::Fixed(fixed.get().0.clone()),
            Err(_) => BatchRoad::Iso8608(self.road.extract::<Iso8608Spec>()?.road()?),
        };
        let record = self
            .record
            .iter()
            .map(|n| Quantity::from_name(n))
            .collect::<Result<Vec<_>, _>>()
            .py_err()?;
        let mut batch = Batch {
            vehicles: self.vehicles.iter().map(|v| v.get().0).collect(),
            controllers: self.controllers.iter().map(|c| c.get().0.clone()).collect(),
            speeds: self.speeds,
            road,
            seed: self.seed,
            n_roads: self.n_roads,
            first_road: self.first_road,
            duration: self.duration,
            dt: self.dt,
            warmup: self.warmup.unwrap_or(0.0),
            start: Start::from_name(&self.start).py_err()?,
            seat: self.seat,
            record,
            decimate: self.decimate,
            lanes: self.lanes,
            hardware: HardwareSpec::build_or_ideal(self.hardware)?,
            metric_groups: match &self.metrics {
                Some(names) => MetricGroups::of_columns(names).py_err()?,
                None => MetricGroups::ALL,
            },
        };
        if self.warmup.is_none() {
            batch.warmup = batch.default_warmup();
        }
        Ok(batch)
    }
}
