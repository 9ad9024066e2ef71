//! `drillsweep run`: every point of a [`SweepPlan`]'s grid (or of one shard of it),
//! computed by the [`Executor`] one chunk (row group) at a time and handed to a
//! [`Sink`] in point order.
//!
//! Determinism: every point is computed independently (faer runs with `Par::Seq`
//! inside each task), and rows are assembled in point order, so the same plan gives
//! the same rows, bit for bit, for any number of threads. A resumed run takes the
//! finished chunks of an interrupted one from its sink's checkpoints; the chunks are
//! the same batches in the same order, so its file is byte-identical too. A stored
//! chunk is reused only if it holds exactly the points of its chunk (and its sink found
//! it whole and of the same plan); any other is reported and computed again, so a
//! resumed file never has duplicate or missing points.

use crate::error::{Error, Result};
use crate::exec::Executor;
use crate::io::fingerprint;
use crate::plan::SweepPlan;
use crate::point::{evaluate, galerkins, Buffers};
use crate::row::{Layout, Row};
use crate::shard::Shard;
use crate::sink::{Sink, Stored};
use arrow_array::cast::AsArray;
use arrow_array::types::UInt64Type;
use arrow_array::{Array, RecordBatch};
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
    /// The hash that matches an interrupted run's checkpoints to this plan and shard:
    /// the [`fingerprint`] of [`SweepPlan::canonical`]. It depends on what the rows
    /// are computed from, not on the spec's text: a comment, the order of keys or
    /// `1e4` for `10000.0` change nothing.
    pub fn run_hash(&self, shard: Shard) -> String {
        fingerprint(&self.canonical(shard))
    }

    /// The hash checkpoints were matched by before [`SweepPlan::run_hash`]: of the
    /// spec's text and the shard. Interrupted runs may still hold it.
    pub fn legacy_run_hash(&self, shard: Shard) -> String {
        fingerprint(&shard.run_key(&self.study.source))
    }

    /// Everything the rows of `shard` and their chunks depend on, as canonical JSON:
    /// the base parameters, the grid, the chunk size, the analyses with all their
    /// options, the shard and the version of drillsweep. (Not the name, the output path
    /// or the spec's text: they go into the file's metadata, not into its rows.)
    pub fn canonical(&self, shard: Shard) -> String {
        let study = &self.study;
        let base: std::collections::BTreeMap<&str, f64> =
            study.base.entries().into_iter().collect();
        let axes: Vec<_> = study
            .grid
            .axes
            .iter()
            .map(|a| serde_json::json!({ "name": a.name, "values": a.values }))
            .collect();
        let stability = self.analyses.stability();
        let simulation = self
            .analyses
            .simulation()
            .map(|s| serde_json::json!({ "options": s.options, "perturbation": s.perturbation }));
        serde_json::json!({
            "canonical_plan": 1,
            "version": crate::io::metadata::THIS_VERSION,
            "shard": shard.to_string(),
            "base": base,
            "modes": study.grid.modes,
            "axes": axes,
            "row_group": study.row_group,
            "stability": stability,
            "simulation": simulation,
        })
        .to_string()
    }

    /// The layout of this plan's output, with the metadata of `shard` of it.
    pub fn layout(&self, shard: Shard) -> Layout {
        Layout::new(self, &self.study.metadata(shard))
    }
}

/// Why a reused chunk does not hold the points `lo..hi` of `shard`, if it does not.
fn wrong_ids(batch: &RecordBatch, shard: Shard, lo: u64, hi: u64) -> Option<String> {
    let Some(ids) = batch
        .column_by_name("point_id")
        .and_then(|c| c.as_primitive_opt::<UInt64Type>())
    else {
        return Some("it has no point_id column of unsigned integers".into());
    };
    if ids.null_count() > 0 {
        return Some("its point_id column has nulls".into());
    }
    (lo..hi)
        .zip(ids.values().iter())
        .find(|(i, &id)| shard.point_id(*i) != id)
        .map(|(i, &id)| {
            format!(
                "it holds point_id {id} where point {} belongs",
                shard.point_id(i)
            )
        })
}

