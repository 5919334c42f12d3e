//! The units layer: maps `tau`, `z` and `f` to seconds, metres and newtons.
//!
//! With the person's natural frequency `f_p` (Hz), `omega = 2 pi f_p`, the static deflection is
//! `y_s = g / omega^2`, time is `t = tau / omega`, lengths are `y = y_s z` and forces `F = m g f`.
//! A person with bent knees has `f_p ~ 3 Hz`, so `y_s ~ 2.76 cm`.

use crate::analysis::simulate::{HybridRun, SiQuantity};
use crate::error::{Result, check};
use crate::models::jumper_floor::model::Params;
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

    /// The SI scale of this person on a prescribed floor ([`SiScale`]; no structure, so its
    /// modal mass is NaN).
    pub fn scale(&self) -> SiScale {
        SiScale::new(self.person_hz, self.g, f64::NAN, &[(1, self.mass_kg)])
    }

    /// `omega = 2 pi f_p`, rad/s.
    pub fn omega(&self) -> f64 {
        self.scale().omega
    }

    /// Static deflection `y_s = g / omega^2`, metres.
    pub fn y_s(&self) -> f64 {
        self.scale().y_s
    }

    /// `t = tau / omega`, seconds.
    pub fn seconds(&self, tau: f64) -> f64 {
        self.scale().seconds(tau)
    }

    /// `y = y_s z`, metres.
    pub fn metres(&self, z: f64) -> f64 {
        self.scale().metres(z)
    }

    /// `F = m g f`, newtons.
    pub fn newtons(&self, f: f64) -> f64 {
        self.scale().person_newtons(0, f)
    }

    /// A run's headline numbers in SI units (docs/conventions.md's names), from its largest
    /// `z` (`z_max`) and its most compressive contact force `f_min`.
    pub fn si_summary(&self, params: &Params, z_max: f64, f_min: f64) -> SiSummary {
        let accel = params.forcing_amplitude() * self.g;
        SiSummary {
            y_s_mm: 1000.0 * self.y_s(),
            rate_hz: params.omega * self.person_hz,
            period_s: self.seconds(params.period()),
            z_max_mm: 1000.0 * self.metres(z_max),
            eta_mm: 1000.0 * self.metres(params.eta),
            u0ddot_absmax_m_s2: accel,
            u0ddot_absmax_pct_g: 100.0 * accel / self.g,
            f_min_n: self.newtons(f_min),
        }
    }
}

/// Headline numbers in SI units, named by docs/conventions.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SiSummary {
    /// Static deflection `y_s = g / omega^2`, mm.
    pub y_s_mm: f64,
    /// Forcing frequency `Omega f_p` (the jumping rate), Hz.
    pub rate_hz: f64,
    /// Forcing period `T / omega = 2 pi / (Omega omega)`, s.
    pub period_s: f64,
    /// The largest leg extension `y_s max z` (the paper's "jump" `max(u1 - u0)`), mm.
    pub z_max_mm: f64,
    /// Floor amplitude `y_s eta`, mm.
    pub eta_mm: f64,
    /// Peak floor acceleration `|u0''|_max y_s omega^2 = eta Omega^2 g`, m/s^2.
    pub u0ddot_absmax_m_s2: f64,
    /// The same in % of `g`: `100 eta Omega^2`.
    pub u0ddot_absmax_pct_g: f64,
    /// The most compressive contact force `f_min_n = m g min f`, N (negative: compression;
    /// docs/conventions.md, rule 5).
    pub f_min_n: f64,
}

/// Conversion between the non-dimensional coupled model and SI units.
///
/// Reference person: group 1. `omega = 2 pi f_1` (rad/s), `y_s = g / omega^2` (m),
/// `t = tau / omega`. Displacements `y = y_s x` (for `z_k`, `u_k` and `w` alike), velocities
/// `y' = y_s omega x'`, accelerations `y'' = g x''`, forces per person `F = m_k g f_k`,
/// forces on the structure `F = M g p`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SiScale {
    /// Gravitational acceleration `g`, m/s^2.
    pub g: f64,
    /// The reference person's natural circular frequency `omega = 2 pi f_1`, rad/s.
    pub omega: f64,
    /// The static deflection `y_s = g / omega^2`, m.
    pub y_s: f64,
    /// The structure's modal mass `M`, kg.
    pub modal_mass_kg: f64,
    /// Mass `m_k` of one person of each group, kg.
    pub mass_kg: Vec<f64>,
    /// Number of people `n_k` of each group.
    pub people: Vec<u32>,
}

