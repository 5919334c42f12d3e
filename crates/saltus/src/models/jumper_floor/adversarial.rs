//! An adversarial set of near-grazing trajectories, for testing event location.
//!
//! Each case is built so that `h` crosses zero for a very short time only: in contact, `h` rises
//! to `+epsilon` for about `2 sqrt(2 epsilon / |h''|)` (1e-4 for `epsilon = 1e-9`) and falls back;
//! in flight it dips to `-epsilon` likewise. The construction fixes the state at the extremum
//! `tau*` of `h` on the continued phase (`h = +-epsilon`, `h' = 0`) and runs the closed-form flow of
//! that phase backwards to a start `tau0`. By the intermediate value theorem a correct simulator
//! must report an event in `[tau* - 2w, tau*]` and the opposite one in `[tau*, tau* + 3w]`, with
//! `w = sqrt(2 epsilon / |h''|)`.
//!
//! The start is placed so that `tau* - tau0 = (m + 1/2) grid_step`: a fixed-step integrator on the
//! grid `tau0 + j grid_step` that checks the sign of `h` at step ends never samples the excursion.

use crate::engine::closed_form::{Coefficients, PhaseFlow};
use crate::engine::events::EventKind;
use crate::models::jumper_floor::bobbing::{
    grazing_eta, grazing_time, steady_state, switching_amplitude,
};
use crate::models::jumper_floor::model::{Params, Phase, State};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How a case's excursion is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Excursion {
    /// In contact, `h` rises to `+epsilon` (take-off, then touch-down).
    RiseInContact,
    /// In flight, `h` dips to `-epsilon` (touch-down, then take-off).
    DipInFlight,
    /// Steady bobbing at `eta = eta_g (1 + epsilon)` (take-off, then touch-down).
    BobbingAboveGrazing,
}

/// One adversarial trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NearGrazingCase {
    /// Parameters.
    pub params: Params,
    /// Initial state.
    pub start: State,
    /// Phase of the initial state.
    pub phase: Phase,
    /// The construction.
    pub excursion: Excursion,
    /// Height of the excursion of `h` beyond 0.
    pub epsilon: f64,
    /// Time of the extremum of `h` on the continued phase.
    pub tau_star: f64,
    /// Half-width `w = sqrt(2 epsilon / |h''|)` of the excursion.
    pub half_width: f64,
    /// The grid step that the start is aligned to (see the module docs).
    pub grid_step: f64,
    /// End of the case.
    pub tau_end: f64,
}

impl NearGrazingCase {
    /// The first event that must be found.
    pub fn first_event(&self) -> EventKind {
        match self.excursion {
            Excursion::DipInFlight => EventKind::TouchDown,
            _ => EventKind::TakeOff,
        }
    }

    /// Window in which the first event must lie.
    pub fn first_window(&self) -> (f64, f64) {
        (self.tau_star - 2.0 * self.half_width - 1e-9, self.tau_star)
    }

    /// Window in which the second (opposite) event must lie.
    pub fn second_window(&self) -> (f64, f64) {
        (
            self.tau_star - 1e-9,
            self.tau_star + 3.0 * self.half_width + 1e-9,
        )
    }
}

/// Excursion heights of the set.
pub const EPSILONS: [f64; 5] = [1e-6, 1e-8, 1e-9, 1e-10, 1e-12];

/// Phases of the extremum per height and damping.
pub const PHASES: usize = 24;

/// Grid steps per forcing period of the fixed-step comparison.
pub const GRID_STEPS_PER_PERIOD: f64 = 200.0;

