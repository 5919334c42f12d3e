//! The engine: exact solutions of piecewise-linear hybrid systems, with no model and no I/O.
//!
//! | piece | module |
//! |---|---|
//! | the seam with the models: the `Hybrid` and `ModeFlow` traits, contact sets, the state's linear algebra | [`system`] |
//! | the root finder that never skips a crossing (take-off, touch-down, extremes) | [`events`] |
//! | the propagator: mode flows strung together at the events, observers, the Jacobian | [`propagate`] |
//! | the stroboscopic map `P^n` with its exact Jacobian, periodicity | [`section`] |
//! | the closed-form flow of one leg (contact: a damped forced oscillator; flight: free fall), with its derivative bounds | [`closed_form`] |
//! | the exact flow of any linear mode (free chains, modal clusters, harmonic particular solutions) | [`linear`] |
//! | cancellation and progress of long analyses: the `Watch` a caller passes, the `Cancel` flag | [`watch`] |

pub mod closed_form;
pub mod events;
pub mod linear;
pub mod propagate;
pub mod section;
pub mod system;
pub(crate) mod trig;
pub mod watch;
