//! What the command line changes in a spec or a point: a rig file (`--rig`) and
//! parameters by name (`--set NAME=VALUE`), applied in that order over the spec's
//! `[model]` (or the model defaults).
//!
//! The overrides are part of what made an output, so they are recorded three ways:
//! as comment lines appended to the spec text of its metadata (`drillsweep.spec`, and so
//! in `drillsweep.spec_hash` and the resume hash), as JSON (`drillsweep.overrides`, from
//! which `drillsweep merge` rebuilds the plan), and in the default output path
//! ([`Overrides::label`]), so that a changed study never lands on the file of the
//! unchanged one.

use crate::error::{Error, Result};
use crate::rig::Rig;
use drillsweep_model::params::fmt_num;
use drillsweep_model::Params;
use std::path::{Path, PathBuf};

/// The rig and `--set` values of one command.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `--rig`, if given.
    pub rig: Option<Rig>,
    /// `--set NAME=VALUE`, in the order given (SI units).
    pub set: Vec<(&'static str, f64)>,
}

/// The parameter values of an [`Overrides`], each with where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Given {
    /// The parameter.
    pub name: &'static str,
    /// Its value (SI).
    pub value: f64,
    /// `--set` (true) or the rig (false).
    pub by_set: bool,
}

/// Longest [`Overrides::label`] written out; a longer one becomes a hash.
const MAX_LABEL: usize = 60;

/// A value as text that parses back to the same `f64`: the 6-digit form of messages
/// when that is exact, else Rust's shortest round-trip form.
pub fn exact_text(v: f64) -> String {
    let short = fmt_num(v);
    if short.parse::<f64>() == Ok(v) {
        short
    } else {
        format!("{v:e}")
    }
}

impl Overrides {
    /// No rig, no `--set`.
    pub fn none() -> Self {
        Overrides::default()
    }

    /// Whether there is nothing to override.
    pub fn is_empty(&self) -> bool {
        self.rig.is_none() && self.set.is_empty()
    }

    /// The parameter values, the rig's first, then `--set`'s (a later one wins).
    pub fn given(&self) -> Vec<Given> {
        let rig = self
            .rig
            .iter()
            .flat_map(|r| r.model.iter())
            .map(|&(name, value)| Given {
                name,
                value,
                by_set: false,
            });
        let set = self.set.iter().map(|&(name, value)| Given {
            name,
            value,
            by_set: true,
        });
        rig.chain(set).collect()
    }

    /// `p` with the rig's values and then `--set`'s (not validated).
    pub fn apply(&self, mut p: Params) -> Params {
        for g in self.given() {
            // The names were checked when the overrides were made.
            let _ = p.set(g.name, g.value);
        }
        p
    }

    /// The rig's number of Galerkin modes, if any.
    pub fn modes(&self) -> Option<usize> {
        self.rig.as_ref().and_then(|r| r.modes)
    }

    /// How one value is written: `--set xi=0.05` or `xi = 0.05 of rig "deep"`.
    pub fn describe(&self, g: &Given) -> String {
        if g.by_set {
            format!("--set {}={}", g.name, exact_text(g.value))
        } else {
            let rig = self.rig.as_ref().map_or("", |r| r.name.as_str());
            format!("`{} = {}` of rig {rig:?}", g.name, exact_text(g.value))
        }
    }

    /// The comment lines recorded after a spec's text: the rig (path and hash), then
    /// one `# override:` line per value (`model.NAME = VALUE`, `{:?}` so that it reads
    /// back exactly) and the rig's `modes`.
    pub fn lines(&self) -> String {
        let mut s = String::new();
        if let Some(r) = &self.rig {
            s.push_str(&format!(
                "# rig: {:?} from {} (drillsweep.rig_hash {})\n",
                r.name,
                r.path.display(),
                r.hash
            ));
            if let Some(n) = r.modes {
                s.push_str(&format!("# override: modes = {n} (rig)\n"));
            }
        }
        for g in self.given() {
            let by = if g.by_set { "" } else { " (rig)" };
            s.push_str(&format!(
                "# override: model.{} = {:?}{by}\n",
                g.name, g.value
            ));
        }
        s
    }

    /// The command-line flags that give these overrides, as a user types them
    /// (`--rig PATH --set NAME=VALUE ...`), for resume hints and SLURM scripts.
    pub fn flags(&self) -> Vec<String> {
        let mut f = Vec::new();
        if let Some(r) = &self.rig {
            f.push("--rig".into());
            f.push(r.path.display().to_string());
        }
        for (name, value) in &self.set {
            f.push("--set".into());
            f.push(format!("{name}={}", exact_text(*value)));
        }
        f
    }

    /// The overrides as the JSON of `drillsweep.overrides`: `{"rig": {"name", "path",
    /// "hash", "text"} or null, "set": [[NAME, VALUE], ...]}`.
    pub fn to_json(&self) -> String {
        let rig = self.rig.as_ref().map(|r| {
            serde_json::json!({
                "name": r.name,
                "path": r.path.display().to_string(),
                "hash": r.hash,
                "text": r.text,
            })
        });
        let set: Vec<serde_json::Value> = self
            .set
            .iter()
            .map(|(n, v)| serde_json::json!([n, v]))
            .collect();
        serde_json::json!({ "rig": rig, "set": set }).to_string()
    }

