//! The random road itself: [`RandomRoad`] (spec plus length: the comb of spectral lines and the
//! grid it is synthesised on), [`RoadLines`] (one road's drawn lines) and [`Iso8608Generator`]
//! (draws the lines from the road's stream, then one inverse FFT per track onto the grid).
//!
//! Units: lengths and positions in m, wavenumbers in cycle/m, heights in m. Contracts: a road
//! depends only on `(seed, road_index)` and the [`RandomRoad`] (module docs of [`super`]);
//! a stretch's grid values do not depend on where the stretch starts.

use std::f64::consts::PI;
use std::sync::Arc;

use num_complex::Complex64;
use rand::RngCore;
use rustfft::{Fft, FftPlanner};

use super::coherency::Coherence;
use super::profile::TwoTrackProfile;
use super::rng::{road_normal, road_rng};
use super::spec::Iso8608;
use super::special::{sinc, Phases, EXACT_EVERY};
use crate::error::{Error, Result};

/// Most samples per track that [`Iso8608Generator::generate_into`] accepts.
pub const MAX_SAMPLES: usize = 1 << 28;
/// Largest FFT that [`Iso8608Generator::generate_into`] plans.
pub const MAX_FFT_LEN: usize = 1 << 29;

/// Default length of one random road, m: long enough for 45 s at 20 m/s, short enough that
/// synthesising it costs less than driving 10 s of it (see BENCHMARKS.md).
pub const DEFAULT_ROAD_LENGTH: f64 = 1000.0;

/// Road grid points per shortest wavelength of the band (at least; the grid length is then
/// rounded up to an FFT-friendly size). The car sees the grid's linear interpolant, whose
/// in-band PSD is `Gd(n)` times [`interpolation_gain`]: 0.95 at n_max, above 0.99 below
/// 1.3 cycle/m (13 Hz at 10 m/s, 26 Hz at 20 m/s) for the ISO band.
pub const GRID_PER_WAVELENGTH: f64 = 8.0;

/// PSD factor of a linearly interpolated grid of spacing `dx` at wavenumber `n`, sampled at
/// positions that do not favour any phase of the grid: `sinc(n dx)^4` (the triangle kernel's
/// amplitude response is `sinc^2`). The interpolant's images above the band, at
/// `m/dx -+ n` (m >= 1), are left out: their power is below 1e-3 of the band's for
/// [`GRID_PER_WAVELENGTH`] = 8. The batch applies `sqrt` of this to each line of the
/// stationary initial state and `damperx.linear.random_response` multiplies the road PSD by
/// it: one factor for both.
pub fn interpolation_gain(n: f64, dx: f64) -> f64 {
    let s = sinc(n * dx);
    (s * s) * (s * s)
}

/// Smallest `2^a 3^b 5^c >= n` (FFT-friendly sizes waste less than powers of two).
fn smooth_at_least(n: usize) -> usize {
    let mut best = n.next_power_of_two();
    let mut p5 = 1usize;
    while p5 < best {
        let mut p35 = p5;
        while p35 < best {
            let mut m = p35;
            while m < n {
                m *= 2;
            }
            best = best.min(m);
            p35 *= 3;
        }
        p5 *= 5;
    }
    best
}

/// One random road's definition: the spectral spec and the road's length. A road is fixed by
/// this, the master seed and its index, never by the speed, step, duration or wheelbase of
/// the car that drives it (so every point of a study drives the same roads).
///
/// # Model
///
/// The road is a sum of spectral lines, one per `k` in a fixed range:
///
/// ```text
/// z(x) = Re sum_k Z_k exp(2 pi i n_k x),   n_k = (k + u) / length,
/// ```
///
/// `u` in [-1/2, 1/2) a random offset of the whole comb (one per road), `Z_k` circular complex
/// Gaussian with `E|Z_k|^2 / 2 = Gd(n_k) / length` (0 where `n_k` is outside the band); the
/// right track's line is `rho(n_k) Z_k + sqrt(1 - rho^2) Z'_k` with an independent `Z'_k`.
/// Averaged over roads, any quadratic statistic of a linear response is then exactly the
/// band integral of the continuous ISO 8608 spectrum, `integral |H(n)|^2 Gd(n) dn`: the random
/// offset turns the line sum into an unbiased estimate of the integral however narrow a
/// resonance is (the paper's undamped warp mode is ~1e-4 cycle/m wide at 20 m/s, much narrower
/// than the line spacing `1 / length`). Without the offset the lines would sample a narrow
/// resonance at fixed places, biasing the ensemble mean by up to a factor of 4 at 1 km.
///
/// The road is defined for every `x`; a run that drives farther than `length` sees the comb's
/// lines again (the road repeats, phase-rotated by `2 pi u`), so choose `length` at least the
/// distance driven.
///
/// # Synthesis
///
/// Per track one complex inverse FFT of `n_grid` points puts `c(x_j) = sum_k Z_k exp(2 pi i k
/// j / n_grid)` on the grid `x_j = j dx`, `dx = length / n_grid`, and the height is
/// `Re(exp(2 pi i u j / n_grid) c(x_j mod length))`. `n_grid` is the smallest `2^a 3^b 5^c`
/// giving at least [`GRID_PER_WAVELENGTH`] points per shortest wavelength.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomRoad {
    pub spec: Iso8608,
    /// Length of the road, m (the line spacing is `1 / length`).
    pub length: f64,
}