impl SiScale {
    /// A scale for the reference natural frequency `f_1` (Hz) and gravity `g` (m/s^2):
    /// `omega = 2 pi f_1`, `y_s = g / omega^2`.
    pub fn new(reference_hz: f64, g: f64, modal_mass_kg: f64, groups: &[(u32, f64)]) -> SiScale {
        let omega = 2.0 * PI * reference_hz;
        SiScale {
            g,
            omega,
            y_s: g / (omega * omega),
            modal_mass_kg,
            people: groups.iter().map(|&(n, _)| n).collect(),
            mass_kg: groups.iter().map(|&(_, m)| m).collect(),
        }
    }

    /// The reference natural frequency `f_1 = omega / (2 pi)`, Hz.
    pub fn reference_hz(&self) -> f64 {
        self.omega / (2.0 * PI)
    }

    /// Time: `t = tau / omega`, seconds.
    pub fn seconds(&self, tau: f64) -> f64 {
        tau / self.omega
    }

    /// Time, reverse: `tau = omega t`.
    pub fn tau(&self, seconds: f64) -> f64 {
        seconds * self.omega
    }

    /// Frequency: a non-dimensional (circular) frequency `nu` (in units of `omega`, like
    /// `Omega`, `beta`, `r_k`) in Hz, `f = nu omega / (2 pi) = nu f_1`.
    pub fn hz(&self, nu: f64) -> f64 {
        nu * self.reference_hz()
    }

    /// Frequency, reverse: `nu = f / f_1`.
    pub fn frequency_ratio(&self, hz: f64) -> f64 {
        hz / self.reference_hz()
    }

    /// Displacement: `y = y_s x`, metres (any of `z_k`, `u_k`, `w`).
    pub fn metres(&self, x: f64) -> f64 {
        self.y_s * x
    }

    /// Displacement: `y = y_s x`, millimetres.
    pub fn millimetres(&self, x: f64) -> f64 {
        1e3 * self.y_s * x
    }

    /// Displacement, reverse: `x = y / y_s` from metres.
    pub fn from_metres(&self, y: f64) -> f64 {
        y / self.y_s
    }

    /// Velocity: `dy/dt = y_s omega dx/dtau`, m/s.
    pub fn metres_per_second(&self, x_dot: f64) -> f64 {
        self.y_s * self.omega * x_dot
    }

    /// Velocity, reverse: `dx/dtau = (dy/dt) / (y_s omega)`.
    pub fn from_metres_per_second(&self, v: f64) -> f64 {
        v / (self.y_s * self.omega)
    }

    /// Acceleration: `d2y/dt2 = y_s omega^2 x'' = g x''`, m/s^2.
    pub fn acceleration(&self, x_ddot: f64) -> f64 {
        self.g * x_ddot
    }

    /// Acceleration in per cent of `g`: `100 x''`.
    pub fn percent_g(&self, x_ddot: f64) -> f64 {
        100.0 * x_ddot
    }

    /// Acceleration, reverse: `x'' = (d2y/dt2) / g` from m/s^2.
    pub fn from_acceleration(&self, a: f64) -> f64 {
        a / self.g
    }

    /// Force on (or by) one person of group `k` (0-based): `F_k = m_k g f_k`, newtons
    /// (`f_k` in body weights: contact force, leg force `h_k`, actuator `a_k`).
    pub fn person_newtons(&self, k: usize, f: f64) -> f64 {
        self.mass_kg[k] * self.g * f
    }

    /// Force of the whole group `k` (0-based): `n_k m_k g f_k`, newtons.
    pub fn group_newtons(&self, k: usize, f: f64) -> f64 {
        f64::from(self.people[k]) * self.person_newtons(k, f)
    }

