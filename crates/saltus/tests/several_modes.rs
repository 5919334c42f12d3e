//! Several structural modes in a scenario (docs/model.md, "Several structural modes";
//! docs/scenario.md): the keys against hand-computed non-dimensional values, the CSV modes file
//! against the same modes written inline, and one-line errors naming the key and the line.

use saltus::Error;
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios")
}

/// Two modes inline, two groups, a shaker on mode 2 and an extra point; the lines are referred
/// to by number in the error tests.
const TWO: &str = "\
rate_hz = 2.0
[[structure.modes]]
natural_hz = 3.2
damping_ratio = 0.015
modal_mass_kg = 80000.0
[[structure.modes]]
natural_hz = 5.1
damping_ratio = 0.02
modal_mass_kg = 120000.0
[[structure.shaker]]
n = 1
amplitude_n = 1000.0
mode = 2
[[groups]]
people = 150
natural_hz = 3.0
damping_ratio = 0.1
mode_shape = [1.0, -0.4]
[[groups]]
people = 100
natural_hz = 5.0
damping_ratio = 0.4
mode_shape = [0.6, 0.9]
[[points]]
name = \"tip\"
mode_shape = [1.2, -0.5]
";

fn replace_line(text: &str, line: usize, with: &str) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    lines[line - 1] = with;
    lines.join("\n") + "\n"
}

fn message(text: &str) -> String {
    match Scenario::parse(text, "test.toml") {
        Err(Error::Scenario { file, message }) => {
            assert_eq!(file, "test.toml");
            assert!(!message.contains('\n'), "not one line: {message}");
            message
        }
        other => panic!("expected a scenario error, got {other:?}"),
    }
}

#[test]
fn two_modes_inline_give_the_hand_computed_model() {
    let s = Scenario::parse(TWO, "two.toml").unwrap();
    assert_eq!(s.mode_count(), 2);
    let ms = s.modes.as_ref().unwrap();
    // beta_j = f_j / f_1, mu_kj = n_k m_k / M_j (80 kg default), phi as given.
    assert_eq!(ms.modes[0].beta, 3.2 / 3.0);
    assert_eq!(ms.modes[1].beta, 5.1 / 3.0);
    assert_eq!(
        ms.mu[0],
        vec![150.0 * 80.0 / 80000.0, 150.0 * 80.0 / 120000.0]
    );
    assert_eq!(
        ms.mu[1],
        vec![100.0 * 80.0 / 80000.0, 100.0 * 80.0 / 120000.0]
    );
    assert_eq!(ms.phi, vec![vec![1.0, -0.4], vec![0.6, 0.9]]);
    // The shaker drives mode 2 only: P_2 = F / (M_2 g).
    assert!(ms.shaker[0].is_empty());
    assert_eq!(ms.shaker[1].len(), 1);
    assert_eq!(ms.shaker[1][0].amplitude, 1000.0 / (120000.0 * 9.80665));
    // Points: the two zones where people stand, then the extra one.
    let names: Vec<&str> = ms.points.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, vec!["groups[1]", "groups[2]", "tip"]);
    assert_eq!(ms.points[2].mode_shape, vec![1.2, -0.5]);
    // The static state: z_k = -1/r_k^2, w_j = -sum_k mu_kj phi_kj / beta_j^2.
    let (b1, b2) = (3.2f64 / 3.0, 5.1f64 / 3.0);
    let w1 = -(0.15 * 1.0 + 0.1 * 0.6) / (b1 * b1);
    let w2 = -(0.1 * -0.4 + (8000.0 / 120000.0) * 0.9) / (b2 * b2);
    let r2 = 5.0f64 / 3.0;
    let want = [-1.0, 0.0, -1.0 / (r2 * r2), 0.0, w1, 0.0, w2, 0.0];
    assert_eq!(s.initial.len(), want.len());
    for (a, b) in s.initial.iter().zip(want) {
        assert!((a - b).abs() <= 1e-15, "{:?} vs {want:?}", s.initial);
    }
    // The series engine's model: the same numbers.
    let sys = s.crowd_system();
    assert_eq!(sys.modes.len(), 2);
    assert_eq!(sys.people[1].phi, vec![0.6, 0.9]);
    assert_eq!(sys.people[0].mu, ms.mu[0]);
    assert_eq!(sys.modes[1].zeta, 0.02);
    sys.validate().unwrap();
    // The one-mode engine refuses, in one line naming why; the analyses' model is the crowd
    // engine's.
    let e = s.model().unwrap_err().to_string();
    assert!(e.contains("one-mode engine only"), "{e}");
    assert!(matches!(
        s.analysis_model().unwrap(),
        saltus::models::ScenarioModel::Crowd(_)
    ));
    let d = s.describe();
    assert!(
        d.contains("mode 2 natural frequency") && d.contains("point tip"),
        "{d}"
    );
}