    /// The overrides of a `drillsweep.overrides` value ([`Overrides::to_json`]);
    /// `file` names it in errors.
    pub fn from_json(text: &str, file: &Path) -> Result<Overrides> {
        let bad = |why: &str| Error::damaged(file, format!("its drillsweep.overrides {why}"));
        let v: serde_json::Value = serde_json::from_str(text).map_err(|_| bad("is not JSON"))?;
        let rig = match v.get("rig") {
            None | Some(serde_json::Value::Null) => None,
            Some(r) => {
                let field = |k: &str| r.get(k).and_then(|x| x.as_str()).unwrap_or_default();
                let parsed = Rig::parse(field("text"), field("name"))
                    .map_err(|e| bad(&format!("holds a rig that does not parse ({e})")))?;
                Some(Rig {
                    path: PathBuf::from(field("path")),
                    name: field("name").to_string(),
                    ..parsed
                })
            }
        };
        let mut set = Vec::new();
        for item in v
            .get("set")
            .and_then(|s| s.as_array())
            .into_iter()
            .flatten()
        {
            let name = item.get(0).and_then(|n| n.as_str()).unwrap_or_default();
            let value = item.get(1).and_then(|x| x.as_f64());
            let name = Params::NAMES.iter().copied().find(|n| *n == name);
            match (name, value) {
                (Some(n), Some(x)) => set.push((n, x)),
                _ => return Err(bad("has a `set` item that is not [NAME, VALUE]")),
            }
        }
        Ok(Overrides { rig, set })
    }

    /// What to add to an output's file name: the rig's name and every `--set`, as
    /// `+RIG+NAME=VALUE`, or `+` and a hash of them when that is long or not a plain
    /// file name; `None` without overrides.
    pub fn label(&self) -> Option<String> {
        if self.is_empty() {
            return None;
        }
        let mut parts: Vec<String> = self.rig.iter().map(|r| r.name.clone()).collect();
        parts.extend(
            self.set
                .iter()
                .map(|(n, v)| format!("{n}={}", exact_text(*v))),
        );
        let label: String = parts.iter().map(|p| format!("+{p}")).collect();
        let plain = label
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "+=.-_".contains(c));
        if plain && label.len() <= MAX_LABEL {
            Some(label)
        } else {
            Some(format!("+{}", &crate::io::fingerprint(&self.lines())[..12]))
        }
    }

    /// `path` with [`Overrides::label`] before its extension
    /// (`results/map.parquet` -> `results/map+deep+xi=0.05.parquet`).
    pub fn labelled(&self, path: &Path) -> PathBuf {
        match self.label() {
            Some(label) => before_extension(path, &label),
            None => path.to_path_buf(),
        }
    }
}

/// `path` with `text` added to its file stem, before the extension
/// (`results/a.parquet` + `-lobes` -> `results/a-lobes.parquet`).
pub fn before_extension(path: &Path, text: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}{text}.{}", ext.to_string_lossy()),
        None => format!("{stem}{text}"),
    };
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> Rig {
        Rig::parse(
            "name = \"deep\"\nmodes = 32\n[model]\nkt = 900\nxi = 0.03\n",
            "x",
        )
        .unwrap()
    }

    #[test]
    fn the_rig_comes_first_and_set_goes_on_top() {
        let o = Overrides {
            rig: Some(rig()),
            set: vec![("xi", 0.05)],
        };
        let p = o.apply(Params::default());
        assert_eq!((p.kt, p.xi), (900.0, 0.05));
        assert_eq!(o.modes(), Some(32));
        let lines = o.lines();
        assert!(lines.starts_with("# rig: \"deep\" from <inline> (drillsweep.rig_hash "));
        assert!(lines.contains("# override: modes = 32 (rig)\n"));
        assert!(lines.ends_with("# override: model.xi = 0.03 (rig)\n# override: model.xi = 0.05\n"));
        assert_eq!(o.flags(), ["--rig", "<inline>", "--set", "xi=0.05"]);
    }

    #[test]
    fn the_json_record_gives_the_overrides_back() {
        let o = Overrides {
            rig: Some(rig()),
            set: vec![("ka", 1e6), ("xi", 0.1 + 0.2)],
        };
        let back = Overrides::from_json(&o.to_json(), Path::new("f")).unwrap();
        assert_eq!(back, o);
        assert!(Overrides::from_json("{\"set\": [[\"nope\", 1]]}", Path::new("f")).is_err());
    }

    #[test]
    fn an_overridden_output_gets_its_own_name() {
        let p = Path::new("results/map.parquet");
        assert_eq!(Overrides::none().labelled(p), p);
        let o = Overrides {
            rig: None,
            set: vec![("ka", 1e6)],
        };
        assert_eq!(o.labelled(p), Path::new("results/map+ka=1e6.parquet"));
        // Values that 6 digits do not give exactly are written in full.
        let o = Overrides {
            rig: Some(rig()),
            set: vec![("xi", 0.1 + 0.2)],
        };
        assert_eq!(
            o.labelled(p),
            Path::new("results/map+deep+xi=3.0000000000000004e-1.parquet")
        );
        let many = Overrides {
            rig: None,
            set: Params::NAMES.iter().map(|n| (*n, 1.5)).collect(),
        };
        let name = many.labelled(p).display().to_string();
        assert!(
            name.starts_with("results/map+") && name.len() == "results/map+".len() + 12 + 8,
            "{name}"
        );
    }
}
