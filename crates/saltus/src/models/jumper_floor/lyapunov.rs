//! Lyapunov exponents of the stroboscopic map and the regime classification built on them.
//!
//! The tangent map of each forcing period is the exact Jacobian `DP` of the flow (the product of
//! the phases' state-transition matrices). With `Q_0 = I` and `DP_k Q_{k-1} = Q_k R_k` (QR, the
//! columns re-orthonormalised every period), `lambda_i = (1/N) sum log |R_k,ii|` per period, and
//! per unit `tau` divided by `T`. Because `det DP_k = exp(-2 gamma t_contact,k)`, the exponents
//! obey the sum rule `lambda1 + lambda2 = -2 gamma x (mean fraction of time in contact)` per unit
//! `tau`; the computed sum is checked against the contact time measured along the run.

use crate::analysis::lyapunov::BlockMeans;
use crate::analysis::simulate::RunConfig;
use crate::engine::closed_form::{Mat2, matrix2};
use crate::engine::watch::Watch;
use crate::error::Result;
use crate::models::jumper_floor::model::{Params, State};
use crate::models::jumper_floor::poincare::{PoincarePoint, periodicity};
use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

pub use crate::analysis::classify::{CHAOS_THRESHOLD, Classified};

/// Lyapunov exponents of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exponents {
    /// Parameters.
    pub params: Params,
    /// Periods averaged over (after the transient).
    pub periods: u64,
    /// `[lambda1, lambda2]` per unit `tau`: the estimates of the first and second columns of the
    /// QR iteration ([`Lambda1`]).
    pub exponents: [f64; 2],
    /// `[lambda1, lambda2]` per forcing period.
    pub exponents_per_period: [f64; 2],
    /// Standard error of `lambda1` per period, from the spread of its block means
    /// ([`Lambda1::for_periods`]).
    pub lambda1_stderr_per_period: f64,
    /// Mean fraction of time in contact.
    pub contact_fraction: f64,
    /// `(lambda1 + lambda2) - (-2 gamma contact_fraction)`, per unit `tau`.
    pub sum_rule_error: f64,
    /// The kept Poincare points.
    pub poincare: Vec<[f64; 2]>,
    /// Events per kept period.
    pub events_per_period: f64,
    /// Contact/flight history of the kept periods.
    pub history: History,
    /// Exact extremes of `z` and `f` over the kept periods (with [`exponents_with_extremes`]).
    pub extremes: Option<crate::engine::system::Extremes>,
}

impl Exponents {
    /// The regime from the run's contact/flight history, its periodicity within `tol` and its
    /// largest exponent (see [`classify`]).
    pub fn classify(&self, tol: f64) -> Classified {
        let pts: Vec<PoincarePoint> = self
            .poincare
            .iter()
            .map(|p| PoincarePoint {
                tau: 0.0,
                z: p[0],
                zdot: p[1],
            })
            .collect();
        classify(
            &self.history,
            self.exponents_per_period[0],
            self.lambda1_stderr_per_period,
            periodicity(&pts, tol),
        )
    }
}

/// The contact/flight history of the kept periods of a run: what its regime label rests on.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct History {
    /// Periods observed.
    pub periods: u64,
    /// Take-offs and touch-downs.
    pub events: u64,
    /// Time in contact.
    pub contact_time: f64,
    /// Time in flight.
    pub flight_time: f64,
}

impl History {
    /// Events per observed period.
    pub fn events_per_period(&self) -> f64 {
        self.events as f64 / self.periods as f64
    }

    /// Adds a stretch `[a, b]` of one phase.
    pub fn segment(&mut self, phase: crate::models::jumper_floor::model::Phase, a: f64, b: f64) {
        let dt = (b - a).max(0.0);
        match phase {
            crate::models::jumper_floor::model::Phase::Contact => self.contact_time += dt,
            crate::models::jumper_floor::model::Phase::Flight => self.flight_time += dt,
        }
    }

