//! The paper's Fig. 6 sweep: eta from 0 to 3 at step 0.001 (3001 values), 200 + 100 periods per
//! value, initial conditions continued, sweeping up: 900 300 forcing periods.
//! Issue #4 target: at most 1 s on this 2-core machine.
use criterion::{Criterion, criterion_group, criterion_main};
use saltus::analysis::simulate::Admissibility;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, SweepParam, sweep};
use std::hint::black_box;

fn fig6(c: &mut Criterion) {
    let config = SweepConfig {
        param: SweepParam::Eta,
        from: 0.0,
        to: 3.0,
        steps: 3001,
        direction: Direction::Up,
        base: Params::new(0.1, 0.9, 0.0).unwrap(),
        transient: 200,
        keep: 100,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("fig6_eta_0_to_3_step_0.001", |b| {
        b.iter(|| black_box(sweep(&config, &|| {}).unwrap().transitions.len()))
    });
    group.finish();
}

criterion_group!(benches, fig6);
criterion_main!(benches);
