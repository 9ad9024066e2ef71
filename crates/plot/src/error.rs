//! The error type of the plot crate: a chart option that is wrong (named as the option,
//! the binary words it as its flag), a file the sweep crate cannot read or write, or a
//! drawing that fails.

use std::path::PathBuf;

/// An option of [`crate::PlotOptions`], as named in an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlotOption {
    /// The file to chart.
    Input,
    /// The chart's path.
    Output,
    /// The kind of chart.
    Kind,
    /// The lobes file drawn on a stability map.
    Boundary,
    /// The frontier file drawn on a first-event map.
    Frontier,
    /// The N to map.
    Modes,
    /// The chart's width (px).
    Width,
    /// The chart's height (px).
    Height,
    /// The x axis of a map (a parameter).
    X,
    /// The y axis of a map (a parameter).
    Y,
    /// The value of another swept axis (`NAME=VALUE`).
    Where,
    /// The orbits file whose bistable ranges are drawn on a stability map.
    Orbits,
}

impl PlotOption {
    /// Its name (the field of [`crate::PlotOptions`]).
    pub fn name(self) -> &'static str {
        match self {
            PlotOption::Input => "input",
            PlotOption::Output => "output",
            PlotOption::Kind => "kind",
            PlotOption::Boundary => "boundary",
            PlotOption::Frontier => "frontier",
            PlotOption::Modes => "modes",
            PlotOption::Width => "width",
            PlotOption::Height => "height",
            PlotOption::X => "x",
            PlotOption::Y => "y",
            PlotOption::Where => "where",
            PlotOption::Orbits => "orbits",
        }
    }
}

impl std::fmt::Display for PlotOption {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that can stop a chart.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An option does not fit the file or its rule: the option, the value and the rule.
    #[error("{option} {value:?}: {rule}")]
    Option {
        /// The option.
        option: PlotOption,
        /// The value given.
        value: String,
        /// What was expected.
        rule: String,
    },
    /// Reading a file or writing the chart failed, or a file's data does not fit.
    #[error(transparent)]
    Sweep(#[from] drillsweep_sweep::Error),
    /// plotters or the PNG encoder failed.
    #[error("{}: drawing the chart: {message}", path.display())]
    Draw {
        /// The chart.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

impl Error {
    /// Whether the input is at fault (an option, a file of the wrong kind) rather
    /// than the environment or a damaged file.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::Option { .. } => true,
            Error::Sweep(e) => e.is_bad_input(),
            Error::Draw { .. } => false,
        }
    }
}

/// Result alias of the plot crate.
pub type Result<T> = std::result::Result<T, Error>;
