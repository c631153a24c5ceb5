//! The march: a lane group of cars stepped together over their roads, and what watches it.
//!
//! - `dynamics`: the closed loop's derivative (plant, controller law, actuator, hardware),
//!   written once over lanes ([`crate::simd::Real`]);
//! - `integrator`: RK4, and the driver that marches a lane group over its roads;
//! - `observe`: the sample a march shows each step, and the [`observe::Observer`] trait;
//! - `metrics`: the per-road metrics streamed from those samples (no trace kept), with their
//!   names, units and settings.
//!
//! The layers go one way: `dynamics` < `observe` < `metrics` < `integrator`.

pub mod dynamics;
pub mod integrator;
pub mod metrics;
pub mod observe;
