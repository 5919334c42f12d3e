//! The resonance study (issue 13): can a person jump periodically at the natural frequency of
//! the structure they jump on?
//!
//! One group of people jumping in unison (the coupled model of docs/model.md, "A structure that
//! responds", with one group at the mode's normalisation point, `phi = 1`) on a single vertical
//! mode of `f_s` Hz, mass ratio `mu` (crowd mass over modal mass) and damping ratio `zeta`.
//! The jumping rate `f` is swept across the band where `f`, `2f` or `3f` equals `f_s` (the
//! *resonant rates* `f_s / h`, `h = 1, 2, 3`). In the model's units (the person's natural
//! frequency `f_p`):
//!
//! ```text
//! Omega = f / f_p,  beta = f_s / f_p,  r = 1,  gamma = the leg's damping ratio,
//! a(tau) = A cos(Omega tau)     (the actuator: A body weights at every rate)
//! ```
//!
//! # The jumper
//!
//! The actuator's amplitude `A` is held fixed over the sweep: the person pushes with the same
//! effort at every rate and does not adapt to the floor's motion (the model's actuator is a
//! prescribed force). Calibrating `A` at each rate to the contact ratio of "normal jumping"
//! (1/3) is not possible for the person of the paper (3 Hz, `gamma = 0.1`): on a rigid floor
//! [`crate::engineering::jumping::calibrate`] finds stable period-1 jumping with that contact ratio only at
//! some rates ([`Study::calibration`] tabulates which), so a per-rate calibration would leave
//! holes in the sweep that are not the structure's doing. With `A` fixed, the same jumper is
//! computed on a rigid floor (`mu = 0`) over the same rates ([`Study::rigid`]) and every case is
//! compared with it: what the structure takes away is what the rigid floor has and the
//! structure does not.
//!
//! # Per case
//!
//! - Continuation ([`crate::analysis::continuation`]) of the period-1 orbit in `omega` over
//!   the whole sweep, from the attractor reached from rest at the lowest rate (and, where the
//!   branch does not reach the other end, from the highest), with its folds, period doublings,
//!   Neimark-Sacker points and grazings located and verified. Where a brute-force sweep finds
//!   a stable period-1 jump the continued branches miss (another branch, an isola), that point
//!   seeds another continuation ([`MAX_EXTRA_SEEDS`] at most).
//! - The set of rates with a stable period-1 *jumping* orbit (every multiplier inside the unit
//!   circle, and a flight phase in every period), as intervals whose ends are the located
//!   bifurcations ([`stable_jumping`]).
//! - Two brute-force sweeps of `omega` (up from rest at the lowest rate, down from rest at the
//!   highest), each point's initial condition the previous point's last Poincare point, with
//!   the regime labels and Lyapunov exponents of [`crate::analysis::classify`]: the rates of
//!   period-`n >= 2` motion and of chaos, and the DLFs of whatever the person ends up doing.
//!   They confirm the continuation ([`Agreement`]).
//! - At each resonant rate: the width in Hz of the band around it (`+- window`) in which the
//!   rigid floor has stable period-1 jumping and the structure has none ([`Resonance`]), the
//!   DLF of the resonant harmonic on the structure over the rigid floor's (the drop-out), and
//!   the structure's peak acceleration.
//!
//! [`verdict`] turns the table of band widths into the answer to Yao et al. (2006)'s finding.

pub mod intervals;

use crate::analysis::classify::{Classified, RunSpec};
use crate::analysis::continuation::{
    Bifurcation, BifurcationKind, Config as ContConfig, Continuation, continue_orbit,
};
use crate::analysis::orbit::find;
use crate::analysis::section::map_n;
use crate::analysis::sweep::{SweepPoint, sweep};
use crate::engine::system::{BitSet, Contact, Hybrid};
use crate::engine::watch::{Unwatched, Watch};
use crate::engineering::jumping::{Target, calibrate, dlfs};
use crate::error::{Error, Result};
use crate::models::jumper_structure::{CoupledParams, Group, Harmonic, JumperStructure, Structure};
use intervals::{Interval, complement, contains, difference, intersect, measure, union};
use serde::{Deserialize, Serialize};

/// The most continuations a case starts from brute-force points the first ones missed.
pub const MAX_EXTRA_SEEDS: usize = 2;

/// Two band widths closer than this (Hz) count as equal in a trend ([`verdict`]): a hundredth
/// of the finest sweep step of the default study, far above the located ends' error
/// (`1e-10` in `Omega`).
pub const TREND_TOL_HZ: f64 = 1e-3;

/// The DLF harmonics reported.
pub const HARMONICS: u32 = 3;

/// What the study computes (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyConfig {
    /// The person's natural frequency `f_p`, Hz (legs with bent knees: about 3, the paper).
    pub person_hz: f64,
    /// The leg's damping ratio `gamma` (0.1 in the paper).
    pub person_damping: f64,
    /// The actuator amplitude `A`, body weights, the same at every rate.
    #[serde(rename = "actuator_bw", alias = "actuator")]
    pub actuator: f64,
    /// The lowest jumping rate, Hz.
    #[serde(rename = "rate_start_hz", alias = "rate_from_hz")]
    pub rate_from_hz: f64,
    /// The highest jumping rate, Hz.
    #[serde(rename = "rate_stop_hz", alias = "rate_to_hz")]
    pub rate_to_hz: f64,
    /// The structure's natural frequencies `f_s`, Hz.
    pub structure_hz: Vec<f64>,
    /// The mass ratios `mu` (crowd over modal mass), each `> 0`.
    #[serde(rename = "mu", alias = "mass_ratios")]
    pub mass_ratios: Vec<f64>,
    /// The structural damping ratios `zeta`, each `> 0`.
    #[serde(rename = "zeta", alias = "damping")]
    pub damping: Vec<f64>,
    /// Points of each brute-force sweep (the resonant rates are added to them).
    #[serde(rename = "steps", alias = "sweep_points")]
    pub sweep_points: usize,
    /// Transient periods of each brute-force point.
    pub transient: u64,
    /// Kept periods of each brute-force point (also the periods a non-periodic motion's DLFs
    /// are averaged over).
    #[serde(rename = "periods", alias = "keep")]
    pub keep: u64,
    /// The continuation's largest arclength step (in `(x, Omega)`).
    pub max_step: f64,
    /// The half-width of the band around a resonant rate, as a fraction of it.
    pub window: f64,
    /// Rates (Hz) at which the rigid-floor calibration to contact ratio 1/3 is tabulated.
    pub calibration_rates_hz: Vec<f64>,
}

