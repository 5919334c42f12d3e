//! The paper's continuation as it reports it: branches of orbits `(z, z')` at `tau = 0` in
//! `gamma`, `Omega` or `eta` ([`SweepParam`]), with the multipliers as `[re, im]` pairs, the
//! contact/flight sequence per period (`CFC`) and the cascade, each taken from the generic
//! continuation of [`crate::analysis::continuation`] on [`JumperFloor`] (which computes with the
//! 2-D stack's tangent and bisections in dimension 2) with the parameter's domain
//! ([`SweepParam::domain`]).

use crate::analysis::continuation::{self as generic, Located, Traced};
use crate::error::{Result, check};
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_floor::model::{Params, SweepParam};
use crate::models::jumper_floor::orbit::{letters, pairs};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

pub use crate::analysis::continuation::{
    BifurcationKind, BranchEnd, CascadeEnd, MAX_CONTINUED_PERIOD, MAX_POINTS, VERIFY_TOL,
};

/// A located bifurcation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bifurcation {
    /// Kind.
    pub kind: BifurcationKind,
    /// Index of the branch (in [`Continuation::branches`]) it lies on.
    pub branch: usize,
    /// Parameter value.
    pub value: f64,
    /// Period of the orbit.
    pub period: u32,
    /// The orbit's point `(z, z')` there.
    pub x: [f64; 2],
    /// Multipliers `[re, im]` there.
    pub multipliers: [[f64; 2]; 2],
    /// The verification ([`VERIFY_TOL`]): the distance of the nearest multiplier to its
    /// critical value (`|mu + 1|` at a doubling, `|mu - 1|` at a fold, `||mu| - 1|` at a
    /// Neimark-Sacker point) from an independent solve at the located parameter; `NaN` for a
    /// grazing, which is verified by construction (the phase structures on its two sides differ).
    pub check: f64,
}

impl Bifurcation {
    /// The paper's record of a generic bifurcation.
    pub fn of_generic(b: &generic::Bifurcation) -> Bifurcation {
        Bifurcation {
            kind: b.kind,
            branch: b.branch,
            value: b.value,
            period: b.period,
            x: [b.x[0], b.x[1]],
            multipliers: pairs(&b.multipliers),
            check: b.check,
        }
    }

    /// The generic record of this one.
    fn to_generic(&self) -> generic::Bifurcation {
        generic::Bifurcation {
            kind: self.kind,
            branch: self.branch,
            value: self.value,
            period: self.period,
            x: self.x.to_vec(),
            multipliers: self
                .multipliers
                .iter()
                .map(|m| Complex64::new(m[0], m[1]))
                .collect(),
            check: self.check,
        }
    }
}

impl Located for Bifurcation {
    fn kind(&self) -> BifurcationKind {
        self.kind
    }
    fn value(&self) -> f64 {
        self.value
    }
}

/// One point of a branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchPoint {
    /// Parameter value.
    pub value: f64,
    /// Orbit point `(z, z')` at `tau = 0`.
    pub x: [f64; 2],
    /// Multipliers `[re, im]`.
    pub multipliers: [[f64; 2]; 2],
    /// Both multipliers inside the unit circle.
    pub stable: bool,
    /// Contact/flight sequence per forcing period.
    pub sequence: Vec<String>,
}

/// A continued branch of period-`period` orbits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// Period in forcing cycles.
    pub period: u32,
    /// The bifurcation (index in [`Continuation::bifurcations`]) this branch was switched onto
    /// from, if any.
    pub parent: Option<usize>,
    /// Points in the order of continuation.
    pub points: Vec<BranchPoint>,
    /// Why the branch ends.
    pub end: BranchEnd,
    /// The bifurcations met along it, in the order of its arc, as indices into
    /// [`Continuation::bifurcations`] (one found first on another branch, as where two switchings
    /// lead onto one loop, is listed there once and referred to from both).
    #[serde(default)]
    pub bifurcations: Vec<usize>,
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

