//! The paper's stroboscopic map through the library, for tests that need `P^n(x)` as a point
//! of the plane (not an oracle: it runs the library's propagator).

use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::model::Params;

/// `P^n(x)` of the paper's model from `tau = 0` ([`saltus::analysis::section::map_n`]).
pub fn image(p: Params, x: [f64; 2], n: u32) -> [f64; 2] {
    let sys = JumperFloor::new(p).unwrap();
    let img = saltus::analysis::section::map_n(&sys, 0.0, &x, n, false, &Unwatched).unwrap();
    [img.x[0], img.x[1]]
}
