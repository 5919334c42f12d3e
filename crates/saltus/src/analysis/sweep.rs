//! Brute-force bifurcation sweeps of any [`Hybrid`] model in any parameter, by name, with
//! continued initial conditions.
//!
//! As in the paper, value `k + 1` starts from the last Poincare point of value `k` (at
//! `tau = 0`), discards [`RunSpec::transient`] periods and keeps [`RunSpec::keep`]; the first
//! value starts from [`SweepConfig::start`] (the model's rest state, [`Hybrid::rest_state`], if
//! none). Each kept run is that of [`crate::analysis::classify`]: the Poincare points (full
//! state vectors), their periodicity, each group's contact fraction and switches per period,
//! the Lyapunov exponents, the label, and what [`Record`] asks for (the sampled maxima of
//! `|x_i|` and `|x_i'|`; each group's exact extremes of `z_k` and `f_k` with their
//! admissibility).
//!
//! Sweeping up and then down ([`Direction::Both`]) exposes hysteresis and coexisting
//! attractors. The two directions are independent and run in parallel; each is sequential, and
//! the extremes of a value's kept periods, which need only its recorded segments, are computed
//! by tasks on the other threads while the flow moves on and put in place by index, so results
//! do not depend on the number of threads.
//!
//! A fixed transient can stop short of the attractor where the convergence to it is slow (a
//! period-1 orbit whose multiplier is near -1 still alternates after 200 periods and is
//! labelled P2). [`SweepConfig::auto`] instead extends each value's transient until the motion
//! has settled, up to a cap ([`AutoTransient`]).

use crate::analysis::classify::{
    Classified, Exponents, GroupHistory, Hook, Kept, Record, RunSpec, check_start, classify,
    distance, extremes_over, keep_periods, periodicity,
};
use crate::analysis::section::period_of;
use crate::engine::propagate::{HybridObserver, Propagator};
use crate::engine::system::{
    Extremes, Hybrid, Space, StateVec, StructureExtremes, unknown_parameter,
};
use crate::engine::watch::{Unwatched, Watch};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// Most values of one sweep.
pub const MAX_VALUES: usize = crate::analysis::grid::MAX_STEPS;

/// The default cap of an automatic transient, in periods.
pub const DEFAULT_AUTO_CAP: u64 = 20_000;

/// Which way to sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Through the values in their order (from `from` to `to`).
    Up,
    /// Through the values in reverse order (from `to` back to `from`).
    Down,
    /// Up, and (independently, in parallel) down.
    Both,
}

/// An automatic transient: each value runs on after its fixed [`RunSpec::transient`] periods
/// until its motion has settled, or the cap is reached.
///
/// After the fixed transient the flow runs on in windows of [`RunSpec::keep`] periods. The
/// window before the first is the last `keep` periods of the fixed transient (when it has that
/// many; otherwise the first window only serves as the previous one of the second). At the end
/// of each window, with `tol` = [`RunSpec::tolerance`], the transient ends if either
/// - (periodic) the window's Poincare points are periodic to `tol` ([`periodicity`] gives
///   `n > 0`) and have converged: each lies within `tol` (Euclidean, [`distance`]) of the point
///   `L = n floor(keep / n)` periods earlier (in this window or the previous one), so the orbit
///   changed by less than `tol` over about `keep` periods, not merely over `n`; and the period
///   will not change as they converge on: with `delta` the largest of those changes and
///   `q = exp(lambda1 L) < 1` the contraction over `L` periods by the window's largest-exponent
///   estimate `lambda1`, the points are within `r = delta q / (1 - q)` of their limit, and
///   they have period `n` to `tol - 2 r` and to `tol + 2 r` alike; or
/// - (Lyapunov) both this window and the previous one are chaotic by [`classify`] (jumping,
///   and the window's largest-exponent estimate above
///   [`crate::analysis::classify::CHAOS_THRESHOLD`] and three of its standard errors) and their
///   estimates agree within their combined standard error, `|l_1 - l_0| <= sqrt(s_0^2 +
///   s_1^2)`. The estimates carry the orthonormal frame over from window to window
///   ([`Exponents::restart`]).
///
/// Otherwise, when a further window would take the transient past `cap` periods in all, the
/// transient ends unsettled ([`TransientEnd::Cap`]). The `keep` periods recorded then follow,
/// exactly as after a fixed transient of [`SweepValue::transient_used`] periods (with fresh
/// exponents, `Q_0 = I`). So a value costs at most `cap + keep` periods.
///
/// This is what separates a slowly converging period-1 orbit from a period-2 one: with a
/// multiplier `mu` near -1 the points alternate by `2A` about the orbit, `A` shrinking by `|mu|`
/// per period, so they repeat every 2 periods to `tol` long before `2A < tol`. Over `L` periods
/// they move by `delta = A (|mu|^-L - 1)`, which can be below `tol` close to the doubling, but
/// with `q = |mu|^L` the bound `r` is then `A`, and to `tol + 2 r > 2A` they are period 1: the
/// transient goes on until `A < tol / 4` and the label is P1. Close enough to a doubling the cap
/// is reached first, and the point says so. Periods over 64 and quasi-periodic motion do not
/// settle and run to the cap. Chaos that is only transient (near a crisis, where escapes take
/// 1e3 to 1e5 periods) can look settled over two windows and stop after one more: there the
/// automatic transient is no better than the fixed one, and the crisis needs the escape-time
/// statistics of [`crate::analysis::crisis`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct AutoTransient {
    /// Most transient periods in all, the fixed ones included: at least
    /// [`RunSpec::transient`], at most [`crate::analysis::classify::MAX_TRANSIENT`].
    pub cap: u64,
}

