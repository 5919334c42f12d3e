//! A simulation run of any [`Hybrid`] model: transient, kept periods, the event log, Poincare
//! points, per-period statistics per group and of the structure, dense samples of the full
//! state with the model's extra quantities ([`Hybrid::extra_names`]), and a summary. The
//! generic counterpart of [`crate::simulate`] (the paper's 2-D model), built on
//! [`HybridPropagator`].
//!
//! # State layout
//! The statistics read the state by the layout both models share: group `k` (0-based) has
//! `z_k = x[2k]` and `z_k' = x[2k + 1]`; when the state is longer than `2K`, `x[2K]` and
//! `x[2K + 1]` are the structure's `w` and `w'`, and `w''` is component `2K + 1` of
//! [`Hybrid::field`].
//!
//! # Extremes
//! - **Peak contact force** `min f_k` of a contact stretch: the ends and every zero of `h_k'`.
//!   [`ModeFlow::probe`] gives `h_k'`, `h_k''` and a rigorous bound `K >= |h_k'''|`, so
//!   `|h_k'(t + s)| >= |h_k'| -+ |h_k''| s - K s^2 / 2` proves steps free of zeros of `h_k'`
//!   ([`derivative_zeros`]); a sign change is bisected to the ulp. No extremum is skipped but an
//!   excursion of `h_k'` shorter than the smallest step (`1e-10`), below resolution.
//! - **`min z_k`, `max z_k`, `max |w|`**: the ends and the zeros of `z_k'` (`w'`), found as sign
//!   changes on a grid of at least [`GRID_PER_PERIOD`] points per period (and 8 per stretch of
//!   one mode) and bisected to the ulp. Not proved: two zeros of `z_k'` closer than the grid step
//!   can be missed (an extremum of a wiggle shorter than `T / 64`).
//! - **`max |w''|`**: the grid's local extremes of `w''`, each refined by golden-section search
//!   on its two neighbouring grid intervals (same caveat).
//!
//! # Models without a common period
//! A "period" is then a window of `2 pi` (one natural period of the reference person), the
//! points at the window ends are kept as the "Poincare points" but the run has no periodicity
//! (`period = 0`, regime `aperiodic` unless bobbing or airborne).

use crate::analysis::section::periodicity;
use crate::error::{Error, Result};
use crate::events::{EventKind, Probe};
use crate::hybrid::{HybridEvent, HybridObserver, HybridPropagator};
use crate::scenario::SiScale;
use crate::simulate::{AdmissibilityReport, RunConfig};
use crate::system::{Contact, Hybrid, Mode, ModeFlow};
use serde::{Deserialize, Serialize};

/// The window that stands for a period in models without a common period: `2 pi`.
pub const WINDOW_WITHOUT_PERIOD: f64 = 2.0 * std::f64::consts::PI;

/// Least number of grid points per period for the extremes of `z_k`, `w` and `w''`.
pub const GRID_PER_PERIOD: usize = 64;

/// Smallest step of the search for zeros of `h_k'`.
const S_MIN: f64 = 1e-10;

/// One dense sample of the state and of the model's extra quantities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HybridSample {
    /// Time `tau`.
    pub tau: f64,
    /// Periods (windows) since the start of the run, `(tau - tau0) / T`.
    pub cycles: f64,
    /// The mode (bit `k`: group `k` in contact).
    pub mode: Mode,
    /// The state, in the order of [`Hybrid::state_names`].
    pub x: Vec<f64>,
    /// The extra quantities, in the order of [`Hybrid::extra_names`].
    pub extras: Vec<f64>,
}

/// A take-off or touch-down of one group (groups switching together give one record each).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupEvent {
    /// Time `tau`.
    pub tau: f64,
    /// The group (0-based).
    pub group: usize,
    /// Take-off or touch-down.
    pub kind: EventKind,
    /// The state at the event.
    pub x: Vec<f64>,
}

