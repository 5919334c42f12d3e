//! The analyses of a scenario's coupled model: `sweep`, `orbit`, `continue`, `lyapunov`, `map`
//! and `basins` with `--scenario FILE`. Parameters are taken by name, the model's own
//! (`beta`, `mu`, `groups[2].r`, `shaker_1`, ...) or SI ones (`jump_hz`, `rate_hz`,
//! `structure_hz`, `structure_damping`, [`Scenario::model_parameter`]); outputs give the SI
//! value beside the non-dimensional one ([`Scenario::si_parameter`]).
//!
//! Each command starts where the scenario says: from its initial state (the file's `[initial]`
//! table, else the static equilibrium; a map's rows start from the model's rest state, as the
//! library starts them), with its `[run]` table's samples per period and tolerance (a sweep's
//! `--tolerance` where given); the periods discarded and kept are the command's flags, except
//! that `orbit` and `continue` find their default guess after the `[run]` transient.
//! `--plot`, `--transient auto` and the 2-D model's flags are refused with `--scenario`.

use crate::cli::{BasinsArgs, DirectionArg, MapArgs, SweepArgs, TransientArg};
use crate::output::CANCEL;
use crate::output::{Format, TABLE, check_distinct, check_target, write_table};
use anyhow::{Context, Result, bail};
use saltus::analysis::classify::{Record, RunSpec};
use saltus::analysis::sweep::{Direction, SweepPoint, check_values};
use saltus::engine::system::Hybrid;
use saltus::engine::watch::Progress;
use saltus::engineering::scenario::Scenario;
use saltus::models::jumper_structure::JumperStructure;
use saltus::table::{Labels, Table, run_metadata};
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
    fn si_name(&self) -> Option<&str> {
        self.si.as_ref().map(|(n, _)| n.as_str())
    }

    fn si_value(&self, i: usize) -> Option<f64> {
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

/// A regime transition of a sweep as JSON (docs/conventions.md): `direction`, `before`,
/// `after`, `between`.
#[derive(Serialize)]
pub(crate) struct TransitionOut<'a> {
    direction: saltus::analysis::sweep::Direction,
    before: &'a str,
    after: &'a str,
    between: [f64; 2],
}

