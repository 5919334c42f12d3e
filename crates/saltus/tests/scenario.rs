//! Scenario files: SI inputs against hand-computed non-dimensional values, SI round trips, and
//! one-line errors that name the key and the line.

use saltus::Error;
use saltus::engineering::scenario::{OneGroup, RunSettings, Scenario};
use std::f64::consts::PI;
use std::path::Path;

const G: f64 = 9.80665;

fn example() -> Scenario {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios/grandstand.toml");
    Scenario::load(&path).unwrap()
}

/// A small file whose lines the error tests refer to by number.
const BASE: &str = "\
rate_hz = 2.0
[structure]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 20000.0
[[structure.shaker]]
n = 1
amplitude_n = 1000.0
phase_deg = 90.0
[[groups]]
people = 100
mass_kg = 80.0
natural_hz = 3.0
damping_ratio = 0.1
[[groups]]
people = 10
mass_kg = 70.0
natural_hz = 5.0
damping_ratio = 0.4
mode_shape = 0.5
[[groups.actuator]]
n = 2
amplitude_bw = 0.5
phase_deg = 180.0
";

/// `BASE` with line `line` (1-based) replaced by `with`.
fn replace_line(line: usize, with: &str) -> String {
    let mut lines: Vec<&str> = BASE.lines().collect();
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
fn the_example_gives_the_hand_computed_parameters() {
    let s = example();
    let p = &s.params;
    assert_eq!(p.omega, 2.0 / 3.0);
    assert_eq!(p.structure.beta, 4.0 / 3.0);
    assert_eq!(p.structure.zeta, 0.02);
    assert_eq!(p.groups.len(), 2);
    let (g1, g2) = (&p.groups[0], &p.groups[1]);
    assert_eq!(g1.r, 1.0);
    assert_eq!(g1.mu, 150.0 * 80.0 / 60000.0);
    assert!((g1.mu - 0.2).abs() < 1e-15);
    assert_eq!(g1.gamma, 0.1);
    assert_eq!(g1.phi, 1.0);
    assert_eq!(g1.actuator.len(), 1);
    assert_eq!(g1.actuator[0].n, 1);
    assert_eq!(g1.actuator[0].amplitude, 1.0);
    assert_eq!(g1.actuator[0].phase, 0.0);
    assert_eq!(g2.r, 5.0 / 3.0);
    assert_eq!(g2.mu, 100.0 * 80.0 / 60000.0);
    assert_eq!(g2.gamma, 0.4);
    assert_eq!(g2.phi, 0.6);
    assert!(g2.actuator.is_empty());
    assert!(p.shaker.is_empty());
    p.validate().unwrap();

    // Reference scale: omega = 2 pi 3 Hz, y_s = g / omega^2 = 27.6 mm.
    assert_eq!(s.si.omega, 6.0 * PI);
    assert!((s.si.y_s - G / (36.0 * PI * PI)).abs() < 1e-15);
    assert!((s.si.millimetres(1.0) - 27.6006).abs() < 1e-4);

    // Default initial state: the static equilibrium.
    let w = -(g1.mu * 1.0 + g2.mu * 0.6) / (16.0 / 9.0);
    let want = [-1.0, 0.0, -9.0 / 25.0, 0.0, w, 0.0];
    assert_eq!(s.initial.len(), 6);
    for (a, b) in s.initial.iter().zip(want) {
        assert!((a - b).abs() < 1e-14, "{:?} vs {want:?}", s.initial);
    }
    assert_eq!(s.run.transient, 200);
    assert_eq!(s.run.periods, 100);
    assert_eq!(s.run.samples_per_period, 64);
    assert_eq!(
        s.input.title.as_deref().map(|t| t.contains("150 jumpers")),
        Some(true)
    );
}

#[test]
fn forcing_is_converted_to_body_weights_and_m_g_and_radians() {
    let s = Scenario::parse(BASE, "base.toml").unwrap();
    let p = &s.params;
    // Shaker: P = F / (M g), chi = 90 deg.
    assert_eq!(p.shaker.len(), 1);
    assert!((p.shaker[0].amplitude - 1000.0 / (20000.0 * G)).abs() < 1e-17);
    assert!((p.shaker[0].phase - PI / 2.0).abs() < 1e-15);
    // Group 2's actuator: 0.5 body weights at the second harmonic, phase pi.
    let a = p.groups[1].actuator[0];
    assert_eq!((a.n, a.amplitude), (2, 0.5));
    assert!((a.phase - PI).abs() < 1e-15);
    assert_eq!(p.groups[1].mu, 10.0 * 70.0 / 20000.0);
    assert_eq!(p.groups[0].mu, 0.4);
    // The same actuator in newtons per person: 0.5 m g.
    let newtons = replace_line(23, &format!("amplitude_n = {}", 0.5 * 70.0 * G));
    let q = Scenario::parse(&newtons, "n.toml").unwrap();
    assert!((q.params.groups[1].actuator[0].amplitude - 0.5).abs() < 1e-15);
    assert!((s.input.groups[1].actuator[0].1 - 0.5 * 70.0 * G).abs() < 1e-12);
}

#[test]
fn integers_are_accepted_for_real_keys() {
    let text = BASE
        .replace("natural_hz = 4.0", "natural_hz = 4")
        .replace("mass_kg = 80.0", "mass_kg = 80");
    let s = Scenario::parse(&text, "int.toml").unwrap();
    assert_eq!(s.params.structure.beta, 4.0 / 3.0);
    assert_eq!(s.params.groups[0].mu, 0.4);
}

#[test]
fn defaults_fill_the_optional_keys() {
    let text = "rate_hz = 1.5\n[structure]\nnatural_hz = 6.0\ndamping_ratio = 0.01\nmodal_mass_kg = 8000.0\n[[groups]]\npeople = 10\nnatural_hz = 2.0\ndamping_ratio = 0.25\n";
    let s = Scenario::parse(text, "min.toml").unwrap();
    assert_eq!(s.input.groups[0].mass_kg, 80.0);
    assert_eq!(s.params.groups[0].phi, 1.0);
    assert_eq!(s.params.groups[0].mu, 0.1);
    assert_eq!(s.params.omega, 0.75);
    assert_eq!(s.params.structure.beta, 3.0);
    assert_eq!(s.si.g, G);
    assert_eq!(s.run, RunSettings::default());
    assert_eq!(s.run.admissibility.f_min, -5.0);
    assert_eq!(s.run.admissibility.z_min, -12.8);
    assert_eq!(s.initial, Scenario::static_equilibrium(&s.params));
}

#[test]
fn si_round_trips() {
    let s = example();
    let si = &s.si;
    for x in [-12.8, -1.0, 0.0, 0.37, 10.8] {
        assert!((si.from_metres(si.metres(x)) - x).abs() < 1e-14);
        assert!((si.millimetres(x) - 1e3 * si.metres(x)).abs() < 1e-12);
        assert!((si.from_metres_per_second(si.metres_per_second(x)) - x).abs() < 1e-14);
        assert!((si.from_acceleration(si.acceleration(x)) - x).abs() < 1e-14);
        assert!((si.tau(si.seconds(x)) - x).abs() < 1e-14);
        assert!((si.frequency_ratio(si.hz(x)) - x).abs() < 1e-14);
        for k in 0..2 {
            assert!((si.from_person_newtons(k, si.person_newtons(k, x)) - x).abs() < 1e-14);
        }
        assert!((si.from_structure_newtons(si.structure_newtons(x)) - x).abs() < 1e-14);
    }
    // The physical meaning of the units.
    assert_eq!(si.acceleration(1.0), G);
    assert_eq!(si.percent_g(0.05), 5.0);
    assert!((si.seconds(s.params.period()) - 0.5).abs() < 1e-15); // 2 Hz
    assert!((si.hz(s.params.structure.beta) - 4.0).abs() < 1e-14);
    assert!((si.hz(s.params.groups[1].r) - 5.0).abs() < 1e-14);
    assert!((si.person_newtons(0, -1.0) + 80.0 * G).abs() < 1e-12);
    assert!((si.group_newtons(0, -1.0) + 150.0 * 80.0 * G).abs() < 1e-9);
    assert!((si.structure_newtons(1.0) - 60000.0 * G).abs() < 1e-9);
    // Static: a person of group 1 compresses the leg by y_s; the structure deflects by
    // sum_k mu_k phi_k / beta^2 in units of y_s, which is the weight of the crowd (as felt by
    // the mode) over its stiffness K = M (2 pi f_s)^2.
    let crowd = (150.0 * 80.0 + 100.0 * 80.0 * 0.6) * G;
    let k = 60000.0 * (2.0 * PI * 4.0f64).powi(2);
    assert!((si.metres(s.initial[4]) + crowd / k).abs() < 1e-12);
    assert!((si.metres(s.initial[0]) + si.y_s).abs() < 1e-15);
}

#[test]
fn the_initial_table_overrides_in_si_units() {
    let text = format!(
        "{BASE}[initial]\nstructure_displacement_m = -0.002\nstructure_velocity_m_s = 0.01\n[[initial.groups]]\nrelative_displacement_m = 0.05\n[[initial.groups]]\nrelative_velocity_m_s = -0.2\n"
    );
    let s = Scenario::parse(&text, "ini.toml").unwrap();
    let si = &s.si;
    let eq = Scenario::static_equilibrium(&s.params);
    assert!((s.initial[0] - 0.05 / si.y_s).abs() < 1e-12);
    assert_eq!(s.initial[1], 0.0);
    assert_eq!(s.initial[2], eq[2]);
    assert!((s.initial[3] + 0.2 / (si.y_s * si.omega)).abs() < 1e-12);
    assert!((s.initial[4] + 0.002 / si.y_s).abs() < 1e-12);
    assert!((s.initial[5] - 0.01 / (si.y_s * si.omega)).abs() < 1e-12);

    let one = format!("{BASE}[initial]\n[[initial.groups]]\nrelative_displacement_m = 0.05\n");
    let m = message(&one);
    assert!(
        m.contains("initial.groups") && m.contains("one [[initial.groups]] per group"),
        "{m}"
    );
}

#[test]
fn the_run_table_is_read() {
    let text = format!(
        "{BASE}[run]\ntransient = 10\nperiods = 3\nsamples_per_period = 0\nforce_limit_bw = -4.0\ncompression_limit_m = -0.1\ntolerance = 1e-9\n"
    );
    let s = Scenario::parse(&text, "run.toml").unwrap();
    assert_eq!(
        (s.run.transient, s.run.periods, s.run.samples_per_period),
        (10, 3, 0)
    );
    assert_eq!(s.run.admissibility.f_min, -4.0);
    assert!((s.run.admissibility.z_min + 0.1 / s.si.y_s).abs() < 1e-12);
    assert_eq!(s.run.tolerance, 1e-9);
    assert_eq!(s.run.config().periods, 3);
}

#[test]
fn range_errors_name_the_key_the_value_and_the_line() {
    let cases: &[(usize, &str, &str)] = &[
        (1, "rate_hz = 0.0", "rate_hz = 0: must be > 0 (line 1)"),
        (1, "rate_hz = -2.0", "rate_hz = -2: must be > 0 (line 1)"),
        (
            1,
            "rate_hz = nan",
            "rate_hz = NaN: must be a finite number (line 1)",
        ),
        (1, "rate_hz = 1e-6", "rate_hz = 0.000001 gives Omega"),
        (
            3,
            "natural_hz = 0.0",
            "structure.natural_hz = 0: must be > 0 (line 3)",
        ),
        (
            3,
            "natural_hz = inf",
            "structure.natural_hz = inf: must be a finite number (line 3)",
        ),
        (
            4,
            "damping_ratio = -0.01",
            "structure.damping_ratio = -0.01: must be >= 0 (line 4)",
        ),
        (
            5,
            "modal_mass_kg = 0",
            "structure.modal_mass_kg = 0: must be > 0 (line 5)",
        ),
        (
            7,
            "n = 0",
            "structure.shaker[1].n = 0: must be in 1..=64 (line 7)",
        ),
        (
            8,
            "amplitude_n = inf",
            "structure.shaker[1].amplitude_n = inf: must be a finite number (line 8)",
        ),
        (
            11,
            "people = 0",
            "groups[1].people = 0: must be >= 1 (line 11)",
        ),
        (
            11,
            "people = -5",
            "groups[1].people = -5: must be >= 1 (line 11)",
        ),
        (
            12,
            "mass_kg = -80",
            "groups[1].mass_kg = -80: must be > 0 (line 12)",
        ),
        (
            13,
            "natural_hz = 0.0",
            "groups[1].natural_hz = 0: must be > 0 (line 13)",
        ),
        (
            14,
            "damping_ratio = -0.1",
            "groups[1].damping_ratio = -0.1: must be >= 0 (line 14)",
        ),
        (
            17,
            "mass_kg = 0.0",
            "groups[2].mass_kg = 0: must be > 0 (line 17)",
        ),
        (
            18,
            "natural_hz = 5e9",
            "groups[2].natural_hz = 5000000000 gives r_2",
        ),
        (
            20,
            "mode_shape = 1e9",
            "groups[2].mode_shape = 1000000000 gives phi_2",
        ),
        (
            22,
            "n = 65",
            "groups[2].actuator[1].n = 65: must be in 1..=64 (line 22)",
        ),
        (
            23,
            "amplitude_bw = nan",
            "groups[2].actuator[1].amplitude_bw = NaN: must be a finite number (line 23)",
        ),
        (
            24,
            "phase_deg = inf",
            "groups[2].actuator[1].phase_deg = inf: must be a finite number (line 24)",
        ),
        (
            23,
            "# no amplitude",
            "groups[2].actuator[1]: needs amplitude_bw (body weights) or amplitude_n (newtons per person) (line 22)",
        ),
    ];
    for &(line, with, want) in cases {
        let m = message(&replace_line(line, with));
        assert!(m.starts_with(want), "{with}: got {m:?}, want {want:?}");
    }
    // A derived ratio out of range is blamed on the SI key, with its line.
    let m = message(&replace_line(1, "rate_hz = 1e-6"));
    assert!(m.ends_with("must lie in [1e-3, 1e3] (line 1)"), "{m}");
    let m = message(&replace_line(12, "mass_kg = 1e9"));
    assert!(
        m.starts_with("groups[1].mass_kg = 1000000000 gives mu_1") && m.ends_with("(line 12)"),
        "{m}"
    );

    // Both amplitudes: the second is at fault.
    let both = BASE.replace(
        "amplitude_bw = 0.5\n",
        "amplitude_bw = 0.5\namplitude_n = 100.0\n",
    );
    let m = message(&both);
    assert!(m.starts_with("groups[2].actuator[1].amplitude_n = 100: give amplitude_bw or amplitude_n, not both (line 24)"), "{m}");

    // The run table.
    for (with, want) in [
        (
            "periods = 0",
            "run.periods = 0: must be in 1..=10000000 (line 26)",
        ),
        ("transient = -1", "run.transient = -1: must be in 0..="),
        (
            "force_limit_bw = 1.0",
            "run.force_limit_bw = 1: must be < 0 (compression is negative) (line 26)",
        ),
        (
            "compression_limit_m = 0.0",
            "run.compression_limit_m = 0: must be < 0",
        ),
        (
            "tolerance = 0.0",
            "run.tolerance = 0: must be > 0 (line 26)",
        ),
        (
            "samples_per_period = 2000000",
            "run.samples_per_period = 2000000: must be in 0..=1000000 (line 26)",
        ),
    ] {
        let m = message(&format!("{BASE}[run]\n{with}\n"));
        assert!(m.starts_with(want), "{with}: got {m:?}");
    }
    let m = message(&format!(
        "{BASE}[run]\nperiods = 1000000\nsamples_per_period = 1000\n"
    ));
    assert!(
        m.contains("run.samples_per_period = 1000: periods x samples_per_period"),
        "{m}"
    );
}

#[test]
fn toml_errors_name_the_key_and_the_line() {
    // Unknown key: rejected, named with its table, on its line.
    let m = message(&replace_line(13, "natual_hz = 3.0"));
    assert!(m.contains("unknown field `natual_hz`"), "{m}");
    assert!(m.starts_with("groups[1].natual_hz:"), "{m}");
    assert!(m.contains("(line 13, column"), "{m}");
    // Required key absent (group 1 lost its natural frequency).
    let m = message(&replace_line(13, "# no frequency"));
    assert_eq!(
        m,
        "groups[1]: missing field `natural_hz` (line 10, column 1)"
    );
    assert!(m.contains("line "), "{m}");
    // Unknown top-level key and unknown table.
    let m = message(&format!("speed = 3\n{BASE}"));
    assert!(
        m.starts_with("speed: unknown field `speed`") && m.contains("(line 1, column 1)"),
        "{m}"
    );
    let m = message(&format!("{BASE}[runs]\nperiods = 3\n"));
    assert!(
        m.contains("unknown field `runs`") && m.contains("line 25"),
        "{m}"
    );
    // Unknown key in a nested array of tables.
    let m = message(&replace_line(24, "phase = 180.0"));
    assert!(
        m.starts_with("groups[2].actuator[1].phase: unknown field `phase`")
            && m.contains("line 24"),
        "{m}"
    );
    // Wrong type.
    let m = message(&replace_line(11, "people = \"many\""));
    assert_eq!(
        m,
        "groups[1].people: invalid type: string \"many\", expected an integer (line 11, column 10)"
    );
    let m = message(&replace_line(11, "people = 1.5"));
    assert!(
        m.starts_with("groups[1].people:") && m.contains("line 11"),
        "{m}"
    );
    // Syntax error.
    let m = message(&replace_line(4, "damping_ratio = = 0.02"));
    assert!(m.contains("line 4"), "{m}");
    // No people at all (neither groups nor a crowd).
    let m = message(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 1.0\n",
    );
    assert_eq!(
        m,
        "the scenario has no people: give [[groups]] or [[crowd]]"
    );
}

#[test]
fn a_missing_file_is_a_scenario_error() {
    match Scenario::load(Path::new("/nonexistent/none.toml")) {
        Err(Error::Scenario { file, message }) => {
            assert_eq!(file, "/nonexistent/none.toml");
            assert!(message.starts_with("cannot read"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn one_group_from_flags_equals_the_same_file() {
    let spec = OneGroup::default();
    let flags = Scenario::one_group(&spec).unwrap();
    let text = "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 20000.0\n[[groups]]\npeople = 100\nmass_kg = 80.0\nnatural_hz = 3.0\ndamping_ratio = 0.1\n[[groups.actuator]]\nn = 1\namplitude_bw = 1.0\n";
    let file = Scenario::parse(text, "same.toml").unwrap();
    assert_eq!(flags.params, file.params);
    assert_eq!(flags.si, file.si);
    assert_eq!(flags.initial, file.initial);
    assert_eq!(flags.run, file.run);
    assert_eq!(flags.params.structure.beta, 4.0 / 3.0);
    assert_eq!(flags.params.groups[0].mu, 0.4);

    let bad = OneGroup {
        mass_kg: -80.0,
        ..spec
    };
    match Scenario::one_group(&bad) {
        Err(Error::Scenario { file, message }) => {
            assert_eq!(file, "flags");
            assert_eq!(message, "groups[1].mass_kg = -80: must be > 0");
        }
        other => panic!("{other:?}"),
    }
    let zero = OneGroup { people: 0, ..spec };
    assert!(
        matches!(Scenario::one_group(&zero), Err(Error::Scenario { message, .. }) if message.starts_with("groups[1].people = 0"))
    );
    let shaken = Scenario::one_group(&OneGroup {
        shaker_n: 500.0,
        actuator_bw: 0.0,
        ..spec
    })
    .unwrap();
    assert!(shaken.params.groups[0].actuator.is_empty());
    assert!((shaken.params.shaker[0].amplitude - 500.0 / (20000.0 * G)).abs() < 1e-17);
}

#[test]
fn describe_shows_every_input_beside_its_ratio() {
    let d = example().describe();
    for want in [
        "4.0000 Hz",
        "beta = 1.333333",
        "Omega = 0.666667",
        "zeta = 0.020000",
        "mu_1 = 0.200000",
        "mu_2 = 0.133333",
        "r_2 = 1.666667",
        "gamma_2 = 0.400000",
        "phi_2 = 0.600000",
        "A = 1.000000",
        "y_s = g/omega^2 = 27.601 mm",
        "jumpers",
        "spectators",
    ] {
        assert!(d.contains(want), "missing {want:?} in\n{d}");
    }
}