impl Default for StudyConfig {
    /// The default study: the paper's person (3 Hz, `gamma = 0.1`) with `A = 1.3` body
    /// weights (on a rigid floor: contact ratio about 0.35 at 2 Hz, near "normal jumping"),
    /// rates 1.5-3.5 Hz, structures of 2, 3, 4 and 6 Hz, mass ratios 0.05-1, damping 1-5%.
    fn default() -> Self {
        StudyConfig {
            person_hz: 3.0,
            person_damping: 0.1,
            actuator: 1.3,
            rate_from_hz: 1.5,
            rate_to_hz: 3.5,
            structure_hz: vec![2.0, 3.0, 4.0, 6.0],
            mass_ratios: vec![0.05, 0.1, 0.2, 0.5, 1.0],
            damping: vec![0.01, 0.02, 0.05],
            sweep_points: 81,
            transient: 200,
            keep: 64,
            max_step: 0.02,
            window: 0.2,
            calibration_rates_hz: vec![1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 3.5],
        }
    }
}

impl StudyConfig {
    /// A small study for tests: a 2 Hz structure, two mass ratios, two damping ratios, rates
    /// 1.6-2.6 Hz, coarse sweeps.
    pub fn reduced() -> Self {
        StudyConfig {
            rate_from_hz: 1.6,
            rate_to_hz: 2.6,
            structure_hz: vec![2.0],
            mass_ratios: vec![0.05, 0.5],
            damping: vec![0.01, 0.05],
            sweep_points: 21,
            transient: 100,
            keep: 32,
            calibration_rates_hz: vec![2.0],
            ..StudyConfig::default()
        }
    }

    /// Checks every setting, naming the first at fault.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, value: f64, requirement: &str| Error::InvalidKey {
            key: key.into(),
            value,
            requirement: requirement.into(),
        };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(key, v, "must be a positive finite number"))
            }
        };
        positive("person_hz", self.person_hz)?;
        if !(self.person_damping.is_finite() && self.person_damping >= 0.0) {
            return Err(bad(
                "person_damping",
                self.person_damping,
                "must be a finite number >= 0",
            ));
        }
        positive("actuator", self.actuator)?;
        positive("rate_from_hz", self.rate_from_hz)?;
        positive("rate_to_hz", self.rate_to_hz)?;
        if self.rate_to_hz <= self.rate_from_hz {
            return Err(bad(
                "rate_to_hz",
                self.rate_to_hz,
                "must exceed rate_from_hz",
            ));
        }
        for (key, list) in [
            ("structure_hz", &self.structure_hz),
            ("mass_ratios", &self.mass_ratios),
            ("damping", &self.damping),
        ] {
            if list.is_empty() {
                return Err(bad(key, 0.0, "give at least one value"));
            }
            for &v in list.iter() {
                positive(key, v)?;
            }
        }
        if self.sweep_points < 3 || self.sweep_points > 10_000 {
            return Err(bad(
                "sweep_points",
                self.sweep_points as f64,
                "must lie in 3..=10000",
            ));
        }
        RunSpec {
            transient: self.transient,
            keep: self.keep,
            tolerance: 1e-6,
            samples_per_period: 0,
        }
        .validate()?;
        positive("max_step", self.max_step)?;
        if !(self.window.is_finite() && self.window > 0.0 && self.window < 1.0) {
            return Err(bad("window", self.window, "must lie in (0, 1)"));
        }
        for &v in &self.calibration_rates_hz {
            positive("calibration_rates_hz", v)?;
        }
        // Every model of the study must be valid.
        self.model(
            self.structure_hz[0],
            self.mass_ratios[0],
            self.damping[0],
            1.0,
        )?;
        Ok(())
    }

    /// `Omega = f / f_p` of a rate in Hz.
    pub fn omega(&self, rate_hz: f64) -> f64 {
        rate_hz / self.person_hz
    }

    /// The rate in Hz of `Omega`.
    pub fn hz(&self, omega: f64) -> f64 {
        omega * self.person_hz
    }

    /// The cases, in the order [`Study::cases`] holds them: structure frequency, then mass
    /// ratio, then damping.
    pub fn cases(&self) -> Vec<(f64, f64, f64)> {
        let mut v = Vec::new();
        for &fs in &self.structure_hz {
            for &mu in &self.mass_ratios {
                for &zeta in &self.damping {
                    v.push((fs, mu, zeta));
                }
            }
        }
        v
    }

    /// The steps of [`run`] a progress bar counts: the rigid floor, then every case.
    pub fn work_units(&self) -> u64 {
        1 + self.cases().len() as u64
    }

    /// The model of one group (`r = 1`, `phi = 1`, mass ratio `mu`) with the actuator
    /// `A cos(Omega tau)` on a structure of `structure_hz` with damping `zeta`, jumping at
    /// `rate_hz` (`mu = 0`: the rigid floor).
    pub fn model(
        &self,
        structure_hz: f64,
        mu: f64,
        zeta: f64,
        rate_hz: f64,
    ) -> Result<JumperStructure> {
        JumperStructure::new(CoupledParams {
            omega: self.omega(rate_hz),
            structure: Structure {
                beta: structure_hz / self.person_hz,
                zeta,
            },
            groups: vec![Group {
                mu,
                r: 1.0,
                gamma: self.person_damping,
                phi: 1.0,
                actuator: vec![Harmonic {
                    n: 1,
                    amplitude: self.actuator,
                    phase: 0.0,
                }],
            }],
            shaker: Vec::new(),
        })
    }

    /// The resonant rates `f_s / h` (`h = 1, 2, 3`) inside the sweep, with their `h`.
    pub fn resonant_rates(&self, structure_hz: f64) -> Vec<(u32, f64)> {
        (1..=HARMONICS)
            .map(|h| (h, structure_hz / f64::from(h)))
            .filter(|&(_, f)| f >= self.rate_from_hz && f <= self.rate_to_hz)
            .collect()
    }

    /// The brute-force rates: `sweep_points` equally spaced over the range, the resonant rates
    /// of `structure_hz` added, sorted.
    pub fn sweep_rates(&self, structure_hz: Option<f64>) -> Vec<f64> {
        let n = self.sweep_points;
        let mut v: Vec<f64> = (0..n)
            .map(|k| {
                if k + 1 == n {
                    self.rate_to_hz
                } else {
                    self.rate_from_hz
                        + (self.rate_to_hz - self.rate_from_hz) * k as f64 / (n - 1) as f64
                }
            })
            .collect();
        if let Some(fs) = structure_hz {
            for (_, f) in self.resonant_rates(fs) {
                if !v.iter().any(|x| (x - f).abs() < 1e-12) {
                    v.push(f);
                }
            }
        }
        v.sort_by(f64::total_cmp);
        v
    }
}

