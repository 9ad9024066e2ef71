//! Parquet files: written atomically (through [`AtomicFile`]) one row group at a time,
//! and read back whole or by their metadata alone.

use super::atomic::AtomicFile;
use super::metadata::Metadata;
use crate::error::{Error, Result};
use arrow_array::RecordBatch;
use arrow_schema::Schema;
use arrow_schema::SchemaRef;
use parquet::arrow::arrow_reader::{ArrowReaderBuilder, ParquetRecordBatchReaderBuilder};
use parquet::arrow::arrow_writer::ArrowWriterOptions;
use parquet::arrow::{encode_arrow_schema, ArrowWriter, ARROW_SCHEMA_META_KEY};
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::fs::File;
use std::path::{Path, PathBuf};

/// How a file's rows are split into row groups.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowGroups {
    /// Each [`ParquetFile::write`] is one complete row group (sweeps, lobes,
    /// frontiers: the row groups are the run's chunks, which resume and merge rely on).
    PerWrite,
    /// The writer's default split (up to 1024 * 1024 rows per group): trajectories.
    Default,
}

/// A Parquet file being written (Snappy-compressed, with file-level key-value
/// metadata); it appears at its path only on [`ParquetFile::finish`].
///
/// Every key-value pair is in both places readers look: the Parquet footer, and the
/// metadata of the Arrow schema stored in it (`ARROW:schema`, which is what
/// `pyarrow.parquet.read_table(...).schema.metadata` shows). The stored schema is
/// encoded at [`ParquetFile::finish`], so that it holds what is known only then.
pub struct ParquetFile {
    writer: ArrowWriter<AtomicFile>,
    tmp: PathBuf,
    rows: RowGroups,
    schema: SchemaRef,
    metadata: Metadata,
}

impl ParquetFile {
    /// Starts `target` (creating its directory if needed) for batches of `schema`, with
    /// `metadata` in the file footer.
    pub fn create(
        target: &Path,
        schema: SchemaRef,
        metadata: &Metadata,
        rows: RowGroups,
    ) -> Result<Self> {
        let file = AtomicFile::create(target)?;
        let tmp = file.tmp().to_path_buf();
        let kv = metadata
            .entries()
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let mut props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(kv));
        if rows == RowGroups::PerWrite {
            props = props.set_max_row_group_row_count(None);
        }
        let options = ArrowWriterOptions::new()
            .with_properties(props.build())
            .with_skip_arrow_metadata(true);
        let writer = ArrowWriter::try_new_with_options(file, schema.clone(), options)
            .map_err(|e| Error::parquet(&tmp, e))?;
        Ok(ParquetFile {
            writer,
            tmp,
            rows,
            schema,
            metadata: metadata.clone(),
        })
    }

    /// Writes `batch` (one complete row group with [`RowGroups::PerWrite`]).
    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        self.writer
            .write(batch)
            .map_err(|e| Error::parquet(&self.tmp, e))?;
        if self.rows == RowGroups::PerWrite {
            self.writer
                .flush()
                .map_err(|e| Error::parquet(&self.tmp, e))?;
        }
        Ok(())
    }

    /// Adds `metadata` to the file footer (after the entries given at creation): for
    /// what is known only when the rows are written.
    pub fn append_metadata(&mut self, metadata: &Metadata) {
        for (k, v) in metadata.entries() {
            self.writer
                .append_key_value_metadata(KeyValue::new(k.clone(), v.clone()));
            self.metadata.push(k.clone(), v.clone());
        }
    }

    /// Closes the file (with the Arrow schema and all the metadata), syncs it and
    /// renames it to its target.
    pub fn finish(mut self) -> Result<()> {
        let schema =
            Schema::new_with_metadata(self.schema.fields().clone(), self.metadata.to_map());
        self.writer.append_key_value_metadata(KeyValue::new(
            ARROW_SCHEMA_META_KEY.to_string(),
            encode_arrow_schema(&schema),
        ));
        let file = self
            .writer
            .into_inner()
            .map_err(|e| Error::parquet(&self.tmp, e))?;
        file.commit()
    }
}

/// Writes one whole file atomically, one row group per batch.
pub fn write_file(
    target: &Path,
    schema: SchemaRef,
    metadata: &Metadata,
    batches: &[RecordBatch],
) -> Result<()> {
    let mut w = ParquetFile::create(target, schema, metadata, RowGroups::PerWrite)?;
    for b in batches {
        w.write(b)?;
    }
    w.finish()
}

/// A Parquet file read back: its batches (one per row group) and file metadata.
#[derive(Debug, Clone)]
pub struct ReadBack {
    /// The file's Arrow schema (also when it has no rows).
    pub schema: SchemaRef,
    /// The row groups, in order.
    pub batches: Vec<RecordBatch>,
    /// The file-level key-value metadata.
    pub metadata: Metadata,
    /// Total rows.
    pub rows: usize,
}

fn builder(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    let file = File::open(path).map_err(|e| Error::input(path, e))?;
    ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| Error::parquet(path, e))
}

/// The file-level key-value metadata of a reader (without Arrow's own schema entry).
pub fn metadata_of<T>(b: &ArrowReaderBuilder<T>) -> Metadata {
    let kv = b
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
    Metadata::from_entries(kv)
}

/// The file-level key-value metadata of a Parquet file, without reading its data.
pub fn read_metadata(path: &Path) -> Result<Metadata> {
    Ok(metadata_of(&builder(path)?))
}

/// The file-level key-value metadata and the column names of a Parquet file, without
/// reading its data.
pub fn read_metadata_and_columns(path: &Path) -> Result<(Metadata, Vec<String>)> {
    let b = builder(path)?;
    let columns = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    Ok((metadata_of(&b), columns))
}

/// Opens a Parquet file for reading, with its file-level metadata.
pub fn open(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    builder(path)
}

/// Reads a whole Parquet file (one batch per row group).
pub fn read_file(path: &Path) -> Result<ReadBack> {
    let b = builder(path)?;
    let metadata = metadata_of(&b);
    let schema = b.schema().clone();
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
        let reader = builder(path)?
            .with_row_groups(vec![g])
            .with_batch_size(n.max(1))
            .build()
            .map_err(|e| Error::parquet(path, e))?;
        for batch in reader {
            let batch = batch.map_err(|e| Error::arrow(path, e))?;
            rows += batch.num_rows();
            batches.push(batch);
        }
    }
    Ok(ReadBack {
        schema,
        batches,
        metadata,
        rows,
    })
}
