//! Periodic orbits of the stroboscopic map of any [`Hybrid`] model by Newton shooting, with
//! their Floquet multipliers.
//!
//! A period-`n` orbit through `x = x(tau0)` is a zero of
//!
//! ```text
//! F(x) = P^n(x) - x,        DF(x) = D(P^n)(x) - I,
//! ```
//!
//! where `D(P^n)` is exact: the product of the modes' state-transition matrices (the
//! saltation matrices are the identity, [`crate::analysis::section`]). Newton's step solves
//! `(D(P^n) - I) dx = -F(x)`, so it converges quadratically wherever `P^n` is smooth (away from
//! grazing). The Floquet multipliers are the eigenvalues `mu_i` of `D(P^n)` at the orbit, and
//! Liouville gives `prod_i mu_i = det D(P^n) = exp(integral of trace A_mode)` (for the paper's
//! model `exp(-2 gamma t_contact)`).
//!
//! Where the state has dimension 2 (the paper's model) the step is Cramer's rule and the norms
//! are `hypot`, the rounding of the 2-D stack this module replaced, whose digits are the
//! paper's reference numbers (the `reproduce` report); in higher dimensions the step is nalgebra's
//! LU and the norms are sums of squares.
//!
//! Also here: the default start of Newton ([`attractor_points`]), the contact/flight sequence
//! of an orbit per forcing period ([`mode_sequence`]) and its exact extremes ([`extremes`]).

use crate::analysis::section::{Stroboscope, map_into, period_of, points_after};
use crate::analysis::simulate::RunConfig;
use crate::engine::propagate::{HybridObserver, Propagator};
use crate::engine::system::{
    BitSet, Contact, Extremes, Hybrid, ModeFlow, StateVec, StructureExtremes,
};
use crate::engine::watch::Watch;
use crate::error::{Error, Result, check};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use num_complex::Complex64;
use serde::Serialize;

/// A periodic orbit of the stroboscopic map `P` of a [`Hybrid`] model: `P^n(x) = x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    /// The orbit's point `x(tau0)`.
    pub x: Vec<f64>,
    /// The section time `tau0`.
    pub tau0: f64,
    /// The number of periods `n` asked for (the orbit is a fixed point of `P^n`).
    pub requested: u32,
    /// The minimal period: the smallest `k` dividing `n` with
    /// `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)` (a period-3 request may converge onto a
    /// period-1 orbit).
    pub period: u32,
    /// The Floquet multipliers `mu_i`, the eigenvalues of `D(P^n)` at the orbit, largest
    /// modulus first (of a complex pair, the one with positive imaginary part first).
    pub multipliers: Vec<Complex64>,
    /// `D(P^n)` at the orbit.
    pub jacobian: DMatrix<f64>,
    /// `log det D(P^n) = integral of trace A_mode` over the `n` periods (Liouville).
    pub log_det: f64,
    /// The time each surface spends in contact over the `n` periods (the paper's model:
    /// `det D(P^n) = exp(-2 gamma t_contact)`).
    pub contact_time: Vec<f64>,
    /// The final residual `|P^n(x) - x|` (Euclidean).
    pub residual: f64,
    /// Newton iterations made.
    pub iterations: u32,
}

impl Orbit {
    /// Stable: every multiplier strictly inside the unit circle, `max_i |mu_i| < 1`.
    pub fn stable(&self) -> bool {
        self.multipliers.iter().all(|m| m.norm() < 1.0)
    }

    /// The spectral radius `max_i |mu_i|`.
    pub fn spectral_radius(&self) -> f64 {
        self.multipliers
            .iter()
            .map(|m| m.norm())
            .fold(0.0, f64::max)
    }
}

/// Relative tolerance of [`minimal_period`]: `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)`.
pub const MINIMAL_PERIOD_TOL: f64 = 1e-6;

/// Most Newton iterations of one orbit search.
pub const MAX_NEWTON_ITER: u32 = 10_000;

/// Periods run from rest before [`attractor_points`] takes its points.
pub const ATTRACTOR_TRANSIENT: u64 = 2000;

