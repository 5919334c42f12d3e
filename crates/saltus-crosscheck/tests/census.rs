//! The missed-event census on the adversarial near-grazing set: saltus must find every event;
//! diffsol and a fixed-step sign check are counted and tabulated.

use saltus::engine::events::EventKind;
use saltus::models::jumper_floor::adversarial::{NearGrazingCase, near_grazing_set};
use saltus::models::jumper_floor::model::Phase;
use saltus::models::jumper_floor::{EventLog, JumperFloor};
use saltus_crosscheck::Model;
use saltus_crosscheck::census::{Case, census, count_in_windows, markdown};

pub fn plain(c: &NearGrazingCase) -> Case {
    Case {
        model: Model {
            gamma: c.params.gamma,
            omega: c.params.omega,
            eta: c.params.eta,
        },
        start: [c.start.tau, c.start.z, c.start.zdot],
        contact: c.phase == Phase::Contact,
        first_is_take_off: c.first_event() == EventKind::TakeOff,
        windows: [c.first_window(), c.second_window()],
        tau_end: c.tau_end,
        epsilon: c.epsilon,
    }
}

fn found_by_saltus(c: &NearGrazingCase) -> usize {
    let sys = JumperFloor::new(c.params).unwrap();
    let mut prop = sys.propagator(c.start, Some(c.phase)).unwrap();
    let mut log = EventLog::default();
    prop.advance(c.tau_end, &mut log, None).unwrap();
    let events = log.0.iter().map(|e| (e.kind == EventKind::TakeOff, e.tau));
    count_in_windows(&plain(c), events)
}

#[test]
fn census_of_missed_events() {
    let set = near_grazing_set();
    let cases: Vec<Case> = set.iter().map(plain).collect();
    let saltus: Vec<usize> = set.iter().map(found_by_saltus).collect();
    let rows = census(&cases, &saltus).unwrap();
    println!("{}", markdown(&rows));
    let total = &rows[0];
    assert_eq!(total.method, "saltus (exact)");
    assert_eq!(total.found, total.events, "saltus missed events");
    // Write the table for BENCHMARKS.md when asked to.
    if let Ok(path) = std::env::var("SALTUS_CENSUS_OUT") {
        std::fs::write(path, markdown(&rows)).unwrap();
    }
}
