//! The commands of a spec or a directory: `drillsweep run`, `lobes`, `frontier`,
//! `orbits`, `merge` and `slurm`. Each runs the library on the progress bar's observer, writes
//! through a Parquet sink and says in one paragraph what it wrote.

use super::{claim, load_with, write_out};
use crate::cli::{MergeArgs, RunArgs, SlurmArgs, SpecArgs};
use crate::error::Result;
use crate::progress::Progress;
use drillsweep_model::params::Num;
use drillsweep_model::Parameter;
use drillsweep_sweep::exec::Executor;
use drillsweep_sweep::overrides::Overrides;
use drillsweep_sweep::plan::Study;
use drillsweep_sweep::shard::{shard_output, Shard};
use drillsweep_sweep::sink::ParquetSink;
use drillsweep_sweep::spec::{Spec, SpecError};
use drillsweep_sweep::{frontier, lobes, orbits, settings, sweep, Error as SweepError};
use std::io::Write;
use std::path::PathBuf;

/// `drillsweep run`: a whole sweep (or one shard of it) to one Parquet file.
pub fn run_sweep(a: &RunArgs, out: &mut dyn Write) -> Result<()> {
    settings::threads(a.threads)?;
    let overrides = a.study.overrides()?;
    let plan = load_with(a.spec.as_deref(), &overrides, Spec::sweep)?;
    plan.study.check_points()?;
    let shard = a
        .shard
        .as_deref()
        .map(|s| settings::shard(s, plan.study.grid.len()))
        .transpose()?;
    // A shard goes to `<output stem>/part-K-of-N.parquet` unless --output says otherwise.
    let output = match (&a.output, shard) {
        (Some(o), _) => o.clone(),
        (None, Some(s)) => shard_output(&plan.study.output, s),
        (None, None) => plan.study.output.clone(),
    };
    let resume = crate::interrupt::resume_command(
        a.spec.as_deref(),
        a.output.as_deref(),
        a.shard.as_deref(),
        &overrides.flags(),
    );
    let _lock = claim(&output, Some(resume.clone()), &plan.study.owner(), a.force)?;
    let sharded = shard.is_some();
    let shard = shard.unwrap_or(Shard::WHOLE);
    let progress = Progress::new(!a.quiet);
    let exec = Executor::new(a.threads, &progress)?;
    let mut sink = ParquetSink::with_checkpoints(&output, plan.run_hash(shard), a.resume)
        .also_accepting(plan.legacy_run_hash(shard))
        .resumed_by(resume);
    let s = sweep::run(&plan, shard, &exec, &mut sink)?;
    let mut msg = format!(
        "{}: {} points ({} ok, {} invalid_params, {} failed",
        output.display(),
        s.points,
        s.ok,
        s.invalid,
        s.failed
    );
    if plan.analyses.stability().is_some() {
        msg.push_str(&format!(", {} stable", s.stable));
    }
    let plural = if s.threads == 1 { "" } else { "s" };
    msg.push_str(&format!(
        ") in {:.2} s on {} thread{plural}",
        s.seconds, s.threads
    ));
    if sharded {
        msg.push_str(&format!(
            "; shard {}/{} of {} points",
            shard.index,
            shard.count,
            plan.study.grid.len()
        ));
    }
    if s.reused_chunks > 0 {
        msg.push_str(&format!(
            "; resumed: {} of {} chunks reused",
            s.reused_chunks,
            s.reused_chunks + s.computed_chunks
        ));
    }
    msg.push('\n');
    write_out(out, &msg)
}

/// The `[axes]` that `drillsweep lobes` and `orbits` do not use (their plane is their
/// own window), said once on stderr so that nothing is ignored silently.
fn note_unused_axes(spec: &Spec, command: &str) {
    let unused: Vec<&str> = spec
        .study
        .grid
        .axes
        .iter()
        .map(|a| a.name)
        .filter(|n| matches!(*n, "w0" | "omega0"))
        .collect();
    // N of the grid against that of the command's table.
    let own = match command {
        "lobes" => spec.lobes.as_ref().map(|l| l.modes),
        _ => spec.orbits.as_ref().map(|o| o.modes),
    };
    let grid = &spec.study.grid.modes;
    let modes = grid.len() > 1
        || own.is_some_and(|n| grid[..] != [n] && grid[..] != [settings::DEFAULT_MODES]);
    if !unused.is_empty() || modes {
        let mut names: Vec<String> = unused.iter().map(|n| format!("axes.{n}")).collect();
        if modes {
            names.push("axes.modes".into());
        }
        eprintln!(
            "drillsweep: note: {} are the grid of `drillsweep run`; `drillsweep {command}` uses the window and N of its [{command}] table",
            names.join(", ")
        );
    }
}

