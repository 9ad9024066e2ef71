//! `drillsweep orbits`: the branches of periodic orbits born at the Hopf points of an
//! `[orbits]` table ([`drillsweep_model::orbit`]), one row per orbit, with the special
//! points (Hopf, fold, period doubling, torus, grazing, stick touch) as rows of their
//! own. The Hopf points of a branch in W0 at each Omega0 are the exact ones of the lobe
//! diagram ([`drillsweep_model::lobes`]); along any other parameter they are found in
//! its window by [`drillsweep_model::hopf::hopf_points_along`], at each Omega0 with the
//! model's W0 (or at the model's W0 alone for a branch in Omega0). `on_boundary` is by
//! the exact count. Branches run in parallel on the [`Executor`]; the rows do not
//! depend on the number of threads.

pub mod settings;
mod table;

use crate::error::{Error, Result};
use crate::exec::Executor;
use crate::io::Metadata;
use crate::plan::Study;
use crate::shard::Shard;
use crate::sink::Sink;
use drillsweep_model::boundary::Direction;
use drillsweep_model::count::CountStats;
use drillsweep_model::criticality::Criticality;
use drillsweep_model::hopf::{hopf_points_along, AlongOptions};
use drillsweep_model::lobes::{hopf_facts, LobeModel, LobeWindow};
use drillsweep_model::orbit::{continue_along, Branch, BranchEnd, OrbitError, Special};
use drillsweep_model::stability::{RootKind, StabilityOptions};
use drillsweep_model::{Galerkin, Parameter, Params};
pub use settings::{HopfChoice, OrbitsInput, OrbitsSettings};
use std::sync::Arc;
use std::time::Instant;
pub use table::{batch, schema};

/// `drillsweep orbits`: the spec's shared part and its `[orbits]` settings.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitsPlan {
    /// The spec's shared part (its grid only counts its points for the metadata).
    pub study: Study,
    /// What to continue.
    pub orbits: OrbitsSettings,
}

/// A Hopf point a branch starts from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfStart {
    /// Top-drive speed (rad/s).
    pub omega0: f64,
    /// The exact `W0*` (N); on a branch in another parameter, the W0 it is at.
    pub w0: f64,
    /// The exact Hopf value of the continued parameter (its unit): `w0` on a branch in
    /// W0, `omega0` on one in Omega0.
    pub value: f64,
    /// The exact crossing frequency (rad/s).
    pub omega: f64,
    /// Axial or torsional.
    pub kind: RootKind,
    /// As the continued parameter grows.
    pub direction: Direction,
    /// Every other root stable (exact count).
    pub on_boundary: Option<bool>,
}

/// One branch with the Hopf point it started from.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchRun {
    /// The parameter continued.
    pub parameter: Parameter,
    /// Where it started.
    pub hopf: HopfStart,
    /// The branch.
    pub branch: Branch,
}

/// The range of the continued parameter (W0 by default) at one Omega0 where stable
/// steady drilling coexists with a stable cycle: from the fold of a subcritical branch
/// to its Hopf point. Values in the parameter's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bistable {
    /// The parameter continued.
    pub parameter: Parameter,
    /// Top-drive speed (rad/s) of the Hopf point.
    pub omega0: f64,
    /// Weight on bit (N) of the Hopf point.
    pub w0: f64,
    /// The fold.
    pub fold: f64,
    /// The Hopf point of the Galerkin ODE: with `fold`, the range of that ODE.
    pub hopf: f64,
    /// The Hopf point of the exact delay equation, which the Galerkin one converges to
    /// as N grows.
    pub exact_hopf: f64,
}

/// What `orbits` computed.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitsSummary {
    /// Branches started.
    pub branches: usize,
    /// Rows written.
    pub rows: usize,
    /// The parameter continued.
    pub parameter: Parameter,
    /// Per branch: Omega0 (rad/s), the Hopf point's value of the continued parameter
    /// (W0 in N by default), and which of grazing and stick touch came first (`None`
    /// when the branch ended before either).
    pub first_touch: Vec<(f64, f64, Option<Special>)>,
    /// The bistable ranges found.
    pub bistable: Vec<Bistable>,
    /// Branches that ended on a failure (see the `end` column).
    pub failed: usize,
    /// Samples of the window that the search for Hopf points along a parameter other
    /// than W0 skipped, of `scan` per line ([`drillsweep_model::hopf::AlongStats`]).
    pub skipped_samples: u32,
    /// Wall time (s).
    pub seconds: f64,
}

