//! The crowd on its structure: the description the caller gives, its validation, and the
//! constants of the remainder bound derived from it once (the norm of the module docs).

use num_complex::Complex64;
use std::fmt;

/// One forcing tone `Re(amplitude e^{i nu tau})` of an actuator `a_k` or a shaker `p_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tone {
    /// Its angular frequency `nu >= 0` (in units of the reference person's `omega`).
    pub nu: f64,
    /// Its complex amplitude (body weights for an actuator, `M_j g` for a shaker):
    /// `|amplitude| cos(nu tau + arg amplitude)`.
    pub amplitude: Complex64,
}

impl Tone {
    /// `amplitude cos(nu tau + phase)`.
    pub fn cosine(nu: f64, amplitude: f64, phase: f64) -> Tone {
        Tone {
            nu,
            amplitude: Complex64::from_polar(amplitude, phase),
        }
    }

    /// `Re(amplitude e^{i nu tau})` at `tau`.
    pub fn at(&self, tau: f64) -> f64 {
        let (s, c) = (self.nu * tau).sin_cos();
        self.amplitude.re * c - self.amplitude.im * s
    }
}

/// Person `k`: `h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)`, `f_k = min(0, h_k)`,
/// `u_k'' = -1 - f_k`, standing where mode `j` has the shape value `phi_kj`.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// Frequency ratio `r_k = omega_k / omega > 0`.
    pub r: f64,
    /// Leg damping ratio `gamma_k >= 0` (0, 1 and above allowed).
    pub gamma: f64,
    /// Mass ratios `mu_kj = m_k / M_j >= 0`, one per mode.
    pub mu: Vec<f64>,
    /// Mode-shape values `phi_kj` (any sign, 0 allowed), one per mode.
    pub phi: Vec<f64>,
    /// The actuator `a_k(tau) = sum_i Re(alpha_ki e^{i nu_ki tau})`, body weights.
    pub actuator: Vec<Tone>,
}

/// Structural mode `j`: `w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j =
/// sum_k mu_kj phi_kj f_k + p_j(tau)`.
#[derive(Debug, Clone, PartialEq)]
pub struct StructuralMode {
    /// Frequency ratio `beta_j = omega_j / omega > 0`.
    pub beta: f64,
    /// Damping ratio `zeta_j >= 0`.
    pub zeta: f64,
    /// The shaker `p_j(tau) = sum_i Re(P_ji e^{i nu_ji tau})`, in `M_j g`.
    pub shaker: Vec<Tone>,
}

/// K people on M structural modes (docs/model.md, "Several structural modes"). The state is
/// `x = (z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M, w_M')`, of dimension `2K + 2M`.
#[derive(Debug, Clone, PartialEq)]
pub struct CrowdSystem {
    /// The people, `k = 1..K` (numbered from 1 in errors).
    pub people: Vec<Person>,
    /// The structural modes, `j = 1..M`.
    pub modes: Vec<StructuralMode>,
}

/// Who is in contact: `f_k = h_k` for `k` in the set, `f_k = 0` otherwise.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ContactSet {
    on: Vec<bool>,
}

impl ContactSet {
    /// Nobody in contact, of `k` people.
    pub fn none(k: usize) -> ContactSet {
        ContactSet { on: vec![false; k] }
    }

    /// Everybody in contact.
    pub fn all(k: usize) -> ContactSet {
        ContactSet { on: vec![true; k] }
    }

    /// From one flag per person.
    pub fn from_flags(on: Vec<bool>) -> ContactSet {
        ContactSet { on }
    }

    /// The number of people it is for.
    pub fn len(&self) -> usize {
        self.on.len()
    }

    /// Whether it is for nobody.
    pub fn is_empty(&self) -> bool {
        self.on.is_empty()
    }

    /// Whether person `k` is in contact.
    pub fn contains(&self, k: usize) -> bool {
        self.on[k]
    }

    /// Puts person `k` in contact or not.
    pub fn set(&mut self, k: usize, on: bool) {
        self.on[k] = on;
    }

    /// Switches person `k` (a take-off or a touch-down).
    pub fn toggle(&mut self, k: usize) {
        self.on[k] = !self.on[k];
    }

