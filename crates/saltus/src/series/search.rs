//! The earliest switch of any person in a window (module docs, "The search").

// The passes index several per-person (or per-mode) arrays by the same index; zips of that many
// iterators read worse and, measured, compiled to slower code here.
#![allow(clippy::needless_range_loop)]

use super::flow::{Prepared, SeriesFlow, TOL};
use super::kernel::{ErrorBounds, FlightCommon, N_MAX, Tones, bound_row, flight_pass};
use crate::engine::events::first_up_crossing;

/// Roots of different people closer than this switch together (the value of
/// `crate::engine::propagate::TIE`, so that a crowd of identical people switches at once).
pub const TIE: f64 = 1e-10;

impl SeriesFlow {
    /// The earliest upward zero, in `(from, min(horizon, window_end)]`, of every person's event
    /// function (`g = h_k` in contact, `-h_k` in flight), with the people whose roots lie within
    /// [`TIE`] of it: `(tau, switched)`. Where there is none, `(min(horizon, window_end), [])`.
    ///
    /// `on_surface`: the people who switched at `from`, which must then be `tau0` (the search
    /// starts on their surface, [`first_up_crossing`] with `on_surface`); ignored elsewhere.
    /// Every person is cleared over the whole stretch by one pass where it can be (over its
    /// polynomial's coefficients in contact, by a bound of its parabola and of the modes' motion
    /// in flight), and searched with [`first_up_crossing`] where it cannot, the closest first,
    /// each search's end cut to the earliest root so far plus [`TIE`] (module docs, "The
    /// search").
    pub fn next_break(&mut self, from: f64, horizon: f64, on_surface: &[usize]) -> (f64, &[usize]) {
        self.switched.clear();
        let end0 = horizon.min(self.window_end());
        if end0.is_nan() || end0 <= from {
            return (from, &self.switched);
        }
        let s0 = (from - self.tau0).max(0.0);
        let st = Stretch {
            from,
            end0,
            s0,
            s1: end0 - self.tau0,
            at_start: s0 == 0.0,
        };
        // Every bound of the remainder is taken at s1: it grows with s, so it holds on any
        // shorter stretch.
        let b = self.bounds(st.s1, 3);
        let mut cand = std::mem::take(&mut self.cand);
        cand.clear();
        // The slots of the people on their surface (at the start only; usually one), so that the
        // passes below test a slot, not the list, for each person.
        let on_slots: smallvec::SmallVec<[usize; 4]> = if st.at_start {
            on_surface.iter().map(|&k| self.p.slot[k]).collect()
        } else {
            smallvec::SmallVec::new()
        };
        self.contact_candidates(&st, &b, &on_slots, &mut cand);
        let mut dw = std::mem::take(&mut self.dw);
        if self.nc < self.p.k {
            self.flight_candidates(&st, &b, &on_slots, &mut dw, &mut cand);
        }
        let best = self.search_candidates(&st, &b, &mut cand, &dw);
        self.dw = dw;
        self.cand = cand;
        let result = if best.is_finite() {
            for &(k, t) in &self.found {
                if t <= best + TIE {
                    self.switched.push(k);
                }
            }
            self.switched.sort_unstable();
            best
        } else {
            end0
        };
        (result, &self.switched)
    }

