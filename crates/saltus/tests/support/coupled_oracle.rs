//! Independent oracles for the coupled model (docs/model.md, "A structure that responds"): groups
//! of jumpers on one structural mode.
//!
//! Only the parameter struct [`CoupledParams`] is taken from saltus. Everything numeric here
//! (complex arithmetic, Gaussian elimination, polynomial interpolation, root finding, RK4) is
//! written again by hand, so that a test comparing saltus against these functions compares
//! two separate derivations of the same equations.
//!
//! # Conventions (the same as docs/model.md and `jumper_structure.rs`)
//!
//! Non-dimensional time `tau = omega t` (`omega` of group 1), lengths in `y_s = g / omega^2`.
//! The state is `x = (z_1, z_1', ..., z_K, z_K', w, w')`, dimension `2K + 2`, with
//! `z_k = u_k - phi_k w` the leg's compression coordinate and `w` the structure's modal
//! displacement (upward positive). Primes are `d/dtau`.
//!
//! ```text
//! h_k  = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)
//! f_k  = h_k in contact, 0 in flight      (a mode is held fixed here: no clipping, no switching)
//! u_k'' = -1 - f_k
//! w'' + 2 zeta beta w' + beta^2 w = sum_k mu_k phi_k f_k + p(tau)
//! a_k(tau) = sum_n A_kn cos(n Omega tau + psi_kn),  p(tau) = sum_n P_n cos(n Omega tau + chi_n)
//! ```
//!
//! # The everyone-in-contact system as a second-order system
//!
//! In `q = (u_1, ..., u_K, w)` (`N = K + 1`), with every group in contact:
//!
//! ```text
//! u_k'' + 2 gamma_k r_k (u_k' - phi_k w') + r_k^2 (u_k - phi_k w) = -1 - a_k(tau)
//! w'' + (2 zeta beta + sum_k 2 mu_k phi_k^2 gamma_k r_k) w' - sum_k 2 mu_k phi_k gamma_k r_k u_k'
//!     + (beta^2 + sum_k mu_k phi_k^2 r_k^2) w - sum_k mu_k phi_k r_k^2 u_k
//!     = sum_k mu_k phi_k a_k(tau) + p(tau)
//! ```
//!
//! i.e. `M q'' + C q' + K q = F(tau)` with `M = I`. `F = f0 + sum_n Re(F_n e^{i n Omega tau})`:
//! `f0 = (-1, ..., -1, 0)`; an actuator harmonic `A cos(n Omega tau + psi)` of group `k` adds
//! `-A e^{i psi}` to row `k` and `mu_k phi_k A e^{i psi}` to row `w`; a shaker harmonic adds
//! `P e^{i chi}` to row `w`.

#![allow(dead_code)]

use saltus::models::jumper_structure::{CoupledParams, Harmonic};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A complex number, written out so that nothing here depends on a complex-number crate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cx {
    pub re: f64,
    pub im: f64,
}

impl Cx {
    pub const ZERO: Cx = Cx { re: 0.0, im: 0.0 };
    pub const ONE: Cx = Cx { re: 1.0, im: 0.0 };

    pub fn new(re: f64, im: f64) -> Cx {
        Cx { re, im }
    }

    /// `r e^{i theta}`.
    pub fn polar(r: f64, theta: f64) -> Cx {
        Cx::new(r * theta.cos(), r * theta.sin())
    }

    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    pub fn conj(self) -> Cx {
        Cx::new(self.re, -self.im)
    }

    pub fn scale(self, s: f64) -> Cx {
        Cx::new(self.re * s, self.im * s)
    }

    pub fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
}

impl Add for Cx {
    type Output = Cx;
    fn add(self, o: Cx) -> Cx {
        Cx::new(self.re + o.re, self.im + o.im)
    }
}

impl Sub for Cx {
    type Output = Cx;
    fn sub(self, o: Cx) -> Cx {
        Cx::new(self.re - o.re, self.im - o.im)
    }
}

