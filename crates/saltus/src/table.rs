//! Tables: the columnar form of every tabular output (simulate samples and events, sweeps,
//! continuation branches, maps, basins), written as CSV here and as Apache Parquet by
//! `saltus_report::parquet` (the crate `saltus-report`, so that this crate needs no Parquet
//! dependency).
//!
//! A [`Table`] is named, typed columns of equal length and key-value metadata (the run's
//! parameters). Both writers take the same table, so a CSV file and a Parquet file of one run
//! have the same columns in the same order, and the same numbers: the CSV writes every `f64` in
//! the shortest form that reads back to the same bits (Rust's `{}`), the Parquet file stores the
//! bits themselves.
//!
//! # Speed
//!
//! The CSV writer formats into one buffer per block of rows, so a row allocates nothing, and it
//! remembers the text of each column's recent values: a sweep repeats the point's columns
//! (`value`, `f_min`, ...) on each of its Poincare rows, and a periodic orbit its few points,
//! which are then copied instead of formatted again. Blocks of rows are formatted in parallel. The bytes are those of formatting
//! every field afresh, one after the other. (ryu's shortest digits are faster to get but are not
//! always `{}`'s: 1394865425023536.3 is 1394865425023536.2 to ryu, the same double.)

use crate::error::{Error, Result};
use std::collections::HashMap;
use std::io::Write;

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Real numbers.
    F64(Vec<f64>),
    /// Real numbers that may be missing (written as an empty field, a Parquet null).
    OptF64(Vec<Option<f64>>),
    /// Counts and indices.
    U64(Vec<u64>),
    /// Flags, written `true` and `false`.
    Bool(Vec<bool>),
    /// Text, stored as a dictionary: `keys[i]` indexes `dict` (most text columns hold a few
    /// labels: a direction, a regime, a phase).
    Str(Labels),
}

impl Values {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::OptF64(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Str(v) => v.keys.len(),
        }
    }

    /// Whether the column is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl From<Vec<f64>> for Values {
    fn from(v: Vec<f64>) -> Self {
        Values::F64(v)
    }
}

impl From<Vec<Option<f64>>> for Values {
    fn from(v: Vec<Option<f64>>) -> Self {
        Values::OptF64(v)
    }
}

impl From<Vec<u64>> for Values {
    fn from(v: Vec<u64>) -> Self {
        Values::U64(v)
    }
}

impl From<Vec<bool>> for Values {
    fn from(v: Vec<bool>) -> Self {
        Values::Bool(v)
    }
}

impl From<Labels> for Values {
    fn from(v: Labels) -> Self {
        Values::Str(v)
    }
}

/// A text column as a dictionary of distinct strings and one key per row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Labels {
    /// The distinct strings, in order of first appearance.
    pub dict: Vec<String>,
    /// For each row, its string's index in `dict`.
    pub keys: Vec<u32>,
    index: HashMap<String, u32>,
}

impl Labels {
    /// Appends `s` as the next row.
    pub fn push(&mut self, s: &str) {
        // Most rows repeat the row before.
        if let Some(&last) = self.keys.last()
            && self.dict[last as usize] == s
        {
            self.keys.push(last);
            return;
        }
        let key = match self.index.get(s) {
            Some(&k) => k,
            None => {
                let k = self.dict.len() as u32;
                self.dict.push(s.to_string());
                self.index.insert(s.to_string(), k);
                k
            }
        };
        self.keys.push(key);
    }

    /// The string of row `i`.
    pub fn get(&self, i: usize) -> &str {
        &self.dict[self.keys[i] as usize]
    }
}

/// One named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The column's name (the CSV header's field).
    pub name: String,
    /// Its values.
    pub values: Values,
}

/// Named columns of equal length, with key-value metadata.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    columns: Vec<Column>,
    /// `(key, value)` pairs describing the run: its parameters, the output's kind. Written to a
    /// Parquet file's key-value metadata; CSV files have no place for them.
    pub metadata: Vec<(String, String)>,
}

impl Table {
    /// An empty table with the metadata `metadata`.
    pub fn new(metadata: Vec<(String, String)>) -> Self {
        Table {
            columns: Vec::new(),
            metadata,
        }
    }

    /// Appends the column `name`. Every column must have as many values as the first.
    pub fn push(&mut self, name: &str, values: impl Into<Values>) -> Result<()> {
        let values = values.into();
        if let Some(first) = self.columns.first()
            && first.values.len() != values.len()
        {
            return Err(Error::ColumnLength {
                column: name.to_string(),
                len: values.len(),
                rows: first.values.len(),
            });
        }
        self.columns.push(Column {
            name: name.to_string(),
            values,
        });
        Ok(())
    }

