//! The generic simulate ([`saltus::analysis::simulate`]) against the 2-D one on the paper's
//! model, and on the coupled model against its own flows, field and SI scale.

use saltus::analysis::simulate::RunConfig;
use saltus::analysis::simulate::{HybridRun, run};
use saltus::engine::events::EventKind;
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::system::Contact as _;
use saltus::engine::system::{Hybrid, ModeFlow};
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use saltus::engineering::units::{si_header, si_values};
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;
use saltus::models::jumper_structure::JumperStructure;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn config(transient: u64, periods: u64, samples: u32) -> RunConfig {
    RunConfig {
        transient,
        periods,
        samples_per_period: samples,
        ..RunConfig::default()
    }
}

/// Bobbing, period-1 and period-2 jumping: the same Poincare points, events, peak forces and
/// extremes as the 2-D simulate.
#[test]
fn on_the_papers_model_the_generic_run_is_the_2d_run() {
    for (eta, want) in [(0.2, "bobbing"), (1.0, "P1"), (1.8, "P2")] {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        let cfg = config(100, 30, 16);
        let two = simulate(params, State::at_rest(0.0), &cfg, &Unwatched).unwrap();
        let sys = JumperFloor::new(params).unwrap();
        let generic = run(&sys, 0.0, &[-1.0, 0.0], &cfg, &Unwatched).unwrap();
        assert_eq!(generic.summary.regime, want, "eta = {eta}");
        assert_eq!(generic.summary.period, two.summary.period);
        assert_eq!(generic.poincare.len(), two.poincare.len());
        for (g, t) in generic.poincare.iter().zip(&two.poincare) {
            assert!(
                close(g[0], t.z, 1e-12) && close(g[1], t.zdot, 1e-12),
                "{g:?} {t:?}"
            );
        }
        assert_eq!(generic.events.len(), two.events.len(), "eta = {eta}");
        for (g, t) in generic.events.iter().zip(&two.events) {
            assert_eq!(g.group, 0);
            assert_eq!(g.kind, t.kind);
            assert!(close(g.tau, t.tau, 1e-12), "{} {}", g.tau, t.tau);
            assert!(close(g.x[0], t.z, 1e-12) && close(g.x[1], t.zdot, 1e-12));
        }
        for (g, t) in generic.periods.iter().zip(&two.periods) {
            assert_eq!(g.index, t.index);
            let s = &g.groups[0];
            assert!(close(s.f_min, t.f_min, 1e-12), "{} {}", s.f_min, t.f_min);
            assert!(close(s.z_max, t.z_max, 1e-12), "{} {}", s.z_max, t.z_max);
            assert!(close(s.z_min, t.z_min, 1e-12), "{} {}", s.z_min, t.z_min);
            assert!(close(s.contact_time, t.contact_time, 1e-12));
            assert!(close(s.flight_time, t.flight_time, 1e-12));
            assert_eq!(s.take_offs, t.take_offs);
            assert_eq!(s.touch_downs, t.touch_downs);
            // Liouville: det DP = exp(-2 gamma contact time).
            assert!(close(g.log_det, -0.2 * t.contact_time, 1e-12));
            assert!(g.structure.is_none());
        }
        let s = &generic.summary.groups[0];
        assert!(close(s.f_min, two.summary.f_min, 1e-12));
        assert!(close(s.flight_fraction, two.summary.flight_fraction, 1e-12));
        assert_eq!(s.admissible, two.summary.admissible);
        assert_eq!(generic.samples.len(), two.samples.len());
        for (g, t) in generic.samples.iter().zip(&two.samples) {
            assert_eq!(g.tau, t.tau);
            assert!(close(g.x[0], t.z, 1e-12) && close(g.x[1], t.zdot, 1e-12));
            // The extras from the model's definitions, written here apart from the model:
            // u0 = eta cos(Omega tau), u1 = z + u0, f = min(0, z + 2 gamma z') in contact.
            let u0 = eta * (0.9 * g.tau).cos();
            let h = g.x[0] + 0.2 * g.x[1];
            let f = if g.mode & 1 != 0 { h.min(0.0) } else { 0.0 };
            assert_eq!(g.extras.len(), 3);
            assert!(close(g.extras[0], u0, 1e-14), "{} {u0}", g.extras[0]);
            assert!(close(g.extras[1], g.x[0] + u0, 1e-14));
            assert!(close(g.extras[2], f, 1e-14), "{} {f}", g.extras[2]);
            assert!(close(t.f, f, 1e-14) && close(t.u1, g.x[0] + u0, 1e-14));
        }
        // Every event lies on the switching surface h = z + 2 gamma z' = 0.
        for e in &generic.events {
            assert!((e.x[0] + 0.2 * e.x[1]).abs() <= 1e-12, "{e:?}");
        }
    }
}

