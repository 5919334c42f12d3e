//! The paper's parameter-plane regime maps and basins of attraction as it reports them, built
//! from the generic map and basins of [`crate::analysis::map`].
//!
//! A map labels every point of a grid in two of the paper's parameters
//! ([`crate::analysis::classify::regime_of`]: bobbing, airborne, P-n jumping, chaotic,
//! long-period) with its largest Lyapunov exponent, its exact force extreme `min f`, its jump
//! height `max z` and its admissibility. Rows (fixed `y`) are independent and run in parallel;
//! along a row the initial condition is continued from the previous point, as in a sweep
//! (unless `fresh`). The map is the generic one of [`crate::analysis::map`] on
//! [`JumperFloor`]: one record ([`Cell`]), one text and file format and one [`merge`] for
//! every model; this module holds the paper's configuration (its axes by [`SweepParam`], its
//! admissibility limits and its rules, which allow one kept period).
//!
//! Basins: for a grid of initial conditions `(z, z')` at `tau = 0`, the attractor each one goes
//! to, identified by its Poincare set: periodic attractors by their points, chaotic ones by the
//! bounding box and mean of their points.
//!
//! The functions that move the text of a map of any model in and out of files live here too:
//! [`text_to_table`], [`table_to_text`], [`csv_to_text`].

use crate::analysis::classify::{Classified, RunSpec};
use crate::analysis::grid::{check_range, grid_value};
use crate::analysis::map::{
    BasinSignature, check_plane, corners, number_validated, rows_validated, shard_error, shard_of,
    signatures_validated,
};
use crate::analysis::simulate::Admissibility;
use crate::analysis::simulate::RunConfig;
use crate::engine::watch::Watch;
use crate::error::{Error, Result};
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_floor::model::{Params, State, SweepParam};
use serde::{Deserialize, Serialize};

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
    /// The axis of the parameter called `param` ([`SweepParam::named`]): `n` values from
    /// `from` to `to`.
    pub fn named(param: &str, from: f64, to: f64, n: usize) -> Result<Axis> {
        Ok(Axis {
            param: SweepParam::named(param)?,
            from,
            to,
            n,
        })
    }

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
    /// The map of `x` by `y` over `base`, validated ([`MapConfig::validate`]), with the
    /// paper's admissibility limits and the periodicity tolerance 1e-6 (`saltus map`'s and
    /// Python `map`'s).
    pub fn new(
        x: Axis,
        y: Axis,
        base: Params,
        transient: u64,
        keep: u64,
        fresh: bool,
    ) -> Result<MapConfig> {
        let cfg = MapConfig {
            x,
            y,
            base,
            transient,
            keep,
            fresh,
            admissibility: Admissibility::default(),
            tolerance: 1e-6,
        };
        cfg.validate()?;
        Ok(cfg)
    }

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
            limits: self.admissibility,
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
    /// it): the generic header ([`crate::analysis::map::MapConfig::header`]) of
    /// [`MapConfig::generic`]: the model at the first cell, every parameter of it, the axes,
    /// the run and the admissibility limits.
    pub fn header(&self) -> Result<String> {
        let (sys, generic) = self.generic()?;
        Ok(generic.header(&sys))
    }
}

/// One classified grid point: the one record of every map ([`crate::analysis::map::Cell`]),
/// with `min f`, `max z` and the admissibility as [`Cell::f_min`], [`Cell::z_max`],
/// [`Cell::is_admissible`].
pub use crate::analysis::map::Cell;

/// Computes rows `rows` of the map (in parallel over rows; each row in order) through the
/// generic map ([`MapConfig::generic`]), recording everything (the exact extremes judged
/// against [`MapConfig::admissibility`], the contact ratio, the sampled maxima). `watch` ticks
/// after each cell and is checked before each cell and every period.
pub fn compute_rows(
    cfg: &MapConfig,
    rows: std::ops::Range<usize>,
    watch: &dyn Watch,
) -> Result<Vec<Vec<Cell>>> {
    cfg.validate()?;
    let (sys, generic) = cfg.generic()?;
    // The paper's runs allow one kept period (RunConfig::validate), the generic RunSpec two:
    // checked above by the paper's rules.
    rows_validated(&sys, &generic, rows, watch)
}

/// The rows of shard `k` of `n` (1-based): a contiguous block.
pub fn shard_rows(cfg: &MapConfig, k: usize, n: usize) -> Result<std::ops::Range<usize>> {
    shard_of(cfg.y.n, k, n)
}

/// The CSV file of a map's text (as [`to_text`] and the merges return it): the text without its
/// header line, whose identity and checksum a CSV file keeps in its sidecar.
pub fn csv_of_text(text: &str) -> &str {
    text.split_once('\n').map_or("", |(_, csv)| csv)
}

/// A map's (or shard's) text: the one text of every map
/// ([`crate::analysis::map::to_text`] of [`MapConfig::generic`]).
pub fn to_text(cfg: &MapConfig, rows: &[Vec<Cell>]) -> Result<String> {
    let (sys, generic) = cfg.generic()?;
    Ok(crate::analysis::map::to_text(&sys, &generic, rows))
}

/// Joins the texts of the shards of one map (of any model) into the text of the whole map:
/// [`crate::analysis::map::merge`].
pub fn merge(texts: &[String]) -> Result<String> {
    crate::analysis::map::merge(texts)
}

/// [`merge`] of `(name, text)` pairs: [`crate::analysis::map::merge_named`].
pub fn merge_named(shards: &[(&str, &str)]) -> Result<String> {
    crate::analysis::map::merge_named(shards)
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
}

/// The metadata key of a map's header line ([`crate::analysis::map::MapConfig::header`]),
/// which [`merge`] checks shards by.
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

/// The types of the columns `columns` (comma-separated: the second line of a map's text,
/// [`crate::analysis::map::columns`]): indices, regime codes and periods are counts, the
/// regime is text, `admissible` and `group<k>_admissible` are flags, the rest are numbers.
fn schema(columns: &str) -> Vec<(&str, crate::table::Kind)> {
    use crate::table::Kind;
    columns
        .split(',')
        .map(|c| {
            let kind = match c {
                "ix" | "iy" | "code" | "period" => Kind::U64,
                "regime" => Kind::Str,
                c if c == "admissible" || c.ends_with("_admissible") => Kind::Bool,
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
    let (_, b) = generic_basins(cfg, sigs)?;
    Ok(Basins::of_generic(cfg, &b))
}

/// The basins of the signatures `sigs` of the whole grid as the one record of every model's
/// basins ([`crate::analysis::map::Basins`]: each cell's own regime and period beside its
/// attractor; the slice `z` (component 0) along a row, `z'` (1) from row to row), with the
/// model: what the CLI and Python report for the paper's model and a scenario alike.
pub fn generic_basins(
    cfg: &BasinConfig,
    sigs: &[BasinSignature],
) -> Result<(JumperFloor, crate::analysis::map::Basins)> {
    let (sys, generic) = cfg.checked()?;
    let b = number_validated(&generic, sigs)?;
    Ok((sys, b))
}

/// [`generic_basins`] of the whole grid, computed here (in parallel over rows).
pub fn basins_generic(
    cfg: &BasinConfig,
    watch: &dyn Watch,
) -> Result<(JumperFloor, crate::analysis::map::Basins)> {
    let sigs = basin_signatures(cfg, 0..cfg.zdot.2, watch)?;
    generic_basins(cfg, &sigs)
}

/// [`merge_named`] (its name when the paper's model and the hybrid models had two formats).
pub fn merge_any_named(shards: &[(&str, &str)]) -> Result<String> {
    merge_named(shards)
}
