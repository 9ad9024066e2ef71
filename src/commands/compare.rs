//! `drillsweep compare A B`: the regression gate. Exit 0 when the files agree within
//! the tolerance, 1 when something changed (with a table of what), 2 when they cannot
//! be compared.

use super::write_report;
use crate::cli::CompareArgs;
use crate::error::{CliError, Result};
use drillsweep_sweep::compare::{compare as compare_files, Comparison, Tolerance};
use std::io::Write;

fn table(a: &CompareArgs, c: &Comparison) -> String {
    let head = format!(
        "{} vs {}: {} rows (matched by {}), {} columns, rtol {:e}, atol {:e}: ",
        a.a.display(),
        a.b.display(),
        c.rows,
        c.matched_by,
        c.columns,
        a.rtol,
        a.atol
    );
    if c.agrees() {
        return format!("{head}they agree\n");
    }
    let mut t = format!("{head}{} column(s) changed\n", c.changes.len());
    t.push_str(&format!(
        "  {:<20} {:>7} {:>8}  {:<18} {:>24} {:>24}\n",
        "column", "kind", "rows", "worst row", "A", "B"
    ));
    for ch in &c.changes {
        let kind = match ch.kind {
            drillsweep_sweep::compare::ColumnKind::Exact => "exact",
            drillsweep_sweep::compare::ColumnKind::Number => "number",
        };
        t.push_str(&format!(
            "  {:<20} {:>7} {:>8}  {:<18} {:>24} {:>24}\n",
            ch.column, kind, ch.count, ch.worst_row, ch.a, ch.b
        ));
    }
    t
}

/// `drillsweep compare`.
pub fn compare(a: &CompareArgs, out: &mut dyn Write) -> Result<()> {
    let tol = Tolerance {
        rtol: a.rtol,
        atol: a.atol,
    };
    let c = compare_files(&a.a, &a.b, tol, &a.ignore)?;
    write_report(out, a.json, &c, table(a, &c))?;
    if c.agrees() {
        Ok(())
    } else {
        Err(CliError::Differ {
            columns: c.changes.len(),
        })
    }
}
