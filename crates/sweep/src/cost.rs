//! An estimate of what a plan costs to compute, in core-seconds, without computing it
//! (`drillsweep check`).
//!
//! Every estimate is a sum of parts, each a count of one kind of work times a measured
//! rate (seconds of one core per item, release build, BENCHMARKS.md "cost model of
//! `drillsweep check`"). The counts are the things a run reports itself, so that a
//! test can hold each count against the run that it estimates:
//! - a sweep's stability points (exact) and simulation steps (the runs times the mean
//!   steps per simulated second of the method at that N, measured over the
//!   (Omega0, W0) maps of the shipped specs, each run capped by its `max_steps`);
//! - a frontier's grid runs and bisection runs (one bracket per W0 line, halved from
//!   the axis spacing down to the tolerance), in steps as above;
//! - a lobe diagram's Hopf points (exact: the closed-form curves are traced, which is
//!   cheap), the criticality analyses among them (all, or those on the boundary: a
//!   measured fraction) and its double Hopf points;
//! - an orbits run's branches (the Hopf points at each Omega0, from the same curves)
//!   times the orbits per branch (`max_points`, or the measured mean with `stop_after =
//!   "fold_and_touch"`), at the measured cost of an orbit of such a branch.
//!
//! The rates vary with the parameters (low Omega0 and long delays are slower, an early
//! event ends a simulation sooner); the estimate holds within a factor of 2 on the
//! shipped specs (BENCHMARKS.md).

use crate::orbits::{HopfChoice, OrbitsPlan};
use crate::plan::{Analyses, FrontierPlan, LobesPlan, SimulationPlan, SweepPlan};
use crate::settings::CriticalityScope;
use drillsweep_model::integrate::Method;
use drillsweep_model::lobes::{LobeModel, LobeWindow};
use drillsweep_model::orbit::StopAfter;
use drillsweep_model::simulate::Until;
use drillsweep_model::stability::{StabilityMethod, StabilityOptions};
use drillsweep_model::Parameter;

/// Measured Galerkin stability points (N, microseconds on one core).
pub const GALERKIN_US: [(f64, f64); 4] = [(4.0, 20.8), (16.0, 98.9), (32.0, 311.8), (64.0, 1478.0)];
/// An exact-method stability point (us on one core), at Omega0 >= 2 rad/s.
pub const EXACT_US: f64 = 7.0;

/// Mean simulation steps (attempted) per simulated second over an (Omega0, W0) map, by
/// method and where the runs stop, at N = 16 and N = 64 (interpolated log-log in N,
/// extrapolated beyond): `(method, until, [at N = 16, at N = 64])`. Measured over W0
/// 10-100 kN x Omega0 1-40 rad/s, kicked by dv = 0.01 m/s, rtol 1e-8, horizons of 100 s
/// (`first_stick`) and 120 s (`horizon`): the exponential method on the shipped maps
/// themselves (`sweeps/bounce-vs-stick-convergence.toml`, `sweeps/regimes.toml`), the
/// others on 10 x 10 maps (BENCHMARKS.md, "cost model of `drillsweep check`").
pub const STEPS_PER_SECOND: [(Method, Until, [f64; 2]); 6] = [
    (Method::Dop853, Until::FirstStick, [100.3, 450.4]),
    (Method::Dop853, Until::Horizon, [183.8, 832.6]),
    (Method::Dopri5, Until::FirstStick, [317.7, 2004.7]),
    (Method::Dopri5, Until::Horizon, [637.2, 3336.9]),
    (Method::Expo, Until::FirstStick, [14.14, 31.75]),
    (Method::Expo, Until::Horizon, [68.6, 209.2]),
];

