//! The generic sweep, regime map and basins ([`saltus::analysis`]) against the paper model's own
//! 2-D analyses, and on the coupled model: determinism, shards, merge validation.

use crate::support::builders::shaken;
use saltus::Error;
use saltus::analysis::classify::{Classified, RunSpec};
use saltus::analysis::map::{self, Axis, BasinConfig, MapConfig};
use saltus::analysis::simulate::Admissibility;
use saltus::analysis::sweep;
use saltus::engine::system::Hybrid;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_structure::{Group, JumperStructure};

fn spec(transient: u64, keep: u64) -> RunSpec {
    RunSpec {
        transient,
        keep,
        tolerance: 1e-6,
        samples_per_period: 0,
    }
}

/// One passive group on a structure driven by a shaker.
fn coupled() -> JumperStructure {
    JumperStructure::new(shaken(1.0, 1.6, 0.05, Group::passive(0.1, 0.1), 1.8)).unwrap()
}

/// (a) The sweep in `eta` on the paper's model (the generic sweep, and the paper's record of it)
/// against code written apart from it: the Poincare points bit for bit against the 2-D
/// stroboscopic map of `saltus::models::jumper_floor::poincare` (the 2-D propagator), continued from value to value;
/// the label and `lambda1` against `saltus::models::jumper_floor::lyapunov` on the same run; the exact extremes, the
/// admissibility and the period against the summary of `saltus::models::jumper_floor::run::simulate` on the same run.
#[test]
fn sweep_matches_the_2d_section_and_runs() {
    use saltus::analysis::simulate::RunConfig;
    use saltus::models::jumper_floor::model::State;
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, SweepParam};
    let base = Params::new(0.1, 0.9, 0.2).unwrap();
    let cfg2 = SweepConfig {
        param: SweepParam::Eta,
        from: 0.2,
        to: 3.0,
        steps: 15,
        direction: Direction::Up,
        base,
        transient: 150,
        keep: 40,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let values = cfg2.values();
    let paper = saltus::models::jumper_floor::sweep::sweep(&cfg2, &|| {}).unwrap();
    let sys = JumperFloor::new(base).unwrap();
    let new = sweep::sweep(&sys, "eta", &values, &spec(150, 40)).unwrap();
    assert_eq!((paper.up.len(), new.len()), (values.len(), values.len()));
    let run = RunConfig::poincare_only(150, 40, Admissibility::default(), 1e-6);
    let mut start = [-1.0, 0.0];
    let mut labels = std::collections::BTreeSet::new();
    for ((&v, a), b) in values.iter().zip(&paper.up).zip(&new) {
        let p = Params::new(0.1, 0.9, v).unwrap();
        assert_eq!((a.value, b.value), (v, v));
        assert_eq!(a.poincare.len(), 40);
        for (j, q) in a.poincare.iter().enumerate() {
            let image = crate::support::paper::image(p, start, 151 + j as u32);
            assert_eq!(image, *q, "eta = {v}, point {j}");
            assert_eq!(b.poincare[j], q.to_vec());
        }
        let s0 = State::new(0.0, start[0], start[1]).unwrap();
        let e = saltus::models::jumper_floor::lyapunov::exponents(p, s0, &run, &Unwatched).unwrap();
        assert_eq!(a.regime, e.classify(1e-6), "eta = {v}");
        assert_eq!(a.lambda1.to_bits(), e.exponents_per_period[0].to_bits());
        assert_eq!(
            (b.regime, b.period, b.lambda1),
            (a.regime, a.period, a.lambda1)
        );
        assert_eq!(b.events_per_period, a.events_per_period);
        let s = saltus::models::jumper_floor::run::simulate(p, s0, &run, &Unwatched)
            .unwrap()
            .summary;
        assert_eq!(
            (a.f_min, a.f_max, a.z_min, a.z_max),
            (s.f_min, s.f_max, s.z_min, s.z_max),
            "eta = {v}"
        );
        assert_eq!(a.admissible, s.admissible);
        assert_eq!(a.period, s.period);
        assert_eq!(a.events_per_period, s.events_per_period);
        start = *a.poincare.last().unwrap();
        labels.insert(a.regime.label());
    }
    assert!(
        labels.len() >= 2,
        "the sweep should cross regimes: {labels:?}"
    );
    // Dense samples give max |z| from below, close to the exact extremes.
    let mut dense = spec(150, 40);
    dense.samples_per_period = 4000;
    let sampled = sweep::sweep(&sys, "eta", &values[..4], &dense).unwrap();
    for (a, b) in paper.up.iter().zip(&sampled) {
        let exact = a.z_max.abs().max(a.z_min.abs());
        let m = b.max_abs_state[0];
        assert!(
            m <= exact * (1.0 + 1e-12) && m >= exact - 1e-4,
            "{m} vs {exact}"
        );
    }
}

