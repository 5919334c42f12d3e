//! Regime maps over any two parameters (by name) and basins of attraction of any [`Hybrid`]
//! model.
//!
//! A map labels every point of an `nx x ny` grid ([`crate::analysis::classify`]). Rows (fixed
//! `y`) are independent and run in parallel (rayon); along a row the initial condition is
//! continued from the last Poincare point of the previous cell (unless [`MapConfig::fresh`]),
//! the first cell of a row starting from the model's rest state. Every row is computed in
//! order by one task and the rows are put in place by index, so the map (and its text) is the
//! same whatever the number of threads. A map can be cut into shards of whole rows
//! ([`shard_rows`]), whose texts [`merge_named`] joins into exactly the text of a single run,
//! after checking every line. Every map of every model (the paper's, through
//! [`crate::models::jumper_floor::map`], and a scenario's) has this one record and text
//! ([`columns`]): besides the label, each cell records each group's contact ratio, each group's
//! exact extremes of `z_k` and `f_k = min(0, h_k)` with their admissibility against
//! [`MapConfig::limits`], and the sampled maxima of `|x_i|` and of each velocity's derivative
//! (lower bounds: at the Poincare points, the events and the samples).
//!
//! Basins: for a grid of initial conditions on a 2-D slice of the state (two components
//! varied, the others fixed) at `tau = 0`, the attractor each one goes to, identified by its
//! Poincare set: short periodic ones by their points, others by the bounding box and mean of
//! their points.

use crate::analysis::classify::{Classified, Record, RunSpec, distance, run_validated};
use crate::analysis::grid::{MAX_CELLS, check_range, grid_value};
use crate::analysis::simulate::{Admissibility, AdmissibilityReport};
use crate::engine::system::{
    Extremes, Hybrid, MAX_SURFACES, StateVec, StructureExtremes, unknown_parameter,
};
use crate::engine::watch::Watch;
use crate::error::{Error, Result};
use crate::table::float_text;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One axis of a map: parameter `param` taking `n` values from `from` to `to`, both included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The parameter's name ([`Hybrid::param_names`]).
    pub param: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (at least 2).
    pub n: usize,
}

impl Axis {
    /// An axis.
    pub fn new(param: &str, from: f64, to: f64, n: usize) -> Self {
        Axis {
            param: param.to_string(),
            from,
            to,
            n,
        }
    }

    /// The `i`-th value (the last exactly `to`).
    pub fn value(&self, i: usize) -> f64 {
        grid_value((self.from, self.to, self.n), i)
    }

    fn validate(&self, name: &'static str) -> Result<()> {
        check_range(name, (self.from, self.to, self.n))?;
        if !is_token(&self.param) {
            return Err(Error::InvalidKey {
                key: name.to_string(),
                value: f64::NAN,
                requirement: format!("the parameter name '{}' is not a name", self.param),
            });
        }
        Ok(())
    }
}

/// A name as a header can hold it: not empty, no space, `=`, `:` or `,`.
fn is_token(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| !c.is_whitespace() && !matches!(c, '=' | ':' | ',' | ';'))
}

/// Checks the plane of a map of `nx x ny` cells: two different parameters (`same`: they are
/// the same; `y_from` names the second in the error), at most [`MAX_CELLS`] cells.
pub(crate) fn check_plane(same: bool, y_from: f64, nx: usize, ny: usize) -> Result<()> {
    if same {
        return Err(Error::InvalidParameter {
            name: "y",
            value: y_from,
            requirement: "the two axes must be different parameters",
        });
    }
    let cells = nx.saturating_mul(ny);
    if cells > MAX_CELLS {
        return Err(Error::TooLarge {
            what: "grid points",
            requested: cells as u64,
            limit: MAX_CELLS as u64,
        });
    }
    Ok(())
}

/// The four corners `(ix, iy)` of a grid of `nx x ny` cells, where a map checks that the model
/// accepts its parameters.
pub(crate) fn corners(nx: usize, ny: usize) -> [(usize, usize); 4] {
    [(0, 0), (nx - 1, ny - 1), (0, ny - 1), (nx - 1, 0)]
}

/// A regime map's configuration (the model is given beside it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapConfig {
    /// Horizontal axis (along a row).
    pub x: Axis,
    /// Vertical axis (one row per value).
    pub y: Axis,
    /// How each cell is run (transient, kept periods, tolerance, samples).
    pub run: RunSpec,
    /// Start every cell from the rest state instead of continuing along the row.
    pub fresh: bool,
    /// The admissibility limits every cell's exact extremes are judged against (`f_min >=
    /// f_limit`, `z_min >= z_limit`; the paper's -5 and -12.8 by default).
    #[serde(default)]
    pub limits: Admissibility,
}

impl MapConfig {
    /// Checks the grid, the sizes and that `sys` has both parameters and accepts the grid's
    /// corners.
    pub fn validate<S: Hybrid>(&self, sys: &S) -> Result<()> {
        self.x.validate("x")?;
        self.y.validate("y")?;
        check_plane(
            self.x.param == self.y.param,
            self.y.from,
            self.x.n,
            self.y.n,
        )?;
        let names = sys.param_names();
        for a in [&self.x, &self.y] {
            if !names.contains(&a.param) {
                return Err(unknown_parameter(sys.name(), &a.param, &names));
            }
        }
        for (i, j) in corners(self.x.n, self.y.n) {
            self.model(sys, i, j)?;
        }
        self.record().validate()?;
        self.run.validate()
    }

    /// What every cell records: the exact extremes ([`Record::extremes`]), the admissibility
    /// against [`MapConfig::limits`], and the sampled maxima ([`Record::max_abs`], which a run
    /// records only with dense samples: a map without them has no `<q>_absmax` columns,
    /// [`MapConfig::sampled`]).
    pub fn record(&self) -> Record {
        Record {
            max_abs: true,
            extremes: true,
            admissibility: Some(self.limits),
        }
    }

    /// Whether the cells record the sampled maxima `<q>_absmax` (the run has dense samples,
    /// [`Record::max_abs`]).
    pub fn sampled(&self) -> bool {
        self.run.samples_per_period > 0
    }

    /// The model at cell `(ix, iy)`.
    pub fn model<S: Hybrid>(&self, sys: &S, ix: usize, iy: usize) -> Result<S> {
        sys.with(&self.x.param, self.x.value(ix))?
            .with(&self.y.param, self.y.value(iy))
    }

    /// The first line of a map's text, which names the model, the grid and the run (shards of
    /// one map share it): [`MapConfig::header_with`] of no source.
    pub fn header<S: Hybrid + Identified>(&self, sys: &S) -> String {
        self.header_with(sys, &[])
    }

