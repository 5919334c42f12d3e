//! The assessment of a scenario of several structural modes (or of a crowd on the crowd
//! engine) along a parameter: `saltus assess --sweep` and Python's `assess_sweep` where the
//! scenario has `[[structure.modes]]`.
//!
//! Each value is the scenario with one parameter changed and everything else as loaded (as in
//! the one-mode sweep, [`crate::engineering::assess::sweep`]: a `jump = {...}` target is
//! calibrated once, at the scenario's rate, and every value starts from the scenario's initial
//! state), assessed by [`crate::engineering::modes::assess`]; the values
//! run in parallel and each row keeps what the one-mode sweep's keeps, per response point: the
//! vibration at each point, each group's DLFs and drop-out, the regime and every check.
//!
//! The parameters a crowd on several modes takes: the jumping rate (`jump_hz`, `rate_hz`, Hz,
//! or the model's `omega`), every group's leg (`r`, `gamma`) and actuator amplitude
//! (`actuator_<n>`, body weights), for all groups or one (`groups[k].r`, ...). A parameter of
//! the structure (`structure_hz`, `beta`, `zeta`, `mu`, `phi`, `shaker_<n>`) names no single
//! mode of several and is refused in one line.

use crate::engine::watch::Watch;
use crate::engineering::assess::{
    AssessOptions, Limit, Vibration, column_name, fails_text, list, sweep_notes, value_warnings,
};
use crate::engineering::modes::ModalAssessment;
use crate::engineering::scenario::Scenario;
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;

/// The names of the parameters of a group that a sweep of several modes may set (for every
/// group, or one with `groups[k].`), besides `actuator_<n>`.
const GROUP_FIELDS: [&str; 2] = ["r", "gamma"];

/// `modes[j].natural_hz` or `modes[j].damping_ratio`: `j` (from 1, unchecked) and the field.
fn mode_field(name: &str) -> Option<(usize, &str)> {
    let (j, field) = name.strip_prefix("modes[")?.split_once("].")?;
    let j = j.parse::<usize>().ok()?;
    ["natural_hz", "damping_ratio"]
        .contains(&field)
        .then_some((j, field))
}

