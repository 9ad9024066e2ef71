//! Comparing two result files (`drillsweep compare`): the regression gate of a CI run
//! of a small sweep.
//!
//! Rows are matched by `point_id` when both files have it (sweep files), and the axis
//! columns (`modes` and every parameter) must then agree exactly at every id, or the
//! files are of different grids; files without `point_id` (lobes, frontier) are
//! matched row by row in file order, which is deterministic. Both files must have the
//! same columns of the same types.
//!
//! Text and boolean columns (verdicts, statuses, outcomes, regimes, kinds) and the
//! verdict count `n_unstable` must be equal; every other number agrees when
//! `|a - b| <= atol + rtol * max(|a|, |b|)`. A null equals only a null.

use crate::error::{Error, Result};
use crate::io::read_file;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int32Type, Int64Type, UInt32Type, UInt64Type};
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::DataType;
use drillsweep_model::Params;
use serde::Serialize;
use std::collections::HashMap;
use std::path::Path;

/// Default relative tolerance of `drillsweep compare` (-).
pub const DEFAULT_RTOL: f64 = 1e-9;
/// Default absolute tolerance of `drillsweep compare` (in each column's unit).
pub const DEFAULT_ATOL: f64 = 0.0;
/// Columns that must be equal even though they are numbers: verdict counts.
pub const EXACT_NUMBERS: [&str; 2] = ["n_unstable", "n_unstable_exact"];

/// The tolerances of a comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance (-), finite and >= 0.
    pub rtol: f64,
    /// Absolute tolerance, finite and >= 0.
    pub atol: f64,
}

impl Tolerance {
    /// Whether `a` and `b` agree.
    pub fn agrees(&self, a: f64, b: f64) -> bool {
        if a == b || (a.is_nan() && b.is_nan()) {
            return true;
        }
        // An infinity equals only itself (inf - inf is NaN, -inf vs inf passes the test
        // below since the allowance is infinite too).
        if a.is_infinite() || b.is_infinite() {
            return false;
        }
        (a - b).abs() <= self.atol + self.rtol * a.abs().max(b.abs())
    }

    /// How far beyond the tolerance `|a - b|` is (> 1: disagrees).
    fn excess(&self, a: f64, b: f64) -> f64 {
        let allowed = self.atol + self.rtol * a.abs().max(b.abs());
        let d = (a - b).abs();
        if d.is_nan() {
            f64::INFINITY
        } else if allowed > 0.0 {
            d / allowed
        } else {
            d
        }
    }
}

/// What a column holds, for the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ColumnKind {
    /// Must be equal: text, booleans, verdict counts.
    Exact,
    /// Agrees within the tolerance.
    Number,
}

/// One column where the files differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ColumnChange {
    /// The column.
    pub column: String,
    /// How it was compared.
    pub kind: ColumnKind,
    /// Rows where it differs.
    pub count: usize,
    /// The row that differs most (the first, for an exact column): its key.
    pub worst_row: String,
    /// The value in A there.
    pub a: String,
    /// The value in B there.
    pub b: String,
}

/// The result of a comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Rows compared.
    pub rows: usize,
    /// How rows were matched: `point_id` or `row order`.
    pub matched_by: &'static str,
    /// Columns compared.
    pub columns: usize,
    /// The columns that differ, in file order.
    pub changes: Vec<ColumnChange>,
}

impl Comparison {
    /// Whether the files agree.
    pub fn agrees(&self) -> bool {
        self.changes.is_empty()
    }
}

/// Why two files cannot be compared.
fn refuse(a: &Path, b: &Path, why: impl std::fmt::Display) -> Error {
    Error::Compare {
        a: a.to_path_buf(),
        b: b.to_path_buf(),
        problem: why.to_string(),
    }
}

/// The whole file as one batch.
fn read(path: &Path) -> Result<RecordBatch> {
    let r = read_file(path)?;
    let schema = r
        .batches
        .first()
        .map(|b| b.schema())
        .ok_or_else(|| Error::damaged(path, "the file holds no row group"))?;
    arrow_select::concat::concat_batches(&schema, &r.batches).map_err(|e| Error::arrow(path, e))
}

/// A cell as a number (`None`: null), for the numeric types the files use.
fn number(col: &ArrayRef, i: usize) -> Option<f64> {
    if col.is_null(i) {
        return None;
    }
    Some(match col.data_type() {
        DataType::Float64 => col.as_primitive::<Float64Type>().value(i),
        DataType::UInt32 => col.as_primitive::<UInt32Type>().value(i) as f64,
        DataType::UInt64 => col.as_primitive::<UInt64Type>().value(i) as f64,
        DataType::Int32 => col.as_primitive::<Int32Type>().value(i) as f64,
        DataType::Int64 => col.as_primitive::<Int64Type>().value(i) as f64,
        _ => f64::NAN,
    })
}

