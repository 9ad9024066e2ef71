//! Running a [`Plan`]: every point of the grid (or of one shard), in parallel with
//! rayon, streamed to Parquet one chunk (row group) at a time.
//!
//! Determinism: every point is computed independently, sequentially inside its rayon
//! task (faer runs with `Par::Seq`), and rows are collected in point order. The same
//! plan therefore gives identical rows, bit for bit, for any number of threads.

use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::row::{Layout, Row, SimulationCols, StabilityCols, Status};
use crate::sink::{fingerprint, AtomicParquet, Checkpoints};
use crate::spec::Plan;
use drillsweep_model::simulate::{EventKind, Outcome, SimOptions, Simulator};
use drillsweep_model::stability::{StabilityStatus, Workspace};
use drillsweep_model::{Galerkin, Model};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// A deterministic share of a grid: the points with `id % count == index`.
/// Interleaving keeps shares balanced when the cost varies along any axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0 <= index < count`.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole grid.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Number of the grid's `total` points in this shard.
    pub fn len(&self, total: u64) -> u64 {
        if total > self.index {
            (total - self.index).div_ceil(self.count)
        } else {
            0
        }
    }

    /// Whether the shard is empty for a grid of `total` points.
    pub fn is_empty(&self, total: u64) -> bool {
        self.len(total) == 0
    }

    /// The point id of this shard's `i`-th point.
    pub fn point_id(&self, i: u64) -> u64 {
        self.index + i * self.count
    }
}

/// The file name of a shard inside its dataset directory: `part-K-of-N.parquet`.
pub fn part_file_name(shard: Shard) -> String {
    format!("part-{}-of-{}.parquet", shard.index, shard.count)
}

/// The dataset directory of a sharded run whose whole-run file is `output`: the path
/// without its extension (`results/ci-small.parquet` -> `results/ci-small/`).
pub fn shard_dir(output: &Path) -> PathBuf {
    output.with_extension("")
}

/// Where a shard of a run whose whole-run file is `output` is written:
/// `<shard_dir>/part-K-of-N.parquet`.
pub fn shard_output(output: &Path, shard: Shard) -> PathBuf {
    shard_dir(output).join(part_file_name(shard))
}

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

/// The file-level metadata of a plan's output: the spec as TOML, the resolved base
/// parameters (JSON), the drillsweep version, the git revision when known, and a hash
/// of the spec (used to match checkpoints and shards).
pub fn metadata(plan: &Plan, shard: Shard) -> Vec<(String, String)> {
    let params: BTreeMap<&str, f64> = plan.base.entries().into_iter().collect();
    let mut m = vec![
        ("drillsweep.name".to_string(), plan.name.clone()),
        ("drillsweep.spec".to_string(), plan.source.clone()),
        (
            "drillsweep.spec_hash".to_string(),
            fingerprint(&plan.source),
        ),
        (
            "drillsweep.params".to_string(),
            serde_json::to_string(&params).unwrap_or_default(),
        ),
        (
            "drillsweep.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("drillsweep.points".to_string(), plan.grid.len().to_string()),
    ];
    let rev = env!("DRILLSWEEP_GIT_REV");
    if !rev.is_empty() {
        m.push(("drillsweep.git_revision".to_string(), rev.to_string()));
    }
    if shard != Shard::WHOLE {
        m.push((
            "drillsweep.shard".to_string(),
            format!("{}/{}", shard.index, shard.count),
        ));
    }
    m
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
    plan: &Plan,
    galerkin: &HashMap<usize, Arc<Galerkin>>,
    buf: &mut Buffers,
    id: u64,
) -> Row {
    let gp = plan.grid.point(id, &plan.base);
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
    if let Some(opts) = &plan.stability {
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
    if let Some(sim) = &plan.simulation {
        let simulator = buf
            .simulators
            .entry(gp.modes)
            .or_insert_with(|| Simulator::new(gp.modes));
        let opts = SimOptions {
            horizon: sim.horizon,
            rtol: sim.rtol,
            method: sim.method,
            ..SimOptions::default()
        };
        match simulator.run(&model, &sim.perturbation, &opts, None) {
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
pub fn run(plan: &Plan, opts: &RunOptions) -> Result<RunSummary> {
    let start = Instant::now();
    let shard = opts.shard;
    let output = opts.output.clone().unwrap_or_else(|| plan.output.clone());
    let total = shard.len(plan.grid.len());
    let rg = plan.row_group as u64;
    let n_chunks = total.div_ceil(rg);

    let galerkin: HashMap<usize, Arc<Galerkin>> = plan
        .grid
        .modes
        .iter()
        .map(|&n| (n, Arc::new(Galerkin::new(n))))
        .collect();
    let meta = metadata(plan, shard);
    let layout = Layout::new(plan, meta.iter().cloned().collect());
    let hash = fingerprint(&format!("{}\n{:?}", plan.source, shard));
    let checkpoints = Checkpoints::open(&output, &hash, opts.resume)?;
    let mut file = AtomicParquet::create(&output, layout.schema.clone(), &meta)?;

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
                    .map_err(|e| Error::Parquet {
                        path: output.clone(),
                        message: format!("checkpoint {c} does not match this spec's columns: {e}"),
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
                let b = layout.batch(&rows, &plan.grid, plan);
                checkpoints.store(c, &b)?;
                sum.computed_chunks += 1;
                b
            }
        };
        count(&batch, &mut sum);
        file.write_row_group(&batch)?;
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
