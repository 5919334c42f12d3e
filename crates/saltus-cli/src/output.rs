//! Output files: written to a temporary file beside the target and renamed into place, so a
//! failure never leaves a partial file. Temporary files and directories are registered while
//! they live, so that an interrupt (SIGINT, SIGTERM, SIGHUP) removes them before the program
//! exits; outputs get the permissions the umask gives, as any other new file.

use anyhow::{Context, Result, bail};
use saltus::engine::watch::Cancel;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Exit status after an interrupt, as a shell reports a SIGINT (128 + 2).
pub const INTERRUPTED: i32 = 130;

/// The temporary files and directories alive now. The interrupt handler takes the lock, removes
/// them and exits while holding it, so a path is either removed by it or renamed into place
/// (under the lock) by the writer, never both and never neither.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The library's cancel flag of this process, set by the interrupt handler: every long
/// computation the commands run watches it, stops at its next check (within a forcing period, a
/// Newton or continuation step, a cell or value) and returns [`saltus::Error::Cancelled`], so
/// the command ends through its error path (its staged outputs removed as on any failure) and
/// `main` exits with [`INTERRUPTED`].
pub static CANCEL: Cancel = Cancel::new();

/// How long the interrupt handler waits, after setting [`CANCEL`], for the command to return
/// through its error path before it removes the live temporary paths and exits itself (for a
/// command busy where nothing checks the flag: writing a large file, say).
const GRACE: std::time::Duration = std::time::Duration::from_secs(1);

/// Installs the interrupt handler: it sets [`CANCEL`], gives the command [`GRACE`] to return
/// through its error path, then removes the live temporary paths and exits with
/// [`INTERRUPTED`].
pub fn install_interrupt_handler() -> Result<()> {
    ctrlc::set_handler(|| {
        CANCEL.cancel();
        std::thread::sleep(GRACE);
        let paths = live();
        for p in paths.iter() {
            remove_path(p);
        }
        std::process::exit(INTERRUPTED);
    })
    .context("cannot install the interrupt handler")
}

/// Removes a temporary file, or a temporary directory with its contents (retrying, as another
/// thread may be writing into it at the moment of an interrupt).
fn remove_path(p: &Path) {
    if p.is_dir() {
        for _ in 0..5 {
            if std::fs::remove_dir_all(p).is_ok() || !p.exists() {
                break;
            }
        }
    } else {
        let _ = std::fs::remove_file(p);
    }
}

/// A registered temporary path: removed when dropped unless [`Staged::finish`] put it in place.
pub struct Staged {
    path: PathBuf,
    done: bool,
}

impl Staged {
    /// Runs `create`, which creates a temporary path and returns it, and registers the path, both
    /// under the registry's lock, so that an interrupt cannot come between them.
    pub fn create<T>(create: impl FnOnce() -> Result<(PathBuf, T)>) -> Result<(Self, T)> {
        let mut paths = live();
        let (path, value) = create()?;
        paths.push(path.clone());
        Ok((Staged { path, done: false }, value))
    }

    /// Registers `path`, which the caller is about to create.
    pub fn register(path: PathBuf) -> Self {
        live().push(path.clone());
        Staged { path, done: false }
    }

    /// Runs `commit` (which moves the temporary path into place) under the registry's lock and,
    /// if it succeeded, unregisters the path; if it failed, the path is removed.
    pub fn finish<T>(mut self, commit: impl FnOnce() -> Result<T>) -> Result<T> {
        let result = {
            let mut paths = live();
            let result = commit();
            if result.is_ok() {
                paths.retain(|p| p != &self.path);
            }
            result
        };
        self.done = result.is_ok();
        result
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let mut paths = live();
            remove_path(&self.path);
            paths.retain(|p| p != &self.path);
        }
    }
}

/// Output formats, chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Csv,
    Json,
    Parquet,
}

impl Format {
    const ALL: [Format; 3] = [Format::Csv, Format::Json, Format::Parquet];

    fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Json => "json",
            Format::Parquet => "parquet",
        }
    }
}