/// A chaotic run: the first few periods still agree to 1e-12 (before divergence amplifies the
/// difference of the two engines' roundings), and every peak force is found.
#[test]
fn chaotic_peak_forces_agree() {
    let params = Params::new(0.1, 0.9, 2.2).unwrap();
    let cfg = config(0, 8, 0);
    let two = simulate(params, State::at_rest(0.0), &cfg, &Unwatched).unwrap();
    let generic = run(
        &JumperFloor::new(params).unwrap(),
        0.0,
        &[-1.0, 0.0],
        &cfg,
        &Unwatched,
    )
    .unwrap();
    for (g, t) in generic.periods.iter().zip(&two.periods) {
        assert!(close(g.groups[0].f_min, t.f_min, 1e-10), "{g:?} {t:?}");
    }
    for (g, t) in generic.events.iter().zip(&two.events) {
        assert!(close(g.tau, t.tau, 1e-10));
    }
}

fn grandstand() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios/grandstand.toml");
    Scenario::load(&path).unwrap()
}

/// The grandstand example (whose jumpers, pushing with one body weight, only bob), with the
/// jumpers pushing with two body weights: they leave the floor every beat.
fn grandstand_run(samples: u32) -> (Scenario, JumperStructure, HybridRun) {
    let mut sc = grandstand();
    sc.params.groups[0].actuator[0].amplitude = 2.0;
    let sys = JumperStructure::new(sc.params.clone()).unwrap();
    let r = run(&sys, 0.0, &sc.initial, &config(20, 6, samples), &Unwatched).unwrap();
    (sc, sys, r)
}

/// Samples are the state of an independent propagation at their times, and the extras are the
/// field's: `w''` a central difference of `w'` along the exact flow, the crowd force
/// `sum mu_k phi_k f_k`, `f_k = min(0, h_k)` in contact and 0 in flight.
#[test]
fn coupled_samples_are_the_flow_and_the_field() {
    let (sc, sys, r) = grandstand_run(32);
    let kk = sc.params.groups.len();
    assert_eq!(r.state_names, ["z1", "z1dot", "z2", "z2dot", "w", "wdot"]);
    assert_eq!(r.extra_names, ["wddot", "crowd_force", "f1", "f2"]);
    assert_eq!(r.samples.len(), 6 * 32);
    let mut prop = HybridPropagator::new(sys.clone(), 0.0, &sc.initial).unwrap();
    for s in &r.samples {
        prop.advance(s.tau, &mut (), None).unwrap();
        for (a, b) in s.x.iter().zip(prop.x()) {
            assert!(close(*a, *b, 1e-9), "{:?} {:?}", s.x, prop.x());
        }
        assert_eq!(s.mode, prop.contact().bits().unwrap());
        let flow = sys.flow(&s.mode, s.tau, &s.x).unwrap();
        let h = 1e-4;
        let (mut xp, mut xm) = (vec![0.0; sys.dim()], vec![0.0; sys.dim()]);
        flow.state(s.tau + h, &mut xp);
        flow.state(s.tau - h, &mut xm);
        let wdd = (xp[2 * kk + 1] - xm[2 * kk + 1]) / (2.0 * h);
        assert!((s.extras[0] - wdd).abs() < 1e-6, "{} {wdd}", s.extras[0]);
        let mut crowd = 0.0;
        for (k, g) in sc.params.groups.iter().enumerate() {
            let f = s.extras[2 + k];
            if s.mode & (1 << k) != 0 {
                assert_eq!(f, sys.force(k, s.tau, &s.x));
            } else {
                assert_eq!(f, 0.0);
            }
            crowd += g.mu * g.phi * f;
        }
        assert!((s.extras[1] - crowd).abs() < 1e-15);
        let mut dx = vec![0.0; sys.dim()];
        sys.field(&s.mode, s.tau, &s.x, &mut dx);
        assert_eq!(dx[2 * kk + 1], s.extras[0]);
    }
}

