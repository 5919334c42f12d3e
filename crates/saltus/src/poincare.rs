//! The stroboscopic Poincare section: `(z, z')` sampled at `tau = tau0 + n T`, `T = 2 pi / Omega`.

use crate::error::{Result, check};
use crate::flow::Mat2;
use crate::model::{Params, State};
use crate::propagate::Propagator;
use serde::{Deserialize, Serialize};

/// Largest period that [`periodicity`] looks for.
pub const MAX_PERIOD: usize = 64;

/// One point of the section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoincarePoint {
    /// Time of the section, `tau0 + n T`.
    pub tau: f64,
    /// `z` there.
    pub z: f64,
    /// `z'` there.
    pub zdot: f64,
}

impl PoincarePoint {
    /// As an array `[z, z']`.
    pub fn xy(&self) -> [f64; 2] {
        [self.z, self.zdot]
    }
}

/// The stroboscopic map `P: x(tau0) -> x(tau0 + n T)` with its Jacobian `DP`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapImage {
    /// `P^n(x)`.
    pub point: [f64; 2],
    /// `DP^n(x)`, the product of the phase state-transition matrices.
    pub jacobian: Mat2,
    /// Time spent in contact; `det DP^n = exp(-2 gamma contact_time)`.
    pub contact_time: f64,
}

/// Applies the stroboscopic map `n` times to `x` starting at `tau0`.
pub fn map_n(params: Params, tau0: f64, x: [f64; 2], n: u32) -> MapImage {
    let mut prop = Propagator::new(
        params,
        State {
            tau: tau0,
            z: x[0],
            zdot: x[1],
        },
    );
    let t = params.period();
    let mut jac = crate::flow::IDENTITY;
    let mut contact_time = 0.0;
    for k in 1..=n {
        let adv = prop.advance(tau0 + f64::from(k) * t, &mut ());
        jac = crate::flow::mat_mul(&adv.jacobian, &jac);
        contact_time += adv.contact_time;
    }
    let s = prop.state();
    MapImage {
        point: [s.z, s.zdot],
        jacobian: jac,
        contact_time,
    }
}

/// The smallest `n <= MAX_PERIOD` with `|P(k + n) - P(k)| < tol` (Euclidean) for every `k` of the
/// sequence, or 0 where there is none (including sequences too short to show one repeat).
pub fn periodicity(points: &[PoincarePoint], tol: f64) -> usize {
    (1..=MAX_PERIOD.min(points.len().saturating_sub(1)))
        .find(|&n| {
            points
                .iter()
                .zip(&points[n..])
                .all(|(a, b)| (a.z - b.z).hypot(a.zdot - b.zdot) < tol)
        })
        .unwrap_or(0)
}

/// Validates a periodicity tolerance (finite, > 0).
pub fn check_tolerance(tol: f64) -> Result<f64> {
    check("tolerance", tol, |t| t > 0.0, "must be > 0")
}
