//! `saltus assess SCENARIO`: the engineer's assessment of a scenario ([`saltus::engineering::assess`]), and
//! its sweeps over a parameter (`--sweep NAME:FROM:TO:N`). The report, figures and data go to
//! `--out DIR` through a staging directory moved into place at the end; a summary goes to stdout.

use crate::cli::AssessArgs;
use crate::output::CANCEL;
use crate::output::{Staged, check_dir_target, progress};
use anyhow::{Context, Result, bail};
use saltus::engine::watch::Progress;
use saltus::engineering::assess::{
    AssessOptions, Assessment, Limit, ScenarioAssessment, ScenarioSweep, Sweep, assess_scenario,
    sweep_scenario,
};
use saltus::engineering::scenario::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `NAME:FROM:TO:N`.
fn parse_sweep(spec: &str) -> Result<(String, Vec<f64>)> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [name, from, to, n] = parts[..] else {
        bail!("invalid --sweep {spec}: expected NAME:FROM:TO:N, e.g. jump_hz:1.5:3.5:201");
    };
    let num = |what: &str, v: &str| -> Result<f64> {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| anyhow::anyhow!("invalid --sweep {spec}: {what} '{v}' is not a number"))
    };
    let (from, to) = (num("FROM", from)?, num("TO", to)?);
    let n: usize = n
        .trim()
        .parse()
        .ok()
        .filter(|&n| (1..=saltus::analysis::sweep::MAX_VALUES).contains(&n))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "invalid --sweep {spec}: N '{n}' must be a whole number in 1..={}",
                saltus::analysis::sweep::MAX_VALUES
            )
        })?;
    if n > 1 && to <= from {
        bail!("invalid --sweep {spec}: FROM must be below TO");
    }
    let values = if n == 1 {
        vec![from]
    } else {
        saltus::analysis::sweep::values(from, to, n)?
    };
    Ok((name.trim().to_string(), values))
}

fn options(args: &AssessArgs) -> Result<AssessOptions> {
    let mut o = AssessOptions {
        duration_s: args.duration_s,
        lead_s: args.lead_s,
        sample_rate_hz: args.sample_rate_hz,
        ..AssessOptions::default()
    };
    for spec in &args.limits {
        let Some((key, value)) = spec.split_once('=') else {
            bail!("invalid --limit {spec}: expected KEY=VALUE, e.g. wddot_wb_rms1s_max_m_s2=0.74");
        };
        let v: f64 = value
            .trim()
            .parse()
            .with_context(|| format!("invalid --limit {spec}: '{value}' is not a number"))?;
        let (key, v) = match Limit::renamed(key.trim(), v) {
            Some((new, nv)) => {
                eprintln!(
                    "saltus: warning: --limit {}={value} is deprecated, use --limit {new}={nv}",
                    key.trim()
                );
                (new, nv)
            }
            None => (key.trim(), v),
        };
        Limit::set(&mut o.limits, key, v)?;
    }
    o.validate()?;
    Ok(o)
}

/// Runs `saltus assess`.
pub fn assess_cmd(args: &AssessArgs) -> Result<()> {
    let opts = options(args)?;
    let swept = args.sweep.as_deref().map(parse_sweep).transpose()?;
    if let Some(dir) = &args.out {
        check_dir_target(dir)?;
    }
    let sc = crate::scenario_cmds::warned(Scenario::load(&args.scenario)?);
    let stdout = std::io::stdout();
    let mut o = stdout.lock();
    match swept {
        None => {
            let (a, notice) = assess_scenario(&sc, &opts, &CANCEL)?;
            if let Some(n) = notice {
                eprintln!("saltus: warning: {n}");
            }
            let a = match a {
                ScenarioAssessment::Modes(a) => return write_modes(&sc, &a, args, &mut o),
                ScenarioAssessment::One(a) => a,
            };
            // The scenario's warnings are printed on load; the assessment's own here.
            for w in a.warnings.iter().skip(sc.warnings().len()) {
                eprintln!("saltus: warning: {w}");
            }
            if let Some(dir) = &args.out {
                write_dir(dir, |stage| write_assessment(stage, &a, &args.figure))?;
            }
            if args.json {
                serde_json::to_writer(&mut o, &a)?;
                writeln!(o)?;
            } else {
                write_summary(&mut o, &a)?;
            }
        }
        Some((name, values)) => {
            let (s, notice) = with_progress(values.len(), |watch| {
                sweep_scenario(&sc, &name, &values, &opts, watch)
            })?;
            if let Some(n) = notice {
                eprintln!("saltus: warning: {n}");
            }
            let s = match s {
                ScenarioSweep::Modes(s) => return write_modes_sweep(&s, args, &mut o),
                ScenarioSweep::One(s) => s,
            };
            warn_each(&s.warnings);
            if let Some(dir) = &args.out {
                write_dir(dir, |stage| write_sweep(stage, &s, &args.figure))?;
            }
            if args.json {
                serde_json::to_writer(&mut o, &s)?;
                writeln!(o)?;
            } else {
                write_sweep_summary(&mut o, &s)?;
            }
        }
    }
    o.flush()?;
    Ok(())
}