impl Mul for Cx {
    type Output = Cx;
    fn mul(self, o: Cx) -> Cx {
        Cx::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl Div for Cx {
    type Output = Cx;
    /// Smith's algorithm, to avoid overflow in `|o|^2`.
    fn div(self, o: Cx) -> Cx {
        if o.re.abs() >= o.im.abs() {
            let t = o.im / o.re;
            let d = o.re + o.im * t;
            Cx::new((self.re + self.im * t) / d, (self.im - self.re * t) / d)
        } else {
            let t = o.re / o.im;
            let d = o.re * t + o.im;
            Cx::new((self.re * t + self.im) / d, (self.im * t - self.re) / d)
        }
    }
}

impl Neg for Cx {
    type Output = Cx;
    fn neg(self) -> Cx {
        Cx::new(-self.re, -self.im)
    }
}

/// Solves `A x = b` by Gaussian elimination with partial pivoting (by modulus). Panics if
/// the matrix is exactly singular (e.g. an undamped system forced at its natural frequency).
pub fn complex_solve(mut a: Vec<Vec<Cx>>, mut b: Vec<Cx>) -> Vec<Cx> {
    let n = b.len();
    assert!(a.len() == n && a.iter().all(|r| r.len() == n));
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        assert!(
            a[piv][col].abs() > 0.0,
            "complex_solve: singular matrix (column {col})"
        );
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let factor = a[row][col] / a[col][col];
            if factor == Cx::ZERO {
                continue;
            }
            let pivot_row = a[col].clone();
            for (x, &pv) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *x = *x - factor * pv;
            }
            let t = b[col];
            b[row] = b[row] - factor * t;
        }
    }
    let mut x = vec![Cx::ZERO; n];
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s = s - a[i][j] * x[j];
        }
        x[i] = s / a[i][i];
    }
    x
}

/// `det A` by Gaussian elimination with partial pivoting.
pub fn complex_det(mut a: Vec<Vec<Cx>>) -> Cx {
    let n = a.len();
    let mut det = Cx::ONE;
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        if a[piv][col].abs() == 0.0 {
            return Cx::ZERO;
        }
        if piv != col {
            a.swap(col, piv);
            det = -det;
        }
        det = det * a[col][col];
        for row in col + 1..n {
            let factor = a[row][col] / a[col][col];
            let pivot_row = a[col].clone();
            for (x, &pv) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *x = *x - factor * pv;
            }
        }
    }
    det
}

/// `sum_h amplitude cos(n Omega tau + phase)`.
pub fn harmonic_sum(hs: &[Harmonic], big_omega: f64, tau: f64) -> f64 {
    hs.iter()
        .map(|h| h.amplitude * (h.n as f64 * big_omega * tau + h.phase).cos())
        .sum()
}

/// The actuator `a_k(tau)` of group `k`, in body weights.
pub fn actuator(p: &CoupledParams, k: usize, tau: f64) -> f64 {
    harmonic_sum(&p.groups[k].actuator, p.omega, tau)
}

/// The shaker `p(tau)`, in units of `M g`.
pub fn shaker(p: &CoupledParams, tau: f64) -> f64 {
    harmonic_sum(&p.shaker, p.omega, tau)
}

/// The damping and stiffness matrices `(C, K)` (`N x N`, `N = K + 1`, `M = I`) of the
/// everyone-in-contact system in `q = (u_1, ..., u_K, w)`; see the module docs.
pub fn contact_matrices(p: &CoupledParams) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let kk = p.groups.len();
    let n = kk + 1;
    let (beta, zeta) = (p.structure.beta, p.structure.zeta);
    let mut c = vec![vec![0.0; n]; n];
    let mut s = vec![vec![0.0; n]; n];
    c[kk][kk] = 2.0 * zeta * beta;
    s[kk][kk] = beta * beta;
    for (k, g) in p.groups.iter().enumerate() {
        let damper = 2.0 * g.gamma * g.r;
        let spring = g.r * g.r;
        // Person's row: u_k'' + damper (u_k' - phi w') + spring (u_k - phi w) = ...
        c[k][k] += damper;
        c[k][kk] -= damper * g.phi;
        s[k][k] += spring;
        s[k][kk] -= spring * g.phi;
        // Structure's row: ... = sum mu phi h_k, h_k's z-part moved to the left.
        c[kk][k] -= g.mu * g.phi * damper;
        c[kk][kk] += g.mu * g.phi * g.phi * damper;
        s[kk][k] -= g.mu * g.phi * spring;
        s[kk][kk] += g.mu * g.phi * g.phi * spring;
    }
    (c, s)
}

