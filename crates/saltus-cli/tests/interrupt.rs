//! SIGINT during a long computation (issue #23): the handler sets the library's cancel flag,
//! the computation stops at its next check and the command returns through its error path:
//! exit status 130, nothing on stderr, no output and no temporary file. The commands here are
//! those whose computation had no progress tick; each would run for minutes.
//!
//! The stop is timed against the handler's grace (1 s): a command that did not check the flag
//! would end only when the handler, after the grace, exits by itself.

use std::path::Path;
use std::time::{Duration, Instant};

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name)
        .display()
        .to_string()
}

/// Runs `args` in a fresh directory, sends SIGINT after `after`, and checks the stop: status
/// 130, within `limit` of the signal, silent, and the directory left empty.
fn interrupted(args: &[&str], after: Duration, limit: Duration) {
    let dir = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("saltus"))
        .args(args)
        .current_dir(dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    assert!(
        child.try_wait().unwrap().is_none(),
        "{args:?} ended before the signal"
    );
    let sent = Instant::now();
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let took = sent.elapsed();
    assert_eq!(out.status.code(), Some(130), "{args:?}: {:?}", out.status);
    assert!(took < limit, "{args:?}: {took:?} after the signal");
    assert_eq!(String::from_utf8_lossy(&out.stderr), "", "{args:?}");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

/// Every long command without a progress bar stops through the error path, well within the
/// handler's grace.
#[test]
fn sigint_stops_long_commands_through_the_error_path() {
    let concert = example("concert.toml");
    let tier = example("two_mode_tier.toml");
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "simulate",
            "--eta",
            "1.8",
            "--transient",
            "1000000000",
            "--periods",
            "1",
            "--out",
            "run.csv",
        ],
        vec![
            "simulate",
            "--scenario",
            &concert,
            "--transient",
            "1000000000",
            "--periods",
            "1",
            "--out",
            "run.csv",
        ],
        vec![
            "simulate",
            "--scenario",
            &tier,
            "--transient",
            "1000000000",
            "--periods",
            "1",
            "--out",
            "run.csv",
        ],
        vec![
            "orbit",
            "--eta",
            "1.8",
            "--period",
            "1000000000",
            "--guess",
            "-1,0",
        ],
        vec![
            "lyapunov",
            "--eta",
            "1.8",
            "--transient",
            "1000000000",
            "--periods",
            "10",
        ],
        vec![
            "assess",
            &concert,
            "--duration-s",
            "15000",
            "--out",
            "report",
        ],
    ];
    for args in &cases {
        interrupted(args, Duration::from_millis(700), Duration::from_millis(900));
    }
}
