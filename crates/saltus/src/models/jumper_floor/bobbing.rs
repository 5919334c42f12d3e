//! Bobbing in closed form: the steady contact response and the grazing amplitude `eta_g`.
//!
//! Below grazing the person never leaves the floor and the steady state is the particular
//! solution of the contact equation (see [`crate::engine::closed_form`]):
//!
//! ```text
//! z_p(tau) = -1 + a cos(Omega tau) + b sin(Omega tau),
//! a = A (1 - Omega^2) / D,  b = 2 gamma Omega A / D,  A = eta Omega^2,
//! D = (1 - Omega^2)^2 + (2 gamma Omega)^2.
//! ```
//!
//! Its switching function is `h_p = z_p + 2 gamma z_p' = -1 + H cos(Omega tau - phi)` with
//! `H = eta Omega^2 sqrt(1 + 4 gamma^2 Omega^2) / sqrt(D)`. Bobbing grazes the surface `h = 0`
//! when `H = 1`:
//!
//! ```text
//! eta_g(Omega, gamma) = sqrt(D) / (Omega^2 sqrt(1 + 4 gamma^2 Omega^2)).
//! ```

use crate::engine::closed_form::Coefficients;
use crate::error::Result;
use crate::models::jumper_floor::model::Params;

/// The grazing amplitude `eta_g(Omega, gamma)`: for `eta < eta_g` steady bobbing never leaves
/// the floor; at `eta = eta_g` its `h` touches 0 once per period.
pub fn grazing_eta(omega: f64, gamma: f64) -> Result<f64> {
    Params::new(gamma, omega, 1.0)?;
    let detune = (1.0 - omega) * (1.0 + omega);
    let damp = 2.0 * gamma * omega;
    let d = detune.hypot(damp);
    Ok(d / (omega * omega * (1.0 + damp * damp).sqrt()))
}

/// Amplitude `H` of the oscillating part of the steady bobbing switching function,
/// `h_p = -1 + H cos(Omega tau - phi)`; `max h_p = H - 1`.
pub fn switching_amplitude(params: &Params) -> f64 {
    let coef = Coefficients::new(*params);
    coef.particular_amplitude() * (1.0 + (2.0 * params.gamma * params.omega).powi(2)).sqrt()
}

/// The steady bobbing state `(z_p, z_p')` at time `tau` (`None` at `gamma = 0`, `Omega = 1`,
/// where the undamped resonance has no steady state).
pub fn steady_state(params: &Params, tau: f64) -> Option<[f64; 2]> {
    Coefficients::new(*params).particular(tau)
}

/// The time in `[0, T)` at which steady bobbing comes closest to leaving the floor (`h_p` is
/// largest): `Omega tau = atan2(b - 2 gamma Omega a, a + 2 gamma Omega b)`.
pub fn grazing_time(params: &Params) -> f64 {
    let c = Coefficients::new(*params);
    let w = params.omega;
    let k = 2.0 * params.gamma * w;
    let phi = (c.pb - k * c.pa).atan2(c.pa + k * c.pb);
    let t = phi.rem_euclid(2.0 * std::f64::consts::PI) / w;
    if t >= params.period() { 0.0 } else { t }
}
