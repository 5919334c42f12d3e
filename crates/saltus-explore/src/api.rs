//! Every call into the `saltus` library, and nothing else: a request's fields (text, as the page
//! sends them) become library values, the library computes, and the result becomes JSON for the
//! page. The rest of the crate names no library type, so the refactoring of the library
//! (issue #21) touches this file alone.
//!
//! Numbers the page shows are sent twice: as JSON numbers for drawing, and in `shown`, as the
//! text serde_json writes for them (its shortest round-trip form), so the page shows the very
//! digits of the CLI's `--json`. Every computation here is the CLI's with the CLI's defaults
//! (named beside each), so the page and the command agree to the last bit.

use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::watch::Unwatched;
use saltus::engineering::assess::{AssessOptions, Assessment, ScenarioAssessment};
use saltus::engineering::modes::ModalAssessment;
use saltus::engineering::scenario::Scenario;
use saltus::models::jumper_floor::map::{Axis, Cell, MapConfig};
use saltus::models::jumper_floor::model::{Params, State, SweepParam};
use saltus::models::jumper_floor::run::Run;
use serde_json::{Value, json};
use std::path::Path;

/// Why a request failed: the library's (or the number parser's) one-line message, and the
/// page's field it concerns, where one is known.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The page's field (`eta`, `rate_hz`, ...), if the error names one.
    pub field: Option<String>,
    /// One line.
    pub message: String,
}

impl Failure {
    fn at(field: &str, message: impl Into<String>) -> Failure {
        Failure {
            field: Some(field.to_string()),
            message: message.into(),
        }
    }

    /// The JSON the page reads: `{"error": ..., "field": ...}`.
    pub fn to_json(&self) -> Value {
        json!({"error": self.message, "field": self.field})
    }
}

/// A library error, with the field it names: a parameter's name (`eta`), a key (`rate_hz`,
/// `groups[1].people`), or the first control whose key a scenario message quotes.
impl From<saltus::Error> for Failure {
    fn from(e: saltus::Error) -> Failure {
        let field = match &e {
            saltus::Error::InvalidParameter { name, .. } => Some(name.to_string()),
            saltus::Error::InvalidKey { key, .. } => Some(key.clone()),
            saltus::Error::Scenario { message, .. } => SCENARIO_KEYS
                .iter()
                .find(|(key, _)| message.contains(key))
                .map(|(_, field)| field.to_string()),
            _ => None,
        };
        Failure {
            field,
            message: e.to_string(),
        }
    }
}

/// The scenario file's keys that the page's controls set, and the controls' names.
const SCENARIO_KEYS: [(&str, &str); 4] = [
    ("structure.natural_hz", "structure_hz"),
    ("structure.damping_ratio", "structure_damping"),
    ("people", "people"),
    ("rate_hz", "rate_hz"),
];

/// Shortest round-trip text of `x`, exactly as the CLI's JSON writes it (`null` for NaN).
pub fn shown(x: f64) -> String {
    serde_json::to_string(&x).unwrap_or_else(|_| "null".into())
}

/// The text of field `name` of a request as a number: Rust's `f64` parser, as the CLI's flags
/// (clap) use, with the CLI's message.
pub fn number(req: &Value, name: &str) -> Result<f64, Failure> {
    let text = match req.get(name) {
        Some(Value::String(s)) => s.trim().to_string(),
        Some(Value::Number(n)) => n.to_string(),
        _ => return Err(Failure::at(name, format!("missing {name}"))),
    };
    text.parse::<f64>().map_err(|_| {
        Failure::at(
            name,
            format!("invalid value '{text}' for {name}: invalid float literal"),
        )
    })
}

/// A whole number field (a count).
pub fn count(req: &Value, name: &str) -> Result<usize, Failure> {
    let text = match req.get(name) {
        Some(Value::String(s)) => s.trim().to_string(),
        Some(Value::Number(n)) => n.to_string(),
        _ => return Err(Failure::at(name, format!("missing {name}"))),
    };
    text.parse::<usize>().map_err(|_| {
        Failure::at(
            name,
            format!("invalid value '{text}' for {name}: invalid digit found in string"),
        )
    })
}

// ---------------------------------------------------------------------------------------------
// The paper's model: one run.
// ---------------------------------------------------------------------------------------------

/// The paper's parameters `gamma`, `Omega`, `eta` of a request, validated by [`Params::new`].
fn params(req: &Value) -> Result<Params, Failure> {
    let gamma = number(req, "gamma")?;
    let omega = number(req, "omega")?;
    let eta = number(req, "eta")?;
    Ok(Params::new(gamma, omega, eta)?)
}

/// The CLI's `saltus simulate --gamma G --omega W --eta E` run: from rest (`z = -1, z' = 0` at
/// `tau = 0`), `RunConfig::default()` (200 transient periods, 100 kept, 64 samples a period).
fn run_of(p: Params) -> Result<Run, Failure> {
    Ok(saltus::models::jumper_floor::run::simulate(
        p,
        State::at_rest(0.0),
        &RunConfig::default(),
        &Unwatched,
    )?)
}

/// Periods of the Poincare section the page draws (after the run's 200 of transient).
pub const SECTION_PERIODS: u64 = 2000;

/// `saltus simulate ... --periods 2000 --samples 0`: the stroboscopic points `(z, z')` at
/// `tau = n T` of the attractor from rest.
fn section_of(p: Params) -> Result<Run, Failure> {
    let c = RunConfig::default();
    let config =
        RunConfig::poincare_only(c.transient, SECTION_PERIODS, c.admissibility, c.tolerance);
    Ok(saltus::models::jumper_floor::run::simulate(
        p,
        State::at_rest(0.0),
        &config,
        &Unwatched,
    )?)
}

/// Periods of the time series the page draws (the last of the kept ones).
pub const TIME_SERIES_PERIODS: u64 = 10;

/// Periods of the phase portrait the page draws (the last of the kept ones).
pub const PHASE_PERIODS: u64 = 50;

