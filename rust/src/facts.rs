//! Engine facts as module attributes of `damperx._native`: the constants, names and tables
//! the Python package shows and checks against, so none of them is copied into Python.

use damperx::{
    actuator::SensorNoise,
    ensemble, linear, road,
    road::iso8608 as iso,
    vehicle::{self, TyreModel},
};
use pyo3::prelude::*;

/// Adds every engine fact to the module.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("STATE_NAMES", vehicle::STATE_NAMES.to_vec())?;
    m.add("DEFAULT_ROAD_LENGTH", iso::DEFAULT_ROAD_LENGTH)?;
    m.add("GRID_PER_WAVELENGTH", iso::GRID_PER_WAVELENGTH)?;
    m.add("NONSTATIONARY_SHARE", ensemble::NONSTATIONARY_SHARE)?;
    m.add("MIN_STEPS_PER_PERIOD", road::MIN_STEPS_PER_PERIOD)?;
    m.add("DEFAULT_NOISE_BANDWIDTH", SensorNoise::DEFAULT_BANDWIDTH)?;
    m.add("STABILITY_TOLERANCE", linear::STABILITY_TOLERANCE)?;
    m.add("TYRE_MODELS", TyreModel::NAMES.to_vec())?;
    m.add(
        "DEFAULT_BUMP_STOP_STIFFNESS",
        vehicle::DEFAULT_BUMP_STOP_STIFFNESS,
    )?;
    m.add(
        "ISO8608_CLASSES",
        iso::RoadClass::ALL
            .iter()
            .map(|c| (c.name(), c.gd_n0()))
            .collect::<Vec<_>>(),
    )?;
    m.add("ISO8608_N0", iso::N0)?;
    Ok(())
}
