//! Boundary crises from escape-time statistics, and the hysteresis interval they bound.
//!
//! Past a boundary crisis at `p = p_c` a chaotic attractor becomes a chaotic saddle: a trajectory
//! started on it stays near it for a random time and then escapes. The escape is a Poisson
//! process (the saddle is mixing), so escape times are exponential (geometric for a map) with a
//! mean that diverges as the crisis is approached (Grebogi, Ott & Yorke 1983, 1986):
//!
//! ```text
//! P(T > n) = (1 - q)^n,      <T> = 1/q = tau_esc,      tau_esc ~ C (p - p_c)^(-kappa)
//! ```
//!
//! This module has a generic statistical core and its application to the jumping model:
//!
//! - [`escape_time`] / [`escape_statistics`]: first passage of any map (a closure stepping a state
//!   by one iterate and a predicate "escaped") from many starts, censored at a cap;
//! - [`EscapeStats`]: the censored maximum-likelihood estimate of the mean escape time
//!   (`sum of observed times, censored ones at the cap, / number of escapes`) and its error;
//! - [`fit_power_law`]: the weighted least-squares fit of `ln tau = ln C - kappa ln(p - p_c)`,
//!   profiled over `p_c`, with standard errors from the covariance of the full 3-parameter
//!   problem and a profile interval for `p_c`;
//! - [`locate_explosion`]: the explosion of the chaotic attractor of the jumping model near
//!   `eta = 2.41` (`Omega = 0.9`, `gamma = 0.1`): escape times of the small attractor above it,
//!   the power-law fit for `eta_c`, and a downward sweep on the large attractor for the lower end
//!   of its existence (the hysteresis interval).
//!
//! Measured with [`CrisisConfig::standard`] (`cargo run --release -p saltus --example crisis`,
//! 22 s on the idle machine, timed): escapes from the small attractor start between 2.4104550
//! (no escape of 40 starts in 5e4 periods: where escapes become detectable at that budget, the
//! crisis being at or below the upper end) and 2.4104575 (escapes); the mean escape time rises from about 200 periods at
//! 2.4115 to 3.3e4 at 2.41046, but not monotonically (2.7e3 at 2.41049, 5.2e3 at 2.4106; a
//! period-180 window at 2.41048 captures most trajectories), so the power law fits only with
//! `chi2/dof ~ 100` (`eta_c = 2.410457 +- 0.000006`, `kappa = 0.64 +- 0.23`). Continued down from
//! 2.45, the large attractor lasts down to `eta` in `[2.4066, 2.4068]`: below the crisis it is a
//! period-doubling cascade of a large P6 orbit (P6 from 2.4084 down, P12 at 2.4094, P24 at
//! 2.4096, P42 at 2.4100, aperiodic at 2.4102), which ends before the crisis (at 2.4104 every
//! start falls onto the small attractor).
//!
//! Everything is deterministic: starts are given (or taken from a deterministic orbit), the
//! parallel loops collect their results in input order, and no sum depends on the thread count.

use crate::analysis::classify::periodicity;
use crate::engine::propagate::{HybridObserver, Propagator};
use crate::engine::system::{Contact, Extremes, Hybrid, ModeFlow, StateVec};
use crate::engine::watch::Watch;
use crate::error::{Error, Result, check};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

// ---------------------------------------------------------------------------------------------
// Escape times of a map
// ---------------------------------------------------------------------------------------------

/// The first escape time of one trajectory: the smallest `n` in `1..=cap` with
/// `escaped(x_n)`, where `x_n = step^n(x_0)`; `None` if there is none (the time is censored at
/// `cap`). The start `x_0` itself is not tested.
pub fn escape_time<S>(
    mut state: S,
    step: impl Fn(&mut S),
    escaped: impl Fn(&S) -> bool,
    cap: u64,
) -> Option<u64> {
    for n in 1..=cap {
        step(&mut state);
        if escaped(&state) {
            return Some(n);
        }
    }
    None
}

/// The escape times ([`escape_time`]) of trajectories from each of `starts`, in the order of
/// `starts`, computed in parallel (each trajectory is independent, so the result does not depend
/// on the number of threads).
pub fn escape_times<S: Send>(
    starts: Vec<S>,
    step: impl Fn(&mut S) + Sync,
    escaped: impl Fn(&S) -> bool + Sync,
    cap: u64,
) -> Vec<Option<u64>> {
    starts
        .into_par_iter()
        .map(|s| escape_time(s, &step, &escaped, cap))
        .collect()
}

/// [`escape_times`] summarised by [`EscapeStats::from_outcomes`].
pub fn escape_statistics<S: Send>(
    starts: Vec<S>,
    step: impl Fn(&mut S) + Sync,
    escaped: impl Fn(&S) -> bool + Sync,
    cap: u64,
) -> EscapeStats {
    EscapeStats::from_outcomes(&escape_times(starts, step, escaped, cap), cap as f64)
}

/// Censored escape-time statistics of a sample.
///
/// With `d` observed escape times `t_i` and `c` trajectories censored at the cap `t_max`, the
/// likelihood of an exponential law of mean `tau` is
/// `L = prod_i (e^(-t_i/tau) / tau) * (e^(-t_max/tau))^c`, maximal at
///
/// ```text
/// tau_hat = E / d,     E = sum_i t_i + c t_max      (the exposure: total time observed)
/// ```
///
/// and the same estimator is the exact maximum-likelihood one for a geometric law
/// `P(T = n) = (1 - q)^(n-1) q` (`tau = 1/q`). The Fisher information gives
/// `se(tau_hat) = tau_hat / sqrt(d)`; `ln tau_hat` has the standard error `1 / sqrt(d)`, free
/// of `tau`, which is what the power-law fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EscapeStats {
    /// Trajectories, `d + c`.
    pub trajectories: usize,
    /// Observed escapes `d`.
    pub escapes: usize,
    /// Censored trajectories `c` (no escape up to the cap).
    pub censored: usize,
    /// The cap `t_max`.
    pub cap: f64,
    /// The exposure `E = sum_i t_i + c t_max`.
    pub exposure: f64,
    /// `tau_hat = E / d` (infinite if `d = 0`).
    pub mean: f64,
    /// `se(tau_hat) = tau_hat / sqrt(d)` (infinite if `d = 0`).
    pub stderr: f64,
    /// The largest observed escape time (0 if none).
    pub max_observed: f64,
}

