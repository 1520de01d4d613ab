//! Results as Parquet: one row per member, in member order, one row group per
//! [`ROW_GROUP`] members counted from member 0. The same rows always go through the same
//! encoder in the same row groups, so one run, any thread count, and merged shards give the
//! same bytes.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{BooleanBuilder, Float64Builder, StringBuilder, UInt64Builder};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::member::{MemberError, MemberResult, Outcome};
use crate::plan::Shard;
use crate::spec::Spec;

/// Members per row group (and per batch handed to the thread pool).
pub const ROW_GROUP: usize = 1024;

/// The columns every results file has, before the parameters and the metrics.
pub const FIXED_COLUMNS: [&str; 11] = [
    "member",
    "seed",
    "error",
    "invalid_input",
    "end",
    "end_time_s",
    "abort_cause",
    "abort_time_s",
    "max_depth_m",
    "time_outside_envelope_s",
    // Listed so that no parameter or metric may take the name; it is not a column.
    "shard",
];

/// Key-value metadata keys.
const META_SPEC: &str = "sepiida.sweep.spec";
const META_MEMBERS: &str = "sepiida.sweep.members";
const META_SHARD: &str = "sepiida.sweep.shard";

/// A results file that cannot be read or merged.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Reading or writing a file.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
}

fn file_err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::File {
        file: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The results' schema for `spec`: the fixed columns, each parameter (named by its key
/// path), each metric.
pub fn schema(spec: &Spec) -> SchemaRef {
    let mut fields = vec![
        Field::new("member", DataType::UInt64, false),
        Field::new("seed", DataType::UInt64, false),
        Field::new("error", DataType::Utf8, true),
        // With an error: true when the member's input is refused, false for a failed run.
        Field::new("invalid_input", DataType::Boolean, true),
        Field::new("end", DataType::Utf8, true),
        Field::new("end_time_s", DataType::Float64, true),
        Field::new("abort_cause", DataType::Utf8, true),
        Field::new("abort_time_s", DataType::Float64, true),
        Field::new("max_depth_m", DataType::Float64, true),
        Field::new("time_outside_envelope_s", DataType::Float64, true),
    ];
    for p in &spec.parameters {
        fields.push(Field::new(&p.key, DataType::Float64, false));
    }
    for m in &spec.metrics {
        fields.push(Field::new(&m.name, DataType::Float64, true));
    }
    Arc::new(Schema::new(fields))
}

/// The rows as one batch.
pub fn to_batch(spec: &Spec, rows: &[MemberResult]) -> RecordBatch {
    let n = rows.len();
    let mut member = UInt64Builder::with_capacity(n);
    let mut seed = UInt64Builder::with_capacity(n);
    let mut error = StringBuilder::new();
    let mut invalid_input = BooleanBuilder::with_capacity(n);
    let mut end = StringBuilder::new();
    let mut end_time = Float64Builder::with_capacity(n);
    let mut abort_cause = StringBuilder::new();
    let mut abort_time = Float64Builder::with_capacity(n);
    let mut max_depth = Float64Builder::with_capacity(n);
    let mut outside = Float64Builder::with_capacity(n);
    let mut params: Vec<Float64Builder> = spec
        .parameters
        .iter()
        .map(|_| Float64Builder::with_capacity(n))
        .collect();
    let mut metrics: Vec<Float64Builder> = spec
        .metrics
        .iter()
        .map(|_| Float64Builder::with_capacity(n))
        .collect();
    for r in rows {
        member.append_value(r.member);
        seed.append_value(r.seed);
        for (b, v) in params.iter_mut().zip(&r.values) {
            b.append_value(*v);
        }
        match &r.outcome {
            Ok(o) => {
                error.append_null();
                invalid_input.append_null();
                end.append_value(&o.end);
                end_time.append_value(o.end_time_s);
                abort_cause.append_option(o.abort_cause.as_deref());
                abort_time.append_option(o.abort_time_s);
                max_depth.append_value(o.max_depth_m);
                outside.append_option(o.time_outside_envelope_s);
                for (b, v) in metrics.iter_mut().zip(&o.metrics) {
                    b.append_value(*v);
                }
            }
            Err(e) => {
                error.append_value(&e.message);
                invalid_input.append_value(e.invalid_input);
                end.append_null();
                end_time.append_null();
                abort_cause.append_null();
                abort_time.append_null();
                max_depth.append_null();
                outside.append_null();
                for b in &mut metrics {
                    b.append_null();
                }
            }
        }
    }
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(member.finish()),
        Arc::new(seed.finish()),
        Arc::new(error.finish()),
        Arc::new(invalid_input.finish()),
        Arc::new(end.finish()),
        Arc::new(end_time.finish()),
        Arc::new(abort_cause.finish()),
        Arc::new(abort_time.finish()),
        Arc::new(max_depth.finish()),
        Arc::new(outside.finish()),
    ];
    columns.extend(params.iter_mut().map(|b| Arc::new(b.finish()) as ArrayRef));
    columns.extend(metrics.iter_mut().map(|b| Arc::new(b.finish()) as ArrayRef));
    RecordBatch::try_new(schema(spec), columns).expect("columns match the schema")
}

