//! The Lyapunov exponents of the crowd engine (several structural modes: the engine's generic
//! tangent on the crowd model, `saltus::models::jumper_crowd`) against independent oracles: the one-mode
//! engine's closed-form Jacobians on the same one-mode scenario, Liouville's sum rule from the
//! crowd's traces in closed form, and central finite differences of the crowd engine's own
//! one-period map (run without a tangent).

use saltus::Error;
use saltus::analysis::section::map_n;
use saltus::analysis::simulate::{RunConfig, run_series};
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn example(name: &str) -> Scenario {
    let p: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name);
    Scenario::load(&p).unwrap()
}

/// A one-mode scenario forced onto the crowd engine gives the one-mode engine's exponents:
/// the same orbit, its Jacobians once in closed form (eigen-decomposed matrix exponentials)
/// and once as products of Taylor-series STMs. Measured: the largest difference of the
/// exponents per period was 8.0e-15 (grandstand) and 1.5e-13 (concert_jumping), 1000 periods
/// after 200.
#[test]
fn a_one_mode_scenario_on_the_crowd_engine_has_the_one_mode_exponents() {
    for name in ["grandstand.toml", "concert_jumping.toml"] {
        let one = example(name);
        assert!(one.modes.is_none(), "{name}");
        let crowd = one.on_crowd_engine();
        assert!(crowd.modes.is_some(), "{name}");
        let a = one.lyapunov(&one.initial, 200, 1000, &Unwatched).unwrap();
        let b = crowd
            .lyapunov(&crowd.initial, 200, 1000, &Unwatched)
            .unwrap();
        assert_ne!(a.model, b.model, "{name}: not the two engines");
        assert_eq!(a.exponents_per_period.len(), b.exponents_per_period.len());
        let worst = a
            .exponents_per_period
            .iter()
            .zip(&b.exponents_per_period)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f64, f64::max);
        eprintln!("{name}: largest exponent difference {worst:.1e} per period");
        assert!(
            worst < 1e-9,
            "{name}: {:?} vs {:?} ({worst:.1e})",
            a.exponents_per_period,
            b.exponents_per_period
        );
        assert!(
            (a.sum_rule_expected - b.sum_rule_expected).abs() < 1e-9,
            "{name}"
        );
        assert_eq!(a.regime, b.regime, "{name}");
    }
}

/// The sum of the exponents against Liouville's closed form (the mean of `trace A` from the
/// crowd's damping and the contact ratios), on both two-mode examples. Measured: 2.9e-15
/// (two_mode_tier) and 1.1e-15 (two_mode_crosscheck) per unit `tau`, 500 periods after 100.
#[test]
fn the_sum_rule_holds_with_two_modes() {
    for name in ["two_mode_tier.toml", "two_mode_crosscheck.toml"] {
        let s = example(name);
        let r = s.lyapunov(&s.initial, 100, 500, &Unwatched).unwrap();
        assert_eq!(r.exponents_per_period.len(), s.initial.len(), "{name}");
        eprintln!("{name}: sum rule error {:.1e} per tau", r.sum_rule_error);
        assert!(
            r.sum_rule_error.abs() < 1e-10,
            "{name}: {}",
            r.sum_rule_error
        );
        // The closed form by hand: -sum_j 2 zeta_j beta_j - sum_k 2 gamma_k r_k (1 + q_k) c_k.
        let sys = s.crowd_system();
        let mut expected: f64 = sys.modes.iter().map(|m| -2.0 * m.zeta * m.beta).sum();
        for (p, c) in sys.people.iter().zip(&r.contact_ratio) {
            let q: f64 = (0..sys.modes.len())
                .map(|j| p.mu[j] * p.phi[j] * p.phi[j])
                .sum();
            expected -= 2.0 * p.gamma * p.r * (1.0 + q) * c;
        }
        assert!((r.sum_rule_expected - expected).abs() < 1e-14, "{name}");
        let sum: f64 = r.exponents_per_tau.iter().sum();
        assert!(
            (sum - expected).abs() < 1e-10,
            "{name}: {sum} vs {expected}"
        );
        assert!(r.exponents_per_period[0] < 0.0, "{name}: a stable orbit");
        assert!(r.lambda1_stderr.is_some());
    }
}

