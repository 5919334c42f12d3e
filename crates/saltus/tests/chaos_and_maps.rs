//! Lyapunov exponents, regime maps with shards, and basins.

use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::lyapunov::{CHAOS_THRESHOLD, Classified, exponents};
use saltus::models::jumper_floor::map::{
    Axis, BasinConfig, MapConfig, basins, compute_rows, merge, shard_rows, to_text,
};
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::orbit::find;
use saltus::models::jumper_floor::sweep::SweepParam;

fn run(periods: u64) -> RunConfig {
    RunConfig {
        transient: 1000,
        periods,
        samples_per_period: 0,
        ..RunConfig::default()
    }
}

#[test]
fn lambda1_on_a_stable_orbit_is_log_of_its_largest_multiplier() {
    for (eta, n) in [(1.0, 1u32), (1.8, 2), (2.3, 4)] {
        let p = Params::new(0.1, 0.9, eta).unwrap();
        let e = exponents(p, State::at_rest(0.0), &run(20_000), &Unwatched).unwrap();
        assert!(e.exponents[0] < 0.0);
        let last = *e.poincare.last().unwrap();
        let o = find(p, n, last, 1e-13, 30, &Unwatched).unwrap();
        let m = o.multipliers[0];
        // Per forcing period: log |mu| / n; per unit tau: divided by T as well.
        let want = m[0].hypot(m[1]).ln() / f64::from(n);
        let got = e.exponents_per_period[0];
        assert!(
            (got - want).abs() < 5.0 * e.lambda1_stderr_per_period + 1e-6,
            "eta {eta}: {got} vs {want} (stderr {})",
            e.lambda1_stderr_per_period
        );
        assert!(
            (e.exponents[0] - want / p.period()).abs()
                < (5.0 * e.lambda1_stderr_per_period + 1e-6) / p.period()
        );
        assert_eq!(e.classify(1e-6), Classified::Periodic(n as usize));
    }
}

#[test]
fn lambda1_is_positive_in_the_chaotic_range_and_the_sum_rule_holds() {
    for eta in [2.2, 2.45, 2.9] {
        let p = Params::new(0.1, 0.9, eta).unwrap();
        let e = exponents(p, State::at_rest(0.0), &run(20_000), &Unwatched).unwrap();
        assert!(
            e.exponents_per_period[0] > CHAOS_THRESHOLD + 5.0 * e.lambda1_stderr_per_period,
            "eta {eta}: {:?}",
            e.exponents_per_period
        );
        assert_eq!(e.classify(1e-6), Classified::Chaotic);
    }
    for eta in [0.2, 1.0, 1.8, 2.2, 2.9] {
        let p = Params::new(0.1, 0.9, eta).unwrap();
        let e = exponents(p, State::at_rest(0.0), &run(2_000), &Unwatched).unwrap();
        // lambda1 + lambda2 = -2 gamma x contact fraction, the contact time measured on the run.
        assert!(e.sum_rule_error.abs() < 1e-12, "eta {eta}: {e:?}");
        assert!(e.contact_fraction > 0.0 && e.contact_fraction <= 1.0);
    }
}

fn small_map() -> MapConfig {
    MapConfig {
        x: Axis {
            param: SweepParam::Omega,
            from: 0.7,
            to: 1.2,
            n: 9,
        },
        y: Axis {
            param: SweepParam::Eta,
            from: 0.1,
            to: 2.5,
            n: 7,
        },
        base: Params::new(0.1, 0.9, 1.0).unwrap(),
        transient: 150,
        keep: 60,
        fresh: false,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    }
}

#[test]
fn a_merge_of_shards_equals_the_single_run_byte_for_byte() {
    let cfg = small_map();
    let whole = to_text(&cfg, &compute_rows(&cfg, 0..cfg.y.n, &|| {}).unwrap()).unwrap();
    let shards: Vec<String> = (1..=3)
        .rev()
        .map(|k| {
            let rows = shard_rows(&cfg, k, 3).unwrap();
            to_text(&cfg, &compute_rows(&cfg, rows, &|| {}).unwrap()).unwrap()
        })
        .collect();
    assert_eq!(merge(&shards).unwrap(), whole);
    // One thread gives the same text.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let single =
        one.install(|| to_text(&cfg, &compute_rows(&cfg, 0..cfg.y.n, &|| {}).unwrap()).unwrap());
    assert_eq!(single, whole);
    // A missing shard, or shards of another map, are refused.
    assert!(merge(&shards[..2]).is_err());
    let mut other = cfg;
    other.keep = 61;
    let foreign = to_text(
        &other,
        &compute_rows(&other, shard_rows(&other, 1, 3).unwrap(), &|| {}).unwrap(),
    )
    .unwrap();
    assert!(merge(&[shards[0].clone(), shards[1].clone(), foreign]).is_err());
    // The bottom row (eta = 0.1, below grazing at every Omega of the grid) bobs.
    assert!(whole.lines().nth(2).unwrap().contains(",bobbing,"));
}

