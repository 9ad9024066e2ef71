//! The commands behind the CLI. Each takes its parsed arguments and writes its output
//! to a writer, so that it can be tested without a process.

use crate::cli::flag_error;
use crate::cli::{
    Cli, Command, MergeArgs, RunArgs, SimulateArgs, SlurmArgs, SpecArgs, StabilityArgs,
};
use crate::error::{Error, Result};
use crate::report::{SimulateReport, StabilityReport};
use crate::settings::{
    InvalidSetting, PerturbationInput, SimulationInput, StabilityInput, DEFAULT_SAMPLE_DT,
};
use crate::spec::{Spec, SpecError, DEFAULT_SPEC, DEFAULT_SPEC_PATH};
use drillsweep_model::simulate::{Perturbation, SimError, Simulator, Trajectory};
use drillsweep_model::stability::Workspace;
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
    let opts = StabilityInput {
        tolerance: Some(a.tolerance),
        method: Some(a.method),
        ..StabilityInput::default()
    }
    .options()
    .map_err(flag_error)?;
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

/// Reads and validates a spec file (or the embedded default), and takes the plan of a
/// command from it.
fn load<T>(
    path: Option<&std::path::Path>,
    plan: impl FnOnce(Spec) -> std::result::Result<T, SpecError>,
) -> Result<T> {
    let (name, text) = match path {
        Some(p) => (
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?,
        ),
        None => (DEFAULT_SPEC_PATH.to_string(), DEFAULT_SPEC.to_string()),
    };
    Spec::parse(&text)
        .and_then(plan)
        .map_err(|e| Error::spec(name, e))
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
    let plan = load(a.spec.as_deref(), Spec::sweep)?;
    // A shard goes to `<output stem>/part-K-of-N.parquet` unless --output says otherwise.
    let output = match (&a.output, shard) {
        (Some(o), _) => o.clone(),
        (None, Some(s)) => crate::shard::shard_output(&plan.study.output, s),
        (None, None) => plan.study.output.clone(),
    };
    let sharded = shard.is_some();
    let shard = shard.unwrap_or(crate::shard::Shard::WHOLE);
    let progress = crate::progress::Progress::new(!a.quiet);
    let exec = crate::exec::Executor::new(a.threads, &progress)?;
    let mut sink =
        crate::sink::ParquetSink::with_checkpoints(&output, plan.run_hash(shard), a.resume);
    let s = crate::sweep::run(&plan, shard, &exec, &mut sink)?;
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

/// Maps a simulation setup error to the flag that caused it.
fn sim_flag_error(e: SimError, a: &SimulateArgs) -> Error {
    let (flag, value) = match &e {
        SimError::Option { .. } | SimError::Perturbation { .. } => {
            return flag_error(InvalidSetting::of_simulation(&e))
        }
        SimError::NoInitialRotation { .. } => ("--dw", a.dw.unwrap_or(0.0).to_string()),
        SimError::NoLeadingEigenvector { .. } => {
            ("--eigenvector", a.eigenvector.unwrap_or(0.0).to_string())
        }
        SimError::ModesMismatch { .. } => ("--modes", a.point.modes.to_string()),
    };
    Error::Flag {
        flag,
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
    let opts = SimulationInput {
        horizon: Some(a.horizon),
        rtol: Some(a.rtol),
        method: Some(a.method),
        sample_dt: a
            .trajectory
            .as_ref()
            .map(|_| a.sample_dt.unwrap_or(DEFAULT_SAMPLE_DT)),
    }
    .options()
    .map_err(flag_error)?;
    let pert = PerturbationInput {
        dx: a.dx,
        dv: a.dv,
        dw: a.dw,
        eigenvector: a.eigenvector,
    }
    .resolve(Perturbation::Offsets {
        dx: 0.0,
        dv: 0.0,
        dw: 0.0,
    })
    .map_err(flag_error)?;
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
    crate::settings::threads(threads).map_err(flag_error)?;
    Ok(())
}

/// `drillsweep lobes`: the stability boundary to Parquet.
pub fn lobes(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    check_threads(a.threads)?;
    let plan = load(Some(&a.spec), Spec::lobes)?;
    let output = a
        .output
        .clone()
        .unwrap_or_else(|| plan.study.output.clone());
    let progress = crate::progress::Progress::new(!a.quiet);
    let exec = crate::exec::Executor::new(a.threads, &progress)?;
    let s = crate::lobes::run(&plan, &exec, &mut crate::sink::ParquetSink::new(&output))?;
    write_out(
        out,
        &format!(
            "{}: {} Hopf points on {} lobes ({} on the stability boundary) and {} double Hopf points, Omega0 {}-{} rad/s, in {:.2} s\n",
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

/// `drillsweep frontier`: the first-event frontier to Parquet.
pub fn frontier(a: &SpecArgs, out: &mut dyn Write) -> Result<()> {
    check_threads(a.threads)?;
    let plan = load(Some(&a.spec), Spec::frontier)?;
    let output = a
        .output
        .clone()
        .unwrap_or_else(|| plan.study.output.clone());
    let progress = crate::progress::Progress::new(!a.quiet);
    let exec = crate::exec::Executor::new(a.threads, &progress)?;
    let s = crate::frontier::run(&plan, &exec, &mut crate::sink::ParquetSink::new(&output))?;
    write_out(
        out,
        &format!(
            "{}: {} frontier points from {} grid points in {:.2} s\n",
            output.display(),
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
    let study = load(Some(&a.spec), |s| Ok(s.study))?;
    let options = crate::slurm::SlurmOptions {
        shards: a.shards,
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus: a.cpus,
    };
    let cwd = std::env::current_dir().map_err(|e| Error::io(".", e))?;
    let exe = std::env::current_exe().map_err(|e| Error::io("<current executable>", e))?;
    let job = crate::slurm::job(&study, &a.spec, &exe, &cwd, options)?;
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