impl Default for AutoTransient {
    fn default() -> Self {
        AutoTransient {
            cap: DEFAULT_AUTO_CAP,
        }
    }
}

impl AutoTransient {
    /// Checks the cap against the fixed transient: `transient <= cap <= MAX_TRANSIENT`.
    pub fn validate(&self, transient: u64) -> Result<()> {
        crate::error::check_count(
            "transient cap",
            self.cap,
            transient,
            "must be at least the fixed transient",
            crate::analysis::classify::MAX_TRANSIENT,
        )
    }
}

/// How the transient of one value ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransientEnd {
    /// After the fixed [`RunSpec::transient`] periods (no automatic transient; nothing was
    /// checked).
    Fixed,
    /// Automatic: the Poincare sequence converged onto a periodic one.
    Periodic,
    /// Automatic: the largest-Lyapunov estimate of a chaotic motion settled.
    Lyapunov,
    /// Automatic: the cap was reached before either.
    Cap,
}

impl TransientEnd {
    /// The name the outputs write: `fixed`, `periodic`, `lyapunov` or `cap`.
    pub fn name(self) -> &'static str {
        match self {
            TransientEnd::Fixed => "fixed",
            TransientEnd::Periodic => "periodic",
            TransientEnd::Lyapunov => "lyapunov",
            TransientEnd::Cap => "cap",
        }
    }
}

/// What a sweep computes (the model is given beside it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// The swept parameter's name ([`Hybrid::param_names`]).
    pub param: String,
    /// Its values, in the order of the upward direction (from `from` to `to`; see [`values`]).
    pub values: Vec<f64>,
    /// Direction.
    pub direction: Direction,
    /// How each value is run: the (fixed) transient, the kept periods, the tolerance, samples.
    pub run: RunSpec,
    /// What each value's kept periods record.
    pub record: Record,
    /// An automatic transient, if any (after the fixed one).
    pub auto: Option<AutoTransient>,
    /// The state the first value of each direction starts from at `tau = 0` (the model's rest
    /// state if `None`).
    pub start: Option<Vec<f64>>,
}

impl SweepConfig {
    /// A sweep of `param` over `values` upwards with the fixed transient of `run`, from rest,
    /// recording the sampled maxima.
    pub fn new(param: &str, values: Vec<f64>, run: RunSpec) -> Self {
        SweepConfig {
            param: param.to_string(),
            values,
            direction: Direction::Up,
            run,
            record: Record::SAMPLED,
            auto: None,
            start: None,
        }
    }

    /// Checks the run, the record, the automatic transient's cap and the start against `sys`
    /// (the values are checked by [`models_at`]).
    pub fn validate<S: Hybrid>(&self, sys: &S) -> Result<()> {
        self.run.validate()?;
        self.checked(sys)
    }

    /// [`SweepConfig::validate`] without the run, which the caller has checked.
    fn checked<S: Hybrid>(&self, sys: &S) -> Result<()> {
        self.record.validate()?;
        if let Some(a) = self.auto {
            a.validate(self.run.transient)?;
        }
        if let Some(x) = &self.start {
            check_start(sys, x)?;
        }
        Ok(())
    }
}

/// The result at one parameter value: its kept run and how its transient ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepValue {
    /// The parameter value.
    pub value: f64,
    /// What the kept periods gave (Poincare points, label, exponents, history, the records).
    pub kept: Kept,
    /// Periods discarded before the kept ones: [`RunSpec::transient`], or with an
    /// [`AutoTransient`] the periods it ran to (at most its cap).
    pub transient_used: u64,
    /// How the transient ended.
    pub transient_end: TransientEnd,
}

impl SweepValue {
    /// False only where an automatic transient reached its cap unsettled (the label may then
    /// be that of a transient). True after a fixed transient, which is not checked.
    pub fn settled(&self) -> bool {
        self.transient_end != TransientEnd::Cap
    }
}

/// A change of regime label between two neighbouring values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Direction of the sweep that saw it.
    pub direction: Direction,
    /// Label before (in the sweep's order).
    pub from: String,
    /// Label after.
    pub to: String,
    /// The two values that bracket it, in increasing order.
    pub between: [f64; 2],
}

/// A whole sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// The upward direction, in the order of [`SweepConfig::values`] (if run).
    pub up: Vec<SweepValue>,
    /// The downward direction, in the reverse order (if run).
    pub down: Vec<SweepValue>,
    /// Label changes along each direction, up first.
    pub transitions: Vec<Transition>,
}

/// A flat view of one value of a sweep, with the sampled maxima ([`sweep`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// The parameter value.
    pub value: f64,
    /// The kept Poincare points (full state vectors).
    pub poincare: Vec<Vec<f64>>,
    /// Their periodicity (0 for none up to 64).
    pub period: usize,
    /// The label.
    pub regime: Classified,
    /// Largest Lyapunov exponent per period over the kept periods.
    pub lambda1: f64,
    /// Its standard error (NaN with fewer than two blocks).
    pub lambda1_stderr: f64,
    /// Events per kept period (surfaces switching together count once).
    pub events_per_period: f64,
    /// Switches of each group per kept period.
    pub group_events_per_period: Vec<f64>,
    /// Fraction of the kept time each group spent in contact.
    pub contact_fraction: Vec<f64>,
    /// Largest `|x_i|` of each state component over the kept periods (at the Poincare points,
    /// the events and the samples of [`RunSpec::samples_per_period`]).
    pub max_abs_state: Vec<f64>,
    /// Largest `|x_i'|` of each component at the same points (`|w''|` for the structure).
    pub max_abs_rate: Vec<f64>,
    /// What the sweep's [`Hook`] returned (empty without one).
    pub extra: Vec<f64>,
}

