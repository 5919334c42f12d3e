//! The propagator: any [`Hybrid`] model advanced mode by mode with every event located.
//!
//! It strings the exact mode flows of a model together at the events:
//!
//! - From the current flow, the model finds the next event ([`Hybrid::next_break`]: by default
//!   every surface is searched with [`first_up_crossing`], which skips no crossing, and roots
//!   within [`TIE`] of the earliest switch together, [`search_surfaces`]).
//! - The saltation matrices are the identity (the vector field is continuous across every
//!   surface), so the Jacobian over an interval is the product of the modes' state-transition
//!   matrices, and `det = exp(integral of trace A_mode)`.
//! - The flow is restarted at the end of every piece, an event or the end of an
//!   [`Propagator::advance`] call ([`Hybrid::finish`]: in the other mode at an event, in the same
//!   one at a period end, so that the state-transition matrix of a piece is computed over that
//!   piece alone and never underflows on a long stretch of contact). The search result (no
//!   event before `searched`, or the next event) carries over, so a search runs on across the
//!   ends of `advance` calls (the forcing periods) instead of starting again at each.
//! - A flow may be valid on a window only ([`ModeFlow::valid_until`], the crowd engine's
//!   series): the model's search then ends at the window with no surface switched, a piece
//!   end that restarts the flow in its mode and is no event, and no search result beyond a
//!   restarted flow's window carries over.

use crate::Result;
use crate::engine::events::{Probe, first_up_crossing};
use crate::engine::system::{Contact, Hybrid, ModeFlow, Space};

pub use crate::engine::system::TIE;

/// A switching event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridEvent<'a, C> {
    /// The time.
    pub tau: f64,
    /// The surfaces that switched.
    pub switched: &'a C,
    /// The mode after the event.
    pub contact: &'a C,
    /// The state at the event.
    pub x: &'a [f64],
}

impl<C: Contact> HybridEvent<'_, C> {
    /// Whether surface `k` took off here (left contact).
    #[inline(always)]
    pub fn took_off(&self, k: usize) -> bool {
        self.switched.contains(k) && !self.contact.contains(k)
    }
    /// Whether surface `k` touched down here.
    #[inline(always)]
    pub fn touched_down(&self, k: usize) -> bool {
        self.switched.contains(k) && self.contact.contains(k)
    }
}

/// Receives what a propagation passes through, in time order.
pub trait HybridObserver<F: ModeFlow> {
    /// A stretch `[a, b]` of one mode, solved by `flow`.
    fn segment(&mut self, _flow: &F, _a: f64, _b: f64) {}
    /// An event, after the segment it ends.
    fn event(&mut self, _event: &HybridEvent<'_, F::Contact>) {}
}

impl<F: ModeFlow> HybridObserver<F> for () {}

impl<F: ModeFlow, A: HybridObserver<F>, B: HybridObserver<F>> HybridObserver<F> for (A, B) {
    #[inline(always)]
    fn segment(&mut self, flow: &F, a: f64, b: f64) {
        self.0.segment(flow, a, b);
        self.1.segment(flow, a, b);
    }
    #[inline(always)]
    fn event(&mut self, e: &HybridEvent<'_, F::Contact>) {
        self.0.event(e);
        self.1.event(e);
    }
}

impl<F: ModeFlow, A: HybridObserver<F> + ?Sized> HybridObserver<F> for &mut A {
    #[inline(always)]
    fn segment(&mut self, flow: &F, a: f64, b: f64) {
        (**self).segment(flow, a, b);
    }
    #[inline(always)]
    fn event(&mut self, e: &HybridEvent<'_, F::Contact>) {
        (**self).event(e);
    }
}

/// The time each surface spends in contact, accumulated over the segments it observes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactTime {
    /// Per surface.
    pub time: Vec<f64>,
}

impl ContactTime {
    /// Zero for each of `surfaces` surfaces.
    pub fn new(surfaces: usize) -> Self {
        ContactTime {
            time: vec![0.0; surfaces],
        }
    }

    /// Back to zero.
    pub fn reset(&mut self) {
        self.time.iter_mut().for_each(|t| *t = 0.0);
    }
}

impl<F: ModeFlow> HybridObserver<F> for ContactTime {
    #[inline(always)]
    fn segment(&mut self, flow: &F, a: f64, b: f64) {
        for k in flow.contact().iter() {
            self.time[k] += b - a;
        }
    }
}

/// What one call of [`Propagator::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// `integral of trace A_mode`: `log det` of the Jacobian (Liouville).
    pub log_det: f64,
    /// Number of events.
    pub events: u32,
    /// Evaluations of the mode flows: probes of the event search and piece ends (a solver
    /// statistic).
    pub evaluations: u32,
}

