//! The analyses of a scenario's coupled model: `sweep`, `orbit`, `continue`, `lyapunov`, `map`
//! and `basins` with `--scenario` (sizes kept tiny: each run well under 2 s).

use crate::util::{json_of, saltus, stderr_of_failure, stdout_of};
use assert_cmd::Command;

const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/scenarios/grandstand.toml"
);

const STATE: [&str; 6] = ["z1", "z1dot", "z2", "z2dot", "w", "wdot"];

#[test]
fn sweep_in_jump_hz_writes_the_si_column_and_every_state_component() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sweep.csv");
    let text = stdout_of(&[
        "sweep",
        "--scenario",
        SCENARIO,
        "--param",
        "jump_hz",
        "--start",
        "1.8",
        "--stop",
        "2.2",
        "--steps",
        "3",
        "--transient",
        "20",
        "--periods",
        "5",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        text.contains("rate_hz from 1.8 to 2.2 (omega from "),
        "{text}"
    );
    let body = std::fs::read_to_string(&csv).unwrap();
    let mut lines = body.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // The paper's model's columns in its order (one report for both kinds), then what a
    // crowd on a structure adds.
    assert_eq!(&header[..4], &["direction", "omega", "rate_hz", "k"]);
    assert_eq!(&header[4..10], &STATE);
    assert_eq!(
        &header[10..],
        &[
            "period",
            "regime",
            "f_min",
            "f_max",
            "z_max",
            "f_ok",
            "z_ok",
            "transient_used",
            "settled",
            "transient_end",
            "lambda1",
            "events_per_period",
            "group1_f_min",
            "group1_f_max",
            "group1_z_max",
            "group1_contact_ratio",
            "group2_f_min",
            "group2_f_max",
            "group2_z_max",
            "group2_contact_ratio",
            "w_absmax_mm",
            "wddot_absmax_m_s2",
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // One row per kept Poincare point: 3 values x 5 points.
    assert_eq!(rows.len(), 15);
    let si: Vec<&str> = rows.iter().step_by(5).map(|r| r[2]).collect();
    // A real column is written as floats (issue #24): 2.0, not 2.
    assert_eq!(si, ["1.8", "2.0", "2.2"]);
    // omega = jump_hz / 3 Hz (group 1's natural frequency).
    let omega: f64 = rows[5][1].parse().unwrap();
    assert!((omega - 2.0 / 3.0).abs() < 1e-15, "{omega}");
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[0], "up");
        for v in &r[4..10] {
            assert!(v.parse::<f64>().unwrap().is_finite());
        }
        // The crowd's extremes are the worst of its groups'.
        let col = |n: &str| -> f64 {
            r[header.iter().position(|h| *h == n).unwrap()]
                .parse()
                .unwrap()
        };
        assert_eq!(col("f_min"), col("group1_f_min").min(col("group2_f_min")));
        assert_eq!(col("z_max"), col("group1_z_max").max(col("group2_z_max")));
    }
}

#[test]
fn sweep_json_and_directions() {
    let v = json_of(&[
        "sweep",
        "--scenario",
        SCENARIO,
        "--param",
        "beta",
        "--start",
        "1.2",
        "--stop",
        "1.4",
        "--steps",
        "2",
        "--transient",
        "10",
        "--periods",
        "4",
        "--direction",
        "both",
    ]);
    assert_eq!(v["param"], "beta");
    assert_eq!(v["si_param"], "structure_hz");
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 4);
    assert_eq!(pts[0]["direction"], "up");
    assert_eq!(pts[2]["direction"], "down");
    assert_eq!(pts[2]["value"], 1.4);
    let si = pts[0]["si_value"].as_f64().unwrap();
    assert!((si - 3.6).abs() < 1e-12, "{si}");
    assert_eq!(pts[0]["poincare"].as_array().unwrap().len(), 4);
    assert_eq!(pts[0]["poincare"][0].as_array().unwrap().len(), 6);
    assert!(pts[0]["regime"].is_string());
    assert!(pts[0]["lambda1"].is_number());
}

/// `--transient auto` with a scenario (the paper's model had it alone): the first value's kept
/// periods are exactly those after a fixed transient of the periods the automatic one used.
#[test]
fn a_scenario_sweep_takes_the_automatic_transient() {
    let args = |transient: &str| {
        json_of(&[
            "sweep",
            "--scenario",
            SCENARIO,
            "--param",
            "jump_hz",
            "--start",
            "1.8",
            "--stop",
            "2.2",
            "--steps",
            "3",
            "--transient",
            transient,
            "--periods",
            "20",
        ])
    };
    let auto = args("auto");
    assert_eq!(auto["transient_cap"], 20_000);
    let p = &auto["points"][0];
    let used = p["transient_used"].as_u64().unwrap();
    assert!(used >= 200, "{used}");
    assert!(
        ["periodic", "lyapunov", "cap"].contains(&p["transient_end"].as_str().unwrap()),
        "{p}"
    );
    let fixed = args(&used.to_string());
    let q = &fixed["points"][0];
    assert_eq!(q["transient_end"], "fixed");
    assert_eq!(p["poincare"], q["poincare"]);
    assert_eq!(p["regime"], q["regime"]);
}

