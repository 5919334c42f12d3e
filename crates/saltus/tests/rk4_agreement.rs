//! The exact flow against a separately written fixed-step RK4 with refined events.

use crate::support::rk4;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::events::EventKind;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;

const REGIMES: [(&str, f64); 4] = [("bobbing", 0.2), ("P1", 1.0), ("P2", 1.8), ("chaos", 2.5)];

#[test]
fn exact_flow_agrees_with_fine_rk4_over_20_periods() {
    let periods = 20;
    for (name, eta) in REGIMES {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        let config = RunConfig {
            transient: 0,
            periods: periods as u64,
            samples_per_period: 0,
            ..RunConfig::default()
        };
        let run = simulate(params, State::at_rest(0.0), &config, &Unwatched).unwrap();
        let model = rk4::Model {
            gamma: 0.1,
            omega: 0.9,
            eta,
        };
        let oracle = rk4::simulate(model, 0.0, [-1.0, 0.0], periods, 40_000);
        let mut worst: f64 = 0.0;
        for (p, q) in run.poincare.iter().zip(&oracle.poincare) {
            worst = worst.max((p.z - q[0]).abs()).max((p.zdot - q[1]).abs());
        }
        assert_eq!(run.events.len(), oracle.events.len(), "{name}: event count");
        for (e, (take_off, tau)) in run.events.iter().zip(&oracle.events) {
            assert_eq!(
                e.kind == EventKind::TakeOff,
                *take_off,
                "{name}: event kind"
            );
            worst = worst.max((e.tau - tau).abs());
        }
        assert!(worst < 1e-9, "{name}: worst difference {worst:e}");
    }
}
