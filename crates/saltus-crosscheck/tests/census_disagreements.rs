//! The 11 disagreements of the census of valid crowds (issue #22, BENCHMARKS.md "The census of
//! valid crowds"): scenarios where the one-mode engine (`JumperStructure` through
//! `Scenario::simulate`) and the crowd engine (`Scenario::on_crowd_engine`) took the same
//! events but gave stroboscopic points differing by 1e-8 .. 1e-5. Each is judged here against
//! the independent diffsol oracle of `saltus_crosscheck::modes` (Tsit45 with its own event
//! location, sharing no code with saltus), run at `rtol = atol = 1e-14` (the reference) and at
//! `1e-12` and `1e-13`: their differences from it are the oracle's own error. So is the fast
//! structure of `crates/saltus/tests/trust.rs`, whose decomposition's residual was the other
//! test a tighter bound on it broke.
//!
//! The scenario files are `census show I DIR`'s (`crates/saltus/examples/census.rs`), under
//! `tests/census/I/`.
//!
//! Run with `cargo test -p saltus-crosscheck --release --test tests census_disagreements -- --nocapture`.

use crate::common::oracle_model;
use saltus::analysis::simulate::HybridRun;
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use saltus_crosscheck::Tolerances;
use saltus_crosscheck::modes::{Modes, stroboscopic};
use std::path::Path;

/// The census's disagreeing scenarios (BENCHMARKS.md).
const SCENARIOS: [u64; 11] = [
    18700, 25850, 32600, 33150, 38700, 40300, 41850, 49150, 56300, 93500, 98800,
];

fn load(i: u64) -> Scenario {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/census/{i}/scenario.toml"));
    Scenario::load(&path).unwrap()
}

/// The one-mode engine's model has the oracle's parameters (so a difference of the runs is the
/// solvers', not the translation's).
fn same_parameters(sc: &Scenario, o: &Modes) {
    let p = sc.model().unwrap().params().clone();
    assert_eq!(p.groups.len(), o.people.len());
    for (g, q) in p.groups.iter().zip(&o.people) {
        assert_eq!(
            (g.mu, g.r, g.gamma, g.phi),
            (q.mass, q.r, q.gamma, q.phi[0])
        );
    }
    assert_eq!(
        (p.structure.beta, p.structure.zeta),
        (o.modes[0].beta, o.modes[0].zeta)
    );
}

/// Worst relative difference of two lists of stroboscopic points, `|x - y| / max(|y|, 1)`
/// (the census's measure).
fn worst(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y))
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

fn points(r: &HybridRun) -> Vec<Vec<f64>> {
    r.poincare.iter().map(|x| x.to_vec()).collect()
}

/// How far the run a user gets may be from the oracle: the census's invariant asks `1e-8`
/// (`AGREE` of crates/saltus/tests/census.rs) of two exact engines; the crowd engine is within
/// `8.3e-11` of the oracle on all 11 (the oracle's own error below), the one-mode engine was off
/// by `1.0e-8 .. 9.8e-6` before the fixes.
const BOUND: f64 = 1e-9;

/// One scenario judged against the oracle at `1e-14` (the reference).
struct Verdict {
    index: u64,
    /// Whether `Scenario::simulate` fell back to the crowd engine.
    fell_back: bool,
    /// `Scenario::simulate`'s run (the one-mode engine unless it fell back) against the oracle.
    simulate: f64,
    /// The one-mode engine alone (`analysis::simulate::run`) against the oracle, `None` where
    /// it refuses the scenario (`Error::UnsolvableMode`).
    one_mode: Option<f64>,
    /// The crowd engine against the oracle.
    crowd: f64,
    /// The oracle's own error: its runs at `1e-12` and `1e-13` against the one at `1e-14`.
    oracle: (f64, f64),
    events: usize,
}

fn judge(i: u64) -> Verdict {
    judge_scenario(i, &load(i))
}