impl SweepPoint {
    /// The point of a kept run at `value`.
    pub fn from_kept(value: f64, k: Kept) -> Self {
        SweepPoint {
            value,
            period: k.period,
            regime: k.regime,
            lambda1: k.exponents[0],
            lambda1_stderr: k.lambda1_stderr,
            events_per_period: k.history.events_per_period(),
            group_events_per_period: k.history.group_events_per_period(),
            contact_fraction: k.history.contact_fraction(),
            max_abs_state: k.max_abs_state,
            max_abs_rate: k.max_abs_rate,
            extra: k.extra,
            poincare: k.poincare.iter().map(|p| p.to_vec()).collect(),
        }
    }
}

impl From<SweepValue> for SweepPoint {
    fn from(v: SweepValue) -> Self {
        SweepPoint::from_kept(v.value, v.kept)
    }
}

/// The bytes a sweep's records take in memory, estimated before it runs from the model's
/// dimension and surfaces, as [`crate::analysis::simulate::run_bytes`] estimates a run's: per
/// value and direction its record ([`SweepValue`]) with `keep` Poincare points, the exponents,
/// the maxima and each surface's extremes, and the model of each value in flight. The models
/// are built one value at a time where they are run (never one per value at once, which for a
/// crowd of many groups, each model with its table of `2^K` modes, exhausted memory before
/// the first value ran), so their heap does not grow with the values. A lower bound (the
/// contact history is not counted).
pub fn sweep_bytes<S: Hybrid>(sys: &S, cfg: &SweepConfig) -> u64 {
    use std::mem::size_of;
    let dim = sys.dim() as u64;
    let spill = if dim > 4 { 8 * dim } else { 0 };
    let point = size_of::<crate::engine::system::StateVec>() as u64 + spill;
    let record = size_of::<SweepValue>() as u64
        + cfg.run.keep.saturating_mul(point)
        + 8 * 3 * dim
        + sys.surfaces() as u64 * size_of::<Extremes>() as u64;
    let n = cfg.values.len() as u64;
    let directions = if cfg.direction == Direction::Both {
        2
    } else {
        1
    };
    (directions * size_of::<S>() as u64)
        .saturating_add(n.saturating_mul(directions).saturating_mul(record))
}

/// Refuses a sweep whose [`sweep_bytes`] exceed [`crate::analysis::simulate::MAX_RUN_BYTES`]
/// (the limit of one run's records), with the estimate in the error.
pub fn check_sweep_bytes<S: Hybrid>(sys: &S, cfg: &SweepConfig) -> Result<()> {
    use crate::analysis::simulate::MAX_RUN_BYTES;
    let bytes = sweep_bytes(sys, cfg);
    if bytes > MAX_RUN_BYTES {
        return Err(Error::TooLarge {
            what: "bytes of memory the sweep's models and records would take (estimated)",
            requested: bytes,
            limit: MAX_RUN_BYTES,
        });
    }
    Ok(())
}

/// Checks that `sys` takes `param` at each of `values` (each model built and dropped, so that
/// memory does not grow with the values), or the first error: an unknown name gives
/// [`Error::UnknownParameter`] even for an empty list.
pub fn check_values<S: Hybrid>(sys: &S, param: &str, values: &[f64]) -> Result<()> {
    let names = sys.param_names();
    if !names.iter().any(|n| n == param) {
        return Err(unknown_parameter(sys.name(), param, &names));
    }
    if values.len() > MAX_VALUES {
        return Err(Error::TooLarge {
            what: "sweep values",
            requested: values.len() as u64,
            limit: MAX_VALUES as u64,
        });
    }
    values
        .iter()
        .try_for_each(|&v| sys.with(param, v).map(drop))
}

/// The model with `param` set to each of `values` (validated), or the first error: an unknown
/// name gives [`Error::UnknownParameter`] even for an empty list. All are held at once: a
/// sweep builds each where it runs it ([`check_values`]).
pub fn models_at<S: Hybrid>(sys: &S, param: &str, values: &[f64]) -> Result<Vec<S>> {
    let names = sys.param_names();
    if !names.iter().any(|n| n == param) {
        return Err(unknown_parameter(sys.name(), param, &names));
    }
    if values.len() > MAX_VALUES {
        return Err(Error::TooLarge {
            what: "sweep values",
            requested: values.len() as u64,
            limit: MAX_VALUES as u64,
        });
    }
    values.iter().map(|&v| sys.with(param, v)).collect()
}

/// Sweeps `param` over `values` (in the order given) from the rest state of `sys`, continuing
/// initial conditions, recording the sampled maxima.
pub fn sweep<S: Hybrid>(
    sys: &S,
    param: &str,
    values: &[f64],
    config: &RunSpec,
) -> Result<Vec<SweepPoint>> {
    sweep_with_hook(sys, param, values, config, None)
}

/// [`sweep`], calling `hook` on the kept segments of every value ([`SweepPoint::extra`]).
pub fn sweep_with_hook<S: Hybrid>(
    sys: &S,
    param: &str,
    values: &[f64],
    config: &RunSpec,
    hook: Option<Hook<'_, S>>,
) -> Result<Vec<SweepPoint>> {
    let cfg = SweepConfig::new(param, values.to_vec(), *config);
    let s = sweep_with(sys, &cfg, hook, &Unwatched)?;
    Ok(s.up.into_iter().map(SweepPoint::from).collect())
}

