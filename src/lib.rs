//! damperx engine: the 7-DOF active-suspension full car of "Active Damper Control System Based
//! on LMFC", integrated by RK4 over two-track roads, with PD and LMFC-PD control.
//!
//! This crate has no Python dependency; `rust/` holds the thin PyO3 binding.

// The kernels walk several fixed-size arrays with one index (states, corners, modes); the
// iterator forms clippy suggests would zip four or five of them and read worse.
#![allow(clippy::needless_range_loop)]

pub mod actuator;
pub mod comfort;
pub mod controller;
pub mod damper;
pub mod ensemble;
pub mod error;
pub mod linear;
pub mod march;
mod memo;
pub mod road;
pub mod run;
pub mod simd;
pub mod stationary;
pub mod vehicle;

pub use controller::{Controller, Lmfc, Pd, Reference};
pub use damper::Damper;
pub use error::{Error, Result};
pub use road::{AnyRoad, BumpRoad, ProfileRoad, Road, SineRoad};
pub use run::{simulate, Timing, Traces};
pub use vehicle::Vehicle;