    /// The first line of a map's text, which identifies the whole run (shards of one map share
    /// it, and shards of two runs that differ anywhere do not): the format (`format=2`), the
    /// model's name, dimension, number of groups and state names, the axes, the run
    /// (transient, keep, tolerance, samples, fresh, the admissibility limits), every
    /// parameter of `sys` ([`Identified::identity`]: every forcing term with its amplitude,
    /// phase and rate), the `source` the model was built from (for a scenario its every input
    /// and its initial state, [`crate::engineering::identity`]), and `sha256`, the SHA-256 of the
    /// canonical text `model=M params=P source=S` of the model ([`model_sha256`]).
    pub fn header_with<S: Hybrid + Identified>(
        &self,
        sys: &S,
        source: &[(String, String)],
    ) -> String {
        let params = pairs(&sys.identity());
        let source = pairs(source);
        let sha256 = model_sha256(sys.name(), &params, &source);
        Header {
            model: sys.name().to_string(),
            dim: sys.dim(),
            surfaces: sys.surfaces(),
            state: sys.state_names(),
            cfg: self.clone(),
            params,
            source,
            sha256,
        }
        .text()
    }
}

/// A model that names every parameter it has, so that a map's header identifies it: two models
/// whose identities are equal have the same equations, the same forcing and the same rest
/// state.
pub trait Identified {
    /// `(name, value)` pairs, in a fixed order, of every parameter (for a forcing, each
    /// harmonic's multiple `n`, amplitude, phase and rate), the values as `{}` writes them.
    fn identity(&self) -> Vec<(String, String)>;
}