/// `simulate`: the run's summary (the fields of `saltus simulate --json`), its samples for the
/// time series and phase portrait ([`TIME_SERIES_PERIODS`], [`PHASE_PERIODS`]) and the Poincare
/// section. `lambda1` is [`lyapunov`], asked for after the figures are drawn.
pub fn simulate(req: &Value) -> Result<Value, Failure> {
    let p = params(req)?;
    let run = run_of(p)?;
    let s = &run.summary;
    let regime = saltus::models::jumper_floor::lyapunov::classify_run(&run);
    let grazing = saltus::models::jumper_floor::bobbing::grazing_eta(p.omega, p.gamma)?;
    let section = section_of(p)?;
    let poincare: Vec<[f64; 2]> = run.poincare.iter().map(|q| q.xy()).collect();
    let section_points: Vec<[f64; 2]> = section.poincare.iter().map(|q| q.xy()).collect();
    // The samples drawn: the last TIME_SERIES_PERIODS periods of z, f, u0 against tau / T,
    // and the last PHASE_PERIODS of (z, z').
    let per = run.config.samples_per_period as usize;
    let tail =
        |periods: u64| &run.samples[run.samples.len().saturating_sub(periods as usize * per)..];
    let col = |samples: &[saltus::models::jumper_floor::run::Sample],
               f: &dyn Fn(&saltus::models::jumper_floor::run::Sample) -> f64|
     -> Vec<f64> { samples.iter().map(f).collect() };
    let (ts, ph) = (tail(TIME_SERIES_PERIODS), tail(PHASE_PERIODS));
    // The CLI's `simulate --json` summary, field for field.
    let summary = json!({
        "params": p,
        "initial": run.initial,
        "transient": run.config.transient,
        "periods": run.config.periods,
        "poincare": poincare,
        "period": s.period,
        "regime": regime.label(),
        "events_per_period": s.events_per_period,
        "f_min": s.f_min,
        "f_max": s.f_max,
        "z_min": s.z_min,
        "z_max": s.z_max,
        "jump_height": s.jump_height,
        "contact_ratio": 1.0 - s.flight_fraction,
        "admissible": s.admissible,
        "grazing_eta": grazing,
    });
    let last = poincare.last().copied().unwrap_or([f64::NAN; 2]);
    Ok(json!({
        "summary": summary,
        "regime_description": regime.description(),
        "shown": {
            "period": s.period.to_string(),
            "regime": regime.label(),
            "events_per_period": shown(s.events_per_period),
            "f_min": shown(s.f_min),
            "z_max": shown(s.z_max),
            "contact_ratio": shown(1.0 - s.flight_fraction),
            "grazing_eta": shown(grazing),
            "poincare_z": shown(last[0]),
            "poincare_zdot": shown(last[1]),
            "admissible": s.admissible.ok.to_string(),
        },
        "timeseries": {
            "cycles": col(ts, &|x| x.cycles),
            "z": col(ts, &|x| x.z),
            "f": col(ts, &|x| x.f),
            "u0": col(ts, &|x| x.u0),
        },
        "phase": {"z": col(ph, &|x| x.z), "zdot": col(ph, &|x| x.zdot)},
        "section": section_points,
        "section_periods": SECTION_PERIODS,
    }))
}

/// `lambda1` per forcing period as `saltus lyapunov --gamma G --omega W --eta E` gives it (from
/// rest, 1000 transient periods, 10000 averaged): `{"shown": {"lambda1": ...}}`.
pub fn lyapunov(req: &Value) -> Result<Value, Failure> {
    let p = params(req)?;
    let e = saltus::models::jumper_floor::lyapunov::exponents(
        p,
        State::at_rest(0.0),
        &RunConfig {
            transient: 1000,
            periods: 10000,
            samples_per_period: 0,
            ..RunConfig::default()
        },
        &Unwatched,
    )?;
    let lambda1 = e.exponents_per_period[0];
    Ok(json!({"lambda1": lambda1, "shown": {"lambda1": shown(lambda1)}}))
}

// ---------------------------------------------------------------------------------------------
// The paper's model: the bifurcation diagram (a sweep of eta with the continued branches).
// ---------------------------------------------------------------------------------------------

/// A validated sweep request: the CLI's `saltus sweep --param eta --from A --to B --steps N
/// --gamma G --omega W` (direction up, transient 200, keep 100, default limits and tolerance)
/// and `saltus continue --param eta --from max(A, 0.1)... --to B` (period 1, the CLI's defaults).
pub struct SweepJob {
    sweep: saltus::models::jumper_floor::sweep::SweepConfig,
    cont: saltus::models::jumper_floor::continuation::ContinuationConfig,
}

/// Checks a sweep request before any work.
pub fn sweep_job(req: &Value) -> Result<SweepJob, Failure> {
    use saltus::models::jumper_floor::continuation::ContinuationConfig;
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig};
    let gamma = number(req, "gamma")?;
    let omega = number(req, "omega")?;
    let from = number(req, "eta_from")?;
    let to = number(req, "eta_to")?;
    let steps = count(req, "steps")?;
    let base = Params {
        gamma,
        omega,
        eta: from,
    };
    let sweep = SweepConfig {
        param: SweepParam::Eta,
        from,
        to,
        steps,
        direction: Direction::Up,
        base,
        transient: 200,
        keep: 100,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    sweep.validate().map_err(|e| relabel(e, "eta_from"))?;
    let cont = ContinuationConfig {
        param: SweepParam::Eta,
        from,
        to,
        base,
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: 3,
        reverse: false,
        children_to_first_doubling: false,
    };
    cont.validate().map_err(|e| relabel(e, "eta_from"))?;
    Ok(SweepJob { sweep, cont })
}

/// An error of a range names the range's first field on the page (the library says `from`,
/// `steps`, `eta`...).
fn relabel(e: saltus::Error, default: &str) -> Failure {
    let mut f = Failure::from(e);
    f.field = match f.field.as_deref() {
        Some("steps") => Some("steps".into()),
        Some("gamma") => Some("gamma".into()),
        Some("omega") => Some("omega".into()),
        _ => Some(default.into()),
    };
    f
}

impl SweepJob {
    /// Values swept (for progress).
    pub fn total(&self) -> usize {
        self.sweep.steps
    }

    /// Runs the sweep (`tick` once a value) and then the continuation from the period-1
    /// attractor at `from` (no tick: the continuation takes none), and returns the page's
    /// figure data with the CLI's `continue --json` bifurcation values.
    pub fn run(&self, tick: &(dyn Fn() + Sync)) -> Result<(Value, SweepDone), Failure> {
        let sweep = saltus::models::jumper_floor::sweep::sweep(&self.sweep, &tick)?;
        let start = self.cont.param.apply(self.cont.base, self.cont.from)?;
        let cont = saltus::models::jumper_floor::orbit::attractor_point(start, 1, &Unwatched)
            .map_err(Failure::from)
            .and_then(|(guess, _)| {
                saltus::models::jumper_floor::continuation::continue_orbit(
                    &self.cont, guess, &Unwatched,
                )
                .map_err(Failure::from)
            });
        let points: Vec<Value> = sweep
            .up
            .iter()
            .map(|p| {
                json!({
                    "value": p.value,
                    "period": p.period,
                    "regime": p.regime.label(),
                    "z": p.poincare.iter().map(|q| q[0]).collect::<Vec<f64>>(),
                })
            })
            .collect();
        let (branches, bifurcations, cont_error, cont) = match cont {
            Ok(c) => {
                let branches: Vec<Value> = c
                    .branches
                    .iter()
                    .map(|b| {
                        json!({
                            "period": b.period,
                            "value": b.points.iter().map(|q| q.value).collect::<Vec<f64>>(),
                            "z": b.points.iter().map(|q| q.x[0]).collect::<Vec<f64>>(),
                            "stable": b.points.iter().map(|q| q.stable).collect::<Vec<bool>>(),
                        })
                    })
                    .collect();
                let bifs: Vec<Value> = c
                    .bifurcations
                    .iter()
                    .map(|b| {
                        json!({
                            "kind": b.kind,
                            "value": b.value,
                            "shown": shown(b.value),
                            "period": b.period,
                            "z": b.x[0],
                        })
                    })
                    .collect();
                (branches, bifs, Value::Null, Some(c))
            }
            Err(f) => (Vec::new(), Vec::new(), Value::String(f.message), None),
        };
        let transitions: Vec<Value> = sweep
            .transitions
            .iter()
            .map(|t| json!({"from": t.from, "to": t.to, "between": t.between}))
            .collect();
        Ok((
            json!({
                "points": points,
                "branches": branches,
                "bifurcations": bifurcations,
                "continuation_error": cont_error,
                "transitions": transitions,
                "gamma": self.sweep.base.gamma,
                "omega": self.sweep.base.omega,
            }),
            SweepDone { sweep, cont },
        ))
    }
}

/// A finished sweep, kept for its downloads.
pub struct SweepDone {
    sweep: saltus::models::jumper_floor::sweep::Sweep,
    cont: Option<saltus::models::jumper_floor::continuation::Continuation>,
}

