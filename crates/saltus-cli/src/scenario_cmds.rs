//! `saltus simulate` on the coupled model: a crowd on a structure that responds, from a scenario
//! file (`--scenario FILE`, docs/scenario.md) or from the one-group flags.
//!
//! # Sample columns (`--out FILE.csv`)
//! Non-dimensional (the default), one row per dense sample:
//!
//! | column | meaning |
//! |---|---|
//! | `tau`, `cycles` | time `tau = omega t`, and forcing periods since the start `(tau - tau0) / T` |
//! | `z`, `zdot` (one group) or `z1`, `z1dot`, `z2`, ... | each group's `z_k = u_k - phi_k w` and `z_k'` (units of `y_s`) |
//! | `w`, `wdot`, `wddot` | the structure's modal displacement and its derivatives |
//! | `crowd_force` | the crowd's force on the structure `sum mu_k phi_k f_k` (units of `M g`) |
//! | `f` or `f1`, `f2`, ... | each group's contact force `f_k` (body weights; 0 in flight) |
//! | `mode` | the groups in contact: bit `k - 1` set for group `k` |
//!
//! With `--si`: `t_s` (seconds), `cycles`, `z1_mm`, `z1dot_m_s`, ..., `w_mm`, `wdot_m_s`,
//! `wddot_m_s2`, `wddot_pct_g`, `crowd_force_n` (newtons on the structure), `f1_n`, ...
//! (newtons per person of the group), `mode` (see
//! [`saltus::engineering::units::si_header`]).
//!
//! # Event columns (`--events FILE.csv`)
//! `tau`, `cycles`, `group` (from 1), `kind` (`take-off` or `touch-down`), then the state's
//! columns as above; with `--si`, `t_s` for `tau` and the state in SI.

use crate::cli::SimulateArgs;
use crate::output::CANCEL;
use crate::output::{Format, check_distinct, check_target};
use anyhow::{Result, bail};
use clap::Args;
use saltus::analysis::simulate::{HybridRun, HybridSummary};
use saltus::engineering::scenario::{OneGroup, Scenario};
use saltus::table::run_metadata;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// The flags that select the coupled model (clap ids).
pub const COUPLED_FLAGS: [&str; 10] = [
    "scenario",
    "person_damping",
    "mass_kg",
    "people",
    "structure_hz",
    "structure_damping",
    "modal_mass_kg",
    "rate_hz",
    "actuator_bw",
    "shaker_n",
];

/// `simulate`'s flags for the coupled model.
#[derive(Debug, Args)]
pub struct CoupledArgs {
    /// Simulate the crowd on the structure of a scenario file (TOML, SI units; docs/scenario.md).
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = [
            "person_damping", "mass_kg", "people", "structure_hz", "structure_damping",
            "modal_mass_kg", "rate_hz", "actuator_bw", "shaker_n", "person_hz", "mass",
        ]
    )]
    pub scenario: Option<PathBuf>,
    /// One group on a structure: the person's leg damping ratio [default: 0.1].
    #[arg(long)]
    pub person_damping: Option<f64>,
    /// Mass of one person, kg [default: 80]: one group's on a structure, or the units layer's
    /// of the paper's model (with --eta).
    #[arg(long)]
    pub mass_kg: Option<f64>,
    /// One group: number of people [default: 100].
    #[arg(long)]
    pub people: Option<u32>,
    /// One group: the structure's natural frequency, Hz [default: 4].
    #[arg(long)]
    pub structure_hz: Option<f64>,
    /// One group: the structure's damping ratio [default: 0.02].
    #[arg(long)]
    pub structure_damping: Option<f64>,
    /// One group: the structure's modal mass, kg [default: 20000].
    #[arg(long)]
    pub modal_mass_kg: Option<f64>,
    /// One group: the jumping rate (base frequency of all forcing), Hz [default: 2].
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// One group: first-harmonic actuator amplitude, body weights (0: passive) [default: 1].
    #[arg(long)]
    pub actuator_bw: Option<f64>,
    /// One group: first-harmonic shaker amplitude on the structure, N [default: 0].
    #[arg(long)]
    pub shaker_n: Option<f64>,
}

