//! The Jacobian of the stroboscopic map: its determinant against exp(-2 gamma t_contact), and
//! its entries against central finite differences.

use saltus::analysis::section::map_n;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;

const REGIMES: [(&str, f64); 4] = [("bobbing", 0.2), ("P1", 1.0), ("P2", 1.8), ("chaos", 2.5)];

#[test]
fn det_of_each_period_jacobian_is_exp_of_contact_time() {
    for (name, eta) in REGIMES {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        let config = RunConfig {
            transient: 20,
            periods: 200,
            samples_per_period: 0,
            ..RunConfig::default()
        };
        let run = simulate(params, State::at_rest(0.0), &config, &Unwatched).unwrap();
        for p in &run.periods {
            let want = (-2.0 * params.gamma * p.contact_time).exp();
            let got = p.det_jacobian();
            assert!(
                ((got - want) / want).abs() < 1e-12,
                "{name} period {}: {got} vs {want}",
                p.index
            );
            assert!((p.contact_time + p.flight_time - params.period()).abs() < 1e-12);
        }
    }
}

#[test]
fn jacobian_matches_central_finite_differences() {
    for (name, eta) in REGIMES {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        let t = params.period();
        // A point on the attractor.
        let warm = simulate(
            params,
            State::at_rest(0.0),
            &RunConfig {
                transient: 100,
                periods: 7,
                samples_per_period: 0,
                ..RunConfig::default()
            },
            &Unwatched,
        )
        .unwrap();
        for p in &warm.poincare {
            let tau0 = p.tau;
            let x = p.xy();
            let sys = JumperFloor::new(params).unwrap();
            let jacobian = map_n(&sys, tau0, &x, 1, true, &Unwatched)
                .unwrap()
                .jacobian
                .unwrap();
            // The map carries rounding noise of about 1e-12 at tau ~ 700 (an ulp of the phase
            // Omega tau), so the step balances that noise (1e-12 / d) against the truncation
            // error (d^2 |P'''|): d = 1e-4 leaves both near 1e-8.
            let d = 1e-4;
            for j in 0..2 {
                let mut xp = x;
                let mut xm = x;
                xp[j] += d;
                xm[j] -= d;
                let fp = map_n(&sys, tau0, &xp, 1, false, &Unwatched).unwrap().x;
                let fm = map_n(&sys, tau0, &xm, 1, false, &Unwatched).unwrap().x;
                for i in 0..2 {
                    let fd = (fp[i] - fm[i]) / (2.0 * d);
                    let exact = jacobian[(i, j)];
                    assert!(
                        (fd - exact).abs() < 1e-6 * exact.abs().max(1.0),
                        "{name} at tau {tau0} (T = {t}): J[{i}][{j}] = {exact}, FD {fd}"
                    );
                }
            }
        }
    }
}

/// Regression: a phase that lasts thousands of periods (steady bobbing) once made the per-period
/// Jacobian NaN, because it was split out of a state-transition matrix that had underflowed.
#[test]
fn the_jacobian_stays_exact_through_a_contact_lasting_thousands_of_periods() {
    use saltus::engine::propagate::Propagator;
    use saltus::models::jumper_floor::JumperFloor;
    let params = Params::new(0.1, 0.9, 0.2).unwrap();
    let t = params.period();
    let mut prop = Propagator::new(JumperFloor::new(params).unwrap(), 0.0, &[-1.0, 0.0]).unwrap();
    for n in 1..=3000 {
        let mut j = [[1.0, 0.0], [0.0, 1.0]];
        let adv = prop.advance(n as f64 * t, &mut (), Some(&mut j)).unwrap();
        assert_eq!(adv.events, 0);
        let want = (-2.0 * params.gamma * t).exp();
        let got = saltus::engine::closed_form::det(&j);
        assert!(((got - want) / want).abs() < 1e-12, "period {n}: det {got}");
    }
}
