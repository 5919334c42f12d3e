//! Scenario files: a crowd on a structure in SI units (TOML), turned into the non-dimensional
//! parameters of the coupled model (docs/model.md, "A structure that responds").
//!
//! The person of group 1 is the reference: `omega = 2 pi f_1`, `y_s = g / omega^2`,
//! `tau = omega t`. From the file's SI values:
//!
//! ```text
//! Omega = rate_hz / f_1              beta = f_s / f_1            r_k = f_k / f_1
//! mu_k  = people_k mass_k / M        zeta, gamma_k, phi_k as given
//! a_k   = A_k / (m_k g)  (body weights)        p = F_p / (M g)
//! ```
//!
//! Phases are degrees in the file and radians in [`Harmonic`]. Every key, its unit and default
//! are listed in `docs/scenario.md`; `examples/scenarios/grandstand.toml` is a worked example.
//!
//! ```
//! let s = saltus::engineering::scenario::Scenario::parse(
//!     r#"
//! rate_hz = 2.0
//! [structure]
//! natural_hz = 4.0
//! damping_ratio = 0.02
//! modal_mass_kg = 20000.0
//! [[groups]]
//! people = 100
//! mass_kg = 80.0
//! natural_hz = 3.0
//! damping_ratio = 0.1
//! "#,
//!     "inline.toml",
//! )?;
//! assert_eq!(s.params.structure.beta, 4.0 / 3.0);
//! assert_eq!(s.params.groups[0].mu, 0.4);
//! # Ok::<(), saltus::Error>(())
//! ```
//!
//! Errors are one line, [`Error::Scenario`], naming the key as the file spells it (groups and
//! harmonics are counted from 1, as the model numbers its groups) and the line:
//! `groups[1].mass_kg = -80: must be > 0 (line 14)`.

use crate::analysis::simulate::Admissibility;
use crate::analysis::simulate::{
    MAX_PERIODS, MAX_SAMPLES, MAX_SAMPLES_PER_PERIOD, MAX_TRANSIENT, RunConfig,
};
use crate::engine::system::Hybrid as _;
use crate::engineering::units::{STANDARD_GRAVITY, SiScale};
use crate::error::{Error, Result};
use crate::models::jumper_floor::model::{OMEGA_MAX, OMEGA_MIN};
use crate::models::jumper_structure::{CoupledParams, Group, Harmonic, JumperStructure, Structure};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// Largest non-dimensional ratio the coupled model accepts (`beta`, `r_k`, `mu_k`, ...).
const RATIO_MAX: f64 = 1e3;
/// Largest non-dimensional forcing amplitude or phase (radians) the coupled model accepts.
const FORCING_MAX: f64 = 1e6;
/// Largest harmonic number.
const HARMONIC_MAX: i64 = 64;
/// Default leg-compression limit, in units of the reference `y_s` (the paper's -12.8).
const COMPRESSION_LIMIT: f64 = -12.8;

// ---------------------------------------------------------------------------------------------
// The file, as written (SI units, with spans for error messages).
// ---------------------------------------------------------------------------------------------

/// The top level of a scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScenario {
    /// Free text shown by `describe`.
    #[serde(default)]
    title: Option<String>,
    /// Base rate of all forcing (the jumping rate), Hz.
    rate_hz: Spanned<f64>,
    /// Gravitational acceleration, m/s^2 (default 9.80665).
    #[serde(default)]
    gravity_m_s2: Option<Spanned<f64>>,
    structure: FileStructure,
    /// `[[groups]]`: groups of people, each moving as one.
    #[serde(default)]
    groups: Option<Spanned<Vec<FileGroup>>>,
    /// `[[crowd]]`: crowds of individuals described by distributions
    /// ([`crate::engineering::crowd`]), expanded after the groups.
    #[serde(default)]
    crowd: Option<Spanned<Vec<FileCrowd>>>,
    /// Extra points where vibration is assessed (several modes only).
    #[serde(default)]
    points: Option<Spanned<Vec<FilePoint>>>,
    #[serde(default)]
    initial: Option<FileInitial>,
    #[serde(default)]
    run: Option<FileRun>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileStructure {
    /// The one mode's keys (`[structure]`), or none of them with `modes` or `modes_csv`.
    #[serde(default)]
    natural_hz: Option<Spanned<f64>>,
    #[serde(default)]
    damping_ratio: Option<Spanned<f64>>,
    #[serde(default)]
    modal_mass_kg: Option<Spanned<f64>>,
    #[serde(default)]
    shaker: Vec<FileShaker>,
    /// `[[structure.modes]]`: several modes inline.
    #[serde(default)]
    modes: Option<Spanned<Vec<FileMode>>>,
    /// `structure.modes_csv = "modes.csv"`: the modes from a file (relative to the scenario's).
    #[serde(default)]
    modes_csv: Option<Spanned<String>>,
}

/// One `[[structure.modes]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileMode {
    natural_hz: Spanned<f64>,
    damping_ratio: Spanned<f64>,
    modal_mass_kg: Spanned<f64>,
}

/// One `[[points]]` entry: a point where vibration is assessed.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePoint {
    name: Spanned<String>,
    mode_shape: Spanned<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileShaker {
    n: Spanned<i64>,
    amplitude_n: Spanned<f64>,
    #[serde(default)]
    phase_deg: Option<Spanned<f64>>,
    /// The mode it drives (1-based), with several modes.
    #[serde(default)]
    mode: Option<Spanned<i64>>,
    /// Or the mode-shape values where it stands, one per mode.
    #[serde(default)]
    mode_shape: Option<Spanned<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileGroup {
    #[serde(default)]
    name: Option<String>,
    people: Spanned<i64>,
    #[serde(default)]
    mass_kg: Option<Spanned<f64>>,
    natural_hz: Spanned<f64>,
    damping_ratio: Spanned<f64>,
    /// A number (one mode) or one value per mode.
    #[serde(default)]
    mode_shape: Option<Spanned<toml::Value>>,
    /// The zone of `structure.modes_csv` the group stands in.
    #[serde(default)]
    zone: Option<Spanned<String>>,
    /// This group's own jumping rate, Hz (default: the scenario's `rate_hz`).
    #[serde(default)]
    rate_hz: Option<Spanned<f64>>,
    #[serde(default)]
    actuator: Vec<FileActuator>,
    /// The jump named by its target: the actuator is calibrated on a rigid floor on load.
    #[serde(default)]
    jump: Option<Spanned<FileJump>>,
}

/// One `[[crowd]]` table: how many people, which share jumps, and the distribution of each
/// person's values (a number, `{ mean, sd, low?, high? }` or `{ low, high }`), expanded from
/// `seed` into `individuals` groups ([`crate::engineering::crowd`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileCrowd {
    #[serde(default)]
    name: Option<String>,
    people: Spanned<i64>,
    #[serde(default)]
    individuals: Option<Spanned<i64>>,
    #[serde(default)]
    active_share: Option<Spanned<f64>>,
    #[serde(default)]
    seed: Option<Spanned<i64>>,
    #[serde(default)]
    mass_kg: Option<Spanned<toml::Value>>,
    #[serde(default)]
    natural_hz: Option<Spanned<toml::Value>>,
    #[serde(default)]
    damping_ratio: Option<Spanned<toml::Value>>,
    #[serde(default)]
    rate_hz: Option<Spanned<toml::Value>>,
    #[serde(default)]
    amplitude_bw: Option<Spanned<toml::Value>>,
    #[serde(default)]
    phase_deg: Option<Spanned<toml::Value>>,
    #[serde(default)]
    passive_natural_hz: Option<Spanned<toml::Value>>,
    #[serde(default)]
    passive_damping_ratio: Option<Spanned<toml::Value>>,
    #[serde(default)]
    mode_shape: Option<Spanned<toml::Value>>,
    #[serde(default)]
    zone: Option<Spanned<String>>,
}

/// `jump = { rate_hz = 2.0, contact_ratio = 0.33 }`: exactly one target.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileJump {
    #[serde(default)]
    rate_hz: Option<Spanned<f64>>,
    #[serde(default)]
    contact_ratio: Option<Spanned<f64>>,
    #[serde(default)]
    jump_height_m: Option<Spanned<f64>>,
    #[serde(default)]
    dlfs: Option<Spanned<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileActuator {
    n: Spanned<i64>,
    #[serde(default)]
    amplitude_bw: Option<Spanned<f64>>,
    #[serde(default)]
    amplitude_n: Option<Spanned<f64>>,
    #[serde(default)]
    phase_deg: Option<Spanned<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileInitial {
    #[serde(default)]
    structure_displacement_m: Option<Spanned<f64>>,
    #[serde(default)]
    structure_velocity_m_s: Option<Spanned<f64>>,
    #[serde(default)]
    groups: Option<Spanned<Vec<FileInitialGroup>>>,
    /// Each mode's displacement `q_j`, m (one per mode).
    #[serde(default)]
    modal_displacement_m: Option<Spanned<Vec<f64>>>,
    /// Each mode's velocity `q_j'`, m/s (one per mode).
    #[serde(default)]
    modal_velocity_m_s: Option<Spanned<Vec<f64>>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileInitialGroup {
    #[serde(default)]
    relative_displacement_m: Option<Spanned<f64>>,
    #[serde(default)]
    relative_velocity_m_s: Option<Spanned<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRun {
    #[serde(default)]
    transient: Option<Spanned<i64>>,
    #[serde(default)]
    periods: Option<Spanned<i64>>,
    #[serde(default)]
    samples_per_period: Option<Spanned<i64>>,
    #[serde(default)]
    force_limit_bw: Option<Spanned<f64>>,
    #[serde(default)]
    compression_limit_m: Option<Spanned<f64>>,
    #[serde(default)]
    tolerance: Option<Spanned<f64>>,
    #[serde(default)]
    engine: Option<Spanned<String>>,
}

// ---------------------------------------------------------------------------------------------
// The public result.
// ---------------------------------------------------------------------------------------------

/// A loaded scenario: the non-dimensional model, its SI scale, the initial state and the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// The file's name as given to [`Scenario::parse`] (or `"flags"` for [`Scenario::one_group`]).
    pub file: String,
    /// The non-dimensional parameters of the coupled model, validated. With several modes
    /// ([`Scenario::modes`]) this is mode 1 alone (its `beta_1`, `zeta_1`, `mu_k1`, `phi_k1` and
    /// shaker), for the values every model shares (`Omega`, `r_k`, `gamma_k`, the actuators);
    /// [`Scenario::model`] then refuses, and [`Scenario::crowd_system`] is the whole model.
    pub params: CoupledParams,
    /// Conversion between the non-dimensional model and SI units (with several modes, mode 1's
    /// modal mass is the unit of mass).
    pub si: SiScale,
    /// The non-dimensional initial state `(z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M,
    /// w_M')`, of dimension `2K + 2M` (`M = 1`: `(..., w, w')`).
    pub initial: Vec<f64>,
    /// What a run computes and keeps.
    pub run: RunSettings,
    /// The SI inputs with every default filled in (what [`Scenario::describe`] shows).
    pub input: SiInput,
    /// Several structural modes (`[[structure.modes]]` or `structure.modes_csv` with two or
    /// more modes), `None` for one (a one-mode file in either form is the model of `params`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<crate::engineering::modes::ModalStructure>,
    /// For a scenario of the one-mode engine (`modes` is `None`): the same model in the crowd
    /// engine's form, for [`Scenario::on_crowd_engine`]. Not part of the scenario's identity
    /// (it is derived from the rest).
    #[serde(skip)]
    crowd_form: Option<crate::engineering::modes::ModalStructure>,
}

/// The SI inputs of a scenario, defaults filled in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SiInput {
    /// Free-text title (`title`).
    pub title: Option<String>,
    /// Base rate of all forcing, Hz (`rate_hz`).
    pub rate_hz: f64,
    /// Gravitational acceleration, m/s^2 (`gravity_m_s2`).
    pub gravity_m_s2: f64,
    /// Structure natural frequency, Hz (`structure.natural_hz`).
    pub structure_hz: f64,
    /// Structure damping ratio (`structure.damping_ratio`).
    pub structure_damping: f64,
    /// Modal mass, kg (`structure.modal_mass_kg`).
    pub modal_mass_kg: f64,
    /// Shaker harmonics: `(n, amplitude N, phase deg)`.
    pub shaker: Vec<(u32, f64, f64)>,
    /// The groups.
    pub groups: Vec<SiGroup>,
}

/// One group's SI inputs, defaults filled in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SiGroup {
    /// Label (`name`).
    pub name: Option<String>,
    /// Number of people.
    pub people: u32,
    /// Mass of one person, kg.
    pub mass_kg: f64,
    /// Natural frequency of one person, Hz.
    pub natural_hz: f64,
    /// Damping ratio of the leg.
    pub damping_ratio: f64,
    /// Mode shape value where the group stands (with several modes, mode 1's; every mode's is
    /// in [`Scenario::modes`]).
    pub mode_shape: f64,
    /// The zone of `structure.modes_csv` the group stands in, if it names one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zone: Option<String>,
    /// The group's jumping rate, Hz (`rate_hz` of the group, else of the scenario): its
    /// actuator's harmonic `n` is at `n` times this.
    pub rate_hz: f64,
    /// Actuator harmonics: `(n, amplitude N per person, phase deg)` (for a `jump`, the
    /// calibrated first harmonic).
    pub actuator: Vec<(u32, f64, f64)>,
    /// The calibration of a jump named by its target (`jump = {...}`), if the file gave one.
    pub jump: Option<JumpCalibration>,
    /// The `[[crowd]]` (1-based) this group is an individual of, if it is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crowd: Option<u32>,
}

/// How a group's `jump = {...}` was met: the actuator found by [`crate::engineering::jumping::calibrate`]
/// on a rigid floor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JumpCalibration {
    /// The target as the file gave it (`contact_ratio`, `jump_height_m` or `dlfs`).
    pub key: String,
    /// The target values (one, or the DLFs).
    pub target: Vec<f64>,
    /// What the calibrated jumper achieves: the contact ratio, the jump height in m, or the
    /// RMS misfit of the DLFs.
    pub achieved: f64,
    /// `achieved - target` (the RMS misfit for DLFs).
    pub error: f64,
    /// The actuator amplitude found (first harmonic, phase 0), body weights.
    pub amplitude_bw: f64,
    /// The calibrated jumper's DLFs on the rigid floor, body weights (harmonics 1..).
    pub dlfs: Vec<f64>,
    /// The calibrated orbit's `(z, z')` at `tau = 0` on the rigid floor, non-dimensional: the
    /// group's initial state unless `[initial]` sets it (the group is already jumping).
    pub orbit_state: [f64; 2],
}

/// What a run of a scenario computes and keeps (the file's `[run]` table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// Forcing periods simulated and discarded first (default 200).
    pub transient: u64,
    /// Forcing periods kept (default 100).
    pub periods: u64,
    /// Dense samples per kept period (default 64; 0 for none).
    pub samples_per_period: u32,
    /// Limits of physical admissibility, non-dimensional: `f_min` in body weights (default -5),
    /// `z_min` in units of the reference `y_s` (default -12.8).
    pub admissibility: Admissibility,
    /// Tolerance of the periodicity test on the Poincare points (default 1e-6).
    pub tolerance: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        let c = RunConfig::default();
        RunSettings {
            transient: c.transient,
            periods: c.periods,
            samples_per_period: c.samples_per_period,
            admissibility: Admissibility {
                f_min: c.admissibility.f_min,
                z_min: COMPRESSION_LIMIT,
            },
            tolerance: c.tolerance,
        }
    }
}

impl RunSettings {
    /// The same settings as the single-person engine's [`RunConfig`].
    pub fn config(&self) -> RunConfig {
        RunConfig {
            transient: self.transient,
            periods: self.periods,
            samples_per_period: self.samples_per_period,
            admissibility: self.admissibility,
            tolerance: self.tolerance,
        }
    }
}

/// The one-group case from flags: the parameters a command line offers, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OneGroup {
    /// The person's natural frequency, Hz (`groups[1].natural_hz`).
    pub person_hz: f64,
    /// The person's leg damping ratio (`groups[1].damping_ratio`).
    pub person_damping: f64,
    /// Mass of one person, kg (`groups[1].mass_kg`).
    pub mass_kg: f64,
    /// Number of people (`groups[1].people`).
    pub people: u32,
    /// Structure natural frequency, Hz (`structure.natural_hz`).
    pub structure_hz: f64,
    /// Structure damping ratio (`structure.damping_ratio`).
    pub structure_damping: f64,
    /// Modal mass, kg (`structure.modal_mass_kg`).
    pub modal_mass_kg: f64,
    /// Jumping rate, Hz (`rate_hz`).
    pub rate_hz: f64,
    /// First-harmonic actuator amplitude, body weights, phase 0 (0: passive people).
    pub actuator_bw: f64,
    /// First-harmonic shaker amplitude, N, phase 0 (0: no shaker).
    pub shaker_n: f64,
}

