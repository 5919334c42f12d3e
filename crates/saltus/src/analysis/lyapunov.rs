//! All Lyapunov exponents of the stroboscopic map of any [`Hybrid`] model.
//!
//! The tangent map of each period is the exact `DP` ([`crate::analysis::section`]). With
//! `Q_0 = I` and `DP_k Q_{k-1} = Q_k R_k` (QR every period), `lambda_i = (1/N) sum_k log|R_k,ii|`
//! per period. Liouville gives the sum rule `sum_i lambda_i = (1/N) sum_k log det DP_k =
//! (1/N) integral of trace A_mode`, which the result carries as a check.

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
