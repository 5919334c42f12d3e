//! An independent oracle for the coupled model of `docs/model.md` ("A structure that
//! responds"): groups of jumpers on one structural mode, integrated by diffsol's Tsit45 with one
//! root function per group and a restart in the new mode at every root.
//!
//! It shares no code with saltus: the description of the model ([`Coupled`], [`Group`],
//! [`Harmonic`]), the vector field, the switching functions and the mode logic are written here
//! from the model's non-dimensional equations,
//!
//! ```text
//! state      x = (z_1, z_1', ..., z_K, z_K', w, w'),   z_k = u_k - phi_k w
//! leg force  h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)
//! contact    f_k = min(0, h_k)          (group k in contact iff h_k <= 0)
//! person     u_k'' = -1 - f_k
//! structure  w'' + 2 zeta beta w' + beta^2 w = sum_k mu_k phi_k f_k + p(tau)
//! hence      z_k'' = -1 - f_k - phi_k w''
//! forcing    a_k(tau) = sum_n A cos(n Omega tau + psi),  p(tau) = sum_n P cos(n Omega tau + chi)
//! ```
//!
//! Within one integration the mode (the set of groups in contact) is held fixed, so the vector
//! field is smooth (`f_k = h_k` in contact, `f_k = 0` in flight, whatever the sign of `h_k`);
//! diffsol looks for sign changes of the root functions `g_k = h_k` between accepted steps and
//! refines the earliest one on its dense output (to about `100 eps (|tau| + step)`, which is why no
//! further polishing is done here). At a root the state is interpolated, every group's `h_k` is
//! evaluated there, and each group is put in the mode its sign says (contact iff `h_k < 0`). The
//! refined root often has `h_k` exactly `0.0`; such a group goes where `h_k'` points (contact iff
//! `h_k' < 0`; `h_k'` is the same in both modes), and only if that is zero too is the reported
//! group toggled and the others kept. So two identical groups crossing at the same instant are
//! both switched, and the mode always agrees with the signs at the restart. The vector field is continuous across every
//! `h_k = 0`, so the state carries over unchanged; only its derivative is recomputed in the new
//! mode (Tsit45 uses it as its first stage).
//!
//! Like ode45's, diffsol's root finder only sees sign changes between accepted steps: an
//! excursion of some `h_k` that starts and ends within one step is missed.

use crate::Tolerances;
use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use std::cell::Cell;

type M = NalgebraMat<f64>;

/// The tight tolerances used for comparisons: `rtol = atol = 1e-12`.
pub const TIGHT: Tolerances = Tolerances {
    rtol: 1e-12,
    atol: 1e-12,
};

/// One harmonic of a forcing: `amplitude * cos(n * Omega * tau + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Multiple `n` of the base frequency `Omega`.
    pub n: u32,
    /// Amplitude (body weights for an actuator, `M g` for the shaker).
    pub amplitude: f64,
    /// Phase (radians).
    pub phase: f64,
}

impl Harmonic {
    /// `amplitude * cos(n * omega * tau + phase)`.
    pub fn value(&self, omega: f64, tau: f64) -> f64 {
        self.amplitude * (f64::from(self.n) * omega * tau + self.phase).cos()
    }
}

/// The sum of a list of harmonics at `tau`: `sum_i A_i cos(n_i omega tau + phase_i)`.
fn series(harmonics: &[Harmonic], omega: f64, tau: f64) -> f64 {
    harmonics.iter().map(|h| h.value(omega, tau)).sum()
}

/// One group of identical people moving in unison.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Mass ratio `mu_k = n_k m_k / M` (the group's mass over the structure's modal mass).
    pub mu: f64,
    /// Frequency ratio `r_k = omega_k / omega` (the group's natural frequency over group 1's).
    pub r: f64,
    /// Leg damping ratio `gamma_k`.
    pub gamma: f64,
    /// Mode shape value `phi_k` where the group stands.
    pub phi: f64,
    /// The actuator `a_k(tau)` (leg force added by the muscles, in body weights, compressive
    /// negative), as harmonics of `Omega`.
    pub actuator: Vec<Harmonic>,
}

