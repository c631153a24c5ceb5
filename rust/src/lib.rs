//! `damperx._native`: the thin binding. Each function extracts plain values, runs the engine
//! with the GIL released, and converts the results to numpy. Validation and numerics live in
//! the engine; the one error mapping is `to_py_err`.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, ToPyArray};
use pyo3::exceptions::{PyKeyError, PyKeyboardInterrupt, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use pyo3::types::PyList;

use damperx::{
    actuator::{Actuator, Hardware, SensorNoise},
    comfort::{self, Weighting},
    controller::Controller,
    ensemble::{Batch, BatchRoad, Quantity},
    linear, metrics,
    road::iso8608::{self as iso, Coherence, Iso8608, RandomRoad, RoadClass},
    stationary::Start,
    vehicle::{TyreModel, DEFAULT_BUMP_STOP_STIFFNESS},
    AnyRoad, BumpRoad, Error, Lmfc, Pd, ProfileRoad, Reference, SineRoad, Timing, Vehicle,
};

/// Maps every engine error to the damperx exception hierarchy defined in `damperx.errors`.
fn to_py_err(py: Python<'_>, e: Error) -> PyErr {
    let (class, parameter): (&str, Option<String>) = match &e {
        Error::InvalidParameter { name, .. } => ("ParameterError", Some(name.clone())),
        Error::Shape { name, .. } => ("ParameterError", Some(name.clone())),
        Error::UnstableDesign { .. } => ("UnstableDesignError", Some("km".into())),
        Error::UnstableLoop { .. } => ("UnstableDesignError", Some("controller".into())),
        Error::StepTooLarge { .. } => ("StepSizeError", Some("dt".into())),
        Error::TooLarge { parameter, .. } => ("TooLargeError", Some(parameter.clone())),
        Error::Diverged { .. } => ("DivergenceError", None),
        Error::NotConverged { .. } => ("DamperxError", None),
        Error::Cancelled => return PyKeyboardInterrupt::new_err(e.to_string()),
    };
    let build = || -> PyResult<PyErr> {
        let errors = py.import("damperx.errors")?;
        let exc = errors.getattr(class)?.call1((e.to_string(),))?;
        exc.setattr("parameter", parameter.clone())?;
        if let Error::UnstableLoop { mode, re, im } = &e {
            exc.setattr("mode", mode)?;
            exc.setattr(
                "eigenvalue",
                pyo3::types::PyComplex::from_doubles(py, *re, *im),
            )?;
        }
        Ok(PyErr::from_value(exc))
    };
    build().unwrap_or_else(|err| err)
}

fn field<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    match d.get_item(key)? {
        Some(v) => v
            .extract::<T>()
            .map_err(|_| PyTypeError::new_err(format!("{key}: wrong type ({})", v.get_type()))),
        None => Err(PyKeyError::new_err(format!("missing field {key}"))),
    }
}

use pyo3::conversion::FromPyObjectOwned;

fn vehicle_from(d: &Bound<'_, PyDict>) -> PyResult<Vehicle> {
    let tyre: String = field(d, "tyre")?;
    let tyre = TyreModel::from_name(&tyre).map_err(|e| to_py_err(d.py(), e))?;
    Ok(Vehicle {
        ms: field(d, "ms")?,
        mu: field(d, "mu")?,
        ksf: field(d, "ksf")?,
        ksr: field(d, "ksr")?,
        kt: field(d, "kt")?,
        ixx: field(d, "ixx")?,
        iyy: field(d, "iyy")?,
        a: field(d, "a")?,
        b: field(d, "b")?,
        track: field(d, "track")?,
        csf: field(d, "csf")?,
        csr: field(d, "csr")?,
        ct: field(d, "ct")?,
        tyre,
        travel_limit: field(d, "travel_limit")?,
        bump_stop_stiffness: field(d, "bump_stop_stiffness")?,
    })
}

