//! All Lyapunov exponents of the stroboscopic map of any [`Hybrid`] model.
//!
//! The tangent map of each period is the exact `DP` ([`crate::analysis::section`]). With
//! `Q_0 = I` and `DP_k Q_{k-1} = Q_k R_k` (QR every period), `lambda_i = (1/N) sum_k log|R_k,ii|`
//! per period. Liouville gives the sum rule `sum_i lambda_i = (1/N) sum_k log det DP_k =
//! (1/N) integral of trace A_mode`, which the result carries as a check.
//!
//! One driver, [`spectrum`], feeds the QR accumulation and the [`Report`] for every [`Hybrid`]
//! model: the one-mode engine's closed-form Jacobians, and for a crowd on several structural
//! modes the crowd model ([`crate::models::jumper_crowd::JumperCrowd`]), whose Jacobian of a
//! period is the product of its pieces' state-transition matrices (the saltation at every switch
//! is the identity); [`lambda1`] carries one tangent vector where the largest exponent is
//! enough.

use crate::analysis::classify::GroupHistory;
use crate::engine::propagate::{HybridEvent, HybridObserver, Propagator};
use crate::engine::system::{Contact, Extremes, Hybrid, ModeFlow, Space, StateVec};
use crate::engine::watch::Watch;
use crate::error::{Result, check_count};
use serde::{Deserialize, Serialize};

/// The Lyapunov spectrum of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Periods averaged over (after the transient).
    pub periods: u64,
    /// The exponents per forcing period, in the order of the QR columns: the first is the
    /// largest (for a complex pair of multipliers both columns estimate `log |mu|` and a finite
    /// run may give either the larger, so they are not reordered).
    pub per_period: Vec<f64>,
    /// The standard error of `lambda_1` per period, from the spread of its means over blocks of
    /// `periods / 10` periods (NaN with fewer than two blocks: [`BlockMeans::for_periods`]).
    pub lambda1_stderr: f64,
    /// `sum lambda_i - (mean log det DP)` per period: rounding only (Liouville).
    pub sum_rule_error: f64,
    /// Mean fraction of time each surface spent in contact.
    pub contact_fraction: Vec<f64>,
    /// The state at the end.
    pub x_end: Vec<f64>,
    /// The kept Poincare points (the state at the end of each kept period).
    #[serde(skip)]
    pub poincare: Vec<StateVec>,
    /// The contact history of the kept periods.
    #[serde(skip)]
    pub history: GroupHistory,
    /// Each surface's extremes over the kept periods, if asked for ([`spectrum_with`]).
    #[serde(skip)]
    pub extremes: Option<Vec<Extremes>>,
}

/// The Lyapunov spectrum after `transient` periods, over `periods` periods, from `(tau0, x0)`;
/// `watch` is checked before every period ([`crate::Error::Cancelled`] once it asks to stop).
pub fn spectrum<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    transient: u64,
    periods: u64,
    watch: &dyn Watch,
) -> Result<Spectrum> {
    spectrum_with(sys, tau0, x0, transient, periods, false, watch)
}

/// What the kept periods of a spectrum record besides the tangent maps.
struct KeptLog<'a, S: Hybrid> {
    sys: &'a S,
    history: GroupHistory,
    extremes: Option<(Vec<Extremes>, Vec<Extremes>)>,
}

impl<S: Hybrid> HybridObserver<S::Flow> for KeptLog<'_, S> {
    #[inline(always)]
    fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
        // GroupHistory::segment's sums, the same additions in the same order: for one surface
        // (the paper's model, one group) without the loop, which cost about as much as the rest
        // of the propagator's bookkeeping of a piece.
        let dt = (b - a).max(0.0);
        let contact = flow.contact();
        let h = &mut self.history;
        match (&mut h.contact_time[..], &mut h.flight_time[..]) {
            ([c], [f]) => {
                if contact.contains(0) {
                    *c += dt;
                } else {
                    *f += dt;
                }
            }
            (cs, fs) => {
                for (k, (c, f)) in cs.iter_mut().zip(fs.iter_mut()).enumerate() {
                    if contact.contains(k) {
                        *c += dt;
                    } else {
                        *f += dt;
                    }
                }
            }
        }
        if let Some((all, part)) = &mut self.extremes {
            self.sys.segment_extremes(flow, a, b, part);
            for (e, p) in all.iter_mut().zip(part.iter()) {
                *e = e.merge(*p);
            }
        }
    }
    #[inline(always)]
    fn event(&mut self, e: &HybridEvent<'_, S::Contact>) {
        // GroupHistory::event, for one surface without the loop.
        let h = &mut self.history;
        if let [n] = &mut h.group_events[..] {
            h.events += 1;
            if e.switched.contains(0) {
                *n += 1;
            }
        } else {
            h.event(e);
        }
    }
}

