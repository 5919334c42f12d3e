//! The exact flow of each phase, in closed form, with its state-transition matrix.
//!
//! Both phases are linear with harmonic forcing, so each has a closed-form solution and there is
//! no time-step error anywhere. With `A = eta Omega^2`, `theta = Omega tau`, `x = (z, z')`:
//!
//! **Contact** `z'' + 2 gamma z' + z = -1 + A cos(theta)`, i.e. `x' = M x + (0, -1 + A cos theta)`
//! with `M = [[0, 1], [-1, -2 gamma]]`. With `d = 1 - gamma^2`,
//!
//! ```text
//! C(t) = cos(sqrt(d) t),  S(t) = sin(sqrt(d) t) / sqrt(d)      (d > 0)
//! C(t) = cosh(sqrt(-d) t), S(t) = sinh(sqrt(-d) t) / sqrt(-d)  (d < 0)
//! E = exp(-gamma t) C,  F = exp(-gamma t) S
//! Phi(t) = exp(M t) = [[E + gamma F, F], [-F, E - gamma F]],   det Phi = exp(-2 gamma t)
//! ```
//!
//! `C` and `S` are the same entire functions of `d t^2` on both sides of critical damping
//! (`C = sum (-d t^2)^k / (2k)!`, `S = t sum (-d t^2)^k / (2k+1)!`); where `|d| t^2 < 1/2` they
//! are summed as those series, so the flow is continuous in `gamma` through `gamma = 1` with no
//! seam. The forced response is the particular solution
//! `z_p = -1 + a cos theta + b sin theta` with `a = A (1 - Omega^2) / D`,
//! `b = 2 gamma Omega A / D`, `D = (1 - Omega^2)^2 + (2 gamma Omega)^2`, and
//! `x(tau0 + t) = Phi(t) (x0 - x_p(tau0)) + x_p(tau0 + t)`.
//! For `gamma = 0` the solution is written with `sinc((1 - Omega) t / 2)`, which stays exact at and
//! near the resonance `Omega = 1`, where it becomes the secular term `t sin t / 2`.
//!
//! **Flight** `z'' = -1 + A cos theta`: the body `u1 = z + u0` is a parabola,
//! `u1(tau0 + t) = u1(tau0) + u1'(tau0) t - t^2 / 2`, and `z = u1 - eta cos theta`;
//! `Phi(t) = [[1, t], [0, 1]]`.
//!
//! Each phase also supplies rigorous bounds on the derivatives of linear functionals of the state
//! (`|d^k/dtau^k (l . x)|`), which [`crate::engine::events`] uses to exclude intervals that cannot hold a
//! root. The bounds rest on two facts: the homogeneous contact flow does not increase the
//! Euclidean norm (`d/dt |y|^2 = -4 gamma y_2^2 <= 0`), and the forcing is a bounded sinusoid.

use crate::engine::trig::sin_cos;
use crate::error::{Result, check};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Smallest accepted frequency ratio `Omega`.
pub const OMEGA_MIN: f64 = 1e-3;
/// Largest accepted frequency ratio `Omega`.
pub const OMEGA_MAX: f64 = 1e3;

/// The three parameters of the non-dimensional model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Damping ratio `gamma` of the person, `2 gamma omega = c / m`. Any `gamma >= 0`.
    pub gamma: f64,
    /// Frequency ratio `Omega = omega_f / omega` (floor forcing over person natural frequency).
    pub omega: f64,
    /// Floor amplitude `eta`, in units of the static deflection `y_s = g / omega^2`.
    pub eta: f64,
}

impl Params {
    /// Validated parameters: `0 <= gamma <= 1e6`, `1e-3 <= Omega <= 1e3`, `0 <= eta <= 1e6`, all
    /// finite.
    ///
    /// The range of `Omega` keeps the cost of a forcing period bounded: a period holds about
    /// `1 / Omega` natural periods of the person, each of which the event search may have to
    /// resolve, so below `1e-3` one period could cost millions of evaluations.
    pub fn new(gamma: f64, omega: f64, eta: f64) -> Result<Self> {
        check("gamma", gamma, |g| g >= 0.0, "damping ratio must be >= 0")?;
        check("omega", omega, |w| w > 0.0, "frequency ratio must be > 0")?;
        check("eta", eta, |e| e >= 0.0, "floor amplitude must be >= 0")?;
        check(
            "omega",
            omega,
            |w| (OMEGA_MIN..=OMEGA_MAX).contains(&w),
            "frequency ratio must lie in [1e-3, 1e3]",
        )?;
        check("eta", eta, |e| e <= 1e6, "floor amplitude must be <= 1e6")?;
        check("gamma", gamma, |g| g <= 1e6, "damping ratio must be <= 1e6")?;
        Ok(Params { gamma, omega, eta })
    }

    /// Re-validates parameters built as a struct literal.
    pub fn validated(self) -> Result<Self> {
        Params::new(self.gamma, self.omega, self.eta)
    }

    /// Forcing period `T = 2 pi / Omega` (in units of `tau`).
    pub fn period(&self) -> f64 {
        2.0 * PI / self.omega
    }

    /// Amplitude of the floor acceleration, `A = eta Omega^2`: the relative forcing term
    /// `-u0'' = eta Omega^2 cos(Omega tau)`.
    pub fn forcing_amplitude(&self) -> f64 {
        self.eta * self.omega * self.omega
    }

    /// Floor displacement `u0(tau) = eta cos(Omega tau)`.
    pub fn u0(&self, tau: f64) -> f64 {
        self.eta * (self.omega * tau).cos()
    }