/// A located bifurcation of a case's continued branches, in Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    /// Fold, period doubling, Neimark-Sacker or grazing.
    pub kind: BifurcationKind,
    /// The jumping rate, Hz.
    pub rate_hz: f64,
    /// The period of the orbit (1 on the period-1 branches).
    pub period: u32,
    /// The branch (index into [`Case::branches`]).
    pub branch: usize,
    /// The verification: the distance of the critical multiplier from `-1` (doubling), `+1`
    /// (fold) or the unit circle (Neimark-Sacker); NaN for a grazing.
    pub check: f64,
    /// The multipliers there, `[re, im]`, largest modulus first.
    pub multipliers: Vec<[f64; 2]>,
    /// The orbit's point `x(0)` there.
    pub x: Vec<f64>,
}

/// One continued branch, thinned for the report: every point's rate, stability, whether it
/// jumps, and `z(0)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchCurve {
    /// Where it started: the rate (Hz) of its first point.
    pub start_hz: f64,
    /// Why it ended: the token of [`crate::analysis::continuation::BranchEnd::token`]
    /// (`left-range`, ...).
    pub end: String,
    /// Points of the branch (all of them; [`BranchCurve::curve`] keeps some).
    pub points: usize,
    /// `(rate Hz, z(0), stable, jumping)` of at most [`CURVE_POINTS`] evenly spaced points,
    /// and of every point where stability or jumping changes (and its predecessor).
    pub curve: Vec<(f64, f64, bool, bool)>,
}

/// The DLFs of a stable period-1 jumping orbit at one rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DlfPoint {
    /// The rate, Hz.
    pub rate_hz: f64,
    /// `r_1, r_2, r_3`, body weights.
    pub dlfs: Vec<f64>,
    /// Contact time over the period.
    pub contact_ratio: f64,
}

/// One point of a brute-force sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BrutePoint {
    /// The rate, Hz.
    pub rate_hz: f64,
    /// The regime label (`bobbing`, `P1`, `P2`, ..., `chaotic`, `long-period`).
    pub regime: String,
    /// The minimal period of the Poincare points (0: none up to 64).
    pub period: usize,
    /// The largest Lyapunov exponent per forcing period.
    pub lambda1: f64,
    /// Its standard error.
    pub lambda1_stderr: f64,
    /// The fraction of the time in contact.
    pub contact_ratio: f64,
    /// `r_1, r_2, r_3` of the contact force over the motion's period (or the kept periods
    /// when it has none), body weights.
    pub dlfs: Vec<f64>,
    /// The largest `|w''|` over the kept periods, m/s^2.
    #[serde(rename = "wddot_absmax_m_s2", alias = "peak_accel_ms2")]
    pub peak_accel_ms2: f64,
    /// The last Poincare point `x(kT)` (on the attractor).
    pub x_end: Vec<f64>,
}

impl BrutePoint {
    /// Period-1 jumping (not bobbing).
    pub fn is_p1_jumping(&self) -> bool {
        self.period == 1 && self.regime == "P1" && self.contact_ratio < 1.0
    }
}

/// How the brute-force sweeps agree with the continuation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    /// Brute-force points (both sweeps) labelled period-1 jumping.
    pub p1_points: usize,
    /// Of those, the points whose rate lies in the continuation's stable period-1 set.
    pub p1_confirmed: usize,
    /// The rates (Hz) of the points that do not.
    pub p1_unconfirmed_hz: Vec<f64>,
    /// Brute-force points labelled anything but period-1 jumping whose rate lies in the
    /// continuation's stable set (a coexisting attractor the sweep was not on: not a
    /// disagreement, counted for information).
    pub other_in_stable_set: usize,
}

/// What a case loses at one resonant rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resonance {
    /// The harmonic `h`: `h f = f_s`.
    pub harmonic: u32,
    /// The resonant rate `f_s / h`, Hz.
    pub rate_hz: f64,
    /// The band `[f (1 - window), f (1 + window)]`, clipped to the sweep.
    pub band: Interval,
    /// Hz of the band in which the rigid floor has stable period-1 jumping and the structure
    /// has none.
    pub lost_hz: f64,
    /// Hz of the band in which the structure has no stable period-1 jumping at all.
    pub none_hz: f64,
    /// Whether the structure has stable period-1 jumping at the resonant rate itself.
    pub stable_at_resonance: bool,
    /// `r_h` on the structure over `r_h` on the rigid floor at the resonant rate, for the
    /// attractor of the up sweep and of the down sweep (NaN where the rigid floor has no stable
    /// period-1 jumping there).
    pub drop_out: [f64; 2],
    /// The structure's peak acceleration there on the two sweeps' attractors, m/s^2.
    #[serde(rename = "wddot_absmax_m_s2", alias = "peak_accel_ms2")]
    pub peak_accel_ms2: [f64; 2],
}

