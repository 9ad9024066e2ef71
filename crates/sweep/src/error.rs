//! The error type of the sweep crate. Every variant says which setting, spec or file is
//! wrong, with its source; none knows about flags or exit codes (the `drillsweep`
//! binary words a setting as its flag). Numerical failures at a point are not errors:
//! they are values in the result rows.

use crate::settings::InvalidSetting;
use crate::spec::SpecError;
use drillsweep_model::ParamError;
use std::path::PathBuf;

/// Everything that can stop a sweep-crate operation.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model parameter is invalid.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A branch of orbits refused its start (a Hopf point whose parameters the
    /// criticality analysis refuses).
    #[error(transparent)]
    Orbit(#[from] drillsweep_model::orbit::OrbitError),
    /// A setting's value breaks its rule.
    #[error(transparent)]
    Setting(#[from] InvalidSetting),
    /// A sweep spec is invalid (its path, and the field with its rule).
    #[error("{path}: {source}")]
    Spec {
        /// The spec's path, or `<embedded ...>`.
        path: String,
        /// What is wrong, naming the field (and line and column when known).
        source: SpecError,
    },
    /// An interrupted run's checkpoints are in the way of this run.
    #[error("{}: {problem}", dir.display())]
    Checkpoints {
        /// The checkpoint directory (`.<name>.parts`).
        dir: PathBuf,
        /// Why they cannot be used.
        problem: CheckpointProblem,
    },
    /// A directory of shard files cannot be merged: what is missing, duplicate or
    /// foreign.
    #[error("{}: {problem}", dir.display())]
    Shards {
        /// The directory.
        dir: PathBuf,
        /// What is wrong with its files, in words.
        problem: String,
    },
    /// An input file named by the user cannot be opened (missing, a directory, not
    /// readable): the input's fault, unlike a failure while reading or writing.
    #[error("{}: {source}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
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
    /// An output path that cannot be written (checked before any work).
    #[error("{}: {problem}", path.display())]
    Target {
        /// The output path.
        path: PathBuf,
        /// Why it cannot be written.
        problem: crate::io::target::TargetProblem,
    },
    /// No point of a grid has valid parameters: every row would be `invalid_params`.
    #[error("none of the {points} grid points has valid parameters, so there is nothing to compute; {first}: {source}")]
    NoValidPoint {
        /// Points in the grid.
        points: u64,
        /// The first point, with its axis values.
        first: String,
        /// Why its parameters are refused.
        source: ParamError,
    },
    /// An existing file that this output may not replace (see [`crate::io::kind`]).
    #[error("{}: {problem}", path.display())]
    Replace {
        /// The existing file.
        path: PathBuf,
        /// What it holds.
        problem: crate::io::kind::ReplaceProblem,
    },
    /// Another process is writing the same output.
    #[error("{}: another run is writing this output: {holder} holds the lock {}; wait for it to finish (a lock is released when its process ends)", output.display(), lock.display())]
    Locked {
        /// The output.
        output: PathBuf,
        /// Its lock file (`.<name>.lock`).
        lock: PathBuf,
        /// Who holds it: `process PID on HOST since TIME`.
        holder: String,
    },
    /// Two result files cannot be compared (different grids, columns or row counts).
    #[error("cannot compare {} with {}: {problem}", a.display(), b.display())]
    Compare {
        /// The first file.
        a: PathBuf,
        /// The second file.
        b: PathBuf,
        /// Why not, in words.
        problem: String,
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

/// Why an interrupted run's checkpoints cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckpointProblem {
    /// They are there, and this run was not asked to resume.
    #[error("an interrupted run left {chunks} finished chunk(s) there: {}", match resume {
        Some(cmd) => format!("resume it with `{cmd}`, or delete the directory to start over"),
        None => "resume it, or delete the directory to start over".into(),
    })]
    Leftover {
        /// Finished chunks found.
        chunks: usize,
        /// How their run resumes, as it stored it.
        resume: Option<String>,
    },
    /// They are from another spec, overrides or shard.
    #[error(
        "the finished chunks there are from another spec, rig, --set or shard (their hash {}, this run's {hash}): {}",
        if found.is_empty() { "missing" } else { found.as_str() },
        match resume {
            Some(cmd) => format!("they resume with `{cmd}`; or delete the directory to start over"),
            None => "delete the directory to start over".into(),
        }
    )]
    OtherRun {
        /// The hash in their manifest.
        found: String,
        /// This run's hash.
        hash: String,
        /// How their run resumes, as it stored it.
        resume: Option<String>,
    },
}

impl Error {
    /// Wraps an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An input file that cannot be opened, with its path.
    pub fn input(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Input {
            path: path.into(),
            source,
        }
    }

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

    /// Whether the input is at fault (a parameter, setting, spec, or files that do not
    /// belong together) rather than the environment or a damaged file.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::Param(_)
                | Error::Orbit(_)
                | Error::Setting(_)
                | Error::Spec { .. }
                | Error::Checkpoints { .. }
                | Error::Shards { .. }
                | Error::Target { .. }
                | Error::Replace { .. }
                | Error::NoValidPoint { .. }
                | Error::Locked { .. }
                | Error::Compare { .. }
        )
    }
}

/// Result alias of the sweep crate.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_checkpoint_hash_is_said_in_words() {
        let p = CheckpointProblem::OtherRun {
            found: String::new(),
            hash: "abc".into(),
            resume: None,
        };
        let text = p.to_string();
        assert!(
            text.contains("(their hash missing, this run's abc)"),
            "{text}"
        );
    }
}
