//! Axis values in a spec: a list of numbers, one number, or an inclusive range
//! `{ from, to, steps, spacing = "linear" | "log" }`.

use super::{as_f64, Ctx, SpecError};
use crate::settings::MAX_POINTS;
use toml::{Spanned, Value};

/// The values of the axis `key` (as named in messages, e.g. `axes.w0`).
pub(super) fn axis_values(cx: &Ctx, key: &str, v: &Spanned<Value>) -> Result<Vec<f64>, SpecError> {
    let err = |message: String| cx.err(Some(v.span()), message);
    let values = match v.get_ref() {
        Value::Array(items) => list(key, items).map_err(err)?,
        Value::Integer(_) | Value::Float(_) => vec![as_f64(v.get_ref()).unwrap_or(f64::NAN)],
        Value::Table(t) => range(key, t).map_err(err)?,
        other => {
            return Err(err(format!(
                "`{key}` = {other} must be a list of numbers or a table {{ from, to, steps }}"
            )))
        }
    };
    if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
        return Err(err(format!("`{key}`: value {bad} must be finite")));
    }
    Ok(values)
}

fn list(key: &str, items: &[Value]) -> Result<Vec<f64>, String> {
    if items.is_empty() {
        return Err(format!("`{key}` is an empty list"));
    }
    items
        .iter()
        .map(|x| as_f64(x).ok_or_else(|| format!("`{key}`: list item {x} must be a number")))
        .collect()
}

fn range(key: &str, t: &toml::Table) -> Result<Vec<f64>, String> {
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
        Some(s) => return Err(format!("`{key}.steps` = {s} must be a whole number >= 1")),
        None => return Err(format!("`{key}.steps` is missing")),
    };
    if steps > MAX_POINTS {
        return Err(format!("`{key}.steps` = {steps} is more than {MAX_POINTS}"));
    }
    let log = match t.get("spacing") {
        None => false,
        Some(Value::String(s)) if s == "linear" => false,
        Some(Value::String(s)) if s == "log" => true,
        Some(s) => {
            return Err(format!(
                "`{key}.spacing` = {s} must be \"linear\" or \"log\""
            ))
        }
    };
    if !(from.is_finite() && to.is_finite()) {
        return Err(format!(
            "`{key}`: from = {from} and to = {to} must be finite"
        ));
    }
    if steps == 1 && from != to {
        return Err(format!(
            "`{key}`: steps = 1 needs from == to (got {from} and {to})"
        ));
    }
    if log && !(from > 0.0 && to > 0.0) {
        return Err(format!(
            "`{key}`: log spacing needs from > 0 and to > 0 (got {from} and {to})"
        ));
    }
    Ok(crate::grid::range(from, to, steps as usize, log))
}
