//! `drillsweep check SPEC`: the validation of `run`, `lobes`, `frontier` and `orbits`, and the
//! plan it gives, printed without computing anything or writing any file.

use super::{load, write_report};
use crate::cli::CheckArgs;
use crate::error::Result;
use drillsweep_model::simulate::Perturbation;
use drillsweep_sweep::cost::{self, Cost};
use drillsweep_sweep::plan::SimulationPlan;
use drillsweep_sweep::spec::{Spec, SpecError};
use serde::Serialize;
use std::io::Write;

/// One swept axis.
#[derive(Debug, Serialize)]
struct AxisReport {
    name: String,
    values: usize,
    min: f64,
    max: f64,
}

/// The `[simulation]` settings.
#[derive(Debug, Serialize)]
struct SimulationReport {
    horizon: f64,
    rtol: f64,
    method: &'static str,
    max_steps: u64,
    until: &'static str,
    window: f64,
    perturbation: String,
}

/// The `[stability]` settings.
#[derive(Debug, Serialize)]
struct StabilityReport {
    method: &'static str,
    tolerance: f64,
    verify_radius: f64,
}

/// The plan of one command, with its estimated cost.
#[derive(Debug, Serialize)]
struct CommandReport {
    command: &'static str,
    /// Points, simulations or Omega0 values counted by the estimate.
    units: u64,
    core_seconds: f64,
    wall_seconds: f64,
}

/// The `[orbits]` part of a check.
#[derive(Debug, Serialize)]
struct OrbitsReport {
    omega0: usize,
    w0: (f64, f64),
    modes: usize,
    hopf: &'static str,
    max_points: usize,
    through_switches: bool,
    stop_after: &'static str,
}

/// What `drillsweep check` prints.
#[derive(Debug, Serialize)]
struct CheckReport {
    spec: String,
    name: String,
    valid: bool,
    commands: Vec<CommandReport>,
    points: u64,
    modes: Vec<usize>,
    axes: Vec<AxisReport>,
    stability: Option<StabilityReport>,
    simulation: Option<SimulationReport>,
    lobes_omega0: Option<usize>,
    lobes_w0: Option<(f64, f64)>,
    frontier_tolerance: Option<f64>,
    orbits: Option<OrbitsReport>,
    output: String,
    row_group: usize,
    chunks: u64,
    max_shards: u64,
    threads: usize,
}

fn perturbation(p: &Perturbation) -> String {
    match p {
        Perturbation::Offsets { dx, dv, dw } => {
            format!("dx = {dx} m, dv = {dv} m/s, dw = {dw} rad/s")
        }
        Perturbation::Eigenvector { amplitude } => format!("eigenvector, amplitude {amplitude}"),
    }
}

fn simulation(s: &SimulationPlan) -> SimulationReport {
    SimulationReport {
        horizon: s.options.horizon,
        rtol: s.options.rtol,
        method: s.options.method.as_str(),
        max_steps: s.options.max_steps,
        until: s.options.until.as_str(),
        window: s.options.window,
        perturbation: perturbation(&s.perturbation),
    }
}

/// The plans of the commands the spec serves, each checked as that command checks it.
fn commands(spec: &Spec, threads: usize) -> std::result::Result<Vec<CommandReport>, SpecError> {
    let mut out = Vec::new();
    let mut add = |command, c: Cost| {
        out.push(CommandReport {
            command,
            units: c.units,
            core_seconds: c.core_seconds,
            wall_seconds: c.wall_seconds(threads),
        })
    };
    if spec.stability.is_some() || spec.simulation.is_some() {
        add("run", cost::sweep(&spec.clone().sweep()?));
    }
    if spec.lobes.is_some() {
        add("lobes", cost::lobes(&spec.clone().lobes()?));
    }
    // A [frontier] table says the spec is meant for `drillsweep frontier`: its
    // requirements are errors here, as they are there.
    if spec.frontier.is_some() {
        add("frontier", cost::frontier(&spec.clone().frontier()?));
    }
    if spec.orbits.is_some() {
        add("orbits", cost::orbits(&spec.clone().orbits()?));
    }
    Ok(out)
}

