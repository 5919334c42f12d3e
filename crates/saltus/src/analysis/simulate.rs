//! A simulation run of any [`Hybrid`] model: transient, kept periods, the event log, Poincare
//! points, per-period statistics per group and of the structure, dense samples of the full
//! state with the model's extra quantities ([`Hybrid::extra_names`]), and a summary. The
//! generic counterpart of [`crate::models::jumper_floor::run`] (the paper's 2-D model), built on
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
//! (`period = 0`, regime `long-period` unless bobbing or airborne).

use crate::analysis::section::periodicity;
use crate::engine::events::EventKind;
use crate::engine::propagate::{HybridEvent, HybridObserver, HybridPropagator};
use crate::engine::system::{Contact, Extremes, Hybrid, Mode, ModeFlow, Space, StateVec};
use crate::engine::watch::Watch;
use crate::error::{Error, Result, check};
use serde::{Deserialize, Serialize};

/// Limits of physical admissibility (diagnostics, not constraints on the ODE).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Admissibility {
    /// Smallest admissible contact force `f` (compression is negative); the paper uses -5
    /// (about 5 m g without knee locking, Blickhan 1989).
    pub f_min: f64,
    /// Smallest admissible leg compression `z = u1 - u0`; the paper states about -12.8.
    pub z_min: f64,
}

impl Default for Admissibility {
    fn default() -> Self {
        Admissibility {
            f_min: -5.0,
            z_min: -12.8,
        }
    }
}

impl Admissibility {
    /// Validated limits (finite and negative).
    pub fn new(f_min: f64, z_min: f64) -> Result<Self> {
        check("f-limit", f_min, |v| v < 0.0, "force limit must be < 0")?;
        check(
            "z-limit",
            z_min,
            |v| v < 0.0,
            "compression limit must be < 0",
        )?;
        Ok(Admissibility { f_min, z_min })
    }
}

/// Validates a periodicity tolerance (finite, > 0).
pub fn check_tolerance(tol: f64) -> Result<f64> {
    check("tolerance", tol, |t| t > 0.0, "must be > 0")
}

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
///
/// Serialised under docs/conventions.md's names: `admissible` (`ok`), `f_ok` (`force_ok`),
/// `z_ok` (`compression_ok`), `f_limit`, `z_limit` (the old names are read too).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdmissibilityReport {
    /// Both limits respected.
    #[serde(rename = "admissible", alias = "ok")]
    pub ok: bool,
    /// `f_min >= f_limit`: `f >= f_limit` throughout.
    #[serde(rename = "f_ok", alias = "force_ok")]
    pub force_ok: bool,
    /// `z_min >= z_limit`: `z >= z_limit` throughout.
    #[serde(rename = "z_ok", alias = "compression_ok")]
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
    /// `max |w|` (serialised as `w_absmax`, docs/conventions.md).
    #[serde(rename = "w_absmax", alias = "w_max_abs")]
    pub w_max_abs: f64,
    /// `max |w''|` (serialised as `wddot_absmax`).
    #[serde(rename = "wddot_absmax", alias = "wddot_max_abs")]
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
    /// Each structural mode's, in a run of several modes ([`run_series`]; empty otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<ModePeriodStats>,
    /// Each point's response, in a run of several modes ([`run_series`]; empty otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<PointPeriodStats>,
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
    /// Fraction of the kept time in flight; serialised as `contact_ratio`, `1 - flight_fraction`
    /// (docs/conventions.md).
    #[serde(
        rename = "contact_ratio",
        serialize_with = "complement::serialize",
        deserialize_with = "complement::deserialize"
    )]
    pub flight_fraction: f64,
    /// Take-offs per kept period.
    pub take_offs_per_period: f64,
    /// `f_min` and `z_min` against the limits of physical admissibility (flat in the JSON:
    /// `admissible`, `f_ok`, `z_ok`, `f_limit`, `z_limit`).
    #[serde(flatten)]
    pub admissible: AdmissibilityReport,
}

/// A fraction serialised as its complement `1 - x` (the flight fraction as the contact ratio).
mod complement {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(1.0 - x)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d).map(|c| 1.0 - c)
    }
}

/// The structure's summary over the kept periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StructureSummary {
    /// `max |w|` (serialised as `w_absmax`).
    #[serde(rename = "w_absmax", alias = "w_max_abs")]
    pub w_max_abs: f64,
    /// `max |w''|` (serialised as `wddot_absmax`).
    #[serde(rename = "wddot_absmax", alias = "wddot_max_abs")]
    pub wddot_max_abs: f64,
}

/// Summary of the kept periods.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HybridSummary {
    /// Periodicity of the Poincare points (smallest `n <= 64`, 0 for none or no section).
    pub period: usize,
    /// `bobbing` (nobody ever leaves the floor), `airborne` (nobody ever touches it), `P<n>`
    /// (periodic jumping), or `long-period`.
    pub regime: String,
    /// Events per kept period.
    pub events_per_period: f64,
    /// Each group's.
    pub groups: Vec<GroupSummary>,
    /// The structure's, if the model has one.
    pub structure: Option<StructureSummary>,
    /// Every group admissible.
    pub admissible: bool,
    /// Each structural mode's, over the kept periods, in a run of several modes
    /// ([`run_series`]; empty otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<ModePeriodStats>,
    /// Each point's response over the kept periods, in a run of several modes ([`run_series`];
    /// empty otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<PointPeriodStats>,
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
    /// The largest Lyapunov exponent per period over the kept periods and its standard error,
    /// where the run computed it apart from per-period Jacobians (a crowd on the crowd engine:
    /// one tangent vector on the crowd model, [`crate::analysis::lyapunov::lambda1`]);
    /// [`HybridRun::report`] takes the periods' Jacobians where they have them, else this.
    pub lambda1: Option<(f64, f64)>,
}

/// Runs `config.transient` discarded periods and then `config.periods` kept ones of `sys` from
/// `(tau0, x0)`. `watch` is checked before every period, transient or kept
/// ([`Error::Cancelled`] once it asks to stop).
pub fn run<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    watch: &dyn Watch,
) -> Result<HybridRun> {
    run_with(sys, tau0, x0, config, &mut (), watch)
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
    watch: &dyn Watch,
) -> Result<HybridRun> {
    run_observed(sys, tau0, x0, config, extra, false, watch)
}

/// [`run`] with each kept period's Jacobian `DP` ([`HybridPeriodStats::jacobian`]).
pub fn run_with_jacobians<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    watch: &dyn Watch,
) -> Result<HybridRun> {
    run_observed(sys, tau0, x0, config, &mut (), true, watch)
}

/// One kept period's statistics as [`run_recorded`] hands them to its [`RunRecords`], borrowed
/// from the run's accumulator (a record that keeps them copies what it needs).
#[derive(Debug, Clone, Copy)]
pub struct PeriodRecord<'a> {
    /// Index `n` of the period `[tau0 + (n-1) T, tau0 + n T]`, counting the transient.
    pub index: u64,
    /// Each group's statistics.
    pub groups: &'a [GroupPeriodStats],
    /// The structure's, if the model has one.
    pub structure: Option<StructurePeriodStats>,
    /// Events (one per switching time).
    pub events: u32,
    /// `log det DP` over the period (the integral of `trace A_mode`).
    pub log_det: f64,
    /// The state at the period's end (the Poincare point).
    pub x: &'a [f64],
}

/// Where a run ([`run_recorded`]) puts what it records of its kept periods, in time order:
/// each dense sample, each group's take-off or touch-down, each period's statistics. The
/// generic [`HybridRun`] is one such record ([`HybridRecords`]); a model may keep its own
/// (the paper's [`crate::models::jumper_floor::run::Run`]) and so skip building the generic one
/// and converting it.
pub trait RunRecords<S: Hybrid> {
    /// Room for the records of `config`'s kept periods: called once, after the run's checks
    /// (so the sizes are within [`RunConfig::validate`]'s and [`MAX_RUN_BYTES`]), before the
    /// first kept period.
    fn reserve(&mut self, sys: &S, config: &RunConfig);
    /// A dense sample at `tau` (`cycles = (tau - tau0) / T`) in mode `contact` with state `x`;
    /// the model's extra quantities are [`Hybrid::extra_values`] there.
    fn sample(&mut self, sys: &S, contact: &S::Contact, tau: f64, cycles: f64, x: &[f64]);
    /// Group `group` took off or touched down at `tau`, the state there `x`.
    fn event(&mut self, tau: f64, group: usize, kind: EventKind, x: &[f64]);
    /// A kept period ended, with its Jacobian `DP` if the run computes them.
    fn period(
        &mut self,
        sys: &S,
        period: PeriodRecord<'_>,
        jacobian: Option<&<S::Space as Space>::Matrix>,
    );
}

/// The generic record of a run: what [`HybridRun`] keeps of its kept periods.
#[derive(Debug, Clone, Default)]
pub struct HybridRecords {
    /// The state at the end of each kept period.
    pub poincare: Vec<StateVec>,
    /// The events, in time order.
    pub events: Vec<GroupEvent>,
    /// Each kept period's statistics.
    pub periods: Vec<HybridPeriodStats>,
    /// The dense samples.
    pub samples: Vec<HybridSample>,
    /// The number of [`Hybrid::extra_names`].
    extra_count: usize,
}

impl<S: Hybrid> RunRecords<S> for HybridRecords {
    fn reserve(&mut self, sys: &S, config: &RunConfig) {
        let kept = config.periods as usize;
        self.poincare.reserve(kept);
        self.periods.reserve(kept);
        self.samples
            .reserve(kept * config.samples_per_period as usize);
        self.extra_count = sys.extra_names().len();
    }

