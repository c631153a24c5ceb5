//! Controller specs (`{"kind": ..., gains}`, one shape per control law) and their native
//! handle.

use damperx::{
    controller::{Controller, StateFeedback},
    Error, Lmfc, Pd,
};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

use crate::errors::{shape_error, RaiseEngineError};

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct Kind {
    kind: String,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct PdSpec {
    kp: f64,
    kd: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct LmfcSpec {
    kp: f64,
    kd: f64,
    am: f64,
    bm: f64,
    km: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct SkyhookSpec {
    c_sky: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct StateFeedbackSpec<'py> {
    /// Gains, shape (4, 14), N per state unit.
    k: PyReadonlyArray2<'py, f64>,
}

fn controller_from(spec: &Bound<'_, PyAny>) -> PyResult<Controller> {
    let Kind { kind } = spec.extract()?;
    match kind.as_str() {
        "passive" => Ok(Controller::Passive),
        "pd" => {
            let PdSpec { kp, kd } = spec.extract()?;
            Pd::new(kp, kd).map(Controller::Pd).py_err()
        }
        "lmfc" => {
            let LmfcSpec { kp, kd, am, bm, km } = spec.extract()?;
            Lmfc::design(kp, kd, am, bm, km)
                .map(Controller::Lmfc)
                .py_err()
        }
        "skyhook" => {
            let SkyhookSpec { c_sky } = spec.extract()?;
            let c = Controller::Skyhook { c_sky };
            c.validate().py_err().map(|_| c)
        }
        "state_feedback" => {
            let s: StateFeedbackSpec = spec.extract()?;
            let k = s.k.as_array();
            if k.shape() != [4, 14] {
                return Err(shape_error(
                    "K",
                    format!("needs shape (4, 14), got {:?}", k.shape()),
                ));
            }
            let rows: [[f64; 14]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| k[[i, j]]));
            StateFeedback::new(rows)
                .map(Controller::StateFeedback)
                .py_err()
        }
        other => Err(Error::invalid(
            "controller",
            other,
            "passive, pd, lmfc, skyhook or state_feedback",
        ))
        .py_err(),
    }
}

/// A validated control law: built once per damperx controller, passed to every call.
#[pyclass(frozen, module = "damperx._native", name = "Controller")]
pub struct NativeController(pub Controller);

#[pymethods]
impl NativeController {
    #[new]
    fn new(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        controller_from(spec).map(NativeController)
    }

    /// The LMFC law's derived gains `(ku, kpm)` per mode (heave, pitch, roll); None for any
    /// other controller.
    fn lmfc_law(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        match &self.0 {
            Controller::Lmfc(l) => Some((
                l.law.iter().map(|m| m.ku).collect(),
                l.law.iter().map(|m| m.kpm).collect(),
            )),
            _ => None,
        }
    }
}
