//! Bobbing against the particular solution, and the grazing amplitude against a numerical
//! maximisation of the steady switching function.

use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;

/// The steady contact solution, written from docs/model.md: z_p = -1 + a cos + b sin.
fn particular(gamma: f64, omega: f64, eta: f64, tau: f64) -> [f64; 2] {
    let a_amp = eta * omega * omega;
    let d = (1.0 - omega * omega).powi(2) + (2.0 * gamma * omega).powi(2);
    let a = a_amp * (1.0 - omega * omega) / d;
    let b = a_amp * 2.0 * gamma * omega / d;
    let (s, c) = (omega * tau).sin_cos();
    [-1.0 + a * c + b * s, omega * (-a * s + b * c)]
}

#[test]
fn bobbing_steady_state_is_the_particular_solution() {
    for &(gamma, omega, eta) in &[(0.1, 0.9, 0.2), (0.3, 1.2, 0.4), (0.05, 0.5, 1.0)] {
        let params = Params::new(gamma, omega, eta).unwrap();
        assert!(eta < grazing_eta(omega, gamma).unwrap());
        let run = simulate(
            params,
            State::at_rest(0.0),
            &RunConfig::default(),
            &Unwatched,
        )
        .unwrap();
        assert!(run.events.is_empty());
        for p in &run.poincare {
            let want = particular(gamma, omega, eta, p.tau);
            assert!((p.z - want[0]).abs() < 1e-12 && (p.zdot - want[1]).abs() < 1e-12);
        }
        for s in &run.samples {
            let want = particular(gamma, omega, eta, s.tau);
            assert!((s.z - want[0]).abs() < 1e-12, "sample at {}", s.tau);
        }
        assert_eq!(run.summary.period, 1);
        assert_eq!(run.summary.flight_fraction, 0.0);
    }
}

/// max over tau of h_p = z_p + 2 gamma z_p', by dense sampling and golden-section refinement.
fn max_steady_h(gamma: f64, omega: f64, eta: f64) -> f64 {
    let h = |tau: f64| {
        let x = particular(gamma, omega, eta, tau);
        x[0] + 2.0 * gamma * x[1]
    };
    let period = 2.0 * std::f64::consts::PI / omega;
    let n = 2000;
    let best = (0..n)
        .map(|i| period * i as f64 / n as f64)
        .max_by(|a, b| h(*a).total_cmp(&h(*b)))
        .unwrap();
    let (mut lo, mut hi) = (best - period / n as f64, best + period / n as f64);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (m1, m2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        if h(m1) < h(m2) {
            lo = m1;
        } else {
            hi = m2;
        }
    }
    h(0.5 * (lo + hi))
}

#[test]
fn grazing_eta_is_where_steady_bobbing_touches_h_zero() {
    for &(gamma, omega) in &[
        (0.1, 0.9),
        (0.1, 1.0),
        (0.1, 1.1),
        (0.3, 0.5),
        (0.0, 0.7),
        (1.5, 2.0),
    ] {
        let eta_g = grazing_eta(omega, gamma).unwrap();
        // Bisection on eta for max h_p = 0, independent of the formula.
        let (mut lo, mut hi) = (0.0, 50.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if max_steady_h(gamma, omega, mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        assert!(
            (eta_g - lo).abs() < 1e-10 * eta_g.max(1.0),
            "gamma {gamma} omega {omega}: {eta_g} vs {lo}"
        );
    }
    // The paper's case: 0.318..., below its sweep reading of 0.325.
    let g = grazing_eta(0.9, 0.1).unwrap();
    assert!(g > 0.31 && g < 0.325);
}

#[test]
fn just_below_grazing_has_no_flight_and_just_above_has_flight() {
    for &(gamma, omega) in &[(0.1, 0.9), (0.1, 1.1), (0.4, 0.7)] {
        let eta_g = grazing_eta(omega, gamma).unwrap();
        for (factor, flies) in [(1.0 - 1e-6, false), (1.0 + 1e-6, true)] {
            let params = Params::new(gamma, omega, eta_g * factor).unwrap();
            let x = particular(gamma, omega, params.eta, 0.0);
            let sys = JumperFloor::new(params).unwrap();
            let mut prop = sys
                .propagator(State::new(0.0, x[0], x[1]).unwrap(), None)
                .unwrap();
            let adv = prop.advance(3.0 * params.period(), &mut (), None).unwrap();
            assert_eq!(
                adv.events > 0,
                flies,
                "gamma {gamma} omega {omega} factor {factor}"
            );
        }
    }
}

#[test]
fn exact_grazing_does_not_chatter() {
    // At eta = eta_g exactly, steady bobbing touches h = 0 tangentially once per period.
    let (gamma, omega) = (0.1, 0.9);
    let params = Params::new(gamma, omega, grazing_eta(omega, gamma).unwrap()).unwrap();
    let x = particular(gamma, omega, params.eta, 0.0);
    let sys = JumperFloor::new(params).unwrap();
    let mut prop = sys
        .propagator(State::new(0.0, x[0], x[1]).unwrap(), None)
        .unwrap();
    let adv = prop
        .advance(100.0 * params.period(), &mut (), None)
        .unwrap();
    assert!(adv.events <= 200, "{} events in 100 periods", adv.events);
    assert!(
        adv.evaluations < 100 * 400,
        "{} evaluations",
        adv.evaluations
    );
}
