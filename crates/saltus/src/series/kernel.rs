//! The recursion's data and its one pass per order over the people (module docs, "The
//! recursion"), and the remainder bounds (module docs, "The norm" and "The remainder").

// The passes index several per-person (or per-mode) arrays by the same index; zips of that many
// iterators read worse and, measured, compiled to slower code here.
#![allow(clippy::needless_range_loop)]

use super::system::{CrowdSystem, Person, Weights};

/// The highest truncation degree `N` (module docs, "The window": it always suffices).
pub const N_MAX: usize = 40;
/// The lowest truncation degree (so that the bounds of derivatives up to the sixth hold in
/// their simple form).
pub const N_MIN: usize = 5;
/// `||A||_w H` and `nu_max H` are at most this (module docs, "The window" and "Rounding").
pub const RATE_WINDOW: f64 = 2.5;

/// Below this many people in contact, the pass over them is one fused loop.
const SMALL: usize = 12;

/// Rows of coefficients kept: positions `0 ..= N_MAX + 3`.
pub(crate) const ROWS: usize = N_MAX + 4;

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
pub(crate) const INV: [f64; ROWS + 2] = inv_table();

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
pub(crate) const INV_NN: [f64; ROWS] = inv_nn_table();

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
pub(crate) const INV_FACT: [f64; ROWS + 2] = inv_fact_table();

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

/// How the actuators enter the pass over the people.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Tones {
    /// No actuator at all.
    None,
    /// One tone per person at most, all at one frequency (class `0`): `A_{k,n} =
    /// Re(alpha_k c_n)` with one `c_n` for everybody.
    Uniform,
    /// Any other: summed per person in a pass of their own.
    General,
}

/// The constants of a system in the layout the recursion reads: one array per parameter,
/// indexed by *slot* (people in contact in the first slots, people in flight after them, so that
/// the recursion runs over a contiguous stretch; an event swaps two slots) or by mode; and the
/// constants of the remainder bound.
#[derive(Debug, Clone)]
pub(crate) struct Params {
    pub k: usize,
    pub m: usize,
    /// The person in each slot, and the slot of each person.
    pub perm: Vec<usize>,
    pub slot: Vec<usize>,
    /// `sum_i |alpha_ki| nu_ki^2`: a bound of `|a_k''|`.
    pub alpha_nu2: Vec<f64>,
    /// `max_k sum_j |phi_kj|` and `max_k sum_j |phi_kj| / sigma_k`: the size of a person in
    /// flight's coefficients `Z_{k,n} = -sum_j phi_kj W_{j,n}` (`n >= 3`) in the norm.
    pub phi_abs: f64,
    pub phi_sig: f64,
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
    /// there is none), at `l * K + k`: real and imaginary parts of the amplitude, and the
    /// index of its frequency in `classes`.
    pub layers: usize,
    pub are: Vec<f64>,
    pub aim: Vec<f64>,
    pub acls: Vec<usize>,
    pub tones: Tones,
    /// The distinct tone frequencies: one phasor `e^{i nu tau0}` each per expansion point,
    /// advanced from order to order by `(i nu) / (n + 1)`.
    pub classes: Vec<f64>,
    /// Shaker tones: `(mode, class, amplitude re, amplitude im)`.
    pub shaker: Vec<(usize, usize, f64, f64)>,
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
    /// `sum_b A_b`: the forcing's size in the norm (part of the window's scale).
    pub force_scale: f64,
}

impl Params {
    /// The constants, people in contact (`contact[k]`) in the first slots, in order, then the
    /// others.
    pub fn new(sys: &CrowdSystem, contact: &[bool]) -> Params {
        let wts = Weights::new(sys);
        let layers = sys
            .people
            .iter()
            .map(|p| p.actuator.len())
            .max()
            .unwrap_or(0);
        let mut p = Params::unsorted(sys, &wts, layers);
        let psi = mode_reach(sys, &wts);
        // Forcing tones in the norm: (nu, |G|_w).
        let mut forcing: Vec<(f64, f64)> = Vec::new();
        for (k, per) in sys.people.iter().enumerate() {
            p.push_person(k, per, wts.sigma[k], &psi, &mut forcing);
        }
        // The actuators' frequencies were classed first: one layer, all in class 0, is the
        // uniform path.
        p.tones = if layers == 0 {
            Tones::None
        } else if layers == 1 && p.acls.iter().all(|&c| c == 0) {
            Tones::Uniform
        } else {
            Tones::General
        };
        p.push_shakers(sys, &psi, &mut forcing);
        p.bins = bins(forcing);
        p.force_scale = p.bins.iter().map(|b| b.1).sum();
        let nu_max = p.bins.iter().map(|b| b.0).fold(p.nu_alpha, f64::max);
        p.h_cap = RATE_WINDOW / p.a_norm.max(nu_max).max(1e-300);
        p.order_slots(contact);
        p
    }

    /// The constants of the modes (`beta_j^2`, `2 zeta_j beta_j`, `1 / s_j`, `trace A`'s part
    /// `-sum_j 2 zeta_j beta_j`) and of the norm (`max(mu_w[A], 0)`, `||A||_w`), with room for
    /// the people's (each person's at its own index `k` until [`Params::order_slots`]) and
    /// `layers` zeroed tone layers; no tone class yet.
    fn unsorted(sys: &CrowdSystem, wts: &Weights, layers: usize) -> Params {
        let kk = sys.people.len();
        let m = sys.modes.len();
        Params {
            k: kk,
            m,
            perm: Vec::new(),
            slot: Vec::new(),
            alpha_nu2: Vec::with_capacity(kk),
            phi_abs: 0.0,
            phi_sig: 0.0,
            r2: Vec::with_capacity(kk),
            d: Vec::with_capacity(kk),
            inv_sigma: Vec::with_capacity(kk),
            cstar: Vec::with_capacity(kk),
            tr_person: Vec::with_capacity(kk),
            phi: vec![0.0; m * kk],
            mphi: vec![0.0; m * kk],
            layers,
            are: vec![0.0; layers * kk],
            aim: vec![0.0; layers * kk],
            acls: vec![0usize; layers * kk],
            tones: Tones::None,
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
            force_scale: 0.0,
        }
    }

