//! The binary's errors: the libraries' errors worded for the command line (a setting
//! as its flag), the errors of the flags themselves, and the exit codes.

use crate::cli::{flag_of, plot_flag};
use drillsweep_model::ParamError;
use drillsweep_sweep::error::CheckpointProblem;
use std::fmt;

/// Exit code for bad input: flags, parameters, specs, files that do not belong together.
pub const EXIT_USAGE: u8 = 2;
/// Exit code for a failure while running: I/O, a damaged file.
pub const EXIT_FAILURE: u8 = 1;

/// Everything that can stop a command.
#[derive(Debug)]
pub enum CliError {
    /// From the sweep library.
    Sweep(drillsweep_sweep::Error),
    /// From the plot library.
    Plot(drillsweep_plot::Error),
    /// Writing the command's output to stdout failed (a closed pipe among others).
    Stdout(std::io::Error),
    /// `drillsweep compare`: the files differ (the table is on stdout).
    Differ {
        /// Columns that changed.
        columns: usize,
    },
    /// A flag's value is malformed: the flag, the value and the rule.
    Flag {
        /// The flag, e.g. `--set`.
        flag: &'static str,
        /// The value given.
        value: String,
        /// What was expected.
        rule: String,
    },
}

impl CliError {
    /// A malformed flag value.
    pub fn flag(flag: &'static str, value: impl ToString, rule: impl Into<String>) -> Self {
        CliError::Flag {
            flag,
            value: value.to_string(),
            rule: rule.into(),
        }
    }

    /// Whether stdout's reader went away (`drillsweep ... | head -1`): the user has
    /// what they wanted, so this is a success.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, CliError::Stdout(e) if e.kind() == std::io::ErrorKind::BrokenPipe)
    }

    /// The process exit code: 2 for bad input, 1 for a failure.
    pub fn exit_code(&self) -> u8 {
        let bad_input = match self {
            CliError::Sweep(e) | CliError::Plot(drillsweep_plot::Error::Sweep(e)) => {
                sweep_is_bad_input(e)
            }
            CliError::Plot(e) => e.is_bad_input(),
            CliError::Flag { .. } => true,
            CliError::Stdout(_) | CliError::Differ { .. } => false,
        };
        if bad_input {
            EXIT_USAGE
        } else {
            EXIT_FAILURE
        }
    }
}

/// Whether a sweep-library error is the input's fault (exit 2) or the environment's
/// (exit 1). Every variant is listed, so that a new one is decided here.
///
/// A file that reads but holds what the command cannot take (a column of another
/// type, a non-finite coordinate, a shard whose metadata another tool rewrote: the
/// sweep crate's `Damaged`) is input the user chose, so it is bad input; a file that
/// cannot be read or written (I/O, Parquet, Arrow errors) is a failure.
fn sweep_is_bad_input(e: &drillsweep_sweep::Error) -> bool {
    use drillsweep_sweep::Error as E;
    match e {
        E::Param(_)
        | E::Orbit(_)
        | E::Setting(_)
        | E::Spec { .. }
        | E::Checkpoints { .. }
        | E::Shards { .. }
        | E::Target { .. }
        | E::Replace { .. }
        | E::NoValidPoint { .. }
        | E::Locked { .. }
        | E::Compare { .. }
        | E::Input { .. }
        | E::Damaged { .. } => true,
        E::Io { .. } | E::Parquet { .. } | E::Arrow { .. } => false,
    }
}

impl From<drillsweep_sweep::Error> for CliError {
    fn from(e: drillsweep_sweep::Error) -> Self {
        CliError::Sweep(e)
    }
}

impl From<drillsweep_plot::Error> for CliError {
    fn from(e: drillsweep_plot::Error) -> Self {
        CliError::Plot(e)
    }
}

impl From<ParamError> for CliError {
    fn from(e: ParamError) -> Self {
        CliError::Sweep(e.into())
    }
}

impl From<drillsweep_sweep::settings::InvalidSetting> for CliError {
    fn from(e: drillsweep_sweep::settings::InvalidSetting) -> Self {
        CliError::Sweep(e.into())
    }
}

