//! `drillsweep merge`: joins a directory of shard files (`part-K-of-N.parquet`) into the
//! file a single-process run writes, byte for byte.
//!
//! Shard `K` of `N` holds the points with `id % N == K`, in point order, so row `i` of
//! the whole run is row `i / N` of shard `i % N`. The merge streams: it reads the shards
//! row group by row group, interleaves their rows ([`arrow_select::interleave`]) into
//! chunks of the plan's `row_group` rows (exactly the row groups of a whole run), and
//! writes them through [`ParquetFile`] with the whole run's schema and metadata. Memory
//! stays bounded by a few row groups per shard, whatever the size of the grid.

mod select;

use crate::error::{Error, Result};
use crate::io::metadata::{GIT_REVISION, OVERRIDES, SHARD, SPEC, SPEC_HASH, VERSION};
use crate::io::{fingerprint, Metadata, ParquetFile, RowGroups};
use crate::overrides::Overrides;
use crate::plan::SweepPlan;
use crate::row::Layout;
use crate::settings::{InvalidSetting, Setting};
use crate::shard::Shard;
use crate::spec::Spec;
use arrow_array::cast::AsArray;
use arrow_array::types::UInt64Type;
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReader;
use select::{scan, select, Candidate};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The default output of `drillsweep merge DIR`: `<DIR>.parquet` beside the directory.
pub fn default_output(dir: &Path) -> Result<PathBuf> {
    let named = |d: &Path| {
        d.file_name()
            .map(|n| d.with_file_name(format!("{}.parquet", n.to_string_lossy())))
    };
    if let Some(p) = named(dir) {
        return Ok(p);
    }
    // `.`, `..` or `/`: name it after the directory it really is.
    let abs = dir.canonicalize().map_err(|e| Error::io(dir, e))?;
    named(&abs).ok_or_else(|| {
        InvalidSetting::new(
            Setting::Output,
            "",
            format!(
                "{} has no name to derive `<DIR>.parquet` from: name the output file",
                dir.display()
            ),
        )
        .into()
    })
}

/// What `drillsweep merge` did.
#[derive(Debug, Clone)]
pub struct MergeSummary {
    /// The merged file.
    pub output: PathBuf,
    /// Number of shards merged.
    pub shards: u64,
    /// Rows (points) in the merged file.
    pub points: u64,
    /// Row groups written.
    pub row_groups: u64,
    /// Wall time (s).
    pub seconds: f64,
}

/// The metadata of the whole run that the shards are parts of: the plan's, with the
/// version and revision of the binary that computed the rows.
fn whole_metadata(plan: &SweepPlan, first: &Candidate) -> Metadata {
    plan.study.metadata_by(
        Shard::WHOLE,
        first.get(VERSION).unwrap_or_default(),
        first.get(GIT_REVISION),
    )
}

/// A shard file being read in order, one row group at a time.
struct Reader {
    path: PathBuf,
    inner: ParquetRecordBatchReader,
    batch: Option<RecordBatch>,
    pos: usize,
}

impl Reader {
    /// Opens shard `c` after checking that its metadata, columns and row count are
    /// those of its share of the run.
    fn open(
        c: &Candidate,
        plan: &SweepPlan,
        layout: &Layout,
        expected: &Metadata,
        rows: u64,
    ) -> Result<Reader> {
        let own = c.meta.without(SHARD);
        if own != *expected {
            let (o, e) = (own.entries(), expected.entries());
            let differs = e
                .iter()
                .chain(o.iter())
                .map(|(k, _)| k.as_str())
                .find(|k| own.get(k) != expected.get(k))
                .unwrap_or("(order)")
                .to_string();
            return Err(Error::damaged(
                &c.path,
                format!("its metadata {differs} differs from the run's: not a shard of this run"),
            ));
        }
        let b = crate::io::parquet::open(&c.path)?;
        let fields = |s: &arrow_schema::Schema| -> Vec<(String, DataType)> {
            s.fields()
                .iter()
                .map(|f| (f.name().clone(), f.data_type().clone()))
                .collect()
        };
        if fields(b.schema()) != fields(&layout.schema) {
            return Err(Error::damaged(
                &c.path,
                "its columns differ from those of its spec: not a shard of this run",
            ));
        }
        let have = b.metadata().file_metadata().num_rows();
        if have as u64 != rows {
            return Err(Error::damaged(
                &c.path,
                format!(
                    "holds {have} rows, but its shard of the {} points has {rows}: the file is incomplete or damaged",
                    plan.study.grid.len()
                ),
            ));
        }
        let inner = b
            .with_batch_size(plan.study.row_group.max(1))
            .build()
            .map_err(|e| Error::parquet(&c.path, e))?;
        Ok(Reader {
            path: c.path.clone(),
            inner,
            batch: None,
            pos: 0,
        })
    }