fn controller_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Controller> {
    let kind: String = field(d, "kind")?;
    let r = match kind.as_str() {
        "passive" => Ok(Controller::Passive),
        "pd" => Pd::new(field(d, "kp")?, field(d, "kd")?).map(Controller::Pd),
        "lmfc" => Lmfc::design(
            field(d, "kp")?,
            field(d, "kd")?,
            field(d, "am")?,
            field(d, "bm")?,
            field(d, "km")?,
        )
        .map(Controller::Lmfc),
        "skyhook" => {
            let c = Controller::Skyhook {
                c_sky: field(d, "c_sky")?,
            };
            c.validate().map(|_| c)
        }
        "state_feedback" => {
            let k: PyReadonlyArray2<f64> = field(d, "k")?;
            let k = k.as_array();
            if k.shape() != [4, 14] {
                Err(Error::Shape {
                    name: "K".into(),
                    detail: format!("needs shape (4, 14), got {:?}", k.shape()),
                })
            } else {
                let rows: [[f64; 14]; 4] =
                    std::array::from_fn(|i| std::array::from_fn(|j| k[[i, j]]));
                damperx::controller::StateFeedback::new(rows).map(Controller::StateFeedback)
            }
        }
        other => Err(Error::invalid(
            "controller",
            other,
            "passive, pd, lmfc, skyhook or state_feedback",
        )),
    };
    r.map_err(|e| to_py_err(py, e))
}

fn road_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<AnyRoad> {
    let kind: String = field(d, "kind")?;
    let r = match kind.as_str() {
        "flat" => Ok(AnyRoad::Flat),
        "sine" => SineRoad::new(
            field(d, "amplitude")?,
            field(d, "wavelength")?,
            field(d, "phase_deg")?,
        )
        .map(AnyRoad::Sine),
        "bump" => {
            let (left, right): (bool, bool) = (field(d, "left")?, field(d, "right")?);
            BumpRoad::new(
                field(d, "height")?,
                field(d, "ramp")?,
                field(d, "top")?,
                field(d, "start")?,
            )
            .map(|b| AnyRoad::Bump(b.on_track(left, right)))
        }
        "profile" => {
            let arr = |k: &str| -> PyResult<Vec<f64>> {
                Ok(field::<PyReadonlyArray1<f64>>(d, k)?.as_array().to_vec())
            };
            ProfileRoad::new(arr("x")?, arr("left")?, arr("right")?).map(AnyRoad::Profile)
        }
        other => Err(Error::invalid("road", other, "flat, sine, bump or profile")),
    };
    r.map_err(|e| to_py_err(py, e))
}

/// Raises the damperx error for an invalid vehicle.
#[pyfunction]
fn check_vehicle(py: Python<'_>, vehicle: &Bound<'_, PyDict>) -> PyResult<()> {
    vehicle_from(vehicle)?
        .validate()
        .map_err(|e| to_py_err(py, e))
}

/// Static wheel load per corner (fl, fr, rl, rr), N, at the engine's gravity: the load a
/// tyre carries at rest, which the total tyre force must keep positive.
#[pyfunction]
fn static_wheel_load(py: Python<'_>, vehicle: &Bound<'_, PyDict>) -> PyResult<[f64; 4]> {
    let v = vehicle_from(vehicle)?;
    v.validate().map_err(|e| to_py_err(py, e))?;
    Ok(v.static_wheel_load(metrics::G))
}

/// Validates a controller description; returns (ku, kpm) per mode for LMFC, None otherwise.
#[pyfunction]
fn check_controller(
    py: Python<'_>,
    controller: &Bound<'_, PyDict>,
) -> PyResult<Option<(Vec<f64>, Vec<f64>)>> {
    Ok(match controller_from(py, controller)? {
        Controller::Lmfc(l) => Some((
            l.law.iter().map(|m| m.ku).collect(),
            l.law.iter().map(|m| m.kpm).collect(),
        )),
        _ => None,
    })
}

/// Validates a reference demand (times non-decreasing and finite, values finite, 3 columns).
#[pyfunction]
fn check_reference(
    py: Python<'_>,
    t: PyReadonlyArray1<'_, f64>,
    values: PyReadonlyArray2<'_, f64>,
) -> PyResult<()> {
    reference_from(py, Some((t, values))).map(|_| ())
}

/// Validates a road description.
#[pyfunction]
fn check_road(py: Python<'_>, road: &Bound<'_, PyDict>) -> PyResult<()> {
    road_from(py, road).map(|_| ())
}

