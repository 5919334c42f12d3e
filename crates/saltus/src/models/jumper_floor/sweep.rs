//! The paper's sweeps as it reports them: one parameter of [`JumperFloor`] (`gamma`, `Omega`
//! or `eta`) over a range, with the exact extremes of `z` and `f` and the admissibility of
//! every value, built from the generic sweep of [`crate::analysis::sweep`] (directions in
//! parallel, continued initial conditions, the fixed or the automatic transient).
//!
//! As in the paper, value `k + 1` starts from the last Poincare point of value `k`, discards
//! `transient` periods and keeps `keep`; the first value starts at rest, `(z, z') = (-1, 0)`.

use crate::analysis::classify::{Record, RunSpec};
use crate::analysis::simulate::Admissibility;
use crate::analysis::simulate::AdmissibilityReport;
use crate::analysis::sweep::{SweepValue, sweep_validated};
use crate::engine::watch::Watch;
use crate::error::Result;
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_floor::model::Params;
use serde::{Deserialize, Serialize};

pub use crate::analysis::grid::MAX_STEPS;
pub use crate::analysis::sweep::{
    AutoTransient, DEFAULT_AUTO_CAP, Direction, TransientEnd, Transition,
};
pub use crate::models::jumper_floor::model::SweepParam;

/// The regime of one parameter value: the label of [`crate::analysis::classify::regime_of`]
/// (bobbing, airborne, P-n jumping, chaotic when the largest Lyapunov exponent exceeds the
/// threshold, long-period).
pub type Regime = crate::analysis::classify::Classified;

/// What a sweep computes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// The swept parameter.
    pub param: SweepParam,
    /// First value (`start` in every record, as in docs/conventions.md; `from` read too).
    #[serde(rename = "start", alias = "from")]
    pub from: f64,
    /// Last value (`from < to`; `stop` in every record, `to` read too).
    #[serde(rename = "stop", alias = "to")]
    pub to: f64,
    /// Number of values, both ends included (at least 2).
    pub steps: usize,
    /// Direction.
    pub direction: Direction,
    /// The other parameters (the swept one is overwritten).
    pub base: Params,
    /// Periods discarded at each value.
    pub transient: u64,
    /// Periods kept at each value (`periods` in every record, `keep` read too).
    #[serde(rename = "periods", alias = "keep")]
    pub keep: u64,
    /// Admissibility limits.
    pub admissibility: Admissibility,
    /// Periodicity tolerance.
    pub tolerance: f64,
}

impl SweepConfig {
    /// The paper's sweep of `param` over `steps` values from `from` to `to` with the other
    /// parameters `base`, in `direction`: 200 periods discarded and 100 kept at each value, the
    /// default admissibility limits, periodicity to `1e-6`.
    pub fn paper(
        param: SweepParam,
        base: Params,
        (from, to, steps): (f64, f64, usize),
        direction: Direction,
    ) -> SweepConfig {
        SweepConfig {
            param,
            from,
            to,
            steps,
            direction,
            base,
            transient: 200,
            keep: 100,
            admissibility: Admissibility::default(),
            tolerance: 1e-6,
        }
    }

    /// Checks the range and sizes: `from < to`, `2 <= steps <= MAX_STEPS`, the parameters at
    /// both ends, at least one kept period, the limits and the tolerance.
    pub fn validate(&self) -> Result<()> {
        crate::error::check_range(self.from, self.to)?;
        crate::error::check_count(
            "steps",
            self.steps as u64,
            2,
            "must be at least 2 (both ends are included)",
            MAX_STEPS as u64,
        )?;
        self.param.apply(self.base, self.from)?;
        self.param.apply(self.base, self.to)?;
        crate::analysis::simulate::RunConfig::poincare_only(
            self.transient,
            self.keep,
            self.admissibility,
            self.tolerance,
        )
        .validate()
    }

    /// [`SweepConfig::validate`], and the automatic transient's cap if there is one
    /// ([`AutoTransient::validate`]).
    pub fn validate_with(&self, auto: Option<AutoTransient>) -> Result<()> {
        self.validate()?;
        auto.map_or(Ok(()), |a| a.validate(self.transient))
    }

    /// The parameter values, in increasing order: `from + k (to - from) / (steps - 1)`.
    pub fn values(&self) -> Vec<f64> {
        (0..self.steps)
            .map(|k| crate::analysis::grid::grid_value((self.from, self.to, self.steps), k))
            .collect()
    }

