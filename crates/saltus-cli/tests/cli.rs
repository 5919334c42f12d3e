//! End-to-end tests of the `saltus` binary.

use crate::util::{json_of, png_size, saltus};
use serde_json::Value;

#[test]
fn simulate_json_has_the_documented_structure() {
    let v = json_of(&[
        "simulate",
        "--gamma",
        "0.1",
        "--omega",
        "0.9",
        "--eta",
        "1.0",
        "--periods",
        "50",
    ]);
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut want = vec![
        "admissible",
        "contact_ratio",
        "events_per_period",
        "f_limit",
        "f_max",
        "f_min",
        "f_ok",
        "grazing_eta",
        "groups",
        "initial",
        "lambda1",
        "lambda1_stderr",
        "model",
        "params",
        "samples_per_period",
        "state_names",
        "z_limit",
        "z_ok",
        "period",
        "periods",
        "poincare",
        "regime",
        "transient",
        "x_end",
        "z_max",
        "z_min",
    ];
    want.sort_unstable();
    assert_eq!(keys, want);
    assert_eq!(v["params"]["gamma"], 0.1);
    assert_eq!(v["params"]["omega"], 0.9);
    assert_eq!(v["params"]["eta"], 1.0);
    let poincare = v["poincare"].as_array().unwrap();
    assert_eq!(poincare.len(), 50);
    assert!(poincare.iter().all(|p| p.as_array().unwrap().len() == 2));
    // The paper: period-1 jumping at eta = 1 (between grazing 0.318 and doubling near 1.58).
    assert_eq!(v["period"], 1);
    assert_eq!(v["regime"], "P1");
    assert_eq!(v["events_per_period"], 2.0);
    assert_eq!(v["admissible"], true);
    assert_eq!(v["initial"], serde_json::json!([-1.0, 0.0]));
    let c = v["contact_ratio"].as_f64().unwrap();
    assert!(c > 0.0 && c < 1.0, "{c}");
    assert_eq!(v["f_max"], 0.0);
    assert!(v.get("si").is_none());
}

/// Issue #24: one name per flag. The old spellings `--samples` and `--mass` still work, each
/// with one line on stderr naming its successor, and give the very bytes of the new ones;
/// `--mass-kg` with `--eta` is the paper's model's units layer, as `--person-hz` is.
#[test]
fn old_flag_spellings_warn_and_do_what_the_new_ones_do() {
    let run = |flags: &[&str]| {
        let out = saltus()
            .args([
                "simulate",
                "--eta",
                "1.8",
                "--periods",
                "2",
                "--si",
                "--json",
            ])
            .args(flags)
            .output()
            .unwrap();
        assert!(out.status.success(), "{flags:?}");
        (out.stdout, String::from_utf8(out.stderr).unwrap())
    };
    let (new, quiet) = run(&["--samples-per-period", "8", "--mass-kg", "70"]);
    let (old, warned) = run(&["--samples", "8", "--mass", "70"]);
    assert_eq!(quiet, "");
    assert_eq!(
        warned,
        "saltus: warning: --samples is deprecated, use --samples-per-period\n\
         saltus: warning: --mass is deprecated, use --mass-kg\n"
    );
    assert_eq!(new, old);
    // 70 kg, not the default 80: f_min_n = m g f_min.
    let v: Value = serde_json::from_slice(&new).unwrap();
    let want = 70.0 * 9.80665 * v["f_min"].as_f64().unwrap();
    assert!((v["si"]["f_min_n"].as_f64().unwrap() - want).abs() < 1e-9 * want.abs());
    assert_eq!(v["params"]["eta"], 1.8, "the paper's model");
    // Both spellings of one flag are refused together.
    let out = saltus()
        .args([
            "simulate",
            "--eta",
            "1",
            "--samples",
            "8",
            "--samples-per-period",
            "8",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn si_units_are_reported_on_request() {
    let v = json_of(&["simulate", "--eta", "1.0", "--periods", "5", "--si"]);
    let si = &v["si"];
    // y_s = g / (2 pi 3 Hz)^2 = 27.6 mm; z_max in mm = 1000 y_s max z; the floor's peak
    // acceleration eta Omega^2 g = 0.81 g = 81 %g.
    let y_s = 9.80665 / (2.0 * std::f64::consts::PI * 3.0f64).powi(2);
    assert!((si["y_s_mm"].as_f64().unwrap() - 1000.0 * y_s).abs() < 1e-12);
    let z_max = v["z_max"].as_f64().unwrap();
    assert!((si["z_max_mm"].as_f64().unwrap() - 1000.0 * y_s * z_max).abs() < 1e-12);
    assert!((si["eta_mm"].as_f64().unwrap() - 1000.0 * y_s).abs() < 1e-12);
    assert!((si["u0ddot_absmax_pct_g"].as_f64().unwrap() - 81.0).abs() < 1e-12);
    assert!((si["u0ddot_absmax_m_s2"].as_f64().unwrap() - 0.81 * 9.80665).abs() < 1e-12);
    assert!((si["rate_hz"].as_f64().unwrap() - 0.9 * 3.0).abs() < 1e-15);
}

#[test]
fn outputs_are_written_and_the_same_input_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let out = dir.path().join(format!("{name}.csv"));
        let ev = dir.path().join(format!("{name}-events.csv"));
        saltus()
            .args([
                "simulate",
                "--eta",
                "2.2",
                "--periods",
                "20",
                "--samples-per-period",
                "16",
            ])
            .arg("--out")
            .arg(&out)
            .arg("--events")
            .arg(&ev)
            .assert()
            .success();
        (std::fs::read(out).unwrap(), std::fs::read(ev).unwrap())
    };
    let (a, ea) = run("a");
    let (b, eb) = run("b");
    assert_eq!(a, b);
    assert_eq!(ea, eb);
    let text = String::from_utf8(a).unwrap();
    assert!(text.starts_with("tau,cycles,z,zdot,u0,u1,f,mode\n"));
    assert_eq!(text.lines().count(), 1 + 20 * 16);
    assert!(
        String::from_utf8(ea)
            .unwrap()
            .starts_with("tau,cycles,group,kind,z,zdot\n")
    );
    // No temporary file is left behind: the two runs' CSV files, each with its sidecar, and the
    // two runs' sidecars alike too.
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "a-events.csv",
            "a-events.csv.json",
            "a.csv",
            "a.csv.json",
            "b-events.csv",
            "b-events.csv.json",
            "b.csv",
            "b.csv.json"
        ],
    );
    for side in ["-events.csv.json", ".csv.json"] {
        let read = |run: &str| std::fs::read(dir.path().join(format!("{run}{side}"))).unwrap();
        assert_eq!(read("a"), read("b"), "{side}");
    }
    let json = dir.path().join("run.json");
    saltus()
        .args(["simulate", "--eta", "1.0", "--periods", "3"])
        .arg("--out")
        .arg(&json)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap();
    // One record: the --json report under `summary`, the tables as columns.
    assert_eq!(v["events"]["tau"].as_array().unwrap().len(), 6);
    assert_eq!(v["samples"]["tau"].as_array().unwrap().len(), 3 * 64);
    assert_eq!(v["periods"]["index"].as_array().unwrap().len(), 3);
    assert_eq!(v["poincare"]["z"].as_array().unwrap().len(), 3);
    assert_eq!(v["summary"]["periods"], 3);
    assert_eq!(v["summary"]["poincare"].as_array().unwrap().len(), 3);
}

