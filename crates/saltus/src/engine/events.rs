//! Event location that never misses a crossing: take-off and touch-down.
//!
//! Take-off is `h = 2 gamma z' + z` crossing 0 upwards in contact; touch-down is `h` crossing 0
//! downwards in flight. Both are the first upward zero of a function `g` (`g = h` in contact,
//! `g = -h` in flight) that is `<= 0` now.
//!
//! # The argument
//! The closed form ([`crate::engine::closed_form`]) gives `g`, `g'` and `g''` exactly at any `t`, and a rigorous
//! bound `K >= |g'''|` on the rest of the interval ([`crate::engine::closed_form::DerivativeBound`]). From a
//! point `t` with `g(t) <= 0`:
//!
//! 1. **Exclusion.** Taylor's theorem gives `g(t + s) <= P(s) = g + g' s + g'' s^2 / 2 + K s^3 / 6`.
//!    A step over which `P < 0` is one over which `g < 0` is *proved*, so no root is skipped.
//!    Two closed forms give such steps (the private `exclusion`): the root of `P(s) / s` when moving away
//!    from the surface, and the root of a quadratic with the curvature bounded over the step.
//!    Far from a root the steps are long.
//! 2. **Monotone window.** If `g' > 0`, then `g' >= g' + g'' u - K u^2 / 2 > 0` on a window
//!    `[t, t + w)`, so `g` has at most one zero there. The root of the quadratic Taylor model is
//!    then probed, a little past it by the model's error bound: a positive value brackets the
//!    unique first root, which is polished by safeguarded Halley iteration to within an ulp or two
//!    of `tau`; a non-positive value proves the stretch up to the probe root-free.
//! 3. **Tangency.** Near a graze (`g = g' = 0`) the steps shrink. A step is never shorter than
//!    `s_min = max(1e-10, 8 ulp(tau))`. Such a forced step is only taken where both proved steps
//!    are shorter, which by their formulas needs `|g'| <~ (|g''| + K s_min) s_min` and
//!    `|g| <~ (|g''| + K s_min) s_min^2`; any excursion above zero it could step over is lower than
//!    about `(|g''| + K s_min) s_min^2`, some 1e-19 here: orders of magnitude below the rounding
//!    error of `h` itself. A sign change at the end of a forced step is still caught and bisected.
//!    So a tangency neither chatters (progress is at least `s_min`) nor hides a resolvable
//!    crossing.
//!
//! 4. **Scale.** Every decision above is invariant under multiplying the probes (`g`, `g'`,
//!    `g''`, `K`) by a positive number, so where the first probe of a search lies outside
//!    `[2^-256, 2^256]` all of them are multiplied by the power of two (exactly) that brings it
//!    inside: a motion almost at rest (`g ~ 1e-158`) or a huge state no longer underflows or
//!    overflows the products the steps are formed from.
//! 5. **Fast-decaying bounds.** Where `K` is large but only over a short stretch (the fast mode
//!    of a stiff leg, [`crate::engine::closed_form::DerivativeBound`]), the curvature bound over a whole step
//!    is far too coarse; a third proved step makes each term of `P(s) + neg` at most `neg / 3`.
//!
//! Rounding: the bounds are evaluated in floating point, and an excursion of `h` smaller than the
//! rounding error of `h` (about 1e-16 times the size of its terms) is below resolution; the
//! exclusion formulas add terms of one sign only and are shrunk by a few ulps.
//!
//! After an event the search in the new phase starts on the surface; if the motion leaves it
//! tangentially (`g' >= 0` there, which only happens at a graze), the unresolvable neighbourhood
//! `[t, t + s_min]` is stepped over, which prevents chattering.

use crate::engine::closed_form::Phase;
use serde::{Deserialize, Serialize};

/// The kind of a switching event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// `h` crosses 0 upwards: contact -> flight.
    TakeOff,
    /// `h` crosses 0 downwards: flight -> contact.
    TouchDown,
}

impl EventKind {
    /// The event that ends a phase.
    pub fn ending(phase: Phase) -> EventKind {
        match phase {
            Phase::Contact => EventKind::TakeOff,
            Phase::Flight => EventKind::TouchDown,
        }
    }

    /// Name used in CSV output.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::TakeOff => "take-off",
            EventKind::TouchDown => "touch-down",
        }
    }
}

/// Smallest step of the search, in `tau` (see the module docs, point 3).
pub const S_MIN: f64 = 1e-10;

fn s_min(t: f64) -> f64 {
    S_MIN.max(8.0 * f64::EPSILON * t.abs())
}

/// A value of the function searched, its first two derivatives, and a bound on its third
/// derivative from `t` to the end of the search.
#[derive(Debug, Clone, Copy)]
pub struct Probe {
    /// `g(t)`.
    pub g: f64,
    /// `g'(t)`.
    pub g1: f64,
    /// `g''(t)`.
    pub g2: f64,
    /// `K3 >= |g'''|` on `[t, t_end]`.
    pub k3: f64,
}

