//! Brute-force bifurcation sweeps of one parameter, with continued initial conditions.
//!
//! As in the paper, value `k + 1` starts from the last Poincare point of value `k`, discards
//! `transient` periods and keeps `keep`. Sweeping up and then down (`Direction::Both`) exposes
//! hysteresis and coexisting attractors. The two directions are independent and run in parallel;
//! each is sequential, so results do not depend on the number of threads.
//!
//! A fixed transient can stop short of the attractor where the convergence to it is slow (a
//! period-1 orbit whose multiplier is near -1 still alternates after 200 periods and is labelled
//! P2). [`sweep_with`] can instead extend each value's transient until the motion has settled,
//! up to a cap ([`AutoTransient`]).

use crate::error::Result;
use crate::flow::PhaseFlow;
use crate::lyapunov::{Classified, History, Lambda1, classify};
use crate::model::{Admissibility, Params, State};
use crate::models::jumper_floor::Event;
use crate::poincare::{PoincarePoint, periodicity};
use crate::propagate::{Observer, Propagator};
use crate::simulate::{AdmissibilityReport, Extremes, MAX_TRANSIENT, RunConfig, segment_extremes};
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

pub use crate::grid::MAX_STEPS;
pub use crate::model::SweepParam;

/// Which way to sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// From `from` to `to`.
    Up,
    /// From `to` back to `from`.
    Down,
    /// Up, and (independently, in parallel) down.
    Both,
}

/// The regime of one parameter value: the classification of [`crate::lyapunov::classify`]
/// (bobbing, airborne, P-n jumping, chaotic when the largest Lyapunov exponent exceeds the
/// threshold, long-period).
pub type Regime = crate::lyapunov::Classified;

/// The default cap of an automatic transient, in periods.
pub const DEFAULT_AUTO_CAP: u64 = 20_000;

/// An automatic transient: each value runs on after its fixed [`SweepConfig::transient`]
/// periods until its motion has settled, or the cap is reached.
///
/// After the fixed transient the flow runs on in windows of [`SweepConfig::keep`] periods. The
/// window before the first is the last `keep` periods of the fixed transient (when it has that
/// many; otherwise the first window only serves as the previous one of the second). At the end
/// of each window, with `tol` = [`SweepConfig::tolerance`], the transient ends if either
/// - (periodic) the window's Poincare points are periodic to `tol`
///   ([`crate::poincare::periodicity`] gives `n > 0`) and have converged: each lies within `tol`
///   of the point `L = n floor(keep / n)` periods earlier (in this window or the previous one),
///   so the orbit changed by less than `tol` over about `keep` periods, not merely over `n`; and
///   the period will not change as they converge on: with `delta` the largest of those changes
///   and `q = exp(lambda1 L) < 1` the contraction over `L` periods by the window's
///   largest-exponent estimate `lambda1`, the points are within `r = delta q / (1 - q)` of their
///   limit, and they have period `n` to `tol - 2 r` and to `tol + 2 r` alike; or
/// - (Lyapunov) both this window and the previous one are chaotic by
///   [`crate::lyapunov::classify`] (jumping, and the window's largest-exponent estimate above
///   [`crate::lyapunov::CHAOS_THRESHOLD`] and three of its standard errors) and their estimates
///   agree within their combined standard error, `|l_1 - l_0| <= sqrt(s_0^2 + s_1^2)`. The
///   estimates carry the orthonormal frame over from window to window ([`Lambda1::restart`]).
///
/// Otherwise, when a further window would take the transient past `cap` periods in all, the
/// transient ends unsettled ([`TransientEnd::Cap`]). The `keep` periods recorded then follow,
/// exactly as after a fixed transient of [`SweepPoint::transient_used`] periods. So a value costs
/// at most `cap + keep` periods.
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
/// statistics of [`crate::crisis`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct AutoTransient {
    /// Most transient periods in all, the fixed ones included: at least
    /// [`SweepConfig::transient`], at most [`MAX_TRANSIENT`].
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
    /// Checks the cap against `config`: `config.transient <= cap <= MAX_TRANSIENT`.
    pub fn validate(&self, config: &SweepConfig) -> Result<()> {
        crate::error::check_count(
            "transient cap",
            self.cap,
            config.transient,
            "must be at least the fixed transient",
            MAX_TRANSIENT,
        )
    }
}

