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
//! The extremes of each group's `z_k` and `f_k` and of the structure's `w` and `w''` are the
//! model's ([`Hybrid::segment_extremes`]): exact for the paper's model (the zeros of `z'` and
//! `h'` located by the event search), see
//! [`crate::models::jumper_structure::JumperStructure`] for the coupled model's.
//!
//! # Models without a common period
//! A "period" is then a window of `2 pi` (one natural period of the reference person), the
//! points at the window ends are kept as the "Poincare points" but the run has no periodicity
//! (`period = 0`, regime `aperiodic` unless bobbing or airborne).

use crate::analysis::section::periodicity;
use crate::error::{Error, Result};
use crate::events::EventKind;
use crate::hybrid::{HybridEvent, HybridObserver, HybridPropagator};
use crate::model::Admissibility;
use crate::poincare::check_tolerance;
use crate::system::{Contact, Extremes, Hybrid, Mode, ModeFlow, Space, StateVec};
use serde::{Deserialize, Serialize};

/// Most kept periods of one run.
pub const MAX_PERIODS: u64 = 10_000_000;
/// Most transient periods of one run (about an hour of computing).
pub const MAX_TRANSIENT: u64 = 1_000_000_000;
/// Most dense samples of one run (each sample is 64 bytes in memory).
pub const MAX_SAMPLES: u64 = 20_000_000;
/// Most samples per period.
pub const MAX_SAMPLES_PER_PERIOD: u32 = 1_000_000;
/// Most bytes the records of one run (samples and per-period statistics) may take in memory,
/// estimated before the run from the model's dimension ([`run_bytes`]): 2 GiB.
pub const MAX_RUN_BYTES: u64 = 2 << 30;

/// The bytes a run's samples and per-period records take in memory, estimated from the
/// model's state dimension `dim`, its extra quantities `extras` and surfaces `surfaces`: each
/// sample a [`HybridSample`] with the state and extras beyond the inline four on the heap, each
/// period a [`HybridPeriodStats`] with its groups' statistics, its Poincare point and, with
/// `jacobians`, a `dim x dim` matrix. A lower bound of the true figure (events are not counted).
pub fn run_bytes(
    config: &RunConfig,
    dim: usize,
    extras: usize,
    surfaces: usize,
    jacobians: bool,
) -> u64 {
    let spill = |n: usize| if n > 4 { 8 * n as u64 } else { 0 };
    let sample = std::mem::size_of::<HybridSample>() as u64 + spill(dim) + spill(extras);
    let period = std::mem::size_of::<HybridPeriodStats>() as u64
        + surfaces as u64 * std::mem::size_of::<GroupPeriodStats>() as u64
        + std::mem::size_of::<StateVec>() as u64
        + spill(dim)
        + if jacobians { 8 * (dim * dim) as u64 } else { 0 };
    let samples = config
        .periods
        .saturating_mul(u64::from(config.samples_per_period));
    samples
        .saturating_mul(sample)
        .saturating_add(config.periods.saturating_mul(period))
}

/// What a run computes and keeps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Periods simulated and discarded first.
    pub transient: u64,
    /// Periods kept (at least 1).
    pub periods: u64,
    /// Dense samples per kept period (0 for none).
    pub samples_per_period: u32,
    /// Limits of physical admissibility.
    pub admissibility: Admissibility,
    /// Tolerance of the periodicity test on the Poincare points.
    pub tolerance: f64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            transient: 200,
            periods: 100,
            samples_per_period: 64,
            admissibility: Admissibility::default(),
            tolerance: 1e-6,
        }
    }
}

impl RunConfig {
    /// A run that keeps no dense samples (sweeps, maps).
    pub fn poincare_only(
        transient: u64,
        periods: u64,
        admissibility: Admissibility,
        tolerance: f64,
    ) -> Self {
        RunConfig {
            transient,
            periods,
            samples_per_period: 0,
            admissibility,
            tolerance,
        }
    }

    /// Checks sizes and tolerances.
    pub fn validate(&self) -> Result<()> {
        if self.periods == 0 {
            return Err(Error::Zero { what: "periods" });
        }
        let too_large = |what, requested, limit| {
            if requested > limit {
                Err(Error::TooLarge {
                    what,
                    requested,
                    limit,
                })
            } else {
                Ok(())
            }
        };
        too_large("periods", self.periods, MAX_PERIODS)?;
        too_large("transient", self.transient, MAX_TRANSIENT)?;
        too_large(
            "samples per period",
            u64::from(self.samples_per_period),
            u64::from(MAX_SAMPLES_PER_PERIOD),
        )?;
        too_large(
            "samples (periods x samples per period)",
            self.periods
                .saturating_mul(u64::from(self.samples_per_period)),
            MAX_SAMPLES,
        )?;
        Admissibility::new(self.admissibility.f_min, self.admissibility.z_min)?;
        check_tolerance(self.tolerance)?;
        Ok(())
    }
}

