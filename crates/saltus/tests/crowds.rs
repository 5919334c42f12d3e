//! Crowds of individuals (`[[crowd]]`, docs/scenario.md; `saltus::engineering::crowd`): the
//! expansion against what the distributions and shares must give, identical individuals against
//! one group of the same people on the one-mode engine (a crowd of more than 16 individuals runs
//! on the crowd engine: two engines, one answer), crowds beyond the one-mode engine's 16 groups
//! solved, and one-line errors naming the key and the line.

use saltus::Error;
use saltus::analysis::simulate::{RunConfig, run, run_series};
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use std::sync::Arc;

const HEAD: &str = "\
rate_hz = 2.0
[structure]
natural_hz = 6.0
damping_ratio = 0.02
modal_mass_kg = 60000.0
";

/// A crowd of `people` identical jumpers standing as `individuals` individuals.
fn identical(people: u32, individuals: u32) -> String {
    format!(
        "{HEAD}[[crowd]]
people = {people}
individuals = {individuals}
mass_kg = 80.0
natural_hz = 3.0
damping_ratio = 0.1
amplitude_bw = 2.0
phase_deg = 0.0
"
    )
}

/// The same people as one group.
fn one_group(people: u32) -> String {
    format!(
        "{HEAD}[[groups]]
people = {people}
mass_kg = 80.0
natural_hz = 3.0
damping_ratio = 0.1
[[groups.actuator]]
n = 1
amplitude_bw = 2.0
phase_deg = 0.0
"
    )
}

fn message(text: &str) -> String {
    match Scenario::parse(text, "crowd.toml") {
        Err(Error::Scenario { file, message }) => {
            assert_eq!(file, "crowd.toml");
            assert!(!message.contains('\n'), "not one line: {message}");
            message
        }
        other => panic!("expected a scenario error, got {other:?}"),
    }
}

fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// Individuals standing for shares of a crowd carry its whole mass: `sum_i mu_i = P m / M`.
#[test]
fn the_shares_of_a_crowd_carry_its_whole_mass() {
    let s = Scenario::parse(&identical(1000, 7), "c.toml").unwrap();
    assert_eq!(s.input.groups.len(), 7);
    let people: Vec<u32> = s.input.groups.iter().map(|g| g.people).collect();
    assert_eq!(people, [143, 143, 143, 143, 143, 143, 142]);
    let mu: f64 = s.params.groups.iter().map(|g| g.mu).sum();
    assert!((mu - 1000.0 * 80.0 / 60000.0).abs() < 1e-15, "{mu}");
    assert!(s.input.groups.iter().all(|g| g.crowd == Some(1)));
    // Seven individuals: the one-mode engine.
    assert!(s.modes.is_none());
    s.model().unwrap();
}

