//! Jumping load factors and actuator calibration (`saltus::engineering::jumping`): the quadrature against
//! the half-sine closed form, momentum balance and a brute-force trapezoid on a rigid floor,
//! and calibration to a contact ratio.

use saltus::Error;
use saltus::analysis::orbit::find;
use saltus::analysis::section::map_n;
use saltus::engine::linear::LinearFlow;
use saltus::engine::propagate::{HybridObserver, HybridPropagator};
use saltus::engine::system::Contact as _;
use saltus::engine::system::{Hybrid, ModeFlow};
use saltus::engine::watch::Unwatched;
use saltus::engineering::jumping::{
    Target, calibrate, dlfs, drop_out, fourier_integrals, half_sine, half_sine_dlfs, rigid_floor,
};
use std::f64::consts::PI;

/// The quadrature of a synthetic half-sine force of mean 1 reproduces the closed form.
#[test]
fn quadrature_of_a_half_sine_matches_the_closed_form() {
    let omega = 2.0 / 3.0;
    let t = 2.0 * PI / omega;
    for alpha in [1.0 / 3.0, 0.25, 0.5, 0.61] {
        let peak = PI / (2.0 * alpha);
        let tc = alpha * t;
        let f = |tau: f64| peak * (PI * tau / tc).sin();
        let sums = fourier_integrals(f, 0.0, tc, omega, 8, 0.5).unwrap();
        assert!(
            (sums.cos[0] / t - 1.0).abs() < 1e-13,
            "mean {}",
            sums.cos[0] / t
        );
        for n in 1..=8u32 {
            let (a, b) = (
                2.0 * sums.cos[n as usize] / t,
                2.0 * sums.sin[n as usize] / t,
            );
            let c = half_sine(alpha, n);
            assert!(
                (a - c.re).abs() < 1e-12,
                "alpha {alpha} n {n}: a {a} vs {}",
                c.re
            );
            assert!(
                (-b - c.im).abs() < 1e-12,
                "alpha {alpha} n {n}: b {b} vs {}",
                c.im
            );
        }
    }
    // The guidance's "1.8, 1.3, 0.7" for alpha = 1/3 is 9/5, 9/7, 2/3.
    let r = half_sine_dlfs(1.0 / 3.0, 3).unwrap();
    for (got, want) in r.iter().zip([1.8, 9.0 / 7.0, 2.0 / 3.0]) {
        assert!((got - want).abs() < 1e-14, "{r:?}");
    }
    // At 2 n alpha = 1 the limit pi/2.
    let r = half_sine_dlfs(0.5, 3).unwrap();
    assert!((r[0] - PI / 2.0).abs() < 1e-15 && (r[1] - 2.0 / 3.0).abs() < 1e-15);
    assert!(r[2].abs() < 1e-15, "{r:?}");
    assert!((half_sine(0.25 + 1e-12, 2).norm() - PI / 2.0).abs() < 1e-10);
}

struct Segs(Vec<(LinearFlow, f64, f64)>);
impl HybridObserver<LinearFlow> for Segs {
    fn segment(&mut self, flow: &LinearFlow, a: f64, b: f64) {
        self.0.push((flow.clone(), a, b));
    }
}

