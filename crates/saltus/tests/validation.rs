//! Bad input gives typed errors at the library boundary.

use saltus::Error;
use saltus::bobbing::grazing_eta;
use saltus::model::{Params, State};
use saltus::simulate::{RunConfig, simulate};

#[test]
fn bad_parameters_are_rejected_with_their_values() {
    let cases = [
        (-0.1, 0.9, 1.0, "gamma"),
        (f64::NAN, 0.9, 1.0, "gamma"),
        (0.1, 0.0, 1.0, "omega"),
        (0.1, -1.0, 1.0, "omega"),
        (0.1, f64::INFINITY, 1.0, "omega"),
        (0.1, f64::NAN, 1.0, "omega"),
        (0.1, 0.9, -0.5, "eta"),
        (0.1, 0.9, f64::NEG_INFINITY, "eta"),
    ];
    for (g, w, e, which) in cases {
        match Params::new(g, w, e) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, which),
            other => panic!("{g} {w} {e}: {other:?}"),
        }
    }
    assert!(grazing_eta(0.0, 0.1).is_err());
    assert!(grazing_eta(0.9, -1.0).is_err());
}

#[test]
fn bad_run_sizes_are_rejected() {
    let p = Params::new(0.1, 0.9, 1.0).unwrap();
    let s = State::at_rest(0.0);
    let zero = RunConfig {
        periods: 0,
        ..RunConfig::default()
    };
    assert!(matches!(
        simulate(p, s, &zero),
        Err(Error::Zero { what: "periods" })
    ));
    let huge = RunConfig {
        periods: 1_000_000,
        samples_per_period: 1000,
        ..RunConfig::default()
    };
    assert!(matches!(simulate(p, s, &huge), Err(Error::TooLarge { .. })));
    let bad_state = State {
        tau: 0.0,
        z: f64::NAN,
        zdot: 0.0,
    };
    assert!(matches!(
        simulate(p, bad_state, &RunConfig::default()),
        Err(Error::InvalidParameter { name: "z0", .. })
    ));
    let bad_params = Params {
        gamma: -1.0,
        omega: 0.9,
        eta: 1.0,
    };
    assert!(simulate(bad_params, s, &RunConfig::default()).is_err());
}
