//! Batches: `check_batch` (what a batch resolves to, before it runs), `batch` (every road,
//! streamed metrics, GIL released) and `replay` (one road with every sample).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use damperx::{
    ensemble::BatchRoad, march::integrator::Divergence, march::metrics, road::iso8608 as iso, Error,
};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{to_py_err, RaiseEngineError};
use crate::simulate::traces_dict;
use crate::specs::batch::BatchSpec;

/// Validates a batch description without running it; returns what the caller should know
/// before it runs: the start it resolves to, whether its statistics may hold a start-up
/// transient (`nonstationary`: the slowest mode and its share, or None), the farthest distance
/// a run drives and, for a random road, its length and grid spacing.
#[pyfunction]
pub fn check_batch<'py>(py: Python<'py>, spec: BatchSpec<'py>) -> PyResult<Bound<'py, PyDict>> {
    let b = spec.build()?;
    b.validate().py_err()?;
    let d = PyDict::new(py);
    d.set_item("start", b.resolved_start())?;
    d.set_item("warmup", b.warmup)?;
    d.set_item("metric_groups", b.metric_groups.names())?;
    match b.stationarity().py_err()? {
        None => d.set_item("nonstationary", py.None())?,
        Some(ns) => {
            let n = PyDict::new(py);
            n.set_item("re", ns.mode.re)?;
            n.set_item("im", ns.mode.im)?;
            n.set_item("time_constant", ns.mode.time_constant())?;
            n.set_item("frequency", ns.mode.frequency())?;
            n.set_item("share", ns.share)?;
            n.set_item("reason", ns.reason)?;
            n.set_item("mode", ns.name)?;
            d.set_item("nonstationary", n)?;
        }
    }
    d.set_item("distance", b.distance_driven().py_err()?)?;
    if let BatchRoad::Iso8608(road) = &b.road {
        d.set_item("road_length", road.length)?;
        d.set_item("grid_dx", road.grid_dx())?;
    }
    Ok(d)
}

/// The road grid's PSD factor [`iso::interpolation_gain`] at wavenumbers `n` (cycle/m).
#[pyfunction]
pub fn interpolation_gain<'py>(
    py: Python<'py>,
    n: PyReadonlyArray1<'py, f64>,
    dx: f64,
) -> Bound<'py, PyArray1<f64>> {
    let out: Vec<f64> = n
        .as_array()
        .iter()
        .map(|&v| iso::interpolation_gain(v, dx))
        .collect();
    PyArray1::from_vec(py, out)
}

/// The tyre footprint's amplitude factor [`footprint_gain`] `sinc(n l)` at wavenumbers `n`
/// (cycle/m) for a contact length `length` (m).
///
/// [`footprint_gain`]: damperx::road::footprint::footprint_gain
#[pyfunction]
pub fn footprint_gain<'py>(
    py: Python<'py>,
    n: PyReadonlyArray1<'py, f64>,
    length: f64,
) -> Bound<'py, PyArray1<f64>> {
    let out: Vec<f64> = n
        .as_array()
        .iter()
        .map(|&v| damperx::road::footprint::footprint_gain(v, length))
        .collect();
    PyArray1::from_vec(py, out)
}

fn divergence_list(div: &[Option<Divergence>]) -> Vec<(usize, f64, String, f64)> {
    div.iter()
        .enumerate()
        .filter_map(|(i, d)| d.as_ref().map(|d| (i, d.t, d.quantity.clone(), d.value)))
        .collect()
}

/// Runs a batch with the GIL released. Every ~0.1 s the waiting thread takes the GIL back to
/// report progress (`progress(done)`) and to let Ctrl-C cancel the run.
#[pyfunction]
#[pyo3(signature = (spec, threads=None, progress=None))]
pub fn batch<'py>(
    py: Python<'py>,
    spec: BatchSpec<'py>,
    threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let columns = spec.metric_columns();
    let b = spec.build()?;
    b.validate().py_err()?;
    let done = AtomicUsize::new(0);
    let cancel = AtomicBool::new(false);
    let progress = progress.map(|p| p.unbind());
    let mut py_err: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|s| {
            // The worker hands its result over a channel, so a short batch returns the moment
            // it is done (no polling interval to wait out); the interpreter is visited every
            // 100 ms meanwhile (signals, progress).
            let (tx, rx) = std::sync::mpsc::channel();
            let (b, done, cancel) = (&b, &done, &cancel);
            let worker = s.spawn(move || {
                let _ = tx.send(damperx::ensemble::run_on_threads(b, threads, done, cancel));
            });
            let r = loop {
                match rx.recv_timeout(Duration::from_millis(100)) {
                    Ok(r) => break r,
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        break Err(Error::Cancelled)
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                }
                Python::attach(|py| {
                    if let Err(e) = py.check_signals() {
                        cancel.store(true, Ordering::Relaxed);
                        py_err.get_or_insert(e);
                    } else if let Some(cb) = &progress {
                        if let Err(e) = cb.call1(py, (done.load(Ordering::Relaxed),)) {
                            cancel.store(true, Ordering::Relaxed);
                            py_err.get_or_insert(e);
                        }
                    }
                });
            };
            // Joined here, so a panicking worker reads as cancelled (its sender dropped)
            // instead of unwinding through the scope.
            let _ = worker.join();
            r
        })
    });
    if let Some(e) = py_err {
        return Err(e);
    }
    let out = result.map_err(|e| to_py_err(py, e))?;
    let n = out.metrics.len();
    let d = PyDict::new(py);
    match columns {
        // The engine's rows become the numpy array's buffer as they are (no copy of a batch
        // that may hold a million rows).
        None => {
            let flat: Vec<f64> = out.metrics.into_flattened();
            let rows = PyArray1::from_vec(py, flat).reshape([n, metrics::N_METRICS])?;
            d.set_item("metrics", rows)?;
            d.set_item("names", metrics::metric_names())?;
        }
        Some(names) => {
            let (flat, k) = py
                .detach(|| metrics::select_columns(&out.metrics, &names))
                .py_err()?;
            d.set_item("metrics", PyArray1::from_vec(py, flat).reshape([n, k])?)?;
            d.set_item("names", names)?;
        }
    }
    d.set_item("diverged", divergence_list(&out.divergence))?;
    if out.record_width > 0 {
        let flat: Vec<f64> = out.traces.into_iter().flatten().collect();
        d.set_item(
            "traces",
            PyArray1::from_vec(py, flat).reshape([n, out.n_record, out.record_width])?,
        )?;
    }
    Ok(d)
}

/// Road `road` of a batch with every sample kept, and its metrics row.
#[pyfunction]
pub fn replay<'py>(
    py: Python<'py>,
    spec: BatchSpec<'py>,
    road: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let b = spec.build()?;
    let (tr, row, div) = py.detach(|| b.replay(road)).py_err()?;
    let out = traces_dict(py, tr)?;
    out.set_item("metrics", row.to_vec())?;
    out.set_item("diverged", divergence_list(&[div]))?;
    Ok(out)
}
