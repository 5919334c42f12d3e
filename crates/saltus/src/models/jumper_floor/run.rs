//! The paper's model's runs as it reports them: per-period statistics of `z` and `f` (exact),
//! dense samples with the floor's and the body's displacement, the event log and the summary,
//! taken from the generic run of [`crate::analysis::simulate`] (with each period's Jacobian).

use crate::analysis::simulate::{
    AdmissibilityReport, Context, GroupEvent, GroupPeriodStats, GroupSi, GroupSummary,
    HybridPeriodStats, HybridRun, HybridSample, HybridSummary, PeriodRecord, Report, RunConfig,
    RunRecords, RunTables, SiInput, SiReport, report_of, run_recorded,
};
use crate::engine::closed_form::{Mat2, PhaseFlow, det};
use crate::engine::events::{EventKind, Probe, sign_changes};
use crate::engine::system::StateVec;
use crate::engine::system::{Extremes, Hybrid};
use crate::error::Result;
use crate::models::jumper_floor::Event;
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_floor::model::{Params, Phase, State, h_functional};
use crate::models::jumper_floor::poincare::{PoincarePoint, periodicity};
use serde::{Deserialize, Serialize};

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
    /// Number of distinct flights that meet the period.
    pub flights: u32,
    /// Take-offs in the period.
    pub take_offs: u32,
    /// Touch-downs in the period.
    pub touch_downs: u32,
    /// Jacobian `DP` of the stroboscopic map over this period.
    pub jacobian: Mat2,
}