/// `s` with every character a header cannot hold in a name or value (space, `,`, `:`, `;`, `=`,
/// `%`, control characters) written `%XX`, so that `name:value,...` lists read back.
pub fn escape_token(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_whitespace() || c.is_control() || matches!(c, ',' | ':' | ';' | '=' | '%') {
            let mut buf = [0u8; 4];
            for b in c.encode_utf8(&mut buf).bytes() {
                let _ = write!(out, "%{b:02X}");
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// `name:value,name:value,...` of `pairs`, each escaped ([`escape_token`]).
fn pairs(pairs: &[(String, String)]) -> String {
    pairs
        .iter()
        .map(|(n, v)| format!("{}:{}", escape_token(n), escape_token(v)))
        .collect::<Vec<_>>()
        .join(",")
}

/// The content hash of a model: the SHA-256, in lower-case hex, of the canonical text
/// `model=M params=P source=S` (`P` and `S` the header's `name:value` lists).
pub fn model_sha256(model: &str, params: &str, source: &str) -> String {
    sha256_hex(format!("model={model} params={params} source={source}").as_bytes())
}

/// SHA-256 of `bytes` in lower-case hex (the `sha2` crate).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    let d = sha2::Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// The first field in which two map header lines (`first`'s and `other`'s) differ, as
/// `(field, value in first, value in other)`: their `key=value` fields in order, and inside a
/// `name:value,...` list its items in order (the field named by the item's name).
pub(crate) fn header_difference(first: &str, other: &str) -> Option<(String, String, String)> {
    let fields = |h: &str| -> Vec<(String, String)> {
        h.split(' ')
            .filter_map(|f| f.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    };
    let (a, b) = (fields(first), fields(other));
    let none = || ("(none)".to_string(), String::new());
    for i in 0..a.len().max(b.len()) {
        let (ka, va) = a.get(i).cloned().unwrap_or_else(none);
        let (kb, vb) = b.get(i).cloned().unwrap_or_else(none);
        if ka != kb {
            return Some(("the header's fields".into(), ka, kb));
        }
        if va == vb {
            continue;
        }
        let listed = |v: &str| v.contains(':') && !v.contains(' ');
        if matches!(ka.as_str(), "params" | "source" | "base") && listed(&va) && listed(&vb) {
            let items = |v: &str| -> Vec<(String, String)> {
                v.split(',')
                    .map(|p| {
                        let (n, x) = p.split_once(':').unwrap_or((p, ""));
                        (n.to_string(), x.to_string())
                    })
                    .collect()
            };
            let (ia, ib) = (items(&va), items(&vb));
            for j in 0..ia.len().max(ib.len()) {
                match (ia.get(j), ib.get(j)) {
                    (Some((na, xa)), Some((nb, xb))) if na == nb => {
                        if xa != xb {
                            return Some((format!("{ka} {na}"), xa.clone(), xb.clone()));
                        }
                    }
                    (x, y) => {
                        let show = |p: Option<&(String, String)>| {
                            p.map_or("(none)".to_string(), |(n, v)| format!("{n}:{v}"))
                        };
                        return Some((format!("{ka} item {}", j + 1), show(x), show(y)));
                    }
                }
            }
        }
        return Some((ka, va, vb));
    }
    None
}

/// A parsed header.
struct Header {
    model: String,
    dim: usize,
    surfaces: usize,
    state: Vec<String>,
    cfg: MapConfig,
    params: String,
    source: String,
    sha256: String,
}

impl Header {
    fn text(&self) -> String {
        let c = &self.cfg;
        format!(
            "{HEADER_PREFIX}model={} dim={} surfaces={} state={} x={}:{}:{}:{} y={}:{}:{}:{} transient={} keep={} tolerance={} samples={} fresh={} f_limit={} z_limit={} params={} source={} sha256={}",
            self.model,
            self.dim,
            self.surfaces,
            self.state.join(","),
            c.x.param,
            c.x.from,
            c.x.to,
            c.x.n,
            c.y.param,
            c.y.from,
            c.y.to,
            c.y.n,
            c.run.transient,
            c.run.keep,
            c.run.tolerance,
            c.run.samples_per_period,
            c.fresh,
            c.limits.f_min,
            c.limits.z_min,
            self.params,
            self.source,
            self.sha256
        )
    }
}

/// One labelled grid point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Column.
    pub ix: usize,
    /// Row.
    pub iy: usize,
    /// `x` value.
    pub x: f64,
    /// `y` value.
    pub y: f64,
    /// The label.
    pub regime: Classified,
    /// Periodicity of the kept Poincare points (0 for none).
    pub period: usize,
    /// Largest Lyapunov exponent per period.
    pub lambda1: f64,
    /// Events per kept period.
    pub events_per_period: f64,
    /// Fraction of the kept time each group spent in contact.
    pub contact_fraction: Vec<f64>,
    /// Largest `|x_i|` of each component over the kept periods.
    pub max_abs_state: Vec<f64>,
    /// Largest `|x_i'|` of each component over the kept periods.
    pub max_abs_rate: Vec<f64>,
    /// Each group's extremes over the kept periods (exact: [`Hybrid::segment_extremes`]).
    pub extremes: Vec<Extremes>,
    /// The structure's extremes, where the model has one.
    pub structure: Option<StructureExtremes>,
    /// Each group's admissibility against [`MapConfig::limits`].
    pub admissible: Vec<AdmissibilityReport>,
}

impl Cell {
    /// `min f` over every group and the kept periods (exact): the smallest `f_min` of
    /// [`Cell::extremes`].
    pub fn f_min(&self) -> f64 {
        self.extremes
            .iter()
            .map(|e| e.f_min)
            .fold(f64::INFINITY, f64::min)
    }

    /// `max z` over every group and the kept periods (exact).
    pub fn z_max(&self) -> f64 {
        self.extremes
            .iter()
            .map(|e| e.z_max)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Every group admissible: `f_min >= f_limit` and `z_min >= z_limit` for each.
    pub fn is_admissible(&self) -> bool {
        self.admissible.iter().all(|a| a.ok)
    }
}

/// Computes rows `rows` of the map of `sys` (in parallel over rows; each row in order),
/// recording everything ([`MapConfig::record`]). `watch` ticks after each cell and is checked
/// before each cell and every period.
pub fn compute_rows<S: Hybrid>(
    sys: &S,
    cfg: &MapConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<Vec<Cell>>> {
    cfg.validate(sys)?;
    rows_validated(sys, cfg, rows, watch)
}

/// [`compute_rows`] of a map the caller has validated (the paper's rules allow one kept
/// period, [`RunSpec::validate`] two).
pub(crate) fn rows_validated<S: Hybrid>(
    sys: &S,
    cfg: &MapConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<Vec<Cell>>> {
    let record = &cfg.record();
    if rows.end > cfg.y.n || rows.start > rows.end {
        return Err(Error::InvalidParameter {
            name: "shard",
            value: rows.end as f64,
            requirement: "rows must lie within the grid",
        });
    }
    rows.into_par_iter()
        .map(|iy| {
            let mut start: Option<Vec<f64>> = None;
            let mut row = Vec::with_capacity(cfg.x.n);
            for ix in 0..cfg.x.n {
                watch.check()?;
                let m = cfg.model(sys, ix, iy)?;
                let x0 = match start.take() {
                    Some(x) if !cfg.fresh => x,
                    _ => m.rest_state(),
                };
                let k = run_validated(&m, &x0, &cfg.run, record, None, watch)?;
                start = k.poincare.last().map(|x| x.to_vec());
                row.push(Cell {
                    ix,
                    iy,
                    x: cfg.x.value(ix),
                    y: cfg.y.value(iy),
                    regime: k.regime,
                    period: k.period,
                    lambda1: k.exponents[0],
                    events_per_period: k.history.events_per_period(),
                    contact_fraction: k.history.contact_fraction(),
                    max_abs_state: k.max_abs_state,
                    max_abs_rate: k.max_abs_rate,
                    extremes: k.extremes,
                    structure: k.structure,
                    admissible: k.admissible,
                });
                watch.tick();
            }
            Ok(row)
        })
        .collect()
}

/// The whole map of `sys`.
pub fn compute<S: Hybrid>(sys: &S, cfg: &MapConfig, watch: &dyn Watch) -> Result<Vec<Vec<Cell>>> {
    compute_rows(sys, cfg, 0..cfg.y.n, watch)
}

/// The rows of shard `k` of `n` (1-based, `--shard k/n`): a contiguous block
/// ([`shard_of`]).
pub fn shard_rows(cfg: &MapConfig, k: usize, n: usize) -> Result<std::ops::Range<usize>> {
    shard_of(cfg.y.n, k, n)
}

/// The rows of shard `k` of `n` (1-based) of a grid of `rows` rows: the contiguous block
/// `(k - 1) rows / n .. k rows / n`, with `1 <= k <= n <= rows`.
pub(crate) fn shard_of(rows: usize, k: usize, n: usize) -> Result<std::ops::Range<usize>> {
    if n == 0 || k == 0 || k > n || n > rows {
        return Err(Error::InvalidParameter {
            name: "shard",
            value: k as f64,
            requirement: "must be K/N with 1 <= K <= N <= the number of rows",
        });
    }
    Ok((k - 1) * rows / n..k * rows / n)
}

/// The column names of the text (and the file) of a map whose axes vary the parameters `x` and
/// `y`, of a model with the state components `state` and `surfaces` groups, as
/// docs/conventions.md names them: `ix`, `iy`, the axes' values in columns named by their
/// parameters (`omega`, `mu`, ...), `regime`, `code`, `period`, `lambda1`,
/// `events_per_period`, `f_min`, `z_max` (exact, over every group), `admissible` (every
/// group), with several groups each group's `group<k>_f_min`, `group<k>_z_max`,
/// `group<k>_admissible`, then each group's contact ratio (`contact_ratio` for one group,
/// `group<k>_contact_ratio` for several), and where the map is `sampled`
/// ([`MapConfig::sampled`]) each component's sampled `<q>_absmax` and each velocity's
/// derivative's (`zddot_absmax`, `wddot_absmax`; a position's derivative is its velocity,
/// already a column).
pub fn columns(x: &str, y: &str, state: &[String], surfaces: usize, sampled: bool) -> Vec<String> {
    let mut c: Vec<String> = [
        "ix",
        "iy",
        x,
        y,
        "regime",
        "code",
        "period",
        "lambda1",
        "events_per_period",
        "f_min",
        "z_max",
        "admissible",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if surfaces > 1 {
        for k in 1..=surfaces {
            for q in ["f_min", "z_max", "admissible"] {
                c.push(format!("group{k}_{q}"));
            }
        }
        c.extend((1..=surfaces).map(|k| format!("group{k}_contact_ratio")));
    } else {
        c.push("contact_ratio".into());
    }
    if sampled {
        c.extend(state.iter().map(|q| format!("{q}_absmax")));
        c.extend(
            state
                .iter()
                .filter_map(|q| q.strip_suffix("dot"))
                .map(|stem| format!("{stem}ddot_absmax")),
        );
    }
    c
}

/// The fields of a cell's line after its first six (`ix` ... `code`, which
/// [`check_cell_start`] checks), in the order of [`columns`].
fn cell_fields(c: &Cell, state: &[String]) -> Vec<String> {
    let mut f = vec![
        c.period.to_string(),
        float_text(c.lambda1),
        float_text(c.events_per_period),
        float_text(c.f_min()),
        float_text(c.z_max()),
        c.is_admissible().to_string(),
    ];
    if c.extremes.len() > 1 {
        for (e, a) in c.extremes.iter().zip(&c.admissible) {
            f.push(float_text(e.f_min));
            f.push(float_text(e.z_max));
            f.push(a.ok.to_string());
        }
    }
    f.extend(c.contact_fraction.iter().map(|&v| float_text(v)));
    f.extend(c.max_abs_state.iter().map(|&v| float_text(v)));
    f.extend(
        state
            .iter()
            .zip(&c.max_abs_rate)
            .filter(|(q, _)| q.ends_with("dot"))
            .map(|(_, &v)| float_text(v)),
    );
    f
}

/// A map's (or shard's) text: [`to_text_with`] of no source.
pub fn to_text<S: Hybrid + Identified>(sys: &S, cfg: &MapConfig, rows: &[Vec<Cell>]) -> String {
    to_text_with(sys, cfg, &[], rows)
}

/// A map's (or shard's) text: the header line ([`MapConfig::header_with`] of `source`), the
/// column names ([`columns`]) and one line per cell, in row-major order, reals as a CSV writes
/// them ([`float_text`]: `0.0`, not `0`). A file keeps the header line apart from the CSV (a
/// Parquet footer, a sidecar JSON: [`crate::models::jumper_floor::map::text_to_table`]).
pub fn to_text_with<S: Hybrid + Identified>(
    sys: &S,
    cfg: &MapConfig,
    source: &[(String, String)],
    rows: &[Vec<Cell>],
) -> String {
    let state = sys.state_names();
    let mut s = String::new();
    let _ = writeln!(s, "{}", cfg.header_with(sys, source));
    let _ = writeln!(
        s,
        "{}",
        columns(
            &cfg.x.param,
            &cfg.y.param,
            &state,
            sys.surfaces(),
            cfg.sampled()
        )
        .join(",")
    );
    for c in rows.iter().flatten() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            c.ix,
            c.iy,
            float_text(c.x),
            float_text(c.y),
            c.regime.label(),
            c.regime.code(),
            cell_fields(c, &state).join(",")
        );
    }
    s
}

/// Joins the texts of the shards of one map into the text of the whole map; the shards are
/// named "shard 1", "shard 2", ... in errors ([`merge_named`] takes their names).
pub fn merge(texts: &[String]) -> Result<String> {
    let names: Vec<String> = (1..=texts.len()).map(|k| format!("shard {k}")).collect();
    let shards: Vec<(&str, &str)> = names
        .iter()
        .zip(texts)
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    merge_named(&shards)
}

/// The start of the first line of the text of every map, of any model ([`MapConfig::header`]):
/// the format's name and version.
pub const HEADER_PREFIX: &str = "# saltus map format=2 ";

/// The starts of the header lines of the two formats before [`HEADER_PREFIX`] (the paper's
/// model's `# saltus map x=...` and a scenario's `# saltus hybrid-map ...`, whose cells had
/// other columns), which [`merge`] refuses with an error that says so.
const OLD_PREFIXES: [&str; 2] = ["# saltus map x=", "# saltus hybrid-map "];

/// [`merge`] of `(name, text)` pairs. Every shard is checked in full before anything is joined:
/// the header names a valid grid and is written as [`MapConfig::header`] writes it, all shards
/// share it, the columns are the map's, every line has every field in the form [`to_text`]
/// writes it (as many groups and components as the header says), the cells are whole
/// consecutive rows of the grid in row-major order with the grid's `x` and `y` values, the
/// text ends with a newline, and no row is in two shards or in none. An error
/// ([`Error::Shard`]) names the shard and the 1-based line at fault; missing rows give
/// [`Error::ShardsIncomplete`].
pub fn merge_named(shards: &[(&str, &str)]) -> Result<String> {
    merge_shards::<Header>(shards)
}

/// A kind of map text, whose shards [`merge_shards`] checks and joins: a header line naming the
/// grid, a line of column names, one line per cell in row-major order.
pub(crate) trait ShardFormat: Sized {
    /// The column names, as the second line writes them.
    fn columns(&self) -> String;
    /// The header line `header` of the shard `file`, checked (an error names line 1).
    fn parse(file: &str, header: &str) -> Result<Self>;
    /// The grid's `(columns, rows)`: cells per row, rows.
    fn grid(&self) -> (usize, usize);
    /// Checks one cell line against the grid: its `(ix, iy)`, or what is wrong with it.
    fn check_cell(&self, line: &str) -> std::result::Result<(usize, usize), String>;
}

/// The one merge of map shards of a [`ShardFormat`]: every shard is checked in full before
/// anything is joined (the header as the first shard's, the columns, every cell, whole
/// consecutive rows, the final newline), no row may be in two shards or in none, and the
/// shards' cell lines are joined in row order under the first shard's header.
pub(crate) fn merge_shards<F: ShardFormat>(shards: &[(&str, &str)]) -> Result<String> {
    let (first_name, first_text) = *shards.first().ok_or(Error::Zero { what: "shards" })?;
    let first_header = first_text.split('\n').next().unwrap_or("");
    let head = F::parse(first_name, first_header)?;
    let (nx, ny) = head.grid();
    let mut owner: Vec<Option<(usize, usize)>> = vec![None; ny];
    let mut parts: Vec<(usize, &str)> = Vec::with_capacity(shards.len());
    for (k, (name, text)) in shards.iter().enumerate() {
        let (rows, body) = check_shard(&head, first_header, first_name, name, text)?;
        for iy in rows.clone() {
            let line = 3 + (iy - rows.start) * nx;
            if let Some((other, other_line)) = owner[iy] {
                return Err(shard_error(
                    name,
                    line,
                    format!(
                        "row iy = {iy} is also in {}, line {other_line}",
                        shards[other].0
                    ),
                ));
            }
            owner[iy] = Some((k, line));
        }
        parts.push((rows.start, body));
    }
    let missing = owner.iter().filter(|o| o.is_none()).count();
    if let Some(first) = owner.iter().position(Option::is_none) {
        return Err(Error::ShardsIncomplete {
            missing,
            rows: ny,
            first,
        });
    }
    parts.sort_by_key(|p| p.0);
    let mut s = String::with_capacity(shards.iter().map(|(_, t)| t.len()).sum());
    let _ = writeln!(s, "{first_header}");
    let _ = writeln!(s, "{}", head.columns());
    for (_, body) in parts {
        s.push_str(body);
    }
    Ok(s)
}

impl ShardFormat for Header {
    fn columns(&self) -> String {
        columns(
            &self.cfg.x.param,
            &self.cfg.y.param,
            &self.state,
            self.surfaces,
            self.cfg.sampled(),
        )
        .join(",")
    }
    fn parse(file: &str, header: &str) -> Result<Self> {
        parse_header(file, header)
    }
    fn grid(&self) -> (usize, usize) {
        (self.cfg.x.n, self.cfg.y.n)
    }
    fn check_cell(&self, line: &str) -> std::result::Result<(usize, usize), String> {
        check_cell(self, line)
    }
}

pub(crate) fn shard_error(file: &str, line: usize, problem: impl Into<String>) -> Error {
    Error::Shard {
        file: file.to_string(),
        line,
        problem: problem.into(),
    }
}

/// The `key=value` fields of a map's header line after its prefix, in a fixed order of keys,
/// as [`ShardFormat::parse`] reads them: every problem is an [`Error::Shard`] on line 1.
pub(crate) struct Fields<'a> {
    file: &'a str,
    keys: &'a [&'a str],
    values: Vec<&'a str>,
}

impl<'a> Fields<'a> {
    /// The fields of `header` (of the shard `file`) after `prefix`, one per key of `keys` in
    /// order; `missing` is the problem of a line without the prefix.
    pub(crate) fn read(
        file: &'a str,
        header: &'a str,
        prefix: &str,
        missing: &str,
        keys: &'a [&'a str],
    ) -> Result<Self> {
        let bad = |problem: String| shard_error(file, 1, problem);
        let rest = header
            .strip_prefix(prefix)
            .ok_or_else(|| bad(missing.into()))?;
        let fields: Vec<&str> = rest.split(' ').collect();
        if fields.len() != keys.len() {
            return Err(bad(format!(
                "the header has {} fields, a map's has {}",
                fields.len(),
                keys.len()
            )));
        }
        let mut values = Vec::with_capacity(keys.len());
        for (key, field) in keys.iter().zip(&fields) {
            let value = field
                .strip_prefix(key)
                .and_then(|v| v.strip_prefix('='))
                .ok_or_else(|| bad(format!("expected the field {key}=..., found '{field}'")))?;
            values.push(value);
        }
        Ok(Fields { file, keys, values })
    }

    /// The error of `problem` on the header line.
    pub(crate) fn bad(&self, problem: String) -> Error {
        shard_error(self.file, 1, problem)
    }

    /// Field `i` as written.
    pub(crate) fn text(&self, i: usize) -> &'a str {
        self.values[i]
    }

    fn number(&self, key: &str, v: &str) -> Result<f64> {
        v.parse::<f64>()
            .map_err(|_| self.bad(format!("{key} = '{v}' is not a number")))
    }

    /// Field `i` as a number.
    pub(crate) fn num(&self, i: usize) -> Result<f64> {
        self.number(self.keys[i], self.values[i])
    }

    /// Field `i` as a count.
    pub(crate) fn count(&self, i: usize) -> Result<u64> {
        let (key, v) = (self.keys[i], self.values[i]);
        v.parse::<u64>()
            .map_err(|_| self.bad(format!("{key} = '{v}' is not a count")))
    }

    /// Field `i` as `true` or `false`.
    pub(crate) fn flag(&self, i: usize) -> Result<bool> {
        let (key, v) = (self.keys[i], self.values[i]);
        v.parse::<bool>()
            .map_err(|_| self.bad(format!("{key} = '{v}' is not true or false")))
    }

    /// Field `i` as an axis `param:from:to:n`: the parameter as `param` reads its name (or
    /// says what is wrong with it), the ends and the count.
    pub(crate) fn axis<P>(
        &self,
        i: usize,
        param: impl FnOnce(&str) -> std::result::Result<P, String>,
    ) -> Result<(P, f64, f64, usize)> {
        let (key, v) = (self.keys[i], self.values[i]);
        let f: Vec<&str> = v.split(':').collect();
        if f.len() != 4 {
            return Err(self.bad(format!("{key} = '{v}' is not of the form param:from:to:n")));
        }
        let p = param(f[0]).map_err(|e| self.bad(format!("{key} = '{v}': {e}")))?;
        let n = f[3]
            .parse::<usize>()
            .map_err(|_| self.bad(format!("{key} = '{v}': '{}' is not a count", f[3])))?;
        Ok((p, self.number(key, f[1])?, self.number(key, f[2])?, n))
    }
}

/// Checks the fields every map's cell line starts with (`ix`, `iy`, the two axes' values,
/// `regime`, `code`) against a grid of `nx x ny` cells whose values are `xv(ix)` and `yv(iy)`:
/// each written as the text writes it, inside the grid, the grid's values (to the bit), a
/// regime and its code. Returns `(ix, iy, regime)`.
pub(crate) fn check_cell_start(
    f: &[&str],
    (nx, ny): (usize, usize),
    xv: impl Fn(usize) -> f64,
    yv: impl Fn(usize) -> f64,
) -> std::result::Result<(usize, usize, Classified), String> {
    let ix: usize = canonical("ix", f[0], "a column index")?;
    let iy: usize = canonical("iy", f[1], "a row index")?;
    if ix >= nx {
        return Err(format!("ix = {ix} is outside the grid's {nx} columns"));
    }
    if iy >= ny {
        return Err(format!("iy = {iy} is outside the grid's {ny} rows"));
    }
    let x: f64 = real("x", f[2], "a number")?;
    let y: f64 = real("y", f[3], "a number")?;
    if x.to_bits() != xv(ix).to_bits() {
        return Err(format!(
            "x = {x} is not the grid's value {} at ix = {ix}",
            xv(ix)
        ));
    }
    if y.to_bits() != yv(iy).to_bits() {
        return Err(format!(
            "y = {y} is not the grid's value {} at iy = {iy}",
            yv(iy)
        ));
    }
    let Some(regime) = Classified::from_label(f[4]) else {
        return Err(format!("regime = '{}' is not a regime", f[4]));
    };
    let code: u32 = canonical("code", f[5], "a regime code")?;
    if code != regime.code() {
        return Err(format!(
            "code = {code} is not the code {} of regime {}",
            regime.code(),
            f[4]
        ));
    }
    Ok((ix, iy, regime))
}

/// The header a shard's first line names, checked: every field present, in order, of its type,
/// a valid grid, and written exactly as [`MapConfig::header`] writes it.
fn parse_header(file: &str, header: &str) -> Result<Header> {
    const KEYS: [&str; 16] = [
        "model",
        "dim",
        "surfaces",
        "state",
        "x",
        "y",
        "transient",
        "keep",
        "tolerance",
        "samples",
        "fresh",
        "f_limit",
        "z_limit",
        "params",
        "source",
        "sha256",
    ];
    if OLD_PREFIXES.iter().any(|p| header.starts_with(p)) {
        return Err(shard_error(
            file,
            1,
            "a map of an earlier saltus (format 1, other columns): this saltus merges format 2 \
             only; recompute the shard with `saltus map`",
        ));
    }
    let h = Fields::read(
        file,
        header,
        HEADER_PREFIX,
        "not a saltus map shard (no '# saltus map format=2' header)",
        &KEYS,
    )?;
    let bad = |problem: String| h.bad(problem);
    let v: Vec<&str> = (0..KEYS.len()).map(|i| h.text(i)).collect();
    let axis = |i: usize| -> Result<Axis> {
        let (p, from, to, n) = h.axis(i, |p| Ok(p.to_string()))?;
        Ok(Axis::new(&p, from, to, n))
    };
    if !is_token(v[0]) {
        return Err(bad(format!("model = '{}' is not a model name", v[0])));
    }
    let dim = h.count(1)? as usize;
    let surfaces = h.count(2)? as usize;
    if dim == 0 || dim > 1 << 16 {
        return Err(bad(format!("dim = {dim} is not a state dimension")));
    }
    if surfaces == 0 || surfaces > MAX_SURFACES {
        return Err(bad(format!(
            "surfaces = {surfaces} is not in 1..={MAX_SURFACES}"
        )));
    }
    let state: Vec<String> = v[3].split(',').map(str::to_string).collect();
    if state.len() != dim || !state.iter().all(|q| is_token(q)) {
        return Err(bad(format!("state = '{}' is not {dim} state names", v[3])));
    }
    let (x, y) = (axis(4)?, axis(5)?);
    let cfg = MapConfig {
        x,
        y,
        run: RunSpec {
            transient: h.count(6)?,
            keep: h.count(7)?,
            tolerance: h.num(8)?,
            samples_per_period: h
                .count(9)?
                .try_into()
                .map_err(|_| bad(format!("samples = '{}' is too large", v[9])))?,
        },
        fresh: h.flag(10)?,
        limits: Admissibility {
            f_min: h.num(11)?,
            z_min: h.num(12)?,
        },
    };
    let grid = || -> Result<()> {
        cfg.x.validate("x")?;
        cfg.y.validate("y")?;
        if cfg.x.param == cfg.y.param {
            return Err(Error::InvalidParameter {
                name: "y",
                value: cfg.y.from,
                requirement: "the two axes must be different parameters",
            });
        }
        Admissibility::new(cfg.limits.f_min, cfg.limits.z_min)?;
        // The paper's maps allow one kept period (its RunConfig), the generic RunSpec two.
        RunSpec {
            keep: cfg.run.keep.max(2),
            ..cfg.run
        }
        .validate()
    };
    if cfg.x.n.checked_mul(cfg.y.n).is_none_or(|c| c > MAX_CELLS) {
        return Err(bad(format!(
            "a grid of {} x {} points is too large (limit {MAX_CELLS})",
            cfg.x.n, cfg.y.n
        )));
    }
    grid().map_err(|e| bad(format!("the header names no valid map: {e}")))?;
    for (i, key) in [(13, "params"), (14, "source")] {
        if v[i].is_empty() {
            continue;
        }
        for (k, pair) in v[i].split(',').enumerate() {
            let ok = pair
                .split_once(':')
                .is_some_and(|(n, x)| is_token(n) && is_token(x));
            if !ok {
                return Err(bad(format!(
                    "{key} item {} = '{pair}' is not name:value",
                    k + 1
                )));
            }
        }
    }
    let sha256 = model_sha256(v[0], v[13], v[14]);
    if v[15] != sha256 {
        return Err(bad(format!(
            "sha256 = '{}' is not the hash {sha256} of the model the header names",
            v[15]
        )));
    }
    let head = Header {
        model: v[0].to_string(),
        dim,
        surfaces,
        state,
        cfg,
        params: v[13].to_string(),
        source: v[14].to_string(),
        sha256,
    };
    if head.text() != header {
        return Err(bad("the header is not written as saltus writes it".into()));
    }
    Ok(head)
}

/// Checks one shard against the map `head` (whose header line is `header`, from shard
/// `first`): returns its rows and its cell lines (each ending with a newline).
fn check_shard<'t, F: ShardFormat>(
    head: &F,
    header: &str,
    first: &str,
    file: &str,
    text: &'t str,
) -> Result<(std::ops::Range<usize>, &'t str)> {
    let columns = head.columns();
    let mut lines = text.split('\n');
    let h = lines.next().unwrap_or("");
    if h != header {
        // Say what is wrong with it if it is malformed, else where it differs from the first's.
        F::parse(file, h)?;
        let problem = match header_difference(header, h) {
            // A scenario whose one-mode engine could not solve a contact set in some shards
            // only: those ran on the crowd engine, the others not.
            Some((field, a, b))
                if field == "model"
                    && [a.as_str(), b.as_str()].contains(&"jumper-structure")
                    && [a.as_str(), b.as_str()].contains(&"crowd-modes-series") =>
            {
                format!(
                    "model is '{b}' here but '{a}' in {first}: the shards ran on different engines (the one-mode engine could not solve a contact set of some shard's cells, which then ran on the crowd engine); set engine = \"crowd\" in the scenario's [run] table and compute every shard again"
                )
            }
            Some((field, a, b)) => format!(
                "{field} is '{b}' here but '{a}' in {first}: the shards come from different runs"
            ),
            None => {
                format!("the header differs from {first}'s: the shards come from different runs")
            }
        };
        return Err(shard_error(file, 1, problem));
    }
    match lines.next() {
        Some(c) if c == columns => {}
        Some(c) => {
            return Err(shard_error(
                file,
                2,
                format!("expected the columns {columns}, found '{c}'"),
            ));
        }
        None => return Err(shard_error(file, 2, "the column names are missing")),
    }
    let Some(body_start) = text
        .match_indices('\n')
        .nth(1)
        .map(|(i, _)| i + 1)
        .filter(|&i| i < text.len())
    else {
        return Err(shard_error(
            file,
            3,
            "the shard has no cells (every shard holds at least one row)",
        ));
    };
    let body = &text[body_start..];
    let Some(body) = body.strip_suffix('\n') else {
        let line = 2 + body.split('\n').count();
        return Err(shard_error(
            file,
            line,
            "the last line is truncated (the text does not end with a newline)",
        ));
    };
    let nx = head.grid().0;
    let mut start_row = 0;
    let mut count = 0;
    for (k, l) in body.split('\n').enumerate() {
        let line = 3 + k;
        let (ix, iy) = head.check_cell(l).map_err(|p| shard_error(file, line, p))?;
        if k == 0 {
            if ix != 0 {
                return Err(shard_error(
                    file,
                    line,
                    format!("the shard starts at ix = {ix}, not at the start of a row"),
                ));
            }
            start_row = iy;
        }
        let want = (k % nx, start_row + k / nx);
        if (ix, iy) != want {
            return Err(shard_error(
                file,
                line,
                format!(
                    "expected the cell ix = {}, iy = {} here, found ix = {ix}, iy = {iy}",
                    want.0, want.1
                ),
            ));
        }
        count = k + 1;
    }
    if count % nx != 0 {
        return Err(shard_error(
            file,
            2 + count,
            format!(
                "the last row is incomplete: {} of its {nx} cells",
                count % nx
            ),
        ));
    }
    Ok((start_row..start_row + count / nx, &text[body_start..]))
}