/// A profile road (a `kind: profile` dict) averaged over `dx` and resampled at `dx` m; returns
/// the new `(x, left, right)` (see `ProfileRoad::resample`).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn resample_profile<'py>(
    py: Python<'py>,
    road: &Bound<'py, PyDict>,
    dx: f64,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let AnyRoad::Profile(p) = road_from(py, road)? else {
        return Err(to_py_err(
            py,
            Error::invalid("road", "not a profile", "a profile road"),
        ));
    };
    let r = py.detach(|| p.resample(dx)).map_err(|e| to_py_err(py, e))?;
    let (l, rt) = r.tracks();
    Ok((
        PyArray1::from_slice(py, r.x()),
        PyArray1::from_slice(py, l),
        PyArray1::from_slice(py, rt),
    ))
}

/// Actuator and sensor settings from an optional dict
/// `{saturation, bandwidth, rate_limit, noise: [6 std], noise_bandwidth, noise_seed}` (None
/// entries: absent; `noise_bandwidth` defaults to `SensorNoise::DEFAULT_BANDWIDTH`).
fn hardware_from(py: Python<'_>, d: Option<&Bound<'_, PyDict>>) -> PyResult<Hardware> {
    let Some(d) = d else {
        return Ok(Hardware::default());
    };
    let opt = |k: &str| -> PyResult<Option<f64>> {
        match d.get_item(k)? {
            None => Ok(None),
            Some(v) if v.is_none() => Ok(None),
            Some(v) => v
                .extract::<f64>()
                .map(Some)
                .map_err(|_| PyTypeError::new_err(format!("{k}: expected a number"))),
        }
    };
    let actuator = Actuator::new(opt("saturation")?, opt("bandwidth")?, opt("rate_limit")?)
        .map_err(|e| to_py_err(py, e))?;
    let std: [f64; 6] = match d.get_item("noise")? {
        Some(v) if !v.is_none() => v.extract()?,
        _ => [0.0; 6],
    };
    let noise_bandwidth = opt("noise_bandwidth")?.unwrap_or(SensorNoise::DEFAULT_BANDWIDTH);
    let noise = SensorNoise::new(std, noise_bandwidth).map_err(|e| to_py_err(py, e))?;
    let noise_seed: u64 = match d.get_item("noise_seed")? {
        Some(v) if !v.is_none() => v.extract()?,
        _ => 0,
    };
    Ok(Hardware {
        actuator,
        noise,
        noise_seed,
    })
}

/// Validates actuator/sensor settings.
#[pyfunction]
fn check_hardware(py: Python<'_>, hardware: &Bound<'_, PyDict>) -> PyResult<()> {
    hardware_from(py, Some(hardware)).map(|_| ())
}

fn reference_from(
    py: Python<'_>,
    reference: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray2<'_, f64>)>,
) -> PyResult<Option<Reference>> {
    let Some((t, r)) = reference else {
        return Ok(None);
    };
    let r = r.as_array();
    if r.ncols() != 3 {
        return Err(to_py_err(
            py,
            Error::Shape {
                name: "reference".into(),
                detail: format!(
                    "values need 3 columns (heave, pitch, roll), got {}",
                    r.ncols()
                ),
            },
        ));
    }
    let rows = r
        .rows()
        .into_iter()
        .map(|row| [row[0], row[1], row[2]])
        .collect();
    Reference::new(t.as_array().to_vec(), rows)
        .map(Some)
        .map_err(|e| to_py_err(py, e))
}

