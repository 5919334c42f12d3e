//! The paper's model as a [`Hybrid`]: a person on a floor moving as `u0 = eta cos(Omega tau)`,
//! solved by the 2-D closed form of [`crate::engine::closed_form`] (its fast path).
//!
//! ```text
//! h = z + 2 gamma z'                     (one surface)
//! contact (h <= 0):  z'' + 2 gamma z' + z = -1 + eta Omega^2 cos(Omega tau)
//! flight  (h >  0):  z''                  = -1 + eta Omega^2 cos(Omega tau)
//! ```

pub mod adversarial;
pub mod bobbing;
pub mod continuation;
pub mod lyapunov;
pub mod map;
pub mod model;
pub mod orbit;
pub mod poincare;
pub mod propagate;
pub mod run;
pub mod sweep;

use crate::Result;
use crate::engine::closed_form::{Coefficients, Mat2, PhaseFlow, mat_mul};
use crate::engine::events::{EventKind, Probe};
use crate::engine::propagate::{HybridEvent, HybridObserver, Propagator};
use crate::engine::system::{
    Extremes, Fixed, Hybrid, ModeFlow, StructureExtremes, unknown_parameter,
};
use crate::models::jumper_floor::model::{Params, Phase, State, SweepParam};
use crate::models::jumper_floor::propagate::next_event_time;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The paper's model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumperFloor {
    coef: Coefficients,
}

impl JumperFloor {
    /// The model with validated parameters.
    pub fn new(params: Params) -> Result<Self> {
        Ok(JumperFloor {
            coef: Coefficients::new(params.validated()?),
        })
    }

    /// The parameters.
    pub fn params(&self) -> Params {
        self.coef.params
    }
}

fn phase(contact: &u64) -> Phase {
    if contact & 1 != 0 {
        Phase::Contact
    } else {
        Phase::Flight
    }
}

fn contact_of_phase(phase: Phase) -> u64 {
    u64::from(phase == Phase::Contact)
}

/// The closed-form flow of one phase.
#[derive(Debug, Clone)]
pub struct FloorFlow {
    flow: PhaseFlow,
    /// 1 in contact, 0 in flight.
    contact: u64,
    /// The trace of the phase's matrix: `-2 gamma` in contact, 0 in flight.
    trace: f64,
}

fn trace_of(phase: Phase, gamma: f64) -> f64 {
    match phase {
        Phase::Contact => -2.0 * gamma,
        Phase::Flight => 0.0,
    }
}

impl FloorFlow {
    /// The closed form.
    pub fn phase_flow(&self) -> &PhaseFlow {
        &self.flow
    }
}

/// A located event of the paper's model: a take-off or touch-down and the state there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Take-off or touch-down.
    pub kind: EventKind,
    /// Time of the event.
    pub tau: f64,
    /// `z` at the event.
    pub z: f64,
    /// `z'` at the event.
    pub zdot: f64,
}

/// The paper's event log: every take-off and touch-down a propagation passes, as
/// [`Event`]s (`kind`, `tau`, `z`, `z'`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventLog(pub Vec<Event>);

impl HybridObserver<FloorFlow> for EventLog {
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        self.0.push(Event {
            kind: if e.took_off(0) {
                EventKind::TakeOff
            } else {
                EventKind::TouchDown
            },
            tau: e.tau,
            z: e.x[0],
            zdot: e.x[1],
        });
    }
}

impl JumperFloor {
    /// The exact propagator of this model from `state`, in the phase the state belongs to
    /// ([`Params::phase_of`]), or in `phase` if given (for a state on the switching surface).
    pub fn propagator(
        &self,
        state: State,
        phase: Option<Phase>,
    ) -> Result<Propagator<JumperFloor>> {
        let x = [state.z, state.zdot];
        match phase {
            Some(p) => Propagator::with_contact(*self, state.tau, &x, &contact_of_phase(p)),
            None => Propagator::new(*self, state.tau, &x),
        }
    }
}

impl ModeFlow for FloorFlow {
    type Contact = u64;
    #[inline(always)]
    fn contact(&self) -> &u64 {
        &self.contact
    }

    #[inline(always)]
    fn tau0(&self) -> f64 {
        self.flow.tau0()
    }

    #[inline(always)]
    fn state(&self, tau: f64, out: &mut [f64]) {
        out.copy_from_slice(&self.flow.state(tau));
    }

    fn stm(&self, tau: f64) -> DMatrix<f64> {
        let m = self.flow.stm(tau);
        DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]])
    }

    fn probe(&self, _k: usize, tau: f64, tau_end: f64) -> Probe {
        let sign = match self.flow.phase() {
            Phase::Contact => 1.0,
            Phase::Flight => -1.0,
        };
        let bound = self.flow.event_bound();
        if self.flow.uses_modal_form() {
            let p = self.flow.modal_point(tau);
            Probe {
                g: sign * p.h[0],
                g1: sign * p.h[1],
                g2: sign * p.h[2],
                k3: bound.at_modal(&p, tau_end - tau),
            }
        } else {
            let gamma = self.flow.coefficients().params.gamma;
            let p = self.flow.classic_point(tau);
            let k = p.kin;
            Probe {
                g: sign * (k.z + 2.0 * gamma * k.zdot),
                g1: sign * (k.zdot + 2.0 * gamma * k.zddot),
                g2: sign * (k.zddot + 2.0 * gamma * k.zdddot),
                k3: bound.at(&p, tau_end - tau),
            }
        }
    }

    #[inline(always)]
    fn trace(&self) -> f64 {
        self.trace
    }
}