    /// [`Table::push`], for chaining.
    pub fn with(mut self, name: &str, values: impl Into<Values>) -> Result<Self> {
        self.push(name, values)?;
        Ok(self)
    }

    /// Appends one `f64` column per name in `names`, column `j` holding `rows[i][j]` in row `i`
    /// (every row has a value per name).
    pub fn push_rows(&mut self, names: &[String], rows: &[Vec<f64>]) -> Result<()> {
        for (j, name) in names.iter().enumerate() {
            self.push(name, rows.iter().map(|r| r[j]).collect::<Vec<f64>>())?;
        }
        Ok(())
    }

    /// The columns, in order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The column `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// The metadata value of `key`.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Writes the table as CSV: a header line of the column names, then one line per row,
    /// fields separated by commas, counts as Rust's `{}` writes them, reals as [`float_text`]
    /// writes them, text quoted only where it
    /// must be (a comma, a quote or a line break in it), every line ending with `\n`. Blocks of
    /// rows are formatted in parallel and written in order: the bytes do not depend on the
    /// number of threads.
    pub fn write_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        use rayon::prelude::*;
        const BLOCK: usize = 4096;
        let mut line = Vec::with_capacity(256);
        for (i, c) in self.columns.iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            quote_into(&mut line, &c.name);
        }
        line.push(b'\n');
        w.write_all(&line)?;
        let rows = self.rows();
        let blocks: Vec<usize> = (0..rows.div_ceil(BLOCK)).collect();
        // A window of blocks at a time, to bound the memory.
        for window in blocks.chunks(64) {
            let texts: Vec<Vec<u8>> = window
                .par_iter()
                .map(|&b| self.csv_rows(b * BLOCK..((b + 1) * BLOCK).min(rows)))
                .collect();
            for t in texts {
                w.write_all(&t)?;
            }
        }
        Ok(())
    }

    /// The CSV lines of `rows`.
    fn csv_rows(&self, rows: std::ops::Range<usize>) -> Vec<u8> {
        let mut block = Vec::with_capacity(rows.len() * 16 * self.columns.len());
        let mut caches: Vec<Cache> = self.columns.iter().map(|_| Cache::new()).collect();
        // Text columns' labels, quoted once.
        let quoted: Vec<Vec<Vec<u8>>> = self
            .columns
            .iter()
            .map(|c| match &c.values {
                Values::Str(l) => l
                    .dict
                    .iter()
                    .map(|s| {
                        let mut q = Vec::new();
                        quote_into(&mut q, s);
                        q
                    })
                    .collect(),
                _ => Vec::new(),
            })
            .collect();
        for row in rows {
            for (i, ((c, cache), quoted)) in self
                .columns
                .iter()
                .zip(&mut caches)
                .zip(&quoted)
                .enumerate()
            {
                if i > 0 {
                    block.push(b',');
                }
                match &c.values {
                    Values::F64(v) => cache.put(&mut block, v[row].to_bits(), true, || v[row]),
                    Values::OptF64(v) => {
                        if let Some(x) = v[row] {
                            cache.put(&mut block, x.to_bits(), true, || x)
                        }
                    }
                    Values::U64(v) => cache.put(&mut block, v[row], false, || v[row]),
                    Values::Bool(v) => {
                        block.extend_from_slice(if v[row] { b"true" } else { b"false" })
                    }
                    Values::Str(v) => block.extend_from_slice(&quoted[v.keys[row] as usize]),
                }
            }
            block.push(b'\n');
        }
        block
    }

    /// The CSV text of [`Table::write_csv`].
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        self.write_csv(&mut out).expect("writing to memory");
        String::from_utf8(out).expect("the fields are UTF-8")
    }

    /// Reads the CSV body `text` (the header line of column names first, as [`Table::write_csv`]
    /// writes it) into columns of the types `schema` names, checking the names. Text fields must
    /// not be quoted (the map texts this reads have none). `what` names the text in errors.
    pub fn from_csv(
        what: &str,
        text: &str,
        schema: &[(&str, Kind)],
        metadata: Vec<(String, String)>,
    ) -> Result<Self> {
        let bad = |line: usize, problem: String| Error::Shard {
            file: what.to_string(),
            line,
            problem,
        };
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        let names: Vec<&str> = schema.iter().map(|(n, _)| *n).collect();
        if header != names.join(",") {
            return Err(bad(
                1,
                format!("expected the columns {}, found '{header}'", names.join(",")),
            ));
        }
        let mut columns: Vec<Values> = schema.iter().map(|(_, k)| k.empty()).collect();
        for (n, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != schema.len() {
                return Err(bad(
                    n + 2,
                    format!("{} fields, expected {}", fields.len(), schema.len()),
                ));
            }
            for ((values, field), (name, _)) in columns.iter_mut().zip(&fields).zip(schema) {
                let fail = || bad(n + 2, format!("{name} = '{field}' is not of its type"));
                match values {
                    Values::F64(v) => v.push(field.parse().map_err(|_| fail())?),
                    Values::OptF64(v) => v.push(match *field {
                        "" => None,
                        f => Some(f.parse().map_err(|_| fail())?),
                    }),
                    Values::U64(v) => v.push(field.parse().map_err(|_| fail())?),
                    Values::Bool(v) => v.push(field.parse().map_err(|_| fail())?),
                    Values::Str(v) => v.push(field),
                }
            }
        }
        let mut t = Table::new(metadata);
        for ((name, _), values) in schema.iter().zip(columns) {
            t.push(name, values)?;
        }
        Ok(t)
    }
}