    /// Floor velocity `u0'(tau) = -eta Omega sin(Omega tau)`.
    pub fn u0_dot(&self, tau: f64) -> f64 {
        -self.eta * self.omega * (self.omega * tau).sin()
    }

    /// Switching function `h = 2 gamma z' + z`.
    pub fn h(&self, z: f64, zdot: f64) -> f64 {
        2.0 * self.gamma * zdot + z
    }

    /// Contact force over body weight, `f = min(0, h)`.
    pub fn f(&self, z: f64, zdot: f64) -> f64 {
        self.h(z, zdot).min(0.0)
    }

    /// The relative acceleration `z''` of the phase `phase` (the vector field of that phase).
    pub fn zddot(&self, phase: Phase, tau: f64, z: f64, zdot: f64) -> f64 {
        let forcing = -1.0 + self.forcing_amplitude() * (self.omega * tau).cos();
        match phase {
            Phase::Contact => forcing - self.h(z, zdot),
            Phase::Flight => forcing,
        }
    }

    /// The phase a state belongs to: contact if `h < 0`, flight if `h > 0`; on `h = 0` the phase
    /// the motion enters, decided by the sign of `h'` and then `h''` (both phases share them
    /// there because the vector field is continuous). A state at rest on the surface with
    /// `h = h' = h'' = 0` is taken as contact.
    pub fn phase_of(&self, tau: f64, z: f64, zdot: f64) -> Phase {
        let h = self.h(z, zdot);
        if h != 0.0 {
            return if h < 0.0 {
                Phase::Contact
            } else {
                Phase::Flight
            };
        }
        // On the surface: h' = z' + 2 gamma z'' (same in both phases where h = 0).
        let zdd = self.zddot(Phase::Flight, tau, z, zdot);
        let hd = zdot + 2.0 * self.gamma * zdd;
        if hd != 0.0 {
            return if hd < 0.0 {
                Phase::Contact
            } else {
                Phase::Flight
            };
        }
        // h'' = z'' + 2 gamma z''' with z''' = -A Omega sin(Omega tau) in both phases here.
        let a = self.forcing_amplitude();
        let zddd = -a * self.omega * (self.omega * tau).sin();
        if zdd + 2.0 * self.gamma * zddd > 0.0 {
            Phase::Flight
        } else {
            Phase::Contact
        }
    }
}

/// The coefficient vector `l` of `h = l . x = z + 2 gamma z'`: `(1, 2 gamma)`.
pub fn h_functional(gamma: f64) -> [f64; 2] {
    [1.0, 2.0 * gamma]
}

/// The two phases of the piecewise-linear model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Feet on the floor: `h <= 0`, `f = h`.
    Contact,
    /// In the air: `h > 0`, `f = 0`.
    Flight,
}

impl Phase {
    /// The other phase.
    pub fn other(self) -> Phase {
        match self {
            Phase::Contact => Phase::Flight,
            Phase::Flight => Phase::Contact,
        }
    }
}

/// A 2x2 matrix in row-major order: `m[row][col]`.
pub type Mat2 = [[f64; 2]; 2];

/// `m` as an nalgebra matrix, for the linear algebra of the analyses.
pub(crate) fn matrix2(m: &Mat2) -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1])
}

/// The 2x2 identity.
pub const IDENTITY: Mat2 = [[1.0, 0.0], [0.0, 1.0]];

/// Matrix product `a b`.
pub fn mat_mul(a: &Mat2, b: &Mat2) -> Mat2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

/// Determinant of a 2x2 matrix.
pub fn det(m: &Mat2) -> f64 {
    m[0][0] * m[1][1] - m[0][1] * m[1][0]
}

/// Below this value of `|d| t^2` the functions `C`, `S` are summed as power series.
const SERIES_LIMIT: f64 = 0.5;

/// The homogeneous contact solution's constants for one `gamma`, precomputed so that
/// [`Damping::pair`] costs one `exp` and one `sin_cos` (or two `exp`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    gamma: f64,
    /// `d = 1 - gamma^2`.
    d: f64,
    /// `sqrt(|d|)` and its reciprocal.
    w: f64,
    inv_w: f64,
    /// Over-damped rates `1 / (gamma + s)` and `gamma + s`, `s = sqrt(-d)`.
    slow: f64,
    fast: f64,
}

impl Damping {
    /// The constants for damping ratio `gamma`.
    pub fn new(gamma: f64) -> Self {
        let d = (1.0 - gamma) * (1.0 + gamma);
        let w = d.abs().sqrt();
        Damping {
            gamma,
            d,
            w,
            inv_w: if w > 0.0 { 1.0 / w } else { 0.0 },
            slow: 1.0 / (gamma + w),
            fast: gamma + w,
        }
    }

    /// `(E, F) = (exp(-gamma t) C(t), exp(-gamma t) S(t))` (see the module docs): continuous and
    /// accurate to a few ulps for every `gamma >= 0` and `t >= 0`, critical damping included.
    #[inline]
    pub fn pair(&self, t: f64) -> (f64, f64) {
        let x = self.d * t * t;
        if x.abs() < SERIES_LIMIT {
            let (c, s) = series_cs(x);
            let e = (-self.gamma * t).exp();
            (e * c, e * s * t)
        } else if self.d > 0.0 {
            let (sn, cs) = sin_cos(self.w * t);
            let e = (-self.gamma * t).exp();
            (e * cs, e * sn * self.inv_w)
        } else {
            // Over-damped: eigenvalues -(gamma -+ s); gamma - s = 1 / (gamma + s) without
            // cancellation.
            let slow = (-t * self.slow).exp();
            let fast = (-self.fast * t).exp();
            (0.5 * (slow + fast), 0.5 * (slow - fast) * self.inv_w)
        }
    }