/// Whether a run stayed within the limits of physical admissibility.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdmissibilityReport {
    /// Both limits respected.
    pub ok: bool,
    /// `f >= f_limit` throughout.
    pub force_ok: bool,
    /// `z >= z_limit` throughout.
    pub compression_ok: bool,
    /// The force limit used.
    pub f_limit: f64,
    /// The compression limit used.
    pub z_limit: f64,
}

impl AdmissibilityReport {
    /// Judges extremes `f_min`, `z_min` against `limits`.
    pub fn judge(limits: Admissibility, f_min: f64, z_min: f64) -> Self {
        let force_ok = f_min >= limits.f_min;
        let compression_ok = z_min >= limits.z_min;
        AdmissibilityReport {
            ok: force_ok && compression_ok,
            force_ok,
            compression_ok,
            f_limit: limits.f_min,
            z_limit: limits.z_min,
        }
    }
}

/// The window that stands for a period in models without a common period: `2 pi`.
pub const WINDOW_WITHOUT_PERIOD: f64 = 2.0 * std::f64::consts::PI;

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
    pub x: StateVec,
    /// The extra quantities, in the order of [`Hybrid::extra_names`].
    pub extras: StateVec,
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
    pub x: StateVec,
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
    /// Number of distinct contact intervals that meet the period (not in the scenario's JSON
    /// yet, which keeps its fields until the one result shape of issue #24).
    #[serde(skip)]
    pub contacts: u32,
    /// Peak contact force `min f_k`, body weights (0 if the whole period is flight).
    pub f_min: f64,
    /// Largest contact force `max f_k` (0 if the period holds any flight; not in the
    /// scenario's JSON yet).
    #[serde(skip)]
    pub f_max: f64,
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
    /// The period's Jacobian `DP` (row-major), where the run was asked for it
    /// ([`run_with_jacobians`]).
    #[serde(skip)]
    pub jacobian: Option<StateVec>,
}

/// One group's summary over the kept periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    /// Peak contact force `min f_k`, body weights.
    pub f_min: f64,
    /// Largest contact force `max f_k`.
    #[serde(skip)]
    pub f_max: f64,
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
    pub poincare: Vec<StateVec>,
    /// Events of the kept periods, in time order.
    pub events: Vec<GroupEvent>,
    /// Statistics of each kept period.
    pub periods: Vec<HybridPeriodStats>,
    /// Dense samples of the kept periods.
    pub samples: Vec<HybridSample>,
    /// Summary.
    pub summary: HybridSummary,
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
    run_observed(sys, tau0, x0, config, extra, false)
}

/// [`run`] with each kept period's Jacobian `DP` ([`HybridPeriodStats::jacobian`]).
pub fn run_with_jacobians<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
) -> Result<HybridRun> {
    run_observed(sys, tau0, x0, config, &mut (), true)
}

