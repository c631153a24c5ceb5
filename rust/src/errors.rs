//! Engine errors as Python exceptions: each [`Error`] variant maps to one class of
//! `damperx.errors` (imported once, through `import_exception!`), with the `parameter` the
//! message names and, for an unstable loop, its `mode` and `eigenvalue`. Nothing else in the
//! binding builds an exception from an engine error.

use damperx::Error;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyComplex;

pyo3::import_exception!(damperx.errors, DamperxError);
pyo3::import_exception!(damperx.errors, ParameterError);
pyo3::import_exception!(damperx.errors, UnstableDesignError);
pyo3::import_exception!(damperx.errors, StepSizeError);
pyo3::import_exception!(damperx.errors, TooLargeError);
pyo3::import_exception!(damperx.errors, DivergenceError);

/// The damperx exception of an engine error (Ctrl-C's cancellation stays a KeyboardInterrupt).
pub fn to_py_err(py: Python<'_>, e: Error) -> PyErr {
    let msg = e.to_string();
    let (err, parameter): (PyErr, Option<&str>) = match &e {
        Error::InvalidParameter { name, .. } | Error::Shape { name, .. } => {
            (ParameterError::new_err(msg), Some(name))
        }
        Error::UnstableDesign { .. } => (UnstableDesignError::new_err(msg), Some("km")),
        Error::UnstableLoop { .. } => (UnstableDesignError::new_err(msg), Some("controller")),
        Error::StepTooLarge { .. } => (StepSizeError::new_err(msg), Some("dt")),
        Error::TooLarge { parameter, .. } => (TooLargeError::new_err(msg), Some(parameter)),
        Error::Diverged { .. } => (DivergenceError::new_err(msg), None),
        Error::NotConverged { .. } => (DamperxError::new_err(msg), None),
        Error::Cancelled => return PyKeyboardInterrupt::new_err(msg),
    };
    let annotate = || -> PyResult<()> {
        let value = err.value(py);
        value.setattr("parameter", parameter)?;
        if let Error::UnstableLoop { mode, re, im } = &e {
            value.setattr("mode", mode)?;
            value.setattr("eigenvalue", PyComplex::from_doubles(py, *re, *im))?;
        }
        Ok(())
    };
    match annotate() {
        Ok(()) => err,
        Err(failed) => failed,
    }
}

/// `result.py_err()?`: an engine result with its error raised as the damperx exception.
pub trait RaiseEngineError<T> {
    fn py_err(self) -> PyResult<T>;
}

impl<T> RaiseEngineError<T> for damperx::error::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(|e| Python::attach(|py| to_py_err(py, e)))
    }
}

/// A `ParameterError` for a shape mismatch the binding finds before the engine sees the data.
pub fn shape_error(name: &str, detail: String) -> PyErr {
    Python::attach(|py| {
        to_py_err(
            py,
            Error::Shape {
                name: name.into(),
                detail,
            },
        )
    })
}
