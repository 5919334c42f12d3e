//! Jumping load factors (DLFs) of a group's contact force, the half-sine closed form, the
//! drop-out ratio, and the calibration of a jumper's actuator on a rigid floor.
//!
//! # DLFs
//!
//! The contact force of one person of group `k`, in body weights and positive upward (the push
//! of the floor on the person), is `F_k / (m_k g) = -f_k = -min(0, h_k)`. Over a whole number
//! `P` of periods `T = 2 pi / Omega` of a steady motion it is written as
//!
//! ```text
//! -f_k(tau) = r_0 + sum_n r_n cos(n Omega tau + phi_n),   r_n e^{i phi_n} = a_n - i b_n,
//! a_n = 2/(P T) int -f_k cos(n Omega tau) dtau,  b_n = 2/(P T) int -f_k sin(n Omega tau) dtau,
//! ```
//!
//! where `Omega` is the group's own jumping rate (`Omega_k = rate_k Omega`, the base rate times
//! the group's multiple, where a scenario gives the group a rate of its own), and the DLFs are
//! the amplitudes `r_n` (the phase convention is the model's,
//! `amplitude cos(n Omega tau + phase)`). On a periodic orbit `u_k'' = -1 - f_k` integrates to
//! `u_k'(P T) - u_k'(0) = 0`, so `r_0 = 1` exactly: the mean force balances the weight, a check
//! of the steady state ([`Dlfs::mean`]).
//!
//! The integrals are exact up to rounding: `f_k` vanishes in flight, and in a contact segment
//! it is `h_k` of the exact mode flow, a smooth sum of exponentials and harmonics, so a
//! 20-point Gauss-Legendre rule on pieces short against every time scale converges
//! geometrically; each segment (a forcing period at a time) is integrated with `m` and `2m`
//! pieces, doubling until the two agree to `1e-14` relative, or to the integrand's own rounding
//! (at most `1e-8` relative: an exact flow evaluated far from its start carries some;
//! [`fourier_integrals`]).
//!
//! # The half-sine pulse
//!
//! A contact force `F(t) = F_p sin(pi t / (alpha T))` for `0 <= t <= alpha T`, zero for the rest
//! of the period, has mean `F_p (2/pi) alpha`, so a mean of one body weight needs
//! `F_p = pi / (2 alpha)`. With `s = t / (alpha T)` and `theta = n Omega alpha T = 2 pi n alpha`,
//!
//! ```text
//! c_n = (2/T) int_0^{alpha T} F(t) e^{-i n Omega t} dt = 2 alpha F_p int_0^1 sin(pi s) e^{-i theta s} ds
//! int_0^1 sin(pi s) e^{-i theta s} ds = pi (1 + e^{-i theta}) / (pi^2 - theta^2)
//!                                     = 2 pi cos(theta/2) e^{-i theta/2} / (pi^2 - theta^2)
//! c_n = 2 cos(n pi alpha) / (1 - (2 n alpha)^2) e^{-i n pi alpha}
//! ```
//!
//! so `r_n = |c_n| = 2 |cos(n pi alpha)| / |1 - (2 n alpha)^2|` (the formula of Bachmann &
//! Ammann 1987 and Ellis & Ji for a half-sine pulse), with the limit `r_n = pi / 2` where
//! `2 n alpha = 1`. For `alpha = 1/3`: `r_1 = 1.8`, `r_2 = 9/7 = 1.2857`, `r_3 = 2/3`,
//! the "1.8, 1.3, 0.7" the guidance quotes; for `alpha = 1/2`: `r_1 = pi/2`, `r_2 = 2/3`,
//! `r_3 = 0`. [`half_sine`] gives `c_n` (amplitude and phase of a pulse starting at `t = 0`).
//!
//! # Calibration
//!
//! [`calibrate`] puts one person `(r, gamma)` on a rigid floor (`mu = 0`, no shaker, so the
//! structure stays at `w = 0`) with the actuator `a(tau) = A cos(Omega tau)` and finds `A` whose
//! stable period-1 jumping has a target contact ratio, jump height, or DLFs: a scan of `A`
//! (each steady state by transients, then Newton on the period-1 orbit, checked stable and of
//! minimal period 1), a bracket of the target, then the Illinois false-position method
//! (contact ratio, height) or golden-section least squares (DLFs).

use crate::analysis::orbit::{Orbit, find};
use crate::analysis::section::map_n;
use crate::engine::linear::LinearFlow;
use crate::engine::propagate::{HybridEvent, HybridObserver, HybridPropagator};
use crate::engine::system::Contact;
use crate::engine::system::{Hybrid, ModeFlow};
use crate::engine::watch::Unwatched;
use crate::error::{Error, Result};
use crate::models::jumper_structure::{CoupledParams, Group, Harmonic, JumperStructure, Structure};
use num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// The order of the Gauss-Legendre rule of [`fourier_integrals`].
pub const GAUSS_ORDER: usize = 20;

/// The relative agreement of two pieces counts that ends the doubling in [`fourier_integrals`].
pub const QUADRATURE_TOL: f64 = 1e-14;

/// The largest relative change between the first two piece counts (or one no longer falling
/// with more pieces) that [`fourier_integrals`] takes for the rounding of the integrand itself.
pub const NOISE_TOL: f64 = 1e-8;

fn gauss_legendre() -> &'static [(f64, f64); GAUSS_ORDER] {
    static RULE: OnceLock<[(f64, f64); GAUSS_ORDER]> = OnceLock::new();
    RULE.get_or_init(|| {
        let n = GAUSS_ORDER;
        let mut rule = [(0.0, 0.0); GAUSS_ORDER];
        for (i, slot) in rule.iter_mut().enumerate() {
            // Newton on P_n from the Chebyshev-like first guess.
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for j in 2..=n {
                    let jf = j as f64;
                    let p2 = ((2.0 * jf - 1.0) * x * p1 - (jf - 1.0) * p0) / jf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            *slot = (x, 2.0 / ((1.0 - x * x) * dp * dp));
        }
        rule
    })
}

/// `int_a^b g`, `int_a^b g cos(n omega tau)` and `int_a^b g sin(n omega tau)` for
/// `n = 1..=harmonics`: `cos[0]` is `int g`, `cos[n]`, `sin[n]` the harmonics (`sin[0] = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct FourierSums {
    /// `int g cos(n omega tau)`, `n = 0..=harmonics`.
    pub cos: Vec<f64>,
    /// `int g sin(n omega tau)`, `n = 0..=harmonics`.
    pub sin: Vec<f64>,
    /// The number of pieces the accepted value used.
    pub pieces: usize,
}

