//! Periodic orbits and continuation: Newton, multipliers, period doublings, folds and grazing.

use crate::support::paper::image;
use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::bobbing::{grazing_eta, steady_state};
use saltus::models::jumper_floor::continuation::{
    BifurcationKind, ContinuationConfig, continue_orbit,
};
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::orbit::{find, find_traced};
use saltus::models::jumper_floor::run::simulate;
use saltus::models::jumper_floor::sweep::{Direction, Regime, SweepConfig, SweepParam, sweep};

fn attractor(params: Params, n: u64) -> [f64; 2] {
    let run = simulate(
        params,
        State::at_rest(0.0),
        &RunConfig {
            transient: 2000,
            periods: n,
            samples_per_period: 0,
            ..RunConfig::default()
        },
        &Unwatched,
    )
    .unwrap();
    run.poincare.last().unwrap().xy()
}

#[test]
fn newton_residuals_fall_quadratically() {
    for (eta, n) in [(1.0, 1), (1.8, 2), (2.3, 4)] {
        let p = Params::new(0.1, 0.9, eta).unwrap();
        let x = attractor(p, n);
        let mut trace = Vec::new();
        find_traced(
            p,
            n as u32,
            [x[0] + 0.05, x[1] - 0.05],
            1e-13,
            30,
            &mut trace,
            &Unwatched,
        )
        .unwrap();
        // Each residual above the rounding floor is at most C times the square of the previous.
        let pairs: Vec<_> = trace.windows(2).filter(|w| w[1] > 1e-12).collect();
        assert!(!pairs.is_empty(), "eta {eta}: {trace:?}");
        for w in pairs {
            assert!(w[1] <= 50.0 * w[0] * w[0], "eta {eta}: {trace:?}");
        }
        assert!(*trace.last().unwrap() <= 1e-13);
    }
}

/// Eigenvalues of a 2x2 matrix from the quadratic formula in complex arithmetic (written here,
/// separately from the library's).
fn eig(m: [[f64; 2]; 2]) -> [(f64, f64); 2] {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = tr * tr / 4.0 - det;
    if disc >= 0.0 {
        [(tr / 2.0 + disc.sqrt(), 0.0), (tr / 2.0 - disc.sqrt(), 0.0)]
    } else {
        [(tr / 2.0, (-disc).sqrt()), (tr / 2.0, -(-disc).sqrt())]
    }
}