/// A sweep-library error in the words of the command line.
fn sweep_message(e: &drillsweep_sweep::Error, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    use drillsweep_sweep::Error as E;
    match e {
        E::Setting(s) => write!(f, "{} {:?}: {}", flag_of(s.setting), s.value, s.rule),
        E::Checkpoints { dir, problem } => {
            let dir = dir.display().to_string();
            match problem {
                CheckpointProblem::Leftover {
                    chunks,
                    resume: Some(cmd),
                } => write!(
                    f,
                    "--resume {dir:?}: an interrupted run left {chunks} finished chunk(s) there: complete it with `{cmd}`, or delete the directory to start over"
                ),
                CheckpointProblem::Leftover {
                    chunks,
                    resume: None,
                } => write!(
                    f,
                    "--resume {dir:?}: an interrupted run left {chunks} finished chunk(s) there: pass --resume to complete it, or delete the directory to start over"
                ),
                other => write!(f, "--resume {dir:?}: {other}"),
            }
        }
        E::Shards { dir, problem } => write!(f, "DIR {:?}: {problem}", dir.display().to_string()),
        other => write!(f, "{other}"),
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Sweep(e) | CliError::Plot(drillsweep_plot::Error::Sweep(e)) => {
                sweep_message(e, f)
            }
            CliError::Plot(drillsweep_plot::Error::Option {
                option,
                value,
                rule,
            }) if value.is_empty() => write!(f, "{}: {rule}", plot_flag(*option)),
            CliError::Plot(drillsweep_plot::Error::Option {
                option,
                value,
                rule,
            }) => write!(f, "{} {value:?}: {rule}", plot_flag(*option)),
            CliError::Plot(e) => write!(f, "{e}"),
            CliError::Stdout(e) => write!(f, "<stdout>: {e}"),
            CliError::Flag { flag, value, rule } => write!(f, "{flag} {value:?}: {rule}"),
            CliError::Differ { columns } => {
                write!(f, "the files differ in {columns} column(s) (see the table)")
            }
        }
    }
}

impl std::error::Error for CliError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CliError::Sweep(e) => Some(e),
            CliError::Plot(e) => Some(e),
            CliError::Stdout(e) => Some(e),
            CliError::Flag { .. } | CliError::Differ { .. } => None,
        }
    }
}

/// Result alias of the binary.
pub type Result<T> = std::result::Result<T, CliError>;

#[cfg(test)]
mod tests {
    use super::*;
    use drillsweep_sweep::settings::{InvalidSetting, Setting};

    #[test]
    fn settings_are_worded_as_their_flags() {
        let e: CliError = InvalidSetting::new(Setting::Threads, 0, "must be >= 1").into();
        assert_eq!(e.to_string(), "--threads \"0\": must be >= 1");
        assert_eq!(e.exit_code(), EXIT_USAGE);
        let e = CliError::Sweep(drillsweep_sweep::Error::Checkpoints {
            dir: ".x.parquet.parts".into(),
            problem: CheckpointProblem::Leftover {
                chunks: 3,
                resume: None,
            },
        });
        assert!(e
            .to_string()
            .starts_with("--resume \".x.parquet.parts\": an interrupted run left 3"));
        assert!(e.to_string().contains("pass --resume"));
        let e = CliError::Sweep(drillsweep_sweep::Error::io(
            "x",
            std::io::Error::other("gone"),
        ));
        assert_eq!(e.exit_code(), EXIT_FAILURE);
    }

    #[test]
    fn a_file_the_command_cannot_take_is_bad_input() {
        let e = CliError::Sweep(drillsweep_sweep::Error::damaged(
            "part-0-of-2.parquet",
            "its metadata (order) differs from the run's: not a shard of this run",
        ));
        assert_eq!(e.exit_code(), EXIT_USAGE);
        let e = CliError::Plot(drillsweep_plot::Error::Sweep(
            drillsweep_sweep::Error::damaged("m.parquet", "column `w0`: must be Float64"),
        ));
        assert_eq!(e.exit_code(), EXIT_USAGE);
    }
}
