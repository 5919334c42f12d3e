//! Pseudo-arclength continuation of periodic orbits, with detection and location of folds,
//! period doublings, Neimark-Sacker points and grazings, and branch switching at period
//! doublings.
//!
//! A branch is the curve `F(x, lambda) = P^n(x; lambda) - x = 0` in `(z, z', lambda)`. Its
//! Jacobian `[DP^n - I | dP^n/dlambda]` takes the exact `DP^n` of the flow and the parameter
//! derivative by central differences. The tangent is the cross product of the two rows (the null
//! vector of a 2x3 matrix); the predictor steps along it, and Newton corrects on the hyperplane
//! orthogonal to it. The step adapts to the corrector's convergence.
//!
//! Test functions between consecutive points:
//! - fold: the `lambda` component of the tangent changes sign (a multiplier passes +1);
//! - period doubling: `det(DP + I) = (mu1 + 1)(mu2 + 1)` changes sign;
//! - Neimark-Sacker: a complex pair with `|mu|^2 = det DP` passing 1. Since
//!   `det DP = exp(-2 gamma t_contact) < 1` for `gamma > 0`, it cannot occur with damping; the test
//!   is kept for `gamma = 0`, where `det DP = 1` on every orbit (the map preserves area);
//! - grazing: the orbit's cyclic contact/flight phase structure ([`phase_structure`]) changes (a
//!   phase is born or dies where `h` touches zero tangentially; an event merely crossing the
//!   section `tau = 0` does not count). The Poincare map stays continuous there, so the corrector carries
//!   on across it.
//!
//! The parameter derivative is one-sided within its step of the domain's boundary (say
//! `gamma = 0`), and a step that would leave the domain is clipped onto the boundary, where the
//! branch ends ([`BranchEnd::DomainBoundary`]).
//!
//! Each detected point is located by bisection (on `lambda` at fixed `x`-Newton for period
//! doublings and grazings, on the arclength for folds) to 1e-10 in the parameter.

use crate::error::{Error, Result, check};
use crate::flow::{Mat2, matrix2};
use crate::model::Params;
use crate::model::SweepParam;
use crate::orbit::{eigenvalues, find, sequence};
use crate::poincare::map_n;
use nalgebra::{Matrix2, Matrix3, Vector3};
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
    /// The orbit's `h` touches zero tangentially; a contact or flight phase is born or dies.
    Grazing,
}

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

/// Largest distance of the critical multiplier from `-1` (doubling), `+1` (fold) or the unit
/// circle (Neimark-Sacker) at a located bifurcation, from an independent Newton solve at its
/// parameter (at a fold, where Newton at fixed parameter is singular, the located orbit's own
/// residual and `DP`). Doublings located to 1e-10 in the parameter meet it by orders of
/// magnitude, even at period 64 where the multiplier moves fastest; a sign change of the test
/// function across a grazing, where `DP` jumps, gives a multiplier far from `-1` (0.6 away in the
/// case that exposed it) and is reported in [`Continuation::unconfirmed`] instead.
pub const VERIFY_TOL: f64 = 1e-3;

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
    /// ([`ContinuationConfig::children_to_first_doubling`]).
    FirstDoubling,
}

impl BranchEnd {
    /// A short description, e.g. `reached the domain boundary gamma = 0`.
    pub fn describe(&self, param: SweepParam) -> String {
        match self {
            BranchEnd::LeftRange => "left the range".into(),
            BranchEnd::DomainBoundary { value } => {
                format!("reached the domain boundary {} = {value}", param.name())
            }
            BranchEnd::MaxPoints => "reached the most points per branch".into(),
            BranchEnd::StepTooSmall => "the corrector failed down to the smallest step".into(),
            BranchEnd::Closed => "closed on itself (a loop)".into(),
            BranchEnd::FirstDoubling => "stopped at its first doubling".into(),
        }
    }
}

/// What to continue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuationConfig {
    /// The parameter.
    pub param: SweepParam,
    /// Range of the parameter (the branch stops when it leaves it).
    pub from: f64,
    /// Upper end.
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

/// Most points per branch.
pub const MAX_POINTS: usize = 10_000_000;
/// Largest period (start period times `2^switch_depth`) a continuation may switch onto.
pub const MAX_CONTINUED_PERIOD: u64 = 1 << 16;

