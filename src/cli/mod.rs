//! The `drillsweep` command line: the clap definitions, and where the flags meet the
//! libraries: every flag's value becomes a library setting here ([`point::PointArgs::resolve`],
//! [`StabilityArgs::input`], [`SimulateArgs::input`], [`PlotArgs::options`]), and
//! every library setting has its flag here ([`flag_of`], [`plot_flag`]). The defaults
//! shown by `--help` are the libraries' own. The commands live in [`crate::commands`].

mod point;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use drillsweep_plot::{ColourScale, Kind, PlotOption, PlotOptions, DEFAULT_HEIGHT, DEFAULT_WIDTH};
use drillsweep_sweep::settings::Setting;
pub use point::{SimulateArgs, StabilityArgs, StudyArgs};
use std::path::PathBuf;

/// drillsweep: bifurcation and parameter-sweep engine for drill-string vibrations.
#[derive(Debug, Parser)]
#[command(
    name = "drillsweep",
    version,
    about = "drillsweep: bifurcation and parameter-sweep engine for drill-string vibrations",
    long_about = None
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Linear stability of the steady cutting state at one point.
    Stability(StabilityArgs),
    /// Simulate one point from a perturbed steady state: bit-bounce, re-contact and
    /// stick-slip onset, located on the dense output.
    Simulate(SimulateArgs),
    /// Run a sweep spec over its grid and write a Parquet map.
    Run(RunArgs),
    /// The exact lobe diagram of a spec's `[lobes]` table: every Hopf curve in closed
    /// form, the stability boundary marked, and the double Hopf points.
    Lobes(SpecArgs),
    /// The bounce-first / stick-first frontier of a sweep spec, refined by bisection.
    Frontier(SpecArgs),
    /// The branches of periodic orbits of a spec's `[orbits]` table, continued in W0 (or
    /// the continuous parameter of `[orbits] parameter`)
    /// from each Hopf point through grazing and stick touch into bit-bounce and
    /// stick-slip orbits: amplitudes, Floquet multipliers (with the saltation of each
    /// switch), folds, grazing and stick touch, and the bistable range.
    Orbits(SpecArgs),
    /// Merge a directory of shard files (part-K-of-N.parquet) into the file a
    /// single-process run writes.
    Merge(MergeArgs),
    /// Write (and with --submit, submit) a SLURM job array that runs a sweep in shards,
    /// plus a merge job that depends on it.
    Slurm(SlurmArgs),
    /// Draw a chart of a sweep, lobes, convergence, trajectory or orbits file (SVG or PNG).
    Plot(PlotArgs),
    /// List every model parameter with its default, unit and rule.
    Params(ParamsArgs),
    /// Validate a spec and print its plan (points, settings, estimated cost) without
    /// running it.
    Check(CheckArgs),
    /// Compare two result files row by row: exit 1 when a verdict, outcome or regime
    /// changed or a number moved beyond tolerance, 0 when they agree.
    Compare(CompareArgs),
}

/// `drillsweep params`.
#[derive(Debug, Clone, Args)]
pub struct ParamsArgs {
    /// The rig and overrides whose effective values (and derived quantities) to show.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Print one JSON array instead of a table (with --rig or --set, one JSON object).
    #[arg(long)]
    pub json: bool,
}

/// `drillsweep check`.
#[derive(Debug, Clone, Args)]
pub struct CheckArgs {
    /// The spec (TOML).
    #[arg(value_name = "SPEC")]
    pub spec: PathBuf,
    /// The rig and overrides to check the spec with, as the commands would take them.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `drillsweep compare`.
#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// The reference file.
    #[arg(value_name = "A")]
    pub a: PathBuf,
    /// The file to check against it.
    #[arg(value_name = "B")]
    pub b: PathBuf,
    /// Relative tolerance: numbers agree when |a - b| <= atol + rtol * max(|a|, |b|).
    #[arg(long, default_value_t = drillsweep_sweep::compare::DEFAULT_RTOL, value_name = "R",
          allow_hyphen_values = true)]
    pub rtol: f64,
    /// Absolute tolerance (in each column's unit).
    #[arg(long, default_value_t = drillsweep_sweep::compare::DEFAULT_ATOL, value_name = "A",
          allow_hyphen_values = true)]
    pub atol: f64,
    /// Leave this column out of the comparison (repeatable), e.g. `--ignore steps` for
    /// a solver change that moves the work counts.
    #[arg(long, value_name = "COLUMN")]
    pub ignore: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A command that reads one spec and writes one Parquet file (`lobes`, `frontier`,
/// `orbits`).
#[derive(Debug, Clone, Args)]
pub struct SpecArgs {
    /// The spec (TOML).
    #[arg(value_name = "SPEC")]
    pub spec: std::path::PathBuf,
    /// Write here instead of the spec's [output] file of this command.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<std::path::PathBuf>,
    /// The rig and overrides.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Replace the output even if it holds another kind of file or another study's.
    #[arg(long)]
    pub force: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "K")]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// `drillsweep run`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The sweep spec (TOML). Without one, the embedded NW2013 stability map runs.
    #[arg(value_name = "SPEC")]
    pub spec: Option<std::path::PathBuf>,
    /// Write here instead of the spec's file of `run` (`[output] path`, or `run` of a
    /// spec with a [frontier] table; named after any --rig and --set).
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<std::path::PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "K")]
    pub threads: Option<usize>,
    /// Complete an interrupted run, reusing its finished chunks.
    #[arg(long)]
    pub resume: bool,
    /// No progress bar.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// The rig and overrides.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Replace the output even if it holds another kind of file or another study's.
    #[arg(long)]
    pub force: bool,
    /// Run only shard K of N (0 <= K < N): the points with id % N == K, written to
    /// `<the run's file without extension>/part-K-of-N.parquet`.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