/// The eigenvalues `mu_i` of a real square matrix, largest modulus first and, at equal modulus,
/// larger imaginary part first.
///
/// From nalgebra's real Schur form. For a 2x2 matrix that is a Givens rotation for a real pair,
/// the discriminant `h10 h01 + ((h00 - h11)/2)^2` otherwise, which does not cancel where the two
/// are close: against 60-digit references on the Jacobians of the cascade's orbits at
/// Omega = 0.9 (multipliers from 1e-10 to 1.8 in modulus) it is as accurate as the closed form
/// from the trace and determinant (mean log10 relative error -15.29 for both; each better on
/// about half the cases), so the library's is used; the 2x2 case takes the fixed-size matrix
/// and swaps the pair only where the second is strictly larger (the 2-D stack's order).
pub fn multipliers(m: &DMatrix<f64>) -> Vec<Complex64> {
    if m.shape() == (2, 2) {
        let ev = Matrix2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]).complex_eigenvalues();
        let mut e = [ev[0], ev[1]];
        let (m0, m1) = (e[0].norm(), e[1].norm());
        if m1 > m0 || (m1 == m0 && e[1].im > e[0].im) {
            e.swap(0, 1);
        }
        return e.to_vec();
    }
    let mut e: Vec<Complex64> = m.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
    e
}

/// A Floquet multiplier as a record: `re + i im` and its modulus `abs = |re + i im|` (the
/// JSON form of docs/conventions.md, `{re, im, abs}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// Modulus `hypot(re, im)`.
    pub abs: f64,
}

impl Multiplier {
    /// The multiplier `c`, with `abs = |c|` (`hypot(re, im)`).
    pub fn of(c: Complex64) -> Multiplier {
        Multiplier {
            re: c.re,
            im: c.im,
            abs: c.norm(),
        }
    }

    /// The records of `m`, in order.
    pub fn all(m: &[Complex64]) -> Vec<Multiplier> {
        m.iter().copied().map(Multiplier::of).collect()
    }
}

/// The Euclidean norm `|v|`: `hypot(v_0, v_1)` in dimension 2 (the 2-D stack's rounding), else
/// `sqrt(sum_i v_i^2)`.
pub(crate) fn norm(v: &[f64]) -> f64 {
    match v {
        [a, b] => a.hypot(*b),
        _ => v.iter().map(|a| a * a).sum::<f64>().sqrt(),
    }
}

/// `a - b`, componentwise.
pub(crate) fn difference(a: &[f64], b: &[f64]) -> StateVec {
    a.iter().zip(b).map(|(p, q)| p - q).collect()
}

