//! Groups of jumpers coupled two-way to one vertical mode of a structure (docs/model.md, "A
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
    /// The groups of people (at least one; [`JumperStructure`] takes at most
    /// [`crate::engine::system::MAX_SURFACES`], the crowd engine any number).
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
        let key = |f: &str| format!("{prefix}[{}].{f}", i + 1);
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
        use crate::models::jumper_floor::model::{OMEGA_MAX, OMEGA_MIN};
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
        // Any number of groups: the one-mode engine ([`JumperStructure`]) takes at most
        // [`crate::engine::system::MAX_SURFACES`], the crowd engine ([`crate::series`]) more.
        if self.groups.is_empty() {
            return Err(bad(
                "groups".into(),
                0.0,
                "there must be at least one group",
            ));
        }
        for (k, g) in self.groups.iter().enumerate() {
            // Numbered from 1, as in docs/model.md and the scenario files.
            let key = |f: &str| format!("groups[{}].{f}", k + 1);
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

use crate::engine::linear::{LinearFlow, LinearMode, ModeSpec, Surface};
use crate::engine::system::{
    Contact, Dynamic, Extremes, Hybrid, Mode, ModeFlow, Space, StructureExtremes, unknown_parameter,
};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use std::sync::{Arc, OnceLock};

type Solved = std::result::Result<Arc<LinearMode>, String>;

/// The coupled model: groups of jumpers on a structural mode, solved by the exact n-D engine
/// ([`crate::engine::linear`]) with each mode solved once and cached.
#[derive(Debug, Clone)]
pub struct JumperStructure {
    params: CoupledParams,
    /// Each group's jumping rate as a multiple of the base frequency `Omega` (1 for all unless
    /// built by [`JumperStructure::with_rates`]): group `k`'s actuator harmonic `n` is at
    /// `n rates[k] Omega`.
    rates: Arc<Vec<f64>>,
    surfaces: Arc<Vec<Surface>>,
    cache: Arc<Vec<OnceLock<Solved>>>,
}

impl PartialEq for JumperStructure {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params && self.rates == other.rates
    }
}

/// `Re(c e^{i n Omega tau})` of a harmonic: `amplitude cos(n Omega tau + phase)`.
fn phasor(h: &Harmonic) -> Complex64 {
    Complex64::from_polar(h.amplitude, h.phase)
}

fn add_harmonic(
    list: &mut Vec<(f64, DVector<Complex64>)>,
    n: f64,
    dim: usize,
    i: usize,
    v: Complex64,
) {
    if let Some((_, g)) = list.iter_mut().find(|(m, _)| *m == n) {
        g[i] += v;
    } else {
        let mut g = DVector::<Complex64>::zeros(dim);
        g[i] = v;
        list.push((n, g));
    }
}

impl JumperStructure {
    /// The model with validated parameters, every group jumping at the base frequency.
    pub fn new(params: CoupledParams) -> Result<Self> {
        let rates = vec![1.0; params.groups.len()];
        Self::with_rates(params, rates)
    }