/// [`spectrum`], with each surface's extremes over the kept periods if `extremes`
/// ([`Hybrid::segment_extremes`]).
pub fn spectrum_with<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    transient: u64,
    periods: u64,
    extremes: bool,
    watch: &dyn Watch,
) -> Result<Spectrum> {
    check_count("periods", periods, 1, "needs at least 1 period", 1 << 40)?;
    let mut poincare = Vec::new();
    let mut sp = spectrum_kept(
        sys,
        tau0,
        x0,
        transient,
        periods,
        extremes,
        &mut |x: &[f64]| {
            // Room for all at the first (after every check of the run).
            if poincare.capacity() == 0 {
                poincare.reserve_exact(periods as usize);
            }
            poincare.push(StateVec::from_slice(x))
        },
        watch,
    )?;
    sp.poincare = poincare;
    Ok(sp)
}

/// [`spectrum_with`] handing the state at the end of each kept period to `kept` (in order)
/// instead of keeping it: [`Spectrum::poincare`] is empty. For a model that keeps its
/// Poincare points in its own form (the paper's `[z, z']`,
/// [`crate::models::jumper_floor::lyapunov`]).
#[allow(clippy::too_many_arguments)]
pub fn spectrum_kept<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    transient: u64,
    periods: u64,
    extremes: bool,
    kept: &mut impl FnMut(&[f64]),
    watch: &dyn Watch,
) -> Result<Spectrum> {
    check_count("periods", periods, 1, "needs at least 1 period", 1 << 40)?;
    let t = crate::analysis::section::period_of(sys, "Lyapunov exponents")?;
    let n = sys.dim();
    let kk = sys.surfaces();
    let mut prop = Propagator::new(sys.clone(), tau0, x0)?;
    let mut k = 0u64;
    while k < transient {
        k += 1;
        watch.check()?;
        prop.advance(tau0 + k as f64 * t, &mut (), None)?;
    }
    let space = sys.space();
    let mut jac = space.identity();
    let mut q = space.identity();
    // The model's own vectors: for the paper's model `[f64; 2]`, so the loops over them unroll.
    let zero = vec![0.0; n];
    let mut r = space.vector(&zero);
    let mut sums = space.vector(&zero);
    let mut log_det = 0.0;
    let mut blocks = BlockMeans::for_periods(periods);
    let mut log = KeptLog {
        sys,
        history: GroupHistory::new(kk, periods),
        extremes: extremes.then(|| (vec![Extremes::EMPTY; kk], vec![Extremes::EMPTY; kk])),
    };
    for _ in 0..periods {
        k += 1;
        watch.check()?;
        space.set_identity(&mut jac);
        let step = prop.advance(tau0 + k as f64 * t, &mut log, Some(&mut jac))?;
        space.qr_step(&jac, &mut q, r.as_mut());
        for (s, rc) in sums.as_mut().iter_mut().zip(r.as_ref()) {
            *s += rc.ln();
        }
        blocks.push(r.as_ref()[0].ln());
        log_det += step.log_det;
        kept(prop.x());
    }
    let per_period: Vec<f64> = sums.as_ref().iter().map(|s| s / periods as f64).collect();
    let sum: f64 = per_period.iter().sum();
    let total = periods as f64 * t;
    Ok(Spectrum {
        periods,
        sum_rule_error: sum - log_det / periods as f64,
        per_period,
        lambda1_stderr: blocks.stderr(),
        contact_fraction: log.history.contact_time.iter().map(|c| c / total).collect(),
        x_end: prop.x().to_vec(),
        poincare: Vec::new(),
        extremes: log.extremes.map(|(all, _)| all),
        history: log.history,
    })
}

