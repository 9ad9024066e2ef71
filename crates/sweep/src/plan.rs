//! The typed plan of each command: what to compute, validated, with no optional holes.
//! A [`crate::spec::Spec`] gives them ([`Spec::sweep`](crate::spec::Spec::sweep),
//! [`Spec::lobes`](crate::spec::Spec::lobes), [`Spec::frontier`](crate::spec::Spec::frontier),
//! [`Spec::orbits`](crate::spec::Spec::orbits), whose plan is
//! [`crate::orbits::OrbitsPlan`]); a Rust program may also build them directly.

use crate::grid::Grid;
use crate::io::metadata::{self, RunInfo};
use crate::io::{Metadata, OutputKind, Owner};
use crate::overrides::Overrides;
use crate::settings::LobesSettings;
use crate::shard::Shard;
use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::{Perturbation, SimOptions};
use drillsweep_model::stability::StabilityOptions;
use drillsweep_model::Params;
use std::path::{Path, PathBuf};

/// What every plan of a spec shares: its name, base parameters, grid, output and text.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The spec's name.
    pub name: String,
    /// The model defaults with `[model]` applied (SI).
    pub base: Params,
    /// The grid of `[axes]` (one point without axes).
    pub grid: Grid,
    /// Where the output goes (`[output] path`).
    pub output: PathBuf,
    /// Rows per row group and per resume checkpoint (`[output] row_group`).
    pub row_group: usize,
    /// The spec's TOML text, stored in the output's metadata (with the overrides'
    /// comment lines after it).
    pub source: String,
    /// What the plan's output holds (`drillsweep.kind`).
    pub kind: OutputKind,
    /// The rig and `--set` values the spec was read with.
    pub overrides: Overrides,
}

impl Study {
    /// The file-level metadata of this study's output (or of one shard of it), as
    /// computed by this build of drillsweep.
    pub fn metadata(&self, shard: Shard) -> Metadata {
        self.metadata_by(shard, metadata::THIS_VERSION, metadata::this_revision())
    }

    /// The file-level metadata of this study's output, as computed by drillsweep
    /// `version` at `revision` (a merge records the shards' version).
    pub fn metadata_by(&self, shard: Shard, version: &str, revision: Option<&str>) -> Metadata {
        Metadata::of_run(RunInfo {
            name: &self.name,
            spec: &self.source,
            params: &self.base,
            points: self.grid.len(),
            version,
            revision,
            shard,
            kind: self.kind,
            overrides: &self.overrides,
        })
    }

    /// Checks, before any work, that at least one point of the grid has valid
    /// parameters (the joint rules of [`Params::validate`]: `W0 > F_f`, the derived
    /// quantities); a grid of invalid points only is refused, naming the first point
    /// and its rule. Stops at the first valid point.
    pub fn check_points(&self) -> crate::error::Result<()> {
        let mut first = None;
        for id in 0..self.grid.len() {
            let p = self.grid.point(id, &self.base);
            match p.params.validate() {
                Ok(()) => return Ok(()),
                Err(e) if first.is_none() => first = Some((p, e)),
                Err(_) => {}
            }
        }
        let Some((p, source)) = first else {
            return Ok(());
        };
        let at = self
            .grid
            .axes
            .iter()
            .map(|a| {
                format!(
                    "`axes.{}` = {}",
                    a.name,
                    fmt_num(p.params.get(a.name).unwrap_or(f64::NAN))
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        Err(crate::error::Error::NoValidPoint {
            points: self.grid.len(),
            first: if at.is_empty() {
                format!("point {}", p.id)
            } else {
                format!("point {} ({at})", p.id)
            },
            source,
        })
    }

    /// Who the output belongs to, for the check before replacing a file.
    pub fn owner(&self) -> Owner {
        Owner::of_study(self.kind, &self.name, &self.source)
    }
}

/// The file each command of a spec writes (`[output]`; docs/cli.md, "Which file each command writes").
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// The spec's own command, whose file `[output] path` is.
    pub own: OutputKind,
    /// `drillsweep run`.
    pub run: PathBuf,
    /// `drillsweep lobes`.
    pub lobes: PathBuf,
    /// `drillsweep frontier`.
    pub frontier: PathBuf,
    /// `drillsweep orbits`.
    pub orbits: PathBuf,
}

impl Outputs {
    /// The file of the command that writes `kind`.
    pub fn of(&self, kind: OutputKind) -> &Path {
        match kind {
            OutputKind::Lobes => &self.lobes,
            OutputKind::Frontier => &self.frontier,
            OutputKind::Orbits => &self.orbits,
            OutputKind::Sweep | OutputKind::Trajectory => &self.run,
        }
    }

    /// Every file with the label of `overrides` ([`Overrides::labelled`]).
    pub fn labelled(self, overrides: &Overrides) -> Outputs {
        Outputs {
            own: self.own,
            run: overrides.labelled(&self.run),
            lobes: overrides.labelled(&self.lobes),
            frontier: overrides.labelled(&self.frontier),
            orbits: overrides.labelled(&self.orbits),
        }
    }
}

/// A simulation at every point: its options and initial perturbation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationPlan {
    /// Horizon, tolerance and method (the rest at the model's defaults).
    pub options: SimOptions,
    /// The initial perturbation of the steady state.
    pub perturbation: Perturbation,
}

/// What a sweep computes at each point: stability, simulation, or both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Analyses {
    /// The stability verdict.
    Stability(StabilityOptions),
    /// A simulation from a perturbed steady state.
    Simulation(SimulationPlan),
    /// Both.
    Both(StabilityOptions, SimulationPlan),
}

impl Analyses {
    /// Stability, when it is on.
    pub fn stability(&self) -> Option<&StabilityOptions> {
        match self {
            Analyses::Stability(s) | Analyses::Both(s, _) => Some(s),
            Analyses::Simulation(_) => None,
        }
    }

    /// Simulation, when it is on.
    pub fn simulation(&self) -> Option<&SimulationPlan> {
        match self {
            Analyses::Simulation(s) | Analyses::Both(_, s) => Some(s),
            Analyses::Stability(_) => None,
        }
    }

    /// The analyses of the tables present; `None` when neither is.
    pub fn of(
        stability: Option<StabilityOptions>,
        simulation: Option<SimulationPlan>,
    ) -> Option<Self> {
        match (stability, simulation) {
            (Some(s), Some(m)) => Some(Analyses::Both(s, m)),
            (Some(s), None) => Some(Analyses::Stability(s)),
            (None, Some(m)) => Some(Analyses::Simulation(m)),
            (None, None) => None,
        }
    }
}

/// `drillsweep run`: every point of the grid (or of one shard of it).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPlan {
    /// The spec's shared part.
    pub study: Study,
    /// What each point computes.
    pub analyses: Analyses,
}

/// `drillsweep lobes`: the exact lobe diagram of a `[lobes]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct LobesPlan {
    /// The spec's shared part, for one parameter set (its grid has no axes: the
    /// diagram's plane is the window of `lobes`).
    pub study: Study,
    /// The diagram's window and settings.
    pub lobes: LobesSettings,
}

/// `drillsweep frontier`: the first-event frontier along the `w0` axis.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierPlan {
    /// The spec's shared part.
    pub study: Study,
    /// The simulation at each point.
    pub simulation: SimulationPlan,
    /// Bisection stops when the W0 bracket is narrower than this (N).
    pub tolerance: f64,
    /// The position of the `w0` axis in the grid (it has at least 2 values).
    pub w_axis: usize,
}