    fn sample(&mut self, sys: &S, contact: &S::Contact, tau: f64, cycles: f64, x: &[f64]) {
        let mut extras = StateVec::from_elem(0.0, self.extra_count);
        sys.extra_values(contact, tau, x, &mut extras);
        self.samples.push(HybridSample {
            tau,
            cycles,
            mode: contact.bits().unwrap_or(0),
            x: StateVec::from_slice(x),
            extras,
        });
    }

    fn event(&mut self, tau: f64, group: usize, kind: EventKind, x: &[f64]) {
        self.events.push(GroupEvent {
            tau,
            group,
            kind,
            x: StateVec::from_slice(x),
        });
    }

    fn period(
        &mut self,
        sys: &S,
        p: PeriodRecord<'_>,
        jacobian: Option<&<S::Space as Space>::Matrix>,
    ) {
        self.poincare.push(StateVec::from_slice(p.x));
        self.periods.push(HybridPeriodStats {
            index: p.index,
            groups: p.groups.to_vec(),
            structure: p.structure,
            events: p.events,
            log_det: p.log_det,
            jacobian: jacobian.map(|j| {
                let j = sys.space().to_dmatrix(j);
                j.transpose().iter().copied().collect()
            }),
            modes: Vec::new(),
            points: Vec::new(),
        });
    }
}

fn run_observed<S: Hybrid, O: HybridObserver<S::Flow>>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    extra: &mut O,
    jacobians: bool,
    watch: &dyn Watch,
) -> Result<HybridRun> {
    let mut records = HybridRecords::default();
    let period = run_recorded(sys, tau0, x0, config, extra, jacobians, &mut records, watch)?;
    let periodic = sys.period().is_some();
    let summary = summarize(&records.poincare, &records.periods, periodic, config);
    Ok(HybridRun {
        model: sys.name().to_string(),
        state_names: sys.state_names(),
        extra_names: sys.extra_names(),
        groups: sys.surfaces(),
        period,
        periodic,
        tau0,
        initial: x0.to_vec(),
        config: *config,
        poincare: records.poincare,
        events: records.events,
        periods: records.periods,
        samples: records.samples,
        summary,
        lambda1: None,
    })
}

/// Runs `config.transient` discarded periods and then `config.periods` kept ones of `sys` from
/// `(tau0, x0)` as [`run`] does, putting what it records of the kept periods into `records`
/// (with each period's Jacobian `DP` if `jacobians`) and passing their segments and events to
/// `extra` too; returns the period `T` (or the window [`WINDOW_WITHOUT_PERIOD`]). The one loop
/// behind [`run`], [`run_with`], [`run_with_jacobians`] and the paper's
/// [`crate::models::jumper_floor::run::simulate`].
#[allow(clippy::too_many_arguments)]
pub fn run_recorded<S: Hybrid, O: HybridObserver<S::Flow>, R: RunRecords<S>>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    extra: &mut O,
    jacobians: bool,
    records: &mut R,
    watch: &dyn Watch,
) -> Result<f64> {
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
    let period = sys.period().unwrap_or(WINDOW_WITHOUT_PERIOD);
    let at = |n: u64| tau0 + n as f64 * period;
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x0)?;
    for n in 1..=config.transient {
        watch.check()?;
        prop.advance(at(n), &mut (), None)?;
    }
    let kk = sys.surfaces();
    let structure = sys.has_structure();
    records.reserve(sys, config);
    let mut rec = Recorder {
        sys,
        tau0,
        period,
        samples_per_period: config.samples_per_period,
        next_sample: config.transient * u64::from(config.samples_per_period),
        records,
        acc: PeriodAcc::new(0, kk, structure),
        x: vec![0.0; sys.dim()],
        extremes: vec![Extremes::EMPTY; kk],
    };
    let space = sys.space();
    let mut jac = space.identity();
    for n in config.transient + 1..=config.transient + config.periods {
        watch.check()?;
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
        let record = PeriodRecord {
            index: rec.acc.index,
            groups: &rec.acc.groups,
            structure: rec.acc.structure,
            events: step.events,
            log_det: step.log_det,
            x: prop.x(),
        };
        rec.records
            .period(sys, record, if jacobians { Some(&jac) } else { None });
    }
    Ok(period)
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
        "long-period".to_string()
    };
    let fold = |len: usize, get: &dyn Fn(&HybridPeriodStats, usize) -> (f64, f64)| {
        (0..len)
            .map(|i| {
                stats
                    .iter()
                    .map(|s| get(s, i))
                    .fold((0.0f64, 0.0f64), |(a, b), (c, d)| (a.max(c), b.max(d)))
            })
            .collect::<Vec<_>>()
    };
    let nm = stats.first().map_or(0, |s| s.modes.len());
    let np = stats.first().map_or(0, |s| s.points.len());
    let modes = fold(nm, &|s, j| (s.modes[j].w_max_abs, s.modes[j].wddot_max_abs))
        .into_iter()
        .map(|(w, a)| ModePeriodStats {
            w_max_abs: w,
            wddot_max_abs: a,
        })
        .collect();
    let points = fold(np, &|s, i| {
        (s.points[i].disp_max_abs, s.points[i].acc_max_abs)
    })
    .into_iter()
    .map(|(d, a)| PointPeriodStats {
        disp_max_abs: d,
        acc_max_abs: a,
    })
    .collect();
    HybridSummary {
        period,
        regime,
        events_per_period: f64::from(events) / n,
        admissible: groups.iter().all(|g| g.admissible.ok),
        groups,
        structure,
        modes,
        points,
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
    /// A stretch of length `dt` with group `k` in contact or in flight: its time, and a new
    /// contact or flight where the last stretch had the other.
    fn count_stretch(&mut self, k: usize, contact: bool, dt: f64) {
        let g = &mut self.groups[k];
        if contact {
            if self.last_in_contact[k] != Some(true) {
                g.contacts += 1;
            }
            g.contact_time += dt;
        } else {
            g.flight_time += dt;
            if self.last_in_contact[k] != Some(false) {
                g.flights += 1;
            }
        }
        self.last_in_contact[k] = Some(contact);
    }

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
            modes: Vec::new(),
            points: Vec::new(),
        }
    }
}

/// The observer of the kept periods: their statistics into `acc`, their samples and events
/// into `records`.
struct Recorder<'a, S: Hybrid, R> {
    sys: &'a S,
    tau0: f64,
    period: f64,
    samples_per_period: u32,
    next_sample: u64,
    records: &'a mut R,
    acc: PeriodAcc,
    x: Vec<f64>,
    extremes: Vec<Extremes>,
}

impl<S: Hybrid, R> Recorder<'_, S, R> {
    fn sample_tau(&self, j: u64) -> f64 {
        let n = u64::from(self.samples_per_period);
        let (whole, part) = (j / n, j % n);
        self.tau0 + (whole as f64 + part as f64 / n as f64) * self.period
    }
}

impl<S: Hybrid, R: RunRecords<S>> HybridObserver<S::Flow> for Recorder<'_, S, R> {
    fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
        let mode = flow.contact();
        for k in 0..self.sys.surfaces() {
            self.acc.count_stretch(k, mode.contains(k), b - a);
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
            loop {
                let tau = self.sample_tau(self.next_sample);
                if tau >= b {
                    break;
                }
                flow.state(tau, &mut self.x);
                let cycles = (tau - self.tau0) / self.period;
                self.records.sample(self.sys, mode, tau, cycles, &self.x);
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
            self.records.event(e.tau, k, kind, e.x);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Several structural modes: a run on the series engine.
// ---------------------------------------------------------------------------------------------

/// One structural mode's statistics over one period, or its summary over the kept periods
/// (a run of several modes, [`run_series`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModePeriodStats {
    /// `max |w_j|` (serialised as `w_absmax`, docs/conventions.md).
    #[serde(rename = "w_absmax", alias = "w_max_abs")]
    pub w_max_abs: f64,
    /// `max |w_j''|` (serialised as `wddot_absmax`).
    #[serde(rename = "wddot_absmax", alias = "wddot_max_abs")]
    pub wddot_max_abs: f64,
}

/// The response at one point with mode-shape values `psi_j` over one period, or its summary
/// over the kept periods ([`run_series`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointPeriodStats {
    /// `max |sum_j psi_j w_j|`, the displacement there (units of `y_s`; serialised as
    /// `disp_absmax`, docs/conventions.md).
    #[serde(rename = "disp_absmax", alias = "disp_max_abs")]
    pub disp_max_abs: f64,
    /// `max |sum_j psi_j w_j''|`, the acceleration there (units of `g`; `acc_absmax`).
    #[serde(rename = "acc_absmax", alias = "acc_max_abs")]
    pub acc_max_abs: f64,
}

const NO_MODE_STATS: ModePeriodStats = ModePeriodStats {
    w_max_abs: 0.0,
    wddot_max_abs: 0.0,
};
const NO_POINT_STATS: PointPeriodStats = PointPeriodStats {
    disp_max_abs: 0.0,
    acc_max_abs: 0.0,
};

/// A [`crate::series::SeriesError`] as the library's [`Error`] (an invalid parameter, named as
/// the series engine names it).
pub fn series_err(e: crate::series::SeriesError) -> Error {
    use crate::series::SeriesError;
    match e {
        SeriesError::Invalid {
            key,
            value,
            requirement,
        } => Error::InvalidKey {
            key,
            value,
            requirement: requirement.into(),
        },
        SeriesError::Time { tau } => Error::InvalidKey {
            key: "tau".into(),
            value: tau,
            requirement: e.to_string(),
        },
        SeriesError::State { index, value } => Error::InvalidKey {
            key: format!("state component {index}"),
            value,
            requirement: e.to_string(),
        },
        other => Error::InvalidKey {
            key: "crowd".into(),
            value: f64::NAN,
            requirement: other.to_string(),
        },
    }
}