    /// The model with group `k`'s actuator at `rates[k]` times the base frequency (its
    /// harmonic `n` at `n rates[k] Omega`): a crowd whose groups jump at different rates. Where
    /// some `n rates[k]` is not an integer the forcing has no common period and
    /// [`Hybrid::period`] is `None`: such a crowd can be simulated and summarised, and the
    /// periodic analyses refuse it ([`crate::Error::NoCommonPeriod`]).
    pub fn with_rates(params: CoupledParams, rates: Vec<f64>) -> Result<Self> {
        params.validate()?;
        if params.groups.len() > crate::engine::system::MAX_SURFACES {
            return Err(bad(
                "groups".into(),
                params.groups.len() as f64,
                "the one-mode engine takes 1 to 16 groups (more: the crowd engine, saltus::series)",
            ));
        }
        if rates.len() != params.groups.len() {
            return Err(bad(
                "rates".into(),
                rates.len() as f64,
                "there must be one rate per group",
            ));
        }
        for (k, &r) in rates.iter().enumerate() {
            check_key(
                || format!("groups[{}].rate", k + 1),
                r,
                r > 0.0 && r <= 64.0,
                "the rate must lie in (0, 64] times the base frequency",
            )?;
        }
        let dim = params.dim();
        let surfaces = params
            .groups
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let mut c = DVector::<f64>::zeros(dim);
                c[2 * k] = g.r * g.r;
                c[2 * k + 1] = 2.0 * g.gamma * g.r;
                Surface {
                    c,
                    constant: 0.0,
                    harmonics: g
                        .actuator
                        .iter()
                        .map(|h| (h.n as f64 * rates[k], phasor(h)))
                        .collect(),
                }
            })
            .collect();
        let modes = 1usize << params.groups.len();
        let cache = (0..modes).map(|_| OnceLock::new()).collect();
        Ok(JumperStructure {
            params,
            rates: Arc::new(rates),
            surfaces: Arc::new(surfaces),
            cache: Arc::new(cache),
        })
    }

    /// Each group's rate as a multiple of `Omega` ([`JumperStructure::with_rates`]).
    pub fn rates(&self) -> &[f64] {
        &self.rates
    }

    /// The parameters.
    pub fn params(&self) -> &CoupledParams {
        &self.params
    }

    /// The linear system of `mode`: `x' = A x + b + sum Re(G e^{i n Omega tau})`.
    pub fn mode_spec(&self, mode: Mode) -> ModeSpec {
        let p = &self.params;
        let kk = p.groups.len();
        let dim = p.dim();
        let (iw, iv) = (2 * kk, 2 * kk + 1);
        let mut a = DMatrix::<f64>::zeros(dim, dim);
        let mut b = DVector::<f64>::zeros(dim);
        let mut harmonics: Vec<(f64, DVector<Complex64>)> = Vec::new();
        // w'' row.
        let (beta, zeta) = (p.structure.beta, p.structure.zeta);
        a[(iw, iv)] = 1.0;
        a[(iv, iw)] = -beta * beta;
        a[(iv, iv)] = -2.0 * zeta * beta;
        for h in &p.shaker {
            add_harmonic(&mut harmonics, h.n as f64, dim, iv, phasor(h));
        }
        for (k, g) in p.groups.iter().enumerate() {
            if mode & (1 << k) != 0 {
                let s = g.mu * g.phi;
                a[(iv, 2 * k)] += s * g.r * g.r;
                a[(iv, 2 * k + 1)] += s * 2.0 * g.gamma * g.r;
                for h in &g.actuator {
                    add_harmonic(
                        &mut harmonics,
                        h.n as f64 * self.rates[k],
                        dim,
                        iv,
                        phasor(h) * s,
                    );
                }
            }
        }
        // z_k'' = -1 - f_k - phi_k w''.
        let wrow = a.row(iv).into_owned();
        for (k, g) in p.groups.iter().enumerate() {
            let (iz, izd) = (2 * k, 2 * k + 1);
            a[(iz, izd)] = 1.0;
            let mut row = -&wrow * g.phi;
            if mode & (1 << k) != 0 {
                row[iz] -= g.r * g.r;
                row[izd] -= 2.0 * g.gamma * g.r;
                for h in &g.actuator {
                    add_harmonic(
                        &mut harmonics,
                        h.n as f64 * self.rates[k],
                        dim,
                        izd,
                        -phasor(h),
                    );
                }
            }
            a.set_row(izd, &row);
            b[izd] = -1.0 - g.phi * b[iv];
            let wv: Vec<(f64, Complex64)> = harmonics.iter().map(|(n, v)| (*n, v[iv])).collect();
            for (n, v) in wv {
                add_harmonic(&mut harmonics, n, dim, izd, -v * g.phi);
            }
        }
        ModeSpec {
            mode,
            a,
            b,
            harmonics,
            omega: p.omega,
        }
    }

    /// The solved mode (cached).
    pub fn solved(&self, mode: Mode) -> Result<Arc<LinearMode>> {
        let slot = &self.cache[mode as usize];
        slot.get_or_init(|| {
            let spec = self.mode_spec(mode);
            let functionals = extreme_functionals(&spec, self.surfaces());
            LinearMode::with_functionals(&spec, &self.surfaces, &functionals).map(Arc::new)
        })
        .clone()
        .map_err(|reason| crate::Error::UnsolvableMode {
            model: "jumper-structure",
            mode,
            reason,
        })
    }

    /// `a_k(tau)`, the actuator of group `k`.
    pub fn actuator(&self, k: usize, tau: f64) -> f64 {
        harmonic_sum(
            &self.params.groups[k].actuator,
            self.params.omega * self.rates[k],
            tau,
        )
    }

    /// `p(tau)`, the shaker.
    pub fn shaker(&self, tau: f64) -> f64 {
        harmonic_sum(&self.params.shaker, self.params.omega, tau)
    }

    /// `w''` at `(tau, x)` in `mode`: `-2 zeta beta w' - beta^2 w + sum mu_k phi_k f_k + p`.
    pub fn w_accel(&self, contact: &Mode, tau: f64, x: &[f64]) -> f64 {
        let mode = *contact;
        let p = &self.params;
        let kk = p.groups.len();
        let (w, wd) = (x[2 * kk], x[2 * kk + 1]);
        let beta = p.structure.beta;
        let mut acc = -2.0 * p.structure.zeta * beta * wd - beta * beta * w + self.shaker(tau);
        for (k, g) in p.groups.iter().enumerate() {
            if mode & (1 << k) != 0 {
                acc += g.mu * g.phi * self.h(k, tau, x);
            }
        }
        acc
    }

    /// The total force of the crowd on the structure, in units of `M g`: `sum mu_k phi_k f_k`.
    pub fn crowd_force(&self, tau: f64, x: &[f64]) -> f64 {
        self.params
            .groups
            .iter()
            .enumerate()
            .map(|(k, g)| g.mu * g.phi * self.force(k, tau, x))
            .sum()
    }
}

fn harmonic_sum(hs: &[Harmonic], omega: f64, tau: f64) -> f64 {
    hs.iter()
        .map(|h| h.amplitude * (h.n as f64 * omega * tau + h.phase).cos())
        .sum()
}

/// The linear functionals of the state whose extremes [`Hybrid::segment_extremes`] reports,
/// in the mode of `spec`, in this order: each group's `z_k` (component `2k`), the structure's
/// `w` (component `2K`) and its acceleration `w'' = A_(2K+1) . x + b_(2K+1) + sum Re(G_(2K+1)
/// e^{i m Omega tau})`, the mode's own row of the field (so the acceleration of each contact set
/// is its own functional).
fn extreme_functionals(spec: &ModeSpec, kk: usize) -> Vec<Surface> {
    let n = spec.a.nrows();
    let unit = |i: usize| Surface {
        c: DVector::from_fn(n, |r, _| if r == i { 1.0 } else { 0.0 }),
        constant: 0.0,
        harmonics: Vec::new(),
    };
    let iv = 2 * kk + 1;
    let mut v: Vec<Surface> = (0..=kk).map(|k| unit(2 * k)).collect();
    v.push(Surface {
        c: spec.a.row(iv).transpose(),
        constant: spec.b[iv],
        harmonics: spec
            .harmonics
            .iter()
            .filter(|(_, g)| g[iv] != Complex64::new(0.0, 0.0))
            .map(|(m, g)| (*m, g[iv]))
            .collect(),
    });
    v
}

