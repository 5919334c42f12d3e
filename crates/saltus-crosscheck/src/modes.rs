//! An independent oracle for the several-mode model of `docs/model.md` ("Several structural
//! modes"): K people (or groups moving in unison) on M structural modes, integrated by diffsol's
//! Tsit45 with one root function per person and a restart in the new contact set at every root.
//!
//! It shares nothing with saltus (no dependency on the `saltus` crate, not even in the types):
//! the description of the model ([`Modes`], [`Person`], [`Mode`], [`Tone`]), the vector field,
//! the switching functions, the contact-set logic, the energy and its balance are written here
//! from the model's non-dimensional equations,
//!
//! ```text
//! state      x = (z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M, w_M')     (dimension 2K + 2M)
//! relative   z_k = u_k - sum_j phi_kj w_j
//! leg force  h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)
//! contact    f_k = min(0, h_k)          (person k in contact iff h_k <= 0)
//! person     u_k'' = -1 - f_k
//! mode j     w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j = sum_k mu_kj phi_kj f_k + p_j(tau)
//! hence      z_k'' = -1 - f_k - sum_j phi_kj w_j''
//! forcing    a_k(tau) = sum_i A_ki cos(nu_ki tau + psi_ki),  p_j(tau) = sum_i P_ji cos(nu_ji tau + chi_ji)
//! ```
//!
//! with arbitrary angular frequencies `nu` (people jump at their own rates: the forcing need not
//! have a common period). The mass ratios are `mu_kj = n_k m_k / M_j = m_k rho_j` with
//! `m_k = n_k m_k / M_ref` ([`Person::mass`]) and `rho_j = M_ref / M_j` ([`Mode::rho`]) for a
//! reference mass `M_ref` (docs/model.md takes `M_ref = M_1`, so `rho_1 = 1` and `m_k = mu_k1`).
//! Writing `mu_kj` this way is what makes the crowd-structure coupling conservative, hence the
//! energy below exist.
//!
//! # Energy and its balance
//!
//! In units of `M_ref g y_s` (the dimensional energy of the people's motion, the modes' motion
//! and the legs' springs, divided by `M_ref g y_s`; `g = omega^2 y_s` turns `m (dy/dt)^2 / 2`
//! into `m u'^2 / 2`):
//!
//! ```text
//! E = sum_k m_k (u_k'^2/2 + u_k) + sum_j (w_j'^2/2 + beta_j^2 w_j^2/2) / rho_j
//!     + sum_{k in contact} m_k r_k^2 z_k^2 / 2
//! ```
//!
//! The weight `1 / rho_j = M_j / M_ref` is mode j's modal mass in units of the reference mass,
//! and `m_k` person k's. Within a phase (a fixed contact set) `dE/dtau` is the power ([`Modes::power`])
//!
//! ```text
//! P = sum_j (p_j w_j' - 2 zeta_j beta_j w_j'^2) / rho_j - sum_{k in contact} m_k z_k' (2 gamma_k r_k z_k' + a_k)
//! ```
//!
//! (the shakers' work, the modes' damping, and for each person in contact the leg damper's loss
//! and the actuator's work; a person in flight exchanges nothing). The coupling terms cancel
//! because `mu_kj / rho_j = m_k` for every j. At a switch `h_k = 0` but `z_k` is in general not
//! zero (the damper and actuator balance the spring), so the leg's stored energy
//! `L_k = m_k r_k^2 z_k^2 / 2` ([`Modes::leg_energy`]) enters `E` at a touch-down and leaves it at
//! a take-off:
//!
//! ```text
//! E(tau) = E(tau_0) + int_{tau_0}^{tau} P ds + sum_{touch-downs} L_k(tau_e) - sum_{take-offs} L_k(tau_e)
//! ```
//!
//! [`sample_with_work`] integrates `W' = P` beside the state, so a test can check this balance.
//!
//! # How the integration goes
//!
//! Within one integration the contact set is held fixed, so the vector field is smooth
//! (`f_k = h_k` in contact, `f_k = 0` in flight, whatever the sign of `h_k`); diffsol looks for
//! sign changes of the root functions `g_k = h_k` between accepted steps and refines the earliest
//! one on its dense output (to about `100 eps (|tau| + step)`). At a root the state is
//! interpolated, every person's `h_k` is evaluated there, and each person is put where its sign
//! says (contact iff `h_k < 0`); an exact `h_k = 0` goes where `h_k'` points (the same in both
//! contact sets, since the vector field is continuous), and only if that is zero too is the
//! reported person toggled and the others kept. So identical people crossing at one instant all
//! switch at the same root, and the contact set agrees with the signs at every restart. The state
//! carries over unchanged (the saltation matrix is the identity); its derivative is recomputed in
//! the new contact set, which Tsit45 uses as its first stage.
//!
//! # Limits
//!
//! - Like ode45's, diffsol's root finder only sees sign changes between accepted steps: an
//!   excursion of some `h_k` that starts and ends within one step (a grazing flight) is missed.
//!   Nothing here proves that no crossing is skipped; the engine's event search does that.
//! - Accuracy is that of an adaptive 5th-order method at the tolerances given (about `1e-12`
//!   locally at [`TIGHT`]); errors accumulate over a run and grow like `e^(lambda_1 tau)` in
//!   chaos, so comparisons over many periods need non-chaotic cases.
//! - A right-hand side evaluation costs `O(K M)` plus one cosine per tone, a root `O(K + M)`, and
//!   the steps are those of a 5th-order method at tight tolerances (about 750 a forcing period
//!   in the tests' cases): it is meant for tens of people, not a crowd of thousands.
//! - A switch burst (more than `10 K + 10` switches within `1e-9`) is reported as chattering, an
//!   `Err`.