/// One group's statistics over one period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroupPeriodStats {
    /// Time in contact.
    pub contact_time: f64,
    /// Time in flight.
    pub flight_time: f64,
    /// Number of distinct flights that meet the period.
    pub flights: u32,
    /// Take-offs in the period.
    pub take_offs: u32,
    /// Touch-downs in the period.
    pub touch_downs: u32,
    /// Peak contact force `min f_k`, body weights (0 if the whole period is flight).
    pub f_min: f64,
    /// `min z_k`.
    pub z_min: f64,
    /// `max z_k`.
    pub z_max: f64,
}

/// The structure's statistics over one period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StructurePeriodStats {
    /// `max |w|`.
    pub w_max_abs: f64,
    /// `max |w''|`.
    pub wddot_max_abs: f64,
}

/// Statistics of one period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HybridPeriodStats {
    /// Index `n` of the period `[tau0 + (n-1) T, tau0 + n T]`, counting the transient.
    pub index: u64,
    /// Each group's.
    pub groups: Vec<GroupPeriodStats>,
    /// The structure's, if the model has one.
    pub structure: Option<StructurePeriodStats>,
    /// Events (one per switching time, groups switching together counted once).
    pub events: u32,
    /// `log det DP` over the period (Liouville: the integral of `trace A_mode`).
    pub log_det: f64,
}

/// One group's summary over the kept periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    /// Peak contact force `min f_k`, body weights.
    pub f_min: f64,
    /// `min z_k`.
    pub z_min: f64,
    /// `max z_k` (the jump height, in units of the reference `y_s`).
    pub z_max: f64,
    /// Fraction of the kept time in flight.
    pub flight_fraction: f64,
    /// Take-offs per kept period.
    pub take_offs_per_period: f64,
    /// `f_min` and `z_min` against the limits of physical admissibility.
    pub admissible: AdmissibilityReport,
}

/// The structure's summary over the kept periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StructureSummary {
    /// `max |w|`.
    pub w_max_abs: f64,
    /// `max |w''|`.
    pub wddot_max_abs: f64,
}

/// Summary of the kept periods.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HybridSummary {
    /// Periodicity of the Poincare points (smallest `n <= 64`, 0 for none or no section).
    pub period: usize,
    /// `bobbing` (nobody ever leaves the floor), `airborne` (nobody ever touches it), `P<n>`
    /// (periodic jumping), or `aperiodic`.
    pub regime: String,
    /// Events per kept period.
    pub events_per_period: f64,
    /// Each group's.
    pub groups: Vec<GroupSummary>,
    /// The structure's, if the model has one.
    pub structure: Option<StructureSummary>,
    /// Every group admissible.
    pub admissible: bool,
}

/// Everything a generic run produces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HybridRun {
    /// The model's name.
    pub model: String,
    /// The state's component names.
    pub state_names: Vec<String>,
    /// The extra quantities' names.
    pub extra_names: Vec<String>,
    /// The number `K` of groups (switching surfaces).
    pub groups: usize,
    /// The period `T` (or the window [`WINDOW_WITHOUT_PERIOD`]).
    pub period: f64,
    /// Whether the model has a common period (a stroboscopic section).
    pub periodic: bool,
    /// Start time.
    pub tau0: f64,
    /// Initial state (at the start of the transient).
    pub initial: Vec<f64>,
    /// Configuration.
    pub config: RunConfig,
    /// The state at the end of each kept period.
    pub poincare: Vec<Vec<f64>>,
    /// Events of the kept periods, in time order.
    pub events: Vec<GroupEvent>,
    /// Statistics of each kept period.
    pub periods: Vec<HybridPeriodStats>,
    /// Dense samples of the kept periods.
    pub samples: Vec<HybridSample>,
    /// Summary.
    pub summary: HybridSummary,
}