// ---------------------------------------------------------------------------------------------
// The paper's model: the regime map of (Omega, eta).
// ---------------------------------------------------------------------------------------------

/// A validated map request: `saltus map --x omega:A:B:NX --y eta:C:D:NY --gamma G` (transient
/// 200, keep 100, continued along rows, default limits and tolerance).
pub struct MapJob {
    cfg: MapConfig,
}

/// Checks a map request before any work.
pub fn map_job(req: &Value) -> Result<MapJob, Failure> {
    let gamma = number(req, "gamma")?;
    let axis = |param, from: &str, to: &str, n: &str| -> Result<Axis, Failure> {
        Ok(Axis {
            param,
            from: number(req, from)?,
            to: number(req, to)?,
            n: count(req, n)?,
        })
    };
    let cfg = MapConfig {
        x: axis(SweepParam::Omega, "omega_from", "omega_to", "nx")?,
        y: axis(SweepParam::Eta, "map_eta_from", "map_eta_to", "ny")?,
        // The CLI's base: gamma as given, omega 0.9 and eta 1 (both overwritten by the axes).
        base: Params {
            gamma,
            omega: 0.9,
            eta: 1.0,
        },
        transient: 200,
        keep: 100,
        fresh: false,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    cfg.validate().map_err(|e| {
        let mut f = Failure::from(e);
        f.field = Some(match f.field.as_deref() {
            Some("gamma") => "gamma".into(),
            Some("y") | Some("eta") => "map_eta_from".into(),
            _ => "omega_from".into(),
        });
        f
    })?;
    Ok(MapJob { cfg })
}

impl MapJob {
    /// Rows of the map.
    pub fn rows(&self) -> usize {
        self.cfg.y.n
    }

    /// Cells of the map.
    pub fn cells(&self) -> usize {
        self.cfg.x.n * self.cfg.y.n
    }

    /// The map's frame: its axes and the grazing curve `eta_g(Omega, gamma)` (closed form,
    /// [`saltus::models::jumper_floor::bobbing::grazing_eta`]) at [`GRAZING_POINTS`] values of `Omega` across the map.
    pub fn frame(&self) -> Value {
        let x: Vec<f64> = (0..self.cfg.x.n).map(|i| self.cfg.x.value(i)).collect();
        let y: Vec<f64> = (0..self.cfg.y.n).map(|i| self.cfg.y.value(i)).collect();
        // The grazing curve on a grid finer than the map's, so that it is smooth over a coarse map.
        let (w0, w1) = (self.cfg.x.from, self.cfg.x.to);
        let omega: Vec<f64> = (0..GRAZING_POINTS)
            .map(|i| w0 + (w1 - w0) * i as f64 / (GRAZING_POINTS - 1) as f64)
            .collect();
        let eta: Vec<Option<f64>> = omega
            .iter()
            .map(|&w| {
                saltus::models::jumper_floor::bobbing::grazing_eta(w, self.cfg.base.gamma).ok()
            })
            .collect();
        let grazing = json!({"omega": omega, "eta": eta});
        json!({"x": x, "y": y, "grazing": grazing, "gamma": self.cfg.base.gamma})
    }

    /// Computes rows `rows` (in parallel over rows, each continued along `Omega`): per cell its
    /// regime code and label, `lambda1`, `min f`, `max z`, admissibility.
    pub fn compute(
        &self,
        rows: std::ops::Range<usize>,
        tick: &(dyn Fn() + Sync),
    ) -> Result<(Value, MapRows), Failure> {
        let cells = saltus::models::jumper_floor::map::compute_rows(&self.cfg, rows, &tick)?;
        let json_rows: Vec<Value> = cells
            .iter()
            .map(|row| {
                json!({
                    "iy": row.first().map_or(0, |c| c.iy),
                    "code": row.iter().map(|c| c.regime.code()).collect::<Vec<u32>>(),
                    "label": row.iter().map(|c| c.regime.label()).collect::<Vec<String>>(),
                    "lambda1": row.iter().map(|c| c.lambda1).collect::<Vec<f64>>(),
                    "f_min": row.iter().map(|c| c.f_min()).collect::<Vec<f64>>(),
                    "z_max": row.iter().map(|c| c.z_max()).collect::<Vec<f64>>(),
                    "admissible": row.iter().map(|c| c.is_admissible()).collect::<Vec<bool>>(),
                })
            })
            .collect();
        Ok((Value::Array(json_rows), MapRows(cells)))
    }

    /// The finished map from its rows in order (for its downloads).
    pub fn done(&self, rows: Vec<MapRows>) -> MapDone {
        MapDone {
            cfg: self.cfg,
            cells: rows.into_iter().flat_map(|r| r.0).collect(),
        }
    }
}

/// Points of the grazing curve drawn over a map.
pub const GRAZING_POINTS: usize = 401;

/// Rows of a map, as computed.
pub struct MapRows(Vec<Vec<Cell>>);

/// A finished map, kept for its downloads.
pub struct MapDone {
    cfg: MapConfig,
    cells: Vec<Vec<Cell>>,
}

// ---------------------------------------------------------------------------------------------
// A scenario.
// ---------------------------------------------------------------------------------------------

/// A scenario file as loaded at start: its text (the page's controls are applied to it) and
/// its name.
pub struct ScenarioSource {
    text: String,
    name: String,
    base: Scenario,
    /// The page's people controls ([`headcounts`]).
    controls: Vec<(String, String)>,
}

/// Loads and checks the scenario file at `path` ([`Scenario::load`]: the library's message on a
/// bad file).
pub fn load_scenario(path: &Path) -> Result<ScenarioSource, Failure> {
    let base = Scenario::load(path)?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::at("scenario", format!("cannot read {}: {e}", path.display())))?;
    let controls = headcounts(&base, &text);
    Ok(ScenarioSource {
        text,
        name: path.display().to_string(),
        base,
        controls,
    })
}

/// The page's people controls of `base` (its file's `text`), `(name, people)`: each
/// `[[groups]]` of the file, then each `[[crowd]]` (its `people`, whatever its individuals; a
/// crowd's individuals are not controls of their own).
fn headcounts(base: &Scenario, text: &str) -> Vec<(String, String)> {
    let file_groups = base.input.groups.iter().filter(|g| g.crowd.is_none());
    let mut v: Vec<(String, String)> = file_groups
        .enumerate()
        .map(|(k, g)| {
            let name = g.name.clone().unwrap_or_else(|| format!("group {}", k + 1));
            (name, g.people.to_string())
        })
        .collect();
    let doc: toml::Table = toml::from_str(text).unwrap_or_default();
    if let Some(toml::Value::Array(crowds)) = doc.get("crowd") {
        for (c, t) in crowds.iter().enumerate() {
            let name = t.get("name").and_then(|n| n.as_str());
            let people = t.get("people").map_or(String::new(), |n| n.to_string());
            let name = name.map_or_else(|| format!("crowd {}", c + 1), |n| format!("{n} (crowd)"));
            v.push((name, people));
        }
    }
    v
}

