//! The regime map of issue #12: one group of active jumpers on a structure
//! ([`saltus::models::jumper_structure::demo_crowd`]: 4 Hz, 2% damping, people of 3 Hz), over
//! the jumping frequency ratio `omega` 0.4 .. 1.2 (1.2 - 3.6 Hz) x the mass ratio `mu` 0.05 .. 1,
//! 200 x 200 points, 200 + 100 periods each with the Lyapunov exponents of the kept periods,
//! rows in parallel. Target: at most 60 s on this 2-core machine.
//! `cargo bench -p saltus --bench coupled_map` (ten runs: several minutes).
use criterion::{Criterion, criterion_group, criterion_main};
use saltus::analysis::classify::RunSpec;
use saltus::analysis::map::{Axis, MapConfig, compute};
use saltus::models::jumper_structure::{JumperStructure, demo_crowd};
use std::hint::black_box;

fn map(c: &mut Criterion) {
    let sys = JumperStructure::new(demo_crowd(1, 1.5)).unwrap();
    let mut group = c.benchmark_group("coupled_map");
    group.sample_size(10);
    for n in [50, 200] {
        let cfg = MapConfig {
            x: Axis::new("omega", 0.4, 1.2, n),
            y: Axis::new("mu", 0.05, 1.0, n),
            run: RunSpec {
                transient: 200,
                keep: 100,
                tolerance: 1e-6,
                samples_per_period: 0,
            },
            fresh: false,
            limits: Default::default(),
        };
        group.bench_function(format!("{n}x{n}_jump_rate_mass_ratio"), |b| {
            b.iter(|| black_box(compute(&sys, &cfg, &|| {}).unwrap().len()))
        });
    }
    group.finish();
}

criterion_group!(benches, map);
criterion_main!(benches);