/// The coupled model: a structural mode and groups of jumpers on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupled {
    /// Base forcing frequency `Omega` (all harmonics are multiples of it).
    pub omega: f64,
    /// Structure's frequency ratio `beta = omega_s / omega`.
    pub beta: f64,
    /// Structure's damping ratio `zeta`.
    pub zeta: f64,
    /// The groups.
    pub groups: Vec<Group>,
    /// The shaker `p(tau)` (force on the structure over `M g`), as harmonics of `Omega`.
    pub shaker: Vec<Harmonic>,
}

impl Coupled {
    /// The forcing period `T = 2 pi / Omega`.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    /// The state dimension `2 K + 2`.
    pub fn dim(&self) -> usize {
        2 * self.groups.len() + 2
    }

    /// The actuator of group `k`: `a_k(tau) = sum A cos(n Omega tau + psi)`.
    pub fn actuator(&self, k: usize, tau: f64) -> f64 {
        series(&self.groups[k].actuator, self.omega, tau)
    }

    /// The shaker: `p(tau) = sum P cos(n Omega tau + chi)`.
    pub fn load(&self, tau: f64) -> f64 {
        series(&self.shaker, self.omega, tau)
    }

    /// The leg force of group `k` (body weights, compression negative), the `k`-th switching
    /// function: `h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)`.
    pub fn leg_force(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        let g = &self.groups[k];
        g.r * g.r * x[2 * k] + 2.0 * g.gamma * g.r * x[2 * k + 1] + self.actuator(k, tau)
    }

    /// The rate of the actuator of group `k`: `a_k'(tau) = -sum A n Omega sin(n Omega tau + psi)`.
    pub fn actuator_rate(&self, k: usize, tau: f64) -> f64 {
        let o = self.omega;
        self.groups[k]
            .actuator
            .iter()
            .map(|h| -h.amplitude * f64::from(h.n) * o * (f64::from(h.n) * o * tau + h.phase).sin())
            .sum()
    }

    /// The rate of the leg force of group `k`, given the state's derivative `dx`:
    /// `h_k' = r_k^2 z_k' + 2 gamma_k r_k z_k'' + a_k'(tau)`. It is the same in every mode where
    /// `h_k = 0` (the vector field is continuous there), so it tells which way `h_k` crosses.
    pub fn leg_force_rate(&self, k: usize, tau: f64, dx: &[f64]) -> f64 {
        let g = &self.groups[k];
        g.r * g.r * dx[2 * k] + 2.0 * g.gamma * g.r * dx[2 * k + 1] + self.actuator_rate(k, tau)
    }

    /// The mode at `(tau, x)`: group `k` is in contact iff `h_k <= 0`.
    pub fn contact(&self, tau: f64, x: &[f64]) -> Vec<bool> {
        (0..self.groups.len())
            .map(|k| self.leg_force(k, tau, x) <= 0.0)
            .collect()
    }

    /// The vector field of the mode `contact` (held fixed: `f_k = h_k` if `contact[k]`, else
    /// `0`, whatever the sign of `h_k`), written into `dx`:
    /// `w'' = -2 zeta beta w' - beta^2 w + sum_k mu_k phi_k f_k + p(tau)`,
    /// `z_k'' = -1 - f_k - phi_k w''`.
    pub fn rhs(&self, contact: &[bool], tau: f64, x: &[f64], dx: &mut [f64]) {
        self.rhs_with(|k| contact[k], tau, x, dx);
    }

    /// [`Coupled::rhs`] with the mode given as a function of the group index.
    fn rhs_with(&self, contact: impl Fn(usize) -> bool, tau: f64, x: &[f64], dx: &mut [f64]) {
        let k_n = self.groups.len();
        let (w, wd) = (x[2 * k_n], x[2 * k_n + 1]);
        let mut wdd =
            -2.0 * self.zeta * self.beta * wd - self.beta * self.beta * w + self.load(tau);
        // f_k, stored in dx[2k + 1] until w'' is known
        for (k, g) in self.groups.iter().enumerate() {
            let f = if contact(k) {
                self.leg_force(k, tau, x)
            } else {
                0.0
            };
            wdd += g.mu * g.phi * f;
            dx[2 * k + 1] = f;
        }
        for (k, g) in self.groups.iter().enumerate() {
            dx[2 * k] = x[2 * k + 1];
            dx[2 * k + 1] = -1.0 - dx[2 * k + 1] - g.phi * wdd;
        }
        dx[2 * k_n] = wd;
        dx[2 * k_n + 1] = wdd;
    }

