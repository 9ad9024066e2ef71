//! The commands behind the CLI. Each takes its parsed arguments and writes its output
//! to a writer, so that it can be tested without a process.

use crate::cli::{Cli, Command, StabilityArgs};
use crate::error::{Error, Result};
use crate::report::StabilityReport;
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::Model;
use std::io::Write;

/// Runs the parsed command line, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Stability(a) => stability(&a, out),
    }
}

fn write_out(out: &mut dyn Write, s: &str) -> Result<()> {
    out.write_all(s.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| Error::io("<stdout>", e))
}

/// `drillsweep stability`: one point's verified spectrum.
pub fn stability(a: &StabilityArgs, out: &mut dyn Write) -> Result<()> {
    let (params, n) = a.point.resolve()?;
    let opts = StabilityOptions {
        tolerance: a.tolerance,
        ..StabilityOptions::default()
    };
    opts.validate().map_err(|rule| Error::Flag {
        flag: "--tolerance",
        value: a.tolerance.to_string(),
        rule,
    })?;
    let model = Model::with_modes(params, n)?;
    let mut ws = Workspace::new(n);
    let s = ws.analyze(&model, &opts);
    let report = StabilityReport::new(&model, &s, ws.roots());
    if a.json {
        let mut j = serde_json::to_string(&report).expect("report serializes");
        j.push('\n');
        write_out(out, &j)
    } else {
        write_out(out, &report.table())
    }
}
