//! Bounded cost over the whole accepted range of every input, and the inputs outside it refused
//! before any work (issue: "no hang on any accepted input").
//!
//! Cost is measured in evaluations of the closed form, which the propagator counts: a
//! deterministic measure, not a timing. Calls that do not report their evaluations run under a
//! generous wall-clock budget on a watchdog thread, as a hang detector (no speed is claimed from
//! it; the speed figures are the criterion benchmarks').

use crate::support::{contact_by_expm, expm};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use saltus::analysis::simulate::RunConfig;
use saltus::engine::closed_form::{Coefficients, PhaseFlow};
use saltus::engine::propagate::Propagator;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::{MAX_STATE, OMEGA_MAX, OMEGA_MIN, Params, Phase, State};
use saltus::models::jumper_floor::run::simulate;
use std::sync::mpsc;
use std::time::Duration;

/// Evaluations of the closed form that one forcing period may cost, over the accepted range.
/// The worst seen over many thousand random cases is about 14 000 (a stiff leg, `gamma ~ 4e5`,
/// landing from a large height) and about 2 000 at `Omega = 1e-3`, where a period holds a
/// thousand natural periods of the person; typical periods cost 10 to 30.
const EVALUATIONS_PER_PERIOD: f64 = 60_000.0;

/// Runs `f` on its own thread and fails if it takes longer than `budget`.
fn within<T: Send + 'static>(
    budget: Duration,
    what: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(budget) {
        Ok(v) => v,
        Err(_) => panic!("{what}: still running after {budget:?} (a hang)"),
    }
}

/// Evaluations per period of `periods` periods from `state`.
fn evaluations_per_period(params: Params, state: State, periods: u32) -> f64 {
    let sys = JumperFloor::new(params).unwrap();
    let mut prop = Propagator::new(sys, state.tau, &state.x()).unwrap();
    let mut total = 0u64;
    for n in 1..=periods {
        let adv = prop
            .advance(state.tau + f64::from(n) * params.period(), &mut (), None)
            .unwrap();
        total += u64::from(adv.evaluations);
        let s = prop.x();
        assert!(
            s[0].is_finite() && s[1].is_finite(),
            "{params:?} from {state:?}: state {s:?} after {n} periods"
        );
    }
    total as f64 / f64::from(periods)
}

fn short_run() -> RunConfig {
    RunConfig {
        transient: 5,
        periods: 5,
        samples_per_period: 8,
        ..RunConfig::default()
    }
}

// --- H1: the search crawled in ulp-sized steps when the motion was almost at rest. ---

#[test]
fn regression_h1_motion_almost_at_rest_costs_a_few_evaluations() {
    let cases = [
        // (gamma, eta, z0, z0')
        (0.1, 1e-200, -1.0, 0.0),
        (0.1, 0.0, -1.0, 1e-200),
        (0.05, 0.0, -0.5, 0.0),
        (0.1, 0.0, -1.0, 5e-324),
    ];
    for (gamma, eta, z, zdot) in cases {
        let params = Params::new(gamma, 0.9, eta).unwrap();
        let state = State::new(0.0, z, zdot).unwrap();
        let cost = evaluations_per_period(params, state, 1100);
        assert!(
            cost < 50.0,
            "gamma {gamma} eta {eta} z' {zdot}: {cost} per period"
        );
        // With the exact extremes of every period, the samples and the statistics.
        let cfg = RunConfig {
            transient: 1000,
            periods: 10,
            ..RunConfig::default()
        };
        let run = within(Duration::from_secs(10), "simulate at rest", move || {
            simulate(params, state, &cfg, &Unwatched).unwrap()
        });
        // At rest (or decaying to it) the person never leaves the floor.
        assert!(run.events.is_empty());
        assert!((run.summary.z_min + 1.0).abs() < 1e-6, "{:?}", run.summary);
    }
}