/// The adversarial set: rises in contact and dips in flight at `Omega = 0.9` for three dampings,
/// 24 phases and five heights, plus steady bobbing just above grazing.
pub fn near_grazing_set() -> Vec<NearGrazingCase> {
    let omega = 0.9;
    let mut cases = Vec::new();
    for &gamma in &[0.05, 0.1, 0.3] {
        for &epsilon in &EPSILONS {
            for j in 0..PHASES {
                let theta = 2.0 * PI * (j as f64 + 0.25) / PHASES as f64;
                let tau_star = 20.0 * 2.0 * PI / omega + theta / omega;
                let rise = Params::new(gamma, omega, 0.3).expect("valid");
                cases.extend(constructed(
                    rise,
                    Excursion::RiseInContact,
                    tau_star,
                    epsilon,
                ));
                let dip = Params::new(gamma, omega, 2.0).expect("valid");
                cases.extend(constructed(dip, Excursion::DipInFlight, tau_star, epsilon));
            }
            cases.push(bobbing(gamma, omega, epsilon));
        }
    }
    cases
}

fn constructed(
    params: Params,
    excursion: Excursion,
    tau_star: f64,
    epsilon: f64,
) -> Option<NearGrazingCase> {
    let coef = Coefficients::new(params);
    let g = params.gamma;
    let a = params.forcing_amplitude();
    let w = params.omega;
    let (s, c) = (w * tau_star).sin_cos();
    // State at tau* with h = +-epsilon, h' = 0 on the continued phase.
    let (phase, h, zdd) = match excursion {
        Excursion::RiseInContact => (Phase::Contact, epsilon, -1.0 - epsilon + a * c),
        Excursion::DipInFlight => (Phase::Flight, -epsilon, -1.0 + a * c),
        Excursion::BobbingAboveGrazing => return None,
    };
    let zdot = -2.0 * g * zdd;
    let z = h - 2.0 * g * zdot;
    // h'' = z'' + 2 gamma z''' with z''' = -h' - A Omega sin = -A Omega sin (h' = 0).
    let hdd = zdd - 2.0 * g * a * w * s;
    let curvature_ok = match excursion {
        Excursion::RiseInContact => hdd < -0.05,
        _ => hdd > 0.05,
    };
    if !curvature_ok {
        return None;
    }
    let grid_step = params.period() / GRID_STEPS_PER_PERIOD;
    let back = 10.5 * grid_step;
    let flow = PhaseFlow::new(&coef, phase, tau_star, z, zdot);
    let tau0 = tau_star - back;
    let [z0, zdot0] = flow.state(tau0);
    // Keep only cases whose continued phase stays strictly on its side before the excursion.
    let sign = if phase == Phase::Contact { 1.0 } else { -1.0 };
    let w_half = (2.0 * epsilon / hdd.abs()).sqrt();
    let clean = (0..=400).all(|i| {
        let t = tau0 + (back - 2.0 * w_half) * f64::from(i) / 400.0;
        let x = flow.state(t);
        sign * (x[0] + 2.0 * g * x[1]) < 0.0
    });
    if !clean || params.phase_of(tau0, z0, zdot0) != phase {
        return None;
    }
    Some(NearGrazingCase {
        params,
        start: State {
            tau: tau0,
            z: z0,
            zdot: zdot0,
        },
        phase,
        excursion,
        epsilon,
        tau_star,
        half_width: w_half,
        grid_step,
        tau_end: tau_star + 0.5,
    })
}

fn bobbing(gamma: f64, omega: f64, epsilon: f64) -> NearGrazingCase {
    let eta = grazing_eta(omega, gamma).expect("valid") * (1.0 + epsilon);
    let params = Params::new(gamma, omega, eta).expect("valid");
    let t_g = grazing_time(&params) + 20.0 * params.period();
    let grid_step = params.period() / GRID_STEPS_PER_PERIOD;
    let tau0 = t_g - 10.5 * grid_step;
    let [z0, zdot0] = steady_state(&params, tau0).expect("damped");
    let big_h = switching_amplitude(&params);
    let excess = big_h - 1.0;
    let hdd = big_h * omega * omega;
    NearGrazingCase {
        params,
        start: State {
            tau: tau0,
            z: z0,
            zdot: zdot0,
        },
        phase: Phase::Contact,
        excursion: Excursion::BobbingAboveGrazing,
        epsilon: excess,
        tau_star: t_g,
        half_width: (2.0 * excess.max(0.0) / hdd).sqrt(),
        grid_step,
        tau_end: t_g + 0.5,
    }
}
