//! Periodic orbits, continuation and Lyapunov exponents (issue #7).
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::bobbing::steady_state;
use saltus::models::jumper_floor::continuation::{ContinuationConfig, continue_orbit};
use saltus::models::jumper_floor::lyapunov::exponents;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::orbit::find;
use saltus::models::jumper_floor::sweep::SweepParam;
use std::hint::black_box;

fn analysis(c: &mut Criterion) {
    let mut group = c.benchmark_group("analysis");
    group.sample_size(20);
    // Newton for the period-2 orbit at eta = 1.8 from a guess 0.05 off.
    let p = Params::new(0.1, 0.9, 1.8).unwrap();
    let x = find(p, 2, [-1.5, 3.0], 1e-12, 50, &Unwatched).unwrap().x;
    group.bench_function("orbit_newton_P2", |b| {
        b.iter(|| {
            black_box(
                find(p, 2, [x[0] + 0.05, x[1] - 0.05], 1e-12, 50, &Unwatched)
                    .unwrap()
                    .iterations,
            )
        })
    });
    // The period-1 branch from bobbing to eta = 2.1 with the cascade three doublings deep.
    let base = Params::new(0.1, 0.9, 0.1).unwrap();
    let cfg = ContinuationConfig {
        param: SweepParam::Eta,
        from: 0.1,
        to: 2.1,
        base,
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: 3,
        reverse: false,
        children_to_first_doubling: false,
    };
    let start = steady_state(&base, 0.0).unwrap();
    group.bench_function("continuation_eta_0.1_to_2.1_cascade", |b| {
        b.iter(|| {
            black_box(
                continue_orbit(&cfg, start, &Unwatched)
                    .unwrap()
                    .bifurcations
                    .len(),
            )
        })
    });
    // The cascade six levels down (issue #11): doublings to P32 -> P64 at Omega = 0.9, each
    // branch born at a doubling followed to its own first doubling, each doubling verified.
    let deep = ContinuationConfig {
        to: 2.2,
        switch_depth: 5,
        children_to_first_doubling: true,
        ..cfg
    };
    group.bench_function("continuation_cascade_six_levels", |b| {
        b.iter(|| {
            black_box(
                continue_orbit(&deep, start, &Unwatched)
                    .unwrap()
                    .cascade()
                    .doublings
                    .len(),
            )
        })
    });
    // Lyapunov exponents: 10 000 periods in chaos.
    let chaos = Params::new(0.1, 0.9, 2.2).unwrap();
    let run = RunConfig {
        transient: 0,
        periods: 10_000,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    group.throughput(Throughput::Elements(10_000));
    group.bench_function("lyapunov_per_period_chaos", |b| {
        b.iter(|| {
            black_box(
                exponents(chaos, State::at_rest(0.0), &run, &Unwatched)
                    .unwrap()
                    .exponents,
            )
        })
    });
    group.finish();
}

/// Locating the boundary crisis near eta = 2.41 with the quick configuration (the standard one
/// that `reproduce` uses takes about 25 s and is timed, not benchmarked).
fn crisis(c: &mut Criterion) {
    let mut group = c.benchmark_group("crisis");
    group.sample_size(10);
    let base = Params::new(0.1, 0.9, 2.41).unwrap();
    let cfg = saltus::analysis::crisis::CrisisConfig::quick();
    group.bench_function("locate_explosion_quick", |b| {
        let floor = saltus::models::jumper_floor::JumperFloor::new(base).unwrap();
        b.iter(|| {
            black_box(
                saltus::analysis::crisis::locate_explosion(&floor, &cfg, &Unwatched)
                    .unwrap()
                    .crisis,
            )
        })
    });
    group.finish();
}

criterion_group!(benches, analysis, crisis);
criterion_main!(benches);