impl HybridRun {
    /// The dense samples as a table with `metadata`: `tau`, `cycles`, the state's and the
    /// extras' columns ([`Hybrid::state_names`], [`Hybrid::extra_names`]) and `mode`; with `si`
    /// the SI columns of [`si_header`] instead of the time and the values, and `mode`.
    pub fn samples_table(
        &self,
        si: Option<&SiScale>,
        metadata: Vec<(String, String)>,
    ) -> Result<crate::table::Table> {
        let names: Vec<String> = match si {
            Some(_) => si_header(self),
            None => ["tau", "cycles"]
                .iter()
                .map(|s| s.to_string())
                .chain(self.state_names.iter().cloned())
                .chain(self.extra_names.iter().cloned())
                .collect(),
        };
        let rows: Vec<Vec<f64>> = self
            .samples
            .iter()
            .map(|s| match si {
                Some(si) => {
                    let values: Vec<f64> = s.x.iter().chain(&s.extras).copied().collect();
                    si_values(self, si, s.tau, &values)
                }
                None => [s.tau, s.cycles]
                    .iter()
                    .chain(&s.x)
                    .chain(&s.extras)
                    .copied()
                    .collect(),
            })
            .collect();
        let mut t = crate::table::Table::new(metadata);
        t.push_rows(&names, &rows)?;
        t.with(
            "mode",
            self.samples.iter().map(|s| s.mode).collect::<Vec<u64>>(),
        )
    }

    /// The events as a table with `metadata`: `tau` (`t_s` with `si`), `cycles`, `group` (from
    /// 1), `kind` (`take-off`, `touch-down`), then the state's columns (in SI with `si`).
    pub fn events_table(
        &self,
        si: Option<&SiScale>,
        metadata: Vec<(String, String)>,
    ) -> Result<crate::table::Table> {
        let n = self.state_names.len();
        let (time, state): (String, Vec<String>) = match si {
            Some(_) => {
                let h = si_header(self);
                (h[0].clone(), h[2..2 + n].to_vec())
            }
            None => ("tau".into(), self.state_names.clone()),
        };
        let rows: Vec<Vec<f64>> = self
            .events
            .iter()
            .map(|e| match si {
                Some(si) => {
                    let mut v = si_values(self, si, e.tau, &e.x);
                    v.truncate(2 + n);
                    v
                }
                None => [e.tau, (e.tau - self.tau0) / self.period]
                    .into_iter()
                    .chain(e.x.iter().copied())
                    .collect(),
            })
            .collect();
        let mut kind = crate::table::Labels::default();
        for e in &self.events {
            kind.push(e.kind.name());
        }
        let mut t = crate::table::Table::new(metadata);
        t.push_rows(&[time, "cycles".into()], &rows)?;
        t.push(
            "group",
            self.events
                .iter()
                .map(|e| e.group as u64 + 1)
                .collect::<Vec<u64>>(),
        )?;
        t.push("kind", kind)?;
        let state_rows: Vec<Vec<f64>> = rows.into_iter().map(|r| r[2..].to_vec()).collect();
        t.push_rows(&state, &state_rows)?;
        Ok(t)
    }
}

/// Runs `config.transient` discarded periods and then `config.periods` kept ones of `sys` from
/// `(tau0, x0)`.
pub fn run<S: Hybrid>(sys: &S, tau0: f64, x0: &[f64], config: &RunConfig) -> Result<HybridRun> {
    run_with(sys, tau0, x0, config, &mut ())
}

