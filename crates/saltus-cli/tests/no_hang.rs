//! Regression tests of the hangs found by running the binary as a hostile user would: every
//! command of the report either finishes or refuses its input in one line, within a budget far
//! above its real cost (a hang detector, not a speed claim).

use assert_cmd::Command;
use std::time::Duration;

/// The budget of one command: each of these takes well under a second when it works.
const BUDGET: Duration = Duration::from_secs(60);

/// `saltus ARGS`, killed after [`BUDGET`].
fn bounded(args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("saltus")
        .unwrap()
        .args(args)
        .timeout(BUDGET)
        .assert()
}

/// Succeeds within the budget.
fn finishes(args: &[&str]) {
    let out = bounded(args).get_output().clone();
    assert!(
        out.status.success(),
        "saltus {}: {:?}, stderr {}",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Fails with one line on stderr that names `what`, within the budget.
fn refuses(args: &[&str], what: &str) {
    let out = bounded(args).get_output().clone();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "saltus {}: {err}",
        args.join(" ")
    );
    assert_eq!(err.lines().count(), 1, "saltus {}: {err}", args.join(" "));
    assert!(err.contains(what), "saltus {}: {err}", args.join(" "));
}

#[test]
fn regression_h1_sweep_down_to_rest() {
    finishes(&[
        "sweep",
        "--param",
        "eta",
        "--start",
        "0",
        "--stop",
        "3",
        "--steps",
        "50",
        "--periods",
        "400",
        "--transient",
        "50",
        "--direction",
        "down",
    ]);
}

#[test]
fn regression_h1_motion_almost_at_rest() {
    finishes(&[
        "simulate",
        "--eta",
        "1e-200",
        "--transient",
        "0",
        "--periods",
        "1",
    ]);
    finishes(&[
        "simulate",
        "--eta",
        "0",
        "--initial=-1,1e-200",
        "--transient",
        "0",
        "--periods",
        "1",
    ]);
    finishes(&[
        "simulate",
        "--gamma",
        "0.05",
        "--eta",
        "0",
        "--initial=-0.5,0",
        "--transient",
        "1000",
        "--periods",
        "10",
    ]);
}

#[test]
fn regression_h2_huge_states_are_refused() {
    refuses(
        &[
            "simulate",
            "--eta",
            "1",
            "--transient",
            "20",
            "--periods",
            "5",
            "--initial=-1e300,-1e300",
        ],
        "z0",
    );
    refuses(
        &["simulate", "--eta", "1", "--initial", "1e307,1e307"],
        "z0",
    );
    refuses(&["orbit", "--eta", "1", "--guess=-1e200,0"], "1e200");
    refuses(
        &[
            "continuation",
            "--param",
            "eta",
            "--start",
            "0.5",
            "--stop",
            "1",
            "--guess=-1e200,0",
        ],
        "1e200",
    );
    refuses(
        &[
            "basins",
            "--eta",
            "2.41",
            "--i-range=-1e200:-1e199:2",
            "--j-range",
            "-1:1:2",
        ],
        "1e200",
    );
}

#[test]
fn regression_h2_the_largest_accepted_state_is_served() {
    finishes(&[
        "simulate",
        "--eta",
        "1",
        "--transient",
        "20",
        "--periods",
        "5",
        "--initial=-1e100,-1e100",
    ]);
}

#[test]
fn regression_h3_stiff_legs() {
    for gamma in ["1e3", "1e4", "1e5", "1e6"] {
        finishes(&[
            "simulate",
            "--eta",
            "1",
            "--gamma",
            gamma,
            "--periods",
            "20",
        ]);
    }
    finishes(&["orbit", "--gamma", "100", "--eta", "2.8", "--omega", "1.08"]);
}

#[test]
fn regression_h4_basins_plot_of_an_enormous_range() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("b.png");
    refuses(
        &[
            "basins",
            "--eta",
            "2.41",
            "--i-range",
            "1e300:1.7e308:2",
            "--j-range",
            "-1:1:2",
            "--transient",
            "5",
            "--periods",
            "5",
            "--plot",
            plot.to_str().unwrap(),
        ],
        "z",
    );
    // Nothing is left behind: no figure, no temporary file.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
