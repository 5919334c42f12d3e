//! The propagator: advances the hybrid system phase by phase with exactly located events.
//!
//! It strings the closed-form phase flows of [`crate::flow`] together at the events found by
//! [`crate::events`], and accumulates the Jacobian of the flow. Because the vector field is
//! continuous across `h = 0`, the saltation matrix at each event is the identity, so the Jacobian
//! over any interval is the product of the phase state-transition matrices, and
//! `det = exp(-2 gamma * time in contact)`.

use crate::events::{Event, next_event};
use crate::flow::{Coefficients, IDENTITY, Mat2, PhaseFlow, mat_mul};
use crate::model::{Params, Phase, State};

/// Receives what a propagation passes through, in time order.
pub trait Observer {
    /// A stretch `[tau_start, tau_end]` of one phase, solved by `flow`.
    fn segment(&mut self, _flow: &PhaseFlow, _tau_start: f64, _tau_end: f64) {}
    /// A switching event, after the segment that it ends.
    fn event(&mut self, _event: &Event) {}
}

/// Observes nothing.
impl Observer for () {}

impl<A: Observer, B: Observer> Observer for (A, B) {
    fn segment(&mut self, flow: &PhaseFlow, a: f64, b: f64) {
        self.0.segment(flow, a, b);
        self.1.segment(flow, a, b);
    }
    fn event(&mut self, event: &Event) {
        self.0.event(event);
        self.1.event(event);
    }
}

/// What one call of [`Propagator::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advance {
    /// Jacobian `d x(tau_end) / d x(tau_start)` of the flow (the state-transition matrix).
    pub jacobian: Mat2,
    /// Time spent in contact.
    pub contact_time: f64,
    /// Number of events.
    pub events: u32,
    /// Evaluations of the closed form spent on locating events (a solver statistic).
    pub evaluations: u32,
}

/// The exact propagator of the jumping model.
#[derive(Debug, Clone)]
pub struct Propagator {
    coef: Coefficients,
    flow: PhaseFlow,
    on_surface: bool,
}

impl Propagator {
    /// Starts at `state`, in the phase the state belongs to ([`Params::phase_of`]).
    pub fn new(params: Params, state: State) -> Self {
        let phase = params.phase_of(state.tau, state.z, state.zdot);
        Self::with_phase(params, state, phase)
    }

    /// Starts at `state` in a given phase (for a state on the switching surface).
    pub fn with_phase(params: Params, state: State, phase: Phase) -> Self {
        let coef = Coefficients::new(params);
        let flow = PhaseFlow::new(&coef, phase, state.tau, state.z, state.zdot);
        Propagator {
            coef,
            flow,
            on_surface: false,
        }
    }

    /// The parameters.
    pub fn params(&self) -> Params {
        self.coef.params
    }

    /// The current state.
    pub fn state(&self) -> State {
        let [z, zdot] = self.flow.x0();
        State {
            tau: self.flow.tau0(),
            z,
            zdot,
        }
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.flow.phase()
    }

    /// Advances to `tau_end` (no-op if `tau_end` is not later than now), reporting every segment
    /// and event to `obs`.
    pub fn advance(&mut self, tau_end: f64, obs: &mut impl Observer) -> Advance {
        let mut jac = IDENTITY;
        let mut contact_time = 0.0;
        let mut events = 0;
        let mut evaluations = 0;
        while self.flow.tau0() < tau_end {
            let start = self.flow.tau0();
            let (ev, n) = next_event(&self.flow, start, tau_end, self.on_surface);
            evaluations += n;
            let end = ev.map_or(tau_end, |e| e.tau);
            obs.segment(&self.flow, start, end);
            jac = mat_mul(&self.flow.stm(end), &jac);
            if self.flow.phase() == Phase::Contact {
                contact_time += end - start;
            }
            match ev {
                Some(e) => {
                    obs.event(&e);
                    events += 1;
                    self.flow =
                        PhaseFlow::new(&self.coef, self.flow.phase().other(), e.tau, e.z, e.zdot);
                    self.on_surface = true;
                }
                None => {
                    let [z, zdot] = self.flow.state(tau_end);
                    self.flow = PhaseFlow::new(&self.coef, self.flow.phase(), tau_end, z, zdot);
                    self.on_surface = false;
                }
            }
        }
        Advance {
            jacobian: jac,
            contact_time,
            events,
            evaluations,
        }
    }
}