impl Default for OneGroup {
    /// The grandstand of docs/model.md's typical values: 100 people of 80 kg with bent knees
    /// (3 Hz, damping 0.1) on a 4 Hz, 2 % mode of 20 t, jumping at 2 Hz with an actuator of one
    /// body weight.
    fn default() -> Self {
        OneGroup {
            person_hz: 3.0,
            person_damping: 0.1,
            mass_kg: 80.0,
            people: 100,
            structure_hz: 4.0,
            structure_damping: 0.02,
            modal_mass_kg: 20000.0,
            rate_hz: 2.0,
            actuator_bw: 1.0,
            shaker_n: 0.0,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Errors with key and line.
// ---------------------------------------------------------------------------------------------

/// Where the text is (for line numbers) and what the file is called.
struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    /// The 1-based line of a byte offset, if the scenario came from text.
    fn line_of(&self, offset: usize) -> Option<usize> {
        if self.text.is_empty() {
            return None;
        }
        let offset = offset.min(self.text.len());
        Some(
            self.text.as_bytes()[..offset]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1,
        )
    }

    fn at(&self, span: &Range<usize>) -> String {
        match self.line_of(span.start) {
            Some(l) => format!(" (line {l})"),
            None => String::new(),
        }
    }

    fn error(&self, message: String) -> Error {
        Error::Scenario {
            file: self.file.to_string(),
            message,
        }
    }

    /// `key = value: requirement (line N)`.
    fn bad(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        span: &Range<usize>,
        req: &str,
    ) -> Error {
        self.error(format!("{key} = {}: {req}{}", echo(&value), self.at(span)))
    }

    /// A finite number satisfying `ok`.
    fn num(&self, key: &str, v: &Spanned<f64>, ok: impl Fn(f64) -> bool, req: &str) -> Result<f64> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.bad(key, x, &v.span(), "must be a finite number"));
        }
        if !ok(x) {
            return Err(self.bad(key, x, &v.span(), req));
        }
        Ok(x)
    }

    fn positive(&self, key: &str, v: &Spanned<f64>) -> Result<f64> {
        self.num(key, v, |x| x > 0.0, "must be > 0")
    }

    fn non_negative(&self, key: &str, v: &Spanned<f64>) -> Result<f64> {
        self.num(key, v, |x| x >= 0.0, "must be >= 0")
    }

    fn finite(&self, key: &str, v: &Spanned<f64>) -> Result<f64> {
        self.num(key, v, |_| true, "")
    }

    /// An optional number with a default.
    fn or(
        &self,
        key: &str,
        v: &Option<Spanned<f64>>,
        default: f64,
        check: impl Fn(&Self, &str, &Spanned<f64>) -> Result<f64>,
    ) -> Result<f64> {
        match v {
            Some(v) => check(self, key, v),
            None => Ok(default),
        }
    }

    /// An integer in `lo..=hi`.
    fn int(&self, key: &str, v: &Spanned<i64>, lo: i64, hi: i64) -> Result<i64> {
        let x = *v.get_ref();
        if x < lo || x > hi {
            // Limits of the integer type are not worth reading out.
            let req = if hi >= i64::from(u32::MAX) && x < lo {
                format!("must be >= {lo}")
            } else {
                format!("must be in {lo}..={hi}")
            };
            return Err(self.bad(key, x, &v.span(), &req));
        }
        Ok(x)
    }

    /// A derived non-dimensional value out of the model's range, blamed on the SI key.
    fn derived(
        &self,
        key: &str,
        v: &Spanned<f64>,
        what: &str,
        value: f64,
        ok: bool,
        req: &str,
    ) -> Result<()> {
        if ok && value.is_finite() {
            return Ok(());
        }
        Err(self.error(format!(
            "{key} = {} gives {what} = {value:e}, which {req}{}",
            v.get_ref(),
            self.at(&v.span())
        )))
    }

    /// A phase of `deg` degrees in radians; where the file gives it (`v`), checked to lie
    /// within `+-1e6` rad and blamed on `key`.
    fn phase(&self, key: &str, v: &Option<Spanned<f64>>, deg: f64) -> Result<f64> {
        let rad = deg.to_radians();
        if let Some(p) = v {
            self.derived(
                key,
                p,
                "the phase in radians",
                rad,
                rad.abs() <= FORCING_MAX,
                "must lie within +-1e6",
            )?;
        }
        Ok(rad)
    }

    /// toml's own error (syntax, unknown key, missing key, wrong type) as one line:
    /// `key: message (line N, column C)`.
    fn toml_error(&self, e: &toml::de::Error) -> Error {
        let message = e
            .message()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
            .replace("expected i64", "expected an integer")
            .replace("expected f64", "expected a number");
        let Some(span) = e.span() else {
            return self.error(message);
        };
        let (line, column) = line_column(self.text, span.start);
        // A missing key is reported at its table: name the table, not the table's first key.
        let table_only = message.starts_with("missing field");
        let key = key_at(self.text, span.start, table_only);
        let key = if key.is_empty() {
            String::new()
        } else {
            format!("{}: ", echo(&key))
        };
        self.error(format!("{key}{message} (line {line}, column {column})"))
    }
}

/// A value as an error message shows it: at most [`ECHO_MAX`] characters, the rest elided, so
/// that a huge value in a file does not make a huge message.
fn echo(value: &impl std::fmt::Display) -> String {
    let text = value.to_string();
    match text.char_indices().nth(ECHO_MAX) {
        Some((cut, _)) => format!("{}... ({} characters)", &text[..cut], text.chars().count()),
        None => text,
    }
}

/// The most characters of a value an error message shows.
const ECHO_MAX: usize = 80;

/// The largest scenario accepted, bytes: far above any hand-written file (the examples are
/// about 2 kB), far below what would exhaust memory.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// Best-effort name of the key at a byte offset, as messages spell it (`groups[2].mass_kg`,
/// arrays of tables counted from 1): the table header in force there, plus the key of the line.
/// Plain headers and bare keys only; dotted keys and inline tables are named as written.
fn key_at(text: &str, offset: usize, table_only: bool) -> String {
    // Counts of each array of tables seen, by its dotted path; reset under a new parent entry.
    // Ordered, so that the entries under a path are one range: linear in the file's size for
    // any number of headers.
    let mut counts: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
    let mut table = String::new();
    let mut pos = 0;
    for raw in text.split_inclusive('\n') {
        let end = pos + raw.len();
        let line = raw.trim();
        let is_header = line.starts_with('[');
        if is_header {
            let array = line.starts_with("[[");
            let inner = line
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim();
            let parts: Vec<&str> = inner.split('.').map(str::trim).collect();
            let path = parts.join(".");
            if array {
                // '/' follows '.': the range holds exactly the paths under `path.`.
                let under: Vec<String> = counts
                    .range(format!("{path}.")..format!("{path}/"))
                    .map(|(p, _)| p.clone())
                    .collect();
                for p in under {
                    counts.remove(&p);
                }
                *counts.entry(path.clone()).or_insert(0) += 1;
            }
            // A header deeper than any scenario's is named as written (numbering it would cost
            // the square of its depth).
            table = if parts.len() > 8 {
                path
            } else {
                let mut named = String::new();
                let mut prefix = String::new();
                for (i, part) in parts.iter().enumerate() {
                    if i > 0 {
                        prefix.push('.');
                        named.push('.');
                    }
                    prefix.push_str(part);
                    named.push_str(part);
                    if let Some(c) = counts.get(&prefix) {
                        let _ = write!(named, "[{c}]");
                    }
                }
                named
            };
        }
        if offset < end || end == text.len() {
            if is_header || table_only {
                return table;
            }
            let key = line
                .split_once('=')
                .map(|(k, _)| k.trim())
                .filter(|k| !k.is_empty() && !k.starts_with('#'))
                .unwrap_or("");
            return match (table.is_empty(), key.is_empty()) {
                (_, true) => table,
                (true, false) => key.to_string(),
                (false, false) => format!("{table}.{key}"),
            };
        }
        pos = end;
    }
    table
}

// ---------------------------------------------------------------------------------------------
// Loading.
// ---------------------------------------------------------------------------------------------

impl Scenario {
    /// The names of the state's components, in the order of [`Scenario::initial`]: the
    /// people's (`z`, `zdot` for one group, `z1`, `z1dot`, ... for several), then the
    /// structure's (`w`, `wdot` for one mode, `w1`, `w1dot`, ... for several).
    pub fn state_names(&self) -> Vec<String> {
        match &self.modes {
            None => crate::models::jumper_structure::coupled_state_names(self.params.groups.len()),
            Some(ms) => crate::analysis::simulate::series_state_names(
                self.params.groups.len(),
                ms.mode_count(),
            ),
        }
    }

    /// Reads and parses a scenario file ([`Scenario::parse`]); the file's name in messages is
    /// the path as given.
    ///
    /// Only a regular file of at most [`MAX_SCENARIO_BYTES`] is read: a device, a FIFO (which
    /// would block) or a larger file is refused before reading.
    pub fn load(path: &Path) -> Result<Scenario> {
        use std::io::Read as _;
        let name = path.display().to_string();
        let fail = |message: String| Error::Scenario {
            file: name.clone(),
            message,
        };
        let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        if !meta.is_file() {
            return Err(fail("not a regular file".into()));
        }
        if meta.len() > MAX_SCENARIO_BYTES {
            return Err(fail(format!(
                "{} bytes, more than the {MAX_SCENARIO_BYTES} a scenario may have",
                meta.len()
            )));
        }
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_string(&mut text))
            .map_err(|e| fail(format!("cannot read: {e}")))?;
        Scenario::parse(&text, &name)
    }

    /// Parses a scenario from TOML text; `file_name` names it in messages. Checks every key,
    /// then [`CoupledParams::validate`].
    pub fn parse(text: &str, file_name: &str) -> Result<Scenario> {
        if text.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(Error::Scenario {
                file: file_name.to_string(),
                message: format!(
                    "{} bytes, more than the {MAX_SCENARIO_BYTES} a scenario may have",
                    text.len()
                ),
            });
        }
        let ctx = Ctx {
            file: file_name,
            text,
        };
        let raw: FileScenario = toml::from_str(text).map_err(|e| ctx.toml_error(&e))?;
        build(&ctx, raw)
    }

    /// The one-group scenario of a command line's flags, checked as a file with the same
    /// values would be (messages name the file's keys, `groups[1].mass_kg`, without lines).
    /// Everyone starts standing at rest, structure at its static deflection; default run.
    pub fn one_group(spec: &OneGroup) -> Result<Scenario> {
        let s = |v: f64| Spanned::new(0..0, v);
        let harmonic = |a: f64| a != 0.0;
        let raw = FileScenario {
            title: None,
            rate_hz: s(spec.rate_hz),
            gravity_m_s2: None,
            structure: FileStructure {
                natural_hz: Some(s(spec.structure_hz)),
                damping_ratio: Some(s(spec.structure_damping)),
                modal_mass_kg: Some(s(spec.modal_mass_kg)),
                modes: None,
                modes_csv: None,
                shaker: if harmonic(spec.shaker_n) {
                    vec![FileShaker {
                        n: Spanned::new(0..0, 1),
                        amplitude_n: s(spec.shaker_n),
                        phase_deg: None,
                        mode: None,
                        mode_shape: None,
                    }]
                } else {
                    Vec::new()
                },
            },
            crowd: None,
            groups: Some(Spanned::new(
                0..0,
                vec![FileGroup {
                    name: None,
                    people: Spanned::new(0..0, i64::from(spec.people)),
                    mass_kg: Some(s(spec.mass_kg)),
                    natural_hz: s(spec.person_hz),
                    damping_ratio: s(spec.person_damping),
                    mode_shape: None,
                    zone: None,
                    rate_hz: None,
                    actuator: if harmonic(spec.actuator_bw) {
                        vec![FileActuator {
                            n: Spanned::new(0..0, 1),
                            amplitude_bw: Some(s(spec.actuator_bw)),
                            amplitude_n: None,
                            phase_deg: None,
                        }]
                    } else {
                        Vec::new()
                    },
                    jump: None,
                }],
            )),
            points: None,
            initial: None,
            run: None,
        };
        build(
            &Ctx {
                file: "flags",
                text: "",
            },
            raw,
        )
    }

    /// The static equilibrium of `params` (no actuator, no shaker, everybody standing):
    /// `z_k = -1/r_k^2`, `z_k' = 0`, `w = -sum_k mu_k phi_k / beta^2`, `w' = 0`.
    pub fn static_equilibrium(params: &CoupledParams) -> Vec<f64> {
        let mut x = Vec::with_capacity(params.dim());
        for g in &params.groups {
            x.push(-1.0 / (g.r * g.r));
            x.push(0.0);
        }
        let b = params.structure.beta;
        x.push(-params.groups.iter().map(|g| g.mu * g.phi).sum::<f64>() / (b * b));
        x.push(0.0);
        x
    }

    /// A table of every SI input with the non-dimensional value it gives, for a command line:
    /// the reference scales, the structure, each group, the crowd's `sum mu_k`, the run and the
    /// initial state.
    pub fn describe(&self) -> String {
        let mut out = self.describe_reference();
        self.describe_structure(&mut out);
        for (k, (g, pg)) in self
            .input
            .groups
            .iter()
            .zip(&self.params.groups)
            .enumerate()
        {
            self.describe_group(&mut out, k, g, pg);
        }
        let crowd: f64 = self.params.groups.iter().map(|g| g.mu).sum();
        describe_row(
            &mut out,
            "crowd / modal mass",
            String::new(),
            format!("-> sum mu_k = {crowd:.6}"),
        );
        self.describe_run(&mut out);
        out
    }

    /// The heading of [`Scenario::describe`]: the file, its title, and the reference scales
    /// `omega = 2 pi f_1` and `y_s = g / omega^2`.
    fn describe_reference(&self) -> String {
        let si = &self.si;
        let mut out = match &self.input.title {
            Some(t) => format!("scenario {}: {t}\n", self.file),
            None => format!("scenario {}\n", self.file),
        };
        let _ = writeln!(
            out,
            "reference: group 1, omega = 2 pi x {:.4} Hz = {:.4} rad/s, y_s = g/omega^2 = {:.3} mm",
            si.reference_hz(),
            si.omega,
            1e3 * si.y_s
        );
        out
    }

    /// The rows of gravity, the jumping rate (`Omega`, the period `T`), the structure (`beta`,
    /// `zeta`, the modal mass as the unit of mass) and the shaker's harmonics (`P`, `chi`).
    fn describe_structure(&self, out: &mut String) {
        let p = &self.params;
        let si = &self.si;
        let i = &self.input;
        describe_row(
            out,
            "gravity",
            format!("{:.5} m/s^2", si.g),
            "-> unit of acceleration".into(),
        );
        describe_row(
            out,
            "jumping rate",
            format!("{:.4} Hz", i.rate_hz),
            format!(
                "-> Omega = {:.6}  (period T = {:.6} = {:.4} s)",
                p.omega,
                p.period(),
                si.seconds(p.period())
            ),
        );
        if let Some(ms) = &self.modes {
            self.describe_modes(out, ms);
            return;
        }
        describe_row(
            out,
            "structure natural frequency",
            format!("{:.4} Hz", i.structure_hz),
            format!("-> beta = {:.6}", p.structure.beta),
        );
        describe_row(
            out,
            "structure damping ratio",
            format!("{:.4}", i.structure_damping),
            format!("-> zeta = {:.6}", p.structure.zeta),
        );
        describe_row(
            out,
            "structure modal mass",
            format!("{:.1} kg", i.modal_mass_kg),
            "-> unit of mass (mu_k = n_k m_k / M)".into(),
        );
        for (j, (&(n, amp, deg), h)) in i.shaker.iter().zip(&p.shaker).enumerate() {
            describe_row(
                out,
                &format!("shaker[{}] harmonic {n}", j + 1),
                format!("{amp:.2} N, {deg:.1} deg"),
                format!("-> P = {:.6} (M g), chi = {:.6} rad", h.amplitude, h.phase),
            );
        }
    }

    /// The rows of several modes: each mode's frequency (`beta_j`), damping ratio and modal
    /// mass, the shaker's harmonics with the modes they drive, and the points assessed.
    fn describe_modes(&self, out: &mut String, ms: &crate::engineering::modes::ModalStructure) {
        if let Some(f) = &ms.csv {
            describe_row(out, "structural modes from", f.clone(), String::new());
        }
        for (j, md) in ms.modes.iter().enumerate() {
            describe_row(
                out,
                &format!("mode {} natural frequency", j + 1),
                format!("{:.4} Hz", md.natural_hz),
                format!("-> beta_{} = {:.6}", j + 1, md.beta),
            );
            describe_row(
                out,
                &format!("mode {} damping ratio", j + 1),
                format!("{:.4}", md.damping_ratio),
                format!("-> zeta_{} = {:.6}", j + 1, md.damping_ratio),
            );
            describe_row(
                out,
                &format!("mode {} modal mass", j + 1),
                format!("{:.1} kg", md.modal_mass_kg),
                if j == 0 {
                    "-> unit of mass (mu_kj = n_k m_k / M_j)".into()
                } else {
                    String::new()
                },
            );
        }
        for (i, &(n, amp, deg)) in self.input.shaker.iter().enumerate() {
            let on: Vec<String> = ms
                .shaker
                .iter()
                .enumerate()
                .filter_map(|(j, hs)| {
                    hs.iter()
                        .find(|h| h.n == n)
                        .map(|h| format!("P_{} = {:.6}", j + 1, h.amplitude))
                })
                .collect();
            describe_row(
                out,
                &format!("shaker[{}] harmonic {n}", i + 1),
                format!("{amp:.2} N, {deg:.1} deg"),
                format!("-> {} (M_j g)", on.join(", ")),
            );
        }
        for pt in &ms.points {
            let v: Vec<String> = pt.mode_shape.iter().map(|x| format!("{x:.4}")).collect();
            describe_row(
                out,
                &format!("point {}", pt.name),
                format!("[{}]", v.join(", ")),
                if pt.groups.is_empty() {
                    "-> psi_j".into()
                } else {
                    let g: Vec<String> = pt.groups.iter().map(|k| (k + 1).to_string()).collect();
                    format!("-> psi_j (groups {})", g.join(", "))
                },
            );
        }
    }

    /// The rows of group `k` (`g` as given, `pg` its parameters): its mass, `mu_k`, `r_k`, its
    /// own rate where it differs, `gamma_k`, `phi_k`, a calibrated jump, and the actuator's
    /// harmonics (`A`, `psi`).
    fn describe_group(&self, out: &mut String, k: usize, g: &SiGroup, pg: &Group) {
        let label = match &g.name {
            Some(n) => format!("group {} ({n})", k + 1),
            None => format!("group {}", k + 1),
        };
        describe_row(
            out,
            &label,
            format!("{:.1} kg", f64::from(g.people) * g.mass_kg),
            String::new(),
        );
        describe_row(
            out,
            "  people x mass",
            format!("{} x {:.1} kg", g.people, g.mass_kg),
            format!("-> mu_{} = {:.6}", k + 1, pg.mu),
        );
        describe_row(
            out,
            "  natural frequency",
            format!("{:.4} Hz", g.natural_hz),
            format!("-> r_{} = {:.6}", k + 1, pg.r),
        );
        if g.rate_hz != self.input.rate_hz {
            describe_row(
                out,
                "  own jumping rate",
                format!("{:.4} Hz", g.rate_hz),
                format!(
                    "-> {:.6} Omega (no common period unless a whole multiple)",
                    g.rate_hz / self.input.rate_hz
                ),
            );
        }
        describe_row(
            out,
            "  damping ratio",
            format!("{:.4}", g.damping_ratio),
            format!("-> gamma_{} = {:.6}", k + 1, pg.gamma),
        );
        match &self.modes {
            None => describe_row(
                out,
                "  mode shape",
                format!("{:.4}", g.mode_shape),
                format!("-> phi_{} = {:.6}", k + 1, pg.phi),
            ),
            Some(ms) => {
                let v: Vec<String> = ms.phi[k].iter().map(|x| format!("{x:.4}")).collect();
                let mu: Vec<String> = ms.mu[k].iter().map(|x| format!("{x:.6}")).collect();
                describe_row(
                    out,
                    &match &g.zone {
                        Some(z) => format!("  mode shape (zone {z})"),
                        None => "  mode shape".into(),
                    },
                    format!("[{}]", v.join(", ")),
                    format!("-> phi_{},j; mu_{},j = [{}]", k + 1, k + 1, mu.join(", ")),
                );
            }
        }
        if let Some(c) = &g.jump {
            let t: Vec<String> = c.target.iter().map(|v| format!("{v}")).collect();
            describe_row(
                out,
                &format!("  jump {}", c.key),
                t.join(", "),
                format!(
                    "-> calibrated on a rigid floor: achieved {:.6} (off by {:.1e})",
                    c.achieved, c.error
                ),
            );
        }
        for (j, (&(n, amp, deg), h)) in g.actuator.iter().zip(&pg.actuator).enumerate() {
            describe_row(
                out,
                &format!("  actuator[{}] harmonic {n}", j + 1),
                format!("{:.4} bw = {amp:.2} N, {deg:.1} deg", h.amplitude),
                format!(
                    "-> A = {:.6} (body weights), psi = {:.6} rad",
                    h.amplitude, h.phase
                ),
            );
        }
    }

    /// The last lines of [`Scenario::describe`]: the run's settings and limits, and the initial
    /// state `(z_1, z_1', ..., w, w')` with the structure's displacement in mm.
    fn describe_run(&self, out: &mut String) {
        let si = &self.si;
        let r = &self.run;
        let _ = writeln!(
            out,
            "run: transient {} T, kept {} T, {} samples/T; limits f >= {} (body weights), z >= {} ({:.1} mm); tolerance {:e}",
            r.transient,
            r.periods,
            r.samples_per_period,
            r.admissibility.f_min,
            r.admissibility.z_min,
            si.millimetres(r.admissibility.z_min),
            r.tolerance
        );
        let _ = write!(out, "initial state (z_1, z_1', ..., w, w') = (");
        for (j, x) in self.initial.iter().enumerate() {
            let _ = write!(out, "{}{x:.6}", if j == 0 { "" } else { ", " });
        }
        let k = self.params.groups.len();
        if self.modes.is_some() {
            let q: Vec<String> = self.initial[2 * k..]
                .iter()
                .step_by(2)
                .map(|w| format!("{:.3}", si.millimetres(*w)))
                .collect();
            let _ = writeln!(out, "); modes at [{}] mm", q.join(", "));
            return;
        }
        let _ = writeln!(
            out,
            "); structure at {:.3} mm",
            si.millimetres(self.initial[2 * k])
        );
    }
}