/// `saltus assess --sweep` of a scenario of several modes
/// ([`saltus::engineering::modal_sweep::sweep`]): `sweep.json`, `sweep.csv`, the figure and
/// `report.md` in `--out`, the summary (or `--json`) on stdout.
fn write_modes_sweep(
    s: &saltus::engineering::modal_sweep::ModalSweep,
    args: &AssessArgs,
    o: &mut dyn Write,
) -> Result<()> {
    warn_each(&s.warnings);
    if let Some(dir) = &args.out {
        write_dir(dir, |stage| {
            write_sweep_files(
                stage,
                s,
                &s.table()?,
                &args.figure,
                |path| saltus_report::plot::modal_assessment_sweep(s, &s.parameter, path),
                |figure| s.markdown(Some(figure)),
            )
        })?;
    }
    if args.json {
        serde_json::to_writer(&mut *o, s)?;
        writeln!(o)?;
        return Ok(());
    }
    let heads: Vec<String> = s.points.iter().map(|p| format!("wb_rms1s@{p}")).collect();
    let rate = s.parameter != "rate_hz";
    write!(o, "{:>12}", s.parameter)?;
    if rate {
        write!(o, " {:>10}", "rate_hz")?;
    }
    for h in &heads {
        write!(o, " {h:>16}")?;
    }
    writeln!(o, " {:>10}  regime", "dlf1")?;
    for r in &s.rows {
        write!(o, "{:>12.6}", r.value)?;
        if rate {
            write!(o, " {:>10.4}", r.rate_hz)?;
        }
        for v in &r.points {
            write!(o, " {:>16.4}", v.max_rms_wb)?;
        }
        let dlf1 = r
            .dlfs
            .first()
            .and_then(|d| d.as_ref())
            .and_then(|d| d.first().copied())
            .unwrap_or(f64::NAN);
        writeln!(o, " {dlf1:>10.4}  {}", r.regime)?;
    }
    Ok(())
}

/// The output of `saltus assess` of a scenario of several modes ([`saltus::engineering::modes::assess`]):
/// `report.md` and `assessment.json` in `--out`, the summary (or `--json`) on stdout.
fn write_modes(
    sc: &Scenario,
    a: &saltus::engineering::modes::ModalAssessment,
    args: &AssessArgs,
    o: &mut dyn Write,
) -> Result<()> {
    for w in a.warnings.iter().skip(sc.warnings().len()) {
        eprintln!("saltus: warning: {w}");
    }
    if let Some(dir) = &args.out {
        write_dir(dir, |stage| write_modal_assessment(stage, a, &args.figure))?;
    }
    if args.json {
        serde_json::to_writer(&mut *o, a)?;
        writeln!(o)?;
    } else {
        writeln!(
            o,
            "{}: {} modes, regime {}, admissible {}, every check passed {}",
            a.file,
            a.modes.empty.len(),
            a.regime,
            if a.admissible { "yes" } else { "no" },
            if a.pass { "yes" } else { "no" }
        )?;
        for (j, e) in a.modes.empty.iter().enumerate() {
            let oc = a.modes.occupied.get(a.modes.structure_modes[j]);
            writeln!(
                o,
                "mode {}: empty {:.4} Hz, {:.4}; occupied {}",
                j + 1,
                e.natural_hz,
                e.damping_ratio,
                oc.map_or("-".to_string(), |m| format!(
                    "{:.4} Hz, {:.4}",
                    m.natural_hz, m.damping_ratio
                ))
            )?;
        }
        for p in &a.points {
            let v = &p.vibration;
            let failed: Vec<&str> = p
                .checks
                .iter()
                .filter(|c| !c.pass)
                .map(|c| c.limit.key.as_str())
                .collect();
            writeln!(
                o,
                "point {}: peak {:.4} m/s^2 ({:.3} %g), max 1-s RMS Wb {:.4} m/s^2, VDV Wb {:.4}; {}",
                p.name,
                v.peak_acceleration,
                v.peak_acceleration_percent_g,
                v.max_rms_wb,
                v.vdv_wb,
                if failed.is_empty() {
                    "all checks pass".to_string()
                } else {
                    format!("fails {}", failed.join(", "))
                }
            )?;
        }
        for g in &a.groups {
            let join = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            writeln!(
                o,
                "{}: contact ratio {:.4}, take-offs/period {:.3}, peak compression {:.1} N per person ({:.3} bw), {}",
                g.name,
                g.contact_ratio,
                g.take_offs_per_period,
                -g.f_min_n,
                -g.f_min,
                match (&g.dlfs, &g.drop_out) {
                    (Some(d), Some(r)) => format!("DLFs {} (drop-out {})", join(d), join(r)),
                    _ => "no DLFs (the rates share no common period)".to_string(),
                }
            )?;
        }
    }
    o.flush()?;
    Ok(())
}