/// What to continue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuationConfig {
    /// The parameter.
    pub param: SweepParam,
    /// Range of the parameter (the branch stops when it leaves it; `start` in every record, as
    /// in docs/conventions.md, `from` read too).
    #[serde(rename = "start", alias = "from")]
    pub from: f64,
    /// Upper end (`stop` in every record, `to` read too).
    #[serde(rename = "stop", alias = "to")]
    pub to: f64,
    /// The other parameters.
    pub base: Params,
    /// Period of the starting orbit.
    pub period: u32,
    /// Largest arclength step.
    pub max_step: f64,
    /// Most points per branch.
    pub max_points: usize,
    /// How many period doublings deep to switch branches (0: none).
    pub switch_depth: u32,
    /// Start at `to` and continue towards decreasing values (else at `from`, increasing).
    pub reverse: bool,
    /// Follow a branch switched onto at a doubling only to its own first doubling (enough for
    /// the cascade; deep branches, period 32 and 64, are slow to follow once strongly unstable).
    #[serde(default)]
    pub children_to_first_doubling: bool,
}

impl ContinuationConfig {
    /// Checks the range (finite ends, `to > from`, both in the parameter's domain), the step
    /// (finite, > 0), the sizes and the depth of branch switching, naming the field at fault.
    pub fn validate(&self) -> Result<()> {
        crate::error::check_range(self.from, self.to)?;
        self.param.apply(self.base, self.from)?;
        self.param.apply(self.base, self.to)?;
        self.generic().validate()
    }

    /// The generic configuration: the parameter by name, the section `tau = 0`, the domain
    /// [`SweepParam::domain`].
    pub fn generic(&self) -> generic::Config {
        generic::Config {
            param: self.param.name().to_string(),
            from: self.from,
            to: self.to,
            tau0: 0.0,
            period: self.period,
            max_step: self.max_step,
            max_points: self.max_points,
            switch_depth: self.switch_depth,
            reverse: self.reverse,
            children_to_first_doubling: self.children_to_first_doubling,
            domain: Some(self.param.domain()),
        }
    }

    /// The model at the start of the range (`from`, or `to` with `reverse`).
    fn model(&self) -> Result<JumperFloor> {
        let v0 = if self.reverse { self.to } else { self.from };
        JumperFloor::new(self.param.apply(self.base, v0)?)
    }
}

/// Everything a continuation found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Continuation {
    /// The configuration.
    pub config: ContinuationConfig,
    /// Branches, the first from the start, then those switched onto.
    pub branches: Vec<Branch>,
    /// Located and verified bifurcations, in the order found along each branch, each once.
    pub bifurcations: Vec<Bifurcation>,
    /// Candidates that a test function flagged but the verification rejected.
    pub unconfirmed: Vec<Bifurcation>,
}

/// A period-doubling cascade read off a [`Continuation`] ([`Continuation::cascade`]).
pub type Cascade = generic::Cascade<Bifurcation>;

impl Continuation {
    /// The paper's record of a generic continuation made with `config`.
    pub fn of_generic(config: ContinuationConfig, c: &generic::Continuation) -> Continuation {
        let bifs = |v: &[generic::Bifurcation]| v.iter().map(Bifurcation::of_generic).collect();
        Continuation {
            config,
            branches: c
                .branches
                .iter()
                .map(|b| Branch {
                    period: b.period,
                    parent: b.parent,
                    points: b
                        .points
                        .iter()
                        .map(|p| BranchPoint {
                            value: p.value,
                            x: [p.x[0], p.x[1]],
                            multipliers: pairs(&p.multipliers),
                            stable: p.stable,
                            sequence: letters(&p.sequence),
                        })
                        .collect(),
                    end: b.end,
                    bifurcations: b.bifurcations.clone(),
                })
                .collect(),
            bifurcations: bifs(&c.bifurcations),
            unconfirmed: bifs(&c.unconfirmed),
        }
    }

    /// The period-doubling cascade from the first branch ([`generic::Cascade::of`]): its levels,
    /// why it ends, the other doublings, the ratios of the intervals and their accumulation.
    pub fn cascade(&self) -> Cascade {
        Cascade::of(&self.branches, &self.bifurcations)
    }

