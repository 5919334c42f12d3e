//! Analyses written once for every [`crate::engine::system::Hybrid`] model.
//!
//! | analysis | module |
//! |---|---|
//! | stroboscopic map `P` and its Jacobian, periodicity | [`section`] |
//! | all Lyapunov exponents (QR on the exact tangent maps) | [`lyapunov`] |
//! | periodic orbits `P^n(x) = x` by Newton, Floquet multipliers | [`orbit`] |
//! | pseudo-arclength continuation in any parameter by name; folds, doublings, Neimark-Sacker, grazings; branch switching | [`continuation`] |
//! | regime labels (bobbing, P-n, chaotic, airborne), kept-period runs with exact extremes and admissibility | [`classify`] |
//! | bifurcation sweeps in any parameter by name: directions in parallel, continued initial conditions, the automatic transient, transitions | [`sweep`] |
//! | regime maps over two parameters by name, shards and merge, basins of attraction | [`map`] |
//! | grids of values `from:to:n`, size limits | [`grid`] |
//! | runs: events, per-period statistics, dense samples, summary | [`simulate`] |

pub mod classify;
pub mod continuation;
pub mod crisis;
pub mod grid;
pub mod lyapunov;
pub mod map;
pub mod orbit;
pub use crate::engine::section;
pub mod simulate;
pub mod sweep;

/// A parameter's SI view, where the model has one (a scenario's `omega` as `rate_hz`): the SI
/// name that reports give beside the model's own, and the SI value of a model value (`None`
/// where there is none). Reports of every model take it; the paper's non-dimensional model
/// passes none.
pub struct SiView<'a> {
    /// The SI name (a docs/conventions.md column name, e.g. `rate_hz`).
    pub name: &'a str,
    /// The SI value of a model value of the parameter.
    pub value: &'a dyn Fn(f64) -> Option<f64>,
}
