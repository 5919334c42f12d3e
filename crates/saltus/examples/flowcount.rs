//! A fixed run of the exact flow for instruction counts (`valgrind --tool=callgrind`): 200
//! periods onto the attractor and 21 000 more, at gamma = 0.1, Omega = 0.9 and the `eta` given
//! (default 1.8): `flowcount [eta] [jacobian|plain]`. With `jacobian` (the default) each
//! period's Jacobian is accumulated.
use saltus::engine::propagate::Propagator;
use saltus::engine::system::{Hybrid, Space};
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;

fn main() -> saltus::Result<()> {
    let mut args = std::env::args().skip(1);
    let eta: f64 = args.next().map_or(1.8, |s| s.parse().unwrap_or(1.8));
    let jacobian = args.next().is_none_or(|s| s != "plain");
    let params = Params::new(0.1, 0.9, eta)?;
    let sys = JumperFloor::new(params)?;
    let space = sys.space();
    let mut prop = Propagator::new(sys, 0.0, &[-1.0, 0.0])?;
    let mut jac = space.identity();
    let mut det = 0.0;
    let mut evaluations = 0u64;
    for k in 1..=21_200u32 {
        let tau = f64::from(k) * params.period();
        let step = if jacobian {
            space.set_identity(&mut jac);
            prop.advance(tau, &mut (), Some(&mut jac))?
        } else {
            prop.advance(tau, &mut (), None)?
        };
        det += jac[0][0];
        evaluations += u64::from(step.evaluations);
    }
    println!("{det} {evaluations} {:?}", prop.x());
    Ok(())
}
