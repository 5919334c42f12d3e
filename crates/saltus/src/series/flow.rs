//! The series of one contact set: the recursion, the window, the remainder bound, states,
//! probes and state-transition matrices (module docs, "The recursion" to "Rounding").

use super::system::{ContactSet, CrowdSystem, STATE_MAX, SeriesError, TAU_MAX, Weights};
use crate::events::Probe;
use num_complex::Complex64;
use std::sync::Arc;

/// The highest truncation degree `N` (module docs, "The window": it always suffices).
pub const N_MAX: usize = 40;
/// The lowest truncation degree (so that the bounds of derivatives up to the sixth hold in
/// their simple form).
pub const N_MIN: usize = 5;
/// The unit roundoff `2^-53`: the truncation error over a window is at most this times the
/// state's size there.
pub const TOL: f64 = f64::EPSILON / 2.0;
/// `||A||_w H` and `nu_max H` are at most this (module docs, "The window" and "Rounding").
pub const RATE_WINDOW: f64 = 2.5;
/// The largest derivative order [`SeriesFlow::probe_linear`] takes.
pub const MAX_DERIVATIVE: usize = 3;

/// Rows of coefficients kept: positions `0 ..= N_MAX + 3`.
const ROWS: usize = N_MAX + 4;

const fn inv_table() -> [f64; ROWS + 2] {
    let mut t = [0.0; ROWS + 2];
    let mut i = 1;
    while i < ROWS + 2 {
        t[i] = 1.0 / i as f64;
        i += 1;
    }
    t
}

/// `1 / i`.
const INV: [f64; ROWS + 2] = inv_table();

const fn inv_nn_table() -> [f64; ROWS] {
    let mut t = [0.0; ROWS];
    let mut n = 0;
    while n < ROWS {
        t[n] = 1.0 / ((n + 1) as f64 * (n + 2) as f64);
        n += 1;
    }
    t
}

/// `1 / ((n + 1)(n + 2))`.
const INV_NN: [f64; ROWS] = inv_nn_table();

const fn inv_fact_table() -> [f64; ROWS + 2] {
    let mut t = [1.0; ROWS + 2];
    let mut i = 1;
    while i < ROWS + 2 {
        t[i] = t[i - 1] / i as f64;
        i += 1;
    }
    t
}

/// `1 / n!` (rounded: used only in bounds, which carry a relative margin).
const INV_FACT: [f64; ROWS + 2] = inv_fact_table();

const fn falling_table() -> [[f64; ROWS + 2]; 8] {
    let mut t = [[0.0; ROWS + 2]; 8];
    let mut m = 0;
    while m < 8 {
        let mut n = 0;
        while n < ROWS + 2 {
            let mut p = 1.0;
            let mut i = 0;
            while i < m {
                p *= if n >= i { (n - i) as f64 } else { 0.0 };
                i += 1;
            }
            t[m][n] = p;
            n += 1;
        }
        m += 1;
    }
    t
}

/// `FALLING[m][n] = n (n - 1) ... (n - m + 1)` (exact: small integers).
const FALLING: [[f64; ROWS + 2]; 8] = falling_table();

/// The falling factorial `n (n - 1) ... (n - m + 1)`, `m <= 7`.
#[inline]
pub(crate) fn falling(n: usize, m: usize) -> f64 {
    FALLING[m][n]
}

/// The constants of a system in the layout the recursion reads (one array per parameter,
/// indexed by person or mode), and the constants of the remainder bound.
#[derive(Debug)]
pub(crate) struct Params {
    pub k: usize,
    pub m: usize,
    /// `r_k^2`.
    pub r2: Vec<f64>,
    /// `2 gamma_k r_k`.
    pub d: Vec<f64>,
    /// `1 / sigma_k` (velocity weights of the norm).
    pub inv_sigma: Vec<f64>,
    /// `|c_k|_* = r_k^2 + 2 gamma_k r_k sigma_k`: the dual norm of `h_k`'s linear part.
    pub cstar: Vec<f64>,
    /// `-2 gamma_k r_k (1 + sum_j mu_kj phi_kj^2)`: person `k`'s part of `trace A` in contact.
    pub tr_person: Vec<f64>,
    /// `phi_kj` at `j * K + k`.
    pub phi: Vec<f64>,
    /// `mu_kj phi_kj` at `j * K + k`.
    pub mphi: Vec<f64>,
    /// Tone layers: layer `l` holds each person's `l`-th actuator tone (amplitude 0 where
    /// there is none), at `l * K + k`.
    pub layers: usize,
    pub tone_nu: Vec<f64>,
    pub tone_amp: Vec<Complex64>,
    pub tone_class: Vec<usize>,
    /// The distinct tone frequencies (one phasor `e^{i nu tau0}` each per expansion point).
    pub classes: Vec<f64>,
    /// Shaker tones: `(mode, class, amplitude, nu)`.
    pub shaker: Vec<(usize, usize, Complex64, f64)>,
    /// `sum_i |alpha_ki|`.
    pub alpha_abs: Vec<f64>,
    /// `beta_j^2`, `2 zeta_j beta_j`, `1 / s_j`.
    pub beta2: Vec<f64>,
    pub damp: Vec<f64>,
    pub inv_sig_mode: Vec<f64>,
    /// `-sum_j 2 zeta_j beta_j`.
    pub tr_modes: f64,
    /// `max(mu_w[A], 0)` and `||A||_w` (bounds over every contact set).
    pub growth: f64,
    pub a_norm: f64,
    /// Forcing tails in the norm: `(nu_b, A_b)` with `|F_tail^(m)(s)|_w <=
    /// sum_b A_b nu_b^m (nu_b s)^(N+1-m) / (N+1-m)!`.
    pub bins: Vec<(f64, f64)>,
    /// The direct actuator term of `h_k`: `max_k sum_i |alpha_ki| / |c_k|_*` and the largest
    /// actuator frequency.
    pub rho_alpha: f64,
    pub nu_alpha: f64,
    /// The longest window.
    pub h_cap: f64,
}

