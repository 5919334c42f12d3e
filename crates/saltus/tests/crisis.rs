//! The explosion of the chaotic attractor at `Omega = 0.9`, `gamma = 0.1`, `eta ~ 2.41`.

use saltus::analysis::crisis::{
    CrisisConfig, EscapeStats, PeriodWalker, escape_times, locate_explosion, small_attractor_starts,
};
use saltus::engine::system::{Hybrid, StateVec};
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;

fn base() -> JumperFloor {
    JumperFloor::new(Params::new(0.1, 0.9, 2.41).unwrap()).unwrap()
}

/// Escape statistics at `eta` of `starts` continued from the small attractor.
fn escapes_at(eta: f64, starts: &[StateVec], threshold: f64, cap: u64) -> EscapeStats {
    let p = base().with("eta", eta).unwrap();
    let walkers: Vec<PeriodWalker<JumperFloor>> = starts
        .iter()
        .map(|s| PeriodWalker::new(p, 0.0, s).unwrap())
        .collect();
    let times = escape_times(walkers, PeriodWalker::step, |w| w.apex > threshold, cap);
    EscapeStats::from_outcomes(&times, cap as f64)
}

#[test]
fn crisis_small_attractor_holds_below_and_leaks_above() {
    // Starts on the small attractor (at 2.4103). Just below the crisis (2.4104, 5.6e-5 below
    // the bisected onset 2.410456, where 200 starts made no escape in 1e5 periods at 2.41045)
    // none of them may jump above the threshold within 5000 periods; well above it (2.412, where the mean
    // escape time is a few hundred periods, so P(T > 5000) < e^-10) every one must.
    let config = CrisisConfig {
        starts: 30,
        ..CrisisConfig::quick()
    };
    let (z_small, starts) = small_attractor_starts(&base(), &config, &Unwatched).unwrap();
    assert_eq!(starts.len(), 30);
    // The small attractor jumps to about 12.7 (a large one to about 27).
    assert!((10.0..14.0).contains(&z_small), "{z_small}");
    let threshold = 16.0;
    let below = escapes_at(2.4104, &starts, threshold, 5_000);
    assert_eq!(below.escapes, 0, "{below:?}");
    let above = escapes_at(2.412, &starts, threshold, 5_000);
    assert_eq!(above.censored, 0, "{above:?}");
}

#[test]
fn crisis_fitted_value_lies_between_holding_and_leaking() {
    // The fit of the quick configuration must put eta_c where the escape experiment of the
    // previous test says the crisis is: above 2.4104 (no escape) and below its lowest fitted
    // value (escapes seen); its exponent must be positive and the large attractor must be
    // found to jump higher than the small one.
    let config = CrisisConfig::quick();
    let r = locate_explosion(&base(), &config, &Unwatched).unwrap();
    assert!(r.z_large > r.z_small + 5.0, "{} {}", r.z_large, r.z_small);
    let lowest = r
        .escapes
        .iter()
        .filter(|e| e.fitted)
        .map(|e| e.value)
        .fold(f64::INFINITY, f64::min);
    let fit = r
        .fit
        .expect("the quick configuration's fit has an interior minimum");
    assert!(fit.p_c > 2.4104 && fit.p_c < lowest, "{fit:?}");
    assert!(fit.kappa > 0.0, "{fit:?}");
    // The bisected onset lies between the sampled small attractor (holds) and the lowest
    // fitted value (leaks).
    let [lo, hi] = r
        .crisis
        .expect("eta_small holds and the lowest fitted value leaks");
    assert!(config.small <= lo && lo < hi && hi <= lowest, "{lo} {hi}");
    assert!(r.threshold > r.z_small && r.threshold < r.z_large);
}