    /// The absolute displacement of group `k`'s people: `u_k = z_k + phi_k w`.
    pub fn u(&self, k: usize, x: &[f64]) -> f64 {
        x[2 * k] + self.groups[k].phi * x[2 * self.groups.len()]
    }

    /// The absolute velocity of group `k`'s people: `u_k' = z_k' + phi_k w'`.
    pub fn u_dot(&self, k: usize, x: &[f64]) -> f64 {
        x[2 * k + 1] + self.groups[k].phi * x[2 * self.groups.len() + 1]
    }
}

/// A switch of one group, found as a root of its `h_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupledEvent {
    /// Time of the root.
    pub tau: f64,
    /// Index of the group that switched.
    pub group: usize,
    /// Contact -> flight (`h_k` crossed zero upwards); else touch-down.
    pub take_off: bool,
}

/// The result of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CoupledRun {
    /// The state at the end of the run.
    pub x_end: Vec<f64>,
    /// The mode at the end of the run (`true`: group in contact).
    pub contact_end: Vec<bool>,
    /// The switches, in time order (simultaneous ones by group index).
    pub events: Vec<CoupledEvent>,
    /// `(tau, x)` at each requested sample time ([`sample_coupled`]; empty for
    /// [`integrate_coupled`]).
    pub samples: Vec<(f64, Vec<f64>)>,
    /// Accepted Tsit45 steps.
    pub steps: usize,
}

/// Integrates the coupled model from `(tau0, x0)` to `tau_end`, with the initial mode taken
/// from the signs of the `h_k(tau0, x0)` (contact iff `h_k <= 0`).
///
/// `x0 = (z_1, z_1', ..., z_K, z_K', w, w')`. Returns the final state and the switches.
pub fn integrate_coupled(
    model: &Coupled,
    x0: &[f64],
    tau0: f64,
    tau_end: f64,
    tol: Tolerances,
) -> Result<CoupledRun, String> {
    let mut run = sample_coupled(model, x0, tau0, &[tau_end], tol)?;
    run.samples.clear();
    Ok(run)
}