fn judge_scenario(i: u64, sc: &Scenario) -> Verdict {
    assert!(
        sc.modes.is_none(),
        "scenario {i}: one mode, at most 16 groups"
    );
    let config = sc.run.config();
    let (user, notice) = sc.simulate(&config, &Unwatched).unwrap();
    let (crowd, _) = sc.on_crowd_engine().simulate(&config, &Unwatched).unwrap();
    let one = match saltus::analysis::simulate::run(
        &sc.model().unwrap(),
        0.0,
        &sc.initial,
        &config,
        &Unwatched,
    ) {
        Ok(r) => Some(r),
        Err(saltus::Error::UnsolvableMode { .. }) => None,
        Err(e) => panic!("scenario {i}: the one-mode engine: {e}"),
    };
    // The crowd engine's form of the scenario holds the values the oracle takes; the one-mode
    // engine's parameters are the same numbers ([`same_parameters`]).
    let model = oracle_model(&sc.on_crowd_engine());
    same_parameters(sc, &model);
    let total = (config.transient + config.periods) as usize;
    let period = crowd.period;
    let t0 = config.transient as f64 * period;
    let kept = |tol: f64| -> (Vec<Vec<f64>>, usize) {
        let o = stroboscopic(
            &model,
            &sc.initial,
            0.0,
            period,
            total,
            Tolerances {
                rtol: tol,
                atol: tol,
            },
        )
        .unwrap();
        let events = o.events.iter().filter(|e| e.0 > t0).count();
        (o.points[config.transient as usize..].to_vec(), events)
    };
    let (o12, e12) = kept(1e-12);
    let (o13, e13) = kept(1e-13);
    let (o14, e14) = kept(1e-14);
    assert!(
        e12 == e14 && e13 == e14,
        "scenario {i}: the oracle's events at three tolerances: {e12}, {e13}, {e14}"
    );
    assert_eq!(
        user.events.len(),
        e14,
        "scenario {i}: events against the oracle's"
    );
    assert_eq!(
        crowd.events.len(),
        e14,
        "scenario {i}: events against the oracle's"
    );
    if let Some(r) = &one {
        assert_eq!(
            r.events.len(),
            e14,
            "scenario {i}: events against the oracle's"
        );
    }
    Verdict {
        index: i,
        fell_back: notice.is_some(),
        simulate: worst(&points(&user), &o14),
        one_mode: one.map(|r| worst(&points(&r), &o14)),
        crowd: worst(&points(&crowd), &o14),
        oracle: (worst(&o12, &o14), worst(&o13, &o14)),
        events: e14,
    }
}

/// The disagreements the one-mode engine now refuses: undamped clusters of near-identical legs
/// (`engine/linear.rs`'s `MAX_DEFECT`, defects `7e-10 .. 5e-9`) and damped ones (defects `2e-9
/// .. 1.8e-8`): `Scenario::simulate` runs them on the crowd engine.
const REFUSED: [u64; 7] = [25850, 32600, 40300, 41850, 56300, 93500, 98800];

/// The disagreements the one-mode engine now solves: clusters whose bases the null space of the
/// squared polynomial gave to a residual of `6e-11 .. 7e-10` of `|A|`, polished by Newton's
/// method for the invariant subspace (`engine/linear.rs`'s `POLISH_AT`) to rounding.
const SOLVED: [u64; 4] = [18700, 33150, 38700, 49150];

fn report(v: &Verdict) {
    eprintln!(
        "scenario {}: {} events; against the oracle (1e-14): simulate{} {:.2e}, one-mode \
         engine {}, crowd engine {:.2e}; the oracle at 1e-12 and 1e-13 {:.2e}, {:.2e}",
        v.index,
        v.events,
        if v.fell_back { " (fell back)" } else { "" },
        v.simulate,
        v.one_mode
            .map_or("refuses".to_string(), |d| format!("{d:.2e}")),
        v.crowd,
        v.oracle.0,
        v.oracle.1
    );
}