/// One row of [`Scenario::describe`]: the label, the SI value right-aligned, the
/// non-dimensional value it gives (trailing blanks trimmed).
fn describe_row(out: &mut String, label: &str, si_value: String, nd: String) {
    let line = format!("  {label:<34} {si_value:>22}  {nd}");
    let _ = writeln!(out, "{}", line.trim_end());
}

/// The largest state dimension `2K + 2M` the analyses of a crowd take
/// ([`Scenario::crowd_model`]): their Jacobians are dense, 8 MB each at this size, and a
/// period's product costs about `2K D^2` series evaluations.
pub const MAX_ANALYSIS_DIMENSION: usize = 1024;

/// `modes[j].natural_hz` or `modes[j].damping_ratio`: the mode `j` (from 1) and the field.
fn mode_si_name(name: &str) -> Option<(usize, &str)> {
    let (j, field) = name.strip_prefix("modes[")?.split_once("].")?;
    let j = j.parse::<usize>().ok()?;
    (j >= 1 && ["natural_hz", "damping_ratio"].contains(&field)).then_some((j, field))
}

/// The SI parameter names a command line may give for a scenario, besides the model's own
/// ([`Scenario::model_parameter`]).
pub const SI_PARAMETERS: [&str; 4] = ["jump_hz", "rate_hz", "structure_hz", "structure_damping"];

impl Scenario {
    /// The number of structural modes `M` (1 for `[structure]`).
    pub fn mode_count(&self) -> usize {
        self.modes.as_ref().map_or(1, |m| m.mode_count())
    }

    /// The whole model as the series engine takes it (docs/model.md, "Several structural
    /// modes"): person `k` is group `k` (its `n_k` people moving as one, `mu_kj = n_k m_k / M_j`),
    /// with `r_k`, `gamma_k`, `phi_kj` and its actuator `a_k = sum_n A_kn cos(n Omega_k tau +
    /// psi_kn)` (`Omega_k = Omega rate_k / rate`); mode `j` has `beta_j`, `zeta_j` and its shaker
    /// `p_j = sum_n P_jn cos(n Omega tau + chi_n)`. For one mode, the model of `params` in the
    /// series engine's form.
    pub fn crowd_system(&self) -> crate::series::CrowdSystem {
        crate::models::jumper_crowd::crowd_system(&self.params, &self.rates(), &self.modal())
    }

    /// Each group's rate as a multiple of the scenario's.
    fn rates(&self) -> Vec<f64> {
        self.input
            .groups
            .iter()
            .map(|g| g.rate_hz / self.input.rate_hz)
            .collect()
    }

    /// The structural modes as the crowd model takes them: the file's several modes, or the one
    /// of `[structure]`.
    fn modal(&self) -> crate::models::jumper_crowd::Modal {
        match &self.modes {
            Some(ms) => crate::models::jumper_crowd::Modal {
                beta: ms.modes.iter().map(|m| m.beta).collect(),
                zeta: ms.modes.iter().map(|m| m.damping_ratio).collect(),
                shaker: ms.shaker.clone(),
                mu: ms.mu.clone(),
                phi: ms.phi.clone(),
            },
            None => crate::models::jumper_crowd::Modal::of_one_mode(&self.params),
        }
    }

    /// The scenario's model as every analysis takes it: on the one-mode engine where it has one
    /// mode and at most 16 groups ([`Scenario::model`]), else on the crowd engine
    /// ([`Scenario::crowd_model`]).
    pub fn analysis_model(&self) -> Result<crate::models::ScenarioModel> {
        Ok(match &self.modes {
            Some(_) => crate::models::ScenarioModel::Crowd(self.crowd_model()?),
            None => crate::models::ScenarioModel::One(self.model()?),
        })
    }

    /// The scenario's model on the crowd engine, as every analysis takes it
    /// ([`crate::models::jumper_crowd::JumperCrowd`]): the model of several modes or of more
    /// groups than the one-mode engine takes (one mode otherwise, the same equations). The
    /// structure's response it reports beside each analysis is at the scenario's first response
    /// point (the structure itself for one mode).
    pub fn crowd_model(&self) -> Result<crate::models::jumper_crowd::JumperCrowd> {
        // The analyses' Jacobians are dense (2K + 2M)^2 matrices, a product of one per piece
        // (2K pieces a period): beyond this their memory and time are out of reach.
        let dim = self.initial.len();
        if dim > MAX_ANALYSIS_DIMENSION {
            return Err(Error::Scenario {
                file: self.file.clone(),
                message: format!(
                    "{} individuals on {} mode(s): the analyses of the stroboscopic map (orbit, sweep, continuation, lyapunov, map, basins) take a state of at most {MAX_ANALYSIS_DIMENSION} components (2K + 2M = {dim}; their Jacobians are dense); simulate and assess take it",
                    self.params.groups.len(),
                    self.mode_count()
                ),
            });
        }
        let point = match &self.modes {
            Some(ms) if !ms.points.is_empty() => ms.points[0].mode_shape.clone(),
            _ => {
                let mut e = vec![0.0; self.mode_count()];
                e[0] = 1.0;
                e
            }
        };
        crate::models::jumper_crowd::JumperCrowd::new(
            self.params.clone(),
            self.rates(),
            self.modal(),
            point,
        )
    }

    /// The stroboscopic period `T = 2 pi / Omega` where every actuator harmonic is a whole
    /// multiple of `Omega` (as [`JumperStructure`]'s), else `None`.
    pub fn common_period(&self) -> Option<f64> {
        crate::models::jumper_structure::common_period(&self.params, &self.rates())
    }

    /// The values of the file outside the typical ranges of the literature
    /// ([`crate::engineering::typical::warnings`]): valid, used as given, but often a slip of units. One line
    /// each, naming the key.
    pub fn warnings(&self) -> Vec<String> {
        crate::engineering::typical::warnings(&self.input)
    }

    /// The same scenario on the crowd engine ([`crate::series`]): itself where it already is
    /// (several modes or more than 16 groups), else the one-mode model in the crowd engine's
    /// form (`modes` with its one mode). Both engines solve the same equations exactly; the crowd
    /// engine has no eigen-decomposition and so no case it cannot solve.
    pub fn on_crowd_engine(&self) -> Scenario {
        let mut s = self.clone();
        if s.modes.is_none() {
            s.modes = s.crowd_form.take();
        }
        s
    }

    /// The run `saltus simulate --scenario` and Python's `simulate` make: [`Scenario::simulate`],
    /// except that with one mode each kept period's exact Jacobian is computed too
    /// ([`crate::analysis::simulate::run_with_jacobians`]), so that the report has `lambda1` and
    /// the regime can be chaotic. Several modes, or a crowd the one-mode engine cannot
    /// decompose, run on the crowd engine as [`Scenario::simulate`] runs them (no Jacobians),
    /// and `lambda1` comes from one tangent vector on the crowd model over the kept periods
    /// after the first, from its Poincare point ([`Scenario::crowd_lambda1`]; `None` without a
    /// common period, beyond [`MAX_ANALYSIS_DIMENSION`] components or with one kept period).
    pub fn simulate_with_jacobians(
        &self,
        config: &crate::analysis::simulate::RunConfig,
        watch: &dyn crate::engine::watch::Watch,
    ) -> Result<(crate::analysis::simulate::HybridRun, Option<String>)> {
        // On the crowd engine: lambda1 by one tangent vector over the kept periods after the
        // first, from its Poincare point (the transient is not run again).
        let on_crowd =
            |sc: &Scenario| -> Result<(crate::analysis::simulate::HybridRun, Option<String>)> {
                let (mut run, notice) = sc.simulate(config, watch)?;
                if let Some(x) = run.poincare.first().map(|p| p.to_vec()) {
                    let tau = (config.transient + 1) as f64 * run.period;
                    run.lambda1 =
                        sc.crowd_lambda1(Some((tau, &x)), 0, config.periods - 1, watch)?;
                }
                Ok((run, notice))
            };
        if self.modes.is_some() {
            return on_crowd(self);
        }
        let sys = self.model()?;
        match crate::analysis::simulate::run_with_jacobians(&sys, 0.0, &self.initial, config, watch)
        {
            Err(Error::UnsolvableMode { .. }) => on_crowd(self),
            other => Ok((other?, None)),
        }
    }

    /// The largest Lyapunov exponent per period and its standard error over `periods` periods
    /// on the crowd model ([`Scenario::crowd_model`]), by one tangent vector
    /// ([`crate::analysis::lyapunov::lambda1`]): from the state `x` at `tau` of `from` if given,
    /// else from the scenario's start advanced `transient` periods. `None` without a common
    /// period (no stroboscopic map), beyond [`MAX_ANALYSIS_DIMENSION`] state components, or
    /// without periods. What `simulate` and the several-mode assessment report for a crowd on
    /// the crowd engine.
    pub fn crowd_lambda1(
        &self,
        from: Option<(f64, &[f64])>,
        transient: u64,
        periods: u64,
        watch: &dyn crate::engine::watch::Watch,
    ) -> Result<Option<(f64, f64)>> {
        let Some(period) = self.common_period() else {
            return Ok(None);
        };
        if self.initial.len() > MAX_ANALYSIS_DIMENSION || periods == 0 {
            return Ok(None);
        }
        let model = self.crowd_model()?;
        let (tau, start) = match from {
            Some((tau, x)) => (tau, x.to_vec()),
            None if transient > 0 => {
                let n = u32::try_from(transient).unwrap_or(u32::MAX);
                let x =
                    crate::analysis::section::map_n(&model, 0.0, &self.initial, n, false, watch)?.x;
                (transient as f64 * period, x)
            }
            None => (0.0, self.initial.clone()),
        };
        let (l, e) = crate::analysis::lyapunov::lambda1(&model, tau, &start, periods, watch)?;
        Ok(l.is_finite().then_some((l, e)))
    }