/// `v` as a real, if it is written as a map's CSV writes it ([`float_text`]; `what` names the
/// type in the problem).
pub(crate) fn real(name: &str, v: &str, what: &str) -> std::result::Result<f64, String> {
    match v.parse::<f64>() {
        Ok(x) if float_text(x) == v => Ok(x),
        _ => Err(format!("{name} = '{v}' is not {what}")),
    }
}

/// `v` as a `T`, if it is written as `T` writes it (`what` names the type in the problem).
pub(crate) fn canonical<T: std::str::FromStr + ToString>(
    name: &str,
    v: &str,
    what: &str,
) -> std::result::Result<T, String> {
    match v.parse::<T>() {
        Ok(x) if x.to_string() == v => Ok(x),
        _ => Err(format!("{name} = '{v}' is not {what}")),
    }
}

/// Checks one cell line against the grid: every field of its column's type and written as
/// [`to_text`] writes it ([`columns`]: counts, reals, `true`/`false`), `x` and `y` the grid's
/// values at `ix` and `iy`, the code the regime's, a periodic regime's period its
/// periodicity, `admissible` that of every group. Returns `(ix, iy)`.
fn check_cell(head: &Header, line: &str) -> std::result::Result<(usize, usize), String> {
    let cfg = &head.cfg;
    let names = columns(
        &cfg.x.param,
        &cfg.y.param,
        &head.state,
        head.surfaces,
        cfg.sampled(),
    );
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != names.len() {
        return Err(format!("{} fields, a cell has {}", f.len(), names.len()));
    }
    let (ix, iy, regime) = check_cell_start(
        &f,
        (cfg.x.n, cfg.y.n),
        |i| cfg.x.value(i),
        |i| cfg.y.value(i),
    )?;
    let period: usize = canonical("period", f[6], "a period")?;
    if period > crate::analysis::classify::MAX_PERIOD {
        return Err(format!("period = {period} is above 64"));
    }
    if let Classified::Periodic(n) = regime
        && n != period
    {
        return Err(format!("period = {period} but the regime is {}", f[4]));
    }
    let mut groups_ok = true;
    for (name, v) in names.iter().zip(&f).skip(7) {
        if name == "admissible" || name.ends_with("_admissible") {
            let ok: bool = canonical(name, v, "true or false")?;
            if name != "admissible" {
                groups_ok &= ok;
            }
        } else {
            real(name, v, "a number")?;
        }
    }
    if head.surfaces > 1 && f[11] != groups_ok.to_string() {
        return Err(format!(
            "admissible = {} but the groups' admissibility is {groups_ok}",
            f[11]
        ));
    }
    Ok((ix, iy))
}

