//! Rig files: one drilling rig's parameters, given to every command with `--rig
//! rig.toml`. A rig is a `[model]` table (parameters by name, SI units, each checked by
//! its rule) and optionally `modes` (the number of Galerkin modes of its studies) and a
//! free-text `name`:
//!
//! ```toml
//! name = "nw2013"           # optional, shown in messages and output names
//! modes = 16                # optional: N where a spec or command does not sweep it
//! [model]
//! ka = 5e5                  # N/m
//! xi = 0.02                 # -
//! ```
//!
//! A rig's parameters replace the defaults and a spec's `[model]`; `--set` goes on top.
//! Its text and its [`fingerprint`] (`drillsweep.rig_hash`) go into every output's
//! metadata ([`crate::overrides::Overrides`]).

use crate::error::{Error, Result};
use crate::io::fingerprint;
use crate::spec::{line_col, SpecError};
use drillsweep_model::params::validate_modes;
use drillsweep_model::Params;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::{Spanned, Value};

/// A rig file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRig {
    name: Option<Spanned<String>>,
    modes: Option<Spanned<Value>>,
    #[serde(default)]
    model: BTreeMap<String, Spanned<Value>>,
}

/// A validated rig.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// Where it was read from, as given (`<inline>` for text parsed directly).
    pub path: PathBuf,
    /// Its `name`, or the file's stem.
    pub name: String,
    /// Its TOML text (`drillsweep.rig`).
    pub text: String,
    /// [`fingerprint`] of the text (`drillsweep.rig_hash`).
    pub hash: String,
    /// The parameters it sets, in the order of [`Params::NAMES`] (SI units).
    pub model: Vec<(&'static str, f64)>,
    /// Its number of Galerkin modes N, if it gives one.
    pub modes: Option<usize>,
}

impl Rig {
    /// Reads and validates the rig file `path`; errors name the file, the field, the
    /// value and the rule.
    pub fn read(path: &Path) -> Result<Rig> {
        let text = crate::spec::read_text(path)?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "rig".into());
        Rig::parse(&text, &stem)
            .map(|r| Rig {
                path: path.to_path_buf(),
                ..r
            })
            .map_err(|e| Error::spec(format!("{} (rig)", path.display()), e))
    }

    /// Validates rig text; `stem` names it when it has no `name`.
    pub fn parse(text: &str, stem: &str) -> std::result::Result<Rig, SpecError> {
        let at = |span: std::ops::Range<usize>, message: String| SpecError {
            location: Some(line_col(text, span.start)),
            message,
        };
        let raw: RawRig = toml::from_str(text).map_err(|e| SpecError {
            location: e.span().map(|s| line_col(text, s.start)),
            message: format!(
                "{} (a rig file holds `name`, `modes` and a [model] table)",
                e.message().trim().replace('\n', "; ")
            ),
        })?;
        let mut model = Vec::new();
        for (key, v) in &raw.model {
            if key == "modes" {
                return Err(at(
                    v.span(),
                    "`model.modes`: N is not a model parameter; write `modes = 16` above [model]"
                        .into(),
                ));
            }
            let Some(name) = Params::NAMES.iter().copied().find(|n| n == key) else {
                return Err(at(
                    v.span(),
                    format!(
                        "`model.{key}`: unknown parameter (known: {})",
                        Params::NAMES.join(", ")
                    ),
                ));
            };
            let x = match v.get_ref() {
                Value::Float(f) => *f,
                Value::Integer(i) => *i as f64,
                other => {
                    return Err(at(
                        v.span(),
                        format!(
                            "`model.{key}` = {} must be a number (SI units)",
                            crate::spec::value_text(other)
                        ),
                    ))
                }
            };
            Params::validate_field(name, x)
                .map_err(|e| at(v.span(), format!("`model.{key}`: {e}")))?;
            model.push((name, x));
        }
        model.sort_by_key(|(n, _)| Params::NAMES.iter().position(|m| m == n));
        let modes = match &raw.modes {
            None => None,
            Some(m) => {
                let x = match m.get_ref() {
                    Value::Integer(i) => *i as f64,
                    Value::Float(f) => *f,
                    _ => f64::NAN,
                };
                Some(validate_modes(x).map_err(|e| {
                    at(
                        m.span(),
                        format!(
                            "`modes` = {} {}",
                            crate::spec::value_text(m.get_ref()),
                            e.to_string()
                                .split_once(" must ")
                                .map_or(e.to_string(), |(_, r)| format!("must {r}"))
                        ),
                    )
                })?)
            }
        };
        if model.is_empty() && modes.is_none() {
            return Err(SpecError {
                location: None,
                message:
                    "the rig sets nothing: give a [model] table (parameters by name) and/or `modes`"
                        .into(),
            });
        }
        let name = match &raw.name {
            Some(n) if n.get_ref().trim().is_empty() => {
                return Err(at(n.span(), "`name` must not be empty".into()))
            }
            Some(n) => n.get_ref().trim().to_string(),
            None => stem.to_string(),
        };
        Ok(Rig {
            path: PathBuf::from("<inline>"),
            name,
            text: text.to_string(),
            hash: fingerprint(text),
            model,
            modes,
        })
    }

    /// The value it gives `name`, if any.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.model.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rig_sets_parameters_by_name_and_its_modes() {
        let r = Rig::parse(
            "name = \"test rig\"\nmodes = 32\n[model]\nxi = 0.05\nka = 1e6\n",
            "x",
        )
        .unwrap();
        assert_eq!(r.name, "test rig");
        assert_eq!(r.modes, Some(32));
        // Canonical order, whatever the file's.
        assert_eq!(r.model, vec![("ka", 1e6), ("xi", 0.05)]);
        assert_eq!(r.hash, fingerprint(&r.text));
        assert_eq!(
            Rig::parse("[model]\nkt = 900\n", "deep").unwrap().name,
            "deep"
        );
    }

    #[test]
    fn a_bad_rig_is_refused_naming_the_field_value_and_rule() {
        let e = |t: &str| Rig::parse(t, "r").unwrap_err().to_string();
        assert_eq!(
            e("[model]\ngamma = 0.5\n"),
            "line 2, column 9: `model.gamma`: parameter `gamma` = 0.5 must be > 1 (bit geometry number)"
        );
        assert!(e("[model]\nzeta2 = 1\n").contains("`model.zeta2`: unknown parameter"));
        assert!(e("[model]\nxi = \"a\"\n").contains("`model.xi` = \"a\" must be a number"));
        assert!(e("modes = 0\n").contains("`modes` = 0 must be a whole number in 1..=512"));
        assert!(e("[model]\nmodes = 8\n").contains("write `modes = 16` above [model]"));
        assert!(e("colour = 1\n").contains("unknown field `colour`"));
        assert!(e("").contains("the rig sets nothing"));
    }
}