    /// The contact eigenvalues `lambda_1 = -(gamma - s)` (slow) and `lambda_2 = -(gamma + s)`
    /// (fast), `s = sqrt(gamma^2 - 1)`, of an over-damped person (`gamma > 1`); their eigenvectors
    /// are `(1, lambda_i)`.
    pub fn overdamped_rates(&self) -> [f64; 2] {
        [-self.slow, -self.fast]
    }

    /// The modal coordinates `(alpha_1, alpha_2)` of a homogeneous contact state
    /// `y = alpha_1 (1, lambda_1) + alpha_2 (1, lambda_2)` of an over-damped person, and bounds on
    /// their magnitudes enlarged by their rounding error: `|alpha_i| <=` the second result.
    fn modal_coordinates(&self, y: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let [l1, l2] = self.overdamped_rates();
        let gap = l1 - l2; // 2 s > 0
        let a1 = (y[1] - l2 * y[0]) / gap;
        let a2 = (l1 * y[0] - y[1]) / gap;
        let err = 8.0 * f64::EPSILON * ((l1 * y[0]).abs() + (l2 * y[0]).abs() + y[1].abs()) / gap;
        ([a1, a2], [a1.abs() + err, a2.abs() + err])
    }

    /// The state-transition matrix `exp(M t)`.
    ///
    /// Over-damped, outside the series range, it is formed from the two modes directly,
    /// `exp(M t) = [[k_f e_s - k_s e_f, e_s - e_f], [e_f - e_s, k_f e_f - k_s e_s]] / (k_f - k_s)`
    /// with the rates `k_s = gamma - s`, `k_f = gamma + s` and `e_{s,f} = exp(-k_{s,f} t)`: the
    /// form `E - gamma F` cancels about `log10(4 gamma^2)` digits of the slow mode (4 of them at
    /// `gamma = 100`).
    #[inline(always)]
    pub fn stm(&self, t: f64) -> Mat2 {
        if self.d < 0.0 && self.d * t * t <= -SERIES_LIMIT {
            return self.overdamped_stm(t);
        }
        let (e, f) = self.pair(t);
        let g = self.gamma;
        [[e + g * f, f], [-f, e - g * f]]
    }

    /// [`Damping::stm`] of an over-damped person outside the series range, from the two modes.
    #[inline(never)]
    fn overdamped_stm(&self, t: f64) -> Mat2 {
        let (ks, kf) = (self.slow, self.fast);
        let es = (-t * ks).exp();
        let ef = (-t * kf).exp();
        // kf - ks = 2 s, without the cancellation of forming it for gamma near 1.
        let inv = 0.5 * self.inv_w;
        let off = (es - ef) * inv;
        [
            [(kf * es - ks * ef) * inv, off],
            [-off, (kf * ef - ks * es) * inv],
        ]
    }

    /// Whether the over-damped modal form is used for the kinematics of contact
    /// ([`PhaseFlow::point`]): from `gamma = 2`, where the eigenvectors are far from parallel.
    fn modal_form(&self) -> bool {
        self.gamma >= 2.0
    }
}

/// `C = sum_k (-x)^k / (2k)!` and `S / t = sum_k (-x)^k / (2k+1)!` for `|x| < 1/2` (Horner on
/// tabulated reciprocal factorials, 12 terms: the truncation error is below 0.5^12 / 24!, about
/// 4e-28).
#[inline]
fn series_cs(x: f64) -> (f64, f64) {
    // 1 / (2k)! and 1 / (2k+1)! for k = 0..=12.
    const C: [f64; 13] = [
        1.0,
        1.0 / 2.0,
        1.0 / 24.0,
        1.0 / 720.0,
        1.0 / 40320.0,
        1.0 / 3628800.0,
        1.0 / 479001600.0,
        1.0 / 87178291200.0,
        1.0 / 20922789888000.0,
        1.0 / 6402373705728000.0,
        1.0 / 2432902008176640000.0,
        1.0 / 1.1240007277776077e21,
        1.0 / 6.204484017332394e23,
    ];
    const S: [f64; 13] = [
        1.0,
        1.0 / 6.0,
        1.0 / 120.0,
        1.0 / 5040.0,
        1.0 / 362880.0,
        1.0 / 39916800.0,
        1.0 / 6227020800.0,
        1.0 / 1307674368000.0,
        1.0 / 355687428096000.0,
        1.0 / 121645100408832000.0,
        1.0 / 51090942171709440000.0,
        1.0 / 2.585201673888498e22,
        1.0 / 1.5511210043330986e25,
    ];
    let y = -x;
    let mut c = C[12];
    let mut s = S[12];
    for k in (0..12).rev() {
        c = C[k] + y * c;
        s = S[k] + y * s;
    }
    (c, s)
}

/// The state-transition matrix of the flight phase, `[[1, t], [0, 1]]`.
pub fn flight_stm(t: f64) -> Mat2 {
    [[1.0, t], [0.0, 1.0]]
}

/// `sin(x) / x`, accurate near 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-3 {
        let x2 = x * x;
        1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0))
    } else {
        x.sin() / x
    }
}

/// Constants of the closed form that depend only on the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// The parameters.
    pub params: Params,
    /// `A = eta Omega^2`.
    pub a_amp: f64,
    /// `D = (1 - Omega^2)^2 + (2 gamma Omega)^2`, the resonance denominator.
    pub denom: f64,
    /// Particular solution coefficient `a = A (1 - Omega^2) / D` (0 where `D = 0`).
    pub pa: f64,
    /// Particular solution coefficient `b = 2 gamma Omega A / D` (0 where `D = 0`).
    pub pb: f64,
    /// Constants of the homogeneous contact solution.
    pub damping: Damping,
    /// The event search's bounds on the third derivative of `h`, in contact and in flight.
    pub event_bounds: [DerivativeBound; 2],
}

