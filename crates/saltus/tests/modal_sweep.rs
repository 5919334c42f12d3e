//! The assessment sweep of several modes (`saltus::engineering::modal_sweep`) against
//! independent oracles: each value is the scenario file written with that value and loaded
//! afresh (the parser's path, not the sweep's), assessed alone; a one-mode crowd swept on the
//! crowd engine against the one-mode engine's sweep (two engines, one model); the same bytes at
//! any thread count; the parameters it refuses, in one line.

use saltus::engine::watch::Unwatched;
use saltus::engineering::assess::{AssessOptions, Vibration};
use saltus::engineering::modal_sweep::{ModalSweep, sweep};
use saltus::engineering::modes;
use saltus::engineering::scenario::Scenario;

fn short() -> AssessOptions {
    AssessOptions {
        duration_s: 6.0,
        lead_s: 2.0,
        ..AssessOptions::default()
    }
}

/// Two modes, jumpers and a passive group (periodic motions at the values below: P1, P2 or
/// bobbing, so that a last-bit difference of a reloaded value decays instead of growing), the
/// rate, a leg and an actuator as
/// placeholders: `{RATE}` (Hz), `{F2}` (group 2's natural frequency, Hz), `{A1}` (group 1's
/// first actuator harmonic, body weights). Group 1 is the reference person (its leg sets the
/// scales), so group 2's leg is the one a reload can change without changing the scales.
const TWO_MODES: &str = r#"
title = "two modes for the sweep oracle"
rate_hz = {RATE}
[[structure.modes]]
natural_hz = 3.4
damping_ratio = 0.015
modal_mass_kg = 60000.0
[[structure.modes]]
natural_hz = 5.3
damping_ratio = 0.02
modal_mass_kg = 90000.0
[[groups]]
name = "jumpers"
people = 40
natural_hz = 3.0
damping_ratio = 0.1
mode_shape = [1.0, -0.4]
[[groups.actuator]]
n = 1
amplitude_bw = {A1}
[[groups]]
name = "sitting"
people = 80
natural_hz = {F2}
damping_ratio = 0.4
mode_shape = [0.6, 0.9]
[[points]]
name = "tip"
mode_shape = [1.2, -0.5]
[run]
transient = 60
"#;

fn two_modes(rate: f64, f2: f64, a1: f64) -> Scenario {
    let text = TWO_MODES
        .replace("{RATE}", &format!("{rate:?}"))
        .replace("{F2}", &format!("{f2:?}"))
        .replace("{A1}", &format!("{a1:?}"));
    Scenario::parse(&text, "two.toml").unwrap()
}

/// `|a - b| <= tol max(1, |b|)`.
fn close(what: &str, a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol * b.abs().max(1.0),
        "{what}: {a} vs {b} (difference {:.3e})",
        (a - b).abs()
    );
}

fn vibration_close(what: &str, a: &Vibration, b: &Vibration, tol: f64) {
    close(
        &format!("{what} peak"),
        a.peak_acceleration,
        b.peak_acceleration,
        tol,
    );
    close(&format!("{what} rms wb"), a.max_rms_wb, b.max_rms_wb, tol);
    close(&format!("{what} vdv wb"), a.vdv_wb, b.vdv_wb, tol);
    close(
        &format!("{what} displacement"),
        a.peak_displacement_mm,
        b.peak_displacement_mm,
        tol,
    );
}

/// Row `i` of `s` against the assessment of `reloaded` alone.
fn row_is_the_reloaded_assessment(s: &ModalSweep, i: usize, reloaded: &Scenario, what: &str) {
    let a = modes::assess(reloaded, &short(), &Unwatched).unwrap();
    let r = &s.rows[i];
    assert_eq!(r.points.len(), a.points.len(), "{what}");
    for (p, (v, q)) in r.points.iter().zip(&a.points).enumerate() {
        vibration_close(&format!("{what} point {p}"), v, &q.vibration, 1e-9);
    }
    for (k, g) in a.groups.iter().enumerate() {
        let (x, y) = (r.dlfs[k].as_ref().unwrap(), g.dlfs.as_ref().unwrap());
        for (n, (x, y)) in x.iter().zip(y).enumerate() {
            close(&format!("{what} group {k} dlf {n}"), *x, *y, 1e-9);
        }
    }
    assert_eq!(r.regime, a.regime, "{what}");
    assert_eq!(r.period, a.period, "{what}");
    assert_eq!(r.admissible, a.admissible, "{what}");
    let pass: Vec<bool> = a.checks.iter().map(|c| c.check.pass).collect();
    assert_eq!(r.pass, pass, "{what}");
}

