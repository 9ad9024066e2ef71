//! The commands. Each takes its parsed arguments, runs the libraries and writes its
//! normal output (a report or a one-paragraph summary) to a writer, so that it can be
//! tested without a process.

mod check;
mod compare;
mod files;
mod params;
mod plot;
mod point;

use crate::cli::{Cli, Command};
use crate::error::{CliError, Result};
use crate::interrupt::{self, Writing};
use drillsweep_sweep::io::{check_replace, check_target, OutputLock, Owner};
use drillsweep_sweep::overrides::Overrides;
use drillsweep_sweep::spec::{Spec, SpecError, DEFAULT_SPEC, DEFAULT_SPEC_PATH};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Runs the parsed command line, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Stability(a) => point::stability(&a, out),
        Command::Simulate(a) => point::simulate(&a, out),
        Command::Run(a) => files::run_sweep(&a, out),
        Command::Lobes(a) => files::lobes(&a, out),
        Command::Frontier(a) => files::frontier(&a, out),
        Command::Orbits(a) => files::orbits(&a, out),
        Command::Merge(a) => files::merge(&a, out),
        Command::Slurm(a) => files::slurm(&a, out),
        Command::Plot(a) => plot::plot(&a, out),
        Command::Params(a) => params::params(&a, out),
        Command::Check(a) => check::check(&a, out),
        Command::Compare(a) => compare::compare(&a, out),
    }
}

/// Writes (and flushes) the command's output; a failure is [`CliError::Stdout`].
fn write_out(out: &mut dyn Write, s: &str) -> Result<()> {
    out.write_all(s.as_bytes())
        .and_then(|_| out.flush())
        .map_err(CliError::Stdout)
}

/// A report as one JSON line, or its table.
pub(super) fn write_report(
    out: &mut dyn Write,
    json: bool,
    report: &impl Serialize,
    table: String,
) -> Result<()> {
    if json {
        // The reports are plain structs of numbers and strings: serializing cannot fail.
        let mut j = serde_json::to_string(report).expect("report serializes");
        j.push('\n');
        write_out(out, &j)
    } else {
        write_out(out, &table)
    }
}

/// What a spec holds that has no effect, one sentence each: `check` lists them, the
/// commands they concern print them as notes.
fn spec_notes(spec: &Spec) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(n) = spec.lobes.as_ref().and_then(|l| l.scan) {
        notes.push(format!(
            "`lobes.scan` = {n} has no effect: the lobes are traced exactly, to `lobes.resolution`; the key is accepted so that older specs run"
        ));
    }
    notes
}

/// Reads and validates a spec file (or the embedded default) with the command line's
/// rig and `--set` values, and takes the plan of a command from it.
fn load_with<T>(
    path: Option<&Path>,
    overrides: &Overrides,
    plan: impl FnOnce(Spec) -> std::result::Result<T, SpecError>,
) -> Result<T> {
    let (name, text) = match path {
        Some(p) => (
            p.display().to_string(),
            drillsweep_sweep::spec::read_text(p)?,
        ),
        None => (DEFAULT_SPEC_PATH.to_string(), DEFAULT_SPEC.to_string()),
    };
    Ok(Spec::parse_with(&text, overrides)
        .and_then(plan)
        .map_err(|e| drillsweep_sweep::Error::spec(name, e))?)
}

/// Before any work: checks that `output` can be written and that it replaces nothing
/// but an earlier output of `owner` (unless `force`), locks it against other runs,
/// and arranges for Ctrl-C to clean up (with `resume`, the command that resumes it).
/// The lock is held until the returned value is dropped.
fn claim(output: &Path, resume: Option<String>, owner: &Owner, force: bool) -> Result<OutputLock> {
    // First, so that a signal while the lock is taken (its directory made) or an old
    // file is read still prints how to run again.
    interrupt::guard(Writing {
        output: output.to_path_buf(),
        resume: resume.clone(),
        claimed: false,
    });
    check_target(output)?;
    let lock = OutputLock::acquire(output)?;
    if !force {
        check_replace(output, owner)?;
    }
    if !lock.is_held() {
        eprintln!(
            "drillsweep: note: {}: this file system has no file locks; make sure no other run writes this output",
            output.display()
        );
    }
    interrupt::guard(Writing {
        output: output.to_path_buf(),
        resume,
        claimed: true,
    });
    Ok(lock)
}