    /// The SI view of a run's report and tables ([`crate::analysis::simulate::SiInput`]) with
    /// `convert`, the scenario's scale ([`crate::engineering::units::si_convert`] of
    /// [`Scenario::si`]): its jumping rate, that rate's period, and its response points' names.
    pub fn si_input<'a>(
        &self,
        convert: &'a dyn Fn(crate::analysis::simulate::SiQuantity, f64) -> f64,
    ) -> crate::analysis::simulate::SiInput<'a> {
        crate::analysis::simulate::SiInput {
            convert,
            rate_hz: Some(self.input.rate_hz),
            period_s: Some(self.si.seconds(self.params.period())),
            point_names: self
                .modes
                .iter()
                .flat_map(|m| &m.points)
                .map(|p| p.name.clone())
                .collect(),
        }
    }

    /// Calls `f` with the context an orbit's or a spectrum's report takes of this scenario: its
    /// file, its parameters and its SI view ([`Scenario::si_state`]), which `f` borrows.
    pub fn with_report_context<R>(
        &self,
        f: impl FnOnce(crate::analysis::orbit::Context<'_, &CoupledParams>) -> R,
    ) -> R {
        let (seconds, state) = self.si_state();
        let si = crate::analysis::orbit::SiState {
            seconds: &seconds,
            state: &state,
        };
        f(crate::analysis::orbit::Context {
            scenario: Some(&self.file),
            params: Some(&self.params),
            si: Some(&si),
        })
    }

    /// The SI view of time and state an orbit's or a spectrum's report takes
    /// ([`crate::analysis::orbit::SiState`]): seconds of a time in `tau`, and each state
    /// component's SI value and unit (displacements, the even components, in mm; velocities,
    /// the odd ones, in m/s).
    #[allow(clippy::type_complexity)]
    pub fn si_state(
        &self,
    ) -> (
        impl Fn(f64) -> f64 + '_,
        impl Fn(usize, f64) -> (f64, &'static str) + '_,
    ) {
        (
            |t| self.si.seconds(t),
            |i, v| {
                if i % 2 == 0 {
                    (self.si.millimetres(v), "mm")
                } else {
                    (self.si.metres_per_second(v), "m/s")
                }
            },
        )
    }

    /// Simulates the scenario on the engine that solves it: the one-mode engine for one mode
    /// and at most 16 groups, else the crowd engine ([`crate::engineering::modes::simulate`]);
    /// where the one-mode engine cannot decompose a contact set ([`Error::UnsolvableMode`]:
    /// repeated or defective structure, such as undamped legs), the crowd engine runs it from the
    /// start, and the second value says so (a warning for the user). `watch` stops the run
    /// ([`crate::engine::watch`]).
    pub fn simulate(
        &self,
        config: &crate::analysis::simulate::RunConfig,
        watch: &dyn crate::engine::watch::Watch,
    ) -> Result<(crate::analysis::simulate::HybridRun, Option<String>)> {
        self.on_engine_that_solves(
            "simulated",
            |sc| crate::analysis::simulate::run(&sc.model()?, 0.0, &sc.initial, config, watch),
            |sc| crate::engineering::modes::simulate(sc, config, watch),
        )
    }

    /// `one` of this scenario on the one-mode engine, or `crowd` on the crowd engine: `crowd`
    /// where the scenario has several modes (or is on the crowd engine already), else `one`, and
    /// where that cannot decompose a contact set ([`Error::UnsolvableMode`]) `crowd` of
    /// [`Scenario::on_crowd_engine`], with the one-line notice that says so (`done`: how the
    /// scenario was handled, "simulated", "assessed"). The choice of engine of `simulate`,
    /// `assess` and the assessment's sweep ([`crate::engineering::assess::assess_scenario`]).
    pub fn on_engine_that_solves<T>(
        &self,
        done: &str,
        one: impl FnOnce(&Scenario) -> Result<T>,
        crowd: impl FnOnce(&Scenario) -> Result<T>,
    ) -> Result<(T, Option<String>)> {
        if self.modes.is_some() {
            return Ok((crowd(self)?, None));
        }
        match one(self) {
            Err(Error::UnsolvableMode { reason, .. }) => Ok((
                crowd(&self.on_crowd_engine())?,
                Some(format!(
                    "the one-mode engine cannot solve a contact set of this crowd ({reason}); it was {done} on the crowd engine"
                )),
            )),
            other => Ok((other?, None)),
        }
    }

    /// The Lyapunov spectrum's report of the scenario from `x0` (at `tau = 0`) after `transient`
    /// periods over `periods` periods, on the engine that solves it: the one-mode engine
    /// ([`crate::analysis::lyapunov::spectrum`] of [`Scenario::model`], closed-form Jacobians)
    /// for one mode and at most 16 groups, else the crowd engine (the same
    /// [`crate::analysis::lyapunov::spectrum`] of [`Scenario::crowd_model`], the Jacobians
    /// products of the pieces' series STMs); one report either way ([`crate::analysis::lyapunov::Report`]), its regime
    /// from the Poincare points within the `[run]` tolerance. Rates that share no common period
    /// have no stroboscopic map: [`Error::NoCommonPeriod`]. `watch` is checked before every
    /// period. Where the one-mode engine could not solve a contact set and the crowd engine
    /// ran instead, the report's `notice` says so (a warning for the caller to show).
    pub fn lyapunov(
        &self,
        x0: &[f64],
        transient: u64,
        periods: u64,
        watch: &dyn crate::engine::watch::Watch,
    ) -> Result<crate::analysis::lyapunov::Report<&CoupledParams>> {
        let (seconds, state) = self.si_state();
        let si = crate::analysis::orbit::SiState {
            seconds: &seconds,
            state: &state,
        };
        let context = crate::analysis::orbit::Context {
            scenario: Some(self.file.as_str()),
            params: Some(&self.params),
            si: Some(&si),
        };
        let tolerance = self.run.tolerance;
        // Why the one-mode engine gave up, for the report's notice.
        let fell = std::cell::RefCell::new(None);
        let fell_back = |e: &Error| {
            if let Error::UnsolvableMode { reason, .. } = e {
                *fell.borrow_mut() = Some(format!(
                    "the one-mode engine cannot solve a contact set of this crowd ({reason}); it is analysed on the crowd engine"
                ));
            }
            e.is_unsolvable()
        };
        let mut report =
            crate::with_model_solved!(self, &self.analysis_model()?, fell_back, |sys| {
                let sp =
                    crate::analysis::lyapunov::spectrum(sys, 0.0, x0, transient, periods, watch)?;
                sp.report(sys, transient, tolerance, context)
            })?;
        report.notice = fell.into_inner();
        Ok(report)
    }

    /// The coupled model of this scenario (one structural mode, at most 16 groups): `Err` for a
    /// scenario with several modes or more groups, which only the crowd engine solves
    /// ([`Scenario::crowd_system`]).
    pub fn model(&self) -> Result<JumperStructure> {
        if let Some(ms) = &self.modes {
            let what = if ms.mode_count() > 1 {
                format!(
                    "{} structural modes: this runs on the one-mode engine only, which takes one mode",
                    ms.mode_count()
                )
            } else {
                format!(
                    "{} groups and crowd individuals: this runs on the one-mode engine only, which takes at most {}",
                    self.input.groups.len(),
                    crate::engine::system::MAX_SURFACES
                )
            };
            return Err(Error::Scenario {
                file: self.file.clone(),
                message: format!(
                    "{what} (every command runs such a scenario on the crowd engine: Scenario::analysis_model)"
                ),
            });
        }
        // Each group's rate as a multiple of the scenario's: where some actuator harmonic is
        // then not an integer multiple, the crowd has no common period.
        let rates = self
            .input
            .groups
            .iter()
            .map(|g| g.rate_hz / self.input.rate_hz)
            .collect();
        JumperStructure::with_rates(self.params.clone(), rates)
    }

    /// A parameter named on a command line or in Python (`rate_hz`, `structure_hz`, or a model
    /// name, [`Scenario::model_parameter`]) at `values` in its own units, resolved: the model's
    /// name and values, and the SI name and values where it has them.
    pub fn resolve(&self, asked: &str, values: &[f64]) -> Result<Resolved> {
        let probe = values.first().copied().unwrap_or(1.0);
        let (model, _) = self.model_parameter(asked, probe)?;
        let mapped = values
            .iter()
            .map(|&v| self.model_parameter(asked, v).map(|(_, x)| x))
            .collect::<Result<Vec<f64>>>()?;
        let si = if model != asked {
            // An SI name: its values exactly as given.
            Some((si_column(asked), values.to_vec()))
        } else {
            let si: Option<Vec<(String, f64)>> = mapped
                .iter()
                .map(|&v| self.si_parameter(&model, v))
                .collect();
            si.and_then(|v| {
                let name = v.first().map(|(n, _)| n.clone())?;
                Some((si_column(&name), v.into_iter().map(|(_, x)| x).collect()))
            })
        };
        Ok(Resolved {
            model,
            values: mapped,
            si,
        })
    }

    /// The sweep of `model` (this scenario's, [`Scenario::model`]) over the resolved parameter
    /// `param` from the scenario's initial state, as `saltus sweep --scenario` and Python's
    /// `sweep` make it: the sampled maxima and the exact extremes of every group and of the
    /// structure, judged against the scenario's limits. Validated, refused by its memory
    /// ([`crate::analysis::sweep::check_sweep_bytes`]), and every value's model checked
    /// ([`crate::analysis::sweep::check_values`]) before any is run.
    pub fn sweep_config<S: crate::engine::system::Hybrid>(
        &self,
        model: &S,
        param: &Resolved,
        direction: crate::analysis::sweep::Direction,
        run: crate::analysis::classify::RunSpec,
        auto: Option<crate::analysis::sweep::AutoTransient>,
    ) -> Result<crate::analysis::sweep::SweepConfig> {
        use crate::analysis::sweep::{SweepConfig, check_sweep_bytes, check_values};
        run.validate()?;
        let cfg = SweepConfig {
            param: param.model.clone(),
            values: param.values.clone(),
            direction,
            run,
            record: crate::analysis::classify::Record {
                max_abs: true,
                extremes: true,
                admissibility: Some(self.run.admissibility),
            },
            auto,
            start: Some(self.initial.clone()),
        };
        cfg.validate(model)?;
        check_sweep_bytes(model, &cfg)?;
        check_values(model, &param.model, &param.values)?;
        Ok(cfg)
    }

    /// The report of a sweep made with [`Scenario::sweep_config`]: the parameter's SI view
    /// (the value `param` resolved it to, found by position: the values are distinct), the
    /// structure's response in mm and m/s^2, and the scenario's file.
    pub fn sweep_report<S: crate::engine::system::Hybrid>(
        &self,
        model: &S,
        cfg: &crate::analysis::sweep::SweepConfig,
        param: &Resolved,
        swept: &crate::analysis::sweep::Sweep,
    ) -> crate::analysis::sweep::Report {
        let si_values = |v: f64| {
            param
                .values
                .iter()
                .position(|x| *x == v)
                .and_then(|i| param.si_value(i))
        };
        let view = param.si_name().map(|name| crate::analysis::SiView {
            name,
            value: &si_values,
        });
        let mm = |x: f64| self.si.millimetres(x);
        let acc = |x: f64| self.si.acceleration(x);
        let structure = crate::analysis::sweep::StructureSi {
            millimetres: &mm,
            acceleration: &acc,
        };
        swept.report(
            model,
            cfg,
            view.as_ref(),
            Some(&structure),
            Some(&self.file),
        )
    }

    /// The model parameter and its non-dimensional value for a parameter named on a command
    /// line: the SI names `jump_hz` or `rate_hz` (Hz, `omega = v / f_1`), `structure_hz` (Hz,
    /// `beta = v / f_1`) and `structure_damping` (`zeta = v`), or any of the model's own names
    /// ([`crate::engine::system::Hybrid::param_names`]: `omega`, `beta`, `mu`, `groups[2].r`,
    /// `shaker_1`, ...) with the value as is. The name is checked and the value must be finite
    /// (the analyses check its range); an unknown name gives [`Error::UnknownParameter`]
    /// listing the SI names and the model's.
    pub fn model_parameter(&self, name: &str, value: f64) -> Result<(String, f64)> {
        if !value.is_finite() {
            return Err(Error::InvalidKey {
                key: name.into(),
                value,
                requirement: "a parameter's value must be a finite number".into(),
            });
        }
        let f1 = self.si.reference_hz();
        if self.modes.is_some()
            && let Some((j, field)) = mode_si_name(name)
            && j <= self.mode_count()
        {
            return Ok(match field {
                "natural_hz" => (format!("modes[{j}].beta"), value / f1),
                _ => (format!("modes[{j}].zeta"), value),
            });
        }
        let with = |name: &str, value: f64| -> Result<()> {
            match &self.modes {
                Some(_) => self.crowd_model()?.with(name, value).map(|_| ()),
                None => self.model()?.with(name, value).map(|_| ()),
            }
        };
        match name {
            "jump_hz" | "rate_hz" => Ok(("omega".into(), value / f1)),
            "structure_hz" => Ok(("beta".into(), value / f1)),
            "structure_damping" => Ok(("zeta".into(), value)),
            _ => match with(name, value) {
                Err(Error::UnknownParameter { model, name, known }) => {
                    Err(Error::UnknownParameter {
                        model,
                        name,
                        known: match &self.modes {
                            Some(_) => format!(
                                "jump_hz, rate_hz, modes[j].natural_hz, modes[j].damping_ratio, {known}"
                            ),
                            None => format!("{}, {known}", SI_PARAMETERS.join(", ")),
                        },
                    })
                }
                _ => Ok((name.to_string(), value)),
            },
        }
    }

    /// The SI counterpart `(name, value)` of the model parameter `name` at the non-dimensional
    /// `value`, where it has one: `omega` -> `jump_hz`, `beta` -> `structure_hz` (Hz),
    /// `zeta` -> `structure_damping`, `r` -> `natural_hz` (Hz), `gamma` -> `damping_ratio`,
    /// `phi` -> `mode_shape`, `mu` -> `crowd_mass_kg` (`mu M`), `shaker_n` ->
    /// `shaker_n_amplitude_n` (N, `P M g`), `actuator_n` -> `actuator_n_amplitude_n` (N per
    /// person, `A m_k g`), with the `groups[k].` prefix kept.
    pub fn si_parameter(&self, name: &str, value: f64) -> Option<(String, f64)> {
        let si = &self.si;
        let f1 = si.reference_hz();
        let (prefix, group, field) = match name.strip_prefix("groups[").and_then(|r| {
            let (k, f) = r.split_once("].")?;
            let k: usize = k.parse().ok()?;
            (1..=si.mass_kg.len()).contains(&k).then_some((k, f))
        }) {
            Some((k, f)) => (format!("groups[{k}]."), Some(k - 1), f),
            None => (String::new(), None, name),
        };
        let harmonic = |p: &str| {
            field
                .strip_prefix(p)
                .and_then(|r| r.strip_prefix('_'))
                .and_then(|n| n.parse::<u32>().ok())
        };
        if let Some(j) = name
            .strip_prefix("modes[")
            .and_then(|r| r.strip_suffix("].beta"))
        {
            return Some((format!("modes[{j}].natural_hz"), value * f1));
        }
        if let Some(j) = name
            .strip_prefix("modes[")
            .and_then(|r| r.strip_suffix("].zeta"))
        {
            return Some((format!("modes[{j}].damping_ratio"), value));
        }
        let (si_name, v) = match (field, group) {
            ("omega", None) => ("jump_hz".to_string(), value * f1),
            ("beta", None) => ("structure_hz".into(), value * f1),
            ("zeta", None) => ("structure_damping".into(), value),
            ("r", _) => ("natural_hz".into(), value * f1),
            ("gamma", _) => ("damping_ratio".into(), value),
            ("phi", _) => ("mode_shape".into(), value),
            ("mu", _) => ("crowd_mass_kg".into(), value * si.modal_mass_kg),
            (_, None) if harmonic("shaker").is_some() => (
                format!("shaker_{}_amplitude_n", harmonic("shaker")?),
                si.structure_newtons(value),
            ),
            (_, g) if harmonic("actuator").is_some() => {
                let m = match g {
                    Some(k) => si.mass_kg[k],
                    None if si.mass_kg.iter().all(|&m| m == si.mass_kg[0]) => si.mass_kg[0],
                    None => return None,
                };
                (
                    format!("actuator_{}_amplitude_n", harmonic("actuator")?),
                    m * si.g * value,
                )
            }
            _ => return None,
        };
        Some((format!("{prefix}{si_name}"), v))
    }
}

/// Checks every key of the file and builds the scenario: the SI values first (the structure,
/// each group, the shaker), then the non-dimensional values each checked against the model's
/// range, then the initial state and the run.
fn build(ctx: &Ctx<'_>, mut raw: FileScenario) -> Result<Scenario> {
    let g = ctx.or(
        "gravity_m_s2",
        &raw.gravity_m_s2,
        STANDARD_GRAVITY,
        Ctx::positive,
    )?;
    let rate = ctx.positive("rate_hz", &raw.rate_hz)?;

    let st = &raw.structure;
    let layout = structure_modes(ctx, st)?;
    let m = layout.modes.len();
    let (fs, zeta, big_m) = {
        let m1 = &layout.modes[0];
        (m1.f, m1.zeta, m1.big_m)
    };

    let (all, crowd_of) = file_people(ctx, raw.groups.take(), raw.crowd.as_ref())?;
    let groups = &all[..];
    // More groups than the one-mode engine takes: the crowd engine solves them, as it solves
    // several modes.
    let series = m > 1 || groups.len() > crate::engine::system::MAX_SURFACES;

    // Each group's mode-shape values, one per mode, and the zone it names.
    let shapes = groups
        .iter()
        .enumerate()
        .map(|(k, gr)| group_shape(ctx, k, gr, &layout))
        .collect::<Result<Vec<_>>>()?;

    let (mut si_groups, actuator_bw, jumps) =
        si_groups_of(ctx, groups, &shapes, &crowd_of, rate, g)?;
    let shaker = si_shaker(ctx, &st.shaker)?;
    let shaker_psi = shaker_shapes(ctx, &st.shaker, m)?;

    // The non-dimensional values, each checked against the model's range and blamed on the
    // SI key that sets it.
    let f1 = si_groups[0].natural_hz;
    let (omega, beta) = structure_ratios(ctx, &raw.rate_hz, &layout.modes[0], rate, f1)?;
    let scale = Reference { g, f1, big_m };
    let (cgroups, calibrations) = model_groups(
        ctx,
        &si_groups,
        groups,
        &shapes,
        (&actuator_bw, &jumps),
        &scale,
    )?;
    let mut per_mode_shaker = model_shaker(ctx, &shaker, &st.shaker, &shaker_psi, &layout, g)?;
    let params = CoupledParams {
        omega,
        structure: Structure { beta, zeta },
        groups: cgroups,
        shaker: per_mode_shaker[0].clone(),
    };
    // Every range is checked above; this is the model's own word on it.
    params
        .validate()
        .map_err(|e| ctx.error(format!("the non-dimensional parameters: {e}")))?;

    for (k, cal, newtons) in calibrations {
        si_groups[k].actuator = vec![(1, newtons, 0.0)];
        si_groups[k].jump = Some(cal);
    }
    let si = SiScale::new(
        f1,
        g,
        big_m,
        &si_groups
            .iter()
            .map(|s| (s.people, s.mass_kg))
            .collect::<Vec<_>>(),
    );
    // The crowd engine's form: the scenario's model where it needs that engine, else kept for
    // a run the one-mode engine cannot solve.
    let form = modal_structure(
        ctx,
        &layout,
        &si_groups,
        &shapes,
        std::mem::take(&mut per_mode_shaker),
        raw.points.as_ref().filter(|_| series),
        f1,
    )?;
    let (modes, crowd_form) = engine_forms(ctx, form, raw.points.as_ref(), series)?;
    let jumping: Vec<Option<[f64; 2]>> = si_groups
        .iter()
        .map(|g| g.jump.as_ref().map(|c| c.orbit_state))
        .collect();
    let ini = raw.initial.unwrap_or_default();
    let initial = match &modes {
        None => initial_state(ctx, &ini, &params, &si, groups.len(), &jumping)?,
        Some(ms) => initial_state_modes(ctx, &ini, &params, ms, &si, &jumping)?,
    };
    let raw_run = raw.run.unwrap_or_default();
    let run = run_settings(ctx, &raw_run, &si)?;
    let on_crowd = on_crowd_engine(ctx, raw_run.engine.as_ref())?;
    let scenario = Scenario {
        file: ctx.file.to_string(),
        params,
        si,
        initial,
        run,
        input: SiInput {
            title: raw.title,
            rate_hz: rate,
            gravity_m_s2: g,
            structure_hz: fs,
            structure_damping: zeta,
            modal_mass_kg: big_m,
            shaker,
            groups: si_groups,
        },
        modes,
        crowd_form,
    };
    // `engine = "crowd"`: every analysis of the scenario on the crowd engine, one mode too.
    let scenario = if on_crowd {
        scenario.on_crowd_engine()
    } else {
        scenario
    };
    if scenario.modes.is_some() {
        // The series engine's own word on the whole model.
        scenario
            .crowd_system()
            .validate()
            .map_err(|e| ctx.error(format!("the non-dimensional parameters: {e}")))?;
    }
    Ok(scenario)
}

/// The groups of the file, then every crowd's individuals ([`expand_crowd`]), with the crowd
/// (1-based) each came from (`None` for a group of the file); an error where there is nobody
/// or more than [`crate::engineering::crowd::MAX_INDIVIDUALS`] in all.
fn file_people(
    ctx: &Ctx<'_>,
    file_groups: Option<Spanned<Vec<FileGroup>>>,
    crowds: Option<&Spanned<Vec<FileCrowd>>>,
) -> Result<(Vec<FileGroup>, Vec<Option<u32>>)> {
    let (mut all, groups_span) = match file_groups {
        Some(g) => {
            let span = g.span();
            (g.into_inner(), span)
        }
        None => (Vec::new(), 0..0),
    };
    let explicit = all.len();
    let mut crowd_of: Vec<Option<u32>> = vec![None; explicit];
    if let Some(crowds) = crowds {
        for (c, cr) in crowds.get_ref().iter().enumerate() {
            let people = expand_crowd(ctx, c, cr)?;
            crowd_of.extend(std::iter::repeat_n(Some(c as u32 + 1), people.len()));
            all.extend(people);
        }
    }
    if all.is_empty() {
        return Err(
            ctx.error("the scenario has no people: give [[groups]] or [[crowd]]".to_string())
        );
    }
    if all.len() > crate::engineering::crowd::MAX_INDIVIDUALS {
        return Err(ctx.bad(
            "groups",
            format!("[{} groups and individuals]", all.len()),
            &groups_span,
            &format!(
                "there must be at most {} groups and crowd individuals in all",
                crate::engineering::crowd::MAX_INDIVIDUALS
            ),
        ));
    }
    Ok((all, crowd_of))
}

/// The SI values of the groups, checked one by one ([`si_group`]), each with its zone and crowd:
/// the groups, the amplitude of each group's harmonics in body weights, and each group's
/// `jump` target.
type SiGroups = (
    Vec<SiGroup>,
    Vec<Vec<f64>>,
    Vec<Option<crate::engineering::jumping::Target>>,
);

/// The [`SiGroups`] of `groups` (with their `shapes` and the crowd each came from, `crowd_of`),
/// at the scenario's `rate` and gravity `g`.
fn si_groups_of(
    ctx: &Ctx<'_>,
    groups: &[FileGroup],
    shapes: &[GroupShape],
    crowd_of: &[Option<u32>],
    rate: f64,
    g: f64,
) -> Result<SiGroups> {
    let mut si_groups: Vec<SiGroup> = Vec::with_capacity(groups.len());
    let mut actuator_bw: Vec<Vec<f64>> = Vec::with_capacity(groups.len());
    let mut jumps: Vec<Option<crate::engineering::jumping::Target>> =
        Vec::with_capacity(groups.len());
    for (k, gr) in groups.iter().enumerate() {
        let (mut sg, bws, jump) = si_group(ctx, k, gr, rate, g, shapes[k].phi[0])?;
        sg.zone = shapes[k].zone.clone();
        sg.crowd = crowd_of[k];
        jumps.push(jump);
        actuator_bw.push(bws);
        si_groups.push(sg);
    }
    Ok((si_groups, actuator_bw, jumps))
}

/// `(k, calibration, N per person)` for each group whose `jump` was calibrated.
type Calibrations = Vec<(usize, JumpCalibration, f64)>;

/// Each group's non-dimensional values ([`model_group`], `mu_k`, `r_k`, `gamma_k`, `phi_k`, its
/// actuator in body weights), and the [`Calibrations`].
fn model_groups(
    ctx: &Ctx<'_>,
    si_groups: &[SiGroup],
    groups: &[FileGroup],
    shapes: &[GroupShape],
    (actuator_bw, jumps): (&[Vec<f64>], &[Option<crate::engineering::jumping::Target>]),
    scale: &Reference,
) -> Result<(Vec<Group>, Calibrations)> {
    let mut cgroups = Vec::with_capacity(si_groups.len());
    let mut calibrations = Vec::new();
    for (k, (sg, gr)) in si_groups.iter().zip(groups).enumerate() {
        let (group, calibration) = model_group(
            ctx,
            k,
            sg,
            gr,
            shapes[k].blame.as_ref(),
            (&actuator_bw[k], jumps[k].as_ref()),
            scale,
        )?;
        if let Some((cal, newtons)) = calibration {
            calibrations.push((k, cal, newtons));
        }
        cgroups.push(group);
    }
    Ok((cgroups, calibrations))
}

/// The scenario's [`Scenario::modes`] and its crowd form, from the crowd engine's `form`.
type EngineForms = (
    Option<crate::engineering::modes::ModalStructure>,
    Option<crate::engineering::modes::ModalStructure>,
);

/// Which [`EngineForms`] the crowd-engine `form` is: the scenario's model (`(Some, None)`) where
/// it needs the crowd engine (`series`), else kept beside the one-mode model (`(None, Some)`),
/// where `[[points]]` are an error (the response at a point of one mode is `psi w`).
fn engine_forms(
    ctx: &Ctx<'_>,
    form: crate::engineering::modes::ModalStructure,
    points: Option<&Spanned<Vec<FilePoint>>>,
    series: bool,
) -> Result<EngineForms> {
    if series {
        Ok((Some(form), None))
    } else {
        if let Some(p) = points {
            return Err(ctx.bad(
                "points",
                format!("[{} points]", p.get_ref().len()),
                &p.span(),
                "[[points]] need several structural modes (with one mode the response at a point is psi w)",
            ));
        }
        Ok((None, Some(form)))
    }
}

/// One structural mode as the file gives it, checked in SI, with where it was given (for the
/// messages that blame it).
struct ModeIn {
    f: f64,
    zeta: f64,
    big_m: f64,
    /// The key of its natural frequency as messages spell it, and the span or CSV line to
    /// blame.
    key: String,
    at: Blame,
    /// The span of its damping ratio, where the file gives one.
    zeta_span: Option<Spanned<f64>>,
}

/// Where a value came from: a span of the scenario file, or a line of the modes CSV.
#[derive(Clone)]
enum Blame {
    Span(Spanned<f64>),
    Csv { file: String, line: usize },
}

/// The modes of a scenario and, for `structure.modes_csv`, the file's zones.
struct Layout {
    modes: Vec<ModeIn>,
    csv: Option<(String, crate::engineering::modes::ModesCsv, Range<usize>)>,
}

/// The structure's modes: the one of `[structure]`, the entries of `[[structure.modes]]`, or
/// the rows of `structure.modes_csv` (exactly one of the three), each SI value checked.
fn structure_modes(ctx: &Ctx<'_>, st: &FileStructure) -> Result<Layout> {
    use crate::engineering::modes::{MAX_MODES, parse_modes_csv};
    let one = [
        ("natural_hz", &st.natural_hz),
        ("damping_ratio", &st.damping_ratio),
        ("modal_mass_kg", &st.modal_mass_kg),
    ];
    let given: Vec<&str> = one
        .iter()
        .filter(|(_, v)| v.is_some())
        .map(|(n, _)| *n)
        .collect();
    let several = st.modes.is_some() || st.modes_csv.is_some();
    if several {
        if let Some((name, Some(v))) = one.iter().find(|(_, v)| v.is_some()) {
            return Err(ctx.bad(
                &format!("structure.{name}"),
                v.get_ref(),
                &v.span(),
                "give the one mode of [structure] or [[structure.modes]] / structure.modes_csv, not both",
            ));
        }
    }
    if let (Some(_), Some(csv)) = (&st.modes, &st.modes_csv) {
        return Err(ctx.bad(
            "structure.modes_csv",
            format!("{:?}", csv.get_ref()),
            &csv.span(),
            "give [[structure.modes]] or structure.modes_csv, not both",
        ));
    }
    if let Some(ms) = &st.modes {
        let list = ms.get_ref();
        if list.is_empty() || list.len() > MAX_MODES {
            return Err(ctx.bad(
                "structure.modes",
                format!("[{} modes]", list.len()),
                &ms.span(),
                &format!("there must be 1 to {MAX_MODES} modes"),
            ));
        }
        let mut modes = Vec::with_capacity(list.len());
        for (j, md) in list.iter().enumerate() {
            let key = |f: &str| format!("structure.modes[{}].{f}", j + 1);
            modes.push(ModeIn {
                f: ctx.positive(&key("natural_hz"), &md.natural_hz)?,
                zeta: ctx.non_negative(&key("damping_ratio"), &md.damping_ratio)?,
                big_m: ctx.positive(&key("modal_mass_kg"), &md.modal_mass_kg)?,
                key: key("natural_hz"),
                at: Blame::Span(md.natural_hz.clone()),
                zeta_span: Some(md.damping_ratio.clone()),
            });
        }
        return Ok(Layout { modes, csv: None });
    }
    if let Some(csv) = &st.modes_csv {
        let name = csv.get_ref();
        let fail = |msg: String| {
            ctx.error(format!(
                "structure.modes_csv = {:?}: {msg}{}",
                echo(name),
                ctx.at(&csv.span())
            ))
        };
        let path = csv_path(ctx.file, name);
        let text = read_small(&path).map_err(|e| fail(format!("{}: {e}", path.display())))?;
        let shown = path.display().to_string();
        let parsed = parse_modes_csv(&text).map_err(|e| fail(format!("{shown} {e}")))?;
        let mut modes = Vec::with_capacity(parsed.modes.len());
        for &(f, zeta, big_m, line) in &parsed.modes {
            let bad = |col: &str, v: f64, req: &str| {
                fail(format!("{shown} line {line}: {col} = {}: {req}", echo(&v)))
            };
            if f <= 0.0 {
                return Err(bad("natural_hz", f, "must be > 0"));
            }
            if zeta < 0.0 {
                return Err(bad("damping_ratio", zeta, "must be >= 0"));
            }
            if big_m <= 0.0 {
                return Err(bad("modal_mass_kg", big_m, "must be > 0"));
            }
            modes.push(ModeIn {
                f,
                zeta,
                big_m,
                key: "natural_hz".into(),
                at: Blame::Csv {
                    file: shown.clone(),
                    line,
                },
                zeta_span: None,
            });
        }
        return Ok(Layout {
            modes,
            csv: Some((shown, parsed, csv.span())),
        });
    }
    // One mode, [structure]: each of its keys required, as the file's table names them.
    for (name, v) in one {
        if v.is_none() {
            let line = header_line(ctx.text, "structure")
                .map_or(String::new(), |l| format!(" (line {l})"));
            let others = if given.is_empty() {
                " (or [[structure.modes]], or structure.modes_csv)"
            } else {
                ""
            };
            return Err(ctx.error(format!("structure: missing field `{name}`{others}{line}")));
        }
    }
    let (f, d, mm) = (
        st.natural_hz.as_ref().expect("checked"),
        st.damping_ratio.as_ref().expect("checked"),
        st.modal_mass_kg.as_ref().expect("checked"),
    );
    Ok(Layout {
        modes: vec![ModeIn {
            f: ctx.positive("structure.natural_hz", f)?,
            zeta: ctx.non_negative("structure.damping_ratio", d)?,
            big_m: ctx.positive("structure.modal_mass_kg", mm)?,
            key: "structure.natural_hz".into(),
            at: Blame::Span(f.clone()),
            zeta_span: Some(d.clone()),
        }],
        csv: None,
    })
}

/// The 1-based line of the table header `[name]` in `text`, if there is one.
fn header_line(text: &str, name: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.trim()
                .strip_prefix('[')
                .and_then(|r| r.split(']').next())
                .is_some_and(|h| h.trim() == name)
        })
        .map(|i| i + 1)
}