/// The format of an existing file by its extension: Parquet for `.parquet` (any case), CSV
/// otherwise (how `merge` reads a shard).
pub fn format_of(path: &Path) -> Format {
    let parquet = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    if parquet {
        Format::Parquet
    } else {
        Format::Csv
    }
}

/// The tabular formats: CSV or Parquet.
pub const TABLE: &[Format] = &[Format::Csv, Format::Parquet];

/// Checks before any work that `path` can be written: an extension of one of the `allowed`
/// formats, an existing parent directory in which a file can be created.
pub fn check_target(path: &Path, allowed: &[Format]) -> Result<Format> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let names: Vec<String> = allowed
        .iter()
        .map(|f| format!(".{}", f.extension()))
        .collect();
    let names = match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    };
    let Some(format) = Format::ALL
        .into_iter()
        .find(|f| ext.eq_ignore_ascii_case(f.extension()))
    else {
        bail!(
            "cannot write {}: unknown extension (use {names})",
            path.display()
        );
    };
    if !allowed.contains(&format) {
        bail!(
            "cannot write {}: this output must be {names}",
            path.display()
        );
    }
    check_dir(path)?;
    Ok(format)
}

/// [`check_target`] of an optional table output (CSV or Parquet): the path with its format.
pub fn check_table(path: Option<&Path>) -> Result<Option<(&Path, Format)>> {
    path.map(|p| Ok((p, check_target(p, TABLE)?))).transpose()
}

/// Writes `table` atomically to `path` ([`stage`], then [`Pending::commit`]), as CSV or Parquet
/// by `format`.
pub fn write_table(path: &Path, format: Format, table: &saltus::table::Table) -> Result<()> {
    stage_table(path, format, table)?.commit()
}

