//! The commands: validate raw flags into library types, run, report.

use crate::cli::{Cli, Command, GrazingArgs, ReproduceArgs};
use anyhow::Result;
use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::State;
use serde::Serialize;
use std::io::Write;

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => crate::simulate_cmd::simulate_cmd(&args),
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
    saltus::models::jumper_floor::model::SweepParam::from_name(name).ok_or_else(|| {
        crate::output::Usage(format!("invalid value '{name}' for '--param <PARAM>'")).into()
    })
}

/// A state of the paper's model given by `flag` (a Newton start, an initial state): `z,zdot`
/// (two components), a valid state.
pub(crate) fn pair(flag: &str, g: &[f64]) -> Result<[f64; 2]> {
    match g[..] {
        [z, zdot] => Ok(State::new(0.0, z, zdot).map(|s| [s.z, s.zdot])?),
        _ => Err(crate::output::Usage(format!(
            "invalid value for '{flag}': the paper's model has two state components z,zdot, not {}",
            g.len()
        ))
        .into()),
    }
}

/// A state of a scenario's model given by `flag` (`--initial`, `--guess`): every one of its
/// components, named by `names` in the message when the count is wrong (a usage error, as
/// [`pair`]'s for the paper's model).
pub(crate) fn full_state(flag: &str, g: &[f64], names: &[String]) -> Result<Vec<f64>> {
    if g.len() != names.len() {
        return Err(crate::output::Usage(format!(
            "invalid value for '{flag}': the scenario's model has {} state components {}, not {}",
            names.len(),
            names.join(","),
            g.len()
        ))
        .into());
    }
    Ok(g.to_vec())
}
