//! The I/O toolkit: the one check of an output path ([`target::check`], made before any
//! work), the advisory lock of an output ([`lock::OutputLock`]), the one atomic writer,
//! Parquet files, the one output-metadata type, the checkpoints of a sweep, and
//! trajectory files. Every file drillsweep writes goes through [`atomic::AtomicFile`],
//! so a target path only ever holds a finished file.

pub mod atomic;
pub mod checkpoint;
pub mod guard;
pub mod kind;
pub mod lock;
pub mod metadata;
pub mod parquet;
pub mod target;
pub mod trajectory;

pub use atomic::{tmp_path, write_atomic, AtomicFile};
pub use checkpoint::{parts_dir, Checkpoints};
pub use kind::{check_replace, OutputKind, Owner};
pub use lock::{lock_path, OutputLock};
pub use metadata::{fingerprint, Metadata};
pub use parquet::{read_file, read_metadata, write_file, ParquetFile, ReadBack, RowGroups};
pub use target::check as check_target;
pub use trajectory::{write_trajectory, PerturbationRecord, TrajectoryRun, TrajectoryWriter};
