//! Where the batches of a run go: a [`Sink`] takes the schema first, then every chunk
//! (one row group of a sweep, or a lobe diagram's or frontier's one batch) in order.
//! [`ParquetSink`] writes an atomic Parquet file, optionally keeping every chunk as a
//! checkpoint so that an interrupted sweep resumes; [`MemorySink`] keeps the batches,
//! for a Rust program that wants the rows without a file.

use crate::error::{Error, Result};
pub use crate::io::checkpoint::Stored;
use crate::io::{Checkpoints, Metadata, ParquetFile, RowGroups};
use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use std::path::{Path, PathBuf};

/// Receives the output of a run.
pub trait Sink {
    /// The output's schema and file metadata, before any chunk is computed.
    fn open(&mut self, schema: &SchemaRef, metadata: &Metadata) -> Result<()>;

    /// Chunk `index` of an interrupted run of the same plan, if this sink kept it and it
    /// has `rows` rows (as a batch of the opened schema); [`Stored::Missing`] to compute
    /// it, [`Stored::Rejected`] (with the reason) to recompute a damaged or foreign one.
    fn resume(&mut self, index: u64, rows: usize) -> Result<Stored> {
        let _ = (index, rows);
        Ok(Stored::Missing)
    }

    /// Chunk `index`, in order; `reused` when it came from [`Sink::resume`].
    fn write(&mut self, index: u64, batch: &RecordBatch, reused: bool) -> Result<()>;

    /// Every chunk is written.
    fn finish(&mut self) -> Result<()>;
}

/// A Parquet file, written atomically one chunk (row group) at a time; with
/// checkpoints, every computed chunk is also kept beside it until the file is complete.
pub struct ParquetSink {
    target: PathBuf,
    /// The run's hashes (this run's first, then older forms of it) and `resume`.
    checkpoints: Option<(Vec<String>, bool)>,
    /// How this run resumes, stored with its checkpoints for the messages of others.
    note: Option<String>,
    open: Option<OpenFile>,
}

struct OpenFile {
    file: ParquetFile,
    schema: SchemaRef,
    checkpoints: Option<Checkpoints>,
}

impl ParquetSink {
    /// A file at `target`, without checkpoints.
    pub fn new(target: impl Into<PathBuf>) -> Self {
        ParquetSink {
            target: target.into(),
            checkpoints: None,
            note: None,
            open: None,
        }
    }

    /// A file at `target` whose chunks are also kept as checkpoints of the run `hash`
    /// (see `SweepPlan::run_hash`); with `resume`, an interrupted run's checkpoints of
    /// the same hash are reused, and without it, leftovers are an error.
    pub fn with_checkpoints(target: impl Into<PathBuf>, hash: String, resume: bool) -> Self {
        ParquetSink {
            target: target.into(),
            checkpoints: Some((vec![hash], resume)),
            note: None,
            open: None,
        }
    }

    /// Stores `note` (how this run resumes, e.g. its command line) with the
    /// checkpoints, so that a run that finds them can say how to complete them.
    pub fn resumed_by(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }

    /// Also reuses checkpoints whose manifest holds `hash`: an older form of the same
    /// run's hash (see `SweepPlan::legacy_run_hash`).
    pub fn also_accepting(mut self, hash: String) -> Self {
        if let Some((hashes, _)) = self.checkpoints.as_mut() {
            hashes.push(hash);
        }
        self
    }

    /// The file written.
    pub fn target(&self) -> &Path {
        &self.target
    }

    fn opened(&mut self) -> Result<&mut OpenFile> {
        let target = &self.target;
        self.open
            .as_mut()
            .ok_or_else(|| Error::damaged(target, "written to before Sink::open"))
    }
}

impl Sink for ParquetSink {
    fn open(&mut self, schema: &SchemaRef, metadata: &Metadata) -> Result<()> {
        // The file first: if it cannot be started, no checkpoint directory is made.
        let file =
            ParquetFile::create(&self.target, schema.clone(), metadata, RowGroups::PerWrite)?;
        let checkpoints = match &self.checkpoints {
            Some((hashes, resume)) => Some(Checkpoints::open(
                &self.target,
                hashes,
                *resume,
                self.note.as_deref(),
            )?),
            None => None,
        };
        self.open = Some(OpenFile {
            file,
            schema: schema.clone(),
            checkpoints,
        });
        Ok(())
    }

    fn resume(&mut self, index: u64, rows: usize) -> Result<Stored> {
        let o = self.opened()?;
        let Some(c) = o.checkpoints.as_ref() else {
            return Ok(Stored::Missing);
        };
        Ok(match c.load(index, rows) {
            // The checkpoint's own schema has no metadata: give it the file's.
            Stored::Found(b) => {
                match RecordBatch::try_new(o.schema.clone(), b.columns().to_vec()) {
                    Ok(b) => Stored::Found(b),
                    Err(e) => Stored::Rejected(format!("its columns are not this spec's ({e})")),
                }
            }
            other => other,
        })
    }

    fn write(&mut self, index: u64, batch: &RecordBatch, reused: bool) -> Result<()> {
        let o = self.opened()?;
        if let (Some(c), false) = (&o.checkpoints, reused) {
            c.store(index, batch)?;
        }
        o.file.write(batch)
    }

    fn finish(&mut self) -> Result<()> {
        if let Some(o) = self.open.take() {
            o.file.finish()?;
            if let Some(c) = o.checkpoints {
                c.remove()?;
            }
        }
        Ok(())
    }
}

impl Drop for ParquetSink {
    /// An unfinished run keeps its finished chunks (to resume), and nothing else: the
    /// temporary file goes with the [`ParquetFile`], an empty checkpoint directory here.
    fn drop(&mut self) {
        if let Some(c) = self.open.as_ref().and_then(|o| o.checkpoints.as_ref()) {
            c.remove_if_empty();
        }
    }
}

/// Keeps the batches in memory.
#[derive(Debug, Clone, Default)]
pub struct MemorySink {
    schema: Option<SchemaRef>,
    metadata: Metadata,
    batches: Vec<RecordBatch>,
}

impl MemorySink {
    /// An empty sink.
    pub fn new() -> Self {
        MemorySink::default()
    }

    /// The schema given by the run (`None` before it opened the sink).
    pub fn schema(&self) -> Option<&SchemaRef> {
        self.schema.as_ref()
    }

    /// The file metadata the run would have written.
    pub fn metadata(&self) -> &Metadata {
        &self.metadata
    }

    /// The batches, in order (one per chunk).
    pub fn batches(&self) -> &[RecordBatch] {
        &self.batches
    }

    /// The batches, in order.
    pub fn into_batches(self) -> Vec<RecordBatch> {
        self.batches
    }

    /// Total rows.
    pub fn rows(&self) -> usize {
        self.batches.iter().map(RecordBatch::num_rows).sum()
    }
}

impl Sink for MemorySink {
    fn open(&mut self, schema: &SchemaRef, metadata: &Metadata) -> Result<()> {
        self.schema = Some(schema.clone());
        self.metadata = metadata.clone();
        Ok(())
    }

    fn write(&mut self, _index: u64, batch: &RecordBatch, _reused: bool) -> Result<()> {
        self.batches.push(batch.clone());
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}