/// The largest `|x_i|` of an initial state of a basin grid: `1e100`, the bound the paper's
/// model puts on every state ([`crate::models::jumper_floor::model::MAX_STATE`]), beyond which the exact solution's
/// terms overflow.
pub const MAX_INITIAL: f64 = 1e100;

/// A basin grid's configuration: initial conditions at `tau = 0` on a 2-D slice of the state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasinConfig {
    /// The state the other components are fixed at (the model's rest state if `None`).
    pub base: Option<Vec<f64>>,
    /// The component varied along a row, with its range and count.
    pub a: (usize, (f64, f64, usize)),
    /// The component varied from row to row, with its range and count.
    pub b: (usize, (f64, f64, usize)),
    /// How each initial condition is run.
    pub run: RunSpec,
}

impl BasinConfig {
    /// Checks the slice against `sys`, the ranges, the grid size and the run.
    pub fn validate<S: Hybrid>(&self, sys: &S) -> Result<()> {
        let n = sys.dim();
        for (name, (i, _)) in [("a", self.a), ("b", self.b)] {
            if i >= n {
                return Err(Error::InvalidParameter {
                    name,
                    value: i as f64,
                    requirement: "the state component must be below the model's dimension",
                });
            }
        }
        if self.a.0 == self.b.0 {
            return Err(Error::InvalidParameter {
                name: "b",
                value: self.b.0 as f64,
                requirement: "the two varied components must differ",
            });
        }
        if let Some(x) = &self.base
            && (x.len() != n || x.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::InvalidParameter {
                name: "base state",
                value: x.len() as f64,
                requirement: "must have the model's dimension and finite components",
            });
        }
        if let Some(&v) = self.base.iter().flatten().find(|v| v.abs() > MAX_INITIAL) {
            return Err(Error::InvalidParameter {
                name: "base state",
                value: v,
                requirement: "state components must lie in [-1e100, 1e100]",
            });
        }
        check_range("a", self.a.1)?;
        check_range("b", self.b.1)?;
        for (name, (_, (from, to, _))) in [("a", self.a), ("b", self.b)] {
            // Every grid value lies between the ends.
            if let Some(v) = [from, to].into_iter().find(|v| v.abs() > MAX_INITIAL) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    requirement: "state components must lie in [-1e100, 1e100]",
                });
            }
        }
        let cells = self.a.1.2.saturating_mul(self.b.1.2);
        if cells > MAX_CELLS {
            return Err(Error::TooLarge {
                what: "grid points",
                requested: cells as u64,
                limit: MAX_CELLS as u64,
            });
        }
        self.run.validate()
    }

    /// The initial condition of cell `(ia, ib)`.
    pub fn initial<S: Hybrid>(&self, sys: &S, ia: usize, ib: usize) -> Vec<f64> {
        let mut x = self.base.clone().unwrap_or_else(|| sys.rest_state());
        x[self.a.0] = grid_value(self.a.1, ia);
        x[self.b.0] = grid_value(self.b.1, ib);
        x
    }
}

