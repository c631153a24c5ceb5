//! A road's spectral lines as the stationary start reads them: each line's wavenumber
//! (cycle/m) and its four corners' complex inputs, the rear ones delayed by the wheelbase, the
//! amplitudes scaled by the road grid's interpolant where the road is evaluated on a grid.

use super::C;
use crate::road::iso8608::{sinc, RoadLines};
use crate::road::SineRoad;

/// A sine road as one line: `A sin(theta) = Re(-i A e^{i theta})`, the right track lagging by
/// the phase.
pub(super) fn sine_line(road: &SineRoad, wheelbase: f64) -> (f64, [C; 4]) {
    let z = C::new(0.0, -road.amplitude);
    let lag = C::from_polar(1.0, -road.phase_deg.to_radians());
    let n = 1.0 / road.wavelength;
    (n, corners(n, z, z * lag, wheelbase))
}

/// The four corners' inputs of a line `(Z_left, Z_right)` at wavenumber `n` (cycle/m): front
/// left and right as they are, the rear ones delayed by the wheelbase (m), `e = exp(-2 pi i n
/// L)`.
pub(super) fn corners(n: f64, zl: C, zr: C, wheelbase: f64) -> [C; 4] {
    let (s, c) = (-2.0 * std::f64::consts::PI * n * wheelbase).sin_cos();
    let e = C::new(c, s);
    [zl, zr, zl * e, zr * e]
}

/// The nonzero lines of a comb as the stationary start reads them: wavenumber and the
/// corners' inputs, each line scaled by the grid interpolant's amplitude `sinc^2(n dx)`.
pub(super) fn line_inputs(
    lines: &RoadLines,
    grid_dx: Option<f64>,
    wheelbase: f64,
) -> impl Iterator<Item = (f64, [C; 4])> + '_ {
    (0..lines.left.len())
        .filter(|&i| lines.left[i] != C::new(0.0, 0.0) || lines.right[i] != C::new(0.0, 0.0))
        .map(move |i| {
            let n = lines.wavenumber(i);
            let g = grid_dx.map_or(1.0, |dx| {
                let s = sinc(n * dx);
                s * s
            });
            (
                n,
                corners(n, lines.left[i] * g, lines.right[i] * g, wheelbase),
            )
        })
}

/// A road's lines as the stationary start reads them for one car (its wheelbase) on one grid,
/// kept so that runs of several controllers or speeds on the same road pay their per-line
/// sines once (~0.1 ms per road of 2,822 lines).
#[derive(Debug, Clone, PartialEq)]
pub struct LineInputs {
    pub(super) inputs: Vec<(f64, [C; 4])>,
}

impl LineInputs {
    /// The inputs of `lines` on a grid of spacing `grid_dx` (m) for a car of `wheelbase` (m).
    pub fn new(lines: &RoadLines, grid_dx: Option<f64>, wheelbase: f64) -> Self {
        LineInputs {
            inputs: line_inputs(lines, grid_dx, wheelbase).collect(),
        }
    }
}