#[test]
fn the_csv_modes_file_equals_the_same_modes_inline() {
    let csv = Scenario::load(&examples().join("two_mode_tier.toml")).unwrap();
    let inline_text = std::fs::read_to_string(examples().join("two_mode_tier.toml"))
        .unwrap()
        .replace(
            "modes_csv = \"two_mode_tier.csv\"   # relative to this file",
            "",
        )
        .replace(
            "[structure]\n",
            "[[structure.modes]]\nnatural_hz = 3.2\ndamping_ratio = 0.015\nmodal_mass_kg = 80000.0\n\
             [[structure.modes]]\nnatural_hz = 5.1\ndamping_ratio = 0.02\nmodal_mass_kg = 120000.0\n",
        )
        .replace("zone = \"front\"", "name2 = 0")
        .replace("zone = \"back\"", "name2 = 0");
    // Groups give their values inline instead of naming a zone.
    let inline_text = inline_text
        .replacen("name2 = 0", "mode_shape = [1.0, -0.4]", 1)
        .replacen("name2 = 0", "mode_shape = [0.6, 0.9]", 1);
    let inline = Scenario::parse(&inline_text, "inline.toml").unwrap();
    assert_eq!(csv.crowd_system(), inline.crowd_system());
    assert_eq!(csv.initial, inline.initial);
    assert_eq!(csv.params, inline.params);
    let (a, b) = (csv.modes.unwrap(), inline.modes.unwrap());
    assert_eq!(a.modes, b.modes);
    assert_eq!((a.phi, a.mu), (b.phi, b.mu));
    // The zones' points are named by the zones in the CSV form, by the groups inline.
    let names: Vec<String> = a.points.iter().map(|p| p.name.clone()).collect();
    assert_eq!(names, vec!["front", "back", "tip"]);
    let shapes = |v: &[saltus::engineering::modes::Point]| {
        v.iter().map(|p| p.mode_shape.clone()).collect::<Vec<_>>()
    };
    assert_eq!(shapes(&a.points), shapes(&b.points));
    assert!(a.csv.unwrap().ends_with("two_mode_tier.csv"));
}

#[test]
fn one_mode_in_every_form_is_the_one_mode_model() {
    let base = Scenario::load(&examples().join("grandstand.toml")).unwrap();
    let text = std::fs::read_to_string(examples().join("grandstand.toml")).unwrap();
    let listed = text
        .replace("[structure]", "[[structure.modes]]")
        .replace("mode_shape = 1.0", "mode_shape = [1.0]")
        .replace("mode_shape = 0.6", "mode_shape = [0.6]");
    let s = Scenario::parse(&listed, &base.file).unwrap();
    assert!(s.modes.is_none());
    assert_eq!(s.params, base.params);
    assert_eq!(s.initial, base.initial);
    assert_eq!(s.model().unwrap(), base.model().unwrap());
    // Its series form has one mode with the same numbers.
    let sys = base.crowd_system();
    assert_eq!(sys.modes.len(), 1);
    assert_eq!(sys.modes[0].beta, base.params.structure.beta);
    assert_eq!(sys.people[1].phi, vec![0.6]);
    assert_eq!(sys.people[1].mu, vec![base.params.groups[1].mu]);
}

