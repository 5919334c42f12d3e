//! The model of Alexander, Macdonald & Champneys (2017), non-dimensional form.
//!
//! A person (mass-spring-damper) stands on a floor that moves as
//! `u0(tau) = eta cos(Omega tau)`. In relative coordinates `z = u1 - u0` (so `z = -1` at rest):
//!
//! ```text
//! h  = 2 gamma z' + z                       (switching function: leg force if in contact)
//! f  = min(0, h)                            (contact force / body weight, compression < 0)
//! u1'' = -1 - f
//! contact (h <= 0):  z'' + 2 gamma z' + z = -1 + eta Omega^2 cos(Omega tau)
//! flight  (h >  0):  z''                  = -1 + eta Omega^2 cos(Omega tau)
//! ```
//!
//! Take-off is `h` crossing 0 upwards, touch-down is `h` crossing 0 downwards. The vector field is
//! continuous across `h = 0` (only its Jacobian jumps), so the saltation matrix is the identity.
//!
//! This module holds only the parameters and the equations; the exact propagator lives in
//! [`crate::engine::closed_form`] and the event location in [`crate::engine::events`], so that a coupled structure or a
//! crowd is a new model, not a rewrite.

pub use crate::engine::closed_form::{OMEGA_MAX, OMEGA_MIN, Params, Phase, h_functional};
use crate::error::{Result, check};
use serde::{Deserialize, Serialize};

/// A parameter of the paper's model, by name: what sweeps, continuation, regime maps and the
/// generic [`crate::models::jumper_floor::JumperFloor`] read and set on [`Params`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepParam {
    /// Damping ratio `gamma`.
    Gamma,
    /// Frequency ratio `Omega`.
    Omega,
    /// Floor amplitude `eta`.
    Eta,
}

impl SweepParam {
    /// The three parameters, in the order of [`Params`]' fields.
    pub const ALL: [SweepParam; 3] = [SweepParam::Gamma, SweepParam::Omega, SweepParam::Eta];

    /// The parameter's name.
    pub fn name(self) -> &'static str {
        match self {
            SweepParam::Gamma => "gamma",
            SweepParam::Omega => "omega",
            SweepParam::Eta => "eta",
        }
    }

    /// The parameter called `name` (`"gamma"`, `"omega"` or `"eta"`), if there is one.
    pub fn from_name(name: &str) -> Option<SweepParam> {
        SweepParam::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The parameter called `name`, or the error that names the three.
    pub fn named(name: &str) -> Result<SweepParam> {
        SweepParam::from_name(name).ok_or_else(|| crate::error::Error::UnknownParameter {
            model: "jumper-floor",
            name: name.to_string(),
            known: SweepParam::ALL.map(SweepParam::name).join(", "),
        })
    }

    /// The closed domain `[lo, hi]` of the parameter ([`Params::new`]): `gamma` in `[0, 1e6]`,
    /// `Omega` in `[OMEGA_MIN, OMEGA_MAX] = [1e-3, 1e3]`, `eta` in `[0, 1e6]`.
    pub fn domain(self) -> (f64, f64) {
        match self {
            SweepParam::Gamma => (0.0, 1e6),
            SweepParam::Omega => (OMEGA_MIN, OMEGA_MAX),
            SweepParam::Eta => (0.0, 1e6),
        }
    }

    /// The parameter's value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            SweepParam::Gamma => p.gamma,
            SweepParam::Omega => p.omega,
            SweepParam::Eta => p.eta,
        }
    }

    /// `base` with this parameter set to `value` (validated).
    pub fn apply(self, base: Params, value: f64) -> Result<Params> {
        let mut p = base;
        match self {
            SweepParam::Gamma => p.gamma = value,
            SweepParam::Omega => p.omega = value,
            SweepParam::Eta => p.eta = value,
        }
        p.validated()
    }
}

/// A point of the (non-autonomous) phase space: time `tau` and relative state `(z, z')`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Non-dimensional time `tau = omega t`.
    pub tau: f64,
    /// Relative displacement `z = u1 - u0`.
    pub z: f64,
    /// Relative velocity `z'`.
    pub zdot: f64,
}

impl State {
    /// At rest on the floor at time `tau`: `z = -1`, `z' = 0` (the static deflection).
    pub fn at_rest(tau: f64) -> State {
        State {
            tau,
            z: -1.0,
            zdot: 0.0,
        }
    }

    /// Validated state: `|tau| <= MAX_TAU0`, `|z|, |z'| <= MAX_STATE`, all finite.
    pub fn new(tau: f64, z: f64, zdot: f64) -> Result<State> {
        check(
            "tau0",
            tau,
            |t| t.abs() <= MAX_TAU0,
            "start time must lie in [-1e9, 1e9]",
        )?;
        check_state(z, zdot)?;
        Ok(State { tau, z, zdot })
    }
}

/// Largest accepted `|z|` and `|z'|` of a given state. Beyond it the squares that the flow and
/// the event bounds form would approach overflow; no physical motion comes near it (a state is in
/// units of the static deflection, about 3 cm).
pub const MAX_STATE: f64 = 1e100;

/// Largest accepted `|tau0|` of a start time: later starts lose the resolution of `tau` that the
/// event search needs (an ulp of 1e9 is 1.2e-7).
pub const MAX_TAU0: f64 = 1e9;

/// Checks a state `(z, z')` given as input: finite, `|z|, |z'| <= MAX_STATE`.
pub fn check_state(z: f64, zdot: f64) -> Result<()> {
    const WITHIN: &str = "state components must lie in [-1e100, 1e100]";
    check("z0", z, |v| v.abs() <= MAX_STATE, WITHIN)?;
    check("zdot0", zdot, |v| v.abs() <= MAX_STATE, WITHIN)?;
    Ok(())
}

impl State {
    /// The state as the vector `(z, z')`.
    pub fn x(&self) -> [f64; 2] {
        [self.z, self.zdot]
    }
}
