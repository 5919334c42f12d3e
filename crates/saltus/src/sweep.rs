//! Brute-force bifurcation sweeps of one parameter, with continued initial conditions.
//!
//! As in the paper, value `k + 1` starts from the last Poincare point of value `k`, discards
//! `transient` periods and keeps `keep`. Sweeping up and then down (`Direction::Both`) exposes
//! hysteresis and coexisting attractors. The two directions are independent and run in parallel;
//! each is sequential, so results do not depend on the number of threads.

use crate::error::{Error, Result, check};
use crate::events::Event;
use crate::flow::PhaseFlow;
use crate::model::{Admissibility, Params, State};
use crate::poincare::{PoincarePoint, periodicity};
use crate::propagate::{Observer, Propagator};
use crate::simulate::{AdmissibilityReport, Extremes, RunConfig, segment_extremes};
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// Most parameter values of one sweep direction.
pub const MAX_STEPS: usize = 10_000_000;

/// The swept parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepParam {
    /// Damping ratio `gamma`.
    Gamma,
    /// Frequency ratio `Omega`.
    Omega,
    /// Floor amplitude `eta`.
    Eta,
}

impl SweepParam {
    /// The parameter's name.
    pub fn name(self) -> &'static str {
        match self {
            SweepParam::Gamma => "gamma",
            SweepParam::Omega => "omega",
            SweepParam::Eta => "eta",
        }
    }

    /// The closed domain `[lo, hi]` of the parameter ([`Params::new`]): `gamma` in `[0, 1e6]`,
    /// `Omega` in `[1e-6, 1e6]`, `eta` in `[0, 1e6]`.
    pub fn domain(self) -> (f64, f64) {
        match self {
            SweepParam::Gamma => (0.0, 1e6),
            SweepParam::Omega => (1e-6, 1e6),
            SweepParam::Eta => (0.0, 1e6),
        }
    }

    /// `base` with this parameter set to `value` (validated).
    pub fn apply(self, base: Params, value: f64) -> Result<Params> {
        let mut p = base;
        match self {
            SweepParam::Gamma => p.gamma = value,
            SweepParam::Omega => p.omega = value,
            SweepParam::Eta => p.eta = value,
        }
        p.validated()
    }
}

/// Which way to sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// From `from` to `to`.
    Up,
    /// From `to` back to `from`.
    Down,
    /// Up, and (independently, in parallel) down.
    Both,
}

/// The regime of one parameter value: the classification of [`crate::lyapunov::classify`]
/// (bobbing, airborne, P-n jumping, chaotic when the largest Lyapunov exponent exceeds the
/// threshold, long-period).
pub type Regime = crate::lyapunov::Classified;

/// What a sweep computes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// The swept parameter.
    pub param: SweepParam,
    /// First value.
    pub from: f64,
    /// Last value (`from < to`).
    pub to: f64,
    /// Number of values, both ends included (at least 2).
    pub steps: usize,
    /// Direction.
    pub direction: Direction,
    /// The other parameters (the swept one is overwritten).
    pub base: Params,
    /// Periods discarded at each value.
    pub transient: u64,
    /// Periods kept at each value.
    pub keep: u64,
    /// Admissibility limits.
    pub admissibility: Admissibility,
    /// Periodicity tolerance.
    pub tolerance: f64,
}

impl SweepConfig {
    /// Checks the range and sizes.
    pub fn validate(&self) -> Result<()> {
        check("from", self.from, |_| true, "")?;
        check("to", self.to, |_| true, "")?;
        if self.to <= self.from {
            return Err(Error::InvalidParameter {
                name: "to",
                value: self.to,
                requirement: "must be greater than --from",
            });
        }
        if self.steps < 2 {
            return Err(Error::InvalidParameter {
                name: "steps",
                value: self.steps as f64,
                requirement: "must be at least 2 (both ends are included)",
            });
        }
        if self.steps > MAX_STEPS {
            return Err(Error::TooLarge {
                what: "steps",
                requested: self.steps as u64,
                limit: MAX_STEPS as u64,
            });
        }
        self.param.apply(self.base, self.from)?;
        self.param.apply(self.base, self.to)?;
        self.run_config().validate()
    }

    /// The parameter values, in increasing order: `from + k (to - from) / (steps - 1)`.
    pub fn values(&self) -> Vec<f64> {
        (0..self.steps)
            .map(|k| crate::regime::grid_value((self.from, self.to, self.steps), k))
            .collect()
    }

    fn run_config(&self) -> RunConfig {
        RunConfig::poincare_only(
            self.transient,
            self.keep,
            self.admissibility,
            self.tolerance,
        )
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
}

/// A change of regime label between two neighbouring values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Direction of the sweep that saw it.
    pub direction: Direction,
    /// Label before (in the sweep's order).
    pub from: String,
    /// Label after.
    pub to: String,
    /// The two values that bracket it, in increasing order.
    pub between: [f64; 2],
}

/// A whole sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Configuration.
    pub config: SweepConfig,
    /// The upward sweep, in increasing order of the value (if run).
    pub up: Vec<SweepPoint>,
    /// The downward sweep, in decreasing order of the value (if run).
    pub down: Vec<SweepPoint>,
    /// Label changes along each direction.
    pub transitions: Vec<Transition>,
}