impl EscapeStats {
    /// Statistics of observed times `observed` and `censored` trajectories censored at `cap`
    /// (see the type's documentation for the estimator).
    pub fn from_censored(observed: &[f64], censored: usize, cap: f64) -> EscapeStats {
        let d = observed.len();
        let exposure = observed.iter().sum::<f64>() + censored as f64 * cap;
        let (mean, stderr) = if d == 0 {
            (f64::INFINITY, f64::INFINITY)
        } else {
            let m = exposure / d as f64;
            (m, m / (d as f64).sqrt())
        };
        EscapeStats {
            trajectories: d + censored,
            escapes: d,
            censored,
            cap,
            exposure,
            mean,
            stderr,
            max_observed: observed.iter().copied().fold(0.0, f64::max),
        }
    }

    /// Statistics of outcomes of [`escape_time`] (`None` is censored at `cap`).
    pub fn from_outcomes(outcomes: &[Option<u64>], cap: f64) -> EscapeStats {
        let observed: Vec<f64> = outcomes.iter().flatten().map(|&t| t as f64).collect();
        EscapeStats::from_censored(&observed, outcomes.len() - observed.len(), cap)
    }

    /// `ln tau_hat` corrected for its bias to first order, `ln tau_hat + 1/(2 d)`: for `d`
    /// uncensored exponential times `E[ln tau_hat] = ln tau + psi(d) - ln d`, and
    /// `psi(d) - ln d = -1/(2d) + O(1/d^2)`.
    pub fn ln_mean(&self) -> f64 {
        self.mean.ln() + 0.5 / self.escapes as f64
    }

    /// Standard error of `ln tau_hat`, `1 / sqrt(d)`.
    pub fn ln_stderr(&self) -> f64 {
        1.0 / (self.escapes as f64).sqrt()
    }
}

// ---------------------------------------------------------------------------------------------
// Power-law fit
// ---------------------------------------------------------------------------------------------

/// One point of a scaling law: the parameter `p` and `y = ln tau` with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScalingPoint {
    /// The parameter value.
    pub p: f64,
    /// `y = ln tau`.
    pub ln_tau: f64,
    /// Standard error `sigma` of `y`.
    pub sigma: f64,
}

impl ScalingPoint {
    /// The point of escape statistics at `p`: `y = ln tau_hat + 1/(2d)`, `sigma = 1/sqrt(d)`
    /// ([`EscapeStats::ln_mean`], [`EscapeStats::ln_stderr`]).
    pub fn from_stats(p: f64, stats: &EscapeStats) -> ScalingPoint {
        ScalingPoint {
            p,
            ln_tau: stats.ln_mean(),
            sigma: stats.ln_stderr(),
        }
    }
}

/// The fit of `tau = C (p - p_c)^(-kappa)` by [`fit_power_law`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLawFit {
    /// The critical value `p_c` (below every fitted `p`).
    pub p_c: f64,
    /// Standard error of `p_c` (from the covariance, see [`fit_power_law`]).
    pub p_c_se: f64,
    /// The profile interval of `p_c`: where `chi2(p_c) <= chi2_min + s` (`s` the scale factor),
    /// within the searched range (`-inf` or `p_min` where it reaches an end of it).
    pub p_c_interval: [f64; 2],
    /// The exponent `kappa`.
    pub kappa: f64,
    /// Standard error of `kappa`.
    pub kappa_se: f64,
    /// The prefactor `C`.
    pub c: f64,
    /// Standard error of `C` (`C se(ln C)`).
    pub c_se: f64,
    /// `chi2 = sum_i ((y_i - ln C + kappa ln(p_i - p_c)) / sigma_i)^2` at the minimum.
    pub chi2: f64,
    /// Degrees of freedom, `points - 3`.
    pub dof: usize,
    /// The factor `s = max(1, chi2/dof)` by which the covariance was scaled.
    pub scale: f64,
}

/// Weighted linear fit of `y = a + b x` (weights `1/sigma^2`) for fixed `p_c`; returns
/// `(a, b, chi2)`.
fn linear_fit(points: &[ScalingPoint], p_c: f64) -> (f64, f64, f64) {
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for q in points {
        let w = 1.0 / (q.sigma * q.sigma);
        let x = (q.p - p_c).ln();
        s += w;
        sx += w * x;
        sy += w * q.ln_tau;
        sxx += w * x * x;
        sxy += w * x * q.ln_tau;
    }
    let delta = s * sxx - sx * sx;
    let b = (s * sxy - sx * sy) / delta;
    let a = (sy - b * sx) / s;
    let chi2 = points
        .iter()
        .map(|q| ((q.ln_tau - a - b * (q.p - p_c).ln()) / q.sigma).powi(2))
        .sum();
    (a, b, chi2)
}

/// Inverse of a symmetric 3x3 matrix by cofactors (`None` if singular).
fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if !det.is_finite() || det == 0.0 {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for (i, row) in inv.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = c(j, i) / det;
        }
    }
    Some(inv)
}

/// Golden-section minimisation of `f` on `[a, b]` (to a relative width `1e-12` of the bracket).
fn golden(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs())) {
            break;
        }
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        }
    }
    0.5 * (a + b)
}

