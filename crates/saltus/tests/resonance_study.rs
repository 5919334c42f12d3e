//! The resonance study (`saltus::engineering::study`), each claim against an oracle that is not the study's
//! own output: the rigid-floor model built independently (`jumping::rigid_floor`), direct
//! Newton solves and multipliers on either side of each located bifurcation, brute-force runs
//! from the continued orbits, a sampled measure of the lost bands, and hand-made trend tables.

use saltus::analysis::classify::{Classified, RunSpec, run_kept};
use saltus::analysis::continuation::{BifurcationKind, BranchPoint, Continuation, VERIFY_TOL};
use saltus::analysis::orbit::find;
use saltus::analysis::section::map_n;
use saltus::engine::system::{BitSet, Contact, Hybrid};
use saltus::engine::watch::Unwatched;
use saltus::engineering::jumping::{dlfs, rigid_floor};
use saltus::engineering::study::intervals::{Interval, contains};
use saltus::engineering::study::{
    Metric, Study, StudyConfig, TREND_TOL_HZ, analyse, run, stable_jumping, trend,
};
use saltus::models::jumper_structure::JumperStructure;
use std::sync::OnceLock;

fn reduced() -> &'static Study {
    static S: OnceLock<Study> = OnceLock::new();
    S.get_or_init(|| run(&StudyConfig::reduced(), &|| {}).expect("the reduced study runs"))
}

/// The case of the reduced study with folds, doublings and grazings on its branch.
fn rich_case() -> &'static (
    saltus::engineering::study::Case,
    Vec<Continuation>,
    JumperStructure,
) {
    static C: OnceLock<(
        saltus::engineering::study::Case,
        Vec<Continuation>,
        JumperStructure,
    )> = OnceLock::new();
    C.get_or_init(|| analyse(&StudyConfig::reduced(), 2.0, 0.05, 0.01).expect("the case runs"))
}

fn jumps(modes: &[BitSet]) -> bool {
    modes.iter().any(|m| !m.contains(0))
}

/// As the structure's mass ratio goes to 0 the structure's DLFs become the rigid floor's, with
/// an error of order mu: the rigid floor from `jumping::rigid_floor` (a separate construction,
/// the structure's state absent from the Fourier integrals' model), the structure from the study.
#[test]
fn vanishing_mass_ratio_gives_the_rigid_floor_dlfs() {
    let cfg = StudyConfig::default();
    // 2.4 Hz: stable period-1 jumping on the rigid floor (the study's rigid row).
    let rate = 2.4;
    let rigid = rigid_floor((1.0, cfg.person_damping), cfg.omega(rate), cfg.actuator).unwrap();
    let x = map_n(&rigid, 0.0, &rigid.rest_state(), 300, false, &Unwatched)
        .unwrap()
        .x;
    let o = find(&rigid, 0.0, 1, &x, 1e-12, 50, &Unwatched).unwrap();
    assert!(o.stable() && o.period == 1);
    let r = dlfs(&rigid, 0, 0.0, &o.x, 1, 3).unwrap();
    assert!(r.contact_ratio < 1.0, "a jump, not bobbing");
    let mut errors = Vec::new();
    for mu in [1e-4, 1e-6] {
        let sys = cfg.model(2.0, mu, 0.02, rate).unwrap();
        let mut guess = o.x.clone();
        guess.truncate(2);
        guess.extend(sys.rest_state()[2..].iter());
        let x = map_n(&sys, 0.0, &guess, 300, false, &Unwatched).unwrap().x;
        let os = find(&sys, 0.0, 1, &x, 1e-12, 50, &Unwatched).unwrap();
        let d = dlfs(&sys, 0, 0.0, &os.x, 1, 3).unwrap();
        let e = d
            .amplitudes
            .iter()
            .zip(&r.amplitudes)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        errors.push(e);
    }
    assert!(errors[1] < 1e-4, "{errors:?}");
    assert!(
        errors[1] < 0.1 * errors[0],
        "the error is O(mu): {errors:?}"
    );
}