impl RandomRoad {
    /// A road of `length` m (finite, at least `4 / n_min` so that the band's lowest octave has
    /// several lines).
    pub fn new(spec: Iso8608, length: f64) -> Result<Self> {
        let r = RandomRoad { spec, length };
        r.validate()?;
        Ok(r)
    }

    /// Checks the spec and the length (the fields are public).
    pub fn validate(&self) -> Result<()> {
        self.spec.validate()?;
        let min = 4.0 / self.spec.n_min;
        if !(self.length.is_finite() && self.length >= min) {
            return Err(Error::invalid(
                "length",
                self.length,
                format!(
                    "a finite road length >= 4 / n_min = {min:.6} m (the band starts at \
                     n_min = {} cycle/m)",
                    self.spec.n_min
                ),
            ));
        }
        let n = self.grid_len_unchecked();
        if !(n.is_finite() && n <= MAX_FFT_LEN as f64) {
            return Err(Error::invalid(
                "length",
                self.length,
                format!(
                    "a road of at most {MAX_FFT_LEN} grid points, i.e. length <= {:.6} m at \
                     n_max = {} cycle/m",
                    MAX_FFT_LEN as f64 / (GRID_PER_WAVELENGTH * self.spec.n_max),
                    self.spec.n_max
                ),
            ));
        }
        Ok(())
    }

    fn grid_len_unchecked(&self) -> f64 {
        (self.length * GRID_PER_WAVELENGTH * self.spec.n_max).ceil()
    }

    /// Line spacing `1 / length`, cycle/m.
    pub fn line_spacing(&self) -> f64 {
        1.0 / self.length
    }

    /// Range of comb indices `k` that can fall in the band for some offset `u`.
    pub fn lines(&self) -> std::ops::RangeInclusive<usize> {
        let lo = (self.spec.n_min * self.length - 0.5).floor().max(1.0) as usize;
        let hi = (self.spec.n_max * self.length + 0.5).ceil() as usize;
        lo..=hi
    }

    /// Number of grid points over the road's length.
    pub fn grid_len(&self) -> usize {
        // at least 4 points per line index so the real part never aliases (k < n_grid / 2)
        let need = (self.grid_len_unchecked() as usize).max(4 * (self.lines().end() + 1));
        smooth_at_least(need)
    }

    /// Grid spacing `length / n_grid`, m.
    pub fn grid_dx(&self) -> f64 {
        self.length / self.grid_len() as f64
    }
}

/// The spectral lines of one road: offset `u` and the complex amplitudes of both tracks for
/// the comb indices [`RandomRoad::lines`], in increasing `k`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RoadLines {
    /// Offset `u` of the comb, in [-1/2, 1/2).
    pub offset: f64,
    /// First comb index.
    pub k_first: usize,
    /// Line spacing `1 / length`, cycle/m.
    pub spacing: f64,
    /// Left-track amplitudes `Z_k`, m.
    pub left: Vec<Complex64>,
    /// Right-track amplitudes, m.
    pub right: Vec<Complex64>,
}

impl RoadLines {
    /// Wavenumber of line `i` (the `i`-th of the range), cycle/m.
    #[inline]
    pub fn wavenumber(&self, i: usize) -> f64 {
        ((self.k_first + i) as f64 + self.offset) * self.spacing
    }

    /// Both tracks' heights at `x`, m, summed line by line (slow; for tests and checks).
    pub fn height(&self, x: f64) -> (f64, f64) {
        let (mut l, mut r) = (0.0, 0.0);
        for i in 0..self.left.len() {
            let (s, c) = (2.0 * PI * self.wavenumber(i) * x).sin_cos();
            let e = Complex64::new(c, s);
            l += (self.left[i] * e).re;
            r += (self.right[i] * e).re;
        }
        (l, r)
    }
}

/// Coherency table points per line spacing (see [`Iso8608Generator`]).
const RHO_STEPS: usize = 8;

