//! The coupled model (groups of jumpers on a structural mode) through the generic engine,
//! against oracles that share no code with it.

use crate::support::builders::shaken;
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_structure::{Group, JumperStructure};

/// One passive group with `mu = 0` on a structure driven by `p = P cos(Omega tau)`, with `P`
/// chosen so that the steady amplitude of the structure is `eta`; returns the model and the
/// phase lag `theta` of the structure's response.
fn reduction_case(eta: f64) -> (JumperStructure, f64) {
    reduction_case_with(eta, 0.1)
}

fn reduction_case_with(eta: f64, gamma: f64) -> (JumperStructure, f64) {
    let (omega, beta, zeta): (f64, f64, f64) = (0.9, 1.7, 0.03);
    let det = beta * beta - omega * omega;
    let dmp = 2.0 * zeta * beta * omega;
    let p_amp = eta * (det * det + dmp * dmp).sqrt();
    let theta = dmp.atan2(det);
    let params = shaken(omega, beta, zeta, Group::passive(0.0, gamma), p_amp);
    (JumperStructure::new(params).unwrap(), theta)
}

/// With `mu = 0` the person moves exactly as in the paper's model with `eta = W`, shifted in
/// time by `theta / Omega`: the coupled 4-D engine against the 2-D closed form.
#[test]
fn mu_zero_reduces_to_the_papers_model() {
    for (eta, periods, tol) in [
        (0.2, 50, 1e-12),
        (1.0, 50, 1e-12),
        (1.8, 50, 1e-12),
        // In chaos rounding differences grow by the Lyapunov exponent: 25 periods is within
        // the horizon (here the difference first passes 1e-12 after 30 periods).
        (2.5, 25, 1e-12),
    ] {
        let (sys, theta) = reduction_case(eta);
        let omega = 0.9;
        let t_period = 2.0 * std::f64::consts::PI / omega;
        let shift = theta / omega;
        // Start on the attractor of the paper's model (after a transient), at tau' = -shift.
        let paper = JumperFloor::new(Params::new(0.1, omega, eta).unwrap()).unwrap();
        let mut warm = paper.propagator(State::at_rest(-shift), None).unwrap();
        warm.advance(-shift + 200.0 * t_period, &mut (), None)
            .unwrap();
        // The paper's model is T-periodic in tau: restart at tau' = -shift with the warmed-up
        // state, so that times (and their rounding) stay small.
        let z0 = [warm.x()[0], warm.x()[1]];
        let mut warm = paper
            .propagator(State::new(-shift, z0[0], z0[1]).unwrap(), None)
            .unwrap();
        let tau0 = 0.0; // coupled time
        let w0 = eta * (omega * tau0 - theta).cos();
        let wd0 = -eta * omega * (omega * tau0 - theta).sin();
        let x0 = [z0[0], z0[1], w0, wd0];
        let mut coupled = HybridPropagator::new(sys.clone(), tau0, &x0).unwrap();
        let mut worst: f64 = 0.0;
        for n in 1..=periods {
            let t = tau0 + n as f64 * t_period;
            coupled.advance(t, &mut (), None).unwrap();
            warm.advance(t - shift, &mut (), None).unwrap();
            let a = coupled.x();
            let b = warm.x();
            // Differences relative to the size of each component (at least 1).
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1.0);
            worst = worst.max(rel(a[0], b[0])).max(rel(a[1], b[1]));
            // The structure stays on its steady response.
            let w = eta * (omega * t - theta).cos();
            worst = worst.max(rel(a[2], w));
        }
        assert!(
            worst <= tol,
            "eta {eta}: worst difference {worst:e} over {periods} periods"
        );
    }
}

/// Across critical damping of the leg (`gamma = 1`, where the contact mode is defective) the
/// coupled engine keeps agreeing with the paper's closed form, which handles `gamma = 1` by its
/// series; and at `gamma = 3` (over-damped, two real modes).
#[test]
fn mu_zero_reduction_across_critical_damping() {
    for gamma in [1.0 - 1e-9, 1.0, 1.0 + 1e-9, 1.0 + 1e-4, 3.0] {
        let eta = 2.0;
        let (sys, theta) = reduction_case_with(eta, gamma);
        let omega = 0.9;
        let t_period = 2.0 * std::f64::consts::PI / omega;
        let shift = theta / omega;
        let paper = JumperFloor::new(Params::new(gamma, omega, eta).unwrap()).unwrap();
        let mut a = paper
            .propagator(State::new(-shift, -1.0, 0.0).unwrap(), None)
            .unwrap();
        let x0 = [-1.0, 0.0, eta * theta.cos(), eta * omega * theta.sin()];
        let mut b = HybridPropagator::new(sys, 0.0, &x0).unwrap();
        let mut worst: f64 = 0.0;
        let mut events = 0;
        for n in 1..=30 {
            let t = n as f64 * t_period;
            events += b.advance(t, &mut (), None).unwrap().events;
            a.advance(t - shift, &mut (), None).unwrap();
            let s = a.x();
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1.0);
            worst = worst.max(rel(b.x()[0], s[0])).max(rel(b.x()[1], s[1]));
        }
        assert!(
            events > 10,
            "gamma {gamma}: the case must jump ({events} events)"
        );
        assert!(worst <= 1e-11, "gamma {gamma}: worst difference {worst:e}");
    }
}

