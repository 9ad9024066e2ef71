//! The commands behind the CLI. Each takes its parsed arguments and writes its output
//! to a writer, so that it can be tested without a process.

use crate::cli::{Cli, Command, RunArgs, StabilityArgs};
use crate::error::{Error, Result};
use crate::report::StabilityReport;
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::Model;
use std::io::Write;

/// Runs the parsed command line, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Stability(a) => stability(&a, out),
        Command::Run(a) => run_sweep(&a, out),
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

/// Reads and validates a spec file (or the embedded default).
pub fn load_plan(path: Option<&std::path::Path>) -> Result<crate::spec::Plan> {
    let (name, text) = match path {
        Some(p) => (
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?,
        ),
        None => (
            crate::spec::DEFAULT_SPEC_PATH.to_string(),
            crate::spec::DEFAULT_SPEC.to_string(),
        ),
    };
    crate::spec::plan_from_str(&text).map_err(|e| Error::Spec {
        path: name,
        message: e.to_string(),
    })
}

/// `drillsweep run`: a whole sweep to one Parquet file.
pub fn run_sweep(a: &RunArgs, out: &mut dyn Write) -> Result<()> {
    if a.threads == Some(0) {
        return Err(Error::Flag {
            flag: "--threads",
            value: "0".into(),
            rule: "must be >= 1".into(),
        });
    }
    let plan = load_plan(a.spec.as_deref())?;
    let opts = crate::runner::RunOptions {
        threads: a.threads,
        resume: a.resume,
        progress: !a.quiet,
        output: a.output.clone(),
        ..Default::default()
    };
    let s = crate::runner::run(&plan, &opts)?;
    let mut msg = format!(
        "{}: {} points ({} ok, {} invalid_params, {} failed",
        s.output.display(),
        s.points,
        s.ok,
        s.invalid,
        s.failed
    );
    if plan.stability.is_some() {
        msg.push_str(&format!(", {} stable", s.stable));
    }
    msg.push_str(&format!(") in {:.2} s on {} threads", s.seconds, s.threads));
    if s.reused_chunks > 0 {
        msg.push_str(&format!("; resumed: {} of {} chunks reused", s.reused_chunks, s.reused_chunks + s.computed_chunks));
    }
    msg.push('\n');
    write_out(out, &msg)
}