/// Each bad input: the arguments, the exact one-line message, the exit code.
const BAD_INPUT: &[(&[&str], &str, i32)] = &[
    (
        &["simulate", "--gamma", "-0.1", "--eta", "1"],
        "saltus: invalid gamma = -0.1: damping ratio must be >= 0\n",
        1,
    ),
    (
        &["simulate", "--omega", "0", "--eta", "1"],
        "saltus: invalid omega = 0: frequency ratio must be > 0\n",
        1,
    ),
    (
        &["simulate", "--omega", "NaN", "--eta", "1"],
        "saltus: invalid omega = NaN: must be a finite number\n",
        1,
    ),
    (
        &["simulate", "--eta", "-1"],
        "saltus: invalid eta = -1: floor amplitude must be >= 0\n",
        1,
    ),
    (
        &["simulate", "--eta", "inf"],
        "saltus: invalid eta = inf: must be a finite number\n",
        1,
    ),
    (
        &["simulate", "--eta", "1", "--periods", "0"],
        "saltus: periods must be at least 1\n",
        1,
    ),
    (
        &[
            "simulate",
            "--eta",
            "1",
            "--periods",
            "10000000",
            "--samples-per-period",
            "64",
        ],
        "saltus: samples (periods x samples per period) = 640000000 is too large (limit 20000000)\n",
        1,
    ),
    (
        &["simulate", "--eta", "abc"],
        "saltus: invalid value 'abc' for '--eta <ETA>': invalid float literal\n",
        2,
    ),
    (
        &[
            "simulate",
            "--eta",
            "1",
            "--out",
            "/nonexistent-dir/run.csv",
        ],
        "saltus: cannot write /nonexistent-dir/run.csv: directory /nonexistent-dir does not exist\n",
        1,
    ),
    (
        &["simulate", "--eta", "1", "--out", "run.txt"],
        "saltus: cannot write run.txt: unknown extension (use .csv, .json or .parquet)\n",
        1,
    ),
    (
        &["simulate", "--eta", "1", "--events", "ev.json"],
        "saltus: cannot write ev.json: this output must be .csv or .parquet\n",
        1,
    ),
    (
        &["simulate", "--eta", "1", "--f-limit", "2"],
        "saltus: invalid f-limit = 2: force limit must be < 0\n",
        1,
    ),
    (
        &["grazing-eta", "--omega", "-2"],
        "saltus: invalid omega = -2: frequency ratio must be > 0\n",
        1,
    ),
];

#[test]
fn bad_input_gets_one_line_and_a_nonzero_exit() {
    for (args, message, code) in BAD_INPUT {
        let out = saltus().args(*args).assert().failure().code(*code);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(&stderr, message, "args {args:?}");
        assert!(out.get_output().stdout.is_empty());
    }
}

#[test]
fn a_failed_run_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    saltus()
        .args([
            "simulate",
            "--eta",
            "1",
            "--events",
            "/nonexistent-dir/ev.csv",
            "--out",
        ])
        .arg(&out)
        .assert()
        .failure();
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn help_carries_examples() {
    for args in [&["--help"][..], &["simulate", "--help"][..]] {
        let out = saltus().args(args).assert().success();
        let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
        assert!(text.contains("Examples:"), "{args:?}");
        assert!(text.contains("saltus simulate --gamma 0.1 --omega 0.9 --eta 1.0"));
    }
}

#[test]
fn grazing_reports_the_closed_form() {
    let out = saltus()
        .args(["grazing-eta", "--omega", "0.9", "--gamma", "0.1", "--json"])
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    // sqrt((1 - 0.81)^2 + 0.18^2) / (0.81 sqrt(1 + 0.0324)), computed by hand here.
    let want = (0.19f64 * 0.19 + 0.18 * 0.18).sqrt() / (0.81 * 1.0324f64.sqrt());
    assert!((v["grazing_eta"].as_f64().unwrap() - want).abs() < 1e-15);
}

#[test]
fn sweep_json_has_points_and_transitions() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("sweep.png");
    let csv = dir.path().join("sweep.csv");
    let out = saltus()
        .args([
            "sweep",
            "--param",
            "eta",
            "--start",
            "0.3",
            "--stop",
            "0.34",
            "--steps",
            "5",
            "--direction",
            "both",
            "--periods",
            "10",
            "--json",
        ])
        .arg("--plot")
        .arg(&plot)
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 10);
    for key in [
        "direction",
        "value",
        "period",
        "regime",
        "poincare",
        "f_min",
        "f_max",
        "z_max",
    ] {
        assert!(points[0].get(key).is_some(), "{key}");
    }
    assert_eq!(points[0]["poincare"].as_array().unwrap().len(), 10);
    let t = v["transitions"].as_array().unwrap();
    assert!(
        t.iter()
            .any(|t| t["before"] == "bobbing" && t["direction"] == "up")
    );
    assert_eq!(png_size(&plot), (1200, 900));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 10 * 10);
}

