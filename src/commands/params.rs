//! `drillsweep params`: every model parameter with its default, unit and rule.

use super::write_report;
use crate::cli::ParamsArgs;
use crate::error::Result;
use drillsweep_sweep::params::{table, ParamInfo};
use std::io::Write;

/// The table: one row per parameter, columns aligned.
fn text(rows: &[ParamInfo]) -> String {
    let mut s = format!(
        "{:<8} {:>10} {:<9} {:<38} {}\n",
        "name", "default", "unit", "meaning", "rule"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<8} {:>10} {:<9} {:<38} {}; set by {}\n",
            r.name,
            format!("{}", r.default),
            r.unit,
            r.description,
            r.rule,
            r.set_by
        ));
    }
    s
}

/// `drillsweep params`.
pub fn params(a: &ParamsArgs, out: &mut dyn Write) -> Result<()> {
    let rows = table();
    write_report(out, a.json, &rows, text(&rows))
}