/// One run; returns a dict of numpy arrays (see `damperx.Run`).
#[pyfunction]
#[pyo3(signature = (vehicle, controller, road, speed, duration, dt, reference=None, initial_state=None, hardware=None, start="rest"))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyDict>,
    controller: &Bound<'py, PyDict>,
    road: &Bound<'py, PyDict>,
    speed: f64,
    duration: f64,
    dt: f64,
    reference: Option<(PyReadonlyArray1<'py, f64>, PyReadonlyArray2<'py, f64>)>,
    initial_state: Option<PyReadonlyArray1<'py, f64>>,
    hardware: Option<Bound<'py, PyDict>>,
    start: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let start = Start::from_name(start).map_err(|e| to_py_err(py, e))?;
    let hw = hardware_from(py, hardware.as_ref())?;
    let v = vehicle_from(vehicle)?;
    let c = controller_from(py, controller)?;
    let r = road_from(py, road)?;
    let rf = reference_from(py, reference)?;
    let init = match initial_state {
        None => None,
        Some(a) => {
            let a = a.as_array();
            let arr: [f64; 14] = a.to_vec().try_into().map_err(|v: Vec<f64>| {
                to_py_err(
                    py,
                    Error::Shape {
                        name: "initial_state".into(),
                        detail: format!("needs 14 values, got {}", v.len()),
                    },
                )
            })?;
            Some(arr)
        }
    };
    let timing = Timing::new(speed, duration, dt).map_err(|e| to_py_err(py, e))?;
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
                let x0 = damperx::run::stationary_state(&v, &c, &r, speed, &hw.actuator)?;
                damperx::run::simulate_from(&v, &c, &r, timing, rf.as_ref(), x0, &hw)
            }
            _ => damperx::simulate(&v, &c, &r, timing, rf.as_ref(), init, &hw),
        })
        .map_err(|e| to_py_err(py, e))?;
    traces_dict(py, tr)
}

fn traces_dict(py: Python<'_>, tr: damperx::Traces) -> PyResult<Bound<'_, PyDict>> {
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
    put("tire_force", tr.tyre_load, 4)?;
    Ok(out)
}

/// Closed-loop (A, B, C_force, D_force) as numpy arrays; see `damperx.linear`.
#[pyfunction]
#[pyo3(signature = (vehicle, controller, hardware=None))]
fn state_space<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyDict>,
    controller: &Bound<'py, PyDict>,
    hardware: Option<Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let v = vehicle_from(vehicle)?;
    let c = controller_from(py, controller)?;
    let hw = hardware_from(py, hardware.as_ref())?;
    let ss = linear::state_space_with(&v, &c, &hw.actuator).map_err(|e| to_py_err(py, e))?;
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
fn eigenvalues(
    py: Python<'_>,
    vehicle: &Bound<'_, PyDict>,
    controller: &Bound<'_, PyDict>,
    hardware: Option<Bound<'_, PyDict>>,
) -> PyResult<Vec<(f64, f64)>> {
    let v = vehicle_from(vehicle)?;
    let c = controller_from(py, controller)?;
    let hw = hardware_from(py, hardware.as_ref())?;
    linear::eigenvalues_with(&v, &c, &hw.actuator).map_err(|e| to_py_err(py, e))
}

/// The plant's force-input matrix (14, 4): dx/df for each corner's actuator force.
#[pyfunction]
fn force_input<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let v = vehicle_from(vehicle)?;
    let b = linear::force_input(&v).map_err(|e| to_py_err(py, e))?;
    b.to_pyarray(py).reshape([14, 4])
}

fn iso_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Iso8608> {
    let class: String = field(d, "road_class")?;
    let coherence: String = field(d, "coherence")?;
    let r = RoadClass::from_name(&class).and_then(|c| {
        let coh = match coherence.as_str() {
            "independent" => Ok(Coherence::Independent),
            "identical" => Ok(Coherence::Identical),
            "isotropic" => Ok(Coherence::Isotropic {
                track_width: field(d, "track_width").unwrap_or(f64::NAN),
            }),
            other => Err(Error::invalid(
                "coherence",
                other,
                "independent, identical or isotropic",
            )),
        }?;
        Iso8608::new(
            c,
            field(d, "waviness").unwrap_or(f64::NAN),
            field(d, "n_min").unwrap_or(f64::NAN),
            field(d, "n_max").unwrap_or(f64::NAN),
            coh,
        )
    });
    r.map_err(|e| to_py_err(py, e))
}

/// Checks an ISO 8608 road description.
#[pyfunction]
fn check_iso8608(py: Python<'_>, road: &Bound<'_, PyDict>) -> PyResult<()> {
    iso_from(py, road).map(|_| ())
}

