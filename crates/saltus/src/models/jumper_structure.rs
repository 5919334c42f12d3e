//! Groups of jumpers coupled two-way to one vertical mode of a structure (MODEL.md, "A
//! structure that responds").
//!
//! Reference person: group 1 (`omega = omega_1`, `y_s = g / omega^2`, `tau = omega t`). For
//! group `k` (`n_k` identical people moving in unison) and the structure's modal displacement
//! `w`:
//!
//! ```text
//! z_k  = u_k - phi_k w
//! h_k  = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)         (leg force / body weight)
//! f_k  = min(0, h_k)                                       (contact: h_k <= 0)
//! u_k'' = -1 - f_k
//! w'' + 2 zeta beta w' + beta^2 w = sum_k mu_k phi_k f_k + p(tau)
//! a_k(tau) = sum_n A_kn cos(n Omega tau + psi_kn),   p(tau) = sum_n P_n cos(n Omega tau + chi_n)
//! ```
//!
//! with `r_k = omega_k / omega`, `beta = omega_s / omega`, `mu_k = n_k m_k / M`. The state is
//! `x = (z_1, z_1', ..., z_K, z_K', w, w')`, of dimension `2K + 2`.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One harmonic `amplitude cos(n Omega tau + phase)` of a forcing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Harmonic {
    /// The multiple `n >= 1` of the base frequency `Omega`.
    pub n: u32,
    /// The amplitude: body weights for an actuator (`A_kn`), `M g` for the shaker (`P_n`).
    pub amplitude: f64,
    /// The phase (`psi_kn` or `chi_n`), in radians.
    pub phase: f64,
}

/// A group of `n_k` identical people moving in unison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// Mass ratio `mu_k = n_k m_k / M` of the group to the structure's modal mass, `>= 0`.
    pub mu: f64,
    /// Frequency ratio `r_k = omega_k / omega` of this group's people to the reference
    /// person (1 for group 1), `> 0`.
    pub r: f64,
    /// Damping ratio `gamma_k` of the leg, `>= 0`.
    pub gamma: f64,
    /// Mode shape value `phi_k` where the group stands (1 where the mode is normalised).
    pub phi: f64,
    /// The actuator `a_k(tau)`: the force the muscles add in the leg, in body weights
    /// (compressive negative).
    pub actuator: Vec<Harmonic>,
}

impl Group {
    /// A passive person of the reference kind standing at the mode's normalisation point.
    pub fn passive(mu: f64, gamma: f64) -> Group {
        Group {
            mu,
            r: 1.0,
            gamma,
            phi: 1.0,
            actuator: Vec::new(),
        }
    }
}

/// The structure: one vertical mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Structure {
    /// Frequency ratio `beta = omega_s / omega`, `> 0`.
    pub beta: f64,
    /// Damping ratio `zeta`, `>= 0`.
    pub zeta: f64,
}

/// The parameters of the coupled model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoupledParams {
    /// Base frequency `Omega` of all forcing (in units of `omega`); the stroboscopic period is
    /// `2 pi / Omega`.
    pub omega: f64,
    /// The structure.
    pub structure: Structure,
    /// The groups of people (at least one, at most [`crate::system::MAX_SURFACES`]).
    pub groups: Vec<Group>,
    /// The shaker or prescribed load `p(tau)` on the structure, in units of `M g`.
    pub shaker: Vec<Harmonic>,
}

fn bad(key: String, value: f64, requirement: &str) -> Error {
    Error::InvalidKey {
        key,
        value,
        requirement: requirement.to_string(),
    }
}

fn check_key(key: impl Fn() -> String, value: f64, ok: bool, requirement: &str) -> Result<()> {
    if !value.is_finite() {
        return Err(bad(key(), value, "must be a finite number"));
    }
    if !ok {
        return Err(bad(key(), value, requirement));
    }
    Ok(())
}

fn check_harmonics(prefix: &str, hs: &[Harmonic]) -> Result<()> {
    for (i, h) in hs.iter().enumerate() {
        let key = |f: &str| format!("{prefix}[{i}].{f}");
        if h.n == 0 || h.n > 64 {
            return Err(bad(key("n"), h.n as f64, "the harmonic must be in 1..=64"));
        }
        check_key(
            || key("amplitude"),
            h.amplitude,
            h.amplitude.abs() <= 1e6,
            "must be within +-1e6",
        )?;
        check_key(
            || key("phase"),
            h.phase,
            h.phase.abs() <= 1e6,
            "must be within +-1e6",
        )?;
    }
    Ok(())
}

impl CoupledParams {
    /// Checks every parameter, naming the first one at fault.
    pub fn validate(&self) -> Result<()> {
        use crate::model::{OMEGA_MAX, OMEGA_MIN};
        check_key(
            || "omega".into(),
            self.omega,
            (OMEGA_MIN..=OMEGA_MAX).contains(&self.omega),
            "the base frequency ratio must lie in [1e-3, 1e3]",
        )?;
        let s = self.structure;
        check_key(
            || "beta".into(),
            s.beta,
            s.beta > 0.0 && s.beta <= 1e3,
            "must lie in (0, 1e3]",
        )?;
        check_key(
            || "zeta".into(),
            s.zeta,
            (0.0..=1e3).contains(&s.zeta),
            "must lie in [0, 1e3]",
        )?;
        if self.groups.is_empty() || self.groups.len() > crate::system::MAX_SURFACES {
            return Err(bad(
                "groups".into(),
                self.groups.len() as f64,
                "there must be 1 to 16 groups",
            ));
        }
        for (k, g) in self.groups.iter().enumerate() {
            let key = |f: &str| format!("groups[{k}].{f}");
            check_key(
                || key("mu"),
                g.mu,
                (0.0..=1e3).contains(&g.mu),
                "must lie in [0, 1e3]",
            )?;
            check_key(
                || key("r"),
                g.r,
                g.r > 0.0 && g.r <= 1e3,
                "must lie in (0, 1e3]",
            )?;
            check_key(
                || key("gamma"),
                g.gamma,
                (0.0..=1e3).contains(&g.gamma),
                "must lie in [0, 1e3]",
            )?;
            check_key(
                || key("phi"),
                g.phi,
                g.phi.abs() <= 1e3,
                "must lie in [-1e3, 1e3]",
            )?;
            check_harmonics(&key("actuator"), &g.actuator)?;
        }
        check_harmonics("shaker", &self.shaker)?;
        Ok(())
    }

    /// The stroboscopic period `T = 2 pi / Omega`.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    /// The dimension `2K + 2` of the state.
    pub fn dim(&self) -> usize {
        2 * self.groups.len() + 2
    }
}
