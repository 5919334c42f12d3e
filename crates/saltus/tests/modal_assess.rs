//! The assessment of several modes (`saltus::engineering::modes::assess`) against independent
//! oracles: a structure of one mode assessed on the crowd engine (several-mode form) against
//! the one-mode engine's assessment (two engines, one model: the DLFs, the rigid floor's, the
//! drop-out and the time histories agree to rounding); the DLFs' sum rule (the mean contact
//! force of a steady periodic motion is one body weight); each point's acceleration in the time
//! history as `sum_j psi_j w_j''` of the modes' columns; the checks once.

use saltus::engine::watch::Unwatched;
use saltus::engineering::assess::{AssessOptions, assess};
use saltus::engineering::modes;
use saltus::engineering::scenario::Scenario;

fn example(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name);
    Scenario::load(&path).unwrap()
}

fn short() -> AssessOptions {
    AssessOptions {
        duration_s: 8.0,
        lead_s: 2.0,
        ..AssessOptions::default()
    }
}

/// A one-mode structure written as `[[structure.modes]]` (one entry: the one-mode engine's
/// model), jumpers that leave the floor and a passive group.
const ONE_MODE_LIST: &str = r#"
title = "one mode as a list"
rate_hz = 2.2
[[structure.modes]]
natural_hz = 4.4
damping_ratio = 0.02
modal_mass_kg = 50000.0
[[groups]]
name = "jumpers"
people = 120
natural_hz = 3.0
damping_ratio = 0.1
mode_shape = 0.9
[[groups.actuator]]
n = 1
amplitude_bw = 2.0
[[groups]]
name = "sitting"
people = 60
natural_hz = 5.0
damping_ratio = 0.4
mode_shape = 0.5
[run]
transient = 60
"#;

/// `|a - b| <= tol max(1, |b|)`, element by element (NaN only against NaN).
fn close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if x.is_nan() || y.is_nan() {
            assert!(x.is_nan() && y.is_nan(), "{what}[{i}]: {x} vs {y}");
            continue;
        }
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}[{i}]: {x} vs {y} (difference {:.3e})",
            (x - y).abs()
        );
    }
}

#[test]
fn one_mode_on_the_crowd_engine_is_the_one_mode_assessment() {
    let cases = [
        ("grandstand.toml", example("grandstand.toml")),
        ("concert_jumping.toml", example("concert_jumping.toml")),
        (
            "one mode as a list",
            Scenario::parse(ONE_MODE_LIST, "list.toml").unwrap(),
        ),
    ];
    let opts = short();
    for (name, sc) in cases {
        assert!(
            sc.modes.is_none(),
            "{name}: one mode is the one-mode engine's"
        );
        let one = assess(&sc, &opts, &Unwatched).unwrap();
        let several = modes::assess(&sc.on_crowd_engine(), &opts, &Unwatched).unwrap();
        assert_eq!(several.modes.empty.len(), 1, "{name}");
        assert_eq!(several.period, one.regime.period, "{name}");
        let mut jumps = false;
        for (k, (g1, gm)) in one.groups.iter().zip(&several.groups).enumerate() {
            let what = format!("{name} group {}", k + 1);
            close(
                &format!("{what} dlfs"),
                gm.dlfs.as_ref().unwrap(),
                &g1.dlfs,
                1e-8,
            );
            close(
                &format!("{what} rigid dlfs"),
                gm.rigid_dlfs.as_ref().unwrap(),
                &g1.rigid_dlfs,
                1e-12,
            );
            close(
                &format!("{what} drop-out"),
                gm.drop_out.as_ref().unwrap(),
                &g1.drop_out,
                1e-8,
            );
            close(&format!("{what} f_min"), &[gm.f_min], &[g1.f_min], 1e-8);
            close(
                &format!("{what} contact ratio"),
                &[gm.contact_ratio],
                &[g1.contact_ratio],
                1e-8,
            );
            close(
                &format!("{what} flight time"),
                &[gm.flight_time_s],
                &[g1.flight_time_s],
                1e-8,
            );
            jumps |= g1.contact_ratio < 1.0;
        }
        if name != "grandstand.toml" {
            assert!(jumps, "{name}: nobody leaves the floor");
        }
        // The time histories: the one mode's displacement, acceleration and crowd force, on
        // the same grid.
        let (h1, hm) = (&one.histories, &several.histories);
        close(&format!("{name} t_s"), &hm.t_s, &h1.t_s, 1e-12);
        let scale = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let rel = |what: &str, a: &[f64], b: &[f64]| {
            let s = scale(b);
            let a: Vec<f64> = a.iter().map(|x| x / s).collect();
            let b: Vec<f64> = b.iter().map(|x| x / s).collect();
            close(what, &a, &b, 1e-8);
        };
        rel(
            &format!("{name} w_dyn_mm"),
            &hm.displacement_mm[0],
            &h1.displacement_mm,
        );
        rel(
            &format!("{name} wddot_m_s2"),
            &hm.mode_acceleration[0],
            &h1.acceleration,
        );
        let force: Vec<f64> = h1.crowd_force_kn.iter().map(|f| -1e3 * f).collect();
        rel(
            &format!("{name} crowd_force_n"),
            &hm.crowd_force_n[0],
            &force,
        );
        // The structure's own point (mode shape 1, where a group of mode shape 1 stands) is
        // the one mode's acceleration and its running RMS.
        if let Some(i) = several.points.iter().position(|p| p.mode_shape == [1.0]) {
            rel(
                &format!("{name} acc"),
                &hm.acceleration[i],
                &h1.acceleration,
            );
            rel(&format!("{name} rms"), &hm.rms_wb[i], &h1.rms_wb);
        }
    }
}

