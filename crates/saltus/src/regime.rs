//! Parameter-plane regime maps and basins of attraction.
//!
//! A map classifies every point of a grid in two parameters ([`crate::lyapunov::classify`]:
//! bobbing, airborne, P-n jumping, chaotic, long-period) with its largest Lyapunov exponent, force extreme
//! and admissibility. Rows (fixed `y`) are independent and run in parallel; along a row the
//! initial condition is continued from the previous point, as in a sweep (unless `fresh`). A map
//! can be cut into shards of whole rows, which [`merge`] joins into exactly the text a single run
//! writes.
//!
//! Basins: for a grid of initial conditions `(z, z')` at `tau = 0`, the attractor each one goes
//! to, identified by its Poincare set: periodic attractors by their points, chaotic ones by the
//! bounding box and mean of their points.

use crate::error::{Error, Result};
use crate::grid::{check_range, grid_value};
use crate::lyapunov::{Classified, exponents_with_extremes};
use crate::model::{Admissibility, Params, State, SweepParam};
use crate::simulate::RunConfig;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

pub use crate::grid::MAX_CELLS;

/// One axis of a grid: `n` values from `from` to `to`, both included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The parameter (for maps).
    pub param: SweepParam,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (at least 2).
    pub n: usize,
}

impl Axis {
    /// The `i`-th value.
    pub fn value(&self, i: usize) -> f64 {
        grid_value((self.from, self.to, self.n), i)
    }

    fn validate(&self, name: &'static str) -> Result<()> {
        check_range(name, (self.from, self.to, self.n))
    }
}

/// A regime map's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapConfig {
    /// Horizontal axis (along a row).
    pub x: Axis,
    /// Vertical axis (one row per value).
    pub y: Axis,
    /// The other parameters.
    pub base: Params,
    /// Periods discarded at each point.
    pub transient: u64,
    /// Periods kept at each point.
    pub keep: u64,
    /// Start every point from rest instead of continuing along the row.
    pub fresh: bool,
    /// Admissibility limits.
    pub admissibility: Admissibility,
    /// Periodicity tolerance.
    pub tolerance: f64,
}

impl MapConfig {
    /// Checks the grid and sizes.
    pub fn validate(&self) -> Result<()> {
        self.x.validate("x")?;
        self.y.validate("y")?;
        if self.x.param == self.y.param {
            return Err(Error::InvalidParameter {
                name: "y",
                value: self.y.from,
                requirement: "the two axes must be different parameters",
            });
        }
        let cells = self.x.n.saturating_mul(self.y.n);
        if cells > MAX_CELLS {
            return Err(Error::TooLarge {
                what: "grid points",
                requested: cells as u64,
                limit: MAX_CELLS as u64,
            });
        }
        for (i, j) in [
            (0, 0),
            (self.x.n - 1, self.y.n - 1),
            (0, self.y.n - 1),
            (self.x.n - 1, 0),
        ] {
            self.params(i, j)?;
        }
        self.run_config().validate()
    }

    fn params(&self, ix: usize, iy: usize) -> Result<Params> {
        let p = self.x.param.apply(self.base, self.x.value(ix))?;
        self.y.param.apply(p, self.y.value(iy))
    }

    fn run_config(&self) -> RunConfig {
        RunConfig::poincare_only(
            self.transient,
            self.keep,
            self.admissibility,
            self.tolerance,
        )
    }

    /// The first line of a map's text, which names the whole grid (shards of one map share it).
    pub fn header(&self) -> String {
        format!(
            "# saltus map x={}:{}:{}:{} y={}:{}:{}:{} gamma={} omega={} eta={} transient={} keep={} fresh={} f_limit={} z_limit={} tolerance={}",
            self.x.param.name(),
            self.x.from,
            self.x.to,
            self.x.n,
            self.y.param.name(),
            self.y.from,
            self.y.to,
            self.y.n,
            self.base.gamma,
            self.base.omega,
            self.base.eta,
            self.transient,
            self.keep,
            self.fresh,
            self.admissibility.f_min,
            self.admissibility.z_min,
            self.tolerance
        )
    }
}

/// One classified grid point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Column.
    pub ix: usize,
    /// Row.
    pub iy: usize,
    /// `x` value.
    pub x: f64,
    /// `y` value.
    pub y: f64,
    /// Regime.
    pub regime: Classified,
    /// Largest Lyapunov exponent per forcing period.
    pub lambda1: f64,
    /// `min f` over the kept periods.
    pub f_min: f64,
    /// `max z` over the kept periods.
    pub z_max: f64,
    /// `f_min >= f_limit` and `z_min >= z_limit`.
    pub admissible: bool,
}