/// The name the series run gives its model ([`HybridRun::model`]).
pub const SERIES_MODEL: &str = "crowd-modes-series";

/// `max |q|` over `[a, b]` of a probed scalar `q`: the ends and every zero of `q'` in between
/// ([`crate::engine::events::derivative_zeros`], whose steps are proved free of
/// zeros of `q'` by the rigorous `K3` of the probe), so that no extremum is skipped but an
/// excursion of `q'` shorter than its smallest step (`1e-10`), below resolution.
///
/// A stretch on which the series polynomial of `q` provably moves by less than
/// `2^-50 max(1, |q(a)|, |q(b)|)` has its ends as extremes (from the probe at `a`,
/// `|q - q(a)| <= |q'| L + |q''| L^2 / 2 + K L^3 / 6` with `L = b - a` and `K` the polynomial's
/// part of `K3`): its excursions are below resolution (in the state's units, `y_s` and `g`),
/// and a quantity that does not move at all (a mode no one excites, `q' = q'' = 0`) would
/// otherwise be stepped through at the smallest step.
pub(crate) fn abs_max(probe: &crate::series::LinearProbe, a: f64, b: f64) -> f64 {
    let mut m = probe.at(a).g.abs().max(probe.at(b).g.abs());
    if flat(probe, a, b) {
        return m;
    }
    crate::engine::events::derivative_zeros(
        |t| probe.at(t),
        a,
        b,
        |t| m = m.max(probe.at(t).g.abs()),
    );
    m
}

/// `(min q, max q)` over `[a, b]`, as [`abs_max`].
pub(crate) fn range_of(probe: &crate::series::LinearProbe, a: f64, b: f64) -> (f64, f64) {
    let (ga, gb) = (probe.at(a).g, probe.at(b).g);
    let (mut lo, mut hi) = (ga.min(gb), ga.max(gb));
    if flat(probe, a, b) {
        return (lo, hi);
    }
    crate::engine::events::derivative_zeros(
        |t| probe.at(t),
        a,
        b,
        |t| {
            let v = probe.at(t).g;
            lo = lo.min(v);
            hi = hi.max(v);
        },
    );
    (lo, hi)
}

/// Whether the polynomial of `q` provably moves by less than `2^-50 max(1, |q(a)|, |q(b)|)` on
/// `[a, b]` ([`abs_max`]).
fn flat(probe: &crate::series::LinearProbe, a: f64, b: f64) -> bool {
    let (p, l) = (probe.at(a), b - a);
    // The computed polynomial's own motion; the series' remainder beyond it
    // (`LinearProbe::allowance`) is below the state's rounding on the window.
    let k3 = (p.k3 - probe.allowance()).max(0.0);
    let moves = p.g1.abs() * l + p.g2.abs() * l * l / 2.0 + k3 * l * l * l / 6.0;
    let scale = 1.0f64.max(p.g.abs()).max(probe.at(b).g.abs());
    moves <= scale * (-50.0f64).exp2()
}

/// What the series run accumulates over one period.
struct SeriesAcc {
    acc: PeriodAcc,
    modes: Vec<ModePeriodStats>,
    points: Vec<PointPeriodStats>,
    events: u32,
    log_det: f64,
}

/// Runs `config.transient` discarded periods and then `config.periods` kept ones of the crowd
/// `sys` on `M` structural modes (docs/model.md, "Several structural modes") from `(tau0, x0)`
/// on the series engine ([`crate::series`]), reporting what [`run`] reports for a [`Hybrid`]
/// model, and for each mode `j` and each point `psi` of `points` (mode-shape values, one per
/// mode) the extremes of `w_j`, `w_j''`, `sum_j psi_j w_j` and `sum_j psi_j w_j''`
/// ([`HybridPeriodStats::modes`], [`HybridPeriodStats::points`]).
///
/// `period` is the stroboscopic period `T` if the forcing has one (else windows of
/// [`WINDOW_WITHOUT_PERIOD`]). State names: `z1`, `z1dot`, ... (`z`, `zdot` for one group), `w1`,
/// `w1dot`, ...; extras: `w1ddot`, ... (each mode's `w_j''`), `acc1`, ... (each point's
/// `sum_j psi_j w_j''`, in the order of `points`), `crowd_force1`, ... (`sum_k mu_kj phi_kj f_k`,
/// units of `M_j g`), then `f1`, ... (`f` for one group).
///
/// Every extreme is exact in the sense of [`crate::engine::events`]: the ends of each stretch and each
/// zero of the quantity's derivative, located with the series' rigorous `K3`
/// ([`crate::series::SeriesFlow::prepare_linear`]). The peak contact force is the same search on
/// `h_k`; `min z_k`, `max z_k` on `z_k`. A quantity whose computed values on a stretch provably
/// lie strictly inside the period's extremes found so far (bounded term by term from the
/// series' coefficients, in `O(N)`) is neither prepared nor searched there: the search could
/// not change them, to the bit.
pub fn run_series(
    sys: &std::sync::Arc<crate::series::CrowdSystem>,
    period: Option<f64>,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    points: &[Vec<f64>],
    watch: &dyn Watch,
) -> Result<HybridRun> {
    check_series_run(sys, tau0, x0, config, points)?;
    let kk = sys.people_count();
    let m = sys.mode_count();
    let periodic = period.is_some();
    let period = period.unwrap_or(WINDOW_WITHOUT_PERIOD);
    let contact = sys.contact_of(tau0, x0);
    let mut flow =
        crate::series::SeriesFlow::new(sys.clone(), &contact, tau0, x0).map_err(series_err)?;
    let (w_fun, p_fun) = series_functionals(sys, points);
    let names = series_state_names(kk, m);
    let extra_names = extra_names_series(kk, m, points.len());
    let (poincare, stats, events, samples) = series_periods(
        &mut flow,
        sys,
        tau0,
        period,
        config,
        (&w_fun, &p_fun),
        watch,
    )?;
    let summary = summarize(&poincare, &stats, periodic, config);
    Ok(HybridRun {
        model: SERIES_MODEL.to_string(),
        state_names: names,
        extra_names,
        groups: kk,
        period,
        periodic,
        tau0,
        initial: x0.to_vec(),
        config: *config,
        poincare,
        events,
        periods: stats,
        samples,
        summary,
        lambda1: None,
    })
}

/// The checks of [`run_series`]'s input, in order: the run configuration, the crowd, a finite
/// `tau0`, a finite `x0` of the crowd's dimension `2K + 2M`, one mode-shape value per mode for
/// each point, and the estimated memory of the samples and periods within [`MAX_RUN_BYTES`].
fn check_series_run(
    sys: &crate::series::CrowdSystem,
    tau0: f64,
    x0: &[f64],
    config: &RunConfig,
    points: &[Vec<f64>],
) -> Result<()> {
    config.validate()?;
    sys.validate().map_err(series_err)?;
    let kk = sys.people_count();
    let m = sys.mode_count();
    let dim = sys.dim();
    if !tau0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "tau0",
            value: tau0,
            requirement: "must be a finite number",
        });
    }
    if x0.len() != dim {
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
    if let Some(p) = points.iter().find(|p| p.len() != m) {
        return Err(Error::InvalidParameter {
            name: "point mode shape",
            value: p.len() as f64,
            requirement: "must have one value per mode",
        });
    }
    let extras = 2 * m + points.len() + kk;
    let bytes = run_bytes(config, dim, extras, kk, false);
    if bytes > MAX_RUN_BYTES {
        return Err(Error::TooLarge {
            what: "bytes of memory the run's samples and periods would take (estimated)",
            requested: bytes,
            limit: MAX_RUN_BYTES,
        });
    }
    Ok(())
}

/// The linear functionals whose extremes [`run_series`] takes, as coefficient vectors on the
/// state `(z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M, w_M')`: `e_{w_j}` for each mode and
/// `sum_j psi_j e_{w_j}` for each point `psi` of `points` (the `e_{z_k}` need none).
fn series_functionals(
    sys: &crate::series::CrowdSystem,
    points: &[Vec<f64>],
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let kk = sys.people_count();
    let m = sys.mode_count();
    let dim = sys.dim();
    let unit = |i: usize| {
        let mut c = vec![0.0; dim];
        c[i] = 1.0;
        c
    };
    let w_fun: Vec<Vec<f64>> = (0..m).map(|j| unit(2 * kk + 2 * j)).collect();
    let p_fun: Vec<Vec<f64>> = points
        .iter()
        .map(|psi| {
            let mut c = vec![0.0; dim];
            for (j, &v) in psi.iter().enumerate() {
                c[2 * kk + 2 * j] = v;
            }
            c
        })
        .collect();
    (w_fun, p_fun)
}

/// What [`drive_series_periods`] hands its caller at each step of a run of periods.
pub(crate) enum SeriesStep<'a> {
    /// The stretch `[a, b]` of the current flow (positive length, within one period).
    Stretch { a: f64, b: f64 },
    /// The persons `sw` switch at `t` (the flow still the piece before it).
    Switch { t: f64, sw: &'a [usize] },
    /// The period ends at `t` (the flow reaches it).
    PeriodEnd { t: f64 },
}

