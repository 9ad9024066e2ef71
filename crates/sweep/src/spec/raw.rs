//! The spec as written: serde reads the TOML into these tables, rejecting unknown keys
//! with their line and column, and keeping the span of every value for messages.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::{Spanned, Value};

/// The raw spec (docs/spec.md lists every key).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    /// Name of the sweep (free text, stored in the output's metadata).
    pub name: Spanned<String>,
    /// Fixed overrides of the model defaults (docs/model.md), by parameter name (SI).
    #[serde(default)]
    pub model: BTreeMap<String, Spanned<Value>>,
    /// The axes: each a list, or an inclusive range `{ from, to, steps, spacing }`.
    #[serde(default)]
    pub axes: BTreeMap<String, Spanned<Value>>,
    /// Present: stability analysis on.
    pub stability: Option<RawStability>,
    /// Present: simulation on.
    pub simulation: Option<RawSimulation>,
    /// Output settings.
    pub output: Option<RawOutput>,
    /// Lobe diagram settings (`drillsweep lobes`).
    pub lobes: Option<RawLobes>,
    /// Frontier search settings (`drillsweep frontier`).
    pub frontier: Option<RawFrontier>,
    /// Periodic-orbit continuation settings (`drillsweep orbits`).
    pub orbits: Option<RawOrbits>,
}

/// `[orbits]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOrbits {
    /// The Omega0 values (rad/s): a list or `{ from, to, steps, spacing }` (not taken by
    /// a branch in omega0).
    pub omega0: Option<Spanned<Value>>,
    /// The parameter continued: `"w0"` (the default) or any continuous model parameter.
    pub parameter: Option<Spanned<String>>,
    /// The W0 window (N) of a branch in W0: `{ from, to }`.
    pub w0: Option<Spanned<Value>>,
    /// The window of a branch in another parameter (its unit): `{ from, to }`.
    pub window: Option<Spanned<Value>>,
    /// Samples of that window for its Hopf points.
    pub scan: Option<Spanned<i64>>,
    /// Galerkin modes N.
    pub modes: Option<Spanned<i64>>,
    /// Which Hopf points start a branch: `"boundary"` or `"all"`.
    pub hopf: Option<Spanned<String>>,
    /// First arclength step (-).
    pub step: Option<Spanned<f64>>,
    /// Smallest arclength step (-).
    pub min_step: Option<Spanned<f64>>,
    /// Largest arclength step (-).
    pub max_step: Option<Spanned<f64>>,
    /// Rows per branch at most.
    pub max_points: Option<Spanned<i64>>,
    /// Bit-speed amplitude of the first orbit, a fraction of Omega0 (-).
    pub start_amplitude: Option<Spanned<f64>>,
    /// Whether branches go on through grazing and stick touch.
    pub through_switches: Option<Spanned<bool>>,
    /// When a branch stops early: `"none"` or `"fold_and_touch"`.
    pub stop_after: Option<Spanned<String>>,
}

/// `[lobes]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLobes {
    /// The Omega0 values (rad/s): a list or `{ from, to, steps, spacing }`.
    pub omega0: Spanned<Value>,
    /// The W0 window (N): `{ from, to }`.
    pub w0: Spanned<Value>,
    /// Galerkin modes, written to the `modes` column (the curves do not depend on N).
    pub modes: Option<Spanned<i64>>,
    /// Coarse W0 scan points per Omega0 of the former scan; accepted, not used.
    pub scan: Option<Spanned<i64>>,
    /// Real-part tolerance of `on_boundary` (1/s).
    pub tolerance: Option<Spanned<f64>>,
    /// Longest chord between samples, as a fraction of each axis of the window.
    pub resolution: Option<Spanned<f64>>,
    /// At which Hopf points the criticality is computed: `all`, `boundary`, `none`.
    pub criticality: Option<Spanned<String>>,
}

/// `[frontier]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFrontier {
    /// Bisection stops when the W0 bracket is narrower than this (N).
    pub tolerance: Spanned<f64>,
}

/// `[stability]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStability {
    /// Real-part tolerance (1/s).
    pub tolerance: Option<Spanned<f64>>,
    /// Verification radius, a fraction of the root-chain spacing `2 pi / tau0`.
    pub verify_radius: Option<Spanned<f64>>,
    /// How the roots are found: `"galerkin"` (default) or `"exact"`.
    pub method: Option<Spanned<String>>,
}

/// `[simulation]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    /// Simulated time (s).
    pub horizon: Option<Spanned<f64>>,
    /// Relative tolerance of the integrator.
    pub rtol: Option<Spanned<f64>>,
    /// The integrator: `"dop853"` (default), `"dopri5"` or `"expo"`.
    pub method: Option<Spanned<String>>,
    /// The step budget of each run (attempted steps, >= 1; default 10^7).
    pub max_steps: Option<Spanned<i64>>,
    /// Where a run stops: `"horizon"` (default) or `"first_stick"`.
    pub until: Option<Spanned<String>>,
    /// The analysis window of the long-run statistics, a fraction of the horizon.
    pub window: Option<Spanned<f64>>,
    /// Initial perturbation: `{ dv = .. }`, `{ dx, dv, dw }` or `{ eigenvector = .. }`.
    pub perturbation: Option<Spanned<RawPerturbation>>,
}

/// `[simulation].perturbation`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPerturbation {
    /// Axial position offset (m).
    pub dx: Option<f64>,
    /// Axial speed offset (m/s).
    pub dv: Option<f64>,
    /// Bit speed offset (rad/s).
    pub dw: Option<f64>,
    /// Amplitude of the leading eigenvector, relative to the chip per blade c0.
    pub eigenvector: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Output Parquet path, relative to the working directory: the file of the spec's
    /// own command (`frontier` when it has `[frontier]`, else `run` when it has
    /// `[stability]` or `[simulation]`, else `lobes`, else `orbits`).
    pub path: Option<Spanned<String>>,
    /// The file of `drillsweep run` (default: `path`, or `path` with `-run` added when
    /// the spec has a `[frontier]` table).
    pub run: Option<Spanned<String>>,
    /// The file of `drillsweep lobes` (default: `path` with `-lobes` added, unless
    /// it is the spec's own command).
    pub lobes: Option<Spanned<String>>,
    /// The file of `drillsweep frontier` (default: `path`).
    pub frontier: Option<Spanned<String>>,
    /// The file of `drillsweep orbits` (default: `path` with `-orbits` added, unless
    /// it is the spec's own command).
    pub orbits: Option<Spanned<String>>,
    /// Rows per Parquet row group (and per resume checkpoint).
    pub row_group: Option<Spanned<i64>>,
}
