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

use crate::error::{Error, Result, check};
use crate::lyapunov::{Classified, exponents_with_extremes};
use crate::model::{Admissibility, Params, State};
use crate::simulate::RunConfig;
use crate::sweep::SweepParam;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Most grid points of a map or a basin plot.
pub const MAX_CELLS: usize = 4_000_000;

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

/// The `i`-th of `n` values from `from` to `to`, both ends included (the last one exactly).
pub(crate) fn grid_value((from, to, n): (f64, f64, usize), i: usize) -> f64 {
    if i + 1 == n {
        to
    } else {
        from + (to - from) * i as f64 / (n - 1) as f64
    }
}

/// A range `from:to:n` of a grid: finite ends, `to > from`, `n >= 2`.
pub(crate) fn check_range(name: &'static str, (from, to, n): (f64, f64, usize)) -> Result<()> {
    check(name, from, |_| true, "")?;
    check(name, to, |_| true, "")?;
    if to <= from {
        return Err(Error::InvalidParameter {
            name,
            value: to,
            requirement: "the end of the range must be greater than its start",
        });
    }
    if n < 2 {
        return Err(Error::InvalidParameter {
            name,
            value: n as f64,
            requirement: "the range needs at least 2 points",
        });
    }
    Ok(())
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
/// share a header and cover every cell exactly once.
pub fn merge(texts: &[String]) -> Result<String> {
    let bad = |requirement: &'static str| Error::InvalidParameter {
        name: "shards",
        value: texts.len() as f64,
        requirement,
    };
    let mut header: Option<&str> = None;
    let mut lines: Vec<(usize, usize, &str)> = Vec::new();
    for t in texts {
        let mut it = t.lines();
        let h = it.next().ok_or(bad("a shard is empty"))?;
        if !h.starts_with("# saltus map ") {
            return Err(bad("a file is not a saltus map shard"));
        }
        if header.is_some_and(|x| x != h) {
            return Err(bad("the shards come from different maps"));
        }
        header = Some(h);
        if it.next() != Some(COLUMNS) {
            return Err(bad("a shard has unexpected columns"));
        }
        for line in it {
            let mut f = line.splitn(3, ',');
            let ix = f
                .next()
                .and_then(|v| v.parse().ok())
                .ok_or(bad("a line has no column index"))?;
            let iy = f
                .next()
                .and_then(|v| v.parse().ok())
                .ok_or(bad("a line has no row index"))?;
            lines.push((iy, ix, line));
        }
    }
    let header = header.ok_or(bad("no shards"))?;
    let n = |key: &str| -> Option<usize> {
        let field = header.split(' ').find(|f| f.starts_with(key))?;
        field.rsplit(':').next()?.parse().ok()
    };
    let (nx, ny) = (
        n("x=").ok_or(bad("bad header"))?,
        n("y=").ok_or(bad("bad header"))?,
    );
    lines.sort_by_key(|l| (l.0, l.1));
    let complete = lines.len() == nx * ny
        && lines
            .iter()
            .enumerate()
            .all(|(k, l)| l.0 == k / nx && l.1 == k % nx);
    if !complete {
        return Err(bad(
            "the shards do not cover every cell of the map exactly once",
        ));
    }
    let mut s = String::with_capacity(texts.iter().map(String::len).sum());
    let _ = writeln!(s, "{header}");
    let _ = writeln!(s, "{COLUMNS}");
    for l in lines {
        let _ = writeln!(s, "{}", l.2);
    }
    Ok(s)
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

struct Signature {
    regime: Classified,
    points: Vec<[f64; 2]>,
    bounds: [f64; 4],
    mean: [f64; 2],
}

fn signature(regime: Classified, pts: &[[f64; 2]]) -> Signature {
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
    Signature {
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

fn same(a: &Signature, b: &Attractor) -> bool {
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

/// Computes the basins (in parallel over rows; attractors numbered in row-major order).
pub fn basins(cfg: &BasinConfig, tick: &(dyn Fn() + Sync)) -> Result<Basins> {
    cfg.validate()?;
    let params = cfg.params.validated()?;
    let run = cfg.run_config();
    let sigs: Vec<Signature> = (0..cfg.zdot.2)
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
        .collect();
    let mut attractors: Vec<Attractor> = Vec::new();
    let mut ids = Vec::with_capacity(sigs.len());
    for s in &sigs {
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
