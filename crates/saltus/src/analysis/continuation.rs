//! Pseudo-arclength continuation of the periodic orbits of any [`Hybrid`] model in any of its
//! parameters (by name, [`Hybrid::with`]), with detection, location and verification of
//! folds, period doublings, Neimark-Sacker points and grazings, branch switching at period
//! doublings, and the period-doubling cascade read off the result ([`Cascade`]: its levels,
//! why it ends, the ratios of its intervals and their accumulation point).
//!
//! A branch is the curve `F(x, lambda) = P^n(x; lambda) - x = 0` in `y = (x, lambda)`, of
//! dimension `d + 1`. Its Jacobian is the `d x (d + 1)` matrix
//!
//! ```text
//! DF = [ D(P^n) - I  |  dP^n/dlambda ]
//! ```
//!
//! with the exact `D(P^n)` ([`crate::analysis::section::map_n`]) and the parameter derivative
//! by central differences (one-sided where a side is outside the parameter's domain). The unit
//! tangent `t` spans the null space of `DF`, oriented along the previous tangent: in dimension
//! 2 the cross product of its two rows, otherwise the right singular vector of its smallest
//! singular value. The predictor is `y_pred = y + ds t`; Newton corrects on
//!
//! ```text
//! F(y) = 0,    t . (y - y_pred) = 0,
//! ```
//!
//! and the step `ds` grows by 1.5 after a success (to `max_step`) and halves after a failure.
//!
//! The parameter's domain is [`Config::domain`] where the model states it, else whatever
//! [`Hybrid::with`] accepts (its boundary found by bisection): a predicted parameter outside it
//! is replaced by the boundary, the orbit is solved there at fixed parameter and the branch ends
//! ([`BranchEnd::DomainBoundary`]).
//!
//! Test functions between consecutive points:
//! - fold: the `lambda` component of the tangent changes sign (a multiplier passes +1 and the
//!   branch turns back), located by bisection on the arclength;
//! - period doubling: `det(D(P^n) + I) = prod_i (mu_i + 1)` changes sign (a real multiplier
//!   passes -1);
//! - Neimark-Sacker: a complex pair crosses the unit circle. In dimension 2, `det D(P^n) - 1`
//!   changes sign between two points with complex multipliers (`|mu|^2 = det D(P^n)` there);
//!   since `det D(P^n) = exp(-2 gamma t_contact) < 1` for the paper's model with `gamma > 0`, it
//!   can occur there only without damping, where the map preserves area. In higher dimensions
//!   the number of complex multipliers with `|mu| > 1` changes;
//! - grazing: the cyclic sequence of modes along the orbit ([`mode_structure`]) changes (a
//!   stretch of contact or flight is born or dies where some `h_k` touches 0 tangentially;
//!   an event merely crossing the section does not count). The Poincare map stays continuous
//!   there, so the corrector carries on across it.
//!
//! The last three are located by bisection on `lambda` with the orbit re-solved by Newton at
//! each parameter, to `1e-10 max(1, |lambda|)`. Every candidate is verified ([`VERIFY_TOL`])
//! by an independent solve before it is listed; rejected ones go to
//! [`Continuation::unconfirmed`].
//!
//! Dimension 2 (the paper's model) computes with the 2-D closed forms (the cross-product
//! tangent, the fixed-size bordered solve, `hypot` norms, the eigenvector of -1 from the first
//! row of `D(P^n) + I`) of the 2-D stack this module replaced, so that the paper's reference
//! numbers (the `reproduce` report) keep their digits; nalgebra's decompositions in `n` dimensions
//! round differently (the doublings of the paper's cascade moved by 1.6e-13 to 5.8e-11).

use crate::analysis::orbit::{Multiplier, Orbit, find, mode_sequence, multipliers, norm};
use crate::analysis::section::{map_from, map_n};
use crate::engine::system::{BitSet, Contact, Hybrid, StateVec};
use crate::engine::watch::{Unwatched, Watch};
use crate::error::{Error, Result, check};
use nalgebra::{DMatrix, DVector, Matrix3, RowVector3, Vector3};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// A bifurcation kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BifurcationKind {
    /// A multiplier passes +1; the branch turns back in the parameter.
    Fold,
    /// A multiplier passes -1; a branch of twice the period is born.
    PeriodDoubling,
    /// A complex pair of multipliers crosses the unit circle.
    NeimarkSacker,
    /// The orbit's `h_k` touches zero tangentially; a contact or flight stretch is born or dies.
    Grazing,
}

/// Largest distance of the critical multiplier from `-1` (doubling), `+1` (fold) or the unit
/// circle (Neimark-Sacker) at a located bifurcation, from an independent Newton solve at its
/// parameter (at a fold, where Newton at fixed parameter is singular, the located orbit's own
/// residual and `D(P^n)`). Doublings located to 1e-10 in the parameter meet it by orders of
/// magnitude, even at period 64 where the multiplier moves fastest; a sign change of the test
/// function across a grazing, where `D(P^n)` jumps, gives a multiplier far from `-1` (0.6 away
/// in the case that exposed it) and is reported in [`Continuation::unconfirmed`] instead.
pub const VERIFY_TOL: f64 = 1e-3;

/// Most points per branch.
pub const MAX_POINTS: usize = 10_000_000;

/// Largest period (start period times `2^switch_depth`) a continuation may switch onto.
pub const MAX_CONTINUED_PERIOD: u64 = 1 << 16;

/// What to continue: the period-`period` orbit on the section `tau = tau0`, in the parameter
/// `param` over `[from, to]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The parameter's name, as [`Hybrid::get`] and [`Hybrid::with`] take it.
    pub param: String,
    /// Lower end of the range (the branch stops when it leaves `[from, to]`).
    pub from: f64,
    /// Upper end.
    pub to: f64,
    /// The section time.
    pub tau0: f64,
    /// Period of the starting orbit, in forcing periods.
    pub period: u32,
    /// Largest arclength step in `(x, lambda)`.
    pub max_step: f64,
    /// Most points per branch.
    pub max_points: usize,
    /// How many period doublings deep to switch branches (0: none).
    pub switch_depth: u32,
    /// Start at `to` and go towards decreasing values (else at `from`, increasing).
    pub reverse: bool,
    /// Follow a branch switched onto at a doubling only to its own first doubling (enough for
    /// the cascade; deep branches, period 32 and 64, are slow to follow once strongly unstable).
    pub children_to_first_doubling: bool,
    /// The parameter's domain `[lo, hi]`, where the model states it (the paper's model:
    /// [`crate::models::jumper_floor::model::SweepParam::domain`]): a step leaving it ends on `lo` or `hi` exactly.
    /// `None`: the values [`Hybrid::with`] accepts, their boundary found by bisection.
    pub domain: Option<(f64, f64)>,
}

impl Config {
    /// The period-1 continuation in `param` over `[from, to]` from `tau0 = 0`, with
    /// `max_step = 0.05`, at most 5000 points a branch, no branch switching, the domain that
    /// [`Hybrid::with`] accepts.
    pub fn new(param: &str, from: f64, to: f64) -> Config {
        Config {
            param: param.to_string(),
            from,
            to,
            tau0: 0.0,
            period: 1,
            max_step: 0.05,
            max_points: 5000,
            switch_depth: 0,
            reverse: false,
            children_to_first_doubling: false,
            domain: None,
        }
    }

    /// Checks the range (finite, `to > from`), the step (finite, `> 0`), the period, the point
    /// count (at most [`MAX_POINTS`]) and the switching depth (period `x 2^depth` at most
    /// [`MAX_CONTINUED_PERIOD`]).
    pub fn validate(&self) -> Result<()> {
        crate::error::check_range(self.from, self.to)?;
        check("max-step", self.max_step, |h| h > 0.0, "must be > 0")?;
        check("tau0", self.tau0, |_| true, "")?;
        if self.period == 0 {
            return Err(Error::Zero { what: "period" });
        }
        crate::error::check_count(
            "max-points",
            self.max_points as u64,
            2,
            "must be at least 2 (the start and one step)",
            MAX_POINTS as u64,
        )?;
        let deepest = u64::from(self.period)
            .checked_shl(self.switch_depth)
            .filter(|&p| self.switch_depth < 32 && p <= MAX_CONTINUED_PERIOD);
        if deepest.is_none() {
            return Err(Error::TooLarge {
                what: "period x 2^switch-depth",
                requested: u64::from(self.period).saturating_mul(
                    1u64.checked_shl(self.switch_depth.min(63))
                        .unwrap_or(u64::MAX),
                ),
                limit: MAX_CONTINUED_PERIOD,
            });
        }
        Ok(())
    }
}

