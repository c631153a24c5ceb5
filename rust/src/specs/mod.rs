//! What the binding accepts from Python, one file per spec family. Every spec is a plain dict
//! (see the TypedDicts of `python/damperx/_native.pyi`) read by `#[derive(FromPyObject)]`
//! structs; the vehicle, the controller and a fixed road become frozen native handles
//! (`_native.Vehicle`, `_native.Controller`, `_native.Road`), validated once when the Python
//! object is made and reused by every later call, so no call parses or checks them again.

pub mod batch;
pub mod controller;
pub mod hardware;
pub mod reference;
pub mod road;
pub mod vehicle;

use pyo3::prelude::*;

/// The `kind` key every controller and road spec carries, read first to pick the spec to parse.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct Kind {
    pub kind: String,
}
