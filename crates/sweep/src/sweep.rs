//! `drillsweep run`: every point of a [`SweepPlan`]'s grid (or of one shard of it),
//! computed by the [`Executor`] one chunk (row group) at a time and handed to a
//! [`Sink`] in point order.
//!
//! Determinism: every point is computed independently (faer runs with `Par::Seq`
//! inside each task), and rows are assembled in point order, so the same plan gives
//! the same rows, bit for bit, for any number of threads. A resumed run takes the
//! finished chunks of an interrupted one from its sink's checkpoints; the chunks are
//! the same batches in the same order, so its file is byte-identical too.

use crate::error::{Error, Result};
use crate::exec::Executor;
use crate::io::fingerprint;
use crate::plan::SweepPlan;
use crate::point::{evaluate, galerkins, Buffers};
use crate::row::{Layout, Row};
use crate::shard::Shard;
use crate::sink::Sink;
use arrow_array::cast::AsArray;
use arrow_array::RecordBatch;
use std::time::Instant;

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepSummary {
    /// Points computed (those of the shard).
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

impl SweepPlan {
    /// The hash that matches an interrupted run's checkpoints to this plan and shard.
    pub fn run_hash(&self, shard: Shard) -> String {
        fingerprint(&shard.run_key(&self.study.source))
    }

    /// The layout of this plan's output, with the metadata of `shard` of it.
    pub fn layout(&self, shard: Shard) -> Layout {
        Layout::new(self, &self.study.metadata(shard))
    }
}

/// Runs `plan` (or one `shard` of it) on `exec`, writing every chunk to `sink`.
pub fn run(
    plan: &SweepPlan,
    shard: Shard,
    exec: &Executor,
    sink: &mut dyn Sink,
) -> Result<SweepSummary> {
    let start = Instant::now();
    let study = &plan.study;
    let total = shard.len(study.grid.len());
    let rg = study.row_group as u64;
    let meta = study.metadata(shard);
    let layout = Layout::new(plan, &meta);
    sink.open(&layout.schema, &meta)?;
    let galerkin = galerkins(&study.grid.modes);
    let scratch = exec.scratch::<Buffers>();
    let mut sum = SweepSummary {
        points: total,
        threads: exec.threads(),
        ..SweepSummary::default()
    };
    exec.observer().begin("points", total);
    for c in 0..total.div_ceil(rg) {
        let (lo, hi) = (c * rg, ((c + 1) * rg).min(total));
        let (batch, reused) = match sink.resume(c, (hi - lo) as usize)? {
            Some(b) => {
                exec.observer().advance(hi - lo);
                sum.reused_chunks += 1;
                (b, true)
            }
            None => {
                let rows: Vec<Row> = exec.map(&scratch, lo..hi, |buf, i| {
                    evaluate(plan, &galerkin, buf, shard.point_id(i))
                });
                sum.computed_chunks += 1;
                let b = layout
                    .batch(&rows, study)
                    .map_err(|e| Error::arrow(&study.output, e))?;
                (b, false)
            }
        };
        count(&batch, &mut sum);
        sink.write(c, &batch, reused)?;
    }
    sink.finish()?;
    exec.observer().end();
    sum.seconds = start.elapsed().as_secs_f64();
    Ok(sum)
}

fn count(batch: &RecordBatch, sum: &mut SweepSummary) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observer::NoProgress;
    use crate::sink::{MemorySink, ParquetSink};
    use crate::spec::Spec;

    const SPEC: &str = r#"
name = "t"
[axes]
w0 = [5e3, 30e3, 60e3]
omega0 = [4.0, 31.4]
modes = [4]
[stability]
[simulation]
horizon = 1.0
[output]
row_group = 4
"#;

    fn in_memory(plan: &SweepPlan, threads: usize, shard: Shard) -> (SweepSummary, MemorySink) {
        let exec = Executor::new(Some(threads), &NoProgress).unwrap();
        let mut sink = MemorySink::new();
        let s = run(plan, shard, &exec, &mut sink).unwrap();
        (s, sink)
    }

    #[test]
    fn memory_and_file_hold_the_same_rows_for_any_threads() {
        let plan = Spec::parse(SPEC).unwrap().sweep().unwrap();
        let (s1, m1) = in_memory(&plan, 1, Shard::WHOLE);
        let (s2, m2) = in_memory(&plan, 2, Shard::WHOLE);
        assert_eq!((s1.ok, s1.stable), (s2.ok, s2.stable));
        assert_eq!(m1.batches(), m2.batches());
        assert_eq!(
            (s1.points, s1.ok, s1.invalid, s1.computed_chunks),
            (6, 4, 2, 2)
        );
        assert_eq!(m1.rows(), 6);
        assert_eq!(m1.metadata(), &plan.study.metadata(Shard::WHOLE));
        let dir = std::env::temp_dir().join(format!("drillsweep-sweep-{}", std::process::id()));
        let path = dir.join("t.parquet");
        let exec = Executor::new(Some(2), &NoProgress).unwrap();
        let mut sink = ParquetSink::with_checkpoints(&path, plan.run_hash(Shard::WHOLE), false);
        run(&plan, Shard::WHOLE, &exec, &mut sink).unwrap();
        let back = crate::io::read_file(&path).unwrap();
        let columns =
            |b: &[RecordBatch]| -> Vec<_> { b.iter().map(|b| b.columns().to_vec()).collect() };
        assert_eq!(columns(&back.batches), columns(m1.batches()));
        assert_eq!(back.metadata, *m1.metadata());
        assert!(!crate::io::parts_dir(&path).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_shard_holds_its_share_of_the_points() {
        let plan = Spec::parse(SPEC).unwrap().sweep().unwrap();
        let shard = Shard { index: 1, count: 4 };
        let (s, m) = in_memory(&plan, 2, shard);
        assert_eq!(s.points, 2);
        let ids = m.batches()[0]
            .column(0)
            .as_primitive::<arrow_array::types::UInt64Type>();
        assert_eq!(ids.values(), &[1, 5]);
    }
}