/// The modes CSV named by `structure.modes_csv`, relative to the scenario file's directory.
fn csv_path(scenario_file: &str, name: &str) -> std::path::PathBuf {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    match Path::new(scenario_file).parent() {
        Some(dir) => dir.join(p),
        None => p.to_path_buf(),
    }
}

/// A regular file of at most [`MAX_SCENARIO_BYTES`], as text.
fn read_small(path: &Path) -> std::result::Result<String, String> {
    use std::io::Read as _;
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_SCENARIO_BYTES {
        return Err(format!(
            "{} bytes, more than the {MAX_SCENARIO_BYTES} a modes file may have",
            meta.len()
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| format!("cannot read: {e}"))?;
    Ok(text)
}

/// A group's mode-shape values, one per mode, the zone it names, and the span of its mode 1
/// value (for the messages that blame it; `None` for the default or a zone).
struct GroupShape {
    phi: Vec<f64>,
    zone: Option<String>,
    blame: Option<Spanned<f64>>,
}

/// Group `k`'s `mode_shape` (a number for one mode, else one value per mode; default 1 with one
/// mode) or `zone` (a column of `structure.modes_csv`), not both.
fn group_shape(ctx: &Ctx<'_>, k: usize, gr: &FileGroup, layout: &Layout) -> Result<GroupShape> {
    let m = layout.modes.len();
    let key = |f: &str| format!("groups[{}].{f}", k + 1);
    match (&gr.mode_shape, &gr.zone) {
        (Some(_), Some(z)) => Err(ctx.bad(
            &key("zone"),
            format!("{:?}", z.get_ref()),
            &z.span(),
            "give mode_shape or zone, not both",
        )),
        (None, Some(z)) => {
            let Some((file, csv, _)) = &layout.csv else {
                return Err(ctx.bad(
                    &key("zone"),
                    format!("{:?}", z.get_ref()),
                    &z.span(),
                    "zones are the columns of structure.modes_csv, which this scenario does not give",
                ));
            };
            let Some(i) = csv.zones.iter().position(|n| n == z.get_ref()) else {
                return Err(ctx.bad(
                    &key("zone"),
                    format!("{:?}", z.get_ref()),
                    &z.span(),
                    &format!(
                        "is not a zone of {file} (its zones: {})",
                        echo(&csv.zones.join(", "))
                    ),
                ));
            };
            Ok(GroupShape {
                phi: csv.shapes[i].clone(),
                zone: Some(z.get_ref().clone()),
                blame: None,
            })
        }
        (None, None) if m == 1 => Ok(GroupShape {
            phi: vec![1.0],
            zone: None,
            blame: None,
        }),
        (None, None) => Err(ctx.error(format!(
            "groups[{}]: needs mode_shape = [...] (one value per mode, {m} modes){}{}",
            k + 1,
            if layout.csv.is_some() { " or zone" } else { "" },
            ctx.at(&gr.people.span())
        ))),
        (Some(v), None) => {
            let span = v.span();
            let values: Vec<Spanned<f64>> = match v.get_ref() {
                toml::Value::Float(x) => vec![Spanned::new(span.clone(), *x)],
                toml::Value::Integer(i) => vec![Spanned::new(span.clone(), *i as f64)],
                toml::Value::Array(a) => {
                    let mut out = Vec::with_capacity(a.len());
                    for item in a {
                        match item {
                            toml::Value::Float(x) => out.push(Spanned::new(span.clone(), *x)),
                            toml::Value::Integer(i) => {
                                out.push(Spanned::new(span.clone(), *i as f64))
                            }
                            other => return Err(shape_type(ctx, &key("mode_shape"), other, &span)),
                        }
                    }
                    out
                }
                other => return Err(shape_type(ctx, &key("mode_shape"), other, &span)),
            };
            let is_array = matches!(v.get_ref(), toml::Value::Array(_));
            if values.len() != m || (!is_array && m > 1) {
                return Err(ctx.bad(
                    &key("mode_shape"),
                    v.get_ref(),
                    &span,
                    &format!(
                        "give one value per mode, in the order of the modes ({m} mode{})",
                        if m == 1 { "" } else { "s" }
                    ),
                ));
            }
            let mut phi = Vec::with_capacity(m);
            for x in &values {
                phi.push(ctx.finite(&key("mode_shape"), x)?);
            }
            Ok(GroupShape {
                phi,
                zone: None,
                blame: Some(values[0].clone()),
            })
        }
    }
}

/// The individuals of `[[crowd]]` number `c` (0-based) as groups of the file (the
/// distributions drawn by [`crate::engineering::crowd::expand`]): each value blamed, in an
/// error, on the crowd's key that gave it.
fn expand_crowd(ctx: &Ctx<'_>, c: usize, cr: &FileCrowd) -> Result<Vec<FileGroup>> {
    let key = |f: &str| format!("crowd[{}].{f}", c + 1);
    let (spec, spans) = crowd_spec(ctx, c, cr)?;
    let drawn = crate::engineering::crowd::expand(&spec)
        .map_err(|(name, e)| ctx.error(format!("{}: {e}{}", key(name), ctx.at(spans.of(name)))))?;
    let label = cr
        .name
        .clone()
        .unwrap_or_else(|| format!("crowd {}", c + 1));
    Ok(drawn
        .into_iter()
        .enumerate()
        .map(|(i, ind)| individual_group(&label, i, &ind, cr, &spans))
        .collect())
}

/// Where each of a crowd's values was given, for the errors that blame them: its `people` key
/// and each distribution's key (`people` where the file leaves a key to its default).
struct CrowdSpans {
    people: Range<usize>,
    mass: Range<usize>,
    natural: Range<usize>,
    damping: Range<usize>,
    rate: Range<usize>,
    amplitude: Range<usize>,
    phase: Range<usize>,
    passive_natural: Range<usize>,
    passive_damping: Range<usize>,
}

impl CrowdSpans {
    /// The span of the distribution `name`, as [`crate::engineering::crowd::expand`] names it.
    fn of(&self, name: &str) -> &Range<usize> {
        match name {
            "mass_kg" => &self.mass,
            "natural_hz" => &self.natural,
            "damping_ratio" => &self.damping,
            "rate_hz" => &self.rate,
            "amplitude_bw" => &self.amplitude,
            "phase_deg" => &self.phase,
            "passive_natural_hz" => &self.passive_natural,
            _ => &self.passive_damping,
        }
    }
}

/// `[[crowd]]` number `c`'s keys, each checked: `people` (at most
/// [`crate::engineering::crowd::MAX_INDIVIDUALS`] without `individuals`), `individuals`,
/// `active_share` in `[0, 1]` (default 1), `seed` (default 0) and every distribution
/// ([`crowd_dist`]; the active people's only where someone is active), with where each was given.
fn crowd_spec(
    ctx: &Ctx<'_>,
    c: usize,
    cr: &FileCrowd,
) -> Result<(crate::engineering::crowd::CrowdSpec, CrowdSpans)> {
    use crate::engineering::crowd::{CrowdSpec, MAX_INDIVIDUALS, active_count};
    let key = |f: &str| format!("crowd[{}].{f}", c + 1);
    let people_span = cr.people.span();
    let people = ctx.int(&key("people"), &cr.people, 1, i64::from(u32::MAX))? as u64;
    let individuals = match &cr.individuals {
        Some(n) => ctx.int(
            &key("individuals"),
            n,
            1,
            people.min(MAX_INDIVIDUALS as u64) as i64,
        )? as u64,
        None if people as usize > MAX_INDIVIDUALS => {
            return Err(ctx.bad(
                &key("people"),
                people,
                &people_span,
                &format!(
                    "is more than {MAX_INDIVIDUALS} individuals: give individuals = N (each standing for people / N)"
                ),
            ));
        }
        None => people,
    };
    let active_share = match &cr.active_share {
        Some(a) => ctx.num(
            &key("active_share"),
            a,
            |x| (0.0..=1.0).contains(&x),
            "must lie in [0, 1]",
        )?,
        None => 1.0,
    };
    let seed = match &cr.seed {
        Some(sd) => ctx.int(&key("seed"), sd, 0, i64::MAX)? as u64,
        None => 0,
    };
    let dist = |name: &str, v: Option<&Spanned<toml::Value>>, default: Option<f64>| {
        crowd_dist(ctx, c, &people_span, name, v, default)
    };
    let active = active_count(active_share, individuals);
    // The active people's keys are needed only where someone is active.
    let if_passive = |x: f64| (active == 0).then_some(x);
    let (mass_kg, mass_span) = dist("mass_kg", cr.mass_kg.as_ref(), Some(80.0))?;
    let (natural_hz, f_span) = dist("natural_hz", cr.natural_hz.as_ref(), if_passive(3.0))?;
    let (damping_ratio, d_span) =
        dist("damping_ratio", cr.damping_ratio.as_ref(), if_passive(0.1))?;
    let (rate_hz, r_span) = match &cr.rate_hz {
        Some(v) => {
            let (d, span) = dist("rate_hz", Some(v), None)?;
            (Some(d), span)
        }
        None => (None, people_span.clone()),
    };
    let (amplitude_bw, a_span) = dist("amplitude_bw", cr.amplitude_bw.as_ref(), if_passive(0.0))?;
    let (phase_deg, p_span) = dist("phase_deg", cr.phase_deg.as_ref(), Some(0.0))?;
    // The passive crowd of the UK guidance (docs/model.md, "Typical values"): 5 Hz, 0.40.
    let (passive_natural_hz, pf_span) = dist(
        "passive_natural_hz",
        cr.passive_natural_hz.as_ref(),
        Some(5.0),
    )?;
    let (passive_damping_ratio, pd_span) = dist(
        "passive_damping_ratio",
        cr.passive_damping_ratio.as_ref(),
        Some(0.4),
    )?;
    let spec = CrowdSpec {
        people,
        individuals,
        active_share,
        seed,
        mass_kg,
        natural_hz,
        damping_ratio,
        rate_hz,
        amplitude_bw,
        phase_deg,
        passive_natural_hz,
        passive_damping_ratio,
    };
    let spans = CrowdSpans {
        people: people_span,
        mass: mass_span,
        natural: f_span,
        damping: d_span,
        rate: r_span,
        amplitude: a_span,
        phase: p_span,
        passive_natural: pf_span,
        passive_damping: pd_span,
    };
    Ok((spec, spans))
}

/// The distribution `name` of `[[crowd]]` number `c`, checked against its key's range
/// ([`crate::engineering::crowd::range_of`]), with where it was given; where the file does not
/// give the key, its `default` (and the crowd's `people` to blame), or an error where it has
/// none (the key is needed).
fn crowd_dist(
    ctx: &Ctx<'_>,
    c: usize,
    people_span: &Range<usize>,
    name: &str,
    v: Option<&Spanned<toml::Value>>,
    default: Option<f64>,
) -> Result<(crate::engineering::crowd::Dist, Range<usize>)> {
    use crate::engineering::crowd::{Dist, parse_dist, range_of};
    let key = |f: &str| format!("crowd[{}].{f}", c + 1);
    let Some(v) = v else {
        return match default {
            Some(x) => Ok((Dist::Fixed(x), people_span.clone())),
            None => Err(ctx.error(format!(
                "crowd[{}]: needs {name} (some of its people jump){}",
                c + 1,
                ctx.at(people_span)
            ))),
        };
    };
    let d = parse_dist(v.get_ref())
        .and_then(|d| d.check(range_of(name)).map(|()| d))
        .map_err(|e| ctx.bad(&key(name), v.get_ref(), &v.span(), &e))?;
    Ok((d, v.span()))
}

/// Individual `i` (0-based) of a crowd labelled `label` as a group of the file, each value
/// spanned at the crowd's key that gave it (a passive individual's legs at the passive keys);
/// an active individual of positive amplitude has one actuator harmonic (`n = 1`).
fn individual_group(
    label: &str,
    i: usize,
    ind: &crate::engineering::crowd::Individual,
    cr: &FileCrowd,
    spans: &CrowdSpans,
) -> FileGroup {
    let active = ind.active;
    let (f_span, d_span) = if active {
        (spans.natural.clone(), spans.damping.clone())
    } else {
        (spans.passive_natural.clone(), spans.passive_damping.clone())
    };
    FileGroup {
        name: Some(format!("{label} #{}", i + 1)),
        people: Spanned::new(spans.people.clone(), ind.people as i64),
        mass_kg: Some(Spanned::new(spans.mass.clone(), ind.mass_kg)),
        natural_hz: Spanned::new(f_span, ind.natural_hz),
        damping_ratio: Spanned::new(d_span, ind.damping_ratio),
        mode_shape: cr.mode_shape.clone(),
        zone: cr.zone.clone(),
        rate_hz: ind.rate_hz.map(|r| Spanned::new(spans.rate.clone(), r)),
        actuator: if active && ind.amplitude_bw > 0.0 {
            vec![FileActuator {
                n: Spanned::new(spans.amplitude.clone(), 1),
                amplitude_bw: Some(Spanned::new(spans.amplitude.clone(), ind.amplitude_bw)),
                amplitude_n: None,
                phase_deg: Some(Spanned::new(spans.phase.clone(), ind.phase_deg)),
            }]
        } else {
            Vec::new()
        },
        jump: None,
    }
}

/// The error for a `mode_shape` of the wrong type, worded as toml words its own.
fn shape_type(ctx: &Ctx<'_>, key: &str, v: &toml::Value, span: &Range<usize>) -> Error {
    let (line, column) = line_column(ctx.text, span.start);
    let at = if ctx.text.is_empty() {
        String::new()
    } else {
        format!(" (line {line}, column {column})")
    };
    ctx.error(format!(
        "{key}: invalid type: {} {}, expected a number or an array of numbers{at}",
        v.type_str(),
        echo(v)
    ))
}

/// Each shaker harmonic's mode-shape values `psi_j` (one per mode): `mode = j` gives the unit
/// vector of mode `j`, `mode_shape = [...]` its values; with one mode neither is needed.
fn shaker_shapes(ctx: &Ctx<'_>, shaker: &[FileShaker], m: usize) -> Result<Vec<Vec<f64>>> {
    let mut out = Vec::with_capacity(shaker.len());
    for (i, h) in shaker.iter().enumerate() {
        let key = |f: &str| format!("structure.shaker[{}].{f}", i + 1);
        let psi = match (&h.mode, &h.mode_shape) {
            (Some(_), Some(s)) => {
                return Err(ctx.bad(
                    &key("mode_shape"),
                    format!("{:?}", s.get_ref()),
                    &s.span(),
                    "give mode or mode_shape, not both",
                ));
            }
            (Some(j), None) => {
                let j = ctx.int(&key("mode"), j, 1, m as i64)? as usize;
                let mut v = vec![0.0; m];
                v[j - 1] = 1.0;
                v
            }
            (None, Some(s)) => {
                let v = s.get_ref();
                if v.len() != m {
                    return Err(ctx.bad(
                        &key("mode_shape"),
                        format!("{v:?}"),
                        &s.span(),
                        &format!("give one value per mode ({m})"),
                    ));
                }
                for x in v {
                    if !x.is_finite() || x.abs() > RATIO_MAX {
                        return Err(ctx.bad(
                            &key("mode_shape"),
                            format!("{v:?}"),
                            &s.span(),
                            "each value must be a finite number within +-1e3",
                        ));
                    }
                }
                v.clone()
            }
            (None, None) if m == 1 => vec![1.0],
            (None, None) => {
                return Err(ctx.error(format!(
                    "structure.shaker[{}]: name the mode it drives (mode = 1..{m}) or give mode_shape = [...] (one value per mode){}",
                    i + 1,
                    ctx.at(&h.n.span())
                )));
            }
        };
        out.push(psi);
    }
    Ok(out)
}

/// The scenario's several modes as the model takes them: `beta_j`, `mu_kj`, `phi_kj` (each
/// checked against the model's range and blamed on its key), the shaker per mode, and the
/// points where vibration is assessed: each distinct zone where people stand (groups naming
/// the same zone, or without zones giving the same values, share one), then `[[points]]`.
fn modal_structure(
    ctx: &Ctx<'_>,
    layout: &Layout,
    si_groups: &[SiGroup],
    shapes: &[GroupShape],
    shaker: Vec<Vec<Harmonic>>,
    points: Option<&Spanned<Vec<FilePoint>>>,
    f1: f64,
) -> Result<crate::engineering::modes::ModalStructure> {
    use crate::engineering::modes::{MAX_POINTS, ModalStructure, ModeSi, Point};
    let m = layout.modes.len();
    let mut modes = Vec::with_capacity(m);
    for (j, md) in layout.modes.iter().enumerate() {
        let beta = md.f / f1;
        let ok = beta > 0.0 && beta <= RATIO_MAX;
        let what = format!("beta_{} = natural_hz / groups[1].natural_hz", j + 1);
        match &md.at {
            Blame::Span(v) => ctx.derived(&md.key, v, &what, beta, ok, "must lie in (0, 1e3]")?,
            Blame::Csv { file, line } if !ok || !beta.is_finite() => {
                return Err(ctx.error(format!(
                    "structure.modes_csv: {file} line {line}: natural_hz = {} gives {what} = {beta:e}, which must lie in (0, 1e3]",
                    md.f
                )));
            }
            Blame::Csv { .. } => {}
        }
        if md.zeta > RATIO_MAX {
            return Err(ctx.error(format!(
                "{}: damping ratio zeta_{} = {:e} must lie in [0, 1e3]",
                mode_name(md, j),
                j + 1,
                md.zeta
            )));
        }
        modes.push(ModeSi {
            natural_hz: md.f,
            damping_ratio: md.zeta,
            modal_mass_kg: md.big_m,
            beta,
        });
    }
    let mut mu = Vec::with_capacity(si_groups.len());
    for (k, sg) in si_groups.iter().enumerate() {
        let row: Vec<f64> = layout
            .modes
            .iter()
            .map(|md| f64::from(sg.people) * sg.mass_kg / md.big_m)
            .collect();
        if let Some(j) = row.iter().position(|&v| v.is_nan() || v > RATIO_MAX) {
            return Err(ctx.error(format!(
                "groups[{}]: mu_{},{} = people x mass_kg / modal_mass_kg of {} = {:e} must lie in [0, 1e3]",
                k + 1,
                k + 1,
                j + 1,
                mode_name(&layout.modes[j], j),
                row[j]
            )));
        }
        for (j, &phi) in shapes[k].phi.iter().enumerate() {
            if phi.abs() > RATIO_MAX {
                return Err(ctx.error(format!(
                    "groups[{}].mode_shape: phi_{},{} = {phi:e} must lie in [-1e3, 1e3]",
                    k + 1,
                    k + 1,
                    j + 1
                )));
            }
        }
        mu.push(row);
    }
    // The zones where people stand.
    let mut pts: Vec<Point> = Vec::new();
    for (k, (sg, sh)) in si_groups.iter().zip(shapes).enumerate() {
        let same = pts.iter().position(|p| match &sh.zone {
            Some(z) => &p.name == z,
            None => si_groups[p.groups[0]].zone.is_none() && p.mode_shape == sh.phi,
        });
        match same {
            Some(i) => pts[i].groups.push(k),
            None => pts.push(Point {
                name: match (&sh.zone, &sg.name) {
                    (Some(z), _) => z.clone(),
                    (None, Some(n)) => n.clone(),
                    (None, None) => format!("groups[{}]", k + 1),
                },
                mode_shape: sh.phi.clone(),
                groups: vec![k],
            }),
        }
    }
    if let Some(list) = points {
        if list.get_ref().len() > MAX_POINTS {
            return Err(ctx.bad(
                "points",
                format!("[{} points]", list.get_ref().len()),
                &list.span(),
                &format!("at most {MAX_POINTS} points"),
            ));
        }
        for (i, p) in list.get_ref().iter().enumerate() {
            let key = |f: &str| format!("points[{}].{f}", i + 1);
            let name = p.name.get_ref().trim();
            if name.is_empty() {
                return Err(ctx.bad(&key("name"), "\"\"", &p.name.span(), "must not be empty"));
            }
            if pts.iter().any(|q| q.name == name) {
                return Err(ctx.bad(
                    &key("name"),
                    format!("{name:?}"),
                    &p.name.span(),
                    "names a point already assessed (a zone, a group or another point)",
                ));
            }
            let v = p.mode_shape.get_ref();
            if v.len() != m || v.iter().any(|x| !x.is_finite() || x.abs() > RATIO_MAX) {
                return Err(ctx.bad(
                    &key("mode_shape"),
                    format!("{v:?}"),
                    &p.mode_shape.span(),
                    &format!("give one value per mode ({m}), each a finite number within +-1e3"),
                ));
            }
            pts.push(Point {
                name: name.to_string(),
                mode_shape: v.clone(),
                groups: Vec::new(),
            });
        }
    }
    Ok(ModalStructure {
        modes,
        csv: layout.csv.as_ref().map(|(f, _, _)| f.clone()),
        phi: shapes.iter().map(|s| s.phi.clone()).collect(),
        mu,
        shaker,
        points: pts,
    })
}

/// How messages name mode `j` (0-based): its natural frequency's key, or its CSV line.
fn mode_name(md: &ModeIn, j: usize) -> String {
    match &md.at {
        Blame::Span(_) => format!("structure.modes[{}]", j + 1),
        Blame::Csv { file, line } => format!("mode {} ({file} line {line})", j + 1),
    }
}

/// The scales of the non-dimensional model a scenario sets: gravity `g` (m/s^2), the reference
/// person's natural frequency `f_1` (group 1's, Hz) and the modal mass `M` (kg).
struct Reference {
    g: f64,
    f1: f64,
    big_m: f64,
}

/// Group `k`'s SI values, each key checked (defaults: 80 kg, the scenario's `rate`; a jump's
/// `rate_hz` overrides it; `phi` its mode-shape value of mode 1, [`group_shape`]): the group as given (actuator harmonics as
/// `(n, N per person, deg)`, no calibration yet), the amplitude of each harmonic in body weights
/// (`a = A / (m g)`), and the target of its `jump`, if any.
fn si_group(
    ctx: &Ctx<'_>,
    k: usize,
    gr: &FileGroup,
    rate: f64,
    g: f64,
    phi: f64,
) -> Result<(
    SiGroup,
    Vec<f64>,
    Option<crate::engineering::jumping::Target>,
)> {
    let key = |f: &str| format!("groups[{}].{f}", k + 1);
    let people = ctx.int(&key("people"), &gr.people, 1, i64::from(u32::MAX))? as u32;
    let mass = ctx.or(&key("mass_kg"), &gr.mass_kg, 80.0, Ctx::positive)?;
    let f = ctx.positive(&key("natural_hz"), &gr.natural_hz)?;
    let gamma = ctx.non_negative(&key("damping_ratio"), &gr.damping_ratio)?;
    let mut own_rate = match &gr.rate_hz {
        Some(r) => ctx.positive(&key("rate_hz"), r)?,
        None => rate,
    };
    let jump = match &gr.jump {
        Some(j) => {
            let (target, rate_k) = jump_target(ctx, k, j, gr, own_rate, g, f)?;
            own_rate = rate_k;
            Some(target)
        }
        None => None,
    };
    if let Some(a) = gr.actuator.get(HARMONIC_MAX as usize) {
        return Err(ctx.error(format!(
            "groups[{}].actuator: at most {HARMONIC_MAX} harmonics (found {}){}",
            k + 1,
            gr.actuator.len(),
            ctx.at(&a.n.span())
        )));
    }
    let mut actuator = Vec::with_capacity(gr.actuator.len());
    let mut bws = Vec::with_capacity(gr.actuator.len());
    for (j, a) in gr.actuator.iter().enumerate() {
        let (harmonic, bw) = si_actuator(ctx, k, j, a, mass, g)?;
        actuator.push(harmonic);
        bws.push(bw);
    }
    let group = SiGroup {
        name: gr.name.clone(),
        people,
        mass_kg: mass,
        natural_hz: f,
        damping_ratio: gamma,
        mode_shape: phi,
        zone: None,
        rate_hz: own_rate,
        actuator,
        jump: None,
        crowd: None,
    };
    Ok((group, bws, jump))
}

/// Actuator harmonic `j` of group `k` in SI, `(n, A, deg)` with `A` in newtons per person, and
/// its amplitude `a` in body weights, from exactly one of `amplitude_bw` (`A = a m g`) and
/// `amplitude_n` (`a = A / (m g)`), each exact where the file gives it.
fn si_actuator(
    ctx: &Ctx<'_>,
    k: usize,
    j: usize,
    a: &FileActuator,
    mass: f64,
    g: f64,
) -> Result<((u32, f64, f64), f64)> {
    let akey = |f: &str| format!("groups[{}].actuator[{}].{f}", k + 1, j + 1);
    let n = ctx.int(&akey("n"), &a.n, 1, HARMONIC_MAX)? as u32;
    let (bw, newtons) = match (&a.amplitude_bw, &a.amplitude_n) {
        (Some(bw), None) => {
            let bw = ctx.finite(&akey("amplitude_bw"), bw)?;
            (bw, bw * mass * g)
        }
        (None, Some(nw)) => {
            let nw = ctx.finite(&akey("amplitude_n"), nw)?;
            (nw / (mass * g), nw)
        }
        (Some(_), Some(nw)) => {
            return Err(ctx.bad(
                &akey("amplitude_n"),
                nw.get_ref(),
                &nw.span(),
                "give amplitude_bw or amplitude_n, not both",
            ));
        }
        (None, None) => {
            return Err(ctx.error(format!(
                "groups[{}].actuator[{}]: needs amplitude_bw (body weights) or amplitude_n (newtons per person){}",
                k + 1,
                j + 1,
                ctx.at(&a.n.span())
            )));
        }
    };
    let deg = ctx.or(&akey("phase_deg"), &a.phase_deg, 0.0, Ctx::finite)?;
    Ok(((n, newtons, deg), bw))
}

/// The shaker's harmonics in SI, `(n, F_p in N, deg)`, each key checked.
fn si_shaker(ctx: &Ctx<'_>, shaker: &[FileShaker]) -> Result<Vec<(u32, f64, f64)>> {
    if let Some(h) = shaker.get(HARMONIC_MAX as usize) {
        return Err(ctx.error(format!(
            "structure.shaker: at most {HARMONIC_MAX} harmonics (found {}){}",
            shaker.len(),
            ctx.at(&h.n.span())
        )));
    }
    let mut out = Vec::with_capacity(shaker.len());
    for (j, h) in shaker.iter().enumerate() {
        let key = |f: &str| format!("structure.shaker[{}].{f}", j + 1);
        let n = ctx.int(&key("n"), &h.n, 1, HARMONIC_MAX)? as u32;
        let amp = ctx.finite(&key("amplitude_n"), &h.amplitude_n)?;
        let deg = ctx.or(&key("phase_deg"), &h.phase_deg, 0.0, Ctx::finite)?;
        out.push((n, amp, deg));
    }
    Ok(out)
}

/// The structure's ratios `Omega = rate_hz / f_1` and `beta = f_s / f_1` (of mode 1), with
/// `zeta`, each checked against the model's range and blamed on its SI key.
fn structure_ratios(
    ctx: &Ctx<'_>,
    rate_hz: &Spanned<f64>,
    mode: &ModeIn,
    rate: f64,
    f1: f64,
) -> Result<(f64, f64)> {
    let omega = rate / f1;
    ctx.derived(
        "rate_hz",
        rate_hz,
        "Omega = rate_hz / groups[1].natural_hz",
        omega,
        (OMEGA_MIN..=OMEGA_MAX).contains(&omega),
        "must lie in [1e-3, 1e3]",
    )?;
    let beta = mode.f / f1;
    let zeta = mode.zeta;
    match &mode.at {
        Blame::Span(v) if mode.key == "structure.natural_hz" => {
            ctx.derived(
                "structure.natural_hz",
                v,
                "beta = structure.natural_hz / groups[1].natural_hz",
                beta,
                beta > 0.0 && beta <= RATIO_MAX,
                "must lie in (0, 1e3]",
            )?;
            if let Some(d) = &mode.zeta_span {
                ctx.derived(
                    "structure.damping_ratio",
                    d,
                    "zeta",
                    zeta,
                    zeta <= RATIO_MAX,
                    "must lie in [0, 1e3]",
                )?;
            }
        }
        // Several modes: checked with the others (modal_structure); one mode from a list or a
        // CSV file: the same checks, blamed on where it was given.
        _ => {
            if !(beta > 0.0 && beta <= RATIO_MAX && zeta <= RATIO_MAX) {
                return Err(ctx.error(format!(
                    "{}: beta_1 = {beta:e} must lie in (0, 1e3] and zeta_1 = {zeta:e} in [0, 1e3]",
                    mode_name(mode, 0)
                )));
            }
        }
    }
    Ok((omega, beta))
}

/// Group `k`'s non-dimensional parameters from its SI values `sg` (`gr` as the file gives it,
/// `bws` its actuator amplitudes in body weights), each checked against the model's range and
/// blamed on the SI key that sets it: `mu_k = n_k m_k / M`, `r_k = f_k / f_1`, `gamma_k`,
/// `phi_k`, the actuator's harmonics `(n, a, psi)` and, for a `jump` target, the first harmonic
/// calibrated on a rigid floor at `Omega_k = rate_k / f_1` ([`calibrate_jump`]), returned with
/// the record of the calibration and its amplitude in newtons per person (`a m_k g`).
fn model_group(
    ctx: &Ctx<'_>,
    k: usize,
    sg: &SiGroup,
    gr: &FileGroup,
    phi_blame: Option<&Spanned<f64>>,
    (bws, jump): (&[f64], Option<&crate::engineering::jumping::Target>),
    scale: &Reference,
) -> Result<(Group, Option<(JumpCalibration, f64)>)> {
    let Reference { g, f1, big_m } = *scale;
    let key = |f: &str| format!("groups[{}].{f}", k + 1);
    let mu = f64::from(sg.people) * sg.mass_kg / big_m;
    let mass_span = gr.mass_kg.clone().unwrap_or_else(|| {
        Spanned::new(gr.people.span(), sg.mass_kg) // default mass: blame the group's people
    });
    ctx.derived(
        &key("mass_kg"),
        &mass_span,
        &format!("mu_{} = people x mass_kg / structure.modal_mass_kg", k + 1),
        mu,
        mu <= RATIO_MAX,
        "must lie in [0, 1e3]",
    )?;
    let r = sg.natural_hz / f1;
    ctx.derived(
        &key("natural_hz"),
        &gr.natural_hz,
        &format!(
            "r_{} = groups[{}].natural_hz / groups[1].natural_hz",
            k + 1,
            k + 1
        ),
        r,
        r > 0.0 && r <= RATIO_MAX,
        "must lie in (0, 1e3]",
    )?;
    ctx.derived(
        &key("damping_ratio"),
        &gr.damping_ratio,
        &format!("gamma_{}", k + 1),
        sg.damping_ratio,
        sg.damping_ratio <= RATIO_MAX,
        "must lie in [0, 1e3]",
    )?;
    if let Some(phi) = phi_blame {
        ctx.derived(
            &key("mode_shape"),
            phi,
            &format!("phi_{}", k + 1),
            sg.mode_shape,
            sg.mode_shape.abs() <= RATIO_MAX,
            "must lie in [-1e3, 1e3]",
        )?;
    }
    let mut act = Vec::with_capacity(sg.actuator.len());
    for (j, (&(n, _, deg), a)) in sg.actuator.iter().zip(&gr.actuator).enumerate() {
        act.push(model_actuator(ctx, k, j, a, n, bws[j], deg)?);
    }
    let mut calibration = None;
    if let (Some(target), Some(j)) = (jump, &gr.jump) {
        let (harmonic, cal) = calibrate_jump(
            ctx,
            k,
            j,
            target,
            (r, sg.damping_ratio),
            sg.rate_hz / f1,
            g / (2.0 * PI * f1).powi(2),
        )?;
        act.push(harmonic);
        calibration = Some((cal, harmonic.amplitude * sg.mass_kg * g));
    }
    let group = Group {
        mu,
        r,
        gamma: sg.damping_ratio,
        phi: sg.mode_shape,
        actuator: act,
    };
    Ok((group, calibration))
}

/// Actuator harmonic `j` of group `k` as the model takes it, `a cos(n Omega_k tau + psi)`: the
/// amplitude `a` in body weights checked (`|a| <= 1e6`, blamed on the key the file gave it by),
/// and the phase `psi` in radians ([`Ctx::phase`]).
fn model_actuator(
    ctx: &Ctx<'_>,
    k: usize,
    j: usize,
    a: &FileActuator,
    n: u32,
    amplitude: f64,
    deg: f64,
) -> Result<Harmonic> {
    let akey = |f: &str| format!("groups[{}].actuator[{}].{f}", k + 1, j + 1);
    let (name, span) = match (&a.amplitude_bw, &a.amplitude_n) {
        (Some(v), _) => ("amplitude_bw", v),
        (_, Some(v)) => ("amplitude_n", v),
        (None, None) => unreachable!("checked above"),
    };
    ctx.derived(
        &akey(name),
        span,
        "the amplitude in body weights",
        amplitude,
        amplitude.abs() <= FORCING_MAX,
        "must lie within +-1e6",
    )?;
    let phase = ctx.phase(&akey("phase_deg"), &a.phase_deg, deg)?;
    Ok(Harmonic {
        n,
        amplitude,
        phase,
    })
}

/// The shaker's harmonics as the model takes them, per mode `j`: `P = psi_j F_p / (M_j g)`
/// checked (`|P| <= 1e6`) and the phase `chi` in radians ([`Ctx::phase`]); `psi` holds each
/// harmonic's mode-shape values ([`shaker_shapes`]; one mode: `psi = 1`, so `P = F_p / (M g)`).
fn model_shaker(
    ctx: &Ctx<'_>,
    shaker: &[(u32, f64, f64)],
    file: &[FileShaker],
    psi: &[Vec<f64>],
    layout: &Layout,
    g: f64,
) -> Result<Vec<Vec<Harmonic>>> {
    let m = layout.modes.len();
    let mut out = vec![Vec::with_capacity(shaker.len()); m];
    for (i, (&(n, newtons, deg), h)) in shaker.iter().zip(file).enumerate() {
        let key = |f: &str| format!("structure.shaker[{}].{f}", i + 1);
        let phase = ctx.phase(&key("phase_deg"), &h.phase_deg, deg)?;
        for (j, md) in layout.modes.iter().enumerate() {
            let force = if m == 1 && h.mode_shape.is_none() {
                newtons
            } else {
                psi[i][j] * newtons
            };
            let amplitude = force / (md.big_m * g);
            let what = if m == 1 {
                "P = amplitude_n / (M g)".to_string()
            } else {
                format!("P_{} = psi_{} amplitude_n / (M_{} g)", j + 1, j + 1, j + 1)
            };
            ctx.derived(
                &key("amplitude_n"),
                &h.amplitude_n,
                &what,
                amplitude,
                amplitude.abs() <= FORCING_MAX,
                "must lie within +-1e6",
            )?;
            if m > 1 && psi[i][j] == 0.0 {
                continue;
            }
            out[j].push(Harmonic {
                n,
                amplitude,
                phase,
            });
        }
    }
    Ok(out)
}

/// A group's `jump = {...}`: its one target (non-dimensional, heights in the reference `y_s`)
/// and the group's jumping rate (the jump's `rate_hz`, else the group's).
fn jump_target(
    ctx: &Ctx<'_>,
    k: usize,
    j: &Spanned<FileJump>,
    gr: &FileGroup,
    rate: f64,
    g: f64,
    f1: f64,
) -> Result<(crate::engineering::jumping::Target, f64)> {
    use crate::engineering::jumping::Target;
    let key = |f: &str| format!("groups[{}].jump.{f}", k + 1);
    let jr = j.get_ref();
    if let Some(a) = gr.actuator.first() {
        return Err(ctx.error(format!(
            "groups[{}]: give jump (a target to calibrate) or actuator (amplitudes), not both{}",
            k + 1,
            ctx.at(&a.n.span())
        )));
    }
    let rate = match (&jr.rate_hz, &gr.rate_hz) {
        (Some(r), Some(own)) if r.get_ref() != own.get_ref() => {
            return Err(ctx.bad(
                &key("rate_hz"),
                r.get_ref(),
                &r.span(),
                &format!("differs from groups[{}].rate_hz; give one", k + 1),
            ));
        }
        (Some(r), _) => ctx.positive(&key("rate_hz"), r)?,
        (None, _) => rate,
    };
    let mut targets = Vec::new();
    if let Some(a) = &jr.contact_ratio {
        let a = ctx.num(
            &key("contact_ratio"),
            a,
            |x| x > 0.0 && x < 1.0,
            "must lie in (0, 1)",
        )?;
        targets.push(Target::ContactRatio(a));
    }
    if let Some(h) = &jr.jump_height_m {
        let h = ctx.positive(&key("jump_height_m"), h)?;
        // In the reference person's y_s = g / omega_1^2 (groups[1]'s natural frequency).
        targets.push(Target::JumpHeight(h * (2.0 * PI * f1).powi(2) / g));
    }
    if let Some(d) = &jr.dlfs {
        let v = d.get_ref();
        if v.is_empty() || v.len() > 16 || v.iter().any(|r| !(r.is_finite() && *r >= 0.0)) {
            return Err(ctx.bad(
                &key("dlfs"),
                format!("{v:?}"),
                &d.span(),
                "give 1 to 16 DLFs, each a finite number >= 0 (body weights)",
            ));
        }
        targets.push(Target::Dlfs(v.clone()));
    }
    if targets.len() != 1 {
        return Err(ctx.error(format!(
            "groups[{}].jump: give exactly one of contact_ratio, jump_height_m, dlfs (found {}){}",
            k + 1,
            targets.len(),
            ctx.at(&j.span())
        )));
    }
    Ok((targets.remove(0), rate))
}

/// Calibrates a group's actuator to its `jump` target on a rigid floor
/// ([`crate::engineering::jumping::calibrate`]): the first harmonic found, and the record of it.
fn calibrate_jump(
    ctx: &Ctx<'_>,
    k: usize,
    j: &Spanned<FileJump>,
    target: &crate::engineering::jumping::Target,
    person: (f64, f64),
    omega: f64,
    y_s: f64,
) -> Result<(Harmonic, JumpCalibration)> {
    use crate::engineering::jumping::Target;
    let opts = crate::engineering::jumping::CalibrateOptions {
        height_unit: (y_s, "m"),
        ..Default::default()
    };
    let cal =
        crate::engineering::jumping::calibrate_with(target, person, omega, &opts).map_err(|e| {
            ctx.error(format!(
                "groups[{}].jump: cannot be calibrated on a rigid floor: {e}{}",
                k + 1,
                ctx.at(&j.span())
            ))
        })?;
    let (key, values, achieved, error) = match target {
        Target::ContactRatio(a) => ("contact_ratio", vec![*a], cal.achieved, cal.error),
        Target::JumpHeight(h) => (
            "jump_height_m",
            vec![h * y_s],
            cal.achieved * y_s,
            cal.error * y_s,
        ),
        Target::Dlfs(v) => ("dlfs", v.clone(), cal.achieved, cal.error),
    };
    Ok((
        Harmonic {
            n: 1,
            amplitude: cal.amplitude,
            phase: 0.0,
        },
        JumpCalibration {
            key: key.into(),
            target: values,
            achieved,
            error,
            amplitude_bw: cal.amplitude,
            dlfs: cal.dlfs.amplitudes.clone(),
            orbit_state: [cal.orbit.x[0], cal.orbit.x[1]],
        },
    ))
}

/// The `[initial]` table: SI overrides of the static equilibrium.
fn initial_state(
    ctx: &Ctx<'_>,
    ini: &FileInitial,
    params: &CoupledParams,
    si: &SiScale,
    k: usize,
    jumping: &[Option<[f64; 2]>],
) -> Result<Vec<f64>> {
    let mut x = Scenario::static_equilibrium(params);
    // A group whose jump was calibrated starts on its rigid-floor orbit (already jumping).
    for (j, start) in jumping.iter().enumerate() {
        if let Some([z, zd]) = start {
            x[2 * j] = *z;
            x[2 * j + 1] = *zd;
        }
    }
    if let Some(v) = &ini.structure_displacement_m {
        x[2 * k] = si.from_metres(ctx.finite("initial.structure_displacement_m", v)?);
    }
    if let Some(v) = &ini.structure_velocity_m_s {
        x[2 * k + 1] = si.from_metres_per_second(ctx.finite("initial.structure_velocity_m_s", v)?);
    }
    modal_initial(ctx, ini, &mut x[2 * k..], 1, si)?;
    if let Some(gs) = &ini.groups {
        if gs.get_ref().len() != k {
            return Err(ctx.bad(
                "initial.groups",
                format!("[{} tables]", gs.get_ref().len()),
                &gs.span(),
                &format!("needs one [[initial.groups]] per group ({k}), or none"),
            ));
        }
        for (j, g) in gs.get_ref().iter().enumerate() {
            let key = |f: &str| format!("initial.groups[{}].{f}", j + 1);
            if let Some(v) = &g.relative_displacement_m {
                x[2 * j] = si.from_metres(ctx.finite(&key("relative_displacement_m"), v)?);
            }
            if let Some(v) = &g.relative_velocity_m_s {
                x[2 * j + 1] =
                    si.from_metres_per_second(ctx.finite(&key("relative_velocity_m_s"), v)?);
            }
        }
    }
    check_state_range(ctx, &x)?;
    Ok(x)
}

/// The `[initial]` table of a scenario with several modes: the static equilibrium
/// `z_k = -1 / r_k^2`, `w_j = -sum_k mu_kj phi_kj / beta_j^2` (a calibrated jump starts on its
/// orbit), then the file's overrides (`modal_displacement_m`, `modal_velocity_m_s`, one value
/// per mode, and `[[initial.groups]]`).
fn initial_state_modes(
    ctx: &Ctx<'_>,
    ini: &FileInitial,
    params: &CoupledParams,
    ms: &crate::engineering::modes::ModalStructure,
    si: &SiScale,
    jumping: &[Option<[f64; 2]>],
) -> Result<Vec<f64>> {
    let kk = params.groups.len();
    let m = ms.mode_count();
    // One mode on the crowd engine (more than 16 groups and individuals): the one-mode
    // `[initial]`, `structure_displacement_m` and `structure_velocity_m_s` included, as with
    // fewer groups (`params` is that mode; its static equilibrium is this one's).
    if m == 1 {
        return initial_state(ctx, ini, params, si, kk, jumping);
    }
    // The groups' part as with one mode (the structure's two entries are replaced below).
    let mut one = initial_state(
        ctx,
        &FileInitial {
            structure_displacement_m: None,
            structure_velocity_m_s: None,
            groups: ini.groups.clone(),
            modal_displacement_m: None,
            modal_velocity_m_s: None,
        },
        params,
        si,
        kk,
        jumping,
    )?;
    one.truncate(2 * kk);
    for (name, v) in [
        (
            "initial.structure_displacement_m",
            &ini.structure_displacement_m,
        ),
        (
            "initial.structure_velocity_m_s",
            &ini.structure_velocity_m_s,
        ),
    ] {
        if let Some(v) = v {
            return Err(ctx.bad(
                name,
                v.get_ref(),
                &v.span(),
                "with several modes give modal_displacement_m / modal_velocity_m_s, one value per mode",
            ));
        }
    }
    let mut x = one;
    for (j, md) in ms.modes.iter().enumerate() {
        let load: f64 = (0..kk).map(|k| ms.mu[k][j] * ms.phi[k][j]).sum();
        x.push(-load / (md.beta * md.beta));
        x.push(0.0);
    }
    modal_initial(ctx, ini, &mut x[2 * kk..], m, si)?;
    check_state_range(ctx, &x)?;
    Ok(x)
}

/// An initial state's components finite and within `1e12` (in units of `y_s`): one check for
/// the one-mode and the several-mode `[initial]`.
fn check_state_range(ctx: &Ctx<'_>, x: &[f64]) -> Result<()> {
    if let Some((j, v)) = x
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite() || v.abs() > 1e12)
    {
        return Err(ctx.error(format!(
            "initial: state component {j} = {v:e} (in units of y_s) is out of range"
        )));
    }
    Ok(())
}

/// `initial.modal_displacement_m` and `initial.modal_velocity_m_s` (one value per mode, m and
/// m/s) into the modal part `(w_1, w_1', ..., w_M, w_M')` of a state.
fn modal_initial(
    ctx: &Ctx<'_>,
    ini: &FileInitial,
    w: &mut [f64],
    m: usize,
    si: &SiScale,
) -> Result<()> {
    for (name, v, off, other) in [
        (
            "initial.modal_displacement_m",
            &ini.modal_displacement_m,
            0,
            ini.structure_displacement_m.is_some(),
        ),
        (
            "initial.modal_velocity_m_s",
            &ini.modal_velocity_m_s,
            1,
            ini.structure_velocity_m_s.is_some(),
        ),
    ] {
        let Some(v) = v else { continue };
        let vals = v.get_ref();
        if other {
            return Err(ctx.bad(
                name,
                format!("{vals:?}"),
                &v.span(),
                "give it or the structure_ key of one mode, not both",
            ));
        }
        if vals.len() != m || vals.iter().any(|x| !x.is_finite()) {
            return Err(ctx.bad(
                name,
                format!("{vals:?}"),
                &v.span(),
                &format!("give one finite value per mode ({m})"),
            ));
        }
        for (j, &q) in vals.iter().enumerate() {
            w[2 * j + off] = if off == 0 {
                si.from_metres(q)
            } else {
                si.from_metres_per_second(q)
            };
        }
    }
    Ok(())
}

/// `run.engine`: `"auto"` (the default: the one-mode engine where the scenario has one mode
/// and at most 16 groups and it can decompose every contact set, else the crowd engine) or
/// `"crowd"` (the crowd engine for every analysis). Whether it is the crowd engine.
fn on_crowd_engine(ctx: &Ctx<'_>, engine: Option<&Spanned<String>>) -> Result<bool> {
    match engine.map(|e| e.get_ref().as_str()) {
        None | Some("auto") => Ok(false),
        Some("crowd") => Ok(true),
        Some(other) => Err(ctx.bad(
            "run.engine",
            format!("\"{other}\""),
            &engine.map_or(0..0, |e| e.span()),
            "must be \"auto\" or \"crowd\"",
        )),
    }
}

/// The `[run]` table.
fn run_settings(ctx: &Ctx<'_>, run: &FileRun, si: &SiScale) -> Result<RunSettings> {
    let d = RunSettings::default();
    let int =
        |key: &str, v: &Option<Spanned<i64>>, lo: i64, hi: u64, default: u64| -> Result<u64> {
            match v {
                Some(v) => Ok(ctx.int(key, v, lo, hi as i64)? as u64),
                None => Ok(default),
            }
        };
    let transient = int(
        "run.transient",
        &run.transient,
        0,
        MAX_TRANSIENT,
        d.transient,
    )?;
    let periods = int("run.periods", &run.periods, 1, MAX_PERIODS, d.periods)?;
    let samples = int(
        "run.samples_per_period",
        &run.samples_per_period,
        0,
        u64::from(MAX_SAMPLES_PER_PERIOD),
        u64::from(d.samples_per_period),
    )? as u32;
    if periods.saturating_mul(u64::from(samples)) > MAX_SAMPLES {
        let span = run
            .samples_per_period
            .as_ref()
            .or(run.periods.as_ref())
            .map_or(0..0, |s| s.span());
        return Err(ctx.bad(
            "run.samples_per_period",
            samples,
            &span,
            &format!("periods x samples_per_period must be at most {MAX_SAMPLES}"),
        ));
    }
    let f_min = match &run.force_limit_bw {
        Some(v) => ctx.num(
            "run.force_limit_bw",
            v,
            |x| x < 0.0,
            "must be < 0 (compression is negative)",
        )?,
        None => d.admissibility.f_min,
    };
    let z_min = match &run.compression_limit_m {
        Some(v) => si.from_metres(ctx.num(
            "run.compression_limit_m",
            v,
            |x| x < 0.0,
            "must be < 0 (compression is negative)",
        )?),
        None => d.admissibility.z_min,
    };
    let tolerance = ctx.or("run.tolerance", &run.tolerance, d.tolerance, Ctx::positive)?;
    let settings = RunSettings {
        transient,
        periods,
        samples_per_period: samples,
        admissibility: Admissibility { f_min, z_min },
        tolerance,
    };
    settings
        .config()
        .validate()
        .map_err(|e| ctx.error(format!("run: {e}")))?;
    Ok(settings)
}

/// A parameter resolved by [`Scenario::resolve`]: the model's name and values, and the SI name
/// and values where it has them.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The model's name of the parameter.
    pub model: String,
    /// Its model values.
    pub values: Vec<f64>,
    /// Its SI name ([`si_column`]) and values, where it has an SI view.
    pub si: Option<(String, Vec<f64>)>,
}