impl Probe {
    /// The power of two (exact to multiply by) that brings the largest component of this probe
    /// into `[2^-256, 2^256]`, where nothing the search forms from a probe (products of two
    /// components at most) underflows or overflows; 1 where it lies there already (or is zero or
    /// not finite). Every decision of the search is invariant under a positive scaling of the
    /// probes, so this changes no result; without it a motion almost at rest (`z' ~ 1e-158`) or
    /// a huge state made the steps collapse to `s_min`.
    fn scale_factor(self) -> f64 {
        const LO: f64 = 1.157920892373162e-77; // 2^-256
        const HI: f64 = 1.157920892373162e77; // 2^256
        let m = self
            .g
            .abs()
            .max(self.g1.abs())
            .max(self.g2.abs())
            .max(self.k3);
        if (LO..=HI).contains(&m) || m == 0.0 || !m.is_finite() {
            return 1.0;
        }
        // 2^-e with 2^e <= m < 2^(e+1), in range of a double for every finite m > 0 but for
        // the smallest subnormals, where it is capped (still bringing them near 1).
        let e = (m.log2().floor() as i32).clamp(-1022, 1023);
        2f64.powi(-e)
    }

    /// The probe multiplied by `f > 0`.
    #[inline]
    fn times(self, f: f64) -> Probe {
        Probe {
            g: self.g * f,
            g1: self.g1 * f,
            g2: self.g2 * f,
            k3: self.k3 * f,
        }
    }

    fn flipped(self, sign: f64) -> Probe {
        Probe {
            g: sign * self.g,
            g1: sign * self.g1,
            g2: sign * self.g2,
            k3: self.k3,
        }
    }
}

/// What the search evaluates: [`Probe`] at `t`. Every `FnMut(f64) -> Probe` is one (the public
/// entry [`first_up_crossing`] takes closures); the hot probe of the 2-D model ([`crate::models::jumper_floor::propagate`]) is a struct
/// whose evaluation is forced inline into the search, which the closure no longer was once the
/// search had grown its safeguards.
pub(crate) trait Sampler {
    /// The probe at `t`.
    fn at(&mut self, t: f64) -> Probe;
}

impl<F: FnMut(f64) -> Probe> Sampler for F {
    #[inline(always)]
    fn at(&mut self, t: f64) -> Probe {
        self(t)
    }
}

/// A sampler with every probe multiplied by `factor` (point 4 of the module docs).
struct Scaled<S> {
    raw: S,
    factor: f64,
}

impl<S: Sampler> Sampler for Scaled<S> {
    #[inline(always)]
    fn at(&mut self, t: f64) -> Probe {
        self.raw.at(t).times(self.factor)
    }
}

/// The first upward zero of `g` in `(ta, tb]`, for `g(ta) <= 0`, by the algorithm of the module
/// docs. `probe(t)` returns `g`, `g'`, `g''` and a bound on `|g'''|` over `[t, tb]`. With
/// `on_surface`, `ta` is a point where `g` is zero by construction (just after an event): a small
/// positive `g(ta)` is rounding and counts as 0.
pub fn first_up_crossing(
    raw: impl FnMut(f64) -> Probe,
    ta: f64,
    tb: f64,
    on_surface: bool,
) -> Option<f64> {
    crossing(raw, ta, tb, on_surface)
}

/// [`first_up_crossing`] for any [`Sampler`].
#[inline(always)]
pub(crate) fn crossing(mut raw: impl Sampler, ta: f64, tb: f64, on_surface: bool) -> Option<f64> {
    if tb <= ta || tb.is_nan() {
        return None;
    }
    // The scale is chosen once, from the first probe (point 4 of the module docs): over one
    // search (two forcing periods at most) the probes stay within the factor 2^256 of it.
    // The common case, a first probe already in range, takes no wrapper at all.
    let first = raw.at(ta);
    let factor = first.scale_factor();
    if factor == 1.0 {
        search(raw, first, ta, tb, on_surface)
    } else {
        search_scaled(raw, first, factor, ta, tb, on_surface)
    }
}

/// [`search`] with every probe multiplied by `factor`, off the common path.
#[inline(never)]
fn search_scaled(
    raw: impl Sampler,
    first: Probe,
    factor: f64,
    ta: f64,
    tb: f64,
    on_surface: bool,
) -> Option<f64> {
    search(
        Scaled { raw, factor },
        first.times(factor),
        ta,
        tb,
        on_surface,
    )
}