    /// How many are in contact.
    pub fn count(&self) -> usize {
        self.on.iter().filter(|&&b| b).count()
    }

    /// The flags, one per person.
    pub fn flags(&self) -> &[bool] {
        &self.on
    }
}

/// What is wrong with an input, in one line.
#[derive(Debug, Clone, PartialEq)]
pub enum SeriesError {
    /// A parameter out of its range, named by its key (`people[3].gamma`, numbered from 1).
    Invalid {
        /// The key.
        key: String,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// A slice of the wrong length.
    Length {
        /// What it is.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A component of a state that is not finite or too large.
    State {
        /// Its index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A time that is not finite or too large.
    Time {
        /// The value.
        tau: f64,
    },
    /// A person index out of range.
    Person {
        /// The index (0-based).
        index: usize,
        /// The number of people.
        people: usize,
    },
}

impl fmt::Display for SeriesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SeriesError::Invalid {
                key,
                value,
                requirement,
            } => write!(f, "invalid {key} = {value}: {requirement}"),
            SeriesError::Length {
                what,
                expected,
                got,
            } => write!(f, "{what} has length {got}, expected {expected}"),
            SeriesError::State { index, value } => write!(
                f,
                "state component {index} = {value} must be finite and within +-{STATE_MAX:e}"
            ),
            SeriesError::Time { tau } => {
                write!(f, "time {tau} must be finite and within +-{TAU_MAX:e}")
            }
            SeriesError::Person { index, people } => {
                write!(
                    f,
                    "person index {index} is out of range (there are {people})"
                )
            }
        }
    }
}

impl std::error::Error for SeriesError {}

/// The largest accepted `|x_i|` of a state: the coefficients of the series then stay far from
/// overflow.
pub const STATE_MAX: f64 = 1e100;
/// The largest accepted `|tau|`: a window (never shorter than `2.5 / RATE_MAX`) then spans
/// thousands of ulps of `tau`.
pub const TAU_MAX: f64 = 1e6;
/// The largest accepted norm `||A||_w` of the linear system (module docs, "The norm").
pub const RATE_MAX: f64 = 1e6;
/// The largest accepted tone frequency `nu`.
pub const NU_MAX: f64 = 1e3;

fn invalid(key: String, value: f64, requirement: &'static str) -> SeriesError {
    SeriesError::Invalid {
        key,
        value,
        requirement,
    }
}

fn check(
    key: impl Fn() -> String,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), SeriesError> {
    if !value.is_finite() {
        return Err(invalid(key(), value, "must be a finite number"));
    }
    if !ok {
        return Err(invalid(key(), value, requirement));
    }
    Ok(())
}

fn check_tones(prefix: &str, tones: &[Tone]) -> Result<(), SeriesError> {
    for (i, t) in tones.iter().enumerate() {
        let key = |f: &str| format!("{prefix}[{}].{f}", i + 1);
        check(
            || key("nu"),
            t.nu,
            (0.0..=NU_MAX).contains(&t.nu),
            "must lie in [0, 1e3]",
        )?;
        let a = t.amplitude;
        check(
            || key("amplitude"),
            a.re,
            a.re.abs() <= 1e6,
            "its real part must be within +-1e6",
        )?;
        check(
            || key("amplitude"),
            a.im,
            a.im.abs() <= 1e6,
            "its imaginary part must be within +-1e6",
        )?;
    }
    Ok(())
}

impl CrowdSystem {
    /// The number of people `K`.
    pub fn people_count(&self) -> usize {
        self.people.len()
    }

    /// The number of modes `M`.
    pub fn mode_count(&self) -> usize {
        self.modes.len()
    }

    /// The dimension `2K + 2M` of the state.
    pub fn dim(&self) -> usize {
        2 * self.people.len() + 2 * self.modes.len()
    }

