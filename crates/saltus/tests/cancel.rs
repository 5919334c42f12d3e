//! Cancellation (issue #23): every long analysis checks the caller's watch at a bounded
//! interval of work and, once asked to stop, returns `Error::Cancelled` at its next check.
//!
//! Work is counted, not timed: a watch counts its checks (one per forcing period of a run, one
//! per cell, value or step), and the checks made after the stop was asked are bounded (one for
//! a sequential analysis, plus one per worker thread for a parallel one), against a job of
//! millions of periods. On main, none of these analyses took a watch.

use saltus::Error;
use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::system::Hybrid;
use saltus::engine::watch::{Cancel, Progress, StopAfter, Unwatched, Watch};
use saltus::engineering::assess::AssessOptions;
use saltus::engineering::scenario::Scenario;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::{Params, State, SweepParam};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// A watch that counts its checks and is stopped from another thread: `checks_at_stop` is the
/// count when the stop was asked.
#[derive(Default)]
struct Counted {
    stop: AtomicBool,
    checks: AtomicU64,
    checks_at_stop: AtomicU64,
}

impl Watch for Counted {
    fn cancelled(&self) -> bool {
        self.checks.fetch_add(1, Ordering::SeqCst);
        self.stop.load(Ordering::SeqCst)
    }
}

impl Counted {
    /// Checks made after the stop was asked.
    fn after_stop(&self) -> u64 {
        self.checks.load(Ordering::SeqCst) - self.checks_at_stop.load(Ordering::SeqCst)
    }
}

/// Runs `work` with a [`Counted`] watch stopped from another thread once it has made `checks`
/// checks (the work is under way then); returns the work's result and the watch.
fn stopped_while_running<T: Send>(
    checks: u64,
    work: impl FnOnce(&dyn Watch) -> saltus::Result<T> + Send,
) -> (saltus::Result<T>, Counted) {
    let w = Counted::default();
    let done = AtomicBool::new(false);
    let r = std::thread::scope(|s| {
        s.spawn(|| {
            while w.checks.load(Ordering::SeqCst) < checks && !done.load(Ordering::SeqCst) {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            w.checks_at_stop
                .store(w.checks.load(Ordering::SeqCst), Ordering::SeqCst);
            w.stop.store(true, Ordering::SeqCst);
        });
        let r = work(&w);
        done.store(true, Ordering::SeqCst);
        r
    });
    (r, w)
}

/// The result is `Cancelled`, after at least `checks` checks, with at most `slack` checks after
/// the stop (the check racing the stop, and one per other worker thread).
fn assert_stopped<T>(what: &str, r: saltus::Result<T>, w: &Counted, checks: u64, slack: u64) {
    assert!(matches!(r, Err(Error::Cancelled)), "{what}: {:?}", r.err());
    assert!(
        w.checks_at_stop.load(Ordering::SeqCst) >= checks,
        "{what}: stopped before it started"
    );
    assert!(
        w.after_stop() <= slack,
        "{what}: {} checks after the stop",
        w.after_stop()
    );
}

/// Checks after a stop in a parallel analysis: the racing check and one per thread.
fn parallel_slack() -> u64 {
    2 + rayon::current_num_threads() as u64
}

fn long_run() -> RunConfig {
    RunConfig {
        transient: 1_000_000_000,
        periods: 1,
        samples_per_period: 0,
        ..RunConfig::default()
    }
}

fn example(name: &str) -> Scenario {
    Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/scenarios")
            .join(name),
    )
    .unwrap()
}

fn chaotic() -> Params {
    Params::new(0.1, 0.9, 1.8).unwrap()
}

/// A run of a billion periods of the paper's model stops within a period of the request
/// (the Python reproducer, in the library).
#[test]
fn a_long_run_of_the_papers_model_stops_at_the_next_period() {
    let (r, w) = stopped_while_running(2000, |w| {
        saltus::models::jumper_floor::run::simulate(chaotic(), State::at_rest(0.0), &long_run(), w)
    });
    assert_stopped("simulate", r, &w, 2000, 2);
}

/// The generic run of a scenario (one mode) and the series engine's (several modes).
#[test]
fn long_runs_of_scenarios_stop_at_the_next_period() {
    let sc = example("concert.toml");
    let sys = sc.model().unwrap();
    let (r, w) = stopped_while_running(200, |w| {
        saltus::analysis::simulate::run(&sys, 0.0, &sc.initial, &long_run(), w)
    });
    assert_stopped("run", r, &w, 200, 2);
    let sc = example("two_mode_tier.toml");
    let (r, w) = stopped_while_running(200, |w| {
        saltus::engineering::modes::simulate(&sc, &long_run(), w)
    });
    assert_stopped("several modes", r, &w, 200, 2);
}