/// [`first_up_crossing`] from its first probe `p = probe(ta)`.
///
/// Each round of the loop chooses one point, probes it once (the only probe of the common path,
/// so that the probe is inlined once), and either brackets a root there or moves on.
#[inline]
fn search(
    mut probe: impl Sampler,
    mut p: Probe,
    ta: f64,
    tb: f64,
    on_surface: bool,
) -> Option<f64> {
    let mut t = ta;
    if on_surface {
        p.g = p.g.min(0.0);
        if p.g1 >= 0.0 {
            // Leaving the surface tangentially: step over the unresolvable neighbourhood.
            t += s_min(t);
            if t >= tb {
                return None;
            }
            p = probe_cold(&mut probe, t);
            if p.g > 0.0 {
                return Some(bisect(&mut probe, ta, t));
            }
        }
    } else if p.g > 0.0 {
        return Some(ta);
    }
    // Set after a step of at most `s_min`: the probes may have drifted out of the scaled range
    // since the first one (a motion that starts from rest with a tiny state and grows), and
    // the next one is scaled again before it is used (point 4 of the module docs).
    let mut crawling = false;
    loop {
        if crawling {
            let f = p.scale_factor();
            if f != 1.0 {
                p = p.times(f);
            }
        }
        let neg = -p.g;
        let rest = tb - t;
        // A bound that is not a number proves nothing: take it as infinite (the steps then fall
        // back to s_min with a sign check).
        let k3 = if p.k3 >= 0.0 { p.k3 } else { f64::INFINITY };
        let sm = s_min(t);
        // The exclusion step (below) is only formed where it is used.
        let mut step = f64::NAN;
        // The point probed next, whether it was chosen in a monotone window (a root found there
        // is polished, else bisected), whether the search ends if it holds none, and whether
        // the step to it was at most `s_min`.
        let mut next = None;
        if p.g1 > 0.0 {
            // Monotone window: g' >= g1 + g2 u - k3 u^2 / 2 > 0 on [t, t + window), so g has at
            // most one zero there.
            let window = monotone_window(p.g1, p.g2, k3);
            if window >= sm {
                // Probe just beyond the root of the quadratic model g + g1 s + g2 s^2 / 2, whose
                // error is at most k3 s^3 / (6 g'); else at the end of the window, unless the
                // exclusion step reaches further.
                let model = model_root(neg, p.g1, p.g2);
                let reach = if model < window {
                    // The model's value at its root is off by at most k3 s^3 / 6, and g' there is
                    // at least g1 + g2 s - k3 s^2 / 2; where that shift is small, step just past it
                    // to bracket the root, else step to the model root itself.
                    let slope = p.g1 + p.g2 * model - 0.5 * k3 * model * model;
                    let err = k3 * model * model * model / (6.0 * slope);
                    if slope > 0.0 && err < 0.1 * model {
                        (model + 2.0 * err + 4.0 * f64::EPSILON * t.abs()).min(window)
                    } else {
                        model
                    }
                } else {
                    step = exclusion(neg, p.g1, p.g2, k3, rest);
                    window
                };
                if step.is_nan() || step <= reach {
                    let tp = if reach >= rest { tb } else { t + reach.max(sm) };
                    next = Some((tp, true, tp >= tb, tp - t <= sm));
                }
            }
        }
        let (tn, monotone, last, short) = match next {
            Some(n) => n,
            None => {
                if step.is_nan() {
                    // Exclusion: g(t + s) <= g + g1 s + g2 s^2 / 2 + k3 s^3 / 6 (Taylor) < 0 for
                    // s < step.
                    step = exclusion(neg, p.g1, p.g2, k3, rest);
                }
                if step >= rest {
                    return None;
                }
                let forced = step < sm;
                let tn = (t + step.max(sm)).min(tb);
                (tn, false, forced && tn >= tb, step.is_nan() || step < sm)
            }
        };
        let q = probe.at(tn);
        if q.g > 0.0 {
            return Some(if monotone {
                polish_monotone(&mut probe, t, tn, q)
            } else {
                bisect(&mut probe, t, tn)
            });
        }
        if last {
            return None;
        }
        crawling = short;
        t = tn;
        p = q;
    }
}

/// A probe off the common path, not inlined.
#[inline(never)]
fn probe_cold(probe: &mut impl Sampler, t: f64) -> Probe {
    probe.at(t)
}

/// A step `s <= cap` over which the Taylor bound
/// `P(s) = -neg + g1 s + g2 s^2 / 2 + k3 s^3 / 6 >= g(t + s)` (`neg >= 0`, `k3 >= 0`) stays
/// negative, so that `g < 0` is proved there. Two closed forms, both valid, the larger taken:
///
/// - `P(s) <= s Q(s)` with `Q(s) = g1 + g2 s / 2 + k3 s^2 / 6`; where `g1 < 0`, `Q < 0` up to its
///   positive root (moving away from the surface, the case just after an event);
/// - `g'' <= g2 + k3 S` on `[0, S]`, so `P(s) <= -neg + g1 s + (g2 + k3 S)^+ s^2 / 2` for `s <= S`,
///   whose first root `s(S)`, capped at `S`, is a valid step.
fn exclusion(neg: f64, g1: f64, g2: f64, k3: f64, cap: f64) -> f64 {
    let mut step = 0.0f64;
    if g1 < 0.0 {
        let (b, c) = (0.5 * g2, k3 * (1.0 / 6.0));
        // Positive root of c s^2 + b s + g1 (g1 < 0: exactly one), without cancellation.
        let r = (b * b - 4.0 * c * g1).sqrt();
        let s = if b >= 0.0 {
            -2.0 * g1 / (b + r)
        } else if c > 0.0 {
            (r - b) / (2.0 * c)
        } else {
            f64::INFINITY
        };
        step = s * (1.0 - 8.0 * f64::EPSILON);
        if neg <= -g1 * step {
            // The first form dominates when the start is near the surface.
            return step.min(cap);
        }
    }
    // S from the curvature at t alone bounds the fixed point S = s(S) from above, so s(S) is a
    // valid step (a second round would give back the same one).
    let big_s = exclusion_step(neg, g1, g2.max(0.0)).min(cap);
    let mut s = exclusion_step(neg, g1, (g2 + k3 * big_s).max(0.0)).min(big_s);
    if s < 1e-4 * big_s {
        // The curvature bound over the whole of [0, S] is far too coarse where k3 is large and
        // decays fast (the fast mode of a stiff leg just after a restart): bound each term of
        // P instead.
        s = s.max(thirds_step(neg, g1, g2, k3));
    }
    // A step formed from a product that overflowed (inf / inf) proves nothing: none then, so the
    // search takes s_min with a sign check (f64::max and min would pass over the NaN).
    let best = step.max(s);
    if best.is_nan() { 0.0 } else { best.min(cap) }
}