impl PeriodStats {
    /// Period `index`'s statistics: its one group's, and its Jacobian.
    #[inline(always)]
    fn of(index: u64, g: &GroupPeriodStats, jacobian: Mat2) -> PeriodStats {
        PeriodStats {
            index,
            f_min: g.f_min,
            f_max: g.f_max,
            z_min: g.z_min,
            z_max: g.z_max,
            flight_time: g.flight_time,
            contact_time: g.contact_time,
            contacts: g.contacts,
            flights: g.flights,
            take_offs: g.take_offs,
            touch_downs: g.touch_downs,
            jacobian,
        }
    }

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
    fn metadata(
        &self,
        output: &str,
        units: Option<&crate::engineering::units::Units>,
    ) -> Vec<(String, String)> {
        #[derive(Serialize)]
        struct Meta<'a> {
            params: Params,
            initial: State,
            config: &'a RunConfig,
            #[serde(skip_serializing_if = "Option::is_none")]
            units: Option<&'a crate::engineering::units::Units>,
        }
        let meta = Meta {
            params: self.params,
            initial: self.initial,
            config: &self.config,
            units,
        };
        crate::table::run_metadata(output, &meta)
    }

    /// The dense samples as a table (names of docs/conventions.md): `tau`, `cycles`
    /// (`(tau - tau0) / T`), `z`, `zdot`, `u0`, `u1`, `f` (`f = min(0, h)`, compression
    /// negative), `mode` (1 in contact, 0 in flight), and with `units` also `t_s = tau / omega`,
    /// `z_mm = y_s z`, `zdot_m_s = y_s omega z'`, `u0_mm`, `u1_mm` and `f_n = m g f` (SI): the
    /// samples of [`Run::tables`].
    pub fn samples_table(
        &self,
        units: Option<&crate::engineering::units::Units>,
    ) -> Result<crate::table::Table> {
        Ok(self.tables(units)?.samples)
    }

    /// The events as a table (names of docs/conventions.md): `tau`, `cycles` (periods since
    /// the start, `(tau - tau0) / T`), `group` (1: the paper's model has one), `kind`
    /// ([`EventKind::name`]), `z`, `zdot`, and with `units` also `t_s = tau / omega`,
    /// `z_mm = y_s z` and `zdot_m_s = y_s omega z'` (SI): the events of [`Run::tables`].
    pub fn events_table(
        &self,
        units: Option<&crate::engineering::units::Units>,
    ) -> Result<crate::table::Table> {
        Ok(self.tables(units)?.events)
    }

    /// The run's samples, events, periods and Poincare points as tables, built by the one
    /// builder of every model ([`RunTables::of`] on [`Run::generic`]), with the SI columns of
    /// `units` after the model's and the run's metadata (its parameters, initial state,
    /// configuration and units) in each.
    pub fn tables(&self, units: Option<&crate::engineering::units::Units>) -> Result<RunTables> {
        let scale = units.map(|u| u.scale());
        let convert = scale.as_ref().map(si_convert);
        let si = convert.as_ref().map(|c| SiInput {
            convert: c,
            rate_hz: None,
            period_s: None,
            point_names: Vec::new(),
        });
        RunTables::of(
            &self.generic(),
            si.as_ref(),
            None,
            &self.metadata("samples", units),
        )
    }

    /// The run as the generic record of every model ([`HybridRun`]): the same samples,
    /// events, Poincare points and per-period statistics (each period's `events` its take-offs
    /// and touch-downs, one surface switching at a time; its `log_det` that of its Jacobian),
    /// the inverse of [`Run::of_generic`].
    pub fn generic(&self) -> HybridRun {
        let sv = |x: &[f64]| StateVec::from_slice(x);
        HybridRun {
            model: "jumper-floor".into(),
            state_names: vec!["z".into(), "zdot".into()],
            extra_names: vec!["u0".into(), "u1".into(), "f".into()],
            groups: 1,
            period: self.params.period(),
            periodic: true,
            tau0: self.initial.tau,
            initial: vec![self.initial.z, self.initial.zdot],
            config: self.config,
            poincare: self.poincare.iter().map(|p| sv(&p.xy())).collect(),
            events: self
                .events
                .iter()
                .map(|e| GroupEvent {
                    tau: e.tau,
                    group: 0,
                    kind: e.kind,
                    x: sv(&[e.z, e.zdot]),
                })
                .collect(),
            periods: self
                .periods
                .iter()
                .map(|p| HybridPeriodStats {
                    index: p.index,
                    groups: vec![GroupPeriodStats {
                        contact_time: p.contact_time,
                        flight_time: p.flight_time,
                        flights: p.flights,
                        take_offs: p.take_offs,
                        touch_downs: p.touch_downs,
                        contacts: p.contacts,
                        f_min: p.f_min,
                        f_max: p.f_max,
                        z_min: p.z_min,
                        z_max: p.z_max,
                    }],
                    structure: None,
                    events: p.take_offs + p.touch_downs,
                    log_det: p.det_jacobian().ln(),
                    jacobian: Some(sv(&[
                        p.jacobian[0][0],
                        p.jacobian[0][1],
                        p.jacobian[1][0],
                        p.jacobian[1][1],
                    ])),
                    modes: Vec::new(),
                    points: Vec::new(),
                })
                .collect(),
            samples: self
                .samples
                .iter()
                .map(|s| HybridSample {
                    tau: s.tau,
                    cycles: s.cycles,
                    mode: u64::from(s.phase == Phase::Contact),
                    x: sv(&[s.z, s.zdot]),
                    extras: sv(&[s.u0, s.u1, s.f]),
                })
                .collect(),
            summary: self.hybrid_summary(String::new()),
            lambda1: None,
        }
    }

    /// The summary as the generic record's ([`HybridSummary`], one group), its regime `regime`.
    fn hybrid_summary(&self, regime: String) -> HybridSummary {
        let s = &self.summary;
        let take_offs: u32 = self.periods.iter().map(|p| p.take_offs).sum();
        HybridSummary {
            period: s.period,
            regime,
            events_per_period: s.events_per_period,
            groups: vec![GroupSummary {
                f_min: s.f_min,
                f_max: s.f_max,
                z_min: s.z_min,
                z_max: s.z_max,
                flight_fraction: s.flight_fraction,
                take_offs_per_period: f64::from(take_offs) / self.periods.len() as f64,
                admissible: s.admissible,
            }],
            structure: None,
            admissible: s.admissible.ok,
            modes: Vec::new(),
            points: Vec::new(),
        }
    }

    /// The run's report, the one record of every model ([`crate::analysis::simulate::Report`]):
    /// the regime by [`classify_run`]'s rule with `lambda1` from the periods' exact Jacobians,
    /// the grazing amplitude `eta_g(Omega, gamma)`, and with `units` the SI view (the units
    /// layer's [`crate::engineering::units::Units::si_summary`], the one group's `z_min_mm`
    /// beside it).
    pub fn report(
        &self,
        units: Option<&crate::engineering::units::Units>,
    ) -> Result<Report<Params>> {
        use crate::models::jumper_floor::lyapunov::{History, Lambda1, classify};
        let mut lambda = Lambda1::for_periods(self.periods.len() as u64);
        for s in &self.periods {
            lambda.push(&s.jacobian);
        }
        let (l1, stderr) = (lambda.per_period(), lambda.stderr());
        let classified = classify(&History::of_run(self), l1, stderr, self.summary.period);
        let context = Context {
            scenario: None,
            title: None,
            params: Some(self.params),
            si: None,
        };
        let mut r = report_of(
            "jumper-floor",
            vec!["z".into(), "zdot".into()],
            &[self.initial.z, self.initial.zdot],
            &self.config,
            self.poincare
                .iter()
                .map(|p| StateVec::from_slice(&p.xy()))
                .collect(),
            self.params.period(),
            &self.hybrid_summary(classified.label()),
            Some((l1, stderr)),
            classified,
            context,
        );
        r.grazing_eta = Some(crate::models::jumper_floor::bobbing::grazing_eta(
            self.params.omega,
            self.params.gamma,
        )?);
        r.si = units.map(|u| {
            let s = &self.summary;
            let si = u.si_summary(&self.params, s.z_max, s.f_min);
            SiReport {
                y_s_mm: si.y_s_mm,
                rate_hz: Some(si.rate_hz),
                period_s: si.period_s,
                z_max_mm: si.z_max_mm,
                eta_mm: Some(si.eta_mm),
                u0ddot_absmax_m_s2: Some(si.u0ddot_absmax_m_s2),
                u0ddot_absmax_pct_g: Some(si.u0ddot_absmax_pct_g),
                f_min_n: si.f_min_n,
                groups: vec![GroupSi {
                    f_min_n: si.f_min_n,
                    z_max_mm: si.z_max_mm,
                    z_min_mm: 1000.0 * u.metres(s.z_min),
                }],
                structure: None,
                modes: Vec::new(),
                points: Vec::new(),
            }
        });
        Ok(r)
    }
}