/// Everything computed for one structure (or the rigid floor).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// `f_s`, Hz (irrelevant on the rigid floor).
    pub structure_hz: f64,
    /// `mu` (0: the rigid floor).
    pub mu: f64,
    /// `zeta`.
    pub zeta: f64,
    /// The continued branches.
    pub branches: Vec<BranchCurve>,
    /// Their located and verified bifurcations inside the sweep, by rate.
    pub boundaries: Vec<Boundary>,
    /// Candidates the continuation's verification rejected.
    pub unconfirmed: usize,
    /// Rates (Hz) with a stable period-1 jumping orbit.
    pub stable_p1: Vec<Interval>,
    /// Rates (Hz) where a sweep settles on period-`n >= 2` motion.
    pub periodic_n: Vec<Interval>,
    /// Rates (Hz) where a sweep settles on chaos.
    pub chaotic: Vec<Interval>,
    /// Rates (Hz) where a sweep settles on bobbing (no flight).
    pub bobbing: Vec<Interval>,
    /// The largest `lambda1` per period of the chaotic points (NaN: none).
    #[serde(rename = "lambda1_max", alias = "max_lambda1")]
    pub max_lambda1: f64,
    /// The DLFs along the stable period-1 jumping branches.
    pub dlf_curve: Vec<DlfPoint>,
    /// The up sweep (from rest at the lowest rate).
    pub up: Vec<BrutePoint>,
    /// The down sweep (from rest at the highest rate).
    pub down: Vec<BrutePoint>,
    /// The sweeps against the continuation.
    pub agreement: Agreement,
    /// The resonant rates (empty on the rigid floor until [`run`] fills them).
    pub resonances: Vec<Resonance>,
    /// The natural frequencies (Hz) of the linear system with the person in contact (the
    /// structure occupied by a standing crowd: two modes, lowest first; [`occupied_hz`]).
    pub occupied_hz: Vec<f64>,
    /// Seconds this case took.
    #[serde(rename = "run_time_s", alias = "seconds")]
    pub seconds: f64,
}

/// The rigid-floor calibration to contact ratio 1/3 at one rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationRow {
    /// The rate, Hz.
    pub rate_hz: f64,
    /// The actuator amplitude (body weights), or `None` where no stable period-1 jumping of
    /// contact ratio 1/3 was found.
    #[serde(rename = "actuator_bw", alias = "amplitude")]
    pub amplitude: Option<f64>,
    /// The spectral radius of the calibrated orbit (how far from losing stability).
    pub spectral_radius: Option<f64>,
    /// Why not, where not.
    pub note: String,
}

/// Which number a [`Trend`] tabulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// [`Resonance::lost_hz`]: larger is worse for the jumper.
    LostHz,
    /// The larger of the two sweeps' [`Resonance::drop_out`]: smaller is worse.
    DropOut,
}

impl Metric {
    /// The tolerance within which two values count as equal in a trend: [`TREND_TOL_HZ`] for
    /// a band, [`TREND_TOL_RATIO`] for a drop-out ratio.
    pub fn tolerance(self) -> f64 {
        match self {
            Metric::LostHz => TREND_TOL_HZ,
            Metric::DropOut => TREND_TOL_RATIO,
        }
    }

    /// The value of the metric at a resonance.
    pub fn of(self, r: &Resonance) -> f64 {
        match self {
            Metric::LostHz => r.lost_hz,
            Metric::DropOut => {
                let [a, b] = r.drop_out;
                if a.is_nan() {
                    b
                } else if b.is_nan() {
                    a
                } else {
                    a.max(b)
                }
            }
        }
    }

    /// The value's "badness": the metric itself where larger is worse, its negative where
    /// smaller is.
    fn badness(self, v: f64) -> f64 {
        match self {
            Metric::LostHz => v,
            Metric::DropOut => -v,
        }
    }
}

/// Two drop-out ratios closer than this count as equal in a trend ([`verdict`]).
pub const TREND_TOL_RATIO: f64 = 1e-3;

/// The answer to Yao et al. (2006) in one number, for one structure frequency and harmonic:
/// does the jumper fare worse on a lighter (larger `mu`) and less damped structure?
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trend {
    /// The number tabulated.
    pub metric: Metric,
    /// `f_s`, Hz.
    pub structure_hz: f64,
    /// The harmonic `h` (`h f = f_s`).
    pub harmonic: u32,
    /// The mass ratios (rows).
    #[serde(rename = "mu", alias = "mass_ratios")]
    pub mass_ratios: Vec<f64>,
    /// The damping ratios (columns).
    #[serde(rename = "zeta", alias = "damping")]
    pub damping: Vec<f64>,
    /// `table[i][j]`: the metric at `mu_i`, `zeta_j` (NaN where undefined).
    pub table: Vec<Vec<f64>>,
    /// Mass ratios (rows) along which more damping never makes things worse (to the metric's
    /// tolerance), out of `mass_ratios.len()`.
    pub damping_helps: usize,
    /// Damping ratios (columns) along which a heavier structure (smaller `mu`) never makes
    /// things worse, out of `damping.len()`.
    pub mass_helps: usize,
    /// The metric for the lightest, least damped structure (largest `mu`, smallest `zeta`).
    pub worst: f64,
    /// The metric for the heaviest, most damped structure.
    pub best: f64,
    /// Both trends hold along every row and column, with every entry defined, and the worst
    /// structure is worse than the best by more than the tolerance.
    pub reproduces: bool,
}

/// The whole study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The configuration.
    pub config: StudyConfig,
    /// The rigid-floor calibration table.
    pub calibration: Vec<CalibrationRow>,
    /// The jumper on a rigid floor.
    pub rigid: Case,
    /// The rigid floor's DLFs at every resonant rate.
    pub reference: Vec<Reference>,
    /// Every case, in [`StudyConfig::cases`] order.
    pub cases: Vec<Case>,
    /// The trends, one per structure frequency and resonant harmonic.
    pub trends: Vec<Trend>,
    /// Seconds the study took.
    #[serde(rename = "run_time_s", alias = "seconds")]
    pub seconds: f64,
}

/// The most evenly spaced points a [`BranchCurve`] keeps besides its transitions.
pub const CURVE_POINTS: usize = 200;

/// Every `len / CURVE_POINTS`-th point, the last, and both points of every change of stability
/// or jumping.
fn thin(curve: Vec<(f64, f64, bool, bool)>) -> Vec<(f64, f64, bool, bool)> {
    let every = curve.len().div_ceil(CURVE_POINTS).max(1);
    let n = curve.len();
    let change = |i: usize| {
        (i > 0 && (curve[i].2, curve[i].3) != (curve[i - 1].2, curve[i - 1].3))
            || (i + 1 < n && (curve[i].2, curve[i].3) != (curve[i + 1].2, curve[i + 1].3))
    };
    (0..n)
        .filter(|&i| i % every == 0 || i + 1 == n || change(i))
        .map(|i| curve[i])
        .collect()
}

/// Whether a cyclic mode sequence has a flight phase (group 0 out of contact somewhere).
fn jumps(modes: &[BitSet]) -> bool {
    modes.iter().any(|m| !m.contains(0))
}

