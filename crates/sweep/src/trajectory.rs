//! The trajectory file of `drillsweep simulate --trajectory`: one Parquet row per
//! sample, columns `t` (s), one per state variable (`x, v, theta, w, a1, b1..b{N-1}`,
//! SI units), `phase` (`cutting` / `interrupted`), `chip` (m) and `bit_speed` (rad/s).
//! The file's key-value metadata holds the parameters and the run settings. The file
//! is written to a temporary sibling and renamed, so a reader never sees half a file.

use crate::error::{Error, Result};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use drillsweep_model::simulate::{state_names, Trajectory};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per Parquet row group.
const ROW_GROUP: usize = 65_536;

/// Writes `tr` (samples of an N-mode run, N = `modes`) to `path`, with `metadata`
/// (key, value) pairs in the file footer. Atomic: a temporary file beside `path` is
/// written, flushed and renamed over it.
pub fn write_trajectory(
    path: &Path,
    tr: &Trajectory,
    modes: usize,
    metadata: &[(String, String)],
) -> Result<()> {
    let tmp = temp_path(path);
    let res = write_file(&tmp, path, tr, modes, metadata)
        .and_then(|_| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// `dir/.name.tmp-PID`, beside the target so that the rename stays on one file system.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "trajectory.parquet".to_string());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

fn write_file(
    tmp: &Path,
    target: &Path,
    tr: &Trajectory,
    modes: usize,
    metadata: &[(String, String)],
) -> Result<()> {
    let pq = |e: parquet::errors::ParquetError| Error::Parquet {
        path: target.to_path_buf(),
        message: e.to_string(),
    };
    let dim = modes + 4;
    if tr.dim != dim && !tr.is_empty() {
        return Err(Error::Parquet {
            path: target.to_path_buf(),
            message: format!("trajectory has dimension {}, expected {dim}", tr.dim),
        });
    }
    let names = state_names(modes);
    let mut fields = vec![Field::new("t", DataType::Float64, false)];
    fields.extend(
        names
            .iter()
            .map(|n| Field::new(n, DataType::Float64, false)),
    );
    fields.push(Field::new("phase", DataType::Utf8, false));
    fields.push(Field::new("chip", DataType::Float64, false));
    fields.push(Field::new("bit_speed", DataType::Float64, false));
    let schema = Arc::new(Schema::new(fields));
    let kv = metadata
        .iter()
        .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
        .collect();
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(kv))
        .build();
    let file = File::create(tmp).map_err(|e| Error::io(tmp, e))?;
    let mut w = ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(pq)?;
    let n = tr.len();
    let mut start = 0;
    loop {
        let end = (start + ROW_GROUP).min(n);
        let mut cols: Vec<ArrayRef> = Vec::with_capacity(dim + 4);
        cols.push(Arc::new(Float64Array::from(tr.t[start..end].to_vec())));
        for i in 0..dim {
            let c: Vec<f64> = (start..end).map(|k| tr.state[k * dim + i]).collect();
            cols.push(Arc::new(Float64Array::from(c)));
        }
        let ph: Vec<&str> = tr.phase[start..end].iter().map(|p| p.as_str()).collect();
        cols.push(Arc::new(StringArray::from(ph)));
        cols.push(Arc::new(Float64Array::from(tr.chip[start..end].to_vec())));
        cols.push(Arc::new(Float64Array::from(
            tr.bit_speed[start..end].to_vec(),
        )));
        let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| Error::Parquet {
            path: target.to_path_buf(),
            message: e.to_string(),
        })?;
        w.write(&batch).map_err(pq)?;
        start = end;
        if start >= n {
            break;
        }
    }
    let file = w.into_inner().map_err(pq)?;
    file.sync_all().map_err(|e| Error::io(tmp, e))?;
    Ok(())
}
