//! `drillsweep frontier`: the line in W0 that separates one first event from another
//! (bounce first / stick first / none), refined by bisection with the simulation.
//!
//! The grid is simulated first (by the [`Executor`]); then, between neighbouring points along the W0 axis
//! whose outcomes differ, the bracket is halved with a simulation at its midpoint until
//! it is narrower than `[frontier].tolerance` (N). Where the midpoint shows a third
//! outcome, the bracket follows the low side (so every row brackets exactly one change).

use crate::error::{Error, Result};
use crate::exec::Executor;
use crate::io::Metadata;
use crate::plan::FrontierPlan;
use crate::point::{galerkins, Buffers, Galerkins};
use crate::shard::Shard;
use crate::sink::Sink;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
use drillsweep_model::{Model, Params};
use std::sync::Arc;
use std::time::Instant;

/// One frontier point: a W0 bracket narrower than the tolerance with different
/// outcomes at its ends.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierPoint {
    /// Galerkin modes.
    pub modes: usize,
    /// The parameters of the line (every axis but W0 fixed), with `w0` = `w0_low`.
    pub params: Params,
    /// Low end of the bracket (N).
    pub w0_low: f64,
    /// High end of the bracket (N).
    pub w0_high: f64,
    /// Outcome at `w0_low`.
    pub outcome_low: &'static str,
    /// Outcome at `w0_high`.
    pub outcome_high: &'static str,
    /// Simulations spent on the bisection.
    pub simulations: u32,
}

/// What `frontier` computed.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierSummary {
    /// Grid points simulated.
    pub grid_points: u64,
    /// Grid points whose run gave an outcome.
    pub ok: u64,
    /// Grid points whose parameters are invalid (no run).
    pub invalid: u64,
    /// Grid points whose run could not start.
    pub failed: u64,
    /// Simulations spent on bisection, over all brackets.
    pub bisections: u64,
    /// Frontier points found.
    pub points: usize,
    /// Wall time (s).
    pub seconds: f64,
}

/// Bisection steps per bracket at most (far more than any tolerance needs).
const MAX_BISECTIONS: u32 = 200;

struct Ctx<'a> {
    plan: &'a FrontierPlan,
    galerkin: Galerkins,
}

impl Ctx<'_> {
    /// The outcome at `params` (`invalid_params` when they are not valid, `error` when
    /// the run cannot start).
    fn outcome(&self, buf: &mut Buffers, modes: usize, params: Params) -> &'static str {
        let Ok(m) = Model::new(params, self.galerkin[&modes].clone()) else {
            return "invalid_params";
        };
        let sim = &self.plan.simulation;
        match buf
            .simulator(modes)
            .run(&m, &sim.perturbation, &sim.options, None)
        {
            Ok(r) => r.outcome.as_str(),
            Err(_) => "error",
        }
    }

    /// Bisects the W0 bracket between grid points `lo_id` and `hi_id`.
    fn bisect(
        &self,
        buf: &mut Buffers,
        outcomes: &[&'static str],
        (lo_id, hi_id): (u64, u64),
    ) -> FrontierPoint {
        let study = &self.plan.study;
        let lo = study.grid.point(lo_id, &study.base);
        let hi = study.grid.point(hi_id, &study.base);
        let (mut wl, mut wh) = (lo.params.w0, hi.params.w0);
        let ol = outcomes[lo_id as usize];
        let mut oh = outcomes[hi_id as usize];
        let mut n = 0;
        while (wh - wl).abs() > self.plan.tolerance && n < MAX_BISECTIONS {
            let wm = 0.5 * (wl + wh);
            if wm <= wl.min(wh) || wm >= wl.max(wh) {
                // Neighbouring doubles: no narrower bracket exists.
                break;
            }
            let om = self.outcome(
                buf,
                lo.modes,
                Params {
                    w0: wm,
                    ..lo.params
                },
            );
            n += 1;
            if !comparable(om) {
                // The midpoint cannot be simulated: stop with the bracket so far.
                break;
            }
            if om == ol {
                wl = wm;
            } else {
                wh = wm;
                oh = om;
            }
        }
        FrontierPoint {
            modes: lo.modes,
            params: Params {
                w0: wl,
                ..lo.params
            },
            w0_low: wl,
            w0_high: wh,
            outcome_low: ol,
            outcome_high: oh,
            simulations: n,
        }
    }
}

fn comparable(o: &str) -> bool {
    !matches!(o, "invalid_params" | "error")
}