    /// Person `k`'s constants at index `k` (`sigma_k = s`): `r_k^2`, `2 gamma_k r_k`,
    /// `1 / sigma_k`, `|c_k|_* = r_k^2 + 2 gamma_k r_k sigma_k`, its part of `trace A`
    /// `-2 gamma_k r_k (1 + q_k)` with `q_k = sum_j mu_kj phi_kj^2`, `phi_kj` and `mu_kj phi_kj`,
    /// its actuator tones in the layers (each frequency classed), `sum_i |alpha_ki|` and
    /// `sum_i |alpha_ki| nu_ki^2`; the maxima `phi_abs`, `phi_sig`, `rho_alpha`, `nu_alpha`; and
    /// its forcing tones in the norm, `(nu_ki, |alpha_ki| G_k)` with `G_k = max((1 + q_k) /
    /// sigma_k, max_j mu_kj |phi_kj| / s_j, sum_j mu_kj |phi_kj| Psi_j)` (`psi`: `Psi_j`).
    #[inline]
    fn push_person(
        &mut self,
        k: usize,
        per: &Person,
        s: f64,
        psi: &[f64],
        forcing: &mut Vec<(f64, f64)>,
    ) {
        let (kk, m) = (self.k, self.m);
        let q: f64 = (0..m).map(|j| per.mu[j] * per.phi[j] * per.phi[j]).sum();
        self.r2.push(per.r * per.r);
        self.d.push(2.0 * per.gamma * per.r);
        self.inv_sigma.push(1.0 / s);
        self.cstar.push(per.r * per.r + 2.0 * per.gamma * per.r * s);
        self.tr_person.push(-2.0 * per.gamma * per.r * (1.0 + q));
        for j in 0..m {
            self.phi[j * kk + k] = per.phi[j];
            self.mphi[j * kk + k] = per.mu[j] * per.phi[j];
        }
        let mut g = (1.0 + q) / s;
        let mut via = 0.0;
        for (j, ps) in psi.iter().enumerate() {
            let c = per.mu[j] * per.phi[j].abs();
            via += c * ps;
            g = g.max(c * self.inv_sig_mode[j]);
        }
        g = g.max(via);
        let phi_sum: f64 = per.phi.iter().map(|v| v.abs()).sum();
        self.phi_abs = self.phi_abs.max(phi_sum);
        self.phi_sig = self.phi_sig.max(phi_sum / s);
        let mut abs = 0.0;
        let mut abs2 = 0.0;
        for (l, t) in per.actuator.iter().enumerate() {
            let i = l * kk + k;
            self.are[i] = t.amplitude.re;
            self.aim[i] = t.amplitude.im;
            self.acls[i] = class_of(&mut self.classes, t.nu);
            abs += t.amplitude.norm();
            abs2 += t.amplitude.norm() * t.nu * t.nu;
            if t.nu > 0.0 {
                forcing.push((t.nu, t.amplitude.norm() * g));
                self.nu_alpha = self.nu_alpha.max(t.nu);
            }
        }
        self.alpha_abs.push(abs);
        self.alpha_nu2.push(abs2);
        self.rho_alpha = self.rho_alpha.max(abs / self.cstar[k]);
    }

    /// The shakers' tones `(mode, class, amplitude re, im)`, each frequency classed after the
    /// actuators', and their forcing tones in the norm, `(nu, |p| max(Psi_j, 1 / s_j))`.
    fn push_shakers(&mut self, sys: &CrowdSystem, psi: &[f64], forcing: &mut Vec<(f64, f64)>) {
        for (j, md) in sys.modes.iter().enumerate() {
            let g = psi[j].max(self.inv_sig_mode[j]);
            for t in &md.shaker {
                let c = class_of(&mut self.classes, t.nu);
                self.shaker.push((j, c, t.amplitude.re, t.amplitude.im));
                if t.nu > 0.0 {
                    forcing.push((t.nu, t.amplitude.norm() * g));
                }
            }
        }
    }

    /// Slots: the people in contact (`contact[k]`) first, each part in the people's order;
    /// `perm`, `slot` and every per-person constant put in slot order.
    fn order_slots(&mut self, contact: &[bool]) {
        let (kk, m, layers) = (self.k, self.m, self.layers);
        let perm: Vec<usize> = (0..kk)
            .filter(|&k| contact[k])
            .chain((0..kk).filter(|&k| !contact[k]))
            .collect();
        self.slot = vec![0; kk];
        for (i, &k) in perm.iter().enumerate() {
            self.slot[k] = i;
        }
        let by_slot = |v: &Vec<f64>| -> Vec<f64> { perm.iter().map(|&k| v[k]).collect() };
        self.r2 = by_slot(&self.r2);
        self.d = by_slot(&self.d);
        self.inv_sigma = by_slot(&self.inv_sigma);
        self.cstar = by_slot(&self.cstar);
        self.tr_person = by_slot(&self.tr_person);
        self.alpha_abs = by_slot(&self.alpha_abs);
        self.alpha_nu2 = by_slot(&self.alpha_nu2);
        let rows = |v: &Vec<f64>, rows: usize| -> Vec<f64> {
            (0..rows)
                .flat_map(|r| perm.iter().map(move |&k| v[r * kk + k]))
                .collect()
        };
        self.phi = rows(&self.phi, m);
        self.mphi = rows(&self.mphi, m);
        self.are = rows(&self.are, layers);
        self.aim = rows(&self.aim, layers);
        self.acls = (0..layers)
            .flat_map(|r| {
                perm.iter()
                    .map(|&k| self.acls[r * kk + k])
                    .collect::<Vec<_>>()
            })
            .collect();
        self.perm = perm;
    }

    /// Swaps the people in slots `a` and `b` (every per-slot constant).
    pub fn swap_slots(&mut self, a: usize, b: usize) {
        if a == b {
            return;
        }
        let kk = self.k;
        for v in [
            &mut self.r2,
            &mut self.d,
            &mut self.inv_sigma,
            &mut self.cstar,
            &mut self.tr_person,
            &mut self.alpha_abs,
            &mut self.alpha_nu2,
        ] {
            v.swap(a, b);
        }
        for j in 0..self.m {
            self.phi.swap(j * kk + a, j * kk + b);
            self.mphi.swap(j * kk + a, j * kk + b);
        }
        for l in 0..self.layers {
            self.are.swap(l * kk + a, l * kk + b);
            self.aim.swap(l * kk + a, l * kk + b);
            self.acls.swap(l * kk + a, l * kk + b);
        }
        self.perm.swap(a, b);
        self.slot[self.perm[a]] = a;
        self.slot[self.perm[b]] = b;
    }

