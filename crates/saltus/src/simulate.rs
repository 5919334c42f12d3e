//! A simulation run: transient, kept periods, event log, Poincare points, per-period statistics
//! and dense samples, all from the closed form.

use crate::error::{Error, Result};
use crate::events::{Event, EventKind, Probe, sign_changes};
use crate::flow::{Mat2, PhaseFlow, det};
use crate::model::h_functional;
use crate::model::{Admissibility, Params, Phase, State};
use crate::poincare::{PoincarePoint, check_tolerance, periodicity};
use crate::propagate::{Observer, Propagator};
use serde::{Deserialize, Serialize};

/// Most kept periods of one run.
pub const MAX_PERIODS: u64 = 10_000_000;
/// Most transient periods of one run (about an hour of computing).
pub const MAX_TRANSIENT: u64 = 1_000_000_000;
/// Most dense samples of one run (each sample is 64 bytes in memory).
pub const MAX_SAMPLES: u64 = 20_000_000;
/// Most samples per period.
pub const MAX_SAMPLES_PER_PERIOD: u32 = 1_000_000;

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

/// Statistics of one forcing period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeriodStats {
    /// Index `n` of the period `[tau0 + (n-1) T, tau0 + n T]`, counting the transient.
    pub index: u64,
    /// Most compressive contact force `min f` (0 if the whole period is flight).
    pub f_min: f64,
    /// Largest contact force `max f` (0 if the period holds any flight).
    pub f_max: f64,
    /// `min z`, exact (at a zero of `z'` or an end).
    pub z_min: f64,
    /// `max z`, exact.
    pub z_max: f64,
    /// Time in flight.
    pub flight_time: f64,
    /// Time in contact.
    pub contact_time: f64,
    /// Number of distinct contact intervals that meet the period.
    pub contacts: u32,
    /// Take-offs in the period.
    pub take_offs: u32,
    /// Touch-downs in the period.
    pub touch_downs: u32,
    /// Jacobian `DP` of the stroboscopic map over this period.
    pub jacobian: Mat2,
}

impl PeriodStats {
    /// `det DP`, which equals `exp(-2 gamma contact_time)`.
    pub fn det_jacobian(&self) -> f64 {
        det(&self.jacobian)
    }
}

/// One dense sample, from the closed form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time `tau`.
    pub tau: f64,
    /// Forcing cycles since the start of the run, `(tau - tau0) / T`.
    pub cycles: f64,
    /// Relative displacement `z = u1 - u0`.
    pub z: f64,
    /// Relative velocity `z'`.
    pub zdot: f64,
    /// Floor displacement `u0 = eta cos(Omega tau)`.
    pub u0: f64,
    /// Body displacement `u1 = z + u0`.
    pub u1: f64,
    /// Contact force `f = min(0, h)` in contact, 0 in flight.
    pub f: f64,
    /// Phase at this instant.
    pub phase: Phase,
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

/// Summary of the kept periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Periodicity of the Poincare sequence (smallest `n <= 64`, 0 for none).
    pub period: usize,
    /// Events (take-offs and touch-downs) per kept period.
    pub events_per_period: f64,
    /// `min f` over the kept periods.
    pub f_min: f64,
    /// `max f` over the kept periods.
    pub f_max: f64,
    /// `min z` over the kept periods.
    pub z_min: f64,
    /// `max z` over the kept periods.
    pub z_max: f64,
    /// Jump height: `max z` (the body's height above its unloaded standing position).
    pub jump_height: f64,
    /// Fraction of the kept time spent in flight.
    pub flight_fraction: f64,
    /// Admissibility of the kept motion.
    pub admissible: AdmissibilityReport,
}

/// Everything a run produces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// Parameters.
    pub params: Params,
    /// Initial state (at the start of the transient).
    pub initial: State,
    /// Configuration.
    pub config: RunConfig,
    /// One point per kept period, at its end.
    pub poincare: Vec<PoincarePoint>,
    /// Events of the kept periods.
    pub events: Vec<Event>,
    /// Statistics of each kept period.
    pub periods: Vec<PeriodStats>,
    /// Dense samples of the kept periods.
    pub samples: Vec<Sample>,
    /// Summary.
    pub summary: Summary,
}

