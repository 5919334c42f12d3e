//! The paper's parameter-plane regime maps and basins of attraction as it reports them, built
//! from the generic map and basins of [`crate::analysis::map`].
//!
//! A map labels every point of a grid in two of the paper's parameters
//! ([`crate::analysis::classify::regime_of`]: bobbing, airborne, P-n jumping, chaotic,
//! long-period) with its largest Lyapunov exponent, its exact force extreme `min f`, its jump
//! height `max z` and its admissibility. Rows (fixed `y`) are independent and run in parallel;
//! along a row the initial condition is continued from the previous point, as in a sweep
//! (unless `fresh`). A map can be cut into shards of whole rows, which [`merge`] joins into
//! exactly the text a single run writes (the one check of
//! [`crate::analysis::map::merge_named`], with this text's header and columns).
//!
//! Basins: for a grid of initial conditions `(z, z')` at `tau = 0`, the attractor each one goes
//! to, identified by its Poincare set: periodic attractors by their points, chaotic ones by the
//! bounding box and mean of their points.
//!
//! The functions that take the text of a map of either kind (this model's or any hybrid
//! model's) live here too: [`merge_any_named`], [`text_to_table`], [`table_to_text`].

use crate::analysis::classify::{Classified, Record, RunSpec};
use crate::analysis::grid::{check_range, grid_value};
use crate::analysis::map::{
    BasinSignature, Fields, ShardFormat, canonical, check_cell_start, check_plane, corners,
    merge_shards, number_validated, real, rows_validated, shard_error, shard_of,
    signatures_validated,
};
use crate::analysis::simulate::Admissibility;
use crate::analysis::simulate::RunConfig;
use crate::engine::watch::Watch;
use crate::error::{Error, Result};
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_floor::model::{Params, State, SweepParam};
use crate::table::float_text;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

