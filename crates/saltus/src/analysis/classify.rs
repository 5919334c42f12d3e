//! The regime label of the motion of any [`Hybrid`] model, and the kept-period run every
//! sweep, map and basin computation is made of.
//!
//! The label ([`Classified`]: its strings, map codes and inverse [`Classified::from_label`]) is
//! decided from the kept periods alone, by one rule ([`regime_of`]):
//! - bobbing: no group ever leaves contact (no flight time for any group, hence no events);
//! - airborne: no group is ever in contact;
//! - otherwise: chaotic if the largest Lyapunov exponent per period exceeds both
//!   [`CHAOS_THRESHOLD`] and three of its standard errors, else period-`n` jumping where the
//!   Poincare points repeat with period `n` ([`periodicity`]), else long-period
//!   (quasi-periodic or unresolved).
//!
//! The exponents are those of [`crate::analysis::lyapunov::spectrum`] (QR on the exact tangent
//! maps, every period), accumulated over the kept periods of the same run that gives the
//! Poincare points, with the standard error of `lambda1` from its means over blocks of
//! `keep / 10` periods ([`Exponents`]).
//!
//! Besides the label, a kept run records what [`Record`] asks for: the largest `|x_i|` and
//! `|x_i'|` at the Poincare points, events and samples (lower bounds), and each surface's
//! extremes of `z_k` and `f_k = min(0, h_k)` over the kept periods with the structure's
//! ([`Hybrid::segment_extremes`]: exact for the paper's model), judged against limits of
//! admissibility ([`AdmissibilityReport`]).

use crate::analysis::lyapunov::BlockMeans;
use crate::analysis::simulate::Admissibility;
use crate::analysis::simulate::AdmissibilityReport;
use crate::engine::propagate::{HybridEvent, HybridObserver, Propagator};
use crate::engine::system::{
    Contact, Extremes, Hybrid, ModeFlow, Space, StateVec, StructureExtremes,
};
use crate::engine::watch::{Unwatched, Watch};
use crate::error::{Error, Result, check_count};
use serde::{Deserialize, Serialize};

/// Above this largest exponent (per forcing period) motion counts as chaotic.
pub const CHAOS_THRESHOLD: f64 = 0.01;

/// Largest period that [`periodicity`] looks for.
pub const MAX_PERIOD: usize = 64;

/// Most transient periods of one run.
pub const MAX_TRANSIENT: u64 = crate::analysis::simulate::MAX_TRANSIENT;
/// Most kept periods of one run.
pub const MAX_KEEP: u64 = crate::analysis::simulate::MAX_PERIODS;

/// The bar a largest exponent (per period) must exceed to count as chaotic:
/// [`CHAOS_THRESHOLD`], or three standard errors where that is larger (the threshold alone
/// where the error is not known, NaN).
pub(crate) fn chaos_bar(lambda1_stderr: f64) -> f64 {
    if lambda1_stderr.is_finite() {
        CHAOS_THRESHOLD.max(3.0 * lambda1_stderr)
    } else {
        CHAOS_THRESHOLD
    }
}

/// The regime of a motion, from its periodicity and largest Lyapunov exponent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", content = "period", rename_all = "kebab-case")]
pub enum Classified {
    /// In contact the whole time: no flight.
    Bobbing,
    /// In flight the whole time: no contact (and so no events).
    Airborne,
    /// Period-`n` jumping (`lambda1 < 0`).
    Periodic(usize),
    /// `lambda1` above [`CHAOS_THRESHOLD`] per period (and three standard errors).
    Chaotic,
    /// No period up to 64 and `lambda1` not above the threshold: long-period or quasi-periodic
    /// (or not yet converged).
    LongPeriod,
}

impl Classified {
    /// A short label.
    pub fn label(&self) -> String {
        match self {
            Classified::Bobbing => "bobbing".into(),
            Classified::Airborne => "airborne".into(),
            Classified::Periodic(n) => format!("P{n}"),
            Classified::Chaotic => "chaotic".into(),
            Classified::LongPeriod => "long-period".into(),
        }
    }