/// How the transient of one value ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransientEnd {
    /// After the fixed [`SweepConfig::transient`] periods (no automatic transient; nothing was
    /// checked).
    Fixed,
    /// Automatic: the Poincare sequence converged onto a periodic one.
    Periodic,
    /// Automatic: the largest-Lyapunov estimate of a chaotic motion settled.
    Lyapunov,
    /// Automatic: the cap was reached before either.
    Cap,
}

/// What a sweep computes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// The swept parameter.
    pub param: SweepParam,
    /// First value.
    pub from: f64,
    /// Last value (`from < to`).
    pub to: f64,
    /// Number of values, both ends included (at least 2).
    pub steps: usize,
    /// Direction.
    pub direction: Direction,
    /// The other parameters (the swept one is overwritten).
    pub base: Params,
    /// Periods discarded at each value.
    pub transient: u64,
    /// Periods kept at each value.
    pub keep: u64,
    /// Admissibility limits.
    pub admissibility: Admissibility,
    /// Periodicity tolerance.
    pub tolerance: f64,
}

impl SweepConfig {
    /// Checks the range and sizes.
    pub fn validate(&self) -> Result<()> {
        crate::error::check_range(self.from, self.to)?;
        crate::error::check_count(
            "steps",
            self.steps as u64,
            2,
            "must be at least 2 (both ends are included)",
            MAX_STEPS as u64,
        )?;
        self.param.apply(self.base, self.from)?;
        self.param.apply(self.base, self.to)?;
        self.run_config().validate()
    }

    /// [`SweepConfig::validate`], and the automatic transient's cap if there is one
    /// ([`AutoTransient::validate`]).
    pub fn validate_with(&self, auto: Option<AutoTransient>) -> Result<()> {
        self.validate()?;
        auto.map_or(Ok(()), |a| a.validate(self))
    }

    /// The parameter values, in increasing order: `from + k (to - from) / (steps - 1)`.
    pub fn values(&self) -> Vec<f64> {
        (0..self.steps)
            .map(|k| crate::grid::grid_value((self.from, self.to, self.steps), k))
            .collect()
    }

    fn run_config(&self) -> RunConfig {
        RunConfig::poincare_only(
            self.transient,
            self.keep,
            self.admissibility,
            self.tolerance,
        )
    }
}

/// The result at one parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// The parameter value.
    pub value: f64,
    /// The kept Poincare points `[z, z']`.
    pub poincare: Vec<[f64; 2]>,
    /// Periodicity (0 for none up to 64).
    pub period: usize,
    /// Regime.
    pub regime: Regime,
    /// `min f` over the kept periods.
    pub f_min: f64,
    /// `max f` over the kept periods.
    pub f_max: f64,
    /// `max z` over the kept periods (the jump height).
    pub z_max: f64,
    /// `min z` over the kept periods.
    pub z_min: f64,
    /// Events per kept period.
    pub events_per_period: f64,
    /// Largest Lyapunov exponent per forcing period over the kept periods.
    pub lambda1: f64,
    /// Admissibility.
    pub admissible: AdmissibilityReport,
    /// Periods discarded before the kept ones: [`SweepConfig::transient`], or with an
    /// [`AutoTransient`] the periods it ran to (at most its cap).
    #[serde(default)]
    pub transient_used: u64,
    /// False only where an automatic transient reached its cap unsettled (the label may then be
    /// that of a transient). True after a fixed transient, which is not checked.
    #[serde(default = "settled_default")]
    pub settled: bool,
    /// How the transient ended.
    #[serde(default = "transient_end_default")]
    pub transient_end: TransientEnd,
}

fn settled_default() -> bool {
    true
}