impl CoupledArgs {
    /// Whether the coupled model was asked for, given the paper's `--eta`: `--mass-kg` is also
    /// the units layer's mass of the paper's model (as `--person-hz` is its frequency), so with
    /// `--eta` and no other one-group flag it asks for the paper's model.
    pub fn requested(&self, eta: Option<f64>) -> bool {
        self.scenario.is_some()
            || self.one_group_requested()
            || (self.mass_kg.is_some() && eta.is_none())
    }

    fn one_group_requested(&self) -> bool {
        self.person_damping.is_some()
            || self.people.is_some()
            || self.structure_hz.is_some()
            || self.structure_damping.is_some()
            || self.modal_mass_kg.is_some()
            || self.rate_hz.is_some()
            || self.actuator_bw.is_some()
            || self.shaker_n.is_some()
    }

    /// The one-group scenario: the flags given over [`OneGroup::default`], with `--person-hz`
    /// and the mass `mass_kg` ([`crate::cli::SimulateArgs::mass_kg`]).
    fn one_group(&self, person_hz: f64, mass_kg: f64) -> OneGroup {
        let d = OneGroup::default();
        OneGroup {
            person_hz,
            person_damping: self.person_damping.unwrap_or(d.person_damping),
            mass_kg,
            people: self.people.unwrap_or(d.people),
            structure_hz: self.structure_hz.unwrap_or(d.structure_hz),
            structure_damping: self.structure_damping.unwrap_or(d.structure_damping),
            modal_mass_kg: self.modal_mass_kg.unwrap_or(d.modal_mass_kg),
            rate_hz: self.rate_hz.unwrap_or(d.rate_hz),
            actuator_bw: self.actuator_bw.unwrap_or(d.actuator_bw),
            shaker_n: self.shaker_n.unwrap_or(d.shaker_n),
        }
    }
}

/// The one-group flags of the analysis commands: the coupled model of one group on a structure,
/// without a scenario file (the defaults of [`OneGroup`] where a flag is not given).
#[derive(Debug, Args)]
#[group(id = "one_group", multiple = true)]
pub struct OneGroupArgs {
    /// One group on a structure: the person's natural frequency, Hz [default: 3].
    #[arg(long, conflicts_with = "scenario")]
    pub person_hz: Option<f64>,
    /// One group: the person's leg damping ratio [default: 0.1].
    #[arg(long, conflicts_with = "scenario")]
    pub person_damping: Option<f64>,
    /// One group: mass of one person, kg [default: 80].
    #[arg(long, conflicts_with = "scenario")]
    pub mass_kg: Option<f64>,
    /// One group: number of people [default: 100].
    #[arg(long, conflicts_with = "scenario")]
    pub people: Option<u32>,
    /// One group: the structure's natural frequency, Hz [default: 4].
    #[arg(long, conflicts_with = "scenario")]
    pub structure_hz: Option<f64>,
    /// One group: the structure's damping ratio [default: 0.02].
    #[arg(long, conflicts_with = "scenario")]
    pub structure_damping: Option<f64>,
    /// One group: the structure's modal mass, kg [default: 20000].
    #[arg(long, conflicts_with = "scenario")]
    pub modal_mass_kg: Option<f64>,
    /// One group: the jumping rate (base frequency of all forcing), Hz [default: 2].
    #[arg(long, conflicts_with = "scenario")]
    pub rate_hz: Option<f64>,
    /// One group: first-harmonic actuator amplitude, body weights (0: passive) [default: 1].
    #[arg(long, conflicts_with = "scenario")]
    pub actuator_bw: Option<f64>,
    /// One group: first-harmonic shaker amplitude on the structure, N [default: 0].
    #[arg(long, conflicts_with = "scenario")]
    pub shaker_n: Option<f64>,
}