    /// The regime of a [`Classified::label`]: its inverse (`P<n>` for `1 <= n <= 64`).
    pub fn from_label(label: &str) -> Option<Classified> {
        Some(match label {
            "bobbing" => Classified::Bobbing,
            "airborne" => Classified::Airborne,
            "chaotic" => Classified::Chaotic,
            "long-period" => Classified::LongPeriod,
            p => {
                let n = p.strip_prefix('P')?;
                // The canonical spelling only: no sign, no leading zeros.
                if n.starts_with('0') || !n.bytes().all(|b| b.is_ascii_digit()) {
                    return None;
                }
                let n: usize = n.parse().ok()?;
                if !(1..=MAX_PERIOD).contains(&n) {
                    return None;
                }
                Classified::Periodic(n)
            }
        })
    }

    /// A sentence-like description: `bobbing (no flight)`, `airborne (no contact)`,
    /// `period-n jumping`, `chaotic jumping`, `long-period jumping`.
    pub fn description(&self) -> String {
        match self {
            Classified::Bobbing => "bobbing (no flight)".into(),
            Classified::Airborne => "airborne (no contact)".into(),
            Classified::Periodic(n) => format!("period-{n} jumping"),
            Classified::Chaotic => "chaotic jumping".into(),
            Classified::LongPeriod => "long-period jumping".into(),
        }
    }

    /// A small integer code for maps: 0 bobbing, n for P-n, 100 chaotic, 101 long-period,
    /// 102 airborne.
    pub fn code(&self) -> u32 {
        match self {
            Classified::Bobbing => 0,
            Classified::Airborne => 102,
            Classified::Periodic(n) => *n as u32,
            Classified::Chaotic => 100,
            Classified::LongPeriod => 101,
        }
    }
}

/// The one place a regime label is decided: bobbing if no group was ever in flight, airborne if
/// none was ever in contact, otherwise (jumping) chaotic if `lambda1` per period exceeds both
/// [`CHAOS_THRESHOLD`] and three standard errors (`stderr`, NaN: unknown), else P-n where the
/// Poincare points repeat with period `n = period > 0`, else long-period.
pub fn regime_of(
    never_in_flight: bool,
    never_in_contact: bool,
    lambda1_per_period: f64,
    stderr: f64,
    period: usize,
) -> Classified {
    if never_in_flight {
        Classified::Bobbing
    } else if never_in_contact {
        Classified::Airborne
    } else if lambda1_per_period > chaos_bar(stderr) {
        Classified::Chaotic
    } else if period > 0 {
        Classified::Periodic(period)
    } else {
        Classified::LongPeriod
    }
}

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

/// The history of what a propagation passes through.
impl<F: ModeFlow> HybridObserver<F> for GroupHistory {
    #[inline(always)]
    fn segment(&mut self, flow: &F, a: f64, b: f64) {
        GroupHistory::segment(self, flow.contact(), a, b);
    }
    #[inline(always)]
    fn event(&mut self, e: &HybridEvent<'_, F::Contact>) {
        GroupHistory::event(self, e);
    }
}

/// The regime label ([`regime_of`]) of the kept periods' contact history, the largest exponent
/// per period with its standard error (NaN: none) and the periodicity of the Poincare points
/// (0 for none).
pub fn classify(
    history: &GroupHistory,
    lambda1_per_period: f64,
    stderr: f64,
    period: usize,
) -> Classified {
    regime_of(
        history.flight_time.iter().all(|&f| f == 0.0),
        history.contact_time.iter().all(|&c| c == 0.0),
        lambda1_per_period,
        stderr,
        period,
    )
}

/// The Euclidean distance `|a - b|` of two states, as nested `hypot`s: for two components
/// exactly `hypot(a_0 - b_0, a_1 - b_1)`, as the paper's 2-D section computed it.
#[inline]
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    if let ([a0, a1], [b0, b1]) = (a, b) {
        return (a0 - b0).hypot(a1 - b1);
    }
    // hypot(0, d) = |d| exactly, so this is the two-component form too.
    a.iter()
        .zip(b)
        .fold(0.0_f64, |acc, (x, y)| acc.hypot(x - y))
}