/// The scenario `sc` of the crowd engine with the parameter `name` set to `value` (in the
/// units asked: Hz for `jump_hz`/`rate_hz` and `modes[j].natural_hz`), and the model parameter
/// set with its non-dimensional value (`modes[j].beta = f_j / f_1`, `modes[j].zeta`). Every
/// group's rate keeps its ratio to the scenario's (the forcing of `crowd_system` is `omega`
/// times each group's ratio, unchanged).
pub fn scenario_at(sc: &Scenario, name: &str, value: f64) -> Result<(String, f64, Scenario)> {
    if !value.is_finite() {
        return Err(Error::InvalidKey {
            key: name.into(),
            value,
            requirement: "a parameter's value must be a finite number".into(),
        });
    }
    let f1 = sc.si.reference_hz();
    // One mode on the crowd engine (`engine = "crowd"`, or a fall-back): the one-mode names of
    // the structure are its mode's (`beta` and `zeta` non-dimensional).
    let one_mode = sc.mode_count() == 1;
    let (name, value) = match name {
        "structure_hz" if one_mode => ("modes[1].natural_hz", value),
        "beta" if one_mode => ("modes[1].natural_hz", value * f1),
        "structure_damping" | "zeta" if one_mode => ("modes[1].damping_ratio", value),
        _ => (name, value),
    };
    // A mode's natural frequency (Hz, `beta_j = f_j / f_1`) or damping ratio: the mode of the
    // structure changed, everything else as the file gives it (the initial state too, as a
    // one-mode sweep of `structure_hz` keeps it).
    if let Some((j, field)) = mode_field(name)
        && let Some(ms) = &sc.modes
    {
        let m = ms.mode_count();
        let bad = |requirement: String| Error::InvalidKey {
            key: name.into(),
            value,
            requirement,
        };
        if j == 0 || j > m {
            return Err(bad(format!("the scenario has modes 1..={m}")));
        }
        let mut out = sc.clone();
        let mode = &mut out.modes.as_mut().expect("several modes").modes[j - 1];
        let (model_name, x) = match field {
            "natural_hz" => {
                if value <= 0.0 {
                    return Err(bad("a natural frequency must be > 0".into()));
                }
                mode.natural_hz = value;
                mode.beta = value / f1;
                (format!("modes[{j}].beta"), mode.beta)
            }
            _ => {
                if value < 0.0 {
                    return Err(bad("a damping ratio must be >= 0".into()));
                }
                mode.damping_ratio = value;
                (format!("modes[{j}].zeta"), value)
            }
        };
        if j == 1 {
            // Mode 1 is also the one `params` and the SI inputs hold (Scenario::params).
            let m1 = &out.modes.as_ref().expect("several modes").modes[0];
            let (beta, zeta, hz) = (m1.beta, m1.damping_ratio, m1.natural_hz);
            out.params.structure.beta = beta;
            out.params.structure.zeta = zeta;
            out.input.structure_hz = hz;
            out.input.structure_damping = zeta;
        }
        out.crowd_system()
            .validate()
            .map_err(|e| bad(e.to_string()))?;
        return Ok((model_name, x, out));
    }
    let (model_name, x) = match name {
        "jump_hz" | "rate_hz" => ("omega".to_string(), value / f1),
        _ => (name.to_string(), value),
    };
    // The model's own reading of `groups[k].field` and `actuator_<n>`.
    use crate::models::jumper_structure::{harmonic_name, set_parameter, split_name};
    let field = split_name(&model_name).1;
    let allowed = model_name == "omega"
        || GROUP_FIELDS.contains(&field)
        || harmonic_name(field, "actuator").is_some();
    let mut out = sc.clone();
    if !allowed || !set_parameter(&mut out.params, &model_name, x) {
        return Err(Error::Scenario {
            file: sc.file.clone(),
            message: format!(
                "an assessment sweep of a crowd on the crowd engine ({} structural mode(s), {} group(s)) takes jump_hz, rate_hz, omega, r, gamma, actuator_<n>, groups[k].r, groups[k].gamma, groups[k].actuator_<n> (k = 1..{}) or a mode's modes[j].natural_hz, modes[j].damping_ratio (with one mode also structure_hz, structure_damping, beta, zeta), not \"{name}\"",
                sc.mode_count(),
                sc.params.groups.len(),
                sc.params.groups.len()
            ),
        });
    }
    out.crowd_system()
        .validate()
        .map_err(|e| Error::InvalidKey {
            key: name.into(),
            value,
            requirement: e.to_string(),
        })?;
    Ok((model_name, x, out))
}

/// One value of a sweep of several modes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalSweepRow {
    /// The value, in the units asked.
    #[serde(rename = "si_value")]
    pub value: f64,
    /// Its model parameter's non-dimensional value.
    #[serde(rename = "value")]
    pub model_value: f64,
    /// The base rate there, Hz (`omega f_1`).
    pub rate_hz: f64,
    /// Each response point's vibration (in the order of [`ModalSweep::points`]).
    pub points: Vec<Vibration>,
    /// Each group's DLFs on the structure (`None` without a common period).
    pub dlfs: Vec<Option<Vec<f64>>>,
    /// Each group's drop-out ratios (`None` without a common period).
    pub drop_out: Vec<Option<Vec<f64>>>,
    /// `bobbing`, `P<n>`, `long-period` or `airborne`.
    pub regime: String,
    /// Periodicity of the window's Poincare points.
    pub period: usize,
    /// Every group admissible.
    pub admissible: bool,
    /// Pass/fail of each check, in the order of [`ModalSweep::checks`].
    pub pass: Vec<bool>,
    /// This value's warnings beyond the scenario's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// A check of every row of a [`ModalSweep`]: a limit's key, at a response point or (none) the
/// structure's or the crowd's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepCheck {
    /// The limit's key.
    pub key: String,
    /// The response point's name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<String>,
    /// The response point's index (from 0) in [`ModalSweep::points`].
    #[serde(skip)]
    pub point_index: Option<usize>,
}

impl SweepCheck {
    /// Its table column: `pass<i>_<key>` at response point `i` (from 1), else `pass_<key>`.
    pub fn column(&self) -> String {
        match self.point_index {
            Some(i) => format!("pass{}_{}", i + 1, self.key),
            None => format!("pass_{}", self.key),
        }
    }