impl Coefficients {
    /// Precomputes the constants of `params`.
    pub fn new(params: Params) -> Self {
        let Params { gamma, omega, .. } = params;
        let a_amp = params.forcing_amplitude();
        let detune = (1.0 - omega) * (1.0 + omega);
        let damp = 2.0 * gamma * omega;
        let denom = detune * detune + damp * damp;
        let (pa, pb) = if denom > 0.0 {
            (a_amp * detune / denom, a_amp * damp / denom)
        } else {
            (0.0, 0.0)
        };
        let placeholder = DerivativeBound {
            homogeneous: 0.0,
            particular: 0.0,
            forcing: 0.0,
            drift: 0.0,
            has_particular: false,
            modal: None,
        };
        let mut c = Coefficients {
            params,
            a_amp,
            denom,
            pa,
            pb,
            damping: Damping::new(gamma),
            event_bounds: [placeholder; 2],
        };
        let h = h_functional(gamma);
        c.event_bounds = [
            DerivativeBound::new(&c, Phase::Contact, h, 3),
            DerivativeBound::new(&c, Phase::Flight, h, 3),
        ];
        c
    }

    /// The steady (particular) contact solution `x_p(tau) = (z_p, z_p')`: the bobbing response,
    /// `z_p = -1 + a cos(Omega tau) + b sin(Omega tau)`. `None` where it does not exist
    /// (`gamma = 0`, `Omega = 1`).
    pub fn particular(&self, tau: f64) -> Option<[f64; 2]> {
        if self.denom > 0.0 {
            Some(self.particular_unchecked(tau))
        } else {
            None
        }
    }

    fn particular_unchecked(&self, tau: f64) -> [f64; 2] {
        let (s, c) = sin_cos(self.params.omega * tau);
        self.particular_trig(s, c)
    }

    fn particular_trig(&self, s: f64, c: f64) -> [f64; 2] {
        let w = self.params.omega;
        [
            -1.0 + self.pa * c + self.pb * s,
            w * (-self.pa * s + self.pb * c),
        ]
    }

    /// Amplitude `sqrt(a^2 + b^2) = A / sqrt(D)` of the oscillating part of `z_p`.
    pub fn particular_amplitude(&self) -> f64 {
        if self.denom > 0.0 {
            self.a_amp / self.denom.sqrt()
        } else {
            f64::INFINITY
        }
    }
}

/// Position, velocity, acceleration and jerk of the relative motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// `z`.
    pub z: f64,
    /// `z'`.
    pub zdot: f64,
    /// `z''`.
    pub zddot: f64,
    /// `z'''`.
    pub zdddot: f64,
    /// `z''''`.
    pub zddddot: f64,
}

/// One phase's exact solution from an initial point `(tau0, z0, z0')`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseFlow {
    coef: Coefficients,
    phase: Phase,
    tau0: f64,
    x0: [f64; 2],
    /// Contact, gamma > 0: `x0 - x_p(tau0)`. Contact, gamma = 0: `(z0 + 1, z0')` and
    /// `(cos, sin)(Omega tau0)` in `trig0`. Flight: `(u1(tau0), u1'(tau0))`.
    y0: [f64; 2],
    trig0: [f64; 2],
    /// Contact, over-damped: the modal coordinates `alpha_i` of `y0`, and bounds on their
    /// magnitudes ([`Damping::modal_coordinates`]); zero otherwise.
    alpha0: [f64; 2],
    modal0: [f64; 2],
}

impl PhaseFlow {
    /// The solution of `phase` through `(tau0, z0, z0')`.
    pub fn new(coef: &Coefficients, phase: Phase, tau0: f64, z0: f64, zdot0: f64) -> Self {
        let (s0, c0) = sin_cos(coef.params.omega * tau0);
        Self::with_trig(coef, phase, tau0, [z0, zdot0], s0, c0)
    }

    /// [`PhaseFlow::new`] given `(sin, cos)(Omega tau0)`.
    fn with_trig(
        coef: &Coefficients,
        phase: Phase,
        tau0: f64,
        x0: [f64; 2],
        s0: f64,
        c0: f64,
    ) -> Self {
        let (y0, alpha0, modal0) = Self::start_constants(coef, phase, x0, s0, c0);
        PhaseFlow {
            coef: *coef,
            phase,
            tau0,
            x0,
            y0,
            trig0: [c0, s0],
            alpha0,
            modal0,
        }
    }