/// The smallest `n <= MAX_PERIOD` with `|P(k + n) - P(k)| < tol` (Euclidean, [`distance`]) for
/// every `k` of the sequence, or 0 where there is none (including sequences too short to show
/// one repeat).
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
/// [`crate::analysis::lyapunov::spectrum`] does (`DP_k Q_{k-1} = Q_k R_k` every period, `R`
/// with a positive diagonal, `lambda_i = (1/N) sum_k log R_k,ii` per period), with the standard
/// error of the largest from its means over blocks of `periods / 10` periods.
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
    #[inline]
    pub fn push(&mut self, jacobian: &X::Matrix) {
        self.space.qr_step(jacobian, &mut self.q, &mut self.r);
        // log R_11 once, for its sum and its block.
        let l1 = self.r[0].ln();
        self.sums[0] += l1;
        for (s, r) in self.sums[1..].iter_mut().zip(&self.r[1..]) {
            *s += r.ln();
        }
        self.blocks.push(l1);
        self.n += 1;
    }

    /// Starts a new estimate from here: the sums, the count and the blocks restart (the block
    /// length is kept), while the orthonormal frame `Q` carries on, so the new estimate is that
    /// of the periods pushed from now on and needs no re-alignment of its first column.
    pub fn restart(&mut self) {
        self.sums.iter_mut().for_each(|s| *s = 0.0);
        self.n = 0;
        self.blocks.restart();
    }

    /// The exponents per period so far, in the order of the QR columns (the first is the
    /// largest).
    pub fn per_period(&self) -> Vec<f64> {
        self.sums.iter().map(|s| s / self.n as f64).collect()
    }

    /// The first (largest) exponent per period so far: `per_period()[0]`.
    pub fn lambda1(&self) -> f64 {
        self.sums[0] / self.n as f64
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
        crate::analysis::simulate::check_tolerance(self.tolerance)?;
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

/// What a kept run records besides its Poincare points, label, exponents and contact history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The largest `|x_i|` and `|x_i'|` of every component at the Poincare points, the events
    /// and the samples of [`RunSpec::samples_per_period`] ([`Kept::max_abs_state`],
    /// [`Kept::max_abs_rate`]): lower bounds of the maxima over the kept periods, recorded only
    /// where the run has dense samples (`samples_per_period > 0`). Without samples they would
    /// be taken at the events and the Poincare points alone, bounds too weak to report (and
    /// their vector-field evaluations cost a map of the paper's model 4 % of its instructions).
    pub max_abs: bool,
    /// Each surface's extremes of `z_k` and `f_k = min(0, h_k)` over the kept periods, and the
    /// structure's `max |w|`, `max |w''|`, from [`Hybrid::segment_extremes`] of every stretch
    /// ([`Kept::extremes`], [`Kept::structure`]; exact for the paper's model).
    pub extremes: bool,
    /// Limits judged on each surface's extremes, `f_min >= f_limit` and `z_min >= z_limit`
    /// ([`Kept::admissible`]); they need [`Record::extremes`].
    pub admissibility: Option<Admissibility>,
}

impl Default for Record {
    /// [`Record::SAMPLED`].
    fn default() -> Self {
        Record::SAMPLED
    }
}

impl Record {
    /// The sampled maxima only (what [`run_kept`] records).
    pub const SAMPLED: Record = Record {
        max_abs: true,
        extremes: false,
        admissibility: None,
    };

    /// Nothing beyond the label (basins).
    pub const NOTHING: Record = Record {
        max_abs: false,
        extremes: false,
        admissibility: None,
    };

    /// The extremes of every surface judged against `limits` (the paper's sweeps and maps),
    /// without the sampled maxima.
    pub fn exact(limits: Admissibility) -> Record {
        Record {
            max_abs: false,
            extremes: true,
            admissibility: Some(limits),
        }
    }

    /// Checks the limits (finite, negative) and that they come with the extremes.
    pub fn validate(&self) -> Result<()> {
        if let Some(a) = self.admissibility {
            Admissibility::new(a.f_min, a.z_min)?;
            if !self.extremes {
                return Err(Error::InvalidParameter {
                    name: "admissibility",
                    value: a.f_min,
                    requirement: "is judged on the extremes, which must be recorded too",
                });
            }
        }
        Ok(())
    }
}

/// A hook given the kept periods' segments (each mode's exact flow over `[a, b]`, in time
/// order) of one run; what it returns is [`Kept::extra`]. For exact extremes of a model's own
/// outputs (a force, an acceleration).
pub type Hook<'a, S> = &'a (dyn Fn(&S, &[(<S as Hybrid>::Flow, f64, f64)]) -> Vec<f64> + Sync);

/// The stretches of a run: each mode's exact flow over `[a, b]`, in time order.
pub type Segments<S> = Vec<(<S as Hybrid>::Flow, f64, f64)>;

