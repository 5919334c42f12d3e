//! `saltus::engineering::assess` against independent oracles: the occupied structure's modes against the
//! oracle's characteristic polynomial, the steady response to a shaker against the oracle's
//! closed-form frequency response (peak, 1-s running RMS, VDV, the `Wb` gain), a calibrated
//! jumper against its calibration, and the sweep's determinism across thread counts.

use crate::support::coupled_oracle::{all_contact_steady, occupied_modes};
use saltus::engine::watch::Unwatched;
use saltus::engineering::assess::{AssessOptions, Check, Limit, Quantity, assess, modes, sweep};
use saltus::engineering::scenario::Scenario;
use saltus::engineering::vibration::{Weighting, digital_gain};

fn parse(text: &str) -> Scenario {
    Scenario::parse(text, "test.toml").unwrap()
}

const THREE_GROUPS: &str = r#"
rate_hz = 2.0
[structure]
natural_hz = 4.5
damping_ratio = 0.015
modal_mass_kg = 40000.0
[[groups]]
people = 120
natural_hz = 3.0
damping_ratio = 0.1
[[groups]]
people = 80
mass_kg = 70.0
natural_hz = 5.5
damping_ratio = 0.35
mode_shape = 0.7
[[groups]]
people = 30
mass_kg = 90.0
natural_hz = 2.4
damping_ratio = 0.2
mode_shape = -0.4
"#;

#[test]
fn assess_occupied_modes_match_an_independent_eigen_solve() {
    let sc = parse(THREE_GROUPS);
    let f1 = sc.si.reference_hz();
    let m = modes(&sc.params, f1, sc.si.modal_mass_kg).unwrap();
    let oracle = occupied_modes(&sc.params);
    assert_eq!(m.occupied.len(), oracle.len(), "{m:?}\n{oracle:?}");
    let mut worst: f64 = 0.0;
    for (e, o) in m.occupied.iter().zip(&oracle) {
        worst = worst
            .max((e.natural_hz / f1 - o.0).abs() / o.0)
            .max((e.damping_ratio - o.1).abs());
    }
    eprintln!("occupied modes: worst difference from the oracle {worst:.2e}");
    assert!(worst <= 1e-9, "{m:?}\n{oracle:?}");
    // The empty structure is the scenario's, exactly; the structure's mode is the one that
    // moves the structure most, and its share is a fraction.
    assert_eq!(m.empty.natural_hz, 4.5 * (f1 / 3.0) * (3.0 / f1));
    assert!((m.empty.natural_hz - 4.5).abs() < 1e-12);
    let s = &m.occupied[m.structure_mode];
    assert!(
        m.occupied
            .iter()
            .all(|o| o.structure_share <= s.structure_share)
    );
    assert!(s.structure_share > 0.0 && s.structure_share <= 1.0);
    // The added mass is defined by the frequency shift.
    let back = 4.5 * (sc.si.modal_mass_kg / (sc.si.modal_mass_kg + m.added_mass_kg)).sqrt();
    assert!((back - s.natural_hz).abs() < 1e-9 * s.natural_hz);
}

#[test]
fn assess_modes_of_a_vanishing_crowd_are_the_empty_structure() {
    let sc = parse(
        r#"
rate_hz = 2.0
[structure]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 1.0e9
[[groups]]
people = 1
natural_hz = 3.0
damping_ratio = 0.1
"#,
    );
    let m = modes(&sc.params, 3.0, 1e9).unwrap();
    let s = &m.occupied[m.structure_mode];
    assert!((s.natural_hz - 4.0).abs() < 1e-6, "{s:?}");
    assert!((s.damping_ratio - 0.02).abs() < 1e-6, "{s:?}");
    assert!(s.structure_share > 1.0 - 1e-6);
}

/// A passive group on a structure driven by a shaker at the beat: everybody stays in contact,
/// so the steady response is the linear system's, in closed form (the oracle's Gaussian
/// elimination of the complex frequency response).
const SHAKEN: &str = r#"
title = "shaker test"
rate_hz = 2.0
[structure]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 20000.0
[[structure.shaker]]
n = 1
amplitude_n = 3000.0
[[groups]]
people = 50
natural_hz = 5.0
damping_ratio = 0.4
[run]
transient = 200
"#;