    /// `key@point`, or `key`.
    pub fn label(&self) -> String {
        match &self.point {
            Some(p) => format!("{}@{p}", self.key),
            None => self.key.clone(),
        }
    }
}

/// An assessment sweep of a scenario of several modes ([`sweep`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalSweep {
    /// The parameter asked (`rate_hz` for `jump_hz`).
    #[serde(rename = "si_param")]
    pub parameter: String,
    /// The model parameter set.
    #[serde(rename = "param")]
    pub model_parameter: String,
    /// The limits checked.
    pub limits: Vec<Limit>,
    /// The response points' names.
    #[serde(rename = "point_names")]
    pub points: Vec<String>,
    /// The groups' names.
    #[serde(rename = "group_names")]
    pub groups: Vec<String>,
    /// The checks of every row, in the assessment's order.
    pub checks: Vec<SweepCheck>,
    /// The rows, in the order of the values.
    #[serde(rename = "points")]
    pub rows: Vec<ModalSweepRow>,
    /// For a sweep of the rate: `(n, mode, f)` where harmonic `n = 1..4` of the rate meets the
    /// occupied mode holding structural mode `mode` (1-based), `f = f_occupied / n`, Hz.
    pub resonances: Vec<(u32, usize, f64)>,
    /// Each distinct warning of the rows, once, with the values where it holds.
    pub warnings: Vec<String>,
}

/// Assesses `sc` (several modes, or a crowd on the crowd engine: [`Scenario::modes`] set) at
/// each of `values` of the parameter `name` ([`scenario_at`]), in parallel; `watch` ticks once
/// per finished value and is checked as [`crate::engineering::modes::assess`] checks it. Every
/// value is checked before any is assessed (the first bad one is the error).
pub fn sweep(
    sc: &Scenario,
    name: &str,
    values: &[f64],
    opts: &AssessOptions,
    watch: &dyn Watch,
) -> Result<ModalSweep> {
    crate::engineering::assess::check_sweep(opts, values)?;
    let mut model_parameter = String::new();
    for &v in values {
        model_parameter = scenario_at(sc, name, v)?.0;
    }
    let f1 = sc.si.reference_hz();
    // Each value's assessment (its time histories among it) is dropped as soon as its row is
    // taken, so that memory does not grow with the number of values; the first value's is
    // kept whole for what every row shares (the points, groups, checks and modes).
    let assessed = values
        .par_iter()
        .enumerate()
        .map(|(i, &v)| {
            watch.check()?;
            let (_, x, at) = scenario_at(sc, name, v)?;
            let mut a = crate::engineering::modes::assess(&at, opts, watch)?;
            watch.tick();
            let rate_hz = at.params.omega * f1;
            let r = row(sc, name, v, x, rate_hz, &a);
            a.histories = Default::default();
            Ok((r, (i == 0).then_some(a)))
        })
        .collect::<Result<Vec<_>>>()?;
    let (rows, firsts): (Vec<ModalSweepRow>, Vec<Option<ModalAssessment>>) =
        assessed.into_iter().unzip();
    let first = firsts
        .into_iter()
        .flatten()
        .next()
        .expect("the first value's assessment is kept");
    let resonances = if name == "jump_hz" || name == "rate_hz" || name == "omega" {
        let m = &first.modes;
        m.structure_modes
            .iter()
            .enumerate()
            .flat_map(|(j, &o)| {
                let f = m.occupied.get(o).map_or(f64::NAN, |s| s.natural_hz);
                (1..=4u32).map(move |n| (n, j + 1, f / f64::from(n)))
            })
            .filter(|r| r.2.is_finite())
            .collect()
    } else {
        Vec::new()
    };
    Ok(ModalSweep {
        parameter: column_name(name).to_string(),
        model_parameter,
        limits: opts.limits.clone(),
        points: first.points.iter().map(|p| p.name.clone()).collect(),
        groups: first.groups.iter().map(|g| g.name.clone()).collect(),
        checks: first
            .checks
            .iter()
            .map(|c| SweepCheck {
                key: c.check.limit.key.clone(),
                point: c.point.clone(),
                point_index: c
                    .point
                    .as_ref()
                    .and_then(|p| first.points.iter().position(|q| q.name == *p)),
            })
            .collect(),
        warnings: distinct_warnings(name, &rows),
        rows,
        resonances,
    })
}