/// What the kept periods of one run gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kept {
    /// The kept Poincare points `x(j T)` (full state vectors).
    pub poincare: Vec<StateVec>,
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
    /// Largest `|x_i|` of each component at the Poincare points, the events and the samples
    /// (empty unless [`Record::max_abs`] and the run has samples).
    pub max_abs_state: Vec<f64>,
    /// Largest `|x_i'|` (the vector field) of each component at the same points: for the
    /// coupled model the last component is `|w''|` (empty unless [`Record::max_abs`] and the
    /// run has samples).
    pub max_abs_rate: Vec<f64>,
    /// Each surface's extremes over the kept periods (empty unless [`Record::extremes`]).
    pub extremes: Vec<Extremes>,
    /// The structure's extremes over the kept periods, where the model has a structure and
    /// [`Record::extremes`].
    pub structure: Option<StructureExtremes>,
    /// Each surface's admissibility (empty unless [`Record::admissibility`]).
    pub admissible: Vec<AdmissibilityReport>,
    /// What the [`Hook`] returned (empty without one).
    pub extra: Vec<f64>,
}

impl Kept {
    /// The largest Lyapunov exponent per period.
    pub fn lambda1(&self) -> f64 {
        self.exponents[0]
    }

    /// Puts in place the extremes of the kept periods and judges them as `record` asks.
    pub(crate) fn set_extremes(
        &mut self,
        record: &Record,
        (groups, structure): (Vec<Extremes>, Option<StructureExtremes>),
    ) {
        if let Some(limits) = record.admissibility {
            self.admissible = groups
                .iter()
                .map(|e| AdmissibilityReport::judge(limits, e.f_min, e.z_min))
                .collect();
        }
        self.extremes = groups;
        self.structure = structure;
    }
}

/// The extremes of both.
fn merge_structure(
    a: Option<StructureExtremes>,
    b: Option<StructureExtremes>,
) -> Option<StructureExtremes> {
    match (a, b) {
        (Some(a), Some(b)) => Some(StructureExtremes {
            w_max_abs: a.w_max_abs.max(b.w_max_abs),
            wddot_max_abs: a.wddot_max_abs.max(b.wddot_max_abs),
        }),
        (a, b) => a.or(b),
    }
}

/// Accumulates each surface's extremes (and the structure's) stretch by stretch.
struct ExtremesLog {
    all: Vec<Extremes>,
    part: Vec<Extremes>,
    structure: Option<StructureExtremes>,
}

impl ExtremesLog {
    fn new(surfaces: usize) -> Self {
        ExtremesLog {
            all: vec![Extremes::EMPTY; surfaces],
            part: vec![Extremes::EMPTY; surfaces],
            structure: None,
        }
    }

    #[inline]
    fn add<S: Hybrid>(&mut self, sys: &S, flow: &S::Flow, a: f64, b: f64) {
        let s = sys.segment_extremes(flow, a, b, &mut self.part);
        for (e, p) in self.all.iter_mut().zip(&self.part) {
            *e = e.merge(*p);
        }
        self.structure = merge_structure(self.structure, s);
    }

    fn finish(self) -> (Vec<Extremes>, Option<StructureExtremes>) {
        (self.all, self.structure)
    }
}

/// Each surface's extremes over `segments` (stretches of the kept periods, in time order) and
/// the structure's, from [`Hybrid::segment_extremes`] of each.
pub(crate) fn extremes_over<S: Hybrid>(
    sys: &S,
    segments: &[(S::Flow, f64, f64)],
) -> (Vec<Extremes>, Option<StructureExtremes>) {
    let mut log = ExtremesLog::new(sys.surfaces());
    for (f, a, b) in segments {
        log.add(sys, f, *a, *b);
    }
    log.finish()
}

struct KeptObs<'a, S: Hybrid> {
    sys: &'a S,
    history: GroupHistory,
    /// The sampled maxima, if recorded: the sample step (0: none), the maxima and scratch.
    max_abs: bool,
    dt: f64,
    max_state: Vec<f64>,
    max_rate: Vec<f64>,
    x: Vec<f64>,
    rate: Vec<f64>,
    /// The kept segments, for a hook or extremes taken afterwards.
    segments: Option<Segments<S>>,
    /// The extremes, taken stretch by stretch.
    extremes: Option<ExtremesLog>,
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
        if self.max_abs && self.dt > 0.0 {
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
        if let Some(e) = self.extremes.as_mut() {
            e.add(self.sys, flow, a, b);
        }
        if let Some(s) = self.segments.as_mut() {
            s.push((flow.clone(), a, b));
        }
    }
    fn event(&mut self, e: &HybridEvent<'_, S::Contact>) {
        self.history.event(e);
        if self.max_abs {
            self.take(e.contact, e.tau, e.x);
        }
    }
}

