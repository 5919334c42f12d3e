//! The stroboscopic section of any [`Hybrid`] model: `P(x) = x(tau0 + T)` for `x = x(tau0)`,
//! with its exact Jacobian `DP` (the product of the modes' state-transition matrices; the
//! saltation matrices are the identity) and `log det DP = integral of trace A_mode`
//! (Liouville).

use crate::error::{Error, Result};
use crate::hybrid::{ContactTime, Propagator};
use crate::system::{Hybrid, Space};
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
    pub contact_time: Vec<f64>,
    /// Events over the `n` periods.
    pub events: u32,
}

/// The stroboscopic period of `sys`, or the error that `analysis` needs one.
pub fn period_of<S: Hybrid>(sys: &S, analysis: &'static str) -> Result<f64> {
    sys.period().ok_or(Error::NoCommonPeriod { analysis })
}

/// `P^n(x)` from `tau0`, with the Jacobian if `jacobian`: the product of the periods'
/// Jacobians, each the product of its pieces' state-transition matrices.
pub fn map_n<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32, jacobian: bool) -> Result<Image> {
    let t = period_of(sys, "the stroboscopic map")?;
    let space = sys.space();
    let mut prop = Propagator::new(sys.clone(), tau0, x)?;
    let mut total = space.identity();
    let mut period = space.identity();
    let mut log_det = 0.0;
    // Contact times summed per period, then over the periods.
    let mut contact_time = vec![0.0; sys.surfaces()];
    let mut contact = ContactTime::new(sys.surfaces());
    let mut events = 0;
    for i in 1..=n {
        let end = tau0 + i as f64 * t;
        contact.reset();
        let step = if jacobian {
            space.set_identity(&mut period);
            let s = prop.advance(end, &mut contact, Some(&mut period))?;
            total = space.mul(&period, &total);
            s
        } else {
            prop.advance(end, &mut contact, None)?
        };
        for (acc, c) in contact_time.iter_mut().zip(&contact.time) {
            *acc += c;
        }
        log_det += step.log_det;
        events += step.events;
    }
    Ok(Image {
        x: prop.x().to_vec(),
        jacobian: jacobian.then(|| space.to_dmatrix(&total)),
        log_det,
        contact_time,
        events,
    })
}

/// The Poincare points `x(tau0 + i T)`, `i = 1..=n`, from `(tau0, x)`.
pub fn points<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> Result<Vec<Vec<f64>>> {
    let t = period_of(sys, "the stroboscopic section")?;
    let mut prop = Propagator::new(sys.clone(), tau0, x)?;
    let mut out = Vec::with_capacity(n as usize);
    for i in 1..=n {
        prop.advance(tau0 + i as f64 * t, &mut (), None)?;
        out.push(prop.x().to_vec());
    }
    Ok(out)
}

/// The smallest `p <= points.len() / 2` such that the last points repeat with period `p`
/// to within `tol` (max norm, relative to `max(1, |x|)`), or 0 if none.
pub fn periodicity<P: AsRef<[f64]>>(points: &[P], tol: f64) -> usize {
    let n = points.len();
    let close = |a: &P, b: &P| {
        let (a, b) = (a.as_ref(), b.as_ref());
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
    };
    (1..=n / 2)
        .find(|&p| (n - p..n).all(|i| close(&points[i], &points[i - p])))
        .unwrap_or(0)
}