    /// Tier 1 of [`SeriesFlow::next_break`], people in contact: each slot `i < nc` is cleared
    /// where `g(s) <= sum_i (G_i >= 0 ? G_i s1^i : G_i s0^i) + remainder < 0` over the stretch
    /// (one pass over the coefficient rows), else by [`quadratic_cleared`]; the others go into
    /// `cand` with their linear estimate (at the start; people on their surface last).
    #[inline]
    fn contact_candidates(
        &mut self,
        st: &Stretch,
        b: &ErrorBounds,
        on_slots: &[usize],
        cand: &mut Vec<(f64, usize, bool)>,
    ) {
        let (kk, n, nc) = (self.p.k, self.n, self.nc);
        let (s0, s1) = (st.s0, st.s1);
        let mut bound = std::mem::take(&mut self.bound);
        let mut babs = std::mem::take(&mut self.bound_abs);
        let rows = &self.co.h;
        let (bd, ba) = (&mut bound[..nc], &mut babs[..nc]);
        for ((u, a), h) in bd.iter_mut().zip(ba.iter_mut()).zip(&rows[..nc]) {
            *u = *h;
            *a = h.abs();
        }
        super::simd::dispatch(
            nc,
            #[inline(always)]
            || {
                let (mut p1, mut p0) = (1.0f64, 1.0f64);
                for i in 1..=n {
                    p1 *= s1;
                    p0 *= s0;
                    bound_row(bd, ba, &rows[i * kk..i * kk + nc], p1, p0);
                }
            },
        );
        // The pass adds N + 1 terms: its rounding is at most (N + 1) eps of the sum of their
        // absolute values (module docs, "Rounding"), added here with room to spare.
        let slack = (n as f64 + 8.0) * TOL;
        for i in 0..nc {
            let rem = self.p.cstar[i] * b.e[0] + self.p.alpha_abs[i] * b.direct[0];
            // (A NaN clears nobody.)
            let cleared = bd[i] + rem + slack * ba[i] < 0.0;
            if is_on(on_slots, i) {
                cand.push((f64::INFINITY, i, true));
            } else if !cleared && !quadratic_cleared(rows, kk, i, n, s0, s1, rem) {
                let est = if st.at_start {
                    linear_estimate(rows[i], rows[kk + i])
                } else {
                    0.0
                };
                cand.push((est, i, false));
            }
        }
        self.bound = bound;
        self.bound_abs = babs;
    }

    /// Tier 1 of [`SeriesFlow::next_break`], people in flight (`g = -h`): module docs, "The
    /// search" (`flight_cleared`). The modes' spread over the stretch goes into `dw`
    /// ([`SeriesFlow::mode_spread`]); every slot `i >= nc` not cleared goes into `cand` with its
    /// linear estimate ([`SeriesFlow::flight_estimate`]; people on their surface last).
    #[inline]
    fn flight_candidates(
        &mut self,
        st: &Stretch,
        b: &ErrorBounds,
        on_slots: &[usize],
        dw: &mut Vec<f64>,
        cand: &mut Vec<(f64, usize, bool)>,
    ) {
        let (kk, nc) = (self.p.k, self.nc);
        let (s0, s1) = (st.s0, st.s1);
        self.mode_spread(s1, b.e[0], dw);
        let mut bound = std::mem::take(&mut self.bound);
        let fast = match self.p.m {
            0 => self.flight_all::<0>(s0, s1, dw, &mut bound),
            1 => self.flight_all::<1>(s0, s1, dw, &mut bound),
            2 => self.flight_all::<2>(s0, s1, dw, &mut bound),
            3 => self.flight_all::<3>(s0, s1, dw, &mut bound),
            4 => self.flight_all::<4>(s0, s1, dw, &mut bound),
            _ => false,
        };
        for i in nc..kk {
            let cleared = if fast {
                bound[i] > 0.0
            } else {
                self.flight_cleared(i, s0, s1, dw)
            };
            if is_on(on_slots, i) {
                cand.push((f64::INFINITY, i, true));
            } else if !cleared {
                cand.push((self.flight_estimate(i, s0), i, false));
            }
        }
        self.bound = bound;
    }