/// Checks a run's initial state: the model's dimension, finite components.
pub(crate) fn check_start<S: Hybrid>(sys: &S, x0: &[f64]) -> Result<()> {
    if x0.len() != sys.dim() || x0.iter().any(|v| !v.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "initial state",
            value: x0
                .iter()
                .copied()
                .find(|v| !v.is_finite())
                .unwrap_or(x0.len() as f64),
            requirement: "must have the model's dimension and finite components",
        });
    }
    Ok(())
}

/// The kept periods `first + 1 ..= first + spec.keep` of `prop`, a propagator of `sys` at
/// `tau = first T` now (`T` the period): their Poincare points, exact tangent maps (fresh
/// exponents, `Q_0 = I`), label and what `record` asks for. With `defer` the extremes are not
/// taken: the kept segments are returned instead (for [`extremes_over`] on another thread,
/// then [`Kept::set_extremes`]); they are returned too for a hook, which is called on them.
/// `watch` is checked before every period.
#[allow(clippy::too_many_arguments)]
pub(crate) fn keep_periods<S: Hybrid>(
    sys: &S,
    prop: &mut Propagator<S>,
    first: u64,
    spec: &RunSpec,
    record: &Record,
    defer: bool,
    hook: Option<Hook<'_, S>>,
    watch: &dyn Watch,
) -> Result<(Kept, Option<Segments<S>>)> {
    let t = crate::analysis::section::period_of(sys, "a regime label")?;
    let n = sys.dim();
    let kk = sys.surfaces();
    let space = sys.space();
    let mut jac = space.identity();
    // The sampled maxima only with samples ([`Record::max_abs`]).
    let sampled = record.max_abs && spec.samples_per_period > 0;
    let mut obs = KeptObs {
        sys,
        history: GroupHistory::new(kk, spec.keep),
        max_abs: sampled,
        dt: if spec.samples_per_period > 0 {
            t / f64::from(spec.samples_per_period)
        } else {
            0.0
        },
        max_state: if sampled { vec![0.0; n] } else { Vec::new() },
        max_rate: if sampled { vec![0.0; n] } else { Vec::new() },
        x: vec![0.0; n],
        rate: vec![0.0; n],
        // About one stretch per period and per switch of a jumping group: room for them all
        // up front, as growing the vector would copy every flow again.
        segments: (hook.is_some() || (defer && record.extremes)).then(|| {
            Vec::with_capacity((spec.keep as usize).saturating_mul(2 * kk + 1).min(1 << 20))
        }),
        extremes: (record.extremes && !defer).then(|| ExtremesLog::new(kk)),
    };
    let mut lyap = Exponents::for_periods(space, spec.keep);
    let mut poincare = Vec::with_capacity(spec.keep as usize);
    for k in first + 1..=first + spec.keep {
        watch.check()?;
        space.set_identity(&mut jac);
        prop.advance(k as f64 * t, &mut obs, Some(&mut jac))?;
        lyap.push(&jac);
        if obs.max_abs {
            obs.take(prop.contact(), prop.tau(), prop.x());
        }
        poincare.push(StateVec::from_slice(prop.x()));
    }
    let period = periodicity(&poincare, spec.tolerance);
    let exponents = lyap.per_period();
    let lambda1_stderr = lyap.stderr();
    let regime = classify(&obs.history, exponents[0], lambda1_stderr, period);
    let extra = match (hook, &obs.segments) {
        (Some(h), Some(s)) => h(sys, s),
        _ => Vec::new(),
    };
    let mut kept = Kept {
        poincare,
        period,
        regime,
        exponents,
        lambda1_stderr,
        history: obs.history,
        max_abs_state: obs.max_state,
        max_abs_rate: obs.max_rate,
        extremes: Vec::new(),
        structure: None,
        admissible: Vec::new(),
        extra,
    };
    if let Some(e) = obs.extremes {
        kept.set_extremes(record, e.finish());
    }
    Ok((kept, obs.segments))
}