/// The complex forcing vectors `F_n` of every harmonic number `n` present, sorted by `n`.
fn harmonic_forcings(p: &CoupledParams) -> Vec<(u32, Vec<Cx>)> {
    let kk = p.groups.len();
    let mut out: Vec<(u32, Vec<Cx>)> = Vec::new();
    let slot = |n: u32, out: &mut Vec<(u32, Vec<Cx>)>| -> usize {
        match out.iter().position(|(m, _)| *m == n) {
            Some(i) => i,
            None => {
                out.push((n, vec![Cx::ZERO; kk + 1]));
                out.len() - 1
            }
        }
    };
    for (k, g) in p.groups.iter().enumerate() {
        for h in &g.actuator {
            let i = slot(h.n, &mut out);
            let amp = Cx::polar(h.amplitude, h.phase);
            out[i].1[k] = out[i].1[k] - amp;
            out[i].1[kk] = out[i].1[kk] + amp.scale(g.mu * g.phi);
        }
    }
    for h in &p.shaker {
        let i = slot(h.n, &mut out);
        out[i].1[kk] = out[i].1[kk] + Cx::polar(h.amplitude, h.phase);
    }
    out.sort_by_key(|(n, _)| *n);
    out
}

/// `(-nu^2 I + i nu C + K) Q = F` for the forcing frequency `nu`.
fn frequency_response(c: &[Vec<f64>], s: &[Vec<f64>], nu: f64, f: &[Cx]) -> Vec<Cx> {
    let n = f.len();
    let a: Vec<Vec<Cx>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let m = if i == j { 1.0 } else { 0.0 };
                    Cx::new(s[i][j] - nu * nu * m, nu * c[i][j])
                })
                .collect()
        })
        .collect();
    complex_solve(a, f.to_vec())
}

/// The steady response `(q(tau), q'(tau))` of the everyone-in-contact system in
/// `q = (u_1, ..., u_K, w)`.
pub fn all_contact_steady_q(p: &CoupledParams, tau: f64) -> (Vec<f64>, Vec<f64>) {
    let kk = p.groups.len();
    let (c, s) = contact_matrices(p);
    let mut f0 = vec![Cx::new(-1.0, 0.0); kk + 1];
    f0[kk] = Cx::ZERO;
    let q0 = frequency_response(&c, &s, 0.0, &f0);
    let mut q: Vec<f64> = q0.iter().map(|v| v.re).collect();
    let mut qd = vec![0.0; kk + 1];
    for (n, f) in harmonic_forcings(p) {
        let nu = n as f64 * p.omega;
        let qn = frequency_response(&c, &s, nu, &f);
        let e = Cx::polar(1.0, nu * tau);
        for i in 0..=kk {
            let v = qn[i] * e;
            q[i] += v.re;
            qd[i] += (Cx::new(0.0, nu) * v).re;
        }
    }
    (q, qd)
}

/// The steady (periodic) state at `tau` of the system with every group in contact for all
/// time: the static part plus the complex frequency response of each harmonic, solved by
/// Gaussian elimination. Returns `x = (z_1, z_1', ..., z_K, z_K', w, w')` with
/// `z_k = u_k - phi_k w`. Panics if some `-(n Omega)^2 I + i n Omega C + K` is singular.
pub fn all_contact_steady(p: &CoupledParams, tau: f64) -> Vec<f64> {
    let kk = p.groups.len();
    let (q, qd) = all_contact_steady_q(p, tau);
    let mut x = Vec::with_capacity(2 * kk + 2);
    for (k, g) in p.groups.iter().enumerate() {
        x.push(q[k] - g.phi * q[kk]);
        x.push(qd[k] - g.phi * qd[kk]);
    }
    x.push(q[kk]);
    x.push(qd[kk]);
    x
}

