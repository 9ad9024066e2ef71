//! drillsweep's sweep machinery and commands: the CLI definitions, single-point
//! reports, and (later modules) specs, grids, parallel runs and Parquet output.
//!
//! The binary (`src/main.rs` of the root package) only parses, calls
//! [`commands::run`] and maps [`error::Error`] to an exit code.

pub mod cli;
pub mod commands;
pub mod error;
pub mod exec;
pub mod frontier;
pub mod grid;
pub mod io;
pub mod lobes;
pub mod merge;
pub mod observer;
pub mod plan;
pub mod plot;
pub mod point;
pub mod progress;
pub mod report;
pub mod row;
pub mod settings;
pub mod shard;
pub mod sink;
pub mod slurm;
pub mod spec;
pub mod sweep;

pub use error::{Error, Result};