    /// Checks every parameter, naming the first one at fault (people and modes numbered from
    /// 1), and that the system's rates are within what the series resolves
    /// (`||A||_w <= 1e6`, module docs).
    pub fn validate(&self) -> Result<(), SeriesError> {
        let m = self.modes.len();
        if self.people.is_empty() && self.modes.is_empty() {
            return Err(invalid(
                "people".into(),
                0.0,
                "there must be at least one person or one mode",
            ));
        }
        for (j, md) in self.modes.iter().enumerate() {
            let key = |f: &str| format!("modes[{}].{f}", j + 1);
            check(
                || key("beta"),
                md.beta,
                md.beta > 0.0 && md.beta <= 1e3,
                "must lie in (0, 1e3]",
            )?;
            check(
                || key("zeta"),
                md.zeta,
                (0.0..=1e3).contains(&md.zeta),
                "must lie in [0, 1e3]",
            )?;
            check_tones(&key("shaker"), &md.shaker)?;
        }
        for (k, p) in self.people.iter().enumerate() {
            let key = |f: &str| format!("people[{}].{f}", k + 1);
            check(
                || key("r"),
                p.r,
                p.r > 0.0 && p.r <= 1e3,
                "must lie in (0, 1e3]",
            )?;
            check(
                || key("gamma"),
                p.gamma,
                (0.0..=1e3).contains(&p.gamma),
                "must lie in [0, 1e3]",
            )?;
            if p.mu.len() != m {
                return Err(invalid(
                    key("mu"),
                    p.mu.len() as f64,
                    "must have one value per mode",
                ));
            }
            if p.phi.len() != m {
                return Err(invalid(
                    key("phi"),
                    p.phi.len() as f64,
                    "must have one value per mode",
                ));
            }
            for j in 0..m {
                check(
                    || format!("people[{}].mu[{}]", k + 1, j + 1),
                    p.mu[j],
                    (0.0..=1e3).contains(&p.mu[j]),
                    "must lie in [0, 1e3]",
                )?;
                check(
                    || format!("people[{}].phi[{}]", k + 1, j + 1),
                    p.phi[j],
                    p.phi[j].abs() <= 1e3,
                    "must lie in [-1e3, 1e3]",
                )?;
            }
            check_tones(&key("actuator"), &p.actuator)?;
        }
        let w = Weights::new(self);
        if w.a_norm.is_nan() || w.a_norm > RATE_MAX {
            return Err(invalid(
                "people".into(),
                w.a_norm,
                "the system's rate ||A||_w (legs, modes and their coupling) must be at most 1e6",
            ));
        }
        Ok(())
    }

    /// The switching function `h_k(tau, x) = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)`.
    pub fn h(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        let p = &self.people[k];
        p.r * p.r * x[2 * k] + 2.0 * p.gamma * p.r * x[2 * k + 1] + self.actuator(k, tau)
    }

    /// `a_k(tau)`.
    pub fn actuator(&self, k: usize, tau: f64) -> f64 {
        self.people[k].actuator.iter().map(|t| t.at(tau)).sum()
    }

    /// `p_j(tau)`.
    pub fn shaker(&self, j: usize, tau: f64) -> f64 {
        self.modes[j].shaker.iter().map(|t| t.at(tau)).sum()
    }

    /// The contact set a state belongs to: `k` in contact where `h_k <= 0`.
    pub fn contact_of(&self, tau: f64, x: &[f64]) -> ContactSet {
        ContactSet::from_flags(
            (0..self.people.len())
                .map(|k| self.h(k, tau, x) <= 0.0)
                .collect(),
        )
    }

    /// The static equilibrium with everybody standing and no forcing: `z_k = -1 / r_k^2`,
    /// `w_j = -sum_k mu_kj phi_kj / beta_j^2`.
    pub fn rest_state(&self) -> Vec<f64> {
        let kk = self.people.len();
        let mut x = vec![0.0; self.dim()];
        for (k, p) in self.people.iter().enumerate() {
            x[2 * k] = -1.0 / (p.r * p.r);
        }
        for (j, md) in self.modes.iter().enumerate() {
            let load: f64 = self.people.iter().map(|p| p.mu[j] * p.phi[j]).sum();
            x[2 * kk + 2 * j] = -load / (md.beta * md.beta);
        }
        x
    }
}

/// The weighted max norm `|x|_w = max_i |x_i| / w_i` of the module docs ("The norm") with the
/// bounds it gives, all independent of the contact set: position weights 1, velocity weights
/// `sigma_k` (person `k`) and `s_j` (mode `j`).
#[derive(Debug, Clone)]
pub(crate) struct Weights {
    /// `sigma_k`.
    pub sigma: Vec<f64>,
    /// `s_j`.
    pub sig_mode: Vec<f64>,
    /// An upper bound of the logarithmic norm `mu_w[A]` over every contact set.
    pub log_norm: f64,
    /// An upper bound of the induced norm `||A||_w` over every contact set.
    pub a_norm: f64,
}