/// `drillsweep merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The directory of shard files (part-K-of-N.parquet).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Write here instead of `<DIR>.parquet`.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Replace the output even if it holds another kind of file or another study's.
    #[arg(long)]
    pub force: bool,
}

/// `drillsweep slurm`.
#[derive(Debug, Clone, Args)]
pub struct SlurmArgs {
    /// The sweep spec (TOML).
    #[arg(value_name = "SPEC")]
    pub spec: PathBuf,
    /// Number of shards (array tasks).
    #[arg(long, value_name = "N")]
    pub shards: u64,
    /// SLURM partition.
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit of each task (HH:MM:SS).
    #[arg(long, value_name = "HH:MM:SS")]
    pub time: Option<String>,
    /// CPUs per task (each task runs that many threads).
    #[arg(long, default_value_t = 1, value_name = "C")]
    pub cpus: u32,
    /// Submit both jobs with sbatch and print their ids.
    #[arg(long)]
    pub submit: bool,
    /// The rig and overrides every task runs with.
    #[command(flatten)]
    pub study: StudyArgs,
}

/// `drillsweep plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotArgs {
    /// A Parquet file written by `drillsweep run`, `lobes`, `frontier`, `orbits` or `simulate --trajectory`.
    #[arg(value_name = "FILE")]
    pub input: PathBuf,
    /// The chart to write: .svg or .png (default: FILE with .svg).
    #[arg(long, short = 'o', value_name = "CHART")]
    pub output: Option<PathBuf>,
    /// The kind of chart (default: picked from the file's columns).
    #[arg(long, value_parser = PossibleValuesParser::new(Kind::ALL.map(Kind::as_str))
        .try_map(|s| s.parse::<Kind>()))]
    pub kind: Option<Kind>,
    /// A `drillsweep lobes` file whose boundary is drawn on the stability map.
    #[arg(long, value_name = "LOBES")]
    pub boundary: Option<PathBuf>,
    /// A `drillsweep frontier` file whose points are drawn on the first-event map.
    #[arg(long, value_name = "FRONTIER")]
    pub frontier: Option<PathBuf>,
    /// A `drillsweep orbits` file whose bistable ranges (fold to Hopf point) are shaded
    /// on the stability map or the lobes chart.
    #[arg(long, value_name = "ORBITS")]
    pub orbits: Option<PathBuf>,
    /// The N to map when the file holds several (default: the largest).
    #[arg(long, value_name = "N")]
    pub modes: Option<u32>,
    /// Chart width (px, 300 to 8000).
    #[arg(long, default_value_t = DEFAULT_WIDTH, value_name = "PX")]
    pub width: u32,
    /// Chart height (px, 300 to 8000).
    #[arg(long, default_value_t = DEFAULT_HEIGHT, value_name = "PX")]
    pub height: u32,
    /// Colour scale of the stability map.
    #[arg(long, default_value = ColourScale::default().as_str(),
        value_parser = PossibleValuesParser::new(ColourScale::ALL.map(ColourScale::as_str))
            .try_map(|s| s.parse::<ColourScale>()))]
    pub scale: ColourScale,
    /// The parameter on the x axis of a map (default omega0, or w0 when --where fixes omega0).
    #[arg(long, value_name = "NAME")]
    pub x: Option<String>,
    /// The parameter on the y axis of a map (default w0 unless --where fixes it: then a line chart along --x); of an orbits file, the measure against W0: amp_w (default), amp_x, period, min_chip, min_speed or floquet_max.
    #[arg(long, value_name = "NAME")]
    pub y: Option<String>,
    /// Fix another swept axis at one of its values (repeatable), e.g. `--where
    /// kappa=0.03`: needed for each axis with several values besides --x and --y.
    #[arg(long = "where", value_name = "NAME=VALUE",
          value_parser = |s: &str| drillsweep_plot::parse_where(s).map_err(|e| e.to_string()))]
    pub fixed: Vec<(String, f64)>,
}