/// Runs the sweep `cfg` of `sys`: each direction it asks for (the two of [`Direction::Both`] in
/// parallel), with the fixed or the automatic transient, calling `hook` on the kept segments
/// of every value ([`Kept::extra`]) and `watch`'s tick after each value (for progress bars), checking it before each value and every
/// period.
pub fn sweep_with<S: Hybrid>(
    sys: &S,
    cfg: &SweepConfig,
    hook: Option<Hook<'_, S>>,
    watch: &dyn Watch,
) -> Result<Sweep> {
    cfg.run.validate()?;
    sweep_validated(sys, cfg, hook, watch)
}

/// [`sweep_with`] of a run the caller has validated (the paper's rules, which allow one kept
/// period, differ from [`RunSpec::validate`]).
pub(crate) fn sweep_validated<S: Hybrid>(
    sys: &S,
    cfg: &SweepConfig,
    hook: Option<Hook<'_, S>>,
    watch: &dyn Watch,
) -> Result<Sweep> {
    cfg.checked(sys)?;
    check_sweep_bytes(sys, cfg)?;
    check_values(sys, &cfg.param, &cfg.values)?;
    let n = cfg.values.len();
    let up = || direction(sys, &cfg.values, (0..n).collect(), cfg, hook, watch);
    let down = || direction(sys, &cfg.values, (0..n).rev().collect(), cfg, hook, watch);
    let (up, down) = match cfg.direction {
        Direction::Up => (up()?, Vec::new()),
        Direction::Down => (Vec::new(), down()?),
        Direction::Both => {
            let (u, d) = rayon::join(up, down);
            (u?, d?)
        }
    };
    let mut transitions = transitions_of(Direction::Up, &up);
    transitions.extend(transitions_of(Direction::Down, &down));
    Ok(Sweep {
        up,
        down,
        transitions,
    })
}

/// The label changes along one direction's values.
pub fn transitions_of(direction: Direction, points: &[SweepValue]) -> Vec<Transition> {
    points
        .windows(2)
        .filter(|w| w[0].kept.regime != w[1].kept.regime)
        .map(|w| {
            let (a, b) = (w[0].value, w[1].value);
            Transition {
                direction,
                from: w[0].kept.regime.label(),
                to: w[1].kept.regime.label(),
                between: [a.min(b), a.max(b)],
            }
        })
        .collect()
}

/// What the extremes of a value's kept periods come to, once a task has computed them.
type Slot = Mutex<Option<(Vec<Extremes>, Option<StructureExtremes>)>>;

/// One direction: the values `values[i]` of `sys` with `cfg.param` set to each, for `i` in
/// `order`, continuing initial conditions from [`SweepConfig::start`]; each value's model is
/// built where it is run and dropped after it (with its deferred extremes).
fn direction<S: Hybrid>(
    sys: &S,
    values: &[f64],
    order: Vec<usize>,
    cfg: &SweepConfig,
    hook: Option<Hook<'_, S>>,
    watch: &dyn Watch,
) -> Result<Vec<SweepValue>> {
    let defer = cfg.record.extremes;
    let slots: Vec<Slot> = if defer {
        order.iter().map(|_| Mutex::new(None)).collect()
    } else {
        Vec::new()
    };
    let mut out = Vec::with_capacity(order.len());
    // The deferred extremes in flight, each holding its value's model and kept segments: at
    // most a few per thread, so that a sweep whose extremes cost more than its propagation
    // (16 groups: exact extremes of every group on every stretch) does not queue one model per
    // value (a 16-group model holds its table of 2^16 modes: the queue grew by about 115 MB a
    // second). Beyond that the loop takes the value's extremes itself, which also paces it;
    // the extremes are the same wherever they are taken.
    let in_flight = std::sync::atomic::AtomicUsize::new(0);
    let max_in_flight = 2 * rayon::current_num_threads().max(1);
    rayon::scope(|scope| -> Result<()> {
        let mut start: Option<Vec<f64>> = cfg.start.clone();
        for (j, &i) in order.iter().enumerate() {
            watch.check()?;
            let model = sys.with(&cfg.param, values[i])?;
            let m = &model;
            let x0 = start.take().unwrap_or_else(|| m.rest_state());
            let t = period_of(m, "a regime label")?;
            let mut prop = Propagator::new(m.clone(), 0.0, &x0)?;
            let (used, end) = run_transient(m, &mut prop, t, &cfg.run, cfg.auto, watch)?;
            let (kept, segments) = keep_periods(
                m,
                &mut prop,
                used,
                &cfg.run,
                &cfg.record,
                defer,
                hook,
                watch,
            )?;
            start = Some(prop.x().to_vec());
            if let (true, Some(segments)) = (defer, segments) {
                use std::sync::atomic::Ordering;
                let slot = &slots[j];
                if in_flight.load(Ordering::Acquire) >= max_in_flight {
                    let e = extremes_over(&model, &segments);
                    *slot.lock().expect("no panics while holding it") = Some(e);
                } else {
                    in_flight.fetch_add(1, Ordering::AcqRel);
                    let in_flight = &in_flight;
                    scope.spawn(move |_| {
                        let e = extremes_over(&model, &segments);
                        *slot.lock().expect("no panics while holding it") = Some(e);
                        drop((model, segments));
                        in_flight.fetch_sub(1, Ordering::AcqRel);
                    });
                }
            }
            out.push(SweepValue {
                value: values[i],
                kept,
                transient_used: used,
                transient_end: end,
            });
            watch.tick();
        }
        Ok(())
    })?;
    for (v, slot) in out.iter_mut().zip(slots) {
        let e = slot.into_inner().expect("no panics while holding it");
        v.kept
            .set_extremes(&cfg.record, e.expect("every task has run"));
    }
    Ok(out)
}