impl ContinuationConfig {
    /// Checks the range (finite ends, `to > from`, both in the parameter's domain), the step
    /// (finite, > 0), the sizes and the depth of branch switching, naming the field at fault.
    pub fn validate(&self) -> Result<()> {
        crate::error::check_range(self.from, self.to)?;
        self.param.apply(self.base, self.from)?;
        self.param.apply(self.base, self.to)?;
        check("max-step", self.max_step, |h| h > 0.0, "must be > 0")?;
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

impl Continuation {
    /// The branches as a table, one row per point: `branch` (its index), `period`, `value` of
    /// the parameter, the fixed point `z`, `zdot`, `stable`, the multipliers `mu1_re`, `mu1_im`,
    /// `mu2_re`, `mu2_im` and the contact/flight `sequence` (space-separated). Metadata: the
    /// configuration.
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
            .with("value", f(&|p| p.value))?
            .with("z", f(&|p| p.x[0]))?
            .with("zdot", f(&|p| p.x[1]))?
            .with(
                "stable",
                points().map(|(_, _, p)| p.stable).collect::<Vec<bool>>(),
            )?
            .with("mu1_re", f(&|p| p.multipliers[0][0]))?
            .with("mu1_im", f(&|p| p.multipliers[0][1]))?
            .with("mu2_re", f(&|p| p.multipliers[1][0]))?
            .with("mu2_im", f(&|p| p.multipliers[1][1]))?
            .with("sequence", sequence)
    }
}

struct Ctx {
    cfg: ContinuationConfig,
}

impl Ctx {
    fn params(&self, v: f64) -> Result<Params> {
        self.cfg.param.apply(self.cfg.base, v)
    }

    /// `F` and its 2x3 Jacobian at `(x, v)` for period `n`.
    fn eval(&self, n: u32, x: [f64; 2], v: f64) -> Result<([f64; 2], [[f64; 3]; 2], Mat2)> {
        let img = map_n(self.params(v)?, 0.0, x, n);
        let f = [img.point[0] - x[0], img.point[1] - x[1]];
        // Central differences inside the domain, one-sided within h of its boundary (never
        // evaluating the map at a parameter the model does not admit).
        let h = 1e-6 * v.abs().max(1.0);
        let (lo, hi) = self.cfg.param.domain();
        let (a, b, width) = match (v - h >= lo, v + h <= hi) {
            (true, true) => (v - h, v + h, 2.0 * h),
            (false, _) => (v, v + h, h),
            (true, false) => (v - h, v, h),
        };
        let at = |w: f64| -> Result<[f64; 2]> {
            if w == v {
                Ok(img.point)
            } else {
                Ok(map_n(self.params(w)?, 0.0, x, n).point)
            }
        };
        let (plus, minus) = (at(b)?, at(a)?);
        let dl = [(plus[0] - minus[0]) / width, (plus[1] - minus[1]) / width];
        let j = img.jacobian;
        Ok((
            f,
            [
                [j[0][0] - 1.0, j[0][1], dl[0]],
                [j[1][0], j[1][1] - 1.0, dl[1]],
            ],
            j,
        ))
    }

    /// The unit tangent at a point, oriented along `prev` (or towards increasing parameter):
    /// the null vector of the 2x3 Jacobian, the cross product of its rows.
    fn tangent(jac: &[[f64; 3]; 2], prev: Option<[f64; 3]>) -> [f64; 3] {
        let t = Vector3::from(jac[0])
            .cross(&Vector3::from(jac[1]))
            .normalize();
        let dot = match prev {
            Some(p) => Vector3::from(p).dot(&t),
            None => t[2],
        };
        if dot < 0.0 { (-t).into() } else { t.into() }
    }