/// The row of value `v` (model value `x`) from its assessment `a`.
fn row(
    sc: &Scenario,
    name: &str,
    v: f64,
    x: f64,
    rate_hz: f64,
    a: &ModalAssessment,
) -> ModalSweepRow {
    let base = sc.warnings();
    let mut warnings = value_warnings(sc, name, v);
    for w in &a.warnings {
        if !base.contains(w) && !warnings.contains(w) {
            warnings.push(w.clone());
        }
    }
    ModalSweepRow {
        value: v,
        model_value: x,
        rate_hz,
        points: a.points.iter().map(|p| p.vibration).collect(),
        dlfs: a.groups.iter().map(|g| g.dlfs.clone()).collect(),
        drop_out: a.groups.iter().map(|g| g.drop_out.clone()).collect(),
        regime: a.regime.clone(),
        period: a.period,
        admissible: a.admissible,
        pass: a.checks.iter().map(|c| c.check.pass).collect(),
        warnings,
    }
}

/// Each distinct warning of `rows`, once, with the values of `name` where it holds.
fn distinct_warnings(name: &str, rows: &[ModalSweepRow]) -> Vec<String> {
    crate::engineering::assess::distinct_warnings(
        name,
        rows.iter().map(|r| (r.value, r.warnings.as_slice())),
    )
}