impl Weights {
    /// The weights from a few rounds of balancing (any positive weights give valid bounds;
    /// these make them small), keeping the round with the smallest `||A||_w`.
    pub fn new(sys: &CrowdSystem) -> Weights {
        let kk = sys.people.len();
        let m = sys.modes.len();
        let mut sigma: Vec<f64> = sys.people.iter().map(|p| p.r).collect();
        let mut sig_mode: Vec<f64> = sys.modes.iter().map(|md| md.beta).collect();
        let mut best: Option<Weights> = None;
        for _round in 0..4 {
            let (log_norm, a_norm, phi_k, s_j) = Self::norms(sys, &sigma, &sig_mode);
            if best.as_ref().is_none_or(|b| a_norm < b.a_norm) {
                best = Some(Weights {
                    sigma: sigma.clone(),
                    sig_mode: sig_mode.clone(),
                    log_norm,
                    a_norm,
                });
            }
            // Balance the rows of z_k and z_k' (sigma_k against (r^2 (1 + q) + Phi_k) / sigma_k),
            // and of w_j and w_j'.
            for k in 0..kk {
                let p = &sys.people[k];
                let q: f64 = (0..m).map(|j| p.mu[j] * p.phi[j] * p.phi[j]).sum();
                let v = (p.r * p.r * (1.0 + q) + phi_k[k]).sqrt();
                sigma[k] = if v > 0.0 && v.is_finite() { v } else { p.r };
            }
            for j in 0..m {
                let v = (sys.modes[j].beta.powi(2) + s_j[j]).sqrt();
                sig_mode[j] = if v > 0.0 && v.is_finite() {
                    v
                } else {
                    sys.modes[j].beta
                };
            }
        }
        best.expect("four rounds")
    }

    /// `(log-norm bound, norm bound, Phi_k, S_j)` for the given weights (module docs).
    fn norms(sys: &CrowdSystem, sigma: &[f64], sig_mode: &[f64]) -> (f64, f64, Vec<f64>, Vec<f64>) {
        let m = sys.modes.len();
        // S_j = sum_l mu_lj |phi_lj| (r_l^2 + 2 gamma_l r_l sigma_l).
        let mut s_j = vec![0.0; m];
        for (l, p) in sys.people.iter().enumerate() {
            let c = p.r * p.r + 2.0 * p.gamma * p.r * sigma[l];
            for (sj, (mu, ph)) in s_j.iter_mut().zip(p.mu.iter().zip(&p.phi)) {
                *sj += mu * ph.abs() * c;
            }
        }
        let mut log_norm = 0.0f64;
        let mut a_norm = 0.0f64;
        for j in 0..m {
            let md = &sys.modes[j];
            let damp = 2.0 * md.zeta * md.beta;
            let off = (md.beta * md.beta + s_j[j]) / sig_mode[j];
            log_norm = log_norm.max(sig_mode[j]).max(off - damp);
            a_norm = a_norm.max(sig_mode[j]).max(off + damp);
        }
        let mut phi_k = vec![0.0; sys.people.len()];
        for (k, p) in sys.people.iter().enumerate() {
            let mut big_phi = 0.0;
            for j in 0..m {
                let md = &sys.modes[j];
                big_phi += p.phi[j].abs()
                    * (s_j[j] + md.beta * md.beta + 2.0 * md.zeta * md.beta * sig_mode[j]);
            }
            phi_k[k] = big_phi;
            let q: f64 = (0..m).map(|j| p.mu[j] * p.phi[j] * p.phi[j]).sum();
            let damp = 2.0 * p.gamma * p.r * (1.0 + q);
            let contact = (p.r * p.r * (1.0 + q) + big_phi) / sigma[k];
            let flight = big_phi / sigma[k];
            log_norm = log_norm.max(sigma[k]).max(contact - damp).max(flight);
            a_norm = a_norm.max(sigma[k]).max(contact + damp).max(flight);
        }
        (log_norm, a_norm, phi_k, s_j)
    }
}
