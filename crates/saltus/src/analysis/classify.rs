//! The regime label of the motion of any [`Hybrid`] model, and the kept-period run every
//! generic sweep, map and basin computation is made of.
//!
//! The label is the paper model's ([`Classified`]: the same strings, the same map codes, the
//! same inverse [`Classified::from_label`]), decided from the kept periods alone:
//! - bobbing: no group ever leaves contact (no flight time for any group, hence no events);
//! - airborne: no group is ever in contact;
//! - otherwise: chaotic if the largest Lyapunov exponent per period exceeds both
//!   [`CHAOS_THRESHOLD`] and three of its standard errors, else period-`n` jumping where the
//!   Poincare points repeat with period `n` ([`periodicity`]), else long-period
//!   (quasi-periodic or unresolved).
//!
//! For the paper's model ([`crate::models::jumper_floor::JumperFloor`]) this is exactly
//! [`crate::lyapunov::classify`] with [`crate::poincare::periodicity`].
//!
//! The exponents are those of [`crate::analysis::lyapunov::spectrum`] (QR on the exact tangent
//! maps, every period), accumulated over the kept periods of the same run that gives the
//! Poincare points, with the block standard error of [`crate::lyapunov::Lambda1`] (blocks of
//! `keep / 10` periods).

use crate::analysis::lyapunov::BlockMeans;
use crate::error::{Result, check_count};
use crate::hybrid::{HybridEvent, HybridObserver, Propagator};
use crate::system::{Contact, Hybrid, ModeFlow, Space};
use serde::{Deserialize, Serialize};

pub use crate::lyapunov::{CHAOS_THRESHOLD, Classified};
pub use crate::poincare::MAX_PERIOD;

/// Most transient periods of one run.
pub const MAX_TRANSIENT: u64 = crate::simulate::MAX_TRANSIENT;
/// Most kept periods of one run.
pub const MAX_KEEP: u64 = crate::simulate::MAX_PERIODS;

/// The contact history of the kept periods of a run, group by group.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GroupHistory {
    /// Periods observed.
    pub periods: u64,
    /// Events (surfaces switching together count once).
    pub events: u64,
    /// Switches (take-offs and touch-downs) of each group.
    pub group_events: Vec<u64>,
    /// Time each group spent in contact.
    pub contact_time: Vec<f64>,
    /// Time each group spent in flight.
    pub flight_time: Vec<f64>,
}

impl GroupHistory {
    /// An empty history of `surfaces` groups over `periods` periods.
    pub fn new(surfaces: usize, periods: u64) -> Self {
        GroupHistory {
            periods,
            events: 0,
            group_events: vec![0; surfaces],
            contact_time: vec![0.0; surfaces],
            flight_time: vec![0.0; surfaces],
        }
    }

    /// Adds a stretch `[a, b]` of `contact`.
    pub fn segment(&mut self, contact: &impl Contact, a: f64, b: f64) {
        let dt = (b - a).max(0.0);
        for k in 0..self.contact_time.len() {
            if contact.contains(k) {
                self.contact_time[k] += dt;
            } else {
                self.flight_time[k] += dt;
            }
        }
    }

    /// Adds an event.
    pub fn event<C: Contact>(&mut self, e: &HybridEvent<'_, C>) {
        self.events += 1;
        for (k, n) in self.group_events.iter_mut().enumerate() {
            if e.switched.contains(k) {
                *n += 1;
            }
        }
    }

    /// Events per observed period.
    pub fn events_per_period(&self) -> f64 {
        self.events as f64 / self.periods as f64
    }

    /// Switches of each group per observed period.
    pub fn group_events_per_period(&self) -> Vec<f64> {
        self.group_events
            .iter()
            .map(|&n| n as f64 / self.periods as f64)
            .collect()
    }

    /// The fraction of the time each group spent in contact.
    pub fn contact_fraction(&self) -> Vec<f64> {
        self.contact_time
            .iter()
            .zip(&self.flight_time)
            .map(|(c, f)| if c + f > 0.0 { c / (c + f) } else { 0.0 })
            .collect()
    }
}