/// The exact propagator of a [`Hybrid`] model.
#[derive(Debug, Clone)]
pub struct Propagator<S: Hybrid> {
    sys: S,
    flow: S::Flow,
    tau: f64,
    x: <S::Space as Space>::Vector,
    /// No event ends the current mode in `(flow.tau0, searched]`.
    searched: f64,
    /// The time of the next event, once found, and the surfaces that switch there.
    next: Option<f64>,
    next_switched: S::Contact,
    /// Surfaces on their surface at `flow.tau0` (just switched).
    on_surface: S::Contact,
    /// How far past the end of a call the search looks.
    lookahead: f64,
    /// The storage [`Propagator::advance`] takes the Jacobian's product in, kept between calls.
    spare: Option<<S::Space as Space>::Matrix>,
}

/// The propagator under its earlier name.
pub type HybridPropagator<S> = Propagator<S>;

impl<S: Hybrid> Propagator<S> {
    /// Starts at `(tau, x)` in the mode the state belongs to ([`Hybrid::contact_of`]).
    pub fn new(sys: S, tau: f64, x: &[f64]) -> Result<Self> {
        let contact = sys.contact_of(tau, x);
        Self::with_contact(sys, tau, x, &contact)
    }

    /// Starts at `(tau, x)` in a given mode.
    pub fn with_contact(sys: S, tau: f64, x: &[f64], contact: &S::Contact) -> Result<Self> {
        assert_eq!(x.len(), sys.dim(), "state of the wrong dimension");
        let flow = sys.flow(contact, tau, x)?;
        let lookahead = sys.period().unwrap_or(2.0 * std::f64::consts::PI);
        let x = sys.space().vector(x);
        Ok(Propagator {
            sys,
            flow,
            tau,
            x,
            searched: tau,
            next: None,
            next_switched: S::Contact::default(),
            on_surface: S::Contact::default(),
            lookahead,
            spare: None,
        })
    }

    /// The model.
    pub fn system(&self) -> &S {
        &self.sys
    }

    /// Now.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The state now.
    pub fn x(&self) -> &[f64] {
        self.x.as_ref()
    }

    /// The state now, in the model's own vector type.
    pub fn state(&self) -> &<S::Space as Space>::Vector {
        &self.x
    }

    /// The mode now.
    pub fn contact(&self) -> &S::Contact {
        self.flow.contact()
    }

    /// The current flow.
    pub fn flow(&self) -> &S::Flow {
        &self.flow
    }

    /// Advances to `tau_end` (no-op if it is not later than now), reporting every segment and
    /// event to `obs`, and multiplying the state-transition matrix of every piece into
    /// `jacobian` if given (`J <- Phi J`: pass the identity for the Jacobian of this call).
    #[inline(always)]
    pub fn advance(
        &mut self,
        tau_end: f64,
        obs: &mut impl HybridObserver<S::Flow>,
        jacobian: Option<&mut <S::Space as Space>::Matrix>,
    ) -> Result<Step> {
        match jacobian {
            None => self.advance_pieces(tau_end, obs, None),
            Some(j) => {
                // The product is taken in a matrix of this call's own (moved in, not copied:
                // `spare` holds the storage between calls, so an n-D model allocates nothing), so
                // that a small one stays in registers across the pieces instead of being read
                // and written through `j` at each.
                let spare = match self.spare.take() {
                    Some(m) => m,
                    None => self.sys.space().identity(),
                };
                let mut acc = std::mem::replace(j, spare);
                let step = self.advance_pieces(tau_end, obs, Some(&mut acc));
                self.spare = Some(std::mem::replace(j, acc));
                step
            }
        }
    }