/// Seconds of one core per attempted step, by method and where the runs stop: `a + c
/// N^2` with `[a, c]` (the mean over the same maps, the start-up of each run included;
/// an exponential step is a collocation step or, near and in the stick phase, a dop853
/// step, which runs to the horizon take more of). The dense products with the surface
/// make the `N^2` term.
pub const SECONDS_PER_STEP: [(Method, Until, [f64; 2]); 6] = [
    (Method::Dop853, Until::FirstStick, [0.76e-6, 0.547e-9]),
    (Method::Dop853, Until::Horizon, [0.76e-6, 0.547e-9]),
    (Method::Dopri5, Until::FirstStick, [0.363e-6, 0.263e-9]),
    (Method::Dopri5, Until::Horizon, [0.363e-6, 0.263e-9]),
    (Method::Expo, Until::FirstStick, [1.31e-6, 1.04e-9]),
    (Method::Expo, Until::Horizon, [8.14e-6, 0.3e-9]),
];

/// A Hopf point of a lobe diagram: its kind, direction and the exact count of
/// `on_boundary` (s on one core).
pub const LOBE_POINT_S: f64 = 24e-6;
/// The criticality of one Hopf point at N = 16 (s on one core), scaled as `(N/16)^2`.
pub const CRITICALITY_S: f64 = 190e-6;
/// The fraction of a diagram's Hopf points on the stability boundary (NW2013: 863 of
/// 6668), for `criticality = "boundary"`.
pub const BOUNDARY_FRACTION: f64 = 0.13;
/// One orbit of a branch at N = 16 (s on one core), scaled as `(N/16)^1.3`: with
/// `stop_after = "fold_and_touch"` (`sweeps/nw2013-orbits.toml`, 2244 orbits in 66.6
/// core-s), and deeper into stick-slip with `stop_after = "none"` (4 branches of 500
/// orbits at 10-25 rad/s in 94 core-s).
pub const ORBIT_S: [(StopAfter, f64); 2] =
    [(StopAfter::FoldAndTouch, 0.0297), (StopAfter::None, 0.047)];
/// Orbits per branch with `stop_after = "fold_and_touch"` (the mean of
/// `sweeps/nw2013-orbits.toml`: 2244 on 39 branches).
pub const ORBITS_PER_STOPPED_BRANCH: f64 = 57.5;
/// Seconds of one sample of the Hopf scan along a parameter other than W0 (the roots
/// located and certified at one value): 2.6 ms for 200 samples at 12 rad/s, 50 kN along
/// kt (Dec 21 2026, this VM).
pub const HOPF_SCAN_S: f64 = 13e-6;

/// A value at N from its values at N = 16 and 64, log-log.
fn at_modes(v: [f64; 2], n: usize) -> f64 {
    let slope = (v[1] / v[0]).ln() / 4f64.ln();
    v[0] * (n as f64 / 16.0).powf(slope)
}

