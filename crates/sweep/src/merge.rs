//! Sharded runs: the `--shard K/N` flag, and `drillsweep merge`, which joins a
//! directory of shard files (`part-K-of-N.parquet`) into the file a single-process
//! run writes, byte for byte.
//!
//! Shard `K` of `N` holds the points with `id % N == K`, in point order, so row `i`
//! of the whole run is row `i / N` of shard `i % N`. The merge streams: it reads the
//! shards row group by row group, interleaves their rows into chunks of the plan's
//! `row_group` rows (exactly the row groups of a whole run), and writes them through
//! [`AtomicParquet`] with the whole run's schema and metadata. Memory stays bounded by
//! a few row groups per shard, whatever the size of the grid.

use crate::error::{Error, Result};
use crate::row::Layout;
use crate::runner::{metadata, part_file_name, Shard};
use crate::sink::{fingerprint, read_metadata, AtomicParquet};
use crate::spec::{plan_from_str, Plan};
use arrow_array::cast::AsArray;
use arrow_array::types::{ArrowPrimitiveType, Float64Type, UInt32Type, UInt64Type};
use arrow_array::{Array, ArrayRef, BooleanArray, PrimitiveArray, RecordBatch, StringArray};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The metadata key of a shard file: `"K/N"`.
pub const SHARD_KEY: &str = "drillsweep.shard";

/// Parses the value of `--shard`: `K/N` with `N >= 1` and `0 <= K < N`.
pub fn parse_shard(s: &str) -> Result<Shard> {
    let bad = |rule: String| Error::Flag {
        flag: "--shard",
        value: s.to_string(),
        rule,
    };
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| bad("expected K/N, shard K of N counted from 0, e.g. 0/4".into()))?;
    let num = |t: &str, what: &str| {
        t.trim().parse::<u64>().map_err(|_| {
            bad(format!(
                "{what} must be a whole number >= 0 (expected K/N, e.g. 0/4)"
            ))
        })
    };
    let (k, n) = (num(k, "K")?, num(n, "N")?);
    if n == 0 {
        return Err(bad("N (the number of shards) must be >= 1".into()));
    }
    if k >= n {
        return Err(bad(format!(
            "K must satisfy 0 <= K < N: shards are counted from 0, so the {n} shard(s) are 0/{n} to {}/{n}",
            n - 1
        )));
    }
    Ok(Shard { index: k, count: n })
}

/// Parses a `drillsweep.shard` metadata value (`K/N`).
fn shard_of_value(v: &str) -> Option<Shard> {
    let (k, n) = v.split_once('/')?;
    let (index, count) = (k.parse().ok()?, n.parse().ok()?);
    (index < count).then_some(Shard { index, count })
}