/// Down from the period-2 branch into the period-1 range (the first doubling is at
/// eta = 1.5826698052, by continuation): 200 periods leave eta = 1.567 alternating, labelled P2;
/// `--transient auto` runs on until the points have converged and labels every value on the right
/// side of the doubling, saying how many periods it took.
#[test]
fn sweep_transient_auto_labels_the_slowly_converging_p1_orbit_p1() {
    let args = [
        "sweep",
        "--param",
        "eta",
        "--start",
        "1.567",
        "--stop",
        "1.667",
        "--steps",
        "11",
        "--direction",
        "down",
    ];
    let at_1567 = |v: &Value| {
        v["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["value"] == 1.567)
            .unwrap()
            .clone()
    };
    let fixed = json_of(&args);
    let p = at_1567(&fixed);
    assert_eq!(p["regime"], "P2");
    assert_eq!(p["transient_used"], 200);
    assert_eq!(p["settled"], true);
    assert_eq!(p["transient_end"], "fixed");
    assert!(fixed.get("transient_cap").is_none());

    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sweep.csv");
    let out = saltus()
        .args(args)
        .args(["--transient", "auto", "--json", "--out"])
        .arg(&csv)
        .assert()
        .success();
    let auto: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(auto["transient_cap"], 20_000);
    let p = at_1567(&auto);
    assert_eq!(p["regime"], "P1");
    assert_eq!(p["transient_end"], "periodic");
    let used = p["transient_used"].as_u64().unwrap();
    assert!(used > 200 && used < 20_000, "{used}");
    for p in auto["points"].as_array().unwrap() {
        let want = if p["value"].as_f64().unwrap() < 1.582_669_805_2 {
            "P1"
        } else {
            "P2"
        };
        assert_eq!(p["regime"], want, "{p}");
        assert_eq!(p["settled"], true);
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let u = at("transient_used");
    assert_eq!((at("settled"), at("transient_end")), (u + 1, u + 2));
    let row: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("down,1.567,0,"))
        .unwrap()
        .split(',')
        .collect();
    assert_eq!(
        row[u..u + 3],
        [used.to_string().as_str(), "true", "periodic"],
        "{row:?}"
    );

    // A cap reached says so, in the text summary too.
    let out = saltus()
        .args(args)
        .args(["--transient", "auto", "--transient-cap", "300"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("automatic transient: 300 to 300 periods;"),
        "{text}"
    );
    assert!(!text.contains(" 0 of 11 values reached the cap"), "{text}");
}

#[test]
fn orbit_json_has_multipliers_and_the_determinant_check() {
    let v = json_of(&["orbit", "--eta", "1.0", "--period", "1"]);
    for key in [
        "state_names",
        "x",
        "multipliers",
        "spectral_radius",
        "stable",
        "sequence",
        "contact_time",
        "f_min",
        "z_max",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["stable"], true);
    let m = v["multipliers"].as_array().unwrap();
    assert_eq!(m.len(), 2);
    for m in m {
        let (re, im) = (m["re"].as_f64().unwrap(), m["im"].as_f64().unwrap());
        assert_eq!(m["abs"].as_f64().unwrap(), re.hypot(im));
    }
    // Liouville: ln det DP = -2 gamma t_contact (gamma = 0.1).
    let log_det = v["log_det"].as_f64().unwrap();
    let want = -0.2 * v["contact_time"].as_f64().unwrap();
    assert!((log_det - want).abs() < 1e-12);
    assert_eq!(v["log_det_expected"].as_f64().unwrap(), want);
    assert_eq!(v["sequence"].as_array().unwrap().len(), 1);
}

#[test]
fn continue_json_lists_the_bifurcations() {
    let v = json_of(&[
        "continuation",
        "--param",
        "eta",
        "--start",
        "0.1",
        "--stop",
        "1.7",
        "--switch-depth",
        "0",
    ]);
    let bifs = v["bifurcations"].as_array().unwrap();
    let kinds: Vec<&str> = bifs.iter().map(|b| b["kind"].as_str().unwrap()).collect();
    assert!(
        kinds.contains(&"grazing") && kinds.contains(&"fold") && kinds.contains(&"period-doubling"),
        "{kinds:?}"
    );
    for b in bifs {
        for key in ["kind", "value", "period", "multipliers"] {
            assert!(b.get(key).is_some(), "{key}");
        }
    }
    let pd = bifs
        .iter()
        .find(|b| b["kind"] == "period-doubling")
        .unwrap();
    // The paper reads the first period doubling as 1.58 (two decimals) off its sweep; the library
    // tests check the exact value against brute-force sweeps with long transients.
    assert!((pd["value"].as_f64().unwrap() - 1.58).abs() < 0.005);
    // Its multiplier is -1 there.
    let m = &pd["multipliers"][0];
    assert!((m["re"].as_f64().unwrap() + 1.0).abs() < 1e-6 && m["im"].as_f64().unwrap() == 0.0);
}

#[test]
fn lyapunov_json_reports_the_exponents_and_the_sum_rule() {
    let v = json_of(&["lyapunov", "--eta", "2.2", "--periods", "4000"]);
    let ex = v["exponents_per_tau"].as_array().unwrap();
    assert_eq!(ex.len(), 2);
    assert!(ex[0].as_f64().unwrap() > 0.0 && ex[1].as_f64().unwrap() < 0.0);
    assert!(v["exponents_per_period"].as_array().unwrap().len() == 2);
    assert!(v["sum_rule_error"].as_f64().unwrap().abs() < 1e-12);
    assert_eq!(v["regime"], "chaotic");
}

#[test]
fn map_shards_merge_into_the_single_run_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let grid = [
        "--x-axis",
        "omega:0.8:1.1:5",
        "--y-axis",
        "eta:0.2:2.2:6",
        "--transient",
        "100",
        "--periods",
        "40",
    ];
    let whole = dir.path().join("whole.csv");
    saltus()
        .arg("map")
        .args(grid)
        .arg("--out")
        .arg(&whole)
        .assert()
        .success();
    let mut parts = Vec::new();
    for k in 1..=3 {
        let p = dir.path().join(format!("part{k}.csv"));
        saltus()
            .arg("map")
            .args(grid)
            .args(["--shard", &format!("{k}/3")])
            .arg("--out")
            .arg(&p)
            .assert()
            .success();
        parts.push(p);
    }
    let merged = dir.path().join("merged.csv");
    saltus()
        .arg("merge")
        .args(parts.iter().rev())
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    // An incomplete set is refused with one line.
    let out = saltus()
        .arg("merge")
        .args(&parts[..2])
        .arg("--out")
        .arg(dir.path().join("x.csv"))
        .assert()
        .failure()
        .code(1);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("do not cover every cell"));
}

#[test]
fn basins_json_lists_the_attractors() {
    let v = json_of(&[
        "basins",
        "--eta",
        "1.0",
        "--i-range",
        "-3:1:5",
        "--j-range",
        "-2:2:5",
        "--transient",
        "300",
        "--periods",
        "50",
    ]);
    // The scenario's form (docs/conventions.md, `basins`): the slice z,zdot by default, one
    // [min, max] pair per component.
    assert_eq!(v["slice"], serde_json::json!(["z", "zdot"]));
    assert_eq!(v["state_names"], serde_json::json!(["z", "zdot"]));
    assert_eq!(v["i_range"], serde_json::json!([-3.0, 1.0, 5]));
    assert_eq!(v["j_range"], serde_json::json!([-2.0, 2.0, 5]));
    assert_eq!(v["model"], "jumper-floor");
    let bounds = v["attractors"][0]["bounds"].as_array().unwrap();
    assert_eq!(bounds.len(), 2);
    assert!(bounds.iter().all(|b| b.as_array().unwrap().len() == 2));
    // The old flags are aliases: the same output, with a warning each.
    let old = saltus()
        .args([
            "basins",
            "--eta",
            "1.0",
            "--z",
            "-3:1:5",
            "--zdot",
            "-2:2:5",
            "--transient",
            "300",
            "--periods",
            "50",
            "--json",
        ])
        .assert()
        .success();
    let out = old.get_output();
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap(),
        v
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "saltus: warning: --z is deprecated, use --i-range\n\
         saltus: warning: --zdot is deprecated, use --j-range\n"
    );
    // Another slice of the paper's model is refused, saying which it has.
    let out = saltus()
        .args([
            "basins",
            "--eta",
            "1.0",
            "--slice",
            "zdot,z",
            "--i-range",
            "-3:1:5",
            "--j-range",
            "-2:2:5",
        ])
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains("--slice z,zdot") && err.lines().count() == 1,
        "{err}"
    );
    assert_eq!(v["attractors"].as_array().unwrap().len(), 1);
    assert_eq!(v["ids"].as_array().unwrap().len(), 25);
}

