//! One grid point of a sweep: the model at the point, its stability verdict and its
//! simulation, as one [`Row`]. A numerical failure is a value (status `failed` with
//! the reason), and invalid parameters are a row too (`invalid_params`).

use crate::plan::{SimulationPlan, SweepPlan};
use crate::row::{Row, SimulationCols, StabilityCols, Status};
use drillsweep_model::params::fmt_num;
use drillsweep_model::simulate::{EventKind, Outcome, Simulator};
use drillsweep_model::stability::{Stability, StabilityOptions, StabilityStatus, Workspace};
use drillsweep_model::{Galerkin, Model, Params};
use std::collections::HashMap;
use std::sync::Arc;

/// The Galerkin matrices of every N of a grid, built once.
pub type Galerkins = HashMap<usize, Arc<Galerkin>>;

/// The Galerkin matrices of each of `modes`.
pub fn galerkins(modes: &[usize]) -> Galerkins {
    modes
        .iter()
        .map(|&n| (n, Arc::new(Galerkin::new(n))))
        .collect()
}

/// A worker thread's buffers: one stability workspace and one simulator per N.
#[derive(Default)]
pub struct Buffers {
    stability: HashMap<usize, Workspace>,
    simulators: HashMap<usize, Simulator>,
}

impl Buffers {
    /// The simulator for N modes.
    pub fn simulator(&mut self, modes: usize) -> &mut Simulator {
        self.simulators
            .entry(modes)
            .or_insert_with(|| Simulator::new(modes))
    }
}

/// Why a stability analysis has no verdict, and what would give one (`None` with a
/// verdict).
pub fn stability_message(s: &Stability, p: &Params) -> Option<String> {
    match s.status {
        StabilityStatus::Converged => None,
        StabilityStatus::Uncertified => {
            let why = s
                .failure
                .map_or("the roots are not certified".to_string(), |f| f.to_string());
            let count = s.n_unstable_exact.map_or(
                "the count on the tolerance line failed".to_string(),
                |n| {
                    format!(
                        "the exact count finds {n} roots with Re > {:e}",
                        s.tolerance
                    )
                },
            );
            let fix = match (s.suggested_modes, delay_out_of_range(p)) {
                (_, Some(delay)) => delay,
                (Some(n), None) => format!("N >= {n} (--modes) or --method exact may resolve them"),
                (None, None) => format!(
                    "a root lies on the line Re = {:e} to round-off: a slightly different tolerance decides",
                    s.tolerance
                ),
            };
            Some(format!("uncertified: {count}, but {why}; {fix}"))
        }
        other => Some(format!("no verdict: {}", other.as_str())),
    }
}

pub use drillsweep_model::params::CERTIFIED_DELAY;

/// Why the count may fail at `p`, when its delay is outside [`CERTIFIED_DELAY`]: the
/// parameters that set it, named.
fn delay_out_of_range(p: &Params) -> Option<String> {
    let d = p.derived();
    let periods = p.delay_periods();
    let (lo, hi) = CERTIFIED_DELAY;
    (!(lo..=hi).contains(&periods)).then(|| {
        format!(
            "at these parameters the blade-passing delay tau0 = 2 pi / (blades omega0) = {} s \
             (omega0 = {} rad/s, blades = {}) spans {} periods of the fastest mechanical mode, \
             outside [{}, {}] where the count is known to certify: change omega0 or blades",
            fmt_num(d.tau0),
            fmt_num(p.omega0),
            fmt_num(p.blades),
            fmt_num(periods),
            fmt_num(lo),
            fmt_num(hi)
        )
    })
}

/// Appends `m` to a row's message (`; ` between reasons).
fn add_message(row: &mut Row, m: String) {
    row.message = Some(match row.message.take() {
        Some(prev) => format!("{prev}; {m}"),
        None => m,
    });
}

/// The row of point `id` of `plan`.
pub fn evaluate(plan: &SweepPlan, galerkin: &Galerkins, buf: &mut Buffers, id: u64) -> Row {
    let study = &plan.study;
    let gp = study.grid.point(id, &study.base);
    let model = match Model::new(gp.params, galerkin[&gp.modes].clone()) {
        Ok(m) => m,
        Err(e) => {
            return Row {
                point_id: id,
                status: Status::InvalidParams,
                message: Some(e.to_string()),
                steady: None,
                stability: None,
                simulation: None,
            }
        }
    };
    let d = &model.derived;
    let mut row = Row {
        point_id: id,
        status: Status::Ok,
        message: None,
        steady: Some((d.d0, d.phi_s, d.tau0)),
        stability: None,
        simulation: None,
    };
    if let Some(opts) = plan.analyses.stability() {
        stability(&model, opts, buf, &mut row);
    }
    if let Some(sim) = plan.analyses.simulation() {
        simulation(&model, sim, buf.simulator(gp.modes), &mut row);
    }
    row
}

/// The stability columns of a row; without a verdict the row has `failed` and why.
fn stability(model: &Model, opts: &StabilityOptions, buf: &mut Buffers, row: &mut Row) {
    let n = model.modes();
    let ws = buf.stability.entry(n).or_insert_with(|| Workspace::new(n));
    let s = ws.analyze(model, opts);
    let rm = s.rightmost;
    let verdict = s.status == StabilityStatus::Converged;
    row.stability = Some(StabilityCols {
        status: s.status.as_str(),
        stable: verdict.then_some(s.stable),
        n_unstable: verdict.then_some(s.n_unstable as u32),
        spectral_abscissa: verdict.then_some(s.spectral_abscissa),
        rightmost_re: rm.map(|r| r.re),
        rightmost_im: rm.map(|r| r.im),
        rightmost_kind: rm.map(|r| r.kind.as_str()),
        rightmost_error: rm.map(|r| r.error),
        n_verified: s.n_verified as u32,
        n_spurious: s.n_spurious as u32,
        n_unstable_exact: s.n_unstable_exact.map(|n| n as u32),
        certified: s.certified,
    });
    if !verdict {
        row.status = Status::Failed;
        let why = stability_message(&s, &model.params).unwrap_or_default();
        row.message = Some(format!("stability: {}: {why}", s.status.as_str()));
    }
}

/// The simulation columns of a row; a failed run makes the row `failed`, with why.
fn simulation(model: &Model, sim: &SimulationPlan, simulator: &mut Simulator, row: &mut Row) {
    match simulator.run(model, &sim.perturbation, &sim.options, None) {
        Ok(r) => {
            let ev = simulator.events();
            row.simulation = Some(SimulationCols {
                outcome: r.outcome.as_str(),
                first_bounce: r.first_bounce,
                first_stick: r.first_stick,
                n_events: ev.len() as u32,
                n_bounces: ev.iter().filter(|e| e.kind == EventKind::Bounce).count() as u32,
                termination: r.termination.as_str(),
                steps: r.stats.accepted,
                rejected_steps: r.stats.rejected,
                rhs_calls: r.stats.rhs_calls,
                t_end: r.termination.t(),
                long_run: r.long_run,
            });
            if r.outcome == Outcome::Failed || r.termination.is_failure() {
                if row.status == Status::Ok {
                    row.status = Status::Failed;
                }
                let m = format!(
                    "simulation: {} at t = {} s",
                    r.termination.as_str(),
                    r.termination.t()
                );
                add_message(row, m);
            }
        }
        Err(e) => {
            row.status = Status::Failed;
            add_message(row, format!("simulation: {e}"));
        }
    }
}
