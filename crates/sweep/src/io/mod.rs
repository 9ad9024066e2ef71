//! The I/O toolkit: the one atomic writer, Parquet files, the one output-metadata type,
//! the checkpoints of a sweep, and trajectory files. Every file drillsweep writes goes
//! through [`atomic::AtomicFile`], so a target path only ever holds a finished file.

pub mod atomic;
pub mod checkpoint;
pub mod metadata;
pub mod parquet;
pub mod trajectory;

pub use atomic::{tmp_path, write_atomic, AtomicFile};
pub use checkpoint::{parts_dir, Checkpoints};
pub use metadata::{fingerprint, Metadata};
pub use parquet::{read_file, read_metadata, write_file, ParquetFile, ReadBack, RowGroups};
pub use trajectory::{write_trajectory, PerturbationRecord, TrajectoryRun};