/// One window of an automatic transient.
struct Window {
    points: Vec<StateVec>,
    period: usize,
    lambda1: f64,
    stderr: f64,
    regime: Classified,
}

/// Runs the periods `first + 1 ..= first + count` (period `t`), reporting them to `obs` and
/// their tangent maps to `lambda`, and returns their Poincare points.
fn advance_periods<S: Hybrid>(
    prop: &mut Propagator<S>,
    t: f64,
    first: u64,
    count: u64,
    obs: &mut impl HybridObserver<S::Flow>,
    lambda: &mut Exponents<S::Space>,
) -> Result<Vec<StateVec>> {
    let space = prop.system().space();
    let mut jac = space.identity();
    let mut points = Vec::with_capacity(count as usize);
    for n in first + 1..=first + count {
        space.set_identity(&mut jac);
        prop.advance(n as f64 * t, obs, Some(&mut jac))?;
        lambda.push(&jac);
        points.push(StateVec::from_slice(prop.x()));
    }
    Ok(points)
}

/// Runs the periods `first + 1 ..= first + keep` as a window.
fn run_window<S: Hybrid>(
    prop: &mut Propagator<S>,
    t: f64,
    first: u64,
    keep: u64,
    tol: f64,
    lambda: &mut Exponents<S::Space>,
) -> Result<Window> {
    let mut history = GroupHistory::new(prop.system().surfaces(), keep);
    lambda.restart();
    let points = advance_periods(prop, t, first, keep, &mut history, lambda)?;
    let n = periodicity(&points, tol);
    let (lambda1, stderr) = (lambda.lambda1(), lambda.stderr());
    Ok(Window {
        regime: classify(&history, lambda1, stderr, n),
        points,
        period: n,
        lambda1,
        stderr,
    })
}

/// Whether `cur` has converged onto a periodic sequence whose period its label will keep (see
/// [`AutoTransient`]): periodic to `tol` with period `n`; each point within `tol` of the one
/// `L = n floor(keep / n)` periods earlier (in `prev` or `cur`), the largest such change being
/// `delta`; contracting, `q = exp(lambda1 L) < 1`; and of the same period `n` to `tol - 2 r` and
/// to `tol + 2 r`, where `r = delta q / (1 - q)` bounds the distance of the points from their
/// limit (the sum of the changes still to come, each `q` times the one before).
fn converged(prev: &Window, cur: &Window, tol: f64) -> bool {
    let keep = cur.points.len();
    let n = cur.period;
    if n == 0 || prev.points.len() != keep {
        return false;
    }
    let lag = n * (keep / n);
    let at = |i: usize| {
        if i < keep {
            &prev.points[i]
        } else {
            &cur.points[i - keep]
        }
    };
    let delta = (keep..2 * keep)
        .map(|i| distance(at(i), at(i - lag)))
        .fold(0.0, f64::max);
    let q = (cur.lambda1 * lag as f64).exp();
    if !(delta < tol && q < 1.0) {
        return false;
    }
    let r = delta * q / (1.0 - q);
    periodicity(&cur.points, tol - 2.0 * r) == n && periodicity(&cur.points, tol + 2.0 * r) == n
}

/// Whether two successive chaotic windows' largest-exponent estimates agree within their
/// combined standard error.
fn lyapunov_settled(prev: &Window, cur: &Window) -> bool {
    prev.regime == Classified::Chaotic
        && cur.regime == Classified::Chaotic
        && (cur.lambda1 - prev.lambda1).abs() <= prev.stderr.hypot(cur.stderr)
}

/// Runs the transient of one value from the start of `prop` (a propagator of `sys` at
/// `tau = 0`, period `t`; see [`AutoTransient`]): the periods discarded and how it ended.
fn run_transient<S: Hybrid>(
    sys: &S,
    prop: &mut Propagator<S>,
    t: f64,
    run: &RunSpec,
    auto: Option<AutoTransient>,
    watch: &dyn Watch,
) -> Result<(u64, TransientEnd)> {
    let Some(auto) = auto else {
        for n in 1..=run.transient {
            watch.check()?;
            prop.advance(n as f64 * t, &mut (), None)?;
        }
        return Ok((run.transient, TransientEnd::Fixed));
    };
    let (keep, tol) = (run.keep, run.tolerance);
    let mut lambda = Exponents::for_periods(sys.space(), keep);
    // The last `keep` periods of the fixed transient are the window before the first.
    let quiet = run.transient.saturating_sub(keep);
    for n in 1..=quiet {
        watch.check()?;
        prop.advance(n as f64 * t, &mut (), None)?;
    }
    let mut used = quiet;
    let mut prev = None;
    if run.transient >= keep {
        prev = Some(run_window(prop, t, used, keep, tol, &mut lambda)?);
        used += keep;
    } else {
        for n in used + 1..=run.transient {
            watch.check()?;
            prop.advance(n as f64 * t, &mut (), None)?;
        }
        used = run.transient;
    }
    while used + keep <= auto.cap {
        watch.check()?;
        let cur = run_window(prop, t, used, keep, tol, &mut lambda)?;
        used += keep;
        if let Some(p) = &prev {
            if converged(p, &cur, tol) {
                return Ok((used, TransientEnd::Periodic));
            }
            if lyapunov_settled(p, &cur) {
                return Ok((used, TransientEnd::Lyapunov));
            }
        }
        prev = Some(cur);
    }
    Ok((used, TransientEnd::Cap))
}

/// The values `from + k (to - from) / (n - 1)`, `k = 0..n`, the last exactly `to` (as the map
/// axes give them).
pub fn values(from: f64, to: f64, n: usize) -> Result<Vec<f64>> {
    crate::analysis::grid::check_range("values", (from, to, n))?;
    Ok((0..n)
        .map(|k| crate::analysis::grid::grid_value((from, to, n), k))
        .collect())
}

