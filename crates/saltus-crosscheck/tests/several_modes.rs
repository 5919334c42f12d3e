//! saltus's several-mode scenarios (`[[structure.modes]]`, run on the series engine by
//! `saltus::engineering::modes::simulate`) against the independent diffsol oracle of
//! `saltus_crosscheck::modes`, which shares no code with saltus: the stroboscopic points and the
//! event sequence over 50 periods of a non-chaotic two-mode case, and the acceleration at each
//! zone and point, `sum_j psi_j w_j''`, computed from the oracle's states.
//!
//! Run with `cargo test -p saltus-crosscheck --release --test tests several_modes`.

use crate::common::oracle_model;
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use saltus_crosscheck::modes::{TIGHT, sample, stroboscopic};
use std::path::Path;

fn scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios/two_mode_crosscheck.toml");
    Scenario::load(&path).unwrap()
}

#[test]
fn the_scenario_is_the_oracle_case() {
    // The scenario's SI values give the oracle's periodic_two_mode_case to rounding.
    let sc = scenario();
    let ours = oracle_model(&sc);
    let (case, period) = saltus_crosscheck::modes::periodic_two_mode_case();
    assert!((sc.common_period().unwrap() - period).abs() < 1e-12);
    for (a, b) in ours.people.iter().zip(&case.people) {
        assert!((a.mass - b.mass).abs() < 1e-15 && (a.r - b.r).abs() < 1e-15);
        assert_eq!(a.phi, b.phi);
    }
    for (a, b) in ours.modes.iter().zip(&case.modes) {
        assert!((a.beta - b.beta).abs() < 1e-15 && (a.rho - b.rho).abs() < 1e-15);
        assert!((a.shaker[0].amplitude - b.shaker[0].amplitude).abs() < 1e-15);
    }
}

/// saltus's run of `sc` (its `[run]` settings) against the oracle's: the kept stroboscopic
/// points within 1e-9 relative and the same event sequence (the same people switching the same
/// way in the same order, at times within 1e-9). Returns saltus's run.
fn agrees_with_the_oracle(sc: &Scenario, what: &str) -> saltus::analysis::simulate::HybridRun {
    let config = sc.run.config();
    let r = saltus::engineering::modes::simulate(sc, &config, &Unwatched).unwrap();
    let model = oracle_model(sc);
    let period = sc.common_period().unwrap();
    let total = (config.transient + config.periods) as usize;
    let o = stroboscopic(&model, &sc.initial, 0.0, period, total, TIGHT).unwrap();
    let kept = &o.points[config.transient as usize..];
    assert_eq!(r.poincare.len(), config.periods as usize);
    let mut worst = 0.0f64;
    for (a, b) in r.poincare.iter().zip(kept) {
        for (x, y) in a.iter().zip(b) {
            worst = worst.max((x - y).abs() / y.abs().max(1.0));
        }
    }
    eprintln!("{what}: worst stroboscopic difference {worst:.3e}");
    assert!(worst < 1e-9, "stroboscopic points differ by {worst:e}");
    let t0 = config.transient as f64 * period;
    let oracle_events: Vec<&(f64, usize, bool)> = o.events.iter().filter(|e| e.0 > t0).collect();
    assert_eq!(r.events.len(), oracle_events.len());
    let mut worst_t = 0.0f64;
    for (a, b) in r.events.iter().zip(&oracle_events) {
        assert_eq!(a.group, b.1);
        assert_eq!(a.kind == saltus::engine::events::EventKind::TakeOff, b.2);
        worst_t = worst_t.max((a.tau - b.0).abs());
    }
    eprintln!(
        "{what}: {} events, worst time difference {worst_t:.3e}",
        r.events.len()
    );
    assert!(worst_t < 1e-9);
    r
}

#[test]
fn two_modes_agree_with_the_oracle_over_50_periods() {
    let sc = scenario();
    assert_eq!(sc.run.config().periods, 50);
    let r = agrees_with_the_oracle(&sc, "two modes");
    // Non-chaotic and jumping: each group takes off once a period.
    assert_eq!(r.summary.regime, "P1");
    assert!(
        r.summary
            .groups
            .iter()
            .all(|g| g.take_offs_per_period == 1.0)
    );
}

#[test]
fn zone_and_point_accelerations_are_the_oracles_sum_of_psi_w_ddot() {
    let sc = scenario();
    let mut config = sc.run.config();
    config.transient = 20;
    config.periods = 5;
    config.samples_per_period = 64;
    let r = saltus::engineering::modes::simulate(&sc, &config, &Unwatched).unwrap();
    let ms = sc.modes.as_ref().unwrap();
    let m = ms.mode_count();
    let times: Vec<f64> = r.samples.iter().map(|s| s.tau).collect();
    let o = sample(&oracle_model(&sc), &sc.initial, 0.0, &times, TIGHT).unwrap();
    let mut worst = 0.0f64;
    let mut peak = vec![0.0f64; ms.points.len()];
    for (s, os) in r.samples.iter().zip(&o.samples) {
        for (i, p) in ms.points.iter().enumerate() {
            // The oracle's modal accelerations, weighted by the point's mode shape.
            let want = os.acceleration_at(&p.mode_shape).unwrap();
            let got = s.extras[m + i];
            worst = worst.max((got - want).abs());
            peak[i] = peak[i].max(want.abs());
        }
        for j in 0..m {
            worst = worst.max((s.extras[j] - os.wdd[j]).abs());
        }
    }
    eprintln!("point accelerations: worst difference {worst:.3e}, peaks {peak:?}");
    assert!(worst < 1e-9, "{worst:e}");
    // Three points: the three groups' zones and the tip.
    assert_eq!(ms.points.len(), 4);
    // The run's exact maxima over the kept periods are at least the sampled oracle's peaks, and
    // within the motion between samples of them.
    for (i, pk) in peak.iter().enumerate() {
        let max = r.summary.points[i].acc_max_abs;
        assert!(max >= pk - 1e-9, "point {i}: {max} < sampled {pk}");
        assert!(max <= 1.05 * pk, "point {i}: {max} far above sampled {pk}");
    }
}

/// A crowd of 20 individually different people (`[[crowd]]`: more than the one-mode engine's
/// 16 groups, so the crowd engine runs it) on one mode, against the oracle over 30 periods: the
/// stroboscopic points and the event sequence.
#[test]
fn a_crowd_of_twenty_individuals_agrees_with_the_oracle() {
    let text = "\
rate_hz = 2.0
[structure]
natural_hz = 6.0
damping_ratio = 0.02
modal_mass_kg = 60000.0
[[crowd]]
people = 150
individuals = 20
seed = 11
mass_kg = { mean = 80.0, sd = 10.0, low = 50.0 }
natural_hz = { mean = 3.0, sd = 0.2 }
damping_ratio = { mean = 0.1, sd = 0.02, low = 0.05 }
amplitude_bw = { mean = 2.0, sd = 0.1 }
phase_deg = { mean = 0.0, sd = 15.0 }
[run]
transient = 20
periods = 30
samples_per_period = 0
";
    let sc = Scenario::parse(text, "crowd.toml").unwrap();
    assert_eq!(sc.input.groups.len(), 20);
    assert!(
        sc.modes.is_some(),
        "more than 16 individuals: the crowd engine"
    );
    let r = agrees_with_the_oracle(&sc, "crowd of 20");
    assert!(
        r.events.len() >= 20 * 30,
        "everyone jumps: {} events",
        r.events.len()
    );
}