    /// Newton on `F = 0`, `t . (y - y_pred) = 0`.
    fn correct(&self, n: u32, pred: [f64; 3], t: [f64; 3]) -> Option<[f64; 3]> {
        let mut y = pred;
        let mut last_step = f64::INFINITY;
        for _ in 0..12 {
            let (f, j, _) = self.eval(n, [y[0], y[1]], y[2]).ok()?;
            let g = t[0] * (y[0] - pred[0]) + t[1] * (y[1] - pred[1]) + t[2] * (y[2] - pred[2]);
            // The bordered system [DF; t] d = (F, g), by LU with partial pivoting.
            let m = Matrix3::from_rows(&[j[0].into(), j[1].into(), t.into()]);
            let d = m
                .lu()
                .solve(&Vector3::new(f[0], f[1], g))
                .filter(|d| d.iter().all(|c| c.is_finite()))?;
            for k in 0..3 {
                y[k] -= d[k];
            }
            let step = d.norm();
            if step < 1e-12 * (1.0 + y[2].abs()) && f[0].hypot(f[1]) < 1e-9 {
                return Some(y);
            }
            last_step = step;
        }
        let (f, _, _) = self.eval(n, [y[0], y[1]], y[2]).ok()?;
        // For long orbits (period 32, 64) the residual stalls at the rounding floor of the map,
        // a few 1e-12 and more where the orbit is unstable, and the steps are noise: converged
        // where the last one was below 1e-11.
        let scale = 1.0 + y[0].hypot(y[1]) + y[2].abs();
        let residual = f[0].hypot(f[1]);
        (residual < 1e-11 || crate::orbit::at_rounding_floor(residual, last_step, scale))
            .then_some(y)
    }