#[test]
fn a_single_attractor_gives_a_uniform_basin() {
    let b = basins(
        &BasinConfig {
            params: Params::new(0.1, 0.9, 1.0).unwrap(),
            z: (-4.0, 2.0, 9),
            zdot: (-3.0, 3.0, 9),
            transient: 300,
            keep: 50,
        },
        &|| {},
    )
    .unwrap();
    assert_eq!(b.attractors.len(), 1, "{:?}", b.attractors);
    assert!(b.ids.iter().all(|&i| i == 0));
    assert_eq!(b.attractors[0].regime, Classified::Periodic(1));
}

/// Basins computed in blocks of rows (as `saltus.dask` splits them) and numbered afterwards are
/// the basins of one run, on a grid with two attractors (the explosion at eta = 2.41).
#[test]
fn basins_from_blocks_of_rows_are_the_whole_basins() {
    use saltus::models::jumper_floor::map::{basin_signatures, basins_from_signatures};
    let cfg = BasinConfig {
        params: Params::new(0.1, 0.9, 2.41).unwrap(),
        z: (-6.0, 6.0, 7),
        zdot: (-6.0, 6.0, 6),
        transient: 100,
        keep: 50,
    };
    let whole = basins(&cfg, &|| {}).unwrap();
    assert!(whole.attractors.len() >= 2, "{:?}", whole.attractors);
    let mut sigs = Vec::new();
    for rows in [0..1, 1..4, 4..4, 4..6] {
        sigs.extend(basin_signatures(&cfg, rows, &|| {}).unwrap());
    }
    assert_eq!(basins_from_signatures(&cfg, &sigs).unwrap(), whole);
    // A part missing, or rows outside the grid, are refused.
    assert!(basins_from_signatures(&cfg, &sigs[1..]).is_err());
    assert!(basin_signatures(&cfg, 5..7, &|| {}).is_err());
    let (z, zdot) = cfg.grid();
    assert_eq!((z[0], z[6], zdot.len()), (-6.0, 6.0, 6));
}

#[test]
fn bad_grids_and_ranges_are_rejected() {
    let mut cfg = small_map();
    cfg.x.n = 1;
    assert!(compute_rows(&cfg, 0..1, &|| {}).is_err());
    let mut cfg = small_map();
    cfg.y.to = cfg.y.from;
    assert!(cfg.validate().is_err());
    let mut cfg = small_map();
    cfg.y.param = SweepParam::Omega;
    assert!(cfg.validate().is_err());
    let cfg = small_map();
    assert!(shard_rows(&cfg, 0, 3).is_err());
    assert!(shard_rows(&cfg, 4, 3).is_err());
    assert!(compute_rows(&cfg, 0..100, &|| {}).is_err());
    let bad = BasinConfig {
        params: Params::new(0.1, 0.9, 1.0).unwrap(),
        z: (1.0, -1.0, 5),
        zdot: (-1.0, 1.0, 5),
        transient: 10,
        keep: 10,
    };
    assert!(basins(&bad, &|| {}).is_err());
}

/// Regression: the merge's shard check knew every map label but `airborne`, so a map with a
/// cell in the air the whole time could not be merged.
#[test]
fn shards_with_airborne_cells_merge() {
    let cfg = MapConfig {
        x: Axis {
            param: SweepParam::Omega,
            from: 0.9,
            to: 1.0,
            n: 2,
        },
        y: Axis {
            param: SweepParam::Eta,
            from: 50.0,
            to: 60.0,
            n: 2,
        },
        keep: 10,
        transient: 200,
        ..small_map()
    };
    let whole = to_text(&cfg, &compute_rows(&cfg, 0..cfg.y.n, &|| {}).unwrap()).unwrap();
    assert!(whole.contains(",airborne,"), "{whole}");
    let shards: Vec<String> = (1..=2)
        .map(|k| {
            to_text(
                &cfg,
                &compute_rows(&cfg, shard_rows(&cfg, k, 2).unwrap(), &|| {}).unwrap(),
            )
            .unwrap()
        })
        .collect();
    assert_eq!(merge(&shards).unwrap(), whole);
}

#[test]
fn every_regime_label_reads_back_as_its_regime() {
    let all = [
        Classified::Bobbing,
        Classified::Airborne,
        Classified::Chaotic,
        Classified::LongPeriod,
        Classified::Periodic(1),
        Classified::Periodic(64),
    ];
    for r in all {
        assert_eq!(Classified::from_label(&r.label()), Some(r));
    }
    for bad in ["P0", "P65", "P01", "P+1", "p1", "Bobbing", ""] {
        assert_eq!(Classified::from_label(bad), None, "{bad}");
    }
}