impl OneGroupArgs {
    /// Whether any one-group flag was given.
    pub fn requested(&self) -> bool {
        self.person_hz.is_some()
            || self.person_damping.is_some()
            || self.mass_kg.is_some()
            || self.people.is_some()
            || self.structure_hz.is_some()
            || self.structure_damping.is_some()
            || self.modal_mass_kg.is_some()
            || self.rate_hz.is_some()
            || self.actuator_bw.is_some()
            || self.shaker_n.is_some()
    }

    /// The one-group scenario these flags describe.
    pub fn scenario(&self) -> Result<Scenario> {
        let d = OneGroup::default();
        Ok(Scenario::one_group(&OneGroup {
            person_hz: self.person_hz.unwrap_or(d.person_hz),
            person_damping: self.person_damping.unwrap_or(d.person_damping),
            mass_kg: self.mass_kg.unwrap_or(d.mass_kg),
            people: self.people.unwrap_or(d.people),
            structure_hz: self.structure_hz.unwrap_or(d.structure_hz),
            structure_damping: self.structure_damping.unwrap_or(d.structure_damping),
            modal_mass_kg: self.modal_mass_kg.unwrap_or(d.modal_mass_kg),
            rate_hz: self.rate_hz.unwrap_or(d.rate_hz),
            actuator_bw: self.actuator_bw.unwrap_or(d.actuator_bw),
            shaker_n: self.shaker_n.unwrap_or(d.shaker_n),
        })?)
    }
}

/// `simulate` on the coupled model.
pub fn simulate_coupled(a: &SimulateArgs) -> Result<()> {
    if a.model.eta.is_some() || a.z0.is_some() {
        bail!(
            "--eta, --z0 and --zdot0 belong to the paper's model (a prescribed floor); the coupled \
             model starts from the scenario's [initial] state"
        );
    }
    // Outputs are checked before any work.
    let out = match &a.out {
        Some(p) => Some((
            p.clone(),
            check_target(p, &[Format::Csv, Format::Json, Format::Parquet])?,
        )),
        None => None,
    };
    let events = crate::output::check_table(a.events.as_deref())?;
    check_distinct(&[
        ("--out", a.out.as_deref()),
        ("--events", a.events.as_deref()),
    ])?;
    let sc = warned(match &a.coupled.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::one_group(&a.coupled.one_group(a.person_hz, a.mass_kg()))?,
    });
    let mut config = sc.run.config();
    if let Some(t) = a.transient {
        config.transient = t;
    }
    if let Some(p) = a.periods {
        config.periods = p;
    }
    if let Some(s) = a.samples_per_period() {
        config.samples_per_period = s;
    }
    // The engine that solves it (one mode and at most 16 groups: the one-mode engine; else, or
    // where that cannot decompose a contact set, the crowd engine).
    let (r, notice) = sc.simulate(&config, &CANCEL)?;
    if let Some(n) = notice {
        eprintln!("saltus: warning: {n}");
    }
    let si = a.si.then_some(&sc.si);
    // Both outputs written in full, then both put in place.
    let mut outputs = Vec::new();
    if let Some((path, format)) = &out {
        outputs.push(match format {
            Format::Json => crate::output::stage(path, |w| write_json(w, &sc, &r))?,
            _ => crate::output::stage_table(
                path,
                *format,
                &saltus::engineering::units::samples_table(&r, si, run_metadata("samples", &sc))?,
            )?,
        });
    }
    if let Some((path, format)) = events {
        outputs.push(crate::output::stage_table(
            path,
            format,
            &saltus::engineering::units::events_table(&r, si, run_metadata("events", &sc))?,
        )?);
    }
    crate::output::commit_all(outputs)?;
    let stdout = std::io::stdout();
    let mut o = stdout.lock();
    if a.json {
        serde_json::to_writer(&mut o, &summary_json(&sc, &r))?;
        writeln!(o)?;
    } else {
        write!(o, "{}", sc.describe())?;
        write_text_summary(&mut o, &sc, &r)?;
    }
    o.flush()?;
    Ok(())
}

