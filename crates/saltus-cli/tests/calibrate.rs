//! `saltus calibrate`: the actuator for a target jump on a rigid floor.

use crate::util::saltus;
use serde_json::Value;

/// Normal jumping (contact ratio 1/3) at 2 Hz: the achieved contact ratio is the target, the
/// mean force one body weight, and the DLFs close to those of a half-sine pulse of the same
/// contact ratio (1.8, 9/7, 2/3: the model's pulse is not exactly a half-sine).
#[test]
fn calibrates_normal_jumping() {
    let out = saltus()
        .args([
            "calibrate",
            "--rate-hz",
            "2",
            "--contact-ratio",
            "0.3333333333333333",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["contact_ratio"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-9);
    // The mean contact force over a period is one body weight downward (the impulse balances
    // gravity): f_mean = -1, and the hardest landing is compression, f_min < -1.
    assert!((v["f_mean"].as_f64().unwrap() + 1.0).abs() < 1e-9);
    assert!(v["f_min"].as_f64().unwrap() < -1.0);
    let d: Vec<f64> = v["dlfs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for (r, half_sine) in d.iter().zip([1.8, 9.0 / 7.0, 2.0 / 3.0]) {
        assert!((r - half_sine).abs() < 0.02, "{d:?}");
    }
    assert!(v["actuator_bw"].as_f64().unwrap() > 1.0);
}

/// A target outside its range and two targets at once are refused with one line.
#[test]
fn refuses_bad_targets() {
    for args in [
        vec!["calibrate", "--rate-hz", "2", "--contact-ratio", "1.5"],
        vec![
            "calibrate",
            "--rate-hz",
            "2",
            "--contact-ratio",
            "0.3",
            "--jump-height-mm",
            "50",
        ],
        vec!["calibrate", "--rate-hz", "0", "--contact-ratio", "0.3"],
    ] {
        let out = saltus().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

/// Issue #23: impossible DLF targets and a jump height out of reach fail with one line (a jump
/// height in mm, as given); the example of `saltus calibrate --help` runs.
#[test]
fn refuses_unreachable_targets_in_the_users_units() {
    crate::util::one_line_error(
        &["calibrate", "--rate-hz", "2", "--dlfs", "10,0,10"],
        "tolerance",
    );
    crate::util::one_line_error(
        &["calibrate", "--rate-hz", "2", "--dlfs", "1e308"],
        "tolerance",
    );
    crate::util::one_line_error(
        &["calibrate", "--rate-hz", "2", "--jump-height-mm", "2500"],
        "jump_height = 2500.00 mm",
    );
    crate::util::one_line_error(
        &["calibrate", "--rate-hz", "2", "--contact-ratio", "0.3333"],
        "period doubling",
    );
    let out = saltus()
        .args(["calibrate", "--rate-hz", "2", "--contact-ratio", "0.34"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
