//! The stroboscopic section of any [`Hybrid`] model: `P(x) = x(tau0 + T)` for `x = x(tau0)`,
//! with its exact Jacobian `DP` (the product of the modes' state-transition matrices; the
//! saltation matrices are the identity) and `log det DP = integral of trace A_mode`
//! (Liouville).

use crate::error::{Error, Result};
use crate::hybrid::{HybridPropagator, Step};
use crate::system::{Hybrid, MAX_SURFACES};
use nalgebra::DMatrix;

/// The image of a state under `P^n`.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// `P^n(x)`.
    pub x: Vec<f64>,
    /// `D(P^n)(x)`, if asked for.
    pub jacobian: Option<DMatrix<f64>>,
    /// `log det D(P^n)` from Liouville's formula.
    pub log_det: f64,
    /// Time each surface spent in contact over the `n` periods.
    pub contact_time: [f64; MAX_SURFACES],
    /// Events over the `n` periods.
    pub events: u32,
}

/// The stroboscopic period of `sys`, or the error that `analysis` needs one.
pub fn period_of<S: Hybrid>(sys: &S, analysis: &'static str) -> Result<f64> {
    sys.period().ok_or(Error::NoCommonPeriod { analysis })
}

/// `P^n(x)` from `tau0`, with the Jacobian if `jacobian`.
pub fn map_n<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32, jacobian: bool) -> Result<Image> {
    let t = period_of(sys, "the stroboscopic map")?;
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x)?.with_jacobian(jacobian);
    let mut jac: Option<DMatrix<f64>> = None;
    let mut log_det = 0.0;
    let mut contact_time = [0.0; MAX_SURFACES];
    let mut events = 0;
    for i in 1..=n {
        let Step {
            jacobian: j,
            log_det: l,
            contact_time: c,
            events: e,
            ..
        } = prop.advance(tau0 + i as f64 * t, &mut ())?;
        jac = match (jac, j) {
            (Some(a), Some(b)) => Some(b * a),
            (None, b) => b,
            (a, None) => a,
        };
        log_det += l;
        for (acc, v) in contact_time.iter_mut().zip(c) {
            *acc += v;
        }
        events += e;
    }
    Ok(Image {
        x: prop.x().to_vec(),
        jacobian: jac,
        log_det,
        contact_time,
        events,
    })
}

/// The Poincare points `x(tau0 + i T)`, `i = 1..=n`, from `(tau0, x)`.
pub fn points<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> Result<Vec<Vec<f64>>> {
    let t = period_of(sys, "the stroboscopic section")?;
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x)?;
    let mut out = Vec::with_capacity(n as usize);
    for i in 1..=n {
        prop.advance(tau0 + i as f64 * t, &mut ())?;
        out.push(prop.x().to_vec());
    }
    Ok(out)
}

/// The smallest `p <= points.len() / 2` such that the last points repeat with period `p`
/// to within `tol` (max norm, relative to `max(1, |x|)`), or 0 if none.
pub fn periodicity(points: &[Vec<f64>], tol: f64) -> usize {
    let n = points.len();
    let close = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
    };
    (1..=n / 2)
        .find(|&p| (n - p..n).all(|i| close(&points[i], &points[i - p])))
        .unwrap_or(0)
}