    /// The history of the kept periods of a [`crate::models::jumper_floor::run::Run`].
    pub fn of_run(run: &crate::models::jumper_floor::run::Run) -> History {
        run.periods.iter().fold(
            History {
                periods: run.periods.len() as u64,
                ..History::default()
            },
            |h, s| History {
                events: h.events + u64::from(s.take_offs) + u64::from(s.touch_downs),
                contact_time: h.contact_time + s.contact_time,
                flight_time: h.flight_time + s.flight_time,
                ..h
            },
        )
    }
}

/// The regime label of the kept periods from their contact/flight history, the largest
/// exponent per period with its standard error, and the periodicity of the Poincare sequence
/// (0 for none): the rule of [`crate::analysis::classify::regime_of`] (bobbing without flight,
/// airborne without contact, else chaotic, P-n or long-period).
pub fn classify(
    history: &History,
    lambda1_per_period: f64,
    stderr: f64,
    period: usize,
) -> Classified {
    crate::analysis::classify::regime_of(
        history.flight_time == 0.0,
        history.contact_time == 0.0,
        lambda1_per_period,
        stderr,
        period,
    )
}

/// The regime of a [`crate::models::jumper_floor::run::Run`]'s kept periods, by [`classify`], with the largest
/// exponent accumulated from the periods' exact Jacobians.
pub fn classify_run(run: &crate::models::jumper_floor::run::Run) -> Classified {
    let mut lambda = Lambda1::for_periods(run.periods.len() as u64);
    for s in &run.periods {
        lambda.push(&s.jacobian);
    }
    classify(
        &History::of_run(run),
        lambda.per_period(),
        lambda.stderr(),
        run.summary.period,
    )
}

/// Accumulates the Lyapunov exponents from successive tangent maps: the largest with a standard
/// error from the spread of its means over blocks of `block` periods, and the second. The error
/// is `crate::analysis::lyapunov::BlockMeans`, which the generic
/// [`crate::analysis::classify::Exponents`] keeps too, so the two cannot disagree.
#[derive(Debug, Clone)]
pub struct Lambda1 {
    q: Matrix2<f64>,
    sum: f64,
    sum2: f64,
    n: u64,
    blocks: BlockMeans,
}

impl Lambda1 {
    /// A new accumulator with blocks of `block` periods.
    pub fn new(block: u64) -> Self {
        Lambda1 {
            q: Matrix2::identity(),
            sum: 0.0,
            sum2: 0.0,
            n: 0,
            blocks: BlockMeans::new(block),
        }
    }

    /// A new accumulator for a run of `periods` periods: blocks of `periods / 10` periods (at
    /// least 1), so at least 10 complete blocks when `periods >= 10`.
    pub fn for_periods(periods: u64) -> Self {
        Lambda1::new((periods / 10).max(1))
    }

    /// Takes one period's tangent map `DP`.
    pub fn push(&mut self, jacobian: &Mat2) {
        let (q, r) = qr_step(&matrix2(jacobian), &self.q);
        self.q = q;
        let l = r[0].ln();
        self.sum2 += r[1].ln();
        self.sum += l;
        self.blocks.push(l);
        self.n += 1;
    }

    /// Starts a new estimate from here: the sums, the count and the blocks restart (the block
    /// length is kept), while the orthonormal frame carries on, so the new estimate is that of
    /// the periods pushed from now on and needs no re-alignment of its first column.
    pub fn restart(&mut self) {
        self.sum = 0.0;
        self.sum2 = 0.0;
        self.n = 0;
        self.blocks.restart();
    }

    /// The estimate per period so far.
    pub fn per_period(&self) -> f64 {
        self.sum / self.n as f64
    }

    /// The second exponent per period so far.
    pub fn second_per_period(&self) -> f64 {
        self.sum2 / self.n as f64
    }

    /// The standard error of [`Lambda1::per_period`] from the complete blocks (NaN with fewer
    /// than two).
    pub fn stderr(&self) -> f64 {
        self.blocks.stderr()
    }
}