    /// The searches of [`SeriesFlow::next_break`], in the order of the linear estimate `-g/g'`
    /// (people on their surface last); after the first root, each is first checked again by its
    /// one-pass bound over the shorter stretch, and only then are its coefficients formed. Every
    /// bound of the remainder is taken at s1 (`b`). Each search ([`first_up_crossing`]) ends at
    /// the earliest root so far plus [`TIE`]; the roots go into `self.found` as `(person, tau)`.
    /// Returns the earliest (infinite where there is none).
    #[inline]
    fn search_candidates(
        &mut self,
        st: &Stretch,
        b: &ErrorBounds,
        cand: &mut [(f64, usize, bool)],
        dw: &[f64],
    ) -> f64 {
        let (kk, n, nc) = (self.p.k, self.n, self.nc);
        let (from, end0, s0, s1) = (st.from, st.end0, st.s0, st.s1);
        let perm = &self.p.perm;
        cand.sort_by(|x, y| x.0.total_cmp(&y.0).then(perm[x.1].cmp(&perm[y.1])));
        let mut found = std::mem::take(&mut self.found);
        found.clear();
        let mut best = f64::INFINITY;
        let mut probes = 0u64;
        let mut searches = 0u64;
        let tau0 = self.tau0;
        let mut g = [0.0f64; N_MAX + 1];
        for &(_, slot, on) in cand.iter() {
            let cur_end = if best.is_finite() {
                (best + TIE).min(end0)
            } else {
                end0
            };
            if cur_end <= from {
                break;
            }
            let se = cur_end - tau0;
            let rem = self.p.cstar[slot] * b.e[0] + self.p.alpha_abs[slot] * b.direct[0];
            // The coefficient bound over [s0, se] (the rows in contact).
            let poly_cleared = |g: &mut dyn Iterator<Item = f64>| -> bool {
                let (mut u, mut a, mut p1, mut p0) = (0.0, 0.0, 1.0, 1.0);
                for gi in g {
                    let t = gi * if gi > 0.0 { p1 } else { p0 };
                    u += t;
                    a += t.abs();
                    p1 *= se;
                    p0 *= s0;
                }
                u + rem + (n as f64 + 8.0) * TOL * a < 0.0
            };
            if best.is_finite() && !on {
                let cleared = if slot < nc {
                    poly_cleared(&mut self.co.h[slot..].iter().step_by(kk).take(n + 1).copied())
                } else {
                    self.flight_cleared(slot, s0, se, dw)
                };
                if cleared {
                    continue;
                }
            }
            self.g_coeffs(slot, &mut g);
            if best.is_finite() && !on && slot >= nc && poly_cleared(&mut g[..=n].iter().copied()) {
                continue;
            }
            if on && surface_cleared(&g[..=n], se, s1, rem) {
                continue;
            }
            let pre = Prepared::new(
                &g[..=n],
                se,
                b,
                self.p.cstar[slot],
                self.p.alpha_abs[slot],
                0,
            );
            searches += 1;
            let probe = |t: f64| {
                probes += 1;
                pre.probe(t - tau0)
            };
            if let Some(t) = first_up_crossing(probe, from, cur_end, on) {
                found.push((perm[slot], t));
                best = best.min(t);
            }
        }
        self.stats.probes += probes;
        self.stats.searches += searches;
        self.found = found;
        best
    }

    /// For each mode, bounds over `[0, s1]` of what is left of `w_j` and `w_j'` beyond their
    /// first-order parts `W_{j,0} + W_{j,1} s` and `W_{j,1} + 2 W_{j,2} s`: the polynomials'
    /// higher terms (`sum_{i >= 2} |W_{j,i}| s1^i`, and the derivative's) plus the remainder
    /// (`|e_w| <= E_0`, `|e_w'| <= s_j E_0`), into `dw` (`w` then `w'`).
    fn mode_spread(&self, s1: f64, e0: f64, dw: &mut Vec<f64>) {
        let (m, n) = (self.p.m, self.n);
        dw.clear();
        dw.resize(2 * m, 0.0);
        let w = &self.co.w;
        let round = 1.0 + 4.0 * (n as f64 + 2.0) * TOL;
        // Row by row (each row's modes contiguous), each mode's sums in the order of `i`.
        let (a, c) = dw.split_at_mut(m);
        if m > 0 {
            let rows = w[2 * m..].chunks_exact(m).zip(w[3 * m..].chunks_exact(m));
            let mut pw = s1;
            for (i, (row, next)) in (2..=n).zip(rows) {
                pw *= s1;
                let q = (i + 1) as f64;
                for (((aj, cj), x), y) in a.iter_mut().zip(c.iter_mut()).zip(row).zip(next) {
                    *aj += x.abs() * pw;
                    *cj += q * y.abs() * pw;
                }
            }
        }
        for j in 0..m {
            a[j] = (a[j] + e0) * round;
            c[j] = (c[j] + e0 / self.p.inv_sig_mode[j]) * round;
        }
    }