/// The largest Lyapunov exponent per forcing period of `sys` from `(tau0, x0)` over `periods`
/// periods, with its standard error (NaN with fewer than two blocks), by one tangent vector:
/// `v <- DP v / |DP v|` each period from `v = e_1`, `lambda1` the mean of `log |DP v|`. This is
/// the first column of [`spectrum`]'s QR accumulation (the same numbers to rounding) at the
/// cost of one column instead of `n`: for a crowd of `K` people, `O(K)` a piece instead of
/// `O(K^2)`. `sys`'s Jacobian products must take any number of columns (the models'
/// `finish`). `watch` is checked before every period.
pub fn lambda1<S: Hybrid<Space = crate::engine::system::Dynamic>>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    periods: u64,
    watch: &dyn Watch,
) -> Result<(f64, f64)> {
    check_count("periods", periods, 1, "needs at least 1 period", 1 << 40)?;
    let t = crate::analysis::section::period_of(sys, "Lyapunov exponents")?;
    let n = sys.dim();
    let mut prop = Propagator::new(sys.clone(), tau0, x0)?;
    let mut v = nalgebra::DMatrix::<f64>::zeros(n, 1);
    v[(0, 0)] = 1.0;
    let mut sum = 0.0;
    let mut blocks = BlockMeans::for_periods(periods);
    for k in 1..=periods {
        watch.check()?;
        prop.advance(tau0 + k as f64 * t, &mut (), Some(&mut v))?;
        let g = v.norm();
        let l = g.ln();
        v /= g;
        sum += l;
        blocks.push(l);
    }
    Ok((sum / periods as f64, blocks.stderr()))
}

/// The standard error of the mean of a series from the means of its `m` blocks,
/// `sqrt(s^2 / m)` with `s^2` their sample variance (NaN with fewer than two blocks): the one
/// formula behind the standard error of `lambda1` of [`crate::models::jumper_floor::lyapunov::Lambda1`],
/// [`crate::analysis::classify::Exponents`] and [`spectrum`].
pub(crate) fn standard_error(block_means: &[f64]) -> f64 {
    let m = block_means.len();
    if m < 2 {
        return f64::NAN;
    }
    let mean = block_means.iter().sum::<f64>() / m as f64;
    let var = block_means
        .iter()
        .map(|b| (b - mean) * (b - mean))
        .sum::<f64>()
        / (m - 1) as f64;
    (var / m as f64).sqrt()
}

/// The means of a series over consecutive blocks of `block` values (at least 1), and the
/// [`standard_error`] of its mean from them: what [`crate::models::jumper_floor::lyapunov::Lambda1`] and
/// [`crate::analysis::classify::Exponents`] keep for `lambda1` (blocks of `periods / 10`).
#[derive(Debug, Clone)]
pub(crate) struct BlockMeans {
    block: u64,
    n: u64,
    current: f64,
    means: Vec<f64>,
}

impl BlockMeans {
    /// No values yet, blocks of `block` values.
    pub(crate) fn new(block: u64) -> Self {
        BlockMeans {
            block: block.max(1),
            n: 0,
            current: 0.0,
            means: Vec::new(),
        }
    }

    /// Blocks of `periods / 10` values (at least 1), so at least 10 complete blocks when
    /// `periods >= 10`.
    pub(crate) fn for_periods(periods: u64) -> Self {
        BlockMeans::new(periods / 10)
    }

    /// Takes the next value.
    pub(crate) fn push(&mut self, x: f64) {
        self.current += x;
        self.n += 1;
        if self.n % self.block == 0 {
            self.means.push(self.current / self.block as f64);
            self.current = 0.0;
        }
    }

    /// Forgets the values (the block length is kept).
    pub(crate) fn restart(&mut self) {
        self.n = 0;
        self.current = 0.0;
        self.means.clear();
    }

    /// The standard error of the series' mean from the complete blocks (NaN with fewer than
    /// two).
    pub(crate) fn stderr(&self) -> f64 {
        standard_error(&self.means)
    }
}

/// The fewest periods for which [`Spectrum::lambda1_stderr`] is a number (two blocks).
pub const STDERR_MIN_PERIODS: u64 = 2;

