//! The commands: validate raw flags into library types, run, report.

use crate::cli::{BasinsArgs, Cli, Command, GrazingArgs, MapArgs, MergeArgs, ReproduceArgs};
use crate::output::CANCEL;
use crate::output::{TABLE, check_distinct, check_target, write_table};
use crate::scenario_analyses as sa;
use anyhow::Result;
use saltus::analysis::simulate::Admissibility;
use saltus::engine::watch::Progress;
use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::{Params, State};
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
        Command::Map(args) if args.scenario.is_some() || args.one_group.requested() => {
            sa::map_cmd(&args)
        }
        Command::Map(args) => map_cmd(&args),
        Command::Merge(args) => merge_cmd(&args),
        Command::Basins(args) if args.scenario.is_some() || args.one_group.requested() => {
            sa::basins_cmd(&args)
        }
        Command::Basins(args) => {
            sa::only_with_scenario(&[
                ("--slice <I,J>", args.slice.is_some()),
                ("--i-range <I_RANGE>", args.i_range.is_some()),
                ("--j-range <J_RANGE>", args.j_range.is_some()),
            ])?;
            basins_cmd(&args)
        }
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

fn param_named(name: &str) -> Result<saltus::models::jumper_floor::model::SweepParam> {
    use saltus::models::jumper_floor::model::SweepParam;
    match name {
        "eta" => Ok(SweepParam::Eta),
        "omega" => Ok(SweepParam::Omega),
        "gamma" => Ok(SweepParam::Gamma),
        other => anyhow::bail!("unknown parameter '{other}' (use eta, omega or gamma)"),
    }
}

fn map_cmd(args: &MapArgs) -> Result<()> {
    use saltus::models::jumper_floor::map::{Axis, MapConfig, compute_rows, shard_rows, to_text};
    let axis = |a: &(String, f64, f64, usize)| -> Result<Axis> {
        Ok(Axis {
            param: param_named(&a.0)?,
            from: a.1,
            to: a.2,
            n: a.3,
        })
    };
    let cfg = MapConfig {
        x: axis(&args.x)?,
        y: axis(&args.y)?,
        base: args.base.params(),
        transient: args.transient,
        keep: args.keep,
        fresh: args.fresh,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    cfg.validate()?;
    let rows = match &args.shard {
        Some(s) => {
            let (k, n) = s
                .split_once('/')
                .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)))
                .ok_or_else(|| anyhow::anyhow!("invalid shard '{s}': use K/N"))?;
            shard_rows(&cfg, k, n)?
        }
        None => 0..cfg.y.n,
    };
    let out = crate::output::check_table(args.out.as_deref())?;
    if let Some(p) = &args.plot {
        crate::output::check_plot_target(p)?;
    }
    check_distinct(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    let bar = crate::output::progress((rows.len() * cfg.x.n) as u64, "map");
    let cells = compute_rows(&cfg, rows.clone(), &Progress::new(&CANCEL, || bar.inc(1)))?;
    bar.finish_and_clear();
    let text = to_text(&cfg, &cells);
    match out {
        Some((path, format)) => crate::output::write_map(path, format, &text)?,
        None if args.plot.is_none() => {
            // A plain CSV (no header line: a file keeps that in its metadata).
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            out.write_all(crate::output::map_csv(&text).as_bytes())?;
            out.flush()?;
        }
        None => {}
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "Regimes, gamma = {}, {} x {} points",
            args.base.gamma,
            cfg.x.n,
            rows.len()
        );
        crate::output::plot_atomic(path, |p| {
            saltus_report::plot::regime_map(&cfg, &cells, &title, p)
        })?;
    }
    Ok(())
}

fn merge_cmd(args: &MergeArgs) -> Result<()> {
    let format = check_target(&args.out, TABLE)?;
    let texts = args
        .shards
        .iter()
        .map(|p| crate::output::read_map(p))
        .collect::<Result<Vec<_>>>()?;
    let names: Vec<String> = args
        .shards
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let shards: Vec<(&str, &str)> = names
        .iter()
        .zip(&texts)
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    // Maps of any hybrid model (`map --scenario`) have their own header.
    let merged = saltus::models::jumper_floor::map::merge_any_named(&shards)
        .map_err(|e| file_lines(e, &args.shards))?;
    crate::output::write_map(&args.out, format, &merged)?;
    Ok(())
}

