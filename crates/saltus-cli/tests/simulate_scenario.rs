//! `saltus simulate` on the coupled model: `--scenario FILE` and the one-group flags.

use crate::util::{example, files_in, json_of, saltus, stderr_of};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn grandstand() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios/grandstand.toml")
}

#[test]
fn a_scenario_run_writes_the_documented_si_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let events = dir.path().join("e.csv");
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(grandstand())
        .arg("--out")
        .arg(&out)
        .arg("--events")
        .arg(&events)
        .arg("--si")
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    // describe(): SI values with the non-dimensional ones beside them, then the summary.
    assert!(stdout.contains("structure natural frequency"), "{stdout}");
    assert!(stdout.contains("-> beta = 1.333333"), "{stdout}");
    assert!(stdout.contains("regime:"), "{stdout}");
    assert!(stdout.contains("group 2 (spectators)"), "{stdout}");
    assert!(stdout.contains("max |w''|"), "{stdout}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    // The model's columns, then the SI columns appended (docs/conventions.md, appendix B).
    assert_eq!(
        lines.next().unwrap(),
        "tau,cycles,z1,z1dot,z2,z2dot,w,wdot,wddot,crowd_force,f1,f2,mode,\
         t_s,z1_mm,z1dot_m_s,z2_mm,z2dot_m_s,w_mm,wdot_m_s,wddot_m_s2,wddot_pct_g,\
         crowd_force_n,f1_n,f2_n"
    );
    // The file's [run]: 200 periods of transient, 100 kept with 64 samples each.
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 100 * 64);
    // T = 0.5 s at 2 Hz: the kept periods start at 100 s.
    assert_eq!(rows[0][13], 100.0);
    assert_eq!(rows[0][1], 200.0);
    let omega = 2.0 * std::f64::consts::PI * 3.0;
    for r in &rows {
        assert_eq!(r.len(), 25);
        // t = tau / omega with the reference person's 3 Hz; w'' in m/s^2 is g w''.
        assert!((r[13] - r[0] / omega).abs() < 1e-12 * r[13].abs());
        assert!((r[20] - 9.80665 * r[8]).abs() < 1e-12 * r[20].abs().max(1.0));
        // %g is 100 a / g.
        assert!((r[21] - 100.0 * r[20] / 9.80665).abs() < 1e-9 * r[21].abs().max(1.0));
        // Both groups stay on the floor (the example's jumpers only bob): mode 3.
        assert_eq!(r[12], 3.0);
    }
    assert_eq!(
        std::fs::read_to_string(&events).unwrap().lines().next(),
        Some(
            "tau,cycles,group,kind,z1,z1dot,z2,z2dot,w,wdot,t_s,z1_mm,z1dot_m_s,z2_mm,\
             z2dot_m_s,w_mm,wdot_m_s"
        )
    );
    // Each CSV with its sidecar (issue #24), nothing else.
    assert_eq!(
        files_in(dir.path()),
        ["e.csv", "e.csv.json", "x.csv", "x.csv.json"]
    );
}

#[test]
fn without_si_the_columns_are_non_dimensional() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let events = dir.path().join("e.csv");
    saltus()
        .args(["simulate", "--scenario"])
        .arg(grandstand())
        .args([
            "--transient",
            "10",
            "--periods",
            "3",
            "--samples-per-period",
            "8",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--events")
        .arg(&events)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "tau,cycles,z1,z1dot,z2,z2dot,w,wdot,wddot,crowd_force,f1,f2,mode"
    );
    assert_eq!(text.lines().count(), 1 + 3 * 8);
    assert_eq!(
        std::fs::read_to_string(&events).unwrap().lines().next(),
        Some("tau,cycles,group,kind,z1,z1dot,z2,z2dot,w,wdot")
    );
}