/// Newton on `P^n` of a billion periods, the section map, both Lyapunov spectra.
#[test]
fn orbits_sections_and_exponents_stop_at_the_next_period() {
    let n = 1_000_000_000;
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::models::jumper_floor::orbit::find(chaotic(), n, [-1.0, 0.0], 1e-12, 50, w)
    });
    assert_stopped("orbit (paper)", r, &w, 1000, 2);
    let sys = JumperFloor::new(chaotic()).unwrap();
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::analysis::orbit::find(&sys, 0.0, n, &[-1.0, 0.0], 1e-12, 50, w)
    });
    assert_stopped("orbit", r, &w, 1000, 2);
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::analysis::section::map_n(&sys, 0.0, &[-1.0, 0.0], n, true, w)
    });
    assert_stopped("map_n", r, &w, 1000, 2);
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::models::jumper_floor::lyapunov::exponents(
            chaotic(),
            State::at_rest(0.0),
            &long_run(),
            w,
        )
    });
    assert_stopped("exponents (paper)", r, &w, 1000, 2);
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::analysis::lyapunov::spectrum(&sys, 0.0, &[-1.0, 0.0], 1_000_000_000, 1, w)
    });
    assert_stopped("spectrum", r, &w, 1000, 2);
    let params = vec![chaotic(); 8];
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::models::jumper_floor::lyapunov::exponents_at(
            &params,
            State::at_rest(0.0),
            &long_run(),
            w,
        )
    });
    assert_stopped("exponents_at", r, &w, 1000, parallel_slack());
}

/// A continuation stops at the check after the request: the run without a stop makes many
/// more checks than the ones allowed here.
#[test]
fn a_continuation_stops_at_the_next_step() {
    use saltus::models::jumper_floor::continuation::{ContinuationConfig, continue_orbit};
    let cfg = ContinuationConfig {
        param: SweepParam::Eta,
        from: 0.9,
        to: 2.2,
        base: Params::new(0.1, 0.9, 0.9).unwrap(),
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: 2,
        reverse: false,
        children_to_first_doubling: true,
    };
    let guess = saltus::models::jumper_floor::orbit::attractor_point(cfg.base, 1, &Unwatched)
        .unwrap()
        .0;
    let all = StopAfter::new(u64::MAX);
    continue_orbit(&cfg, guess, &all).unwrap();
    assert!(all.checks() > 4000, "{}", all.checks());
    for k in [0, 100, 3000] {
        let s = StopAfter::new(k);
        assert_eq!(
            continue_orbit(&cfg, guess, &s).unwrap_err(),
            Error::Cancelled,
            "k = {k}"
        );
        // The next check stops it; a stop inside a search that gives no orbit rather than an
        // error (the fold's and the boundary's, which return `None`) is seen by the step's own
        // check right after, one check later.
        assert!(
            (k + 1..=k + 2).contains(&s.checks()),
            "k = {k}: {}",
            s.checks()
        );
    }
}

/// Assessments, one mode and several, stop within a period of the request, and before the
/// later stages; an assessment sweep stops every value in flight.
#[test]
fn assessments_stop_at_the_next_check() {
    let long = AssessOptions {
        duration_s: 15_000.0,
        ..AssessOptions::default()
    };
    let sc = example("concert.toml");
    let (r, w) = stopped_while_running(500, |w| saltus::engineering::assess::assess(&sc, &long, w));
    assert_stopped("assess", r, &w, 500, 2);
    let tier = example("two_mode_tier.toml");
    let long_tier = AssessOptions {
        duration_s: 3000.0,
        ..AssessOptions::default()
    };
    let (r, w) = stopped_while_running(500, |w| {
        saltus::engineering::modes::assess(&tier, &long_tier, w)
    });
    assert_stopped("assess (several modes)", r, &w, 500, 2);
    // Every stage checks: the number of checks of a whole short assessment, and a stop at each
    // of them gives Cancelled after exactly that many.
    let short = AssessOptions {
        duration_s: 2.0,
        lead_s: 1.0,
        ..AssessOptions::default()
    };
    let all = StopAfter::new(u64::MAX);
    saltus::engineering::assess::assess(&sc, &short, &all).unwrap();
    let n = all.checks();
    for k in [0, n / 2, n - 1] {
        let s = StopAfter::new(k);
        assert_eq!(
            saltus::engineering::assess::assess(&sc, &short, &s).unwrap_err(),
            Error::Cancelled
        );
        assert_eq!(s.checks(), k + 1);
    }
    let values: Vec<f64> = (0..16).map(|i| 1.8 + 0.05 * i as f64).collect();
    let (r, w) = stopped_while_running(500, |w| {
        saltus::engineering::assess::sweep(&sc, "jump_hz", &values, &long, w)
    });
    assert_stopped("assess sweep", r, &w, 500, parallel_slack());
}

