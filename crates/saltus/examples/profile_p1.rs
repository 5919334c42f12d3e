//! A long P1 run for profiling: `perf record target/release/examples/profile_p1`.
use saltus::engine::propagate::Propagator;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;

fn main() -> saltus::Result<()> {
    let eta: f64 = std::env::args()
        .nth(1)
        .map_or(1.0, |s| s.parse().unwrap_or(1.0));
    let params = Params::new(0.1, 0.9, eta)?;
    let mut prop = Propagator::new(JumperFloor::new(params)?, 0.0, &[-1.0, 0.0])?;
    let mut det = 0.0;
    for k in 1..=300_000u32 {
        let mut j = [[1.0, 0.0], [0.0, 1.0]];
        prop.advance(f64::from(k) * params.period(), &mut (), Some(&mut j))?;
        det += j[0][0];
    }
    println!("{det} {:?}", prop.x());
    Ok(())
}
