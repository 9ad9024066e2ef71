//! The one output-metadata type: the file-level key-value pairs of every file drillsweep
//! writes, in the order they are written. The keys of a run's file are a contract
//! (docs/columns.md, "File metadata"): `drillsweep.name`, `drillsweep.spec`,
//! `drillsweep.spec_hash`, `drillsweep.params`, `drillsweep.version`,
//! `drillsweep.points`, `drillsweep.git_revision` (when known), `drillsweep.kind` and,
//! for a shard, `drillsweep.shard`; with a rig or `--set`, `drillsweep.overrides`, and
//! with a rig `drillsweep.rig` and `drillsweep.rig_hash`.

use crate::shard::Shard;
use drillsweep_model::Params;
use std::collections::{BTreeMap, HashMap};

/// `drillsweep.name`: the spec's name.
pub const NAME: &str = "drillsweep.name";
/// `drillsweep.spec`: the spec's TOML text.
pub const SPEC: &str = "drillsweep.spec";
/// `drillsweep.spec_hash`: [`fingerprint`] of the spec's text.
pub const SPEC_HASH: &str = "drillsweep.spec_hash";
/// `drillsweep.params`: the resolved base parameters (JSON object, SI).
pub const PARAMS: &str = "drillsweep.params";
/// `drillsweep.version`: the version of the drillsweep that computed the rows.
pub const VERSION: &str = "drillsweep.version";
/// `drillsweep.points`: the number of points of the spec's grid.
pub const POINTS: &str = "drillsweep.points";
/// `drillsweep.git_revision`: the git revision of the drillsweep that computed the
/// rows, when it was built from a git checkout.
pub const GIT_REVISION: &str = "drillsweep.git_revision";
/// `drillsweep.shard`: `"K/N"` in a shard's file.
pub const SHARD: &str = "drillsweep.shard";

/// `drillsweep.kind`: what the file holds (`sweep`, `lobes`, `frontier`, `orbits`,
/// `trajectory`; see [`crate::io::OutputKind`]).
pub const KIND: &str = "drillsweep.kind";
/// `drillsweep.overrides`: the rig and `--set` values the study was run with (JSON,
/// see [`crate::overrides::Overrides::to_json`]); absent without either.
pub const OVERRIDES: &str = "drillsweep.overrides";
/// `drillsweep.rig`: the text of the rig file the study was run with.
pub const RIG: &str = "drillsweep.rig";
/// `drillsweep.rig_hash`: [`fingerprint`] of the rig file's text.
pub const RIG_HASH: &str = "drillsweep.rig_hash";

/// The version of this build of drillsweep.
pub const THIS_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git revision this build was made from (`DRILLSWEEP_GIT_REV` at build time, else
/// `git rev-parse HEAD`), if known.
pub fn this_revision() -> Option<&'static str> {
    let rev = env!("DRILLSWEEP_GIT_REV");
    (!rev.is_empty()).then_some(rev)
}

/// FNV-1a 64-bit hash, as 16 hex digits: a stable fingerprint of a spec's text (the
/// `drillsweep.spec_hash` of its files, and of its checkpoints).
pub fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

/// The parameters as a JSON object, in the order of [`Params::NAMES`] sorted by name
/// (SI units): the value of `drillsweep.params`.
pub fn params_json(p: &Params) -> String {
    let map: BTreeMap<&str, f64> = p.entries().into_iter().collect();
    serde_json::to_string(&map).unwrap_or_default()
}

/// File-level key-value metadata, in order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Metadata {
    entries: Vec<(String, String)>,
}

impl Metadata {
    /// No entries.
    pub fn new() -> Self {
        Metadata::default()
    }

    /// The entries `kv`, in their order.
    pub fn from_entries(kv: Vec<(String, String)>) -> Self {
        Metadata { entries: kv }
    }

    /// Appends `key = value`.
    pub fn push(&mut self, key: impl Into<String>, value: impl Into<String>) {
        self.entries.push((key.into(), value.into()));
    }

    /// Sets `key = value`: in place if `key` is there, else appended.
    pub fn set(&mut self, key: &str, value: impl Into<String>) {
        match self.entries.iter_mut().find(|(k, _)| k == key) {
            Some((_, v)) => *v = value.into(),
            None => self.push(key, value),
        }
    }

    /// The entries in order.
    pub fn entries(&self) -> &[(String, String)] {
        &self.entries
    }

    /// The value of `key` (the first, if it is repeated).
    pub fn get(&self, key: &str) -> Option<&str> {
        self.entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// These entries without `key`.
    pub fn without(&self, key: &str) -> Metadata {
        Metadata {
            entries: self
                .entries
                .iter()
                .filter(|(k, _)| k != key)
                .cloned()
                .collect(),
        }
    }

    /// The entries as the metadata map of an Arrow schema.
    pub fn to_map(&self) -> HashMap<String, String> {
        self.entries.iter().cloned().collect()
    }

    /// The metadata of a run's file: the spec's name and text, its hash, the base
    /// parameters, the version and revision of the drillsweep that computed the rows,
    /// the number of points of the spec's grid and, for a shard, which.
    pub fn of_run(run: RunInfo<'_>) -> Self {
        let mut m = Metadata::new();
        m.push(NAME, run.name);
        m.push(SPEC, run.spec);
        m.push(SPEC_HASH, fingerprint(run.spec));
        m.push(PARAMS, params_json(run.params));
        m.push(VERSION, run.version);
        m.push(POINTS, run.points.to_string());
        if let Some(rev) = run.revision {
            m.push(GIT_REVISION, rev);
        }
        m.push(KIND, run.kind.as_str());
        if !run.overrides.is_empty() {
            m.push(OVERRIDES, run.overrides.to_json());
        }
        if let Some(r) = &run.overrides.rig {
            m.push(RIG, r.text.clone());
            m.push(RIG_HASH, r.hash.clone());
        }
        if run.shard != Shard::WHOLE {
            m.push(SHARD, run.shard.to_string());
        }
        m
    }
}

/// What [`Metadata::of_run`] records.
#[derive(Debug, Clone, Copy)]
pub struct RunInfo<'a> {
    /// The spec's name.
    pub name: &'a str,
    /// The spec's TOML text.
    pub spec: &'a str,
    /// The resolved base parameters.
    pub params: &'a Params,
    /// The points of the spec's grid.
    pub points: u64,
    /// The version of the drillsweep that computed the rows.
    pub version: &'a str,
    /// Its git revision, if known.
    pub revision: Option<&'a str>,
    /// The share of the grid the file holds.
    pub shard: Shard,
    /// What the file holds.
    pub kind: crate::io::OutputKind,
    /// The rig and `--set` values of the study.
    pub overrides: &'a crate::overrides::Overrides,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprints_are_fnv1a() {
        assert_eq!(fingerprint(""), "cbf29ce484222325");
        assert_eq!(fingerprint("a"), "af63dc4c8601ec8c");
    }

    #[test]
    fn entries_keep_their_order() {
        let mut m = Metadata::new();
        m.push("b", "1");
        m.push("a", "2");
        assert_eq!(m.get("a"), Some("2"));
        assert_eq!(m.without("b").entries(), &[("a".into(), "2".into())]);
        assert_eq!(m.entries()[0].0, "b");
    }
}