/// As [`integrate_coupled`], recording the state at each of `times` (non-decreasing, none
/// before `tau0`), for instance every period `T` for stroboscopic points; the run ends at the
/// last of them.
pub fn sample_coupled(
    model: &Coupled,
    x0: &[f64],
    tau0: f64,
    times: &[f64],
    tol: Tolerances,
) -> Result<CoupledRun, String> {
    let n = model.dim();
    let k_n = model.groups.len();
    if x0.len() != n {
        return Err(format!("x0 has length {}, expected {n}", x0.len()));
    }
    if k_n == 0 {
        return Err("the model has no group".into());
    }
    if times.windows(2).any(|w| w[1] < w[0]) || times.first().is_some_and(|&t| t < tau0) {
        return Err("sample times must be non-decreasing and not before tau0".into());
    }
    let mode: Vec<Cell<bool>> = model.contact(tau0, x0).into_iter().map(Cell::new).collect();
    let current = |mode: &[Cell<bool>]| mode.iter().map(Cell::get).collect::<Vec<bool>>();
    let x_init = x0.to_vec();
    let problem = OdeBuilder::<M>::new()
        .t0(tau0)
        .h0(1e-3)
        .rtol(tol.rtol)
        .atol([tol.atol])
        .rhs(|x, _p, t, y| model.rhs_with(|k| mode[k].get(), t, x, y))
        .init(move |_p, _t, y| y.copy_from_slice(&x_init), n)
        .root(
            |x, _p, t, y| {
                for (k, yk) in y.iter_mut().enumerate() {
                    *yk = model.leg_force(k, t, x);
                }
            },
            k_n,
        )
        .build()
        .map_err(|e| e.to_string())?;
    let mut solver = problem.tsit45().map_err(|e| e.to_string())?;
    solver.config_mut().maximum_number_timesteps = usize::MAX;

    let mut run = CoupledRun::default();
    let mut xbuf = vec![0.0; n];
    let mut dxbuf = vec![0.0; n];
    // Switches within a hair of each other: a guard against chattering.
    let (mut burst_start, mut burst) = (f64::NEG_INFINITY, 0usize);
    let mut t_now = tau0;
    for &t_out in times {
        let round_off = 100.0 * f64::EPSILON * (t_out.abs() + solver.state().h.abs());
        if (t_out - t_now).abs() <= round_off {
            let y = &solver.state().y;
            run.samples
                .push((t_out, (0..n).map(|i| y.get_index(i)).collect()));
            continue;
        }
        solver.set_stop_time(t_out).map_err(|e| e.to_string())?;
        loop {
            match solver.step().map_err(|e| e.to_string())? {
                OdeSolverStopReason::InternalTimestep => run.steps += 1,
                OdeSolverStopReason::TstopReached => {
                    run.steps += 1;
                    t_now = t_out;
                    let y = &solver.state().y;
                    run.samples
                        .push((t_out, (0..n).map(|i| y.get_index(i)).collect()));
                    break;
                }
                OdeSolverStopReason::RootFound(t, idx) => {
                    run.steps += 1;
                    let y = solver.interpolate(t).map_err(|e| e.to_string())?;
                    for (i, xi) in xbuf.iter_mut().enumerate() {
                        *xi = y.get_index(i);
                    }
                    // the derivative in the old mode, for the direction of exact zeros of h
                    model.rhs_with(|k| mode[k].get(), t, &xbuf, &mut dxbuf);
                    let mut switched = false;
                    for (k, m) in mode.iter().enumerate() {
                        let h = model.leg_force(k, t, &xbuf);
                        let old = m.get();
                        let new = if h != 0.0 {
                            h < 0.0
                        } else {
                            let rate = model.leg_force_rate(k, t, &dxbuf);
                            if rate != 0.0 {
                                rate < 0.0
                            } else if k == idx {
                                !old
                            } else {
                                old
                            }
                        };
                        if new != old {
                            m.set(new);
                            switched = true;
                            run.events.push(CoupledEvent {
                                tau: t,
                                group: k,
                                take_off: old,
                            });
                        }
                    }
                    if !switched {
                        continue;
                    }
                    if t - burst_start < 1e-9 {
                        burst += 1;
                        if burst > 10 * k_n + 10 {
                            return Err(format!("chattering: {burst} switches near tau = {t}"));
                        }
                    } else {
                        (burst_start, burst) = (t, 1);
                    }
                    model.rhs_with(|k| mode[k].get(), t, &xbuf, &mut dxbuf);
                    let state = solver.state_mut();
                    state.y.copy_from(&y);
                    for (i, &d) in dxbuf.iter().enumerate() {
                        state.dy.set_index(i, d);
                    }
                    *state.t = t;
                    t_now = t;
                    let round_off = 100.0 * f64::EPSILON * (t.abs() + state.h.abs());
                    if (t_out - t).abs() <= round_off {
                        // The root is at the sample time: the stop time cannot be re-armed.
                        run.samples.push((t_out, xbuf.clone()));
                        break;
                    }
                }
            }
        }
    }
    let y = &solver.state().y;
    run.x_end = (0..n).map(|i| y.get_index(i)).collect();
    run.contact_end = current(&mode);
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Model, integrate};
    use std::time::Instant;

    /// A complex number, for the closed-form frequency responses.
    #[derive(Debug, Clone, Copy)]
    struct C(f64, f64);

    impl C {
        fn add(self, o: C) -> C {
            C(self.0 + o.0, self.1 + o.1)
        }
        fn sub(self, o: C) -> C {
            C(self.0 - o.0, self.1 - o.1)
        }
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
        fn div(self, o: C) -> C {
            let d = o.0 * o.0 + o.1 * o.1;
            C(
                (self.0 * o.0 + self.1 * o.1) / d,
                (self.1 * o.0 - self.0 * o.1) / d,
            )
        }
        fn abs(self) -> f64 {
            self.0.hypot(self.1)
        }
        /// `Re(self e^{i theta})`.
        fn re_rot(self, theta: f64) -> f64 {
            self.0 * theta.cos() - self.1 * theta.sin()
        }
    }

    fn harmonic(amplitude: f64, phase: f64) -> Vec<Harmonic> {
        vec![Harmonic {
            n: 1,
            amplitude,
            phase,
        }]
    }

    fn group(mu: f64, r: f64, gamma: f64, phi: f64, actuator: Vec<Harmonic>) -> Group {
        Group {
            mu,
            r,
            gamma,
            phi,
            actuator,
        }
    }

    /// One passive group on a shaken structure, always in contact, and its steady response in
    /// closed form: `z = z_s + Re(Z e^{i Omega tau})`, `w = w_s + Re(W e^{i Omega tau})`, with
    /// `r^2 z_s = -1`, `beta^2 w_s = -mu phi` and, from `z'' + h + phi w'' = -1` and
    /// `w'' + 2 zeta beta w' + beta^2 w - mu phi h = p`, `h = r^2 z + 2 gamma r z'`,
    ///
    /// ```text
    /// [ r^2 - Omega^2 + 2 i gamma r Omega      -phi Omega^2                        ] [Z]   [0          ]
    /// [ -mu phi (r^2 + 2 i gamma r Omega)       beta^2 - Omega^2 + 2 i zeta beta Omega ] [W] = [P e^{i chi}]
    /// ```
    struct Bobbing {
        model: Coupled,
        zs: f64,
        ws: f64,
        z: C,
        w: C,
        /// `|r^2 + 2 i gamma r Omega| |Z|`: the amplitude of `h` about `-1`.
        h_amplitude: f64,
    }

    impl Bobbing {
        fn new() -> Self {
            let (omega, beta, zeta) = (0.8, 1.2, 0.05);
            let (mu, r, gamma, phi) = (0.3, 1.1, 0.25, 0.9);
            let (p, chi) = (0.2, 0.3);
            let model = Coupled {
                omega,
                beta,
                zeta,
                groups: vec![group(mu, r, gamma, phi, vec![])],
                shaker: harmonic(p, chi),
            };
            let leg = C(r * r, 2.0 * gamma * r * omega);
            let a11 = leg.sub(C(omega * omega, 0.0));
            let a12 = C(-phi * omega * omega, 0.0);
            let a21 = C(-mu * phi, 0.0).mul(leg);
            let a22 = C(beta * beta - omega * omega, 2.0 * zeta * beta * omega);
            let rhs = C(p * chi.cos(), p * chi.sin());
            let det = a11.mul(a22).sub(a12.mul(a21));
            // Cramer: Z = (0 a22 - a12 P) / det, W = (a11 P - a21 0) / det
            let z = C(0.0, 0.0).sub(a12.mul(rhs)).div(det);
            let w = a11.mul(rhs).div(det);
            // the second row holds
            let residual = a21.mul(z).add(a22.mul(w)).sub(rhs).abs();
            assert!(residual < 1e-14, "{residual}");
            Bobbing {
                model,
                zs: -1.0 / (r * r),
                ws: -mu * phi / (beta * beta),
                z,
                w,
                h_amplitude: leg.mul(z).abs(),
            }
        }

        /// The steady state at `tau`.
        fn steady(&self, tau: f64) -> [f64; 4] {
            let o = self.model.omega;
            let iw = C(0.0, o);
            [
                self.zs + self.z.re_rot(o * tau),
                iw.mul(self.z).re_rot(o * tau),
                self.ws + self.w.re_rot(o * tau),
                iw.mul(self.w).re_rot(o * tau),
            ]
        }
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn bobbing_settles_on_the_closed_form_steady_response() {
        let b = Bobbing::new();
        assert!(
            b.h_amplitude < 0.5,
            "the group must stay in contact: {}",
            b.h_amplitude
        );
        let t = b.model.period();
        let x0 = [b.zs, 0.0, b.ws, 0.0];
        let times: Vec<f64> = (1..=150).map(|n| n as f64 * t).collect();
        let start = Instant::now();
        let run = sample_coupled(&b.model, &x0, 0.0, &times, TIGHT).unwrap();
        let elapsed = start.elapsed();
        assert!(run.events.is_empty(), "{:?}", run.events);
        assert_eq!(run.contact_end, vec![true]);
        let mut worst: f64 = 0.0;
        for (tau, x) in &run.samples[140..] {
            worst = worst.max(max_diff(x, &b.steady(*tau)));
        }
        eprintln!(
            "bobbing, 150 periods from rest: {} steps in {elapsed:?}, worst stroboscopic \
             difference over the last 10 periods {worst:.2e}",
            run.steps
        );
        assert!(worst < 1e-9, "{worst}");
        // the transient is really there at the start
        assert!(max_diff(&run.samples[0].1, &b.steady(t)) > 1e-2);
    }

    #[test]
    fn bobbing_started_on_the_steady_response_stays_on_it() {
        let b = Bobbing::new();
        let tau0 = 0.37;
        let times: Vec<f64> = (1..=80)
            .map(|j| tau0 + j as f64 * 0.25 * b.model.period())
            .collect();
        let run = sample_coupled(&b.model, &b.steady(tau0), tau0, &times, TIGHT).unwrap();
        assert!(run.events.is_empty());
        let worst = run
            .samples
            .iter()
            .map(|(tau, x)| max_diff(x, &b.steady(*tau)))
            .fold(0.0, f64::max);
        eprintln!("bobbing on the steady response, 20 periods: worst difference {worst:.2e}");
        assert!(worst < 1e-10, "{worst}");
    }

    /// The paper's model as a special case: a massless group (`mu = 0`, `r = 1`, `a = 0`) on a
    /// structure started on its steady response `W cos(Omega tau - theta)` moves as the paper's
    /// person with `eta = W`, shifted by `theta / Omega`.
    fn paper_case(beta: f64, zeta: f64) -> f64 {
        let (gamma, omega, eta) = (0.1, 0.9, 1.0);
        let denom =
            ((beta * beta - omega * omega).powi(2) + (2.0 * zeta * beta * omega).powi(2)).sqrt();
        let p = eta * denom;
        let theta = (2.0 * zeta * beta * omega).atan2(beta * beta - omega * omega);
        let shift = theta / omega;
        let model = Coupled {
            omega,
            beta,
            zeta,
            groups: vec![group(0.0, 1.0, gamma, 1.0, vec![])],
            shaker: harmonic(p, 0.0),
        };
        let t = model.period();
        let s: Vec<f64> = (1..=80).map(|j| j as f64 * 0.25 * t).collect();
        let times: Vec<f64> = s.iter().map(|s| s + shift).collect();
        let start = Instant::now();
        let run = sample_coupled(&model, &[-1.0, 0.0, eta, 0.0], shift, &times, TIGHT).unwrap();
        let elapsed = start.elapsed();
        let paper = integrate(
            Model { gamma, omega, eta },
            0.0,
            [-1.0, 0.0],
            None,
            &s,
            TIGHT,
        )
        .unwrap();
        assert_eq!(paper.spurious_roots, 0);
        let mut worst: f64 = 0.0;
        for ((tau, x), o) in run.samples.iter().zip(&paper.outputs) {
            worst = worst.max((x[0] - o[1]).abs()).max((x[1] - o[2]).abs());
            // the structure stays on its steady response (mu = 0)
            let phase = omega * tau - theta;
            worst = worst
                .max((x[2] - eta * phase.cos()).abs())
                .max((x[3] + eta * omega * phase.sin()).abs());
        }
        assert!(paper.events.len() > 20, "{}", paper.events.len());
        assert_eq!(run.events.len(), paper.events.len());
        for (e, d) in run.events.iter().zip(&paper.events) {
            assert_eq!(e.group, 0);
            assert_eq!(e.take_off, d.take_off);
            worst = worst.max((e.tau - shift - d.tau).abs());
        }
        eprintln!(
            "paper's model, beta = {beta}, theta = {theta:.3}: {} events, {} steps in \
             {elapsed:?}, worst difference {worst:.2e}",
            run.events.len(),
            run.steps
        );
        worst
    }

    #[test]
    fn massless_group_on_a_steady_structure_is_the_papers_model() {
        // below the structure's resonance (theta < pi/2) and above it (theta > pi/2)
        for (beta, zeta) in [(1.5, 0.02), (0.7, 0.05)] {
            let worst = paper_case(beta, zeta);
            assert!(worst < 1e-8, "beta = {beta}: {worst}");
        }
    }

    #[test]
    fn a_group_started_high_falls_on_the_parabola() {
        let model = Coupled {
            omega: 0.9,
            beta: 1.3,
            zeta: 0.03,
            groups: vec![group(0.2, 1.0, 0.1, 0.8, vec![])],
            shaker: harmonic(0.5, 0.4),
        };
        let (tau0, x0) = (0.2, [20.0, 3.0, 0.1, -0.2]);
        let (u0, v0) = (model.u(0, &x0), model.u_dot(0, &x0));
        let times: Vec<f64> = (1..=200).map(|j| tau0 + j as f64 * 0.05).collect();
        let run = sample_coupled(&model, &x0, tau0, &times, TIGHT).unwrap();
        let first = run.events[0];
        assert_eq!((first.group, first.take_off), (0, false));
        // the flight lasts about 3 + sqrt(2 * 24.5) after tau0
        assert!(
            first.tau > tau0 + 9.0 && first.tau < tau0 + 11.0,
            "{first:?}"
        );
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for (tau, x) in run.samples.iter().filter(|(tau, _)| *tau < first.tau) {
            let s = tau - tau0;
            worst = worst
                .max((model.u(0, x) - (u0 + v0 * s - 0.5 * s * s)).abs())
                .max((model.u_dot(0, x) - (v0 - s)).abs());
            assert!(model.leg_force(0, *tau, x) > 0.0);
            checked += 1;
        }
        assert!(checked > 150);
        eprintln!("free fall from high, {checked} samples: worst difference {worst:.2e}");
        assert!(worst < 1e-9, "{worst}");
    }

    /// Flight intervals `[take-off, touch-down]` of group `k`, the first starting at `tau0` if
    /// the group starts in flight.
    fn flights(run: &CoupledRun, k: usize, start: Option<f64>) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut off = start;
        for e in run.events.iter().filter(|e| e.group == k) {
            match (e.take_off, off) {
                (true, None) => off = Some(e.tau),
                (false, Some(t0)) => {
                    out.push((t0, e.tau));
                    off = None;
                }
                _ => panic!("events out of order: {:?}", run.events),
            }
        }
        out
    }

    #[test]
    fn an_actuator_throws_the_group_onto_parabolas() {
        let model = Coupled {
            omega: 0.7,
            beta: 1.6,
            zeta: 0.02,
            groups: vec![group(0.1, 1.0, 0.2, 1.0, harmonic(3.0, 0.0))],
            shaker: vec![],
        };
        let x0 = [-1.0, 0.0, -0.1 / (1.6 * 1.6), 0.0];
        let times: Vec<f64> = (1..=6000).map(|j| j as f64 * 0.01).collect();
        let start = Instant::now();
        let run = sample_coupled(&model, &x0, 0.0, &times, TIGHT).unwrap();
        let elapsed = start.elapsed();
        assert!(run.events.windows(2).all(|w| w[0].tau <= w[1].tau));
        assert_eq!(model.contact(0.0, &x0), vec![false], "starts in flight");
        let intervals = flights(&run, 0, Some(0.0));
        assert!(intervals.len() >= 4, "{intervals:?}");
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for &(off, on) in &intervals {
            let inside: Vec<&(f64, Vec<f64>)> = run
                .samples
                .iter()
                .filter(|(tau, _)| *tau > off && *tau < on)
                .collect();
            let Some((tr, xr)) = inside.first() else {
                continue;
            };
            let (ur, vr) = (model.u(0, xr), model.u_dot(0, xr));
            for (tau, x) in &inside[1..] {
                let s = tau - tr;
                worst = worst
                    .max((model.u(0, x) - (ur + vr * s - 0.5 * s * s)).abs())
                    .max((model.u_dot(0, x) - (vr - s)).abs());
                checked += 1;
            }
        }
        // the mode agrees with the sign of h away from the events
        for (tau, x) in &run.samples {
            if run.events.iter().all(|e| (e.tau - tau).abs() > 1e-6) {
                let flying = intervals.iter().any(|&(a, b)| *tau > a && *tau < b)
                    || run
                        .events
                        .last()
                        .is_some_and(|e| e.take_off && *tau > e.tau);
                assert_eq!(model.leg_force(0, *tau, x) > 0.0, flying, "tau = {tau}");
            }
        }
        eprintln!(
            "actuated jumper, 60 time units: {} flights, {} events, {} steps in {elapsed:?}, \
             {checked} samples in flight, worst parabola difference {worst:.2e}",
            intervals.len(),
            run.events.len(),
            run.steps
        );
        assert!(checked > 100);
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn two_identical_half_groups_are_one_group() {
        let act = harmonic(2.0, 0.5);
        let base = |groups: Vec<Group>| Coupled {
            omega: 0.8,
            beta: 1.4,
            zeta: 0.03,
            groups,
            shaker: harmonic(0.2, 0.0),
        };
        let one = base(vec![group(0.4, 1.0, 0.15, 1.0, act.clone())]);
        let two = base(vec![
            group(0.2, 1.0, 0.15, 1.0, act.clone()),
            group(0.2, 1.0, 0.15, 1.0, act),
        ]);
        let ws = -0.4 / (1.4 * 1.4);
        let t_end = 10.0 * one.period();
        let r1 = integrate_coupled(&one, &[-1.0, 0.0, ws, 0.0], 0.0, t_end, TIGHT).unwrap();
        let r2 =
            integrate_coupled(&two, &[-1.0, 0.0, -1.0, 0.0, ws, 0.0], 0.0, t_end, TIGHT).unwrap();
        assert!(r1.events.len() >= 10, "{}", r1.events.len());
        assert_eq!(r2.events.len(), 2 * r1.events.len());
        let mut worst: f64 = 0.0;
        for (e, pair) in r1.events.iter().zip(r2.events.chunks(2)) {
            assert_eq!(pair[0].tau, pair[1].tau, "both switch at the same root");
            assert_eq!((pair[0].group, pair[1].group), (0, 1));
            assert!(pair.iter().all(|p| p.take_off == e.take_off));
            worst = worst.max((pair[0].tau - e.tau).abs());
        }
        let x1 = &r1.x_end;
        let x2 = &r2.x_end;
        assert_eq!(x2[0], x2[2]);
        assert_eq!(x2[1], x2[3]);
        worst = worst.max(max_diff(
            &[x1[0], x1[1], x1[2], x1[3]],
            &[x2[0], x2[1], x2[4], x2[5]],
        ));
        eprintln!(
            "two half groups against one, 10 periods, {} events: worst difference {worst:.2e}",
            r1.events.len()
        );
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn a_sample_at_the_start_and_bad_input() {
        let b = Bobbing::new();
        let x0 = b.steady(0.0);
        let run = sample_coupled(&b.model, &x0, 0.0, &[0.0, 1.0], TIGHT).unwrap();
        assert_eq!(run.samples[0], (0.0, x0.to_vec()));
        assert_eq!(run.x_end, run.samples[1].1);
        assert!(sample_coupled(&b.model, &x0[..3], 0.0, &[1.0], TIGHT).is_err());
        assert!(sample_coupled(&b.model, &x0, 0.0, &[2.0, 1.0], TIGHT).is_err());
        assert!(sample_coupled(&b.model, &x0, 1.0, &[0.5], TIGHT).is_err());
    }
}
