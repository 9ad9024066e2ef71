//! The `drillsweep` command line: the clap definitions, and where the flags meet the
//! libraries: every flag's value becomes a library setting here ([`PointArgs::resolve`],
//! [`StabilityArgs::input`], [`SimulateArgs::input`], [`PlotArgs::options`]), and
//! every library setting has its flag here ([`flag_of`], [`plot_flag`]). The defaults
//! shown by `--help` are the libraries' own. The commands live in [`crate::commands`].

use crate::error::CliError;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use drillsweep_model::integrate::Method;
use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::{SimOptions, Until};
use drillsweep_model::stability::{StabilityMethod, StabilityOptions};
use drillsweep_model::Params;
use drillsweep_plot::{ColourScale, Kind, PlotOption, PlotOptions, DEFAULT_HEIGHT, DEFAULT_WIDTH};
use drillsweep_sweep::settings::{
    self, PerturbationInput, Setting, SimulationInput, StabilityInput, DEFAULT_MODES,
    DEFAULT_SAMPLE_DT,
};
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
    /// The branches of periodic orbits of a spec's `[orbits]` table, continued in W0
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
    /// Print one JSON array instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `drillsweep check`.
#[derive(Debug, Clone, Args)]
pub struct CheckArgs {
    /// The spec (TOML).
    #[arg(value_name = "SPEC")]
    pub spec: PathBuf,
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
    /// Write here instead of `[output].path`.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<std::path::PathBuf>,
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
    /// Write here instead of `[output].path`.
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
    /// Override a `[model]` parameter of the spec by name, in SI units (repeatable),
    /// e.g. `--set xi=0.05`; refused for a parameter swept in `[axes]`. Names: see
    /// `drillsweep params`.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Run only shard K of N (0 <= K < N): the points with id % N == K, written to
    /// `<[output].path without extension>/part-K-of-N.parquet`.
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
}

/// The parameters of one point: W0, Omega0, N and any override by name.
#[derive(Debug, Clone, Args)]
pub struct PointArgs {
    /// Weight on bit W0 (N) [default: 30000, the model's].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub w0: Option<f64>,
    /// Top-drive speed Omega0 (rad/s) [default: 9.425, the model's].
    #[arg(long, value_name = "RAD_PER_S", allow_hyphen_values = true)]
    pub omega0: Option<f64>,
    /// Number of Galerkin modes N (state dimension N + 4).
    #[arg(long, default_value_t = DEFAULT_MODES as u32, value_name = "N")]
    pub modes: u32,
    /// Override a model parameter by name, in SI units (repeatable), e.g. `--set xi=0.05`.
    /// Names: ka, mass, kt, inertia, a, l, eps, sigma, mu, zeta, xi, kappa, blades,
    /// gamma, w0, omega0.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl PointArgs {
    /// The resolved, validated parameters and N: the model defaults, then every
    /// `--set`, `--w0` and `--omega0`. A parameter given twice (`--w0 30000 --set
    /// w0=40000`, or two `--set xi=...`) is refused, naming both.
    pub fn resolve(&self) -> Result<(Params, usize), CliError> {
        let mut p = Params::default();
        let mut given: Vec<(&str, String)> = Vec::new();
        let mut give = |name: &'static str,
                        flag: &'static str,
                        value: String,
                        as_written: String|
         -> Result<(), CliError> {
            if let Some((_, first)) = given.iter().find(|(n, _)| *n == name) {
                return Err(CliError::flag(
                    flag,
                    value,
                    format!("`{name}` is also given by `{first}`: give it once"),
                ));
            }
            given.push((name, as_written));
            Ok(())
        };
        for s in &self.set {
            let (name, value) = parse_assignment(s)?;
            give(name, "--set", s.clone(), format!("--set {s}"))?;
            p.set(name, value)?;
        }
        if let Some(w0) = self.w0 {
            give("w0", "--w0", fmt_num(w0), format!("--w0 {}", fmt_num(w0)))?;
            p.w0 = w0;
        }
        if let Some(om) = self.omega0 {
            give(
                "omega0",
                "--omega0",
                fmt_num(om),
                format!("--omega0 {}", fmt_num(om)),
            )?;
            p.omega0 = om;
        }
        p.validate()?;
        let n = settings::modes(self.modes as f64, Setting::Modes)?;
        Ok((p, n))
    }
}

