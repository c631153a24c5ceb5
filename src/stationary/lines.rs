//! A road's spectral lines as the stationary start reads them: each line's wavenumber
//! (cycle/m) and its four corners' complex inputs, the rear ones delayed by the wheelbase, the
//! amplitudes scaled by the road grid's interpolant where the road is evaluated on a grid.

use super::C;
use crate::road::iso8608::{exp_i, Phases, RoadLines};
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
    delayed(zl, zr, exp_i(-2.0 * std::f64::consts::PI * n * wheelbase))
}

/// The corners' inputs of a line whose rear delay is `e`.
fn delayed(zl: C, zr: C, e: C) -> [C; 4] {
    [zl, zr, zl * e, zr * e]
}

/// The nonzero lines of a comb as the stationary start reads them: wavenumber and the
/// corners' inputs, each line scaled by the grid interpolant's amplitude `sinc^2(n dx)`.
pub(super) fn line_inputs(
    lines: &RoadLines,
    grid_dx: Option<f64>,
    wheelbase: f64,
) -> impl Iterator<Item = (f64, [C; 4])> + '_ {
    let pi = std::f64::consts::PI;
    // The lines are evenly spaced: each one's rear delay exp(-2 pi i n L) and sin(pi n dx),
    // the imaginary part of exp(i pi n dx), follow from the last line's (two `sin_cos` a line
    // were most of the cost of a road's corner inputs).
    let mut delay = Phases::new(-2.0 * pi * wheelbase, lines.spacing);
    let mut grid = grid_dx.map(|dx| (dx, Phases::new(pi * dx, lines.spacing)));
    (0..lines.left.len()).filter_map(move |i| {
        let n = lines.wavenumber(i);
        let e = delay.next(i as i64, n);
        let g = grid.as_mut().map_or(1.0, |(dx, sines)| {
            let (x, sine) = (n * *dx, sines.next(i as i64, n).im);
            let s = if x.abs() < 1e-8 { 1.0 } else { sine / (pi * x) };
            s * s
        });
        let (zl, zr) = (lines.left[i], lines.right[i]);
        (zl != C::new(0.0, 0.0) || zr != C::new(0.0, 0.0)).then(|| (n, delayed(zl * g, zr * g, e)))
    })
}

/// A road's lines as the stationary start reads them for one car (its wheelbase) on one grid,
/// kept so that runs of several controllers or speeds on the same road compute its inputs once
/// (~0.05 ms per road of 2,822 lines on the EPYC of BENCHMARKS.md, ~0.1 ms with a `sin_cos` and
/// a `sin` a line).
#[derive(Debug, Clone, PartialEq)]
pub struct LineInputs {
    pub(super) inputs: Vec<(f64, [C; 4])>,
}

impl LineInputs {
    /// The inputs of `lines` on a grid of spacing `grid_dx` (m) for a car of `wheelbase` (m).
    pub fn new(lines: &RoadLines, grid_dx: Option<f64>, wheelbase: f64) -> Self {
        // Sized for every line up front: a filtered iterator collects from a zero size hint,
        // and the doublings copied the ~0.2 MB of a 1 km road's inputs about twice over.
        let mut inputs = Vec::with_capacity(lines.left.len());
        inputs.extend(line_inputs(lines, grid_dx, wheelbase));
        LineInputs { inputs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::iso8608::{sinc, Coherence, Iso8608, Iso8608Generator, RandomRoad, RoadClass};

    #[test]
    fn recurrent_phases_equal_each_lines_own_sines() {
        // compares with: every line's delay exp(-2 pi i n L) and grid gain sinc^2(n dx)
        // evaluated on their own (sin_cos, sin), on a 1 km and a 20 km road (up to 56,000
        // lines, so the exact restarts and the turns between them are both exercised), with
        // one zero line in the middle that the inputs must skip without shifting the phases
        let spec = Iso8608::iso(RoadClass::D, Coherence::Isotropic { track_width: 1.5 }).unwrap();
        for length in [1000.0, 20_000.0] {
            let g = Iso8608Generator::new(RandomRoad::new(spec, length).unwrap()).unwrap();
            let mut lines = RoadLines::default();
            g.lines_into(7, 3, &mut lines);
            let mid = lines.left.len() / 2 + 5;
            (lines.left[mid], lines.right[mid]) = (C::new(0.0, 0.0), C::new(0.0, 0.0));
            let (dx, wheelbase) = (g.dx(), 2.7);
            let got: Vec<_> = line_inputs(&lines, Some(dx), wheelbase).collect();
            let want: Vec<_> = (0..lines.left.len())
                .filter(|&i| i != mid && lines.left[i] != C::new(0.0, 0.0))
                .map(|i| {
                    let n = lines.wavenumber(i);
                    let s = sinc(n * dx);
                    let (zl, zr) = (lines.left[i] * (s * s), lines.right[i] * (s * s));
                    (n, corners(n, zl, zr, wheelbase))
                })
                .collect();
            assert_eq!(got.len(), want.len());
            let scale = lines.left.iter().map(|z| z.norm()).fold(0.0, f64::max);
            for ((n, a), (m, b)) in got.iter().zip(&want) {
                assert_eq!(n, m);
                for (x, y) in a.iter().zip(b) {
                    assert!((x - y).norm() < 1e-13 * scale, "n {n}: {x} vs {y}");
                }
            }
        }
    }
}