// ---------------------------------------------------------------------------------------------
// The report: one record of a sweep for every model (the CLI's `--json`, `--out` and text, and
// the Python package's result)
// ---------------------------------------------------------------------------------------------

/// The SI scale of a structure's response, where a report gives it: `w` in mm and `w''` in
/// m/s^2 (a scenario's [`crate::engineering::units`] scale, passed in so that no analysis
/// depends on the engineering layer).
pub struct StructureSi<'a> {
    /// `w` (in `y_s`) in mm.
    pub millimetres: &'a dyn Fn(f64) -> f64,
    /// `w''` (in `g`) in m/s^2.
    pub acceleration: &'a dyn Fn(f64) -> f64,
}

/// One group's (surface's) values at a sweep point.
#[derive(Debug, Clone, Serialize)]
pub struct GroupRecord {
    /// Its switches per kept period.
    pub events_per_period: f64,
    /// The fraction of the kept time it spent in contact.
    pub contact_ratio: f64,
    /// `min f_k` over the kept periods (exact), where the sweep recorded extremes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f_min: Option<f64>,
    /// `max f_k`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f_max: Option<f64>,
    /// `max z_k` (the jump height).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z_max: Option<f64>,
    /// `min z_k` (the deepest compression).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z_min: Option<f64>,
    /// Its admissibility, where the sweep judged it.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub admissible: Option<crate::analysis::simulate::AdmissibilityReport>,
}

/// One value of a sweep as a report gives it.
#[derive(Debug, Clone, Serialize)]
pub struct PointRecord {
    /// `up` or `down`.
    pub direction: &'static str,
    /// The parameter's value.
    pub value: f64,
    /// Its SI value, where the parameter has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_value: Option<f64>,
    /// The periodicity of the kept Poincare points (0 for none up to 64).
    pub period: usize,
    /// The regime label.
    pub regime: String,
    /// The kept Poincare points.
    pub poincare: Vec<Vec<f64>>,
    /// `min f` over every group and the kept periods (exact), where extremes were recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f_min: Option<f64>,
    /// `max f` over every group.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f_max: Option<f64>,
    /// `max z` over every group (the highest jump).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z_max: Option<f64>,
    /// `min z` over every group (the deepest compression).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z_min: Option<f64>,
    /// The admissibility of every group together (`f_min`, `z_min` over all), where judged.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub admissible: Option<crate::analysis::simulate::AdmissibilityReport>,
    /// The periods discarded before the kept ones.
    pub transient_used: u64,
    /// False only where an automatic transient reached its cap unsettled.
    pub settled: bool,
    /// How the transient ended.
    pub transient_end: TransientEnd,
    /// The largest Lyapunov exponent per period over the kept periods.
    pub lambda1: f64,
    /// Its standard error (NaN with fewer than two blocks).
    pub lambda1_stderr: f64,
    /// Events per kept period (surfaces switching together count once).
    pub events_per_period: f64,
    /// Each group's values, group 1 first.
    pub groups: Vec<GroupRecord>,
    /// The largest `|x_i|` of each component at the Poincare points, events and samples (lower
    /// bounds of the maxima), where the run has dense samples ([`Record::max_abs`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub x_absmax: Vec<f64>,
    /// The largest `|x_i'|` at the same points, where recorded.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub xdot_absmax: Vec<f64>,
    /// `max |w|` over the kept periods (exact, in `y_s`), for a model with a structure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w_absmax: Option<f64>,
    /// `max |w''|` (exact, in `g`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wddot_absmax: Option<f64>,
    /// `max |w|` in mm, with an SI scale.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w_absmax_mm: Option<f64>,
    /// `max |w''|` in m/s^2, with an SI scale.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wddot_absmax_m_s2: Option<f64>,
}

/// A regime transition as a report gives it: `direction`, `before`, `after`, `between`.
#[derive(Debug, Clone, Serialize)]
pub struct TransitionRecord {
    /// The direction that saw it.
    pub direction: Direction,
    /// The label before (in the sweep's order).
    pub before: String,
    /// The label after.
    pub after: String,
    /// The two values that bracket it, in increasing order.
    pub between: [f64; 2],
}

/// Everything a sweep found, as the CLI's `--json` and the Python package report it for every
/// model.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The scenario file the model came from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The model's name.
    pub model: &'static str,
    /// The swept parameter.
    pub param: String,
    /// Its SI name, where it has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_param: Option<String>,
    /// The first value.
    pub start: f64,
    /// The last value.
    pub stop: f64,
    /// The first value's SI value, where the parameter has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_start: Option<f64>,
    /// The last value's SI value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_stop: Option<f64>,
    /// The number of values.
    pub steps: usize,
    /// The fixed transient.
    pub transient: u64,
    /// The automatic transient's cap, if one was used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient_cap: Option<u64>,
    /// The kept periods.
    pub periods: u64,
    /// The names of the state's components.
    pub state_names: Vec<String>,
    /// Every value, the up direction first (in increasing order), then the down one (in
    /// decreasing order).
    pub points: Vec<PointRecord>,
    /// The label changes, up first.
    pub transitions: Vec<TransitionRecord>,
}

