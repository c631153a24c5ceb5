//! Random road profiles after ISO 8608 (wavenumber domain), for two wheel tracks.
//!
//! # Model
//!
//! The one-sided displacement PSD of each track is
//!
//! ```text
//! Gd(n) = Gd(n0) * (n / n0)^(-w)   for n_min <= n <= n_max,   0 otherwise,
//! ```
//!
//! with `n` the spatial frequency in cycle/m, `n0 = 0.1` cycle/m, the waviness `w`
//! (ISO default 2) and `Gd(n0)` the geometric mean of the road class (A: 16e-6 m^3,
//! multiplied by 4 per class up to H: 262144e-6 m^3). "One-sided" means that the
//! variance of a profile is `integral_{n_min}^{n_max} Gd(n) dn`. The default band is the
//! ISO band `[0.011, 2.83]` cycle/m.
//!
//! The left and right tracks have that PSD each and are [`Coherence::Independent`],
//! [`Coherence::Identical`], or correlated as two parallel tracks of an isotropic surface
//! ([`Coherence::Isotropic`], see there for the formula and its source).
//!
//! # Roads
//!
//! A [`RandomRoad`] (spec plus road length) is a comb of spectral lines with Gaussian
//! amplitudes and one random offset per road (see there): its samples are stationary Gaussian
//! processes whose ensemble statistics equal those of the continuous spectrum exactly. It is
//! synthesised by FFT onto a grid that depends only on the road ([`RandomRoad::grid_dx`]); the
//! car sees the grid's linear interpolant ([`interpolation_gain`]).
//!
//! # Random numbers
//!
//! Each road has its own ChaCha8 generator (`rand_chacha::ChaCha8Rng`): its 32-byte key is
//! four successive outputs of SplitMix64 started at the master `seed` (little-endian), its
//! stream id (the 64-bit nonce) is `road_index`, its word position 0. The first 64-bit output
//! gives the comb offset `u = (m >> 11) 2^-53 - 1/2`. Standard normal numbers come from the
//! 256-layer ziggurat of `rand_distr` 0.5 (`StandardNormal` for `f64`: one 64-bit output per
//! draw, its low 8 bits the layer and its top 52 the uniform; more outputs only for the few
//! draws outside a layer's inner box), the real then the imaginary part of each complex
//! amplitude. For every comb index, in increasing `k`, the left amplitude is drawn first,
//! then the independent one that the right track mixes in (both are always drawn, whatever
//! the coherence or the band). A road therefore depends only on `(seed, road_index)` and the
//! [`RandomRoad`], never on which roads were generated before, on which thread, or on the car
//! that drives it. Results are bit-identical across calls and threads of one build on one
//! machine (the FFT algorithm rustfft picks may depend on the CPU's SIMD support, so other
//! machines may differ in the last bits).
//!
//! # Files
//!
//! One file per piece: [`spec`] (classes, PSD, band), [`coherency`] (how the right track
//! relates to the left), [`special`] (Gamma, Bessel K, sinc), [`generator`] (the line comb
//! [`RandomRoad`], its [`RoadLines`] and the FFT [`Iso8608Generator`] onto the road grid),
//! `rng` (the random-number contract above), [`profile`] (the synthesised grid the car
//! drives) and [`kept`] (the roads small batches keep for the next call that drives them).
//! Everything public is re-exported here.

pub mod coherency;
pub mod generator;
pub mod kept;
pub mod profile;
pub(crate) mod rng;
pub mod spec;
pub mod special;

pub use coherency::Coherence;
pub use generator::{
    interpolation_gain, Iso8608Generator, RandomRoad, RoadLines, DEFAULT_ROAD_LENGTH,
    GRID_PER_WAVELENGTH, MAX_FFT_LEN, MAX_SAMPLES,
};
pub use profile::TwoTrackProfile;
pub(crate) use rng::{chacha_for, normal_pair};
pub use spec::{Iso8608, RoadClass, DEFAULT_N_MAX, DEFAULT_N_MIN, DEFAULT_WAVINESS, N0};
pub use special::sinc;
pub(crate) use special::{exp_i, Phases};
