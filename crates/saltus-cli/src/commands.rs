//! The commands: validate raw flags into library types, run, report.

use crate::cli::{Cli, Command, GrazingArgs, ReproduceArgs, SimulateArgs};
use crate::output::CANCEL;
use crate::output::{Format, check_distinct, check_target};
use anyhow::Result;
use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engineering::units::{SiSummary, Units};
use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::{Run, simulate};
use serde::Serialize;
use std::io::Write;

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate_cmd(&args),
        Command::GrazingEta(args) => grazing_cmd(&args),
        Command::Calibrate(args) => crate::calibrate_cmd::calibrate_cmd(&args),
        Command::Assess(args) => crate::assess_cmd::assess_cmd(&args),
        Command::Explore(args) => saltus_explore::serve(saltus_explore::Options {
            scenario: args.scenario,
            port: args.port,
            bind: args.bind,
            out_dir: args.out,
            open_browser: !args.no_open,
        })
        .map_err(anyhow::Error::from),
        Command::Sweep(args) => crate::sweep_cmd::sweep_cmd(&args),
        Command::Reproduce(args) => reproduce_cmd(&args),
        Command::Orbit(args) => crate::orbit_cmd::orbit_cmd(&args),
        Command::Continuation(args) => crate::continuation_cmd::continue_cmd(&args),
        Command::Lyapunov(args) => crate::lyapunov_cmd::lyapunov_cmd(&args),
        Command::Map(args) => crate::map_cmd::map_cmd(&args),
        Command::Merge(args) => crate::map_cmd::merge_cmd(&args),
        Command::Basins(args) => crate::basins_cmd::basins_cmd(&args),
    }
}

/// The validated form of `simulate`'s flags.
struct SimulateJob {
    params: Params,
    initial: State,
    config: RunConfig,
    units: Option<Units>,
    out: Option<(std::path::PathBuf, Format)>,
    events: Option<(std::path::PathBuf, Format)>,
    json: bool,
}

impl SimulateJob {
    fn from_args(a: &SimulateArgs) -> Result<Self> {
        let eta = a
            .model
            .eta
            .ok_or_else(|| anyhow::anyhow!("missing required argument: --eta <ETA>"))?;
        let params = Params::new(a.model.gamma, a.model.omega, eta)?;
        let initial = match (a.z0, a.zdot0) {
            (Some(z), Some(v)) => State::new(0.0, z, v)?,
            _ => State::at_rest(0.0),
        };
        let config = RunConfig {
            transient: a.transient.unwrap_or(200),
            periods: a.periods.unwrap_or(100),
            samples_per_period: a.samples_per_period().unwrap_or(64),
            admissibility: Admissibility::new(a.f_limit, a.z_limit)?,
            tolerance: a.tolerance,
        };
        config.validate()?;
        let units = Units::new(a.person_hz, a.mass_kg(), a.g)?;
        let out = match &a.out {
            Some(p) => Some((
                p.clone(),
                check_target(p, &[Format::Csv, Format::Json, Format::Parquet])?,
            )),
            None => None,
        };
        let events =
            crate::output::check_table(a.events.as_deref())?.map(|(p, f)| (p.to_path_buf(), f));
        check_distinct(&[
            ("--out", a.out.as_deref()),
            ("--events", a.events.as_deref()),
        ])?;
        Ok(SimulateJob {
            params,
            initial,
            config,
            units: a.si.then_some(units),
            out,
            events,
            json: a.json,
        })
    }
}

/// The `--json` summary of a run.
#[derive(Serialize)]
struct SimulateSummary<'a> {
    params: Params,
    state_names: [&'static str; 2],
    /// The initial state `[z, zdot]` (at `tau = 0`).
    initial: [f64; 2],
    transient: u64,
    periods: u64,
    poincare: Vec<[f64; 2]>,
    period: usize,
    regime: String,
    #[serde(skip)]
    regime_description: String,
    events_per_period: f64,
    f_min: f64,
    f_max: f64,
    z_min: f64,
    z_max: f64,
    contact_ratio: f64,
    #[serde(flatten)]
    admissible: &'a saltus::analysis::simulate::AdmissibilityReport,
    grazing_eta: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    si: Option<SiSummary>,
}

fn summary_of<'a>(run: &'a Run, units: Option<&Units>) -> Result<SimulateSummary<'a>> {
    let s = &run.summary;
    let regime = saltus::models::jumper_floor::lyapunov::classify_run(run);
    Ok(SimulateSummary {
        params: run.params,
        state_names: ["z", "zdot"],
        initial: [run.initial.z, run.initial.zdot],
        transient: run.config.transient,
        periods: run.config.periods,
        poincare: run.poincare.iter().map(|p| p.xy()).collect(),
        period: s.period,
        regime: regime.label(),
        regime_description: regime.description(),
        events_per_period: s.events_per_period,
        f_min: s.f_min,
        f_max: s.f_max,
        z_min: s.z_min,
        z_max: s.z_max,
        contact_ratio: 1.0 - s.flight_fraction,
        admissible: &s.admissible,
        grazing_eta: grazing_eta(run.params.omega, run.params.gamma)?,
        si: units.map(|u| u.si_summary(&run.params, s.z_max, s.f_min)),
    })
}