fn batch_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Batch> {
    let list = |key: &str| -> PyResult<Vec<Bound<'_, PyDict>>> {
        let l: Bound<'_, PyList> = field(d, key)?;
        l.iter()
            .map(|o| {
                o.cast_into::<PyDict>()
                    .map_err(|e| PyTypeError::new_err(e.to_string()))
            })
            .collect()
    };
    let vehicles = list("vehicles")?
        .iter()
        .map(vehicle_from)
        .collect::<PyResult<Vec<_>>>()?;
    let controllers = list("controllers")?
        .iter()
        .map(|c| controller_from(py, c))
        .collect::<PyResult<Vec<_>>>()?;
    let road_d: Bound<'_, PyDict> = field(d, "road")?;
    let kind: String = field(&road_d, "kind")?;
    let road = if kind == "iso8608" {
        let spec = iso_from(py, &road_d)?;
        let road =
            RandomRoad::new(spec, field(&road_d, "length")?).map_err(|e| to_py_err(py, e))?;
        BatchRoad::Iso8608(road)
    } else {
        BatchRoad::Fixed(road_from(py, &road_d)?)
    };
    let record = field::<Vec<String>>(d, "record")?
        .iter()
        .map(|n| Quantity::from_name(n))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| to_py_err(py, e))?;
    let seat: (f64, f64) = field(d, "seat")?;
    Ok(Batch {
        vehicles,
        controllers,
        speeds: field(d, "speeds")?,
        road,
        seed: field(d, "seed")?,
        n_roads: field(d, "n_roads")?,
        first_road: field(d, "first_road")?,
        duration: field(d, "duration")?,
        dt: field(d, "dt")?,
        warmup: field(d, "warmup")?,
        start: Start::from_name(&field::<String>(d, "start")?).map_err(|e| to_py_err(py, e))?,
        seat,
        record,
        decimate: field(d, "decimate")?,
        lanes: field(d, "lanes")?,
        hardware: hardware_from(
            py,
            d.get_item("hardware")?
                .and_then(|h| h.cast_into::<PyDict>().ok())
                .as_ref(),
        )?,
    })
}

/// Validates a batch description without running it; returns what the caller should know
/// before it runs: the start it resolves to, whether its statistics may hold a start-up
/// transient (`nonstationary`: the slowest mode and its share, or None), the farthest distance
/// a run drives and, for a random road, its length and grid spacing.
#[pyfunction]
fn check_batch<'py>(py: Python<'py>, spec: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
    let b = batch_from(py, spec)?;
    let err = |e| to_py_err(py, e);
    b.validate().map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("start", b.resolved_start())?;
    match b.stationarity().map_err(err)? {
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
    d.set_item("distance", b.distance_driven().map_err(err)?)?;
    if let BatchRoad::Iso8608(road) = &b.road {
        d.set_item("road_length", road.length)?;
        d.set_item("grid_dx", road.grid_dx())?;
    }
    Ok(d)
}

/// `(grid spacing m, grid points)` of a random road of `length` m.
#[pyfunction]
fn road_grid(py: Python<'_>, road: &Bound<'_, PyDict>) -> PyResult<(f64, usize)> {
    let spec = iso_from(py, road)?;
    let r = RandomRoad::new(spec, field(road, "length")?).map_err(|e| to_py_err(py, e))?;
    Ok((r.grid_dx(), r.grid_len()))
}

/// The road grid's PSD factor [`iso::interpolation_gain`] at wavenumbers `n` (cycle/m).
#[pyfunction]
fn interpolation_gain<'py>(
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

fn divergence_list(
    div: &[Option<damperx::integrator::Divergence>],
) -> Vec<(usize, f64, String, f64)> {
    div.iter()
        .enumerate()
        .filter_map(|(i, d)| d.as_ref().map(|d| (i, d.t, d.quantity.clone(), d.value)))
        .collect()
}