use crate::Tolerances;
use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use std::cell::Cell;

pub use crate::coupled::TIGHT;

type M = NalgebraMat<f64>;

/// One term of a forcing: `amplitude * cos(nu * tau + phase)`, at any angular frequency `nu`
/// (in units of the reference person's natural circular frequency).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tone {
    /// Angular frequency `nu` (non-dimensional: `nu = omega_forcing / omega`).
    pub nu: f64,
    /// Amplitude (body weights for an actuator, `M_j g` for mode j's shaker).
    pub amplitude: f64,
    /// Phase `psi` (radians).
    pub phase: f64,
}

impl Tone {
    /// `A cos(nu tau + psi)`.
    pub fn value(&self, tau: f64) -> f64 {
        self.amplitude * (self.nu * tau + self.phase).cos()
    }

    /// Its rate: `-A nu sin(nu tau + psi)`.
    pub fn rate(&self, tau: f64) -> f64 {
        -self.amplitude * self.nu * (self.nu * tau + self.phase).sin()
    }
}

/// `sum_i A_i cos(nu_i tau + psi_i)`.
fn series(tones: &[Tone], tau: f64) -> f64 {
    tones.iter().map(|t| t.value(tau)).sum()
}

/// One person, or a group of `n_k` identical people moving in unison.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// Mass `m_k = n_k m_k / M_ref` (the person's, or group's, mass over the reference mass);
    /// the mass ratio on mode j is `mu_kj = m_k rho_j` ([`Modes::mu`]).
    pub mass: f64,
    /// Frequency ratio `r_k = omega_k / omega` (natural frequency over the reference person's).
    pub r: f64,
    /// Leg damping ratio `gamma_k`.
    pub gamma: f64,
    /// Mode-shape values `phi_kj` where the person stands, one per mode.
    pub phi: Vec<f64>,
    /// The actuator `a_k(tau) = sum_i A_ki cos(nu_ki tau + psi_ki)` (leg force added by the
    /// muscles, body weights, compression negative).
    pub actuator: Vec<Tone>,
}

/// One structural mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Frequency ratio `beta_j = omega_j / omega`.
    pub beta: f64,
    /// Damping ratio `zeta_j`.
    pub zeta: f64,
    /// `rho_j = M_ref / M_j`: the reference mass over this mode's modal mass (1 for mode 1 in
    /// docs/model.md's convention). `mu_kj = m_k rho_j`, and the mode's energy has weight `1 / rho_j`.
    pub rho: f64,
    /// The shaker `p_j(tau) = sum_i P_ji cos(nu_ji tau + chi_ji)` (force over `M_j g`).
    pub shaker: Vec<Tone>,
}

/// The several-mode model: people on a structure of several modes.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// The people, `k = 1..K`.
    pub people: Vec<Person>,
    /// The modes, `j = 1..M`.
    pub modes: Vec<Mode>,
}

