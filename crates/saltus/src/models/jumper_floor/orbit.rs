//! The paper's periodic orbits as it reports them: the point `(z, z')` at `tau = 0`, the 2x2
//! Jacobian `DP^n`, the multipliers as `[re, im]` pairs, the time in contact
//! (`det DP^n = exp(-2 gamma t_contact)`), the contact/flight sequence per period (`CFC`) and
//! the exact extremes, each taken from the generic analyses of [`crate::analysis::orbit`] on
//! [`JumperFloor`] (Newton with the exact Jacobian, in the 2-D stack's arithmetic there).

use crate::analysis::orbit as generic;
use crate::engine::closed_form::Mat2;
use crate::engine::system::{Contact, Extremes};
use crate::engine::watch::Watch;
use crate::error::{Error, Result, check};
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_floor::model::Params;
use crate::models::jumper_floor::poincare::{MAX_PERIOD, PoincarePoint, periodicity};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

pub use crate::analysis::orbit::{
    ATTRACTOR_TRANSIENT, MAX_NEWTON_ITER, MINIMAL_PERIOD_TOL, check_newton,
};

/// A periodic orbit of the stroboscopic map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Orbit {
    /// Parameters.
    pub params: Params,
    /// Period in forcing cycles, as requested (the orbit is a fixed point of `P^period`).
    pub period: u32,
    /// The smallest `k` dividing `period` with `P^k(x) = x` (to [`MINIMAL_PERIOD_TOL`]): a
    /// period-3 request may converge onto a period-1 orbit.
    pub minimal_period: u32,
    /// The point `(z, z')` at `tau = 0`.
    pub x: [f64; 2],
    /// `DP^n` at the orbit.
    pub jacobian: Mat2,
    /// Floquet multipliers `[re, im]`, largest modulus first.
    pub multipliers: [[f64; 2]; 2],
    /// Time in contact over the `n` periods.
    pub contact_time: f64,
    /// Newton iterations used.
    pub iterations: u32,
    /// Final residual `|P^n(x) - x|`.
    pub residual: f64,
}

impl Orbit {
    /// Stable: both multipliers inside the unit circle, `|mu_1|, |mu_2| < 1`.
    pub fn stable(&self) -> bool {
        self.multipliers.iter().all(|m| m[0].hypot(m[1]) < 1.0)
    }

    /// The paper's record of a generic orbit of [`JumperFloor`] with parameters `params`.
    pub fn of_generic(params: Params, o: &generic::Orbit) -> Orbit {
        Orbit {
            params,
            period: o.requested,
            minimal_period: o.period,
            x: [o.x[0], o.x[1]],
            jacobian: mat2(&o.jacobian),
            multipliers: pairs(&o.multipliers),
            contact_time: o.contact_time[0],
            iterations: o.iterations,
            residual: o.residual,
        }
    }
}