/// The real multiplier nearest `target` of the period-1 orbit found by Newton from `x` at `omega`.
fn real_multiplier_near(
    sys: &JumperStructure,
    omega: f64,
    x: &[f64],
    target: f64,
) -> Option<(f64, Vec<f64>)> {
    let m = sys.with("omega", omega).ok()?;
    let o = find(&m, 0.0, 1, x, 1e-12, 40, &Unwatched).ok()?;
    (o.period == 1).then_some(())?;
    let mu = o
        .multipliers
        .iter()
        .filter(|c| c.im.abs() < 1e-9)
        .map(|c| c.re)
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))?;
    Some((mu, o.x))
}

/// At every located period doubling a real multiplier crosses -1: direct Newton solves a
/// little on either side (not the continuation's bisection) give `mu + 1` of opposite signs.
#[test]
fn period_doublings_are_confirmed_by_solves_on_either_side() {
    let (case, _, sys) = rich_case();
    let cfg = StudyConfig::reduced();
    let pds: Vec<_> = case
        .boundaries
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling && b.period == 1)
        .collect();
    assert!(!pds.is_empty(), "the case has period doublings");
    for b in pds {
        assert!(b.check <= VERIFY_TOL, "{b:?}");
        let w = cfg.omega(b.rate_hz);
        let d = 1e-5;
        let lo = real_multiplier_near(sys, w - d, &b.x, -1.0).expect("an orbit below");
        let hi = real_multiplier_near(sys, w + d, &b.x, -1.0).expect("an orbit above");
        assert!(
            (lo.0 + 1.0) * (hi.0 + 1.0) < 0.0,
            "PD at {} Hz: multipliers {} and {}",
            b.rate_hz,
            lo.0,
            hi.0
        );
    }
}

/// At every located fold two period-1 orbits meet: on the side where they exist, Newton from
/// the fold point displaced along the null vector of `D P - I` finds two distinct orbits whose
/// real multipliers nearest +1 lie on opposite sides of it.
#[test]
fn folds_are_confirmed_by_two_orbits_on_one_side() {
    let (case, _, sys) = rich_case();
    let cfg = StudyConfig::reduced();
    let folds: Vec<_> = case
        .boundaries
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold && b.period == 1)
        .collect();
    assert!(!folds.is_empty(), "the case has folds");
    for b in folds {
        let w = cfg.omega(b.rate_hz);
        let at = sys.with("omega", w).unwrap();
        let j = map_n(&at, 0.0, &b.x, 1, true, &Unwatched)
            .unwrap()
            .jacobian
            .unwrap();
        let n = j.nrows();
        let svd = (j - nalgebra::DMatrix::<f64>::identity(n, n)).svd(false, true);
        let k = (0..n)
            .min_by(|&p, &q| svd.singular_values[p].total_cmp(&svd.singular_values[q]))
            .unwrap();
        let v: Vec<f64> = svd.v_t.unwrap().row(k).iter().copied().collect();
        let mut confirmed = false;
        for side in [1.0, -1.0] {
            let dw = side * 1e-6;
            let mut found: Vec<(f64, Vec<f64>)> = Vec::new();
            for amp in [1e-3, -1e-3, 3e-3, -3e-3, 1e-2, -1e-2] {
                let g: Vec<f64> = b.x.iter().zip(&v).map(|(x, v)| x + amp * v).collect();
                if let Some(s) = real_multiplier_near(sys, w + dw, &g, 1.0) {
                    let dist =
                        s.1.iter()
                            .zip(&b.x)
                            .map(|(a, c)| (a - c).powi(2))
                            .sum::<f64>()
                            .sqrt();
                    let new = found.iter().all(|f| {
                        f.1.iter()
                            .zip(&s.1)
                            .map(|(a, c)| (a - c).powi(2))
                            .sum::<f64>()
                            .sqrt()
                            > 1e-7
                    });
                    if dist < 0.1 && new {
                        found.push(s);
                    }
                }
            }
            if found.len() >= 2
                && found.iter().any(|f| f.0 > 1.0)
                && found.iter().any(|f| f.0 < 1.0)
            {
                confirmed = true;
            }
        }
        assert!(confirmed, "fold at {} Hz", b.rate_hz);
    }
}

/// Events per period from a plain run (`run_kept`'s contact history), on the orbit Newton finds
/// at `omega` from `x`.
fn events_per_period(sys: &JumperStructure, omega: f64, x: &[f64]) -> f64 {
    let m = sys.with("omega", omega).unwrap();
    let o = find(&m, 0.0, 1, x, 1e-12, 40, &Unwatched).unwrap();
    let spec = RunSpec {
        transient: 0,
        keep: 4,
        tolerance: 1e-6,
        samples_per_period: 0,
    };
    run_kept(&m, &o.x, &spec, None)
        .unwrap()
        .history
        .events_per_period()
}