impl Run {
    /// The run's metadata: its parameters, initial state and configuration (and the units).
    fn metadata(&self, output: &str, units: Option<&crate::units::Units>) -> Vec<(String, String)> {
        #[derive(Serialize)]
        struct Meta<'a> {
            params: Params,
            initial: State,
            config: &'a RunConfig,
            #[serde(skip_serializing_if = "Option::is_none")]
            units: Option<&'a crate::units::Units>,
        }
        let meta = Meta {
            params: self.params,
            initial: self.initial,
            config: &self.config,
            units,
        };
        crate::table::run_metadata(output, &meta)
    }

    /// The dense samples as a table: `tau`, `cycles` (`tau / T`), `z`, `zdot`, `u0`, `u1`, `f`,
    /// `phase` (`contact`, `flight`), and with `units` also `t_s`, `z_m`, `u0_m`, `u1_m`,
    /// `force_n` (SI).
    pub fn samples_table(
        &self,
        units: Option<&crate::units::Units>,
    ) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table};
        let col = |f: &dyn Fn(&Sample) -> f64| self.samples.iter().map(f).collect::<Vec<f64>>();
        let mut phase = Labels::default();
        for s in &self.samples {
            phase.push(match s.phase {
                Phase::Contact => "contact",
                Phase::Flight => "flight",
            });
        }
        let mut t = Table::new(self.metadata("samples", units))
            .with("tau", col(&|s| s.tau))?
            .with("cycles", col(&|s| s.cycles))?
            .with("z", col(&|s| s.z))?
            .with("zdot", col(&|s| s.zdot))?
            .with("u0", col(&|s| s.u0))?
            .with("u1", col(&|s| s.u1))?
            .with("f", col(&|s| s.f))?
            .with("phase", phase)?;
        if let Some(u) = units {
            t = t
                .with("t_s", col(&|s| u.seconds(s.tau)))?
                .with("z_m", col(&|s| u.metres(s.z)))?
                .with("u0_m", col(&|s| u.metres(s.u0)))?
                .with("u1_m", col(&|s| u.metres(s.u1)))?
                .with("force_n", col(&|s| u.newtons(s.f)))?;
        }
        Ok(t)
    }

    /// The events as a table: `kind` ([`EventKind::name`]), `tau`, `cycles` (periods since the
    /// start), `z`, `zdot`.
    pub fn events_table(&self) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table};
        let period = self.params.period();
        let col = |f: &dyn Fn(&Event) -> f64| self.events.iter().map(f).collect::<Vec<f64>>();
        let mut kind = Labels::default();
        for e in &self.events {
            kind.push(e.kind.name());
        }
        Table::new(self.metadata("events", None))
            .with("kind", kind)?
            .with("tau", col(&|e| e.tau))?
            .with("cycles", col(&|e| (e.tau - self.initial.tau) / period))?
            .with("z", col(&|e| e.z))?
            .with("zdot", col(&|e| e.zdot))
    }
}

/// Runs `config.transient` discarded periods and then `config.periods` kept ones from `initial`.
pub fn simulate(params: Params, initial: State, config: &RunConfig) -> Result<Run> {
    let params = params.validated()?;
    let initial = State::new(initial.tau, initial.z, initial.zdot)?;
    config.validate()?;
    let period = params.period();
    let tau0 = initial.tau;
    let at = |n: u64| tau0 + n as f64 * period;
    let mut prop = Propagator::new(params, initial);
    for n in 1..=config.transient {
        prop.advance(at(n), &mut ());
    }
    let kept = config.periods as usize;
    let mut rec = Recorder {
        gamma: params.gamma,
        eta: params.eta,
        omega: params.omega,
        tau0,
        period,
        samples_per_period: config.samples_per_period,
        next_sample: config.transient * u64::from(config.samples_per_period),
        samples: Vec::with_capacity(kept * config.samples_per_period as usize),
        events: Vec::new(),
        acc: PeriodAcc::new(0),
    };
    let mut poincare = Vec::with_capacity(kept);
    let mut stats = Vec::with_capacity(kept);
    for n in config.transient + 1..=config.transient + config.periods {
        rec.acc = PeriodAcc::new(n);
        let adv = prop.advance(at(n), &mut rec);
        let s = prop.state();
        poincare.push(PoincarePoint {
            tau: s.tau,
            z: s.z,
            zdot: s.zdot,
        });
        stats.push(rec.acc.finish(adv.jacobian));
    }
    let summary = summarize(&poincare, &stats, rec.events.len(), config);
    Ok(Run {
        params,
        initial,
        config: *config,
        poincare,
        events: rec.events,
        periods: stats,
        samples: rec.samples,
        summary,
    })
}

