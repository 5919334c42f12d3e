//! An independent oracle for saltus: the model of `docs/model.md` written again for
//! [diffsol](https://docs.rs/diffsol)'s explicit Tsit45 integrator, with diffsol's own root
//! finding on `h = 2 gamma z' + z` and a restart in the other phase at each root.
//!
//! It shares no code with saltus: the vector fields, the switching function and the phase logic
//! are written here from the model's equations,
//!
//! ```text
//! contact (h <= 0):  z'' = -1 - (z + 2 gamma z') + eta Omega^2 cos(Omega tau)
//! flight  (h >  0):  z'' = -1                    + eta Omega^2 cos(Omega tau)
//! ```
//!
//! diffsol's root finder has no direction filter and, like ode45's, looks for sign changes of
//! the root function between accepted steps, so an excursion of `h` that starts and ends within
//! one step is not seen: the census of `tests/census.rs` counts how often that happens.

pub mod census;
pub mod coupled;
pub mod modes;

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use std::cell::Cell;

type M = NalgebraMat<f64>;
#[allow(dead_code)]
type LS = NalgebraLU<f64>;

/// The three parameters of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Damping ratio gamma.
    pub gamma: f64,
    /// Frequency ratio Omega.
    pub omega: f64,
    /// Floor amplitude eta.
    pub eta: f64,
}

impl Model {
    /// The forcing period `2 pi / Omega`.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    fn h(&self, z: f64, v: f64) -> f64 {
        z + 2.0 * self.gamma * v
    }

    fn zddot(&self, contact: bool, tau: f64, z: f64, v: f64) -> f64 {
        let floor = self.eta * self.omega * self.omega * (self.omega * tau).cos();
        if contact {
            -1.0 - self.h(z, v) + floor
        } else {
            -1.0 + floor
        }
    }
}

/// Tolerances handed to diffsol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// An event found by diffsol: take-off (`true`) or touch-down, and its time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Contact -> flight.
    pub take_off: bool,
    /// Time of the root.
    pub tau: f64,
}

/// The result of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// `(tau, z, z')` at each requested output time.
    pub outputs: Vec<[f64; 3]>,
    /// The events, in order.
    pub events: Vec<Event>,
    /// Roots reported right after a restart (within `1e-9` of it) and ignored as spurious.
    pub spurious_roots: usize,
    /// Accepted steps.
    pub steps: usize,
}

/// Integrates from `(tau0, z0, z0')` in the phase `contact` (taken from the sign of `h` if
/// `None`), stopping at each of `outputs` (increasing, after `tau0`).
pub fn integrate(
    model: Model,
    tau0: f64,
    x0: [f64; 2],
    contact: Option<bool>,
    outputs: &[f64],
    tol: Tolerances,
) -> Result<Trajectory, String> {
    let phase = Cell::new(contact.unwrap_or(model.h(x0[0], x0[1]) <= 0.0));
    let problem = OdeBuilder::<M>::new()
        .t0(tau0)
        .h0(1e-3)
        .rtol(tol.rtol)
        .atol([tol.atol])
        .rhs(|x, _p, t, y| {
            y[0] = x[1];
            y[1] = model.zddot(phase.get(), t, x[0], x[1]);
        })
        .init(
            move |_p, _t, y| {
                y[0] = x0[0];
                y[1] = x0[1];
            },
            2,
        )
        .root(|x, _p, _t, y| y[0] = model.h(x[0], x[1]), 1)
        .build()
        .map_err(|e| e.to_string())?;
    let mut solver = problem.tsit45().map_err(|e| e.to_string())?;
    solver.config_mut().maximum_number_timesteps = usize::MAX;
    let mut out = Trajectory::default();
    let mut last_restart = f64::NEG_INFINITY;
    for &t_out in outputs {
        solver.set_stop_time(t_out).map_err(|e| e.to_string())?;
        loop {
            match solver.step().map_err(|e| e.to_string())? {
                OdeSolverStopReason::InternalTimestep => out.steps += 1,
                OdeSolverStopReason::TstopReached => {
                    out.steps += 1;
                    let y = &solver.state().y;
                    out.outputs.push([t_out, y.get_index(0), y.get_index(1)]);
                    break;
                }
                OdeSolverStopReason::RootFound(t, _) => {
                    out.steps += 1;
                    if t - last_restart < 1e-9 {
                        out.spurious_roots += 1;
                        continue;
                    }
                    let y = solver.interpolate(t).map_err(|e| e.to_string())?;
                    let (z, v) = (y.get_index(0), y.get_index(1));
                    out.events.push(Event {
                        take_off: phase.get(),
                        tau: t,
                    });
                    phase.set(!phase.get());
                    let a = model.zddot(phase.get(), t, z, v);
                    let state = solver.state_mut();
                    state.y.copy_from(&y);
                    state.dy.set_index(0, v);
                    state.dy.set_index(1, a);
                    *state.t = t;
                    last_restart = t;
                }
            }
        }
    }
    Ok(out)
}

/// A fixed-step RK4 integration that only checks the sign of `h` at step ends, the method of a
/// hand-rolled script: returns the sign changes it sees on `[tau0, tau_end]`, as
/// `(take-off, time of the step end)`.
pub fn fixed_step_sign_changes(
    model: Model,
    tau0: f64,
    x0: [f64; 2],
    contact: bool,
    tau_end: f64,
    dt: f64,
) -> Vec<(bool, f64)> {
    let f = |contact: bool, t: f64, x: [f64; 2]| [x[1], model.zddot(contact, t, x[0], x[1])];
    let (mut x, mut contact) = (x0, contact);
    let mut seen = Vec::new();
    let mut k = 0u64;
    loop {
        let t = tau0 + k as f64 * dt;
        if t >= tau_end {
            break;
        }
        let k1 = f(contact, t, x);
        let k2 = f(
            contact,
            t + 0.5 * dt,
            [x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]],
        );
        let k3 = f(
            contact,
            t + 0.5 * dt,
            [x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]],
        );
        let k4 = f(contact, t + dt, [x[0] + dt * k3[0], x[1] + dt * k3[1]]);
        for i in 0..2 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        k += 1;
        let h = model.h(x[0], x[1]);
        if (contact && h > 0.0) || (!contact && h < 0.0) {
            seen.push((contact, t + dt));
            contact = !contact;
        }
    }
    seen
}
