//! The commands of one point: `drillsweep stability` and `drillsweep simulate`.

use super::{claim, write_report};
use crate::cli::{SimulateArgs, StabilityArgs};
use crate::error::{CliError, Result};
use crate::report::{SimulateReport, StabilityReport};
use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::{Perturbation, SimError, Simulator};
use drillsweep_model::stability::Workspace;
use drillsweep_model::Model;
use drillsweep_sweep::io::trajectory::{self, TrajectoryWriter};
use drillsweep_sweep::io::{Owner, TrajectoryRun};
use drillsweep_sweep::settings::InvalidSetting;
use std::io::Write;

/// `drillsweep stability`: one point's verified spectrum.
pub fn stability(a: &StabilityArgs, out: &mut dyn Write) -> Result<()> {
    let (params, n, _) = a.point.resolve()?;
    let opts = a.input().options()?;
    let model = Model::with_modes(params, n)?;
    let mut ws = Workspace::new(n);
    let s = ws.analyze(&model, &opts);
    let report = StabilityReport::new(&model, &s, ws.roots());
    write_report(out, a.json, &report, report.table())
}

/// A simulation setup error, as the flag that caused it.
fn sim_flag_error(e: SimError, a: &SimulateArgs) -> CliError {
    let (flag, value) = match &e {
        SimError::Option { .. } | SimError::Perturbation { .. } => {
            return InvalidSetting::of_simulation(&e).into()
        }
        // The initial bit speed comes from the eigenvector when one is given.
        SimError::NoInitialRotation { .. } => match a.eigenvector {
            Some(amp) => ("--eigenvector", fmt_num(amp)),
            None => ("--dw", fmt_num(a.dw.unwrap_or(0.0))),
        },
        SimError::NoLeadingEigenvector { .. } => {
            ("--eigenvector", fmt_num(a.eigenvector.unwrap_or(0.0)))
        }
        // `simulate` starts from the steady state, so neither can happen from its flags.
        SimError::ModesMismatch { .. } | SimError::PhaseMismatch { .. } => (
            "--modes",
            a.point
                .modes
                .map_or_else(|| "default".into(), |m| m.to_string()),
        ),
        // The modal basis of this N could not be built.
        SimError::Expo(_) => ("--method", "expo".to_string()),
    };
    CliError::flag(flag, value, e.to_string())
}

/// `drillsweep simulate`: one run from a perturbed steady state.
pub fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let (params, n, overrides) = a.point.resolve()?;
    let opts = a.input()?.options()?;
    let pert = a.perturbation().resolve(Perturbation::Offsets {
        dx: 0.0,
        dv: 0.0,
        dw: 0.0,
    })?;
    let model = Model::with_modes(params, n)?;
    // The trajectory's size and path are checked (and the path locked) before the run;
    // its samples go to the file as the run makes them, one row group in memory.
    let mut writer = match (&a.trajectory, opts.sample_dt) {
        (Some(path), Some(dt)) => {
            trajectory::check_size(opts.horizon, dt, n)?;
            let lock = claim(path, None, &Owner::trajectory(), a.force)?;
            Some((TrajectoryWriter::create(path, n)?, lock, path))
        }
        _ => None,
    };
    let mut sim = Simulator::new(n);
    let r = match writer.as_mut() {
        Some((w, _, _)) => sim.run_sampled(&model, &pert, &opts, w),
        None => sim.run(&model, &pert, &opts, None),
    }
    .map_err(|e| sim_flag_error(e, a))?;
    let mut report = SimulateReport::new(&model, &pert, &opts, &r, sim.events());
    if let Some((w, _lock, path)) = writer.take() {
        let meta = TrajectoryRun {
            params: &params,
            modes: n,
            perturbation: &pert,
            options: &opts,
            outcome: report.outcome,
            termination: report.termination,
            events: sim.events(),
            overrides: &overrides,
        }
        .metadata();
        report.samples = w.finish(&meta)? as usize;
        report.trajectory = Some(path.display().to_string());
    }
    write_report(out, a.json, &report, report.table())
}
