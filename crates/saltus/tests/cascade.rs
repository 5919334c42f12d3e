//! The cascade as continuation assembles it: each level on the branch born at the previous one,
//! every listed bifurcation verified, closed branches stopped, each point reported once.

use crate::support::paper::image;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::continuation::{
    BifurcationKind, BranchEnd, CascadeEnd, Continuation, ContinuationConfig, VERIFY_TOL,
    continue_orbit, verify_bifurcation,
};
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::orbit::find;
use saltus::models::jumper_floor::run::simulate;
use saltus::models::jumper_floor::sweep::SweepParam;

const FEIGENBAUM: f64 = 4.669_201_609;

fn run(omega: f64, depth: u32, children_to_first_doubling: bool) -> Continuation {
    let base = Params::new(0.1, omega, 0.1).unwrap();
    // The start the CLI takes: the attractor from rest after 2000 periods.
    let settle = RunConfig {
        transient: 2000,
        periods: 1,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let start = simulate(base, State::at_rest(0.0), &settle, &Unwatched)
        .unwrap()
        .poincare[0]
        .xy();
    let cfg = ContinuationConfig {
        param: SweepParam::Eta,
        from: 0.1,
        to: 2.2,
        base,
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: depth,
        reverse: false,
        children_to_first_doubling,
    };
    continue_orbit(&cfg, start, &Unwatched).unwrap()
}

/// The multipliers of the period-`n` orbit at `eta` found by an independent Newton solve from `x`.
fn multipliers_at(omega: f64, eta: f64, n: u32, x: [f64; 2]) -> Option<[[f64; 2]; 2]> {
    let p = Params::new(0.1, omega, eta).unwrap();
    find(p, n, x, 1e-12, 60, &Unwatched)
        .ok()
        .map(|o| o.multipliers)
}

fn distance_to_minus_one(mu: [[f64; 2]; 2]) -> f64 {
    mu.iter()
        .map(|m| (m[0] + 1.0).hypot(m[1]))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn every_listed_doubling_has_a_multiplier_at_minus_one() {
    for b in run(0.9, 3, false)
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
    {
        assert!(b.check <= VERIFY_TOL, "{b:?}");
        let mu = multipliers_at(0.9, b.value, b.period, b.x).expect("the orbit exists");
        assert!(
            distance_to_minus_one(mu) < 1e-4,
            "{} at {}: {mu:?}",
            b.period,
            b.value
        );
    }
}

#[test]
fn regression_a_false_doubling_candidate_is_rejected() {
    // `continue --omega 0.9 --from 0.1 --to 2.2 --switch-depth 3` had listed a P8 -> P16
    // doubling at eta = 2.0065812594 with multipliers (-0.597, -0.006): a sign change of
    // det(DP + I) where DP jumps at a grazing. The true one is at 2.0069605706.
    let c = run(0.9, 3, false);
    let p8 = c
        .branches
        .iter()
        .find(|b| b.period == 8)
        .expect("a P8 branch");
    let x_near = |v: f64| {
        p8.points
            .iter()
            .min_by(|a, b| (a.value - v).abs().total_cmp(&(b.value - v).abs()))
            .unwrap()
            .x
    };
    let candidate = |value: f64| saltus::models::jumper_floor::continuation::Bifurcation {
        kind: BifurcationKind::PeriodDoubling,
        branch: 0,
        value,
        period: 8,
        x: x_near(value),
        multipliers: [[0.0; 2]; 2],
        check: f64::NAN,
    };
    let mut false_one = candidate(2.0065812594);
    assert!(
        !verify_bifurcation(&c.config, &mut false_one),
        "{false_one:?}"
    );
    assert!(false_one.check > 10.0 * VERIFY_TOL, "{false_one:?}");
    // The independent solve agrees: no multiplier near -1 there.
    let mu = multipliers_at(0.9, false_one.value, 8, false_one.x).unwrap();
    assert!(distance_to_minus_one(mu) > 10.0 * VERIFY_TOL, "{mu:?}");
    let mut true_one = candidate(2.0069605706);
    assert!(verify_bifurcation(&c.config, &mut true_one), "{true_one:?}");
    // Every candidate the run itself rejected fails the same independent test.
    for b in &c.unconfirmed {
        if let Some(mu) = multipliers_at(0.9, b.value, b.period, b.x) {
            assert!(
                distance_to_minus_one(mu) > 1e-2,
                "{} at {}: {mu:?}",
                b.period,
                b.value
            );
        }
    }
}

#[test]
fn a_closed_branch_is_stopped_and_each_bifurcation_reported_once() {
    // At Omega = 1.0 the period-4 branch is a closed loop; it was traced to the 5000-point cap
    // and the JSON listed the same two folds hundreds of times (666 entries).
    let c = run(1.0, 3, false);
    assert!(
        c.branches.iter().any(|b| b.end == BranchEnd::Closed),
        "{:?}",
        c.branches
            .iter()
            .map(|b| (b.period, b.end))
            .collect::<Vec<_>>()
    );
    assert!(c.branches.iter().all(|b| b.points.len() < 5000));
    for (i, a) in c.bifurcations.iter().enumerate() {
        for b in &c.bifurcations[i + 1..] {
            let same = a.kind == b.kind
                && a.period == b.period
                && (a.value - b.value).abs() < 1e-8 * a.value.abs().max(1.0);
            assert!(!same, "reported twice: {a:?}");
        }
    }
    assert!(
        c.bifurcations.len() < 40,
        "{} bifurcations",
        c.bifurcations.len()
    );
}

#[test]
fn the_cascade_follows_the_branch_born_at_each_doubling_not_another_family() {
    // At Omega = 1.0 two stable period-2 families coexist; the second joins the first only
    // through folds. The cascade must not take the other family's doubling as its next level.
    let c = run(1.0, 3, false);
    let cascade = c.cascade();
    assert!(cascade.doublings.len() >= 2, "{cascade:?}");
    let (pd1, pd2) = (&cascade.doublings[0], &cascade.doublings[1]);
    assert_eq!((pd1.period, pd2.period), (1, 2));
    // Level 2 lies on the branch switched onto at level 1 ...
    let id1 = c
        .bifurcations
        .iter()
        .position(|b| b == pd1)
        .expect("level 1 is listed");
    assert_eq!(c.branches[pd2.branch].parent, Some(id1));
    // ... and is the first doubling or fold met along that branch's arc.
    let first = c.branches[pd2.branch]
        .bifurcations
        .iter()
        .map(|&k| &c.bifurcations[k])
        .find(|b| {
            matches!(
                b.kind,
                BifurcationKind::PeriodDoubling | BifurcationKind::Fold
            )
        })
        .unwrap();
    assert_eq!(first, pd2);
    // The period-4 branch born there folds back before doubling: the cascade is incomplete.
    assert!(
        matches!(cascade.end, CascadeEnd::Fold { period: 4, .. }),
        "{:?}",
        cascade.end
    );
    // The other family's doublings are reported as such.
    let others: Vec<f64> = cascade
        .others
        .iter()
        .filter(|b| b.period == 2)
        .map(|b| b.value)
        .collect();
    assert!(!others.is_empty(), "{cascade:?}");

    // The oracle: at eta = 1.5 two distinct stable period-2 orbits exist, one on each family,
    // and a simulation started on each stays on it.
    let p2 = &c.branches[pd2.branch];
    let fold_arc = p2
        .points
        .iter()
        .position(|q| q.value > 2.0)
        .expect("the branch runs up to the fold near 2.05");
    let near = |pts: &[saltus::models::jumper_floor::continuation::BranchPoint]| {
        pts.iter()
            .min_by(|a, b| (a.value - 1.5).abs().total_cmp(&(b.value - 1.5).abs()))
            .unwrap()
            .x
    };
    let params = Params::new(0.1, 1.0, 1.5).unwrap();
    let a = find(
        params,
        2,
        near(&p2.points[..fold_arc]),
        1e-12,
        60,
        &Unwatched,
    )
    .unwrap();
    let b = find(
        params,
        2,
        near(&p2.points[fold_arc..]),
        1e-12,
        60,
        &Unwatched,
    )
    .unwrap();
    assert!(
        a.stable() && b.stable(),
        "{:?} {:?}",
        a.multipliers,
        b.multipliers
    );
    let gap = (a.x[0] - b.x[0]).hypot(a.x[1] - b.x[1]);
    let other_point = image(params, b.x, 1);
    let gap2 = (a.x[0] - other_point[0]).hypot(a.x[1] - other_point[1]);
    assert!(
        gap.min(gap2) > 1e-3,
        "the two families are one orbit: {a:?} {b:?}"
    );
    for o in [&a, &b] {
        let run = simulate(
            params,
            State {
                tau: 0.0,
                z: o.x[0],
                zdot: o.x[1],
            },
            &RunConfig {
                transient: 100,
                periods: 50,
                samples_per_period: 0,
                ..RunConfig::default()
            },
            &Unwatched,
        )
        .unwrap();
        assert_eq!(run.summary.period, 2);
        let last = run.poincare[run.poincare.len() - 1]; // period 150: even, as tau = 0
        assert!((last.z - o.x[0]).hypot(last.zdot - o.x[1]) < 1e-8);
    }
}

#[test]
fn six_levels_down_the_ratios_approach_feigenbaum() {
    let c = run(0.9, 5, true);
    let cascade = c.cascade();
    let periods: Vec<u32> = cascade.doublings.iter().map(|b| b.period).collect();
    assert_eq!(periods, [1, 2, 4, 8, 16, 32], "{cascade:?}");
    for b in &cascade.doublings {
        let mu = multipliers_at(0.9, b.value, b.period, b.x).expect("the orbit exists");
        assert!(
            distance_to_minus_one(mu) < 1e-4,
            "{} at {}: {mu:?}",
            b.period,
            b.value
        );
    }
    // Values increase level by level, and the last ratios close in on 4.669.
    assert!(
        cascade
            .doublings
            .windows(2)
            .all(|w| w[0].value < w[1].value)
    );
    let r = cascade.ratios();
    let off: Vec<f64> = r.iter().map(|x| (x - FEIGENBAUM).abs()).collect();
    let n = off.len();
    assert!(off[n - 1] < off[n - 2] && off[n - 2] < off[n - 3], "{r:?}");
    assert!(off[n - 1] < 0.2, "{r:?}");
    let acc = cascade.accumulation().unwrap();
    let last = cascade.doublings.last().unwrap().value;
    assert!(acc > last && acc - last < 1e-3, "{acc} after {last}");
}