/// The hook sees the kept periods' segments, end to end.
#[test]
fn sweep_hook_sees_the_kept_segments() {
    let sys = coupled();
    let t = 2.0 * std::f64::consts::PI;
    let hook = |_: &JumperStructure, segs: &[(saltus::engine::linear::LinearFlow, f64, f64)]| {
        let mut ok = 1.0;
        for w in segs.windows(2) {
            if w[0].2 != w[1].1 {
                ok = 0.0;
            }
        }
        vec![segs.iter().map(|s| s.2 - s.1).sum::<f64>(), ok, segs[0].1]
    };
    let pts = sweep::sweep_with_hook(&sys, "omega", &[1.0], &spec(30, 10), Some(&hook)).unwrap();
    let e = &pts[0].extra;
    assert!((e[0] - 10.0 * t).abs() < 1e-9 && e[1] == 1.0, "{e:?}");
    assert!((e[2] - 30.0 * t).abs() < 1e-9);
    // Without dense samples (spec's samples_per_period = 0) no sampled maxima are recorded.
    assert!(pts[0].max_abs_state.is_empty() && pts[0].max_abs_rate.is_empty());
}

/// (b) The map on the paper's model over (omega, eta) (the generic map, and the paper's record
/// of it) against `saltus::models::jumper_floor::lyapunov` with extremes, run cell by cell along each row from the
/// previous cell's last Poincare point: the same labels, `lambda1` and exact `min f`, `max z`.
#[test]
fn map_matches_the_lyapunov_runs() {
    use saltus::analysis::simulate::RunConfig;
    use saltus::models::jumper_floor::model::State;
    let base = Params::new(0.1, 0.9, 1.0).unwrap();
    let cfg2 = saltus::models::jumper_floor::map::MapConfig {
        x: saltus::models::jumper_floor::map::Axis {
            param: saltus::models::jumper_floor::model::SweepParam::Omega,
            from: 0.6,
            to: 1.6,
            n: 5,
        },
        y: saltus::models::jumper_floor::map::Axis {
            param: saltus::models::jumper_floor::model::SweepParam::Eta,
            from: 0.3,
            to: 2.5,
            n: 4,
        },
        base,
        transient: 120,
        keep: 40,
        fresh: false,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let paper = saltus::models::jumper_floor::map::compute_rows(&cfg2, 0..4, &|| {}).unwrap();
    let sys = JumperFloor::new(base).unwrap();
    let cfg = MapConfig {
        x: Axis::new("omega", 0.6, 1.6, 5),
        y: Axis::new("eta", 0.3, 2.5, 4),
        run: spec(120, 40),
        fresh: false,
        limits: Default::default(),
    };
    let new = map::compute(&sys, &cfg, &|| {}).unwrap();
    let run = RunConfig::poincare_only(120, 40, Admissibility::default(), 1e-6);
    let mut labels = std::collections::BTreeSet::new();
    for (ra, rb) in paper.iter().zip(&new) {
        let mut start = State::at_rest(0.0);
        for (a, b) in ra.iter().zip(rb) {
            assert_eq!((a.ix, a.iy), (b.ix, b.iy));
            assert_eq!((a.x, a.y), (b.x, b.y));
            assert_eq!(a.regime, b.regime, "cell ({}, {})", a.x, a.y);
            assert_eq!(a.lambda1.to_bits(), b.lambda1.to_bits());
            let p = Params::new(0.1, a.x, a.y).unwrap();
            let e = saltus::models::jumper_floor::lyapunov::exponents_with_extremes(
                p, start, &run, &Unwatched,
            )
            .unwrap();
            let ex = e.extremes.unwrap();
            assert_eq!(a.regime, e.classify(1e-6), "cell ({}, {})", a.x, a.y);
            assert_eq!(a.lambda1.to_bits(), e.exponents_per_period[0].to_bits());
            assert_eq!((a.f_min(), a.z_max()), (ex.f_min, ex.z_max));
            assert_eq!(a.is_admissible(), ex.f_min >= -5.0 && ex.z_min >= -12.8);
            let last = e.poincare.last().unwrap();
            start = State::new(0.0, last[0], last[1]).unwrap();
            labels.insert(a.regime.label());
        }
    }
    assert!(labels.len() >= 3, "{labels:?}");
}

fn coupled_map_cfg() -> MapConfig {
    MapConfig {
        x: Axis::new("omega", 0.7, 1.3, 6),
        y: Axis::new("mu", 0.0, 0.4, 5),
        run: RunSpec {
            transient: 60,
            keep: 20,
            tolerance: 1e-6,
            samples_per_period: 4,
        },
        fresh: false,
        limits: Default::default(),
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// (c) The coupled model's map is byte-identical with 1 and 2 threads, and its shards merged
/// are the whole map.
#[test]
fn coupled_map_is_deterministic_and_shards_merge() {
    let sys = coupled();
    let cfg = coupled_map_cfg();
    let one = in_pool(1, || {
        map::to_text(&sys, &cfg, &map::compute(&sys, &cfg, &|| {}).unwrap())
    });
    let two = in_pool(2, || {
        map::to_text(&sys, &cfg, &map::compute(&sys, &cfg, &|| {}).unwrap())
    });
    assert_eq!(one, two);
    let mut labels = std::collections::BTreeMap::new();
    for l in one.lines().skip(2) {
        *labels
            .entry(l.split(',').nth(4).unwrap().to_string())
            .or_insert(0) += 1;
    }
    eprintln!("coupled map labels: {labels:?}");
    let shards: Vec<(String, String)> = (1..=3)
        .map(|k| {
            let rows = map::shard_rows(&cfg, k, 3).unwrap();
            let cells = map::compute_rows(&sys, &cfg, rows, &|| {}).unwrap();
            (format!("shard{k}.csv"), map::to_text(&sys, &cfg, &cells))
        })
        .collect();
    // In any order.
    let named: Vec<(&str, &str)> = shards
        .iter()
        .rev()
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    assert_eq!(map::merge_named(&named).unwrap(), one);
    // The map is not trivial: it holds jumping.
    assert!(one.contains(",P1,") || one.contains(",P2,"), "{one}");
    let columns = map::columns("omega", "mu", &sys.state_names(), sys.surfaces(), true);
    assert_eq!(one.lines().nth(1).unwrap(), columns.join(","));
    assert_eq!(
        one.lines().nth(2).unwrap().split(',').count(),
        columns.len()
    );
}

/// (d) Merge rejects a corrupted shard, naming its file and line.
#[test]
fn merge_rejects_corrupted_shards() {
    let sys = coupled();
    let mut cfg = coupled_map_cfg();
    cfg.x.n = 2;
    cfg.y.n = 2;
    cfg.run.transient = 10;
    let texts: Vec<String> = (1..=2)
        .map(|k| {
            let rows = map::shard_rows(&cfg, k, 2).unwrap();
            map::to_text(
                &sys,
                &cfg,
                &map::compute_rows(&sys, &cfg, rows, &|| {}).unwrap(),
            )
        })
        .collect();
    let ok = [("a.csv", texts[0].as_str()), ("b.csv", texts[1].as_str())];
    map::merge_named(&ok).unwrap();
    let check = |bad: String, line: usize, what: &str| {
        let e =
            map::merge_named(&[("a.csv", texts[0].as_str()), ("b.csv", bad.as_str())]).unwrap_err();
        match &e {
            Error::Shard { file, line: l, .. } => {
                assert_eq!((file.as_str(), *l), ("b.csv", line), "{what}: {e}")
            }
            _ => panic!("{what}: {e}"),
        }
        assert!(e.to_string().starts_with(&format!("b.csv:{line}:")), "{e}");
    };
    let lines: Vec<&str> = texts[1].lines().collect();
    let replace = |i: usize, new: &str| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[i] = new.to_string();
        l.join("\n") + "\n"
    };
    // A field of the second cell (line 4) garbled.
    let mut f: Vec<String> = lines[3].split(',').map(String::from).collect();
    f[7] = "zero".into();
    check(replace(3, &f.join(",")), 4, "lambda1 not a number");
    // A wrong regime code.
    let mut f: Vec<String> = lines[2].split(',').map(String::from).collect();
    f[5] = "77".into();
    check(replace(2, &f.join(",")), 3, "code");
    // A missing field (the last state maximum).
    let mut f: Vec<String> = lines[3].split(',').map(String::from).collect();
    f.pop();
    check(replace(3, &f.join(",")), 4, "short line");
    // An admissibility that is not a flag.
    let mut f: Vec<String> = lines[3].split(',').map(String::from).collect();
    f[11] = "yes".into();
    check(replace(3, &f.join(",")), 4, "admissible");
    // A shard of the formats before this one (the paper's and the hybrid map's) is refused,
    // saying so.
    for old in [
        "# saltus map x=omega:0.5:1.5:20 y=eta:0:3:20 gamma=0.1",
        "# saltus hybrid-map model=jumper-structure dim=6",
    ] {
        let e = map::merge_named(&[("a.csv", texts[0].as_str()), ("b.csv", &replace(0, old))])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("b.csv:1:") && e.contains("earlier saltus"),
            "{e}"
        );
    }
    // Another map's header.
    check(
        replace(0, &lines[0].replace("keep=20", "keep=21")),
        1,
        "header",
    );
    // A truncated last line.
    check(texts[1].trim_end_matches('\n').to_string(), 4, "truncated");
    // The same row twice.
    check(texts[0].clone(), 3, "duplicate row");
    // Coverage.
    let e = map::merge_named(&[("a.csv", texts[0].as_str())]).unwrap_err();
    assert!(
        matches!(
            e,
            Error::ShardsIncomplete {
                missing: 1,
                rows: 2,
                first: 1
            }
        ),
        "{e}"
    );
}

/// (e) A parameter the model does not have is an UnknownParameter error, for sweeps and maps.
#[test]
fn unknown_parameter_names_the_model() {
    let sys = coupled();
    let e = sweep::sweep(&sys, "eta", &[0.5, 1.0], &spec(10, 10)).unwrap_err();
    match e {
        Error::UnknownParameter { model, name, known } => {
            assert_eq!((model, name.as_str()), ("jumper-structure", "eta"));
            assert!(known.contains("mu") && known.contains("beta"));
        }
        e => panic!("{e}"),
    }
    let floor = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
    let e = sweep::sweep(&floor, "mu", &[], &spec(10, 10)).unwrap_err();
    assert!(matches!(e, Error::UnknownParameter { .. }), "{e}");
    let mut cfg = coupled_map_cfg();
    cfg.y.param = "groups[3].mu".into();
    let e = map::compute(&sys, &cfg, &|| {}).unwrap_err();
    assert!(matches!(e, Error::UnknownParameter { .. }), "{e}");
}

/// (f) Basins on the coupled model: a 5 x 5 grid over (z, zdot) runs, and every label agrees
/// with its periodicity and with its attractor's.
#[test]
fn coupled_basins_are_consistent() {
    let sys = coupled();
    let cfg = BasinConfig {
        base: None,
        a: (0, (-1.5, 0.5, 5)),
        b: (1, (-1.0, 1.0, 5)),
        run: spec(150, 32),
    };
    let b = map::basins(&sys, &cfg, &|| {}).unwrap();
    assert_eq!(b.cells.len(), 25);
    let total: usize = b.attractors.iter().map(|a| a.count).sum();
    assert_eq!(total, 25);
    for c in &b.cells {
        match c.regime {
            Classified::Periodic(n) => assert_eq!(n, c.period),
            Classified::Bobbing => assert_eq!(c.period, 1),
            _ => {}
        }
        let a = &b.attractors[c.id];
        if matches!(a.regime, Classified::Periodic(_) | Classified::Bobbing) {
            assert_eq!(a.regime, c.regime);
            assert_eq!(a.period, c.period);
        }
    }
    let found: Vec<String> = b
        .attractors
        .iter()
        .map(|a| format!("{} x{}", a.regime.label(), a.count))
        .collect();
    eprintln!("coupled basins: {found:?}");
    assert!(b.attractors[0].points.iter().all(|p| p.len() == 4));
    // Computed in blocks of rows and numbered afterwards (as `saltus.dask` splits them): the
    // same basins.
    let mut sigs = Vec::new();
    for rows in [0..2, 2..2, 2..5] {
        sigs.extend(map::basin_signatures(&sys, &cfg, rows, &|| {}).unwrap());
    }
    assert_eq!(map::basins_from_signatures(&sys, &cfg, &sigs).unwrap(), b);
    assert!(map::basins_from_signatures(&sys, &cfg, &sigs[..24]).is_err());
    assert!(map::basin_signatures(&sys, &cfg, 4..6, &|| {}).is_err());
}

/// (g) The sweep's features of the paper's 2-D sweep on the coupled model: both directions in
/// parallel, byte-identical with 1 and 2 threads; each value's kept points those of the
/// stroboscopic map (`analysis::section::points`, a loop written apart) from the previous
/// value's last point; transitions the label changes along each direction; each group's
/// extremes bounding the sampled `|z|`, the structure's bounding the sampled `|w|`, and the
/// admissibility judged on them.
#[test]
fn coupled_sweep_in_both_directions_with_extremes() {
    use saltus::analysis::classify::Record;
    use saltus::analysis::section::points;
    use saltus::analysis::simulate::AdmissibilityReport;
    use saltus::analysis::sweep::{Direction, SweepConfig, sweep_with};
    let sys = coupled();
    let limits = Admissibility::default();
    let mut run = spec(80, 30);
    run.samples_per_period = 16;
    let cfg = SweepConfig {
        direction: Direction::Both,
        record: Record {
            max_abs: true,
            extremes: true,
            admissibility: Some(limits),
        },
        ..SweepConfig::new("omega", sweep::values(0.8, 1.2, 5).unwrap(), run)
    };
    let one = in_pool(1, || sweep_with(&sys, &cfg, None, &|| {}).unwrap());
    let two = in_pool(2, || sweep_with(&sys, &cfg, None, &|| {}).unwrap());
    assert_eq!(format!("{one:?}"), format!("{two:?}"));
    assert_eq!((one.up.len(), one.down.len()), (5, 5));
    let mut labels = std::collections::BTreeSet::new();
    for (dir, vals, order) in [
        (Direction::Up, &one.up, cfg.values.clone()),
        (
            Direction::Down,
            &one.down,
            cfg.values.iter().rev().copied().collect(),
        ),
    ] {
        let mut start = sys.rest_state();
        for (v, &value) in vals.iter().zip(&order) {
            assert_eq!(v.value, value);
            let m = sys.with("omega", value).unwrap();
            let pts = points(&m, 0.0, &start, 110, &Unwatched).unwrap();
            for (p, q) in v.kept.poincare.iter().zip(&pts[80..]) {
                assert_eq!(p.as_slice(), q.as_slice(), "{dir:?} omega {value}");
            }
            start = pts[109].clone();
            let e = v.kept.extremes[0];
            let bound = e.z_min.abs().max(e.z_max.abs());
            assert!(v.kept.max_abs_state[0] <= bound * (1.0 + 1e-12), "{e:?}");
            assert!(e.f_min <= e.f_max && e.f_max <= 0.0, "{e:?}");
            let w = v.kept.structure.unwrap();
            assert!(
                v.kept.max_abs_state[2] <= w.w_max_abs * (1.0 + 1e-12),
                "{w:?}"
            );
            assert_eq!(
                v.kept.admissible,
                vec![AdmissibilityReport::judge(limits, e.f_min, e.z_min)]
            );
            assert_eq!(v.transient_used, 80);
            labels.insert(v.kept.regime.label());
        }
        let changes: Vec<(String, String)> = vals
            .windows(2)
            .filter(|w| w[0].kept.regime != w[1].kept.regime)
            .map(|w| (w[0].kept.regime.label(), w[1].kept.regime.label()))
            .collect();
        let listed: Vec<(String, String)> = one
            .transitions
            .iter()
            .filter(|t| t.direction == dir)
            .map(|t| (t.from.clone(), t.to.clone()))
            .collect();
        assert_eq!(changes, listed);
    }
    eprintln!(
        "coupled sweep labels: {labels:?}, transitions {:?}",
        one.transitions
    );
}

/// (h) The automatic transient on the coupled model (4-D states): it runs at least one window
/// past the fixed transient and ends settled or at its cap, and the kept periods that follow
/// are exactly those after a fixed transient of the periods it used.
#[test]
fn coupled_automatic_transient_keeps_what_a_fixed_one_keeps() {
    use saltus::analysis::sweep::{AutoTransient, SweepConfig, TransientEnd, sweep_with};
    let sys = coupled();
    let cfg = SweepConfig {
        auto: Some(AutoTransient { cap: 3000 }),
        ..SweepConfig::new("omega", vec![0.9, 1.0, 1.1], spec(60, 30))
    };
    let auto = sweep_with(&sys, &cfg, None, &|| {}).unwrap();
    let mut start: Option<Vec<f64>> = None;
    for v in &auto.up {
        assert!(v.transient_used >= 60 + 30 && v.transient_used <= 3000);
        assert_ne!(v.transient_end, TransientEnd::Fixed);
        assert_eq!(v.settled(), v.transient_end != TransientEnd::Cap);
        let fixed = SweepConfig {
            start: start.clone(),
            ..SweepConfig::new("omega", vec![v.value], spec(v.transient_used, 30))
        };
        let f = &sweep_with(&sys, &fixed, None, &|| {}).unwrap().up[0];
        assert_eq!(f.kept.poincare, v.kept.poincare, "omega {}", v.value);
        assert_eq!(f.kept.regime, v.kept.regime);
        assert_eq!(f.kept.exponents, v.kept.exponents);
        start = v.kept.poincare.last().map(|x| x.to_vec());
        eprintln!(
            "omega {}: {} periods ({}), {}",
            v.value,
            v.transient_used,
            v.transient_end.name(),
            v.kept.regime.label()
        );
    }
}

/// (i) Every map's cells record the exact extremes and admissibility (on the coupled model
/// here): each group's exact extremes bound its sampled `|z|` from above, the admissibility is
/// the limits' judgement of them, the text's `f_min`, `z_max`, `admissible` are those over every
/// group, and limits that are no limits are refused.
#[test]
fn coupled_map_records_the_extremes() {
    let sys = coupled();
    let cfg = coupled_map_cfg();
    let cells = map::compute(&sys, &cfg, &|| {}).unwrap();
    let text = map::to_text(&sys, &cfg, &cells);
    let mut lines = text.lines().skip(1);
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for (c, line) in cells.iter().flatten().zip(lines) {
        assert_eq!((c.extremes.len(), c.admissible.len()), (1, 1));
        let e = c.extremes[0];
        assert!(c.max_abs_state[0] <= e.z_min.abs().max(e.z_max.abs()) * (1.0 + 1e-12));
        assert_eq!(
            c.admissible[0].ok,
            e.f_min >= -5.0 && e.z_min >= -12.8,
            "{c:?}"
        );
        assert!(c.structure.is_some());
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[col("f_min")].parse::<f64>().unwrap(), e.f_min);
        assert_eq!(f[col("z_max")].parse::<f64>().unwrap(), e.z_max);
        assert_eq!(f[col("admissible")], c.admissible[0].ok.to_string());
        assert_eq!(
            f[col("contact_ratio")].parse::<f64>().unwrap(),
            c.contact_fraction[0]
        );
    }
    // Limits that are no limits (a positive force bound) are refused.
    let mut bad = cfg.clone();
    bad.limits.f_min = 1.0;
    assert!(map::compute_rows(&sys, &bad, 0..1, &|| {}).is_err());
}