fn sums_on_pieces(
    g: &mut impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    omega: f64,
    harmonics: usize,
    pieces: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut c = vec![0.0; harmonics + 1];
    let mut s = vec![0.0; harmonics + 1];
    let h = (b - a) / pieces as f64;
    for p in 0..pieces {
        let lo = a + p as f64 * h;
        let hi = if p + 1 == pieces { b } else { lo + h };
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        for &(xi, wi) in gauss_legendre() {
            let t = mid + half * xi;
            let v = g(t) * wi * half;
            c[0] += v;
            // cos/sin(n omega t) by the recurrence of the first harmonic (error ~ n eps).
            let (s1, c1) = (omega * t).sin_cos();
            let (mut cn, mut sn) = (1.0, 0.0);
            for n in 1..=harmonics {
                let cn1 = cn * c1 - sn * s1;
                sn = sn * c1 + cn * s1;
                cn = cn1;
                c[n] += v * cn;
                s[n] += v * sn;
            }
        }
    }
    (c, s)
}

/// The Fourier integrals of `g` over `[a, b]` ([`FourierSums`]) by a 20-point Gauss-Legendre
/// rule on equal pieces no longer than `max_piece`, the number of pieces doubled until two
/// successive values agree to [`QUADRATURE_TOL`] relative to the largest of the values, or to
/// `QUADRATURE_TOL (b - a)` absolute (the integrand a force in body weights), or to the rounding
/// of the sums, or to [`NOISE_TOL`] at the first doubling (the integrand's own rounding), at
/// most 2^14 pieces.
///
/// `g` must be smooth on `[a, b]` (a contact segment of one mode flow is). Fails with
/// [`Error::Quadrature`] when the doubling does not settle.
pub fn fourier_integrals(
    mut g: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    omega: f64,
    harmonics: usize,
    max_piece: f64,
) -> Result<FourierSums> {
    if b <= a {
        return Ok(FourierSums {
            cos: vec![0.0; harmonics + 1],
            sin: vec![0.0; harmonics + 1],
            pieces: 0,
        });
    }
    let mut pieces = (((b - a) / max_piece).ceil() as usize).max(1);
    let mut last = sums_on_pieces(&mut g, a, b, omega, harmonics, pieces);
    let mut diff = f64::INFINITY;
    let mut doublings = 0;
    while pieces < (1 << 14) {
        pieces *= 2;
        doublings += 1;
        let prev_diff = diff;
        let next = sums_on_pieces(&mut g, a, b, omega, harmonics, pieces);
        let scale = next
            .0
            .iter()
            .chain(&next.1)
            .fold(0.0_f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        diff = next
            .0
            .iter()
            .zip(&last.0)
            .chain(next.1.iter().zip(&last.1))
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        last = next;
        // The rounding of the sums themselves: `pieces x GAUSS_ORDER` terms of at most
        // `int |g|` (`= |int g|` for a force of one sign, as a contact force is).
        let rounding = 4.0 * f64::EPSILON * (pieces * GAUSS_ORDER) as f64 * last.0[0].abs();
        // Gauss sums of a smooth integrand converge spectrally: on pieces no longer than
        // `max_piece` (shorter than its fastest oscillation) the first sums are already at
        // the integrand's own rounding (an exact flow evaluated far from its start carries
        // some), and a change below NOISE_TOL at the first doubling, or one that no longer
        // falls, is that rounding. The sums returned are the finer ones.
        let stalled = diff <= NOISE_TOL * scale && (doublings == 1 || diff >= 0.5 * prev_diff);
        // The forces are in body weights: an absolute change of QUADRATURE_TOL body weights
        // over the segment is below any load worth reporting (a near-grazing contact whose
        // force is itself at rounding level).
        let absolute = QUADRATURE_TOL * (b - a);
        if diff <= (QUADRATURE_TOL * scale).max(rounding).max(absolute) || stalled {
            return Ok(FourierSums {
                cos: last.0,
                sin: last.1,
                pieces,
            });
        }
    }
    Err(Error::Quadrature {
        pieces: pieces as u32,
        residual: diff,
    })
}

/// The half-sine pulse's `c_n = r_n e^{i phi_n}` (module docs): a contact force of mean one
/// body weight, `F(t) = pi/(2 alpha) sin(pi t / (alpha T))` on `[0, alpha T]`, written as
/// `1 + sum_n Re(c_n e^{i n Omega t})`.
pub fn half_sine(alpha: f64, n: u32) -> Complex64 {
    let x = 2.0 * n as f64 * alpha;
    let theta_half = PI * n as f64 * alpha;
    // 2 cos(pi x / 2) / (1 - x^2) with e = 1 - x: cos(pi x / 2) = sin(pi e / 2), and
    // 1 - x^2 = e (2 - e), free of cancellation near x = 1 (limit pi / 2).
    let e = 1.0 - x;
    let mag = if e == 0.0 {
        PI / 2.0
    } else {
        2.0 * (PI * e / 2.0).sin() / (e * (2.0 - e))
    };
    Complex64::from_polar(1.0, -theta_half) * mag
}

/// The half-sine DLFs `r_1, ..., r_harmonics` of contact ratio `alpha` (module docs); an
/// error naming `contact_ratio` unless `0 < alpha < 1`.
pub fn half_sine_dlfs(alpha: f64, harmonics: u32) -> Result<Vec<f64>> {
    check_contact_ratio(alpha)?;
    Ok((1..=harmonics)
        .map(|n| half_sine(alpha, n).norm())
        .collect())
}

fn check_contact_ratio(alpha: f64) -> Result<()> {
    if !(alpha.is_finite() && alpha > 0.0 && alpha < 1.0) {
        return Err(Error::InvalidKey {
            key: "contact_ratio".into(),
            value: alpha,
            requirement: "the contact ratio must lie in (0, 1)".into(),
        });
    }
    Ok(())
}

/// The jumping load factors and the jump of one group over a whole number of periods.
#[derive(Debug, Clone, PartialEq)]
pub struct Dlfs {
    /// The group (0-based).
    pub group: usize,
    /// The number of periods averaged over.
    pub periods: u32,
    /// The period `T = 2 pi / Omega`.
    pub period: f64,
    /// The mean contact force `r_0` in body weights (1 on a periodic orbit).
    pub mean: f64,
    /// `a_n`, `n = 1..=harmonics` (index `n - 1`).
    pub cos: Vec<f64>,
    /// `b_n`, `n = 1..=harmonics`.
    pub sin: Vec<f64>,
    /// The DLFs `r_n = |a_n - i b_n|`, `n = 1..=harmonics`.
    pub amplitudes: Vec<f64>,
    /// The phases `phi_n`: the force is `r_0 + sum r_n cos(n Omega tau + phi_n)`.
    pub phases: Vec<f64>,
    /// Contact time over total time.
    pub contact_ratio: f64,
    /// Flight time per period (in `tau`).
    pub flight_time: f64,
    /// Take-offs per period.
    pub take_offs: f64,
    /// The highest centre of mass `u_k = z_k + phi_k w` above standing (`u` at the static
    /// equilibrium), in `y_s`.
    pub jump_height: f64,
    /// The largest contact force, in body weights.
    pub peak_force: f64,
}

/// The exact mode flows of a stretch of a run, segment by segment, and the take-offs: what
/// [`SegmentLog::dlfs`] integrates. Record one with [`crate::engine::propagate::HybridPropagator::advance`]
/// (alone, or beside other observers of the same propagation).
#[derive(Debug, Default, Clone)]
pub struct SegmentLog {
    /// `(flow, a, b)`, in time order.
    pub list: Vec<(LinearFlow, f64, f64)>,
    /// `(tau, group)` of each take-off.
    pub take_offs: Vec<(f64, usize)>,
}

impl HybridObserver<LinearFlow> for SegmentLog {
    fn segment(&mut self, flow: &LinearFlow, a: f64, b: f64) {
        if b > a {
            self.list.push((flow.clone(), a, b));
        }
    }
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        for k in e.switched.iter() {
            if e.took_off(k) {
                self.take_offs.push((e.tau, k));
            }
        }
    }
}