/// The run of periods `1..=last` of `flow` on the series engine from `tau0` (period `n` ending
/// at `tau0 + n period`), the one loop of the crowd engine's `simulate` ([`series_periods`])
/// and of the several-mode assessment's window: each break of the flow (a switch, a period's
/// end, the series window's end) found by [`crate::series::SeriesFlow::next_break`], the flow
/// restarted in place there; `step` is called with the period's number for each stretch, each
/// switch and each period's end, in order; `watch` is checked after each period.
pub(crate) fn drive_series_periods(
    flow: &mut crate::series::SeriesFlow,
    tau0: f64,
    period: f64,
    last: u64,
    watch: &dyn Watch,
    mut step: impl FnMut(&crate::series::SeriesFlow, u64, SeriesStep<'_>) -> Result<()>,
) -> Result<()> {
    use crate::series::SeriesError;
    let at = |n: u64| tau0 + n as f64 * period;
    let mut n = 1u64;
    let mut from = tau0;
    let mut seg = tau0;
    let mut on: Vec<usize> = Vec::new();
    let mut sw: Vec<usize> = Vec::new();
    loop {
        let target = at(n);
        let (t, switched) = flow.next_break(from, target, &on);
        sw.clear();
        sw.extend_from_slice(switched);
        if t > seg {
            step(flow, n, SeriesStep::Stretch { a: seg, b: t })?;
        }
        if !sw.is_empty() {
            step(flow, n, SeriesStep::Switch { t, sw: &sw })?;
            flow.advance_to(t, &sw);
            from = t;
            seg = t;
            std::mem::swap(&mut on, &mut sw);
            continue;
        }
        seg = t;
        if t >= target {
            step(flow, n, SeriesStep::PeriodEnd { t })?;
            n += 1;
            watch.check()?;
            if n > last {
                break;
            }
            if t < flow.window_end() {
                from = t;
                on.clear();
                continue;
            }
        }
        // The window's end: a piece end with no switch.
        if !(t > from || t > flow.tau0()) {
            return Err(series_err(SeriesError::Time { tau: t }));
        }
        flow.advance_to(t, &[]);
        from = t;
        on.clear();
    }
    Ok(())
}

/// What [`series_periods`] records: the Poincare points, the periods' statistics, the events and
/// the dense samples of the kept periods.
type SeriesRecord = (
    Vec<StateVec>,
    Vec<HybridPeriodStats>,
    Vec<GroupEvent>,
    Vec<HybridSample>,
);

/// The periods of [`run_series`] on `flow` from `tau0`: `config.transient` discarded and
/// `config.periods` kept, period `n` ending at `tau0 + n T`. Each stretch between breaks adds
/// `trace(A) (t - seg)` to the period's `log det` and, in a kept period, its extremes
/// ([`observe_series`]) and samples; each switch is an event; each period's end is a Poincare
/// point and the period's statistics ([`drive_series_periods`], the loop).
#[allow(clippy::too_many_arguments)]
fn series_periods(
    flow: &mut crate::series::SeriesFlow,
    sys: &crate::series::CrowdSystem,
    tau0: f64,
    period: f64,
    config: &RunConfig,
    (w_fun, p_fun): Functionals<'_>,
    watch: &dyn Watch,
) -> Result<SeriesRecord> {
    let kk = sys.people_count();
    let mut acc = SeriesAcc {
        acc: PeriodAcc::new(1, kk, false),
        modes: vec![NO_MODE_STATS; sys.mode_count()],
        points: vec![NO_POINT_STATS; p_fun.len()],
        events: 0,
        log_det: 0.0,
    };
    let mut poincare = Vec::with_capacity(config.periods as usize);
    let mut stats = Vec::with_capacity(config.periods as usize);
    let mut events: Vec<GroupEvent> = Vec::new();
    let mut samples: Vec<HybridSample> =
        Vec::with_capacity(config.periods as usize * config.samples_per_period as usize);
    let spp = u64::from(config.samples_per_period);
    let mut sampler = SeriesSampler {
        tau0,
        period,
        spp,
        next: config.transient * spp,
        extras: 2 * sys.mode_count() + p_fun.len() + kk,
    };
    let mut x = vec![0.0; sys.dim()];
    let last = config.transient + config.periods;
    drive_series_periods(flow, tau0, period, last, watch, |flow, n, step| {
        let kept = n > config.transient;
        match step {
            SeriesStep::Stretch { a, b } => {
                acc.log_det += flow.trace() * (b - a);
                if kept {
                    observe_series(flow, a, b, (w_fun, p_fun), &mut acc, sys);
                    if spp > 0 {
                        sampler.take(flow, sys, b, p_fun, &mut x, &mut samples);
                    }
                }
            }
            SeriesStep::Switch { t, sw } => {
                record_switches(flow, t, sw, kept, &mut x, &mut acc, &mut events);
            }
            SeriesStep::PeriodEnd { t } => {
                if kept {
                    flow.state(t, &mut x);
                    poincare.push(StateVec::from_slice(&x));
                    stats.push(finish_series_period(&acc));
                }
                reset_series_acc(&mut acc, n + 1);
            }
        }
        Ok(())
    })?;
    Ok((poincare, stats, events, samples))
}

/// The dense samples of [`series_periods`]: `spp` a period, sample `j` at
/// `tau0 + (floor(j / spp) + (j mod spp) / spp) T`, `next` the next to take.
struct SeriesSampler {
    tau0: f64,
    period: f64,
    spp: u64,
    next: u64,
    /// The number of extras of each sample.
    extras: usize,
}

impl SeriesSampler {
    /// The time of sample `j`: `tau0 + (floor(j / spp) + (j mod spp) / spp) T`.
    #[inline]
    fn tau(&self, j: u64) -> f64 {
        let (whole, part) = (j / self.spp, j % self.spp);
        self.tau0 + (whole as f64 + part as f64 / self.spp as f64) * self.period
    }

    /// Every sample before `t` (the end of the stretch of the current flow): the state `x`, its
    /// extras ([`extra_values_series`]) and the contact set.
    #[inline]
    fn take(
        &mut self,
        flow: &crate::series::SeriesFlow,
        sys: &crate::series::CrowdSystem,
        t: f64,
        p_fun: &[Vec<f64>],
        x: &mut [f64],
        samples: &mut Vec<HybridSample>,
    ) {
        loop {
            let ts = self.tau(self.next);
            if ts >= t {
                break;
            }
            flow.state(ts, x);
            let mut ex = StateVec::from_elem(0.0, self.extras);
            let c = flow.contact();
            extra_values_series(|k| c.contains(k), sys, ts, x, p_fun, &mut ex);
            samples.push(HybridSample {
                tau: ts,
                cycles: (ts - self.tau0) / self.period,
                mode: contact_bits(flow.contact(), sys.people_count()),
                x: StateVec::from_slice(x),
                extras: ex,
            });
            self.next += 1;
        }
    }
}

/// A switch at `t` of the people `sw` (before the flow advances through it): one event of the
/// period and, in a kept period, each person's take-off (in contact before the switch) or
/// touch-down, counted and recorded with the state `x(t)`.
#[inline]
fn record_switches(
    flow: &crate::series::SeriesFlow,
    t: f64,
    sw: &[usize],
    kept: bool,
    x: &mut [f64],
    acc: &mut SeriesAcc,
    events: &mut Vec<GroupEvent>,
) {
    acc.events += 1;
    if kept {
        flow.state(t, x);
    }
    for &k in sw {
        let take_off = flow.contact().contains(k);
        if kept {
            let g = &mut acc.acc.groups[k];
            if take_off {
                g.take_offs += 1;
            } else {
                g.touch_downs += 1;
            }
        }
        if kept {
            events.push(GroupEvent {
                tau: t,
                group: k,
                kind: if take_off {
                    EventKind::TakeOff
                } else {
                    EventKind::TouchDown
                },
                x: StateVec::from_slice(x),
            });
        }
    }
}

/// The statistics of the period `acc` has gathered: the people's, the modes' and the points'.
#[inline]
fn finish_series_period(acc: &SeriesAcc) -> HybridPeriodStats {
    let mut s = acc.acc.finish(acc.events, acc.log_det);
    s.modes = acc.modes.clone();
    s.points = acc.points.clone();
    s
}

/// Empties `acc` for period `n`: no events, `log det` 0, no extremes.
#[inline]
fn reset_series_acc(acc: &mut SeriesAcc, n: u64) {
    acc.acc.reset(n);
    acc.modes.iter_mut().for_each(|s| *s = NO_MODE_STATS);
    acc.points.iter_mut().for_each(|s| *s = NO_POINT_STATS);
    acc.events = 0;
    acc.log_det = 0.0;
}

/// The contact set as the bits of [`HybridSample::mode`] (bit `k` for person `k`; 0 beyond 64
/// people, where it does not fit).
fn contact_bits(c: &crate::series::ContactSet, kk: usize) -> Mode {
    if kk > 64 {
        return 0;
    }
    (0..kk)
        .filter(|&k| c.contains(k))
        .fold(0, |b, k| b | (1 << k))
}

/// The people's state names, in the order of the state: `z`, `zdot` for one group, `z1`,
/// `z1dot`, ..., `zK`, `zKdot` for `kk` groups (every model with people and a structure).
pub fn people_state_names(kk: usize) -> Vec<String> {
    if kk == 1 {
        return vec!["z".into(), "zdot".into()];
    }
    (1..=kk)
        .flat_map(|k| [format!("z{k}"), format!("z{k}dot")])
        .collect()
}

/// The state's names of a series run ([`run_series`]): `z1`, `z1dot`, ... (`z`, `zdot` for one
/// person), then `w1`, `w1dot`, ..., for `kk` people and `m` modes.
pub fn series_state_names(kk: usize, m: usize) -> Vec<String> {
    let mut v = people_state_names(kk);
    for j in 1..=m {
        v.push(format!("w{j}"));
        v.push(format!("w{j}dot"));
    }
    v
}

/// The extras' names of a series run ([`run_series`]).
pub(crate) fn extra_names_series(kk: usize, m: usize, points: usize) -> Vec<String> {
    let mut v: Vec<String> = (1..=m).map(|j| format!("w{j}ddot")).collect();
    v.extend((1..=points).map(|i| format!("acc{i}")));
    v.extend((1..=m).map(|j| format!("crowd_force{j}")));
    if kk == 1 {
        v.push("f".into());
    } else {
        v.extend((1..=kk).map(|k| format!("f{k}")));
    }
    v
}

/// The extras at `(tau, x)` in the flow's contact set: `w_j'' = -2 zeta_j beta_j w_j' -
/// beta_j^2 w_j + sum_k mu_kj phi_kj f_k + p_j`, each point's `sum_j psi_j w_j''`, the crowd's
/// force on each mode `sum_k mu_kj phi_kj f_k`, and each `f_k = min(0, h_k)` (0 in flight).
pub(crate) fn extra_values_series(
    contact: impl Fn(usize) -> bool,
    sys: &crate::series::CrowdSystem,
    tau: f64,
    x: &[f64],
    p_fun: &[Vec<f64>],
    out: &mut [f64],
) {
    let kk = sys.people_count();
    let m = sys.mode_count();
    let np = p_fun.len();
    let mut f = vec![0.0; kk];
    for (k, fk) in f.iter_mut().enumerate() {
        if contact(k) {
            *fk = sys.h(k, tau, x).min(0.0);
        }
    }
    for j in 0..m {
        let md = &sys.modes[j];
        let crowd: f64 = sys
            .people
            .iter()
            .zip(&f)
            .map(|(p, &fk)| p.mu[j] * p.phi[j] * fk)
            .sum();
        let (w, wd) = (x[2 * kk + 2 * j], x[2 * kk + 2 * j + 1]);
        out[j] = -2.0 * md.zeta * md.beta * wd - md.beta * md.beta * w + crowd + sys.shaker(j, tau);
        out[m + np + j] = crowd;
    }
    for (i, c) in p_fun.iter().enumerate() {
        out[m + i] = (0..m).map(|j| c[2 * kk + 2 * j] * out[j]).sum();
    }
    out[2 * m + np..].copy_from_slice(&f);
}

/// One stretch `[a, b]` of the flow into the period's statistics: each person's contact or
/// flight time, `z_k` range and peak contact force; each mode's `max |w_j|`, `max |w_j''|`;
/// each point's `max |sum psi_j w_j|`, `max |sum psi_j w_j''|`.
type Functionals<'a> = (&'a [Vec<f64>], &'a [Vec<f64>]);

fn observe_series(
    flow: &crate::series::SeriesFlow,
    a: f64,
    b: f64,
    (w_fun, p_fun): Functionals<'_>,
    acc: &mut SeriesAcc,
    sys: &crate::series::CrowdSystem,
) {
    let contact = flow.contact();
    // The remainder bounds of the stretch, shared by every probe of it.
    let (se, eb) = flow.stretch_bounds(b);
    for k in 0..sys.people_count() {
        let inc = contact.contains(k);
        acc.acc.count_stretch(k, inc, b - a);
        let st = &mut acc.acc.groups[k];
        // z_k = x_{2k}: its probe in O(N), not as a dense functional (O(K N)); not searched
        // where its values provably lie strictly inside the period's extremes so far
        // ([`inside`]).
        if !(st.z_min < st.z_max && inside(flow.value_bounds(k, false, a, b), st.z_min, st.z_max)) {
            let (lo, hi) = range_of(&flow.prepare_z_with(k, se, &eb), a, b);
            st.z_min = st.z_min.min(lo);
            st.z_max = st.z_max.max(hi);
        }
        if inc {
            // g = h_k in contact: f_k = min(0, h_k). With `L <= h_k <= H`, the values merged
            // lie in `[min(L, 0), min(H, 0)]`.
            let hb = || {
                flow.value_bounds(k, true, a, b)
                    .map(|(l, h)| (l.min(0.0), h.min(0.0)))
            };
            if !(st.f_min < st.f_max && inside(hb(), st.f_min, st.f_max)) {
                let (lo, hi) = range_of(&flow.prepare_person_with(k, se, &eb), a, b);
                st.f_min = st.f_min.min(lo.min(0.0));
                st.f_max = st.f_max.max(hi.min(0.0));
            }
        } else {
            st.f_min = st.f_min.min(0.0);
            st.f_max = st.f_max.max(0.0);
        }
    }
    for (j, c) in w_fun.iter().enumerate() {
        let s = &mut acc.modes[j];
        let poly = flow.linear_poly(c);
        s.w_max_abs = abs_max_over(flow, &poly, 0, (a, b), (se, &eb), s.w_max_abs);
        s.wddot_max_abs = abs_max_over(flow, &poly, 2, (a, b), (se, &eb), s.wddot_max_abs);
    }
    for (i, c) in p_fun.iter().enumerate() {
        let s = &mut acc.points[i];
        let poly = flow.linear_poly(c);
        s.disp_max_abs = abs_max_over(flow, &poly, 0, (a, b), (se, &eb), s.disp_max_abs);
        s.acc_max_abs = abs_max_over(flow, &poly, 2, (a, b), (se, &eb), s.acc_max_abs);
    }
}

/// Whether `bounds` (on every value a stretch's search could merge) lie strictly inside
/// `(lo, hi)`, the extremes found so far: then the search cannot change them, to the bit
/// (`lo.min(v) = lo` and `hi.max(v) = hi` for every `lo < v < hi`; strict, so that no tie and
/// no signed zero could decide a merge). `None` (no bound) is never inside.
#[inline]
fn inside(bounds: Option<(f64, f64)>, lo: f64, hi: f64) -> bool {
    skip_switch(bounds.is_some_and(|(l, h)| lo < l && h < hi))
}

/// The skips as they are: the tests' version switches them off to compare with searching every
/// stretch, and counts them.
#[cfg(not(test))]
#[inline(always)]
fn skip_switch(inside: bool) -> bool {
    inside
}
#[cfg(test)]
use tests::skip_switch;

/// `running.max(abs_max(q))` over the stretch `[a, b]` for the `derivative`-th derivative `q`
/// of the functional `poly` ([`crate::series::SeriesFlow::linear_poly`]), without preparing or
/// searching it where its computed values provably lie strictly inside `(-running, running)`
/// ([`inside`]): they cannot raise the running maximum.
fn abs_max_over(
    flow: &crate::series::SeriesFlow,
    poly: &crate::series::LinearPoly,
    derivative: usize,
    (a, b): (f64, f64),
    (se, eb): (f64, &crate::series::kernel::ErrorBounds),
    running: f64,
) -> f64 {
    // The first stretch of a period (running = 0) is always searched: nothing is inside.
    if running > 0.0
        && inside(
            flow.poly_value_bounds(poly, derivative, a, b),
            -running,
            running,
        )
    {
        return running;
    }
    let probe = flow.prepare_poly(poly, 0.0, derivative, se, eb);
    running.max(abs_max(&probe, a, b))
}

// ---------------------------------------------------------------------------------------------
// The report: one record of a run for every model (the CLI's `--json`, `--out` and text, and
// the Python package's result)
// ---------------------------------------------------------------------------------------------

/// What an SI value converts, in docs/conventions.md's units (rule 4): a time `tau` to seconds,
/// a displacement (`z_k`, `u_k`, `w`, in `y_s`) to mm, a velocity (in `y_s omega`) to m/s, an
/// acceleration (in `g`) to m/s^2 or to % of `g`, the crowd's force on the structure (in `M g`)
/// to N, a person's force of group `k` (0-based, in body weights) to N per person.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SiQuantity {
    /// `t = tau / omega`, s.
    Time,
    /// `y = y_s x`, mm.
    Displacement,
    /// `y' = y_s omega x'`, m/s.
    Velocity,
    /// `y'' = g x''`, m/s^2.
    Acceleration,
    /// `100 x''`, % of `g`.
    PercentG,
    /// `F = M g p`, N.
    StructureForce,
    /// `F_k = m_k g f_k`, N per person of group `k` (0-based).
    PersonForce(usize),
}