/// Writes the files `fill` makes through [`saltus_report::reproduce::write_staged`], the staging
/// directory registered so that an interrupt removes it.
fn write_dir(dir: &Path, fill: impl FnOnce(&Path) -> Result<Vec<PathBuf>>) -> Result<()> {
    let staged = Staged::register(saltus_report::reproduce::staging_dir(dir));
    let mut failure = None;
    let written = saltus_report::reproduce::write_staged(dir, |stage| {
        fill(stage).map_err(|e| {
            let message = format!("{e:#}");
            failure = Some(e);
            saltus::Error::Directory {
                path: dir.display().to_string(),
                message,
            }
        })
    });
    staged.finish(|| match (written, failure) {
        (Ok(_), _) => Ok(()),
        (Err(_), Some(e)) => Err(e),
        (Err(e), None) => Err(e.into()),
    })
}

fn write_file(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<PathBuf> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    fill(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path.to_path_buf())
}

/// Writes `table` as CSV to `path` and its metadata to the sidecar `<path>.json`
/// ([`crate::output::sidecar`]), as every CSV the CLI writes has one; both go into the staging
/// directory, which is moved into place as a whole.
fn write_csv_table(path: &Path, table: &saltus::table::Table) -> Result<Vec<PathBuf>> {
    let side = crate::output::sidecar(path);
    let json = crate::output::sidecar_json(table)?;
    Ok(vec![
        write_file(path, |w| Ok(table.write_csv(w)?))?,
        write_file(&side, |w| Ok(w.write_all(&json)?))?,
    ])
}

fn write_assessment(stage: &Path, a: &Assessment, ext: &str) -> Result<Vec<PathBuf>> {
    write_assessment_files(
        stage,
        a,
        &a.history_table()?,
        ext,
        |path| saltus_report::plot::assessment(a, path),
        |figure| a.markdown(Some(figure)),
    )
}

/// [`write_assessment`] of an assessment of several modes: the same files.
fn write_modal_assessment(
    stage: &Path,
    a: &saltus::engineering::modes::ModalAssessment,
    ext: &str,
) -> Result<Vec<PathBuf>> {
    write_assessment_files(
        stage,
        a,
        &a.history_table()?,
        ext,
        |path| saltus_report::plot::modal_assessment(a, path),
        |figure| a.markdown(Some(figure)),
    )
}

/// `assessment.json` (`a`), `time_history.csv` (`table`, with its sidecar), the figure
/// `time_history.<ext>` (`draw`) and `report.md` (`report` of the figure's name) into `stage`.
fn write_assessment_files(
    stage: &Path,
    a: &impl serde::Serialize,
    table: &saltus::table::Table,
    ext: &str,
    draw: impl FnOnce(&Path) -> saltus::Result<()>,
    report: impl FnOnce(&str) -> String,
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    files.push(write_file(&stage.join("assessment.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, a)?;
        writeln!(w)?;
        Ok(())
    })?);
    files.extend(write_csv_table(&stage.join("time_history.csv"), table)?);
    let figure = format!("time_history.{ext}");
    draw(&stage.join(&figure))?;
    files.push(stage.join(&figure));
    files.push(write_file(&stage.join("report.md"), |w| {
        w.write_all(report(&figure).as_bytes())?;
        Ok(())
    })?);
    Ok(files)
}

fn write_sweep(stage: &Path, s: &Sweep, ext: &str) -> Result<Vec<PathBuf>> {
    write_sweep_files(
        stage,
        s,
        &s.table()?,
        ext,
        |path| saltus_report::plot::assessment_sweep(s, &s.parameter, path),
        |figure| s.markdown(Some(figure)),
    )
}