/// The writer settings of every file of a sweep: the spec and the member count (and the
/// shard, for a shard's file) in the metadata.
fn properties(spec: &Spec, shard: Shard, max_row_group: usize) -> WriterProperties {
    let mut meta = vec![
        KeyValue::new(META_SPEC.to_string(), spec.text.clone()),
        KeyValue::new(META_MEMBERS.to_string(), spec.members.to_string()),
    ];
    if shard != Shard::ALL {
        meta.push(KeyValue::new(META_SHARD.to_string(), shard.to_string()));
    }
    WriterProperties::builder()
        // A fixed writer name: the bytes must not change with the library's version
        // string between a shard run and a merge on another machine.
        .set_created_by("sepiida-sweep".to_string())
        .set_max_row_group_size(max_row_group)
        .set_key_value_metadata(Some(meta))
        .build()
}

/// Writes rows in member order, one row group per [`ROW_GROUP`] rows.
pub struct ResultsWriter {
    writer: ArrowWriter<File>,
    path: std::path::PathBuf,
}

impl ResultsWriter {
    /// Create `path` for the results of `shard` of `spec` (the whole sweep: no shard mark).
    pub fn create(spec: &Spec, shard: Shard, path: &Path) -> Result<Self, OutputError> {
        let file = File::create(path).map_err(|e| file_err(path, e))?;
        let props = properties(spec, shard, ROW_GROUP);
        let writer =
            ArrowWriter::try_new(file, schema(spec), Some(props)).map_err(|e| file_err(path, e))?;
        Ok(ResultsWriter {
            writer,
            path: path.to_path_buf(),
        })
    }

    /// Append rows (in member order) as one row group.
    pub fn write(&mut self, spec: &Spec, rows: &[MemberResult]) -> Result<(), OutputError> {
        if rows.is_empty() {
            return Ok(());
        }
        self.writer
            .write(&to_batch(spec, rows))
            .and_then(|_| self.writer.flush())
            .map_err(|e| file_err(&self.path, e))
    }

    /// Finish the file.
    pub fn close(self) -> Result<(), OutputError> {
        self.writer
            .close()
            .map(|_| ())
            .map_err(|e| file_err(&self.path, e))
    }
}

/// A results file read back: its spec text, its shard (None for a whole sweep), the sweep's
/// member count and the rows.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultsFile {
    /// The spec text that made it.
    pub spec_text: String,
    /// Members of the whole sweep.
    pub members: u64,
    /// The shard it holds, if it is one.
    pub shard: Option<Shard>,
    /// Its rows, in member order.
    pub rows: Vec<MemberResult>,
}

/// Read a results file written by [`ResultsWriter`] (for `spec`'s schema).
pub fn read_results(spec: &Spec, path: &Path) -> Result<ResultsFile, OutputError> {
    let bad = |m: String| file_err(path, m);
    let file = File::open(path).map_err(|e| file_err(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| file_err(path, e))?;
    let kv: Vec<(String, String)> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|v| {
            v.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let get = |key: &str| kv.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let spec_text = get(META_SPEC).ok_or_else(|| bad("not a sepiida sweep results file".into()))?;
    let members: u64 = get(META_MEMBERS)
        .and_then(|m| m.parse().ok())
        .ok_or_else(|| bad(format!("no valid {META_MEMBERS} metadata")))?;
    let shard = match get(META_SHARD) {
        Some(s) => Some(
            s.parse::<Shard>()
                .map_err(|e| bad(format!("shard metadata: {e}")))?,
        ),
        None => None,
    };
    if builder.schema().fields() != schema(spec).fields() {
        return Err(bad("its columns are not those of this spec".into()));
    }
    let reader = builder.build().map_err(|e| file_err(path, e))?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| file_err(path, e))?;
        decode(spec, &batch, &mut rows);
    }
    Ok(ResultsFile {
        spec_text,
        members,
        shard,
        rows,
    })
}