fn transient_end_default() -> TransientEnd {
    TransientEnd::Fixed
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
    /// Configuration.
    pub config: SweepConfig,
    /// The automatic transient, if one was used ([`sweep_with`]).
    #[serde(default)]
    pub auto_transient: Option<AutoTransient>,
    /// The upward sweep, in increasing order of the value (if run).
    pub up: Vec<SweepPoint>,
    /// The downward sweep, in decreasing order of the value (if run).
    pub down: Vec<SweepPoint>,
    /// Label changes along each direction.
    pub transitions: Vec<Transition>,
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

impl Sweep {
    /// The sweep as a table, one row per kept Poincare point: `direction` (`up`, `down`),
    /// `value` of the swept parameter, `k` (the point's index), the point `z`, `zdot`, then the
    /// value's `period`, `regime`, `f_min`, `f_max`, `z_max`, `force_ok`, `compression_ok`,
    /// `transient_used`, `settled` and `transient_end`. Metadata: the configuration and the
    /// automatic transient ([`crate::table::run_metadata`]).
    pub fn table(&self) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table, run_metadata};
        let rows: usize = self
            .up
            .iter()
            .chain(&self.down)
            .map(|p| p.poincare.len())
            .sum();
        let f = || Vec::<f64>::with_capacity(rows);
        let n = || Vec::<u64>::with_capacity(rows);
        let b = || Vec::<bool>::with_capacity(rows);
        let (mut direction, mut regime, mut end) =
            (Labels::default(), Labels::default(), Labels::default());
        let (mut value, mut z, mut zdot, mut f_min, mut f_max, mut z_max) =
            (f(), f(), f(), f(), f(), f());
        let (mut k, mut period, mut used) = (n(), n(), n());
        let (mut force_ok, mut compression_ok, mut settled) = (b(), b(), b());
        for (d, points) in [("up", &self.up), ("down", &self.down)] {
            for p in points {
                let label = p.regime.label();
                for (i, q) in p.poincare.iter().enumerate() {
                    direction.push(d);
                    value.push(p.value);
                    k.push(i as u64);
                    z.push(q[0]);
                    zdot.push(q[1]);
                    period.push(p.period as u64);
                    regime.push(&label);
                    f_min.push(p.f_min);
                    f_max.push(p.f_max);
                    z_max.push(p.z_max);
                    force_ok.push(p.admissible.force_ok);
                    compression_ok.push(p.admissible.compression_ok);
                    used.push(p.transient_used);
                    settled.push(p.settled);
                    end.push(p.transient_end.name());
                }
            }
        }
        #[derive(Serialize)]
        struct Meta<'a> {
            #[serde(flatten)]
            config: &'a SweepConfig,
            auto_transient: Option<AutoTransient>,
        }
        let meta = Meta {
            config: &self.config,
            auto_transient: self.auto_transient,
        };
        Table::new(run_metadata("sweep", &meta))
            .with("direction", direction)?
            .with("value", value)?
            .with("k", k)?
            .with("z", z)?
            .with("zdot", zdot)?
            .with("period", period)?
            .with("regime", regime)?
            .with("f_min", f_min)?
            .with("f_max", f_max)?
            .with("z_max", z_max)?
            .with("force_ok", force_ok)?
            .with("compression_ok", compression_ok)?
            .with("transient_used", used)?
            .with("settled", settled)?
            .with("transient_end", end)
    }
}

/// Records the segments and events of the kept periods of one value.
#[derive(Default)]
struct KeptLog {
    segments: Vec<(PhaseFlow, f64, f64)>,
    history: crate::lyapunov::History,
}

impl Observer for KeptLog {
    fn segment(&mut self, flow: &PhaseFlow, a: f64, b: f64) {
        self.segments.push((*flow, a, b));
        self.history.segment(flow.phase(), a, b);
    }
    fn event(&mut self, _event: &Event) {
        self.history.events += 1;
    }
}

/// Records the contact/flight history of a window of an automatic transient.
#[derive(Default)]
struct WindowLog {
    history: History,
}

impl Observer for WindowLog {
    fn segment(&mut self, flow: &PhaseFlow, a: f64, b: f64) {
        self.history.segment(flow.phase(), a, b);
    }
    fn event(&mut self, _event: &Event) {
        self.history.events += 1;
    }
}

/// One window of an automatic transient.
struct Window {
    points: Vec<PoincarePoint>,
    period: usize,
    lambda1: f64,
    stderr: f64,
    regime: Classified,
}

