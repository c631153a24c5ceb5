//! The one error type of the engine. Every fallible entry point returns [`Result`]; the Python
//! binding maps each variant to one exception class, so messages are written for the end user.

use std::fmt::Display;

/// Result alias used across the engine.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in damperx, with the fields a caller needs to react to it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A scalar or named parameter outside its allowed range (NaN and inf included).
    #[error("{name} = {value} is invalid: expected {allowed}")]
    InvalidParameter {
        name: String,
        value: String,
        allowed: String,
    },
    /// Arrays whose lengths or shapes do not fit together.
    #[error("{name}: {detail}")]
    Shape { name: String, detail: String },
    /// An LMFC design whose reference-model error dynamics are not Hurwitz.
    #[error(
        "unstable LMFC design ({mode}): am - (kp/kd)*km = {pole} must be < 0, \
         i.e. km > am*kd/kp = {km_min}"
    )]
    UnstableDesign {
        mode: String,
        pole: f64,
        km_min: f64,
    },
    /// A closed loop (plant, controller, actuator lag) with a growing mode, refused before any
    /// run: the fastest-growing mode, named by the states that take part in it, and its
    /// eigenvalue `re + i im`, rad/s.
    #[error(
        "unstable closed loop: the {mode} mode has eigenvalue {re:.6} {sign} {im_abs:.6}i rad/s \
         (Re > 0: it grows by e every {tau} s); change the controller's gains (or the \
         actuator bandwidth)",
        sign = if *im < 0.0 { "-" } else { "+" },
        im_abs = im.abs(),
        tau = significant(1.0 / re, 4)
    )]
    UnstableLoop { mode: String, re: f64, im: f64 },
    /// The fixed step is outside RK4's stability region for the fastest closed-loop mode.
    #[error(
        "dt = {dt} s is too large for the {mode} mode ({rate:.1} rad/s): \
         RK4 needs dt <= {max_dt:.3e} s"
    )]
    StepTooLarge {
        dt: f64,
        max_dt: f64,
        mode: String,
        rate: f64,
    },
    /// What was asked for would not fit in memory (traces of a run, or a batch's rows).
    #[error("{what} needs {bytes} bytes, more than the {limit} bytes available: {advice}")]
    TooLarge {
        what: String,
        bytes: u64,
        limit: u64,
        /// The parameter to change (`duration`, `n_roads`).
        parameter: String,
        advice: String,
    },
    /// The state left every plausible bound or became non-finite.
    #[error("simulation diverged at t = {t} s: {quantity} = {value}")]
    Diverged {
        t: f64,
        quantity: String,
        value: f64,
    },
    /// An iterative linear-algebra routine stopped without converging.
    #[error("{what} did not converge after {iterations} iterations")]
    NotConverged { what: String, iterations: usize },
    /// A long computation was stopped by its caller (e.g. Ctrl-C from Python).
    #[error("cancelled by the caller")]
    Cancelled,
}

impl Error {
    pub fn invalid(
        name: impl Into<String>,
        value: impl Display,
        allowed: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}
/// For unit tests: the parameter an [`Error::InvalidParameter`] names (panics on any other
/// error), so each test module asserts on names without its own copy of this match.
#[cfg(test)]
pub(crate) fn invalid_name(e: &Error) -> &str {
    match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

/// `v` rounded to `digits` significant digits, in its shortest form (0.04999999999999716 with
/// 6 digits reads 0.05), for messages.
pub fn significant(v: f64, digits: usize) -> String {
    let d = digits.max(1) - 1;
    format!("{v:.d$e}")
        .parse::<f64>()
        .map_or_else(|_| v.to_string(), |r| r.to_string())
}

/// `value` finite and strictly positive.
pub fn check_positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "a finite number > 0"))
    }
}

/// `value` finite and >= 0.
pub fn check_non_negative(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "a finite number >= 0"))
    }
}

/// `value` finite (any sign).
pub fn check_finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "a finite number"))
    }
}

/// `lo <= value <= hi`, finite.
pub fn check_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("a number in [{lo}, {hi}]"),
        ))
    }
}