    /// `a_k(tau0)` and `a_k'(tau0)` of the person in `slot`, from the tones' phasors at
    /// `tau0` (`e^{i nu tau0}` per class).
    #[inline]
    pub fn actuator_at(&self, slot: usize, ere: &[f64], eim: &[f64]) -> (f64, f64) {
        let kk = self.k;
        if self.tones == Tones::Uniform {
            let (ar, ai) = (self.are[slot], self.aim[slot]);
            let (er, ei) = (ere[0], eim[0]);
            let nu = self.classes[0];
            return (ar * er - ai * ei, nu * (-ar * ei - ai * er));
        }
        let (mut a0, mut a1) = (0.0, 0.0);
        for l in 0..self.layers {
            let i = l * kk + slot;
            let (ar, ai, c) = (self.are[i], self.aim[i], self.acls[i]);
            let nu = self.classes[c];
            let (er, ei) = (ere[c], eim[c]);
            a0 += ar * er - ai * ei;
            // (i nu) e^{i nu tau0} = nu (-ei, er).
            a1 += nu * (-ar * ei - ai * er);
        }
        (a0, a1)
    }
}

/// The index of the tone frequency `nu` in `classes`, added where it is new.
#[inline]
fn class_of(classes: &mut Vec<f64>, nu: f64) -> usize {
    match classes.iter().position(|&c| c == nu) {
        Some(i) => i,
        None => {
            classes.push(nu);
            classes.len() - 1
        }
    }
}