impl Params {
    pub fn new(sys: &CrowdSystem) -> Params {
        let kk = sys.people.len();
        let m = sys.modes.len();
        let wts = Weights::new(sys);
        let layers = sys
            .people
            .iter()
            .map(|p| p.actuator.len())
            .max()
            .unwrap_or(0);
        let mut classes: Vec<f64> = Vec::new();
        let mut class_of = |nu: f64| -> usize {
            match classes.iter().position(|&c| c == nu) {
                Some(i) => i,
                None => {
                    classes.push(nu);
                    classes.len() - 1
                }
            }
        };
        let mut tone_nu = vec![0.0; layers * kk];
        let mut tone_amp = vec![Complex64::new(0.0, 0.0); layers * kk];
        let mut tone_class = vec![0usize; layers * kk];
        let mut p = Params {
            k: kk,
            m,
            r2: Vec::with_capacity(kk),
            d: Vec::with_capacity(kk),
            inv_sigma: Vec::with_capacity(kk),
            cstar: Vec::with_capacity(kk),
            tr_person: Vec::with_capacity(kk),
            phi: vec![0.0; m * kk],
            mphi: vec![0.0; m * kk],
            layers,
            tone_nu: Vec::new(),
            tone_amp: Vec::new(),
            tone_class: Vec::new(),
            classes: Vec::new(),
            shaker: Vec::new(),
            alpha_abs: Vec::with_capacity(kk),
            beta2: sys.modes.iter().map(|md| md.beta * md.beta).collect(),
            damp: sys.modes.iter().map(|md| 2.0 * md.zeta * md.beta).collect(),
            inv_sig_mode: wts.sig_mode.iter().map(|s| 1.0 / s).collect(),
            tr_modes: -sys
                .modes
                .iter()
                .map(|md| 2.0 * md.zeta * md.beta)
                .sum::<f64>(),
            growth: wts.log_norm.max(0.0),
            a_norm: wts.a_norm,
            bins: Vec::new(),
            rho_alpha: 0.0,
            nu_alpha: 0.0,
            h_cap: 0.0,
        };
        // Psi_j = max_l |phi_lj| / sigma_l.
        let mut psi = vec![0.0f64; m];
        for (k, per) in sys.people.iter().enumerate() {
            for (ps, ph) in psi.iter_mut().zip(&per.phi) {
                *ps = ps.max(ph.abs() / wts.sigma[k]);
            }
        }
        // Forcing tones in the norm: (nu, |G|_w).
        let mut forcing: Vec<(f64, f64)> = Vec::new();
        for (k, per) in sys.people.iter().enumerate() {
            let s = wts.sigma[k];
            let q: f64 = (0..m).map(|j| per.mu[j] * per.phi[j] * per.phi[j]).sum();
            p.r2.push(per.r * per.r);
            p.d.push(2.0 * per.gamma * per.r);
            p.inv_sigma.push(1.0 / s);
            p.cstar.push(per.r * per.r + 2.0 * per.gamma * per.r * s);
            p.tr_person.push(-2.0 * per.gamma * per.r * (1.0 + q));
            for j in 0..m {
                p.phi[j * kk + k] = per.phi[j];
                p.mphi[j * kk + k] = per.mu[j] * per.phi[j];
            }
            let mut g = (1.0 + q) / s;
            let mut via = 0.0;
            for (j, ps) in psi.iter().enumerate() {
                let c = per.mu[j] * per.phi[j].abs();
                via += c * ps;
                g = g.max(c * p.inv_sig_mode[j]);
            }
            g = g.max(via);
            let mut abs = 0.0;
            for (l, t) in per.actuator.iter().enumerate() {
                let i = l * kk + k;
                tone_nu[i] = t.nu;
                tone_amp[i] = t.amplitude;
                tone_class[i] = class_of(t.nu);
                abs += t.amplitude.norm();
                if t.nu > 0.0 {
                    forcing.push((t.nu, t.amplitude.norm() * g));
                    p.nu_alpha = p.nu_alpha.max(t.nu);
                }
            }
            p.alpha_abs.push(abs);
            p.rho_alpha = p.rho_alpha.max(abs / p.cstar[k]);
        }
        for (j, md) in sys.modes.iter().enumerate() {
            let g = psi[j].max(p.inv_sig_mode[j]);
            for t in &md.shaker {
                let c = class_of(t.nu);
                p.shaker.push((j, c, t.amplitude, t.nu));
                if t.nu > 0.0 {
                    forcing.push((t.nu, t.amplitude.norm() * g));
                }
            }
        }
        p.tone_nu = tone_nu;
        p.tone_amp = tone_amp;
        p.tone_class = tone_class;
        p.classes = classes;
        p.bins = bins(forcing);
        let nu_max = p.bins.iter().map(|b| b.0).fold(p.nu_alpha, f64::max);
        p.h_cap = RATE_WINDOW / p.a_norm.max(nu_max).max(1e-300);
        p
    }

    /// `sum_b A_b (nu_b s)^(n+1) / (n+1)!` and the direct actuator term
    /// `(nu_alpha s)^(n+1) / (n+1)!`.
    #[inline]
    fn tails(&self, n: usize, s: f64) -> (f64, f64) {
        let e = (n + 1) as i32;
        let f = INV_FACT[n + 1];
        let t: f64 = self
            .bins
            .iter()
            .map(|&(nu, a)| a * (nu * s).powi(e) * f)
            .sum();
        let ta = if self.nu_alpha > 0.0 {
            (self.nu_alpha * s).powi(e) * f
        } else {
            0.0
        };
        (t, ta)
    }
}

/// Merges the forcing tones into at most 8 bins (by frequency, each at the largest frequency
/// it holds): the tail bound is then a short sum.
fn bins(mut tones: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    tones.retain(|t| t.1 > 0.0);
    tones.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut distinct: Vec<(f64, f64)> = Vec::new();
    for (nu, a) in tones {
        match distinct.last_mut() {
            Some(last) if last.0 == nu => last.1 += a,
            _ => distinct.push((nu, a)),
        }
    }
    const MAX_BINS: usize = 8;
    if distinct.len() <= MAX_BINS {
        return distinct;
    }
    let per = distinct.len().div_ceil(MAX_BINS);
    distinct
        .chunks(per)
        .map(|c| {
            (
                c.last().map(|t| t.0).unwrap_or(0.0),
                c.iter().map(|t| t.1).sum(),
            )
        })
        .collect()
}

/// Bounds of the truncation error `e = x - p` over `[0, s]` (module docs, "The remainder").
#[derive(Debug, Clone, Copy)]
pub(crate) struct ErrorBounds {
    /// `E_m(s) >= |e^(m)|_w`, `m = 0 ..= 6`.
    pub e: [f64; 7],
    /// `(nu_alpha s)^(N+1-m) nu_alpha^m / (N+1-m)!` per unit actuator amplitude, `m = 0 ..= 6`
    /// (the direct actuator term of `h_k`).
    pub direct: [f64; 7],
}