use crate::engine::events::{Locate, derivative_zeros_located};
use crate::engine::linear::{Clock, Functional};

impl JumperStructure {
    /// [`Hybrid::segment_extremes`] of this model over a stretch of positive length: of each
    /// group's `z_k` and contact force `f_k = min(0, h_k)` (0 in flight), the structure's `w`
    /// and its acceleration `w''`, each the extremes of a linear functional of the state (plus
    /// forcing) over the stretch ([`probe_range`]): its ends and every zero of its derivative.
    /// The functionals are the surfaces `h_k` and the mode's [`extreme_functionals`], probed in
    /// O(number of clusters) with a rigorous bound `K` on their third derivative
    /// ([`LinearFlow::probe_functional`]), so `|g'(t + s)| >= |g'| -+ |g''| s - K s^2 / 2` proves
    /// steps free of zeros of `g'`, and `|g''(t + s)| >= |g''| - K s > 0` windows where `g'` is
    /// strictly monotone (one zero at most, bracketed by a sign change and located by Newton's
    /// method to about an ulp: [`derivative_zeros_located`] with [`Locate::Newton`]). No
    /// extremum is skipped but an excursion of `g'` shorter than the smallest step (`1e-10`) or
    /// at the level of its rounding, below resolution.
    fn stretch_extremes(
        &self,
        flow: &LinearFlow,
        a: f64,
        b: f64,
        groups: &mut [Extremes],
    ) -> StructureExtremes {
        let kk = self.surfaces();
        let mode = *flow.contact();
        // The probes at the ends share their time data.
        let (mut ca, mut cb) = (Clock::default(), Clock::default());
        flow.clock(a, b, &mut ca);
        flow.clock(b, b, &mut cb);
        let mut f = Functional::default();
        let mut range = |j: usize| {
            flow.prepare_functional(j, &mut f);
            let ends = (
                flow.probe_functional_on(&ca, &f),
                flow.probe_functional_on(&cb, &f),
            );
            probe_range(|t| flow.probe_functional(&f, t, b), a, b, ends)
        };
        for (k, g) in groups.iter_mut().enumerate().take(kk) {
            (g.z_min, g.z_max) = range(k);
            // min(0, .) is monotone, so the extremes of f_k are those of h_k cut at 0.
            (g.f_min, g.f_max) = if mode & (1 << k) == 0 {
                (0.0, 0.0)
            } else {
                let ends = (flow.probe_on(&ca, k), flow.probe_on(&cb, k));
                let (lo, hi) = probe_range(|t| flow.probe(k, t, b), a, b, ends);
                (lo.min(0.0), hi.min(0.0))
            };
        }
        let (w_lo, w_hi) = range(kk);
        let (acc_lo, acc_hi) = range(kk + 1);
        StructureExtremes {
            w_max_abs: w_lo.abs().max(w_hi.abs()),
            wddot_max_abs: acc_lo.abs().max(acc_hi.abs()),
        }
    }
}

/// The extremes `(min, max)` over `[a, b]` of the function `probe` gives (with the rigorous
/// bound `K` on its third derivative): its values at the ends and at every zero of its
/// derivative ([`derivative_zeros_located`]). Where `g' = g'' = 0` at `a` and `K = 0`, `g` is constant
/// on the stretch (by Taylor's theorem `|g'(a + s)| <= |g'(a)| + |g''(a)| s + K s^2 / 2 = 0`:
/// a passive group at rest on a node of the mode) and its ends are its extremes; the search
/// would instead take its smallest steps (`1e-10`) all the way.
fn probe_range(
    probe0: impl Fn(f64) -> crate::engine::events::Probe,
    a: f64,
    b: f64,
    (pa, pb): (crate::engine::events::Probe, crate::engine::events::Probe),
) -> (f64, f64) {
    // The search starts at `a` and ends at `b`, whose probes are given.
    let probe = |t: f64| {
        if t == a {
            pa
        } else if t == b {
            pb
        } else {
            probe0(t)
        }
    };
    let (mut lo, mut hi) = (pa.g.min(pb.g), pa.g.max(pb.g));
    if pa.g1 == 0.0 && pa.g2 == 0.0 && pa.k3 == 0.0 {
        return (lo, hi);
    }
    let visit = |t: f64, g: Option<f64>| {
        let v = g.unwrap_or_else(|| probe(t).g);
        lo = lo.min(v);
        hi = hi.max(v);
    };
    derivative_zeros_located(probe, a, b, visit, Locate::Newton);
    (lo, hi)
}

/// Which group a by-name parameter refers to: `name` (every group) or `groups[k].name`
/// (`k = 1..=K`); returns the 0-based index.
pub(crate) fn split_name(name: &str) -> (Option<usize>, &str) {
    if let Some(rest) = name.strip_prefix("groups[")
        && let Some((idx, field)) = rest.split_once("].")
        && let Ok(k) = idx.parse::<usize>()
        && k >= 1
    {
        // Groups are numbered from 1, as in docs/model.md and the scenario files.
        return (Some(k - 1), field);
    }
    (None, name)
}

const GROUP_FIELDS: [&str; 4] = ["mu", "r", "gamma", "phi"];

/// `prefix_n` -> `n`, the harmonic number of a by-name amplitude (`shaker_1`, `actuator_2`).
pub(crate) fn harmonic_name(name: &str, prefix: &str) -> Option<u32> {
    let n = name
        .strip_prefix(prefix)?
        .strip_prefix('_')?
        .parse::<u32>()
        .ok()?;
    (1..=64).contains(&n).then_some(n)
}

