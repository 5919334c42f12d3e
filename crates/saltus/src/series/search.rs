//! The earliest switch of any person in a window (module docs, "The search").

use super::flow::{N_MAX, Prepared, SeriesFlow, TOL};
use crate::events::first_up_crossing;

/// Roots of different people closer than this switch together (the value of
/// `crate::hybrid::TIE`, so that a crowd of identical people switches at once).
pub const TIE: f64 = 1e-10;

impl SeriesFlow {
    /// The earliest upward zero, in `(from, min(horizon, window_end)]`, of every person's event
    /// function (`g = h_k` in contact, `-h_k` in flight), with the people whose roots lie within
    /// [`TIE`] of it: `(tau, switched)`. Where there is none, `(min(horizon, window_end), [])`.
    ///
    /// `on_surface`: the people who switched at `from`, which must then be `tau0` (the search
    /// starts on their surface, [`first_up_crossing`] with `on_surface`); ignored elsewhere.
    /// Every person is cleared over the whole stretch by one pass over its polynomial
    /// coefficients where it can be, and searched with [`first_up_crossing`] where it cannot,
    /// the closest first, each search's end cut to the earliest root so far plus [`TIE`]
    /// (module docs, "The search").
    pub fn next_break(&mut self, from: f64, horizon: f64, on_surface: &[usize]) -> (f64, &[usize]) {
        self.switched.clear();
        let end0 = horizon.min(self.window_end());
        if end0.is_nan() || end0 <= from {
            return (from, &self.switched);
        }
        let kk = self.p.k;
        let n = self.n;
        let s0 = (from - self.tau0).max(0.0);
        let s1 = end0 - self.tau0;
        let at_start = s0 == 0.0;
        let b = self.bounds(s1, 0);
        // Tier 1: g_k(s) <= sum_i (G_i >= 0 ? G_i s1^i : G_i s0^i) + remainder on [s0, s1].
        let mut bound = std::mem::take(&mut self.bound);
        let mut babs = std::mem::take(&mut self.bound_abs);
        let mut cand = std::mem::take(&mut self.cand);
        cand.clear();
        {
            let rows = self.h_rows();
            let sign = &self.sign;
            for (((u, a), sg), h) in bound
                .iter_mut()
                .zip(babs.iter_mut())
                .zip(sign)
                .zip(&rows[..kk])
            {
                *u = sg * h;
                *a = h.abs();
            }
            let (mut p1, mut p0) = (1.0f64, 1.0f64);
            for i in 1..=n {
                p1 *= s1;
                p0 *= s0;
                let row = &rows[i * kk..(i + 1) * kk];
                for (((u, a), &sg), &h) in bound.iter_mut().zip(babs.iter_mut()).zip(sign).zip(row)
                {
                    let t = sg * h * if sg * h > 0.0 { p1 } else { p0 };
                    *u += t;
                    *a += t.abs();
                }
            }
        }
        let cstar = &self.p.cstar;
        let alpha = &self.p.alpha_abs;
        // The pass adds N + 1 terms: its rounding is at most (N + 1) eps of the sum of their
        // absolute values (module docs, "Rounding"), added here with room to spare.
        let slack = (n as f64 + 8.0) * TOL;
        for k in 0..kk {
            let rem = cstar[k] * b.e[0] + alpha[k] * b.direct[0];
            let on = at_start && on_surface.contains(&k);
            // (A NaN clears nobody.)
            let cleared = bound[k] + rem + slack * babs[k] < 0.0;
            if on {
                cand.push((f64::INFINITY, k, true));
            } else if !cleared {
                cand.push((0.0, k, false));
            }
        }
        self.bound = bound;
        self.bound_abs = babs;
        // Tier 2 and the order of the searches: on-surface people cleared by the slope bound,
        // the others by the exact value; the estimate -g/g' (linear model) orders the rest.
        let mut g = [0.0f64; N_MAX + 1];
        let mut keep = 0;
        for i in 0..cand.len() {
            let (_, k, on) = cand[i];
            self.g_coeffs(k, &mut g);
            let rem = cstar[k] * b.e[0] + alpha[k] * b.direct[0];
            if on {
                // g(s) <= G_0 + s (G_1 + sum_{i>=2} G_i^+ s1^(i-1) + rem / s1) with G_0 = 0 on
                // the surface (its rounding counts as 0): negative on (0, s1] if the bracket is.
                let mut slope = g[1];
                let mut pw = 1.0;
                let mut abs = g[1].abs();
                for &gi in &g[2..=n] {
                    pw *= s1;
                    slope += gi.max(0.0) * pw;
                    abs += gi.abs() * pw;
                }
                slope += rem / s1;
                if slope + 64.0 * TOL * abs < 0.0 {
                    continue;
                }
            }
            // g and g' at s0.
            let (mut v, mut d) = (0.0, 0.0);
            for i in (0..=n).rev() {
                d = d * s0 + v;
                v = v * s0 + g[i];
            }
            let est = if on {
                f64::MAX
            } else if v >= 0.0 {
                0.0
            } else if d > 0.0 {
                -v / d
            } else {
                f64::INFINITY
            };
            cand[keep] = (est, k, on);
            keep += 1;
        }
        cand.truncate(keep);
        cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut found = std::mem::take(&mut self.found);
        found.clear();
        let mut best = f64::INFINITY;
        let mut probes = 0u64;
        let mut searches = 0u64;
        for &(_, k, on) in &cand {
            let cur_end = if best.is_finite() {
                (best + TIE).min(end0)
            } else {
                end0
            };
            if cur_end <= from {
                break;
            }
            self.g_coeffs(k, &mut g);
            let se = cur_end - self.tau0;
            if best.is_finite() && !on {
                // Tier 1 again over the shorter stretch.
                let bb = self.bounds(se, 0);
                let rem = cstar[k] * bb.e[0] + alpha[k] * bb.direct[0];
                let (mut u, mut a, mut p1, mut p0) = (g[0], g[0].abs(), 1.0, 1.0);
                for &gi in &g[1..=n] {
                    p1 *= se;
                    p0 *= s0;
                    let t = gi * if gi > 0.0 { p1 } else { p0 };
                    u += t;
                    a += t.abs();
                }
                if u + rem + (n as f64 + 8.0) * TOL * a < 0.0 {
                    continue;
                }
            }
            let pre = Prepared::new(&g[..=n], se, &self.bounds(se, 3), cstar[k], alpha[k], 0);
            let tau0 = self.tau0;
            searches += 1;
            let probe = |t: f64| {
                probes += 1;
                pre.probe(t - tau0)
            };
            if let Some(t) = first_up_crossing(probe, from, cur_end, on) {
                found.push((k, t));
                best = best.min(t);
            }
        }
        self.stats.probes += probes;
        self.stats.searches += searches;
        self.cand = cand;
        let result = if best.is_finite() {
            for &(k, t) in &found {
                if t <= best + TIE {
                    self.switched.push(k);
                }
            }
            self.switched.sort_unstable();
            best
        } else {
            end0
        };
        self.found = found;
        (result, &self.switched)
    }
}