/// The 11 disagreements (issue #22): the oracle sided with the crowd engine in every one (within
/// `8.3e-11`; its own error at `1e-13` against `1e-14` at most `3.3e-9`, at `1e-12` `2.2e-9`),
/// the one-mode engine off by `1.0e-8 .. 9.8e-6`. Now what a user gets is within [`BOUND`] of
/// the oracle in all 11: in the seven of [`REFUSED`] the one-mode engine refuses the contact
/// set (so `Scenario::simulate` falls back), in the four of [`SOLVED`] it solves it (within
/// `1.1e-10`, as close as the crowd engine where the oracle can tell: 33150's oracle error is
/// `3.3e-9`).
#[test]
fn the_census_disagreements_against_the_oracle() {
    assert_eq!(REFUSED.len() + SOLVED.len(), SCENARIOS.len());
    let mut bad = Vec::new();
    for i in SCENARIOS {
        let v = judge(i);
        report(&v);
        if v.crowd > BOUND {
            bad.push((i, "crowd engine"));
        }
        if v.simulate > BOUND {
            bad.push((i, "simulate"));
        }
        if REFUSED.contains(&i) && (v.one_mode.is_some() || !v.fell_back) {
            bad.push((i, "not refused"));
        }
        if SOLVED.contains(&i) && (v.one_mode.is_none() || v.fell_back) {
            bad.push((i, "refused"));
        }
    }
    assert!(
        bad.is_empty(),
        "off the oracle by more than {BOUND:e}, or not as listed: {bad:?}"
    );
}

/// The fast structure of tests/trust.rs (`a_fast_structure_is_sampled_fast_enough`: a 1000 Hz
/// mode under 100 people on 3 Hz legs, `|A|_F = 1.6e5`), whose structural cluster the null
/// space of the squared polynomial gave to a residual of `7.6e-6` (`4.9e-11` of `|A|`; a bound
/// of `1e-12` on it refused the contact set before the basis was polished). Judged by the
/// oracle over two periods of jumping: the one-mode engine was within `6.6e-11` of it with that
/// basis; polished (residual `7e-16` of `|A|`) it must be within [`BOUND`], on the one-mode
/// engine (no fall-back).
#[test]
fn the_fast_structure_of_trust_against_the_oracle() {
    let sc = Scenario::parse(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 1000.0\ndamping_ratio = 0.02\n\
         modal_mass_kg = 60000.0\n[[groups]]\npeople = 100\nmass_kg = 80.0\nnatural_hz = 3.0\n\
         damping_ratio = 0.1\n[[groups.actuator]]\nn = 1\namplitude_bw = 1.5\n[run]\n\
         transient = 0\nperiods = 2\nsamples_per_period = 0\n",
        "fast.toml",
    )
    .unwrap();
    let v = judge_scenario(0, &sc);
    report(&v);
    assert!(!v.fell_back && v.one_mode.is_some(), "refused");
    assert!(v.simulate <= BOUND, "{:e}", v.simulate);
    assert!(v.crowd <= BOUND, "{:e}", v.crowd);
}

/// Census scenario 750 (one of CI's sampled invariants: one mode, a crowd of near-identical
/// individuals, clusters of reals a relative `2e-3` apart): the one-mode engine refused it
/// before its bases were polished (residual `3.7e-6`; the scenario fell back to the crowd
/// engine) and now solves it, `2.4e-10` from the oracle (the crowd engine `7e-15`): the least
/// accurate of CI's 20 sampled invariants, within [`BOUND`].
#[test]
fn a_census_scenario_the_polishing_now_solves_against_the_oracle() {
    let v = judge(750);
    report(&v);
    assert!(!v.fell_back && v.one_mode.is_some(), "refused");
    assert!(v.simulate <= BOUND, "{:e}", v.simulate);
    assert!(v.crowd <= BOUND, "{:e}", v.crowd);
}