impl PlotArgs {
    /// The chart options of these flags.
    pub fn options(&self) -> PlotOptions {
        PlotOptions {
            input: self.input.clone(),
            output: self.output.clone(),
            kind: self.kind,
            boundary: self.boundary.clone(),
            frontier: self.frontier.clone(),
            orbits: self.orbits.clone(),
            modes: self.modes,
            width: self.width,
            height: self.height,
            scale: self.scale,
            x: self.x.clone(),
            y: self.y.clone(),
            fixed: self.fixed.clone(),
        }
    }
}

/// The flag of a sweep setting (or, for a setting of a spec only, its key).
pub fn flag_of(setting: Setting) -> &'static str {
    use Setting::*;
    match setting {
        Tolerance => "--tolerance",
        StabilityMethod | SimulationMethod => "--method",
        Horizon => "--horizon",
        Rtol => "--rtol",
        Perturbation | Eigenvector => "--eigenvector",
        Dx => "--dx",
        Dv => "--dv",
        Dw => "--dw",
        SampleDt => "--sample-dt",
        Modes => "--modes",
        Threads => "--threads",
        Output => "--output",
        ShardDir => "DIR",
        Shard => "--shard",
        Resume => "--resume",
        MaxSteps => "--max-steps",
        Until => "--until",
        Window => "--window",
        CompareRtol => "--rtol",
        CompareAtol => "--atol",
        other => other.name(),
    }
}

/// The flag of a chart option.
pub fn plot_flag(option: PlotOption) -> &'static str {
    match option {
        PlotOption::Input => "FILE",
        PlotOption::Output => "--output",
        PlotOption::Kind => "--kind",
        PlotOption::Boundary => "--boundary",
        PlotOption::Frontier => "--frontier",
        PlotOption::Orbits => "--orbits",
        PlotOption::Modes => "--modes",
        PlotOption::Width => "--width",
        PlotOption::Height => "--height",
        PlotOption::X => "--x",
        PlotOption::Y => "--y",
        PlotOption::Where => "--where",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use drillsweep_model::simulate::SimOptions;
    use drillsweep_model::stability::StabilityOptions;
    use drillsweep_model::Params;
    use drillsweep_sweep::settings::{DEFAULT_MODES, DEFAULT_SAMPLE_DT};

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn flags_take_the_libraries_defaults() {
        let cli = Cli::try_parse_from(["drillsweep", "simulate"]).unwrap();
        let Command::Simulate(a) = cli.command else {
            panic!("simulate")
        };
        let o = a.input().unwrap().options().unwrap();
        assert_eq!(o, SimOptions::default());
        assert_eq!(a.point.resolve().unwrap().1, DEFAULT_MODES);
        let cli = Cli::try_parse_from(["drillsweep", "stability"]).unwrap();
        let Command::Stability(a) = cli.command else {
            panic!("stability")
        };
        assert_eq!(a.input().options().unwrap(), StabilityOptions::default());
        let cli = Cli::try_parse_from(["drillsweep", "plot", "x.parquet"]).unwrap();
        let Command::Plot(a) = cli.command else {
            panic!("plot")
        };
        assert_eq!(a.options(), PlotOptions::new("x.parquet"));
    }

    #[test]
    fn help_states_the_defaults_of_the_point() {
        let mut cmd = Cli::command();
        let help = cmd
            .find_subcommand_mut("simulate")
            .unwrap()
            .render_help()
            .to_string();
        let d = Params::default();
        for needle in [
            format!("[default: {}, the model's]", d.w0),
            format!("[default: {}, the model's]", d.omega0),
            format!("[default: {DEFAULT_SAMPLE_DT}]"),
            format!("[default: {}]", SimOptions::default().horizon),
            format!("[default: {DEFAULT_MODES}, or the rig's"),
        ] {
            assert!(help.contains(&needle), "{needle} not in\n{help}");
        }
    }
}