/// Runs the periods `first + 1 ..= first + count`, reporting them to `obs` and their tangent
/// maps to `lambda`, and returns their Poincare points.
fn advance_periods(
    prop: &mut Propagator,
    period: f64,
    first: u64,
    count: u64,
    obs: &mut impl Observer,
    lambda: &mut Lambda1,
) -> Vec<PoincarePoint> {
    let mut points = Vec::with_capacity(count as usize);
    for n in first + 1..=first + count {
        let adv = prop.advance(n as f64 * period, obs);
        lambda.push(&adv.jacobian);
        let s = prop.state();
        points.push(PoincarePoint {
            tau: s.tau,
            z: s.z,
            zdot: s.zdot,
        });
    }
    points
}

/// Runs the periods `first + 1 ..= first + keep` as a window.
fn run_window(
    prop: &mut Propagator,
    period: f64,
    first: u64,
    keep: u64,
    tol: f64,
    lambda: &mut Lambda1,
) -> Window {
    let mut log = WindowLog::default();
    log.history.periods = keep;
    lambda.restart();
    let points = advance_periods(prop, period, first, keep, &mut log, lambda);
    let n = periodicity(&points, tol);
    let (lambda1, stderr) = (lambda.per_period(), lambda.stderr());
    Window {
        regime: classify(&log.history, lambda1, stderr, n),
        points,
        period: n,
        lambda1,
        stderr,
    }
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
        .map(|i| {
            let (a, b) = (at(i), at(i - lag));
            (a.z - b.z).hypot(a.zdot - b.zdot)
        })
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

/// Runs the transient of one value from the start of `prop` (see [`AutoTransient`]): the
/// periods discarded and how it ended.
fn run_transient(
    prop: &mut Propagator,
    period: f64,
    config: &SweepConfig,
    auto: Option<AutoTransient>,
) -> (u64, TransientEnd) {
    let Some(auto) = auto else {
        for n in 1..=config.transient {
            prop.advance(n as f64 * period, &mut ());
        }
        return (config.transient, TransientEnd::Fixed);
    };
    let (keep, tol) = (config.keep, config.tolerance);
    let mut lambda = Lambda1::for_periods(keep);
    // The last `keep` periods of the fixed transient are the window before the first.
    let quiet = config.transient.saturating_sub(keep);
    for n in 1..=quiet {
        prop.advance(n as f64 * period, &mut ());
    }
    let mut used = quiet;
    let mut prev = None;
    if config.transient >= keep {
        prev = Some(run_window(prop, period, used, keep, tol, &mut lambda));
        used += keep;
    } else {
        for n in used + 1..=config.transient {
            prop.advance(n as f64 * period, &mut ());
        }
        used = config.transient;
    }
    while used + keep <= auto.cap {
        let cur = run_window(prop, period, used, keep, tol, &mut lambda);
        used += keep;
        if let Some(p) = &prev {
            if converged(p, &cur, tol) {
                return (used, TransientEnd::Periodic);
            }
            if lyapunov_settled(p, &cur) {
                return (used, TransientEnd::Lyapunov);
            }
        }
        prev = Some(cur);
    }
    (used, TransientEnd::Cap)
}

/// Runs one direction over `values` (in the order given), continuing initial conditions, with
/// the fixed transient. `tick` is called after each value (for progress bars).
pub fn sweep_values(
    config: &SweepConfig,
    values: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>> {
    sweep_values_with(config, None, values, tick)
}

/// Runs one direction over `values` (in the order given), continuing initial conditions, with
/// the fixed transient or, given `auto`, an automatic one ([`AutoTransient`]). `tick` is called
/// after each value (for progress bars).
///
/// The flow of each value (its transient and kept periods) must follow the previous one, but
/// the exact extremes of its kept periods need only the recorded segments: they are computed by
/// tasks on the other threads while the flow moves on, and put in place by index, so the result
/// does not depend on the number of threads.
pub fn sweep_values_with(
    config: &SweepConfig,
    auto: Option<AutoTransient>,
    values: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>> {
    config.run_config().validate()?;
    if let Some(a) = auto {
        a.validate(config)?;
    }
    let params: Vec<Params> = values
        .iter()
        .map(|&v| config.param.apply(config.base, v))
        .collect::<Result<_>>()?;
    let extremes: Vec<Mutex<Extremes>> =
        params.iter().map(|_| Mutex::new(Extremes::EMPTY)).collect();
    let mut partial = Vec::with_capacity(params.len());
    rayon::scope(|scope| {
        let mut start = State::at_rest(0.0);
        for (k, p) in params.iter().enumerate() {
            let period = p.period();
            let mut prop = Propagator::new(*p, start);
            let (used, end) = run_transient(&mut prop, period, config, auto);
            let mut log = KeptLog::default();
            log.history.periods = config.keep;
            let mut lambda = Lambda1::for_periods(config.keep);
            let poincare =
                advance_periods(&mut prop, period, used, config.keep, &mut log, &mut lambda);
            let last = prop.state();
            start = State {
                tau: 0.0,
                z: last.z,
                zdot: last.zdot,
            };
            let slot = &extremes[k];
            let segments = std::mem::take(&mut log.segments);
            scope.spawn(move |_| {
                let e = segments.iter().fold(Extremes::EMPTY, |e, (f, a, b)| {
                    e.merge(segment_extremes(f, *a, *b))
                });
                *slot.lock().expect("no panics while holding it") = e;
            });
            partial.push((
                poincare,
                log.history,
                lambda.per_period(),
                lambda.stderr(),
                used,
                end,
            ));
            tick();
        }
    });
    let points = values
        .iter()
        .zip(partial)
        .zip(extremes)
        .map(
            |((&value, (poincare, history, lambda1, stderr, used, end)), e)| {
                let e = e.into_inner().expect("no panics while holding it");
                let period = periodicity(&poincare, config.tolerance);
                let events_per_period = history.events_per_period();
                let regime = classify(&history, lambda1, stderr, period);
                SweepPoint {
                    value,
                    poincare: poincare.iter().map(|p| p.xy()).collect(),
                    period,
                    regime,
                    f_min: e.f_min,
                    f_max: e.f_max,
                    z_max: e.z_max,
                    z_min: e.z_min,
                    events_per_period,
                    lambda1,
                    admissible: AdmissibilityReport::judge(config.admissibility, e.f_min, e.z_min),
                    transient_used: used,
                    settled: end != TransientEnd::Cap,
                    transient_end: end,
                }
            },
        )
        .collect();
    Ok(points)
}

/// Runs a sweep with the fixed transient. The up and down directions of [`Direction::Both`] run
/// in parallel.
pub fn sweep(config: &SweepConfig, tick: &(dyn Fn() + Sync)) -> Result<Sweep> {
    sweep_with(config, None, tick)
}

/// Runs a sweep with the fixed transient or, given `auto`, an automatic one
/// ([`AutoTransient`]). The up and down directions of [`Direction::Both`] run in parallel.
pub fn sweep_with(
    config: &SweepConfig,
    auto: Option<AutoTransient>,
    tick: &(dyn Fn() + Sync),
) -> Result<Sweep> {
    config.validate_with(auto)?;
    let values = config.values();
    let mut reversed = values.clone();
    reversed.reverse();
    let (up, down) = match config.direction {
        Direction::Up => (sweep_values_with(config, auto, &values, tick)?, Vec::new()),
        Direction::Down => (
            Vec::new(),
            sweep_values_with(config, auto, &reversed, tick)?,
        ),
        Direction::Both => {
            let (u, d) = rayon::join(
                || sweep_values_with(config, auto, &values, tick),
                || sweep_values_with(config, auto, &reversed, tick),
            );
            (u?, d?)
        }
    };
    let mut transitions = transitions_of(Direction::Up, &up);
    transitions.extend(transitions_of(Direction::Down, &down));
    Ok(Sweep {
        config: *config,
        auto_transient: auto,
        up,
        down,
        transitions,
    })
}

/// The label changes along one direction's points.
pub fn transitions_of(direction: Direction, points: &[SweepPoint]) -> Vec<Transition> {
    points
        .windows(2)
        .filter(|w| w[0].regime != w[1].regime)
        .map(|w| {
            let (a, b) = (w[0].value, w[1].value);
            Transition {
                direction,
                from: w[0].regime.label(),
                to: w[1].regime.label(),
                between: [a.min(b), a.max(b)],
            }
        })
        .collect()
}