/// The chunk `c` (rows `lo..hi`) of an interrupted run, if its checkpoint is sound;
/// a damaged or foreign one is reported to the observer (and recomputed).
fn reuse(
    sink: &mut dyn Sink,
    exec: &Executor,
    shard: Shard,
    (c, lo, hi): (u64, u64, u64),
) -> Result<Option<RecordBatch>> {
    let why = match sink.resume(c, (hi - lo) as usize)? {
        Stored::Missing => return Ok(None),
        Stored::Found(b) => match wrong_ids(&b, shard, lo, hi) {
            None => return Ok(Some(b)),
            Some(why) => why,
        },
        Stored::Rejected(why) => why,
    };
    exec.observer().notice(&format!(
        "checkpoint of chunk {c} (points {}..={}) not reused: {why}; computing it again",
        shard.point_id(lo),
        shard.point_id(hi - 1)
    ));
    Ok(None)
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
        let (batch, reused) = match reuse(sink, exec, shard, (c, lo, hi))? {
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
    fn the_run_hash_is_of_the_plan_not_of_the_text() {
        let hash = |text: &str| {
            let plan = Spec::parse(text).unwrap().sweep().unwrap();
            plan.run_hash(Shard::WHOLE)
        };
        let same = SPEC
            .replace("[stability]", "# a comment\n[stability]  # another")
            .replace("5e3, 30e3, 60e3", "5000, 30000.0, 6e4");
        assert_eq!(hash(SPEC), hash(&same));
        for changed in [
            SPEC.replace("60e3", "61e3"),
            SPEC.replace("horizon = 1.0", "horizon = 2.0"),
            SPEC.replace("row_group = 4", "row_group = 3"),
            SPEC.replace("modes = [4]", "modes = [5]"),
        ] {
            assert_ne!(hash(SPEC), hash(&changed), "{changed}");
        }
        let plan = Spec::parse(SPEC).unwrap().sweep().unwrap();
        assert_ne!(
            plan.run_hash(Shard::WHOLE),
            plan.run_hash(Shard { index: 0, count: 2 })
        );
    }

    /// Records the observer's notices.
    #[derive(Default)]
    struct Notices(std::sync::Mutex<Vec<String>>);
    impl crate::observer::Observer for Notices {
        fn notice(&self, message: &str) {
            self.0.lock().unwrap().push(message.to_string());
        }
    }

    fn ids_of(path: &std::path::Path) -> Vec<u64> {
        let back = crate::io::read_file(path).unwrap();
        back.batches
            .iter()
            .flat_map(|b| b.column(0).as_primitive::<UInt64Type>().values().to_vec())
            .collect()
    }

    #[test]
    fn a_foreign_or_damaged_checkpoint_is_recomputed_not_reused() {
        let plan = Spec::parse(SPEC).unwrap().sweep().unwrap();
        let dir = std::env::temp_dir().join(format!("drillsweep-chunks-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("t.parquet");
        let reference = dir.join("reference.parquet");
        let exec = Executor::new(Some(1), &NoProgress).unwrap();
        run(
            &plan,
            Shard::WHOLE,
            &exec,
            &mut ParquetSink::new(&reference),
        )
        .unwrap();
        // The checkpoints a killed run leaves: chunk 0 copied over chunk 1, and no
        // chunk 2 (6 points in chunks of 4 would be 2; take row_group 2 for 3).
        let plan = SweepPlan {
            study: crate::plan::Study {
                row_group: 2,
                ..plan.study.clone()
            },
            ..plan
        };
        let hash = plan.run_hash(Shard::WHOLE);
        let parts = crate::io::parts_dir(&path);
        let cp =
            crate::io::Checkpoints::open(&path, std::slice::from_ref(&hash), false, None).unwrap();
        let mut mem = MemorySink::new();
        run(&plan, Shard::WHOLE, &exec, &mut mem).unwrap();
        cp.store(0, &mem.batches()[0]).unwrap();
        cp.store(1, &mem.batches()[0]).unwrap();
        cp.store(2, &mem.batches()[2].slice(0, 1)).unwrap();
        let notices = Notices::default();
        let exec = Executor::new(Some(1), &notices).unwrap();
        let mut sink = ParquetSink::with_checkpoints(&path, hash, true);
        let s = run(&plan, Shard::WHOLE, &exec, &mut sink).unwrap();
        assert_eq!((s.reused_chunks, s.computed_chunks), (1, 2));
        assert_eq!(ids_of(&path), (0..6).collect::<Vec<u64>>());
        let notices = notices.0.into_inner().unwrap();
        assert_eq!(notices.len(), 2, "{notices:?}");
        assert!(
            notices[0].contains("chunk 1") && notices[0].contains("point_id 0 where point 2"),
            "{notices:?}"
        );
        assert!(notices[1].contains("holds 1 rows"), "{notices:?}");
        assert!(!parts.exists());
        // The same rows as an uninterrupted run (of another chunk size).
        let columns = |p: &std::path::Path| -> Vec<_> {
            let b = crate::io::read_file(p).unwrap().batches;
            arrow_select::concat::concat_batches(&b[0].schema(), &b)
                .unwrap()
                .columns()
                .to_vec()
        };
        assert_eq!(columns(&path), columns(&reference));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_run_killed_before_its_first_chunk_is_simply_started_again() {
        let plan = Spec::parse(SPEC).unwrap().sweep().unwrap();
        let dir = std::env::temp_dir().join(format!("drillsweep-empty-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("t.parquet");
        let hash = plan.run_hash(Shard::WHOLE);
        // What a kill before the first chunk leaves: a manifest, no chunk, a temporary.
        drop(
            crate::io::Checkpoints::open(&path, std::slice::from_ref(&hash), false, None).unwrap(),
        );
        std::fs::write(crate::io::tmp_path(&path), b"half").unwrap();
        let exec = Executor::new(Some(1), &NoProgress).unwrap();
        let mut sink = ParquetSink::with_checkpoints(&path, hash, false);
        let s = run(&plan, Shard::WHOLE, &exec, &mut sink).unwrap();
        assert_eq!(s.computed_chunks, 2);
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("t.parquet")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_run_leaves_no_empty_checkpoint_directory() {
        let plan = Spec::parse(SPEC).unwrap().sweep().unwrap();
        let dir = std::env::temp_dir().join(format!("drillsweep-failed-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("t.parquet");
        let mut sink = ParquetSink::with_checkpoints(&path, plan.run_hash(Shard::WHOLE), false);
        let layout = plan.layout(Shard::WHOLE);
        sink.open(&layout.schema, &plan.study.metadata(Shard::WHOLE))
            .unwrap();
        assert!(crate::io::parts_dir(&path).exists());
        drop(sink);
        assert!(!crate::io::parts_dir(&path).exists());
        assert!(!crate::io::tmp_path(&path).exists());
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
