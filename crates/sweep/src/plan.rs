//! The typed plan of each command: what to compute, validated, with no optional holes.
//! A [`crate::spec::Spec`] gives them ([`Spec::sweep`](crate::spec::Spec::sweep),
//! [`Spec::lobes`](crate::spec::Spec::lobes), [`Spec::frontier`](crate::spec::Spec::frontier),
//! [`Spec::orbits`](crate::spec::Spec::orbits), whose plan is
//! [`crate::orbits::OrbitsPlan`]); a Rust program may also build them directly.

use crate::grid::Grid;
use crate::io::metadata::{self, RunInfo};
use crate::io::Metadata;
use crate::settings::LobesSettings;
use crate::shard::Shard;
use drillsweep_model::simulate::{Perturbation, SimOptions};
use drillsweep_model::stability::StabilityOptions;
use drillsweep_model::Params;
use std::path::PathBuf;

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
    /// The spec's TOML text, stored in the output's metadata.
    pub source: String,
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
        })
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
    /// The spec's shared part (its grid only counts its points for the metadata).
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
