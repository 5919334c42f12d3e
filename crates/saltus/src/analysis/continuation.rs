//! Pseudo-arclength continuation of the periodic orbits of any [`Hybrid`] model in any of its
//! parameters (by name, [`Hybrid::with`]), with detection, location and verification of
//! folds, period doublings, Neimark-Sacker points and grazings, and branch switching at period
//! doublings. The generic counterpart of the 2-D [`crate::continuation`].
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
//! tangent `t` spans the null space of `DF` (the right singular vector of its smallest
//! singular value), oriented along the previous tangent. The predictor is
//! `y_pred = y + ds t`; Newton corrects on
//!
//! ```text
//! F(y) = 0,    t . (y - y_pred) = 0,
//! ```
//!
//! and the step `ds` grows by 1.5 after a success (to `max_step`) and halves after a failure.
//!
//! The parameter's domain is whatever [`Hybrid::with`] accepts: a predicted parameter it
//! rejects is replaced by the boundary of the accepted values (found by bisection), the orbit is
//! solved there at fixed parameter and the branch ends ([`BranchEnd::DomainBoundary`]).
//!
//! Test functions between consecutive points:
//! - fold: the `lambda` component of the tangent changes sign (a multiplier passes +1 and the
//!   branch turns back), located by bisection on the arclength;
//! - period doubling: `det(D(P^n) + I) = prod_i (mu_i + 1)` changes sign (a real multiplier
//!   passes -1);
//! - Neimark-Sacker: the number of complex multipliers with `|mu| > 1` changes (a complex pair
//!   crosses the unit circle);
//! - grazing: the cyclic sequence of modes along the orbit ([`mode_structure`]) changes (a
//!   stretch of contact or flight is born or dies where some `h_k` touches 0 tangentially;
//!   an event merely crossing the section does not count).
//!
//! The last three are located by bisection on `lambda` with the orbit re-solved by Newton at
//! each parameter, to `1e-10 max(1, |lambda|)`. Every candidate is verified ([`VERIFY_TOL`])
//! by an independent solve before it is listed; rejected ones go to
//! [`Continuation::unconfirmed`].

use crate::analysis::orbit::{Orbit, find, multipliers, norm};
use crate::analysis::section::map_n;
use crate::error::{Error, Result, check};
use crate::hybrid::{HybridObserver, HybridPropagator};
use crate::system::{BitSet, Contact, Hybrid, ModeFlow};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

pub use crate::continuation::{BifurcationKind, VERIFY_TOL};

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
    /// Follow a branch switched onto at a doubling only to its own first doubling.
    pub children_to_first_doubling: bool,
}