/// A [`Progress`] ticks once per value of a sweep and stops it through its [`Cancel`]: set from
/// the progress callback itself after the third value, no more than the values in flight
/// finish.
#[test]
fn a_progress_callback_and_its_flag_are_one_watch() {
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, sweep};
    let cfg = SweepConfig {
        param: SweepParam::Eta,
        from: 0.5,
        to: 2.5,
        steps: 400,
        direction: Direction::Up,
        base: chaotic(),
        transient: 200,
        keep: 100,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let cancel = Cancel::new();
    let ticks = AtomicU64::new(0);
    let p = Progress::new(&cancel, || {
        if ticks.fetch_add(1, Ordering::SeqCst) + 1 == 3 {
            cancel.cancel();
        }
    });
    assert_eq!(sweep(&cfg, &p).unwrap_err(), Error::Cancelled);
    assert_eq!(ticks.load(Ordering::SeqCst), 3);
}

/// Sweeps, maps and basins stop at the check after the request (one per period of each value
/// or cell), however many values or cells are left.
#[test]
fn sweeps_maps_and_basins_stop_at_the_next_check() {
    use saltus::models::jumper_floor::map::{Axis, BasinConfig, MapConfig, basins, compute_rows};
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, sweep};
    let cfg = SweepConfig {
        param: SweepParam::Eta,
        from: 0.5,
        to: 2.5,
        steps: 2000,
        direction: Direction::Both,
        base: chaotic(),
        transient: 200,
        keep: 100,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let (r, w) = stopped_while_running(3000, |w| sweep(&cfg, w));
    assert_stopped("sweep", r, &w, 3000, parallel_slack());
    let sc = example("concert.toml");
    let sys = sc.model().unwrap();
    let values = saltus::analysis::sweep::values(1.5, 2.5, 500).unwrap();
    let (name, mapped) = ("omega", {
        let w0 = sys.get("omega").unwrap();
        values.iter().map(|v| v / 2.0 * w0).collect::<Vec<_>>()
    });
    let spec = saltus::analysis::classify::RunSpec {
        transient: 200,
        keep: 50,
        tolerance: 1e-6,
        samples_per_period: 0,
    };
    let gcfg = saltus::analysis::sweep::SweepConfig::new(name, mapped, spec);
    let (r, w) = stopped_while_running(1000, |w| {
        saltus::analysis::sweep::sweep_with(&sys, &gcfg, None, w)
    });
    assert_stopped("sweep (scenario)", r, &w, 1000, parallel_slack());
    let map = MapConfig {
        x: Axis {
            param: SweepParam::Omega,
            from: 0.7,
            to: 1.2,
            n: 100,
        },
        y: Axis {
            param: SweepParam::Eta,
            from: 0.1,
            to: 2.5,
            n: 100,
        },
        base: chaotic(),
        transient: 150,
        keep: 60,
        fresh: false,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let (r, w) = stopped_while_running(3000, |w| compute_rows(&map, 0..map.y.n, w));
    assert_stopped("map", r, &w, 3000, parallel_slack());
    let b = BasinConfig {
        params: chaotic(),
        z: (-4.0, 2.0, 100),
        zdot: (-3.0, 3.0, 100),
        transient: 300,
        keep: 50,
    };
    let (r, w) = stopped_while_running(3000, |w| basins(&b, w));
    assert_stopped("basins", r, &w, 3000, parallel_slack());
}

/// The crisis analysis and the resonance study stop once asked (the study at its next case).
#[test]
fn the_crisis_and_the_study_stop_when_asked() {
    use saltus::analysis::crisis::{CrisisConfig, locate_explosion};
    let sys = JumperFloor::new(Params::new(0.1, 0.9, 2.41).unwrap()).unwrap();
    let (r, w) = stopped_while_running(2000, |w| locate_explosion(&sys, &CrisisConfig::quick(), w));
    assert_stopped("crisis", r, &w, 2000, parallel_slack());
    // Stopped before it starts: no case and not the rigid floor's references run (no tick).
    let cancel = Cancel::new();
    cancel.cancel();
    let ticks = AtomicU64::new(0);
    let p = Progress::new(&cancel, || {
        ticks.fetch_add(1, Ordering::SeqCst);
    });
    let r =
        saltus::engineering::study::run(&saltus::engineering::study::StudyConfig::reduced(), &p);
    assert_eq!(r.unwrap_err(), Error::Cancelled);
    assert_eq!(ticks.load(Ordering::SeqCst), 0);
}

/// A flag set before the call stops it at its first check, and `reset` lets the next one run.
#[test]
fn a_flag_set_before_the_call_stops_it_at_once() {
    let c = Cancel::new();
    c.cancel();
    let run = RunConfig {
        transient: 10,
        periods: 10,
        ..RunConfig::default()
    };
    assert_eq!(
        saltus::models::jumper_floor::run::simulate(chaotic(), State::at_rest(0.0), &run, &c)
            .unwrap_err(),
        Error::Cancelled
    );
    c.reset();
    assert!(
        saltus::models::jumper_floor::run::simulate(chaotic(), State::at_rest(0.0), &run, &c)
            .is_ok()
    );
}
