//! Every setting of a command in one place: its name, its key in a spec, its rule and
//! its default. A spec ([`crate::spec`]) and the command line (the `drillsweep` binary)
//! both resolve their values here, so that a setting has one rule and one default
//! wherever it is given.
//!
//! Where the model has the rule (`SimOptions::validate`, `StabilityOptions::validate`,
//! `Perturbation::validate`, `validate_modes`), the model's validator is the only
//! check, and its error is mapped to the [`Setting`]; the defaults are the model's
//! `Default` values. The rules that are the sweep's own (`[lobes]`, `[frontier]`,
//! `[output]`, run options) are written here and nowhere else.
//!
//! An [`InvalidSetting`] names the setting, the value and the rule; a spec words it
//! with the spec key and the line and column ([`InvalidSetting::spec_message`]), the
//! binary with the flag.

mod lobes;

use crate::shard::Shard;
use drillsweep_model::integrate::Method;
use drillsweep_model::params::{fmt_num, validate_modes, MAX_MODES};
use drillsweep_model::simulate::{Perturbation, SimError, SimOptions};
use drillsweep_model::stability::{StabilityMethod, StabilityOptions};
pub use lobes::*;
use std::path::PathBuf;

/// Default number of Galerkin modes N: `--modes`, `[axes] modes`, `[lobes] modes`.
pub const DEFAULT_MODES: usize = 16;
/// Default trajectory sampling interval (s) of `drillsweep simulate --trajectory`.
pub const DEFAULT_SAMPLE_DT: f64 = 0.01;
/// The perturbation of a spec's `[simulation]` without a `perturbation` key: a kick of
/// `dv = 0.01` m/s. (On the command line the offsets are flags, each 0 when absent.)
pub const DEFAULT_SPEC_PERTURBATION: Perturbation = Perturbation::Offsets {
    dx: 0.0,
    dv: 0.01,
    dw: 0.0,
};
/// Largest `[output] row_group` (rows).
pub const MAX_ROW_GROUP: usize = 1 << 20;
/// Largest grid accepted (points), checked on the axis lengths before any axis is
/// made: 1e8 rows are about 30 GB of Parquet and, at a millisecond a point, more than
/// a day on one core. A larger study is several specs.
pub const MAX_POINTS: u64 = 100_000_000;