/// A cell as text, for messages and exact comparison.
fn text(col: &ArrayRef, i: usize) -> String {
    if col.is_null(i) {
        return "null".into();
    }
    match col.data_type() {
        DataType::Utf8 => col.as_string::<i32>().value(i).to_string(),
        DataType::Boolean => col.as_boolean().value(i).to_string(),
        _ => number(col, i).map_or("null".into(), |v| v.to_string()),
    }
}

fn readable(t: &DataType) -> bool {
    use DataType::*;
    matches!(
        t,
        Float64 | UInt32 | UInt64 | Int32 | Int64 | Utf8 | Boolean
    )
}

/// Row `i` of A is matched to row `pairs[i]` of B; the key names it in messages.
struct Matching {
    pairs: Vec<usize>,
    keys: Vec<String>,
    by: &'static str,
}

fn ids(batch: &RecordBatch) -> Option<Vec<u64>> {
    let c = batch.column_by_name("point_id")?;
    Some(
        (0..c.len())
            .map(|i| number(c, i).unwrap_or(-1.0) as u64)
            .collect(),
    )
}

/// Matches the rows of `a` and `b`, or says why they are of different grids.
fn matching(pa: &Path, pb: &Path, a: &RecordBatch, b: &RecordBatch) -> Result<Matching> {
    let (na, nb) = (a.num_rows(), b.num_rows());
    let Some((ia, ib)) = ids(a).zip(ids(b)) else {
        if na != nb {
            return Err(refuse(
                pa,
                pb,
                format!(
                "they have different row counts ({na} and {nb}), and no point_id to match rows by"
            ),
            ));
        }
        return Ok(Matching {
            pairs: (0..na).collect(),
            keys: (0..na).map(|i| format!("row {i}")).collect(),
            by: "row order",
        });
    };
    let at: HashMap<u64, usize> = ib.iter().enumerate().map(|(j, &id)| (id, j)).collect();
    if at.len() != nb {
        return Err(refuse(
            pa,
            pb,
            format!("{} has duplicate point ids", pb.display()),
        ));
    }
    let missing: Vec<u64> = ia
        .iter()
        .filter(|id| !at.contains_key(id))
        .copied()
        .collect();
    if !missing.is_empty() || na != nb {
        return Err(refuse(pa, pb, format!(
            "they cover different points ({na} and {nb} rows; {} of A's point ids are not in B{}): different grids or shards",
            missing.len(),
            missing.first().map(|m| format!(", e.g. {m}")).unwrap_or_default()
        )));
    }
    let pairs: Vec<usize> = ia.iter().map(|id| at[id]).collect();
    // The same id must be the same point: every axis column equal.
    let axes = std::iter::once("modes").chain(Params::NAMES);
    for name in axes {
        let (Some(ca), Some(cb)) = (a.column_by_name(name), b.column_by_name(name)) else {
            continue;
        };
        if let Some(i) = (0..na).find(|&i| number(ca, i) != number(cb, pairs[i])) {
            return Err(refuse(
                pa,
                pb,
                format!(
                    "different grids: at point_id {} the axis `{name}` is {} in A and {} in B",
                    ia[i],
                    text(ca, i),
                    text(cb, pairs[i])
                ),
            ));
        }
    }
    Ok(Matching {
        keys: ia.iter().map(|id| format!("point_id {id}")).collect(),
        pairs,
        by: "point_id",
    })
}

/// Compares one column; `None` when it agrees everywhere.
fn column(
    name: &str,
    ca: &ArrayRef,
    cb: &ArrayRef,
    m: &Matching,
    tol: Tolerance,
) -> Option<ColumnChange> {
    let exact = matches!(ca.data_type(), DataType::Utf8 | DataType::Boolean)
        || EXACT_NUMBERS.contains(&name);
    let mut count = 0;
    let mut worst: Option<(f64, usize)> = None;
    for (i, &j) in m.pairs.iter().enumerate() {
        let excess = if exact {
            (text(ca, i) != text(cb, j)) as u8 as f64 * 2.0
        } else {
            match (number(ca, i), number(cb, j)) {
                (None, None) => 0.0,
                (Some(x), Some(y)) if tol.agrees(x, y) => 0.0,
                (Some(x), Some(y)) => tol.excess(x, y).max(1.0 + f64::EPSILON),
                _ => f64::INFINITY,
            }
        };
        if excess > 1.0 {
            count += 1;
            // The first for an exact column, the largest excess for a number.
            if worst.is_none_or(|(w, _)| !exact && excess > w) {
                worst = Some((excess, i));
            }
        }
    }
    let (_, i) = worst?;
    Some(ColumnChange {
        column: name.to_string(),
        kind: if exact {
            ColumnKind::Exact
        } else {
            ColumnKind::Number
        },
        count,
        worst_row: m.keys[i].clone(),
        a: text(ca, i),
        b: text(cb, m.pairs[i]),
    })
}