/// Identical individuals move as one group of all of them: on the one-mode engine (4
/// individuals) and on the crowd engine (24, more than the one-mode engine takes), against the
/// one group on the one-mode engine, over 40 jumping periods.
#[test]
fn identical_individuals_move_as_one_group() {
    let config = RunConfig {
        transient: 50,
        periods: 40,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let g = Scenario::parse(&one_group(150), "g.toml").unwrap();
    let b = run(&g.model().unwrap(), 0.0, &g.initial, &config, &Unwatched).unwrap();
    assert!(b.events.len() >= 80, "jumping: {} events", b.events.len());
    // Period-1 jumping, not chaos (where rounding grows and no two runs agree): the last
    // stroboscopic points repeat.
    let n = b.poincare.len();
    let settled = worst(&b.poincare[n - 1], &b.poincare[n - 2]);
    assert!(settled < 1e-6, "not settled: {settled:e}");
    // Four individuals on the one-mode engine.
    let c4 = Scenario::parse(&identical(150, 4), "c4.toml").unwrap();
    let a4 = run(&c4.model().unwrap(), 0.0, &c4.initial, &config, &Unwatched).unwrap();
    // Twenty-four on the crowd engine (the one-mode engine refuses them).
    let c24 = Scenario::parse(&identical(150, 24), "c24.toml").unwrap();
    assert!(c24.modes.is_some());
    let e = c24.model().unwrap_err().to_string();
    assert!(e.contains("24 groups and crowd individuals"), "{e}");
    let a24 = run_series(
        &Arc::new(c24.crowd_system()),
        c24.common_period(),
        0.0,
        &c24.initial,
        &config,
        &[vec![1.0]],
        &Unwatched,
    )
    .unwrap();
    for (a, k) in [(&a4, 4usize), (&a24, 24)] {
        assert_eq!(a.poincare.len(), b.poincare.len());
        let mut w = 0.0f64;
        for (x, y) in a.poincare.iter().zip(&b.poincare) {
            // The structure (the last two components) and every individual against the group.
            w = w.max(worst(&x[2 * k..], &y[2..]));
            for i in 0..k {
                w = w.max(worst(&x[2 * i..2 * i + 2], &y[..2]));
            }
        }
        eprintln!("{k} identical individuals: worst stroboscopic difference {w:.3e}");
        assert!(w < 1e-11, "{k}: {w:e}");
        // Each individual takes off and lands when the group does.
        assert_eq!(a.events.len(), k * b.events.len());
    }
}

/// The same file gives the same crowd; another seed another; the draws lie in their ranges.
#[test]
fn a_crowd_is_drawn_from_its_seed() {
    let text = |seed: u32| {
        format!(
            "{HEAD}[[crowd]]
people = 400
individuals = 40
active_share = 0.75
seed = {seed}
mass_kg = {{ mean = 80.0, sd = 15.0, low = 45.0, high = 130.0 }}
natural_hz = {{ mean = 3.0, sd = 0.3 }}
damping_ratio = {{ low = 0.05, high = 0.15 }}
rate_hz = {{ mean = 2.0, sd = 0.05 }}
amplitude_bw = {{ mean = 1.5, sd = 0.2 }}
phase_deg = {{ low = 0.0, high = 360.0 }}
"
        )
    };
    let a = Scenario::parse(&text(7), "a.toml").unwrap();
    let b = Scenario::parse(&text(7), "b.toml").unwrap();
    assert_eq!(a.input.groups, b.input.groups);
    assert_eq!(a.params, b.params);
    let c = Scenario::parse(&text(8), "c.toml").unwrap();
    assert_ne!(a.input.groups, c.input.groups);
    let g = &a.input.groups;
    assert_eq!(g.len(), 40);
    assert!(g.iter().all(|g| (45.0..=130.0).contains(&g.mass_kg)));
    assert!(
        g.iter()
            .all(|g| (0.05..0.15).contains(&g.damping_ratio) || g.actuator.is_empty())
    );
    // 30 active individuals (with their own rates and phases), 10 passive (5 Hz, 0.40).
    let active: Vec<_> = g.iter().filter(|g| !g.actuator.is_empty()).collect();
    assert_eq!(active.len(), 30);
    assert!(
        g[30..]
            .iter()
            .all(|g| g.actuator.is_empty() && g.natural_hz == 5.0 && g.damping_ratio == 0.4)
    );
    let rates: std::collections::BTreeSet<u64> =
        active.iter().map(|g| g.rate_hz.to_bits()).collect();
    assert_eq!(rates.len(), 30, "every active individual has its own rate");
    // Rates that share no period: no stroboscopic section, and a one-line refusal from the
    // analyses that need one; simulate runs.
    assert!(a.common_period().is_none());
}

/// A crowd of 1,024 individuals (an ordinary input now) solves: simulate on the crowd engine.
#[test]
fn a_crowd_of_1024_individuals_is_simulated() {
    let text = format!(
        "{HEAD}[[crowd]]
people = 1024
seed = 3
mass_kg = {{ mean = 80.0, sd = 12.0, low = 40.0 }}
natural_hz = {{ mean = 3.0, sd = 0.3 }}
damping_ratio = {{ mean = 0.1, sd = 0.02, low = 0.0 }}
amplitude_bw = {{ mean = 1.8, sd = 0.2 }}
phase_deg = {{ mean = 0.0, sd = 20.0 }}
[run]
transient = 0
periods = 2
samples_per_period = 0
"
    );
    let s = Scenario::parse(&text, "big.toml").unwrap();
    assert_eq!(s.input.groups.len(), 1024);
    let r = saltus::engineering::modes::simulate(&s, &s.run.config(), &Unwatched).unwrap();
    // Everyone jumps at 2 Hz for two periods: about 2 take-offs each.
    let take_offs = r
        .events
        .iter()
        .filter(|e| e.kind == saltus::engine::events::EventKind::TakeOff)
        .count();
    assert!(
        (1024..=3 * 1024).contains(&take_offs),
        "{take_offs} take-offs"
    );
    assert!(r.periods.iter().all(|p| p.modes[0].w_max_abs.is_finite()));
}

#[test]
fn bad_crowds_are_one_line_naming_the_key_and_line() {
    let base = |extra: &str| format!("{HEAD}[[crowd]]\npeople = 100\n{extra}");
    let cases: &[(&str, &str)] = &[
        (
            "natural_hz = { mean = 3.0 }\ndamping_ratio = 0.1\namplitude_bw = 1.0\n",
            "crowd[1].natural_hz",
        ),
        (
            "natural_hz = { mean = 3.0, sd = -1 }\ndamping_ratio = 0.1\namplitude_bw = 1.0\n",
            "sd >= 0",
        ),
        (
            "natural_hz = 3.0\ndamping_ratio = { low = -1, high = 1 }\namplitude_bw = 1.0\n",
            "crowd[1].damping_ratio",
        ),
        (
            "natural_hz = 3.0\ndamping_ratio = 0.1\namplitude_bw = \"big\"\n",
            "crowd[1].amplitude_bw",
        ),
        (
            "natural_hz = { mean = 3.0, sd = 1, spread = 2 }\ndamping_ratio = 0.1\namplitude_bw = 1.0\n",
            "unknown key \"spread\"",
        ),
        (
            "natural_hz = 3.0\ndamping_ratio = 0.1\n",
            "needs amplitude_bw",
        ),
        (
            "damping_ratio = 0.1\namplitude_bw = 1.0\n",
            "needs natural_hz",
        ),
        (
            "individuals = 101\nnatural_hz = 3.0\ndamping_ratio = 0.1\namplitude_bw = 1.0\n",
            "crowd[1].individuals = 101",
        ),
        (
            "active_share = 1.5\nnatural_hz = 3.0\ndamping_ratio = 0.1\namplitude_bw = 1.0\n",
            "crowd[1].active_share",
        ),
        (
            "natural_hz = { mean = 3.0, sd = 0.1, low = 10.0 }\ndamping_ratio = 0.1\namplitude_bw = 1.0\n",
            "no draw in its range",
        ),
    ];
    for (extra, want) in cases {
        let m = message(&base(extra));
        assert!(m.contains(want), "{extra:?}: {m}");
        assert!(m.contains("line "), "{extra:?}: no line in {m}");
    }
    // Many people without a number of individuals; a crowd with no active people needs no
    // actuator.
    let m = message(&format!(
        "{HEAD}[[crowd]]\npeople = 50000\nnatural_hz = 3.0\ndamping_ratio = 0.1\namplitude_bw = 1.0\n"
    ));
    assert!(m.contains("give individuals = N"), "{m}");
    Scenario::parse(
        &format!("{HEAD}[[crowd]]\npeople = 50\nactive_share = 0.0\n"),
        "passive.toml",
    )
    .unwrap();
    // No people at all.
    let m = message(HEAD);
    assert!(m.contains("give [[groups]] or [[crowd]]"), "{m}");
}

/// Values outside the literature's ranges in a crowd: one warning per key, not one per
/// individual.
#[test]
fn a_crowds_warnings_are_one_per_key() {
    let s = Scenario::parse(
        &format!(
            "{HEAD}[[crowd]]
people = 200
individuals = 50
mass_kg = {{ mean = 250.0, sd = 5.0 }}
natural_hz = 3.0
damping_ratio = 0.1
amplitude_bw = 1.0
"
        ),
        "heavy.toml",
    )
    .unwrap();
    let w: Vec<String> = s
        .warnings()
        .into_iter()
        .filter(|w| w.contains(".mass_kg"))
        .collect();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("crowd[1].mass_kg = "), "{}", w[0]);
    assert!(w[0].contains("the first of 50 individuals"), "{}", w[0]);
}

