//! Running a [`Plan`]: every point of the grid (or of one shard), in parallel with
//! rayon, streamed to Parquet one chunk (row group) at a time.
//!
//! Determinism: every point is computed independently, sequentially inside its rayon
//! task (faer runs with `Par::Seq`), and rows are collected in point order. The same
//! plan therefore gives identical rows, bit for bit, for any number of threads.

use crate::error::{Error, Result};
use crate::io::{fingerprint, Checkpoints, ParquetFile, RowGroups};
use crate::plan::SweepPlan;
use crate::progress::Progress;
use crate::row::{Layout, Row, SimulationCols, StabilityCols, Status};
use crate::shard::Shard;
use drillsweep_model::simulate::{EventKind, Outcome, Simulator};
use drillsweep_model::stability::{StabilityStatus, Workspace};
use drillsweep_model::{Galerkin, Model};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Reuse the finished chunks of an interrupted run.
    pub resume: bool,
    /// Show a progress bar (when stderr is a terminal).
    pub progress: bool,
    /// The share of the grid to run.
    pub shard: Shard,
    /// Where to write; `None` uses the plan's output path.
    pub output: Option<PathBuf>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            threads: None,
            resume: false,
            progress: false,
            shard: Shard::WHOLE,
            output: None,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The file written.
    pub output: PathBuf,
    /// Points in the file.
    pub points: u64,
    /// Rows with status `ok`.
    pub ok: u64,
    /// Rows with status `invalid_params`.
    pub invalid: u64,
    /// Rows with status `failed`.
    pub failed: u64,
    /// Stable points (with stability on).
    pub stable: u64,
    /// Chunks taken from an interrupted run's checkpoints.
    pub reused_chunks: u64,
    /// Chunks computed now.
    pub computed_chunks: u64,
    /// Wall time (s).
    pub seconds: f64,
    /// Threads used.
    pub threads: usize,
}

/// A rayon pool of `threads` workers (default: every core).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Flag {
            flag: "--threads",
            value: threads.to_string(),
            rule: format!("cannot start the thread pool: {e}"),
        })
}

/// Per-thread buffers: one stability workspace and one simulator per N.
#[derive(Default)]
struct Buffers {
    stability: HashMap<usize, Workspace>,
    simulators: HashMap<usize, Simulator>,
}

thread_local! {
    // One set of buffers per worker thread of the run's pool (the pool, and with it
    // these, lives as long as one run).
    static BUFFERS: std::cell::RefCell<Buffers> = std::cell::RefCell::new(Buffers::default());
}

/// Computes one grid point.
fn compute(
    plan: &SweepPlan,
    galerkin: &HashMap<usize, Arc<Galerkin>>,
    buf: &mut Buffers,
    id: u64,
) -> Row {
    let gp = plan.study.grid.point(id, &plan.study.base);
    let g = galerkin[&gp.modes].clone();
    let model = match Model::new(gp.params, g) {
        Ok(m) => m,
        Err(e) => {
            return Row {
                point_id: id,
                status: Status::InvalidParams,
                message: Some(e.to_string()),
                steady: None,
                stability: None,
                simulation: None,
            }
        }
    };
    let d = &model.derived;
    let mut row = Row {
        point_id: id,
        status: Status::Ok,
        message: None,
        steady: Some((d.d0, d.phi_s, d.tau0)),
        stability: None,
        simulation: None,
    };
    if let Some(opts) = plan.analyses.stability() {
        let ws = buf
            .stability
            .entry(gp.modes)
            .or_insert_with(|| Workspace::new(gp.modes));
        let s = ws.analyze(&model, opts);
        let rm = s.rightmost;
        let verdict = s.status == StabilityStatus::Converged;
        row.stability = Some(StabilityCols {
            status: s.status.as_str(),
            stable: verdict.then_some(s.stable),
            n_unstable: verdict.then_some(s.n_unstable as u32),
            spectral_abscissa: verdict.then_some(s.spectral_abscissa),
            rightmost_re: rm.map(|r| r.re),
            rightmost_im: rm.map(|r| r.im),
            rightmost_kind: rm.map(|r| r.kind.as_str()),
            rightmost_error: rm.map(|r| r.error),
            n_verified: s.n_verified as u32,
            n_spurious: s.n_spurious as u32,
            n_unstable_exact: s.n_unstable_exact.map(|n| n as u32),
            certified: s.certified,
        });
        if !verdict {
            row.status = Status::Failed;
            let why = crate::report::stability_message(&s).unwrap_or_default();
            row.message = Some(format!("stability: {}: {why}", s.status.as_str()));
        }
    }
    if let Some(sim) = plan.analyses.simulation() {
        let simulator = buf
            .simulators
            .entry(gp.modes)
            .or_insert_with(|| Simulator::new(gp.modes));
        match simulator.run(&model, &sim.perturbation, &sim.options, None) {
            Ok(r) => {
                let ev = simulator.events();
                row.simulation = Some(SimulationCols {
                    outcome: r.outcome.as_str(),
                    first_bounce: r.first_bounce,
                    first_stick: r.first_stick,
                    n_events: ev.len() as u32,
                    n_bounces: ev.iter().filter(|e| e.kind == EventKind::Bounce).count() as u32,
                    termination: r.termination.as_str(),
                    steps: r.stats.accepted,
                    rejected_steps: r.stats.rejected,
                    rhs_calls: r.stats.rhs_calls,
                    t_end: r.termination.t(),
                });
                if r.outcome == Outcome::Failed || r.termination.is_failure() {
                    if row.status == Status::Ok {
                        row.status = Status::Failed;
                    }
                    let m = format!(
                        "simulation: {} at t = {} s",
                        r.termination.as_str(),
                        r.termination.t()
                    );
                    row.message = Some(match row.message.take() {
                        Some(prev) => format!("{prev}; {m}"),
                        None => m,
                    });
                }
            }
            Err(e) => {
                row.status = Status::Failed;
                let m = format!("simulation: {e}");
                row.message = Some(match row.message.take() {
                    Some(prev) => format!("{prev}; {m}"),
                    None => m,
                });
            }
        }
    }
    row
}

