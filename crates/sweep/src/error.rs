//! The error type of the sweep crate and its mapping to process exit codes.

use drillsweep_model::ParamError;
use std::path::PathBuf;

/// Exit code for bad input: flags, parameters, specs.
pub const EXIT_USAGE: u8 = 2;
/// Exit code for a failure while running: I/O, a corrupt file.
pub const EXIT_FAILURE: u8 = 1;

/// Everything that can stop a drillsweep command. Numerical failures at a point are
/// not errors: they are values in the result rows.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model parameter is invalid.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A command-line value is malformed (the flag, the value and the rule).
    #[error("{flag} {value:?}: {rule}")]
    Flag {
        /// The flag, e.g. `--set`.
        flag: &'static str,
        /// The value given.
        value: String,
        /// What was expected.
        rule: String,
    },
    /// A sweep spec is invalid (its path, and the field with its rule).
    #[error("{path}: {message}")]
    Spec {
        /// The spec's path, or `<embedded>`.
        path: String,
        /// What is wrong, naming the field (and line and column when known).
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A Parquet file could not be written or read.
    #[error("{}: {message}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 1 for a failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Param(_) | Error::Flag { .. } | Error::Spec { .. } => EXIT_USAGE,
            Error::Io { .. } | Error::Parquet { .. } => EXIT_FAILURE,
        }
    }

    /// Wraps an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias of the sweep crate.
pub type Result<T> = std::result::Result<T, Error>;