/// The smallest divisor `k` of `n` with `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)` for a
/// point `x(tau0)` of a period-`n` orbit (`n` if no smaller divisor fits, or if a map fails),
/// from one propagation through the `n / 2` periods that hold every proper divisor (the states
/// there are those of separate maps `P^k` to the bit: the same period ends `tau0 + i T`).
pub fn minimal_period<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> u32 {
    let tol = MINIMAL_PERIOD_TOL * (1.0 + norm(x));
    if n < 2 {
        return n;
    }
    let Ok(mut map) = Stroboscope::new(sys.clone(), tau0, x, false) else {
        return n;
    };
    for k in 1..=n / 2 {
        if map.step(&mut ()).is_err() {
            return n;
        }
        if n % k == 0 && norm(&difference(map.x(), x)) <= tol {
            return k;
        }
    }
    n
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

/// Newton has reached the rounding floor of `P^n`: its last step was below `1e-11 scale` and the
/// residual is below `1e-9` (long orbits, period 32 or 64, stall at a few 1e-12 and more where
/// they are unstable; further steps are noise). Shared by [`find`] and the continuation's
/// corrector.
pub(crate) fn at_rounding_floor(residual: f64, last_step: f64, scale: f64) -> bool {
    residual <= 1e-9 && last_step <= 1e-11 * scale
}

/// Newton shooting for a period-`n_periods` orbit of `sys` on the section `tau = tau0`, from
/// `guess`: iterates `x <- x + dx`, `(D(P^n)(x) - I) dx = -(P^n(x) - x)`, to
/// `|P^n(x) - x| <= tol` in at most `max_iter` steps, or to the rounding floor of `P^n` where
/// that lies above `tol`: an iterate reached by a step below `1e-11 (1 + |x|)` with a residual
/// below `1e-9` is converged (the residual of a long orbit, period 32 or 64, stalls at a few
/// 1e-12 from the rounding of the map itself, and Newton's further steps are noise).
///
/// Fails with [`Error::SingularNewton`] where `D(P^n) - I` is singular or the step is not
/// finite (`det` is `det(D(P^n) - I)` there), with [`Error::NoConvergence`] where the
/// iterations run out, with [`Error::Zero`] / [`Error::InvalidParameter`] for a zero
/// period, bad settings, or a guess of the wrong dimension or not finite, and with
/// [`Error::Cancelled`] once `watch` asks to stop (checked every period of every `P^n`).
pub fn find<S: Hybrid>(
    sys: &S,
    tau0: f64,
    n_periods: u32,
    guess: &[f64],
    tol: f64,
    max_iter: u32,
    watch: &dyn Watch,
) -> Result<Orbit> {
    newton(sys, tau0, n_periods, guess, tol, max_iter, None, watch)
}

/// [`find`], recording the residual `|P^n(x) - x|` of every iterate in `trace`.
#[allow(clippy::too_many_arguments)]
pub fn find_traced<S: Hybrid>(
    sys: &S,
    tau0: f64,
    n_periods: u32,
    guess: &[f64],
    tol: f64,
    max_iter: u32,
    trace: &mut Vec<f64>,
    watch: &dyn Watch,
) -> Result<Orbit> {
    newton(
        sys,
        tau0,
        n_periods,
        guess,
        tol,
        max_iter,
        Some(trace),
        watch,
    )
}

/// [`find`], recording the residuals in `trace` if given.
#[allow(clippy::too_many_arguments)]
fn newton<S: Hybrid>(
    sys: &S,
    tau0: f64,
    n_periods: u32,
    guess: &[f64],
    tol: f64,
    max_iter: u32,
    mut trace: Option<&mut Vec<f64>>,
    watch: &dyn Watch,
) -> Result<Orbit> {
    if n_periods == 0 {
        return Err(Error::Zero { what: "period" });
    }
    check_newton(tol, max_iter)?;
    check("tau0", tau0, |_| true, "")?;
    let d = sys.dim();
    if guess.len() != d {
        return Err(Error::InvalidKey {
            key: "guess".into(),
            value: guess.len() as f64,
            requirement: format!("the guess must have the state's dimension {d}"),
        });
    }
    for &v in guess {
        check("guess", v, |_| true, "")?;
    }
    let mut x = guess.to_vec();
    let mut img = StateVec::from_elem(0.0, d);
    let mut jac = DMatrix::zeros(0, 0);
    let mut contact_time = vec![0.0; sys.surfaces()];
    // The last finite residual and the iterations made, for the error.
    let (mut last, mut made) = (f64::INFINITY, 0);
    let mut last_step = f64::INFINITY;
    for it in 0..=max_iter {
        made = it;
        let m = map_into(
            sys,
            tau0,
            &x,
            n_periods,
            &mut img,
            Some(&mut jac),
            Some(&mut contact_time),
            watch,
        )?;
        let f = difference(&img, &x);
        let residual = norm(&f);
        if let Some(t) = trace.as_deref_mut() {
            t.push(residual);
        }
        if residual.is_finite() {
            last = residual;
        }
        if residual <= tol || at_rounding_floor(residual, last_step, 1.0 + norm(&x)) {
            return Ok(Orbit {
                period: minimal_period(sys, tau0, &x, n_periods),
                multipliers: multipliers(&jac),
                x,
                tau0,
                requested: n_periods,
                jacobian: jac,
                log_det: m.log_det,
                contact_time,
                residual,
                iterations: it,
            });
        }
        if !residual.is_finite() {
            break;
        }
        let (step, det) = newton_step(&jac, &f);
        let Some((dx, size)) = step else {
            return Err(Error::SingularNewton {
                iteration: it,
                det,
                residual,
            });
        };
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += di;
        }
        last_step = size;
    }
    Err(Error::NoConvergence {
        iterations: made,
        residual: last,
    })
}