/// Bad input of the analysis commands: the arguments, the exact one-line message, the exit code.
const BAD_ANALYSIS_INPUT: &[(&[&str], &str, i32)] = &[
    (
        &[
            "sweep", "--param", "eta", "--start", "2", "--stop", "1", "--steps", "10",
        ],
        "saltus: invalid to = 1: must be greater than --from\n",
        1,
    ),
    (
        &[
            "sweep", "--param", "eta", "--start", "0", "--stop", "1", "--steps", "0",
        ],
        "saltus: invalid steps = 0: must be at least 2 (both ends are included)\n",
        1,
    ),
    (
        &[
            "sweep", "--param", "eta", "--start", "NaN", "--stop", "1", "--steps", "5",
        ],
        "saltus: invalid from = NaN: must be a finite number\n",
        1,
    ),
    (
        &[
            "sweep", "--param", "omega", "--start", "0", "--stop", "1", "--steps", "5",
        ],
        "saltus: invalid omega = 0: frequency ratio must be > 0\n",
        1,
    ),
    (
        &[
            "sweep", "--param", "eta", "--start", "0", "--stop", "1", "--steps", "5", "--plot",
            "a.jpg",
        ],
        "saltus: cannot write a.jpg: unknown extension (use .png or .svg)\n",
        1,
    ),
    (
        &[
            "sweep", "--param", "mass", "--start", "0", "--stop", "1", "--steps", "5",
        ],
        "saltus: invalid value 'mass' for '--param <PARAM>'\n",
        2,
    ),
    (
        &[
            "sweep",
            "--param",
            "eta",
            "--start",
            "1",
            "--stop",
            "2",
            "--steps",
            "3",
            "--transient",
            "often",
        ],
        "saltus: invalid value 'often' for '--transient <N|auto>': 'often' is neither a number \
         of periods nor 'auto'\n",
        2,
    ),
    (
        &[
            "sweep",
            "--param",
            "eta",
            "--start",
            "1",
            "--stop",
            "2",
            "--steps",
            "3",
            "--transient-cap",
            "5000",
        ],
        "saltus: --transient-cap needs --transient auto\n",
        1,
    ),
    (
        &[
            "sweep",
            "--param",
            "eta",
            "--start",
            "1",
            "--stop",
            "2",
            "--steps",
            "3",
            "--transient",
            "auto",
            "--transient-cap",
            "199",
        ],
        "saltus: invalid --transient-cap = 199: must be at least 200, the fixed part of \
         --transient auto\n",
        1,
    ),
    (
        &[
            "sweep",
            "--param",
            "eta",
            "--start",
            "1",
            "--stop",
            "2",
            "--steps",
            "3",
            "--transient",
            "auto",
            "--transient-cap",
            "2000000000",
        ],
        "saltus: transient cap = 2000000000 is too large (limit 1000000000)\n",
        1,
    ),
    (
        &["orbit", "--eta", "1", "--period", "0"],
        "saltus: period must be at least 1\n",
        1,
    ),
    (
        &["orbit", "--eta", "1", "--guess", "1;2"],
        "saltus: invalid value '1;2' for '--guess <GUESS>': '1;2' is not a number\n",
        2,
    ),
    (
        &[
            "continuation",
            "--param",
            "eta",
            "--start",
            "2",
            "--stop",
            "1",
        ],
        "saltus: invalid to = 1: must be greater than --from\n",
        1,
    ),
    (
        &[
            "continuation",
            "--param",
            "eta",
            "--start",
            "0.1",
            "--stop",
            "1",
            "--max-step",
            "NaN",
        ],
        "saltus: invalid max-step = NaN: must be a finite number\n",
        1,
    ),
    (
        &[
            "continuation",
            "--param",
            "eta",
            "--start",
            "0.1",
            "--stop",
            "1",
            "--max-step",
            "0",
        ],
        "saltus: invalid max-step = 0: must be > 0\n",
        1,
    ),
    (
        &[
            "continuation",
            "--param",
            "gamma",
            "--start",
            "-1",
            "--stop",
            "1",
        ],
        "saltus: invalid gamma = -1: damping ratio must be >= 0\n",
        1,
    ),
    (
        &[
            "map",
            "--x-axis",
            "omega:1.5:0.5:10",
            "--y-axis",
            "eta:0:3:10",
        ],
        "saltus: invalid x = 0.5: the end of the range must be greater than its start\n",
        1,
    ),
    (
        &[
            "map",
            "--x-axis",
            "omega:0.5:1.5:1",
            "--y-axis",
            "eta:0:3:10",
        ],
        "saltus: invalid x = 1: the range needs at least 2 points\n",
        1,
    ),
    (
        &[
            "map",
            "--x-axis",
            "omega:0.5:1.5:10",
            "--y-axis",
            "omega:0:3:10",
        ],
        "saltus: invalid y = 0: the two axes must be different parameters\n",
        1,
    ),
    (
        &[
            "map",
            "--x-axis",
            "mass:0.5:1.5:10",
            "--y-axis",
            "eta:0:3:10",
        ],
        "saltus: the jumper-floor model has no parameter \"mass\" (it has: gamma, omega, eta)\n",
        1,
    ),
    (
        &["map", "--x-axis", "omega:0.5:1.5", "--y-axis", "eta:0:3:10"],
        "saltus: invalid value 'omega:0.5:1.5' for '--x-axis <X>': 'omega:0.5:1.5' is not of the form param:start:stop:n\n",
        2,
    ),
    (
        &[
            "map",
            "--x-axis",
            "omega:0.5:1.5:10",
            "--y-axis",
            "eta:0:3:10",
            "--shard",
            "5/4",
        ],
        "saltus: invalid shard = 5: must be K/N with 1 <= K <= N <= the number of rows\n",
        1,
    ),
    (
        &[
            "map",
            "--x-axis",
            "omega:0.5:1.5:3000",
            "--y-axis",
            "eta:0:3:3000",
        ],
        "saltus: grid points = 9000000 is too large (limit 4000000)\n",
        1,
    ),
    (
        &[
            "basins",
            "--eta",
            "1",
            "--i-range",
            "2:1:10",
            "--j-range",
            "-1:1:10",
        ],
        "saltus: invalid z = 1: the end of the range must be greater than its start\n",
        1,
    ),
    (
        &["lyapunov", "--eta", "1", "--periods", "0"],
        "saltus: periods must be at least 1\n",
        1,
    ),
];

