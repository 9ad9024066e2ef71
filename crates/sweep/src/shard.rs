//! Shards: a deterministic share of a grid, the points with `id % count == index`.
//! Interleaving keeps shares balanced when the cost varies along any axis. A shard's
//! file is `part-K-of-N.parquet` in the dataset directory named after the whole run's
//! output without its extension, and its metadata says `drillsweep.shard = "K/N"`.

use std::fmt;
use std::path::{Path, PathBuf};

/// A share of a grid: the points with `id % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// This shard, `0 <= index < count`.
    pub index: u64,
    /// Number of shards, >= 1.
    pub count: u64,
}

/// Why a `K/N` text is not a shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadShard(pub String);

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

    /// The file name of this shard inside its dataset directory: `part-K-of-N.parquet`.
    pub fn file_name(&self) -> String {
        format!("part-{}-of-{}.parquet", self.index, self.count)
    }

    /// The shard a file name claims: `part-K-of-N.parquet` in its canonical spelling (no
    /// leading zeros).
    pub fn of_file_name(name: &str) -> Option<Shard> {
        let rest = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
        let (k, n) = rest.split_once("-of-")?;
        let (index, count): (u64, u64) = (k.parse().ok()?, n.parse().ok()?);
        let s = Shard { index, count };
        (index < count && s.file_name() == name).then_some(s)
    }

    /// The shard of a `drillsweep.shard` metadata value (`K/N`).
    pub fn of_metadata(v: &str) -> Option<Shard> {
        let (k, n) = v.split_once('/')?;
        let (index, count) = (k.parse().ok()?, n.parse().ok()?);
        (index < count).then_some(Shard { index, count })
    }

    /// The text a run's checkpoints are matched by: the spec's text and the shard.
    /// (Its form, `Shard { index: K, count: N }` after a newline, is what interrupted
    /// runs already hold: it must not change.)
    pub fn run_key(&self, spec: &str) -> String {
        format!(
            "{spec}\nShard {{ index: {}, count: {} }}",
            self.index, self.count
        )
    }
}

impl fmt::Display for Shard {
    /// `K/N`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = BadShard;

    /// Parses `K/N` with `N >= 1` and `0 <= K < N`; the error states the rule.
    fn from_str(s: &str) -> Result<Shard, BadShard> {
        const FORMAT: &str = "expected K/N, shard K of N counted from 0, e.g. 0/4";
        let bad = |rule: String| BadShard(rule);
        let (k, n) = s
            .split_once('/')
            .filter(|(_, n)| !n.contains('/'))
            .ok_or_else(|| bad(FORMAT.into()))?;
        let num = |t: &str, what: &str| {
            t.trim().parse::<u64>().map_err(|_| {
                bad(format!(
                    "{what} = {:?} is not a whole number ({FORMAT})",
                    t.trim()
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
}

/// The dataset directory of a sharded run whose whole-run file is `output`: the path
/// without its extension (`results/ci-small.parquet` -> `results/ci-small/`).
pub fn dataset_dir(output: &Path) -> PathBuf {
    output.with_extension("")
}

/// Where a shard of a run whose whole-run file is `output` is written:
/// `<dataset_dir>/part-K-of-N.parquet`.
pub fn shard_output(output: &Path, shard: Shard) -> PathBuf {
    dataset_dir(output).join(shard.file_name())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_texts_parse_or_name_the_rule() {
        assert_eq!("0/1".parse::<Shard>().unwrap(), Shard::WHOLE);
        assert_eq!(
            "2/3".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 3 }
        );
        for (bad, needle) in [
            ("3/3", "0 <= K < N"),
            ("1/0", "N (the number of shards) must be >= 1"),
            ("-1/2", "K = \"-1\" is not a whole number"),
            ("a/2", "K = \"a\" is not a whole number"),
            ("1/x", "N = \"x\" is not a whole number"),
            ("1", "expected K/N"),
            ("0/2/3", "expected K/N"),
            ("", "expected K/N"),
        ] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn part_names_round_trip() {
        let s = Shard {
            index: 3,
            count: 12,
        };
        assert_eq!(s.file_name(), "part-3-of-12.parquet");
        assert_eq!(s.to_string(), "3/12");
        assert_eq!(Shard::of_file_name("part-3-of-12.parquet"), Some(s));
        assert_eq!(Shard::of_file_name("part-03-of-12.parquet"), None);
        assert_eq!(Shard::of_file_name("part-12-of-12.parquet"), None);
        assert_eq!(Shard::of_metadata("3/12"), Some(s));
        assert_eq!(Shard::of_metadata("12/12"), None);
    }

    #[test]
    fn shards_go_to_the_dataset_directory() {
        assert_eq!(
            shard_output(
                Path::new("results/ci-small.parquet"),
                Shard { index: 1, count: 2 }
            ),
            PathBuf::from("results/ci-small/part-1-of-2.parquet")
        );
    }

    #[test]
    fn the_checkpoint_key_is_what_interrupted_runs_hold() {
        let s = Shard { index: 1, count: 2 };
        assert_eq!(s.run_key("spec"), format!("spec\n{s:?}"));
    }

    #[test]
    fn shares_cover_the_grid_once() {
        for count in 1..5 {
            let mut ids: Vec<u64> = (0..count)
                .flat_map(|index| {
                    let s = Shard { index, count };
                    (0..s.len(11)).map(move |i| s.point_id(i))
                })
                .collect();
            ids.sort_unstable();
            assert_eq!(ids, (0..11).collect::<Vec<_>>());
        }
    }
}
