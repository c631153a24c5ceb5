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
use super::rng::{road_rng, PolarNormals};
use super::spec::Iso8608;
use super::special::sinc;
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
        let mut normals = PolarNormals::new(&mut rng);
        for k in range {
            let n = (k as f64 + out.offset) * dn;
            // Both pairs are always drawn, in or out of the band, so the stream position of
            // line k never depends on the offset or the coherence.
            let (a1, b1) = normals.pair();
            let (a2, b2) = normals.pair();
            let amp = (spec.psd(n) * dn).sqrt();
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
        // The comb offset is a rotation by 2 pi u j / n per grid point, recomputed exactly every
        // 64 points so that the recurrence's rounding never accumulates.
        let step = 2.0 * PI * lines.offset / n as f64;
        let (s1, c1) = step.sin_cos();
        let rot = Complex64::new(c1, s1);
        // Blocks start at multiples of 64 in j, so a grid point's value never depends on
        // where the stretch asked for begins.
        let exact = |j: i64| {
            let (s, c) = (step * j as f64).sin_cos();
            Complex64::new(c, s)
        };
        let mut p = exact(j_lo - j_lo.rem_euclid(64));
        for _ in 0..j_lo.rem_euclid(64) {
            p *= rot;
        }
        let n_i = n as i64;
        for j in j_lo..=j_hi {
            if j > j_lo {
                p = if j.rem_euclid(64) == 0 {
                    exact(j)
                } else {
                    p * rot
                };
            }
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
mod tests {
    use super::*;
    use crate::road::iso8608::coherency::isotropic_coherency;
    use crate::road::iso8608::spec::RoadClass;

    // ---------- small Welch estimator (Hann window, 50 % overlap), independent of the
    // generator: only rustfft's forward transform is shared.
    struct Welch {
        seg: usize,
        dx: f64,
        window: Vec<f64>,
        fft: Arc<dyn Fft<f64>>,
        sll: Vec<f64>,
        srr: Vec<f64>,
        slr: Vec<Complex64>,
        count: usize,
    }

    impl Welch {
        fn new(seg: usize, dx: f64) -> Self {
            let window = (0..seg)
                .map(|j| 0.5 - 0.5 * (2.0 * PI * j as f64 / seg as f64).cos())
                .collect();
            let fft = FftPlanner::new().plan_fft_forward(seg);
            Welch {
                seg,
                dx,
                window,
                fft,
                sll: vec![0.0; seg / 2 + 1],
                srr: vec![0.0; seg / 2 + 1],
                slr: vec![Complex64::new(0.0, 0.0); seg / 2 + 1],
                count: 0,
            }
        }

        fn add(&mut self, left: &[f64], right: &[f64]) {
            let mut a = vec![Complex64::new(0.0, 0.0); self.seg];
            let mut b = vec![Complex64::new(0.0, 0.0); self.seg];
            let mut start = 0;
            while start + self.seg <= left.len() {
                for j in 0..self.seg {
                    a[j] = Complex64::new(left[start + j] * self.window[j], 0.0);
                    b[j] = Complex64::new(right[start + j] * self.window[j], 0.0);
                }
                self.fft.process(&mut a);
                self.fft.process(&mut b);
                for k in 0..=self.seg / 2 {
                    self.sll[k] += a[k].norm_sqr();
                    self.srr[k] += b[k].norm_sqr();
                    self.slr[k] += a[k] * b[k].conj();
                }
                self.count += 1;
                start += self.seg / 2;
            }
        }

        fn freq(&self, k: usize) -> f64 {
            k as f64 / (self.seg as f64 * self.dx)
        }

        /// One-sided PSD scale: 2 dx / (sum w^2) per segment.
        fn scale(&self) -> f64 {
            let u: f64 = self.window.iter().map(|w| w * w).sum();
            2.0 * self.dx / (u * self.count as f64)
        }

        /// Bin index nearest to n.
        fn bin(&self, n: f64) -> usize {
            (n * self.seg as f64 * self.dx).round() as usize
        }

        /// Mean over bins k-h..=k+h of (PSD estimate / model(n_k)), left and right.
        fn ratio_around(&self, n: f64, h: usize, model: impl Fn(f64) -> f64) -> (f64, f64) {
            let k = self.bin(n);
            let s = self.scale();
            let (mut l, mut r) = (0.0, 0.0);
            for j in k - h..=k + h {
                let g = model(self.freq(j));
                l += self.sll[j] * s / g;
                r += self.srr[j] * s / g;
            }
            let m = (2 * h + 1) as f64;
            (l / m, r / m)
        }

        /// (PSD left, PSD right, cross) averaged over bins k-h..=k+h.
        fn around(&self, n: f64, h: usize) -> (f64, f64, Complex64) {
            let k = self.bin(n);
            let s = self.scale();
            let (mut l, mut r, mut c) = (0.0, 0.0, Complex64::new(0.0, 0.0));
            for j in k - h..=k + h {
                l += self.sll[j];
                r += self.srr[j];
                c += self.slr[j];
            }
            let m = (2 * h + 1) as f64;
            (l * s / m, r * s / m, c * (s / m))
        }
    }

    fn log_points(a: f64, b: f64, count: usize) -> Vec<f64> {
        (0..count)
            .map(|i| a * (b / a).powf(i as f64 / (count - 1) as f64))
            .collect()
    }

    /// Welch estimate over `roads` roads of `length` m, each synthesised over its whole length
    /// on its own grid.
    fn welch_roads(spec: Iso8608, seed: u64, roads: u64, length: f64) -> Welch {
        let mut gen = Iso8608Generator::new(RandomRoad::new(spec, length).unwrap()).unwrap();
        let mut w = Welch::new(8192, gen.dx());
        let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
        for r in 0..roads {
            gen.generate_into(seed, r, 0.0, length, &mut lines, &mut p)
                .unwrap();
            w.add(&p.left, &p.right);
        }
        w
    }

    #[test]
    fn welch_psd_matches_gd_in_band_and_zero_outside() {
        // Welch (Hann, 8192-sample segments = ~360 m, 50 % overlap) over 80 roads of
        // 4000 m at the road grid (dx ~ 0.044 m): ~21 segments per road, ~1700 averages, each check point the
        // mean of estimate/Gd(n_k) over 5 adjacent bins; relative standard error ~2 %. Versus the
        // analytic Gd(n), tolerance +-10 %, both tracks, 12 log-spaced points in
        // [2 n_min, 0.8 n_max]. Out of band (n in [3.5, 9] cycle/m, below Nyquist ~11):
        // estimate < 1e-4 Gd(n_max).
        let spec = Iso8608::iso(RoadClass::D, Coherence::Independent).unwrap();
        let w = welch_roads(spec, 11, 80, 4000.0);
        for n in log_points(2.0 * spec.n_min, 0.8 * spec.n_max, 12) {
            let (l, r) = w.ratio_around(n, 2, |f| spec.psd(f));
            assert!((l - 1.0).abs() < 0.10, "left n={n} ratio {l}");
            assert!((r - 1.0).abs() < 0.10, "right n={n} ratio {r}");
        }
        let edge = spec.psd(spec.n_max);
        for n in [3.5, 5.0, 7.0, 9.0] {
            let (l, r, _) = w.around(n, 2);
            assert!(l < 1e-4 * edge && r < 1e-4 * edge, "n={n}: {l} {r}");
        }
    }

    #[test]
    fn welch_psd_narrow_band_and_waviness() {
        // Band [0.05, 1] cycle/m, w = 3, class B; 80 roads of 4000 m on their grid (each road
        // holds ~4 lines per Welch bin, so roads, not segments, set the error: ~2.5 %).
        // In band (0.08..0.8): +-10 %; below the band (0.01, 0.02) and above (1.5..3.5, the
        // grid of n_max = 1 has its Nyquist at 4):
        // < 1e-3 of Gd at the nearest band edge.
        let spec = Iso8608::new(RoadClass::B, 3.0, 0.05, 1.0, Coherence::Identical).unwrap();
        let w = welch_roads(spec, 3, 80, 4000.0);
        for n in log_points(0.08, 0.8, 8) {
            let (l, _, _) = w.around(n, 2);
            assert!(
                (l / spec.psd(n) - 1.0).abs() < 0.10,
                "n={n} {}",
                l / spec.psd(n)
            );
        }
        for n in [0.01, 0.02] {
            let (l, _, _) = w.around(n, 1);
            assert!(l < 1e-3 * spec.psd(spec.n_min), "n={n}: {l}");
        }
        for n in [1.5, 2.5, 3.5] {
            let (l, _, _) = w.around(n, 2);
            assert!(l < 1e-3 * spec.psd(spec.n_max), "n={n}: {l}");
        }
    }

    #[test]
    fn variance_matches_class_table() {
        // Mean square of both tracks, averaged over 40 roads of 4000 m on their grid, per
        // class B, C, D (separate seeds), compared with the table value of the class times
        // n0^2 (1/n_min - 1/n_max) (w = 2 integral, written out here). Per-road relative
        // spread is ~9 % (low-wavenumber dominated), so the mean of 80 tracks has ~1.5 %
        // standard error (the test also checks 4 standard errors < tolerance); tolerance 6 %.
        // Hence B : C : D variances are 1 : 4 : 16 within that tolerance.
        let table = [
            (RoadClass::B, 64e-6),
            (RoadClass::C, 256e-6),
            (RoadClass::D, 1024e-6),
        ];
        let mut means = Vec::new();
        for (i, (class, gd)) in table.iter().enumerate() {
            let expected = gd * 0.1 * 0.1 * (1.0 / 0.011 - 1.0 / 2.83);
            let spec = Iso8608::iso(*class, Coherence::Independent).unwrap();
            let mut gen = Iso8608Generator::new(RandomRoad::new(spec, 4000.0).unwrap()).unwrap();
            let mut ms = Vec::new();
            for r in 0..40 {
                let (_, p) = gen.generate(1000 + i as u64, r, 0.0, 4000.0).unwrap();
                for t in [&p.left, &p.right] {
                    ms.push(t.iter().map(|h| h * h).sum::<f64>() / t.len() as f64);
                }
            }
            let m = ms.iter().sum::<f64>() / ms.len() as f64;
            let sd =
                (ms.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (ms.len() - 1) as f64).sqrt();
            let se = sd / (ms.len() as f64).sqrt() / expected;
            assert!(
                4.0 * se < 0.06,
                "standard error {se} too large for the tolerance"
            );
            assert!(
                (m / expected - 1.0).abs() < 0.06,
                "{class:?}: {m} vs {expected}"
            );
            means.push(m);
        }
        assert!((means[1] / means[0] / 4.0 - 1.0).abs() < 0.12);
        assert!((means[2] / means[1] / 4.0 - 1.0).abs() < 0.12);
    }

    #[test]
    fn coherence_of_the_pair() {
        // Welch cross-spectrum over 40 roads of 4000 m (road grid, ~840 segments, 3-bin
        // averages). Isotropic, B = 1.5 m, w = 2: estimated coherency Re(S_LR)/sqrt(S_LL
        // S_RR) vs z K1(z) and magnitude-squared coherence vs (z K1(z))^2, at 8 log-spaced
        // points in [0.02, 0.4] cycle/m (gamma^2 from ~0.9 to ~0.01); tolerance 0.05
        // absolute (estimator standard deviation ~0.01). Independent: gamma^2 < 0.02 (bias
        // ~1/averages). Identical: gamma^2 > 0.9999.
        let iso = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.5 }).unwrap();
        let w = welch_roads(iso, 21, 40, 4000.0);
        for n in log_points(0.02, 0.4, 8) {
            let z = 2.0 * PI * n * 1.5;
            let rho = isotropic_coherency(1.0, z);
            let (l, r, c) = w.around(n, 1);
            let est_rho = c.re / (l * r).sqrt();
            let est_msc = c.norm_sqr() / (l * r);
            assert!(
                (est_rho - rho).abs() < 0.05,
                "n={n}: rho {est_rho} vs {rho}"
            );
            assert!(
                (est_msc - rho * rho).abs() < 0.05,
                "n={n}: msc {est_msc} vs {}",
                rho * rho
            );
        }
        let ind = Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap();
        let w = welch_roads(ind, 22, 20, 4000.0);
        for n in log_points(0.02, 2.0, 10) {
            let (l, r, c) = w.around(n, 1);
            assert!(c.norm_sqr() / (l * r) < 0.02, "independent n={n}");
        }
        let same = Iso8608::iso(RoadClass::C, Coherence::Identical).unwrap();
        let mut gen = Iso8608Generator::new(RandomRoad::new(same, 500.0).unwrap()).unwrap();
        let (_, p) = gen.generate(5, 0, 0.0, 500.0).unwrap();
        assert_eq!(p.left, p.right);
        assert!(p.left.iter().any(|&h| h != 0.0));
        let w = welch_roads(same, 23, 5, 4000.0);
        for n in log_points(0.02, 2.0, 10) {
            let (l, r, c) = w.around(n, 1);
            assert!(c.norm_sqr() / (l * r) > 0.9999, "identical n={n}");
        }
    }

    #[test]
    fn gaussian_coefficients_not_random_phase() {
        // A band [0.1, 0.2] cycle/m on a 40 m road holds exactly 4 lines whatever the offset.
        // With complex Gaussian amplitudes (Rayleigh moduli) h(x) is Gaussian: kurtosis 3 (a
        // scale mixture over the offset adds ~0.01); a random-phase cosine sum of 4 fixed
        // amplitudes would give ~2.6. 4000 roads x 2 tracks: kurtosis standard error ~0.055,
        // tolerance 0.2. Also E[h^2] = band integral of Gd, written out for w = 2 (relative
        // standard error ~2.2 %), tolerance 8 %.
        let spec = Iso8608::new(RoadClass::C, 2.0, 0.1, 0.2, Coherence::Independent).unwrap();
        let road = RandomRoad::new(spec, 40.0).unwrap();
        let gen = Iso8608Generator::new(road).unwrap();
        let mut lines = RoadLines::default();
        let (mut s2, mut s4, mut cnt) = (0.0, 0.0, 0.0);
        for r in 0..4000 {
            gen.lines_into(9, r, &mut lines);
            let in_band = (0..lines.left.len())
                .filter(|&i| spec.psd(lines.wavenumber(i)) > 0.0)
                .count();
            assert!((4..=5).contains(&in_band), "{in_band} lines in band");
            let (l, rr) = lines.height(3.7);
            for h in [l, rr] {
                s2 += h * h;
                s4 += h.powi(4);
                cnt += 1.0;
            }
        }
        let m2 = s2 / cnt;
        let kurt = (s4 / cnt) / (m2 * m2);
        assert!((kurt - 3.0).abs() < 0.2, "kurtosis {kurt}");
        let expected = 256e-6 * 0.1 * 0.1 * (1.0 / 0.1 - 1.0 / 0.2);
        assert!((m2 / expected - 1.0).abs() < 0.08, "{m2} vs {expected}");
    }

    #[test]
    fn grid_is_the_line_sum() {
        // The FFT grid against the lines summed one by one at the grid points (an independent
        // evaluation of the same definition), for a coherent pair and for identical tracks:
        // agreement to 1e-12 of the road's RMS, at negative x and past the road's length too.
        for coherence in [
            Coherence::Isotropic { track_width: 1.5 },
            Coherence::Identical,
        ] {
            let spec = Iso8608::iso(RoadClass::D, coherence).unwrap();
            let road = RandomRoad::new(spec, 400.0).unwrap();
            let mut gen = Iso8608Generator::new(road).unwrap();
            let (lines, p) = gen.generate(3, 7, -30.0, 430.0).unwrap();
            let rms = spec.variance().sqrt();
            for j in (0..p.len()).step_by(997) {
                let x = p.x0 + j as f64 * p.dx;
                let (l, r) = lines.height(x);
                assert!((p.left[j] - l).abs() < 1e-12 * rms, "x={x}");
                assert!((p.right[j] - r).abs() < 1e-12 * rms, "x={x}");
            }
            if coherence == Coherence::Identical {
                assert_eq!(p.left, p.right);
            }
        }
    }

    #[test]
    fn coherency_table_matches_the_formula() {
        // The generator's interpolated coherency against the closed form at random comb
        // positions of a 1 km road: 1e-6 absolute.
        let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.2 }).unwrap();
        let road = RandomRoad::new(spec, 1000.0).unwrap();
        let gen = Iso8608Generator::new(road).unwrap();
        let range = road.lines();
        let mut rng = road_rng(1, 2);
        for _ in 0..2000 {
            let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            let comb = *range.start() as f64 + u * (range.end() - range.start()) as f64;
            let exact = spec.coherency(comb / 1000.0);
            assert!((gen.coherency(comb) - exact).abs() < 1e-6, "comb {comb}");
        }
    }

    #[test]
    fn interpolation_gain_matches_phase_averaged_interpolant() {
        // The PSD factor against the mean square of the linear interpolant of a unit sinusoid
        // sampled on a grid dx, averaged over many positions and phases (written out here):
        // in-band power sinc^4 plus images; for n dx <= 1/8 the images add < 1e-3.
        let dx = 0.05;
        for n in [0.1, 0.8, 2.5] {
            let (mut ms, mut count) = (0.0, 0.0);
            for ph in 0..16 {
                let phi = ph as f64 * 0.39;
                for m in 0..20000 {
                    let x = m as f64 * 0.0123457;
                    let i = (x / dx).floor();
                    let w = x / dx - i;
                    let f = |j: f64| (2.0 * PI * n * j * dx + phi).cos();
                    let v = f(i) * (1.0 - w) + f(i + 1.0) * w;
                    ms += v * v;
                    count += 1.0;
                }
            }
            let ratio = (ms / count) / 0.5;
            let g = interpolation_gain(n, dx);
            assert!(
                ratio >= g - 2e-3 && ratio - g < 2e-3,
                "n={n}: {ratio} vs {g}"
            );
        }
    }

    #[test]
    fn determinism_and_independence_of_roads() {
        let spec = Iso8608::iso(RoadClass::D, Coherence::Isotropic { track_width: 1.6 }).unwrap();
        let road = RandomRoad::new(spec, 1000.0).unwrap();
        let bits = |p: &TwoTrackProfile| -> Vec<u64> {
            p.left.iter().chain(&p.right).map(|v| v.to_bits()).collect()
        };
        let generate = move |seed, idx, lo, hi| {
            Iso8608Generator::new(road)
                .unwrap()
                .generate(seed, idx, lo, hi)
                .unwrap()
                .1
        };
        let a = generate(42, 5, 0.0, 203.1);
        assert_eq!(bits(&a), bits(&generate(42, 5, 0.0, 203.1)));
        // Road 5 after roads 0..4 on the same generator.
        let mut gen = Iso8608Generator::new(road).unwrap();
        let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
        for r in 0..5 {
            gen.generate_into(42, r, 0.0, 203.1, &mut lines, &mut p)
                .unwrap();
            assert_ne!(bits(&p), bits(&a));
        }
        gen.generate_into(42, 5, 0.0, 203.1, &mut lines, &mut p)
            .unwrap();
        assert_eq!(bits(&p), bits(&a));
        // Other seed differs; another stretch of the same road has the same grid values, bit
        // for bit, where the two overlap.
        assert_ne!(bits(&generate(43, 5, 0.0, 203.1)), bits(&a));
        let d = generate(42, 5, 100.0, 603.1);
        let shift = ((d.x0 - a.x0) / a.dx).round() as usize;
        assert_eq!(d.dx, a.dx);
        for j in 0..a.len() - shift {
            assert_eq!(a.left[j + shift].to_bits(), d.left[j].to_bits(), "j={j}");
            assert_eq!(a.right[j + shift].to_bits(), d.right[j].to_bits(), "j={j}");
        }
        // Threads.
        let handles: Vec<_> = (0..2)
            .map(|_| std::thread::spawn(move || generate(42, 5, 0.0, 203.1)))
            .collect();
        for h in handles {
            assert_eq!(bits(&h.join().unwrap()), bits(&a));
        }
    }

    #[test]
    fn bad_roads_are_errors() {
        let ind = Coherence::Independent;
        let spec = Iso8608::iso(RoadClass::A, ind).unwrap();
        let rname = |r: Result<RandomRoad>| match r {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(rname(RandomRoad::new(spec, 300.0)), "length"); // < 4 / n_min = 364 m
        assert_eq!(rname(RandomRoad::new(spec, f64::NAN)), "length");
        assert_eq!(rname(RandomRoad::new(spec, f64::INFINITY)), "length");
        assert_eq!(rname(RandomRoad::new(spec, 1e9)), "length"); // grid too large
                                                                 // Tiny n_min needs a road longer than the grid allows.
        let tiny = Iso8608::new(RoadClass::A, 2.0, 1e-9, 2.83, ind).unwrap();
        assert_eq!(rname(RandomRoad::new(tiny, 4e9)), "length");
        // Public fields are re-validated.
        let mut broken = RandomRoad::new(spec, 1000.0).unwrap();
        broken.spec.waviness = f64::NAN;
        assert_eq!(
            match Iso8608Generator::new(broken) {
                Err(Error::InvalidParameter { name, .. }) => name,
                other => panic!("{other:?}"),
            },
            "waviness"
        );
        let mut gen = Iso8608Generator::new(RandomRoad::new(spec, 1000.0).unwrap()).unwrap();
        for (lo, hi) in [
            (0.0, 0.0),
            (5.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            match gen.generate(0, 0, lo, hi) {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "x_hi"),
                other => panic!("{other:?}"),
            }
        }
        // The smallest accepted road length works.
        assert!(RandomRoad::new(spec, 4.0 / spec.n_min).is_ok());
    }

    #[test]
    fn grid_sizes_are_smooth_and_fine_enough() {
        // Compared with a brute-force search for the smallest 2^a 3^b 5^c >= n.
        let brute = |n: usize| {
            (n..)
                .find(|&m| {
                    let mut r = m;
                    for p in [2, 3, 5] {
                        while r % p == 0 {
                            r /= p;
                        }
                    }
                    r == 1
                })
                .unwrap()
        };
        for n in [1, 7, 22_640, 90_560, 100_001, 1 << 20] {
            assert_eq!(smooth_at_least(n), brute(n), "n={n}");
        }
        let road = RandomRoad::new(
            Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap(),
            1000.0,
        )
        .unwrap();
        assert!(road.grid_dx() <= 1.0 / (GRID_PER_WAVELENGTH * 2.83));
        assert!(road.grid_len() >= 4 * (road.lines().end() + 1));
    }

    #[test]
    #[ignore = "timing; run with --ignored --nocapture in release"]
    fn time_per_road() {
        let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.5 }).unwrap();
        let mut gen =
            Iso8608Generator::new(RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap()).unwrap();
        let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
        let roads = 2000;
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for r in 0..roads {
            gen.generate_into(1, r, -3.2, 220.1, &mut lines, &mut p)
                .unwrap();
            acc += p.left[100];
        }
        let per = t.elapsed().as_secs_f64() / roads as f64;
        println!(
            "{} samples of {} grid points, {} lines: {:.3} ms per road (acc {acc:e})",
            p.len(),
            gen.road().grid_len(),
            lines.left.len(),
            per * 1e3,
        );
    }
}