/// Reusable generator for one [`RandomRoad`]: keeps the FFT plan and the buffers, so that a
/// loop over roads allocates nothing.
pub struct Iso8608Generator {
    road: RandomRoad,
    n_grid: usize,
    dx: f64,
    fft: Arc<dyn Fft<f64>>,
    /// Coherency at `(k_table + j / RHO_STEPS) / length`, j = 0.. (see [`Self::coherency`]).
    rho: Arc<[f64]>,
    k_table: f64,
    /// FFT buffers of the left and right track.
    left: Vec<Complex64>,
    right: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl std::fmt::Debug for Iso8608Generator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Iso8608Generator")
            .field("road", &self.road)
            .field("n_grid", &self.n_grid)
            .finish()
    }
}

/// The FFT plan and coherency table of `road`, computed once per process for each road
/// definition and shared: they depend on the road alone, and cost milliseconds (the table's
/// Bessel functions, the plan of a 23,040-point FFT) that a one-road batch or each point of a
/// sweep would otherwise pay again. A short list, most recent first: a process uses a few
/// road definitions.
fn plan_of(road: &RandomRoad, k_table: f64) -> (Arc<dyn Fft<f64>>, Arc<[f64]>) {
    type Plans = Vec<(RandomRoad, Arc<dyn Fft<f64>>, Arc<[f64]>)>;
    static PLANS: std::sync::Mutex<Plans> = std::sync::Mutex::new(Vec::new());
    const KEEP: usize = 8;
    let mut plans = PLANS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, fft, rho)) = crate::memo::to_front(&mut plans, |(r, _, _)| r == road) {
        return (fft.clone(), rho.clone());
    }
    let fft = FftPlanner::new().plan_fft_inverse(road.grid_len());
    let range = road.lines();
    let points = (range.end() - range.start() + 3) * RHO_STEPS + 1;
    let rho: Arc<[f64]> = (0..points)
        .map(|j| {
            let n = (k_table + j as f64 / RHO_STEPS as f64) * road.line_spacing();
            road.spec.coherency(n).clamp(0.0, 1.0)
        })
        .collect();
    plans.insert(0, (*road, fft.clone(), rho.clone()));
    plans.truncate(KEEP);
    (fft, rho)
}

impl Iso8608Generator {
    /// A generator for `road` (validated here).
    pub fn new(road: RandomRoad) -> Result<Self> {
        road.validate()?;
        let n_grid = road.grid_len();
        let range = road.lines();
        let k_table = *range.start() as f64 - 1.0;
        let (fft, rho) = plan_of(&road, k_table);
        let scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Ok(Iso8608Generator {
            road,
            n_grid,
            dx: road.grid_dx(),
            fft,
            rho,
            k_table,
            left: Vec::new(),
            right: Vec::new(),
            scratch,
        })
    }

    /// Heap bytes of the FFT buffers.
    pub fn buffer_bytes(&self) -> usize {
        let c = self.left.capacity() + self.right.capacity() + self.scratch.capacity();
        c * std::mem::size_of::<Complex64>()
    }

    /// The road definition this generator draws from.
    pub fn road(&self) -> &RandomRoad {
        &self.road
    }

    /// The ISO 8608 spec of the road.
    pub fn spec(&self) -> &Iso8608 {
        &self.road.spec
    }

    /// Grid spacing, m.
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// The coherency at comb position `k + u`, linearly interpolated in a table of
    /// [`RHO_STEPS`] points per line spacing: the isotropic coherency's Bessel function costs
    /// ~1 us, too much for every line of every road. Its curvature scale is `1 / (2 pi B)`
    /// cycle/m (~0.1), so with spacing `1 / (8 length)` the interpolation error is
    /// below 1e-6 for roads of 1 km and more (tested).
    fn coherency(&self, comb: f64) -> f64 {
        match self.road.spec.coherence {
            Coherence::Independent => 0.0,
            Coherence::Identical => 1.0,
            Coherence::Isotropic { .. } => {
                let p = (comb - self.k_table) * RHO_STEPS as f64;
                let j = (p.floor().max(0.0) as usize).min(self.rho.len() - 2);
                let w = p - j as f64;
                self.rho[j] + w * (self.rho[j + 1] - self.rho[j])
            }
        }
    }

    /// Draws the lines of road `road_index` of master `seed` into `out` (see the module docs
    /// for the order of the draws).
    #[inline(always)]
    pub fn lines_into(&self, seed: u64, road_index: u64, out: &mut RoadLines) {
        let road = &self.road;
        let spec = &road.spec;
        let mut rng = road_rng(seed, road_index);
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        out.offset = (rng.next_u64() >> 11) as f64 * SCALE - 0.5;
        let range = road.lines();
        out.k_first = *range.start();
        out.spacing = road.line_spacing();
        out.left.clear();
        out.right.clear();
        let dn = out.spacing;
        for k in range {
            let n = (k as f64 + out.offset) * dn;
            // Both pairs are always drawn, in or out of the band, so the stream position of
            // line k never depends on the offset or the coherence.
            let (a1, b1) = (road_normal(&mut rng), road_normal(&mut rng));
            let (a2, b2) = (road_normal(&mut rng), road_normal(&mut rng));
            let amp = spec.line_amplitude(n, dn);
            let l = Complex64::new(a1, b1) * amp;
            let r = if spec.coherence == Coherence::Identical {
                l
            } else {
                let g = self.coherency(k as f64 + out.offset);
                let h = (1.0 - g * g).max(0.0).sqrt();
                l * g + Complex64::new(a2, b2) * (amp * h)
            };
            out.left.push(l);
            out.right.push(r);
        }
    }