/// `Psi_j = max_l |phi_lj| / sigma_l`: how strongly mode `j` reaches a person, in the norm.
fn mode_reach(sys: &CrowdSystem, wts: &Weights) -> Vec<f64> {
    let mut psi = vec![0.0f64; sys.modes.len()];
    for (k, per) in sys.people.iter().enumerate() {
        for (ps, ph) in psi.iter_mut().zip(&per.phi) {
            *ps = ps.max(ph.abs() / wts.sigma[k]);
        }
    }
    psi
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

/// `x^e` by repeated squaring (in bounds only, which carry a relative margin).
#[inline]
pub(crate) fn powu(mut x: f64, mut e: u32) -> f64 {
    let mut r = 1.0;
    while e > 0 {
        if e & 1 == 1 {
            r *= x;
        }
        x *= x;
        e >>= 1;
    }
    r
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

/// Error bounds over `[0, s]` (module docs, "The remainder"): `E_0 = e^{l s} (u + T s / (n+2))`,
/// `E_{m+1} = ||A|| E_m + r_m`, with `u = |X_{n+1}| s^{n+1}`, `T` the forcing tail and
/// `r_m = (n+1)^(m+1) u / s^(m+1) + (n+1)^(m) T / s^m`; derivatives up to `upto <= 6`.
pub(crate) fn error_bounds(p: &Params, n: usize, s: f64, x_next: f64, upto: usize) -> ErrorBounds {
    let mut b = ErrorBounds {
        e: [0.0; 7],
        direct: [0.0; 7],
    };
    if s <= 0.0 {
        return b;
    }
    let e = (n + 1) as u32;
    let f = INV_FACT[n + 1];
    let mut t = 0.0;
    for &(nu, a) in &p.bins {
        t += a * powu(nu * s, e) * f;
    }
    let ta = if p.nu_alpha > 0.0 {
        powu(p.nu_alpha * s, e) * f
    } else {
        0.0
    };
    // A relative margin for the rounding of these sums (each a few ulps).
    const MARGIN: f64 = 1.0 + 1e-12;
    let u = x_next * powu(s, e);
    b.e[0] = MARGIN * (p.growth * s).exp() * (u + t * s * INV[n + 2]);
    b.direct[0] = MARGIN * ta;
    let inv_s = 1.0 / s;
    let mut us = u * inv_s; // u / s^(m+1)
    let mut ts = t; // t / s^m
    let mut tas = ta;
    for mm in 0..upto.min(6) {
        let r = falling(n + 1, mm + 1) * us + falling(n + 1, mm) * ts;
        b.e[mm + 1] = MARGIN * (p.a_norm * b.e[mm] + r);
        us *= inv_s;
        ts *= inv_s;
        tas *= inv_s;
        b.direct[mm + 1] = MARGIN * falling(n + 1, mm + 1) * tas;
    }
    b
}

/// The coefficient buffers of one series, and the pass that fills them.
#[derive(Debug, Clone, Default)]
pub(crate) struct Coeffs {
    /// `Z_{k,n}` at `n * K + k`, `n = 0 ..= N_MAX + 3`.
    pub z: Vec<f64>,
    /// `H_{k,n}` (the coefficients of `h_k`) at `n * K + k`.
    pub h: Vec<f64>,
    /// `W_{j,n}` at `n * M + j`.
    pub w: Vec<f64>,
    /// `c_k H_{k,n}` of the last order.
    f: Vec<f64>,
    /// The actuators' terms of the current order, per person (the general path).
    a: Vec<f64>,
    /// Per frequency class, `e^{i nu tau0} (i nu)^n / n!` at the current order, and at order 0
    /// (the phasors).
    cre: Vec<f64>,
    cim: Vec<f64>,
    pub ere: Vec<f64>,
    pub eim: Vec<f64>,
    /// The crowd's force per mode.
    acc: Vec<f64>,
}

impl Coeffs {
    pub fn new(p: &Params) -> Coeffs {
        Coeffs {
            z: vec![0.0; ROWS * p.k],
            h: vec![0.0; ROWS * p.k],
            w: vec![0.0; (ROWS + 1) * p.m],
            f: vec![0.0; p.k],
            a: vec![0.0; p.k],
            cre: vec![0.0; p.classes.len()],
            cim: vec![0.0; p.classes.len()],
            ere: vec![0.0; p.classes.len()],
            eim: vec![0.0; p.classes.len()],
            acc: vec![0.0; p.m],
        }
    }

    /// The tones at order 0 from the phasors `e^{i nu tau0}`: one `sin_cos` per distinct
    /// frequency.
    pub fn load_tones(&mut self, p: &Params, tau0: f64) {
        for ((re, im), &nu) in self.cre.iter_mut().zip(self.cim.iter_mut()).zip(&p.classes) {
            let (s, c) = (nu * tau0).sin_cos();
            *re = c;
            *im = s;
        }
        self.ere.copy_from_slice(&self.cre);
        self.eim.copy_from_slice(&self.cim);
    }

    /// Swaps the initial rows (positions 0 and 1) of slots `a` and `b`.
    pub fn swap_initial(&mut self, kk: usize, a: usize, b: usize) {
        self.z.swap(a, b);
        self.z.swap(kk + a, kk + b);
    }

    /// The classes' terms advanced one order, to `n`: `c <- c (i nu) / n`.
    #[inline(always)]
    fn advance_tones(&mut self, p: &Params, n: usize) {
        let q = INV[n];
        for ((re, im), &nu) in self.cre.iter_mut().zip(self.cim.iter_mut()).zip(&p.classes) {
            let f = nu * q;
            let r = *re;
            *re = -*im * f;
            *im = r * f;
        }
    }

    /// `A_{k,n}` of the general path into `a`: `sum_l Re(alpha_kl c_{class, n})`.
    #[inline(always)]
    fn general_tones(&mut self, p: &Params, nc: usize) {
        let kk = p.k;
        let a = &mut self.a[..nc];
        a.iter_mut().for_each(|x| *x = 0.0);
        for l in 0..p.layers {
            let are = &p.are[l * kk..l * kk + nc];
            let aim = &p.aim[l * kk..l * kk + nc];
            let cls = &p.acls[l * kk..l * kk + nc];
            for (((x, &ar), &ai), &c) in a.iter_mut().zip(are).zip(aim).zip(cls) {
                *x += ar * self.cre[c] - ai * self.cim[c];
            }
        }
    }

    /// The first pass, from positions 0 and 1 (and the tones at order 0), over the `nc` people
    /// in contact: `H_0`, `W_2`; the tones then at order 1.
    pub fn init<const FORCED: bool>(&mut self, p: &Params, nc: usize) {
        super::simd::dispatch(
            nc,
            #[inline(always)]
            || self.init_body::<FORCED>(p, nc),
        )
    }

    #[inline(always)]
    fn init_body<const FORCED: bool>(&mut self, p: &Params, nc: usize) {
        let kk = p.k;
        let tones = if FORCED { p.tones } else { Tones::None };
        if tones == Tones::General {
            self.general_tones(p, nc);
        }
        let (cr, ci) = if tones == Tones::Uniform {
            (self.cre[0], self.cim[0])
        } else {
            (0.0, 0.0)
        };
        {
            let z0 = &self.z[..nc];
            let z1 = &self.z[kk..kk + nc];
            let h0 = &mut self.h[..nc];
            let f = &mut self.f[..nc];
            let (r2, d) = (&p.r2[..nc], &p.d[..nc]);
            let (are, aim, a) = (&p.are, &p.aim, &self.a[..nc]);
            for k in 0..nc {
                let act = match tones {
                    Tones::None => 0.0,
                    Tones::Uniform => are[k] * cr - aim[k] * ci,
                    Tones::General => a[k],
                };
                let hh = r2[k] * z0[k] + d[k] * z1[k] + act;
                h0[k] = hh;
                f[k] = hh;
            }
        }
        for j in 0..p.m {
            let mp = &p.mphi[j * kk..j * kk + nc];
            self.acc[j] = dot4(&self.f[..nc], mp);
        }
        self.next_w(p, 0, FORCED);
        if FORCED {
            self.advance_tones(p, 1);
        }
    }

    /// `W_{j,n+2}` from the crowd force of order `n` (in `acc`) and the shaker (tones at order
    /// `n`).
    #[inline(always)]
    fn next_w(&mut self, p: &Params, n: usize, forced: bool) {
        let m = p.m;
        let np1 = (n + 1) as f64;
        let inv = INV_NN[n];
        let base = n * m;
        let shake = forced && !p.shaker.is_empty();
        for j in 0..m {
            let mut force = self.acc[j];
            if shake {
                for &(jj, c, re, im) in &p.shaker {
                    if jj == j {
                        force += re * self.cre[c] - im * self.cim[c];
                    }
                }
            }
            let (w0, w1) = (self.w[base + j], self.w[base + m + j]);
            self.w[base + 2 * m + j] = (-p.damp[j] * np1 * w1 - p.beta2[j] * w0 + force) * inv;
        }
    }

    /// Orders `from ..= to` of `Coeffs::step`, dispatched once: for up to 4 modes, no shaker
    /// and no actuator or one tone per person at one frequency (the common case), by one loop
    /// with everything per order inline ([`Coeffs::run`]); otherwise order by order.
    pub fn steps<const FORCED: bool>(&mut self, p: &Params, nc: usize, from: usize, to: usize) {
        let tones = if FORCED { p.tones } else { Tones::None };
        let plain = !FORCED || p.shaker.is_empty();
        match (plain, p.m, tones) {
            (true, 0, Tones::None) => self.run::<0, 0>(p, nc, from, to, FORCED),
            (true, 1, Tones::None) => self.run::<1, 0>(p, nc, from, to, FORCED),
            (true, 2, Tones::None) => self.run::<2, 0>(p, nc, from, to, FORCED),
            (true, 3, Tones::None) => self.run::<3, 0>(p, nc, from, to, FORCED),
            (true, 4, Tones::None) => self.run::<4, 0>(p, nc, from, to, FORCED),
            (true, 0, Tones::Uniform) => self.run::<0, 1>(p, nc, from, to, FORCED),
            (true, 1, Tones::Uniform) => self.run::<1, 1>(p, nc, from, to, FORCED),
            (true, 2, Tones::Uniform) => self.run::<2, 1>(p, nc, from, to, FORCED),
            (true, 3, Tones::Uniform) => self.run::<3, 1>(p, nc, from, to, FORCED),
            (true, 4, Tones::Uniform) => self.run::<4, 1>(p, nc, from, to, FORCED),
            // Order by order, dispatched once for all the orders (not once per order).
            _ => super::simd::dispatch(
                nc,
                #[inline(always)]
                || {
                    for n in from..=to {
                        self.step::<FORCED>(p, nc, n);
                    }
                },
            ),
        }
    }

    /// [`Coeffs::steps`] for `M = MM`, no shaker, and tones none (`T = 0`) or uniform (`T = 1`,
    /// class 0 only): the pass over the people, the modes' `W_{n+3}` and the tone's advance, per
    /// order, with the data hoisted out of the loop.
    fn run<const MM: usize, const T: u8>(
        &mut self,
        p: &Params,
        nc: usize,
        from: usize,
        to: usize,
        forced: bool,
    ) {
        super::simd::dispatch(
            nc,
            #[inline(always)]
            || self.run_body::<MM, T>(p, nc, from, to, forced),
        )
    }

    #[inline(always)]
    fn run_body<const MM: usize, const T: u8>(
        &mut self,
        p: &Params,
        nc: usize,
        from: usize,
        to: usize,
        forced: bool,
    ) {
        let kk = p.k;
        let mut damp = [0.0f64; MM];
        let mut beta2 = [0.0f64; MM];
        damp.copy_from_slice(&p.damp[..MM]);
        beta2.copy_from_slice(&p.beta2[..MM]);
        let (mut cr, mut ci, nu) = if T == 1 {
            (self.cre[0], self.cim[0], p.classes[0])
        } else {
            (0.0, 0.0, 0.0)
        };
        for n in from..=to {
            if nc < SMALL {
                self.pass_small::<MM, T>(p, nc, n, forced, cr, ci);
            } else {
                self.pass::<MM, T>(p, nc, n, forced);
            }
            // W_{n+3} (module docs, "The recursion"), the crowd force in `acc`.
            let np2 = (n + 2) as f64;
            let inv = INV_NN[n + 1];
            let base = (n + 1) * MM;
            let w = &mut self.w[base..base + 3 * MM];
            for j in 0..MM {
                w[2 * MM + j] = (-damp[j] * np2 * w[MM + j] - beta2[j] * w[j] + self.acc[j]) * inv;
            }
            if T == 1 {
                let q = nu * INV[n + 2];
                let r = cr;
                cr = -ci * q;
                ci = r * q;
                self.cre[0] = cr;
                self.cim[0] = ci;
            }
        }
        let _ = kk;
    }

    /// The pass over a few people in contact (`nc < SMALL`): one fused loop.
    #[inline(always)]
    fn pass_small<const MM: usize, const T: u8>(
        &mut self,
        p: &Params,
        nc: usize,
        n: usize,
        forced: bool,
        cr: f64,
        ci: f64,
    ) {
        let kk = p.k;
        let inv = INV_NN[n];
        let np2 = (n + 2) as f64;
        let grav = if forced && n == 0 { -inv } else { 0.0 };
        let mut wrow = [0.0f64; MM];
        wrow.copy_from_slice(&self.w[(n + 2) * MM..(n + 3) * MM]);
        let (lo, hi) = self.z.split_at_mut((n + 2) * kk);
        let z1 = &lo[(n + 1) * kk..(n + 1) * kk + nc];
        let z2 = &mut hi[..nc];
        let h1 = &mut self.h[(n + 1) * kk..(n + 1) * kk + nc];
        let f = &mut self.f[..nc];
        let (r2, d) = (&p.r2[..nc], &p.d[..nc]);
        // Every per-person row cut to the `nc` people first, so that the loop indexes slices of
        // one length and carries no bounds check.
        let phi: [&[f64]; MM] = std::array::from_fn(|j| &p.phi[j * kk..j * kk + nc]);
        let mphi: [&[f64]; MM] = std::array::from_fn(|j| &p.mphi[j * kk..j * kk + nc]);
        let (are, aim) = if T == 1 {
            (&p.are[..nc], &p.aim[..nc])
        } else {
            (&r2[..0], &r2[..0])
        };
        let mut acc = [0.0f64; MM];
        for k in 0..nc {
            let mut zz = grav - f[k] * inv;
            for j in 0..MM {
                zz -= phi[j][k] * wrow[j];
            }
            z2[k] = zz;
            let act = if T == 1 {
                are[k] * cr - aim[k] * ci
            } else {
                0.0
            };
            let hh = r2[k] * z1[k] + d[k] * np2 * zz + act;
            h1[k] = hh;
            f[k] = hh;
            for j in 0..MM {
                acc[j] += mphi[j][k] * hh;
            }
        }
        self.acc[..MM].copy_from_slice(&acc);
    }

    /// One order (module docs, "The recursion"): from `Z_{n+1}`, `W_{n+2}`, `f = H_n` and the
    /// tones at order `n + 1`, it forms `Z_{n+2}`, `H_{n+1}` of the `nc` people in contact and
    /// `W_{n+3}`, and moves the tones to order `n + 2`. One pass over the people in contact.
    #[inline(always)]
    fn step<const FORCED: bool>(&mut self, p: &Params, nc: usize, n: usize) {
        let tones = if FORCED { p.tones } else { Tones::None };
        if tones == Tones::General {
            self.general_tones(p, nc);
        }
        match (p.m, tones) {
            (0, Tones::None) => self.pass::<0, 0>(p, nc, n, FORCED),
            (0, Tones::Uniform) => self.pass::<0, 1>(p, nc, n, FORCED),
            (0, Tones::General) => self.pass::<0, 2>(p, nc, n, FORCED),
            (1, Tones::None) => self.pass::<1, 0>(p, nc, n, FORCED),
            (1, Tones::Uniform) => self.pass::<1, 1>(p, nc, n, FORCED),
            (1, Tones::General) => self.pass::<1, 2>(p, nc, n, FORCED),
            (2, Tones::None) => self.pass::<2, 0>(p, nc, n, FORCED),
            (2, Tones::Uniform) => self.pass::<2, 1>(p, nc, n, FORCED),
            (2, Tones::General) => self.pass::<2, 2>(p, nc, n, FORCED),
            (3, Tones::None) => self.pass::<3, 0>(p, nc, n, FORCED),
            (3, Tones::Uniform) => self.pass::<3, 1>(p, nc, n, FORCED),
            (3, Tones::General) => self.pass::<3, 2>(p, nc, n, FORCED),
            (4, Tones::None) => self.pass::<4, 0>(p, nc, n, FORCED),
            (4, Tones::Uniform) => self.pass::<4, 1>(p, nc, n, FORCED),
            (4, Tones::General) => self.pass::<4, 2>(p, nc, n, FORCED),
            _ => self.pass_dyn(p, nc, n, FORCED, tones),
        }
        self.next_w(p, n + 1, FORCED);
        if FORCED {
            self.advance_tones(p, n + 2);
        }
    }

    /// The pass over the people in contact with `M = MM` and the tones' path `T` (0 none,
    /// 1 uniform, 2 general) known at compile time: for each, `Z_{n+2}` and `H_{n+1}`, then the
    /// crowd force on each mode (in four interleaved partial sums: a fixed order, the same bits
    /// whatever the machine's vector width). Plain loops over slices, each vectorised.
    #[inline(always)]
    fn pass<const MM: usize, const T: u8>(
        &mut self,
        p: &Params,
        nc: usize,
        n: usize,
        forced: bool,
    ) {
        let kk = p.k;
        let inv = INV_NN[n];
        let np2 = (n + 2) as f64;
        let grav = if forced && n == 0 { -inv } else { 0.0 };
        let mut wrow = [0.0f64; MM];
        wrow.copy_from_slice(&self.w[(n + 2) * MM..(n + 3) * MM]);
        let (lo, hi) = self.z.split_at_mut((n + 2) * kk);
        let z1 = &lo[(n + 1) * kk..(n + 1) * kk + nc];
        let z2 = &mut hi[..nc];
        let h1 = &mut self.h[(n + 1) * kk..(n + 1) * kk + nc];
        let f = &mut self.f[..nc];
        // Z_{n+2} = (-delta_n0 - H_n) / ((n+1)(n+2)) - sum_j phi_kj W_{j,n+2}.
        if MM == 0 {
            z_pass0(z2, f, grav, inv);
        } else {
            z_pass(z2, f, &p.phi[..nc], grav, inv, wrow[0]);
            for (j, &wj) in wrow.iter().enumerate().skip(1) {
                z_more(z2, &p.phi[j * kk..j * kk + nc], wj);
            }
        }
        // H_{n+1} = r^2 Z_{n+1} + 2 gamma r (n+2) Z_{n+2} + A_{n+1}.
        let (r2, d) = (&p.r2[..nc], &p.d[..nc]);
        match T {
            1 => h_pass_uniform(
                h1,
                f,
                z1,
                z2,
                r2,
                d,
                &p.are[..nc],
                &p.aim[..nc],
                np2,
                self.cre[0],
                self.cim[0],
            ),
            2 => h_pass_general(h1, f, z1, z2, r2, d, &self.a[..nc], np2),
            _ => h_pass_free(h1, f, z1, z2, r2, d, np2),
        }
        for j in 0..MM {
            self.acc[j] = dot4(&self.f[..nc], &p.mphi[j * kk..j * kk + nc]);
        }
    }

    /// The pass for any `M` (more than 4 modes).
    #[inline(always)]
    fn pass_dyn(&mut self, p: &Params, nc: usize, n: usize, forced: bool, tones: Tones) {
        let (kk, m) = (p.k, p.m);
        let inv = INV_NN[n];
        let np2 = (n + 2) as f64;
        let grav = if forced && n == 0 { -inv } else { 0.0 };
        let (lo, hi) = self.z.split_at_mut((n + 2) * kk);
        let z1 = &lo[(n + 1) * kk..(n + 1) * kk + nc];
        let z2 = &mut hi[..nc];
        let f = &mut self.f[..nc];
        let wrow = &self.w[(n + 2) * m..(n + 3) * m];
        for (k, (z, fk)) in z2.iter_mut().zip(f.iter()).enumerate() {
            let mut zz = grav - fk * inv;
            for (j, wj) in wrow.iter().enumerate() {
                zz -= p.phi[j * kk + k] * wj;
            }
            *z = zz;
        }
        let h1 = &mut self.h[(n + 1) * kk..(n + 1) * kk + nc];
        let (r2, d) = (&p.r2[..nc], &p.d[..nc]);
        for k in 0..nc {
            let act = match tones {
                Tones::None => 0.0,
                Tones::Uniform => p.are[k] * self.cre[0] - p.aim[k] * self.cim[0],
                Tones::General => self.a[k],
            };
            let hh = r2[k] * z1[k] + d[k] * np2 * z2[k] + act;
            h1[k] = hh;
            f[k] = hh;
        }
        for j in 0..m {
            let mp = &p.mphi[j * kk..j * kk + nc];
            self.acc[j] = dot4(&self.f[..nc], mp);
        }
    }

    /// `|X_i|_w` for `i = n .. n + C - 1` (`C <= 3`) in one pass over the people in contact (see
    /// [`Coeffs::xnorm`]; `flight` as there).
    pub fn xnorms<const C: usize>(
        &self,
        p: &Params,
        nc: usize,
        n: usize,
        flight: bool,
    ) -> [f64; C] {
        super::simd::dispatch(
            nc,
            #[inline(always)]
            || self.xnorms_body::<C>(p, nc, n, flight),
        )
    }

    #[inline(always)]
    fn xnorms_body<const C: usize>(
        &self,
        p: &Params,
        nc: usize,
        n: usize,
        flight: bool,
    ) -> [f64; C] {
        let (kk, m) = (p.k, p.m);
        // a[i] = max |Z_{n+i}|, b[i] = max |Z_{n+i}| / sigma, rows n ..= n + C.
        let mut a = [0.0f64; 4];
        let mut b = [0.0f64; 4];
        if nc < SMALL {
            let mut bad = false;
            for r in 0..=C {
                let row = &self.z[(n + r) * kk..(n + r) * kk + nc];
                let (mut x, mut y) = (0.0f64, 0.0f64);
                for (v, is) in row.iter().zip(&p.inv_sigma[..nc]) {
                    let u = v.abs();
                    let w = u * is;
                    x = if u > x { u } else { x };
                    y = if w > y { w } else { y };
                    bad |= u.is_nan();
                }
                a[r] = x;
                b[r] = y;
            }
            if bad {
                return [f64::NAN; C];
            }
        } else {
            // In four lanes each (`absmax`): a maximum is exact, so the lanes give the same bits.
            for r in 0..=C {
                let row = &self.z[(n + r) * kk..(n + r) * kk + nc];
                a[r] = absmax(row);
                b[r] = absmax_scaled(row, &p.inv_sigma[..nc]);
                if a[r].is_nan() || b[r].is_nan() {
                    return [f64::NAN; C];
                }
            }
        }
        let mut out = [0.0f64; C];
        for (i, o) in out.iter_mut().enumerate() {
            let np1 = (n + i + 1) as f64;
            let mut v = a[i].max(np1 * b[i + 1]);
            let (mut wa, mut wb) = (0.0f64, 0.0f64);
            for j in 0..m {
                let x = self.w[(n + i) * m + j].abs();
                let y = self.w[(n + i + 1) * m + j].abs();
                if x.is_nan() || y.is_nan() {
                    return [f64::NAN; C];
                }
                v = v.max(x).max(np1 * y * p.inv_sig_mode[j]);
                wa = wa.max(x);
                wb = wb.max(y);
            }
            if flight && nc < kk {
                debug_assert!(n + i >= 3);
                v = v.max(p.phi_abs * wa).max(np1 * p.phi_sig * wb);
            }
            *o = v;
        }
        out
    }

    /// `|X_n|_w = max(|Z_n|, (n+1) |Z_{n+1}| / sigma, |W_n|, (n+1) |W_{n+1}| / s)` over the
    /// people in contact and the modes; with `flight`, the people in flight too, through
    /// `|Z_{k,n}| <= sum_j |phi_kj| |W_{j,n}|` (valid for `n >= 3`, where their parabola has no
    /// term).
    pub fn xnorm(&self, p: &Params, nc: usize, n: usize, flight: bool) -> f64 {
        super::simd::dispatch(
            nc,
            #[inline(always)]
            || self.xnorm_body(p, nc, n, flight),
        )
    }

    #[inline(always)]
    fn xnorm_body(&self, p: &Params, nc: usize, n: usize, flight: bool) -> f64 {
        let (kk, m) = (p.k, p.m);
        let np1 = (n + 1) as f64;
        let (a, b) = if nc < SMALL {
            let (mut a, mut b) = (0.0f64, 0.0f64);
            for i in 0..nc {
                let (u, v) = (
                    self.z[n * kk + i].abs(),
                    self.z[(n + 1) * kk + i].abs() * p.inv_sigma[i],
                );
                if u.is_nan() || v.is_nan() {
                    return f64::NAN;
                }
                a = a.max(u);
                b = b.max(v);
            }
            (a, b)
        } else {
            (
                absmax(&self.z[n * kk..n * kk + nc]),
                absmax_scaled(&self.z[(n + 1) * kk..(n + 1) * kk + nc], &p.inv_sigma[..nc]),
            )
        };
        if a.is_nan() || b.is_nan() {
            return f64::NAN;
        }
        let mut out = a.max(np1 * b);
        let (mut wa, mut wb) = (0.0f64, 0.0f64);
        for j in 0..m {
            let a = self.w[n * m + j].abs();
            let b = self.w[(n + 1) * m + j].abs();
            if a.is_nan() || b.is_nan() {
                return f64::NAN;
            }
            out = out.max(a).max(np1 * b * p.inv_sig_mode[j]);
            wa = wa.max(a);
            wb = wb.max(b);
        }
        if flight && nc < kk {
            debug_assert!(n >= 3);
            out = out.max(p.phi_abs * wa).max(np1 * p.phi_sig * wb);
        }
        out
    }
}

// The loops of the pass, as functions of slices: their arguments do not alias, which lets the
// compiler vectorise them without run-time overlap checks.

/// `z = grav - f inv - phi w`.
#[inline(always)]
fn z_pass(z: &mut [f64], f: &[f64], phi: &[f64], grav: f64, inv: f64, w: f64) {
    for ((z, fk), ph) in z.iter_mut().zip(f).zip(phi) {
        *z = grav - fk * inv - ph * w;
    }
}

/// `z = grav - f inv` (no modes).
#[inline(always)]
fn z_pass0(z: &mut [f64], f: &[f64], grav: f64, inv: f64) {
    for (z, fk) in z.iter_mut().zip(f) {
        *z = grav - fk * inv;
    }
}

/// `z -= phi w`.
#[inline(always)]
fn z_more(z: &mut [f64], phi: &[f64], w: f64) {
    for (z, ph) in z.iter_mut().zip(phi) {
        *z -= ph * w;
    }
}

/// `h = f = r2 z1 + d (n+2) z2 + Re(alpha c_n)`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn h_pass_uniform(
    h: &mut [f64],
    f: &mut [f64],
    z1: &[f64],
    z2: &[f64],
    r2: &[f64],
    d: &[f64],
    are: &[f64],
    aim: &[f64],
    np2: f64,
    cr: f64,
    ci: f64,
) {
    let n = h.len();
    let (f, z1, z2, r2, d, are, aim) = (
        &mut f[..n],
        &z1[..n],
        &z2[..n],
        &r2[..n],
        &d[..n],
        &are[..n],
        &aim[..n],
    );
    for k in 0..n {
        let hh = r2[k] * z1[k] + d[k] * np2 * z2[k] + (are[k] * cr - aim[k] * ci);
        h[k] = hh;
        f[k] = hh;
    }
}

/// `h = f = r2 z1 + d (n+2) z2 + a`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn h_pass_general(
    h: &mut [f64],
    f: &mut [f64],
    z1: &[f64],
    z2: &[f64],
    r2: &[f64],
    d: &[f64],
    a: &[f64],
    np2: f64,
) {
    let n = h.len();
    let (f, z1, z2, r2, d, a) = (&mut f[..n], &z1[..n], &z2[..n], &r2[..n], &d[..n], &a[..n]);
    for k in 0..n {
        let hh = r2[k] * z1[k] + d[k] * np2 * z2[k] + a[k];
        h[k] = hh;
        f[k] = hh;
    }
}