#[test]
fn the_mean_contact_force_of_a_periodic_window_is_one_body_weight() {
    for name in ["two_mode_tier.toml", "two_mode_crosscheck.toml"] {
        let sc = example(name);
        let a = modes::assess(&sc, &short(), &Unwatched).unwrap();
        assert!(
            a.period > 0,
            "{name}: the window is periodic ({})",
            a.regime
        );
        for g in &a.groups {
            let f_mean = g.f_mean.unwrap();
            assert!(
                (f_mean + 1.0).abs() <= 1e-9,
                "{name} {}: mean contact force {f_mean} bw",
                g.name
            );
            let (on, rigid) = (g.dlfs.as_ref().unwrap(), g.rigid_dlfs.as_ref().unwrap());
            assert_eq!(on.len(), 3);
            for (n, d) in g.drop_out.as_ref().unwrap().iter().enumerate() {
                if rigid[n] > 1e-9 {
                    assert_eq!(*d, on[n] / rigid[n]);
                } else {
                    assert!(d.is_nan());
                }
            }
        }
    }
}

#[test]
fn a_points_acceleration_is_the_sum_of_the_modes() {
    // The filters' default lead-in of 10 s: the trailing running RMS at the window's start
    // (over the lead-in's last second) has then settled, and its largest is the window's.
    let opts = AssessOptions {
        duration_s: 8.0,
        ..AssessOptions::default()
    };
    let a = modes::assess(&example("two_mode_tier.toml"), &opts, &Unwatched).unwrap();
    let t = a.history_table().unwrap();
    let col = |name: &str| match &t.column(name).unwrap_or_else(|| panic!("{name}")).values {
        saltus::table::Values::F64(v) => v.clone(),
        _ => panic!("{name} is not a column of numbers"),
    };
    let m = a.modes.empty.len();
    let modes: Vec<Vec<f64>> = (1..=m).map(|j| col(&format!("w{j}ddot_m_s2"))).collect();
    assert_eq!(a.points.len(), 3);
    for (i, p) in a.points.iter().enumerate() {
        let acc = col(&format!("acc{}_m_s2", i + 1));
        let scale = acc.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
        for (n, x) in acc.iter().enumerate() {
            let sum: f64 = (0..m).map(|j| p.mode_shape[j] * modes[j][n]).sum();
            assert!(
                (x - sum).abs() <= 1e-12 * scale,
                "{} sample {n}: {x} vs {sum}",
                p.name
            );
        }
        // Its largest running RMS is the point's.
        let rms = col(&format!("acc{}_wb_rms1s_m_s2", i + 1));
        let max = rms.iter().fold(0.0_f64, |s, x| s.max(*x));
        assert!(
            (max - p.vibration.max_rms_wb).abs() <= 1e-9 * max,
            "{}: {max} vs {}",
            p.name,
            p.vibration.max_rms_wb
        );
    }
    assert_eq!(t.rows(), a.histories.t_s.len());
    assert_eq!(
        t.rows() as u64,
        a.periods * (a.period_s / a.dt_s).round() as u64
    );
}

#[test]
fn the_checks_are_listed_once() {
    let a = modes::assess(&example("two_mode_tier.toml"), &short(), &Unwatched).unwrap();
    let limits = &a.options.limits;
    let point_wise = limits.iter().filter(|l| l.quantity.point_wise()).count();
    assert_eq!(
        a.checks.len(),
        a.points.len() * point_wise + limits.len() - point_wise
    );
    for c in &a.checks {
        let once = a
            .checks
            .iter()
            .filter(|d| d.check.limit.key == c.check.limit.key);
        match &c.point {
            Some(p) => {
                let pt = a.points.iter().find(|q| &q.name == p).unwrap();
                let same = pt.checks.iter().find(|d| d.limit.key == c.check.limit.key);
                assert_eq!(same, Some(&c.check));
            }
            None => assert_eq!(once.count(), 1, "{}", c.check.limit.key),
        }
    }
    let hz = a
        .checks
        .iter()
        .find(|c| c.check.limit.key == "structure_hz")
        .unwrap();
    let lowest = a
        .modes
        .empty
        .iter()
        .map(|e| e.natural_hz)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(hz.check.value, lowest);
    let f = a
        .checks
        .iter()
        .find(|c| c.check.limit.key == "f_min")
        .unwrap();
    let f_min = a
        .groups
        .iter()
        .map(|g| g.f_min)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(f.check.value, f_min);
    assert_eq!(a.pass, a.checks.iter().all(|c| c.check.pass));
    let report = a.markdown(Some("time_history.svg"));
    assert_eq!(report.matches("**Verdict:**").count(), 1);
    assert_eq!(report.matches("## Checks").count(), 1);
    assert!(!report.contains("does not report DLFs"));
    assert!(report.contains("DLFs on a rigid floor"));
    assert!(report.contains("](time_history.svg)"));
}

#[test]
fn without_a_common_period_there_are_no_dlfs_and_the_report_says_so() {
    let sc = example("two_beats.toml").on_crowd_engine();
    assert!(sc.common_period().is_none());
    let a = modes::assess(&sc, &short(), &Unwatched).unwrap();
    for g in &a.groups {
        assert!(g.dlfs.is_none() && g.rigid_dlfs.is_none() && g.drop_out.is_none());
    }
    let report = a.markdown(None);
    let lines: Vec<&str> = report
        .lines()
        .filter(|l| l.contains("DLF") && l.contains("no common period"))
        .collect();
    assert_eq!(lines.len(), 1, "{report}");
    assert!(!a.histories.t_s.is_empty());
}
