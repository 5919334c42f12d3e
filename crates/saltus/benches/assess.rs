//! `saltus assess` (issue #13): one assessment of the concert scenario
//! (`examples/scenarios/concert_jumping.toml`: 150 calibrated jumpers and 200 passive
//! spectators on a 4 Hz mode, jumping at 2 Hz; 200 periods of transient, 60 s of event time at
//! 1000 Hz, with histories), target under 1 s; and the 201-point jump-rate sweep 1.5 .. 3.5 Hz,
//! target under 10 s on 2 cores. The scenario's load (with the calibration) is timed apart.
//! `cargo bench -p saltus --bench assess`.
use criterion::{Criterion, criterion_group, criterion_main};
use saltus::engine::watch::Unwatched;
use saltus::engineering::assess::{AssessOptions, assess, sweep};
use saltus::engineering::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios/concert_jumping.toml");
    let sc = Scenario::load(&path).unwrap();
    let opts = AssessOptions::default();
    let mut group = c.benchmark_group("assess");
    group.sample_size(10);
    group.bench_function("load_with_calibration", |b| {
        b.iter(|| black_box(Scenario::load(&path).unwrap().params.groups.len()))
    });
    group.bench_function("one_scenario_60s", |b| {
        b.iter(|| black_box(assess(&sc, &opts, &Unwatched).unwrap().vibration.max_rms_wb))
    });
    let values: Vec<f64> = (0..201).map(|i| 1.5 + 2.0 * i as f64 / 200.0).collect();
    group.bench_function("sweep_jump_hz_201", |b| {
        b.iter(|| {
            black_box(
                sweep(&sc, "jump_hz", &values, &opts, &|| {})
                    .unwrap()
                    .rows
                    .len(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
