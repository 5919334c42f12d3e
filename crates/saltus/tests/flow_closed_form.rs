//! The closed-form phase flows against a matrix exponential of the augmented linear system, and
//! flight against the ballistic parabola.

use crate::support::{contact_by_expm, rel};
use saltus::analysis::simulate::RunConfig;
use saltus::engine::closed_form::{Coefficients, PhaseFlow, det};
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::model::{Params, Phase, State};
use saltus::models::jumper_floor::run::simulate;

const GAMMAS: [f64; 6] = [0.0, 0.5, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 3.0];

fn contact(gamma: f64, omega: f64, eta: f64, tau0: f64, x0: [f64; 2]) -> PhaseFlow {
    let coef = Coefficients::new(Params::new(gamma, omega, eta).unwrap());
    PhaseFlow::new(&coef, Phase::Contact, tau0, x0[0], x0[1])
}

#[test]
fn contact_flow_matches_matrix_exponential_for_every_damping() {
    let (tau0, x0) = (0.37, [-0.4, 0.8]);
    for &gamma in &GAMMAS {
        for &omega in &[0.3, 0.9, 1.0, 1.1, 2.5] {
            for &t in &[1e-3, 0.1, 1.0, 4.0, 7.0] {
                let flow = contact(gamma, omega, 1.2, tau0, x0);
                let (want, want_stm) = contact_by_expm(gamma, omega, 1.2, tau0, x0, t);
                let got = flow.state(tau0 + t);
                let stm = flow.stm(tau0 + t);
                for i in 0..2 {
                    assert!(
                        rel(got[i], want[i]) < 1e-12,
                        "gamma {gamma} omega {omega} t {t}: x[{i}] {} vs {}",
                        got[i],
                        want[i]
                    );
                    for j in 0..2 {
                        assert!(
                            rel(stm[i][j], want_stm[i][j]) < 1e-12,
                            "stm gamma {gamma} t {t}"
                        );
                    }
                }
                // det Phi = exp(-2 gamma t)
                assert!(rel(det(&stm), (-2.0 * gamma * t).exp()) < 1e-13);
            }
        }
    }
}

#[test]
fn flow_is_continuous_in_gamma_across_critical_damping() {
    // Across gamma = 1 the change must be the derivative times the step: no seam.
    let (tau0, x0) = (0.2, [-1.3, 0.5]);
    for &t in &[0.05, 0.7, 3.0, 7.0] {
        let at = |g: f64| contact(g, 0.9, 1.0, tau0, x0).state(tau0 + t);
        let (lo, mid, hi) = (at(1.0 - 1e-9), at(1.0), at(1.0 + 1e-9));
        // Derivative in gamma from the independent oracle, by central differences.
        let d = 1e-5;
        let (xp, _) = contact_by_expm(1.0 + d, 0.9, 1.0, tau0, x0, t);
        let (xm, _) = contact_by_expm(1.0 - d, 0.9, 1.0, tau0, x0, t);
        for i in 0..2 {
            let slope = (xp[i] - xm[i]) / (2.0 * d);
            assert!(
                (hi[i] - mid[i] - slope * 1e-9).abs() < 1e-12,
                "t {t} upper seam"
            );
            assert!(
                (mid[i] - lo[i] - slope * 1e-9).abs() < 1e-12,
                "t {t} lower seam"
            );
        }
    }
}

#[test]
fn undamped_resonance_has_the_secular_term() {
    // gamma = 0, Omega = 1: z'' + z = -1 + eta cos tau. From rest at z = -1 + 0, tau0 = 0:
    // z = -1 + (eta / 2) tau sin tau (the secular solution).
    let eta = 0.3;
    let flow = contact(0.0, 1.0, eta, 0.0, [-1.0, 0.0]);
    for &t in &[0.5, 3.0, 10.0, 40.0] {
        let z = flow.state(t)[0];
        let want = -1.0 + 0.5 * eta * t * t.sin();
        assert!((z - want).abs() < 1e-12 * (1.0 + t), "t {t}: {z} vs {want}");
    }
    // Near resonance the flow agrees with the matrix exponential too.
    for &omega in &[1.0 - 1e-8, 1.0 + 1e-8, 1.0 - 1e-3] {
        let flow = contact(0.0, omega, eta, 0.4, [-0.7, 0.2]);
        let (want, _) = contact_by_expm(0.0, omega, eta, 0.4, [-0.7, 0.2], 20.0);
        let got = flow.state(20.4);
        assert!(rel(got[0], want[0]) < 1e-11 && rel(got[1], want[1]) < 1e-11);
    }
}

#[test]
fn flight_is_exactly_ballistic() {
    // In every flight of a period-2 run, u1 = z + eta cos(Omega tau) is the parabola through the
    // take-off state with u1'' = -1.
    let params = Params::new(0.1, 0.9, 1.8).unwrap();
    let config = RunConfig {
        transient: 50,
        periods: 10,
        samples_per_period: 256,
        ..RunConfig::default()
    };
    let run = simulate(params, State::at_rest(0.0), &config, &Unwatched).unwrap();
    let mut checked = 0;
    for pair in run.events.windows(2) {
        let (up, down) = (pair[0], pair[1]);
        if up.kind != saltus::engine::events::EventKind::TakeOff {
            continue;
        }
        let w = params.omega;
        let u1_0 = up.z + params.eta * (w * up.tau).cos();
        let u1d_0 = up.zdot - params.eta * w * (w * up.tau).sin();
        for s in run
            .samples
            .iter()
            .filter(|s| s.tau > up.tau && s.tau < down.tau)
        {
            let dt = s.tau - up.tau;
            let want = u1_0 + u1d_0 * dt - 0.5 * dt * dt;
            assert!((s.u1 - want).abs() < 1e-12, "u1 {} vs {want}", s.u1);
            assert_eq!(s.f, 0.0);
            checked += 1;
        }
    }
    assert!(checked > 500, "only {checked} flight samples");
}
