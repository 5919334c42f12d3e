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

/// Liouville's closed form of a model's trace, from one flow of each simple mode: the trace
/// `tr A_0` of the all-flight mode and, for each surface `k`, the change `tr A_{k} - tr A_0` its
/// contact adds. Where contacts add their damping terms independently (both models:
/// `tr A_C = tr A_0 + sum_{k in C} (tr A_{k} - tr A_0)`; the paper's model `tr A = -2 gamma` in
/// contact and 0 in flight), the integral of `tr A_mode` over a time `t` with `t_k` in contact
/// on surface `k` is `tr A_0 t + sum_k (tr A_{k} - tr A_0) t_k` ([`Liouville::integral`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Liouville {
    /// `tr A_0`, the all-flight mode's trace.
    pub flight: f64,
    /// `tr A_{k} - tr A_0` per surface `k`.
    pub contact: Vec<f64>,
}

impl Liouville {
    /// The traces of `sys`'s all-flight mode and of each single-contact mode (flows from the
    /// model's rest state at `tau = 0`).
    pub fn of<S: Hybrid>(sys: &S) -> Result<Liouville> {
        let x = sys.rest_state();
        let flight = sys.flow(&S::Contact::default(), 0.0, &x)?.trace();
        let contact = (0..sys.surfaces())
            .map(|k| {
                let mut c = S::Contact::default();
                c.insert(k);
                Ok(sys.flow(&c, 0.0, &x)?.trace() - flight)
            })
            .collect::<Result<Vec<f64>>>()?;
        Ok(Liouville { flight, contact })
    }

    /// The traces of a crowd on several structural modes (docs/model.md, "Several structural
    /// modes"), in closed form: all flight `tr A_0 = -sum_j 2 zeta_j beta_j` (the modes' own
    /// damping), and person `k` in contact adds its leg's damping through the coupled
    /// equations, `tr A_{k} - tr A_0 = -2 gamma_k r_k (1 + sum_j mu_kj phi_kj^2)` (the
    /// `z_k'` row's own coefficient, `-2 gamma_k r_k`, and its part of each `w_j''`,
    /// `-2 gamma_k r_k mu_kj phi_kj^2` through `z_k'' = ... - sum_j phi_kj w_j''`). People in
    /// contact add up: `A`'s diagonal is a sum of the people's terms.
    pub fn of_crowd(sys: &crate::series::CrowdSystem) -> Liouville {
        let flight = -sys.modes.iter().map(|m| 2.0 * m.zeta * m.beta).sum::<f64>();
        let contact = sys
            .people
            .iter()
            .map(|p| {
                let q: f64 =
                    p.mu.iter()
                        .zip(&p.phi)
                        .map(|(mu, phi)| mu * phi * phi)
                        .sum();
                -2.0 * p.gamma * p.r * (1.0 + q)
            })
            .collect();
        Liouville { flight, contact }
    }

    /// `integral of tr A_mode = tr A_0 t + sum_k (tr A_{k} - tr A_0) t_k` over a time `t`
    /// with `contact[k] = t_k` in contact on surface `k` (as a rate where `t = 1` and the `t_k`
    /// are contact fractions).
    pub fn integral(&self, t: f64, contact: &[f64]) -> f64 {
        self.contact
            .iter()
            .zip(contact)
            .fold(self.flight * t, |acc, (d, tk)| acc + d * tk)
    }
}

/// The SI view of a model's time and state, where it has one (a scenario's): seconds of a
/// time in `tau`, and the SI value and unit of state component `i`.
pub struct SiState<'a> {
    /// Seconds of a time in `tau`.
    pub seconds: &'a dyn Fn(f64) -> f64,
    /// The SI value and unit of state component `i` at value `v`.
    pub state: &'a dyn Fn(usize, f64) -> (f64, &'static str),
}

/// What a report says of its model beyond the model itself: the scenario file it came from,
/// its parameters `P`, and its SI view, where there are any.
#[derive(Clone, Copy)]
pub struct Context<'a, P> {
    /// The scenario file.
    pub scenario: Option<&'a str>,
    /// The model's parameters.
    pub params: Option<P>,
    /// The SI view.
    pub si: Option<&'a SiState<'a>>,
}