/// A Lyapunov spectrum as the CLI's `lyapunov --json` and the Python package report it for
/// every model (docs/conventions.md, `lyapunov`): the exponents per unit `tau`, per period and
/// (with an SI view) per second, the standard error of `lambda1`, the contact ratios, the sum
/// rule against Liouville's closed form, and the regime.
#[derive(Debug, Clone, Serialize)]
pub struct Report<P> {
    /// The scenario file the model came from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The model's name ([`Hybrid::name`]).
    pub model: &'static str,
    /// The model's parameters `P`, where given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub params: Option<P>,
    /// The names of the state's components.
    pub state_names: Vec<String>,
    /// Periods discarded first.
    pub transient: u64,
    /// Periods averaged over.
    pub periods: u64,
    /// The forcing period `T` in seconds, where the model has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    /// `lambda_i / T`, per unit `tau`.
    pub exponents_per_tau: Vec<f64>,
    /// `lambda_i` per forcing period (QR columns in order: [`Spectrum::per_period`]).
    pub exponents_per_period: Vec<f64>,
    /// `lambda_i / T_s`, per second, where the model has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exponents_per_s: Option<Vec<f64>>,
    /// The standard error of `lambda1` per period (`None` with fewer than
    /// [`STDERR_MIN_PERIODS`] periods).
    pub lambda1_stderr: Option<f64>,
    /// [`STDERR_MIN_PERIODS`].
    pub lambda1_stderr_min_periods: u64,
    /// Each surface's fraction of time in contact `c_k`.
    pub contact_ratio: Vec<f64>,
    /// The sum rule per unit `tau`: `sum_i lambda_i / T - (tr A_0 + sum_k (tr A_{k} - tr A_0)
    /// c_k)` (Liouville with the model's traces, [`crate::analysis::orbit::Liouville`]; the
    /// paper's model `(lambda1 + lambda2) / T + 2 gamma c`): rounding only.
    pub sum_rule_error: f64,
    /// Liouville's mean trace `tr A_0 + sum_k (tr A_{k} - tr A_0) c_k` per unit `tau` (the
    /// paper's model `-2 gamma c`).
    pub sum_rule_expected: f64,
    /// The regime label ([`crate::analysis::classify::classify`], with `lambda1` the first
    /// exponent).
    pub regime: String,
    /// [`crate::analysis::classify::CHAOS_THRESHOLD`].
    pub chaos_threshold: f64,
    /// The state at the end.
    pub x_end: Vec<f64>,
    /// The model has no groups (one surface, a 2-D state: the paper's).
    #[serde(skip)]
    pub single: bool,
    /// A warning for the caller to show, not part of the report: a one-mode scenario analysed
    /// on the crowd engine because the one-mode engine could not solve one of its contact sets
    /// ([`crate::engineering::scenario::Scenario::lyapunov`]).
    #[serde(skip)]
    pub notice: Option<String>,
}

impl Spectrum {
    /// The spectrum's report for the model `sys` it was computed on after `transient` periods,
    /// its regime from the kept Poincare points' periodicity within `tolerance`, and the report's
    /// `context`.
    pub fn report<S: Hybrid, P>(
        &self,
        sys: &S,
        transient: u64,
        tolerance: f64,
        context: crate::analysis::orbit::Context<P>,
    ) -> Result<Report<P>> {
        let t = crate::analysis::section::period_of(sys, "Lyapunov exponents")?;
        let model = ReportModel {
            period: t,
            liouville: crate::analysis::orbit::Liouville::of(sys)?,
            name: sys.name(),
            state_names: sys.state_names(),
            single: sys.surfaces() == 1 && sys.dim() == 2,
        };
        Ok(self.report_of(model, transient, tolerance, context))
    }

    /// The report, for either driver: what it needs of the model in `model`.
    fn report_of<P>(
        &self,
        model: ReportModel,
        transient: u64,
        tolerance: f64,
        context: crate::analysis::orbit::Context<P>,
    ) -> Report<P> {
        use crate::analysis::classify::{CHAOS_THRESHOLD, classify, periodicity};
        let t = model.period;
        let expected = model.liouville.integral(1.0, &self.contact_fraction);
        let sum: f64 = self.per_period.iter().sum();
        let lambda1 = self.per_period.first().copied().unwrap_or(f64::NAN);
        let period = periodicity(&self.poincare, tolerance);
        let regime = classify(&self.history, lambda1, self.lambda1_stderr, period);
        let period_s = context.si.map(|si| (si.seconds)(t));
        Report {
            scenario: context.scenario.map(str::to_string),
            model: model.name,
            params: context.params,
            state_names: model.state_names,
            transient,
            periods: self.periods,
            period_s,
            exponents_per_tau: self.per_period.iter().map(|l| l / t).collect(),
            exponents_per_period: self.per_period.clone(),
            exponents_per_s: period_s.map(|ts| self.per_period.iter().map(|l| l / ts).collect()),
            lambda1_stderr: Some(self.lambda1_stderr).filter(|s| s.is_finite()),
            lambda1_stderr_min_periods: STDERR_MIN_PERIODS,
            contact_ratio: self.contact_fraction.clone(),
            sum_rule_error: sum / t - expected,
            sum_rule_expected: expected,
            regime: regime.label(),
            chaos_threshold: CHAOS_THRESHOLD,
            x_end: self.x_end.clone(),
            single: model.single,
            notice: None,
        }
    }
}