/// A step over which `P(s) = -neg + g1 s + g2 s^2 / 2 + k3 s^3 / 6 < 0`, from making each of
/// its three terms of `s` at most a third of `neg` (terms of negative sign need no bound).
fn thirds_step(neg: f64, g1: f64, g2: f64, k3: f64) -> f64 {
    let third = neg * (1.0 / 3.0) * (1.0 - 16.0 * f64::EPSILON);
    let mut s = f64::INFINITY;
    if g1 > 0.0 {
        s = s.min(third / g1);
    }
    if g2 > 0.0 {
        s = s.min((2.0 * third / g2).sqrt());
    }
    if k3 > 0.0 {
        s = s.min((6.0 * third / k3).cbrt());
    }
    s * (1.0 - 8.0 * f64::EPSILON)
}

/// The first positive root of `-neg + g1 s + c s^2 / 2` for `neg >= 0`, `c >= 0`; `+inf` where
/// there is none. The formulas add only terms of one sign, so the result carries a few ulps of
/// rounding at most, and it is shrunk by 8 ulps to stay on the safe side. (A negative `c` would
/// need `g1^2 - 2 |c| neg`, whose cancellation near a double root can overshoot the true root; the
/// exclusion step never uses one.)
fn exclusion_step(neg: f64, g1: f64, c: f64) -> f64 {
    let shrink = 1.0 - 8.0 * f64::EPSILON;
    if c > 0.0 {
        let r = (g1 * g1 + 2.0 * c * neg).sqrt();
        shrink
            * if g1 > 0.0 {
                2.0 * neg / (g1 + r)
            } else {
                (r - g1) / c
            }
    } else if g1 > 0.0 {
        shrink * neg / g1
    } else {
        f64::INFINITY
    }
}

/// The first positive root of the quadratic model `-neg + g1 s + g2 s^2 / 2` (any sign of `g2`),
/// or `+inf`: where to look for the root, not a bound.
fn model_root(neg: f64, g1: f64, g2: f64) -> f64 {
    let disc = g1 * g1 + 2.0 * g2 * neg;
    if g2 > 0.0 {
        let r = disc.sqrt();
        if g1 > 0.0 {
            2.0 * neg / (g1 + r)
        } else {
            (r - g1) / g2
        }
    } else if g1 > 0.0 && disc >= 0.0 {
        2.0 * neg / (g1 + disc.sqrt())
    } else {
        f64::INFINITY
    }
}

/// The first positive root of `g1 + g2 u - k3 u^2 / 2` for `g1 > 0`, `k3 >= 0`.
fn monotone_window(g1: f64, g2: f64, k3: f64) -> f64 {
    if k3 > 0.0 {
        let r = (g2 * g2 + 2.0 * k3 * g1).sqrt();
        if g2 > 0.0 {
            (g2 + r) / k3
        } else {
            2.0 * g1 / (r - g2)
        }
    } else if g2 < 0.0 {
        g1 / -g2
    } else {
        f64::INFINITY
    }
}

/// Halley's method, safeguarded by bisection, on `[a, b]` where `g` is increasing and
/// `g(a) <= 0 < g(b) = pb.g`, starting from `b`. It stops when Halley's error estimate for the
/// last step is below half an ulp of the root, so that last step is taken without another
/// evaluation.
fn polish_monotone(probe: &mut impl Sampler, mut a: f64, mut b: f64, pb: Probe) -> f64 {
    let mut x = b;
    let mut p = pb;
    for _ in 0..200 {
        if p.g == 0.0 {
            return x;
        }
        if p.g > 0.0 {
            b = x;
        } else {
            a = x;
        }
        if b - a <= 2.0 * f64::EPSILON * b.abs().max(a.abs()) {
            return x;
        }
        let denom = 2.0 * p.g1 * p.g1 - p.g * p.g2;
        let dx = if denom > 0.0 {
            -2.0 * p.g * p.g1 / denom
        } else if p.g1 > 0.0 {
            -p.g / p.g1
        } else {
            f64::NAN
        };
        let xn = x + dx;
        let m2 = p.g2.abs() + p.k3 * dx.abs();
        let m1 = p.g1 - m2 * dx.abs();
        // Halley's error after this step is about (g'''/(6 g') + (g''/(2 g'))^2) dx^3; with a
        // safety factor 4, stop when that is below half an ulp of the root.
        let r = m2 / (2.0 * m1);
        let c3 = p.k3 / (6.0 * m1) + r * r;
        let adx = dx.abs();
        if m1 > 0.0 && 4.0 * c3 * adx * adx * adx <= 0.5 * f64::EPSILON * x.abs() {
            return xn.clamp(a, b);
        }
        x = if xn > a && xn < b { xn } else { 0.5 * (a + b) };
        p = probe.at(x);
    }
    0.5 * (a + b)
}

