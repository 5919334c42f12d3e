//! Periodic orbits of the stroboscopic map by Newton shooting, and their Floquet multipliers.
//!
//! A period-`n` orbit is a fixed point of `P^n`. Newton's method on `F(x) = P^n(x) - x` uses the
//! exact Jacobian `DP^n` (the product of the phases' state-transition matrices, [`map_n`]), so it
//! converges quadratically wherever `P^n` is smooth (away from grazing). The Floquet multipliers
//! are the eigenvalues of `DP^n` at the orbit; their product is `exp(-2 gamma t_contact)`.
//! Following orbits in a parameter, and locating their bifurcations, is
//! [`crate::continuation`].

use crate::error::{Error, Result, check};
use crate::flow::{Mat2, matrix2};
use crate::model::Params;
use crate::poincare::map_n;
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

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
    /// Stable: both multipliers inside the unit circle.
    pub fn stable(&self) -> bool {
        self.multipliers.iter().all(|m| m[0].hypot(m[1]) < 1.0)
    }
}

/// Relative tolerance of [`minimal_period`]: `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)`.
pub const MINIMAL_PERIOD_TOL: f64 = 1e-6;

/// The smallest divisor `k` of `n` with `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)`, for a
/// point `x` (at `tau = 0`) of a period-`n` orbit (`n` itself if no smaller divisor fits).
pub fn minimal_period(params: Params, x: [f64; 2], n: u32) -> u32 {
    let tol = MINIMAL_PERIOD_TOL * (1.0 + x[0].hypot(x[1]));
    (1..n)
        .filter(|k| n % k == 0)
        .find(|&k| {
            let p = map_n(params, 0.0, x, k).point;
            (p[0] - x[0]).hypot(p[1] - x[1]) <= tol
        })
        .unwrap_or(n)
}

/// The eigenvalues of a 2x2 matrix as `[re, im]`, largest modulus first (a complex pair with
/// the positive imaginary part first).
///
/// From nalgebra's real Schur form (a Givens rotation for a real pair, the discriminant
/// `h10 h01 + ((h00 - h11)/2)^2`, which does not cancel where the two are close). Against
/// 60-digit references on the Jacobians of the cascade's orbits at Omega = 0.9 (multipliers
/// from 1e-10 to 1.8 in modulus) it is as accurate as the closed form from the trace and
/// determinant it replaced (mean log10 relative error -15.29 for both; each better on about
/// half the cases), so the library's is used.
pub fn eigenvalues(m: &Mat2) -> [[f64; 2]; 2] {
    let ev = matrix2(m).complex_eigenvalues();
    let mut e = [[ev[0].re, ev[0].im], [ev[1].re, ev[1].im]];
    let (m0, m1) = (e[0][0].hypot(e[0][1]), e[1][0].hypot(e[1][1]));
    if m1 > m0 || (m1 == m0 && e[1][1] > e[0][1]) {
        e.swap(0, 1);
    }
    e
}

/// Newton shooting for a period-`n` orbit from `guess`, to `|P^n(x) - x| <= tol` in at most
/// `max_iter` iterations, or to the rounding floor of `P^n` where that lies above `tol`: an
/// iterate reached by a step below `1e-11 (1 + |x|)` with a residual below `1e-9` is converged
/// (the residual of a long orbit, period 32 or 64, stalls at a few 1e-12 from the rounding of
/// the map itself, and Newton's further steps are noise). Fails with [`Error::SingularNewton`] where `DP^n - I` is singular or
/// the step is not finite, and [`Error::NoConvergence`] where the iterations run out.
pub fn find(params: Params, n: u32, guess: [f64; 2], tol: f64, max_iter: u32) -> Result<Orbit> {
    find_traced(params, n, guess, tol, max_iter, &mut Vec::new())
}

/// [`find`], recording the residual `|P^n(x) - x|` of every iterate in `trace`.
pub fn find_traced(
    params: Params,
    n: u32,
    guess: [f64; 2],
    tol: f64,
    max_iter: u32,
    trace: &mut Vec<f64>,
) -> Result<Orbit> {
    let params = params.validated()?;
    if n == 0 {
        return Err(Error::Zero { what: "period" });
    }
    check_newton(tol, max_iter)?;
    for (name, v) in [("guess z", guess[0]), ("guess zdot", guess[1])] {
        check(name, v, |_| true, "")?;
    }
    let mut x = guess;
    // The last finite residual and the iterations made, for the error.
    let (mut last, mut made) = (f64::INFINITY, 0);
    let mut last_step = f64::INFINITY;
    for it in 0..=max_iter {
        let img = map_n(params, 0.0, x, n);
        let f = [img.point[0] - x[0], img.point[1] - x[1]];
        let residual = f[0].hypot(f[1]);
        trace.push(residual);
        made = it;
        if residual.is_finite() {
            last = residual;
        }
        let at_floor = at_rounding_floor(residual, last_step, 1.0 + x[0].hypot(x[1]));
        if residual <= tol || at_floor {
            return Ok(Orbit {
                params,
                period: n,
                minimal_period: minimal_period(params, x, n),
                x,
                jacobian: img.jacobian,
                multipliers: eigenvalues(&img.jacobian),
                contact_time: img.contact_time,
                iterations: it,
                residual,
            });
        }
        if !residual.is_finite() {
            break;
        }
        // Solve (DP - I) dx = -f by Cramer's rule, dx = -adj(DP - I) f / det. Kept rather than
        // nalgebra's LU or `try_inverse` (as accurate, the matrix being far from singular at
        // the orbits continued): the six-level cascade at Omega = 0.9 (the P32 doubling near
        // eta = 2.0125, tests/cascade.rs) is found with this rounding of the step and lost with
        // either of theirs.
        let a = matrix2(&img.jacobian) - Matrix2::identity();
        let d = a.determinant();
        let adjugate = Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]);
        let dx = -(adjugate * Vector2::from(f)) / d;
        if d == 0.0 || !d.is_finite() || !dx.iter().all(|c| c.is_finite()) {
            return Err(Error::SingularNewton {
                iteration: it,
                det: d,
                residual,
            });
        }
        x = [x[0] + dx[0], x[1] + dx[1]];
        last_step = dx[0].hypot(dx[1]);
    }
    Err(Error::NoConvergence {
        iterations: made,
        residual: last,
    })
}