/// A Galerkin stability point at N modes (s on one core).
pub fn galerkin_seconds(n: usize) -> f64 {
    let n = n as f64;
    let t = &GALERKIN_US;
    let us = if n <= t[0].0 {
        t[0].1
    } else if let Some(w) = t.windows(2).find(|w| n <= w[1].0) {
        let (a, b) = (w[0], w[1]);
        let f = (n.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
        (a.1.ln() + f * (b.1.ln() - a.1.ln())).exp()
    } else {
        let last = t[t.len() - 1];
        last.1 * (n / last.0).powi(3)
    };
    us * 1e-6
}

/// A stability point (s on one core).
pub fn stability_seconds(o: &StabilityOptions, n: usize) -> f64 {
    match o.method {
        StabilityMethod::Galerkin => galerkin_seconds(n),
        StabilityMethod::Exact => EXACT_US * 1e-6,
    }
}

/// The attempted steps of one run of `s` at N modes: the method's mean rate over the
/// horizon, at most `max_steps`.
pub fn simulation_steps(s: &SimulationPlan, n: usize) -> f64 {
    simulation_steps_at(s, n, 0.0)
}

/// [`simulation_steps`] at a point whose blade-passing delay is `tau0` (s): a step is
/// at most `h_max_tau0` delays long, so a run takes at least `horizon / (h_max_tau0
/// tau0)` steps (an Omega0 far above the shipped maps' makes that the larger); 0 leaves
/// that bound out.
fn simulation_steps_at(s: &SimulationPlan, n: usize, tau0: f64) -> f64 {
    let o = &s.options;
    let rate = STEPS_PER_SECOND
        .iter()
        .find(|(m, u, _)| *m == o.method && *u == o.until)
        .map_or(STEPS_PER_SECOND[0].2, |r| r.2);
    let h = o
        .h_max_tau0
        .unwrap_or_else(|| drillsweep_model::simulate::default_h_max_tau0(o.method));
    let shortest = if tau0 > 0.0 {
        o.horizon / (h * tau0)
    } else {
        0.0
    };
    (at_modes(rate, n) * o.horizon)
        .max(shortest)
        .min(o.max_steps as f64)
}

/// The mean steps of a run of `s` at N modes over a grid whose delays are those of the
/// `omega0` and `blades` values given (the other parameters do not change the delay).
fn mean_steps(s: &SimulationPlan, n: usize, omega0: &[f64], blades: &[f64]) -> f64 {
    let mut sum = 0.0;
    for &om in omega0 {
        for &b in blades {
            sum += simulation_steps_at(s, n, std::f64::consts::TAU / (b * om));
        }
    }
    sum / (omega0.len() * blades.len()).max(1) as f64
}

/// The values of parameter `name` over `study`'s grid: its axis, or the base value.
fn axis_values(study: &crate::plan::Study, name: &str) -> Vec<f64> {
    study.grid.axes.iter().find(|a| a.name == name).map_or_else(
        || vec![study.base.get(name).unwrap_or(f64::NAN)],
        |a| a.values.clone(),
    )
}

/// Seconds of one core per step of the runs of `s` at N modes.
pub fn step_seconds(s: &SimulationPlan, n: usize) -> f64 {
    let o = &s.options;
    let [a, c] = SECONDS_PER_STEP
        .iter()
        .find(|(m, u, _)| *m == o.method && *u == o.until)
        .map_or(SECONDS_PER_STEP[0].2, |r| r.2);
    a + c * (n * n) as f64
}

/// One simulation (s on one core).
pub fn simulation_seconds(s: &SimulationPlan, n: usize) -> f64 {
    simulation_steps(s, n) * step_seconds(s, n)
}

/// One part of an estimate: `count` items of one kind of work, each costing `seconds`
/// of one core.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Part {
    /// What is counted (`stability points at N = 16`, `simulation steps`, ...).
    pub what: String,
    /// How many (-).
    pub count: f64,
    /// Seconds of one core per item (s).
    pub seconds: f64,
}

/// The estimated cost of a plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Cost {
    /// Computations (points, simulations, Hopf points or orbits) the estimate counts.
    pub units: u64,
    /// Estimated compute time on one core (s): the sum of the parts.
    pub core_seconds: f64,
    /// The parts.
    pub parts: Vec<Part>,
}

impl Cost {
    fn of(units: u64, parts: Vec<Part>) -> Self {
        let parts: Vec<Part> = parts.into_iter().filter(|p| p.count > 0.0).collect();
        Cost {
            units,
            core_seconds: parts.iter().map(|p| p.count * p.seconds).sum(),
            parts,
        }
    }

    /// The wall time on `threads` cores (s), assuming the work spreads evenly.
    pub fn wall_seconds(&self, threads: usize) -> f64 {
        self.core_seconds / threads.max(1) as f64
    }

    /// The count of the part whose `what` starts with `prefix`, summed over N.
    pub fn count(&self, prefix: &str) -> f64 {
        self.parts
            .iter()
            .filter(|p| p.what.starts_with(prefix))
            .map(|p| p.count)
            .sum()
    }
}

fn part(what: String, count: f64, seconds: f64) -> Part {
    Part {
        what,
        count,
        seconds,
    }
}

/// The simulation parts of `runs_per_mode` runs of `s` at each N of `study`'s grid.
fn simulation_parts(
    s: &SimulationPlan,
    study: &crate::plan::Study,
    runs_per_mode: f64,
) -> Vec<Part> {
    let (omega0, blades) = (axis_values(study, "omega0"), axis_values(study, "blades"));
    study
        .grid
        .modes
        .iter()
        .map(|&n| {
            part(
                format!(
                    "simulation steps at N = {n} ({})",
                    s.options.method.as_str()
                ),
                runs_per_mode * mean_steps(s, n, &omega0, &blades),
                step_seconds(s, n),
            )
        })
        .collect()
}