/// A 2x2 matrix as rows.
pub(crate) fn mat2(m: &DMatrix<f64>) -> Mat2 {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

/// Two multipliers `mu_1, mu_2` as `[re, im]` pairs.
pub(crate) fn pairs(mu: &[Complex64]) -> [[f64; 2]; 2] {
    [[mu[0].re, mu[0].im], [mu[1].re, mu[1].im]]
}

/// The eigenvalues of a 2x2 matrix as `[re, im]`, largest modulus first (a complex pair with
/// the positive imaginary part first): [`generic::multipliers`].
pub fn eigenvalues(m: &Mat2) -> [[f64; 2]; 2] {
    pairs(&generic::multipliers(&DMatrix::from_row_slice(
        2,
        2,
        &[m[0][0], m[0][1], m[1][0], m[1][1]],
    )))
}

/// Newton shooting for a period-`n` orbit from `guess` ([`generic::find`]): to
/// `|P^n(x) - x| <= tol` in at most `max_iter` iterations, or to the rounding floor of `P^n`
/// where that lies above `tol`. Fails with [`Error::SingularNewton`] where `DP^n - I` is
/// singular or the step is not finite, and [`Error::NoConvergence`] where the iterations run
/// out; with [`Error::Cancelled`] once `watch` asks to stop (checked every period of `P^n`).
pub fn find(
    params: Params,
    n: u32,
    guess: [f64; 2],
    tol: f64,
    max_iter: u32,
    watch: &dyn Watch,
) -> Result<Orbit> {
    find_traced(params, n, guess, tol, max_iter, &mut Vec::new(), watch)
}

/// [`find`], recording the residual `|P^n(x) - x|` of every iterate in `trace`.
#[allow(clippy::too_many_arguments)]
pub fn find_traced(
    params: Params,
    n: u32,
    guess: [f64; 2],
    tol: f64,
    max_iter: u32,
    trace: &mut Vec<f64>,
    watch: &dyn Watch,
) -> Result<Orbit> {
    let params = params.validated()?;
    if n == 0 {
        return Err(Error::Zero { what: "period" });
    }
    check_newton(tol, max_iter)?;
    check_point(["guess z", "guess zdot"], guess)?;
    let sys = JumperFloor::new(params)?;
    let o = generic::find_traced(&sys, 0.0, n, &guess, tol, max_iter, trace, watch)?;
    Ok(Orbit::of_generic(params, &o))
}

/// `x = (z, z')` finite, named `names[0]`, `names[1]` in the error.
fn check_point(names: [&'static str; 2], x: [f64; 2]) -> Result<()> {
    check(names[0], x[0], |_| true, "")?;
    check(names[1], x[1], |_| true, "")?;
    Ok(())
}

/// The smallest divisor `k` of `n` with `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)`, for a
/// point `x` (at `tau = 0`) of a period-`n` orbit ([`generic::minimal_period`]).
pub fn minimal_period(params: Params, x: [f64; 2], n: u32) -> Result<u32> {
    let sys = JumperFloor::new(params)?;
    Ok(generic::minimal_period(&sys, 0.0, &x, n))
}

/// The default start of Newton for a period-`n` orbit: the point at `tau = 0 mod nT` of the
/// attractor reached from rest after [`ATTRACTOR_TRANSIENT`] periods
/// ([`generic::attractor_points`]), and a warning when that attractor is not periodic with a
/// period dividing `n` (its periodicity from the next `max(n, 64) + 1` points, as a run's:
/// [`periodicity`] to 1e-6), where Newton starts from a point that is not on a period-`n` orbit.
/// `n` must be at least 1. `watch` is checked before every period.
pub fn attractor_point(
    params: Params,
    n: u32,
    watch: &dyn Watch,
) -> Result<([f64; 2], Option<String>)> {
    if n == 0 {
        return Err(Error::Zero { what: "period" });
    }
    let sys = JumperFloor::new(params)?;
    let points = generic::attractor_points(&sys, 0.0, n, watch)?;
    let x = [points[n as usize - 1][0], points[n as usize - 1][1]];
    let section: Vec<PoincarePoint> = points
        .iter()
        .map(|p| PoincarePoint {
            tau: 0.0,
            z: p[0],
            zdot: p[1],
        })
        .collect();
    let tolerance = crate::analysis::simulate::RunConfig::default().tolerance;
    let p = periodicity(&section, tolerance);
    let warning = (p == 0 || n as usize % p != 0).then(|| {
        format!(
            "the attractor reached from rest after {ATTRACTOR_TRANSIENT} periods is {} (not of period {n}); Newton starts from its point z = {}, z' = {}",
            if p == 0 {
                format!("not periodic up to period {MAX_PERIOD}")
            } else {
                format!("of period {p}")
            },
            x[0],
            x[1]
        )
    });
    Ok((x, warning))
}

/// The contact/flight sequence of each forcing period of the orbit through `x` (at `tau = 0`):
/// `C` for a stretch of contact, `F` for one of flight, in order, e.g. `CFC`
/// ([`generic::mode_sequence`]).
pub fn sequence(params: Params, x: [f64; 2], n: u32) -> Result<Vec<String>> {
    check_point(["orbit z", "orbit zdot"], x)?;
    let sys = JumperFloor::new(params)?;
    Ok(letters(&generic::mode_sequence(&sys, 0.0, &x, n)?))
}

/// Per-period mode sequences of the paper's model as `C` (contact) / `F` (flight) letters.
pub(crate) fn letters(sequence: &[Vec<crate::engine::system::BitSet>]) -> Vec<String> {
    sequence
        .iter()
        .map(|period| {
            period
                .iter()
                .map(|m| if m.contains(0) { 'C' } else { 'F' })
                .collect()
        })
        .collect()
}

/// Exact extremes of `z` and `f` along the orbit through `x` over `n` periods
/// ([`generic::extremes`]).
pub fn extremes(params: Params, x: [f64; 2], n: u32) -> Result<Extremes> {
    check_point(["orbit z", "orbit zdot"], x)?;
    let sys = JumperFloor::new(params)?;
    Ok(generic::extremes(&sys, 0.0, &x, n)?.0[0])
}
