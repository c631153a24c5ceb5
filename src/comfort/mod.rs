//! Ride-comfort metrics after ISO 2631-1 (whole-body vibration), with the frequency weightings
//! of its Annex A as parameterised in ISO 8041.
//!
//! The pieces, in the order a user meets them:
//!
//! * [`Weighting`]: the analog weightings `Wk` (vertical, seat), `Wd` (horizontal, seat), `We`
//!   (rotational, seat) and `Wf` (vertical, motion sickness) as exact transfer functions.
//! * [`WeightingFilter`]: a streaming digital realisation of one weighting for a fixed sample
//!   interval, a cascade of second-order sections in direct form II transposed.
//! * [`VibrationStats`]: a streaming accumulator over an already weighted signal that yields
//!   [`ComfortMetrics`] (r.m.s., VDV, MTVV, crest factor, peak, MSDV).
//! * [`metrics_of_signal`]: the offline path (weight, then accumulate) for measured records.
//! * [`vibration_total_value`] and [`comfort_reaction`]: combining axes and the Annex C verbal
//!   scale.
//!
//! All quantities are SI: accelerations in m/s^2 (rotational ones in rad/s^2 before the `k`
//! factor), time in s, frequency in Hz.
//!
//! One file per concept: [`weighting`] (the analog transfer functions), [`filter`] (their
//! digital realisation), [`stats`] (the streamed metrics of a weighted record) and [`scale`]
//! (combining axes, the verbal scale), [`stationary`] (a filter's state under a sum of
//! sinusoids, for runs that start stationary). Everything a user needs is re-exported here.

pub mod filter;
pub mod scale;
pub mod stationary;
pub mod stats;
pub mod weighting;

pub use filter::{LaneFilter, WeightingFilter};
pub use scale::{
    comfort_band, comfort_reaction, vibration_total_value, COMFORT_BAND_EDGES, COMFORT_LABELS,
    K_PITCH, K_ROLL, K_YAW,
};
pub use stats::{metrics_of_signal, ComfortMetrics, LaneVibrationStats, VibrationStats};
pub use weighting::Weighting;