/// A setting, as a user gives it: by a key in a spec, by a command-line flag, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Setting {
    /// `name`: the spec's name.
    Name,
    /// `[stability] tolerance`, `--tolerance` (1/s).
    Tolerance,
    /// `[stability] verify_radius` (-).
    VerifyRadius,
    /// `[stability] method`, `stability --method`.
    StabilityMethod,
    /// `[simulation] horizon`, `--horizon` (s).
    Horizon,
    /// `[simulation] rtol`, `--rtol` (-).
    Rtol,
    /// `[simulation] method`, `simulate --method`.
    SimulationMethod,
    /// `[simulation] perturbation`: offsets or an eigenvector start, not both.
    Perturbation,
    /// `[simulation] perturbation.dx`, `--dx` (m).
    Dx,
    /// `[simulation] perturbation.dv`, `--dv` (m/s).
    Dv,
    /// `[simulation] perturbation.dw`, `--dw` (rad/s).
    Dw,
    /// `[simulation] perturbation.eigenvector`, `--eigenvector` (-).
    Eigenvector,
    /// `--sample-dt` (s).
    SampleDt,
    /// `--modes`, an item of `[axes] modes`.
    Modes,
    /// An item of `[lobes] omega0` (rad/s).
    LobesOmega0,
    /// The number of `[lobes] omega0` values.
    LobesOmega0Values,
    /// `[lobes] w0 = { from, to }` (N).
    LobesW0,
    /// `[lobes] modes`.
    LobesModes,
    /// `[lobes] scan`.
    LobesScan,
    /// `[lobes] tolerance` (1/s).
    LobesTolerance,
    /// `[lobes] resolution` (-).
    LobesResolution,
    /// `[lobes] criticality`: at which Hopf points the criticality is computed.
    LobesCriticality,
    /// `[frontier] tolerance` (N).
    FrontierTolerance,
    /// `[output] path`.
    OutputPath,
    /// `[output] row_group` (rows).
    RowGroup,
    /// Worker threads (`--threads`).
    Threads,
    /// Where a run, merge or chart is written (`--output`).
    Output,
    /// A merge's directory of shard files (`DIR`).
    ShardDir,
    /// Which share of the grid a run computes (`--shard`).
    Shard,
    /// Whether a run reuses an interrupted run's finished chunks (`--resume`).
    Resume,
    /// The number of points of a grid: the product of its axis lengths.
    GridSize,
    /// `[simulation] max_steps`, `simulate --max-steps`: the step budget of a run.
    MaxSteps,
    /// `[simulation] until`, `simulate --until`: where a run stops.
    Until,
    /// `[simulation] window`, `simulate --window`: the analysis window, a fraction of
    /// the horizon.
    Window,
    /// The relative tolerance of `drillsweep compare` (`compare --rtol`, -).
    CompareRtol,
    /// The absolute tolerance of `drillsweep compare` (`compare --atol`).
    CompareAtol,
    /// An item of `[orbits] omega0` (rad/s).
    OrbitsOmega0,
    /// The number of `[orbits] omega0` values.
    OrbitsOmega0Values,
    /// `[orbits] parameter`: the parameter continued.
    OrbitsParameter,
    /// `[orbits] w0 = { from, to }` (N).
    OrbitsW0,
    /// `[orbits] modes`.
    OrbitsModes,
    /// `[orbits] hopf`: which Hopf points start a branch.
    OrbitsHopf,
    /// `[orbits] step` (-).
    OrbitsStep,
    /// `[orbits] min_step` (-).
    OrbitsMinStep,
    /// `[orbits] max_step` (-).
    OrbitsMaxStep,
    /// `[orbits] max_points`.
    OrbitsMaxPoints,
    /// `[orbits] start_amplitude` (-).
    OrbitsStartAmplitude,
    /// `[orbits] stop_after`: when a branch stops early.
    OrbitsStopAfter,
}

/// How a setting's value is written in a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// A number: `key = 5 must be ...`.
    Number,
    /// A text: `key = "rk4": use ...`.
    Text,
    /// One item of a list: `key value 5 must be ...`.
    Item,
    /// Not shown: `key must not be empty`.
    Hidden,
}