/// Runs `plan` (or one shard of it) and writes its Parquet file.
pub fn run(plan: &SweepPlan, opts: &RunOptions) -> Result<RunSummary> {
    let start = Instant::now();
    let study = &plan.study;
    let shard = opts.shard;
    let output = opts.output.clone().unwrap_or_else(|| study.output.clone());
    let total = shard.len(study.grid.len());
    let rg = study.row_group as u64;
    let n_chunks = total.div_ceil(rg);

    let galerkin: HashMap<usize, Arc<Galerkin>> = study
        .grid
        .modes
        .iter()
        .map(|&n| (n, Arc::new(Galerkin::new(n))))
        .collect();
    let meta = study.metadata(shard);
    let layout = Layout::new(plan, &meta);
    let hash = fingerprint(&shard.run_key(&study.source));
    let checkpoints = Checkpoints::open(&output, &hash, opts.resume)?;
    let mut file = ParquetFile::create(&output, layout.schema.clone(), &meta, RowGroups::PerWrite)?;

    let pool = pool(opts.threads)?;
    let threads = pool.current_num_threads();
    let progress = Progress::new(total, opts.progress);
    let mut sum = RunSummary {
        output: output.clone(),
        points: total,
        ok: 0,
        invalid: 0,
        failed: 0,
        stable: 0,
        reused_chunks: 0,
        computed_chunks: 0,
        seconds: 0.0,
        threads,
    };
    for c in 0..n_chunks {
        let lo = c * rg;
        let hi = ((c + 1) * rg).min(total);
        let batch = match checkpoints.load(c, (hi - lo) as usize) {
            Some(b) => {
                sum.reused_chunks += 1;
                arrow_array::RecordBatch::try_new(layout.schema.clone(), b.columns().to_vec())
                    .map_err(|e| {
                        Error::damaged(
                            &output,
                            format!("checkpoint {c} does not match this spec's columns: {e}"),
                        )
                    })?
            }
            None => {
                let rows: Vec<Row> = pool.install(|| {
                    (lo..hi)
                        .into_par_iter()
                        .map(|i| {
                            BUFFERS.with(|b| {
                                compute(plan, &galerkin, &mut b.borrow_mut(), shard.point_id(i))
                            })
                        })
                        .collect()
                });
                let b = layout.batch(&rows, study);
                checkpoints.store(c, &b)?;
                sum.computed_chunks += 1;
                b
            }
        };
        count(&batch, &mut sum);
        file.write(&batch)?;
        progress.advance(hi - lo);
    }
    file.finish()?;
    checkpoints.remove()?;
    progress.finish();
    sum.seconds = start.elapsed().as_secs_f64();
    Ok(sum)
}

fn count(batch: &arrow_array::RecordBatch, sum: &mut RunSummary) {
    use arrow_array::cast::AsArray;
    if let Some(col) = batch.column_by_name("status") {
        for s in col.as_string::<i32>().iter().flatten() {
            match s {
                "ok" => sum.ok += 1,
                "invalid_params" => sum.invalid += 1,
                _ => sum.failed += 1,
            }
        }
    }
    if let Some(col) = batch.column_by_name("stable") {
        sum.stable += col.as_boolean().iter().flatten().filter(|b| *b).count() as u64;
    }
}
