//! A scenario's coupled model for the analyses (`sweep`, `orbit`, `continuation`, `lyapunov`:
//! their one command each is in its own module; `map` and `basins` here) with `--scenario
//! FILE`. Parameters are taken by name, the model's own (`beta`, `mu`, `groups[2].r`,
//! `shaker_1`, ...) or SI ones (`jump_hz`, `rate_hz`, `structure_hz`, `structure_damping`,
//! [`Scenario::model_parameter`]); outputs give the SI value beside the non-dimensional one
//! ([`Scenario::si_parameter`]).
//!
//! Each command starts where the scenario says: from its initial state (the file's `[initial]`
//! table, else the static equilibrium; a map's rows start from the model's rest state, as the
//! library starts them), with its `[run]` table's samples per period and tolerance (a sweep's
//! `--tolerance` where given); the periods discarded and kept are the command's flags, except
//! that `orbit` and `continue` find their default guess after the `[run]` transient.
//! `--plot` and the 2-D model's flags are refused with `--scenario`.

use crate::cli::{BasinsArgs, MapArgs};
use crate::output::CANCEL;
use crate::output::{Format, TABLE, check_target, write_table};
use anyhow::{Context, Result, bail};
use saltus::analysis::classify::RunSpec;
use saltus::engine::system::Hybrid;
use saltus::engine::watch::Progress;
use saltus::engineering::scenario::Scenario;
use saltus::models::jumper_structure::JumperStructure;
use saltus::table::run_metadata;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Refuses the flags of `flags` that are given without `--scenario` (clap lets a flag that
/// requires `--scenario` through when a flag that conflicts with `--scenario` is given).
pub fn only_with_scenario(flags: &[(&str, bool)]) -> Result<()> {
    match flags.iter().find(|(_, given)| *given) {
        Some((flag, _)) => Err(crate::output::Usage(format!(
            "the argument '{flag}' requires '--scenario <FILE>'"
        ))
        .into()),
        None => Ok(()),
    }
}

/// A loaded scenario and its model.
pub struct Loaded {
    pub scenario: Scenario,
    pub model: JumperStructure,
}

/// The scenario of `--scenario FILE`, or of the one-group flags.
pub(crate) fn load(
    path: Option<&Path>,
    one_group: &crate::scenario_cmds::OneGroupArgs,
) -> Result<Loaded> {
    let scenario = crate::scenario_cmds::warned(match path {
        Some(p) => Scenario::load(p)?,
        None => one_group.scenario()?,
    });
    let model = scenario.model()?;
    Ok(Loaded { scenario, model })
}

/// A parameter asked for on the command line, resolved: the model's name and values, and the
/// SI name and values where it has them.
pub(crate) struct Resolved {
    pub(crate) model: String,
    pub(crate) values: Vec<f64>,
    si: Option<(String, Vec<f64>)>,
}

impl Resolved {
    pub(crate) fn si_name(&self) -> Option<&str> {
        self.si.as_ref().map(|(n, _)| n.as_str())
    }

    pub(crate) fn si_value(&self, i: usize) -> Option<f64> {
        self.si.as_ref().map(|(_, v)| v[i])
    }
}

/// The column (and JSON) name of an SI parameter: `rate_hz` for its alias `jump_hz`
/// (docs/conventions.md, rule 1: one quantity has one name), the name itself otherwise.
pub(crate) fn si_column(name: &str) -> String {
    match name {
        "jump_hz" => "rate_hz".to_string(),
        n => n.to_string(),
    }
}

/// Resolves `asked` at `values` (in the asked units).
pub(crate) fn resolve(s: &Scenario, asked: &str, values: &[f64]) -> Result<Resolved> {
    let probe = values.first().copied().unwrap_or(1.0);
    let (model, _) = s.model_parameter(asked, probe)?;
    let mapped = values
        .iter()
        .map(|&v| s.model_parameter(asked, v).map(|(_, x)| x))
        .collect::<saltus::Result<Vec<f64>>>()?;
    let si = if model != asked {
        // An SI name: its values exactly as given.
        Some((si_column(asked), values.to_vec()))
    } else {
        let si: Option<Vec<(String, f64)>> =
            mapped.iter().map(|&v| s.si_parameter(&model, v)).collect();
        si.and_then(|v| {
            let name = v.first().map(|(n, _)| n.clone())?;
            Some((si_column(&name), v.into_iter().map(|(_, x)| x).collect()))
        })
    };
    Ok(Resolved {
        model,
        values: mapped,
        si,
    })
}

/// The SI value of state component `i` of the coupled model: displacements (even `i`) in mm,
/// velocities (odd `i`) in m/s.
fn state_si(s: &Scenario, i: usize, v: f64) -> (f64, &'static str) {
    if i % 2 == 0 {
        (s.si.millimetres(v), "mm")
    } else {
        (s.si.metres_per_second(v), "m/s")
    }
}

/// The Poincare point (at `tau = 0`) after the scenario's transient from its initial state, at
/// `sys`: the default start of Newton.
pub(crate) fn settled_point(loaded: &Loaded, sys: &JumperStructure) -> Result<Vec<f64>> {
    let n = u32::try_from(loaded.scenario.run.transient.max(1)).unwrap_or(u32::MAX);
    Ok(saltus::analysis::section::map_n(sys, 0.0, &loaded.scenario.initial, n, false, &CANCEL)?.x)
}

/// The run of each value or cell: `transient` and `keep` periods, the scenario's samples and
/// tolerance (unless given).
fn run_spec(s: &Scenario, transient: u64, keep: u64, tolerance: Option<f64>) -> RunSpec {
    RunSpec {
        transient,
        keep,
        tolerance: tolerance.unwrap_or(s.run.tolerance),
        samples_per_period: s.run.samples_per_period,
    }
}

// ---------------------------------------------------------------------------------------------
// helpers of the commands of both model kinds
// ---------------------------------------------------------------------------------------------

pub(crate) fn check_state(sys: &JumperStructure, flag: &str, x: &[f64]) -> Result<()> {
    if x.len() != sys.dim() {
        bail!(
            "{flag} has {} components, the state has {} ({})",
            x.len(),
            sys.dim(),
            sys.state_names().join(", ")
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// map
// ---------------------------------------------------------------------------------------------

pub fn map_cmd(args: &MapArgs) -> Result<()> {
    use saltus::analysis::map::{Axis, MapConfig, compute_rows, shard_rows, to_text_with};
    let path = args.scenario.as_deref();
    let loaded = load(path, &args.one_group)?;
    let s = &loaded.scenario;
    let sys = &loaded.model;
    let axis = |a: &(String, f64, f64, usize)| -> Result<(Axis, Resolved)> {
        let r = resolve(s, &a.0, &[a.1, a.2])?;
        Ok((Axis::new(&r.model, r.values[0], r.values[1], a.3), r))
    };
    let (x, xr) = axis(&args.x)?;
    let (y, yr) = axis(&args.y)?;
    let cfg = MapConfig {
        x,
        y,
        run: run_spec(s, args.transient, args.keep, None),
        fresh: args.fresh,
    };
    cfg.validate(sys)?;
    let rows = match &args.shard {
        Some(sh) => {
            let (k, n) = sh
                .split_once('/')
                .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)))
                .ok_or_else(|| anyhow::anyhow!("invalid shard '{sh}': use K/N"))?;
            shard_rows(&cfg, k, n)?
        }
        None => 0..cfg.y.n,
    };
    let format = match &args.out {
        Some(p) => check_target(p, TABLE)?,
        None => Format::Csv,
    };
    let bar = crate::output::progress((rows.len() * cfg.x.n) as u64, "map");
    let cells = compute_rows(
        sys,
        &cfg,
        rows.clone(),
        &Progress::new(&CANCEL, || bar.inc(1)),
    )?;
    bar.finish_and_clear();
    // The header identifies the whole run: the model, and every input of the scenario.
    let source = saltus::engineering::identity::scenario_source(s);
    let text = to_text_with(sys, &cfg, &source, &cells);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match &args.out {
        Some(p) => {
            crate::output::write_map(p, format, &text)?;
            // The text is the library's (so that shards merge); the SI ranges are said here.
            let range = |a: &Axis, r: &Resolved| {
                let si = match &r.si {
                    Some((n, v)) if n != &a.param => format!(" ({n} {} to {})", v[0], v[1]),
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
                range(&cfg.x, &xr),
                range(&cfg.y, &yr)
            )?;
        }
        // A plain CSV (no header line: a file keeps that in its metadata).
        None => out.write_all(crate::output::map_csv(&text).as_bytes())?,
    }
    out.flush()?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// basins
// ---------------------------------------------------------------------------------------------

/// A state component by name (`w`, `z1dot`) or 0-based index.
fn component(sys: &JumperStructure, c: &str) -> Result<usize> {
    let names = sys.state_names();
    let c = c.trim();
    if let Some(i) = names.iter().position(|n| n == c) {
        return Ok(i);
    }
    match c.parse::<usize>() {
        Ok(i) if i < names.len() => Ok(i),
        _ => bail!(
            "invalid --slice component '{c}': use a name or an index 0..{} of {}",
            names.len() - 1,
            names.join(", ")
        ),
    }
}

pub fn basins_cmd(args: &BasinsArgs) -> Result<()> {
    use saltus::analysis::map::{BasinConfig, basins};
    let path = args.scenario.as_deref();
    let loaded = load(path, &args.one_group)?;
    let s = &loaded.scenario;
    let sys = &loaded.model;
    let slice = args
        .slice
        .as_deref()
        .context("--scenario needs --slice I,J")?;
    let (i, j) = slice
        .split_once(',')
        .ok_or_else(|| anyhow::anyhow!("invalid --slice '{slice}': use I,J"))?;
    let (i, j) = (component(sys, i)?, component(sys, j)?);
    let (Some(ri), Some(rj)) = (args.i_range, args.j_range) else {
        bail!("--scenario needs --i-range and --j-range");
    };
    let cfg = BasinConfig {
        base: Some(s.initial.clone()),
        a: (i, ri),
        b: (j, rj),
        run: RunSpec {
            transient: args.transient,
            keep: args.keep,
            tolerance: s.run.tolerance,
            samples_per_period: 0,
        },
    };
    cfg.validate(sys)?;
    let out = crate::output::check_table(args.out.as_deref())?;
    let bar = crate::output::progress((ri.2 * rj.2) as u64, "basins");
    let b = basins(sys, &cfg, &Progress::new(&CANCEL, || bar.inc(1)))?;
    bar.finish_and_clear();
    if let Some((path, format)) = out {
        let meta = run_metadata(
            "basins",
            &serde_json::json!({"scenario": s, "slice": slice, "config": &cfg}),
        );
        let names = sys.state_names();
        write_table(path, format, &b.table([&names[i], &names[j]], meta)?)?;
    }
    let names = sys.state_names();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        #[derive(Serialize)]
        struct A<'a> {
            attractor: usize,
            regime: String,
            period: usize,
            count: usize,
            bounds: &'a [[f64; 2]],
            mean: &'a [f64],
            mean_si: Vec<f64>,
        }
        #[derive(Serialize)]
        struct Out<'a> {
            scenario: &'a str,
            model: &'static str,
            state_names: &'a [String],
            slice: [&'a str; 2],
            i_range: (f64, f64, usize),
            j_range: (f64, f64, usize),
            base: &'a [f64],
            attractors: Vec<A<'a>>,
            ids: Vec<usize>,
        }
        serde_json::to_writer(
            &mut out,
            &Out {
                scenario: &s.file,
                model: sys.name(),
                state_names: &names,
                slice: [&names[i], &names[j]],
                i_range: ri,
                j_range: rj,
                base: &s.initial,
                attractors: b
                    .attractors
                    .iter()
                    .map(|a| A {
                        attractor: a.id + 1,
                        regime: a.regime.label(),
                        period: a.period,
                        count: a.count,
                        bounds: &a.bounds,
                        mean: &a.mean,
                        mean_si: a
                            .mean
                            .iter()
                            .enumerate()
                            .map(|(k, &v)| state_si(s, k, v).0)
                            .collect(),
                    })
                    .collect(),
                ids: b.cells.iter().map(|c| c.id + 1).collect(),
            },
        )?;
        writeln!(out)?;
    } else {
        let kk = sys.surfaces();
        writeln!(
            out,
            "{}: {} attractors on {} initial conditions ({} x {}, {} and {}):",
            s.file,
            b.attractors.len(),
            b.cells.len(),
            ri.2,
            rj.2,
            names[i],
            names[j]
        )?;
        for a in &b.attractors {
            let w = a.bounds[2 * kk];
            writeln!(
                out,
                "  {}: {:<12} {:>6} points, {} in [{:.4}, {:.4}], {} in [{:.4}, {:.4}], w in [{:.3}, {:.3}] mm",
                a.id + 1,
                a.regime.label(),
                a.count,
                names[i],
                a.bounds[i][0],
                a.bounds[i][1],
                names[j],
                a.bounds[j][0],
                a.bounds[j][1],
                s.si.millimetres(w[0]),
                s.si.millimetres(w[1])
            )?;
        }
    }
    out.flush()?;
    Ok(())
}