    /// Whether the person in flight in `slot` is proved to stay in flight (`h > 0`) on
    /// `[s0, s1]`. With its parabola `u`, the modes' first-order parts and the actuator's,
    /// `h(s) >= Q(s) - spread - sum |alpha| nu^2 s1^2 / 2`, where
    /// `Q(s) = r^2 (u - sum_j phi_j (W_j0 + W_j1 s)) + 2 gamma r (u' - sum_j phi_j (W_j1 +
    /// 2 W_j2 s)) + a(tau0) + a'(tau0) s` is concave (so least at an end) and
    /// `spread = sum_j |phi_j| (r^2 dw_j + 2 gamma r dw'_j)` bounds the modes' higher terms
    /// ([`SeriesFlow::mode_spread`], computed at a stretch containing this one). The few sums'
    /// rounding is covered by 64 eps of their absolute terms.
    fn flight_cleared(&self, i: usize, s0: f64, s1: f64, dw: &[f64]) -> bool {
        let p = &self.p;
        let (kk, m) = (p.k, p.m);
        let w = &self.co.w;
        let (r2, d) = (p.r2[i], p.d[i]);
        let (u0, v0) = self.flight_at_tau0(i);
        // z and z' to first order: z = za + zb s (+ -s^2/2 from u), z' = zc + zd s (- s).
        let (mut za, mut zb, mut zd) = (u0, v0, -1.0);
        let mut spread = 0.0;
        let mut size = 0.0;
        for j in 0..m {
            let ph = p.phi[j * kk + i];
            za -= ph * w[j];
            zb -= ph * w[m + j];
            zd -= ph * 2.0 * w[2 * m + j];
            spread += ph.abs() * (r2 * dw[j] + d * dw[m + j]);
            size += ph.abs() * (w[j].abs() + w[m + j].abs() + 2.0 * w[2 * m + j].abs());
        }
        let (a0, a1) = p.actuator_at(i, &self.co.ere, &self.co.eim);
        // Q(s) = r^2 (za + zb s - s^2/2) + d (zb + zd s) + a0 + a1 s.
        let q = |s: f64| r2 * (za + zb * s - 0.5 * s * s) + d * (zb + zd * s) + a0 + a1 * s;
        let curv = 0.5 * p.alpha_nu2[i] * s1 * s1;
        let low = q(s0).min(q(s1)) - spread - curv;
        let terms = (r2 + d) * (u0.abs() + v0.abs() + size + 1.0) * (1.0 + s1) * (1.0 + s1)
            + spread
            + (a0.abs() + a1.abs() * s1)
            + curv;
        low - 64.0 * TOL * terms > 0.0
    }

    /// [`flight_pass`] over every person in flight into `bound[nc..]`, where the actuators are
    /// none or uniform (else `false`: the caller uses [`SeriesFlow::flight_cleared`]).
    fn flight_all<const MM: usize>(&self, s0: f64, s1: f64, dw: &[f64], bound: &mut [f64]) -> bool {
        let p = &self.p;
        let (kk, nc) = (p.k, self.nc);
        let (are, aim, er, ei, nu) = match p.tones {
            Tones::General => return false,
            Tones::Uniform => (
                &p.are[nc..kk],
                &p.aim[nc..kk],
                self.co.ere[0],
                self.co.eim[0],
                p.classes[0],
            ),
            // No actuators: zero amplitudes (the flight data serve as a slice of the right
            // length, multiplied by zero phasors).
            Tones::None => (&self.fl_t[nc..kk], &self.fl_t[nc..kk], 0.0, 0.0, 0.0),
        };
        let w = &self.co.w;
        let m = MM;
        let c = FlightCommon::<MM> {
            tau0: self.tau0,
            s0,
            s1,
            w0: std::array::from_fn(|j| w[j]),
            w1: std::array::from_fn(|j| w[m + j]),
            w2: std::array::from_fn(|j| w[2 * m + j]),
            dw: std::array::from_fn(|j| dw[j]),
            dv: std::array::from_fn(|j| dw[m + j]),
            er,
            ei,
            nu,
        };
        let phi: [&[f64]; MM] = std::array::from_fn(|j| &p.phi[j * kk + nc..(j + 1) * kk]);
        super::simd::dispatch(
            kk - nc,
            #[inline(always)]
            || {
                flight_pass::<MM>(
                    &mut bound[nc..kk],
                    &self.fl_t[nc..kk],
                    &self.fl_u[nc..kk],
                    &self.fl_v[nc..kk],
                    &p.r2[nc..kk],
                    &p.d[nc..kk],
                    &p.alpha_nu2[nc..kk],
                    are,
                    aim,
                    phi,
                    &c,
                )
            },
        );
        true
    }