    /// Force per person, reverse: `f_k = F_k / (m_k g)`, body weights.
    pub fn from_person_newtons(&self, k: usize, newtons: f64) -> f64 {
        newtons / (self.mass_kg[k] * self.g)
    }

    /// Force on the structure: `F = M g p` (the shaker `p`, or the crowd's
    /// `sum_k mu_k phi_k f_k`), newtons.
    pub fn structure_newtons(&self, p: f64) -> f64 {
        self.modal_mass_kg * self.g * p
    }

    /// Force on the structure, reverse: `p = F / (M g)`.
    pub fn from_structure_newtons(&self, newtons: f64) -> f64 {
        newtons / (self.modal_mass_kg * self.g)
    }
}

/// What an SI column is, from the non-dimensional column it converts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SiKind {
    /// A displacement (`z_k`, `w`): millimetres.
    Displacement,
    /// A velocity (`z_k'`, `w'`): m/s.
    Velocity,
    /// An acceleration (`w''`): m/s^2, then per cent of g.
    Acceleration,
    /// The crowd's force on the structure (units of `M g`): newtons.
    StructureForce,
    /// A contact force of group `k` (body weights): newtons per person.
    PersonForce(usize),
    /// Anything else: unchanged.
    Same,
}

fn si_kinds(run: &HybridRun) -> Vec<(String, SiKind)> {
    let mut v = Vec::new();
    for (i, name) in run.state_names.iter().enumerate() {
        let kind = if i % 2 == 0 {
            SiKind::Displacement
        } else {
            SiKind::Velocity
        };
        v.push((name.clone(), kind));
    }
    for name in &run.extra_names {
        let kind = match name.as_str() {
            "wddot" => SiKind::Acceleration,
            "crowd_force" => SiKind::StructureForce,
            "f" if run.groups == 1 => SiKind::PersonForce(0),
            f => match f.strip_prefix('f').and_then(|k| k.parse::<usize>().ok()) {
                Some(k) if (1..=run.groups).contains(&k) => SiKind::PersonForce(k - 1),
                _ => SiKind::Same,
            },
        };
        v.push((name.clone(), kind));
    }
    v
}

/// The columns of a sample in SI units ([`si_values`]): `t_s`, `cycles`, then for each state
/// and extra column its SI form: displacements `<name>_mm`, velocities `<name>_m_s`, `w''` as
/// `wddot_m_s2` and `wddot_pct_g`, the crowd's force on the structure `crowd_force_n` (newtons),
/// contact forces `<name>_n` (newtons per person of that group), anything else unchanged.
pub fn si_header(run: &HybridRun) -> Vec<String> {
    let mut h = vec!["t_s".to_string(), "cycles".to_string()];
    for (name, kind) in si_kinds(run) {
        match kind {
            SiKind::Displacement => h.push(format!("{name}_mm")),
            SiKind::Velocity => h.push(format!("{name}_m_s")),
            SiKind::Acceleration => {
                h.push(format!("{name}_m_s2"));
                h.push(format!("{name}_pct_g"));
            }
            SiKind::StructureForce | SiKind::PersonForce(_) => h.push(format!("{name}_n")),
            SiKind::Same => h.push(name),
        }
    }
    h
}

/// The values of [`si_header`]'s columns for the time `tau` and the non-dimensional state and
/// extras (`values`: state then extras, as in a [`HybridSample`]), converted by `si` (the
/// coupled model's layout: state `(z_1, z_1', ..., w, w')`).
pub fn si_values(run: &HybridRun, si: &SiScale, tau: f64, values: &[f64]) -> Vec<f64> {
    let mut out = vec![si.seconds(tau), (tau - run.tau0) / run.period];
    for ((_, kind), &v) in si_kinds(run).iter().zip(values) {
        match *kind {
            SiKind::Displacement => out.push(si.millimetres(v)),
            SiKind::Velocity => out.push(si.metres_per_second(v)),
            SiKind::Acceleration => {
                out.push(si.acceleration(v));
                out.push(si.percent_g(v));
            }
            SiKind::StructureForce => out.push(si.structure_newtons(v)),
            SiKind::PersonForce(k) => out.push(si.person_newtons(k, v)),
            SiKind::Same => out.push(v),
        }
    }
    out
}

