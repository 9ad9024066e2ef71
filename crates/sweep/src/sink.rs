//! Parquet output: atomic files, streamed row groups, metadata, and the checkpoints
//! that let an interrupted sweep resume.
//!
//! A file is written to `.<name>.tmp` beside its target and renamed when complete, so
//! a target path only ever holds a finished file. A sweep also stores every finished
//! chunk (one row group) as its own small file in `.<name>.parts/` beside the output
//! (hidden, so that readers of a directory of outputs skip it), each written
//! atomically in the same way; a killed run keeps them, `--resume` reuses them, and a
//! successful run deletes them. The final file is always assembled from the same
//! batches in the same order, so a resumed run's file is byte-identical to an
//! uninterrupted one's.

use crate::error::{Error, Result};
use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::fs::File;
use std::path::{Path, PathBuf};

/// A Parquet file being written; it appears at its path only on [`AtomicParquet::finish`].
pub struct AtomicParquet {
    tmp: PathBuf,
    target: PathBuf,
    writer: Option<ArrowWriter<File>>,
}

/// The temporary path beside `target`: `dir/.name.tmp`.
pub fn tmp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    target.with_file_name(format!(".{name}.tmp"))
}

fn pq_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl AtomicParquet {
    /// Starts `target` with `schema` and the file-level key-value `metadata`. The
    /// parent directory is created if needed.
    pub fn create(target: &Path, schema: SchemaRef, metadata: &[(String, String)]) -> Result<Self> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let tmp = tmp_path(target);
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        let kv = metadata
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(kv))
            .set_max_row_group_row_count(None)
            .build();
        let writer =
            ArrowWriter::try_new(file, schema, Some(props)).map_err(|e| pq_err(&tmp, e))?;
        Ok(AtomicParquet {
            tmp,
            target: target.to_path_buf(),
            writer: Some(writer),
        })
    }

    /// Writes `batch` as one complete row group.
    pub fn write_row_group(&mut self, batch: &RecordBatch) -> Result<()> {
        let w = self.writer.as_mut().expect("not finished");
        w.write(batch).map_err(|e| pq_err(&self.tmp, e))?;
        w.flush().map_err(|e| pq_err(&self.tmp, e))
    }

    /// Closes the file, syncs it and renames it to its target.
    pub fn finish(mut self) -> Result<()> {
        let w = self.writer.take().expect("not finished");
        let file = w.into_inner().map_err(|e| pq_err(&self.tmp, e))?;
        file.sync_all().map_err(|e| Error::io(&self.tmp, e))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.target).map_err(|e| Error::io(&self.target, e))
    }
}

impl Drop for AtomicParquet {
    fn drop(&mut self) {
        // Unfinished (an error, or a panic): leave no temporary file behind.
        if self.writer.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes one whole file atomically.
pub fn write_file(
    target: &Path,
    schema: SchemaRef,
    metadata: &[(String, String)],
    batches: &[RecordBatch],
) -> Result<()> {
    let mut w = AtomicParquet::create(target, schema, metadata)?;
    for b in batches {
        w.write_row_group(b)?;
    }
    w.finish()
}

/// A Parquet file read back: its batches (one per row group) and file metadata.
pub struct ReadBack {
    /// The row groups, in order.
    pub batches: Vec<RecordBatch>,
    /// The file-level key-value metadata.
    pub metadata: Vec<(String, String)>,
    /// Total rows.
    pub rows: usize,
}

/// The file-level key-value metadata of a Parquet file, without reading its data.
pub fn read_metadata(path: &Path) -> Result<Vec<(String, String)>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| pq_err(path, e))?;
    Ok(kv_of(&b))
}