#[test]
fn assess_steady_shaker_response_is_the_closed_form() {
    let sc = parse(SHAKEN);
    let opts = AssessOptions::default();
    let a = assess(&sc, &opts, &Unwatched).unwrap();
    assert_eq!(a.regime.label, "bobbing");
    // The oracle's w(tau) over one period, on a fine grid: amplitude and mean of w.
    let p = &sc.params;
    let t = 2.0 * std::f64::consts::PI / p.omega;
    let n = 20000;
    let kk = p.groups.len();
    let w: Vec<f64> = (0..n)
        .map(|i| all_contact_steady(p, t * i as f64 / n as f64)[2 * kk])
        .collect();
    let (lo, hi) = w
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let amp_w = 0.5 * (hi - lo);
    // A single harmonic: |w''| = Omega^2 |w|, in g; displacement in y_s.
    let accel = sc.si.g * p.omega * p.omega * amp_w;
    let disp_mm = 1e3 * sc.si.y_s * amp_w;
    let v = &a.vibration;
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    eprintln!(
        "shaker: peak {} vs {accel}, rms {} vs {}, disp {} vs {disp_mm}",
        v.peak_acceleration,
        v.max_rms,
        accel / 2f64.sqrt(),
        v.peak_displacement_mm
    );
    // Sampled at 1000 Hz (500 samples a period): the sampled peak is within 1 - cos(pi/500).
    assert!(rel(v.peak_acceleration, accel) < 3e-5, "peak");
    // A whole number of periods in every 1-s window: exactly A / sqrt 2, and so is the RMS.
    assert!(rel(v.max_rms, accel / 2f64.sqrt()) < 1e-7, "max rms");
    // The whole record's trapezoidal RMS spans one step less than whole periods: within 1/N.
    let samples = (a.periods * 500) as f64;
    assert!(rel(v.rms, accel / 2f64.sqrt()) < 1.0 / samples, "rms");
    // VDV of a sine over T: A (3T/8)^(1/4).
    let vdv = accel * (3.0 * 60.0 / 8.0f64).powf(0.25);
    assert!(rel(v.vdv, vdv) < 1.0 / samples, "vdv {} vs {vdv}", v.vdv);
    // Weighted: the digital filter's gain at the beat, the filters settled in the lead-in.
    let gain = digital_gain(Weighting::Wb, 2.0, a.dt_s).unwrap();
    assert!(
        rel(v.max_rms_wb, gain * accel / 2f64.sqrt()) < 1e-5,
        "Wb rms {} vs {}",
        v.max_rms_wb,
        gain * accel / 2f64.sqrt()
    );
    let gain_k = digital_gain(Weighting::Wk, 2.0, a.dt_s).unwrap();
    assert!(rel(v.max_rms_wk, gain_k * accel / 2f64.sqrt()) < 1e-5, "Wk");
    assert!(rel(v.peak_displacement_mm, disp_mm) < 3e-5, "displacement");
    assert!(rel(v.peak_acceleration_percent_g, 100.0 * accel / sc.si.g) < 3e-5);
    // The histories span the window, with the running RMS settled at the same value.
    let h = &a.histories;
    // `t_s` counts from `tau = 0` (docs/conventions.md): the window starts after the transient.
    let t0 = a.transient_periods as f64 * a.period_s;
    assert_eq!(h.t_s.len(), (a.periods * 500) as usize);
    assert!((h.t_s[0] - t0).abs() < 1e-9, "{} vs {t0}", h.t_s[0]);
    assert!((h.t_s[h.t_s.len() - 1] - (t0 + 60.0 - a.dt_s)).abs() < 1e-9);
    assert!(
        (t0..=t0 + 60.0).contains(&v.max_rms_time_s),
        "{}",
        v.max_rms_time_s
    );
    let last = h.rms_wb[h.rms_wb.len() - 1];
    assert!(rel(last, gain * accel / 2f64.sqrt()) < 1e-5);
    // The passive people never leave the floor: contact ratio 1, no DLF to drop out (the
    // rigid-floor twin stands still).
    let g = &a.groups[0];
    assert!((g.contact_ratio - 1.0).abs() < 1e-12, "{}", g.contact_ratio);
    assert!(g.drop_out.iter().all(|d| d.is_nan()), "{:?}", g.drop_out);
}

