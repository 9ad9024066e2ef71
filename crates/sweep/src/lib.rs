//! drillsweep's sweep machinery and commands: the CLI definitions, single-point
//! reports, and (later modules) specs, grids, parallel runs and Parquet output.
//!
//! The binary (`src/main.rs` of the root package) only parses, calls
//! [`commands::run`] and maps [`error::Error`] to an exit code.

pub mod cli;
pub mod commands;
pub mod error;
pub mod report;

pub use error::{Error, Result};