fn kv_of<T>(b: &parquet::arrow::arrow_reader::ArrowReaderBuilder<T>) -> Vec<(String, String)> {
    b.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|k| k.key != "ARROW:schema")
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// Reads a whole Parquet file (one batch per row group).
pub fn read_file(path: &Path) -> Result<ReadBack> {
    let open = || -> Result<ParquetRecordBatchReaderBuilder<File>> {
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| pq_err(path, e))
    };
    let b = open()?;
    let metadata = kv_of(&b);
    let sizes: Vec<usize> = b
        .metadata()
        .row_groups()
        .iter()
        .map(|g| g.num_rows() as usize)
        .collect();
    let mut batches = Vec::with_capacity(sizes.len());
    let mut rows = 0;
    for (g, &n) in sizes.iter().enumerate() {
        // One batch per row group: the batch size is the group's row count.
        let reader = open()?
            .with_row_groups(vec![g])
            .with_batch_size(n.max(1))
            .build()
            .map_err(|e| pq_err(path, e))?;
        for batch in reader {
            let batch = batch.map_err(|e| pq_err(path, e))?;
            rows += batch.num_rows();
            batches.push(batch);
        }
    }
    Ok(ReadBack {
        batches,
        metadata,
        rows,
    })
}

/// The checkpoint directory of an output: `.<name>.parts` beside it. Hidden, because
/// dataset readers (pyarrow.dataset, DuckDB globs) skip dot-files.
pub fn parts_dir(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    output.with_file_name(format!(".{name}.parts"))
}

/// Finished chunks of a sweep, stored beside its output.
pub struct Checkpoints {
    dir: PathBuf,
}

const MANIFEST: &str = "manifest.txt";

impl Checkpoints {
    /// Opens (or creates) the checkpoints of `output` for a sweep whose spec hashes to
    /// `hash`. Existing checkpoints are reused only with `resume`, and only if they are
    /// from the same spec; otherwise the error says what to do, and nothing is deleted.
    pub fn open(output: &Path, hash: &str, resume: bool) -> Result<Self> {
        let dir = parts_dir(output);
        let manifest = dir.join(MANIFEST);
        if dir.exists() {
            let found = std::fs::read_to_string(&manifest).unwrap_or_default();
            let n = Self::count(&dir);
            if !resume {
                return Err(Error::Flag {
                    flag: "--resume",
                    value: dir.display().to_string(),
                    rule: format!(
                        "an interrupted run left {n} finished chunk(s) there: pass --resume to complete it, or delete the directory to start over"
                    ),
                });
            }
            if found.trim() != hash {
                return Err(Error::Flag {
                    flag: "--resume",
                    value: dir.display().to_string(),
                    rule: format!(
                        "the finished chunks there are from another spec or shard (hash {}, this run {hash}): delete the directory to start over",
                        found.trim()
                    ),
                });
            }
        } else {
            std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
            let tmp = dir.join(".manifest.tmp");
            std::fs::write(&tmp, hash).map_err(|e| Error::io(&tmp, e))?;
            std::fs::rename(&tmp, &manifest).map_err(|e| Error::io(&manifest, e))?;
        }
        Ok(Checkpoints { dir })
    }

    fn count(dir: &Path) -> usize {
        std::fs::read_dir(dir)
            .map(|it| {
                it.filter_map(|e| e.ok())
                    .filter(|e| e.file_name().to_string_lossy().starts_with("chunk-"))
                    .count()
            })
            .unwrap_or(0)
    }

    fn path(&self, chunk: u64) -> PathBuf {
        self.dir.join(format!("chunk-{chunk:08}.parquet"))
    }

    /// The stored batch of `chunk`, if present and whole (`rows` rows); a damaged one
    /// is ignored (and recomputed).
    pub fn load(&self, chunk: u64, rows: usize) -> Option<RecordBatch> {
        let p = self.path(chunk);
        if !p.exists() {
            return None;
        }
        let back = read_file(&p).ok()?;
        (back.rows == rows && back.batches.len() == 1)
            .then(|| back.batches.into_iter().next())
            .flatten()
    }

    /// Stores `batch` as `chunk`, atomically.
    pub fn store(&self, chunk: u64, batch: &RecordBatch) -> Result<()> {
        write_file(
            &self.path(chunk),
            batch.schema(),
            &[],
            std::slice::from_ref(batch),
        )
    }

    /// Deletes the checkpoints (after the final file is in place).
    pub fn remove(self) -> Result<()> {
        std::fs::remove_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))
    }
}

/// FNV-1a 64-bit hash, as 16 hex digits: a stable fingerprint of a spec's text.
pub fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}
