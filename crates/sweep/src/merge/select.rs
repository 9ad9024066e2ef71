//! Finding the shards of one run in a directory: every `*.parquet` file's metadata is
//! read, the run most files belong to is chosen, and the shards 0..N of that run must
//! each be there exactly once; otherwise the error lists the missing, duplicate and
//! foreign files.

use crate::error::{Error, Result};
use crate::io::metadata::{GIT_REVISION, SHARD, SPEC_HASH, VERSION};
use crate::io::{read_metadata, Metadata};
use crate::shard::Shard;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One `*.parquet` file of the directory and what its metadata says.
pub(super) struct Candidate {
    pub(super) path: PathBuf,
    pub(super) name: String,
    pub(super) meta: Metadata,
    pub(super) shard: Option<Shard>,
}

/// What identifies the run a shard belongs to: spec hash, number of shards, version,
/// revision.
type RunKey = (String, u64, String, String);

impl Candidate {
    pub(super) fn get(&self, key: &str) -> Option<&str> {
        self.meta.get(key)
    }

    fn run_key(&self) -> Option<RunKey> {
        Some((
            self.get(SPEC_HASH)?.to_string(),
            self.shard?.count,
            self.get(VERSION)?.to_string(),
            self.get(GIT_REVISION).unwrap_or_default().to_string(),
        ))
    }

    fn describe(&self) -> String {
        let hash = self.get(SPEC_HASH).unwrap_or("none");
        match self.shard {
            Some(s) => format!(
                "{} (spec_hash {hash}, shard {s}, drillsweep {})",
                self.name,
                self.get(VERSION).unwrap_or("?")
            ),
            None => format!("{} (not a drillsweep shard file)", self.name),
        }
    }
}

pub(super) fn dir_error(dir: &Path, problem: String) -> Error {
    Error::Shards {
        dir: dir.to_path_buf(),
        problem,
    }
}

/// Reads the metadata of every `*.parquet` file in `dir` (hidden files are skipped:
/// they are the temporary files of unfinished writes). Also returns the names of the
/// checkpoint directories of interrupted shards.
pub(super) fn scan(dir: &Path) -> Result<(Vec<Candidate>, Vec<String>)> {
    let mut names = Vec::new();
    let mut interrupted = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| Error::input(dir, e))? {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let is_dir = e
            .file_type()
            .map_err(|err| Error::io(e.path(), err))?
            .is_dir();
        if is_dir {
            // A shard's checkpoints: `.part-K-of-N.parquet.parts` (see io::parts_dir).
            if let Some(part) = name
                .strip_prefix('.')
                .and_then(|n| n.strip_suffix(".parts"))
            {
                interrupted.push(part.to_string());
            }
        } else if !name.starts_with('.') && name.ends_with(".parquet") {
            names.push(name);
        }
    }
    names.sort();
    let mut out = Vec::with_capacity(names.len());
    for name in names {
        let path = dir.join(&name);
        let meta = read_metadata(&path)?;
        // A whole run is shard 0 of 1 (its metadata has no shard key).
        let shard = match meta.get(SHARD) {
            Some(v) => Shard::of_metadata(v),
            None if meta.get(SPEC_HASH).is_some() => Some(Shard::WHOLE),
            None => None,
        };
        out.push(Candidate {
            path,
            name,
            meta,
            shard,
        });
    }
    Ok((out, interrupted))
}

/// The run most files belong to; ties go to the first file's.
fn chosen_run(dir: &Path, cands: &[Candidate]) -> Result<RunKey> {
    if cands.is_empty() {
        return Err(dir_error(
            dir,
            "holds no shard files (part-K-of-N.parquet, written by `drillsweep run SPEC --shard K/N`)".into(),
        ));
    }
    let mut counts: BTreeMap<RunKey, usize> = BTreeMap::new();
    for k in cands.iter().filter_map(Candidate::run_key) {
        *counts.entry(k).or_default() += 1;
    }
    let most = counts.values().copied().max().unwrap_or(0);
    cands
        .iter()
        .filter_map(Candidate::run_key)
        .find(|k| counts[k] == most)
        .ok_or_else(|| {
            let list: Vec<String> = cands.iter().map(Candidate::describe).collect();
            dir_error(
                dir,
                format!("holds no drillsweep shard files: {}", list.join(", ")),
            )
        })
}

/// The shards of `dir` in order 0..N, after checking that they are complete and from
/// one run; otherwise an error listing the missing, duplicate and foreign files.
pub(super) fn select(
    dir: &Path,
    cands: Vec<Candidate>,
    interrupted: &[String],
) -> Result<Vec<(Shard, Candidate)>> {
    let key = chosen_run(dir, &cands)?;
    let n = key.1;
    let mut foreign = Vec::new();
    let mut slots: Vec<Vec<Candidate>> = (0..n).map(|_| Vec::new()).collect();
    for c in cands {
        let shard = match (c.run_key(), c.shard) {
            (Some(k), Some(s)) if k == key => s,
            _ => {
                foreign.push(c.describe());
                continue;
            }
        };
        if let Some(claim) = Shard::of_file_name(&c.name).filter(|&claim| claim != shard) {
            foreign.push(format!(
                "{} (named as shard {claim} but holds shard {shard})",
                c.name
            ));
            continue;
        }
        slots[shard.index as usize].push(c);
    }
    let problems = problems(&slots, n, interrupted, &foreign, &key);
    if !problems.is_empty() {
        return Err(dir_error(dir, problems.join("; ")));
    }
    Ok(slots
        .into_iter()
        .enumerate()
        .map(|(k, mut v)| {
            let shard = Shard {
                index: k as u64,
                count: n,
            };
            (shard, v.remove(0))
        })
        .collect())
}

/// What keeps the slots from holding each shard once: missing, duplicate and foreign
/// files, in words.
fn problems(
    slots: &[Vec<Candidate>],
    n: u64,
    interrupted: &[String],
    foreign: &[String],
    key: &RunKey,
) -> Vec<String> {
    let mut problems = Vec::new();
    let missing: Vec<String> = (0..n)
        .filter(|&k| slots[k as usize].is_empty())
        .map(|k| {
            let name = Shard { index: k, count: n }.file_name();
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
    problems
}