/// Fits `tau = C (p - p_c)^(-kappa)`, that is `y_i = ln C - kappa ln(p_i - p_c)`, to `points` by
/// weighted least squares (weights `1/sigma_i^2`).
///
/// For each candidate `p_c` the fit is linear in `(ln C, kappa)` and solved in closed form; the
/// profile `chi2(p_c)` is minimised over `u = ln(p_min - p_c)` on a grid spanning
/// `p_min - p_c` from `1e-6` to `1e3` times the range of the `p_i`, refined by golden section.
/// The covariance of `theta = (ln C, kappa, p_c)` is `s (J^T W J)^(-1)`, with the Jacobian rows
/// `J_i = (1, -ln(p_i - p_c), kappa / (p_i - p_c))` and `s = max(1, chi2/dof)` (the errors are
/// inflated when the scatter exceeds the stated errors). The profile interval of `p_c` is where
/// `chi2(p_c) <= chi2_min + s`, found by bisection.
///
/// Needs at least 4 points with distinct `p`, finite `y` and `sigma > 0`; fails if the profile
/// has no interior minimum (the data do not determine `p_c`).
pub fn fit_power_law(points: &[ScalingPoint]) -> Result<PowerLawFit> {
    if points.len() < 4 {
        return Err(Error::InvalidParameter {
            name: "points",
            value: points.len() as f64,
            requirement: "a 3-parameter fit with an error needs at least 4 points",
        });
    }
    for q in points {
        check("p", q.p, |_| true, "")?;
        check("ln tau", q.ln_tau, |_| true, "")?;
        check("sigma", q.sigma, |s| s > 0.0, "must be > 0")?;
    }
    let p_min = points.iter().map(|q| q.p).fold(f64::INFINITY, f64::min);
    let p_max = points.iter().map(|q| q.p).fold(f64::NEG_INFINITY, f64::max);
    let span = p_max - p_min;
    if span <= 0.0 {
        return Err(Error::InvalidParameter {
            name: "p",
            value: p_max,
            requirement: "the points need distinct parameter values",
        });
    }
    let p_c_of = |u: f64| p_min - u.exp();
    let profile = |u: f64| {
        let chi2 = linear_fit(points, p_c_of(u)).2;
        if chi2.is_finite() {
            chi2
        } else {
            f64::INFINITY
        }
    };
    let (u_lo, u_hi) = ((span * 1e-6).ln(), (span * 1e3).ln());
    const GRID: usize = 400;
    let grid: Vec<f64> = (0..=GRID)
        .map(|k| u_lo + (u_hi - u_lo) * k as f64 / GRID as f64)
        .collect();
    let values: Vec<f64> = grid.iter().map(|&u| profile(u)).collect();
    let k_best = (0..=GRID)
        .min_by(|&i, &j| values[i].total_cmp(&values[j]))
        .expect("grid is not empty");
    if k_best == 0 || k_best == GRID {
        return Err(Error::InvalidParameter {
            name: "p_c",
            value: p_c_of(grid[k_best]),
            requirement: "the chi2 profile has no interior minimum: the data do not fix p_c",
        });
    }
    let u_best = golden(profile, grid[k_best - 1], grid[k_best + 1]);
    let p_c = p_c_of(u_best);
    let (a, b, chi2) = linear_fit(points, p_c);
    let kappa = -b;
    let dof = points.len() - 3;
    let scale = (chi2 / dof as f64).max(1.0);
    // Gauss-Newton normal matrix J^T W J at the optimum.
    let mut n = [[0.0; 3]; 3];
    for q in points {
        let w = 1.0 / (q.sigma * q.sigma);
        let d = q.p - p_c;
        let j = [1.0, -d.ln(), kappa / d];
        for r in 0..3 {
            for c in 0..3 {
                n[r][c] += w * j[r] * j[c];
            }
        }
    }
    let cov = inverse3(&n).ok_or(Error::InvalidParameter {
        name: "points",
        value: points.len() as f64,
        requirement: "the fit's normal matrix is singular",
    })?;
    let se = |i: usize| (scale * cov[i][i]).max(0.0).sqrt();
    // Profile interval: chi2(u) = chi2 + scale on each side of u_best (u grows as p_c falls).
    let level = chi2 + scale;
    let cross = |mut inside: f64, mut outside: f64| {
        for _ in 0..200 {
            let mid = 0.5 * (inside + outside);
            if profile(mid) <= level {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        0.5 * (inside + outside)
    };
    // Smaller u: p_c closer to p_min (bounded by p_min itself).
    let upper = if profile(u_lo) > level {
        p_c_of(cross(u_best, u_lo))
    } else {
        p_min
    };
    let lower = if profile(u_hi) > level {
        p_c_of(cross(u_best, u_hi))
    } else {
        f64::NEG_INFINITY
    };
    let c = a.exp();
    Ok(PowerLawFit {
        p_c,
        p_c_se: se(2),
        p_c_interval: [lower, upper],
        kappa,
        kappa_se: se(1),
        c,
        c_se: c * se(0),
        chi2,
        dof,
        scale,
    })
}

/// The fit of `tau = C (p - p_c)^(-kappa)` with `p_c` given, by [`fit_power_law_at`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FixedCriticalFit {
    /// The given `p_c`.
    pub p_c: f64,
    /// The exponent `kappa`.
    pub kappa: f64,
    /// Standard error of `kappa`.
    pub kappa_se: f64,
    /// The prefactor `C`.
    pub c: f64,
    /// Standard error of `C`.
    pub c_se: f64,
    /// `chi2` of the fit.
    pub chi2: f64,
    /// Degrees of freedom, `points - 2`.
    pub dof: usize,
    /// The factor `s = max(1, chi2/dof)` by which the covariance was scaled.
    pub scale: f64,
}

/// Fits `y_i = ln C - kappa ln(p_i - p_c)` with `p_c` given (for instance from a direct bracket
/// of the crisis) by weighted linear least squares: with `x_i = ln(p_i - p_c)`, weights
/// `w_i = 1/sigma_i^2`, `S = sum w`, `Sx = sum w x`, `Sxx = sum w x^2`,
/// `Delta = S Sxx - Sx^2`, the slope `-kappa` has variance `s S / Delta` and the intercept
/// `ln C` variance `s Sxx / Delta`, `s = max(1, chi2/dof)`. Needs 3 points above `p_c`.
pub fn fit_power_law_at(points: &[ScalingPoint], p_c: f64) -> Result<FixedCriticalFit> {
    check("p_c", p_c, |_| true, "")?;
    if points.len() < 3 {
        return Err(Error::InvalidParameter {
            name: "points",
            value: points.len() as f64,
            requirement: "a 2-parameter fit with an error needs at least 3 points",
        });
    }
    for q in points {
        check("p", q.p, |p| p > p_c, "every point must lie above p_c")?;
        check("ln tau", q.ln_tau, |_| true, "")?;
        check("sigma", q.sigma, |s| s > 0.0, "must be > 0")?;
    }
    let (a, b, chi2) = linear_fit(points, p_c);
    let (mut sw, mut sx, mut sxx) = (0.0, 0.0, 0.0);
    for q in points {
        let w = 1.0 / (q.sigma * q.sigma);
        let x = (q.p - p_c).ln();
        sw += w;
        sx += w * x;
        sxx += w * x * x;
    }
    let delta = sw * sxx - sx * sx;
    let dof = points.len() - 2;
    let scale = (chi2 / dof as f64).max(1.0);
    let c = a.exp();
    Ok(FixedCriticalFit {
        p_c,
        kappa: -b,
        kappa_se: (scale * sw / delta).sqrt(),
        c,
        c_se: c * (scale * sxx / delta).sqrt(),
        chi2,
        dof,
        scale,
    })
}

// ---------------------------------------------------------------------------------------------
// Any model: the jump apex once per period
// ---------------------------------------------------------------------------------------------

/// A trajectory of a model sampled once per forcing period: the propagator, the number `n` of
/// periods done (it stands at `tau = tau_0 + n T`) and the jump apex of the last period: the
/// largest `z_k` of any surface in flight (`-inf` if no surface flew), exact where the model's
/// [`Hybrid::segment_extremes`] are.
#[derive(Clone)]
pub struct PeriodWalker<S: Hybrid> {
    sys: S,
    prop: Propagator<S>,
    tau0: f64,
    period: f64,
    n: u64,
    extremes: Vec<Extremes>,
    /// `max z_k` in flight over the last period.
    pub apex: f64,
}

/// The largest `z_k` in flight over the segments it sees.
struct FlightApex<'a, S: Hybrid> {
    sys: &'a S,
    extremes: &'a mut [Extremes],
    apex: f64,
}