/// The rates (in `Omega`) with a stable period-1 jumping orbit on the period-1 branches of `c`:
/// the union over consecutive branch points that are both stable and jumping, and, where one
/// of two consecutive points is and the other is not, from that point to the located
/// bifurcation nearest the pair (within the pair's parameter span plus `slack`; the midpoint if
/// none was located), clipped to the continuation's range.
pub fn stable_jumping(c: &Continuation, slack: f64) -> Vec<Interval> {
    let range = Interval::new(c.config.from, c.config.to);
    let mut v = Vec::new();
    for (bi, b) in c.branches.iter().enumerate() {
        if b.period != 1 {
            continue;
        }
        let good = |p: &crate::analysis::continuation::BranchPoint| p.stable && jumps(&p.modes);
        for w in b.points.windows(2) {
            let (p, q) = (&w[0], &w[1]);
            match (good(p), good(q)) {
                (true, true) => v.push(Interval::new(p.value, q.value)),
                (true, false) | (false, true) => {
                    let g = if good(p) { p } else { q };
                    let mid = 0.5 * (p.value + q.value);
                    let reach = 0.5 * (q.value - p.value).abs() + slack;
                    let edge = c
                        .bifurcations
                        .iter()
                        .filter(|x| x.branch == bi && x.period == 1)
                        .map(|x| x.value)
                        .filter(|x| (x - mid).abs() <= reach)
                        .min_by(|a, b| (a - mid).abs().total_cmp(&(b - mid).abs()))
                        .unwrap_or(mid);
                    v.push(Interval::new(g.value, edge));
                }
                (false, false) => {}
            }
        }
    }
    intersect(&union(v), &[range])
}

fn label(r: &Classified) -> String {
    r.label()
}

/// One brute-force sweep over `rates` (Hz, in the order given) from rest.
fn brute(cfg: &StudyConfig, sys: &JumperStructure, rates: &[f64]) -> Result<Vec<BrutePoint>> {
    let spec = RunSpec {
        transient: cfg.transient,
        keep: cfg.keep,
        tolerance: 1e-6,
        samples_per_period: 16,
    };
    let omegas: Vec<f64> = rates.iter().map(|&f| cfg.omega(f)).collect();
    let first = sys.with("omega", omegas[0])?;
    let pts = sweep(&first, "omega", &omegas, &spec)?;
    let g = crate::engineering::units::STANDARD_GRAVITY;
    pts.into_iter()
        .zip(rates)
        .map(|(p, &rate_hz)| brute_point(cfg, sys, p, rate_hz, g))
        .collect()
}

fn brute_point(
    cfg: &StudyConfig,
    sys: &JumperStructure,
    p: SweepPoint,
    rate_hz: f64,
    g: f64,
) -> Result<BrutePoint> {
    let m = sys.with("omega", cfg.omega(rate_hz))?;
    let last = p.poincare.last().cloned().unwrap_or_else(|| m.rest_state());
    let dlfs = motion_dlfs(&m, &p).unwrap_or_else(|_| vec![f64::NAN; HARMONICS as usize]);
    Ok(BrutePoint {
        rate_hz,
        regime: label(&p.regime),
        period: p.period,
        lambda1: p.lambda1,
        lambda1_stderr: p.lambda1_stderr,
        contact_ratio: p.contact_fraction[0],
        dlfs,
        peak_accel_ms2: p.max_abs_rate.last().copied().unwrap_or(0.0) * g,
        x_end: last,
    })
}

/// The DLFs `r_1..r_3` of the motion a sweep point settled on: over its period from its last
/// Poincare point where it has one, else over its last [`NONPERIODIC_DLF_PERIODS`] kept
/// periods, as the mean of each period's Fourier coefficients (each period integrated from its
/// own Poincare point, which equals the integral over the whole stretch and keeps every
/// contact segment within one period).
pub fn motion_dlfs(m: &JumperStructure, p: &SweepPoint) -> Result<Vec<f64>> {
    let n = p.poincare.len();
    if n == 0 {
        return Err(Error::Zero {
            what: "kept periods",
        });
    }
    if p.period > 0 {
        let x = &p.poincare[n - 1];
        return Ok(dlfs(m, 0, 0.0, x, p.period as u32, HARMONICS)?.amplitudes);
    }
    let k = NONPERIODIC_DLF_PERIODS.min(n - 1).max(1);
    let (mut a, mut b) = (vec![0.0; HARMONICS as usize], vec![0.0; HARMONICS as usize]);
    for x in &p.poincare[n - 1 - k..n - 1] {
        let d = dlfs(m, 0, 0.0, x, 1, HARMONICS)?;
        for i in 0..a.len() {
            a[i] += d.cos[i] / k as f64;
            b[i] += d.sin[i] / k as f64;
        }
    }
    Ok(a.iter().zip(&b).map(|(a, b)| a.hypot(*b)).collect())
}

/// The kept periods a non-periodic motion's DLFs average over ([`motion_dlfs`]).
pub const NONPERIODIC_DLF_PERIODS: usize = 32;

/// The grid cell `[midpoint to the previous rate, midpoint to the next]` of point `i`.
pub fn cell(rates: &[f64], i: usize) -> Interval {
    let lo = if i == 0 {
        rates[0]
    } else {
        0.5 * (rates[i - 1] + rates[i])
    };
    let hi = if i + 1 == rates.len() {
        rates[i]
    } else {
        0.5 * (rates[i] + rates[i + 1])
    };
    Interval::new(lo, hi)
}

fn cells_where(points: &[&[BrutePoint]], pred: impl Fn(&BrutePoint) -> bool) -> Vec<Interval> {
    let mut v = Vec::new();
    for pts in points {
        let mut sorted: Vec<&BrutePoint> = pts.iter().collect();
        sorted.sort_by(|a, b| a.rate_hz.total_cmp(&b.rate_hz));
        let rates: Vec<f64> = sorted.iter().map(|p| p.rate_hz).collect();
        for (i, p) in sorted.iter().enumerate() {
            if pred(p) {
                v.push(cell(&rates, i));
            }
        }
    }
    union(v)
}

fn boundary(b: &Bifurcation, cfg: &StudyConfig) -> Boundary {
    Boundary {
        kind: b.kind,
        rate_hz: cfg.hz(b.value),
        period: b.period,
        branch: b.branch,
        check: b.check,
        multipliers: b.multipliers.iter().map(|m| [m.re, m.im]).collect(),
        x: b.x.clone(),
    }
}