/// Computes rows `rows` of the map (in parallel over rows; each row in order).
pub fn compute_rows(
    cfg: &MapConfig,
    rows: std::ops::Range<usize>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<Cell>>> {
    cfg.validate()?;
    if rows.end > cfg.y.n || rows.start > rows.end {
        return Err(Error::InvalidParameter {
            name: "shard",
            value: rows.end as f64,
            requirement: "rows must lie within the grid",
        });
    }
    let run = cfg.run_config();
    rows.into_par_iter()
        .map(|iy| {
            let mut start = State::at_rest(0.0);
            let mut row = Vec::with_capacity(cfg.x.n);
            for ix in 0..cfg.x.n {
                let p = cfg.params(ix, iy)?;
                let e = exponents_with_extremes(
                    p,
                    if cfg.fresh {
                        State::at_rest(0.0)
                    } else {
                        start
                    },
                    &run,
                )?;
                let last = *e.poincare.last().expect("at least one kept period");
                start = State {
                    tau: 0.0,
                    z: last[0],
                    zdot: last[1],
                };
                let ex = e.extremes.expect("extremes were asked for");
                row.push(Cell {
                    ix,
                    iy,
                    x: cfg.x.value(ix),
                    y: cfg.y.value(iy),
                    regime: e.classify(cfg.tolerance),
                    lambda1: e.exponents_per_period[0],
                    f_min: ex.f_min,
                    z_max: ex.z_max,
                    admissible: ex.f_min >= cfg.admissibility.f_min
                        && ex.z_min >= cfg.admissibility.z_min,
                });
                tick();
            }
            Ok(row)
        })
        .collect()
}

/// The rows of shard `k` of `n` (1-based): a contiguous block.
pub fn shard_rows(cfg: &MapConfig, k: usize, n: usize) -> Result<std::ops::Range<usize>> {
    if n == 0 || k == 0 || k > n || n > cfg.y.n {
        return Err(Error::InvalidParameter {
            name: "shard",
            value: k as f64,
            requirement: "must be K/N with 1 <= K <= N <= the number of rows",
        });
    }
    let rows = cfg.y.n;
    Ok((k - 1) * rows / n..k * rows / n)
}

/// The column names of a map's text.
pub const COLUMNS: &str = "ix,iy,x,y,regime,code,lambda1,f_min,z_max,admissible";

/// A map's (or shard's) text: the header line, the column names and one line per cell, in
/// row-major order.
pub fn to_text(cfg: &MapConfig, rows: &[Vec<Cell>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", cfg.header());
    let _ = writeln!(s, "{COLUMNS}");
    for c in rows.iter().flatten() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            c.ix,
            c.iy,
            c.x,
            c.y,
            c.regime.label(),
            c.regime.code(),
            c.lambda1,
            c.f_min,
            c.z_max,
            c.admissible
        );
    }
    s
}

/// Joins the texts of the shards of one map into the text of the whole map, checking that they
/// share a header and cover every cell exactly once. The shards are named "shard 1", "shard 2",
/// ... in errors; [`merge_named`] takes their names.
pub fn merge(texts: &[String]) -> Result<String> {
    let names: Vec<String> = (1..=texts.len()).map(|k| format!("shard {k}")).collect();
    let shards: Vec<(&str, &str)> = names
        .iter()
        .zip(texts)
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    merge_named(&shards)
}

/// [`merge`] of `(name, text)` pairs. Every shard is checked in full before anything is joined:
/// the header names a valid grid, the columns are the map's, every line has every field in the
/// form [`to_text`] writes it, the cells are whole consecutive rows of that grid in row-major
/// order with the grid's `x` and `y` values, the text ends with a newline, and no row is in two
/// shards or in none. An error names the shard and the line at fault.
pub fn merge_named(shards: &[(&str, &str)]) -> Result<String> {
    let (first_name, first_text) = *shards.first().ok_or(Error::Zero { what: "shards" })?;
    let first_header = first_text.split('\n').next().unwrap_or("");
    let cfg = parse_shard_header(first_name, first_header)?;
    // The owner (shard, line) of each row, and each shard's rows.
    let mut owner: Vec<Option<(usize, usize)>> = vec![None; cfg.y.n];
    let mut parts: Vec<(usize, &str)> = Vec::with_capacity(shards.len());
    for (k, (name, text)) in shards.iter().enumerate() {
        let (rows, body) = check_shard(&cfg, first_header, first_name, name, text)?;
        for iy in rows.clone() {
            let line = 3 + (iy - rows.start) * cfg.x.n;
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
            rows: cfg.y.n,
            first,
        });
    }
    parts.sort_by_key(|p| p.0);
    let mut s = String::with_capacity(shards.iter().map(|(_, t)| t.len()).sum());
    let _ = writeln!(s, "{first_header}");
    let _ = writeln!(s, "{COLUMNS}");
    for (_, body) in parts {
        s.push_str(body);
    }
    Ok(s)
}

