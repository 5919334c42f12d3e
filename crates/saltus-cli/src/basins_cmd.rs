//! `basins`: which attractor each initial condition of a grid on a slice of the state goes to,
//! for the paper's model (slice `z,zdot` by default) and a scenario alike
//! ([`saltus::analysis::map::Basins`]: one record, one table, one JSON). Only the model and its
//! defaults differ by kind: the paper's grid varies both its components, a scenario's two of
//! them with the others at the scenario's initial state.

use crate::cli::BasinsArgs;
use crate::output::{CANCEL, write_table};
use crate::subject::Subject;
use anyhow::{Context, Result, bail};
use saltus::analysis::classify::RunSpec;
use saltus::analysis::map::{BasinConfig, Basins};
use saltus::engine::system::Hybrid;
use saltus::engine::watch::Progress;
use saltus::models::jumper_floor::model::Params;
use serde::Serialize;
use std::io::Write;

/// The command: builds the subject and its grid, computes the basins, writes `--out` and the
/// paper's `--plot`, prints the JSON (`--json`) or the summary.
pub fn basins_cmd(args: &BasinsArgs) -> Result<()> {
    let m = &args.model;
    let subject = Subject::of(args.scenario.as_deref(), &args.one_group, || {
        Params::new(m.gamma, m.omega, m.eta())
    })?;
    let (ri, rj) = (args.i_range, args.j_range);
    match &subject {
        Subject::Paper(params) => {
            use saltus::models::jumper_floor::map as paper;
            let slice = args.slice.as_deref().unwrap_or("z,zdot");
            let sys = saltus::models::jumper_floor::JumperFloor::new(*params)?;
            if slice_of(&sys.state_names(), slice)? != (0, 1) {
                bail!(
                    "invalid --slice '{slice}': the paper's model's grid varies z along a row and \
                     zdot from row to row (--slice z,zdot)"
                );
            }
            check_outputs(args)?;
            let cfg = paper::BasinConfig {
                params: *params,
                z: ri,
                zdot: rj,
                transient: args.transient,
                keep: args.keep,
            };
            cfg.validate()?;
            let bar = crate::output::progress((ri.2 * rj.2) as u64, "basins");
            let (sys, b) = paper::basins_generic(&cfg, &Progress::new(&CANCEL, || bar.inc(1)))?;
            bar.finish_and_clear();
            let context = Model {
                scenario: None,
                params,
                base: sys.rest_state(),
                si: None,
            };
            report(args, &sys, &b, &context)?;
            if let Some(path) = &args.plot {
                let title = format!(
                    "Basins of attraction, Omega = {}, eta = {}",
                    params.omega, params.eta
                );
                let b = paper::Basins::of_generic(&cfg, &b);
                crate::output::plot_atomic(path, |p| {
                    saltus_report::plot::basin_map(&b, &title, p)
                })?;
            }
            Ok(())
        }
        Subject::Scenario(loaded) => crate::on_model!(loaded, |sys| {
            let s = &loaded.scenario;
            let slice = args
                .slice
                .as_deref()
                .context("--scenario needs --slice I,J")?;
            // By the scenario's names (`w`, `wdot` for one mode), which index the state of
            // either engine alike.
            let (i, j) = slice_of(&s.state_names(), slice)?;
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
            check_outputs(args)?;
            let bar = crate::output::progress((ri.2 * rj.2) as u64, "basins");
            let b =
                saltus::analysis::map::basins(sys, &cfg, &Progress::new(&CANCEL, || bar.inc(1)));
            // Cleared on an error too (a retry on the crowd engine draws its own).
            bar.finish_and_clear();
            let b = b?;
            let (_, si_state) = s.si_state();
            let state_si = |k: usize, v: f64| si_state(k, v).0;
            let mm = |v: f64| s.si.millimetres(v);
            let context = Model {
                scenario: Some(&s.file),
                params: &s.params,
                base: s.initial.clone(),
                si: Some(Si {
                    state: &state_si,
                    millimetres: &mm,
                    structure: 2 * sys.surfaces(),
                }),
            };
            report(args, sys, &b, &context)
        }),
    }
}

/// Checks the output targets, before any work.
fn check_outputs(args: &BasinsArgs) -> Result<()> {
    crate::output::check_table_and_plot(args.out.as_deref(), args.plot.as_deref())
}

/// The two components of `--slice I,J` of a state named `names`, each by name (`w`, `z1dot`)
/// or 0-based index.
fn slice_of(names: &[String], slice: &str) -> Result<(usize, usize)> {
    let (i, j) = slice
        .split_once(',')
        .ok_or_else(|| anyhow::anyhow!("invalid --slice '{slice}': use I,J"))?;
    Ok((component(names, i)?, component(names, j)?))
}