/// A column's type, for [`Table::from_csv`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// [`Values::F64`].
    F64,
    /// [`Values::U64`].
    U64,
    /// [`Values::Bool`].
    Bool,
    /// [`Values::Str`].
    Str,
}

impl Kind {
    fn empty(self) -> Values {
        match self {
            Kind::F64 => Values::F64(Vec::new()),
            Kind::U64 => Values::U64(Vec::new()),
            Kind::Bool => Values::Bool(Vec::new()),
            Kind::Str => Values::Str(Labels::default()),
        }
    }
}

/// The texts of a column's recent values, by their bits: a direct-mapped cache of
/// [`Cache::SLOTS`] short texts, so that the points of a periodic orbit (repeated on row after
/// row of a sweep) are formatted once.
struct Cache {
    slots: Vec<(u64, u8, [u8; Cache::WIDTH])>,
}

impl Cache {
    const SLOTS: usize = 64;
    const WIDTH: usize = 31;

    fn new() -> Self {
        Cache {
            slots: vec![(0, 0, [0; Cache::WIDTH]); Cache::SLOTS],
        }
    }

    /// Appends the text of the value with `bits` to `out`, formatting `value()` if it is not
    /// cached (and caching it if it is short; an empty slot has length 0, which no text has).
    /// A `float` whose text is integral gets `.0` ([`float_text`]).
    fn put<T: std::fmt::Display>(
        &mut self,
        out: &mut Vec<u8>,
        bits: u64,
        float: bool,
        value: impl FnOnce() -> T,
    ) {
        let slot = &mut self.slots[(bits.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 58) as usize];
        if slot.1 > 0 && slot.0 == bits {
            out.extend_from_slice(&slot.2[..slot.1 as usize]);
            return;
        }
        let start = out.len();
        let _ = write!(out, "{}", value());
        if float && integral(&out[start..]) {
            out.extend_from_slice(b".0");
        }
        let text = &out[start..];
        if text.len() <= Cache::WIDTH {
            slot.0 = bits;
            slot.1 = text.len() as u8;
            slot.2[..text.len()].copy_from_slice(text);
        }
    }
}

/// Whether `{}` of an `f64` wrote an integer (`0`, `-3`, `1000`: digits after an optional
/// sign; `inf`, `NaN` and any text with a `.` are not).
fn integral(text: &[u8]) -> bool {
    let digits = text.strip_prefix(b"-").unwrap_or(text);
    !digits.is_empty() && digits.iter().all(u8::is_ascii_digit)
}

/// The CSV text of a real number: Rust's `{}` (the shortest digits that read back to the same
/// bits, never an exponent), with `.0` after an integer (`0.0`, `-3.0`, `1000.0`), so that every
/// reader (pandas, polars, arrow) sees a float column where the table has one. Non-integral
/// values are `{}`'s text unchanged. Both parse back to the same bits.
pub fn float_text(x: f64) -> String {
    let mut s = x.to_string();
    if integral(s.as_bytes()) {
        s.push_str(".0");
    }
    s
}