pub use crate::analysis::grid::MAX_CELLS;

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
        check_plane(
            self.x.param == self.y.param,
            self.y.from,
            self.x.n,
            self.y.n,
        )?;
        for (i, j) in corners(self.x.n, self.y.n) {
            self.params(i, j)?;
        }
        self.run_config().validate()
    }

    fn params(&self, ix: usize, iy: usize) -> Result<Params> {
        let p = self.x.param.apply(self.base, self.x.value(ix))?;
        self.y.param.apply(p, self.y.value(iy))
    }

    /// The generic map of this grid ([`crate::analysis::map::MapConfig`]): the same axes by
    /// name, no samples, of the model at the first cell (the base itself may be invalid where
    /// an axis replaces the invalid value).
    pub fn generic(&self) -> Result<(JumperFloor, crate::analysis::map::MapConfig)> {
        let axis = |a: &Axis| crate::analysis::map::Axis::new(a.param.name(), a.from, a.to, a.n);
        let cfg = crate::analysis::map::MapConfig {
            x: axis(&self.x),
            y: axis(&self.y),
            run: RunSpec {
                transient: self.transient,
                keep: self.keep,
                tolerance: self.tolerance,
                samples_per_period: 0,
            },
            fresh: self.fresh,
        };
        Ok((JumperFloor::new(self.params(0, 0)?)?, cfg))
    }

    fn run_config(&self) -> RunConfig {
        RunConfig::poincare_only(
            self.transient,
            self.keep,
            self.admissibility,
            self.tolerance,
        )
    }

    /// The first line of a map's text, which identifies the whole run (shards of one map share
    /// it): the axes, every parameter of the model (`gamma`, `omega`, `eta`; a map starts from
    /// rest and the paper's jumper has no other forcing), the run (transient, keep, fresh, the
    /// admissibility limits, the tolerance) and `sha256`, the SHA-256 of the model's canonical
    /// text `gamma=G omega=O eta=E` ([`MapConfig::model_sha256`]).
    pub fn header(&self) -> String {
        format!(
            "# saltus map x={}:{}:{}:{} y={}:{}:{}:{} gamma={} omega={} eta={} transient={} keep={} fresh={} f_limit={} z_limit={} tolerance={} sha256={}",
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
            self.tolerance,
            self.model_sha256()
        )
    }

    /// The content hash of the base model: the SHA-256 (lower-case hex) of its canonical text
    /// `gamma=G omega=O eta=E`, the values as `{}` writes them.
    pub fn model_sha256(&self) -> String {
        crate::analysis::map::sha256_hex(
            format!(
                "gamma={} omega={} eta={}",
                self.base.gamma, self.base.omega, self.base.eta
            )
            .as_bytes(),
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

impl Cell {
    /// The paper's record of a generic cell that recorded the extremes and their admissibility
    /// ([`Record::exact`]).
    pub fn of_generic(c: &crate::analysis::map::Cell) -> Cell {
        Cell {
            ix: c.ix,
            iy: c.iy,
            x: c.x,
            y: c.y,
            regime: c.regime,
            lambda1: c.lambda1,
            f_min: c.extremes[0].f_min,
            z_max: c.extremes[0].z_max,
            admissible: c.admissible[0].ok,
        }
    }
}

/// Computes rows `rows` of the map (in parallel over rows; each row in order) through the
/// generic map ([`MapConfig::generic`]) with the exact extremes judged against
/// [`MapConfig::admissibility`]. `watch` ticks after each cell and is checked before each cell and every period.
pub fn compute_rows(
    cfg: &MapConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<Vec<Cell>>> {
    cfg.validate()?;
    let (sys, generic) = cfg.generic()?;
    // The paper's runs allow one kept period (RunConfig::validate), the generic RunSpec two:
    // checked above by the paper's rules.
    let rows = rows_validated(
        &sys,
        &generic,
        &Record::exact(cfg.admissibility),
        rows,
        watch,
    )?;
    Ok(rows
        .iter()
        .map(|r| r.iter().map(Cell::of_generic).collect())
        .collect())
}

/// The rows of shard `k` of `n` (1-based): a contiguous block.
pub fn shard_rows(cfg: &MapConfig, k: usize, n: usize) -> Result<std::ops::Range<usize>> {
    shard_of(cfg.y.n, k, n)
}

/// The column names of the text (and the file) of a map whose axes vary `x` and `y`
/// (docs/conventions.md): `ix`, `iy`, the axes' values in columns named by their parameters
/// (`omega`, `eta`, ...), `regime`, `code`, `lambda1`, `f_min`, `z_max`, `admissible`.
pub fn columns(x: SweepParam, y: SweepParam) -> String {
    format!(
        "ix,iy,{},{},regime,code,lambda1,f_min,z_max,admissible",
        x.name(),
        y.name()
    )
}

/// Number of columns of a map's text ([`columns`]).
const NCOLUMNS: usize = 10;

/// The CSV file of a map's text (as [`to_text`] and the merges return it): the text without its
/// header line, whose identity and checksum a CSV file keeps in its sidecar.
pub fn csv_of_text(text: &str) -> &str {
    text.split_once('\n').map_or("", |(_, csv)| csv)
}

/// A map's (or shard's) text: the header line, the column names and one line per cell, in
/// row-major order, reals as a CSV writes them ([`float_text`]: `0.0`, not `0`).
pub fn to_text(cfg: &MapConfig, rows: &[Vec<Cell>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", cfg.header());
    let _ = writeln!(s, "{}", columns(cfg.x.param, cfg.y.param));
    for c in rows.iter().flatten() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            c.ix,
            c.iy,
            float_text(c.x),
            float_text(c.y),
            c.regime.label(),
            c.regime.code(),
            float_text(c.lambda1),
            float_text(c.f_min),
            float_text(c.z_max),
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
    merge_shards::<MapConfig>(shards)
}

impl ShardFormat for MapConfig {
    fn columns(&self) -> String {
        columns(self.x.param, self.y.param)
    }
    fn parse(file: &str, header: &str) -> Result<Self> {
        parse_shard_header(file, header)
    }
    fn grid(&self) -> (usize, usize) {
        (self.x.n, self.y.n)
    }
    fn check_cell(&self, line: &str) -> std::result::Result<(usize, usize), String> {
        check_cell(self, line)
    }
}

/// The configuration a shard's header line names, checked: every field present, in order, of its
/// type, a valid grid, and written exactly as [`MapConfig::header`] writes it.
fn parse_shard_header(file: &str, header: &str) -> Result<MapConfig> {
    const KEYS: [&str; 12] = [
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
        "sha256",
    ];
    let h = Fields::read(
        file,
        header,
        "# saltus map ",
        "not a saltus map shard (no '# saltus map' header)",
        &KEYS,
    )?;
    let bad = |problem: String| h.bad(problem);
    let axis = |i: usize| -> Result<Axis> {
        let (param, from, to, n) = h.axis(i, |p| {
            SweepParam::from_name(p).ok_or_else(|| format!("unknown parameter '{p}'"))
        })?;
        Ok(Axis { param, from, to, n })
    };
    let (x, y) = (axis(0)?, axis(1)?);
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
            gamma: h.num(2)?,
            omega: h.num(3)?,
            eta: h.num(4)?,
        },
        transient: h.count(5)?,
        keep: h.count(6)?,
        fresh: h.flag(7)?,
        admissibility: Admissibility {
            f_min: h.num(8)?,
            z_min: h.num(9)?,
        },
        tolerance: h.num(10)?,
    };
    cfg.validate()
        .map_err(|e| bad(format!("the header names no valid map: {e}")))?;
    let sha256 = cfg.model_sha256();
    if h.text(11) != sha256 {
        return Err(bad(format!(
            "sha256 = '{}' is not the hash {sha256} of the model the header names",
            h.text(11)
        )));
    }
    if cfg.header() != header {
        return Err(bad("the header is not written as saltus writes it".into()));
    }
    Ok(cfg)
}

/// Checks one cell line against the grid: ten fields, each of its column's type and written as
/// [`to_text`] writes it, `x` and `y` the grid's values at `ix` and `iy`, the code the regime's.
/// Returns `(ix, iy)`.
fn check_cell(cfg: &MapConfig, line: &str) -> std::result::Result<(usize, usize), String> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != NCOLUMNS {
        return Err(format!("{} fields, a cell has {NCOLUMNS}", f.len()));
    }
    let (ix, iy, _) = check_cell_start(
        &f,
        (cfg.x.n, cfg.y.n),
        |i| cfg.x.value(i),
        |i| cfg.y.value(i),
    )?;
    for (name, v) in [("lambda1", f[6]), ("f_min", f[7]), ("z_max", f[8])] {
        real(name, v, "a number")?;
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

    /// The generic basin grid of this one ([`crate::analysis::map::BasinConfig`]): components
    /// `z` (0) and `z'` (1) of the state, the run's tolerance `1e-6` (that of
    /// [`RunConfig::default`]), no samples.
    pub fn generic(&self) -> crate::analysis::map::BasinConfig {
        crate::analysis::map::BasinConfig {
            base: None,
            a: (0, self.z),
            b: (1, self.zdot),
            run: RunSpec {
                transient: self.transient,
                keep: self.keep,
                tolerance: self.run_config().tolerance,
                samples_per_period: 0,
            },
        }
    }

    /// [`BasinConfig::validate`], the grid's initial conditions as states ([`State::new`]:
    /// the ends of both ranges, between which every other lies), and the model.
    fn checked(&self) -> Result<(JumperFloor, crate::analysis::map::BasinConfig)> {
        self.validate()?;
        for (z, zdot) in [(self.z.0, self.zdot.0), (self.z.1, self.zdot.1)] {
            State::new(0.0, z, zdot)?;
        }
        Ok((JumperFloor::new(self.params)?, self.generic()))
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
    /// The paper's record of the generic basins `b` of `config` ([`BasinConfig::generic`]).
    pub fn of_generic(config: &BasinConfig, b: &crate::analysis::map::Basins) -> Basins {
        Basins {
            config: *config,
            ids: b.cells.iter().map(|c| c.id).collect(),
            attractors: b
                .attractors
                .iter()
                .map(|a| Attractor {
                    id: a.id,
                    regime: a.regime,
                    bounds: [
                        a.bounds[0][0],
                        a.bounds[0][1],
                        a.bounds[1][0],
                        a.bounds[1][1],
                    ],
                    mean: [a.mean[0], a.mean[1]],
                    count: a.count,
                    points: a.points.iter().map(|p| [p[0], p[1]]).collect(),
                })
                .collect(),
        }
    }

    /// The basins as a table, one row per initial condition (row-major: `z'` rows, `z`
    /// columns): `i`, `j` (grid positions along `z` and `z'`, from 0; docs/conventions.md), the
    /// initial `z`, `zdot`, the `attractor` reached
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
                "i",
                cells.clone().map(|c| (c % nz) as u64).collect::<Vec<u64>>(),
            )?
            .with(
                "j",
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

/// The metadata key of the checksum of a map's (or shard's) data: [`data_sha256`] of its header
/// line and its CSV, which [`table_to_text`] and [`csv_to_text`] verify.
pub const CHECKSUM_KEY: &str = "saltus.map.sha256";

/// The checksum of a map's data: the SHA-256 (lower-case hex) of its header line, a newline and
/// its CSV (the column names and the cells, as [`crate::table::Table::write_csv`] writes them),
/// so that a change anywhere in the header or the data changes it. A CSV file and a Parquet
/// file of one map have the same checksum.
pub fn data_sha256(header: &str, csv: &str) -> String {
    let mut bytes = Vec::with_capacity(header.len() + 1 + csv.len());
    bytes.extend_from_slice(header.as_bytes());
    bytes.push(b'\n');
    bytes.extend_from_slice(csv.as_bytes());
    crate::analysis::map::sha256_hex(&bytes)
}

/// The types of the columns `columns` (comma-separated: the second line of a map's text) of
/// either kind of map: indices, regime codes and periods are counts, the regime and the `;`-separated
/// lists of a hybrid map are text, `admissible` is a flag, the rest are numbers.
fn schema(columns: &str) -> Vec<(&str, crate::table::Kind)> {
    use crate::table::Kind;
    columns
        .split(',')
        .map(|c| {
            let kind = match c {
                "ix" | "iy" | "code" | "period" => Kind::U64,
                "regime" | "contact_ratios" | "x_absmax" | "xdot_absmax" => Kind::Str,
                "admissible" => Kind::Bool,
                _ => Kind::F64,
            };
            (c, kind)
        })
        .collect()
}

/// A map's (or shard's) text, of this model's map or of a hybrid one
/// ([`crate::analysis::map::to_text`]), as a table: its columns, its header line in the
/// metadata under [`HEADER_KEY`] and the checksum of both under [`CHECKSUM_KEY`]. A Parquet
/// file keeps that metadata in its footer, a CSV file in its sidecar JSON (the CLI's). `file`
/// names the text in errors.
pub fn text_to_table(file: &str, text: &str) -> Result<crate::table::Table> {
    let (header, body) = text.split_once('\n').unwrap_or((text, ""));
    let schema = schema(body.split('\n').next().unwrap_or(""));
    let mut meta = crate::table::run_metadata("map", &());
    meta.retain(|(k, _)| k != "saltus.config");
    meta.push((HEADER_KEY.into(), header.into()));
    let mut table =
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
        })?;
    let sum = data_sha256(header, &table.to_csv());
    table.metadata.push((CHECKSUM_KEY.into(), sum));
    Ok(table)
}

/// The header line of a map file's metadata, and its checksum.
fn header_and_checksum<'m>(file: &str, meta: &'m [(String, String)]) -> Result<(&'m str, &'m str)> {
    let get = |key: &str| meta.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str());
    let header = get(HEADER_KEY).ok_or_else(|| {
        shard_error(
            file,
            1,
            format!("not a saltus map shard (no {HEADER_KEY} in the file's metadata)"),
        )
    })?;
    let sum = get(CHECKSUM_KEY).ok_or_else(|| {
        shard_error(
            file,
            1,
            format!("the file's metadata has no checksum {CHECKSUM_KEY} of its data"),
        )
    })?;
    Ok((header, sum))
}