/// Records the segments and events of the kept periods of one value.
#[derive(Default)]
struct KeptLog {
    segments: Vec<(PhaseFlow, f64, f64)>,
    history: crate::lyapunov::History,
}

impl Observer for KeptLog {
    fn segment(&mut self, flow: &PhaseFlow, a: f64, b: f64) {
        self.segments.push((*flow, a, b));
        self.history.segment(flow.phase(), a, b);
    }
    fn event(&mut self, _event: &Event) {
        self.history.events += 1;
    }
}

/// Runs one direction over `values` (in the order given), continuing initial conditions.
/// `tick` is called after each value (for progress bars).
///
/// The flow of each value (its transient and kept periods) must follow the previous one, but
/// the exact extremes of its kept periods need only the recorded segments: they are computed by
/// tasks on the other threads while the flow moves on, and put in place by index, so the result
/// does not depend on the number of threads.
pub fn sweep_values(
    config: &SweepConfig,
    values: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>> {
    config.run_config().validate()?;
    let params: Vec<Params> = values
        .iter()
        .map(|&v| config.param.apply(config.base, v))
        .collect::<Result<_>>()?;
    let extremes: Vec<Mutex<Extremes>> =
        params.iter().map(|_| Mutex::new(Extremes::EMPTY)).collect();
    let mut partial = Vec::with_capacity(params.len());
    rayon::scope(|scope| {
        let mut start = State::at_rest(0.0);
        for (k, p) in params.iter().enumerate() {
            let period = p.period();
            let mut prop = Propagator::new(*p, start);
            for n in 1..=config.transient {
                prop.advance(n as f64 * period, &mut ());
            }
            let mut log = KeptLog::default();
            log.history.periods = config.keep;
            let mut poincare = Vec::with_capacity(config.keep as usize);
            let mut lambda = crate::lyapunov::Lambda1::for_periods(config.keep);
            for n in config.transient + 1..=config.transient + config.keep {
                let adv = prop.advance(n as f64 * period, &mut log);
                lambda.push(&adv.jacobian);
                let s = prop.state();
                poincare.push(PoincarePoint {
                    tau: s.tau,
                    z: s.z,
                    zdot: s.zdot,
                });
            }
            let last = prop.state();
            start = State {
                tau: 0.0,
                z: last.z,
                zdot: last.zdot,
            };
            let slot = &extremes[k];
            let segments = std::mem::take(&mut log.segments);
            scope.spawn(move |_| {
                let e = segments.iter().fold(Extremes::EMPTY, |e, (f, a, b)| {
                    e.merge(segment_extremes(f, *a, *b))
                });
                *slot.lock().expect("no panics while holding it") = e;
            });
            partial.push((poincare, log.history, lambda.per_period(), lambda.stderr()));
            tick();
        }
    });
    let points = values
        .iter()
        .zip(partial)
        .zip(extremes)
        .map(|((&value, (poincare, history, lambda1, stderr)), e)| {
            let e = e.into_inner().expect("no panics while holding it");
            let period = periodicity(&poincare, config.tolerance);
            let events_per_period = history.events_per_period();
            let regime = crate::lyapunov::classify(&history, lambda1, stderr, period);
            SweepPoint {
                value,
                poincare: poincare.iter().map(|p| p.xy()).collect(),
                period,
                regime,
                f_min: e.f_min,
                f_max: e.f_max,
                z_max: e.z_max,
                z_min: e.z_min,
                events_per_period,
                lambda1,
                admissible: AdmissibilityReport::judge(config.admissibility, e.f_min, e.z_min),
            }
        })
        .collect();
    Ok(points)
}

/// Runs a sweep. The up and down directions of [`Direction::Both`] run in parallel.
pub fn sweep(config: &SweepConfig, tick: &(dyn Fn() + Sync)) -> Result<Sweep> {
    config.validate()?;
    let values = config.values();
    let mut reversed = values.clone();
    reversed.reverse();
    let (up, down) = match config.direction {
        Direction::Up => (sweep_values(config, &values, tick)?, Vec::new()),
        Direction::Down => (Vec::new(), sweep_values(config, &reversed, tick)?),
        Direction::Both => {
            let (u, d) = rayon::join(
                || sweep_values(config, &values, tick),
                || sweep_values(config, &reversed, tick),
            );
            (u?, d?)
        }
    };
    let mut transitions = transitions_of(Direction::Up, &up);
    transitions.extend(transitions_of(Direction::Down, &down));
    Ok(Sweep {
        config: *config,
        up,
        down,
        transitions,
    })
}

/// The label changes along one direction's points.
pub fn transitions_of(direction: Direction, points: &[SweepPoint]) -> Vec<Transition> {
    points
        .windows(2)
        .filter(|w| w[0].regime != w[1].regime)
        .map(|w| {
            let (a, b) = (w[0].value, w[1].value);
            Transition {
                direction,
                from: w[0].regime.label(),
                to: w[1].regime.label(),
                between: [a.min(b), a.max(b)],
            }
        })
        .collect()
}
