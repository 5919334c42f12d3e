//! The seam between models and analyses: a piecewise-linear hybrid system with exact mode flows.
//!
//! Every model saltus solves is of one kind. Its state `x` has dimension `n`; it has `K`
//! switching surfaces (one per group of people), and surface `k` is
//!
//! ```text
//! h_k(tau, x) = c_k . x + a_k(tau) = 0          (a_k: a sum of harmonics of Omega)
//! ```
//!
//! The *mode* is the set of surfaces on their contact side (`h_k <= 0`), a bit set
//! ([`Mode`]: bit `k` set means group `k` is in contact). In every mode the system is linear
//! with harmonic forcing,
//!
//! ```text
//! x' = A_mode x + b_mode + sum_j Re(G_mode,j e^{i j Omega tau}),
//! ```
//!
//! so each mode has an exact solution ([`ModeFlow`]). Surface `k` switches when `h_k` crosses
//! 0: upwards out of contact (take-off), downwards into it (touch-down). The vector field is
//! continuous across every surface, so the saltation matrices are the identity and the
//! Jacobian over an interval is the product of the modes' state-transition matrices.
//!
//! A model implements [`Hybrid`]; the analyses ([`crate::hybrid`] and the generic analyses
//! built on it) are written once over it. The paper's model ([`crate::models::jumper_floor`])
//! supplies its 2-D closed form; the coupled model ([`crate::models::jumper_structure`]) uses
//! the n-dimensional exact engine ([`crate::linear`]).

use crate::Result;
use crate::events::Probe;
use nalgebra::DMatrix;

/// A mode: bit `k` set when surface `k` is on its contact side (`h_k <= 0`).
pub type Mode = u64;

/// The largest number of switching surfaces (groups) a model may have.
pub const MAX_SURFACES: usize = 16;

/// The exact solution of one mode from `(tau0, x0)`.
///
/// It is built at an event or a period end and evaluated at any `tau >= tau0`: the state, the
/// state-transition matrix `d x(tau) / d x0`, and, for the event search, each switching
/// function with two derivatives and a rigorous bound on its third ([`Probe`]).
pub trait ModeFlow: Clone + Send {
    /// The mode this flow solves.
    fn mode(&self) -> Mode;
    /// The start time.
    fn tau0(&self) -> f64;
    /// The state at `tau`, written into `out` (length `n`).
    fn state(&self, tau: f64, out: &mut [f64]);
    /// The state-transition matrix `exp(A_mode (tau - tau0))`.
    fn stm(&self, tau: f64) -> DMatrix<f64>;
    /// The event function of surface `k` at `tau`: `g = h_k` if `k` is in contact in this mode,
    /// `g = -h_k` if not (so the event ending the current side is always an upward zero of `g`),
    /// with `g'`, `g''` and a bound `K3 >= |g'''|` on `[tau, tau_end]`.
    fn probe(&self, k: usize, tau: f64, tau_end: f64) -> Probe;
    /// The trace of `A_mode` (Liouville: `det stm(tau) = exp(trace (tau - tau0))`).
    fn trace(&self) -> f64;
}

/// A piecewise-linear hybrid system: the model side of every analysis.
///
/// Parameters are reached by name ([`Hybrid::get`], [`Hybrid::with`]), so a sweep or a
/// continuation takes any of them (`beta`, `mu`, `eta`, ...).
pub trait Hybrid: Clone + Send + Sync {
    /// The exact flow of one mode.
    type Flow: ModeFlow;

    /// The model's name (in errors and outputs).
    fn name(&self) -> &'static str;
    /// The dimension `n` of the state.
    fn dim(&self) -> usize;
    /// The number `K` of switching surfaces.
    fn surfaces(&self) -> usize;
    /// The stroboscopic period `T = 2 pi / Omega` of all forcing, if there is one.
    fn period(&self) -> Option<f64>;
    /// The switching function `h_k(tau, x)` of surface `k`.
    fn h(&self, k: usize, tau: f64, x: &[f64]) -> f64;
    /// The mode a state belongs to: bit `k` set where `h_k <= 0`.
    fn mode_of(&self, tau: f64, x: &[f64]) -> Mode {
        (0..self.surfaces())
            .filter(|&k| self.h(k, tau, x) <= 0.0)
            .fold(0, |m, k| m | (1 << k))
    }
    /// The exact flow of `mode` from `(tau0, x0)`.
    fn flow(&self, mode: Mode, tau0: f64, x0: &[f64]) -> Result<Self::Flow>;
    /// Restarts `flow` in `mode` from `(tau0, x0)` (the propagator's path, which a model may
    /// make cheaper than building a new flow by reusing its buffers).
    fn reflow(&self, flow: &mut Self::Flow, mode: Mode, tau0: f64, x0: &[f64]) -> Result<()> {
        *flow = self.flow(mode, tau0, x0)?;
        Ok(())
    }
    /// The vector field `x' = A_mode x + b_mode + forcing` at `(tau, x)` in `mode`, into `out`.
    fn field(&self, mode: Mode, tau: f64, x: &[f64], out: &mut [f64]);
    /// The names of the state's components, in order (CSV columns): `z`, `zdot`, ...
    fn state_names(&self) -> Vec<String>;
    /// The static equilibrium (everyone standing, no forcing), a natural start.
    fn rest_state(&self) -> Vec<f64>;
    /// The names of the parameters [`Hybrid::get`] and [`Hybrid::with`] accept.
    fn param_names(&self) -> Vec<String>;
    /// The value of the parameter `name`.
    fn get(&self, name: &str) -> Result<f64>;
    /// A copy with parameter `name` set to `value`, validated.
    fn with(&self, name: &str, value: f64) -> Result<Self>;
    /// The contact force of group `k`, in its own body weights, at `(tau, x)`:
    /// `f_k = min(0, h_k)`.
    fn force(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        self.h(k, tau, x).min(0.0)
    }
    /// The names of model-specific quantities reported beside the state in dense samples
    /// (CSV columns after [`Hybrid::state_names`]); none by default.
    fn extra_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// The values of the [`Hybrid::extra_names`] quantities at `(tau, x)` in `mode`, into `out`
    /// (of their length).
    fn extra_values(&self, _mode: Mode, _tau: f64, _x: &[f64], _out: &mut [f64]) {}
}

/// The error for an unknown parameter name.
pub(crate) fn unknown_parameter(model: &'static str, name: &str, known: &[String]) -> crate::Error {
    crate::Error::UnknownParameter {
        model,
        name: name.to_string(),
        known: known.join(", "),
    }
}
