//! `drillsweep check SPEC`: the validation of `run`, `lobes`, `frontier` and `orbits`, and the
//! plan it gives, printed without computing anything or writing any file.

use super::{load_with, write_report};
use crate::cli::CheckArgs;
use crate::error::Result;
use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::Perturbation;
use drillsweep_model::Parameter;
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
    /// The file it writes.
    output: String,
    /// Points, simulations, Hopf points or orbits counted by the estimate.
    units: u64,
    core_seconds: f64,
    wall_seconds: f64,
    /// The parts of the estimate: what is counted, how many, seconds of one core each.
    parts: Vec<drillsweep_sweep::cost::Part>,
}

/// The `[orbits]` part of a check.
#[derive(Debug, Serialize)]
struct OrbitsReport {
    omega0: usize,
    /// The W0 window of a branch in W0 (N); `null` for another parameter.
    w0: Option<(f64, f64)>,
    /// The parameter continued.
    parameter: &'static str,
    /// Its unit.
    unit: &'static str,
    /// Its window (its unit).
    window: (f64, f64),
    /// The W0 of a branch in another parameter (N).
    at_w0: Option<f64>,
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
    lobes_resolution: Option<f64>,
    lobes_criticality: Option<&'static str>,
    frontier_tolerance: Option<f64>,
    orbits: Option<OrbitsReport>,
    /// Settings of the spec that have no effect, one sentence each.
    notes: Vec<String>,
    output: String,
    row_group: usize,
    chunks: u64,
    max_shards: u64,
    threads: usize,
}

fn perturbation(p: &Perturbation) -> String {
    match *p {
        Perturbation::Offsets { dx, dv, dw } => format!(
            "dx = {} m, dv = {} m/s, dw = {} rad/s",
            fmt_num(dx),
            fmt_num(dv),
            fmt_num(dw)
        ),
        Perturbation::Eigenvector { amplitude } => {
            format!("eigenvector, amplitude {}", fmt_num(amplitude))
        }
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
    let mut add = |command, output: &std::path::Path, c: Cost| {
        out.push(CommandReport {
            command,
            output: output.display().to_string(),
            units: c.units,
            core_seconds: c.core_seconds,
            wall_seconds: c.wall_seconds(threads),
            parts: c.parts,
        })
    };
    if spec.stability.is_some() || spec.simulation.is_some() {
        let p = spec.clone().sweep()?;
        add("run", &p.study.output, cost::sweep(&p));
    }
    if spec.lobes.is_some() {
        let p = spec.clone().lobes()?;
        add("lobes", &p.study.output, cost::lobes(&p));
    }
    // A [frontier] table says the spec is meant for `drillsweep frontier`: its
    // requirements are errors here, as they are there.
    if spec.frontier.is_some() {
        let p = spec.clone().frontier()?;
        add("frontier", &p.study.output, cost::frontier(&p));
    }
    if spec.orbits.is_some() {
        let p = spec.clone().orbits()?;
        add("orbits", &p.study.output, cost::orbits(&p));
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
        lobes_resolution: spec.lobes.as_ref().map(|l| l.resolution),
        lobes_criticality: spec.lobes.as_ref().map(|l| l.criticality.as_str()),
        frontier_tolerance: spec.frontier,
        orbits: spec.orbits.as_ref().map(|o| OrbitsReport {
            omega0: o.omega0.len(),
            w0: (o.parameter == Parameter::W0).then_some(o.branch.window),
            parameter: o.parameter.name(),
            unit: o.parameter.unit(),
            window: o.branch.window,
            at_w0: (o.parameter != Parameter::W0).then_some(spec.study.base.w0),
            modes: o.modes,
            hopf: o.hopf.as_str(),
            max_points: o.branch.max_points,
            through_switches: o.branch.through_switches,
            stop_after: o.branch.stop_after.as_str(),
        }),
        notes: super::spec_notes(spec),
        output: spec.outputs.of(spec.outputs.own).display().to_string(),
        row_group: s.row_group,
        chunks: points.div_ceil(s.row_group as u64),
        max_shards: points,
        threads,
    })
}

/// Seconds in words: `0.42 s`, `3.1 min`, `2.5 h`, `41 days`.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.2} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 3.0 * 86400.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{} days", fmt_num((s / 86400.0).round()))
    }
}