/// A quantity of each switching surface (group), in the JSON as a list; a model of one person
/// and nothing else (state `z, z'`, one surface: the paper's) has no groups, and gives the one
/// number.
#[derive(Debug, Clone, PartialEq)]
pub struct PerGroup {
    /// The values, surface by surface.
    pub values: Vec<f64>,
    /// The model has no groups: one surface and a 2-D state.
    pub single: bool,
}

impl PerGroup {
    /// `values` of `sys`'s surfaces.
    pub fn of<S: Hybrid>(sys: &S, values: Vec<f64>) -> PerGroup {
        PerGroup {
            values,
            single: sys.surfaces() == 1 && sys.dim() == 2,
        }
    }

    /// The values as text: `{:.12}` each, `, `-separated.
    pub fn text(&self) -> String {
        self.values
            .iter()
            .map(|v| format!("{v:.12}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl Serialize for PerGroup {
    fn serialize<Z: serde::Serializer>(&self, s: Z) -> std::result::Result<Z::Ok, Z::Error> {
        match (self.single, &self.values[..]) {
            (true, [v]) => s.serialize_f64(*v),
            _ => self.values.serialize(s),
        }
    }
}

/// A periodic orbit as the CLI's `orbit --json` and the Python package report it for every
/// model (docs/conventions.md, `orbit`): the point, the multipliers, the contact/flight
/// sequence, the contact times and exact extremes per group, `log det DP^n` against Liouville's
/// closed form, and Newton's residuals.
#[derive(Debug, Clone, Serialize)]
pub struct Report<P> {
    /// The scenario file the model came from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The model's name ([`Hybrid::name`]).
    pub model: &'static str,
    /// The model's parameters `P`, where given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub params: Option<P>,
    /// The period `n` asked for.
    pub period: u32,
    /// The minimal period ([`Orbit::period`]).
    pub minimal_period: u32,
    /// `minimal_period T` in seconds, where the model has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    /// The names of the state's components.
    pub state_names: Vec<String>,
    /// The orbit's point `x(tau0)`.
    pub x: Vec<f64>,
    /// The point in SI (mm, m/s), where the model has an SI view.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x_si: Option<Vec<f64>>,
    /// The units of `x_si`.
    #[serde(skip)]
    pub x_si_units: Vec<&'static str>,
    /// The Floquet multipliers `mu_i`, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// `max_i |mu_i|`.
    pub spectral_radius: f64,
    /// `max_i |mu_i| < 1`.
    pub stable: bool,
    /// The contact/flight sequence of each forcing period
    /// ([`crate::analysis::continuation::sequence_text`]).
    pub sequence: Vec<String>,
    /// The time `t_k` each group spends in contact over the `n` periods.
    pub contact_time: PerGroup,
    /// Each group's most compressive force `f_min` along the orbit (exact: [`extremes`]).
    pub f_min: PerGroup,
    /// Each group's largest `z` along the orbit (exact: [`extremes`]).
    pub z_max: PerGroup,
    /// `det D(P^n)` from the Jacobian.
    #[serde(skip)]
    pub det: f64,
    /// `ln det D(P^n)` from the Jacobian.
    pub log_det: f64,
    /// Liouville's closed form `integral of tr A_mode = tr A_0 n T + sum_k (tr A_{k} - tr A_0)
    /// t_k` ([`Liouville`]; the paper's model `-2 gamma t_contact`).
    pub log_det_expected: f64,
    /// Newton iterations made.
    pub iterations: u32,
    /// The residual `|P^n(x) - x|` of every iterate.
    pub residuals: Vec<f64>,
    /// Warnings (the start of Newton's).
    pub warnings: Vec<String>,
}

impl Orbit {
    /// The orbit's report for the model `sys` it was found on, with the residuals of Newton's
    /// iterates ([`find_traced`]), the warnings of its start and the report's `context`. Adds
    /// the sequence ([`mode_sequence`]) and the exact extremes ([`extremes`]), each from one
    /// propagation of the `n` periods.
    pub fn report<S: Hybrid, P>(
        &self,
        sys: &S,
        residuals: Vec<f64>,
        warnings: Vec<String>,
        context: Context<P>,
    ) -> Result<Report<P>> {
        let n = self.requested;
        let surfaces = sys.surfaces();
        let sequence = mode_sequence(sys, self.tau0, &self.x, n)?
            .iter()
            .map(|p| {
                crate::analysis::continuation::sequence_text(std::slice::from_ref(p), surfaces)
            })
            .collect();
        let (groups, _) = extremes(sys, self.tau0, &self.x, n)?;
        let t = period_of(sys, "a periodic orbit")?;
        let det = self.jacobian.determinant();
        let si = context.si;
        let (x_si, x_si_units) = match si {
            Some(si) => {
                let (v, u) = self
                    .x
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| (si.state)(i, v))
                    .unzip();
                (Some(v), u)
            }
            None => (None, Vec::new()),
        };
        let liouville = Liouville::of(sys)?;
        Ok(Report {
            scenario: context.scenario.map(str::to_string),
            model: sys.name(),
            params: context.params,
            period: n,
            minimal_period: self.period,
            period_s: si.map(|si| (si.seconds)(t * f64::from(self.period))),
            state_names: sys.state_names(),
            x: self.x.clone(),
            x_si,
            x_si_units,
            multipliers: Multiplier::all(&self.multipliers),
            spectral_radius: self.spectral_radius(),
            stable: self.stable(),
            sequence,
            contact_time: PerGroup::of(sys, self.contact_time.clone()),
            f_min: PerGroup::of(sys, groups.iter().map(|e| e.f_min).collect()),
            z_max: PerGroup::of(sys, groups.iter().map(|e| e.z_max).collect()),
            det,
            log_det: det.ln(),
            log_det_expected: liouville.integral(f64::from(n) * t, &self.contact_time),
            iterations: self.iterations,
            residuals,
            warnings,
        })
    }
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

    #[test]
    fn liouville_of_the_papers_model_is_minus_two_gamma_in_contact() {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let l = Liouville::of(&sys).unwrap();
        assert_eq!(l.flight, 0.0);
        assert_eq!(l.contact, vec![-2.0 * 0.1]);
        // The integral is the paper's closed form to the bit.
        let t = 3.4373995909607835;
        assert_eq!(l.integral(7.0, &[t]), -2.0 * 0.1 * t);
    }

    #[test]
    fn liouville_is_additive_over_the_coupled_models_contacts() {
        use crate::engine::system::ModeFlow;
        use crate::models::jumper_structure::{JumperStructure, demo_crowd};
        // Three groups: every one of the eight contact sets against the additive form, the
        // trace of each mode's own matrix (independent of the single-contact ones for the
        // sets of two and three groups).
        let sys = JumperStructure::new(demo_crowd(3, 1.5)).unwrap();
        let l = Liouville::of(&sys).unwrap();
        let x = sys.rest_state();
        for bits in 0u64..8 {
            let mut c = <JumperStructure as Hybrid>::Contact::default();
            let mut fractions = [0.0; 3];
            for (k, f) in fractions.iter_mut().enumerate() {
                if bits >> k & 1 == 1 {
                    c.insert(k);
                    *f = 1.0;
                }
            }
            let trace = sys.flow(&c, 0.0, &x).unwrap().trace();
            let want = l.integral(1.0, &fractions);
            assert!(
                (trace - want).abs() <= 1e-13 * trace.abs().max(1.0),
                "{bits:03b}: {trace} vs {want}"
            );
        }
    }

    #[test]
    fn the_report_of_the_papers_orbit_has_its_closed_forms_and_extremes() {
        let p = Params::new(0.1, 0.9, 1.8).unwrap();
        let sys = JumperFloor::new(p).unwrap();
        let mut trace = Vec::new();
        let o = find_traced(
            &sys,
            0.0,
            2,
            &[-1.5, 3.0],
            1e-12,
            50,
            &mut trace,
            &Unwatched,
        )
        .unwrap();
        let context = Context::<()> {
            scenario: None,
            params: None,
            si: None,
        };
        let r = o.report(&sys, trace.clone(), Vec::new(), context).unwrap();
        // Liouville: the paper's -2 gamma t_contact to the bit, and the Jacobian's determinant.
        assert_eq!(r.log_det_expected, -2.0 * 0.1 * o.contact_time[0]);
        assert!((r.log_det - r.log_det_expected).abs() < 1e-12);
        // The product of the multipliers is the determinant.
        let prod = o
            .multipliers
            .iter()
            .fold(Complex64::new(1.0, 0.0), |a, b| a * b);
        assert!((prod.re - r.det).abs() < 1e-13 && prod.im.abs() < 1e-13);
        assert_eq!(r.sequence, vec!["CFC", "CFC"]);
        assert_eq!(r.residuals, trace);
        assert_eq!(r.residuals.len() as u32, r.iterations + 1);
        // The extremes of the paper's record (one surface) and a dense sample of the orbit:
        // the exact f_min lies at or below every sampled force, within the sample's spacing.
        let e = crate::models::jumper_floor::orbit::extremes(p, [o.x[0], o.x[1]], 2).unwrap();
        assert_eq!((r.f_min.values[0], r.z_max.values[0]), (e.f_min, e.z_max));
        let t = sys.period().unwrap();
        let mut prop = Propagator::new(sys, 0.0, &o.x).unwrap();
        let (mut f_lo, mut z_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 1..=20_000 {
            prop.advance(f64::from(i) * 2.0 * t / 20_000.0, &mut (), None)
                .unwrap();
            let x = prop.x();
            f_lo = f_lo.min(sys.h(0, f64::from(i) * 2.0 * t / 20_000.0, x).min(0.0));
            z_hi = z_hi.max(x[0]);
        }
        assert!(
            r.f_min.values[0] <= f_lo && f_lo - r.f_min.values[0] < 1e-4,
            "{f_lo}"
        );
        assert!(
            r.z_max.values[0] >= z_hi && r.z_max.values[0] - z_hi < 1e-4,
            "{z_hi}"
        );
        // JSON: the paper's model has no groups, so one number each.
        let v = serde_json::to_value(&r).unwrap();
        assert!(v["contact_time"].is_f64() && v["f_min"].is_f64(), "{v}");
        assert!(v.get("params").is_none() && v.get("x_si").is_none());
    }

    #[test]
    fn the_report_of_a_coupled_orbit_gives_each_group() {
        use crate::models::jumper_structure::{JumperStructure, demo_crowd};
        let sys = JumperStructure::new(demo_crowd(2, 1.5)).unwrap();
        let start = attractor_points(&sys, 0.0, 1, &Unwatched).unwrap()[0].to_vec();
        let mut trace = Vec::new();
        let o = find_traced(&sys, 0.0, 1, &start, 1e-12, 50, &mut trace, &Unwatched).unwrap();
        let seconds = |t: f64| t / 2.0;
        let state = |i: usize, v: f64| (10.0 * v + i as f64, "u");
        let si = SiState {
            seconds: &seconds,
            state: &state,
        };
        let context = Context {
            scenario: Some("s.toml"),
            params: Some(1),
            si: Some(&si),
        };
        let r = o.report(&sys, trace, Vec::new(), context).unwrap();
        let t = sys.period().unwrap();
        assert_eq!(r.period_s, Some(t * f64::from(o.period) / 2.0));
        assert_eq!(r.x_si.as_ref().unwrap()[1], 10.0 * o.x[1] + 1.0);
        // Liouville: the closed form from the contact times against the Jacobian.
        assert!(
            (r.log_det - r.log_det_expected).abs() < 1e-9,
            "{} {}",
            r.log_det,
            r.log_det_expected
        );
        assert!((r.log_det_expected - o.log_det).abs() < 1e-12);
        assert_eq!(r.sequence.len(), 1);
        assert_eq!(r.sequence[0].split('/').count(), 2, "{:?}", r.sequence);
        let v = serde_json::to_value(&r).unwrap();
        for key in ["contact_time", "f_min", "z_max"] {
            assert_eq!(v[key].as_array().map(Vec::len), Some(2), "{key}: {v}");
        }
        assert_eq!(
            (v["scenario"].as_str(), v["params"].as_i64()),
            (Some("s.toml"), Some(1))
        );
    }
}