/// The coefficient buffers of one series.
#[derive(Debug, Clone, Default)]
pub(super) struct Coeffs {
    /// `Z_{k,n}` at `n * K + k`, `n = 0 ..= N_MAX + 3`.
    pub(super) z: Vec<f64>,
    /// `H_{k,n}` (the coefficients of `h_k`) at `n * K + k`.
    pub(super) h: Vec<f64>,
    /// `W_{j,n}` at `n * M + j`.
    pub(super) w: Vec<f64>,
    /// `c_k H_{k,n}` of the last order.
    f: Vec<f64>,
    /// Tone terms `Q e^{i nu tau0} (i nu)^n / n!` of the current order, per layer and person.
    tre: Vec<f64>,
    tim: Vec<f64>,
    /// The same for the shaker tones.
    sre: Vec<f64>,
    sim: Vec<f64>,
    /// The actuators' terms of the current order, per person.
    a: Vec<f64>,
    /// Accumulators and shaker terms per mode.
    acc: Vec<f64>,
    frc: Vec<f64>,
}

impl Coeffs {
    fn new(p: &Params) -> Coeffs {
        Coeffs {
            z: vec![0.0; ROWS * p.k],
            h: vec![0.0; ROWS * p.k],
            w: vec![0.0; (ROWS + 1) * p.m],
            f: vec![0.0; p.k],
            tre: vec![0.0; p.layers * p.k],
            tim: vec![0.0; p.layers * p.k],
            sre: vec![0.0; p.shaker.len()],
            sim: vec![0.0; p.shaker.len()],
            a: vec![0.0; p.k],
            acc: vec![0.0; p.m],
            frc: vec![0.0; p.m],
        }
    }

    /// The tones' terms of the current order summed per person into `a`, and advanced to the
    /// next order (`T <- T (i nu) q`, `q = 1 / (next order)`).
    fn tones(&mut self, p: &Params, q: f64) {
        let kk = p.k;
        let a = &mut self.a[..kk];
        a.iter_mut().for_each(|x| *x = 0.0);
        for l in 0..p.layers {
            let tre = &mut self.tre[l * kk..(l + 1) * kk];
            let tim = &mut self.tim[l * kk..(l + 1) * kk];
            let nu = &p.tone_nu[l * kk..(l + 1) * kk];
            for (((x, re), im), nu) in a.iter_mut().zip(tre).zip(tim).zip(nu) {
                let r = *re;
                *x += r;
                let f = nu * q;
                *re = -*im * f;
                *im = r * f;
            }
        }
    }

    /// The crowd's force on each mode, `acc_j = sum_k mu_kj phi_kj f_k`, in four interleaved
    /// partial sums (a fixed order: the same bits whatever the machine's vector width).
    fn crowd_force(&mut self, p: &Params) {
        let kk = p.k;
        let f = &self.f[..kk];
        for j in 0..p.m {
            let mp = &p.mphi[j * kk..(j + 1) * kk];
            let mut s = [0.0f64; 4];
            let mut fc = f.chunks_exact(4);
            let mut mc = mp.chunks_exact(4);
            for (a, b) in (&mut fc).zip(&mut mc) {
                s[0] += a[0] * b[0];
                s[1] += a[1] * b[1];
                s[2] += a[2] * b[2];
                s[3] += a[3] * b[3];
            }
            for (i, (a, b)) in fc.remainder().iter().zip(mc.remainder()).enumerate() {
                s[i] += a * b;
            }
            self.acc[j] = (s[0] + s[1]) + (s[2] + s[3]);
        }
    }

    /// The first pass: `H_0`, `W_2`, tones to order 1 (positions 0 and 1 given).
    fn init<const FORCED: bool>(&mut self, p: &Params, c: &[f64]) {
        let kk = p.k;
        if FORCED {
            self.tones(p, 1.0);
        }
        {
            let z0 = &self.z[..kk];
            let z1 = &self.z[kk..2 * kk];
            let h0 = &mut self.h[..kk];
            let f = &mut self.f[..kk];
            let a = &self.a[..kk];
            let (r2, d, c) = (&p.r2[..kk], &p.d[..kk], &c[..kk]);
            for k in 0..kk {
                let act = if FORCED { a[k] } else { 0.0 };
                let hh = r2[k] * z0[k] + d[k] * z1[k] + act;
                h0[k] = hh;
                f[k] = c[k] * hh;
            }
        }
        self.crowd_force(p);
        self.next_w::<FORCED>(p, 0);
    }

    /// `W_{n+2}` from the crowd force of order `n` (in `acc`) and the shaker.
    fn next_w<const FORCED: bool>(&mut self, p: &Params, n: usize) {
        let m = p.m;
        let mut force = std::mem::take(&mut self.frc);
        force.iter_mut().for_each(|f| *f = 0.0);
        if FORCED {
            self.shaker_terms(p, n, &mut force);
        }
        let np1 = (n + 1) as f64;
        for (j, fj) in force.iter().enumerate() {
            self.w[(n + 2) * m + j] = (-p.damp[j] * np1 * self.w[(n + 1) * m + j]
                - p.beta2[j] * self.w[n * m + j]
                + self.acc[j]
                + fj)
                * INV_NN[n];
        }
        self.frc = force;
    }

    /// `P_{j,n}` into `force` (per mode), and the shaker tones advanced to order `n + 1`.
    fn shaker_terms(&mut self, p: &Params, n: usize, force: &mut [f64]) {
        for (i, &(j, _, _, nu)) in p.shaker.iter().enumerate() {
            let (re, im) = (self.sre[i], self.sim[i]);
            force[j] += re;
            let q = nu * INV[n + 1];
            self.sre[i] = -im * q;
            self.sim[i] = re * q;
        }
    }

    /// One order (module docs, "The recursion"): from `Z_{n+1}`, `W_{n+2}`, `f = c H_n` and the
    /// tones at order `n + 1`, it forms `Z_{n+2}`, `H_{n+1}`, `W_{n+3}`.
    #[inline]
    fn step<const FORCED: bool>(&mut self, p: &Params, c: &[f64], n: usize) {
        if FORCED {
            self.tones(p, INV[n + 2]);
        }
        match p.m {
            0 => self.step_m::<FORCED, 0>(p, c, n),
            1 => self.step_m::<FORCED, 1>(p, c, n),
            2 => self.step_m::<FORCED, 2>(p, c, n),
            3 => self.step_m::<FORCED, 3>(p, c, n),
            4 => self.step_m::<FORCED, 4>(p, c, n),
            _ => self.step_dyn::<FORCED>(p, c, n),
        }
        self.crowd_force(p);
        self.next_w::<FORCED>(p, n + 1);
    }