impl Sweep {
    /// The sweep's report for the model `sys` and configuration `cfg` it was computed with, with
    /// the parameter's SI view `si`, the structure's SI scale `structure_si` and the scenario
    /// file `scenario` where there are any.
    pub fn report<S: Hybrid>(
        &self,
        sys: &S,
        cfg: &SweepConfig,
        si: Option<&crate::analysis::SiView>,
        structure_si: Option<&StructureSi>,
        scenario: Option<&str>,
    ) -> Report {
        let point = |direction: &'static str, v: &SweepValue| {
            let k = &v.kept;
            let ext = &k.extremes;
            let recorded = !ext.is_empty();
            let over =
                |f: fn(&Extremes) -> f64, pick: fn(f64, f64) -> f64| ext.iter().map(f).reduce(pick);
            let (f_min, z_min) = (over(|e| e.f_min, f64::min), over(|e| e.z_min, f64::min));
            let limits = cfg.record.admissibility;
            let events = k.history.group_events_per_period();
            let contact = k.history.contact_fraction();
            let groups = (0..events.len())
                .map(|g| GroupRecord {
                    events_per_period: events[g],
                    contact_ratio: contact[g],
                    f_min: ext.get(g).map(|e| e.f_min),
                    f_max: ext.get(g).map(|e| e.f_max),
                    z_max: ext.get(g).map(|e| e.z_max),
                    z_min: ext.get(g).map(|e| e.z_min),
                    admissible: k.admissible.get(g).copied(),
                })
                .collect();
            let w = k.structure.map(|s| s.w_max_abs);
            let wddot = k.structure.map(|s| s.wddot_max_abs);
            PointRecord {
                direction,
                value: v.value,
                si_value: si.and_then(|s| (s.value)(v.value)),
                period: k.period,
                regime: k.regime.label(),
                poincare: k.poincare.iter().map(|p| p.to_vec()).collect(),
                f_min,
                f_max: over(|e| e.f_max, f64::max),
                z_max: over(|e| e.z_max, f64::max),
                z_min,
                admissible: match (limits, f_min, z_min) {
                    (Some(l), Some(f), Some(z)) if recorded => Some(
                        crate::analysis::simulate::AdmissibilityReport::judge(l, f, z),
                    ),
                    _ => None,
                },
                transient_used: v.transient_used,
                settled: v.settled(),
                transient_end: v.transient_end,
                lambda1: k.exponents[0],
                lambda1_stderr: k.lambda1_stderr,
                events_per_period: k.history.events_per_period(),
                groups,
                x_absmax: k.max_abs_state.clone(),
                xdot_absmax: k.max_abs_rate.clone(),
                w_absmax: w.filter(|_| structure_si.is_none()),
                wddot_absmax: wddot.filter(|_| structure_si.is_none()),
                w_absmax_mm: structure_si.and_then(|s| w.map(|x| (s.millimetres)(x))),
                wddot_absmax_m_s2: structure_si.and_then(|s| wddot.map(|x| (s.acceleration)(x))),
            }
        };
        let points = self
            .up
            .iter()
            .map(|v| point("up", v))
            .chain(self.down.iter().map(|v| point("down", v)))
            .collect();
        let (start, stop) = match (cfg.values.first(), cfg.values.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => (f64::NAN, f64::NAN),
        };
        Report {
            scenario: scenario.map(str::to_string),
            model: sys.name(),
            param: cfg.param.clone(),
            si_param: si.map(|s| s.name.to_string()),
            start,
            stop,
            si_start: si.and_then(|s| (s.value)(start)),
            si_stop: si.and_then(|s| (s.value)(stop)),
            steps: cfg.values.len(),
            transient: cfg.run.transient,
            transient_cap: cfg.auto.map(|a| a.cap),
            periods: cfg.run.keep,
            state_names: sys.state_names(),
            points,
            transitions: self
                .transitions
                .iter()
                .map(|t| TransitionRecord {
                    direction: t.direction,
                    before: t.from.clone(),
                    after: t.to.clone(),
                    between: t.between,
                })
                .collect(),
        }
    }
}