/// A located bifurcation.
#[derive(Debug, Clone, PartialEq)]
pub struct Bifurcation {
    /// Kind.
    pub kind: BifurcationKind,
    /// Index of the branch (in [`Continuation::branches`]) it lies on.
    pub branch: usize,
    /// Parameter value `lambda*`.
    pub value: f64,
    /// Period `n` of the orbit (a fixed point of `P^n`).
    pub period: u32,
    /// The orbit's point `x(tau0)` there.
    pub x: Vec<f64>,
    /// The multipliers there, largest modulus first.
    pub multipliers: Vec<Complex64>,
    /// The verification ([`VERIFY_TOL`]): from an independent solve at `lambda*`, the distance
    /// of the nearest real multiplier to `-1` at a doubling (`min_i |mu_i + 1|`) and to `+1` at
    /// a fold, `||mu| - 1|` of a complex multiplier at a Neimark-Sacker point; `NaN` for a
    /// grazing (verified by construction: the mode structures on its two sides differ).
    pub check: f64,
}

/// One point of a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// Parameter value `lambda`.
    pub value: f64,
    /// The orbit's point `x(tau0)`.
    pub x: Vec<f64>,
    /// Multipliers (eigenvalues of `D(P^n)`), largest modulus first.
    pub multipliers: Vec<Complex64>,
    /// Every multiplier inside the unit circle.
    pub stable: bool,
    /// The cyclic sequence of modes along the orbit ([`mode_structure`]).
    pub modes: Vec<BitSet>,
    /// The modes of each forcing period in order ([`mode_sequence`]).
    pub sequence: Vec<Vec<BitSet>>,
}

/// Why a branch ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum BranchEnd {
    /// It left the requested range `[from, to]` (its last point is the first one outside).
    LeftRange,
    /// It reached the boundary of the parameter's domain (say `gamma = 0`); its last point lies
    /// on the boundary.
    DomainBoundary {
        /// The boundary value.
        value: f64,
    },
    /// It holds `max_points` points.
    MaxPoints,
    /// The corrector failed down to the smallest step.
    StepTooSmall,
    /// It came back to a point it had passed (a closed loop or an isola): going on would trace
    /// it again.
    Closed,
    /// A branch switched onto at a doubling, followed only to its own first doubling
    /// ([`Config::children_to_first_doubling`]).
    FirstDoubling,
}

impl BranchEnd {
    /// The end as a docs/conventions.md token: `left-range`, `domain-boundary`, `max-points`,
    /// `step-too-small`, `closed` or `first-doubling` (its value in [`BranchEnd::value`]).
    pub fn token(&self) -> &'static str {
        match self {
            BranchEnd::LeftRange => "left-range",
            BranchEnd::DomainBoundary { .. } => "domain-boundary",
            BranchEnd::MaxPoints => "max-points",
            BranchEnd::StepTooSmall => "step-too-small",
            BranchEnd::Closed => "closed",
            BranchEnd::FirstDoubling => "first-doubling",
        }
    }

    /// The value that goes with the end (`end_value`): the boundary of `domain-boundary`.
    pub fn value(&self) -> Option<f64> {
        match self {
            BranchEnd::DomainBoundary { value } => Some(*value),
            _ => None,
        }
    }

    /// A short description with the parameter's name `param`, e.g. `reached the domain
    /// boundary gamma = 0`.
    pub fn describe(&self, param: &str) -> String {
        match self {
            BranchEnd::LeftRange => "left the range".into(),
            BranchEnd::DomainBoundary { value } => {
                format!("reached the domain boundary {param} = {value}")
            }
            BranchEnd::MaxPoints => "reached the most points per branch".into(),
            BranchEnd::StepTooSmall => "the corrector failed down to the smallest step".into(),
            BranchEnd::Closed => "closed on itself (a loop)".into(),
            BranchEnd::FirstDoubling => "stopped at its first doubling".into(),
        }
    }
}

/// A continued branch of period-`period` orbits.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// Period in forcing periods.
    pub period: u32,
    /// The bifurcation (index in [`Continuation::bifurcations`]) this branch was switched onto
    /// from, if any.
    pub parent: Option<usize>,
    /// Points in the order of continuation.
    pub points: Vec<BranchPoint>,
    /// Why the branch ends.
    pub end: BranchEnd,
    /// The bifurcations met along it, in the order of its arc, as indices into
    /// [`Continuation::bifurcations`] (one found first on another branch, as where two
    /// switchings lead onto one loop, is listed there once and referred to from both).
    pub bifurcations: Vec<usize>,
}

/// Everything a continuation found.
#[derive(Debug, Clone, PartialEq)]
pub struct Continuation {
    /// The configuration.
    pub config: Config,
    /// Branches: the first from the start, then those switched onto.
    pub branches: Vec<Branch>,
    /// Located and verified bifurcations, in the order found along each branch, each once.
    pub bifurcations: Vec<Bifurcation>,
    /// Candidates a test function flagged but the verification rejected.
    pub unconfirmed: Vec<Bifurcation>,
}

impl Continuation {
    /// The period-doubling cascade from the first branch ([`Cascade::of`]).
    pub fn cascade(&self) -> Cascade {
        Cascade::of(&self.branches, &self.bifurcations)
    }

    /// The bifurcations of one kind, in the order found.
    pub fn of_kind(&self, kind: BifurcationKind) -> Vec<&Bifurcation> {
        self.bifurcations
            .iter()
            .filter(|b| b.kind == kind)
            .collect()
    }
}