#[test]
fn an_unknown_parameter_names_the_known_ones_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sweep.csv");
    let e = stderr_of_failure(
        &[
            "sweep",
            "--scenario",
            SCENARIO,
            "--param",
            "mass",
            "--start",
            "1",
            "--stop",
            "2",
            "--steps",
            "3",
            "--out",
            csv.to_str().unwrap(),
        ],
        1,
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.starts_with("saltus: the jumper-structure model has no parameter \"mass\""));
    for known in [
        "jump_hz",
        "rate_hz",
        "structure_hz",
        "structure_damping",
        "beta",
        "mu",
    ] {
        assert!(e.contains(known), "{known}: {e}");
    }
    assert!(!csv.exists());
    // The map's axes and the continuation's parameter too.
    let e = stderr_of_failure(
        &[
            "map",
            "--scenario",
            SCENARIO,
            "--x-axis",
            "mass:1:2:2",
            "--y-axis",
            "beta:1:2:2",
        ],
        1,
    );
    assert!(e.contains("\"mass\"") && e.contains("jump_hz"), "{e}");
}

#[test]
fn orbit_gives_the_state_with_si_values_and_the_multipliers() {
    let v = json_of(&["orbit", "--scenario", SCENARIO]);
    assert_eq!(v["minimal_period"], 1);
    assert!((v["period_s"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    let names: Vec<&str> = v["state_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(names, STATE);
    let x: Vec<f64> = v["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    let x_si = v["x_si"].as_array().unwrap();
    assert_eq!(x.len(), 6);
    assert_eq!(x_si.len(), 6);
    let m = v["multipliers"].as_array().unwrap();
    assert_eq!(m.len(), 6);
    let abs = m[0]["abs"].as_f64().unwrap();
    assert!(
        (abs - m[0]["re"]
            .as_f64()
            .unwrap()
            .hypot(m[0]["im"].as_f64().unwrap()))
        .abs()
            < 1e-15
    );
    assert_eq!(v["stable"], abs < 1.0);
    // Newton's residual after each iteration, the last converged.
    let res = v["residuals"].as_array().unwrap();
    assert_eq!(res.len() as u64, v["iterations"].as_u64().unwrap() + 1);
    assert!(res.last().unwrap().as_f64().unwrap() < 1e-9);
    // What only the paper's orbit had: the sequence (each group's phases, `/` between the
    // groups), each group's exact extremes and contact time, and Liouville's closed form
    // against ln det DP^n.
    let seq = v["sequence"].as_array().unwrap();
    assert_eq!(seq.len(), 1);
    assert_eq!(seq[0].as_str().unwrap().split('/').count(), 2, "{seq:?}");
    let t = v["period_s"].as_f64().unwrap();
    for key in ["contact_time", "f_min", "z_max"] {
        assert_eq!(v[key].as_array().map(Vec::len), Some(2), "{key}");
    }
    for (k, (c, f)) in v["contact_time"]
        .as_array()
        .unwrap()
        .iter()
        .zip(v["f_min"].as_array().unwrap())
        .enumerate()
    {
        let (c, f) = (c.as_f64().unwrap(), f.as_f64().unwrap());
        // In contact some of the period (tau: T = 2 pi / Omega, 0.5 s here), pressing the
        // floor there.
        assert!(c > 0.0 && c <= 2.0 * std::f64::consts::PI / (2.0 / 3.0) * (1.0 + 1e-12));
        assert!(f < 0.0, "group {k}: f_min {f}");
    }
    assert!((t - 0.5).abs() < 1e-12);
    let (ld, want) = (
        v["log_det"].as_f64().unwrap(),
        v["log_det_expected"].as_f64().unwrap(),
    );
    assert!(
        (ld - want).abs() < 1e-9 * want.abs().max(1.0),
        "{ld} {want}"
    );
    // From the orbit's own point Newton has nothing to do.
    let x: Vec<String> = x.iter().map(|c| c.to_string()).collect();
    let again = json_of(&["orbit", "--scenario", SCENARIO, "--guess", &x.join(",")]);
    assert_eq!(again["iterations"], 0);
    let text = stdout_of(&["orbit", "--scenario", SCENARIO]);
    assert!(
        text.contains("period-1 orbit") && text.contains("(abs "),
        "{text}"
    );
    assert!(text.contains("stable:"), "{text}");
    assert!(
        text.contains("sequence:") && text.contains("f_min:"),
        "{text}"
    );
    let e = stderr_of_failure(&["orbit", "--scenario", SCENARIO, "--guess", "1,2"], 2);
    assert_eq!(
        e,
        "saltus: invalid value for '--guess': the scenario's model has 6 state components \
         z1,z1dot,z2,z2dot,w,wdot, not 2\n"
    );
}

#[test]
fn continue_lists_bifurcations_and_writes_branches() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("branches.csv");
    let args = [
        "continuation",
        "--scenario",
        SCENARIO,
        "--param",
        "jump_hz",
        "--start",
        "2.0",
        "--stop",
        "2.1",
        "--max-step",
        "0.1",
    ];
    let v = json_of(&args);
    assert_eq!(v["param"], "omega");
    // jump_hz is the alias of rate_hz, which names the quantity everywhere.
    assert_eq!(v["si_param"], "rate_hz");
    let b = v["bifurcations"].as_array().unwrap();
    // The period-1 orbit grazes near 2.06 Hz.
    let g = b
        .iter()
        .find(|b| b["kind"] == "grazing")
        .expect("a grazing");
    let hz = g["si_value"].as_f64().unwrap();
    assert!((2.0..2.1).contains(&hz), "{hz}");
    assert!((g["value"].as_f64().unwrap() * 3.0 - hz).abs() < 1e-12);
    let branches = v["branches"].as_array().unwrap();
    assert!(!branches[0]["points"].as_array().unwrap().is_empty());
    let mut with_out = args.to_vec();
    with_out.extend(["--out", csv.to_str().unwrap()]);
    let text = stdout_of(&with_out);
    assert!(text.contains("grazing"), "{text}");
    let body = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = body.lines().next().unwrap().split(',').collect();
    // The paper's model's columns, in its order (one report for both kinds), with the SI
    // value beside the parameter.
    assert_eq!(&header[..4], &["branch", "period", "omega", "rate_hz"]);
    assert_eq!(&header[4..10], &STATE);
    assert_eq!(
        &header[10..14],
        &[
            "stable",
            "multiplier1_re",
            "multiplier1_im",
            "multiplier1_abs"
        ]
    );
    assert_eq!(*header.last().unwrap(), "sequence");
    assert!(body.lines().count() > 2);
    // The sequence of a period-1 orbit: each of the two groups' phases as C or F, the groups
    // separated by '/', as many phases for each (docs/conventions.md `sequence`).
    for line in body.lines().skip(1) {
        let seq = line.rsplit(',').next().unwrap();
        let groups: Vec<&str> = seq.split('/').collect();
        assert_eq!(groups.len(), 2, "{seq}");
        assert_eq!(groups[0].len(), groups[1].len(), "{seq}");
        assert!(seq.chars().all(|c| "CF/".contains(c)), "{seq}");
    }
    // A period's phases are those of the JSON's points, one entry per forcing period.
    let seq0 = &branches[0]["points"][0]["sequence"];
    assert_eq!(seq0.as_array().unwrap().len(), 1, "{seq0}");
}

#[test]
fn lyapunov_gives_the_spectrum_and_the_sum_rule() {
    let v = json_of(&[
        "lyapunov",
        "--scenario",
        SCENARIO,
        "--transient",
        "50",
        "--periods",
        "50",
    ]);
    let l = v["exponents_per_period"].as_array().unwrap();
    assert_eq!(l.len(), 6);
    let l: Vec<f64> = l.iter().map(|x| x.as_f64().unwrap()).collect();
    assert!(l.iter().all(|x| x.is_finite() && *x < 0.0), "{l:?}");
    // Liouville per unit tau: the sum of the exponents against the mean trace from the
    // contact ratios.
    let sum_tau: f64 = v["exponents_per_tau"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .sum();
    let expected = v["sum_rule_expected"].as_f64().unwrap();
    assert!(expected < 0.0);
    assert!((sum_tau - expected - v["sum_rule_error"].as_f64().unwrap()).abs() < 1e-15);
    assert!(v["sum_rule_error"].as_f64().unwrap().abs() < 1e-12);
    assert_eq!(v["lambda1_stderr_min_periods"], 2);
    // Per second: per period over T = 0.5 s.
    assert!((v["exponents_per_s"][0].as_f64().unwrap() - 2.0 * l[0]).abs() < 1e-12);
    // The regime by the one classifier: every exponent negative, so not chaotic.
    assert_ne!(v["regime"], "chaotic");
    assert_eq!(v["x_end"].as_array().unwrap().len(), 6);
    assert_eq!(v["contact_ratio"].as_array().unwrap().len(), 2);
    let text = stdout_of(&[
        "lyapunov",
        "--scenario",
        SCENARIO,
        "--transient",
        "50",
        "--periods",
        "50",
    ]);
    assert!(
        text.contains("lambda6 = ") && text.contains("sum rule"),
        "{text}"
    );
}

/// Several structural modes: the spectrum on the crowd engine, all `2K + 2M` exponents, the
/// sum rule against Liouville's mean trace computed here by hand from the scenario's SI inputs
/// and the reported contact ratios, and the same report in text.
#[test]
fn lyapunov_of_two_modes_runs_on_the_crowd_engine() {
    let tier = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios/two_mode_tier.toml"
    );
    let args = [
        "lyapunov",
        "--scenario",
        tier,
        "--transient",
        "100",
        "--periods",
        "200",
    ];
    let v = json_of(&args);
    assert_eq!(v["model"], "crowd-modes-series");
    let names: Vec<&str> = v["state_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["z1", "z1dot", "z2", "z2dot", "w1", "w1dot", "w2", "w2dot"]
    );
    let per_tau: Vec<f64> = v["exponents_per_tau"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(per_tau.len(), 8);
    assert!(
        per_tau.iter().all(|x| x.is_finite() && *x < 0.0),
        "{per_tau:?}"
    );
    // Liouville by hand: tau in units of the reference person's (group 1's) 3 Hz, so
    // r = (1, 5/3), beta = (3.2, 5.1) / 3; mu_kj = n_k m_k / M_j; phi from the CSV's zones
    // (front [1, -0.4], back [0.6, 0.9]); gamma_k and zeta_j the damping ratios.
    // tr A = -sum_j 2 zeta_j beta_j - sum_k 2 gamma_k r_k (1 + sum_j mu_kj phi_kj^2) c_k.
    let c: Vec<f64> = v["contact_ratio"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let flight = -2.0 * (0.015 * 3.2 / 3.0 + 0.02 * 5.1 / 3.0);
    let front = -2.0 * 0.1 * 1.0 * (1.0 + 0.15 * 1.0 + 0.1 * 0.16);
    let back = -2.0 * 0.4 * (5.0 / 3.0) * (1.0 + 0.1 * 0.36 + (8000.0 / 120000.0) * 0.81);
    let by_hand = flight + front * c[0] + back * c[1];
    let e = v["sum_rule_expected"].as_f64().unwrap();
    assert!((e - by_hand).abs() < 1e-12, "{e} vs {by_hand}");
    assert!(
        (per_tau.iter().sum::<f64>() - by_hand).abs() < 1e-10,
        "{per_tau:?}"
    );
    assert!(
        (per_tau.iter().sum::<f64>() - e - v["sum_rule_error"].as_f64().unwrap()).abs() < 1e-15
    );
    assert!(v["sum_rule_error"].as_f64().unwrap().abs() < 1e-10, "{v}");
    assert!(c.iter().all(|c| *c > 0.0 && *c < 1.0), "{c:?}");
    // Per second: per period over T = 0.5 s.
    let l0 = v["exponents_per_period"][0].as_f64().unwrap();
    assert!((v["exponents_per_s"][0].as_f64().unwrap() - 2.0 * l0).abs() < 1e-12);
    assert_eq!(v["x_end"].as_array().unwrap().len(), 8);
    assert_ne!(v["regime"], "chaotic");
    let text = stdout_of(&args);
    assert!(
        text.contains("lambda8 = ") && text.contains("sum rule") && text.contains("regime: "),
        "{text}"
    );
}

/// Several modes with rates that share no common period: no stroboscopic map, one line.
#[test]
fn lyapunov_of_two_modes_without_a_common_period_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("beats.toml");
    std::fs::write(
        &file,
        "rate_hz = 2.0
[[structure.modes]]
natural_hz = 3.2
damping_ratio = 0.015
modal_mass_kg = 80000.0
[[structure.modes]]
natural_hz = 5.1
damping_ratio = 0.02
modal_mass_kg = 120000.0
[[groups]]
people = 150
natural_hz = 3.0
damping_ratio = 0.1
mode_shape = [1.0, -0.4]
[[groups.actuator]]
n = 1
amplitude_bw = 2.0
[[groups]]
people = 100
natural_hz = 3.0
damping_ratio = 0.1
rate_hz = 2.13
mode_shape = [0.6, 0.9]
[[groups.actuator]]
n = 1
amplitude_bw = 2.0
",
    )
    .unwrap();
    let e = stderr_of_failure(&["lyapunov", "--scenario", file.to_str().unwrap()], 1);
    assert!(
        e.contains("Lyapunov exponents needs a common period") && e.trim().lines().count() == 1,
        "{e}"
    );
}

/// `lyapunov --initial`, for both model kinds: from the state a run of `T` periods ends at, the
/// spectrum over `P` periods is that of a run with a transient of `T` (the forcing is periodic,
/// so the two differ only by the rounding of `tau`), and not that of a run from the default
/// start without a transient.
#[test]
fn lyapunov_starts_from_initial() {
    let floats = |v: &serde_json::Value, key: &str| -> Vec<f64> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let worst = |a: &[f64], b: &[f64]| -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    for model in [&["--eta", "1.8"][..], &["--scenario", SCENARIO][..]] {
        let run = |extra: &[&str]| {
            let mut args = vec!["lyapunov"];
            args.extend_from_slice(model);
            args.extend_from_slice(extra);
            json_of(&args)
        };
        let start = run(&["--transient", "0", "--periods", "40"]);
        let x: Vec<String> = floats(&start, "x_end")
            .iter()
            .map(|v| format!("{v:?}"))
            .collect();
        let x = x.join(",");
        let from = run(&["--initial", &x, "--transient", "0", "--periods", "60"]);
        let after = run(&["--transient", "40", "--periods", "60"]);
        let cold = run(&["--transient", "0", "--periods", "60"]);
        let (a, b) = (
            floats(&from, "exponents_per_period"),
            floats(&after, "exponents_per_period"),
        );
        assert!(worst(&a, &b) < 1e-9, "{model:?}: {a:?} against {b:?}");
        assert!(worst(&floats(&from, "x_end"), &floats(&after, "x_end")) < 1e-9);
        let c = floats(&cold, "exponents_per_period");
        assert!(
            worst(&a, &c) > 1e-6,
            "{model:?}: --initial made no difference"
        );
    }
    // Every component, and a valid state for the paper's model.
    let e = stderr_of_failure(&["lyapunov", "--eta", "1", "--initial", "1,2,3"], 2);
    assert_eq!(
        e,
        "saltus: invalid value for '--initial': the paper's model has two state components z,zdot, not 3\n"
    );
    let e = stderr_of_failure(&["lyapunov", "--scenario", SCENARIO, "--initial", "1,2"], 2);
    assert!(
        e.contains("6 state components z1,z1dot,z2,z2dot,w,wdot, not 2") && e.lines().count() == 1,
        "{e}"
    );
}

#[test]
fn map_shards_merge_into_the_whole_map_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let base = [
        "map",
        "--scenario",
        SCENARIO,
        "--x-axis",
        "jump_hz:1.9:2.1:3",
        "--y-axis",
        "structure_hz:3.5:4.5:3",
        "--transient",
        "10",
        "--periods",
        "4",
    ];
    let whole = p("whole.csv");
    let mut args = base.to_vec();
    args.extend(["--out", &whole]);
    let text = stdout_of(&args);
    assert!(text.contains("(rate_hz 1.9 to 2.1)"), "{text}");
    let whole_text = std::fs::read_to_string(&whole).unwrap();
    // A plain CSV (issue #24), the header line in the sidecar; the axes named by their model
    // parameters.
    assert!(whole_text.starts_with("ix,iy,omega,beta,regime,"));
    assert_eq!(whole_text.lines().count(), 1 + 9);
    let side = std::fs::read_to_string(format!("{whole}.json")).unwrap();
    assert!(side.contains("# saltus map format=2 model=jumper-structure dim=6 surfaces=2"));
    // Without --out the map is on stdout.
    assert_eq!(stdout_of(&base), whole_text);
    let shards: Vec<String> = (1..=2).map(|k| p(&format!("part{k}.csv"))).collect();
    for (k, s) in shards.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        let mut args = base.to_vec();
        args.extend(["--shard", &shard, "--out", s]);
        saltus().args(&args).assert().success();
    }
    let merged = p("merged.csv");
    saltus()
        .args(["merge", &shards[1], &shards[0], "--out", &merged])
        .assert()
        .success();
    assert_eq!(std::fs::read(&merged).unwrap(), whole_text.as_bytes());
    // A shard alone is incomplete.
    let e = stderr_of_failure(&["merge", &shards[0], "--out", &merged], 1);
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn basins_on_a_slice_of_the_state() {
    let v = json_of(&[
        "basins",
        "--scenario",
        SCENARIO,
        "--slice",
        "z1,w",
        "--i-range",
        "-3:-2:3",
        "--j-range",
        "-0.5:0:2",
        "--transient",
        "30",
        "--periods",
        "10",
    ]);
    assert_eq!(v["slice"], serde_json::json!(["z1", "w"]));
    assert_eq!(v["ids"].as_array().unwrap().len(), 6);
    let a = v["attractors"].as_array().unwrap();
    assert!(!a.is_empty());
    let total: u64 = a.iter().map(|a| a["count"].as_u64().unwrap()).sum();
    assert_eq!(total, 6);
    assert_eq!(a[0]["bounds"].as_array().unwrap().len(), 6);
    // By index as well as by name; a bad component is named.
    let text = stdout_of(&[
        "basins",
        "--scenario",
        SCENARIO,
        "--slice",
        "0,4",
        "--i-range",
        "-3:-2:2",
        "--j-range",
        "-0.5:0:2",
        "--transient",
        "30",
        "--periods",
        "10",
    ]);
    assert!(
        text.contains("4 initial conditions (2 x 2, z1 and w)"),
        "{text}"
    );
    let e = stderr_of_failure(
        &[
            "basins",
            "--scenario",
            SCENARIO,
            "--slice",
            "z1,u",
            "--i-range",
            "-3:-2:2",
            "--j-range",
            "-0.5:0:2",
        ],
        1,
    );
    assert!(
        e.contains("'u'") && e.contains("z1, z1dot, z2, z2dot, w, wdot"),
        "{e}"
    );
}

/// The 2-D model's flags and the scenario do not mix, the scenario's flags need it, and the
/// scenario path says what it does not do.
#[test]
fn flags_that_do_not_go_with_the_scenario_are_refused() {
    let refused: &[(&[&str], &str, i32)] = &[
        (
            &["orbit", "--scenario", SCENARIO, "--eta", "1"],
            "saltus: the argument '--scenario <FILE>' cannot be used with '--eta <ETA>'\n",
            2,
        ),
        (
            &[
                "sweep",
                "--scenario",
                SCENARIO,
                "--param",
                "beta",
                "--start",
                "1",
                "--stop",
                "2",
                "--steps",
                "2",
                "--gamma",
                "0.2",
            ],
            "saltus: the argument '--scenario <FILE>' cannot be used with '--gamma <GAMMA>'\n",
            2,
        ),
        (
            // --guess is every state component, for both models: the paper's has two.
            &["orbit", "--eta", "1", "--guess", "1,2,3"],
            "saltus: invalid value for '--guess': the paper's model has two state components z,zdot, not 3\n",
            2,
        ),
        (
            &["basins", "--scenario", SCENARIO, "--slice", "z1,w"],
            "saltus: missing required arguments: --i-range <I_RANGE>, --j-range <J_RANGE>\n",
            2,
        ),
        (&["lyapunov", "--scenario", "/nonexistent/s.toml"], "", 1),
    ];
    for (args, message, code) in refused {
        let e = stderr_of_failure(args, *code);
        if message.is_empty() {
            assert!(
                e.starts_with("saltus: /nonexistent/s.toml: cannot read"),
                "{e}"
            );
            assert_eq!(e.lines().count(), 1);
        } else {
            assert_eq!(&e, message, "{args:?}");
        }
    }
}

/// The sweep of the README, with the default run (200 periods discarded, 100 kept per value).
#[test]
fn sweep_in_jump_hz_with_the_default_run() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sweep.csv");
    saltus()
        .args([
            "sweep",
            "--scenario",
            SCENARIO,
            "--param",
            "jump_hz",
            "--start",
            "1.8",
            "--stop",
            "2.2",
            "--steps",
            "3",
            "--out",
            csv.to_str().unwrap(),
        ])
        .assert()
        .success();
    let body = std::fs::read_to_string(&csv).unwrap();
    assert!(body.starts_with("direction,omega,rate_hz,"), "{body}");
    assert_eq!(body.lines().count(), 1 + 3 * 100);
}

/// Every analysis command takes the one-group flags instead of a scenario file, and refuses to
/// mix them with the paper's model's flags or with `--scenario`, in one line.
#[test]
fn analyses_take_the_one_group_flags() {
    let one = ["--actuator-bw", "1.5", "--people", "100", "--rate-hz", "2"];
    let runs: Vec<Vec<&str>> = vec![
        vec!["orbit"],
        vec!["lyapunov", "--transient", "20", "--periods", "20"],
        vec![
            "sweep",
            "--param",
            "jump_hz",
            "--start",
            "1.9",
            "--stop",
            "2.1",
            "--steps",
            "2",
            "--transient",
            "10",
            "--periods",
            "5",
        ],
        vec![
            "continuation",
            "--param",
            "jump_hz",
            "--start",
            "2.0",
            "--stop",
            "2.02",
        ],
        vec![
            "map",
            "--x-axis",
            "jump_hz:1.8:2.2:2",
            "--y-axis",
            "mu:0.1:0.2:2",
            "--transient",
            "5",
            "--periods",
            "5",
        ],
        vec![
            "basins",
            "--slice",
            "z,zdot",
            "--i-range",
            "-2:0:2",
            "--j-range",
            "-1:1:2",
            "--transient",
            "5",
            "--periods",
            "5",
        ],
    ];
    for mut args in runs {
        args.extend(one);
        let out = Command::cargo_bin("saltus")
            .unwrap()
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.stdout.is_empty(), "{args:?}");
    }
    for args in [
        vec!["orbit", "--eta", "1", "--rate-hz", "2"],
        vec!["orbit", "--scenario", "x.toml", "--rate-hz", "2"],
    ] {
        let out = Command::cargo_bin("saltus")
            .unwrap()
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

const TWO_MODES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/scenarios/two_mode_crosscheck.toml"
);

/// Several modes: `orbit` runs on the crowd engine. The orbit Newton finds is the attractor
/// `basins` reaches by simulation from every start of its grid (two algorithms: 1e-9), its
/// `det DP` Liouville's closed form (the integral of the trace over its contact times), and
/// every multiplier inside the unit circle, as `stable` says.
#[test]
fn orbit_and_basins_of_two_modes_agree() {
    let o = json_of(&["orbit", "--scenario", TWO_MODES]);
    assert_eq!(o["model"], "crowd-modes-series");
    assert_eq!(o["minimal_period"], 1);
    assert_eq!(o["stable"], true);
    let x: Vec<f64> = serde_json::from_value(o["x"].clone()).unwrap();
    assert_eq!(x.len(), 10);
    let ld = o["log_det"].as_f64().unwrap();
    let want = o["log_det_expected"].as_f64().unwrap();
    assert!((ld - want).abs() < 1e-10, "{ld} vs {want}");
    let sum_log: f64 = o["multipliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["abs"].as_f64().unwrap().ln())
        .sum();
    assert!((sum_log - want).abs() < 1e-6, "{sum_log} vs {want}");
    assert!(
        o["multipliers"]
            .as_array()
            .unwrap()
            .iter()
            .all(|m| m["abs"].as_f64().unwrap() < 1.0)
    );
    let b = json_of(&[
        "basins",
        "--scenario",
        TWO_MODES,
        "--slice",
        "w1,w2",
        "--i-range=-0.1:0.1:2",
        "--j-range=-0.1:0.1:2",
    ]);
    let a = b["attractors"].as_array().unwrap();
    assert_eq!(a.len(), 1, "{a:?}");
    assert_eq!(a[0]["regime"], "P1");
    let mean: Vec<f64> = serde_json::from_value(a[0]["mean"].clone()).unwrap();
    for (p, q) in mean.iter().zip(&x) {
        assert!((p - q).abs() < 1e-9 * (1.0 + q.abs()), "{mean:?} vs {x:?}");
    }
}

/// Several modes: a sweep of a mode's frequency by its SI name (`modes[1].natural_hz`, Hz,
/// read as `modes[1].beta = f / f_1`), a map in the rate and a mode's damping, and a
/// continuation in the rate. The continuation's branch through 2.1 Hz is the orbit found there
/// alone (1e-9), and the sweep's and map's regimes there are its period.
#[test]
fn sweep_map_and_continuation_of_two_modes() {
    let s = json_of(&[
        "sweep",
        "--scenario",
        TWO_MODES,
        "--param",
        "modes[1].natural_hz",
        "--start",
        "6.6",
        "--stop",
        "7.2",
        "--steps",
        "3",
        "--transient",
        "100",
        "--periods",
        "8",
    ]);
    assert_eq!(s["si_param"], "modes[1].natural_hz");
    assert_eq!(s["param"], "modes[1].beta");
    let rows = s["points"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    // 6.9 Hz is the file's own (beta = 6.9 / 3): its row is the orbit's regime.
    assert_eq!(rows[1]["si_value"].as_f64().unwrap(), 6.9);
    assert!((rows[1]["value"].as_f64().unwrap() - 2.3).abs() < 1e-15);
    assert_eq!(rows[1]["regime"], "P1", "{:?}", rows[1]);
    let m = stdout_of(&[
        "map",
        "--scenario",
        TWO_MODES,
        "--x-axis",
        "rate_hz:2.0:2.1:2",
        "--y-axis",
        "modes[2].damping_ratio:0.03:0.04:2",
        "--transient",
        "100",
        "--periods",
        "8",
    ]);
    let mut lines = m.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[2..5], &["omega", "modes[2].zeta", "regime"]);
    let cell: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!((cell[0], cell[1], cell[4]), ("1", "0", "P1"), "{cell:?}");
    let c = json_of(&[
        "continuation",
        "--scenario",
        TWO_MODES,
        "--param",
        "rate_hz",
        "--start",
        "2.1",
        "--stop",
        "2.2",
    ]);
    let first = &c["branches"][0]["points"][0];
    assert_eq!(first["si_value"].as_f64().unwrap(), 2.1);
    let o = json_of(&["orbit", "--scenario", TWO_MODES]);
    let (a, b): (Vec<f64>, Vec<f64>) = (
        serde_json::from_value(first["x"].clone()).unwrap(),
        serde_json::from_value(o["x"].clone()).unwrap(),
    );
    for (p, q) in a.iter().zip(&b) {
        assert!((p - q).abs() < 1e-9 * (1.0 + q.abs()), "{a:?} vs {b:?}");
    }
}

/// Several modes, refused in one line where the analysis cannot run: rates without a common
/// period (no stroboscopic map), a parameter the crowd model does not take (the message lists
/// the SI names of the modes).
#[test]
fn two_mode_analyses_refuse_in_one_line() {
    let crowd = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios/crowd_tier.toml"
    );
    let e = stderr_of_failure(&["orbit", "--scenario", crowd], 1);
    assert!(e.contains("common period"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    let e = stderr_of_failure(
        &[
            "sweep",
            "--scenario",
            TWO_MODES,
            "--param",
            "mu",
            "--start",
            "0.1",
            "--stop",
            "0.2",
            "--steps",
            "2",
        ],
        1,
    );
    assert!(e.contains("modes[j].natural_hz"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
}

/// A one-mode scenario the one-mode engine cannot solve (the undamped mode shaken at its own
/// frequency: the flight contact set has no particular solution of its form): `orbit`,
/// `lyapunov` and `sweep` say so in one warning line and run on the crowd engine, which solves it; the orbit
/// is a fixed point there (residual below 1e-11) and `det DP` Liouville's closed form.
#[test]
fn an_unsolvable_one_mode_scenario_is_analysed_on_the_crowd_engine() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("undamped.toml");
    std::fs::write(
        &path,
        "rate_hz = 4.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.0\nmodal_mass_kg = 40000.0\n\
         [[structure.shaker]]\nn = 1\namplitude_n = 2000.0\n[[groups]]\npeople = 50\nnatural_hz = 3.0\n\
         damping_ratio = 0.1\n[[groups.actuator]]\nn = 1\namplitude_bw = 0.5\n",
    )
    .unwrap();
    let p = path.to_str().unwrap();
    // The JSON of a command that fell back, after its one warning line with the reason.
    let fell_back = |args: &[&str]| -> serde_json::Value {
        let out = saltus().args(args).assert().success();
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        let fell: Vec<&str> = stderr
            .lines()
            .filter(|l| l.contains("it is analysed on the crowd engine"))
            .collect();
        assert_eq!(fell.len(), 1, "{args:?}: {stderr}");
        assert!(fell[0].starts_with("saltus: warning:"), "{stderr}");
        assert!(fell[0].contains("undamped natural frequency"), "{stderr}");
        let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
        assert_eq!(v["model"], "crowd-modes-series", "{args:?}");
        v
    };
    let o = fell_back(&["orbit", "--scenario", p, "--json"]);
    assert!(
        o["residuals"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .as_f64()
            .unwrap()
            < 1e-11
    );
    let (ld, want) = (
        o["log_det"].as_f64().unwrap(),
        o["log_det_expected"].as_f64().unwrap(),
    );
    assert!((ld - want).abs() < 1e-10, "{ld} vs {want}");
    // `lyapunov` falls back the same way, and says so.
    fell_back(&["lyapunov", "--scenario", p, "--periods", "20", "--json"]);
    // So does `assess` of the same people jumping (1.5 body weights: they leave the floor, and
    // the bare undamped mode shaken at its frequency is a contact set of its run): the
    // assessment of the crowd engine, its points and modes, after one warning line.
    // The same crowd with its actuator at `bw` body weights, as a file.
    let jumping_at = |bw: &str, file: &str| {
        let f = dir.path().join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(
            &f,
            text.replace("amplitude_bw = 0.5", &format!("amplitude_bw = {bw}")),
        )
        .unwrap();
        f
    };
    let jumping = jumping_at("1.5", "jumping.toml");
    // `assess` of it (2 s, `extra` flags): its JSON after one warning line with the reason.
    let assessed = |extra: &[&str]| -> serde_json::Value {
        let out = saltus()
            .args([
                "assess",
                jumping.to_str().unwrap(),
                "--duration-s",
                "2",
                "--lead-s",
                "1",
            ])
            .args(extra)
            .arg("--json")
            .assert()
            .success();
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        let fell: Vec<&str> = stderr
            .lines()
            .filter(|l| l.contains("it was assessed on the crowd engine"))
            .collect();
        assert_eq!(fell.len(), 1, "{extra:?}: {stderr}");
        assert!(
            fell[0].starts_with("saltus: warning:")
                && fell[0].contains("undamped natural frequency"),
            "{stderr}"
        );
        serde_json::from_slice(&out.get_output().stdout).unwrap()
    };
    let a = assessed(&[]);
    assert_eq!(
        a["points"].as_array().unwrap().len(),
        1,
        "one point, the structure"
    );
    assert_eq!(a["modes"]["empty"].as_array().unwrap().len(), 1);
    // Its sweep over the rate: the whole sweep on the crowd engine, after one warning line,
    // and at the file's rate the assessment above.
    let s = assessed(&["--sweep", "rate_hz:3.9:4.0:2"]);
    let rows = s["points"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["points"][0], a["points"][0]["vibration"]);
    let s = json_of(&[
        "sweep",
        "--scenario",
        p,
        "--param",
        "rate_hz",
        "--start",
        "3.9",
        "--stop",
        "4.0",
        "--steps",
        "2",
        "--transient",
        "50",
        "--periods",
        "4",
    ]);
    assert_eq!(s["points"].as_array().unwrap().len(), 2);
    // The one-mode engine's parameter names and state names hold on the crowd engine: a sweep
    // of the structure's damping from 0 (the unsolvable value), basins in z and w, of the
    // same people jumping (2.5 body weights: they leave the floor, so the flight contact set,
    // the unsolvable one, is met).
    let jumping = jumping_at("2.5", "jumping-high.toml");
    let p = jumping.to_str().unwrap();
    let out = saltus()
        .args([
            "sweep",
            "--scenario",
            p,
            "--param",
            "structure_damping",
            "--start",
            "0",
            "--stop",
            "0.01",
            "--steps",
            "2",
            "--transient",
            "20",
            "--periods",
            "4",
            "--json",
        ])
        .assert()
        .success();
    let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert_eq!(
        stderr.matches("analysed on the crowd engine").count(),
        1,
        "{stderr}"
    );
    let s: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(s["param"], "zeta");
    assert_eq!(s["points"][0]["value"].as_f64().unwrap(), 0.0);
    let b = saltus()
        .args([
            "basins",
            "--scenario",
            p,
            "--slice",
            "z,w",
            "--i-range=-1.6:-1.4:2",
            "--j-range=0.3:0.5:2",
            "--transient",
            "20",
            "--periods",
            "8",
            "--json",
        ])
        .assert()
        .success();
    let stderr = String::from_utf8(b.get_output().stderr.clone()).unwrap();
    assert_eq!(
        stderr.matches("analysed on the crowd engine").count(),
        1,
        "{stderr}"
    );
    let b: serde_json::Value = serde_json::from_slice(&b.get_output().stdout).unwrap();
    assert_eq!(b["model"], "crowd-modes-series");
    assert!(!b["attractors"].as_array().unwrap().is_empty());
}

/// The shards of a map whose one-mode engine cannot solve a contact set in some rows only:
/// those shards fall back to the crowd engine, the others not, and `merge` refuses them, saying
/// why and what to do (`engine = "crowd"` in `[run]`). With it every shard runs on the crowd
/// engine and the merged shards are the bytes of the whole map (which, falling back as a whole,
/// is the same map as without the key).
#[test]
fn shards_of_a_map_run_on_one_engine_with_run_engine_crowd() {
    let dir = tempfile::tempdir().unwrap();
    let undamped = "rate_hz = 4.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.0\n\
         modal_mass_kg = 40000.0\n[[structure.shaker]]\nn = 1\namplitude_n = 2000.0\n\
         [[groups]]\npeople = 50\nnatural_hz = 3.0\ndamping_ratio = 0.1\n\
         [[groups.actuator]]\nn = 1\namplitude_bw = 0.5\n";
    let map = |file: &str, shard: Option<&str>, out: &str| {
        let mut c = saltus();
        c.current_dir(dir.path()).args([
            "map",
            "--scenario",
            file,
            "--x-axis",
            "structure_damping:0:0.02:3",
            "--y-axis",
            "mu:0.05:0.1:4",
            "--out",
            out,
        ]);
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        c.assert().success();
    };
    let read = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
    std::fs::write(dir.path().join("auto.toml"), undamped).unwrap();
    map("auto.toml", Some("1/2"), "a1.csv");
    map("auto.toml", Some("2/2"), "a2.csv");
    map("auto.toml", None, "auto.csv");
    let refused = saltus()
        .current_dir(dir.path())
        .args(["merge", "a1.csv", "a2.csv", "--out", "a.csv"])
        .assert()
        .failure();
    let e = String::from_utf8(refused.get_output().stderr.clone()).unwrap();
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("the shards ran on different engines") && e.contains("engine = \"crowd\""),
        "{e}"
    );
    assert!(!dir.path().join("a.csv").exists());
    std::fs::write(
        dir.path().join("crowd.toml"),
        format!("{undamped}[run]\nengine = \"crowd\"\n"),
    )
    .unwrap();
    map("crowd.toml", Some("1/2"), "c1.csv");
    map("crowd.toml", Some("2/2"), "c2.csv");
    map("crowd.toml", None, "crowd.csv");
    saltus()
        .current_dir(dir.path())
        .args(["merge", "c1.csv", "c2.csv", "--out", "merged.csv"])
        .assert()
        .success();
    assert_eq!(read("merged.csv"), read("crowd.csv"));
    assert_eq!(read("crowd.csv"), read("auto.csv"));
    // Any other value: one line naming the key and its line.
    std::fs::write(
        dir.path().join("bad.toml"),
        format!("{undamped}[run]\nengine = \"fast\"\n"),
    )
    .unwrap();
    let bad = saltus()
        .current_dir(dir.path())
        .args(["simulate", "--scenario", "bad.toml"])
        .assert()
        .failure();
    let e = String::from_utf8(bad.get_output().stderr.clone()).unwrap();
    let e: Vec<&str> = e.lines().filter(|l| !l.contains("warning")).collect();
    assert_eq!(
        e,
        ["saltus: bad.toml: run.engine = \"fast\": must be \"auto\" or \"crowd\" (line 17)"]
    );
}
