//! The helpers every test of the CLI uses.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The `saltus` binary of this build.
pub fn saltus() -> Command {
    Command::cargo_bin("saltus").unwrap()
}

/// The width and height of the PNG at `path` (decoded by the `png` crate).
pub fn png_size(path: &Path) -> (u32, u32) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let reader = png::Decoder::new(file).read_info().unwrap();
    (reader.info().width, reader.info().height)
}

/// `saltus ARGS --json`, which must succeed, parsed.
pub fn json_of(args: &[&str]) -> Value {
    let out = saltus().args(args).arg("--json").assert().success();
    serde_json::from_slice(&out.get_output().stdout).unwrap()
}

/// The standard output of `saltus ARGS`, which must succeed.
pub fn stdout_of(args: &[&str]) -> String {
    let out = saltus().args(args).assert().success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

/// The standard error of `saltus ARGS`, which must fail with `code`.
pub fn stderr_of_failure(args: &[&str], code: i32) -> String {
    let out = saltus().args(args).assert().failure().code(code);
    String::from_utf8(out.get_output().stderr.clone()).unwrap()
}

/// The standard error of a finished command.
pub fn stderr_of(out: &assert_cmd::assert::Assert) -> String {
    String::from_utf8(out.get_output().stderr.clone()).unwrap()
}

/// `saltus ARGS` fails with one line of error containing `needle`, and no panic.
pub fn one_line_error(args: &[&str], needle: &str) {
    let out = saltus().args(args).output().unwrap();
    assert!(!out.status.success(), "{args:?} succeeded");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(needle), "{needle}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The example scenario file `name` of the repository.
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name)
}

/// A fresh (removed) path in the temporary directory, unique to this process and `name`.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("saltus-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The names of the files in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