#[test]
fn bad_analysis_input_gets_one_line_and_a_nonzero_exit() {
    for (args, message, code) in BAD_ANALYSIS_INPUT {
        let out = saltus().args(*args).assert().failure().code(*code);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(&stderr, message, "args {args:?}");
        assert!(out.get_output().stdout.is_empty(), "args {args:?}");
    }
}

#[test]
fn newton_failure_is_one_line_with_iterations_and_residual() {
    // A guess that Newton cannot bring home in 2 iterations.
    let out = saltus()
        .args([
            "orbit",
            "--eta",
            "2.5",
            "--guess",
            "500,-400",
            "--max-iter",
            "2",
        ])
        .assert()
        .failure()
        .code(1);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("saltus: Newton did not converge in 2 iterations (residual "),
        "{err}"
    );
}

/// Regression: a person in the air the whole time was labelled `bobbing (no flight)` beside
/// `flight fraction: 1.0000`, and a sweep value without contact `bobbing` with a jump height of
/// 6182.
#[test]
fn a_run_without_contact_is_labelled_airborne_not_bobbing() {
    let args = [
        "simulate",
        "--eta",
        "1",
        "--initial",
        "0,100",
        "--transient",
        "0",
        "--periods",
        "5",
    ];
    let out = saltus().args(args).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("regime:          airborne (no contact)\n"),
        "{text}"
    );
    assert!(text.contains("contact ratio:   0.0000\n"), "{text}");
    let v = json_of(&args);
    assert_eq!(v["regime"], "airborne");
    assert_eq!(v["events_per_period"], 0.0);
    // Below grazing the person bobs: in contact throughout.
    let v = json_of(&["simulate", "--eta", "0.2"]);
    assert_eq!(v["regime"], "bobbing");
    assert_eq!(v["contact_ratio"], 1.0);
    let v = json_of(&[
        "sweep",
        "--param",
        "eta",
        "--start",
        "50",
        "--stop",
        "100",
        "--steps",
        "3",
        "--periods",
        "10",
    ]);
    let first = &v["points"][0];
    assert_eq!(first["value"], 50.0);
    assert_eq!(first["f_min"], 0.0);
    assert_eq!(first["regime"], "airborne");
    assert!(
        v["points"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["regime"] != "bobbing")
    );
}

/// Regression: `orbit --eta 1 --period 3` returned the period-1 orbit labelled as period 3.
#[test]
fn orbit_reports_the_minimal_period_of_what_it_found() {
    let v = json_of(&["orbit", "--eta", "1", "--period", "3"]);
    assert_eq!(v["period"], 3);
    assert_eq!(v["minimal_period"], 1);
    let out = saltus()
        .args(["orbit", "--eta", "1", "--period", "3"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.starts_with("period-1 orbit at "), "{text}");
    assert!(
        text.contains("note: the period-3 request found a period-1 orbit"),
        "{text}"
    );
    let v = json_of(&["orbit", "--eta", "1.8", "--period", "2"]);
    assert_eq!(v["minimal_period"], 2);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0);
}

/// Regression: `orbit --eta 1e3` said "Newton did not converge in 0 iterations"; the first
/// Newton step is singular (a period spent wholly in flight has DP - I singular).
#[test]
fn a_singular_newton_step_is_named_as_such() {
    let out = saltus()
        .args(["orbit", "--eta", "1e3"])
        .assert()
        .failure()
        .code(1);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("saltus: Newton step 0 is singular"),
        "{err}"
    );
}

/// Regression: without --guess, Newton silently started from the attractor reached from rest
/// even when that attractor was not of the requested period.
#[test]
fn orbit_says_when_its_starting_guess_is_not_of_the_requested_period() {
    // At eta = 1 the attractor is period 1: a period-2 request starts from it without warning.
    let v = json_of(&["orbit", "--eta", "1", "--period", "2"]);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0);
    // At eta = 1.8 it is period 2: a period-1 request starts from a point that is not a fixed
    // point, and says so (whether or not Newton then converges).
    let out = saltus()
        .args(["orbit", "--eta", "1.8", "--period", "1"])
        .assert();
    let o = out.get_output();
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        all.contains("warning: the attractor reached from rest after 2000 periods is of period 2 (not of period 1)"),
        "{all}"
    );
}

/// Regression: `continuation --param gamma --start 0 --stop 0.1 --eta 0.2` (`continue --param
/// gamma --from 0 --to 0.1 --eta 0.2`) failed with
/// `invalid gamma = -0.000001`, a value the user never gave.
#[test]
fn continuation_from_the_gamma_0_boundary_stays_in_the_domain() {
    let args = [
        "continuation",
        "--param",
        "gamma",
        "--start",
        "0",
        "--stop",
        "0.1",
        "--eta",
        "0.2",
    ];
    let v = json_of(&args);
    let branches = v["branches"].as_array().unwrap();
    assert!(!branches.is_empty());
    for b in branches {
        let reason = b["end"].as_str().unwrap();
        assert!(
            [
                "left-range",
                "domain-boundary",
                "max-points",
                "step-too-small"
            ]
            .contains(&reason),
            "{reason}"
        );
        for p in b["points"].as_array().unwrap() {
            assert!(p["value"].as_f64().unwrap() >= 0.0);
        }
        if reason == "domain-boundary" {
            assert_eq!(b["end_value"], 0.0);
            assert_eq!(
                b["points"].as_array().unwrap().last().unwrap()["value"],
                0.0
            );
        }
    }
    let out = saltus().args(args).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("branch of period 1: "), "{text}");
    assert!(!text.contains("-0.000001"), "{text}");
}

/// The shards `k/n` of a small map, written into `dir` as `part-k-of-n.csv`.
fn small_map_shards(dir: &std::path::Path, shards: &[(usize, usize)]) -> Vec<std::path::PathBuf> {
    shards
        .iter()
        .map(|&(k, n)| {
            let p = dir.join(format!("part-{k}-of-{n}.csv"));
            saltus()
                .args([
                    "map",
                    "--x-axis",
                    "omega:0.8:1.1:3",
                    "--y-axis",
                    "eta:0.2:2.2:4",
                    "--transient",
                    "20",
                    "--periods",
                    "10",
                    "--shard",
                    &format!("{k}/{n}"),
                ])
                .arg("--out")
                .arg(&p)
                .assert()
                .success();
            p
        })
        .collect()
}