/// The crowds that the one-mode engine could not solve: seven groups with legs of 2.06 -
/// 3.51 Hz and actuators of 3 body weights at 2.5 Hz on a 5 Hz, 2 % mode of 60 t (solved by
/// both engines, which agree), and 16 undamped groups (whose contact sets made the one-mode
/// engine's SVD panic on a NaN singular value: now solved, and agreeing with the crowd engine;
/// a contact set the one-mode engine cannot decompose runs on the crowd engine instead).
#[test]
fn crowds_the_one_mode_engine_cannot_solve_are_solved() {
    let mut seven = String::from(
        "rate_hz = 2.5\n[structure]\nnatural_hz = 5.0\ndamping_ratio = 0.02\nmodal_mass_kg = 60000.0\n",
    );
    for f in [2.06, 2.30, 2.55, 2.79, 3.03, 3.27, 3.51] {
        seven += &format!(
            "[[groups]]\npeople = 10\nnatural_hz = {f}\ndamping_ratio = 0.1\n[[groups.actuator]]\nn = 1\namplitude_bw = 3.0\n"
        );
    }
    let s = Scenario::parse(&seven, "seven.toml").unwrap();
    let config = RunConfig {
        transient: 0,
        periods: 20,
        samples_per_period: 0,
        ..s.run.config()
    };
    let (a, notice) = s.simulate(&config, &Unwatched).unwrap();
    assert!(notice.is_none());
    let (b, _) = s.on_crowd_engine().simulate(&config, &Unwatched).unwrap();
    assert!(s.on_crowd_engine().modes.is_some());
    assert_eq!(a.events.len(), b.events.len());
    assert!(a.events.len() >= 7 * 20, "{} events", a.events.len());
    // Over the first periods from rest (3-body-weight actuators near the structure's
    // resonance: the motion is sensitive, and rounding differences grow after that).
    for (n, (x, y)) in a.poincare.iter().zip(&b.poincare).enumerate() {
        eprintln!(
            "seven groups, period {}: one-mode against crowd engine {:.3e}",
            n + 1,
            worst(x, y)
        );
    }
    let w = a.poincare[..5]
        .iter()
        .zip(&b.poincare)
        .map(|(x, y)| worst(x, y))
        .fold(0.0, f64::max);
    assert!(w < 1e-11, "{w:e}");

    let mut sixteen = String::from(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\nmodal_mass_kg = 60000.0\n",
    );
    for k in 0..16 {
        sixteen += &format!(
            "[[groups]]\npeople = 25\nnatural_hz = {:.2}\ndamping_ratio = 0.0\n[[groups.actuator]]\nn = 1\namplitude_bw = 2.5\nphase_deg = {}\n",
            2.5 + 0.1 * k as f64,
            22.5 * k as f64
        );
    }
    let s = Scenario::parse(&sixteen, "sixteen.toml").unwrap();
    let config = RunConfig {
        transient: 20,
        periods: 50,
        samples_per_period: 0,
        ..s.run.config()
    };
    let (r, notice) = s.simulate(&config, &Unwatched).unwrap();
    assert!(!r.events.is_empty());
    assert!(r.poincare.iter().flatten().all(|x| x.is_finite()));
    eprintln!("sixteen undamped groups: {notice:?}");
    // Whichever engine ran it, the crowd engine agrees over the first periods from rest (the
    // undamped crowd is sensitive: rounding differences grow later).
    let first = RunConfig {
        transient: 0,
        periods: 5,
        ..config
    };
    let (r, _) = s.simulate(&first, &Unwatched).unwrap();
    let (c, _) = s.on_crowd_engine().simulate(&first, &Unwatched).unwrap();
    assert_eq!(
        r.events.len(),
        c.events.len(),
        "the same events on both engines"
    );
    let w = r.poincare[..5]
        .iter()
        .zip(&c.poincare)
        .map(|(x, y)| worst(x, y))
        .fold(0.0, f64::max);
    eprintln!("sixteen undamped groups: one-mode against crowd engine {w:.3e}");
    assert!(w < 1e-9, "{w:e}");
}

