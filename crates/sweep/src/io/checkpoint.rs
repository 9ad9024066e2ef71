//! Checkpoints of a sweep: every finished chunk (one row group) is also stored as its
//! own small file in `.<name>.parts/` beside the output (hidden, so that readers of a
//! directory of outputs skip it), each written atomically. A killed run keeps them, a
//! resumed run reuses them, and a successful run deletes them. The directory's
//! manifest holds the hash of the run (the plan and shard) the chunks belong to, and
//! every chunk file holds it again in its metadata (`drillsweep.run_hash`).
//!
//! Nothing is trusted: a stored chunk is reused only when it reads back whole, with
//! the expected number of rows and its run's hash (the sweep then checks its point ids);
//! any other is reported and recomputed. A directory without a finished chunk holds no
//! work, and a new run simply starts over in it.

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

/// The start of the manifest's second line: how the run that made the chunks resumes.
const NOTE: &str = "resume: ";

/// `drillsweep.run_hash`: the key of a chunk file's metadata that names its run.
pub const RUN_HASH: &str = "drillsweep.run_hash";

/// A stored chunk, as found.
#[derive(Debug, Clone, PartialEq)]
pub enum Stored {
    /// No such chunk: compute it.
    Missing,
    /// The chunk, read back whole with the expected rows and run hash.
    Found(RecordBatch),
    /// A chunk that cannot be reused, and why (it is recomputed and overwritten).
    Rejected(String),
}

/// Finished chunks of a sweep, stored beside its output.
#[derive(Debug)]
pub struct Checkpoints {
    dir: PathBuf,
    /// The hash written into new chunks (this run's).
    hash: String,
    /// Whether the manifest holds an older form of this run's hash, whose chunks carry
    /// no hash of their own.
    legacy: bool,
}

impl Checkpoints {
    /// Opens (or creates) the checkpoints of `output` for a run whose hash is
    /// `hashes[0]`; a manifest holding any of `hashes` (older forms of the same run's
    /// hash) matches. Existing checkpoints are reused only with `resume`, and only if
    /// they are from the same run; otherwise the error says what to do (with the
    /// `note` their run stored: how to resume it), and nothing is deleted. A directory
    /// without a finished chunk is cleared and reused. `note` is stored in a new
    /// manifest after the hash.
    pub fn open(
        output: &Path,
        hashes: &[String],
        resume: bool,
        note: Option<&str>,
    ) -> Result<Self> {
        let dir = parts_dir(output);
        let manifest = dir.join(MANIFEST);
        let hash = hashes.first().cloned().unwrap_or_default();
        if dir.exists() && Self::count(&dir) == 0 {
            // Killed before its first chunk: nothing to keep.
            std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        }
        if dir.exists() {
            let text = std::fs::read_to_string(&manifest).unwrap_or_default();
            let mut lines = text.lines();
            let found = lines.next().unwrap_or_default().trim();
            let stored_note = lines
                .next()
                .and_then(|l| l.strip_prefix(NOTE))
                .map(str::to_string);
            let problem = if !resume {
                Some(CheckpointProblem::Leftover {
                    chunks: Self::count(&dir),
                    resume: stored_note,
                })
            } else if !hashes.iter().any(|h| h == found) {
                Some(CheckpointProblem::OtherRun {
                    found: found.to_string(),
                    hash: hash.clone(),
                    resume: stored_note,
                })
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(Error::Checkpoints { dir, problem });
            }
            let legacy = found != hash;
            return Ok(Checkpoints { dir, hash, legacy });
        }
        super::guard::create_dir(&dir)?;
        let mut f = AtomicFile::create(&manifest)?;
        let mut text = hash.clone();
        if let Some(n) = note {
            text.push_str(&format!("\n{NOTE}{}", n.replace('\n', " ")));
        }
        f.write_all(text.as_bytes())
            .map_err(|e| Error::io(f.tmp(), e))?;
        f.commit()?;
        Ok(Checkpoints {
            dir,
            hash,
            legacy: false,
        })
    }

    /// Number of finished chunk files in `dir` (0 if it cannot be read).
    pub fn count(dir: &Path) -> usize {
        std::fs::read_dir(dir)
            .map(|it| {
                it.filter_map(|e| e.ok())
                    .filter(|e| e.file_name().to_string_lossy().starts_with("chunk-"))
                    .count()
            })
            .unwrap_or(0)
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self, chunk: u64) -> PathBuf {
        self.dir.join(format!("chunk-{chunk:08}.parquet"))
    }

    /// The stored batch of `chunk`, if present, whole (`rows` rows in one row group)
    /// and of this run; a damaged or foreign one is [`Stored::Rejected`].
    pub fn load(&self, chunk: u64, rows: usize) -> Stored {
        let p = self.path(chunk);
        if !p.exists() {
            return Stored::Missing;
        }
        let name = p.display();
        let back = match read_file(&p) {
            Ok(b) => b,
            Err(e) => return Stored::Rejected(format!("{e}")),
        };
        match back.metadata.get(RUN_HASH) {
            Some(h) if h == self.hash => {}
            None if self.legacy => {}
            found => {
                return Stored::Rejected(format!(
                    "{name} is from another run (its {RUN_HASH} is {}, this run's {})",
                    found.unwrap_or("missing"),
                    self.hash
                ))
            }
        }
        if back.rows != rows || back.batches.len() != 1 {
            return Stored::Rejected(format!(
                "{name} holds {} rows in {} row group(s), chunk {chunk} has {rows} in one",
                back.rows,
                back.batches.len()
            ));
        }
        back.batches
            .into_iter()
            .next()
            .map_or(Stored::Missing, Stored::Found)
    }

    /// Stores `batch` as `chunk`, atomically (replacing a rejected one).
    pub fn store(&self, chunk: u64, batch: &RecordBatch) -> Result<()> {
        let mut meta = Metadata::new();
        meta.push(RUN_HASH, self.hash.clone());
        write_file(
            &self.path(chunk),
            batch.schema(),
            &meta,
            std::slice::from_ref(batch),
        )
    }

    /// Deletes the checkpoints (after the final file is in place).
    pub fn remove(self) -> Result<()> {
        std::fs::remove_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))
    }

    /// Deletes the directory if it holds no finished chunk (a run that failed before
    /// its first chunk leaves nothing behind).
    pub fn remove_if_empty(&self) {
        if Self::count(&self.dir) == 0 {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}