    /// The constants of the solution of `phase` from `x0` (`y0`, `alpha0`, `modal0`; see the
    /// fields), given `(sin, cos)(Omega tau0)`.
    #[inline(always)]
    fn start_constants(
        coef: &Coefficients,
        phase: Phase,
        x0: [f64; 2],
        s0: f64,
        c0: f64,
    ) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let p = &coef.params;
        let [z0, zdot0] = x0;
        let y0 = match phase {
            Phase::Flight => [z0 + p.eta * c0, zdot0 - p.eta * p.omega * s0],
            Phase::Contact if p.gamma == 0.0 => [z0 + 1.0, zdot0],
            Phase::Contact => {
                let xp = coef.particular_trig(s0, c0);
                [z0 - xp[0], zdot0 - xp[1]]
            }
        };
        let (alpha0, modal0) = if phase == Phase::Contact && coef.damping.modal_form() {
            coef.damping.modal_coordinates(y0)
        } else {
            ([0.0; 2], [0.0; 2])
        };
        (y0, alpha0, modal0)
    }

    /// The phase this flow solves.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The initial time `tau0`.
    pub fn tau0(&self) -> f64 {
        self.tau0
    }

    /// The initial state `(z0, z0')`.
    pub fn x0(&self) -> [f64; 2] {
        self.x0
    }

    /// The parameters' constants.
    pub fn coefficients(&self) -> &Coefficients {
        &self.coef
    }

    /// The state `(z, z')` at time `tau` (any `tau`, also before `tau0`; exact at `tau0`).
    pub fn state(&self, tau: f64) -> [f64; 2] {
        let (s, c) = sin_cos(self.coef.params.omega * tau);
        self.state_trig(tau, s, c)
    }

    /// [`PhaseFlow::state`] given `(sin, cos)(Omega tau)`.
    fn state_trig(&self, tau: f64, s: f64, c: f64) -> [f64; 2] {
        self.state_parts(tau, s, c).0
    }

    /// The state at `tau` and, in contact, the norm of its homogeneous part `|x - x_p|`
    /// (infinite where `x_p` does not exist; 0 in flight). Forced inline: it is the body of the
    /// event search's probe ([`PhaseFlow::classic_point`]).
    #[inline(always)]
    fn state_parts(&self, tau: f64, s: f64, c: f64) -> ([f64; 2], f64) {
        self.state_parts_in(self.phase, tau, s, c)
    }

    /// [`PhaseFlow::state_parts`] with `phase`, which is this flow's, passed in: a constant
    /// where the caller has dispatched on it once.
    #[inline(always)]
    fn state_parts_in(&self, phase: Phase, tau: f64, s: f64, c: f64) -> ([f64; 2], f64) {
        debug_assert!(phase == self.phase);
        let p = &self.coef.params;
        if tau == self.tau0 {
            let yh = match phase {
                Phase::Contact if p.gamma > 0.0 => norm(self.y0[0], self.y0[1]),
                _ => 0.0,
            };
            return (self.x0, yh);
        }
        let t = tau - self.tau0;
        match phase {
            Phase::Flight => {
                let u1 = self.y0[0] + t * (self.y0[1] - 0.5 * t);
                let u1d = self.y0[1] - t;
                ([u1 - p.eta * c, u1d + p.eta * p.omega * s], 0.0)
            }
            Phase::Contact if p.gamma == 0.0 => {
                let x = self.undamped_contact(t);
                let yh = if self.coef.denom > 0.0 {
                    let xp = self.coef.particular_trig(s, c);
                    norm(x[0] - xp[0], x[1] - xp[1])
                } else {
                    f64::INFINITY
                };
                (x, yh)
            }
            Phase::Contact => {
                let phi = self.coef.damping.stm(t);
                let [y1, y2] = self.y0;
                let h1 = phi[0][0] * y1 + phi[0][1] * y2;
                let h2 = phi[1][0] * y1 + phi[1][1] * y2;
                let xp = self.coef.particular_trig(s, c);
                ([h1 + xp[0], h2 + xp[1]], norm(h1, h2))
            }
        }
    }

    /// The state at `tau` with the state-transition matrix from `tau0` to `tau`, from one
    /// evaluation of the closed form.
    pub fn state_and_stm(&self, tau: f64) -> ([f64; 2], Mat2) {
        let (x, phi, _) = self.state_stm_trig(tau);
        (x, phi)
    }

    /// The solution of `phase` that starts where this one is at `tau` (for a switch of phase at an
    /// event), with this phase's state-transition matrix from `tau0` to `tau`.
    pub fn switched(&self, phase: Phase, tau: f64) -> (PhaseFlow, Mat2) {
        let (x, phi, [s, c]) = self.state_stm_trig(tau);
        (Self::with_trig(&self.coef, phase, tau, x, s, c), phi)
    }

    /// [`PhaseFlow::switched`] in place: this flow becomes the solution of `phase` from where it
    /// is at `tau`, and the state-transition matrix of the old one from `tau0` to `tau` is
    /// returned. The same numbers, without copying the parameters' constants (a few hundred
    /// bytes) at every restart of the propagator.
    pub(crate) fn switch_in_place(&mut self, phase: Phase, tau: f64) -> Mat2 {
        let (x, phi, [s, c]) = self.state_stm_trig(tau);
        let (y0, alpha0, modal0) = Self::start_constants(&self.coef, phase, x, s, c);
        self.phase = phase;
        self.tau0 = tau;
        self.x0 = x;
        self.y0 = y0;
        self.trig0 = [c, s];
        self.alpha0 = alpha0;
        self.modal0 = modal0;
        phi
    }

    fn state_stm_trig(&self, tau: f64) -> ([f64; 2], Mat2, [f64; 2]) {
        let t = tau - self.tau0;
        let p = &self.coef.params;
        let (s, c) = sin_cos(p.omega * tau);
        match self.phase {
            Phase::Contact if p.gamma > 0.0 && tau != self.tau0 => {
                let phi = self.coef.damping.stm(t);
                let [y1, y2] = self.y0;
                let xp = self.coef.particular_trig(s, c);
                let x = [
                    phi[0][0] * y1 + phi[0][1] * y2 + xp[0],
                    phi[1][0] * y1 + phi[1][1] * y2 + xp[1],
                ];
                (x, phi, [s, c])
            }
            _ => (self.state_trig(tau, s, c), self.stm(tau), [s, c]),
        }
    }

    /// Undamped contact, written to stay exact at and near resonance:
    /// `w = z + 1`, `w'' + w = A cos(Omega (tau0 + t))`,
    /// `w = w0 cos t + w0' sin t + A (cos(theta0) P(t) - sin(theta0) Q(t))` with
    /// `P = (cos Omega t - cos t) / (1 - Omega^2)`, `Q = (sin Omega t - Omega sin t) / (1 - Omega^2)`,
    /// both evaluated through `sinc((1 - Omega) t / 2)`.
    fn undamped_contact(&self, t: f64) -> [f64; 2] {
        let w = self.coef.params.omega;
        let a = self.coef.a_amp;
        let [w0, v0] = self.y0;
        let [c0, s0] = self.trig0;
        let (st, ct) = sin_cos(t);
        let (sh, ch) = sin_cos(0.5 * (1.0 + w) * t);
        let sc = t * sinc(0.5 * (1.0 - w) * t);
        let p = sh * sc / (1.0 + w);
        let q = (st - ch * sc) / (1.0 + w);
        let pd = (st + w * ch * sc) / (1.0 + w);
        let qd = w * p;
        [
            -1.0 + w0 * ct + v0 * st + a * (c0 * p - s0 * q),
            -w0 * st + v0 * ct + a * (c0 * pd - s0 * qd),
        ]
    }

    /// One evaluation of the closed form at `tau`: the kinematics and the norms that the
    /// derivative bounds need.
    #[inline]
    pub fn point(&self, tau: f64) -> Point {
        if self.uses_modal_form() {
            return self.modal_point(tau).point;
        }
        self.classic_point(tau)
    }

    /// [`PhaseFlow::point`] outside the over-damped modal form (flight, or contact with
    /// `gamma < 2`), for the hot path that has checked [`PhaseFlow::uses_modal_form`] once.
    #[inline(always)]
    pub(crate) fn classic_point(&self, tau: f64) -> Point {
        self.classic_point_in(self.phase, tau)
    }

    /// [`PhaseFlow::classic_point`] with `phase`, which must be this flow's, passed in: the event
    /// search dispatches on it once per search, and the probe's branches on it fold away.
    #[inline(always)]
    pub(crate) fn classic_point_in(&self, phase: Phase, tau: f64) -> Point {
        let p = &self.coef.params;
        let (s, c) = if tau == self.tau0 {
            (self.trig0[1], self.trig0[0])
        } else {
            sin_cos(p.omega * tau)
        };
        let ([z, zdot], homogeneous_norm) = self.state_parts_in(phase, tau, s, c);
        let a = self.coef.a_amp;
        let forcing = -1.0 + a * c;
        let forcing_dot = -a * p.omega * s;
        let forcing_ddot = -a * p.omega * p.omega * c;
        match phase {
            Phase::Flight => Point {
                kin: Kinematics {
                    z,
                    zdot,
                    zddot: forcing,
                    zdddot: forcing_dot,
                    zddddot: forcing_ddot,
                },
                homogeneous_norm: 0.0,
            },
            Phase::Contact => {
                let h = z + 2.0 * p.gamma * zdot;
                let zddot = forcing - h;
                let hdot = zdot + 2.0 * p.gamma * zddot;
                let zdddot = forcing_dot - hdot;
                let hddot = zddot + 2.0 * p.gamma * zdddot;
                Point {
                    kin: Kinematics {
                        z,
                        zdot,
                        zddot,
                        zdddot,
                        zddddot: forcing_ddot - hddot,
                    },
                    homogeneous_norm,
                }
            }
        }
    }

    /// Whether this phase is evaluated in the over-damped modal form
    /// ([`PhaseFlow::modal_point`]): contact with `gamma >= 2`.
    #[inline]
    pub fn uses_modal_form(&self) -> bool {
        self.phase == Phase::Contact && self.coef.damping.modal_form()
    }

    /// One evaluation with the switching function: the point, `h = z + 2 gamma z'` and its
    /// first three derivatives, and the bounds on the modal coordinates that
    /// [`DerivativeBound::at_modal`] uses. In the over-damped modal form
    /// ([`PhaseFlow::uses_modal_form`]) everything comes from the modes, without the
    /// cancellation of `z + 2 gamma z'`; elsewhere `h` is formed from the kinematics and the
    /// modal bounds are zero.
    pub fn modal_point(&self, tau: f64) -> ModalPoint {
        if !self.uses_modal_form() {
            let point = self.classic_point(tau);
            let k = point.kin;
            let g2 = 2.0 * self.coef.params.gamma;
            return ModalPoint {
                point,
                h: [
                    k.z + g2 * k.zdot,
                    k.zdot + g2 * k.zddot,
                    k.zddot + g2 * k.zdddot,
                    k.zdddot + g2 * k.zddddot,
                ],
                modal: [0.0; 2],
            };
        }
        let p = &self.coef.params;
        let (s, c) = if tau == self.tau0 {
            (self.trig0[1], self.trig0[0])
        } else {
            sin_cos(p.omega * tau)
        };
        let (x, norm) = self.state_parts(tau, s, c);
        self.overdamped_point(tau, s, c, x, norm)
    }

    /// [`PhaseFlow::point`] of an over-damped contact phase, from the modal form
    /// `x - x_p = sum_i alpha_i(tau) (1, lambda_i)`, `alpha_i(tau) = alpha_i(tau0) exp(lambda_i t)`:
    /// `z^(j) = sum_i alpha_i lambda_i^j + z_p^(j)` and, since `1 + 2 gamma lambda_i =
    /// -(gamma -+ s)^2 = -lambda_i^2`, `h^(j) = -sum_i alpha_i lambda_i^(j+2) + h_p^(j)`. Forming `h`
    /// as `z + 2 gamma z'` instead cancels about `log10(4 gamma^2)` digits in the slow mode, and
    /// the derivatives from the equation of motion amplify that by `2 gamma` per order: for a
    /// stiff leg the search then chased rounding noise.
    #[inline(never)]
    fn overdamped_point(&self, tau: f64, s: f64, c: f64, x: [f64; 2], norm: f64) -> ModalPoint {
        let p = &self.coef.params;
        let [l1, l2] = self.coef.damping.overdamped_rates();
        let t = tau - self.tau0;
        let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
        let (a1, a2) = (self.alpha0[0] * e1, self.alpha0[1] * e2);
        // Modal sums sum_i alpha_i lambda_i^j for j = 0..=6.
        let mut m = [0.0f64; 7];
        let (mut p1, mut p2) = (a1, a2);
        for mj in m.iter_mut() {
            *mj = p1 + p2;
            p1 *= l1;
            p2 *= l2;
        }
        // Particular solution z_p = -1 + pa cos + pb sin and its derivatives.
        let w = p.omega;
        let (pa, pb) = (self.coef.pa, self.coef.pb);
        let cs = pa * c + pb * s;
        let sn = pb * c - pa * s;
        let zp = [
            -1.0 + cs,
            w * sn,
            -w * w * cs,
            -w * w * w * sn,
            w * w * w * w * cs,
        ];
        let zp5 = w.powi(5) * sn;
        let g2 = 2.0 * p.gamma;
        let hp = |j: usize| {
            let next = if j + 1 < 5 { zp[j + 1] } else { zp5 };
            zp[j] + g2 * next
        };
        ModalPoint {
            point: Point {
                kin: Kinematics {
                    z: x[0],
                    zdot: x[1],
                    zddot: m[2] + zp[2],
                    zdddot: m[3] + zp[3],
                    zddddot: m[4] + zp[4],
                },
                homogeneous_norm: norm,
            },
            h: [-m[2] + hp(0), -m[3] + hp(1), -m[4] + hp(2), -m[5] + hp(3)],
            modal: [self.modal0[0] * e1, self.modal0[1] * e2],
        }
    }

    /// The state-transition matrix `d x(tau) / d x(tau0)` of this phase.
    pub fn stm(&self, tau: f64) -> Mat2 {
        let t = tau - self.tau0;
        match self.phase {
            Phase::Contact => self.coef.damping.stm(t),
            Phase::Flight => flight_stm(t),
        }
    }

    /// The constants of a rigorous bound on `|d^k/dtau^k (l . x)|` along this phase
    /// (`1 <= k <= 6` in contact, `k >= 2` in flight); see [`DerivativeBound`].
    pub fn derivative_bound(&self, l: [f64; 2], k: u32) -> DerivativeBound {
        DerivativeBound::new(&self.coef, self.phase, l, k)
    }

    /// The bound on the third derivative of `h` that the event search of this phase uses
    /// (computed once per parameter set, in [`Coefficients`]).
    pub fn event_bound(&self) -> DerivativeBound {
        match self.phase {
            Phase::Contact => self.coef.event_bounds[0],
            Phase::Flight => self.coef.event_bounds[1],
        }
    }
}

