//! Regression tests of the findings of issue #23 (an audit, a unit slip): each fails on the main
//! the audit ran against. Calibration refuses what it cannot meet and says why; a group's DLFs
//! are of its own rate; values outside the literature's typical ranges are warned about.

use saltus::Error;
use saltus::engine::watch::Unwatched;
use saltus::engineering::assess::{AssessOptions, assess};
use saltus::engineering::jumping::{CalibrateOptions, Target, calibrate, calibrate_with};
use saltus::engineering::scenario::Scenario;

/// A person of 3 Hz and leg damping 0.1 jumping at 2 Hz: `Omega = 2/3`.
const PERSON: (f64, f64) = (1.0, 0.1);
const OMEGA: f64 = 2.0 / 3.0;

/// Target DLFs that no amplitude of stable period-1 jumping comes near are refused with the
/// misfit and the tolerance, instead of a "calibration" off by 7 body weights; so is a target of
/// `1e308`, whose misfit overflows.
#[test]
fn dlf_targets_beyond_reach_are_refused() {
    for target in [vec![10.0, 0.0, 10.0], vec![1e308]] {
        match calibrate(&Target::Dlfs(target.clone()), PERSON, OMEGA) {
            Err(Error::Unreachable {
                key, best, message, ..
            }) => {
                assert_eq!(key, "dlfs");
                assert!(
                    best.is_nan() || best > CalibrateOptions::default().dlf_tolerance,
                    "{best}"
                );
                assert!(message.contains("tolerance"), "{message}");
                assert!(!message.contains('\n'), "{message}");
            }
            other => panic!("{target:?}: {other:?}"),
        }
    }
}

/// A DLF target that a calibrated jumper produces is met again to within the tolerance: the
/// refusal is of impossible targets only. The target is the first three DLFs of the contact-
/// ratio calibration at 0.35, so a fit exists by construction.
#[test]
fn dlf_targets_a_jumper_makes_are_met() {
    let cal = calibrate(&Target::ContactRatio(0.35), PERSON, OMEGA).unwrap();
    let target: Vec<f64> = cal.dlfs.amplitudes[..3].to_vec();
    let fit = calibrate(&Target::Dlfs(target.clone()), PERSON, OMEGA).unwrap();
    assert!(fit.error <= 1e-6, "misfit {} for {target:?}", fit.error);
    assert!(
        (fit.amplitude - cal.amplitude).abs() <= 1e-4 * cal.amplitude,
        "{} {}",
        fit.amplitude,
        cal.amplitude
    );
}