#[test]
fn multipliers_match_the_eigenvalues_of_a_finite_difference_jacobian() {
    for (eta, n) in [(1.0, 1u32), (1.8, 2), (1.97, 4)] {
        let p = Params::new(0.1, 0.9, eta).unwrap();
        let o = find(p, n, attractor(p, u64::from(n)), 1e-13, 30, &Unwatched).unwrap();
        let d = 1e-6;
        let mut j = [[0.0; 2]; 2];
        for c in 0..2 {
            let mut xp = o.x;
            let mut xm = o.x;
            xp[c] += d;
            xm[c] -= d;
            let (fp, fm) = (image(p, xp, n), image(p, xm, n));
            for r in 0..2 {
                j[r][c] = (fp[r] - fm[r]) / (2.0 * d);
            }
        }
        let mut fd: Vec<(f64, f64)> = eig(j).to_vec();
        let mut exact: Vec<(f64, f64)> = o.multipliers.iter().map(|m| (m[0], m[1])).collect();
        let key = |a: &(f64, f64)| (a.0, a.1);
        fd.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
        exact.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
        for (a, b) in fd.iter().zip(&exact) {
            assert!(
                (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6,
                "eta {eta}: {fd:?} vs {exact:?}"
            );
        }
        // Their product is det DP = exp(-2 gamma t_contact).
        let prod =
            o.multipliers[0][0] * o.multipliers[1][0] - o.multipliers[0][1] * o.multipliers[1][1];
        assert!((prod - (-0.2 * o.contact_time).exp()).abs() < 1e-12);
    }
}

fn continuation(from: f64, to: f64, reverse: bool, depth: u32) -> ContinuationConfig {
    ContinuationConfig {
        param: SweepParam::Eta,
        from,
        to,
        base: Params::new(0.1, 0.9, 1.0).unwrap(),
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: depth,
        reverse,
        children_to_first_doubling: false,
    }
}

#[test]
fn grazing_is_located_at_the_closed_form_value() {
    for omega in [0.9, 1.0, 1.1] {
        let mut cfg = continuation(0.1, 0.6, false, 0);
        cfg.base.omega = omega;
        let p0 = Params::new(0.1, omega, 0.1).unwrap();
        let c = continue_orbit(&cfg, steady_state(&p0, 0.0).unwrap(), &Unwatched).unwrap();
        let g = c
            .bifurcations
            .iter()
            .find(|b| b.kind == BifurcationKind::Grazing)
            .expect("a grazing");
        let want = grazing_eta(omega, 0.1).unwrap();
        assert!(
            (g.value - want).abs() < 1e-10,
            "Omega {omega}: {} vs {want}",
            g.value
        );
    }
}

#[test]
fn period_doublings_lie_within_one_sweep_step_of_the_sweep_transition() {
    let p0 = Params::new(0.1, 0.9, 0.1).unwrap();
    let c = continue_orbit(
        &continuation(0.1, 2.0, false, 1),
        steady_state(&p0, 0.0).unwrap(),
        &Unwatched,
    )
    .unwrap();
    let pd: Vec<f64> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .map(|b| b.value)
        .collect();
    assert!(pd.len() >= 2, "{pd:?}");
    // A brute-force sweep with a transient long enough for the slow convergence near a doubling.
    for (&v, n) in pd.iter().zip([1usize, 2]) {
        let step = 0.001;
        let s = sweep(
            &SweepConfig {
                param: SweepParam::Eta,
                from: (v / step).round() * step - 0.01,
                to: (v / step).round() * step + 0.01,
                steps: 21,
                direction: Direction::Up,
                base: Params::new(0.1, 0.9, 1.0).unwrap(),
                transient: 20_000,
                keep: 32,
                admissibility: Admissibility::default(),
                tolerance: 1e-6,
            },
            &|| {},
        )
        .unwrap();
        let t = s
            .transitions
            .iter()
            .find(|t| t.from == format!("P{n}"))
            .unwrap_or_else(|| panic!("no transition out of P{n} near {v}"));
        assert!(
            t.between[0] - step <= v && v <= t.between[1] + step,
            "P{n} doubling at {v}, sweep {t:?}"
        );
        assert!(s.up.iter().any(|p| p.regime == Regime::Periodic(2 * n)));
    }
}

#[test]
fn continuation_round_trips_across_the_folds() {
    let p0 = Params::new(0.1, 0.9, 0.1).unwrap();
    let start = steady_state(&p0, 0.0).unwrap();
    let fwd = continue_orbit(&continuation(0.1, 0.45, false, 0), start, &Unwatched).unwrap();
    let folds = |c: &saltus::models::jumper_floor::continuation::Continuation| -> Vec<f64> {
        let mut v: Vec<f64> = c
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::Fold)
            .map(|b| b.value)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let f1 = folds(&fwd);
    assert_eq!(f1.len(), 2, "{:?}", fwd.bifurcations);
    // Between the folds three period-1 orbits coexist, the middle one unstable (mu > 1).
    let branch = &fwd.branches[0];
    let mid = 0.5 * (f1[0] + f1[1]);
    let crossings: Vec<_> = branch
        .points
        .windows(2)
        .filter(|w| (w[0].value - mid) * (w[1].value - mid) < 0.0)
        .collect();
    assert_eq!(crossings.len(), 3);
    assert!(
        crossings
            .iter()
            .any(|w| !w[0].stable && w[0].multipliers[0][0] > 1.0)
    );
    // Back from the end: the same folds, and the same orbit at the start.
    let end = branch
        .points
        .iter()
        .rev()
        .find(|p| p.value <= 0.45)
        .unwrap();
    let back = continue_orbit(&continuation(0.1, end.value, true, 0), end.x, &Unwatched).unwrap();
    let f2 = folds(&back);
    assert_eq!(f2.len(), 2);
    for (a, b) in f1.iter().zip(&f2) {
        assert!((a - b).abs() < 1e-8, "{f1:?} vs {f2:?}");
    }
    let last = back.branches[0]
        .points
        .iter()
        .rev()
        .find(|p| p.value >= 0.1)
        .unwrap();
    let o = find(
        Params::new(0.1, 0.9, last.value).unwrap(),
        1,
        last.x,
        1e-13,
        20,
        &Unwatched,
    )
    .unwrap();
    let s = steady_state(&Params::new(0.1, 0.9, last.value).unwrap(), 0.0).unwrap();
    assert!((o.x[0] - s[0]).abs() < 1e-8 && (o.x[1] - s[1]).abs() < 1e-8);
}

#[test]
fn newton_failure_and_bad_ranges_are_errors() {
    let p = Params::new(0.1, 0.9, 2.5).unwrap();
    match find(p, 1, [50.0, -40.0], 1e-12, 3, &Unwatched) {
        Err(saltus::Error::NoConvergence {
            iterations,
            residual,
        }) => {
            assert_eq!(iterations, 3);
            assert!(residual > 1e-12);
        }
        other => panic!("{other:?}"),
    }
    assert!(find(p, 0, [0.0, 0.0], 1e-12, 3, &Unwatched).is_err());
    assert!(continue_orbit(&continuation(1.0, 0.5, false, 0), [-1.0, 0.0], &Unwatched).is_err());
}

/// Regression: `orbit --eta 1 --period 3` returned the period-1 orbit labelled as period 3.
#[test]
fn a_period_3_request_that_finds_the_period_1_orbit_reports_minimal_period_1() {
    let p = Params::new(0.1, 0.9, 1.0).unwrap();
    let x = attractor(p, 1);
    let one = find(p, 1, x, 1e-12, 50, &Unwatched).unwrap();
    assert_eq!(one.minimal_period, 1);
    let three = find(p, 3, x, 1e-12, 50, &Unwatched).unwrap();
    assert_eq!(three.period, 3);
    assert_eq!(three.minimal_period, 1);
    // Oracle: it is the period-1 fixed point itself, P(x) = x.
    assert!((three.x[0] - one.x[0]).hypot(three.x[1] - one.x[1]) < 1e-9);
    let img = image(p, three.x, 1);
    assert!((img[0] - three.x[0]).hypot(img[1] - three.x[1]) < 1e-9);
    // A genuine period-2 orbit (eta = 1.8, between the first two doublings) keeps period 2,
    // also when asked for as period 4; its two points are distinct.
    let p = Params::new(0.1, 0.9, 1.8).unwrap();
    let x = attractor(p, 2);
    let two = find(p, 2, x, 1e-12, 50, &Unwatched).unwrap();
    assert_eq!(two.minimal_period, 2);
    let half = image(p, two.x, 1);
    assert!((half[0] - two.x[0]).hypot(half[1] - two.x[1]) > 1e-2);
    assert_eq!(
        find(p, 4, x, 1e-12, 50, &Unwatched).unwrap().minimal_period,
        2
    );
}

/// Regression: `orbit --eta 1e3` said "Newton did not converge in 0 iterations" when the first
/// Newton step was singular.
#[test]
fn a_singular_newton_step_is_reported_as_singular_not_as_no_convergence() {
    // Oracle: launched at z' = 100 the person is in flight for the whole first period (z' stays
    // above 100 - T - eta Omega > 0 and z > 0), where DP = [[1, T], [0, 1]] exactly, so
    // det(DP - I) = 0.
    let p = Params::new(0.1, 0.9, 1.0).unwrap();
    let err = find(p, 1, [0.0, 100.0], 1e-12, 50, &Unwatched).unwrap_err();
    match err {
        saltus::Error::SingularNewton {
            iteration,
            det,
            residual,
        } => {
            assert_eq!(iteration, 0);
            assert_eq!(det, 0.0);
            assert!(residual > 1.0);
        }
        other => panic!("{other:?}"),
    }
}

/// Take-offs of the period-`n` orbit through `x` over its `n` periods, from simulate's event log.
fn take_offs(p: Params, x: [f64; 2], n: u64) -> usize {
    let run = simulate(
        p,
        State::new(0.0, x[0], x[1]).unwrap(),
        &RunConfig {
            transient: 0,
            periods: n,
            samples_per_period: 0,
            ..RunConfig::default()
        },
        &Unwatched,
    )
    .unwrap();
    run.events
        .iter()
        .filter(|e| e.kind == saltus::engine::events::EventKind::TakeOff)
        .count()
}

/// Regression: grazing was detected by comparing the lengths of the per-period sequence strings,
/// so a take-off or touch-down merely moving across the section `tau = 0` (`CFC | C` becoming
/// `FC | CF`) was reported as a grazing (the period-2 branch at eta = 2.132).
#[test]
fn grazing_is_detected_from_the_phase_structure_not_the_sequence_lengths() {
    use saltus::analysis::continuation::cyclic;
    use saltus::engine::system::{BitSet, Contact};
    let (c, f) = (BitSet::from_bits(1), BitSet::from_bits(0));
    let s = |v: &[&str]| {
        let modes = |p: &str| {
            p.chars()
                .map(|m| BitSet::from_bits(u64::from(m == 'C')))
                .collect()
        };
        cyclic(&v.iter().map(|p| modes(p)).collect::<Vec<Vec<BitSet>>>())
    };
    assert_eq!(s(&["CFC", "C"]), vec![f.clone(), c.clone()]);
    assert_eq!(s(&["FC", "CF"]), vec![f.clone(), c.clone()]);
    assert_eq!(s(&["FCF"]), s(&["CFC"]));
    assert_eq!(
        s(&["CFC", "CFC"]),
        vec![f.clone(), c.clone(), f.clone(), c.clone()]
    );
    assert_eq!(s(&["C"]), vec![c]);
    assert_eq!(s(&["F", "F"]), vec![f]);
    // The known grazing: bobbing leaves the floor at the closed-form eta_g(0.9, 0.1).
    let want = grazing_eta(0.9, 0.1).unwrap();
    assert!((want - 0.3180066991).abs() < 1e-10);
    let p0 = Params::new(0.1, 0.9, 0.1).unwrap();
    let c = continue_orbit(
        &continuation(0.1, 0.5, false, 0),
        steady_state(&p0, 0.0).unwrap(),
        &Unwatched,
    )
    .unwrap();
    let g: Vec<f64> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Grazing)
        .map(|b| b.value)
        .collect();
    assert_eq!(g.len(), 1, "{g:?}");
    assert!((g[0] - want).abs() < 1e-10, "{g:?}");
    // The period-2 branch from eta = 1.8 to 2.2. Oracle: the number of take-offs of the orbit
    // over its two periods, counted by simulate, changes across a grazing and only there.
    let p = Params::new(0.1, 0.9, 1.8).unwrap();
    let mut cfg = continuation(1.8, 2.2, false, 0);
    cfg.period = 2;
    let c = continue_orbit(&cfg, attractor(p, 2), &Unwatched).unwrap();
    let branch = &c.branches[0];
    let orbit_at = |eta: f64| {
        let q = Params::new(0.1, 0.9, eta).unwrap();
        let near = branch
            .points
            .iter()
            .min_by(|a, b| (a.value - eta).abs().total_cmp(&(b.value - eta).abs()))
            .unwrap();
        take_offs(q, find(q, 2, near.x, 1e-12, 30, &Unwatched).unwrap().x, 2)
    };
    let grazings: Vec<f64> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Grazing)
        .map(|b| b.value)
        .collect();
    // A flight dies near 2.054 (two take-offs become one); near 2.132 the remaining flight only
    // moves across the section.
    assert_eq!((orbit_at(2.03), orbit_at(2.08)), (2, 1));
    assert_eq!((orbit_at(2.10), orbit_at(2.16)), (1, 1));
    assert_eq!(grazings.len(), 1, "{grazings:?}");
    assert!(grazings[0] > 2.03 && grazings[0] < 2.08, "{grazings:?}");
}