impl Hybrid for JumperFloor {
    type Space = Fixed<2>;
    type Contact = u64;
    type Flow = FloorFlow;

    fn name(&self) -> &'static str {
        "jumper-floor"
    }

    #[inline(always)]
    fn space(&self) -> Fixed<2> {
        Fixed
    }

    fn surfaces(&self) -> usize {
        1
    }

    fn period(&self) -> Option<f64> {
        Some(self.coef.params.period())
    }

    fn h(&self, _k: usize, _tau: f64, x: &[f64]) -> f64 {
        self.coef.params.h(x[0], x[1])
    }

    fn contact_of(&self, tau: f64, x: &[f64]) -> u64 {
        contact_of_phase(self.coef.params.phase_of(tau, x[0], x[1]))
    }

    fn flow(&self, contact: &u64, tau0: f64, x0: &[f64]) -> Result<FloorFlow> {
        let phase = phase(contact);
        let flow = PhaseFlow::new(&self.coef, phase, tau0, x0[0], x0[1]);
        Ok(FloorFlow {
            flow,
            contact: contact_of_phase(phase),
            trace: trace_of(phase, self.coef.params.gamma),
        })
    }

    /// The 2-D search of [`crate::models::jumper_floor::propagate::next_event_time`]: the probe of `h` from the
    /// closed form, a struct the root finder inlines, one instance per phase.
    #[inline(always)]
    fn next_break(
        &self,
        flow: &FloorFlow,
        from: f64,
        horizon: f64,
        on_surface: &u64,
        switched: &mut u64,
    ) -> (Option<f64>, u32) {
        let (t, n) = next_event_time(&flow.flow, from, horizon, *on_surface != 0);
        *switched = u64::from(t.is_some());
        (t, n)
    }

    /// One evaluation of the closed form: the state and the phase's state-transition matrix at
    /// `tau`, and the restart in place ([`PhaseFlow::switch_in_place`]).
    #[inline(always)]
    fn finish(
        &self,
        flow: &mut FloorFlow,
        tau: f64,
        switched: &u64,
        x: &mut [f64],
        jacobian: Option<&mut Mat2>,
    ) -> Result<u32> {
        let ended = flow.flow.phase();
        let phase = if *switched != 0 { ended.other() } else { ended };
        let phi = flow.flow.switch_in_place(phase, tau);
        if let Some(j) = jacobian {
            *j = mat_mul(&phi, j);
        }
        x.copy_from_slice(&flow.flow.x0());
        if phase != ended {
            flow.contact = contact_of_phase(phase);
            flow.trace = trace_of(phase, self.coef.params.gamma);
        }
        Ok(1)
    }

    /// Exact: the ends and every zero of `z'` (for `z`) and of `h'` (for `f = h` in contact),
    /// located by the event search ([`run::segment_extremes`]).
    fn segment_extremes(
        &self,
        flow: &FloorFlow,
        a: f64,
        b: f64,
        groups: &mut [Extremes],
    ) -> Option<StructureExtremes> {
        groups[0] = run::segment_extremes(&flow.flow, a, b);
        None
    }

    fn field(&self, contact: &u64, tau: f64, x: &[f64], out: &mut [f64]) {
        out[0] = x[1];
        out[1] = self.coef.params.zddot(phase(contact), tau, x[0], x[1]);
    }

    fn state_names(&self) -> Vec<String> {
        vec!["z".into(), "zdot".into()]
    }

    /// `u0` (the floor, `eta cos(Omega tau)`), `u1` (the body, `z + u0`) and `f` (the contact
    /// force, `min(0, h)` in contact, 0 in flight).
    fn extra_names(&self) -> Vec<String> {
        vec!["u0".into(), "u1".into(), "f".into()]
    }

    fn extra_values(&self, contact: &u64, tau: f64, x: &[f64], out: &mut [f64]) {
        let p = &self.coef.params;
        let u0 = p.eta * (p.omega * tau).cos();
        out[0] = u0;
        out[1] = x[0] + u0;
        out[2] = match phase(contact) {
            Phase::Contact => (x[0] + 2.0 * p.gamma * x[1]).min(0.0),
            Phase::Flight => 0.0,
        };
    }

    fn rest_state(&self) -> Vec<f64> {
        vec![-1.0, 0.0]
    }

    fn param_names(&self) -> Vec<String> {
        SweepParam::ALL
            .iter()
            .map(|q| q.name().to_string())
            .collect()
    }

    fn get(&self, name: &str) -> Result<f64> {
        match SweepParam::from_name(name) {
            Some(q) => Ok(q.get(&self.coef.params)),
            None => Err(unknown_parameter(self.name(), name, &self.param_names())),
        }
    }

    fn with(&self, name: &str, value: f64) -> Result<Self> {
        match SweepParam::from_name(name) {
            Some(q) => JumperFloor::new(q.apply(self.coef.params, value)?),
            None => Err(unknown_parameter(self.name(), name, &self.param_names())),
        }
    }
}