/// At 2 Hz a contact ratio of exactly 1/3 calibrates but 0.3333 does not: stable period-1
/// jumping ends just below 1/3 in a period doubling. The refusal gives that end, between the
/// two, and names the bifurcation.
#[test]
fn an_unreachable_contact_ratio_gives_the_reachable_range_and_what_ends_it() {
    calibrate(&Target::ContactRatio(1.0 / 3.0), PERSON, OMEGA).unwrap();
    match calibrate(&Target::ContactRatio(0.3333), PERSON, OMEGA) {
        Err(Error::Unreachable { reach, message, .. }) => {
            assert!(reach.0 > 0.3333 && reach.0 <= 1.0 / 3.0, "{reach:?}");
            assert!(reach.1 > reach.0, "{reach:?}");
            assert!(message.contains("period doubling"), "{message}");
            assert!(message.contains("reaches contact_ratio"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

/// A jump height the jumper cannot reach is refused in the caller's unit, not in `y_s`.
#[test]
fn jump_height_refusals_are_in_the_callers_unit() {
    let y_s_mm = 9.80665 / (2.0 * std::f64::consts::PI * 3.0_f64).powi(2) * 1000.0;
    let opts = CalibrateOptions {
        height_unit: (y_s_mm, "mm"),
        ..Default::default()
    };
    let target = Target::JumpHeight(2500.0 / y_s_mm);
    match calibrate_with(&target, PERSON, OMEGA, &opts) {
        Err(Error::Unreachable { message, .. }) => {
            assert!(message.contains("jump_height = 2500.00 mm"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

fn scenario(base_hz: f64, group_rate: Option<f64>, extra: &str) -> Scenario {
    let rate = group_rate.map_or(String::new(), |r| format!("rate_hz = {r}\n"));
    let text = format!(
        "rate_hz = {base_hz}\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 60000.0\n{extra}\
         [[groups]]\npeople = 100\nmass_kg = 80.0\nnatural_hz = 3.0\ndamping_ratio = 0.1\n{rate}\
         [[groups.actuator]]\nn = 1\namplitude_bw = 1.5\n"
    );
    Scenario::parse(&text, "test.toml").unwrap()
}

/// A group jumping at 2.1 Hz in a scenario of base rate 1.05 Hz moves exactly as the same group
/// in a scenario of base rate 2.1 Hz; its DLFs (harmonics of its contact force) must be the same,
/// not those of the base rate (which gave `[0, 1.73, 0]` for `[1.73, 1.07, 0.39]`).
#[test]
fn a_groups_dlfs_are_harmonics_of_its_own_rate() {
    let opts = AssessOptions {
        duration_s: 4.0,
        lead_s: 1.0,
        ..Default::default()
    };
    let own = assess(&scenario(1.05, Some(2.1), ""), &opts, &Unwatched).unwrap();
    let base = assess(&scenario(2.1, None, ""), &opts, &Unwatched).unwrap();
    let (a, b) = (&own.groups[0], &base.groups[0]);
    assert!(b.dlfs[0] > 0.5, "{:?}", b.dlfs);
    for (x, y) in a
        .dlfs
        .iter()
        .zip(&b.dlfs)
        .chain(a.rigid_dlfs.iter().zip(&b.rigid_dlfs))
    {
        assert!((x - y).abs() <= 1e-9, "{:?} {:?}", a.dlfs, b.dlfs);
    }
}

/// A damping ratio of 2 (meant as 2 %), a person of 80 000 kg and a jumping rate of 12.6 Hz
/// (rad/s) are valid but each is warned about, naming the key and the likely slip; the
/// assessment carries the warnings.
#[test]
fn values_outside_the_typical_ranges_are_warned_about() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/scenarios/concert_jumping.toml"),
    )
    .unwrap();
    let slipped = text.replacen("damping_ratio = 0.02", "damping_ratio = 2", 1);
    assert_ne!(slipped, text);
    let sc = Scenario::parse(&slipped, "slip.toml").unwrap();
    let w = sc.warnings();
    assert!(
        w.iter()
            .any(|w| w.contains("structure.damping_ratio = 2") && w.contains("0.02")),
        "{w:?}"
    );
    let one = scenario(2.0, None, "").warnings();
    assert!(one.is_empty(), "{one:?}");
    let heavy = Scenario::parse(
        "rate_hz = 12.6\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 6e9\n\
             [[groups]]\npeople = 100\nmass_kg = 80000.0\nnatural_hz = 3.0\ndamping_ratio = 0.1\n\
             [[groups.actuator]]\nn = 1\namplitude_bw = 1.0\n",
        "heavy.toml",
    )
    .unwrap();
    let w = heavy.warnings();
    assert!(
        w.iter()
            .any(|w| w.contains("groups[1].mass_kg = 80000 kg") && w.contains("800 kg each")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.starts_with("rate_hz = 12.6 Hz") && w.contains("2.005 Hz")),
        "{w:?}"
    );
    let a = assess(
        &sc,
        &AssessOptions {
            duration_s: 2.0,
            lead_s: 1.0,
            ..Default::default()
        },
        &Unwatched,
    )
    .unwrap();
    assert_eq!(a.warnings, sc.warnings());
    assert!(
        a.markdown(None)
            .contains("**Warning:** structure.damping_ratio = 2")
    );
    assert!(serde_json::to_string(&a).unwrap().contains("\"warnings\""));
}

/// Every example scenario is typical: no warning.
#[test]
fn the_example_scenarios_warn_about_nothing() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let sc = Scenario::load(&p).unwrap();
            assert!(
                sc.warnings().is_empty(),
                "{}: {:?}",
                p.display(),
                sc.warnings()
            );
        }
    }
}

/// A 1000 Hz structure at the default 1000 Hz sample rate aliased (a 1-s RMS 20 times too high,
/// a peak 35 % low). The rate is now raised to 20 samples per cycle of the highest frequency
/// present, with a warning, and the peak and RMS agree with those sampled five times finer.
#[test]
fn a_fast_structure_is_sampled_fast_enough() {
    let sc = Scenario::parse(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 1000.0\ndamping_ratio = 0.02\nmodal_mass_kg = 60000.0\n\
         [[groups]]\npeople = 100\nmass_kg = 80.0\nnatural_hz = 3.0\ndamping_ratio = 0.1\n\
         [[groups.actuator]]\nn = 1\namplitude_bw = 1.5\n",
        "fast.toml",
    )
    .unwrap();
    let opts = AssessOptions {
        duration_s: 2.0,
        lead_s: 0.5,
        ..Default::default()
    };
    let a = assess(&sc, &opts, &Unwatched).unwrap();
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("sample rate is raised")),
        "{:?}",
        a.warnings
    );
    let f_max = a
        .modes
        .occupied
        .iter()
        .map(|m| m.damped_hz)
        .fold(a.modes.empty.damped_hz, f64::max);
    assert!(f_max > 990.0, "{f_max}");
    assert!(a.dt_s * 20.0 * f_max <= 1.0 + 1e-12, "{} {f_max}", a.dt_s);
    let fine = assess(
        &sc,
        &AssessOptions {
            sample_rate_hz: 1e5,
            ..opts
        },
        &Unwatched,
    )
    .unwrap();
    let (p, q) = (
        a.vibration.peak_acceleration,
        fine.vibration.peak_acceleration,
    );
    assert!((p - q).abs() <= 0.013 * q, "peak {p} vs {q}");
    let (r, s) = (a.vibration.max_rms_wb, fine.vibration.max_rms_wb);
    assert!((r - s).abs() <= 0.05 * s, "rms {r} vs {s}");
}

/// A passive crowd (5 Hz, 0.40) on a 4 Hz, 2 % mode: between mass ratios 0.5 and 0.6 the mode of
/// the largest structure share flipped from the 3.05 Hz mode (+57 542 kg) to the 7.61 Hz one
/// (-52 240 kg). The structure's mode is now the empty structure's eigenvalue followed as the
/// crowd is added; an independent follower (the oracle's eigenvalues of
/// `det(lambda^2 I + lambda C + K)`, nearest neighbour in 2000 fixed steps of the mass ratio)
/// gives the same mode at every mass ratio, and so the added mass stays positive.
#[test]
fn the_structures_mode_is_followed_from_the_empty_structure() {
    use crate::support::builders::{group, params};
    use crate::support::coupled_oracle::quadratic_eigenvalues;
    let (r, gamma) = (5.0 / 4.0, 0.40);
    let p_at = |mu: f64| {
        params(
            0.5,
            1.0,
            0.02,
            vec![group(mu, r, gamma, 1.0, vec![])],
            vec![],
        )
    };
    // The oracle's path, from the empty structure's eigenvalue.
    let mut l = (-0.02, (1.0f64 - 0.02 * 0.02).sqrt());
    let steps = 2000;
    let mut oracle = Vec::new();
    for i in 1..=steps {
        let mu = i as f64 / steps as f64;
        let eig = quadratic_eigenvalues(&p_at(mu));
        l = eig
            .into_iter()
            .filter(|e| e.1 > 0.0)
            .min_by(|a, b| {
                let d = |e: &(f64, f64)| (e.0 - l.0).hypot(e.1 - l.1);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        if i % 100 == 0 {
            oracle.push((mu, l.0.hypot(l.1)));
        }
    }
    for (mu, natural) in oracle {
        let m = saltus::engineering::assess::modes(&p_at(mu), 4.0, 60_000.0).unwrap();
        let s = &m.occupied[m.structure_mode];
        assert!(
            (s.natural_hz / 4.0 - natural).abs() <= 1e-9 * natural,
            "mu {mu}: {} vs the oracle's {natural}",
            s.natural_hz / 4.0
        );
        assert!(m.added_mass_kg > 0.0, "mu {mu}: {}", m.added_mass_kg);
    }
}

/// `model_parameter("jump_hz", NaN)` gave `("omega", NaN)`; a value that is not a number is
/// refused, naming the parameter.
#[test]
fn a_parameter_value_that_is_not_a_number_is_refused() {
    let sc = scenario(2.0, None, "");
    for v in [f64::NAN, f64::INFINITY] {
        for name in ["jump_hz", "structure_hz", "mu"] {
            match sc.model_parameter(name, v) {
                Err(Error::InvalidKey { key, .. }) => assert_eq!(key, name),
                other => panic!("{name} {v}: {other:?}"),
            }
        }
    }
    assert_eq!(
        sc.model_parameter("jump_hz", 3.0).unwrap(),
        ("omega".into(), 1.0)
    );
}

/// Inputs without bounds: a scenario larger than the limit, a device and a FIFO are refused
/// before reading (a FIFO blocked forever; `/dev/zero` read 2.1 GB); more harmonics than the
/// limit are refused; a huge value is echoed cut short.
#[test]
fn scenario_inputs_are_bounded() {
    use saltus::engineering::scenario::MAX_SCENARIO_BYTES;
    let err = |r: saltus::Result<Scenario>| r.unwrap_err().to_string();
    let big = "#".repeat(MAX_SCENARIO_BYTES as usize + 1);
    assert!(err(Scenario::parse(&big, "big.toml")).contains("more than the"));
    let dir = std::env::temp_dir().join(format!("saltus-trust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("big.toml");
    std::fs::write(&file, &big).unwrap();
    assert!(err(Scenario::load(&file)).contains("more than the"));
    assert!(err(Scenario::load(std::path::Path::new("/dev/zero"))).contains("not a regular file"));
    let fifo = dir.join("fifo.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        assert!(err(Scenario::load(&fifo)).contains("not a regular file"));
    }
    let _ = std::fs::remove_dir_all(&dir);

    let many: String = (0..65)
        .map(|_| "[[groups.actuator]]\nn = 1\namplitude_bw = 0.01\n")
        .collect();
    let text = format!(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 6e4\n\
         [[groups]]\npeople = 10\nnatural_hz = 3.0\ndamping_ratio = 0.1\n{many}"
    );
    let e = err(Scenario::parse(&text, "many.toml"));
    assert!(e.contains("at most 64 harmonics"), "{e}");

    let dlfs = vec!["1.0"; 100_000].join(", ");
    let text = format!(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 6e4\n\
         [[groups]]\npeople = 10\nnatural_hz = 3.0\ndamping_ratio = 0.1\njump = {{ dlfs = [{dlfs}] }}\n"
    );
    let e = err(Scenario::parse(&text, "dlfs.toml"));
    assert!(e.len() < 400, "{} characters", e.len());
    assert!(e.contains("characters)"), "{e}");
}

/// The key locator of error messages was quadratic (50 000 `[[aN]]` headers before a bad line,
/// or a header of 200 000 parts: over 60 s each). Both now take a moment; the budget is wide
/// (a guard against the quadratic cost, not a benchmark).
#[test]
fn error_messages_of_huge_files_come_quickly() {
    let headers: String = (0..50_000).map(|i| format!("[[a{i}]]\n")).collect();
    let deep = format!("[{}]\n", vec!["a"; 200_000].join("."));
    for text in [format!("{headers}x = = 1\n"), format!("{deep}x = = 1\n")] {
        let t = std::time::Instant::now();
        let e = Scenario::parse(&text, "huge.toml").unwrap_err().to_string();
        assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}: {e}", t.elapsed());
        assert!(e.len() < 1000, "{} characters", e.len());
    }
}

/// Accepted sizes exhausted memory (`simulate` of grandstand.toml with 312 500 periods of 64
/// samples reached 9.3 GB). A run whose records would pass the memory limit is refused before
/// any work, with the estimate; the paper's model at the largest sample count still runs its
/// check (its records are smaller).
#[test]
fn runs_too_large_for_memory_are_refused_up_front() {
    use saltus::analysis::simulate::{MAX_RUN_BYTES, RunConfig, run, run_bytes};
    let sc = Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/scenarios/grandstand.toml"),
    )
    .unwrap();
    let sys = sc.model().unwrap();
    let config = RunConfig {
        transient: 0,
        periods: 312_500,
        samples_per_period: 64,
        ..sc.run.config()
    };
    let t = std::time::Instant::now();
    match run(&sys, 0.0, &sc.initial, &config, &Unwatched) {
        Err(Error::TooLarge {
            requested, limit, ..
        }) => {
            assert_eq!(limit, MAX_RUN_BYTES);
            assert!(requested > MAX_RUN_BYTES, "{requested}");
        }
        other => panic!("{:?}", other.map(|r| r.samples.len())),
    }
    assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
    // The estimate grows with the records: twice the samples, more bytes; a default run is far
    // below the limit.
    let half = RunConfig {
        periods: 156_250,
        ..config
    };
    assert!(run_bytes(&half, 6, 4, 2, false) < run_bytes(&config, 6, 4, 2, false));
    assert!(run_bytes(&RunConfig::default(), 6, 4, 2, true) < MAX_RUN_BYTES / 1000);
}

/// `assess --sweep jump_hz:1.5:3.5:10000000` reached 6 GB within 15 s building every model
/// first. More values than the limit are refused at once.
#[test]
fn an_assessment_sweep_beyond_the_limit_is_refused_at_once() {
    use saltus::engineering::assess::{MAX_SWEEP_VALUES, sweep};
    let sc = scenario(2.0, None, "");
    let values: Vec<f64> = (0..=MAX_SWEEP_VALUES)
        .map(|i| 1.5 + 1e-6 * i as f64)
        .collect();
    let t = std::time::Instant::now();
    match sweep(&sc, "jump_hz", &values, &AssessOptions::default(), &|| {}) {
        Err(Error::TooLarge { requested, .. }) => {
            assert_eq!(requested, values.len() as u64);
        }
        other => panic!("{:?}", other.map(|s| s.rows.len())),
    }
    assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
}

/// `assess --sweep` dropped each value's warnings: a value of the swept parameter outside the
/// literature's range (the unit slip, 12.6 "Hz" meant as rad/s) was assessed without a word.
/// Each row now carries its own warnings, the sweep each distinct one once naming the values,
/// and the report and the JSON show them; values in the range and the base's own warnings
/// (given on load) add none.
#[test]
fn an_assessment_sweep_warns_about_each_value_outside_the_typical_range() {
    use saltus::engineering::assess::{sweep, value_warnings};
    let sc = scenario(2.0, None, "");
    let opts = AssessOptions {
        duration_s: 2.0,
        lead_s: 1.0,
        ..Default::default()
    };
    let s = sweep(&sc, "jump_hz", &[2.0, 12.6, 2.5], &opts, &Unwatched).unwrap();
    assert!(s.rows[0].warnings.is_empty(), "{:?}", s.rows[0].warnings);
    assert!(s.rows[2].warnings.is_empty(), "{:?}", s.rows[2].warnings);
    let w = &s.rows[1].warnings;
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("rate_hz = 12.6 Hz") && w[0].contains("2.005 Hz"),
        "{w:?}"
    );
    assert_eq!(s.warnings, vec![format!("at jump_hz = 12.6: {}", w[0])]);
    assert!(
        s.markdown(None)
            .contains(&format!("**Warning:** at jump_hz = 12.6: {}", w[0]))
    );
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["points"][1]["warnings"][0], w[0].as_str());
    assert_eq!(json["warnings"][0], s.warnings[0].as_str());
    // The model's own names reach the same ranges; a damping ratio of 2 (meant as 2 %) is named
    // with its likely slip, 0.02; a value in range gives none.
    let zeta = value_warnings(&sc, "zeta", 2.0);
    assert!(
        zeta.len() == 1
            && zeta[0].contains("structure.damping_ratio = 2")
            && zeta[0].contains("0.02"),
        "{zeta:?}"
    );
    assert!(value_warnings(&sc, "structure_damping", 0.03).is_empty());
    let r = value_warnings(&sc, "groups[1].r", 10.0);
    assert!(
        r.len() == 1 && r[0].starts_with("groups[1].natural_hz = 30 Hz"),
        "{r:?}"
    );
    // Each value outside the range has its own warning, in the order of the values.
    let s = sweep(&sc, "structure_hz", &[12.0, 4.0, 15.0], &opts, &Unwatched).unwrap();
    assert_eq!(s.rows[0].warnings.len(), 1, "{:?}", s.rows[0].warnings);
    assert_eq!(s.warnings.len(), 2, "{:?}", s.warnings);
    assert!(s.warnings[0].starts_with("at structure_hz = 12: structure.natural_hz = 12 Hz"));
}