/// Splits `NAME=VALUE` (NAME one of the parameters, VALUE a real number).
pub fn parse_assignment(s: &str) -> Result<(&'static str, f64), CliError> {
    let bad = |rule: &str| CliError::flag("--set", s, rule);
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| bad("expected NAME=VALUE, e.g. xi=0.05"))?;
    let name = name.trim();
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| bad("VALUE must be a real number in SI units"))?;
    if let Some(name) = Params::NAMES.iter().find(|n| **n == name) {
        Ok((name, v))
    } else {
        Err(drillsweep_model::ParamError::UnknownName {
            name: name.to_string(),
        }
        .into())
    }
}

/// `drillsweep stability`.
#[derive(Debug, Clone, Args)]
pub struct StabilityArgs {
    /// The point.
    #[command(flatten)]
    pub point: PointArgs,
    /// A root with Re > TOL (1/s) counts as unstable.
    #[arg(
        long,
        default_value_t = StabilityOptions::default().tolerance,
        value_name = "TOL",
        allow_hyphen_values = true
    )]
    pub tolerance: f64,
    /// How the roots are found: galerkin (the Galerkin eigenvalues, verified on det
    /// Delta and certified by the exact count) or exact (det Delta alone, independent
    /// of --modes).
    #[arg(long, default_value = StabilityOptions::default().method.as_str(), value_name = "METHOD")]
    pub method: StabilityMethod,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `drillsweep simulate`.
#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// The point.
    #[command(flatten)]
    pub point: PointArgs,
    /// Initial axial speed offset dv (m/s) [default: 0].
    #[arg(long, value_name = "M_PER_S", allow_hyphen_values = true)]
    pub dv: Option<f64>,
    /// Initial bit speed offset dw (rad/s) [default: 0].
    #[arg(long, value_name = "RAD_PER_S", allow_hyphen_values = true)]
    pub dw: Option<f64>,
    /// Initial axial position offset dx (m, positive downward) [default: 0].
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub dx: Option<f64>,
    /// Start along the real part of the leading eigenvector instead, scaled so that
    /// max(|dx|, a |dtheta|) = AMPLITUDE * c0 (-). Conflicts with --dx, --dv, --dw.
    #[arg(long, value_name = "AMPLITUDE", allow_hyphen_values = true,
          conflicts_with_all = ["dx", "dv", "dw"])]
    pub eigenvector: Option<f64>,
    /// End time of the run (s).
    #[arg(
        long,
        default_value_t = SimOptions::default().horizon,
        value_name = "S",
        allow_hyphen_values = true
    )]
    pub horizon: f64,
    /// Relative tolerance of the integrator (the absolute one, relative to the state
    /// scales c0, V0, c0/a, V0/a, is the same number).
    #[arg(
        long,
        default_value_t = SimOptions::default().rtol,
        value_name = "RTOL",
        allow_hyphen_values = true
    )]
    pub rtol: f64,
    /// The integrator: dop853 (Dormand-Prince 8(5,3), 7th-order dense output), dopri5
    /// (5(4), 4th-order dense output) or expo (exponential collocation in the angle clock:
    /// steps bounded by the mechanics, not by the fastest surface mode; dop853 near and
    /// in the stick phase).
    #[arg(long, default_value = SimOptions::default().method.as_str(), value_name = "METHOD")]
    pub method: Method,
    /// The step budget: the run ends with termination `max_steps` after this many
    /// attempted (accepted + rejected) steps (>= 1).
    #[arg(long, default_value_t = SimOptions::default().max_steps as i64, value_name = "STEPS",
          allow_hyphen_values = true)]
    pub max_steps: i64,
    /// Where the run stops: horizon (on through stick and slip; the long-run statistics
    /// of the analysis window) or first_stick (the first-event study).
    #[arg(long, default_value = SimOptions::default().until.as_str(), value_name = "UNTIL")]
    pub until: Until,
    /// The analysis window of the long-run statistics: the last WINDOW x horizon
    /// seconds (a fraction in (0, 1]).
    #[arg(long, default_value_t = SimOptions::default().window, value_name = "FRACTION",
          allow_hyphen_values = true)]
    pub window: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the trajectory (t, every state variable, phase, chip, bit_speed) to this
    /// Parquet file.
    #[arg(long, value_name = "PATH")]
    pub trajectory: Option<PathBuf>,
    /// Trajectory sampling interval (s); needs --trajectory [default: 0.01].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub sample_dt: Option<f64>,
}