fn write_json(w: &mut dyn Write, sc: &Scenario, r: &HybridRun) -> Result<()> {
    #[derive(Serialize)]
    struct Whole<'a> {
        scenario: &'a Scenario,
        run: &'a HybridRun,
        si: SiSummary,
    }
    serde_json::to_writer(
        &mut *w,
        &Whole {
            scenario: sc,
            run: r,
            si: si_summary(sc, &r.summary),
        },
    )?;
    writeln!(w)?;
    Ok(())
}

/// A group's summary in SI units.
#[derive(Serialize)]
struct SiGroupSummary {
    /// The most compressive contact force per person, `f_min_n = m_k g f_min`, N (negative).
    f_min_n: f64,
    /// `max z_k`, mm.
    z_max_mm: f64,
    /// `min z_k`, mm.
    z_min_mm: f64,
}

/// The structure's summary in SI units.
#[derive(Serialize)]
struct SiStructureSummary {
    w_absmax_mm: f64,
    wddot_absmax_m_s2: f64,
    wddot_absmax_pct_g: f64,
}

/// A point's response in SI units (several modes).
#[derive(Serialize)]
struct SiPointSummary {
    name: String,
    disp_absmax_mm: f64,
    acc_absmax_m_s2: f64,
    acc_absmax_pct_g: f64,
}

#[derive(Serialize)]
struct SiSummary {
    period_s: f64,
    groups: Vec<SiGroupSummary>,
    structure: Option<SiStructureSummary>,
    /// Each mode's, with several modes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    modes: Vec<SiStructureSummary>,
    /// Each point's, with several modes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    points: Vec<SiPointSummary>,
}

fn si_summary(sc: &Scenario, s: &HybridSummary) -> SiSummary {
    let si = &sc.si;
    SiSummary {
        period_s: si.seconds(sc.params.period()),
        groups: s
            .groups
            .iter()
            .enumerate()
            .map(|(k, g)| SiGroupSummary {
                f_min_n: si.person_newtons(k, g.f_min),
                z_max_mm: si.millimetres(g.z_max),
                z_min_mm: si.millimetres(g.z_min),
            })
            .collect(),
        structure: s.structure.map(|st| SiStructureSummary {
            w_absmax_mm: si.millimetres(st.w_max_abs),
            wddot_absmax_m_s2: si.acceleration(st.wddot_max_abs),
            wddot_absmax_pct_g: si.percent_g(st.wddot_max_abs),
        }),
        modes: s
            .modes
            .iter()
            .map(|st| SiStructureSummary {
                w_absmax_mm: si.millimetres(st.w_max_abs),
                wddot_absmax_m_s2: si.acceleration(st.wddot_max_abs),
                wddot_absmax_pct_g: si.percent_g(st.wddot_max_abs),
            })
            .collect(),
        points: s
            .points
            .iter()
            .zip(sc.modes.iter().flat_map(|m| &m.points))
            .map(|(p, pt)| SiPointSummary {
                name: pt.name.clone(),
                disp_absmax_mm: si.millimetres(p.disp_max_abs),
                acc_absmax_m_s2: si.acceleration(p.acc_max_abs),
                acc_absmax_pct_g: si.percent_g(p.acc_max_abs),
            })
            .collect(),
    }
}

/// The `--json` summary on stdout.
#[derive(Serialize)]
struct SummaryJson<'a> {
    scenario: &'a str,
    title: Option<&'a str>,
    model: &'a str,
    transient: u64,
    periods: u64,
    samples_per_period: u32,
    state_names: &'a [String],
    summary: &'a HybridSummary,
    si: SiSummary,
    x_end: Option<&'a [f64]>,
}

fn summary_json<'a>(sc: &'a Scenario, r: &'a HybridRun) -> SummaryJson<'a> {
    SummaryJson {
        scenario: &sc.file,
        title: sc.input.title.as_deref(),
        model: &r.model,
        transient: r.config.transient,
        periods: r.config.periods,
        samples_per_period: r.config.samples_per_period,
        summary: &r.summary,
        state_names: &r.state_names,
        si: si_summary(sc, &r.summary),
        x_end: r.poincare.last().map(|p| p.as_slice()),
    }
}

