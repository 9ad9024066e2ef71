//! `drillsweep orbits`: the branches of periodic orbits born at the Hopf points of an
//! `[orbits]` table ([`drillsweep_model::orbit`]), one row per orbit, with the special
//! points (Hopf, fold, period doubling, torus, grazing, stick touch) as rows of their
//! own. The Hopf points at each Omega0 are the exact ones of the lobe diagram
//! ([`drillsweep_model::lobes`]), with `on_boundary` by the exact count. Branches run
//! in parallel on the [`Executor`]; the rows do not depend on the number of threads.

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
use drillsweep_model::lobes::{hopf_facts, LobeModel, LobeWindow};
use drillsweep_model::orbit::{continue_from_hopf, Branch, BranchEnd, OrbitError, Special};
use drillsweep_model::stability::{RootKind, StabilityOptions};
use drillsweep_model::Galerkin;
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
    /// The exact `W0*` (N).
    pub w0: f64,
    /// The exact crossing frequency (rad/s).
    pub omega: f64,
    /// Axial or torsional.
    pub kind: RootKind,
    /// As W0 grows.
    pub direction: Direction,
    /// Every other root stable (exact count).
    pub on_boundary: Option<bool>,
}

/// One branch with the Hopf point it started from.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchRun {
    /// Where it started.
    pub hopf: HopfStart,
    /// The branch.
    pub branch: Branch,
}

/// The W0 range at one Omega0 where stable steady drilling coexists with a stable
/// cycle: from the fold of a subcritical branch to its Hopf point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bistable {
    /// Top-drive speed (rad/s).
    pub omega0: f64,
    /// The fold (N).
    pub fold_w0: f64,
    /// The Hopf point of the Galerkin ODE (N): with `fold_w0`, the range of that ODE.
    pub hopf_w0: f64,
    /// The Hopf point of the exact delay equation (N), which the Galerkin one converges
    /// to as N grows.
    pub exact_hopf_w0: f64,
}

/// What `orbits` computed.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitsSummary {
    /// Branches started.
    pub branches: usize,
    /// Rows written.
    pub rows: usize,
    /// Per branch: Omega0 (rad/s), the Hopf point's W0 (N), and which of grazing and
    /// stick touch came first (`None` when the branch ended before either).
    pub first_touch: Vec<(f64, f64, Option<Special>)>,
    /// The bistable ranges found.
    pub bistable: Vec<Bistable>,
    /// Branches that ended on a failure (see the `end` column).
    pub failed: usize,
    /// Wall time (s).
    pub seconds: f64,
}

/// The Hopf points of `plan` at each Omega0, in Omega0 order then W0.
pub fn hopf_starts(plan: &OrbitsPlan) -> Vec<HopfStart> {
    let o = &plan.orbits;
    let model = LobeModel::new(&plan.study.base);
    // `on_boundary` with the stability verdict's default real-part tolerance (1/s).
    let tolerance = StabilityOptions::default().tolerance;
    let mut out = Vec::new();
    for &om in &o.omega0 {
        let win = LobeWindow {
            omega0: (om, om),
            w0: o.branch.w0_range,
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
    out
}

/// Every branch of `plan`, in the order of [`hopf_starts`].
pub fn branches(
    plan: &OrbitsPlan,
    exec: &Executor,
) -> std::result::Result<Vec<BranchRun>, OrbitError> {
    let starts = hopf_starts(plan);
    let galerkin = Arc::new(Galerkin::new(plan.orbits.modes));
    exec.observer().begin("branches", starts.len() as u64);
    let scratch = exec.scratch::<()>();
    let out = exec.map(&scratch, 0..starts.len() as u64, |_, i| {
        let h = starts[i as usize];
        let b = continue_from_hopf(
            &plan.study.base,
            &galerkin,
            h.omega0,
            h.w0,
            h.omega,
            &plan.orbits.branch,
        );
        b.map(|branch| BranchRun { hopf: h, branch })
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
        omega0: run.hopf.omega0,
        fold_w0: b.rows[k].w0,
        hopf_w0: b.criticality.w0,
        exact_hopf_w0: run.hopf.w0,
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
    let schema = schema(&meta);
    let runs = branches(plan, exec)?;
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
            (r.hopf.omega0, r.hopf.w0, touch)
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
        branches: runs.len(),
        rows: b.num_rows(),
        first_touch,
        bistable: runs.iter().filter_map(bistable).collect(),
        failed,
        seconds: t.elapsed().as_secs_f64(),
    })
}