impl Setting {
    /// The key in a spec (`simulation.rtol`), or `None` for a setting of the command
    /// line only.
    pub fn spec_key(self) -> Option<&'static str> {
        use Setting::*;
        Some(match self {
            Name => "name",
            Tolerance => "stability.tolerance",
            VerifyRadius => "stability.verify_radius",
            StabilityMethod => "stability.method",
            Horizon => "simulation.horizon",
            Rtol => "simulation.rtol",
            SimulationMethod => "simulation.method",
            Perturbation => "simulation.perturbation",
            Dx => "simulation.perturbation.dx",
            Dv => "simulation.perturbation.dv",
            Dw => "simulation.perturbation.dw",
            Eigenvector => "simulation.perturbation.eigenvector",
            MaxSteps => "simulation.max_steps",
            Until => "simulation.until",
            Window => "simulation.window",
            Modes => "axes.modes",
            LobesOmega0 | LobesOmega0Values => "lobes.omega0",
            LobesW0 => "lobes.w0",
            LobesModes => "lobes.modes",
            LobesScan => "lobes.scan",
            LobesTolerance => "lobes.tolerance",
            LobesResolution => "lobes.resolution",
            LobesCriticality => "lobes.criticality",
            FrontierTolerance => "frontier.tolerance",
            OutputPath => "output.path",
            RowGroup => "output.row_group",
            OrbitsOmega0 | OrbitsOmega0Values => "orbits.omega0",
            OrbitsParameter => "orbits.parameter",
            OrbitsW0 => "orbits.w0",
            OrbitsModes => "orbits.modes",
            OrbitsHopf => "orbits.hopf",
            OrbitsStep => "orbits.step",
            OrbitsMinStep => "orbits.min_step",
            OrbitsMaxStep => "orbits.max_step",
            OrbitsMaxPoints => "orbits.max_points",
            OrbitsStartAmplitude => "orbits.start_amplitude",
            OrbitsStopAfter => "orbits.stop_after",
            SampleDt | Threads | Output | ShardDir | Shard | Resume | GridSize | CompareRtol
            | CompareAtol => return None,
        })
    }

    /// A short name for messages: the spec key, or what the setting is.
    pub fn name(self) -> &'static str {
        match self {
            Setting::SampleDt => "sample_dt",
            Setting::Threads => "threads",
            Setting::Output => "output",
            Setting::ShardDir => "shard directory",
            Setting::Shard => "shard",
            Setting::Resume => "resume",
            Setting::GridSize => "grid",
            Setting::CompareRtol => "rtol",
            Setting::CompareAtol => "atol",
            s => s.spec_key().unwrap_or("setting"),
        }
    }

    /// How its value is written in a message.
    pub fn value_kind(self) -> ValueKind {
        match self {
            Setting::StabilityMethod
            | Setting::SimulationMethod
            | Setting::Until
            | Setting::OrbitsParameter
            | Setting::OrbitsHopf
            | Setting::OrbitsStopAfter
            | Setting::LobesCriticality => ValueKind::Text,
            Setting::Modes | Setting::LobesOmega0 | Setting::OrbitsOmega0 => ValueKind::Item,
            Setting::Name
            | Setting::OutputPath
            | Setting::Perturbation
            | Setting::GridSize
            | Setting::LobesOmega0Values
            | Setting::OrbitsOmega0Values => ValueKind::Hidden,
            _ => ValueKind::Number,
        }
    }

    /// The setting of a field of the model's `SimOptions` or `Perturbation` (as named
    /// in a [`SimError`]).
    pub fn of_simulation_field(field: &str) -> Setting {
        match field {
            "horizon" => Setting::Horizon,
            "rtol" | "atol" => Setting::Rtol,
            "sample_dt" => Setting::SampleDt,
            "dx" => Setting::Dx,
            "dv" => Setting::Dv,
            "dw" => Setting::Dw,
            "eigenvector" => Setting::Eigenvector,
            "method" => Setting::SimulationMethod,
            "max_steps" => Setting::MaxSteps,
            "window" => Setting::Window,
            _ => Setting::Modes,
        }
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A value that breaks the rule of its setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{setting} {value:?}: {message}")]
pub struct InvalidSetting {
    /// The setting.
    pub setting: Setting,
    /// The value as given.
    pub value: String,
    /// The rule it breaks, as the end of a sentence: `must be in [1e-14, 1e-2]`.
    pub rule: String,
    /// The message of the validator that refused it: names its field, the value and
    /// the rule (for the sweep's own rules, the rule).
    pub message: String,
}

impl InvalidSetting {
    /// A value refused by one of the sweep's own rules.
    pub fn new(setting: Setting, value: impl ToString, rule: impl Into<String>) -> Self {
        let rule = rule.into();
        InvalidSetting {
            setting,
            value: value.to_string(),
            message: rule.clone(),
            rule,
        }
    }

    /// A value refused by a model validator whose `message` starts with the field and
    /// the value (`` `tolerance` = -1 must be ...``): the rule is the rest.
    fn from_message(setting: Setting, field: &str, value: f64, message: String) -> Self {
        // The model writes the value as `Num` does.
        let subject = format!("`{field}` = {} ", drillsweep_model::params::Num(value));
        let rule = message
            .strip_prefix(&subject)
            .map_or_else(|| message.clone(), str::to_string);
        InvalidSetting {
            setting,
            value: fmt_num(value),
            rule,
            message,
        }
    }

    /// The error of a simulation option or perturbation, as the setting it is about.
    pub fn of_simulation(e: &SimError) -> Self {
        let (field, value, rule) = match e {
            SimError::Option { field, value, rule }
            | SimError::Perturbation { field, value, rule } => (*field, *value, rule.to_string()),
            other => ("modes", f64::NAN, other.to_string()),
        };
        InvalidSetting {
            setting: Setting::of_simulation_field(field),
            value: fmt_num(value),
            rule,
            message: e.to_string(),
        }
    }

    /// The message as a spec error: `` `simulation.rtol` = 0.5 must be in [1e-14, 1e-2]``.
    pub fn spec_message(&self) -> String {
        let key = self.setting.spec_key().unwrap_or(self.setting.name());
        match self.setting.value_kind() {
            ValueKind::Number => format!("`{key}` = {} {}", self.value, self.rule),
            ValueKind::Text => format!("`{key}` = \"{}\": {}", self.value, self.rule),
            ValueKind::Item => format!("`{key}` value {} {}", self.value, self.rule),
            ValueKind::Hidden => format!("`{key}` {}", self.rule),
        }
    }
}

/// The settings of a stability analysis as given (a spec's `[stability]`, the flags of
/// `drillsweep stability`); `None` takes the default of [`StabilityOptions`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StabilityInput {
    /// Real-part tolerance (1/s).
    pub tolerance: Option<f64>,
    /// Verification radius, a fraction of the root-chain spacing `2 pi / tau0` (-).
    pub verify_radius: Option<f64>,
    /// How the roots are found.
    pub method: Option<StabilityMethod>,
}