fn norm(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// An evaluation of a phase flow at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// `z` and its derivatives.
    pub kin: Kinematics,
    /// Contact: `|x - x_p|`, the norm of the homogeneous part (infinite where `x_p` does not
    /// exist). Flight: 0.
    pub homogeneous_norm: f64,
}

/// An evaluation with the switching function ([`PhaseFlow::modal_point`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalPoint {
    /// The kinematics and the homogeneous norm.
    pub point: Point,
    /// The switching function `h = z + 2 gamma z'` and its first three derivatives.
    pub h: [f64; 4],
    /// Bounds on the magnitudes of the modal coordinates `alpha_i` of `x - x_p` in the
    /// eigenbasis `(1, lambda_i)` (see [`Damping::overdamped_rates`]); zero outside the modal
    /// form.
    pub modal: [f64; 2],
}

impl Point {
    /// The state `(z, z')`.
    pub fn x(&self) -> [f64; 2] {
        [self.kin.z, self.kin.zdot]
    }
}

/// A rigorous bound on `|d^k/dtau^k (l . x)|` from a point onwards.
///
/// Contact: with `y_h = x - x_p`, `(l . x)^(k) = l . M^k y_h + (l . x_p)^(k)`, and `|y_h|` does not
/// increase (`d/dt |y_h|^2 = -4 gamma y_h2^2`), so from a point the bound
/// `|(M^k)^T l| |y_h| + Omega^k sqrt(l0^2 + l1^2 Omega^2) A / sqrt(D)` holds for all later times.
/// Near resonance that is large, so the bound
/// `|(M^k)^T l| (|y| + A dt) + A sum_j |(M^(k-1-j))^T l| Omega^j`, from `y = (z + 1, z')` and
/// `|y|' <= A`, is also formed over the horizon `dt`, and the smaller one used.
///
/// Over-damped contact (`gamma > 1`): the norm bound grows like `(2 gamma)^k` even when only
/// the slow mode is left, which makes a stiff contact phase crawl. In the eigenbasis,
/// `y_h(tau) = sum_i alpha_i(tau) (1, lambda_i)` with `alpha_i(tau) = alpha_i(tau0)
/// exp(lambda_i (tau - tau0))` decaying for both (real, negative) `lambda_i`, so
/// `|(l . y_h)^(k)| <= sum_i |alpha_i| |lambda_i|^k |l0 + l1 lambda_i|` from a point onwards;
/// the smaller of the two bounds is used ([`DerivativeBound::at_modal`], from `gamma = 2`). The
/// fast mode's share decays at rate `gamma + s`, so after a touch-down the search's steps grow
/// geometrically instead of crawling at the fast time scale (the costs measured over the accepted
/// range are in the README).
///
/// Flight: `z'' = -1 + A cos theta`, `z^(k) = A Omega^(k-2) (cos|sin)` for `k >= 3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivativeBound {
    homogeneous: f64,
    particular: f64,
    forcing: f64,
    drift: f64,
    has_particular: bool,
    /// Over-damped contact: `|lambda_i|^k |l0 + l1 lambda_i|`, enlarged by its rounding error;
    /// `None` otherwise.
    modal: Option<[f64; 2]>,
}