    /// [`Propagator::advance`] with the Jacobian accumulated in `jacobian` directly.
    #[inline(always)]
    fn advance_pieces(
        &mut self,
        tau_end: f64,
        obs: &mut impl HybridObserver<S::Flow>,
        mut jacobian: Option<&mut <S::Space as Space>::Matrix>,
    ) -> Result<Step> {
        let mut step = Step {
            log_det: 0.0,
            events: 0,
            evaluations: 0,
        };
        let none = S::Contact::default();
        while self.tau < tau_end {
            if self.next.is_none() && self.searched < tau_end {
                // Search on to a period past tau_end: the next call needs it.
                let horizon = tau_end + self.lookahead;
                let on = if self.searched == self.flow.tau0() {
                    &self.on_surface
                } else {
                    &none
                };
                let (t, n) = self.sys.next_break(
                    &self.flow,
                    self.searched,
                    horizon,
                    on,
                    &mut self.next_switched,
                );
                step.evaluations += n;
                match t {
                    Some(t) => self.next = Some(t),
                    None => self.searched = horizon,
                }
            }
            let (end, at_break) = match self.next {
                Some(e) if e <= tau_end => (e, true),
                _ => (tau_end, false),
            };
            // A break with no surface switched is the end of the flow's validity (the crowd
            // engine's series window): a piece end, not an event.
            let is_event = at_break && !self.next_switched.is_empty();
            obs.segment(&self.flow, self.tau, end);
            step.log_det += self.flow.trace() * (end - self.tau);
            let switched = if is_event { &self.next_switched } else { &none };
            step.evaluations += self.sys.finish(
                &mut self.flow,
                end,
                switched,
                self.x.as_mut(),
                jacobian.as_deref_mut(),
            )?;
            if is_event {
                obs.event(&HybridEvent {
                    tau: end,
                    switched,
                    contact: self.flow.contact(),
                    x: self.x.as_ref(),
                });
                step.events += 1;
                self.searched = end;
                self.next = None;
                std::mem::swap(&mut self.on_surface, &mut self.next_switched);
            } else {
                self.on_surface.clear();
                if at_break {
                    // The flow was valid to here only: search again from its restart.
                    self.searched = end;
                    self.next = None;
                } else {
                    // A restart at the end of the call may leave a flow valid for less than
                    // what the search covered: no result beyond its validity carries over.
                    let until = self.flow.valid_until();
                    if self.searched > until {
                        self.searched = until.max(end);
                    }
                    if self.next.is_some_and(|e| e > until) {
                        self.next = None;
                        self.searched = until.max(end);
                    }
                }
            }
            self.tau = end;
        }
        Ok(step)
    }
}

/// The default event search of [`Hybrid::next_break`] over `surfaces` surfaces of `flow`: the
/// first upward zero of any surface's event function in `(from, horizon]`, every surface
/// within [`TIE`] of it switching too, or `horizon` with nothing switched; and the probes made.
pub fn search_surfaces<F: ModeFlow>(
    surfaces: usize,
    flow: &F,
    from: f64,
    horizon: f64,
    on_surface: &F::Contact,
    switched: &mut F::Contact,
) -> (Option<f64>, u32) {
    // Scratch on the stack for the few surfaces of groups, on the heap for a crowd.
    const STACK: usize = 16;
    if surfaces <= STACK {
        let mut order = [(0usize, 0.0f64, None::<Probe>); STACK];
        let mut roots = [f64::INFINITY; STACK];
        search_in(
            &mut order[..surfaces],
            &mut roots[..surfaces],
            flow,
            from,
            horizon,
            on_surface,
            switched,
        )
    } else {
        let mut order = vec![(0usize, 0.0f64, None::<Probe>); surfaces];
        let mut roots = vec![f64::INFINITY; surfaces];
        search_in(
            &mut order, &mut roots, flow, from, horizon, on_surface, switched,
        )
    }
}

/// [`search_surfaces`] with its scratch (one entry per surface) given.
#[inline(always)]
fn search_in<F: ModeFlow>(
    order: &mut [(usize, f64, Option<Probe>)],
    roots: &mut [f64],
    flow: &F,
    from: f64,
    horizon: f64,
    on_surface: &F::Contact,
    switched: &mut F::Contact,
) -> (Option<f64>, u32) {
    let surfaces = order.len();
    let mut evaluations = 0;
    // Per surface: its probe at the start (kept for its search: the bound holds over the whole
    // horizon, so over any shorter one too) and the linear estimate of its root.
    for (k, o) in order.iter_mut().enumerate() {
        o.0 = k;
    }
    if surfaces > 1 {
        for (k, est, first) in order.iter_mut() {
            let p = flow.probe(*k, from, horizon);
            evaluations += 1;
            *first = Some(p);
            *est = if on_surface.contains(*k) {
                f64::INFINITY
            } else if p.g >= 0.0 {
                0.0
            } else if p.g1 > 0.0 {
                -p.g / p.g1
            } else {
                f64::MAX
            };
        }
        order.sort_by(|a, b| a.1.total_cmp(&b.1));
    }
    let mut best = f64::INFINITY;
    for (k, _, first) in order.iter_mut() {
        let k = *k;
        let end = if best.is_finite() {
            (best + TIE).min(horizon)
        } else {
            horizon
        };
        let mut kept = first.take();
        let probe = |t: f64| {
            if t == from
                && let Some(p) = kept.take()
            {
                return p;
            }
            evaluations += 1;
            flow.probe(k, t, end)
        };
        if let Some(t) = first_up_crossing(probe, from, end, on_surface.contains(k)) {
            roots[k] = t;
            best = best.min(t);
        }
    }
    switched.clear();
    if best.is_finite() {
        for (k, &r) in roots.iter().enumerate() {
            if r <= best + TIE {
                switched.insert(k);
            }
        }
        (Some(best), evaluations)
    } else {
        (None, evaluations)
    }
}