fn simulate_cmd(args: &SimulateArgs) -> Result<()> {
    if args.coupled.requested(args.model.eta) {
        return crate::scenario_cmds::simulate_coupled(args);
    }
    let job = SimulateJob::from_args(args)?;
    let run = simulate(job.params, job.initial, &job.config, &CANCEL)?;
    // Both outputs written in full, then both put in place.
    let mut outputs = Vec::new();
    if let Some((path, format)) = &job.out {
        outputs.push(match format {
            Format::Json => {
                crate::output::stage(path, |w| write_run_json(w, &run, job.units.as_ref()))?
            }
            _ => {
                crate::output::stage_table(path, *format, &run.samples_table(job.units.as_ref())?)?
            }
        });
    }
    if let Some((path, format)) = &job.events {
        outputs.push(crate::output::stage_table(
            path,
            *format,
            &run.events_table(job.units.as_ref())?,
        )?);
    }
    crate::output::commit_all(outputs)?;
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
    writeln!(w, "regime:          {}", s.regime_description)?;
    writeln!(w, "events/period:   {:.3}", s.events_per_period)?;
    writeln!(w, "contact ratio:   {:.4}", s.contact_ratio)?;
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
            "SI: y_s = {:.3} mm, rate {:.3} Hz, z_max {:.1} mm, floor amplitude {:.2} mm,",
            si.y_s_mm, si.rate_hz, si.z_max_mm, si.eta_mm
        )?;
        writeln!(
            w,
            "    floor acceleration {:.3} m/s^2 ({:.1} %g), f_min = {:.0} N per person",
            si.u0ddot_absmax_m_s2, si.u0ddot_absmax_pct_g, si.f_min_n
        )?;
    }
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
        si: units.map(|u| u.si_summary(&run.params, run.summary.z_max, run.summary.f_min)),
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
            grazing_eta: f64,
        }
        serde_json::to_writer(
            &mut out,
            &Grazing {
                omega: args.omega,
                gamma: args.gamma,
                grazing_eta: eta,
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

fn reproduce_cmd(args: &ReproduceArgs) -> Result<()> {
    if args.study == crate::cli::Study::Resonance {
        return crate::study_cmd::resonance(args);
    }
    if args.reduced {
        return Err(crate::output::Usage("--reduced needs --study resonance".into()).into());
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| "saltus-reproduce".into());
    crate::output::check_dir_target(&dir)?;
    let start = std::time::Instant::now();
    eprintln!("saltus: reproducing the paper into {} ...", dir.display());
    // Written into a staging directory and moved into place at the end; an interrupt removes it.
    let staged = crate::output::Staged::register(saltus_report::reproduce::staging_dir(&dir));
    let report = saltus_report::reproduce::reproduce(&dir, &Default::default())?;
    staged.finish(|| Ok(()))?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    writeln!(
        out,
        "wrote {} files to {} in {:.1} s; the report is {}",
        report.files.len(),
        dir.display(),
        start.elapsed().as_secs_f64(),
        dir.join("report.md").display()
    )?;
    writeln!(out, "\n{:<48} {:>16} {:>26}", "quantity", "paper", "saltus")?;
    for c in &report.comparisons {
        writeln!(out, "{:<48} {:>16} {:>26}", c.quantity, c.paper, c.saltus)?;
    }
    Ok(())
}

/// The 2-D model's `--param`: eta, omega or gamma, refused as clap refused the names it did not
/// take before `--param` took any name with `--scenario` (the same line, exit status 2).
pub(crate) fn param_2d(name: &str) -> Result<saltus::models::jumper_floor::model::SweepParam> {
    use saltus::models::jumper_floor::model::SweepParam;
    match name {
        "eta" => Ok(SweepParam::Eta),
        "omega" => Ok(SweepParam::Omega),
        "gamma" => Ok(SweepParam::Gamma),
        other => Err(crate::output::Usage(format!(
            "invalid value '{other}' for '--param <PARAM>'"
        ))
        .into()),
    }
}

/// A Newton start of the paper's model: `z,zdot` (two components), a valid state.
pub(crate) fn pair(flag: &str, g: &crate::cli::StateList) -> Result<[f64; 2]> {
    match g.0[..] {
        [z, zdot] => Ok(State::new(0.0, z, zdot).map(|s| [s.z, s.zdot])?),
        _ => Err(crate::output::Usage(format!(
            "invalid value for '{flag}': the paper's model has two state components z,zdot, not {}",
            g.0.len()
        ))
        .into()),
    }
}