    /// The pass over the people of [`Coeffs::step`] with `M = MM` known at compile time.
    fn step_m<const FORCED: bool, const MM: usize>(&mut self, p: &Params, c: &[f64], n: usize) {
        let kk = p.k;
        let inv = INV_NN[n];
        let np2 = (n + 2) as f64;
        let grav = if FORCED && n == 0 { -1.0 } else { 0.0 };
        let mut wrow = [0.0f64; MM];
        wrow.copy_from_slice(&self.w[(n + 2) * MM..(n + 3) * MM]);
        let phi: [&[f64]; MM] = std::array::from_fn(|j| &p.phi[j * kk..(j + 1) * kk]);
        let (lo, hi) = self.z.split_at_mut((n + 2) * kk);
        let z1 = &lo[(n + 1) * kk..(n + 2) * kk];
        let z2 = &mut hi[..kk];
        let h1 = &mut self.h[(n + 1) * kk..(n + 2) * kk];
        let f = &mut self.f[..kk];
        let a = &self.a[..kk];
        let (r2, d, c) = (&p.r2[..kk], &p.d[..kk], &c[..kk]);
        for k in 0..kk {
            let mut zz = (grav - f[k]) * inv;
            for j in 0..MM {
                zz -= phi[j][k] * wrow[j];
            }
            z2[k] = zz;
            let act = if FORCED { a[k] } else { 0.0 };
            let hh = r2[k] * z1[k] + d[k] * np2 * zz + act;
            h1[k] = hh;
            f[k] = c[k] * hh;
        }
    }

    /// The pass over the people of [`Coeffs::step`] for any `M`.
    fn step_dyn<const FORCED: bool>(&mut self, p: &Params, c: &[f64], n: usize) {
        let (kk, m) = (p.k, p.m);
        let inv = INV_NN[n];
        let np2 = (n + 2) as f64;
        let grav = if FORCED && n == 0 { -1.0 } else { 0.0 };
        let (lo, hi) = self.z.split_at_mut((n + 2) * kk);
        let z1 = &lo[(n + 1) * kk..(n + 2) * kk];
        let z2 = &mut hi[..kk];
        let f = &mut self.f[..kk];
        for (k, (z, fk)) in z2.iter_mut().zip(f.iter()).enumerate() {
            let mut zz = (grav - fk) * inv;
            for j in 0..m {
                zz -= p.phi[j * kk + k] * self.w[(n + 2) * m + j];
            }
            *z = zz;
        }
        let h1 = &mut self.h[(n + 1) * kk..(n + 2) * kk];
        let a = &self.a[..kk];
        let (r2, d, c) = (&p.r2[..kk], &p.d[..kk], &c[..kk]);
        for k in 0..kk {
            let act = if FORCED { a[k] } else { 0.0 };
            let hh = r2[k] * z1[k] + d[k] * np2 * z2[k] + act;
            h1[k] = hh;
            f[k] = c[k] * hh;
        }
    }

    /// `|X_n|_w = max(|Z_n|, (n+1) |Z_{n+1}| / sigma, |W_n|, (n+1) |W_{n+1}| / s)`.
    fn xnorm(&self, p: &Params, n: usize) -> f64 {
        let (kk, m) = (p.k, p.m);
        let np1 = (n + 1) as f64;
        let z0 = &self.z[n * kk..(n + 1) * kk];
        let z1 = &self.z[(n + 1) * kk..(n + 2) * kk];
        let mut best = 0.0f64;
        for k in 0..kk {
            let a = z0[k].abs();
            let b = np1 * z1[k].abs() * p.inv_sigma[k];
            let v = if a > b { a } else { b };
            if v > best || v.is_nan() {
                best = v;
            }
        }
        for j in 0..m {
            let a = self.w[n * m + j].abs();
            let b = np1 * self.w[(n + 1) * m + j].abs() * p.inv_sig_mode[j];
            best = best.max(a).max(b);
        }
        best
    }
}

/// The exact flow of one contact set from `(tau0, x0)`: a Taylor series of degree `N` in
/// `s = tau - tau0` with a rigorous remainder bound below rounding over its window
/// `[tau0, tau0 + H]` (module docs).
#[derive(Debug, Clone)]
pub struct SeriesFlow {
    pub(crate) sys: Arc<CrowdSystem>,
    pub(crate) p: Arc<Params>,
    contact: ContactSet,
    /// `c_k` (1 in contact, 0 in flight) and the event function's sign `2 c_k - 1`.
    pub(crate) c: Vec<f64>,
    pub(crate) sign: Vec<f64>,
    pub(crate) tau0: f64,
    /// The truncation degree `N` and the window length `H`.
    pub(crate) n: usize,
    pub(crate) h_win: f64,
    /// Steps of the recursion done (positions up to `steps + 1`).
    steps: usize,
    pub(super) co: Coeffs,
    /// `|X_{N+1}|_w`.
    pub(crate) x_next: f64,
    /// The window length to aim for next, the degree to try first, and the recent piece length.
    h_target: f64,
    n_pred: usize,
    gap: f64,
    /// Scratch: states at a restart, homogeneous coefficients.
    scratch_z: Vec<f64>,
    scratch_w: Vec<f64>,
    hom: Coeffs,
    phasors: Vec<Complex64>,
    pub(crate) stats: Stats,
    // The search's buffers (search.rs).
    pub(crate) found: Vec<(usize, f64)>,
    pub(crate) switched: Vec<usize>,
    pub(crate) cand: Vec<(f64, usize, bool)>,
    pub(crate) bound: Vec<f64>,
    pub(crate) bound_abs: Vec<f64>,
}

/// Counters of the work done (solver statistics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Expansions (a new contact set, a window end, or a restart by the caller).
    pub expansions: u64,
    /// Orders of the recursion computed (each a pass over all people).
    pub orders: u64,
    /// Probes of the event search.
    pub probes: u64,
    /// People the one-pass exclusion could not clear, searched with `first_up_crossing`.
    pub searches: u64,
}

fn check_state(x: &[f64], dim: usize) -> Result<(), SeriesError> {
    if x.len() != dim {
        return Err(SeriesError::Length {
            what: "state",
            expected: dim,
            got: x.len(),
        });
    }
    for (i, &v) in x.iter().enumerate() {
        if v.is_nan() || v.abs() > STATE_MAX {
            return Err(SeriesError::State { index: i, value: v });
        }
    }
    Ok(())
}

fn check_tau(tau: f64) -> Result<(), SeriesError> {
    if tau.is_nan() || tau.abs() > TAU_MAX {
        return Err(SeriesError::Time { tau });
    }
    Ok(())
}

