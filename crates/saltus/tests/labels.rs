//! Regime labels follow from the contact/flight history, and every analysis labels a point the
//! same way (one classification, one standard error of lambda1).

use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::lyapunov::{Classified, classify_run, exponents};
use saltus::models::jumper_floor::map::{Axis, MapConfig, compute_rows};
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;
use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, SweepParam, sweep};

fn poincare_only(transient: u64, periods: u64) -> RunConfig {
    RunConfig::poincare_only(transient, periods, Admissibility::default(), 1e-6)
}

/// Regression: `simulate --eta 1 --z0 0 --zdot0 100 --transient 0 --periods 5` was labelled
/// `bobbing (no flight)` with a flight fraction of 1.
#[test]
fn a_run_in_the_air_the_whole_time_is_airborne_not_bobbing() {
    let p = Params::new(0.1, 0.9, 1.0).unwrap();
    let start = State::new(0.0, 0.0, 100.0).unwrap();
    // Oracle: launched at z' = 100 the body rises until tau ~ 100 (u1' = 100 - tau, the floor's
    // velocity is at most eta Omega = 0.9), so z and z' stay positive and h = z + 2 gamma z' > 0
    // over the 5 kept periods (tau < 35): flight throughout.
    let t = p.period();
    assert!(5.0 * t < 99.0 - 0.9);
    let cfg = poincare_only(0, 5);
    let run = simulate(p, start, &cfg, &Unwatched).unwrap();
    assert!(run.events.is_empty());
    assert_eq!(run.summary.flight_fraction, 1.0);
    assert_eq!(classify_run(&run), Classified::Airborne);
    assert_eq!(classify_run(&run).description(), "airborne (no contact)");
    let e = exponents(p, start, &cfg, &Unwatched).unwrap();
    assert_eq!(e.history.contact_time, 0.0);
    assert!((e.history.flight_time - 5.0 * t).abs() < 1e-9 * t);
    assert_eq!(e.classify(1e-6), Classified::Airborne);
    assert_ne!(Classified::Airborne.code(), Classified::Bobbing.code());
}

/// Regression: `sweep --param eta --from 50 --to 100 --steps 3 --keep 10` labelled eta = 50
/// `bobbing` with a jump height of 6182.
#[test]
fn a_sweep_value_without_contact_is_airborne_not_bobbing() {
    let base = Params::new(0.1, 0.9, 50.0).unwrap();
    let s = sweep(
        &SweepConfig {
            param: SweepParam::Eta,
            from: 50.0,
            to: 100.0,
            steps: 3,
            direction: Direction::Up,
            base,
            transient: 200,
            keep: 10,
            admissibility: Admissibility::default(),
            tolerance: 1e-6,
        },
        &|| {},
    )
    .unwrap();
    // Oracle: the same trajectory by simulate (the first value starts from rest), whose
    // per-period statistics say whether any contact happened.
    let run = simulate(
        base,
        State::at_rest(0.0),
        &poincare_only(200, 10),
        &Unwatched,
    )
    .unwrap();
    let contact: f64 = run.periods.iter().map(|s| s.contact_time).sum();
    assert_eq!(contact, 0.0, "the oracle run must be all flight");
    assert!(run.summary.z_max > 1000.0);
    assert_eq!(s.up[0].regime, Classified::Airborne);
    // The other two values touch the floor: they are jumping, never bobbing or airborne.
    for p in &s.up[1..] {
        assert!(p.f_min < 0.0 && p.events_per_period > 0.0);
        assert!(!matches!(
            p.regime,
            Classified::Bobbing | Classified::Airborne
        ));
    }
    // A map cell at the same point says the same.
    let cells = compute_rows(&map_at(50.0, 10), 0..1, &|| {}).unwrap();
    assert_eq!(cells[0][0].regime, Classified::Airborne);
    assert_eq!(cells[0][0].regime.code(), 102);
}

