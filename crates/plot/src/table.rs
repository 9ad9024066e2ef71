//! Reading a Parquet file for plotting: its columns and the spec in its metadata.

use super::*;

/// A Parquet file read for plotting: its batches, column names and metadata.
pub(super) struct Table {
    pub(super) path: PathBuf,
    pub(super) rb: ReadBack,
    pub(super) columns: Vec<String>,
}

impl Table {
    pub(super) fn read(path: &Path) -> Result<Table> {
        let rb = read_file(path)?;
        // From the file's schema: a file without rows still has its columns.
        let columns = rb
            .schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        Ok(Table {
            path: path.to_path_buf(),
            rb,
            columns,
        })
    }

    pub(super) fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|s| s.as_str()).collect()
    }

    pub(super) fn has(&self, c: &str) -> bool {
        self.columns.iter().any(|x| x == c)
    }

    pub(super) fn meta(&self, key: &str) -> Option<&str> {
        self.rb.metadata.get(key)
    }

    pub(super) fn bad(&self, column: &str, rule: String) -> Error {
        drillsweep_sweep::Error::damaged(&self.path, format!("column `{column}`: {rule}")).into()
    }

    pub(super) fn arrays<'a, A: Array + 'static>(
        &'a self,
        column: &str,
        ty: &str,
    ) -> Result<Vec<&'a A>> {
        let mut out = Vec::with_capacity(self.rb.batches.len());
        for b in &self.rb.batches {
            let col = b
                .column_by_name(column)
                .ok_or_else(|| self.bad(column, "missing".into()))?;
            let a = col.as_any().downcast_ref::<A>().ok_or_else(|| {
                self.bad(column, format!("expected {ty}, found {}", col.data_type()))
            })?;
            out.push(a);
        }
        Ok(out)
    }

    pub(super) fn f64s(&self, column: &str) -> Result<Vec<Option<f64>>> {
        let a = self.arrays::<Float64Array>(column, "Float64")?;
        Ok(a.iter().flat_map(|a| a.iter()).collect())
    }

    pub(super) fn u32s(&self, column: &str) -> Result<Vec<Option<u32>>> {
        let a = self.arrays::<UInt32Array>(column, "UInt32")?;
        Ok(a.iter().flat_map(|a| a.iter()).collect())
    }

    pub(super) fn bools(&self, column: &str) -> Result<Vec<Option<bool>>> {
        let a = self.arrays::<arrow_array::BooleanArray>(column, "Boolean")?;
        Ok(a.iter().flat_map(|a| a.iter()).collect())
    }

    pub(super) fn strs(&self, column: &str) -> Result<Vec<Option<String>>> {
        let a = self.arrays::<StringArray>(column, "Utf8")?;
        Ok(a.iter()
            .flat_map(|a| a.iter().map(|s| s.map(str::to_string)))
            .collect())
    }

    /// A column that must have no nulls.
    pub(super) fn f64s_required(&self, column: &str) -> Result<Vec<f64>> {
        self.f64s(column)?
            .into_iter()
            .enumerate()
            .map(|(i, v)| v.ok_or_else(|| self.bad(column, format!("null at row {i}"))))
            .collect()
    }

    pub(super) fn modes(&self) -> Result<Vec<u32>> {
        if !self.has(columns::MODES) {
            return Ok(vec![0; self.rb.rows]);
        }
        self.u32s(columns::MODES)?
            .into_iter()
            .enumerate()
            .map(|(i, v)| v.ok_or_else(|| self.bad(columns::MODES, format!("null at row {i}"))))
            .collect()
    }

    pub(super) fn distinct_modes(&self) -> Result<BTreeSet<u32>> {
        Ok(self.modes()?.into_iter().collect())
    }

    /// The parameter set: the spec's name and its `[model]` overrides, e.g.
    /// `nw2013-lobes (xi = 0.02)`.
    pub(super) fn parameter_set(&self) -> String {
        let name = self
            .meta("drillsweep.name")
            .map(str::to_string)
            .unwrap_or_else(|| {
                self.path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
        let overrides = self
            .meta("drillsweep.spec")
            .map(model_overrides)
            .unwrap_or_default();
        if overrides.is_empty() {
            format!("{name} (default parameters)")
        } else {
            format!("{name} ({})", overrides.join(", "))
        }
    }

    pub(super) fn params(&self) -> BTreeMap<String, f64> {
        self.meta("drillsweep.params")
            .and_then(|s| serde_json::from_str(s).ok())
            .unwrap_or_default()
    }
}

/// The `[model]` overrides of a spec's TOML text as `name = value` strings, in the
/// spec's order of keys (sorted); empty when there are none or the text does not parse.
pub fn model_overrides(spec: &str) -> Vec<String> {
    let Ok(t) = spec.parse::<toml::Table>() else {
        return vec![];
    };
    let mut m = match t.get("model") {
        Some(toml::Value::Table(m)) => m.clone(),
        _ => toml::Table::new(),
    };
    // `drillsweep run --set NAME=VALUE` records each override as a comment line
    // `# override: model.NAME = VALUE` after the spec (applied after `[model]`).
    for line in spec.lines() {
        let Some((k, v)) = line
            .strip_prefix("# override: model.")
            .and_then(|r| r.split_once(" = "))
        else {
            continue;
        };
        if let Ok(x) = v.trim().parse::<f64>() {
            m.insert(k.trim().to_string(), toml::Value::Float(x));
        }
    }
    m.iter()
        .map(|(k, v)| match v {
            toml::Value::Float(f) => format!("{k} = {}", short(*f)),
            toml::Value::Integer(i) => format!("{k} = {i}"),
            other => format!("{k} = {other}"),
        })
        .collect()
}

/// A chart title: what, the parameter set and the N label (when there is one).
pub(super) fn titled(what: &str, set: &str, nlabel: &str) -> String {
    if nlabel.is_empty() {
        format!("{what}: {set}")
    } else {
        format!("{what}: {set}, {nlabel}")
    }
}

/// A number in at most 4 significant digits, without trailing zeros.
pub(super) fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let e = format!("{v:.3e}");
        match e.split_once('e') {
            Some((m, x)) if m.contains('.') => {
                format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => e,
        }
    }
}