/// `drillsweep run`.
pub fn sweep(plan: &SweepPlan) -> Cost {
    let g = &plan.study.grid;
    let per_mode = (g.len() / g.modes.len().max(1) as u64) as f64;
    let mut parts = Vec::new();
    if let Some(o) = plan.analyses.stability() {
        for &n in &g.modes {
            parts.push(part(
                format!("stability points at N = {n}"),
                per_mode,
                stability_seconds(o, n),
            ));
        }
    }
    if let Analyses::Simulation(s) | Analyses::Both(_, s) = &plan.analyses {
        parts.extend(simulation_parts(s, &plan.study, per_mode));
    }
    Cost::of(g.len(), parts)
}

/// The bisection runs of a frontier: one bracket per W0 line, halved from the axis
/// spacing down to the tolerance.
pub fn frontier_bisections(plan: &FrontierPlan) -> u64 {
    let g = &plan.study.grid;
    let w = &g.axes[plan.w_axis].values;
    let spacing = (w[w.len() - 1] - w[0]).abs() / (w.len() - 1) as f64;
    let halvings = (spacing / plan.tolerance).log2().ceil().max(0.0) as u64;
    g.len() / w.len() as u64 * halvings
}

/// `drillsweep frontier`: the grid, then the bisections.
pub fn frontier(plan: &FrontierPlan) -> Cost {
    let g = &plan.study.grid;
    let modes = g.modes.len().max(1) as f64;
    let runs = g.len() as f64 + frontier_bisections(plan) as f64;
    let parts = simulation_parts(&plan.simulation, &plan.study, runs / modes);
    Cost::of(runs as u64, parts)
}

/// The Hopf points and double Hopf points of a diagram (the closed-form curves,
/// traced).
pub fn lobe_points(plan: &LobesPlan) -> (u64, u64) {
    let (model, win, lobes) = crate::lobes::traced(plan);
    let hopf = lobes.iter().map(|l| l.samples.len() as u64).sum();
    let double = if win.omega0.1 > win.omega0.0 {
        drillsweep_model::lobes::crossings(&model, &lobes, &win).len() as u64
    } else {
        0
    };
    (hopf, double)
}

/// `drillsweep lobes`.
pub fn lobes(plan: &LobesPlan) -> Cost {
    let l = &plan.lobes;
    let (hopf, double) = lobe_points(plan);
    let critical = match l.criticality {
        CriticalityScope::All => hopf as f64,
        CriticalityScope::Boundary => BOUNDARY_FRACTION * hopf as f64,
        CriticalityScope::None => 0.0,
    };
    let n = l.modes as f64 / 16.0;
    Cost::of(
        hopf + double,
        vec![
            part("Hopf points".into(), (hopf + double) as f64, LOBE_POINT_S),
            part(
                format!("criticality analyses at N = {}", l.modes),
                critical,
                CRITICALITY_S * n * n,
            ),
        ],
    )
}

/// The branches of an orbits run: at each Omega0 the Hopf points of the window (all
/// of them, or with `hopf = "boundary"` the lowest, where the boundary usually is).
/// Along a parameter other than W0 they are found as the run finds them (the scan is
/// cheap: [`HOPF_SCAN_S`] a sample), so the count is exact.
pub fn orbit_branches(plan: &OrbitsPlan) -> u64 {
    let o = &plan.orbits;
    if o.parameter != Parameter::W0 {
        return crate::orbits::hopf_starts(plan).len() as u64;
    }
    let model = LobeModel::new(&plan.study.base);
    o.omega0
        .iter()
        .map(|&om| {
            let win = LobeWindow {
                omega0: (om, om),
                w0: o.branch.window,
                resolution: crate::settings::DEFAULT_LOBE_RESOLUTION,
            };
            let here: u64 = model
                .trace(&win, &[om])
                .iter()
                .map(|l| l.samples.len() as u64)
                .sum();
            match o.hopf {
                HopfChoice::All => here,
                HopfChoice::Boundary => here.min(1),
            }
        })
        .sum()
}

