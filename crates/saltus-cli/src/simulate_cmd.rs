//! `simulate`: one run of the paper's model or of a scenario's (one structural mode or several),
//! reported from the one record both produce ([`saltus::analysis::simulate::Report`]) and
//! written through the one table builder ([`saltus::analysis::simulate::RunTables`]). The
//! kind-specific part is the model, its defaults and its text header.
//!
//! # Outputs
//! - stdout: the report's text, or with `--json` the report (docs/conventions.md, "simulate
//!   --json").
//! - `--out run.csv|run.parquet`: the samples: `tau`, `cycles`, the state, the model's extra
//!   quantities, `mode`; with `--si` then `t_s` and each column's SI columns (`z_mm`,
//!   `zdot_m_s`, `u0_mm`, `u1_mm`, `f_n` for the paper's model; `z<k>_mm`, `z<k>dot_m_s`,
//!   `w_mm`, `wdot_m_s`, `wddot_m_s2`, `wddot_pct_g`, `crowd_force_n`, `f<k>_n` for a
//!   scenario).
//! - `--out run.json`: one JSON object, the report under `summary` and the tables `samples`,
//!   `events`, `periods` and `poincare` (each an object of columns, one array per column, named
//!   as the CSV files name them).
//! - `--events ev.csv|ev.parquet`: `tau`, `cycles`, `group` (from 1), `kind` (`take-off`,
//!   `touch-down`), the state; with `--si` then `t_s` and the SI state.

use crate::cli::SimulateArgs;
use crate::output::{CANCEL, Format, Pending, check_distinct, check_target};
use anyhow::{Result, bail};
use saltus::analysis::simulate::{Admissibility, Context, Report, RunConfig, RunTables};
use saltus::engineering::scenario::Scenario;
use saltus::engineering::units::Units;
use saltus::engineering::units::si_convert;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::table::{Table, Values, run_metadata};
use serde::Serialize;
use serde::ser::SerializeMap;
use std::io::Write;
use std::path::PathBuf;

/// The checked targets of `--out` and `--events`.
struct Targets {
    out: Option<(PathBuf, Format)>,
    events: Option<(PathBuf, Format)>,
}

/// What a text summary says beside the report: its first lines (the paper's parameters, a
/// scenario's description) and each group's name.
struct Text {
    header: String,
    group_names: Vec<Option<String>>,
}

/// The command: checks the outputs, builds and runs the model (the paper's, or a scenario's
/// with `--scenario` or a one-group flag), writes `--out` and `--events`, prints the report
/// (`--json`) or its text.
pub fn simulate_cmd(a: &SimulateArgs) -> Result<()> {
    let initial = initial(a)?;
    let targets = Targets {
        out: match &a.out {
            Some(p) => Some((
                p.clone(),
                check_target(p, &[Format::Csv, Format::Json, Format::Parquet])?,
            )),
            None => None,
        },
        events: crate::output::check_table(a.events.as_deref())?.map(|(p, f)| (p.to_path_buf(), f)),
    };
    check_distinct(&[
        ("--out", a.out.as_deref()),
        ("--events", a.events.as_deref()),
    ])?;
    if a.coupled.requested(a.model.eta) {
        scenario(a, initial, &targets)
    } else {
        paper(a, initial, &targets)
    }
}

/// `--initial x1,...`, or its old spelling `--z0 Z --zdot0 V` (with a warning).
fn initial(a: &SimulateArgs) -> Result<Option<Vec<f64>>> {
    match (&a.initial, a.z0, a.zdot0) {
        (Some(x), None, None) => Ok(Some(x.0.clone())),
        (None, Some(z), Some(v)) => {
            crate::cli::deprecated("z0 --zdot0", "initial z,zdot");
            Ok(Some(vec![z, v]))
        }
        (None, None, None) => Ok(None),
        _ => Err(crate::output::Usage(
            "--initial and --z0 --zdot0 (its old spelling) cannot be used together".into(),
        )
        .into()),
    }
}