/// The Hopf points of `plan` at each Omega0, in Omega0 order then by the continued
/// parameter's value.
pub fn hopf_starts(plan: &OrbitsPlan) -> Vec<HopfStart> {
    hopf_scan(plan).0
}

/// [`hopf_starts`], and the samples of the window that the search along a parameter
/// other than W0 skipped (0 along W0; see [`drillsweep_model::hopf::AlongStats`]).
pub fn hopf_scan(plan: &OrbitsPlan) -> (Vec<HopfStart>, u32) {
    let o = &plan.orbits;
    if o.parameter != Parameter::W0 {
        return starts_along(plan);
    }
    let model = LobeModel::new(&plan.study.base);
    // `on_boundary` with the stability verdict's default real-part tolerance (1/s).
    let tolerance = StabilityOptions::default().tolerance;
    let mut out = Vec::new();
    for &om in &o.omega0 {
        let win = LobeWindow {
            omega0: (om, om),
            w0: o.branch.window,
            resolution: crate::settings::DEFAULT_LOBE_RESOLUTION,
        };
        let mut here: Vec<HopfStart> = model
            .trace(&win, &[om])
            .iter()
            .flat_map(|l| l.samples.iter())
            .map(|s| {
                let mut st = CountStats::default();
                let f = hopf_facts(&model, s.omega0, s.w0, s.omega, tolerance, &mut st);
                HopfStart {
                    omega0: s.omega0,
                    w0: s.w0,
                    value: s.w0,
                    omega: s.omega,
                    kind: f.kind,
                    direction: f.direction,
                    on_boundary: f.on_boundary,
                }
            })
            .filter(|h| o.hopf == HopfChoice::All || h.on_boundary == Some(true))
            .collect();
        here.sort_by(|a, b| a.w0.total_cmp(&b.w0).then(a.omega.total_cmp(&b.omega)));
        out.extend(here);
    }
    (out, 0)
}

/// The parameter sets a branch in a parameter other than W0 starts from: the model's
/// at each Omega0, or the model's alone for a branch in Omega0.
pub(crate) fn lines(plan: &OrbitsPlan) -> Vec<Params> {
    let base = plan.study.base;
    if plan.orbits.parameter.name() == "omega0" {
        return vec![base];
    }
    plan.orbits
        .omega0
        .iter()
        .map(|&omega0| Params { omega0, ..base })
        .collect()
}

/// [`hopf_scan`] along a parameter other than W0 (module docs).
fn starts_along(plan: &OrbitsPlan) -> (Vec<HopfStart>, u32) {
    let o = &plan.orbits;
    let opts = AlongOptions {
        scan: o.scan,
        tolerance: StabilityOptions::default().tolerance,
        ..AlongOptions::default()
    };
    let (mut out, mut skipped) = (Vec::new(), 0);
    for line in lines(plan) {
        let (found, stats) = hopf_points_along(&line, o.parameter, o.branch.window, &opts);
        skipped += stats.skipped;
        out.extend(
            found
                .iter()
                .map(|h| {
                    let at = o.parameter.set(&line, h.value);
                    HopfStart {
                        omega0: at.omega0,
                        w0: at.w0,
                        value: h.value,
                        omega: h.omega,
                        kind: h.facts.kind,
                        direction: h.facts.direction,
                        on_boundary: h.facts.on_boundary,
                    }
                })
                .filter(|h| o.hopf == HopfChoice::All || h.on_boundary == Some(true)),
        );
    }
    (out, skipped)
}