/// Regression: `continue --param gamma --from 0 --to 0.1 --eta 0.2` failed with
/// `invalid gamma = -0.000001` (a central difference across the boundary gamma = 0).
#[test]
fn continuation_at_the_gamma_0_boundary_stays_in_the_domain_and_ends_there() {
    use saltus::models::jumper_floor::continuation::BranchEnd;
    // Oracle: eta = 0.2 is below grazing for every gamma in [0, 0.1] (eta_g = 0.2346 at
    // gamma = 0, rising to 0.318 at 0.1), so the branch is steady bobbing, in closed form.
    assert!(grazing_eta(0.9, 0.0).unwrap() > 0.2);
    let bobbing = |gamma: f64| steady_state(&Params::new(gamma, 0.9, 0.2).unwrap(), 0.0).unwrap();
    let cfg = |reverse| ContinuationConfig {
        param: SweepParam::Gamma,
        from: 0.0,
        to: 0.1,
        base: Params::new(0.0, 0.9, 0.2).unwrap(),
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: 0,
        reverse,
        children_to_first_doubling: false,
    };
    let up = continue_orbit(&cfg(false), bobbing(0.0), &Unwatched).unwrap();
    let b = &up.branches[0];
    assert_eq!(b.points[0].value, 0.0);
    assert_eq!(b.end, BranchEnd::LeftRange);
    for p in &b.points {
        assert!(p.value >= 0.0);
        let want = bobbing(p.value);
        assert!(
            (p.x[0] - want[0]).hypot(p.x[1] - want[1]) < 1e-8,
            "{}",
            p.value
        );
    }
    // Downwards from 0.1 the branch reaches gamma = 0 and stops there, on the boundary.
    let down = continue_orbit(&cfg(true), bobbing(0.1), &Unwatched).unwrap();
    let b = &down.branches[0];
    assert_eq!(b.end, BranchEnd::DomainBoundary { value: 0.0 });
    let last = b.points.last().unwrap();
    assert_eq!(last.value, 0.0);
    assert!(b.points.iter().all(|p| p.value >= 0.0));
    let want = bobbing(0.0);
    assert!((last.x[0] - want[0]).hypot(last.x[1] - want[1]) < 1e-8);
}