/// The maximum of `g` on `[a, b]`: the best of 33 uniform samples, refined by golden section
/// on the neighbouring interval to a relative width of `1e-9` (the value's error is quadratic
/// in it at a smooth maximum).
fn maximum(mut g: impl FnMut(f64) -> f64, a: f64, b: f64) -> f64 {
    let m = 32;
    let h = (b - a) / m as f64;
    let (mut best, mut bi) = (f64::NEG_INFINITY, 0usize);
    for i in 0..=m {
        let v = g(a + i as f64 * h);
        if v > best {
            best = v;
            bi = i;
        }
    }
    let (mut lo, mut hi) = (
        a + (bi.saturating_sub(1)) as f64 * h,
        (a + (bi + 1) as f64 * h).min(b),
    );
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut g1, mut g2) = (g(x1), g(x2));
    for _ in 0..80 {
        if g1 > g2 {
            hi = x2;
            x2 = x1;
            g2 = g1;
            x1 = hi - r * (hi - lo);
            g1 = g(x1);
        } else {
            lo = x1;
            x1 = x2;
            g1 = g2;
            x2 = lo + r * (hi - lo);
            g2 = g(x2);
        }
        if hi - lo <= 1e-9 * (1.0 + lo.abs()) {
            break;
        }
    }
    best.max(g1).max(g2)
}

/// The DLFs ([`Dlfs`]) of group `k` of `sys` over `periods` periods from `(tau0, x0)`, with
/// harmonics `1..=harmonics`: exact Gauss-Legendre integrals of `-f_k cos/sin(n Omega tau)`
/// over every contact segment of the exact flow (module docs).
///
/// `(tau0, x0)` should lie on the steady motion (a periodic orbit: then `mean = 1`).
pub fn dlfs(
    sys: &JumperStructure,
    k: usize,
    tau0: f64,
    x0: &[f64],
    periods: u32,
    harmonics: u32,
) -> Result<Dlfs> {
    check_group_periods(sys, k, periods)?;
    let t = sys.params().period();
    let mut log = SegmentLog::default();
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x0)?;
    let tau_end = tau0 + periods as f64 * t;
    prop.advance(tau_end, &mut log, None)?;
    log.dlfs(sys, k, tau0, periods, harmonics)
}

/// A group of the model and at least one period.
fn check_group_periods(sys: &JumperStructure, k: usize, periods: u32) -> Result<()> {
    let n = sys.params().groups.len();
    if k >= n {
        return Err(Error::InvalidKey {
            key: "group".into(),
            value: (k + 1) as f64,
            requirement: format!("the model has groups 1..={n}"),
        });
    }
    if periods == 0 {
        return Err(Error::Zero { what: "periods" });
    }
    Ok(())
}

impl SegmentLog {
    /// The DLFs ([`Dlfs`]) of group `k` of `sys` over the `periods` periods from `tau0` of the
    /// logged run (which must cover them), with harmonics `1..=harmonics` ([`dlfs`]).
    pub fn dlfs(
        &self,
        sys: &JumperStructure,
        k: usize,
        tau0: f64,
        periods: u32,
        harmonics: u32,
    ) -> Result<Dlfs> {
        check_group_periods(sys, k, periods)?;
        let p = sys.params();
        let t = p.period();
        let tau_end = tau0 + periods as f64 * t;
        // The harmonics of the group's own jumping rate (`rate_k` times the base rate): a
        // group jumping at twice the base rate has its first harmonic at `2 Omega`.
        let omega = p.omega * sys.rates()[k];
        let g = &p.groups[k];
        let nh = harmonics as usize;
        let max_piece = max_piece(nh, omega, g, p.structure.beta * (1.0 + p.structure.zeta));
        let dim = sys.dim();
        let kk = p.groups.len();
        let rest = sys.rest_state();
        let u_stand = rest[2 * k] + g.phi * rest[2 * kk];
        let mut c = vec![0.0; nh + 1];
        let mut s = vec![0.0; nh + 1];
        let (mut contact, mut peak, mut u_max) = (0.0, 0.0_f64, f64::NEG_INFINITY);
        let mut x = vec![0.0; dim];
        for (flow, a, b) in &self.list {
            // Clipped to the stretch asked for.
            let (a, b) = (a.max(tau0), b.min(tau_end));
            if b <= a {
                continue;
            }
            let mut u_at = |tau: f64| {
                flow.state(tau, &mut x);
                x[2 * k] + g.phi * x[2 * kk]
            };
            if flow.contact().contains(k) {
                contact += b - a;
                let mut y = vec![0.0; dim];
                let mut push = |tau: f64| {
                    flow.state(tau, &mut y);
                    -sys.h(k, tau, &y)
                };
                // A long contact (a bobbing or passive group) is integrated a period at a time:
                // the doubling then settles well above the rounding of its sums.
                let chunks = ((b - a) / t).ceil().max(1.0);
                let h = (b - a) / chunks;
                for j in 0..chunks as usize {
                    let lo = a + j as f64 * h;
                    let hi = if j + 1 == chunks as usize { b } else { lo + h };
                    let sums = fourier_integrals(&mut push, lo, hi, omega, nh, max_piece)?;
                    for n in 0..=nh {
                        c[n] += sums.cos[n];
                        s[n] += sums.sin[n];
                    }
                }
                peak = peak.max(maximum(&mut push, a, b));
                u_max = u_max.max(maximum(&mut u_at, a, b));
            } else {
                // In flight u_k'' = -1: a parabola, highest where u_k' = 0.
                let mut y = vec![0.0; dim];
                flow.state(a, &mut y);
                let ud = y[2 * k + 1] + g.phi * y[2 * kk + 1];
                let apex = (a + ud).clamp(a, b);
                u_max = u_max.max(u_at(a)).max(u_at(apex)).max(u_at(b));
            }
        }
        let take_offs = self
            .take_offs
            .iter()
            .filter(|(tau, j)| *j == k && *tau > tau0 && *tau <= tau_end)
            .count();
        Ok(Dlfs::from_integrals(
            k,
            periods,
            t,
            &FourierSums {
                cos: c,
                sin: s,
                pieces: 0,
            },
            contact,
            take_offs,
            u_max - u_stand,
            peak,
        ))
    }
}