/// `merge` used to accept corrupt shards and copy the corruption into the map. Each case: how the
/// second of three shards is corrupted, and the problem the one-line error must report at which
/// line of that shard.
#[test]
fn merge_refuses_corrupt_shards_naming_file_and_line() {
    type Corrupt = fn(&str) -> String;
    let cases: &[(&str, Corrupt, usize, &str)] = &[
        (
            "truncated last line",
            |t| t[..t.len() - 3].to_string(),
            // 2/3 of 4 rows is row 1 alone: lines 3 to 5.
            5,
            "the last line is truncated (the text does not end with a newline)",
        ),
        (
            "a field replaced by text",
            |t| {
                let mut lines: Vec<String> = t.lines().map(String::from).collect();
                let mut f: Vec<&str> = lines[2].split(',').collect();
                f[7] = "abc";
                lines[2] = f.join(",");
                lines.join("\n") + "\n"
            },
            3,
            "lambda1 = 'abc' is not a number",
        ),
        (
            "a header with zero rows",
            |t| t.replacen("eta:0.2:2.2:4", "eta:0.2:2.2:0", 1),
            1,
            "the header names no valid map: invalid y = 0: the range needs at least 2 points",
        ),
        (
            "a row count whose product overflows",
            |t| {
                t.replacen("omega:0.8:1.1:3", "omega:0.8:1.1:4294967296", 1)
                    .replacen("eta:0.2:2.2:4", "eta:0.2:2.2:4294967296", 1)
            },
            1,
            "a grid of 4294967296 x 4294967296 points is too large (limit 4000000)",
        ),
        (
            "no cells",
            |t| t.lines().take(2).collect::<Vec<_>>().join("\n") + "\n",
            3,
            "the shard has no cells (every shard holds at least one row)",
        ),
        (
            "a row index outside the grid",
            |t| {
                let mut lines: Vec<String> = t.lines().map(String::from).collect();
                let mut f: Vec<&str> = lines[2].split(',').collect();
                f[1] = "7";
                lines[2] = f.join(",");
                lines.join("\n") + "\n"
            },
            3,
            "iy = 7 is outside the grid's 4 rows",
        ),
        (
            "a line dropped from the middle",
            |t| {
                let mut lines: Vec<&str> = t.lines().collect();
                lines.remove(3);
                lines.join("\n") + "\n"
            },
            4,
            "expected the cell ix = 1, iy = 1 here, found ix = 2, iy = 1",
        ),
        (
            "an x value off the grid",
            |t| {
                let mut lines: Vec<String> = t.lines().map(String::from).collect();
                let mut f: Vec<&str> = lines[2].split(',').collect();
                f[2] = "0.9";
                lines[2] = f.join(",");
                lines.join("\n") + "\n"
            },
            3,
            "x = 0.9 is not the grid's value 0.8 at ix = 0",
        ),
        (
            "a regime code that is not the regime's",
            |t| {
                let mut lines: Vec<String> = t.lines().map(String::from).collect();
                let mut f: Vec<&str> = lines[2].split(',').collect();
                f[5] = "100";
                lines[2] = f.join(",");
                lines.join("\n") + "\n"
            },
            3,
            "is not the code",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    let parts = small_map_shards(dir.path(), &[(1, 3), (2, 3), (3, 3)]);
    // The shard's text: the header line (from its sidecar), then its CSV. Each corruption is
    // written back as a forger would, with the sidecar's checksum made to match (a shard
    // whose checksum does not match is refused before any of these checks).
    let sidecar = dir.path().join("part-2-of-3.csv.json");
    let good_side = std::fs::read_to_string(&sidecar).unwrap();
    let meta: serde_json::Value = serde_json::from_str(&good_side).unwrap();
    let good_csv = std::fs::read_to_string(&parts[1]).unwrap();
    let good = format!(
        "{}\n{good_csv}",
        meta["saltus.map.header"].as_str().unwrap()
    );
    let merged = dir.path().join("merged.csv");
    for (what, corrupt, line, problem) in cases {
        let bad = corrupt(&good);
        let (header, csv) = bad.split_once('\n').unwrap_or((&bad, ""));
        let mut m = meta.clone();
        m["saltus.map.header"] = header.into();
        m["saltus.map.sha256"] = saltus::models::jumper_floor::map::data_sha256(header, csv).into();
        std::fs::write(&sidecar, m.to_string()).unwrap();
        std::fs::write(&parts[1], csv).unwrap();
        let out = saltus()
            .arg("merge")
            .args(&parts)
            .arg("--out")
            .arg(&merged)
            .assert()
            .failure()
            .code(1);
        let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        // The header's line is the sidecar's; the text's line n is the CSV's line n - 1.
        let prefix = match line {
            1 => format!("saltus: {}: ", sidecar.display()),
            n => format!("saltus: {}:{}: ", parts[1].display(), n - 1),
        };
        assert!(err.starts_with(&prefix), "{what}: {err}");
        assert!(err.contains(problem), "{what}: {err}");
        assert_eq!(err.lines().count(), 1, "{what}: {err}");
        assert!(!merged.exists(), "{what}: merge wrote its output");
    }
    // The uncorrupted shards still merge.
    std::fs::write(&parts[1], &good_csv).unwrap();
    std::fs::write(&sidecar, &good_side).unwrap();
    saltus()
        .arg("merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
}

/// Shards of two splittings of one map that overlap: row 1 is in both `1/2` and `2/4`.
#[test]
fn merge_refuses_a_row_that_two_shards_hold() {
    let dir = tempfile::tempdir().unwrap();
    let parts = small_map_shards(dir.path(), &[(1, 2), (2, 4), (2, 2)]);
    let merged = dir.path().join("merged.csv");
    let out = saltus()
        .arg("merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .assert()
        .failure()
        .code(1);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    // Row 1 is the second row of 1/2 (CSV line 2 + 3 cells) and the first of 2/4.
    assert_eq!(
        err,
        format!(
            "saltus: {}:2: row iy = 1 is also in {}, line 5\n",
            parts[1].display(),
            parts[0].display()
        )
    );
    assert!(!merged.exists());
}

/// `simulate --out same.csv --events same.csv` used to succeed with only the events in the file.
/// Two outputs naming one file, however spelt, are refused before any work.
#[test]
fn two_outputs_naming_one_file_are_refused() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "simulate", "--eta", "1", "--out", "same.csv", "--events", "same.csv",
            ],
            "saltus: --out same.csv and --events same.csv name the same file: give each output its own\n",
        ),
        (
            &[
                "simulate",
                "--eta",
                "1",
                "--out",
                "same.csv",
                "--events",
                "./same.csv",
            ],
            "saltus: --out same.csv and --events ./same.csv name the same file: give each output its own\n",
        ),
        (
            &[
                "simulate",
                "--eta",
                "1",
                "--out",
                "sub/../same.csv",
                "--events",
                "same.csv",
            ],
            "saltus: --out sub/../same.csv and --events same.csv name the same file: give each output its own\n",
        ),
        // A CSV's sidecar (issue #24) is an output too.
        (
            &[
                "simulate",
                "--eta",
                "1",
                "--out",
                "ev.csv.json",
                "--events",
                "ev.csv",
            ],
            "saltus: --out ev.csv.json and the sidecar of --events ev.csv.json name the same file: give each output its own\n",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    for (args, message) in cases {
        let out = saltus()
            .current_dir(dir.path())
            .args(*args)
            .assert()
            .failure()
            .code(1);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(&stderr, message, "args {args:?}");
        assert!(out.get_output().stdout.is_empty());
        assert!(!dir.path().join("same.csv").exists(), "args {args:?}");
    }
    // Two different files in one directory are fine.
    saltus()
        .current_dir(dir.path())
        .args(["simulate", "--eta", "1", "--periods", "2"])
        .args(["--out", "same.csv", "--events", "./other.csv"])
        .assert()
        .success();
}

/// Outputs used to be created with mode 0600 whatever the umask (tempfile's default).
#[test]
fn outputs_get_the_mode_the_umask_gives() {
    let bin = assert_cmd::cargo::cargo_bin("saltus");
    for (umask, mode) in [("022", 0o644), ("077", 0o600), ("002", 0o664)] {
        let dir = tempfile::tempdir().unwrap();
        let status = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!(
                "umask {umask} && \"$0\" simulate --eta 1 --periods 2 --out run.csv --events ev.csv \
                 && \"$0\" sweep --param eta --from 0.3 --to 0.4 --steps 2 --keep 5 --plot sweep.svg"
            ))
            .arg(&bin)
            .current_dir(dir.path())
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success());
        use std::os::unix::fs::PermissionsExt;
        for name in ["run.csv", "ev.csv", "sweep.svg"] {
            let got = std::fs::metadata(dir.path().join(name))
                .unwrap()
                .permissions()
                .mode()
                & 0o777;
            assert_eq!(got, mode, "umask {umask}, {name}: {got:o}");
        }
    }
}