impl Config {
    /// The period-1 continuation in `param` over `[from, to]` from `tau0 = 0`, with
    /// `max_step = 0.05`, at most 5000 points a branch, no branch switching.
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
        }
    }

    /// Checks the range (finite, `to > from`), the step (finite, `> 0`), the period, the point
    /// count and the switching depth (period `x 2^depth` at most
    /// [`crate::continuation::MAX_CONTINUED_PERIOD`]).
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
            crate::continuation::MAX_POINTS as u64,
        )?;
        let limit = crate::continuation::MAX_CONTINUED_PERIOD;
        let deepest = u64::from(self.period)
            .checked_shl(self.switch_depth)
            .filter(|&p| self.switch_depth < 32 && p <= limit);
        if deepest.is_none() {
            return Err(Error::TooLarge {
                what: "period x 2^switch-depth",
                requested: u64::from(self.period).saturating_mul(
                    1u64.checked_shl(self.switch_depth.min(63))
                        .unwrap_or(u64::MAX),
                ),
                limit,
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
    /// The verification: from an independent solve at `lambda*`, `min_i |mu_i + 1|` at a
    /// doubling, `min_i |mu_i - 1|` at a fold, `min ||mu| - 1|` over complex multipliers at a
    /// Neimark-Sacker point; `NaN` for a grazing (verified by construction: the mode
    /// structures on its two sides differ).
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
}

/// Why a branch ends (as in [`crate::continuation::BranchEnd`]).
pub use crate::continuation::BranchEnd;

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
    /// The bifurcations met along it, in order, as indices into [`Continuation::bifurcations`].
    pub bifurcations: Vec<usize>,
}

/// Everything a continuation found.
#[derive(Debug, Clone, PartialEq)]
pub struct Continuation {
    /// The configuration.
    pub config: Config,
    /// Branches: the first from the start, then those switched onto.
    pub branches: Vec<Branch>,
    /// Located and verified bifurcations, each once.
    pub bifurcations: Vec<Bifurcation>,
    /// Candidates a test function flagged but the verification rejected.
    pub unconfirmed: Vec<Bifurcation>,
}

impl Continuation {
    /// The period-doubling cascade from the first branch: its first doubling, then on the branch
    /// switched onto there its first doubling, and so on. It stops where a branch has no
    /// doubling, was not switched onto, or (below the first level) folds before it doubles.
    pub fn cascade(&self) -> Vec<Bifurcation> {
        let mut out = Vec::new();
        let mut branch = 0;
        while let Some(b) = self.branches.get(branch) {
            let first = b.bifurcations.iter().copied().find(|&k| {
                let kind = self.bifurcations[k].kind;
                kind == BifurcationKind::PeriodDoubling
                    || (branch != 0 && kind == BifurcationKind::Fold)
            });
            let Some(id) = first else { break };
            if self.bifurcations[id].kind == BifurcationKind::Fold {
                break;
            }
            out.push(self.bifurcations[id].clone());
            match self.branches.iter().position(|b| b.parent == Some(id)) {
                Some(child) => branch = child,
                None => break,
            }
        }
        out
    }

    /// The bifurcations of one kind, in the order found.
    pub fn of_kind(&self, kind: BifurcationKind) -> Vec<&Bifurcation> {
        self.bifurcations
            .iter()
            .filter(|b| b.kind == kind)
            .collect()
    }
}

/// The cyclic sequence of modes along the orbit through `x(tau0)` over `n` periods: the modes of
/// the stretches of positive length in order, joined across period ends, closed cyclically (the
/// last stretch runs on into the first) and rotated to the lexicographically smallest rotation,
/// so an event moving across the section leaves it unchanged and a stretch born or dying at a
/// grazing changes it.
pub fn mode_structure<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> Result<Vec<BitSet>> {
    struct Modes(Vec<BitSet>);
    impl<F: ModeFlow> HybridObserver<F> for Modes {
        fn segment(&mut self, flow: &F, a: f64, b: f64) {
            if b > a {
                let c = flow.contact().to_bitset();
                if self.0.last() != Some(&c) {
                    self.0.push(c);
                }
            }
        }
    }
    let t = crate::analysis::section::period_of(sys, "a mode structure")?;
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x)?;
    let mut modes = Modes(Vec::new());
    for i in 1..=n {
        prop.advance(tau0 + f64::from(i) * t, &mut modes, None)?;
    }
    let mut v = modes.0;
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
    Ok(v)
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

struct Ctx<'a, S: Hybrid> {
    sys: &'a S,
    cfg: &'a Config,
}

/// `F`, `DF` (`d x (d+1)`) and `D(P^n)` at a point.
struct Eval {
    f: DVector<f64>,
    df: DMatrix<f64>,
    jac: DMatrix<f64>,
}