fn shard_error(file: &str, line: usize, problem: impl Into<String>) -> Error {
    Error::Shard {
        file: file.to_string(),
        line,
        problem: problem.into(),
    }
}

/// The configuration a shard's header line names, checked: every field present, in order, of its
/// type, a valid grid, and written exactly as [`MapConfig::header`] writes it.
fn parse_shard_header(file: &str, header: &str) -> Result<MapConfig> {
    let bad = |problem: String| shard_error(file, 1, problem);
    let rest = header
        .strip_prefix("# saltus map ")
        .ok_or_else(|| bad("not a saltus map shard (no '# saltus map' header)".into()))?;
    let keys = [
        "x",
        "y",
        "gamma",
        "omega",
        "eta",
        "transient",
        "keep",
        "fresh",
        "f_limit",
        "z_limit",
        "tolerance",
    ];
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
    let num = |key: &str, v: &str| -> Result<f64> {
        v.parse::<f64>()
            .map_err(|_| bad(format!("{key} = '{v}' is not a number")))
    };
    let count = |key: &str, v: &str| -> Result<u64> {
        v.parse::<u64>()
            .map_err(|_| bad(format!("{key} = '{v}' is not a count")))
    };
    let axis = |key: &str, v: &str| -> Result<Axis> {
        let f: Vec<&str> = v.split(':').collect();
        if f.len() != 4 {
            return Err(bad(format!(
                "{key} = '{v}' is not of the form param:from:to:n"
            )));
        }
        let param = SweepParam::from_name(f[0])
            .ok_or_else(|| bad(format!("{key} = '{v}': unknown parameter '{}'", f[0])))?;
        let n = f[3]
            .parse::<usize>()
            .map_err(|_| bad(format!("{key} = '{v}': '{}' is not a count", f[3])))?;
        Ok(Axis {
            param,
            from: num(key, f[1])?,
            to: num(key, f[2])?,
            n,
        })
    };
    let (x, y) = (axis("x", values[0])?, axis("y", values[1])?);
    let cells = x.n.checked_mul(y.n).filter(|&c| c <= MAX_CELLS);
    if cells.is_none() {
        return Err(bad(format!(
            "a grid of {} x {} points is too large (limit {MAX_CELLS})",
            x.n, y.n
        )));
    }
    let cfg = MapConfig {
        x,
        y,
        base: Params {
            gamma: num("gamma", values[2])?,
            omega: num("omega", values[3])?,
            eta: num("eta", values[4])?,
        },
        transient: count("transient", values[5])?,
        keep: count("keep", values[6])?,
        fresh: values[7]
            .parse::<bool>()
            .map_err(|_| bad(format!("fresh = '{}' is not true or false", values[7])))?,
        admissibility: Admissibility {
            f_min: num("f_limit", values[8])?,
            z_min: num("z_limit", values[9])?,
        },
        tolerance: num("tolerance", values[10])?,
    };
    cfg.validate()
        .map_err(|e| bad(format!("the header names no valid map: {e}")))?;
    if cfg.header() != header {
        return Err(bad("the header is not written as saltus writes it".into()));
    }
    Ok(cfg)
}