/// The longest piece of the Gauss-Legendre rule of the DLF integrals of a person of `g` with
/// `harmonics` harmonics of its rate `omega`: at most 4 radians of the fastest of the forcing's
/// top harmonic, the leg's natural frequency and the structure's (`structure_rate`, the fastest
/// mode's `beta (1 + zeta)`); a 20-point rule's error on `e^{i theta}` over 4 radians is about
/// 2^40 / 40!, far below rounding.
pub(crate) fn max_piece(harmonics: usize, omega: f64, g: &Group, structure_rate: f64) -> f64 {
    let rate = (harmonics as f64 * omega)
        .max(g.r * (1.0 + g.gamma))
        .max(structure_rate)
        .max(1.0);
    4.0 / rate
}

impl Dlfs {
    /// The DLFs of group `k` from the Fourier integrals `sums` of its push `-f_k` over
    /// `periods` periods `t` (`cos[0]` the integral of the push itself; module docs), with
    /// `contact` the time in contact, `take_offs` the take-offs, `jump_height` and `peak_force`
    /// over the same periods: `r_0 = cos[0] / (P T)`, `a_n = 2 cos[n] / (P T)`,
    /// `b_n = 2 sin[n] / (P T)`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_integrals(
        k: usize,
        periods: u32,
        t: f64,
        sums: &FourierSums,
        contact: f64,
        take_offs: usize,
        jump_height: f64,
        peak_force: f64,
    ) -> Dlfs {
        let (c, s) = (&sums.cos, &sums.sin);
        let nh = c.len() - 1;
        let total = periods as f64 * t;
        let cos: Vec<f64> = (1..=nh).map(|n| 2.0 * c[n] / total).collect();
        let sin: Vec<f64> = (1..=nh).map(|n| 2.0 * s[n] / total).collect();
        let amplitudes = cos.iter().zip(&sin).map(|(a, b)| a.hypot(*b)).collect();
        let phases = cos.iter().zip(&sin).map(|(a, b)| (-b).atan2(*a)).collect();
        Dlfs {
            group: k,
            periods,
            period: t,
            mean: c[0] / total,
            cos,
            sin,
            amplitudes,
            phases,
            contact_ratio: contact / total,
            flight_time: (total - contact) / periods as f64,
            take_offs: take_offs as f64 / periods as f64,
            jump_height,
            peak_force,
        }
    }
}

/// The drop-out ratio per harmonic: the DLFs on the structure over the same jumper's DLFs on a
/// rigid floor (`on[n] / rigid[n]`, as many as both have; NaN where the rigid DLF is below
/// [`DROP_OUT_FLOOR`], a harmonic the jumper does not make: rounding, not a load).
pub fn drop_out(on_structure: &Dlfs, rigid: &Dlfs) -> Vec<f64> {
    on_structure
        .amplitudes
        .iter()
        .zip(&rigid.amplitudes)
        .map(|(a, b)| {
            if b.abs() < DROP_OUT_FLOOR {
                f64::NAN
            } else {
                a / b
            }
        })
        .collect()
}

/// The smallest rigid-floor DLF (body weights) a drop-out ratio is taken against.
pub const DROP_OUT_FLOOR: f64 = 1e-9;

/// What [`calibrate`] aims at.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A contact ratio `alpha` in `(0, 1)` (1/3 for normal jumping).
    ContactRatio(f64),
    /// A jump height (centre of mass above standing, in `y_s`), `> 0`.
    JumpHeight(f64),
    /// DLFs `r_1, r_2, ...` (least squares over these harmonics), each `>= 0`.
    Dlfs(Vec<f64>),
}

impl Target {
    /// The key a scenario file names this target by.
    pub fn key(&self) -> &'static str {
        match self {
            Target::ContactRatio(_) => "contact_ratio",
            Target::JumpHeight(_) => "jump_height",
            Target::Dlfs(_) => "dlfs",
        }
    }

    /// Checks the target, naming its key.
    pub fn validate(&self) -> Result<()> {
        match self {
            Target::ContactRatio(a) => check_contact_ratio(*a),
            Target::JumpHeight(h) => {
                if h.is_finite() && *h > 0.0 {
                    Ok(())
                } else {
                    Err(Error::InvalidKey {
                        key: "jump_height".into(),
                        value: *h,
                        requirement: "the jump height must be a positive finite number".into(),
                    })
                }
            }
            Target::Dlfs(v) => {
                if v.is_empty() || v.len() > 16 {
                    return Err(Error::InvalidKey {
                        key: "dlfs".into(),
                        value: v.len() as f64,
                        requirement: "give 1 to 16 target DLFs".into(),
                    });
                }
                for (i, r) in v.iter().enumerate() {
                    if !(r.is_finite() && *r >= 0.0) {
                        return Err(Error::InvalidKey {
                            key: format!("dlfs[{}]", i + 1),
                            value: *r,
                            requirement: "a DLF must be a non-negative finite number".into(),
                        });
                    }
                }
                Ok(())
            }
        }
    }
}

/// The default largest RMS misfit of target DLFs, body weights ([`CalibrateOptions`]).
pub const DLF_TOLERANCE: f64 = 0.05;