/// A model's SI scale as a run's report and tables use it: the conversion of each
/// [`SiQuantity`] (the engineering layer's scale, passed in so that no analysis depends on
/// it), the jumping rate in Hz where the model has one, and the names of its response points
/// (several modes).
pub struct SiInput<'a> {
    /// The SI value of a model value of a quantity.
    pub convert: &'a dyn Fn(SiQuantity, f64) -> f64,
    /// The jumping rate (the forcing's base frequency), Hz.
    pub rate_hz: Option<f64>,
    /// The period of that rate, s, where it is not the run's period (a crowd without a common
    /// period, whose run has windows of `2 pi`).
    pub period_s: Option<f64>,
    /// The response points' names, in the order of [`HybridSummary::points`].
    pub point_names: Vec<String>,
}

/// One group's summary as a report gives it: its exact extremes over the kept periods, the
/// fraction of the kept time it spent in contact, its take-offs per period and its
/// admissibility (flat: `admissible`, `f_ok`, `z_ok`, `f_limit`, `z_limit`).
#[derive(Debug, Clone, Serialize)]
pub struct GroupRecord {
    /// `min f_k` (the most compressive contact force, body weights).
    pub f_min: f64,
    /// `max f_k` (0 if any kept period holds a flight).
    pub f_max: f64,
    /// `min z_k` (the deepest compression).
    pub z_min: f64,
    /// `max z_k` (the highest jump).
    pub z_max: f64,
    /// The fraction of the kept time in contact.
    pub contact_ratio: f64,
    /// Take-offs per kept period.
    pub take_offs_per_period: f64,
    /// `f_min` and `z_min` against the limits.
    #[serde(flatten)]
    pub admissible: AdmissibilityReport,
}