fn summarize(
    poincare: &[PoincarePoint],
    stats: &[PeriodStats],
    events: usize,
    config: &RunConfig,
) -> Summary {
    let fold = |init: f64, pick: fn(&PeriodStats) -> f64, op: fn(f64, f64) -> f64| {
        stats.iter().map(pick).fold(init, op)
    };
    let f_min = fold(f64::INFINITY, |s| s.f_min, f64::min);
    let f_max = fold(f64::NEG_INFINITY, |s| s.f_max, f64::max);
    let z_min = fold(f64::INFINITY, |s| s.z_min, f64::min);
    let z_max = fold(f64::NEG_INFINITY, |s| s.z_max, f64::max);
    let flight: f64 = stats.iter().map(|s| s.flight_time).sum();
    let total: f64 = stats.iter().map(|s| s.flight_time + s.contact_time).sum();
    Summary {
        period: periodicity(poincare, config.tolerance),
        events_per_period: events as f64 / stats.len() as f64,
        f_min,
        f_max,
        z_min,
        z_max,
        jump_height: z_max,
        flight_fraction: if total > 0.0 { flight / total } else { 0.0 },
        admissible: AdmissibilityReport::judge(config.admissibility, f_min, z_min),
    }
}

/// Exact extremes of `z` and of `f` over a stretch of one phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Extremes {
    /// `min z`.
    pub z_min: f64,
    /// `max z`.
    pub z_max: f64,
    /// `min f` (0 in flight).
    pub f_min: f64,
    /// `max f` (0 in flight).
    pub f_max: f64,
}

impl Extremes {
    /// Nothing seen yet.
    pub const EMPTY: Extremes = Extremes {
        z_min: f64::INFINITY,
        z_max: f64::NEG_INFINITY,
        f_min: f64::INFINITY,
        f_max: f64::NEG_INFINITY,
    };

    /// The extremes of both.
    pub fn merge(self, o: Extremes) -> Extremes {
        Extremes {
            z_min: self.z_min.min(o.z_min),
            z_max: self.z_max.max(o.z_max),
            f_min: self.f_min.min(o.f_min),
            f_max: self.f_max.max(o.f_max),
        }
    }
}

/// The exact extremes of `z` and `f` over `[a, b]` on `flow`: the ends and every zero of `z'`
/// (for `z`) and of `h'` (for `f = h` in contact), each located by the event search of
/// [`crate::events`].
pub fn segment_extremes(flow: &PhaseFlow, a: f64, b: f64) -> Extremes {
    let gamma = flow.coefficients().params.gamma;
    let mut e = Extremes::EMPTY;
    let xa = flow.state(a);
    let xb = flow.state(b);
    e.z_min = xa[0].min(xb[0]);
    e.z_max = xa[0].max(xb[0]);
    let zdot_bound = flow.derivative_bound([0.0, 1.0], 3);
    // A stiff leg takes the modal bound too (see `DerivativeBound::at_modal`).
    let modal = flow.uses_modal_form();
    let zdot_probe = |t: f64| {
        let (p, k3) = if modal {
            let m = flow.modal_point(t);
            (m.point, zdot_bound.at_modal(&m, b - t))
        } else {
            let p = flow.point(t);
            (p, zdot_bound.at(&p, b - t))
        };
        Probe {
            g: p.kin.zdot,
            g1: p.kin.zddot,
            g2: p.kin.zdddot,
            k3,
        }
    };
    sign_changes(zdot_probe, a, b, |t| {
        let z = flow.state(t)[0];
        e.z_min = e.z_min.min(z);
        e.z_max = e.z_max.max(z);
    });
    match flow.phase() {
        Phase::Flight => {
            e.f_min = 0.0;
            e.f_max = 0.0;
        }
        Phase::Contact => {
            let f = |x: [f64; 2]| (x[0] + 2.0 * gamma * x[1]).min(0.0);
            e.f_min = f(xa).min(f(xb));
            e.f_max = f(xa).max(f(xb));
            let hdot_bound = flow.derivative_bound(h_functional(gamma), 4);
            let hdot_probe = |t: f64| {
                let p = flow.modal_point(t);
                Probe {
                    g: p.h[1],
                    g1: p.h[2],
                    g2: p.h[3],
                    k3: hdot_bound.at_modal(&p, b - t),
                }
            };
            sign_changes(hdot_probe, a, b, |t| {
                let v = f(flow.state(t));
                e.f_min = e.f_min.min(v);
                e.f_max = e.f_max.max(v);
            });
        }
    }
    e
}