/// Settings of [`calibrate_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateOptions {
    /// The smallest actuator amplitude scanned (body weights).
    pub from: f64,
    /// The largest.
    pub to: f64,
    /// Scan points (`>= 2`).
    pub scan: usize,
    /// Transient periods before the Newton search at each scan point.
    pub transient: u32,
    /// Harmonics reported in the DLFs (at least those a [`Target::Dlfs`] names).
    pub harmonics: u32,
    /// The tolerance on a scalar target (contact ratio, height).
    pub tol: f64,
    /// The largest RMS misfit of target DLFs accepted, body weights: a best fit that misses by
    /// more is [`Error::Unreachable`], not a calibration.
    pub dlf_tolerance: f64,
    /// How messages show a jump height: the factor from `y_s` and the unit's name (the CLI
    /// passes `y_s` in mm and `"mm"`; the default shows `y_s`).
    pub height_unit: (f64, &'static str),
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            from: 0.5,
            to: 5.5,
            scan: 51,
            transient: 60,
            harmonics: 6,
            tol: 1e-10,
            dlf_tolerance: DLF_TOLERANCE,
            height_unit: (1.0, "y_s"),
        }
    }
}

/// The result of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The target.
    pub target: Target,
    /// The actuator amplitude `A` (harmonic 1, phase 0), body weights.
    pub amplitude: f64,
    /// The achieved value of a scalar target (contact ratio or height); for DLFs, the
    /// root-mean-square misfit of the named harmonics.
    pub achieved: f64,
    /// `achieved - target` for a scalar target; the RMS misfit for DLFs.
    pub error: f64,
    /// The DLFs and jump of the calibrated jumper (one period of the orbit).
    pub dlfs: Dlfs,
    /// The stable period-1 orbit (section `tau = 0`).
    pub orbit: Orbit,
    /// The rigid-floor model with the calibrated actuator.
    pub params: CoupledParams,
    /// Steady states computed.
    pub evaluations: u32,
}

/// The rigid-floor model of one person `(r, gamma)` at base frequency `omega` with actuator
/// `amplitude cos(omega tau)`.
pub fn rigid_floor(person: (f64, f64), omega: f64, amplitude: f64) -> Result<JumperStructure> {
    let (r, gamma) = person;
    let key = |k: &str, v: f64, ok: bool, req: &str| -> Result<()> {
        if v.is_finite() && ok {
            Ok(())
        } else {
            Err(Error::InvalidKey {
                key: k.into(),
                value: v,
                requirement: req.into(),
            })
        }
    };
    key(
        "r",
        r,
        r > 0.0,
        "the person's frequency ratio must be positive",
    )?;
    key("gamma", gamma, gamma >= 0.0, "the leg damping must be >= 0")?;
    key(
        "omega",
        omega,
        omega > 0.0,
        "the jumping rate must be positive",
    )?;
    JumperStructure::new(CoupledParams {
        omega,
        structure: Structure {
            beta: 1.0,
            zeta: 0.05,
        },
        groups: vec![Group {
            mu: 0.0,
            r,
            gamma,
            phi: 1.0,
            actuator: vec![Harmonic {
                n: 1,
                amplitude,
                phase: 0.0,
            }],
        }],
        shaker: Vec::new(),
    })
}

struct Steady {
    amplitude: f64,
    orbit: Orbit,
    dlfs: Dlfs,
}

/// The stable period-1 steady state at `amplitude`, from `start` after `transient` periods,
/// or `None` where there is none there (Newton fails, or the orbit is unstable or not of
/// period 1).
fn steady(
    person: (f64, f64),
    omega: f64,
    amplitude: f64,
    start: &[f64],
    transient: u32,
    harmonics: u32,
) -> Result<Option<Steady>> {
    let sys = rigid_floor(person, omega, amplitude)?;
    let x = if transient > 0 {
        map_n(&sys, 0.0, start, transient, false, &Unwatched)?.x
    } else {
        start.to_vec()
    };
    let Ok(orbit) = find(&sys, 0.0, 1, &x, 1e-12, 40, &Unwatched) else {
        return Ok(None);
    };
    if orbit.period != 1 || !orbit.stable() {
        return Ok(None);
    }
    let d = dlfs(&sys, 0, 0.0, &orbit.x, 1, harmonics)?;
    Ok(Some(Steady {
        amplitude,
        orbit,
        dlfs: d,
    }))
}

/// [`calibrate_with`] with the default options ([`CalibrateOptions`]).
pub fn calibrate(target: &Target, person: (f64, f64), omega: f64) -> Result<Calibration> {
    calibrate_with(target, person, omega, &CalibrateOptions::default())
}

/// Finds the actuator amplitude `A` (harmonic 1, phase 0) whose stable period-1 jumping on a
/// rigid floor has `target` (module docs), for a person `(r, gamma)` jumping at `omega`.
///
/// Fails with [`Error::InvalidKey`] naming the key of a bad target or person, and with
/// [`Error::Unreachable`] (with the best achieved) when no amplitude in the range reaches a
/// scalar target.
pub fn calibrate_with(
    target: &Target,
    person: (f64, f64),
    omega: f64,
    opts: &CalibrateOptions,
) -> Result<Calibration> {
    target.validate()?;
    rigid_floor(person, omega, opts.from)?;
    if !(opts.from.is_finite() && opts.to.is_finite() && opts.to > opts.from && opts.scan >= 2) {
        return Err(Error::InvalidKey {
            key: "range".into(),
            value: opts.to,
            requirement: "the amplitude range must be finite, from < to, with 2+ scan points"
                .into(),
        });
    }
    let mut harmonics = opts.harmonics;
    if let Target::Dlfs(v) = target {
        harmonics = harmonics.max(v.len() as u32);
    }
    let goal = match target {
        Target::ContactRatio(a) => *a,
        Target::JumpHeight(h) => *h,
        Target::Dlfs(_) => 0.0,
    };
    let mut search = Search {
        target,
        person,
        omega,
        opts,
        harmonics,
        goal,
        evaluations: 0,
    };
    // Two scans, up from standing and down from the top (the branches of jumping may
    // coexist), each steady state started from the previous one; then each edge between a
    // stable period-1 point and one without is closed in by bisection (a target may sit just
    // inside a period doubling).
    let rest = rigid_floor(person, omega, opts.from)?.rest_state();
    let mut sweeps: Vec<Vec<Option<Steady>>> = Vec::new();
    for down in [false, true] {
        sweeps.push(search.scan(&rest, down)?);
    }
    match target {
        Target::Dlfs(v) => search.least_squares(sweeps, v),
        _ => search.scalar(sweeps),
    }
}