    /// The generic sweep of these values ([`crate::analysis::sweep::SweepConfig`]): from rest,
    /// no samples, the exact extremes judged against [`SweepConfig::admissibility`].
    pub fn generic(&self, auto: Option<AutoTransient>) -> crate::analysis::sweep::SweepConfig {
        crate::analysis::sweep::SweepConfig {
            param: self.param.name().to_string(),
            values: self.values(),
            direction: self.direction,
            run: RunSpec {
                transient: self.transient,
                keep: self.keep,
                tolerance: self.tolerance,
                samples_per_period: 0,
            },
            record: Record::exact(self.admissibility),
            auto,
            start: None,
        }
    }
}

/// The result at one parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// The parameter value.
    pub value: f64,
    /// The kept Poincare points `[z, z']`.
    pub poincare: Vec<[f64; 2]>,
    /// Periodicity (0 for none up to 64).
    pub period: usize,
    /// Regime.
    pub regime: Regime,
    /// `min f` over the kept periods.
    pub f_min: f64,
    /// `max f` over the kept periods.
    pub f_max: f64,
    /// `max z` over the kept periods (the jump height).
    pub z_max: f64,
    /// `min z` over the kept periods.
    pub z_min: f64,
    /// Events per kept period.
    pub events_per_period: f64,
    /// Largest Lyapunov exponent per forcing period over the kept periods.
    pub lambda1: f64,
    /// Admissibility.
    pub admissible: AdmissibilityReport,
    /// Periods discarded before the kept ones: [`SweepConfig::transient`], or with an
    /// [`AutoTransient`] the periods it ran to (at most its cap).
    #[serde(default)]
    pub transient_used: u64,
    /// False only where an automatic transient reached its cap unsettled (the label may then be
    /// that of a transient). True after a fixed transient, which is not checked.
    #[serde(default = "settled_default")]
    pub settled: bool,
    /// How the transient ended.
    #[serde(default = "transient_end_default")]
    pub transient_end: TransientEnd,
}

fn settled_default() -> bool {
    true
}

fn transient_end_default() -> TransientEnd {
    TransientEnd::Fixed
}

impl SweepPoint {
    /// The paper's record of one value of a generic sweep of [`JumperFloor`] that recorded the
    /// extremes and their admissibility ([`Record::exact`]).
    pub fn of_generic(v: &SweepValue) -> SweepPoint {
        let k = &v.kept;
        let e = k.extremes[0];
        SweepPoint {
            value: v.value,
            poincare: k.poincare.iter().map(|p| [p[0], p[1]]).collect(),
            period: k.period,
            regime: k.regime,
            f_min: e.f_min,
            f_max: e.f_max,
            z_max: e.z_max,
            z_min: e.z_min,
            events_per_period: k.history.events_per_period(),
            lambda1: k.exponents[0],
            admissible: k.admissible[0],
            transient_used: v.transient_used,
            settled: v.settled(),
            transient_end: v.transient_end,
        }
    }
}

/// A whole sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Configuration.
    pub config: SweepConfig,
    /// The automatic transient, if one was used ([`sweep_with`]).
    #[serde(default)]
    pub auto_transient: Option<AutoTransient>,
    /// The upward sweep, in increasing order of the value (if run).
    pub up: Vec<SweepPoint>,
    /// The downward sweep, in decreasing order of the value (if run).
    pub down: Vec<SweepPoint>,
    /// Label changes along each direction.
    pub transitions: Vec<Transition>,
}

impl Sweep {
    /// The paper's record of the generic sweep `s` of `config` ([`SweepConfig::generic`]).
    pub fn of_generic(
        config: &SweepConfig,
        auto: Option<AutoTransient>,
        s: crate::analysis::sweep::Sweep,
    ) -> Sweep {
        Sweep {
            config: *config,
            auto_transient: auto,
            up: s.up.iter().map(SweepPoint::of_generic).collect(),
            down: s.down.iter().map(SweepPoint::of_generic).collect(),
            transitions: s.transitions,
        }
    }