impl StabilityInput {
    /// The options, each value checked by `StabilityOptions::validate`.
    pub fn options(&self) -> Result<StabilityOptions, InvalidSetting> {
        let mut o = StabilityOptions::default();
        // The defaults pass, so the first failure after setting a field is that field's.
        if let Some(t) = self.tolerance {
            o.tolerance = t;
            o.validate()
                .map_err(|m| InvalidSetting::from_message(Setting::Tolerance, "tolerance", t, m))?;
        }
        if let Some(r) = self.verify_radius {
            o.verify_radius = r;
            o.validate().map_err(|m| {
                InvalidSetting::from_message(Setting::VerifyRadius, "verify_radius", r, m)
            })?;
        }
        if let Some(m) = self.method {
            o.method = m;
        }
        Ok(o)
    }
}

/// The real-part tolerance (1/s) of a lobe diagram's `on_boundary`: the rule and
/// default of a stability verdict's tolerance.
pub fn lobes_tolerance(value: Option<f64>) -> Result<f64, InvalidSetting> {
    let input = StabilityInput {
        tolerance: value,
        ..StabilityInput::default()
    };
    input
        .options()
        .map(|o| o.tolerance)
        .map_err(|e| InvalidSetting {
            setting: Setting::LobesTolerance,
            ..e
        })
}

/// The settings of a simulation as given (a spec's `[simulation]`, the flags of
/// `drillsweep simulate`); `None` takes the default of [`SimOptions`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulationInput {
    /// End time (s).
    pub horizon: Option<f64>,
    /// Relative tolerance (-).
    pub rtol: Option<f64>,
    /// The integrator (`dop853`, `dopri5` or `expo`).
    pub method: Option<Method>,
    /// Trajectory sampling interval (s), for a run that records its trajectory.
    pub sample_dt: Option<f64>,
    /// The step budget (attempted steps, >= 1); a run that uses it up ends with the
    /// termination `max_steps`.
    pub max_steps: Option<i64>,
    /// Where the run stops (default: the horizon).
    pub until: Option<drillsweep_model::simulate::Until>,
    /// The analysis window, a fraction of the horizon (default 0.5).
    pub window: Option<f64>,
}