/// Appends `s` as a CSV field, quoted (quotes doubled) if it holds a comma, a quote or a line
/// break, as the `csv` crate writes it.
fn quote_into(out: &mut Vec<u8>, s: &str) {
    if s.bytes().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r')) {
        out.push(b'"');
        for b in s.bytes() {
            if b == b'"' {
                out.push(b'"');
            }
            out.push(b);
        }
        out.push(b'"');
    } else {
        out.extend_from_slice(s.as_bytes());
    }
}

/// The metadata of an output: `saltus.output` (its kind: `sweep`, `samples`, ...),
/// `saltus.version`, and `saltus.config`, the run's configuration as JSON (every parameter, the
/// numbers exact).
pub fn run_metadata(output: &str, config: &impl serde::Serialize) -> Vec<(String, String)> {
    vec![
        ("saltus.output".into(), output.into()),
        ("saltus.version".into(), env!("CARGO_PKG_VERSION").into()),
        (
            "saltus.config".into(),
            serde_json::to_string(config).expect("configurations serialize"),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut l = Labels::default();
        for s in ["up", "up", "a,b", "say \"x\""] {
            l.push(s);
        }
        Table::new(vec![("k".into(), "v".into())])
            .with("s", l)
            .unwrap()
            .with("x", vec![0.1, 0.1, -0.0, 1e-300])
            .unwrap()
            .with("n", vec![1u64, 1, 2, u64::MAX])
            .unwrap()
            .with("b", vec![true, false, false, true])
            .unwrap()
    }

    /// The writer gives the bytes of the `csv` crate writing each field with `to_string` (reals
    /// with `.0` after an integer), as the outputs were written before it (the cache of
    /// repeated values changes nothing).
    #[test]
    fn csv_is_the_csv_crates_text() {
        let t = sample();
        let mut w = Vec::new();
        t.write_csv(&mut w).unwrap();
        let want = format!(
            "s,x,n,b\nup,0.1,1,true\nup,0.1,1,false\n\"a,b\",-0.0,2,false\n\"say \"\"x\"\"\",{},18446744073709551615,true\n",
            1e-300
        );
        assert_eq!(String::from_utf8(w).unwrap(), want);
    }

    /// Issue #24: a float column of integral values was written `0`, `3`, which polars reads
    /// as integers. Every real of a float column has a `.` (or is `inf`/`NaN`), reads back to
    /// the same bits, and a non-integral value's text is `{}`'s, unchanged. Checked against
    /// Rust's parser and `{}` (independent of the writer), over extremes and random bits.
    #[test]
    fn every_float_reads_as_a_float_and_back_to_its_bits() {
        let mut xs = vec![
            0.0,
            -0.0,
            1.0,
            -3.0,
            1e15,
            1e16,
            1e300,
            f64::MAX,
            f64::MIN,
            0.5,
            1e-300,
            f64::MIN_POSITIVE,
            5e-324,
            2.5e16,
            123456789.125,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if x.is_finite() {
                xs.push(x);
                xs.push(x.trunc());
            }
        }
        let t = Table::new(vec![]).with("x", xs.clone()).unwrap();
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().skip(1).collect();
        assert_eq!(lines.len(), xs.len());
        for (x, l) in xs.iter().zip(lines) {
            let back: f64 = l.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{l}");
            if x.is_finite() {
                assert!(l.contains('.'), "{l} of {x:e} has no '.'");
            }
            let plain = x.to_string();
            if plain.contains('.') || !x.is_finite() {
                assert_eq!(l, plain);
            } else {
                assert_eq!(l, format!("{plain}.0"));
            }
            assert_eq!(float_text(*x), l);
        }
    }

    #[test]
    fn a_column_of_another_length_is_refused() {
        let e = sample().with("y", vec![1.0]).unwrap_err();
        assert!(matches!(
            e,
            Error::ColumnLength {
                len: 1,
                rows: 4,
                ..
            }
        ));
    }

    #[test]
    fn csv_reads_back_into_the_same_table() {
        let mut l = Labels::default();
        l.push("P-1");
        l.push("chaotic");
        let t = Table::new(vec![])
            .with("r", l)
            .unwrap()
            .with("x", vec![0.1 + 0.2, f64::MIN_POSITIVE])
            .unwrap()
            .with("n", vec![3u64, 4])
            .unwrap()
            .with("b", vec![false, true])
            .unwrap();
        let schema = [
            ("r", Kind::Str),
            ("x", Kind::F64),
            ("n", Kind::U64),
            ("b", Kind::Bool),
        ];
        let back = Table::from_csv("t", &t.to_csv(), &schema, vec![]).unwrap();
        assert_eq!(back, t);
    }
}