/// The `[simulation]` settings that differ between two specs' TOML texts, as
/// `key a vs b` (absent keys as `-`); empty when either has none.
pub fn simulation_differences(a: &str, b: &str) -> Vec<String> {
    let sim = |s: &str| match s.parse::<toml::Table>().ok()?.remove("simulation")? {
        toml::Value::Table(t) => Some(t),
        _ => None,
    };
    let (Some(a), Some(b)) = (sim(a), sim(b)) else {
        return vec![];
    };
    let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let show = |v: Option<&toml::Value>| match v {
        None => "-".to_string(),
        Some(toml::Value::Float(f)) => short(*f),
        Some(v) => v.to_string(),
    };
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| format!("{k} {} vs {}", show(a.get(k)), show(b.get(k))))
        .collect()
}

/// The base parameters that differ between two files (ignoring W0 and Omega0, which
/// are axes), as `name a vs b`.
pub(super) fn param_differences(
    a: &BTreeMap<String, f64>,
    b: &BTreeMap<String, f64>,
) -> Vec<String> {
    a.iter()
        .filter(|(k, _)| k.as_str() != "w0" && k.as_str() != "omega0")
        .filter_map(|(k, va)| {
            let vb = b.get(k)?;
            ((va - vb).abs() > 1e-12 * va.abs().max(vb.abs()))
                .then(|| format!("{k} {} vs {}", short(*va), short(*vb)))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulation_settings_are_compared() {
        let a = "[simulation]\nhorizon = 100.0\nrtol = 1e-8\n";
        let b = "[simulation]\nhorizon = 20.0\nrtol = 1e-8\n[frontier]\ntolerance = 50.0\n";
        assert_eq!(simulation_differences(a, b), vec!["horizon 100 vs 20"]);
        assert!(simulation_differences(a, a).is_empty());
        assert!(simulation_differences(a, "name = \"x\"").is_empty());
        let c = "[simulation]\nhorizon = 100.0\n";
        assert_eq!(simulation_differences(a, c), vec!["rtol 1e-8 vs -"]);
    }
}