#[test]
fn a_rate_sweep_is_the_file_loaded_at_each_rate() {
    let base = two_modes(2.1, 5.0, 1.0);
    let rates = [1.9, 2.0, 2.1];
    let s = sweep(&base, "rate_hz", &rates, &short(), &Unwatched).unwrap();
    assert_eq!(s.parameter, "rate_hz");
    assert_eq!(s.model_parameter, "omega");
    assert_eq!(s.points, ["jumpers", "sitting", "tip"]);
    for (i, &rate) in rates.iter().enumerate() {
        close("rate_hz", s.rows[i].rate_hz, rate, 1e-14);
        assert_eq!(s.rows[i].value, rate);
        row_is_the_reloaded_assessment(&s, i, &two_modes(rate, 5.0, 1.0), &format!("{rate} Hz"));
    }
    // The rate changes the answer (a sweep of the same value thrice would pass the above).
    assert_ne!(
        s.rows[0].points[0].max_rms_wb,
        s.rows[2].points[0].max_rms_wb
    );
    // Each occupied mode's resonances, four harmonics each.
    assert_eq!(s.resonances.len(), 8);
    // `jump_hz` is `rate_hz`, to the bit (NaN drop-outs compared as their JSON).
    let j = sweep(&base, "jump_hz", &rates, &short(), &Unwatched).unwrap();
    assert_eq!(
        serde_json::to_string(&j.rows).unwrap(),
        serde_json::to_string(&s.rows).unwrap()
    );
}

#[test]
fn a_groups_leg_and_actuator_sweep_is_the_file_loaded_with_them() {
    let base = two_modes(2.1, 5.0, 1.0);
    let f1 = base.si.reference_hz();
    // Group 2's leg: r_2 = f_2 / f_1.
    let r2 = [4.5 / f1, 4.75 / f1];
    let s = sweep(&base, "groups[2].r", &r2, &short(), &Unwatched).unwrap();
    assert_eq!(s.model_parameter, "groups[2].r");
    for (i, &r) in r2.iter().enumerate() {
        // Every value starts from the scenario's initial state as loaded (the static
        // equilibrium of the base's legs, as the one-mode sweep starts); the reloaded file's
        // default would be its own legs' equilibrium.
        let mut reloaded = two_modes(2.1, r * f1, 1.0);
        reloaded.initial = base.initial.clone();
        row_is_the_reloaded_assessment(&s, i, &reloaded, &format!("r2 {r}"));
    }
    // Group 1's actuator amplitude, body weights.
    let a1 = [0.9, 1.1];
    let s = sweep(&base, "groups[1].actuator_1", &a1, &short(), &Unwatched).unwrap();
    for (i, &a) in a1.iter().enumerate() {
        row_is_the_reloaded_assessment(&s, i, &two_modes(2.1, 5.0, a), &format!("a1 {a}"));
    }
}

#[test]
fn one_mode_on_the_crowd_engine_sweeps_as_the_one_mode_engine() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios/concert_jumping.toml");
    let sc = Scenario::load(&path).unwrap();
    // P1 at both rates on the one-mode engine (a long-period motion would let the two
    // engines' last-bit differences grow).
    let rates = [1.8, 1.9];
    let one =
        saltus::engineering::assess::sweep(&sc, "rate_hz", &rates, &short(), &Unwatched).unwrap();
    let crowd = sc.on_crowd_engine();
    let several = sweep(&crowd, "rate_hz", &rates, &short(), &Unwatched).unwrap();
    let point = several
        .rows
        .first()
        .and_then(|_| {
            let a = modes::assess(&crowd, &short(), &Unwatched).unwrap();
            a.points.iter().position(|p| p.mode_shape == [1.0])
        })
        .expect("a point of mode shape 1");
    for (r1, rm) in one.rows.iter().zip(&several.rows) {
        let what = format!("{} Hz", r1.value);
        assert_eq!(r1.value, rm.value);
        close(&format!("{what} rate"), rm.rate_hz, r1.rate_hz, 1e-14);
        vibration_close(&what, &rm.points[point], &r1.vibration, 1e-8);
        for (k, d1) in r1.dlfs.iter().enumerate() {
            for (n, (x, y)) in rm.dlfs[k].as_ref().unwrap().iter().zip(d1).enumerate() {
                close(&format!("{what} group {k} dlf {n}"), *x, *y, 1e-8);
            }
        }
        assert_eq!(rm.period, r1.regime.period, "{what}");
    }
    // The one-mode names of the structure hold on the crowd engine: its one mode's frequency
    // and damping, against the one-mode engine's sweep of the same names; `beta` and `zeta`
    // (non-dimensional) are the same sweeps.
    let f1 = sc.si.reference_hz();
    for (name, values, model_name, alias, scale) in [
        (
            "structure_hz",
            [5.6, 6.4],
            "modes[1].beta",
            "beta",
            1.0 / f1,
        ),
        (
            "structure_damping",
            [0.015, 0.03],
            "modes[1].zeta",
            "zeta",
            1.0,
        ),
    ] {
        let one =
            saltus::engineering::assess::sweep(&sc, name, &values, &short(), &Unwatched).unwrap();
        let several = sweep(&crowd, name, &values, &short(), &Unwatched).unwrap();
        assert_eq!(several.model_parameter, model_name);
        for (r1, rm) in one.rows.iter().zip(&several.rows) {
            let what = format!("{name} {}", r1.value);
            assert_eq!(rm.model_value, r1.model_value, "{what}");
            vibration_close(&what, &rm.points[point], &r1.vibration, 1e-8);
            assert_eq!(rm.period, r1.regime.period, "{what}");
        }
        let scaled: Vec<f64> = values.iter().map(|v| v * scale).collect();
        let by_alias = sweep(&crowd, alias, &scaled, &short(), &Unwatched).unwrap();
        for (a, b) in by_alias.rows.iter().zip(&several.rows) {
            vibration_close(alias, &a.points[point], &b.points[point], 1e-12);
        }
    }
}

