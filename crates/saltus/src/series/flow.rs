//! The series of one contact set: the expansion, the window, states, probes and
//! state-transition matrices (module docs, "The recursion" to "Rounding").

use super::kernel::{Coeffs, ErrorBounds, INV, N_MAX, N_MIN, Params, error_bounds, horner2};
use super::system::{ContactSet, CrowdSystem, STATE_MAX, SeriesError, TAU_MAX};
use crate::engine::events::Probe;
use std::sync::Arc;

/// The unit roundoff `2^-53`: the truncation error over a window is at most this times the
/// state's size there.
pub const TOL: f64 = f64::EPSILON / 2.0;
/// The largest derivative order [`SeriesFlow::probe_linear`] takes.
pub const MAX_DERIVATIVE: usize = 3;

/// The exact flow of one contact set from `(tau0, x0)`: a Taylor series of degree `N` in
/// `s = tau - tau0` with a rigorous remainder bound below rounding over its window
/// `[tau0, tau0 + H]` (module docs).
///
/// The people in contact occupy the first `nc` slots of every per-person array and are the only
/// ones the recursion runs over; a person in flight is the parabola of its take-off,
/// `u_k = u0 + v0 (tau - t_k) - (tau - t_k)^2 / 2`, `z_k = u_k - sum_j phi_kj w_j`
/// (module docs, "People in flight").
#[derive(Debug, Clone)]
pub struct SeriesFlow {
    sys: Arc<CrowdSystem>,
    pub(crate) p: Params,
    contact: ContactSet,
    /// People in contact (the first `nc` slots).
    pub(crate) nc: usize,
    pub(crate) tau0: f64,
    /// The truncation degree `N` and the window length `H`.
    pub(crate) n: usize,
    pub(crate) h_win: f64,
    pub(crate) co: Coeffs,
    /// `|X_{N+1}|_w`.
    pub(crate) x_next: f64,
    /// The window length to aim for next, the degree to try first, and the recent piece length.
    h_target: f64,
    n_pred: usize,
    gap: f64,
    last_event: f64,
    /// Per slot (for the people in flight): the take-off time, and `u`, `u'` there.
    pub(crate) fl_t: Vec<f64>,
    pub(crate) fl_u: Vec<f64>,
    pub(crate) fl_v: Vec<f64>,
    /// Scratch: the state at a restart, the homogeneous series of the STM.
    scratch_z: Vec<f64>,
    scratch_w: Vec<f64>,
    hom: Coeffs,
    pub(crate) stats: Stats,
    // The search's buffers (search.rs).
    pub(crate) found: Vec<(usize, f64)>,
    pub(crate) switched: Vec<usize>,
    pub(crate) cand: Vec<(f64, usize, bool)>,
    pub(crate) bound: Vec<f64>,
    pub(crate) bound_abs: Vec<f64>,
    pub(crate) dw: Vec<f64>,
    /// The people switched at `tau0` by the restart that began this window.
    started_switched: Vec<usize>,
}