/// `Q(lambda) = lambda^2 I + lambda C + K`.
fn quadratic_matrix(c: &[Vec<f64>], s: &[Vec<f64>], lambda: Cx) -> Vec<Vec<Cx>> {
    let n = c.len();
    let l2 = lambda * lambda;
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let m = if i == j { l2 } else { Cx::ZERO };
                    m + lambda.scale(c[i][j]) + Cx::new(s[i][j], 0.0)
                })
                .collect()
        })
        .collect()
}

/// The characteristic polynomial `det(lambda^2 I + lambda C + K)` of the everyone-in-contact
/// system, coefficients in ascending powers (degree `2N`, monic), found by evaluating the
/// determinant at `2N + 1` points `rho e^{2 pi i j / (2N + 1)}` and inverting the discrete
/// Fourier transform (exact interpolation of a polynomial of that degree). `rho` is the
/// geometric mean of the roots' moduli, `|det K|^{1 / 2N}`.
pub fn characteristic_polynomial(p: &CoupledParams) -> Vec<f64> {
    let (c, s) = contact_matrices(p);
    let n = c.len();
    let deg = 2 * n;
    let m = deg + 1;
    let det_k = complex_det(
        s.iter()
            .map(|r| r.iter().map(|&v| Cx::new(v, 0.0)).collect())
            .collect(),
    )
    .re;
    let mut rho = det_k.abs().powf(1.0 / deg as f64);
    if !(rho.is_finite() && rho > 0.0) {
        rho = 1.0;
    }
    let tau = 2.0 * std::f64::consts::PI / m as f64;
    let values: Vec<Cx> = (0..m)
        .map(|j| complex_det(quadratic_matrix(&c, &s, Cx::polar(rho, tau * j as f64))))
        .collect();
    let mut coeffs: Vec<f64> = (0..m)
        .map(|k| {
            let mut acc = Cx::ZERO;
            for (j, v) in values.iter().enumerate() {
                // e^{-2 pi i j k / m}, with j k reduced mod m for an accurate angle.
                acc = acc + *v * Cx::polar(1.0, -tau * ((j * k) % m) as f64);
            }
            acc.re / (m as f64 * rho.powi(k as i32))
        })
        .collect();
    coeffs[0] = det_k;
    coeffs[deg] = 1.0;
    coeffs
}

/// `(p(z), p'(z))` by Horner's rule, `coeffs` ascending.
fn horner(coeffs: &[f64], z: Cx) -> (Cx, Cx) {
    let mut v = Cx::ZERO;
    let mut d = Cx::ZERO;
    for &a in coeffs.iter().rev() {
        d = d * z + v;
        v = v * z + Cx::new(a, 0.0);
    }
    (v, d)
}

/// All roots of a real polynomial (ascending coefficients, non-zero leading one) by the
/// Aberth-Ehrlich simultaneous iteration.
pub fn aberth_roots(coeffs: &[f64]) -> Vec<Cx> {
    let deg = coeffs.len() - 1;
    let lead = coeffs[deg];
    let c: Vec<f64> = coeffs.iter().map(|a| a / lead).collect();
    let mut rho = c[0].abs().powf(1.0 / deg as f64);
    if !(rho.is_finite() && rho > 0.0) {
        rho = 1.0;
    }
    let mut z: Vec<Cx> = (0..deg)
        .map(|j| {
            let ang = 2.0 * std::f64::consts::PI * j as f64 / deg as f64 + 0.4;
            Cx::polar(rho * (1.0 + 0.1 * j as f64 / deg as f64), ang)
        })
        .collect();
    for _ in 0..1000 {
        let mut biggest = 0.0f64;
        for i in 0..deg {
            let (v, d) = horner(&c, z[i]);
            if v == Cx::ZERO {
                continue;
            }
            let ratio = v / d;
            let mut sum = Cx::ZERO;
            for j in 0..deg {
                if j != i {
                    sum = sum + Cx::ONE / (z[i] - z[j]);
                }
            }
            let step = ratio / (Cx::ONE - ratio * sum);
            if step.is_finite() {
                z[i] = z[i] - step;
                biggest = biggest.max(step.abs() / z[i].abs().max(1e-300));
            }
        }
        if biggest < 1e-15 {
            break;
        }
    }
    z
}

