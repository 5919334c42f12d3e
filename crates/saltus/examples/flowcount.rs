//! A fixed run of the exact flow for instruction counts (`valgrind --tool=callgrind`): 200
//! periods onto the attractor and 21 000 more, Jacobian accumulated, at gamma = 0.1,
//! Omega = 0.9 and the `eta` given (default 1.8): `flowcount [eta]`.
use saltus::model::{Params, State};
use saltus::propagate::Propagator;

fn main() -> saltus::Result<()> {
    let eta: f64 = std::env::args()
        .nth(1)
        .map_or(1.8, |s| s.parse().unwrap_or(1.8));
    let params = Params::new(0.1, 0.9, eta)?;
    let mut prop = Propagator::new(params, State::at_rest(0.0));
    let mut det = 0.0;
    let mut evaluations = 0u64;
    for k in 1..=21_200u32 {
        let adv = prop.advance(f64::from(k) * params.period(), &mut ());
        det += adv.jacobian[0][0];
        evaluations += u64::from(adv.evaluations);
    }
    println!("{det} {evaluations} {:?}", prop.state());
    Ok(())
}