/// The continued branches of one case: from the attractor reached from rest at the lowest
/// rate, from the highest where the first branch does not get there, and from `seeds`
/// (`(Omega, x)`, each continued both ways). A start whose Newton fails is skipped.
fn continue_all(
    cfg: &StudyConfig,
    sys: &JumperStructure,
    seeds: &[(f64, Vec<f64>)],
    ends: bool,
) -> Result<Vec<Continuation>> {
    let (lo, hi) = (cfg.omega(cfg.rate_from_hz), cfg.omega(cfg.rate_to_hz));
    let settle = |omega: f64| -> Result<Vec<f64>> {
        let m = sys.with("omega", omega)?;
        Ok(map_n(
            &m,
            0.0,
            &m.rest_state(),
            cfg.transient.min(400) as u32,
            false,
            &Unwatched,
        )?
        .x)
    };
    let run = |from: f64, to: f64, reverse: bool, x: &[f64]| -> Option<Continuation> {
        let mut c = ContConfig::new("omega", from, to);
        c.max_step = cfg.max_step;
        c.reverse = reverse;
        let s = sys.with("omega", if reverse { to } else { from }).ok()?;
        continue_orbit(&s, &c, x, &Unwatched).ok()
    };
    let mut out = Vec::new();
    if ends {
        let x_lo = settle(lo)?;
        let first = run(lo, hi, false, &x_lo);
        let reached_top = first.as_ref().is_some_and(|c| {
            c.branches
                .first()
                .and_then(|b| b.points.last())
                .is_some_and(|p| p.value >= hi)
        });
        out.extend(first);
        if !reached_top {
            let x_hi = settle(hi)?;
            out.extend(run(lo, hi, true, &x_hi));
        }
    }
    for (omega, x) in seeds {
        if *omega > lo {
            out.extend(run(lo, *omega, true, x));
        }
        if *omega < hi {
            out.extend(run(*omega, hi, false, x));
        }
    }
    Ok(out)
}

/// The stable period-1 set (Hz) of several continuations.
fn stable_set(cfg: &StudyConfig, conts: &[Continuation]) -> Vec<Interval> {
    let v = conts
        .iter()
        .flat_map(|c| stable_jumping(c, cfg.max_step))
        .map(|i| Interval::new(cfg.hz(i.from), cfg.hz(i.to)))
        .collect();
    union(v)
}

fn agreement(stable: &[Interval], up: &[BrutePoint], down: &[BrutePoint]) -> Agreement {
    let mut a = Agreement {
        p1_points: 0,
        p1_confirmed: 0,
        p1_unconfirmed_hz: Vec::new(),
        other_in_stable_set: 0,
    };
    for p in up.iter().chain(down) {
        if p.is_p1_jumping() {
            a.p1_points += 1;
            if contains(stable, p.rate_hz) {
                a.p1_confirmed += 1;
            } else {
                a.p1_unconfirmed_hz.push(p.rate_hz);
            }
        } else if contains(stable, p.rate_hz) {
            a.other_in_stable_set += 1;
        }
    }
    a
}

/// The DLFs along the stable period-1 jumping points of the branches, at most 100 per branch.
fn dlf_curve(
    cfg: &StudyConfig,
    sys: &JumperStructure,
    conts: &[Continuation],
) -> Result<Vec<DlfPoint>> {
    let mut out = Vec::new();
    for c in conts {
        for b in c.branches.iter().filter(|b| b.period == 1) {
            let good: Vec<_> = b
                .points
                .iter()
                .filter(|p| p.stable && jumps(&p.modes))
                .filter(|p| p.value >= c.config.from && p.value <= c.config.to)
                .collect();
            let every = good.len().div_ceil(100).max(1);
            for p in good.iter().step_by(every) {
                let m = sys.with("omega", p.value)?;
                // A contact segment too short for the quadrature's relative test (near a
                // grazing) leaves the point out of the curve.
                let Ok(d) = dlfs(&m, 0, 0.0, &p.x, 1, HARMONICS) else {
                    continue;
                };
                out.push(DlfPoint {
                    rate_hz: cfg.hz(p.value),
                    dlfs: d.amplitudes,
                    contact_ratio: d.contact_ratio,
                });
            }
        }
    }
    out.sort_by(|a, b| a.rate_hz.total_cmp(&b.rate_hz));
    Ok(out)
}

/// Analyses one structure (`mu = 0`: the rigid floor); the resonances are filled by [`run`].
pub fn analyse_case(cfg: &StudyConfig, structure_hz: f64, mu: f64, zeta: f64) -> Result<Case> {
    Ok(analyse(cfg, structure_hz, mu, zeta)?.0)
}