/// Every branch of `plan`, in the order of [`hopf_starts`].
pub fn branches(
    plan: &OrbitsPlan,
    exec: &Executor,
) -> std::result::Result<Vec<BranchRun>, OrbitError> {
    branches_from(plan, exec, hopf_starts(plan))
}

/// The branches of `plan` from `starts`, in their order.
fn branches_from(
    plan: &OrbitsPlan,
    exec: &Executor,
    starts: Vec<HopfStart>,
) -> std::result::Result<Vec<BranchRun>, OrbitError> {
    let galerkin = Arc::new(Galerkin::new(plan.orbits.modes));
    exec.observer().begin("branches", starts.len() as u64);
    let scratch = exec.scratch::<()>();
    let param = plan.orbits.parameter;
    let out = exec.map(&scratch, 0..starts.len() as u64, |_, i| {
        let h = starts[i as usize];
        let base = Params {
            omega0: h.omega0,
            w0: h.w0,
            ..plan.study.base
        };
        let b = continue_along(
            &base,
            &galerkin,
            param,
            (h.value, h.omega),
            &plan.orbits.branch,
        );
        b.map(|branch| BranchRun {
            parameter: param,
            hopf: h,
            branch,
        })
    });
    exec.observer().end();
    out.into_iter().collect()
}

/// The bistable range of a branch: from a Hopf point on the stability boundary (the
/// steady state stable on one side), subcritical (the cycle on that stable side), with a
/// fold after which the cycle is stable.
pub fn bistable(run: &BranchRun) -> Option<Bistable> {
    let b = &run.branch;
    if b.criticality.criticality != Some(Criticality::Subcritical)
        || run.hopf.on_boundary != Some(true)
    {
        return None;
    }
    let k = b.rows.iter().position(|r| r.special == Special::Fold)?;
    let after = b.rows.get(k + 1)?;
    after.stable.then_some(Bistable {
        parameter: run.parameter,
        omega0: run.hopf.omega0,
        w0: run.hopf.w0,
        fold: b.rows[k].value,
        hopf: b.criticality.value,
        exact_hopf: run.hopf.value,
    })
}

/// The file-level metadata of an orbits file: the study's, with `drillsweep.points`
/// the number of Omega0 values.
pub fn metadata(plan: &OrbitsPlan) -> Metadata {
    let mut meta = plan.study.metadata(Shard::WHOLE);
    meta.set(
        crate::io::metadata::POINTS,
        plan.orbits.omega0.len().to_string(),
    );
    meta
}

/// Computes the branches of `plan` on `exec` and writes them to `sink` as one batch.
pub fn run(plan: &OrbitsPlan, exec: &Executor, sink: &mut dyn Sink) -> Result<OrbitsSummary> {
    let t = Instant::now();
    let meta = metadata(plan);
    let schema = schema(&meta, plan.orbits.parameter);
    let (starts, skipped_samples) = hopf_scan(plan);
    let runs = branches_from(plan, exec, starts)?;
    sink.open(&schema, &meta)?;
    let b =
        batch(&runs, plan.orbits.modes, schema).map_err(|e| Error::arrow(&plan.study.output, e))?;
    sink.write(0, &b, false)?;
    sink.finish()?;
    let first_touch = runs
        .iter()
        .map(|r| {
            let touch = r
                .branch
                .rows
                .iter()
                .map(|o| o.special)
                .find(|s| matches!(s, Special::Grazing | Special::StickTouch));
            (r.hopf.omega0, r.hopf.value, touch)
        })
        .collect();
    let failed = runs
        .iter()
        .filter(|r| {
            !matches!(
                r.branch.end,
                BranchEnd::Grazing
                    | BranchEnd::StickTouch
                    | BranchEnd::MaxPoints
                    | BranchEnd::LeftRange
                    | BranchEnd::Stopped
            )
        })
        .count();
    Ok(OrbitsSummary {
        parameter: plan.orbits.parameter,
        branches: runs.len(),
        rows: b.num_rows(),
        first_touch,
        bistable: runs.iter().filter_map(bistable).collect(),
        failed,
        skipped_samples,
        seconds: t.elapsed().as_secs_f64(),
    })
}
