//! Where the batches of a run go: a [`Sink`] takes the schema first, then every chunk
//! (one row group of a sweep, or a lobe diagram's or frontier's one batch) in order.
//! [`ParquetSink`] writes an atomic Parquet file, optionally keeping every chunk as a
//! checkpoint so that an interrupted sweep resumes; [`MemorySink`] keeps the batches,
//! for a Rust program that wants the rows without a file.

use crate::error::{Error, Result};
use crate::io::{Checkpoints, Metadata, ParquetFile, RowGroups};
use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use std::path::{Path, PathBuf};

/// Receives the output of a run.
pub trait Sink {
    /// The output's schema and file metadata, before any chunk is computed.
    fn open(&mut self, schema: &SchemaRef, metadata: &Metadata) -> Result<()>;

    /// Chunk `index` of an interrupted run of the same spec, if this sink kept it and it
    /// has `rows` rows (as a batch of the opened schema); `None` to compute it.
    fn resume(&mut self, index: u64, rows: usize) -> Result<Option<RecordBatch>> {
        let _ = (index, rows);
        Ok(None)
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
    checkpoints: Option<(String, bool)>,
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
            open: None,
        }
    }

    /// A file at `target` whose chunks are also kept as checkpoints of the run `hash`
    /// (see `SweepPlan::run_hash`); with `resume`, an interrupted run's checkpoints of
    /// the same hash are reused, and without it, leftovers are an error.
    pub fn with_checkpoints(target: impl Into<PathBuf>, hash: String, resume: bool) -> Self {
        ParquetSink {
            checkpoints: Some((hash, resume)),
            ..ParquetSink::new(target)
        }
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
        let checkpoints = match &self.checkpoints {
            Some((hash, resume)) => Some(Checkpoints::open(&self.target, hash, *resume)?),
            None => None,
        };
        let file =
            ParquetFile::create(&self.target, schema.clone(), metadata, RowGroups::PerWrite)?;
        self.open = Some(OpenFile {
            file,
            schema: schema.clone(),
            checkpoints,
        });
        Ok(())
    }

    fn resume(&mut self, index: u64, rows: usize) -> Result<Option<RecordBatch>> {
        let target = self.target.clone();
        let o = self.opened()?;
        let Some(b) = o.checkpoints.as_ref().and_then(|c| c.load(index, rows)) else {
            return Ok(None);
        };
        // The checkpoint's own schema has no metadata: give it the file's.
        RecordBatch::try_new(o.schema.clone(), b.columns().to_vec())
            .map(Some)
            .map_err(|e| {
                Error::damaged(
                    &target,
                    format!("checkpoint {index} does not match this spec's columns: {e}"),
                )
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