impl ScenarioSource {
    /// The controls' starting values: the file's rate, structure frequency and damping (one
    /// mode), and each group's number of people, with the groups' names; with several modes
    /// `modes`, each mode's frequency and damping ratio as the file gives them, controls
    /// (`mode_hz_<j>`, `mode_damping_<j>`) where the file lists them (`mode_controls`), shown
    /// only where they come from a modes file (the page cannot change the file).
    pub fn defaults(&self) -> Value {
        let i = &self.base.input;
        let modes = self.base.modes.as_ref().map(|ms| {
            ms.modes
                .iter()
                .map(|m| json!({"natural_hz": shown(m.natural_hz), "damping_ratio": shown(m.damping_ratio)}))
                .collect::<Vec<Value>>()
        });
        let mode_controls = self.base.modes.as_ref().is_some_and(|ms| ms.csv.is_none());
        json!({
            "modes": modes,
            "mode_controls": mode_controls,
            "title": i.title,
            "file": self.name,
            "rate_hz": shown(i.rate_hz),
            "structure_hz": shown(i.structure_hz),
            "structure_damping": shown(i.structure_damping),
            "people": self.controls.iter().map(|(_, n)| n).collect::<Vec<&String>>(),
            "groups": self.controls.iter().map(|(name, _)| name).collect::<Vec<&String>>(),
        })
    }

    /// The file's text with the page's values set (`rate_hz`, `structure.natural_hz`,
    /// `structure.damping_ratio`, `groups[k].people`; with several modes the structure as the
    /// file gives it, `structure.modes_csv` by its absolute path): what `saltus assess` reads
    /// when given this text as a file. Values are checked by [`Scenario::parse`], which names the key.
    pub fn text_with(&self, req: &Value) -> Result<String, Failure> {
        let mut doc: toml::Table = toml::from_str(&self.text)
            .map_err(|e| Failure::at("scenario", format!("{}: {e}", self.name)))?;
        let set_f = |t: &mut toml::Table, key: &str, field: &str| -> Result<(), Failure> {
            t.insert(key.into(), toml::Value::Float(number(req, field)?));
            Ok(())
        };
        set_f(&mut doc, "rate_hz", "rate_hz")?;
        let mut one_mode_inline = false;
        if let Some(toml::Value::Table(st)) = doc.get_mut("structure") {
            match &self.base.modes {
                None => {
                    // One mode given as a modes file or a list of one: written as [structure]'s
                    // own keys, so that the page's frequency and damping replace the file's.
                    if st.remove("modes_csv").is_some() | st.remove("modes").is_some() {
                        let mass = self.base.input.modal_mass_kg;
                        st.insert("modal_mass_kg".into(), toml::Value::Float(mass));
                        one_mode_inline = true;
                    }
                    set_f(st, "natural_hz", "structure_hz")?;
                    set_f(st, "damping_ratio", "structure_damping")?;
                }
                // The modes the file lists: each mode's frequency and damping as the page
                // gives them (`mode_hz_<j>`, `mode_damping_<j>`, where it sends them).
                Some(ms) if ms.csv.is_none() => {
                    let set_mode = |t: &mut toml::Table, j: usize| -> Result<(), Failure> {
                        for (key, field) in [
                            ("natural_hz", format!("mode_hz_{}", j + 1)),
                            ("damping_ratio", format!("mode_damping_{}", j + 1)),
                        ] {
                            if req.get(&field).is_some() {
                                set_f(t, key, &field)?;
                            }
                        }
                        Ok(())
                    };
                    match st.get_mut("modes") {
                        Some(toml::Value::Array(modes)) => {
                            for (j, mode) in modes.iter_mut().enumerate() {
                                if let Some(t) = mode.as_table_mut() {
                                    set_mode(t, j)?;
                                }
                            }
                        }
                        // One mode as [structure]'s own keys, on the crowd engine
                        // (`engine = "crowd"`).
                        _ => set_mode(st, 0)?,
                    }
                }
                // The modes' file by the path it was read from, made absolute, so that the
                // text reads the same file wherever it is saved.
                Some(ms) => {
                    if let Some(csv) = &ms.csv
                        && let Ok(path) = std::fs::canonicalize(csv)
                    {
                        st.insert(
                            "modes_csv".into(),
                            toml::Value::String(path.display().to_string()),
                        );
                    }
                }
            }
        }
        if one_mode_inline {
            self.inline_mode_shapes(&mut doc);
        }
        // The people controls: the file's groups, then its crowds ([`ScenarioSource::headcounts`]).
        if let Some(Value::Array(people)) = req.get("people") {
            let mut k = 0;
            for key in ["groups", "crowd"] {
                let Some(toml::Value::Array(tables)) = doc.get_mut(key) else {
                    continue;
                };
                for (i, t) in tables.iter_mut().enumerate() {
                    let Some(p) = people.get(k) else { break };
                    k += 1;
                    let field = format!("people_{k}");
                    let text = p.as_str().unwrap_or("").trim().to_string();
                    let n: i64 = text.parse().map_err(|_| {
                        Failure::at(
                            &field,
                            format!(
                                "invalid value '{text}' for {key}[{}].people: not a whole number",
                                i + 1
                            ),
                        )
                    })?;
                    if let toml::Value::Table(t) = t {
                        t.insert("people".into(), toml::Value::Integer(n));
                    }
                }
            }
        }
        toml::to_string(&doc).map_err(|e| Failure::at("scenario", e.to_string()))
    }

    /// The groups' and crowds' mode shapes of a one-mode file whose mode is written inline:
    /// each `zone` (a column of the modes file) becomes its value there, and a list of one value
    /// the value.
    fn inline_mode_shapes(&self, doc: &mut toml::Table) {
        let zones: std::collections::HashMap<&str, f64> = self
            .base
            .input
            .groups
            .iter()
            .filter_map(|g| g.zone.as_deref().map(|z| (z, g.mode_shape)))
            .collect();
        for key in ["groups", "crowd"] {
            let Some(toml::Value::Array(tables)) = doc.get_mut(key) else {
                continue;
            };
            for t in tables.iter_mut().filter_map(|t| t.as_table_mut()) {
                // A zone the modes file does not have stays, for the parser to refuse.
                let value = match t.get("zone") {
                    Some(toml::Value::String(z)) => zones.get(z.as_str()).copied(),
                    _ => None,
                };
                if let Some(v) = value {
                    t.remove("zone");
                    t.insert("mode_shape".into(), toml::Value::Float(v));
                }
                if let Some(toml::Value::Array(one)) = t.get("mode_shape")
                    && let [v] = one.as_slice()
                {
                    let v = v.clone();
                    t.insert("mode_shape".into(), v);
                }
            }
        }
    }

    fn scenario_with(&self, req: &Value) -> Result<Scenario, Failure> {
        let text = self.text_with(req)?;
        Scenario::parse(&text, &self.name).map_err(|e| {
            let mut f = Failure::from(e);
            // One mode on the crowd engine written as [structure]'s own keys: their controls
            // are the mode's.
            let listed = toml::from_str::<toml::Table>(&self.text)
                .ok()
                .and_then(|d| d.get("structure")?.get("modes").cloned())
                .is_some();
            if self.base.modes.is_some() && !listed {
                for (control, mode) in [
                    ("structure_hz", "mode_hz_1"),
                    ("structure_damping", "mode_damping_1"),
                ] {
                    if f.field.as_deref() == Some(control) {
                        f.field = Some(mode.into());
                    }
                }
            }
            // Name a mode's control.
            for j in 1..=self.base.modes.as_ref().map_or(0, |m| m.mode_count()) {
                for (key, field) in [("natural_hz", "mode_hz"), ("damping_ratio", "mode_damping")] {
                    if f.message.contains(&format!("structure.modes[{j}].{key}")) {
                        f.field = Some(format!("{field}_{j}"));
                    }
                }
            }
            // Name the group's or crowd's people control.
            let groups = self
                .base
                .input
                .groups
                .iter()
                .filter(|g| g.crowd.is_none())
                .count();
            for k in 1..=self.controls.len() {
                let key = if k <= groups {
                    format!("groups[{k}].people")
                } else {
                    format!("crowd[{}].people", k - groups)
                };
                if f.message.contains(&key) {
                    f.field = Some(format!("people_{k}"));
                }
            }
            f
        })
    }