/// The checked threads, the plan, the output (`--output` or the spec's file of this
/// command) and its lock of a `lobes`, `frontier` or `orbits` run: everything before
/// the work.
fn claim_spec<P>(
    a: &SpecArgs,
    plan_of: impl FnOnce(Spec) -> std::result::Result<P, SpecError>,
    study: impl Fn(&P) -> &Study,
) -> Result<(P, PathBuf, drillsweep_sweep::io::OutputLock)> {
    settings::threads(a.threads)?;
    let overrides: Overrides = a.study.overrides()?;
    let plan = load_with(Some(&a.spec), &overrides, plan_of)?;
    let output = a
        .output
        .clone()
        .unwrap_or_else(|| study(&plan).output.clone());
    let lock = claim(&output, None, &study(&plan).owner(), a.force)?;
    Ok((plan, output, lock))
}

/// `drillsweep lobes`: the stability boundary to Parquet.
pub fn lobes(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    let (plan, output, _lock) = claim_spec(
        a,
        |spec| {
            note_unused_axes(&spec, "lobes");
            for n in super::spec_notes(&spec) {
                eprintln!("drillsweep: note: {n}");
            }
            spec.lobes()
        },
        |p| &p.study,
    )?;
    let progress = Progress::new(!a.quiet);
    let exec = Executor::new(a.threads, &progress)?;
    let s = lobes::run(&plan, &exec, &mut ParquetSink::new(&output))?;
    let [sub, sup, degenerate] = s.boundary_criticality;
    let criticality = match plan.lobes.criticality {
        settings::CriticalityScope::None => {
            "criticality not computed ([lobes] criticality = \"none\")".to_string()
        }
        _ => format!(
            "{sub} subcritical, {sup} supercritical, {degenerate} degenerate at N = {}",
            plan.lobes.modes
        ),
    };
    let failed = match s.criticality_failed {
        0 => String::new(),
        k => {
            format!("; criticality not converged at {k} Hopf points (N too small for their lobes)")
        }
    };
    write_out(
        out,
        &format!(
            "{}: {} Hopf points on {} lobes ({} on the stability boundary: {criticality}) and {} double Hopf points, Omega0 {}-{} rad/s, in {:.2} s{failed}\n",
            output.display(),
            s.hopf,
            s.lobes,
            s.on_boundary,
            s.double_hopf,
            s.omega0_range.0,
            s.omega0_range.1,
            s.seconds
        ),
    )
}

/// `drillsweep orbits`: the branches of periodic orbits to Parquet, with what came
/// first on each branch and the bistable ranges.
pub fn orbits(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    let (plan, output, _lock) = claim_spec(
        a,
        |spec| {
            note_unused_axes(&spec, "orbits");
            spec.orbits()
        },
        |p| &p.study,
    )?;
    let progress = Progress::new(!a.quiet);
    let exec = Executor::new(a.threads, &progress)?;
    let s = orbits::run(&plan, &exec, &mut ParquetSink::new(&output))?;
    let mut msg = format!(
        "{}: {} orbits on {} branches at N = {} in {:.2} s\n",
        output.display(),
        s.rows,
        s.branches,
        plan.orbits.modes,
        s.seconds
    );
    let param = s.parameter;
    let (name, unit) = (param.name(), param.unit());
    let along_w0 = param == Parameter::W0;
    for (omega0, value, touch) in &s.first_touch {
        let what = match touch {
            Some(t) => format!("{} first", t.as_str().replace('_', " ")),
            None => "neither grazing nor stick touch reached (see the `end` column)".into(),
        };
        if along_w0 {
            msg.push_str(&format!(
                "  Omega0 {omega0} rad/s, Hopf W0* {value:.1} N: {what}\n"
            ));
        } else {
            // A branch in Omega0 has no Omega0 of its own: its Hopf value is it.
            let at = if name == "omega0" {
                String::new()
            } else {
                format!("Omega0 {omega0} rad/s, ")
            };
            msg.push_str(&format!(
                "  {at}W0 {} N, Hopf {name}* {} {unit}: {what}\n",
                Num(plan.study.base.w0),
                Num(*value)
            ));
        }
    }
    if s.skipped_samples > 0 {
        msg.push_str(&format!(
            "  note: {} samples of the {name} window were skipped: the parameters break a rule there, or the blade-passing delay spans more than {} periods of the fastest mechanical mode, where the exact count is not known to certify (Hopf points there are not looked for)\n",
            s.skipped_samples,
            drillsweep_model::params::CERTIFIED_DELAY.1
        ));
    }
    // The range is the Galerkin ODE's at both ends; the exact Hopf point printed above
    // is not one of its ends.
    for b in &s.bistable {
        if along_w0 {
            msg.push_str(&format!(
                "  bistable at Omega0 {} rad/s: W0 {:.1} - {:.1} N at N = {} (fold - Hopf of the Galerkin ODE; exact Hopf {:.1} N)\n",
                b.omega0, b.fold, b.hopf, plan.orbits.modes, b.exact_hopf
            ));
        } else {
            let ends = if b.fold < b.hopf {
                "fold - Hopf"
            } else {
                "Hopf - fold"
            };
            let at = if name == "omega0" {
                String::new()
            } else {
                format!("Omega0 {} rad/s, ", b.omega0)
            };
            msg.push_str(&format!(
                "  bistable at {at}W0 {} N: {name} {} - {} {unit} at N = {} ({ends} of the Galerkin ODE; exact Hopf {} {unit})\n",
                Num(b.w0),
                Num(b.fold.min(b.hopf)),
                Num(b.fold.max(b.hopf)),
                plan.orbits.modes,
                Num(b.exact_hopf)
            ));
        }
    }
    write_out(out, &msg)
}