/// A fresh map whose first column is `eta`, at Omega = 0.9, 0.95.
fn map_at(eta: f64, keep: u64) -> MapConfig {
    MapConfig {
        x: Axis {
            param: SweepParam::Eta,
            from: eta,
            to: eta + 1.0,
            n: 2,
        },
        y: Axis {
            param: SweepParam::Omega,
            from: 0.9,
            to: 0.95,
            n: 2,
        },
        base: Params::new(0.1, 0.9, eta).unwrap(),
        transient: 200,
        keep,
        fresh: true,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    }
}

/// Block means of the per-period terms `log |R_00|` of a Gram-Schmidt QR of the tangent maps,
/// written out here independently of the library: blocks of `n / 10` periods (at least 1),
/// incomplete last block left out; returns (mean, standard error).
fn lambda1_by_hand(jacobians: &[[[f64; 2]; 2]]) -> (f64, f64) {
    let mut v = [1.0, 0.0];
    let mut terms = Vec::new();
    for j in jacobians {
        let w = [
            j[0][0] * v[0] + j[0][1] * v[1],
            j[1][0] * v[0] + j[1][1] * v[1],
        ];
        let r = w[0].hypot(w[1]);
        terms.push(r.ln());
        v = [w[0] / r, w[1] / r];
    }
    let n = terms.len();
    let block = (n / 10).max(1);
    let means: Vec<f64> = terms
        .chunks_exact(block)
        .map(|c| c.iter().sum::<f64>() / block as f64)
        .collect();
    let m = means.len() as f64;
    let mean_of_means = means.iter().sum::<f64>() / m;
    let var = means
        .iter()
        .map(|x| (x - mean_of_means).powi(2))
        .sum::<f64>()
        / (m - 1.0);
    (terms.iter().sum::<f64>() / n as f64, (var / m).sqrt())
}

/// Regression: sweeps computed the standard error of lambda1 from blocks of `keep / 10` periods
/// and `exponents` (maps, basins, `saltus lyapunov`) from 10 blocks with the remainder in the
/// last one, so a sweep and a map could label the same point differently.
#[test]
fn sweep_and_map_label_the_same_point_the_same_way() {
    // 25 kept periods: not a multiple of 10, where the two block layouts differed.
    let keep = 25;
    for eta in [0.2, 1.0, 1.8, 2.2, 2.5] {
        let base = Params::new(0.1, 0.9, eta).unwrap();
        let s = sweep(
            &SweepConfig {
                param: SweepParam::Eta,
                from: eta,
                to: eta + 1.0,
                steps: 2,
                direction: Direction::Up,
                base,
                transient: 200,
                keep,
                admissibility: Admissibility::default(),
                tolerance: 1e-6,
            },
            &|| {},
        )
        .unwrap();
        let cell = compute_rows(&map_at(eta, keep), 0..1, &|| {}).unwrap()[0][0].clone();
        let e = exponents(
            base,
            State::at_rest(0.0),
            &poincare_only(200, keep),
            &Unwatched,
        )
        .unwrap();
        let run = simulate(
            base,
            State::at_rest(0.0),
            &poincare_only(200, keep),
            &Unwatched,
        )
        .unwrap();
        let jac: Vec<_> = run.periods.iter().map(|p| p.jacobian).collect();
        let (l1, se) = lambda1_by_hand(&jac);
        assert!(
            (e.exponents_per_period[0] - l1).abs() < 1e-9,
            "eta {eta}: {:?} {l1} {}",
            e.exponents_per_period,
            s.up[0].lambda1
        );
        assert!(
            (e.lambda1_stderr_per_period - se).abs() <= 1e-9 * se.max(1e-3),
            "eta {eta}: stderr {} vs {se}",
            e.lambda1_stderr_per_period
        );
        assert_eq!(
            s.up[0].lambda1,
            cell.lambda1,
            "eta {eta}: {:?} {:?}",
            s.up[0].poincare.last(),
            e.poincare.last()
        );
        assert_eq!(s.up[0].regime, cell.regime, "eta {eta}");
        assert_eq!(e.classify(1e-6), cell.regime, "eta {eta}");
        assert_eq!(classify_run(&run), cell.regime, "eta {eta}");
    }
}