fn decode(spec: &Spec, b: &RecordBatch, out: &mut Vec<MemberResult>) {
    let u = |i: usize| {
        b.column(i)
            .as_any()
            .downcast_ref::<UInt64Array>()
            .expect("schema")
    };
    let f = |i: usize| {
        b.column(i)
            .as_any()
            .downcast_ref::<Float64Array>()
            .expect("schema")
    };
    let s = |i: usize| {
        b.column(i)
            .as_any()
            .downcast_ref::<StringArray>()
            .expect("schema")
    };
    let opt_f = |a: &Float64Array, r: usize| (!a.is_null(r)).then(|| a.value(r));
    let opt_s = |a: &StringArray, r: usize| (!a.is_null(r)).then(|| a.value(r).to_string());
    let invalid_input = b
        .column(3)
        .as_any()
        .downcast_ref::<BooleanArray>()
        .expect("schema");
    let (member, seed, error, end) = (u(0), u(1), s(2), s(4));
    let (end_time, abort_cause, abort_time, max_depth, outside) = (f(5), s(6), f(7), f(8), f(9));
    let np = spec.parameters.len();
    let params: Vec<&Float64Array> = (0..np).map(|i| f(10 + i)).collect();
    let metrics: Vec<&Float64Array> = (0..spec.metrics.len()).map(|i| f(10 + np + i)).collect();
    for r in 0..b.num_rows() {
        let outcome = match opt_s(error, r) {
            Some(message) => Err(MemberError {
                invalid_input: !invalid_input.is_null(r) && invalid_input.value(r),
                message,
            }),
            None => Ok(Outcome {
                end: end.value(r).to_string(),
                end_time_s: end_time.value(r),
                abort_cause: opt_s(abort_cause, r),
                abort_time_s: opt_f(abort_time, r),
                max_depth_m: max_depth.value(r),
                time_outside_envelope_s: opt_f(outside, r),
                metrics: metrics.iter().map(|a| a.value(r)).collect(),
                series: Vec::new(),
            }),
        };
        out.push(MemberResult {
            member: member.value(r),
            seed: seed.value(r),
            values: params.iter().map(|a| a.value(r)).collect(),
            outcome,
        });
    }
}

/// Join shard files of one sweep into `output`, the same bytes as the whole sweep run at
/// once. The shards must all come from `spec` and together hold every member exactly once.
pub fn merge(spec: &Spec, inputs: &[&Path], output: &Path) -> Result<u64, OutputError> {
    let mut rows = Vec::new();
    for path in inputs {
        let f = read_results(spec, path)?;
        if f.spec_text != spec.text {
            return Err(file_err(
                path,
                "was made by a different spec (its spec text differs)",
            ));
        }
        if f.members != spec.members {
            return Err(file_err(path, "has a different member count"));
        }
        rows.extend(f.rows);
    }
    rows.sort_by_key(|r| r.member);
    for (expected, r) in (0..spec.members).zip(&rows) {
        if r.member != expected {
            let problem = if r.member < expected {
                format!("member {} is in two inputs", r.member)
            } else {
                format!("member {expected} is in no input (a shard is missing)")
            };
            return Err(file_err(output, problem));
        }
    }
    if rows.len() as u64 != spec.members {
        let problem = if (rows.len() as u64) < spec.members {
            format!("member {} is in no input (a shard is missing)", rows.len())
        } else {
            format!("member {} is in two inputs", spec.members - 1)
        };
        return Err(file_err(output, problem));
    }
    if spec.series.is_some() {
        // Each shard's samples, read into its rows (the rows are sorted by member now).
        for path in inputs {
            read_series(spec, &series_path(path), &mut rows)?;
        }
    }
    let mut w = ResultsWriter::create(spec, Shard::ALL, output)?;
    let mut sw = SeriesWriter::create(spec, Shard::ALL, &series_path(output))?;
    for chunk in rows.chunks(ROW_GROUP) {
        w.write(spec, chunk)?;
        if let Some(sw) = &mut sw {
            sw.write(chunk)?;
        }
    }
    w.close()?;
    if let Some(sw) = sw {
        sw.close()?;
    }
    Ok(rows.len() as u64)
}

/// Where the decimated series of a results file go: `results.parquet` →
/// `series.parquet`, `results-shard-1-of-4.parquet` → `series-shard-1-of-4.parquet`; any
/// other name gets `-series` before its extension.
pub fn series_path(results: &Path) -> PathBuf {
    let name = results
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let series = match name.strip_prefix("results") {
        Some(rest) => format!("series{rest}"),
        None => match name.rsplit_once('.') {
            Some((stem, ext)) => format!("{stem}-series.{ext}"),
            None => format!("{name}-series"),
        },
    };
    results.with_file_name(series)
}