#[test]
fn the_same_bytes_at_any_thread_count() {
    let base = two_modes(2.1, 5.0, 1.0);
    let rates = [1.8, 1.95, 2.1, 2.25];
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let s = sweep(&base, "rate_hz", &rates, &short(), &Unwatched).unwrap();
                (
                    serde_json::to_string(&s).unwrap(),
                    s.table().unwrap().to_csv(),
                )
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_structural_parameter_and_bad_values_are_refused_in_one_line() {
    let base = two_modes(2.1, 5.0, 1.0);
    for name in [
        "structure_hz",
        "structure_damping",
        "beta",
        "zeta",
        "mu",
        "groups[1].phi",
        "shaker_1",
        "nonsense",
    ] {
        let e = sweep(&base, name, &[1.0], &short(), &Unwatched)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("takes jump_hz, rate_hz, omega") && e.contains(name) && !e.contains('\n'),
            "{name}: {e}"
        );
    }
    // A value outside the model's domain, checked before any value is assessed.
    let e = sweep(&base, "groups[2].r", &[1.5, -1.0], &short(), &Unwatched)
        .unwrap_err()
        .to_string();
    assert!(e.contains("groups[2].r") && !e.contains('\n'), "{e}");
    let e = sweep(&base, "rate_hz", &[f64::NAN], &short(), &Unwatched)
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite"), "{e}");
    assert!(sweep(&base, "rate_hz", &[], &short(), &Unwatched).is_err());
}

#[test]
fn a_modes_frequency_and_damping_sweep_is_the_file_loaded_with_them() {
    let base = two_modes(2.1, 5.0, 1.0);
    let text = |from: &str, to: &str| {
        let t = TWO_MODES
            .replace("{RATE}", "2.1")
            .replace("{F2}", "5.0")
            .replace("{A1}", "1.0");
        assert_eq!(t.matches(from).count(), 1, "{from}");
        t.replace(from, to)
    };
    // Mode 1's natural frequency, Hz (`modes[1].beta = f / f_1`).
    let f = [3.3, 3.6];
    let s = sweep(&base, "modes[1].natural_hz", &f, &short(), &Unwatched).unwrap();
    assert_eq!(s.parameter, "modes[1].natural_hz");
    assert_eq!(s.model_parameter, "modes[1].beta");
    for (i, &v) in f.iter().enumerate() {
        assert_eq!(s.rows[i].model_value, v / base.si.reference_hz());
        // Every value starts from the scenario's initial state as loaded (the static deflection
        // of the base's modes, as the one-mode sweep of `structure_hz` starts); the reloaded
        // file's default would be its own modes' deflection.
        let mut reloaded = Scenario::parse(
            &text("natural_hz = 3.4", &format!("natural_hz = {v:?}")),
            "two.toml",
        )
        .unwrap();
        reloaded.initial = base.initial.clone();
        row_is_the_reloaded_assessment(&s, i, &reloaded, &format!("f1 {v}"));
    }
    assert_ne!(
        s.rows[0].points[0].max_rms_wb,
        s.rows[1].points[0].max_rms_wb
    );
    // Mode 2's damping ratio.
    let zeta = [0.01, 0.04];
    let s = sweep(&base, "modes[2].damping_ratio", &zeta, &short(), &Unwatched).unwrap();
    assert_eq!(s.model_parameter, "modes[2].zeta");
    for (i, &v) in zeta.iter().enumerate() {
        let mut reloaded = Scenario::parse(
            &text(
                "damping_ratio = 0.02\nmodal_mass_kg = 90000.0",
                &format!("damping_ratio = {v:?}\nmodal_mass_kg = 90000.0"),
            ),
            "two.toml",
        )
        .unwrap();
        reloaded.initial = base.initial.clone();
        row_is_the_reloaded_assessment(&s, i, &reloaded, &format!("zeta2 {v}"));
    }
    // A mode the scenario does not have, and values outside the domain: one line each, naming
    // the parameter, before any value is assessed.
    for (name, v, says) in [
        ("modes[3].natural_hz", 3.0, "modes 1..=2"),
        ("modes[1].natural_hz", -3.0, "> 0"),
        ("modes[2].damping_ratio", -0.1, ">= 0"),
    ] {
        let e = sweep(&base, name, &[3.4, v], &short(), &Unwatched)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(name) && e.contains(says) && !e.contains('\n'),
            "{name}: {e}"
        );
    }
}
