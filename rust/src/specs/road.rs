//! Road specs: the fixed roads (flat, sine, bump, measured profile) as a native handle, and
//! the ISO 8608 random-road spec, which stays a dict because its isotropic coherence takes
//! the car's track when the road gives none.

use damperx::{
    road::iso8608::{Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass, RoadLines},
    AnyRoad, BumpRoad, Error, ProfileRoad, SineRoad,
};
use numpy::{Complex64, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use super::Kind;

use crate::errors::RaiseEngineError;

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct SineSpec {
    /// m
    amplitude: f64,
    /// m
    wavelength: f64,
    /// degrees
    phase_deg: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct BumpSpec {
    /// m (all four)
    height: f64,
    ramp: f64,
    top: f64,
    start: f64,
    left: bool,
    right: bool,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct ProfileSpec<'py> {
    /// Strictly increasing distances, m, and the two tracks' heights there, m.
    x: PyReadonlyArray1<'py, f64>,
    left: PyReadonlyArray1<'py, f64>,
    right: PyReadonlyArray1<'py, f64>,
}

fn road_from(spec: &Bound<'_, PyAny>) -> PyResult<AnyRoad> {
    let Kind { kind } = spec.extract()?;
    match kind.as_str() {
        "flat" => Ok(AnyRoad::Flat),
        "sine" => {
            let s: SineSpec = spec.extract()?;
            SineRoad::new(s.amplitude, s.wavelength, s.phase_deg)
                .map(AnyRoad::Sine)
                .py_err()
        }
        "bump" => {
            let s: BumpSpec = spec.extract()?;
            BumpRoad::new(s.height, s.ramp, s.top, s.start)
                .map(|b| AnyRoad::Bump(b.on_track(s.left, s.right)))
                .py_err()
        }
        "profile" => {
            let s: ProfileSpec = spec.extract()?;
            let v = |a: &PyReadonlyArray1<'_, f64>| a.as_array().to_vec();
            ProfileRoad::new(v(&s.x), v(&s.left), v(&s.right))
                .map(AnyRoad::Profile)
                .py_err()
        }
        other => Err(Error::invalid("road", other, "flat, sine, bump or profile")).py_err(),
    }
}

/// A validated fixed road (flat, sine, bump or profile), built once per damperx road.
#[pyclass(frozen, module = "damperx._native", name = "Road")]
pub struct NativeRoad(pub AnyRoad);

#[pymethods]
impl NativeRoad {
    #[new]
    fn new(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        road_from(spec).map(NativeRoad)
    }

    /// A profile road averaged over `dx` and resampled at `dx` m; returns the new
    /// `(x, left, right)` (see `ProfileRoad::resample`).
    #[allow(clippy::type_complexity)]
    fn resample<'py>(
        &self,
        py: Python<'py>,
        dx: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let AnyRoad::Profile(p) = &self.0 else {
            return Err(Error::invalid("road", "not a profile", "a profile road")).py_err();
        };
        let r = py.detach(|| p.resample(dx)).py_err()?;
        let (l, rt) = r.tracks();
        Ok((
            PyArray1::from_slice(py, r.x()),
            PyArray1::from_slice(py, l),
            PyArray1::from_slice(py, rt),
        ))
    }
}

/// `damperx.ISO8608Road` with the track width resolved (NaN: none given); `length` in m.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct Iso8608Spec {
    road_class: String,
    coherence: String,
    #[pyo3(default = f64::NAN)]
    waviness: f64,
    #[pyo3(default = f64::NAN)]
    n_min: f64,
    #[pyo3(default = f64::NAN)]
    n_max: f64,
    #[pyo3(default = f64::NAN)]
    track_width: f64,
    length: f64,
}

impl Iso8608Spec {
    fn spectrum(&self) -> PyResult<Iso8608> {
        let class = RoadClass::from_name(&self.road_class).py_err()?;
        let coherence = match self.coherence.as_str() {
            "independent" => Coherence::Independent,
            "identical" => Coherence::Identical,
            "isotropic" => Coherence::Isotropic {
                track_width: self.track_width,
            },
            other => {
                return Err(Error::invalid(
                    "coherence",
                    other,
                    "independent, identical or isotropic",
                ))
                .py_err()
            }
        };
        Iso8608::new(class, self.waviness, self.n_min, self.n_max, coherence).py_err()
    }

    /// The left/right coherency `rho(n)` of this road at wavenumbers `n` (cycle/m).
    pub fn coherency(&self, n: &[f64]) -> PyResult<Vec<f64>> {
        let spectrum = self.spectrum()?;
        Ok(n.iter().map(|&v| spectrum.coherency(v)).collect())
    }

    /// The random road of this spec: its spectrum and its length, both checked.
    pub fn road(&self) -> PyResult<RandomRoad> {
        RandomRoad::new(self.spectrum()?, self.length).py_err()
    }
}

/// `(grid spacing m, grid points)` of a random road (checks the spec and its length).
#[pyfunction]
pub fn road_grid(road: Iso8608Spec) -> PyResult<(f64, usize)> {
    let r = road.road()?;
    Ok((r.grid_dx(), r.grid_len()))
}

/// The spectral lines of road `road_index` of master `seed`: `(offset, wavenumbers cycle/m,
/// left amplitudes m, right amplitudes m)`, every line of the comb (zero outside the band),
/// exactly as the engine draws them for a batch.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn road_lines<'py>(
    py: Python<'py>,
    road: Iso8608Spec,
    seed: u64,
    road_index: u64,
) -> PyResult<(
    f64,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<Complex64>>,
    Bound<'py, PyArray1<Complex64>>,
)> {
    let road = road.road()?;
    let lines = py
        .detach(|| -> damperx::Result<RoadLines> {
            let mut lines = RoadLines::default();
            Iso8608Generator::new(road)?.lines_into(seed, road_index, &mut lines);
            Ok(lines)
        })
        .py_err()?;
    let n: Vec<f64> = (0..lines.left.len()).map(|i| lines.wavenumber(i)).collect();
    Ok((
        lines.offset,
        PyArray1::from_vec(py, n),
        PyArray1::from_vec(py, lines.left),
        PyArray1::from_vec(py, lines.right),
    ))
}

/// The road's left/right coherency `rho(n)` at wavenumbers `n` (cycle/m), the engine's
/// (see `Iso8608::coherency`).
#[pyfunction]
pub fn coherency<'py>(
    py: Python<'py>,
    road: Iso8608Spec,
    n: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let n = n.as_array().to_vec();
    Ok(PyArray1::from_vec(py, road.coherency(&n)?))
}
