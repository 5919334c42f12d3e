//! The engineer's assessment of a scenario (`saltus assess`): the structure with its crowd, in SI
//! units, against the limits of design guidance.
//!
//! [`assess`] runs a scenario ([`crate::engineering::scenario::Scenario`]) and gathers, each from a tested
//! function of the library:
//! - **the modes** ([`modes`]): the empty structure's frequency and damping ratio, and the
//!   occupied structure's, from the eigenvalues of the linear system with everybody in contact
//!   (the passive crowd's added mass and damping are the difference);
//! - **the structure's vibration** over the event ([`Vibration`]): peak displacement and
//!   acceleration, the 1-s running RMS acceleration (unweighted and frequency-weighted with `Wb`
//!   of BS 6841 and `Wk` of ISO 2631-1, [`crate::engineering::vibration`]), and the vibration dose values;
//! - **each group's jump** ([`GroupReport`]): contact ratio, flight time, jump height, peak
//!   contact force per person, the DLFs ([`crate::engineering::jumping::dlfs`]) and the drop-out ratio: the
//!   DLFs on this structure over the same jumper's on a rigid floor;
//! - **the regime** (bobbing, period-n jumping, chaotic with its Lyapunov exponent,
//!   [`crate::analysis::lyapunov`]) and the physical admissibility (peak force, leg
//!   compression);
//! - **checks** against limits ([`Limit`]), each a setting with a default taken from published
//!   guidance, and the source named, as pass/fail with the margin.
//!
//! ## The event
//! The scenario's `[run]` transient (in forcing periods) is simulated first, then the assessed
//! window of `duration_s` seconds. The weighting filters start `lead_s` seconds before the window
//! (the end of the transient), so the window sees them settled. Acceleration is sampled at
//! `sample_rate_hz` (at least [`crate::engineering::vibration::MIN_SAMPLE_RATE_HZ`]) on the exact flow, raised
//! to [`SAMPLES_PER_CYCLE`] samples per cycle of the highest frequency present (the modes, the
//! forcing's harmonics) where that is more, with a warning that says so.
//!
//! ## The sweep
//! [`sweep`] repeats the assessment (without time histories) at each value of a scenario
//! parameter (`jump_hz`, `structure_hz`, any model parameter by name), in parallel and in the
//! order of the values. A group's actuator stays as the scenario gives it (a `jump = {...}` is
//! calibrated once, at the scenario's rate).

use crate::analysis::classify::CHAOS_THRESHOLD;
use crate::analysis::lyapunov::spectrum;
use crate::analysis::section::periodicity;
use crate::analysis::simulate::{HybridPeriodStats, HybridRun, WINDOW_WITHOUT_PERIOD};
use crate::engine::system::{Hybrid, Mode};
use crate::engine::watch::Watch;
use crate::engineering::jumping::{Dlfs, dlfs, drop_out};
use crate::engineering::scenario::Scenario;
use crate::engineering::vibration::{self, MIN_SAMPLE_RATE_HZ, Weighting};
use crate::error::{Error, Result};
use crate::models::jumper_structure::{CoupledParams, Group, JumperStructure, Structure};
use nalgebra::{Complex, DMatrix};
use rayon::prelude::*;
use serde::Serialize;

/// How an assessment is run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AssessOptions {
    /// The assessed window, s (default 60).
    pub duration_s: f64,
    /// The weighting filters' lead-in before the window, s (default 10; cut to the transient).
    pub lead_s: f64,
    /// Sample rate of the acceleration, Hz (default 1000; at least 800).
    pub sample_rate_hz: f64,
    /// The window of the running RMS, s (default 1).
    pub rms_window_s: f64,
    /// DLF harmonics reported (default 3).
    pub harmonics: u32,
    /// The limits checked ([`Limit::defaults`]).
    pub limits: Vec<Limit>,
}

impl Default for AssessOptions {
    fn default() -> Self {
        AssessOptions {
            duration_s: 60.0,
            lead_s: 10.0,
            sample_rate_hz: 1000.0,
            rms_window_s: 1.0,
            harmonics: 3,
            limits: Limit::defaults(),
        }
    }
}

impl AssessOptions {
    /// Checks every setting, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, value: f64, requirement: &str| Error::InvalidKey {
            key: key.into(),
            value,
            requirement: requirement.into(),
        };
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 1e5) {
            return Err(bad(
                "duration_s",
                self.duration_s,
                "the assessed duration must lie in (0, 1e5] s",
            ));
        }
        if !(self.lead_s.is_finite() && self.lead_s >= 0.0 && self.lead_s <= 1e4) {
            return Err(bad(
                "lead_s",
                self.lead_s,
                "the filters' lead-in must lie in [0, 1e4] s",
            ));
        }
        if !(self.sample_rate_hz.is_finite()
            && self.sample_rate_hz >= MIN_SAMPLE_RATE_HZ
            && self.sample_rate_hz <= 1e5)
        {
            return Err(bad(
                "sample_rate_hz",
                self.sample_rate_hz,
                "the sample rate must lie in [800, 1e5] Hz (the weightings need 800)",
            ));
        }
        if !(self.rms_window_s.is_finite() && self.rms_window_s > 0.0) {
            return Err(bad(
                "rms_window_s",
                self.rms_window_s,
                "the running-RMS window must be > 0 s",
            ));
        }
        if self.rms_window_s > self.duration_s {
            return Err(bad(
                "rms_window_s",
                self.rms_window_s,
                "the running-RMS window must not exceed the assessed duration",
            ));
        }
        if self.harmonics == 0 || self.harmonics > 16 {
            return Err(bad(
                "harmonics",
                f64::from(self.harmonics),
                "report 1 to 16 DLF harmonics",
            ));
        }
        for l in &self.limits {
            if !l.accepts(l.value) {
                return Err(bad(&l.key, l.value, l.requirement()));
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Limits.
// ---------------------------------------------------------------------------------------------

/// What a limit bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// The largest running RMS (window [`AssessOptions::rms_window_s`]) of the structure's
    /// acceleration with a weighting (`None`: unweighted), m/s^2.
    MaxRunningRms(Option<Weighting>),
    /// The peak acceleration of the structure, in %g.
    PeakAccelerationPercentG,
    /// The vibration dose value over the window with a weighting, m/s^1.75.
    Vdv(Option<Weighting>),
    /// The empty structure's natural frequency, Hz (a lower bound).
    EmptyFrequencyHz,
    /// The most compressive contact force per person over all groups, `f_min = min_k min f_k`,
    /// body weights (negative: compression; a lower bound).
    FMin,
}

impl Quantity {
    /// Whether the limit is a lower bound (the value must be at least the limit).
    pub fn lower_bound(self) -> bool {
        matches!(self, Quantity::EmptyFrequencyHz | Quantity::FMin)
    }

    /// Whether the quantity is a point's (the vibration of the structure where people stand):
    /// with several modes it is checked at every point, the others once.
    pub fn point_wise(self) -> bool {
        !matches!(self, Quantity::EmptyFrequencyHz | Quantity::FMin)
    }

    /// `>=` for a lower bound, `<=` for an upper one: how a report writes the check.
    pub fn relation(self) -> &'static str {
        if self.lower_bound() { ">=" } else { "<=" }
    }

    /// The unit of the quantity.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::MaxRunningRms(_) => "m/s^2",
            Quantity::PeakAccelerationPercentG => "%g",
            Quantity::Vdv(_) => "m/s^1.75",
            Quantity::EmptyFrequencyHz => "Hz",
            Quantity::FMin => "bw",
        }
    }
}

/// A limit: a setting with a default taken from published guidance, and its source.
///
/// Serialised (docs/conventions.md) as `{key, limit, bound, unit, meaning, source}`: `bound` is
/// `max` (`observed <= limit`) or `min` (`observed >= limit`), `unit` the quantity's.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// The key that sets it (`--limit KEY=VALUE`).
    pub key: String,
    /// What it bounds.
    pub quantity: Quantity,
    /// The limit, in the quantity's unit.
    pub value: f64,
    /// What the limit means.
    pub meaning: String,
    /// Where the default comes from, and how far it was checked.
    pub source: String,
}

impl Limit {
    /// The default limits.
    ///
    /// The values are those of the guidance named in each [`Limit::source`], as the
    /// vibration-serviceability literature quotes them; they were not checked against the printed
    /// documents here, and each report says so. Set them to the values of the governing
    /// document of a project (`--limit KEY=VALUE`).
    pub fn defaults() -> Vec<Limit> {
        vec![
            Limit {
                key: "wddot_wb_rms1s_max_m_s2".into(),
                quantity: Quantity::MaxRunningRms(Some(Weighting::Wb)),
                value: 1.27,
                meaning: "largest 1-s running RMS of the Wb-weighted vertical acceleration: the \
                          upper bound of response level C, above which the crowd is expected to \
                          report discomfort (levels A-E at 0.35, 0.74, 1.27, 2.12 m/s^2)"
                    .into(),
                source: "IStructE/DCLG/DCMS (2008), Dynamic performance requirements for \
                         permanent grandstands subject to crowd action; values as quoted in the \
                         literature, not checked against the printed guide"
                    .into(),
            },
            Limit {
                key: "wddot_absmax_pct_g".into(),
                quantity: Quantity::PeakAccelerationPercentG,
                value: 5.0,
                meaning: "peak acceleration for a lively concert or sports event (2 %g dancing \
                          and dining, 6 %g jumping exercises only)"
                    .into(),
                source: "NBC Canada User's Guide, Commentary on floor vibrations from rhythmic \
                         activities; AISC Design Guide 11 (Murray, Allen & Ungar); values as \
                         quoted in the literature, not checked against the printed guides"
                    .into(),
            },
            Limit {
                key: "structure_hz".into(),
                quantity: Quantity::EmptyFrequencyHz,
                value: 8.4,
                meaning: "vertical natural frequency of the empty structure above which the \
                          synchronised-crowd (dance) load case need not be considered"
                    .into(),
                source: "BS 6399-1:1996 (superseded by the Eurocodes), as reported by Littler \
                         in Dynamic Loading and Design of Structures (ch. 'Dynamic loads from \
                         crowds'); not checked against the printed standard"
                    .into(),
            },
            Limit {
                key: "f_min".into(),
                quantity: Quantity::FMin,
                value: -5.0,
                meaning: "most compressive contact force per person (f_min >= -5 body \
                          weights): beyond it the motion is not physically admissible (the \
                          model's limit, [run] f_limit)"
                    .into(),
                source:
                    "the paper's admissibility limit (docs/model.md); not a design-guidance limit"
                        .into(),
            },
        ]
    }

    /// The limit keys before docs/conventions.md, each with its key now and the factor from
    /// the old value to the new: `rms_1s_wb` is `wddot_wb_rms1s_max_m_s2`, `peak_accel_pct_g`
    /// is `wddot_absmax_pct_g`, `empty_hz` is `structure_hz` (factor 1), and `peak_force_bw = F`
    /// (the largest compression, positive) is `f_min = -F` (factor -1).
    pub const RENAMED: [(&'static str, &'static str, f64); 4] = [
        ("rms_1s_wb", "wddot_wb_rms1s_max_m_s2", 1.0),
        ("peak_accel_pct_g", "wddot_absmax_pct_g", 1.0),
        ("empty_hz", "structure_hz", 1.0),
        ("peak_force_bw", "f_min", -1.0),
    ];