/// What a [`Report`] needs of its model: the period, Liouville's traces, the name, the state's
/// names, whether it is the paper's one surface with a 2-D state.
struct ReportModel {
    period: f64,
    liouville: crate::analysis::orbit::Liouville,
    name: &'static str,
    state_names: Vec<String>,
    single: bool,
}

#[cfg(test)]
mod report_tests {
    use super::*;
    use crate::analysis::orbit::Context;
    use crate::engine::watch::Unwatched;

    fn bare() -> Context<'static, ()> {
        Context {
            scenario: None,
            params: None,
            si: None,
        }
    }

    #[test]
    fn the_papers_report_has_the_papers_sum_rule_and_regime() {
        use crate::models::jumper_floor::JumperFloor;
        use crate::models::jumper_floor::model::{Params, State};
        let p = Params::new(0.1, 0.9, 2.2).unwrap();
        let sys = JumperFloor::new(p).unwrap();
        let sp = spectrum(&sys, 0.0, &State::at_rest(0.0).x(), 200, 1000, &Unwatched).unwrap();
        let r = sp.report(&sys, 200, 1e-6, bare()).unwrap();
        // The paper's record computes its sum rule as (lambda1 + lambda2) / T + 2 gamma c.
        let config = crate::analysis::simulate::RunConfig {
            transient: 200,
            periods: 1000,
            samples_per_period: 0,
            ..Default::default()
        };
        let e = crate::models::jumper_floor::lyapunov::exponents(
            p,
            State::at_rest(0.0),
            &config,
            &Unwatched,
        )
        .unwrap();
        assert_eq!(r.sum_rule_error, e.sum_rule_error);
        assert_eq!(r.sum_rule_expected, -2.0 * 0.1 * e.contact_fraction);
        assert!(r.sum_rule_error.abs() < 1e-12);
        assert_eq!(r.exponents_per_tau, e.exponents.to_vec());
        assert_eq!(r.regime, e.classify(1e-6).label());
        assert!(r.single && r.period_s.is_none() && r.exponents_per_s.is_none());
    }

    #[test]
    fn a_coupled_report_obeys_liouville_per_unit_tau() {
        use crate::models::jumper_structure::{JumperStructure, demo_crowd};
        let sys = JumperStructure::new(demo_crowd(2, 1.5)).unwrap();
        let sp = spectrum(&sys, 0.0, &sys.rest_state(), 100, 200, &Unwatched).unwrap();
        let seconds = |t: f64| 0.25 * t;
        let state = |_: usize, v: f64| (v, "u");
        let si = crate::analysis::orbit::SiState {
            seconds: &seconds,
            state: &state,
        };
        let context = Context {
            scenario: Some("s.toml"),
            params: Some("p"),
            si: Some(&si),
        };
        let r = sp.report(&sys, 100, 1e-6, context).unwrap();
        let t = sys.period().unwrap();
        // The closed form from the contact fractions against the spectrum's own mean log det
        // (the integral of the traces along the run): both Liouville, computed apart.
        assert!(
            (r.sum_rule_expected * t - (sp.per_period.iter().sum::<f64>() - sp.sum_rule_error))
                .abs()
                < 1e-12
        );
        assert!(r.sum_rule_error.abs() < 1e-12, "{}", r.sum_rule_error);
        assert_eq!(r.period_s, Some(0.25 * t));
        let per_s = r.exponents_per_s.as_ref().unwrap();
        assert_eq!(per_s[0], sp.per_period[0] / (0.25 * t));
        assert!(!r.single && r.contact_ratio.len() == 2);
    }
}