impl<S: Hybrid> HybridObserver<S::Flow> for FlightApex<'_, S> {
    fn segment(&mut self, flow: &S::Flow, a: f64, b: f64) {
        let contact = flow.contact();
        if b > a && contact.len() < self.sys.surfaces() {
            self.sys.segment_extremes(flow, a, b, self.extremes);
            for (k, e) in self.extremes.iter().enumerate() {
                if !contact.contains(k) {
                    self.apex = self.apex.max(e.z_max);
                }
            }
        }
    }
}

impl<S: Hybrid> PeriodWalker<S> {
    /// Starts at `x` at `tau` on `sys`, which needs a common period.
    pub fn new(sys: S, tau: f64, x: &[f64]) -> Result<PeriodWalker<S>> {
        let period = crate::analysis::section::period_of(&sys, "a boundary crisis")?;
        Ok(PeriodWalker {
            prop: Propagator::new(sys.clone(), tau, x)?,
            extremes: vec![Extremes::EMPTY; sys.surfaces()],
            sys,
            tau0: tau,
            period,
            n: 0,
            apex: f64::NEG_INFINITY,
        })
    }

    /// Advances one forcing period, `tau -> tau_0 + (n + 1) T`, and records its jump apex.
    pub fn step(&mut self) {
        self.n += 1;
        let mut apex = FlightApex {
            sys: &self.sys,
            extremes: &mut self.extremes,
            apex: f64::NEG_INFINITY,
        };
        let tau = self.tau0 + self.n as f64 * self.period;
        // A failure (a mode the model cannot solve) ends the walk where it is: no apex.
        if self.prop.advance(tau, &mut apex, None).is_err() {
            self.apex = f64::NAN;
            return;
        }
        self.apex = apex.apex;
    }

    /// The state now (a point of the stroboscopic section) and its time.
    pub fn state(&self) -> (f64, &[f64]) {
        (self.prop.tau(), self.prop.x())
    }

    /// The state now as a start at `tau = 0` (the forcing phase of a section point is 0).
    pub fn section_point(&self) -> StateVec {
        StateVec::from_slice(self.prop.x())
    }
}

/// Tolerance of the periodicity test of the downward sweep's windows.
pub const PERIOD_TOLERANCE: f64 = 1e-6;

/// What [`locate_explosion`] computes. All lengths are in forcing periods.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrisisConfig {
    /// The parameter the crisis is located in (by name: [`Hybrid::with`]), `eta` for the
    /// paper's model.
    pub param: String,
    /// The small attractor is reached from rest at this value (below the crisis)...
    pub rest: f64,
    /// ...and continued up in steps of at most `approach_step` (`transient` periods at each) to
    /// `small`, where it is sampled (below the crisis, closer to it).
    pub small: f64,
    /// Largest step of the continuation from `rest` to `small`.
    pub approach_step: f64,
    /// Where the large attractor is sampled (above the crisis), from rest.
    pub large: f64,
    /// Periods discarded at `small` and at `large` before sampling.
    pub transient: u64,
    /// Periods of each sampling orbit (the attractors' apex ranges come from them).
    pub orbit: u64,
    /// Fraction `phi` placing the escape threshold between the attractors' largest jump apexes:
    /// `z_esc = z_small + phi (z_large - z_small)`.
    pub threshold_fraction: f64,
    /// Trajectories per escape value.
    pub starts: usize,
    /// Periods between two starts taken from the small attractor's orbit.
    pub stride: u64,
    /// The values of the escape statistics (above the crisis).
    pub escape_values: Vec<f64>,
    /// Cap of the escape times.
    pub cap: u64,
    /// A value is fitted only if at least this fraction of its trajectories escaped.
    pub min_escaped_fraction: f64,
    /// The downward sweep on the large attractor: step in the parameter.
    pub sweep_step: f64,
    /// Periods at each value of the sweep.
    pub sweep_window: u64,
    /// The sweep stops at this value if it has not fallen onto the small attractor.
    pub sweep_floor: f64,
    /// Starts tried at each value of the sweep before it counts as fallen: points of the
    /// previous value's window, spread over its second half.
    pub sweep_candidates: usize,
    /// After a fall the sweep goes on from the last large value's points for up to this many
    /// further values (a periodic window of the small region may catch the sweep above the
    /// large attractor's end); it stops after this many consecutive falls.
    pub sweep_patience: usize,
    /// The onset of escapes is bisected between the largest value that holds (no escape) and
    /// the smallest that leaks (at least one escape), this many times...
    pub onset_bisections: u32,
    /// ...with this many of the starts...
    pub onset_starts: usize,
    /// ...and this cap.
    pub onset_cap: u64,
}

impl CrisisConfig {
    /// The default configuration (22.4 s on the idle 2-core machine, timed once). Its escape values avoid 2.41048,
    /// where a period-180 window captures most trajectories before they escape.
    pub fn standard() -> CrisisConfig {
        CrisisConfig {
            param: "eta".into(),
            rest: 2.40,
            small: 2.4103,
            approach_step: 5e-4,
            large: 2.45,
            transient: 5_000,
            orbit: 20_000,
            threshold_fraction: 0.25,
            starts: 200,
            stride: 50,
            escape_values: vec![
                2.41046, 2.41047, 2.41049, 2.4105, 2.4106, 2.4107, 2.4108, 2.4110, 2.4112,
            ],
            cap: 100_000,
            min_escaped_fraction: 0.9,
            sweep_step: 2e-4,
            sweep_window: 3_000,
            sweep_floor: 2.30,
            sweep_candidates: 16,
            sweep_patience: 30,
            onset_bisections: 6,
            onset_starts: 40,
            onset_cap: 50_000,
        }
    }