/// One group's summary in SI units.
#[derive(Debug, Clone, Serialize)]
pub struct GroupSi {
    /// `m_k g f_min`, N per person (negative: compression).
    pub f_min_n: f64,
    /// `y_s max z_k`, mm.
    pub z_max_mm: f64,
    /// `y_s min z_k`, mm.
    pub z_min_mm: f64,
}

/// The structure's (or one mode's) summary in SI units.
#[derive(Debug, Clone, Serialize)]
pub struct StructureSi {
    /// `y_s max |w|`, mm.
    pub w_absmax_mm: f64,
    /// `g max |w''|`, m/s^2.
    pub wddot_absmax_m_s2: f64,
    /// `100 max |w''|`, % of `g`.
    pub wddot_absmax_pct_g: f64,
}

/// A response point's summary in SI units (several modes).
#[derive(Debug, Clone, Serialize)]
pub struct PointSi {
    /// The point's name.
    pub name: String,
    /// `y_s max |sum_j psi_j w_j|`, mm.
    pub disp_absmax_mm: f64,
    /// `g max |sum_j psi_j w_j''|`, m/s^2.
    pub acc_absmax_m_s2: f64,
    /// The same in % of `g`.
    pub acc_absmax_pct_g: f64,
}

/// A run's headline numbers in SI units (docs/conventions.md's names): the scale, the rate and
/// the period, the largest `z` and the most compressive force over every group, for a
/// prescribed floor its amplitude and acceleration, then each group's, the structure's, each
/// mode's and each point's.
#[derive(Debug, Clone, Serialize)]
pub struct SiReport {
    /// The static deflection `y_s`, mm.
    pub y_s_mm: f64,
    /// The jumping rate, Hz, where the model has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// The forcing period `T / omega` (of the base rate, for a crowd without a common period), s.
    pub period_s: f64,
    /// `y_s max z` over every group, mm.
    pub z_max_mm: f64,
    /// The floor's amplitude `y_s eta`, mm (a prescribed floor: the paper's model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eta_mm: Option<f64>,
    /// The floor's peak acceleration `eta Omega^2 g`, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u0ddot_absmax_m_s2: Option<f64>,
    /// The same in % of `g`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u0ddot_absmax_pct_g: Option<f64>,
    /// The most compressive contact force per person over every group, N (negative).
    pub f_min_n: f64,
    /// Each group's, group 1 first.
    pub groups: Vec<GroupSi>,
    /// The structure's, for a model with one mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureSi>,
    /// Each mode's, with several modes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<StructureSi>,
    /// Each response point's, with several modes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<PointSi>,
}

/// Everything a run found, as the CLI's `--json` and the Python package's `summary` report it
/// for every model (docs/conventions.md, "simulate --json"): what was run, the kept Poincare
/// points and their period, the regime (with `lambda1` from the periods' exact Jacobians where
/// the run computed them), the exact extremes over every group with their admissibility, each
/// group's, the structure's, and the SI view where the model has one.
#[derive(Debug, Clone, Serialize)]
pub struct Report<P> {
    /// The scenario file the model came from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The scenario's title, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// The model's name ([`Hybrid::name`]).
    pub model: String,
    /// The model's parameters `P`, where given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub params: Option<P>,
    /// The names of the state's components.
    pub state_names: Vec<String>,
    /// The initial state, at the start of the transient.
    pub initial: Vec<f64>,
    /// Periods discarded first.
    pub transient: u64,
    /// Periods kept.
    pub periods: u64,
    /// Dense samples per kept period.
    pub samples_per_period: u32,
    /// The kept Poincare points (the state at the end of each kept period).
    pub poincare: Vec<StateVec>,
    /// Their periodicity (smallest `n <= 64` with every point within the tolerance of the one
    /// `n` later, [`crate::analysis::classify::periodicity`]; 0 for none or a model without a
    /// common period).
    pub period: usize,
    /// The regime label (docs/conventions.md, rule 7).
    pub regime: String,
    /// The regime's description for a text (`period-2 jumping`).
    #[serde(skip)]
    pub regime_description: String,
    /// The largest Lyapunov exponent per period over the kept periods, from their Jacobians,
    /// where the run computed them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda1: Option<f64>,
    /// Its standard error (from blocks of `periods / 10` periods; none with fewer than two).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda1_stderr: Option<f64>,
    /// Events per kept period (groups switching together count once).
    pub events_per_period: f64,
    /// `min f` over every group (exact).
    pub f_min: f64,
    /// `max f` over every group.
    pub f_max: f64,
    /// `min z` over every group.
    pub z_min: f64,
    /// `max z` over every group.
    pub z_max: f64,
    /// The fraction of the kept time in contact, for a model of one group (its group's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_ratio: Option<f64>,
    /// `f_min` and `z_min` over every group against the limits (flat).
    #[serde(flatten)]
    pub admissible: AdmissibilityReport,
    /// The grazing amplitude `eta_g(Omega, gamma)`, for the paper's model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grazing_eta: Option<f64>,
    /// Each group's summary, group 1 first.
    pub groups: Vec<GroupRecord>,
    /// The structure's, for a model with one structural mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureSummary>,
    /// Each mode's, with several modes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<ModePeriodStats>,
    /// Each response point's, with several modes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<PointPeriodStats>,
    /// The SI view, where the model has an SI scale.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si: Option<SiReport>,
    /// The state at the end of the run.
    pub x_end: Vec<f64>,
    /// The forcing period `T` in `tau` (or the window [`WINDOW_WITHOUT_PERIOD`]).
    #[serde(skip)]
    pub forcing_period: f64,
    /// Whether the model has a common period.
    #[serde(skip)]
    pub periodic: bool,
    /// The model has no groups (one surface and a 2-D state: the paper's).
    #[serde(skip)]
    pub single: bool,
}

/// What a run's report says beside the run: the scenario file and title, the model's
/// parameters and the SI scale, where there are any.
pub struct Context<'a, P> {
    /// The scenario file.
    pub scenario: Option<&'a str>,
    /// The scenario's title.
    pub title: Option<&'a str>,
    /// The model's parameters.
    pub params: Option<P>,
    /// The SI scale.
    pub si: Option<&'a SiInput<'a>>,
}

/// The largest Lyapunov exponent per period and its standard error (NaN: none) from each
/// kept period's Jacobian `DP` (row-major, `dim x dim`), by the QR iteration of
/// [`crate::analysis::classify::Exponents`] (`lambda1 = (1/N) sum_k log R_k,11`); `None` where a
/// period has no Jacobian.
pub fn lambda1_of(periods: &[HybridPeriodStats], dim: usize) -> Option<(f64, f64)> {
    use crate::analysis::classify::Exponents;
    use crate::engine::system::Dynamic;
    if periods.is_empty() || periods.iter().any(|p| p.jacobian.is_none()) {
        return None;
    }
    let mut e = Exponents::for_periods(Dynamic(dim), periods.len() as u64);
    for p in periods {
        let j = p.jacobian.as_ref().expect("checked above");
        e.push(&nalgebra::DMatrix::from_row_slice(dim, dim, j));
    }
    Some((e.lambda1(), e.stderr()))
}

