//! The automatic transient of sweeps, against the exact period-1 and period-2 orbits found by
//! Newton shooting and the first period doubling found by continuation.

use crate::support::paper::image;
use saltus::analysis::simulate::MAX_TRANSIENT;
use saltus::engine::watch::Unwatched;
use saltus::error::Error;
use saltus::models::jumper_floor::lyapunov::CHAOS_THRESHOLD;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::orbit;
use saltus::models::jumper_floor::sweep::{
    AutoTransient, Direction, Regime, SweepConfig, SweepParam, SweepPoint, TransientEnd, sweep,
    sweep_with,
};

/// The first period doubling at Omega = 0.9, gamma = 0.1 (continuation of the period-1 branch,
/// confirmed independently): the period-1 orbit is stable below it, and its multiplier tends to
/// -1 there, so the convergence onto it slows down.
const FIRST_DOUBLING: f64 = 1.582_669_805_2;

const AUTO: Option<AutoTransient> = Some(AutoTransient { cap: 20_000 });

/// The paper's sweep in eta at gamma = 0.1, Omega = 0.9.
fn eta_sweep(from: f64, to: f64, steps: usize, direction: Direction) -> SweepConfig {
    let base = Params::new(0.1, 0.9, 1.0).unwrap();
    SweepConfig::paper(SweepParam::Eta, base, (from, to, steps), direction)
}

fn params(eta: f64) -> Params {
    Params::new(0.1, 0.9, eta).unwrap()
}