/// Bisection on `[a, b]` with `g(a) <= 0 < g(b)`, to the last bit.
fn bisect(probe: &mut impl Sampler, mut a: f64, mut b: f64) -> f64 {
    loop {
        let m = 0.5 * (a + b);
        if !(m > a && m < b) {
            return b;
        }
        if probe_cold(probe, m).g > 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
}

/// The times in `(tau_a, tau_b)` where the scalar `q(t)` given by `probe` changes sign, in order, each located as in
/// [`first_up_crossing`]. `probe` returns `q`, `q'`, `q''` and a bound on `|q'''|`. Used for exact extrema
/// (zeros of `z'` or of `h'`).
pub fn sign_changes(
    mut probe: impl FnMut(f64) -> Probe,
    tau_a: f64,
    tau_b: f64,
    mut visit: impl FnMut(f64),
) {
    let mut t = tau_a;
    let mut on_surface = false;
    let mut sign = {
        let p = probe(t);
        if p.g > 0.0 || (p.g == 0.0 && p.g1 > 0.0) {
            -1.0
        } else {
            1.0
        }
    };
    while t < tau_b {
        let flipped = |t: f64| probe(t).flipped(sign);
        match first_up_crossing(flipped, t, tau_b, on_surface) {
            Some(r) if r < tau_b => {
                visit(r);
                t = r;
                on_surface = true;
                sign = -sign;
            }
            _ => break,
        }
    }
}

/// Visits every zero of `g'` in `(a, b)`, where `probe(t)` gives `g`, `g'`, `g''` and a bound
/// `K >= |g'''|` on `[t, b]` (a [`Probe`], as [`crate::engine::system::ModeFlow::probe`] returns it).
///
/// From `t`, with `q = g'(t)`, `d = |g''(t)|`: `|g'(t + s)| >= |q| - d s - K s^2 / 2` (and
/// `|q| + d s - K s^2 / 2` when `g'` moves away from 0), so a step up to the first root of that
/// bound is proved free of zeros of `g'`. Steps are never shorter than `1e-10` (a forced step);
/// a sign change at the end of a step is bisected to adjacent floating-point numbers. Zeros
/// where `g'` touches 0 without changing sign are not extremes of `g` and are not reported.
pub fn derivative_zeros(
    probe: impl FnMut(f64) -> Probe,
    a: f64,
    b: f64,
    mut visit: impl FnMut(f64),
) {
    derivative_zeros_located(probe, a, b, |t, _| visit(t), Locate::Bisect)
}

/// How [`derivative_zeros_located`] locates a zero of `g'` bracketed by a sign change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Locate {
    /// Bisection to adjacent floating-point numbers (about 50 probes).
    Bisect,
    /// Steps also over windows where `g'` is proved strictly monotone (`|g''| > K u`), so a
    /// sign change at the end brackets exactly one zero, located by Newton's method on `g'`
    /// (with `g''`), safeguarded by bisection inside the bracket, to about an ulp by its error
    /// bound: a few probes a zero instead of about 50. Like the proved steps, the windows take
    /// the computed `g''` as exact: where it is rounding noise (`|g''|` at the level of its
    /// rounding), an excursion of `g'` of that size can go unseen, below resolution.
    Newton,
}

