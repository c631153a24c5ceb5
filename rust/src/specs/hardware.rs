//! The actuator and sensor specs of a run, built per call from the `Actuator`, `SensorNoise`
//! and noise seed it is given: `{"actuator": {saturation N, bandwidth Hz, rate_limit N/s} or
//! None, "sensor_noise": {std: [6 RMS], bandwidth Hz, seed} or None}` (a None limit is
//! absent; the whole spec None is the paper's ideal actuator with exact sensors).

use damperx::actuator::{Actuator, Hardware, SemiActive, SensorNoise};
use pyo3::prelude::*;

use crate::errors::RaiseEngineError;

/// `damperx.SemiActiveDamper`: N s/m, N s/m, s.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct SemiActiveSpec {
    c_min: f64,
    c_max: f64,
    response_time: f64,
}

/// `damperx.Actuator`: each limit None when absent; or `damperx.SemiActiveDamper`, whose spec
/// has only `semi_active`.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct ActuatorSpec {
    saturation: Option<f64>,
    bandwidth: Option<f64>,
    rate_limit: Option<f64>,
    #[pyo3(default)]
    semi_active: Option<SemiActiveSpec>,
}

impl ActuatorSpec {
    fn build(&self) -> PyResult<Actuator> {
        if let Some(s) = &self.semi_active {
            let device = SemiActive::new(s.c_min, s.c_max, s.response_time).py_err()?;
            return Ok(Actuator::semi_active(device));
        }
        Actuator::new(self.saturation, self.bandwidth, self.rate_limit).py_err()
    }
}

/// `damperx.SensorNoise`: RMS of heave, heave_rate, pitch, pitch_rate, roll, roll_rate (m,
/// m/s, rad, rad/s, rad, rad/s), the band's cut-off (Hz) and the run's noise stream seed.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct SensorNoiseSpec {
    std: [f64; 6],
    bandwidth: f64,
    #[pyo3(default)]
    seed: u64,
}

impl SensorNoiseSpec {
    fn build(&self) -> PyResult<SensorNoise> {
        SensorNoise::new(self.std, self.bandwidth).py_err()
    }
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct HardwareSpec {
    actuator: Option<ActuatorSpec>,
    sensor_noise: Option<SensorNoiseSpec>,
}

impl HardwareSpec {
    pub fn build(&self) -> PyResult<Hardware> {
        let mut hw = Hardware::default();
        if let Some(a) = &self.actuator {
            hw.actuator = a.build()?;
        }
        if let Some(n) = &self.sensor_noise {
            hw.noise = n.build()?;
            hw.noise_seed = n.seed;
        }
        Ok(hw)
    }

    /// The hardware of an optional spec (None: the paper's ideal actuator, exact sensors).
    pub fn build_or_ideal(spec: Option<HardwareSpec>) -> PyResult<Hardware> {
        spec.map_or_else(|| Ok(Hardware::default()), |s| s.build())
    }
}

/// Validates actuator settings.
#[pyfunction]
pub fn check_actuator(actuator: ActuatorSpec) -> PyResult<()> {
    actuator.build().map(|_| ())
}

/// Validates sensor-noise settings.
#[pyfunction]
pub fn check_sensor_noise(sensor_noise: SensorNoiseSpec) -> PyResult<()> {
    sensor_noise.build().map(|_| ())
}