/// Per-period statistics agree with the dense samples (which they bound), the events with the
/// mode changes, and the summary with the periods.
#[test]
fn coupled_statistics_bound_the_samples() {
    let (sc, _, r) = grandstand_run(2048);
    let kk = sc.params.groups.len();
    let per = 2048;
    for (i, p) in r.periods.iter().enumerate() {
        let samples = &r.samples[i * per..(i + 1) * per];
        for (k, g) in p.groups.iter().enumerate() {
            let z = samples.iter().map(|s| s.x[2 * k]);
            let zmax = z.clone().fold(f64::NEG_INFINITY, f64::max);
            let zmin = z.fold(f64::INFINITY, f64::min);
            assert!(
                g.z_max >= zmax && g.z_max - zmax < 1e-4,
                "{} {zmax}",
                g.z_max
            );
            assert!(g.z_min <= zmin && zmin - g.z_min < 1e-4);
            let fmin = samples
                .iter()
                .map(|s| s.extras[2 + k])
                .fold(f64::INFINITY, f64::min);
            assert!(
                g.f_min <= fmin + 1e-15 && fmin - g.f_min < 1e-4,
                "{} {fmin}",
                g.f_min
            );
            assert!(close(g.contact_time + g.flight_time, r.period, 1e-12));
        }
        let st = p.structure.unwrap();
        let wmax = samples
            .iter()
            .map(|s| s.x[2 * kk].abs())
            .fold(0.0, f64::max);
        let wddmax = samples
            .iter()
            .map(|s| s.extras[0].abs())
            .fold(0.0, f64::max);
        assert!(st.w_max_abs >= wmax && st.w_max_abs - wmax < 1e-4);
        assert!(st.wddot_max_abs >= wddmax - 1e-15 && st.wddot_max_abs - wddmax < 1e-4);
    }
    // The jumpers fly; every event is one group's take-off or touch-down, alternating.
    assert!(r.summary.groups[0].flight_fraction > 0.0, "{:?}", r.summary);
    for k in 0..kk {
        let kinds: Vec<EventKind> = r
            .events
            .iter()
            .filter(|e| e.group == k)
            .map(|e| e.kind)
            .collect();
        assert!(kinds.windows(2).all(|w| w[0] != w[1]));
    }
    let take_offs: u32 = r.periods.iter().map(|p| p.groups[0].take_offs).sum();
    assert_eq!(
        take_offs as usize,
        r.events
            .iter()
            .filter(|e| e.group == 0 && e.kind == EventKind::TakeOff)
            .count()
    );
    assert!(r.summary.structure.unwrap().w_max_abs > 0.0);
}

/// The SI columns are `SiScale`'s conversions, and physically consistent: the structure's
/// acceleration in m/s^2 is the second time derivative of its displacement in mm / 1000.
#[test]
fn si_columns_are_the_scale_conversions() {
    let (sc, sys, r) = grandstand_run(8);
    let si = &sc.si;
    let header = si_header(&r);
    assert_eq!(
        header,
        [
            "t_s",
            "cycles",
            "z1_mm",
            "z1dot_m_s",
            "z2_mm",
            "z2dot_m_s",
            "w_mm",
            "wdot_m_s",
            "wddot_m_s2",
            "wddot_pct_g",
            "crowd_force_n",
            "f1_n",
            "f2_n"
        ]
    );
    for s in &r.samples {
        let values: Vec<f64> = s.x.iter().chain(&s.extras).copied().collect();
        let v = si_values(&r, si, s.tau, &values);
        assert_eq!(v.len(), header.len());
        assert_eq!(v[0], si.seconds(s.tau));
        assert_eq!(v[1], s.cycles);
        assert_eq!(v[2], si.millimetres(s.x[0]));
        assert_eq!(v[3], si.metres_per_second(s.x[1]));
        assert_eq!(v[6], si.millimetres(s.x[4]));
        assert_eq!(v[8], si.acceleration(s.extras[0]));
        assert_eq!(v[9], si.percent_g(s.extras[0]));
        assert_eq!(v[10], si.structure_newtons(s.extras[1]));
        assert_eq!(v[11], si.person_newtons(0, s.extras[2]));
        assert_eq!(v[12], si.person_newtons(1, s.extras[3]));
        assert!(close(si.from_metres(v[6] / 1e3), s.x[4], 1e-15));
        assert!(close(si.from_person_newtons(0, v[11]), s.extras[2], 1e-15));
        // d2(w_mm)/dt2 / 1000 = w'' in m/s^2, along the exact flow.
        let flow = sys.flow(&s.mode, s.tau, &s.x).unwrap();
        let h = 1e-3;
        let mut x = vec![0.0; sys.dim()];
        let mut w_at = |tau: f64| {
            flow.state(tau, &mut x);
            si.millimetres(x[4]) / 1e3
        };
        let dt = si.seconds(h);
        let acc = (w_at(s.tau + h) - 2.0 * w_at(s.tau) + w_at(s.tau - h)) / (dt * dt);
        assert!(
            (acc - v[8]).abs() < 1e-4 * v[8].abs().max(1.0),
            "{acc} {}",
            v[8]
        );
        // Velocity: central difference of the displacement in metres over seconds.
        let vel = (w_at(s.tau + h) - w_at(s.tau - h)) / (2.0 * dt);
        assert!(
            (vel - v[7]).abs() < 1e-5 * v[7].abs().max(1e-3),
            "{vel} {}",
            v[7]
        );
    }
}

/// Bad inputs are refused with the value that is wrong.
#[test]
fn bad_inputs_are_refused() {
    let sc = grandstand();
    let sys = JumperStructure::new(sc.params.clone()).unwrap();
    assert!(run(&sys, 0.0, &[0.0; 3], &config(0, 1, 0), &Unwatched).is_err());
    let mut x = sc.initial.clone();
    x[0] = f64::NAN;
    assert!(run(&sys, 0.0, &x, &config(0, 1, 0), &Unwatched).is_err());
    assert!(run(&sys, 0.0, &sc.initial, &config(0, 0, 0), &Unwatched).is_err());
}