/// [`run`] with `extra` observing the kept periods of the same propagation (their segments and
/// events), for quantities of the very trajectory the run reports (a chaotic run's would differ
/// from a second propagation's within its Lyapunov horizon).
pub fn run_with<S: Hybrid, O: HybridObserver<S::Flow>>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    extra: &mut O,
) -> Result<HybridRun> {
    config.validate()?;
    if !tau0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "tau0",
            value: tau0,
            requirement: "must be a finite number",
        });
    }
    if x0.len() != sys.dim() {
        return Err(Error::InvalidParameter {
            name: "initial state",
            value: x0.len() as f64,
            requirement: "has the wrong number of components for the model",
        });
    }
    if let Some(&v) = x0.iter().find(|v| !v.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "initial state",
            value: v,
            requirement: "must be finite",
        });
    }
    let periodic = sys.period().is_some();
    let period = sys.period().unwrap_or(WINDOW_WITHOUT_PERIOD);
    let at = |n: u64| tau0 + n as f64 * period;
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x0)?;
    for n in 1..=config.transient {
        prop.advance(at(n), &mut (), None)?;
    }
    let kk = sys.surfaces();
    let structure = sys.dim() >= 2 * kk + 2;
    let kept = config.periods as usize;
    let mut rec = Recorder {
        sys,
        tau0,
        period,
        structure,
        samples_per_period: config.samples_per_period,
        next_sample: config.transient * u64::from(config.samples_per_period),
        samples: Vec::with_capacity(kept * config.samples_per_period as usize),
        events: Vec::new(),
        acc: PeriodAcc::new(0, kk, structure),
        x: vec![0.0; sys.dim()],
    };
    let mut poincare = Vec::with_capacity(kept);
    let mut stats = Vec::with_capacity(kept);
    for n in config.transient + 1..=config.transient + config.periods {
        rec.acc = PeriodAcc::new(n, kk, structure);
        let step = {
            let mut both = (&mut rec, &mut *extra);
            prop.advance(at(n), &mut both, None)?
        };
        poincare.push(prop.x().to_vec());
        stats.push(rec.acc.finish(step.events, step.log_det));
    }
    let summary = summarize(&poincare, &stats, periodic, config);
    Ok(HybridRun {
        model: sys.name().to_string(),
        state_names: sys.state_names(),
        extra_names: sys.extra_names(),
        groups: kk,
        period,
        periodic,
        tau0,
        initial: x0.to_vec(),
        config: *config,
        poincare,
        events: rec.events,
        periods: stats,
        samples: rec.samples,
        summary,
    })
}

fn summarize(
    poincare: &[Vec<f64>],
    stats: &[HybridPeriodStats],
    periodic: bool,
    config: &RunConfig,
) -> HybridSummary {
    let kk = stats.first().map_or(0, |s| s.groups.len());
    let n = stats.len() as f64;
    let groups: Vec<GroupSummary> = (0..kk)
        .map(|k| {
            let g = || stats.iter().map(|s| s.groups[k]);
            let f_min = g().map(|s| s.f_min).fold(f64::INFINITY, f64::min);
            let z_min = g().map(|s| s.z_min).fold(f64::INFINITY, f64::min);
            let z_max = g().map(|s| s.z_max).fold(f64::NEG_INFINITY, f64::max);
            let flight: f64 = g().map(|s| s.flight_time).sum();
            let total: f64 = g().map(|s| s.flight_time + s.contact_time).sum();
            let take_offs: u32 = g().map(|s| s.take_offs).sum();
            GroupSummary {
                f_min,
                z_min,
                z_max,
                flight_fraction: if total > 0.0 { flight / total } else { 0.0 },
                take_offs_per_period: f64::from(take_offs) / n,
                admissible: AdmissibilityReport::judge(config.admissibility, f_min, z_min),
            }
        })
        .collect();
    let structure = stats
        .first()
        .and_then(|s| s.structure)
        .map(|_| StructureSummary {
            w_max_abs: stats
                .iter()
                .filter_map(|s| s.structure)
                .map(|s| s.w_max_abs)
                .fold(0.0, f64::max),
            wddot_max_abs: stats
                .iter()
                .filter_map(|s| s.structure)
                .map(|s| s.wddot_max_abs)
                .fold(0.0, f64::max),
        });
    let events: u32 = stats.iter().map(|s| s.events).sum();
    let period = if periodic {
        periodicity(poincare, config.tolerance)
    } else {
        0
    };
    let never_flies = groups.iter().all(|g| g.flight_fraction == 0.0) && events == 0;
    let never_lands = groups.iter().all(|g| g.flight_fraction == 1.0) && events == 0;
    let regime = if never_flies {
        "bobbing".to_string()
    } else if never_lands {
        "airborne".to_string()
    } else if period > 0 {
        format!("P{period}")
    } else {
        "aperiodic".to_string()
    };
    HybridSummary {
        period,
        regime,
        events_per_period: f64::from(events) / n,
        admissible: groups.iter().all(|g| g.admissible.ok),
        groups,
        structure,
    }
}

