//! Sweeps of the paper's model: transitions, period labels, determinism, bad ranges, the
//! Lyapunov classification. (Their figures and the reproduce report: the crate saltus-report.)

use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::sweep::{Direction, Regime, SweepConfig, SweepParam, sweep};

/// The paper's sweep in eta at gamma = 0.1, Omega = 0.9.
fn eta_sweep(from: f64, to: f64, steps: usize, direction: Direction) -> SweepConfig {
    let base = Params::new(0.1, 0.9, 1.0).unwrap();
    SweepConfig::paper(SweepParam::Eta, base, (from, to, steps), direction)
}

#[test]
fn the_bobbing_to_jumping_transition_brackets_the_exact_grazing_value() {
    let s = sweep(&eta_sweep(0.30, 0.34, 41, Direction::Up), &|| {}).unwrap();
    let t = s
        .transitions
        .iter()
        .find(|t| t.from == "bobbing")
        .expect("a transition out of bobbing");
    let g = grazing_eta(0.9, 0.1).unwrap();
    assert!(t.between[0] <= g && g <= t.between[1], "{t:?} vs {g}");
    assert!(t.between[1] - t.between[0] <= 0.001 + 1e-12);
}

#[test]
fn period_labels_in_the_p2_and_p4_windows() {
    // Between the doublings at 1.583 and 1.942 (exact, from the multipliers) the motion is P2;
    // between 1.942 and 1.989 it is P4, and again in the window around 2.3.
    for (from, to, n) in [(1.65, 1.85, 2), (1.955, 1.975, 4), (2.29, 2.31, 4)] {
        let s = sweep(&eta_sweep(from, to, 11, Direction::Up), &|| {}).unwrap();
        for p in &s.up {
            assert_eq!(p.regime, Regime::Periodic(n), "eta {}", p.value);
        }
    }
}

#[test]
fn both_directions_give_the_same_bytes_at_any_thread_count() {
    let config = eta_sweep(2.3, 2.5, 21, Direction::Both);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let a = one.install(|| sweep(&config, &|| {}).unwrap());
    let b = sweep(&config, &|| {}).unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(a.up.len(), 21);
    assert_eq!(a.down.len(), 21);
    assert!(a.down.windows(2).all(|w| w[0].value > w[1].value));
}

#[test]
fn bad_sweep_ranges_are_rejected() {
    for (from, to, steps) in [
        (1.0, 0.5, 10),
        (0.0, 1.0, 0),
        (0.0, 1.0, 1),
        (f64::NAN, 1.0, 10),
        (0.0, f64::INFINITY, 10),
        (-1.0, 1.0, 10),
    ] {
        assert!(
            sweep(&eta_sweep(from, to, steps, Direction::Up), &|| {}).is_err(),
            "{from} {to} {steps}"
        );
    }
}

#[test]
fn sweeps_use_the_lyapunov_classification() {
    // In the chaotic bands (where a 20 000-period run finds a positive exponent, see
    // chaos_and_maps) a sweep with enough kept periods labels the values chaotic.
    for (from, to) in [(2.2, 2.201), (2.9, 2.901)] {
        let mut config = eta_sweep(from, to, 2, Direction::Up);
        config.keep = 2000;
        let s = sweep(&config, &|| {}).unwrap();
        for p in &s.up {
            assert!(p.lambda1 > 0.0, "eta {}: {}", p.value, p.lambda1);
            assert_eq!(p.regime, Regime::Chaotic, "eta {}", p.value);
        }
    }
    let s = sweep(&eta_sweep(1.7, 1.8, 3, Direction::Up), &|| {}).unwrap();
    assert!(
        s.up.iter()
            .all(|p| p.lambda1 < 0.0 && p.regime == Regime::Periodic(2))
    );
}

#[test]
fn the_sidecar_names_the_range_as_the_conventions_do() {
    // docs/conventions.md: a range is `start`, `stop`; kept periods `periods`; the automatic
    // transient's cap `transient_cap` (null: fixed), as a scenario's sweep records them.
    let cfg = eta_sweep(0.0, 3.0, 4, Direction::Up);
    let meta = saltus::models::jumper_floor::sweep::metadata(&cfg, None);
    let config = &meta.iter().find(|(k, _)| k == "saltus.config").unwrap().1;
    let v: serde_json::Value = serde_json::from_str(config).unwrap();
    for key in ["start", "stop", "periods", "transient_cap"] {
        assert!(v.get(key).is_some(), "{key} missing from {config}");
    }
    for key in ["from", "to", "keep", "auto_transient"] {
        assert!(v.get(key).is_none(), "{key} still in {config}");
    }
    // A sidecar of an earlier version (`from`, `to`, `keep`) still reads as the same sweep.
    let old = config
        .replace("\"start\"", "\"from\"")
        .replace("\"stop\"", "\"to\"")
        .replace("\"periods\"", "\"keep\"");
    let back: SweepConfig = serde_json::from_str(&old).unwrap();
    assert_eq!(back, cfg);
}