/// The one place a generic regime label is decided (see the module documentation), from the
/// kept periods' contact history, the largest exponent per period with its standard error
/// (NaN: none) and the periodicity of the Poincare points (0 for none).
pub fn classify(
    history: &GroupHistory,
    lambda1_per_period: f64,
    stderr: f64,
    period: usize,
) -> Classified {
    let bar = crate::lyapunov::chaos_bar(stderr);
    if history.flight_time.iter().all(|&f| f == 0.0) {
        Classified::Bobbing
    } else if history.contact_time.iter().all(|&c| c == 0.0) {
        Classified::Airborne
    } else if lambda1_per_period > bar {
        Classified::Chaotic
    } else if period > 0 {
        Classified::Periodic(period)
    } else {
        Classified::LongPeriod
    }
}

/// The Euclidean distance of two states (for two components, exactly `hypot` as in
/// [`crate::poincare::periodicity`]).
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0_f64, |acc, (x, y)| acc.hypot(x - y))
}

/// The smallest `n <= MAX_PERIOD` with `|P(k + n) - P(k)| < tol` (Euclidean, [`distance`]) for
/// every `k` of the sequence, or 0 where there is none: [`crate::poincare::periodicity`] for
/// states of any dimension.
pub fn periodicity<P: AsRef<[f64]>>(points: &[P], tol: f64) -> usize {
    (1..=MAX_PERIOD.min(points.len().saturating_sub(1)))
        .find(|&n| {
            points
                .iter()
                .zip(&points[n..])
                .all(|(a, b)| distance(a.as_ref(), b.as_ref()) < tol)
        })
        .unwrap_or(0)
}

/// Accumulates all Lyapunov exponents from successive tangent maps, as
/// [`crate::analysis::lyapunov::spectrum`] does (QR every period, `R` with a positive
/// diagonal), with the standard error of the largest from its means over blocks of
/// `periods / 10` periods: the `BlockMeans` of [`crate::lyapunov::Lambda1`].
#[derive(Debug, Clone)]
pub struct Exponents<X: Space> {
    space: X,
    q: X::Matrix,
    r: Vec<f64>,
    sums: Vec<f64>,
    n: u64,
    blocks: BlockMeans,
}

impl<X: Space> Exponents<X> {
    /// A new accumulator in `space` for a run of `periods` periods (blocks of `periods / 10`
    /// periods, at least 1).
    pub fn for_periods(space: X, periods: u64) -> Self {
        let dim = space.dim();
        Exponents {
            space,
            q: space.identity(),
            r: vec![0.0; dim],
            sums: vec![0.0; dim],
            n: 0,
            blocks: BlockMeans::for_periods(periods),
        }
    }

    /// Takes one period's tangent map `DP`.
    pub fn push(&mut self, jacobian: &X::Matrix) {
        self.space.qr_step(jacobian, &mut self.q, &mut self.r);
        for (s, r) in self.sums.iter_mut().zip(&self.r) {
            *s += r.ln();
        }
        self.blocks.push(self.r[0].ln());
        self.n += 1;
    }

    /// The exponents per period so far, in the order of the QR columns (the first is the
    /// largest).
    pub fn per_period(&self) -> Vec<f64> {
        self.sums.iter().map(|s| s / self.n as f64).collect()
    }

    /// The standard error of the largest exponent from the complete blocks (NaN with fewer
    /// than two).
    pub fn stderr(&self) -> f64 {
        self.blocks.stderr()
    }
}

/// How one run is made: `transient` periods discarded from `tau = 0`, `keep` periods kept.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Periods discarded.
    pub transient: u64,
    /// Periods kept (at least 2).
    pub keep: u64,
    /// Periodicity tolerance (Euclidean, in the state's units), `> 0`.
    pub tolerance: f64,
    /// State samples per period, on the grid `tau = j T / samples_per_period`, at which the
    /// maxima of `|x_i|` and `|x_i'|` are taken besides the Poincare points and the events
    /// (0: those only).
    pub samples_per_period: u32,
}