pub use crate::engineering::units::si_convert;

/// Runs `config.transient` discarded periods and then `config.periods` kept ones from `initial`;
/// `watch` is checked before every period ([`crate::Error::Cancelled`] once it asks to stop).
pub fn simulate(
    params: Params,
    initial: State,
    config: &RunConfig,
    watch: &dyn crate::engine::watch::Watch,
) -> Result<Run> {
    let params = params.validated()?;
    let initial = State::new(initial.tau, initial.z, initial.zdot)?;
    config.validate()?;
    let sys = JumperFloor::new(params)?;
    let mut records = Records {
        tau0: initial.tau,
        period: params.period(),
        poincare: Vec::new(),
        events: Vec::new(),
        periods: Vec::new(),
        samples: Vec::new(),
    };
    let x0 = initial.x();
    run_recorded(
        &sys,
        initial.tau,
        &x0,
        config,
        &mut (),
        true,
        &mut records,
        watch,
    )?;
    let summary = summarize(
        &records.poincare,
        &records.periods,
        records.events.len(),
        config,
    );
    Ok(Run {
        params,
        initial,
        config: *config,
        poincare: records.poincare,
        events: records.events,
        periods: records.periods,
        samples: records.samples,
        summary,
    })
}

/// The paper's record of a run, kept as the generic run ([`run_recorded`]) goes: the same
/// values [`Run::of_generic`] takes from a [`HybridRun`] made with the periods' Jacobians
/// (`tau = tau0 + n T` for the Poincare point of period `n`; `u0`, `u1`, `f` from
/// [`Hybrid::extra_values`]), without building that run first (its samples, with two
/// `SmallVec`s, are 104 bytes against the 64 of a [`Sample`], and each period's statistics and
/// Jacobian are on the heap).
struct Records {
    tau0: f64,
    period: f64,
    poincare: Vec<PoincarePoint>,
    events: Vec<Event>,
    periods: Vec<PeriodStats>,
    samples: Vec<Sample>,
}