/// The dense samples of a run of any model as a table with `metadata`: `tau`, `cycles`, the state's and the
/// extras' columns ([`Hybrid::state_names`], [`Hybrid::extra_names`]) and `mode`; with `si`
/// the SI columns of [`si_header`] instead of the time and the values, and `mode`.
pub fn samples_table(
    run: &HybridRun,
    si: Option<&SiScale>,
    metadata: Vec<(String, String)>,
) -> Result<crate::table::Table> {
    let names: Vec<String> = match si {
        Some(_) => si_header(run),
        None => ["tau", "cycles"]
            .iter()
            .map(|s| s.to_string())
            .chain(run.state_names.iter().cloned())
            .chain(run.extra_names.iter().cloned())
            .collect(),
    };
    let rows: Vec<Vec<f64>> = run
        .samples
        .iter()
        .map(|s| match si {
            Some(si) => {
                let values: Vec<f64> = s.x.iter().chain(&s.extras).copied().collect();
                si_values(run, si, s.tau, &values)
            }
            None => [s.tau, s.cycles]
                .iter()
                .chain(&s.x)
                .chain(&s.extras)
                .copied()
                .collect(),
        })
        .collect();
    let mut t = crate::table::Table::new(metadata);
    t.push_rows(&names, &rows)?;
    t.with(
        "mode",
        run.samples.iter().map(|s| s.mode).collect::<Vec<u64>>(),
    )
}

/// The events of a run of any model as a table with `metadata`: `tau` (`t_s` with `si`), `cycles`, `group` (from
/// 1), `kind` (`take-off`, `touch-down`), then the state's columns (in SI with `si`).
pub fn events_table(
    run: &HybridRun,
    si: Option<&SiScale>,
    metadata: Vec<(String, String)>,
) -> Result<crate::table::Table> {
    let n = run.state_names.len();
    let (time, state): (String, Vec<String>) = match si {
        Some(_) => {
            let h = si_header(run);
            (h[0].clone(), h[2..2 + n].to_vec())
        }
        None => ("tau".into(), run.state_names.clone()),
    };
    let rows: Vec<Vec<f64>> = run
        .events
        .iter()
        .map(|e| match si {
            Some(si) => {
                let mut v = si_values(run, si, e.tau, &e.x);
                v.truncate(2 + n);
                v
            }
            None => [e.tau, (e.tau - run.tau0) / run.period]
                .into_iter()
                .chain(e.x.iter().copied())
                .collect(),
        })
        .collect();
    let mut kind = crate::table::Labels::default();
    for e in &run.events {
        kind.push(e.kind.name());
    }
    let mut t = crate::table::Table::new(metadata);
    t.push_rows(&[time, "cycles".into()], &rows)?;
    t.push(
        "group",
        run.events
            .iter()
            .map(|e| e.group as u64 + 1)
            .collect::<Vec<u64>>(),
    )?;
    t.push("kind", kind)?;
    let state_rows: Vec<Vec<f64>> = rows.into_iter().map(|r| r[2..].to_vec()).collect();
    t.push_rows(&state, &state_rows)?;
    Ok(t)
}

/// The conversion of an SI scale ([`crate::engineering::units::SiScale`]: a scenario's, or the
/// paper model's units layer's) as a run's report and tables take it
/// ([`crate::analysis::simulate::SiInput::convert`]): `t = tau / omega`, `y = y_s x` in mm,
/// `y' = y_s omega x'`, `y'' = g x''` (and `100 x''` % of `g`), `F = M g p`, `F_k = m_k g f_k`.
pub fn si_convert(scale: &SiScale) -> impl Fn(SiQuantity, f64) -> f64 + '_ {
    move |q, v| match q {
        SiQuantity::Time => scale.seconds(v),
        SiQuantity::Displacement => scale.millimetres(v),
        SiQuantity::Velocity => scale.metres_per_second(v),
        SiQuantity::Acceleration => scale.acceleration(v),
        SiQuantity::PercentG => scale.percent_g(v),
        SiQuantity::StructureForce => scale.structure_newtons(v),
        SiQuantity::PersonForce(k) => scale.person_newtons(k, v),
    }
}
