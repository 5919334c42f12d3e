//! Prints the periodicity, jump height and force extremes across the paper's amplitude range.
//! `cargo run --release -p saltus --example regimes`
use saltus::model::{Params, State};
use saltus::simulate::{RunConfig, simulate};

fn main() -> saltus::Result<()> {
    let config = RunConfig {
        samples_per_period: 0,
        ..RunConfig::default()
    };
    for i in 0..=30 {
        let eta = 0.1 * f64::from(i);
        let run = simulate(Params::new(0.1, 0.9, eta)?, State::at_rest(0.0), &config)?;
        let s = &run.summary;
        println!(
            "eta {eta:4.2}  period {:2}  events/T {:5.2}  max z {:8.4}  min f {:8.4}  flight {:.3}",
            s.period, s.events_per_period, s.z_max, s.f_min, s.flight_fraction
        );
    }
    Ok(())
}
