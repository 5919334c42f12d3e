//! # saltus
//!
//! Exact simulation and analysis of a person jumping on a vibrating structure: the model of
//! N.A. Alexander, J.H.G. Macdonald and A.R. Champneys (2017), "Numerical investigation of a
//! simple model of human jumping on an oscillating structure", Procedia Engineering 199.
//!
//! The person is a mass-spring-damper on a floor moving as `u0 = eta cos(Omega tau)`. In relative
//! coordinates `z = u1 - u0`, with `h = 2 gamma z' + z` and `f = min(0, h)`:
//!
//! ```text
//! contact (h <= 0):  z'' + 2 gamma z' + z = -1 + eta Omega^2 cos(Omega tau)
//! flight  (h >  0):  z''                  = -1 + eta Omega^2 cos(Omega tau)
//! ```
//!
//! Each phase is solved in closed form ([`flow`]), events are located by a rigorous exclusion
//! argument that never misses a crossing ([`events`]), and the two are strung together by the
//! [`propagate::Propagator`], which also carries the exact Jacobian of the flow.
//!
//! | concept | module |
//! |---|---|
//! | parameters, equations, switching function | [`model`] |
//! | closed-form phase flows, state-transition matrices | [`flow`] |
//! | take-off / touch-down location | [`events`] |
//! | hybrid propagation, observers | [`propagate`] |
//! | stroboscopic section points, periodicity | [`poincare`] |
//! | periodic orbits, Floquet multipliers, period doublings (the paper's record) | [`models::jumper_floor::orbit`] |
//! | pseudo-arclength continuation, bifurcation location, the cascade (the paper's record) | [`models::jumper_floor::continuation`] |
//! | runs: statistics, dense samples | [`simulate`] |
//! | Lyapunov exponents | [`lyapunov`] |
//! | regime labels; bifurcation sweeps; parameter-plane regime maps, shards, basins of attraction (the paper's records: [`models::jumper_floor::sweep`], [`models::jumper_floor::map`]) | [`analysis`] |
//! | boundary crises from escape-time statistics, hysteresis | [`crisis`] |
//! | figures (PNG, SVG; feature `plot`, on by default) | `plot` |
//! | bobbing steady state, grazing amplitude | [`bobbing`] |
//! | seconds, metres, newtons | [`units`] |
//! | vibration serviceability: Wb/Wk weighting, running RMS, VDV, peak | [`vibration`] |
//! | adversarial near-grazing trajectories | [`adversarial`] |
//! | **any piecewise-linear model:** the `Hybrid` and `ModeFlow` traits, parameters by name | [`system`] |
//! | the exact n-D mode flow (free chains, modal clusters, harmonic particular solutions) | [`linear`] |
//! | the generic propagator over several switching surfaces | [`hybrid`] |
//! | the models: the paper's, and crowds coupled to a structural mode | [`models`] |
//! | section, orbits, continuation, Lyapunov spectrum, sweeps, maps, basins for any model | [`analysis`] |
//! | scenario files in SI units | [`scenario`] |
//! | jumping load factors (DLFs), half-sine closed form, drop-out ratio, actuator calibration | [`jumping`] |
//! | the engineer's assessment: occupied modes, vibration (Wb, Wk, 1-s RMS, VDV), DLFs and drop-out, limit checks, sweeps | [`assess`] |
//! | the resonance study: stable jumping near the structure's frequency, by continuation (report: feature `plot`) | [`study`] |
//!
//! The coupled model (MODEL.md, "A structure that responds") through the same analyses:
//!
//! ```
//! use saltus::analysis::section::map_n;
//! use saltus::models::jumper_structure::{JumperStructure, demo_crowd};
//! use saltus::system::Hybrid;
//! let sys = JumperStructure::new(demo_crowd(1, 1.5))?;       // one group jumping at Omega = 2/3
//! let image = map_n(&sys, 0.0, &sys.rest_state(), 10, true)?; // P^10 and its exact Jacobian
//! let det = image.jacobian.unwrap().determinant();
//! assert!((det.ln() - image.log_det).abs() < 1e-9);          // Liouville
//! # Ok::<(), saltus::Error>(())
//! ```
//!
//! ```
//! use saltus::{model::{Params, State}, simulate::{simulate, RunConfig}};
//! let params = Params::new(0.1, 0.9, 1.0)?;
//! let run = simulate(params, State::at_rest(0.0), &RunConfig::default())?;
//! assert_eq!(run.summary.period, 1); // period-1 jumping
//! # Ok::<(), saltus::Error>(())
//! ```

pub mod analysis;
pub mod engine;
pub mod engineering;
pub mod error;
pub mod lyapunov;
pub mod model;
pub mod models;
#[cfg(feature = "plot")]
pub mod plot;
pub mod poincare;
#[cfg(feature = "plot")]
pub mod reproduce;
pub mod series;
pub mod simulate;
pub mod table;

pub use error::{Error, Result};

// The engine's modules under their earlier paths, while the layers are put in place.
pub use engine::closed_form as flow;
pub use engine::propagate as hybrid;
pub use engine::{events, linear, system};
// The paper's model's own modules under their earlier paths.
pub use models::jumper_floor::{adversarial, bobbing, propagate};
// Analyses under their earlier paths.
pub use analysis::crisis;
// The engineering layer's modules under their earlier paths.
pub use engineering::{assess, jumping, scenario, study, typical, units, vibration};