    /// The next `n` rows, as slices of the file's batches.
    fn take(&mut self, mut n: usize, into: &mut Vec<RecordBatch>) -> Result<()> {
        while n > 0 {
            let avail = self.batch.as_ref().map_or(0, |b| b.num_rows() - self.pos);
            if avail == 0 {
                let next = self
                    .inner
                    .next()
                    .ok_or_else(|| Error::damaged(&self.path, "ends before its last row"))?;
                self.batch = Some(next.map_err(|e| Error::arrow(&self.path, e))?);
                self.pos = 0;
                continue;
            }
            let k = avail.min(n);
            if let Some(b) = &self.batch {
                into.push(b.slice(self.pos, k));
            }
            self.pos += k;
            n -= k;
        }
        Ok(())
    }
}

/// Rows of the whole run as pieces of shard batches, and for each row in order the
/// (piece, row) it comes from: the input of [`arrow_select::interleave`].
type Gathered = (Vec<RecordBatch>, Vec<(usize, usize)>);

/// Rows `lo..hi` of the whole run from the shard readers.
fn gather(readers: &mut [Reader], lo: u64, hi: u64) -> Result<Gathered> {
    let n = readers.len() as u64;
    let mut parts: Vec<RecordBatch> = Vec::new();
    // (part, row) of each shard's rows in this chunk, in order.
    let mut of_shard: Vec<Vec<(usize, usize)>> = Vec::with_capacity(readers.len());
    for (s, r) in readers.iter_mut().enumerate() {
        let shard = Shard {
            index: s as u64,
            count: n,
        };
        let count = shard.len(hi) - shard.len(lo);
        let before = parts.len();
        r.take(count as usize, &mut parts)?;
        let mut v = Vec::with_capacity(count as usize);
        for (p, b) in parts[before..].iter().enumerate() {
            v.extend((0..b.num_rows()).map(|row| (before + p, row)));
        }
        of_shard.push(v);
    }
    // Row i of the whole run is row i / n of shard i % n.
    let idx = (lo..hi)
        .map(|i| of_shard[(i % n) as usize][((i - lo) / n) as usize])
        .collect();
    Ok((parts, idx))
}

/// Checks that `batch` holds the points `lo..` in order; names the shard that does not.
fn check_ids(batch: &RecordBatch, lo: u64, shards: &[(Shard, Candidate)]) -> Result<()> {
    let ids = batch.column(0).as_primitive::<UInt64Type>();
    match (0..ids.len()).find(|&j| ids.value(j) != lo + j as u64) {
        None => Ok(()),
        Some(bad) => {
            let s = ((lo + bad as u64) % shards.len() as u64) as usize;
            Err(Error::damaged(
                &shards[s].1.path,
                format!(
                    "holds point_id {} where point {} belongs: the file is damaged",
                    ids.value(bad),
                    lo + bad as u64
                ),
            ))
        }
    }
}

/// The plan the shards were computed from: their spec (checked against its hash) read
/// again with the overrides it was run with (`drillsweep.overrides`), and checked to
/// give the same spec text.
fn plan_of(first: &Candidate) -> Result<SweepPlan> {
    let spec = first
        .get(SPEC)
        .ok_or_else(|| Error::damaged(&first.path, "has no drillsweep.spec metadata"))?;
    let hash = first.get(SPEC_HASH).unwrap_or_default();
    if fingerprint(spec) != hash {
        return Err(Error::damaged(
            &first.path,
            format!("its drillsweep.spec does not hash to its drillsweep.spec_hash {hash}: the metadata is damaged"),
        ));
    }
    let overrides = match first.get(OVERRIDES) {
        Some(json) => Overrides::from_json(json, &first.path)?,
        None => Overrides::none(),
    };
    let lines = overrides.lines();
    let original = spec.strip_suffix(lines.as_str()).ok_or_else(|| {
        Error::damaged(
            &first.path,
            "its drillsweep.spec does not end with the lines of its drillsweep.overrides: the metadata is damaged",
        )
    })?;
    let plan = Spec::parse_with(original, &overrides)
        .and_then(Spec::sweep)
        .map_err(|e| Error::spec(format!("{} (drillsweep.spec)", first.path.display()), e))?;
    if plan.study.source != spec {
        return Err(Error::damaged(
            &first.path,
            "its drillsweep.spec is not what its spec and overrides give: the metadata is damaged",
        ));
    }
    Ok(plan)
}