/// `drillsweep frontier`: the first-event frontier to Parquet.
pub fn frontier(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    settings::threads(a.threads)?;
    let overrides = a.study.overrides()?;
    let plan = load_with(Some(&a.spec), &overrides, Spec::frontier)?;
    plan.study.check_points()?;
    let output = a
        .output
        .clone()
        .unwrap_or_else(|| plan.study.output.clone());
    let _lock = claim(&output, None, &plan.study.owner(), a.force)?;
    let progress = Progress::new(!a.quiet);
    let exec = Executor::new(a.threads, &progress)?;
    let s = frontier::run(&plan, &exec, &mut ParquetSink::new(&output))?;
    write_out(
        out,
        &format!(
            "{}: {} frontier points from {} grid points ({} ok, {} invalid_params, {} failed) and {} bisection runs in {:.2} s\n",
            output.display(),
            s.points,
            s.grid_points,
            s.ok,
            s.invalid,
            s.failed,
            s.bisections,
            s.seconds
        ),
    )
}

/// `drillsweep merge`: a directory of shard files into one file, identical to a
/// single-process run's.
pub fn merge(a: &MergeArgs, out: &mut dyn Write) -> Result<()> {
    // The output first: a merge that could not write its file refuses before reading.
    if let Some(o) = &a.output {
        drillsweep_sweep::io::check_target(o)?;
    }
    let m = drillsweep_sweep::merge::plan(&a.dir, a.output.as_deref())?;
    let _lock = claim(m.output(), None, &m.owner(), a.force)?;
    let s = drillsweep_sweep::merge::write(&m)?;
    write_out(
        out,
        &format!(
            "{}: {} points from {} shard(s) in {}, {} row group(s), in {:.2} s\n",
            s.output.display(),
            s.points,
            s.shards,
            a.dir.display(),
            s.row_groups,
            s.seconds
        ),
    )
}

/// `drillsweep slurm`: the sbatch scripts of a sharded run (and, with --submit, the
/// jobs). The spec must have something for `drillsweep run` to compute, checked before
/// anything is written.
pub fn slurm(a: &SlurmArgs, out: &mut dyn Write) -> Result<()> {
    let overrides = a.study.overrides()?;
    let plan = load_with(Some(&a.spec), &overrides, Spec::sweep)?;
    plan.study.check_points()?;
    let options = crate::slurm::SlurmOptions {
        shards: a.shards,
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus: a.cpus,
    };
    let cwd = std::env::current_dir().map_err(|e| SweepError::io(".", e))?;
    let exe = std::env::current_exe().map_err(|e| SweepError::io("<current executable>", e))?;
    let job = crate::slurm::job(&plan.study, &a.spec, &exe, &cwd, options)?;
    let scripts = crate::slurm::scripts(&job)?;
    crate::slurm::write(&scripts)?;
    let mut msg = format!(
        "wrote {} (array job: {} shard(s) of {} points) and {} (merge job)\n",
        scripts.array_path.display(),
        a.shards,
        job.points,
        scripts.merge_path.display()
    );
    if a.submit {
        let (array, merge) = crate::slurm::submit(&scripts)?;
        msg.push_str(&format!(
            "submitted array job {array} (tasks 0-{}) and merge job {merge} (--dependency=afterok:{array})\n",
            a.shards - 1
        ));
    } else {
        msg.push_str(&format!(
            "submit with:\n  {}\n",
            crate::slurm::submit_command(&scripts.array_path, &scripts.merge_path)
        ));
    }
    msg.push_str(&format!(
        "shards go to {}/, the merged file to {}\n",
        scripts.dataset.display(),
        scripts.merged.display()
    ));
    write_out(out, &msg)
}