/// The state of one [`calibrate_with`]: the problem, the measure of a steady state against
/// the target, and the count of steady states computed.
struct Search<'a> {
    target: &'a Target,
    /// The person `(r, gamma)`.
    person: (f64, f64),
    omega: f64,
    opts: &'a CalibrateOptions,
    /// Harmonics of the DLFs computed (at least those the target names).
    harmonics: u32,
    /// The scalar target's value (0 for DLFs, whose measure is the misfit).
    goal: f64,
    evaluations: u32,
}

impl Search<'_> {
    /// What a steady state achieves of the target: its contact ratio or jump height, or for
    /// DLFs `t_n` the RMS misfit `sqrt(sum_n (r_n - t_n)^2 / N)` over the `N` named.
    fn value(&self, s: &Steady) -> f64 {
        match self.target {
            Target::ContactRatio(_) => s.dlfs.contact_ratio,
            Target::JumpHeight(_) => s.dlfs.jump_height,
            Target::Dlfs(v) => {
                let ss: f64 = v
                    .iter()
                    .zip(&s.dlfs.amplitudes)
                    .map(|(t, r)| (r - t) * (r - t))
                    .sum();
                (ss / v.len() as f64).sqrt()
            }
        }
    }

    /// Scan point `i`: `A_i = from + (to - from) i / (scan - 1)`.
    fn amp(&self, i: usize) -> f64 {
        let opts = self.opts;
        opts.from + (opts.to - opts.from) * i as f64 / (opts.scan - 1) as f64
    }

    /// The stable period-1 steady state at `amplitude` ([`steady`]), counted.
    fn eval(&mut self, amplitude: f64, start: &[f64], transient: u32) -> Result<Option<Steady>> {
        self.evaluations += 1;
        steady(
            self.person,
            self.omega,
            amplitude,
            start,
            transient,
            self.harmonics,
        )
    }

    /// One scan of the amplitudes `A_i`, up (`down = false`) or down, each steady state started
    /// from the last orbit found (`rest` before the first); then each edge between a point with
    /// a stable period-1 orbit and one without closed in ([`Search::close_edge`]), the point
    /// found inserted between the two.
    fn scan(&mut self, rest: &[f64], down: bool) -> Result<Vec<Option<Steady>>> {
        let n = self.opts.scan;
        let mut start = rest.to_vec();
        let mut sweep: Vec<Option<Steady>> = (0..n).map(|_| None).collect();
        for j in 0..n {
            let i = if down { n - 1 - j } else { j };
            let s = self.eval(self.amp(i), &start, self.opts.transient)?;
            if let Some(s) = &s {
                start = s.orbit.x.clone();
            }
            sweep[i] = s;
        }
        let mut refined: Vec<Option<Steady>> = Vec::new();
        for i in 0..n {
            let this = sweep[i].take();
            let valid = this.is_some();
            let seed_here = this.as_ref().map(|s| s.orbit.x.clone());
            refined.push(this);
            if i + 1 < n && sweep[i + 1].is_some() != valid {
                let (good_a, bad_a) = if valid {
                    (self.amp(i), self.amp(i + 1))
                } else {
                    (self.amp(i + 1), self.amp(i))
                };
                let seed = seed_here
                    .or_else(|| sweep[i + 1].as_ref().map(|s| s.orbit.x.clone()))
                    .unwrap_or_else(|| rest.to_vec());
                // Between amp(i) and amp(i + 1), so in order after point i.
                refined.push(self.close_edge(good_a, bad_a, seed)?);
            }
        }
        Ok(refined)
    }

    /// 30 bisections between `good_a` (an amplitude with a stable period-1 orbit) and `bad_a`
    /// (one without), each steady state from the last orbit found (`seed` first) after 2
    /// transient periods: the last one found, the nearest the edge.
    fn close_edge(
        &mut self,
        mut good_a: f64,
        mut bad_a: f64,
        mut seed: Vec<f64>,
    ) -> Result<Option<Steady>> {
        let mut edge: Option<Steady> = None;
        for _ in 0..30 {
            let m = 0.5 * (good_a + bad_a);
            match self.eval(m, &seed, 2)? {
                Some(s) => {
                    good_a = m;
                    seed = s.orbit.x.clone();
                    edge = Some(s);
                }
                None => bad_a = m,
            }
        }
        Ok(edge)
    }

    /// The calibration at steady state `s`: `error = achieved - goal` for a scalar target, the
    /// RMS misfit for DLFs.
    fn finish(&self, s: Steady) -> Result<Calibration> {
        let achieved = self.value(&s);
        let params = rigid_floor(self.person, self.omega, s.amplitude)?
            .params()
            .clone();
        Ok(Calibration {
            target: self.target.clone(),
            amplitude: s.amplitude,
            achieved,
            error: if matches!(self.target, Target::Dlfs(_)) {
                achieved
            } else {
                achieved - self.goal
            },
            dlfs: s.dlfs,
            orbit: s.orbit,
            params,
            evaluations: self.evaluations,
        })
    }

    /// The scan point nearest the target, `(achieved, amplitude)` (NaN where none has a stable
    /// period-1 orbit).
    fn best_of(&self, sweeps: &[Vec<Option<Steady>>]) -> (f64, f64) {
        let goal = self.goal;
        sweeps
            .iter()
            .flatten()
            .flatten()
            .min_by(|a, b| {
                (self.value(a) - goal)
                    .abs()
                    .total_cmp(&(self.value(b) - goal).abs())
            })
            .map(|s| (self.value(s), s.amplitude))
            .unwrap_or((f64::NAN, f64::NAN))
    }

    /// DLFs `v` by least squares: the scan point of least misfit, refined by golden section
    /// ([`Search::golden_section`]) between its neighbours in its scan (one scan step either
    /// side where it has none), within the range.
    fn least_squares(
        &mut self,
        mut sweeps: Vec<Vec<Option<Steady>>>,
        v: &[f64],
    ) -> Result<Calibration> {
        let opts = self.opts;
        let this = &*self;
        let (si, bi, _) = sweeps
            .iter()
            .enumerate()
            .flat_map(|(si, sw)| {
                sw.iter()
                    .enumerate()
                    .filter_map(move |(i, s)| s.as_ref().map(|s| (si, i, this.value(s))))
            })
            .min_by(|a, b| a.2.total_cmp(&b.2))
            .ok_or_else(|| Error::Unreachable {
                key: "dlfs".into(),
                value: v.iter().map(|x| x * x).sum::<f64>().sqrt(),
                from: opts.from,
                to: opts.to,
                best: f64::NAN,
                amplitude: f64::NAN,
                reach: (f64::NAN, f64::NAN),
                message: format!(
                    "calibration target dlfs = {v:?} cannot be met: no actuator amplitude in [{}, {}] gives stable period-1 jumping",
                    opts.from, opts.to
                ),
            })?;
        let sw = &mut sweeps[si];
        let near = |j: Option<usize>, sw: &[Option<Steady>]| {
            j.and_then(|j| sw.get(j))
                .and_then(|s| s.as_ref().map(|s| s.amplitude))
        };
        let best = sw[bi]
            .take()
            .expect("a steady state at the best scan point");
        let step = (opts.to - opts.from) / (opts.scan - 1) as f64;
        let lo0 = near(bi.checked_sub(1), sw).unwrap_or(best.amplitude - step);
        let hi0 = near(Some(bi + 1), sw).unwrap_or(best.amplitude + step);
        let (lo, hi) = (lo0.max(opts.from), hi0.min(opts.to));
        let best = self.golden_section(lo, hi, best)?;
        let misfit = self.value(&best);
        // An infinite or NaN misfit (targets near f64::MAX) is refused too.
        if misfit.is_nan() || misfit > opts.dlf_tolerance {
            let shown: Vec<String> = best.dlfs.amplitudes[..v.len()]
                .iter()
                .map(|r| sig(*r))
                .collect();
            let message = format!(
                "calibration target dlfs = {v:?} cannot be met with stable period-1 jumping for actuator amplitudes in [{}, {}]: the best fit (amplitude {}) gives DLFs [{}], a misfit of {} body weights RMS, more than the tolerance {}",
                opts.from,
                opts.to,
                sig(best.amplitude),
                shown.join(", "),
                sig(misfit),
                opts.dlf_tolerance
            );
            return Err(Error::Unreachable {
                key: "dlfs".into(),
                value: v.iter().map(|x| x * x).sum::<f64>().sqrt(),
                from: opts.from,
                to: opts.to,
                best: misfit,
                amplitude: best.amplitude,
                reach: (f64::NAN, f64::NAN),
                message,
            });
        }
        self.finish(best)
    }

    /// Golden-section search of the misfit on `[lo, hi]` (at most 50 steps, down to a width of
    /// `1e-10`), every steady state from `best`'s orbit: the least-misfit steady state seen,
    /// `best` if none beats it.
    fn golden_section(&mut self, mut lo: f64, mut hi: f64, mut best: Steady) -> Result<Steady> {
        let seed = best.orbit.x.clone();
        let transient = self.opts.transient;
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..50 {
            if hi - lo <= 1e-10 {
                break;
            }
            let (x1, x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
            let s1 = self.eval(x1, &seed, transient)?;
            let s2 = self.eval(x2, &seed, transient)?;
            let v1 = s1.as_ref().map_or(f64::INFINITY, |s| self.value(s));
            let v2 = s2.as_ref().map_or(f64::INFINITY, |s| self.value(s));
            if v1 <= v2 {
                hi = x2;
                if let Some(s) = s1.filter(|_| v1 < self.value(&best)) {
                    best = s;
                }
            } else {
                lo = x1;
                if let Some(s) = s2.filter(|_| v2 < self.value(&best)) {
                    best = s;
                }
            }
        }
        Ok(best)
    }

    /// A scalar target: the first sign change of `value - goal` between neighbouring stable
    /// period-1 scan points (the up scan first), closed by [`Search::false_position`]; without
    /// one, [`Error::Unreachable`] with the scan point nearest the target.
    fn scalar(&mut self, mut sweeps: Vec<Vec<Option<Steady>>>) -> Result<Calibration> {
        let goal = self.goal;
        let this = &*self;
        let bracket = sweeps.iter().enumerate().find_map(|(si, sw)| {
            (1..sw.len())
                .find(|&i| match (&sw[i - 1], &sw[i]) {
                    (Some(a), Some(b)) => (this.value(a) - goal) * (this.value(b) - goal) <= 0.0,
                    _ => false,
                })
                .map(|i| (si, i))
        });
        let Some((si, i)) = bracket else {
            let (best, amplitude) = self.best_of(&sweeps);
            return Err(self.unreachable(best, amplitude, &sweeps, ""));
        };
        let lo = sweeps[si][i - 1].take().expect("bracket end");
        let hi = sweeps[si][i].take().expect("bracket end");
        self.false_position(lo, hi)
    }

    /// Illinois false position on `value - goal` between the bracket ends `lo` and `hi` (at most
    /// 100 steps; done at `|value - goal| <= tol`), each steady state after 4 transient periods
    /// from the nearer end's orbit, and a bisection (after `opts.transient` periods) whenever
    /// that has no stable period-1 orbit. Where the bracket cannot be closed to the tolerance:
    /// the end closer to the target if within `1e-8`, else [`Error::Unreachable`] (the target
    /// falls in a jump of the response: two branches of jumping meet the bracket).
    fn false_position(&mut self, lo: Steady, hi: Steady) -> Result<Calibration> {
        let ends = [lo.amplitude, hi.amplitude];
        match self.close_bracket(lo, hi)? {
            Ok(c) => Ok(c),
            Err(best) => {
                let why = format!(
                    " (it falls in a jump of the response between amplitudes {} and {}: two branches of jumping meet there)",
                    sig(ends[0]),
                    sig(ends[1])
                );
                Err(self.unreachable(self.value(&best), best.amplitude, &[], &why))
            }
        }
    }

    /// The loop of [`Search::false_position`]: the calibration, or the end of the bracket
    /// nearest the target where it cannot be closed.
    fn close_bracket(
        &mut self,
        mut lo: Steady,
        mut hi: Steady,
    ) -> Result<std::result::Result<Calibration, Steady>> {
        let goal = self.goal;
        let (mut flo, mut fhi) = (self.value(&lo) - goal, self.value(&hi) - goal);
        if flo == 0.0 {
            return self.finish(lo).map(Ok);
        }
        if fhi == 0.0 {
            return self.finish(hi).map(Ok);
        }
        let mut side = 0i32;
        for _ in 0..100 {
            let (a, b) = (lo.amplitude, hi.amplitude);
            let mut m = b - fhi * (b - a) / (fhi - flo);
            if !(m > a.min(b) && m < a.max(b)) {
                m = 0.5 * (a + b);
            }
            let seed = if (m - a).abs() < (m - b).abs() {
                lo.orbit.x.clone()
            } else {
                hi.orbit.x.clone()
            };
            let s = match self.eval(m, &seed, 4)? {
                Some(s) => s,
                None => {
                    let mid = 0.5 * (a + b);
                    match self.eval(mid, &seed, self.opts.transient)? {
                        Some(s) => s,
                        None => break,
                    }
                }
            };
            let fm = self.value(&s) - goal;
            if fm.abs() <= self.opts.tol {
                return self.finish(s).map(Ok);
            }
            if (hi.amplitude - lo.amplitude).abs() <= 1e-13 {
                break;
            }
            if fm * flo < 0.0 {
                hi = s;
                fhi = fm;
                if side == 1 {
                    flo *= 0.5;
                }
                side = 1;
            } else {
                lo = s;
                flo = fm;
                if side == -1 {
                    fhi *= 0.5;
                }
                side = -1;
            }
        }
        let best = if (self.value(&lo) - goal).abs() <= (self.value(&hi) - goal).abs() {
            lo
        } else {
            hi
        };
        if (self.value(&best) - goal).abs() <= 1e-8 {
            return self.finish(best).map(Ok);
        }
        Ok(Err(best))
    }

    /// How a value of the target reads in a message: a jump height in the caller's unit
    /// ([`CalibrateOptions::height_unit`]), anything else as it is.
    fn shown(&self, v: f64) -> String {
        match self.target {
            Target::JumpHeight(_) => {
                let (k, unit) = self.opts.height_unit;
                format!("{} {unit}", sig(v * k))
            }
            _ => sig(v),
        }
    }

    /// [`Error::Unreachable`] for a scalar target, with the best achieved (at `amplitude`),
    /// the range stable period-1 jumping reaches over the steady states of `sweeps` (none
    /// given: not stated) and what ends it at either side ([`Search::end_reason`]), and `why`.
    fn unreachable(
        &self,
        best: f64,
        amplitude: f64,
        sweeps: &[Vec<Option<Steady>>],
        why: &str,
    ) -> Error {
        let opts = self.opts;
        let key = self.target.key();
        // Jumping: steady states with a flight (bobbing, contact ratio 1, is not a jump), each
        // with what its neighbours in its scan are.
        let jumps = |s: &Option<Steady>| s.as_ref().is_some_and(|s| s.dlfs.take_offs > 0.0);
        let all: Vec<(&Steady, Neighbours)> = sweeps
            .iter()
            .flat_map(|sw| {
                (0..sw.len()).filter(|&i| jumps(&sw[i])).map(move |i| {
                    let near = [i.checked_sub(1).and_then(|j| sw.get(j)), sw.get(i + 1)];
                    (
                        sw[i].as_ref().expect("a jumping steady state"),
                        Neighbours {
                            bobbing: near.iter().flatten().any(|n| n.is_some() && !jumps(n)),
                            unstable: near.iter().flatten().any(|n| n.is_none()),
                        },
                    )
                })
            })
            .collect();
        let lowest = all
            .iter()
            .min_by(|a, b| self.value(a.0).total_cmp(&self.value(b.0)));
        let highest = all
            .iter()
            .max_by(|a, b| self.value(a.0).total_cmp(&self.value(b.0)));
        let mut message = format!(
            "calibration target {key} = {} is unreachable with stable period-1 jumping for actuator amplitudes in [{}, {}]",
            self.shown(self.goal),
            opts.from,
            opts.to
        );
        let reach = match (lowest, highest) {
            (Some((lo, lo_n)), Some((hi, hi_n))) => {
                message += &format!(
                    ": it reaches {key} {} to {} only; the low end (amplitude {}) is {}, the high end (amplitude {}) is {}",
                    self.shown(self.value(lo)),
                    self.shown(self.value(hi)),
                    sig(lo.amplitude),
                    self.end_reason(lo, *lo_n),
                    sig(hi.amplitude),
                    self.end_reason(hi, *hi_n)
                );
                (self.value(lo), self.value(hi))
            }
            _ if best.is_nan() => {
                message += ": no amplitude gives stable period-1 jumping";
                (f64::NAN, f64::NAN)
            }
            _ => {
                message += &format!(
                    ": best achieved {} at amplitude {}",
                    self.shown(best),
                    sig(amplitude)
                );
                (f64::NAN, f64::NAN)
            }
        };
        message += why;
        Error::Unreachable {
            key: key.into(),
            value: self.goal,
            from: opts.from,
            to: opts.to,
            best,
            amplitude,
            reach,
            message,
        }
    }

    /// What lies at a steady state that ends the reachable range: where its largest Floquet
    /// multiplier is on the unit circle (within 2 %) a loss of stability, named by that
    /// multiplier (`-1`: a period doubling; `+1`: a fold; a complex pair: a torus); next to a
    /// bobbing state of its scan, the onset of flight; next to a point without stable period-1
    /// jumping, the end of the branch the scan followed; at either end of the amplitudes
    /// searched, that end; else a turn of the response with amplitude.
    fn end_reason(&self, s: &Steady, near: Neighbours) -> String {
        let opts = self.opts;
        let m = s.orbit.multipliers[0];
        if m.norm() > 0.98 {
            if m.im.abs() > 1e-6 * m.norm() {
                format!(
                    "a torus (Neimark-Sacker) bifurcation, multipliers {:.4} +- {:.4}i",
                    m.re,
                    m.im.abs()
                )
            } else if m.re < 0.0 {
                format!("a period doubling, multiplier {:.4}", m.re)
            } else {
                format!("a fold, multiplier {:.4}", m.re)
            }
        } else if near.bobbing {
            "the onset of flight (next to it the person bobs without leaving the floor)".into()
        } else if near.unstable {
            "the end of the stable period-1 branch the scan followed".into()
        } else if s.amplitude <= opts.from || s.amplitude >= opts.to {
            "the end of the amplitudes searched".into()
        } else {
            "a turn of the response, stable on both sides".into()
        }
    }
}

/// What a steady state's neighbours in its scan are ([`Search::end_reason`]).
#[derive(Debug, Clone, Copy)]
struct Neighbours {
    /// A neighbour bobs (stable period-1 without flight).
    bobbing: bool,
    /// A neighbour has no stable period-1 orbit.
    unstable: bool,
}

/// `v` to 6 significant digits, as a person reads it.
fn sig(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..15).contains(&mag) {
        return format!("{v:.5e}");
    }
    let decimals = (5 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}
