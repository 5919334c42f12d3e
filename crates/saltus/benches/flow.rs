//! Time per forcing period of the exact flow (events located, Jacobian accumulated) in the four
//! regimes of the paper at gamma = 0.1, Omega = 0.9, and of a full `simulate` run with exact
//! per-period statistics.
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;
use std::hint::black_box;

const REGIMES: [(&str, f64); 4] = [("bobbing", 0.2), ("P1", 1.0), ("P2", 1.8), ("chaos", 2.5)];
const PERIODS: u64 = 1000;

fn flow(c: &mut Criterion) {
    let mut group = c.benchmark_group("flow_per_period");
    group.throughput(Throughput::Elements(PERIODS));
    for (name, eta) in REGIMES {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        // Start on the attractor.
        let sys = JumperFloor::new(params).unwrap();
        let mut warm = sys.propagator(State::at_rest(0.0), None).unwrap();
        warm.advance(200.0 * params.period(), &mut (), None)
            .unwrap();
        let start = State::new(warm.tau(), warm.x()[0], warm.x()[1]).unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(name), &start, |b, &start| {
            b.iter(|| {
                let mut prop = sys.propagator(start, None).unwrap();
                let t = params.period();
                let mut det = 1.0;
                for n in 1..=PERIODS {
                    let mut j = [[1.0, 0.0], [0.0, 1.0]];
                    prop.advance(start.tau + n as f64 * t, &mut (), Some(&mut j))
                        .unwrap();
                    det *= j[0][0];
                }
                black_box((prop.x()[0], det))
            })
        });
    }
    group.finish();
}

fn run_with_stats(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_per_period");
    let config = RunConfig {
        transient: 0,
        periods: PERIODS,
        samples_per_period: 0,
        ..RunConfig::default()
    };
    group.throughput(Throughput::Elements(PERIODS));
    for (name, eta) in REGIMES {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        let mut warm = JumperFloor::new(params)
            .unwrap()
            .propagator(State::at_rest(0.0), None)
            .unwrap();
        warm.advance(200.0 * params.period(), &mut (), None)
            .unwrap();
        let start = State::new(warm.tau(), warm.x()[0], warm.x()[1]).unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(name), &start, |b, &start| {
            b.iter(|| {
                black_box(
                    simulate(params, start, &config, &Unwatched)
                        .unwrap()
                        .summary,
                )
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = flow, run_with_stats, evaluation
}
criterion_main!(benches);

fn evaluation(c: &mut Criterion) {
    use saltus::engine::closed_form::{Coefficients, PhaseFlow};
    use saltus::models::jumper_floor::model::Phase;
    let params = Params::new(0.1, 0.9, 1.0).unwrap();
    let coef = Coefficients::new(params);
    let mut group = c.benchmark_group("closed_form_evaluation");
    for phase in [Phase::Contact, Phase::Flight] {
        let flow = PhaseFlow::new(&coef, phase, 100.0, -0.5, 0.3);
        group.bench_function(format!("{phase:?}"), |b| {
            // Times within one forcing period of the start, as the event search uses them.
            let mut t = 0.0;
            b.iter(|| {
                t = if t > 7.0 { 1e-3 } else { t + 1.234e-3 };
                black_box(flow.point(black_box(100.0 + t)))
            })
        });
    }
    group.finish();
}
