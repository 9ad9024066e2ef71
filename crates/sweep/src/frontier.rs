//! `drillsweep frontier`: the line in W0 that separates one first event from another
//! (bounce first / stick first / none), refined by bisection with the simulation.
//!
//! The grid is simulated first; then, between neighbouring points along the W0 axis
//! whose outcomes differ, the bracket is halved with a simulation at its midpoint until
//! it is narrower than `[frontier].tolerance` (N). Where the midpoint shows a third
//! outcome, the bracket follows the low side (so every row brackets exactly one change).

use crate::error::Result;
use crate::io::{write_file, Metadata};
use crate::plan::FrontierPlan;
use crate::progress::Progress;
use crate::runner::pool;
use crate::shard::Shard;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use drillsweep_model::simulate::{SimOptions, Simulator};
use drillsweep_model::{Galerkin, Model, Params};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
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
#[derive(Debug, Clone)]
pub struct FrontierSummary {
    /// The file written.
    pub output: PathBuf,
    /// Grid points simulated.
    pub grid_points: u64,
    /// Frontier points found.
    pub points: usize,
    /// Wall time (s).
    pub seconds: f64,
}

struct Ctx<'a> {
    plan: &'a FrontierPlan,
    galerkin: HashMap<usize, Arc<Galerkin>>,
    opts: SimOptions,
}

impl Ctx<'_> {
    /// The outcome at `params` (`invalid_params` when they are not valid, `error` when
    /// the run cannot start).
    fn outcome(
        &self,
        sims: &mut HashMap<usize, Simulator>,
        modes: usize,
        params: Params,
    ) -> &'static str {
        let Ok(m) = Model::new(params, self.galerkin[&modes].clone()) else {
            return "invalid_params";
        };
        let sim = sims.entry(modes).or_insert_with(|| Simulator::new(modes));
        let pert = &self.plan.simulation.perturbation;
        match sim.run(&m, pert, &self.opts, None) {
            Ok(r) => r.outcome.as_str(),
            Err(_) => "error",
        }
    }
}

fn comparable(o: &str) -> bool {
    !matches!(o, "invalid_params" | "error")
}

/// Every frontier point of the plan, ordered like the grid.
pub fn frontier(
    plan: &FrontierPlan,
    threads: Option<usize>,
    progress: bool,
) -> Result<Vec<FrontierPoint>> {
    let (study, tol, w_axis) = (&plan.study, plan.tolerance, plan.w_axis);
    let cx = Ctx {
        plan,
        galerkin: study
            .grid
            .modes
            .iter()
            .map(|&n| (n, Arc::new(Galerkin::new(n))))
            .collect(),
        opts: plan.simulation.options,
    };
    let pool = pool(threads)?;
    let total = study.grid.len();
    let bar = Progress::new(total, progress);
    // 1. The grid's outcomes, in point order.
    let outcomes: Vec<&'static str> = pool.install(|| {
        (0..total)
            .into_par_iter()
            .map_init(HashMap::new, |sims, id| {
                let p = study.grid.point(id, &study.base);
                bar.advance(1);
                cx.outcome(sims, p.modes, p.params)
            })
            .collect()
    });
    bar.finish();
    // 2. Neighbours along W0: ids differ by the product of the faster axes' lengths.
    let stride: u64 = study.grid.axes[w_axis + 1..]
        .iter()
        .map(|a| a.values.len() as u64)
        .product();
    let nw = study.grid.axes[w_axis].values.len() as u64;
    let mut brackets = Vec::new();
    for id in 0..total {
        let k = (id / stride) % nw;
        if k + 1 >= nw {
            continue;
        }
        let (a, b) = (outcomes[id as usize], outcomes[(id + stride) as usize]);
        if a != b && comparable(a) && comparable(b) {
            brackets.push((id, id + stride));
        }
    }
    // 3. Bisection, in parallel over brackets.
    let points: Vec<FrontierPoint> = pool.install(|| {
        brackets
            .par_iter()
            .map_init(HashMap::new, |sims, &(lo_id, hi_id)| {
                let lo = study.grid.point(lo_id, &study.base);
                let hi = study.grid.point(hi_id, &study.base);
                let (mut wl, mut wh) = (lo.params.w0, hi.params.w0);
                let ol = outcomes[lo_id as usize];
                let mut oh = outcomes[hi_id as usize];
                let mut n = 0;
                while (wh - wl).abs() > tol && n < 200 {
                    let wm = 0.5 * (wl + wh);
                    let om = cx.outcome(
                        sims,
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
            })
            .collect()
    });
    Ok(points)
}

/// The Arrow batch of frontier points: `omega0`, `w0_low`, `w0_high`, `outcome_low`,
/// `outcome_high`, `modes`, every other swept parameter, and `simulations`.
pub fn batch(plan: &FrontierPlan, points: &[FrontierPoint], meta: &Metadata) -> RecordBatch {
    let others: Vec<&'static str> = plan
        .study
        .grid
        .axis_names()
        .into_iter()
        .filter(|n| *n != "w0" && *n != "omega0")
        .collect();
    let f = |n: &str, t: DataType| Field::new(n, t, false);
    let mut fields = vec![
        f("omega0", DataType::Float64),
        f("w0_low", DataType::Float64),
        f("w0_high", DataType::Float64),
        f("outcome_low", DataType::Utf8),
        f("outcome_high", DataType::Utf8),
        f("modes", DataType::UInt32),
    ];
    for o in &others {
        fields.push(f(o, DataType::Float64));
    }
    fields.push(f("simulations", DataType::UInt32));
    let schema = Arc::new(Schema::new_with_metadata(fields, meta.to_map()));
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
    for o in &others {
        cols.push(Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.params.get(o).unwrap_or(f64::NAN)),
        )));
    }
    cols.push(Arc::new(UInt32Array::from_iter_values(
        points.iter().map(|p| p.simulations),
    )));
    RecordBatch::try_new(schema, cols).expect("columns match the schema")
}

/// Runs the frontier search and writes it to `output` (default: the plan's path).
pub fn run(
    plan: &FrontierPlan,
    output: Option<PathBuf>,
    threads: Option<usize>,
    progress: bool,
) -> Result<FrontierSummary> {
    let t = Instant::now();
    let pts = frontier(plan, threads, progress)?;
    let output = output.unwrap_or_else(|| plan.study.output.clone());
    let meta = plan.study.metadata(Shard::WHOLE);
    let b = batch(plan, &pts, &meta);
    write_file(&output, b.schema(), &meta, &[b])?;
    Ok(FrontierSummary {
        output,
        grid_points: plan.study.grid.len(),
        points: pts.len(),
        seconds: t.elapsed().as_secs_f64(),
    })
}