impl DerivativeBound {
    /// The bound for `l . x` and order `k` in `phase` under the parameters of `coef`.
    pub fn new(coef: &Coefficients, phase: Phase, l: [f64; 2], k: u32) -> Self {
        let p = &coef.params;
        let a = coef.a_amp;
        let w = p.omega;
        match phase {
            Phase::Flight => {
                debug_assert!(k >= 2);
                let bz = |k: u32| {
                    if k <= 2 {
                        1.0 + a
                    } else {
                        a * w.powi(k as i32 - 2)
                    }
                };
                DerivativeBound {
                    homogeneous: 0.0,
                    particular: l[0].abs() * bz(k) + l[1].abs() * bz(k + 1),
                    // No growth bound in flight: the particular term is the whole bound.
                    forcing: f64::INFINITY,
                    drift: 0.0,
                    has_particular: true,
                    modal: None,
                }
            }
            Phase::Contact => {
                debug_assert!((1..=6).contains(&k));
                let k = k as usize;
                // |(M^j)^T l| for j = 0..=k, with M^T (l0, l1) = (-l1, l0 - 2 gamma l1).
                let mut norms = [0.0f64; 7];
                let mut v = l;
                norms[0] = norm(v[0], v[1]);
                for n in norms.iter_mut().take(k + 1).skip(1) {
                    v = [-v[1], v[0] - 2.0 * p.gamma * v[1]];
                    *n = norm(v[0], v[1]);
                }
                let forcing: f64 = (0..k).map(|j| norms[k - 1 - j] * w.powi(j as i32)).sum();
                let has_particular = coef.denom > 0.0;
                // Only in the modal form, where `PhaseFlow::modal_point` gives the modal
                // coordinates.
                let modal = coef.damping.modal_form().then(|| {
                    coef.damping.overdamped_rates().map(|lam| {
                        let dot = (l[0] + l[1] * lam).abs()
                            + 4.0 * f64::EPSILON * (l[0].abs() + (l[1] * lam).abs());
                        dot * lam.abs().powi(k as i32) * (1.0 + 16.0 * f64::EPSILON)
                    })
                });
                DerivativeBound {
                    homogeneous: norms[k],
                    particular: if has_particular {
                        coef.particular_amplitude() * w.powi(k as i32) * norm(l[0], l[1] * w)
                    } else {
                        f64::INFINITY
                    },
                    forcing: a * forcing,
                    drift: norms[k] * a,
                    has_particular,
                    modal,
                }
            }
        }
    }