#[test]
fn assess_checks_have_the_margin_of_their_bound() {
    let upper = Limit {
        key: "x".into(),
        quantity: Quantity::PeakAccelerationPercentG,
        value: 5.0,
        meaning: String::new(),
        source: String::new(),
    };
    let c = Check::new(&upper, 4.0);
    assert!(c.pass && (c.margin - 0.2).abs() < 1e-15);
    let c = Check::new(&upper, 6.0);
    assert!(!c.pass && (c.margin + 0.2).abs() < 1e-15);
    let lower = Limit {
        quantity: Quantity::EmptyFrequencyHz,
        ..upper
    };
    let c = Check::new(&lower, 4.2);
    assert!(!c.pass && (c.margin + 0.16).abs() < 1e-12);
    let mut limits = Limit::defaults();
    Limit::set(&mut limits, "rms_1s_wb", 0.74).unwrap();
    assert_eq!(limits[0].value, 0.74);
    let e = Limit::set(&mut limits, "rms_1s", 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rms_1s") && e.contains("rms_1s_wb"), "{e}");
    let e = Limit::set(&mut limits, "empty_hz", -1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty_hz"), "{e}");
}

#[test]
fn assess_rejects_bad_options_naming_them() {
    let sc = parse(SHAKEN);
    for (opts, key) in [
        (
            AssessOptions {
                duration_s: 0.0,
                ..Default::default()
            },
            "duration_s",
        ),
        (
            AssessOptions {
                sample_rate_hz: 100.0,
                ..Default::default()
            },
            "sample_rate_hz",
        ),
        (
            AssessOptions {
                rms_window_s: f64::NAN,
                ..Default::default()
            },
            "rms_window_s",
        ),
        (
            AssessOptions {
                duration_s: 0.5,
                ..Default::default()
            },
            "rms_window_s",
        ),
    ] {
        let e = assess(&sc, &opts, &Unwatched).unwrap_err().to_string();
        assert!(e.contains(key), "{key}: {e}");
        assert!(!e.contains('\n'));
    }
}

const CALIBRATED: &str = r#"
rate_hz = 2.0
[structure]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 1.0e9
[[groups]]
people = 1
natural_hz = 3.0
damping_ratio = 0.1
jump = { contact_ratio = 0.3333333333333333 }
"#;

#[test]
fn assess_jump_named_by_its_contact_ratio_is_calibrated_on_load() {
    let sc = parse(CALIBRATED);
    let cal = sc.input.groups[0].jump.as_ref().expect("calibrated");
    assert_eq!(cal.key, "contact_ratio");
    assert!(cal.error.abs() < 1e-9, "{cal:?}");
    // The calibration is that of `jumping::calibrate` for this person and rate.
    let direct = saltus::engineering::jumping::calibrate(
        &saltus::engineering::jumping::Target::ContactRatio(1.0 / 3.0),
        (1.0, 0.1),
        2.0 / 3.0,
    )
    .unwrap();
    assert_eq!(sc.params.groups[0].actuator[0].amplitude, direct.amplitude);
    assert_eq!(sc.input.groups[0].actuator.len(), 1);
    // On a structure a billion times heavier than the person, the simulated jump is the
    // rigid-floor one: the assessment's simulated contact ratio and DLFs are the calibration's
    // (found by Newton on the periodic orbit), and nothing drops out.
    let a = assess(
        &sc,
        &AssessOptions {
            duration_s: 10.0,
            ..Default::default()
        },
        &Unwatched,
    )
    .unwrap();
    let g = &a.groups[0];
    assert_eq!(a.regime.label, "P1");
    assert!(
        (g.contact_ratio - 1.0 / 3.0).abs() < 1e-7,
        "{}",
        g.contact_ratio
    );
    for (on, c) in g.dlfs.iter().zip(&cal.dlfs) {
        assert!((on - c).abs() < 1e-6, "{:?} vs {:?}", g.dlfs, cal.dlfs);
    }
    for (r, c) in g.rigid_dlfs.iter().zip(&cal.dlfs) {
        assert!((r - c).abs() < 1e-6, "{:?} vs {:?}", g.rigid_dlfs, cal.dlfs);
    }
    for d in &g.drop_out {
        assert!((d - 1.0).abs() < 1e-5, "{:?}", g.drop_out);
    }
    // The half-sine of the same contact ratio is the guidance's idealisation: the model's
    // first DLF is near its 1.8 (a soft leg rounds the pulse).
    assert!((g.dlfs[0] - 1.8).abs() < 0.05, "{:?}", g.dlfs);
}

#[test]
fn scenario_jump_errors_name_the_key_and_line() {
    let cases = [
        (
            CALIBRATED.replace("0.3333333333333333", "1.5"),
            "groups[1].jump.contact_ratio",
        ),
        (
            CALIBRATED.replace(
                "jump = { contact_ratio = 0.3333333333333333 }",
                "jump = { contact_ratio = 0.3, jump_height_m = 0.1 }",
            ),
            "exactly one of",
        ),
        (
            CALIBRATED.replace(
                "jump = { contact_ratio = 0.3333333333333333 }",
                "jump = { contact_ratio = 0.3 }\n[[groups.actuator]]\nn = 1\namplitude_bw = 1.0",
            ),
            "not both",
        ),
        (
            CALIBRATED.replace("contact_ratio = 0.3333333333333333", "contact = 0.3"),
            "contact",
        ),
        (
            CALIBRATED.replace("contact_ratio = 0.3333333333333333", "jump_height_m = -0.1"),
            "groups[1].jump.jump_height_m",
        ),
        (
            CALIBRATED.replace("contact_ratio = 0.3333333333333333", "dlfs = [1.8, -1.0]"),
            "groups[1].jump.dlfs",
        ),
        (
            CALIBRATED.replace("contact_ratio = 0.3333333333333333", "contact_ratio = 0.5"),
            "cannot be calibrated",
        ),
    ];
    for (text, needle) in cases {
        let e = Scenario::parse(&text, "test.toml").unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
        assert!(e.contains("line"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

#[test]
fn assess_sweep_is_the_same_at_any_thread_count_and_equals_single_assessments() {
    let sc = parse(
        SHAKEN
            .replace("amplitude_n = 3000.0", "amplitude_n = 1500.0")
            .as_str(),
    );
    let opts = AssessOptions {
        duration_s: 5.0,
        ..Default::default()
    };
    let values = [1.8, 1.95, 2.1, 2.25];
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let count = std::sync::atomic::AtomicUsize::new(0);
        let s = pool
            .install(|| {
                sweep(&sc, "jump_hz", &values, &opts, &|| {
                    count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                })
            })
            .unwrap();
        assert_eq!(count.into_inner(), values.len());
        serde_json::to_string(&s).unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    // Row k is the assessment of the scenario at that rate.
    let s: serde_json::Value = serde_json::from_str(&one).unwrap();
    let sys = sc.model().unwrap();
    use saltus::engine::system::Hybrid as _;
    let (name, x) = sc.model_parameter("jump_hz", 2.1).unwrap();
    let a = saltus::engineering::assess::assess_model(
        &sc,
        &sys.with(&name, x).unwrap(),
        &opts,
        false,
        &Unwatched,
    )
    .unwrap();
    let row = &s["points"][2];
    assert_eq!(row["si_value"].as_f64().unwrap(), 2.1);
    assert_eq!(row["value"].as_f64().unwrap(), x);
    assert_eq!(
        row["vibration"]["wddot_wb_rms1s_max_m_s2"]
            .as_f64()
            .unwrap(),
        a.vibration.max_rms_wb
    );
    assert!((row["rate_hz"].as_f64().unwrap() - 2.1).abs() < 1e-12);
    // Unknown parameters are refused by name.
    let e = sweep(&sc, "jump_rate", &values, &opts, &|| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("jump_rate"), "{e}");
}
