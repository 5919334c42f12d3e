//! Solver statistics: closed-form evaluations and events per forcing period in each regime.
//! `cargo run --release -p saltus --example evaluations`
use saltus::engine::propagate::Propagator;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;

fn main() -> saltus::Result<()> {
    for (name, eta) in [("bobbing", 0.2), ("P1", 1.0), ("P2", 1.8), ("chaos", 2.5)] {
        let params = Params::new(0.1, 0.9, eta)?;
        let mut prop = Propagator::new(JumperFloor::new(params)?, 0.0, &[-1.0, 0.0])?;
        prop.advance(200.0 * params.period(), &mut (), None)?;
        let (mut events, mut evaluations) = (0, 0);
        let n = 1000;
        for k in 201..=200 + n {
            let adv = prop.advance(f64::from(k) * params.period(), &mut (), None)?;
            events += adv.events;
            evaluations += adv.evaluations;
        }
        println!(
            "{name:8} eta {eta:3.1}: {:6.2} evaluations, {:4.2} events per period",
            f64::from(evaluations) / f64::from(n),
            f64::from(events) / f64::from(n)
        );
    }
    Ok(())
}