/// A jumper on a rigid floor: momentum balance, averaging over 1 or 5 periods, and a
/// brute-force trapezoid of the clipped force `min(0, h)` sampled on 200 000 points.
#[test]
fn rigid_floor_dlfs_balance_the_weight_and_match_a_fine_trapezoid() {
    let sys = rigid_floor((1.0, 0.1), 2.0 / 3.0, 2.0).unwrap();
    let warm = map_n(&sys, 0.0, &sys.rest_state(), 60, false, &Unwatched).unwrap();
    let orbit = find(&sys, 0.0, 1, &warm.x, 1e-12, 40, &Unwatched).unwrap();
    assert!(orbit.stable() && orbit.period == 1, "{orbit:?}");
    let d1 = dlfs(&sys, 0, 0.0, &orbit.x, 1, 6).unwrap();
    let d5 = dlfs(&sys, 0, 0.0, &orbit.x, 5, 6).unwrap();
    eprintln!("rigid floor A = 2: {d1:#?}");
    assert!((d1.mean - 1.0).abs() < 1e-10, "mean {}", d1.mean);
    assert!((d5.mean - 1.0).abs() < 1e-10, "mean {}", d5.mean);
    assert!(d1.contact_ratio > 0.0 && d1.contact_ratio < 1.0);
    for n in 0..6 {
        assert!((d1.cos[n] - d5.cos[n]).abs() < 1e-12, "{n}: {d1:?} {d5:?}");
        assert!((d1.sin[n] - d5.sin[n]).abs() < 1e-12, "{n}: {d1:?} {d5:?}");
    }
    assert!((d1.contact_ratio - d5.contact_ratio).abs() < 1e-12);
    // The trapezoid (spectrally accurate for a periodic smooth function; here f has kinks at
    // the switches, so O(h^2)).
    let t = d1.period;
    let mut segs = Segs(Vec::new());
    let mut prop = HybridPropagator::new(sys.clone(), 0.0, &orbit.x).unwrap();
    prop.advance(t, &mut segs, None).unwrap();
    let m = 200_000usize;
    let h = t / m as f64;
    let mut x = vec![0.0; sys.dim()];
    let (mut c, mut s, mut mean) = (vec![0.0; 7], vec![0.0; 7], 0.0);
    let mut j = 0;
    let mut peak = 0.0_f64;
    for i in 0..m {
        let tau = i as f64 * h;
        while segs.0[j].2 < tau {
            j += 1;
        }
        let (flow, _, _) = &segs.0[j];
        flow.state(tau, &mut x);
        let push = -sys.force(0, tau, &x);
        peak = peak.max(push);
        mean += push * h;
        for n in 1..=6 {
            let w = n as f64 * sys.params().omega * tau;
            c[n] += push * w.cos() * h;
            s[n] += push * w.sin() * h;
        }
        let _ = flow.contact().bits().unwrap();
    }
    assert!((mean / t - 1.0).abs() < 1e-6, "{}", mean / t);
    for n in 1..=6 {
        let (a, b) = (2.0 * c[n] / t, 2.0 * s[n] / t);
        assert!(
            (a - d1.cos[n - 1]).abs() < 1e-6,
            "{n}: {a} vs {}",
            d1.cos[n - 1]
        );
        assert!(
            (b - d1.sin[n - 1]).abs() < 1e-6,
            "{n}: {b} vs {}",
            d1.sin[n - 1]
        );
    }
    assert!(peak <= d1.peak_force + 1e-12 && peak > d1.peak_force - 1e-6);
    // The same jumper on the same floor: a drop-out ratio of 1.
    assert!(drop_out(&d1, &d5).iter().all(|r| (r - 1.0).abs() < 1e-11));
}

/// Calibration to a contact ratio of 1/3 and 1/2 at Omega = 2/3 (2 Hz on a person of 3 Hz).
#[test]
fn calibrates_to_contact_ratios() {
    for gamma in [0.1, 0.25] {
        for alpha in [1.0 / 3.0, 0.5] {
            let cal = match calibrate(&Target::ContactRatio(alpha), (1.0, gamma), 2.0 / 3.0) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("gamma {gamma} alpha {alpha}: {e}");
                    assert!(alpha == 0.5, "{e}");
                    assert!(matches!(e, Error::Unreachable { .. }), "{e}");
                    continue;
                }
            };
            let d = &cal.dlfs;
            let hs = half_sine_dlfs(alpha, 3).unwrap();
            eprintln!(
                "gamma {gamma} alpha {alpha:.4}: A = {:.12}, achieved {:.3e} off, DLFs {:?} (half-sine {:?}), mean {}, height {}, peak {}, flight {}, evals {}",
                cal.amplitude,
                cal.error,
                &d.amplitudes[..3],
                hs,
                d.mean,
                d.jump_height,
                d.peak_force,
                d.flight_time,
                cal.evaluations
            );
            assert!((d.contact_ratio - alpha).abs() < 1e-6, "{cal:?}");
            assert!(cal.error.abs() < 1e-6);
            assert!((d.mean - 1.0).abs() < 1e-10);
            assert!(cal.orbit.stable() && cal.orbit.period == 1);
            assert!((d.take_offs - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn bad_targets_name_their_key() {
    let key_of = |e: Error| match e {
        Error::InvalidKey { key, .. } => key,
        other => panic!("{other:?}"),
    };
    for a in [0.0, 1.0, -0.2, 1.5, f64::NAN] {
        let e = calibrate(&Target::ContactRatio(a), (1.0, 0.1), 2.0 / 3.0).unwrap_err();
        assert!(e.to_string().contains("contact_ratio"), "{e}");
        assert_eq!(key_of(e), "contact_ratio");
        assert!(half_sine_dlfs(a, 3).is_err());
    }
    for h in [-1.0, 0.0, f64::INFINITY] {
        let e = calibrate(&Target::JumpHeight(h), (1.0, 0.1), 2.0 / 3.0).unwrap_err();
        assert_eq!(key_of(e), "jump_height");
    }
    let e = calibrate(&Target::Dlfs(vec![1.5, -0.1]), (1.0, 0.1), 2.0 / 3.0).unwrap_err();
    assert_eq!(key_of(e), "dlfs[2]");
    let e = calibrate(&Target::ContactRatio(0.3), (-1.0, 0.1), 2.0 / 3.0).unwrap_err();
    assert_eq!(key_of(e), "r");
}
