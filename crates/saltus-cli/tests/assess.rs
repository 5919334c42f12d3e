//! `saltus assess`: the report, data and figure it writes, its sweeps, and its one-line errors.

use crate::util::{example, one_line_error, saltus, tmp};
use serde_json::Value;

#[test]
fn assess_writes_the_report_data_and_figure() {
    let dir = tmp("one");
    let sc = example("concert_jumping.toml");
    let out = saltus()
        .args([
            "assess",
            sc.to_str().unwrap(),
            "--duration-s",
            "20",
            "--out",
        ])
        .arg(&dir)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for f in [
        "report.md",
        "assessment.json",
        "time_history.csv",
        "time_history.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("assessment.json")).unwrap())
            .unwrap();
    assert_eq!(file, v, "stdout JSON and assessment.json differ");
    let checks = v["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 4);
    for c in checks {
        assert!(c["source"].as_str().unwrap().len() > 10);
        // A check names the value it bounds, the value observed and the bound's direction.
        for key in [
            "key", "observed", "limit", "bound", "unit", "pass", "margin",
        ] {
            assert!(c.get(key).is_some(), "{key}");
        }
    }
    assert_eq!(v["groups"].as_array().unwrap().len(), 2);
    assert!(v["groups"][0]["dlfs"].as_array().unwrap().len() == 3);
    // The time history: the window's samples at 1000 Hz, the acceleration's largest running RMS
    // as the JSON says.
    let csv = std::fs::read_to_string(dir.join("time_history.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(
        rows[0],
        "t_s,w_dyn_mm,wddot_m_s2,wddot_wb_rms1s_m_s2,crowd_force_n"
    );
    assert_eq!(rows.len() - 1, 20_000);
    let max_rms = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    let json_rms = v["vibration"]["wddot_wb_rms1s_max_m_s2"].as_f64().unwrap();
    // The history is the trailing running RMS, the maximum a separate running sum: they agree
    // to the rounding of the sums.
    assert!(
        (max_rms - json_rms).abs() <= 1e-9 * json_rms,
        "{max_rms} {json_rms}"
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "# Assessment",
        "## Checks",
        "IStructE",
        "time_history.svg",
        "drop-out",
        "## Limits of the model",
    ] {
        assert!(report.contains(needle), "report lacks {needle}");
    }
    // A second run into the same directory gives the same bytes.
    let again = tmp("again");
    saltus()
        .args([
            "assess",
            sc.to_str().unwrap(),
            "--duration-s",
            "20",
            "--out",
        ])
        .arg(&again)
        .assert()
        .success();
    for f in ["assessment.json", "time_history.csv", "report.md"] {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&again);
}

#[test]
fn assess_sweep_writes_one_row_per_value() {
    let dir = tmp("sweep");
    let sc = example("concert_jumping.toml");
    saltus()
        .args([
            "assess",
            sc.to_str().unwrap(),
            "--duration-s",
            "5",
            "--sweep",
            "jump_hz:1.8:2.2:5",
            "--figure",
            "png",
            "--out",
        ])
        .arg(&dir)
        .assert()
        .success();
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 6);
    // The asked rate (jump_hz is rate_hz's alias), then the model's omega = rate_hz / person_hz.
    assert!(rows[0].starts_with("rate_hz,omega,occupied_hz,w_dyn_absmax_mm"));
    let first: Vec<&str> = rows[1].split(',').collect();
    assert_eq!(first[0], "1.8");
    let person_hz = 3.0; // concert_jumping.toml's reference person (group 1)
    assert!((first[1].parse::<f64>().unwrap() - 1.8 / person_hz).abs() < 1e-12);
    assert!(dir.join("sweep.png").is_file());
    assert!(dir.join("report.md").is_file());
    assert!(dir.join("sweep.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn assess_errors_are_one_line() {
    let sc = example("concert_jumping.toml");
    let s = sc.to_str().unwrap();
    one_line_error(&["assess", s, "--limit", "rms=1"], "rms");
    one_line_error(&["assess", s, "--limit", "rms_1s_wb"], "KEY=VALUE");
    one_line_error(
        &["assess", s, "--limit", "wddot_wb_rms1s_max_m_s2=-1"],
        "wddot_wb_rms1s_max_m_s2",
    );
    // The force limit is a lower bound on the (negative) f_min.
    one_line_error(&["assess", s, "--limit", "f_min=5"], "negative");
    one_line_error(&["assess", s, "--duration-s", "0"], "duration_s");
    one_line_error(&["assess", s, "--sample-rate-hz", "200"], "sample_rate_hz");
    one_line_error(&["assess", s, "--sweep", "jump_hz:2:1:5"], "FROM");
    one_line_error(&["assess", s, "--sweep", "jump_hz:1:2"], "NAME:FROM:TO:N");
    one_line_error(&["assess", s, "--sweep", "nope:1:2:3"], "nope");
    one_line_error(&["assess", "/nonexistent.toml"], "nonexistent");
    one_line_error(
        &["assess", s, "--out", "/proc/saltus-no"],
        "/proc/saltus-no",
    );
    // A scenario with a bad jump target names the key.
    let bad = std::env::temp_dir().join(format!("saltus-assess-bad-{}.toml", std::process::id()));
    let text = std::fs::read_to_string(&sc)
        .unwrap()
        .replace("contact_ratio = 0.3333333333333333", "contact_ratio = 1.2");
    std::fs::write(&bad, text).unwrap();
    one_line_error(
        &["assess", bad.to_str().unwrap()],
        "groups[1].jump.contact_ratio",
    );
    let _ = std::fs::remove_file(&bad);
}

/// Issue #23: a structural damping ratio of 2 (meant as 2 %) runs, but the value is warned about
/// on stderr, in report.md and in assessment.json.
#[test]
fn a_unit_slip_is_warned_about_everywhere() {
    let dir = tmp("slip");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(example("concert_jumping.toml")).unwrap();
    let file = dir.join("slip.toml");
    std::fs::write(
        &file,
        text.replacen("damping_ratio = 0.02", "damping_ratio = 2", 1),
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = saltus()
        .args([
            "assess",
            file.to_str().unwrap(),
            "--duration-s",
            "2",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: structure.damping_ratio = 2"),
        "{err}"
    );
    let report = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(report.contains("**Warning:** structure.damping_ratio = 2"));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("assessment.json")).unwrap())
            .unwrap();
    assert!(v["warnings"][0].as_str().unwrap().contains("0.02"), "{v}");
}

/// The limit keys before docs/conventions.md still set their limit, with a one-line warning
/// naming the new key and value: `peak_force_bw = F` is `f_min = -F`.
#[test]
fn old_limit_keys_are_accepted_with_a_warning() {
    let sc = example("concert_jumping.toml");
    let s = sc.to_str().unwrap();
    let run = |limit: &str| {
        let out = saltus()
            .args(["assess", s, "--duration-s", "2", "--json", "--limit", limit])
            .assert()
            .success();
        let o = out.get_output();
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        (v, String::from_utf8(o.stderr.clone()).unwrap())
    };
    let (old, warning) = run("peak_force_bw=4");
    assert!(
        warning.contains("--limit peak_force_bw=4 is deprecated, use --limit f_min=-4"),
        "{warning}"
    );
    let (new, quiet) = run("f_min=-4");
    assert!(!quiet.contains("deprecated"), "{quiet}");
    assert_eq!(old["checks"], new["checks"]);
    let c = new["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["key"] == "f_min")
        .unwrap();
    assert_eq!(c["limit"], -4.0);
    assert_eq!(c["bound"], "min");
    // The observed value is the most compressive force of any group, the groups' f_min.
    let f_min = new["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["f_min"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(c["observed"].as_f64().unwrap(), f_min);
    assert_eq!(c["pass"], f_min >= -4.0);
    // margin = (observed - limit) / |limit| for a lower bound.
    assert!((c["margin"].as_f64().unwrap() - (f_min + 4.0) / 4.0).abs() < 1e-15);
}

/// Several modes: the files of one mode (report, JSON, time history with its sidecar, figure
/// by `--figure`), the JSON's keys kept and the new ones added, the checks once with one
/// verdict, the DLFs per group, and a time history whose points' accelerations are
/// `sum_j psi_j w_j''` of its modes' columns; a bad setting is a one-line error.
#[test]
fn assess_of_several_modes_writes_what_one_mode_writes() {
    let dir = tmp("modes");
    let sc = example("two_mode_tier.toml");
    let out = saltus()
        .args([
            "assess",
            sc.to_str().unwrap(),
            "--duration-s",
            "6",
            "--figure",
            "png",
        ])
        .arg("--out")
        .arg(&dir)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "report.md",
        "assessment.json",
        "time_history.csv",
        "time_history.csv.json",
        "time_history.png",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "modes",
        "points",
        "groups",
        "regime",
        "admissible",
        "pass",
        "checks",
        "period",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    // The per-point checks stay as they were (every limit at every point).
    assert_eq!(points[0]["checks"].as_array().unwrap().len(), 4);
    // The checks once: two vibration limits at three points, structure_hz and f_min.
    let checks = v["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 3 * 2 + 2);
    assert_eq!(
        checks.iter().filter(|c| c.get("point").is_none()).count(),
        2
    );
    for g in v["groups"].as_array().unwrap() {
        assert_eq!(g["dlfs"].as_array().unwrap().len(), 3);
        assert_eq!(g["rigid_dlfs"].as_array().unwrap().len(), 3);
        assert!((g["f_mean"].as_f64().unwrap() + 1.0).abs() < 1e-9);
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert_eq!(report.matches("**Verdict:**").count(), 1);
    assert_eq!(report.matches("## Checks").count(), 1);
    assert!(report.contains("DLFs on a rigid floor") && report.contains("](time_history.png)"));
    assert!(!report.contains("does not report DLFs"));
    let csv = std::fs::read_to_string(dir.join("time_history.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "t_s",
            "acc1_m_s2",
            "acc1_wb_rms1s_m_s2",
            "acc2_m_s2",
            "acc2_wb_rms1s_m_s2",
            "acc3_m_s2",
            "acc3_wb_rms1s_m_s2",
            "w1_dyn_mm",
            "w1ddot_m_s2",
            "crowd_force1_n",
            "w2_dyn_mm",
            "w2ddot_m_s2",
            "crowd_force2_n"
        ]
    );
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut rows = 0;
    for line in lines {
        let x: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        for (i, p) in points.iter().enumerate() {
            let psi: Vec<f64> = p["mode_shape"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let sum = psi[0] * x[col("w1ddot_m_s2")] + psi[1] * x[col("w2ddot_m_s2")];
            let acc = x[col(&format!("acc{}_m_s2", i + 1))];
            assert!(
                (acc - sum).abs() <= 1e-12 * acc.abs().max(1.0),
                "{acc} {sum}"
            );
        }
        rows += 1;
    }
    assert_eq!(rows, 6000);
    one_line_error(
        &["assess", sc.to_str().unwrap(), "--duration-s", "0"],
        "duration_s",
    );
    one_line_error(
        &["assess", sc.to_str().unwrap(), "--limit", "structure_hz=-1"],
        "structure_hz",
    );
}

/// `assess --sweep` of several modes: the files a one-mode sweep writes, each response point's
/// columns and checks, the JSON a row per value whose `si_value` is the value asked and whose
/// points are the several-mode assessment's at that rate (run alone), and a parameter of the
/// structure refused in one line.
#[test]
fn assess_sweep_of_several_modes_writes_a_row_per_value() {
    let dir = tmp("modes-sweep");
    let sc = example("two_mode_tier.toml");
    let s = sc.to_str().unwrap();
    let out = saltus()
        .args([
            "assess",
            s,
            "--duration-s",
            "4",
            "--sweep",
            "rate_hz:1.9:2.1:3",
            "--figure",
            "png",
            "--json",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "sweep.json",
        "sweep.csv",
        "sweep.csv.json",
        "sweep.png",
        "report.md",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4);
    let head: Vec<&str> = rows[0].split(',').collect();
    for c in [
        "rate_hz",
        "omega",
        "acc1_wb_rms1s_max_m_s2",
        "acc3_absmax_pct_g",
        "disp2_absmax_mm",
        "regime",
        "group1_dlf1",
        "pass1_wddot_wb_rms1s_max_m_s2",
        "pass3_wddot_absmax_pct_g",
        "pass_structure_hz",
        "pass_f_min",
    ] {
        assert!(head.contains(&c), "{c} not in {head:?}");
    }
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["si_param"], "rate_hz");
    assert_eq!(v["param"], "omega");
    assert_eq!(
        v["point_names"],
        serde_json::json!(["front", "back", "tip"])
    );
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    assert_eq!(points[1]["si_value"], 2.0);
    // The middle value is the scenario's own rate: its row is `assess` run alone.
    let alone = saltus()
        .args(["assess", s, "--duration-s", "4", "--json"])
        .output()
        .unwrap();
    let a: Value = serde_json::from_slice(&alone.stdout).unwrap();
    for (i, p) in a["points"].as_array().unwrap().iter().enumerate() {
        assert_eq!(points[1]["points"][i], p["vibration"], "point {i}");
    }
    assert_eq!(points[1]["regime"], a["regime"]);
    one_line_error(
        &[
            "assess",
            s,
            "--duration-s",
            "4",
            "--sweep",
            "structure_hz:3:4:2",
        ],
        "structure_hz",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
