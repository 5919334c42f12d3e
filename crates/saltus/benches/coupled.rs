//! Time per forcing period of the coupled model through the generic engine: one group of
//! active jumpers on a structure (4-D) and eight groups (18-D), every event located, from a
//! point on the attractor ([`saltus::models::jumper_structure::demo_crowd`]); and the paper's
//! model through the same generic propagator, for comparison with `flow_per_period`.
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::system::{Hybrid, Space};
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_structure::{JumperStructure, demo_crowd};
use std::hint::black_box;

const PERIODS: u64 = 500;

fn per_period<S: Hybrid>(c: &mut Criterion, group_name: &str, name: &str, sys: S, jacobian: bool) {
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(PERIODS));
    let t = sys.period().unwrap();
    let mut warm = HybridPropagator::new(sys.clone(), 0.0, &sys.rest_state()).unwrap();
    for n in 1..=300 {
        warm.advance(n as f64 * t, &mut (), None).unwrap();
    }
    let (tau0, x0) = (warm.tau(), warm.x().to_vec());
    let mode = warm.contact().clone();
    group.bench_with_input(BenchmarkId::from_parameter(name), &x0, |b, x0| {
        b.iter(|| {
            let mut prop = HybridPropagator::with_contact(sys.clone(), tau0, x0, &mode).unwrap();
            let space = sys.space();
            let mut jac = space.identity();
            let mut events = 0;
            for n in 1..=PERIODS {
                let tau = tau0 + n as f64 * t;
                events += if jacobian {
                    space.set_identity(&mut jac);
                    prop.advance(tau, &mut (), Some(&mut jac))
                } else {
                    prop.advance(tau, &mut (), None)
                }
                .unwrap()
                .events;
            }
            black_box((prop.x()[0], events))
        })
    });
    group.finish();
}

fn coupled(c: &mut Criterion) {
    let one = JumperStructure::new(demo_crowd(1, 1.5)).unwrap();
    let eight = JumperStructure::new(demo_crowd(8, 1.5)).unwrap();
    per_period(c, "coupled_per_period", "one_group_4d", one.clone(), false);
    per_period(
        c,
        "coupled_per_period",
        "one_group_4d_with_jacobian",
        one,
        true,
    );
    per_period(c, "coupled_per_period", "eight_groups_18d", eight, false);
    for (name, eta) in [("bobbing", 0.2), ("P1", 1.0), ("P2", 1.8), ("chaos", 2.5)] {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, eta).unwrap()).unwrap();
        per_period(c, "papers_model_generic_propagator", name, sys, true);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(4));
    targets = coupled
}
criterion_main!(benches);