/// An attractor found in a basin computation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attractor {
    /// Its number (in the order first met, row by row).
    pub id: usize,
    /// Its label (that of the first initial condition that reached it).
    pub regime: Classified,
    /// Periodicity of its Poincare points (0 for none).
    pub period: usize,
    /// Bounding box `[min, max]` of its Poincare points, per component.
    pub bounds: Vec<[f64; 2]>,
    /// Mean Poincare point.
    pub mean: Vec<f64>,
    /// How many grid points go to it.
    pub count: usize,
    /// Some of its Poincare points (at most 2000).
    pub points: Vec<Vec<f64>>,
}

/// The outcome of one initial condition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BasinCell {
    /// The attractor reached ([`Attractor::id`]).
    pub id: usize,
    /// The label of this run.
    pub regime: Classified,
    /// The periodicity of this run's kept Poincare points.
    pub period: usize,
}

/// Which attractor each initial condition goes to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Basins {
    /// Configuration.
    pub config: BasinConfig,
    /// One cell per grid point, row-major (rows along component `b`, columns along `a`).
    pub cells: Vec<BasinCell>,
    /// The attractors.
    pub attractors: Vec<Attractor>,
}

impl Basins {
    /// The basins as a table, one row per initial condition (row-major: rows along component
    /// `b`, columns along `a`), named by docs/conventions.md: `i`, `j` (grid positions along
    /// `a` and `b`, from 0), the initial values of the two components in columns named by
    /// them (`names`: the state names of `a` and `b`, e.g. `z1`, `w`), the `attractor` reached
    /// (numbered from 1), its `regime`, and this run's own `run_regime` and `period`.
    /// `metadata` describes the run.
    pub fn table(
        &self,
        names: [&str; 2],
        metadata: Vec<(String, String)>,
    ) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table};
        let (ra, rb) = (self.config.a.1, self.config.b.1);
        let na = ra.2;
        let n = self.cells.len();
        let (mut regime, mut run_regime) = (Labels::default(), Labels::default());
        for c in &self.cells {
            regime.push(&self.attractors[c.id].regime.label());
            run_regime.push(&c.regime.label());
        }
        let u = |f: &dyn Fn(usize) -> usize| (0..n).map(|i| f(i) as u64).collect::<Vec<u64>>();
        Table::new(metadata)
            .with("i", u(&|i| i % na))?
            .with("j", u(&|i| i / na))?
            .with(
                names[0],
                (0..n).map(|i| grid_value(ra, i % na)).collect::<Vec<f64>>(),
            )?
            .with(
                names[1],
                (0..n).map(|i| grid_value(rb, i / na)).collect::<Vec<f64>>(),
            )?
            .with("attractor", u(&|i| self.cells[i].id + 1))?
            .with("regime", regime)?
            .with("run_regime", run_regime)?
            .with("period", u(&|i| self.cells[i].period))
    }
}