/// Visits every zero of `g'` in `(a, b)`, where `probe(t)` gives `g`, `g'`, `g''` and a bound
/// `K >= |g'''|` on `[t, b]` (a [`Probe`], as [`ModeFlow::probe`] returns it).
///
/// From `t`, with `q = g'(t)`, `d = |g''(t)|`: `|g'(t + s)| >= |q| - d s - K s^2 / 2` (and
/// `|q| + d s - K s^2 / 2` when `g'` moves away from 0), so a step up to the first root of that
/// bound is proved free of zeros of `g'`. Steps are never shorter than `1e-10` (a forced step);
/// a sign change at the end of a step is bisected to adjacent floating-point numbers. Zeros
/// where `g'` touches 0 without changing sign are not extremes of `g` and are not reported.
pub fn derivative_zeros(
    mut probe: impl FnMut(f64) -> Probe,
    a: f64,
    b: f64,
    mut visit: impl FnMut(f64),
) {
    if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let mut t = a;
    let mut p = probe(t);
    while t < b {
        let (q, d, k) = (p.g1, p.g2.abs(), p.k3.max(0.0));
        let aq = q.abs();
        let disc = (d * d + 2.0 * k * aq).sqrt();
        let toward = 2.0 * aq / (d + disc);
        let away = if k > 0.0 {
            (d + disc) / k
        } else {
            f64::INFINITY
        };
        let proved = if q == 0.0 {
            0.0
        } else if p.g2 * q < 0.0 {
            toward
        } else {
            toward.max(away)
        };
        let proved = if proved.is_nan() { 0.0 } else { proved };
        let s_min = S_MIN.max(8.0 * f64::EPSILON * t.abs());
        let s = (proved * (1.0 - 1e-9)).max(s_min);
        let t1 = if s >= b - t { b } else { t + s };
        let p1 = probe(t1);
        if q != 0.0 && p1.g1 != 0.0 && (q < 0.0) != (p1.g1 < 0.0) {
            // Bisect on the sign of g'.
            let (mut lo, mut hi) = (t, t1);
            let neg_lo = q < 0.0;
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (probe(mid).g1 < 0.0) == neg_lo {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if hi < b {
                visit(0.5 * (lo + hi));
            }
        } else if p1.g1 == 0.0 && t1 < b {
            visit(t1);
        }
        t = t1;
        p = p1;
    }
}

/// The point of `[lo, hi]` where `derivative` changes sign (from its sign at `lo`), by bisection.
fn bisect_sign(mut derivative: impl FnMut(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let neg_lo = derivative(lo) < 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (derivative(mid) < 0.0) == neg_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The extreme of `f` on `[lo, hi]` (`sign = 1` for a maximum, `-1` for a minimum) by
/// golden-section search, as its value.
fn golden(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, sign: f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_9;
    let g = |t: f64| sign * f(t);
    let mut c = hi - R * (hi - lo);
    let mut d = lo + R * (hi - lo);
    let (mut fc, mut fd) = (g(c), g(d));
    let mut best = fc.max(fd);
    for _ in 0..100 {
        if hi - lo <= 4.0 * f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) {
            break;
        }
        if fc > fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - R * (hi - lo);
            fc = g(c);
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + R * (hi - lo);
            fd = g(d);
        }
        best = best.max(fc).max(fd);
    }
    sign * best
}

/// Accumulates one period's statistics from its segments and events.
#[derive(Debug, Clone)]
struct PeriodAcc {
    index: u64,
    groups: Vec<GroupPeriodStats>,
    last_in_contact: Vec<Option<bool>>,
    structure: Option<StructurePeriodStats>,
}

impl PeriodAcc {
    fn new(index: u64, kk: usize, structure: bool) -> Self {
        PeriodAcc {
            index,
            groups: vec![
                GroupPeriodStats {
                    contact_time: 0.0,
                    flight_time: 0.0,
                    flights: 0,
                    take_offs: 0,
                    touch_downs: 0,
                    f_min: f64::INFINITY,
                    z_min: f64::INFINITY,
                    z_max: f64::NEG_INFINITY,
                };
                kk
            ],
            last_in_contact: vec![None; kk],
            structure: structure.then_some(StructurePeriodStats {
                w_max_abs: 0.0,
                wddot_max_abs: 0.0,
            }),
        }
    }

    fn finish(&self, events: u32, log_det: f64) -> HybridPeriodStats {
        HybridPeriodStats {
            index: self.index,
            groups: self.groups.clone(),
            structure: self.structure,
            events,
            log_det,
        }
    }
}

/// The observer of the kept periods.
struct Recorder<'a, S: Hybrid> {
    sys: &'a S,
    tau0: f64,
    period: f64,
    structure: bool,
    samples_per_period: u32,
    next_sample: u64,
    samples: Vec<HybridSample>,
    events: Vec<GroupEvent>,
    acc: PeriodAcc,
    x: Vec<f64>,
}