/// An error of [`saltus::models::jumper_floor::map::merge_any_named`], which numbers the lines
/// of a shard's text (its header line first, then its CSV), in the files' terms: a problem of
/// the header is its metadata's (a CSV's sidecar, a Parquet file's footer), line `n` of the text
/// is line `n - 1` of the CSV (the column names line 1), as is the line of another shard that
/// the problem names.
fn file_lines(e: saltus::Error, shards: &[std::path::PathBuf]) -> anyhow::Error {
    let saltus::Error::Shard {
        file,
        line,
        problem,
    } = e
    else {
        return e.into();
    };
    let csv = |name: &str| {
        shards
            .iter()
            .find(|p| p.display().to_string() == name)
            .is_some_and(|p| crate::output::format_of(p) == crate::output::Format::Csv)
    };
    // "row iy = 1 is also in OTHER, line N"
    let problem = match problem.rsplit_once(", line ") {
        Some((head, n)) if head.contains(" is also in ") => match n.parse::<usize>() {
            Ok(n) if n > 1 => format!("{head}, line {}", n - 1),
            _ => problem,
        },
        _ => problem,
    };
    if line <= 1 {
        let place = if csv(&file) {
            crate::output::sidecar(std::path::Path::new(&file))
                .display()
                .to_string()
        } else {
            file
        };
        anyhow::anyhow!("{place}: {problem}")
    } else {
        anyhow::anyhow!("{file}:{}: {problem}", line - 1)
    }
}

fn basins_cmd(args: &BasinsArgs) -> Result<()> {
    use saltus::models::jumper_floor::map::{BasinConfig, basins};
    let params = Params::new(args.model.gamma, args.model.omega, args.model.eta())?;
    if let Some(p) = &args.plot {
        crate::output::check_plot_target(p)?;
    }
    let out = crate::output::check_table(args.out.as_deref())?;
    check_distinct(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    // Clap requires both without --scenario (an empty range, rejected, if not).
    let (z, zdot) = (args.z.unwrap_or_default(), args.zdot.unwrap_or_default());
    let cfg = BasinConfig {
        params,
        z,
        zdot,
        transient: args.transient,
        keep: args.keep,
    };
    cfg.validate()?;
    let bar = crate::output::progress((z.2 * zdot.2) as u64, "basins");
    let b = basins(&cfg, &Progress::new(&CANCEL, || bar.inc(1)))?;
    bar.finish_and_clear();
    if let Some((path, format)) = out {
        write_table(path, format, &b.table()?)?;
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "Basins of attraction, Omega = {}, eta = {}",
            params.omega, params.eta
        );
        crate::output::plot_atomic(path, |p| saltus_report::plot::basin_map(&b, &title, p))?;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        #[derive(Serialize)]
        struct A {
            attractor: usize,
            regime: String,
            count: usize,
            bounds: [f64; 4],
            mean: [f64; 2],
        }
        #[derive(Serialize)]
        struct Out {
            params: Params,
            attractors: Vec<A>,
            ids: Vec<usize>,
        }
        let attractors = b
            .attractors
            .iter()
            .map(|a| A {
                attractor: a.id + 1,
                regime: a.regime.label(),
                count: a.count,
                bounds: a.bounds,
                mean: a.mean,
            })
            .collect();
        serde_json::to_writer(
            &mut out,
            &Out {
                params,
                attractors,
                ids: b.ids.iter().map(|&i| i + 1).collect(),
            },
        )?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "{} attractors on {} initial conditions:",
            b.attractors.len(),
            b.ids.len()
        )?;
        for a in &b.attractors {
            writeln!(
                out,
                "  {}: {:<12} {:>6} points, z in [{:.3}, {:.3}], z' in [{:.3}, {:.3}]",
                a.id + 1,
                a.regime.label(),
                a.count,
                a.bounds[0],
                a.bounds[1],
                a.bounds[2],
                a.bounds[3]
            )?;
        }
    }
    Ok(())
}
