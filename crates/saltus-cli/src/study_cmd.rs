//! `saltus reproduce --study resonance`: the resonance study of issue 13 (`saltus::engineering::study`),
//! with a progress bar on a terminal.

use crate::cli::ReproduceArgs;
use crate::output::CANCEL;
use anyhow::Result;
use saltus::engine::watch::Progress;
use saltus::engineering::study::StudyConfig;
use saltus_report::study as report;
use std::io::Write;

/// Runs the study into `--out` (default `saltus-resonance`) and prints where the report is and
/// its answer in a few lines.
pub fn resonance(args: &ReproduceArgs) -> Result<()> {
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| "saltus-resonance".into());
    crate::output::check_dir_target(&dir)?;
    let cfg = if args.reduced {
        StudyConfig::reduced()
    } else {
        StudyConfig::default()
    };
    cfg.validate()?;
    eprintln!(
        "saltus: the resonance study ({} cases) into {} ...",
        cfg.cases().len(),
        dir.display()
    );
    let bar = crate::output::progress(cfg.work_units(), "resonance study");
    // Written into a staging directory and moved into place at the end; an interrupt removes it.
    let staged = crate::output::Staged::register(saltus_report::reproduce::staging_dir(&dir));
    let written = report::study(&dir, &cfg, &Progress::new(&CANCEL, || bar.inc(1)))?;
    staged.finish(|| Ok(()))?;
    bar.finish_and_clear();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    writeln!(
        out,
        "wrote {} files to {} in {:.1} s; the report is {}",
        written.files.len(),
        dir.display(),
        written.study.seconds,
        dir.join("report.md").display()
    )?;
    for line in report::summary_lines(&written.study) {
        writeln!(out, "- {line}")?;
    }
    Ok(())
}
