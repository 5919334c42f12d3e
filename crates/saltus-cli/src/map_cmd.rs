//! `map` and `merge`: a regime map in two parameters, for the paper's model and a scenario alike
//! ([`saltus::analysis::map`]: one record, one text and file format), and the join of its
//! shards. Only the model and its axes differ by kind: the paper's axes are `gamma`, `omega`,
//! `eta` with the paper's admissibility limits, a scenario's any parameter by name (or an SI
//! one: `rate_hz`, `structure_hz`, ...) with its `[run]` table's limits, tolerance and samples.

use crate::cli::{MapArgs, MergeArgs};
use crate::output::{CANCEL, TABLE, check_target};
use crate::subject::Subject;
use anyhow::Result;
use saltus::analysis::classify::RunSpec;
use saltus::analysis::map::{Axis, Cell, MapConfig, shard_rows};
use saltus::engine::watch::Progress;
use saltus::engineering::scenario::Resolved;
use std::io::Write;
use std::ops::Range;

/// The command: builds the subject and its map, computes the rows of `--shard` (all of them
/// by default), writes `--out` (or the CSV to stdout) and the paper's `--plot`.
pub fn map_cmd(args: &MapArgs) -> Result<()> {
    let subject = Subject::of(args.scenario.as_deref(), &args.one_group, || {
        Ok(args.base.params())
    })?;
    match &subject {
        Subject::Paper(base) => {
            use saltus::models::jumper_floor::map as paper;
            let axis = |a: &(String, f64, f64, usize)| paper::Axis::named(&a.0, a.1, a.2, a.3);
            // The paper's rules (one kept period allowed), then the one map of its model.
            let cfg = paper::MapConfig::new(
                axis(&args.x)?,
                axis(&args.y)?,
                *base,
                args.transient,
                args.keep,
                args.fresh,
            )?;
            let (sys, generic) = cfg.generic()?;
            let rows = rows(args, &generic)?;
            check_outputs(args)?;
            let cells = compute(&generic, &rows, |w| {
                paper::compute_rows(&cfg, rows.clone(), w)
            })?;
            let text = saltus::analysis::map::to_text(&sys, &generic, &cells);
            write(args, &text, &generic, &rows, [None, None])?;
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
        Subject::Scenario(loaded) => crate::on_model!(loaded, |sys| {
            let s = &loaded.scenario;
            let axis = |a: &(String, f64, f64, usize)| -> Result<(Axis, Resolved)> {
                let r = s.resolve(&a.0, &[a.1, a.2])?;
                Ok((Axis::new(&r.model, r.values[0], r.values[1], a.3), r))
            };
            let (x, xr) = axis(&args.x)?;
            let (y, yr) = axis(&args.y)?;
            let cfg = MapConfig {
                x,
                y,
                run: RunSpec {
                    transient: args.transient,
                    keep: args.keep,
                    tolerance: s.run.tolerance,
                    samples_per_period: s.run.samples_per_period,
                },
                fresh: args.fresh,
                limits: s.run.admissibility,
            };
            cfg.validate(sys)?;
            let rows = rows(args, &cfg)?;
            check_outputs(args)?;
            let cells = compute(&cfg, &rows, |w| {
                saltus::analysis::map::compute_rows(sys, &cfg, rows.clone(), w)
            })?;
            // The header identifies the whole run: the model, and every input of the scenario.
            let source = saltus::engineering::identity::scenario_source(s);
            let text = saltus::analysis::map::to_text_with(sys, &cfg, &source, &cells);
            write(args, &text, &cfg, &rows, [Some(&xr), Some(&yr)])
        }),
    }
}

/// The rows of `--shard K/N`, all of them without it.
fn rows(args: &MapArgs, cfg: &MapConfig) -> Result<Range<usize>> {
    Ok(match &args.shard {
        Some(s) => {
            let (k, n) = s
                .split_once('/')
                .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)))
                .ok_or_else(|| anyhow::anyhow!("invalid shard '{s}': use K/N"))?;
            shard_rows(cfg, k, n)?
        }
        None => 0..cfg.y.n,
    })
}

/// Checks the output targets, before any work.
fn check_outputs(args: &MapArgs) -> Result<()> {
    crate::output::check_table_and_plot(args.out.as_deref(), args.plot.as_deref())
}

/// Runs `compute` with a progress bar of the cells of `rows`.
fn compute(
    cfg: &MapConfig,
    rows: &Range<usize>,
    compute: impl FnOnce(&dyn saltus::engine::watch::Watch) -> saltus::Result<Vec<Vec<Cell>>>,
) -> Result<Vec<Vec<Cell>>> {
    let bar = crate::output::progress((rows.len() * cfg.x.n) as u64, "map");
    let cells = compute(&Progress::new(&CANCEL, || bar.inc(1)));
    // Cleared on an error too (a retry on the crowd engine draws its own).
    bar.finish_and_clear();
    Ok(cells?)
}

/// Writes the map's text to `--out` with a line that says what was written (the SI ranges of
/// the axes beside the model's, where `si` has them), or its CSV to stdout without `--out`
/// (unless only `--plot` is asked for).
fn write(
    args: &MapArgs,
    text: &str,
    cfg: &MapConfig,
    rows: &Range<usize>,
    si: [Option<&Resolved>; 2],
) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match crate::output::check_table(args.out.as_deref())? {
        Some((p, format)) => {
            crate::output::write_map(p, format, text)?;
            // The text is the library's (so that shards merge); the SI ranges are said here.
            let range = |a: &Axis, r: Option<&Resolved>| {
                let si = match r.and_then(|r| r.si_name().map(|n| (n, r))) {
                    Some((n, r)) if n != a.param => format!(
                        " ({n} {} to {})",
                        r.si_value(0).unwrap_or(f64::NAN),
                        r.si_value(1).unwrap_or(f64::NAN)
                    ),
                    _ => String::new(),
                };
                format!("{} = {} to {}{si} in {}", a.param, a.from, a.to, a.n)
            };
            writeln!(
                out,
                "wrote {}: rows {}..{} of {}; x: {}; y: {}",
                p.display(),
                rows.start,
                rows.end,
                cfg.y.n,
                range(&cfg.x, si[0]),
                range(&cfg.y, si[1])
            )?;
        }
        // A plain CSV (no header line: a file keeps that in its metadata).
        None if args.plot.is_none() => {
            out.write_all(crate::output::map_csv(text).as_bytes())?;
        }
        None => {}
    }
    out.flush()?;
    Ok(())
}

/// `merge`: joins map shards of any model (their files' one format) into the whole map.
pub fn merge_cmd(args: &MergeArgs) -> Result<()> {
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
    let merged =
        saltus::analysis::map::merge_named(&shards).map_err(|e| file_lines(e, &args.shards))?;
    crate::output::write_map(&args.out, format, &merged)?;
    Ok(())
}

/// An error of [`saltus::analysis::map::merge_named`], which numbers the lines of a shard's
/// text (its header line first, then its CSV), in the files' terms: a problem of the header is
/// its metadata's (a CSV's sidecar, a Parquet file's footer), line `n` of the text is line
/// `n - 1` of the CSV (the column names line 1), as is the line of another shard that the
/// problem names.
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