/// The paper's model: its parameters, its run configuration (200 + 100 periods, 64 samples
/// per period by default), the run with each period's Jacobian, the units layer's SI view with
/// `--si`.
fn paper(a: &SimulateArgs, initial: Option<Vec<f64>>, targets: &Targets) -> Result<()> {
    let eta = a
        .model
        .eta
        .ok_or_else(|| anyhow::anyhow!("missing required argument: --eta <ETA>"))?;
    let params = Params::new(a.model.gamma, a.model.omega, eta)?;
    let initial = match initial.as_deref() {
        None => State::at_rest(0.0),
        Some(x) => {
            let [z, zdot] = crate::commands::pair("--initial", x)?;
            State::new(0.0, z, zdot)?
        }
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
    let units = a.si.then_some(units);
    let run = saltus::models::jumper_floor::run::simulate(params, initial, &config, &CANCEL)?;
    let report = run.report(units.as_ref())?;
    let text = Text {
        header: format!(
            "gamma = {}, Omega = {}, eta = {} (grazing eta_g = {:.6})\n",
            params.gamma,
            params.omega,
            params.eta,
            report.grazing_eta.unwrap_or(f64::NAN)
        ),
        group_names: vec![None],
    };
    finish(a, targets, &report, &text, || {
        Ok(run.tables(units.as_ref())?)
    })
}

/// A scenario's model (`--scenario FILE` or the one-group flags): the file's run configuration
/// with `--transient`, `--periods` and `--samples-per-period` over it, the initial state of its
/// `[initial]` table or `--initial`, the run (one mode: with each period's Jacobian, so that
/// the regime can be chaotic; several modes, or a crowd the one-mode engine cannot decompose:
/// the crowd engine), the scenario's SI view.
fn scenario(a: &SimulateArgs, initial: Option<Vec<f64>>, targets: &Targets) -> Result<()> {
    if a.model.eta.is_some() {
        bail!(
            "--eta belongs to the paper's model (a prescribed floor); a scenario's model has a \
             structure that responds"
        );
    }
    let mut sc = crate::scenario_cmds::warned(match &a.coupled.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::one_group(&a.coupled.one_group(a.person_hz, a.mass_kg()))?,
    });
    if let Some(x) = initial {
        sc.initial = crate::commands::full_state("--initial", &x, &sc.state_names())?;
    }
    let mut config = sc.run.config();
    if let Some(t) = a.transient {
        config.transient = t;
    }
    if let Some(p) = a.periods {
        config.periods = p;
    }
    if let Some(s) = a.samples_per_period() {
        config.samples_per_period = s;
    }
    let (run, notice) = sc.simulate_with_jacobians(&config, &CANCEL)?;
    if let Some(n) = notice {
        eprintln!("saltus: warning: {n}");
    }
    let convert = si_convert(&sc.si);
    let si = sc.si_input(&convert);
    let report = run.report(Context {
        scenario: Some(&sc.file),
        title: sc.input.title.as_deref(),
        params: Some(&sc.params),
        si: Some(&si),
    });
    let text = Text {
        header: sc.describe(),
        group_names: sc.input.groups.iter().map(|g| g.name.clone()).collect(),
    };
    let table_si = a.si.then_some(&si);
    finish(a, targets, &report, &text, || {
        Ok(run.tables(table_si, None, &run_metadata("samples", &sc))?)
    })
}

/// Writes the outputs (each in full, then all put in place; the tables built only for them)
/// and prints the report.
fn finish<P: Serialize>(
    a: &SimulateArgs,
    targets: &Targets,
    report: &Report<P>,
    text: &Text,
    tables: impl FnOnce() -> Result<RunTables>,
) -> Result<()> {
    if targets.out.is_some() || targets.events.is_some() {
        let t = tables()?;
        let mut outputs: Vec<Pending> = Vec::new();
        if let Some((path, format)) = &targets.out {
            outputs.push(match format {
                Format::Json => crate::output::stage(path, |w| write_run_json(w, report, &t))?,
                _ => crate::output::stage_table(path, *format, &t.samples)?,
            });
        }
        if let Some((path, format)) = &targets.events {
            outputs.push(crate::output::stage_table(path, *format, &t.events)?);
        }
        crate::output::commit_all(outputs)?;
    }
    crate::output::print_report(a.json, report, |o, r| write_text(o, text, r))
}

/// A table as a JSON object of columns, one array per column in the table's order (a missing
/// number `null`).
struct Columns<'a>(&'a Table);