/// [`analyse_case`] with the continuations and the model.
pub fn analyse(
    cfg: &StudyConfig,
    structure_hz: f64,
    mu: f64,
    zeta: f64,
) -> Result<(Case, Vec<Continuation>, JumperStructure)> {
    let started = std::time::Instant::now();
    let sys = cfg.model(structure_hz, mu, zeta, cfg.rate_from_hz)?;
    let rates = cfg.sweep_rates((mu > 0.0).then_some(structure_hz));
    let up = brute(cfg, &sys, &rates)?;
    let down_rates: Vec<f64> = rates.iter().rev().copied().collect();
    let mut down = brute(cfg, &sys, &down_rates)?;
    down.reverse();
    let mut conts = continue_all(cfg, &sys, &[], true)?;
    let mut stable = stable_set(cfg, &conts);
    // Brute-force period-1 jumps the branches missed seed more continuations.
    let mut seeds: Vec<(f64, Vec<f64>)> = Vec::new();
    for p in up.iter().chain(&down) {
        if seeds.len() < MAX_EXTRA_SEEDS && p.is_p1_jumping() && !contains(&stable, p.rate_hz) {
            seeds.push((cfg.omega(p.rate_hz), p.x_end.clone()));
        }
    }
    if !seeds.is_empty() {
        conts.extend(continue_all(cfg, &sys, &seeds, false)?);
        stable = stable_set(cfg, &conts);
    }
    let mut boundaries: Vec<Boundary> = Vec::new();
    let mut unconfirmed = 0;
    let mut branches = Vec::new();
    for c in &conts {
        let offset = branches.len();
        for b in &c.branches {
            let m = |v: f64| cfg.hz(v);
            branches.push(BranchCurve {
                start_hz: b.points.first().map_or(f64::NAN, |p| m(p.value)),
                end: b.end.token().to_string(),
                points: b.points.len(),
                curve: thin(
                    b.points
                        .iter()
                        .map(|p| (m(p.value), p.x[0], p.stable, jumps(&p.modes)))
                        .collect(),
                ),
            });
        }
        for b in &c.bifurcations {
            if b.value >= c.config.from && b.value <= c.config.to {
                let mut bd = boundary(b, cfg);
                bd.branch += offset;
                if !boundaries.iter().any(|o| {
                    o.kind == bd.kind
                        && o.period == bd.period
                        && (o.rate_hz - bd.rate_hz).abs() < 1e-7
                }) {
                    boundaries.push(bd);
                }
            }
        }
        unconfirmed += c.unconfirmed.len();
    }
    boundaries.sort_by(|a, b| a.rate_hz.total_cmp(&b.rate_hz));
    let both: [&[BrutePoint]; 2] = [&up, &down];
    let periodic_n = cells_where(&both, |p| p.period >= 2 && p.regime.starts_with('P'));
    let chaotic = cells_where(&both, |p| p.regime == "chaotic");
    let bobbing = cells_where(&both, |p| p.regime == "bobbing");
    let max_lambda1 = up
        .iter()
        .chain(&down)
        .filter(|p| p.regime == "chaotic")
        .map(|p| p.lambda1)
        .fold(f64::NAN, f64::max);
    let dlf_curve = dlf_curve(cfg, &sys, &conts)?;
    let agreement = agreement(&stable, &up, &down);
    let occupied_hz = occupied_hz(cfg, &sys);
    let case = Case {
        occupied_hz,
        structure_hz,
        mu,
        zeta,
        branches,
        boundaries,
        unconfirmed,
        stable_p1: stable,
        periodic_n,
        chaotic,
        bobbing,
        max_lambda1,
        dlf_curve,
        up,
        down,
        agreement,
        resonances: Vec::new(),
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((case, conts, sys))
}

/// The natural frequencies in Hz of the contact mode of `sys` (everyone standing on the
/// structure): `Im(lambda) f_p` over the eigenvalues `lambda` of its matrix `A` with positive
/// imaginary part (`tau = 2 pi f_p t`), lowest first. On the rigid floor (`mu = 0`) one of them
/// is the structure's own `f_s`, the other the person's damped frequency.
pub fn occupied_hz(cfg: &StudyConfig, sys: &JumperStructure) -> Vec<f64> {
    let a = sys.mode_spec(1).a;
    let mut f: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| l.im * cfg.person_hz)
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// The rigid floor's DLFs at one rate ([`stable_dlfs_at`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// The rate, Hz.
    pub rate_hz: f64,
    /// `r_1..r_3` of the stable period-1 jumping orbit with the largest `r_1` (`None`: the
    /// rigid floor has none there).
    pub dlfs: Option<Vec<f64>>,
}

/// The resonances of `case` against the rigid floor `rigid`, with the rigid floor's DLFs at
/// the resonant rates in `reference`.
pub fn resonances(
    cfg: &StudyConfig,
    case: &Case,
    rigid: &Case,
    reference: &[Reference],
) -> Vec<Resonance> {
    let range = Interval::new(cfg.rate_from_hz, cfg.rate_to_hz);
    cfg.resonant_rates(case.structure_hz)
        .into_iter()
        .map(|(h, f)| {
            let band = intersect(
                &[Interval::new(
                    f * (1.0 - cfg.window),
                    f * (1.0 + cfg.window),
                )],
                &[range],
            )
            .first()
            .copied()
            .unwrap_or(Interval::new(f, f));
            let rigid_in = intersect(&rigid.stable_p1, &[band]);
            let lost = difference(&rigid_in, &case.stable_p1);
            let none = complement(&case.stable_p1, band);
            let k = (h - 1) as usize;
            let at =
                |pts: &[BrutePoint]| pts.iter().find(|p| (p.rate_hz - f).abs() < 1e-12).cloned();
            let rigid_r = reference
                .iter()
                .find(|r| (r.rate_hz - f).abs() < 1e-12)
                .and_then(|r| r.dlfs.as_ref())
                .map(|d| d[k]);
            let drop = |pts: &[BrutePoint]| match (at(pts), rigid_r) {
                (Some(p), Some(r)) if r > 0.0 => p.dlfs[k] / r,
                _ => f64::NAN,
            };
            let accel = |pts: &[BrutePoint]| at(pts).map_or(f64::NAN, |p| p.peak_accel_ms2);
            Resonance {
                harmonic: h,
                rate_hz: f,
                band,
                lost_hz: measure(&lost),
                none_hz: measure(&none),
                stable_at_resonance: contains(&case.stable_p1, f),
                drop_out: [drop(&case.up), drop(&case.down)],
                peak_accel_ms2: [accel(&case.up), accel(&case.down)],
            }
        })
        .collect()
}

/// The DLFs `r_1..r_3` of the stable period-1 jumping orbits of `conts` at `rate_hz` (of the
/// largest `r_1` where several coexist): Newton at the rate from each pair of consecutive
/// stable jumping branch points that brackets it; `None` where there is none.
pub fn stable_dlfs_at(
    cfg: &StudyConfig,
    sys: &JumperStructure,
    conts: &[Continuation],
    rate_hz: f64,
) -> Result<Option<Vec<f64>>> {
    let w = cfg.omega(rate_hz);
    let m = sys.with("omega", w)?;
    let mut best: Option<Vec<f64>> = None;
    for c in conts {
        for b in c.branches.iter().filter(|b| b.period == 1) {
            for pair in b.points.windows(2) {
                let (p, q) = (&pair[0], &pair[1]);
                let good =
                    |p: &crate::analysis::continuation::BranchPoint| p.stable && jumps(&p.modes);
                if !(good(p) && good(q) && Interval::new(p.value, q.value).contains(w)) {
                    continue;
                }
                let from = if (p.value - w).abs() <= (q.value - w).abs() {
                    &p.x
                } else {
                    &q.x
                };
                let Ok(o) = find(&m, 0.0, 1, from, 1e-12, 40, &Unwatched) else {
                    continue;
                };
                if o.period != 1 || !o.stable() {
                    continue;
                }
                let Ok(d) = dlfs(&m, 0, 0.0, &o.x, 1, HARMONICS) else {
                    continue;
                };
                if d.contact_ratio < 1.0 && best.as_ref().is_none_or(|b| d.amplitudes[0] > b[0]) {
                    best = Some(d.amplitudes);
                }
            }
        }
    }
    Ok(best)
}