    /// The CLI's `saltus assess FILE --json` of the scenario with the page's values (default
    /// options: 60 s at 1000 Hz, the default limits; one mode or several, on the engine that
    /// solves it: [`saltus::engineering::assess::assess_scenario`]), and `saltus simulate
    /// --scenario FILE` for each group's contact force. The page gets the assessment's JSON as
    /// the CLI writes it, the histories at each point reduced to at most [`ENVELOPE`] min/max
    /// pairs per curve, the modes (occupied; with several modes the empty ones too), each
    /// group's force over the last [`FORCE_PERIODS`] periods, in N per person, and the
    /// fall-back notice where the crowd engine assessed a one-mode scenario.
    pub fn assess(&self, req: &Value) -> Result<(Value, AssessDone), Failure> {
        let sc = self.scenario_with(req)?;
        let (a, notice) = saltus::engineering::assess::assess_scenario(
            &sc,
            &AssessOptions::default(),
            &Unwatched,
        )?;
        let (r, _) = sc.simulate(&sc.run.config(), &Unwatched)?;
        let per = (r.config.samples_per_period as usize).max(1);
        let keep = (FORCE_PERIODS as usize * per).min(r.samples.len());
        let tail = &r.samples[r.samples.len() - keep..];
        let kk = sc.input.groups.len();
        let force_index = |k: usize| {
            let name = if kk == 1 {
                "f".to_string()
            } else {
                format!("f{}", k + 1)
            };
            r.extra_names.iter().position(|n| *n == name)
        };
        let t0 = tail.first().map_or(0.0, |s| s.tau);
        // One curve per people control (`controls`: each group of the file, then each crowd):
        // a group's force per person, a crowd's the mean per person of its individuals, each
        // weighted by the people it stands for (the crowd's force on the structure over its
        // people).
        let t_s: Vec<f64> = tail.iter().map(|s| sc.si.seconds(s.tau - t0)).collect();
        let groups = &sc.input.groups;
        let file_groups = groups.iter().filter(|g| g.crowd.is_none()).count();
        let forces: Vec<Value> = self
            .controls
            .iter()
            .enumerate()
            .map(|(n, (name, _))| {
                let members: Vec<usize> = if n < file_groups {
                    vec![n]
                } else {
                    let c = (n - file_groups + 1) as u32;
                    (0..groups.len())
                        .filter(|&k| groups[k].crowd == Some(c))
                        .collect()
                };
                let people = |k: usize| f64::from(groups[k].people);
                let total: f64 = members.iter().map(|&k| people(k)).sum();
                let person_force = |k: usize, s: &saltus::analysis::simulate::HybridSample| {
                    force_index(k).map_or(f64::NAN, |i| sc.si.person_newtons(k, s.extras[i]))
                };
                let force_n: Vec<f64> = tail
                    .iter()
                    .map(|s| match members.as_slice() {
                        [k] => person_force(*k, s),
                        _ => {
                            let sum: f64 = members
                                .iter()
                                .map(|&k| people(k) * person_force(k, s))
                                .sum();
                            sum / total
                        }
                    })
                    .collect();
                json!({"name": name, "t_s": t_s, "force_n": force_n})
            })
            .collect();
        let mut v = match &a {
            ScenarioAssessment::One(a) => one_mode_page(a),
            ScenarioAssessment::Modes(a) => modes_page(a),
        };
        v["assessment"] =
            serde_json::to_value(&a).map_err(|e| Failure::at("scenario", e.to_string()))?;
        v["forces"] = Value::Array(forces);
        v["notice"] = json!(notice);
        Ok((v, AssessDone(Box::new(a))))
    }

    /// The samples table of `saltus simulate --scenario FILE --out run.csv` (or `.parquet`) of
    /// the scenario with the page's values: every group's `z_k`, `z_k'`, the structure's `w`,
    /// `w'`, `w''`, the crowd's force and each group's contact force `f_k`.
    pub fn run_download(&self, req: &Value, format: Format) -> Result<Vec<u8>, Failure> {
        let sc = self.scenario_with(req)?;
        let (r, _) = sc.simulate(&sc.run.config(), &Unwatched)?;
        let t = saltus::engineering::units::samples_table(
            &r,
            None,
            saltus::table::run_metadata("samples", &sc),
        )?;
        table_bytes(&t, format)
    }

    /// A validated sweep of the jumping rate: `saltus assess FILE --sweep jump_hz:A:B:N` of the
    /// scenario with the page's other values.
    pub fn sweep_job(&self, req: &Value) -> Result<AssessSweepJob, Failure> {
        let sc = self.scenario_with(req)?;
        let from = number(req, "sweep_from")?;
        let to = number(req, "sweep_to")?;
        let n = count(req, "sweep_n")?;
        let max = saltus::analysis::sweep::MAX_VALUES;
        if n == 0 || n > max {
            return Err(Failure::at(
                "sweep_n",
                format!("invalid --sweep N '{n}': must be a whole number in 1..={max}"),
            ));
        }
        if n > 1 && (to <= from || !from.is_finite() || !to.is_finite()) {
            return Err(Failure::at(
                "sweep_from",
                "invalid --sweep: FROM must be a number below TO",
            ));
        }
        let values = if n == 1 {
            vec![from]
        } else {
            saltus::analysis::sweep::values(from, to, n).map_err(|e| relabel(e, "sweep_from"))?
        };
        // Checks the first value's model (a rate outside the model's domain) before any work.
        match &sc.modes {
            Some(_) => {
                saltus::engineering::modal_sweep::scenario_at(&sc, "jump_hz", values[0]).map(|_| ())
            }
            None => sc
                .model_parameter("jump_hz", values[0])
                .and_then(|(name, x)| {
                    saltus::engine::system::Hybrid::with(&sc.model()?, &name, x).map(|_| ())
                }),
        }
        .map_err(|e| relabel(e, "sweep_from"))?;
        Ok(AssessSweepJob {
            sc,
            values,
            on_crowd: Default::default(),
        })
    }
}

/// The limit on the largest 1-s running RMS (Wb) among `limits`, drawn on the figures.
fn rms_limit<'a>(
    mut limits: impl Iterator<Item = &'a saltus::engineering::assess::Limit>,
) -> Option<f64> {
    limits
        .find(|l| l.key == "wddot_wb_rms1s_max_m_s2")
        .map(|l| l.value)
}

/// A check as the page shows it (`point`: the response point of a scenario of several modes).
fn shown_check(c: &saltus::engineering::assess::Check, point: Option<&str>) -> Value {
    json!({
        "key": c.limit.key,
        "point": point,
        "value": shown(c.value),
        "limit": shown(c.limit.value),
        "unit": c.limit.quantity.unit(),
        "bound": if c.limit.quantity.lower_bound() { ">=" } else { "<=" },
        "pass": c.pass,
        "margin": shown(c.margin),
    })
}

/// A mode as the page shows it.
fn shown_mode(j: usize, m: &saltus::engineering::assess::ModeInfo, structure: bool) -> Value {
    json!({
        "index": j + 1,
        "structure": structure,
        "natural_hz": shown(m.natural_hz),
        "damping_ratio": shown(m.damping_ratio),
    })
}

