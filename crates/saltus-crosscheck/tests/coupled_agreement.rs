//! saltus's exact n-D engine on the coupled model against diffsol's Tsit45 with root finding
//! (`saltus_crosscheck::coupled`, which shares no code with it): stroboscopic states, event
//! times, kinds and counts, in bobbing, periodic jumping and chaos.

use saltus::analysis::lyapunov::spectrum;
use saltus::engine::linear::LinearFlow;
use saltus::engine::propagate::{HybridEvent, HybridObserver, HybridPropagator};
use saltus::engine::system::Contact as _;
use saltus::engine::system::Hybrid;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_structure::{self as js, CoupledParams, JumperStructure, Structure};
use saltus_crosscheck::coupled::{self as xc, Coupled, TIGHT, sample_coupled};
use std::time::Instant;

fn harm(n: u32, amplitude: f64, phase: f64) -> js::Harmonic {
    js::Harmonic {
        n,
        amplitude,
        phase,
    }
}

fn group(mu: f64, r: f64, gamma: f64, phi: f64, actuator: Vec<js::Harmonic>) -> js::Group {
    js::Group {
        mu,
        r,
        gamma,
        phi,
        actuator,
    }
}

fn params(
    omega: f64,
    beta: f64,
    zeta: f64,
    groups: Vec<js::Group>,
    shaker: Vec<js::Harmonic>,
) -> CoupledParams {
    CoupledParams {
        omega,
        structure: Structure { beta, zeta },
        groups,
        shaker,
    }
}

/// The same model as the crosscheck's plain numbers.
fn plain(p: &CoupledParams) -> Coupled {
    let h = |hs: &[js::Harmonic]| {
        hs.iter()
            .map(|h| xc::Harmonic {
                n: h.n,
                amplitude: h.amplitude,
                phase: h.phase,
            })
            .collect()
    };
    Coupled {
        omega: p.omega,
        beta: p.structure.beta,
        zeta: p.structure.zeta,
        groups: p
            .groups
            .iter()
            .map(|g| xc::Group {
                mu: g.mu,
                r: g.r,
                gamma: g.gamma,
                phi: g.phi,
                actuator: h(&g.actuator),
            })
            .collect(),
        shaker: h(&p.shaker),
    }
}

/// The engine's events, one per switching group: `(tau, group, take_off)`.
#[derive(Default)]
struct Log(Vec<(f64, usize, bool)>);

impl HybridObserver<LinearFlow> for Log {
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        for k in 0..16 {
            if e.switched.bits().unwrap() & (1 << k) != 0 {
                self.0.push((e.tau, k, e.took_off(k)));
            }
        }
    }
}

/// Runs both from `x0` at `tau = 0` over `periods`; returns the worst difference of the
/// stroboscopic states (relative to `max(1, |x|)`) and of the event times, and the event count.
fn compare(name: &str, p: &CoupledParams, x0: &[f64], periods: usize) -> (f64, f64, usize) {
    let sys = JumperStructure::new(p.clone()).unwrap();
    let t = p.period();
    let start = Instant::now();
    let mut prop = HybridPropagator::new(sys, 0.0, x0).unwrap();
    let mut log = Log::default();
    let mut exact = Vec::new();
    for n in 1..=periods {
        prop.advance(n as f64 * t, &mut log, None).unwrap();
        exact.push(prop.x().to_vec());
    }
    let t_engine = start.elapsed();
    let times: Vec<f64> = (1..=periods).map(|n| n as f64 * t).collect();
    let start = Instant::now();
    let run = sample_coupled(&plain(p), x0, 0.0, &times, TIGHT).unwrap();
    let t_oracle = start.elapsed();
    let mut worst_x: f64 = 0.0;
    for (e, (_, o)) in exact.iter().zip(&run.samples) {
        for (a, b) in e.iter().zip(o) {
            worst_x = worst_x.max((a - b).abs() / b.abs().max(1.0));
        }
    }
    assert_eq!(
        log.0.len(),
        run.events.len(),
        "{name}: event counts (engine {:?}\ndiffsol {:?})",
        log.0,
        run.events
    );
    let mut worst_t: f64 = 0.0;
    for (&(tau, k, off), d) in log.0.iter().zip(&run.events) {
        assert_eq!((k, off), (d.group, d.take_off), "{name}: event at {tau}");
        worst_t = worst_t.max((tau - d.tau).abs());
    }
    eprintln!(
        "{name}: {periods} periods, {} events; worst state difference {worst_x:.2e}, worst event \
         time difference {worst_t:.2e}; engine {t_engine:?}, diffsol {t_oracle:?} ({} steps)",
        log.0.len(),
        run.steps
    );
    (worst_x, worst_t, log.0.len())
}