impl RunSpec {
    /// Checks the counts and the tolerance.
    pub fn validate(&self) -> Result<()> {
        check_count(
            "transient",
            self.transient,
            0,
            "must be >= 0",
            MAX_TRANSIENT,
        )?;
        check_count(
            "keep",
            self.keep,
            2,
            "needs at least 2 kept periods",
            MAX_KEEP,
        )?;
        crate::poincare::check_tolerance(self.tolerance)?;
        check_count(
            "samples per period",
            u64::from(self.samples_per_period),
            0,
            "must be >= 0",
            1 << 20,
        )?;
        Ok(())
    }
}

/// A hook given the kept periods' segments (each mode's exact flow over `[a, b]`, in time
/// order) of one run; what it returns is [`Kept::extra`]. For exact extremes of a model's own
/// outputs (a force, an acceleration).
pub type Hook<'a, S> = &'a (dyn Fn(&S, &[(<S as Hybrid>::Flow, f64, f64)]) -> Vec<f64> + Sync);

/// What the kept periods of one run gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kept {
    /// The kept Poincare points `x(j T)` (full state vectors).
    pub poincare: Vec<Vec<f64>>,
    /// Their periodicity ([`periodicity`]; 0 for none up to [`MAX_PERIOD`]).
    pub period: usize,
    /// The label ([`classify`]).
    pub regime: Classified,
    /// The Lyapunov exponents per period over the kept periods (the first is `lambda1`).
    pub exponents: Vec<f64>,
    /// The standard error of `lambda1` per period (NaN: fewer than two blocks).
    pub lambda1_stderr: f64,
    /// The contact history.
    pub history: GroupHistory,
    /// Largest `|x_i|` of each component at the Poincare points, the events and the samples.
    pub max_abs_state: Vec<f64>,
    /// Largest `|x_i'|` (the vector field) of each component at the same points: for the
    /// coupled model the last component is `|w''|`.
    pub max_abs_rate: Vec<f64>,
    /// What the [`Hook`] returned (empty without one).
    pub extra: Vec<f64>,
}

impl Kept {
    /// The largest Lyapunov exponent per period.
    pub fn lambda1(&self) -> f64 {
        self.exponents[0]
    }
}

struct KeptObs<'a, S: Hybrid> {
    sys: &'a S,
    history: GroupHistory,
    dt: f64,
    max_state: Vec<f64>,
    max_rate: Vec<f64>,
    x: Vec<f64>,
    rate: Vec<f64>,
    segments: Option<Vec<(S::Flow, f64, f64)>>,
}

impl<S: Hybrid> KeptObs<'_, S> {
    fn take(&mut self, contact: &S::Contact, tau: f64, x: &[f64]) {
        self.sys.field(contact, tau, x, &mut self.rate);
        for ((m, r), (xi, ri)) in self
            .max_state
            .iter_mut()
            .zip(self.max_rate.iter_mut())
            .zip(x.iter().zip(&self.rate))
        {
            *m = m.max(xi.abs());
            *r = r.max(ri.abs());
        }
    }
}

impl<S: Hybrid> HybridObserver<S::Flow> for KeptObs<'_, S> {
    fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
        let mode = flow.contact();
        self.history.segment(mode, a, b);
        if self.dt > 0.0 {
            let first = (a / self.dt).ceil() as i64;
            let last = (b / self.dt).floor() as i64;
            let mut x = std::mem::take(&mut self.x);
            for j in first..=last {
                let t = j as f64 * self.dt;
                if t >= a && t <= b {
                    flow.state(t, &mut x);
                    self.take(mode, t, &x);
                }
            }
            self.x = x;
        }
        if let Some(s) = self.segments.as_mut() {
            s.push((flow.clone(), a, b));
        }
    }
    fn event(&mut self, e: &HybridEvent<'_, S::Contact>) {
        self.history.event(e);
        self.take(e.contact, e.tau, e.x);
    }
}

