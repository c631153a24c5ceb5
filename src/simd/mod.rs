//! Lanes of roads and the instruction set they run on.
//!
//! - `lanes`: [`Real`], one road (`f64`) or a lane of roads in one SIMD register, every
//!   operation the same IEEE operation per lane, so the march, the comfort filters and the
//!   road are written once for any width; and [`Task`], work that must be inlined into a
//!   function compiled for an instruction set.
//! - `path`: the instruction set this CPU runs ([`Simd`], chosen once per process or forced
//!   by `DAMPERX_SIMD`), the AVX2 and AVX-512 lane types behind it, and [`on_lanes`], which
//!   runs work written over lanes on the path's one vector type.
//!
//! `path` builds on `lanes`, never the other way round; comfort, road and the march sit above
//! both.

mod lanes;
mod path;

pub(crate) use lanes::LaneCompSum;
pub use lanes::{f64x2, f64x4, f64x8, Real, Task};
pub use path::{
    active, active_or_baseline, chosen, on_lanes, run_on, with_simd, LaneTask, Simd, SIMD_ENV,
};
#[cfg(target_arch = "x86_64")]
pub(crate) use path::{Avx2x4, Avx512x8};