    /// The key now and the value in its unit for an old key ([`Limit::RENAMED`]) and its
    /// value, or `None` for a key that was not renamed.
    pub fn renamed(key: &str, value: f64) -> Option<(&'static str, f64)> {
        Limit::RENAMED
            .iter()
            .find(|(old, _, _)| *old == key)
            .map(|&(_, new, factor)| (new, factor * value))
    }

    /// Whether `value` is a valid value of this limit: finite, positive, or for the force's
    /// lower bound `f_min` negative (a compression).
    pub fn accepts(&self, value: f64) -> bool {
        value.is_finite()
            && match self.quantity {
                Quantity::FMin => value < 0.0,
                _ => value > 0.0,
            }
    }

    /// What [`Limit::accepts`] requires, in words.
    fn requirement(&self) -> &'static str {
        match self.quantity {
            Quantity::FMin => {
                "the force limit f_min must be a negative finite number (body weights)"
            }
            _ => "a limit must be a positive finite number",
        }
    }

    /// Sets limit `key` to `value` in `limits` (an unknown key is an error naming the known
    /// ones; an old key of [`Limit::RENAMED`] sets its new key, its value converted).
    pub fn set(limits: &mut [Limit], key: &str, value: f64) -> Result<()> {
        let known: Vec<String> = limits.iter().map(|l| l.key.clone()).collect();
        let asked = key;
        let (key, value) = Limit::renamed(key, value).unwrap_or((key, value));
        match limits.iter_mut().find(|l| l.key == key) {
            Some(l) => {
                if !l.accepts(value) {
                    return Err(Error::InvalidKey {
                        key: asked.into(),
                        value,
                        requirement: l.requirement().into(),
                    });
                }
                l.value = value;
                Ok(())
            }
            None => Err(Error::InvalidKey {
                key: key.into(),
                value,
                requirement: format!(
                    "no such limit; the limits are {} (formerly {})",
                    known.join(", "),
                    Limit::RENAMED.map(|(old, _, _)| old).join(", ")
                ),
            }),
        }
    }
}

impl Limit {
    /// `max` for an upper bound (`observed <= limit`), `min` for a lower one.
    pub fn bound(&self) -> &'static str {
        if self.quantity.lower_bound() {
            "min"
        } else {
            "max"
        }
    }
}

impl Serialize for Limit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut m = s.serialize_struct("Limit", 6)?;
        m.serialize_field("key", &self.key)?;
        m.serialize_field("limit", &self.value)?;
        m.serialize_field("bound", self.bound())?;
        m.serialize_field("unit", self.quantity.unit())?;
        m.serialize_field("meaning", &self.meaning)?;
        m.serialize_field("source", &self.source)?;
        m.end()
    }
}

impl Serialize for Check {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let l = &self.limit;
        let mut m = s.serialize_struct("Check", 9)?;
        m.serialize_field("key", &l.key)?;
        m.serialize_field("observed", &self.value)?;
        m.serialize_field("limit", &l.value)?;
        m.serialize_field("bound", l.bound())?;
        m.serialize_field("unit", l.quantity.unit())?;
        m.serialize_field("pass", &self.pass)?;
        m.serialize_field("margin", &self.margin)?;
        m.serialize_field("meaning", &l.meaning)?;
        m.serialize_field("source", &l.source)?;
        m.end()
    }
}

/// A limit checked.
///
/// Serialised (docs/conventions.md) flat as `{key, observed, limit, bound, unit, pass, margin,
/// meaning, source}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// The limit.
    pub limit: Limit,
    /// The assessed value, in the limit's unit.
    pub value: f64,
    /// Within the limit.
    pub pass: bool,
    /// The margin as a fraction of the limit: `(limit - value) / |limit|` for an upper bound,
    /// `(value - limit) / |limit|` for a lower one (negative: failed).
    pub margin: f64,
}