/// Runs a batch with the GIL released. Every ~0.1 s the waiting thread takes the GIL back to
/// report progress (`progress(done)`) and to let Ctrl-C cancel the run.
#[pyfunction]
#[pyo3(signature = (spec, threads=None, progress=None))]
fn batch<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyDict>,
    threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let b = batch_from(py, spec)?;
    b.validate().map_err(|e| to_py_err(py, e))?;
    let done = AtomicUsize::new(0);
    let cancel = AtomicBool::new(false);
    let progress = progress.map(|p| p.unbind());
    let mut py_err: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|s| {
            let worker = s.spawn(|| damperx::ensemble::run_on_threads(&b, threads, &done, &cancel));
            // Poll the worker often (short batches return at once), the interpreter every
            // 100 ms (signals, progress).
            let mut ticks = 0u32;
            while !worker.is_finished() {
                std::thread::sleep(Duration::from_millis(2));
                ticks += 1;
                if ticks % 50 != 0 {
                    continue;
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
            }
            worker.join().unwrap_or(Err(Error::Cancelled))
        })
    });
    if let Some(e) = py_err {
        return Err(e);
    }
    let out = result.map_err(|e| to_py_err(py, e))?;
    let n = out.metrics.len();
    let flat: Vec<f64> = out.metrics.iter().flatten().copied().collect();
    let d = PyDict::new(py);
    d.set_item(
        "metrics",
        PyArray1::from_vec(py, flat).reshape([n, metrics::N_METRICS])?,
    )?;
    d.set_item("names", metrics::metric_names())?;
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
fn replay<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyDict>,
    road: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let b = batch_from(py, spec)?;
    let (tr, row, div) = py.detach(|| b.replay(road)).map_err(|e| to_py_err(py, e))?;
    let out = traces_dict(py, tr)?;
    out.set_item("metrics", row.to_vec())?;
    out.set_item("diverged", divergence_list(&[div]))?;
    Ok(out)
}

/// The comfort reaction label of each vibration total value (m/s^2).
#[pyfunction]
fn comfort_labels() -> Vec<&'static str> {
    metrics::COMFORT_LABELS.to_vec()
}

/// Every metrics column with its unit (None for a column the unit table misses).
#[pyfunction]
fn metric_units() -> Vec<(String, Option<&'static str>)> {
    metrics::metric_names()
        .into_iter()
        .map(|n| {
            let u = metrics::metric_unit(&n);
            (n, u)
        })
        .collect()
}

/// Complex analog response of an ISO 2631 weighting at frequencies `f` (Hz).
#[pyfunction]
fn weighting_response(
    py: Python<'_>,
    name: &str,
    f: PyReadonlyArray1<'_, f64>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let w = Weighting::from_name(name).map_err(|e| to_py_err(py, e))?;
    let (re, im) = f.as_array().iter().map(|&x| w.analog_response(x)).unzip();
    Ok((re, im))
}

