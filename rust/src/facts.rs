//! Engine facts as module attributes of `damperx._native`: the constants, names and tables
//! the Python package shows and checks against, so none of them is copied into Python.

use damperx::controller::Measurement;
use damperx::{
    actuator::SensorNoise,
    comfort::{self, Weighting},
    ensemble::{self, Quantity},
    linear,
    march::metrics,
    road,
    road::iso8608 as iso,
    vehicle::{self, TyreModel},
};
use pyo3::prelude::*;

/// Adds every engine fact to the module.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("STATE_NAMES", vehicle::STATE_NAMES.to_vec())?;
    m.add("STATE_UNITS", vehicle::STATE_UNITS.to_vec())?;
    m.add("CORNERS", metrics::CORNERS.to_vec())?;
    m.add("INPUT_NAMES", linear::INPUT_NAMES.to_vec())?;
    m.add("DEFAULT_SEAT", metrics::DEFAULT_SEAT)?;
    m.add("DEFAULT_WARMUP", ensemble::DEFAULT_WARMUP)?;
    m.add(
        "RECORDABLE",
        Quantity::ALL
            .iter()
            .map(|q| (q.name(), q.width()))
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "WEIGHTINGS",
        Weighting::ALL.iter().map(|w| w.name()).collect::<Vec<_>>(),
    )?;
    m.add("K_PITCH", comfort::K_PITCH)?;
    m.add("K_ROLL", comfort::K_ROLL)?;
    m.add("COMFORT_BAND_EDGES", comfort::COMFORT_BAND_EDGES.to_vec())?;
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
    m.add("ISO8608_DEFAULT_WAVINESS", iso::DEFAULT_WAVINESS)?;
    m.add("ISO8608_DEFAULT_N_MIN", iso::DEFAULT_N_MIN)?;
    m.add("ISO8608_DEFAULT_N_MAX", iso::DEFAULT_N_MAX)?;
    m.add(
        "LTI_MEASUREMENTS",
        Measurement::all()
            .iter()
            .map(|x| (x.name(), x.unit()))
            .collect::<Vec<_>>(),
    )?;
    m.add("LTI_MAX_ORDER", damperx::controller::lti::MAX_ORDER)?;
    Ok(())
}