/// QR of `m q` for orthonormal `q` (Householder, nalgebra): the new `Q`, its columns signed so
/// that `R` has a positive diagonal (then `Q` is unique, as in
/// [`crate::analysis::lyapunov::spectrum`]), and that diagonal, whose product is `|det m|`.
fn qr_step(m: &Matrix2<f64>, q: &Matrix2<f64>) -> (Matrix2<f64>, [f64; 2]) {
    let qr = (m * q).qr();
    let (mut q, r) = (qr.q(), qr.r());
    for c in 0..2 {
        if r[(c, c)] < 0.0 {
            q.column_mut(c).neg_mut();
        }
    }
    (q, [r[(0, 0)].abs(), r[(1, 1)].abs()])
}

/// The two Lyapunov exponents after `config.transient` periods, averaged over `config.periods`;
/// `watch` is checked before every period ([`crate::Error::Cancelled`] once it asks to stop).
pub fn exponents(
    params: Params,
    initial: State,
    config: &RunConfig,
    watch: &dyn Watch,
) -> Result<Exponents> {
    run(params, initial, config, false, watch)
}

/// [`exponents`], also locating the exact extremes of `z` and `f` over the kept periods.
pub fn exponents_with_extremes(
    params: Params,
    initial: State,
    config: &RunConfig,
    watch: &dyn Watch,
) -> Result<Exponents> {
    run(params, initial, config, true, watch)
}

/// The paper's record of the generic spectrum ([`crate::analysis::lyapunov::spectrum_with`]):
/// both exponents per unit `tau` and per period, and the sum rule against `-2 gamma` times the
/// contact fraction.
fn run(
    params: Params,
    initial: State,
    config: &RunConfig,
    extremes: bool,
    watch: &dyn Watch,
) -> Result<Exponents> {
    let params = params.validated()?;
    let initial = State::new(initial.tau, initial.z, initial.zdot)?;
    config.validate()?;
    let t = params.period();
    let sys = crate::models::jumper_floor::JumperFloor::new(params)?;
    let mut poincare = Vec::new();
    let sp = crate::analysis::lyapunov::spectrum_kept(
        &sys,
        initial.tau,
        &initial.x(),
        config.transient,
        config.periods,
        extremes,
        &mut |x: &[f64]| {
            // Room for all at the first (after every check of the run).
            if poincare.capacity() == 0 {
                poincare.reserve_exact(config.periods as usize);
            }
            poincare.push([x[0], x[1]])
        },
        watch,
    )?;
    let h = &sp.history;
    let history = History {
        periods: h.periods,
        events: h.events,
        contact_time: h.contact_time[0],
        flight_time: h.flight_time[0],
    };
    let contact_fraction = sp.contact_fraction[0];
    // lambda1 is the first column's estimate, as in sweeps (no reordering: for a complex pair of
    // multipliers both columns estimate log |mu| and a finite run may give either the larger).
    let (a, b) = (sp.per_period[0], sp.per_period[1]);
    let sum_rule_error = (a + b) / t + 2.0 * params.gamma * contact_fraction;
    Ok(Exponents {
        params,
        periods: config.periods,
        exponents: [a / t, b / t],
        exponents_per_period: [a, b],
        lambda1_stderr_per_period: sp.lambda1_stderr,
        contact_fraction,
        sum_rule_error,
        poincare,
        events_per_period: history.events_per_period(),
        history,
        extremes: sp.extremes.map(|e| e[0]),
    })
}

/// The exponents at each of `params`, each from `initial` with `config`, in parallel. Every value
/// is computed on its own, so the result does not depend on the number of threads.
pub fn exponents_at(
    params: &[Params],
    initial: State,
    config: &RunConfig,
    watch: &dyn Watch,
) -> Result<Vec<Exponents>> {
    use rayon::prelude::*;
    params
        .par_iter()
        .map(|p| {
            let e = exponents(*p, initial, config, watch);
            watch.tick();
            e
        })
        .collect()
}

/// The first of `runs` (in the order given) whose largest exponent is positive beyond its
/// statistical error: `lambda1 > 3` standard errors (per period) and above zero.
pub fn first_positive(runs: &[Exponents]) -> Option<&Exponents> {
    runs.iter().find(|e| {
        let (l, s) = (e.exponents_per_period[0], e.lambda1_stderr_per_period);
        l > 0.0 && s.is_finite() && l > 3.0 * s
    })
}