/// `d/dlambda ln det Q(lambda) = tr(Q^{-1} Q')` with `Q = lambda^2 I + lambda C + K`,
/// `Q' = 2 lambda I + C`: Gaussian elimination with partial pivoting of `[Q | Q']`, then back
/// substitution. `None` where `Q` is exactly singular (`lambda` is an eigenvalue).
fn log_derivative_of_det(c: &[Vec<f64>], s: &[Vec<f64>], lambda: Cx) -> Option<Cx> {
    let n = c.len();
    let q = quadratic_matrix(c, s, lambda);
    // Augmented rows [Q_i | Q'_i].
    let mut a: Vec<Vec<Cx>> = (0..n)
        .map(|i| {
            let mut row = q[i].clone();
            row.extend((0..n).map(|j| {
                let d = if i == j { lambda.scale(2.0) } else { Cx::ZERO };
                d + Cx::new(c[i][j], 0.0)
            }));
            row
        })
        .collect();
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        if a[piv][col].abs() == 0.0 {
            return None;
        }
        a.swap(col, piv);
        let pivot_row = a[col].clone();
        for row in a.iter_mut().skip(col + 1) {
            let factor = row[col] / pivot_row[col];
            for (x, &pv) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x = *x - factor * pv;
            }
        }
    }
    // X = Q^{-1} Q', column by column; only the diagonal X_jj is needed for the trace.
    let mut trace = Cx::ZERO;
    for j in 0..n {
        let mut x = vec![Cx::ZERO; n];
        for i in (0..n).rev() {
            let mut acc = a[i][n + j];
            for k in i + 1..n {
                acc = acc - a[i][k] * x[k];
            }
            x[i] = acc / a[i][i];
        }
        trace = trace + x[j];
    }
    Some(trace)
}

/// All `2N` eigenvalues `lambda` (as `(re, im)`) of the everyone-in-contact system,
/// `det(lambda^2 I + lambda C + K) = 0`. First the roots of [`characteristic_polynomial`] by
/// Aberth-Ehrlich; then, since the interpolated coefficients lose accuracy for many groups,
/// the same simultaneous Aberth-Ehrlich iteration continued on the determinant itself
/// (`p/p' = 1 / tr(Q^{-1} Q')`, evaluated by elimination, which is backward stable), whose
/// mutual repulsion keeps nearby roots apart. Unsorted.
pub fn quadratic_eigenvalues(p: &CoupledParams) -> Vec<(f64, f64)> {
    let (c, s) = contact_matrices(p);
    let mut z = aberth_roots(&characteristic_polynomial(p));
    let deg = z.len();
    for _ in 0..200 {
        let mut biggest = 0.0f64;
        for i in 0..deg {
            let Some(ld) = log_derivative_of_det(&c, &s, z[i]) else {
                continue;
            };
            let ratio = Cx::ONE / ld;
            let mut sum = Cx::ZERO;
            for j in 0..deg {
                if j != i {
                    sum = sum + Cx::ONE / (z[i] - z[j]);
                }
            }
            let step = ratio / (Cx::ONE - ratio * sum);
            if step.is_finite() {
                z[i] = z[i] - step;
                biggest = biggest.max(step.abs() / z[i].abs().max(1e-300));
            }
        }
        if biggest < 1e-14 {
            break;
        }
    }
    z.into_iter().map(|l| (l.re, l.im)).collect()
}

