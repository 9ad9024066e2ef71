//! What kind of file an output is (`drillsweep.kind`), and the one rule for writing
//! over an existing file: a command replaces only a file of its own kind written for
//! the same study (the same spec name and the same overrides), so that a frontier
//! never lands on a map, nor a `--set` run on the map of the plain spec. Anything else
//! is refused, naming what the file holds, unless the user asks (`--force`).

use super::metadata::{Metadata, KIND, NAME, SPEC};
use super::parquet::read_metadata_and_columns;
use crate::error::{Error, Result};
use std::path::Path;

/// The kind of a drillsweep output file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutputKind {
    /// A map of `drillsweep run` (or `merge`): one row per grid point.
    Sweep,
    /// A lobe diagram of `drillsweep lobes`.
    Lobes,
    /// A frontier of `drillsweep frontier`.
    Frontier,
    /// Branches of periodic orbits of `drillsweep orbits`.
    Orbits,
    /// The trajectory of `drillsweep simulate --trajectory`.
    Trajectory,
}

impl OutputKind {
    /// Every kind.
    pub const ALL: [OutputKind; 5] = [
        OutputKind::Sweep,
        OutputKind::Lobes,
        OutputKind::Frontier,
        OutputKind::Orbits,
        OutputKind::Trajectory,
    ];

    /// The value of `drillsweep.kind`.
    pub fn as_str(self) -> &'static str {
        match self {
            OutputKind::Sweep => "sweep",
            OutputKind::Lobes => "lobes",
            OutputKind::Frontier => "frontier",
            OutputKind::Orbits => "orbits",
            OutputKind::Trajectory => "trajectory",
        }
    }

    /// The command that writes it.
    pub fn command(self) -> &'static str {
        match self {
            OutputKind::Sweep => "run",
            OutputKind::Lobes => "lobes",
            OutputKind::Frontier => "frontier",
            OutputKind::Orbits => "orbits",
            OutputKind::Trajectory => "simulate",
        }
    }

    /// What it holds, in words.
    pub fn describe(self) -> &'static str {
        match self {
            OutputKind::Sweep => "a `drillsweep run` map",
            OutputKind::Lobes => "a `drillsweep lobes` diagram",
            OutputKind::Frontier => "a `drillsweep frontier` file",
            OutputKind::Orbits => "a `drillsweep orbits` file",
            OutputKind::Trajectory => "a `drillsweep simulate` trajectory",
        }
    }

    /// The kind of a `drillsweep.kind` value.
    pub fn parse(s: &str) -> Option<OutputKind> {
        OutputKind::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// The kind of a file written before `drillsweep.kind` existed, from its columns.
    pub fn of_columns(columns: &[String]) -> Option<OutputKind> {
        let has = |c: &str| columns.iter().any(|x| x == c);
        if has("point_id") {
            Some(OutputKind::Sweep)
        } else if has("w0_low") && has("outcome_low") {
            Some(OutputKind::Frontier)
        } else if has("branch") && has("special") {
            Some(OutputKind::Orbits)
        } else if has("lobe") && has("direction") {
            Some(OutputKind::Lobes)
        } else if has("t") && has("bit_speed") {
            Some(OutputKind::Trajectory)
        } else {
            None
        }
    }
}

impl std::fmt::Display for OutputKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Who an output belongs to: its kind, and for the files of a spec its study (the
/// spec's name and the overrides recorded after its text).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Owner {
    /// The kind of file.
    pub kind: OutputKind,
    /// The spec's name (`None` for a trajectory, which belongs to no spec).
    pub name: Option<String>,
    /// The `# rig:` and `# override:` lines of its spec text.
    pub overrides: String,
}

/// The `# rig:` and `# override:` comment lines of a recorded spec text; a rig by its
/// hash alone (the same rig read from another path is the same study).
pub fn override_lines(spec: &str) -> String {
    spec.lines()
        .filter_map(|l| {
            if l.starts_with("# override:") {
                Some(format!("{l}\n"))
            } else if l.starts_with("# rig:") {
                let hash = l.rsplit("drillsweep.rig_hash ").next().unwrap_or(l);
                Some(format!("# rig: {}\n", hash.trim_end_matches(')')))
            } else {
                None
            }
        })
        .collect()
}

impl Owner {
    /// The owner of the files of a spec's study.
    pub fn of_study(kind: OutputKind, name: &str, spec_text: &str) -> Owner {
        Owner {
            kind,
            name: Some(name.to_string()),
            overrides: override_lines(spec_text),
        }
    }

