//! Analyses written once for every [`crate::system::Hybrid`] model.
//!
//! | analysis | module |
//! |---|---|
//! | stroboscopic map `P` and its Jacobian, periodicity | [`section`] |

pub mod section;