impl SimulationInput {
    /// The options, checked by `SimOptions::validate`.
    pub fn options(&self) -> Result<SimOptions, InvalidSetting> {
        let d = SimOptions::default();
        let max_steps = match self.max_steps {
            None => d.max_steps,
            Some(m) if m >= 0 => m as u64,
            Some(m) => {
                return Err(InvalidSetting::new(
                    Setting::MaxSteps,
                    m,
                    "must be a whole number >= 1",
                ))
            }
        };
        let o = SimOptions {
            horizon: self.horizon.unwrap_or(d.horizon),
            rtol: self.rtol.unwrap_or(d.rtol),
            method: self.method.unwrap_or(d.method),
            sample_dt: self.sample_dt,
            max_steps,
            until: self.until.unwrap_or(d.until),
            window: self.window.unwrap_or(d.window),
            ..d
        };
        o.validate()
            .map_err(|e| InvalidSetting::of_simulation(&e))?;
        Ok(o)
    }
}

/// An initial perturbation as given: offsets or an eigenvector amplitude.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PerturbationInput {
    /// Axial position offset (m).
    pub dx: Option<f64>,
    /// Axial speed offset (m/s).
    pub dv: Option<f64>,
    /// Bit speed offset (rad/s).
    pub dw: Option<f64>,
    /// Amplitude of the leading eigenvector, relative to the chip per blade c0 (-),
    /// nonzero; negative starts along `-Re(z)`.
    pub eigenvector: Option<f64>,
}

impl PerturbationInput {
    /// Whether nothing is given.
    pub fn is_empty(&self) -> bool {
        *self == PerturbationInput::default()
    }

    /// The perturbation, checked by `Perturbation::validate`: an eigenvector start, or
    /// the offsets (each 0 when absent), or `default` when nothing is given.
    pub fn resolve(&self, default: Perturbation) -> Result<Perturbation, InvalidSetting> {
        let any_offset = self.dx.is_some() || self.dv.is_some() || self.dw.is_some();
        let p = match (self.eigenvector, any_offset) {
            (Some(a), true) => {
                return Err(InvalidSetting::new(
                    Setting::Perturbation,
                    a,
                    "must give either `eigenvector` or dx/dv/dw, not both",
                ))
            }
            (Some(amplitude), false) => Perturbation::Eigenvector { amplitude },
            (None, true) => Perturbation::Offsets {
                dx: self.dx.unwrap_or(0.0),
                dv: self.dv.unwrap_or(0.0),
                dw: self.dw.unwrap_or(0.0),
            },
            (None, false) => default,
        };
        p.validate()
            .map_err(|e| InvalidSetting::of_simulation(&e))?;
        Ok(p)
    }
}

/// A number of Galerkin modes (`--modes`, `[axes] modes`, `[lobes] modes`): a whole
/// number in `1..=MAX_MODES` (the model's `validate_modes`).
pub fn modes(value: f64, setting: Setting) -> Result<usize, InvalidSetting> {
    validate_modes(value).map_err(|e| InvalidSetting {
        setting,
        value: fmt_num(value),
        rule: format!("must be a whole number in 1..={MAX_MODES}"),
        message: e.to_string(),
    })
}

/// A list setting of at most `max` values; `why` says what each value costs.
pub(crate) fn at_most(
    setting: Setting,
    len: usize,
    max: usize,
    why: &str,
) -> Result<(), InvalidSetting> {
    if len <= max {
        return Ok(());
    }
    Err(InvalidSetting::new(
        setting,
        len,
        format!("has {len} values, more than {max}: {why}"),
    ))
}

/// A W0 window `{ from, to }` (N) as given: finite, with `0 < from < to`.
pub(crate) fn w0_window(
    setting: Setting,
    w0: (Option<f64>, Option<f64>),
) -> Result<(f64, f64), InvalidSetting> {
    match w0 {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && 0.0 < a && a < b => Ok((a, b)),
        (a, b) => {
            let text = |x: Option<f64>| x.map_or_else(|| "(missing)".to_string(), fmt_num);
            Err(InvalidSetting::new(
                setting,
                format!("{{ from = {}, to = {} }}", text(a), text(b)),
                "must have finite from and to with 0 < from < to (N)",
            ))
        }
    }
}