/// `h = f = r2 z1 + d (n+2) z2`.
#[inline(always)]
fn h_pass_free(
    h: &mut [f64],
    f: &mut [f64],
    z1: &[f64],
    z2: &[f64],
    r2: &[f64],
    d: &[f64],
    np2: f64,
) {
    let n = h.len();
    let (f, z1, z2, r2, d) = (&mut f[..n], &z1[..n], &z2[..n], &r2[..n], &d[..n]);
    for k in 0..n {
        let hh = r2[k] * z1[k] + d[k] * np2 * z2[k];
        h[k] = hh;
        f[k] = hh;
    }
}

/// `max_k |x_k|` (NaN if any is NaN), in four lanes.
#[inline(always)]
pub(crate) fn absmax(x: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let mut s = [0.0f64; 4];
    let mut ch = x.chunks_exact(4);
    for c in &mut ch {
        for l in 0..4 {
            let v = c[l].abs();
            m[l] = if v > m[l] { v } else { m[l] };
            s[l] += v;
        }
    }
    for (l, v) in ch.remainder().iter().enumerate() {
        let v = v.abs();
        m[l] = if v > m[l] { v } else { m[l] };
        s[l] += v;
    }
    // A sum of absolute values is NaN only if one of them is.
    if (s[0] + s[1] + s[2] + s[3]).is_nan() {
        return f64::NAN;
    }
    m[0].max(m[1]).max(m[2].max(m[3]))
}