    /// The branches as a table, one row per point: `branch` (its index), `period`, the
    /// parameter's value in a column named by it (`gamma`, `omega` or `eta`), the fixed point
    /// `z`, `zdot`, `stable`, the Floquet multipliers `multiplier<i>_re`, `multiplier<i>_im`,
    /// `multiplier<i>_abs` (`|multiplier_i|`, `i = 1, 2`) and the contact/flight `sequence`
    /// (space-separated). Metadata: the configuration.
    pub fn table(&self) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table, run_metadata};
        let points = || {
            self.branches
                .iter()
                .enumerate()
                .flat_map(|(i, b)| b.points.iter().map(move |p| (i, b, p)))
        };
        let f =
            |g: &dyn Fn(&BranchPoint) -> f64| points().map(|(_, _, p)| g(p)).collect::<Vec<f64>>();
        let mut sequence = Labels::default();
        for (_, _, p) in points() {
            sequence.push(&p.sequence.join(" "));
        }
        Table::new(run_metadata("continuation", &self.config))
            .with(
                "branch",
                points().map(|(i, _, _)| i as u64).collect::<Vec<u64>>(),
            )?
            .with(
                "period",
                points()
                    .map(|(_, b, _)| u64::from(b.period))
                    .collect::<Vec<u64>>(),
            )?
            .with(self.config.param.name(), f(&|p| p.value))?
            .with("z", f(&|p| p.x[0]))?
            .with("zdot", f(&|p| p.x[1]))?
            .with(
                "stable",
                points().map(|(_, _, p)| p.stable).collect::<Vec<bool>>(),
            )?
            .with("multiplier1_re", f(&|p| p.multipliers[0][0]))?
            .with("multiplier1_im", f(&|p| p.multipliers[0][1]))?
            .with(
                "multiplier1_abs",
                f(&|p| p.multipliers[0][0].hypot(p.multipliers[0][1])),
            )?
            .with("multiplier2_re", f(&|p| p.multipliers[1][0]))?
            .with("multiplier2_im", f(&|p| p.multipliers[1][1]))?
            .with(
                "multiplier2_abs",
                f(&|p| p.multipliers[1][0].hypot(p.multipliers[1][1])),
            )?
            .with("sequence", sequence)
    }
}

/// Continues the period-`cfg.period` orbit found by Newton from `guess` at `cfg.from` (or at
/// `cfg.to` with `reverse`) over `[from, to]`, switching onto period-doubled branches
/// `switch_depth` levels deep ([`generic::continue_orbit`]); `watch` is checked at every
/// continuation and Newton step.
pub fn continue_orbit(
    cfg: &ContinuationConfig,
    guess: [f64; 2],
    watch: &dyn crate::engine::watch::Watch,
) -> Result<Continuation> {
    let (_, c) = continue_generic(cfg, guess, watch)?;
    Ok(Continuation::of_generic(*cfg, &c))
}

/// The continuation of [`continue_orbit`] as the generic record
/// ([`generic::Continuation`], whose [`generic::Continuation::report`] every model shares),
/// with the model it was computed on (the paper's model at the start of the range).
pub fn continue_generic(
    cfg: &ContinuationConfig,
    guess: [f64; 2],
    watch: &dyn crate::engine::watch::Watch,
) -> Result<(JumperFloor, generic::Continuation)> {
    cfg.validate()?;
    check("guess z", guess[0], |_| true, "")?;
    check("guess zdot", guess[1], |_| true, "")?;
    let sys = cfg.model()?;
    let c = generic::continue_orbit(&sys, &cfg.generic(), &guess, watch)?;
    Ok((sys, c))
}

/// Verifies a candidate bifurcation of a continuation with configuration `cfg` (see
/// [`VERIFY_TOL`], [`generic::verify_bifurcation`]): sets its `check`, and its orbit point and
/// multipliers from the independent solve, and says whether it passed. Every bifurcation that
/// [`continue_orbit`] lists has passed.
pub fn verify_bifurcation(cfg: &ContinuationConfig, b: &mut Bifurcation) -> bool {
    let Ok(sys) = cfg.model() else {
        return false;
    };
    let mut g = b.to_generic();
    let passed = generic::verify_bifurcation(&sys, &cfg.generic(), &mut g);
    b.check = g.check;
    if g.x.len() == 2 && g.multipliers.len() == 2 {
        b.x = [g.x[0], g.x[1]];
        b.multipliers = pairs(&g.multipliers);
    }
    passed
}