impl Report {
    /// The sweep as a table, one row per kept Poincare point: `direction`, the parameter (named
    /// by it), its SI value (named by its SI name, where it has one), `k` (the point's index),
    /// the state's components, then the value's `period`, `regime`, `f_min`, `f_max`, `z_max`,
    /// `f_ok`, `z_ok` (where extremes were recorded), `transient_used`, `settled`,
    /// `transient_end`, `lambda1`, `events_per_period`, with several groups each group's
    /// `group<k>_f_min`, `group<k>_f_max`, `group<k>_z_max`, `group<k>_contact_ratio`, and for a
    /// structure `w_absmax`, `wddot_absmax` (or `w_absmax_mm`, `wddot_absmax_m_s2` with an SI
    /// scale). `metadata` goes into the table.
    pub fn table(&self, metadata: Vec<(String, String)>) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table};
        let rows = || {
            self.points
                .iter()
                .flat_map(|p| p.poincare.iter().enumerate().map(move |(k, q)| (p, k, q)))
        };
        let f = |g: &dyn Fn(&PointRecord) -> f64| rows().map(|r| g(r.0)).collect::<Vec<f64>>();
        let (mut direction, mut regime, mut end) =
            (Labels::default(), Labels::default(), Labels::default());
        for (p, _, _) in rows() {
            direction.push(p.direction);
            regime.push(&p.regime);
            end.push(p.transient_end.name());
        }
        let mut t = Table::new(metadata)
            .with("direction", direction)?
            .with(&self.param, f(&|p| p.value))?;
        if let Some(n) = &self.si_param {
            t.push(
                n,
                rows().map(|r| r.0.si_value).collect::<Vec<Option<f64>>>(),
            )?;
        }
        t.push("k", rows().map(|r| r.1 as u64).collect::<Vec<u64>>())?;
        let state: Vec<Vec<f64>> = rows().map(|r| r.2.clone()).collect();
        t.push_rows(&self.state_names, &state)?;
        t.push(
            "period",
            rows().map(|r| r.0.period as u64).collect::<Vec<u64>>(),
        )?;
        t.push("regime", regime)?;
        let opt = |g: &dyn Fn(&PointRecord) -> Option<f64>| {
            rows()
                .map(|r| g(r.0).unwrap_or(f64::NAN))
                .collect::<Vec<f64>>()
        };
        let extremes = self.points.iter().all(|p| p.f_min.is_some());
        if extremes && !self.points.is_empty() {
            t.push("f_min", opt(&|p| p.f_min))?;
            t.push("f_max", opt(&|p| p.f_max))?;
            t.push("z_max", opt(&|p| p.z_max))?;
        }
        if self.points.iter().all(|p| p.admissible.is_some()) && !self.points.is_empty() {
            let ok = |g: fn(&crate::analysis::simulate::AdmissibilityReport) -> bool| {
                rows()
                    .map(|r| r.0.admissible.as_ref().is_some_and(g))
                    .collect::<Vec<bool>>()
            };
            t.push("f_ok", ok(|a| a.force_ok))?;
            t.push("z_ok", ok(|a| a.compression_ok))?;
        }
        t.push(
            "transient_used",
            rows().map(|r| r.0.transient_used).collect::<Vec<u64>>(),
        )?;
        t.push(
            "settled",
            rows().map(|r| r.0.settled).collect::<Vec<bool>>(),
        )?;
        t.push("transient_end", end)?;
        t.push("lambda1", f(&|p| p.lambda1))?;
        t.push("events_per_period", f(&|p| p.events_per_period))?;
        let groups = self.points.first().map_or(0, |p| p.groups.len());
        if groups > 1 {
            for g in 0..groups {
                let col = |h: fn(&GroupRecord) -> Option<f64>| {
                    rows()
                        .map(|r| r.0.groups.get(g).and_then(h).unwrap_or(f64::NAN))
                        .collect::<Vec<f64>>()
                };
                let k = g + 1;
                if extremes {
                    t.push(&format!("group{k}_f_min"), col(|q| q.f_min))?;
                    t.push(&format!("group{k}_f_max"), col(|q| q.f_max))?;
                    t.push(&format!("group{k}_z_max"), col(|q| q.z_max))?;
                }
                t.push(
                    &format!("group{k}_contact_ratio"),
                    col(|q| Some(q.contact_ratio)),
                )?;
            }
        }
        let structure = |g: fn(&PointRecord) -> Option<f64>| {
            (!self.points.is_empty() && self.points.iter().all(|p| g(p).is_some()))
                .then(|| opt(&|p| g(p)))
        };
        for (name, g) in [
            (
                "w_absmax",
                (|p: &PointRecord| p.w_absmax) as fn(&PointRecord) -> Option<f64>,
            ),
            ("wddot_absmax", |p| p.wddot_absmax),
            ("w_absmax_mm", |p| p.w_absmax_mm),
            ("wddot_absmax_m_s2", |p| p.wddot_absmax_m_s2),
        ] {
            if let Some(v) = structure(g) {
                t.push(name, v)?;
            }
        }
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::jumper_floor::JumperFloor;
    use crate::models::jumper_floor::model::Params;

    fn spec() -> RunSpec {
        RunSpec {
            transient: 50,
            keep: 20,
            tolerance: 1e-6,
            samples_per_period: 8,
        }
    }

    #[test]
    fn unknown_parameter_is_named() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let e = sweep(&sys, "beta", &[1.0], &spec()).unwrap_err();
        assert!(matches!(e, Error::UnknownParameter { ref name, .. } if name == "beta"));
        assert!(sweep(&sys, "eta", &[f64::NAN], &spec()).is_err());
    }

    #[test]
    fn continued_and_labelled() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let v = values(0.5, 1.5, 3).unwrap();
        let pts = sweep(&sys, "eta", &v, &spec()).unwrap();
        assert_eq!(pts.len(), 3);
        assert_eq!(pts[2].value, 1.5);
        for p in &pts {
            assert_eq!(p.poincare.len(), 20);
            assert_eq!(p.contact_fraction.len(), 1);
            assert!(p.max_abs_state[0] > 0.0);
        }
        assert_eq!(pts[1].regime, Classified::Periodic(1));
    }

    #[test]
    fn the_sampled_maxima_only_with_samples() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let v = values(0.5, 1.5, 3).unwrap();
        let bare = RunSpec {
            samples_per_period: 0,
            ..spec()
        };
        let none = sweep(&sys, "eta", &v, &bare).unwrap();
        let some = sweep(&sys, "eta", &v, &spec()).unwrap();
        for (a, b) in none.iter().zip(&some) {
            assert!(a.max_abs_state.is_empty() && a.max_abs_rate.is_empty());
            // The same run otherwise, and the maxima bound every Poincare point's components.
            assert_eq!(a.poincare, b.poincare);
            for x in &b.poincare {
                for (m, xi) in b.max_abs_state.iter().zip(x.iter()) {
                    assert!(*m >= xi.abs(), "{m} < |{xi}|");
                }
            }
        }
    }

    #[test]
    fn a_bad_start_or_cap_is_refused() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let mut cfg = SweepConfig::new("eta", vec![1.0, 1.1], spec());
        cfg.start = Some(vec![0.0]);
        assert!(sweep_with(&sys, &cfg, None, &|| {}).is_err());
        cfg.start = None;
        cfg.auto = Some(AutoTransient { cap: 49 });
        assert!(sweep_with(&sys, &cfg, None, &|| {}).is_err());
    }
}