fn finite(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{name} = {v} is not finite"))
    }
}

fn check_tones(name: &str, tones: &[Tone]) -> Result<(), String> {
    for (i, t) in tones.iter().enumerate() {
        finite(&format!("{name}[{i}].nu"), t.nu)?;
        finite(&format!("{name}[{i}].amplitude"), t.amplitude)?;
        finite(&format!("{name}[{i}].phase"), t.phase)?;
    }
    Ok(())
}

impl Modes {
    /// Checks the description: at least one person and one mode, one `phi_kj` per mode, finite
    /// values, `m_k >= 0`, `r_k > 0`, `gamma_k >= 0`, `beta_j > 0`, `zeta_j >= 0`, `rho_j > 0`.
    pub fn validate(&self) -> Result<(), String> {
        if self.people.is_empty() {
            return Err("the model has no person".into());
        }
        if self.modes.is_empty() {
            return Err("the model has no mode".into());
        }
        let m_n = self.modes.len();
        for (k, p) in self.people.iter().enumerate() {
            if p.phi.len() != m_n {
                return Err(format!(
                    "person {k} has {} mode-shape values, expected {m_n}",
                    p.phi.len()
                ));
            }
            for (j, &v) in p.phi.iter().enumerate() {
                finite(&format!("person {k}: phi[{j}]"), v)?;
            }
            if !(p.mass >= 0.0 && p.mass.is_finite()) {
                return Err(format!("person {k}: mass = {} must be >= 0", p.mass));
            }
            if !(p.r > 0.0 && p.r.is_finite()) {
                return Err(format!("person {k}: r = {} must be > 0", p.r));
            }
            if !(p.gamma >= 0.0 && p.gamma.is_finite()) {
                return Err(format!("person {k}: gamma = {} must be >= 0", p.gamma));
            }
            check_tones(&format!("person {k}: actuator"), &p.actuator)?;
        }
        for (j, m) in self.modes.iter().enumerate() {
            if !(m.beta > 0.0 && m.beta.is_finite()) {
                return Err(format!("mode {j}: beta = {} must be > 0", m.beta));
            }
            if !(m.zeta >= 0.0 && m.zeta.is_finite()) {
                return Err(format!("mode {j}: zeta = {} must be >= 0", m.zeta));
            }
            if !(m.rho > 0.0 && m.rho.is_finite()) {
                return Err(format!("mode {j}: rho = {} must be > 0", m.rho));
            }
            check_tones(&format!("mode {j}: shaker"), &m.shaker)?;
        }
        Ok(())
    }

    /// The state dimension `2 K + 2 M`.
    pub fn dim(&self) -> usize {
        2 * self.people.len() + 2 * self.modes.len()
    }

    /// Index of `w_j` in the state (`w_j'` is the next one): `2 K + 2 j`.
    pub fn w_index(&self, j: usize) -> usize {
        2 * self.people.len() + 2 * j
    }

    /// The mass ratio of person `k` on mode `j`: `mu_kj = n_k m_k / M_j = m_k rho_j`.
    pub fn mu(&self, k: usize, j: usize) -> f64 {
        self.people[k].mass * self.modes[j].rho
    }

    /// The actuator of person `k`: `a_k(tau) = sum_i A_ki cos(nu_ki tau + psi_ki)`.
    pub fn actuator(&self, k: usize, tau: f64) -> f64 {
        series(&self.people[k].actuator, tau)
    }

    /// Its rate: `a_k'(tau) = -sum_i A_ki nu_ki sin(nu_ki tau + psi_ki)`.
    pub fn actuator_rate(&self, k: usize, tau: f64) -> f64 {
        self.people[k].actuator.iter().map(|t| t.rate(tau)).sum()
    }

    /// The shaker of mode `j`: `p_j(tau) = sum_i P_ji cos(nu_ji tau + chi_ji)`.
    pub fn load(&self, j: usize, tau: f64) -> f64 {
        series(&self.modes[j].shaker, tau)
    }

    /// The leg force of person `k` (body weights, compression negative), the `k`-th switching
    /// function: `h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)`.
    pub fn leg_force(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        let p = &self.people[k];
        p.r * p.r * x[2 * k] + 2.0 * p.gamma * p.r * x[2 * k + 1] + self.actuator(k, tau)
    }