/// The amplitude of harmonic `n` in `hs` (0 if absent).
fn amplitude_of(hs: &[Harmonic], n: u32) -> f64 {
    hs.iter().filter(|h| h.n == n).map(|h| h.amplitude).sum()
}

/// Sets the amplitude of harmonic `n` in `hs`, adding it (with phase 0) if absent.
fn set_amplitude(hs: &mut Vec<Harmonic>, n: u32, v: f64) {
    match hs.iter_mut().find(|h| h.n == n) {
        Some(h) => h.amplitude = v,
        None => hs.push(Harmonic {
            n,
            amplitude: v,
            phase: 0.0,
        }),
    }
}

impl Hybrid for JumperStructure {
    type Space = Dynamic;
    type Contact = Mode;
    type Flow = LinearFlow;

    fn name(&self) -> &'static str {
        "jumper-structure"
    }

    fn space(&self) -> Dynamic {
        Dynamic(self.params.dim())
    }

    fn surfaces(&self) -> usize {
        self.params.groups.len()
    }

    fn period(&self) -> Option<f64> {
        common_period(&self.params, &self.rates)
    }

    fn h(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        let g = &self.params.groups[k];
        g.r * g.r * x[2 * k] + 2.0 * g.gamma * g.r * x[2 * k + 1] + self.actuator(k, tau)
    }

    fn flow(&self, contact: &Mode, tau0: f64, x0: &[f64]) -> Result<LinearFlow> {
        Ok(LinearFlow::new(self.solved(*contact)?, tau0, x0))
    }

    fn finish(
        &self,
        flow: &mut LinearFlow,
        tau: f64,
        switched: &Mode,
        x: &mut [f64],
        jacobian: Option<&mut <Dynamic as Space>::Matrix>,
    ) -> Result<u32> {
        flow.state(tau, x);
        if let Some(j) = jacobian {
            *j = flow.stm(tau) * &*j;
        }
        if switched.is_empty() {
            let m = flow.linear_mode().clone();
            flow.reset(m, tau, x);
        } else {
            let mode = flow.contact() ^ switched;
            flow.reset(self.solved(mode)?, tau, x);
        }
        Ok(0)
    }

    fn field(&self, contact: &Mode, tau: f64, x: &[f64], out: &mut [f64]) {
        let mode = *contact;
        let kk = self.params.groups.len();
        let wdd = self.w_accel(contact, tau, x);
        for (k, g) in self.params.groups.iter().enumerate() {
            let f = if mode & (1 << k) != 0 {
                self.h(k, tau, x)
            } else {
                0.0
            };
            out[2 * k] = x[2 * k + 1];
            out[2 * k + 1] = -1.0 - f - g.phi * wdd;
        }
        out[2 * kk] = x[2 * kk + 1];
        out[2 * kk + 1] = wdd;
    }

    fn has_structure(&self) -> bool {
        true
    }

    fn segment_extremes(
        &self,
        flow: &LinearFlow,
        a: f64,
        b: f64,
        groups: &mut [Extremes],
    ) -> Option<StructureExtremes> {
        if b > a {
            return Some(self.stretch_extremes(flow, a, b, groups));
        }
        // A stretch of zero length: its one state counts (the structure's is not taken).
        let mut x = vec![0.0; self.dim()];
        flow.state(a, &mut x);
        let mode = *flow.contact();
        for (k, g) in groups.iter_mut().enumerate() {
            g.z_min = x[2 * k];
            g.z_max = x[2 * k];
            let f = if mode & (1 << k) != 0 {
                self.h(k, a, &x).min(0.0)
            } else {
                0.0
            };
            g.f_min = f;
            g.f_max = f;
        }
        None
    }

    fn state_names(&self) -> Vec<String> {
        coupled_state_names(self.params.groups.len())
    }

    /// `wddot` (the structure's acceleration `w''`), `crowd_force` (`sum_k mu_k phi_k f_k`, in
    /// units of `M g`) and each group's contact force `f_k` (body weights; `f` for one group,
    /// `f1`, `f2`, ... for several), all in the given mode (`f_k = 0` in flight).
    fn extra_names(&self) -> Vec<String> {
        let kk = self.params.groups.len();
        let mut v = vec!["wddot".to_string(), "crowd_force".to_string()];
        if kk == 1 {
            v.push("f".into());
        } else {
            v.extend((1..=kk).map(|k| format!("f{k}")));
        }
        v
    }

    fn extra_values(&self, contact: &Mode, tau: f64, x: &[f64], out: &mut [f64]) {
        let mode = *contact;
        out[0] = self.w_accel(contact, tau, x);
        let mut crowd = 0.0;
        for (k, g) in self.params.groups.iter().enumerate() {
            let f = if mode & (1 << k) != 0 {
                self.h(k, tau, x).min(0.0)
            } else {
                0.0
            };
            crowd += g.mu * g.phi * f;
            out[2 + k] = f;
        }
        out[1] = crowd;
    }

    fn rest_state(&self) -> Vec<f64> {
        let p = &self.params;
        let mut x = vec![0.0; p.dim()];
        for (k, g) in p.groups.iter().enumerate() {
            x[2 * k] = -1.0 / (g.r * g.r);
        }
        let kk = p.groups.len();
        x[2 * kk] = -p.groups.iter().map(|g| g.mu * g.phi).sum::<f64>()
            / (p.structure.beta * p.structure.beta);
        x
    }

    fn param_names(&self) -> Vec<String> {
        let mut v: Vec<String> = ["omega", "beta", "zeta", "mu", "r", "gamma", "phi"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        // Harmonic amplitudes: `shaker_n`, `actuator_n` (every group), `groups[k].actuator_n`.
        v.push("shaker_<n>".into());
        v.push("actuator_<n>".into());
        for k in 0..self.params.groups.len() {
            for f in GROUP_FIELDS {
                v.push(format!("groups[{}].{f}", k + 1));
            }
            v.push(format!("groups[{}].actuator_<n>", k + 1));
        }
        v
    }

    fn get(&self, name: &str) -> Result<f64> {
        get_parameter(&self.params, name, || {
            unknown_parameter(self.name(), name, &self.param_names())
        })
    }

    fn with(&self, name: &str, value: f64) -> Result<Self> {
        let mut p = self.params.clone();
        if !set_parameter(&mut p, name, value) {
            return Err(unknown_parameter(self.name(), name, &self.param_names()));
        }
        JumperStructure::with_rates(p, self.rates.to_vec())
    }
}