fn damaged(file: &str, sum: &str, want: &str) -> Error {
    shard_error(
        file,
        1,
        format!(
            "the data do not match their checksum ({CHECKSUM_KEY} {sum}, the data's {want}): the file is damaged or was edited"
        ),
    )
}

/// The text of a map (or shard) from its table ([`text_to_table`], as read from a Parquet
/// file): the header line from the metadata, then the table's CSV, after checking that the
/// checksum in the metadata ([`CHECKSUM_KEY`]) is that of the header and the CSV
/// ([`data_sha256`]). [`merge`] then checks the text in full.
pub fn table_to_text(file: &str, table: &crate::table::Table) -> Result<String> {
    let (header, sum) = header_and_checksum(file, &table.metadata)?;
    let csv = table.to_csv();
    let want = data_sha256(header, &csv);
    if want != sum {
        return Err(damaged(file, sum, &want));
    }
    Ok(format!("{header}\n{csv}"))
}

/// The text of a map (or shard) from a CSV file's bytes `csv` and its metadata `meta` (the
/// sidecar JSON the CLI writes beside it: [`HEADER_KEY`] and [`CHECKSUM_KEY`]), after checking
/// that the checksum is that of the header and these exact bytes. [`merge`] then checks the text
/// in full.
pub fn csv_to_text(file: &str, csv: &str, meta: &[(String, String)]) -> Result<String> {
    let (header, sum) = header_and_checksum(file, meta)?;
    let want = data_sha256(header, csv);
    if want != sum {
        return Err(damaged(file, sum, &want));
    }
    Ok(format!("{header}\n{csv}"))
}