impl RunRecords<JumperFloor> for Records {
    fn reserve(&mut self, _sys: &JumperFloor, config: &RunConfig) {
        let kept = config.periods as usize;
        self.samples
            .reserve(kept * config.samples_per_period as usize);
        self.poincare.reserve(kept);
        self.periods.reserve(kept);
    }

    #[inline(always)]
    fn sample(&mut self, sys: &JumperFloor, contact: &u64, tau: f64, cycles: f64, x: &[f64]) {
        let mut extras = [0.0; 3];
        sys.extra_values(contact, tau, x, &mut extras);
        self.samples.push(Sample {
            tau,
            cycles,
            z: x[0],
            zdot: x[1],
            u0: extras[0],
            u1: extras[1],
            f: extras[2],
            phase: if contact & 1 != 0 {
                Phase::Contact
            } else {
                Phase::Flight
            },
        });
    }

    #[inline(always)]
    fn event(&mut self, tau: f64, _group: usize, kind: EventKind, x: &[f64]) {
        self.events.push(Event {
            kind,
            tau,
            z: x[0],
            zdot: x[1],
        });
    }

    #[inline(always)]
    fn period(&mut self, _sys: &JumperFloor, p: PeriodRecord<'_>, jacobian: Option<&Mat2>) {
        self.poincare.push(PoincarePoint {
            tau: self.tau0 + p.index as f64 * self.period,
            z: p.x[0],
            zdot: p.x[1],
        });
        self.periods.push(PeriodStats::of(
            p.index,
            &p.groups[0],
            *jacobian.expect("a run with the periods' Jacobians"),
        ));
    }
}

impl Run {
    /// The paper's record of a generic run of [`JumperFloor`] made with each period's Jacobian.
    pub fn of_generic(params: Params, initial: State, config: &RunConfig, run: &HybridRun) -> Run {
        let period = params.period();
        let tau0 = initial.tau;
        let poincare: Vec<PoincarePoint> = run
            .poincare
            .iter()
            .zip(config.transient + 1..)
            .map(|(x, n)| PoincarePoint {
                tau: tau0 + n as f64 * period,
                z: x[0],
                zdot: x[1],
            })
            .collect();
        let events: Vec<Event> = run
            .events
            .iter()
            .map(|e| Event {
                kind: e.kind,
                tau: e.tau,
                z: e.x[0],
                zdot: e.x[1],
            })
            .collect();
        let stats: Vec<PeriodStats> = run
            .periods
            .iter()
            .map(|p| {
                let j = p
                    .jacobian
                    .as_ref()
                    .expect("a run with the periods' Jacobians");
                PeriodStats::of(p.index, &p.groups[0], [[j[0], j[1]], [j[2], j[3]]])
            })
            .collect();
        let samples: Vec<Sample> = run
            .samples
            .iter()
            .map(|s| Sample {
                tau: s.tau,
                cycles: s.cycles,
                z: s.x[0],
                zdot: s.x[1],
                u0: s.extras[0],
                u1: s.extras[1],
                f: s.extras[2],
                phase: if s.mode & 1 != 0 {
                    Phase::Contact
                } else {
                    Phase::Flight
                },
            })
            .collect();
        let summary = summarize(&poincare, &stats, events.len(), config);
        Run {
            params,
            initial,
            config: *config,
            poincare,
            events,
            periods: stats,
            samples,
            summary,
        }
    }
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

/// The exact extremes of `z` and `f` over `[a, b]` on `flow`: the ends and every zero of `z'`
/// (for `z`) and of `h'` (for `f = h` in contact), each located by the event search of
/// [`crate::engine::events`].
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::simulate::{SiQuantity, run_with_jacobians};
    use crate::engine::watch::Unwatched;

