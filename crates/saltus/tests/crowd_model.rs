//! The crowd model as a `Hybrid` model (`saltus::models::jumper_crowd`): the engine's generic
//! propagator and analyses on the crowd engine's series, against oracles outside that path:
//! the crowd engine's own run (`run_series`, a separately written driving loop whose series
//! the cross-check crate's integrator confirms), the one-mode engine (closed form of each
//! contact set) on a one-mode scenario, Liouville's closed form of `det DP`, finite
//! differences of the crowd engine's own map, and the orbit's fixed point re-run by
//! `run_series`.

use saltus::analysis::orbit::{Liouville, extremes, find};
use saltus::analysis::section::{map_n, points_after};
use saltus::analysis::simulate::{HybridRun, RunConfig, run, run_series};
use saltus::engine::system::Hybrid;
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use std::path::Path;
use std::sync::Arc;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name);
    Scenario::load(&p).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| rel(*x, *y))
        .fold(0.0, f64::max)
}

/// The crowd engine's own run of the scenario (the oracle's driving loop) from `x0` at
/// `tau = 0`: `transient` periods discarded, `periods` kept, no samples, the extremes at
/// `points`.
fn series_run(
    s: &Scenario,
    x0: &[f64],
    transient: u64,
    periods: u64,
    points: &[Vec<f64>],
) -> HybridRun {
    let cfg = RunConfig {
        transient,
        periods,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let sys = Arc::new(s.crowd_system());
    run_series(&sys, s.common_period(), 0.0, x0, &cfg, points, &Unwatched).unwrap()
}

/// A settled state of the scenario: its initial state after `n` periods of the crowd engine's
/// own run.
fn settled(s: &Scenario, n: u64) -> Vec<f64> {
    series_run(s, &s.initial, n, 1, &[]).poincare[0].to_vec()
}

/// `x` moved by `1e-3 (1 + |x_i|)` in every component, alternating in sign.
fn perturbed(x: &[f64]) -> Vec<f64> {
    x.iter()
        .enumerate()
        .map(|(i, v)| v + if i % 2 == 0 { 1e-3 } else { -1e-3 } * (1.0 + v.abs()))
        .collect()
}

/// Two modes: the generic propagator's stroboscopic points and events on the crowd model agree
/// with the crowd engine's own run over 50 periods (1e-10), with the same event sequence (who
/// switched, which way, in the same order) — two driving loops around one series.
#[test]
fn the_propagator_on_the_crowd_model_is_the_crowd_engines_run() {
    let s = scenario("two_mode_crosscheck.toml");
    let model = s.crowd_model().unwrap();
    assert_eq!(model.mode_count(), 2);
    let oracle = series_run(&s, &s.initial, 0, 50, &[]);
    let ours = run(&model, 0.0, &s.initial, &oracle.config, &Unwatched).unwrap();
    assert_eq!(ours.poincare.len(), 50);
    let worst = ours
        .poincare
        .iter()
        .zip(&oracle.poincare)
        .map(|(a, b)| max_rel(a.as_slice(), b.as_slice()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "stroboscopic points differ by {worst:e}");
    assert!(oracle.events.len() > 100, "{} events", oracle.events.len());
    assert_eq!(ours.events.len(), oracle.events.len());
    for (a, b) in ours.events.iter().zip(&oracle.events) {
        assert_eq!((a.group, a.kind), (b.group, b.kind));
        assert!(rel(a.tau, b.tau) < 1e-10, "{} vs {}", a.tau, b.tau);
    }
    // The exact extremes of each period against the crowd engine's.
    for (a, b) in ours.periods.iter().zip(&oracle.periods) {
        for (ga, gb) in a.groups.iter().zip(&b.groups) {
            assert!(rel(ga.z_max, gb.z_max) < 1e-10 && rel(ga.z_min, gb.z_min) < 1e-10);
            assert!(rel(ga.f_min, gb.f_min) < 1e-10);
            assert_eq!(
                (ga.take_offs, ga.touch_downs),
                (gb.take_offs, gb.touch_downs)
            );
        }
    }
}

/// A one-mode scenario on both engines: the period-1 orbit found by Newton on the crowd model
/// is the one found on the one-mode model (closed-form flows of each contact set, an
/// eigen-decomposition), point and multipliers; `det DP` is Liouville's closed form.
#[test]
fn a_one_mode_orbit_is_the_same_on_both_engines() {
    let s = scenario("concert_jumping.toml");
    let one = s.model().unwrap();
    let crowd = s.on_crowd_engine().crowd_model().unwrap();
    assert_eq!(crowd.mode_count(), 1);
    // Off the attractor, so that each Newton makes its own iterations.
    let guess = perturbed(
        &map_n(&one, 0.0, &s.initial, 300, false, &Unwatched)
            .unwrap()
            .x,
    );
    let a = find(&one, 0.0, 1, &guess, 1e-12, 50, &Unwatched).unwrap();
    let b = find(&crowd, 0.0, 1, &guess, 1e-12, 50, &Unwatched).unwrap();
    assert!(
        a.iterations >= 2 && b.iterations >= 2,
        "{} {}",
        a.iterations,
        b.iterations
    );
    // Measured: 1.3e-14 in the point, about 1e-13 in the multipliers.
    let d = max_rel(&a.x, &b.x);
    assert!(d < 1e-12, "orbit points differ by {d:e}");
    assert_eq!(a.multipliers.len(), b.multipliers.len());
    for (ma, mb) in a.multipliers.iter().zip(&b.multipliers) {
        assert!((ma - mb).norm() < 1e-11, "multiplier {ma} vs {mb}");
    }
    let l = Liouville::of_crowd(crowd.system());
    let t = crowd.period().unwrap();
    let expected = l.integral(t, &b.contact_time);
    assert!(
        (b.log_det - expected).abs() < 1e-10,
        "{} vs {expected}",
        b.log_det
    );
    let prod: f64 = b.multipliers.iter().map(|m| m.norm().ln()).sum();
    assert!(
        (prod - expected).abs() < 1e-7,
        "sum log |mu| {prod} vs {expected}"
    );
}

/// Two modes: Newton's period-1 orbit on the crowd model is a fixed point of the crowd
/// engine's own run (1e-10), its `D(P)` the central finite differences of that run's map
/// (1e-6 of each column), its multipliers' product is Liouville's, and its extremes are the crowd engine's of that period.
#[test]
fn a_two_mode_orbit_is_a_fixed_point_of_the_crowd_engine() {
    let s = scenario("two_mode_crosscheck.toml");
    let model = s.crowd_model().unwrap();
    let guess = perturbed(&settled(&s, 200));
    let orbit = find(&model, 0.0, 1, &guess, 1e-12, 50, &Unwatched).unwrap();
    assert!(orbit.iterations >= 2, "{} iterations", orbit.iterations);
    assert!(orbit.residual < 1e-11, "residual {:e}", orbit.residual);
    assert!(orbit.stable());
    let sys = s.crowd_system();
    let again = series_run(&s, &orbit.x, 0, 3, &[]);
    for p in &again.poincare {
        let d = max_rel(p.as_slice(), &orbit.x);
        assert!(d < 1e-10, "P^i(x) differs from x by {d:e}");
    }
    // D(P) against central finite differences of the crowd engine's own one-period map (a
    // separate driving loop): every column, relative to its largest entry.
    let map = |x: &[f64]| -> Vec<f64> { series_run(&s, x, 0, 1, &[]).poincare[0].to_vec() };
    for i in 0..orbit.x.len() {
        let h = 1e-6 * orbit.x[i].abs().max(1.0);
        let (mut xp, mut xm) = (orbit.x.clone(), orbit.x.clone());
        xp[i] += h;
        xm[i] -= h;
        let (fp, fm) = (map(&xp), map(&xm));
        let col = orbit.jacobian.column(i);
        let scale = col.abs().max().max(1e-3);
        for r in 0..orbit.x.len() {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            assert!(
                (col[r] - fd).abs() < 1e-6 * scale,
                "D(P)[{r},{i}] {} vs {fd}",
                col[r]
            );
        }
    }
    let expected = Liouville::of_crowd(&sys).integral(model.period().unwrap(), &orbit.contact_time);
    assert!((orbit.log_det - expected).abs() < 1e-10);
    let det = orbit.jacobian.determinant();
    assert!(
        rel(det.ln(), expected) < 1e-6,
        "ln det {} vs {expected}",
        det.ln()
    );
    // The orbit's exact extremes against the crowd engine's run of that period, at the
    // scenario's first response point.
    let tip = s.modes.as_ref().unwrap().points[0].mode_shape.clone();
    let r = series_run(&s, &orbit.x, 0, 1, &[tip]);
    let (groups, structure) = extremes(&model, 0.0, &orbit.x, 1).unwrap();
    let st = &r.periods[0];
    for (g, o) in groups.iter().zip(&st.groups) {
        assert!(rel(g.z_max, o.z_max) < 1e-10 && rel(g.f_min, o.f_min) < 1e-10);
    }
    let structure = structure.unwrap();
    assert!(rel(structure.wddot_max_abs, st.points[0].acc_max_abs) < 1e-10);
    assert!(rel(structure.w_max_abs, st.points[0].disp_max_abs) < 1e-10);
}

/// Parameters by name: the groups' (every group or one), the modes' `modes[j].beta` and
/// `modes[j].zeta`; the rest refused, naming what is taken. A changed mode frequency moves the
/// Poincare points, as the file with that frequency does.
#[test]
fn parameters_by_name() {
    let s = scenario("two_mode_crosscheck.toml");
    let m = s.crowd_model().unwrap();
    assert_eq!(m.get("modes[2].beta").unwrap(), 3.6);
    assert_eq!(m.get("groups[2].gamma").unwrap(), 0.3);
    assert!(m.get("gamma").is_err(), "gamma differs between groups");
    let e = m.get("beta").unwrap_err().to_string();
    assert!(e.contains("modes[1].beta"), "{e}");
    assert!(m.with("modes[3].beta", 1.0).is_err());
    assert!(m.with("mu", 1.0).is_err());
    assert!(m.with("modes[1].beta", -1.0).is_err());
    let moved = m.with("modes[1].beta", 2.2).unwrap();
    assert_eq!(moved.get("modes[1].beta").unwrap(), 2.2);
    assert_eq!(moved.get("modes[2].beta").unwrap(), 3.6);
    let a = points_after(&m, 0.0, &s.initial, 0, 3, &Unwatched).unwrap();
    let b = points_after(&moved, 0.0, &s.initial, 0, 3, &Unwatched).unwrap();
    assert!(max_rel(&a[2], &b[2]) > 1e-6);
    // The oracle: the file's mode 1 at 2.2 x 3 Hz = 6.6 Hz, loaded afresh.
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios/two_mode_crosscheck.toml");
    let text =
        std::fs::read_to_string(p)
            .unwrap()
            .replacen("natural_hz = 6.9", "natural_hz = 6.6", 1);
    let reloaded = Scenario::parse(&text, "reloaded.toml")
        .unwrap()
        .crowd_model()
        .unwrap();
    let c = points_after(&reloaded, 0.0, &s.initial, 0, 3, &Unwatched).unwrap();
    assert!(max_rel(&b[2], &c[2]) < 1e-10, "{:e}", max_rel(&b[2], &c[2]));
    let faster = m.with("omega", 0.75).unwrap();
    assert_eq!(faster.get("omega").unwrap(), 0.75);
}

/// The Lyapunov spectrum of two modes by the engine's generic tangent on the crowd model: its
/// sum against Liouville's closed form of the crowd's traces (`Liouville::of_crowd`, from the
/// parameters alone) at the contact fractions, to 1e-10 per period; and the spectrum of a
/// stable period-1 orbit's neighbourhood against the orbit's multipliers (the largest
/// exponent per period is `ln max |mu|`, 1e-3 over 3000 periods).
#[test]
fn the_crowd_spectrum_obeys_liouville_and_the_multipliers() {
    for name in ["two_mode_crosscheck.toml", "two_mode_tier.toml"] {
        let s = scenario(name);
        let model = s.crowd_model().unwrap();
        let sp =
            saltus::analysis::lyapunov::spectrum(&model, 0.0, &s.initial, 100, 300, &Unwatched)
                .unwrap();
        let sum: f64 = sp.per_period.iter().sum();
        let t = model.period().unwrap();
        let expected = t * Liouville::of_crowd(model.system()).integral(1.0, &sp.contact_fraction);
        assert!(
            (sum - expected).abs() < 1e-10,
            "{name}: {sum} vs {expected}"
        );
    }
    let s = scenario("two_mode_crosscheck.toml");
    let model = s.crowd_model().unwrap();
    let orbit = find(&model, 0.0, 1, &settled(&s, 200), 1e-12, 50, &Unwatched).unwrap();
    let sp =
        saltus::analysis::lyapunov::spectrum(&model, 0.0, &orbit.x, 0, 3000, &Unwatched).unwrap();
    let want = orbit.spectral_radius().ln();
    assert!(
        (sp.per_period[0] - want).abs() < 1e-3,
        "{} vs {want}",
        sp.per_period[0]
    );
}

/// A one-mode scenario whose flight contact set the one-mode engine cannot decompose (an
/// undamped mode shaken at its own frequency): `Scenario::lyapunov` runs it on the crowd engine
/// instead, and its spectrum obeys Liouville's closed form.
#[test]
fn an_unsolvable_one_mode_scenario_has_its_spectrum_on_the_crowd_engine() {
    let text = "rate_hz = 4.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.0\nmodal_mass_kg = 40000.0\n\
        [[structure.shaker]]\nn = 1\namplitude_n = 2000.0\n[[groups]]\npeople = 50\nnatural_hz = 3.0\n\
        damping_ratio = 0.1\n[[groups.actuator]]\nn = 1\namplitude_bw = 0.5\n";
    let s = Scenario::parse(text, "undamped.toml").unwrap();
    let one = s.model().unwrap();
    // From a state in flight: the flight contact set is met at once.
    let x0 = [0.2, 2.0, 0.0, 0.0];
    let e = saltus::analysis::lyapunov::spectrum(&one, 0.0, &x0, 10, 50, &Unwatched).unwrap_err();
    assert!(e.is_unsolvable(), "{e}");
    let r = s.lyapunov(&x0, 10, 200, &Unwatched).unwrap();
    assert_eq!(r.model, "crowd-modes-series");
    assert!(r.sum_rule_error.abs() < 1e-10, "{:e}", r.sum_rule_error);
}

/// One mode on the crowd engine takes the one-mode model's own parameter names (`beta`,
/// `zeta`, `mu`, `phi`, `shaker_<n>`, `groups[k].mu|phi`), as a one-mode scenario the one-mode
/// engine cannot solve is analysed there: each changed model against the one-mode engine's
/// model changed by the same name (two engines: Poincare points over 3 periods, 1e-10), and the
/// crowd model's field against the one-mode model's at a state off any trajectory (a leg in
/// contact stretched, `h_k > 0`: the linear field `c_k h_k`, not `min(0, h_k)`).
#[test]
fn one_mode_on_the_crowd_engine_takes_the_one_mode_names() {
    use saltus::engine::system::{BitSet, Contact};
    let s = scenario("grandstand.toml");
    let one = s.model().unwrap();
    let crowd = s.on_crowd_engine().crowd_model().unwrap();
    for (name, v) in [
        ("beta", 1.25),
        ("zeta", 0.03),
        ("mu", 0.05),
        ("phi", 0.8),
        ("groups[2].mu", 0.02),
        ("groups[1].phi", 0.9),
        ("shaker_1", 0.01),
        ("modes[1].beta", 1.4),
    ] {
        let one_name = if name == "modes[1].beta" {
            "beta"
        } else {
            name
        };
        let a = one.with(one_name, v).unwrap();
        let b = crowd.with(name, v).unwrap();
        assert_eq!(a.get(one_name).unwrap(), b.get(one_name).unwrap(), "{name}");
        let pa = points_after(&a, 0.0, &s.initial, 0, 3, &Unwatched).unwrap();
        let pb = points_after(&b, 0.0, &s.initial, 0, 3, &Unwatched).unwrap();
        let d = max_rel(&pa[2], &pb[2]);
        assert!(d < 1e-10, "{name}: the engines differ by {d:e}");
    }
    assert!(crowd.param_names().contains(&"groups[2].phi".to_string()));
    // Two modes have no `beta` of their own.
    assert!(
        scenario("two_mode_crosscheck.toml")
            .crowd_model()
            .unwrap()
            .with("beta", 1.0)
            .is_err()
    );
    // The field of the contact set {1} at a stretched leg.
    let x = [0.3, 0.5, -0.2, 0.1, 0.01, -0.02];
    let mut c = BitSet::default();
    c.insert(0);
    let (mut fa, mut fb) = ([0.0; 6], [0.0; 6]);
    one.field(&0b1, 0.7, &x, &mut fa);
    crowd.field(&c, 0.7, &x, &mut fb);
    assert!(one.h(0, 0.7, &x) > 0.0);
    assert!(max_rel(&fa, &fb) < 1e-14, "{fa:?} vs {fb:?}");
}

/// A crowd beyond the analyses' state dimension is refused in one line naming the limit
/// (their Jacobians are dense); `simulate` still takes it.
#[test]
fn a_crowd_too_large_for_the_analyses_is_refused_in_one_line() {
    let text = "rate_hz = 2.0\n[structure]\nnatural_hz = 6.0\ndamping_ratio = 0.02\nmodal_mass_kg = 60000.0\n\
        [[crowd]]\npeople = 600\nindividuals = 600\nmass_kg = 80.0\nnatural_hz = 3.0\ndamping_ratio = 0.1\n\
        amplitude_bw = 2.0\nphase_deg = 0.0\n";
    let s = Scenario::parse(text, "big.toml").unwrap();
    assert_eq!(s.initial.len(), 1202);
    let e = s.analysis_model().unwrap_err().to_string();
    assert!(e.contains("at most 1024") && !e.contains('\n'), "{e}");
}

/// The two-mode tier of examples/scenarios/two_mode_tier.toml with its first mode at 2.5 Hz and
/// the crowd jumping at 1.9 Hz: chaotic (`lyapunov`, 5000 periods: lambda1 = 0.095 +- 0.005
/// per period).
const CHAOTIC_TIER: &str = r#"
rate_hz = 1.9
[[structure.modes]]
natural_hz = 2.5
damping_ratio = 0.015
modal_mass_kg = 80000.0
[[structure.modes]]
natural_hz = 5.1
damping_ratio = 0.02
modal_mass_kg = 120000.0
[[groups]]
people = 150
natural_hz = 3.0
damping_ratio = 0.1
mode_shape = [1.0, -0.4]
[[groups.actuator]]
n = 1
amplitude_bw = 1.5
[[groups]]
people = 100
natural_hz = 5.0
damping_ratio = 0.4
mode_shape = [0.6, 0.9]
[[points]]
name = "tip"
mode_shape = [1.2, -0.5]
[run]
transient = 200
samples_per_period = 64
"#;

/// `lambda1` by one tangent vector is the first column of the full spectrum's QR accumulation
/// (the same propagation, the same pieces): the same exponent and standard error to rounding,
/// on a chaotic and a periodic tier.
#[test]
fn lambda1_by_one_tangent_is_the_spectrums_first() {
    let chaotic = Scenario::parse(CHAOTIC_TIER, "chaotic.toml").unwrap();
    for s in [chaotic, scenario("two_mode_crosscheck.toml")] {
        let model = s.crowd_model().unwrap();
        let x0 = settled(&s, 200);
        let t = model.period().unwrap();
        let tau0 = 200.0 * t;
        let sp =
            saltus::analysis::lyapunov::spectrum(&model, tau0, &x0, 0, 300, &Unwatched).unwrap();
        let (l1, se) =
            saltus::analysis::lyapunov::lambda1(&model, tau0, &x0, 300, &Unwatched).unwrap();
        assert!(
            (l1 - sp.per_period[0]).abs() < 1e-10,
            "{l1} vs {}",
            sp.per_period[0]
        );
        assert!(
            (se - sp.lambda1_stderr).abs() < 1e-10,
            "{se} vs {}",
            sp.lambda1_stderr
        );
    }
}

/// The assessment of several modes classifies a chaotic crowd `chaotic`, as the one-mode
/// assessment does, from the largest exponent over its window, and `simulate` reports that
/// exponent over its kept periods: against a separate long run's full spectrum
/// (`Scenario::lyapunov`, 5000 periods) within four combined standard errors.
#[test]
fn the_several_mode_assessment_finds_chaos() {
    use saltus::engineering::assess::AssessOptions;
    let s = Scenario::parse(CHAOTIC_TIER, "chaotic.toml").unwrap();
    let opts = AssessOptions {
        duration_s: 300.0,
        ..AssessOptions::default()
    };
    let a = saltus::engineering::modes::assess(&s, &opts, &Unwatched).unwrap();
    let long = s.lyapunov(&s.initial, 500, 5000, &Unwatched).unwrap();
    assert_eq!(long.regime, "chaotic");
    assert_eq!(
        a.regime, "chaotic",
        "lambda1 {} +- {}",
        a.lambda1, a.lambda1_stderr
    );
    let l = long.exponents_per_period[0];
    let se = long.lambda1_stderr.unwrap();
    let d = (a.lambda1 - l).abs();
    assert!(d < 4.0 * se.hypot(a.lambda1_stderr), "{} vs {l}", a.lambda1);
    // `simulate` reports the exponent over its kept periods too (one tangent vector on the
    // crowd model), above the chaotic rule's bar and within four standard errors of the long
    // run's.
    let config = RunConfig {
        transient: 500,
        periods: 600,
        samples_per_period: 0,
        ..s.run.config()
    };
    let (run, _) = s.simulate_with_jacobians(&config, &Unwatched).unwrap();
    let (l1, e1) = run.lambda1.expect("a common period: an exponent");
    assert!(l1 > 0.01_f64.max(3.0 * e1), "lambda1 {l1} +- {e1}");
    assert!((l1 - l).abs() < 4.0 * se.hypot(e1), "{l1} vs {l}");
    // Without a common period there is no exponent.
    let crowd = scenario("crowd_tier.toml");
    let a =
        saltus::engineering::modes::assess(&crowd, &AssessOptions::default(), &Unwatched).unwrap();
    assert!(a.lambda1.is_nan() && a.regime != "chaotic");
    let short = RunConfig {
        transient: 2,
        periods: 5,
        samples_per_period: 0,
        ..crowd.run.config()
    };
    let (run, _) = crowd.simulate_with_jacobians(&short, &Unwatched).unwrap();
    assert!(run.lambda1.is_none());
}