/// Computes the basins (in parallel over rows; attractors numbered in row-major order):
/// [`basin_signatures`] of every row, then [`basins_from_signatures`].
pub fn basins(cfg: &BasinConfig, watch: &dyn Watch) -> Result<Basins> {
    let sigs = basin_signatures(cfg, 0..cfg.zdot.2, watch)?;
    basins_from_signatures(cfg, &sigs)
}

/// The signatures of the cells of rows `rows` (values of `z'`), in row-major order (in
/// parallel over rows), from the generic basins ([`BasinConfig::generic`]). `watch` ticks
/// after each cell.
pub fn basin_signatures(
    cfg: &BasinConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<BasinSignature>> {
    let (sys, generic) = cfg.checked()?;
    // The paper's runs allow one kept period (RunConfig::validate), the generic RunSpec two:
    // checked above by the paper's rules.
    signatures_validated(&sys, &generic, rows, watch)
}

/// Numbers the signatures of a whole grid (row-major order, as [`basin_signatures`] of all
/// rows gives them, or its blocks of rows concatenated in order) into attractors.
pub fn basins_from_signatures(cfg: &BasinConfig, sigs: &[BasinSignature]) -> Result<Basins> {
    let (_, generic) = cfg.checked()?;
    Ok(Basins::of_generic(cfg, &number_validated(&generic, sigs)?))
}

/// [`merge_named`] for shards of a map of either kind: of any hybrid model (their header
/// starts with [`crate::analysis::map::HEADER_PREFIX`],
/// [`crate::analysis::map::merge_named`]), or of the paper's model ([`merge_named`]).
pub fn merge_any_named(shards: &[(&str, &str)]) -> Result<String> {
    let generic = shards
        .first()
        .is_some_and(|(_, t)| t.starts_with(crate::analysis::map::HEADER_PREFIX));
    if generic {
        crate::analysis::map::merge_named(shards)
    } else {
        merge_named(shards)
    }
}
