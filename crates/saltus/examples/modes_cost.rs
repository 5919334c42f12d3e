//! The cost of `simulate` of a several-mode scenario against the series engine alone for the
//! same run, for instruction counts under callgrind (BENCHMARKS.md, "Several structural
//! modes"):
//!
//! ```text
//! cargo build --release -p saltus --example modes_cost
//! valgrind --tool=callgrind target/release/examples/modes_cost engine   SCENARIO
//! valgrind --tool=callgrind target/release/examples/modes_cost simulate SCENARIO
//! ```
//!
//! `engine`: `saltus::series::propagate` from the scenario's initial state over its
//! `transient + periods` forcing periods, recording the stroboscopic points and the events.
//! `simulate`: `saltus::engineering::modes::simulate` of the same run with no dense samples
//! (the per-period statistics, the exact extremes of every group, mode and point, the events).

use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use saltus::series::{Run, SeriesFlow, propagate};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (what, path) = match args.as_slice() {
        [_, w, p] => (w.as_str(), p.as_str()),
        _ => return Err("usage: modes_cost engine|simulate SCENARIO".into()),
    };
    let sc = Scenario::load(std::path::Path::new(path))?;
    let mut config = sc.run.config();
    config.samples_per_period = 0;
    let period = sc
        .common_period()
        .ok_or("the scenario has no common period")?;
    let total = (config.transient + config.periods) as f64;
    match what {
        "engine" => {
            let sys = Arc::new(sc.crowd_system());
            let contact = sys.contact_of(0.0, &sc.initial);
            let mut flow = SeriesFlow::new(sys, &contact, 0.0, &sc.initial)?;
            let mut run = Run::default();
            propagate(&mut flow, total * period, Some(period), &mut run)?;
            println!(
                "engine: {} events, {} stroboscopic points, last {:?}",
                run.events.len(),
                run.strobe_tau.len(),
                &run.strobe_x[run.strobe_x.len() - 4..]
            );
        }
        "simulate" => {
            let r = saltus::engineering::modes::simulate(&sc, &config, &Unwatched)?;
            println!(
                "simulate: {} events kept, regime {}, last {:?}",
                r.events.len(),
                r.summary.regime,
                &r.poincare.last().map(|p| p[p.len() - 4..].to_vec())
            );
        }
        _ => return Err("usage: modes_cost engine|simulate SCENARIO".into()),
    }
    Ok(())
}