/// [`derivative_zeros`], searched and located as `locate` says; `visit(t, g)` gets with each
/// zero `t` the value `g(t)` where the search has it without another probe
/// ([`Locate::Newton`]), else `None`.
pub fn derivative_zeros_located(
    mut probe: impl FnMut(f64) -> Probe,
    a: f64,
    b: f64,
    mut visit: impl FnMut(f64, Option<f64>),
    locate: Locate,
) {
    if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let mut t = a;
    let mut p = probe(t);
    while t < b {
        // A bound that is not a number proves nothing: the smallest steps then.
        let k = if p.k3 >= 0.0 { p.k3 } else { f64::INFINITY };
        let (q, d) = (p.g1, p.g2.abs());
        let aq = q.abs();
        let disc = (d * d + 2.0 * k * aq).sqrt();
        let toward = 2.0 * aq / (d + disc);
        let away = if k > 0.0 {
            (d + disc) / k
        } else {
            f64::INFINITY
        };
        let proved = if q == 0.0 {
            0.0
        } else if p.g2 * q < 0.0 {
            toward
        } else {
            toward.max(away)
        };
        let proved = if proved.is_nan() { 0.0 } else { proved };
        let s_min = s_min(t);
        let mut s = (proved * (1.0 - 1e-9)).max(s_min);
        if locate == Locate::Newton && d > 0.0 {
            // |g''(t + u)| >= |g''(t)| - K u > 0 for u < |g''| / K: g' is strictly monotone
            // there, so it has at most one zero, which a sign change at the end brackets.
            s = s.max(if k > 0.0 {
                d / k * (1.0 - 1e-9)
            } else {
                f64::INFINITY
            });
        }
        let t1 = if s >= b - t { b } else { t + s };
        let p1 = probe(t1);
        if q != 0.0 && p1.g1 != 0.0 && (q < 0.0) != (p1.g1 < 0.0) {
            let neg_lo = q < 0.0;
            match locate {
                Locate::Bisect => {
                    // Bisect on the sign of g'.
                    let (mut lo, mut hi) = (t, t1);
                    for _ in 0..200 {
                        let mid = 0.5 * (lo + hi);
                        if mid <= lo || mid >= hi {
                            break;
                        }
                        if (probe(mid).g1 < 0.0) == neg_lo {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    if hi < b {
                        visit(0.5 * (lo + hi), None);
                    }
                }
                Locate::Newton => {
                    let (r, g) = newton_zero(&mut probe, t, t1, p, p1, neg_lo);
                    if r < b {
                        visit(r, Some(g));
                    }
                }
            }
        } else if p1.g1 == 0.0 && t1 < b {
            visit(t1, (locate == Locate::Newton).then_some(p1.g));
        }
        t = t1;
        p = p1;
    }
}

/// The zero in `(0, 1)` of the cubic Hermite polynomial with values `y0`, `y1` (of opposite
/// signs) and slopes `m0`, `m1` (per unit of `u`) at `u = 0` and `1`: Newton's method on the
/// polynomial, safeguarded by bisection on its sign, a dozen steps (no probe of `g`).
fn hermite_zero(y0: f64, m0: f64, y1: f64, m1: f64) -> f64 {
    let value = |u: f64| {
        let (u2, u3) = (u * u, u * u * u);
        (2.0 * u3 - 3.0 * u2 + 1.0) * y0
            + (u3 - 2.0 * u2 + u) * m0
            + (-2.0 * u3 + 3.0 * u2) * y1
            + (u3 - u2) * m1
    };
    let slope = |u: f64| {
        let u2 = u * u;
        (6.0 * u2 - 6.0 * u) * (y0 - y1)
            + (3.0 * u2 - 4.0 * u + 1.0) * m0
            + (3.0 * u2 - 2.0 * u) * m1
    };
    let (mut a, mut b) = (0.0, 1.0);
    let neg0 = y0 < 0.0;
    let mut u = y0 / (y0 - y1);
    for _ in 0..12 {
        let v = value(u);
        if (v < 0.0) == neg0 {
            a = u;
        } else {
            b = u;
        }
        let un = u - v / slope(u);
        u = if un > a && un < b { un } else { 0.5 * (a + b) };
    }
    u
}

/// The zero of `g'` in `[lo, hi]`, where `g'` changes sign (`neg_lo`: its sign at `lo`; `plo`,
/// `phi` the probes at the ends), and `g` there: Newton's method on `g'` with `g''`, from the
/// zero of the cubic Hermite interpolant of `g'` on the bracket (or the end where `|g'|` is
/// smaller), each step kept inside the bracket (else a bisection) and the bracket narrowed by
/// the sign of `g'`. `K`, the bound on `|g'''|` from `lo` to the search's end (`plo.k3`), holds
/// on the whole bracket. It stops when the bracket is two ulps wide, or when the error bound of
/// a Newton step `dx`, `K dx^2 / (2 (|g''| - K |dx|))` (the Taylor remainder of `g'`), is below
/// `eps |t| / 2`: the zero to about an ulp, within the rounding of `g'` itself. That last step
/// is taken without another probe, and `g` at its end is the last probe's Taylor polynomial
/// `g + g' dx + g'' dx^2 / 2`, within `K |dx|^3 / 6 <= eps |t| |g'| / 6` of it (below the
/// rounding of a probe).
fn newton_zero(
    probe: &mut impl FnMut(f64) -> Probe,
    mut lo: f64,
    mut hi: f64,
    plo: Probe,
    phi: Probe,
    neg_lo: bool,
) -> (f64, f64) {
    // The first point: the zero of the cubic Hermite interpolant of g' on the bracket (from g'
    // and g'' at its ends; no probe), whose error is O(h^4 |g'''''|), so that Newton's method
    // starts near the zero. It only chooses where to look: the bracket and the stopping rule
    // below decide.
    let (mut x, mut p) = {
        let u = hermite_zero(plo.g1, plo.g2 * (hi - lo), phi.g1, phi.g2 * (hi - lo));
        let x = lo + u * (hi - lo);
        if x > lo && x < hi {
            (x, probe(x))
        } else if plo.g1.abs() <= phi.g1.abs() {
            (lo, plo)
        } else {
            (hi, phi)
        }
    };
    let kb = if plo.k3 >= 0.0 { plo.k3 } else { f64::INFINITY };
    let taylor = |x: f64, p: &Probe, t: f64| {
        let dx = t - x;
        p.g + dx * (p.g1 + 0.5 * dx * p.g2)
    };
    for _ in 0..100 {
        if p.g1 == 0.0 {
            return (x, p.g);
        }
        if (p.g1 < 0.0) == neg_lo {
            lo = x;
        } else {
            hi = x;
        }
        if hi - lo <= 2.0 * f64::EPSILON * hi.abs().max(lo.abs()) {
            let m = 0.5 * (lo + hi);
            return (m, taylor(x, &p, m));
        }
        let dx = -p.g1 / p.g2;
        let xn = x + dx;
        if dx.is_finite() && xn > lo && xn < hi {
            let m2 = p.g2.abs() - kb * dx.abs();
            if m2 > 0.0 && kb * dx * dx <= m2 * f64::EPSILON * xn.abs() {
                return (xn, taylor(x, &p, xn));
            }
            x = xn;
        } else {
            x = 0.5 * (lo + hi);
        }
        p = probe(x);
    }
    // Not reached with finite probes; the value where it stopped, probed.
    let m = 0.5 * (lo + hi);
    (m, probe(m).g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A probe of an analytic function given as `[g, g', g'']`, with a bound `k3` on its third
    /// derivative.
    fn analytic(g: impl Fn(f64) -> [f64; 3], k3: f64) -> impl FnMut(f64) -> Probe {
        move |t| {
            let [g0, g1, g2] = g(t);
            Probe { g: g0, g1, g2, k3 }
        }
    }

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs())
    }

    /// The monotone windows and Newton's method find the zeros of `g'` that bisection with the
    /// proved steps alone finds, to a few ulps, with the value `g` there to its rounding, in far
    /// fewer probes: on `g = sin(3t) + 0.4 sin(7.3 t + 1) + 0.05 t^2` over `[0, 20]` (its
    /// zeros of `g'` also located independently, by bisection of the analytic `g'` on a grid
    /// of 20 000 intervals).
    #[test]
    fn newton_finds_the_zeros_bisection_finds() {
        let g = |t: f64| {
            [
                (3.0 * t).sin() + 0.4 * (7.3 * t + 1.0).sin() + 0.05 * t * t,
                3.0 * (3.0 * t).cos() + 0.4 * 7.3 * (7.3 * t + 1.0).cos() + 0.1 * t,
                -9.0 * (3.0 * t).sin() - 0.4 * 7.3 * 7.3 * (7.3 * t + 1.0).sin() + 0.1,
            ]
        };
        let k3 = 27.0 + 0.4 * 7.3f64.powi(3);
        let run = |locate: Locate| {
            let mut probes = 0usize;
            let mut probe = analytic(g, k3);
            let mut zeros = Vec::new();
            derivative_zeros_located(
                |t| {
                    probes += 1;
                    probe(t)
                },
                0.0,
                20.0,
                |t, v| zeros.push((t, v)),
                locate,
            );
            (zeros, probes)
        };
        let (bisected, bisect_probes) = run(Locate::Bisect);
        let (newton, newton_probes) = run(Locate::Newton);
        // The independent zeros of g'.
        let m = 20_000;
        let mut oracle = Vec::new();
        for i in 0..m {
            let (mut a, mut b) = (20.0 * i as f64 / m as f64, 20.0 * (i + 1) as f64 / m as f64);
            if (g(a)[1] < 0.0) == (g(b)[1] < 0.0) {
                continue;
            }
            for _ in 0..100 {
                let c = 0.5 * (a + b);
                if (g(c)[1] < 0.0) == (g(a)[1] < 0.0) {
                    a = c;
                } else {
                    b = c;
                }
            }
            oracle.push(a);
        }
        assert!(oracle.len() > 30, "{} zeros", oracle.len());
        assert_eq!(bisected.len(), oracle.len());
        assert_eq!(newton.len(), oracle.len());
        for ((&(tb, _), &(tn, vn)), &to) in bisected.iter().zip(&newton).zip(&oracle) {
            assert!(ulps(tb, to) <= 4.0 && ulps(tn, to) <= 4.0, "{tb} {tn} {to}");
            let v = vn.expect("Newton gives the value");
            // Within the rounding of g itself (a few ulps of the sum of its terms' sizes).
            let size = 1.4 + 0.05 * tn * tn;
            assert!(
                (v - g(tn)[0]).abs() <= 8.0 * f64::EPSILON * size,
                "{v} vs {}",
                g(tn)[0]
            );
        }
        eprintln!("probes: bisection {bisect_probes}, Newton {newton_probes}");
        assert!(
            3 * newton_probes < bisect_probes,
            "{newton_probes} vs {bisect_probes}"
        );
    }

    /// Edge cases of [`Locate::Newton`], each against its analytic zeros: a parabola (`K = 0`,
    /// one window to the end), a function whose `K` decays with `t` (a damped oscillation, the
    /// bound from `t` on, so Newton's steps back within a bracket need the bound from its
    /// start), a zero of `g'` exactly at a step's end, and a bound that is not a number (the
    /// search then takes its smallest steps over a short stretch and still finds the zero).
    #[test]
    fn newton_edge_cases() {
        let zeros = |probe: &mut dyn FnMut(f64) -> Probe, a: f64, b: f64| {
            let mut z = Vec::new();
            derivative_zeros_located(probe, a, b, |t, v| z.push((t, v)), Locate::Newton);
            z
        };
        // A parabola: g' = -2 (t - 1.3), K = 0.
        let mut parabola = analytic(|t| [-(t - 1.3) * (t - 1.3), -2.0 * (t - 1.3), -2.0], 0.0);
        let z = zeros(&mut parabola, 0.0, 4.0);
        assert_eq!(z.len(), 1);
        assert!(
            ulps(z[0].0, 1.3) <= 2.0 && z[0].1.unwrap().abs() <= 1e-30,
            "{z:?}"
        );
        // e^{-t} sin(5 t): g' = e^{-t} (5 cos 5t - sin 5t), zeros where tan 5t = 5; |g'''| <=
        // e^{-t} (1 + 5)^3, a bound that decays from each probe's time on.
        let damped = |t: f64| {
            let (e, s, c) = ((-t).exp(), (5.0 * t).sin(), (5.0 * t).cos());
            [e * s, e * (5.0 * c - s), e * (-24.0 * s - 10.0 * c)]
        };
        let mut probe = |t: f64| {
            let [g, g1, g2] = damped(t);
            Probe {
                g,
                g1,
                g2,
                k3: (-t).exp() * 216.0,
            }
        };
        let z = zeros(&mut probe, 0.0, 6.0);
        let expected: Vec<f64> = (0..10)
            .map(|n| (5.0f64.atan() + n as f64 * std::f64::consts::PI) / 5.0)
            .filter(|&t| t < 6.0)
            .collect();
        assert_eq!(z.len(), expected.len(), "{z:?}");
        for (&(t, v), &e) in z.iter().zip(&expected) {
            assert!((t - e).abs() <= 1e-14, "{t} vs {e}");
            assert!((v.unwrap() - damped(e)[0]).abs() <= 1e-15);
        }
        // g' = t - 1 on [0, 2] with the first step landing on its zero: g = (t - 1)^2 / 2, K = 0
        // would step to the end at once, so give K = 1 - 1e-9 and d = 1: the window
        // (d / K) (1 - 1e-9) is 1 exactly, where g' = 0 (the zero visited at the step's end).
        let mut exact = analytic(|t| [(t - 1.0) * (t - 1.0) / 2.0, t - 1.0, 1.0], 1.0 - 1e-9);
        let z = zeros(&mut exact, 0.0, 2.0);
        assert_eq!(z, vec![(1.0, Some(0.0))]);
        // A bound that is not a number: smallest steps, the zero still found.
        let mut nan = analytic(
            |t| [-(t - 1e-9) * (t - 1e-9), -2.0 * (t - 1e-9), -2.0],
            f64::NAN,
        );
        let z = zeros(&mut nan, 0.0, 3e-9);
        assert_eq!(z.len(), 1, "{z:?}");
        assert!((z[0].0 - 1e-9).abs() <= 1e-20, "{z:?}");
    }

    #[test]
    fn finds_a_transversal_root_to_an_ulp() {
        // g = sin t - 0.5 on [0, 3]: first root pi/6.
        let g = analytic(|t| [t.sin() - 0.5, t.cos(), -t.sin()], 1.0);
        let r = first_up_crossing(g, 0.0, 3.0, false).unwrap();
        assert!(ulps(r, std::f64::consts::FRAC_PI_6) <= 2.0, "{r}");
    }

    #[test]
    fn finds_the_first_of_several_roots() {
        // g = sin(5 t) - 0.99: the first root is asin(0.99) / 5, the next one 0.06 later.
        let g = analytic(
            |t| {
                let (s, c) = (5.0 * t).sin_cos();
                [s - 0.99, 5.0 * c, -25.0 * s]
            },
            125.0,
        );
        let r = first_up_crossing(g, 0.0, 10.0, false).unwrap();
        assert!(ulps(r, 0.99f64.asin() / 5.0) <= 4.0, "{r}");
    }

    #[test]
    fn finds_a_tiny_excursion_and_passes_a_near_miss() {
        // g = eps - (t - 1)^2 is above zero on (1 - sqrt eps, 1 + sqrt eps) only.
        for eps in [1e-6, 1e-9, 1e-12, 1e-16] {
            let g = analytic(
                move |t| [eps - (t - 1.0).powi(2), -2.0 * (t - 1.0), -2.0],
                0.0,
            );
            let r = first_up_crossing(g, 0.0, 2.0, false).unwrap();
            let want = 1.0 - eps.sqrt();
            assert!(
                (r - want).abs() <= 4.0 * f64::EPSILON,
                "eps {eps}: {r} vs {want}"
            );
        }
        // Below zero by 1e-9 at best: no root.
        let g = analytic(|t| [-1e-9 - (t - 1.0).powi(2), -2.0 * (t - 1.0), -2.0], 0.0);
        assert!(first_up_crossing(g, 0.0, 2.0, false).is_none());
    }

    #[test]
    fn an_exact_tangency_neither_chatters_nor_hangs() {
        // g = -(t - 1)^2 touches zero at t = 1 and is negative elsewhere.
        let mut calls = 0;
        let probe = |t: f64| {
            calls += 1;
            Probe {
                g: -(t - 1.0).powi(2),
                g1: -2.0 * (t - 1.0),
                g2: -2.0,
                k3: 0.0,
            }
        };
        let r = first_up_crossing(probe, 0.0, 2.0, false);
        assert!(r.is_none() || (r.unwrap() - 1.0).abs() < 1e-9);
        assert!(calls < 10_000, "{calls} evaluations");
    }

    #[test]
    fn leaving_the_surface_is_not_an_event() {
        // Just after an event g = 0 and g' < 0: the next root is the later one, at t = 2.
        let g = analytic(|t| [t * (t - 2.0), 2.0 * t - 2.0, 2.0], 0.0);
        let r = first_up_crossing(g, 0.0, 3.0, true).unwrap();
        assert!(ulps(r, 2.0) <= 2.0, "{r}");
    }
}