#[test]
fn bad_several_mode_input_is_one_line_naming_key_and_line() {
    let cases: &[(usize, &str, &str)] = &[
        (
            3,
            "natural_hz = -3.2",
            "structure.modes[1].natural_hz = -3.2: must be > 0 (line 3)",
        ),
        (
            9,
            "modal_mass_kg = 0",
            "structure.modes[2].modal_mass_kg = 0: must be > 0 (line 9)",
        ),
        (
            13,
            "mode = 3",
            "structure.shaker[1].mode = 3: must be in 1..=2 (line 13)",
        ),
        (
            13,
            "phase_deg = 0",
            "structure.shaker[1]: name the mode it drives (mode = 1..2) or give mode_shape = [...] (one value per mode) (line 11)",
        ),
        (
            18,
            "mode_shape = [1.0]",
            "groups[1].mode_shape = [1.0]: give one value per mode, in the order of the modes (2 modes) (line 18)",
        ),
        (
            18,
            "mode_shape = 0.5",
            "groups[1].mode_shape = 0.5: give one value per mode, in the order of the modes (2 modes) (line 18)",
        ),
        (
            18,
            "mode_shape = \"x\"",
            "groups[1].mode_shape: invalid type: string \"x\", expected a number or an array of numbers (line 18, column 14)",
        ),
        (
            18,
            "zone = \"front\"",
            "groups[1].zone = \"front\": zones are the columns of structure.modes_csv, which this scenario does not give (line 18)",
        ),
        (
            18,
            "people2 = 1",
            "groups[1].people2: unknown field `people2`",
        ),
        (
            26,
            "mode_shape = [1.2]",
            "points[1].mode_shape = [1.2]: give one value per mode (2), each a finite number within +-1e3 (line 26)",
        ),
        (
            25,
            "name = \"groups[1]\"",
            "points[1].name = \"groups[1]\": names a point already assessed (a zone, a group or another point) (line 25)",
        ),
    ];
    for &(line, with, want) in cases {
        let m = message(&replace_line(TWO, line, with));
        assert!(
            m.starts_with(want),
            "line {line} `{with}`:\n got  {m}\n want {want}"
        );
    }
    // A group without a mode shape, with several modes.
    let m = message(&replace_line(TWO, 18, ""));
    assert_eq!(
        m,
        "groups[1]: needs mode_shape = [...] (one value per mode, 2 modes) (line 15)"
    );
    // [structure] and [[structure.modes]] together.
    let both = TWO.replace(
        "rate_hz = 2.0\n",
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\n",
    );
    let m = message(&both);
    assert!(m.starts_with("structure.natural_hz = 4: give the one mode of [structure] or [[structure.modes]] / structure.modes_csv, not both (line 3)"), "{m}");
    // Points with one mode.
    let one = "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 2e4\n[[groups]]\npeople = 1\nnatural_hz = 3.0\ndamping_ratio = 0.1\n[[points]]\nname = \"a\"\nmode_shape = [1.0]\n";
    assert!(
        message(one).starts_with("points = [1 points]: [[points]] need several structural modes")
    );
    // A missing key of the one mode.
    let m = message(&one.replace("damping_ratio = 0.02\n", ""));
    assert_eq!(m, "structure: missing field `damping_ratio` (line 2)");
    // Initial modal values, one per mode.
    let m = message(&format!("{TWO}[initial]\nmodal_displacement_m = [0.0]\n"));
    assert!(
        m.starts_with(
            "initial.modal_displacement_m = [0.0]: give one finite value per mode (2) (line 28)"
        ),
        "{m}"
    );
    let m = message(&format!("{TWO}[initial]\nstructure_displacement_m = 0.0\n"));
    assert!(
        m.starts_with(
            "initial.structure_displacement_m = 0: with several modes give modal_displacement_m"
        ),
        "{m}"
    );
    let s = Scenario::parse(&format!("{TWO}[initial]\nmodal_displacement_m = [0.001, -0.002]\nmodal_velocity_m_s = [0.0, 0.01]\n"), "t.toml").unwrap();
    let y_s = 9.80665 / (2.0 * std::f64::consts::PI * 3.0f64).powi(2);
    assert!((s.initial[4] - 0.001 / y_s).abs() < 1e-14);
    assert!((s.initial[6] + 0.002 / y_s).abs() < 1e-14);
    assert_eq!(s.initial[5], 0.0);
}

