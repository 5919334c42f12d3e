//! `sweep`: a bifurcation sweep in one parameter, for the paper's model and a scenario alike
//! ([`saltus::analysis::sweep`]), printed from the one report ([`Report`]) both produce.

use crate::cli::{DirectionArg, SweepArgs, TransientArg};
use crate::output::{CANCEL, write_table};
use crate::subject::Subject;
use anyhow::{Result, bail};
use saltus::analysis::classify::RunSpec;
use saltus::analysis::sweep::{AutoTransient, DEFAULT_AUTO_CAP, Direction, Report, SweepConfig};
use saltus::engine::watch::Progress;
use saltus::table::run_metadata;
use std::io::Write;

/// The command: builds the subject, sweeps (the two directions of `--direction both` in
/// parallel), writes `--out` and `--plot`, prints the report (`--json`) or its summary.
pub fn sweep_cmd(args: &SweepArgs) -> Result<()> {
    let subject = Subject::of(args.scenario.as_deref(), &args.one_group, || {
        Ok(args.base.params())
    })?;
    let (transient, auto) = transient(args)?;
    let direction = match args.direction {
        DirectionArg::Up => Direction::Up,
        DirectionArg::Down => Direction::Down,
        DirectionArg::Both => Direction::Both,
    };
    let (report, metadata) = match &subject {
        Subject::Paper(base) => paper(args, *base, transient, auto, direction)?,
        Subject::Scenario(loaded) => crate::on_model!(loaded, |sys| {
            let s = &loaded.scenario;
            let values = saltus::analysis::sweep::values(args.from, args.to, args.steps)?;
            let param = s.resolve(&args.param, &values)?;
            let run = RunSpec {
                transient,
                keep: args.keep,
                tolerance: args.tolerance,
                samples_per_period: s.run.samples_per_period,
            };
            let cfg = s.sweep_config(sys, &param, direction, run, auto)?;
            check_outputs(args)?;
            let swept = run_sweep(&cfg, |w| {
                saltus::analysis::sweep::sweep_with(sys, &cfg, None, w)
            })?;
            let metadata = run_metadata(
                "sweep",
                &serde_json::json!({
                    "scenario": s,
                    "param": args.param,
                    "start": args.from,
                    "stop": args.to,
                    "steps": args.steps,
                    "transient": transient,
                    "transient_cap": auto.map(|a| a.cap),
                    "periods": args.keep,
                    "tolerance": args.tolerance,
                }),
            );
            Ok::<_, anyhow::Error>((s.sweep_report(sys, &cfg, &param, &swept), metadata))
        })?,
    };
    if let Some((path, format)) = crate::output::check_table(args.out.as_deref())? {
        write_table(path, format, &report.table(metadata)?)?;
    }
    crate::output::print_report(args.json, &report, write_text)
}

/// The fixed transient and the automatic one of `--transient N|auto` and `--transient-cap`.
fn transient(args: &SweepArgs) -> Result<(u64, Option<AutoTransient>)> {
    match (args.transient, args.transient_cap) {
        (TransientArg::Fixed(n), None) => Ok((n, None)),
        (TransientArg::Fixed(_), Some(_)) => bail!("--transient-cap needs --transient auto"),
        (TransientArg::Auto, cap) => {
            let cap = cap.unwrap_or(DEFAULT_AUTO_CAP);
            let fixed = crate::cli::SWEEP_TRANSIENT;
            if cap < fixed {
                bail!(
                    "invalid --transient-cap = {cap}: must be at least {fixed}, the fixed part of \
                     --transient auto"
                );
            }
            Ok((fixed, Some(AutoTransient { cap })))
        }
    }
}

/// Checks the output targets, before any work.
fn check_outputs(args: &SweepArgs) -> Result<()> {
    crate::output::check_table_and_plot(args.out.as_deref(), args.plot.as_deref())
}

/// Runs `sweep` with a progress bar of the sweep's values (both directions).
fn run_sweep<T>(
    cfg: &SweepConfig,
    sweep: impl FnOnce(&dyn saltus::engine::watch::Watch) -> saltus::Result<T>,
) -> Result<T> {
    let dirs = if cfg.direction == Direction::Both {
        2
    } else {
        1
    };
    let bar = crate::output::progress((cfg.values.len() * dirs) as u64, "sweep");
    let r = sweep(&Progress::new(&CANCEL, || bar.inc(1)));
    // Cleared on an error too (a retry on the crowd engine draws its own).
    bar.finish_and_clear();
    Ok(r?)
}