fn write_text_summary(w: &mut dyn Write, sc: &Scenario, r: &HybridRun) -> Result<()> {
    let s = &r.summary;
    let si = &sc.si;
    let regime = match s.regime.as_str() {
        "bobbing" => "bobbing (nobody leaves the floor)".to_string(),
        "airborne" => "airborne (nobody touches the floor)".to_string(),
        "long-period" => "long-period (no period <= 64 within the tolerance)".to_string(),
        p => format!("{p} (period-{} motion)", s.period),
    };
    if r.periodic {
        writeln!(
            w,
            "{} periods kept after a transient of {} (T = {:.4} s)",
            r.config.periods,
            r.config.transient,
            si.seconds(r.period)
        )?;
    } else {
        writeln!(
            w,
            "no common period of the forcing: {} windows of 2 pi in tau ({:.4} s) kept after {}",
            r.config.periods,
            si.seconds(r.period),
            r.config.transient
        )?;
    }
    writeln!(w, "regime:          {regime}")?;
    writeln!(w, "events/period:   {:.3}", s.events_per_period)?;
    for (k, g) in s.groups.iter().enumerate() {
        let name = match sc.input.groups.get(k).and_then(|g| g.name.as_deref()) {
            Some(n) => format!("group {} ({n})", k + 1),
            None => format!("group {}", k + 1),
        };
        writeln!(
            w,
            "{name}: flight fraction {:.4}, take-offs/period {:.3}",
            g.flight_fraction, g.take_offs_per_period
        )?;
        writeln!(
            w,
            "  f_min {:.6} body weights = {:.1} N per person (limit {}: {})",
            g.f_min,
            si.person_newtons(k, g.f_min),
            g.admissible.f_limit,
            if g.admissible.force_ok {
                "ok"
            } else {
                "exceeded"
            }
        )?;
        writeln!(
            w,
            "  z range [{:.6}, {:.6}] = [{:.2}, {:.2}] mm (limit {}: {})",
            g.z_min,
            g.z_max,
            si.millimetres(g.z_min),
            si.millimetres(g.z_max),
            g.admissible.z_limit,
            if g.admissible.compression_ok {
                "ok"
            } else {
                "exceeded"
            }
        )?;
    }
    if let Some(st) = &s.structure {
        writeln!(
            w,
            "structure: max |w| = {:.6} = {:.3} mm, max |w''| = {:.6} = {:.4} m/s^2 ({:.3} %g)",
            st.w_max_abs,
            si.millimetres(st.w_max_abs),
            st.wddot_max_abs,
            si.acceleration(st.wddot_max_abs),
            si.percent_g(st.wddot_max_abs)
        )?;
    }
    for (j, st) in s.modes.iter().enumerate() {
        writeln!(
            w,
            "mode {}: max |w_{}| = {:.6} = {:.3} mm, max |w_{}''| = {:.6} = {:.4} m/s^2 ({:.3} %g)",
            j + 1,
            j + 1,
            st.w_max_abs,
            si.millimetres(st.w_max_abs),
            j + 1,
            st.wddot_max_abs,
            si.acceleration(st.wddot_max_abs),
            si.percent_g(st.wddot_max_abs)
        )?;
    }
    for (p, pt) in s.points.iter().zip(sc.modes.iter().flat_map(|m| &m.points)) {
        writeln!(
            w,
            "point {}: max |sum psi_j w_j| = {:.3} mm, max |sum psi_j w_j''| = {:.4} m/s^2 ({:.3} %g)",
            pt.name,
            si.millimetres(p.disp_max_abs),
            si.acceleration(p.acc_max_abs),
            si.percent_g(p.acc_max_abs)
        )?;
    }
    writeln!(
        w,
        "admissible:      {}",
        if s.admissible { "yes" } else { "no" }
    )?;
    Ok(())
}

/// `sc`, after printing on stderr each of its values outside the literature's typical ranges
/// ([`Scenario::warnings`]): valid input, but often a slip of units.
pub fn warned(sc: Scenario) -> Scenario {
    for w in sc.warnings() {
        eprintln!("saltus: warning: {w}");
    }
    sc
}
