//! A shard's rows as a file: Apache Parquet (the `parquet`/`arrow` crates, snappy pages, the
//! spec embedded as key-value metadata) or CSV ([`super::csv`]). Both are written to a temporary file and
//! renamed, so a killed sweep leaves no partial shard. Read back as [`Point`]s for the summary
//! and the maps.

use super::csv;
use super::row::Row;
use super::spec::{SweepSpec, Value, Values};
use crate::{Error, Result};
use arrow_array::builder::{Float64Builder, StringBuilder, UInt32Builder, UInt64Builder};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use std::path::Path;
use std::sync::Arc;

/// Key-value metadata of every shard.
pub const SPEC_KEY: &str = "walker.sweep.spec";
pub const HASH_KEY: &str = "walker.sweep.hash";
pub const SHARD_KEY: &str = "walker.sweep.shard";

fn io(what: &Path, e: impl std::fmt::Display) -> Error {
    Error::Input(format!("{}: {e}", what.display()))
}

/// The table's schema: `run`, one column per axis named as its field, the report.
pub fn schema(spec: &SweepSpec) -> Schema {
    let mut fields = vec![Field::new("run", DataType::UInt64, false)];
    for a in &spec.axes {
        let t = match a.values {
            Values::Names(_) => DataType::Utf8,
            _ => DataType::Float64,
        };
        fields.push(Field::new(a.field.name(), t, false));
    }
    fields.push(Field::new("outcome", DataType::Utf8, false));
    fields.push(Field::new("steps_completed", DataType::UInt32, false));
    fields.push(Field::new("fall_step", DataType::UInt32, true));
    fields.push(Field::new("fall_time_s", DataType::Float64, true));
    fields.push(Field::new("fall_reason", DataType::Utf8, true));
    for k in 1..=4 {
        fields.push(Field::new(
            format!("peak_torque_nm_{k}"),
            DataType::Float64,
            false,
        ));
    }
    for k in 1..=4 {
        fields.push(Field::new(
            format!("peak_power_w_{k}"),
            DataType::Float64,
            false,
        ));
    }
    fields.push(Field::new("mean_speed_mps", DataType::Float64, true));
    fields.push(Field::new("energy_per_m_j", DataType::Float64, true));
    fields.push(Field::new("fallback_ticks", DataType::UInt64, false));
    Schema::new(fields)
}

fn batch(spec: &SweepSpec, rows: &[Row]) -> Result<RecordBatch> {
    let f64s = |f: &dyn Fn(&Row) -> Option<f64>| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(rows.len());
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let texts = |f: &dyn Fn(&Row) -> Option<String>| -> ArrayRef {
        let mut b = StringBuilder::new();
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let mut run = UInt64Builder::with_capacity(rows.len());
    rows.iter().for_each(|r| run.append_value(r.run));
    let mut columns: Vec<ArrayRef> = vec![Arc::new(run.finish())];
    for (i, a) in spec.axes.iter().enumerate() {
        columns.push(match a.values {
            Values::Names(_) => texts(&|r| Some(r.point[i].name().to_string())),
            _ => f64s(&|r| Some(r.point[i].number())),
        });
    }
    columns.push(texts(&|r| {
        Some(if r.walked { "walked" } else { "fell" }.into())
    }));
    let mut steps = UInt32Builder::new();
    let mut fall_step = UInt32Builder::new();
    for r in rows {
        steps.append_value(r.steps_completed);
        fall_step.append_option(r.fall_step);
    }
    columns.push(Arc::new(steps.finish()));
    columns.push(Arc::new(fall_step.finish()));
    columns.push(f64s(&|r| r.fall_time_s));
    columns.push(texts(&|r| r.fall_reason.map(str::to_string)));
    for k in 0..4 {
        columns.push(f64s(&|r| Some(r.peak_torque_nm[k])));
    }
    for k in 0..4 {
        columns.push(f64s(&|r| Some(r.peak_power_w[k])));
    }
    columns.push(f64s(&|r| r.mean_speed_mps));
    columns.push(f64s(&|r| r.energy_per_m_j));
    let mut fb = UInt64Builder::new();
    rows.iter().for_each(|r| fb.append_value(r.fallback_ticks));
    columns.push(Arc::new(fb.finish()));
    RecordBatch::try_new(Arc::new(schema(spec)), columns)
        .map_err(|e| Error::Analysis(format!("sweep table: {e}")))
}

/// Writes `rows` to `path` as Parquet, with the spec, its hash and `shard` ("I/N") as
/// metadata.
pub fn write_parquet(spec: &SweepSpec, shard: &str, rows: &[Row], path: &Path) -> Result<()> {
    let bytes = parquet_bytes(spec, shard, rows).map_err(|e| io(path, e))?;
    crate::files::write_atomic("--out", path, &bytes)
}

/// `rows` as a Parquet file in memory (what [`write_parquet`] writes; a Dask task returns it).
pub fn parquet_bytes(spec: &SweepSpec, shard: &str, rows: &[Row]) -> Result<Vec<u8>> {
    let fail = |e: parquet::errors::ParquetError| Error::Analysis(format!("sweep table: {e}"));
    let batch = batch(spec, rows)?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(vec![
            KeyValue::new(SPEC_KEY.into(), spec.text.clone()),
            KeyValue::new(HASH_KEY.into(), spec.hash()),
            KeyValue::new(SHARD_KEY.into(), shard.to_string()),
        ]))
        .build();
    let mut bytes = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut bytes, batch.schema(), Some(props)).map_err(fail)?;
    writer.write(&batch).map_err(fail)?;
    writer.close().map_err(fail)?;
    Ok(bytes)
}