/// Regression: `SweepParam::domain` still said Omega >= 1e-6 after the accepted range became
/// [1e-3, 1e3], so a continuation in Omega down to 1e-3 took its central difference at 0.000999,
/// a value the model refuses.
#[test]
fn continuation_at_the_omega_boundary_stays_in_the_domain() {
    use saltus::models::jumper_floor::continuation::BranchEnd;
    use saltus::models::jumper_floor::model::OMEGA_MIN;
    assert_eq!(SweepParam::Omega.domain().0, OMEGA_MIN);
    let base = Params::new(0.1, 0.01, 0.05).unwrap();
    let cfg = ContinuationConfig {
        param: SweepParam::Omega,
        from: OMEGA_MIN,
        to: 0.01,
        base,
        period: 1,
        max_step: 0.005,
        max_points: 5000,
        switch_depth: 0,
        reverse: true,
        children_to_first_doubling: false,
    };
    // Bobbing far below resonance (eta = 0.05 is below grazing here): the steady state.
    let c = continue_orbit(&cfg, steady_state(&base, 0.0).unwrap(), &Unwatched).unwrap();
    let b = &c.branches[0];
    assert!(b.points.iter().all(|p| p.value >= OMEGA_MIN), "{:?}", b.end);
    assert!(matches!(
        b.end,
        BranchEnd::DomainBoundary { .. } | BranchEnd::LeftRange
    ));
    assert_eq!(b.points.last().unwrap().value, OMEGA_MIN);
}