/// What one initial condition of a basin grid settles to: its regime, period and kept Poincare
/// points, with their bounds and mean per component. Computed for any block of rows by
/// [`basin_signatures`] and numbered into attractors by [`basins_from_signatures`], so a grid
/// can be split across processes and joined into exactly the [`Basins`] of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasinSignature {
    /// Regime.
    pub regime: Classified,
    /// Period (0 for none).
    pub period: usize,
    /// Kept Poincare points (full states).
    pub points: Vec<StateVec>,
    /// `[min, max]` of each component over the points.
    pub bounds: Vec<[f64; 2]>,
    /// Mean of each component.
    pub mean: Vec<f64>,
}

fn signature(regime: Classified, period: usize, pts: Vec<StateVec>) -> BasinSignature {
    let n = pts.first().map_or(0, |p| p.len());
    let mut b = vec![[f64::INFINITY, f64::NEG_INFINITY]; n];
    let mut m = vec![0.0; n];
    for p in &pts {
        for i in 0..n {
            b[i][0] = b[i][0].min(p[i]);
            b[i][1] = b[i][1].max(p[i]);
            m[i] += p[i] / pts.len() as f64;
        }
    }
    BasinSignature {
        regime,
        period,
        points: pts,
        bounds: b,
        mean: m,
    }
}