/// Accumulates one period's statistics from its segments and events.
#[derive(Debug, Clone, Copy)]
struct PeriodAcc {
    index: u64,
    f_min: f64,
    f_max: f64,
    z_min: f64,
    z_max: f64,
    flight_time: f64,
    contact_time: f64,
    contacts: u32,
    take_offs: u32,
    touch_downs: u32,
    last_phase: Option<Phase>,
}

impl PeriodAcc {
    fn new(index: u64) -> Self {
        PeriodAcc {
            index,
            f_min: f64::INFINITY,
            f_max: f64::NEG_INFINITY,
            z_min: f64::INFINITY,
            z_max: f64::NEG_INFINITY,
            flight_time: 0.0,
            contact_time: 0.0,
            contacts: 0,
            take_offs: 0,
            touch_downs: 0,
            last_phase: None,
        }
    }

    fn z(&mut self, z: f64) {
        self.z_min = self.z_min.min(z);
        self.z_max = self.z_max.max(z);
    }

    fn f(&mut self, f: f64) {
        self.f_min = self.f_min.min(f);
        self.f_max = self.f_max.max(f);
    }

    fn finish(&self, jacobian: Mat2) -> PeriodStats {
        PeriodStats {
            index: self.index,
            f_min: self.f_min,
            f_max: self.f_max,
            z_min: self.z_min,
            z_max: self.z_max,
            flight_time: self.flight_time,
            contact_time: self.contact_time,
            contacts: self.contacts,
            take_offs: self.take_offs,
            touch_downs: self.touch_downs,
            jacobian,
        }
    }
}

/// The observer of the kept periods.
struct Recorder {
    gamma: f64,
    eta: f64,
    omega: f64,
    tau0: f64,
    period: f64,
    samples_per_period: u32,
    next_sample: u64,
    samples: Vec<Sample>,
    events: Vec<Event>,
    acc: PeriodAcc,
}

impl Recorder {
    fn sample_tau(&self, j: u64) -> f64 {
        let n = u64::from(self.samples_per_period);
        let (whole, part) = (j / n, j % n);
        self.tau0 + (whole as f64 + part as f64 / n as f64) * self.period
    }
}

impl Observer for Recorder {
    fn segment(&mut self, flow: &PhaseFlow, a: f64, b: f64) {
        let phase = flow.phase();
        let acc = &mut self.acc;
        if phase == Phase::Contact && acc.last_phase != Some(Phase::Contact) {
            acc.contacts += 1;
        }
        acc.last_phase = Some(phase);
        match phase {
            Phase::Contact => acc.contact_time += b - a,
            Phase::Flight => acc.flight_time += b - a,
        }
        let e = segment_extremes(flow, a, b);
        acc.z(e.z_min);
        acc.z(e.z_max);
        acc.f(e.f_min);
        acc.f(e.f_max);
        let gamma = self.gamma;
        // Dense samples in [a, b).
        if self.samples_per_period > 0 {
            loop {
                let tau = self.sample_tau(self.next_sample);
                if tau >= b {
                    break;
                }
                let [z, zdot] = flow.state(tau);
                let u0 = self.eta * (self.omega * tau).cos();
                let f = match phase {
                    Phase::Contact => (z + 2.0 * gamma * zdot).min(0.0),
                    Phase::Flight => 0.0,
                };
                self.samples.push(Sample {
                    tau,
                    cycles: (tau - self.tau0) / self.period,
                    z,
                    zdot,
                    u0,
                    u1: z + u0,
                    f,
                    phase,
                });
                self.next_sample += 1;
            }
        }
    }

    fn event(&mut self, event: &Event) {
        match event.kind {
            EventKind::TakeOff => self.acc.take_offs += 1,
            EventKind::TouchDown => self.acc.touch_downs += 1,
        }
        self.events.push(*event);
    }
}