impl<'a> TransitionOut<'a> {
    /// The transition `t`.
    pub(crate) fn of(t: &'a saltus::analysis::sweep::Transition) -> TransitionOut<'a> {
        TransitionOut {
            direction: t.direction,
            before: &t.from,
            after: &t.to,
            between: t.between,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// sweep
// ---------------------------------------------------------------------------------------------

pub fn sweep_cmd(args: &SweepArgs) -> Result<()> {
    let path = args.scenario.as_deref();
    let transient = match args.transient {
        TransientArg::Fixed(n) => n,
        TransientArg::Auto => bail!("--transient auto is not available with --scenario"),
    };
    if args.transient_cap.is_some() {
        bail!("--transient-cap needs --transient auto, which is not available with --scenario");
    }
    let loaded = load(path, &args.one_group)?;
    let s = &loaded.scenario;
    let values = saltus::analysis::sweep::values(args.from, args.to, args.steps)?;
    let param = resolve(s, &args.param, &values)?;
    let spec = run_spec(s, transient, args.keep, Some(args.tolerance));
    spec.validate()?;
    let n = values.len();
    let cfg = saltus::analysis::sweep::SweepConfig {
        param: param.model.clone(),
        values: param.values.clone(),
        direction: match args.direction {
            DirectionArg::Up => Direction::Up,
            DirectionArg::Down => Direction::Down,
            DirectionArg::Both => Direction::Both,
        },
        run: spec,
        record: Record::SAMPLED,
        auto: None,
        start: Some(s.initial.clone()),
    };
    // Refused by its memory before any work; every value is checked (each model built and
    // dropped) before any is run (and before the outputs).
    saltus::analysis::sweep::check_sweep_bytes(&loaded.model, &cfg)?;
    check_values(&loaded.model, &param.model, &param.values)?;
    let out = crate::output::check_table(args.out.as_deref())?;
    check_distinct(&[("--out", args.out.as_deref())])?;
    let dirs = if cfg.direction == Direction::Both {
        2
    } else {
        1
    };
    let bar = crate::output::progress((n * dirs) as u64, "sweep");
    // The two directions are independent: the library runs them side by side.
    let swept = saltus::analysis::sweep::sweep_with(
        &loaded.model,
        &cfg,
        None,
        &Progress::new(&CANCEL, || bar.inc(1)),
    )?;
    bar.finish_and_clear();
    // Each value with its index in `values` (the down direction runs them from the last).
    let mut runs: Vec<(&'static str, Vec<(usize, SweepPoint)>)> = Vec::with_capacity(dirs);
    if !swept.up.is_empty() {
        runs.push((
            "up",
            swept
                .up
                .into_iter()
                .map(SweepPoint::from)
                .enumerate()
                .collect(),
        ));
    }
    if !swept.down.is_empty() {
        runs.push((
            "down",
            swept
                .down
                .into_iter()
                .map(SweepPoint::from)
                .enumerate()
                .map(|(j, p)| (n - 1 - j, p))
                .collect(),
        ));
    }
    let names = loaded.model.state_names();
    let kk = loaded.model.surfaces();
    if let Some((path, format)) = out {
        let meta = run_metadata(
            "sweep",
            &serde_json::json!({
                "scenario": s,
                "param": args.param,
                "start": args.from,
                "stop": args.to,
                "steps": args.steps,
                "transient": transient,
                "periods": args.keep,
                "tolerance": args.tolerance,
            }),
        );
        write_table(
            path,
            format,
            &sweep_table(s, &param, &names, kk, &runs, meta)?,
        )?;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        #[derive(Serialize)]
        struct Point<'a> {
            direction: &'static str,
            value: f64,
            si_value: Option<f64>,
            regime: String,
            period: usize,
            lambda1: f64,
            lambda1_stderr: f64,
            events_per_period: f64,
            groups: Vec<GroupPoint>,
            x_absmax: &'a [f64],
            xdot_absmax: &'a [f64],
            poincare: &'a [Vec<f64>],
        }
        /// A group's values at a sweep point (docs/conventions.md: per-group values sit in
        /// the list `groups`, group 1 first).
        #[derive(Serialize)]
        struct GroupPoint {
            events_per_period: f64,
            contact_ratio: f64,
        }
        #[derive(Serialize)]
        struct Out<'a> {
            scenario: &'a str,
            model: &'static str,
            param: &'a str,
            si_param: Option<&'a str>,
            state_names: &'a [String],
            transient: u64,
            periods: u64,
            points: Vec<Point<'a>>,
        }
        let points = runs
            .iter()
            .flat_map(|(d, pts)| {
                pts.iter().map(|(i, p)| Point {
                    direction: d,
                    value: p.value,
                    si_value: param.si_value(*i),
                    regime: p.regime.label(),
                    period: p.period,
                    lambda1: p.lambda1,
                    lambda1_stderr: p.lambda1_stderr,
                    events_per_period: p.events_per_period,
                    groups: p
                        .group_events_per_period
                        .iter()
                        .zip(&p.contact_fraction)
                        .map(|(&e, &c)| GroupPoint {
                            events_per_period: e,
                            contact_ratio: c,
                        })
                        .collect(),
                    x_absmax: &p.max_abs_state,
                    xdot_absmax: &p.max_abs_rate,
                    poincare: &p.poincare,
                })
            })
            .collect();
        serde_json::to_writer(
            &mut out,
            &Out {
                scenario: &s.file,
                model: loaded.model.name(),
                param: &param.model,
                si_param: param.si_name(),
                state_names: &names,
                transient,
                periods: args.keep,
                points,
            },
        )?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "{}: sweep of {}{} from {} to {} in {} values",
            s.file,
            param.model,
            match param.si_name() {
                Some(n) if n != param.model => format!(" ({n})"),
                _ => String::new(),
            },
            args.from,
            args.to,
            n
        )?;
        writeln!(
            out,
            "{:>9} {:>16} {:>14} {:>10} {:>6} {:>12} {:>12} {:>14}",
            "direction",
            param.model,
            param.si_name().unwrap_or("SI"),
            "regime",
            "period",
            "lambda1",
            "max |w| mm",
            "max |w''| m/s2"
        )?;
        for (d, pts) in &runs {
            for (i, p) in pts {
                writeln!(
                    out,
                    "{d:>9} {:>16.10} {:>14} {:>10} {:>6} {:>+12.6} {:>12.4} {:>14.4}",
                    p.value,
                    param
                        .si_value(*i)
                        .map(|v| format!("{v:.6}"))
                        .unwrap_or_default(),
                    p.regime.label(),
                    p.period,
                    p.lambda1,
                    s.si.millimetres(p.max_abs_state[2 * kk]),
                    s.si.acceleration(p.max_abs_rate[2 * kk + 1]),
                )?;
            }
        }
    }
    out.flush()?;
    Ok(())
}

/// The coupled sweep's table: one row per kept Poincare point.
fn sweep_table(
    s: &Scenario,
    param: &Resolved,
    names: &[String],
    kk: usize,
    runs: &[(&'static str, Vec<(usize, SweepPoint)>)],
    metadata: Vec<(String, String)>,
) -> Result<Table> {
    let rows = || {
        runs.iter().flat_map(|(d, pts)| {
            pts.iter().flat_map(move |(i, p)| {
                p.poincare
                    .iter()
                    .enumerate()
                    .map(move |(k, q)| (*d, *i, p, k, q))
            })
        })
    };
    let f = |g: &dyn Fn(&SweepPoint) -> f64| rows().map(|r| g(r.2)).collect::<Vec<f64>>();
    let (mut direction, mut regime) = (Labels::default(), Labels::default());
    for (d, _, p, _, _) in rows() {
        direction.push(d);
        regime.push(&p.regime.label());
    }
    let state: Vec<Vec<f64>> = rows().map(|r| r.4.clone()).collect();
    let mut t = Table::new(metadata)
        .with("direction", direction)?
        .with(&param.model, f(&|p| p.value))?;
    if let Some(si) = param.si_name() {
        t.push(
            si,
            rows()
                .map(|r| param.si_value(r.1))
                .collect::<Vec<Option<f64>>>(),
        )?;
    }
    let mut t = t
        .with("regime", regime)?
        .with(
            "period",
            rows().map(|r| r.2.period as u64).collect::<Vec<u64>>(),
        )?
        .with("lambda1", f(&|p| p.lambda1))?
        .with("events_per_period", f(&|p| p.events_per_period))?
        .with(
            "w_absmax_mm",
            f(&|p| s.si.millimetres(p.max_abs_state[2 * kk])),
        )?
        .with(
            "wddot_absmax_m_s2",
            f(&|p| s.si.acceleration(p.max_abs_rate[2 * kk + 1])),
        )?
        .with("k", rows().map(|r| r.3 as u64).collect::<Vec<u64>>())?;
    t.push_rows(names, &state)?;
    Ok(t)
}

// ---------------------------------------------------------------------------------------------
// orbit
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