    /// The rate of person `k`'s leg force given the state's derivative `dx`:
    /// `h_k' = r_k^2 z_k' + 2 gamma_k r_k z_k'' + a_k'(tau)`. Where `h_k = 0` it is the same in
    /// both contact sets (the vector field is continuous there), so it tells the crossing's way.
    pub fn leg_force_rate(&self, k: usize, tau: f64, dx: &[f64]) -> f64 {
        let p = &self.people[k];
        p.r * p.r * dx[2 * k] + 2.0 * p.gamma * p.r * dx[2 * k + 1] + self.actuator_rate(k, tau)
    }

    /// The contact set at `(tau, x)`: person `k` is in contact iff `h_k <= 0`.
    pub fn contact(&self, tau: f64, x: &[f64]) -> Vec<bool> {
        (0..self.people.len())
            .map(|k| self.leg_force(k, tau, x) <= 0.0)
            .collect()
    }

    /// The vector field of the contact set `contact` (held fixed: `f_k = h_k` if `contact[k]`,
    /// else `0`, whatever the sign of `h_k`), written into `dx[..2K + 2M]`:
    /// `w_j'' = -2 zeta_j beta_j w_j' - beta_j^2 w_j + p_j(tau) + sum_k mu_kj phi_kj f_k`,
    /// `z_k'' = -1 - f_k - sum_j phi_kj w_j''`.
    pub fn rhs(&self, contact: &[bool], tau: f64, x: &[f64], dx: &mut [f64]) {
        self.rhs_with(|k| contact[k], tau, x, dx);
    }

    /// [`Modes::rhs`] with the contact set given as a function of the person's index.
    fn rhs_with(&self, contact: impl Fn(usize) -> bool, tau: f64, x: &[f64], dx: &mut [f64]) {
        let k_n = self.people.len();
        // f_k, kept in dx[2k + 1] until the w_j'' are known
        for k in 0..k_n {
            dx[2 * k + 1] = if contact(k) {
                self.leg_force(k, tau, x)
            } else {
                0.0
            };
        }
        for (j, m) in self.modes.iter().enumerate() {
            let i = self.w_index(j);
            let (w, wd) = (x[i], x[i + 1]);
            let mut wdd = -2.0 * m.zeta * m.beta * wd - m.beta * m.beta * w + self.load(j, tau);
            for (k, p) in self.people.iter().enumerate() {
                wdd += self.mu(k, j) * p.phi[j] * dx[2 * k + 1];
            }
            dx[i] = wd;
            dx[i + 1] = wdd;
        }
        for (k, p) in self.people.iter().enumerate() {
            let mut zdd = -1.0 - dx[2 * k + 1];
            for (j, &phi) in p.phi.iter().enumerate() {
                zdd -= phi * dx[self.w_index(j) + 1];
            }
            dx[2 * k] = x[2 * k + 1];
            dx[2 * k + 1] = zdd;
        }
    }