#[test]
fn one_group_flags_jump_and_report_events() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let events = dir.path().join("e.csv");
    let run = saltus()
        .args([
            "simulate",
            "--people",
            "150",
            "--modal-mass-kg",
            "60000",
            "--actuator-bw",
            "2",
            "--transient",
            "50",
            "--periods",
            "10",
            "--json",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--events")
        .arg(&events)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    assert_eq!(v["scenario"], "flags");
    assert_eq!(v["model"], "jumper-structure");
    let groups = v["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 1);
    assert!(groups[0]["contact_ratio"].as_f64().unwrap() < 1.0);
    assert!(v["events_per_period"].as_f64().unwrap() > 0.0);
    // One group: the columns are z, zdot and f.
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "tau,cycles,z,zdot,w,wdot,wddot,crowd_force,f,mode"
    );
    let ev = std::fs::read_to_string(&events).unwrap();
    let kinds: Vec<&str> = ev
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert!(kinds.contains(&"take-off") && kinds.contains(&"touch-down"));
    // The SI summary is the non-dimensional one times the scale: m g per body weight.
    let f = groups[0]["f_min"].as_f64().unwrap();
    let n = v["si"]["groups"][0]["f_min_n"].as_f64().unwrap();
    assert!((n - 80.0 * 9.80665 * f).abs() < 1e-9 * n.abs());
}

#[test]
fn a_bad_scenario_key_is_one_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(grandstand())
        .unwrap()
        .replace("damping_ratio = 0.02 ", "damping_ratoi = 0.02 ");
    std::fs::write(&bad, text).unwrap();
    let out = dir.path().join("x.csv");
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .code(1);
    let stderr = stderr_of(&run);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("saltus: "), "{stderr}");
    assert!(stderr.contains("structure.damping_ratoi"), "{stderr}");
    assert!(stderr.contains("line 11"), "{stderr}");
    assert!(run.get_output().stdout.is_empty());
    assert_eq!(files_in(dir.path()), ["bad.toml"]);
    // A value out of range names its key too.
    let text = std::fs::read_to_string(grandstand())
        .unwrap()
        .replace("mass_kg = 80.0", "mass_kg = -80.0");
    std::fs::write(&bad, text).unwrap();
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(&bad)
        .assert()
        .failure()
        .code(1);
    let stderr = stderr_of(&run);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("groups[1].mass_kg"), "{stderr}");
}

#[test]
fn an_unwritable_out_errors_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, "").unwrap();
    let target = file.join("x.csv");
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(grandstand())
        .arg("--out")
        .arg(&target)
        .assert()
        .failure()
        .code(1);
    let stderr = stderr_of(&run);
    assert_eq!(
        stderr,
        format!(
            "saltus: cannot write {}: {} is not a directory\n",
            target.display(),
            file.display()
        )
    );
    assert!(run.get_output().stdout.is_empty());
    // A run that fails after the checks leaves neither the output nor a temporary file.
    let out = dir.path().join("x.csv");
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(grandstand())
        .args(["--periods", "0"])
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .code(1);
    assert_eq!(stderr_of(&run).lines().count(), 1);
    assert_eq!(files_in(dir.path()), ["file"]);
    // One-group flags are checked as the file's keys would be.
    let run = saltus()
        .args(["simulate", "--mass-kg", "-80"])
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .code(1);
    assert!(stderr_of(&run).contains("groups[1].mass_kg"));
    assert_eq!(files_in(dir.path()), ["file"]);
}

#[test]
fn the_two_models_flags_do_not_mix() {
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(grandstand())
        .args(["--people", "3"])
        .assert()
        .failure()
        .code(2);
    assert_eq!(stderr_of(&run).lines().count(), 1);
    let run = saltus()
        .args(["simulate", "--scenario"])
        .arg(grandstand())
        .args(["--eta", "1"])
        .assert()
        .failure()
        .code(1);
    assert!(stderr_of(&run).contains("--eta"));
    // The paper's model still needs --eta, and still runs.
    let run = saltus().args(["simulate"]).assert().failure().code(2);
    assert_eq!(
        stderr_of(&run),
        "saltus: missing required argument: --eta <ETA>\n"
    );
    saltus()
        .args([
            "simulate",
            "--eta",
            "1",
            "--periods",
            "5",
            "--person-hz",
            "3",
        ])
        .assert()
        .success();
}