    /// A small configuration for tests (seconds).
    pub fn quick() -> CrisisConfig {
        CrisisConfig {
            transient: 2_000,
            orbit: 4_000,
            starts: 40,
            stride: 50,
            escape_values: vec![2.4106, 2.4108, 2.411, 2.4115, 2.412, 2.413],
            cap: 20_000,
            sweep_step: 1e-3,
            sweep_window: 2_000,
            sweep_patience: 5,
            onset_bisections: 2,
            onset_starts: 20,
            onset_cap: 5_000,
            ..CrisisConfig::standard()
        }
    }

    fn validate<S: Hybrid>(&self, base: &S) -> Result<()> {
        for &v in [self.rest, self.small, self.large]
            .iter()
            .chain(&self.escape_values)
        {
            base.with(&self.param, v)?;
        }
        check(
            "threshold fraction",
            self.threshold_fraction,
            |f| f > 0.0 && f < 1.0,
            "must lie in (0, 1)",
        )?;
        check(
            "min escaped fraction",
            self.min_escaped_fraction,
            |f| f > 0.0 && f <= 1.0,
            "must lie in (0, 1]",
        )?;
        check(
            "approach step",
            self.approach_step,
            |s| s > 0.0,
            "must be > 0",
        )?;
        check(
            "small",
            self.small,
            |e| e >= self.rest,
            "must not be below rest",
        )?;
        check("sweep step", self.sweep_step, |s| s > 0.0, "must be > 0")?;
        check(
            "sweep floor",
            self.sweep_floor,
            |f| f < self.large,
            "must be below large",
        )?;
        for (what, v) in [
            ("orbit", self.orbit),
            ("stride", self.stride),
            ("cap", self.cap),
            ("sweep window", self.sweep_window),
        ] {
            if v == 0 {
                return Err(Error::Zero { what });
            }
        }
        for (what, v) in [
            ("starts", self.starts as u64),
            ("onset starts", self.onset_starts as u64),
            ("onset cap", self.onset_cap),
        ] {
            if v == 0 {
                return Err(Error::Zero { what });
            }
        }
        if self.starts as u64 * self.stride > self.orbit {
            return Err(Error::InvalidParameter {
                name: "starts",
                value: self.starts as f64,
                requirement: "starts x stride must not exceed the orbit's length",
            });
        }
        Ok(())
    }
}

/// Escape statistics at one value of the parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EscapePoint {
    /// The parameter's value.
    pub value: f64,
    /// The statistics.
    pub stats: EscapeStats,
    /// Whether it entered the fit (enough escapes).
    pub fitted: bool,
}

/// One value of the downward sweep on the large attractor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepStep {
    /// The parameter's value.
    pub value: f64,
    /// Largest jump apex over the second half of the window.
    pub apex_max: f64,
    /// Whether the second half of the window stayed below the escape threshold (on the small
    /// attractor) for every candidate start.
    pub small: bool,
    /// Candidate starts tried (the large attractor's points of the previous value).
    pub tried: usize,
    /// Periodicity of the section points of the second half of the window of the start that
    /// stayed large ([`periodicity`] with tolerance [`PERIOD_TOLERANCE`]; 0 for none up to 64,
    /// and on a fall).
    pub period: usize,
}

/// What [`locate_explosion`] found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrisisReport {
    /// The configuration.
    pub config: CrisisConfig,
    /// Largest jump apex on the small attractor's orbit at `small`.
    pub z_small: f64,
    /// Largest jump apex on the large attractor's orbit at `large`.
    pub z_large: f64,
    /// The escape threshold `z_esc`.
    pub threshold: f64,
    /// The escape statistics at each value.
    pub escapes: Vec<EscapePoint>,
    /// The power-law fit of the mean escape time (of the points with `fitted`); `None` if it
    /// fails (fewer than 4 such points, or a profile without an interior minimum).
    pub fit: Option<PowerLawFit>,
    /// Where escapes stop: `[largest value below every fitted value that was not fitted (too
    /// few escapes within the cap), smallest fitted value]`, if both exist.
    pub onset: Option<[f64; 2]>,
    /// The bisected onset of escapes `[holds, leaks]` (step 5), if `small` holds and the
    /// lowest fitted value leaks.
    pub crisis: Option<[f64; 2]>,
    /// The power law fitted with `p_c` at the middle of `crisis` (`None` without a bracket or
    /// with fewer than 3 fitted points).
    pub fixed_fit: Option<FixedCriticalFit>,
    /// The downward sweep, in its order.
    pub sweep: Vec<SweepStep>,
    /// The lower end of the large attractor: `[first value on the small attractor, last
    /// value on the large one]` of the sweep (`None` if it did not fall before `sweep_floor`).
    pub lower_end: Option<[f64; 2]>,
    /// Values of the sweep above `lower_end` where every start fell (windows of the small
    /// region, or gaps in the large attractor's existence), in the sweep's order.
    pub interruptions: Vec<f64>,
}

/// The largest jump apex over `periods` periods of `walker` (advanced in place), checking
/// `watch` before every period.
fn orbit_apex<S: Hybrid>(
    walker: &mut PeriodWalker<S>,
    periods: u64,
    mut each: impl FnMut(&PeriodWalker<S>),
    watch: &dyn Watch,
) -> Result<f64> {
    let mut z = f64::NEG_INFINITY;
    for _ in 0..periods {
        watch.check()?;
        walker.step();
        z = z.max(walker.apex);
        each(walker);
    }
    Ok(z)
}

/// `periods` periods of `walker`, checking `watch` before every one.
fn walk<S: Hybrid>(walker: &mut PeriodWalker<S>, periods: u64, watch: &dyn Watch) -> Result<()> {
    for _ in 0..periods {
        watch.check()?;
        walker.step();
    }
    Ok(())
}

/// `sys` with the crisis parameter at `value` (validated by [`CrisisConfig::validate`] for
/// every value the analysis uses).
fn at<S: Hybrid>(sys: &S, config: &CrisisConfig, value: f64) -> Result<S> {
    sys.with(&config.param, value)
}