fn warmed(p: &CoupledParams, periods: usize) -> Vec<f64> {
    let sys = JumperStructure::new(p.clone()).unwrap();
    let x0 = sys.rest_state();
    let mut prop = HybridPropagator::new(sys, 0.0, &x0).unwrap();
    prop.advance(periods as f64 * p.period(), &mut (), None)
        .unwrap();
    prop.x().to_vec()
}

#[test]
fn coupled_bobbing_agrees_with_diffsol() {
    // three different groups pressed down by their weight, a small two-harmonic shaker: a
    // transient from rest, all in contact
    let p = params(
        0.6,
        2.3,
        0.015,
        vec![
            group(0.1, 1.0, 0.2, 1.0, vec![harm(1, 0.2, 0.7)]),
            group(0.3, 0.8, 0.3, 0.6, vec![]),
            group(0.25, 1.4, 0.35, -0.4, vec![]),
        ],
        vec![harm(1, 0.05, 0.2), harm(3, 0.02, 0.0)],
    );
    let x0 = JumperStructure::new(p.clone()).unwrap().rest_state();
    let (dx, dt, events) = compare("bobbing, 3 groups", &p, &x0, 20);
    assert_eq!(events, 0);
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
}

#[test]
fn coupled_periodic_jumping_agrees_with_diffsol() {
    // an actuated group in period-1 jumping and a second, different actuated group
    let p = params(
        0.7,
        2.5,
        0.02,
        vec![
            group(
                0.3,
                1.0,
                0.15,
                1.0,
                vec![harm(1, 1.5, 0.0), harm(2, 0.2, 0.1)],
            ),
            group(0.15, 1.3, 0.3, 0.7, vec![harm(1, 1.5, -0.8)]),
        ],
        vec![],
    );
    let x0 = warmed(&p, 100);
    let (dx, dt, events) = compare("periodic jumping, 2 groups", &p, &x0, 20);
    assert!(events >= 40, "{events}");
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
    // and from rest, through the transient (take-offs and landings of both groups)
    let x0 = JumperStructure::new(p.clone()).unwrap().rest_state();
    let (dx, dt, _) = compare("jumping from rest, 2 groups", &p, &x0, 20);
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
}

#[test]
fn coupled_chaos_agrees_with_diffsol_within_the_lyapunov_horizon() {
    // the paper's chaotic regime (eta = 2.9, gamma = 0.1, Omega = 0.9) on a structure that
    // responds: a passive group (mu = 0.05) on a shaken mode with steady amplitude ~2.9
    // (lambda_1 ~ 0.4 a period)
    let (omega, beta, zeta): (f64, f64, f64) = (0.9, 1.7, 0.03);
    let amp =
        2.9 * ((beta * beta - omega * omega).powi(2) + (2.0 * zeta * beta * omega).powi(2)).sqrt();
    let p = params(
        omega,
        beta,
        zeta,
        vec![group(0.05, 1.0, 0.1, 1.0, vec![])],
        vec![harm(1, amp, 0.0)],
    );
    let sys = JumperStructure::new(p.clone()).unwrap();
    let x0 = warmed(&p, 100);
    let spec = spectrum(&sys, 0.0, &x0, 0, 2000, &Unwatched).unwrap();
    let l1 = spec.per_period[0];
    eprintln!(
        "chaos: lambda_1 = {l1:.4} +- {:.4} per period",
        spec.lambda1_stderr
    );
    assert!(
        l1 > 0.2 && l1 > 5.0 * spec.lambda1_stderr,
        "not chaotic: {l1}"
    );
    // the oracle's error (~1e-12 a period at rtol = atol = 1e-12) grows like e^(lambda_1 n):
    // the horizon keeps it below 1e-10
    let horizon = ((1e2f64.ln() / l1).floor() as usize).clamp(3, 20);
    eprintln!("chaos: horizon {horizon} periods");
    let (dx, dt, events) = compare("chaos, 1 group", &p, &x0, horizon);
    // The case must exercise the event location: a chaotic jumper switches about once a
    // period but may skip beats (a flight over two periods), so at least half as many events
    // as periods.
    assert!(2 * events >= horizon, "{events}");
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
    // beyond the horizon the two separate, as chaos should
    let (dx_long, _, _) = std::panic::catch_unwind(|| compare("chaos, long", &p, &x0, 80))
        .unwrap_or((f64::INFINITY, 0.0, 0));
    eprintln!("chaos over 80 periods: worst state difference {dx_long:.2e}");
    assert!(dx_long > 1e-7, "{dx_long:e}");
}