/// `drillsweep orbits`.
pub fn orbits(plan: &OrbitsPlan) -> Cost {
    let o = &plan.orbits;
    let branches = orbit_branches(plan);
    let per_branch = match o.branch.stop_after {
        StopAfter::FoldAndTouch => ORBITS_PER_STOPPED_BRANCH.min(o.branch.max_points as f64),
        StopAfter::None => o.branch.max_points as f64,
    };
    let orbits = branches as f64 * per_branch;
    let mut parts = vec![part(
        format!("orbits at N = {}", o.modes),
        orbits,
        ORBIT_S
            .iter()
            .find(|(stop, _)| *stop == o.branch.stop_after)
            .map_or(ORBIT_S[0].1, |r| r.1)
            * (o.modes as f64 / 16.0).powf(1.3),
    )];
    if o.parameter != Parameter::W0 {
        let lines = crate::orbits::lines(plan).len();
        parts.push(part(
            format!("Hopf scan samples along {}", o.parameter.name()),
            (lines * o.scan) as f64,
            HOPF_SCAN_S,
        ));
    }
    Cost::of(orbits as u64, parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_galerkin_cost_passes_through_its_measurements_and_grows_with_n() {
        for (n, us) in GALERKIN_US {
            let t = galerkin_seconds(n as usize) * 1e6;
            assert!((t - us).abs() < 1e-9 * us, "{n}: {t} against {us}");
        }
        let mut last = 0.0;
        for n in 1..=512 {
            let t = galerkin_seconds(n);
            assert!(t >= last, "{n}");
            last = t;
        }
        assert!((galerkin_seconds(128) / galerkin_seconds(64) - 8.0).abs() < 1e-9);
    }

    fn spec(extra: &str) -> crate::spec::Spec {
        crate::spec::Spec::parse(&format!(
            "name = \"c\"\n[axes]\nw0 = [2e4, 3e4]\nomega0 = [4.0, 9.0, 31.0]\nmodes = [16, 64]\n{extra}"
        ))
        .unwrap()
    }

    #[test]
    fn a_sweep_costs_its_points_and_its_steps() {
        let c = sweep(&spec("[stability]\n").sweep().unwrap());
        assert_eq!(c.units, 12);
        let want = 6.0 * (98.9 + 1478.0) * 1e-6;
        assert!((c.core_seconds - want).abs() < 1e-12, "{c:?}");
        assert_eq!(c.count("stability points"), 12.0);
        // The steps at N = 16 are the measured rate times the horizon.
        let c = sweep(&spec("[simulation]\nhorizon = 10.0\n").sweep().unwrap());
        assert!((c.count("simulation steps at N = 16") - 6.0 * 183.8 * 10.0).abs() < 1e-9);
        let first = "[simulation]\nhorizon = 10.0\nuntil = \"first_stick\"\n";
        let c = sweep(&spec(first).sweep().unwrap());
        assert!((c.count("simulation steps at N = 64") - 6.0 * 450.4 * 10.0).abs() < 1e-9);
    }

    #[test]
    fn a_run_costs_no_more_than_its_step_budget() {
        let long = "[simulation]\nhorizon = 1e5\nmax_steps = 1000\n";
        let c = sweep(&spec(long).sweep().unwrap());
        assert_eq!(c.count("simulation steps"), 12.0 * 1000.0);
        assert!(c.core_seconds < 1.0, "{c:?}");
    }

    #[test]
    fn a_frontier_costs_its_grid_and_its_bisections() {
        let f = spec("[simulation]\nhorizon = 10.0\n[frontier]\ntolerance = 1250.0\n")
            .frontier()
            .unwrap();
        // A 10 kN spacing halved to 1250 N: 3 bisections on each of 3 lines per N.
        assert_eq!(frontier_bisections(&f), 2 * 3 * 3);
        assert_eq!(frontier(&f).units, 2 * (6 + 3 * 3));
    }
}