/// Step 1 of [`locate_explosion`] for the small attractor: from `sys`'s rest state at `rest`,
/// `transient` periods, continued up to `small` in steps of at most `approach_step`
/// (`transient` periods each), then an orbit of `orbit` periods there. Returns its largest jump
/// apex and `starts` section points (at `tau = 0`), one every `stride` periods of the orbit.
/// `watch` is checked before every period.
pub fn small_attractor_starts<S: Hybrid>(
    sys: &S,
    config: &CrisisConfig,
    watch: &dyn Watch,
) -> Result<(f64, Vec<StateVec>)> {
    let first = at(sys, config, config.rest)?;
    let mut w = PeriodWalker::new(first.clone(), 0.0, &first.rest_state())?;
    walk(&mut w, config.transient, watch)?;
    let span = config.small - config.rest;
    let steps = (span / config.approach_step).ceil() as u64;
    for k in 1..=steps {
        let value = config.rest + span * k as f64 / steps as f64;
        w = PeriodWalker::new(at(sys, config, value)?, 0.0, &w.section_point())?;
        walk(&mut w, config.transient, watch)?;
    }
    let mut starts = Vec::with_capacity(config.starts);
    let mut k = 0u64;
    let z = orbit_apex(
        &mut w,
        config.orbit,
        |w| {
            k += 1;
            if k % config.stride == 0 && starts.len() < config.starts {
                starts.push(w.section_point());
            }
        },
        watch,
    )?;
    Ok((z, starts))
}

/// Locates the explosion (boundary crisis) of a small chaotic attractor of `sys` in the
/// parameter `config.param`, and the lower end of the large attractor it coexists with (the
/// paper's model: near `eta = 2.41` at `Omega = 0.9`, `gamma = 0.1`).
///
/// 1. From the rest state at `rest` (below the crisis), discard `transient` periods, continue
///    the state up to `small` in steps of at most `approach_step` (`transient` periods each),
///    and record an orbit of `orbit` periods on the small attractor there: its largest jump
///    apex `z_small` and a start every `stride` periods. From rest at `large` (above),
///    likewise `z_large` on the large attractor. The escape threshold is
///    `z_esc = z_small + phi (z_large - z_small)`.
/// 2. At each of `escape_values`, run every start (the small attractor's points, continued to
///    the new value) until its jump apex exceeds `z_esc`, capped at `cap`; the censored
///    estimator of [`EscapeStats`] gives `tau_esc(p)`.
/// 3. Fit `tau_esc = C (p - p_c)^(-kappa)` ([`fit_power_law`]) to the values where at least
///    `min_escaped_fraction` of the trajectories escaped.
/// 4. From the large attractor at `large`, step the parameter down by `sweep_step`, continuing
///    the state, `sweep_window` periods at each value, until the second half of a window stays
///    below `z_esc` (the trajectory fell onto the small attractor) for each of
///    `sweep_candidates` starts taken from the previous value's window, for
///    `sweep_patience + 1` values in a row, or `sweep_floor` is passed.
/// 5. Bisect the onset of escapes between `small` (must hold: no escape of `onset_starts`
///    starts within `onset_cap`) and the lowest fitted value (must leak), `onset_bisections`
///    times. Zero escapes in `n` trajectories of `cap` periods bound the escape rate by
///    `3 / (n cap)` (95%): a value that holds has `tau_esc > n cap / 3`.
///
/// `watch` is checked before every period of every trajectory ([`Error::Cancelled`] once it
/// asks to stop; a trajectory stopped so is not counted, the whole analysis stops).
pub fn locate_explosion<S: Hybrid>(
    sys: &S,
    config: &CrisisConfig,
    watch: &dyn Watch,
) -> Result<CrisisReport> {
    config.validate(sys)?;
    let (small, large) = rayon::join(
        || small_attractor_starts(sys, config, watch),
        || -> Result<(f64, StateVec)> {
            let big = at(sys, config, config.large)?;
            let mut w = PeriodWalker::new(big.clone(), 0.0, &big.rest_state())?;
            walk(&mut w, config.transient, watch)?;
            let z = orbit_apex(&mut w, config.orbit, |_| {}, watch)?;
            Ok((z, w.section_point()))
        },
    );
    let ((z_small, starts), (z_large, large_start)) = (small?, large?);
    let threshold = z_small + config.threshold_fraction * (z_large - z_small);
    // (Written so that a NaN apex also fails.)
    if z_large.partial_cmp(&z_small) != Some(std::cmp::Ordering::Greater) {
        return Err(Error::InvalidParameter {
            name: "large",
            value: config.large,
            requirement: "the attractor there must jump higher than the one at small",
        });
    }
    let (escapes, sweep) = rayon::join(
        || -> Result<Vec<EscapePoint>> {
            config
                .escape_values
                .iter()
                .map(|&value| {
                    watch.check()?;
                    let p = at(sys, config, value)?;
                    let walkers = starts
                        .iter()
                        .map(|s| PeriodWalker::new(p.clone(), 0.0, s))
                        .collect::<Result<Vec<_>>>()?;
                    // A stop ends every trajectory at once; the statistics are then discarded.
                    let stats = escape_statistics(
                        walkers,
                        PeriodWalker::step,
                        |w| w.apex > threshold || watch.cancelled(),
                        config.cap,
                    );
                    watch.check()?;
                    let fitted = stats.escapes as f64
                        >= config.min_escaped_fraction * stats.trajectories as f64;
                    Ok(EscapePoint {
                        value,
                        stats,
                        fitted,
                    })
                })
                .collect()
        },
        || sweep_down(sys, config, large_start, threshold, watch),
    );
    let (escapes, sweep) = (escapes?, sweep?);
    let points: Vec<ScalingPoint> = escapes
        .iter()
        .filter(|e| e.fitted)
        .map(|e| ScalingPoint::from_stats(e.value, &e.stats))
        .collect();
    let fit = fit_power_law(&points).ok();
    let lowest_fitted = points.iter().map(|q| q.p).fold(f64::INFINITY, f64::min);
    let onset = escapes
        .iter()
        .filter(|e| !e.fitted && e.value < lowest_fitted)
        .map(|e| e.value)
        .reduce(f64::max)
        .map(|below| [below, lowest_fitted]);
    let lower_end = lower_end_of(&sweep);
    let interruptions = match sweep.iter().rposition(|s| !s.small) {
        Some(last) => sweep[..last]
            .iter()
            .filter(|s| s.small)
            .map(|s| s.value)
            .collect(),
        None => Vec::new(),
    };
    // Without a fitted value (no amplitude leaked enough) there is nothing to bisect towards.
    let crisis = if lowest_fitted.is_finite() {
        bisect_onset(
            sys,
            config,
            &starts,
            threshold,
            config.small,
            lowest_fitted,
            watch,
        )?
    } else {
        None
    };
    let fixed_fit = match crisis {
        Some([lo, hi]) => fit_power_law_at(&points, 0.5 * (lo + hi)).ok(),
        None => None,
    };
    Ok(CrisisReport {
        config: config.clone(),
        z_small,
        z_large,
        threshold,
        escapes,
        fit,
        onset,
        crisis,
        fixed_fit,
        sweep,
        lower_end,
        interruptions,
    })
}