/// At every located grazing the orbit's number of take-offs and touch-downs per period changes:
/// counted by plain runs on the orbits on either side.
#[test]
fn grazings_change_the_event_count() {
    let (case, _, sys) = rich_case();
    let cfg = StudyConfig::reduced();
    let g: Vec<_> = case
        .boundaries
        .iter()
        .filter(|b| b.kind == BifurcationKind::Grazing && b.period == 1)
        .collect();
    assert!(!g.is_empty(), "the case has grazings");
    for b in g {
        let w = cfg.omega(b.rate_hz);
        let below = events_per_period(sys, w - 1e-5, &b.x);
        let above = events_per_period(sys, w + 1e-5, &b.x);
        assert_ne!(below, above, "grazing at {} Hz", b.rate_hz);
    }
}

/// The branch point of `conts` nearest `omega` among those `pick` accepts.
fn nearest(
    conts: &[Continuation],
    omega: f64,
    pick: impl Fn(&BranchPoint) -> bool,
) -> Option<&BranchPoint> {
    conts
        .iter()
        .flat_map(|c| c.branches.iter().filter(|b| b.period == 1))
        .flat_map(|b| b.points.iter())
        .filter(|p| pick(p))
        .min_by(|a, b| (a.value - omega).abs().total_cmp(&(b.value - omega).abs()))
}

/// Inside each stable interval a brute-force run from the continued orbit, perturbed, comes
/// back to it as period-1 jumping; inside each band the structure loses, a run from the
/// (unstable) period-1 orbit, barely perturbed, leaves it.
#[test]
fn brute_force_agrees_with_the_continuation() {
    let (case, conts, sys) = rich_case();
    let cfg = StudyConfig::reduced();
    let spec = RunSpec {
        transient: 300,
        keep: 16,
        tolerance: 1e-6,
        samples_per_period: 0,
    };
    let mut checked = 0;
    for i in case.stable_p1.iter().filter(|i| i.width() > 0.02) {
        let w = cfg.omega(0.5 * (i.from + i.to));
        let p = nearest(conts, w, |p| p.stable && jumps(&p.modes)).unwrap();
        assert!(contains(&case.stable_p1, cfg.hz(p.value)));
        let m = sys.with("omega", p.value).unwrap();
        let x0: Vec<f64> = p.x.iter().map(|v| v + 1e-3).collect();
        let k = run_kept(&m, &x0, &spec, None).unwrap();
        assert_eq!(
            k.regime,
            Classified::Periodic(1),
            "at {} Hz",
            cfg.hz(p.value)
        );
        assert!(k.history.contact_fraction()[0] < 1.0);
        let last = k.poincare.last().unwrap();
        let d = last
            .iter()
            .zip(&p.x)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 1e-6, "back on the continued orbit: {d}");
        checked += 1;
    }
    assert!(checked >= 2, "{checked} stable intervals checked");
    let full = reduced()
        .cases
        .iter()
        .find(|c| c.mu == case.mu && c.zeta == case.zeta)
        .unwrap();
    assert_eq!(full.stable_p1, case.stable_p1);
    let res = &full.resonances[0];
    assert!(res.lost_hz > 0.1, "the case loses a band: {res:?}");
    let mut left = 0;
    for gap in saltus::engineering::study::intervals::complement(&case.stable_p1, res.band) {
        if gap.width() < 0.02 {
            continue;
        }
        let w = cfg.omega(0.5 * (gap.from + gap.to));
        let Some(p) = nearest(conts, w, |p| !p.stable) else {
            continue;
        };
        if !Interval::new(gap.from, gap.to).contains(cfg.hz(p.value)) {
            continue;
        }
        let m = sys.with("omega", p.value).unwrap();
        let x0: Vec<f64> = p.x.iter().map(|v| v + 1e-8).collect();
        let x = map_n(&m, 0.0, &x0, 400, false, &Unwatched).unwrap().x;
        let d = x
            .iter()
            .zip(&p.x)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d > 1e-4,
            "the unstable orbit at {} Hz is left: {d}",
            cfg.hz(p.value)
        );
        left += 1;
    }
    assert!(left >= 1);
}