/// (i') A map without dense samples has no sampled maxima: its columns are a sampled map's
/// without the `<q>_absmax` ones, and every other field is the same (the samples only read the
/// flow, they do not change it).
#[test]
fn a_map_without_samples_has_no_sampled_maxima() {
    let sys = coupled();
    let mut cfg = coupled_map_cfg();
    cfg.x.n = 3;
    cfg.y.n = 2;
    let sampled = map::to_text(&sys, &cfg, &map::compute(&sys, &cfg, &|| {}).unwrap());
    cfg.run.samples_per_period = 0;
    let cells = map::compute(&sys, &cfg, &|| {}).unwrap();
    assert!(cells.iter().flatten().all(|c| c.max_abs_state.is_empty()));
    let bare = map::to_text(&sys, &cfg, &cells);
    let names = |t: &str| -> Vec<String> {
        t.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(String::from)
            .collect()
    };
    let (with, without) = (names(&sampled), names(&bare));
    let absmax: Vec<&String> = with.iter().filter(|n| n.ends_with("_absmax")).collect();
    // w, wdot, z, zdot and the two accelerations wddot, zddot.
    assert_eq!(absmax.len(), sys.state_names().len() + 2, "{with:?}");
    let kept: Vec<&String> = with.iter().filter(|n| !n.ends_with("_absmax")).collect();
    assert_eq!(without.iter().collect::<Vec<_>>(), kept);
    for (a, b) in sampled.lines().skip(2).zip(bare.lines().skip(2)) {
        let a: Vec<&str> = a.split(',').take(without.len()).collect();
        let b: Vec<&str> = b.split(',').collect();
        assert_eq!(a, b);
    }
    // The header says which: merge checks the columns against it.
    assert!(
        bare.lines().next().unwrap().contains(" samples=0 "),
        "{bare}"
    );
    let shard = [("m.csv", bare.as_str())];
    assert_eq!(map::merge_named(&shard).unwrap(), bare);
}

/// (j) The paper's sweeps keep their own rules: one kept period is allowed there (the label
/// cannot then be periodic), while a generic run needs two.
#[test]
fn the_paper_sweep_keeps_its_one_period_minimum() {
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, SweepParam};
    let cfg = SweepConfig {
        param: SweepParam::Eta,
        from: 0.5,
        to: 1.0,
        steps: 2,
        direction: Direction::Up,
        base: Params::new(0.1, 0.9, 1.0).unwrap(),
        transient: 50,
        keep: 1,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let s = saltus::models::jumper_floor::sweep::sweep(&cfg, &|| {}).unwrap();
    assert!(s.up.iter().all(|p| p.poincare.len() == 1 && p.period == 0));
    let sys = JumperFloor::new(cfg.base).unwrap();
    assert!(sweep::sweep(&sys, "eta", &[0.5, 1.0], &spec(50, 1)).is_err());
}
