//! Axis values in a spec: a list of numbers, one number, or an inclusive range
//! `{ from, to, steps, spacing = "linear" | "log" }`.

use super::{as_f64, Ctx, SpecError};
use crate::settings;
use drillsweep_model::params::Num;
use toml::{Spanned, Value};

/// An axis as written, checked but not yet materialised: a range's values are only
/// made once the size of the whole grid is known to be within [`settings::MAX_POINTS`].
#[derive(Debug, Clone, PartialEq)]
pub(super) enum AxisDef {
    /// Listed values (finite).
    List(Vec<f64>),
    /// `steps` values from `from` to `to` inclusive.
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Number of values (>= 1).
        steps: u64,
        /// Geometric spacing.
        log: bool,
    },
}

impl AxisDef {
    /// Its number of values.
    pub(super) fn len(&self) -> u64 {
        match self {
            AxisDef::List(v) => v.len() as u64,
            AxisDef::Range { steps, .. } => *steps,
        }
    }

    /// Its values; call only for a length checked against [`settings::MAX_POINTS`].
    pub(super) fn values(self) -> Vec<f64> {
        match self {
            AxisDef::List(v) => v,
            AxisDef::Range {
                from,
                to,
                steps,
                log,
            } => crate::grid::range(from, to, steps as usize, log),
        }
    }
}

/// The axis `key` (as named in messages, e.g. `axes.w0`), checked, not materialised.
pub(super) fn axis_def(cx: &Ctx, key: &str, v: &Spanned<Value>) -> Result<AxisDef, SpecError> {
    let err = |message: String| cx.err(Some(v.span()), message);
    let def = match v.get_ref() {
        Value::Array(items) => AxisDef::List(list(key, items).map_err(err)?),
        Value::Integer(_) | Value::Float(_) => {
            AxisDef::List(vec![as_f64(v.get_ref()).unwrap_or(f64::NAN)])
        }
        Value::Table(t) => range(key, t).map_err(err)?,
        other => {
            return Err(err(format!(
                "`{key}` = {} must be a list of numbers or a table {{ from, to, steps }}",
                super::value_text(other)
            )))
        }
    };
    if let AxisDef::List(values) = &def {
        if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
            return Err(err(format!("`{key}`: value {bad} must be finite")));
        }
    }
    Ok(def)
}

/// The values of the axis `key` on its own (`[lobes] omega0`): at most [`settings::MAX_POINTS`].
pub(super) fn axis_values(cx: &Ctx, key: &str, v: &Spanned<Value>) -> Result<Vec<f64>, SpecError> {
    let def = axis_def(cx, key, v)?;
    settings::grid_size(&[(key, def.len())])
        .map_err(|e| cx.err(Some(v.span()), e.spec_message()))?;
    Ok(def.values())
}

fn list(key: &str, items: &[Value]) -> Result<Vec<f64>, String> {
    if items.is_empty() {
        return Err(format!("`{key}` is an empty list"));
    }
    items
        .iter()
        .map(|x| {
            as_f64(x).ok_or_else(|| {
                format!(
                    "`{key}`: list item {} must be a number",
                    super::value_text(x)
                )
            })
        })
        .collect()
}

fn range(key: &str, t: &toml::Table) -> Result<AxisDef, String> {
    if let Some(k) = t
        .keys()
        .find(|k| !["from", "to", "steps", "spacing"].contains(&k.as_str()))
    {
        return Err(format!(
            "`{key}.{k}`: unknown key (expected from, to, steps, spacing)"
        ));
    }
    let num = |k: &str| {
        t.get(k)
            .and_then(as_f64)
            .ok_or_else(|| format!("`{key}.{k}` is missing or not a number"))
    };
    let (from, to) = (num("from")?, num("to")?);
    let steps = match t.get("steps") {
        Some(Value::Integer(s)) if *s >= 1 => *s as u64,
        Some(s) => {
            return Err(format!(
                "`{key}.steps` = {} must be a whole number >= 1",
                super::value_text(s)
            ))
        }
        None => return Err(format!("`{key}.steps` is missing")),
    };
    let log = match t.get("spacing") {
        None => false,
        Some(Value::String(s)) if s == "linear" => false,
        Some(Value::String(s)) if s == "log" => true,
        Some(s) => {
            return Err(format!(
                "`{key}.spacing` = {} must be \"linear\" or \"log\"",
                super::value_text(s)
            ))
        }
    };
    let (f, t) = (Num(from), Num(to));
    if !(from.is_finite() && to.is_finite()) {
        return Err(format!("`{key}`: from = {f} and to = {t} must be finite"));
    }
    if steps == 1 && from != to {
        return Err(format!(
            "`{key}`: steps = 1 needs from == to (got {f} and {t})"
        ));
    }
    if log && !(from > 0.0 && to > 0.0) {
        return Err(format!(
            "`{key}`: log spacing needs from > 0 and to > 0 (got {f} and {t})"
        ));
    }
    Ok(AxisDef::Range {
        from,
        to,
        steps,
        log,
    })
}