impl SeriesFlow {
    /// The flow of `contact` from `(tau0, x0)` (`x0` in the state's coordinates,
    /// `(z_1, z_1', ..., w_M, w_M')`). `Err` names what is invalid.
    pub fn new(
        sys: Arc<CrowdSystem>,
        contact: &ContactSet,
        tau0: f64,
        x0: &[f64],
    ) -> Result<SeriesFlow, SeriesError> {
        sys.validate()?;
        let kk = sys.people.len();
        if contact.len() != kk {
            return Err(SeriesError::Length {
                what: "contact set",
                expected: kk,
                got: contact.len(),
            });
        }
        check_state(x0, sys.dim())?;
        check_tau(tau0)?;
        let p = Arc::new(Params::new(&sys));
        let c: Vec<f64> = contact
            .flags()
            .iter()
            .map(|&b| if b { 1.0 } else { 0.0 })
            .collect();
        let sign = c.iter().map(|&c| 2.0 * c - 1.0).collect();
        let co = Coeffs::new(&p);
        let hom = Coeffs::new(&p);
        let h_cap = p.h_cap;
        let mut flow = SeriesFlow {
            phasors: vec![Complex64::new(1.0, 0.0); p.classes.len()],
            sys,
            contact: contact.clone(),
            c,
            sign,
            tau0,
            n: N_MIN,
            h_win: 0.0,
            steps: 0,
            co,
            x_next: 0.0,
            h_target: h_cap,
            n_pred: 12,
            gap: h_cap,
            scratch_z: vec![0.0; 2 * kk],
            scratch_w: vec![0.0; 2 * p.m],
            hom,
            p,
            stats: Stats::default(),
            found: Vec::new(),
            switched: Vec::new(),
            cand: Vec::new(),
            bound: vec![0.0; kk],
            bound_abs: vec![0.0; kk],
        };
        flow.load(x0);
        flow.expand();
        Ok(flow)
    }

    /// The system.
    pub fn system(&self) -> &Arc<CrowdSystem> {
        &self.sys
    }

    /// The contact set.
    pub fn contact(&self) -> &ContactSet {
        &self.contact
    }

    /// The start `tau0` of the window.
    pub fn tau0(&self) -> f64 {
        self.tau0
    }

    /// The end `tau0 + H` of the window: the series is valid on `[tau0, window_end]`.
    pub fn window_end(&self) -> f64 {
        self.tau0 + self.h_win
    }

    /// The truncation degree `N` of the current window.
    pub fn order(&self) -> usize {
        self.n
    }

    /// The dimension `2K + 2M`.
    pub fn dim(&self) -> usize {
        2 * self.p.k + 2 * self.p.m
    }

    /// Work counters since the flow was built.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// `trace A` of the contact set, `-sum_{k in C} 2 gamma_k r_k (1 + sum_j mu_kj phi_kj^2)
    /// - sum_j 2 zeta_j beta_j` (Liouville: `det STM(tau) = exp(trace (tau - tau0))`).
    pub fn trace(&self) -> f64 {
        let mut t = 0.0;
        for (k, &c) in self.c.iter().enumerate() {
            if c != 0.0 {
                t += self.p.tr_person[k];
            }
        }
        t + self.p.tr_modes
    }

    /// Restarts the flow in place at `(tau0, x0)`, with the people in `switched` switched
    /// (take-off or touch-down) first. Reuses every buffer.
    pub fn restart(
        &mut self,
        switched: &[usize],
        tau0: f64,
        x0: &[f64],
    ) -> Result<(), SeriesError> {
        check_state(x0, self.dim())?;
        check_tau(tau0)?;
        for &k in switched {
            if k >= self.p.k {
                return Err(SeriesError::Person {
                    index: k,
                    people: self.p.k,
                });
            }
        }
        self.note_piece(tau0, !switched.is_empty());
        self.toggle(switched);
        self.tau0 = tau0;
        self.load(x0);
        self.expand();
        Ok(())
    }

    /// Ends the piece at `tau` (in the window), switches `switched` and restarts there from the
    /// flow's own state: the propagation's path, with no copy of the state.
    pub fn advance_to(&mut self, tau: f64, switched: &[usize]) {
        debug_assert!(tau >= self.tau0 && tau <= self.window_end());
        let s = tau - self.tau0;
        let (kk, m, n) = (self.p.k, self.p.m, self.n);
        // The state at tau, by Horner, into the scratch rows (positions, then velocities).
        {
            let (zs, vs) = self.scratch_z.split_at_mut(kk);
            let z = &self.co.z;
            zs.copy_from_slice(&z[n * kk..(n + 1) * kk]);
            let np1 = (n + 1) as f64;
            for (v, zn) in vs.iter_mut().zip(&z[(n + 1) * kk..(n + 2) * kk]) {
                *v = np1 * zn;
            }
            for i in (0..n).rev() {
                let ip1 = (i + 1) as f64;
                let zi = &z[i * kk..(i + 1) * kk];
                let zi1 = &z[(i + 1) * kk..(i + 2) * kk];
                for (((a, b), x), y) in zs.iter_mut().zip(vs.iter_mut()).zip(zi).zip(zi1) {
                    *a = *a * s + x;
                    *b = *b * s + ip1 * y;
                }
            }
            let w = &self.co.w;
            for j in 0..m {
                let mut a = w[n * m + j];
                let mut b = (n + 1) as f64 * w[(n + 1) * m + j];
                for i in (0..n).rev() {
                    a = a * s + w[i * m + j];
                    b = b * s + (i + 1) as f64 * w[(i + 1) * m + j];
                }
                self.scratch_w[j] = a;
                self.scratch_w[m + j] = b;
            }
        }
        self.note_piece(tau, !switched.is_empty());
        self.toggle(switched);
        self.tau0 = tau;
        self.co.z[..2 * kk].copy_from_slice(&self.scratch_z);
        for j in 0..m {
            self.co.w[j] = self.scratch_w[j];
            self.co.w[m + j] = self.scratch_w[m + j];
        }
        self.expand();
    }

    /// Adapts the window length aimed at from the piece that ends at `tau`.
    fn note_piece(&mut self, tau: f64, event: bool) {
        let piece = tau - self.tau0;
        let cap = self.p.h_cap;
        if !(piece >= 0.0 && piece <= self.h_win) {
            // A restart elsewhere (by the caller): nothing learnt.
            return;
        }
        if event {
            if piece > 0.0 {
                // A geometric mean of recent piece lengths; the window aims at a few of them.
                self.gap = (self.gap * piece).sqrt();
            }
            self.h_target = (3.0 * self.gap).min(cap);
        } else if piece >= 0.999 * self.h_win {
            self.h_target = (2.0 * self.h_win).min(cap);
            self.gap = self.gap.max(self.h_win);
        }
    }

