//! The adversarial near-grazing set: every event is found by saltus, and a fixed-step sign check
//! misses them.

use crate::support::rk4;
use saltus::engine::events::EventKind;
use saltus::models::jumper_floor::adversarial::{NearGrazingCase, near_grazing_set};
use saltus::models::jumper_floor::{Event, EventLog, JumperFloor};

fn run(case: &NearGrazingCase) -> Vec<Event> {
    let sys = JumperFloor::new(case.params).unwrap();
    let mut prop = sys.propagator(case.start, Some(case.phase)).unwrap();
    let mut log = EventLog::default();
    prop.advance(case.tau_end, &mut log, None).unwrap();
    log.0
}

fn opposite(k: EventKind) -> EventKind {
    match k {
        EventKind::TakeOff => EventKind::TouchDown,
        EventKind::TouchDown => EventKind::TakeOff,
    }
}

#[test]
fn every_near_grazing_event_is_found() {
    let cases = near_grazing_set();
    assert!(cases.len() >= 300, "only {} cases", cases.len());
    let mut found = 0;
    for case in &cases {
        let events = run(case);
        assert!(events.len() >= 2, "{case:?}: found {} events", events.len());
        let (first, second) = (events[0], events[1]);
        assert_eq!(first.kind, case.first_event(), "{case:?}");
        assert_eq!(second.kind, opposite(case.first_event()), "{case:?}");
        let (a, b) = case.first_window();
        assert!(
            first.tau >= a && first.tau <= b,
            "{case:?}: first event at {}",
            first.tau
        );
        let (a, b) = case.second_window();
        assert!(
            second.tau >= a && second.tau <= b,
            "{case:?}: second at {}",
            second.tau
        );
        for e in [first, second] {
            // h vanishes at the event up to the rounding of evaluating the state at an absolute
            // time tau (the phase Omega tau carries an error of an ulp of tau).
            let p = case.params;
            let h = e.z + 2.0 * p.gamma * e.zdot;
            let u1 = e.z + p.eta * (p.omega * e.tau).cos();
            let noise = 8.0 * f64::EPSILON * (1.0 + u1.abs() + p.eta * (1.0 + p.omega * e.tau));
            assert!(
                h.abs() < noise,
                "{case:?}: h = {h:e} at the event (noise {noise:e})"
            );
        }
        found += 2;
    }
    assert_eq!(found, 2 * cases.len());
}

#[test]
fn a_step_end_sign_check_misses_them() {
    let cases = near_grazing_set();
    let mut missed = 0;
    for case in &cases {
        let m = rk4::Model {
            gamma: case.params.gamma,
            omega: case.params.omega,
            eta: case.params.eta,
        };
        let seen = rk4::sign_changes_seen(
            m,
            case.start.tau,
            [case.start.z, case.start.zdot],
            case.tau_star + 0.5 * case.grid_step + 1e-12,
            case.grid_step,
        );
        if seen == 0 {
            missed += 1;
        }
    }
    // A step of T/200 (0.035 in tau) never lands in an excursion 2e-4 wide.
    assert_eq!(missed, cases.len(), "the sign check saw some excursions");
}
