//! The units layer: maps `tau`, `z` and `f` to seconds, metres and newtons.
//!
//! With the person's natural frequency `f_p` (Hz), `omega = 2 pi f_p`, the static deflection is
//! `y_s = g / omega^2`, time is `t = tau / omega`, lengths are `y = y_s z` and forces `F = m g f`.
//! A person with bent knees has `f_p ~ 3 Hz`, so `y_s ~ 2.76 cm`.

use crate::error::{Result, check};
use crate::model::Params;
use crate::simulate::Summary;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Standard gravity, m/s^2.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Physical scales of a person.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// Natural frequency of the person, Hz (default 3).
    pub person_hz: f64,
    /// Mass of the person, kg (default 80).
    pub mass_kg: f64,
    /// Gravitational acceleration, m/s^2 (default 9.80665).
    pub g: f64,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            person_hz: 3.0,
            mass_kg: 80.0,
            g: STANDARD_GRAVITY,
        }
    }
}

impl Units {
    /// Validated units (all finite and positive).
    pub fn new(person_hz: f64, mass_kg: f64, g: f64) -> Result<Self> {
        check("person-hz", person_hz, |v| v > 0.0, "must be > 0")?;
        check("mass", mass_kg, |v| v > 0.0, "must be > 0")?;
        check("g", g, |v| v > 0.0, "must be > 0")?;
        Ok(Units {
            person_hz,
            mass_kg,
            g,
        })
    }

    /// `omega = 2 pi f_p`, rad/s.
    pub fn omega(&self) -> f64 {
        2.0 * PI * self.person_hz
    }

    /// Static deflection `y_s = g / omega^2`, metres.
    pub fn y_s(&self) -> f64 {
        self.g / (self.omega() * self.omega())
    }

    /// `t = tau / omega`, seconds.
    pub fn seconds(&self, tau: f64) -> f64 {
        tau / self.omega()
    }

    /// `y = y_s z`, metres.
    pub fn metres(&self, z: f64) -> f64 {
        self.y_s() * z
    }

    /// `F = m g f`, newtons.
    pub fn newtons(&self, f: f64) -> f64 {
        self.mass_kg * self.g * f
    }

    /// The run's headline numbers in SI units.
    pub fn si_summary(&self, params: &Params, summary: &Summary) -> SiSummary {
        let accel = params.forcing_amplitude() * self.g;
        SiSummary {
            y_s_m: self.y_s(),
            forcing_hz: params.omega * self.person_hz,
            period_s: self.seconds(params.period()),
            jump_height_cm: 100.0 * self.metres(summary.jump_height),
            structure_amplitude_mm: 1000.0 * self.metres(params.eta),
            structure_acceleration_m_s2: accel,
            structure_acceleration_g: accel / self.g,
            peak_force_n: self.newtons(summary.f_min),
        }
    }
}

/// Headline numbers in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SiSummary {
    /// Static deflection `y_s`, m.
    pub y_s_m: f64,
    /// Forcing frequency `Omega f_p`, Hz.
    pub forcing_hz: f64,
    /// Forcing period, s.
    pub period_s: f64,
    /// Jump height `y_s max z`, cm.
    pub jump_height_cm: f64,
    /// Structure amplitude `y_s eta`, mm.
    pub structure_amplitude_mm: f64,
    /// Peak structure acceleration `eta Omega^2 y_s omega^2 = eta Omega^2 g`, m/s^2.
    pub structure_acceleration_m_s2: f64,
    /// Peak structure acceleration in units of g (`eta Omega^2`).
    pub structure_acceleration_g: f64,
    /// Peak contact force `m g min f`, N (negative: compression).
    pub peak_force_n: f64,
}