fn table(r: &CheckReport) -> String {
    let mut t = format!("{}: valid spec {:?}\n", r.spec, r.name);
    // The grid is what `run` and `frontier` compute; `lobes` and `orbits` have their own
    // window.
    let grid = r
        .commands
        .iter()
        .any(|c| c.command == "run" || c.command == "frontier");
    if grid {
        let modes: Vec<String> = r.modes.iter().map(usize::to_string).collect();
        t.push_str(&format!(
            "  grid      {} points: modes [{}]",
            r.points,
            modes.join(", ")
        ));
        for a in &r.axes {
            t.push_str(&format!(
                " x {} {} values {}..{}",
                a.name,
                a.values,
                fmt_num(a.min),
                fmt_num(a.max)
            ));
        }
        t.push('\n');
    }
    if let Some(s) = &r.stability {
        t.push_str(&format!(
            "  stability method {}, tolerance {} 1/s, verify_radius {}\n",
            s.method,
            fmt_num(s.tolerance),
            fmt_num(s.verify_radius)
        ));
    }
    if let Some(s) = &r.simulation {
        t.push_str(&format!(
            "  simulation horizon {} s, rtol {}, method {}, max_steps {}, until {}, window {}, perturbation {}\n",
            fmt_num(s.horizon), fmt_num(s.rtol), s.method, s.max_steps, s.until, fmt_num(s.window), s.perturbation
        ));
    }
    if let (Some(k), Some((a, b))) = (r.lobes_omega0, r.lobes_w0) {
        t.push_str(&format!(
            "  lobes     {k} Omega0 values, W0 window {}..{} N, resolution {}, criticality {}\n",
            fmt_num(a),
            fmt_num(b),
            fmt_num(r.lobes_resolution.unwrap_or_default()),
            r.lobes_criticality.unwrap_or_default()
        ));
    }
    if let Some(f) = r.frontier_tolerance {
        t.push_str(&format!("  frontier  tolerance {} N\n", fmt_num(f)));
    }
    if let Some(o) = &r.orbits {
        let window = match o.at_w0 {
            None => format!(
                "W0 window {}..{} N",
                fmt_num(o.window.0),
                fmt_num(o.window.1)
            ),
            Some(w0) => format!(
                "{} window {}..{} {} at W0 = {} N",
                o.parameter,
                fmt_num(o.window.0),
                fmt_num(o.window.1),
                o.unit,
                fmt_num(w0)
            ),
        };
        let speeds = if o.parameter == "omega0" {
            String::new()
        } else {
            format!("{} Omega0 values, ", o.omega0)
        };
        t.push_str(&format!(
            "  orbits    {speeds}{window}, N = {}, Hopf points: {}, at most {} rows per branch, {}, stop after: {}\n",
            o.modes, o.hopf, o.max_points,
            if o.through_switches { "through grazing and stick" } else { "ending at the first grazing or stick touch" },
            o.stop_after
        ));
    }
    for n in &r.notes {
        t.push_str(&format!("  note      {n}\n"));
    }
    for c in &r.commands {
        t.push_str(&format!("  {:<9} writes {}", c.command, c.output));
        if c.command == "run" {
            t.push_str(&format!(
                " (row_group {}: {} chunk(s); --shard K/N with N up to {})",
                r.row_group, r.chunks, r.max_shards
            ));
        }
        t.push('\n');
    }
    for c in &r.commands {
        t.push_str(&format!(
            "  {:<9} estimated {} on one core, {} on {} thread(s) ({} computations)\n",
            c.command,
            duration(c.core_seconds),
            duration(c.wall_seconds),
            r.threads,
            c.units
        ));
        for p in &c.parts {
            t.push_str(&format!(
                "  {:<9}   {} {} x {} s\n",
                "",
                fmt_num(p.count),
                p.what,
                fmt_num(p.seconds)
            ));
        }
    }
    t
}

/// `drillsweep check SPEC`.
pub fn check(a: &CheckArgs, out: &mut dyn Write) -> Result<()> {
    let threads = drillsweep_sweep::settings::threads(None)?;
    let path = a.spec.display().to_string();
    let overrides = a.study.overrides()?;
    let (r, study) = load_with(Some(&a.spec), &overrides, |spec| {
        let r = report(&path, &spec, threads)?;
        Ok((r, spec.study))
    })?;
    // `run` and `frontier` refuse a grid without a valid point before any work, with
    // this error: `check` says the same.
    if r.commands
        .iter()
        .any(|c| matches!(c.command, "run" | "frontier"))
    {
        study.check_points()?;
    }
    write_report(out, a.json, &r, table(&r))
}
