//! `damperx._native`: the thin binding. Each entry point takes typed specs (the
//! `#[derive(FromPyObject)]` structs and native handles of [`specs`]), runs the engine with the
//! GIL released, and converts the results to numpy. Validation and numerics live in the
//! engine; the one error mapping is [`errors::to_py_err`].
//!
//! Files by concept: `specs/` (what Python passes in), `simulate` (one run), `batch` (batches
//! and replays), `linear` (state space), `comfort` (ISO 2631 on any signal), `damper` (damper
//! curves), `facts` (the engine's constants and names as module attributes), `build_info` (the
//! SIMD path), `errors`.

mod batch;
mod build_info;
mod comfort;
mod damper;
mod errors;
mod facts;
mod linear;
mod simulate;
mod specs;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<specs::vehicle::NativeVehicle>()?;
    m.add_class::<damper::NativeDamper>()?;
    m.add_class::<specs::controller::NativeController>()?;
    m.add_class::<specs::road::NativeRoad>()?;
    m.add_function(wrap_pyfunction!(specs::road::road_grid, m)?)?;
    m.add_function(wrap_pyfunction!(specs::road::coherency, m)?)?;
    m.add_function(wrap_pyfunction!(specs::road::road_lines, m)?)?;
    m.add_function(wrap_pyfunction!(specs::hardware::check_actuator, m)?)?;
    m.add_function(wrap_pyfunction!(specs::hardware::check_sensor_noise, m)?)?;
    m.add_function(wrap_pyfunction!(specs::reference::check_reference, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(batch::check_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::replay, m)?)?;
    m.add_function(wrap_pyfunction!(batch::interpolation_gain, m)?)?;
    m.add_function(wrap_pyfunction!(batch::footprint_gain, m)?)?;
    m.add_function(wrap_pyfunction!(linear::state_space, m)?)?;
    m.add_function(wrap_pyfunction!(linear::eigenvalues, m)?)?;
    m.add_function(wrap_pyfunction!(linear::force_input, m)?)?;
    m.add_function(wrap_pyfunction!(linear::control_plant, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::comfort_labels, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::metric_units, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::metric_groups, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::comfort_reaction, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::weighting_response, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::weighting_apply, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::weighting_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(comfort::comfort_of_accels, m)?)?;
    m.add_function(wrap_pyfunction!(build_info::build_info, m)?)?;
    facts::add(m)
}