/// Newton has reached the rounding floor of `P^n`: its last step was below `1e-11 scale` and the
/// residual is below `1e-9` (long orbits, period 32 or 64, stall at a few 1e-12 and more where
/// they are unstable; further steps are noise). Shared by [`find`] and the continuation's
/// corrector.
pub(crate) fn at_rounding_floor(residual: f64, last_step: f64, scale: f64) -> bool {
    residual <= 1e-9 && last_step <= 1e-11 * scale
}

/// Validates Newton's settings: `tol` finite and > 0, `max_iter` at most [`MAX_NEWTON_ITER`].
pub fn check_newton(tol: f64, max_iter: u32) -> Result<()> {
    check("tol", tol, |t| t > 0.0, "must be > 0")?;
    if max_iter > MAX_NEWTON_ITER {
        return Err(Error::TooLarge {
            what: "max-iter",
            requested: u64::from(max_iter),
            limit: u64::from(MAX_NEWTON_ITER),
        });
    }
    Ok(())
}

/// Periods run from rest before [`attractor_point`] takes its point.
pub const ATTRACTOR_TRANSIENT: u64 = 2000;

/// The default start of Newton for a period-`n` orbit: the point at `tau = 0 mod nT` of the
/// attractor reached from rest after [`ATTRACTOR_TRANSIENT`] periods, and a warning when that
/// attractor is not periodic with a period dividing `n` (Newton then starts from a point that
/// is not on a period-`n` orbit). `n` must be at least 1.
pub fn attractor_point(params: Params, n: u32) -> Result<([f64; 2], Option<String>)> {
    use crate::simulate::{RunConfig, simulate};
    if n == 0 {
        return Err(Error::Zero { what: "period" });
    }
    // Enough points to find the attractor's own period (up to MAX_PERIOD) and to test
    // P^n(x) = x.
    let periods = u64::from(n).max(crate::poincare::MAX_PERIOD as u64) + 1;
    let run = simulate(
        params,
        crate::model::State::at_rest(0.0),
        &RunConfig {
            transient: ATTRACTOR_TRANSIENT,
            periods,
            samples_per_period: 0,
            ..RunConfig::default()
        },
    )?;
    let x = run.poincare[n as usize - 1].xy();
    let p = run.summary.period;
    let warning = (p == 0 || n as usize % p != 0).then(|| {
        format!(
            "the attractor reached from rest after {ATTRACTOR_TRANSIENT} periods is {} (not of period {n}); Newton starts from its point z = {}, z' = {}",
            if p == 0 {
                format!("not periodic up to period {}", crate::poincare::MAX_PERIOD)
            } else {
                format!("of period {p}")
            },
            x[0],
            x[1]
        )
    });
    Ok((x, warning))
}

/// Most Newton iterations of one orbit search.
pub const MAX_NEWTON_ITER: u32 = 10_000;

/// The contact/flight sequence of each forcing period of the orbit through `x` (at `tau = 0`):
/// `C` for a stretch of contact, `F` for one of flight, in order, e.g. `CFC`.
pub fn sequence(params: Params, x: [f64; 2], n: u32) -> Vec<String> {
    use crate::propagate::{Observer, Propagator};
    struct Phases(String);
    impl Observer for Phases {
        fn segment(&mut self, flow: &crate::flow::PhaseFlow, a: f64, b: f64) {
            if b <= a {
                return;
            }
            let c = match flow.phase() {
                crate::model::Phase::Contact => 'C',
                crate::model::Phase::Flight => 'F',
            };
            if !self.0.ends_with(c) {
                self.0.push(c);
            }
        }
    }
    let mut prop = Propagator::new(
        params,
        crate::model::State::new(0.0, x[0], x[1]).unwrap_or(crate::model::State::at_rest(0.0)),
    );
    (1..=n)
        .map(|k| {
            let mut phases = Phases(String::new());
            prop.advance(f64::from(k) * params.period(), &mut phases);
            phases.0
        })
        .collect()
}

/// Exact extremes of `z` and `f` along the orbit through `x` over `n` periods.
pub fn extremes(params: Params, x: [f64; 2], n: u32) -> crate::simulate::Extremes {
    use crate::propagate::{Observer, Propagator};
    use crate::simulate::{Extremes, segment_extremes};
    struct Ext(Extremes);
    impl Observer for Ext {
        fn segment(&mut self, flow: &crate::flow::PhaseFlow, a: f64, b: f64) {
            self.0 = self.0.merge(segment_extremes(flow, a, b));
        }
    }
    let mut prop = Propagator::new(
        params,
        crate::model::State::new(0.0, x[0], x[1]).unwrap_or(crate::model::State::at_rest(0.0)),
    );
    let mut e = Ext(Extremes::EMPTY);
    prop.advance(f64::from(n) * params.period(), &mut e);
    e.0
}