/// A group as the page shows it: its name, people, contact ratio, jump height (mm), peak force
/// per person (N) and in body weights, DLF1 (`null` where there is none) and admissibility.
fn shown_group(
    name: &str,
    people: u32,
    [cr, jump, f_n, f]: [f64; 4],
    dlf1: Option<f64>,
    admissible: bool,
) -> Value {
    json!({
        "name": name,
        "people": people,
        "contact_ratio": shown(cr),
        "jump_height_mm": shown(jump),
        "f_min_n": shown(f_n),
        "f_min": shown(f),
        "dlf1": dlf1.map_or("null".into(), shown),
        "admissible": admissible,
    })
}

/// What the page draws and lists of an assessment of either kind.
struct Page<'a> {
    points: Vec<Value>,
    modes: Vec<Value>,
    empty_modes: Vec<Value>,
    rms_limit: Option<f64>,
    rate_hz: f64,
    max_rms_wb: f64,
    peak_acceleration_percent_g: f64,
    regime: &'a str,
    lambda1: f64,
    checks: Vec<Value>,
    groups: Vec<Value>,
}

impl Page<'_> {
    fn json(self) -> Value {
        json!({
            "points": self.points,
            "modes": self.modes,
            "empty_modes": self.empty_modes,
            "rms_limit": self.rms_limit,
            "shown": {
                "rate_hz": shown(self.rate_hz),
                "max_rms_wb": shown(self.max_rms_wb),
                "peak_acceleration_percent_g": shown(self.peak_acceleration_percent_g),
                "regime": self.regime,
                "lambda1": shown(self.lambda1),
                "checks": self.checks,
                "groups": self.groups,
            },
        })
    }
}

/// A point's curves: the envelope of its acceleration and of its running RMS (Wb).
fn shown_point(name: &str, t: &[f64], acceleration: &[f64], rms_wb: &[f64]) -> Value {
    json!({
        "name": name,
        "acceleration": envelope(t, acceleration),
        "rms_wb": envelope(t, rms_wb),
    })
}

/// The page's view of a one-mode assessment: one point (the structure, mode shape 1), its
/// occupied modes, the checks, the groups and the summary.
fn one_mode_page(a: &Assessment) -> Value {
    let h = &a.histories;
    Page {
        points: vec![shown_point(
            "mode shape 1 (mode 1)",
            &h.t_s,
            &h.acceleration,
            &h.rms_wb,
        )],
        modes: a
            .modes
            .occupied
            .iter()
            .enumerate()
            .map(|(j, m)| shown_mode(j, m, j == a.modes.structure_mode))
            .collect(),
        empty_modes: Vec::new(),
        rms_limit: rms_limit(a.checks.iter().map(|c| &c.limit)),
        rate_hz: a.rate_hz,
        max_rms_wb: a.vibration.max_rms_wb,
        peak_acceleration_percent_g: a.vibration.peak_acceleration_percent_g,
        regime: &a.regime.label,
        lambda1: a.regime.lambda1,
        checks: a.checks.iter().map(|c| shown_check(c, None)).collect(),
        groups: a
            .groups
            .iter()
            .map(|g| {
                let values = [g.contact_ratio, g.jump_height_mm, g.f_min_n, g.f_min];
                shown_group(
                    &g.name,
                    g.people,
                    values,
                    g.dlfs.first().copied(),
                    g.admissible,
                )
            })
            .collect(),
    }
    .json()
}

/// The page's view of an assessment of several modes: every point (the zones where people
/// stand, then `[[points]]`), the modes empty and occupied, the checks at each point and once,
/// the groups, and the summary (the largest RMS and peak over the points).
fn modes_page(a: &ModalAssessment) -> Value {
    let h = &a.histories;
    let m = &a.modes;
    let largest = |f: fn(&saltus::engineering::assess::Vibration) -> f64| {
        a.points
            .iter()
            .map(|p| f(&p.vibration))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    Page {
        points: a
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| shown_point(&p.name, &h.t_s, &h.acceleration[i], &h.rms_wb[i]))
            .collect(),
        modes: m
            .occupied
            .iter()
            .enumerate()
            .map(|(j, o)| shown_mode(j, o, m.structure_modes.contains(&j)))
            .collect(),
        empty_modes: m
            .empty
            .iter()
            .enumerate()
            .map(|(j, e)| shown_mode(j, e, true))
            .collect(),
        rms_limit: rms_limit(a.checks.iter().map(|c| &c.check.limit)),
        rate_hz: a.rate_hz,
        max_rms_wb: largest(|v| v.max_rms_wb),
        peak_acceleration_percent_g: largest(|v| v.peak_acceleration_percent_g),
        regime: &a.regime,
        lambda1: a.lambda1,
        checks: a
            .checks
            .iter()
            .map(|c| shown_check(&c.check, c.point.as_deref()))
            .collect(),
        groups: a
            .groups
            .iter()
            .map(|g| {
                let values = [g.contact_ratio, g.jump_height_mm, g.f_min_n, g.f_min];
                let dlf1 = g.dlfs.as_ref().and_then(|d| d.first()).copied();
                shown_group(&g.name, g.people, values, dlf1, g.admissible)
            })
            .collect(),
    }
    .json()
}

/// Periods of each group's contact force the page draws.
pub const FORCE_PERIODS: u64 = 4;

/// Most min/max pairs a drawn history holds.
pub const ENVELOPE: usize = 1500;

