//! The regime map of issue #6: Omega 0.5..1.5 x eta 0..3 at 400 x 400 points, 200 + 100 periods
//! each (48 million periods), on all cores. Target: at most 60 s on this 2-core machine.
//! `cargo bench -p saltus --bench map` (about ten runs: several minutes).
use criterion::{Criterion, criterion_group, criterion_main};
use saltus::analysis::simulate::Admissibility;
use saltus::models::jumper_floor::map::{Axis, MapConfig, compute_rows};
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::sweep::SweepParam;
use std::hint::black_box;

fn config(n: usize) -> MapConfig {
    MapConfig {
        x: Axis {
            param: SweepParam::Omega,
            from: 0.5,
            to: 1.5,
            n,
        },
        y: Axis {
            param: SweepParam::Eta,
            from: 0.0,
            to: 3.0,
            n,
        },
        base: Params::new(0.1, 0.9, 1.0).unwrap(),
        transient: 200,
        keep: 100,
        fresh: false,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    }
}

fn map(c: &mut Criterion) {
    let mut group = c.benchmark_group("map");
    group.sample_size(10);
    for n in [100, 400] {
        let cfg = config(n);
        group.bench_function(format!("{n}x{n}_omega_eta"), |b| {
            b.iter(|| black_box(compute_rows(&cfg, 0..n, &|| {}).unwrap().len()))
        });
    }
    group.finish();
}

criterion_group!(benches, map);
criterion_main!(benches);
