//! Unit tests of [`run_series`]'s extremes: a stretch skipped because its values provably lie
//! strictly inside the extremes found so far ([`inside`]) leaves every reported number the same
//! bits as searching every stretch, the reference computation (the skips switched off on the
//! test's thread).

use super::*;
use crate::engine::watch::Unwatched;
use crate::series::{CrowdSystem, Person, StructuralMode, Tone};
use std::cell::Cell;
use std::sync::Arc;

thread_local! {
    /// Whether [`inside`] may report a stretch inside (and so skipped) on this thread, and how
    /// many it has reported.
    static SKIP: Cell<(bool, u64)> = const { Cell::new((true, 0)) };
}

/// [`inside`]'s verdict as the switch of this thread allows it, counted.
pub(super) fn skip_switch(inside: bool) -> bool {
    SKIP.with(|c| {
        let (on, n) = c.get();
        let skip = on && inside;
        c.set((on, n + u64::from(skip)));
        skip
    })
}

/// The run with the skips on or off, and the number of stretches' quantities skipped.
fn run_switched(
    skipping: bool,
    sys: &Arc<CrowdSystem>,
    period: Option<f64>,
    x0: &[f64],
    config: &RunConfig,
    points: &[Vec<f64>],
) -> (HybridRun, u64) {
    SKIP.with(|c| c.set((skipping, 0)));
    let run = run_series(sys, period, 0.0, x0, config, points, &Unwatched).unwrap();
    (run, SKIP.with(|c| c.get().1))
}

/// Skipping on and off give the same run to the bit (also the engineering layer's test of the
/// example scenarios, `engineering::modes`) (compared as `Debug` text, whose `f64`s
/// are shortest round-trip and so distinguish every bit pattern but NaN payloads), and the
/// skips happen (else the comparison would prove nothing).
pub(crate) fn assert_same_bits(
    sys: &Arc<CrowdSystem>,
    period: Option<f64>,
    x0: &[f64],
    config: &RunConfig,
    points: &[Vec<f64>],
) -> u64 {
    let (on, skipped) = run_switched(true, sys, period, x0, config, points);
    let (off, none) = run_switched(false, sys, period, x0, config, points);
    assert_eq!(none, 0);
    assert!(skipped > 0, "nothing skipped");
    assert_eq!(format!("{on:?}"), format!("{off:?}"));
    assert!(on.periods.iter().all(|p| p.modes.len() == sys.mode_count()));
    skipped
}

/// A random crowd of six people in three groups of damping on two modes, with random points
/// (the zeta, beta, mu, phi of no scenario), from rest and from a displaced state.
#[test]
fn skipping_stretches_changes_no_bit_of_a_random_crowds_run() {
    // A fixed splitmix64 stream: the same crowd every run.
    let mut state = 0x5EED_u64;
    let mut uni = |a: f64, b: f64| {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        a + (b - a) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    };
    let m = 2;
    let people: Vec<Person> = (0..6)
        .map(|k| Person {
            r: uni(0.8, 1.4),
            gamma: [0.0, 0.3, 1.5][k % 3],
            mu: (0..m).map(|_| uni(0.0, 0.2)).collect(),
            phi: (0..m).map(|_| uni(-1.0, 1.0)).collect(),
            // One rate for all (a common period of 2 pi / (2/3)), their own amplitudes and
            // phases.
            actuator: vec![Tone::cosine(2.0 / 3.0, uni(1.5, 3.0), uni(-3.0, 3.0))],
        })
        .collect();
    let modes: Vec<StructuralMode> = (0..m)
        .map(|_| StructuralMode {
            beta: uni(0.8, 2.5),
            zeta: uni(0.005, 0.05),
            shaker: vec![],
        })
        .collect();
    let sys = Arc::new(CrowdSystem { people, modes });
    let points: Vec<Vec<f64>> = (0..3)
        .map(|_| (0..m).map(|_| uni(-1.0, 1.0)).collect())
        .collect();
    let period = Some(2.0 * std::f64::consts::PI / (2.0 / 3.0));
    let config = RunConfig {
        transient: 10,
        periods: 40,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let rest = sys.rest_state();
    let mut displaced = rest.clone();
    for v in displaced.iter_mut().rev().take(2 * m) {
        *v += 0.3;
    }
    for x0 in [rest, displaced] {
        assert_same_bits(&sys, period, &x0, &config, &points);
    }
}