impl Check {
    /// Checks `value` against `limit`.
    pub fn new(limit: &Limit, value: f64) -> Check {
        let margin = if limit.quantity.lower_bound() {
            (value - limit.value) / limit.value.abs()
        } else {
            (limit.value - value) / limit.value.abs()
        };
        Check {
            limit: limit.clone(),
            value,
            pass: margin >= 0.0,
            margin,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Modes.
// ---------------------------------------------------------------------------------------------

/// One mode of a linear system: natural frequency, damping ratio and the structure's share.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeInfo {
    /// Natural frequency `|lambda| f_1`, Hz.
    pub natural_hz: f64,
    /// Damped frequency `Im(lambda) f_1`, Hz.
    pub damped_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|`.
    pub damping_ratio: f64,
    /// The structure's share of the mode's kinetic energy: `|w|^2 / (|w|^2 + sum mu_k |u_k|^2)`
    /// of the eigenvector (`u_k = z_k + phi_k w`, each person's absolute displacement).
    pub structure_share: f64,
}

/// The empty and the occupied structure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Modes {
    /// The empty structure's mode (the scenario's `structure.natural_hz`, `damping_ratio`).
    pub empty: ModeInfo,
    /// The oscillatory modes of the occupied structure (everybody in contact, people as
    /// spring-dampers), by natural frequency.
    pub occupied: Vec<ModeInfo>,
    /// The structure's mode among `occupied`: the empty structure's mode followed as the crowd
    /// is added (continuous in the mass ratios; the largest structure share only where it
    /// cannot be followed).
    pub structure_mode: usize,
    /// Real (overdamped) eigenvalues of the occupied system, `1/s`.
    pub overdamped_rates: Vec<f64>,
    /// The crowd's added mass: `M ((f_empty / f_occupied)^2 - 1)`, kg (negative if the crowd
    /// stiffens the mode).
    pub added_mass_kg: f64,
    /// The crowd's added damping: `zeta_occupied - zeta_empty`.
    pub added_damping: f64,
}

/// The modes of the structure of `params` empty and occupied (everybody in contact), with
/// frequencies in Hz for the reference person's natural frequency `f1_hz` and the modal mass
/// `modal_mass_kg`.
pub fn modes(params: &CoupledParams, f1_hz: f64, modal_mass_kg: f64) -> Result<Modes> {
    let sys = JumperStructure::new(params.clone())?;
    let kk = params.groups.len();
    let all: Mode = (1u64 << kk) - 1;
    let a = sys.mode_spec(all).a;
    let n = a.nrows();
    let eig = crate::engineering::modes::occupied_eigenvalues(&a).ok_or_else(no_convergence)?;
    let ac: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
    let mut occupied = Vec::new();
    let mut lambdas: Vec<Complex<f64>> = Vec::new();
    let mut overdamped = Vec::new();
    let scale = a.norm().max(1.0);
    for l in eig.iter() {
        if l.im.abs() <= 1e-12 * scale {
            overdamped.push(l.re * 2.0 * std::f64::consts::PI * f1_hz);
            continue;
        }
        if l.im < 0.0 {
            continue;
        }
        // The eigenvector: the right singular vector of the smallest singular value.
        let m = &ac - DMatrix::<Complex<f64>>::identity(n, n) * *l;
        let svd = m.svd(false, true);
        let v_t = svd.v_t.ok_or_else(|| Error::UnsolvableMode {
            model: "jumper-structure",
            mode: all,
            reason: "the SVD gave no eigenvector of the occupied structure".into(),
        })?;
        let (imin, _) =
            svd.singular_values
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (i, s)| if *s < b.1 { (i, *s) } else { b },
                );
        let v: Vec<Complex<f64>> = v_t.row(imin).iter().map(|c| c.conj()).collect();
        let w = v[2 * kk];
        let mut people = 0.0;
        for (k, g) in params.groups.iter().enumerate() {
            let u = v[2 * k] + w * g.phi;
            people += g.mu * u.norm_sqr();
        }
        let share = w.norm_sqr() / (w.norm_sqr() + people);
        let mag = l.norm();
        lambdas.push(*l);
        occupied.push(ModeInfo {
            natural_hz: mag * f1_hz,
            damped_hz: l.im * f1_hz,
            damping_ratio: -l.re / mag,
            structure_share: share,
        });
    }
    let mut order: Vec<usize> = (0..occupied.len()).collect();
    order.sort_by(|&i, &j| occupied[i].natural_hz.total_cmp(&occupied[j].natural_hz));
    let occupied: Vec<ModeInfo> = order.iter().map(|&i| occupied[i]).collect();
    let lambdas: Vec<Complex<f64>> = order.iter().map(|&i| lambdas[i]).collect();
    overdamped.sort_by(f64::total_cmp);
    // The structure's mode: the empty structure's eigenvalue followed as the crowd is added
    // (continuous in the mass ratios); where it cannot be followed (an overdamped structure, an
    // eigenvalue that becomes real on the way), the mode with the largest structure share.
    let largest_share = || {
        occupied
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |b, (i, m)| {
                if m.structure_share > b.1 {
                    (i, m.structure_share)
                } else {
                    b
                }
            })
            .0
    };
    let structure_mode = match followed_structure_eigenvalue(params)? {
        Some(l) if !lambdas.is_empty() => {
            let d = |i: usize| (lambdas[i] - l).norm();
            (0..lambdas.len())
                .min_by(|&i, &j| d(i).total_cmp(&d(j)))
                .unwrap_or(0)
        }
        _ => largest_share(),
    };
    let beta = params.structure.beta;
    let zeta = params.structure.zeta;
    let empty = ModeInfo {
        natural_hz: beta * f1_hz,
        damped_hz: beta * (1.0 - zeta * zeta).max(0.0).sqrt() * f1_hz,
        damping_ratio: zeta,
        structure_share: 1.0,
    };
    let (added_mass_kg, added_damping) = match occupied.get(structure_mode) {
        Some(s) => (
            modal_mass_kg * ((empty.natural_hz / s.natural_hz).powi(2) - 1.0),
            s.damping_ratio - zeta,
        ),
        None => (f64::NAN, f64::NAN),
    };
    Ok(Modes {
        empty,
        occupied,
        structure_mode,
        overdamped_rates: overdamped,
        added_mass_kg,
        added_damping,
    })
}

/// The error of an occupied structure whose eigenvalues did not converge (the bounded Schur
/// form of [`crate::engineering::modes::occupied_eigenvalues`]).
fn no_convergence() -> Error {
    Error::UnsolvableMode {
        model: "jumper-structure",
        mode: 0,
        reason: "the eigenvalues of the occupied structure did not converge".into(),
    }
}

/// The eigenvalue of the structure's mode of the occupied structure (everybody in contact):
/// the empty structure's `lambda_0 = -zeta beta + i beta sqrt(1 - zeta^2)` at mass ratios
/// `s mu_k`, followed from `s = 0` to `s = 1` by the nearest eigenvalue of the all-contact
/// matrix `A(s)` to the linear extrapolation of the last two, in steps halved until the nearest
/// is at most a third as far as the next (so the path cannot jump to a crowd mode), down to
/// `1e-6`. `None` for an overdamped structure (`zeta >= 1`) or where the eigenvalue becomes
/// real on the way.
///
/// The eigenvalues of a real one-parameter family generically do not collide, so the path is
/// continuous and so is the choice: unlike the mode of the largest structure share, which
/// jumps from one branch to another where two modes share the structure alike.
fn followed_structure_eigenvalue(params: &CoupledParams) -> Result<Option<Complex<f64>>> {
    let (beta, zeta) = (params.structure.beta, params.structure.zeta);
    if zeta >= 1.0 {
        return Ok(None);
    }
    let kk = params.groups.len();
    let all: Mode = (1u64 << kk) - 1;
    let eigen_at = |s: f64| -> Result<Vec<Complex<f64>>> {
        let mut q = params.clone();
        for g in &mut q.groups {
            g.mu *= s;
        }
        let sys = JumperStructure::new(q)?;
        Ok(
            crate::engineering::modes::occupied_eigenvalues(&sys.mode_spec(all).a)
                .ok_or_else(no_convergence)?
                .iter()
                .filter(|l| l.im > 0.0)
                .copied()
                .collect(),
        )
    };
    let mut prev = Complex::new(-zeta * beta, beta * (1.0 - zeta * zeta).sqrt());
    let mut slope = Complex::new(0.0, 0.0);
    let (mut s, mut ds) = (0.0_f64, 0.05_f64);
    while s < 1.0 {
        let next = (s + ds).min(1.0);
        let guess = prev + slope * (next - s);
        let eig = eigen_at(next)?;
        let mut d: Vec<(f64, Complex<f64>)> =
            eig.iter().map(|l| ((l - guess).norm(), *l)).collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        let Some(&(d0, l)) = d.first() else {
            return Ok(None);
        };
        let clear = d.get(1).is_none_or(|&(d1, _)| d0 <= d1 / 3.0);
        if !clear && ds > 1e-6 {
            ds *= 0.5;
            continue;
        }
        slope = (l - prev) / (next - s);
        prev = l;
        s = next;
        if clear && d0 <= 1e-3 * l.norm() {
            ds = (2.0 * ds).min(0.1);
        }
    }
    Ok(Some(prev))
}

// ---------------------------------------------------------------------------------------------
// The assessment.
// ---------------------------------------------------------------------------------------------

/// The structure's vibration over the assessed window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vibration {
    /// Largest `|displacement|` from the static position with the crowd standing, mm.
    #[serde(rename = "w_dyn_absmax_mm")]
    pub peak_displacement_mm: f64,
    /// Largest `|acceleration|`, m/s^2.
    #[serde(rename = "wddot_absmax_m_s2")]
    pub peak_acceleration: f64,
    /// The same in %g.
    #[serde(rename = "wddot_absmax_pct_g")]
    pub peak_acceleration_percent_g: f64,
    /// RMS acceleration over the window, unweighted, m/s^2.
    #[serde(rename = "wddot_rms_m_s2")]
    pub rms: f64,
    /// Largest running RMS, unweighted, m/s^2.
    #[serde(rename = "wddot_rms1s_max_m_s2")]
    pub max_rms: f64,
    /// Time of it, s from `tau = 0` (as every `t_s`; the window starts at `transient` periods).
    #[serde(rename = "wddot_rms1s_max_t_s")]
    pub max_rms_time_s: f64,
    /// Largest running RMS, `Wb`-weighted, m/s^2.
    #[serde(rename = "wddot_wb_rms1s_max_m_s2")]
    pub max_rms_wb: f64,
    /// Largest running RMS, `Wk`-weighted, m/s^2.
    #[serde(rename = "wddot_wk_rms1s_max_m_s2")]
    pub max_rms_wk: f64,
    /// Vibration dose value over the window, unweighted, m/s^1.75.
    #[serde(rename = "wddot_vdv_m_s1_75")]
    pub vdv: f64,
    /// The same, `Wb`-weighted.
    #[serde(rename = "wddot_wb_vdv_m_s1_75")]
    pub vdv_wb: f64,
    /// The same, `Wk`-weighted.
    #[serde(rename = "wddot_wk_vdv_m_s1_75")]
    pub vdv_wk: f64,
}

/// One group's jump over the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupReport {
    /// The group's name (or `group k`).
    pub name: String,
    /// People in the group.
    pub people: u32,
    /// Contact time over total time.
    pub contact_ratio: f64,
    /// Flight time per jumping period, s.
    pub flight_time_s: f64,
    /// Take-offs per forcing period.
    pub take_offs_per_period: f64,
    /// Highest centre of mass above standing, mm.
    pub jump_height_mm: f64,
    /// The most compressive contact force per person, `f_min_n = m_k g f_min`, N: negative, the
    /// force on the structure upward positive (docs/conventions.md, rule 5).
    pub f_min_n: f64,
    /// The same in body weights, `f_min = min f_k` (negative).
    pub f_min: f64,
    /// DLFs on this structure, body weights (harmonics 1..).
    pub dlfs: Vec<f64>,
    /// The same jumper's DLFs on a rigid floor.
    pub rigid_dlfs: Vec<f64>,
    /// `dlfs / rigid_dlfs` per harmonic (NaN where the rigid DLF is 0).
    pub drop_out: Vec<f64>,
    /// The motion is admissible (peak force and leg compression within the `[run]` limits).
    pub admissible: bool,
    /// Lowest relative displacement `z_k` (leg compression), mm.
    #[serde(rename = "z_min_mm")]
    pub min_relative_mm: f64,
}

/// The regime of the crowd over the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegimeReport {
    /// `bobbing`, `P<n>` (period-n jumping), `chaotic`, `long-period` or `airborne`.
    #[serde(rename = "regime")]
    pub label: String,
    /// Periodicity of the Poincare points (0: none up to 64).
    pub period: usize,
    /// The largest Lyapunov exponent per forcing period (NaN without a common period).
    pub lambda1: f64,
    /// Its standard error.
    pub lambda1_stderr: f64,
}

/// The time histories of the window (for the figures and `time_history.csv`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Histories {
    /// Time `tau / omega` from `tau = 0`, s (the window starts at `transient` periods).
    pub t_s: Vec<f64>,
    /// Structure displacement from the crowd-standing static position, mm.
    pub displacement_mm: Vec<f64>,
    /// Structure acceleration, m/s^2.
    pub acceleration: Vec<f64>,
    /// 1-s running RMS of the `Wb`-weighted acceleration (trailing window), m/s^2.
    pub rms_wb: Vec<f64>,
    /// The crowd's total force on the structure, kN (static weight included).
    pub crowd_force_kn: Vec<f64>,
}

/// An assessment of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assessment {
    /// The scenario's title.
    pub title: Option<String>,
    /// The scenario's file.
    #[serde(rename = "scenario")]
    pub file: String,
    /// The options used.
    pub options: AssessOptions,
    /// The base (jumping) rate, Hz.
    pub rate_hz: f64,
    /// Forcing periods simulated before the window.
    #[serde(rename = "transient")]
    pub transient_periods: u64,
    /// Forcing periods (or windows of `2 pi`) in the window.
    pub periods: u64,
    /// The forcing period (or window of `2 pi`), s.
    pub period_s: f64,
    /// Forcing periods of lead-in for the weighting filters (the end of the transient).
    pub lead_periods: u64,
    /// Time step of the samples, s.
    pub dt_s: f64,
    /// The modes.
    pub modes: Modes,
    /// The structure's vibration.
    pub vibration: Vibration,
    /// Each group's jump.
    pub groups: Vec<GroupReport>,
    /// The regime (flat in the JSON: `regime`, `period`, `lambda1`, `lambda1_stderr`).
    #[serde(flatten)]
    pub regime: RegimeReport,
    /// Every group admissible.
    pub admissible: bool,
    /// The limits checked.
    pub checks: Vec<Check>,
    /// The scenario's values outside the literature's typical ranges
    /// ([`Scenario::warnings`]), then the assessment's own (a sample rate raised), one line
    /// each; absent from the JSON when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// The scenario's SI inputs with the non-dimensional values beside them
    /// ([`Scenario::describe`]).
    #[serde(rename = "describe")]
    pub scenario: String,
    /// The time histories (not serialised: `time_history.csv`).
    #[serde(skip)]
    pub histories: Histories,
}

/// How the window is laid out for a model.
pub(crate) struct Plan {
    /// Forcing period (or window) in `tau`.
    pub(crate) period: f64,
    /// The same in s.
    pub(crate) period_s: f64,
    pub(crate) transient: u64,
    pub(crate) lead: u64,
    pub(crate) periods: u64,
    pub(crate) samples_per_period: u32,
}

/// Most values of one [`sweep`]: at about 50 ms of a core each, 100 000 values are over an hour
/// on this project's 2-core machine, and their rows about 100 MB.
pub const MAX_SWEEP_VALUES: usize = 100_000;

/// Samples per cycle of the highest frequency in the structure's motion: its peaks are then
/// sampled within `1 - cos(pi / 20)` (1.2 %) of their height, and nothing aliases into the
/// weighted RMS.
pub const SAMPLES_PER_CYCLE: f64 = 20.0;

/// The highest frequency in the structure's motion, Hz, and what it is: the empty structure's
/// mode, each occupied mode ([`Modes`]), each harmonic of an actuator (`n` times its group's
/// rate) and of the shaker.
fn highest_frequency(sys: &JumperStructure, modes: &Modes, f1_hz: f64) -> (f64, String) {
    let p = sys.params();
    let mut top = (
        modes.empty.damped_hz,
        "the empty structure's mode".to_string(),
    );
    let mut consider = |hz: f64, what: String| {
        if hz > top.0 {
            top = (hz, what);
        }
    };
    for (i, m) in modes.occupied.iter().enumerate() {
        consider(m.damped_hz, format!("occupied mode {}", i + 1));
    }
    for (k, g) in p.groups.iter().enumerate() {
        for h in &g.actuator {
            let hz = f64::from(h.n) * p.omega * sys.rates()[k] * f1_hz;
            consider(
                hz,
                format!("harmonic {} of group {}'s actuator", h.n, k + 1),
            );
        }
    }
    for h in &p.shaker {
        consider(
            f64::from(h.n) * p.omega * f1_hz,
            format!("harmonic {} of the shaker", h.n),
        );
    }
    top
}

fn plan(
    sc: &Scenario,
    sys: &JumperStructure,
    opts: &AssessOptions,
    modes: &Modes,
    notes: &mut Vec<String>,
) -> Result<Plan> {
    let top = highest_frequency(sys, modes, sc.si.reference_hz());
    plan_for(sc, sys.period(), opts, top, notes)
}

/// The window's layout for a model of stroboscopic period `period` (else windows of `2 pi`)
/// whose fastest motion is `(f_max Hz, what it is)`: the transient, the lead-in, the periods of
/// `duration_s` and the samples per period at `sample_rate_hz`, raised (with a note) to
/// [`SAMPLES_PER_CYCLE`] of `f_max`.
pub(crate) fn plan_for(
    sc: &Scenario,
    period: Option<f64>,
    opts: &AssessOptions,
    (f_max, what): (f64, String),
    notes: &mut Vec<String>,
) -> Result<Plan> {
    let period = period.unwrap_or(WINDOW_WITHOUT_PERIOD);
    let period_s = sc.si.seconds(period);
    let transient = sc.run.transient;
    let periods = ((opts.duration_s / period_s).ceil() as u64).max(2);
    let lead = ((opts.lead_s / period_s).ceil() as u64).min(transient);
    // The rate asked for, raised where it would not resolve the fastest motion present.
    let needed = SAMPLES_PER_CYCLE * f_max;
    let rate = if needed > opts.sample_rate_hz {
        notes.push(format!(
            "the sample rate is raised from {} Hz to {} Hz, {SAMPLES_PER_CYCLE} samples per cycle of the highest frequency present ({:.4} Hz, {what}), so that nothing aliases",
            opts.sample_rate_hz,
            needed.ceil(),
            f_max
        ));
        needed.ceil()
    } else {
        opts.sample_rate_hz
    };
    let spp = (rate * period_s).ceil();
    if !(spp.is_finite() && spp <= f64::from(crate::analysis::simulate::MAX_SAMPLES_PER_PERIOD)) {
        return Err(Error::InvalidKey {
            key: "sample_rate_hz".into(),
            value: rate,
            requirement: "too many samples per forcing period".into(),
        });
    }
    let total = (periods + lead) as f64 * spp;
    if total > crate::analysis::simulate::MAX_SAMPLES as f64 {
        return Err(Error::InvalidKey {
            key: "duration_s".into(),
            value: opts.duration_s,
            requirement: format!(
                "the window needs {total:.0} samples, more than {}",
                crate::analysis::simulate::MAX_SAMPLES
            ),
        });
    }
    Ok(Plan {
        period,
        period_s,
        transient,
        lead,
        periods,
        samples_per_period: spp as u32,
    })
}

/// The same jumper as group `k` of `params` (jumping at `rate` times the base rate) on a rigid
/// floor: `mu = 0`, the structure decoupled.
fn rigid_twin(params: &CoupledParams, k: usize, rate: f64) -> Result<JumperStructure> {
    let p = params;
    let g = &p.groups[k];
    JumperStructure::with_rates(
        CoupledParams {
            omega: p.omega,
            structure: Structure {
                beta: 1.0,
                zeta: 0.05,
            },
            groups: vec![Group {
                mu: 0.0,
                phi: 1.0,
                ..g.clone()
            }],
            shaker: Vec::new(),
        },
        vec![rate],
    )
}

/// Samples of the structure on the grid `tau0 + j dt`, `j < n`, from the exact flow of each
/// segment: `w''` always, `w` always, the time and the crowd force for the histories.
struct Sampler<'a> {
    sys: &'a JumperStructure,
    tau0: f64,
    dt: f64,
    n: usize,
    x: Vec<f64>,
    tau: Vec<f64>,
    w: Vec<f64>,
    acc: Vec<f64>,
    force: Vec<f64>,
    histories: bool,
}

impl crate::engine::propagate::HybridObserver<crate::engine::linear::LinearFlow> for Sampler<'_> {
    fn segment(&mut self, flow: &crate::engine::linear::LinearFlow, _a: f64, b: f64) {
        use crate::engine::system::ModeFlow;
        let kk = self.sys.params().groups.len();
        while self.acc.len() < self.n {
            let tau = self.tau0 + self.acc.len() as f64 * self.dt;
            if tau > b {
                break;
            }
            flow.state(tau, &mut self.x);
            self.acc
                .push(self.sys.w_accel(flow.contact(), tau, &self.x));
            self.w.push(self.x[2 * kk]);
            if self.histories {
                self.tau.push(tau);
                self.force.push(self.sys.crowd_force(tau, &self.x));
            }
        }
    }
}

/// `x` advanced from `(tau0, x0)` to `tau1`.
fn advance(sys: &JumperStructure, tau0: f64, x0: &[f64], tau1: f64) -> Result<Vec<f64>> {
    let mut prop = crate::engine::propagate::HybridPropagator::new(sys.clone(), tau0, x0)?;
    prop.advance(tau1, &mut (), None)?;
    Ok(prop.x().to_vec())
}

/// Assesses scenario `sc` ([`AssessOptions`]; module docs), with the time histories.
///
/// A scenario of several modes is assessed by [`crate::engineering::modes::assess`]; here it is
/// refused in one line ([`Scenario::model`]).
///
/// `watch` is checked before every forcing period of the propagations (the run, the Lyapunov
/// exponent's, the rigid twins') and between the stages (modes, run, vibration, groups,
/// regime): [`Error::Cancelled`] once it asks to stop.
pub fn assess(sc: &Scenario, opts: &AssessOptions, watch: &dyn Watch) -> Result<Assessment> {
    assess_model(sc, &sc.model()?, opts, true, watch)
}

/// The assessment of a scenario of either kind ([`assess_scenario`]): one mode on the one-mode
/// engine ([`Assessment`]), or several modes, or a crowd the one-mode engine cannot decompose,
/// on the crowd engine ([`crate::engineering::modes::ModalAssessment`]). Serialised as the
/// assessment it holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ScenarioAssessment {
    /// One mode, the one-mode engine.
    One(Box<Assessment>),
    /// Several modes (or the one-mode engine's fall-back), the crowd engine.
    Modes(Box<crate::engineering::modes::ModalAssessment>),
}

/// Assesses scenario `sc` on the engine that solves it, as `saltus assess`, Python's `assess`
/// and `saltus explore` do: [`assess`] for one mode, [`crate::engineering::modes::assess`] for
/// several; where the one-mode engine cannot decompose a contact set
/// ([`Error::UnsolvableMode`]: repeated or defective structure, such as undamped legs), the
/// crowd engine assesses the same scenario ([`Scenario::on_crowd_engine`]) and the second value
/// says so, one line for the user.
pub fn assess_scenario(
    sc: &Scenario,
    opts: &AssessOptions,
    watch: &dyn Watch,
) -> Result<(ScenarioAssessment, Option<String>)> {
    sc.on_engine_that_solves(
        "assessed",
        |sc| assess(sc, opts, watch).map(|a| ScenarioAssessment::One(Box::new(a))),
        |sc| {
            crate::engineering::modes::assess(sc, opts, watch)
                .map(|a| ScenarioAssessment::Modes(Box::new(a)))
        },
    )
}

/// [`assess`] of `sc` with its model replaced by `sys` (same groups), with or without the time
/// histories.
pub fn assess_model(
    sc: &Scenario,
    sys: &JumperStructure,
    opts: &AssessOptions,
    histories: bool,
    watch: &dyn Watch,
) -> Result<Assessment> {
    opts.validate()?;
    watch.check()?;
    let p = sys.params();
    let kk = p.groups.len();
    let si = &sc.si;
    let modes = modes(p, si.reference_hz(), si.modal_mass_kg)?;
    let mut warnings = sc.warnings();
    let plan = plan(sc, sys, opts, &modes, &mut warnings)?;
    let win = Window::of(&plan);
    // One propagation: the statistics of each period, the samples of the lead-in and the
    // window, and the exact segments of the window for the DLFs.
    let config = crate::analysis::simulate::RunConfig {
        transient: plan.transient - plan.lead,
        periods: plan.lead + plan.periods,
        samples_per_period: 0,
        ..sc.run.config()
    };
    let (r, sampler, log) = propagate(sc, sys, &plan, &config, win.tau_a, histories, watch)?;
    watch.check()?;
    let x_start = if plan.lead > 0 {
        r.poincare[plan.lead as usize - 1].to_vec()
    } else if plan.transient > 0 {
        advance(sys, 0.0, &sc.initial, win.tau_start)?
    } else {
        sc.initial.clone()
    };
    // The acceleration record, lead-in included; the window is `skip..`.
    let acc: Vec<f64> = sampler.acc.iter().map(|a| si.acceleration(*a)).collect();
    if acc.len() < win.skip + 2 {
        return Err(Error::Zero {
            what: "samples of the window",
        });
    }
    let w_static = Scenario::static_equilibrium(p)[2 * kk];
    let (vib, wb) = structure_vibration(&acc, &sampler.w, w_static, &win, si, opts)?;
    watch.check()?;

    let periodic = sys.period().is_some();
    // The periodicity of the window.
    let points = &r.poincare[plan.lead as usize..];
    let period = if periodic {
        periodicity(points, sc.run.tolerance)
    } else {
        0
    };
    // The groups.
    let facts = WindowFacts {
        win: &win,
        plan: &plan,
        period,
        periods: u32::try_from(plan.periods).map_err(|_| Error::InvalidKey {
            key: "duration_s".into(),
            value: opts.duration_s,
            requirement: "too many forcing periods".into(),
        })?,
        kept: &r.periods[plan.lead as usize..],
        admissibility: config.admissibility,
        watch,
    };
    let mut groups = Vec::with_capacity(kk);
    for k in 0..kk {
        watch.check()?;
        groups.push(group_report(sc, sys, k, &log, &facts, opts)?);
    }
    watch.check()?;
    let regime = regime_report(
        sys,
        &r,
        win.tau_start,
        &x_start,
        plan.periods,
        period,
        watch,
    )?;

    let admissible = groups.iter().all(|g| g.admissible);
    // The force limit bounds the largest compression, `-f_min`, body weights.
    let peak_force = groups.iter().map(|g| -g.f_min).fold(0.0, f64::max);
    let checks = check_limits(&opts.limits, &vib, modes.empty.natural_hz, peak_force);
    let histories = if histories {
        window_histories(&sampler, &acc, &wb, w_static, &win, si, opts.rms_window_s)?
    } else {
        Histories::default()
    };

    Ok(Assessment {
        title: sc.input.title.clone(),
        file: sc.file.clone(),
        options: opts.clone(),
        rate_hz: p.omega * si.reference_hz(),
        transient_periods: plan.transient,
        periods: plan.periods,
        period_s: plan.period_s,
        lead_periods: plan.lead,
        dt_s: win.dt,
        modes,
        vibration: vib,
        groups,
        regime,
        admissible,
        checks,
        warnings,
        scenario: sc.describe(),
        histories,
    })
}

/// Where the assessed window lies in `tau`, and its samples.
pub(crate) struct Window {
    /// Start of the lead-in (where the sampling and the weighting filters start),
    /// `(transient - lead) T`.
    pub(crate) tau_a: f64,
    /// Start of the window, `transient T`.
    pub(crate) tau_start: f64,
    /// Its end, `tau_start + periods T`.
    pub(crate) tau_end: f64,
    /// Samples of the lead-in: the window's are `skip..`.
    pub(crate) skip: usize,
    /// Time step of the samples, s: `T_s / spp`.
    pub(crate) dt: f64,
}

impl Window {
    /// The window of `plan`.
    pub(crate) fn of(plan: &Plan) -> Window {
        let tau_start = plan.transient as f64 * plan.period;
        let spp = plan.samples_per_period as usize;
        Window {
            tau_a: (plan.transient - plan.lead) as f64 * plan.period,
            tau_start,
            tau_end: tau_start + plan.periods as f64 * plan.period,
            skip: plan.lead as usize * spp,
            dt: plan.period_s / spp as f64,
        }
    }
}

/// The propagation of an assessment, from the scenario's initial state over `config` (the
/// transient up to the lead-in, then the lead-in and the window): the statistics of each period,
/// the samples on the grid `tau_a + j T / spp` ([`Sampler`]; the time and the crowd force only
/// with `histories`), and the exact segments for the DLFs.
fn propagate<'a>(
    sc: &Scenario,
    sys: &'a JumperStructure,
    plan: &Plan,
    config: &crate::analysis::simulate::RunConfig,
    tau_a: f64,
    histories: bool,
    watch: &dyn Watch,
) -> Result<(
    HybridRun,
    Sampler<'a>,
    crate::engineering::jumping::SegmentLog,
)> {
    let spp = plan.samples_per_period as usize;
    let mut sampler = Sampler {
        sys,
        tau0: tau_a,
        dt: plan.period / spp as f64,
        n: (plan.lead + plan.periods) as usize * spp,
        x: vec![0.0; sys.dim()],
        tau: Vec::new(),
        w: Vec::new(),
        acc: Vec::new(),
        force: Vec::new(),
        histories,
    };
    let mut log = crate::engineering::jumping::SegmentLog::default();
    let r: HybridRun = crate::analysis::simulate::run_with(
        sys,
        0.0,
        &sc.initial,
        config,
        &mut (&mut sampler, &mut log),
        watch,
    )?;
    Ok((r, sampler, log))
}

/// The structure's vibration over the window, from the acceleration record `acc` (m/s^2, lead-in
/// included) and the displacement `w` (non-dimensional; `w_static` with the crowd standing):
/// peaks, RMS, the largest running RMS over `rms_window_s`, the VDVs, unweighted and weighted
/// (`Wb`, `Wk`, each filter run from the start of the lead-in); with the `Wb`-weighted record.
pub(crate) fn structure_vibration(
    acc: &[f64],
    w: &[f64],
    w_static: f64,
    win: &Window,
    si: &crate::engineering::units::SiScale,
    opts: &AssessOptions,
) -> Result<(Vibration, Vec<f64>)> {
    let (skip, dt) = (win.skip, win.dt);
    let window = &acc[skip..];
    let peak = vibration::peak(window, dt)?;
    let mut vib = Vibration {
        peak_displacement_mm: w[skip..]
            .iter()
            .map(|w| si.millimetres(w - w_static).abs())
            .fold(0.0, f64::max),
        peak_acceleration: peak.value,
        peak_acceleration_percent_g: 100.0 * peak.value / si.g,
        rms: vibration::rms(window, dt)?,
        max_rms: 0.0,
        max_rms_time_s: 0.0,
        max_rms_wb: 0.0,
        max_rms_wk: 0.0,
        vdv: vibration::vdv(window, dt)?,
        vdv_wb: 0.0,
        vdv_wk: 0.0,
    };
    let m = vibration::max_running_rms(window, dt, opts.rms_window_s)?;
    vib.max_rms = m.value;
    // `t_s` counts from `tau = 0` in every output (docs/conventions.md): the window starts at
    // `tau_start`, the running RMS's time is from the window's first sample.
    vib.max_rms_time_s = si.seconds(win.tau_start) + m.time;
    let wb = vibration::weight(Weighting::Wb, acc, dt)?;
    let wk = vibration::weight(Weighting::Wk, acc, dt)?;
    vib.max_rms_wb = vibration::max_running_rms(&wb[skip..], dt, opts.rms_window_s)?.value;
    vib.max_rms_wk = vibration::max_running_rms(&wk[skip..], dt, opts.rms_window_s)?.value;
    vib.vdv_wb = vibration::vdv(&wb[skip..], dt)?;
    vib.vdv_wk = vibration::vdv(&wk[skip..], dt)?;
    Ok((vib, wb))
}

/// What each group's report needs of the window.
struct WindowFacts<'a> {
    win: &'a Window,
    plan: &'a Plan,
    /// The periodicity of the window's Poincare points (0: none).
    period: usize,
    /// Forcing periods in the window.
    periods: u32,
    /// The statistics of the window's periods.
    kept: &'a [HybridPeriodStats],
    /// The `[run]` limits of admissibility.
    admissibility: crate::analysis::simulate::Admissibility,
    /// The caller's watch, checked by the rigid twins' propagations.
    watch: &'a dyn Watch,
}

/// Group `k`'s jump over the window: the DLFs on the structure (of one period of the orbit, the
/// last, where the window is periodic; else of the whole window), those of the same jumper on a
/// rigid floor ([`rigid_dlfs`]) and the drop-out ratio, the contact ratio, flight time
/// `(1 - contact ratio) T_s / rate_k`, jump height and peak force, and the admissibility of the
/// lowest `f_k` and `z_k` of the window's periods.
fn group_report(
    sc: &Scenario,
    sys: &JumperStructure,
    k: usize,
    log: &crate::engineering::jumping::SegmentLog,
    facts: &WindowFacts<'_>,
    opts: &AssessOptions,
) -> Result<GroupReport> {
    let si = &sc.si;
    let (win, plan, period) = (facts.win, facts.plan, facts.period);
    let sg = &sc.input.groups[k];
    // A periodic window's DLFs are those of one period of its orbit (its last); else
    // the window's.
    let on: Dlfs = if period > 0 {
        let tau = win.tau_end - period as f64 * plan.period;
        log.dlfs(sys, k, tau, period as u32, opts.harmonics)?
    } else {
        log.dlfs(sys, k, win.tau_start, facts.periods, opts.harmonics)?
    };
    let rigid = rigid_dlfs(
        sc,
        sys.params(),
        sys.rates()[k],
        k,
        win.tau_start,
        facts.periods,
        opts.harmonics,
        facts.watch,
    )?;
    let f_min = facts
        .kept
        .iter()
        .map(|s| s.groups[k].f_min)
        .fold(f64::INFINITY, f64::min);
    let z_min = facts
        .kept
        .iter()
        .map(|s| s.groups[k].z_min)
        .fold(f64::INFINITY, f64::min);
    let adm =
        crate::analysis::simulate::AdmissibilityReport::judge(facts.admissibility, f_min, z_min);
    let jump_period_s = plan.period_s / sys.rates()[k];
    Ok(GroupReport {
        name: sg
            .name
            .clone()
            .unwrap_or_else(|| format!("group {}", k + 1)),
        people: sg.people,
        contact_ratio: on.contact_ratio,
        flight_time_s: (1.0 - on.contact_ratio).max(0.0) * jump_period_s,
        take_offs_per_period: on.take_offs,
        jump_height_mm: si.millimetres(on.jump_height),
        // The floor's push on the person is `-f` ([`crate::engineering::jumping`]): its peak is
        // the most compressive `f`, negated.
        f_min_n: si.person_newtons(k, -on.peak_force),
        f_min: -on.peak_force,
        drop_out: drop_out(&on, &rigid),
        dlfs: on.amplitudes,
        rigid_dlfs: rigid.amplitudes,
        admissible: adm.ok,
        min_relative_mm: si.millimetres(z_min),
    })
}

/// The DLFs of the jumper of group `k` of `params` (at `rate` times the base rate) on a rigid
/// floor ([`rigid_twin`]), started as the group starts (a calibrated jumper on its orbit) with
/// the floor at rest and run to `tau_start`: of one period of its orbit where the rigid floor's
/// motion is periodic (to 16), else of `periods` forcing periods. The one-mode and the
/// several-mode assessments share it (a rigid floor has no modes).
#[allow(clippy::too_many_arguments)]
pub(crate) fn rigid_dlfs(
    sc: &Scenario,
    params: &CoupledParams,
    rate: f64,
    k: usize,
    tau_start: f64,
    periods: u32,
    harmonics: u32,
    watch: &dyn Watch,
) -> Result<Dlfs> {
    let twin = rigid_twin(params, k, rate)?;
    let mut rest = twin.rest_state();
    rest[0] = sc.initial[2 * k];
    rest[1] = sc.initial[2 * k + 1];
    let x_rigid = advance(&twin, 0.0, &rest, tau_start)?;
    let rigid_period = match twin.period() {
        Some(_) => {
            watch.check()?;
            let pts = crate::analysis::section::points(&twin, tau_start, &x_rigid, 16, watch)?;
            periodicity(&pts, sc.run.tolerance)
        }
        None => 0,
    };
    dlfs(
        &twin,
        0,
        tau_start,
        &x_rigid,
        if rigid_period > 0 {
            rigid_period as u32
        } else {
            periods
        },
        harmonics,
    )
}

/// The crowd's regime over the window: the largest Lyapunov exponent per forcing period with
/// its standard error from `x_start` at `tau_start` over `periods` (NaN without a common
/// period), and the label ([`regime_label`]).
fn regime_report(
    sys: &JumperStructure,
    r: &HybridRun,
    tau_start: f64,
    x_start: &[f64],
    periods: u64,
    period: usize,
    watch: &dyn Watch,
) -> Result<RegimeReport> {
    let (lambda1, stderr) = if sys.period().is_some() {
        let s = spectrum(sys, tau_start, x_start, 0, periods, watch)?;
        (s.per_period[0], s.lambda1_stderr)
    } else {
        (f64::NAN, f64::NAN)
    };
    Ok(RegimeReport {
        label: regime_label(&r.summary.regime, lambda1, stderr, period),
        period,
        lambda1,
        lambda1_stderr: stderr,
    })
}

/// The regime's label: the run's own `bobbing` or `airborne`; else `chaotic` where `lambda1`
/// exceeds `max(CHAOS_THRESHOLD, 3 stderr)`, `P<n>` for Poincare periodicity `n`, or
/// `long-period`.
pub(crate) fn regime_label(
    summary_label: &str,
    lambda1: f64,
    stderr: f64,
    period: usize,
) -> String {
    let bar = if stderr.is_finite() {
        CHAOS_THRESHOLD.max(3.0 * stderr)
    } else {
        CHAOS_THRESHOLD
    };
    if summary_label != "bobbing" && summary_label != "airborne" && lambda1 > bar {
        "chaotic".to_string()
    } else if period > 0 && summary_label != "bobbing" && summary_label != "airborne" {
        format!("P{period}")
    } else if summary_label == "bobbing" || summary_label == "airborne" {
        summary_label.to_string()
    } else {
        "long-period".to_string()
    }
}

/// Each limit checked against its quantity: the vibration's, the empty structure's frequency
/// `structure_hz` (its lowest mode's), or the most compressive force of any group,
/// `f_min = -peak_force` (body weights; `peak_force` is the largest compression, positive).
pub(crate) fn check_limits(
    limits: &[Limit],
    vib: &Vibration,
    empty_hz: f64,
    peak_force: f64,
) -> Vec<Check> {
    limits
        .iter()
        .map(|l| {
            let v = match l.quantity {
                Quantity::MaxRunningRms(None) => vib.max_rms,
                Quantity::MaxRunningRms(Some(Weighting::Wb)) => vib.max_rms_wb,
                Quantity::MaxRunningRms(Some(Weighting::Wk)) => vib.max_rms_wk,
                Quantity::PeakAccelerationPercentG => vib.peak_acceleration_percent_g,
                Quantity::Vdv(None) => vib.vdv,
                Quantity::Vdv(Some(Weighting::Wb)) => vib.vdv_wb,
                Quantity::Vdv(Some(Weighting::Wk)) => vib.vdv_wk,
                Quantity::EmptyFrequencyHz => empty_hz,
                Quantity::FMin => -peak_force,
            };
            Check::new(l, v)
        })
        .collect()
}

/// The window's time histories: time from `tau = 0` (s), the structure's displacement from the
/// crowd-standing static position (mm), its acceleration, the running RMS of the `Wb`-weighted
/// acceleration `wb` over `rms_window_s`, and the crowd's force on the structure (kN).
fn window_histories(
    sampler: &Sampler<'_>,
    acc: &[f64],
    wb: &[f64],
    w_static: f64,
    win: &Window,
    si: &crate::engineering::units::SiScale,
    rms_window_s: f64,
) -> Result<Histories> {
    let skip = win.skip;
    let rms = vibration::running_rms(wb, win.dt, rms_window_s)?;
    Ok(Histories {
        t_s: sampler.tau[skip..].iter().map(|t| si.seconds(*t)).collect(),
        displacement_mm: sampler.w[skip..]
            .iter()
            .map(|w| si.millimetres(w - w_static))
            .collect(),
        acceleration: acc[skip..].to_vec(),
        rms_wb: rms[skip..].to_vec(),
        crowd_force_kn: sampler.force[skip..]
            .iter()
            .map(|f| -1e-3 * si.structure_newtons(*f))
            .collect(),
    })
}

// ---------------------------------------------------------------------------------------------
// Sweeps.
// ---------------------------------------------------------------------------------------------

/// One value of an assessment sweep: the steady response there.
///
/// Serialised within its [`Sweep`], as a point of `sweep.json` (docs/conventions.md): `value`
/// the model parameter's value (`model_value`), `si_value` the asked SI parameter's (`value`;
/// `null` when a model parameter was asked), the regime flat, and without the model
/// parameter's name (the sweep's `param`).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The value, in the units asked.
    pub value: f64,
    /// The model parameter set and its non-dimensional value.
    pub parameter: String,
    /// Its non-dimensional value.
    pub model_value: f64,
    /// The base rate there, Hz.
    pub rate_hz: f64,
    /// The occupied structure's mode there, Hz.
    pub occupied_hz: f64,
    /// The structure's vibration.
    pub vibration: Vibration,
    /// Each group's DLFs, body weights.
    pub dlfs: Vec<Vec<f64>>,
    /// Each group's drop-out ratios.
    pub drop_out: Vec<Vec<f64>>,
    /// The regime.
    pub regime: RegimeReport,
    /// Every group admissible.
    pub admissible: bool,
    /// Pass/fail of each limit, in the order of the options' limits.
    pub pass: Vec<bool>,
    /// The warnings of this value beyond the base scenario's ([`Scenario::warnings`], given
    /// when it is loaded): the value outside the typical range of its input
    /// ([`value_warnings`]) and the assessment's own there (a sample rate raised).
    pub warnings: Vec<String>,
}

/// An assessment sweep.
///
/// Serialised (docs/conventions.md) as `param` (the model parameter), `si_param` (the SI
/// parameter asked, `rate_hz` for its alias `jump_hz`; `null` when a model parameter was
/// asked), `limits`, `points` (the rows), `resonances` and `warnings`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The parameter as asked.
    pub parameter: String,
    /// The limits checked.
    pub limits: Vec<Limit>,
    /// The rows, in the order of the values.
    pub rows: Vec<SweepRow>,
    /// For a sweep of the jumping rate (`jump_hz`, `rate_hz`): `(n, rate)` where harmonic `n`
    /// of the rate meets the occupied structure's mode (`f_occupied / n`, Hz, `n = 1..=4`), the
    /// centre of the danger band of the beat.
    pub resonances: Vec<(u32, f64)>,
    /// Each distinct warning of the rows, once, with the values where it holds:
    /// `at jump_hz = 12.6: ...` (in the order of the values).
    pub warnings: Vec<String>,
}

impl Sweep {
    /// The SI parameter asked (`rate_hz` for `jump_hz`), or `None` when the asked parameter is
    /// the model's.
    fn si_param(&self) -> Option<&str> {
        let model = self.rows.first().map(|r| r.parameter.as_str());
        (model != Some(self.parameter.as_str())).then(|| column_name(&self.parameter))
    }
}

impl Serialize for Sweep {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let si = self.si_param();
        let param = self
            .rows
            .first()
            .map_or(column_name(&self.parameter), |r| r.parameter.as_str());
        let points: Vec<SweepPoint<'_>> = self
            .rows
            .iter()
            .map(|r| SweepPoint {
                value: r.model_value,
                si_value: si.map(|_| r.value),
                rate_hz: r.rate_hz,
                occupied_hz: r.occupied_hz,
                vibration: &r.vibration,
                dlfs: &r.dlfs,
                drop_out: &r.drop_out,
                regime: &r.regime,
                admissible: r.admissible,
                pass: &r.pass,
                warnings: &r.warnings,
            })
            .collect();
        let mut m = s.serialize_struct("Sweep", 6)?;
        m.serialize_field("param", param)?;
        m.serialize_field("si_param", &si)?;
        m.serialize_field("limits", &self.limits)?;
        m.serialize_field("points", &points)?;
        m.serialize_field("resonances", &self.resonances)?;
        m.serialize_field("warnings", &self.warnings)?;
        m.end()
    }
}

/// A point of `sweep.json` (see [`SweepRow`]).
#[derive(Serialize)]
struct SweepPoint<'a> {
    value: f64,
    si_value: Option<f64>,
    rate_hz: f64,
    occupied_hz: f64,
    vibration: &'a Vibration,
    dlfs: &'a [Vec<f64>],
    drop_out: &'a [Vec<f64>],
    #[serde(flatten)]
    regime: &'a RegimeReport,
    admissible: bool,
    pass: &'a [bool],
    warnings: &'a [String],
}

/// The warnings of scenario `sc` with parameter `name` (SI `jump_hz`, `rate_hz`,
/// `structure_hz`, `structure_damping`, or a model parameter with an SI counterpart,
/// [`Scenario::si_parameter`]: `omega`, `beta`, `zeta`, `groups[k].r`, `groups[k].gamma`) at
/// `value` that its base values do not give: the typical ranges
/// ([`crate::engineering::typical::warnings`]) of the SI input with the value in place. A jumping rate
/// scales every group's rate, as `omega = f / f_1` does.
pub fn value_warnings(sc: &Scenario, name: &str, value: f64) -> Vec<String> {
    let (si_name, v) = match name {
        "jump_hz" | "rate_hz" | "structure_hz" | "structure_damping" => (name.to_string(), value),
        _ => match sc.si_parameter(name, value) {
            Some(p) => p,
            None => return Vec::new(),
        },
    };
    let mut input = sc.input.clone();
    match si_name.as_str() {
        "jump_hz" | "rate_hz" => {
            let scale = v / input.rate_hz;
            input.rate_hz = v;
            for g in &mut input.groups {
                g.rate_hz *= scale;
            }
        }
        "structure_hz" => input.structure_hz = v,
        "structure_damping" => input.structure_damping = v,
        other => {
            // `groups[k].field`, or the field alone for a scenario of one group.
            let (k, field) = match other.strip_prefix("groups[").and_then(|r| {
                let (k, f) = r.split_once("].")?;
                Some((k.parse::<usize>().ok()?.checked_sub(1)?, f))
            }) {
                Some(kf) => kf,
                None => (0, other),
            };
            let Some(g) = input.groups.get_mut(k) else {
                return Vec::new();
            };
            match field {
                "natural_hz" => g.natural_hz = v,
                "damping_ratio" => g.damping_ratio = v,
                _ => return Vec::new(),
            }
        }
    }
    let base = sc.warnings();
    crate::engineering::typical::warnings(&input)
        .into_iter()
        .filter(|w| !base.contains(w))
        .collect()
}

/// Each distinct warning of `rows`, once, with the values of `name` where it holds.
fn sweep_warnings(name: &str, rows: &[SweepRow]) -> Vec<String> {
    distinct_warnings(name, rows.iter().map(|r| (r.value, r.warnings.as_slice())))
}

/// Each distinct warning of `rows` (a value and its warnings), once, with the values of `name`
/// where it holds: `at jump_hz = 12.6, 12.8: ...`.
pub(crate) fn distinct_warnings<'a>(
    name: &str,
    rows: impl Iterator<Item = (f64, &'a [String])>,
) -> Vec<String> {
    let mut distinct: Vec<(&str, Vec<String>)> = Vec::new();
    for (value, warnings) in rows {
        for w in warnings {
            match distinct.iter_mut().find(|(d, _)| *d == w.as_str()) {
                Some((_, values)) => values.push(value.to_string()),
                None => distinct.push((w, vec![value.to_string()])),
            }
        }
    }
    distinct
        .into_iter()
        .map(|(w, values)| format!("at {name} = {}: {w}", values.join(", ")))
        .collect()
}

/// The options and the number of values of an assessment sweep (of one mode or several):
/// valid options, at least one value and at most [`MAX_SWEEP_VALUES`].
pub(crate) fn check_sweep(opts: &AssessOptions, values: &[f64]) -> Result<()> {
    opts.validate()?;
    if values.is_empty() {
        return Err(Error::Zero {
            what: "sweep values",
        });
    }
    if values.len() > MAX_SWEEP_VALUES {
        return Err(Error::TooLarge {
            what: "sweep values",
            requested: values.len() as u64,
            limit: MAX_SWEEP_VALUES as u64,
        });
    }
    Ok(())
}

/// A sweep report's line of one check: `passes at every value`, or `fails at n of N values
/// (param from a to b)`, from each value and whether the check passed there, in order.
pub(crate) fn fails_text(param: &str, rows: impl Iterator<Item = (f64, bool)>) -> String {
    let mut total = 0;
    let mut fails = Vec::new();
    for (value, pass) in rows {
        total += 1;
        if !pass {
            fails.push(value);
        }
    }
    match (fails.first(), fails.last()) {
        (Some(a), Some(b)) => format!(
            "fails at {} of {total} values ({param} from {a} to {b})",
            fails.len()
        ),
        _ => "passes at every value".to_string(),
    }
}

/// The notes every sweep report ends its checks with: the limits' provenance and that the
/// actuators are those loaded.
pub(crate) fn sweep_notes(o: &mut String) {
    limits_note(o);
    o.push_str(
        "\nEach value is assessed with the scenario's actuators as loaded (a `jump = {...}` is \
         calibrated once, at the scenario's rate, not again at each value).\n",
    );
}

/// Assesses `sc` at each of `values` of parameter `name` (SI `jump_hz`, `structure_hz`, ... or
/// any model parameter, [`Scenario::model_parameter`]), in parallel; `watch` ticks once per
/// finished value (from any thread) and is checked as [`assess`] checks it: once it asks to
/// stop, the values not finished stop at their next check and the sweep returns
/// [`Error::Cancelled`].
pub fn sweep(
    sc: &Scenario,
    name: &str,
    values: &[f64],
    opts: &AssessOptions,
    watch: &dyn Watch,
) -> Result<Sweep> {
    check_sweep(opts, values)?;
    let base = sc.model()?;
    // Every value checked first, in order (the first bad one is the error); each model is then
    // built where it is assessed, so that memory does not grow with the number of values.
    let names = values
        .iter()
        .map(|&v| {
            let (model_name, x) = sc.model_parameter(name, v)?;
            base.with(&model_name, x)?;
            Ok((model_name, x))
        })
        .collect::<Result<Vec<_>>>()?;
    let rows = names
        .par_iter()
        .zip(values.par_iter())
        .map(|((model_name, x), &v)| {
            watch.check()?;
            let sys = base.with(model_name, *x)?;
            let a = assess_model(sc, &sys, opts, false, watch)?;
            watch.tick();
            let base = sc.warnings();
            let mut warnings = value_warnings(sc, name, v);
            for w in a.warnings {
                if !base.contains(&w) && !warnings.contains(&w) {
                    warnings.push(w);
                }
            }
            Ok(SweepRow {
                value: v,
                parameter: model_name.clone(),
                model_value: *x,
                rate_hz: a.rate_hz,
                occupied_hz: a
                    .modes
                    .occupied
                    .get(a.modes.structure_mode)
                    .map_or(f64::NAN, |m| m.natural_hz),
                vibration: a.vibration,
                dlfs: a.groups.iter().map(|g| g.dlfs.clone()).collect(),
                drop_out: a.groups.iter().map(|g| g.drop_out.clone()).collect(),
                regime: a.regime,
                admissible: a.admissible,
                pass: a.checks.iter().map(|c| c.pass).collect(),
                warnings,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let resonances = if name == "jump_hz" || name == "rate_hz" {
        let m = modes(base.params(), sc.si.reference_hz(), sc.si.modal_mass_kg)?;
        m.occupied
            .get(m.structure_mode)
            .map(|s| (1..=4).map(|n| (n, s.natural_hz / f64::from(n))).collect())
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    Ok(Sweep {
        parameter: name.to_string(),
        limits: opts.limits.clone(),
        warnings: sweep_warnings(name, &rows),
        rows,
        resonances,
    })
}

/// An assessment sweep of a scenario of either kind ([`sweep_scenario`]): one mode on the
/// one-mode engine ([`Sweep`]), or several modes, or a crowd the one-mode engine cannot
/// decompose, on the crowd engine ([`crate::engineering::modal_sweep::ModalSweep`]).
#[derive(Debug, Clone)]
pub enum ScenarioSweep {
    /// One mode, the one-mode engine.
    One(Box<Sweep>),
    /// Several modes (or the one-mode engine's fall-back), the crowd engine.
    Modes(Box<crate::engineering::modal_sweep::ModalSweep>),
}

/// The assessment of `sc` at each of `values` of parameter `name`, on the engine that solves it,
/// as `saltus assess --sweep` and Python's `assess_sweep` make it: [`sweep`] for one mode,
/// [`crate::engineering::modal_sweep::sweep`] for several; where the one-mode engine cannot
/// decompose a contact set at some value ([`Error::UnsolvableMode`]), the whole sweep again on
/// the crowd engine ([`Scenario::on_crowd_engine`]), and the second value says so, one line
/// for the user. `watch` as [`sweep`] takes it (a retry ticks again from the first value).
pub fn sweep_scenario(
    sc: &Scenario,
    name: &str,
    values: &[f64],
    opts: &AssessOptions,
    watch: &dyn Watch,
) -> Result<(ScenarioSweep, Option<String>)> {
    sc.on_engine_that_solves(
        "assessed",
        |sc| sweep(sc, name, values, opts, watch).map(|s| ScenarioSweep::One(Box::new(s))),
        |sc| {
            crate::engineering::modal_sweep::sweep(sc, name, values, opts, watch)
                .map(|s| ScenarioSweep::Modes(Box::new(s)))
        },
    )
}

// ---------------------------------------------------------------------------------------------
// Reports.
// ---------------------------------------------------------------------------------------------

/// A row of a report's table of the vibration: the quantity's label and its value.
pub(crate) type VibrationRow = (&'static str, fn(&Vibration) -> f64);

/// The rows of a report's table of the vibration, in order (one mode's and each point's of
/// several modes).
pub(crate) const VIBRATION_ROWS: [VibrationRow; 10] = [
    ("peak displacement (mm)", |v| v.peak_displacement_mm),
    ("peak acceleration (m/s²)", |v| v.peak_acceleration),
    ("peak acceleration (%g)", |v| v.peak_acceleration_percent_g),
    ("RMS acceleration (m/s²)", |v| v.rms),
    ("largest 1-s running RMS, unweighted (m/s²)", |v| v.max_rms),
    ("largest 1-s running RMS, Wb (BS 6841) (m/s²)", |v| {
        v.max_rms_wb
    }),
    ("largest 1-s running RMS, Wk (ISO 2631-1) (m/s²)", |v| {
        v.max_rms_wk
    }),
    ("VDV, unweighted (m/s^1.75)", |v| v.vdv),
    ("VDV, Wb (m/s^1.75)", |v| v.vdv_wb),
    ("VDV, Wk (m/s^1.75)", |v| v.vdv_wk),
];

pub(crate) fn num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

pub(crate) fn list(v: &[f64], digits: usize) -> String {
    v.iter()
        .map(|x| num(*x, digits))
        .collect::<Vec<_>>()
        .join(", ")
}

fn limits_note(out: &mut String) {
    out.push_str(
        "\nThe default limits are the values of the guidance named, as the \
         vibration-serviceability literature quotes them; they were not checked against the \
         printed documents. Set each to the governing document's value with \
         `--limit KEY=VALUE`.\n",
    );
}

/// The verdict line of a report: the checks passed of `checks` (each with the point it was
/// checked at, `None` for the structure's or the crowd's), the failed ones named (`key` or
/// `key@point`), the regime and the admissibility.
pub(crate) fn verdict(
    o: &mut String,
    checks: &[(Option<&str>, &Check)],
    regime: &str,
    admissible: bool,
) {
    use std::fmt::Write as _;
    let fails: Vec<String> = checks
        .iter()
        .filter(|(_, c)| !c.pass)
        .map(|(at, c)| match at {
            None => format!("`{}`", c.limit.key),
            Some(p) => format!("`{}@{p}`", c.limit.key),
        })
        .collect();
    let _ = writeln!(
        o,
        "**Verdict:** {} of {} checks pass{}; the crowd is in regime **{}**; the motion is {}.\n",
        checks.len() - fails.len(),
        checks.len(),
        if fails.is_empty() {
            String::new()
        } else {
            format!(" (failed: {})", fails.join(", "))
        },
        regime,
        if admissible {
            "physically admissible"
        } else {
            "**not** physically admissible (see the groups)"
        }
    );
}

/// The table of the checks (value, limit, pass or fail, margin, source), each with the point it
/// was checked at (`None`: the structure's or the crowd's), and the note on the default limits.
pub(crate) fn checks_table(o: &mut String, checks: &[(Option<&str>, &Check)]) {
    use std::fmt::Write as _;
    let _ = writeln!(o, "## Checks\n");
    let _ = writeln!(
        o,
        "| limit | value | limit | unit | result | margin | source |"
    );
    let _ = writeln!(o, "|---|---:|---:|---|---|---:|---|");
    for (at, c) in checks {
        let _ = writeln!(
            o,
            "| `{}`{}: {} | {} | {} {} | {} | {} | {:+.1} % | {} |",
            c.limit.key,
            at.map_or(String::new(), |p| format!(" at **{p}**")),
            c.limit.meaning,
            num(c.value, 3),
            c.limit.quantity.relation(),
            c.limit.value,
            c.limit.quantity.unit(),
            if c.pass { "pass" } else { "**FAIL**" },
            100.0 * c.margin,
            c.limit.source
        );
    }
    limits_note(o);
}

/// The metadata of an assessment's `time_history` table (and its CSV's sidecar): the scenario's
/// file and title, the options, the rate, the transient and the window's periods, and with
/// several modes the points (their names and mode shapes).
pub(crate) fn history_metadata(
    file: &str,
    title: &Option<String>,
    options: &AssessOptions,
    rate_hz: f64,
    transient: u64,
    periods: u64,
    points: Option<serde_json::Value>,
) -> Vec<(String, String)> {
    let mut config = serde_json::json!({
        "scenario": file,
        "title": title,
        "options": options,
        "rate_hz": rate_hz,
        "transient": transient,
        "periods": periods,
    });
    if let Some(p) = points {
        config["points"] = p;
    }
    crate::table::run_metadata("time_history", &config)
}

impl Assessment {
    /// The assessment's time histories as a table (docs/conventions.md): `t_s` (from `tau = 0`,
    /// as every `t_s`), `w_dyn_mm = y_s (w - w_static)`, `wddot_m_s2 = g w''`, `wddot_wb_rms1s_m_s2` (the
    /// 1-s running RMS of the `Wb`-weighted acceleration) and `crowd_force_n`, the crowd's modal
    /// force on the structure in N with the model's sign (upward positive, so a crowd pressing on
    /// the floor gives a negative force: `-1e3` times the library's compression-positive kN, as the
    /// Python `histories` have it). Metadata: the scenario and the assessment's options.
    pub fn history_table(&self) -> Result<crate::table::Table> {
        let a = self;
        let h = &a.histories;
        let meta = history_metadata(
            &a.file,
            &a.title,
            &a.options,
            a.rate_hz,
            a.transient_periods,
            a.periods,
            None,
        );
        crate::table::Table::new(meta)
            .with("t_s", h.t_s.clone())?
            .with("w_dyn_mm", h.displacement_mm.clone())?
            .with("wddot_m_s2", h.acceleration.clone())?
            .with("wddot_wb_rms1s_m_s2", h.rms_wb.clone())?
            .with(
                "crowd_force_n",
                h.crowd_force_kn
                    .iter()
                    .map(|f| -1e3 * f)
                    .collect::<Vec<f64>>(),
            )
    }

    /// The report as Markdown; `figure` is the file name of the time-history figure, if drawn.
    /// Its sections in order: the summary with the verdict, the checks, the structure's modes,
    /// its vibration, the crowd, the scenario and the model's limits.
    pub fn markdown(&self, figure: Option<&str>) -> String {
        let mut o = String::new();
        self.md_summary(&mut o);
        self.md_checks(&mut o);
        self.md_modes(&mut o);
        self.md_vibration(&mut o, figure);
        self.md_crowd(&mut o);
        self.md_scenario(&mut o);
        o
    }

    /// The title, the run's set-up (transient, window, sampling, filters' lead-in) and the
    /// verdict: checks passed, regime, admissibility.
    fn md_summary(&self, o: &mut String) {
        use std::fmt::Write as _;
        let title = self.title.as_deref().unwrap_or(&self.file);
        let _ = writeln!(o, "# Assessment: {title}\n");
        let _ = writeln!(
            o,
            "Scenario `{}`, jumping rate {:.4} Hz. {} forcing periods of transient, then a window \
             of {} periods ({:.2} s) sampled every {:.3} ms; the weighting filters run from {:.1} s \
             before the window.\n",
            self.file,
            self.rate_hz,
            self.transient_periods,
            self.periods,
            self.periods as f64 * self.period_s,
            1e3 * self.dt_s,
            self.lead_periods as f64 * self.period_s,
        );
        let rows: Vec<(Option<&str>, &Check)> = self.checks.iter().map(|c| (None, c)).collect();
        verdict(o, &rows, &self.regime.label, self.admissible);
        for w in &self.warnings {
            let _ = writeln!(o, "> **Warning:** {w}.\n");
        }
    }

    /// The table of the checks (value, limit, pass or fail, margin, source) and the note on the
    /// default limits.
    fn md_checks(&self, o: &mut String) {
        let rows: Vec<(Option<&str>, &Check)> = self.checks.iter().map(|c| (None, c)).collect();
        checks_table(o, &rows);
    }

    /// The empty structure's mode, the occupied structure's modes (frequency, damping ratio,
    /// the structure's share of kinetic energy), overdamped rates, and the crowd's added mass
    /// and damping.
    fn md_modes(&self, o: &mut String) {
        use std::fmt::Write as _;
        let m = &self.modes;
        let _ = writeln!(o, "\n## The structure: empty and occupied\n");
        let _ = writeln!(
            o,
            "Empty: {:.4} Hz, damping ratio {:.4}. Occupied (everybody in contact, each person a \
             spring-damper):\n",
            m.empty.natural_hz, m.empty.damping_ratio
        );
        let _ = writeln!(
            o,
            "| mode | natural frequency (Hz) | damping ratio | structure's share of kinetic energy |"
        );
        let _ = writeln!(o, "|---:|---:|---:|---:|");
        for (i, md) in m.occupied.iter().enumerate() {
            let _ = writeln!(
                o,
                "| {}{} | {:.4} | {:.4} | {:.3} |",
                i + 1,
                if i == m.structure_mode {
                    " (structure)"
                } else {
                    ""
                },
                md.natural_hz,
                md.damping_ratio,
                md.structure_share
            );
        }
        if !m.overdamped_rates.is_empty() {
            let _ = writeln!(
                o,
                "\nOverdamped (real) rates: {} 1/s.",
                list(&m.overdamped_rates, 3)
            );
        }
        let _ = writeln!(
            o,
            "\nThe crowd adds {:.0} kg of effective mass to the structure's mode{} and changes \
             its damping ratio by {:+.4}.\n",
            m.added_mass_kg,
            if m.added_mass_kg < 0.0 {
                " (negative: the crowd raises the mode's frequency, as people of a lower \
                 natural frequency than the structure's do)"
            } else {
                ""
            },
            m.added_damping
        );
    }

    /// The table of the structure's vibration over the window, and the figure.
    fn md_vibration(&self, o: &mut String, figure: Option<&str>) {
        use std::fmt::Write as _;
        let v = &self.vibration;
        let _ = writeln!(o, "## The structure's vibration over the window\n");
        let _ = writeln!(o, "| quantity | value |");
        let _ = writeln!(o, "|---|---:|");
        for (name, f) in VIBRATION_ROWS {
            let _ = writeln!(o, "| {name} | {} |", num(f(v), 4));
        }
        if let Some(f) = figure {
            let _ = writeln!(
                o,
                "\n![structure displacement, acceleration with its 1-s running RMS, and the \
                 crowd's force]({f})\n"
            );
        }
    }

    /// The regime (Poincare periodicity, largest Lyapunov exponent) and the table of the
    /// groups' jumps (contact ratio, flight, height, peak force, DLFs, drop-out, admissibility).
    fn md_crowd(&self, o: &mut String) {
        use std::fmt::Write as _;
        let _ = writeln!(o, "\n## The crowd\n");
        let _ = writeln!(
            o,
            "Regime: **{}** (Poincaré periodicity {}, largest Lyapunov exponent {} ± {} per \
             forcing period).\n",
            self.regime.label,
            self.regime.period,
            num(self.regime.lambda1, 4),
            num(self.regime.lambda1_stderr, 4)
        );
        let _ = writeln!(
            o,
            "| group | people | contact ratio | flight time (s) | jump height (mm) | f_min per person (N) | f_min (body weights) | DLFs on the structure | DLFs on a rigid floor | drop-out | admissible |"
        );
        let _ = writeln!(o, "|---|---:|---:|---:|---:|---:|---:|---|---|---|---|");
        for g in &self.groups {
            let _ = writeln!(
                o,
                "| {} | {} | {:.4} | {:.4} | {:.1} | {:.0} | {:.3} | {} | {} | {} | {} |",
                g.name,
                g.people,
                g.contact_ratio,
                g.flight_time_s,
                g.jump_height_mm,
                g.f_min_n,
                g.f_min,
                list(&g.dlfs, 3),
                list(&g.rigid_dlfs, 3),
                list(&g.drop_out, 3),
                if g.admissible { "yes" } else { "**no**" }
            );
        }
        let _ = writeln!(
            o,
            "\nDLFs are the amplitudes of the harmonics of the group's contact force per person, \
             in body weights; the drop-out ratio is each DLF over the same jumper's on a rigid \
             floor (the load an empty-structure analysis would apply).\n"
        );
    }

    /// The scenario's inputs ([`Scenario::describe`]) and the limits of the model.
    fn md_scenario(&self, o: &mut String) {
        use std::fmt::Write as _;
        let _ = writeln!(o, "## The scenario\n");
        let _ = writeln!(o, "```text\n{}```\n", self.scenario);
        let _ = writeln!(o, "## Limits of the model\n");
        let _ = writeln!(
            o,
            "One vertical mode; each group moves in unison; a person is a mass-spring-damper \
             whose actuator is a fixed sum of harmonics of the beat (it does not adapt to the \
             structure's motion); contact is unilateral and the foot never slips. Every number \
             above comes from the exact piecewise-linear solution of that model."
        );
    }
}

/// The column of an SI parameter asked for by name: `rate_hz` for its alias `jump_hz`
/// (docs/conventions.md, rule 1).
pub fn column_name(param: &str) -> &str {
    match param {
        "jump_hz" => "rate_hz",
        p => p,
    }
}

impl Sweep {
    /// An assessment sweep as a table, one row per value, with the names of docs/conventions.md
    /// (and of the Python `assess_sweep()["points"]`): the asked parameter's column, the model
    /// parameter's (when another), `rate_hz` (unless asked), `occupied_hz`, the vibration
    /// (`w_dyn_absmax_mm`, `wddot_absmax_m_s2`, `wddot_absmax_pct_g`, `wddot_rms_m_s2`,
    /// `wddot_rms1s_max_m_s2`, `wddot_rms1s_max_t_s`, `wddot_wb_rms1s_max_m_s2`,
    /// `wddot_wk_rms1s_max_m_s2`, `wddot_vdv_m_s1_75`, `wddot_wb_vdv_m_s1_75`,
    /// `wddot_wk_vdv_m_s1_75`), `regime`, `period`, `lambda1`, `admissible`, each group's
    /// `group<k>_dlf<n>` and `group<k>_drop_out<n>` (missing where the rigid DLF is 0) and
    /// `pass_<key>` of each limit. Metadata: the parameter and the limits.
    pub fn table(&self) -> Result<crate::table::Table> {
        let s = self;

        let rows = &s.rows;
        let asked = column_name(&s.parameter);
        let meta = crate::table::run_metadata(
            "assess_sweep",
            &serde_json::json!({"param": asked, "limits": s.limits}),
        );
        let col = |f: &dyn Fn(&SweepRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
        let vib = |f: &dyn Fn(&Vibration) -> f64| {
            rows.iter().map(|r| f(&r.vibration)).collect::<Vec<f64>>()
        };
        let mut t = crate::table::Table::new(meta).with(asked, col(&|r| r.value))?;
        if let Some(r) = rows.first()
            && r.parameter != asked
        {
            t.push(&r.parameter, col(&|r| r.model_value))?;
        }
        if asked != "rate_hz" {
            t.push("rate_hz", col(&|r| r.rate_hz))?;
        }
        t.push("occupied_hz", col(&|r| r.occupied_hz))?;
        t.push("w_dyn_absmax_mm", vib(&|v| v.peak_displacement_mm))?;
        t.push("wddot_absmax_m_s2", vib(&|v| v.peak_acceleration))?;
        t.push(
            "wddot_absmax_pct_g",
            vib(&|v| v.peak_acceleration_percent_g),
        )?;
        t.push("wddot_rms_m_s2", vib(&|v| v.rms))?;
        t.push("wddot_rms1s_max_m_s2", vib(&|v| v.max_rms))?;
        t.push("wddot_rms1s_max_t_s", vib(&|v| v.max_rms_time_s))?;
        t.push("wddot_wb_rms1s_max_m_s2", vib(&|v| v.max_rms_wb))?;
        t.push("wddot_wk_rms1s_max_m_s2", vib(&|v| v.max_rms_wk))?;
        t.push("wddot_vdv_m_s1_75", vib(&|v| v.vdv))?;
        t.push("wddot_wb_vdv_m_s1_75", vib(&|v| v.vdv_wb))?;
        t.push("wddot_wk_vdv_m_s1_75", vib(&|v| v.vdv_wk))?;
        let mut regime = crate::table::Labels::default();
        for r in rows {
            regime.push(&r.regime.label);
        }
        t.push("regime", regime)?;
        t.push(
            "period",
            rows.iter()
                .map(|r| r.regime.period as u64)
                .collect::<Vec<u64>>(),
        )?;
        t.push("lambda1", col(&|r| r.regime.lambda1))?;
        t.push(
            "admissible",
            rows.iter().map(|r| r.admissible).collect::<Vec<bool>>(),
        )?;
        let groups = rows.first().map_or(0, |r| r.dlfs.len());
        for k in 0..groups {
            for n in 0..rows[0].dlfs[k].len() {
                t.push(
                    &format!("group{}_dlf{}", k + 1, n + 1),
                    col(&|r| r.dlfs[k][n]),
                )?;
            }
            for n in 0..rows[0].drop_out[k].len() {
                t.push(
                    &format!("group{}_drop_out{}", k + 1, n + 1),
                    rows.iter()
                        .map(|r| Some(r.drop_out[k][n]).filter(|x| !x.is_nan()))
                        .collect::<Vec<Option<f64>>>(),
                )?;
            }
        }
        for (i, l) in s.limits.iter().enumerate() {
            t.push(
                &format!("pass_{}", l.key),
                rows.iter().map(|r| r.pass[i]).collect::<Vec<bool>>(),
            )?;
        }
        Ok(t)
    }

    /// The sweep's report as Markdown; `figure` is the file name of its figure, if drawn.
    pub fn markdown(&self, figure: Option<&str>) -> String {
        use std::fmt::Write as _;
        let mut o = String::new();
        let _ = writeln!(o, "# Assessment sweep over `{}`\n", self.parameter);
        for w in &self.warnings {
            let _ = writeln!(o, "> **Warning:** {w}.\n");
        }
        let worst = self
            .rows
            .iter()
            .max_by(|a, b| a.vibration.max_rms_wb.total_cmp(&b.vibration.max_rms_wb));
        if let Some(w) = worst {
            let _ = writeln!(
                o,
                "Largest 1-s running RMS acceleration (Wb): {:.4} m/s² at {} = {} ({} regime).\n",
                w.vibration.max_rms_wb, self.parameter, w.value, w.regime.label
            );
        }
        for (i, l) in self.limits.iter().enumerate() {
            let _ = writeln!(
                o,
                "- `{}` ({} {} {}): {}",
                l.key,
                l.quantity.relation(),
                l.value,
                l.quantity.unit(),
                fails_text(
                    &self.parameter,
                    self.rows.iter().map(|r| (r.value, r.pass[i]))
                )
            );
        }
        sweep_notes(&mut o);
        if !self.resonances.is_empty() {
            let r: Vec<String> = self
                .resonances
                .iter()
                .map(|(n, hz)| format!("{hz:.3} Hz (harmonic {n})"))
                .collect();
            let _ = writeln!(
                o,
                "\nThe beat's harmonics meet the occupied structure's mode at {} (dashed in the \
                 figure): the danger band of the jumping rate.",
                r.join(", ")
            );
        }
        if let Some(f) = figure {
            let _ = writeln!(
                o,
                "\n![largest 1-s RMS acceleration and DLFs against {}]({f})\n",
                self.parameter
            );
        }
        let _ = writeln!(
            o,
            "\n| {} | rate (Hz) | occupied mode (Hz) | max 1-s RMS Wb (m/s²) | peak (%g) | group 1 DLFs | drop-out | regime |",
            self.parameter
        );
        let _ = writeln!(o, "|---:|---:|---:|---:|---:|---|---|---|");
        for r in &self.rows {
            let _ = writeln!(
                o,
                "| {} | {:.4} | {:.4} | {:.4} | {:.2} | {} | {} | {} |",
                r.value,
                r.rate_hz,
                r.occupied_hz,
                r.vibration.max_rms_wb,
                r.vibration.peak_acceleration_percent_g,
                list(&r.dlfs[0], 3),
                list(&r.drop_out[0], 3),
                r.regime.label
            );
        }
        o
    }
}