/// The files of an assessment sweep (of one mode or several) in `stage`: `sweep.json` (`s`),
/// `sweep.csv` (`table`, with its sidecar), the figure `sweep.<ext>` (`draw`) and `report.md`
/// (`markdown` of the figure's file name).
fn write_sweep_files<S: serde::Serialize>(
    stage: &Path,
    s: &S,
    table: &saltus::table::Table,
    ext: &str,
    draw: impl FnOnce(&Path) -> saltus::Result<()>,
    markdown: impl FnOnce(&str) -> String,
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    files.push(write_file(&stage.join("sweep.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, s)?;
        writeln!(w)?;
        Ok(())
    })?);
    files.extend(write_csv_table(&stage.join("sweep.csv"), table)?);
    let figure = format!("sweep.{ext}");
    draw(&stage.join(&figure))?;
    files.push(stage.join(&figure));
    files.push(write_file(&stage.join("report.md"), |w| {
        w.write_all(markdown(&figure).as_bytes())?;
        Ok(())
    })?);
    Ok(files)
}

/// Runs an assessment sweep of `n` values with a progress bar, cancelled by Ctrl-C.
fn with_progress<T>(
    n: usize,
    run: impl FnOnce(&dyn saltus::engine::watch::Watch) -> saltus::Result<T>,
) -> Result<T> {
    let bar = progress(n as u64, "assess sweep");
    let r = run(&Progress::new(&CANCEL, || bar.inc(1)))?;
    bar.finish_and_clear();
    Ok(r)
}

/// Prints each of a sweep's warnings (each value's beyond the scenario's, printed on load),
/// once each.
fn warn_each(warnings: &[String]) {
    for w in warnings {
        eprintln!("saltus: warning: {w}");
    }
}

fn write_summary(o: &mut dyn Write, a: &Assessment) -> Result<()> {
    write!(o, "{}", a.scenario)?;
    let m = &a.modes;
    writeln!(
        o,
        "assessment of {} ({}), jumping at {:.4} Hz, window {:.1} s after {} periods",
        a.title.as_deref().unwrap_or("untitled"),
        a.file,
        a.rate_hz,
        a.periods as f64 * a.period_s,
        a.transient_periods
    )?;
    if let Some(s) = m.occupied.get(m.structure_mode) {
        writeln!(
            o,
            "structure: empty {:.4} Hz, {:.4}; occupied {:.4} Hz, {:.4} (added mass {:.0} kg)",
            m.empty.natural_hz,
            m.empty.damping_ratio,
            s.natural_hz,
            s.damping_ratio,
            m.added_mass_kg
        )?;
    }
    let v = &a.vibration;
    writeln!(
        o,
        "vibration: peak {:.3} m/s^2 ({:.2} %g), max 1-s RMS {:.3} (Wb {:.3}, Wk {:.3}) m/s^2, VDV Wb {:.3} m/s^1.75, peak displacement {:.2} mm",
        v.peak_acceleration,
        v.peak_acceleration_percent_g,
        v.max_rms,
        v.max_rms_wb,
        v.max_rms_wk,
        v.vdv_wb,
        v.peak_displacement_mm
    )?;
    writeln!(
        o,
        "regime: {} (lambda1 {:.4} per period)",
        a.regime.label, a.regime.lambda1
    )?;
    for g in &a.groups {
        let dl: Vec<String> = g.dlfs.iter().map(|x| format!("{x:.3}")).collect();
        let dr: Vec<String> = g.drop_out.iter().map(|x| format!("{x:.3}")).collect();
        writeln!(
            o,
            "{}: contact ratio {:.3}, jump {:.1} mm, peak compression {:.0} N per person ({:.2} bw), DLFs {} (drop-out {}){}",
            g.name,
            g.contact_ratio,
            g.jump_height_mm,
            -g.f_min_n,
            -g.f_min,
            dl.join(", "),
            dr.join(", "),
            if g.admissible { "" } else { ", NOT admissible" }
        )?;
    }
    for c in &a.checks {
        writeln!(
            o,
            "{:<5} {:<17} {:>10.4} {} {} {} (margin {:+.1} %)",
            if c.pass { "pass" } else { "FAIL" },
            c.limit.key,
            c.value,
            c.limit.quantity.relation(),
            c.limit.value,
            c.limit.quantity.unit(),
            100.0 * c.margin
        )?;
    }
    Ok(())
}

fn write_sweep_summary(o: &mut dyn Write, s: &Sweep) -> Result<()> {
    writeln!(
        o,
        "{:>12} {:>10} {:>12} {:>10} {:>10}  regime",
        s.parameter, "rate_hz", "rms_1s_wb", "peak_%g", "dlf1"
    )?;
    for r in &s.rows {
        writeln!(
            o,
            "{:>12.6} {:>10.4} {:>12.4} {:>10.3} {:>10.4}  {}",
            r.value,
            r.rate_hz,
            r.vibration.max_rms_wb,
            r.vibration.peak_acceleration_percent_g,
            r.dlfs[0].first().copied().unwrap_or(f64::NAN),
            r.regime.label
        )?;
    }
    Ok(())
}
