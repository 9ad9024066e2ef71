//! The commands behind the CLI. Each takes its parsed arguments and writes its output
//! to a writer, so that it can be tested without a process.

use crate::cli::{
    Cli, Command, MergeArgs, RunArgs, SimulateArgs, SlurmArgs, SpecArgs, StabilityArgs,
};
use crate::error::{Error, Result};
use crate::report::{SimulateReport, StabilityReport};
use drillsweep_model::simulate::{Perturbation, SimError, SimOptions, Simulator, Trajectory};
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::Model;
use std::io::Write;

/// Runs the parsed command line, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Stability(a) => stability(&a, out),
        Command::Simulate(a) => simulate(&a, out),
        Command::Run(a) => run_sweep(&a, out),
        Command::Lobes(a) => lobes(&a, out),
        Command::Frontier(a) => frontier(&a, out),
        Command::Merge(a) => merge(&a, out),
        Command::Slurm(a) => slurm(&a, out),
        Command::Plot(a) => plot(&a, out),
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
        method: a.method,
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
    check_threads(a.threads)?;
    let shard = a
        .shard
        .as_deref()
        .map(|s| {
            s.parse::<crate::shard::Shard>().map_err(|e| Error::Flag {
                flag: "--shard",
                value: s.to_string(),
                rule: e.0,
            })
        })
        .transpose()?;
    let plan = load_plan(a.spec.as_deref())?;
    if plan.stability.is_none() && plan.simulation.is_none() {
        return Err(Error::Spec {
            path: a.spec.as_ref().map_or(crate::spec::DEFAULT_SPEC_PATH.into(), |p| p.display().to_string()),
            message: "nothing for `drillsweep run` to compute: add a [stability] and/or a [simulation] table".into(),
        });
    }
    // A shard goes to `<output stem>/part-K-of-N.parquet` unless --output says otherwise.
    let output = match (&a.output, shard) {
        (None, Some(s)) => Some(crate::shard::shard_output(&plan.output, s)),
        (o, _) => o.clone(),
    };
    let opts = crate::runner::RunOptions {
        threads: a.threads,
        resume: a.resume,
        progress: !a.quiet,
        output,
        shard: shard.unwrap_or(crate::shard::Shard::WHOLE),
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
    let plural = if s.threads == 1 { "" } else { "s" };
    msg.push_str(&format!(
        ") in {:.2} s on {} thread{plural}",
        s.seconds, s.threads
    ));
    if let Some(sh) = shard {
        msg.push_str(&format!(
            "; shard {}/{} of {} points",
            sh.index,
            sh.count,
            plan.grid.len()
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

/// Default trajectory sampling interval (s) of `drillsweep simulate --trajectory`.
pub const DEFAULT_SAMPLE_DT: f64 = 0.01;

/// Maps a simulation setup error to the flag that caused it.
fn sim_flag_error(e: SimError, a: &SimulateArgs) -> Error {
    let flag = |field: &str| -> &'static str {
        match field {
            "horizon" => "--horizon",
            "rtol" | "atol" => "--rtol",
            "sample_dt" => "--sample-dt",
            "dx" => "--dx",
            "dv" => "--dv",
            "dw" => "--dw",
            "eigenvector" => "--eigenvector",
            _ => "--modes",
        }
    };
    let (f, value) = match &e {
        SimError::Option { field, value, .. } | SimError::Perturbation { field, value, .. } => {
            (flag(field), value.to_string())
        }
        SimError::NoInitialRotation { .. } => ("--dw", a.dw.unwrap_or(0.0).to_string()),
        SimError::NoLeadingEigenvector { .. } => {
            ("--eigenvector", a.eigenvector.unwrap_or(0.0).to_string())
        }
        SimError::ModesMismatch { .. } => ("--modes", a.point.modes.to_string()),
    };
    Error::Flag {
        flag: f,
        value,
        rule: e.to_string(),
    }
}

/// `drillsweep simulate`: one run from a perturbed steady state.
pub fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let (params, n) = a.point.resolve()?;
    if let (Some(dt), None) = (a.sample_dt, &a.trajectory) {
        return Err(Error::Flag {
            flag: "--sample-dt",
            value: dt.to_string(),
            rule: "needs --trajectory PATH".to_string(),
        });
    }
    let pert = match a.eigenvector {
        Some(amplitude) => Perturbation::Eigenvector { amplitude },
        None => Perturbation::Offsets {
            dx: a.dx.unwrap_or(0.0),
            dv: a.dv.unwrap_or(0.0),
            dw: a.dw.unwrap_or(0.0),
        },
    };
    let sample_dt = a
        .trajectory
        .as_ref()
        .map(|_| a.sample_dt.unwrap_or(DEFAULT_SAMPLE_DT));
    let opts = SimOptions {
        horizon: a.horizon,
        rtol: a.rtol,
        sample_dt,
        method: a.method,
        ..SimOptions::default()
    };
    opts.validate().map_err(|e| sim_flag_error(e, a))?;
    pert.validate().map_err(|e| sim_flag_error(e, a))?;
    let model = Model::with_modes(params, n)?;
    let mut sim = Simulator::new(n);
    let mut tr = Trajectory::default();
    let r = sim
        .run(&model, &pert, &opts, a.trajectory.as_ref().map(|_| &mut tr))
        .map_err(|e| sim_flag_error(e, a))?;
    let mut report = SimulateReport::new(&model, &pert, &opts, &r, sim.events());
    if let Some(path) = &a.trajectory {
        let meta = crate::io::TrajectoryRun {
            params: &params,
            modes: n,
            perturbation: &pert,
            options: &opts,
            outcome: report.outcome,
            termination: report.termination,
        }
        .metadata();
        crate::io::write_trajectory(path, &tr, n, &meta)?;
        report.trajectory = Some(path.display().to_string());
        report.samples = tr.len();
    }
    if a.json {
        let mut j = serde_json::to_string(&report).expect("report serializes");
        j.push('\n');
        write_out(out, &j)
    } else {
        write_out(out, &report.table())
    }
}

fn check_threads(threads: Option<usize>) -> Result<()> {
    if threads == Some(0) {
        return Err(Error::Flag {
            flag: "--threads",
            value: "0".into(),
            rule: "must be >= 1".into(),
        });
    }
    Ok(())
}

/// `drillsweep lobes`: the stability boundary to Parquet.
pub fn lobes(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    check_threads(a.threads)?;
    let plan = load_plan(Some(&a.spec))?;
    if plan.lobes.is_none() {
        return Err(Error::Spec {
            path: a.spec.display().to_string(),
            message: "no [lobes] table: `drillsweep lobes` needs one (see the README)".into(),
        });
    }
    let s = crate::lobes::run(&plan, a.output.clone(), a.threads, !a.quiet)?;
    write_out(
        out,
        &format!(
            "{}: {} Hopf points on {} lobes ({} on the stability boundary) and {} double Hopf points, Omega0 {}-{} rad/s, in {:.2} s\n",
            s.output.display(),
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

/// `drillsweep frontier`: the first-event frontier to Parquet.
pub fn frontier(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    check_threads(a.threads)?;
    let plan = load_plan(Some(&a.spec))?;
    if plan.simulation.is_none() || plan.frontier_tolerance.is_none() {
        return Err(Error::Spec {
            path: a.spec.display().to_string(),
            message: "`drillsweep frontier` needs a [simulation] table and a [frontier] table with `tolerance` (N)".into(),
        });
    }
    let s = crate::frontier::run(&plan, a.output.clone(), a.threads, !a.quiet)?;
    write_out(
        out,
        &format!(
            "{}: {} frontier points from {} grid points in {:.2} s\n",
            s.output.display(),
            s.points,
            s.grid_points,
            s.seconds
        ),
    )
}

/// `drillsweep merge`: a directory of shard files into one file, identical to a
/// single-process run's.
pub fn merge(a: &MergeArgs, out: &mut dyn Write) -> Result<()> {
    let s = crate::merge::merge(&a.dir, a.output.as_deref())?;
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

/// `drillsweep slurm`: the sbatch scripts of a sharded run (and, with --submit, the jobs).
pub fn slurm(a: &SlurmArgs, out: &mut dyn Write) -> Result<()> {
    let plan = load_plan(Some(&a.spec))?;
    let options = crate::slurm::SlurmOptions {
        shards: a.shards,
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus: a.cpus,
    };
    let cwd = std::env::current_dir().map_err(|e| Error::io(".", e))?;
    let exe = std::env::current_exe().map_err(|e| Error::io("<current executable>", e))?;
    let job = crate::slurm::job(&plan, &a.spec, &exe, &cwd, options)?;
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

/// `drillsweep plot`: one chart (SVG or PNG) of a Parquet file.
pub fn plot(a: &crate::plot::PlotArgs, out: &mut dyn Write) -> Result<()> {
    let s = crate::plot::plot(a)?;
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