impl ModalSweep {
    /// The sweep as a table, one row per value (docs/conventions.md): the asked parameter's
    /// column, the model parameter's (when another), `rate_hz` (unless asked), each point
    /// `i`'s (1-based, in the order of `point_names`) `acc<i>_absmax_m_s2`,
    /// `acc<i>_absmax_pct_g`, `acc<i>_wb_rms1s_max_m_s2`, `acc<i>_wb_vdv_m_s1_75` and
    /// `disp<i>_absmax_mm`, `regime`, `period`, `admissible`, each group's `group<k>_dlf<n>`
    /// and `group<k>_drop_out<n>` (missing where the rigid DLF is 0 or without a common
    /// period) and each check's [`SweepCheck::column`] (`pass<i>_<key>` at point `i`,
    /// `pass_<key>` for the structure's and the crowd's).
    pub fn table(&self) -> Result<crate::table::Table> {
        let rows = &self.rows;
        let meta = crate::table::run_metadata(
            "assess_sweep",
            &serde_json::json!({
                "param": self.parameter,
                "limits": self.limits,
                "point_names": self.points,
                "group_names": self.groups,
            }),
        );
        let col = |f: &dyn Fn(&ModalSweepRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
        let mut t = crate::table::Table::new(meta).with(&self.parameter, col(&|r| r.value))?;
        if self.model_parameter != self.parameter {
            t.push(&self.model_parameter, col(&|r| r.model_value))?;
        }
        if self.parameter != "rate_hz" {
            t.push("rate_hz", col(&|r| r.rate_hz))?;
        }
        for i in 0..self.points.len() {
            let vib = |f: &dyn Fn(&Vibration) -> f64| col(&|r| f(&r.points[i]));
            let p = i + 1;
            t.push(
                &format!("acc{p}_absmax_m_s2"),
                vib(&|v| v.peak_acceleration),
            )?;
            t.push(
                &format!("acc{p}_absmax_pct_g"),
                vib(&|v| v.peak_acceleration_percent_g),
            )?;
            t.push(&format!("acc{p}_wb_rms1s_max_m_s2"), vib(&|v| v.max_rms_wb))?;
            t.push(&format!("acc{p}_wb_vdv_m_s1_75"), vib(&|v| v.vdv_wb))?;
            t.push(
                &format!("disp{p}_absmax_mm"),
                vib(&|v| v.peak_displacement_mm),
            )?;
        }
        let mut regime = crate::table::Labels::default();
        for r in rows {
            regime.push(&r.regime);
        }
        t.push("regime", regime)?;
        t.push(
            "period",
            rows.iter().map(|r| r.period as u64).collect::<Vec<u64>>(),
        )?;
        t.push(
            "admissible",
            rows.iter().map(|r| r.admissible).collect::<Vec<bool>>(),
        )?;
        for k in 0..self.groups.len() {
            let harmonics = |f: &dyn Fn(&ModalSweepRow) -> &Option<Vec<f64>>| {
                rows.iter().map(|r| f(r).as_ref().map_or(0, Vec::len)).max()
            };
            let value = |f: &Option<Vec<f64>>, n: usize| {
                f.as_ref()
                    .and_then(|d| d.get(n).copied())
                    .filter(|x| !x.is_nan())
            };
            for n in 0..harmonics(&|r| &r.dlfs[k]).unwrap_or(0) {
                t.push(
                    &format!("group{}_dlf{}", k + 1, n + 1),
                    rows.iter()
                        .map(|r| value(&r.dlfs[k], n))
                        .collect::<Vec<Option<f64>>>(),
                )?;
            }
            for n in 0..harmonics(&|r| &r.drop_out[k]).unwrap_or(0) {
                t.push(
                    &format!("group{}_drop_out{}", k + 1, n + 1),
                    rows.iter()
                        .map(|r| value(&r.drop_out[k], n))
                        .collect::<Vec<Option<f64>>>(),
                )?;
            }
        }
        for (i, c) in self.checks.iter().enumerate() {
            t.push(
                &c.column(),
                rows.iter().map(|r| r.pass[i]).collect::<Vec<bool>>(),
            )?;
        }
        Ok(t)
    }

    /// The sweep's report as Markdown; `figure` is the file name of its figure, if drawn.
    pub fn markdown(&self, figure: Option<&str>) -> String {
        use std::fmt::Write as _;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "# Assessment sweep over `{}` ({} response points)\n",
            self.parameter,
            self.points.len()
        );
        for w in &self.warnings {
            let _ = writeln!(o, "> **Warning:** {w}.\n");
        }
        for (i, p) in self.points.iter().enumerate() {
            let worst = self
                .rows
                .iter()
                .max_by(|a, b| a.points[i].max_rms_wb.total_cmp(&b.points[i].max_rms_wb));
            if let Some(w) = worst {
                let _ = writeln!(
                    o,
                    "- point `{p}`: largest 1-s running RMS acceleration (Wb) {:.4} m/s² at {} = {} ({} regime)",
                    w.points[i].max_rms_wb, self.parameter, w.value, w.regime
                );
            }
        }
        let _ = writeln!(o);
        for (i, c) in self.checks.iter().enumerate() {
            let _ = writeln!(
                o,
                "- `{}`: {}",
                c.label(),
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
                .map(|(n, j, hz)| format!("{hz:.3} Hz (harmonic {n}, mode {j})"))
                .collect();
            let _ = writeln!(
                o,
                "\nThe rate's harmonics meet the occupied modes at {} (dashed in the figure).",
                r.join(", ")
            );
        }
        if let Some(f) = figure {
            let _ = writeln!(
                o,
                "\n![largest 1-s RMS acceleration at each point and DLFs against {}]({f})\n",
                self.parameter
            );
        }
        let heads: Vec<String> = self
            .points
            .iter()
            .map(|p| format!("{p}: max 1-s RMS Wb (m/s²)"))
            .collect();
        let _ = writeln!(
            o,
            "\n| {} | rate (Hz) | {} | group 1 DLFs | drop-out | regime |",
            self.parameter,
            heads.join(" | ")
        );
        let _ = writeln!(
            o,
            "|---:|---:|{}---|---|---|",
            "---:|".repeat(self.points.len())
        );
        let none = || "—".to_string();
        for r in &self.rows {
            let rms: Vec<String> = r
                .points
                .iter()
                .map(|v| format!("{:.4}", v.max_rms_wb))
                .collect();
            let _ = writeln!(
                o,
                "| {} | {:.4} | {} | {} | {} | {} |",
                r.value,
                r.rate_hz,
                rms.join(" | "),
                r.dlfs
                    .first()
                    .and_then(|d| d.as_ref())
                    .map_or_else(none, |d| list(d, 3)),
                r.drop_out
                    .first()
                    .and_then(|d| d.as_ref())
                    .map_or_else(none, |d| list(d, 3)),
                r.regime
            );
        }
        o
    }
}