    /// The paper's record kept as the run goes ([`Records`]) is, bit for bit, the record taken
    /// from the generic run afterwards ([`Run::of_generic`]): bobbing, P1, P2 and chaos, with
    /// samples, events and each period's Jacobian, from a start off the period grid.
    #[test]
    fn the_records_kept_as_the_run_goes_are_those_of_the_generic_run() {
        for eta in [0.2, 1.0, 1.8, 2.5] {
            let params = Params::new(0.1, 0.9, eta).unwrap();
            let initial = State::new(0.3, -0.7, 0.2).unwrap();
            let config = RunConfig {
                transient: 37,
                periods: 41,
                samples_per_period: 13,
                ..RunConfig::default()
            };
            let direct = simulate(params, initial, &config, &Unwatched).unwrap();
            let sys = JumperFloor::new(params).unwrap();
            let generic =
                run_with_jacobians(&sys, initial.tau, &initial.x(), &config, &Unwatched).unwrap();
            let converted = Run::of_generic(params, initial, &config, &generic);
            assert!(!direct.samples.is_empty() && direct.periods.len() == 41);
            if eta > 0.5 {
                assert!(!direct.events.is_empty(), "eta = {eta}: jumping has events");
            }
            // Bits, not values: `==` would take -0.0 for 0.0.
            let bits = |r: &Run| serde_json::to_string(r).unwrap();
            assert_eq!(direct, converted, "eta = {eta}");
            assert_eq!(bits(&direct), bits(&converted), "eta = {eta}");
        }
    }

    /// The paper's report ([`Run::report`], its own record and `Lambda1`) is the generic
    /// report of the same model run generically with the periods' Jacobians
    /// ([`HybridRun::report`], `Exponents` over a dynamic space): the same regime and extremes,
    /// bit for bit, and `lambda1` to rounding (two QR iterations), in the four regimes.
    #[test]
    fn the_paper_report_is_the_generic_report_of_the_same_run() {
        for eta in [0.2, 1.0, 1.8, 2.5] {
            let params = Params::new(0.1, 0.9, eta).unwrap();
            let initial = State::at_rest(0.0);
            let config = RunConfig {
                transient: 50,
                periods: 60,
                samples_per_period: 5,
                ..RunConfig::default()
            };
            let run = simulate(params, initial, &config, &Unwatched).unwrap();
            let paper = run.report(None).unwrap();
            let sys = JumperFloor::new(params).unwrap();
            let generic = run_with_jacobians(&sys, 0.0, &initial.x(), &config, &Unwatched)
                .unwrap()
                .report::<Params>(Context {
                    scenario: None,
                    title: None,
                    params: Some(params),
                    si: None,
                });
            assert_eq!(paper.regime, generic.regime, "eta = {eta}");
            for (a, b) in [
                (paper.f_min, generic.f_min),
                (paper.f_max, generic.f_max),
                (paper.z_min, generic.z_min),
                (paper.z_max, generic.z_max),
                (paper.events_per_period, generic.events_per_period),
            ] {
                assert_eq!(a.to_bits(), b.to_bits(), "eta = {eta}");
            }
            assert_eq!(paper.contact_ratio, generic.contact_ratio, "eta = {eta}");
            assert_eq!(paper.poincare, generic.poincare, "eta = {eta}");
            let (a, b) = (paper.lambda1.unwrap(), generic.lambda1.unwrap());
            assert!((a - b).abs() < 1e-12, "eta = {eta}: {a} vs {b}");
            assert_eq!(
                serde_json::to_value(&paper.groups).unwrap(),
                serde_json::to_value(&generic.groups).unwrap()
            );
        }
    }