/// The contact/flight sequence of an orbit as text (docs/conventions.md `sequence`): for each
/// forcing period, each surface's phases in order as `C` (contact: bit `k` of the phase's mode
/// set) or `F` (flight), the surfaces of one period separated by `/`, the periods by a space.
/// One person: `CF CF` for a period-2 orbit with a flight each period; two groups: `CF/CC`.
pub fn sequence_text(sequence: &[Vec<BitSet>], surfaces: usize) -> String {
    let period = |phases: &Vec<BitSet>| {
        (0..surfaces)
            .map(|k| {
                phases
                    .iter()
                    .map(|m| if m.contains(k) { 'C' } else { 'F' })
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("/")
    };
    sequence.iter().map(period).collect::<Vec<_>>().join(" ")
}

/// A bifurcation as a report gives it ([`Report`]).
#[derive(Debug, Clone, Serialize)]
pub struct BifurcationRecord {
    /// `fold`, `period-doubling`, `neimark-sacker` or `grazing`.
    pub kind: BifurcationKind,
    /// The branch it lies on (index into [`Report::branches`]).
    pub branch: usize,
    /// The parameter's value.
    pub value: f64,
    /// Its SI value, where the parameter has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_value: Option<f64>,
    /// Period of the orbit.
    pub period: u32,
    /// The multipliers there, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// The orbit's point `x(tau0)`.
    pub x: Vec<f64>,
    /// The verification ([`Bifurcation::check`]).
    pub check: f64,
}

/// A point of a branch as a report gives it.
#[derive(Debug, Clone, Serialize)]
pub struct PointRecord {
    /// The parameter's value.
    pub value: f64,
    /// Its SI value, where the parameter has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_value: Option<f64>,
    /// The orbit's point `x(tau0)`.
    pub x: Vec<f64>,
    /// The multipliers, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// Every multiplier inside the unit circle.
    pub stable: bool,
    /// The contact/flight sequence ([`sequence_text`]), one entry per forcing period.
    pub sequence: Vec<String>,
}

/// A branch as a report gives it.
#[derive(Debug, Clone, Serialize)]
pub struct BranchRecord {
    /// Its index.
    pub branch: usize,
    /// Its period.
    pub period: u32,
    /// The bifurcation it was switched onto from.
    pub parent: Option<usize>,
    /// Why it ends ([`BranchEnd::token`]).
    pub end: &'static str,
    /// The value that goes with the end ([`BranchEnd::value`]).
    pub end_value: Option<f64>,
    /// The end in words ([`BranchEnd::describe`]).
    #[serde(skip)]
    pub description: String,
    /// The bifurcations along it (indices into [`Report::bifurcations`]).
    pub bifurcations: Vec<usize>,
    /// Its points in the order of continuation.
    pub points: Vec<PointRecord>,
}

/// The cascade as a report gives it ([`Cascade`]).
#[derive(Debug, Clone, Serialize)]
pub struct CascadeRecord {
    /// The parameter values of its doublings, level by level.
    pub doublings: Vec<f64>,
    /// The ratios of consecutive intervals ([`Cascade::ratios`]).
    pub ratios: Vec<f64>,
    /// Their accumulation point ([`Cascade::accumulation`]).
    pub accumulation: Option<f64>,
    /// Why it ends ([`CascadeEnd::token`]).
    pub end: &'static str,
    /// The value that goes with the end.
    pub end_value: Option<f64>,
    /// The period of the branch it ends on, where that is known.
    pub period: Option<u32>,
    /// How that branch ends, for `branch-ends`.
    pub branch_end: Option<&'static str>,
    /// The end in words ([`CascadeEnd::describe`]).
    #[serde(skip)]
    pub description: String,
    /// The other doublings found.
    pub other_doublings: Vec<BifurcationRecord>,
}

/// Everything a continuation found, as the CLI's `--json` and the Python package report it for
/// every model: the model, the parameter (and its SI view), the state's names, the verified and
/// the unconfirmed bifurcations, the cascade, and the branches with their points.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The scenario file the model came from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The model's name ([`Hybrid::name`]).
    pub model: &'static str,
    /// The parameter's name.
    pub param: String,
    /// Its SI name, where it has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si_param: Option<String>,
    /// The start of the range.
    pub start: f64,
    /// Its end.
    pub stop: f64,
    /// The names of the state's components.
    pub state_names: Vec<String>,
    /// The verified bifurcations.
    pub bifurcations: Vec<BifurcationRecord>,
    /// The rejected candidates.
    pub unconfirmed: Vec<BifurcationRecord>,
    /// The period-doubling cascade from the first branch.
    pub cascade: CascadeRecord,
    /// The branches.
    pub branches: Vec<BranchRecord>,
}

impl Continuation {
    /// The continuation's report for the model `sys` it was computed on, with the parameter's
    /// SI view `si` and the scenario file `scenario` where there are any.
    pub fn report<S: Hybrid>(
        &self,
        sys: &S,
        si: Option<&crate::analysis::SiView>,
        scenario: Option<&str>,
    ) -> Report {
        let si_of = |v: f64| si.and_then(|s| (s.value)(v));
        let surfaces = sys.surfaces();
        let bif = |b: &Bifurcation| BifurcationRecord {
            kind: b.kind,
            branch: b.branch,
            value: b.value,
            si_value: si_of(b.value),
            period: b.period,
            multipliers: Multiplier::all(&b.multipliers),
            x: b.x.clone(),
            check: b.check,
        };
        let cascade = self.cascade();
        let branches = self
            .branches
            .iter()
            .enumerate()
            .map(|(i, b)| BranchRecord {
                branch: i,
                period: b.period,
                parent: b.parent,
                end: b.end.token(),
                end_value: b.end.value(),
                description: b.end.describe(&self.config.param),
                bifurcations: b.bifurcations.clone(),
                points: b
                    .points
                    .iter()
                    .map(|p| PointRecord {
                        value: p.value,
                        si_value: si_of(p.value),
                        x: p.x.clone(),
                        multipliers: Multiplier::all(&p.multipliers),
                        stable: p.stable,
                        sequence: p
                            .sequence
                            .iter()
                            .map(|period| sequence_text(std::slice::from_ref(period), surfaces))
                            .collect(),
                    })
                    .collect(),
            })
            .collect();
        Report {
            scenario: scenario.map(str::to_string),
            model: sys.name(),
            param: self.config.param.clone(),
            si_param: si.map(|s| s.name.to_string()),
            start: self.config.from,
            stop: self.config.to,
            state_names: sys.state_names(),
            bifurcations: self.bifurcations.iter().map(bif).collect(),
            unconfirmed: self.unconfirmed.iter().map(bif).collect(),
            cascade: CascadeRecord {
                doublings: cascade.doublings.iter().map(|b| b.value).collect(),
                ratios: cascade.ratios(),
                accumulation: cascade.accumulation(),
                end: cascade.end.token(),
                end_value: cascade.end.value(),
                period: cascade.end.period(),
                branch_end: cascade.end.branch_end(),
                description: cascade.end.describe(&self.config.param),
                other_doublings: cascade.others.iter().map(bif).collect(),
            },
            branches,
        }
    }
}

impl Report {
    /// The branches as a table, one row per point: `branch`, `period`, the parameter (named by
    /// it), its SI value (named by its SI name, where it has one), the state's components, `stable`,
    /// `multiplier<i>_re`, `multiplier<i>_im`, `multiplier<i>_abs` (`i = 1 .. d`) and the
    /// `sequence` (the periods' [`sequence_text`], space-separated). `metadata` goes into the
    /// table (the CSV sidecar, the Parquet footer).
    pub fn table(&self, metadata: Vec<(String, String)>) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table};
        let points: Vec<(usize, u32, &PointRecord)> = self
            .branches
            .iter()
            .flat_map(|b| b.points.iter().map(move |p| (b.branch, b.period, p)))
            .collect();
        let mut t = Table::new(metadata)
            .with(
                "branch",
                points.iter().map(|r| r.0 as u64).collect::<Vec<u64>>(),
            )?
            .with(
                "period",
                points.iter().map(|r| u64::from(r.1)).collect::<Vec<u64>>(),
            )?
            .with(
                &self.param,
                points.iter().map(|r| r.2.value).collect::<Vec<f64>>(),
            )?;
        if let Some(n) = &self.si_param {
            t.push(
                n,
                points
                    .iter()
                    .map(|r| r.2.si_value)
                    .collect::<Vec<Option<f64>>>(),
            )?;
        }
        let xs: Vec<Vec<f64>> = points.iter().map(|r| r.2.x.clone()).collect();
        t.push_rows(&self.state_names, &xs)?;
        t.push(
            "stable",
            points.iter().map(|r| r.2.stable).collect::<Vec<bool>>(),
        )?;
        let d = self.state_names.len();
        let mut mu_names = Vec::with_capacity(3 * d);
        for i in 1..=d {
            mu_names.extend([
                format!("multiplier{i}_re"),
                format!("multiplier{i}_im"),
                format!("multiplier{i}_abs"),
            ]);
        }
        let mus: Vec<Vec<f64>> = points
            .iter()
            .map(|r| {
                r.2.multipliers
                    .iter()
                    .flat_map(|m| [m.re, m.im, m.abs])
                    .collect()
            })
            .collect();
        t.push_rows(&mu_names, &mus)?;
        let mut sequence = Labels::default();
        for r in &points {
            sequence.push(&r.2.sequence.join(" "));
        }
        t.push("sequence", sequence)?;
        Ok(t)
    }
}

/// What a cascade reads of a located bifurcation: its kind and parameter value.
pub trait Located: Clone {
    /// The kind.
    fn kind(&self) -> BifurcationKind;
    /// The parameter value `lambda*`.
    fn value(&self) -> f64;
}

/// What a cascade reads of a branch: its period, parent, bifurcations and end.
pub trait Traced {
    /// The period.
    fn period(&self) -> u32;
    /// The bifurcation it was switched onto from.
    fn parent(&self) -> Option<usize>;
    /// The bifurcations met along it, in order (indices).
    fn bifurcations(&self) -> &[usize];
    /// Why it ends.
    fn end(&self) -> BranchEnd;
}

impl Located for Bifurcation {
    fn kind(&self) -> BifurcationKind {
        self.kind
    }
    fn value(&self) -> f64 {
        self.value
    }
}

impl Traced for Branch {
    fn period(&self) -> u32 {
        self.period
    }
    fn parent(&self) -> Option<usize> {
        self.parent
    }
    fn bifurcations(&self) -> &[usize] {
        &self.bifurcations
    }
    fn end(&self) -> BranchEnd {
        self.end
    }
}

/// A period-doubling cascade read off a continuation ([`Cascade::of`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cascade<B = Bifurcation> {
    /// The doublings, level by level: on the first branch its first doubling, then on each
    /// branch born at a doubling the first doubling reached along its arc from the switching
    /// point.
    pub doublings: Vec<B>,
    /// Why the cascade stops where it does.
    pub end: CascadeEnd,
    /// The other doublings found: of other families (reached through folds, or born at a
    /// doubling that is not a level of the cascade), each with the branch it lies on.
    pub others: Vec<B>,
}

