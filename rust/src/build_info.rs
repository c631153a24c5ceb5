//! `build_info()`: what this build of the engine runs on, so a user can see which SIMD path
//! (chosen at run time by `damperx::simd`, forced by `DAMPERX_SIMD`) a batch uses.

use damperx::simd::{self, Simd, SIMD_ENV};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::RaiseEngineError;

/// The active SIMD path, every path the CPU has, the forcing variable's value, the default
/// lanes per group, the crate version, the target architecture and the instruction sets the
/// build itself assumes (a portable build: only the architecture's baseline). Raises
/// `ParameterError` (parameter `DAMPERX_SIMD`) when the variable names no path or one this
/// CPU lacks.
#[pyfunction]
pub fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let active = simd::active().py_err()?;
    let d = PyDict::new(py);
    d.set_item("simd", active.name())?;
    d.set_item(
        "simd_supported",
        Simd::all_supported()
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("simd_env", std::env::var(SIMD_ENV).ok())?;
    d.set_item("lanes", active.default_lanes())?;
    d.set_item("version", env!("CARGO_PKG_VERSION"))?;
    d.set_item("target_arch", std::env::consts::ARCH)?;
    let compiled: Vec<&str> = [
        ("sse2", cfg!(target_feature = "sse2")),
        ("avx", cfg!(target_feature = "avx")),
        ("avx2", cfg!(target_feature = "avx2")),
        ("fma", cfg!(target_feature = "fma")),
        ("avx512f", cfg!(target_feature = "avx512f")),
    ]
    .into_iter()
    .filter_map(|(n, on)| on.then_some(n))
    .collect();
    d.set_item("compiled_features", compiled)?;
    Ok(d)
}