    /// The modal accelerations `w_j''` (from [`Modes::rhs`]) in the contact set `contact`.
    pub fn accelerations(&self, contact: &[bool], tau: f64, x: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; self.dim()];
        self.rhs(contact, tau, x, &mut dx);
        (0..self.modes.len())
            .map(|j| dx[self.w_index(j) + 1])
            .collect()
    }

    /// The physical displacement at a point with mode-shape values `psi`: `sum_j psi_j w_j`.
    pub fn point_displacement(&self, psi: &[f64], x: &[f64]) -> Result<f64, String> {
        let w: Vec<f64> = (0..self.modes.len()).map(|j| x[self.w_index(j)]).collect();
        at_point(psi, &w)
    }

    /// The absolute displacement of person `k`: `u_k = z_k + sum_j phi_kj w_j`.
    pub fn u(&self, k: usize, x: &[f64]) -> f64 {
        let p = &self.people[k];
        let mut u = x[2 * k];
        for (j, &phi) in p.phi.iter().enumerate() {
            u += phi * x[self.w_index(j)];
        }
        u
    }

    /// The absolute velocity of person `k`: `u_k' = z_k' + sum_j phi_kj w_j'`.
    pub fn u_dot(&self, k: usize, x: &[f64]) -> f64 {
        let p = &self.people[k];
        let mut v = x[2 * k + 1];
        for (j, &phi) in p.phi.iter().enumerate() {
            v += phi * x[self.w_index(j) + 1];
        }
        v
    }

    /// The static equilibrium with everybody standing, at `a = p = 0`: `f_k = -1`, so
    /// `z_k = -1 / r_k^2`, `z_k' = 0`, `w_j = -sum_k mu_kj phi_kj / beta_j^2`, `w_j' = 0`.
    pub fn rest(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.dim()];
        for (k, p) in self.people.iter().enumerate() {
            x[2 * k] = -1.0 / (p.r * p.r);
        }
        for (j, m) in self.modes.iter().enumerate() {
            let load: f64 = (0..self.people.len())
                .map(|k| self.mu(k, j) * self.people[k].phi[j])
                .sum();
            x[self.w_index(j)] = -load / (m.beta * m.beta);
        }
        x
    }

    /// The leg's stored energy of person `k` (units of `M_ref g y_s`): `L_k = m_k r_k^2 z_k^2 / 2`.
    pub fn leg_energy(&self, k: usize, x: &[f64]) -> f64 {
        let p = &self.people[k];
        0.5 * p.mass * p.r * p.r * x[2 * k] * x[2 * k]
    }

    /// The energy in the contact set `contact` (units of `M_ref g y_s`, module docs):
    /// `E = sum_k m_k (u_k'^2/2 + u_k) + sum_j (w_j'^2/2 + beta_j^2 w_j^2/2) / rho_j
    ///  + sum_{k in contact} m_k r_k^2 z_k^2 / 2`.
    pub fn energy(&self, contact: &[bool], x: &[f64]) -> f64 {
        let mut e = 0.0;
        for (k, p) in self.people.iter().enumerate() {
            let v = self.u_dot(k, x);
            e += p.mass * (0.5 * v * v + self.u(k, x));
            if contact[k] {
                e += self.leg_energy(k, x);
            }
        }
        for (j, m) in self.modes.iter().enumerate() {
            let i = self.w_index(j);
            let (w, wd) = (x[i], x[i + 1]);
            e += (0.5 * wd * wd + 0.5 * m.beta * m.beta * w * w) / m.rho;
        }
        e
    }

    /// The power `dE/dtau` within a phase (module docs):
    /// `P = sum_j (p_j w_j' - 2 zeta_j beta_j w_j'^2) / rho_j
    ///  - sum_{k in contact} m_k z_k' (2 gamma_k r_k z_k' + a_k)`.
    pub fn power(&self, contact: &[bool], tau: f64, x: &[f64]) -> f64 {
        self.power_with(|k| contact[k], tau, x)
    }

    /// [`Modes::power`] with the contact set given as a function of the person's index.
    fn power_with(&self, contact: impl Fn(usize) -> bool, tau: f64, x: &[f64]) -> f64 {
        let mut pw = 0.0;
        for (j, m) in self.modes.iter().enumerate() {
            let wd = x[self.w_index(j) + 1];
            pw += (self.load(j, tau) * wd - 2.0 * m.zeta * m.beta * wd * wd) / m.rho;
        }
        for (k, p) in self.people.iter().enumerate() {
            if contact(k) {
                let zd = x[2 * k + 1];
                pw -= p.mass * zd * (2.0 * p.gamma * p.r * zd + self.actuator(k, tau));
            }
        }
        pw
    }
}

/// The physical value at a point with mode-shape values `psi` of modal values `q` (one per
/// mode): `sum_j psi_j q_j` (displacement for `q = w`, acceleration for `q = w''`).
pub fn at_point(psi: &[f64], q: &[f64]) -> Result<f64, String> {
    if psi.len() != q.len() {
        return Err(format!(
            "the point has {} mode-shape values, the structure {} modes",
            psi.len(),
            q.len()
        ));
    }
    Ok(psi.iter().zip(q).map(|(a, b)| a * b).sum())
}

/// A switch of one person, found as a root of its `h_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time of the root.
    pub tau: f64,
    /// Index of the person who switched.
    pub person: usize,
    /// Contact -> flight (`h_k` crossed zero upwards); else touch-down.
    pub take_off: bool,
    /// The state at the root (`2K + 2M` values), for the legs' energy `L_k` at the switch.
    pub x: Vec<f64>,
}

