//! Controller specs (`{"kind": ..., gains}`, one shape per control law) and their native
//! handle.

use std::sync::Arc;

use damperx::{
    controller::lti::{Lti, Matrix},
    controller::{Controller, StateFeedback},
    Error, Lmfc, Pd,
};
use numpy::{PyArrayMethods, PyReadonlyArray2, ToPyArray};
use pyo3::prelude::*;

use super::Kind;
use pyo3::types::PyDict;

use crate::errors::{shape_error, RaiseEngineError};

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
struct GroundhookSpec {
    c_ground: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct HybridSpec {
    c_sky: f64,
    c_ground: f64,
    alpha: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct StateFeedbackSpec<'py> {
    /// Gains, shape (4, 14), N per state unit.
    k: PyReadonlyArray2<'py, f64>,
}

/// A user's linear law `dxc = A xc + B y`, `u = C xc + D y` (see `damperx.LTIController`).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct LtiSpec<'py> {
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    c: PyReadonlyArray2<'py, f64>,
    d: PyReadonlyArray2<'py, f64>,
    measurements: Vec<String>,
    outputs: String,
}

fn matrix(m: &PyReadonlyArray2<'_, f64>) -> Matrix {
    let v = m.as_array();
    let (r, c) = (v.shape()[0], v.shape()[1]);
    Matrix::new(r, c, v.iter().copied().collect())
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
        "groundhook" => {
            let GroundhookSpec { c_ground } = spec.extract()?;
            let c = Controller::Groundhook { c_ground };
            c.validate().py_err().map(|_| c)
        }
        "hybrid" => {
            let HybridSpec {
                c_sky,
                c_ground,
                alpha,
            } = spec.extract()?;
            let c = Controller::Hybrid {
                c_sky,
                c_ground,
                alpha,
            };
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
        "lti" => {
            let s: LtiSpec = spec.extract()?;
            let (a, b, c, d) = (matrix(&s.a), matrix(&s.b), matrix(&s.c), matrix(&s.d));
            Lti::new(a, b, c, d, &s.measurements, &s.outputs)
                .map(|l| Controller::Lti(Arc::new(l)))
                .py_err()
        }
        other => Err(Error::invalid(
            "controller",
            other,
            "passive, pd, lmfc, skyhook, groundhook, hybrid, state_feedback or lti",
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

    /// This law as a linear output-feedback law on `vehicle` (`Controller::to_lti`): a spec
    /// dict of kind "lti" (A, B, C, D, measurements, outputs).
    fn to_lti<'py>(
        &self,
        py: Python<'py>,
        vehicle: &Bound<'py, super::vehicle::NativeVehicle>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let l = self.0.to_lti(&vehicle.get().0).py_err()?;
        lti_dict(py, &l)
    }

    /// Order of the law's own states (an LTI law's; 0 for the built-in laws).
    #[getter]
    fn order(&self) -> usize {
        self.0.order()
    }
}

/// The spec dict of an LTI law.
pub fn lti_dict<'py>(py: Python<'py>, l: &Lti) -> PyResult<Bound<'py, PyDict>> {
    let (n, ny, nu) = (l.order, l.n_measurements(), l.outputs.len());
    let out = PyDict::new(py);
    out.set_item("kind", "lti")?;
    out.set_item("a", l.a.to_pyarray(py).reshape([n, n])?)?;
    out.set_item("b", l.b.to_pyarray(py).reshape([n, ny])?)?;
    out.set_item("c", l.c.to_pyarray(py).reshape([nu, n])?)?;
    out.set_item("d", l.d.to_pyarray(py).reshape([nu, ny])?)?;
    let names: Vec<String> = l.measurements.iter().map(|m| m.name()).collect();
    out.set_item("measurements", names)?;
    out.set_item("outputs", l.outputs.name())?;
    Ok(out)
}