fn run_observed<S: Hybrid, O: HybridObserver<S::Flow>>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    extra: &mut O,
    jacobians: bool,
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
    let bytes = run_bytes(
        config,
        sys.dim(),
        sys.extra_names().len(),
        sys.surfaces(),
        jacobians,
    );
    if bytes > MAX_RUN_BYTES {
        return Err(Error::TooLarge {
            what: "bytes of memory the run's samples and periods would take (estimated)",
            requested: bytes,
            limit: MAX_RUN_BYTES,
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
    let structure = sys.has_structure();
    let kept = config.periods as usize;
    let mut rec = Recorder {
        sys,
        tau0,
        period,
        samples_per_period: config.samples_per_period,
        next_sample: config.transient * u64::from(config.samples_per_period),
        samples: Vec::with_capacity(kept * config.samples_per_period as usize),
        events: Vec::new(),
        acc: PeriodAcc::new(0, kk, structure),
        x: vec![0.0; sys.dim()],
        extremes: vec![Extremes::EMPTY; kk],
        extra_count: sys.extra_names().len(),
    };
    let mut poincare = Vec::with_capacity(kept);
    let mut stats = Vec::with_capacity(kept);
    let space = sys.space();
    let mut jac = space.identity();
    for n in config.transient + 1..=config.transient + config.periods {
        rec.acc.reset(n);
        let step = {
            let mut both = (&mut rec, &mut *extra);
            if jacobians {
                space.set_identity(&mut jac);
                prop.advance(at(n), &mut both, Some(&mut jac))?
            } else {
                prop.advance(at(n), &mut both, None)?
            }
        };
        poincare.push(StateVec::from_slice(prop.x()));
        let mut s = rec.acc.finish(step.events, step.log_det);
        if jacobians {
            let j = space.to_dmatrix(&jac);
            s.jacobian = Some(j.transpose().iter().copied().collect());
        }
        stats.push(s);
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
    poincare: &[StateVec],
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
            let f_max = g().map(|s| s.f_max).fold(f64::NEG_INFINITY, f64::max);
            let z_min = g().map(|s| s.z_min).fold(f64::INFINITY, f64::min);
            let z_max = g().map(|s| s.z_max).fold(f64::NEG_INFINITY, f64::max);
            let flight: f64 = g().map(|s| s.flight_time).sum();
            let total: f64 = g().map(|s| s.flight_time + s.contact_time).sum();
            let take_offs: u32 = g().map(|s| s.take_offs).sum();
            GroupSummary {
                f_min,
                f_max,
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

/// Accumulates one period's statistics from its segments and events.
#[derive(Debug, Clone)]
struct PeriodAcc {
    index: u64,
    groups: Vec<GroupPeriodStats>,
    last_in_contact: Vec<Option<bool>>,
    structure: Option<StructurePeriodStats>,
}

const NO_GROUP_STATS: GroupPeriodStats = GroupPeriodStats {
    contact_time: 0.0,
    flight_time: 0.0,
    flights: 0,
    take_offs: 0,
    touch_downs: 0,
    contacts: 0,
    f_min: f64::INFINITY,
    f_max: f64::NEG_INFINITY,
    z_min: f64::INFINITY,
    z_max: f64::NEG_INFINITY,
};

impl PeriodAcc {
    fn new(index: u64, kk: usize, structure: bool) -> Self {
        PeriodAcc {
            index,
            groups: vec![NO_GROUP_STATS; kk],
            last_in_contact: vec![None; kk],
            structure: structure.then_some(StructurePeriodStats {
                w_max_abs: 0.0,
                wddot_max_abs: 0.0,
            }),
        }
    }

    /// Empty again, for period `index`, keeping the storage.
    fn reset(&mut self, index: u64) {
        self.index = index;
        self.groups.iter_mut().for_each(|g| *g = NO_GROUP_STATS);
        self.last_in_contact.iter_mut().for_each(|c| *c = None);
        if let Some(s) = self.structure.as_mut() {
            *s = StructurePeriodStats {
                w_max_abs: 0.0,
                wddot_max_abs: 0.0,
            };
        }
    }

    fn finish(&self, events: u32, log_det: f64) -> HybridPeriodStats {
        HybridPeriodStats {
            index: self.index,
            groups: self.groups.clone(),
            structure: self.structure,
            events,
            log_det,
            jacobian: None,
        }
    }
}

/// The observer of the kept periods.
struct Recorder<'a, S: Hybrid> {
    sys: &'a S,
    tau0: f64,
    period: f64,
    samples_per_period: u32,
    next_sample: u64,
    samples: Vec<HybridSample>,
    events: Vec<GroupEvent>,
    acc: PeriodAcc,
    x: Vec<f64>,
    extremes: Vec<Extremes>,
    /// The number of [`Hybrid::extra_names`].
    extra_count: usize,
}

impl<S: Hybrid> Recorder<'_, S> {
    fn sample_tau(&self, j: u64) -> f64 {
        let n = u64::from(self.samples_per_period);
        let (whole, part) = (j / n, j % n);
        self.tau0 + (whole as f64 + part as f64 / n as f64) * self.period
    }
}

impl<S: Hybrid> HybridObserver<S::Flow> for Recorder<'_, S> {
    fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
        let mode = flow.contact();
        for k in 0..self.sys.surfaces() {
            let contact = mode.contains(k);
            let g = &mut self.acc.groups[k];
            if contact {
                if self.acc.last_in_contact[k] != Some(true) {
                    g.contacts += 1;
                }
                g.contact_time += b - a;
            } else {
                g.flight_time += b - a;
                if self.acc.last_in_contact[k] != Some(false) {
                    g.flights += 1;
                }
            }
            self.acc.last_in_contact[k] = Some(contact);
        }
        let structure = self.sys.segment_extremes(flow, a, b, &mut self.extremes);
        for (g, e) in self.acc.groups.iter_mut().zip(&self.extremes) {
            g.z_min = g.z_min.min(e.z_min);
            g.z_max = g.z_max.max(e.z_max);
            g.f_min = g.f_min.min(e.f_min);
            g.f_max = g.f_max.max(e.f_max);
        }
        if let (Some(e), Some(s)) = (structure, self.acc.structure.as_mut()) {
            s.w_max_abs = s.w_max_abs.max(e.w_max_abs);
            s.wddot_max_abs = s.wddot_max_abs.max(e.wddot_max_abs);
        }
        if self.samples_per_period > 0 {
            let names = self.extra_count;
            loop {
                let tau = self.sample_tau(self.next_sample);
                if tau >= b {
                    break;
                }
                flow.state(tau, &mut self.x);
                let mut extras = StateVec::from_elem(0.0, names);
                self.sys.extra_values(mode, tau, &self.x, &mut extras);
                self.samples.push(HybridSample {
                    tau,
                    cycles: (tau - self.tau0) / self.period,
                    mode: mode.bits().unwrap_or(0),
                    x: StateVec::from_slice(&self.x),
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
                x: StateVec::from_slice(e.x),
            });
        }
    }
}