/// `max_k |x_k| w_k` (NaN if any is NaN), in four lanes.
#[inline(always)]
pub(crate) fn absmax_scaled(x: &[f64], w: &[f64]) -> f64 {
    let n = x.len();
    let w = &w[..n];
    let mut m = [0.0f64; 4];
    let mut s = [0.0f64; 4];
    let mut xc = x.chunks_exact(4);
    let mut wc = w.chunks_exact(4);
    for (c, d) in (&mut xc).zip(&mut wc) {
        for l in 0..4 {
            let v = c[l].abs() * d[l];
            m[l] = if v > m[l] { v } else { m[l] };
            s[l] += v;
        }
    }
    for (l, (v, d)) in xc.remainder().iter().zip(wc.remainder()).enumerate() {
        let v = v.abs() * d;
        m[l] = if v > m[l] { v } else { m[l] };
        s[l] += v;
    }
    if (s[0] + s[1] + s[2] + s[3]).is_nan() {
        return f64::NAN;
    }
    m[0].max(m[1]).max(m[2].max(m[3]))
}

/// One step of Horner's rule for positions and velocities at once: `a = a s + x`,
/// `b = b s + q y`.
#[inline(always)]
pub(crate) fn horner2(a: &mut [f64], b: &mut [f64], x: &[f64], y: &[f64], s: f64, q: f64) {
    let n = a.len();
    let (b, x, y) = (&mut b[..n], &x[..n], &y[..n]);
    for k in 0..n {
        a[k] = a[k] * s + x[k];
        b[k] = b[k] * s + q * y[k];
    }
}