#[test]
fn coupled_two_groups_with_a_passive_one_agree_with_diffsol() {
    // a passive group thrown off by a large shaker next to an actuated one (different r, phi)
    let p = params(
        0.9,
        1.7,
        0.03,
        vec![
            group(0.05, 1.0, 0.1, 1.0, vec![]),
            group(0.08, 1.2, 0.3, 0.9, vec![harm(1, 1.0, 0.3)]),
        ],
        vec![harm(1, 1.2, 0.0), harm(2, 0.3, 0.5)],
    );
    let sys = JumperStructure::new(p.clone()).unwrap();
    let x0 = sys.rest_state();
    let (dx, dt, events) = compare("shaken passive + actuated group", &p, &x0, 20);
    assert!(events >= 40, "{events}");
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
    let _ = sys.dim();
}

/// Critically damped legs whose eigenvalues repeat (issue #22): the minimal case
/// `tests/coupled_robustness.rs` shrank to when the engine's invariance residual bound was
/// tightened (two massless legs `r = 0.3, gamma = 1`, each a Jordan block at `-0.3` of the
/// structure-free flow: one defective cluster of four), here with actuators and a shaker so
/// that both jump, and two identical massive critically damped legs (their difference a Jordan
/// block decoupled from the structure). The null space of the squared polynomial gave these
/// clusters' bases to a residual of `4e-10` of `|A|` (accepted under the bound of `1e-9` then);
/// the engine now refines such a basis by Newton's method for the invariant subspace
/// (`engine/linear.rs`), so must solve them to the oracle's accuracy.
#[test]
fn coupled_repeated_critically_damped_legs_agree_with_diffsol() {
    let massless = params(
        0.2,
        1.4894400180244822,
        0.21051899269216112,
        vec![
            group(0.0, 0.3, 1.0, -0.23332289605860426, vec![harm(1, 1.5, 0.0)]),
            group(0.0, 0.3, 1.0, 1.0013524043501592, vec![harm(1, 1.2, 0.4)]),
        ],
        vec![harm(1, 0.5, 0.0)],
    );
    let massive = params(
        0.7,
        2.0,
        0.02,
        vec![
            group(0.1, 1.1, 1.0, 0.8, vec![harm(1, 1.5, 0.0)]),
            group(0.1, 1.1, 1.0, 0.8, vec![harm(1, 1.5, 0.0)]),
        ],
        vec![harm(1, 0.2, 0.0)],
    );
    for (name, p) in [("massless", &massless), ("massive", &massive)] {
        let x0 = JumperStructure::new(p.clone()).unwrap().rest_state();
        let (dx, dt, events) = compare(name, p, &x0, 10);
        // Take-offs and landings: the flows of the contact sets with and without the legs.
        assert!(events >= 2, "{name}: {events}");
        assert!(dx <= 1e-9, "{name}: {dx:e}");
        assert!(dt <= 1e-9, "{name}: {dt:e}");
    }
}
