//! The flags of one point (`drillsweep stability`, `simulate`) and of the overrides
//! every computing command takes (`--rig`, `--set`): where they meet the libraries'
//! settings ([`PointArgs::resolve`], [`StudyArgs::overrides`], [`StabilityArgs::input`],
//! [`SimulateArgs::input`]).

use crate::error::CliError;
use clap::Args;
use drillsweep_model::integrate::Method;
use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::{SimOptions, Until};
use drillsweep_model::stability::{StabilityMethod, StabilityOptions};
use drillsweep_model::Params;
use drillsweep_sweep::overrides::Overrides;
use drillsweep_sweep::rig::Rig;
use drillsweep_sweep::settings::{
    self, PerturbationInput, Setting, SimulationInput, StabilityInput, DEFAULT_SAMPLE_DT,
};
use std::path::PathBuf;

/// A rig file and parameter overrides: the flags of every command that computes.
#[derive(Debug, Clone, Default, Args)]
pub struct StudyArgs {
    /// A rig file: a TOML [model] table (parameters by name, SI units) and optionally
    /// `modes`, applied over the spec's [model] (or the defaults); see `drillsweep
    /// params --rig`.
    #[arg(long, value_name = "RIG.toml")]
    pub rig: Option<PathBuf>,
    /// Override a model parameter by name, in SI units (repeatable), e.g. `--set
    /// xi=0.05`; applied after the rig; refused for a parameter swept in [axes]. Names:
    /// see `drillsweep params`.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl StudyArgs {
    /// The rig (read and checked) and the `--set` values, each name given once.
    pub fn overrides(&self) -> Result<Overrides, CliError> {
        let rig = self.rig.as_deref().map(Rig::read).transpose()?;
        let mut set: Vec<(&'static str, f64)> = Vec::new();
        for s in &self.set {
            let (name, value) = parse_assignment(s)?;
            if let Some((_, first)) = set.iter().find(|(n, _)| *n == name) {
                return Err(CliError::flag(
                    "--set",
                    s,
                    format!(
                        "`{name}` is also given by `--set {name}={}`: give it once",
                        fmt_num(*first)
                    ),
                ));
            }
            set.push((name, value));
        }
        Ok(Overrides { rig, set })
    }
}

/// The parameters of one point: W0, Omega0, N, a rig and any override by name.
#[derive(Debug, Clone, Args)]
pub struct PointArgs {
    /// Weight on bit W0 (N) [default: 30000, the model's].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub w0: Option<f64>,
    /// Top-drive speed Omega0 (rad/s) [default: 9.425, the model's].
    #[arg(long, value_name = "RAD_PER_S", allow_hyphen_values = true)]
    pub omega0: Option<f64>,
    /// Number of Galerkin modes N (state dimension N + 4) [default: 16, or the rig's
    /// `modes`].
    #[arg(long, value_name = "N")]
    pub modes: Option<u32>,
    /// The rig and the overrides.
    #[command(flatten)]
    pub study: StudyArgs,
}

impl PointArgs {
    /// The resolved, validated parameters, N, and the overrides: the model defaults,
    /// then the rig, every `--set`, `--w0` and `--omega0`. A parameter given twice on the
    /// command line (`--w0 30000 --set w0=40000`, or two `--set xi=...`) is refused,
    /// naming both; `--set` and the flags may change a value of the rig.
    pub fn resolve(&self) -> Result<(Params, usize, Overrides), CliError> {
        let mut o = self.study.overrides()?;
        for (flag, name, value) in [("--w0", "w0", self.w0), ("--omega0", "omega0", self.omega0)] {
            let Some(v) = value else { continue };
            if let Some(given) = self
                .study
                .set
                .iter()
                .find(|s| s.split_once('=').map(|(n, _)| n.trim()) == Some(name))
            {
                return Err(CliError::flag(
                    flag,
                    fmt_num(v),
                    format!("`{name}` is also given by `--set {given}`: give it once"),
                ));
            }
            o.set.push((name, v));
        }
        let p = o.apply(Params::default());
        p.validate()?;
        let n = match (self.modes, o.modes()) {
            (Some(m), _) => settings::modes(m as f64, Setting::Modes)?,
            (None, Some(m)) => m,
            (None, None) => settings::DEFAULT_MODES,
        };
        Ok((p, n, o))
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
        Params::validate_field(name, v).map_err(|e| CliError::flag("--set", s, e.to_string()))?;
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
    /// Replace --trajectory even if it holds another kind of drillsweep file, or is no
    /// drillsweep file.
    #[arg(long)]
    pub force: bool,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Cli, Command};
    use clap::Parser;

    #[test]
    fn assignments_name_the_rule() {
        assert_eq!(parse_assignment("xi=0.05").unwrap(), ("xi", 0.05));
        for bad in ["xi", "xi=abc", "gamma=0.5"] {
            let e = parse_assignment(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--set {bad:?}")), "{e}");
        }
        assert!(parse_assignment("nope=1").is_err());
    }

    fn point(args: &[&str]) -> Result<(Params, usize, Overrides), CliError> {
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
        let (p, n, o) = point(&["--w0", "40000", "--set", "xi=0.05"]).unwrap();
        assert_eq!((p.w0, p.xi, n), (40000.0, 0.05, 16));
        assert_eq!(o.set, vec![("xi", 0.05), ("w0", 40000.0)]);
    }
}