/// The samples of `signal`, checked non-empty and finite, and their interval 1/fs.
fn signal_checked(
    py: Python<'_>,
    signal: &PyReadonlyArray1<'_, f64>,
    fs: f64,
) -> PyResult<(Vec<f64>, f64)> {
    let fs = damperx::error::check_positive("fs", fs).map_err(|e| to_py_err(py, e))?;
    let x = signal.as_array().to_vec();
    if x.is_empty() {
        return Err(to_py_err(
            py,
            Error::Shape {
                name: "signal".into(),
                detail: "is empty".into(),
            },
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(to_py_err(
            py,
            Error::invalid("signal", format!("{} at index {i}", x[i]), "finite samples"),
        ));
    }
    Ok((x, 1.0 / fs))
}

/// The weighted signal (same length) of `signal` sampled at `fs` Hz.
#[pyfunction]
fn weighting_apply<'py>(
    py: Python<'py>,
    signal: PyReadonlyArray1<'py, f64>,
    fs: f64,
    name: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let w = Weighting::from_name(name).map_err(|e| to_py_err(py, e))?;
    let (x, dt) = signal_checked(py, &signal, fs)?;
    let mut filt = comfort::WeightingFilter::new(w, dt).map_err(|e| to_py_err(py, e))?;
    let y: Vec<f64> = py.detach(|| x.iter().map(|&v| filt.step(v)).collect());
    Ok(PyArray1::from_vec(py, y))
}

/// ISO 2631-1 metrics of `signal` (fs Hz) after the weighting `name`.
#[pyfunction]
fn weighting_metrics<'py>(
    py: Python<'py>,
    signal: PyReadonlyArray1<'py, f64>,
    fs: f64,
    name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let w = Weighting::from_name(name).map_err(|e| to_py_err(py, e))?;
    let (x, dt) = signal_checked(py, &signal, fs)?;
    let m = py
        .detach(|| comfort::metrics_of_signal(&x, dt, w))
        .map_err(|e| to_py_err(py, e))?;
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
fn comfort_reaction(py: Python<'_>, a_v: f64) -> PyResult<&'static str> {
    comfort::comfort_reaction(a_v).map_err(|e| to_py_err(py, e))
}

/// Comfort columns (name -> value) of a run from its body accelerations `(n, 3)` at the CG,
/// sampled `dt` apart from t = 0, through the streamed-metrics code: weighting filters from
/// sample 0, statistics from sample `round(warmup / dt)` on.
#[pyfunction]
fn comfort_of_accels<'py>(
    py: Python<'py>,
    body_accel: PyReadonlyArray2<'py, f64>,
    dt: f64,
    seat: (f64, f64),
    warmup: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let a = body_accel.as_array();
    if a.ncols() != 3 {
        return Err(to_py_err(
            py,
            Error::Shape {
                name: "body_accel".into(),
                detail: format!("needs 3 columns (heave, pitch, roll), got {}", a.ncols()),
            },
        ));
    }
    let dt = damperx::error::check_positive("dt", dt).map_err(|e| to_py_err(py, e))?;
    let warmup =
        damperx::error::check_non_negative("warmup", warmup).map_err(|e| to_py_err(py, e))?;
    let rows: Vec<[f64; 3]> = a.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let settings = metrics::MetricSettings::new(seat.0, seat.1, (warmup / dt).round() as usize, dt)
        .map_err(|e| to_py_err(py, e))?;
    let cols = py
        .detach(|| metrics::comfort_of_accels(&rows, settings))
        .map_err(|e| to_py_err(py, e))?;
    let d = PyDict::new(py);
    for (name, v) in cols {
        d.set_item(name, v)?;
    }
    Ok(d)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_iso8608, m)?)?;
    m.add_function(wrap_pyfunction!(check_hardware, m)?)?;
    m.add_function(wrap_pyfunction!(force_input, m)?)?;
    m.add_function(wrap_pyfunction!(check_batch, m)?)?;
    m.add_function(wrap_pyfunction!(road_grid, m)?)?;
    m.add_function(wrap_pyfunction!(interpolation_gain, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(replay, m)?)?;
    m.add_function(wrap_pyfunction!(comfort_labels, m)?)?;
    m.add_function(wrap_pyfunction!(metric_units, m)?)?;
    m.add_function(wrap_pyfunction!(comfort_reaction, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_response, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_apply, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(comfort_of_accels, m)?)?;
    m.add_function(wrap_pyfunction!(check_vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(static_wheel_load, m)?)?;
    m.add_function(wrap_pyfunction!(check_controller, m)?)?;
    m.add_function(wrap_pyfunction!(check_road, m)?)?;
    m.add_function(wrap_pyfunction!(resample_profile, m)?)?;
    m.add_function(wrap_pyfunction!(check_reference, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(state_space, m)?)?;
    m.add_function(wrap_pyfunction!(eigenvalues, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("STATE_NAMES", damperx::vehicle::STATE_NAMES.to_vec())?;
    m.add("DEFAULT_ROAD_LENGTH", iso::DEFAULT_ROAD_LENGTH)?;
    m.add("GRID_PER_WAVELENGTH", iso::GRID_PER_WAVELENGTH)?;
    m.add(
        "NONSTATIONARY_SHARE",
        damperx::ensemble::NONSTATIONARY_SHARE,
    )?;
    m.add("MIN_STEPS_PER_PERIOD", damperx::road::MIN_STEPS_PER_PERIOD)?;
    m.add(
        "DEFAULT_NOISE_BANDWIDTH",
        damperx::actuator::SensorNoise::DEFAULT_BANDWIDTH,
    )?;
    m.add("STABILITY_TOLERANCE", linear::STABILITY_TOLERANCE)?;
    m.add("TYRE_MODELS", TyreModel::NAMES.to_vec())?;
    m.add("DEFAULT_BUMP_STOP_STIFFNESS", DEFAULT_BUMP_STOP_STIFFNESS)?;
    m.add(
        "ISO8608_CLASSES",
        RoadClass::ALL
            .iter()
            .map(|c| (c.name(), c.gd_n0()))
            .collect::<Vec<_>>(),
    )?;
    m.add("ISO8608_N0", damperx::road::iso8608::N0)?;
    Ok(())
}