/// The entries of `dir` whose names start with `.saltus-` (temporary files and directories).
fn saltus_temporaries(dir: &std::path::Path) -> Vec<std::ffi::OsString> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().starts_with(".saltus-"))
        .collect()
}

/// Starts `args` in `dir`, waits until a `.saltus-*` temporary appears there, sends SIGTERM and
/// returns the exit status.
fn terminate_once_writing(dir: &std::path::Path, args: &[&str]) -> std::process::ExitStatus {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("saltus"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while saltus_temporaries(dir).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{args:?} ended before writing was seen"
        );
        assert!(started.elapsed().as_secs() < 120, "{args:?}: no temporary");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let killed = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    child.wait().unwrap()
}

/// A killed write used to leave its hidden temporary file behind.
#[test]
fn sigterm_during_a_write_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    // About 2.6 million samples: the CSV takes a while to write.
    let status = terminate_once_writing(
        dir.path(),
        &[
            "simulate",
            "--eta",
            "2.2",
            "--transient",
            "0",
            "--periods",
            "40000",
            "--samples-per-period",
            "64",
            "--out",
            "big.csv",
        ],
    );
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert_eq!(
        saltus_temporaries(dir.path()),
        Vec::<std::ffi::OsString>::new()
    );
    assert!(!dir.path().join("big.csv").exists());
}

/// A killed `reproduce` used to leave a directory of figures that looked like a result.
#[test]
fn sigterm_during_reproduce_leaves_no_directory() {
    let dir = tempfile::tempdir().unwrap();
    let status = terminate_once_writing(dir.path(), &["reproduce", "--out", "rep"]);
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert_eq!(
        saltus_temporaries(dir.path()),
        Vec::<std::ffi::OsString>::new()
    );
    assert!(!dir.path().join("rep").exists());
}

/// An output directory that takes no file used to be found only after the computation. The
/// cases fail for root too: a parent that is a regular file, and /proc, where no file can be
/// created. The runs asked for are long, so a check made after the work would show as a slow test.
#[test]
fn an_unwritable_output_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, "").unwrap();
    let f = file.display();
    let slow_simulate = [
        "simulate",
        "--eta",
        "2.2",
        "--periods",
        "300000",
        "--samples-per-period",
        "0",
    ];
    let slow_sweep = [
        "sweep", "--param", "eta", "--start", "0", "--stop", "3", "--steps", "30001",
    ];
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            [&slow_simulate[..], &["--out", &format!("{f}/run.csv")]].concat(),
            format!("saltus: cannot write {f}/run.csv: {f} is not a directory\n"),
        ),
        (
            [&slow_simulate[..], &["--events", "/proc/ev.csv"]].concat(),
            "saltus: cannot write /proc/ev.csv: cannot create a file in /proc: No such file or directory (os error 2)\n".into(),
        ),
        (
            [&slow_sweep[..], &["--plot", "/proc/sweep.png"]].concat(),
            "saltus: cannot write /proc/sweep.png: cannot create a file in /proc: No such file or directory (os error 2)\n".into(),
        ),
        (
            [&slow_sweep[..], &["--out", &format!("{f}/sweep.csv")]].concat(),
            format!("saltus: cannot write {f}/sweep.csv: {f} is not a directory\n"),
        ),
    ]
    .into_iter()
    .map(|(args, m)| (args.iter().map(|a| a.to_string()).collect(), m))
    .collect();
    for (args, message) in &cases {
        let out = saltus().args(args).assert().failure().code(1);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(&stderr, message, "args {args:?}");
    }
}

/// `reproduce` into a directory it cannot create used to print a progress line and an error about
/// a figure.
#[test]
fn reproduce_into_an_impossible_directory_is_one_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, "").unwrap();
    let f = file.display();
    for (out, message) in [
        (
            format!("{f}/sub"),
            format!("saltus: cannot create directory {f}/sub: {f} is not a directory\n"),
        ),
        (
            f.to_string(),
            format!("saltus: cannot create directory {f}: it is not a directory\n"),
        ),
        (
            "/proc/saltus-reproduce".into(),
            "saltus: cannot create directory /proc/saltus-reproduce: cannot create a file in /proc: No such file or directory (os error 2)\n".into(),
        ),
    ] {
        let run = saltus()
            .args(["reproduce", "--out", &out])
            .assert()
            .failure()
            .code(1);
        let stderr = String::from_utf8(run.get_output().stderr.clone()).unwrap();
        assert_eq!(stderr, message);
        assert!(run.get_output().stdout.is_empty());
    }
}

/// Clap's errors, one line each: missing flags used to be reported without their names, and
/// negative values clap does not take for numbers (`-inf`, `-1/2`) as unknown flags.
const ARGUMENT_ERRORS: &[(&[&str], &str)] = &[
    (
        &["simulate"],
        "saltus: missing required argument: --eta <ETA>\n",
    ),
    (
        &["sweep", "--param", "eta"],
        "saltus: missing required arguments: --start <START>, --stop <STOP>, --steps <STEPS>\n",
    ),
    (
        &["continuation"],
        "saltus: missing required arguments: --param <PARAM>, --start <START>, --stop <STOP>\n",
    ),
    (
        &["map", "--x-axis", "omega:0.5:1.5:4"],
        "saltus: missing required argument: --y-axis <Y>\n",
    ),
    (
        &["merge"],
        "saltus: missing required arguments: --out <FILE>, <SHARDS>...\n",
    ),
    (
        &["basins", "--eta", "1"],
        "saltus: missing required arguments: --i-range <I_RANGE>, --j-range <J_RANGE>\n",
    ),
    (
        &["grazing-eta"],
        "saltus: missing required argument: --omega <OMEGA>\n",
    ),
    (
        &["orbit"],
        "saltus: missing required argument: --eta <ETA>\n",
    ),
    (
        &["lyapunov"],
        "saltus: missing required argument: --eta <ETA>\n",
    ),
    (
        &["simulate", "--eta", "--json"],
        "saltus: a value is required for '--eta <ETA>' but none was supplied\n",
    ),
];