/// The Jacobian of one period against central differences of the one-period map, each run by
/// `run_series` (no tangent) from `x0 +- h e_i`, on a settled state of the two-mode tier.
/// Measured: the largest column error relative to the column's max norm was 1.1e-9
/// (h = 1e-5 max(1, |x0_i|), the differences' own truncation error `O(h^2)`).
#[test]
fn the_jacobian_of_a_period_is_the_finite_differences_of_the_map() {
    let s = example("two_mode_tier.toml");
    let sys = Arc::new(s.crowd_system());
    let period = s.common_period();
    let t = period.unwrap();
    let map = |x: &[f64]| -> Vec<f64> {
        let config = RunConfig {
            transient: 0,
            periods: 1,
            samples_per_period: 0,
            ..RunConfig::default()
        };
        let r = run_series(&sys, period, 0.0, x, &config, &[], &Unwatched).unwrap();
        r.poincare[0].to_vec()
    };
    // A state on the attractor (50 periods from the scenario's start).
    let settle = RunConfig {
        transient: 49,
        periods: 1,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let x0 = run_series(&sys, period, 0.0, &s.initial, &settle, &[], &Unwatched)
        .unwrap()
        .poincare[0]
        .to_vec();
    let model = s.crowd_model().unwrap();
    let image = map_n(&model, 0.0, &x0, 1, true, &Unwatched).unwrap();
    let (x1, jac) = (image.x, image.jacobian.unwrap());
    let direct = map(&x0);
    // One period from the same state: the same pieces, so the same state to rounding.
    for (a, b) in x1.iter().zip(&direct) {
        assert!(
            (a - b).abs() <= 1e-13 * b.abs().max(1.0),
            "{x1:?} vs {direct:?}"
        );
    }
    let n = x0.len();
    assert_eq!((jac.nrows(), jac.ncols()), (n, n));
    let mut worst = 0.0f64;
    for i in 0..n {
        let h = 1e-5 * x0[i].abs().max(1.0);
        let (mut xp, mut xm) = (x0.clone(), x0.clone());
        xp[i] += h;
        xm[i] -= h;
        let (fp, fm) = (map(&xp), map(&xm));
        let fd: Vec<f64> = (0..n).map(|r| (fp[r] - fm[r]) / (2.0 * h)).collect();
        let scale = (0..n).map(|r| jac[(r, i)].abs()).fold(0.0f64, f64::max);
        let err = (0..n)
            .map(|r| (jac[(r, i)] - fd[r]).abs())
            .fold(0.0f64, f64::max);
        worst = worst.max(err / scale);
        assert!(
            err <= 1e-6 * scale,
            "column {i}: {:?} vs {fd:?} ({:.1e})",
            jac.column(i),
            err / scale
        );
    }
    eprintln!("worst relative column error {worst:.1e}");
    // Liouville on the one period: log det DP is the integral of the traces.
    let det = jac.determinant();
    let config = RunConfig {
        transient: 0,
        periods: 1,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let run = run_series(&sys, period, 0.0, &x0, &config, &[], &Unwatched).unwrap();
    let log_det = run.periods[0].log_det;
    assert!(
        (det.ln() - log_det).abs() < 1e-10 * t,
        "{} vs {log_det}",
        det.ln()
    );
}

/// Rates that share no common period have no stroboscopic map: one line saying so.
#[test]
fn rates_without_a_common_period_are_refused_in_one_line() {
    let s = example("two_beats.toml").on_crowd_engine();
    assert!(s.common_period().is_none());
    let e = s.lyapunov(&s.initial, 10, 10, &Unwatched).unwrap_err();
    assert!(matches!(e, Error::NoCommonPeriod { .. }), "{e:?}");
    let m = e.to_string();
    assert!(
        m.contains("Lyapunov exponents needs a common period") && !m.contains('\n'),
        "{m}"
    );
}