/// Every brute-force period-1 jump of the reduced study lies in the continuation's stable set,
/// and every listed fold, doubling and Neimark-Sacker point passed the verification.
#[test]
fn the_sweeps_period_one_jumps_lie_in_the_stable_sets() {
    let s = reduced();
    for c in std::iter::once(&s.rigid).chain(&s.cases) {
        assert_eq!(
            c.agreement.p1_confirmed, c.agreement.p1_points,
            "mu {} zeta {}: {:?}",
            c.mu, c.zeta, c.agreement.p1_unconfirmed_hz
        );
        for p in c.up.iter().chain(&c.down).filter(|p| p.is_p1_jumping()) {
            assert!(contains(&c.stable_p1, p.rate_hz));
        }
        for b in &c.boundaries {
            if b.kind != BifurcationKind::Grazing {
                assert!(b.check <= VERIFY_TOL, "{b:?}");
            }
        }
    }
}

/// The lost band is the measure of (rigid stable set) minus (structure stable set) within the
/// band: recomputed by sampling the band on a fine grid.
#[test]
fn lost_bands_match_a_sampled_measure() {
    let s = reduced();
    for c in &s.cases {
        for r in &c.resonances {
            let n = 200_000;
            let h = r.band.width() / n as f64;
            let count = (0..n)
                .map(|k| r.band.from + (k as f64 + 0.5) * h)
                .filter(|&f| contains(&s.rigid.stable_p1, f) && !contains(&c.stable_p1, f))
                .count();
            let sampled = count as f64 * h;
            assert!(
                (sampled - r.lost_hz).abs() <= 4.0 * h * (c.stable_p1.len() + 2) as f64,
                "{} vs {}",
                sampled,
                r.lost_hz
            );
            assert_eq!(r.stable_at_resonance, contains(&c.stable_p1, r.rate_hz));
        }
    }
}

/// The stable set of a continuation: its ends are located bifurcations (not branch points).
#[test]
fn stable_interval_ends_are_located_bifurcations() {
    let (_, conts, _) = rich_case();
    let cfg = StudyConfig::reduced();
    let bifs: Vec<f64> = conts
        .iter()
        .flat_map(|c| c.bifurcations.iter().map(|b| b.value))
        .collect();
    for c in conts {
        for i in stable_jumping(c, cfg.max_step) {
            for end in [i.from, i.to] {
                let at_range =
                    (end - c.config.from).abs() < 1e-12 || (end - c.config.to).abs() < 1e-12;
                let located = bifs.iter().any(|b| (b - end).abs() < 1e-12);
                assert!(at_range || located, "end {end} of {i:?}");
            }
        }
    }
}

/// The trends: hand-made tables with known answers.
#[test]
fn trend_verdicts_on_hand_made_tables() {
    let mus = [0.05, 0.5, 1.0];
    let zs = [0.01, 0.05];
    // Lost band falls with damping and grows with mu: Yao's trend.
    let good = vec![vec![0.2, 0.1], vec![0.5, 0.3], vec![0.8, 0.6]];
    let t = trend(Metric::LostHz, 2.0, 1, &mus, &zs, good);
    assert_eq!((t.damping_helps, t.mass_helps), (3, 2));
    assert!(t.reproduces);
    assert_eq!((t.worst, t.best), (0.8, 0.1));
    // Damping makes the middle row worse by more than the tolerance.
    let bad = vec![
        vec![0.2, 0.1],
        vec![0.5, 0.5 + 2.0 * TREND_TOL_HZ],
        vec![0.8, 0.6],
    ];
    let t = trend(Metric::LostHz, 2.0, 1, &mus, &zs, bad);
    assert_eq!((t.damping_helps, t.mass_helps), (2, 2));
    assert!(!t.reproduces);
    // Within the tolerance counts as equal; a NaN entry breaks its row and column.
    let flat = vec![
        vec![0.5, 0.5 + 0.5 * TREND_TOL_HZ],
        vec![0.5, 0.5],
        vec![0.5, f64::NAN],
    ];
    let t = trend(Metric::LostHz, 2.0, 1, &mus, &zs, flat);
    assert_eq!((t.damping_helps, t.mass_helps), (2, 1));
    assert!(!t.reproduces);
    // The drop-out is better when larger.
    let drop = vec![vec![0.4, 0.9], vec![0.2, 0.5], vec![0.1, 0.3]];
    let t = trend(Metric::DropOut, 2.0, 1, &mus, &zs, drop);
    assert_eq!((t.damping_helps, t.mass_helps), (3, 2));
    assert!(t.reproduces);
}

