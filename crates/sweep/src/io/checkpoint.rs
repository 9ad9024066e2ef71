//! Checkpoints of a sweep: every finished chunk (one row group) is also stored as its
//! own small file in `.<name>.parts/` beside the output (hidden, so that readers of a
//! directory of outputs skip it), each written atomically. A killed run keeps them, a
//! resumed run reuses them, and a successful run deletes them. The directory's
//! manifest holds the hash of the run (spec and shard) the chunks belong to.

use super::atomic::AtomicFile;
use super::metadata::Metadata;
use super::parquet::{read_file, write_file};
use crate::error::{CheckpointProblem, Error, Result};
use arrow_array::RecordBatch;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint directory of an output: `.<name>.parts` beside it. Hidden, because
/// dataset readers (pyarrow.dataset, DuckDB globs) skip dot-files.
pub fn parts_dir(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    output.with_file_name(format!(".{name}.parts"))
}

/// The name of the file in a checkpoint directory that identifies its run.
const MANIFEST: &str = "manifest.txt";

/// Finished chunks of a sweep, stored beside its output.
#[derive(Debug)]
pub struct Checkpoints {
    dir: PathBuf,
}

impl Checkpoints {
    /// Opens (or creates) the checkpoints of `output` for a run whose key hashes to
    /// `hash`. Existing checkpoints are reused only with `resume`, and only if they are
    /// from the same run; otherwise the error says what to do, and nothing is deleted.
    pub fn open(output: &Path, hash: &str, resume: bool) -> Result<Self> {
        let dir = parts_dir(output);
        let manifest = dir.join(MANIFEST);
        if dir.exists() {
            let found = std::fs::read_to_string(&manifest).unwrap_or_default();
            let n = Self::count(&dir);
            let problem = if !resume {
                Some(CheckpointProblem::Leftover { chunks: n })
            } else if found.trim() != hash {
                Some(CheckpointProblem::OtherRun {
                    found: found.trim().to_string(),
                    hash: hash.to_string(),
                })
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(Error::Checkpoints { dir, problem });
            }
        } else {
            std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
            let mut f = AtomicFile::create(&manifest)?;
            f.write_all(hash.as_bytes())
                .map_err(|e| Error::io(f.tmp(), e))?;
            f.commit()?;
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
            &Metadata::new(),
            std::slice::from_ref(batch),
        )
    }

    /// Deletes the checkpoints (after the final file is in place).
    pub fn remove(self) -> Result<()> {
        std::fs::remove_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))
    }
}