#[test]
fn regression_h1_sweep_down_to_rest_is_not_slow() {
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, SweepParam, sweep};
    let cfg = SweepConfig {
        param: SweepParam::Eta,
        from: 0.0,
        to: 3.0,
        steps: 50,
        direction: Direction::Down,
        base: Params::new(0.1, 0.9, 0.0).unwrap(),
        transient: 50,
        keep: 400,
        admissibility: Default::default(),
        tolerance: 1e-6,
    };
    let s = within(
        Duration::from_secs(60),
        "sweep down to eta = 0",
        move || sweep(&cfg, &|| {}).unwrap(),
    );
    let last = s.down.last().unwrap();
    assert_eq!(last.value, 0.0);
    // At eta = 0 the person has decayed to rest: the Poincare points sit at z = -1, z' = 0.
    let p = last.poincare.last().unwrap();
    assert!((p[0] + 1.0).abs() < 1e-12 && p[1].abs() < 1e-12, "{p:?}");
}

// --- H2: huge states. ---

#[test]
fn regression_h2_states_beyond_the_accepted_range_are_refused() {
    for (z, zdot) in [
        (-1e300, -1e300),
        (1e307, 1e307),
        (0.0, 2e100),
        (f64::NAN, 0.0),
    ] {
        let err = State::new(0.0, z, zdot).unwrap_err().to_string();
        assert!(err.contains("z0") || err.contains("zdot0"), "{err}");
    }
    let params = Params::new(0.1, 0.9, 1.0).unwrap();
    let run = simulate(
        params,
        State {
            tau: 0.0,
            z: -1e300,
            zdot: -1e300,
        },
        &short_run(),
        &Unwatched,
    );
    assert!(run.is_err());
    assert!(State::new(2e9, -1.0, 0.0).is_err());
}

#[test]
fn regression_h2_the_largest_accepted_states_are_served() {
    let params = Params::new(0.1, 0.9, 1.0).unwrap();
    for (z, zdot) in [
        (-MAX_STATE, -MAX_STATE),
        (MAX_STATE, -MAX_STATE),
        (-MAX_STATE, MAX_STATE),
        (-1e50, 0.0),
    ] {
        let state = State::new(0.0, z, zdot).unwrap();
        let cost = evaluations_per_period(params, state, 25);
        assert!(cost < 200.0, "from ({z:e}, {zdot:e}): {cost} per period");
        let run = within(Duration::from_secs(10), "simulate huge state", move || {
            simulate(params, state, &short_run(), &Unwatched).unwrap()
        });
        let s = run.summary;
        assert!(
            s.z_min.is_finite() && s.z_max.is_finite() && s.f_min.is_finite(),
            "{s:?}"
        );
    }
}

// --- H3: stiff legs. ---

#[test]
fn regression_h3_a_stiff_contact_phase_costs_what_a_soft_one_does() {
    for gamma in [3.0, 1e2, 1e3, 1e4, 1e5, 1e6] {
        let params = Params::new(gamma, 0.9, 1.0).unwrap();
        for state in [State::at_rest(0.0), State::new(0.0, 3.0, 1.0).unwrap()] {
            let cost = evaluations_per_period(params, state, 50);
            assert!(
                cost < 200.0,
                "gamma {gamma} from {state:?}: {cost} per period"
            );
        }
    }
}

#[test]
fn regression_h3_orbit_with_a_stiff_leg_is_found_quickly() {
    let params = Params::new(100.0, 1.08, 2.8).unwrap();
    let run = within(
        Duration::from_secs(20),
        "attractor at gamma 100",
        move || {
            simulate(
                params,
                State::at_rest(0.0),
                &RunConfig::default(),
                &Unwatched,
            )
            .unwrap()
        },
    );
    // Take-offs and touch-downs alternate.
    let takeoffs = run.periods.iter().map(|p| p.take_offs).sum::<u32>();
    let touchdowns = run.periods.iter().map(|p| p.touch_downs).sum::<u32>();
    assert!(
        takeoffs.abs_diff(touchdowns) <= 1,
        "{takeoffs} vs {touchdowns}"
    );
}