    /// The grid indices `j_lo..=j_hi` of the points `j dx` that [`Self::synthesize_into`]
    /// puts on `[x_lo, x_hi]`: one point beyond each end.
    pub fn stretch(&self, x_lo: f64, x_hi: f64) -> Result<(i64, i64)> {
        if !(x_lo.is_finite() && x_hi.is_finite() && x_hi > x_lo) {
            return Err(Error::invalid(
                "x_hi",
                x_hi,
                format!("a finite end beyond x_lo = {x_lo} m"),
            ));
        }
        let dx = self.dx;
        let j_lo = (x_lo / dx).floor() as i64 - 1;
        let j_hi = (x_hi / dx).ceil() as i64 + 1;
        let count = (j_hi - j_lo + 1) as f64;
        if count > MAX_SAMPLES as f64 {
            return Err(Error::invalid(
                "length",
                x_hi - x_lo,
                format!("a stretch of at most {MAX_SAMPLES} grid points (dx = {dx} m)"),
            ));
        }
        Ok((j_lo, j_hi))
    }

    /// Synthesises `lines` onto the grid points `j dx` covering `[x_lo, x_hi]` (one point
    /// beyond each end, [`Self::stretch`]), into `out`.
    #[inline(always)]
    pub fn synthesize_into(
        &mut self,
        lines: &RoadLines,
        x_lo: f64,
        x_hi: f64,
        out: &mut TwoTrackProfile,
    ) -> Result<()> {
        let (j_lo, j_hi) = self.stretch(x_lo, x_hi)?;
        let dx = self.dx;
        let n = self.n_grid;
        let zero = Complex64::new(0.0, 0.0);
        let identical = self.road.spec.coherence == Coherence::Identical;
        for (buf, amps) in [
            (&mut self.left, &lines.left),
            (&mut self.right, &lines.right),
        ] {
            buf.clear();
            buf.resize(n, zero);
            for (i, z) in amps.iter().enumerate() {
                buf[lines.k_first + i] = *z;
            }
            if identical {
                break;
            }
        }
        self.fft
            .process_with_scratch(&mut self.left, &mut self.scratch);
        if !identical {
            self.fft
                .process_with_scratch(&mut self.right, &mut self.scratch);
        }
        out.x0 = j_lo as f64 * dx;
        out.dx = dx;
        out.left.clear();
        out.right.clear();
        // The comb offset is a rotation by 2 pi u j / n per grid point. The walk starts at the
        // exact point at or before j_lo, so a grid point's value never depends on where the
        // stretch asked for begins.
        let mut phases = Phases::new(2.0 * PI * lines.offset / n as f64, 1.0);
        for j in j_lo - j_lo.rem_euclid(EXACT_EVERY)..j_lo {
            phases.next(j, j as f64);
        }
        let n_i = n as i64;
        for j in j_lo..=j_hi {
            let p = phases.next(j, j as f64);
            let idx = j.rem_euclid(n_i) as usize;
            out.left.push((p * self.left[idx]).re);
            if !identical {
                out.right.push((p * self.right[idx]).re);
            }
        }
        if identical {
            out.right.extend_from_slice(&out.left);
        }
        Ok(())
    }

    /// Lines and grid of road `road_index` of master `seed` over `[x_lo, x_hi]`.
    #[inline(always)]
    pub fn generate_into(
        &mut self,
        seed: u64,
        road_index: u64,
        x_lo: f64,
        x_hi: f64,
        lines: &mut RoadLines,
        out: &mut TwoTrackProfile,
    ) -> Result<()> {
        self.lines_into(seed, road_index, lines);
        self.synthesize_into(lines, x_lo, x_hi, out)
    }

    /// [`Iso8608Generator::generate_into`] into new buffers.
    pub fn generate(
        &mut self,
        seed: u64,
        road_index: u64,
        x_lo: f64,
        x_hi: f64,
    ) -> Result<(RoadLines, TwoTrackProfile)> {
        let mut lines = RoadLines::default();
        let mut out = TwoTrackProfile::default();
        self.generate_into(seed, road_index, x_lo, x_hi, &mut lines, &mut out)?;
        Ok((lines, out))
    }
}

#[cfg(test)]
#[path = "generator_tests.rs"]
mod tests;