    fn point(&self, n: u32, y: [f64; 3], jac: &Mat2) -> Result<BranchPoint> {
        let multipliers = eigenvalues(jac);
        Ok(BranchPoint {
            value: y[2],
            x: [y[0], y[1]],
            multipliers,
            stable: multipliers.iter().all(|m| m[0].hypot(m[1]) < 1.0),
            sequence: sequence(self.params(y[2])?, [y[0], y[1]], n),
        })
    }
}

/// `det(DP + I)`: changes sign where a real multiplier passes -1.
fn pd_test(j: &Mat2) -> f64 {
    (matrix2(j) + Matrix2::identity()).determinant()
}

/// `det DP - 1` where the multipliers are a complex pair, else `NaN`.
fn ns_test(j: &Mat2) -> f64 {
    let e = eigenvalues(j);
    if e[0][1] != 0.0 {
        matrix2(j).determinant() - 1.0
    } else {
        f64::NAN
    }
}

/// The contact/flight structure of an orbit from its per-period sequences: its phases in order
/// over the whole orbit, joined across period ends and closed cyclically (the last phase runs
/// on into the first), starting with contact where there is any. An event moving across the
/// section `tau = 0` leaves it unchanged (`CFC | C` and `FC | CF` are both `[C, F]`); a phase
/// born or dying at a grazing changes it.
pub fn phase_structure(seq: &[String]) -> Vec<crate::model::Phase> {
    use crate::model::Phase;
    let mut v: Vec<Phase> = Vec::new();
    for c in seq.iter().flat_map(|s| s.chars()) {
        let p = if c == 'F' {
            Phase::Flight
        } else {
            Phase::Contact
        };
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    if v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    if let Some(k) = v.iter().position(|p| *p == Phase::Contact) {
        v.rotate_left(k);
    }
    v
}

/// Continues the period-`cfg.period` orbit found by Newton from `guess` at `cfg.from` (or at
/// `cfg.to` with `reverse`) over `[from, to]`, switching onto period-doubled branches
/// `switch_depth` levels deep.
pub fn continue_orbit(cfg: &ContinuationConfig, guess: [f64; 2]) -> Result<Continuation> {
    cfg.validate()?;
    let ctx = Ctx { cfg: *cfg };
    let (v0, dir) = if cfg.reverse {
        (cfg.to, [0.0, 0.0, -1.0])
    } else {
        (cfg.from, [0.0, 0.0, 1.0])
    };
    let start = find(ctx.params(v0)?, cfg.period, guess, 1e-12, 50)?;
    let mut out = Continuation {
        config: *cfg,
        branches: Vec::new(),
        bifurcations: Vec::new(),
        unconfirmed: Vec::new(),
    };
    let mut queue = vec![(
        cfg.period,
        [start.x[0], start.x[1], v0],
        Some(dir),
        0u32,
        None,
    )];
    while let Some((n, y0, t0, depth, parent)) = queue.pop() {
        let stop_at_doubling = parent.is_some() && cfg.children_to_first_doubling;
        let (mut branch, bifs, rejected) = trace(&ctx, n, y0, t0, stop_at_doubling)?;
        branch.parent = parent;
        let index = out.branches.len();
        for mut b in bifs {
            // A branch that meets another (a loop, or two switchings onto one family) finds
            // the same point again: it is reported once, and switched at once.
            if let Some(k) = out
                .bifurcations
                .iter()
                .position(|o| same_bifurcation(o, &b))
            {
                branch.bifurcations.push(k);
                continue;
            }
            branch.bifurcations.push(out.bifurcations.len());
            b.branch = index;
            if b.kind == BifurcationKind::PeriodDoubling && depth < cfg.switch_depth {
                if let Some((y, t)) = switch_branch(&ctx, &b) {
                    queue.push((2 * n, y, Some(t), depth + 1, Some(out.bifurcations.len())));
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
fn same_bifurcation(a: &Bifurcation, b: &Bifurcation) -> bool {
    a.kind == b.kind
        && a.period == b.period
        && (a.value - b.value).abs() <= 1e-8 * a.value.abs().max(1.0)
}

/// Verifies a candidate bifurcation of a continuation with configuration `cfg` (see
/// [`VERIFY_TOL`]): sets its `check`, and its orbit point and multipliers from the independent
/// solve, and says whether it passed. Every bifurcation that [`continue_orbit`] lists has passed.
pub fn verify_bifurcation(cfg: &ContinuationConfig, b: &mut Bifurcation) -> bool {
    verify(&Ctx { cfg: *cfg }, b)
}

fn verify(ctx: &Ctx, b: &mut Bifurcation) -> bool {
    let Ok(p) = ctx.params(b.value) else {
        return false;
    };
    let n = b.period;
    let solved = match b.kind {
        BifurcationKind::Grazing => {
            b.check = f64::NAN;
            return true;
        }
        BifurcationKind::Fold => {
            let img = map_n(p, 0.0, b.x, n);
            let residual = (img.point[0] - b.x[0]).hypot(img.point[1] - b.x[1]);
            (residual <= 1e-9 * (1.0 + b.x[0].hypot(b.x[1]))).then_some((b.x, img.jacobian))
        }
        _ => find(p, n, b.x, 1e-12, 50).ok().map(|o| (o.x, o.jacobian)),
    };
    let Some((x, jac)) = solved else {
        b.check = f64::INFINITY;
        return false;
    };
    let mu = eigenvalues(&jac);
    let real = |m: &[f64; 2], target: f64| {
        if m[1] == 0.0 {
            (m[0] - target).abs()
        } else {
            f64::INFINITY
        }
    };
    b.check = match b.kind {
        BifurcationKind::PeriodDoubling => real(&mu[0], -1.0).min(real(&mu[1], -1.0)),
        BifurcationKind::Fold => real(&mu[0], 1.0).min(real(&mu[1], 1.0)),
        // Neimark-Sacker: a complex pair on the unit circle.
        _ if mu[0][1] != 0.0 => (mu[0][0].hypot(mu[0][1]) - 1.0).abs(),
        _ => f64::INFINITY,
    };
    b.x = x;
    b.multipliers = mu;
    b.check <= VERIFY_TOL
}

/// A period-doubling cascade read off a [`Continuation`] ([`Continuation::cascade`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cascade {
    /// The doublings, level by level: on the first branch its first doubling, then on each
    /// branch born at a doubling the first doubling reached along its arc from the switching
    /// point.
    pub doublings: Vec<Bifurcation>,
    /// Why the cascade stops where it does.
    pub end: CascadeEnd,
    /// The other doublings found: of other families (reached through folds, or born at a
    /// doubling that is not a level of the cascade), each with the branch it lies on.
    pub others: Vec<Bifurcation>,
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
    /// A short description, e.g. `the period-4 branch folds back at eta = 1.6132 before it doubles`.
    pub fn describe(&self, param: SweepParam) -> String {
        let name = param.name();
        match self {
            CascadeEnd::NoDoubling => "the first branch does not double in the range".into(),
            CascadeEnd::NotSwitched => {
                "the last doubling was not switched at (switch depth reached, or no doubled orbit found)".into()
            }
            CascadeEnd::Fold { period, value } => format!(
                "incomplete: the period-{period} branch born at the last doubling folds back at {name} = {value:.10} before it doubles"
            ),
            CascadeEnd::BranchEnds { period, end } => format!(
                "incomplete: the period-{period} branch born at the last doubling {} without doubling",
                end.describe(param)
            ),
        }
    }
}

impl Cascade {
    /// The ratios `(eta_k - eta_{k-1}) / (eta_{k+1} - eta_k)` of successive doubling intervals,
    /// which tend to Feigenbaum's 4.669... in a smooth cascade.
    pub fn ratios(&self) -> Vec<f64> {
        self.doublings
            .windows(3)
            .map(|w| (w[1].value - w[0].value) / (w[2].value - w[1].value))
            .collect()
    }

    /// The accumulation point extrapolated geometrically from the last two intervals,
    /// `eta_N + (eta_N - eta_{N-1}) / (delta - 1)` with `delta` the last ratio; `None` with fewer
    /// than three doublings or a last ratio not above 1.
    pub fn accumulation(&self) -> Option<f64> {
        let r = *self.ratios().last()?;
        let n = self.doublings.len();
        let (a, b) = (self.doublings[n - 2].value, self.doublings[n - 1].value);
        (r > 1.0).then(|| b + (b - a) / (r - 1.0))
    }
}

impl Continuation {
    /// The period-doubling cascade from the first branch (see [`Cascade`]). Folds of the first
    /// branch (its S-shape near grazing) belong to its family; on a branch born at a doubling,
    /// a fold reached before its first doubling ends the cascade.
    pub fn cascade(&self) -> Cascade {
        let mut doublings = Vec::new();
        let mut chain = Vec::new();
        let mut branch = 0;
        let end = loop {
            let on: Vec<(usize, &Bifurcation)> = self.branches[branch]
                .bifurcations
                .iter()
                .map(|&k| (k, &self.bifurcations[k]))
                .collect();
            let first = on.iter().find(|(_, b)| {
                b.kind == BifurcationKind::PeriodDoubling
                    || (branch != 0 && b.kind == BifurcationKind::Fold)
            });
            let period = self.branches.get(branch).map_or(0, |b| b.period);
            match first {
                None if branch == 0 => break CascadeEnd::NoDoubling,
                None => {
                    break CascadeEnd::BranchEnds {
                        period,
                        end: self.branches[branch].end,
                    };
                }
                Some((_, b)) if b.kind == BifurcationKind::Fold => {
                    break CascadeEnd::Fold {
                        period,
                        value: b.value,
                    };
                }
                Some(&(id, pd)) => {
                    doublings.push(pd.clone());
                    chain.push(id);
                    match self.branches.iter().position(|b| b.parent == Some(id)) {
                        Some(child) => branch = child,
                        None => break CascadeEnd::NotSwitched,
                    }
                }
            }
        };
        let others = self
            .bifurcations
            .iter()
            .enumerate()
            .filter(|(id, b)| b.kind == BifurcationKind::PeriodDoubling && !chain.contains(id))
            .map(|(_, b)| b.clone())
            .collect();
        Cascade {
            doublings,
            end,
            others,
        }
    }
}

/// Follows one branch from `y0` until it leaves the range or `max_points` are taken.
fn trace(
    ctx: &Ctx,
    n: u32,
    y0: [f64; 3],
    t0: Option<[f64; 3]>,
    stop_at_doubling: bool,
) -> Result<(Branch, Vec<Bifurcation>, Vec<Bifurcation>)> {
    let cfg = ctx.cfg;
    let (_, jac3, jac) = ctx.eval(n, [y0[0], y0[1]], y0[2])?;
    let mut t = Ctx::tangent(&jac3, t0);
    let mut y = y0;
    let mut points = vec![ctx.point(n, y, &jac)?];
    let mut bifs = Vec::new();
    let mut ds = 0.1 * cfg.max_step;
    let mut j_prev = jac;
    let (lo, hi) = cfg.param.domain();
    let mut end = BranchEnd::MaxPoints;
    // Arclength of each point, to tell a return to a passed point from the next step.
    let mut arc = vec![0.0f64];
    let mut rejected = Vec::new();
    while points.len() < cfg.max_points {
        // A step that would leave the parameter's domain is clipped to end on its boundary,
        // where the orbit is found by Newton at the boundary value.
        let wanted = y[2] + ds * t[2];
        let bound = if wanted < lo {
            Some(lo)
        } else if wanted > hi {
            Some(hi)
        } else {
            None
        };
        let step = match bound {
            Some(b) if y[2] == b || t[2] == 0.0 => {
                end = BranchEnd::DomainBoundary { value: b };
                break;
            }
            Some(b) => (b - y[2]) / t[2],
            None => ds,
        };
        let mut pred = [y[0] + step * t[0], y[1] + step * t[1], y[2] + step * t[2]];
        if let Some(b) = bound {
            pred[2] = b;
        }
        // Accept a corrected point only near the prediction (else the corrector may have jumped
        // to another branch).
        let near = |yn: &[f64; 3]| distance(yn, &pred) <= step.abs();
        let corrected = match bound {
            Some(b) => ctx
                .params(b)
                .ok()
                .and_then(|p| find(p, n, [pred[0], pred[1]], 1e-12, 30).ok())
                .map(|o| [o.x[0], o.x[1], b]),
            None => ctx.correct(n, pred, t),
        };
        let Some(yn) = corrected.filter(near) else {
            ds = 0.5 * step;
            if ds.abs() < 1e-9 * cfg.max_step {
                end = BranchEnd::StepTooSmall;
                break;
            }
            continue;
        };
        let (_, jac3n, jn) = ctx.eval(n, [yn[0], yn[1]], yn[2])?;
        let tn = Ctx::tangent(&jac3n, Some(t));
        let pn = ctx.point(n, yn, &jn)?;
        let prev = points.last().expect("a first point").clone();
        let found_before = bifs.len();
        // Fold: the parameter component of the tangent changes sign.
        if t[2] * tn[2] < 0.0 {
            if let Some(b) = locate_fold(ctx, n, y, t, step) {
                bifs.push(b);
            }
        }
        // Period doubling.
        if pd_test(&j_prev) * pd_test(&jn) < 0.0 {
            if let Some(b) = locate_on_lambda(
                ctx,
                n,
                &prev,
                &pn,
                BifurcationKind::PeriodDoubling,
                |j, _| pd_test(j),
            ) {
                bifs.push(b);
            }
        }
        // Neimark-Sacker (only possible without damping).
        let (a, b) = (ns_test(&j_prev), ns_test(&jn));
        if a.is_finite() && b.is_finite() && a * b < 0.0 {
            if let Some(bf) = locate_on_lambda(
                ctx,
                n,
                &prev,
                &pn,
                BifurcationKind::NeimarkSacker,
                |j, _| ns_test(j),
            ) {
                bifs.push(bf);
            }
        }
        // Grazing: the contact/flight sequence changes.
        if phase_structure(&prev.sequence) != phase_structure(&pn.sequence) {
            let sig = phase_structure(&prev.sequence);
            if let Some(b) = locate_on_lambda(
                ctx,
                n,
                &prev,
                &pn,
                BifurcationKind::Grazing,
                move |_, seq| {
                    if phase_structure(seq) == sig {
                        1.0
                    } else {
                        -1.0
                    }
                },
            ) {
                bifs.push(b);
            }
        }
        // Each candidate is verified before it is reported.
        for mut b in bifs.split_off(found_before) {
            if verify(ctx, &mut b) {
                bifs.push(b);
            } else {
                rejected.push(b);
            }
        }
        let leaving = yn[2] < cfg.from || yn[2] > cfg.to;
        let travelled = arc.last().copied().unwrap_or(0.0) + distance(&y, &yn);
        // Back at a point passed more than a few steps of arclength ago: a closed branch.
        let closed = points.iter().zip(&arc).any(|(q, &s)| {
            travelled - s > 4.0 * cfg.max_step
                && distance(&[q.x[0], q.x[1], q.value], &yn) < step.abs().max(1e-9)
        });
        arc.push(travelled);
        points.push(pn);
        y = yn;
        t = tn;
        j_prev = jn;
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
        if let Some(b) = bound {
            end = BranchEnd::DomainBoundary { value: b };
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

/// Euclidean distance in `(z, z', lambda)`.
fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (Vector3::from(*a) - Vector3::from(*b)).norm()
}

/// Bisection on the parameter between two branch points for a sign change of `test`, with the
/// orbit followed by Newton at fixed parameter; to 1e-10 in the parameter.
fn locate_on_lambda(
    ctx: &Ctx,
    n: u32,
    a: &BranchPoint,
    b: &BranchPoint,
    kind: BifurcationKind,
    test: impl Fn(&Mat2, &[String]) -> f64,
) -> Option<Bifurcation> {
    let eval = |v: f64, x: [f64; 2]| -> Option<(f64, [f64; 2], Mat2)> {
        let p = ctx.params(v).ok()?;
        let o = find(p, n, x, 1e-12, 30).ok()?;
        let seq = sequence(p, o.x, n);
        Some((test(&o.jacobian, &seq), o.x, o.jacobian))
    };
    let (mut lo, mut xlo) = (a.value, a.x);
    let (mut hi, mut xhi) = (b.value, b.x);
    let (mut flo, _, _) = eval(lo, xlo)?;
    let mut last = None;
    for _ in 0..80 {
        if (hi - lo).abs() <= 1e-10 * lo.abs().max(1.0) {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let Some((fm, xm, jm)) = eval(
            mid,
            if (mid - lo).abs() < (mid - hi).abs() {
                xlo
            } else {
                xhi
            },
        ) else {
            break;
        };
        last = Some((xm, jm));
        if fm * flo > 0.0 {
            lo = mid;
            xlo = xm;
            flo = fm;
        } else {
            hi = mid;
            xhi = xm;
        }
    }
    let (x, j) = match last {
        Some(found) => found,
        None => {
            let o = find(ctx.params(lo).ok()?, n, xlo, 1e-12, 30).ok()?;
            (o.x, o.jacobian)
        }
    };
    Some(Bifurcation {
        kind,
        branch: 0,
        value: 0.5 * (lo + hi),
        period: n,
        x,
        multipliers: eigenvalues(&j),
        check: f64::NAN,
    })
}

/// Bisection on the arclength step from `y` along `t` for the sign change of the tangent's
/// parameter component (a fold), to 1e-10 in the parameter.
fn locate_fold(ctx: &Ctx, n: u32, y: [f64; 3], t: [f64; 3], ds: f64) -> Option<Bifurcation> {
    let at = |s: f64| -> Option<([f64; 3], f64, Mat2)> {
        let pred = [y[0] + s * t[0], y[1] + s * t[1], y[2] + s * t[2]];
        let yc = ctx.correct(n, pred, t)?;
        let (_, j3, j) = ctx.eval(n, [yc[0], yc[1]], yc[2]).ok()?;
        Some((yc, Ctx::tangent(&j3, Some(t))[2], j))
    };
    let (mut lo, mut hi) = (0.0, ds);
    let mut best = None;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let (yc, tl, j) = at(mid)?;
        best = Some((yc, j));
        if tl * t[2] > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-10 * ds.abs().max(1e-3) {
            break;
        }
    }
    let (yc, j) = best?;
    Some(Bifurcation {
        kind: BifurcationKind::Fold,
        branch: 0,
        value: yc[2],
        period: n,
        x: [yc[0], yc[1]],
        multipliers: eigenvalues(&j),
        check: f64::NAN,
    })
}

/// A start on the period-doubled branch: the period-`2n` orbit a little past the doubling,
/// found by Newton from the doubling point displaced along the eigenvector of the multiplier -1.
fn switch_branch(ctx: &Ctx, b: &Bifurcation) -> Option<([f64; 3], [f64; 3])> {
    let n = b.period;
    let p = ctx.params(b.value).ok()?;
    let j = map_n(p, 0.0, b.x, n).jacobian;
    // Eigenvector of -1: (J + I) v = 0, the normal of the first row of J + I. Kept rather
    // than nalgebra's SVD: its vector starts the switched branches a rounding away, which moved
    // the P2 doubling at Omega = 1.0 in the reproduce report by 2e-10.
    let v = {
        let (a, c) = (j[0][0] + 1.0, j[0][1]);
        let w = if a.abs() + c.abs() > 0.0 {
            [-c, a]
        } else {
            [1.0, 0.0]
        };
        let s = w[0].hypot(w[1]);
        [w[0] / s, w[1] / s]
    };
    // The offset from the doubling starts small: the next doubling of a deep level comes a
    // few 1e-5 later (the intervals shrink by about 4.67 a level), and a start past it would
    // miss it. The doubled orbit's distance from the old one grows like the square root of the
    // offset, and so do the amplitudes tried.
    for side in [1.0, -1.0] {
        for eps in [1e-6, 1e-5, 1e-4, 1e-3] {
            let value = b.value + side * eps * b.value.abs().max(1.0);
            let Ok(params) = ctx.params(value) else {
                continue;
            };
            for amp in [1.0, 0.3, 3.0, 0.1].map(|k| k * eps.sqrt()) {
                let guess = [b.x[0] + amp * v[0], b.x[1] + amp * v[1]];
                if let Ok(o) = find(params, 2 * n, guess, 1e-12, 40) {
                    let half = map_n(params, 0.0, o.x, n).point;
                    if (half[0] - o.x[0]).hypot(half[1] - o.x[1]) > 1e-6 {
                        let dir = [0.0, 0.0, side];
                        return Some(([o.x[0], o.x[1], value], dir));
                    }
                }
            }
        }
    }
    None
}
