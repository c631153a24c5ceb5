//! What a march shows its observers: every sample k = 0..=n of a lane run, its state and
//! derivative, the forces and inputs, with the coefficients derived quantities need. The
//! streamed metrics ([`crate::march::metrics`]), the trace recorders of `simulate` and
//! `batch(..., traces=...)` are observers; none changes the march.

use crate::march::dynamics::{Coeffs, Inputs, N_STATE};

/// One sample k = 0..=n of a lane run at t_k = k dt: the state, its derivative, the actuator
/// forces and the inputs, with the coefficients that derived quantities need.
#[derive(Clone, Copy)]
pub struct Sample<'a, T> {
    /// The march is the plain loop's ([`Coeffs::is_plain`]): observers may skip what it lacks.
    /// A constant inside the march, so an inlined observer's checks of it fold away.
    pub plain: bool,
    pub k: usize,
    pub t: f64,
    pub x: &'a [T; N_STATE],
    pub dx: &'a [T; N_STATE],
    /// The forces delivered at the corners, N.
    pub forces: &'a [T; 4],
    /// The controller's force demand, N; written only with semi-active dampers
    /// ([`Coeffs::has_semi_active`]).
    pub demand: &'a [T; 4],
    pub w: &'a Inputs<T>,
    pub p: &'a Coeffs<T>,
}

/// Receives every sample of a lane run.
pub trait Observer<T> {
    fn observe(&mut self, s: &Sample<'_, T>);
}