impl<P> Report<P> {
    /// The report of a run's summary and records, the one construction behind every model's:
    /// `summary` over the kept periods, its regime `classified` (with `lambda` per period and
    /// its standard error where the run computed the periods' Jacobians), the SI values of the
    /// context's scale.
    fn assemble(
        run: RunFacts<'_>,
        summary: &HybridSummary,
        lambda: Option<(f64, f64)>,
        (period, classified): (usize, crate::analysis::classify::Classified),
        context: Context<'_, P>,
    ) -> Report<P> {
        let g = &summary.groups;
        let over = |f: fn(&GroupSummary) -> f64, pick: fn(f64, f64) -> f64, init: f64| {
            g.iter().map(f).fold(init, pick)
        };
        let f_min = over(|x| x.f_min, f64::min, f64::INFINITY);
        let z_min = over(|x| x.z_min, f64::min, f64::INFINITY);
        let limits = run.config.admissibility;
        let z_max = over(|x| x.z_max, f64::max, f64::NEG_INFINITY);
        let si = context.si.map(|s| {
            let c = s.convert;
            let structure = |w: f64, a: f64| StructureSi {
                w_absmax_mm: c(SiQuantity::Displacement, w),
                wddot_absmax_m_s2: c(SiQuantity::Acceleration, a),
                wddot_absmax_pct_g: c(SiQuantity::PercentG, a),
            };
            let groups: Vec<GroupSi> = g
                .iter()
                .enumerate()
                .map(|(k, x)| GroupSi {
                    f_min_n: c(SiQuantity::PersonForce(k), x.f_min),
                    z_max_mm: c(SiQuantity::Displacement, x.z_max),
                    z_min_mm: c(SiQuantity::Displacement, x.z_min),
                })
                .collect();
            SiReport {
                y_s_mm: c(SiQuantity::Displacement, 1.0),
                rate_hz: s.rate_hz,
                period_s: s
                    .period_s
                    .unwrap_or_else(|| c(SiQuantity::Time, run.period)),
                z_max_mm: c(SiQuantity::Displacement, z_max),
                eta_mm: None,
                u0ddot_absmax_m_s2: None,
                u0ddot_absmax_pct_g: None,
                f_min_n: groups
                    .iter()
                    .map(|x| x.f_min_n)
                    .fold(f64::INFINITY, f64::min),
                groups,
                structure: summary
                    .structure
                    .map(|st| structure(st.w_max_abs, st.wddot_max_abs)),
                modes: summary
                    .modes
                    .iter()
                    .map(|m| structure(m.w_max_abs, m.wddot_max_abs))
                    .collect(),
                points: summary
                    .points
                    .iter()
                    .zip(&s.point_names)
                    .map(|(p, name)| PointSi {
                        name: name.clone(),
                        disp_absmax_mm: c(SiQuantity::Displacement, p.disp_max_abs),
                        acc_absmax_m_s2: c(SiQuantity::Acceleration, p.acc_max_abs),
                        acc_absmax_pct_g: c(SiQuantity::PercentG, p.acc_max_abs),
                    })
                    .collect(),
            }
        });
        Report {
            scenario: context.scenario.map(str::to_string),
            title: context.title.map(str::to_string),
            model: run.model.to_string(),
            params: context.params,
            state_names: run.state_names,
            initial: run.initial.to_vec(),
            transient: run.config.transient,
            periods: run.config.periods,
            samples_per_period: run.config.samples_per_period,
            poincare: run.poincare,
            period,
            regime: classified.label(),
            regime_description: classified.description(),
            lambda1: lambda.map(|l| l.0),
            lambda1_stderr: lambda.map(|l| l.1).filter(|s| s.is_finite()),
            events_per_period: summary.events_per_period,
            f_min,
            f_max: over(|x| x.f_max, f64::max, f64::NEG_INFINITY),
            z_min,
            z_max,
            contact_ratio: match &g[..] {
                [one] => Some(1.0 - one.flight_fraction),
                _ => None,
            },
            admissible: AdmissibilityReport::judge(limits, f_min, z_min),
            grazing_eta: None,
            groups: g
                .iter()
                .map(|x| GroupRecord {
                    f_min: x.f_min,
                    f_max: x.f_max,
                    z_min: x.z_min,
                    z_max: x.z_max,
                    contact_ratio: 1.0 - x.flight_fraction,
                    take_offs_per_period: x.take_offs_per_period,
                    admissible: x.admissible,
                })
                .collect(),
            structure: summary.structure,
            modes: summary.modes.clone(),
            points: summary.points.clone(),
            si,
            x_end: run.x_end,
            forcing_period: run.period,
            periodic: run.periodic,
            single: run.single,
        }
    }
}

/// What [`Report::assemble`] takes of a run besides its summary.
struct RunFacts<'a> {
    model: &'a str,
    state_names: Vec<String>,
    initial: &'a [f64],
    config: &'a RunConfig,
    poincare: Vec<StateVec>,
    x_end: Vec<f64>,
    period: f64,
    periodic: bool,
    single: bool,
}

impl HybridRun {
    /// The run's report ([`Report`]) with its `context`: `lambda1` from the periods' Jacobians
    /// where the run computed them ([`run_with_jacobians`]), the regime so judged.
    pub fn report<P>(&self, context: Context<'_, P>) -> Report<P> {
        let facts = RunFacts {
            model: &self.model,
            state_names: self.state_names.clone(),
            initial: &self.initial,
            config: &self.config,
            poincare: self.poincare.clone(),
            x_end: self.poincare.last().map_or_else(Vec::new, |p| p.to_vec()),
            period: self.period,
            periodic: self.periodic,
            single: self.groups == 1 && self.state_names.len() == 2,
        };
        let lambda = lambda1_of(&self.periods, self.state_names.len()).or(self.lambda1);
        let s = &self.summary;
        // The one classifier of every analysis (docs/conventions.md, rule 7): the periodicity
        // of all the kept Poincare points within the tolerance (Euclidean,
        // [`crate::analysis::classify::periodicity`], as sweeps, maps and the paper's runs
        // judge it), then bobbing, airborne, chaotic (only with `lambda1`), P<n> or
        // long-period.
        let period = if self.periodic {
            crate::analysis::classify::periodicity(&self.poincare, self.config.tolerance)
        } else {
            0
        };
        let (l1, stderr) = lambda.unwrap_or((f64::NAN, f64::NAN));
        let classified = crate::analysis::classify::regime_of(
            s.regime == "bobbing",
            s.regime == "airborne",
            l1,
            stderr,
            period,
        );
        Report::assemble(facts, s, lambda, (period, classified), context)
    }

    /// The run's tables ([`RunTables`]) with `metadata` in each (its `saltus.output` set to
    /// `samples`, `events`, `periods` and `poincare`), the SI columns of `si` after the model's,
    /// the time in seconds of `seconds` after `tau` ([`RunTables::of`]).
    pub fn tables(
        &self,
        si: Option<&SiInput<'_>>,
        seconds: Option<&SiInput<'_>>,
        metadata: &[(String, String)],
    ) -> Result<RunTables> {
        RunTables::of(self, si, seconds, metadata)
    }
}

/// The report of a record that is not a [`HybridRun`] (the paper's model keeps its own, whose
/// report is built here from the same parts): the model's name, state names, initial state,
/// configuration, kept Poincare points, forcing period `T`, summary (one [`GroupSummary`] per
/// group), `lambda1` with its standard error, the regime and the context.
#[allow(clippy::too_many_arguments)]
pub fn report_of<P>(
    model: &str,
    state_names: Vec<String>,
    initial: &[f64],
    config: &RunConfig,
    poincare: Vec<StateVec>,
    period: f64,
    summary: &HybridSummary,
    lambda: Option<(f64, f64)>,
    classified: crate::analysis::classify::Classified,
    context: Context<'_, P>,
) -> Report<P> {
    let x_end = poincare.last().map_or_else(Vec::new, |p| p.to_vec());
    let single = summary.groups.len() == 1 && state_names.len() == 2;
    let facts = RunFacts {
        model,
        state_names,
        initial,
        config,
        poincare,
        x_end,
        period,
        periodic: true,
        single,
    };
    Report::assemble(
        facts,
        summary,
        lambda,
        (summary.period, classified),
        context,
    )
}

/// The SI columns of a model column named by docs/conventions.md: a state component by its
/// position (even: a displacement in mm, odd: a velocity in m/s), an extra quantity by its name
/// (`...ddot` and a point's `acc<i>`: an acceleration in m/s^2 and in % of `g`; `crowd_force`,
/// `crowd_force<j>`: the structure's force in N; `f`, `f<k>`: a person's force of its group in N;
/// anything else, `u0`, `u1`, `w<j>`: a displacement in mm). Returns `(name, quantity)` pairs.
fn si_columns(name: &str, state_index: Option<usize>, groups: usize) -> Vec<(String, SiQuantity)> {
    let one = |suffix: &str, q: SiQuantity| vec![(format!("{name}_{suffix}"), q)];
    if let Some(i) = state_index {
        return if i % 2 == 0 {
            one("mm", SiQuantity::Displacement)
        } else {
            one("m_s", SiQuantity::Velocity)
        };
    }
    let base = name.trim_end_matches(|c: char| c.is_ascii_digit());
    if name.ends_with("ddot") || base == "acc" {
        return vec![
            (format!("{name}_m_s2"), SiQuantity::Acceleration),
            (format!("{name}_pct_g"), SiQuantity::PercentG),
        ];
    }
    if base == "crowd_force" {
        return one("n", SiQuantity::StructureForce);
    }
    if base == "f" {
        let k = match &name[1..] {
            "" => Some(0),
            d => d
                .parse::<usize>()
                .ok()
                .filter(|k| (1..=groups).contains(k))
                .map(|k| k - 1),
        };
        if let Some(k) = k {
            return one("n", SiQuantity::PersonForce(k));
        }
    }
    one("mm", SiQuantity::Displacement)
}

/// A run's records as tables, the same columns for every model (docs/conventions.md, "What
/// each output holds").
#[derive(Debug, Clone)]
pub struct RunTables {
    /// One row per dense sample: `tau` (then `t_s` with a scale for `seconds`), `cycles`, the
    /// state, the extras, `mode`; with an SI scale `t_s` (unless already there) and each
    /// column's SI columns.
    pub samples: crate::table::Table,
    /// One row per take-off or touch-down: `tau`, (`t_s`), `cycles`, `group` (from 1), `kind`,
    /// the state; with an SI scale `t_s` (unless already there) and the SI state.
    pub events: crate::table::Table,
    /// One row per kept period: `index`, each group's `f_min`, `f_max`, `z_min`, `z_max`,
    /// `contact_time`, `flight_time`, `contacts`, `flights`, `take_offs`, `touch_downs`
    /// (prefixed `group<k>_` with several groups), `events_per_period` (the period's switching
    /// times), `log_det`, and the structure's `w_absmax`, `wddot_absmax` (each mode's
    /// `w<j>_absmax`, `w<j>ddot_absmax` and each point's `acc<i>_absmax` with several modes).
    pub periods: crate::table::Table,
    /// One row per kept period: `index`, `tau` (`tau0 + index T`), the state there.
    pub poincare: crate::table::Table,
}

