//! A long P1 run for profiling: `perf record target/release/examples/profile_p1`.
use saltus::model::{Params, State};
use saltus::propagate::Propagator;

fn main() -> saltus::Result<()> {
    let eta: f64 = std::env::args()
        .nth(1)
        .map_or(1.0, |s| s.parse().unwrap_or(1.0));
    let params = Params::new(0.1, 0.9, eta)?;
    let mut prop = Propagator::new(params, State::at_rest(0.0));
    let mut det = 0.0;
    for k in 1..=300_000u32 {
        det += prop
            .advance(f64::from(k) * params.period(), &mut ())
            .jacobian[0][0];
    }
    println!("{det} {:?}", prop.state());
    Ok(())
}
