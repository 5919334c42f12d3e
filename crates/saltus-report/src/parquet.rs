//! Tables as Apache Parquet files: one column per [`Table`] column, of the
//! Parquet type of its values (`DOUBLE`, `INT64` marked unsigned, `BOOLEAN`, `BYTE_ARRAY`
//! marked UTF-8; only an optional float column may hold nulls), the table's metadata in the
//! file's key-value metadata, Snappy-compressed pages, one row group per million rows.
//!
//! Written and read with the parquet crate's own column writers and readers, without its Arrow
//! layer (which would add nine crates and about a third of a clean build for four column types);
//! readers of Parquet (pandas, polars, pyarrow, DuckDB) take the types from the Parquet schema.
//!
//! The bytes depend on the table only: the writer's `created_by` is `saltus <version>` and
//! nothing else (no time, no host) goes into the file.

use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::column::reader::ColumnReader;
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use saltus::error::{Error, Result};
use saltus::table::{Labels, Table, Values};
use std::io::Write;
use std::sync::Arc;

/// The writer's `created_by`: the program, not the parquet crate's default with its version.
pub const CREATED_BY: &str = concat!("saltus ", env!("CARGO_PKG_VERSION"));

/// Rows per row group.
const ROW_GROUP: usize = 1 << 20;

fn fail(e: impl std::fmt::Display) -> Error {
    Error::Parquet {
        message: e.to_string(),
    }
}

/// The Parquet field of a column of `values`.
fn field(name: &str, values: &Values) -> Result<Type> {
    let (physical, logical, repetition) = match values {
        Values::F64(_) => (Physical::DOUBLE, None, Repetition::REQUIRED),
        Values::OptF64(_) => (Physical::DOUBLE, None, Repetition::OPTIONAL),
        Values::U64(_) => (
            Physical::INT64,
            Some(LogicalType::integer(64, false)),
            Repetition::REQUIRED,
        ),
        Values::Bool(_) => (Physical::BOOLEAN, None, Repetition::REQUIRED),
        Values::Str(_) => (
            Physical::BYTE_ARRAY,
            Some(LogicalType::String),
            Repetition::REQUIRED,
        ),
    };
    Type::primitive_type_builder(name, physical)
        .with_repetition(repetition)
        .with_logical_type(logical)
        .build()
        .map_err(fail)
}

/// Writes `table` as a Parquet file into `w`.
pub fn write<W: Write + Send>(table: &Table, w: W) -> Result<()> {
    let fields = table
        .columns()
        .iter()
        .map(|c| field(&c.name, &c.values).map(Arc::new))
        .collect::<Result<Vec<_>>>()?;
    let schema = Type::group_type_builder("schema")
        .with_fields(fields)
        .build()
        .map_err(fail)?;
    let props = WriterProperties::builder()
        .set_created_by(CREATED_BY.to_string())
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(
            table
                .metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
        .build();
    let mut writer =
        SerializedFileWriter::new(w, Arc::new(schema), Arc::new(props)).map_err(fail)?;
    let rows = table.columns().first().map_or(0, |c| c.values.len());
    for from in (0..rows).step_by(ROW_GROUP) {
        let to = (from + ROW_GROUP).min(rows);
        let mut group = writer.next_row_group().map_err(fail)?;
        for c in table.columns() {
            let mut col = group
                .next_column()
                .map_err(fail)?
                .ok_or_else(|| fail("the schema has fewer columns than the table"))?;
            match &c.values {
                Values::F64(v) => col
                    .typed::<DoubleType>()
                    .write_batch(&v[from..to], None, None),
                Values::OptF64(v) => {
                    let v = &v[from..to];
                    let present: Vec<f64> = v.iter().flatten().copied().collect();
                    let defined: Vec<i16> = v.iter().map(|x| i16::from(x.is_some())).collect();
                    col.typed::<DoubleType>()
                        .write_batch(&present, Some(&defined), None)
                }
                // Parquet's unsigned 64-bit integers are INT64 columns holding the bits.
                Values::U64(v) => col.typed::<Int64Type>().write_batch(
                    &v[from..to].iter().map(|&x| x as i64).collect::<Vec<_>>(),
                    None,
                    None,
                ),
                Values::Bool(v) => col
                    .typed::<BoolType>()
                    .write_batch(&v[from..to], None, None),
                Values::Str(l) => col.typed::<ByteArrayType>().write_batch(
                    &l.keys[from..to]
                        .iter()
                        .map(|&k| ByteArray::from(l.dict[k as usize].as_str()))
                        .collect::<Vec<_>>(),
                    None,
                    None,
                ),
            }
            .map_err(fail)?;
            col.close().map_err(fail)?;
        }
        group.close().map_err(fail)?;
    }
    writer.close().map_err(fail)?;
    Ok(())
}

/// The bytes of [`write`].
pub fn to_bytes(table: &Table) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    write(table, &mut out)?;
    Ok(out)
}