/// Runs `spec` on `sys` from `x0` at `tau = 0`: the transient, then the kept periods with
/// their exact tangent maps. The last Poincare point is `kept.poincare.last()`.
pub fn run_kept<S: Hybrid>(
    sys: &S,
    x0: &[f64],
    spec: &RunSpec,
    hook: Option<Hook<'_, S>>,
) -> Result<Kept> {
    spec.validate()?;
    let n = sys.dim();
    if x0.len() != n || x0.iter().any(|v| !v.is_finite()) {
        return Err(crate::Error::InvalidParameter {
            name: "initial state",
            value: x0
                .iter()
                .copied()
                .find(|v| !v.is_finite())
                .unwrap_or(x0.len() as f64),
            requirement: "must have the model's dimension and finite components",
        });
    }
    let t = crate::analysis::section::period_of(sys, "a regime label")?;
    let mut prop = Propagator::new(sys.clone(), 0.0, x0)?;
    for k in 1..=spec.transient {
        prop.advance(k as f64 * t, &mut (), None)?;
    }
    let space = sys.space();
    let mut jac = space.identity();
    let mut obs = KeptObs {
        sys,
        history: GroupHistory::new(sys.surfaces(), spec.keep),
        dt: if spec.samples_per_period > 0 {
            t / f64::from(spec.samples_per_period)
        } else {
            0.0
        },
        max_state: vec![0.0; n],
        max_rate: vec![0.0; n],
        x: vec![0.0; n],
        rate: vec![0.0; n],
        segments: hook.is_some().then(Vec::new),
    };
    let mut lyap = Exponents::for_periods(space, spec.keep);
    let mut poincare = Vec::with_capacity(spec.keep as usize);
    for k in spec.transient + 1..=spec.transient + spec.keep {
        space.set_identity(&mut jac);
        prop.advance(k as f64 * t, &mut obs, Some(&mut jac))?;
        lyap.push(&jac);
        let x = prop.x().to_vec();
        let contact = prop.contact().clone();
        obs.take(&contact, prop.tau(), &x);
        poincare.push(x);
    }
    let period = periodicity(&poincare, spec.tolerance);
    let exponents = lyap.per_period();
    let lambda1_stderr = lyap.stderr();
    let regime = classify(&obs.history, exponents[0], lambda1_stderr, period);
    let extra = match (hook, &obs.segments) {
        (Some(h), Some(s)) => h(sys, s),
        _ => Vec::new(),
    };
    Ok(Kept {
        poincare,
        period,
        regime,
        exponents,
        lambda1_stderr,
        history: obs.history,
        max_abs_state: obs.max_state,
        max_abs_rate: obs.max_rate,
        extra,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodicity_matches_the_2d_one() {
        let pts: Vec<Vec<f64>> = (0..20)
            .map(|i| vec![(i % 3) as f64 * 0.5, -((i % 3) as f64)])
            .collect();
        let p2: Vec<crate::poincare::PoincarePoint> = pts
            .iter()
            .map(|p| crate::poincare::PoincarePoint {
                tau: 0.0,
                z: p[0],
                zdot: p[1],
            })
            .collect();
        assert_eq!(periodicity(&pts, 1e-9), 3);
        assert_eq!(crate::poincare::periodicity(&p2, 1e-9), 3);
        assert_eq!(distance(&[3.0, 4.0], &[0.0, 0.0]), 5.0);
    }

    #[test]
    fn labels() {
        let mut h = GroupHistory::new(2, 10);
        h.segment(&0b11u64, 0.0, 1.0);
        assert_eq!(classify(&h, 1.0, 0.0, 0), Classified::Bobbing);
        let mut a = GroupHistory::new(2, 10);
        a.segment(&0u64, 0.0, 1.0);
        assert_eq!(classify(&a, 1.0, 0.0, 0), Classified::Airborne);
        h.segment(&0b01u64, 1.0, 2.0);
        assert_eq!(classify(&h, 0.02, 0.001, 2), Classified::Chaotic);
        assert_eq!(classify(&h, 0.02, 0.01, 2), Classified::Periodic(2));
        assert_eq!(classify(&h, -0.5, f64::NAN, 0), Classified::LongPeriod);
        assert_eq!(h.contact_fraction(), vec![1.0, 0.5]);
    }
}
