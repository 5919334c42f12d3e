//! The coupled model over a wide range of accepted inputs (1 - 3 groups, critical and
//! over-damped legs, massless groups, undamped structures): nothing panics or hangs, states stay
//! finite, the event search's cost per period is bounded, and every mode is solved exactly.
//! Before the engine paired close real eigenvalues greedily and refined each cluster's subspace
//! from its restricted matrix, 14 of these 96 cases were refused as unsolvable.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use saltus::Error;
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::system::Hybrid;
use saltus::models::jumper_structure::{
    CoupledParams, Group, Harmonic, JumperStructure, Structure,
};
use std::sync::mpsc;
use std::time::Duration;

/// The most probes per period any case may cost (the 2-D model's bound in `robustness.rs`).
const PROBES_PER_PERIOD: f64 = 60_000.0;

fn within<T: Send + 'static>(budget: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(budget)
        .unwrap_or_else(|_| panic!("still running after {budget:?} (a hang)"))
}

fn group() -> impl Strategy<Value = Group> {
    (
        prop_oneof![Just(0.0), 0.0..2.0f64],
        0.3..3.0f64,
        prop_oneof![Just(1.0), Just(0.0), 0.0..2.0f64],
        -1.0..1.5f64,
        prop_oneof![Just(0.0), 0.0..5.0f64],
        0.0..6.3f64,
    )
        .prop_map(|(mu, r, gamma, phi, amp, phase)| Group {
            mu,
            r,
            gamma,
            phi,
            actuator: vec![Harmonic {
                n: 1,
                amplitude: amp,
                phase,
            }],
        })
}

fn params() -> impl Strategy<Value = CoupledParams> {
    (
        0.2..3.0f64,
        0.2..5.0f64,
        prop_oneof![Just(0.0), 0.0..0.5f64],
        prop::collection::vec(group(), 1..=3),
        prop_oneof![Just(0.0), 0.0..3.0f64],
    )
        .prop_map(|(omega, beta, zeta, groups, p)| CoupledParams {
            omega,
            structure: Structure { beta, zeta },
            groups,
            shaker: vec![Harmonic {
                n: 1,
                amplitude: p,
                phase: 0.0,
            }],
        })
}

fn config() -> Config {
    Config {
        cases: 96,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x12c0),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn no_accepted_coupled_input_hangs_or_panics(p in params()) {
        let sys = JumperStructure::new(p.clone()).unwrap();
        let outcome = within(Duration::from_secs(20), move || {
            let t = sys.period().unwrap();
            let mut prop = HybridPropagator::new(sys.clone(), 0.0, &sys.rest_state())?;
            let mut worst = 0.0f64;
            for n in 1..=10 {
                let step = prop.advance(n as f64 * t, &mut (), None)?;
                worst = worst.max(step.evaluations as f64);
            }
            Ok::<_, Error>((prop.x().to_vec(), worst))
        });
        match outcome {
            Ok((x, worst)) => {
                prop_assert!(x.iter().all(|v| v.is_finite()), "{p:?}: state {x:?}");
                prop_assert!(worst <= PROBES_PER_PERIOD, "{p:?}: {worst} probes in a period");
            }
            // Only forcing at (or within engine::linear::MIN_RESONANCE of) an undamped natural
            // frequency may be refused (simulate then runs the crowd engine); close, repeated and
            // defective eigenvalues must all be solved.
            Err(Error::UnsolvableMode { reason, .. }) => {
                prop_assert!(reason.contains("undamped natural frequency"), "{p:?}: {reason}")
            }
            Err(e) => prop_assert!(false, "{p:?}: unexpected error {e}"),
        }
    }
}