/// A spec's `name`: not blank (surrounding space removed).
pub fn name(value: &str) -> Result<String, InvalidSetting> {
    let name = value.trim();
    if name.is_empty() {
        Err(InvalidSetting::new(
            Setting::Name,
            value,
            "must not be empty",
        ))
    } else {
        Ok(name.to_string())
    }
}

/// A count for messages: exact up to 1e12, then with 6 significant digits (`1e20`).
fn count_text(n: u128) -> String {
    if n < 1_000_000_000_000 {
        n.to_string()
    } else {
        fmt_num(n as f64)
    }
}

/// The size of a grid from its axis lengths (`(name, length)`, `modes` included): the
/// exact product, refused above [`MAX_POINTS`] with the true count (no saturation),
/// before any axis is made.
pub fn grid_size(axes: &[(&str, u64)]) -> Result<u64, InvalidSetting> {
    let exact = axes
        .iter()
        .try_fold(1u128, |acc, (_, n)| acc.checked_mul(*n as u128));
    match exact {
        Some(n) if n <= MAX_POINTS as u128 => Ok(n as u64),
        _ => {
            let count = exact.map_or_else(
                || {
                    let f: f64 = axes.iter().map(|(_, n)| *n as f64).product();
                    fmt_num(f)
                },
                count_text,
            );
            let factors = axes
                .iter()
                .map(|(k, n)| format!("{k} {}", count_text(*n as u128)))
                .collect::<Vec<_>>()
                .join(" x ");
            Err(InvalidSetting::new(
                Setting::GridSize,
                &count,
                format!(
                    "has {count} points ({factors}), more than the limit of {} points: use fewer steps or split the study into several specs",
                    count_text(MAX_POINTS as u128)
                ),
            ))
        }
    }
}

/// `[frontier] tolerance` (N): bisection stops when the W0 bracket is narrower.
pub fn frontier_tolerance(value: f64) -> Result<f64, InvalidSetting> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(InvalidSetting::new(
            Setting::FrontierTolerance,
            fmt_num(value),
            "must be finite and > 0 (N)",
        ))
    }
}

/// `[output] row_group` (rows per row group and per resume checkpoint): given, or 256
/// with simulation (slow points: frequent checkpoints) and 4096 without.
pub fn row_group(value: Option<i64>, simulation: bool) -> Result<usize, InvalidSetting> {
    match value {
        None if simulation => Ok(256),
        None => Ok(4096),
        Some(r) if (1..=MAX_ROW_GROUP as i64).contains(&r) => Ok(r as usize),
        Some(r) => Err(InvalidSetting::new(
            Setting::RowGroup,
            r,
            format!("must be in 1..={MAX_ROW_GROUP}"),
        )),
    }
}

/// `[output] path`: given (not blank), or `results/<name>.parquet`.
pub fn output_path(value: Option<&str>, name: &str) -> Result<PathBuf, InvalidSetting> {
    match value {
        Some(p) if p.trim().is_empty() => Err(InvalidSetting::new(
            Setting::OutputPath,
            p,
            "must not be empty",
        )),
        Some(p) => Ok(PathBuf::from(p)),
        None => Ok(PathBuf::from(format!("results/{name}.parquet"))),
    }
}

/// The tolerances of `drillsweep compare`: each finite and >= 0.
pub fn compare_tolerance(
    rtol: f64,
    atol: f64,
) -> Result<crate::compare::Tolerance, InvalidSetting> {
    for (setting, v) in [(Setting::CompareRtol, rtol), (Setting::CompareAtol, atol)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(InvalidSetting::new(setting, v, "must be finite and >= 0"));
        }
    }
    Ok(crate::compare::Tolerance { rtol, atol })
}

/// Most worker threads per available core: more only contend for the cores (1000
/// threads on 2 cores ran 40 times slower than 2).
pub const MAX_THREADS_PER_CORE: usize = 4;