/// One row of the search's one-pass bound for people in contact (`g = h`): `t = g p` with
/// `p = p1` where `g > 0`, `p0` elsewhere; `bound += t`, `abs += |t|`.
pub(crate) fn bound_row(bound: &mut [f64], abs: &mut [f64], row: &[f64], p1: f64, p0: f64) {
    let n = bound.len();
    let (abs, row) = (&mut abs[..n], &row[..n]);
    for k in 0..n {
        let g = row[k];
        let t = g * if g > 0.0 { p1 } else { p0 };
        bound[k] += t;
        abs[k] += t.abs();
    }
}

/// The data of [`flight_pass`] that do not vary from person to person.
pub(crate) struct FlightCommon<const MM: usize> {
    pub tau0: f64,
    pub s0: f64,
    pub s1: f64,
    /// `W_{j,0}`, `W_{j,1}`, `W_{j,2}` and the modes' spreads (`w`, `w'`).
    pub w0: [f64; MM],
    pub w1: [f64; MM],
    pub w2: [f64; MM],
    pub dw: [f64; MM],
    pub dv: [f64; MM],
    /// The uniform tone's phasor `e^{i nu tau0}` and frequency (zero without actuators).
    pub er: f64,
    pub ei: f64,
    pub nu: f64,
}

/// The flight bound of the module docs ("The search") for every person in flight at once, for
/// `M = MM` and tones none or uniform (`are`, `aim` all zero without actuators): into `out`,
/// `low - 64 eps terms`, positive where the person is proved to stay in flight on `[s0, s1]`
/// (NaN clears nobody). `SeriesFlow::flight_cleared` is the same bound for one person.
#[allow(clippy::too_many_arguments)]
pub(crate) fn flight_pass<const MM: usize>(
    out: &mut [f64],
    fl_t: &[f64],
    fl_u: &[f64],
    fl_v: &[f64],
    r2: &[f64],
    d: &[f64],
    alpha_nu2: &[f64],
    are: &[f64],
    aim: &[f64],
    phi: [&[f64]; MM],
    c: &FlightCommon<MM>,
) {
    let n = out.len();
    let (fl_t, fl_u, fl_v, r2, d, alpha_nu2, are, aim) = (
        &fl_t[..n],
        &fl_u[..n],
        &fl_v[..n],
        &r2[..n],
        &d[..n],
        &alpha_nu2[..n],
        &are[..n],
        &aim[..n],
    );
    let phi: [&[f64]; MM] = std::array::from_fn(|j| &phi[j][..n]);
    let (s0, s1) = (c.s0, c.s1);
    let sq = (1.0 + s1) * (1.0 + s1);
    for i in 0..n {
        let dt = c.tau0 - fl_t[i];
        let u0 = fl_u[i] + fl_v[i] * dt - 0.5 * dt * dt;
        let v0 = fl_v[i] - dt;
        let (mut za, mut zb, mut zd) = (u0, v0, -1.0);
        let (mut spread, mut size) = (0.0, 0.0);
        for j in 0..MM {
            let ph = phi[j][i];
            za -= ph * c.w0[j];
            zb -= ph * c.w1[j];
            zd -= ph * 2.0 * c.w2[j];
            spread += ph.abs() * (r2[i] * c.dw[j] + d[i] * c.dv[j]);
            size += ph.abs() * (c.w0[j].abs() + c.w1[j].abs() + 2.0 * c.w2[j].abs());
        }
        let a0 = are[i] * c.er - aim[i] * c.ei;
        let a1 = c.nu * (-are[i] * c.ei - aim[i] * c.er);
        let q0 = r2[i] * (za + zb * s0 - 0.5 * s0 * s0) + d[i] * (zb + zd * s0) + a0 + a1 * s0;
        let q1 = r2[i] * (za + zb * s1 - 0.5 * s1 * s1) + d[i] * (zb + zd * s1) + a0 + a1 * s1;
        let curv = 0.5 * alpha_nu2[i] * s1 * s1;
        let low = (if q0 < q1 { q0 } else { q1 }) - spread - curv;
        let terms = (r2[i] + d[i]) * (u0.abs() + v0.abs() + size + 1.0) * sq
            + spread
            + (a0.abs() + a1.abs() * s1)
            + curv;
        out[i] = low - 64.0 * TOL_BOUND * terms;
    }
}

/// The unit roundoff, for the bounds' rounding allowances.
const TOL_BOUND: f64 = f64::EPSILON / 2.0;

/// `sum_k a_k b_k` in four interleaved partial sums (a fixed order).
#[inline(always)]
fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let mut ac = a.chunks_exact(4);
    let mut bc = b.chunks_exact(4);
    for (x, y) in (&mut ac).zip(&mut bc) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    for (i, (x, y)) in ac.remainder().iter().zip(bc.remainder()).enumerate() {
        s[i] += x * y;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}