    fn toggle(&mut self, switched: &[usize]) {
        for &k in switched {
            self.contact.toggle(k);
            let on = self.contact.contains(k);
            self.c[k] = if on { 1.0 } else { 0.0 };
            self.sign[k] = if on { 1.0 } else { -1.0 };
        }
    }

    /// Positions 0 and 1 of the coefficients from a state.
    fn load(&mut self, x0: &[f64]) {
        let (kk, m) = (self.p.k, self.p.m);
        for k in 0..kk {
            self.co.z[k] = x0[2 * k];
            self.co.z[kk + k] = x0[2 * k + 1];
        }
        for j in 0..m {
            self.co.w[j] = x0[2 * kk + 2 * j];
            self.co.w[m + j] = x0[2 * kk + 2 * j + 1];
        }
    }

    /// The tones at order 0: one phasor `e^{i nu tau0}` per distinct frequency.
    fn load_tones(&mut self) {
        let p = &*self.p;
        for (e, &nu) in self.phasors.iter_mut().zip(&p.classes) {
            let (s, c) = (nu * self.tau0).sin_cos();
            *e = Complex64::new(c, s);
        }
        for i in 0..p.layers * p.k {
            let v = p.tone_amp[i] * self.phasors[p.tone_class[i]];
            self.co.tre[i] = v.re;
            self.co.tim[i] = v.im;
        }
        for (i, &(_, cl, amp, _)) in p.shaker.iter().enumerate() {
            let v = amp * self.phasors[cl];
            self.co.sre[i] = v.re;
            self.co.sim[i] = v.im;
        }
    }