/// Counters of the work done (solver statistics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Expansions (a new contact set, a window end, or a restart by the caller).
    pub expansions: u64,
    /// Orders of the recursion computed (each a pass over the people in contact).
    pub orders: u64,
    /// Probes of the event search.
    pub probes: u64,
    /// People the one-pass bounds could not clear, searched with `first_up_crossing`.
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
        let p = Params::new(&sys, contact.flags());
        let co = Coeffs::new(&p);
        let hom = Coeffs::new(&p);
        let h_cap = p.h_cap;
        let m = p.m;
        let mut flow = SeriesFlow {
            sys,
            contact: contact.clone(),
            nc: contact.count(),
            tau0,
            n: N_MIN,
            h_win: 0.0,
            co,
            x_next: 0.0,
            h_target: h_cap,
            n_pred: 12,
            gap: h_cap,
            last_event: tau0,
            fl_t: vec![0.0; kk],
            fl_u: vec![0.0; kk],
            fl_v: vec![0.0; kk],
            scratch_z: vec![0.0; 2 * kk],
            scratch_w: vec![0.0; 2 * m],
            hom,
            p,
            stats: Stats::default(),
            found: Vec::new(),
            switched: Vec::new(),
            cand: Vec::new(),
            bound: vec![0.0; kk],
            bound_abs: vec![0.0; kk],
            dw: Vec::new(),
            started_switched: Vec::new(),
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

    /// The people switched at `tau0` by the restart that began this window (on their surface
    /// there: pass them to [`SeriesFlow::next_break`] from `tau0`).
    pub fn switched_at_tau0(&self) -> &[usize] {
        &self.started_switched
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
        self.p.tr_person[..self.nc].iter().sum::<f64>() + self.p.tr_modes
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
        self.started_switched.clear();
        self.started_switched.extend_from_slice(switched);
        for &k in switched {
            self.contact.toggle(k);
            let i = self.p.slot[k];
            if self.contact.contains(k) {
                self.move_slot(i, self.nc);
                self.nc += 1;
            } else {
                self.move_slot(i, self.nc - 1);
                self.nc -= 1;
            }
        }
        self.tau0 = tau0;
        self.load(x0);
        self.expand();
        Ok(())
    }

    /// Swaps slots `a` and `b`: their constants, their initial rows and their flight data.
    fn move_slot(&mut self, a: usize, b: usize) {
        if a == b {
            return;
        }
        self.p.swap_slots(a, b);
        self.co.swap_initial(self.p.k, a, b);
        self.fl_t.swap(a, b);
        self.fl_u.swap(a, b);
        self.fl_v.swap(a, b);
    }

    /// `sum_j phi_kj v_j` of the person in `slot`, for a vector `v` of modal values with stride
    /// `stride` from `off` (`v[off + stride j]`).
    #[inline]
    fn phi_dot(&self, slot: usize, v: &[f64], off: usize, stride: usize) -> f64 {
        let kk = self.p.k;
        (0..self.p.m)
            .map(|j| self.p.phi[j * kk + slot] * v[off + stride * j])
            .sum()
    }

    /// Ends the piece at `tau` (in the window), switches `switched` and restarts there from the
    /// flow's own state: the propagation's path, with no copy of the state.
    pub fn advance_to(&mut self, tau: f64, switched: &[usize]) {
        debug_assert!(tau >= self.tau0 && tau <= self.window_end());
        let s = tau - self.tau0;
        let (kk, m, n, nc) = (self.p.k, self.p.m, self.n, self.nc);
        // The state at tau of the people in contact and of the modes, by Horner.
        {
            let (zs, vs) = self.scratch_z.split_at_mut(kk);
            let (zs, vs) = (&mut zs[..nc], &mut vs[..nc]);
            let z = &self.co.z;
            zs.copy_from_slice(&z[n * kk..n * kk + nc]);
            let np1 = (n + 1) as f64;
            for (v, zn) in vs.iter_mut().zip(&z[(n + 1) * kk..(n + 1) * kk + nc]) {
                *v = np1 * zn;
            }
            super::simd::dispatch(
                nc,
                #[inline(always)]
                || {
                    for i in (0..n).rev() {
                        let zi = &z[i * kk..i * kk + nc];
                        let zi1 = &z[(i + 1) * kk..(i + 1) * kk + nc];
                        horner2(zs, vs, zi, zi1, s, (i + 1) as f64);
                    }
                },
            );
            let w = &self.co.w;
            let (wa, wb) = self.scratch_w.split_at_mut(m);
            match m {
                1 => modes_horner::<1>(w, n, s, wa, wb),
                2 => modes_horner::<2>(w, n, s, wa, wb),
                3 => modes_horner::<3>(w, n, s, wa, wb),
                4 => modes_horner::<4>(w, n, s, wa, wb),
                _ => {
                    for j in 0..m {
                        let mut a = w[n * m + j];
                        let mut b = (n + 1) as f64 * w[(n + 1) * m + j];
                        for i in (0..n).rev() {
                            a = a * s + w[i * m + j];
                            b = b * s + (i + 1) as f64 * w[(i + 1) * m + j];
                        }
                        wa[j] = a;
                        wb[j] = b;
                    }
                }
            }
        }
        self.note_piece(tau, !switched.is_empty());
        self.started_switched.clear();
        self.started_switched.extend_from_slice(switched);
        self.co.z[..nc].copy_from_slice(&self.scratch_z[..nc]);
        self.co.z[kk..kk + nc].copy_from_slice(&self.scratch_z[kk..kk + nc]);
        self.co.w[..m].copy_from_slice(&self.scratch_w[..m]);
        self.co.w[m..2 * m].copy_from_slice(&self.scratch_w[m..2 * m]);
        for &k in switched {
            self.contact.toggle(k);
            let i = self.p.slot[k];
            let w = std::mem::take(&mut self.scratch_w);
            let (pw, pv) = (self.phi_dot(i, &w, 0, 1), self.phi_dot(i, &w, m, 1));
            self.scratch_w = w;
            if self.contact.contains(k) {
                // Touch-down: z = u - sum_j phi w_j from its parabola.
                let dt = tau - self.fl_t[i];
                let u = self.fl_u[i] + self.fl_v[i] * dt - 0.5 * dt * dt;
                let v = self.fl_v[i] - dt;
                self.co.z[i] = u - pw;
                self.co.z[kk + i] = v - pv;
                self.move_slot(i, self.nc);
                self.nc += 1;
            } else {
                // Take-off: u = z + sum_j phi w_j, the start of its parabola.
                self.fl_t[i] = tau;
                self.fl_u[i] = self.co.z[i] + pw;
                self.fl_v[i] = self.co.z[kk + i] + pv;
                self.move_slot(i, self.nc - 1);
                self.nc -= 1;
            }
        }
        self.tau0 = tau;
        self.expand();
    }

    /// Adapts the window length aimed at: after an event, a few times the recent spacing of
    /// events (a geometric mean); after a window end with no event, twice the window.
    fn note_piece(&mut self, tau: f64, event: bool) {
        let piece = tau - self.tau0;
        let cap = self.p.h_cap;
        if !(piece >= 0.0 && piece <= self.h_win) {
            // A restart elsewhere (by the caller): nothing learnt.
            self.last_event = tau;
            return;
        }
        if event {
            let spacing = tau - self.last_event;
            if spacing > 0.0 {
                self.gap = (self.gap * spacing).sqrt();
            }
            self.last_event = tau;
            self.h_target = (3.0 * self.gap).min(cap);
        } else if piece >= 0.999 * self.h_win {
            self.h_target = (2.0 * self.h_win).min(cap);
        }
    }

    /// The initial rows from a state at `tau0` (people in flight: their parabola from there).
    fn load(&mut self, x0: &[f64]) {
        let (kk, m) = (self.p.k, self.p.m);
        for j in 0..m {
            self.co.w[j] = x0[2 * kk + 2 * j];
            self.co.w[m + j] = x0[2 * kk + 2 * j + 1];
        }
        for i in 0..kk {
            let k = self.p.perm[i];
            if i < self.nc {
                self.co.z[i] = x0[2 * k];
                self.co.z[kk + i] = x0[2 * k + 1];
            } else {
                self.fl_t[i] = self.tau0;
                self.fl_u[i] = x0[2 * k] + self.phi_dot(i, x0, 2 * kk, 2);
                self.fl_v[i] = x0[2 * k + 1] + self.phi_dot(i, x0, 2 * kk + 1, 2);
            }
        }
    }

    /// The expansion at `tau0`: orders until the remainder bound holds over the window aimed
    /// at, then the window (module docs, "The window").
    fn expand(&mut self) {
        self.stats.expansions += 1;
        let nc = self.nc;
        self.co.load_tones(&self.p, self.tau0);
        self.co.init::<true>(&self.p, nc);
        let want = self.n_pred.clamp(N_MIN, N_MAX);
        self.co.steps::<true>(&self.p, nc, 0, want);
        self.stats.orders += want as u64 + 2;
        let p = &self.p;
        let [x0, x1, x2] = self.co.xnorms::<3>(p, nc, 0, false);
        let force = p.force_scale;
        let scale = |h: f64| x0.max(x1 * h).max(x2 * h * h).max(force * h);
        let mut h = self.h_target.min(p.h_cap);
        let mut n = want;
        // |X_n| and |X_{n+1}| for the degree n being tried.
        let [mut xn, mut xn1] = self.co.xnorms::<2>(p, nc, n, true);
        let mut first = true;
        // The error at the degree chosen and at h.
        let mut err;
        loop {
            if first && n > N_MIN {
                let e = self.window_error(n - 1, h, xn);
                if e <= TOL * scale(h) {
                    n -= 1;
                    xn1 = xn;
                    err = e;
                    self.n_pred = n;
                    break;
                }
            }
            err = self.window_error(n, h, xn1);
            if err <= TOL * scale(h) {
                self.n_pred = n;
                break;
            }
            if n == N_MAX {
                // The degree cannot grow: shorten the window until the bound holds (the error
                // vanishes faster than the scale as h -> 0).
                let (mut lo, mut hi) = (0.0, h);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if self.window_error(n, mid, xn1) <= TOL * scale(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                h = lo;
                err = self.window_error(n, h, xn1);
                self.n_pred = n;
                break;
            }
            first = false;
            self.co.steps::<true>(&self.p, nc, n + 1, n + 1);
            self.stats.orders += 1;
            n += 1;
            xn = xn1;
            xn1 = self.co.xnorm(&self.p, nc, n + 1, true);
        }
        // The bound holds at h with some room: lengthen the window by the power the error grows
        // with, and keep the longer one if the bound holds there too.
        let cap = self.p.h_cap;
        let room = TOL * scale(h) / err;
        if room > 1.5 && h < cap {
            let longer = (h * room.powf(1.0 / (n + 3) as f64)).min(cap);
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
        let nc = self.nc;
        self.co.load_tones(&self.p, self.tau0);
        self.co.init::<true>(&self.p, nc);
        self.co.steps::<true>(&self.p, nc, 0, n);
        self.n = n;
        self.h_win = h;
        self.x_next = self.co.xnorm(&self.p, nc, n + 1, true);
    }

    /// `sum_{m <= 2} (E_m(h) + D_m(h)) h^m / m!` for degree `n` (module docs, "The window"):
    /// the truncation error of the state, of every `h_k` and of the two derivatives a probe
    /// reports, over the window's scale. (`E_0` alone would leave `g'`, `g''` errors up to
    /// `~N^2` ulps of the scale at the window's end, which the proof of `events` does not
    /// allow for.)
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

    /// `u` and `u'` at `tau0` of the person in flight in `slot`.
    #[inline]
    pub(crate) fn flight_at_tau0(&self, slot: usize) -> (f64, f64) {
        let dt = self.tau0 - self.fl_t[slot];
        (
            self.fl_u[slot] + self.fl_v[slot] * dt - 0.5 * dt * dt,
            self.fl_v[slot] - dt,
        )
    }

    /// `Z_{k,0..=N+1}` of the person in `slot` into `z`: the recursion's rows in contact;
    /// `U_n - sum_j phi_kj W_{j,n}` in flight (`U = u(tau0), u'(tau0), -1/2, 0, ...`).
    pub(crate) fn z_coeffs(&self, slot: usize, z: &mut [f64; N_MAX + 2]) {
        let (kk, m, n) = (self.p.k, self.p.m, self.n);
        if slot < self.nc {
            for (i, zi) in z.iter_mut().enumerate().take(n + 2) {
                *zi = self.co.z[i * kk + slot];
            }
        } else {
            let (u0, v0) = self.flight_at_tau0(slot);
            z[..n + 2].iter_mut().for_each(|v| *v = 0.0);
            for j in 0..m {
                let ph = self.p.phi[j * kk + slot];
                if ph != 0.0 {
                    for (zi, row) in z[..n + 2].iter_mut().zip(self.co.w.chunks_exact(m)) {
                        *zi -= ph * row[j];
                    }
                }
            }
            z[0] += u0;
            z[1] += v0;
            z[2] += -0.5;
        }
    }

    /// The coefficients `G_{0..=N}` of person `slot`'s event function (`g = h` in contact, `-h`
    /// in flight) into `g`. In flight, `H_n = r^2 Z_n + 2 gamma r (n+1) Z_{n+1} + A_n`, with
    /// `A_n = Re(alpha e^{i nu tau0} (i nu)^n / n!)` per tone.
    pub(crate) fn g_coeffs(&self, slot: usize, g: &mut [f64; N_MAX + 1]) {
        let (kk, n) = (self.p.k, self.n);
        if slot < self.nc {
            for (i, gi) in g.iter_mut().enumerate().take(n + 1) {
                *gi = self.co.h[i * kk + slot];
            }
            return;
        }
        let mut z = [0.0; N_MAX + 2];
        self.z_coeffs(slot, &mut z);
        let (r2, d) = (self.p.r2[slot], self.p.d[slot]);
        for (i, gi) in g.iter_mut().enumerate().take(n + 1) {
            *gi = r2 * z[i] + d * (i + 1) as f64 * z[i + 1];
        }
        for l in 0..self.p.layers {
            let ix = l * kk + slot;
            let (ar, ai) = (self.p.are[ix], self.p.aim[ix]);
            if ar == 0.0 && ai == 0.0 {
                continue;
            }
            let c = self.p.acls[ix];
            let nu = self.p.classes[c];
            let (er, ei) = (self.co.ere[c], self.co.eim[c]);
            let (mut tr, mut ti) = (ar * er - ai * ei, ar * ei + ai * er);
            for (i, gi) in g.iter_mut().enumerate().take(n + 1) {
                *gi += tr;
                let q = nu * INV[i + 1];
                let t = tr;
                tr = -ti * q;
                ti = t * q;
            }
        }
        for gi in g.iter_mut().take(n + 1) {
            *gi = -*gi;
        }
    }

    /// The state at `tau` in `[tau0, window_end]`, into `out` (length `2K + 2M`).
    pub fn state(&self, tau: f64, out: &mut [f64]) {
        let s = tau - self.tau0;
        let (kk, m, n) = (self.p.k, self.p.m, self.n);
        let w = &self.co.w;
        let mut wv = vec![0.0; 2 * m];
        for j in 0..m {
            let mut a = w[n * m + j];
            let mut b = (n + 1) as f64 * w[(n + 1) * m + j];
            for i in (0..n).rev() {
                a = a * s + w[i * m + j];
                b = b * s + (i + 1) as f64 * w[(i + 1) * m + j];
            }
            out[2 * kk + 2 * j] = a;
            out[2 * kk + 2 * j + 1] = b;
            wv[j] = a;
            wv[m + j] = b;
        }
        let z = &self.co.z;
        for i in 0..kk {
            let k = self.p.perm[i];
            if i < self.nc {
                let mut a = z[n * kk + i];
                let mut b = (n + 1) as f64 * z[(n + 1) * kk + i];
                for o in (0..n).rev() {
                    a = a * s + z[o * kk + i];
                    b = b * s + (o + 1) as f64 * z[(o + 1) * kk + i];
                }
                out[2 * k] = a;
                out[2 * k + 1] = b;
            } else {
                let dt = tau - self.fl_t[i];
                let u = self.fl_u[i] + self.fl_v[i] * dt - 0.5 * dt * dt;
                let v = self.fl_v[i] - dt;
                out[2 * k] = u - self.phi_dot(i, &wv, 0, 1);
                out[2 * k + 1] = v - self.phi_dot(i, &wv, m, 1);
            }
        }
    }

    /// The event function of person `k` at `tau`: `g = h_k` if `k` is in contact, `g = -h_k`
    /// if not, with `g'`, `g''` and a rigorous `K3 >= |g'''|` on `[tau, tau_end]` (remainder and
    /// rounding included; `tau <= tau_end <= window_end`, a later `tau_end` is cut to the window).
    pub fn probe(&self, k: usize, tau: f64, tau_end: f64) -> Probe {
        let slot = self.p.slot[k];
        let mut g = [0.0; N_MAX + 1];
        self.g_coeffs(slot, &mut g);
        let se = (tau_end.min(self.window_end()) - self.tau0).max(tau - self.tau0);
        let pre = Prepared::new(
            &g[..=self.n],
            se,
            &self.bounds(se, 3),
            self.p.cstar[slot],
            self.p.alpha_abs[slot],
            0,
        );
        pre.probe(tau - self.tau0)
    }

    /// A probe of `q(tau) = d^derivative / d tau^derivative (c . x(tau)) + constant` for any
    /// linear functional `c` of the state (length `2K + 2M`), `derivative <= 3`: `q`, `q'`, `q''`
    /// and a rigorous `K3 >= |q'''|` on `[tau, tau_end]`. So `derivative = 2` with
    /// `c = sum_j psi_j e_{w_j}` probes the acceleration at a point, `sum_j psi_j w_j''`, and
    /// `derivative = 3` its rate, whose sign changes ([`crate::engine::events::sign_changes`]) are the
    /// acceleration's extremes. Costs `O(N)` per nonzero entry of `c`.
    pub fn probe_linear(
        &self,
        c: &[f64],
        constant: f64,
        derivative: usize,
        tau: f64,
        tau_end: f64,
    ) -> Probe {
        self.prepare_linear(c, constant, derivative, tau_end.max(tau))
            .at(tau)
    }

    /// [`SeriesFlow::probe_linear`] prepared once for a stretch ending at `tau_end` (cut to the
    /// window): the polynomial's derivatives and the bounds that do not depend on the point, so
    /// that probing it at any `tau` in `[tau0, tau_end]` ([`LinearProbe::at`]) costs one Horner
    /// pass per derivative. `K3` at `tau` bounds `|q'''|` on `[tau, tau_end]`, as
    /// [`SeriesFlow::probe_linear`]'s.
    pub fn prepare_linear(
        &self,
        c: &[f64],
        constant: f64,
        derivative: usize,
        tau_end: f64,
    ) -> LinearProbe {
        let (se, b) = self.stretch_bounds(tau_end);
        self.prepare_linear_with(c, constant, derivative, se, &b)
    }

    /// The end `se` (relative to `tau0`) of a stretch ending at `tau_end` (cut to the window)
    /// and the remainder bounds there, up to the sixth derivative: what every probe of the
    /// stretch shares ([`SeriesFlow::prepare_linear_with`], [`SeriesFlow::prepare_person_with`]).
    pub(crate) fn stretch_bounds(&self, tau_end: f64) -> (f64, super::kernel::ErrorBounds) {
        let se = (tau_end.min(self.window_end()) - self.tau0).max(0.0);
        (se, self.bounds(se, MAX_DERIVATIVE + 3))
    }

    /// [`SeriesFlow::prepare_linear`] with the stretch's bounds given ([`SeriesFlow::stretch_bounds`]).
    pub(crate) fn prepare_linear_with(
        &self,
        c: &[f64],
        constant: f64,
        derivative: usize,
        se: f64,
        b: &super::kernel::ErrorBounds,
    ) -> LinearProbe {
        assert!(derivative <= MAX_DERIVATIVE, "derivative order above 3");
        let poly = self.linear_poly(c);
        self.prepare_poly(&poly, constant, derivative, se, b)
    }

    /// The series polynomial `sum_i Q_i s^i` of the linear functional `c . x(tau)` (length
    /// `2K + 2M`) on the window and its dual norm: the part of
    /// [`SeriesFlow::prepare_linear_with`] that depends on neither the derivative nor the
    /// stretch, so that a caller probing `c` and its second derivative forms it once, and can
    /// bound its values on a stretch ([`SeriesFlow::poly_value_bounds`]) before preparing it.
    /// Costs `O(N)` per nonzero entry of `c`.
    pub(crate) fn linear_poly(&self, c: &[f64]) -> LinearPoly {
        assert_eq!(c.len(), self.dim(), "functional of the wrong length");
        let (kk, m, n) = (self.p.k, self.p.m, self.n);
        let mut q = [0.0; N_MAX + 1];
        let mut cstar = 0.0;
        let mut z = [0.0; N_MAX + 2];
        for k in 0..kk {
            let (a, b) = (c[2 * k], c[2 * k + 1]);
            if a == 0.0 && b == 0.0 {
                continue;
            }
            let slot = self.p.slot[k];
            cstar += a.abs() + b.abs() / self.p.inv_sigma[slot];
            self.z_coeffs(slot, &mut z);
            for (i, qi) in q.iter_mut().enumerate().take(n + 1) {
                *qi += a * z[i] + b * (i + 1) as f64 * z[i + 1];
            }
        }
        let w = &self.co.w;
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
        LinearPoly { q, cstar }
    }

    /// The probe of `d^derivative / d tau^derivative (c . x) + constant` prepared for a stretch
    /// from `poly = linear_poly(c)` ([`SeriesFlow::prepare_linear_with`], the same bits).
    pub(crate) fn prepare_poly(
        &self,
        poly: &LinearPoly,
        constant: f64,
        derivative: usize,
        se: f64,
        b: &super::kernel::ErrorBounds,
    ) -> LinearProbe {
        assert!(derivative <= MAX_DERIVATIVE, "derivative order above 3");
        let n = self.n;
        let mut q = poly.q;
        q[0] += if derivative == 0 { constant } else { 0.0 };
        let pre = Prepared::new(&q[..=n], se, b, poly.cstar, 0.0, derivative);
        LinearProbe {
            pre,
            tau0: self.tau0,
            constant: if derivative > 0 { constant } else { 0.0 },
        }
    }

    /// Bounds `(lo, hi)` on every value that the probe [`SeriesFlow::prepare_poly`] of `poly`
    /// with `derivative` and `constant = 0` computes at any `tau` of `[a, b]` (`tau0 <= a <=
    /// b`), without preparing it: the `derivative`-th derivative's coefficients formed with
    /// [`Prepared::new`]'s own arithmetic ([`derivative_coeff`], so the polynomial whose values
    /// the probe computes), then bounded term by term as [`SeriesFlow::value_bounds`] does (each
    /// `P_i s^i` between its values at `s0 = fl(a - tau0)` and `s1 = fl(b - tau0)`, Horner's
    /// rounding within `4 (N + 2) eps sum_i |P_i| s1^i`). `None` where `a < tau0` or a value is
    /// not finite.
    pub(crate) fn poly_value_bounds(
        &self,
        poly: &LinearPoly,
        derivative: usize,
        a: f64,
        b: f64,
    ) -> Option<(f64, f64)> {
        let (s0, s1) = (a - self.tau0, b - self.tau0);
        if !(s0 >= 0.0 && s1 >= s0) {
            return None;
        }
        let n = self.n;
        // The margin of the series' order N, not of the derivative's lower degree: the larger.
        term_bounds(
            (0..(n + 1).saturating_sub(derivative))
                .map(|i| derivative_coeff(&poly.q, i, derivative)),
            s0,
            s1,
            n,
        )
    }

    /// Person `k`'s `z_k` (the state's component `2k`) prepared for a stretch, as
    /// [`SeriesFlow::prepare_linear_with`] of the unit functional would be, with the same
    /// arithmetic and so the same bits, in `O(N)` instead of `O((K + M) N)`: the extremes of every
    /// person's `z_k` over every stretch would otherwise cost `O(K^2)` a stretch.
    pub(crate) fn prepare_z_with(
        &self,
        k: usize,
        se: f64,
        b: &super::kernel::ErrorBounds,
    ) -> LinearProbe {
        let n = self.n;
        let slot = self.p.slot[k];
        let (a, bb) = (1.0f64, 0.0f64);
        let cstar = 0.0 + (a.abs() + bb.abs() / self.p.inv_sigma[slot]);
        let mut z = [0.0; N_MAX + 2];
        self.z_coeffs(slot, &mut z);
        let mut q = [0.0; N_MAX + 1];
        for (i, qi) in q.iter_mut().enumerate().take(n + 1) {
            *qi += a * z[i] + bb * (i + 1) as f64 * z[i + 1];
        }
        q[0] += 0.0;
        let pre = Prepared::new(&q[..=n], se, b, cstar, 0.0, 0);
        LinearProbe {
            pre,
            tau0: self.tau0,
            constant: 0.0,
        }
    }

    /// Bounds `(lo, hi)` on every value that a probe of [`SeriesFlow::prepare_z_with`] (`event =
    /// false`: person `k`'s `z_k`) or of [`SeriesFlow::prepare_person_with`] (`event = true`: its
    /// event function) computes at any `tau` of `[a, b]` (`tau0 <= a <= b`), in `O(N)` and
    /// without preparing it: so that a caller taking the extremes of many people over a stretch
    /// can skip those who provably cannot beat the extremes found so far, with the same result
    /// to the bit. For `s` in `[s0, s1]`, `s0 = fl(a - tau0) >= 0` (a probe at `tau` evaluates at
    /// `fl(tau - tau0)`, which rounding keeps in `[s0, s1]`), each term `P_i s^i` lies between
    /// `P_i s0^i` and `P_i s1^i`; Horner's rounding is at most `2N u sum_i |P_i| s1^i (1 + O(u))`
    /// (`u = 2^-53`) and that of these sums about as much, so `4 (N + 2) eps sum_i |P_i| s1^i` is
    /// taken off `lo` and added to `hi`. `None` where `a < tau0` or a value is not finite.
    ///
    /// The one-person form of [`SeriesFlow::contact_value_bounds`] and
    /// [`SeriesFlow::flight_value_bounds`], which the assessment uses (and their reference in the
    /// tests); `simulate`'s extremes use it ([`crate::analysis::simulate::run_series`]).
    pub(crate) fn value_bounds(&self, k: usize, event: bool, a: f64, b: f64) -> Option<(f64, f64)> {
        let (s0, s1) = (a - self.tau0, b - self.tau0);
        if !(s0 >= 0.0 && s1 >= s0) {
            return None;
        }
        let n = self.n;
        let slot = self.p.slot[k];
        let mut c = [0.0; N_MAX + 2];
        if event {
            let mut g = [0.0; N_MAX + 1];
            self.g_coeffs(slot, &mut g);
            c[..=n].copy_from_slice(&g[..=n]);
        } else {
            self.z_coeffs(slot, &mut c);
        }
        term_bounds(c[..=n].iter().copied(), s0, s1, n)
    }

    /// `SeriesFlow::value_bounds` of every person in contact at once, into `lo[k]`, `hi[k]`
    /// (indexed by person; the people in flight are left as they were): one pass over the
    /// recursion's coefficient rows (`z` or `h`, each row contiguous over the people in
    /// contact) instead of a strided read per person, with the same terms and margin. `false`
    /// (nothing written) where `a < tau0`.
    pub(crate) fn contact_value_bounds(
        &self,
        event: bool,
        a: f64,
        b: f64,
        lo: &mut [f64],
        hi: &mut [f64],
    ) -> bool {
        let (s0, s1) = (a - self.tau0, b - self.tau0);
        if !(s0 >= 0.0 && s1 >= s0) {
            return false;
        }
        let (kk, n, nc) = (self.p.k, self.n, self.nc);
        let src = if event { &self.co.h } else { &self.co.z };
        let mut l = vec![0.0f64; nc];
        let mut h = vec![0.0f64; nc];
        let mut abs = vec![0.0f64; nc];
        let (mut p0, mut p1) = (1.0f64, 1.0f64);
        for i in 0..=n {
            let row = &src[i * kk..i * kk + nc];
            for (((&c, li), hi), ai) in row.iter().zip(&mut l).zip(&mut h).zip(&mut abs) {
                let (t0, t1) = (c * p0, c * p1);
                *li += t0.min(t1);
                *hi += t0.max(t1);
                *ai += c.abs() * p1;
            }
            p0 *= s0;
            p1 *= s1;
        }
        let scale = 4.0 * (n + 2) as f64 * f64::EPSILON;
        for slot in 0..nc {
            let k = self.p.perm[slot];
            let margin = scale * abs[slot];
            lo[k] = l[slot] - margin;
            hi[k] = h[slot] + margin;
        }
        true
    }

    /// `SeriesFlow::value_bounds` of the `z_k` of every person in flight at once, into
    /// `lo[k]`, `hi[k]` (the people in contact are left as they were): each coefficient
    /// `U_n - sum_j phi_kj W_{j,n}` formed with [`SeriesFlow::z_coeffs`]'s arithmetic (so the
    /// same computed polynomial), in one pass over the orders and the people in flight, with the
    /// same terms and margin. `false` (nothing written) where `a < tau0`.
    pub(crate) fn flight_value_bounds(
        &self,
        a: f64,
        b: f64,
        lo: &mut [f64],
        hi: &mut [f64],
    ) -> bool {
        let (s0, s1) = (a - self.tau0, b - self.tau0);
        if !(s0 >= 0.0 && s1 >= s0) {
            return false;
        }
        let (kk, m, n, nc) = (self.p.k, self.p.m, self.n, self.nc);
        let nf = kk - nc;
        let (mut u0, mut v0) = (vec![0.0f64; nf], vec![0.0f64; nf]);
        for (i, slot) in (nc..kk).enumerate() {
            (u0[i], v0[i]) = self.flight_at_tau0(slot);
        }
        let mut l = vec![0.0f64; nf];
        let mut h = vec![0.0f64; nf];
        let mut abs = vec![0.0f64; nf];
        let (mut p0, mut p1) = (1.0f64, 1.0f64);
        for i in 0..=n {
            let wrow = &self.co.w[i * m..i * m + m];
            for (f, slot) in (nc..kk).enumerate() {
                let mut c = 0.0f64;
                for (j, &wj) in wrow.iter().enumerate() {
                    let ph = self.p.phi[j * kk + slot];
                    if ph != 0.0 {
                        c -= ph * wj;
                    }
                }
                match i {
                    0 => c += u0[f],
                    1 => c += v0[f],
                    2 => c += -0.5,
                    _ => {}
                }
                let (t0, t1) = (c * p0, c * p1);
                l[f] += t0.min(t1);
                h[f] += t0.max(t1);
                abs[f] += c.abs() * p1;
            }
            p0 *= s0;
            p1 *= s1;
        }
        let scale = 4.0 * (n + 2) as f64 * f64::EPSILON;
        for (f, slot) in (nc..kk).enumerate() {
            let k = self.p.perm[slot];
            let margin = scale * abs[f];
            lo[k] = l[f] - margin;
            hi[k] = h[f] + margin;
        }
        true
    }

    /// Person `k`'s event function ([`SeriesFlow::probe`]) prepared once for a stretch ending
    /// at `tau_end` (cut to the window), as [`SeriesFlow::prepare_linear`].
    pub fn prepare_person(&self, k: usize, tau_end: f64) -> LinearProbe {
        let (se, b) = self.stretch_bounds(tau_end);
        self.prepare_person_with(k, se, &b)
    }

    /// [`SeriesFlow::prepare_person`] with the stretch's bounds given
    /// ([`SeriesFlow::stretch_bounds`]).
    pub(crate) fn prepare_person_with(
        &self,
        k: usize,
        se: f64,
        b: &super::kernel::ErrorBounds,
    ) -> LinearProbe {
        let slot = self.p.slot[k];
        let mut g = [0.0; N_MAX + 1];
        self.g_coeffs(slot, &mut g);
        let pre = Prepared::new(
            &g[..=self.n],
            se,
            b,
            self.p.cstar[slot],
            self.p.alpha_abs[slot],
            0,
        );
        LinearProbe {
            pre,
            tau0: self.tau0,
            constant: 0.0,
        }
    }

    /// `out = STM(tau) v`, the state-transition matrix `d x(tau) / d x0` applied to `v`
    /// (length `2K + 2M`), by the homogeneous series (no forcing) of `v` with its own degree
    /// chosen by the same bound (relative to `|v|_w`). People in flight move as
    /// `z_k = u_k - sum_j phi_kj w_j`, `u_k(s) = u_k0 + s u_k0'`.
    pub fn stm_mul(&mut self, tau: f64, v: &[f64], out: &mut [f64]) {
        let s = tau - self.tau0;
        let (kk, m, nc) = (self.p.k, self.p.m, self.nc);
        let mut vnorm = 0.0f64;
        for i in 0..kk {
            let k = self.p.perm[i];
            vnorm = vnorm
                .max(v[2 * k].abs())
                .max(v[2 * k + 1].abs() * self.p.inv_sigma[i]);
            if i < nc {
                self.hom.z[i] = v[2 * k];
                self.hom.z[kk + i] = v[2 * k + 1];
            }
        }
        for j in 0..m {
            self.hom.w[j] = v[2 * kk + 2 * j];
            self.hom.w[m + j] = v[2 * kk + 2 * j + 1];
            vnorm = vnorm
                .max(v[2 * kk + 2 * j].abs())
                .max(v[2 * kk + 2 * j + 1].abs() * self.p.inv_sig_mode[j]);
        }
        self.hom.init::<false>(&self.p, nc);
        let mut n = self.n.min(N_MAX);
        self.hom.steps::<false>(&self.p, nc, 0, n);
        let growth = (self.p.growth * s).exp();
        loop {
            let x1 = self.hom.xnorm(&self.p, nc, n + 1, true);
            let err = growth * x1 * s.powi(n as i32 + 1);
            if err <= TOL * vnorm || n == N_MAX || vnorm == 0.0 {
                break;
            }
            n += 1;
            self.hom.steps::<false>(&self.p, nc, n, n);
        }
        let w = &self.hom.w;
        let mut wv = vec![0.0; 2 * m];
        for j in 0..m {
            let mut a = w[n * m + j];
            let mut b = (n + 1) as f64 * w[(n + 1) * m + j];
            for i in (0..n).rev() {
                a = a * s + w[i * m + j];
                b = b * s + (i + 1) as f64 * w[(i + 1) * m + j];
            }
            out[2 * kk + 2 * j] = a;
            out[2 * kk + 2 * j + 1] = b;
            wv[j] = a;
            wv[m + j] = b;
        }
        let z = &self.hom.z;
        for i in 0..kk {
            let k = self.p.perm[i];
            if i < nc {
                let mut a = z[n * kk + i];
                let mut b = (n + 1) as f64 * z[(n + 1) * kk + i];
                for o in (0..n).rev() {
                    a = a * s + z[o * kk + i];
                    b = b * s + (o + 1) as f64 * z[(o + 1) * kk + i];
                }
                out[2 * k] = a;
                out[2 * k + 1] = b;
            } else {
                let u0 = v[2 * k] + self.phi_dot(i, v, 2 * kk, 2);
                let v0 = v[2 * k + 1] + self.phi_dot(i, v, 2 * kk + 1, 2);
                out[2 * k] = u0 + s * v0 - self.phi_dot(i, &wv, 0, 1);
                out[2 * k + 1] = v0 - self.phi_dot(i, &wv, m, 1);
            }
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
        let s = tau - self.tau0;
        let mut e = vec![0.0; n];
        for col in 0..n {
            let dst = &mut out[col * n..(col + 1) * n];
            if col < 2 * self.p.k && !self.contact.contains(col / 2) {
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

/// `w_j(s)` and `w_j'(s)` of every mode (`M = MM`) by Horner from the modes' coefficient rows
/// `w` (`W_{j,i}` at `i * MM + j`) of degree `n` into `a`, `b`: each mode's sums in the order of
/// [`SeriesFlow::state`]'s (so the same bits), the modes side by side in registers.
#[inline(always)]
fn modes_horner<const MM: usize>(w: &[f64], n: usize, s: f64, a: &mut [f64], b: &mut [f64]) {
    let rows = &w[..(n + 2) * MM];
    let row = |i: usize| -> &[f64; MM] { rows[i * MM..(i + 1) * MM].try_into().unwrap() };
    let np1 = (n + 1) as f64;
    let (rn, rn1) = (row(n), row(n + 1));
    let mut x: [f64; MM] = *rn;
    let mut y: [f64; MM] = std::array::from_fn(|j| np1 * rn1[j]);
    for i in (0..n).rev() {
        let (ri, ri1) = (row(i), row(i + 1));
        let q = (i + 1) as f64;
        for j in 0..MM {
            x[j] = x[j] * s + ri[j];
            y[j] = y[j] * s + q * ri1[j];
        }
    }
    a[..MM].copy_from_slice(&x);
    b[..MM].copy_from_slice(&y);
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

/// `cur[..deg]`, the coefficients of a polynomial, differentiated `d` times in place (`cur[i] =
/// (i + 1) cur[i + 1]`); returns the number of coefficients left. The one arithmetic of
/// [`Prepared::new`], which [`derivative_coeff`] repeats coefficient by coefficient for
/// [`SeriesFlow::poly_value_bounds`], so that the bound is on the very polynomial the probe
/// evaluates.
#[inline]
pub(super) fn differentiate(cur: &mut [f64; N_MAX + 1], mut deg: usize, d: usize) -> usize {
    for _ in 0..d {
        for i in 0..deg.saturating_sub(1) {
            cur[i] = (i + 1) as f64 * cur[i + 1];
        }
        deg = deg.saturating_sub(1);
    }
    deg
}

/// Coefficient `i` of the `d`-th derivative of the polynomial `q` with [`differentiate`]'s
/// roundings in its order, `(i + 1) (... ((i + d) q_{i+d}))` (its first pass multiplies
/// `q_{i+d}` by `i + d`, its last by `i + 1`): the same bits without a copy of the polynomial
/// per derivative (`tests.rs` checks it against [`differentiate`]).
#[inline]
pub(super) fn derivative_coeff(q: &[f64; N_MAX + 1], i: usize, d: usize) -> f64 {
    let mut c = q[i + d];
    for p in (1..=d).rev() {
        c *= (i + p) as f64;
    }
    c
}

/// A linear functional's series polynomial on one window and its dual norm
/// ([`SeriesFlow::linear_poly`]).
#[derive(Debug, Clone)]
pub(crate) struct LinearPoly {
    q: [f64; N_MAX + 1],
    cstar: f64,
}

/// A probe prepared for a stretch of one window ([`SeriesFlow::prepare_linear`],
/// [`SeriesFlow::prepare_person`]): valid at any `tau` of that stretch.
#[derive(Debug, Clone)]
pub struct LinearProbe {
    pre: Prepared,
    tau0: f64,
    /// Added to `q` (the constant of a derivative's functional).
    constant: f64,
}

impl LinearProbe {
    /// `q`, `q'`, `q''` at `tau` and a rigorous `K3 >= |q'''|` on `[tau, tau_end]`.
    #[inline]
    pub fn at(&self, tau: f64) -> Probe {
        let mut p = self.pre.probe(tau - self.tau0);
        p.g += self.constant;
        p
    }
    /// The part of every `K3` that bounds the series' remainder and rounding (not the
    /// polynomial's own derivative): what the true function may differ by beyond the computed
    /// polynomial, below the state's unit roundoff on the window (module docs, "The window").
    pub fn allowance(&self) -> f64 {
        self.pre.extra
    }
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
        // The coefficients of P^(d), ..., P^(d+3) by successive differentiation, each from the
        // one before it (`differentiate`'s arithmetic), in place in `c`.
        let mut c = [[0.0; N_MAX + 1]; 4];
        let mut len = [0usize; 4];
        c[0][..=n].copy_from_slice(g);
        // The number of coefficients of the current derivative.
        let mut deg = differentiate(&mut c[0], n + 1, d);
        len[0] = deg;
        for o in 1..4 {
            let (done, rest) = c.split_at_mut(o);
            let (src, dst) = (&done[o - 1], &mut rest[0]);
            deg = deg.saturating_sub(1);
            for i in 0..deg {
                dst[i] = (i + 1) as f64 * src[i + 1];
            }
            len[o] = deg;
        }
        // M3 and M4 bound |P^(d+3)| and |P^(d+4)| on [0, se] (P^(d+4)'s coefficients
        // `(i + 1) c[3][i + 1]` formed on the way).
        let m3 = c[3][..len[3]]
            .iter()
            .rev()
            .fold(0.0f64, |a, x| a * se + x.abs());
        let m4 = (0..len[3].saturating_sub(1))
            .rev()
            .fold(0.0f64, |a, i| a * se + ((i + 1) as f64 * c[3][i + 1]).abs());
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

/// Bounds `(lo, hi)` on the values Horner's scheme computes of `sum_i P_i s^i` (the
/// coefficients `coeffs`) for `s` in `[s0, s1]`, `0 <= s0 <= s1`, of a series of order `n`
/// ([`SeriesFlow::value_bounds`], [`SeriesFlow::poly_value_bounds`]): each term between
/// `P_i s0^i` and `P_i s1^i`, widened by `4 (n + 2) eps sum_i |P_i| s1^i` for the rounding.
/// `None` where a value is not finite (a NaN coefficient makes the margin NaN).
#[inline]
fn term_bounds(
    coeffs: impl Iterator<Item = f64>,
    s0: f64,
    s1: f64,
    n: usize,
) -> Option<(f64, f64)> {
    let (mut lo, mut hi, mut abs) = (0.0f64, 0.0f64, 0.0f64);
    let (mut p0, mut p1) = (1.0f64, 1.0f64);
    for ci in coeffs {
        let (t0, t1) = (ci * p0, ci * p1);
        lo += t0.min(t1);
        hi += t0.max(t1);
        abs += ci.abs() * p1;
        p0 *= s0;
        p1 *= s1;
    }
    let margin = 4.0 * (n + 2) as f64 * f64::EPSILON * abs;
    let (lo, hi) = (lo - margin, hi + margin);
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}
