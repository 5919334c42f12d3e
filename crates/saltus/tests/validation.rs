//! Bad input gives typed errors at the library boundary.

use saltus::Error;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::run::simulate;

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
        simulate(p, s, &zero, &Unwatched),
        Err(Error::Zero { what: "periods" })
    ));
    let huge = RunConfig {
        periods: 1_000_000,
        samples_per_period: 1000,
        ..RunConfig::default()
    };
    assert!(matches!(
        simulate(p, s, &huge, &Unwatched),
        Err(Error::TooLarge { .. })
    ));
    let bad_state = State {
        tau: 0.0,
        z: f64::NAN,
        zdot: 0.0,
    };
    assert!(matches!(
        simulate(p, bad_state, &RunConfig::default(), &Unwatched),
        Err(Error::InvalidParameter { name: "z0", .. })
    ));
    let bad_params = Params {
        gamma: -1.0,
        omega: 0.9,
        eta: 1.0,
    };
    assert!(simulate(bad_params, s, &RunConfig::default(), &Unwatched).is_err());
}

/// The field an error names: the parameter of `InvalidParameter`, the `what` of the others.
fn field(e: &Error) -> &'static str {
    match e {
        Error::InvalidParameter { name, .. } => name,
        Error::TooLarge { what, .. } | Error::Zero { what } => what,
        other => panic!("not a validation error: {other:?}"),
    }
}

/// A field a case should be refused for, and how the case spoils a valid configuration.
type Spoil<C> = (&'static str, fn(&mut C));

fn continuation() -> saltus::models::jumper_floor::continuation::ContinuationConfig {
    saltus::models::jumper_floor::continuation::ContinuationConfig {
        param: saltus::models::jumper_floor::sweep::SweepParam::Eta,
        from: 0.1,
        to: 1.0,
        base: Params::new(0.1, 0.9, 0.1).unwrap(),
        period: 1,
        max_step: 0.05,
        max_points: 100,
        switch_depth: 0,
        reverse: false,
        children_to_first_doubling: false,
    }
}

/// Regression: a `ContinuationConfig` with `max_step = NaN` made the library loop forever (only
/// the CLI guarded it).
#[test]
fn a_continuation_with_a_nan_max_step_is_refused_before_any_work() {
    let mut cfg = continuation();
    cfg.max_step = f64::NAN;
    let err =
        saltus::models::jumper_floor::continuation::continue_orbit(&cfg, [-1.0, 0.0], &Unwatched)
            .unwrap_err();
    assert_eq!(field(&err), "max-step");
    assert_eq!(
        err.to_string(),
        "invalid max-step = NaN: must be a finite number"
    );
}

#[test]
fn configuration_structs_validate_themselves_naming_the_field() {
    use saltus::models::jumper_floor::continuation::ContinuationConfig;
    assert!(continuation().validate().is_ok());
    let bad: [Spoil<ContinuationConfig>; 11] = [
        ("max-step", |c| c.max_step = 0.0),
        ("max-step", |c| c.max_step = -0.1),
        ("max-step", |c| c.max_step = f64::INFINITY),
        ("from", |c| c.from = f64::NAN),
        ("to", |c| c.to = f64::INFINITY),
        ("to", |c| c.to = 0.05),
        ("eta", |c| c.from = -1.0),
        ("period", |c| c.period = 0),
        ("max-points", |c| c.max_points = 1),
        ("period x 2^switch-depth", |c| c.switch_depth = 40),
        ("period x 2^switch-depth", |c| {
            c.period = 1 << 10;
            c.switch_depth = 7
        }),
    ];
    for (name, spoil) in bad {
        let mut c = continuation();
        spoil(&mut c);
        let e = c.validate().unwrap_err();
        assert_eq!(field(&e), name, "{c:?}");
        assert!(!e.to_string().contains('\n'));
        // The entry point refuses it too, before any work.
        assert_eq!(
            saltus::models::jumper_floor::continuation::continue_orbit(&c, [-1.0, 0.0], &Unwatched)
                .unwrap_err()
                .to_string(),
            e.to_string()
        );
    }

    // Basins.
    use saltus::models::jumper_floor::map::{BasinConfig, basins};
    let basin = BasinConfig {
        params: Params::new(0.1, 0.9, 1.0).unwrap(),
        z: (-1.0, 1.0, 3),
        zdot: (-1.0, 1.0, 3),
        transient: 10,
        keep: 10,
    };
    assert!(basin.validate().is_ok());
    let bad: [Spoil<BasinConfig>; 5] = [
        ("z", |b| b.z = (1.0, -1.0, 3)),
        ("zdot", |b| b.zdot = (f64::NAN, 1.0, 3)),
        ("zdot", |b| b.zdot.2 = 1),
        ("periods", |b| b.keep = 0),
        ("grid points", |b| {
            b.z.2 = 3000;
            b.zdot.2 = 3000
        }),
    ];
    for (name, spoil) in bad {
        let mut b = basin;
        spoil(&mut b);
        let e = b.validate().unwrap_err();
        assert_eq!(field(&e), name, "{b:?}");
        assert_eq!(basins(&b, &|| {}).unwrap_err().to_string(), e.to_string());
    }

    // Newton's settings.
    let p = Params::new(0.1, 0.9, 1.0).unwrap();
    for tol in [0.0, -1e-12, f64::NAN, f64::INFINITY] {
        let e = saltus::models::jumper_floor::orbit::find(p, 1, [-1.0, 0.0], tol, 10, &Unwatched)
            .unwrap_err();
        assert_eq!(field(&e), "tol", "{tol}");
    }
    let e =
        saltus::models::jumper_floor::orbit::find(p, 1, [-1.0, 0.0], 1e-12, u32::MAX, &Unwatched)
            .unwrap_err();
    assert_eq!(field(&e), "max-iter");
    let e = saltus::models::jumper_floor::orbit::find(p, 1, [f64::NAN, 0.0], 1e-12, 10, &Unwatched)
        .unwrap_err();
    assert_eq!(field(&e), "guess z");

    // Lyapunov exponents from a state that is not finite.
    let nan = State {
        tau: 0.0,
        z: f64::NAN,
        zdot: 0.0,
    };
    let run = RunConfig {
        samples_per_period: 0,
        ..RunConfig::default()
    };
    let e =
        saltus::models::jumper_floor::lyapunov::exponents(p, nan, &run, &Unwatched).unwrap_err();
    assert_eq!(field(&e), "z0");
}
