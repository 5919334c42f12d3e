//! The propagator: advances the hybrid system phase by phase with exactly located events.
//!
//! It strings the closed-form phase flows of [`crate::engine::closed_form`] together at the events found by
//! [`crate::engine::events`], and accumulates the Jacobian of the flow. Because the vector field is
//! continuous across `h = 0`, the saltation matrix at each event is the identity, so the Jacobian
//! over any interval is the product of the phase state-transition matrices, and
//! `det = exp(-2 gamma * time in contact)`.

use crate::engine::closed_form::{Coefficients, IDENTITY, Mat2, PhaseFlow, mat_mul};
use crate::engine::events::{EventKind, Probe, Sampler, crossing, first_up_crossing};
use crate::models::jumper_floor::Event;
use crate::models::jumper_floor::model::{Params, Phase, State};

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
    /// Evaluations of the closed form, for locating events and at segment ends (a solver
    /// statistic).
    pub evaluations: u32,
}

/// The exact propagator of the jumping model.
///
/// It keeps the closed-form solution of the current phase from the last event on, and the time
/// up to which that phase is known to hold (`searched`), so that a search for the next event runs
/// on across the ends of [`Propagator::advance`] calls (the forcing periods) instead of starting
/// again at each.
#[derive(Debug, Clone)]
pub struct Propagator {
    coef: Coefficients,
    /// The current phase's solution, from the last event (or the start).
    flow: PhaseFlow,
    /// Now, and the state now.
    tau: f64,
    x: [f64; 2],
    /// No event ends the current phase in `(flow.tau0, searched]`.
    searched: f64,
    /// The event that ends it, once found.
    next: Option<f64>,
    /// `flow.tau0` is an event (the state there is on `h = 0`).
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
            tau: state.tau,
            x: [state.z, state.zdot],
            searched: state.tau,
            next: None,
            on_surface: false,
        }
    }

    /// The parameters.
    pub fn params(&self) -> Params {
        self.coef.params
    }

    /// The current state.
    pub fn state(&self) -> State {
        State {
            tau: self.tau,
            z: self.x[0],
            zdot: self.x[1],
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
        while self.tau < tau_end {
            if self.next.is_none() && self.searched < tau_end {
                // Search on to one period past tau_end: the next call needs it.
                let horizon = tau_end + self.coef.params.period();
                let on_surface = self.on_surface && self.searched == self.flow.tau0();
                debug_assert!(self.searched >= self.flow.tau0());
                let (ev, n) = next_event_time(&self.flow, self.searched, horizon, on_surface);
                evaluations += n;
                match ev {
                    Some(e) => self.next = Some(e),
                    None => self.searched = horizon,
                }
            }
            let (end, is_event) = match self.next {
                Some(e) if e <= tau_end => (e, true),
                _ => (tau_end, false),
            };
            obs.segment(&self.flow, self.tau, end);
            // The solution is restarted at the end of every piece: in the other phase at an
            // event, in the same one at a period end (so that the state-transition matrix of a
            // piece is computed over that piece alone, and never underflows on a long stretch of
            // contact). The search state (`searched`, `next`) carries over.
            // In place: the flow carries the parameters' constants, which need no copy.
            let ended = self.flow.phase();
            let phase = if is_event { ended.other() } else { ended };
            let phi = self.flow.switch_in_place(phase, end);
            evaluations += 1;
            jac = mat_mul(&phi, &jac);
            if ended == Phase::Contact {
                contact_time += end - self.tau;
            }
            let x_end = self.flow.x0();
            if is_event {
                obs.event(&Event {
                    kind: EventKind::ending(ended),
                    tau: end,
                    z: x_end[0],
                    zdot: x_end[1],
                });
                events += 1;
                self.searched = end;
                self.next = None;
                self.on_surface = true;
            } else {
                self.on_surface = false;
            }
            self.tau = end;
            self.x = x_end;
        }
        Advance {
            jacobian: jac,
            contact_time,
            events,
            evaluations,
        }
    }
}