/// The series file's schema: `member`, then the kept columns by name (`time_s` first).
pub fn series_schema(spec: &Spec) -> Option<SchemaRef> {
    let s = spec.series.as_ref()?;
    let mut fields = vec![Field::new("member", DataType::UInt64, false)];
    for &c in &s.columns {
        fields.push(Field::new(&spec.columns[c], DataType::Float64, false));
    }
    Some(Arc::new(Schema::new(fields)))
}

/// Writes the `[series]` samples of the members, in member order: one row per kept sample,
/// one row group per [`ROW_GROUP`] members (so one run, any thread count and merged shards
/// give the same bytes). Failed members have no rows.
pub struct SeriesWriter {
    writer: ArrowWriter<File>,
    path: PathBuf,
    schema: SchemaRef,
    width: usize,
}

impl SeriesWriter {
    /// Create `path` for the series of `shard` of `spec`; None when the spec keeps none.
    pub fn create(spec: &Spec, shard: Shard, path: &Path) -> Result<Option<Self>, OutputError> {
        let Some(schema) = series_schema(spec) else {
            return Ok(None);
        };
        let file = File::create(path).map_err(|e| file_err(path, e))?;
        // A row group holds all the samples of ROW_GROUP members, whatever their count.
        let props = properties(spec, shard, usize::MAX);
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props))
            .map_err(|e| file_err(path, e))?;
        Ok(Some(SeriesWriter {
            writer,
            path: path.to_path_buf(),
            width: schema.fields().len() - 1,
            schema,
        }))
    }

    /// Append the series of `rows` (in member order) as one row group.
    pub fn write(&mut self, rows: &[MemberResult]) -> Result<(), OutputError> {
        let n: usize = rows
            .iter()
            .filter_map(|r| r.outcome.as_ref().ok())
            .map(|o| o.series.len() / self.width)
            .sum();
        if n == 0 {
            return Ok(());
        }
        let mut member = UInt64Builder::with_capacity(n);
        let mut cols: Vec<Float64Builder> = (0..self.width)
            .map(|_| Float64Builder::with_capacity(n))
            .collect();
        for r in rows {
            let Ok(o) = &r.outcome else { continue };
            for sample in o.series.chunks_exact(self.width) {
                member.append_value(r.member);
                for (b, v) in cols.iter_mut().zip(sample) {
                    b.append_value(*v);
                }
            }
        }
        let mut columns: Vec<ArrayRef> = vec![Arc::new(member.finish())];
        columns.extend(cols.iter_mut().map(|b| Arc::new(b.finish()) as ArrayRef));
        let batch =
            RecordBatch::try_new(self.schema.clone(), columns).expect("columns match the schema");
        self.writer
            .write(&batch)
            .and_then(|_| self.writer.flush())
            .map_err(|e| file_err(&self.path, e))
    }

    /// Finish the file.
    pub fn close(self) -> Result<(), OutputError> {
        self.writer
            .close()
            .map(|_| ())
            .map_err(|e| file_err(&self.path, e))
    }
}

/// Read the series file at `path` back into `rows` (matched by member index; rows of
/// members that are not in `rows` are an error).
pub fn read_series(spec: &Spec, path: &Path, rows: &mut [MemberResult]) -> Result<(), OutputError> {
    let Some(schema) = series_schema(spec) else {
        return Ok(());
    };
    let bad = |m: String| file_err(path, m);
    let file = File::open(path).map_err(|e| file_err(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| file_err(path, e))?;
    if builder.schema().fields() != schema.fields() {
        return Err(bad(
            "its columns are not those of this spec's [series]".into()
        ));
    }
    let reader = builder.build().map_err(|e| file_err(path, e))?;
    // Rows are in member order, so the member of each sample is found by a forward scan.
    let mut at = 0;
    for batch in reader {
        let b = batch.map_err(|e| file_err(path, e))?;
        let member = b
            .column(0)
            .as_any()
            .downcast_ref::<UInt64Array>()
            .expect("schema");
        let cols: Vec<&Float64Array> = (1..b.num_columns())
            .map(|i| {
                b.column(i)
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .expect("schema")
            })
            .collect();
        for r in 0..b.num_rows() {
            let m = member.value(r);
            while at < rows.len() && rows[at].member < m {
                at += 1;
            }
            let Some(Ok(o)) = rows
                .get_mut(at)
                .filter(|row| row.member == m)
                .map(|row| row.outcome.as_mut())
            else {
                return Err(bad(format!(
                    "has samples of member {m}, which is not a member that ran in the results"
                )));
            };
            o.series.extend(cols.iter().map(|c| c.value(r)));
        }
    }
    Ok(())
}
