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
//! Each phase is solved in closed form ([`engine::closed_form`]), events are located by a rigorous exclusion
//! argument that never misses a crossing ([`engine::events`]), and the two are strung together by the
//! [`engine::propagate::Propagator`], which also carries the exact Jacobian of the flow.
//!
//! The crate is in layers, each using only those above it (the test `tests/layers.rs` checks
//! every `crate::` path of the sources):
//!
//! | layer | modules |
//! |---|---|
//! | engine | [`engine`]: [`engine::system`] (the `Hybrid` and `ModeFlow` traits), [`engine::events`] (the rigorous root finder), [`engine::propagate`] (the propagator over several surfaces, with the exact Jacobian), [`engine::section`] (`P^n`, `DP^n`), [`engine::closed_form`] (the paper's closed-form phases), [`engine::linear`] (the exact n-D mode flow) |
//! | models | [`models::jumper_floor`] (the paper's model: its parameters and equations in [`models::jumper_floor::model`], bobbing, adversarial trajectories, and its record of each analysis: run, orbit, continuation, Lyapunov spectrum, Poincare section, sweep, map), [`models::jumper_structure`] (groups on a structural mode), [`series`] (the crowd engine) |
//! | analyses | [`analysis`]: runs, orbits, continuation and cascades, Lyapunov spectra, labels, sweeps, maps and basins, the boundary crisis, for any model |
//! | engineering | [`engineering`]: units, scenario files, typical values, jumping loads, vibration, the assessment, the resonance study |
//! | results | [`table`]: the columnar form of every tabular result, and its CSV text (no dependency) |
//!
//! Presentation (figures, Parquet files, the reports of `reproduce`, `assess` and the resonance
//! study) is the crate `saltus-report`, so that this crate has no plotting, font, image or Parquet
//! dependency.
//!
//! Each item has one path, in its layer (there are no re-exports at the crate's root but
//! [`Error`] and [`Result`]).
//!
//! The coupled model (docs/model.md, "A structure that responds") through the same analyses:
//!
//! ```
//! use saltus::analysis::section::map_n;
//! use saltus::models::jumper_structure::{JumperStructure, demo_crowd};
//! use saltus::engine::system::Hybrid;
//! let sys = JumperStructure::new(demo_crowd(1, 1.5))?;       // one group jumping at Omega = 2/3
//! use saltus::engine::watch::Unwatched; // nothing stops it (a `Cancel` flag would)
//! let image = map_n(&sys, 0.0, &sys.rest_state(), 10, true, &Unwatched)?; // P^10, exact DP^10
//! let det = image.jacobian.unwrap().determinant();
//! assert!((det.ln() - image.log_det).abs() < 1e-9);          // Liouville
//! # Ok::<(), saltus::Error>(())
//! ```
//!
//! ```
//! use saltus::analysis::simulate::RunConfig;
//! use saltus::engine::watch::Unwatched;
//! use saltus::models::jumper_floor::{model::{Params, State}, run::simulate};
//! let params = Params::new(0.1, 0.9, 1.0)?;
//! let run = simulate(params, State::at_rest(0.0), &RunConfig::default(), &Unwatched)?;
//! assert_eq!(run.summary.period, 1); // period-1 jumping
//! # Ok::<(), saltus::Error>(())
//! ```

pub mod analysis;
pub mod engine;
pub mod engineering;
pub mod error;
pub mod models;
pub mod series;
pub mod table;

pub use error::{Error, Result};
