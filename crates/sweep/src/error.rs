//! The error type of the sweep crate and its mapping to process exit codes.

use crate::spec::SpecError;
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
    /// A setting's value breaks its rule.
    #[error("{} {:?}: {}", crate::cli::flag_of(.0.setting), .0.value, .0.message)]
    Setting(#[from] crate::settings::InvalidSetting),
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
    #[error("{path}: {source}")]
    Spec {
        /// The spec's path, or `<embedded ...>`.
        path: String,
        /// What is wrong, naming the field (and line and column when known).
        source: SpecError,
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
    #[error("{}: {source}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: parquet::errors::ParquetError,
    },
    /// Arrow data read from or written to a file is not what was expected.
    #[error("{}: {source}", path.display())]
    Arrow {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: arrow_schema::ArrowError,
    },
    /// A file holds something it should not: what, in words.
    #[error("{}: {problem}", path.display())]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 1 for a failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Param(_) | Error::Setting(_) | Error::Flag { .. } | Error::Spec { .. } => {
                EXIT_USAGE
            }
            Error::Io { .. }
            | Error::Parquet { .. }
            | Error::Arrow { .. }
            | Error::Damaged { .. } => EXIT_FAILURE,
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

impl Error {
    /// Wraps a Parquet error with its path.
    pub fn parquet(path: impl Into<PathBuf>, source: parquet::errors::ParquetError) -> Self {
        Error::Parquet {
            path: path.into(),
            source,
        }
    }

    /// Wraps an Arrow error with its path.
    pub fn arrow(path: impl Into<PathBuf>, source: arrow_schema::ArrowError) -> Self {
        Error::Arrow {
            path: path.into(),
            source,
        }
    }

    /// An invalid spec, named by `path`.
    pub fn spec(path: impl std::fmt::Display, source: SpecError) -> Self {
        Error::Spec {
            path: path.to_string(),
            source,
        }
    }

    /// A damaged or unexpected file.
    pub fn damaged(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        Error::Damaged {
            path: path.into(),
            problem: problem.into(),
        }
    }
}

/// Result alias of the sweep crate.
pub type Result<T> = std::result::Result<T, Error>;
