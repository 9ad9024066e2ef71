//! The names of the settings ([`Setting`]: spec key and flag) and the error that names
//! one ([`InvalidSetting`]).

use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::SimError;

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
    /// `[orbits] window = { from, to }`: the window of a parameter other than W0 (its
    /// unit).
    OrbitsWindow,
    /// `[orbits] scan`: samples of the window where Hopf points along a parameter other
    /// than W0 are looked for.
    OrbitsScan,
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
            OrbitsWindow => "orbits.window",
            OrbitsScan => "orbits.scan",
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
    pub(super) fn from_message(setting: Setting, field: &str, value: f64, message: String) -> Self {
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
