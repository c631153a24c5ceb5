//! The demand input: `(t, values)`, times in s, values `(n, 3)` heave m, pitch and roll rad.

use damperx::Reference;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::{shape_error, RaiseEngineError};

/// `(t, values)` of a `damperx.Reference`.
pub type ReferenceSpec<'py> = (PyReadonlyArray1<'py, f64>, PyReadonlyArray2<'py, f64>);

/// The engine's reference of an optional `(t, values)` pair, checked.
pub fn reference_from(reference: Option<ReferenceSpec<'_>>) -> PyResult<Option<Reference>> {
    let Some((t, r)) = reference else {
        return Ok(None);
    };
    let r = r.as_array();
    if r.ncols() != 3 {
        return Err(shape_error(
            "reference",
            format!(
                "values need 3 columns (heave, pitch, roll), got {}",
                r.ncols()
            ),
        ));
    }
    let rows = r
        .rows()
        .into_iter()
        .map(|row| [row[0], row[1], row[2]])
        .collect();
    Reference::new(t.as_array().to_vec(), rows)
        .map(Some)
        .py_err()
}

/// Validates a reference demand (times non-decreasing and finite, values finite, 3 columns).
#[pyfunction]
pub fn check_reference(
    t: PyReadonlyArray1<'_, f64>,
    values: PyReadonlyArray2<'_, f64>,
) -> PyResult<()> {
    reference_from(Some((t, values))).map(|_| ())
}