impl StabilityArgs {
    /// The stability settings of these flags.
    pub fn input(&self) -> StabilityInput {
        StabilityInput {
            tolerance: Some(self.tolerance),
            method: Some(self.method),
            ..StabilityInput::default()
        }
    }
}

impl SimulateArgs {
    /// The simulation settings of these flags (a sampling interval only with a
    /// trajectory, [`DEFAULT_SAMPLE_DT`] unless given).
    pub fn input(&self) -> Result<SimulationInput, CliError> {
        if let (Some(dt), None) = (self.sample_dt, &self.trajectory) {
            return Err(CliError::flag("--sample-dt", dt, "needs --trajectory PATH"));
        }
        Ok(SimulationInput {
            horizon: Some(self.horizon),
            rtol: Some(self.rtol),
            method: Some(self.method),
            sample_dt: self
                .trajectory
                .as_ref()
                .map(|_| self.sample_dt.unwrap_or(DEFAULT_SAMPLE_DT)),
            max_steps: Some(self.max_steps),
            until: Some(self.until),
            window: Some(self.window),
        })
    }

    /// The perturbation of these flags (offsets are 0 unless given).
    pub fn perturbation(&self) -> PerturbationInput {
        PerturbationInput {
            dx: self.dx,
            dv: self.dv,
            dw: self.dw,
            eigenvector: self.eigenvector,
        }
    }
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
        assert_eq!(a.point.modes as usize, DEFAULT_MODES);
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
            format!("[default: {DEFAULT_MODES}]"),
        ] {
            assert!(help.contains(&needle), "{needle} not in\n{help}");
        }
    }

    #[test]
    fn assignments_name_the_rule() {
        assert_eq!(parse_assignment("xi=0.05").unwrap(), ("xi", 0.05));
        for bad in ["xi", "xi=abc"] {
            let e = parse_assignment(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--set {bad:?}")), "{e}");
        }
        assert!(parse_assignment("nope=1").is_err());
    }

    fn point(args: &[&str]) -> Result<(Params, usize), CliError> {
        let mut argv = vec!["drillsweep", "stability"];
        argv.extend_from_slice(args);
        let Command::Stability(a) = Cli::try_parse_from(argv).unwrap().command else {
            panic!("stability")
        };
        a.point.resolve()
    }

    #[test]
    fn a_parameter_given_twice_is_refused_naming_both() {
        let e = point(&["--w0", "30000", "--set", "w0=40000"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--w0 \"30000\": `w0` is also given by `--set w0=40000`: give it once"
        );
        assert_eq!(e.exit_code(), crate::error::EXIT_USAGE);
        let e = point(&["--set", "xi=0.1", "--set", "xi=0.2"]).unwrap_err();
        assert!(e.to_string().contains("`--set xi=0.1`"), "{e}");
        let (p, _) = point(&["--w0", "40000", "--set", "xi=0.05"]).unwrap();
        assert_eq!((p.w0, p.xi), (40000.0, 0.05));
    }
}