/// Why a cascade stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum CascadeEnd {
    /// The first branch does not double in the range.
    NoDoubling,
    /// The last doubling was not switched at (the switch depth was reached, or no doubled orbit
    /// was found there).
    NotSwitched,
    /// The branch born at the last doubling folds back at `value` before it doubles: the
    /// cascade is incomplete, and what lies beyond the fold is another family.
    Fold {
        /// Period of the branch.
        period: u32,
        /// The fold's parameter value.
        value: f64,
    },
    /// The branch born at the last doubling ends without doubling.
    BranchEnds {
        /// Period of the branch.
        period: u32,
        /// How it ends.
        end: BranchEnd,
    },
}

impl CascadeEnd {
    /// The end as a docs/conventions.md token: `no-doubling`, `not-switched`, `fold` or
    /// `branch-ends`.
    pub fn token(&self) -> &'static str {
        match self {
            CascadeEnd::NoDoubling => "no-doubling",
            CascadeEnd::NotSwitched => "not-switched",
            CascadeEnd::Fold { .. } => "fold",
            CascadeEnd::BranchEnds { .. } => "branch-ends",
        }
    }

    /// The value that goes with the end (`end_value`): the fold's parameter value, or the
    /// boundary where the branch born at the last doubling ends on one.
    pub fn value(&self) -> Option<f64> {
        match self {
            CascadeEnd::Fold { value, .. } => Some(*value),
            CascadeEnd::BranchEnds { end, .. } => end.value(),
            _ => None,
        }
    }

    /// The period of the branch born at the last doubling, for `fold` and `branch-ends`.
    pub fn period(&self) -> Option<u32> {
        match self {
            CascadeEnd::Fold { period, .. } | CascadeEnd::BranchEnds { period, .. } => {
                Some(*period)
            }
            _ => None,
        }
    }

    /// How the branch born at the last doubling ends, for `branch-ends`.
    pub fn branch_end(&self) -> Option<&'static str> {
        match self {
            CascadeEnd::BranchEnds { end, .. } => Some(end.token()),
            _ => None,
        }
    }

    /// A short description with the parameter's name `param`, e.g. `incomplete: the period-4
    /// branch born at the last doubling folds back at eta = 1.6132 before it doubles`.
    pub fn describe(&self, param: &str) -> String {
        match self {
            CascadeEnd::NoDoubling => "the first branch does not double in the range".into(),
            CascadeEnd::NotSwitched => {
                "the last doubling was not switched at (switch depth reached, or no doubled orbit found)".into()
            }
            CascadeEnd::Fold { period, value } => format!(
                "incomplete: the period-{period} branch born at the last doubling folds back at {param} = {value:.10} before it doubles"
            ),
            CascadeEnd::BranchEnds { period, end } => format!(
                "incomplete: the period-{period} branch born at the last doubling {} without doubling",
                end.describe(param)
            ),
        }
    }
}

impl<B: Located> Cascade<B> {
    /// The cascade of a continuation's `branches` and `bifurcations`: the first doubling of the
    /// first branch, then on the branch switched onto there its first doubling, and so on. Folds
    /// of the first branch (its S-shape near grazing) belong to its family; on a branch born at
    /// a doubling, a fold reached before its first doubling ends the cascade.
    pub fn of<R: Traced>(branches: &[R], bifurcations: &[B]) -> Cascade<B> {
        let mut doublings = Vec::new();
        let mut chain = Vec::new();
        let mut branch = 0;
        let end = loop {
            let Some(on) = branches.get(branch) else {
                break CascadeEnd::NoDoubling;
            };
            let first = on.bifurcations().iter().copied().find(|&k| {
                let kind = bifurcations[k].kind();
                kind == BifurcationKind::PeriodDoubling
                    || (branch != 0 && kind == BifurcationKind::Fold)
            });
            match first {
                None if branch == 0 => break CascadeEnd::NoDoubling,
                None => {
                    break CascadeEnd::BranchEnds {
                        period: on.period(),
                        end: on.end(),
                    };
                }
                Some(k) if bifurcations[k].kind() == BifurcationKind::Fold => {
                    break CascadeEnd::Fold {
                        period: on.period(),
                        value: bifurcations[k].value(),
                    };
                }
                Some(id) => {
                    doublings.push(bifurcations[id].clone());
                    chain.push(id);
                    match branches.iter().position(|b| b.parent() == Some(id)) {
                        Some(child) => branch = child,
                        None => break CascadeEnd::NotSwitched,
                    }
                }
            }
        };
        let others = bifurcations
            .iter()
            .enumerate()
            .filter(|(id, b)| b.kind() == BifurcationKind::PeriodDoubling && !chain.contains(id))
            .map(|(_, b)| b.clone())
            .collect();
        Cascade {
            doublings,
            end,
            others,
        }
    }

    /// The ratios `(lambda_k - lambda_{k-1}) / (lambda_{k+1} - lambda_k)` of successive doubling
    /// intervals, which tend to Feigenbaum's `delta = 4.669...` in a smooth cascade.
    pub fn ratios(&self) -> Vec<f64> {
        self.doublings
            .windows(3)
            .map(|w| (w[1].value() - w[0].value()) / (w[2].value() - w[1].value()))
            .collect()
    }

    /// The accumulation point extrapolated geometrically from the last two intervals,
    /// `lambda_N + (lambda_N - lambda_{N-1}) / (delta - 1)` with `delta` the last ratio; `None`
    /// with fewer than three doublings or a last ratio not above 1.
    pub fn accumulation(&self) -> Option<f64> {
        let r = *self.ratios().last()?;
        let n = self.doublings.len();
        let (a, b) = (self.doublings[n - 2].value(), self.doublings[n - 1].value());
        (r > 1.0).then(|| b + (b - a) / (r - 1.0))
    }
}

/// The cyclic sequence of modes along the orbit through `x(tau0)` over `n` periods: the modes of
/// the stretches of positive length in order, joined across period ends, closed cyclically (the
/// last stretch runs on into the first) and rotated to the lexicographically smallest rotation,
/// so an event moving across the section leaves it unchanged and a stretch born or dying at a
/// grazing changes it.
pub fn mode_structure<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> Result<Vec<BitSet>> {
    Ok(cyclic(&mode_sequence(sys, tau0, x, n)?))
}

/// The cyclic mode structure ([`mode_structure`]) of per-period mode sequences.
pub fn cyclic(sequence: &[Vec<BitSet>]) -> Vec<BitSet> {
    let mut v: Vec<BitSet> = Vec::new();
    for c in sequence.iter().flatten() {
        if v.last() != Some(c) {
            v.push(c.clone());
        }
    }
    if v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    let best = (0..v.len())
        .min_by(|&a, &b| {
            let ra = v[a..].iter().chain(&v[..a]);
            let rb = v[b..].iter().chain(&v[..b]);
            ra.cmp(rb)
        })
        .unwrap_or(0);
    v.rotate_left(best);
    v
}

/// `det(D(P^n) + I)`: changes sign where a real multiplier passes -1.
fn pd_test(j: &DMatrix<f64>) -> f64 {
    (j + DMatrix::<f64>::identity(j.nrows(), j.ncols())).determinant()
}

/// Whether a multiplier is complex (not on the real axis to rounding).
fn is_complex(m: &Complex64) -> bool {
    m.im.abs() > 1e-12 * m.norm().max(1e-300)
}

/// The number of complex multipliers outside the unit circle: changes at a Neimark-Sacker
/// point (and where a pair outside it meets the real axis, which the verification rejects).
fn ns_count(mu: &[Complex64]) -> usize {
    mu.iter()
        .filter(|m| is_complex(m) && m.norm() > 1.0)
        .count()
}

/// The 2-D Neimark-Sacker test: `det D(P^n) - 1` where the multipliers `mu` (of `j`) are a
/// complex pair (`|mu|^2 = det`), else `NaN`.
fn ns_test_2d(j: &DMatrix<f64>, mu: &[Complex64]) -> f64 {
    if mu[0].im != 0.0 {
        j.determinant() - 1.0
    } else {
        f64::NAN
    }
}

/// `|f|`: `hypot` in dimension 2 (the 2-D stack's rounding), else nalgebra's norm.
fn vnorm(f: &DVector<f64>) -> f64 {
    if f.len() == 2 {
        f[0].hypot(f[1])
    } else {
        f.norm()
    }
}

struct Ctx<'a, S: Hybrid> {
    sys: &'a S,
    cfg: &'a Config,
    /// Checked at every continuation step and every period of every `P^n`.
    watch: &'a dyn Watch,
}