/// The envelope of `y(t)` in at most [`ENVELOPE`] buckets of consecutive samples: each bucket's
/// first time, least and largest value (every sample where there are fewer), so that a curve
/// drawn a pixel a bucket shows every peak of the 60 000 samples.
fn envelope(t: &[f64], y: &[f64]) -> Value {
    let n = t.len().min(y.len());
    let per = n.div_ceil(ENVELOPE).max(1);
    let mut tt = Vec::new();
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let s = &y[start..end];
        tt.push(t[start]);
        lo.push(s.iter().copied().fold(f64::INFINITY, f64::min));
        hi.push(s.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    json!({"t": tt, "lo": lo, "hi": hi})
}

/// A finished assessment, kept for its downloads.
pub struct AssessDone(Box<ScenarioAssessment>);

/// A validated sweep of the jumping rate.
pub struct AssessSweepJob {
    sc: Scenario,
    values: Vec<f64>,
    /// Set where the first chunk fell back to the crowd engine: every chunk then runs there.
    on_crowd: std::sync::atomic::AtomicBool,
}

/// The danger band of one occupied mode (natural frequency `f`, damping ratio `zeta`): the rates
/// `f / n` (`n = 1..4`), each with the half-power band `f (1 -+ zeta) / n`.
fn danger_band(f: f64, zeta: f64, mode: Option<usize>) -> impl Iterator<Item = Value> {
    (1..=4).map(move |n| {
        let n_f = f64::from(n);
        json!({
            "n": n,
            "mode": mode,
            "rate_hz": f / n_f,
            "band": [f * (1.0 - zeta) / n_f, f * (1.0 + zeta) / n_f],
        })
    })
}

impl AssessSweepJob {
    /// Values swept.
    pub fn total(&self) -> usize {
        self.values.len()
    }

    /// The danger band: the rates `f_occupied / n` (`n = 1..4`) at which harmonic `n` of the
    /// jumping meets the occupied structure's mode (with several modes, the occupied mode
    /// holding each structural mode: `mode` 1, 2, ...), as the sweeps' `resonances` give them
    /// ([`saltus::engineering::assess::Sweep::resonances`],
    /// [`saltus::engineering::modal_sweep::ModalSweep::resonances`]), each with the mode's
    /// half-power band `f (1 -+ zeta) / n` (`zeta` the occupied mode's damping ratio).
    pub fn frame(&self) -> Result<Value, Failure> {
        let resonances: Vec<Value> = if self.sc.modes.is_some() {
            let m = saltus::engineering::modes::scenario_modes(&self.sc)?;
            m.structure_modes
                .iter()
                .enumerate()
                .filter_map(|(j, &o)| m.occupied.get(o).map(|s| (j, s)))
                .flat_map(|(j, s)| danger_band(s.natural_hz, s.damping_ratio, Some(j + 1)))
                .collect()
        } else {
            let m = saltus::engineering::assess::modes(
                &self.sc.params,
                self.sc.si.reference_hz(),
                self.sc.si.modal_mass_kg,
            )?;
            m.occupied
                .get(m.structure_mode)
                .map(|s| danger_band(s.natural_hz, s.damping_ratio, None).collect())
                .unwrap_or_default()
        };
        let rms_limit = rms_limit(AssessOptions::default().limits.iter());
        Ok(json!({
            "values": self.values,
            "resonances": resonances,
            "rms_limit": rms_limit,
        }))
    }

    /// Assesses values `range` (in parallel): each row's rate, max 1-s RMS (Wb), peak
    /// acceleration (with several modes the largest over the points), regime and checks, as
    /// `saltus assess --sweep` computes them.
    pub fn compute(
        &self,
        range: std::ops::Range<usize>,
        tick: &(dyn Fn() + Sync),
    ) -> Result<(Value, AssessSweepRows), Failure> {
        let first = range.start == 0;
        let values = &self.values[range];
        let opts = AssessOptions::default();
        // A row: the largest RMS and peak over the points (one point for one mode).
        use saltus::engineering::assess::Vibration;
        let row = |value: f64, points: &[Vibration], regime: &str, pass: &[bool]| {
            let largest =
                |f: fn(&Vibration) -> f64| points.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
            let rms = largest(|v| v.max_rms_wb);
            json!({
                "value": value,
                "max_rms_wb": rms,
                "peak_pct_g": largest(|v| v.peak_acceleration_percent_g),
                "regime": regime,
                "pass": pass.iter().all(|p| *p),
                "shown": shown(rms),
            })
        };
        use std::sync::atomic::Ordering;
        let modes = |sc: &Scenario| -> Result<(Value, AssessSweepRows), Failure> {
            let s = saltus::engineering::modal_sweep::sweep(sc, "jump_hz", values, &opts, &tick)?;
            let rows = s
                .rows
                .iter()
                .map(|r| row(r.value, &r.points, &r.regime, &r.pass))
                .collect();
            Ok((Value::Array(rows), AssessSweepRows::Modes(s)))
        };
        if self.sc.modes.is_some() {
            return modes(&self.sc);
        }
        if self.on_crowd.load(Ordering::SeqCst) {
            return modes(&self.sc.on_crowd_engine());
        }
        // As `saltus assess --sweep`, the crowd engine where the one-mode engine cannot solve a
        // contact set: for the whole sweep where its first chunk fails (the chunks run in
        // order); a later chunk's failure, after rows of the one-mode engine, is said in one
        // line with what to do (one sweep is one engine's).
        let s = match saltus::engineering::assess::sweep(&self.sc, "jump_hz", values, &opts, &tick)
        {
            Err(saltus::Error::UnsolvableMode { .. }) if first => {
                self.on_crowd.store(true, Ordering::SeqCst);
                return modes(&self.sc.on_crowd_engine());
            }
            Err(saltus::Error::UnsolvableMode { reason, .. }) => {
                return Err(Failure::at(
                    "sweep_from",
                    format!(
                        "the one-mode engine cannot solve a contact set at a rate of this sweep ({reason}) after others it solved: set engine = \"crowd\" in the scenario's [run] to sweep it on the crowd engine"
                    ),
                ));
            }
            other => other?,
        };
        let rows = s
            .rows
            .iter()
            .map(|r| {
                row(
                    r.value,
                    std::slice::from_ref(&r.vibration),
                    &r.regime.label,
                    &r.pass,
                )
            })
            .collect();
        Ok((Value::Array(rows), AssessSweepRows::One(s)))
    }

    /// The finished sweep from its chunks in order (for its downloads).
    pub fn done(&self, parts: Vec<AssessSweepRows>) -> AssessSweepDone {
        let mut parts = parts.into_iter();
        let Some(mut whole) = parts.next() else {
            return AssessSweepDone(None);
        };
        for p in parts {
            match (&mut whole, p) {
                (AssessSweepRows::One(w), AssessSweepRows::One(p)) => w.rows.extend(p.rows),
                (AssessSweepRows::Modes(w), AssessSweepRows::Modes(p)) => w.rows.extend(p.rows),
                _ => unreachable!("one job computes one kind of sweep"),
            }
        }
        AssessSweepDone(Some(Box::new(whole)))
    }
}

/// Rows of an assessment sweep, as computed: of one mode or of several.
pub enum AssessSweepRows {
    /// One mode ([`saltus::engineering::assess::sweep`]).
    One(saltus::engineering::assess::Sweep),
    /// Several modes ([`saltus::engineering::modal_sweep::sweep`]).
    Modes(saltus::engineering::modal_sweep::ModalSweep),
}

/// A finished assessment sweep, kept for its downloads.
pub struct AssessSweepDone(Option<Box<AssessSweepRows>>);

// ---------------------------------------------------------------------------------------------
// Downloads: the CLI's writers.
// ---------------------------------------------------------------------------------------------

/// What a download holds: a figure or a table of one view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A figure, PNG.
    Png,
    /// A figure, SVG.
    Svg,
    /// A table, CSV.
    Csv,
    /// A table, Parquet.
    Parquet,
    /// The CLI's JSON.
    Json,
}

impl Format {
    /// From the page's name.
    pub fn parse(s: &str) -> Option<Format> {
        Some(match s {
            "png" => Format::Png,
            "svg" => Format::Svg,
            "csv" => Format::Csv,
            "parquet" => Format::Parquet,
            "json" => Format::Json,
            _ => return None,
        })
    }

    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
            Format::Csv => "csv",
            Format::Parquet => "parquet",
            Format::Json => "json",
        }
    }

    fn figure(self) -> bool {
        matches!(self, Format::Png | Format::Svg)
    }
}

/// Writes a table as the CLI does: CSV by the library's writer, Parquet by its encoder.
fn table_bytes(t: &saltus::table::Table, format: Format) -> Result<Vec<u8>, Failure> {
    let fail = |e: String| Failure::at("download", e);
    match format {
        Format::Csv => {
            let mut out = Vec::new();
            t.write_csv(&mut out).map_err(|e| fail(e.to_string()))?;
            Ok(out)
        }
        Format::Parquet => Ok(saltus_report::parquet::to_bytes(t)?),
        _ => Err(fail("a table is CSV or Parquet".into())),
    }
}

fn unsupported(view: &str, format: Format) -> Failure {
    Failure::at(
        "download",
        format!("no {} download of the {view}", format.extension()),
    )
}