/// The lower end of the large attractor in a downward sweep: `[value of the first of the final
/// run of falls, value of the last one on the large attractor]`, if the sweep ends in falls.
pub fn lower_end_of(sweep: &[SweepStep]) -> Option<[f64; 2]> {
    let last_large = sweep.iter().rposition(|s| !s.small)?;
    let first_fall = sweep.get(last_large + 1)?;
    Some([first_fall.value, sweep[last_large].value])
}

/// Whether any of `starts`, continued to `value`, escapes (jump apex above `threshold`) within
/// `cap` periods. The answer does not depend on the order in which rayon runs them (it stops
/// the others at the first escape it finds).
fn leaks<S: Hybrid>(
    sys: &S,
    config: &CrisisConfig,
    value: f64,
    starts: &[StateVec],
    threshold: f64,
    cap: u64,
    watch: &dyn Watch,
) -> Result<bool> {
    watch.check()?;
    let p = at(sys, config, value)?;
    let walkers = starts
        .iter()
        .map(|s| PeriodWalker::new(p.clone(), 0.0, s))
        .collect::<Result<Vec<_>>>()?;
    // A stop ends every trajectory at once; the answer is then discarded.
    let leaked = walkers.into_par_iter().any(|w| {
        escape_time(
            w,
            PeriodWalker::step,
            |w| w.apex > threshold || watch.cancelled(),
            cap,
        )
        .is_some()
    });
    watch.check()?;
    Ok(leaked)
}