impl Resolved {
    /// The SI name, where there is one.
    pub fn si_name(&self) -> Option<&str> {
        self.si.as_ref().map(|(n, _)| n.as_str())
    }

    /// The SI value of the `i`-th value, where there is one.
    pub fn si_value(&self, i: usize) -> Option<f64> {
        self.si.as_ref().map(|(_, v)| v[i])
    }
}

/// The column (and JSON) name of an SI parameter: `rate_hz` for its alias `jump_hz`
/// (docs/conventions.md, rule 1: one quantity has one name), the name itself otherwise.
pub fn si_column(name: &str) -> String {
    match name {
        "jump_hz" => "rate_hz".to_string(),
        n => n.to_string(),
    }
}
#[cfg(test)]
mod parameter_tests {
    use super::*;

    #[test]
    fn si_names_map_to_the_model_and_back() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/scenarios/grandstand.toml"
        );
        let s = Scenario::load(Path::new(path)).unwrap();
        let (n, v) = s.model_parameter("jump_hz", 2.0).unwrap();
        assert_eq!((n.as_str(), v), ("omega", 2.0 / 3.0));
        assert_eq!(s.model_parameter("structure_hz", 6.0).unwrap().1, 2.0);
        assert_eq!(s.model_parameter("mu", 0.2).unwrap(), ("mu".into(), 0.2));
        let e = s.model_parameter("mass", 1.0).unwrap_err().to_string();
        assert!(e.contains("jump_hz") && e.contains("beta"), "{e}");
        let (n, v) = s.si_parameter("omega", 2.0 / 3.0).unwrap();
        assert_eq!(n, "jump_hz");
        assert!((v - 2.0).abs() < 1e-12);
        assert_eq!(
            s.si_parameter("groups[2].r", 1.0).unwrap().0,
            "groups[2].natural_hz"
        );
        assert!(s.si_parameter("groups[3].r", 1.0).is_none());
    }
}
