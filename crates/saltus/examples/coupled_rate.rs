//! Events, probes and a rough time per forcing period of the coupled model (the figures for
//! BENCHMARKS.md come from `cargo bench -p saltus --bench coupled`).
//!
//! `cargo run --release -p saltus --example coupled_rate [actuator amplitude]`
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::system::Hybrid;
use saltus::models::jumper_structure::{JumperStructure, demo_crowd};
use std::time::Instant;

fn main() {
    let amp: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1.5);
    for groups in [1usize, 8] {
        let sys = JumperStructure::new(demo_crowd(groups, amp)).unwrap();
        let t = sys.period().unwrap();
        let mut p = HybridPropagator::new(sys.clone(), 0.0, &sys.rest_state()).unwrap();
        for n in 1..=200 {
            p.advance(n as f64 * t, &mut (), None).unwrap();
        }
        let periods = 2000;
        let start = Instant::now();
        let (mut ev, mut evals) = (0, 0);
        for n in 1..=periods {
            let s = p.advance((200 + n) as f64 * t, &mut (), None).unwrap();
            ev += s.events;
            evals += s.evaluations;
        }
        let dt = start.elapsed().as_secs_f64() / periods as f64;
        println!(
            "{groups} group(s), dimension {}: {:.2} us/period, {:.2} events/period, {:.1} probes/period",
            sys.dim(),
            dt * 1e6,
            ev as f64 / periods as f64,
            evals as f64 / periods as f64
        );
    }
}