/// Runs the study, calling `watch`'s tick after the rigid floor and after each case (from the
/// worker threads). `watch` is checked before the rigid floor's reference rates and before each
/// case: once it asks to stop, the cases not started are skipped, and the study returns
/// [`crate::Error::Cancelled`] when the ones running end.
pub fn run(cfg: &StudyConfig, watch: &dyn Watch) -> Result<Study> {
    use rayon::prelude::*;
    cfg.validate()?;
    let started = std::time::Instant::now();
    let cases = cfg.cases();
    let (rigid, results) = rayon::join(
        || -> Result<(Case, Vec<Reference>)> {
            let (rigid, conts, sys) = analyse(cfg, cfg.structure_hz[0], 0.0, cfg.damping[0])?;
            let mut rates: Vec<f64> = cfg
                .structure_hz
                .iter()
                .flat_map(|&fs| cfg.resonant_rates(fs))
                .map(|(_, f)| f)
                .collect();
            rates.sort_by(f64::total_cmp);
            rates.dedup();
            let reference = rates
                .into_iter()
                .map(|f| {
                    watch.check()?;
                    Ok(Reference {
                        rate_hz: f,
                        dlfs: stable_dlfs_at(cfg, &sys, &conts, f)?,
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            watch.tick();
            Ok((rigid, reference))
        },
        || {
            cases
                .par_iter()
                .map(|&(fs, mu, zeta)| {
                    watch.check()?;
                    let r = analyse_case(cfg, fs, mu, zeta);
                    watch.tick();
                    r
                })
                .collect::<Vec<_>>()
        },
    );
    watch.check()?;
    let (rigid, reference) = rigid?;
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        let mut c = r?;
        c.resonances = resonances(cfg, &c, &rigid, &reference);
        out.push(c);
    }
    let calibration = calibration_table(cfg);
    let trends = verdict(cfg, &out);
    Ok(Study {
        config: cfg.clone(),
        calibration,
        rigid,
        reference,
        cases: out,
        trends,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The rigid-floor calibration to contact ratio 1/3 ([`crate::engineering::jumping::calibrate`]) at each
/// of the configured rates.
pub fn calibration_table(cfg: &StudyConfig) -> Vec<CalibrationRow> {
    cfg.calibration_rates_hz
        .iter()
        .map(|&f| {
            match calibrate(
                &Target::ContactRatio(1.0 / 3.0),
                (1.0, cfg.person_damping),
                cfg.omega(f),
            ) {
                Ok(c) => CalibrationRow {
                    rate_hz: f,
                    amplitude: Some(c.amplitude),
                    spectral_radius: Some(c.orbit.spectral_radius()),
                    note: String::new(),
                },
                Err(e) => CalibrationRow {
                    rate_hz: f,
                    amplitude: None,
                    spectral_radius: None,
                    note: e.to_string(),
                },
            }
        })
        .collect()
}

/// The trends of both metrics at each resonance over mass ratio and damping, per structure
/// frequency and harmonic ([`Trend`]).
pub fn verdict(cfg: &StudyConfig, cases: &[Case]) -> Vec<Trend> {
    let mut out = Vec::new();
    for &fs in &cfg.structure_hz {
        for (h, _) in cfg.resonant_rates(fs) {
            for metric in [Metric::LostHz, Metric::DropOut] {
                let table: Vec<Vec<f64>> = cfg
                    .mass_ratios
                    .iter()
                    .map(|&mu| {
                        cfg.damping
                            .iter()
                            .map(|&zeta| {
                                cases
                                    .iter()
                                    .find(|c| c.structure_hz == fs && c.mu == mu && c.zeta == zeta)
                                    .and_then(|c| c.resonances.iter().find(|r| r.harmonic == h))
                                    .map_or(f64::NAN, |r| metric.of(r))
                            })
                            .collect()
                    })
                    .collect();
                out.push(trend(metric, fs, h, &cfg.mass_ratios, &cfg.damping, table));
            }
        }
    }
    out
}

/// The [`Trend`] of one table `table[i][j]` (mass ratio `i`, damping `j`).
pub fn trend(
    metric: Metric,
    structure_hz: f64,
    harmonic: u32,
    mass_ratios: &[f64],
    damping: &[f64],
    table: Vec<Vec<f64>>,
) -> Trend {
    let order = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        idx
    };
    let (mi, zi) = (order(mass_ratios), order(damping));
    let tol = metric.tolerance();
    // Badness must not rise along the sequence (each step at most `tol` up).
    let never_worse = |seq: &[f64]| {
        seq.iter().all(|v| v.is_finite())
            && seq
                .windows(2)
                .all(|w| metric.badness(w[1]) <= metric.badness(w[0]) + tol)
    };
    let damping_helps = mi
        .iter()
        .filter(|&&i| never_worse(&zi.iter().map(|&j| table[i][j]).collect::<Vec<_>>()))
        .count();
    // Heavier structure = smaller mu: walk mu downwards.
    let mass_helps = zi
        .iter()
        .filter(|&&j| never_worse(&mi.iter().rev().map(|&i| table[i][j]).collect::<Vec<_>>()))
        .count();
    let worst = table[*mi.last().unwrap_or(&0)][*zi.first().unwrap_or(&0)];
    let best = table[*mi.first().unwrap_or(&0)][*zi.last().unwrap_or(&0)];
    Trend {
        metric,
        structure_hz,
        harmonic,
        mass_ratios: mass_ratios.to_vec(),
        damping: damping.to_vec(),
        reproduces: damping_helps == mass_ratios.len()
            && mass_helps == damping.len()
            && metric.badness(worst) > metric.badness(best) + tol,
        damping_helps,
        mass_helps,
        worst,
        best,
        table,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_transitions_and_the_ends() {
        let curve: Vec<(f64, f64, bool, bool)> =
            (0..1001).map(|i| (i as f64, 0.0, i < 537, true)).collect();
        let t = thin(curve);
        assert!(t.len() <= CURVE_POINTS + 4, "{}", t.len());
        for want in [0.0, 536.0, 537.0, 1000.0] {
            assert!(t.iter().any(|p| p.0 == want), "{want}");
        }
        assert!(t.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