/// Compares the files `pa` and `pb`, skipping the columns in `ignore`.
pub fn compare(pa: &Path, pb: &Path, tol: Tolerance, ignore: &[String]) -> Result<Comparison> {
    let tol = crate::settings::compare_tolerance(tol.rtol, tol.atol)?;
    let (a, b) = (read(pa)?, read(pb)?);
    let (sa, sb) = (a.schema(), b.schema());
    check_schemas(pa, pb, &sa, &sb, ignore)?;
    let m = matching(pa, pb, &a, &b)?;
    let mut changes = Vec::new();
    let mut columns = 0;
    for (k, f) in sa.fields().iter().enumerate() {
        if ignore.contains(f.name()) || f.name() == "point_id" {
            continue;
        }
        columns += 1;
        // check_schemas found every column of A in B.
        if let Some(cb) = b.column_by_name(f.name()) {
            changes.extend(column(f.name(), a.column(k), cb, &m, tol));
        }
    }
    Ok(Comparison {
        rows: a.num_rows(),
        matched_by: m.by,
        columns,
        changes,
    })
}

/// Refuses two files whose columns or column types differ, a column type `compare` does
/// not read, or an `ignore` name that is no column.
fn check_schemas(
    pa: &Path,
    pb: &Path,
    sa: &arrow_schema::Schema,
    sb: &arrow_schema::Schema,
    ignore: &[String],
) -> Result<()> {
    let names = |s: &arrow_schema::Schema| -> Vec<String> {
        s.fields().iter().map(|f| f.name().clone()).collect()
    };
    let only = |x: &arrow_schema::Schema, y: &arrow_schema::Schema| -> Vec<String> {
        names(x)
            .into_iter()
            .filter(|n| y.field_with_name(n).is_err())
            .collect()
    };
    let (only_a, only_b) = (only(sa, sb), only(sb, sa));
    if !only_a.is_empty() || !only_b.is_empty() {
        return Err(refuse(
            pa,
            pb,
            format!(
                "their columns differ (only in A: [{}]; only in B: [{}])",
                only_a.join(", "),
                only_b.join(", ")
            ),
        ));
    }
    for f in sa.fields() {
        let tb = sb
            .field_with_name(f.name())
            .ok()
            .map(|g| g.data_type().clone());
        if tb.as_ref() != Some(f.data_type()) {
            return Err(refuse(
                pa,
                pb,
                format!(
                    "column `{}` is {} in A and {} in B",
                    f.name(),
                    f.data_type(),
                    tb.map_or("absent".into(), |t| t.to_string())
                ),
            ));
        }
        if !readable(f.data_type()) {
            return Err(refuse(
                pa,
                pb,
                format!(
                    "column `{}` has type {}, which compare does not read",
                    f.name(),
                    f.data_type()
                ),
            ));
        }
    }
    if let Some(bad) = ignore.iter().find(|n| sa.field_with_name(n).is_err()) {
        return Err(refuse(
            pa,
            pb,
            format!(
                "--ignore {bad:?}: no such column (columns: {})",
                names(sa).join(", ")
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_is_absolute_plus_relative_to_the_larger() {
        let t = Tolerance {
            rtol: 1e-3,
            atol: 1e-6,
        };
        assert!(t.agrees(1.0, 1.001));
        assert!(!t.agrees(1.0, 1.0011));
        assert!(t.agrees(0.0, 1e-6));
        assert!(!t.agrees(0.0, 2e-6));
        assert!(t.agrees(f64::NAN, f64::NAN));
        assert!(!t.agrees(1.0, f64::NAN));
        assert!(t.agrees(f64::INFINITY, f64::INFINITY));
        assert!(!t.agrees(f64::INFINITY, -f64::INFINITY));
        let exact = Tolerance {
            rtol: 0.0,
            atol: 0.0,
        };
        assert!(exact.agrees(0.1, 0.1) && !exact.agrees(0.1, 0.1 + 1e-17_f64.max(f64::EPSILON)));
    }
}