/// A merge, checked and ready to write: the shards of one run, its plan and the output.
pub struct MergePlan {
    shards: Vec<(Shard, Candidate)>,
    plan: SweepPlan,
    output: PathBuf,
}

impl MergePlan {
    /// The merged file's path.
    pub fn output(&self) -> &Path {
        &self.output
    }

    /// Who the merged file belongs to: the run whose shards these are.
    pub fn owner(&self) -> crate::io::Owner {
        self.plan.study.owner()
    }
}

/// Finds and checks the shard files of `dir`, and the merged file's path (`output`,
/// default `<DIR>.parquet`); writes nothing.
pub fn plan(dir: &Path, output: Option<&Path>) -> Result<MergePlan> {
    let (cands, interrupted) = scan(dir)?;
    let shards = select(dir, cands, &interrupted)?;
    let plan = plan_of(&shards[0].1)?;
    let output = match output {
        Some(p) => p.to_path_buf(),
        None => default_output(dir)?,
    };
    if shards.iter().any(|(_, c)| same_file(&output, &c.path)) {
        return Err(InvalidSetting::new(
            Setting::Output,
            output.display(),
            "is one of the shard files being merged: write the merged file elsewhere",
        )
        .into());
    }
    Ok(MergePlan {
        shards,
        plan,
        output,
    })
}

/// Merges the shard files of `dir` into `output` (default `<DIR>.parquet`): the file
/// a single-process run of the same spec writes, byte for byte.
pub fn merge(dir: &Path, output: Option<&Path>) -> Result<MergeSummary> {
    write(&plan(dir, output)?)
}

/// Writes the merged file of `m`.
pub fn write(m: &MergePlan) -> Result<MergeSummary> {
    let start = Instant::now();
    let (shards, plan, output) = (&m.shards, &m.plan, &m.output);
    let first = &shards[0].1;
    let total = plan.study.grid.len();
    let meta = whole_metadata(plan, first);
    let layout = Layout::new(plan, &meta);
    let mut readers = shards
        .iter()
        .map(|(s, c)| Reader::open(c, plan, &layout, &meta, s.len(total)))
        .collect::<Result<Vec<_>>>()?;
    let mut file = ParquetFile::create(output, layout.schema.clone(), &meta, RowGroups::PerWrite)?;
    let rg = plan.study.row_group.max(1) as u64;
    let mut row_groups = 0;
    for lo in (0..total).step_by(rg as usize) {
        let hi = (lo + rg).min(total);
        let (parts, idx) = gather(&mut readers, lo, hi)?;
        let cols = (0..layout.schema.fields().len())
            .map(|c| {
                let src: Vec<&dyn Array> = parts.iter().map(|b| b.column(c).as_ref()).collect();
                arrow_select::interleave::interleave(&src, &idx)
            })
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| Error::arrow(output, e))?;
        let batch = RecordBatch::try_new(layout.schema.clone(), cols)
            .map_err(|e| Error::arrow(output, e))?;
        check_ids(&batch, lo, shards)?;
        file.write(&batch)?;
        row_groups += 1;
    }
    file.finish()?;
    Ok(MergeSummary {
        output: output.clone(),
        shards: shards.len() as u64,
        points: total,
        row_groups,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Whether `a` (which may not exist yet) names the existing file `b`.
fn same_file(a: &Path, b: &Path) -> bool {
    let dir = match a.parent() {
        Some(p) if p.as_os_str().is_empty() => Path::new("."),
        Some(p) => p,
        None => return false,
    };
    match (a.file_name(), dir.canonicalize(), b.canonicalize()) {
        (Some(name), Ok(d), Ok(b)) => d.join(name) == b,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_output_is_beside_the_directory() {
        assert_eq!(
            default_output(Path::new("results/ci-small")).unwrap(),
            PathBuf::from("results/ci-small.parquet")
        );
        assert_eq!(
            default_output(Path::new("results/ci-small/")).unwrap(),
            PathBuf::from("results/ci-small.parquet")
        );
    }
}