    /// [`DerivativeBound::at`] from a [`ModalPoint`], with the modal bound where it is smaller
    /// (over-damped contact, `gamma >= 2`).
    #[inline]
    pub fn at_modal(&self, p: &ModalPoint, dt: f64) -> f64 {
        let bound = self.at(&p.point, dt);
        match self.modal {
            Some([w1, w2]) => bound.min(w1 * p.modal[0] + w2 * p.modal[1] + self.particular),
            None => bound,
        }
    }

    /// The bound over `[tau, tau + dt]` from the point `p` at `tau`.
    #[inline]
    pub fn at(&self, p: &Point, dt: f64) -> f64 {
        let growth = || {
            let offset = norm(p.kin.z + 1.0, p.kin.zdot);
            self.homogeneous * offset + self.drift * dt.max(0.0) + self.forcing
        };
        if !self.has_particular {
            return growth();
        }
        let bound = self.homogeneous * p.homogeneous_norm + self.particular;
        // The growth bound can only win near resonance, where the particular solution is large
        // against the forcing; elsewhere it is not formed (either bound is rigorous).
        if self.particular > 8.0 * self.forcing {
            bound.min(growth())
        } else {
            bound
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_closed_form_matches_direct_formula_off_resonance() {
        // Direct (non-sinc) formula for gamma = 0, Omega = 0.5: w = w0 cos t + v0 sin t
        // + A [cos(W tau) - cos(W tau0) cos t + W sin(W tau0) sin t] / (1 - W^2).
        let p = Params::new(0.0, 0.5, 1.3).unwrap();
        let coef = Coefficients::new(p);
        let (tau0, z0, v0) = (0.7, -0.4, 0.3);
        let fl = PhaseFlow::new(&coef, Phase::Contact, tau0, z0, v0);
        let a = coef.a_amp;
        for &t in &[0.1, 1.0, 3.0, 10.0] {
            let tau = tau0 + t;
            let w = 0.5f64;
            let direct = -1.0
                + (z0 + 1.0) * t.cos()
                + v0 * t.sin()
                + a * ((w * tau).cos() - (w * tau0).cos() * t.cos()
                    + w * (w * tau0).sin() * t.sin())
                    / (1.0 - w * w);
            assert!((fl.state(tau)[0] - direct).abs() < 1e-13);
        }
    }
}