impl<S: Hybrid> Recorder<'_, S> {
    fn sample_tau(&self, j: u64) -> f64 {
        let n = u64::from(self.samples_per_period);
        let (whole, part) = (j / n, j % n);
        self.tau0 + (whole as f64 + part as f64 / n as f64) * self.period
    }

    /// Component `i` of the state at `t`.
    fn component(flow: &S::Flow, x: &mut [f64], i: usize, t: f64) -> f64 {
        flow.state(t, x);
        x[i]
    }

    /// `w''` at `t` on `flow`.
    fn wddot(sys: &S, flow: &S::Flow, x: &mut [f64], dx: &mut [f64], t: f64) -> f64 {
        flow.state(t, x);
        sys.field(flow.contact(), t, x, dx);
        dx[2 * sys.surfaces() + 1]
    }

    fn extremes(&mut self, flow: &S::Flow, a: f64, b: f64) {
        let sys = self.sys;
        let kk = sys.surfaces();
        let n = sys.dim();
        let mode = flow.contact();
        // The grid.
        let m = ((GRID_PER_PERIOD as f64 * (b - a) / self.period).ceil() as usize).max(8);
        let grid: Vec<f64> = (0..=m)
            .map(|i| {
                if i == m {
                    b
                } else {
                    a + (b - a) * i as f64 / m as f64
                }
            })
            .collect();
        let mut states = vec![0.0; (m + 1) * n];
        for (i, &t) in grid.iter().enumerate() {
            flow.state(t, &mut states[i * n..(i + 1) * n]);
        }
        let mut x = vec![0.0; n];
        let mut dx = vec![0.0; n];
        // Extremes of a component `i` whose derivative is component `i + 1`.
        let mut range_of = |i: usize| -> (f64, f64) {
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for j in 0..=m {
                let v = states[j * n + i];
                lo = lo.min(v);
                hi = hi.max(v);
            }
            for j in 0..m {
                let (d0, d1) = (states[j * n + i + 1], states[(j + 1) * n + i + 1]);
                if d0 != 0.0 && d1 != 0.0 && (d0 < 0.0) != (d1 < 0.0) {
                    let r = bisect_sign(
                        |t| Self::component(flow, &mut x, i + 1, t),
                        grid[j],
                        grid[j + 1],
                    );
                    let v = Self::component(flow, &mut x, i, r);
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            (lo, hi)
        };
        for k in 0..kk {
            let (lo, hi) = range_of(2 * k);
            let g = &mut self.acc.groups[k];
            g.z_min = g.z_min.min(lo);
            g.z_max = g.z_max.max(hi);
        }
        if self.structure {
            let (lo, hi) = range_of(2 * kk);
            let wdd: Vec<f64> = (0..=m)
                .map(|j| {
                    let xs = &states[j * n..(j + 1) * n];
                    sys.field(mode, grid[j], xs, &mut dx);
                    dx[2 * kk + 1]
                })
                .collect();
            let mut peak = wdd.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
            for j in 1..m {
                let (l, c, r) = (wdd[j - 1], wdd[j], wdd[j + 1]);
                let sign = if c >= l && c >= r {
                    1.0
                } else if c <= l && c <= r {
                    -1.0
                } else {
                    continue;
                };
                let v = golden(
                    |t| {
                        let mut x = vec![0.0; n];
                        let mut dx = vec![0.0; n];
                        Self::wddot(sys, flow, &mut x, &mut dx, t)
                    },
                    grid[j - 1],
                    grid[j + 1],
                    sign,
                );
                peak = peak.max(v.abs());
            }
            let s = self.acc.structure.as_mut().expect("structure stats");
            s.w_max_abs = s.w_max_abs.max(lo.abs()).max(hi.abs());
            s.wddot_max_abs = s.wddot_max_abs.max(peak);
        }
        // Peak contact forces: f_k = h_k in contact (the probe's g), at the ends and the zeros
        // of h_k'.
        for k in 0..kk {
            if !mode.contains(k) {
                let g = &mut self.acc.groups[k];
                g.f_min = g.f_min.min(0.0);
                continue;
            }
            let mut f_min = flow
                .probe(k, a, b)
                .g
                .min(0.0)
                .min(flow.probe(k, b, b).g.min(0.0));
            derivative_zeros(
                |t| flow.probe(k, t, b),
                a,
                b,
                |t| f_min = f_min.min(flow.probe(k, t, b).g.min(0.0)),
            );
            let g = &mut self.acc.groups[k];
            g.f_min = g.f_min.min(f_min);
        }
    }
}

impl<S: Hybrid> HybridObserver<S::Flow> for Recorder<'_, S> {
    fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
        let mode = flow.contact();
        for k in 0..self.sys.surfaces() {
            let contact = mode.contains(k);
            let g = &mut self.acc.groups[k];
            if contact {
                g.contact_time += b - a;
            } else {
                g.flight_time += b - a;
                if self.acc.last_in_contact[k] != Some(false) {
                    g.flights += 1;
                }
            }
            self.acc.last_in_contact[k] = Some(contact);
        }
        if b > a {
            self.extremes(flow, a, b);
        } else {
            // A stretch of zero length: its one state counts.
            let n = self.sys.dim();
            let mut x = vec![0.0; n];
            flow.state(a, &mut x);
            for k in 0..self.sys.surfaces() {
                let g = &mut self.acc.groups[k];
                g.z_min = g.z_min.min(x[2 * k]);
                g.z_max = g.z_max.max(x[2 * k]);
                let f = if mode.contains(k) {
                    self.sys.h(k, a, &x).min(0.0)
                } else {
                    0.0
                };
                g.f_min = g.f_min.min(f);
            }
        }
        if self.samples_per_period > 0 {
            let names = self.sys.extra_names().len();
            loop {
                let tau = self.sample_tau(self.next_sample);
                if tau >= b {
                    break;
                }
                flow.state(tau, &mut self.x);
                let mut extras = vec![0.0; names];
                self.sys.extra_values(mode, tau, &self.x, &mut extras);
                self.samples.push(HybridSample {
                    tau,
                    cycles: (tau - self.tau0) / self.period,
                    mode: mode.bits().unwrap_or(0),
                    x: self.x.clone(),
                    extras,
                });
                self.next_sample += 1;
            }
        }
    }

    fn event(&mut self, e: &HybridEvent<'_, S::Contact>) {
        for k in 0..self.sys.surfaces() {
            let kind = if e.took_off(k) {
                self.acc.groups[k].take_offs += 1;
                EventKind::TakeOff
            } else if e.touched_down(k) {
                self.acc.groups[k].touch_downs += 1;
                EventKind::TouchDown
            } else {
                continue;
            };
            self.events.push(GroupEvent {
                tau: e.tau,
                group: k,
                kind,
                x: e.x.to_vec(),
            });
        }
    }
}