/// `F`, `DF` (`d x (d+1)`) and `D(P^n)` at a point.
struct Eval {
    f: DVector<f64>,
    df: DMatrix<f64>,
    jac: DMatrix<f64>,
}

/// Newton's iterations at fixed parameter in the location, the boundary and branch switching
/// (a start near the orbit).
const NEWTON_ITER: u32 = 30;

impl<S: Hybrid> Ctx<'_, S> {
    fn at(&self, v: f64) -> Result<S> {
        self.sys.with(&self.cfg.param, v)
    }

    /// The model admits the parameter value `v`: inside [`Config::domain`] where it is given,
    /// else accepted by [`Hybrid::with`].
    fn admits(&self, v: f64) -> bool {
        match self.cfg.domain {
            Some((lo, hi)) => (lo..=hi).contains(&v),
            None => self.at(v).is_ok(),
        }
    }

    fn eval(&self, n: u32, x: &[f64], v: f64) -> Result<Eval> {
        let d = x.len();
        let tau0 = self.cfg.tau0;
        let sys = self.at(v)?;
        let mut px = StateVec::from_elem(0.0, d);
        let mut jac = DMatrix::zeros(0, 0);
        map_from(sys, tau0, x, n, &mut px, Some(&mut jac), None, self.watch)?;
        // Central differences inside the domain, one-sided within h of its boundary (never
        // evaluating the map at a parameter the model does not admit).
        let h = 1e-6 * v.abs().max(1.0);
        let side = |w: f64| match self.cfg.domain {
            Some((lo, hi)) if !(lo..=hi).contains(&w) => None,
            _ => self.at(w).ok(),
        };
        let plus = side(v + h);
        let minus = side(v - h);
        let image = |s: S| -> Result<StateVec> {
            let mut out = StateVec::from_elem(0.0, d);
            map_from(s, tau0, x, n, &mut out, None, None, self.watch)?;
            Ok(out)
        };
        let (pa, pb, width) = match (minus, plus) {
            (Some(m), Some(p)) => (image(m)?, image(p)?, 2.0 * h),
            (None, Some(p)) => (px.clone(), image(p)?, h),
            (Some(m), None) => (image(m)?, px.clone(), h),
            (None, None) => {
                return Err(Error::InvalidKey {
                    key: self.cfg.param.clone(),
                    value: v,
                    requirement: "the model admits no neighbouring value to differentiate at"
                        .into(),
                });
            }
        };
        let mut df = DMatrix::<f64>::zeros(d, d + 1);
        df.view_mut((0, 0), (d, d)).copy_from(&jac);
        for i in 0..d {
            df[(i, i)] -= 1.0;
            df[(i, d)] = (pb[i] - pa[i]) / width;
        }
        let f = DVector::from_iterator(d, px.iter().zip(x).map(|(a, b)| a - b));
        Ok(Eval { f, df, jac })
    }

    /// The unit null vector of `df`, oriented along `prev` (or towards increasing parameter): in
    /// dimension 2 the cross product of its two rows, else the right singular vector of its
    /// smallest singular value.
    fn tangent(df: &DMatrix<f64>, prev: Option<&DVector<f64>>) -> DVector<f64> {
        let d = df.nrows();
        if d == 2 {
            let row = |i: usize| Vector3::new(df[(i, 0)], df[(i, 1)], df[(i, 2)]);
            let t = row(0).cross(&row(1)).normalize();
            let dot = match prev {
                Some(p) => Vector3::new(p[0], p[1], p[2]).dot(&t),
                None => t[2],
            };
            let t = if dot < 0.0 { -t } else { t };
            return DVector::from_column_slice(t.as_slice());
        }
        let mut sq = DMatrix::<f64>::zeros(d + 1, d + 1);
        sq.view_mut((0, 0), (d, d + 1)).copy_from(df);
        let svd = sq.svd(false, true);
        let vt = svd.v_t.expect("asked for V");
        let k = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map_or(d, |(k, _)| k);
        let mut t: DVector<f64> = vt.row(k).transpose();
        t /= t.norm();
        let dot = match prev {
            Some(p) => p.dot(&t),
            None => t[d],
        };
        if dot < 0.0 {
            t = -t;
        }
        t
    }

    /// The corrector's step `dy`: the bordered system `[DF; t] dy = (F, t . (y - y_pred))` by
    /// LU with partial pivoting (fixed-size in dimension 2); `None` if it is singular or the
    /// step not finite.
    fn bordered_step(
        e: &Eval,
        t: &DVector<f64>,
        y: &DVector<f64>,
        pred: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        let d = e.f.len();
        let dy = if d == 2 {
            let g = t[0] * (y[0] - pred[0]) + t[1] * (y[1] - pred[1]) + t[2] * (y[2] - pred[2]);
            let row = |i: usize| RowVector3::new(e.df[(i, 0)], e.df[(i, 1)], e.df[(i, 2)]);
            let m = Matrix3::from_rows(&[row(0), row(1), RowVector3::new(t[0], t[1], t[2])]);
            let s = m.lu().solve(&Vector3::new(e.f[0], e.f[1], g))?;
            DVector::from_column_slice(s.as_slice())
        } else {
            let mut m = DMatrix::<f64>::zeros(d + 1, d + 1);
            m.view_mut((0, 0), (d, d + 1)).copy_from(&e.df);
            m.row_mut(d).copy_from(&t.transpose());
            let mut r = DVector::<f64>::zeros(d + 1);
            r.rows_mut(0, d).copy_from(&e.f);
            r[d] = t.dot(&(y - pred));
            m.lu().solve(&r)?
        };
        dy.iter().all(|c| c.is_finite()).then_some(dy)
    }

    /// Newton on `F(y) = 0`, `t . (y - y_pred) = 0`.
    fn correct(&self, n: u32, pred: &DVector<f64>, t: &DVector<f64>) -> Option<DVector<f64>> {
        let d = pred.len() - 1;
        let mut y = pred.clone();
        let mut last_step = f64::INFINITY;
        for _ in 0..12 {
            let e = self.eval(n, &y.as_slice()[..d], y[d]).ok()?;
            let dy = Self::bordered_step(&e, t, &y, pred)?;
            y -= &dy;
            let step = dy.norm();
            if step < 1e-12 * (1.0 + y[d].abs()) && vnorm(&e.f) < 1e-9 {
                return Some(y);
            }
            last_step = step;
        }
        let e = self.eval(n, &y.as_slice()[..d], y[d]).ok()?;
        // For long orbits (period 32, 64) the residual stalls at the rounding floor of the map,
        // a few 1e-12 and more where the orbit is unstable, and the steps are noise: converged
        // where the last one was below 1e-11.
        let residual = vnorm(&e.f);
        let scale = if d == 2 {
            1.0 + y[0].hypot(y[1]) + y[2].abs()
        } else {
            1.0 + y.norm()
        };
        (residual < 1e-11 || crate::analysis::orbit::at_rounding_floor(residual, last_step, scale))
            .then_some(y)
    }

    fn point(&self, n: u32, y: &DVector<f64>, jac: &DMatrix<f64>) -> Result<BranchPoint> {
        let d = y.len() - 1;
        let mu = multipliers(jac);
        let x = y.as_slice()[..d].to_vec();
        let sequence = mode_sequence(&self.at(y[d])?, self.cfg.tau0, &x, n)?;
        Ok(BranchPoint {
            value: y[d],
            stable: mu.iter().all(|m| m.norm() < 1.0),
            multipliers: mu,
            modes: cyclic(&sequence),
            sequence,
            x,
        })
    }

    fn solve_at(&self, v: f64, n: u32, x: &[f64], max_iter: u32) -> Option<Orbit> {
        find(
            &self.at(v).ok()?,
            self.cfg.tau0,
            n,
            x,
            1e-12,
            max_iter,
            self.watch,
        )
        .ok()
    }

    /// Where a step from the admitted `good` towards the value `bad` leaves the domain: `lo` or
    /// `hi` of [`Config::domain`], else the admitted end of a bisection to rounding.
    fn boundary(&self, mut good: f64, mut bad: f64) -> f64 {
        if let Some((lo, hi)) = self.cfg.domain {
            return if bad < lo { lo } else { hi };
        }
        for _ in 0..200 {
            let mid = 0.5 * (good + bad);
            if mid == good || mid == bad {
                break;
            }
            if self.admits(mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        good
    }
}

/// Continues the period-`cfg.period` orbit found by Newton from `guess` at `cfg.from` (or at
/// `cfg.to` with `reverse`) over `[from, to]`, switching onto period-doubled branches
/// `switch_depth` levels deep (the period-`2n` orbit a little past the doubling, from the
/// doubling point displaced along the eigenvector `v` of the multiplier -1,
/// `(D(P^n) + I) v = 0`).
///
/// `watch` is checked at every continuation step and every period of every `P^n`
/// ([`Error::Cancelled`] once it asks to stop; no partial continuation is returned).
pub fn continue_orbit<S: Hybrid>(
    sys: &S,
    cfg: &Config,
    guess: &[f64],
    watch: &dyn Watch,
) -> Result<Continuation> {
    cfg.validate()?;
    sys.get(&cfg.param)?;
    let ctx = Ctx { sys, cfg, watch };
    let d = sys.dim();
    let v0 = if cfg.reverse { cfg.to } else { cfg.from };
    let start = find(&ctx.at(v0)?, cfg.tau0, cfg.period, guess, 1e-12, 50, watch)?;
    let mut dir = DVector::<f64>::zeros(d + 1);
    dir[d] = if cfg.reverse { -1.0 } else { 1.0 };
    let mut y0 = DVector::<f64>::zeros(d + 1);
    y0.rows_mut(0, d).copy_from_slice(&start.x);
    y0[d] = v0;
    let mut out = Continuation {
        config: cfg.clone(),
        branches: Vec::new(),
        bifurcations: Vec::new(),
        unconfirmed: Vec::new(),
    };
    let mut queue = vec![(cfg.period, y0, dir, 0u32, None)];
    while let Some((n, y0, t0, depth, parent)) = queue.pop() {
        watch.check()?;
        let stop_at_doubling = parent.is_some() && cfg.children_to_first_doubling;
        let (mut branch, bifs, rejected) = trace(&ctx, n, y0, t0, stop_at_doubling)?;
        branch.parent = parent;
        let index = out.branches.len();
        for mut b in bifs {
            // A branch that meets another (a loop, or two switchings onto one family) finds
            // the same point again: it is reported once, and switched at once.
            if let Some(k) = out.bifurcations.iter().position(|o| same(o, &b)) {
                branch.bifurcations.push(k);
                continue;
            }
            branch.bifurcations.push(out.bifurcations.len());
            b.branch = index;
            if b.kind == BifurcationKind::PeriodDoubling && depth < cfg.switch_depth {
                if let Some((y, t)) = switch_branch(&ctx, &b) {
                    queue.push((2 * n, y, t, depth + 1, Some(out.bifurcations.len())));
                }
            }
            out.bifurcations.push(b);
        }
        for mut b in rejected {
            b.branch = index;
            out.unconfirmed.push(b);
        }
        out.branches.push(branch);
    }
    Ok(out)
}

/// The same bifurcation found twice: same kind and period, the same parameter to 1e-8.
fn same(a: &Bifurcation, b: &Bifurcation) -> bool {
    a.kind == b.kind
        && a.period == b.period
        && (a.value - b.value).abs() <= 1e-8 * a.value.abs().max(1.0)
}

/// Verifies a candidate bifurcation of a continuation of `sys` with `cfg` (see [`VERIFY_TOL`]):
/// sets its `check`, point and multipliers from an independent solve at its parameter (at a
/// fold, where Newton at fixed parameter is singular, from the located point's own residual
/// and `D(P^n)`), and says whether it passed. Every bifurcation [`continue_orbit`] lists has
/// passed.
pub fn verify_bifurcation<S: Hybrid>(sys: &S, cfg: &Config, b: &mut Bifurcation) -> bool {
    verify(
        &Ctx {
            sys,
            cfg,
            watch: &Unwatched,
        },
        b,
    )
}

fn verify<S: Hybrid>(ctx: &Ctx<'_, S>, b: &mut Bifurcation) -> bool {
    let Ok(sys) = ctx.at(b.value) else {
        return false;
    };
    let n = b.period;
    let solved = match b.kind {
        BifurcationKind::Grazing => {
            b.check = f64::NAN;
            return true;
        }
        BifurcationKind::Fold => map_n(&sys, ctx.cfg.tau0, &b.x, n, true, ctx.watch)
            .ok()
            .and_then(|img| {
                let r: Vec<f64> = img.x.iter().zip(&b.x).map(|(p, q)| p - q).collect();
                (norm(&r) <= 1e-9 * (1.0 + norm(&b.x)))
                    .then(|| (b.x.clone(), img.jacobian.expect("asked for the Jacobian")))
            }),
        _ => find(&sys, ctx.cfg.tau0, n, &b.x, 1e-12, 50, ctx.watch)
            .ok()
            .map(|o| (o.x, o.jacobian)),
    };
    let Some((x, jac)) = solved else {
        b.check = f64::INFINITY;
        return false;
    };
    let mu = multipliers(&jac);
    // The distance of the nearest real multiplier to `target`.
    let real = |target: f64| {
        mu.iter()
            .filter(|m| m.im == 0.0)
            .map(|m| (m.re - target).abs())
            .fold(f64::INFINITY, f64::min)
    };
    b.check = match b.kind {
        BifurcationKind::PeriodDoubling => real(-1.0),
        BifurcationKind::Fold => real(1.0),
        // Neimark-Sacker: a complex pair on the unit circle.
        _ if mu.len() == 2 => {
            if mu[0].im != 0.0 {
                (mu[0].norm() - 1.0).abs()
            } else {
                f64::INFINITY
            }
        }
        _ => mu
            .iter()
            .filter(|m| is_complex(m))
            .map(|m| (m.norm() - 1.0).abs())
            .fold(f64::INFINITY, f64::min),
    };
    b.x = x;
    b.multipliers = mu;
    b.check <= VERIFY_TOL
}

type Traced3 = (Branch, Vec<Bifurcation>, Vec<Bifurcation>);

/// Follows one branch from `y0` (tangent oriented along `t0`) until it leaves the range, meets
/// the domain's boundary, closes, or holds `max_points` points. The test functions between
/// consecutive points are in [`detect`].
fn trace<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    n: u32,
    y0: DVector<f64>,
    t0: DVector<f64>,
    stop_at_doubling: bool,
) -> Result<Traced3> {
    let cfg = ctx.cfg;
    let d = y0.len() - 1;
    let e0 = ctx.eval(n, &y0.as_slice()[..d], y0[d])?;
    let mut t = Ctx::<S>::tangent(&e0.df, Some(&t0));
    let mut y = y0;
    let mut points = vec![ctx.point(n, &y, &e0.jac)?];
    let mut bifs = Vec::new();
    let mut rejected = Vec::new();
    let mut ds = 0.1 * cfg.max_step;
    let mut j_prev = e0.jac;
    let mut end = BranchEnd::MaxPoints;
    // Arclength of each point, to tell a return to a passed point from the next step.
    let mut arc = vec![0.0f64];
    while points.len() < cfg.max_points {
        ctx.watch.check()?;
        // A predicted parameter the model does not admit is replaced by the boundary of the
        // admitted values, where the orbit is solved at fixed parameter and the branch ends.
        let wanted = y[d] + ds * t[d];
        let bound = (!ctx.admits(wanted)).then(|| ctx.boundary(y[d], wanted));
        let step = match bound {
            Some(b) if b == y[d] || t[d] == 0.0 => {
                end = BranchEnd::DomainBoundary { value: y[d] };
                break;
            }
            Some(b) => (b - y[d]) / t[d],
            None => ds,
        };
        let mut pred = &y + &t * step;
        if let Some(b) = bound {
            pred[d] = b;
        }
        // Accept a corrected point only near the prediction (else the corrector may have jumped
        // to another branch).
        let near = |yn: &DVector<f64>| (yn - &pred).norm() <= step.abs();
        let corrected = match bound {
            Some(b) => ctx
                .solve_at(b, n, &pred.as_slice()[..d], NEWTON_ITER)
                .map(|o| {
                    let mut v = pred.clone();
                    v.rows_mut(0, d).copy_from_slice(&o.x);
                    v
                }),
            None => ctx.correct(n, &pred, &t),
        };
        let Some(yn) = corrected.filter(near) else {
            ds = 0.5 * step;
            if ds.abs() < 1e-9 * cfg.max_step {
                end = BranchEnd::StepTooSmall;
                break;
            }
            continue;
        };
        let en = ctx.eval(n, &yn.as_slice()[..d], yn[d])?;
        let tn = Ctx::<S>::tangent(&en.df, Some(&t));
        let pn = ctx.point(n, &yn, &en.jac)?;
        let prev = points.last().expect("a first point");
        let found_before = bifs.len();
        let ends = Step {
            y: &y,
            t: &t,
            step,
            tn: &tn,
            j_prev: &j_prev,
            jn: &en.jac,
        };
        detect(ctx, n, prev, &pn, &ends, &mut bifs);
        // Each candidate is verified before it is reported.
        for mut b in bifs.split_off(found_before) {
            if verify(ctx, &mut b) {
                bifs.push(b);
            } else {
                rejected.push(b);
            }
        }
        let leaving = yn[d] < cfg.from || yn[d] > cfg.to;
        let travelled = arc.last().copied().unwrap_or(0.0) + (&yn - &y).norm();
        // Back at a point passed more than a few steps of arclength ago: a closed branch.
        let closed = points.iter().zip(&arc).any(|(q, &s)| {
            let dist =
                q.x.iter()
                    .zip(yn.iter())
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    + (q.value - yn[d]).powi(2);
            travelled - s > 4.0 * cfg.max_step && dist.sqrt() < step.abs().max(1e-9)
        });
        arc.push(travelled);
        points.push(pn);
        y = yn;
        t = tn;
        j_prev = en.jac;
        if leaving {
            end = BranchEnd::LeftRange;
            break;
        }
        if closed {
            end = BranchEnd::Closed;
            break;
        }
        if stop_at_doubling
            && bifs[found_before..]
                .iter()
                .any(|b| b.kind == BifurcationKind::PeriodDoubling)
        {
            end = BranchEnd::FirstDoubling;
            break;
        }
        if bound.is_some() {
            end = BranchEnd::DomainBoundary { value: y[d] };
            break;
        }
        ds = (step * 1.5).min(cfg.max_step);
    }
    Ok((
        Branch {
            period: n,
            parent: None,
            points,
            end,
            bifurcations: Vec::new(),
        },
        bifs,
        rejected,
    ))
}