/// A state component by name or 0-based index.
fn component(names: &[String], c: &str) -> Result<usize> {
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

/// A scenario's SI view: a state component's value in SI (mm, m/s), the structure's
/// displacement in mm, and the index of `w` in the state.
struct Si<'a> {
    state: &'a dyn Fn(usize, f64) -> f64,
    millimetres: &'a dyn Fn(f64) -> f64,
    structure: usize,
}

/// What the report says of the model beside the basins (its file, parameters, base state and SI
/// view).
struct Model<'a, P> {
    scenario: Option<&'a str>,
    params: &'a P,
    /// The state the components outside the slice are fixed at.
    base: Vec<f64>,
    si: Option<Si<'a>>,
}

/// One attractor of the JSON.
#[derive(Serialize)]
struct AttractorOut<'a> {
    attractor: usize,
    regime: String,
    period: usize,
    count: usize,
    bounds: &'a [[f64; 2]],
    mean: &'a [f64],
    #[serde(skip_serializing_if = "Option::is_none")]
    mean_si: Option<Vec<f64>>,
}

/// The JSON of `--json` (docs/conventions.md, `basins`).
#[derive(Serialize)]
struct BasinsOut<'a, P> {
    #[serde(skip_serializing_if = "Option::is_none")]
    scenario: Option<&'a str>,
    model: &'static str,
    params: &'a P,
    state_names: &'a [String],
    slice: [&'a str; 2],
    i_range: (f64, f64, usize),
    j_range: (f64, f64, usize),
    base: &'a [f64],
    transient: u64,
    periods: u64,
    attractors: Vec<AttractorOut<'a>>,
    ids: Vec<usize>,
}

/// Writes `--out` (the one table, [`Basins::table`]) and prints the JSON or the summary.
fn report<S: Hybrid, P: Serialize>(
    args: &BasinsArgs,
    sys: &S,
    b: &Basins,
    c: &Model<P>,
) -> Result<()> {
    let names = sys.state_names();
    let (i, j) = (b.config.a.0, b.config.b.0);
    let out = BasinsOut {
        scenario: c.scenario,
        model: sys.name(),
        params: c.params,
        state_names: &names,
        slice: [&names[i], &names[j]],
        i_range: b.config.a.1,
        j_range: b.config.b.1,
        base: &c.base,
        transient: b.config.run.transient,
        periods: b.config.run.keep,
        attractors: b
            .attractors
            .iter()
            .map(|a| AttractorOut {
                attractor: a.id + 1,
                regime: a.regime.label(),
                period: a.period,
                count: a.count,
                bounds: &a.bounds,
                mean: &a.mean,
                mean_si: c.si.as_ref().map(|si| {
                    a.mean
                        .iter()
                        .enumerate()
                        .map(|(k, &v)| (si.state)(k, v))
                        .collect()
                }),
            })
            .collect(),
        ids: b.cells.iter().map(|x| x.id + 1).collect(),
    };
    if let Some((path, format)) = crate::output::check_table(args.out.as_deref())? {
        // The configuration: everything of the JSON but its results.
        let mut config = serde_json::to_value(&out)?;
        if let Some(o) = config.as_object_mut() {
            o.remove("attractors");
            o.remove("ids");
            o.insert("tolerance".into(), b.config.run.tolerance.into());
        }
        let meta = saltus::table::run_metadata("basins", &config);
        write_table(path, format, &b.table([&names[i], &names[j]], meta)?)?;
    }
    crate::output::print_report(args.json, &out, |o, r| write_text(o, r, b, c))
}

/// The summary: the attractors found, each with its label, its number of initial conditions
/// and the range of the slice's two components over its Poincare points (and of the structure's
/// displacement in mm, for a model with a structure).
fn write_text<P>(out: &mut dyn Write, r: &BasinsOut<P>, b: &Basins, c: &Model<P>) -> Result<()> {
    let prefix = r.scenario.map(|f| format!("{f}: ")).unwrap_or_default();
    let (i, j) = (b.config.a.0, b.config.b.0);
    writeln!(
        out,
        "{prefix}{} attractors on {} initial conditions ({} x {}, {} and {}):",
        b.attractors.len(),
        b.cells.len(),
        r.i_range.2,
        r.j_range.2,
        r.slice[0],
        r.slice[1]
    )?;
    for a in &b.attractors {
        let mut line = format!(
            "  {}: {:<12} {:>6} points, {} in [{:.4}, {:.4}], {} in [{:.4}, {:.4}]",
            a.id + 1,
            a.regime.label(),
            a.count,
            r.slice[0],
            a.bounds[i][0],
            a.bounds[i][1],
            r.slice[1],
            a.bounds[j][0],
            a.bounds[j][1],
        );
        if let Some(si) = &c.si {
            let w = a.bounds[si.structure];
            line += &format!(
                ", w in [{:.3}, {:.3}] mm",
                (si.millimetres)(w[0]),
                (si.millimetres)(w[1])
            );
        }
        writeln!(out, "{line}")?;
    }
    Ok(())
}