/// Bisects the onset of escapes: `[lo, hi]` with `lo` holding (no escape of `onset_starts`
/// starts within `onset_cap`) and `hi` leaking, halved `onset_bisections` times. `None` if `lo`
/// leaks or `hi` holds.
fn bisect_onset<S: Hybrid>(
    sys: &S,
    config: &CrisisConfig,
    starts: &[StateVec],
    threshold: f64,
    mut lo: f64,
    mut hi: f64,
    watch: &dyn Watch,
) -> Result<Option<[f64; 2]>> {
    let starts = &starts[..config.onset_starts.min(starts.len())];
    let leak = |v| leaks(sys, config, v, starts, threshold, config.onset_cap, watch);
    if leak(lo)? || !leak(hi)? {
        return Ok(None);
    }
    for _ in 0..config.onset_bisections {
        let mid = 0.5 * (lo + hi);
        if leak(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some([lo, hi]))
}

/// The downward sweep of [`locate_explosion`] (step 4), from `start` on the large attractor.
///
/// At each value the candidates (section points of the previous value's window, all on the large
/// attractor) are tried in turn; the first whose window stays above `threshold` in its second
/// half continues the sweep and gives the next candidates. A value where every candidate falls
/// is on the small attractor; the sweep then goes on with the same candidates and stops after
/// `sweep_patience + 1` consecutive falls.
fn sweep_down<S: Hybrid>(
    sys: &S,
    config: &CrisisConfig,
    start: StateVec,
    threshold: f64,
    watch: &dyn Watch,
) -> Result<Vec<SweepStep>> {
    let mut out = Vec::new();
    let mut candidates = vec![start];
    let half = (config.sweep_window / 2).max(1);
    let first = config.sweep_window.saturating_sub(half);
    let k_cand = config.sweep_candidates.max(1) as u64;
    let mut k = 0u64;
    let mut falls = 0usize;
    loop {
        let value = config.large - k as f64 * config.sweep_step;
        if value < config.sweep_floor {
            break;
        }
        let p = at(sys, config, value)?;
        let mut found = None;
        let mut lowest = f64::INFINITY;
        for (i, c) in candidates.iter().enumerate() {
            let mut w = PeriodWalker::new(p.clone(), 0.0, c)?;
            walk(&mut w, first, watch)?;
            let mut next = Vec::new();
            let mut section: Vec<StateVec> = Vec::with_capacity(half as usize);
            let mut n = 0u64;
            let apex = orbit_apex(
                &mut w,
                half,
                |w| {
                    n += 1;
                    if n % (half / k_cand).max(1) == 0 && (next.len() as u64) < k_cand {
                        next.push(w.section_point());
                    }
                    section.push(w.section_point());
                },
                watch,
            )?;
            if apex > threshold {
                next.reverse(); // the latest point first
                let period = periodicity(&section, PERIOD_TOLERANCE);
                found = Some((apex, i + 1, next, period));
                break;
            }
            lowest = lowest.min(apex);
        }
        match found {
            Some((apex_max, tried, next, period)) => {
                out.push(SweepStep {
                    value,
                    apex_max,
                    small: false,
                    tried,
                    period,
                });
                candidates = next;
                falls = 0;
            }
            None => {
                out.push(SweepStep {
                    value,
                    apex_max: lowest,
                    small: true,
                    tried: candidates.len(),
                    period: 0,
                });
                falls += 1;
                if falls > config.sweep_patience {
                    break;
                }
            }
        }
        k += 1;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crisis_inverse3_is_an_inverse() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let inv = inverse3(&m).unwrap();
        for (i, row) in m.iter().enumerate() {
            for j in 0..3 {
                let e: f64 = row.iter().zip(&inv).map(|(a, r)| a * r[j]).sum();
                assert!((e - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn crisis_fit_recovers_an_exact_power_law() {
        // Noise-free data of tau = 3 (p - 1)^(-0.7): the fit must return them to rounding.
        let points: Vec<ScalingPoint> = [1.001, 1.002, 1.004, 1.008, 1.016, 1.03]
            .iter()
            .map(|&p| ScalingPoint {
                p,
                ln_tau: (3.0f64 * (p - 1.0f64).powf(-0.7)).ln(),
                sigma: 0.05,
            })
            .collect();
        let fit = fit_power_law(&points).unwrap();
        assert!((fit.p_c - 1.0).abs() < 1e-9, "{fit:?}");
        assert!((fit.kappa - 0.7).abs() < 1e-7, "{fit:?}");
        assert!((fit.c - 3.0).abs() < 1e-6, "{fit:?}");
        assert!(fit.chi2 < 1e-12);
    }

    /// A tiny deterministic generator (xorshift64*), uniform in `(0, 1)`.
    struct XorShift(u64);

    impl XorShift {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
    }

    #[test]
    fn crisis_censored_estimator_is_unbiased_on_exponential_samples() {
        // Exponential times of mean tau = 100 censored at 150 (22% censored), 400 replicates of
        // 500. The naive mean of the observed times alone would be
        // tau - t_max e^(-t_max/tau) / (1 - e^(-t_max/tau)) = 56.9; the MLE's bias is O(tau/d),
        // about 0.1 here (d ~ 388), far below the 4 standard errors (about 1) allowed.
        let (tau, cap, n, reps) = (100.0, 150.0, 500, 400);
        let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
        let mut estimates = Vec::new();
        let mut naive = Vec::new();
        let mut covered = 0;
        for _ in 0..reps {
            let times: Vec<f64> = (0..n).map(|_| -tau * rng.uniform().ln()).collect();
            let observed: Vec<f64> = times.iter().copied().filter(|&t| t <= cap).collect();
            let s = EscapeStats::from_censored(&observed, n - observed.len(), cap);
            if (s.mean - tau).abs() <= 2.0 * s.stderr {
                covered += 1;
            }
            estimates.push(s.mean);
            naive.push(observed.iter().sum::<f64>() / observed.len() as f64);
        }
        let m = estimates.iter().sum::<f64>() / reps as f64;
        let var = estimates.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (reps - 1) as f64;
        let se = (var / reps as f64).sqrt();
        assert!((m - tau).abs() < 4.0 * se, "mean of estimates {m} +- {se}");
        let naive_m = naive.iter().sum::<f64>() / reps as f64;
        let naive_exact = tau - cap * (-cap / tau).exp() / (1.0 - (-cap / tau).exp());
        assert!(
            (naive_m - naive_exact).abs() < 1.0,
            "{naive_m} vs {naive_exact}"
        );
        // The stated standard error: +-2 se intervals cover tau 95% of the time (binomial
        // sd over 400 replicates: 1.1%).
        let coverage = covered as f64 / reps as f64;
        assert!((0.90..=0.99).contains(&coverage), "coverage {coverage}");
    }

    #[test]
    fn crisis_logistic_map_crisis_at_4_with_exponent_one_half() {
        // x -> r x (1 - x) for r = 4 + eps: the attractor [0, 1] of r = 4 becomes a chaotic
        // saddle; an orbit escapes once it falls in the hole |x - 1/2| < sqrt(1/4 - 1/r)
        // (width ~ sqrt(eps)/2) of the arcsine density 1/(pi sqrt(x(1-x))) (2/pi at 1/2), so
        // tau ~ pi eps^(-1/2): r_c = 4, kappa = 1/2 exactly (Grebogi, Ott & Yorke 1983),
        // C -> pi. Starts are drawn from the arcsine law, x0 = sin^2(pi u / 2).
        let mut rng = XorShift(0x0123_4567_89AB_CDEF);
        let starts: Vec<f64> = (0..4000)
            .map(|_| (std::f64::consts::FRAC_PI_2 * rng.uniform()).sin().powi(2))
            .collect();
        let points: Vec<ScalingPoint> = [1e-6, 2e-6, 4e-6, 8e-6, 1.6e-5, 3.2e-5]
            .iter()
            .map(|&eps| {
                let r = 4.0 + eps;
                let stats = escape_statistics(
                    starts.clone(),
                    |x: &mut f64| *x = r * *x * (1.0 - *x),
                    |x: &f64| !(0.0..=1.0).contains(x),
                    1_000_000,
                );
                assert_eq!(stats.censored, 0);
                ScalingPoint::from_stats(r, &stats)
            })
            .collect();
        let fit = fit_power_law(&points).unwrap();
        eprintln!("logistic map: {fit:?}");
        // The fit's own standard errors are the tolerance (3 sigma).
        assert!((fit.p_c - 4.0).abs() < 3.0 * fit.p_c_se, "{fit:?}");
        assert!((fit.kappa - 0.5).abs() < 3.0 * fit.kappa_se, "{fit:?}");
        assert!(
            (fit.c - std::f64::consts::PI).abs() < 3.0 * fit.c_se,
            "{fit:?}"
        );
        // and they are small enough to mean something.
        assert!(fit.p_c_se < 2e-6 && fit.kappa_se < 0.05, "{fit:?}");
    }

    #[test]
    fn crisis_fixed_critical_fit_recovers_an_exact_power_law() {
        // Noise-free tau = 2 (p - 0.5)^(-1.5) with p_c given: kappa and C to rounding, and the
        // stated kappa error equals the textbook sqrt(S / Delta) of a weighted straight line.
        let ps = [0.51, 0.52, 0.55, 0.6, 0.7];
        let points: Vec<ScalingPoint> = ps
            .iter()
            .map(|&p| ScalingPoint {
                p,
                ln_tau: (2.0f64 * (p - 0.5f64).powf(-1.5)).ln(),
                sigma: 0.1,
            })
            .collect();
        let fit = fit_power_law_at(&points, 0.5).unwrap();
        assert!(
            (fit.kappa - 1.5).abs() < 1e-12 && (fit.c - 2.0).abs() < 1e-11,
            "{fit:?}"
        );
        let x: Vec<f64> = ps.iter().map(|p| (p - 0.5f64).ln()).collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let sxx_centred: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
        // Var(slope) = sigma^2 / sum (x - mean)^2, with the scale s = 1 (chi2 = 0).
        assert!(
            (fit.kappa_se - 0.1 / sxx_centred.sqrt()).abs() < 1e-12,
            "{fit:?}"
        );
        assert!(fit_power_law_at(&points, 0.52).is_err());
    }

    #[test]
    fn crisis_escape_statistics_do_not_depend_on_the_thread_count() {
        let starts: Vec<f64> = (1..=64).map(|k| k as f64 / 65.0).collect();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    escape_times(
                        starts.clone(),
                        |x: &mut f64| *x *= 4.001 * (1.0 - *x),
                        |x: &f64| !(0.0..=1.0).contains(x),
                        10_000,
                    )
                })
        };
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn crisis_censored_stats_by_hand() {
        // Times 1, 2, 3 observed, two censored at 10: E = 26, d = 3.
        let s = EscapeStats::from_outcomes(&[Some(1), None, Some(2), Some(3), None], 10.0);
        assert_eq!((s.escapes, s.censored, s.trajectories), (3, 2, 5));
        assert_eq!(s.exposure, 26.0);
        assert_eq!(s.mean, 26.0 / 3.0);
        assert_eq!(s.stderr, 26.0 / 3.0 / 3f64.sqrt());
        assert_eq!(s.max_observed, 3.0);
    }
}