/// Periodic attractors up to this period are told apart by their points; longer ones, like
/// chaotic ones, by the bounding box and mean of their Poincare sets (a long-period label can
/// flicker from one initial condition to the next on the same attractor).
const SHORT_PERIOD: usize = 16;

fn short(r: Classified) -> bool {
    matches!(r, Classified::Bobbing) || matches!(r, Classified::Periodic(n) if n <= SHORT_PERIOD)
}

fn same(a: &BasinSignature, b: &Attractor) -> bool {
    if (short(a.regime) || short(b.regime)) && a.regime != b.regime {
        return false;
    }
    if short(a.regime) {
        let norm = |p: &[f64]| p.iter().fold(0.0_f64, |s, x| s.hypot(*x));
        return a.points.iter().all(|p| {
            b.points
                .iter()
                .any(|q| distance(p, q) < 1e-4 * (1.0 + norm(p)))
        });
    }
    let scale = b.bounds.iter().map(|r| r[1] - r[0]).fold(1e-3, f64::max);
    let close = |x: f64, y: f64| (x - y).abs() < 0.05 * scale;
    a.bounds
        .iter()
        .zip(&b.bounds)
        .all(|(p, q)| close(p[0], q[0]) && close(p[1], q[1]))
        && a.mean.iter().zip(&b.mean).all(|(x, y)| close(*x, *y))
}

/// Computes the basins of `sys` (in parallel over rows; attractors numbered in row-major
/// order, so the result does not depend on the number of threads). `watch` ticks after
/// each initial condition and is checked before each and every period.
pub fn basins<S: Hybrid>(sys: &S, cfg: &BasinConfig, watch: &dyn Watch) -> Result<Basins> {
    let sigs = basin_signatures(sys, cfg, 0..cfg.b.1.2, watch)?;
    basins_from_signatures(sys, cfg, &sigs)
}

/// The signatures of the cells of rows `rows` (values of the second component `b`), in
/// row-major order (in parallel over rows). `watch` ticks after each cell and is checked before each cell and every period.
pub fn basin_signatures<S: Hybrid>(
    sys: &S,
    cfg: &BasinConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<BasinSignature>> {
    cfg.validate(sys)?;
    signatures_validated(sys, cfg, rows, watch)
}

/// [`basin_signatures`] of a grid the caller has validated (the paper's rules allow one kept
/// period, [`RunSpec::validate`] two).
pub(crate) fn signatures_validated<S: Hybrid>(
    sys: &S,
    cfg: &BasinConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<BasinSignature>> {
    if rows.end > cfg.b.1.2 || rows.start > rows.end {
        return Err(Error::InvalidParameter {
            name: "rows",
            value: rows.end as f64,
            requirement: "rows must lie within the grid",
        });
    }
    Ok(rows
        .into_par_iter()
        .map(|ib| {
            (0..cfg.a.1.2)
                .map(|ia| {
                    watch.check()?;
                    let x0 = cfg.initial(sys, ia, ib);
                    let k = run_validated(sys, &x0, &cfg.run, &Record::NOTHING, None, watch)?;
                    watch.tick();
                    Ok(signature(k.regime, k.period, k.poincare))
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect())
}

/// Numbers the signatures of a whole grid (row-major order, as [`basin_signatures`] of all
/// rows gives them, or its blocks of rows concatenated in order) into attractors.
pub fn basins_from_signatures<S: Hybrid>(
    sys: &S,
    cfg: &BasinConfig,
    sigs: &[BasinSignature],
) -> Result<Basins> {
    cfg.validate(sys)?;
    number_validated(cfg, sigs)
}

/// [`basins_from_signatures`] of a grid the caller has validated.
pub(crate) fn number_validated(cfg: &BasinConfig, sigs: &[BasinSignature]) -> Result<Basins> {
    if sigs.len() != cfg.a.1.2 * cfg.b.1.2 {
        return Err(Error::InvalidParameter {
            name: "signatures",
            value: sigs.len() as f64,
            requirement: "there must be one for each cell of the grid",
        });
    }
    let mut attractors: Vec<Attractor> = Vec::new();
    let mut cells = Vec::with_capacity(sigs.len());
    for s in sigs {
        let id = match attractors.iter().position(|a| same(s, a)) {
            Some(i) => i,
            None => {
                attractors.push(Attractor {
                    id: attractors.len(),
                    regime: s.regime,
                    period: s.period,
                    bounds: s.bounds.clone(),
                    mean: s.mean.clone(),
                    count: 0,
                    points: s.points.iter().take(2000).map(|p| p.to_vec()).collect(),
                });
                attractors.len() - 1
            }
        };
        attractors[id].count += 1;
        cells.push(BasinCell {
            id,
            regime: s.regime,
            period: s.period,
        });
    }
    Ok(Basins {
        config: cfg.clone(),
        cells,
        attractors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::jumper_floor::JumperFloor;
    use crate::models::jumper_floor::model::Params;

    fn small() -> (JumperFloor, MapConfig) {
        let sys = JumperFloor::new(Params::new(0.1, 0.9, 1.0).unwrap()).unwrap();
        let cfg = MapConfig {
            x: Axis::new("omega", 0.8, 1.2, 3),
            y: Axis::new("eta", 0.5, 1.5, 2),
            run: RunSpec {
                transient: 40,
                keep: 20,
                tolerance: 1e-6,
                samples_per_period: 0,
            },
            fresh: false,
            limits: Default::default(),
        };
        (sys, cfg)
    }

    #[test]
    fn text_merges_and_header_roundtrips() {
        let (sys, cfg) = small();
        let rows = compute(&sys, &cfg, &|| {}).unwrap();
        let whole = to_text(&sys, &cfg, &rows);
        let a = to_text(&sys, &cfg, &rows[0..1]);
        let b = to_text(&sys, &cfg, &rows[1..2]);
        assert_eq!(merge(&[b.clone(), a.clone()]).unwrap(), whole);
        let e = merge(std::slice::from_ref(&a)).unwrap_err();
        assert!(matches!(e, Error::ShardsIncomplete { first: 1, .. }), "{e}");
        let bad = b.replacen(",P1,1,", ",P1,2,", 1);
        if bad != b {
            let e = merge(&[a, bad]).unwrap_err();
            assert!(matches!(e, Error::Shard { line: 3, .. }), "{e}");
        }
    }

    #[test]
    fn unknown_axis() {
        let (sys, mut cfg) = small();
        cfg.y.param = "mu".into();
        assert!(matches!(
            compute(&sys, &cfg, &|| {}).unwrap_err(),
            Error::UnknownParameter { .. }
        ));
    }
}