impl Serialize for Columns<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let cols = self.0.columns();
        let mut m = s.serialize_map(Some(cols.len()))?;
        for c in cols {
            match &c.values {
                Values::F64(v) => m.serialize_entry(&c.name, v)?,
                Values::OptF64(v) => m.serialize_entry(&c.name, v)?,
                Values::U64(v) => m.serialize_entry(&c.name, v)?,
                Values::Bool(v) => m.serialize_entry(&c.name, v)?,
                Values::Str(l) => {
                    let v: Vec<&str> = (0..l.keys.len()).map(|i| l.get(i)).collect();
                    m.serialize_entry(&c.name, &v)?
                }
            }
        }
        m.end()
    }
}

/// `--out run.json`: the report under `summary`, then the tables `samples`, `events`,
/// `periods` and `poincare` as objects of columns ([`Columns`]).
fn write_run_json<P: Serialize>(
    w: &mut dyn Write,
    report: &Report<P>,
    t: &RunTables,
) -> Result<()> {
    #[derive(Serialize)]
    struct RunJson<'a, P> {
        summary: &'a Report<P>,
        samples: Columns<'a>,
        events: Columns<'a>,
        periods: Columns<'a>,
        poincare: Columns<'a>,
    }
    serde_json::to_writer(
        &mut *w,
        &RunJson {
            summary: report,
            samples: Columns(&t.samples),
            events: Columns(&t.events),
            periods: Columns(&t.periods),
            poincare: Columns(&t.poincare),
        },
    )?;
    writeln!(w)?;
    Ok(())
}

/// The text summary: the header, the run's length (with a scenario the period in seconds, or
/// the windows of a crowd without a common period), the regime, events per period, the
/// contact ratio (one group), the ranges of `z` and `f` over every group and their
/// admissibility, each group's values (a model with groups), the structure's, each mode's and
/// each point's largest response, the last Poincare point, and the SI view.
fn write_text<P>(w: &mut dyn Write, text: &Text, r: &Report<P>) -> Result<()> {
    write!(w, "{}", text.header)?;
    let period_s = r.si.as_ref().map(|s| s.period_s);
    match (r.periodic, r.scenario.is_some(), period_s) {
        (false, _, _) => writeln!(
            w,
            "no common period of the forcing: {} windows of 2 pi in tau kept after {}",
            r.periods, r.transient
        )?,
        (true, true, Some(t)) => writeln!(
            w,
            "{} periods kept after a transient of {} (T = {t:.4} s)",
            r.periods, r.transient
        )?,
        _ => writeln!(
            w,
            "{} periods kept after a transient of {}",
            r.periods, r.transient
        )?,
    }
    writeln!(w, "regime:          {}", r.regime_description)?;
    writeln!(w, "events/period:   {:.3}", r.events_per_period)?;
    if let Some(c) = r.contact_ratio {
        writeln!(w, "contact ratio:   {c:.4}")?;
    }
    writeln!(w, "z range:         [{:.6}, {:.6}]", r.z_min, r.z_max)?;
    writeln!(w, "f range:         [{:.6}, {:.6}]", r.f_min, r.f_max)?;
    let ad = &r.admissible;
    writeln!(
        w,
        "admissible:      {} (f >= {}: {}, z >= {}: {})",
        if ad.ok { "yes" } else { "no" },
        ad.f_limit,
        ad.force_ok,
        ad.z_limit,
        ad.compression_ok
    )?;
    if !r.single {
        write_groups(w, text, r)?;
    }
    write_response(w, r)?;
    write_end(w, r)
}

/// Each group's contact ratio, take-offs, `f_min` and `z` range against its limits (in N and mm
/// where the run has an SI view).
fn write_groups<P>(w: &mut dyn Write, text: &Text, r: &Report<P>) -> Result<()> {
    let si = r.si.as_ref();
    {
        let ok = |b: bool| if b { "ok" } else { "exceeded" };
        for (k, g) in r.groups.iter().enumerate() {
            let name = match text.group_names.get(k).cloned().flatten() {
                Some(n) => format!("group {} ({n})", k + 1),
                None => format!("group {}", k + 1),
            };
            let gs = si.and_then(|s| s.groups.get(k));
            writeln!(
                w,
                "{name}: contact ratio {:.4}, take-offs/period {:.3}",
                g.contact_ratio, g.take_offs_per_period
            )?;
            let newtons = gs.map_or(String::new(), |s| {
                format!(" = {:.1} N per person", s.f_min_n)
            });
            writeln!(
                w,
                "  f_min {:.6} body weights{newtons} (limit {}: {})",
                g.f_min,
                g.admissible.f_limit,
                ok(g.admissible.force_ok)
            )?;
            let mm = gs.map_or(String::new(), |s| {
                format!(" = [{:.2}, {:.2}] mm", s.z_min_mm, s.z_max_mm)
            });
            writeln!(
                w,
                "  z range [{:.6}, {:.6}]{mm} (limit {}: {})",
                g.z_min,
                g.z_max,
                g.admissible.z_limit,
                ok(g.admissible.compression_ok)
            )?;
        }
    }
    Ok(())
}

