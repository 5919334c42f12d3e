//! The commands: validate raw flags into library types, run, report.

use crate::cli::{Cli, Command, GrazingArgs, SimulateArgs};
use crate::output::{Format, check_target, write_atomic};
use anyhow::Result;
use saltus::bobbing::grazing_eta;
use saltus::model::{Admissibility, Params, State};
use saltus::simulate::{Run, RunConfig, simulate};
use saltus::units::{SiSummary, Units};
use serde::Serialize;
use std::io::Write;

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate_cmd(&args),
        Command::Grazing(args) => grazing_cmd(&args),
    }
}

/// The validated form of `simulate`'s flags.
struct SimulateJob {
    params: Params,
    initial: State,
    config: RunConfig,
    units: Option<Units>,
    out: Option<(std::path::PathBuf, Format)>,
    events: Option<std::path::PathBuf>,
    json: bool,
}

impl SimulateJob {
    fn from_args(a: &SimulateArgs) -> Result<Self> {
        let params = Params::new(a.model.gamma, a.model.omega, a.model.eta)?;
        let initial = match (a.z0, a.zdot0) {
            (Some(z), Some(v)) => State::new(0.0, z, v)?,
            _ => State::at_rest(0.0),
        };
        let config = RunConfig {
            transient: a.transient,
            periods: a.periods,
            samples_per_period: a.samples,
            admissibility: Admissibility::new(a.f_limit, a.z_limit)?,
            tolerance: a.tolerance,
        };
        config.validate()?;
        let units = Units::new(a.person_hz, a.mass, a.g)?;
        let out = match &a.out {
            Some(p) => Some((p.clone(), check_target(p, &[Format::Csv, Format::Json])?)),
            None => None,
        };
        if let Some(p) = &a.events {
            check_target(p, &[Format::Csv])?;
        }
        Ok(SimulateJob {
            params,
            initial,
            config,
            units: a.si.then_some(units),
            out,
            events: a.events.clone(),
            json: a.json,
        })
    }
}

/// The `--json` summary of a run.
#[derive(Serialize)]
struct SimulateSummary<'a> {
    params: Params,
    initial: State,
    transient: u64,
    periods: u64,
    poincare: Vec<[f64; 2]>,
    period: usize,
    events_per_period: f64,
    f_min: f64,
    f_max: f64,
    z_min: f64,
    z_max: f64,
    jump_height: f64,
    flight_fraction: f64,
    admissible: &'a saltus::simulate::AdmissibilityReport,
    grazing_eta: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    si: Option<SiSummary>,
}

fn summary_of<'a>(run: &'a Run, units: Option<&Units>) -> Result<SimulateSummary<'a>> {
    let s = &run.summary;
    Ok(SimulateSummary {
        params: run.params,
        initial: run.initial,
        transient: run.config.transient,
        periods: run.config.periods,
        poincare: run.poincare.iter().map(|p| p.xy()).collect(),
        period: s.period,
        events_per_period: s.events_per_period,
        f_min: s.f_min,
        f_max: s.f_max,
        z_min: s.z_min,
        z_max: s.z_max,
        jump_height: s.jump_height,
        flight_fraction: s.flight_fraction,
        admissible: &s.admissible,
        grazing_eta: grazing_eta(run.params.omega, run.params.gamma)?,
        si: units.map(|u| u.si_summary(&run.params, s)),
    })
}

fn simulate_cmd(args: &SimulateArgs) -> Result<()> {
    let job = SimulateJob::from_args(args)?;
    let run = simulate(job.params, job.initial, &job.config)?;
    if let Some((path, format)) = &job.out {
        write_atomic(path, |w| match format {
            Format::Csv => write_samples_csv(w, &run, job.units.as_ref()),
            Format::Json => write_run_json(w, &run, job.units.as_ref()),
        })?;
    }
    if let Some(path) = &job.events {
        write_atomic(path, |w| write_events_csv(w, &run))?;
    }
    let summary = summary_of(&run, job.units.as_ref())?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if job.json {
        serde_json::to_writer(&mut out, &summary)?;
        writeln!(out)?;
    } else {
        write_text_summary(&mut out, &summary)?;
    }
    out.flush()?;
    Ok(())
}

fn regime(summary: &SimulateSummary) -> String {
    if summary.events_per_period == 0.0 {
        "bobbing (no flight)".into()
    } else if summary.period > 0 {
        format!("period-{} jumping", summary.period)
    } else {
        "chaotic or long-period jumping".into()
    }
}