/// The parameter `name` of `p`, by the names of [`JumperStructure::get`]; `unknown()` for a
/// name it does not have. Shared with the crowd model's
/// ([`crate::models::jumper_crowd::JumperCrowd`]).
pub(crate) fn get_parameter(
    p: &CoupledParams,
    name: &str,
    unknown: impl Fn() -> Error,
) -> Result<f64> {
    match split_name(name) {
        (None, "omega") => Ok(p.omega),
        (None, "beta") => Ok(p.structure.beta),
        (None, "zeta") => Ok(p.structure.zeta),
        (None, "mu") => Ok(p.groups.iter().map(|g| g.mu).sum()),
        (None, f) if GROUP_FIELDS.contains(&f) => {
            let v = group_field(&p.groups[0], f);
            if p.groups.iter().all(|g| group_field(g, f) == v) {
                Ok(v)
            } else {
                Err(crate::Error::InvalidKey {
                    key: name.to_string(),
                    value: v,
                    requirement: format!("differs between groups: name one, groups[k].{f}"),
                })
            }
        }
        (Some(k), f) if k < p.groups.len() && GROUP_FIELDS.contains(&f) => {
            Ok(group_field(&p.groups[k], f))
        }
        (None, f) if harmonic_name(f, "shaker").is_some() => Ok(amplitude_of(
            &p.shaker,
            harmonic_name(f, "shaker").unwrap_or(1),
        )),
        (None, f) if harmonic_name(f, "actuator").is_some() => {
            let n = harmonic_name(f, "actuator").unwrap_or(1);
            let v = amplitude_of(&p.groups[0].actuator, n);
            if p.groups.iter().all(|g| amplitude_of(&g.actuator, n) == v) {
                Ok(v)
            } else {
                Err(crate::Error::InvalidKey {
                    key: name.to_string(),
                    value: v,
                    requirement: format!("differs between groups: name one, groups[k].{f}"),
                })
            }
        }
        (Some(k), f) if k < p.groups.len() && harmonic_name(f, "actuator").is_some() => {
            Ok(amplitude_of(
                &p.groups[k].actuator,
                harmonic_name(f, "actuator").unwrap_or(1),
            ))
        }
        _ => Err(unknown()),
    }
}

/// The common period `2 pi / Omega` of the groups of `p` at `rates` (each a multiple of
/// `Omega`): where every actuator harmonic is an integer multiple of `Omega` (the shaker's
/// always are), else `None`. Every coupled model's ([`JumperStructure`],
/// [`crate::models::jumper_crowd::JumperCrowd`]).
pub(crate) fn common_period(p: &CoupledParams, rates: &[f64]) -> Option<f64> {
    let common = p.groups.iter().zip(rates).all(|(g, &r)| {
        g.actuator
            .iter()
            .all(|h| (f64::from(h.n) * r).fract() == 0.0)
    });
    common.then(|| p.period())
}

/// Sets the parameter `name` of `p` to `value`, by the names of [`JumperStructure::with`]
/// (`omega`, `beta`, `zeta`, `mu`, a group field for every group or `groups[k].`'s, `shaker_n`,
/// `actuator_n`); `false`, with `p` unchanged, for a name the model does not have. Nothing is
/// validated here.
pub(crate) fn set_parameter(p: &mut CoupledParams, name: &str, value: f64) -> bool {
    match split_name(name) {
        (None, "omega") => p.omega = value,
        (None, "beta") => p.structure.beta = value,
        (None, "zeta") => p.structure.zeta = value,
        (None, "mu") => {
            // The total mass ratio, shared in the groups' present proportions.
            let total: f64 = p.groups.iter().map(|g| g.mu).sum();
            let n = p.groups.len() as f64;
            for g in &mut p.groups {
                g.mu = if total > 0.0 {
                    value * g.mu / total
                } else {
                    value / n
                };
            }
            if !value.is_finite() {
                p.groups[0].mu = value;
            }
        }
        (None, f) if GROUP_FIELDS.contains(&f) => {
            for g in &mut p.groups {
                set_group_field(g, f, value);
            }
        }
        (Some(k), f) if k < p.groups.len() && GROUP_FIELDS.contains(&f) => {
            set_group_field(&mut p.groups[k], f, value)
        }
        (None, f) if harmonic_name(f, "shaker").is_some() => set_amplitude(
            &mut p.shaker,
            harmonic_name(f, "shaker").unwrap_or(1),
            value,
        ),
        (None, f) if harmonic_name(f, "actuator").is_some() => {
            let n = harmonic_name(f, "actuator").unwrap_or(1);
            for g in &mut p.groups {
                set_amplitude(&mut g.actuator, n, value);
            }
        }
        (Some(k), f) if k < p.groups.len() && harmonic_name(f, "actuator").is_some() => {
            let n = harmonic_name(f, "actuator").unwrap_or(1);
            set_amplitude(&mut p.groups[k].actuator, n, value)
        }
        _ => return false,
    }
    true
}