/// The target's directory must exist and take a new file (found by creating and removing one),
/// and the target must not be a directory.
fn check_dir(path: &Path) -> Result<()> {
    let dir = parent_dir(path);
    if !dir.exists() {
        bail!(
            "cannot write {}: directory {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if !dir.is_dir() {
        bail!(
            "cannot write {}: {} is not a directory",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!("cannot write {}: it is a directory", path.display());
    }
    probe_dir(&dir).with_context(|| format!("cannot write {}", path.display()))
}

/// Creates (and removes) a file in `dir`: whether outputs can be created there, whatever the
/// reason they could not (permissions, a read-only file system, a pseudo-file system).
pub fn probe_dir(dir: &Path) -> Result<()> {
    use std::os::unix::fs::OpenOptionsExt;
    let path = dir.join(format!(".saltus-probe-{}.tmp", std::process::id()));
    let (_probe, _) = Staged::create(|| {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o666)
            .open(&path)
            .with_context(|| format!("cannot create a file in {}", dir.display()))?;
        Ok((path.clone(), file))
    })?;
    Ok(())
}

/// Checks before any work that the directory `dir` can be written, existing or not: it is a
/// directory if it exists, and its nearest existing ancestor is a directory that takes a new file.
pub fn check_dir_target(dir: &Path) -> Result<()> {
    let fail = |why: String| anyhow::anyhow!("cannot create directory {}: {why}", dir.display());
    if dir.exists() {
        if !dir.is_dir() {
            return Err(fail("it is not a directory".into()));
        }
        return probe_dir(dir).map_err(|e| fail(format!("{:#}", e)));
    }
    let mut ancestor = parent_dir(dir);
    while !ancestor.exists() {
        ancestor = parent_dir(&ancestor);
    }
    if !ancestor.is_dir() {
        return Err(fail(format!("{} is not a directory", ancestor.display())));
    }
    probe_dir(&ancestor).map_err(|e| fail(format!("{:#}", e)))
}

/// Two outputs must not name one file (as `run.csv` and `./run.csv` do, or `run.csv.json` and
/// the sidecar of `run.csv`): the second write would replace the first. `outputs` are (flag, path) pairs; two paths are one file if their
/// directories are (after resolving links) and their names are the same.
pub fn check_distinct(outputs: &[(&str, Option<&Path>)]) -> Result<()> {
    let key = |p: &Path| {
        let dir = parent_dir(p);
        let dir = dir.canonicalize().unwrap_or(dir);
        dir.join(p.file_name().unwrap_or(p.as_os_str()))
    };
    // A CSV output writes its sidecar too, which no other output may name.
    let sidecars: Vec<(String, PathBuf)> = outputs
        .iter()
        .filter_map(|&(flag, p)| p.map(|p| (flag, p)))
        .filter(|(_, p)| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")))
        .map(|(flag, p)| (format!("the sidecar of {flag}"), sidecar(p)))
        .collect();
    let given: Vec<(&str, &Path, PathBuf)> = outputs
        .iter()
        .filter_map(|&(flag, p)| p.map(|p| (flag, p, key(p))))
        .chain(
            sidecars
                .iter()
                .map(|(f, p)| (f.as_str(), p.as_path(), key(p))),
        )
        .collect();
    for (i, (flag_a, a, key_a)) in given.iter().enumerate() {
        if let Some((flag_b, b, _)) = given[i + 1..].iter().find(|(_, _, k)| k == key_a) {
            bail!(
                "{flag_a} {} and {flag_b} {} name the same file: give each output its own",
                a.display(),
                b.display()
            );
        }
    }
    Ok(())
}

/// Temporary files: hidden, `.saltus-*`, created with mode 0666 less the umask (tempfile's
/// default, 0600, would make every output private).
fn temp_builder(suffix: &str) -> tempfile::Builder<'static, '_> {
    use std::os::unix::fs::PermissionsExt;
    let mut b = tempfile::Builder::new();
    b.prefix(".saltus-")
        .suffix(suffix)
        .permissions(std::fs::Permissions::from_mode(0o666));
    b
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// An output written in full into a temporary file beside its target, not yet in place: a
/// command with several outputs stages them all, then commits them all ([`commit_all`]), so a
/// failure while writing any (a full disk) leaves none of them.
pub struct Pending {
    staged: Staged,
    tmp: tempfile::NamedTempFile,
    path: PathBuf,
    /// Outputs that go with this one (a CSV file's sidecar), put in place after it.
    also: Vec<Pending>,
}

/// Writes what `fill` writes into a temporary file beside `path`, flushed and synced.
pub fn stage(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<Pending> {
    let dir = parent_dir(path);
    let (staged, tmp) = Staged::create(|| {
        let tmp = temp_builder(".tmp")
            .tempfile_in(&dir)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok((tmp.path().to_path_buf(), tmp))
    })?;
    {
        let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file());
        fill(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
        w.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    tmp.as_file()
        .sync_all()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(Pending {
        staged,
        tmp,
        path: path.to_path_buf(),
        also: Vec::new(),
    })
}

/// [`stage`] of `table` as CSV or Parquet by `format`. A CSV file gets its sidecar
/// `<path>.json` ([`sidecar`], [`sidecar_json`]): the metadata a Parquet file keeps in its
/// footer, staged with it and put in place with it, so that a CSV alone never loses what the
/// run was.
pub fn stage_table(path: &Path, format: Format, table: &saltus::table::Table) -> Result<Pending> {
    match format {
        Format::Parquet => {
            let bytes = saltus_report::parquet::to_bytes(table)?;
            stage(path, |w| Ok(w.write_all(&bytes)?))
        }
        _ => {
            let json = sidecar_json(table)?;
            let mut csv = stage(path, |w| Ok(table.write_csv(w)?))?;
            csv.also
                .push(stage(&sidecar(path), |w| Ok(w.write_all(&json)?))?);
            Ok(csv)
        }
    }
}

impl Pending {
    /// Renames the temporary file over the target, then those of the outputs that go with it.
    pub fn commit(self) -> Result<()> {
        let Pending {
            staged,
            tmp,
            path,
            also,
        } = self;
        staged.finish(|| {
            tmp.persist(&path)
                .map_err(|e| e.error)
                .with_context(|| format!("cannot write {}", path.display()))
        })?;
        commit_all(also)
    }
}

/// Puts every staged output in place, in order (each a rename in its own directory).
pub fn commit_all(outputs: Vec<Pending>) -> Result<()> {
    outputs.into_iter().try_for_each(Pending::commit)
}

/// The CSV of a map's text: the text without its header line (the column names, then the
/// cells), as a CSV file of the map holds it.
pub fn map_csv(text: &str) -> &str {
    saltus::models::jumper_floor::map::csv_of_text(text)
}

/// The sidecar of a CSV file: `<path>.json` beside it (`map.csv` -> `map.csv.json`).
pub fn sidecar(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push(".json");
    PathBuf::from(name)
}

/// The sidecar JSON of a CSV file: its table's metadata (what a Parquet file keeps in its
/// footer: `saltus.output`, `saltus.version`, `saltus.config`, the run's configuration; for a
/// map the header line that identifies the run and the checksum of the data) as one JSON
/// object of strings, in order.
pub fn sidecar_json(table: &saltus::table::Table) -> Result<Vec<u8>> {
    let map: serde_json::Map<String, serde_json::Value> = table
        .metadata
        .iter()
        .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
        .collect();
    let mut bytes = serde_json::to_vec_pretty(&map)?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Writes a map's (or shard's) text atomically to `path` as its table: for Parquet the header
/// line and the data's checksum in the file's metadata; for CSV a plain CSV (the column names,
/// then the cells) with that metadata in the sidecar JSON `<path>.json` ([`sidecar`]), both
/// staged and then both put in place, so that neither is left without the other by a failure.
pub fn write_map(path: &Path, format: Format, text: &str) -> Result<()> {
    let table =
        saltus::models::jumper_floor::map::text_to_table(&path.display().to_string(), text)?;
    write_table(path, format, &table)
}

/// Reads a map shard as text (the header line, then the CSV), checking its checksum: a Parquet
/// file from its table and footer, a CSV file with its sidecar JSON ([`sidecar`]), which it
/// must have.
pub fn read_map(path: &Path) -> Result<String> {
    let name = path.display().to_string();
    let fail = || format!("cannot read {name}");
    // A problem of the metadata (no header, a checksum that does not match) is the file's,
    // not a line's.
    let whole_file = |e: saltus::Error| match e {
        saltus::Error::Shard { file, problem, .. } => anyhow::anyhow!("{file}: {problem}"),
        e => e.into(),
    };
    if format_of(path) == Format::Parquet {
        let file = std::fs::File::open(path).with_context(fail)?;
        // The library turns a panic of the parquet crate on a damaged file into an error; the
        // default hook would still print it, so it is silenced while the one file is read
        // (merge reads its shards one at a time, on one thread).
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let table = saltus_report::parquet::read(file);
        std::panic::set_hook(hook);
        let table = table.with_context(fail)?;
        saltus::models::jumper_floor::map::table_to_text(&name, &table).map_err(whole_file)
    } else {
        let csv = std::fs::read_to_string(path).with_context(fail)?;
        let side = sidecar(path);
        let json = match std::fs::read(&side) {
            Ok(j) => j,
            Err(e) => bail!(
                "cannot read {}, the sidecar of {name} (a CSV map keeps its header and checksum there): {e}",
                side.display()
            ),
        };
        let bad = |why: String| {
            anyhow::anyhow!(
                "{}: not the sidecar of a saltus map ({why})",
                side.display()
            )
        };
        let value: serde_json::Value =
            serde_json::from_slice(&json).map_err(|e| bad(e.to_string()))?;
        let object = value
            .as_object()
            .ok_or_else(|| bad("not a JSON object".into()))?;
        let meta = object
            .iter()
            .map(|(k, v)| match v.as_str() {
                Some(s) => Ok((k.clone(), s.to_string())),
                None => Err(bad(format!("{k} is not a string"))),
            })
            .collect::<Result<Vec<_>>>()?;
        saltus::models::jumper_floor::map::csv_to_text(&name, &csv, &meta).map_err(whole_file)
    }
}

/// Checks before any work that a plot can be written to `path`: `.png` or `.svg`, existing
/// directory.
pub fn check_plot_target(path: &Path) -> Result<()> {
    let ok = matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("png") | Some("svg")
    );
    if !ok {
        bail!(
            "cannot write {}: unknown extension (use .png or .svg)",
            path.display()
        );
    }
    check_dir(path)
}

/// Draws a figure into a temporary file beside `path` (same extension) and renames it into place.
pub fn plot_atomic(path: &Path, draw: impl FnOnce(&Path) -> saltus::Result<()>) -> Result<()> {
    let dir = parent_dir(path);
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("png");
    let suffix = format!(".{ext}");
    let (staged, tmp) = Staged::create(|| {
        let tmp = temp_builder(&suffix)
            .tempfile_in(&dir)
            .with_context(|| format!("cannot write {}", path.display()))?
            .into_temp_path();
        Ok((tmp.to_path_buf(), tmp))
    })?;
    draw(&tmp)?;
    staged.finish(|| {
        tmp.persist(path)
            .map_err(|e| e.error)
            .with_context(|| format!("cannot write {}", path.display()))
    })?;
    Ok(())
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
pub fn progress(total: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} values ({eta})",
    ) {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar
}

/// A usage error found after clap's parsing (a flag's value that depends on another flag):
/// reported on one line with exit status 2, as clap's own.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

#[cfg(test)]
mod two_outputs {
    use super::*;

    /// Issue #23: a failure while writing the second of two outputs left the first in place.
    /// Staged outputs that are never committed (the second failed) leave no file at either
    /// target and no temporary file.
    #[test]
    fn a_failed_second_output_leaves_neither() {
        let dir = std::env::temp_dir().join(format!("saltus-two-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let first = dir.join("samples.csv");
        let run = || -> Result<()> {
            let mut outputs = vec![stage(&first, |w| Ok(w.write_all(b"a,b\n1,2\n")?))?];
            outputs.push(stage(&dir.join("missing/events.csv"), |w| {
                Ok(w.write_all(b"x\n")?)
            })?);
            commit_all(outputs)
        };
        assert!(run().is_err());
        assert!(!first.exists());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(left.is_empty(), "{left:?}");
        // Both staged and committed: both in place.
        let second = dir.join("events.csv");
        commit_all(vec![
            stage(&first, |w| Ok(w.write_all(b"1\n")?)).unwrap(),
            stage(&second, |w| Ok(w.write_all(b"2\n")?)).unwrap(),
        ])
        .unwrap();
        assert_eq!(std::fs::read_to_string(&second).unwrap(), "2\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[cfg(test)]
mod symlinks {
    use super::*;

    /// The documented choice: an output at a symbolic link replaces the link with the new file
    /// and leaves the file it pointed to as it was.
    #[test]
    fn an_output_replaces_a_symlink_and_not_its_target() {
        let dir = std::env::temp_dir().join(format!("saltus-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("kept.csv");
        std::fs::write(&target, "old\n").unwrap();
        let link = dir.join("out.csv");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        stage(&link, |w| Ok(w.write_all(b"new\n")?))
            .unwrap()
            .commit()
            .unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old\n");
        assert!(
            !std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&link).unwrap(), "new\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Checks `--out` (a table: CSV or Parquet) and `--plot` (a figure) before any work, and that
/// they are not the same file.
pub fn check_table_and_plot(out: Option<&Path>, plot: Option<&Path>) -> Result<()> {
    check_table(out)?;
    if let Some(p) = plot {
        check_plot_target(p)?;
    }
    check_distinct(&[("--out", out), ("--plot", plot)])
}

/// Prints a command's report on stdout: as one line of JSON with `--json`, else its text
/// summary by `text`.
pub fn print_report<R: serde::Serialize>(
    json: bool,
    report: &R,
    text: impl FnOnce(&mut dyn Write, &R) -> Result<()>,
) -> Result<()> {
    // Buffered: stdout is line-buffered, and serde_json writes a report in many small pieces,
    // each of which the line buffer scans for a newline (2 % of a paper continuation's
    // instructions, callgrind); the bytes are the same.
    let stdout = std::io::stdout();
    let mut o = std::io::BufWriter::with_capacity(1 << 16, stdout.lock());
    if json {
        serde_json::to_writer(&mut o, report)?;
        writeln!(o)?;
    } else {
        text(&mut o, report)?;
    }
    o.flush()?;
    Ok(())
}