/// The state at a requested time.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The time.
    pub tau: f64,
    /// The state `(z_1, z_1', ..., w_M, w_M')`.
    pub x: Vec<f64>,
    /// The contact set there (`true`: in contact).
    pub contact: Vec<bool>,
    /// The modal accelerations `w_j''` there (continuous across switches, since `f` is).
    pub wdd: Vec<f64>,
    /// The work `int_{tau_0}^{tau} P ds` ([`sample_with_work`]; `None` from [`sample`]).
    pub work: Option<f64>,
}

impl Sample {
    /// The physical acceleration at a point with mode-shape values `psi`: `sum_j psi_j w_j''`.
    pub fn acceleration_at(&self, psi: &[f64]) -> Result<f64, String> {
        at_point(psi, &self.wdd)
    }
}

/// The result of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Run {
    /// The samples, one per requested time.
    pub samples: Vec<Sample>,
    /// The switches in time order (simultaneous ones by person index).
    pub events: Vec<Event>,
    /// The state at the end of the run.
    pub x_end: Vec<f64>,
    /// The contact set at the end of the run.
    pub contact_end: Vec<bool>,
    /// Accepted Tsit45 steps.
    pub steps: usize,
}

/// Integrates the model from `(tau0, x0)`, with the initial contact set taken from the signs of
/// the `h_k(tau0, x0)` (contact iff `h_k <= 0`), recording a [`Sample`] at each of `times`
/// (non-decreasing, none before `tau0`); the run ends at the last of them.
pub fn sample(
    model: &Modes,
    x0: &[f64],
    tau0: f64,
    times: &[f64],
    tol: Tolerances,
) -> Result<Run, String> {
    integrate(model, x0, tau0, times, tol, false)
}

/// As [`sample`], integrating the work `W' = P` ([`Modes::power`], `W(tau0) = 0`) beside the
/// state, as one more component under the same tolerances (so the steps differ from
/// [`sample`]'s). Each sample's `work` holds `W(tau)`.
pub fn sample_with_work(
    model: &Modes,
    x0: &[f64],
    tau0: f64,
    times: &[f64],
    tol: Tolerances,
) -> Result<Run, String> {
    integrate(model, x0, tau0, times, tol, true)
}

/// Stroboscopic points and the event sequence over whole forcing periods, for comparing an
/// engine with this oracle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stroboscopic {
    /// `x(tau0 + n T)` for `n = 1..=periods` (each time computed as `tau0 + n as f64 * T`).
    pub points: Vec<Vec<f64>>,
    /// The switches: `(tau, person, take_off)`, in time order.
    pub events: Vec<(f64, usize, bool)>,
    /// Accepted Tsit45 steps.
    pub steps: usize,
}

/// The stroboscopic points `x(tau0 + n T)`, `n = 1..=periods`, and the event sequence of a run
/// from `(tau0, x0)` with period `T = period` (for a forcing whose tones are all harmonics of
/// `2 pi / T` this is the Poincare map's orbit; otherwise they are plain samples).
pub fn stroboscopic(
    model: &Modes,
    x0: &[f64],
    tau0: f64,
    period: f64,
    periods: usize,
    tol: Tolerances,
) -> Result<Stroboscopic, String> {
    if !(period > 0.0 && period.is_finite()) {
        return Err(format!("period = {period} must be > 0"));
    }
    let times: Vec<f64> = (1..=periods).map(|n| tau0 + n as f64 * period).collect();
    let run = sample(model, x0, tau0, &times, tol)?;
    Ok(Stroboscopic {
        points: run.samples.into_iter().map(|s| s.x).collect(),
        events: run
            .events
            .into_iter()
            .map(|e| (e.tau, e.person, e.take_off))
            .collect(),
        steps: run.steps,
    })
}

