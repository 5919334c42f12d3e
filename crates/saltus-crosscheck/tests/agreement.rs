//! saltus's exact flow against diffsol's Tsit45 with root finding, over 50 periods.

use saltus::engine::events::EventKind;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::{EventLog, JumperFloor};
use saltus_crosscheck::{Model, Tolerances, integrate};

const PERIODS: usize = 50;
const TIGHT: Tolerances = Tolerances {
    rtol: 1e-13,
    atol: 1e-13,
};

/// Per period: the largest difference of Poincare points and of event times up to its end.
fn differences(gamma: f64, omega: f64, eta: f64) -> Vec<f64> {
    let params = Params::new(gamma, omega, eta).unwrap();
    let t = params.period();
    let sys = JumperFloor::new(params).unwrap();
    let mut prop = sys.propagator(State::at_rest(0.0), None).unwrap();
    let mut log = EventLog::default();
    let mut exact = Vec::new();
    let mut ends = Vec::new();
    for n in 1..=PERIODS {
        prop.advance(n as f64 * t, &mut log, None).unwrap();
        let s = prop.x();
        exact.push([s[0], s[1]]);
        ends.push(log.0.len());
    }
    let model = Model { gamma, omega, eta };
    let outputs: Vec<f64> = (1..=PERIODS).map(|n| n as f64 * t).collect();
    let oracle = integrate(model, 0.0, [-1.0, 0.0], None, &outputs, TIGHT).unwrap();
    assert_eq!(oracle.outputs.len(), PERIODS);
    let mut worst: f64 = 0.0;
    let mut per_period = Vec::new();
    let mut event = 0;
    for n in 0..PERIODS {
        let o = oracle.outputs[n];
        worst = worst
            .max((exact[n][0] - o[1]).abs())
            .max((exact[n][1] - o[2]).abs());
        while event < ends[n] {
            let Some(d) = oracle.events.get(event) else {
                worst = f64::INFINITY;
                break;
            };
            let e = log.0[event];
            if d.take_off != (e.kind == EventKind::TakeOff) {
                worst = f64::INFINITY;
            }
            worst = worst.max((e.tau - d.tau).abs());
            event += 1;
        }
        per_period.push(worst);
    }
    per_period
}

const REGULAR: [(f64, f64, &str); 9] = [
    (0.9, 0.2, "bobbing"),
    (0.9, 1.0, "P1"),
    (0.9, 1.8, "P2"),
    (1.0, 0.1, "bobbing"),
    (1.0, 1.0, "P1"),
    (1.0, 1.5, "P2"),
    (1.1, 0.1, "bobbing"),
    (1.1, 1.0, "P1"),
    (1.1, 1.5, "P4"),
];

#[test]
fn periodic_regimes_agree_to_1e_8_over_50_periods() {
    for (omega, eta, name) in REGULAR {
        let d = differences(0.1, omega, eta);
        let worst = d[PERIODS - 1];
        println!(
            "Omega {omega} eta {eta} ({name}): worst difference over {PERIODS} periods {worst:.1e}"
        );
        assert!(worst < 1e-8, "Omega {omega} eta {eta} ({name}): {worst:e}");
    }
}

/// In chaos two correct solvers part at the rate of the largest Lyapunov exponent, so they agree
/// only up to a horizon: the number of periods over which the difference stays below 1e-8.
#[test]
fn chaotic_regimes_agree_up_to_the_horizon_chaos_allows() {
    for (omega, eta) in [(0.9, 2.5), (1.0, 2.5), (1.1, 2.5)] {
        let d = differences(0.1, omega, eta);
        let horizon = d.iter().take_while(|&&x| x < 1e-8).count();
        println!(
            "Omega {omega} eta {eta} (chaos): below 1e-8 for {horizon} periods; after 10: {:.1e}",
            d[9]
        );
        assert!(
            d[9] < 1e-8,
            "Omega {omega} eta {eta}: {:e} after 10 periods",
            d[9]
        );
    }
}