#[test]
fn bad_csv_modes_files_name_the_file_line_and_column() {
    let dir = std::env::temp_dir().join(format!("saltus-modes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = "rate_hz = 2.0\n[structure]\nmodes_csv = \"m.csv\"\n[[groups]]\npeople = 10\nnatural_hz = 3.0\ndamping_ratio = 0.1\nzone = \"a\"\n";
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let run = |csv: &str| -> String {
        std::fs::write(dir.join("m.csv"), csv).unwrap();
        match Scenario::load(&dir.join("s.toml")) {
            Err(Error::Scenario { message, .. }) => message,
            other => panic!("expected an error, got {other:?}"),
        }
    };
    let csv_name = dir.join("m.csv").display().to_string();
    let m = run("natural_hz,damping_ratio,modal_mass_kg,a\n3.2,0.01,8e4,1\n5,0.02,abc,1\n");
    assert_eq!(
        m,
        format!(
            "structure.modes_csv = \"m.csv\": {csv_name} line 3, column 3 (modal_mass_kg): \"abc\" is not a finite number (line 3)"
        )
    );
    let m = run("natural_hz,damping_ratio,modal_mass_kg,a\n3.2,-0.01,8e4,1\n5,0.02,1e5,1\n");
    assert_eq!(
        m,
        format!(
            "structure.modes_csv = \"m.csv\": {csv_name} line 2: damping_ratio = -0.01: must be >= 0 (line 3)"
        )
    );
    let m = run("natural_hz,damping_ratio,modal_mass_kg,b\n3.2,0.01,8e4,1\n5,0.02,1e5,1\n");
    assert!(
        m.starts_with(&format!(
            "groups[1].zone = \"a\": is not a zone of {csv_name} (its zones: b) (line 8)"
        )),
        "{m}"
    );
    // A good file: two modes.
    std::fs::write(
        dir.join("m.csv"),
        "natural_hz,damping_ratio,modal_mass_kg,a\n3.2,0.01,8e4,1\n5,0.02,1e5,-1\n",
    )
    .unwrap();
    let s = Scenario::load(&dir.join("s.toml")).unwrap();
    assert_eq!(s.modes.unwrap().phi, vec![vec![1.0, -1.0]]);
    std::fs::remove_file(dir.join("m.csv")).unwrap();
    let m = match Scenario::load(&dir.join("s.toml")) {
        Err(Error::Scenario { message, .. }) => message,
        other => panic!("{other:?}"),
    };
    assert!(
        m.starts_with(&format!(
            "structure.modes_csv = \"m.csv\": {csv_name}: cannot read"
        )),
        "{m}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// The several-mode run (series engine) against oracles: the one-mode engine, the special cases
// of docs/model.md ("Several structural modes"), an eigen-decomposition written here.
// ---------------------------------------------------------------------------------------------

use saltus::analysis::simulate::{HybridRun, RunConfig, run, run_series};
use std::sync::Arc;

/// The grandstand example with its jumpers pushing hard enough to leave the floor every beat.
fn jumping_grandstand() -> Scenario {
    let text = std::fs::read_to_string(examples().join("grandstand.toml"))
        .unwrap()
        .replace("amplitude_bw = 1.0", "amplitude_bw = 2.0");
    Scenario::parse(&text, "jumping.toml").unwrap()
}

fn series_run(s: &Scenario, config: &RunConfig, points: &[Vec<f64>]) -> HybridRun {
    run_series(
        &Arc::new(s.crowd_system()),
        s.common_period(),
        0.0,
        &s.initial,
        config,
        points,
        &Unwatched,
    )
    .unwrap()
}

fn worst(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// `|a - b|_inf / max(1, |b|_inf)`: the difference of two states relative to the state's size
/// (what both engines' rounding is relative to: a velocity of 5 near a displacement of 0.01).
fn worst_norm(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    d / b.iter().fold(1.0f64, |m, y| m.max(y.abs()))
}

#[test]
fn one_mode_through_the_series_path_is_the_one_mode_engine() {
    let s = jumping_grandstand();
    let config = RunConfig {
        transient: 50,
        periods: 50,
        samples_per_period: 8,
        ..s.run.config()
    };
    let a = series_run(&s, &config, &[vec![1.0]]);
    let b = run(&s.model().unwrap(), 0.0, &s.initial, &config, &Unwatched).unwrap();
    assert_eq!(a.poincare.len(), b.poincare.len());
    let mut w = 0.0f64;
    for (x, y) in a.poincare.iter().zip(&b.poincare) {
        w = w.max(worst(x, y));
    }
    eprintln!("M = 1: worst stroboscopic difference {w:.3e}");
    assert!(w < 1e-12, "{w:e}");
    // The same events, at the same times.
    assert_eq!(a.events.len(), b.events.len());
    assert!(a.events.len() >= 100, "jumping: {} events", a.events.len());
    for (x, y) in a.events.iter().zip(&b.events) {
        assert_eq!((x.group, x.kind), (y.group, y.kind));
        assert!((x.tau - y.tau).abs() < 1e-12 * y.tau.abs().max(1.0));
    }
    // The same per-period statistics: contact time, take-offs, extremes. Both engines' extremes
    // are exact, each by its own flow and search (the series' polynomials; the one-mode
    // engine's closed-form functionals, located by Newton's method in proved monotone windows).
    let mut worst_extreme = 0.0f64;
    for (x, y) in a.periods.iter().zip(&b.periods) {
        assert_eq!(x.events, y.events);
        assert!((x.log_det - y.log_det).abs() < 1e-10 * y.log_det.abs().max(1.0));
        for (g, h) in x.groups.iter().zip(&y.groups) {
            assert_eq!((g.take_offs, g.touch_downs), (h.take_offs, h.touch_downs));
            assert!((g.contact_time - h.contact_time).abs() < 1e-11);
            for (u, v) in [(g.f_min, h.f_min), (g.z_min, h.z_min), (g.z_max, h.z_max)] {
                worst_extreme = worst_extreme.max((u - v).abs());
            }
        }
        let (st, sm) = (y.structure.unwrap(), x.modes[0]);
        worst_extreme = worst_extreme
            .max((st.w_max_abs - sm.w_max_abs).abs())
            .max((st.wddot_max_abs - sm.wddot_max_abs).abs());
        // The point psi = 1 is the mode itself.
        assert_eq!(x.points[0].acc_max_abs, sm.wddot_max_abs);
    }
    eprintln!("M = 1: worst difference of the per-period extremes {worst_extreme:.3e}");
    // Measured 8.9e-13, the size of the two engines' difference of the state (5e-13).
    assert!(worst_extreme < 5e-12, "{worst_extreme:e}");
    // Dense samples: the state and the extras (w'', crowd force, f_k) as the one-mode engine's.
    assert_eq!(a.samples.len(), b.samples.len());
    let ws = a
        .samples
        .iter()
        .zip(&b.samples)
        .map(|(x, y)| worst_norm(&x.x, &y.x))
        .fold(0.0, f64::max);
    eprintln!("M = 1: worst sample difference {ws:.3e}");
    assert!(ws < 1e-12, "{ws:e}");
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert_eq!(x.tau, y.tau);
        assert_eq!(x.mode, y.mode);
        // ours: w1ddot, acc1, crowd_force1, f1, f2; theirs: wddot, crowd_force, f1, f2.
        let ours = [x.extras[0], x.extras[2], x.extras[3], x.extras[4]];
        assert!(
            worst(&ours, &y.extras) < 1e-11,
            "{ours:?} vs {:?}",
            y.extras
        );
        assert_eq!(x.extras[1], x.extras[0]);
    }
}

/// TWO with mode 2 on every group's node (`phi_k2 = 0`) and no shaker: `modes` as given.
fn nodal(mode2_mass: f64) -> String {
    format!(
        "rate_hz = 2.0
[[structure.modes]]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 60000.0
[[structure.modes]]
natural_hz = 6.3
damping_ratio = 0.01
modal_mass_kg = {mode2_mass}
[[groups]]
name = \"jumpers\"
people = 150
natural_hz = 3.0
damping_ratio = 0.1
mode_shape = [1.0, 0.0]
[[groups.actuator]]
n = 1
amplitude_bw = 2.0
[[groups]]
people = 100
natural_hz = 5.0
damping_ratio = 0.4
mode_shape = [0.6, 0.0]
"
    )
}

#[test]
fn a_mode_on_every_groups_node_is_not_excited_and_the_others_move_as_without_it() {
    let config = RunConfig {
        transient: 30,
        periods: 30,
        samples_per_period: 4,
        ..RunConfig::default()
    };
    let two = Scenario::parse(&nodal(90000.0), "nodal.toml").unwrap();
    let a = series_run(&two, &config, &[vec![1.0, 0.7]]);
    // Without mode 2: the one-mode engine on the same crowd and mode 1.
    let one = jumping_grandstand();
    let b = run(
        &one.model().unwrap(),
        0.0,
        &one.initial,
        &config,
        &Unwatched,
    )
    .unwrap();
    assert_eq!(two.params, one.params);
    for (x, y) in a.poincare.iter().zip(&b.poincare) {
        // Mode 2 (components 6, 7) stays at rest exactly.
        assert_eq!((x[6], x[7]), (0.0, 0.0));
        let without: Vec<f64> = x[..6].to_vec();
        assert!(worst(&without, y) < 1e-12);
    }
    assert_eq!(a.events.len(), b.events.len());
    assert_eq!(a.summary.modes[1].w_max_abs, 0.0);
    assert_eq!(a.summary.modes[1].wddot_max_abs, 0.0);
    // The point's acceleration is psi_1 w_1'' alone.
    let r = a.summary.points[0].acc_max_abs / a.summary.modes[0].wddot_max_abs;
    assert!((r - 1.0).abs() < 1e-12, "{r}");
}

#[test]
fn identical_people_in_several_groups_move_as_one_group() {
    let config = RunConfig {
        transient: 20,
        periods: 20,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    // 160 jumpers as one group, and as two groups of 80 with the same state; the mass ratios
    // are exact binary fractions (12800 kg / 102400 kg = 1/8), so the two crowds are the same
    // system to the last bit and only the order of the sums differs.
    let masses = |t: &str| {
        t.replace("modal_mass_kg = 80000.0", "modal_mass_kg = 102400.0")
            .replace("modal_mass_kg = 120000.0", "modal_mass_kg = 204800.0")
            .replace(
                "[[structure.shaker]]\nn = 1\namplitude_n = 1000.0\nmode = 2\n",
                "",
            )
    };
    let jumpers = |n: u32| {
        format!(
            "[[groups]]\npeople = {n}\nnatural_hz = 3.0\ndamping_ratio = 0.25\nmode_shape = [1.0, -0.4]\n[[groups.actuator]]\nn = 1\namplitude_bw = 2.5\n"
        )
    };
    let first = "[[groups]]\npeople = 150\nnatural_hz = 3.0\ndamping_ratio = 0.1\nmode_shape = [1.0, -0.4]\n";
    let one = Scenario::parse(&masses(&TWO.replacen(first, &jumpers(160), 1)), "one.toml").unwrap();
    let two = Scenario::parse(
        &masses(&TWO.replacen(first, &jumpers(80).repeat(2), 1)),
        "two.toml",
    )
    .unwrap();
    assert_eq!(two.params.groups.len(), 3);
    assert_eq!(one.modes.as_ref().unwrap().mu[0], vec![0.125, 0.0625]);
    let a = series_run(&one, &config, &[]);
    let b = series_run(&two, &config, &[]);
    assert!(a.events.len() >= 40, "jumping: {}", a.events.len());
    let mut w = 0.0f64;
    for (x, y) in a.poincare.iter().zip(&b.poincare) {
        // The two identical groups stay identical, to the bit.
        assert_eq!(y[0..2], y[2..4]);
        // Each is the one group; the passive group and the modes alike.
        w = w.max(worst(&x[..2], &y[..2]));
        w = w.max(worst(&x[2..], &y[4..]));
    }
    eprintln!(
        "identical groups: worst difference {w:.3e} ({}, {} events)",
        a.summary.regime,
        a.events.len()
    );
    assert!(w < 1e-12, "{w:e}");
    // Identical people switch together: two events for each of the one group's, at its times.
    let of = |r: &HybridRun, k: usize| -> Vec<f64> {
        r.events
            .iter()
            .filter(|e| e.group == k)
            .map(|e| e.tau)
            .collect()
    };
    assert_eq!(of(&b, 0), of(&b, 1));
    let (t1, t2) = (of(&a, 0), of(&b, 0));
    assert_eq!(t1.len(), t2.len());
    for (x, y) in t1.iter().zip(&t2) {
        assert!((x - y).abs() < 1e-12 * x.abs());
    }
}

#[test]
fn passive_groups_on_several_modes_have_k_plus_m_occupied_modes() {
    use nalgebra::DMatrix;
    // Three passive groups on two modes (no actuator): K + M = 5 oscillatory modes.
    let text = TWO.replace(
        "[[structure.shaker]]\nn = 1\namplitude_n = 1000.0\nmode = 2\n",
        "",
    ) + "[[groups]]\npeople = 60\nmass_kg = 70.0\nnatural_hz = 4.2\ndamping_ratio = 0.3\nmode_shape = [0.3, 0.5]\n";
    let s = Scenario::parse(&text, "passive.toml").unwrap();
    let sys = s.crowd_system();
    let ms = s.modes.as_ref().unwrap();
    let rho: Vec<f64> = ms
        .modes
        .iter()
        .map(|m| ms.modes[0].modal_mass_kg / m.modal_mass_kg)
        .collect();
    let f1 = s.si.reference_hz();
    let modes = saltus::engineering::modes::modal_modes(&sys, f1, &rho).unwrap();
    assert_eq!(modes.occupied.len(), 3 + 2);
    // The oracle: the linear system in the absolute coordinates (u_k, u_k', w_j, w_j'),
    // written from the dimensional equations divided through, then its eigenvalues:
    // u_k'' = -h_k,  h_k = r_k^2 (u_k - sum_j phi_kj w_j) + 2 gamma_k r_k (u_k' - sum_j phi_kj w_j'),
    // w_j'' = -2 zeta_j beta_j w_j' - beta_j^2 w_j + sum_k mu_kj phi_kj h_k.
    let (kk, m) = (sys.people.len(), sys.modes.len());
    let n = 2 * kk + 2 * m;
    let mut a = DMatrix::<f64>::zeros(n, n);
    for (k, p) in sys.people.iter().enumerate() {
        let (c0, c1) = (p.r * p.r, 2.0 * p.gamma * p.r);
        // h_k as a row.
        let mut h = vec![0.0; n];
        h[2 * k] = c0;
        h[2 * k + 1] = c1;
        for j in 0..m {
            h[2 * kk + 2 * j] -= c0 * p.phi[j];
            h[2 * kk + 2 * j + 1] -= c1 * p.phi[j];
        }
        a[(2 * k, 2 * k + 1)] = 1.0;
        for i in 0..n {
            a[(2 * k + 1, i)] -= h[i];
            for j in 0..m {
                a[(2 * kk + 2 * j + 1, i)] += p.mu[j] * p.phi[j] * h[i];
            }
        }
    }
    for (j, md) in sys.modes.iter().enumerate() {
        a[(2 * kk + 2 * j, 2 * kk + 2 * j + 1)] = 1.0;
        a[(2 * kk + 2 * j + 1, 2 * kk + 2 * j)] -= md.beta * md.beta;
        a[(2 * kk + 2 * j + 1, 2 * kk + 2 * j + 1)] -= 2.0 * md.zeta * md.beta;
    }
    let mut want: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 1e-9)
        .map(|l| (l.norm() * f1, -l.re / l.norm()))
        .collect();
    want.sort_by(|x, y| x.0.total_cmp(&y.0));
    assert_eq!(want.len(), 5);
    for (got, w) in modes.occupied.iter().zip(&want) {
        assert!(
            (got.natural_hz - w.0).abs() < 1e-9 * w.0,
            "{} vs {}",
            got.natural_hz,
            w.0
        );
        assert!(
            (got.damping_ratio - w.1).abs() < 1e-9,
            "{} vs {}",
            got.damping_ratio,
            w.1
        );
    }
    // The empty modes as given.
    assert!((modes.empty[1].natural_hz - 5.1).abs() < 1e-12);
    assert_eq!(modes.empty[0].damping_ratio, 0.015);
}