/// What an SI column is, from the non-dimensional column it converts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SiKind {
    /// A displacement (`z_k`, `w`): millimetres.
    Displacement,
    /// A velocity (`z_k'`, `w'`): m/s.
    Velocity,
    /// An acceleration (`w''`): m/s^2, then per cent of g.
    Acceleration,
    /// The crowd's force on the structure (units of `M g`): newtons.
    StructureForce,
    /// A contact force of group `k` (body weights): newtons per person.
    PersonForce(usize),
    /// Anything else: unchanged.
    Same,
}

fn si_kinds(run: &HybridRun) -> Vec<(String, SiKind)> {
    let mut v = Vec::new();
    for (i, name) in run.state_names.iter().enumerate() {
        let kind = if i % 2 == 0 {
            SiKind::Displacement
        } else {
            SiKind::Velocity
        };
        v.push((name.clone(), kind));
    }
    for name in &run.extra_names {
        let kind = match name.as_str() {
            "wddot" => SiKind::Acceleration,
            "crowd_force" => SiKind::StructureForce,
            "f" if run.groups == 1 => SiKind::PersonForce(0),
            f => match f.strip_prefix('f').and_then(|k| k.parse::<usize>().ok()) {
                Some(k) if (1..=run.groups).contains(&k) => SiKind::PersonForce(k - 1),
                _ => SiKind::Same,
            },
        };
        v.push((name.clone(), kind));
    }
    v
}