/// Worker threads: given (in `1..=MAX_THREADS_PER_CORE x cores`), or every core. The
/// cores are what this process may use (`std::thread::available_parallelism`: the
/// affinity mask and cgroup quota, as under SLURM).
pub fn threads(value: Option<usize>) -> Result<usize, InvalidSetting> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    match value {
        Some(0) => Err(InvalidSetting::new(Setting::Threads, 0, "must be >= 1")),
        Some(k) if k > max => Err(InvalidSetting::new(
            Setting::Threads,
            k,
            format!(
                "must be at most {max} ({MAX_THREADS_PER_CORE} per available core, {cores} here): more threads only contend for the cores"
            ),
        )),
        Some(k) => Ok(k),
        None => Ok(cores),
    }
}

/// `--shard K/N` of a grid of `points` points: the format `K/N` with `0 <= K < N`,
/// and `N <= points` (a shard without points is a wasted task).
pub fn shard(value: &str, points: u64) -> Result<Shard, InvalidSetting> {
    let s: Shard = value
        .parse()
        .map_err(|e: crate::shard::BadShard| InvalidSetting::new(Setting::Shard, value, e.0))?;
    if s.count > points {
        return Err(InvalidSetting::new(
            Setting::Shard,
            value,
            format!(
                "N = {} must not exceed the grid's {points} points (a shard without points is a wasted task)",
                s.count
            ),
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_models() {
        let o = SimulationInput::default().options().unwrap();
        assert_eq!(o, SimOptions::default());
        assert_eq!((o.horizon, o.rtol), (100.0, 1e-8));
        let s = StabilityInput::default().options().unwrap();
        assert_eq!(s, StabilityOptions::default());
        assert_eq!(lobes_tolerance(None).unwrap(), s.tolerance);
    }

    #[test]
    fn one_rule_names_the_setting_value_and_rule() {
        let e = SimulationInput {
            rtol: Some(0.05),
            ..Default::default()
        }
        .options()
        .unwrap_err();
        assert_eq!(e.setting, Setting::Rtol);
        assert_eq!(
            e.spec_message(),
            "`simulation.rtol` = 0.05 must be in [1e-14, 1e-2]"
        );
        assert_eq!(
            e.message,
            "simulation option `rtol` = 0.05 must be in [1e-14, 1e-2]"
        );
        let e = StabilityInput {
            verify_radius: Some(2.0),
            ..Default::default()
        }
        .options()
        .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`stability.verify_radius` = 2 must be in (0, 1]"
        );
        let e = StabilityInput {
            tolerance: Some(-1.0),
            ..Default::default()
        }
        .options()
        .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`stability.tolerance` = -1 must be finite and >= 0"
        );
        assert_eq!(e.message, "`tolerance` = -1 must be finite and >= 0");
        let e = lobes_tolerance(Some(f64::NAN)).unwrap_err();
        assert_eq!(e.setting, Setting::LobesTolerance);
        assert!(e
            .spec_message()
            .starts_with("`lobes.tolerance` = NaN must be"));
    }

    #[test]
    fn a_perturbation_is_offsets_or_an_eigenvector() {
        let p = |dv, eigenvector| PerturbationInput {
            dv,
            eigenvector,
            ..Default::default()
        };
        assert_eq!(
            p(None, None).resolve(DEFAULT_SPEC_PERTURBATION).unwrap(),
            DEFAULT_SPEC_PERTURBATION
        );
        assert_eq!(
            p(Some(0.5), None)
                .resolve(DEFAULT_SPEC_PERTURBATION)
                .unwrap(),
            Perturbation::Offsets {
                dx: 0.0,
                dv: 0.5,
                dw: 0.0
            }
        );
        let e = p(Some(0.5), Some(1e-4))
            .resolve(DEFAULT_SPEC_PERTURBATION)
            .unwrap_err();
        assert!(e.rule.contains("not both"), "{e}");
        let e = p(None, Some(0.0))
            .resolve(DEFAULT_SPEC_PERTURBATION)
            .unwrap_err();
        assert_eq!(e.setting, Setting::Eigenvector);
        assert!(e.rule.starts_with("must be nonzero"), "{e}");
        // A negative amplitude starts on the other side of the steady state, in a spec
        // as on the command line.
        assert_eq!(
            p(None, Some(-1e-4)).resolve(DEFAULT_SPEC_PERTURBATION),
            Ok(Perturbation::Eigenvector { amplitude: -1e-4 })
        );
        let e = p(Some(f64::NAN), None)
            .resolve(DEFAULT_SPEC_PERTURBATION)
            .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`simulation.perturbation.dv` = NaN must be finite"
        );
    }

    #[test]
    fn grid_size_is_checked_exactly_before_any_axis_is_made() {
        assert_eq!(grid_size(&[("modes", 1), ("w0", 400)]).unwrap(), 400);
        assert_eq!(
            grid_size(&[("modes", 1), ("w0", MAX_POINTS)]).unwrap(),
            MAX_POINTS
        );
        let e = grid_size(&[("modes", 1), ("w0", 1 << 32)]).unwrap_err();
        assert!(
            e.spec_message()
                .starts_with("`grid` has 4294967296 points (modes 1 x w0 4294967296)"),
            "{}",
            e.spec_message()
        );
        // 1e20 points: the true count, not a saturated u64.
        let e = grid_size(&[("w0", 10_000_000_000), ("omega0", 10_000_000_000)]).unwrap_err();
        assert!(e.rule.contains("has 1e20 points"), "{}", e.rule);
        // Beyond u128 too.
        let big = [("a", u64::MAX), ("b", u64::MAX), ("c", u64::MAX)];
        let e = grid_size(&big).unwrap_err();
        assert!(
            e.rule.contains("has 6.27710e57") || e.rule.contains("has 6.2771e57"),
            "{}",
            e.rule
        );
    }

    #[test]
    fn the_step_limit_defaults_to_the_models_and_is_at_least_one() {
        let o = |m| {
            SimulationInput {
                max_steps: m,
                ..Default::default()
            }
            .options()
        };
        assert_eq!(o(None).unwrap().max_steps, 10_000_000);
        assert_eq!(o(Some(5)).unwrap().max_steps, 5);
        for bad in [0, -3] {
            let e = o(Some(bad)).unwrap_err();
            assert_eq!(e.setting, Setting::MaxSteps);
            assert!(
                e.spec_message()
                    .starts_with(&format!("`simulation.max_steps` = {bad} must be")),
                "{e}"
            );
        }
    }

    #[test]
    fn run_settings() {
        assert_eq!(row_group(None, true).unwrap(), 256);
        assert_eq!(row_group(None, false).unwrap(), 4096);
        assert!(row_group(Some(0), false).is_err());
        assert_eq!(
            output_path(None, "x").unwrap(),
            PathBuf::from("results/x.parquet")
        );
        let e = output_path(Some(" "), "x").unwrap_err();
        assert_eq!(e.spec_message(), "`output.path` must not be empty");
        assert_eq!(name(" t ").unwrap(), "t");
        assert!(threads(Some(0)).is_err());
        let e = threads(Some(100_000)).unwrap_err();
        assert!(e.rule.starts_with("must be at most"), "{}", e.rule);
        assert_eq!(threads(Some(1)).unwrap(), 1);
        assert_eq!(
            shard("1/24", 24).unwrap(),
            Shard {
                index: 1,
                count: 24
            }
        );
        let e = shard("0/25", 24).unwrap_err();
        assert_eq!(
            e.rule,
            "N = 25 must not exceed the grid's 24 points (a shard without points is a wasted task)"
        );
        let e = shard("0/2/3", 24).unwrap_err();
        assert!(e.rule.contains("K/N"), "{}", e.rule);
        assert!(!e.rule.contains(">= 0"), "{}", e.rule);
        assert!(threads(None).unwrap() >= 1);
        assert_eq!(
            modes(600.0, Setting::Modes).unwrap_err().spec_message(),
            "`axes.modes` value 600 must be a whole number in 1..=512"
        );
    }
}