/// Neighbours along W0 with different comparable outcomes: their point ids differ by
/// the product of the faster axes' lengths.
fn brackets(plan: &FrontierPlan, outcomes: &[&'static str]) -> Vec<(u64, u64)> {
    let axes = &plan.study.grid.axes;
    let stride: u64 = axes[plan.w_axis + 1..]
        .iter()
        .map(|a| a.values.len() as u64)
        .product();
    let nw = axes[plan.w_axis].values.len() as u64;
    (0..outcomes.len() as u64)
        .filter(|id| (id / stride) % nw + 1 < nw)
        .filter(|&id| {
            let (a, b) = (outcomes[id as usize], outcomes[(id + stride) as usize]);
            a != b && comparable(a) && comparable(b)
        })
        .map(|id| (id, id + stride))
        .collect()
}

/// The outcome of every grid point, in point order (`invalid_params` and `error` for
/// the points without a run).
pub type Outcomes = Vec<&'static str>;

/// Every frontier point of the plan, sorted by N, the other swept parameters (in grid
/// order), `omega0`, then `w0_low`: each curve of the frontier in Omega0 order; and the
/// outcome of every grid point.
pub fn points(plan: &FrontierPlan, exec: &Executor) -> (Vec<FrontierPoint>, Outcomes) {
    let study = &plan.study;
    let cx = Ctx {
        plan,
        galerkin: galerkins(&study.grid.modes),
    };
    let scratch = exec.scratch::<Buffers>();
    let total = study.grid.len();
    exec.observer().begin("points", total);
    let outcomes = exec.map(&scratch, 0..total, |buf, id| {
        let p = study.grid.point(id, &study.base);
        cx.outcome(buf, p.modes, p.params)
    });
    exec.observer().end();
    let brackets = brackets(plan, &outcomes);
    exec.observer().begin("brackets", brackets.len() as u64);
    let mut points = exec.map(&scratch, 0..brackets.len() as u64, |buf, i| {
        cx.bisect(buf, &outcomes, brackets[i as usize])
    });
    exec.observer().end();
    let others = other_axes(plan);
    let key = |p: &FrontierPoint| {
        let mut k = vec![p.modes as f64];
        k.extend(others.iter().map(|o| p.params.get(o).unwrap_or(f64::NAN)));
        k.extend([p.params.omega0, p.w0_low]);
        k
    };
    points.sort_by(|a, b| {
        key(a)
            .iter()
            .zip(key(b).iter())
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    (points, outcomes)
}

/// The swept parameters of a frontier file besides `w0` and `omega0`.
fn other_axes(plan: &FrontierPlan) -> Vec<&'static str> {
    plan.study
        .grid
        .axis_names()
        .into_iter()
        .filter(|n| *n != "w0" && *n != "omega0")
        .collect()
}

/// The schema of a frontier file: `omega0`, `w0_low`, `w0_high`, `outcome_low`,
/// `outcome_high`, `modes`, every other swept parameter, and `simulations`.
pub fn schema(plan: &FrontierPlan, meta: &Metadata) -> SchemaRef {
    let f = |n: &str, t: DataType| Field::new(n, t, false);
    let mut fields = vec![
        f(crate::columns::OMEGA0, DataType::Float64),
        f(crate::columns::W0_LOW, DataType::Float64),
        f(crate::columns::W0_HIGH, DataType::Float64),
        f(crate::columns::OUTCOME_LOW, DataType::Utf8),
        f(crate::columns::OUTCOME_HIGH, DataType::Utf8),
        f(crate::columns::MODES, DataType::UInt32),
    ];
    for o in &other_axes(plan) {
        fields.push(f(o, DataType::Float64));
    }
    fields.push(f("simulations", DataType::UInt32));
    Arc::new(Schema::new_with_metadata(fields, meta.to_map()))
}

/// The Arrow batch of frontier points in `schema`.
pub fn batch(
    plan: &FrontierPlan,
    points: &[FrontierPoint],
    schema: SchemaRef,
) -> std::result::Result<RecordBatch, ArrowError> {
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.params.omega0),
        )),
        Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.w0_low),
        )),
        Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.w0_high),
        )),
        Arc::new(StringArray::from_iter_values(
            points.iter().map(|p| p.outcome_low),
        )),
        Arc::new(StringArray::from_iter_values(
            points.iter().map(|p| p.outcome_high),
        )),
        Arc::new(UInt32Array::from_iter_values(
            points.iter().map(|p| p.modes as u32),
        )),
    ];
    for o in &other_axes(plan) {
        cols.push(Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.params.get(o).unwrap_or(f64::NAN)),
        )));
    }
    cols.push(Arc::new(UInt32Array::from_iter_values(
        points.iter().map(|p| p.simulations),
    )));
    RecordBatch::try_new(schema, cols)
}

/// Runs the frontier search of `plan` on `exec` and writes it to `sink` as one batch.
pub fn run(plan: &FrontierPlan, exec: &Executor, sink: &mut dyn Sink) -> Result<FrontierSummary> {
    let t = Instant::now();
    let meta = plan.study.metadata(Shard::WHOLE);
    let schema = schema(plan, &meta);
    sink.open(&schema, &meta)?;
    let (pts, outcomes) = points(plan, exec);
    let b = batch(plan, &pts, schema).map_err(|e| Error::arrow(&plan.study.output, e))?;
    sink.write(0, &b, false)?;
    sink.finish()?;
    let count = |o: &str| outcomes.iter().filter(|x| **x == o).count() as u64;
    let (invalid, failed) = (count("invalid_params"), count("error"));
    Ok(FrontierSummary {
        grid_points: plan.study.grid.len(),
        ok: outcomes.len() as u64 - invalid - failed,
        invalid,
        failed,
        bisections: pts.iter().map(|p| p.simulations as u64).sum(),
        points: pts.len(),
        seconds: t.elapsed().as_secs_f64(),
    })
}