fn report(path: &str, spec: &Spec, threads: usize) -> std::result::Result<CheckReport, SpecError> {
    let commands = commands(spec, threads)?;
    let s = &spec.study;
    let points = s.grid.len();
    Ok(CheckReport {
        spec: path.to_string(),
        name: s.name.clone(),
        valid: true,
        commands,
        points,
        modes: s.grid.modes.clone(),
        axes: s
            .grid
            .axes
            .iter()
            .map(|a| AxisReport {
                name: a.name.to_string(),
                values: a.values.len(),
                min: a.values.iter().copied().fold(f64::INFINITY, f64::min),
                max: a.values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            })
            .collect(),
        stability: spec.stability.map(|o| StabilityReport {
            method: o.method.as_str(),
            tolerance: o.tolerance,
            verify_radius: o.verify_radius,
        }),
        simulation: spec.simulation.as_ref().map(simulation),
        lobes_omega0: spec.lobes.as_ref().map(|l| l.omega0.len()),
        lobes_w0: spec.lobes.as_ref().map(|l| l.w0_range),
        frontier_tolerance: spec.frontier,
        orbits: spec.orbits.as_ref().map(|o| OrbitsReport {
            omega0: o.omega0.len(),
            w0: o.branch.w0_range,
            modes: o.modes,
            hopf: o.hopf.as_str(),
            max_points: o.branch.max_points,
            through_switches: o.branch.through_switches,
            stop_after: o.branch.stop_after.as_str(),
        }),
        output: s.output.display().to_string(),
        row_group: s.row_group,
        chunks: points.div_ceil(s.row_group as u64),
        max_shards: points,
        threads,
    })
}

/// Seconds in words: `0.42 s`, `3.1 min`, `2.5 h`.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.2} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

fn table(r: &CheckReport) -> String {
    let mut t = format!("{}: valid spec {:?}\n", r.spec, r.name);
    let modes: Vec<String> = r.modes.iter().map(usize::to_string).collect();
    t.push_str(&format!(
        "  grid      {} points: modes [{}]",
        r.points,
        modes.join(", ")
    ));
    for a in &r.axes {
        t.push_str(&format!(
            " x {} {} values {}..{}",
            a.name, a.values, a.min, a.max
        ));
    }
    t.push('\n');
    if let Some(s) = &r.stability {
        t.push_str(&format!(
            "  stability method {}, tolerance {:e} 1/s, verify_radius {}\n",
            s.method, s.tolerance, s.verify_radius
        ));
    }
    if let Some(s) = &r.simulation {
        t.push_str(&format!(
            "  simulation horizon {} s, rtol {:e}, method {}, max_steps {}, until {}, window {}, perturbation {}\n",
            s.horizon, s.rtol, s.method, s.max_steps, s.until, s.window, s.perturbation
        ));
    }
    if let (Some(k), Some((a, b))) = (r.lobes_omega0, r.lobes_w0) {
        t.push_str(&format!(
            "  lobes     {k} Omega0 values, W0 window {a}..{b} N\n"
        ));
    }
    if let Some(f) = r.frontier_tolerance {
        t.push_str(&format!("  frontier  tolerance {f} N\n"));
    }
    if let Some(o) = &r.orbits {
        t.push_str(&format!(
            "  orbits    {} Omega0 values, W0 window {}..{} N, N = {}, Hopf points: {}, at most {} rows per branch, {}, stop after: {}\n",
            o.omega0, o.w0.0, o.w0.1, o.modes, o.hopf, o.max_points,
            if o.through_switches { "through grazing and stick" } else { "ending at the first grazing or stick touch" },
            o.stop_after
        ));
    }
    t.push_str(&format!(
        "  output    {} (row_group {}: {} chunk(s); --shard K/N with N up to {})\n",
        r.output, r.row_group, r.chunks, r.max_shards
    ));
    for c in &r.commands {
        t.push_str(&format!(
            "  {:<9} estimated {} on one core, {} on {} thread(s) ({} computations)\n",
            c.command,
            duration(c.core_seconds),
            duration(c.wall_seconds),
            r.threads,
            c.units
        ));
    }
    t
}

/// `drillsweep check SPEC`.
pub fn check(a: &CheckArgs, out: &mut dyn Write) -> Result<()> {
    let threads = drillsweep_sweep::settings::threads(None)?;
    let path = a.spec.display().to_string();
    let r = load(Some(&a.spec), |spec| report(&path, &spec, threads))?;
    write_report(out, a.json, &r, table(&r))
}