fn group_field(g: &Group, f: &str) -> f64 {
    match f {
        "mu" => g.mu,
        "r" => g.r,
        "gamma" => g.gamma,
        _ => g.phi,
    }
}

fn set_group_field(g: &mut Group, f: &str, v: f64) {
    match f {
        "mu" => g.mu = v,
        "r" => g.r = v,
        "gamma" => g.gamma = v,
        _ => g.phi = v,
    }
}

/// The crowd the benchmarks and examples use: `groups` groups of active jumpers (total mass
/// ratio 0.4, leg damping 0.1, natural frequencies spread by +-5% around the reference,
/// actuator `actuator cos(Omega tau + 0.6 k / groups)` body weights) jumping at
/// `Omega = 2/3` (2 Hz on people of 3 Hz) on a structure of `beta = 4/3` (4 Hz) with 2%
/// damping.
pub fn demo_crowd(groups: usize, actuator: f64) -> CoupledParams {
    let spread = groups.max(2) as f64;
    CoupledParams {
        omega: 2.0 / 3.0,
        structure: Structure {
            beta: 4.0 / 3.0,
            zeta: 0.02,
        },
        groups: (0..groups)
            .map(|k| {
                let f = k as f64 / spread;
                Group {
                    mu: 0.4 / groups as f64,
                    r: if groups > 1 {
                        1.0 + 0.1 * (f - 0.5)
                    } else {
                        1.0
                    },
                    gamma: 0.1,
                    phi: 1.0,
                    actuator: vec![Harmonic {
                        n: 1,
                        amplitude: actuator,
                        phase: 0.6 * f,
                    }],
                }
            })
            .collect(),
        shaker: Vec::new(),
    }
}