    /// The owner of a trajectory.
    pub fn trajectory() -> Owner {
        Owner {
            kind: OutputKind::Trajectory,
            name: None,
            overrides: String::new(),
        }
    }

    /// The owner recorded in a file's metadata and columns, if it is a drillsweep file.
    fn of_file(meta: &Metadata, columns: &[String]) -> Option<Owner> {
        let kind = match meta.get(KIND) {
            Some(k) => OutputKind::parse(k)?,
            None => OutputKind::of_columns(columns)?,
        };
        if kind == OutputKind::Trajectory {
            return Some(Owner::trajectory());
        }
        Some(Owner {
            kind,
            name: meta.get(NAME).map(str::to_string),
            overrides: override_lines(meta.get(SPEC).unwrap_or_default()),
        })
    }

    /// This owner in words: `a `drillsweep run` map of spec "x" with --set ...`.
    fn describe(&self) -> String {
        let mut s = self.kind.describe().to_string();
        if let Some(n) = &self.name {
            s.push_str(&format!(" of spec {n:?}"));
        }
        let changes: Vec<&str> = self
            .overrides
            .lines()
            .filter_map(|l| l.strip_prefix("# override: "))
            .collect();
        if changes.is_empty() {
            if self.kind != OutputKind::Trajectory {
                s.push_str(" (no rig, no --set)");
            }
        } else {
            s.push_str(&format!(" with {}", changes.join(", ")));
        }
        s
    }
}

/// Why an existing file may not be replaced.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReplaceProblem {
    /// The file is not a drillsweep output (not Parquet, or without drillsweep's
    /// metadata).
    #[error("exists and is not a drillsweep output: {why}; give another path with -o, or pass --force to replace it")]
    Foreign {
        /// What it is instead.
        why: String,
    },
    /// The file belongs to another command or study.
    #[error("holds {found}; this run writes {this}: give another path with -o, or pass --force to replace it")]
    Other {
        /// The file's owner, in words.
        found: String,
        /// This run's owner, in words.
        this: String,
    },
}

/// Checks, before any work, that writing `target` as `owner`'s file replaces nothing
/// but an earlier output of the same owner (see the module doc). A missing target is
/// fine.
pub fn check_replace(target: &Path, owner: &Owner) -> Result<()> {
    if !target.exists() {
        return Ok(());
    }
    let refuse = |problem| {
        Err(Error::Replace {
            path: target.to_path_buf(),
            problem,
        })
    };
    let (meta, columns) = match read_metadata_and_columns(target) {
        Ok(m) => m,
        Err(_) => {
            return refuse(ReplaceProblem::Foreign {
                why: "it is not a Parquet file".into(),
            })
        }
    };
    let Some(found) = Owner::of_file(&meta, &columns) else {
        return refuse(ReplaceProblem::Foreign {
            why: "a Parquet file without drillsweep's metadata".into(),
        });
    };
    if found == *owner {
        return Ok(());
    }
    refuse(ReplaceProblem::Other {
        found: found.describe(),
        this: owner.describe(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_read_back_from_their_names_and_old_columns() {
        for k in OutputKind::ALL {
            assert_eq!(OutputKind::parse(k.as_str()), Some(k));
        }
        let cols = |c: &[&str]| c.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            OutputKind::of_columns(&cols(&["point_id", "w0"])),
            Some(OutputKind::Sweep)
        );
        assert_eq!(
            OutputKind::of_columns(&cols(&["omega0", "w0_low", "outcome_low"])),
            Some(OutputKind::Frontier)
        );
        assert_eq!(OutputKind::of_columns(&cols(&["x"])), None);
    }

    #[test]
    fn an_owner_is_its_kind_name_and_overrides() {
        let spec = "name = \"a\"\n# a comment\n# override: model.ka = 1000000.0\n";
        let a = Owner::of_study(OutputKind::Sweep, "a", spec);
        assert_eq!(a.overrides, "# override: model.ka = 1000000.0\n");
        assert_ne!(a, Owner::of_study(OutputKind::Frontier, "a", spec));
        assert_ne!(a, Owner::of_study(OutputKind::Sweep, "a", "name = \"a\"\n"));
        assert_eq!(
            a,
            Owner::of_study(OutputKind::Sweep, "a", &format!("{spec}# more\n"))
        );
        assert!(
            a.describe().contains("with model.ka = 1000000.0"),
            "{}",
            a.describe()
        );
    }
}
