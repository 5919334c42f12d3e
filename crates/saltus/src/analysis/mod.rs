//! Analyses written once for every [`crate::system::Hybrid`] model.
//!
//! | analysis | module |
//! |---|---|
//! | stroboscopic map `P` and its Jacobian, periodicity | [`section`] |
//! | all Lyapunov exponents (QR on the exact tangent maps) | [`lyapunov`] |
//! | periodic orbits `P^n(x) = x` by Newton, Floquet multipliers | [`orbit`] |
//! | pseudo-arclength continuation in any parameter by name; folds, doublings, Neimark-Sacker, grazings; branch switching | [`continuation`] |

pub mod continuation;
pub mod lyapunov;
pub mod orbit;
pub mod section;
