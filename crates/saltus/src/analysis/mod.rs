//! Analyses written once for every [`crate::system::Hybrid`] model.
//!
//! | analysis | module |
//! |---|---|
//! | stroboscopic map `P` and its Jacobian, periodicity | [`section`] |
//! | all Lyapunov exponents (QR on the exact tangent maps) | [`lyapunov`] |
//! | runs: events, per-period statistics, dense samples, summary | [`simulate`] |

pub mod lyapunov;
pub mod section;
pub mod simulate;
