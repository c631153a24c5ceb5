//! One run: `simulate`, and the traces dict every run or replay returns (see `damperx.Run`).

use damperx::{run, stationary::Start, Error, Timing};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{shape_error, RaiseEngineError};
use crate::specs::{
    controller::NativeController,
    hardware::HardwareSpec,
    reference::{reference_from, ReferenceSpec},
    road::NativeRoad,
    vehicle::NativeVehicle,
};

/// One run on a fixed road; returns a dict of numpy arrays (see `damperx.Run`).
#[pyfunction]
#[pyo3(signature = (vehicle, controller, road, speed, duration, dt, reference=None, initial_state=None, hardware=None, start="rest"))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, NativeVehicle>,
    controller: &Bound<'py, NativeController>,
    road: &Bound<'py, NativeRoad>,
    speed: f64,
    duration: f64,
    dt: f64,
    reference: Option<ReferenceSpec<'py>>,
    initial_state: Option<PyReadonlyArray1<'py, f64>>,
    hardware: Option<HardwareSpec>,
    start: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let start = Start::from_name(start).py_err()?;
    let hw = HardwareSpec::build_or_ideal(hardware)?;
    let (v, c, r) = (&vehicle.get().0, &controller.get().0, &road.get().0);
    let rf = reference_from(reference)?;
    let init = match initial_state {
        None => None,
        Some(a) => {
            let arr: [f64; 14] = a.as_array().to_vec().try_into().map_err(|v: Vec<f64>| {
                shape_error("initial_state", format!("needs 14 values, got {}", v.len()))
            })?;
            Some(arr)
        }
    };
    let timing = Timing::new(speed, duration, dt).py_err()?;
    let tr = py
        .detach(|| match start {
            Start::Stationary => {
                if init.is_some() {
                    return Err(Error::invalid(
                        "start",
                        "\"stationary\"",
                        "no initial_state: the stationary start sets every state",
                    ));
                }
                let x0 = run::stationary_state(v, c, r, speed, &hw.actuator)?;
                run::simulate_from(v, c, r, timing, rf.as_ref(), x0, &hw)
            }
            _ => damperx::simulate(v, c, r, timing, rf.as_ref(), init, &hw),
        })
        .py_err()?;
    traces_dict(py, tr)
}

/// Every trace of a run as `(n,)` or `(n, width)` numpy arrays.
pub fn traces_dict(py: Python<'_>, tr: damperx::Traces) -> PyResult<Bound<'_, PyDict>> {
    let n = tr.n_samples;
    let out = PyDict::new(py);
    let put = |name: &str, data: Vec<f64>, width: usize| -> PyResult<()> {
        let a = PyArray1::from_vec(py, data);
        if width == 0 {
            out.set_item(name, a)
        } else {
            out.set_item(name, a.reshape([n, width])?)
        }
    };
    put("t", tr.t, 0)?;
    put("states", tr.states, 14)?;
    put("reference_model", tr.reference_model, 3)?;
    put("forces", tr.forces, 4)?;
    put("road", tr.road, 4)?;
    put("body_accel", tr.body_accel, 3)?;
    put("suspension_travel", tr.suspension_travel, 4)?;
    put("tyre_load", tr.tyre_load, 4)?;
    if let Some(f) = &tr.filter_start {
        out.set_item("filter_start", f.to_flat())?;
    }
    let order = tr.controller_order;
    let xc = PyArray1::from_vec(py, tr.controller_states);
    out.set_item("controller_states", xc.reshape([n, order])?)?;
    Ok(out)
}