/// Newton's step `dx` with `(J - I) dx = -f`, its size `|dx|`, and `det(J - I)`; no step where
/// `J - I` is singular or the step is not finite.
///
/// In dimension 2 by Cramer's rule, `dx = -adj(J - I) f / det(J - I)`, kept rather than LU (as
/// accurate, the matrix being far from singular at the orbits continued): the six-level cascade
/// at Omega = 0.9 (the P32 doubling near eta = 2.0125, tests/cascade.rs) is found with this
/// rounding of the step and lost with LU's or `try_inverse`'s. Otherwise by nalgebra's LU.
fn newton_step(jac: &DMatrix<f64>, f: &[f64]) -> (Option<(StateVec, f64)>, f64) {
    let d = f.len();
    if d == 2 {
        let a =
            Matrix2::new(jac[(0, 0)], jac[(0, 1)], jac[(1, 0)], jac[(1, 1)]) - Matrix2::identity();
        let det = a.determinant();
        let adjugate = Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]);
        let dx = -(adjugate * Vector2::new(f[0], f[1])) / det;
        if det == 0.0 || !det.is_finite() || !dx.iter().all(|c| c.is_finite()) {
            return (None, det);
        }
        return (
            Some((StateVec::from_slice(dx.as_slice()), dx[0].hypot(dx[1]))),
            det,
        );
    }
    let a = jac - DMatrix::<f64>::identity(d, d);
    let det = a.determinant();
    let dx = a
        .lu()
        .solve(&-DVector::from_column_slice(f))
        .filter(|v| det != 0.0 && det.is_finite() && v.iter().all(|c| c.is_finite()));
    (
        dx.map(|v| (StateVec::from_slice(v.as_slice()), v.norm())),
        det,
    )
}

/// The default start of Newton for a period-`n` orbit: the Poincare points
/// `x(tau0 + i T)`, `i = ATTRACTOR_TRANSIENT + 1 ..= ATTRACTOR_TRANSIENT + max(n, 64) + 1`, of
/// the attractor reached from the model's rest state ([`Hybrid::rest_state`]) at `tau0`, from one
/// propagation (as a run of [`ATTRACTOR_TRANSIENT`] periods of transient would keep them). Point
/// `n - 1` is at `tau = tau0 mod nT`; the points are enough to find the attractor's own period
/// (up to [`crate::analysis::classify::MAX_PERIOD`]) and to test `P^n(x) = x`. `n` must be at
/// least 1 and the run within [`RunConfig`]'s limits. `watch` is checked before every period.
pub fn attractor_points<S: Hybrid>(
    sys: &S,
    tau0: f64,
    n: u32,
    watch: &dyn Watch,
) -> Result<Vec<Vec<f64>>> {
    if n == 0 {
        return Err(Error::Zero { what: "period" });
    }
    let periods = u64::from(n).max(crate::analysis::classify::MAX_PERIOD as u64) + 1;
    RunConfig {
        transient: ATTRACTOR_TRANSIENT,
        periods,
        samples_per_period: 0,
        ..RunConfig::default()
    }
    .validate()?;
    points_after(
        sys,
        tau0,
        &sys.rest_state(),
        ATTRACTOR_TRANSIENT,
        periods as u32,
        watch,
    )
}

/// The modes of each forcing period of the orbit through `x(tau0)`, `n` periods: per period the
/// modes of its stretches of positive length, in order, a mode repeated only across an event of
/// another surface (the paper's model: `[contact, flight, contact]` for `CFC`).
pub fn mode_sequence<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> Result<Vec<Vec<BitSet>>> {
    struct Modes(Vec<BitSet>);
    impl<F: ModeFlow> HybridObserver<F> for Modes {
        #[inline]
        fn segment(&mut self, flow: &F, a: f64, b: f64) {
            if b > a {
                let c = flow.contact().to_bitset();
                if self.0.last() != Some(&c) {
                    self.0.push(c);
                }
            }
        }
    }
    let t = period_of(sys, "a mode sequence")?;
    let mut prop = Propagator::new(sys.clone(), tau0, x)?;
    (1..=n)
        .map(|i| {
            let mut modes = Modes(Vec::new());
            prop.advance(tau0 + f64::from(i) * t, &mut modes, None)?;
            Ok(modes.0)
        })
        .collect()
}