/// A crowd whose groups keep different beats has no common period: `simulate` runs and says so,
/// `orbit` refuses with one line.
#[test]
fn groups_at_different_rates_have_no_common_period() {
    let out = saltus()
        .args([
            "simulate",
            "--scenario",
            example("two_beats.toml").to_str().unwrap(),
        ])
        .args(["--transient", "10", "--periods", "10"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("no common period"), "{text}");
    assert!(text.contains("own jumping rate"), "{text}");
    let out = saltus()
        .args([
            "orbit",
            "--scenario",
            example("two_beats.toml").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("common period") && err.lines().count() == 1,
        "{err}"
    );
}

/// The keys of a JSON object.
fn keys(v: &Value) -> std::collections::BTreeSet<String> {
    v.as_object().unwrap().keys().cloned().collect()
}

/// A set of names.
fn set(names: &[&str]) -> std::collections::BTreeSet<String> {
    names.iter().map(|n| n.to_string()).collect()
}

/// One report for both kinds of model (issue #21): the paper's `--json` and a scenario's have
/// the same keys but for what only one kind has (the paper's grazing amplitude; a scenario's
/// file, title and structure; the contact ratio of a model of one group), and each group's
/// record has the same keys in both.
#[test]
fn the_paper_and_a_scenario_report_the_same_keys() {
    let paper = json_of(&["simulate", "--eta", "1.8", "--periods", "20", "--si"]);
    let g = grandstand();
    let scenario = json_of(&[
        "simulate",
        "--scenario",
        g.to_str().unwrap(),
        "--periods",
        "20",
    ]);
    let only_paper = set(&["grazing_eta", "contact_ratio"]);
    let only_scenario = set(&["scenario", "title", "structure"]);
    assert_eq!(
        &keys(&paper) - &only_paper,
        &keys(&scenario) - &only_scenario,
        "{paper}\n{scenario}"
    );
    assert_eq!(keys(&paper["groups"][0]), keys(&scenario["groups"][1]));
    let si_floor = set(&["eta_mm", "u0ddot_absmax_m_s2", "u0ddot_absmax_pct_g"]);
    assert_eq!(
        &keys(&paper["si"]) - &si_floor,
        &keys(&scenario["si"]) - &set(&["structure"])
    );
    // The flat extremes are those of every group, the flat admissibility that of all.
    let groups = scenario["groups"].as_array().unwrap();
    let min = |k: &str| {
        groups
            .iter()
            .map(|g| g[k].as_f64().unwrap())
            .fold(f64::INFINITY, f64::min)
    };
    let max = |k: &str| {
        groups
            .iter()
            .map(|g| g[k].as_f64().unwrap())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    assert_eq!(scenario["f_min"].as_f64().unwrap(), min("f_min"));
    assert_eq!(scenario["z_min"].as_f64().unwrap(), min("z_min"));
    assert_eq!(scenario["z_max"].as_f64().unwrap(), max("z_max"));
    assert_eq!(
        scenario["admissible"].as_bool().unwrap(),
        groups.iter().all(|g| g["admissible"].as_bool().unwrap())
    );
    // The paper's one group is its flat record.
    for k in ["f_min", "f_max", "z_min", "z_max", "contact_ratio"] {
        assert_eq!(paper[k], paper["groups"][0][k], "{k}");
    }
    assert_eq!(
        paper["x_end"],
        *paper["poincare"].as_array().unwrap().last().unwrap()
    );
}

/// `lambda1` of `simulate` (the kept periods' Jacobians, QR in the run's record; for several
/// modes one tangent vector on the crowd model over the kept periods after the first) is that
/// of `lyapunov` over the same periods from the same start (its own propagation and the full
/// spectrum's QR), for the paper's model, a scenario and a two-mode tier: two paths that agree
/// to rounding.
#[test]
fn simulate_lambda1_is_lyapunov_lambda1_over_the_same_periods() {
    let g = grandstand();
    let g = g.to_str().unwrap();
    let tier = grandstand().with_file_name("two_mode_tier.toml");
    let tier = tier.to_str().unwrap();
    // (model, lyapunov's transient and periods for simulate's 50 and 200)
    for (model, lyap) in [
        (vec!["--eta", "2.2"], ["50", "200"]),
        (vec!["--scenario", g], ["50", "200"]),
        (vec!["--scenario", tier], ["51", "199"]),
    ] {
        let run = |cmd: &str, [t, p]: [&str; 2]| {
            let mut a = vec![cmd];
            a.extend(&model);
            a.extend(["--transient", t, "--periods", p]);
            json_of(&a)
        };
        let s = run("simulate", ["50", "200"]);
        let l = run("lyapunov", lyap);
        let (a, b) = (
            s["lambda1"].as_f64().unwrap(),
            l["exponents_per_period"][0].as_f64().unwrap(),
        );
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{model:?}: {a} vs {b}"
        );
        assert_eq!(s["regime"], l["regime"], "{model:?}");
    }
}

/// `--initial` takes every component for both kinds of model: a scenario's own initial state
/// given explicitly is the same run; a state of the wrong length is one line (exit 2); the old
/// spellings `--z0 --zdot0` and `--state` are the same run with a warning.
#[test]
fn initial_takes_every_component_for_both_kinds() {
    let g = grandstand();
    let g = g.to_str().unwrap();
    let base = json_of(&["simulate", "--scenario", g, "--periods", "5"]);
    let x0: Vec<String> = base["initial"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let given = json_of(&[
        "simulate",
        "--scenario",
        g,
        "--periods",
        "5",
        &format!("--initial={}", x0.join(",")),
    ]);
    assert_eq!(base, given);
    let moved = json_of(&[
        "simulate",
        "--scenario",
        g,
        "--periods",
        "5",
        "--transient",
        "0",
        "--initial=-2,0,0,0,0,0",
    ]);
    assert_eq!(moved["initial"][0], -2.0);
    let still = json_of(&[
        "simulate",
        "--scenario",
        g,
        "--periods",
        "5",
        "--transient",
        "0",
    ]);
    assert_ne!(moved["poincare"], still["poincare"]);
    let err = crate::util::stderr_of_failure(&["simulate", "--scenario", g, "--initial", "1,2"], 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("6 state components z1,z1dot,z2,z2dot,w,wdot, not 2"),
        "{err}"
    );
    let new = saltus()
        .args(["simulate", "--eta", "1.8", "--json", "--initial=-0.5,0.1"])
        .assert()
        .success();
    for old in [
        vec!["--z0", "-0.5", "--zdot0", "0.1"],
        vec!["--state=-0.5,0.1"],
    ] {
        let run = saltus()
            .args(["simulate", "--eta", "1.8", "--json"])
            .args(&old)
            .assert()
            .success();
        assert_eq!(run.get_output().stdout, new.get_output().stdout, "{old:?}");
        let err = stderr_of(&run);
        assert!(
            err.contains("deprecated") && err.contains("--initial"),
            "{err}"
        );
    }
}

/// `--out run.json` is the report (under `summary`, the `--json` record itself) and the
/// tables of the CSV files as columns, for a scenario as for the paper's model.
#[test]
fn run_json_is_the_report_and_the_tables() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("run.json");
    let csv = dir.path().join("run.csv");
    let g = grandstand();
    let args = [
        "simulate",
        "--scenario",
        g.to_str().unwrap(),
        "--periods",
        "3",
        "--transient",
        "5",
    ];
    let stdout = json_of(&args);
    saltus()
        .args(args)
        .arg("--out")
        .arg(&json)
        .assert()
        .success();
    saltus()
        .args(args)
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["summary"], stdout);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(set(&header), keys(&v["samples"]));
    assert_eq!(v["samples"]["tau"].as_array().unwrap().len(), 3 * 64);
    assert_eq!(
        v["periods"]["group2_take_offs"].as_array().unwrap().len(),
        3
    );
    assert_eq!(v["poincare"]["w"].as_array().unwrap().len(), 3);
}