/// `metadata` with its `saltus.output` set to `output`.
fn with_output(metadata: &[(String, String)], output: &str) -> Vec<(String, String)> {
    let mut m = metadata.to_vec();
    match m.iter_mut().find(|(k, _)| k == "saltus.output") {
        Some(kv) => kv.1 = output.to_string(),
        None => m.insert(0, ("saltus.output".into(), output.into())),
    }
    m
}

impl RunTables {
    /// The tables of `run` (see [`RunTables`]), `metadata` in each with its `saltus.output`
    /// set to the table's name; the SI columns from `si` after the model's; with `seconds` the
    /// time in seconds `t_s` of that scale right after `tau` (a scenario's Python tables),
    /// and then not again among the SI columns.
    pub fn of(
        run: &HybridRun,
        si: Option<&SiInput<'_>>,
        seconds: Option<&SiInput<'_>>,
        metadata: &[(String, String)],
    ) -> Result<RunTables> {
        Ok(RunTables {
            samples: samples_table(run, si, seconds, with_output(metadata, "samples"))?,
            events: events_table(run, si, seconds, with_output(metadata, "events"))?,
            periods: periods_table(run, with_output(metadata, "periods"))?,
            poincare: poincare_table(run, with_output(metadata, "poincare"))?,
        })
    }
}

/// The samples of [`RunTables`].
pub fn samples_table(
    run: &HybridRun,
    si: Option<&SiInput<'_>>,
    seconds: Option<&SiInput<'_>>,
    metadata: Vec<(String, String)>,
) -> Result<crate::table::Table> {
    let s = &run.samples;
    let seconds_after_tau = seconds.is_some();
    let seconds = seconds.map(|si| si.convert);
    let mut t = crate::table::Table::new(metadata);
    t.push("tau", s.iter().map(|x| x.tau).collect::<Vec<f64>>())?;
    if let Some(c) = seconds {
        t.push(
            "t_s",
            s.iter()
                .map(|x| c(SiQuantity::Time, x.tau))
                .collect::<Vec<f64>>(),
        )?;
    }
    t.push("cycles", s.iter().map(|x| x.cycles).collect::<Vec<f64>>())?;
    let d = run.state_names.len();
    for (i, n) in run.state_names.iter().enumerate() {
        t.push(n, s.iter().map(|x| x.x[i]).collect::<Vec<f64>>())?;
    }
    for (i, n) in run.extra_names.iter().enumerate() {
        t.push(n, s.iter().map(|x| x.extras[i]).collect::<Vec<f64>>())?;
    }
    t.push("mode", s.iter().map(|x| x.mode).collect::<Vec<u64>>())?;
    if let Some(si) = si {
        let extras = run.extra_names.iter().map(|n| (n, None));
        push_si_columns(
            &mut t,
            si,
            seconds_after_tau,
            run,
            (s.len(), |r| s[r].tau),
            extras,
            |r, j| if j < d { s[r].x[j] } else { s[r].extras[j - d] },
        )?;
    }
    Ok(t)
}

/// The SI columns of a table of `rows.0` rows at the times `rows.1(r)`: `t_s` (unless the table
/// has it after `tau`), then the SI view ([`si_columns`]) of each state component and of each
/// of `extras`, in that order, `value(r, j)` being the `j`-th of them at row `r`.
fn push_si_columns<'n>(
    t: &mut crate::table::Table,
    si: &SiInput<'_>,
    seconds_after_tau: bool,
    run: &'n HybridRun,
    rows: (usize, impl Fn(usize) -> f64),
    extras: impl Iterator<Item = (&'n String, Option<usize>)>,
    value: impl Fn(usize, usize) -> f64,
) -> Result<()> {
    let c = si.convert;
    let (n, tau) = rows;
    if !seconds_after_tau {
        t.push(
            "t_s",
            (0..n)
                .map(|r| c(SiQuantity::Time, tau(r)))
                .collect::<Vec<f64>>(),
        )?;
    }
    let names = run
        .state_names
        .iter()
        .enumerate()
        .map(|(i, n)| (n, Some(i)));
    for (j, (name, index)) in names.chain(extras).enumerate() {
        for (col, q) in si_columns(name, index, run.groups) {
            t.push(
                &col,
                (0..n).map(|r| c(q, value(r, j))).collect::<Vec<f64>>(),
            )?;
        }
    }
    Ok(())
}

/// The events of [`RunTables`].
pub fn events_table(
    run: &HybridRun,
    si: Option<&SiInput<'_>>,
    seconds: Option<&SiInput<'_>>,
    metadata: Vec<(String, String)>,
) -> Result<crate::table::Table> {
    let seconds_after_tau = seconds.is_some();
    let ev = &run.events;
    let mut t = crate::table::Table::new(metadata);
    t.push("tau", ev.iter().map(|e| e.tau).collect::<Vec<f64>>())?;
    if let Some(s) = seconds {
        t.push(
            "t_s",
            ev.iter()
                .map(|e| (s.convert)(SiQuantity::Time, e.tau))
                .collect::<Vec<f64>>(),
        )?;
    }
    t.push(
        "cycles",
        ev.iter()
            .map(|e| (e.tau - run.tau0) / run.period)
            .collect::<Vec<f64>>(),
    )?;
    t.push(
        "group",
        ev.iter().map(|e| e.group as u64 + 1).collect::<Vec<u64>>(),
    )?;
    let mut kind = crate::table::Labels::default();
    for e in ev {
        kind.push(e.kind.name());
    }
    t.push("kind", kind)?;
    for (i, n) in run.state_names.iter().enumerate() {
        t.push(n, ev.iter().map(|e| e.x[i]).collect::<Vec<f64>>())?;
    }
    if let Some(si) = si {
        push_si_columns(
            &mut t,
            si,
            seconds_after_tau,
            run,
            (ev.len(), |r| ev[r].tau),
            std::iter::empty(),
            |r, j| ev[r].x[j],
        )?;
    }
    Ok(t)
}

/// The periods of [`RunTables`].
pub fn periods_table(
    run: &HybridRun,
    metadata: Vec<(String, String)>,
) -> Result<crate::table::Table> {
    let pp = &run.periods;
    let mut t = crate::table::Table::new(metadata);
    t.push("index", pp.iter().map(|p| p.index).collect::<Vec<u64>>())?;
    for k in 0..run.groups {
        let name = |n: &str| {
            if run.groups == 1 {
                n.to_string()
            } else {
                format!("group{}_{n}", k + 1)
            }
        };
        let f = |g: fn(&GroupPeriodStats) -> f64| {
            pp.iter().map(|p| g(&p.groups[k])).collect::<Vec<f64>>()
        };
        let n = |g: fn(&GroupPeriodStats) -> u32| {
            pp.iter()
                .map(|p| u64::from(g(&p.groups[k])))
                .collect::<Vec<u64>>()
        };
        t.push(&name("f_min"), f(|g| g.f_min))?;
        t.push(&name("f_max"), f(|g| g.f_max))?;
        t.push(&name("z_min"), f(|g| g.z_min))?;
        t.push(&name("z_max"), f(|g| g.z_max))?;
        t.push(&name("contact_time"), f(|g| g.contact_time))?;
        t.push(&name("flight_time"), f(|g| g.flight_time))?;
        t.push(&name("contacts"), n(|g| g.contacts))?;
        t.push(&name("flights"), n(|g| g.flights))?;
        t.push(&name("take_offs"), n(|g| g.take_offs))?;
        t.push(&name("touch_downs"), n(|g| g.touch_downs))?;
    }
    t.push(
        "events_per_period",
        pp.iter().map(|p| u64::from(p.events)).collect::<Vec<u64>>(),
    )?;
    t.push(
        "log_det",
        pp.iter().map(|p| p.log_det).collect::<Vec<f64>>(),
    )?;
    if !pp.is_empty() && pp.iter().all(|p| p.structure.is_some()) {
        let s = |g: fn(&StructurePeriodStats) -> f64| {
            pp.iter()
                .filter_map(|p| p.structure.as_ref().map(g))
                .collect::<Vec<f64>>()
        };
        t.push("w_absmax", s(|x| x.w_max_abs))?;
        t.push("wddot_absmax", s(|x| x.wddot_max_abs))?;
    }
    let modes = pp.first().map_or(0, |p| p.modes.len());
    for j in 0..modes {
        let m = |g: fn(&ModePeriodStats) -> f64| {
            pp.iter().map(|p| g(&p.modes[j])).collect::<Vec<f64>>()
        };
        t.push(&format!("w{}_absmax", j + 1), m(|x| x.w_max_abs))?;
        t.push(&format!("w{}ddot_absmax", j + 1), m(|x| x.wddot_max_abs))?;
    }
    let points = pp.first().map_or(0, |p| p.points.len());
    for i in 0..points {
        t.push(
            &format!("acc{}_absmax", i + 1),
            pp.iter()
                .map(|p| p.points[i].acc_max_abs)
                .collect::<Vec<f64>>(),
        )?;
    }
    Ok(t)
}

/// The Poincare points of [`RunTables`].
pub fn poincare_table(
    run: &HybridRun,
    metadata: Vec<(String, String)>,
) -> Result<crate::table::Table> {
    let pp = &run.periods;
    let mut t = crate::table::Table::new(metadata);
    t.push("index", pp.iter().map(|p| p.index).collect::<Vec<u64>>())?;
    t.push(
        "tau",
        pp.iter()
            .map(|p| run.tau0 + p.index as f64 * run.period)
            .collect::<Vec<f64>>(),
    )?;
    for (i, n) in run.state_names.iter().enumerate() {
        t.push(n, run.poincare.iter().map(|x| x[i]).collect::<Vec<f64>>())?;
    }
    Ok(t)
}

#[cfg(test)]
pub(crate) mod tests;
