//! Tables as Apache Parquet files (feature `parquet`): one column per [`Table`] column, of the
//! Arrow type of its values (`Float64`, `UInt64`, `Boolean`, `Utf8`), the table's metadata in the
//! file's key-value metadata, Snappy-compressed pages, one row group per million rows.
//!
//! The bytes depend on the table only: the writer's `created_by` is `saltus <version>` and
//! nothing else (no time, no host) goes into the file.

use super::{Labels, Table, Values};
use crate::error::{Error, Result};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::io::Write;
use std::sync::Arc;

/// The writer's `created_by`: the program, not the parquet crate's default with its version.
pub const CREATED_BY: &str = concat!("saltus ", env!("CARGO_PKG_VERSION"));

fn fail(e: impl std::fmt::Display) -> Error {
    Error::Parquet {
        message: e.to_string(),
    }
}

fn array(values: &Values) -> (DataType, ArrayRef) {
    match values {
        Values::F64(v) => (DataType::Float64, Arc::new(Float64Array::from(v.clone()))),
        Values::OptF64(v) => (DataType::Float64, Arc::new(Float64Array::from(v.clone()))),
        Values::U64(v) => (DataType::UInt64, Arc::new(UInt64Array::from(v.clone()))),
        Values::Bool(v) => (DataType::Boolean, Arc::new(BooleanArray::from(v.clone()))),
        Values::Str(l) => (
            DataType::Utf8,
            Arc::new(StringArray::from_iter_values(
                l.keys.iter().map(|&k| l.dict[k as usize].as_str()),
            )),
        ),
    }
}

/// Writes `table` as a Parquet file into `w`.
pub fn write<W: Write + Send>(table: &Table, w: W) -> Result<()> {
    let (fields, arrays): (Vec<Field>, Vec<ArrayRef>) = table
        .columns()
        .iter()
        .map(|c| {
            let (ty, a) = array(&c.values);
            let nullable = matches!(c.values, Values::OptF64(_));
            (Field::new(&c.name, ty, nullable), a)
        })
        .unzip();
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(fail)?;
    let props = WriterProperties::builder()
        .set_created_by(CREATED_BY.to_string())
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(1 << 20))
        .set_key_value_metadata(Some(
            table
                .metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
        .build();
    let mut writer = ArrowWriter::try_new(w, schema, Some(props)).map_err(fail)?;
    writer.write(&batch).map_err(fail)?;
    writer.close().map_err(fail)?;
    Ok(())
}

/// The bytes of [`write`].
pub fn to_bytes(table: &Table) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    write(table, &mut out)?;
    Ok(out)
}

/// Reads a Parquet file written by [`write`] (or any file of `Float64`, `UInt64`, `Boolean` and
/// `Utf8` columns, only the `Float64` ones nullable) back into a table, with the file's key-value metadata (the
/// Arrow schema the writer embeds, `ARROW:schema`, left out).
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
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(fail)?;
    check_ranges(builder.metadata(), len)?;
    let metadata = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|k| k.key != "ARROW:schema")
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let schema = builder.schema().clone();
    let mut columns: Vec<Values> = schema
        .fields()
        .iter()
        .map(|f| match f.data_type() {
            DataType::Float64 if f.is_nullable() => Ok(Values::OptF64(Vec::new())),
            DataType::Float64 => Ok(Values::F64(Vec::new())),
            DataType::UInt64 => Ok(Values::U64(Vec::new())),
            DataType::Boolean => Ok(Values::Bool(Vec::new())),
            DataType::Utf8 => Ok(Values::Str(Labels::default())),
            other => Err(fail(format!(
                "column {} is of type {other}, not one saltus writes",
                f.name()
            ))),
        })
        .collect::<Result<_>>()?;
    for batch in builder.build().map_err(fail)? {
        let batch = batch.map_err(fail)?;
        for ((values, a), f) in columns.iter_mut().zip(batch.columns()).zip(schema.fields()) {
            let any = a.as_any();
            if let Values::OptF64(v) = values {
                v.extend(downcast::<Float64Array>(any)?.iter());
                continue;
            }
            if a.null_count() > 0 {
                return Err(fail(format!("column {} has missing values", f.name())));
            }
            match values {
                Values::OptF64(_) => unreachable!("read above"),
                Values::F64(v) => v.extend(downcast::<Float64Array>(any)?.values().iter()),
                Values::U64(v) => v.extend(downcast::<UInt64Array>(any)?.values().iter()),
                Values::Bool(v) => v.extend(downcast::<BooleanArray>(any)?.values().iter()),
                Values::Str(l) => downcast::<StringArray>(any)?
                    .iter()
                    .for_each(|s| l.push(s.unwrap_or_default())),
            }
        }
    }
    let mut t = Table::new(metadata);
    for (f, values) in schema.fields().iter().zip(columns) {
        t.push(f.name(), values)?;
    }
    Ok(t)
}

fn downcast<T: 'static>(any: &dyn std::any::Any) -> Result<&T> {
    any.downcast_ref::<T>()
        .ok_or_else(|| fail("a column's arrays are not of its type"))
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
