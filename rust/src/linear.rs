//! Linear analysis entry points: the closed loop's state-space matrices, its eigenvalues and
//! the plant's force-input matrix (see `damperx.linear`).

use damperx::linear;
use numpy::{PyArray2, PyArrayMethods, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::RaiseEngineError;
use crate::specs::{controller::NativeController, hardware::HardwareSpec, vehicle::NativeVehicle};

/// Closed-loop (A, B, C_force, D_force) as numpy arrays; see `damperx.linear`.
#[pyfunction]
#[pyo3(signature = (vehicle, controller, hardware=None))]
pub fn state_space<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, NativeVehicle>,
    controller: &Bound<'py, NativeController>,
    hardware: Option<HardwareSpec>,
) -> PyResult<Bound<'py, PyDict>> {
    let hw = HardwareSpec::build_or_ideal(hardware)?;
    let ss =
        linear::state_space_with(&vehicle.get().0, &controller.get().0, &hw.actuator).py_err()?;
    let n = ss.n;
    let out = PyDict::new(py);
    let m = linear::N_INPUT;
    out.set_item("A", ss.a.to_pyarray(py).reshape([n, n])?)?;
    out.set_item("B", ss.b.to_pyarray(py).reshape([n, m])?)?;
    out.set_item("C_force", ss.c_force.to_pyarray(py).reshape([4, n])?)?;
    out.set_item("D_force", ss.d_force.to_pyarray(py).reshape([4, m])?)?;
    Ok(out)
}

/// Closed-loop eigenvalues as (re, im) pairs, rad/s.
#[pyfunction]
#[pyo3(signature = (vehicle, controller, hardware=None))]
pub fn eigenvalues(
    vehicle: &Bound<'_, NativeVehicle>,
    controller: &Bound<'_, NativeController>,
    hardware: Option<HardwareSpec>,
) -> PyResult<Vec<(f64, f64)>> {
    let hw = HardwareSpec::build_or_ideal(hardware)?;
    linear::eigenvalues_with(&vehicle.get().0, &controller.get().0, &hw.actuator).py_err()
}

/// The plant's force-input matrix (14, 4): dx/df for each corner's actuator force.
#[pyfunction]
pub fn force_input<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, NativeVehicle>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let b = linear::force_input(&vehicle.get().0).py_err()?;
    b.to_pyarray(py).reshape([14, 4])
}

/// The closed loop as a plant for a further controller (`linear::control_plant`): A, B (road
/// and demand inputs), Bu (extra corner forces), and the named measurements' C, D, Du.
#[pyfunction]
pub fn control_plant<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, NativeVehicle>,
    controller: &Bound<'py, NativeController>,
    measurements: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let meas = measurements
        .iter()
        .map(|m| damperx::controller::Measurement::from_name(m))
        .collect::<damperx::Result<Vec<_>>>()
        .py_err()?;
    let p = linear::control_plant(&vehicle.get().0, &controller.get().0, &meas).py_err()?;
    let (n, m, ny) = (p.ss.n, linear::N_INPUT, meas.len());
    let out = PyDict::new(py);
    out.set_item("A", p.ss.a.to_pyarray(py).reshape([n, n])?)?;
    out.set_item("B", p.ss.b.to_pyarray(py).reshape([n, m])?)?;
    out.set_item("Bu", p.bu.to_pyarray(py).reshape([n, 4])?)?;
    out.set_item("C_force", p.ss.c_force.to_pyarray(py).reshape([4, n])?)?;
    out.set_item("D_force", p.ss.d_force.to_pyarray(py).reshape([4, m])?)?;
    out.set_item("C", p.c.to_pyarray(py).reshape([ny, n])?)?;
    out.set_item("D", p.d.to_pyarray(py).reshape([ny, m])?)?;
    out.set_item("Du", p.du.to_pyarray(py).reshape([ny, 4])?)?;
    Ok(out)
}