/// One accepted step of a branch: from `y` along the tangent `t` by `step`, to a point with
/// tangent `tn`; the Jacobians `D(P^n)` at both ends.
struct Step<'a> {
    y: &'a DVector<f64>,
    t: &'a DVector<f64>,
    step: f64,
    tn: &'a DVector<f64>,
    j_prev: &'a DMatrix<f64>,
    jn: &'a DMatrix<f64>,
}

/// The test functions between consecutive points `a` and `b` of a branch: every candidate
/// bifurcation between them, located, pushed onto `found` (unverified).
fn detect<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    n: u32,
    a: &BranchPoint,
    b: &BranchPoint,
    s: &Step<'_>,
    found: &mut Vec<Bifurcation>,
) {
    let d = s.y.len() - 1;
    // Fold: the parameter component of the tangent changes sign.
    if s.t[d] * s.tn[d] < 0.0 {
        found.extend(locate_fold(ctx, n, s.y, s.t, s.step));
    }
    // Period doubling.
    if pd_test(s.j_prev) * pd_test(s.jn) < 0.0 {
        found.extend(locate_on_lambda(
            ctx,
            n,
            a,
            b,
            BifurcationKind::PeriodDoubling,
            false,
            |o, _| pd_test(&o.jacobian),
        ));
    }
    // Neimark-Sacker.
    if d == 2 {
        let (p, q) = (
            ns_test_2d(s.j_prev, &a.multipliers),
            ns_test_2d(s.jn, &b.multipliers),
        );
        if p.is_finite() && q.is_finite() && p * q < 0.0 {
            found.extend(locate_on_lambda(
                ctx,
                n,
                a,
                b,
                BifurcationKind::NeimarkSacker,
                false,
                |o, _| ns_test_2d(&o.jacobian, &o.multipliers),
            ));
        }
    } else {
        let count = ns_count(&a.multipliers);
        if count != ns_count(&b.multipliers) {
            found.extend(locate_on_lambda(
                ctx,
                n,
                a,
                b,
                BifurcationKind::NeimarkSacker,
                false,
                |o, _| {
                    if ns_count(&o.multipliers) == count {
                        1.0
                    } else {
                        -1.0
                    }
                },
            ));
        }
    }
    // Grazing: the cyclic mode structure changes.
    if a.modes != b.modes {
        let sig = &a.modes;
        found.extend(locate_on_lambda(
            ctx,
            n,
            a,
            b,
            BifurcationKind::Grazing,
            true,
            |_, m| {
                if m == sig.as_slice() { 1.0 } else { -1.0 }
            },
        ));
    }
}