/// The state names of `kk` groups on one mode:
/// [`crate::analysis::simulate::people_state_names`], then `w`, `wdot`.
pub fn coupled_state_names(kk: usize) -> Vec<String> {
    let mut v = crate::analysis::simulate::people_state_names(kk);
    v.extend(["w".into(), "wdot".into()]);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `w'''` at `(tau, x)` in `mode`, given `dx`, the field there ([`Hybrid::field`]), written
    /// apart from the probes as an oracle for them: the derivative of
    /// [`JumperStructure::w_accel`],
    /// `w''' = -2 zeta beta w'' - beta^2 w' + sum_(k in contact) mu_k phi_k h_k' + p'(tau)`, with
    /// `h_k' = r_k^2 z_k' + 2 gamma_k r_k z_k'' + a_k'(tau)`.
    fn w_jerk(sys: &JumperStructure, contact: &Mode, tau: f64, x: &[f64], dx: &[f64]) -> f64 {
        let mode = *contact;
        let p = &sys.params;
        let kk = p.groups.len();
        let beta = p.structure.beta;
        let mut acc = -2.0 * p.structure.zeta * beta * dx[2 * kk + 1] - beta * beta * x[2 * kk + 1]
            + harmonic_rate(&p.shaker, p.omega, tau);
        for (k, g) in p.groups.iter().enumerate() {
            if mode & (1 << k) != 0 {
                let hdot = g.r * g.r * x[2 * k + 1]
                    + 2.0 * g.gamma * g.r * dx[2 * k + 1]
                    + harmonic_rate(&g.actuator, p.omega * sys.rates[k], tau);
                acc += g.mu * g.phi * hdot;
            }
        }
        acc
    }

    /// The derivative in `tau` of [`harmonic_sum`]: `-sum A n Omega sin(n Omega tau + phase)`.
    fn harmonic_rate(hs: &[Harmonic], omega: f64, tau: f64) -> f64 {
        hs.iter()
            .map(|h| {
                let nw = h.n as f64 * omega;
                -h.amplitude * nw * (nw * tau + h.phase).sin()
            })
            .sum()
    }

    /// Two groups ([`demo_crowd`]) with a shaker at twice the base rate.
    fn shaken_crowd() -> CoupledParams {
        let mut p = demo_crowd(2, 1.5);
        p.shaker = vec![Harmonic {
            n: 2,
            amplitude: 0.05,
            phase: 0.3,
        }];
        p
    }

    /// `w'''` is the derivative of `w''` along the exact flow of a contact set: central
    /// differences of `w_accel` (step 1e-4, error about 1e-8 of its scale) agree, in contact
    /// and in flight, with a shaker and actuators of their own rates.
    #[test]
    fn w_jerk_is_the_derivative_of_w_accel() {
        let p = shaken_crowd();
        let sys = JumperStructure::new(p).unwrap();
        let n = sys.dim();
        let x0 = vec![-1.0, 0.2, -0.9, -0.1, 0.01, -0.02];
        assert_eq!(x0.len(), n);
        for mode in [0b11, 0b01, 0b00] {
            let flow = sys.flow(&mode, 0.0, &x0).unwrap();
            let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
            for &t in &[0.3, 1.7, 4.1] {
                let wdd = |t: f64| {
                    let mut x = vec![0.0; n];
                    flow.state(t, &mut x);
                    sys.w_accel(&mode, t, &x)
                };
                let h = 1e-4;
                let fd = (wdd(t + h) - wdd(t - h)) / (2.0 * h);
                flow.state(t, &mut x);
                sys.field(&mode, t, &x, &mut dx);
                let jerk = w_jerk(&sys, &mode, t, &x, &dx);
                assert!(
                    (jerk - fd).abs() <= 1e-7 * (1.0 + fd.abs()),
                    "{mode} {t}: {jerk} {fd}"
                );
            }
        }
    }

    /// The extremes `(min, max)` of `q` on `[a, b]` by an oracle independent of the probes'
    /// arithmetic and of the search (it shares the mode's decomposition through
    /// [`ModeFlow::state`]; `several_modes.rs` checks against the series engine, which shares
    /// nothing): `q` on a grid of `m` points, each local extreme of the grid refined by
    /// golden-section search on its two neighbouring intervals.
    fn dense_extremes(q: impl Fn(f64) -> f64, a: f64, b: f64, m: usize) -> (f64, f64) {
        let t = |i: usize| a + (b - a) * i as f64 / m as f64;
        let v: Vec<f64> = (0..=m).map(|i| q(t(i))).collect();
        let (mut lo, mut hi) = (v[0].min(v[m]), v[0].max(v[m]));
        let golden = |sign: f64, mut l: f64, mut r: f64| {
            const G: f64 = 0.618_033_988_749_894_9;
            for _ in 0..80 {
                let (c, d) = (r - G * (r - l), l + G * (r - l));
                if sign * q(c) > sign * q(d) {
                    r = d;
                } else {
                    l = c;
                }
            }
            q(0.5 * (l + r))
        };
        for i in 1..m {
            if v[i] >= v[i - 1] && v[i] >= v[i + 1] {
                hi = hi.max(v[i]).max(golden(1.0, t(i - 1), t(i + 1)));
            }
            if v[i] <= v[i - 1] && v[i] <= v[i + 1] {
                lo = lo.min(v[i]).min(golden(-1.0, t(i - 1), t(i + 1)));
            }
        }
        (lo, hi)
    }

    /// The largest difference, relative to each quantity's range, between
    /// [`JumperStructure::stretch_extremes`] of `flow` over `[a, b]` and [`dense_extremes`] (on
    /// `m` points) of the state ([`ModeFlow::state`]) and the field ([`Hybrid::field`]): every
    /// group's `z_k` and `f_k`, the structure's `max |w|` and `max |w''|`.
    fn stretch_error(sys: &JumperStructure, flow: &LinearFlow, a: f64, b: f64, m: usize) -> f64 {
        let (n, kk, mode) = (sys.dim(), sys.surfaces(), *flow.contact());
        let mut groups = vec![Extremes::EMPTY; kk];
        let st = sys.stretch_extremes(flow, a, b, &mut groups);
        let at = |t: f64| {
            let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
            flow.state(t, &mut x);
            sys.field(&mode, t, &x, &mut dx);
            (x, dx)
        };
        let error = |found: (f64, f64), oracle: (f64, f64)| {
            let scale = (oracle.1 - oracle.0).max(oracle.1.abs()).max(1e-300);
            (found.0 - oracle.0).abs().max((found.1 - oracle.1).abs()) / scale
        };
        let mut worst = 0.0f64;
        for (k, g) in groups.iter().enumerate() {
            let z = dense_extremes(|t| at(t).0[2 * k], a, b, m);
            let contact = mode & (1 << k) != 0;
            let f = |t: f64| {
                if contact {
                    sys.h(k, t, &at(t).0).min(0.0)
                } else {
                    0.0
                }
            };
            let f = dense_extremes(f, a, b, m);
            worst = worst
                .max(error((g.z_min, g.z_max), z))
                .max(error((g.f_min, g.f_max), f));
        }
        let abs_max = |(lo, hi): (f64, f64)| lo.abs().max(hi.abs());
        let w = abs_max(dense_extremes(|t| at(t).0[2 * kk], a, b, m));
        let wdd = abs_max(dense_extremes(|t| at(t).1[2 * kk + 1], a, b, m));
        worst
            .max(error((0.0, st.w_max_abs), (0.0, w)))
            .max(error((0.0, st.wddot_max_abs), (0.0, wdd)))
    }

    /// The exact extremes of a stretch (each the extremes of a functional by its probe and the
    /// proved search) against the dense oracle ([`stretch_error`], 4 000 points): equal to
    /// `1e-14` of each quantity's range (measured: at most 5.4e-16), in contact, in flight and
    /// mixed, and for a stiff passive group (`r = 25`: its `z` wiggles with a period `T / 37`,
    /// shorter than the `T / 64` grid that searched for these extremes before, whose interval
    /// can hold two zeros of `z'`).
    #[test]
    fn stretch_extremes_are_those_of_the_state_and_the_field() {
        let mut stiff = demo_crowd(2, 1.5);
        stiff.groups[1].r = 25.0;
        stiff.groups[1].gamma = 0.01;
        stiff.groups[1].actuator.clear();
        for (p, modes) in [
            (demo_crowd(2, 1.5), vec![0b11, 0b10, 0b01, 0b00]),
            (stiff, vec![0b11, 0b10]),
        ] {
            let sys = JumperStructure::new(p).unwrap();
            let x0 = vec![-1.0, 0.2, -0.9, -0.1, 0.01, -0.02];
            let (a, b) = (0.4, 0.4 + 2.0 * std::f64::consts::PI / sys.params.omega);
            for mode in modes {
                let flow = sys.flow(&mode, 0.1, &x0).unwrap();
                let err = stretch_error(&sys, &flow, a, b, 4_000);
                assert!(err < 1e-14, "{mode:b}: {err:.1e}");
            }
        }
    }

    /// [`stretch_extremes_are_those_of_the_state_and_the_field`] over 40 random crowds (a seeded
    /// generator): one to four groups with undamped, lightly damped, critically damped and
    /// overdamped legs (the clusters' complex, repeated and real branches of the bound), of
    /// either sign of mode shape, two actuator harmonics each and a shaker, every contact set,
    /// stretches of a third to one and a half periods. Each quantity against the dense oracle
    /// ([`stretch_error`], 3 000 points) to `1e-13` of its range (measured: 5.2e-15).
    #[test]
    fn stretch_extremes_of_random_crowds_are_those_of_the_state_and_the_field() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        let mut cases = 0;
        while cases < 40 {
            let kk = 1 + (uniform() * 4.0) as usize;
            let gammas = [0.0, 0.05, 0.3, 1.0, 2.5];
            let harmonic = |n: u32, amp: f64, phase: f64| Harmonic {
                n,
                amplitude: amp,
                phase,
            };
            let groups: Vec<Group> = (0..kk)
                .map(|_| Group {
                    mu: (0.02 + 0.4 * uniform()) / kk as f64,
                    r: 0.5 + 2.5 * uniform(),
                    gamma: gammas[(uniform() * 5.0) as usize % 5],
                    phi: if uniform() < 0.2 {
                        -0.5
                    } else {
                        0.3 + 0.7 * uniform()
                    },
                    actuator: vec![
                        harmonic(1, 3.0 * uniform(), 6.0 * uniform()),
                        harmonic(2, 0.5 * uniform(), 6.0 * uniform()),
                    ],
                })
                .collect();
            let p = CoupledParams {
                omega: 0.4 + 0.6 * uniform(),
                structure: Structure {
                    beta: 0.6 + 2.0 * uniform(),
                    zeta: [0.01, 0.05, 0.5, 1.0][(uniform() * 4.0) as usize % 4],
                },
                groups,
                shaker: vec![harmonic(1, 0.05 * uniform(), 6.0 * uniform())],
            };
            let Ok(sys) = JumperStructure::new(p) else {
                continue;
            };
            let n = sys.dim();
            let mode = (uniform() * (1u64 << kk) as f64) as Mode;
            let x0: Vec<f64> = (0..n).map(|_| 0.5 * (uniform() - 0.5)).collect();
            let Ok(flow) = sys.flow(&mode, 0.1, &x0) else {
                continue;
            };
            cases += 1;
            let period = 2.0 * std::f64::consts::PI / sys.params.omega;
            let (a, b) = (0.2, 0.2 + period * (0.3 + 1.2 * uniform()));
            let err = stretch_error(&sys, &flow, a, b, 3000);
            worst = worst.max(err);
            assert!(err < 1e-13, "case {cases} {mode:b}: {err:.1e}");
        }
        eprintln!("random crowds: worst relative difference {worst:.2e}");
    }

    /// The functionals of [`extreme_functionals`] probed on a flow are the state's components
    /// and the field: `z_k, z_k', z_k''` and `w, w', w''` against [`ModeFlow::state`] and
    /// [`Hybrid::field`], `w'', w'''` against [`JumperStructure::w_accel`] and
    /// [`w_jerk`] (all written apart from the probes), `w''''` against central
    /// differences of `w_jerk`; and each probe's `K` bounds its third derivative (central
    /// differences of the probe's `g''`) on the rest of the window. In contact and in flight,
    /// with a shaker and actuators at their own rates.
    #[test]
    fn the_extreme_functionals_are_the_state_and_the_field() {
        let p = shaken_crowd();
        let sys = JumperStructure::with_rates(p, vec![1.0, 1.5]).unwrap();
        let n = sys.dim();
        let x0 = vec![-1.0, 0.2, -0.9, -0.1, 0.01, -0.02];
        let (t0, t_end) = (0.3, 4.3);
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * (1.0 + b.abs());
        for mode in [0b11, 0b10, 0b01, 0b00] {
            let flow = sys.flow(&mode, t0, &x0).unwrap();
            let jerk = |t: f64| {
                let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
                flow.state(t, &mut x);
                sys.field(&mode, t, &x, &mut dx);
                w_jerk(&sys, &mode, t, &x, &dx)
            };
            let fs: Vec<_> = (0..4).map(|j| flow.functional(j)).collect();
            for i in 0..=20 {
                let t = t0 + (t_end - t0) * i as f64 / 20.0;
                let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
                flow.state(t, &mut x);
                sys.field(&mode, t, &x, &mut dx);
                let h = 1e-4;
                let expected = [
                    [x[0], x[1], dx[1]],
                    [x[2], x[3], dx[3]],
                    [x[4], x[5], dx[5]],
                    [
                        sys.w_accel(&mode, t, &x),
                        jerk(t),
                        (jerk(t + h) - jerk(t - h)) / (2.0 * h),
                    ],
                ];
                for (j, (f, e)) in fs.iter().zip(&expected).enumerate() {
                    let pr = flow.probe_functional(f, t, t_end);
                    let tol = [1e-12, 1e-12, if j == 3 { 1e-7 } else { 1e-12 }];
                    for (d, (got, want)) in [pr.g, pr.g1, pr.g2].iter().zip(e).enumerate() {
                        assert!(
                            close(*got, *want, tol[d]),
                            "{mode:b} functional {j} d{d} at {t}: {got} vs {want}"
                        );
                    }
                    // K >= |g'''| on [t, t_end], by central differences of g''.
                    let g2 = |u: f64| flow.probe_functional(f, u, t_end).g2;
                    for l in 0..=40 {
                        let u = t + (t_end - t) * l as f64 / 40.0;
                        let g3 = (g2(u + h) - g2(u - h)) / (2.0 * h);
                        assert!(
                            g3.abs() <= pr.k3 * (1.0 + 1e-6) + 1e-7,
                            "{mode:b} functional {j}: |g'''({u})| = {g3} > K = {}",
                            pr.k3
                        );
                    }
                }
            }
        }
    }
}