/// Writes `rows` to `path` as CSV (RFC 4180, [`super::csv`]: a field holding a comma, a quote
/// or a line break is quoted; same columns; empty fields for nulls), and beside it
/// [`meta_path`] with the hash and the row count (what the Parquet metadata holds).
pub fn write_csv(spec: &SweepSpec, shard: &str, rows: &[Row], path: &Path) -> Result<()> {
    let mut out = String::new();
    let header: Vec<String> = schema(spec)
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    csv::write_record(&mut out, &header);
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in rows {
        let mut cells = vec![r.run.to_string()];
        cells.extend(r.point.iter().map(|v| match v {
            Value::Number(x) => x.to_string(),
            Value::Name(s) => s.clone(),
        }));
        cells.push(if r.walked { "walked" } else { "fell" }.into());
        cells.push(r.steps_completed.to_string());
        cells.push(r.fall_step.map_or(String::new(), |s| s.to_string()));
        cells.push(opt(r.fall_time_s));
        cells.push(r.fall_reason.unwrap_or("").to_string());
        cells.extend(r.peak_torque_nm.iter().map(f64::to_string));
        cells.extend(r.peak_power_w.iter().map(f64::to_string));
        cells.push(opt(r.mean_speed_mps));
        cells.push(opt(r.energy_per_m_j));
        cells.push(r.fallback_ticks.to_string());
        csv::write_record(&mut out, &cells);
    }
    crate::files::write_atomic("--out", path, out.as_bytes())?;
    let meta = format!(
        "{HASH_KEY}={}\n{SHARD_KEY}={shard}\nrows={}\n",
        spec.hash(),
        rows.len()
    );
    crate::files::write_atomic("--out", &meta_path(path), meta.as_bytes())
}

/// The side file of a CSV shard, `_NAME.meta` beside it: its leading `_` makes dataset readers
/// (pyarrow, so pandas) skip it.
pub fn meta_path(path: &Path) -> std::path::PathBuf {
    let name = path.file_name().map_or("".into(), |n| n.to_string_lossy());
    path.with_file_name(format!("_{name}.meta"))
}

/// A CSV file's header and records ([`super::csv::parse`]).
fn csv_records(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>)> {
    let text = std::fs::read_to_string(path).map_err(|e| io(path, e))?;
    let mut records = csv::parse(&text).map_err(|e| io(path, e))?.into_iter();
    let header = records.next().unwrap_or_default();
    Ok((header, records.collect()))
}