/// The bytes of a download of the one-run views (`timeseries`, `phase`, `section`) at the
/// request's parameters, drawn (figures) into `tmp` (a path ending in the format's extension,
/// in the output directory). Figures: the CLI's `saltus_report::plot` functions; data: the samples
/// table of `simulate --out run.csv` (or `.parquet`), the Poincare points for the section.
pub fn run_download(
    view: &str,
    format: Format,
    req: &Value,
    tmp: &Path,
) -> Result<Option<Vec<u8>>, Failure> {
    let p = params(req)?;
    let title = format!("gamma = {}, Omega = {}, eta = {}", p.gamma, p.omega, p.eta);
    match (view, format.figure()) {
        ("timeseries", true) => {
            saltus_report::plot::time_series(&run_of(p)?, &title, tmp)?;
            Ok(None)
        }
        ("phase", true) => {
            saltus_report::plot::phase_portrait(&run_of(p)?, &title, tmp)?;
            Ok(None)
        }
        ("section", true) => {
            let s = section_of(p)?;
            let pts: Vec<[f64; 2]> = s.poincare.iter().map(|q| q.xy()).collect();
            saltus_report::plot::poincare_section(&[("attractor", &pts)], &title, tmp)?;
            Ok(None)
        }
        ("timeseries" | "phase", false) if format == Format::Json => {
            let run = run_of(p)?;
            serde_json::to_vec(&run)
                .map(Some)
                .map_err(|e| Failure::at("download", e.to_string()))
        }
        ("timeseries" | "phase", false) => {
            Ok(Some(table_bytes(&run_of(p)?.samples_table(None)?, format)?))
        }
        ("section", false) if format != Format::Json => {
            let s = section_of(p)?;
            let t = saltus::table::Table::new(saltus::table::run_metadata("poincare", &s.config))
                .with("k", (1..=s.poincare.len() as u64).collect::<Vec<u64>>())?
                .with(
                    "z",
                    s.poincare.iter().map(|q| q.xy()[0]).collect::<Vec<f64>>(),
                )?
                .with(
                    "zdot",
                    s.poincare.iter().map(|q| q.xy()[1]).collect::<Vec<f64>>(),
                )?;
            Ok(Some(table_bytes(&t, format)?))
        }
        _ => Err(unsupported(view, format)),
    }
}

/// A download of a finished sweep: the figure of `saltus continue --plot` (the branches over
/// the sweep; the sweep's bifurcation diagram when the continuation failed), or the table of
/// `sweep --out` (`view` `sweep`) or `continue --out` (`view` `branches`).
pub fn sweep_download(
    d: &SweepDone,
    view: &str,
    format: Format,
    tmp: &Path,
) -> Result<Option<Vec<u8>>, Failure> {
    let title = format!(
        "eta sweep, gamma = {}, Omega = {}",
        d.sweep.config.base.gamma, d.sweep.config.base.omega
    );
    if format.figure() {
        match &d.cont {
            Some(c) => saltus_report::plot::branches(c, Some(&d.sweep), "eta", &title, tmp)?,
            None => saltus_report::plot::bifurcation(&d.sweep, &title, tmp)?,
        }
        return Ok(None);
    }
    match (view, &d.cont) {
        ("branches", Some(c)) => Ok(Some(table_bytes(&c.table()?, format)?)),
        ("sweep", _) => Ok(Some(table_bytes(&d.sweep.table()?, format)?)),
        _ => Err(unsupported(view, format)),
    }
}

/// A download of a finished map: `saltus map --plot` or `--out` (CSV: the plain CSV; Parquet:
/// its table with the header and checksum in the metadata).
pub fn map_download(d: &MapDone, format: Format, tmp: &Path) -> Result<Option<Vec<u8>>, Failure> {
    let n = d.cells.len();
    if format.figure() {
        let title = format!(
            "Regimes, gamma = {}, {} x {} points",
            d.cfg.base.gamma, d.cfg.x.n, n
        );
        saltus_report::plot::regime_map(&d.cfg, &d.cells, &title, tmp)?;
        return Ok(None);
    }
    let text = saltus::models::jumper_floor::map::to_text(&d.cfg, &d.cells)?;
    match format {
        // The plain CSV of `saltus map --out map.csv` (its sidecar's header is the Parquet
        // download's metadata).
        Format::Csv => Ok(Some(
            saltus::models::jumper_floor::map::csv_of_text(&text)
                .as_bytes()
                .to_vec(),
        )),
        Format::Parquet => {
            let t = saltus::models::jumper_floor::map::text_to_table("map.parquet", &text)?;
            Ok(Some(table_bytes(&t, format)?))
        }
        _ => Err(unsupported("map", format)),
    }
}

/// A download of an assessment: `assessment.json` as `saltus assess --out` writes it, the
/// figure `time_history.svg`/`.png` ([`saltus_report::plot::assessment`]), the time histories
/// (`time_history.csv`'s columns, as a library table: CSV or Parquet).
pub fn assess_download(
    d: &AssessDone,
    format: Format,
    tmp: &Path,
) -> Result<Option<Vec<u8>>, Failure> {
    let json = |v: serde_json::Result<Vec<u8>>| {
        let mut v = v.map_err(|e| Failure::at("download", e.to_string()))?;
        v.push(b'\n');
        Ok(Some(v))
    };
    match (&*d.0, format) {
        (ScenarioAssessment::One(a), Format::Png | Format::Svg) => {
            saltus_report::plot::assessment(a, tmp)?;
            Ok(None)
        }
        (ScenarioAssessment::Modes(a), Format::Png | Format::Svg) => {
            saltus_report::plot::modal_assessment(a, tmp)?;
            Ok(None)
        }
        (ScenarioAssessment::One(a), Format::Json) => json(serde_json::to_vec_pretty(&**a)),
        (ScenarioAssessment::Modes(a), Format::Json) => json(serde_json::to_vec_pretty(&**a)),
        // The table of `saltus assess --out`'s time_history.csv.
        (ScenarioAssessment::One(a), Format::Csv | Format::Parquet) => {
            Ok(Some(table_bytes(&a.history_table()?, format)?))
        }
        (ScenarioAssessment::Modes(a), Format::Csv | Format::Parquet) => {
            Ok(Some(table_bytes(&a.history_table()?, format)?))
        }
    }
}

/// A download of an assessment sweep: `sweep.json` as `saltus assess --sweep --out` writes it,
/// or its figure ([`saltus_report::plot::assessment_sweep`]).
pub fn assess_sweep_download(
    d: &AssessSweepDone,
    format: Format,
    tmp: &Path,
) -> Result<Option<Vec<u8>>, Failure> {
    let Some(s) = &d.0 else {
        return Err(Failure::at("download", "the sweep has no values"));
    };
    let json = |v: serde_json::Result<Vec<u8>>| {
        let mut v = v.map_err(|e| Failure::at("download", e.to_string()))?;
        v.push(b'\n');
        Ok(Some(v))
    };
    match (&**s, format) {
        (AssessSweepRows::One(s), Format::Png | Format::Svg) => {
            saltus_report::plot::assessment_sweep(s, &s.parameter, tmp)?;
            Ok(None)
        }
        (AssessSweepRows::Modes(s), Format::Png | Format::Svg) => {
            saltus_report::plot::modal_assessment_sweep(s, &s.parameter, tmp)?;
            Ok(None)
        }
        (AssessSweepRows::One(s), Format::Json) => json(serde_json::to_vec_pretty(s)),
        (AssessSweepRows::Modes(s), Format::Json) => json(serde_json::to_vec_pretty(s)),
        _ => Err(unsupported("rate sweep", format)),
    }
}