impl<S: Hybrid> Ctx<'_, S> {
    fn at(&self, v: f64) -> Result<S> {
        self.sys.with(&self.cfg.param, v)
    }

    fn admits(&self, v: f64) -> bool {
        self.at(v).is_ok()
    }

    fn eval(&self, n: u32, x: &[f64], v: f64) -> Result<Eval> {
        let d = x.len();
        let sys = self.at(v)?;
        let img = map_n(&sys, self.cfg.tau0, x, n, true)?;
        let jac = img.jacobian.expect("asked for the Jacobian");
        let h = 1e-6 * v.abs().max(1.0);
        let plus = self.at(v + h).ok();
        let minus = self.at(v - h).ok();
        let image = |s: &S| -> Result<Vec<f64>> { Ok(map_n(s, self.cfg.tau0, x, n, false)?.x) };
        let (pa, pb, width) = match (minus, plus) {
            (Some(m), Some(p)) => (image(&m)?, image(&p)?, 2.0 * h),
            (None, Some(p)) => (img.x.clone(), image(&p)?, h),
            (Some(m), None) => (image(&m)?, img.x.clone(), h),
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
        let f = DVector::from_iterator(d, img.x.iter().zip(x).map(|(a, b)| a - b));
        Ok(Eval { f, df, jac })
    }

    /// The unit null vector of `df`, oriented along `prev` (or towards increasing parameter).
    fn tangent(df: &DMatrix<f64>, prev: Option<&DVector<f64>>) -> DVector<f64> {
        let d = df.nrows();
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

    /// Newton on `F(y) = 0`, `t . (y - y_pred) = 0`.
    fn correct(&self, n: u32, pred: &DVector<f64>, t: &DVector<f64>) -> Option<DVector<f64>> {
        let d = pred.len() - 1;
        let mut y = pred.clone();
        let mut last_step = f64::INFINITY;
        for _ in 0..12 {
            let e = self.eval(n, &y.as_slice()[..d], y[d]).ok()?;
            let mut m = DMatrix::<f64>::zeros(d + 1, d + 1);
            m.view_mut((0, 0), (d, d + 1)).copy_from(&e.df);
            m.row_mut(d).copy_from(&t.transpose());
            let mut r = DVector::<f64>::zeros(d + 1);
            r.rows_mut(0, d).copy_from(&e.f);
            r[d] = t.dot(&(&y - pred));
            let dy = m.lu().solve(&r)?;
            if !dy.iter().all(|c| c.is_finite()) {
                return None;
            }
            y -= &dy;
            let step = dy.norm();
            if step < 1e-12 * (1.0 + y[d].abs()) && e.f.norm() < 1e-9 {
                return Some(y);
            }
            last_step = step;
        }
        let e = self.eval(n, &y.as_slice()[..d], y[d]).ok()?;
        let residual = e.f.norm();
        let scale = 1.0 + y.norm();
        (residual < 1e-11 || crate::orbit::at_rounding_floor(residual, last_step, scale))
            .then_some(y)
    }

    fn point(&self, n: u32, y: &DVector<f64>, jac: &DMatrix<f64>) -> Result<BranchPoint> {
        let d = y.len() - 1;
        let mu = multipliers(jac);
        let x = y.as_slice()[..d].to_vec();
        Ok(BranchPoint {
            value: y[d],
            stable: mu.iter().all(|m| m.norm() < 1.0),
            multipliers: mu,
            modes: mode_structure(&self.at(y[d])?, self.cfg.tau0, &x, n)?,
            x,
        })
    }

    fn solve_at(&self, v: f64, n: u32, x: &[f64]) -> Option<Orbit> {
        find(&self.at(v).ok()?, self.cfg.tau0, n, x, 1e-12, 30).ok()
    }

    /// The boundary of the values `with` admits between `good` (admitted) and `bad` (not):
    /// the admitted end of a bisection to rounding.
    fn boundary(&self, mut good: f64, mut bad: f64) -> f64 {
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
pub fn continue_orbit<S: Hybrid>(sys: &S, cfg: &Config, guess: &[f64]) -> Result<Continuation> {
    cfg.validate()?;
    sys.get(&cfg.param)?;
    let ctx = Ctx { sys, cfg };
    let d = sys.dim();
    let v0 = if cfg.reverse { cfg.to } else { cfg.from };
    let start = find(&ctx.at(v0)?, cfg.tau0, cfg.period, guess, 1e-12, 50)?;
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
        let stop_at_doubling = parent.is_some() && cfg.children_to_first_doubling;
        let (mut branch, bifs, rejected) = trace(&ctx, n, y0, t0, stop_at_doubling)?;
        branch.parent = parent;
        let index = out.branches.len();
        for mut b in bifs {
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
/// and `D(P^n)`), and says whether it passed.
pub fn verify_bifurcation<S: Hybrid>(sys: &S, cfg: &Config, b: &mut Bifurcation) -> bool {
    verify(&Ctx { sys, cfg }, b)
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
        BifurcationKind::Fold => map_n(&sys, ctx.cfg.tau0, &b.x, n, true)
            .ok()
            .and_then(|img| {
                let r: Vec<f64> = img.x.iter().zip(&b.x).map(|(p, q)| p - q).collect();
                (norm(&r) <= 1e-9 * (1.0 + norm(&b.x)))
                    .then(|| (b.x.clone(), img.jacobian.unwrap()))
            }),
        _ => ctx.solve_at(b.value, n, &b.x).map(|o| (o.x, o.jacobian)),
    };
    let Some((x, jac)) = solved else {
        b.check = f64::INFINITY;
        return false;
    };
    let mu = multipliers(&jac);
    let near = |target: f64| {
        mu.iter()
            .map(|m| (m - target).norm())
            .fold(f64::INFINITY, f64::min)
    };
    b.check = match b.kind {
        BifurcationKind::PeriodDoubling => near(-1.0),
        BifurcationKind::Fold => near(1.0),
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

type Traced = (Branch, Vec<Bifurcation>, Vec<Bifurcation>);

/// Follows one branch from `y0` (tangent oriented along `t0`) until it leaves the range, meets
/// the domain's boundary, closes, or holds `max_points` points.
fn trace<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    n: u32,
    y0: DVector<f64>,
    t0: DVector<f64>,
    stop_at_doubling: bool,
) -> Result<Traced> {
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
    let mut arc = vec![0.0f64];
    while points.len() < cfg.max_points {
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
        let near = |yn: &DVector<f64>| (yn - &pred).norm() <= step.abs();
        let corrected = match bound {
            Some(b) => ctx.solve_at(b, n, &pred.as_slice()[..d]).map(|o| {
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
        let prev = points.last().expect("a first point").clone();
        let found_before = bifs.len();
        if t[d] * tn[d] < 0.0 {
            if let Some(b) = locate_fold(ctx, n, &y, &t, step) {
                bifs.push(b);
            }
        }
        if pd_test(&j_prev) * pd_test(&en.jac) < 0.0 {
            let b = locate_on_lambda(
                ctx,
                n,
                &prev,
                &pn,
                BifurcationKind::PeriodDoubling,
                false,
                |o, _| pd_test(&o.jacobian),
            );
            bifs.extend(b);
        }
        let count = ns_count(&prev.multipliers);
        if count != ns_count(&pn.multipliers) {
            let b = locate_on_lambda(
                ctx,
                n,
                &prev,
                &pn,
                BifurcationKind::NeimarkSacker,
                false,
                |o, _| {
                    if ns_count(&o.multipliers) == count {
                        1.0
                    } else {
                        -1.0
                    }
                },
            );
            bifs.extend(b);
        }
        if prev.modes != pn.modes {
            let sig = prev.modes.clone();
            let b = locate_on_lambda(
                ctx,
                n,
                &prev,
                &pn,
                BifurcationKind::Grazing,
                true,
                |_, m| {
                    if m == sig.as_slice() { 1.0 } else { -1.0 }
                },
            );
            bifs.extend(b);
        }
        for mut b in bifs.split_off(found_before) {
            if verify(ctx, &mut b) {
                bifs.push(b);
            } else {
                rejected.push(b);
            }
        }
        let leaving = yn[d] < cfg.from || yn[d] > cfg.to;
        let travelled = arc.last().copied().unwrap_or(0.0) + (&yn - &y).norm();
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
        let o = ctx.solve_at(v, n, x)?;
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
        None => ctx.solve_at(lo, n, &xlo)?,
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

/// A start on the period-doubled branch: the period-`2n` orbit a little past the doubling,
/// found by Newton from the doubling point displaced along the eigenvector `v` of the
/// multiplier -1 (the right singular vector of the smallest singular value of `D(P^n) + I`),
/// with the parameter offset `eps max(1, |lambda*|)` and the displacement `~ sqrt(eps)` (the
/// doubled orbit's distance from the old one grows like the square root of the offset).
fn switch_branch<S: Hybrid>(
    ctx: &Ctx<'_, S>,
    b: &Bifurcation,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = b.period;
    let d = b.x.len();
    let sys = ctx.at(b.value).ok()?;
    let j = map_n(&sys, ctx.cfg.tau0, &b.x, n, true).ok()?.jacobian?;
    let a = &j + DMatrix::<f64>::identity(d, d);
    let svd = a.svd(false, true);
    let k = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|p, q| p.1.total_cmp(q.1))
        .map(|(k, _)| k)?;
    let v: Vec<f64> = svd.v_t?.row(k).iter().copied().collect();
    for side in [1.0, -1.0] {
        for eps in [1e-6, 1e-5, 1e-4, 1e-3] {
            let value = b.value + side * eps * b.value.abs().max(1.0);
            let Ok(sv) = ctx.at(value) else {
                continue;
            };
            for amp in [1.0, 0.3, 3.0, 0.1].map(|k| k * f64::sqrt(eps)) {
                let guess: Vec<f64> = b.x.iter().zip(&v).map(|(x, v)| x + amp * v).collect();
                if let Ok(o) = find(&sv, ctx.cfg.tau0, 2 * n, &guess, 1e-12, 40) {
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
    use crate::model::Params;
    use crate::models::jumper_floor::JumperFloor;

    #[test]
    fn mode_structure_is_cyclic_and_rotation_free() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let o = find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-12, 50).unwrap();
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
        let img = map_n(&sys, 0.0, &o.x, 1, false).unwrap();
        let mut prop = HybridPropagator::new(sys, 0.0, &img.x).unwrap();
        prop.advance(t, &mut (), None).unwrap();
        let o2 = find(&sys, t, 1, prop.x(), 1e-12, 50).unwrap();
        assert_eq!(mode_structure(&sys, t, &o2.x, 1).unwrap(), vec![f, c]);
    }

    #[test]
    fn the_domain_boundary_ends_a_branch() {
        // gamma >= 0: continuing the period-1 orbit down in gamma ends at gamma = 0.
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 0.3).unwrap()).unwrap();
        let mut cfg = Config::new("gamma", -1.0, 0.1);
        cfg.reverse = true;
        cfg.max_step = 0.02;
        let guess = find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-12, 50).unwrap().x;
        let c = continue_orbit(&sys, &cfg, &guess).unwrap();
        let b = &c.branches[0];
        assert!(
            matches!(b.end, BranchEnd::DomainBoundary { value } if value.abs() < 1e-12),
            "{:?}",
            b.end
        );
        assert!(b.points.last().unwrap().value.abs() < 1e-12);
    }
}
