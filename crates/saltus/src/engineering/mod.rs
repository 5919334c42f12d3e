//! The engineering layer: what a structural engineer asks of the models and analyses below, in
//! SI units.
//!
//! | module | what |
//! |---|---|
//! | [`units`] | seconds, metres, newtons: the SI scale of a model (`SiScale`, `Units`) |
//! | [`scenario`] | scenario files in SI units, turned into the coupled model |
//! | [`crowd`] | crowds of individuals: distributions and a seed, expanded into people |
//! | [`typical`] | the literature's typical values, and the warnings for values outside them |
//! | [`jumping`] | jumping load factors (DLFs), the half-sine closed form, drop-out, calibration |
//! | [`vibration`] | serviceability: Wb/Wk weighting, running RMS, VDV, peaks |
//! | [`modes`] | several structural modes: inline or from a CSV file, the points assessed |
//! | [`assess`] | the assessment: occupied modes, vibration, DLFs, limit checks, sweeps |
//! | [`modal_sweep`] | the assessment of several modes (or a crowd on the crowd engine) along a parameter |
//! | [`study`] | the resonance study: stable jumping near the structure's frequency |
//!
//! It depends on the engine, the models and the analyses, never the other way round (the
//! layering test, `tests/layers.rs`).

pub mod assess;
pub mod crowd;
pub mod identity;
pub mod jumping;
pub mod modal_sweep;
pub mod modes;
pub mod scenario;
pub mod study;
pub mod typical;
pub mod units;
pub mod vibration;