    /// The sweep as a table, one row per kept Poincare point: `direction` (`up`, `down`),
    /// swept parameter's value in a column named by it (`gamma`, `omega` or `eta`), `k` (the
    /// point's index), the point `z`, `zdot`, then the value's `period`, `regime`, `f_min`,
    /// `f_max`, `z_max`, `f_ok` (`f_min >= f_limit`), `z_ok` (`z_min >= z_limit`),
    /// `transient_used`, `settled` and `transient_end`. Metadata: the configuration and the
    /// automatic transient ([`crate::table::run_metadata`]).
    pub fn table(&self) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table};
        let rows: usize = self
            .up
            .iter()
            .chain(&self.down)
            .map(|p| p.poincare.len())
            .sum();
        let f = || Vec::<f64>::with_capacity(rows);
        let n = || Vec::<u64>::with_capacity(rows);
        let b = || Vec::<bool>::with_capacity(rows);
        let (mut direction, mut regime, mut end) =
            (Labels::default(), Labels::default(), Labels::default());
        let (mut value, mut z, mut zdot, mut f_min, mut f_max, mut z_max) =
            (f(), f(), f(), f(), f(), f());
        let (mut k, mut period, mut used) = (n(), n(), n());
        let (mut force_ok, mut compression_ok, mut settled) = (b(), b(), b());
        for (d, points) in [("up", &self.up), ("down", &self.down)] {
            for p in points {
                let label = p.regime.label();
                for (i, q) in p.poincare.iter().enumerate() {
                    direction.push(d);
                    value.push(p.value);
                    k.push(i as u64);
                    z.push(q[0]);
                    zdot.push(q[1]);
                    period.push(p.period as u64);
                    regime.push(&label);
                    f_min.push(p.f_min);
                    f_max.push(p.f_max);
                    z_max.push(p.z_max);
                    force_ok.push(p.admissible.force_ok);
                    compression_ok.push(p.admissible.compression_ok);
                    used.push(p.transient_used);
                    settled.push(p.settled);
                    end.push(p.transient_end.name());
                }
            }
        }
        Table::new(metadata(&self.config, self.auto_transient))
            .with("direction", direction)?
            .with(self.config.param.name(), value)?
            .with("k", k)?
            .with("z", z)?
            .with("zdot", zdot)?
            .with("period", period)?
            .with("regime", regime)?
            .with("f_min", f_min)?
            .with("f_max", f_max)?
            .with("z_max", z_max)?
            .with("f_ok", force_ok)?
            .with("z_ok", compression_ok)?
            .with("transient_used", used)?
            .with("settled", settled)?
            .with("transient_end", end)
    }
}

/// The metadata of a sweep's table ([`crate::table::run_metadata`]): the configuration and the
/// automatic transient.
pub fn metadata(config: &SweepConfig, auto: Option<AutoTransient>) -> Vec<(String, String)> {
    #[derive(Serialize)]
    struct Meta<'a> {
        #[serde(flatten)]
        config: &'a SweepConfig,
        /// The automatic transient's cap (null: the fixed transient), as a scenario's sweep.
        transient_cap: Option<u64>,
    }
    crate::table::run_metadata(
        "sweep",
        &Meta {
            config,
            transient_cap: auto.map(|a| a.cap),
        },
    )
}

/// Runs a sweep with the fixed transient. The up and down directions of [`Direction::Both`] run
/// in parallel.
pub fn sweep(config: &SweepConfig, watch: &dyn Watch) -> Result<Sweep> {
    sweep_with(config, None, watch)
}

/// Runs a sweep with the fixed transient or, given `auto`, an automatic one
/// ([`AutoTransient`]), through the generic sweep ([`SweepConfig::generic`]). The up and down
/// directions of [`Direction::Both`] run in parallel. `watch` ticks after each value (for
/// progress bars).
pub fn sweep_with(
    config: &SweepConfig,
    auto: Option<AutoTransient>,
    watch: &dyn Watch,
) -> Result<Sweep> {
    let (_, _, s) = sweep_generic(config, auto, watch)?;
    Ok(Sweep::of_generic(config, auto, s))
}

/// The sweep of [`sweep_with`] as the generic record ([`crate::analysis::sweep::Sweep`], whose
/// [`crate::analysis::sweep::Sweep::report`] every model shares), with the model at the first
/// value and the generic configuration it ran.
pub fn sweep_generic(
    config: &SweepConfig,
    auto: Option<AutoTransient>,
    watch: &dyn Watch,
) -> Result<(
    JumperFloor,
    crate::analysis::sweep::SweepConfig,
    crate::analysis::sweep::Sweep,
)> {
    config.validate_with(auto)?;
    // The model at the first value: the base itself may be invalid where the swept parameter
    // replaces the invalid value.
    let sys = JumperFloor::new(config.param.apply(config.base, config.from)?)?;
    // The paper's runs allow one kept period (RunConfig::validate), the generic RunSpec two:
    // checked above by the paper's rules.
    let cfg = config.generic(auto);
    let s = sweep_validated(&sys, &cfg, None, watch)?;
    Ok((sys, cfg, s))
}