    /// The expansion at `tau0`: orders until the remainder bound holds over the window aimed
    /// at, then the window (module docs, "The window").
    fn expand(&mut self) {
        self.stats.expansions += 1;
        self.load_tones();
        let p = Arc::clone(&self.p);
        self.co.init::<true>(&p, &self.c);
        let want = self.n_pred.clamp(N_MIN, N_MAX);
        for i in 0..=want {
            self.co.step::<true>(&p, &self.c, i);
        }
        self.steps = want;
        self.stats.orders += want as u64 + 2;
        let (x0, x1, x2) = (
            self.co.xnorm(&p, 0),
            self.co.xnorm(&p, 1),
            self.co.xnorm(&p, 2),
        );
        let scale = |h: f64| x0.max(x1 * h).max(x2 * h * h);
        let mut h = self.h_target.min(p.h_cap);
        let mut n = want;
        // |X_n| and |X_{n+1}| for the degree n being tried.
        let mut xn = self.co.xnorm(&p, n);
        let mut xn1 = self.co.xnorm(&p, n + 1);
        let mut first = true;
        loop {
            if first && n > N_MIN && self.window_error(n - 1, h, xn) <= TOL * scale(h) {
                n -= 1;
                xn1 = xn;
                self.n_pred = n;
                break;
            }
            if self.window_error(n, h, xn1) <= TOL * scale(h) {
                self.n_pred = n;
                break;
            }
            if n == N_MAX {
                // The degree cannot grow: shorten the window until the bound holds (the error
                // vanishes faster than the scale as h -> 0).
                let mut lo = 0.0;
                let mut hi = h;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if self.window_error(n, mid, xn1) <= TOL * scale(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                h = lo;
                self.n_pred = n;
                break;
            }
            first = false;
            self.co.step::<true>(&p, &self.c, n + 1);
            self.steps = n + 1;
            self.stats.orders += 1;
            n += 1;
            xn = xn1;
            xn1 = self.co.xnorm(&p, n + 1);
        }
        // The bound holds at h with some room: lengthen the window by the power the error grows
        // with, and keep the longer one if the bound holds there too.
        let err = self.window_error(n, h, xn1);
        let room = TOL * scale(h) / err;
        if room > 1.0 && h < p.h_cap {
            let longer = (h * room.powf(1.0 / (n + 3) as f64)).min(p.h_cap);
            if self.window_error(n, longer, xn1) <= TOL * scale(longer) {
                h = longer;
            }
        }
        self.n = n;
        self.h_win = h;
        self.x_next = xn1;
    }

    /// Test hook: the series truncated at degree `n` over a window `h`, whatever the bound says
    /// (so that the bound itself can be checked against an oracle).
    #[cfg(test)]
    pub(super) fn force_degree(&mut self, n: usize, h: f64) {
        let p = Arc::clone(&self.p);
        self.load_tones();
        self.co.init::<true>(&p, &self.c);
        for i in 0..=n {
            self.co.step::<true>(&p, &self.c, i);
        }
        self.n = n;
        self.h_win = h;
        self.x_next = self.co.xnorm(&p, n + 1);
    }

    /// `sum_{m <= 2} (E_m(h) + D_m(h)) h^m / m!` for degree `n` (module docs, "The window").
    fn window_error(&self, n: usize, h: f64, x_next: f64) -> f64 {
        let b = error_bounds(&self.p, n, h, x_next, 2);
        let d = self.p.rho_alpha;
        (b.e[0] + d * b.direct[0])
            + (b.e[1] + d * b.direct[1]) * h
            + (b.e[2] + d * b.direct[2]) * h * h * 0.5
    }

    /// The error bounds over `[0, s]` for the current series, derivatives up to `upto`.
    pub(crate) fn bounds(&self, s: f64, upto: usize) -> ErrorBounds {
        error_bounds(&self.p, self.n, s, self.x_next, upto)
    }

    /// The coefficients `H_{k,0..=N}` of `h_k`'s polynomial times the sign of `g` (`+1` in
    /// contact, `-1` in flight), into `g`.
    pub(crate) fn g_coeffs(&self, k: usize, g: &mut [f64; N_MAX + 1]) {
        let kk = self.p.k;
        let sg = self.sign[k];
        for (i, gi) in g.iter_mut().enumerate().take(self.n + 1) {
            *gi = sg * self.co.h[i * kk + k];
        }
    }

    /// The coefficient rows of `h` (order-major, `K` per row, orders `0 ..= N`).
    pub(crate) fn h_rows(&self) -> &[f64] {
        &self.co.h[..(self.n + 1) * self.p.k]
    }

    /// The state at `tau` in `[tau0, window_end]`, into `out` (length `2K + 2M`).
    pub fn state(&self, tau: f64, out: &mut [f64]) {
        let s = tau - self.tau0;
        let (kk, m, n) = (self.p.k, self.p.m, self.n);
        let z = &self.co.z;
        for k in 0..kk {
            out[2 * k] = z[n * kk + k];
            out[2 * k + 1] = (n + 1) as f64 * z[(n + 1) * kk + k];
        }
        for i in (0..n).rev() {
            let ip1 = (i + 1) as f64;
            for k in 0..kk {
                out[2 * k] = out[2 * k] * s + z[i * kk + k];
                out[2 * k + 1] = out[2 * k + 1] * s + ip1 * z[(i + 1) * kk + k];
            }
        }
        let w = &self.co.w;
        for j in 0..m {
            let mut a = w[n * m + j];
            let mut b = (n + 1) as f64 * w[(n + 1) * m + j];
            for i in (0..n).rev() {
                a = a * s + w[i * m + j];
                b = b * s + (i + 1) as f64 * w[(i + 1) * m + j];
            }
            out[2 * kk + 2 * j] = a;
            out[2 * kk + 2 * j + 1] = b;
        }
    }

    /// The event function of person `k` at `tau`: `g = h_k` if `k` is in contact, `g = -h_k`
    /// if not, with `g'`, `g''` and a rigorous `K3 >= |g'''|` on `[tau, tau_end]` (remainder and
    /// rounding included; `tau <= tau_end <= window_end`, a later `tau_end` is cut to the window).
    pub fn probe(&self, k: usize, tau: f64, tau_end: f64) -> Probe {
        let mut g = [0.0; N_MAX + 1];
        self.g_coeffs(k, &mut g);
        let se = (tau_end.min(self.window_end()) - self.tau0).max(tau - self.tau0);
        let pre = Prepared::new(
            &g[..=self.n],
            se,
            &self.bounds(se, 3),
            self.p.cstar[k],
            self.p.alpha_abs[k],
            0,
        );
        pre.probe(tau - self.tau0)
    }

    /// A probe of `q(tau) = d^derivative / d tau^derivative (c . x(tau)) + constant` for any
    /// linear functional `c` of the state (length `2K + 2M`), `derivative <= 3`: `q`, `q'`, `q''`
    /// and a rigorous `K3 >= |q'''|` on `[tau, tau_end]`. So `derivative = 2` with
    /// `c = sum_j psi_j e_{w_j}` probes the acceleration at a point, `sum_j psi_j w_j''`, and
    /// `derivative = 3` its rate, whose sign changes ([`crate::events::sign_changes`]) are the
    /// acceleration's extremes. Costs `O(N)` per nonzero entry of `c`.
    pub fn probe_linear(
        &self,
        c: &[f64],
        constant: f64,
        derivative: usize,
        tau: f64,
        tau_end: f64,
    ) -> Probe {
        assert!(derivative <= MAX_DERIVATIVE, "derivative order above 3");
        assert_eq!(c.len(), self.dim(), "functional of the wrong length");
        let (kk, m, n) = (self.p.k, self.p.m, self.n);
        let mut q = [0.0; N_MAX + 1];
        let mut cstar = 0.0;
        let z = &self.co.z;
        let w = &self.co.w;
        for k in 0..kk {
            let (a, b) = (c[2 * k], c[2 * k + 1]);
            if a == 0.0 && b == 0.0 {
                continue;
            }
            cstar += a.abs() + b.abs() / self.p.inv_sigma[k];
            for (i, qi) in q.iter_mut().enumerate().take(n + 1) {
                *qi += a * z[i * kk + k] + b * (i + 1) as f64 * z[(i + 1) * kk + k];
            }
        }
        for j in 0..m {
            let (a, b) = (c[2 * kk + 2 * j], c[2 * kk + 2 * j + 1]);
            if a == 0.0 && b == 0.0 {
                continue;
            }
            cstar += a.abs() + b.abs() / self.p.inv_sig_mode[j];
            for (i, qi) in q.iter_mut().enumerate().take(n + 1) {
                *qi += a * w[i * m + j] + b * (i + 1) as f64 * w[(i + 1) * m + j];
            }
        }
        q[0] += if derivative == 0 { constant } else { 0.0 };
        let se = (tau_end.min(self.window_end()) - self.tau0).max(tau - self.tau0);
        let pre = Prepared::new(
            &q[..=n],
            se,
            &self.bounds(se, derivative + 3),
            cstar,
            0.0,
            derivative,
        );
        let mut pr = pre.probe(tau - self.tau0);
        if derivative > 0 {
            pr.g += constant;
        }
        pr
    }

    /// `out = STM(tau) v`, the state-transition matrix `d x(tau) / d x0` applied to `v`
    /// (length `2K + 2M`), by the homogeneous series (no forcing) of `v` with its own degree
    /// chosen by the same bound (relative to `|v|_w`).
    pub fn stm_mul(&mut self, tau: f64, v: &[f64], out: &mut [f64]) {
        let s = tau - self.tau0;
        let (kk, m) = (self.p.k, self.p.m);
        let p = Arc::clone(&self.p);
        let hom = &mut self.hom;
        for k in 0..kk {
            hom.z[k] = v[2 * k];
            hom.z[kk + k] = v[2 * k + 1];
        }
        for j in 0..m {
            hom.w[j] = v[2 * kk + 2 * j];
            hom.w[m + j] = v[2 * kk + 2 * j + 1];
        }
        let vnorm = hom.xnorm(&p, 0);
        hom.init::<false>(&p, &self.c);
        let mut n = self.n.min(N_MAX);
        for i in 0..=n {
            hom.step::<false>(&p, &self.c, i);
        }
        let growth = (p.growth * s).exp();
        loop {
            let x1 = hom.xnorm(&p, n + 1);
            let err = growth * x1 * s.powi(n as i32 + 1);
            if err <= TOL * vnorm || n == N_MAX || vnorm == 0.0 {
                break;
            }
            n += 1;
            hom.step::<false>(&p, &self.c, n);
        }
        // Horner at s.
        let z = &hom.z;
        for k in 0..kk {
            let mut a = z[n * kk + k];
            let mut b = (n + 1) as f64 * z[(n + 1) * kk + k];
            for i in (0..n).rev() {
                a = a * s + z[i * kk + k];
                b = b * s + (i + 1) as f64 * z[(i + 1) * kk + k];
            }
            out[2 * k] = a;
            out[2 * k + 1] = b;
        }
        let w = &hom.w;
        for j in 0..m {
            let mut a = w[n * m + j];
            let mut b = (n + 1) as f64 * w[(n + 1) * m + j];
            for i in (0..n).rev() {
                a = a * s + w[i * m + j];
                b = b * s + (i + 1) as f64 * w[(i + 1) * m + j];
            }
            out[2 * kk + 2 * j] = a;
            out[2 * kk + 2 * j + 1] = b;
        }
    }

    /// `out = STM(tau) V` for a block of `cols` vectors (`V` and `out` column-major,
    /// `(2K + 2M) x cols`).
    pub fn stm_mul_block(&mut self, tau: f64, v: &[f64], cols: usize, out: &mut [f64]) {
        let n = self.dim();
        for c in 0..cols {
            let (src, dst) = (&v[c * n..(c + 1) * n], &mut out[c * n..(c + 1) * n]);
            self.stm_mul(tau, src, dst);
        }
    }

    /// The dense state-transition matrix `d x(tau) / d x0` into `out` (column-major,
    /// `(2K + 2M)^2`). The columns of people in flight are exact in closed form
    /// (`z_k(s) = z_k0 + s z_k0'`, decoupled), the others by [`SeriesFlow::stm_mul`].
    pub fn stm(&mut self, tau: f64, out: &mut [f64]) {
        let n = self.dim();
        let kk = self.p.k;
        let s = tau - self.tau0;
        let mut e = vec![0.0; n];
        for col in 0..n {
            let dst = &mut out[col * n..(col + 1) * n];
            if col < 2 * kk && self.c[col / 2] == 0.0 {
                dst.iter_mut().for_each(|x| *x = 0.0);
                let k = col / 2;
                if col % 2 == 0 {
                    dst[2 * k] = 1.0;
                } else {
                    dst[2 * k] = s;
                    dst[2 * k + 1] = 1.0;
                }
                continue;
            }
            e[col] = 1.0;
            self.stm_mul(tau, &e, dst);
            e[col] = 0.0;
        }
    }
}

/// Error bounds over `[0, s]` (module docs, "The remainder"): `E_0 = e^{l s} (u + T s / (n+2))`,
/// `E_{m+1} = ||A|| E_m + r_m`, with `u = |X_{n+1}| s^{n+1}`, `T` the forcing tail and
/// `r_m = (n+1)^(m+1) u / s^(m+1) + (n+1)^(m) T / s^m`.
pub(crate) fn error_bounds(p: &Params, n: usize, s: f64, x_next: f64, upto: usize) -> ErrorBounds {
    let mut b = ErrorBounds {
        e: [0.0; 7],
        direct: [0.0; 7],
    };
    if s <= 0.0 {
        return b;
    }
    let (t, ta) = p.tails(n, s);
    let u = x_next * s.powi(n as i32 + 1);
    b.e[0] = (p.growth * s).exp() * (u + t * s / (n + 2) as f64);
    b.direct[0] = ta;
    let inv_s = 1.0 / s;
    let mut us = u * inv_s; // u / s^(m+1)
    let mut ts = t; // t / s^m
    let mut tas = ta;
    for mm in 0..upto.min(6) {
        let r = falling(n + 1, mm + 1) * us + falling(n + 1, mm) * ts;
        b.e[mm + 1] = p.a_norm * b.e[mm] + r;
        us *= inv_s;
        ts *= inv_s;
        tas *= inv_s;
        b.direct[mm + 1] = falling(n + 1, mm + 1) * tas;
    }
    // A relative margin for the rounding of these sums (each a few ulps).
    for v in b.e.iter_mut().chain(b.direct.iter_mut()) {
        *v *= 1.0 + 1e-12;
    }
    b
}

/// A polynomial prepared for probes over `[.., se]`: its differentiated coefficients and the
/// bounds that do not depend on the point.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    /// `c[o][i]`: the coefficient of `s^i` in `P^(d+o)`, `o = 0..4`.
    c: [[f64; N_MAX + 1]; 4],
    /// The degree of `P^(d+o)` plus one (0 where it vanishes).
    len: [usize; 4],
    se: f64,
    /// `max |P^(d+3)|` and `max |P^(d+4)|` on `[0, se]` (sums of absolute terms).
    pub m3: f64,
    m4: f64,
    /// Remainder and rounding allowance added to every `K3`.
    extra: f64,
}