/// Negative values of every spelling reach the validation and get its message.
const NEGATIVE_VALUES: &[(&[&str], &str)] = &[
    (
        &["simulate", "--eta", "-inf"],
        "saltus: invalid eta = -inf: must be a finite number\n",
    ),
    (
        &["simulate", "--eta", "-nan"],
        "saltus: invalid eta = NaN: must be a finite number\n",
    ),
    (
        &["simulate", "--eta", "-Infinity"],
        "saltus: invalid eta = -inf: must be a finite number\n",
    ),
    (
        &["simulate", "--eta", "1", "--initial=-inf,0"],
        "saltus: invalid z0 = -inf: must be a finite number\n",
    ),
    (
        &[
            "sweep", "--param", "eta", "--start", "-inf", "--stop", "1", "--steps", "3",
        ],
        "saltus: invalid from = -inf: must be a finite number\n",
    ),
    (
        &["grazing-eta", "--omega", "-.5"],
        "saltus: invalid omega = -0.5: frequency ratio must be > 0\n",
    ),
    (
        &["orbit", "--eta", "1", "--guess", "-inf,0"],
        "saltus: invalid z0 = -inf: must be a finite number\n",
    ),
    (
        &[
            "basins",
            "--eta",
            "1",
            "--i-range",
            "-inf:1:3",
            "--j-range",
            "0:1:3",
        ],
        "saltus: invalid z = -inf: must be a finite number\n",
    ),
    (
        &[
            "map",
            "--x-axis",
            "omega:0.5:1.5:4",
            "--y-axis",
            "eta:0:1:4",
            "--shard",
            "-1/2",
        ],
        "saltus: invalid shard '-1/2': use K/N\n",
    ),
];

#[test]
fn argument_errors_name_the_flags_and_negative_values_reach_validation() {
    for (args, message) in ARGUMENT_ERRORS {
        let out = saltus().args(*args).assert().failure().code(2);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(&stderr, message, "args {args:?}");
    }
    for (args, message) in NEGATIVE_VALUES {
        let out = saltus().args(*args).assert().failure().code(1);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(&stderr, message, "args {args:?}");
    }
}

/// `lyapunov --periods 1` used to print `+- NaN per period`.
#[test]
fn lyapunov_with_too_few_periods_says_there_is_no_error_estimate() {
    let args = ["lyapunov", "--eta", "2.2", "--transient", "10"];
    let out = saltus()
        .args(args)
        .args(["--periods", "1"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with("per period, error: no estimate (needs at least 2 periods))"),
        "{text}"
    );
    assert!(!text.contains("NaN"), "{text}");
    let mut json = args.to_vec();
    json.extend(["--periods", "1"]);
    let v = json_of(&json);
    assert!(v["lambda1_stderr"].is_null());
    assert_eq!(v["lambda1_stderr_min_periods"], 2);
    // With the periods it needs there is an estimate.
    json.truncate(args.len());
    json.extend(["--periods", "2"]);
    let v = json_of(&json);
    assert!(v["lambda1_stderr"].as_f64().unwrap().is_finite());
    let out = saltus()
        .args(args)
        .args(["--periods", "2"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.lines().next().unwrap().contains(" +- "), "{text}");
}

/// docs/conventions.md renamed commands and flags; the old spellings still run, each with one
/// warning line on stderr, and give the same output as the new ones.
#[test]
fn old_command_and_flag_names_run_with_a_warning() {
    let run = |args: &[&str]| {
        let out = saltus().args(args).assert().success();
        let o = out.get_output();
        (
            String::from_utf8(o.stdout.clone()).unwrap(),
            String::from_utf8(o.stderr.clone()).unwrap(),
        )
    };
    let cases: [(&[&str], &[&str], &[&str]); 5] = [
        (
            &[
                "continue", "--param", "eta", "--from", "0.1", "--to", "1.2", "--json",
            ],
            &[
                "continuation",
                "--param",
                "eta",
                "--start",
                "0.1",
                "--stop",
                "1.2",
                "--json",
            ],
            &[
                "`saltus continue` is deprecated",
                "--from is deprecated",
                "--to is deprecated",
            ],
        ),
        (
            &["grazing", "--omega", "0.9", "--json"],
            &["grazing-eta", "--omega", "0.9", "--json"],
            &["`saltus grazing` is deprecated, use `saltus grazing-eta`"],
        ),
        (
            &[
                "sweep", "--param", "eta", "--from=1", "--to", "2", "--steps", "3", "--keep", "4",
                "--json",
            ],
            &[
                "sweep",
                "--param",
                "eta",
                "--start=1",
                "--stop",
                "2",
                "--steps",
                "3",
                "--periods",
                "4",
                "--json",
            ],
            &["--keep is deprecated, use --periods"],
        ),
        (
            &[
                "continue",
                "--param",
                "eta",
                "--from",
                "1",
                "--to",
                "1.1",
                "--start",
                "-2.84,1.40",
                "--json",
            ],
            &[
                "continuation",
                "--param",
                "eta",
                "--start",
                "1",
                "--stop",
                "1.1",
                "--guess",
                "-2.84,1.40",
                "--json",
            ],
            &["--start z,zdot is deprecated, use --guess z,zdot"],
        ),
        (
            &[
                "calibrate",
                "--rate-hz",
                "2",
                "--damping",
                "0.1",
                "--g",
                "9.81",
                "--contact-ratio",
                "0.34",
                "--json",
            ],
            &[
                "calibrate",
                "--rate-hz",
                "2",
                "--person-damping",
                "0.1",
                "--gravity-m-s2",
                "9.81",
                "--contact-ratio",
                "0.34",
                "--json",
            ],
            &[
                "--damping is deprecated",
                "--g is deprecated, use --gravity-m-s2",
            ],
        ),
    ];
    for (old, new, warnings) in cases {
        let (out_old, err_old) = run(old);
        let (out_new, err_new) = run(new);
        assert_eq!(out_old, out_new, "{old:?}");
        for w in warnings {
            assert!(err_old.contains(w), "{old:?}: {err_old}");
        }
        assert!(!err_new.contains("deprecated"), "{new:?}: {err_new}");
    }
    // The old names stay out of --help.
    let (help, _) = run(&["--help"]);
    assert!(
        help.contains("continuation") && help.contains("grazing-eta"),
        "{help}"
    );
    assert!(
        !help.contains("  continue ") && !help.contains("  grazing "),
        "{help}"
    );
    let (help, _) = run(&["sweep", "--help"]);
    assert!(help.contains("--start") && !help.contains("--from") && !help.contains("--keep"));
}