/// The rows and spec hash of a finished shard file, if it is one (Parquet or CSV).
pub fn finished(path: &Path) -> Option<(u64, String)> {
    if path.extension().is_some_and(|e| e == "parquet") {
        let file = std::fs::File::open(path).ok()?;
        let reader = SerializedFileReader::new(file).ok()?;
        let meta = reader.metadata().file_metadata();
        let hash = meta
            .key_value_metadata()?
            .iter()
            .find(|kv| kv.key == HASH_KEY)?
            .value
            .clone()?;
        Some((meta.num_rows() as u64, hash))
    } else {
        let meta = std::fs::read_to_string(meta_path(path)).ok()?;
        let get = |k: &str| {
            meta.lines()
                .find_map(|l| l.strip_prefix(&format!("{k}=")))
                .map(str::to_string)
        };
        let rows: u64 = get("rows")?.parse().ok()?;
        let records = csv_records(path).ok()?.1.len() as u64;
        (records == rows).then_some((rows, get(HASH_KEY)?))
    }
}

/// One run as read back from the shards: what the summary and the maps need.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub run: u64,
    pub walked: bool,
    /// Its value on every axis, in spec order.
    pub values: Vec<Value>,
}

/// The points of a Parquet shard file.
pub fn parquet_points(path: &Path, spec: &SweepSpec) -> Result<Vec<Point>> {
    let bad = |e: String| Error::Input(format!("{}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.build())
        .map_err(|e| bad(e.to_string()))?;
    let mut points = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| bad(e.to_string()))?;
        let column = |name: &str| {
            batch
                .column_by_name(name)
                .ok_or_else(|| bad(format!("no column `{name}`")))
        };
        let texts = |name: &str| {
            column(name)?
                .as_any()
                .downcast_ref::<StringArray>()
                .cloned()
                .ok_or_else(|| bad(format!("column `{name}` is not text")))
        };
        let run = column("run")?
            .as_any()
            .downcast_ref::<UInt64Array>()
            .cloned()
            .ok_or_else(|| bad("column `run` is not uint64".into()))?;
        let outcome = texts("outcome")?;
        enum Col {
            Names(StringArray),
            Numbers(Float64Array),
        }
        let axes = spec
            .axes
            .iter()
            .map(|a| {
                let name = a.field.name();
                if a.field.categorical() {
                    texts(name).map(Col::Names)
                } else {
                    column(name)?
                        .as_any()
                        .downcast_ref::<Float64Array>()
                        .cloned()
                        .map(Col::Numbers)
                        .ok_or_else(|| bad(format!("column `{name}` is not float64")))
                }
            })
            .collect::<Result<Vec<_>>>()?;
        for k in 0..batch.num_rows() {
            points.push(Point {
                run: run.value(k),
                walked: outcome.value(k) == "walked",
                values: axes
                    .iter()
                    .map(|c| match c {
                        Col::Names(t) => Value::Name(t.value(k).to_string()),
                        Col::Numbers(x) => Value::Number(x.value(k)),
                    })
                    .collect(),
            });
        }
    }
    Ok(points)
}

/// The points of a CSV shard file.
pub fn csv_points(path: &Path, spec: &SweepSpec) -> Result<Vec<Point>> {
    let bad = |e: String| Error::Input(format!("{}: {e}", path.display()));
    let (header, records) = csv_records(path)?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column `{name}`")))
    };
    let (run, outcome) = (col("run")?, col("outcome")?);
    let axes = spec
        .axes
        .iter()
        .map(|a| Ok((col(a.field.name())?, a.field.categorical())))
        .collect::<Result<Vec<_>>>()?;
    records
        .iter()
        .map(|cells| {
            let cell = |i: usize| {
                cells
                    .get(i)
                    .map(String::as_str)
                    .ok_or_else(|| bad("short row".into()))
            };
            let number = |i: usize| {
                let c = cell(i)?;
                c.parse::<f64>()
                    .map_err(|_| bad(format!("`{c}` is not a number")))
            };
            Ok(Point {
                run: number(run)? as u64,
                walked: cell(outcome)? == "walked",
                values: axes
                    .iter()
                    .map(|&(i, names)| match names {
                        true => cell(i).map(|c| Value::Name(c.to_string())),
                        false => number(i).map(Value::Number),
                    })
                    .collect::<Result<_>>()?,
            })
        })
        .collect()
}