impl Prepared {
    /// `g`: the polynomial's coefficients (degree `g.len() - 1`); `b` the error bounds at
    /// `se`; `cstar`, `alpha_abs` the functional's dual norm and direct actuator amplitude;
    /// `d` the derivative order the probe starts at.
    pub fn new(
        g: &[f64],
        se: f64,
        b: &ErrorBounds,
        cstar: f64,
        alpha_abs: f64,
        d: usize,
    ) -> Prepared {
        let n = g.len() - 1;
        let mut c = [[0.0; N_MAX + 1]; 4];
        let mut len = [0usize; 4];
        for (o, (co, lo)) in c.iter_mut().zip(len.iter_mut()).enumerate() {
            let e = d + o;
            if e > n {
                continue;
            }
            *lo = n - e + 1;
            for i in e..=n {
                co[i - e] = falling(i, e) * g[i];
            }
        }
        let (mut m3, mut m4) = (0.0f64, 0.0f64);
        for i in (d + 3..=n).rev() {
            m3 = m3 * se + falling(i, d + 3) * g[i].abs();
        }
        for i in (d + 4..=n).rev() {
            m4 = m4 * se + falling(i, d + 4) * g[i].abs();
        }
        let rem = cstar * b.e[d + 3] + alpha_abs * b.direct[d + 3];
        // Rounding of the coefficients and of Horner's sums: far below 1e-10 of the sum of the
        // absolute terms (module docs, "Rounding").
        let extra = rem * (1.0 + 1e-10) + 1e-10 * m3;
        Prepared {
            c,
            len,
            se,
            m3,
            m4,
            extra,
        }
    }

    /// The probe at `s` (relative to `tau0`).
    #[inline]
    pub fn probe(&self, s: f64) -> Probe {
        let mut v = [0.0f64; 4];
        for (vo, (co, &len)) in v.iter_mut().zip(self.c.iter().zip(&self.len)) {
            let mut acc = 0.0;
            for &x in co[..len].iter().rev() {
                acc = acc * s + x;
            }
            *vo = acc;
        }
        let k3p = self.m3.min(v[3].abs() + (self.se - s).max(0.0) * self.m4);
        Probe {
            g: v[0],
            g1: v[1],
            g2: v[2],
            k3: k3p + self.extra,
        }
    }
}