/// Parameters by name: every one a sweep or a continuation may take, set and read back, and an
/// unknown name refused with the list of names.
#[test]
fn parameters_by_name() {
    use saltus::engine::system::Hybrid;
    use saltus::models::jumper_structure::demo_crowd;
    let sys = JumperStructure::new(demo_crowd(2, 1.5)).unwrap();
    for (name, value) in [
        ("omega", 0.8),
        ("beta", 1.1),
        ("zeta", 0.05),
        ("mu", 0.6),
        ("gamma", 0.2),
        ("r", 1.05),
        ("phi", 0.7),
        ("groups[2].mu", 0.05),
        ("groups[1].gamma", 0.3),
        ("shaker_2", 0.25),
        ("actuator_1", 1.2),
        ("groups[2].actuator_3", 0.4),
    ] {
        let s = sys.with(name, value).unwrap();
        let got = s.get(name).unwrap();
        assert!(
            (got - value).abs() <= 1e-15 * value.abs(),
            "{name}: {got} != {value}"
        );
    }
    // The total mass ratio keeps the groups' proportions.
    let s = sys.with("mu", 0.8).unwrap();
    assert!((s.get("groups[1].mu").unwrap() - 0.4).abs() < 1e-15);
    // Group fields that differ cannot be read as one value.
    let s = sys.with("groups[2].gamma", 0.3).unwrap();
    assert!(s.get("gamma").is_err());
    let err = sys.with("stiffness", 1.0).unwrap_err().to_string();
    assert!(err.contains("stiffness") && err.contains("beta"), "{err}");
    assert!(sys.with("beta", -1.0).is_err());
    assert!(sys.with("groups[3].mu", 0.1).is_err());
    assert!(sys.with("groups[0].mu", 0.1).is_err());
}

/// Groups at their own rates: a whole multiple keeps the common period and equals the same
/// actuator written as that harmonic (bit for bit); any other rate has no common period, runs
/// and is summarised, and the periodic analyses refuse it by name.
#[test]
fn groups_at_their_own_rates() {
    use saltus::analysis::section::map_n;
    use saltus::analysis::simulate::RunConfig;
    use saltus::analysis::simulate::run;
    use saltus::engine::system::Hybrid;
    use saltus::models::jumper_structure::demo_crowd;
    let params = demo_crowd(2, 1.5);
    // Group 2 at twice the base rate, and the same written as its second harmonic.
    let doubled = JumperStructure::with_rates(params.clone(), vec![1.0, 2.0]).unwrap();
    let mut as_harmonic = params.clone();
    as_harmonic.groups[1].actuator[0].n = 2;
    let as_harmonic = JumperStructure::new(as_harmonic).unwrap();
    assert_eq!(doubled.period(), as_harmonic.period());
    let x0 = doubled.rest_state();
    let a = map_n(&doubled, 0.0, &x0, 20, false, &Unwatched).unwrap();
    let b = map_n(&as_harmonic, 0.0, &x0, 20, false, &Unwatched).unwrap();
    assert_eq!(a.x, b.x);
    assert!(a.events > 10, "the case must jump");
    // An incommensurate rate: no common period.
    let spread = JumperStructure::with_rates(params, vec![1.0, 1.065]).unwrap();
    assert_eq!(spread.period(), None);
    let config = RunConfig {
        transient: 20,
        periods: 20,
        samples_per_period: 8,
        ..RunConfig::default()
    };
    let r = run(&spread, 0.0, &spread.rest_state(), &config, &Unwatched).unwrap();
    assert!(!r.periodic && !r.events.is_empty());
    let err = map_n(&spread, 0.0, &spread.rest_state(), 1, false, &Unwatched).unwrap_err();
    assert!(err.to_string().contains("common period"), "{err}");
    // A rate must be positive, one per group.
    assert!(JumperStructure::with_rates(demo_crowd(2, 1.5), vec![1.0]).is_err());
    assert!(JumperStructure::with_rates(demo_crowd(2, 1.5), vec![1.0, -1.0]).is_err());
}