/// `[run] engine = "crowd"`: a one-mode scenario the one-mode engine solves runs on the crowd
/// engine instead, as `on_crowd_engine` of the same file without the key (to the bit), and
/// agrees with the one-mode engine (the separately written flow) on the stroboscopic points;
/// analyses of the stroboscopic map report the crowd model without a fall-back notice.
#[test]
fn run_engine_crowd_puts_a_one_mode_scenario_on_the_crowd_engine() {
    let base = one_group(40);
    let auto = Scenario::parse(&base, "auto.toml").unwrap();
    let crowd =
        Scenario::parse(&format!("{base}[run]\nengine = \"crowd\"\n"), "crowd.toml").unwrap();
    assert!(auto.modes.is_none());
    assert_eq!(crowd.modes.as_ref().map(|m| m.mode_count()), Some(1));
    let config = RunConfig {
        transient: 10,
        periods: 20,
        samples_per_period: 0,
        ..auto.run.config()
    };
    let (a, _) = auto.simulate(&config, &Unwatched).unwrap();
    let (c, notice) = crowd.simulate(&config, &Unwatched).unwrap();
    assert!(notice.is_none());
    let (o, _) = auto
        .on_crowd_engine()
        .simulate(&config, &Unwatched)
        .unwrap();
    assert_eq!(c.poincare, o.poincare);
    assert_eq!(c.events.len(), a.events.len());
    let w = a
        .poincare
        .iter()
        .zip(&c.poincare)
        .map(|(x, y)| worst(x, y))
        .fold(0.0, f64::max);
    assert!(w < 1e-10, "one-mode against crowd engine {w:e}");
    let l = crowd.lyapunov(&crowd.initial, 10, 20, &Unwatched).unwrap();
    assert_eq!(l.model, "crowd-modes-series");
    assert!(l.notice.is_none());
}