/// Checks one shard against the map `cfg` (whose header line is `header`, from shard `first`):
/// returns its rows and its cell lines (each ending with a newline).
fn check_shard<'t>(
    cfg: &MapConfig,
    header: &str,
    first: &str,
    file: &str,
    text: &'t str,
) -> Result<(std::ops::Range<usize>, &'t str)> {
    let mut lines = text.split('\n');
    let h = lines.next().unwrap_or("");
    if h != header {
        // Say what is wrong with it if it is malformed, else that it is another map's.
        parse_shard_header(file, h)?;
        return Err(shard_error(
            file,
            1,
            format!("the header differs from {first}'s: the shards come from different maps"),
        ));
    }
    match lines.next() {
        Some(COLUMNS) => {}
        Some(c) => {
            return Err(shard_error(
                file,
                2,
                format!("expected the columns {COLUMNS}, found '{c}'"),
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
    let nx = cfg.x.n;
    let mut start_row = 0;
    let mut count = 0;
    for (k, l) in body.split('\n').enumerate() {
        let line = 3 + k;
        let (ix, iy) = check_cell(cfg, l).map_err(|p| shard_error(file, line, p))?;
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

/// Checks one cell line against the grid: ten fields, each of its column's type and written as
/// [`to_text`] writes it, `x` and `y` the grid's values at `ix` and `iy`, the code the regime's.
/// Returns `(ix, iy)`.
fn check_cell(cfg: &MapConfig, line: &str) -> std::result::Result<(usize, usize), String> {
    let f: Vec<&str> = line.split(',').collect();
    let names: Vec<&str> = COLUMNS.split(',').collect();
    if f.len() != names.len() {
        return Err(format!("{} fields, a cell has {}", f.len(), names.len()));
    }
    fn canonical<T: std::str::FromStr + ToString>(
        name: &str,
        v: &str,
        what: &str,
    ) -> std::result::Result<T, String> {
        match v.parse::<T>() {
            Ok(x) if x.to_string() == v => Ok(x),
            _ => Err(format!("{name} = '{v}' is not {what}")),
        }
    }
    let ix: usize = canonical("ix", f[0], "a column index")?;
    let iy: usize = canonical("iy", f[1], "a row index")?;
    if ix >= cfg.x.n {
        return Err(format!(
            "ix = {ix} is outside the grid's {} columns",
            cfg.x.n
        ));
    }
    if iy >= cfg.y.n {
        return Err(format!("iy = {iy} is outside the grid's {} rows", cfg.y.n));
    }
    let x: f64 = canonical("x", f[2], "a number")?;
    let y: f64 = canonical("y", f[3], "a number")?;
    if x.to_bits() != cfg.x.value(ix).to_bits() {
        return Err(format!(
            "x = {x} is not the grid's value {} at ix = {ix}",
            cfg.x.value(ix)
        ));
    }
    if y.to_bits() != cfg.y.value(iy).to_bits() {
        return Err(format!(
            "y = {y} is not the grid's value {} at iy = {iy}",
            cfg.y.value(iy)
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
    for (name, v) in [("lambda1", f[6]), ("f_min", f[7]), ("z_max", f[8])] {
        canonical::<f64>(name, v, "a number")?;
    }
    canonical::<bool>("admissible", f[9], "true or false")?;
    Ok((ix, iy))
}

/// A basin grid's configuration: initial conditions `(z, z')` at `tau = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BasinConfig {
    /// Parameters.
    pub params: Params,
    /// `z` range and count.
    pub z: (f64, f64, usize),
    /// `z'` range and count.
    pub zdot: (f64, f64, usize),
    /// Periods discarded.
    pub transient: u64,
    /// Periods kept to identify the attractor.
    pub keep: u64,
}

impl BasinConfig {
    /// The grid's values of `z` (columns) and of `z'` (rows), both ends included.
    pub fn grid(&self) -> (Vec<f64>, Vec<f64>) {
        let v = |r: (f64, f64, usize)| (0..r.2).map(|i| grid_value(r, i)).collect();
        (v(self.z), v(self.zdot))
    }

    /// Checks the parameters, both ranges, the grid size and the run lengths.
    pub fn validate(&self) -> Result<()> {
        self.params.validated()?;
        check_range("z", self.z)?;
        check_range("zdot", self.zdot)?;
        let cells = self.z.2.saturating_mul(self.zdot.2);
        if cells > MAX_CELLS {
            return Err(Error::TooLarge {
                what: "grid points",
                requested: cells as u64,
                limit: MAX_CELLS as u64,
            });
        }
        self.run_config().validate()
    }

    fn run_config(&self) -> RunConfig {
        RunConfig {
            transient: self.transient,
            periods: self.keep,
            samples_per_period: 0,
            ..RunConfig::default()
        }
    }
}

/// An attractor found in a basin computation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attractor {
    /// Its number (in the order first met, row by row).
    pub id: usize,
    /// Regime.
    pub regime: Classified,
    /// Bounding box `[z_min, z_max, z'_min, z'_max]` of its Poincare points.
    pub bounds: [f64; 4],
    /// Mean Poincare point.
    pub mean: [f64; 2],
    /// How many grid points go to it.
    pub count: usize,
    /// Some of its Poincare points.
    pub points: Vec<[f64; 2]>,
}

/// Which attractor each initial condition goes to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Basins {
    /// Configuration.
    pub config: BasinConfig,
    /// Attractor id per grid point, row-major (`z'` rows, `z` columns).
    pub ids: Vec<usize>,
    /// The attractors.
    pub attractors: Vec<Attractor>,
}

impl Basins {
    /// The basins as a table, one row per initial condition (row-major: `z'` rows, `z`
    /// columns): `iz`, `izdot` (grid indices), the initial `z`, `zdot`, the `attractor` reached
    /// (numbered from 1, as the summary lists them) and its `regime`. Metadata: the configuration.
    pub fn table(&self) -> Result<crate::table::Table> {
        use crate::table::{Labels, Table, run_metadata};
        let nz = self.config.z.2;
        let cells = 0..self.ids.len();
        let mut regime = Labels::default();
        for &id in &self.ids {
            regime.push(&self.attractors[id].regime.label());
        }
        Table::new(run_metadata("basins", &self.config))
            .with(
                "iz",
                cells.clone().map(|c| (c % nz) as u64).collect::<Vec<u64>>(),
            )?
            .with(
                "izdot",
                cells.clone().map(|c| (c / nz) as u64).collect::<Vec<u64>>(),
            )?
            .with(
                "z",
                cells
                    .clone()
                    .map(|c| grid_value(self.config.z, c % nz))
                    .collect::<Vec<f64>>(),
            )?
            .with(
                "zdot",
                cells
                    .map(|c| grid_value(self.config.zdot, c / nz))
                    .collect::<Vec<f64>>(),
            )?
            .with(
                "attractor",
                self.ids
                    .iter()
                    .map(|&id| id as u64 + 1)
                    .collect::<Vec<u64>>(),
            )?
            .with("regime", regime)
    }
}

/// The metadata key of a map's header line ([`MapConfig::header`], or the hybrid map's), which
/// [`merge`] checks shards by.
pub const HEADER_KEY: &str = "saltus.map.header";

/// The types of the columns `columns` (comma-separated) of a map's text, of either kind:
/// indices, regime codes and periods are counts, the regime and the `;`-separated lists of a
/// hybrid map ([`crate::analysis::map::COLUMNS`]) are text, `admissible` is a flag, the rest
/// are numbers.
fn schema(columns: &str) -> Vec<(&str, crate::table::Kind)> {
    use crate::table::Kind;
    columns
        .split(',')
        .map(|c| {
            let kind = match c {
                "ix" | "iy" | "code" | "period" => Kind::U64,
                "regime" | "contact_fraction" | "max_abs_state" | "max_abs_rate" => Kind::Str,
                "admissible" => Kind::Bool,
                _ => Kind::F64,
            };
            (c, kind)
        })
        .collect()
}

/// A map's (or shard's) text, of this model's map or of a hybrid one
/// ([`crate::analysis::map::to_text`]), as a table: its columns, and its header line in the
/// metadata under [`HEADER_KEY`]. `file` names the text in errors.
pub fn text_to_table(file: &str, text: &str) -> Result<crate::table::Table> {
    let (header, body) = text.split_once('\n').unwrap_or((text, ""));
    let schema = schema(if header.starts_with(crate::analysis::map::HEADER_PREFIX) {
        crate::analysis::map::COLUMNS
    } else {
        COLUMNS
    });
    let mut meta = crate::table::run_metadata("map", &());
    meta.retain(|(k, _)| k != "saltus.config");
    meta.push((HEADER_KEY.into(), header.into()));
    crate::table::Table::from_csv(file, body, &schema, meta).map_err(|e| match e {
        // Lines of the body are lines 2, 3, ... of the text.
        Error::Shard {
            file,
            line,
            problem,
        } => Error::Shard {
            file,
            line: line + 1,
            problem,
        },
        e => e,
    })
}

/// The text of a map (or shard) from its table ([`text_to_table`]): the header line from the
/// metadata, then the table's CSV, which [`merge`] checks as it checks the text.
pub fn table_to_text(file: &str, table: &crate::table::Table) -> Result<String> {
    let header = table.meta(HEADER_KEY).ok_or_else(|| {
        shard_error(
            file,
            1,
            format!("not a saltus map shard (no {HEADER_KEY} in the file's metadata)"),
        )
    })?;
    Ok(format!("{header}\n{}", table.to_csv()))
}

/// What one initial condition of a basin grid settles to: its regime and kept Poincare points,
/// with their bounds `[z_min, z_max, z'_min, z'_max]` and mean. Computed for any block of rows
/// by [`basin_signatures`] and numbered into attractors by [`basins_from_signatures`], so a
/// grid can be split across processes and joined into exactly the [`Basins`] of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasinSignature {
    /// Regime.
    pub regime: Classified,
    /// Kept Poincare points.
    pub points: Vec<[f64; 2]>,
    /// `[z_min, z_max, z'_min, z'_max]` of the points.
    pub bounds: [f64; 4],
    /// Mean of the points.
    pub mean: [f64; 2],
}

fn signature(regime: Classified, pts: &[[f64; 2]]) -> BasinSignature {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut m = [0.0, 0.0];
    for p in pts {
        b[0] = b[0].min(p[0]);
        b[1] = b[1].max(p[0]);
        b[2] = b[2].min(p[1]);
        b[3] = b[3].max(p[1]);
        m[0] += p[0] / pts.len() as f64;
        m[1] += p[1] / pts.len() as f64;
    }
    BasinSignature {
        regime,
        points: pts.to_vec(),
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
    match a.regime {
        r if short(r) => {
            // Every point of one orbit is near some point of the other.
            a.points.iter().all(|p| {
                b.points
                    .iter()
                    .any(|q| (p[0] - q[0]).hypot(p[1] - q[1]) < 1e-4 * (1.0 + p[0].hypot(p[1])))
            })
        }
        _ => {
            let scale = (b.bounds[1] - b.bounds[0])
                .max(b.bounds[3] - b.bounds[2])
                .max(1e-3);
            let close = |x: f64, y: f64| (x - y).abs() < 0.05 * scale;
            (0..4).all(|i| close(a.bounds[i], b.bounds[i]))
                && close(a.mean[0], b.mean[0])
                && close(a.mean[1], b.mean[1])
        }
    }
}

/// Computes the basins (in parallel over rows; attractors numbered in row-major order):
/// [`basin_signatures`] of every row, then [`basins_from_signatures`].
pub fn basins(cfg: &BasinConfig, tick: &(dyn Fn() + Sync)) -> Result<Basins> {
    let sigs = basin_signatures(cfg, 0..cfg.zdot.2, tick)?;
    basins_from_signatures(cfg, &sigs)
}

/// The signatures of the cells of rows `rows` (values of `z'`), in row-major order (in
/// parallel over rows). `tick` is called after each cell.
pub fn basin_signatures(
    cfg: &BasinConfig,
    rows: std::ops::Range<usize>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<BasinSignature>> {
    cfg.validate()?;
    if rows.end > cfg.zdot.2 || rows.start > rows.end {
        return Err(Error::InvalidParameter {
            name: "rows",
            value: rows.end as f64,
            requirement: "rows must lie within the grid",
        });
    }
    let params = cfg.params.validated()?;
    let run = cfg.run_config();
    Ok(rows
        .into_par_iter()
        .map(|iv| {
            (0..cfg.z.2)
                .map(|iz| {
                    let s = State::new(0.0, grid_value(cfg.z, iz), grid_value(cfg.zdot, iv))?;
                    let e = crate::lyapunov::exponents(params, s, &run)?;
                    tick();
                    Ok(signature(e.classify(1e-6), &e.poincare))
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
pub fn basins_from_signatures(cfg: &BasinConfig, sigs: &[BasinSignature]) -> Result<Basins> {
    cfg.validate()?;
    let cells = cfg.z.2 * cfg.zdot.2;
    if sigs.len() != cells {
        return Err(Error::InvalidParameter {
            name: "signatures",
            value: sigs.len() as f64,
            requirement: "there must be one for each cell of the grid",
        });
    }
    let mut attractors: Vec<Attractor> = Vec::new();
    let mut ids = Vec::with_capacity(sigs.len());
    for s in sigs {
        let id = match attractors.iter().position(|a| same(s, a)) {
            Some(i) => i,
            None => {
                attractors.push(Attractor {
                    id: attractors.len(),
                    regime: s.regime,
                    bounds: s.bounds,
                    mean: s.mean,
                    count: 0,
                    points: s.points.iter().take(2000).copied().collect(),
                });
                attractors.len() - 1
            }
        };
        attractors[id].count += 1;
        ids.push(id);
    }
    Ok(Basins {
        config: *cfg,
        ids,
        attractors,
    })
}