/// A non-chaotic two-mode case for comparing an engine with this oracle (issue #22): three
/// different people jumping on two shaken modes (`M_2 = M_1 / 0.7`), every tone a harmonic of
/// `Omega = 0.7`; returns the model and its period `T = 2 pi / Omega`. From [`Modes::rest`] at
/// `tau = 0` it settles on a period-1 orbit on which each person takes off once a period
/// (`tests/modes.rs` checks both over 50 periods after 200 periods of transient).
///
/// ```text
/// person  m_k   r_k  gamma_k  phi_k1  phi_k2  a_k(tau)
/// 1       0.2   1.0  0.15     1.0     0.4     1.5 cos(Omega tau) + 0.2 cos(2 Omega tau + 0.1)
/// 2       0.1   1.3  0.30     0.7    -0.8     2.5 cos(Omega tau - 0.8)
/// 3       0.05  0.9  0.10     0.5     1.0     1.6 cos(Omega tau + 2.0)
/// mode    beta_j  zeta_j  rho_j  p_j(tau)
/// 1       2.3     0.02    1.0    0.2 cos(Omega tau)
/// 2       3.6     0.03    0.7    0.3 cos(2 Omega tau + 1.0)
/// ```
pub fn periodic_two_mode_case() -> (Modes, f64) {
    let omega = 0.7;
    let tone = |nu: f64, amplitude: f64, phase: f64| Tone {
        nu,
        amplitude,
        phase,
    };
    let person = |mass: f64, r: f64, gamma: f64, phi: [f64; 2], actuator: Vec<Tone>| Person {
        mass,
        r,
        gamma,
        phi: phi.to_vec(),
        actuator,
    };
    let mode = |beta: f64, zeta: f64, rho: f64, shaker: Vec<Tone>| Mode {
        beta,
        zeta,
        rho,
        shaker,
    };
    let m = Modes {
        people: vec![
            person(
                0.2,
                1.0,
                0.15,
                [1.0, 0.4],
                vec![tone(omega, 1.5, 0.0), tone(2.0 * omega, 0.2, 0.1)],
            ),
            person(0.1, 1.3, 0.3, [0.7, -0.8], vec![tone(omega, 2.5, -0.8)]),
            person(0.05, 0.9, 0.1, [0.5, 1.0], vec![tone(omega, 1.6, 2.0)]),
        ],
        modes: vec![
            mode(2.3, 0.02, 1.0, vec![tone(omega, 0.2, 0.0)]),
            mode(3.6, 0.03, 0.7, vec![tone(2.0 * omega, 0.3, 1.0)]),
        ],
    };
    (m, 2.0 * std::f64::consts::PI / omega)
}

