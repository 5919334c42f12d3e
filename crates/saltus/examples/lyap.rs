use saltus::lyapunov::exponents;
use saltus::model::{Params, State};
use saltus::simulate::RunConfig;
fn main() -> saltus::Result<()> {
    for eta in [0.2, 1.0, 1.8, 2.2, 2.3, 2.5] {
        let e = exponents(
            Params::new(0.1, 0.9, eta)?,
            State::at_rest(0.0),
            &RunConfig {
                transient: 200,
                periods: 10000,
                samples_per_period: 0,
                ..RunConfig::default()
            },
        )?;
        println!(
            "eta {eta}: per period {:?} +- {:.1e}, sum rule err {:.1e}, class {:?}",
            e.exponents_per_period,
            e.lambda1_stderr_per_period,
            e.sum_rule_error,
            e.classify(1e-6)
        );
    }
    Ok(())
}