/// The structure's, each mode's and each point's largest response.
fn write_response<P>(w: &mut dyn Write, r: &Report<P>) -> Result<()> {
    let si = r.si.as_ref();
    let response = |label: String,
                    wmax: f64,
                    amax: f64,
                    s: Option<&saltus::analysis::simulate::StructureSi>| {
        match s {
            Some(s) => format!(
                "{label} = {wmax:.6} = {:.3} mm, max |w''| = {amax:.6} = {:.4} m/s^2 ({:.3} %g)",
                s.w_absmax_mm, s.wddot_absmax_m_s2, s.wddot_absmax_pct_g
            ),
            None => format!("{label} = {wmax:.6}, max |w''| = {amax:.6}"),
        }
    };
    if let Some(st) = &r.structure {
        let s = si.and_then(|s| s.structure.as_ref());
        writeln!(
            w,
            "{}",
            response(
                "structure: max |w|".into(),
                st.w_max_abs,
                st.wddot_max_abs,
                s
            )
        )?;
    }
    for (j, m) in r.modes.iter().enumerate() {
        let s = si.and_then(|s| s.modes.get(j));
        let line = response(
            format!("mode {}: max |w_{}|", j + 1, j + 1),
            m.w_max_abs,
            m.wddot_max_abs,
            s,
        );
        writeln!(
            w,
            "{}",
            line.replace("max |w''|", &format!("max |w_{}''|", j + 1))
        )?;
    }
    for p in si.map_or(&[][..], |s| &s.points[..]) {
        writeln!(
            w,
            "point {}: max |sum psi_j w_j| = {:.3} mm, max |sum psi_j w_j''| = {:.4} m/s^2 ({:.3} %g)",
            p.name, p.disp_absmax_mm, p.acc_absmax_m_s2, p.acc_absmax_pct_g
        )?;
    }
    Ok(())
}

/// The last Poincare point and the SI view.
fn write_end<P>(w: &mut dyn Write, r: &Report<P>) -> Result<()> {
    let si = r.si.as_ref();
    match (r.poincare.last(), &r.state_names[..]) {
        (Some(last), [_, _]) => writeln!(
            w,
            "last Poincare:   {} = {:.12}, {}' = {:.12}",
            r.state_names[0], last[0], r.state_names[0], last[1]
        )?,
        (Some(last), names) => writeln!(
            w,
            "last Poincare:   {}",
            names
                .iter()
                .zip(last.iter())
                .map(|(n, v)| format!("{n} = {v:.12}"))
                .collect::<Vec<_>>()
                .join(", ")
        )?,
        (None, _) => {}
    }
    if let Some(s) = si {
        match (s.eta_mm, s.u0ddot_absmax_m_s2, s.u0ddot_absmax_pct_g) {
            (Some(eta), Some(acc), Some(pct)) => {
                writeln!(
                    w,
                    "SI: y_s = {:.3} mm, rate {:.3} Hz, z_max {:.1} mm, floor amplitude {:.2} mm,",
                    s.y_s_mm,
                    s.rate_hz.unwrap_or(f64::NAN),
                    s.z_max_mm,
                    eta
                )?;
                writeln!(
                    w,
                    "    floor acceleration {acc:.3} m/s^2 ({pct:.1} %g), f_min = {:.0} N per person",
                    s.f_min_n
                )?;
            }
            _ => writeln!(
                w,
                "SI: y_s = {:.3} mm, rate {:.3} Hz, z_max {:.1} mm, f_min = {:.0} N per person",
                s.y_s_mm,
                s.rate_hz.unwrap_or(f64::NAN),
                s.z_max_mm,
                s.f_min_n
            )?,
        }
    }
    Ok(())
}