    /// The one table builder on the paper's record ([`Run::generic`]) gives the generic run's
    /// samples, events and Poincare points bit for bit; each period's `log_det` (`ln det DP`
    /// from the closed-form Jacobian) is the generic run's Liouville sum of the mode traces to
    /// rounding; and the SI columns are the given scale's functions of the model's columns.
    #[test]
    fn the_one_table_builder_gives_both_records_the_same_tables() {
        use crate::table::Values;
        let params = Params::new(0.1, 0.9, 2.2).unwrap();
        let initial = State::new(0.0, -0.5, 0.1).unwrap();
        let config = RunConfig {
            transient: 20,
            periods: 15,
            samples_per_period: 7,
            ..RunConfig::default()
        };
        let run = simulate(params, initial, &config, &Unwatched).unwrap();
        let sys = JumperFloor::new(params).unwrap();
        let generic = run_with_jacobians(&sys, 0.0, &initial.x(), &config, &Unwatched).unwrap();
        let convert = |q: SiQuantity, v: f64| match q {
            SiQuantity::Time => v / 4.0,
            SiQuantity::Displacement => 3.0 * v,
            SiQuantity::Velocity => 5.0 * v,
            SiQuantity::PersonForce(0) => -7.0 * v,
            _ => f64::NAN,
        };
        let si = SiInput {
            convert: &convert,
            rate_hz: None,
            period_s: None,
            point_names: Vec::new(),
        };
        let a = RunTables::of(&run.generic(), Some(&si), None, &[]).unwrap();
        let b = RunTables::of(&generic, Some(&si), None, &[]).unwrap();
        let f64s = |t: &crate::table::Table, n: &str| match &t.column(n).unwrap().values {
            Values::F64(v) => v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>(),
            Values::U64(v) => v.clone(),
            other => panic!("{n}: {other:?}"),
        };
        assert_eq!(a.samples.columns().len(), 14);
        for (ta, tb) in [(&a.samples, &b.samples), (&a.poincare, &b.poincare)] {
            for c in ta.columns() {
                assert_eq!(f64s(ta, &c.name), f64s(tb, &c.name), "{}", c.name);
            }
        }
        assert_eq!(a.events, b.events);
        for c in a.periods.columns() {
            if c.name != "log_det" {
                assert_eq!(
                    f64s(&a.periods, &c.name),
                    f64s(&b.periods, &c.name),
                    "{}",
                    c.name
                );
            }
        }
        let ld = |t: &crate::table::Table| match &t.column("log_det").unwrap().values {
            Values::F64(v) => v.clone(),
            _ => unreachable!(),
        };
        for (x, y) in ld(&a.periods).iter().zip(ld(&b.periods)) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
        let col = |n: &str| match &a.samples.column(n).unwrap().values {
            Values::F64(v) => v.clone(),
            _ => unreachable!(),
        };
        for (si_name, name, k) in [
            ("t_s", "tau", 0.25),
            ("z_mm", "z", 3.0),
            ("zdot_m_s", "zdot", 5.0),
            ("u0_mm", "u0", 3.0),
            ("u1_mm", "u1", 3.0),
            ("f_n", "f", -7.0),
        ] {
            for (x, y) in col(si_name).iter().zip(col(name)) {
                assert_eq!(*x, k * y, "{si_name}");
            }
        }
    }
}