/// Bisection on the parameter between two branch points for a sign change of
/// `test(orbit, mode structure)`, the orbit re-solved by Newton at each parameter from the
/// nearer end; to `1e-10 max(1, |lambda|)`.
fn locate_on_lambda<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    n: u32,
    a: &BranchPoint,
    b: &BranchPoint,
    kind: BifurcationKind,
    needs_modes: bool,
    test: impl Fn(&Orbit, &[BitSet]) -> f64,
) -> Option<Bifurcation> {
    let eval = |v: f64, x: &[f64]| -> Option<(f64, Orbit)> {
        let o = ctx.solve_at(v, n, x, NEWTON_ITER)?;
        let modes = if needs_modes {
            mode_structure(&ctx.at(v).ok()?, ctx.cfg.tau0, &o.x, n).ok()?
        } else {
            Vec::new()
        };
        Some((test(&o, &modes), o))
    };
    let (mut lo, mut xlo) = (a.value, a.x.clone());
    let (mut hi, mut xhi) = (b.value, b.x.clone());
    let (mut flo, _) = eval(lo, &xlo)?;
    let mut last: Option<Orbit> = None;
    for _ in 0..80 {
        if (hi - lo).abs() <= 1e-10 * lo.abs().max(1.0) {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let from = if (mid - lo).abs() < (mid - hi).abs() {
            &xlo
        } else {
            &xhi
        };
        let Some((fm, om)) = eval(mid, from) else {
            break;
        };
        if fm * flo > 0.0 {
            lo = mid;
            xlo = om.x.clone();
            flo = fm;
        } else {
            hi = mid;
            xhi = om.x.clone();
        }
        last = Some(om);
    }
    let o = match last {
        Some(o) => o,
        None => ctx.solve_at(lo, n, &xlo, NEWTON_ITER)?,
    };
    Some(Bifurcation {
        kind,
        branch: 0,
        value: 0.5 * (lo + hi),
        period: n,
        multipliers: o.multipliers,
        x: o.x,
        check: f64::NAN,
    })
}

/// Bisection on the arclength step from `y` along `t` for the sign change of the tangent's
/// parameter component (a fold), to `1e-10` of the step.
fn locate_fold<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    n: u32,
    y: &DVector<f64>,
    t: &DVector<f64>,
    ds: f64,
) -> Option<Bifurcation> {
    let d = y.len() - 1;
    let at = |s: f64| -> Option<(DVector<f64>, f64, DMatrix<f64>)> {
        let pred = y + t * s;
        let yc = ctx.correct(n, &pred, t)?;
        let e = ctx.eval(n, &yc.as_slice()[..d], yc[d]).ok()?;
        Some((yc, Ctx::<S>::tangent(&e.df, Some(t))[d], e.jac))
    };
    let (mut lo, mut hi) = (0.0, ds);
    let mut best = None;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let (yc, tl, j) = at(mid)?;
        best = Some((yc, j));
        if tl * t[d] > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if (hi - lo).abs() < 1e-10 * ds.abs().max(1e-3) {
            break;
        }
    }
    let (yc, j) = best?;
    Some(Bifurcation {
        kind: BifurcationKind::Fold,
        branch: 0,
        value: yc[d],
        period: n,
        x: yc.as_slice()[..d].to_vec(),
        multipliers: multipliers(&j),
        check: f64::NAN,
    })
}

/// The unit eigenvector `v` of the multiplier -1, `(J + I) v = 0`: in dimension 2 the normal of
/// the first row of `J + I`, kept rather than nalgebra's SVD (its vector starts the switched
/// branches a rounding away, which moved the P2 doubling at Omega = 1.0 in the reproduce report
/// by 2e-10); else the right singular vector of the smallest singular value of `J + I`.
fn eigenvector_of_minus_one(j: &DMatrix<f64>) -> Option<Vec<f64>> {
    let d = j.nrows();
    if d == 2 {
        let (a, c) = (j[(0, 0)] + 1.0, j[(0, 1)]);
        let w = if a.abs() + c.abs() > 0.0 {
            [-c, a]
        } else {
            [1.0, 0.0]
        };
        let s = w[0].hypot(w[1]);
        return Some(vec![w[0] / s, w[1] / s]);
    }
    let a = j + DMatrix::<f64>::identity(d, d);
    let svd = a.svd(false, true);
    let k = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|p, q| p.1.total_cmp(q.1))
        .map(|(k, _)| k)?;
    Some(svd.v_t?.row(k).iter().copied().collect())
}