/// The paper's model: its configuration (checked with the paper's parameter domains and
/// admissibility flags), the sweep, and `--plot` (the bifurcation diagram).
fn paper(
    args: &SweepArgs,
    base: saltus::models::jumper_floor::model::Params,
    transient: u64,
    auto: Option<AutoTransient>,
    direction: Direction,
) -> Result<(Report, Vec<(String, String)>)> {
    use saltus::models::jumper_floor::model::SweepParam;
    use saltus::models::jumper_floor::sweep as paper;
    let config = paper::SweepConfig {
        param: crate::commands::param_2d(&args.param)?,
        from: args.from,
        to: args.to,
        steps: args.steps,
        direction,
        base,
        transient,
        keep: args.keep,
        admissibility: saltus::analysis::simulate::Admissibility::new(args.f_limit, args.z_limit)?,
        tolerance: args.tolerance,
    };
    // The swept parameter may make the base invalid (say eta = 0 when sweeping omega): check
    // the others through the range ends.
    config.validate_with(auto)?;
    check_outputs(args)?;
    let (sys, cfg, s) = run_sweep(&config.generic(auto), |w| {
        paper::sweep_generic(&config, auto, w)
    })?;
    let report = s.report(&sys, &cfg, None, None, None);
    if let Some(path) = &args.plot {
        let swept = |p: SweepParam, v: f64| {
            if config.param == p {
                "swept".into()
            } else {
                v.to_string()
            }
        };
        let title = format!(
            "{} sweep, gamma = {}, Omega = {}, eta = {}",
            config.param.name(),
            swept(SweepParam::Gamma, base.gamma),
            swept(SweepParam::Omega, base.omega),
            swept(SweepParam::Eta, base.eta),
        );
        let result = paper::Sweep::of_generic(&config, auto, s);
        crate::output::plot_atomic(path, |p| {
            saltus_report::plot::bifurcation(&result, &title, p)
        })?;
    }
    Ok((report, paper::metadata(&config, auto)))
}

/// The summary: the range and the number of label changes, the automatic transient's use, each
/// transition, and for a model with a structure one line per value with its largest structural
/// displacement and acceleration.
fn write_text(out: &mut dyn Write, r: &Report) -> Result<()> {
    let prefix = r
        .scenario
        .as_deref()
        .map(|f| format!("{f}: "))
        .unwrap_or_default();
    // The range in the SI parameter where there is one (as an engineer asks for it), with the
    // model's values beside it.
    let range = match (&r.si_param, r.si_start, r.si_stop) {
        (Some(n), Some(a), Some(b)) => format!(
            "{n} from {a} to {b} ({} from {} to {})",
            r.param, r.start, r.stop
        ),
        _ => format!("{} from {} to {}", r.param, r.start, r.stop),
    };
    writeln!(
        out,
        "{prefix}{range} in {} values: {} label changes",
        r.steps,
        r.transitions.len()
    )?;
    if let Some(cap) = r.transient_cap {
        let used = |f: fn(u64, u64) -> u64| r.points.iter().map(|p| p.transient_used).reduce(f);
        writeln!(
            out,
            "  automatic transient: {} to {} periods; {} of {} values reached the cap of {} \
             unsettled",
            used(u64::min).unwrap_or(0),
            used(u64::max).unwrap_or(0),
            r.points.iter().filter(|p| !p.settled).count(),
            r.points.len(),
            cap
        )?;
    }
    for t in &r.transitions {
        writeln!(
            out,
            "  {:>4}: {:>8} -> {:<8} between {} and {}",
            match t.direction {
                Direction::Down => "down",
                _ => "up",
            },
            t.before,
            t.after,
            t.between[0],
            t.between[1]
        )?;
    }
    if r.points.iter().all(|p| p.w_absmax_mm.is_some()) && !r.points.is_empty() {
        writeln!(
            out,
            "{:>9} {:>16} {:>14} {:>10} {:>6} {:>12} {:>12} {:>14}",
            "direction",
            r.param,
            r.si_param.as_deref().unwrap_or("SI"),
            "regime",
            "period",
            "lambda1",
            "max |w| mm",
            "max |w''| m/s2"
        )?;
        for p in &r.points {
            writeln!(
                out,
                "{:>9} {:>16.10} {:>14} {:>10} {:>6} {:>+12.6} {:>12.4} {:>14.4}",
                p.direction,
                p.value,
                p.si_value.map(|v| format!("{v:.6}")).unwrap_or_default(),
                p.regime,
                p.period,
                p.lambda1,
                p.w_absmax_mm.unwrap_or(f64::NAN),
                p.wddot_absmax_m_s2.unwrap_or(f64::NAN),
            )?;
        }
    }
    Ok(())
}