fn write_text_summary(w: &mut dyn Write, s: &SimulateSummary) -> Result<()> {
    let p = &s.params;
    writeln!(
        w,
        "gamma = {}, Omega = {}, eta = {} (grazing eta_g = {:.6})",
        p.gamma, p.omega, p.eta, s.grazing_eta
    )?;
    writeln!(
        w,
        "{} periods kept after a transient of {}",
        s.periods, s.transient
    )?;
    writeln!(w, "regime:          {}", regime(s))?;
    writeln!(w, "events/period:   {:.3}", s.events_per_period)?;
    writeln!(w, "flight fraction: {:.4}", s.flight_fraction)?;
    writeln!(w, "z range:         [{:.6}, {:.6}]", s.z_min, s.z_max)?;
    writeln!(w, "f range:         [{:.6}, {:.6}]", s.f_min, s.f_max)?;
    writeln!(
        w,
        "admissible:      {} (f >= {}: {}, z >= {}: {})",
        if s.admissible.ok { "yes" } else { "no" },
        s.admissible.f_limit,
        s.admissible.force_ok,
        s.admissible.z_limit,
        s.admissible.compression_ok
    )?;
    if let Some(last) = s.poincare.last() {
        writeln!(
            w,
            "last Poincare:   z = {:.12}, z' = {:.12}",
            last[0], last[1]
        )?;
    }
    if let Some(si) = &s.si {
        writeln!(
            w,
            "SI: y_s = {:.4} cm, forcing {:.3} Hz, jump height {:.2} cm, structure amplitude {:.2} mm,",
            100.0 * si.y_s_m,
            si.forcing_hz,
            si.jump_height_cm,
            si.structure_amplitude_mm
        )?;
        writeln!(
            w,
            "    structure acceleration {:.3} m/s^2 ({:.3} g), peak contact force {:.0} N",
            si.structure_acceleration_m_s2, si.structure_acceleration_g, si.peak_force_n
        )?;
    }
    Ok(())
}

fn write_samples_csv(w: &mut dyn Write, run: &Run, units: Option<&Units>) -> Result<()> {
    let mut csv = csv::Writer::from_writer(w);
    let mut header = vec!["tau", "cycles", "z", "zdot", "u0", "u1", "f", "phase"];
    if units.is_some() {
        header.extend(["t_s", "z_m", "u0_m", "u1_m", "force_n"]);
    }
    csv.write_record(&header)?;
    for s in &run.samples {
        let phase = match s.phase {
            saltus::model::Phase::Contact => "contact",
            saltus::model::Phase::Flight => "flight",
        };
        let mut row: Vec<String> = [s.tau, s.cycles, s.z, s.zdot, s.u0, s.u1, s.f]
            .iter()
            .map(|x| x.to_string())
            .collect();
        row.push(phase.to_string());
        if let Some(u) = units {
            for x in [
                u.seconds(s.tau),
                u.metres(s.z),
                u.metres(s.u0),
                u.metres(s.u1),
                u.newtons(s.f),
            ] {
                row.push(x.to_string());
            }
        }
        csv.write_record(&row)?;
    }
    csv.flush()?;
    Ok(())
}

fn write_events_csv(w: &mut dyn Write, run: &Run) -> Result<()> {
    let mut csv = csv::Writer::from_writer(w);
    csv.write_record(["kind", "tau", "cycles", "z", "zdot"])?;
    let period = run.params.period();
    for e in &run.events {
        csv.write_record([
            e.kind.name().to_string(),
            e.tau.to_string(),
            ((e.tau - run.initial.tau) / period).to_string(),
            e.z.to_string(),
            e.zdot.to_string(),
        ])?;
    }
    csv.flush()?;
    Ok(())
}

fn write_run_json(w: &mut dyn Write, run: &Run, units: Option<&Units>) -> Result<()> {
    #[derive(Serialize)]
    struct Full<'a> {
        #[serde(flatten)]
        run: &'a Run,
        #[serde(skip_serializing_if = "Option::is_none")]
        si: Option<SiSummary>,
    }
    let full = Full {
        run,
        si: units.map(|u| u.si_summary(&run.params, &run.summary)),
    };
    serde_json::to_writer(&mut *w, &full)?;
    writeln!(w)?;
    Ok(())
}

fn grazing_cmd(args: &GrazingArgs) -> Result<()> {
    let eta = grazing_eta(args.omega, args.gamma)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        #[derive(Serialize)]
        struct Grazing {
            omega: f64,
            gamma: f64,
            eta: f64,
        }
        serde_json::to_writer_pretty(
            &mut out,
            &Grazing {
                omega: args.omega,
                gamma: args.gamma,
                eta,
            },
        )?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "eta_g(Omega = {}, gamma = {}) = {eta:.15}",
            args.omega, args.gamma
        )?;
    }
    Ok(())
}
