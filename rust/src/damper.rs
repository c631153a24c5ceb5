//! `damperx.Damper`'s engine twin: a force-velocity table validated by the engine
//! ([`damperx::damper::Damper`]), with the engine's constructors and linearisations, so the
//! Python class holds no numerics of its own.

use damperx::damper::Damper;
use damperx::error::check_non_negative;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::errors::RaiseEngineError;

/// A validated damper curve (velocity m/s, force N).
#[pyclass(frozen, module = "damperx._native", name = "Damper")]
pub struct NativeDamper(pub Damper);

#[pymethods]
impl NativeDamper {
    /// The table `(velocity[k], force[k])`; errors name `velocity` or `force` and the point.
    #[new]
    fn new(velocity: Vec<f64>, force: Vec<f64>) -> PyResult<Self> {
        Damper::new(&velocity, &force).py_err().map(NativeDamper)
    }

    /// A linear damper of rate `c`, N s/m.
    #[staticmethod]
    fn linear(c: f64) -> PyResult<Self> {
        Damper::linear(c).py_err().map(NativeDamper)
    }

    /// The engine's bilinear damper (see `damperx.Damper.bilinear`).
    #[staticmethod]
    #[pyo3(signature = (c_compression, c_rebound, knee_velocity=None, c_compression_high=None, c_rebound_high=None))]
    fn bilinear(
        c_compression: f64,
        c_rebound: f64,
        knee_velocity: Option<f64>,
        c_compression_high: Option<f64>,
        c_rebound_high: Option<f64>,
    ) -> PyResult<Self> {
        Damper::bilinear(
            c_compression,
            c_rebound,
            knee_velocity,
            c_compression_high,
            c_rebound_high,
        )
        .py_err()
        .map(NativeDamper)
    }

    /// The table's velocities, m/s.
    #[getter]
    fn velocity(&self) -> Vec<f64> {
        self.0.velocity().to_vec()
    }

    /// The table's forces, N.
    #[getter]
    fn force(&self) -> Vec<f64> {
        self.0.force().to_vec()
    }

    /// `F(v)`, N, at each velocity of `v` (m/s).
    fn force_at<'py>(
        &self,
        py: Python<'py>,
        v: PyReadonlyArray1<'py, f64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let out: Vec<f64> = v.as_array().iter().map(|&x| self.0.force_at(x)).collect();
        PyArray1::from_vec(py, out)
    }

    /// Slope at `v = 0`, N s/m (the mean of the two sides at a kink).
    fn small_signal_rate(&self) -> f64 {
        self.0.small_signal_rate()
    }

    /// `E[F'(v)]` for `v ~ N(0, sigma^2)`, N s/m; `sigma` in m/s, >= 0.
    fn gaussian_rate(&self, sigma: f64) -> PyResult<f64> {
        check_non_negative("sigma", sigma).py_err()?;
        Ok(self.0.gaussian_rate(sigma))
    }

    /// `E[F(v)]` for `v ~ N(0, sigma^2)`, N.
    fn gaussian_mean_force(&self, sigma: f64) -> PyResult<f64> {
        check_non_negative("sigma", sigma).py_err()?;
        Ok(self.0.gaussian_mean_force(sigma))
    }

    /// Whether the curve is one straight line through zero.
    fn is_linear(&self) -> bool {
        self.0.is_linear()
    }

    /// The steepest slope on the curve, N s/m.
    fn max_slope(&self) -> f64 {
        self.0.max_slope()
    }

    /// The hinge form: (rebound slope, compression slope, knees above zero, knees below),
    /// each knee `(velocity m/s, change of slope N s/m)` going outwards from zero.
    #[allow(clippy::type_complexity)]
    fn hinges(&self) -> (f64, f64, Vec<(f64, f64)>, Vec<(f64, f64)>) {
        let h = self.0.hinges();
        (h.rebound, h.compression, h.above, h.below)
    }
}