// The solver loop stays one body: it is the oracle's integration as diffsol's stepping sees it
// (stop times, roots, restarts); only the input checks and the switch decision are apart.
fn integrate(
    model: &Modes,
    x0: &[f64],
    tau0: f64,
    times: &[f64],
    tol: Tolerances,
    work: bool,
) -> Result<Run, String> {
    check_inputs(model, x0, tau0, times, tol)?;
    let n = model.dim();
    let k_n = model.people.len();
    // the integrated dimension: the state, and the work if asked for
    let n_int = n + usize::from(work);
    let mode: Vec<Cell<bool>> = model.contact(tau0, x0).into_iter().map(Cell::new).collect();
    let current = |mode: &[Cell<bool>]| mode.iter().map(Cell::get).collect::<Vec<bool>>();
    let mut x_init = x0.to_vec();
    if work {
        x_init.push(0.0);
    }
    let rhs = |x: &[f64], t: f64, y: &mut [f64]| {
        model.rhs_with(|k| mode[k].get(), t, x, y);
        if work {
            y[n] = model.power_with(|k| mode[k].get(), t, x);
        }
    };
    let problem = OdeBuilder::<M>::new()
        .t0(tau0)
        .h0(1e-3)
        .rtol(tol.rtol)
        .atol([tol.atol])
        .rhs(|x, _p, t, y| rhs(x, t, y))
        .init(move |_p, _t, y| y.copy_from_slice(&x_init), n_int)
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

    let mut run = Run::default();
    let mut xbuf = vec![0.0; n_int];
    let mut dxbuf = vec![0.0; n_int];
    let take = |tau: f64, y: &[f64], contact: Vec<bool>| Sample {
        tau,
        x: y[..n].to_vec(),
        wdd: model.accelerations(&contact, tau, &y[..n]),
        contact,
        work: work.then(|| y[n]),
    };
    let read = |v: &diffsol::NalgebraVec<f64>| (0..n_int).map(|i| v.get_index(i)).collect();
    // switches within a hair of each other: a guard against chattering
    let (mut burst_start, mut burst) = (f64::NEG_INFINITY, 0usize);
    let mut t_now = tau0;
    for &t_out in times {
        let round_off = 100.0 * f64::EPSILON * (t_out.abs() + solver.state().h.abs());
        if (t_out - t_now).abs() <= round_off {
            let y: Vec<f64> = read(solver.state().y);
            run.samples.push(take(t_out, &y, current(&mode)));
            continue;
        }
        solver.set_stop_time(t_out).map_err(|e| e.to_string())?;
        loop {
            match solver.step().map_err(|e| e.to_string())? {
                OdeSolverStopReason::InternalTimestep => run.steps += 1,
                OdeSolverStopReason::TstopReached => {
                    run.steps += 1;
                    t_now = t_out;
                    let y: Vec<f64> = read(solver.state().y);
                    run.samples.push(take(t_out, &y, current(&mode)));
                    break;
                }
                OdeSolverStopReason::RootFound(t, idx) => {
                    run.steps += 1;
                    let y = solver.interpolate(t).map_err(|e| e.to_string())?;
                    for (i, xi) in xbuf.iter_mut().enumerate() {
                        *xi = y.get_index(i);
                    }
                    // the derivative in the old contact set, for the way exact zeros of h go
                    model.rhs_with(|k| mode[k].get(), t, &xbuf, &mut dxbuf);
                    if !switch_at_root(model, &mode, idx, t, (&xbuf[..n], &dxbuf), &mut run.events)
                    {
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
                    rhs(&xbuf, t, &mut dxbuf);
                    let state = solver.state_mut();
                    state.y.copy_from(&y);
                    for (i, &d) in dxbuf.iter().enumerate() {
                        state.dy.set_index(i, d);
                    }
                    *state.t = t;
                    t_now = t;
                    let round_off = 100.0 * f64::EPSILON * (t.abs() + state.h.abs());
                    if (t_out - t).abs() <= round_off {
                        // the root is at the sample time: the stop time cannot be re-armed
                        run.samples.push(take(t_out, &xbuf, current(&mode)));
                        break;
                    }
                }
            }
        }
    }
    let y: Vec<f64> = read(solver.state().y);
    run.x_end = y[..n].to_vec();
    run.contact_end = current(&mode);
    Ok(run)
}

/// The checks of [`integrate`]'s input: a valid model, a finite `x0` of its dimension, finite
/// times, non-decreasing and not before `tau0`, and positive tolerances.
fn check_inputs(
    model: &Modes,
    x0: &[f64],
    tau0: f64,
    times: &[f64],
    tol: Tolerances,
) -> Result<(), String> {
    model.validate()?;
    let n = model.dim();
    if x0.len() != n {
        return Err(format!("x0 has length {}, expected {n}", x0.len()));
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(format!("x0[{i}] = {} is not finite", x0[i]));
    }
    if !tau0.is_finite() || times.iter().any(|t| !t.is_finite()) {
        return Err("tau0 and the sample times must be finite".into());
    }
    if times.windows(2).any(|w| w[1] < w[0]) || times.first().is_some_and(|&t| t < tau0) {
        return Err("sample times must be non-decreasing and not before tau0".into());
    }
    if !(tol.rtol > 0.0 && tol.atol > 0.0) {
        return Err(format!(
            "tolerances must be > 0: rtol = {}, atol = {}",
            tol.rtol, tol.atol
        ));
    }
    Ok(())
}

/// The contact set after a root at `t` of person `idx`'s leg force (`x` the state there, `dx`
/// its derivative in the old contact set): each person is in contact iff `h_k < 0`; where
/// `h_k = 0` exactly, iff `h_k' < 0`; where both are 0, the root's person switches and the others
/// keep theirs. Each switch is set in `mode` and recorded in `events`; returns whether any was.
fn switch_at_root(
    model: &Modes,
    mode: &[Cell<bool>],
    idx: usize,
    t: f64,
    (x, dx): (&[f64], &[f64]),
    events: &mut Vec<Event>,
) -> bool {
    let mut switched = false;
    for (k, m) in mode.iter().enumerate() {
        let h = model.leg_force(k, t, x);
        let old = m.get();
        let new = if h != 0.0 {
            h < 0.0
        } else {
            let rate = model.leg_force_rate(k, t, dx);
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
            events.push(Event {
                tau: t,
                person: k,
                take_off: old,
                x: x.to_vec(),
            });
        }
    }
    switched
}