/// Reads a Parquet file written by [`write`] (or any flat file of `DOUBLE`, unsigned `INT64`,
/// `BOOLEAN` and UTF-8 columns, only the `DOUBLE` ones optional) back into a table, with the
/// file's key-value metadata (an Arrow schema that an Arrow writer embeds, `ARROW:schema`, left
/// out: files of earlier versions of saltus have one).
///
/// A damaged file is an error, never a panic: the column chunks' byte ranges are checked against
/// the file's length before any is read (the parquet crate panics on a negative one), and a
/// panic of the parquet crate on what it reads is caught and reported as an error.
pub fn read(file: std::fs::File) -> Result<Table> {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read_file(file)));
    outcome.unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "the reader failed".into());
        Err(fail(format!("the file is damaged ({why})")))
    })
}

/// Every column chunk's pages lie inside the file (offsets and sizes not negative).
fn check_ranges(meta: &parquet::file::metadata::ParquetMetaData, len: u64) -> Result<()> {
    for rg in meta.row_groups() {
        for c in rg.columns() {
            let start = c
                .dictionary_page_offset()
                .unwrap_or(c.data_page_offset())
                .min(c.data_page_offset());
            let size = c.compressed_size();
            let inside = start >= 0
                && size >= 0
                && (start as u64)
                    .checked_add(size as u64)
                    .is_some_and(|end| end <= len);
            if !inside {
                return Err(fail(format!(
                    "the file is damaged (column {} lies outside the file)",
                    c.column_path()
                )));
            }
        }
    }
    Ok(())
}