/// Relative error, componentwise: the slow-mode entries of a stiff flow are small, and an error
/// of an ulp of the large ones would hide in a normwise comparison.
fn rel_component(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        ((a - b) / b).abs()
    }
}

#[test]
fn stiff_contact_flow_matches_the_matrix_exponential_componentwise() {
    // Where gamma is large the form E - gamma F of exp(M t) lost log10(4 gamma^2) digits of the
    // slow mode in the entry (1, 1); the modal form must not.
    for gamma in [2.0, 10.0, 100.0, 1e3] {
        for t in [0.5, 3.0, 7.0] {
            let coef = Coefficients::new(Params::new(gamma, 0.9, 0.0).unwrap());
            let flow = PhaseFlow::new(&coef, Phase::Contact, 0.0, -0.4, 0.8);
            let stm = flow.stm(t);
            let m = [[0.0, t], [-t, -2.0 * gamma * t]];
            let want = expm(m);
            for i in 0..2 {
                for j in 0..2 {
                    let e = rel_component(stm[i][j], want[i][j]);
                    assert!(
                        e < 1e-11,
                        "gamma {gamma} t {t}: stm[{i}][{j}] {} vs {} ({e:e})",
                        stm[i][j],
                        want[i][j]
                    );
                }
            }
            let (x, _) = contact_by_expm(gamma, 0.9, 0.0, 0.0, [-0.4, 0.8], t);
            let got = flow.state(t);
            for i in 0..2 {
                assert!(
                    rel_component(got[i], x[i]) < 1e-11,
                    "gamma {gamma} t {t}: x[{i}]"
                );
            }
        }
    }
}

// --- The property test. ---

fn gamma_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![0.0, 1e-9, 0.1, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 2.0, 1e6]),
        (-9.0f64..6.0).prop_map(|e| 10f64.powf(e)),
    ]
}

fn omega_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![OMEGA_MIN, 0.9, 1.0, OMEGA_MAX]),
        (OMEGA_MIN.log10()..OMEGA_MAX.log10()).prop_map(|e| 10f64.powf(e)),
    ]
}

fn eta_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![0.0, 5e-324, 1e-200, 2.41, 1e6]),
        (-300.0f64..6.0).prop_map(|e| 10f64.powf(e)),
    ]
}

fn component_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![0.0, -1.0, 5e-324, -MAX_STATE, MAX_STATE]),
        ((-300.0f64..100.0), any::<bool>()).prop_map(|(e, neg)| if neg {
            -(10f64.powf(e))
        } else {
            10f64.powf(e)
        }),
    ]
}

fn config() -> Config {
    Config {
        cases: 300,
        failure_persistence: None,
        // The same cases on every run: a failure found once is found again.
        rng_seed: RngSeed::Fixed(0x5a17),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// Over the whole accepted range, edge values included, nothing panics, states stay finite,
    /// and no period costs more than `EVALUATIONS_PER_PERIOD` evaluations; a full run with exact
    /// extremes and samples finishes within its budget.
    #[test]
    fn no_accepted_input_hangs_or_panics(
        gamma in gamma_strategy(),
        omega in omega_strategy(),
        eta in eta_strategy(),
        z in component_strategy(),
        zdot in component_strategy(),
    ) {
        let params = Params::new(gamma, omega, eta).unwrap();
        let state = State::new(0.0, z, zdot).unwrap();
        let cost = evaluations_per_period(params, state, 8);
        prop_assert!(
            cost <= EVALUATIONS_PER_PERIOD,
            "{params:?} from ({z:e}, {zdot:e}): {cost} evaluations per period"
        );
        let run = within(Duration::from_secs(20), "simulate", move || {
            simulate(params, state, &short_run(), &Unwatched)
        });
        let run = run.unwrap();
        prop_assert!(run.summary.z_max.is_finite() && run.summary.f_min.is_finite());
    }
}