/// The largest distance from a kept Poincare point to the nearest point of `orbit`.
fn distance_to(points: &[[f64; 2]], orbit: &[[f64; 2]]) -> f64 {
    points
        .iter()
        .map(|p| {
            orbit
                .iter()
                .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// The points of the period-`n` orbit through the exact fixed point of `P^n` near `guess`.
fn exact_orbit(eta: f64, n: u32, guess: [f64; 2]) -> (orbit::Orbit, Vec<[f64; 2]>) {
    let o = orbit::find(params(eta), n, guess, 1e-12, 50, &Unwatched).unwrap();
    assert_eq!(o.minimal_period, n, "eta {eta}");
    assert!(o.stable(), "eta {eta}: {:?}", o.multipliers);
    let points = (0..n).map(|k| image(params(eta), o.x, k)).collect();
    (o, points)
}

/// Down from the period-2 branch (above the doubling) into the period-1 range: 200 periods leave
/// the orbit still alternating at 1.567 (the bug), the automatic transient runs on until it has
/// converged onto the exact period-1 orbit.
#[test]
fn below_the_first_doubling_the_automatic_transient_labels_p1_where_200_periods_say_p2() {
    let config = eta_sweep(1.567, 1.667, 11, Direction::Down);
    let fixed = sweep(&config, &|| {}).unwrap();
    let at = |points: &[SweepPoint]| points.last().cloned().unwrap();
    let bug = at(&fixed.down);
    assert_eq!(bug.value, 1.567);
    assert_eq!(bug.regime, Regime::Periodic(2), "the bug, shown");
    assert_eq!(bug.transient_used, 200);
    assert_eq!(bug.transient_end, TransientEnd::Fixed);

    let auto = sweep_with(&config, AUTO, &|| {}).unwrap();
    assert_eq!(auto.auto_transient, AUTO);
    for p in &auto.down {
        // Every label is on the right side of the exact doubling.
        let n = if p.value < FIRST_DOUBLING { 1 } else { 2 };
        assert_eq!(p.regime, Regime::Periodic(n), "eta {}", p.value);
        assert!(p.settled && p.transient_end == TransientEnd::Periodic);
        assert!(p.transient_used > 200 && p.transient_used < 20_000);
    }
    let p = at(&auto.down);
    let (o, exact) = exact_orbit(1.567, 1, p.poincare[0]);
    // The reason for the slow convergence: a multiplier near -1.
    let mu = o.multipliers[0];
    assert!(mu[1] == 0.0 && mu[0] < -0.95, "{mu:?}");
    let d = distance_to(&p.poincare, &exact);
    assert!(d < 1e-6, "{d}");
    // After 200 periods the points still alternate about that orbit farther than the tolerance.
    assert!(distance_to(&bug.poincare, &exact) > config.tolerance);
    eprintln!(
        "eta 1.567: {} periods of transient, multiplier {:.5}, distance to the P1 orbit {d:.1e} \
         (after 200 periods: {:.1e}, labelled {})",
        p.transient_used,
        mu[0],
        distance_to(&bug.poincare, &exact),
        bug.regime.label()
    );
}

/// A period-2 value settles by convergence onto the exact period-2 orbit, and a chaotic one by
/// its Lyapunov estimate, both well before the cap.
#[test]
fn p2_settles_by_convergence_and_chaos_by_its_lyapunov_estimate() {
    let s = sweep_with(&eta_sweep(1.8, 2.2, 2, Direction::Up), AUTO, &|| {}).unwrap();
    let (p2, chaos) = (&s.up[0], &s.up[1]);
    assert_eq!(p2.regime, Regime::Periodic(2));
    assert_eq!(p2.transient_end, TransientEnd::Periodic);
    assert!(
        p2.settled && p2.transient_used <= 1000,
        "{}",
        p2.transient_used
    );
    let (_, exact) = exact_orbit(1.8, 2, p2.poincare[0]);
    assert!(distance_to(&p2.poincare, &exact) < 1e-6);

    assert_eq!(chaos.value, 2.2);
    assert_eq!(chaos.regime, Regime::Chaotic);
    assert_eq!(chaos.transient_end, TransientEnd::Lyapunov);
    assert!(chaos.settled && chaos.transient_used <= 2000);
    assert!(chaos.lambda1 > CHAOS_THRESHOLD);
    eprintln!(
        "eta 1.8: {} periods (P2); eta 2.2: {} periods (chaotic, lambda1 {:.3})",
        p2.transient_used, chaos.transient_used, chaos.lambda1
    );
}

/// The kept periods after an automatic transient are those after a fixed transient of the
/// periods it used: only the length of the transient changes.
#[test]
fn sweeps_keep_what_a_fixed_transient_of_the_periods_used_keeps() {
    let config = eta_sweep(1.575, 1.6, 2, Direction::Up);
    let auto = sweep_with(&config, AUTO, &|| {}).unwrap();
    let first = &auto.up[0];
    assert!(first.transient_used > 200);
    let fixed = sweep(
        &SweepConfig {
            transient: first.transient_used,
            ..config
        },
        &|| {},
    )
    .unwrap();
    assert_eq!(
        SweepPoint {
            settled: true,
            transient_end: TransientEnd::Fixed,
            ..first.clone()
        },
        fixed.up[0]
    );
}

/// Just below the doubling the multiplier is within 1e-3 of -1: a cap of 1000 periods is reached
/// unsettled, and the point says so.
#[test]
fn sweeps_record_a_transient_that_reached_its_cap() {
    let config = eta_sweep(1.5826, 1.6, 2, Direction::Up);
    let s = sweep_with(&config, Some(AutoTransient { cap: 1000 }), &|| {}).unwrap();
    let p = &s.up[0];
    assert!(!p.settled);
    assert_eq!(p.transient_end, TransientEnd::Cap);
    assert_eq!(p.transient_used, 1000);
    // A cap equal to the fixed transient leaves no room at all.
    let s = sweep_with(&config, Some(AutoTransient { cap: 200 }), &|| {}).unwrap();
    assert!(s.up.iter().all(|p| p.transient_used == 200 && !p.settled));
}

#[test]
fn sweeps_reject_a_cap_below_the_transient_or_above_the_limit() {
    let config = eta_sweep(1.5, 1.6, 2, Direction::Up);
    let below = sweep_with(&config, Some(AutoTransient { cap: 199 }), &|| {});
    assert!(matches!(
        below,
        Err(Error::InvalidParameter {
            name: "transient cap",
            ..
        })
    ));
    let above = sweep_with(
        &config,
        Some(AutoTransient {
            cap: MAX_TRANSIENT + 1,
        }),
        &|| {},
    );
    assert!(matches!(above, Err(Error::TooLarge { .. })));
    assert!(config.validate_with(AUTO).is_ok());
    assert_eq!(AutoTransient::default(), AUTO.unwrap());
}

#[test]
fn sweeps_with_an_automatic_transient_give_the_same_bytes_at_any_thread_count() {
    let config = eta_sweep(2.15, 2.35, 5, Direction::Both);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let a = one.install(|| sweep_with(&config, AUTO, &|| {}).unwrap());
    let b = sweep_with(&config, AUTO, &|| {}).unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

/// The second period doubling, where the period-2 orbit's multiplier crosses -1: bisection on
/// the multipliers of the exact orbit from Newton shooting.
fn second_doubling() -> f64 {
    let s = sweep(&eta_sweep(1.8, 1.81, 2, Direction::Up), &|| {}).unwrap();
    let mut x = s.up[0].poincare[0];
    let below = |eta: f64, x: &mut [f64; 2]| {
        let o = orbit::find(params(eta), 2, *x, 1e-12, 50, &Unwatched).unwrap();
        assert_eq!(o.minimal_period, 2);
        *x = o.x;
        let m = o.multipliers[0];
        // A real multiplier beyond -1 once it has doubled.
        !(m[1] == 0.0 && m[0] < -1.0)
    };
    let (mut lo, mut hi) = (1.8, 1.98);
    assert!(below(lo, &mut x));
    let mut y = x;
    assert!(!below(hi, &mut y));
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        let mut y = x;
        if below(mid, &mut y) {
            lo = mid;
            x = y;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// On the paper's grid (steps of 0.001) the labels of an automatic transient change exactly once
/// each way across the first two doublings, between the grid values that bracket them, while the
/// fixed 200 periods put the change 0.015 and 0.009 early (and add spurious long-period values).
#[test]
fn sweeps_with_the_automatic_transient_bracket_the_exact_doublings() {
    let second = second_doubling();
    assert!((second - 1.942).abs() < 5e-4, "{second}");
    for (from, to, steps, exact, before, after) in [
        (1.55, 1.65, 101, FIRST_DOUBLING, "P1", "P2"),
        (1.92, 1.96, 41, second, "P2", "P4"),
    ] {
        let config = eta_sweep(from, to, steps, Direction::Both);
        let fixed = sweep(&config, &|| {}).unwrap();
        let early = &fixed.transitions[0];
        assert_eq!((early.from.as_str(), early.to.as_str()), (before, after));
        assert!(early.between[1] < exact - 0.005, "{early:?}");

        let s = sweep_with(&config, AUTO, &|| {}).unwrap();
        assert!(s.up.iter().chain(&s.down).all(|p| p.settled));
        let changes: Vec<(Direction, &str, &str)> = s
            .transitions
            .iter()
            .map(|t| (t.direction, t.from.as_str(), t.to.as_str()))
            .collect();
        assert_eq!(
            changes,
            [
                (Direction::Up, before, after),
                (Direction::Down, after, before)
            ]
        );
        for t in &s.transitions {
            assert!(
                t.between[0] <= exact && exact <= t.between[1],
                "{t:?} vs {exact}"
            );
            assert!(t.between[1] - t.between[0] < 0.001 + 1e-12);
        }
    }
}