/// The columns of a sample in SI units ([`si_values`]): `t_s`, `cycles`, then for each state
/// and extra column its SI form: displacements `<name>_mm`, velocities `<name>_m_s`, `w''` as
/// `wddot_m_s2` and `wddot_pct_g`, the crowd's force on the structure `crowd_force_n` (newtons),
/// contact forces `<name>_n` (newtons per person of that group), anything else unchanged.
pub fn si_header(run: &HybridRun) -> Vec<String> {
    let mut h = vec!["t_s".to_string(), "cycles".to_string()];
    for (name, kind) in si_kinds(run) {
        match kind {
            SiKind::Displacement => h.push(format!("{name}_mm")),
            SiKind::Velocity => h.push(format!("{name}_m_s")),
            SiKind::Acceleration => {
                h.push(format!("{name}_m_s2"));
                h.push(format!("{name}_pct_g"));
            }
            SiKind::StructureForce | SiKind::PersonForce(_) => h.push(format!("{name}_n")),
            SiKind::Same => h.push(name),
        }
    }
    h
}

/// The values of [`si_header`]'s columns for the time `tau` and the non-dimensional state and
/// extras (`values`: state then extras, as in a [`HybridSample`]), converted by `si` (the
/// coupled model's layout: state `(z_1, z_1', ..., w, w')`).
pub fn si_values(run: &HybridRun, si: &SiScale, tau: f64, values: &[f64]) -> Vec<f64> {
    let mut out = vec![si.seconds(tau), (tau - run.tau0) / run.period];
    for ((_, kind), &v) in si_kinds(run).iter().zip(values) {
        match *kind {
            SiKind::Displacement => out.push(si.millimetres(v)),
            SiKind::Velocity => out.push(si.metres_per_second(v)),
            SiKind::Acceleration => {
                out.push(si.acceleration(v));
                out.push(si.percent_g(v));
            }
            SiKind::StructureForce => out.push(si.structure_newtons(v)),
            SiKind::PersonForce(k) => out.push(si.person_newtons(k, v)),
            SiKind::Same => out.push(v),
        }
    }
    out
}