/// The natural frequencies (as ratios to `omega`: `|lambda|`) and damping ratios
/// (`-Re lambda / |lambda|`) of the everyone-in-contact linear system, one per eigenvalue in
/// the closed upper half plane: each complex pair is reported once (its `Im > 0` member);
/// an eigenvalue with `|Im lambda| <= 1e-7 |lambda|` counts as real (overdamped, or
/// critically damped where the root finder leaves a double root slightly split) and is
/// reported on its own, with damping ratio `+-1`. Sorted by frequency (then damping ratio).
/// For an underdamped system there are `K + 1` entries.
pub fn occupied_modes(p: &CoupledParams) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = quadratic_eigenvalues(p)
        .into_iter()
        .filter_map(|(re, im)| {
            let modulus = re.hypot(im);
            let real = im.abs() <= 1e-7 * modulus;
            if real || im > 0.0 {
                let m = if real { re.abs() } else { modulus };
                let damping = if m > 0.0 { -re / m } else { 0.0 };
                Some((m, damping))
            } else {
                None
            }
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    out
}

/// The empty structure's mode `(beta, zeta)`: frequency ratio and damping ratio.
pub fn empty_structure_mode(p: &CoupledParams) -> (f64, f64) {
    (p.structure.beta, p.structure.zeta)
}

/// The mechanical energy of docs/model.md, in units of `M g y_s` (`x` the state, see the module
/// docs; `tau` is unused and kept for symmetry with [`power`]):
///
/// ```text
/// E = sum_k mu_k (u_k'^2/2 + u_k) + w'^2/2 + beta^2 w^2/2 + sum_{k in contact} mu_k r_k^2 z_k^2/2
/// ```
///
/// with `u_k = z_k + phi_k w`, `u_k' = z_k' + phi_k w'`. `in_contact[k]` says whether group
/// `k`'s leg spring is loaded (its stored energy counts).
pub fn energy(p: &CoupledParams, _tau: f64, x: &[f64], in_contact: &[bool]) -> f64 {
    let kk = p.groups.len();
    assert_eq!(x.len(), 2 * kk + 2);
    assert_eq!(in_contact.len(), kk);
    let (w, wd) = (x[2 * kk], x[2 * kk + 1]);
    let mut e = 0.5 * wd * wd + 0.5 * p.structure.beta * p.structure.beta * w * w;
    for (k, g) in p.groups.iter().enumerate() {
        let (z, zd) = (x[2 * k], x[2 * k + 1]);
        let u = z + g.phi * w;
        let ud = zd + g.phi * wd;
        e += g.mu * (0.5 * ud * ud + u);
        if in_contact[k] {
            e += g.mu * 0.5 * g.r * g.r * z * z;
        }
    }
    e
}

/// `dE/dtau` within a phase (mode `in_contact` held fixed, `f_k = h_k` in contact without
/// clipping, `f_k = 0` in flight):
///
/// ```text
/// power = p(tau) w' - 2 zeta beta w'^2
///       + sum_{k in contact} ( -mu_k a_k(tau) z_k'  -  2 mu_k gamma_k r_k z_k'^2 )
/// ```
///
/// Derivation. Differentiate `E` (see [`energy`]):
///
/// ```text
/// dE/dtau = sum_k mu_k u_k' (u_k'' + 1) + w' (w'' + beta^2 w) + sum_{contact} mu_k r_k^2 z_k z_k'
/// ```
///
/// Substitute `u_k'' + 1 = -f_k` and `w'' + beta^2 w = -2 zeta beta w' + sum_k mu_k phi_k f_k + p`:
///
/// ```text
/// dE/dtau = -sum_k mu_k f_k (u_k' - phi_k w') - 2 zeta beta w'^2 + p w'
///           + sum_{contact} mu_k r_k^2 z_k z_k'
///         = -sum_k mu_k f_k z_k' - 2 zeta beta w'^2 + p w' + sum_{contact} mu_k r_k^2 z_k z_k'.
/// ```
///
/// In flight `f_k = 0` and group `k` contributes nothing. In contact
/// `f_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k`; the spring part `-mu_k r_k^2 z_k z_k'`
/// cancels the change of the stored leg energy, leaving the damper's loss
/// `-2 mu_k gamma_k r_k z_k'^2` and the actuator's power `-mu_k a_k z_k'`.
///
/// Sign of the actuator's power: `a_k < 0` is compressive, it pushes the person up and the
/// structure down; while the leg extends (`z_k' > 0`) such a push does positive work,
/// `-mu_k a_k z_k' > 0`. (The actuator's force acts on the person with `-mu_k a_k` and on the
/// structure with `+mu_k phi_k a_k`; their velocities are `u_k'` and `w'`, so its total power
/// is `-mu_k a_k (u_k' - phi_k w') = -mu_k a_k z_k'`.)
pub fn power(p: &CoupledParams, tau: f64, x: &[f64], in_contact: &[bool]) -> f64 {
    let kk = p.groups.len();
    assert_eq!(x.len(), 2 * kk + 2);
    assert_eq!(in_contact.len(), kk);
    let wd = x[2 * kk + 1];
    let (beta, zeta) = (p.structure.beta, p.structure.zeta);
    let mut pw = shaker(p, tau) * wd - 2.0 * zeta * beta * wd * wd;
    for (k, g) in p.groups.iter().enumerate() {
        if in_contact[k] {
            let zd = x[2 * k + 1];
            pw += -g.mu * actuator(p, k, tau) * zd - 2.0 * g.mu * g.gamma * g.r * zd * zd;
        }
    }
    pw
}

/// The vector field `x'` of the mode `in_contact` held fixed (contact: `f_k = h_k`, unclipped;
/// flight: `f_k = 0`). Written from the equations in `(z, w)` directly:
/// `w'' = -2 zeta beta w' - beta^2 w + sum_k mu_k phi_k f_k + p`, `z_k'' = -1 - f_k - phi_k w''`.
pub fn fixed_mode_rhs(p: &CoupledParams, tau: f64, x: &[f64], in_contact: &[bool]) -> Vec<f64> {
    let kk = p.groups.len();
    let (w, wd) = (x[2 * kk], x[2 * kk + 1]);
    let (beta, zeta) = (p.structure.beta, p.structure.zeta);
    let f: Vec<f64> = p
        .groups
        .iter()
        .enumerate()
        .map(|(k, g)| {
            if in_contact[k] {
                g.r * g.r * x[2 * k] + 2.0 * g.gamma * g.r * x[2 * k + 1] + actuator(p, k, tau)
            } else {
                0.0
            }
        })
        .collect();
    let mut wdd = -2.0 * zeta * beta * wd - beta * beta * w + shaker(p, tau);
    for (k, g) in p.groups.iter().enumerate() {
        wdd += g.mu * g.phi * f[k];
    }
    let mut out = vec![0.0; 2 * kk + 2];
    for (k, g) in p.groups.iter().enumerate() {
        out[2 * k] = x[2 * k + 1];
        out[2 * k + 1] = -1.0 - f[k] - g.phi * wdd;
    }
    out[2 * kk] = wd;
    out[2 * kk + 1] = wdd;
    out
}

/// Fixed-step classical RK4 of [`fixed_mode_rhs`] (one mode, no switching). Returns the
/// `steps + 1` states at `tau0 + i dt`.
pub fn rk4_fixed_mode(
    p: &CoupledParams,
    in_contact: &[bool],
    tau0: f64,
    x0: &[f64],
    dt: f64,
    steps: usize,
) -> Vec<Vec<f64>> {
    let axpy = |x: &[f64], a: f64, k: &[f64]| -> Vec<f64> {
        x.iter().zip(k).map(|(xi, ki)| xi + a * ki).collect()
    };
    let mut out = Vec::with_capacity(steps + 1);
    let mut x = x0.to_vec();
    out.push(x.clone());
    for i in 0..steps {
        let t = tau0 + i as f64 * dt;
        let k1 = fixed_mode_rhs(p, t, &x, in_contact);
        let k2 = fixed_mode_rhs(p, t + 0.5 * dt, &axpy(&x, 0.5 * dt, &k1), in_contact);
        let k3 = fixed_mode_rhs(p, t + 0.5 * dt, &axpy(&x, 0.5 * dt, &k2), in_contact);
        let k4 = fixed_mode_rhs(p, t + dt, &axpy(&x, dt, &k3), in_contact);
        for j in 0..x.len() {
            x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        out.push(x.clone());
    }
    out
}