// The 2-D model's event search: the probe of `h` from the closed form, handed to the root
// finder of `crate::engine::events` (which knows nothing of the flow).

/// The time of the event that ends the phase of `flow` in `(tau_a, tau_b]`, if any, and the
/// number of evaluations of the closed form that the search took.
pub fn next_event_time(
    flow: &PhaseFlow,
    tau_a: f64,
    tau_b: f64,
    on_surface: bool,
) -> (Option<f64>, u32) {
    let sign = match flow.phase() {
        Phase::Contact => 1.0,
        Phase::Flight => -1.0,
    };
    if flow.uses_modal_form() {
        return next_event_time_modal(flow, sign, tau_a, tau_b, on_surface);
    }
    // One search per phase, each with its phase a constant in the probe.
    match flow.phase() {
        Phase::Contact => classic_search::<true>(flow, sign, tau_a, tau_b, on_surface),
        Phase::Flight => classic_search::<false>(flow, sign, tau_a, tau_b, on_surface),
    }
}

/// [`next_event_time`] outside the modal form, in contact or in flight (`CONTACT`, which is
/// the phase of `flow`).
#[inline(always)]
fn classic_search<const CONTACT: bool>(
    flow: &PhaseFlow,
    sign: f64,
    tau_a: f64,
    tau_b: f64,
    on_surface: bool,
) -> (Option<f64>, u32) {
    let mut probe = ClassicProbe::<CONTACT> {
        flow,
        sign,
        gamma: flow.coefficients().params.gamma,
        bound: flow.event_bound(),
        tau_b,
        evaluations: 0,
    };
    let tau = crossing(&mut probe, tau_a, tau_b, on_surface);
    (tau, probe.evaluations)
}

/// The probe of [`next_event_time`] outside the modal form: `sign * h` from the closed form
/// ([`PhaseFlow::classic_point`]), with the event bound over the rest of the search.
struct ClassicProbe<'a, const CONTACT: bool> {
    flow: &'a PhaseFlow,
    sign: f64,
    gamma: f64,
    bound: crate::engine::closed_form::DerivativeBound,
    tau_b: f64,
    evaluations: u32,
}

impl<const CONTACT: bool> Sampler for &mut ClassicProbe<'_, CONTACT> {
    #[inline(always)]
    fn at(&mut self, t: f64) -> Probe {
        self.evaluations += 1;
        let phase = if CONTACT {
            Phase::Contact
        } else {
            Phase::Flight
        };
        let p = self.flow.classic_point_in(phase, t);
        let k = p.kin;
        let (sign, gamma) = (self.sign, self.gamma);
        Probe {
            g: sign * (k.z + 2.0 * gamma * k.zdot),
            g1: sign * (k.zdot + 2.0 * gamma * k.zddot),
            g2: sign * (k.zddot + 2.0 * gamma * k.zdddot),
            k3: self.bound.at(&p, self.tau_b - t),
        }
    }
}

/// [`next_event_time`] for a stiff leg (over-damped contact, `gamma >= 2`): `h` and its bound
/// from the modes ([`PhaseFlow::modal_point`]).
#[inline(never)]
fn next_event_time_modal(
    flow: &PhaseFlow,
    sign: f64,
    tau_a: f64,
    tau_b: f64,
    on_surface: bool,
) -> (Option<f64>, u32) {
    let mut evaluations = 0;
    let bound = flow.event_bound();
    let probe = |t: f64| {
        evaluations += 1;
        let p = flow.modal_point(t);
        Probe {
            g: sign * p.h[0],
            g1: sign * p.h[1],
            g2: sign * p.h[2],
            k3: bound.at_modal(&p, tau_b - t),
        }
    };
    let tau = first_up_crossing(probe, tau_a, tau_b, on_surface);
    (tau, evaluations)
}