fn read_file(file: std::fs::File) -> Result<Table> {
    let len = file.metadata().map_err(fail)?.len();
    let reader = SerializedFileReader::new(file).map_err(fail)?;
    let meta = reader.metadata();
    check_ranges(meta, len)?;
    let metadata = meta
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|k| k.key != "ARROW:schema")
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let descr = meta.file_metadata().schema_descr();
    let mut columns: Vec<Values> = descr
        .columns()
        .iter()
        .map(|c| {
            let optional = c.max_def_level() > 0;
            let bad = |what: &str| {
                Err(fail(format!(
                    "column {} is {what}, not a column saltus writes",
                    c.name()
                )))
            };
            if c.max_rep_level() > 0 || c.path().parts().len() != 1 {
                return bad("nested");
            }
            match (c.physical_type(), c.logical_type_ref(), optional) {
                (Physical::DOUBLE, None, true) => Ok(Values::OptF64(Vec::new())),
                (Physical::DOUBLE, None, false) => Ok(Values::F64(Vec::new())),
                (Physical::INT64, Some(LogicalType::Integer(t)), false)
                    if t.bit_width == 64 && !t.is_signed =>
                {
                    Ok(Values::U64(Vec::new()))
                }
                (Physical::BOOLEAN, None, false) => Ok(Values::Bool(Vec::new())),
                (Physical::BYTE_ARRAY, Some(LogicalType::String), false) => {
                    Ok(Values::Str(Labels::default()))
                }
                (_, _, true) => bad("optional (may hold nulls)"),
                (t, l, _) => bad(&format!("of type {t} {l:?}")),
            }
        })
        .collect::<Result<_>>()?;
    // Reads `rows` whole records of a column chunk (a call may stop at a page's end).
    macro_rules! read_all {
        ($r:expr, $rows:expr, $def:expr, $values:expr, $short:expr) => {{
            let mut got = 0;
            while got < $rows {
                let (n, _, _) = $r
                    .read_records($rows - got, $def, None, $values)
                    .map_err(fail)?;
                if n == 0 {
                    return Err($short());
                }
                got += n;
            }
        }};
    }
    for g in 0..reader.num_row_groups() {
        let group = reader.get_row_group(g).map_err(fail)?;
        let rows = usize::try_from(group.metadata().num_rows()).map_err(fail)?;
        for (i, values) in columns.iter_mut().enumerate() {
            let column = group.get_column_reader(i).map_err(fail)?;
            let short = || {
                fail(format!(
                    "column {} has fewer values than rows",
                    descr.column(i).name()
                ))
            };
            match (column, values) {
                (ColumnReader::DoubleColumnReader(mut r), Values::F64(v)) => {
                    read_all!(r, rows, None, v, short)
                }
                (ColumnReader::DoubleColumnReader(mut r), Values::OptF64(v)) => {
                    let (mut present, mut defined) = (Vec::new(), Vec::new());
                    read_all!(r, rows, Some(&mut defined), &mut present, short);
                    if defined.len() != rows {
                        return Err(short());
                    }
                    let mut it = present.into_iter();
                    for d in defined {
                        v.push(if d > 0 {
                            Some(it.next().ok_or_else(short)?)
                        } else {
                            None
                        });
                    }
                }
                (ColumnReader::Int64ColumnReader(mut r), Values::U64(v)) => {
                    let mut raw = Vec::new();
                    read_all!(r, rows, None, &mut raw, short);
                    v.extend(raw.into_iter().map(|x| x as u64));
                }
                (ColumnReader::BoolColumnReader(mut r), Values::Bool(v)) => {
                    read_all!(r, rows, None, v, short)
                }
                (ColumnReader::ByteArrayColumnReader(mut r), Values::Str(l)) => {
                    let mut raw = Vec::new();
                    read_all!(r, rows, None, &mut raw, short);
                    for b in raw {
                        l.push(b.as_utf8().map_err(fail)?);
                    }
                }
                _ => return Err(fail("a column's pages are not of its type")),
            }
        }
    }
    let mut t = Table::new(metadata);
    for (c, values) in descr.columns().iter().zip(columns) {
        t.push(c.name(), values)?;
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut l = Labels::default();
        for s in ["up", "down", "up"] {
            l.push(s);
        }
        Table::new(vec![("gamma".into(), "0.1".into())])
            .with("direction", l)
            .unwrap()
            .with("z", vec![0.1 + 0.2, -0.0, f64::MAX])
            .unwrap()
            .with("k", vec![0u64, 1, u64::MAX])
            .unwrap()
            .with("ok", vec![true, false, true])
            .unwrap()
    }

    #[test]
    fn a_table_reads_back_bit_for_bit() {
        let t = sample();
        let path =
            std::env::temp_dir().join(format!("saltus-table-{}.parquet", std::process::id()));
        std::fs::write(&path, to_bytes(&t).unwrap()).unwrap();
        let back = read(std::fs::File::open(&path).unwrap()).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back.metadata, t.metadata);
        assert_eq!(back.columns().len(), 4);
        for (a, b) in back.columns().iter().zip(t.columns()) {
            assert_eq!(a.name, b.name);
            match (&a.values, &b.values) {
                (Values::F64(x), Values::F64(y)) => {
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(x), bits(y));
                }
                (x, y) => assert_eq!(x, y),
            }
        }
    }

    #[test]
    fn the_bytes_depend_on_the_table_only() {
        let a = to_bytes(&sample()).unwrap();
        assert_eq!(a, to_bytes(&sample()).unwrap());
        let created_by = CREATED_BY.as_bytes();
        assert!(a.windows(created_by.len()).any(|w| w == created_by));
    }
}