/// A start on the period-doubled branch: the period-`2n` orbit a little past the doubling,
/// found by Newton from the doubling point displaced along the eigenvector `v` of the
/// multiplier -1 ([`eigenvector_of_minus_one`]), with the parameter offset
/// `eps max(1, |lambda*|)` and the displacement `~ sqrt(eps)` (the doubled orbit's distance from
/// the old one grows like the square root of the offset). The offset starts small: the next
/// doubling of a deep level comes a few 1e-5 later (the intervals shrink by about 4.67 a level),
/// and a start past it would miss it.
fn switch_branch<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    b: &Bifurcation,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = b.period;
    let d = b.x.len();
    let sys = ctx.at(b.value).ok()?;
    let j = map_n(&sys, ctx.cfg.tau0, &b.x, n, true, ctx.watch)
        .ok()?
        .jacobian?;
    let v = eigenvector_of_minus_one(&j)?;
    for side in [1.0, -1.0] {
        for eps in [1e-6, 1e-5, 1e-4, 1e-3] {
            let value = b.value + side * eps * b.value.abs().max(1.0);
            let Ok(sv) = ctx.at(value) else {
                continue;
            };
            for amp in [1.0, 0.3, 3.0, 0.1].map(|k| k * f64::sqrt(eps)) {
                let guess: Vec<f64> = b.x.iter().zip(&v).map(|(x, v)| x + amp * v).collect();
                if let Ok(o) = find(&sv, ctx.cfg.tau0, 2 * n, &guess, 1e-12, 40, ctx.watch) {
                    if o.period == 2 * n {
                        let mut y = DVector::<f64>::zeros(d + 1);
                        y.rows_mut(0, d).copy_from_slice(&o.x);
                        y[d] = value;
                        let mut dir = DVector::<f64>::zeros(d + 1);
                        dir[d] = side;
                        return Some((y, dir));
                    }
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::propagate::HybridPropagator;
    use crate::engine::system::Contact;
    use crate::models::jumper_floor::JumperFloor;
    use crate::models::jumper_floor::model::Params;

    #[test]
    fn mode_structure_is_cyclic_and_rotation_free() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let o = find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-12, 50, &Unwatched).unwrap();
        let m = mode_structure(&sys, 0.0, &o.x, 1).unwrap();
        let (f, c) = (BitSet::from_bits(0), BitSet::from_bits(1));
        assert_eq!(m, vec![f.clone(), c.clone()]);
        // Over two periods the structure repeats.
        assert_eq!(
            mode_structure(&sys, 0.0, &o.x, 2).unwrap(),
            vec![f.clone(), c.clone(), f.clone(), c.clone()]
        );
        // Another section time gives the same structure.
        let t = 1.3;
        let img = map_n(&sys, 0.0, &o.x, 1, false, &Unwatched).unwrap();
        let mut prop = HybridPropagator::new(sys, 0.0, &img.x).unwrap();
        prop.advance(t, &mut (), None).unwrap();
        let o2 = find(&sys, t, 1, prop.x(), 1e-12, 50, &Unwatched).unwrap();
        assert_eq!(mode_structure(&sys, t, &o2.x, 1).unwrap(), vec![f, c]);
    }

    #[test]
    fn cyclic_structures_ignore_where_the_section_cuts() {
        let (f, c) = (BitSet::from_bits(0), BitSet::from_bits(1));
        let s = |v: &[&[&BitSet]]| -> Vec<Vec<BitSet>> {
            v.iter()
                .map(|p| p.iter().map(|b| (*b).clone()).collect())
                .collect()
        };
        // CFC | C and FC | CF are one orbit cut at different places: [F, C].
        assert_eq!(
            cyclic(&s(&[&[&c, &f, &c], &[&c]])),
            vec![f.clone(), c.clone()]
        );
        assert_eq!(
            cyclic(&s(&[&[&f, &c], &[&c, &f]])),
            vec![f.clone(), c.clone()]
        );
        // A second flight is a different structure.
        assert_eq!(
            cyclic(&s(&[&[&c, &f, &c, &f], &[&c]])),
            vec![f.clone(), c.clone(), f.clone(), c.clone()]
        );
        // Bobbing: one mode.
        assert_eq!(cyclic(&s(&[&[&c], &[&c]])), vec![c]);
    }

    #[test]
    fn the_domain_boundary_ends_a_branch() {
        // gamma >= 0: continuing the period-1 orbit down in gamma ends at gamma = 0, found by
        // bisection on what the model accepts, or given as the domain.
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 0.3).unwrap()).unwrap();
        let guess = find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-12, 50, &Unwatched)
            .unwrap()
            .x;
        for domain in [None, Some((0.0, 1e6))] {
            let mut cfg = Config::new("gamma", -1.0, 0.1);
            cfg.reverse = true;
            cfg.max_step = 0.02;
            cfg.domain = domain;
            let c = continue_orbit(&sys, &cfg, &guess, &Unwatched).unwrap();
            let b = &c.branches[0];
            assert!(
                matches!(b.end, BranchEnd::DomainBoundary { value } if value.abs() < 1e-12),
                "{:?}",
                b.end
            );
            assert!(b.points.last().unwrap().value.abs() < 1e-12);
            if domain.is_some() {
                assert_eq!(b.end, BranchEnd::DomainBoundary { value: 0.0 });
            }
        }
    }

    /// Branch and bifurcation records in the shape of a continuation, for the cascade.
    #[derive(Clone)]
    struct B(BifurcationKind, f64);
    impl Located for B {
        fn kind(&self) -> BifurcationKind {
            self.0
        }
        fn value(&self) -> f64 {
            self.1
        }
    }
    struct R(u32, Option<usize>, Vec<usize>);
    impl Traced for R {
        fn period(&self) -> u32 {
            self.0
        }
        fn parent(&self) -> Option<usize> {
            self.1
        }
        fn bifurcations(&self) -> &[usize] {
            &self.2
        }
        fn end(&self) -> BranchEnd {
            BranchEnd::LeftRange
        }
    }

    #[test]
    fn the_cascade_follows_the_switched_branches() {
        use BifurcationKind::{Fold, PeriodDoubling as Pd};
        // P1 doubles at 1 (switched onto branch 1) and again at 5 (another family); P2 doubles
        // at 2 (branch 2); P4 at 2.25 (not switched).
        let bifs = [
            B(Fold, 0.5),
            B(Pd, 1.0),
            B(Pd, 5.0),
            B(Pd, 2.0),
            B(Pd, 2.25),
        ];
        let branches = [
            R(1, None, vec![0, 1, 2]),
            R(2, Some(1), vec![3]),
            R(4, Some(3), vec![4]),
        ];
        let c = Cascade::of(&branches, &bifs);
        let levels: Vec<f64> = c.doublings.iter().map(|b| b.1).collect();
        assert_eq!(levels, vec![1.0, 2.0, 2.25]);
        assert_eq!(c.end, CascadeEnd::NotSwitched);
        assert_eq!(c.others.iter().map(|b| b.1).collect::<Vec<_>>(), vec![5.0]);
        // (2 - 1) / (2.25 - 2) = 4, and the geometric tail 2.25 + 0.25 / 3.
        assert_eq!(c.ratios(), vec![4.0]);
        assert_eq!(c.accumulation(), Some(2.25 + 0.25 / 3.0));
        // A fold on a switched branch before it doubles ends the cascade there.
        let bifs = [B(Pd, 1.0), B(Fold, 1.5), B(Pd, 1.7)];
        let branches = [R(1, None, vec![0]), R(2, Some(0), vec![1, 2])];
        let c = Cascade::of(&branches, &bifs);
        assert_eq!(c.doublings.len(), 1);
        assert_eq!(
            c.end,
            CascadeEnd::Fold {
                period: 2,
                value: 1.5
            }
        );
        assert_eq!((c.ratios(), c.accumulation()), (vec![], None));
        let none: [R; 1] = [R(1, None, vec![])];
        assert_eq!(Cascade::<B>::of(&none, &[]).end, CascadeEnd::NoDoubling);
    }
}