/// The shard a file name claims: `part-K-of-N.parquet`.
fn shard_of_name(name: &str) -> Option<Shard> {
    let rest = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
    let (k, n) = rest.split_once("-of-")?;
    let (index, count): (u64, u64) = (k.parse().ok()?, n.parse().ok()?);
    let s = Shard { index, count };
    // Only the canonical spelling (no leading zeros) counts as a claim.
    (index < count && part_file_name(s) == name).then_some(s)
}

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
    named(&abs).ok_or_else(|| Error::Flag {
        flag: "--output",
        value: String::new(),
        rule: format!(
            "{} has no name to derive `<DIR>.parquet` from: pass -o FILE",
            dir.display()
        ),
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

/// One `*.parquet` file of the directory and what its metadata says.
struct Candidate {
    path: PathBuf,
    name: String,
    meta: Vec<(String, String)>,
    shard: Option<Shard>,
}

impl Candidate {
    fn get(&self, key: &str) -> Option<&str> {
        self.meta
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// What identifies the run a shard belongs to: spec hash, N, version, revision.
    fn run_key(&self) -> Option<(String, u64, String, String)> {
        Some((
            self.get("drillsweep.spec_hash")?.to_string(),
            self.shard?.count,
            self.get("drillsweep.version")?.to_string(),
            self.get("drillsweep.git_revision")
                .unwrap_or_default()
                .to_string(),
        ))
    }

    fn describe(&self) -> String {
        let hash = self.get("drillsweep.spec_hash").unwrap_or("none");
        match self.shard {
            Some(s) => format!(
                "{} (spec_hash {hash}, shard {}/{}, drillsweep {})",
                self.name,
                s.index,
                s.count,
                self.get("drillsweep.version").unwrap_or("?")
            ),
            None => format!("{} (not a drillsweep shard file)", self.name),
        }
    }
}

fn dir_error(dir: &Path, rule: String) -> Error {
    Error::Flag {
        flag: "DIR",
        value: dir.display().to_string(),
        rule,
    }
}

/// Reads the metadata of every `*.parquet` file in `dir` (hidden files are skipped:
/// they are the temporary files of unfinished writes). Also returns the names of the
/// checkpoint directories of interrupted shards.
fn scan(dir: &Path) -> Result<(Vec<Candidate>, Vec<String>)> {
    let mut names = Vec::new();
    let mut interrupted = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let is_dir = e
            .file_type()
            .map_err(|err| Error::io(e.path(), err))?
            .is_dir();
        if is_dir {
            // A shard's checkpoints: `.part-K-of-N.parquet.parts` (see sink::parts_dir).
            if let Some(part) = name
                .strip_prefix('.')
                .and_then(|n| n.strip_suffix(".parts"))
            {
                interrupted.push(part.to_string());
            }
        } else if name.starts_with('.') {
            continue;
        } else if name.ends_with(".parquet") {
            names.push(name);
        }
    }
    names.sort();
    let mut out = Vec::with_capacity(names.len());
    for name in names {
        let path = dir.join(&name);
        let meta = read_metadata(&path)?;
        let mut c = Candidate {
            path,
            name,
            meta,
            shard: None,
        };
        // A whole run is shard 0 of 1 (its metadata has no shard key).
        c.shard = match c.get(SHARD_KEY) {
            Some(v) => shard_of_value(v),
            None if c.get("drillsweep.spec_hash").is_some() => Some(Shard::WHOLE),
            None => None,
        };
        out.push(c);
    }
    Ok((out, interrupted))
}

/// The shards of `dir` in order 0..N, after checking that they are complete and from
/// one run; otherwise an error listing the missing, duplicate and foreign files.
fn select(dir: &Path, cands: Vec<Candidate>, interrupted: &[String]) -> Result<Vec<Candidate>> {
    if cands.is_empty() {
        return Err(dir_error(
            dir,
            "holds no shard files (part-K-of-N.parquet, written by `drillsweep run SPEC --shard K/N`)".into(),
        ));
    }
    // The run most files belong to is the one to merge; ties go to the first file's.
    let mut counts: BTreeMap<(String, u64, String, String), usize> = BTreeMap::new();
    for c in &cands {
        if let Some(k) = c.run_key() {
            *counts.entry(k).or_default() += 1;
        }
    }
    let most = counts.values().copied().max().unwrap_or(0);
    let best = cands
        .iter()
        .filter_map(|c| c.run_key())
        .find(|k| counts[k] == most);
    let Some(key) = best else {
        let list: Vec<String> = cands.iter().map(|c| c.describe()).collect();
        return Err(dir_error(
            dir,
            format!("holds no drillsweep shard files: {}", list.join(", ")),
        ));
    };
    let n = key.1;
    let mut foreign = Vec::new();
    let mut slots: Vec<Vec<Candidate>> = (0..n).map(|_| Vec::new()).collect();
    for c in cands {
        if c.run_key().as_ref() != Some(&key) {
            foreign.push(c.describe());
            continue;
        }
        let s = c.shard.expect("a run key has a shard");
        if let Some(claim) = shard_of_name(&c.name).filter(|&claim| claim != s) {
            foreign.push(format!(
                "{} (named as shard {}/{} but holds shard {}/{})",
                c.name, claim.index, claim.count, s.index, s.count
            ));
            continue;
        }
        slots[s.index as usize].push(c);
    }
    let mut problems = Vec::new();
    let missing: Vec<String> = (0..n)
        .filter(|&k| slots[k as usize].is_empty())
        .map(|k| {
            let name = part_file_name(Shard { index: k, count: n });
            if interrupted.contains(&name) {
                format!("{k} ({name}: interrupted, its checkpoints are in .{name}.parts; rerun that shard with --resume)")
            } else {
                format!("{k} ({name})")
            }
        })
        .collect();
    if !missing.is_empty() {
        problems.push(format!("missing shard(s) {} of {n}", missing.join(", ")));
    }
    for (k, files) in slots.iter().enumerate() {
        if files.len() > 1 {
            let names: Vec<&str> = files.iter().map(|c| c.name.as_str()).collect();
            problems.push(format!(
                "shard {k}/{n} is present {} times ({})",
                files.len(),
                names.join(", ")
            ));
        }
    }
    if !foreign.is_empty() {
        problems.push(format!(
            "foreign file(s), not from this run (spec_hash {}, {n} shards, drillsweep {}): {}",
            key.0,
            key.2,
            foreign.join(", ")
        ));
    }
    if !problems.is_empty() {
        return Err(dir_error(dir, problems.join("; ")));
    }
    Ok(slots.into_iter().map(|mut v| v.remove(0)).collect())
}

/// The metadata of the whole run that `shards` are parts of: the plan's, with the
/// version and revision of the binary that computed the rows.
fn whole_metadata(plan: &Plan, first: &Candidate) -> Vec<(String, String)> {
    let mut meta: Vec<(String, String)> = metadata(plan, Shard::WHOLE)
        .into_iter()
        .filter(|(k, _)| k != "drillsweep.git_revision")
        .collect();
    for (k, v) in meta.iter_mut() {
        if k == "drillsweep.version" {
            *v = first
                .get("drillsweep.version")
                .unwrap_or_default()
                .to_string();
        }
    }
    if let Some(rev) = first.get("drillsweep.git_revision") {
        meta.push(("drillsweep.git_revision".to_string(), rev.to_string()));
    }
    meta
}

/// A shard file being read in order, one row group at a time.
struct Reader {
    path: PathBuf,
    inner: ParquetRecordBatchReader,
    batch: Option<RecordBatch>,
    pos: usize,
}

impl Reader {
    /// The next `n` rows, as slices of the file's batches.
    fn take(&mut self, mut n: usize, into: &mut Vec<RecordBatch>) -> Result<()> {
        while n > 0 {
            let avail = self.batch.as_ref().map_or(0, |b| b.num_rows() - self.pos);
            if avail == 0 {
                let next = self.inner.next().ok_or_else(|| Error::Parquet {
                    path: self.path.clone(),
                    message: "ends before its last row".into(),
                })?;
                self.batch = Some(next.map_err(|e| Error::Parquet {
                    path: self.path.clone(),
                    message: e.to_string(),
                })?);
                self.pos = 0;
                continue;
            }
            let k = avail.min(n);
            into.push(self.batch.as_ref().expect("a batch").slice(self.pos, k));
            self.pos += k;
            n -= k;
        }
        Ok(())
    }
}

fn open(
    c: &Candidate,
    plan: &Plan,
    layout: &Layout,
    expected: &[(String, String)],
    rows: u64,
) -> Result<Reader> {
    let err = |message: String| Error::Parquet {
        path: c.path.clone(),
        message,
    };
    let own: Vec<(String, String)> = c
        .meta
        .iter()
        .filter(|(k, _)| k != SHARD_KEY)
        .cloned()
        .collect();
    if own != expected {
        let differs = expected
            .iter()
            .map(|(k, _)| k.as_str())
            .chain(own.iter().map(|(k, _)| k.as_str()))
            .find(|k| {
                own.iter().find(|(o, _)| o == k).map(|x| &x.1)
                    != expected.iter().find(|(e, _)| e == k).map(|x| &x.1)
            })
            .unwrap_or("(order)")
            .to_string();
        return Err(err(format!(
            "its metadata {differs} differs from the run's: not a shard of this run"
        )));
    }
    let file = File::open(&c.path).map_err(|e| Error::io(&c.path, e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| err(e.to_string()))?;
    let fields: Vec<(&str, &DataType)> = b
        .schema()
        .fields()
        .iter()
        .map(|f| (f.name().as_str(), f.data_type()))
        .collect();
    let want: Vec<(&str, &DataType)> = layout
        .schema
        .fields()
        .iter()
        .map(|f| (f.name().as_str(), f.data_type()))
        .collect();
    if fields != want {
        return Err(err(
            "its columns differ from those of its spec: not a shard of this run".into(),
        ));
    }
    let have = b.metadata().file_metadata().num_rows();
    if have as u64 != rows {
        return Err(err(format!(
            "holds {have} rows, but its shard of the {} points has {rows}: the file is incomplete or damaged",
            plan.grid.len()
        )));
    }
    let inner = b
        .with_batch_size(plan.row_group.max(1))
        .build()
        .map_err(|e| err(e.to_string()))?;
    Ok(Reader {
        path: c.path.clone(),
        inner,
        batch: None,
        pos: 0,
    })
}

fn prim<T: ArrowPrimitiveType>(src: &[&ArrayRef], idx: &[(usize, usize)]) -> ArrayRef {
    let a: Vec<&PrimitiveArray<T>> = src.iter().map(|a| a.as_primitive::<T>()).collect();
    let v: PrimitiveArray<T> = idx
        .iter()
        .map(|&(s, r)| a[s].is_valid(r).then(|| a[s].value(r)))
        .collect();
    Arc::new(v)
}

/// Column `src[s][r]` for each `(s, r)` of `idx`, in order.
fn interleave(src: &[&ArrayRef], idx: &[(usize, usize)], dt: &DataType) -> Option<ArrayRef> {
    Some(match dt {
        DataType::UInt64 => prim::<UInt64Type>(src, idx),
        DataType::UInt32 => prim::<UInt32Type>(src, idx),
        DataType::Float64 => prim::<Float64Type>(src, idx),
        DataType::Boolean => {
            let a: Vec<&BooleanArray> = src.iter().map(|a| a.as_boolean()).collect();
            Arc::new(
                idx.iter()
                    .map(|&(s, r)| a[s].is_valid(r).then(|| a[s].value(r)))
                    .collect::<BooleanArray>(),
            )
        }
        DataType::Utf8 => {
            let a: Vec<&StringArray> = src.iter().map(|a| a.as_string::<i32>()).collect();
            Arc::new(
                idx.iter()
                    .map(|&(s, r)| a[s].is_valid(r).then(|| a[s].value(r)))
                    .collect::<StringArray>(),
            )
        }
        _ => return None,
    })
}

/// Merges the shard files of `dir` into `output` (default `<DIR>.parquet`): the file
/// a single-process run of the same spec writes, byte for byte.
pub fn merge(dir: &Path, output: Option<&Path>) -> Result<MergeSummary> {
    let start = Instant::now();
    let (cands, interrupted) = scan(dir)?;
    let shards = select(dir, cands, &interrupted)?;
    let first = &shards[0];
    let spec = first.get("drillsweep.spec").ok_or_else(|| Error::Parquet {
        path: first.path.clone(),
        message: "has no drillsweep.spec metadata".into(),
    })?;
    let hash = first.get("drillsweep.spec_hash").unwrap_or_default();
    if fingerprint(spec) != hash {
        return Err(Error::Parquet {
            path: first.path.clone(),
            message: format!("its drillsweep.spec does not hash to its drillsweep.spec_hash {hash}: the metadata is damaged"),
        });
    }
    let plan = plan_from_str(spec).map_err(|e| Error::Spec {
        path: format!("{} (drillsweep.spec)", first.path.display()),
        message: e.to_string(),
    })?;
    let n = shards.len() as u64;
    let total = plan.grid.len();

    let output = match output {
        Some(p) => p.to_path_buf(),
        None => default_output(dir)?,
    };
    for c in &shards {
        if same_file(&output, &c.path) {
            return Err(Error::Flag {
                flag: "--output",
                value: output.display().to_string(),
                rule: "is one of the shard files being merged: write the merged file elsewhere"
                    .into(),
            });
        }
    }

    let meta = whole_metadata(&plan, first);
    let layout = Layout::new(&plan, meta.iter().cloned().collect());
    let mut readers = Vec::with_capacity(shards.len());
    for c in &shards {
        let s = c.shard.expect("selected shards have one");
        readers.push(open(c, &plan, &layout, &meta, s.len(total))?);
    }
    let types: Vec<DataType> = layout
        .schema
        .fields()
        .iter()
        .map(|f| f.data_type().clone())
        .collect();

    let mut file = AtomicParquet::create(&output, layout.schema.clone(), &meta)?;
    let rg = plan.row_group.max(1) as u64;
    let mut row_groups = 0;
    let mut lo = 0;
    while lo < total {
        let hi = (lo + rg).min(total);
        // Rows lo..hi of the whole run: row i is row i / n of shard i % n.
        let mut parts: Vec<RecordBatch> = Vec::new();
        let mut offsets: Vec<Vec<(usize, usize)>> = Vec::with_capacity(n as usize);
        for (s, r) in readers.iter_mut().enumerate() {
            let s = s as u64;
            let count = Shard { index: s, count: n }.len(hi) - Shard { index: s, count: n }.len(lo);
            let before = parts.len();
            r.take(count as usize, &mut parts)?;
            // (part, row) of each of this shard's `count` rows.
            let mut v = Vec::with_capacity(count as usize);
            for (p, b) in parts[before..].iter().enumerate() {
                v.extend((0..b.num_rows()).map(|row| (before + p, row)));
            }
            offsets.push(v);
        }
        let mut next = vec![0usize; n as usize];
        let idx: Vec<(usize, usize)> = (lo..hi)
            .map(|i| {
                let s = (i % n) as usize;
                next[s] += 1;
                offsets[s][next[s] - 1]
            })
            .collect();
        let mut cols = Vec::with_capacity(types.len());
        for (c, dt) in types.iter().enumerate() {
            let src: Vec<&ArrayRef> = parts.iter().map(|b| b.column(c)).collect();
            let col = interleave(&src, &idx, dt).ok_or_else(|| Error::Parquet {
                path: output.clone(),
                message: format!(
                    "column {} has type {dt}, which merge does not support",
                    layout.schema.field(c).name()
                ),
            })?;
            cols.push(col);
        }
        let batch =
            RecordBatch::try_new(layout.schema.clone(), cols).map_err(|e| Error::Parquet {
                path: output.clone(),
                message: e.to_string(),
            })?;
        // The rows must be the whole run's, in point order.
        let ids = batch.column(0).as_primitive::<UInt64Type>();
        if let Some(bad) = (0..ids.len()).find(|&j| ids.value(j) != lo + j as u64) {
            let s = ((lo + bad as u64) % n) as usize;
            return Err(Error::Parquet {
                path: shards[s].path.clone(),
                message: format!(
                    "holds point_id {} where point {} belongs: the file is damaged",
                    ids.value(bad),
                    lo + bad as u64
                ),
            });
        }
        file.write_row_group(&batch)?;
        row_groups += 1;
        lo = hi;
    }
    file.finish()?;
    Ok(MergeSummary {
        output,
        shards: n,
        points: total,
        row_groups,
        seconds: start.elapsed().as_secs_f64(),
    })
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (
        a.parent().map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        }),
        a.file_name(),
    ) {
        (Some(dir), Some(name)) => match (dir.canonicalize(), b.canonicalize()) {
            (Ok(d), Ok(b)) => d.join(name) == b,
            _ => false,
        },
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_flags_parse_or_name_the_rule() {
        assert_eq!(parse_shard("0/1").unwrap(), Shard::WHOLE);
        assert_eq!(parse_shard("2/3").unwrap(), Shard { index: 2, count: 3 });
        for (bad, needle) in [
            ("3/3", "0 <= K < N"),
            ("1/0", "N (the number of shards) must be >= 1"),
            ("-1/2", "K must be a whole number"),
            ("a/2", "K must be a whole number"),
            ("1/x", "N must be a whole number"),
            ("1", "expected K/N"),
            ("", "expected K/N"),
        ] {
            let e = parse_shard(bad).unwrap_err().to_string();
            assert!(
                e.starts_with("--shard ") && e.contains(needle),
                "{bad}: {e}"
            );
            assert_eq!(crate::Error::exit_code(&parse_shard(bad).unwrap_err()), 2);
        }
    }

    #[test]
    fn part_names_round_trip() {
        let s = Shard {
            index: 3,
            count: 12,
        };
        assert_eq!(part_file_name(s), "part-3-of-12.parquet");
        assert_eq!(shard_of_name("part-3-of-12.parquet"), Some(s));
        assert_eq!(shard_of_name("part-03-of-12.parquet"), None);
        assert_eq!(shard_of_name("part-12-of-12.parquet"), None);
        assert_eq!(shard_of_value("3/12"), Some(s));
        assert_eq!(shard_of_value("12/12"), None);
    }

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
        assert_eq!(
            crate::runner::shard_output(
                Path::new("results/ci-small.parquet"),
                Shard { index: 1, count: 2 }
            ),
            PathBuf::from("results/ci-small/part-1-of-2.parquet")
        );
    }

    #[test]
    fn interleave_takes_rows_in_the_given_order_with_nulls() {
        let a: ArrayRef = Arc::new(StringArray::from(vec![Some("a0"), None]));
        let b: ArrayRef = Arc::new(StringArray::from(vec![Some("b0")]));
        let out = interleave(&[&a, &b], &[(0, 0), (1, 0), (0, 1)], &DataType::Utf8).unwrap();
        let s = out.as_string::<i32>();
        assert_eq!((s.value(0), s.value(1), s.is_null(2)), ("a0", "b0", true));
        let x: ArrayRef = Arc::new(arrow_array::Float64Array::from(vec![
            f64::from_bits(0x7ff8_0000_0000_0001),
            1.0,
        ]));
        let out = interleave(&[&x], &[(0, 1), (0, 0)], &DataType::Float64).unwrap();
        let f = out.as_primitive::<Float64Type>();
        assert_eq!(
            (f.value(0), f.value(1).to_bits()),
            (1.0, 0x7ff8_0000_0000_0001)
        );
        assert!(interleave(&[&x], &[], &DataType::Int8).is_none());
    }
}