/// The study's trends are recounted from its cases' resonances by a second, direct count.
#[test]
fn the_studys_trends_follow_from_its_numbers() {
    let s = reduced();
    assert!(!s.trends.is_empty());
    for t in &s.trends {
        let value = |mu: f64, zeta: f64| {
            let c = s
                .cases
                .iter()
                .find(|c| c.structure_hz == t.structure_hz && c.mu == mu && c.zeta == zeta)
                .unwrap();
            let r = c
                .resonances
                .iter()
                .find(|r| r.harmonic == t.harmonic)
                .unwrap();
            match t.metric {
                Metric::LostHz => r.lost_hz,
                Metric::DropOut => r.drop_out[0].max(r.drop_out[1]),
            }
        };
        // The reduced study's lists are increasing: compare neighbours directly.
        let worse = |a: f64, b: f64| match t.metric {
            Metric::LostHz => b > a + TREND_TOL_HZ,
            Metric::DropOut => b < a - saltus::engineering::study::TREND_TOL_RATIO,
        };
        let mut damping_helps = 0;
        for &mu in &t.mass_ratios {
            if t.damping
                .windows(2)
                .all(|z| !worse(value(mu, z[0]), value(mu, z[1])))
            {
                damping_helps += 1;
            }
        }
        let mut mass_helps = 0;
        for &z in &t.damping {
            // From light (large mu) to heavy (small mu): never worse.
            if t.mass_ratios
                .windows(2)
                .all(|m| !worse(value(m[1], z), value(m[0], z)))
            {
                mass_helps += 1;
            }
        }
        assert_eq!(
            (t.damping_helps, t.mass_helps),
            (damping_helps, mass_helps),
            "{t:?}"
        );
    }
}

/// Bad settings are one error naming the setting, never a panic.
#[test]
fn bad_settings_are_named_errors() {
    let mut c = StudyConfig::reduced();
    c.mass_ratios.clear();
    assert!(
        run(&c, &|| {})
            .unwrap_err()
            .to_string()
            .contains("mass_ratios")
    );
    let mut c = StudyConfig::reduced();
    c.actuator = f64::NAN;
    assert!(c.validate().unwrap_err().to_string().contains("actuator"));
    let mut c = StudyConfig::reduced();
    c.rate_to_hz = c.rate_from_hz;
    assert!(c.validate().unwrap_err().to_string().contains("rate_to_hz"));
    let mut c = StudyConfig::reduced();
    c.window = 1.5;
    assert!(c.validate().unwrap_err().to_string().contains("window"));
    let mut c = StudyConfig::reduced();
    c.damping = vec![-0.01];
    assert!(c.validate().unwrap_err().to_string().contains("damping"));
}

/// The occupied structure's frequencies are those of the undamped two-mass oscillator
/// (person of stiffness k on a structure of stiffness K, `m / M = mu`), whose squared
/// frequencies (in units of the person's) solve `s^2 - (1 + mu + beta^2) s + beta^2 = 0`.
#[test]
fn occupied_frequencies_are_the_two_mass_oscillators() {
    let cfg = StudyConfig {
        person_damping: 0.0,
        ..StudyConfig::default()
    };
    for (fs, mu) in [(2.0, 0.05), (4.0, 1.0), (6.0, 0.3)] {
        let sys = cfg.model(fs, mu, 0.0, 2.0).unwrap();
        let got = saltus::engineering::study::occupied_hz(&cfg, &sys);
        let beta = fs / cfg.person_hz;
        let b = 1.0 + mu + beta * beta;
        let disc = (b * b - 4.0 * beta * beta).sqrt();
        let want = [0.5 * (b - disc), 0.5 * (b + disc)].map(|s: f64| s.sqrt() * cfg.person_hz);
        assert_eq!(got.len(), 2);
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-9 * w, "{got:?} vs {want:?}");
        }
    }
}
