//! `drillsweep plot`: one chart (SVG or PNG) of a Parquet file.

use super::write_out;
use crate::cli::PlotArgs;
use crate::error::Result;
use std::io::Write;

/// `drillsweep plot`: draws the chart and says what it drew.
pub fn plot(a: &PlotArgs, out: &mut dyn Write) -> Result<()> {
    let options = a.options();
    let output = options
        .output
        .clone()
        .unwrap_or_else(|| drillsweep_plot::default_output(&options.input));
    drillsweep_sweep::io::check_target(&output)?;
    let s = drillsweep_plot::plot(&options)?;
    let how = if s.detected {
        "picked from the columns"
    } else {
        "--kind"
    };
    let mut msg = format!(
        "{}: {} ({how}) of {}, {}x{} px, in {:.2} s\n",
        s.output.display(),
        s.kind.describe(),
        a.input.display(),
        s.size.0,
        s.size.1,
        s.seconds
    );
    msg.push_str(&format!("  title: {}\n", s.title));
    for n in &s.notes {
        msg.push_str(&format!("  note: {n}\n"));
    }
    write_out(out, &msg)
}