/// The extremes of each surface's `z_k` and `f_k = min(0, h_k)`, and of the structure's response
/// if the model has one, along the orbit through `x(tau0)` over `n` periods, from one
/// propagation to `tau0 + n T` ([`Hybrid::segment_extremes`]: exact for the paper's model).
pub fn extremes<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x: &[f64],
    n: u32,
) -> Result<(Vec<Extremes>, Option<StructureExtremes>)> {
    struct Ext<'a, S> {
        sys: &'a S,
        groups: Vec<Extremes>,
        piece: Vec<Extremes>,
        structure: Option<StructureExtremes>,
    }
    impl<S: Hybrid> HybridObserver<S::Flow> for Ext<'_, S> {
        fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
            let s = self.sys.segment_extremes(flow, a, b, &mut self.piece);
            for (g, p) in self.groups.iter_mut().zip(&self.piece) {
                *g = g.merge(*p);
            }
            if let Some(s) = s {
                let m = self.structure.get_or_insert(StructureExtremes {
                    w_max_abs: 0.0,
                    wddot_max_abs: 0.0,
                });
                m.w_max_abs = m.w_max_abs.max(s.w_max_abs);
                m.wddot_max_abs = m.wddot_max_abs.max(s.wddot_max_abs);
            }
        }
    }
    let t = period_of(sys, "an orbit's extremes")?;
    let k = sys.surfaces();
    let mut e = Ext {
        sys,
        groups: vec![Extremes::EMPTY; k],
        piece: vec![Extremes::EMPTY; k],
        structure: None,
    };
    let mut prop = Propagator::new(sys.clone(), tau0, x)?;
    prop.advance(tau0 + f64::from(n) * t, &mut e, None)?;
    Ok((e.groups, e.structure))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::watch::Unwatched;
    use crate::models::jumper_floor::JumperFloor;
    use crate::models::jumper_floor::model::Params;

    #[test]
    fn eigenvalues_are_sorted_by_modulus() {
        let m = DMatrix::from_row_slice(3, 3, &[0.0, -2.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.5]);
        let e = multipliers(&m);
        assert!((e[0] - Complex64::new(0.0, 2.0)).norm() < 1e-14, "{e:?}");
        assert!((e[1] - Complex64::new(0.0, -2.0)).norm() < 1e-14, "{e:?}");
        assert!((e[2] - Complex64::new(0.5, 0.0)).norm() < 1e-14, "{e:?}");
        // 2x2: a rotation by 60 degrees scaled by 2 (the pair 1 +- i sqrt 3), and a real pair.
        let s = 3f64.sqrt();
        let e = multipliers(&DMatrix::from_row_slice(2, 2, &[1.0, -s, s, 1.0]));
        assert!((e[0] - Complex64::new(1.0, s)).norm() < 1e-14, "{e:?}");
        let e = multipliers(&DMatrix::from_row_slice(2, 2, &[0.5, 1.0, 0.0, -3.0]));
        assert!((e[0] - Complex64::new(-3.0, 0.0)).norm() < 1e-14, "{e:?}");
        assert!((e[1] - Complex64::new(0.5, 0.0)).norm() < 1e-14, "{e:?}");
    }

    #[test]
    fn period_one_orbit_of_the_papers_model() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let o = find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-12, 50, &Unwatched).unwrap();
        assert!(o.residual <= 1e-12 || o.iterations > 0);
        assert_eq!(o.period, 1);
        let prod = o
            .multipliers
            .iter()
            .fold(Complex64::new(1.0, 0.0), |a, b| a * b);
        assert!((prod.re - o.log_det.exp()).abs() < 1e-12 && prod.im.abs() < 1e-12);
        // Liouville with the contact time: log det = -2 gamma t_contact.
        assert!((o.log_det + 0.2 * o.contact_time[0]).abs() < 1e-12);
        // A period-2 request converges onto it too (from a point on it).
        let o2 = find(&sys, 0.0, 2, &o.x, 1e-12, 50, &Unwatched).unwrap();
        assert_eq!((o2.requested, o2.period), (2, 1));
    }

    #[test]
    fn bad_requests_are_errors() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        assert!(matches!(
            find(&sys, 0.0, 0, &[-1.0, 0.0], 1e-12, 5, &Unwatched),
            Err(Error::Zero { .. })
        ));
        assert!(find(&sys, 0.0, 1, &[-1.0], 1e-12, 5, &Unwatched).is_err());
        assert!(find(&sys, 0.0, 1, &[f64::NAN, 0.0], 1e-12, 5, &Unwatched).is_err());
        match find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-300, 1, &Unwatched) {
            Err(Error::NoConvergence { iterations, .. }) => assert_eq!(iterations, 1),
            other => panic!("{other:?}"),
        }
        assert!(attractor_points(&sys, 0.0, 0, &Unwatched).is_err());
        assert!(attractor_points(&sys, 0.0, u32::MAX, &Unwatched).is_err());
    }
}