    /// The linear estimate of the person in flight's switch, `-g / g'` at `s0` (`g = -h`;
    /// `h`, `h'` at `tau0` from its parabola, the modes and the actuator; at `s0 > 0`, none).
    fn flight_estimate(&self, i: usize, s0: f64) -> f64 {
        if s0 > 0.0 {
            return 0.0;
        }
        let p = &self.p;
        let (kk, m) = (p.k, p.m);
        let w = &self.co.w;
        let (u0, v0) = self.flight_at_tau0(i);
        let (mut z, mut zd, mut zdd) = (u0, v0, -1.0);
        for j in 0..m {
            let ph = p.phi[j * kk + i];
            z -= ph * w[j];
            zd -= ph * w[m + j];
            zdd -= ph * 2.0 * w[2 * m + j];
        }
        let (a0, a1) = p.actuator_at(i, &self.co.ere, &self.co.eim);
        let h = p.r2[i] * z + p.d[i] * zd + a0;
        let h1 = p.r2[i] * zd + p.d[i] * zdd + a1;
        linear_estimate(-h, -h1)
    }
}

/// The bound of a person in contact with its quadratic part exact: `g(s) <= max over [s0, s1] of
/// G_0 + G_1 s + G_2 s^2 + sum_{i >= 3} (G_i >= 0 ? G_i s1^i : G_i s0^i) + rem` (the quadratic's
/// maximum at an end or at its vertex), for the people the one-pass bound did not clear.
fn quadratic_cleared(
    rows: &[f64],
    kk: usize,
    i: usize,
    n: usize,
    s0: f64,
    s1: f64,
    rem: f64,
) -> bool {
    let (g0, g1, g2) = (rows[i], rows[kk + i], rows[2 * kk + i]);
    let q = |s: f64| g0 + s * (g1 + s * g2);
    let mut top = q(s0).max(q(s1));
    if g2 < 0.0 {
        let v = -g1 / (2.0 * g2);
        if v > s0 && v < s1 {
            top = top.max(q(v));
        }
    }
    let (mut tail, mut abs) = (0.0, g0.abs() + g1.abs() * s1 + g2.abs() * s1 * s1);
    let (mut p1, mut p0) = (s1 * s1, s0 * s0);
    // Rows 3 ..= n of slot i (a strided walk: no index to check per row).
    for &gi in rows[3 * kk + i..]
        .iter()
        .step_by(kk)
        .take(n.saturating_sub(2))
    {
        p1 *= s1;
        p0 *= s0;
        let t = gi * if gi > 0.0 { p1 } else { p0 };
        tail += t;
        abs += t.abs();
    }
    top + tail + rem + (n as f64 + 16.0) * TOL * abs < 0.0
}

/// Where `g + g1 s` reaches 0 (0 if `g >= 0`, infinite if it does not rise): the order of the
/// searches, not a bound.
fn linear_estimate(g: f64, g1: f64) -> f64 {
    if g >= 0.0 {
        0.0
    } else if g1 > 0.0 {
        -g / g1
    } else {
        f64::INFINITY
    }
}

/// The stretch one search of [`SeriesFlow::next_break`] covers: `(from, end0]` in time, `[s0, s1]`
/// in the window's own time `s = tau - tau0`, and whether it starts at the window's start
/// (`s0 = 0`).
#[derive(Debug, Clone, Copy)]
struct Stretch {
    from: f64,
    end0: f64,
    s0: f64,
    s1: f64,
    at_start: bool,
}

/// Whether slot `i` is one of the people on their surface, `on_slots` (usually none or one).
#[inline(always)]
fn is_on(on_slots: &[usize], i: usize) -> bool {
    match on_slots.len() {
        0 => false,
        1 => i == on_slots[0],
        _ => on_slots.contains(&i),
    }
}

/// Whether a person on its surface is cleared over `(0, se]` by its coefficients `g` (`G_0 .. G_N`):
/// `g(s) <= G_0 + s (G_1 + sum_{i>=2} G_i^+ se^(i-1) + rem / s1)` with `G_0 = 0` on the surface (its
/// rounding counts as 0), negative on `(0, se]` if the bracket is (`E_0(s) / s` grows with s).
#[inline]
fn surface_cleared(g: &[f64], se: f64, s1: f64, rem: f64) -> bool {
    let mut slope = g[1];
    let mut pw = 1.0;
    let mut abs = g[1].abs();
    for &gi in &g[2..] {
        pw *= se;
        slope += gi.max(0.0) * pw;
        abs += gi.abs() * pw;
    }
    slope += rem / s1;
    slope + 64.0 * TOL * abs < 0.0
}
