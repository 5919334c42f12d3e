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
//! `(D(P^n) - I) dx = -F(x)` by LU, so it converges quadratically wherever `P^n` is smooth
//! (away from grazing). The Floquet multipliers are the eigenvalues `mu_i` of `D(P^n)` at the
//! orbit, and Liouville gives `prod_i mu_i = det D(P^n) = exp(integral of trace A_mode)`.
//!
//! This is the generic counterpart of the 2-D [`crate::orbit`], with the same acceptance at
//! the rounding floor of `P^n` and the same errors.

use crate::analysis::section::{Image, map_n};
use crate::error::{Error, Result, check};
use crate::orbit::{MINIMAL_PERIOD_TOL, at_rounding_floor, check_newton};
use crate::system::Hybrid;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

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

/// The eigenvalues of a real square matrix (nalgebra's real Schur form), largest modulus first
/// and, at equal modulus, larger imaginary part first.
pub fn multipliers(m: &DMatrix<f64>) -> Vec<Complex64> {
    let mut e: Vec<Complex64> = m.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
    e
}

/// Euclidean norm of a slice.
pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// The smallest divisor `k` of `n` with `|P^k(x) - x| <= MINIMAL_PERIOD_TOL (1 + |x|)` for a
/// point `x(tau0)` of a period-`n` orbit (`n` if no smaller divisor fits, or if a map fails).
pub fn minimal_period<S: Hybrid>(sys: &S, tau0: f64, x: &[f64], n: u32) -> u32 {
    let tol = MINIMAL_PERIOD_TOL * (1.0 + norm(x));
    (1..n)
        .filter(|k| n % k == 0)
        .find(|&k| {
            map_n(sys, tau0, x, k, false).is_ok_and(|img| {
                let d: Vec<f64> = img.x.iter().zip(x).map(|(a, b)| a - b).collect();
                norm(&d) <= tol
            })
        })
        .unwrap_or(n)
}

/// Newton shooting for a period-`n_periods` orbit of `sys` on the section `tau = tau0`, from
/// `guess`: iterates `x <- x + dx`, `(D(P^n)(x) - I) dx = -(P^n(x) - x)`, to
/// `|P^n(x) - x| <= tol` in at most `max_iter` steps, or to the rounding floor of `P^n` where
/// that lies above `tol` (a step below `1e-11 (1 + |x|)` with a residual below `1e-9`, as in
/// [`crate::orbit::find`]).
///
/// Fails with [`Error::SingularNewton`] where `D(P^n) - I` is singular or the step is not
/// finite (`det` is `det(D(P^n) - I)` there), with [`Error::NoConvergence`] where the
/// iterations run out, and with [`Error::Zero`] / [`Error::InvalidParameter`] for a zero
/// period, bad settings, or a guess of the wrong dimension or not finite.
pub fn find<S: Hybrid>(
    sys: &S,
    tau0: f64,
    n_periods: u32,
    guess: &[f64],
    tol: f64,
    max_iter: u32,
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
    let (mut last, mut made) = (f64::INFINITY, 0);
    let mut last_step = f64::INFINITY;
    for it in 0..=max_iter {
        made = it;
        let img = map_n(sys, tau0, &x, n_periods, true)?;
        let f: Vec<f64> = img.x.iter().zip(&x).map(|(a, b)| a - b).collect();
        let residual = norm(&f);
        if residual.is_finite() {
            last = residual;
        }
        if residual <= tol || at_rounding_floor(residual, last_step, 1.0 + norm(&x)) {
            return Ok(orbit_from(sys, tau0, n_periods, x, img, residual, it));
        }
        if !residual.is_finite() {
            break;
        }
        let jac = img.jacobian.expect("map_n carries the Jacobian when asked");
        let a = jac - DMatrix::<f64>::identity(d, d);
        let det = a.determinant();
        let lu = a.lu();
        let rhs = -DVector::from_vec(f);
        let dx = lu.solve(&rhs);
        let Some(dx) =
            dx.filter(|v| det != 0.0 && det.is_finite() && v.iter().all(|c| c.is_finite()))
        else {
            return Err(Error::SingularNewton {
                iteration: it,
                det,
                residual,
            });
        };
        for (xi, di) in x.iter_mut().zip(dx.iter()) {
            *xi += di;
        }
        last_step = dx.norm();
    }
    Err(Error::NoConvergence {
        iterations: made,
        residual: last,
    })
}

/// The orbit record at a converged point.
pub(crate) fn orbit_from<S: Hybrid>(
    sys: &S,
    tau0: f64,
    n: u32,
    x: Vec<f64>,
    img: Image,
    residual: f64,
    iterations: u32,
) -> Orbit {
    let jacobian = img.jacobian.expect("map_n carries the Jacobian when asked");
    Orbit {
        period: minimal_period(sys, tau0, &x, n),
        multipliers: multipliers(&jacobian),
        x,
        tau0,
        requested: n,
        jacobian,
        log_det: img.log_det,
        residual,
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;
    use crate::models::jumper_floor::JumperFloor;

    #[test]
    fn eigenvalues_are_sorted_by_modulus() {
        let m = DMatrix::from_row_slice(3, 3, &[0.0, -2.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.5]);
        let e = multipliers(&m);
        assert!((e[0] - Complex64::new(0.0, 2.0)).norm() < 1e-14, "{e:?}");
        assert!((e[1] - Complex64::new(0.0, -2.0)).norm() < 1e-14, "{e:?}");
        assert!((e[2] - Complex64::new(0.5, 0.0)).norm() < 1e-14, "{e:?}");
    }

    #[test]
    fn period_one_orbit_of_the_papers_model() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let o = find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-12, 50).unwrap();
        assert!(o.residual <= 1e-12 || o.iterations > 0);
        assert_eq!(o.period, 1);
        let prod = o
            .multipliers
            .iter()
            .fold(Complex64::new(1.0, 0.0), |a, b| a * b);
        assert!((prod.re - o.log_det.exp()).abs() < 1e-12 && prod.im.abs() < 1e-12);
        // A period-2 request converges onto it too (from a point on it).
        let o2 = find(&sys, 0.0, 2, &o.x, 1e-12, 50).unwrap();
        assert_eq!((o2.requested, o2.period), (2, 1));
    }

    #[test]
    fn bad_requests_are_errors() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        assert!(matches!(
            find(&sys, 0.0, 0, &[-1.0, 0.0], 1e-12, 5),
            Err(Error::Zero { .. })
        ));
        assert!(find(&sys, 0.0, 1, &[-1.0], 1e-12, 5).is_err());
        assert!(find(&sys, 0.0, 1, &[f64::NAN, 0.0], 1e-12, 5).is_err());
        match find(&sys, 0.0, 1, &[-1.0, 0.0], 1e-300, 1) {
            Err(Error::NoConvergence { iterations, .. }) => assert_eq!(iterations, 1),
            other => panic!("{other:?}"),
        }
    }
}