/// [`run_kept_with`] of a validated `spec` and `record`, checking `watch` before every period.
pub(crate) fn run_validated<S: Hybrid>(
    sys: &S,
    x0: &[f64],
    spec: &RunSpec,
    record: &Record,
    hook: Option<Hook<'_, S>>,
    watch: &dyn Watch,
) -> Result<Kept> {
    check_start(sys, x0)?;
    let t = crate::analysis::section::period_of(sys, "a regime label")?;
    let mut prop = Propagator::new(sys.clone(), 0.0, x0)?;
    for k in 1..=spec.transient {
        watch.check()?;
        prop.advance(k as f64 * t, &mut (), None)?;
    }
    keep_periods(
        sys,
        &mut prop,
        spec.transient,
        spec,
        record,
        false,
        hook,
        watch,
    )
    .map(|(k, _)| k)
}

/// Runs `spec` on `sys` from `x0` at `tau = 0`: the transient, then the kept periods with
/// their exact tangent maps, recording the sampled maxima ([`Record::SAMPLED`]). The last
/// Poincare point is `kept.poincare.last()`.
pub fn run_kept<S: Hybrid>(
    sys: &S,
    x0: &[f64],
    spec: &RunSpec,
    hook: Option<Hook<'_, S>>,
) -> Result<Kept> {
    run_kept_with(sys, x0, spec, &Record::SAMPLED, hook)
}

/// [`run_kept`], recording what `record` asks for.
pub fn run_kept_with<S: Hybrid>(
    sys: &S,
    x0: &[f64],
    spec: &RunSpec,
    record: &Record,
    hook: Option<Hook<'_, S>>,
) -> Result<Kept> {
    spec.validate()?;
    record.validate()?;
    run_validated(sys, x0, spec, record, hook, &Unwatched)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodicity_matches_the_2d_one() {
        let pts: Vec<Vec<f64>> = (0..20)
            .map(|i| vec![(i % 3) as f64 * 0.5, -((i % 3) as f64)])
            .collect();
        let p2: Vec<crate::models::jumper_floor::poincare::PoincarePoint> = pts
            .iter()
            .map(|p| crate::models::jumper_floor::poincare::PoincarePoint {
                tau: 0.0,
                z: p[0],
                zdot: p[1],
            })
            .collect();
        assert_eq!(periodicity(&pts, 1e-9), 3);
        assert_eq!(
            crate::models::jumper_floor::poincare::periodicity(&p2, 1e-9),
            3
        );
        assert_eq!(distance(&[3.0, 4.0], &[0.0, 0.0]), 5.0);
        assert_eq!(
            MAX_PERIOD,
            crate::models::jumper_floor::poincare::MAX_PERIOD
        );
    }

    /// The two-component shortcut of `distance` is the nested form bit for bit (hypot(0, d) =
    /// |d| exactly, and hypot depends on the magnitudes only).
    #[test]
    fn distance_in_two_components_is_the_nested_hypot() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
        };
        for _ in 0..10_000 {
            let (a, b) = ([next(), next()], [next(), next() * 1e-9]);
            let nested = 0.0_f64.hypot(a[0] - b[0]).hypot(a[1] - b[1]);
            assert_eq!(distance(&a, &b).to_bits(), nested.to_bits());
        }
        let three = distance(&[1.0, 2.0, 2.0], &[0.0, 0.0, 0.0]);
        assert_eq!(three, 3.0);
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

    #[test]
    fn labels_round_trip() {
        for r in [
            Classified::Bobbing,
            Classified::Airborne,
            Classified::Chaotic,
            Classified::LongPeriod,
            Classified::Periodic(1),
            Classified::Periodic(64),
        ] {
            assert_eq!(Classified::from_label(&r.label()), Some(r));
        }
        for bad in ["P0", "P65", "P01", "P+1", "p1", ""] {
            assert_eq!(Classified::from_label(bad), None, "{bad}");
        }
    }

    #[test]
    fn admissibility_needs_the_extremes() {
        let limits = Admissibility::default();
        assert!(Record::exact(limits).validate().is_ok());
        let bad = Record {
            extremes: false,
            ..Record::exact(limits)
        };
        assert!(bad.validate().is_err());
        let worse = Record::exact(Admissibility {
            f_min: 1.0,
            z_min: -1.0,
        });
        assert!(worse.validate().is_err());
    }
}
