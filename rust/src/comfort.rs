//! ISO 2631-1 for any signal: the weightings' responses, a weighted signal and its metrics,
//! the comfort scale, and a run's comfort columns through the batch's streamed code.

use damperx::{
    comfort::{self, Weighting},
    error::{check_non_negative, check_positive},
    march::metrics,
    Error,
};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{shape_error, RaiseEngineError};

/// The comfort reaction label of each vibration total value (m/s^2).
#[pyfunction]
pub fn comfort_labels() -> Vec<&'static str> {
    metrics::COMFORT_LABELS.to_vec()
}

/// Every metrics column with its unit (None for a column the unit table misses).
#[pyfunction]
pub fn metric_units() -> Vec<(String, Option<&'static str>)> {
    metrics::metric_names()
        .into_iter()
        .map(|n| {
            let u = metrics::metric_unit(&n);
            (n, u)
        })
        .collect()
}

/// Every metrics column with the group it is streamed in (`batch(metrics=...)` streams only
/// the groups its columns need), in row order.
#[pyfunction]
pub fn metric_groups() -> Vec<(String, &'static str)> {
    metrics::metric_names()
        .into_iter()
        .enumerate()
        .map(|(i, n)| (n, metrics::column_group(i).name()))
        .collect()
}

/// Complex analog response of an ISO 2631 weighting at frequencies `f` (Hz).
#[pyfunction]
pub fn weighting_response(
    name: &str,
    f: PyReadonlyArray1<'_, f64>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let w = Weighting::from_name(name).py_err()?;
    Ok(f.as_array().iter().map(|&x| w.analog_response(x)).unzip())
}

/// The samples of `signal`, checked non-empty and finite, and their interval 1/fs.
fn signal_checked(signal: &PyReadonlyArray1<'_, f64>, fs: f64) -> PyResult<(Vec<f64>, f64)> {
    let fs = check_positive("fs", fs).py_err()?;
    let x = signal.as_array().to_vec();
    if x.is_empty() {
        return Err(shape_error("signal", "is empty".into()));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "signal",
            format!("{} at index {i}", x[i]),
            "finite samples",
        ))
        .py_err();
    }
    Ok((x, 1.0 / fs))
}

/// The weighted signal (same length) of `signal` sampled at `fs` Hz.
#[pyfunction]
pub fn weighting_apply<'py>(
    py: Python<'py>,
    signal: PyReadonlyArray1<'py, f64>,
    fs: f64,
    name: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let w = Weighting::from_name(name).py_err()?;
    let (x, dt) = signal_checked(&signal, fs)?;
    let mut filt = comfort::WeightingFilter::new(w, dt).py_err()?;
    let y: Vec<f64> = py.detach(|| x.iter().map(|&v| filt.step(v)).collect());
    Ok(PyArray1::from_vec(py, y))
}

/// ISO 2631-1 metrics of `signal` (fs Hz) after the weighting `name`.
#[pyfunction]
pub fn weighting_metrics<'py>(
    py: Python<'py>,
    signal: PyReadonlyArray1<'py, f64>,
    fs: f64,
    name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let w = Weighting::from_name(name).py_err()?;
    let (x, dt) = signal_checked(&signal, fs)?;
    let m = py
        .detach(|| comfort::metrics_of_signal(&x, dt, w))
        .py_err()?;
    let d = PyDict::new(py);
    d.set_item("a_w", m.aw_rms)?;
    d.set_item("vdv", m.vdv)?;
    d.set_item("mtvv", m.mtvv)?;
    d.set_item("crest_factor", m.crest_factor)?;
    d.set_item("peak", m.peak)?;
    d.set_item("msdv", m.msdv)?;
    d.set_item("duration", m.duration)?;
    Ok(d)
}

/// Comfort reaction (ISO 2631-1 Annex C) of a vibration total value, m/s^2.
#[pyfunction]
pub fn comfort_reaction(a_v: f64) -> PyResult<&'static str> {
    comfort::comfort_reaction(a_v).py_err()
}

/// Comfort columns (name -> value) of a run from its body accelerations `(n, 3)` at the CG,
/// sampled `dt` apart from t = 0, through the streamed-metrics code: weighting filters from
/// sample 0 (in `filter_start`, a replayed road's, or at rest), statistics from sample
/// `round(warmup / dt)` on.
#[pyfunction]
#[pyo3(signature = (body_accel, dt, seat, warmup, filter_start=None))]
pub fn comfort_of_accels<'py>(
    py: Python<'py>,
    body_accel: PyReadonlyArray2<'py, f64>,
    dt: f64,
    seat: (f64, f64),
    warmup: f64,
    filter_start: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = body_accel.as_array();
    if a.ncols() != 3 {
        return Err(shape_error(
            "body_accel",
            format!("needs 3 columns (heave, pitch, roll), got {}", a.ncols()),
        ));
    }
    let dt = check_positive("dt", dt).py_err()?;
    let warmup = check_non_negative("warmup", warmup).py_err()?;
    let rows: Vec<[f64; 3]> = a.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let settings = metrics::MetricSettings::new(seat.0, seat.1, (warmup / dt).round() as usize, dt)
        .py_err()?;
    let start = filter_start
        .map(|v| metrics::FilterStart::from_flat(&v))
        .transpose()
        .py_err()?;
    let cols = py
        .detach(|| metrics::comfort_of_accels(&rows, settings, start.as_ref()))
        .py_err()?;
    let d = PyDict::new(py);
    for (name, v) in cols {
        d.set_item(name, v)?;
    }
    Ok(d)
}
